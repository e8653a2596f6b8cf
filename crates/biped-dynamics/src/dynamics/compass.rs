//! The chain with both knees locked and each leg's thigh and shank at one angle and
//! rate (the knee-locked walker; [`crate::dynamics`] uses it for that variant only):
//! the rolling-foot compass walker of two coordinates, stance leg `p = φ₀ = φ₁` and
//! swing leg `s = φ₂ = φ₃`, solved in closed form instead of the 4×4 matrices of
//! [`crate::dynamics`] reduced by [`crate::dynamics::Locks::BOTH`].
//!
//! The reduction of `M q̈ + h + G = Q(u) + Aᵀλ` with `d = p − s` (the sines of the
//! differences within a leg vanish, their cosines are 1):
//!
//! - `M₀₀ = K₀ − 2R B₀ cos p`, `M₀₁ = A cos d − R B₁ cos s`, `M₁₁ = K₁`, with
//!   `K₀ = a₀₀ + I₀ + a₁₁ + I₁ + 2a₀₁ + mR²`, `K₁ = a₂₂ + I₂ + a₃₃ + I₃ + 2a₂₃`,
//!   `A = a₀₂ + a₀₃ + a₁₂ + a₁₃` (the mass matrix's entries above the diagonal),
//!   `B₀ = b₀ + b₁`, `B₁ = b₂ + b₃`;
//! - `f₀ = −u_h − A' sin d ṡ² − R (B₀ sin p ṗ² + B₁ sin s ṡ²) − g B₀ sin(p − ε) −
//!   g m R sin ε`, `f₁ = u_h + A'' sin d ṗ² − g B₁ sin(s − ε)`, with `A'`, `A''` the
//!   same sums of the bias rows 0–1 and 2–3;
//! - the stop torques are the residuals of rows 1 (stance knee) and 2 (swing knee) of
//!   the full equations, the ground force the linear momentum balance, both with
//!   `q̈₀ = q̈₁ = p̈`, `q̈₂ = q̈₃ = s̈`.
//!
//! Every value is the 4-coordinate one up to rounding: the model is the same, only the
//! order of the arithmetic differs (the tests below hold the two to 1e-12 relative).

use super::{Accelerations, JointTorques, Trig};
use crate::model::Model;

/// Whether a state is the compass walker's: each leg's thigh and shank with one sine,
/// one cosine and one rate, bit for bit (what the reduced solve keeps once they are;
/// the dynamics see the angles through their sines and cosines only).
#[inline]
pub(crate) fn is_compass_state(t: &Trig, qd: &[f64; 4]) -> bool {
    let same = |x: f64, y: f64| x.to_bits() == y.to_bits();
    same(t.s[0], t.s[1])
        && same(t.c[0], t.c[1])
        && same(t.s[2], t.s[3])
        && same(t.c[2], t.c[3])
        && same(qd[0], qd[1])
        && same(qd[2], qd[3])
}

impl Model {
    /// The dynamics with both knees locked at a compass state ([`is_compass_state`]):
    /// q̈ (`full`: with the stop torques and the ground force too, else those 0).
    /// `None` if the 2×2 mass matrix is not positive definite (the pivot test of the
    /// reduced Cholesky solve).
    // Not inlined: the knee-free walker's solve stays as lean as without this path.
    #[inline(never)]
    pub(crate) fn compass_accelerations(
        &self,
        t: &Trig,
        qd: &[f64; 4],
        u: &JointTorques,
        full: bool,
    ) -> Option<Accelerations> {
        let k = &self.compass;
        let (r, g) = (self.radius, self.gravity);
        let (ce, se) = (self.cos_slope, self.sin_slope);
        let (sp, cp, ss, cs) = (t.s[0], t.c[0], t.s[2], t.c[2]);
        let (sd, cd) = (sp * cs - cp * ss, cp * cs + sp * ss);
        let (vp, vs) = (qd[0], qd[2]);
        let (wp, ws) = (vp * vp, vs * vs);
        let gp = g * (sp * ce - cp * se);
        let gs = g * (ss * ce - cs * se);
        let m00 = k.k0 - 2.0 * r * k.b0 * cp;
        let m01 = k.a_m * cd - r * k.b1 * cs;
        let m11 = k.k1;
        let f0 = -u.hip
            - k.a_h0 * sd * ws
            - r * (k.b0 * sp * wp + k.b1 * ss * ws)
            - k.b0 * gp
            - g * self.total_mass * r * se;
        let f1 = u.hip + k.a_h1 * sd * wp - k.b1 * gs;
        // Cramer's rule; the pivot test of the Cholesky solve (the Schur complement
        // det/M₀₀ against the larger diagonal entry).
        let det = m00 * m11 - m01 * m01;
        let scale = m00.abs().max(m11.abs());
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if !(m00 > 1e-14 * scale) || !(det > 1e-14 * scale * m00) {
            return None;
        }
        let inv = 1.0 / det;
        let ap = (m11 * f0 - m01 * f1) * inv;
        let as_ = (m00 * f1 - m01 * f0) * inv;
        let qdd = [ap, ap, as_, as_];
        if !full {
            return Some(Accelerations {
                qdd,
                stance_stop_torque: 0.0,
                swing_stop_torque: 0.0,
                normal_force: 0.0,
                tangential_force: 0.0,
            });
        }
        let (a, b) = (&self.a, &self.b);
        let qu = u.generalized();
        // Row 1 (stance thigh) and row 2 (swing thigh) of M q̈ − f.
        let stance_stop_torque = (a[0][1] - r * b[1] * cp + a[1][1] + self.inertia[1]) * ap
            + (a[1][2] + a[1][3]) * cd * as_
            - (qu[1] - (a[1][2] + a[1][3]) * sd * ws - b[1] * gp);
        let swing_stop_torque = ((a[0][2] + a[1][2]) * cd - r * b[2] * cs) * ap
            + (a[2][2] + self.inertia[2] + a[2][3]) * as_
            - (qu[2] + (a[2][0] + a[2][1]) * sd * wp - b[2] * gs);
        let ay = k.b0 * (sp * ap + cp * wp) + k.b1 * (ss * as_ + cs * ws);
        let ax =
            -self.total_mass * r * ap + k.b0 * (cp * ap - sp * wp) + k.b1 * (cs * as_ - ss * ws);
        let mg = self.total_mass * g;
        Some(Accelerations {
            qdd,
            stance_stop_torque,
            swing_stop_torque,
            normal_force: ay + mg * ce,
            tangential_force: ax - mg * se,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::is_compass_state;
    use crate::dynamics::{JointTorques, Locks, Trig};
    use crate::params::{ModelParams, Variant};
    use proptest::prelude::*;

    proptest! {
        /// At compass states the closed form gives the 4×4 reduced solve's
        /// accelerations, stop torques and ground force to 1e-12 of their scale, for
        /// both variants' parameters and random torques.
        #[test]
        fn closed_form_matches_the_reduced_solve(
            p in -1.2f64..1.2, s in -1.2f64..1.2, vp in -5.0f64..5.0, vs in -5.0f64..5.0,
            u in proptest::array::uniform3(-5.0f64..5.0), free in any::<bool>(),
        ) {
            let variant = if free { Variant::KneeFree } else { Variant::KneeLocked };
            let model = ModelParams::default().check(variant).unwrap();
            let (q, qd) = ([p, p, s, s], [vp, vp, vs, vs]);
            let u = JointTorques { hip: u[0], stance_knee: u[1], swing_knee: u[2] };
            let t = Trig::new(&q);
            prop_assert!(is_compass_state(&t, &qd));
            let c = model.compass_accelerations(&t, &qd, &u, true).unwrap();
            let r = model.reduced_accelerations(&t, &qd, &u, Locks::BOTH).unwrap();
            let close = |x: f64, y: f64, scale: f64| (x - y).abs() <= 1e-12 * scale.max(1.0);
            let acc_scale = r.qdd.iter().fold(0.0f64, |m, a| m.max(a.abs()));
            for i in 0..4 {
                prop_assert!(close(c.qdd[i], r.qdd[i], acc_scale), "q̈{i}: {} vs {}", c.qdd[i], r.qdd[i]);
            }
            let force_scale = model.total_mass() * 9.81 * (1.0 + acc_scale);
            for (x, y) in [
                (c.stance_stop_torque, r.stance_stop_torque),
                (c.swing_stop_torque, r.swing_stop_torque),
                (c.normal_force, r.normal_force),
                (c.tangential_force, r.tangential_force),
            ] {
                prop_assert!(close(x, y, force_scale), "{x} vs {y}");
            }
            // The q̈-only form is the full one's q̈, bit for bit (the right-hand side and
            // the stage samples must agree).
            let q_only = model.compass_accelerations(&t, &qd, &u, false).unwrap();
            prop_assert_eq!(q_only.qdd.map(f64::to_bits), c.qdd.map(f64::to_bits));
        }
    }

    /// A leg whose thigh and shank differ in angle or rate is not a compass state (the
    /// 4×4 solve is used).
    #[test]
    fn unequal_thigh_and_shank_are_not_a_compass_state() {
        let t = Trig::new(&[0.2, 0.2, -0.1, -0.1]);
        assert!(is_compass_state(&t, &[1.0, 1.0, -2.0, -2.0]));
        assert!(!is_compass_state(&t, &[1.0, 1.0 + 1e-15, -2.0, -2.0]));
        assert!(!is_compass_state(
            &Trig::new(&[0.2, 0.2, -0.1, -0.1 + 1e-15]),
            &[1.0, 1.0, -2.0, -2.0]
        ));
    }
}
