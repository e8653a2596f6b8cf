//! Shared proptest strategies and model constructors.

use biped_dynamics::{JointTorques, Locks, Model, ModelParams, Variant};
use proptest::prelude::*;
use std::f64::consts::FRAC_PI_4;

use super::reference::Reference;

/// The model's model (knee-free variant) and the independent reference for it.
pub fn models() -> (Model, Reference) {
    let p = ModelParams::default();
    (p.check(Variant::KneeFree).unwrap(), Reference::new(p))
}

/// Random configurations: thighs in ±0.8 rad, knees flexed within [0, π/4]
/// (q = (stance shank, stance thigh, swing thigh, swing shank)).
pub fn config() -> impl Strategy<Value = [f64; 4]> {
    (
        -0.8f64..0.8,
        0.0f64..FRAC_PI_4,
        -0.8f64..0.8,
        0.0f64..FRAC_PI_4,
    )
        .prop_map(|(t1, k1, t2, k2)| [t1 - k1, t1, t2, t2 - k2])
}

/// Random segment rates in ±3 rad/s.
pub fn rates() -> impl Strategy<Value = [f64; 4]> {
    proptest::array::uniform4(-3.0f64..3.0)
}

/// Random joint torques in ±5 N·m.
pub fn torques() -> impl Strategy<Value = JointTorques> {
    (-5.0f64..5.0, -5.0f64..5.0, -5.0f64..5.0).prop_map(|(hip, stance_knee, swing_knee)| {
        JointTorques {
            hip,
            stance_knee,
            swing_knee,
        }
    })
}

/// Any of the four lock combinations.
pub fn locks() -> impl Strategy<Value = Locks> {
    (any::<bool>(), any::<bool>()).prop_map(|(stance, swing)| Locks { stance, swing })
}

/// Makes the rates satisfy the locks (a locked knee's thigh and shank move together).
pub fn lock_rates(qd: &mut [f64; 4], locks: Locks) {
    if locks.stance {
        qd[0] = qd[1];
    }
    if locks.swing {
        qd[3] = qd[2];
    }
}

/// A small deterministic generator (SplitMix64) for sweeps outside proptest.
#[derive(Clone, Debug)]
pub struct Sweep(pub u64);

impl Sweep {
    /// Uniform in [a, b).
    pub fn uniform(&mut self, a: f64, b: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        a + (b - a) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    }

    /// A configuration as [`config`] draws it.
    pub fn config(&mut self) -> [f64; 4] {
        let (t1, k1) = (self.uniform(-0.8, 0.8), self.uniform(0.0, FRAC_PI_4));
        let (t2, k2) = (self.uniform(-0.8, 0.8), self.uniform(0.0, FRAC_PI_4));
        [t1 - k1, t1, t2, t2 - k2]
    }

    /// Rates as [`rates`] draws them.
    pub fn rates(&mut self) -> [f64; 4] {
        [0; 4].map(|_| self.uniform(-3.0, 3.0))
    }
}
