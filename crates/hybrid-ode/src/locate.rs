//! Root and extremum finding on a scalar function of time (in practice a guard evaluated
//! on the dense-output interpolant).
//!
//! All functions work on a *normalised* guard `φ = s·g` (`s = +1` for a falling
//! crossing, `-1` for a rising one), so that the near side is always `φ > 0` and the far
//! side `φ ≤ 0`. Every loop has a fixed iteration bound.
//!
//! * [`find_crossing`]: Brent's `zeroin` (R. P. Brent, *Algorithms for Minimization
//!   without Derivatives*, 1973, ch. 4), returning the far-side end of the final bracket.
//! * [`find_dip`]: Brent's `localmin` (ibid., ch. 5) with an early exit as soon as a
//!   far-side value is seen.
//! * [`earliest_bracket`] / [`may_cross`]: scan a sampled sequence for the first
//!   near→far transition or near-side local minimum.

/// Unit roundoff used for tolerances.
const EPS: f64 = f64::EPSILON;

/// Time tolerance of the root finder at time `t`: the final bracket is at most this wide.
pub(crate) fn time_tolerance(t: f64) -> f64 {
    4.0 * EPS * t.abs().max(1.0)
}

/// A bracket `[lo, hi]` with `φ(lo) > 0` (near side) and `φ(hi) ≤ 0` (far side).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Bracket {
    pub lo: f64,
    pub phi_lo: f64,
    pub hi: f64,
    pub phi_hi: f64,
}

/// Brent's root finder on `[a, b]` with `φ(a) = fa > 0` and `φ(b) = fb ≤ 0`.
///
/// Returns `(t, φ(t))` with `φ(t) ≤ 0`, the far-side end of a final bracket of width at
/// most [`time_tolerance`]`(t)` (or of the last bracket after `max_iter` evaluations).
pub(crate) fn find_crossing<F: FnMut(f64) -> f64>(
    mut phi: F,
    a: f64,
    fa: f64,
    b: f64,
    fb: f64,
    max_iter: usize,
) -> (f64, f64) {
    debug_assert!(fa > 0.0 && fb <= 0.0);
    if fb == 0.0 {
        return (b, fb);
    }
    // Notation of Brent's zeroin: b is the best estimate, c the contrapoint (f(b) and
    // f(c) of opposite sign), a the previous b.
    let (mut a, mut fa, mut b, mut fb) = (a, fa, b, fb);
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..max_iter {
        if (fb > 0.0) == (fc > 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol1 = 2.0 * EPS * b.abs().max(1.0);
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol1 || fb == 0.0 {
            break;
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            // Inverse quadratic interpolation, or secant if only two points.
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * xm * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * xm * q - (tol1 * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol1 { d } else { tol1.copysign(xm) };
        fb = phi(b);
        if !fb.is_finite() {
            // A non-finite value cannot be bracketed: return the far end of the last
            // valid bracket [a, c] (a is the previous estimate; f(a), f(c) differ in sign).
            return if fa <= 0.0 { (a, fa) } else { (c, fc) };
        }
    }
    if fb <= 0.0 { (b, fb) } else { (c, fc) }
}

/// Brent's minimiser of `φ` on `[a, b]` starting from the interior point `x0` with
/// `φ(x0) = f0`, stopping early as soon as a value `≤ 0` is found.
///
/// Returns `Some((t, φ(t)))` with `φ(t) ≤ 0` if the minimum found is on the far side.
pub(crate) fn find_dip<F: FnMut(f64) -> f64>(
    mut phi: F,
    a: f64,
    x0: f64,
    f0: f64,
    b: f64,
    max_iter: usize,
) -> Option<(f64, f64)> {
    if f0 <= 0.0 {
        return Some((x0, f0));
    }
    // Golden-section ratio (3 - sqrt 5)/2.
    const CGOLD: f64 = 0.381_966_011_250_105_1;
    let sqrt_eps = EPS.sqrt();
    let abs_tol = EPS * (b - a).abs();
    let (mut a, mut b) = (a, b);
    let (mut x, mut w, mut v) = (x0, x0, x0);
    let (mut fx, mut fw, mut fv) = (f0, f0, f0);
    let mut d: f64 = 0.0;
    let mut e: f64 = 0.0;
    for _ in 0..max_iter {
        let xm = 0.5 * (a + b);
        let tol1 = sqrt_eps * x.abs() + abs_tol / 3.0;
        let tol2 = 2.0 * tol1;
        if (x - xm).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol1 {
            // Fit a parabola through x, w, v.
            let mut r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            r = e;
            e = d;
            if p.abs() < (0.5 * q * r).abs() && p > q * (a - x) && p < q * (b - x) {
                d = p / q;
                let u = x + d;
                if (u - a) < tol2 || (b - u) < tol2 {
                    d = tol1.copysign(xm - x);
                }
                golden = false;
            }
        }
        if golden {
            e = if x >= xm { a - x } else { b - x };
            d = CGOLD * e;
        }
        let u = x + if d.abs() >= tol1 { d } else { tol1.copysign(d) };
        let fu = phi(u);
        if fu <= 0.0 {
            return Some((u, fu));
        }
        if !fu.is_finite() {
            return None;
        }
        if fu <= fx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            v = w;
            fv = fw;
            w = x;
            fw = fx;
            x = u;
            fx = fu;
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                v = w;
                fv = fw;
                w = u;
                fw = fu;
            } else if fu <= fv || v == x || v == w {
                v = u;
                fv = fu;
            }
        }
    }
    None
}

/// Whether the sampled sequence `phis` (at increasing times) shows a near→far transition
/// or a strict near-side interior local minimum, i.e. whether a crossing may hide in it.
pub(crate) fn may_cross(phis: &[f64]) -> bool {
    may_cross_by(phis.len(), |k| phis[k])
}

/// [`may_cross`] on the sequence `phi(0), …, phi(m − 1)`, read in place (the grazing
/// screen's guard columns, without copying them out).
#[inline(always)]
pub(crate) fn may_cross_by(m: usize, phi: impl Fn(usize) -> f64) -> bool {
    if m < 2 {
        return false;
    }
    let (mut prev, mut cur) = (phi(0), phi(1));
    for k in 1..m {
        if prev > 0.0 && cur <= 0.0 {
            return true;
        }
        if k + 1 == m {
            break;
        }
        let next = phi(k + 1);
        if cur > 0.0 && cur < prev && cur <= next {
            return true;
        }
        (prev, cur) = (cur, next);
    }
    false
}

/// The first crossing bracket in the sampled sequence `(ts[k], phis[k])`.
///
/// Scans in time order; at each sample it first checks for a near→far transition from
/// the previous sample, then (if `refine` is given) for a strict near-side local minimum,
/// which `refine(lo, x0, φ(x0), hi)` may turn into a far-side point (a dip across zero
/// between samples).
pub(crate) fn earliest_bracket<R>(
    ts: &[f64],
    phis: &[f64],
    mut refine: Option<R>,
) -> Option<Bracket>
where
    R: FnMut(f64, f64, f64, f64) -> Option<(f64, f64)>,
{
    let m = ts.len().min(phis.len());
    for k in 1..m {
        if phis[k - 1] > 0.0 && phis[k] <= 0.0 {
            return Some(Bracket {
                lo: ts[k - 1],
                phi_lo: phis[k - 1],
                hi: ts[k],
                phi_hi: phis[k],
            });
        }
        if let Some(refine) = refine.as_mut()
            && k + 1 < m
            && phis[k] > 0.0
            && phis[k] < phis[k - 1]
            && phis[k] <= phis[k + 1]
            && let Some((tm, pm)) = refine(ts[k - 1], ts[k], phis[k], ts[k + 1])
        {
            return Some(Bracket {
                lo: ts[k - 1],
                phi_lo: phis[k - 1],
                hi: tm,
                phi_hi: pm,
            });
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The screen's definition, written out: a near→far transition, or a strict
    /// near-side interior minimum.
    fn may_cross_reference(phis: &[f64]) -> bool {
        let m = phis.len();
        (1..m).any(|k| {
            (phis[k - 1] > 0.0 && phis[k] <= 0.0)
                || (k + 1 < m && phis[k] > 0.0 && phis[k] < phis[k - 1] && phis[k] <= phis[k + 1])
        })
    }

    proptest! {
        /// The streaming scan decides as the definition does, ties and zeros included
        /// (values drawn from a small set so that equal neighbours are common).
        #[test]
        fn streaming_scan_matches_definition(
            v in proptest::collection::vec(-2i8..3, 0..40),
        ) {
            let phis: Vec<f64> = v.iter().map(|&x| f64::from(x) * 0.5).collect();
            prop_assert_eq!(may_cross(&phis), may_cross_reference(&phis));
            let neg: Vec<f64> = phis.iter().map(|x| -x).collect();
            prop_assert_eq!(may_cross_by(phis.len(), |k| -phis[k]), may_cross_reference(&neg));
        }
    }

    #[test]
    fn crossing_of_cosine_at_half_pi() {
        let mut n = 0;
        let (t, f) = find_crossing(
            |t: f64| {
                n += 1;
                t.cos()
            },
            0.0,
            1.0,
            3.0,
            3.0f64.cos(),
            200,
        );
        assert!(f <= 0.0);
        assert!((t - std::f64::consts::FRAC_PI_2).abs() <= time_tolerance(t));
        assert!(n < 20, "{n} evaluations");
    }

    #[test]
    fn crossing_returns_far_side_of_step_function() {
        // Discontinuous φ: the bracket must shrink onto the jump at 0.3.
        let (t, f) = find_crossing(
            |t| if t < 0.3 { 1.0 } else { -1.0 },
            0.0,
            1.0,
            1.0,
            -1.0,
            500,
        );
        assert_eq!(f, -1.0);
        assert!((t - 0.3).abs() <= time_tolerance(0.3));
    }

    #[test]
    fn crossing_exact_zero_at_end() {
        assert_eq!(
            find_crossing(|t| 1.0 - t, 0.0, 1.0, 1.0, 0.0, 50),
            (1.0, 0.0)
        );
    }

    #[test]
    fn dip_found_and_touch_rejected() {
        let dip = |t: f64| (t - 0.5).powi(2) - 1e-8;
        let r = find_dip(dip, 0.3, 0.45, dip(0.45), 0.7, 100);
        let (t, f) = r.expect("dip below zero");
        assert!(f <= 0.0 && (t - 0.5).abs() < 1e-4);
        let touch = |t: f64| (t - 0.5).powi(2) + 1e-9;
        assert!(find_dip(touch, 0.3, 0.45, touch(0.45), 0.7, 100).is_none());
    }

    #[test]
    fn scanning_finds_first_transition_and_dips() {
        let ts = [0.0, 1.0, 2.0, 3.0, 4.0];
        assert!(
            earliest_bracket::<fn(f64, f64, f64, f64) -> Option<(f64, f64)>>(
                &ts,
                &[1.0, 0.5, 0.2, 0.5, 1.0],
                None
            )
            .is_none()
        );
        let b = earliest_bracket::<fn(f64, f64, f64, f64) -> Option<(f64, f64)>>(
            &ts,
            &[0.0, 1.0, -1.0, 1.0, -1.0],
            None,
        )
        .unwrap();
        assert_eq!((b.lo, b.hi), (1.0, 2.0));
        let b = earliest_bracket(
            &ts,
            &[1.0, 0.5, 0.2, 0.5, -1.0],
            Some(|lo, _x0, _f0, hi| {
                assert_eq!((lo, hi), (1.0, 3.0));
                Some((2.1, -1e-9))
            }),
        )
        .unwrap();
        assert_eq!((b.lo, b.hi), (1.0, 2.1));
        assert!(may_cross(&[1.0, 0.5, 0.2, 0.5, 1.0]));
        assert!(!may_cross(&[1.0, 1.0, 1.0]));
        assert!(!may_cross(&[-1.0, 0.0, -1.0, 2.0, 3.0]));
    }

    /// Counts the evaluations of `phi` by [`find_crossing`] on `[a, b]`.
    fn crossing_with_count(phi: impl Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64, usize) {
        let mut n = 0;
        let (t, f) = find_crossing(
            |t| {
                n += 1;
                phi(t)
            },
            a,
            phi(a),
            b,
            phi(b),
            200,
        );
        (t, f, n)
    }

    /// Brent's method converges superlinearly on smooth simple roots: a handful of
    /// evaluations where bisection needs about 52 for the same width. The bounds are the
    /// counts of this implementation plus one (a slower interpolation step or a lost
    /// secant branch shows as more evaluations).
    #[test]
    fn crossing_converges_superlinearly() {
        use std::f64::consts::{FRAC_PI_2, LN_2};
        // (φ, a, b, root, evaluation bound)
        type Case = (fn(f64) -> f64, f64, f64, f64, usize);
        let cases: [Case; 9] = [
            (|t| t.cos(), 0.0, 3.0, FRAC_PI_2, 7),
            (|t| 0.5 - t * t * t, 0.0, 2.0, 0.5f64.cbrt(), 10),
            (
                |t| 1.0 - (5.0 * t).exp() / 100.0,
                0.0,
                2.0,
                100f64.ln() / 5.0,
                12,
            ),
            (|t| t.cos(), 1.0, 3.0, FRAC_PI_2, 7),
            (|t| (t + 2.0).cos(), -1.0, 1.0, FRAC_PI_2 - 2.0, 7),
            (|t| -(10.0 * (t - 2.3)).atan(), 1.5, 4.0, 2.3, 9),
            (|t| 4.0 - t * t, 1.0, 7.0, 2.0, 9),
            (|t| (1.0 - t).exp() - 0.5, 0.5, 5.0, 1.0 + LN_2, 11),
            (|t| (1000.3 - t).tanh(), 990.0, 1010.0, 1000.3, 8),
        ];
        for (phi, a, b, root, bound) in cases {
            let (t, f, n) = crossing_with_count(phi, a, b);
            assert!(f <= 0.0 && f == phi(t), "far side: φ({t}) = {f}");
            assert!(
                (t - root).abs() <= time_tolerance(t),
                "t = {t}, root {root}"
            );
            assert!(n <= bound, "{n} evaluations > {bound}");
        }
        // A triple root defeats interpolation; the bisection fallback still bounds the
        // work (200 allowed) and reaches the tolerance.
        let (t, f, n) = crossing_with_count(|t| (0.3 - t).powi(3), 0.0, 1.0);
        assert!(f <= 0.0 && (t - 0.3).abs() <= time_tolerance(t), "t = {t}");
        assert!(n <= 130, "{n} evaluations");
    }

    /// A non-finite value stops the search at the far end of the last valid bracket.
    #[test]
    fn crossing_stops_at_last_valid_far_end_on_nan() {
        let phi = |t: f64| if t < 0.2 { 1.0 - t } else { f64::NAN };
        assert_eq!(find_crossing(phi, 0.0, 1.0, 1.0, -1.0, 50), (1.0, -1.0));
        // Near side a = b_prev: the far end is the contrapoint c.
        let phi = |t: f64| if t < 0.45 { 0.45 - t } else { f64::NAN };
        let (t, f) = find_crossing(phi, 0.0, 0.45, 1.0, -0.1, 50);
        assert!(f <= 0.0 && f.is_finite(), "({t}, {f})");
    }

    /// Counts the evaluations of `phi` by [`find_dip`] on `[0.3, 0.7]` from 0.45.
    fn dip_with_count(phi: impl Fn(f64) -> f64) -> (Option<(f64, f64)>, usize) {
        let mut n = 0;
        let r = find_dip(
            |t| {
                n += 1;
                phi(t)
            },
            0.3,
            0.45,
            phi(0.45),
            0.7,
            100,
        );
        (r, n)
    }

    /// Parabolic steps find narrow, shallow dips in a few evaluations, and a touch that
    /// stays on the near side ends at the tolerance, far below the 100 allowed. Bounds:
    /// this implementation's counts plus one.
    #[test]
    fn dip_search_is_parabolic_and_terminates() {
        // Far side only within 1e-6 of 0.613.
        let (r, n) = dip_with_count(|t| (t - 0.613).powi(2) - 1e-12);
        let (t, f) = r.expect("narrow dip");
        assert!(
            f <= 0.0 && (t - 0.613).abs() <= 1e-6 && n <= 4,
            "({t}, {f}), {n}"
        );
        let skew = |t: f64| (t - 0.58).powi(2) * (1.0 + 3.0 * (t - 0.58)) - 1e-10;
        let (r, n) = dip_with_count(skew);
        let (t, f) = r.expect("skewed dip");
        assert!(f <= 0.0 && f == skew(t) && n <= 6, "({t}, {f}), {n}");
        let (r, n) = dip_with_count(|t| (t - 0.58).powi(4) + 1e-12);
        assert!(r.is_none() && n <= 17, "{r:?}, {n}");
        let (r, n) = dip_with_count(|t| (t - 0.5).powi(2) + 1e-9);
        assert!(r.is_none() && n <= 6, "{r:?}, {n}");
        // Minimum near the right end of the interval.
        let (r, _) = dip_with_count(|t| (t - 0.69).powi(2) - 1e-8);
        let (t, f) = r.expect("dip near the end");
        assert!(f <= 0.0 && (t - 0.69).abs() <= 1e-4);
        // A non-finite value ends the search without a dip.
        let (r, n) = dip_with_count(|t| if t == 0.45 { 1.0 } else { f64::NAN });
        assert!(r.is_none() && n == 1, "{r:?}, {n}");
    }

    /// The stopping test of the minimiser is relative, √ε·|x| + ε·|b − a|/3: on a flat
    /// (quartic) touch the number of evaluations reflects that scaling; an absolute or
    /// inverted tolerance stops far earlier or runs to the iteration cap at one of these
    /// scales. The ranges are this implementation's counts ± 4.
    #[test]
    fn dip_tolerance_is_relative() {
        for (a, x0, b, m, lo, hi) in [
            (10.0, 11.5, 14.0, 12.3, 38, 46),
            (0.01, 0.02, 0.05, 0.031, 29, 37),
            (100.0, 120.0, 140.0, 131.0, 13, 21),
        ] {
            let phi = |t: f64| (t - m).powi(4) + 1e-12;
            let mut n = 0;
            let r = find_dip(
                |t| {
                    n += 1;
                    phi(t)
                },
                a,
                x0,
                phi(x0),
                b,
                100,
            );
            assert!(
                r.is_none() && (lo..=hi).contains(&n),
                "[{a}, {b}]: {r:?}, {n}"
            );
        }
    }

    /// Boundaries of the local-minimum test: an equal right neighbour still counts, a
    /// refinement that finds nothing lets the scan go on to a later transition.
    #[test]
    fn scanning_boundaries() {
        assert!(may_cross(&[1.0, 0.5, 0.5]));
        assert!(!may_cross(&[0.5, 0.5, 1.0]));
        assert!(!may_cross(&[1.0, 0.5]));
        // A descent without a rise after it is no dip; a last-pair transition is found.
        assert!(!may_cross(&[1.0, 0.5, 0.2]));
        assert!(may_cross(&[1.0, -1.0]));
        let never = |_: f64, _: f64, _: f64, _: f64| -> Option<(f64, f64)> { panic!("no dip") };
        assert_eq!(
            earliest_bracket(&[0.0, 1.0], &[1.0, 0.5], Some(never)),
            None
        );
        assert_eq!(
            earliest_bracket(&[0.0, 1.0, 2.0], &[1.0, 0.5, 0.2], Some(never)),
            None
        );
        assert_eq!(
            earliest_bracket(&[0.0, 1.0], &[0.0, -1.0], Some(never)),
            None
        );
        let dip = earliest_bracket(
            &[0.0, 1.0, 2.0, 3.0],
            &[0.9, 0.5, 0.2, 0.6],
            Some(|_, _, _, _| Some((2.1, -1e-9))),
        );
        assert_eq!(
            dip,
            Some(Bracket {
                lo: 1.0,
                phi_lo: 0.5,
                hi: 2.1,
                phi_hi: -1e-9
            })
        );
        let ts = [0.0, 1.0, 2.0, 3.0, 4.0];
        let mut calls = Vec::new();
        let b = earliest_bracket(
            &ts,
            &[1.0, 0.5, 0.5, 2.0, -1.0],
            Some(|lo, x0, f0, hi| {
                calls.push((lo, x0, f0, hi));
                None
            }),
        )
        .unwrap();
        assert_eq!(
            b,
            Bracket {
                lo: 3.0,
                phi_lo: 2.0,
                hi: 4.0,
                phi_hi: -1.0
            }
        );
        assert_eq!(calls, vec![(0.0, 1.0, 0.5, 2.0)]);
        // Only a near-side strict descent is a dip; no refinement for flat or rising parts.
        let b = earliest_bracket(
            &ts,
            &[0.5, 0.5, 0.7, 0.0, 1.0],
            Some(|_, _, _, _| -> Option<(f64, f64)> { panic!("no dip here") }),
        )
        .unwrap();
        assert_eq!((b.lo, b.phi_lo, b.hi, b.phi_hi), (2.0, 0.7, 3.0, 0.0));
    }

    /// Brent's `zeroin` transcribed from netlib (`go/zeroin.f`, Brent 1973 ch. 4) as
    /// an independent oracle, with its `goto` structure kept as labelled steps; `tol1` is
    /// the per-iterate tolerance (`2·eps·|b| + tol/2` in the original). Returns the
    /// points at which it evaluated `f` after the two ends.
    fn netlib_zeroin(
        f: impl Fn(f64) -> f64,
        ax: f64,
        bx: f64,
        tol1_of: impl Fn(f64) -> f64,
    ) -> Vec<f64> {
        let mut evals = Vec::new();
        let (mut a, mut b) = (ax, bx);
        let (mut fa, mut fb) = (f(a), f(b));
        let (mut c, mut fc, mut d, mut e);
        // label 10
        c = a;
        fc = fa;
        d = b - a;
        e = d;
        loop {
            // label 20
            if fc.abs() < fb.abs() {
                a = b;
                b = c;
                c = a;
                fa = fb;
                fb = fc;
                fc = fa;
            }
            // label 30
            let tol1 = tol1_of(b);
            let xm = 0.5 * (c - b);
            if xm.abs() <= tol1 || fb == 0.0 {
                return evals;
            }
            let bisect = if e.abs() < tol1 || fa.abs() <= fb.abs() {
                true
            } else {
                let s = fb / fa;
                let (mut p, mut q);
                if a == c {
                    p = 2.0 * xm * s;
                    q = 1.0 - s;
                } else {
                    q = fa / fc;
                    let r = fb / fc;
                    p = s * (2.0 * xm * q * (q - r) - (b - a) * (r - 1.0));
                    q = (q - 1.0) * (r - 1.0) * (s - 1.0);
                }
                if p > 0.0 {
                    q = -q;
                }
                p = p.abs();
                if 2.0 * p >= 3.0 * xm * q - (tol1 * q).abs() || p >= (0.5 * e * q).abs() {
                    true
                } else {
                    e = d;
                    d = p / q;
                    false
                }
            };
            if bisect {
                d = xm;
                e = d;
            }
            a = b;
            fa = fb;
            if d.abs() > tol1 {
                b += d;
            } else {
                b += tol1.copysign(xm);
            }
            fb = f(b);
            evals.push(b);
            if fb * (fc / fc.abs()) > 0.0 {
                c = a;
                fc = fa;
                d = b - a;
                e = d;
            }
        }
    }

    /// Brent's `localmin` transcribed from netlib (`go/fmin.f`, Brent 1973 ch. 5) as
    /// an independent oracle, started at `x0` instead of the golden-section point of
    /// `[ax, bx]` (the original's `v = a + c·(b − a)`); `eps = √ε` and `tol` as in the
    /// original. Returns the points at which it evaluated `f` after `x0`.
    fn netlib_fmin(f: impl Fn(f64) -> f64, ax: f64, bx: f64, x0: f64, tol: f64) -> Vec<f64> {
        let c = 0.5 * (3.0 - 5f64.sqrt());
        let eps = f64::EPSILON.sqrt();
        let mut evals = Vec::new();
        let (mut a, mut b) = (ax, bx);
        let (mut v, mut w, mut x) = (x0, x0, x0);
        let mut e: f64 = 0.0;
        let mut d: f64 = 0.0;
        let fx0 = f(x0);
        let (mut fv, mut fw, mut fx) = (fx0, fx0, fx0);
        loop {
            // label 20
            let xm = 0.5 * (a + b);
            let tol1 = eps * x.abs() + tol / 3.0;
            let tol2 = 2.0 * tol1;
            if (x - xm).abs() <= tol2 - 0.5 * (b - a) {
                return evals;
            }
            let mut golden = true;
            if e.abs() > tol1 {
                let mut r = (x - w) * (fx - fv);
                let mut q = (x - v) * (fx - fw);
                let mut p = (x - v) * q - (x - w) * r;
                q = 2.0 * (q - r);
                if q > 0.0 {
                    p = -p;
                }
                q = q.abs();
                r = e;
                e = d;
                // label 30
                if !(p.abs() >= (0.5 * q * r).abs() || p <= q * (a - x) || p >= q * (b - x)) {
                    d = p / q;
                    let u = x + d;
                    if u - a < tol2 {
                        d = tol1.copysign(xm - x);
                    }
                    if b - u < tol2 {
                        d = tol1.copysign(xm - x);
                    }
                    golden = false;
                }
            }
            if golden {
                // label 40
                e = if x >= xm { a - x } else { b - x };
                d = c * e;
            }
            // label 50
            let u = if d.abs() >= tol1 {
                x + d
            } else {
                x + tol1.copysign(d)
            };
            let fu = f(u);
            evals.push(u);
            if fu <= fx {
                if u >= x {
                    a = x;
                } else {
                    b = x;
                }
                v = w;
                fv = fw;
                w = x;
                fw = fx;
                x = u;
                fx = fu;
            } else {
                // label 60
                if u < x {
                    a = u;
                } else {
                    b = u;
                }
                if fu <= fw || w == x {
                    // label 70
                    v = w;
                    fv = fw;
                    w = u;
                    fw = fu;
                } else if fu <= fv || v == x || v == w {
                    // label 80
                    v = u;
                    fv = fu;
                }
            }
        }
    }

    /// Smooth functions with one simple root in the given interval, chosen so that
    /// the iterations take the secant, inverse quadratic and bisection steps (and the
    /// rejected-interpolation branches), and roots near and far from t = 0.
    type RootCase = (fn(f64) -> f64, f64, f64);
    const ROOT_CASES: [RootCase; 18] = [
        (|t| t.cos(), 0.0, 3.0),
        (|t| 0.5 - t * t * t, 0.0, 2.0),
        (|t| 1.0 - (5.0 * t).exp() / 100.0, 0.0, 2.0),
        (|t| (t + 2.0).cos(), -1.0, 1.0),
        (|t| -(10.0 * (t - 2.3)).atan(), 1.5, 4.0),
        (|t| 4.0 - t * t, 1.0, 7.0),
        (|t| (1.0 - t).exp() - 0.5, 0.5, 5.0),
        (|t| (1000.3 - t).tanh(), 990.0, 1010.0),
        (|t| (0.3 - t).powi(3), 0.0, 1.0),
        (|t| 1e-3 - t.powi(9), 0.0, 1.5),
        (|t| (0.1 - t) * (1.0 + 50.0 * t * t), -0.05, 0.9),
        (|t| -(t - 0.7).powi(5) - 1e-4 * (t - 0.7), 0.0, 2.0),
        // Steep sigmoids and a hyperbola: secant steps from the flat parts overshoot.
        (|t| (50.0 * (0.37 - t)).tanh(), 0.0, 1.0),
        (|t| (8.0 * (0.37 - t)).tanh(), 0.3, 2.0),
        (|t| 1.0 / t - 3.0, 0.1, 10.0),
        (|t| (-t).exp() - 0.01, 0.0, 20.0),
        // Interpolated steps past three quarters of the bracket (the first acceptance
        // bound of zeroin binds); found by comparing the two paths on random families.
        (
            |t| (0.3 - t) * (1.0 + 15.0 * t * t) * (-3.7 * t).exp(),
            0.0,
            1.0,
        ),
        (
            |t| (17.0 * (0.77 - t)).tanh() - 1.5 * (0.77 - t).powi(3),
            0.0,
            1.0,
        ),
    ];

    /// Our root finder evaluates φ at exactly the points the textbook `zeroin` does
    /// (with this file's tolerance 2ε·max(|b|, 1)), and returns the far-side one of the
    /// textbook's final pair.
    #[test]
    fn crossing_follows_textbook_zeroin() {
        let tol1 = |b: f64| 2.0 * EPS * b.abs().max(1.0);
        for (k, (phi, a, b)) in ROOT_CASES.into_iter().enumerate() {
            let reference = netlib_zeroin(phi, a, b, tol1);
            let mut ours = Vec::new();
            let (t, f) = find_crossing(
                |t| {
                    ours.push(t);
                    phi(t)
                },
                a,
                phi(a),
                b,
                phi(b),
                500,
            );
            assert_eq!(ours, reference, "case {k}");
            assert!(f <= 0.0 && f == phi(t), "case {k}: φ({t}) = {f}");
            assert!(
                ours.contains(&t) || t == b,
                "case {k}: {t} is not an iterate"
            );
        }
    }

    /// Functions on the near side throughout (φ > 0, so the minimiser runs to its
    /// stopping test): one interior minimum at several scales and skews, or a minimum
    /// outside the interval.
    type DipCase = (fn(f64) -> f64, f64, f64, f64);
    const DIP_CASES: [DipCase; 14] = [
        (|t| (t - 0.58).powi(2) + 1e-3, 0.3, 0.45, 0.7),
        (|t| (t - 0.58).powi(4) + 1e-12, 0.3, 0.45, 0.7),
        (
            |t| (t - 0.58).powi(2) * (1.0 + 3.0 * (t - 0.58)) + 1e-6,
            0.3,
            0.45,
            0.7,
        ),
        (|t| (t - 12.3).powi(2) + 0.1, 10.0, 11.5, 14.0),
        (|t| (t - 0.031).abs() + 1e-9, 0.01, 0.02, 0.05),
        (|t| 2.0 - (t - 131.0).cos(), 100.0, 120.0, 140.0),
        (|t| (t - 0.69).powi(2) + 1e-8, 0.3, 0.45, 0.7),
        (|t| (t - 0.301).powi(2) + 1e-8, 0.3, 0.6, 0.7),
        // Minimum outside the interval, left and right: parabolic steps aim past an end.
        (|t| (t - 0.25).powi(2) + 1e-3, 0.3, 0.45, 0.7),
        (|t| (t - 0.8).powi(2) + 1e-3, 0.3, 0.45, 0.7),
        (|t| (-8.0 * (t - 0.3)).exp(), 0.3, 0.4, 0.7),
        // Skewed narrow and wide wells whose parabolic steps aim left of a.
        (
            |t| ((t - 0.6) / 0.0147).powi(2) * (1.0 + 0.5 * (t - 0.6) / 0.0147).abs() + 1e-6,
            0.3,
            0.428,
            0.7,
        ),
        (
            |t| ((t - 0.28) / 0.72).powi(2) * (1.0 + 0.5 * (t - 0.28) / 0.72).abs() + 1e-6,
            0.3,
            0.343,
            0.7,
        ),
        (
            |t| ((t - 0.53) / 0.0207).powi(2) * (1.0 - 0.5 * (t - 0.53) / 0.0207).abs() + 1e-6,
            0.3,
            0.572,
            0.7,
        ),
    ];

    /// Our minimiser evaluates φ at exactly the points the textbook `localmin` does
    /// (same start, tol = ε·|b − a|) while φ stays on the near side, and stops at the
    /// first far-side value of that sequence when there is one.
    #[test]
    fn dip_search_follows_textbook_localmin() {
        let golden = 0.5 * (3.0 - 5f64.sqrt());
        for (k, (phi, a, x0, b)) in DIP_CASES.into_iter().enumerate() {
            let tol = EPS * (b - a);
            for start in [x0, a + golden * (b - a)] {
                let reference = netlib_fmin(phi, a, b, start, tol);
                let mut ours = Vec::new();
                let r = find_dip(
                    |t| {
                        ours.push(t);
                        phi(t)
                    },
                    a,
                    start,
                    phi(start),
                    b,
                    500,
                );
                assert!(r.is_none(), "case {k}: {r:?}");
                assert_eq!(ours, reference, "case {k} from {start}");
                // Lowered just below the minimum value found: the search stops at the
                // first far-side iterate of the textbook path on the lowered function.
                let fmin = reference.iter().map(|&t| phi(t)).fold(phi(start), f64::min);
                let level = fmin + 1e-3 * (phi(start) - fmin);
                let lowered = |t: f64| phi(t) - level;
                let textbook = netlib_fmin(lowered, a, b, start, tol);
                let j = textbook
                    .iter()
                    .position(|&t| lowered(t) <= 0.0)
                    .expect("the lowered function dips");
                let mut ours = Vec::new();
                let r = find_dip(
                    |t| {
                        ours.push(t);
                        lowered(t)
                    },
                    a,
                    start,
                    lowered(start),
                    b,
                    500,
                );
                assert_eq!(ours, textbook[..=j], "case {k}: dip prefix");
                assert_eq!(r, Some((textbook[j], lowered(textbook[j]))), "case {k}");
            }
        }
    }
}
