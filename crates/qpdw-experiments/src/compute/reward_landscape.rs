//! The reward of the paper's eq. (8) and its landscape (the paper's Fig. 3).
//!
//! r_n = θ_{n+1} · exp(−(θ_{n+1} − θ_n)²)
//!
//! The exponential rewards a step that repeats the previous inter-leg angle (a periodic
//! gait), the factor θ_{n+1} rewards long strides and punishes steps in place or backwards
//! (θ_{n+1} ≤ 0 gives r ≤ 0). A step that ends in a failure gets [`FAILURE_REWARD`] = 0
//! instead (model specification §8).
//!
//! For a fixed θ_n the reward is largest at the θ_{n+1} where ∂r/∂θ_{n+1} =
//! exp(−d²)·(1 − 2θ_{n+1}d) = 0 with d = θ_{n+1} − θ_n, i.e. 2θ_{n+1}² − 2θ_nθ_{n+1} − 1 = 0,
//! whose larger root is [`best_next_theta`]: θ_{n+1}* = (θ_n + √(θ_n² + 2)) / 2. This ridge
//! lies *above* the identity θ_{n+1} = θ_n (by (√(θ_n² + 2) − θ_n)/2 > 0), so the reward
//! alone always asks for a slightly longer next step.
//!
//! The figure is drawn in the render layer, [`crate::render::figures::reward`].

use serde::{Deserialize, Serialize};

/// Reward of a step that ends in a failure (fall, stall, lift-off error): 0 (model specification §8;
/// such a step is terminal and V of the terminal state is 0).
pub const FAILURE_REWARD: f64 = 0.0;

/// The paper's eq. (8): r(θ_n, θ_{n+1}) = θ_{n+1} · exp(−(θ_{n+1} − θ_n)²), angles in rad.
///
/// ```
/// # use qpdw_experiments::reward_landscape::reward;
/// assert_eq!(reward(0.5, 0.5), 0.5); // a perfectly periodic step earns its stride
/// assert!(reward(0.5, 0.0) == 0.0 && reward(0.5, -0.1) < 0.0);
/// ```
pub fn reward(theta_n: f64, theta_next: f64) -> f64 {
    // One definition of eq. 8: the environment's (κ = 1 there is exact: 1·d² = d²).
    qpdw_control::reward(theta_n, theta_next)
}

/// The reward of one step: [`reward`] if the step ended in a heel strike at `theta_next`,
/// [`FAILURE_REWARD`] if it ended in a failure (`None`).
pub fn step_reward(theta_n: f64, theta_next: Option<f64>) -> f64 {
    theta_next.map_or(FAILURE_REWARD, |t| reward(theta_n, t))
}

/// The θ_{n+1} that maximises [`reward`] for a fixed θ_n: (θ_n + √(θ_n² + 2)) / 2 (the ridge
/// of Fig. 3; see the module docs for the derivation).
pub fn best_next_theta(theta_n: f64) -> f64 {
    0.5 * (theta_n + (theta_n * theta_n + 2.0).sqrt())
}

/// An evenly spaced axis: `n` points from `min` to `max` inclusive.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// First coordinate (rad).
    pub min: f64,
    /// Last coordinate (rad).
    pub max: f64,
    /// Number of points (≥ 2 for a proper axis; 1 gives just `min`).
    pub n: usize,
}

impl Default for Axis {
    /// \[−0.5, 1.5\] rad with 201 points (step 0.01 rad).
    fn default() -> Self {
        Axis {
            min: -0.5,
            max: 1.5,
            n: 201,
        }
    }
}

impl Axis {
    /// The coordinates. Point `k` is `min + k·(max − min)/(n − 1)`, computed from `k`
    /// directly (no accumulated rounding), and the last one is exactly `max`.
    pub fn points(&self) -> Vec<f64> {
        match self.n {
            0 => Vec::new(),
            1 => vec![self.min],
            n => {
                let h = (self.max - self.min) / (n - 1) as f64;
                (0..n)
                    .map(|k| {
                        if k == n - 1 {
                            self.max
                        } else {
                            self.min + h * k as f64
                        }
                    })
                    .collect()
            }
        }
    }
}

/// Eq. (8) sampled on a grid: x = θ_n (columns), y = θ_{n+1} (rows), values row-major:
/// `values[j * theta_n.len() + i] = reward(theta_n[i], theta_next[j])`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RewardGrid {
    /// θ_n coordinates (rad).
    pub theta_n: Vec<f64>,
    /// θ_{n+1} coordinates (rad).
    pub theta_next: Vec<f64>,
    /// Rewards, row-major (one row per θ_{n+1}).
    pub values: Vec<f64>,
}

impl RewardGrid {
    /// Evaluates [`reward`] on `theta_n` × `theta_next`.
    pub fn new(theta_n: &Axis, theta_next: &Axis) -> Self {
        let tn = theta_n.points();
        let tx = theta_next.points();
        let mut values = Vec::with_capacity(tn.len() * tx.len());
        for &b in &tx {
            for &a in &tn {
                values.push(reward(a, b));
            }
        }
        RewardGrid {
            theta_n: tn,
            theta_next: tx,
            values,
        }
    }

    /// The reward at grid point (θ_n index `i`, θ_{n+1} index `j`).
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.values[j * self.theta_n.len() + i]
    }
}

impl Default for RewardGrid {
    /// The default 201 × 201 grid on \[−0.5, 1.5\]².
    fn default() -> Self {
        RewardGrid::new(&Axis::default(), &Axis::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reward_values() {
        assert_eq!(reward(0.6, 0.6), 0.6);
        assert_eq!(reward(0.3, 0.0), 0.0);
        assert!(reward(0.3, -0.2) < 0.0);
        let expected = 0.8 * (-0.04f64).exp();
        assert!((reward(0.6, 0.8) - expected).abs() < 1e-15);
        assert_eq!(step_reward(0.5, None), FAILURE_REWARD);
        assert_eq!(step_reward(0.5, Some(0.5)), 0.5);
    }

    #[test]
    fn ridge_is_where_the_derivative_vanishes() {
        for &t in &[-0.5, -0.1, 0.0, std::f64::consts::FRAC_PI_6, 0.6, 1.0, 1.5] {
            let b = best_next_theta(t);
            // Central finite difference of ∂r/∂θ' at the ridge is ~0 ...
            let h = 1e-6;
            let d = (reward(t, b + h) - reward(t, b - h)) / (2.0 * h);
            assert!(d.abs() < 1e-8, "θ_n = {t}: dr/dθ' = {d}");
            // ... and it is a maximum: larger than nearby points and a dense scan.
            assert!(reward(t, b) > reward(t, b + 1e-3) && reward(t, b) > reward(t, b - 1e-3));
            let scan_best = (0..=4000)
                .map(|k| -2.0 + 5.0 * f64::from(k) / 4000.0)
                .map(|x| reward(t, x))
                .fold(f64::NEG_INFINITY, f64::max);
            assert!(reward(t, b) >= scan_best - 1e-12);
            // Above the identity line, as the module docs say.
            assert!(b > t);
        }
    }

    #[test]
    fn default_grid_shape_and_layout() {
        let g = RewardGrid::default();
        assert_eq!(
            (g.theta_n.len(), g.theta_next.len(), g.values.len()),
            (201, 201, 201 * 201)
        );
        assert_eq!(g.theta_n[0], -0.5);
        assert_eq!(g.theta_n[200], 1.5);
        assert!((g.theta_n[100] - 0.5).abs() < 1e-15);
        // Row-major: row j is θ_{n+1} = theta_next[j].
        assert_eq!(g.at(10, 150), reward(g.theta_n[10], g.theta_next[150]));
        assert_eq!(g.values[150 * 201 + 10], g.at(10, 150));
        assert_eq!(
            Axis {
                min: 0.0,
                max: 1.0,
                n: 1
            }
            .points(),
            vec![0.0]
        );
        assert!(
            Axis {
                min: 0.0,
                max: 1.0,
                n: 0
            }
            .points()
            .is_empty()
        );
    }
}
