//! A small interval arithmetic for the force guards' rate bounds
//! ([`crate::force_rates`]): closed intervals `[lo, hi]` whose operations enclose every
//! real result. Each IEEE operation is correctly rounded (relative error at most
//! `ε/2`), so widening every computed end outward by a relative `ε` (plus the smallest
//! normal number, against underflow) keeps the enclosure despite rounding. Non-finite
//! inputs give the whole line, so no NaN can hide behind `f64::min`/`max`.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// A closed interval `[lo, hi]` (`lo ≤ hi`), or the whole line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Iv {
    pub(crate) lo: f64,
    pub(crate) hi: f64,
}

/// The whole line (an operation met a NaN or an overflow).
const ENTIRE: Iv = Iv {
    lo: f64::NEG_INFINITY,
    hi: f64::INFINITY,
};

/// `[lo, hi]` widened outward by one rounding of each end.
#[inline]
fn outward(lo: f64, hi: f64) -> Iv {
    if lo.is_nan() || hi.is_nan() {
        return ENTIRE;
    }
    Iv {
        lo: lo - lo.abs() * f64::EPSILON - f64::MIN_POSITIVE,
        hi: hi + hi.abs() * f64::EPSILON + f64::MIN_POSITIVE,
    }
}

impl Iv {
    /// The interval between two numbers (in either order); NaN gives the whole line.
    pub(crate) fn hull(a: f64, b: f64) -> Iv {
        if a.is_nan() || b.is_nan() {
            return ENTIRE;
        }
        Iv {
            lo: a.min(b),
            hi: a.max(b),
        }
    }

    /// The point interval `[x, x]` (exact: no rounding happened yet).
    pub(crate) fn point(x: f64) -> Iv {
        Iv::hull(x, x)
    }

    /// The largest magnitude in the interval (infinite for the whole line).
    pub(crate) fn mag(self) -> f64 {
        if self.lo.is_nan() || self.hi.is_nan() {
            return f64::INFINITY;
        }
        self.lo.abs().max(self.hi.abs())
    }

    /// `self + o`.
    #[inline]
    pub(crate) fn add(self, o: Iv) -> Iv {
        outward(self.lo + o.lo, self.hi + o.hi)
    }

    /// `self − o`.
    #[inline]
    pub(crate) fn sub(self, o: Iv) -> Iv {
        outward(self.lo - o.hi, self.hi - o.lo)
    }

    /// `self · o`.
    #[inline]
    pub(crate) fn mul(self, o: Iv) -> Iv {
        let p = [
            self.lo * o.lo,
            self.lo * o.hi,
            self.hi * o.lo,
            self.hi * o.hi,
        ];
        if p.iter().any(|x| x.is_nan()) {
            return ENTIRE;
        }
        let lo = p[0].min(p[1]).min(p[2]).min(p[3]);
        let hi = p[0].max(p[1]).max(p[2]).max(p[3]);
        outward(lo, hi)
    }

    /// `c · self` for an exact constant `c`.
    #[inline]
    pub(crate) fn scale(self, c: f64) -> Iv {
        let (a, b) = (c * self.lo, c * self.hi);
        if a.is_nan() || b.is_nan() {
            return ENTIRE;
        }
        outward(a.min(b), a.max(b))
    }

    /// `self²` (not below zero).
    pub(crate) fn sqr(self) -> Iv {
        let m = self.mag();
        let lo = if self.lo <= 0.0 && self.hi >= 0.0 {
            0.0
        } else {
            let n = self.lo.abs().min(self.hi.abs());
            n * n
        };
        let r = outward(lo, m * m);
        Iv {
            lo: r.lo.max(0.0),
            hi: r.hi,
        }
    }

    /// `(sin, cos)` over the interval. The end values come from `libm::sincos` (error
    /// below one ulp, so below 1.2e-16 on [−1, 1]; the ends are widened by 4.5e-16);
    /// an interior extremum (π/2 + kπ for the sine, kπ for the cosine) sets ±1.
    pub(crate) fn sin_cos(self) -> (Iv, Iv) {
        let whole = Iv { lo: -1.0, hi: 1.0 };
        // Also catches NaN and infinite ends.
        if !(self.hi - self.lo < PI) {
            return (whole, whole);
        }
        let (sl, cl) = libm::sincos(self.lo);
        let (sh, ch) = libm::sincos(self.hi);
        let holds = |c: f64| {
            // Whether c + 2kπ lies in the interval for some integer k.
            let k = ((self.lo - c) / TAU).ceil();
            c + k * TAU <= self.hi
        };
        let widen = |lo: f64, hi: f64, max_in: bool, min_in: bool| {
            let lo = if min_in {
                -1.0
            } else {
                (lo - 4.5e-16).max(-1.0)
            };
            let hi = if max_in { 1.0 } else { (hi + 4.5e-16).min(1.0) };
            Iv { lo, hi }
        };
        let s = widen(sl.min(sh), sl.max(sh), holds(FRAC_PI_2), holds(-FRAC_PI_2));
        let c = widen(cl.min(ch), cl.max(ch), holds(0.0), holds(PI));
        (s, c)
    }
}

#[cfg(test)]
mod tests {
    use super::Iv;
    use proptest::prelude::*;

    fn inside(x: f64, iv: Iv) -> bool {
        iv.lo <= x && x <= iv.hi
    }

    proptest! {
        /// Every operation's result at points of the operands lies in its interval.
        #[test]
        fn operations_enclose_their_point_results(
            a in -1e3f64..1e3, wa in 0.0f64..10.0, b in -1e3f64..1e3, wb in 0.0f64..10.0,
            ta in 0.0f64..1.0, tb in 0.0f64..1.0, c in -50.0f64..50.0,
        ) {
            let (x, y) = (Iv::hull(a, a + wa), Iv::hull(b, b + wb));
            let (px, py) = (a + ta * wa, b + tb * wb);
            prop_assert!(inside(px + py, x.add(y)));
            prop_assert!(inside(px - py, x.sub(y)));
            prop_assert!(inside(px * py, x.mul(y)));
            prop_assert!(inside(c * px, x.scale(c)));
            prop_assert!(inside(px * px, x.sqr()));
        }

        /// The sine and cosine of every point (401 per interval) lie in the enclosure,
        /// extrema inside the interval included.
        #[test]
        fn sin_cos_encloses(lo in -20.0f64..20.0, w in 0.0f64..3.2) {
            let x_iv = Iv::hull(lo, lo + w);
            let (s, c) = x_iv.sin_cos();
            for k in 0..=400 {
                // Clamped: the last point's rounding may leave the interval.
                let x = (lo + w * f64::from(k) / 400.0).min(x_iv.hi);
                prop_assert!(inside(x.sin(), s), "sin {x} not in {s:?}");
                prop_assert!(inside(x.cos(), c), "cos {x} not in {c:?}");
            }
        }
    }

    #[test]
    fn nan_and_overflow_give_no_bound() {
        let nan = Iv::point(f64::NAN);
        assert_eq!(nan.mag(), f64::INFINITY);
        let big = Iv::point(1e300);
        assert_eq!(big.mul(big).mag(), f64::INFINITY);
        let inf = Iv::hull(f64::NEG_INFINITY, f64::INFINITY);
        assert_eq!(inf.mul(Iv::point(0.0)).mag(), f64::INFINITY);
        assert_eq!(
            Iv::hull(0.0, f64::NAN).sin_cos().0,
            Iv { lo: -1.0, hi: 1.0 }
        );
    }
}
