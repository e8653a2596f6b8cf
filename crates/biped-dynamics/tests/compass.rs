//! The knee-locked model against an independently derived closed-form 2-DOF round-foot
//! compass walker (test 3, optional part).
//!
//! Straight rigid legs at angles a (stance) and b (swing), e(φ) = (sin φ, −cos φ) from
//! hip to foot. Each leg lumps thigh, shank and foot: mass m_l, centre of mass l_c below
//! the hip, inertia I_l about it. The stance foot's arc centre C rolls: C = (x₀ − R a, R),
//! so the stance leg turns about the contact P, and a point at distance d above C on the
//! stance leg moves with speed ȧ·√ρ(d), ρ(d) = R² + d² + 2Rd cos a (its squared distance
//! from P). With d_H = L − R (C to hip) and d_st = d_H − l_c (C to the stance leg's centre):
//!
//! M_aa = (m_H + m_l) ρ(d_H) + m_l ρ(d_st) + I_l,  M_bb = m_l l_c² + I_l,
//! M_ab = −m_l l_c (R cos b + d_H cos(a − b)),
//!
//! h_a = ½ ∂_a M_aa ȧ² + ∂_b M_ab ḃ²,  h_b = ∂_a M_ab ȧ²,
//! with ∂_a M_aa = −2R sin a·K₁, K₁ = (m_H + m_l) d_H + m_l d_st,
//! ∂_a M_ab = m_l l_c d_H sin(a − b), ∂_b M_ab = m_l l_c (R sin b − d_H sin(a − b)),
//!
//! G_a = g m R sin ε − g K₁ sin(a − ε),  G_b = g m_l l_c sin(b − ε),  Q = (−u_h, u_h).
//!
//! With R = 0, I_l = 0 this is the classic point-foot compass gait (Goswami et al.,
//! Drake's `CompassGait`): M_aa = (m_H + m_l) L² + m_l (L − l_c)², M_ab = −m_l l_c L cos(a − b).

use approx::assert_relative_eq;
use biped_dynamics::{JointTorques, Locks, Model, ModelParams, PointFootCompass, Variant};
use proptest::prelude::*;

struct Compass {
    m_h: f64,
    m_l: f64,
    m: f64,
    l_c: f64,
    i_l: f64,
    r: f64,
    d_h: f64,
    d_st: f64,
    g: f64,
    eps: f64,
}

impl Compass {
    fn new(p: &ModelParams) -> Compass {
        let (lt, ls) = (p.thigh.length, p.shank.length);
        let l = lt + ls;
        let m_l = p.thigh.mass + p.shank.mass + p.foot.mass;
        let l_c =
            (p.thigh.mass * p.thigh.com + p.shank.mass * (lt + p.shank.com) + p.foot.mass * l)
                / m_l;
        let i_l = p.thigh.inertia
            + p.thigh.mass * (p.thigh.com - l_c).powi(2)
            + p.shank.inertia
            + p.shank.mass * (lt + p.shank.com - l_c).powi(2)
            + p.foot.mass * (l - l_c).powi(2);
        let r = p.foot.radius;
        Compass {
            m_h: p.hip_mass,
            m_l,
            m: p.hip_mass + 2.0 * m_l,
            l_c,
            i_l,
            r,
            d_h: l - r,
            d_st: l - r - l_c,
            g: p.gravity,
            eps: p.slope,
        }
    }

    fn rho(&self, d: f64, a: f64) -> f64 {
        self.r * self.r + d * d + 2.0 * self.r * d * a.cos()
    }

    fn mass(&self, a: f64, b: f64) -> [[f64; 2]; 2] {
        let maa = (self.m_h + self.m_l) * self.rho(self.d_h, a)
            + self.m_l * self.rho(self.d_st, a)
            + self.i_l;
        let mbb = self.m_l * self.l_c * self.l_c + self.i_l;
        let mab = -self.m_l * self.l_c * (self.r * b.cos() + self.d_h * (a - b).cos());
        [[maa, mab], [mab, mbb]]
    }

    fn k1(&self) -> f64 {
        (self.m_h + self.m_l) * self.d_h + self.m_l * self.d_st
    }

    /// (ä, b̈) under hip torque u_h.
    fn accelerations(&self, a: f64, b: f64, ad: f64, bd: f64, u_h: f64) -> [f64; 2] {
        let m = self.mass(a, b);
        let da_maa = -2.0 * self.r * a.sin() * self.k1();
        let da_mab = self.m_l * self.l_c * self.d_h * (a - b).sin();
        let db_mab = self.m_l * self.l_c * (self.r * b.sin() - self.d_h * (a - b).sin());
        let h = [0.5 * da_maa * ad * ad + db_mab * bd * bd, da_mab * ad * ad];
        let g = [
            self.g * self.m * self.r * self.eps.sin() - self.g * self.k1() * (a - self.eps).sin(),
            self.g * self.m_l * self.l_c * (b - self.eps).sin(),
        ];
        let f = [-u_h - h[0] - g[0], u_h - h[1] - g[1]];
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        [
            (m[1][1] * f[0] - m[0][1] * f[1]) / det,
            (m[0][0] * f[1] - m[1][0] * f[0]) / det,
        ]
    }

    fn kinetic(&self, a: f64, b: f64, ad: f64, bd: f64) -> f64 {
        let m = self.mass(a, b);
        0.5 * (m[0][0] * ad * ad + 2.0 * m[0][1] * ad * bd + m[1][1] * bd * bd)
    }

    /// V = −g·Σ m p with x_C = x₀ − R a.
    fn potential(&self, a: f64, b: f64, x0: f64) -> f64 {
        let xc = x0 - self.r * a;
        let sx = self.m * xc - self.k1() * a.sin() + self.m_l * self.l_c * b.sin();
        let sy = self.m * self.r + self.k1() * a.cos() - self.m_l * self.l_c * b.cos();
        -self.g * self.eps.sin() * sx + self.g * self.eps.cos() * sy
    }
}

fn check_against(p: ModelParams, a: f64, b: f64, ad: f64, bd: f64, u_h: f64) {
    let model: Model = p.check(Variant::KneeLocked).unwrap();
    let c = Compass::new(&p);
    let k0 = p.knee.min;
    let q = [a - k0, a, b, b - k0];
    let qd = [ad, ad, bd, bd];
    let u = JointTorques {
        hip: u_h,
        ..JointTorques::ZERO
    };
    let acc = model.accelerations(&q, &qd, &u, Locks::BOTH).unwrap();
    let mine = c.accelerations(a, b, ad, bd, u_h);
    // Both are closed-form; the difference is rounding in sums of ~10 terms of up to
    // ~1e2 rad/s²: relative 1e-11 with an absolute floor of 1e-10 rad/s².
    assert_relative_eq!(acc.qdd[0], mine[0], max_relative = 1e-11, epsilon = 1e-10);
    assert_relative_eq!(acc.qdd[1], mine[0], max_relative = 1e-11, epsilon = 1e-10);
    assert_relative_eq!(acc.qdd[2], mine[1], max_relative = 1e-11, epsilon = 1e-10);
    assert_relative_eq!(acc.qdd[3], mine[1], max_relative = 1e-11, epsilon = 1e-10);
    assert_relative_eq!(
        model.kinetic_energy(&q, &qd),
        c.kinetic(a, b, ad, bd),
        max_relative = 1e-12,
        epsilon = 1e-12
    );
    let x0 = 0.37;
    assert_relative_eq!(
        model.potential_energy(&q, x0 - p.foot.radius * q[0]),
        c.potential(a, b, x0),
        max_relative = 1e-12,
        epsilon = 1e-12
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The model's walker with both knees locked is the round-foot compass walker.
    #[test]
    fn locked_model_is_the_round_foot_compass_walker(
        a in -0.8f64..0.8, b in -0.8f64..0.8, ad in -3.0f64..3.0, bd in -3.0f64..3.0,
        u_h in -5.0f64..5.0,
    ) {
        check_against(ModelParams::default(), a, b, ad, bd, u_h);
    }

    /// The same on other parameters (steeper slope, heavier feet, off-centre masses),
    /// so that a coefficient that only happens to match at the defaults is caught.
    #[test]
    fn locked_model_matches_with_other_parameters(
        a in -0.8f64..0.8, b in -0.8f64..0.8, ad in -3.0f64..3.0, bd in -3.0f64..3.0,
        u_h in -5.0f64..5.0, r in 0.0f64..0.3, m_f in 0.0f64..0.5, c_t in 0.05f64..0.3,
        c_s in 0.05f64..0.3, slope in -0.2f64..0.2,
    ) {
        let mut p = ModelParams { slope, ..Default::default() };
        p.foot.radius = r;
        p.foot.mass = m_f;
        p.thigh.com = c_t;
        p.shank.com = c_s;
        p.shank.inertia = 0.002;
        check_against(p, a, b, ad, bd, u_h);
    }

    /// The point-foot compass gait of model §10 (massless shank, R = 0; here with the
    /// classic parameters of Goswami et al.: m_H = 10, m = 5, a = b = 0.5, l = 1).
    #[test]
    fn point_foot_compass_is_the_classic_compass_gait(
        a in -0.8f64..0.8, b in -0.8f64..0.8, ad in -3.0f64..3.0, bd in -3.0f64..3.0,
        u_h in -5.0f64..5.0,
    ) {
        let p = ModelParams::point_foot_compass(&PointFootCompass { leg_length: 1.0, hip_mass: 10.0, leg_mass: 5.0, com_from_hip: 0.5, leg_inertia: 0.0, gravity: 9.81, slope: 0.0524 });
        let c = Compass::new(&p);
        // The classic mass matrix, written out.
        let m = c.mass(a, b);
        assert_relative_eq!(m[0][0], (10.0 + 5.0) * 1.0 + 5.0 * 0.25, max_relative = 1e-14);
        assert_relative_eq!(m[1][1], 5.0 * 0.25, max_relative = 1e-14);
        assert_relative_eq!(m[0][1], -5.0 * 0.5 * (a - b).cos(), max_relative = 1e-14, epsilon = 1e-15);
        check_against(p, a, b, ad, bd, u_h);
    }
}
