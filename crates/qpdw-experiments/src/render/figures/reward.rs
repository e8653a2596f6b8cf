//! Fig. 3, the reward landscape of the paper's eq. (8) ([`crate::compute::reward_landscape`]
//! computes the grid): the heat map with the identity and the ridge, and the grid as CSV.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::compute::reward_landscape::{RewardGrid, best_next_theta};
use crate::infra::io::{self, IoError};
use crate::plot::{Heatmap, LegendPosition, PlotError, Series};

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
    io::write_text_atomic(&files.svg, &fig3_heatmap(grid).to_svg()?)?;
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compute::reward_landscape::Axis;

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
