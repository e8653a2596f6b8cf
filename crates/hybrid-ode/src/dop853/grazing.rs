//! The grazing search of an accepted step: the sample grid (fixed fractions, or the
//! uniform grid of the grazing resolution), the pre-screen on the free cubic Hermite
//! interpolant and on the stage samples, the rate-bound proofs that skip it, and
//! the refinement of flagged guards on the dense output.

use super::*;

/// Iteration bound of the grazing minimiser.
pub(super) const MIN_MAX_ITER: usize = 100;
/// Interior sampling points (fractions of the step) for grazing guards: eight evenly
/// spaced ones plus one close to each end, so extrema near the ends are bracketed too.
pub(super) const THETAS: [f64; 10] = [
    1.0 / 64.0,
    1.0 / 9.0,
    2.0 / 9.0,
    3.0 / 9.0,
    4.0 / 9.0,
    5.0 / 9.0,
    6.0 / 9.0,
    7.0 / 9.0,
    8.0 / 9.0,
    63.0 / 64.0,
];
/// Number of samples per step including both ends.
pub(super) const NS: usize = THETAS.len() + 2;
/// Most interior samples of a step's grazing screen at a finite
/// [`Tolerances::graze_resolution`] (the step size is capped so that they suffice).
pub(super) const FINE_MAX: usize = 126;
/// Capacity of the sample grid.
pub(super) const NS_MAX: usize = FINE_MAX + 2;
/// Guard values at the stage states of one step, by stage index (rows 0 and 12, the
/// step's ends, hold the exact guard values there).
pub(super) type StageSamples = [[f64; MAX_GUARDS]; 13];
/// The stages in the order of their nodes `c_i` (stage 11, at `c = 1` but not on the
/// solution, is left out; row 12 is the step's end): 0, 0.053, 0.079, 0.118, 0.25,
/// 0.28, 0.31, 0.33, 0.6, 0.65, 0.86, 1.
pub(super) const STAGE_ORDER: [usize; NS] = [0, 1, 2, 3, 6, 4, 7, 5, 9, 8, 10, 12];
/// The nodes of [`STAGE_ORDER`] (ascending; the last is the step's end).
pub(super) const STAGE_NODES: [f64; NS] = {
    let mut nodes = [0.0; NS];
    let mut j = 0;
    while j < NS {
        let r = STAGE_ORDER[j];
        nodes[j] = if r == 12 { 1.0 } else { C[r] };
        j += 1;
    }
    nodes
};

/// The free cubic Hermite interpolant of a step (the first three dense-output terms),
/// used to pre-screen grazing guards without the three extra stages.
pub(super) struct Hermite<const N: usize> {
    pub(super) t_a: f64,
    pub(super) h: f64,
    pub(super) y_a: [f64; N],
    pub(super) f: [[f64; N]; 3],
}

impl<const N: usize> Hermite<N> {
    pub(super) fn new(
        t: f64,
        y: &[f64; N],
        y_new: &[f64; N],
        h: f64,
        f_a: &[f64; N],
        f_b: &[f64; N],
    ) -> Self {
        let mut f = [[0.0; N]; 3];
        for i in 0..N {
            let dy = y_new[i] - y[i];
            f[0][i] = dy;
            f[1][i] = h * f_a[i] - dy;
            f[2][i] = 2.0 * dy - h * (f_b[i] + f_a[i]);
        }
        Self {
            t_a: t,
            h,
            y_a: *y,
            f,
        }
    }

    /// The box and the rate bounds of the interpolant over its step (see
    /// [`StepRegion`]). Its derivative `p'(x)/h` is a quadratic in `x = (t − t_a)/h`
    /// (`p(x) = y_a + c₁x + c₂x² + c₃x³`, `p'(0) = h·f_a`, `p'(1) = h·f_b`); its largest
    /// magnitude is at an end or at the vertex. The values stay within the two cones
    /// from the ends, `|y(t) − y(t_end)| ≤ rate·|t − t_end|`. Both are widened by a
    /// relative 1e-9 for the rounding of this arithmetic against the samples'.
    pub(super) fn region(&self, y_b: &[f64; N]) -> StepRegion<N> {
        let mut r = StepRegion {
            t_a: self.t_a,
            t_b: self.t_a + self.h,
            y_lo: [0.0; N],
            y_hi: [0.0; N],
            rate: [0.0; N],
            tied: [0; N],
        };
        // Equal start values and coefficients: the same polynomial, the same path (runs
        // of neighbours only, which is where a system keeps equal components).
        for k in 0..N {
            let j = k.wrapping_sub(1);
            let same = k > 0
                && self.y_a[j].to_bits() == self.y_a[k].to_bits()
                && self.f[0][j].to_bits() == self.f[0][k].to_bits()
                && self.f[1][j].to_bits() == self.f[1][k].to_bits()
                && self.f[2][j].to_bits() == self.f[2][k].to_bits();
            r.tied[k] = if same { r.tied[j] } else { k };
        }
        for (k, &yb) in y_b.iter().enumerate() {
            let (c1, c2, c3) = (
                self.f[0][k] + self.f[1][k],
                self.f[2][k] - self.f[1][k],
                -self.f[2][k],
            );
            let d = |x: f64| c1 + x * (2.0 * c2 + x * 3.0 * c3);
            let mut m = d(0.0).abs().max(d(1.0).abs());
            if c3 != 0.0 {
                let xv = -c2 / (3.0 * c3);
                if xv > 0.0 && xv < 1.0 {
                    m = m.max(d(xv).abs());
                }
            }
            let rate = m / self.h * (1.0 + 1e-9);
            let spread = 0.5 * rate * self.h;
            let (lo, hi) = (self.y_a[k].min(yb), self.y_a[k].max(yb));
            r.rate[k] = rate;
            r.y_lo[k] = lo - spread - 1e-9 * lo.abs();
            r.y_hi[k] = hi + spread + 1e-9 * hi.abs();
        }
        r
    }

    pub(super) fn eval(&self, t: f64) -> [f64; N] {
        let x = (t - self.t_a) / self.h;
        let x1 = 1.0 - x;
        let mut out = [0.0; N];
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.y_a[i] + x * (self.f[0][i] + x1 * (self.f[1][i] + x * self.f[2][i]));
        }
        out
    }
}

/// The samples of guard `i` in normalised form `s·g_i` (far side ≤ 0).
pub(super) fn normalised<'p>(
    samples: &[[f64; MAX_GUARDS]],
    i: usize,
    s: f64,
    phis: &'p mut [f64; NS_MAX],
) -> &'p [f64] {
    for (phi, row) in phis.iter_mut().zip(samples) {
        *phi = s * row[i];
    }
    &phis[..samples.len()]
}

/// Whether a guard with the values `g_a`, `g_b` at a step's ends and a rate bound times
/// the step size `lh` cannot fire inside the step in any sense its direction allows:
/// for each sense `s`, `s·g` stays strictly positive (its lower bound, where the cones
/// `s·g_a − L(t − t_a)` and `s·g_b − L(t_b − t)` meet, `(s·g_a + s·g_b − L·h)/2`, is
/// positive) or never leaves `≤ 0` (the upper bound `(s·g_a + s·g_b + L·h)/2` is not
/// positive). `lh` is widened by a relative 1e-6 against rounding.
pub(super) fn proven_one_sided(direction: Direction, g_a: f64, g_b: f64, lh: f64) -> bool {
    if !lh.is_finite() {
        return false;
    }
    let lh = lh * (1.0 + 1e-6);
    senses(direction).all(|s| {
        let (a, b) = (s * g_a, s * g_b);
        (a > 0.0 && b > 0.0 && a + b > lh) || (a <= 0.0 && b <= 0.0 && a + b + lh <= 0.0)
    })
}

/// The uniform grid of `ts.len() − 1` intervals over the step `[t, t + h]`, ending
/// exactly at the step's end `t_b`.
pub(super) fn fill_fine_grid(ts: &mut [f64], t: f64, h: f64, t_b: f64) {
    let intervals = ts.len() - 1;
    for (j, tj) in ts.iter_mut().enumerate() {
        *tj = fine_time(j, intervals, t, h, t_b);
    }
}

/// Sample `j` of the uniform grid of [`fill_fine_grid`] (its ends exactly `t`, `t_b`).
fn fine_time(j: usize, intervals: usize, t: f64, h: f64, t_b: f64) -> f64 {
    match j {
        0 => t,
        j if j == intervals => t_b,
        j => t + h * (j as f64 / intervals as f64),
    }
}

/// The node of stage-sample row `r` (row 12 is the step's end).
pub(super) fn stage_node(r: usize) -> f64 {
    if r == 12 { 1.0 } else { C[r] }
}

/// The widest gap between consecutive stage samples, as a fraction of the step (0.27).
pub(super) fn stage_gap() -> f64 {
    STAGE_ORDER
        .windows(2)
        .map(|p| stage_node(p[1]) - stage_node(p[0]))
        .fold(0.0, f64::max)
}

/// [`stage_gap_at`] for a non-decreasing sequence of fractions: the gap holding the
/// previous fraction is where the search for the next one starts.
#[derive(Default)]
pub(super) struct GapCursor {
    pub(super) gap: usize,
}

impl GapCursor {
    /// The width of the first stage gap holding `th` (0 if none does); `th` must not be
    /// below the previous call's.
    pub(super) fn width(&mut self, th: f64) -> f64 {
        // The gaps before `gap` end below an earlier fraction, so below `th`; the first
        // gap ending at or after `th` holds it unless `th` is below the first node.
        while self.gap < NS - 1 && th > STAGE_NODES[self.gap + 1] {
            self.gap += 1;
        }
        if self.gap < NS - 1 && th >= STAGE_NODES[self.gap] {
            STAGE_NODES[self.gap + 1] - STAGE_NODES[self.gap]
        } else {
            0.0
        }
    }
}

/// The width of the gap between consecutive stage samples that holds the fraction `th`
/// of the step (the definition [`GapCursor`] follows).
#[cfg(test)]
pub(super) fn stage_gap_at(th: f64) -> f64 {
    STAGE_ORDER
        .windows(2)
        .find(|p| th >= stage_node(p[0]) && th <= stage_node(p[1]))
        .map_or(0.0, |p| stage_node(p[1]) - stage_node(p[0]))
}

impl<'a, S: StageSampled<N>, const N: usize> Pass<'a, S, N> {
    /// The sample grid of an accepted step (into `ts[..ns]`): the fixed fractions
    /// [`THETAS`], or, when they would leave a gap wider than
    /// [`Tolerances::graze_resolution`] (for the stage-sampled guards, the widest gap
    /// between stage nodes), a uniform grid with spacing at most the resolution, so that
    /// every excursion at least that long holds a sample.
    ///
    /// Returns whether the grid is fine, its interior then still to be filled
    /// ([`fill_fine_grid`], only if the step's proofs leave samples to take: the
    /// refinement rebuilds it from the ends), and whether the samples in stage gaps wider
    /// than the resolution are still to be marked ([`Pass::mark_wide_gaps`]; otherwise
    /// `full` is cleared).
    pub(super) fn sample_grid(&mut self, step: &AcceptedStep<'_, N>) -> (bool, bool) {
        let (t, h, res) = (step.t, step.h, self.tol.graze_resolution);
        let w = &mut *self.w;
        let fine =
            res.is_finite() && (h / 9.0 > res || (self.stage_mask != 0 && h * stage_gap() > res));
        if fine {
            // The run loop caps h at (FINE_MAX + 1)·res, so this fits.
            let intervals = ((h / res).ceil() as usize).clamp(1, FINE_MAX + 1);
            self.ns = intervals + 1;
        } else {
            self.ns = NS;
            for (j, th) in THETAS.iter().enumerate() {
                w.ts[j + 1] = t + th * h;
            }
        }
        w.ts[0] = t;
        w.ts[self.ns - 1] = step.t_new;
        // Samples inside a stage gap wider than the resolution evaluate every guard; they
        // are marked only if the step's proofs leave samples to take.
        if !(fine && self.stage_mask != 0) {
            w.full[..self.ns].fill(false);
            return (fine, false);
        }
        (true, true)
    }

    /// Whether a sample of the grid lies in a stage gap wider than the resolution (the
    /// marks of [`Pass::mark_wide_gaps`], up to the first).
    /// The fine grid's times are computed as [`fill_fine_grid`] would (not yet filled).
    fn any_wide_gap(&self, t: f64, h: f64, t_b: f64) -> bool {
        let res = self.tol.graze_resolution;
        let mut cursor = GapCursor::default();
        let intervals = self.ns - 1;
        (0..self.ns).any(|j| cursor.width((fine_time(j, intervals, t, h, t_b) - t) / h) * h > res)
    }

    /// Marks (in `full`) the samples inside a stage gap wider than the resolution.
    fn mark_wide_gaps(&mut self, t: f64, h: f64) {
        let res = self.tol.graze_resolution;
        let w = &mut *self.w;
        // The fractions rise with `j`, so the gap holding each one is found by a pointer
        // that only moves forward (as `stage_gap_at`, which scans from the first gap).
        let mut cursor = GapCursor::default();
        for j in 0..self.ns {
            w.full[j] = cursor.width((w.ts[j] - t) / h) * h > res;
        }
    }

    /// Phase B: the grazing pre-screen on the free Hermite interpolant. Returns the
    /// grazing guards to examine on the dense output (those that crossed at the ends
    /// and those whose samples may dip across).
    pub(super) fn screen_grazing(&mut self, step: &AcceptedStep<'_, N>, cand: u64) -> u64 {
        if self.graze_mask == 0 {
            return 0;
        }
        let (fine, gaps) = self.sample_grid(step);
        let (ng, ns) = (self.ng, self.ns);
        let (t, h) = (step.t, step.h);
        let mut flagged = self.graze_mask & cand;
        let mut screen = self.graze_mask & !self.stage_mask & !cand;
        let mut stage_screen = self.stage_mask & !cand;
        let any_full = gaps && self.any_wide_gap(t, h, step.t_new);
        // Samples cost evaluations when a guard is screened on the Hermite grid, or a
        // stage-sampled one has stage gaps wider than the resolution to fill.
        let costly =
            |screen: u64, stage_screen: u64| screen != 0 || (stage_screen != 0 && any_full);
        if !costly(screen, stage_screen) {
            return flagged | self.screen_stages(step, stage_screen);
        }
        let w = &mut *self.w;
        let herm = Hermite::new(t, step.y, step.y_new, h, &w.k[0], &w.k[12]);
        // Guards proven to stay on one side need no samples (and cannot dip): neither
        // the grid's nor, for a stage-sampled guard, its stage samples and stage-gap
        // samples.
        let mut rates = [f64::INFINITY; MAX_GUARDS];
        self.sys
            .guard_rate_bounds(&herm.region(step.y_new), &mut rates[..ng]);
        self.stats.rate_bounds += 1;
        for i in bits(screen | stage_screen) {
            if proven_one_sided(w.specs[i].direction, w.g_a[i], w.g_b[i], rates[i] * h) {
                screen &= !(1 << i);
                stage_screen &= !(1 << i);
            }
        }
        flagged |= self.screen_stages(step, stage_screen);
        if !costly(screen, stage_screen) {
            return flagged;
        }
        if fine {
            fill_fine_grid(&mut self.w.ts[..ns], t, h, step.t_new);
        }
        if gaps {
            self.mark_wide_gaps(t, h);
        }
        let w = &mut *self.w;
        // Stage-gap samples evaluate every guard only while a stage-sampled guard needs
        // them.
        if stage_screen == 0 {
            w.full[..ns].fill(false);
        }
        w.samples[0][..ng].copy_from_slice(&w.g_a[..ng]);
        w.samples[ns - 1][..ng].copy_from_slice(&w.g_b[..ng]);
        let mut evals = 0;
        for j in 1..ns - 1 {
            if screen == 0 && !w.full[j] {
                // Only the stage-gap samples are still needed.
                continue;
            }
            evals += 1;
            // Guards the system leaves unevaluated read as the chord between the step's
            // ends, which has no interior minimum: they are not screened (never stale
            // values from an earlier step).
            let th = (w.ts[j] - t) / h;
            for i in 0..ng {
                w.samples[j][i] = w.g_a[i] + th * (w.g_b[i] - w.g_a[i]);
            }
            let yh = herm.eval(w.ts[j]);
            if w.full[j] && screen == 0 {
                self.sys
                    .sampled_guards(w.ts[j], &yh, &mut w.samples[j][..ng]);
            } else if w.full[j] {
                self.sys.guards(w.ts[j], &yh, &mut w.samples[j][..ng]);
            } else {
                self.sys
                    .screened_guards(w.ts[j], &yh, screen, &mut w.samples[j][..ng]);
            }
        }
        self.stats.guard_evals += evals;
        let mut buf = [0.0; NS_MAX];
        let rows = &w.samples[..ns];
        for i in bits(screen) {
            // The column is read in place (no copy per guard and sense).
            if senses(w.specs[i].direction).any(|s| locate::may_cross_by(ns, |k| s * rows[k][i])) {
                flagged |= 1 << i;
            }
        }
        // The stage-sampled guards on the samples that evaluated them (between the
        // step's ends): with the stage nodes, no gap is wider than the resolution.
        for i in bits(stage_screen) {
            for s in senses(w.specs[i].direction) {
                let mut n = 0;
                for j in 0..ns {
                    if j == 0 || j == ns - 1 || w.full[j] {
                        buf[n] = s * w.samples[j][i];
                        n += 1;
                    }
                }
                if locate::may_cross(&buf[..n]) {
                    flagged |= 1 << i;
                }
            }
        }
        flagged
    }

    /// The stage-sampled grazing guards of `screen` whose stage samples, in node order
    /// between the step's exact end values, may dip across.
    pub(super) fn screen_stages(&mut self, step: &AcceptedStep<'_, N>, screen: u64) -> u64 {
        if screen != 0 {
            self.w.stages_needed = true;
            if !self.w.stages_taken {
                self.fill_stage_samples(step);
            }
        }
        let w = &mut *self.w;
        let mut flagged = 0u64;
        for i in bits(screen) {
            w.stage[0][i] = w.g_a[i];
            w.stage[12][i] = w.g_b[i];
            for s in senses(w.specs[i].direction) {
                let phis = STAGE_ORDER.map(|r| s * w.stage[r][i]);
                if locate::may_cross(&phis) {
                    flagged |= 1 << i;
                }
            }
        }
        flagged
    }

    /// The stage samples of an attempt that left them out ([`Scratch::defer_stages`]):
    /// the stage states rebuilt from the step's stages (`k[1..11]` still hold them), and
    /// the stage-sampled guards there by [`StageSampled::sampled_guards`], which gives
    /// them the bits [`StageSampled::rhs_sampled`] would have.
    fn fill_stage_samples(&mut self, step: &AcceptedStep<'_, N>) {
        let (sys, w) = (self.sys, &mut *self.w);
        let (t, y, h) = (step.t, step.y, step.h);
        let k = &w.k;
        for (i, c) in C.iter().enumerate().take(11).skip(1) {
            let ys = match i {
                1 => stage_state(y, h, k, &A1),
                2 => stage_state(y, h, k, &A2),
                3 => stage_state(y, h, k, &A3),
                4 => stage_state(y, h, k, &A4),
                5 => stage_state(y, h, k, &A5),
                6 => stage_state(y, h, k, &A6),
                7 => stage_state(y, h, k, &A7),
                8 => stage_state(y, h, k, &A8),
                9 => stage_state(y, h, k, &A9),
                _ => stage_state(y, h, k, &A10),
            };
            sys.sampled_guards(t + c * h, &ys, &mut w.stage[i][..self.ng]);
        }
        w.stages_taken = true;
    }

    /// Phase C: the flagged grazing guards on the dense output. On a fine grid
    /// ([`Pass::sample_grid`]) the guards are first refined on the fixed [`THETAS`]
    /// grid, as on a coarse step, and only those not found there on the fine grid: a
    /// crossing the fixed samples bracket is located exactly as without the resolution
    /// (so the resolution moves no event it does not add).
    pub(super) fn refine_grazing(&mut self, flagged: u64, dense: &DenseStep<N>) -> u64 {
        if self.ns == NS {
            return self.refine_on_grid(flagged, dense);
        }
        let ns_fine = self.ns;
        let (t, t_b) = (self.w.ts[0], self.w.ts[ns_fine - 1]);
        let h = dense.step_size();
        for (j, th) in THETAS.iter().enumerate() {
            self.w.ts[j + 1] = t + th * h;
        }
        self.w.ts[NS - 1] = t_b;
        self.ns = NS;
        let found = self.refine_on_grid(flagged, dense);
        if flagged & !found == 0 {
            self.ns = ns_fine;
            return found;
        }
        // The fine grid again (rebuilt, not saved: the same arithmetic as
        // `Pass::sample_grid`).
        fill_fine_grid(&mut self.w.ts[..ns_fine], t, h, t_b);
        self.ns = ns_fine;
        found | self.refine_on_grid(flagged & !found, dense)
    }

    /// [`Pass::refine_grazing`] on the current grid `ts[..ns]`: samples, then Brent's
    /// minimiser on an interior dip. Returns the guards found to cross; their brackets
    /// replace the endpoint ones.
    pub(super) fn refine_on_grid(&mut self, flagged: u64, dense: &DenseStep<N>) -> u64 {
        let (ng, ns, sys, w) = (self.ng, self.ns, self.sys, &mut *self.w);
        let mut probe = Probe::new(sys, dense, ng);
        w.samples[0][..ng].copy_from_slice(&w.g_a[..ng]);
        w.samples[ns - 1][..ng].copy_from_slice(&w.g_b[..ng]);
        // Only the flagged guards, one by one (`HybridOde::guard`): a cheap kinematic
        // guard must not pay for the full guard vector.
        for j in 1..ns - 1 {
            let y = dense.eval(w.ts[j]);
            for i in bits(flagged) {
                w.samples[j][i] = sys.guard(i, w.ts[j], &y);
                probe.evals += 1;
            }
        }
        let mut found = 0u64;
        let mut buf = [0.0; NS_MAX];
        for i in bits(flagged) {
            let mut best: Option<(f64, Bracket)> = None;
            for s in senses(w.specs[i].direction) {
                let phis = normalised(&w.samples[..ns], i, s, &mut buf);
                let refine = |lo: f64, x0: f64, f0: f64, hi: f64| {
                    locate::find_dip(|tt| probe.phi(i, s, tt), lo, x0, f0, hi, MIN_MAX_ITER)
                };
                if let Some(b) = locate::earliest_bracket(&w.ts[..ns], phis, Some(refine))
                    && best.is_none_or(|(_, bb)| b.hi < bb.hi)
                {
                    best = Some((s, b));
                }
            }
            if let Some((s, b)) = best {
                found |= 1 << i;
                w.sense[i] = s;
                w.brackets[i] = b;
            }
        }
        self.stats.guard_evals += probe.evals;
        found
    }
}

#[cfg(test)]
mod tests {
    mod hermite_region {
        use super::super::{Direction, Hermite, proven_one_sided};
        use proptest::prelude::*;

        proptest! {
            /// The box and the rate bounds hold along the interpolant (sampled at 401
            /// points; rates from difference quotients between neighbours).
            #[test]
            fn region_contains_the_interpolant(
                ya in -3.0f64..3.0, yb in -3.0f64..3.0,
                fa in -50.0f64..50.0, fb in -50.0f64..50.0,
                t in -1.0f64..1.0, h in 1e-4f64..0.2,
            ) {
                let herm = Hermite::<1>::new(t, &[ya], &[yb], h, &[fa], &[fb]);
                let r = herm.region(&[yb]);
                let n = 400;
                let mut prev = ya;
                for k in 0..=n {
                    let tk = t + h * f64::from(k) / f64::from(n);
                    let y = herm.eval(tk)[0];
                    prop_assert!(r.y_lo[0] <= y && y <= r.y_hi[0], "{y} outside {r:?}");
                    if k > 0 {
                        let slope = (y - prev).abs() / (h / f64::from(n));
                        prop_assert!(slope <= r.rate[0] * (1.0 + 1e-6) + 1e-9, "{slope} > {}", r.rate[0]);
                    }
                    prev = y;
                }
            }
        }

        /// Neighbours with the same start, end and end rates move as one; a
        /// neighbour that differs in any of them, or a distant equal one, does not.
        #[test]
        fn equal_neighbours_are_tied() {
            let (ya, yb) = ([0.3, 0.3, 0.3, 0.1, 0.1], [0.4, 0.4, 0.4, 0.2, 0.2]);
            let (fa, fb) = ([1.0, 1.0, 1.0, 2.0, 2.0], [0.5, 0.5, 0.6, 2.0, 2.0]);
            let herm = Hermite::<5>::new(0.0, &ya, &yb, 0.01, &fa, &fb);
            assert_eq!(herm.region(&yb).tied, [0, 0, 2, 3, 3]);
            let (ya, yb) = ([0.3, 0.1, 0.3], [0.4, 0.2, 0.4]);
            let f = [1.0, 1.0, 1.0];
            let herm = Hermite::<3>::new(0.0, &ya, &yb, 0.01, &f, &f);
            assert_eq!(herm.region(&yb).tied, [0, 1, 2]);
        }

        #[test]
        fn one_sided_proofs() {
            // Near side both ends, cones meet above zero: proven; below: not.
            assert!(proven_one_sided(Direction::Falling, 1.0, 1.0, 1.9));
            assert!(!proven_one_sided(Direction::Falling, 1.0, 1.0, 2.1));
            // A far-side start is not a near-side proof, and its cones may rise above 0.
            assert!(!proven_one_sided(Direction::Falling, -1.0, 1.0, 0.0));
            assert!(proven_one_sided(Direction::Falling, -1.0, -1.0, 1.9));
            assert!(!proven_one_sided(Direction::Falling, -1.0, -1.0, 2.1));
            // Either direction needs both senses: a constant zero (no torque) is proven.
            assert!(proven_one_sided(Direction::Either, 0.0, 0.0, 0.0));
            assert!(proven_one_sided(Direction::Either, 0.5, 0.5, 0.9));
            assert!(!proven_one_sided(Direction::Either, 0.0, 0.0, 1e-300));
            assert!(!proven_one_sided(
                Direction::Rising,
                -1.0,
                -1.0,
                f64::INFINITY
            ));
            assert!(!proven_one_sided(Direction::Rising, -1.0, -1.0, f64::NAN));
        }
    }

    mod gap_cursor {
        use super::super::{GapCursor, STAGE_NODES, stage_gap_at, stage_node};
        use proptest::prelude::*;

        #[test]
        fn stage_nodes_follow_the_stage_order() {
            for (j, &r) in super::super::STAGE_ORDER.iter().enumerate() {
                assert_eq!(STAGE_NODES[j], stage_node(r));
            }
            assert!(STAGE_NODES.windows(2).all(|p| p[0] < p[1]));
        }

        proptest! {
            /// On rising fractions (nodes themselves included, where two gaps meet) the
            /// cursor gives the width the scan from the first gap gives.
            #[test]
            fn cursor_matches_the_scan(
                mut ths in proptest::collection::vec(-0.1f64..1.1, 1..60),
                nodes in proptest::collection::vec(0usize..12, 0..6),
            ) {
                ths.extend(nodes.iter().map(|&j| STAGE_NODES[j]));
                ths.sort_by(f64::total_cmp);
                let mut cursor = GapCursor::default();
                for &th in &ths {
                    prop_assert_eq!(cursor.width(th), stage_gap_at(th));
                }
            }
        }
    }
}
