//! The tabular critic and the discretizer of its states (the discretization and the
//! update are documented on [`Discretizer`] and [`TabularCritic`]).

use serde::{Deserialize, Serialize};

use crate::env::StateVector;
use crate::error::{ConfigError, StateError};

/// The largest number of cells a [`Discretizer`] may have (2²⁴).
pub const MAX_CELLS: usize = 1 << 24;

/// A uniform grid with underflow and overflow cells on one state component.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "AxisSpec", into = "AxisSpec")]
pub struct Axis {
    component: usize,
    lower: f64,
    upper: f64,
    intervals: usize,
    /// Derived: n/(upper − lower), for the cell estimate.
    scale: f64,
    /// Derived: the boundaries b_0..=b_n.
    edges: Vec<f64>,
}

/// The serialized form of an [`Axis`], checked on load.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct AxisSpec {
    component: usize,
    lower: f64,
    upper: f64,
    intervals: usize,
}

impl TryFrom<AxisSpec> for Axis {
    type Error = ConfigError;
    fn try_from(s: AxisSpec) -> Result<Self, ConfigError> {
        Self::new(s.component, s.lower, s.upper, s.intervals)
    }
}

impl From<Axis> for AxisSpec {
    fn from(a: Axis) -> Self {
        Self {
            component: a.component,
            lower: a.lower,
            upper: a.upper,
            intervals: a.intervals,
        }
    }
}

impl Axis {
    /// `intervals` equal intervals on `[lower, upper]` of state component `component`, plus
    /// the underflow and overflow cells.
    ///
    /// # Errors
    /// [`ConfigError`] (fields `"lower"`, `"upper"`, `"intervals"`): a non-finite end,
    /// `lower ≥ upper`, or `intervals` = 0 or above [`MAX_CELLS`] − 2.
    pub fn new(
        component: usize,
        lower: f64,
        upper: f64,
        intervals: usize,
    ) -> Result<Self, ConfigError> {
        for (field, v) in [("lower", lower), ("upper", upper)] {
            if !v.is_finite() {
                return Err(ConfigError::OutOfRange {
                    field: field.to_owned(),
                    value: v,
                    expected: "finite",
                });
            }
        }
        if lower >= upper || !(upper - lower).is_finite() {
            return Err(ConfigError::Unordered {
                field: "lower".to_owned(),
                lower,
                upper,
                expected: "below",
            });
        }
        if intervals == 0 || intervals > MAX_CELLS - 2 {
            return Err(ConfigError::BadCount {
                field: "intervals".to_owned(),
                value: intervals as u64,
                expected: "in 1..=2^24 - 2",
            });
        }
        Ok(Self::build(component, lower, upper, intervals))
    }

    /// Fills in the derived fields (arguments already checked).
    #[allow(clippy::cast_precision_loss)]
    fn build(component: usize, lower: f64, upper: f64, intervals: usize) -> Self {
        let n = intervals as f64;
        let edges = (0..=intervals)
            .map(|k| {
                if k == intervals {
                    upper
                } else {
                    lower + (upper - lower) * (k as f64) / n
                }
            })
            .collect();
        Self {
            component,
            lower,
            upper,
            intervals,
            scale: n / (upper - lower),
            edges,
        }
    }

    /// The model card's §8 θ grid: component 0, `[0, 2θˢ]`, 8 intervals (10 cells).
    ///
    /// # Errors
    /// [`ConfigError`] if `theta_s` is not positive and finite.
    pub fn shibata_theta(theta_s: f64) -> Result<Self, ConfigError> {
        if !(theta_s.is_finite() && theta_s > 0.0) {
            return Err(ConfigError::OutOfRange {
                field: "theta_s".to_owned(),
                value: theta_s,
                expected: "positive and finite",
            });
        }
        Self::new(0, 0.0, 2.0 * theta_s, 8)
    }

    /// [`shibata_theta`](Self::shibata_theta) for a θˢ the caller knows is valid (the
    /// paper's θˢ = π/6, from `config`), without the check.
    pub(crate) fn shibata_theta_unchecked(theta_s: f64) -> Self {
        Self::build(0, 0.0, 2.0 * theta_s, 8)
    }

    /// The state component this axis reads.
    #[must_use]
    pub fn component(&self) -> usize {
        self.component
    }

    /// Lower end of the grid.
    #[must_use]
    pub fn lower(&self) -> f64 {
        self.lower
    }

    /// Upper end of the grid.
    #[must_use]
    pub fn upper(&self) -> f64 {
        self.upper
    }

    /// Number of equal intervals n.
    #[must_use]
    pub fn intervals(&self) -> usize {
        self.intervals
    }

    /// Number of cells, n + 2.
    #[must_use]
    pub fn cells(&self) -> usize {
        self.intervals + 2
    }

    /// Boundary b_k = lower + (upper − lower)·k/n for k ≤ n (b_n = upper); `None` for k > n.
    #[must_use]
    pub fn boundary(&self, k: usize) -> Option<f64> {
        self.edges.get(k).copied()
    }

    /// The cell (0..n+2) of a value; see the [`Discretizer`] docs for boundaries.
    ///
    /// # Errors
    /// [`StateError::NotANumber`] for NaN.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    pub fn cell_of(&self, x: f64) -> Result<usize, StateError> {
        let n = self.intervals;
        if x.is_nan() {
            return Err(StateError::NotANumber {
                component: self.component,
            });
        }
        if x < self.lower {
            return Ok(0);
        }
        if x > self.upper {
            return Ok(n + 1);
        }
        // Estimate (x − lower ≥ 0, so the saturating cast is a floor), then correct against
        // the stored boundaries so that values on a boundary go where the docs say whatever
        // the rounding of the estimate.
        let mut k = (((x - self.lower) * self.scale) as usize).min(n - 1);
        let e = &self.edges;
        while k + 1 < n && x >= e[k + 1] {
            k += 1;
        }
        while k > 0 && x < e[k] {
            k -= 1;
        }
        Ok(k + 1)
    }
}

/// Maps a state to a critic cell: the product of one or more [`Axis`] grids, row-major.
///
/// The tabular critic: a discretizer mapping states to cells, and a table V of one value per
/// cell trained by TD(0), V(s) ← V(s) + αδ (eq. 2).
///
/// # Discretizer
/// An [`Axis`] is a uniform grid on one state component: `intervals` equal intervals on
/// `[lower, upper]`, plus an underflow cell (values `< lower`) and an overflow cell
/// (values `> upper`), `intervals + 2` cells in all:
///
/// | cell | values |
/// |---|---|
/// | 0 | x < lower (and −∞) |
/// | k, 1 ≤ k < n | b_{k−1} ≤ x < b_k |
/// | n | b_{n−1} ≤ x ≤ upper (closed on the right) |
/// | n + 1 | x > upper (and +∞) |
///
/// with boundaries b_k = lower + (upper − lower)·k/n (computed in that order; b_n = upper).
/// A value exactly on an interior boundary b_k goes to the cell above it (cell k + 1); `lower`
/// itself goes to cell 1 and `upper` to cell n. NaN is an error.
///
/// [`Axis::shibata_theta`] is the model card's §8 grid: component 0 (θ), `[0, 2θˢ]`, 8
/// intervals, so cell 0 is θ < 0, cells 1..=8 split [0, 2θˢ], cell 9 is θ > 2θˢ. θˢ itself
/// is exactly b₄ (2θˢ·4/8 is exact in binary), so it goes to cell 5.
///
/// A [`Discretizer`] is the product of one or more axes (row-major: the first axis varies
/// slowest), so a (θ, ω) grid is two axes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "DiscretizerSpec", into = "DiscretizerSpec")]
pub struct Discretizer {
    axes: Vec<Axis>,
    cells: usize,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct DiscretizerSpec {
    axes: Vec<Axis>,
}

impl TryFrom<DiscretizerSpec> for Discretizer {
    type Error = ConfigError;
    fn try_from(s: DiscretizerSpec) -> Result<Self, ConfigError> {
        Self::product(s.axes)
    }
}

impl From<Discretizer> for DiscretizerSpec {
    fn from(d: Discretizer) -> Self {
        Self { axes: d.axes }
    }
}

impl From<Axis> for Discretizer {
    fn from(axis: Axis) -> Self {
        let cells = axis.cells();
        Self {
            axes: vec![axis],
            cells,
        }
    }
}

impl Discretizer {
    /// A one-axis grid; see [`Axis::new`].
    ///
    /// # Errors
    /// As [`Axis::new`], with the field under `"axes[0]"`.
    pub fn uniform(
        component: usize,
        lower: f64,
        upper: f64,
        intervals: usize,
    ) -> Result<Self, ConfigError> {
        Axis::new(component, lower, upper, intervals)
            .map(Self::from)
            .map_err(|e| e.within("axes[0]"))
    }

    /// The model card's §8 10-cell θ grid; see [`Axis::shibata_theta`].
    ///
    /// # Errors
    /// If `theta_s` is not positive and finite.
    pub fn shibata_theta(theta_s: f64) -> Result<Self, ConfigError> {
        Axis::shibata_theta(theta_s).map(Self::from)
    }

    /// The product of `axes` (row-major: the first axis varies slowest).
    ///
    /// # Errors
    /// [`ConfigError::BadCount`] (field `"axes"`) for no axes or more than [`MAX_CELLS`]
    /// cells in all.
    pub fn product(axes: Vec<Axis>) -> Result<Self, ConfigError> {
        let mut cells: usize = 1;
        for a in &axes {
            cells = cells.saturating_mul(a.cells());
        }
        if axes.is_empty() || cells > MAX_CELLS {
            return Err(ConfigError::BadCount {
                field: "axes".to_owned(),
                value: if axes.is_empty() { 0 } else { cells as u64 },
                expected: "at least one axis and at most 2^24 cells in all",
            });
        }
        Ok(Self { axes, cells })
    }

    /// The axes.
    #[must_use]
    pub fn axes(&self) -> &[Axis] {
        &self.axes
    }

    /// Total number of cells (the product of the axes' cells).
    #[must_use]
    pub fn cells(&self) -> usize {
        self.cells
    }

    /// The cell of a state.
    ///
    /// # Errors
    /// [`StateError`] if the state lacks a component an axis reads, or it is NaN.
    pub fn cell<S: StateVector + ?Sized>(&self, state: &S) -> Result<usize, StateError> {
        let mut idx = 0;
        for a in &self.axes {
            let x = state
                .component(a.component)
                .ok_or(StateError::MissingComponent {
                    component: a.component,
                })?;
            idx = idx * a.cells() + a.cell_of(x)?;
        }
        Ok(idx)
    }
}

/// The value table V over a [`Discretizer`]'s cells, trained by TD(0).
#[derive(Debug, Clone, PartialEq)]
pub struct TabularCritic {
    pub(crate) discretizer: Discretizer,
    pub(crate) values: Vec<f64>,
}

impl TabularCritic {
    /// A table with every cell at `initial_value` (the card: 0).
    ///
    /// # Errors
    /// [`ConfigError::OutOfRange`] (field `"initial_value"`) if it is not finite.
    pub fn new(discretizer: Discretizer, initial_value: f64) -> Result<Self, ConfigError> {
        if !initial_value.is_finite() {
            return Err(ConfigError::OutOfRange {
                field: "initial_value".to_owned(),
                value: initial_value,
                expected: "finite",
            });
        }
        let values = vec![initial_value; discretizer.cells()];
        Ok(Self {
            discretizer,
            values,
        })
    }

    /// The discretizer.
    #[must_use]
    pub fn discretizer(&self) -> &Discretizer {
        &self.discretizer
    }

    /// The table, one value per cell.
    #[must_use]
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// V of a state.
    ///
    /// # Errors
    /// As [`Discretizer::cell`].
    pub fn value<S: StateVector + ?Sized>(&self, state: &S) -> Result<f64, StateError> {
        let c = self.discretizer.cell(state)?;
        Ok(self.values[c])
    }

    /// Sets V of one cell.
    ///
    /// # Errors
    /// [`ConfigError`] (field `"values[cell]"`) if the cell does not exist or the value is
    /// not finite.
    pub fn set_value(&mut self, cell: usize, value: f64) -> Result<(), ConfigError> {
        let field = || format!("values[{cell}]");
        if cell >= self.values.len() {
            return Err(ConfigError::BadCount {
                field: field(),
                value: cell as u64,
                expected: "a cell index below the number of cells",
            });
        }
        if !value.is_finite() {
            return Err(ConfigError::OutOfRange {
                field: field(),
                value,
                expected: "finite",
            });
        }
        self.values[cell] = value;
        Ok(())
    }
}
