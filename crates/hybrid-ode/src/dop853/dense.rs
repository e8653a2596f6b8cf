//! DOP853's 7th-order continuous extension of an accepted step (`CONTD8`).

use super::*;

/// Dense output of one accepted step: DOP853's 7th-order continuous extension.
///
/// Valid on `[t_start(), t_end()]`; evaluating outside extrapolates the polynomial.
/// When the step ended on an event, `t_end()` is the event time (the polynomial still
/// spans the whole accepted step).
#[derive(Clone, Debug)]
pub struct DenseStep<const N: usize> {
    pub(super) t_a: f64,
    pub(super) t_b: f64,
    pub(super) h: f64,
    pub(super) y_a: [f64; N],
    pub(super) f: [[f64; N]; 7],
}

impl<const N: usize> DenseStep<N> {
    /// Start of the interval covered.
    pub fn t_start(&self) -> f64 {
        self.t_a
    }

    /// End of the interval covered (the step end, or the event time).
    pub fn t_end(&self) -> f64 {
        self.t_b
    }

    /// Length of the underlying accepted step (`≥ t_end() − t_start()`).
    pub fn step_size(&self) -> f64 {
        self.h
    }

    /// Interpolated state at `t`.
    pub fn eval(&self, t: f64) -> [f64; N] {
        let mut out = [0.0; N];
        self.eval_into(t, &mut out);
        out
    }

    /// Interpolated state at `t`, written into `out`.
    pub fn eval_into(&self, t: f64, out: &mut [f64; N]) {
        let x = (t - self.t_a) / self.h;
        let x1 = 1.0 - x;
        for (i, o) in out.iter_mut().enumerate() {
            let f = |r: usize| self.f[r][i];
            *o = self.y_a[i]
                + x * (f(0)
                    + x1 * (f(1) + x * (f(2) + x1 * (f(3) + x * (f(4) + x1 * (f(5) + x * f(6)))))));
        }
    }

    /// Interpolated component `i` at `t`.
    pub fn eval_component(&self, i: usize, t: f64) -> f64 {
        let x = (t - self.t_a) / self.h;
        let x1 = 1.0 - x;
        let f = |r: usize| self.f[r][i];
        self.y_a[i]
            + x * (f(0)
                + x1 * (f(1) + x * (f(2) + x1 * (f(3) + x * (f(4) + x1 * (f(5) + x * f(6)))))))
    }

    /// Build from an accepted step; `k[0]` = `f(t, y)`, `k[1..12]` the stages and
    /// `k[12]` = `f(t + h, y_new)`. Computes the three extra stages into `k[13..16]`.
    /// Returns `None` if they are not finite.
    pub(super) fn build<S: HybridOde<N>>(
        sys: &S,
        t: f64,
        y: &[f64; N],
        y_new: &[f64; N],
        h: f64,
        k: &mut [[f64; N]; 16],
        stats: &mut Stats,
    ) -> Option<Self> {
        let ys = stage_state(y, h, k, &A13);
        sys.rhs(t + C[13] * h, &ys, &mut k[13]);
        let ys = stage_state(y, h, k, &A14);
        sys.rhs(t + C[14] * h, &ys, &mut k[14]);
        let ys = stage_state(y, h, k, &A15);
        sys.rhs(t + C[15] * h, &ys, &mut k[15]);
        stats.rhs_evals += 3;
        stats.dense_outputs += 1;
        if !k[13..16].iter().all(all_finite) {
            return None;
        }
        let mut f = [[0.0; N]; 7];
        for i in 0..N {
            let dy = y_new[i] - y[i];
            f[0][i] = dy;
            f[1][i] = h * k[0][i] - dy;
            f[2][i] = 2.0 * dy - h * (k[12][i] + k[0][i]);
        }
        for (r, d) in D.iter().enumerate() {
            let s = row_sums(k, d);
            for i in 0..N {
                f[3 + r][i] = h * s[i];
            }
        }
        Some(Self {
            t_a: t,
            t_b: t + h,
            h,
            y_a: *y,
            f,
        })
    }
}
