//! The reward of the paper's eq. (8) and its landscape (the paper's Fig. 3).
//!
//! r_n = θ_{n+1} · exp(−(θ_{n+1} − θ_n)²)
//!
//! The exponential rewards a step that repeats the previous inter-leg angle (a periodic
//! gait), the factor θ_{n+1} rewards long strides and punishes steps in place or backwards
//! (θ_{n+1} ≤ 0 gives r ≤ 0). A step that ends in a failure gets [`FAILURE_REWARD`] = 0
//! instead (model specification §8).
//!
//! For a fixed θ_n the reward is largest at the θ_{n+1} where ∂r/∂θ_{n+1} =
//! exp(−d²)·(1 − 2θ_{n+1}d) = 0 with d = θ_{n+1} − θ_n, i.e. 2θ_{n+1}² − 2θ_nθ_{n+1} − 1 = 0,
//! whose larger root is [`best_next_theta`]: θ_{n+1}* = (θ_n + √(θ_n² + 2)) / 2. This ridge
//! lies *above* the identity θ_{n+1} = θ_n (by (√(θ_n² + 2) − θ_n)/2 > 0), so the reward
//! alone always asks for a slightly longer next step.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::io::{self, IoError};
use crate::plot::{Heatmap, LegendPosition, PlotError, Series};

/// Reward of a step that ends in a failure (fall, stall, lift-off error): 0 (model specification §8;
/// such a step is terminal and V of the terminal state is 0).
pub const FAILURE_REWARD: f64 = 0.0;

/// The paper's eq. (8): r(θ_n, θ_{n+1}) = θ_{n+1} · exp(−(θ_{n+1} − θ_n)²), angles in rad.
///
/// ```
/// # use qpdw_experiments::reward_landscape::reward;
/// assert_eq!(reward(0.5, 0.5), 0.5); // a perfectly periodic step earns its stride
/// assert!(reward(0.5, 0.0) == 0.0 && reward(0.5, -0.1) < 0.0);
/// ```
pub fn reward(theta_n: f64, theta_next: f64) -> f64 {
    // One definition of eq. 8: the environment's (κ = 1 there is exact: 1·d² = d²).
    qpdw_control::reward(theta_n, theta_next)
}

/// The reward of one step: [`reward`] if the step ended in a heel strike at `theta_next`,
/// [`FAILURE_REWARD`] if it ended in a failure (`None`).
pub fn step_reward(theta_n: f64, theta_next: Option<f64>) -> f64 {
    theta_next.map_or(FAILURE_REWARD, |t| reward(theta_n, t))
}

/// The θ_{n+1} that maximises [`reward`] for a fixed θ_n: (θ_n + √(θ_n² + 2)) / 2 (the ridge
/// of Fig. 3; see the module docs for the derivation).
pub fn best_next_theta(theta_n: f64) -> f64 {
    0.5 * (theta_n + (theta_n * theta_n + 2.0).sqrt())
}

/// An evenly spaced axis: `n` points from `min` to `max` inclusive.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// First coordinate (rad).
    pub min: f64,
    /// Last coordinate (rad).
    pub max: f64,
    /// Number of points (≥ 2 for a proper axis; 1 gives just `min`).
    pub n: usize,
}

impl Default for Axis {
    /// \[−0.5, 1.5\] rad with 201 points (step 0.01 rad).
    fn default() -> Self {
        Axis {
            min: -0.5,
            max: 1.5,
            n: 201,
        }
    }
}

impl Axis {
    /// The coordinates. Point `k` is `min + k·(max − min)/(n − 1)`, computed from `k`
    /// directly (no accumulated rounding), and the last one is exactly `max`.
    pub fn points(&self) -> Vec<f64> {
        match self.n {
            0 => Vec::new(),
            1 => vec![self.min],
            n => {
                let h = (self.max - self.min) / (n - 1) as f64;
                (0..n)
                    .map(|k| {
                        if k == n - 1 {
                            self.max
                        } else {
                            self.min + h * k as f64
                        }
                    })
                    .collect()
            }
        }
    }
}

/// Eq. (8) sampled on a grid: x = θ_n (columns), y = θ_{n+1} (rows), values row-major:
/// `values[j * theta_n.len() + i] = reward(theta_n[i], theta_next[j])`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RewardGrid {
    /// θ_n coordinates (rad).
    pub theta_n: Vec<f64>,
    /// θ_{n+1} coordinates (rad).
    pub theta_next: Vec<f64>,
    /// Rewards, row-major (one row per θ_{n+1}).
    pub values: Vec<f64>,
}

impl RewardGrid {
    /// Evaluates [`reward`] on `theta_n` × `theta_next`.
    pub fn new(theta_n: &Axis, theta_next: &Axis) -> Self {
        let tn = theta_n.points();
        let tx = theta_next.points();
        let mut values = Vec::with_capacity(tn.len() * tx.len());
        for &b in &tx {
            for &a in &tn {
                values.push(reward(a, b));
            }
        }
        RewardGrid {
            theta_n: tn,
            theta_next: tx,
            values,
        }
    }

    /// The reward at grid point (θ_n index `i`, θ_{n+1} index `j`).
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.values[j * self.theta_n.len() + i]
    }
}

impl Default for RewardGrid {
    /// The default 201 × 201 grid on \[−0.5, 1.5\]².
    fn default() -> Self {
        RewardGrid::new(&Axis::default(), &Axis::default())
    }
}

/// Errors while writing Fig. 3.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LandscapeError {
    /// Writing the CSV or SVG failed (the error names the path).
    #[error(transparent)]
    Io(#[from] IoError),
    /// Rendering the figure failed.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// Files written by [`write_fig3`].
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Fig3Files {
    /// The heat map, `fig3_reward_landscape.svg`.
    pub svg: PathBuf,
    /// The grid in long form, `fig3_reward_landscape.csv`, columns
    /// `theta_n,theta_next,reward` (one row per grid point, θ_n varying fastest).
    pub csv: PathBuf,
}

/// The Fig. 3 heat map of a grid: reward colour-coded over (θ_n, θ_{n+1}), with the
/// identity θ_{n+1} = θ_n (periodic gaits) and the ridge [`best_next_theta`] overlaid.
pub fn fig3_heatmap(grid: &RewardGrid) -> Heatmap {
    let tn = grid.theta_n.clone();
    let ridge: Vec<f64> = tn.iter().map(|&t| best_next_theta(t)).collect();
    let (lo, hi) = (
        grid.theta_next
            .first()
            .copied()
            .unwrap_or(f64::NEG_INFINITY),
        grid.theta_next.last().copied().unwrap_or(f64::INFINITY),
    );
    // Keep overlays inside the grid's θ_{n+1} range (NaN points are skipped).
    let clip = |v: f64| if v >= lo && v <= hi { v } else { f64::NAN };
    Heatmap::new(
        grid.theta_n.clone(),
        grid.theta_next.clone(),
        grid.values.clone(),
    )
    .title("Fig. 3: reward rₙ = θₙ₊₁·exp(−(θₙ₊₁ − θₙ)²), eq. (8)")
    .x_label("θₙ [rad]")
    .y_label("θₙ₊₁ [rad]")
    .value_label("reward rₙ")
    .overlay(
        Series::new(
            "θₙ₊₁ = θₙ (periodic gait)",
            tn.clone(),
            tn.iter().map(|&t| clip(t)).collect::<Vec<_>>(),
        )
        .dashed(),
    )
    .overlay(Series::new(
        "best θₙ₊₁ for each θₙ",
        tn,
        ridge.into_iter().map(clip).collect::<Vec<_>>(),
    ))
    .legend(LegendPosition::LowerRight)
}

/// Writes Fig. 3 on the default grid (201 × 201 on \[−0.5, 1.5\]²) into `out_dir`.
pub fn write_fig3(out_dir: impl AsRef<Path>) -> Result<Fig3Files, LandscapeError> {
    write_fig3_with(out_dir, &RewardGrid::default())
}

/// Writes Fig. 3 of `grid` into `out_dir` (created if missing): the heat map SVG and the
/// grid as CSV (see [`Fig3Files`]). Both writes are atomic.
pub fn write_fig3_with(
    out_dir: impl AsRef<Path>,
    grid: &RewardGrid,
) -> Result<Fig3Files, LandscapeError> {
    let dir = out_dir.as_ref();
    io::ensure_dir(dir)?;
    let files = Fig3Files {
        svg: dir.join("fig3_reward_landscape.svg"),
        csv: dir.join("fig3_reward_landscape.csv"),
    };
    let nx = grid.theta_n.len();
    let rows: Vec<[f64; 3]> = grid
        .values
        .iter()
        .enumerate()
        .map(|(k, &r)| [grid.theta_n[k % nx], grid.theta_next[k / nx], r])
        .collect();
    io::write_csv(&files.csv, &["theta_n", "theta_next", "reward"], &rows)?;
    fig3_heatmap(grid).save(&files.svg)?;
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reward_values() {
        assert_eq!(reward(0.6, 0.6), 0.6);
        assert_eq!(reward(0.3, 0.0), 0.0);
        assert!(reward(0.3, -0.2) < 0.0);
        let expected = 0.8 * (-0.04f64).exp();
        assert!((reward(0.6, 0.8) - expected).abs() < 1e-15);
        assert_eq!(step_reward(0.5, None), FAILURE_REWARD);
        assert_eq!(step_reward(0.5, Some(0.5)), 0.5);
    }

    #[test]
    fn ridge_is_where_the_derivative_vanishes() {
        for &t in &[-0.5, -0.1, 0.0, std::f64::consts::FRAC_PI_6, 0.6, 1.0, 1.5] {
            let b = best_next_theta(t);
            // Central finite difference of ∂r/∂θ' at the ridge is ~0 ...
            let h = 1e-6;
            let d = (reward(t, b + h) - reward(t, b - h)) / (2.0 * h);
            assert!(d.abs() < 1e-8, "θ_n = {t}: dr/dθ' = {d}");
            // ... and it is a maximum: larger than nearby points and a dense scan.
            assert!(reward(t, b) > reward(t, b + 1e-3) && reward(t, b) > reward(t, b - 1e-3));
            let scan_best = (0..=4000)
                .map(|k| -2.0 + 5.0 * f64::from(k) / 4000.0)
                .map(|x| reward(t, x))
                .fold(f64::NEG_INFINITY, f64::max);
            assert!(reward(t, b) >= scan_best - 1e-12);
            // Above the identity line, as the module docs say.
            assert!(b > t);
        }
    }

    #[test]
    fn default_grid_shape_and_layout() {
        let g = RewardGrid::default();
        assert_eq!(
            (g.theta_n.len(), g.theta_next.len(), g.values.len()),
            (201, 201, 201 * 201)
        );
        assert_eq!(g.theta_n[0], -0.5);
        assert_eq!(g.theta_n[200], 1.5);
        assert!((g.theta_n[100] - 0.5).abs() < 1e-15);
        // Row-major: row j is θ_{n+1} = theta_next[j].
        assert_eq!(g.at(10, 150), reward(g.theta_n[10], g.theta_next[150]));
        assert_eq!(g.values[150 * 201 + 10], g.at(10, 150));
        assert_eq!(
            Axis {
                min: 0.0,
                max: 1.0,
                n: 1
            }
            .points(),
            vec![0.0]
        );
        assert!(
            Axis {
                min: 0.0,
                max: 1.0,
                n: 0
            }
            .points()
            .is_empty()
        );
    }

    #[test]
    fn fig3_files_are_written() {
        let dir = std::env::temp_dir().join(format!("qpdw-fig3-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        // A small grid keeps the test fast; the default grid is exercised by the CLI.
        let axis = Axis {
            min: -0.5,
            max: 1.5,
            n: 41,
        };
        let grid = RewardGrid::new(&axis, &axis);
        let files = write_fig3_with(&dir, &grid).unwrap();
        let svg = std::fs::read_to_string(&files.svg).unwrap();
        assert!(svg.contains("θₙ [rad]") && svg.contains("reward rₙ"));
        assert!(svg.contains("best θₙ₊₁ for each θₙ"));
        let csv = std::fs::read_to_string(&files.csv).unwrap();
        let mut lines = csv.lines();
        assert_eq!(lines.next(), Some("theta_n,theta_next,reward"));
        assert_eq!(lines.count(), 41 * 41);
        assert!(!dir.join("fig3_reward_landscape.svg.tmp").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
