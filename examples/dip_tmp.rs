use biped_dynamics::*;
struct C(JointTorques);
impl Actuation for C {
    fn begin_step(&mut self, _s: &StepStart, _o: &Observation<'_>) {}
    fn torques(&self, _o: &Observation<'_>) -> ActuatorTorques {
        ActuatorTorques { control: self.0, disturbance: JointTorques::ZERO }
    }
}
fn run(v: f64, hip: f64, delta: f64) -> (String, f64, f64) {
    let model = ModelParams::default().check(Variant::KneeFree).unwrap();
    let full = FullState { angles: [0.1, 0.1, 0.3, 0.3], rates: [-1.0, -1.0, -v, -v] };
    let mut run = Run::from_full_state(&model, &full).unwrap();
    let opts = SimOptions { contact_tolerance: delta, ..SimOptions::default() };
    let mut w = Walker::with_options(model.clone(), opts).unwrap();
    let mut act = C(JointTorques { hip, stance_knee: -1.0, swing_knee: -5.0 });
    match w.step(&mut run, &mut act, &mut ()).unwrap() {
        StepOutcome::HeelStrike(r) => ("hs".into(), r.t, -model.swing_clearance(&r.state.q)),
        StepOutcome::Failed(f) => (format!("{:?}", f.failure), f.t, model.swing_clearance(&f.state.q)),
    }
}
fn main() {
    let hip: f64 = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(3.0);
    for v in [0.0, 0.5, 1.0, 1.5, 2.0, 3.0] {
        println!("v={v}: {:?}", run(v, hip, 1e-9));
    }
    // bisection on v for the touchdown threshold
    let (mut lo, mut hi) = (0.0f64, 3.0f64);
    if run(lo, hip, 1e-9).0 == "hs" || run(hi, hip, 1e-9).0 != "hs" { println!("no bracket"); return; }
    for _ in 0..200 { let m = 0.5*(lo+hi); if m==lo||m==hi {break;} if run(m, hip, 1e-9).0 == "hs" { hi = m } else { lo = m } }
    println!("threshold v in [{lo:?}, {hi:?}] -> {:?} / {:?}", run(lo, hip, 1e-9), run(hi, hip, 1e-9));
    for dv in [1e-9, 1e-8, 1e-7, 1e-6] {
        let v = hi + dv;
        println!("v*+{dv:e}: δ {:?}; δ-1e-8: {:?}", run(v, hip, 1e-9), run(v, hip, 1e-9 - 1e-8_f64.min(0.9e-9)));
    }
}
