//! Kinematics (documented in the crate docs, section "Kinematics").

use serde::{Deserialize, Serialize};

use crate::dynamics::Trig;
use crate::model::Model;

/// A point of the plane in slope coordinates \[m\] (x downhill along the surface, y up).
pub type Point = [f64; 2];

/// Positions of every named point of the walker.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Hip H.
    pub hip: Point,
    /// Stance knee.
    pub stance_knee: Point,
    /// Swing knee.
    pub swing_knee: Point,
    /// Stance ankle (end of the stance shank).
    pub stance_ankle: Point,
    /// Swing ankle.
    pub swing_ankle: Point,
    /// Stance foot's arc centre C_st (always at height R).
    pub stance_centre: Point,
    /// Swing foot's arc centre C_sw.
    pub swing_centre: Point,
    /// Stance contact point P on the ground, directly below C_st.
    pub contact: Point,
}

impl Model {
    /// Position of the point with chain coefficients `coeff`, the stance arc centre at
    /// global x = `centre_x`.
    pub(crate) fn point_at(&self, coeff: &[f64; 4], t: &Trig, centre_x: f64) -> Point {
        let mut p = [centre_x, self.radius];
        for i in 0..4 {
            p[0] += coeff[i] * t.s[i];
            p[1] -= coeff[i] * t.c[i];
        }
        p
    }

    /// Velocity of the point with chain coefficients `coeff` (rolling contact).
    pub(crate) fn velocity_at(&self, coeff: &[f64; 4], t: &Trig, qd: &[f64; 4]) -> Point {
        let mut v = [-self.radius * qd[0], 0.0];
        for i in 0..4 {
            v[0] += coeff[i] * t.c[i] * qd[i];
            v[1] += coeff[i] * t.s[i] * qd[i];
        }
        v
    }

    /// Every named point, with the stance foot's arc centre at global x = `centre_x`.
    pub fn pose(&self, q: &[f64; 4], centre_x: f64) -> Pose {
        let t = Trig::new(q);
        let p = self.params();
        let (r, ls, lt) = (self.radius, p.shank.length, p.thigh.length);
        let base = -(ls - r);
        let at = |c: [f64; 4]| self.point_at(&c, &t, centre_x);
        Pose {
            hip: at(self.hip),
            stance_knee: at([base, 0.0, 0.0, 0.0]),
            swing_knee: at([base, -lt, lt, 0.0]),
            stance_ankle: at([r, 0.0, 0.0, 0.0]),
            swing_ankle: at([base, -lt, lt, ls]),
            stance_centre: [centre_x, r],
            swing_centre: at(self.swing_centre),
            contact: [centre_x, 0.0],
        }
    }

    /// Hip velocity \[m/s\].
    pub fn hip_velocity(&self, q: &[f64; 4], qd: &[f64; 4]) -> Point {
        self.velocity_at(&self.hip, &Trig::new(q), qd)
    }

    /// Swing foot arc-centre velocity \[m/s\].
    pub fn swing_centre_velocity(&self, q: &[f64; 4], qd: &[f64; 4]) -> Point {
        self.velocity_at(&self.swing_centre, &Trig::new(q), qd)
    }

    /// Velocity of the swing foot's sole point directly below its arc centre (the
    /// material point that touches the ground at heel strike) \[m/s\].
    pub fn swing_contact_velocity(&self, q: &[f64; 4], qd: &[f64; 4]) -> Point {
        let v = self.swing_centre_velocity(q, qd);
        [v[0] + self.radius * qd[3], v[1]]
    }

    /// Hip height above the ground y(H) \[m\].
    pub fn hip_height(&self, q: &[f64; 4]) -> f64 {
        self.point_at(&self.hip, &Trig::new(q), 0.0)[1]
    }

    /// Swing foot clearance y(C_sw) − R \[m\]: zero when the sole touches the ground.
    pub fn swing_clearance(&self, q: &[f64; 4]) -> f64 {
        let mut y = 0.0;
        for i in 0..4 {
            y -= self.swing_centre[i] * libm::cos(q[i]);
        }
        y
    }

    /// Clearance, lead and hip height from precomputed sines and cosines.
    pub(crate) fn guard_geometry(&self, t: &Trig) -> (f64, f64, f64) {
        let (mut clearance, mut lead, mut hip) = (0.0, 0.0, self.radius);
        for i in 0..4 {
            clearance -= self.swing_centre[i] * t.c[i];
            lead += self.swing_centre[i] * t.s[i];
            hip -= self.hip[i] * t.c[i];
        }
        (clearance, lead, hip)
    }

    /// Bounds on |d/dt| of the swing clearance, the swing lead and the hip height along
    /// any path with every segment angle φᵢ in `[lo[i], hi[i]]` and `|φ̇ᵢ| ≤ rate[i]`:
    /// each is Σᵢ cᵢ·(sin or cos φᵢ)·φ̇ᵢ, bounded by Σᵢ |cᵢ|·max|sin or cos|·`rate[i]`.
    pub fn geometry_rate_bounds(&self, lo: &[f64; 4], hi: &[f64; 4], rate: &[f64; 4]) -> [f64; 3] {
        let mut b = [0.0; 3];
        let mut prev = (f64::NAN, f64::NAN, (0.0, 0.0));
        for i in 0..4 {
            // A locked knee's thigh and shank share their range (bit for bit): the same
            // bounds, computed once.
            let (s, c) =
                if prev.0.to_bits() == lo[i].to_bits() && prev.1.to_bits() == hi[i].to_bits() {
                    prev.2
                } else {
                    max_abs_sin_cos(lo[i], hi[i])
                };
            prev = (lo[i], hi[i], (s, c));
            b[0] += self.swing_centre[i].abs() * s * rate[i];
            b[1] += self.swing_centre[i].abs() * c * rate[i];
            b[2] += self.hip[i].abs() * s * rate[i];
        }
        b
    }

    /// Swing foot lead x(C_sw) − x(C_st) \[m\]: positive when the swing foot is ahead.
    pub fn swing_lead(&self, q: &[f64; 4]) -> f64 {
        let mut x = 0.0;
        for i in 0..4 {
            x += self.swing_centre[i] * libm::sin(q[i]);
        }
        x
    }

    /// Inter-thigh angle θ = φ_thigh,stance − φ_thigh,swing (model §3).
    pub fn theta(q: &[f64; 4]) -> f64 {
        q[1] - q[2]
    }

    /// Angular velocity of the body about the stance contact (model §6):
    /// ω = (r_y v_Hx − r_x v_Hy)/|r|², r = H − P. Positive moves downhill.
    pub fn omega(&self, q: &[f64; 4], qd: &[f64; 4]) -> f64 {
        let t = Trig::new(q);
        let h = self.point_at(&self.hip, &t, 0.0);
        let v = self.velocity_at(&self.hip, &t, qd);
        (h[1] * v[0] - h[0] * v[1]) / (h[0] * h[0] + h[1] * h[1])
    }
}

/// (max |sin x|, max |cos x|) over `[a, b]`: 1 where the interval holds a peak
/// (π/2 + kπ for the sine, kπ for the cosine) or is not finite, else the larger end
/// value (each is monotone between peaks), rounded up by 1e-12.
pub(crate) fn max_abs_sin_cos(a: f64, b: f64) -> (f64, f64) {
    use std::f64::consts::{FRAC_PI_2, PI};
    if !(a.is_finite() && b.is_finite()) || b - a >= PI {
        return (1.0, 1.0);
    }
    let holds_peak = |offset: f64| ((a - offset) / PI).ceil() * PI + offset <= b;
    let ((sa, ca), (sb, cb)) = (libm::sincos(a), libm::sincos(b));
    let end = |u: f64, v: f64| (u.abs().max(v.abs()) + 1e-12).min(1.0);
    (
        if holds_peak(FRAC_PI_2) {
            1.0
        } else {
            end(sa, sb)
        },
        if holds_peak(0.0) { 1.0 } else { end(ca, cb) },
    )
}

#[cfg(test)]
mod tests {
    use super::max_abs_sin_cos;
    use proptest::prelude::*;

    proptest! {
        /// The bounds hold at every point of the interval (sampled densely).
        #[test]
        fn sin_cos_bounds_hold(a in -7.0f64..7.0, w in 0.0f64..4.0) {
            let b = a + w;
            let (ms, mc) = max_abs_sin_cos(a, b);
            for k in 0..=400 {
                let x = a + w * f64::from(k) / 400.0;
                prop_assert!(x.sin().abs() <= ms + 1e-15);
                prop_assert!(x.cos().abs() <= mc + 1e-15);
            }
        }
    }
}
