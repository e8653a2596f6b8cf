//! A cheaper bound on the rate of change of the stance foot's normal force when both
//! knees are locked and the step's path keeps each leg's thigh and shank at one angle
//! (the knee-locked walker, whose reduced solve gives them the same acceleration bit for
//! bit: [`crate::integrate::StepRegion::tied`]).
//!
//! On such a path the chain is the rolling-foot compass walker of two coordinates, the
//! stance leg's angle `p` (components 0 and 1) and the swing leg's `s` (2 and 3). Its
//! 2×2 mass matrix and forces are the reductions of the 4×4 ones of
//! [`crate::dynamics`] with `φ₀ = φ₁ = p`, `φ₂ = φ₃ = s` (the sines of the differences
//! within a leg vanish, their cosines are 1):
//!
//! - `M₀₀ = K₀ − 2R B₀ cos p`, `M₀₁ = A cos(p − s) − R B₁ cos s`, `M₁₁ = K₁`, with
//!   `K₀ = a₀₀ + I₀ + a₁₁ + I₁ + 2a₀₁ + mR²`, `K₁ = a₂₂ + I₂ + a₃₃ + I₃ + 2a₂₃`,
//!   `A = a₀₂ + a₀₃ + a₁₂ + a₁₃`, `B₀ = b₀ + b₁`, `B₁ = b₂ + b₃`;
//! - `f₀ = −u_h − A' sin(p − s) ṡ² − R (B₀ sin p ṗ² + B₁ sin s ṡ²) − g B₀ sin(p − ε) −
//!   g m R sin ε`, `f₁ = u_h + A'' sin(p − s) ṗ² − g B₁ sin(s − ε)` (`A'`, `A''` the same
//!   sums of the bias coefficients, rows 0–1 and 2–3);
//! - the normal force `λ = B₀ (sin p p̈ + cos p ṗ²) + B₁ (sin s s̈ + cos s ṡ²) + m g cos ε`.
//!
//! Along a path in the box with `|p'| ≤ r_p`, … the rate is at most
//! `Σ_x sup|∂λ/∂x|·r_x` over `x ∈ {p, s, ṗ, ṡ}`, with `∂λ/∂x` its explicit part plus
//! `ρ·(∂f/∂x − (∂M/∂x)(p̈, s̈))`, `ρ = (B₀ sin p, B₁ sin s) M⁻¹`, enclosed by the
//! interval arithmetic of [`crate::interval`] (the inverse as in
//! [`crate::force_rates`]: around the midpoint's inverse, the rest by its norm). Four
//! coordinates instead of eight and 2×2 matrices instead of 4×4: about a fifth of the
//! general bound's work, and tighter (the thigh's and the shank's partials are summed
//! before their magnitude is taken).

use crate::dynamics::JointTorques;
use crate::interval::{Iv, taylor_sin_cos};
use crate::model::Model;

type M2 = [[Iv; 2]; 2];

/// The enclosure of the inverse of every matrix in the interval matrix `m` (see
/// [`crate::force_rates`]'s projector): `None` if the midpoint is singular or the box
/// too wide (`‖I − C·M‖∞ ≥ 1/2`).
fn enclose_inverse(m: &M2) -> Option<M2> {
    let (a, b, c, d) = (m[0][0].mid(), m[0][1].mid(), m[1][0].mid(), m[1][1].mid());
    let det = a * d - b * c;
    // Written negated on purpose: a NaN must also give no enclosure.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    if !(det.abs() > 0.0) {
        return None;
    }
    // Any approximation of the midpoint's inverse serves (the enclosure checks it).
    let ci = [[d / det, -b / det], [-c / det, a / det]];
    let mut ee = [[Iv::ZERO; 2]; 2];
    let (mut e, mut norm_c) = (0.0f64, 0.0f64);
    for i in 0..2 {
        let (mut row_e, mut row_c) = (0.0, 0.0);
        for j in 0..2 {
            let x = Iv::point(if i == j { 1.0 } else { 0.0 })
                .sub(m[0][j].scale(ci[i][0]))
                .sub(m[1][j].scale(ci[i][1]));
            ee[i][j] = x;
            row_e += x.mag();
            row_c += ci[i][j].abs();
        }
        e = e.max(row_e);
        norm_c = norm_c.max(row_c);
    }
    let e = e * (1.0 + 1e-12);
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    if !(e < 0.5) || !norm_c.is_finite() {
        return None;
    }
    let rest = norm_c * e * e / (1.0 - e) * (1.0 + 1e-12);
    let mut inv = [[Iv::ZERO; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            inv[i][j] = Iv::point(ci[i][j])
                .widen(rest)
                .add(ee[i][0].scale(ci[0][j]))
                .add(ee[i][1].scale(ci[1][j]));
        }
    }
    Some(inv)
}

/// `m · x` for a 2×2 interval matrix.
fn mul2(m: &M2, x: [Iv; 2]) -> [Iv; 2] {
    [
        m[0][0].mul(x[0]).add(m[0][1].mul(x[1])),
        m[1][0].mul(x[0]).add(m[1][1].mul(x[1])),
    ]
}

/// `a·b` of two interval 2-vectors.
fn dot2(a: [Iv; 2], b: [Iv; 2]) -> Iv {
    a[0].mul(b[0]).add(a[1].mul(b[1]))
}

/// The compass walker's constants (see the module documentation).
struct Compass {
    k0: f64,
    k1: f64,
    /// `A` of the mass matrix (entries above the diagonal, as `Model::mass_matrix` reads
    /// them), `A'` and `A''` of the bias rows.
    a_m: f64,
    a_h0: f64,
    a_h1: f64,
    b0: f64,
    b1: f64,
}

impl Compass {
    fn of(model: &Model) -> Compass {
        let (a, i) = (&model.a, &model.inertia);
        let r = model.radius;
        Compass {
            k0: a[0][0] + i[0] + a[1][1] + i[1] + 2.0 * a[0][1] + model.total_mass * r * r,
            k1: a[2][2] + i[2] + a[3][3] + i[3] + 2.0 * a[2][3],
            a_m: a[0][2] + a[0][3] + a[1][2] + a[1][3],
            a_h0: a[0][2] + a[0][3] + a[1][2] + a[1][3],
            a_h1: a[2][0] + a[2][1] + a[3][0] + a[3][1],
            b0: model.b[0] + model.b[1],
            b1: model.b[2] + model.b[3],
        }
    }
}

impl Model {
    /// A bound on `|dλ/dt|` of the normal force over the box `lo ≤ (q, q̇) ≤ hi` for paths
    /// with `|(q, q̇)'| ≤ rate` on which `q₁ = q₀`, `q₃ = q₂`, `q̇₁ = q̇₀`, `q̇₃ = q̇₂`
    /// throughout, both knees locked and the torques `u` constant (see the module
    /// documentation); `f64::INFINITY` if none could be proven.
    pub(crate) fn locked_normal_force_rate(
        &self,
        lo: &[f64; 8],
        hi: &[f64; 8],
        rate: &[f64; 8],
        u: &JointTorques,
    ) -> f64 {
        if !(lo.iter().chain(hi).chain(rate).all(|x| x.is_finite())) {
            return f64::INFINITY;
        }
        let k = Compass::of(self);
        let (r, g) = (self.radius, self.gravity);
        let (ce, se) = (self.cos_slope, self.sin_slope);
        let p = Iv::hull(lo[0], hi[0]);
        let s = Iv::hull(lo[2], hi[2]);
        let vp = Iv::hull(lo[4], hi[4]);
        let vs = Iv::hull(lo[6], hi[6]);
        let (msp, mcp) = libm::sincos(p.mid());
        let (mss, mcs) = libm::sincos(s.mid());
        let (sp, cp) = taylor_sin_cos(msp, mcp, p.rad(), 1.2e-16);
        let (ss, cs) = taylor_sin_cos(mss, mcs, s.rad(), 1.2e-16);
        // p − s lies within r_p + r_s of the exact difference of the midpoints; its sine
        // and cosine by the difference formulas (within 1.2e-15, as in `BoxTrig::new`).
        let rd = (p.rad() + s.rad()) * (1.0 + 4.0 * f64::EPSILON);
        let (sd, cd) = taylor_sin_cos(msp * mcs - mcp * mss, mcp * mcs + msp * mss, rd, 1.2e-15);
        let (wp, ws) = (vp.sqr(), vs.sqr());
        let uh = u.hip;
        // The mass matrix and the forces over the box.
        let m01 = cd.scale(k.a_m).sub(cs.scale(r * k.b1));
        let m = [
            [Iv::point(k.k0).sub(cp.scale(2.0 * r * k.b0)), m01],
            [m01, Iv::point(k.k1)],
        ];
        let Some(inv) = enclose_inverse(&m) else {
            return f64::INFINITY;
        };
        let f0 = Iv::point(-uh)
            .sub(sd.mul(ws).scale(k.a_h0))
            .sub(sp.mul(wp).scale(r * k.b0))
            .sub(ss.mul(ws).scale(r * k.b1))
            .sub(sp.scale(ce).sub(cp.scale(se)).scale(g * k.b0))
            .sub(Iv::point(g * self.total_mass * r * se));
        let f1 = Iv::point(uh)
            .add(sd.mul(wp).scale(k.a_h1))
            .sub(ss.scale(ce).sub(cs.scale(se)).scale(g * k.b1));
        let acc = mul2(&inv, [f0, f1]);
        // ρ = (B₀ sin p, B₁ sin s) M⁻¹ (M symmetric: M⁻¹ᵀ = M⁻¹ for every point, and the
        // enclosure of the transpose is the transpose of the enclosure).
        let lead = [sp.scale(k.b0), ss.scale(k.b1)];
        let rho = [
            dot2(lead, [inv[0][0], inv[1][0]]),
            dot2(lead, [inv[0][1], inv[1][1]]),
        ];
        // z = ∂f/∂x − (∂M/∂x)·acc for x = p, s, ṗ, ṡ.
        let sd_a = sd.scale(k.a_m);
        let z_p = {
            let dm00 = sp.scale(2.0 * r * k.b0);
            let dm01 = sd_a.scale(-1.0);
            let df0 = ZERO_IV
                .sub(cd.mul(ws).scale(k.a_h0))
                .sub(cp.mul(wp).scale(r * k.b0))
                .sub(cp.scale(ce).add(sp.scale(se)).scale(g * k.b0));
            let df1 = cd.mul(wp).scale(k.a_h1);
            [
                df0.sub(dm00.mul(acc[0])).sub(dm01.mul(acc[1])),
                df1.sub(dm01.mul(acc[0])),
            ]
        };
        let z_s = {
            let dm01 = sd_a.add(ss.scale(r * k.b1));
            let df0 = cd.mul(ws).scale(k.a_h0).sub(cs.mul(ws).scale(r * k.b1));
            let df1 = ZERO_IV
                .sub(cd.mul(wp).scale(k.a_h1))
                .sub(cs.scale(ce).add(ss.scale(se)).scale(g * k.b1));
            [df0.sub(dm01.mul(acc[1])), df1.sub(dm01.mul(acc[0]))]
        };
        let z_vp = [
            sp.mul(vp).scale(-2.0 * r * k.b0),
            sd.mul(vp).scale(2.0 * k.a_h1),
        ];
        let z_vs = [
            sd.mul(vs)
                .scale(-2.0 * k.a_h0)
                .sub(ss.mul(vs).scale(2.0 * r * k.b1)),
            ZERO_IV,
        ];
        // The explicit parts: B₀ (cos p p̈ − sin p ṗ²) by p, B₁ (cos s s̈ − sin s ṡ²) by s,
        // 2 B₀ cos p ṗ by ṗ, 2 B₁ cos s ṡ by ṡ.
        let own_p = cp.mul(acc[0]).sub(sp.mul(wp)).scale(k.b0);
        let own_s = cs.mul(acc[1]).sub(ss.mul(ws)).scale(k.b1);
        let own_vp = cp.mul(vp).scale(2.0 * k.b0);
        let own_vs = cs.mul(vs).scale(2.0 * k.b1);
        let bound = own_p.add(dot2(rho, z_p)).mag() * rate[0]
            + own_s.add(dot2(rho, z_s)).mag() * rate[2]
            + own_vp.add(dot2(rho, z_vp)).mag() * rate[4]
            + own_vs.add(dot2(rho, z_vs)).mag() * rate[6];
        if bound.is_finite() {
            bound * (1.0 + 1e-9)
        } else {
            f64::INFINITY
        }
    }
}

const ZERO_IV: Iv = Iv::ZERO;

#[cfg(test)]
mod tests {
    use crate::dynamics::{JointTorques, Locks};
    use crate::params::{ModelParams, Variant};
    use proptest::prelude::*;

    /// A state with each leg's thigh and shank at one angle and rate.
    fn tied(p: f64, s: f64, vp: f64, vs: f64) -> [f64; 8] {
        [p, p, s, s, vp, vp, vs, vs]
    }

    fn normal_force(model: &crate::model::Model, y: &[f64; 8], u: &JointTorques) -> f64 {
        let (q, qd) = ([y[0], y[1], y[2], y[3]], [y[4], y[5], y[6], y[7]]);
        model
            .accelerations(&q, &qd, u, Locks::BOTH)
            .unwrap()
            .normal_force
    }

    /// The box and rates of the straight path from `ya` to `ya + h·(v, acc)`.
    fn straight(ya: [f64; 4], d: [f64; 4], h: f64) -> ([f64; 8], [f64; 8], [f64; 8]) {
        let (a, b) = (
            tied(ya[0], ya[1], ya[2], ya[3]),
            tied(
                ya[0] + h * d[0],
                ya[1] + h * d[1],
                ya[2] + h * d[2],
                ya[3] + h * d[3],
            ),
        );
        let lo = std::array::from_fn(|k| a[k].min(b[k]));
        let hi = std::array::from_fn(|k| a[k].max(b[k]));
        let r = tied(d[0].abs(), d[1].abs(), d[2].abs(), d[3].abs());
        (lo, hi, r)
    }

    proptest! {
        /// Along straight tied paths the normal force of the 4-coordinate solve (both
        /// knees locked) changes no faster than the compass bound says (difference
        /// quotients over 400 pieces), for both variants' parameters and random
        /// constant torques; and the bound is never above the general 4×4 bound by more
        /// than rounding (it bounds the same function over fewer paths).
        #[test]
        fn compass_bound_holds_along_tied_paths(
            y0 in proptest::array::uniform4(-0.8f64..0.8),
            v in proptest::array::uniform2(-4.0f64..4.0),
            qd0 in proptest::array::uniform2(-4.0f64..4.0),
            acc in proptest::array::uniform2(-60.0f64..60.0),
            h in 1e-3f64..0.08, u in proptest::array::uniform3(-3.0f64..3.0),
            free in any::<bool>(),
        ) {
            let variant = if free { Variant::KneeFree } else { Variant::KneeLocked };
            let model = ModelParams::default().check(variant).unwrap();
            let u = JointTorques { hip: u[0], stance_knee: u[1], swing_knee: u[2] };
            let start = [y0[0], y0[2], qd0[0], qd0[1]];
            let d = [v[0], v[1], acc[0], acc[1]];
            let (lo, hi, rate) = straight(start, d, h);
            let bound = model.locked_normal_force_rate(&lo, &hi, &rate, &u);
            let general = model
                .force_rate_bounds(&lo, &hi, &rate, &u, (Locks::BOTH, Locks::NONE))
                .normal_force;
            // Not vacuous: a box of a step up to 20 ms always gets a bound.
            if h <= 0.02 {
                prop_assert!(bound.is_finite(), "no bound on a {h} s box");
            }
            if general.is_finite() {
                prop_assert!(bound <= general * (1.0 + 1e-6), "compass {bound} > general {general}");
            }
            let at = |x: f64| tied(start[0] + x * d[0], start[1] + x * d[1], start[2] + x * d[2], start[3] + x * d[3]);
            let n = 400;
            let ds = h / f64::from(n);
            let mut prev = normal_force(&model, &at(0.0), &u);
            for k in 1..=n {
                let g = normal_force(&model, &at(h * f64::from(k) / f64::from(n)), &u);
                let slope = (g - prev).abs() / ds;
                prop_assert!(slope <= bound * (1.0 + 1e-9) + 1e-9, "slope {slope} > bound {bound}");
                prev = g;
            }
        }
    }

    /// Not vacuous: on the knee-locked walker's stance-like state and a 40 ms box the
    /// bound is finite and within a small factor of the chord slope.
    #[test]
    fn a_walking_box_gives_a_tight_bound() {
        let model = ModelParams::default().check(Variant::KneeLocked).unwrap();
        let u = JointTorques::ZERO;
        let (start, d, h) = ([0.2, -0.25, -1.1, 0.9], [-1.1, 0.9, 0.5, -6.0], 0.04);
        let (lo, hi, rate) = straight(start, d, h);
        let bound = model.locked_normal_force_rate(&lo, &hi, &rate, &u);
        let a = tied(start[0], start[1], start[2], start[3]);
        let b = tied(
            start[0] + h * d[0],
            start[1] + h * d[1],
            start[2] + h * d[2],
            start[3] + h * d[3],
        );
        let slope = (normal_force(&model, &b, &u) - normal_force(&model, &a, &u)).abs() / h;
        assert!(bound.is_finite() && bound >= slope, "{bound} vs {slope}");
        assert!(bound < 20.0 * slope.max(1.0), "{bound} vs {slope}");
    }

    /// A non-finite box gives no bound.
    #[test]
    fn non_finite_input_gives_no_bound() {
        let model = ModelParams::default().check(Variant::KneeLocked).unwrap();
        let mut lo = [0.0; 8];
        lo[3] = f64::NAN;
        let b = model.locked_normal_force_rate(&lo, &[0.1; 8], &[1.0; 8], &JointTorques::ZERO);
        assert!(b.is_infinite());
    }
}
