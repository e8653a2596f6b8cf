//! The standard normal distribution's special functions, written to stay accurate in the tails.
//!
//! [`erf`], [`erfc`] and the scaled [`erfcx`]`(x) = exp(x²)·erfc(x)` follow W. J. Cody's
//! rational Chebyshev approximations ("Rational Chebyshev approximations for the error
//! function", Math. Comp. 23 (1969) 631–637; the public-domain SPECFUN routine `CALERF`),
//! accurate to a few ulps over the whole real line in IEEE double precision. From them come
//! the density [`pdf`] φ, the distribution [`cdf`] Φ and survival [`sf`] functions, and the
//! two quantities the truncated-Gaussian policy needs for a box `[lo, hi]` in standard units:
//!
//! * [`ln_interval_mass`]`(lo, hi) = ln(Φ(hi) − Φ(lo))`,
//! * [`truncated_mean`]`(lo, hi) = (φ(lo) − φ(hi)) / (Φ(hi) − Φ(lo))`, the mean of a standard
//!   normal conditioned on `lo ≤ Z ≤ hi`.
//!
//! Both stay finite and accurate when the interval lies far in a tail (for example
//! `lo = 50`, where `Φ(hi) − Φ(lo)` underflows): the ratio is then rewritten with the Mills
//! ratio `Q(x)/φ(x) = √(π/2)·erfcx(x/√2)`, which never underflows.

use std::f64::consts::FRAC_1_SQRT_2;

/// 1/√π.
const SQRPI: f64 = 5.641_895_835_477_563e-1;
/// √(π/2).
const SQRT_HALF_PI: f64 = 1.253_314_137_315_500_3;
/// ln √(2π).
const LN_SQRT_2PI: f64 = 0.918_938_533_204_672_7;
/// 1/√(2π).
const FRAC_1_SQRT_2PI: f64 = 0.398_942_280_401_432_7;

const THRESH: f64 = 0.46875;
const XNEG: f64 = -26.628;
const XSMALL: f64 = 1.11e-16;
const XBIG: f64 = 26.543;
const XHUGE: f64 = 6.71e7;
const XMAX: f64 = 2.53e307;

// Cody (1969), erf on |x| ≤ 0.46875.
const A: [f64; 5] = [
    3.161_123_743_870_565_5,
    1.138_641_541_510_501_6E2,
    3.774_852_376_853_02E2,
    3.209_377_589_138_469_4E3,
    1.857_777_061_846_031_5E-1,
];
const B: [f64; 4] = [
    2.360_129_095_234_412_2E1,
    2.440_246_379_344_441_7E2,
    1.282_616_526_077_372_3E3,
    2.844_236_833_439_171E3,
];
// Cody (1969), erfc on 0.46875 < |x| ≤ 4.
const C: [f64; 9] = [
    5.641_884_969_886_701E-1,
    8.883_149_794_388_377,
    6.611_919_063_714_163E1,
    2.986_351_381_974_001E2,
    8.819_522_212_417_69E2,
    1.712_047_612_634_070_7E3,
    2.051_078_377_826_071_6E3,
    1.230_339_354_797_997_2E3,
    2.153_115_354_744_038_3E-8,
];
const D: [f64; 8] = [
    1.574_492_611_070_983_5E1,
    1.176_939_508_913_125E2,
    5.371_811_018_620_099E2,
    1.621_389_574_566_690_3E3,
    3.290_799_235_733_459_7E3,
    4.362_619_090_143_247E3,
    3.439_367_674_143_721_6E3,
    1.230_339_354_803_749_5E3,
];
// Cody (1969), erfc on |x| > 4 (in 1/x²).
const P: [f64; 6] = [
    3.053_266_349_612_323_6E-1,
    3.603_448_999_498_044_5E-1,
    1.257_817_261_112_292_6E-1,
    1.608_378_514_874_227_5E-2,
    6.587_491_615_298_378E-4,
    1.631_538_713_730_209_7E-2,
];
const Q: [f64; 5] = [
    2.568_520_192_289_822,
    1.872_952_849_923_460_4,
    5.279_051_029_514_285E-1,
    6.051_834_131_244_132E-2,
    2.335_204_976_268_691_8E-3,
];

#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Erf,
    Erfc,
    Erfcx,
}

/// `exp(-y²)` computed as `exp(-ysq²)·exp(-del)` with `ysq` = y rounded down to 1/16, which
/// avoids the error amplification of forming `y²` directly (Cody's device).
/// Only called with |y| < 27, where the cast truncates exactly like `f64::trunc`.
#[allow(clippy::cast_possible_truncation, clippy::cast_precision_loss)]
fn trunc16(y: f64) -> f64 {
    ((y * 16.0) as i64) as f64 / 16.0
}

fn exp_neg_sq(y: f64) -> f64 {
    let ysq = trunc16(y);
    let del = (y - ysq) * (y + ysq);
    (-ysq * ysq).exp() * (-del).exp()
}

/// Cody's `CALERF`: erf, erfc or erfcx of `x`. Three rational approximations, by |x|:
/// erf on |x| ≤ 0.5 ([`calerf_small`]), erfc on 0.5 < |x| ≤ 4 ([`calerfc_mid`]) and on
/// |x| > 4 ([`calerfc_tail`]); the last two are then fixed up for the sign and the kind
/// ([`fix_up`]).
fn calerf(x: f64, kind: Kind) -> f64 {
    let y = x.abs();
    if y <= THRESH {
        return calerf_small(x, y, kind);
    }
    let result = if y <= 4.0 {
        calerfc_mid(y, kind)
    } else {
        calerfc_tail(y, kind)
    };
    fix_up(x, result, kind)
}

/// |x| ≤ 0.5: erf by its rational approximation in x², and erfc, erfcx from it.
fn calerf_small(x: f64, y: f64, kind: Kind) -> f64 {
    let ysq = if y > XSMALL { y * y } else { 0.0 };
    let mut xnum = A[4] * ysq;
    let mut xden = ysq;
    for i in 0..3 {
        xnum = (xnum + A[i]) * ysq;
        xden = (xden + B[i]) * ysq;
    }
    let erf = x * (xnum + A[3]) / (xden + B[3]);
    match kind {
        Kind::Erf => erf,
        Kind::Erfc => 1.0 - erf,
        Kind::Erfcx => ysq.exp() * (1.0 - erf),
    }
}

/// 0.5 < y ≤ 4: erfc(y) (erfcx(y) for `Kind::Erfcx`) by its rational approximation in y.
fn calerfc_mid(y: f64, kind: Kind) -> f64 {
    let mut xnum = C[8] * y;
    let mut xden = y;
    for i in 0..7 {
        xnum = (xnum + C[i]) * y;
        xden = (xden + D[i]) * y;
    }
    let mut result = (xnum + C[7]) / (xden + D[7]);
    if kind != Kind::Erfcx {
        result *= exp_neg_sq(y);
    }
    result
}

/// y > 4: erfc(y) (erfcx(y) for `Kind::Erfcx`) by the asymptotic rational approximation
/// in 1/y²; 0 where erfc underflows, √π⁻¹/y where erfcx's correction is negligible.
fn calerfc_tail(y: f64, kind: Kind) -> f64 {
    if y >= XBIG {
        if kind != Kind::Erfcx || y >= XMAX {
            return 0.0;
        }
        if y >= XHUGE {
            return SQRPI / y;
        }
    }
    let ysq = 1.0 / (y * y);
    let mut xnum = P[5] * ysq;
    let mut xden = ysq;
    for i in 0..4 {
        xnum = (xnum + P[i]) * ysq;
        xden = (xden + Q[i]) * ysq;
    }
    let mut result = ysq * (xnum + P[4]) / (xden + Q[4]);
    result = (SQRPI - result) / y;
    if kind != Kind::Erfcx {
        result *= exp_neg_sq(y);
    }
    result
}

/// Cody's fix-up of erfc(|x|) (or erfcx(|x|)) for a negative argument, and erf from erfc.
fn fix_up(x: f64, result: f64, kind: Kind) -> f64 {
    match kind {
        Kind::Erf => {
            let r = (0.5 - result) + 0.5;
            if x < 0.0 { -r } else { r }
        }
        Kind::Erfc => {
            if x < 0.0 {
                2.0 - result
            } else {
                result
            }
        }
        Kind::Erfcx => {
            if x < 0.0 {
                if x < XNEG {
                    f64::INFINITY
                } else {
                    let ysq = trunc16(x);
                    let del = (x - ysq) * (x + ysq);
                    let e = (ysq * ysq).exp() * del.exp();
                    (e + e) - result
                }
            } else {
                result
            }
        }
    }
}

/// The error function erf(x) = (2/√π) ∫₀ˣ e^{−t²} dt.
#[must_use]
pub fn erf(x: f64) -> f64 {
    calerf(x, Kind::Erf)
}

/// The complementary error function erfc(x) = 1 − erf(x), accurate (relative) for large `x`
/// until it underflows to 0 at x ≈ 26.5.
#[must_use]
pub fn erfc(x: f64) -> f64 {
    calerf(x, Kind::Erfc)
}

/// The scaled complementary error function erfcx(x) = exp(x²)·erfc(x); ≈ 1/(x√π) for large
/// `x`, never underflows for x ≥ 0; `+∞` for x < −26.6 (where it overflows).
#[must_use]
pub fn erfcx(x: f64) -> f64 {
    calerf(x, Kind::Erfcx)
}

/// The standard normal density φ(x) = exp(−x²/2)/√(2π).
#[must_use]
pub fn pdf(x: f64) -> f64 {
    if x.is_infinite() {
        return 0.0;
    }
    FRAC_1_SQRT_2PI * (-0.5 * x * x).exp()
}

/// The standard normal distribution function Φ(x) = ½·erfc(−x/√2), accurate (relative) in
/// the lower tail.
#[must_use]
pub fn cdf(x: f64) -> f64 {
    0.5 * erfc(-x * FRAC_1_SQRT_2)
}

/// The standard normal survival function Q(x) = 1 − Φ(x) = ½·erfc(x/√2), accurate (relative)
/// in the upper tail.
#[must_use]
pub fn sf(x: f64) -> f64 {
    0.5 * erfc(x * FRAC_1_SQRT_2)
}

/// The Mills ratio Q(x)/φ(x) = √(π/2)·erfcx(x/√2); 0 at `x = +∞`.
fn mills(x: f64) -> f64 {
    SQRT_HALF_PI * erfcx(x * FRAC_1_SQRT_2)
}

/// For `0 ≤ lo < hi ≤ ∞`: `(φ(lo) − φ(hi))/φ(lo)` and `(Q(lo) − Q(hi))/φ(lo)`, both free of
/// underflow however far `lo` is in the tail.
fn upper_tail_parts(lo: f64, hi: f64) -> (f64, f64) {
    // ln φ(hi) − ln φ(lo) = −(hi − lo)(hi + lo)/2; −∞ when hi = ∞.
    let ln_ratio = -0.5 * (hi - lo) * (hi + lo);
    let ratio = ln_ratio.exp();
    let num = -ln_ratio.exp_m1();
    let tail_hi = if ratio == 0.0 { 0.0 } else { mills(hi) * ratio };
    let den = mills(lo) - tail_hi;
    (num, den)
}

/// ln(Φ(hi) − Φ(lo)), the log-probability that a standard normal lies in `[lo, hi]`
/// (`lo < hi`; either end may be infinite). Stable far in either tail, where the probability
/// itself underflows; `−∞` only if the probability is 0 to the precision of its logarithm,
/// and NaN if `lo ≥ hi` or an argument is NaN.
#[must_use]
pub fn ln_interval_mass(lo: f64, hi: f64) -> f64 {
    if lo.is_nan() || hi.is_nan() || lo >= hi {
        return f64::NAN;
    }
    if lo >= 0.0 {
        let (_, den) = upper_tail_parts(lo, hi);
        -0.5 * lo * lo - LN_SQRT_2PI + den.ln()
    } else if hi <= 0.0 {
        ln_interval_mass(-hi, -lo)
    } else {
        let (tails, mass) = straddling_mass(lo, hi, pdf(lo), pdf(hi));
        if tails < 0.5 {
            // ln(1 − tails) keeps the tails' digits when the mass is near 1.
            (-tails).ln_1p()
        } else {
            mass.ln()
        }
    }
}

/// The mean of a standard normal conditioned on `[lo, hi]`:
/// `(φ(lo) − φ(hi)) / (Φ(hi) − Φ(lo))` (`lo < hi`; either end may be infinite; 0 for the
/// whole line). Stable far in either tail: for `lo = 50, hi = ∞` it returns ≈ 50.02.
/// NaN if `lo ≥ hi` or an argument is NaN.
#[must_use]
pub fn truncated_mean(lo: f64, hi: f64) -> f64 {
    if lo.is_nan() || hi.is_nan() || lo >= hi {
        return f64::NAN;
    }
    if lo >= 0.0 {
        let (num, den) = upper_tail_parts(lo, hi);
        num / den
    } else if hi <= 0.0 {
        -truncated_mean(-hi, -lo)
    } else {
        let (pdf_lo, pdf_hi) = (pdf(lo), pdf(hi));
        let (_, mass) = straddling_mass(lo, hi, pdf_lo, pdf_hi);
        (pdf_lo - pdf_hi) / mass
    }
}

/// For `lo < 0 < hi`, given φ(lo) and φ(hi): the two tails Φ(lo) + Q(hi) and the mass
/// Φ(hi) − Φ(lo), accurate (relative) both when the mass is near 1 and when it is small.
fn straddling_mass(lo: f64, hi: f64, pdf_lo: f64, pdf_hi: f64) -> (f64, f64) {
    // Q(x) = φ(x)·(Q(x)/φ(x)), with the φ the caller needs anyway: no exp beyond erfcx's.
    let tail = |x: f64, pdf_x: f64| {
        if x.is_infinite() {
            0.0
        } else {
            pdf_x * mills(x)
        }
    };
    let tails = tail(-lo, pdf_lo) + tail(hi, pdf_hi);
    let mass = if tails < 0.5 {
        1.0 - tails
    } else {
        // Both tails large: the interval hugs 0 and 1 − tails would cancel; a sum of two
        // positive erf terms does not.
        0.5 * (erf(hi * FRAC_1_SQRT_2) + erf(-lo * FRAC_1_SQRT_2))
    };
    (tails, mass)
}
