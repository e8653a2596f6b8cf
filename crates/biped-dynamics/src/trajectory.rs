//! Trajectories (documented in the crate docs, section "Trajectories").

use serde::{Deserialize, Serialize};

use crate::integrate::DenseStep;
use crate::kinematics::Pose;
use crate::model::Model;
use crate::sim::{STATE_DIM, SimObserver};

/// One sample of the trajectory.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrajectorySample {
    /// Time \[s\].
    pub t: f64,
    /// Link angles (stance leg first, in the step's labelling).
    pub q: [f64; 4],
    /// Link rates.
    pub qd: [f64; 4],
    /// Every named point.
    pub pose: Pose,
}

/// Records samples at t = k·interval (k = 0, 1, …) of global simulation time.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectoryRecorder {
    interval: f64,
    /// Index k of the next sample, taken at t = k·interval (a product, not a running
    /// sum, so that sample times carry no accumulated rounding).
    next: u64,
    samples: Vec<TrajectorySample>,
}

impl TrajectoryRecorder {
    /// A recorder sampling every `interval` seconds (clamped to ≥ 1 µs), from t = 0.
    pub fn new(interval: f64) -> Self {
        let interval = if interval.is_finite() {
            interval.max(1e-6)
        } else {
            0.05
        };
        TrajectoryRecorder {
            interval,
            next: 0,
            samples: Vec::new(),
        }
    }

    /// The samples so far.
    pub fn samples(&self) -> &[TrajectorySample] {
        &self.samples
    }
}

impl SimObserver for TrajectoryRecorder {
    fn wants_dense(&self) -> bool {
        true
    }

    fn on_dense(&mut self, model: &Model, dense: &DenseStep<STATE_DIM>, roll_origin: f64) {
        let (a, b) = (dense.t_start(), dense.t_end());
        // Samples are taken at the first instant that reaches them; a sample exactly on
        // a segment boundary is taken from the earlier segment.
        let time = |k: u64| k as f64 * self.interval;
        while time(self.next) < a - 1e-12 {
            self.next += 1;
        }
        while time(self.next) <= b {
            let t = time(self.next);
            let y = dense.eval(t.max(a));
            let q = [y[0], y[1], y[2], y[3]];
            let qd = [y[4], y[5], y[6], y[7]];
            let centre_x = roll_origin - model.foot_radius() * q[0];
            self.samples.push(TrajectorySample {
                t,
                q,
                qd,
                pose: model.pose(&q, centre_x),
            });
            self.next += 1;
        }
    }
}
