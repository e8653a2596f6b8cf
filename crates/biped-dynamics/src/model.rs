//! The model (documented in the crate docs, section "The model").

use crate::params::{ModelParams, Variant};

/// Index of the stance shank angle in q.
pub const STANCE_SHANK: usize = 0;
/// Index of the stance thigh angle in q.
pub const STANCE_THIGH: usize = 1;
/// Index of the swing thigh angle in q.
pub const SWING_THIGH: usize = 2;
/// Index of the swing shank angle in q.
pub const SWING_SHANK: usize = 3;

/// A point mass of the chain: mass and its coefficients on e(φᵢ) relative to C_stance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PointMass {
    pub(crate) mass: f64,
    pub(crate) coeff: [f64; 4],
}

/// A validated walker model: parameters, variant, and the Lagrangian's constants.
///
/// Only [`ModelParams::check`] builds one, so an unvalidated parameter set cannot run.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    params: ModelParams,
    variant: Variant,
    pub(crate) radius: f64,
    pub(crate) total_mass: f64,
    pub(crate) gravity: f64,
    pub(crate) sin_slope: f64,
    pub(crate) cos_slope: f64,
    /// A_{ik} = Σ_j m_j c_{ji} c_{jk}.
    pub(crate) a: [[f64; 4]; 4],
    /// b_i = Σ_j m_j c_{ji} (first moments).
    pub(crate) b: [f64; 4],
    /// Link inertias about their own centres, per coordinate.
    pub(crate) inertia: [f64; 4],
    /// The seven point masses (stance foot, stance shank, stance thigh, hip, swing thigh,
    /// swing shank, swing foot).
    pub(crate) points: [PointMass; 7],
    /// Coefficients of the swing foot's arc centre C_sw.
    pub(crate) swing_centre: [f64; 4],
    /// Coefficients of the hip H.
    pub(crate) hip: [f64; 4],
    /// The constants of the chain with both knees locked (the compass walker).
    pub(crate) compass: CompassConstants,
}

impl Model {
    /// Builds the constants without validation (the caller validates).
    pub(crate) fn new_unchecked(params: ModelParams, variant: Variant) -> Model {
        let r = params.foot.radius;
        let (lt, ls) = (params.thigh.length, params.shank.length);
        let (ct, cs) = (params.thigh.com, params.shank.com);
        let base = -(ls - r); // C_st → K_st along e(φ₁)
        let pm = |mass, coeff| PointMass { mass, coeff };
        let points = [
            pm(params.foot.mass, [r, 0.0, 0.0, 0.0]),
            pm(params.shank.mass, [cs - ls + r, 0.0, 0.0, 0.0]),
            pm(params.thigh.mass, [base, -(lt - ct), 0.0, 0.0]),
            pm(params.hip_mass, [base, -lt, 0.0, 0.0]),
            pm(params.thigh.mass, [base, -lt, ct, 0.0]),
            pm(params.shank.mass, [base, -lt, lt, cs]),
            pm(params.foot.mass, [base, -lt, lt, ls]),
        ];
        let mut a = [[0.0; 4]; 4];
        let mut b = [0.0; 4];
        for p in &points {
            for i in 0..4 {
                b[i] += p.mass * p.coeff[i];
                for k in 0..4 {
                    a[i][k] += p.mass * p.coeff[i] * p.coeff[k];
                }
            }
        }
        let inertia = [
            params.shank.inertia,
            params.thigh.inertia,
            params.thigh.inertia,
            params.shank.inertia,
        ];
        let compass = CompassConstants::of(&a, &inertia, &b, params.total_mass(), r);
        Model {
            compass,
            params,
            variant,
            radius: r,
            total_mass: params.total_mass(),
            gravity: params.gravity,
            sin_slope: params.slope.sin(),
            cos_slope: params.slope.cos(),
            a,
            b,
            inertia,
            points,
            swing_centre: [base, -lt, lt, ls - r],
            hip: [base, -lt, 0.0, 0.0],
        }
    }

    /// The validated parameters.
    pub fn params(&self) -> &ModelParams {
        &self.params
    }

    /// The variant this model was validated for.
    pub fn variant(&self) -> Variant {
        self.variant
    }

    /// Foot radius R \[m\].
    pub fn foot_radius(&self) -> f64 {
        self.radius
    }

    /// Total mass \[kg\].
    pub fn total_mass(&self) -> f64 {
        self.total_mass
    }

    /// Straight leg length L \[m\].
    pub fn leg_length(&self) -> f64 {
        self.params.leg_length()
    }
}

/// The constants of the chain with both knees locked, the compass walker of
/// `dynamics::compass` (see that module's documentation for the reduction). They live with
/// the model's other constants so that the model does not depend on the dynamics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct CompassConstants {
    pub(crate) k0: f64,
    pub(crate) k1: f64,
    /// `A` of the mass matrix.
    pub(crate) a_m: f64,
    /// `A'` and `A''` of the bias rows 0–1 and 2–3.
    pub(crate) a_h0: f64,
    pub(crate) a_h1: f64,
    pub(crate) b0: f64,
    pub(crate) b1: f64,
}

impl CompassConstants {
    pub(crate) fn of(
        a: &[[f64; 4]; 4],
        inertia: &[f64; 4],
        b: &[f64; 4],
        total_mass: f64,
        r: f64,
    ) -> CompassConstants {
        CompassConstants {
            k0: a[0][0] + inertia[0] + a[1][1] + inertia[1] + 2.0 * a[0][1] + total_mass * r * r,
            k1: a[2][2] + inertia[2] + a[3][3] + inertia[3] + 2.0 * a[2][3],
            a_m: a[0][2] + a[0][3] + a[1][2] + a[1][3],
            a_h0: a[0][2] + a[0][3] + a[1][2] + a[1][3],
            a_h1: a[2][0] + a[2][1] + a[3][0] + a[3][1],
            b0: b[0] + b[1],
            b1: b[2] + b[3],
        }
    }
}
