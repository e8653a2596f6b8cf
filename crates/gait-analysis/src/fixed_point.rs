//! Fixed points and Floquet multipliers (documented in the crate docs, section "Fixed points and Floquet multipliers").

use nalgebra::{Complex, Matrix3, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::AnalysisError;
use crate::map::{Control, MapStep, StrideMap};
use crate::section::SectionState;

/// How the Jacobian of P^k is estimated (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct JacobianSettings {
    /// Central-difference step h (absolute, in rad and rad/s). Default 1e-4.
    pub step: f64,
    /// Also evaluate with h/2 and Richardson-extrapolate (twice the cost), reporting the
    /// conservative error estimate |D(h) − D(h/2)|/3. Default false.
    pub richardson: bool,
}

impl Default for JacobianSettings {
    fn default() -> Self {
        JacobianSettings {
            step: 1e-4,
            richardson: false,
        }
    }
}

/// Settings of Newton's method on P^k(x) − x.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NewtonSettings {
    /// Iteration cap (default 30).
    pub max_iterations: usize,
    /// Converged when ‖P^k(x) − x‖∞ ≤ this (default 1e-10, ten times the map's accuracy
    /// with the analysis tolerances, far above its noise).
    pub tolerance: f64,
    /// Smallest damping factor of the backtracking line search (default 1/64).
    pub min_damping: f64,
    /// Jacobian used inside the iteration.
    pub jacobian: JacobianSettings,
    /// Jacobian used for the multipliers at the converged point (default: Richardson).
    pub final_jacobian: JacobianSettings,
    /// Half-width of the band around |λ| = 1 that is reported as marginal (default 1e-6).
    pub marginal_band: f64,
}

impl Default for NewtonSettings {
    fn default() -> Self {
        NewtonSettings {
            max_iterations: 30,
            tolerance: 1e-10,
            min_damping: 1.0 / 64.0,
            jacobian: JacobianSettings::default(),
            final_jacobian: JacobianSettings {
                richardson: true,
                ..JacobianSettings::default()
            },
            marginal_band: 1e-6,
        }
    }
}

impl NewtonSettings {
    /// Checks every field, naming a bad one.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        let bad = |field, reason: &str| {
            Err(AnalysisError::InvalidSetting {
                field,
                reason: reason.into(),
            })
        };
        if self.max_iterations == 0 {
            return bad("max_iterations", "must be ≥ 1");
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return bad("tolerance", "must be finite and > 0");
        }
        if !(self.min_damping > 0.0 && self.min_damping <= 1.0) {
            return bad("min_damping", "must be in (0, 1]");
        }
        for j in [self.jacobian, self.final_jacobian] {
            if !(j.step.is_finite() && j.step > 0.0 && j.step < 0.1) {
                return bad("jacobian.step", "must be in (0, 0.1)");
            }
        }
        if !(self.marginal_band.is_finite() && self.marginal_band >= 0.0) {
            return bad("marginal_band", "must be finite and ≥ 0");
        }
        Ok(())
    }
}

/// A Jacobian estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JacobianEstimate {
    /// DP^k.
    pub matrix: Matrix3<f64>,
    /// Max-abs error estimate of the entries (Richardson only).
    pub error: Option<f64>,
}

/// DP^k(x) by central differences (see the module docs).
pub fn jacobian(
    map: &StrideMap,
    x: &SectionState,
    period: usize,
    settings: &JacobianSettings,
) -> Result<JacobianEstimate, AnalysisError> {
    let d1 = central(map, x, period, settings.step)?;
    if !settings.richardson {
        return Ok(JacobianEstimate {
            matrix: d1,
            error: None,
        });
    }
    let d2 = central(map, x, period, 0.5 * settings.step)?;
    let extrapolated = (d2 * 4.0 - d1) / 3.0;
    let error = (d2 - d1).abs().max() / 3.0;
    Ok(JacobianEstimate {
        matrix: extrapolated,
        error: Some(error),
    })
}

fn central(
    map: &StrideMap,
    x: &SectionState,
    period: usize,
    h: f64,
) -> Result<Matrix3<f64>, AnalysisError> {
    let images: Vec<Result<SectionState, AnalysisError>> = (0..6)
        .into_par_iter()
        .map(|i| {
            let (j, sign) = (i / 2, if i % 2 == 0 { 1.0 } else { -1.0 });
            let mut xp = *x;
            xp[j] += sign * h;
            map.image(&xp, period)
        })
        .collect();
    let mut m = Matrix3::zeros();
    let mut it = images.into_iter();
    for j in 0..3 {
        let plus = it.next().expect("six images")?;
        let minus = it.next().expect("six images")?;
        m.set_column(j, &((plus - minus) / (2.0 * h)));
    }
    Ok(m)
}

/// One Floquet multiplier (an eigenvalue of DP^k).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Multiplier {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
    /// |λ|.
    pub modulus: f64,
    /// arg λ \[rad\] in (−π, π].
    pub argument: f64,
}

impl Multiplier {
    fn from_complex(c: Complex<f64>) -> Multiplier {
        Multiplier {
            re: c.re,
            im: c.im,
            modulus: c.norm(),
            argument: c.arg(),
        }
    }

    /// As a complex number.
    pub fn complex(&self) -> Complex<f64> {
        Complex::new(self.re, self.im)
    }
}

/// Eigenvalues of `m`, sorted by decreasing modulus (ties: larger real part, then larger
/// imaginary part first).
pub fn multipliers(m: &Matrix3<f64>) -> Vec<Multiplier> {
    let mut v: Vec<Multiplier> = m
        .complex_eigenvalues()
        .iter()
        .map(|c| Multiplier::from_complex(*c))
        .collect();
    v.sort_by(|a, b| {
        b.modulus
            .total_cmp(&a.modulus)
            .then(b.re.total_cmp(&a.re))
            .then(b.im.total_cmp(&a.im))
    });
    v
}

/// A real eigenvector of `m` for the (real) eigenvalue `lambda`: the right singular vector
/// of m − λI with the smallest singular value, normalised to unit length.
pub fn real_eigenvector(m: &Matrix3<f64>, lambda: f64) -> Vector3<f64> {
    let a = m - Matrix3::identity() * lambda;
    let svd = a.svd(false, true);
    let v_t = svd.v_t.expect("requested V^T");
    let (imin, _) =
        svd.singular_values
            .iter()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |acc, (i, &s)| if s < acc.1 { (i, s) } else { acc },
            );
    let v: Vector3<f64> = v_t.row(imin).transpose();
    v / v.norm()
}

/// Stability verdict from the spectral radius.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stability {
    /// Every multiplier inside the unit circle (by more than the band).
    Stable,
    /// A multiplier outside the unit circle (by more than the band).
    Unstable,
    /// The largest multiplier within the band of the unit circle.
    Marginal,
}

impl Stability {
    /// The verdict for spectral radius `rho` with marginal band `band`.
    pub fn classify(rho: f64, band: f64) -> Stability {
        if rho < 1.0 - band {
            Stability::Stable
        } else if rho > 1.0 + band {
            Stability::Unstable
        } else {
            Stability::Marginal
        }
    }
}

/// A period-k fixed point of the map with its multipliers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FixedPoint {
    /// Period k (1 for a period-1 gait).
    pub period: usize,
    /// The torque law.
    pub control: Control,
    /// The orbit x*_0 … x*_{k−1} in section coordinates (θ, φ̇_st, φ̇_sw).
    pub orbit: Vec<[f64; 3]>,
    /// θ of each orbit point \[rad\] (model §6's θ_n).
    pub theta: Vec<f64>,
    /// ω of each orbit point \[rad/s\] (model §6's ω_n).
    pub omega: Vec<f64>,
    /// Duration of the step starting at each orbit point \[s\].
    pub step_durations: Vec<f64>,
    /// Whether any step of the orbit is a stumble.
    pub stumbles: bool,
    /// DP^k at x*_0, row-major.
    pub jacobian: [[f64; 3]; 3],
    /// Error estimate of the Jacobian entries (Richardson), if computed.
    pub jacobian_error: Option<f64>,
    /// Floquet multipliers (eigenvalues of DP^k), by decreasing modulus.
    pub multipliers: Vec<Multiplier>,
    /// Largest |λ|.
    pub spectral_radius: f64,
    /// Verdict.
    pub stability: Stability,
    /// ‖P^k(x*) − x*‖∞ at the solution.
    pub residual: f64,
    /// Newton iterations used.
    pub iterations: usize,
}

impl FixedPoint {
    /// x*_0 as a vector.
    pub fn x(&self) -> SectionState {
        Vector3::from(self.orbit[0])
    }

    /// DP^k as a matrix.
    pub fn jacobian_matrix(&self) -> Matrix3<f64> {
        let j = &self.jacobian;
        Matrix3::new(
            j[0][0], j[0][1], j[0][2], j[1][0], j[1][1], j[1][2], j[2][0], j[2][1], j[2][2],
        )
    }

    /// Smallest max-norm distance ‖x − x*_i‖∞ (rad and rad/s alike) to a point of the
    /// orbit.
    pub fn distance(&self, x: &SectionState) -> f64 {
        self.orbit
            .iter()
            .map(|p| (x - Vector3::from(*p)).abs().max())
            .fold(f64::INFINITY, f64::min)
    }
}

fn residual_of(x: &SectionState, steps: &[MapStep]) -> (SectionState, f64) {
    let f = steps.last().map_or(Vector3::zeros(), |s| s.x) - x;
    let r = f.abs().max();
    (f, r)
}

/// Newton's method on P^k(x) − x from `guess` (see the module docs), then the multipliers
/// at the solution.
pub fn find_fixed_point(
    map: &StrideMap,
    guess: &SectionState,
    period: usize,
    settings: &NewtonSettings,
) -> Result<FixedPoint, AnalysisError> {
    settings.validate()?;
    if period == 0 {
        return Err(AnalysisError::InvalidSetting {
            field: "period",
            reason: "must be ≥ 1".into(),
        });
    }
    let mut x = *guess;
    let mut steps = map.apply_k(&x, period)?;
    let (mut f, mut r) = residual_of(&x, &steps);
    let mut iterations = 0;
    let fail = |iterations, r, x: &SectionState, reason: String| AnalysisError::NoConvergence {
        period,
        iterations,
        residual: r,
        x: [x[0], x[1], x[2]],
        reason,
    };
    'newton: while r > settings.tolerance {
        if iterations >= settings.max_iterations {
            return Err(fail(iterations, r, &x, "iteration cap reached".into()));
        }
        iterations += 1;
        let j = jacobian(map, &x, period, &settings.jacobian)?.matrix - Matrix3::identity();
        let dx = match j.lu().solve(&(-f)) {
            Some(d) if d.iter().all(|v| v.is_finite()) => d,
            _ => return Err(fail(iterations, r, &x, "singular Jacobian DP^k − I".into())),
        };
        let mut alpha = 1.0;
        loop {
            let xt = x + dx * alpha;
            let accepted = match map.apply_k(&xt, period) {
                Ok(st) => {
                    let (ft, rt) = residual_of(&xt, &st);
                    if rt <= (1.0 - 1e-4 * alpha) * r {
                        x = xt;
                        steps = st;
                        f = ft;
                        r = rt;
                        true
                    } else {
                        false
                    }
                }
                Err(AnalysisError::StepFailed { .. } | AnalysisError::OffSection { .. }) => false,
                Err(e) => return Err(e),
            };
            if accepted {
                break;
            }
            alpha *= 0.5;
            if alpha < settings.min_damping {
                if dx.abs().max() <= 10.0 * settings.tolerance {
                    // The residual is at the map's noise floor: the Newton correction is
                    // itself below the tolerance, nothing better can be had.
                    break 'newton;
                }
                return Err(fail(
                    iterations,
                    r,
                    &x,
                    format!("line search failed (‖Δx‖∞ = {:e})", dx.abs().max()),
                ));
            }
        }
    }
    let jac = jacobian(map, &x, period, &settings.final_jacobian)?;
    Ok(assemble(
        map, &x, &steps, period, jac, r, iterations, settings,
    ))
}

#[allow(clippy::too_many_arguments)]
fn assemble(
    map: &StrideMap,
    x: &SectionState,
    steps: &[MapStep],
    period: usize,
    jac: JacobianEstimate,
    residual: f64,
    iterations: usize,
    settings: &NewtonSettings,
) -> FixedPoint {
    let mut orbit = vec![[x[0], x[1], x[2]]];
    for s in &steps[..period - 1] {
        orbit.push([s.x[0], s.x[1], s.x[2]]);
    }
    let theta = orbit.iter().map(|p| p[0]).collect();
    let mut omega = Vec::with_capacity(period);
    omega.push(steps[period - 1].record.omega);
    for s in &steps[..period - 1] {
        omega.push(s.record.omega);
    }
    let step_durations = steps.iter().map(|s| s.record.duration).collect();
    let stumbles = steps.iter().any(|s| s.record.stumble);
    let m = jac.matrix;
    let mults = multipliers(&m);
    let rho = mults.first().map_or(0.0, |l| l.modulus);
    FixedPoint {
        period,
        control: map.control(),
        orbit,
        theta,
        omega,
        step_durations,
        stumbles,
        jacobian: [
            [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
            [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
            [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
        ],
        jacobian_error: jac.error,
        multipliers: mults,
        spectral_radius: rho,
        stability: Stability::classify(rho, settings.marginal_band),
        residual,
        iterations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn multipliers_are_sorted_by_modulus_and_conjugate_pairs_kept() {
        // Block-diagonal: a rotation-scaling block (0.3 ± 0.4i, |λ| = 0.5) and 0.9.
        let m = Matrix3::new(0.3, -0.4, 0.0, 0.4, 0.3, 0.0, 0.0, 0.0, 0.9);
        let v = multipliers(&m);
        assert_relative_eq!(v[0].re, 0.9, epsilon = 1e-14);
        assert_eq!(v[0].im, 0.0);
        assert_relative_eq!(v[1].modulus, 0.5, epsilon = 1e-14);
        assert_relative_eq!(v[1].re, 0.3, epsilon = 1e-14);
        assert_relative_eq!(v[1].im, 0.4, epsilon = 1e-14);
        assert_relative_eq!(v[2].im, -0.4, epsilon = 1e-14);
        assert_relative_eq!(v[1].argument, 0.4f64.atan2(0.3), epsilon = 1e-14);
    }

    #[test]
    fn real_eigenvector_solves_the_eigenproblem() {
        let m = Matrix3::new(-1.2, 0.3, 0.1, 0.2, 0.4, -0.5, 0.0, 0.7, 0.1);
        for l in multipliers(&m).iter().filter(|l| l.im == 0.0) {
            let v = real_eigenvector(&m, l.re);
            assert_relative_eq!(v.norm(), 1.0, epsilon = 1e-14);
            assert!((m * v - v * l.re).norm() < 1e-12);
        }
    }

    #[test]
    fn stability_verdict_uses_the_band() {
        assert_eq!(Stability::classify(0.5, 1e-6), Stability::Stable);
        assert_eq!(Stability::classify(1.0 + 1e-7, 1e-6), Stability::Marginal);
        assert_eq!(Stability::classify(1.0 - 1e-7, 1e-6), Stability::Marginal);
        assert_eq!(Stability::classify(1.01, 1e-6), Stability::Unstable);
    }

    #[test]
    fn settings_are_validated() {
        let mut s = NewtonSettings::default();
        assert!(s.validate().is_ok());
        s.jacobian.step = 0.0;
        assert!(matches!(
            s.validate(),
            Err(AnalysisError::InvalidSetting {
                field: "jacobian.step",
                ..
            })
        ));
        let s = NewtonSettings {
            max_iterations: 0,
            ..NewtonSettings::default()
        };
        assert!(s.validate().is_err());
    }
}
