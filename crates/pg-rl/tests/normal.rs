//! The special functions against 40-digit mpmath references (values rounded to f64), and
//! identities between them.
//!
//! Tolerances: Cody's approximations are accurate to ~1e-16 relative; the f64 evaluation
//! adds a few ulps (more in erfc at large x, where exp(−x²) amplifies the argument's
//! rounding by 2x²·ε — x = 26 gives ≈ 1.5e-13). The truncated-normal helpers combine
//! several of these and lose digits to the cancellation in Φ(hi) − Φ(lo) for narrow
//! intervals (relative error ≈ ε/(hi − lo)·lo).

// The references are printed to 20 digits, more than an f64 holds; the literal rounds to the
// nearest f64, which is what the comparison wants.
#![allow(clippy::excessive_precision)]

use approx::assert_relative_eq;
use pg_rl::normal::{cdf, erf, erfc, erfcx, ln_interval_mass, pdf, sf, truncated_mean};
use proptest::prelude::*;

#[test]
fn erf_reference_values() {
    let table = [
        (-3.0, -0.999_977_909_503_001_414_56),
        (-0.5, -0.520_499_877_813_046_537_68),
        (0.1, 0.112_462_916_018_284_898_4),
        (0.3, 0.328_626_759_459_127_416_19),
        (0.46875, 0.492_613_473_217_937_991_59),
        (0.5, 0.520_499_877_813_046_537_68),
        (1.0, 0.842_700_792_949_714_869_34),
        (2.0, 0.995_322_265_018_952_734_16),
        (3.5, 0.999_999_256_901_627_658_59),
        (4.0, 0.999_999_984_582_742_099_72),
        (6.0, 0.999_999_999_999_999_978_48),
    ];
    for (x, want) in table {
        assert_relative_eq!(erf(x), want, max_relative = 4.0 * f64::EPSILON);
    }
}

#[test]
fn erfc_reference_values() {
    let table = [
        (-2.0, 1.995_322_265_018_952_734_2, 4.0),
        (-0.3, 1.328_626_759_459_127_416_2, 4.0),
        (0.2, 0.777_297_410_789_521_533_82, 4.0),
        (0.5, 0.479_500_122_186_953_462_32, 4.0),
        (1.0, 0.157_299_207_050_285_130_66, 4.0),
        (2.0, 0.004_677_734_981_047_265_837_9, 8.0),
        (3.0, 2.209_049_699_858_544_137_3e-5, 16.0),
        (4.0, 1.541_725_790_028_001_885_2e-8, 32.0),
        (4.5, 1.966_160_441_542_887_476_3e-10, 64.0),
        (5.0, 1.537_459_794_428_034_850_2e-12, 64.0),
        (10.0, 2.088_487_583_762_544_757e-45, 256.0),
        (20.0, 5.395_865_611_607_900_928_9e-176, 1024.0),
        (26.0, 5.663_192_408_856_142_846_5e-296, 2048.0),
    ];
    for (x, want, ulps) in table {
        assert_relative_eq!(erfc(x), want, max_relative = ulps * f64::EPSILON);
    }
    assert_eq!(erfc(27.0), 0.0);
    assert_eq!(erfc(f64::INFINITY), 0.0);
    assert_eq!(erfc(f64::NEG_INFINITY), 2.0);
}

#[test]
fn erfcx_reference_values() {
    let table = [
        (-3.0, 16_205.988_853_999_586_625, 16.0),
        (-1.0, 5.008_980_080_762_283_466_3, 8.0),
        (0.0, 1.0, 1.0),
        (0.3, 0.734_599_334_567_655_149_92, 4.0),
        (1.0, 0.427_583_576_155_807_004_41, 4.0),
        (3.0, 0.179_001_151_181_389_950_42, 4.0),
        (5.0, 0.110_704_637_733_068_626_37, 4.0),
        (10.0, 0.056_140_992_743_822_585_858, 4.0),
        (30.0, 0.018_795_888_861_416_751_497, 4.0),
        (100.0, 0.005_641_613_782_989_432_903_6, 4.0),
        (1.0e5, 5.641_895_835_195_468_077_7e-6, 4.0),
        (1.0e8, 5.641_895_835_477_562_587_4e-9, 4.0),
        (1.0e300, 5.641_895_835_477_562_573_3e-301, 4.0),
    ];
    for (x, want, ulps) in table {
        assert_relative_eq!(erfcx(x), want, max_relative = ulps * f64::EPSILON);
    }
    assert_eq!(erfcx(f64::INFINITY), 0.0);
    assert_eq!(erfcx(-30.0), f64::INFINITY);
}

#[test]
fn nan_in_nan_out() {
    for f in [erf, erfc, erfcx, pdf, cdf, sf] {
        assert!(f(f64::NAN).is_nan());
    }
    assert!(truncated_mean(f64::NAN, 1.0).is_nan());
    assert!(ln_interval_mass(1.0, 1.0).is_nan(), "empty interval");
    assert!(truncated_mean(2.0, 1.0).is_nan(), "reversed interval");
}

/// References: 80-digit mpmath, (φ(lo) − φ(hi))/(Φ(hi) − Φ(lo)) and ln(Φ(hi) − Φ(lo)) with
/// Φ from erfc on the side where it does not cancel. Far-tail cases (lo = 50, 1000, hi = −40)
/// are where a naive Φ(hi) − Φ(lo) underflows to 0 and the ratio becomes 0/0.
#[test]
fn truncated_normal_reference_values() {
    let inf = f64::INFINITY;
    let table: [(f64, f64, f64, f64, f64); 16] = [
        (
            0.0,
            inf,
            0.797_884_560_802_865_355_88,
            -std::f64::consts::LN_2,
            1e-15,
        ),
        (
            -1.7,
            inf,
            0.098_435_919_689_931_506_737,
            -0.045_589_029_170_068_935_216,
            1e-14,
        ),
        (
            2.0,
            3.0,
            2.315_821_326_743_781_838_1,
            -3.844_353_426_334_205_621,
            1e-14,
        ),
        (
            -3.0,
            -1.0,
            -1.510_049_513_243_983_870_5,
            -1.849_566_420_547_608_382_8,
            1e-14,
        ),
        (
            -0.5,
            0.25,
            -0.119_250_558_964_100_561_63,
            -1.237_292_501_322_450_236_3,
            1e-14,
        ),
        (
            50.0,
            inf,
            50.019_984_031_905_639_809,
            -1_254.831_361_139_419_901_3,
            1e-15,
        ),
        (
            50.0,
            50.5,
            50.019_984_031_899_574_799,
            -1_254.831_361_139_432_036_1,
            1e-14,
        ),
        (
            -inf,
            -40.0,
            -40.024_968_847_207_263_723,
            -804.608_442_013_753_788_17,
            1e-15,
        ),
        (-inf, inf, 0.0, 0.0, 0.0),
        // Width 0.001 at lo = 10: the cancellation costs ≈ ε·lo/(hi − lo) = 1e4 ε.
        (
            10.0,
            10.001,
            10.000_499_166_626_416_597,
            -57.831_689_811_774_295_286,
            1e-11,
        ),
        (-0.001, 0.001, 0.0, -7.133_546_798_293_520_019_2, 1e-14),
        (
            5.0,
            30.0,
            5.186_503_967_125_842_115_6,
            -15.064_998_393_988_725_736,
            1e-14,
        ),
        (
            -30.0,
            0.0,
            -0.797_884_560_802_865_355_88,
            -std::f64::consts::LN_2,
            1e-15,
        ),
        (
            37.0,
            inf,
            37.026_987_686_126_990_096,
            -689.030_585_576_890_593_6,
            1e-15,
        ),
        (
            -8.0,
            inf,
            5.052_271_083_536_895_430_9e-15,
            -6.220_960_574_271_786_058_5e-16,
            1e-13,
        ),
        (
            1000.0,
            inf,
            1_000.000_999_998_000_01,
            -500_007.826_694_812_184_31,
            1e-15,
        ),
    ];
    for (lo, hi, m, ln_z, tol) in table {
        let got_m = truncated_mean(lo, hi);
        let got_l = ln_interval_mass(lo, hi);
        assert_relative_eq!(got_m, m, epsilon = 1e-300, max_relative = tol);
        assert_relative_eq!(got_l, ln_z, epsilon = 1e-300, max_relative = tol);
    }
}

/// Simpson's rule on [lo, hi] with 2000 panels: error ≈ (hi − lo)⁵/(180·n⁴)·max|f⁗| ≤ 1e-14
/// for intervals up to 6 wide, so this is an independent oracle to ~1e-12.
fn simpson(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
    let n = 2000;
    let h = (hi - lo) / f64::from(n);
    let mut s = f(lo) + f(hi);
    for k in 1..n {
        let w = if k % 2 == 1 { 4.0 } else { 2.0 };
        s += w * f(lo + h * f64::from(k));
    }
    s * h / 3.0
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn erf_plus_erfc_is_one(x in -6.0f64..6.0) {
        assert_relative_eq!(erf(x) + erfc(x), 1.0, max_relative = 4.0 * f64::EPSILON);
    }

    #[test]
    fn erfcx_is_scaled_erfc(x in -5.0f64..20.0) {
        // exp(x²) amplifies the rounding of x² (relative ε·x²) into the product.
        let want = (x * x).exp() * erfc(x);
        assert_relative_eq!(erfcx(x), want, max_relative = (8.0 + 2.0 * x * x) * f64::EPSILON);
    }

    #[test]
    fn cdf_and_sf_are_complements(x in -8.0f64..8.0) {
        assert_relative_eq!(cdf(x) + sf(x), 1.0, max_relative = 4.0 * f64::EPSILON);
        assert_relative_eq!(cdf(-x), sf(x), max_relative = 4.0 * f64::EPSILON);
    }

    /// Φ(hi) − Φ(lo) = ∫ φ, and the truncated mean = ∫ x φ / ∫ φ, by quadrature.
    #[test]
    fn interval_functions_match_quadrature(lo in -5.0f64..4.0, width in 0.05f64..6.0) {
        let hi = lo + width;
        let mass = simpson(pdf, lo, hi);
        let first = simpson(|x| x * pdf(x), lo, hi);
        assert_relative_eq!(ln_interval_mass(lo, hi), mass.ln(), epsilon = 1e-12, max_relative = 1e-10);
        assert_relative_eq!(truncated_mean(lo, hi), first / mass, epsilon = 1e-11, max_relative = 1e-9);
    }
}
