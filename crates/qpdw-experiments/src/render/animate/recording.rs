//! Recording a walk (compute): an [`AnimationSpec`] is simulated and its frames, heel
//! strikes and pushes are taken from the integrator's dense output into an
//! [`Animation`], a serializable value that the renderers draw. Nothing is drawn or
//! written here.
//!
//! Frames are stored per *physical* leg: leg A is the initial stance leg, leg B the
//! initial swing leg (the simulator's stance/swing labels swap at every heel strike; the
//! drawing must not).

use biped_dynamics::{Model, ModelParams, Variant, WalkerState};
use qpdw_control::{ControlVector, DisturbanceSchedule, HipPush, StepResult, WalkingEpisode};
use serde::{Deserialize, Serialize};

use crate::ExperimentError;

/// What to simulate for an animation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AnimationSpec {
    /// Knee-locked or knee-free walker.
    pub variant: Variant,
    /// Initial inter-thigh angle θ \[rad\] (card §5).
    pub theta: f64,
    /// Initial angular velocity ω \[rad/s\].
    pub omega: f64,
    /// Control vector (τ = 0: the passive walker).
    pub tau: ControlVector,
    /// Step cap.
    pub max_steps: usize,
    /// Steps pushed by the paper's hip disturbance (§4.4).
    pub disturb_steps: Vec<usize>,
    /// Frames per second sampled from the dense output (the HTML viewer uses them all).
    pub fps: f64,
    /// Caption drawn above the walker.
    pub title: String,
}

impl AnimationSpec {
    /// A knee-free walk from (θ, ω) under `tau` for `max_steps` steps, 60 frames per second.
    pub fn new(theta: f64, omega: f64, tau: ControlVector, max_steps: usize) -> Self {
        AnimationSpec {
            variant: Variant::KneeFree,
            theta,
            omega,
            tau,
            max_steps,
            disturb_steps: Vec::new(),
            fps: 60.0,
            title: String::new(),
        }
    }
}

/// Link lengths and the slope: all the drawing needs besides the frames.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Geometry {
    /// Thigh length (hip to knee) \[m\].
    pub thigh: f64,
    /// Shank length (knee to ankle, the sole's lowest point along the shank) \[m\].
    pub shank: f64,
    /// Foot radius R \[m\]; the arc centre is R above the ankle along the shank.
    pub radius: f64,
    /// Slope ε \[rad\].
    pub slope: f64,
}

/// One instant of the walk, per physical leg (index 0 = leg A, the initial stance leg).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Time \[s\].
    pub t: f64,
    /// The step in progress: heel strikes before this instant (the exact heel-strike
    /// frame already belongs to the new step).
    pub step: usize,
    /// Hip H in slope coordinates \[m\].
    pub hip: [f64; 2],
    /// Absolute thigh angles φ of legs A and B \[rad\] (e(φ) = (sin φ, −cos φ)).
    pub thigh: [f64; 2],
    /// Absolute shank angles of legs A and B \[rad\].
    pub shank: [f64; 2],
}

/// The named points of both legs at one frame, in slope coordinates \[m\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegPoints {
    /// Hip H.
    pub hip: [f64; 2],
    /// Knees of legs A and B.
    pub knee: [[f64; 2]; 2],
    /// Ankles of legs A and B.
    pub ankle: [[f64; 2]; 2],
    /// Foot arc centres of legs A and B.
    pub foot_centre: [[f64; 2]; 2],
}

fn along(p: [f64; 2], length: f64, phi: f64) -> [f64; 2] {
    [p[0] + length * phi.sin(), p[1] - length * phi.cos()]
}

impl Frame {
    /// Knees, ankles and foot centres from the hip and the segment angles.
    pub fn points(&self, g: &Geometry) -> LegPoints {
        let knee = [0, 1].map(|l| along(self.hip, g.thigh, self.thigh[l]));
        let ankle = [0, 1].map(|l| along(knee[l], g.shank, self.shank[l]));
        let foot_centre = [0, 1].map(|l| along(knee[l], g.shank - g.radius, self.shank[l]));
        LegPoints {
            hip: self.hip,
            knee,
            ankle,
            foot_centre,
        }
    }
}

/// Heel strike n (n = 0: the initial condition) and its return-map observables.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepMark {
    /// n.
    pub n: usize,
    /// t_n \[s\].
    pub t: f64,
    /// θ_n \[rad\].
    pub theta: f64,
    /// ω_n \[rad/s\].
    pub omega: f64,
    /// Whether heel strike n was a stumble.
    pub stumble: bool,
    /// Whether a push acted during step n (from heel strike n to n + 1): scheduled, and
    /// the step lasted past the push's delay.
    pub pushed: bool,
    /// x of the new stance foot's contact point (the footprint) \[m\].
    pub contact_x: f64,
}

/// A hip push acting during step `step` from `start` to `end` \[s\].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PushWindow {
    /// The pushed step.
    pub step: usize,
    /// Start \[s\].
    pub start: f64,
    /// End \[s\] (the push's end, or the heel strike that cut it short).
    pub end: f64,
}

/// A recorded walk ready to draw.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Animation {
    /// Caption.
    pub title: String,
    /// Walker variant.
    pub variant: Variant,
    /// Control vector.
    pub tau: [f64; 4],
    /// Link lengths and slope.
    pub geometry: Geometry,
    /// Frames in time order: t = 0, every 1/fps of the dense output, every heel strike
    /// exactly, and the final instant.
    pub frames: Vec<Frame>,
    /// Heel strikes (n = 0 first).
    pub steps: Vec<StepMark>,
    /// Pushes.
    pub pushes: Vec<PushWindow>,
    /// How the walk ended (`max_steps`, `fall`, ...).
    pub outcome: String,
    /// Duration of the walk \[s\].
    pub end_time: f64,
    /// Successful heel strikes.
    pub steps_walked: usize,
    /// Distance walked by the hip \[m\].
    pub distance: f64,
}

/// A frame of the exact state `s` in step `step`.
fn frame_of(model: &Model, s: &WalkerState, step: usize) -> Frame {
    frame_from(
        s.t,
        step,
        &s.q,
        model.pose(&s.q, s.stance_centre_x(model)).hip,
    )
}

/// Physical-leg frame from the simulator's stance-first angles `q`.
fn frame_from(t: f64, step: usize, q: &[f64; 4], hip: [f64; 2]) -> Frame {
    let (stance, swing) = ([q[1], q[0]], [q[2], q[3]]);
    let (a, b) = if step.is_multiple_of(2) {
        (stance, swing)
    } else {
        (swing, stance)
    };
    Frame {
        t,
        step,
        hip,
        thigh: [a[0], b[0]],
        shank: [a[1], b[1]],
    }
}

fn validate_spec(spec: &AnimationSpec) -> Result<(), ExperimentError> {
    if !(spec.fps.is_finite() && (1.0..=1000.0).contains(&spec.fps)) {
        return Err(ExperimentError::Config {
            field: "fps",
            reason: format!("{} is not in [1, 1000]", spec.fps),
        });
    }
    if spec.max_steps == 0 {
        return Err(ExperimentError::Config {
            field: "max_steps",
            reason: "0: at least one step is needed".into(),
        });
    }
    Ok(())
}

/// The exact events of a walk: states at every heel strike and at the end.
struct Events {
    strikes: Vec<(WalkerState, bool)>,
    end: Option<WalkerState>,
    outcome: String,
}

fn run_steps(ep: &mut WalkingEpisode, spec: &AnimationSpec) -> Events {
    let mut ev = Events {
        strikes: Vec::new(),
        end: None,
        outcome: "max_steps".into(),
    };
    while ev.strikes.len() < spec.max_steps {
        match ep.step(spec.tau) {
            Ok(StepResult::Walked(cs)) => ev.strikes.push((cs.record.state, cs.record.stumble)),
            Ok(StepResult::Failed(f)) => {
                ev.end = Some(f.state);
                ev.outcome = f.failure.name().to_string();
                return ev;
            }
            Err(e) => {
                // A numerical breakdown ends the walk at the last recorded sample.
                ev.outcome = crate::error_reason(&e);
                return ev;
            }
        }
    }
    ev.end = ev.strikes.last().map(|s| s.0);
    ev
}

/// Simulates `spec` on `params` and records its animation.
pub fn record(params: &ModelParams, spec: &AnimationSpec) -> Result<Animation, ExperimentError> {
    validate_spec(spec)?;
    let model = params.check(spec.variant)?;
    let schedule = DisturbanceSchedule::on_steps(spec.disturb_steps.iter().copied());
    let mut ep = WalkingEpisode::new(model.clone(), spec.theta, spec.omega)?
        .with_disturbances(schedule.clone())?
        .with_trajectory(1.0 / spec.fps)?;
    let initial = ep.run().state;
    let ev = run_steps(&mut ep, spec);
    let summary = ep.summary();
    let strike_times: Vec<f64> = ev.strikes.iter().map(|(s, _)| s.t).collect();
    let end_time = ev
        .end
        .map_or_else(|| ep.trajectory().last().map_or(0.0, |s| s.t), |s| s.t);
    let frames = frames_of(&model, &ep, &initial, &ev, spec.fps, end_time);
    let mut steps = step_marks(&model, &initial, &ev, &schedule);
    let pushes = push_windows(&steps, &strike_times, end_time, &schedule.push);
    // A scheduled push whose step ended before the push began never acted.
    for m in &mut steps {
        m.pushed = pushes.iter().any(|p| p.step == m.n);
    }
    Ok(Animation {
        title: spec.title.clone(),
        variant: spec.variant,
        tau: spec.tau.to_array(),
        geometry: Geometry {
            thigh: params.thigh.length,
            shank: params.shank.length,
            radius: params.foot.radius,
            slope: params.slope,
        },
        frames,
        steps,
        pushes,
        outcome: ev.outcome,
        end_time,
        steps_walked: summary.steps_walked,
        distance: summary.distance,
    })
}

/// The frames in time order: the exact ones (the start, every heel strike, already in the
/// new step, and the end of a failed walk) and the dense samples up to `end_time`.
fn frames_of(
    model: &Model,
    ep: &WalkingEpisode,
    initial: &WalkerState,
    ev: &Events,
    fps: f64,
    end_time: f64,
) -> Vec<Frame> {
    let mut exact = vec![frame_of(model, initial, 0)];
    for (k, (s, _)) in ev.strikes.iter().enumerate() {
        exact.push(frame_of(model, s, k + 1));
    }
    let strike_times: Vec<f64> = ev.strikes.iter().map(|(s, _)| s.t).collect();
    if let (Some(s), false) = (ev.end, ev.outcome == "max_steps") {
        exact.push(frame_of(model, &s, ev.strikes.len()));
    }
    // Dense samples, labelled by the heel strikes strictly before them (a sample on a
    // boundary comes from the earlier segment), away from the exact frames.
    let gap = 0.25 / fps;
    let samples = ep.trajectory().iter().filter_map(|s| {
        let near = exact.iter().any(|f| (f.t - s.t).abs() < gap);
        let step = strike_times.iter().filter(|&&t| t < s.t).count();
        (!near && s.t <= end_time).then(|| frame_from(s.t, step, &s.q, s.pose.hip))
    });
    let mut frames: Vec<Frame> = samples.chain(exact.iter().copied()).collect();
    frames.sort_by(|a, b| a.t.total_cmp(&b.t));
    frames
}

/// One mark per heel strike (n = 0: the start), `pushed` as scheduled.
fn step_marks(
    model: &Model,
    initial: &WalkerState,
    ev: &Events,
    schedule: &DisturbanceSchedule,
) -> Vec<StepMark> {
    let mut steps = vec![StepMark {
        n: 0,
        t: initial.t,
        theta: initial.theta(),
        omega: initial.omega(model),
        stumble: false,
        pushed: schedule.disturbs(0),
        contact_x: initial.stance_centre_x(model),
    }];
    for (k, (s, stumble)) in ev.strikes.iter().enumerate() {
        steps.push(StepMark {
            n: k + 1,
            t: s.t,
            theta: s.theta(),
            omega: s.omega(model),
            stumble: *stumble,
            pushed: schedule.disturbs(k + 1),
            contact_x: s.stance_centre_x(model),
        });
    }
    steps
}

/// The time window of each scheduled push that began before its step ended (clipped at
/// the next heel strike or the end of the walk).
fn push_windows(
    steps: &[StepMark],
    strike_times: &[f64],
    end_time: f64,
    push: &HipPush,
) -> Vec<PushWindow> {
    steps
        .iter()
        .filter(|m| m.pushed)
        .filter_map(|m| {
            let next = strike_times.get(m.n).copied().unwrap_or(end_time);
            let start = m.t + push.delay;
            let end = (start + push.duration).min(next);
            (start < next).then_some(PushWindow {
                step: m.n,
                start,
                end,
            })
        })
        .collect()
}
