//! Test 7: dense trajectory recording samples every dt exactly (t_k = k·dt), and
//! recording costs nothing and changes nothing: the recorded walk's step records equal the
//! unrecorded walk's bit for bit.

use biped_dynamics::TrajectorySample;
use qpdw_control::{ControlError, DisturbanceSchedule, StepResult, WalkingEpisode};

use super::common::{
    Bits, OMEGA0, THETA0, assert_same_bits, controlled_bits, knee_free, walking_tau,
};

/// A 20-step disturbed walk; returns the flattened records, the samples and the end time.
fn walk(dt: Option<f64>) -> (Bits, Vec<TrajectorySample>, f64) {
    let mut ep = WalkingEpisode::new(knee_free(), THETA0, OMEGA0)
        .unwrap()
        .with_disturbances(DisturbanceSchedule::on_steps([3]))
        .unwrap();
    if let Some(dt) = dt {
        ep = ep.with_trajectory(dt).unwrap();
    }
    let mut bits = Bits::new();
    for k in 0..20 {
        let StepResult::Walked(s) = ep.step(walking_tau()).unwrap() else {
            panic!("step {k} failed");
        };
        controlled_bits(&mut bits, &format!("step {k}: "), &s);
    }
    (bits, ep.trajectory().to_vec(), ep.current().t)
}

#[test]
fn recording_changes_nothing() {
    let (plain, none, _) = walk(None);
    assert!(none.is_empty(), "no samples without with_trajectory");
    for dt in [0.05, 1e-3] {
        let (recorded, samples, _) = walk(Some(dt));
        assert!(!samples.is_empty());
        assert_same_bits(
            &plain,
            &recorded,
            &format!("recorded at dt = {dt} vs unrecorded"),
        );
    }
}

#[test]
fn samples_every_dt_exactly() {
    let model = knee_free();
    let mut by_dt = Vec::new();
    for dt in [0.05, 0.01, 1e-3] {
        let (_, samples, t_end) = walk(Some(dt));
        // Every k with k·dt ≤ t_end, none missing, none twice.
        let expected = (0..).take_while(|&k| k as f64 * dt <= t_end).count();
        assert_eq!(samples.len(), expected, "dt = {dt}, t_end = {t_end}");
        for (k, s) in samples.iter().enumerate() {
            let tk = k as f64 * dt;
            assert!(
                s.t.to_bits() == tk.to_bits(),
                "dt = {dt}: sample {k} at t = {:.17} ≠ k·dt = {tk:.17} (off by {:e} s)",
                s.t,
                s.t - tk
            );
        }
        // Sample 0 is the initial condition itself.
        let q0 = biped_dynamics::WalkerState::initial(&model, THETA0, OMEGA0).unwrap();
        assert_eq!(samples[0].q, q0.q);
        assert_eq!(samples[0].qd, q0.qd);
        // Positions are continuous across heel strikes (the rolling origin moves with the
        // new stance foot): the hip moves at < 2.5 m/s (ω L ≈ 1 m/s here).
        for w in samples.windows(2) {
            let (a, b) = (w[0].pose.hip, w[1].pose.hip);
            let d = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
            assert!(
                d < 2.5 * dt,
                "hip jumps {d} m between t = {} and {}",
                w[0].t,
                w[1].t
            );
            assert!(b[1] > 0.8 * model.leg_length(), "hip below the fall height");
            assert_eq!(w[1].pose.contact[1], 0.0);
        }
        by_dt.push((dt, samples));
    }
    // The coarse samples are the fine ones at the shared times (same trajectory).
    let (_, coarse) = &by_dt[0];
    let (_, fine) = &by_dt[2];
    for (k, c) in coarse.iter().enumerate() {
        let f = &fine[50 * k];
        assert!((f.t - c.t).abs() < 1e-12);
        for i in 0..4 {
            assert!((f.q[i] - c.q[i]).abs() < 1e-9, "t = {}: q[{i}]", c.t);
        }
    }
}

#[test]
fn bad_intervals_are_rejected() {
    for dt in [0.0, -0.05, f64::NAN, f64::INFINITY] {
        let r = WalkingEpisode::new(knee_free(), THETA0, OMEGA0)
            .unwrap()
            .with_trajectory(dt);
        assert!(
            matches!(
                r,
                Err(ControlError::InvalidConfig {
                    field: "interval",
                    ..
                })
            ),
            "{dt}"
        );
    }
}
