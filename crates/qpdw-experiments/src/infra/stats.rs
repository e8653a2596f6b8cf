//! Small, deterministic statistics for learning curves and many-seed results.
//!
//! **Determinism.** Every function here is a plain serial loop over its input in index order.
//! Floating-point addition is not associative, so a parallel or tree-shaped sum (rayon's
//! `sum()`, SIMD reductions) can change the last bits of a mean depending on the thread
//! count. The experiments promise results that are identical bit for bit for any number of
//! threads, so seeds may be *run* in parallel, but their results are collected in seed order
//! and reduced here, serially.
//!
//! **Conventions.**
//! - Empty input gives `None` (never a panic, never a silent NaN).
//! - Inputs are expected to be finite. A NaN propagates through [`mean`] and
//!   [`std_dev`]; order statistics sort with [`f64::total_cmp`], so they never panic
//!   (positive NaNs sort last, negative NaNs first).
//! - [`std_dev`] is the *sample* standard deviation (divisor n − 1); a single value has
//!   spread 0.
//! - [`quantile`] interpolates linearly between order statistics (Hyndman & Fan type 7, the
//!   default of R and NumPy): for sorted x₀ ≤ … ≤ x_{n−1} and p ∈ \[0, 1\], h = (n − 1)·p and
//!   Q(p) = x_⌊h⌋ + (h − ⌊h⌋)·(x_⌊h⌋+1 − x_⌊h⌋). So Q(0) is the minimum, Q(1) the maximum and
//!   Q(0.5) the usual median.

use serde::{Deserialize, Serialize};

/// Errors of the across-series aggregation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StatsError {
    /// No series were given.
    #[error("no series to aggregate")]
    NoSeries,
    /// The series do not all have the same length.
    #[error("series {index} has length {got}, series 0 has length {expected}")]
    LengthMismatch {
        /// Index of the first offending series.
        index: usize,
        /// Length of series 0.
        expected: usize,
        /// Length of the offending series.
        got: usize,
    },
    /// A quantile level outside \[0, 1\] (or NaN) was requested.
    #[error("quantile level {0} is outside [0, 1]")]
    BadQuantile(f64),
}

/// Centred moving average over ±`k` neighbours.
///
/// `out[i]` is the mean of `xs[i−k ..= i+k]` intersected with the valid indices, so at the
/// edges it averages over the *available* window only (the first value averages
/// `xs[0 ..= k]`, i.e. k + 1 values rather than 2k + 1). The output has the length of the
/// input; `k = 0` returns a copy. The paper's Fig. 8 uses k = 20 (±20 episodes).
///
/// Each window is summed afresh, serially (O(n·k)), so the result does not depend on a
/// running sum's rounding history and every entry is reproducible on its own.
pub fn moving_average(xs: &[f64], k: usize) -> Vec<f64> {
    let n = xs.len();
    (0..n)
        .map(|i| {
            let lo = i.saturating_sub(k);
            let hi = (i + k).min(n - 1);
            let mut sum = 0.0;
            for &x in &xs[lo..=hi] {
                sum += x;
            }
            sum / (hi - lo + 1) as f64
        })
        .collect()
}

/// Arithmetic mean (serial sum in index order); `None` if empty.
pub fn mean(xs: &[f64]) -> Option<f64> {
    if xs.is_empty() {
        return None;
    }
    let mut sum = 0.0;
    for &x in xs {
        sum += x;
    }
    Some(sum / xs.len() as f64)
}

/// Sample standard deviation (divisor n − 1, two-pass for accuracy); `Some(0.0)` for a single
/// value, `None` if empty.
pub fn std_dev(xs: &[f64]) -> Option<f64> {
    let m = mean(xs)?;
    if xs.len() == 1 {
        return Some(0.0);
    }
    let mut ss = 0.0;
    for &x in xs {
        let d = x - m;
        ss += d * d;
    }
    Some((ss / (xs.len() - 1) as f64).sqrt())
}

/// Smallest value (by [`f64::total_cmp`]); `None` if empty.
pub fn min(xs: &[f64]) -> Option<f64> {
    xs.iter().copied().min_by(f64::total_cmp)
}

/// Largest value (by [`f64::total_cmp`]); `None` if empty.
pub fn max(xs: &[f64]) -> Option<f64> {
    xs.iter().copied().max_by(f64::total_cmp)
}

/// A sorted copy (by [`f64::total_cmp`]).
fn sorted(xs: &[f64]) -> Vec<f64> {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    v
}

/// Type-7 quantile of already sorted, non-empty data.
fn quantile_sorted(sorted: &[f64], p: f64) -> f64 {
    let n = sorted.len();
    let h = (n - 1) as f64 * p;
    let lo = h.floor() as usize;
    if lo + 1 >= n {
        return sorted[n - 1];
    }
    let frac = h - lo as f64;
    if frac == 0.0 {
        // Exact order statistic: no arithmetic, so e.g. ±inf data do not produce NaN.
        return sorted[lo];
    }
    sorted[lo] + frac * (sorted[lo + 1] - sorted[lo])
}

fn valid_level(p: f64) -> bool {
    (0.0..=1.0).contains(&p)
}

/// The `p`-quantile with linear interpolation (type 7, see the module docs).
///
/// `None` if `xs` is empty or `p` is not in \[0, 1\].
pub fn quantile(xs: &[f64], p: f64) -> Option<f64> {
    if xs.is_empty() || !valid_level(p) {
        return None;
    }
    Some(quantile_sorted(&sorted(xs), p))
}

/// Several quantiles at once (one sort); `None` if `xs` is empty or any level is outside
/// \[0, 1\].
pub fn quantiles(xs: &[f64], ps: &[f64]) -> Option<Vec<f64>> {
    if xs.is_empty() || !ps.iter().all(|&p| valid_level(p)) {
        return None;
    }
    let s = sorted(xs);
    Some(ps.iter().map(|&p| quantile_sorted(&s, p)).collect())
}

/// Median, i.e. [`quantile`] at 0.5 (the mean of the two middle values for even n).
pub fn median(xs: &[f64]) -> Option<f64> {
    quantile(xs, 0.5)
}

/// A five-number summary plus mean and standard deviation of one sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Number of values.
    pub n: usize,
    /// Arithmetic mean.
    pub mean: f64,
    /// Sample standard deviation (0 for n = 1).
    pub std_dev: f64,
    /// Minimum.
    pub min: f64,
    /// 25th percentile (type 7).
    pub q25: f64,
    /// Median.
    pub median: f64,
    /// 75th percentile (type 7).
    pub q75: f64,
    /// Maximum.
    pub max: f64,
}

/// Summarises one sample; `None` if empty.
pub fn summarize(xs: &[f64]) -> Option<Summary> {
    let q = quantiles(xs, &[0.0, 0.25, 0.5, 0.75, 1.0])?;
    Some(Summary {
        n: xs.len(),
        mean: mean(xs)?,
        std_dev: std_dev(xs)?,
        min: q[0],
        q25: q[1],
        median: q[2],
        q75: q[3],
        max: q[4],
    })
}

/// Pointwise statistics of several equal-length series (e.g. one learning curve per seed):
/// entry `i` of every field summarises `{series[s][i] : s}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeriesBand {
    /// Number of series aggregated.
    pub n_series: usize,
    /// Quantile level of [`SeriesBand::lower`] (0.25 for [`aggregate`]).
    pub lower_level: f64,
    /// Quantile level of [`SeriesBand::upper`] (0.75 for [`aggregate`]).
    pub upper_level: f64,
    /// Pointwise mean.
    pub mean: Vec<f64>,
    /// Pointwise sample standard deviation (0 when there is one series).
    pub std_dev: Vec<f64>,
    /// Pointwise median.
    pub median: Vec<f64>,
    /// Pointwise lower quantile (at [`SeriesBand::lower_level`]).
    pub lower: Vec<f64>,
    /// Pointwise upper quantile (at [`SeriesBand::upper_level`]).
    pub upper: Vec<f64>,
    /// Pointwise minimum.
    pub min: Vec<f64>,
    /// Pointwise maximum.
    pub max: Vec<f64>,
}

impl SeriesBand {
    /// Length of each aggregated series.
    pub fn len(&self) -> usize {
        self.mean.len()
    }

    /// Whether the aggregated series are empty.
    pub fn is_empty(&self) -> bool {
        self.mean.is_empty()
    }
}

/// Aggregates equal-length series into mean, spread, the 25th–75th percentile band and the
/// min/max envelope. Series are reduced in the order given (seed order).
pub fn aggregate<S: AsRef<[f64]>>(series: &[S]) -> Result<SeriesBand, StatsError> {
    aggregate_with_levels(series, 0.25, 0.75)
}

/// Like [`aggregate`] with chosen quantile levels for the band (e.g. 0.1 and 0.9).
pub fn aggregate_with_levels<S: AsRef<[f64]>>(
    series: &[S],
    lower_level: f64,
    upper_level: f64,
) -> Result<SeriesBand, StatsError> {
    for p in [lower_level, upper_level] {
        if !valid_level(p) {
            return Err(StatsError::BadQuantile(p));
        }
    }
    let first = series.first().ok_or(StatsError::NoSeries)?;
    let len = first.as_ref().len();
    if let Some((index, s)) = series
        .iter()
        .enumerate()
        .find(|(_, s)| s.as_ref().len() != len)
    {
        return Err(StatsError::LengthMismatch {
            index,
            expected: len,
            got: s.as_ref().len(),
        });
    }
    let mut band = SeriesBand {
        n_series: series.len(),
        lower_level,
        upper_level,
        mean: Vec::with_capacity(len),
        std_dev: Vec::with_capacity(len),
        median: Vec::with_capacity(len),
        lower: Vec::with_capacity(len),
        upper: Vec::with_capacity(len),
        min: Vec::with_capacity(len),
        max: Vec::with_capacity(len),
    };
    let mut column = Vec::with_capacity(series.len());
    for i in 0..len {
        column.clear();
        column.extend(series.iter().map(|s| s.as_ref()[i]));
        // Non-empty by construction, so the unwraps cannot fail.
        band.mean.push(mean(&column).unwrap_or(f64::NAN));
        band.std_dev.push(std_dev(&column).unwrap_or(f64::NAN));
        let s = sorted(&column);
        band.min.push(s[0]);
        band.lower.push(quantile_sorted(&s, lower_level));
        band.median.push(quantile_sorted(&s, 0.5));
        band.upper.push(quantile_sorted(&s, upper_level));
        band.max.push(s[s.len() - 1]);
    }
    Ok(band)
}

/// Index of the first element satisfying `pred` (e.g. the first episode that walks 20
/// steps); `None` if there is none.
pub fn first_index<T>(xs: &[T], pred: impl FnMut(&T) -> bool) -> Option<usize> {
    xs.iter().position(pred)
}

/// Fraction of elements satisfying `pred`, in \[0, 1\] (e.g. the share of seeds that walk
/// 20 steps by episode 500); `None` if `xs` is empty.
pub fn success_rate<T>(xs: &[T], mut pred: impl FnMut(&T) -> bool) -> Option<f64> {
    if xs.is_empty() {
        return None;
    }
    let hits = xs.iter().filter(|x| pred(x)).count();
    Some(hits as f64 / xs.len() as f64)
}

/// The median, with +∞ allowed in the data: an infinite middle value gives `None`
/// (instead of the NaN that interpolating ∞ − ∞ would give).
pub fn median_with_infinity(xs: &[f64]) -> Option<f64> {
    let m = median(&xs.iter().map(|x| x.min(f64::MAX)).collect::<Vec<_>>())?;
    (m < f64::MAX / 2.0).then_some(m)
}

/// z of a two-sided 95 % normal interval.
pub const Z95: f64 = 1.959_963_984_540_054;

/// The Wilson score interval of a success probability from `successes` of `n` trials
/// at normal quantile `z` ([`Z95`] for 95 %), as (lower, upper) in \[0, 1\]; `None` for
/// no trials or more successes than trials. Why Wilson: a count of seeds near 0 or n
/// (15 of 16 stable gaits) is where the plain p̂ ± z·√(p̂(1 − p̂)/n) interval collapses
/// or leaves \[0, 1\]; Wilson's keeps its coverage there.
pub fn wilson_interval(successes: usize, n: usize, z: f64) -> Option<(f64, f64)> {
    if n == 0 || successes > n {
        return None;
    }
    let (k, n) = (successes as f64, n as f64);
    let p = k / n;
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    Some(((centre - half).max(0.0), (centre + half).min(1.0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Known values (Newcombe 1998, table I: 81/263 → 0.2553–0.3662; and 14/16 by the
    /// closed form, 0.6398–0.9650), the ends 0/n and n/n touch 0 and 1, and bad counts
    /// are refused.
    #[test]
    fn wilson_intervals_match_known_values() {
        let (lo, hi) = wilson_interval(81, 263, Z95).unwrap();
        approx::assert_abs_diff_eq!(lo, 0.2553, epsilon = 5e-5);
        approx::assert_abs_diff_eq!(hi, 0.3662, epsilon = 5e-5);
        let (lo, hi) = wilson_interval(14, 16, Z95).unwrap();
        approx::assert_abs_diff_eq!(lo, 0.6398, epsilon = 5e-5);
        approx::assert_abs_diff_eq!(hi, 0.9650, epsilon = 5e-5);
        let (lo, hi) = wilson_interval(0, 16, Z95).unwrap();
        assert_eq!(lo, 0.0);
        assert!(hi > 0.15 && hi < 0.25, "{hi}");
        let (lo, hi) = wilson_interval(16, 16, Z95).unwrap();
        assert!((hi - 1.0).abs() < 1e-12 && lo > 0.75, "{lo} {hi}");
        assert_eq!(wilson_interval(3, 0, Z95), None);
        assert_eq!(wilson_interval(5, 4, Z95), None);
    }

    #[test]
    fn moving_average_known_sequence() {
        let xs = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let ma = moving_average(&xs, 1);
        // Edges average over the available window only.
        assert_eq!(ma, vec![1.5, 2.0, 3.0, 4.0, 5.0, 5.5]);
        let ma2 = moving_average(&xs, 2);
        assert_eq!(ma2, vec![2.0, 2.5, 3.0, 4.0, 4.5, 5.0]);
        assert_eq!(moving_average(&xs, 0), xs.to_vec());
        // A window wider than the data: every entry is the global mean.
        assert!(moving_average(&xs, 100).iter().all(|&m| m == 3.5));
        assert!(moving_average(&[], 20).is_empty());
        // ±20 on a step function: far from the step it is exact, at the step it is half.
        let step: Vec<f64> = (0..100).map(|i| if i < 50 { 0.0 } else { 20.0 }).collect();
        let m = moving_average(&step, 20);
        assert_eq!(m[10], 0.0);
        assert_eq!(m[90], 20.0);
        assert_eq!(m[49], 20.0 * 20.0 / 41.0);
    }

    #[test]
    fn mean_std_known_data() {
        let xs = [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0];
        assert_eq!(mean(&xs), Some(5.0));
        // Sum of squared deviations is 32; sample variance 32/7.
        assert!((std_dev(&xs).unwrap() - (32.0f64 / 7.0).sqrt()).abs() < 1e-15);
        assert_eq!(std_dev(&[3.0]), Some(0.0));
        assert_eq!(mean(&[]), None);
        assert_eq!(std_dev(&[]), None);
        assert_eq!(min(&xs), Some(2.0));
        assert_eq!(max(&xs), Some(9.0));
        assert_eq!(min(&[]), None);
    }

    #[test]
    fn quantiles_linear_interpolation() {
        // Unsorted input; sorted: 1 2 3 4 5 6 7 8 9 10.
        let xs = [7.0, 1.0, 10.0, 3.0, 2.0, 9.0, 4.0, 8.0, 5.0, 6.0];
        assert_eq!(quantile(&xs, 0.0), Some(1.0));
        assert_eq!(quantile(&xs, 1.0), Some(10.0));
        assert_eq!(median(&xs), Some(5.5));
        // h = 9 * 0.25 = 2.25 → 3 + 0.25 * (4 - 3)
        assert_eq!(quantile(&xs, 0.25), Some(3.25));
        assert_eq!(quantile(&xs, 0.75), Some(7.75));
        let q = quantiles(&xs, &[0.1, 0.9]).unwrap();
        assert!((q[0] - 1.9).abs() < 1e-12 && (q[1] - 9.1).abs() < 1e-12);
        assert_eq!(median(&[1.0, 3.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0]), Some(4.0));
        assert_eq!(quantile(&xs, 1.5), None);
        assert_eq!(quantile(&xs, f64::NAN), None);
        assert_eq!(quantile(&[], 0.5), None);
        // Infinite data at exact order statistics stays well defined.
        assert_eq!(
            quantile(&[f64::NEG_INFINITY, 0.0, f64::INFINITY], 0.5),
            Some(0.0)
        );
    }

    #[test]
    fn summary_matches_parts() {
        let xs = [5.0, 1.0, 3.0];
        let s = summarize(&xs).unwrap();
        assert_eq!(s.n, 3);
        assert_eq!(
            (s.min, s.q25, s.median, s.q75, s.max),
            (1.0, 2.0, 3.0, 4.0, 5.0)
        );
        assert_eq!(s.mean, 3.0);
        assert_eq!(s.std_dev, 2.0);
        assert!(summarize(&[]).is_none());
    }

    #[test]
    fn aggregate_across_seeds() {
        let seeds = vec![
            vec![1.0, 10.0, 0.0],
            vec![2.0, 20.0, 0.0],
            vec![3.0, 30.0, 0.0],
            vec![4.0, 40.0, 0.0],
            vec![5.0, 50.0, 0.0],
        ];
        let b = aggregate(&seeds).unwrap();
        assert_eq!(b.n_series, 5);
        assert_eq!(b.len(), 3);
        assert_eq!(b.mean, vec![3.0, 30.0, 0.0]);
        assert_eq!(b.median, vec![3.0, 30.0, 0.0]);
        assert_eq!(b.lower, vec![2.0, 20.0, 0.0]);
        assert_eq!(b.upper, vec![4.0, 40.0, 0.0]);
        assert_eq!(b.min, vec![1.0, 10.0, 0.0]);
        assert_eq!(b.max, vec![5.0, 50.0, 0.0]);
        assert_eq!(b.std_dev[2], 0.0);
        assert!((b.std_dev[0] - 2.5f64.sqrt()).abs() < 1e-15);

        let err = aggregate(&[vec![1.0, 2.0], vec![1.0]]).unwrap_err();
        assert_eq!(
            err,
            StatsError::LengthMismatch {
                index: 1,
                expected: 2,
                got: 1
            }
        );
        assert_eq!(
            aggregate::<Vec<f64>>(&[]).unwrap_err(),
            StatsError::NoSeries
        );
        assert!(matches!(
            aggregate_with_levels(&seeds, 0.1, 1.1),
            Err(StatsError::BadQuantile(_))
        ));
        let one = aggregate(&[vec![7.0]]).unwrap();
        assert_eq!((one.mean[0], one.std_dev[0], one.lower[0]), (7.0, 0.0, 7.0));
        // Serialises through JSON and back unchanged.
        let json = serde_json::to_string(&b).unwrap();
        assert_eq!(serde_json::from_str::<SeriesBand>(&json).unwrap(), b);
    }

    #[test]
    fn aggregation_is_order_sensitive_only_through_its_documented_order() {
        // The same input always gives the same bits (no hidden parallelism).
        let seeds: Vec<Vec<f64>> = (0..16)
            .map(|s| {
                (0..50)
                    .map(|i| ((s * 31 + i * 7) % 13) as f64 * 0.1)
                    .collect()
            })
            .collect();
        let a = aggregate(&seeds).unwrap();
        let b = aggregate(&seeds).unwrap();
        for (x, y) in a.mean.iter().zip(&b.mean) {
            assert_eq!(x.to_bits(), y.to_bits());
        }
    }

    #[test]
    fn first_index_and_success_rate() {
        let steps = [3usize, 5, 20, 7, 20];
        assert_eq!(first_index(&steps, |&s| s >= 20), Some(2));
        assert_eq!(first_index(&steps, |&s| s > 20), None);
        assert_eq!(success_rate(&steps, |&s| s >= 20), Some(0.4));
        let flags = [true, false, true, true];
        assert_eq!(success_rate(&flags, |&b| b), Some(0.75));
        assert_eq!(success_rate::<bool>(&[], |&b| b), None);
    }
}
