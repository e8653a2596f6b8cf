//! Building the [`Model`] from its parameters: the range checks ([`ModelParams`]), then
//! the mass matrix of the variant (it needs the dynamics). This module sits above
//! `params`, `model` and `dynamics`, so none of them depends on another in a circle.

use crate::dynamics::{Locks, reduced_min_pivot};
use crate::error::ParamsError;
use crate::model::Model;
#[cfg(doc)]
use crate::params::{
    GRAVITY_RANGE, LENGTH_RANGE, MAX_ABS_KNEE, MAX_ABS_SLOPE, MAX_INERTIA, MAX_MASS,
};
use crate::params::{ModelParams, Variant};

impl ModelParams {
    /// Validates the parameters for `variant` and builds the [`Model`] that simulates.
    ///
    /// Rejects non-finite values, negative masses and inertias, non-positive lengths,
    /// values outside the documented physical ranges ([`GRAVITY_RANGE`],
    /// [`MAX_ABS_SLOPE`], [`LENGTH_RANGE`], [`MAX_MASS`], [`MAX_INERTIA`],
    /// [`MAX_ABS_KNEE`]), a centre of mass off its segment, a foot radius not smaller
    /// than the shank, knee limits out of order, and a mass matrix that is singular in
    /// `variant` (for instance a massless shank with free knees). Each range is checked
    /// before the mass matrix, so an absurd value (`hip_mass` = 1e300) is named as such
    /// rather than reported as a singular matrix.
    pub fn check(self, variant: Variant) -> Result<Model, ParamsError> {
        self.validate_ranges()?;
        let model = Model::new_unchecked(self, variant);
        validate_mass_matrix(&model)?;
        Ok(model)
    }
}

impl Model {
    /// The same model in another variant (re-validates the mass matrix).
    pub fn with_variant(&self, variant: Variant) -> Result<Model, ParamsError> {
        self.params().check(variant)
    }
}

/// Checks the reduced mass matrix of the variant at a generic posture.
fn validate_mass_matrix(model: &Model) -> Result<(), ParamsError> {
    let q = [0.31, 0.17, -0.23, -0.41];
    let locks = match model.variant() {
        Variant::KneeLocked => Locks::BOTH,
        Variant::KneeFree => Locks::NONE,
    };
    let m = model.mass_matrix(&q);
    let pivot = reduced_min_pivot(&m, locks);
    if pivot > 1e-10 {
        Ok(())
    } else {
        let field = if model.params().shank.mass + model.params().foot.mass == 0.0 {
            "shank"
        } else {
            "thigh"
        };
        Err(ParamsError::SingularMassMatrix {
            variant: match model.variant() {
                Variant::KneeLocked => "knee_locked",
                Variant::KneeFree => "knee_free",
            },
            field,
            pivot,
        })
    }
}
