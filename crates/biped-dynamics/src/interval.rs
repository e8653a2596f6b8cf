//! A small interval arithmetic for the force guards' rate bounds
//! ([`crate::force_rates`]), in midpoint–radius form: `⟨m, r⟩` stands for `[m − r,
//! m + r]`, and every operation's result encloses every real result of its operands'
//! points. Each IEEE operation is correctly rounded (relative error at most `u = ε/2`),
//! so the radius of a result adds `ε·|m|` for the rounding of the midpoint, and the
//! radius itself is computed with a relative `4ε` margin (plus the smallest normal
//! number, against underflow). Midpoint–radius products are branch-free, which keeps
//! the bound cheap; NaN and overflow propagate into the midpoint or radius, so a
//! bound built from them is not finite (the caller then has no bound).

/// An interval `[m − r, m + r]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Iv {
    m: f64,
    r: f64,
}

const EPS: f64 = f64::EPSILON;
/// The radius's own rounding margin.
const GROW: f64 = 1.0 + 4.0 * f64::EPSILON;

impl Iv {
    /// `[0, 0]`.
    pub(crate) const ZERO: Iv = Iv { m: 0.0, r: 0.0 };

    /// The midpoint.
    pub(crate) fn mid(self) -> f64 {
        self.m
    }

    /// The interval widened by `d ≥ 0` on both sides.
    pub(crate) fn widen(self, d: f64) -> Iv {
        Iv {
            m: self.m,
            r: (self.r + d) * GROW,
        }
    }

    /// The interval between two numbers (in either order).
    pub(crate) fn hull(a: f64, b: f64) -> Iv {
        let m = 0.5 * a + 0.5 * b;
        let r = (0.5 * (b - a)).abs();
        Iv {
            m,
            r: r * GROW + EPS * m.abs() + f64::MIN_POSITIVE,
        }
    }

    /// The point interval `[x, x]`.
    pub(crate) fn point(x: f64) -> Iv {
        Iv { m: x, r: 0.0 }
    }

    /// The lower end (rounded down by the margin of `hull`'s inverse).
    #[cfg(test)]
    pub(crate) fn lo(self) -> f64 {
        (self.m - self.r) - EPS * (self.m.abs() + self.r)
    }

    /// The upper end.
    #[cfg(test)]
    pub(crate) fn hi(self) -> f64 {
        (self.m + self.r) + EPS * (self.m.abs() + self.r)
    }

    /// The largest magnitude in the interval (not finite after a NaN or overflow).
    pub(crate) fn mag(self) -> f64 {
        (self.m.abs() + self.r) * GROW
    }

    /// `self + o`.
    #[inline]
    pub(crate) fn add(self, o: Iv) -> Iv {
        let m = self.m + o.m;
        Iv {
            m,
            r: (self.r + o.r) * GROW + EPS * m.abs(),
        }
    }

    /// `self − o`.
    #[inline]
    pub(crate) fn sub(self, o: Iv) -> Iv {
        let m = self.m - o.m;
        Iv {
            m,
            r: (self.r + o.r) * GROW + EPS * m.abs(),
        }
    }

    /// `self · o`: `|x·y − m_x·m_y| ≤ |m_x| r_y + r_x |m_y| + r_x r_y`.
    #[inline]
    pub(crate) fn mul(self, o: Iv) -> Iv {
        let m = self.m * o.m;
        let r = self.m.abs() * o.r + self.r * o.m.abs() + self.r * o.r;
        Iv {
            m,
            r: r * GROW + EPS * m.abs() + f64::MIN_POSITIVE,
        }
    }

    /// `c · self` for an exact constant `c`.
    #[inline]
    pub(crate) fn scale(self, c: f64) -> Iv {
        let m = c * self.m;
        Iv {
            m,
            r: c.abs() * self.r * GROW + EPS * m.abs() + f64::MIN_POSITIVE,
        }
    }

    /// `self²`.
    pub(crate) fn sqr(self) -> Iv {
        self.mul(self)
    }

    /// The radius.
    pub(crate) fn rad(self) -> f64 {
        self.r
    }

    /// `(sin, cos)` over the interval, by Taylor's theorem around the midpoint
    /// ([`taylor_sin_cos`]; `libm::sincos` is within one ulp, below 1.2e-16).
    #[cfg(test)]
    pub(crate) fn sin_cos(self) -> (Iv, Iv) {
        let (s, c) = libm::sincos(self.m);
        taylor_sin_cos(s, c, self.r, 1.2e-16)
    }
}

/// `(sin, cos)` over `[θ − r, θ + r]` from `s`, `c` within `err` of `sin θ`, `cos θ`, by
/// Taylor's theorem to second order: `sin(θ + d) = s + c·d − s·d²/2 + R`, `|R| ≤ r³/6`,
/// so with `d ∈ [−r, r]` and `d²/2 ∈ [0, r²/2]` the sine lies within
/// `|c|·r + |s|·r²/4 + r³/6` of `s·(1 − r²/4)`; the cosine likewise with `−s·d − c·d²/2`.
/// As tight as the end values to second order, for one sine and cosine per interval.
pub(crate) fn taylor_sin_cos(s: f64, c: f64, r: f64, err: f64) -> (Iv, Iv) {
    let (q, cube) = (0.25 * r * r, r * r * r / 6.0);
    // The values' error `err` enters the centre, the slope and the curvature terms.
    let e = err * (1.0 + r + 2.0 * q);
    let rs = (c.abs() * r + s.abs() * q + cube + e) * GROW + EPS * s.abs();
    let rc = (s.abs() * r + c.abs() * q + cube + e) * GROW + EPS * c.abs();
    (
        Iv {
            m: s - s * q,
            r: rs,
        },
        Iv {
            m: c - c * q,
            r: rc,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::Iv;
    use proptest::prelude::*;

    fn inside(x: f64, iv: Iv) -> bool {
        iv.lo() <= x && x <= iv.hi()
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
        fn sin_cos_encloses(lo in -20.0f64..20.0, w in 0.0f64..2.0) {
            let x_iv = Iv::hull(lo, lo + w);
            let (s, c) = x_iv.sin_cos();
            for k in 0..=400 {
                // Clamped: the last point's rounding may leave the interval.
                let x = (lo + w * f64::from(k) / 400.0).min(lo + w);
                prop_assert!(inside(x.sin(), s), "sin {x} not in {s:?}");
                prop_assert!(inside(x.cos(), c), "cos {x} not in {c:?}");
            }
        }
    }

    /// The rounding margins at the cases they exist for, checked on the midpoint and
    /// radius themselves (`lo`/`hi` add a margin of their own): a hull whose midpoint
    /// rounds (1 and 1 + ε), one whose half-width underflows (0 and the smallest
    /// subnormal), a sum of radii that rounds down, and `widen` by exactly `d`.
    #[test]
    fn rounding_margins_keep_the_ends_inside() {
        let contains = |iv: Iv, x: f64| (x - iv.mid()).abs() <= iv.rad();
        for (a, b) in [(1.0, 1.0 + f64::EPSILON), (0.0, 5e-324), (-3.0, 7.0)] {
            let h = Iv::hull(a, b);
            assert!(contains(h, a) && contains(h, b), "{a}, {b}: {h:?}");
        }
        // 1 + 1e-16 rounds to 1: the radius's margin must make up for it.
        let sum = Iv { m: 0.0, r: 1.0 }.add(Iv { m: 0.0, r: 1e-16 });
        assert!(sum.rad() > 1.0, "{sum:?}");
        let diff = Iv { m: 0.0, r: 1.0 }.sub(Iv { m: 0.0, r: 1e-16 });
        assert!(diff.rad() > 1.0, "{diff:?}");
        let big = 2f64.powi(40);
        let h = Iv::hull(big, big + 2f64.powi(-12));
        assert!((big + 2f64.powi(-12) - h.mid()).abs() <= h.rad(), "{h:?}");
        assert!(Iv { m: 1.0, r: 1e-16 }.mag() > 1.0);
        // A midpoint that rounds: 1 + 1e-16 is 1, the margin must hold the 1e-16.
        assert!(Iv::point(1.0).add(Iv::point(1e-16)).rad() >= 1e-16);
        assert!(Iv::point(1.0).sub(Iv::point(-1e-16)).rad() >= 1e-16);
        let e = f64::EPSILON;
        for p in [
            Iv::point(1.0 + e).mul(Iv::point(1.0 + e)),
            Iv::point(1.0 + e).scale(1.0 + e),
        ] {
            assert!(p.rad() >= e * e, "(1 + ε)² rounds: {p:?}");
        }
        // |c|·r that rounds down: (1 + ε)² is 1 + 2ε in floats.
        let scaled = Iv { m: 0.0, r: 1.0 + e }.scale(1.0 + e);
        assert!(scaled.rad() > 1.0 + 2.0 * e, "{scaled:?}");
        // Products that underflow to 0 are not 0.
        assert!(Iv::point(1e-200).mul(Iv::point(1e-200)).rad() > 0.0);
        assert!(Iv::point(1e-200).scale(1e-200).rad() > 0.0);
        // [−1, 1]² needs the r_x·r_y term.
        assert!(Iv { m: 0.0, r: 1.0 }.mul(Iv { m: 0.0, r: 1.0 }).rad() >= 1.0);
        let w = Iv::point(1.0).widen(0.5);
        assert!(contains(w, 0.5) && contains(w, 1.5), "{w:?}");
        assert!(
            w.rad() <= 0.5 * (1.0 + 1e-15),
            "as tight as its margin: {w:?}"
        );
        let w = Iv::hull(1.0, 2.0).widen(0.25);
        assert!(contains(w, 0.75) && contains(w, 2.25) && w.rad() <= 0.75 * (1.0 + 1e-14));
    }

    proptest! {
        /// `taylor_sin_cos` is the enclosure its documentation states, to rounding:
        /// centre s·(1 − r²/4), radius |c|·r + |s|·r²/4 + r³/6 + err·(1 + r + r²/2) for
        /// the sine (s and c swapped for the cosine). A point (r = 0) is its value
        /// within err.
        #[test]
        fn taylor_sin_cos_is_the_documented_enclosure(
            x in -20.0f64..20.0, r in 0.0f64..1.0, err in 0.0f64..1e-15,
        ) {
            let (s, c) = (x.sin(), x.cos());
            let (si, ci) = super::taylor_sin_cos(s, c, r, err);
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-14 * b.abs().max(1e-300) + 1e-300;
            prop_assert!(close(si.mid(), s * (1.0 - r * r / 4.0)), "{si:?}");
            prop_assert!(close(ci.mid(), c * (1.0 - r * r / 4.0)), "{ci:?}");
            let tail = r * r * r / 6.0 + err * (1.0 + r + r * r / 2.0);
            let (rs, rc) = (c.abs() * r + s.abs() * r * r / 4.0 + tail, s.abs() * r + c.abs() * r * r / 4.0 + tail);
            prop_assert!(si.rad() >= rs && si.rad() <= rs * (1.0 + 1e-14) + 3.0 * f64::EPSILON, "{si:?} against {rs}");
            prop_assert!(ci.rad() >= rc && ci.rad() <= rc * (1.0 + 1e-14) + 3.0 * f64::EPSILON, "{ci:?} against {rc}");
        }
    }

    #[test]
    fn nan_and_overflow_give_no_bound() {
        assert!(!Iv::point(f64::NAN).mag().is_finite());
        let big = Iv::point(1e300);
        assert!(!big.mul(big).mag().is_finite());
        let inf = Iv::hull(0.0, f64::INFINITY);
        assert!(!inf.mul(Iv::point(0.0)).mag().is_finite());
        let (s, c) = Iv::hull(0.0, f64::NAN).sin_cos();
        assert!(!s.mag().is_finite() && !c.mag().is_finite());
    }
}
