//! The black-box searches: uniform random search and sep-CMA-ES, each an [`AskTell`]
//! search of a box (a [`Learner`](super::Learner) through
//! [`AskTellLearner`](super::AskTellLearner)).

use rand::rngs::Xoshiro256PlusPlus;
use rand::{Rng, RngExt, SeedableRng};
use rand_distr::StandardNormal;

use crate::bounds::Bounds;
use crate::error::{ConfigError, LearnError};

use super::ask_tell::{AskTell, BestReturn};

/// The box, checked: every bound finite with lower < upper.
fn check_box<const N: usize>(bounds: &[Bounds; N]) -> Result<(), ConfigError> {
    for (i, b) in bounds.iter().enumerate() {
        if !(b.lower.is_finite() && b.upper.is_finite() && b.lower < b.upper) {
            return Err(ConfigError::Unordered {
                field: format!("search_box[{i}]"),
                lower: b.lower,
                upper: b.upper,
                expected: "finite and below",
            });
        }
    }
    Ok(())
}

fn clamp_box<const N: usize>(bounds: &[Bounds; N], mut t: [f64; N]) -> [f64; N] {
    for (x, b) in t.iter_mut().zip(bounds) {
        *x = x.clamp(b.lower, b.upper);
    }
    t
}

/// Uniform random search in a box: each episode's candidate is drawn uniformly (one
/// uniform per component, in component order, from one `Xoshiro256PlusPlus` seeded with
/// `seed_from_u64`).
#[derive(Debug, Clone, PartialEq)]
pub struct RandomSearch<const N: usize> {
    bounds: [Bounds; N],
    rng: Xoshiro256PlusPlus,
}

impl<const N: usize> RandomSearch<N> {
    /// A search of `bounds` seeded with `seed`.
    ///
    /// # Errors
    /// [`ConfigError::Unordered`] for a bound that is not finite with lower < upper.
    pub fn new(bounds: [Bounds; N], seed: u64) -> Result<Self, ConfigError> {
        check_box(&bounds)?;
        Ok(RandomSearch {
            bounds,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
        })
    }
}

impl<const N: usize> AskTell<N> for RandomSearch<N> {
    fn ask(&mut self) -> Result<[f64; N], LearnError> {
        let rng = &mut self.rng;
        Ok(self
            .bounds
            .map(|b| b.lower + (b.upper - b.lower) * rng.random::<f64>()))
    }
    fn tell(&mut self, _: [f64; N], _: f64) -> Result<(), LearnError> {
        Ok(())
    }
    /// The best candidate so far (the box's lower corner before any episode).
    fn mean_action(&self, best: Option<&BestReturn<N>>) -> [f64; N] {
        best.map_or(self.bounds.map(|b| b.lower), |b| b.action)
    }
    /// The standard deviation of the uniform draw, (upper − lower)/√12.
    fn sigma(&self) -> [f64; N] {
        self.bounds.map(|b| (b.upper - b.lower) / 12f64.sqrt())
    }
    fn rng_mut(&mut self) -> &mut dyn Rng {
        &mut self.rng
    }
}

/// A sampled candidate of the current generation: z ~ N(0, I), y = √C z, its return.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Sample<const N: usize> {
    z: [f64; N],
    y: [f64; N],
    f: f64,
}

/// sep-CMA-ES (Ros & Hansen 2008: CMA-ES with a diagonal covariance) maximising the
/// return, as ask/tell over episodes, with the standard weights and learning rates
/// (Hansen's tutorial, c_μ scaled by (n + 2)/3 for the diagonal variant). It works in
/// box-normalised coordinates (each axis scaled to [0, 1]) from the mean `start`, σ₀ = ¼,
/// candidates clamped into the box. A generation of λ candidates is begun only while λ
/// episodes of the budget remain; the rest of the budget (and any episode past it) is
/// spent on the mean. The λ normal vectors of a generation are drawn candidate by candidate, N standard normals
/// each, from one `Xoshiro256PlusPlus` seeded with `seed_from_u64`.
#[derive(Debug, Clone, PartialEq)]
pub struct SepCmaEs<const N: usize> {
    bounds: [Bounds; N],
    rng: Xoshiro256PlusPlus,
    lambda: usize,
    mu: usize,
    budget: u64,
    weights: Vec<f64>,
    mueff: f64,
    mean: [f64; N],
    sigma: f64,
    diag: [f64; N],
    ps: [f64; N],
    pc: [f64; N],
    generation: usize,
    population: Vec<Sample<N>>,
    /// The episode's candidate: a sample (z, y), or `None` for the mean.
    current: Option<([f64; N], [f64; N])>,
    /// Episodes completed.
    episodes: u64,
    /// The budget no longer holds a generation: the mean is evaluated from now on.
    on_mean: bool,
}

impl<const N: usize> SepCmaEs<N> {
    /// A search of `bounds` from `start` (box-normalised: 0.5 the centre, 0 the lower
    /// corner), λ candidates per generation, the best μ recombined, `budget` episodes,
    /// seeded with `seed`.
    ///
    /// # Errors
    /// [`ConfigError`] for a bad box, a `start` outside [0, 1], λ < 2 or μ outside
    /// 1 … λ.
    pub fn new(
        bounds: [Bounds; N],
        start: [f64; N],
        lambda: usize,
        mu: usize,
        budget: u64,
        seed: u64,
    ) -> Result<Self, ConfigError> {
        check_box(&bounds)?;
        for (i, &s) in start.iter().enumerate() {
            if !(0.0..=1.0).contains(&s) {
                return Err(ConfigError::OutOfRange {
                    field: format!("start[{i}]"),
                    value: s,
                    expected: "in [0, 1] (box-normalised)",
                });
            }
        }
        let count = |field: &str, value: usize, expected| ConfigError::BadCount {
            field: field.to_owned(),
            value: value as u64,
            expected,
        };
        if lambda < 2 {
            return Err(count("lambda", lambda, "at least 2"));
        }
        if mu == 0 || mu > lambda {
            return Err(count("mu", mu, "from 1 to lambda"));
        }
        let raw: Vec<f64> = (0..mu)
            .map(|i| (mu as f64 + 0.5).ln() - ((i + 1) as f64).ln())
            .collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|x| x / sum).collect();
        let mueff = 1.0 / weights.iter().map(|x| x * x).sum::<f64>();
        Ok(SepCmaEs {
            bounds,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            lambda,
            mu,
            budget,
            weights,
            mueff,
            mean: start,
            sigma: 0.25,
            diag: [1.0; N],
            ps: [0.0; N],
            pc: [0.0; N],
            generation: 0,
            population: Vec::with_capacity(lambda),
            current: None,
            episodes: 0,
            on_mean: false,
        })
    }

    /// Box-normalised x to the action.
    fn action_of(&self, x: [f64; N]) -> [f64; N] {
        let b = &self.bounds;
        clamp_box(
            b,
            std::array::from_fn(|i| b[i].lower + (b[i].upper - b[i].lower) * x[i]),
        )
    }

    /// The next sample, or `None` (the mean) once a whole generation no longer fits
    /// into the budget (from then on, always the mean).
    fn sample(&mut self) -> Option<([f64; N], [f64; N])> {
        if self.population.is_empty()
            && !self.on_mean
            && self.episodes + self.lambda as u64 > self.budget
        {
            self.on_mean = true;
        }
        if self.on_mean {
            return None;
        }
        let z: [f64; N] = std::array::from_fn(|_| self.rng.sample(StandardNormal));
        let y: [f64; N] = std::array::from_fn(|i| self.diag[i].sqrt() * z[i]);
        Some((z, y))
    }

    /// Tell: one generation's update from its λ samples.
    // Component by component as in Hansen's tutorial (and as the search was written in
    // qpdw-experiments before, so the arithmetic is the same operation for operation).
    #[allow(clippy::needless_range_loop)]
    fn update(&mut self) {
        let (mu, w, mueff) = (self.mu, &self.weights, self.mueff);
        let n = N as f64;
        let cs = (mueff + 2.0) / (n + mueff + 5.0);
        let ds = 1.0 + 2.0 * (((mueff - 1.0) / (n + 1.0)).sqrt() - 1.0).max(0.0) + cs;
        let cc = (4.0 + mueff / n) / (n + 4.0 + 2.0 * mueff / n);
        let c1 = 2.0 / ((n + 1.3).powi(2) + mueff);
        let cmu = ((2.0 * (mueff - 2.0 + 1.0 / mueff) / ((n + 2.0).powi(2) + mueff)) * (n + 2.0)
            / 3.0)
            .min(1.0 - c1);
        let chi = n.sqrt() * (1.0 - 1.0 / (4.0 * n) + 1.0 / (21.0 * n * n));
        let pop = &mut self.population;
        // Best return first; the sort is stable, so ties keep sampling order.
        pop.sort_by(|a, b| b.f.total_cmp(&a.f));
        let zw: [f64; N] = std::array::from_fn(|i| (0..mu).map(|k| w[k] * pop[k].z[i]).sum());
        let yw: [f64; N] = std::array::from_fn(|i| (0..mu).map(|k| w[k] * pop[k].y[i]).sum());
        for i in 0..N {
            self.mean[i] = (self.mean[i] + self.sigma * yw[i]).clamp(0.0, 1.0);
            self.ps[i] = (1.0 - cs) * self.ps[i] + (cs * (2.0 - cs) * mueff).sqrt() * zw[i];
        }
        self.generation += 1;
        let ps_norm = self.ps.iter().map(|x| x * x).sum::<f64>().sqrt();
        let hs = ps_norm / (1.0 - (1.0 - cs).powi(2 * self.generation as i32)).sqrt() / chi
            < 1.4 + 2.0 / (n + 1.0);
        for i in 0..N {
            self.pc[i] = (1.0 - cc) * self.pc[i]
                + if hs {
                    (cc * (2.0 - cc) * mueff).sqrt() * yw[i]
                } else {
                    0.0
                };
            let rank_mu: f64 = (0..mu).map(|k| w[k] * pop[k].y[i] * pop[k].y[i]).sum();
            self.diag[i] =
                ((1.0 - c1 - cmu) * self.diag[i] + c1 * self.pc[i] * self.pc[i] + cmu * rank_mu)
                    .max(1e-12);
        }
        self.sigma = (self.sigma * ((cs / ds) * (ps_norm / chi - 1.0)).exp()).min(1.0);
        pop.clear();
    }
}

impl<const N: usize> AskTell<N> for SepCmaEs<N> {
    fn ask(&mut self) -> Result<[f64; N], LearnError> {
        self.current = self.sample();
        let x = match self.current {
            Some((_, y)) => {
                std::array::from_fn(|i| (self.mean[i] + self.sigma * y[i]).clamp(0.0, 1.0))
            }
            None => self.mean,
        };
        Ok(self.action_of(x))
    }
    fn tell(&mut self, _: [f64; N], f: f64) -> Result<(), LearnError> {
        self.episodes += 1;
        if let Some((z, y)) = self.current.take() {
            self.population.push(Sample { z, y, f });
            if self.population.len() == self.lambda {
                self.update();
            }
        }
        Ok(())
    }
    /// The distribution's mean, as an action.
    fn mean_action(&self, _: Option<&BestReturn<N>>) -> [f64; N] {
        self.action_of(self.mean)
    }
    /// The distribution's standard deviation per component, σ √Cᵢᵢ, as an action scale.
    fn sigma(&self) -> [f64; N] {
        std::array::from_fn(|i| {
            self.sigma * self.diag[i].sqrt() * (self.bounds[i].upper - self.bounds[i].lower)
        })
    }
    fn rng_mut(&mut self) -> &mut dyn Rng {
        &mut self.rng
    }
}
