//! A closed interval of the real line, the bounds of an action or of its mean.

use serde::{Deserialize, Serialize};

use crate::serde_util::ext_f64;

/// A closed interval `[lower, upper]`; either end may be infinite.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Bounds {
    /// Lower end (may be `-∞`). In JSON, infinite ends are the strings `"-inf"`/`"inf"`.
    #[serde(with = "ext_f64")]
    pub lower: f64,
    /// Upper end (may be `+∞`).
    #[serde(with = "ext_f64")]
    pub upper: f64,
}

impl Bounds {
    /// `[0, ∞)`: the paper's action bounds and the model card's bounds on τ̄.
    pub const NON_NEGATIVE: Self = Self {
        lower: 0.0,
        upper: f64::INFINITY,
    };
    /// `(−∞, ∞)`.
    pub const UNBOUNDED: Self = Self {
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
    };

    /// `[lower, upper]` (unchecked; configs check it).
    #[must_use]
    pub const fn new(lower: f64, upper: f64) -> Self {
        Self { lower, upper }
    }

    /// Whether `lower ≤ x ≤ upper`.
    #[must_use]
    pub fn contains(&self, x: f64) -> bool {
        x >= self.lower && x <= self.upper
    }

    /// `x` clamped into the interval.
    #[must_use]
    pub fn clamp(&self, x: f64) -> f64 {
        x.max(self.lower).min(self.upper)
    }
}
