//! The basin fraction from a stratified sample of the grid (documented on
//! [`sampled_fraction`]).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::{BasinOutcome, BasinSettings, classify_start};
use crate::error::AnalysisError;
use crate::fixed_point::FixedPoint;
use crate::map::StrideMap;

/// How the grid's cells are sampled ([`sampled_fraction`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BasinSampling {
    /// Side of a stratum in cells (≥ 1).
    pub block: usize,
    /// Cells drawn per stratum (≥ 2, for the variance estimate; a stratum with fewer
    /// cells is enumerated).
    pub per_block: usize,
    /// Seed of the draw.
    pub seed: u64,
}

impl BasinSampling {
    /// 3 × 3 blocks, 3 cells each: a third of the grid. On the report's returned
    /// controllers (60 × 60 grid, basins of 15–18 %) its standard error is about 0.004
    /// and the errors' spread matches it (docs/performance.md); 4 × 4 blocks of 2 or 4
    /// cells understated their errors there (a stratum of few basin cells often draws
    /// none of them, and then shows no variance).
    pub const DEFAULT: BasinSampling = BasinSampling {
        block: 3,
        per_block: 3,
        seed: 0,
    };

    fn validate(&self) -> Result<(), AnalysisError> {
        if self.block == 0 {
            return Err(AnalysisError::InvalidSetting {
                field: "sampling.block",
                reason: "must be ≥ 1".into(),
            });
        }
        if self.per_block < 2 {
            return Err(AnalysisError::InvalidSetting {
                field: "sampling.per_block",
                reason: format!(
                    "must be ≥ 2 (a variance needs two draws), got {}",
                    self.per_block
                ),
            });
        }
        Ok(())
    }
}

/// The sampled estimate of a basin fraction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BasinEstimate {
    /// p̂: estimated fraction of the grid's cells that reach the gait.
    pub fraction: f64,
    /// Its estimated standard error √V̂ (0 when every stratum was enumerated).
    pub standard_error: f64,
    /// Cells walked.
    pub sampled: usize,
    /// Cells of the grid.
    pub cells: usize,
}

/// One stratum: its size and the cells drawn from it (indices into the row-major grid,
/// `j * n_theta + i` as [`super::Basin::cells`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Stratum {
    /// N_h: cells in the stratum.
    pub size: usize,
    /// The n_h cells drawn, in draw order.
    pub drawn: Vec<usize>,
}

/// SplitMix64 (Steele, Lea & Flood 2014): a small, well-mixed generator; enough for
/// drawing a few cells and reproducible everywhere.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in 0..n (n ≥ 1; the modulo bias is below 2⁻⁵⁰ for the sizes here).
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// The strata of an `n_theta × n_omega` grid and the cells drawn from each, in block
/// order (block rows of ω, then block columns of θ).
pub fn draw(
    n_theta: usize,
    n_omega: usize,
    sampling: &BasinSampling,
) -> Result<Vec<Stratum>, AnalysisError> {
    sampling.validate()?;
    let b = sampling.block;
    let mut strata = Vec::new();
    for (h, (bj, bi)) in (0..n_omega.div_ceil(b))
        .flat_map(|bj| (0..n_theta.div_ceil(b)).map(move |bi| (bj, bi)))
        .enumerate()
    {
        let mut cells: Vec<usize> = (bj * b..((bj + 1) * b).min(n_omega))
            .flat_map(|j| (bi * b..((bi + 1) * b).min(n_theta)).map(move |i| j * n_theta + i))
            .collect();
        let size = cells.len();
        let n = sampling.per_block.min(size);
        let mut rng = SplitMix64(sampling.seed ^ (h as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
        for k in 0..n {
            let pick = k + rng.below(size - k);
            cells.swap(k, pick);
        }
        cells.truncate(n);
        strata.push(Stratum { size, drawn: cells });
    }
    Ok(strata)
}

/// The stratified estimate from the strata and the outcome of each drawn cell (`hit`,
/// in the strata's draw order, flattened): (p̂, √V̂).
pub fn estimate(strata: &[Stratum], hit: &[bool]) -> (f64, f64) {
    let total: usize = strata.iter().map(|s| s.size).sum();
    let (mut p, mut v) = (0.0, 0.0);
    let mut k = 0;
    for s in strata {
        let n = s.drawn.len();
        let ys = &hit[k..k + n];
        k += n;
        let w = s.size as f64 / total.max(1) as f64;
        let ones = ys.iter().filter(|&&y| y).count() as f64;
        let mean = ones / n as f64;
        p += w * mean;
        if n >= 2 && n < s.size {
            // Σ (y − ȳ)² / (n − 1) for 0/1 values.
            let s2 = (ones * (1.0 - mean) * (1.0 - mean) + (n as f64 - ones) * mean * mean)
                / (n as f64 - 1.0);
            v += w * w * (1.0 - n as f64 / s.size as f64) * s2 / n as f64;
        }
    }
    (p, v.sqrt())
}

/// The basin fraction of `target` under `map` over the grid of `settings`, estimated
/// from the stratified sample of `sampling` ([`sampled_fraction`]). The drawn cells are
/// walked in parallel and collected in order: the result is the same for any thread
/// count.
///
/// The basin fraction of a grid estimated from a stratified random sample of its cells,
/// with its standard error: a study that only needs the fraction (not the map of
/// outcomes) walks a few cells per block instead of every cell.
///
/// **Design.** The grid of [`BasinSettings`] (N = n_θ × n_ω cells) is cut into strata of
/// `block × block` neighbouring cells (the last row and column of blocks may be
/// smaller). From each stratum h of N_h cells, n_h = min([`BasinSampling::per_block`],
/// N_h) distinct cells are drawn uniformly without replacement (a partial Fisher–Yates
/// shuffle driven by SplitMix64 from the sampling seed and the stratum index: fixed
/// before any walk, so the sample and the result are the same for any thread count).
/// Each drawn cell is classified as [`super::basin`] classifies it ([`classify_start`]),
/// y = 1 if it reaches the gait.
///
/// **Estimator** (stratified sampling, e.g. Cochran, *Sampling Techniques*, §5.3–5.4):
/// p̂ = Σ_h W_h ȳ_h with W_h = N_h / N, unbiased for the grid's fraction p (the number
/// [`super::basin`] would give); its variance is estimated without bias by
/// V̂ = Σ_h W_h² (1 − n_h/N_h) s_h² / n_h, s_h² the sample variance of the stratum's
/// y (n_h ≥ 2, hence [`BasinSampling::per_block`] ≥ 2). The standard error is √V̂. A
/// stratum that lies wholly inside or outside the basin contributes no variance; only
/// the blocks the basin's boundary crosses do, so the error is small for a compact
/// basin. When every stratum is enumerated (per_block ≥ block²) the estimate is the
/// grid's fraction exactly, with standard error 0.
pub fn sampled_fraction(
    map: &StrideMap,
    target: &FixedPoint,
    settings: &BasinSettings,
    sampling: &BasinSampling,
) -> Result<BasinEstimate, AnalysisError> {
    settings.validate()?;
    let thetas = settings.theta.values();
    let omegas = settings.omega.values();
    let n_theta = thetas.len();
    let strata = draw(n_theta, omegas.len(), sampling)?;
    let cells: Vec<usize> = strata
        .iter()
        .flat_map(|s| s.drawn.iter().copied())
        .collect();
    let hit: Vec<bool> = cells
        .par_iter()
        .map(|&k| {
            let cell = classify_start(
                map,
                target,
                thetas[k % n_theta],
                omegas[k / n_theta],
                settings.max_steps,
                settings.tolerance,
            );
            cell.outcome == BasinOutcome::Converged
        })
        .collect();
    let (fraction, standard_error) = estimate(&strata, &hit);
    Ok(BasinEstimate {
        fraction,
        standard_error,
        sampled: cells.len(),
        cells: n_theta * omegas.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A synthetic basin: the cells of a 60 × 60 grid inside an ellipse (a compact
    /// region like the report's basins, about 15 % of the grid).
    fn ellipse(i: usize, j: usize) -> bool {
        let (x, y) = (i as f64 - 22.3, j as f64 - 31.7);
        (x / 17.0).powi(2) + (y / 10.0).powi(2) <= 1.0
    }

    fn sample_of(strata: &[Stratum], n_theta: usize) -> Vec<bool> {
        strata
            .iter()
            .flat_map(|s| s.drawn.iter().map(|&k| ellipse(k % n_theta, k / n_theta)))
            .collect()
    }

    #[test]
    fn strata_partition_the_grid_and_draw_distinct_cells() {
        for (nt, no, block) in [(60, 60, 4), (7, 5, 3), (1, 1, 4), (10, 3, 1)] {
            let s = BasinSampling {
                block,
                per_block: 2,
                seed: 9,
            };
            let strata = draw(nt, no, &s).unwrap();
            assert_eq!(strata.iter().map(|s| s.size).sum::<usize>(), nt * no);
            let mut all: Vec<usize> = strata.iter().flat_map(|s| s.drawn.clone()).collect();
            let n = all.len();
            all.sort_unstable();
            all.dedup();
            assert_eq!(all.len(), n, "a cell drawn twice");
            assert!(all.iter().all(|&k| k < nt * no));
            for st in &strata {
                assert_eq!(st.drawn.len(), 2.min(st.size));
            }
        }
        assert!(
            draw(
                4,
                4,
                &BasinSampling {
                    per_block: 1,
                    ..BasinSampling::DEFAULT
                }
            )
            .is_err()
        );
        assert!(
            draw(
                4,
                4,
                &BasinSampling {
                    block: 0,
                    ..BasinSampling::DEFAULT
                }
            )
            .is_err()
        );
    }

    #[test]
    fn enumerating_every_stratum_gives_the_grid_fraction_exactly() {
        let s = BasinSampling {
            block: 3,
            per_block: 9,
            seed: 1,
        };
        let strata = draw(60, 60, &s).unwrap();
        let (p, se) = estimate(&strata, &sample_of(&strata, 60));
        let exact = (0..3600).filter(|&k| ellipse(k % 60, k / 60)).count() as f64 / 3600.0;
        assert!((p - exact).abs() < 1e-12, "{p} vs {exact}");
        assert_eq!(se, 0.0);
    }

    /// Over many seeds the estimate is unbiased for the grid's fraction and V̂ is
    /// unbiased for its variance: the mean of p̂ is within 4 standard errors of the mean
    /// of p, and the mean of V̂ within 10 % of the variance of p̂ across the seeds.
    #[test]
    fn the_estimate_and_its_variance_are_unbiased() {
        let exact = (0..3600).filter(|&k| ellipse(k % 60, k / 60)).count() as f64 / 3600.0;
        let runs = 4000;
        let (mut ps, mut vs) = (Vec::new(), Vec::new());
        for seed in 0..runs {
            let s = BasinSampling {
                seed,
                ..BasinSampling::DEFAULT
            };
            let strata = draw(60, 60, &s).unwrap();
            let (p, se) = estimate(&strata, &sample_of(&strata, 60));
            ps.push(p);
            vs.push(se * se);
        }
        let n = runs as f64;
        let mean = ps.iter().sum::<f64>() / n;
        let var = ps.iter().map(|p| (p - mean).powi(2)).sum::<f64>() / (n - 1.0);
        let mean_v = vs.iter().sum::<f64>() / n;
        assert!(var > 0.0);
        assert!(
            (mean - exact).abs() < 4.0 * (var / n).sqrt(),
            "mean {mean} vs grid {exact}"
        );
        assert!(
            (mean_v / var - 1.0).abs() < 0.1,
            "mean V̂ {mean_v} vs var {var}"
        );
    }

    proptest! {
        /// Same seed, same sample; the estimate is a fraction and its error finite.
        #[test]
        fn draws_are_reproducible(seed in any::<u64>(), nt in 1usize..40, no in 1usize..40,
                                  block in 1usize..6, per in 2usize..5) {
            let s = BasinSampling { block, per_block: per, seed };
            let a = draw(nt, no, &s).unwrap();
            prop_assert_eq!(&a, &draw(nt, no, &s).unwrap());
            let (p, se) = estimate(&a, &sample_of(&a, nt));
            prop_assert!((0.0..=1.0).contains(&p));
            prop_assert!(se.is_finite() && se >= 0.0);
        }
    }
}

#[cfg(test)]
mod walker_tests {
    use super::*;
    use crate::basin::{GridAxis, basin};
    use crate::card::closed_loop_fixed_point;
    use crate::map::Control;
    use biped_dynamics::{ModelParams, SimOptions, Variant};
    use qpdw_control::ControlVector;

    /// On the walker: a 24 × 24 grid around a closed-loop gait's basin boundary. Each
    /// seed's sampled fraction (a third of the cells) is within 3 of its standard
    /// errors of the full grid's fraction, the errors are not all zero (the boundary is
    /// crossed), and one thread gives the same estimate bit for bit.
    #[test]
    fn sampled_fraction_agrees_with_the_full_grid_within_its_error() {
        let model = ModelParams::default().check(Variant::KneeFree).unwrap();
        let tau = ControlVector::new(1.0, 0.2, 0.9, 0.5).unwrap();
        let gait = closed_loop_fixed_point(&model, tau).unwrap();
        let map = StrideMap::with_options(model, Control::Intermittent(tau), SimOptions::default())
            .unwrap();
        let s = BasinSettings {
            theta: GridAxis {
                min: 0.3,
                max: 0.8,
                count: 24,
            },
            omega: GridAxis {
                min: 0.6,
                max: 1.6,
                count: 24,
            },
            max_steps: 20,
            tolerance: 1e-3,
        };
        let full = basin(&map, &gait, &s).unwrap();
        let exact = full.counts.converged as f64 / full.cells.len() as f64;
        assert!(exact > 0.05 && exact < 0.95, "{exact}");
        let mut errors = Vec::new();
        for seed in 0..4 {
            let sampling = BasinSampling {
                seed,
                ..BasinSampling::DEFAULT
            };
            let e = sampled_fraction(&map, &gait, &s, &sampling).unwrap();
            assert_eq!((e.sampled, e.cells), (192, 576));
            assert!(
                (e.fraction - exact).abs() <= 3.0 * e.standard_error + 1e-12,
                "seed {seed}: {} ± {} vs {exact}",
                e.fraction,
                e.standard_error
            );
            errors.push(e.standard_error);
            if seed == 0 {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(1)
                    .build()
                    .unwrap();
                let one = pool
                    .install(|| sampled_fraction(&map, &gait, &s, &sampling))
                    .unwrap();
                assert_eq!(one, e);
            }
        }
        assert!(errors.iter().any(|&e| e > 0.0), "{errors:?}");
    }
}
