//! Published numbers of the walkers this model family contains, each with its citation
//! and a tolerance justified by how the number was obtained, and the comparisons of the
//! model against them (parameters written in the model's §10 JSON format).
//!
//! | walker | what is compared | verdict (see each module) |
//! |---|---|---|
//! | [`garcia1998`] simplest walker | both fixed points, the stable one's eigenvalues | fixed points met; the published eigenvalues are off by 1.1e-3 (source), confirmed by an independent oracle |
//! | [`goswami1998`] compass gait | step period, half inter-leg angle, largest multiplier, first period doubling | met |
//! | [`hsu_chen2007`] point-foot kneed walker | fixed point, eigenvalues | fixed point off by 1e-3…2e-2: the source's forward-Euler integration (reproduced); eigenvalues not met (least-squares estimate in the source) |
//! | [`mcgeer1990`] kneed round-foot walker | multipliers | stable with the same structure, moduli not met (different heel-strike knee model, unrepresentable shank offset, secondary parameters) |
//!
//! Every comparison is a [`Comparison`]: `pass` is decided with the published tolerance,
//! never a widened one; where a value is not met the `note` says whether the model, the
//! convention or the source is at fault.

use biped_dynamics::{ModelParams, SimOptions, StanceLock, Variant};
use nalgebra::{Complex, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::AnalysisError;
use crate::fixed_point::{FixedPoint, NewtonSettings, find_fixed_point};
use crate::map::{Control, StrideMap, analysis_options};
use crate::section::SectionState;

/// A published value with its tolerance.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Published {
    /// What it is.
    pub quantity: &'static str,
    /// The value as published.
    pub value: f64,
    /// Accepted |ours − published|.
    pub tolerance: f64,
    /// Why this tolerance.
    pub justification: &'static str,
}

/// One comparison of the model with a published value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// Reference walker (module name).
    pub reference: String,
    /// Quantity.
    pub quantity: String,
    /// Published value.
    pub published: f64,
    /// This model's value.
    pub ours: f64,
    /// Accepted |ours − published|.
    pub tolerance: f64,
    /// |ours − published| ≤ tolerance.
    pub pass: bool,
    /// Explanation (convention used, and the cause when not met).
    pub note: String,
}

impl Comparison {
    fn new(reference: &str, p: &Published, ours: f64, note: impl Into<String>) -> Comparison {
        Comparison {
            reference: reference.into(),
            quantity: p.quantity.into(),
            published: p.value,
            ours,
            tolerance: p.tolerance,
            pass: (ours - p.value).abs() <= p.tolerance,
            note: note.into(),
        }
    }
}

/// Garcia, Chatterjee, Ruina & Coleman (1998), the simplest walking model.
///
/// **Model in model §10 form**: point feet (radius 0), hip mass 1, massless thigh and shank
/// (each half the unit leg), foot mass β at the ankle, g = l = 1, γ = 0.009, knee-locked.
/// The stall time is raised to 20 time units (a step lasts 3.88 √(l/g); the model's 3 s
/// would stop it). The reduced mass matrix needs β > 0; the walker's swing leg becomes
/// ill-conditioned as β → 0 (its inertia is β), so the map's noise grows like ε/β: at
/// β = 1e-7 Newton stops at a residual of 3e-10 (accepted as the noise floor).
///
/// **Convention**: Garcia's θ is the stance leg's angle from the slope normal at the start
/// of a step (after heel strike), positive with the stance foot ahead; with the model's
/// e(φ) = (sin φ, −cos φ) that is φ_st, so θ_G = θ_card/2 and θ̇_G = φ̇_st: section state
/// (2θ_G, θ̇_G, θ̇_G cos 2θ_G) in the β → 0 limit ([`garcia1998::to_section`]).
///
/// **Results** (crate tests): the fixed point converges linearly in β (θ* error
/// 1.5e-5, 1.5e-6, 1.5e-7 at β = 1e-4, 1e-5, 1e-6), so β = 1e-6 is small enough for
/// 1e-6 agreement. The published eigenvalues are *not* met: ours are
/// −0.190110 ± 0.557590i (β = 1e-6; Richardson error estimate 2e-6), Garcia's
/// −0.191209 ± 0.556334i. An independent oracle, [`garcia1998::limit_oracle`] (RK4 on
/// Garcia's own β = 0 equations, bisection on the collision, Newton with central
/// differences), reproduces Garcia's fixed point to 1e-10 but gives −0.190100 ± 0.557599i,
/// 1e-5 from ours: the source's eigenvalues carry an error of about 1e-3 (most likely from
/// its finite-difference Jacobian); the model is right.
pub mod garcia1998 {
    use super::*;

    /// Citation.
    pub const CITATION: &str = "M. Garcia, A. Chatterjee, A. Ruina, M. Coleman, \"The simplest walking model: stability, complexity, and scaling\", ASME J. Biomech. Eng. 120(2):281-288, 1998";
    /// Slope γ \[rad\].
    pub const SLOPE: f64 = 0.009;
    /// Foot mass β used for the comparison (see the module docs).
    pub const FOOT_MASS: f64 = 1e-6;

    const FP_JUST: &str = "the model's O(β) bias at β = 1e-6 (measured 1.5e-7 on the stable and 5.6e-7 on the unstable gait, linear in β) plus the map's 1e-10 noise: 1e-6 covers both";
    const EIG_JUST: &str = "our uncertainty: O(β) bias ~1e-5 at β = 1e-6 plus the Jacobian's Richardson error estimate 2e-6; the published 14 digits claim far more";

    /// Stable gait θ* \[rad\].
    pub const STABLE_THETA: Published = Published {
        quantity: "stable theta*",
        value: 0.20031090049483,
        tolerance: 1e-6,
        justification: FP_JUST,
    };
    /// Stable gait θ̇* \[rad/s\].
    pub const STABLE_THETA_DOT: Published = Published {
        quantity: "stable theta_dot*",
        value: -0.19983247291764,
        tolerance: 1e-6,
        justification: FP_JUST,
    };
    /// Real part of the stable gait's complex eigenvalue pair.
    pub const EIGEN_RE: Published = Published {
        quantity: "stable eigenvalue real part",
        value: -0.19120868949940,
        tolerance: 5e-5,
        justification: EIG_JUST,
    };
    /// |Imaginary part| of the pair.
    pub const EIGEN_IM: Published = Published {
        quantity: "stable eigenvalue |imaginary part|",
        value: 0.55633363687106,
        tolerance: 5e-5,
        justification: EIG_JUST,
    };
    /// Unstable gait θ* \[rad\].
    pub const UNSTABLE_THETA: Published = Published {
        quantity: "unstable theta*",
        value: 0.19393736960624,
        tolerance: 1e-6,
        justification: FP_JUST,
    };
    /// Unstable gait θ̇* \[rad/s\].
    pub const UNSTABLE_THETA_DOT: Published = Published {
        quantity: "unstable theta_dot*",
        value: -0.20386692731962,
        tolerance: 1e-6,
        justification: FP_JUST,
    };

    /// The walker in model §10 JSON (foot mass `beta`).
    pub fn json(beta: f64) -> String {
        format!(
            r#"{{"gravity": 1.0, "slope": {SLOPE:?}, "hip_mass": 1.0,
  "thigh": {{"length": 0.5, "mass": 0.0, "com": 0.25, "inertia": 0.0}},
  "shank": {{"length": 0.5, "mass": 0.0, "com": 0.25, "inertia": 0.0}},
  "foot": {{"radius": 0.0, "mass": {beta:e}}}}}"#
        )
    }

    /// The walker's parameters (foot mass `beta`).
    pub fn params(beta: f64) -> ModelParams {
        ModelParams::from_json_str(&json(beta)).expect("valid model-§10 JSON")
    }

    /// Simulator options: the analysis tolerances and a 20-unit stall time.
    pub fn options() -> SimOptions {
        SimOptions {
            stall_time: 20.0,
            ..analysis_options()
        }
    }

    /// The map of the walker with foot mass `beta`.
    pub fn map(beta: f64) -> Result<StrideMap, AnalysisError> {
        let model = params(beta).check(Variant::KneeLocked)?;
        StrideMap::with_options(model, Control::Passive, options())
    }

    /// Garcia's (θ, θ̇) at the start of a step as a model section state (β → 0 limit for
    /// the swing rate, φ̇_sw = θ̇ cos 2θ).
    pub fn to_section(theta: f64, theta_dot: f64) -> SectionState {
        Vector3::new(2.0 * theta, theta_dot, theta_dot * (2.0 * theta).cos())
    }

    /// Garcia's (θ, θ̇) of a model section state.
    pub fn from_section(x: &SectionState) -> (f64, f64) {
        (0.5 * x[0], x[1])
    }

    /// The stable (`stable = true`) or unstable gait of the walker with foot mass `beta`.
    pub fn fixed_point(beta: f64, stable: bool) -> Result<FixedPoint, AnalysisError> {
        let guess = if stable {
            to_section(STABLE_THETA.value, STABLE_THETA_DOT.value)
        } else {
            to_section(UNSTABLE_THETA.value, UNSTABLE_THETA_DOT.value)
        };
        let mut s = NewtonSettings::default();
        // The map is strongly curved (third derivatives ~1e3): h = 1e-5 balances
        // truncation (8e-6 at this h) against noise.
        s.jacobian.step = 1e-5;
        s.final_jacobian.step = 1e-5;
        find_fixed_point(&map(beta)?, &guess, 1, &s)
    }

    /// Result of the independent β = 0 oracle.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct Oracle {
        /// θ* \[rad\].
        pub theta: f64,
        /// θ̇* \[rad/s\].
        pub theta_dot: f64,
        /// The eigenvalue with positive imaginary part of the 2-D map (θ, θ̇).
        pub eigenvalue: Complex<f64>,
    }

    fn rhs(y: [f64; 4], g: f64) -> [f64; 4] {
        let thdd = (y[0] - g).sin();
        [
            y[1],
            thdd,
            y[3],
            thdd + y[2].sin() * (y[1] * y[1] - (y[0] - g).cos()),
        ]
    }

    fn rk4(y: [f64; 4], h: f64, g: f64) -> [f64; 4] {
        let add = |a: [f64; 4], b: [f64; 4], s: f64| {
            [
                a[0] + s * b[0],
                a[1] + s * b[1],
                a[2] + s * b[2],
                a[3] + s * b[3],
            ]
        };
        let k1 = rhs(y, g);
        let k2 = rhs(add(y, k1, h / 2.0), g);
        let k3 = rhs(add(y, k2, h / 2.0), g);
        let k4 = rhs(add(y, k3, h), g);
        let mut o = y;
        for i in 0..4 {
            o[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        o
    }

    /// Garcia's β = 0 stride map on (θ, θ̇): θ̈ = sin(θ − γ), φ̈ = θ̈ + sin φ (θ̇² − cos(θ − γ)),
    /// collision at φ − 2θ = 0 with θ < −0.05 (the mid-stance scuff ignored), then
    /// θ⁺ = −θ⁻, θ̇⁺ = cos(2θ⁻) θ̇⁻. RK4 with step `dt`, bisection on the last step.
    fn limit_map(x: [f64; 2], gamma: f64, dt: f64) -> Option<[f64; 2]> {
        let (th, thd) = (x[0], x[1]);
        let mut y = [th, thd, 2.0 * th, (1.0 - (2.0 * th).cos()) * thd];
        let mut t = 0.0;
        while t < 50.0 {
            let yn = rk4(y, dt, gamma);
            let g0 = y[2] - 2.0 * y[0];
            let g1 = yn[2] - 2.0 * yn[0];
            if t > 0.5 && yn[0] < -0.05 && (g1 < 0.0) != (g0 < 0.0) {
                let (mut a, mut b) = (0.0, dt);
                for _ in 0..100 {
                    let m = 0.5 * (a + b);
                    let ym = rk4(y, m, gamma);
                    if ((ym[2] - 2.0 * ym[0]) < 0.0) == (g0 < 0.0) {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                let ym = rk4(y, 0.5 * (a + b), gamma);
                return Some([-ym[0], (2.0 * ym[0]).cos() * ym[1]]);
            }
            y = yn;
            t += dt;
        }
        None
    }

    /// An independent oracle for the β → 0 limit (see the module docs): Garcia's own
    /// limit equations integrated by RK4 with step `dt` (1e-3 gives 1e-12), Newton from
    /// the published stable point, eigenvalues of the central-difference Jacobian
    /// (h = 1e-6). `None` if it does not converge.
    pub fn limit_oracle(gamma: f64, dt: f64) -> Option<Oracle> {
        let mut x = [STABLE_THETA.value, STABLE_THETA_DOT.value];
        for _ in 0..20 {
            let fx = limit_map(x, gamma, dt)?;
            let r = [fx[0] - x[0], fx[1] - x[1]];
            let h = 1e-6;
            let mut j = [[0.0; 2]; 2];
            for c in 0..2 {
                let (mut xp, mut xm) = (x, x);
                xp[c] += h;
                xm[c] -= h;
                let (a, b) = (limit_map(xp, gamma, dt)?, limit_map(xm, gamma, dt)?);
                for (row, jr) in j.iter_mut().enumerate() {
                    jr[c] = (a[row] - b[row]) / (2.0 * h);
                }
            }
            if r[0].abs().max(r[1].abs()) < 1e-13 {
                let tr = j[0][0] + j[1][1];
                let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
                let disc = tr * tr / 4.0 - det;
                let eigenvalue = if disc < 0.0 {
                    Complex::new(tr / 2.0, (-disc).sqrt())
                } else {
                    Complex::new(tr / 2.0 + disc.sqrt(), 0.0)
                };
                return Some(Oracle {
                    theta: x[0],
                    theta_dot: x[1],
                    eigenvalue,
                });
            }
            let a = [[j[0][0] - 1.0, j[0][1]], [j[1][0], j[1][1] - 1.0]];
            let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
            x[0] -= (a[1][1] * r[0] - a[0][1] * r[1]) / det;
            x[1] -= (-a[1][0] * r[0] + a[0][0] * r[1]) / det;
        }
        None
    }

    /// The comparisons at foot mass `beta`.
    pub fn compare(beta: f64) -> Result<Vec<Comparison>, AnalysisError> {
        let st = fixed_point(beta, true)?;
        let un = fixed_point(beta, false)?;
        let (th, thd) = from_section(&st.x());
        let (uth, uthd) = from_section(&un.x());
        let pair = st
            .multipliers
            .iter()
            .find(|m| m.im > 0.0)
            .map_or((f64::NAN, f64::NAN), |m| (m.re, m.im));
        let r = "garcia1998";
        let conv = format!("beta = {beta:e}; theta_G = theta_card/2, theta_dot_G = stance rate");
        let eig_note = "NOT MET (source): the independent beta = 0 oracle (limit_oracle) gives -0.190100 +/- 0.557599i, within 1e-5 of ours; the published pair is off by ~1.1e-3";
        Ok(vec![
            Comparison::new(r, &STABLE_THETA, th, conv.clone()),
            Comparison::new(r, &STABLE_THETA_DOT, thd, conv.clone()),
            Comparison::new(r, &EIGEN_RE, pair.0, eig_note),
            Comparison::new(r, &EIGEN_IM, pair.1, eig_note),
            Comparison::new(r, &UNSTABLE_THETA, uth, conv.clone()),
            Comparison::new(r, &UNSTABLE_THETA_DOT, uthd, conv),
        ])
    }
}

/// Goswami, Thuilot & Espiau, the compass-like biped (point masses m = 5 kg at a = b = 0.5 m
/// on each unit leg, hip mass m_H = 10 kg, g = 9.81 m/s²), at slope 0.0525 rad.
///
/// **Model in model §10 form**: point feet, the thigh (0.5 m) carries the leg's mass at its
/// distal end (b = 0.5 m from the hip), zero inertia, massless shank of 0.5 m, knee-locked.
///
/// **Convention**: the half inter-leg angle is θ*/2 (the source measures leg angles from
/// the vertical; their difference is the same); the step period is heel strike to heel
/// strike; the "largest multiplier" is the spectral radius of the one-step map.
///
/// **Results**: T = 0.73446 s, θ*/2 = 0.27127 rad, ρ = 0.5798 (complex pair
/// −0.2022 ± 0.5434i and 0.1314), period doubling at 4.39° (crate tests). Our T at g = 9.8
/// would be 0.73483 s: the last digit of the published 0.735 depends on the source's g.
pub mod goswami1998 {
    use super::*;

    /// Citation.
    pub const CITATION: &str = "A. Goswami, B. Thuilot, B. Espiau, \"A study of the passive gait of a compass-like biped robot: symmetry and chaos\", Int. J. Robotics Research 17(12):1282-1301, 1998 (and INRIA research report RR-2996, 1996)";
    /// Slope \[rad\] of the comparison (≈ 3°).
    pub const SLOPE: f64 = 0.0525;

    /// Step period \[s\].
    pub const STEP_PERIOD: Published = Published {
        quantity: "step period [s]",
        value: 0.735,
        tolerance: 1e-3,
        justification: "3 significant figures (+/-5e-4), plus the source's slope of 3 deg = 0.05236 rad against 0.0525 (dT/d slope = 0.8 s/rad: 1.2e-4) and its g (9.8 against 9.81 changes T by 3.7e-4)",
    };
    /// Half inter-leg angle at heel strike \[rad\].
    pub const HALF_INTERLEG: Published = Published {
        quantity: "half inter-leg angle [rad]",
        value: 0.271,
        tolerance: 7e-4,
        justification: "3 significant figures (+/-5e-4), plus the 3 deg against 0.0525 rad slope (d(theta/2)/d slope = 1.6: 2.2e-4)",
    };
    /// Largest multiplier of the one-step map.
    pub const LARGEST_MULTIPLIER: Published = Published {
        quantity: "largest |multiplier|",
        value: 0.58,
        tolerance: 5e-3,
        justification: "2 significant figures",
    };
    /// Slope of the first period doubling \[deg\].
    pub const FIRST_PERIOD_DOUBLING_DEG: Published = Published {
        quantity: "first period doubling [deg]",
        value: 4.37,
        tolerance: 0.05,
        justification: "stated as 'near 4.37 deg', read off a slope sweep whose resolution is not given: we allow half of a 0.1 deg sweep step",
    };

    /// The walker in model §10 JSON at `slope`.
    pub fn json(slope: f64) -> String {
        format!(
            r#"{{"gravity": 9.81, "slope": {slope:?}, "hip_mass": 10.0,
  "thigh": {{"length": 0.5, "mass": 5.0, "com": 0.5, "inertia": 0.0}},
  "shank": {{"length": 0.5, "mass": 0.0, "com": 0.25, "inertia": 0.0}},
  "foot": {{"radius": 0.0, "mass": 0.0}}}}"#
        )
    }

    /// Parameters at `slope`.
    pub fn params(slope: f64) -> ModelParams {
        ModelParams::from_json_str(&json(slope)).expect("valid model-§10 JSON")
    }

    /// Initial guess (the source's fixed point converted to the model's section).
    pub fn guess() -> SectionState {
        Vector3::new(0.542, -1.092, -0.377)
    }

    /// The period-1 gait at `slope`.
    pub fn fixed_point(slope: f64) -> Result<FixedPoint, AnalysisError> {
        let model = params(slope).check(Variant::KneeLocked)?;
        let map = StrideMap::new(model, Control::Passive);
        find_fixed_point(&map, &guess(), 1, &NewtonSettings::default())
    }

    /// The comparisons; `period_doubling_deg` is the located first period doubling (from
    /// [`crate::continuation::continuation`], which the caller runs, as it is the
    /// expensive part).
    pub fn compare(period_doubling_deg: Option<f64>) -> Result<Vec<Comparison>, AnalysisError> {
        let fp = fixed_point(SLOPE)?;
        let r = "goswami1998";
        let mut v = vec![
            Comparison::new(
                r,
                &STEP_PERIOD,
                fp.step_durations[0],
                "at g = 9.81; at g = 9.8 the same gait takes 0.73483 s",
            ),
            Comparison::new(r, &HALF_INTERLEG, 0.5 * fp.theta[0], "theta*/2"),
            Comparison::new(
                r,
                &LARGEST_MULTIPLIER,
                fp.spectral_radius,
                format!("stability: {:?}", fp.stability),
            ),
        ];
        if let Some(pd) = period_doubling_deg {
            v.push(Comparison::new(
                r,
                &FIRST_PERIOD_DOUBLING_DEG,
                pd,
                "located by regula falsi on the multiplier crossing -1",
            ));
        }
        Ok(v)
    }
}

/// Hsu Chen (2007), the point-foot kneed walker (knee strike, then heel strike).
///
/// **Parameters** (thesis Table 3.1; the thesis itself is not in the stored sources, the
/// values are as transcribed by the public implementation `hope-yao/Bipedal` (README),
/// which reproduces the thesis' fixed point): leg 1 m, shank a₁ = 0.375 (foot to centre of
/// mass), b₁ = 0.125 (centre to knee), thigh a₂ = 0.175 (knee to centre), b₂ = 0.325
/// (centre to hip), m_H = 0.5, m_t = 0.5, m_s = 0.05 kg, point masses, γ = 0.0504, g = 9.8
/// (as in the simulation code distributed with the model, Tedrake's `kneedCompassGait.m`,
/// whose own link ratios differ and do not reproduce the fixed point). In model §10 form:
/// thigh com 0.325 from the hip, shank com 0.125 from the knee, zero inertias, point feet
/// without mass, knee stops [0, 3] rad (the source has no flexion stop), knee-free with the
/// **bilateral** stance lock (the source's stance leg is one rigid link).
///
/// **Convention**: the source measures angles from the vertical; the inter-leg angle and
/// the rates are frame-independent, so the section state is (θ, q̇₁, q̇₂) directly.
///
/// **Results**: our fixed point (0.477171, −1.109022, −0.057119) misses the published
/// (0.4761, −1.1014, −0.0399) by 1.1e-3, 7.6e-3 and 1.7e-2. The cause is the **source's
/// integrator**: its code integrates by forward Euler with dt = 1e-3.
/// [`hsu_chen2007::euler_emulation`] integrates *this* model with that scheme and lands on
/// (0.47624, −1.10152, −0.03930), within 6.1e-4 of every published value, and converges to
/// our value as dt → 0 (dt = 1e-5: 0.47716, −1.10894, −0.05693). The published eigenvalues
/// 0.4053, −0.2129 ± 0.3454i (a least-squares fit in the source) are not met either: ours
/// are 0.3526 ± 0.5522i and 0.1438 (spectral radius 0.655 against 0.406), and the
/// Euler-emulated map gives 0.308 ± 0.552i, 0.150, so the discrepancy is in the source's
/// estimation, not in the model or the integrator. Both agree that the gait is stable.
pub mod hsu_chen2007 {
    use super::*;
    use biped_dynamics::{JointTorques, Locks, Model};

    /// Citation.
    pub const CITATION: &str = "V. F. Hsu Chen, \"Passive dynamic walking with knees: a point foot model\", M.Eng. thesis, MIT, 2007 (Table 3.1 as transcribed in github.com/hope-yao/Bipedal)";
    /// Slope \[rad\].
    pub const SLOPE: f64 = 0.0504;

    const FP_JUST: &str = "4 significant figures as published";
    /// Inter-leg angle θ* \[rad\].
    pub const THETA: Published = Published {
        quantity: "inter-leg angle theta* [rad]",
        value: 0.4761,
        tolerance: 1e-4,
        justification: FP_JUST,
    };
    /// Stance-leg rate \[rad/s\].
    pub const STANCE_RATE: Published = Published {
        quantity: "stance leg rate [rad/s]",
        value: -1.1014,
        tolerance: 1e-4,
        justification: FP_JUST,
    };
    /// Swing-thigh rate \[rad/s\].
    pub const SWING_RATE: Published = Published {
        quantity: "swing thigh rate [rad/s]",
        value: -0.0399,
        tolerance: 1e-4,
        justification: FP_JUST,
    };
    const EIG_JUST: &str = "least-squares estimate in the source: 0.05 ('expect loose agreement')";
    /// The real eigenvalue.
    pub const EIGEN_REAL: Published = Published {
        quantity: "real eigenvalue",
        value: 0.4053,
        tolerance: 0.05,
        justification: EIG_JUST,
    };
    /// Modulus of the complex pair −0.2129 ± 0.3454i.
    pub const EIGEN_PAIR_MODULUS: Published = Published {
        quantity: "complex pair modulus",
        value: 0.405_739,
        tolerance: 0.05,
        justification: EIG_JUST,
    };

    /// The walker in model §10 JSON.
    pub fn json() -> String {
        format!(
            r#"{{"gravity": 9.8, "slope": {SLOPE:?}, "hip_mass": 0.5,
  "thigh": {{"length": 0.5, "mass": 0.5, "com": 0.325, "inertia": 0.0}},
  "shank": {{"length": 0.5, "mass": 0.05, "com": 0.125, "inertia": 0.0}},
  "foot": {{"radius": 0.0, "mass": 0.0}},
  "knee": {{"min": 0.0, "max": 3.0}}}}"#
        )
    }

    /// Parameters.
    pub fn params() -> ModelParams {
        ModelParams::from_json_str(&json()).expect("valid model-§10 JSON")
    }

    /// Simulator options: analysis tolerances, bilateral stance lock.
    pub fn options() -> SimOptions {
        SimOptions {
            stance_lock: StanceLock::Bilateral,
            ..analysis_options()
        }
    }

    /// The published fixed point as a section state.
    pub fn published() -> SectionState {
        Vector3::new(THETA.value, STANCE_RATE.value, SWING_RATE.value)
    }

    /// The passive gait.
    pub fn fixed_point() -> Result<FixedPoint, AnalysisError> {
        let model = params().check(Variant::KneeFree)?;
        let map = StrideMap::with_options(model, Control::Passive, options())?;
        find_fixed_point(&map, &published(), 1, &NewtonSettings::default())
    }

    fn euler(m: &Model, q: [f64; 4], qd: [f64; 4], locks: Locks, h: f64) -> ([f64; 4], [f64; 4]) {
        let a = m
            .accelerations(&q, &qd, &JointTorques::ZERO, locks)
            .map_or([f64::NAN; 4], |a| a.qdd);
        let (mut qn, mut qdn) = (q, qd);
        for i in 0..4 {
            qn[i] += h * qd[i];
            qdn[i] += h * a[i];
        }
        (qn, qdn)
    }

    /// One step of the source's scheme on this model: forward Euler with step `dt` (the
    /// position advanced with the old rate), the swing knee free from heel strike until it
    /// extends (knee strike: φ_shank > φ_thigh, located by bisection of the last Euler
    /// step, then this model's knee-stop impact with both knees rigid), then both legs
    /// rigid until φ_st + φ_sw ≤ 0 with the swing leg ahead (heel strike, bisection, this
    /// model's heel-strike impact). `None` if it does not complete within 3 s.
    pub fn euler_step(model: &Model, x: &SectionState, dt: f64) -> Option<SectionState> {
        let th = x[0];
        let mut q = [th / 2.0, th / 2.0, -th / 2.0, -th / 2.0];
        let mut qd = [x[1], x[1], x[2], x[2]];
        let mut locked = false;
        let mut t = 0.0;
        let crossed = |q: &[f64; 4], locked: bool| {
            if locked {
                q[1] + q[2] <= 0.0 && q[2] > q[1]
            } else {
                q[3] > q[2]
            }
        };
        while t < 3.0 {
            let locks = Locks {
                stance: true,
                swing: locked,
            };
            let (qn, qdn) = euler(model, q, qd, locks, dt);
            if t > 0.0 && crossed(&qn, locked) {
                let (mut lo, mut hi) = (0.0, dt);
                for _ in 0..80 {
                    let mid = 0.5 * (lo + hi);
                    if crossed(&euler(model, q, qd, locks, mid).0, locked) {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                let (qe, qde) = euler(model, q, qd, locks, hi);
                if !locked {
                    let imp = model.knee_stop_impact(&qe, &qde, Locks::BOTH)?;
                    q = qe;
                    q[3] = q[2];
                    qd = imp.qd;
                    qd[3] = qd[2];
                    locked = true;
                    t += hi;
                    continue;
                }
                let imp = model.heel_strike(&qe, &qde, Locks::BOTH)?;
                let p = imp.post.qd;
                return Some(Vector3::new(qe[2] - qe[1], p[2], p[1]));
            }
            q = qn;
            qd = qdn;
            t += dt;
        }
        None
    }

    /// The fixed point of [`euler_step`] and the eigenvalues of its central-difference
    /// Jacobian (h = 1e-6), from the published point after 200 settling steps.
    pub fn euler_emulation(dt: f64) -> Option<(SectionState, Vec<Complex<f64>>)> {
        let model = params().check(Variant::KneeFree).ok()?;
        let mut x = published();
        for _ in 0..200 {
            x = euler_step(&model, &x, dt)?;
        }
        for _ in 0..20 {
            let r = euler_step(&model, &x, dt)? - x;
            let h = 1e-6;
            let mut j = nalgebra::Matrix3::zeros();
            for c in 0..3 {
                let (mut a, mut b) = (x, x);
                a[c] += h;
                b[c] -= h;
                let col = (euler_step(&model, &a, dt)? - euler_step(&model, &b, dt)?) / (2.0 * h);
                j.set_column(c, &col);
            }
            if r.abs().max() < 1e-12 {
                return Some((x, j.complex_eigenvalues().iter().copied().collect()));
            }
            x -= (j - nalgebra::Matrix3::identity()).lu().solve(&r)?;
        }
        None
    }

    /// The comparisons.
    pub fn compare() -> Result<Vec<Comparison>, AnalysisError> {
        let fp = fixed_point()?;
        let x = fp.x();
        let real = fp
            .multipliers
            .iter()
            .find(|m| m.im == 0.0)
            .map_or(f64::NAN, |m| m.re);
        let pair = fp
            .multipliers
            .iter()
            .find(|m| m.im != 0.0)
            .map_or(f64::NAN, |m| m.modulus);
        let r = "hsu_chen2007";
        let fp_note = "NOT MET (source): the source integrates by forward Euler, dt = 1e-3; euler_emulation(1e-3) on this model gives 0.47624, -1.10152, -0.03930, within 6.1e-4 of the published values";
        let eig_note = "NOT MET (source): least-squares estimate; ours 0.3526 +/- 0.5522i, 0.1438; the Euler-emulated map gives 0.308 +/- 0.552i, 0.150; both stable";
        Ok(vec![
            Comparison::new(r, &THETA, x[0], fp_note),
            Comparison::new(r, &STANCE_RATE, x[1], fp_note),
            Comparison::new(r, &SWING_RATE, x[2], fp_note),
            Comparison::new(r, &EIGEN_REAL, real, eig_note),
            Comparison::new(r, &EIGEN_PAIR_MODULUS, pair, eig_note),
        ])
    }
}

/// McGeer (1990), the kneed walker with round feet (R = 0.2, slope 0.0456).
///
/// **Parameters** (McGeer's paper is not in the stored sources; values as transcribed in a
/// public ODE simulation of it, `McGeer.cpp` "Reference: Tad McGeer, Passive Walking with
/// Knees"), dimensionless (total mass 1, leg length 1, g = 1): thigh 0.46 long, mass 0.1,
/// radius of gyration 0.135, centre 0.20 below the hip; shank 0.54 (knee to the sole),
/// mass 0.062, radius of gyration 0.186, centre 0.24 below the knee and 0.01 forward of the
/// shank line; hip mass 0.676; foot radius 0.2 with its centre on a knee–foot line
/// hyperextended by ε_K = 0.2 rad. In model §10 form: the knee's extension stop at
/// κ_min = −0.2 (the shank axis through the foot centre, rotated forward by ε_K), knee-free,
/// the model's unilateral stance lock (it never releases on this gait).
///
/// **Results**: a stable gait (θ* = 0.7108, step 2.69 √(l/g)) with multipliers
/// 0.523∠±1.123 rad and 0.033, against McGeer's 0.447∠±0.947, 0.073, −0.001: the same
/// structure (a complex pair well inside the circle and small real multipliers), moduli
/// not met. Causes, in the **model**: (1) McGeer releases the new swing knee at heel strike
/// with its own rate (a fourth section coordinate, his −0.001 multiplier), the model latches
/// it through the impact (three coordinates); (2) the shank's 0.01 fore-aft centre offset
/// cannot be expressed in model §10 (centres lie on the segment axes); and in the
/// **source**: (3) the parameters come from a secondary transcription, and the published
/// multipliers were digitised from a figure.
pub mod mcgeer1990 {
    use super::*;

    /// Citation.
    pub const CITATION: &str = "T. McGeer, \"Passive walking with knees\", Proc. IEEE Int. Conf. Robotics and Automation, 1990, pp. 1640-1645 (parameters as transcribed in a public ODE simulation, McGeer.cpp)";
    /// Slope \[rad\].
    pub const SLOPE: f64 = 0.0456;

    const JUST: &str = "digitised from the paper: 0.03 on moduli, 0.1 rad on the argument";
    /// Modulus of the complex pair.
    pub const PAIR_MODULUS: Published = Published {
        quantity: "complex pair modulus",
        value: 0.447,
        tolerance: 0.03,
        justification: JUST,
    };
    /// Argument of the complex pair \[rad\].
    pub const PAIR_ARGUMENT: Published = Published {
        quantity: "complex pair argument [rad]",
        value: 0.947,
        tolerance: 0.1,
        justification: JUST,
    };
    /// The larger real multiplier.
    pub const REAL: Published = Published {
        quantity: "real multiplier",
        value: 0.073,
        tolerance: 0.03,
        justification: JUST,
    };

    /// The walker in model §10 JSON.
    pub fn json() -> String {
        format!(
            r#"{{"gravity": 1.0, "slope": {SLOPE:?}, "hip_mass": 0.676,
  "thigh": {{"length": 0.46, "mass": 0.1, "com": 0.2, "inertia": 0.0018225}},
  "shank": {{"length": 0.54, "mass": 0.062, "com": 0.24, "inertia": 0.002144952}},
  "foot": {{"radius": 0.2, "mass": 0.0}},
  "knee": {{"min": -0.2, "max": 1.5}}}}"#
        )
    }

    /// Parameters.
    pub fn params() -> ModelParams {
        ModelParams::from_json_str(&json()).expect("valid model-§10 JSON")
    }

    /// Simulator options: analysis tolerances, a 30-unit stall time (a step lasts 2.7).
    pub fn options() -> SimOptions {
        SimOptions {
            stall_time: 30.0,
            ..analysis_options()
        }
    }

    /// Initial guess (from the transcription's hand-tuned start: half-angle 0.35,
    /// stance rate 0.362).
    pub fn guess() -> SectionState {
        Vector3::new(0.71, -0.37, -0.19)
    }

    /// The passive gait.
    pub fn fixed_point() -> Result<FixedPoint, AnalysisError> {
        let model = params().check(Variant::KneeFree)?;
        let map = StrideMap::with_options(model, Control::Passive, options())?;
        find_fixed_point(&map, &guess(), 1, &NewtonSettings::default())
    }

    /// The comparisons.
    pub fn compare() -> Result<Vec<Comparison>, AnalysisError> {
        let fp = fixed_point()?;
        let pair = fp.multipliers.iter().find(|m| m.im > 0.0);
        let real = fp
            .multipliers
            .iter()
            .filter(|m| m.im == 0.0)
            .map(|m| m.re)
            .fold(f64::NAN, f64::max);
        let r = "mcgeer1990";
        let note = "NOT MET (model and source): the model latches the new swing knee through heel strike (McGeer releases it: a 4th coordinate), the shank's 0.01 centre offset is not representable, parameters are a secondary transcription; stable with the same multiplier structure";
        Ok(vec![
            Comparison::new(r, &PAIR_MODULUS, pair.map_or(f64::NAN, |m| m.modulus), note),
            Comparison::new(
                r,
                &PAIR_ARGUMENT,
                pair.map_or(f64::NAN, |m| m.argument),
                note,
            ),
            Comparison::new(r, &REAL, real, note),
        ])
    }
}
