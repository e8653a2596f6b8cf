//! The DOP853 step: stage evaluations, the 8th-order solution with its 5th/3rd-order
//! error estimate, Hairer's initial step size and the PI step-size controller.

use super::*;

/// Unit roundoff as in `dop853.f` (`UROUND = 2.3D-16`).
pub(super) const UROUND: f64 = 2.3e-16;
/// Safety factor of the step-size controller (`dop853.f` default).
pub(super) const SAFE: f64 = 0.9;
/// Smallest allowed ratio `h_new / h` (`FAC1` in `dop853.f`).
pub(super) const FAC_MIN: f64 = 0.333;
/// Largest allowed ratio `h_new / h` (`FAC2` in `dop853.f`).
pub(super) const FAC_MAX: f64 = 6.0;
/// Exponent of the controller, `1/8` (`EXPO1` with `β = 0`).
pub(super) const EXPO: f64 = 1.0 / 8.0;
/// Exponent of the previous error in the PI step-size controller (dop853.f uses 0; a
/// small β = 0.05 halves the rejections of the walker's knee-swing phases for ~7 % fewer
/// right-hand-side evaluations, measured on a 50-step controlled walk).
pub(super) const BETA: f64 = 0.05;
/// Consecutive non-finite step attempts tolerated before [`IntegrateError::NonFinite`].
pub(super) const MAX_NONFINITE: usize = 64;

/// `y + h·Σ a_j k_j` over the sparse row `row` (sum first, as in `dop853.f`; the loop
/// order keeps the contiguous state index innermost so it vectorises).
#[inline(always)]
pub(super) fn stage_state<const N: usize, const M: usize>(
    y: &[f64; N],
    h: f64,
    k: &[[f64; N]; 16],
    row: &[(usize, f64); M],
) -> [f64; N] {
    let mut s = [0.0; N];
    for &(j, a) in row {
        for (si, kj) in s.iter_mut().zip(&k[j]) {
            *si += a * kj;
        }
    }
    let mut out = [0.0; N];
    for i in 0..N {
        out[i] = y[i] + h * s[i];
    }
    out
}

/// `Σ a_j k_j` over the sparse row `row`, for all components.
#[inline(always)]
pub(super) fn row_sums<const N: usize, const M: usize>(
    k: &[[f64; N]; 16],
    row: &[(usize, f64); M],
) -> [f64; N] {
    let mut s = [0.0; N];
    for &(j, a) in row {
        for (si, kj) in s.iter_mut().zip(&k[j]) {
            *si += a * kj;
        }
    }
    s
}

pub(super) fn all_finite<const N: usize>(v: &[f64; N]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Whether every entry of the stages `k[1..12]` and of `y` is finite, without a branch
/// per entry: `x·0` is 0 for a finite `x` and NaN for an infinite or NaN one, so the
/// sum is NaN exactly when some entry is not finite.
#[inline]
pub(super) fn stages_finite<const N: usize>(y: &[f64; N], k: &[[f64; N]; 16]) -> bool {
    let mut acc = [0.0f64; N];
    for row in &k[1..12] {
        for (a, x) in acc.iter_mut().zip(row) {
            *a += x * 0.0;
        }
    }
    let mut sum = 0.0;
    for (a, x) in acc.iter().zip(y) {
        sum += a + x * 0.0;
    }
    !sum.is_nan()
}

/// One DOP853 step of size `h` from `(t, y)`; `k[0]` must hold `f(t, y)`. Fills stages
/// `k[1..12]` and returns the 8th-order solution and the DOP853 error norm (NaN if any
/// stage or the solution is not finite).
#[inline]
pub(super) fn rk_step<S: HybridOde<N>, const N: usize>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    h: f64,
    k: &mut [[f64; N]; 16],
    tol: &Tolerances,
    stats: &mut Stats,
) -> ([f64; N], f64) {
    let stage = |i: usize, ts: f64, ys: &[f64; N], k: &mut [[f64; N]; 16]| {
        sys.rhs(ts, ys, &mut k[i]);
    };
    rk_step_with(y, t, h, k, tol, stats, sys.error_components(), stage)
}

/// [`rk_step`], also asking the system for its stage-sampled guards at the stage states
/// 1–10 (into `samples[i]` for stage `i`, see [`StageSampled::rhs_sampled`]).
#[inline]
#[allow(clippy::too_many_arguments)] // rk_step's arguments plus the sample rows
pub(super) fn rk_step_sampled<S: StageSampled<N>, const N: usize>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    h: f64,
    k: &mut [[f64; N]; 16],
    tol: &Tolerances,
    stats: &mut Stats,
    samples: &mut StageSamples,
) -> ([f64; N], f64) {
    // Stage 11 sits at c = 1 off the solution; the screen uses the step's end there
    // (see `STAGE_ORDER`), so its guards are not asked for.
    let stage = |i: usize, ts: f64, ys: &[f64; N], k: &mut [[f64; N]; 16]| {
        if i == 11 {
            sys.rhs(ts, ys, &mut k[i]);
        } else {
            sys.rhs_sampled(ts, ys, &mut k[i], &mut samples[i]);
        }
    };
    rk_step_with(y, t, h, k, tol, stats, sys.error_components(), stage)
}

/// The DOP853 step of [`rk_step`] with the stage evaluation `stage(i, t_i, y_i, k)`
/// (which fills `k[i]`) supplied by the caller; `error_components` as
/// [`HybridOde::error_components`].
#[inline(always)]
#[allow(clippy::too_many_arguments)] // rk_step's arguments plus the stage evaluation
pub(super) fn rk_step_with<F, const N: usize>(
    y: &[f64; N],
    t: f64,
    h: f64,
    k: &mut [[f64; N]; 16],
    tol: &Tolerances,
    stats: &mut Stats,
    error_components: usize,
    mut stage: F,
) -> ([f64; N], f64)
where
    F: FnMut(usize, f64, &[f64; N], &mut [[f64; N]; 16]),
{
    let ys = stage_state(y, h, k, &A1);
    stage(1, t + C[1] * h, &ys, k);
    let ys = stage_state(y, h, k, &A2);
    stage(2, t + C[2] * h, &ys, k);
    let ys = stage_state(y, h, k, &A3);
    stage(3, t + C[3] * h, &ys, k);
    let ys = stage_state(y, h, k, &A4);
    stage(4, t + C[4] * h, &ys, k);
    let ys = stage_state(y, h, k, &A5);
    stage(5, t + C[5] * h, &ys, k);
    let ys = stage_state(y, h, k, &A6);
    stage(6, t + C[6] * h, &ys, k);
    let ys = stage_state(y, h, k, &A7);
    stage(7, t + C[7] * h, &ys, k);
    let ys = stage_state(y, h, k, &A8);
    stage(8, t + C[8] * h, &ys, k);
    let ys = stage_state(y, h, k, &A9);
    stage(9, t + C[9] * h, &ys, k);
    let ys = stage_state(y, h, k, &A10);
    stage(10, t + C[10] * h, &ys, k);
    let ys = stage_state(y, h, k, &A11);
    stage(11, t + h, &ys, k);
    stats.rhs_evals += 11;

    let sb = row_sums(k, &B);
    let sbhh = row_sums(k, &BHH);
    let se5 = row_sums(k, &E5);
    let mut y_new = [0.0; N];
    let mut err5 = 0.0;
    let mut err3 = 0.0;
    let n_err = error_components.clamp(1, N);
    for i in 0..N {
        y_new[i] = y[i] + h * sb[i];
        if i >= n_err {
            continue;
        }
        let sk = tol.atol + tol.rtol * y[i].abs().max(y_new[i].abs());
        let e3 = (sb[i] - sbhh[i]) / sk;
        let e5 = se5[i] / sk;
        err3 += e3 * e3;
        err5 += e5 * e5;
    }
    let finite = stages_finite(&y_new, k);
    if !finite {
        return (y_new, f64::NAN);
    }
    let err = if err5 == 0.0 && err3 == 0.0 {
        0.0
    } else {
        h.abs() * err5 / (n_err as f64 * (err5 + 0.01 * err3)).sqrt()
    };
    (y_new, err)
}
/// The step size to try from `t`: `h`, or the rest of the interval when the step is the
/// `last` one (`Some(t_end)`); a collapsed step size is an error.
pub(super) fn clip_step(
    tol: &Tolerances,
    t: f64,
    h: f64,
    last: Option<f64>,
) -> Result<f64, IntegrateError> {
    match last {
        Some(t_end) => Ok(t_end - t),
        None if h < tol.h_min || 0.1 * h <= t.abs() * UROUND => {
            Err(IntegrateError::StepSizeCollapse { t, h })
        }
        None => Ok(h),
    }
}

/// Hairer's initial step-size heuristic (`HINIT` in `dop853.f`, order 8); `f0` is
/// `f(t, y)`.
pub(super) fn hinit<S: HybridOde<N>, const N: usize>(
    sys: &S,
    tol: &Tolerances,
    stats: &mut Stats,
    t: f64,
    y: &[f64; N],
    f0: &[f64; N],
) -> f64 {
    let (atol, rtol, h_max) = (tol.atol, tol.rtol, tol.h_max);
    // Only the error-controlled components: a quadrature that starts at 0 with a
    // nonzero rate would otherwise make the first step absurdly small.
    let n_err = sys.error_components().clamp(1, N);
    let mut dnf = 0.0;
    let mut dny = 0.0;
    for i in 0..n_err {
        let sk = atol + rtol * y[i].abs();
        dnf += (f0[i] / sk).powi(2);
        dny += (y[i] / sk).powi(2);
    }
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    h = h.min(h_max);
    // Explicit Euler step; shrink if it lands where f is not finite (bounded).
    let mut f1 = [0.0; N];
    let mut der2 = f64::NAN;
    for _ in 0..12 {
        let mut y1 = [0.0; N];
        for i in 0..N {
            y1[i] = y[i] + h * f0[i];
        }
        sys.rhs(t + h, &y1, &mut f1);
        stats.rhs_evals += 1;
        if all_finite(&f1) {
            let mut s = 0.0;
            for i in 0..n_err {
                let sk = atol + rtol * y[i].abs();
                s += ((f1[i] - f0[i]) / sk).powi(2);
            }
            der2 = s.sqrt() / h;
            break;
        }
        h *= 0.1;
    }
    if !der2.is_finite() {
        return h;
    }
    let der12 = der2.abs().max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 {
        (1e-6f64).max(h * 1e-3)
    } else {
        (0.01 / der12).powf(1.0 / 8.0)
    };
    (100.0 * h).min(h1).min(h_max)
}

/// Step-size control state of one call: the PI controller's memory and the rejection
/// bookkeeping.
pub(super) struct StepControl {
    /// Error norm of the last accepted step.
    pub(super) err_old: f64,
    /// Whether the last attempt was rejected (the next accepted step may not grow).
    pub(super) reject: bool,
    /// Consecutive attempts with non-finite values.
    pub(super) nonfinite: usize,
}

impl StepControl {
    /// The step size after an accepted step of size `h` with error norm `err`
    /// (PI control, Gustafsson; Hairer's β: damps the step-size oscillation that
    /// otherwise rejects every few steps while a knee swings into its stop). `clipped`
    /// is the step size proposed before a last step was clipped to `t_end`. An accepted
    /// step also ends a run of non-finite attempts.
    pub(super) fn next_step_size(
        &mut self,
        err: f64,
        h: f64,
        clipped: Option<f64>,
        h_max: f64,
    ) -> f64 {
        self.nonfinite = 0;
        let fac11 = err.powf(EXPO);
        let fac =
            (1.0 / FAC_MAX).max((1.0 / FAC_MIN).min(fac11 / (self.err_old.powf(BETA) * SAFE)));
        self.err_old = err.max(1e-4);
        let mut h_new = (h / fac).min(h_max);
        if self.reject {
            h_new = h_new.min(h);
        }
        self.reject = false;
        if let Some(h_proposed) = clipped {
            // A step clipped to t_end says little about the natural step size.
            h_new = h_new.max(h_proposed.min(h_max));
        }
        h_new
    }
}

/// Outcome of one step attempt.
pub(super) enum Attempt<const N: usize> {
    /// Error within tolerance; `k[12]` holds the FSAL evaluation at the new point.
    Accepted { y_new: [f64; N], err: f64 },
    /// Try again with this step size.
    Rejected { h_retry: f64 },
}

#[cfg(test)]
mod tests {
    use super::stages_finite;

    /// Finite values, however large, pass; one infinite or NaN entry in any stage
    /// `1..12` or in `y` fails; the other stages are not read.
    #[test]
    fn stages_finite_finds_any_non_finite_entry() {
        let y = [1.0, -1e308, 0.0];
        let mut k = [[f64::MAX, -0.0, 1e-300]; 16];
        k[0] = [f64::NAN; 3];
        k[12] = [f64::INFINITY; 3];
        assert!(stages_finite(&y, &k));
        for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            for row in 1..12 {
                for i in 0..3 {
                    let mut kk = k;
                    kk[row][i] = bad;
                    assert!(!stages_finite(&y, &kk), "{bad} at stage {row}, entry {i}");
                }
            }
            let mut yy = y;
            yy[2] = bad;
            assert!(!stages_finite(&yy, &k));
        }
    }
}
