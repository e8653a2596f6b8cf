//! What the learning environment may draw at random when an episode starts (both off
//! by default): uniform noise on the start (θ, ω) ([`InitNoise`]) and the paper's hip
//! push on random steps ([`Randomization::push_probability`]).
//!
//! Everything is drawn from the generator the reset is given, in one fixed order: the
//! start's two uniforms (θ's, then ω's) when the noise is on, then one uniform per step
//! 0 … max_steps − 1 when pushes are on. Nothing is drawn when an option is off, so the
//! default environment is deterministic and leaves its generator untouched. The
//! uniforms are [`unit_uniform`]'s, NumPy's `Generator.random` doubles, so the Python
//! environments (which draw from a NumPy generator) keep the draws they always had.

use std::collections::BTreeSet;

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::error::ControlError;

/// A uniform draw from [0, 1): the top 53 bits of one `u64` times 2⁻⁵³. NumPy's
/// `Generator.random` makes its doubles the same way from a 64-bit bit generator such
/// as its default PCG64.
pub fn unit_uniform<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Half-widths of the uniform noise added to an episode's start: θ + dθ·u, ω + dω·u′
/// with u, u′ uniform on [−1, 1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InitNoise {
    /// dθ \[rad\]: finite, ≥ 0.
    pub theta: f64,
    /// dω \[rad/s\]: finite, ≥ 0.
    pub omega: f64,
}

impl InitNoise {
    /// No noise.
    pub const NONE: InitNoise = InitNoise {
        theta: 0.0,
        omega: 0.0,
    };

    /// Whether the noise is off (both half-widths 0): then nothing is drawn.
    pub fn is_off(&self) -> bool {
        !(self.theta > 0.0 || self.omega > 0.0)
    }

    /// Checks the half-widths, naming a bad one (`init_noise.theta`, `init_noise.omega`).
    pub fn validate(&self) -> Result<(), ControlError> {
        for (field, value) in [
            ("init_noise.theta", self.theta),
            ("init_noise.omega", self.omega),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ControlError::InvalidConfig {
                    field,
                    value,
                    reason: "must be finite and ≥ 0",
                });
            }
        }
        Ok(())
    }

    /// (θ, ω) plus the noise, two uniforms drawn from `rng` (θ's first); (θ, ω) as they
    /// are, and nothing drawn, when the noise is off.
    pub fn draw<R: Rng + ?Sized>(&self, rng: &mut R, theta: f64, omega: f64) -> (f64, f64) {
        if self.is_off() {
            return (theta, omega);
        }
        let u_theta = -1.0 + 2.0 * unit_uniform(rng);
        let u_omega = -1.0 + 2.0 * unit_uniform(rng);
        (theta + self.theta * u_theta, omega + self.omega * u_omega)
    }
}

/// What an episode's reset draws: the start's noise and the random pushes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Randomization {
    /// Noise on the start (off by default).
    pub init_noise: InitNoise,
    /// Probability that a step receives the paper's hip push ([`crate::HipPush`]), each
    /// step independently: in \[0, 1\], 0 (no random push) by default.
    pub push_probability: f64,
}

/// The random part of one episode's start.
#[derive(Clone, Debug, PartialEq)]
pub struct RandomStart {
    /// θ with its noise \[rad\].
    pub theta: f64,
    /// ω with its noise \[rad/s\].
    pub omega: f64,
    /// The randomly pushed steps (step n starts at heel strike n; 0 is the first).
    pub pushes: BTreeSet<usize>,
}

impl Randomization {
    /// Neither noise nor pushes.
    pub const OFF: Randomization = Randomization {
        init_noise: InitNoise::NONE,
        push_probability: 0.0,
    };

    /// Checks the noise and the probability, naming a bad field.
    pub fn validate(&self) -> Result<(), ControlError> {
        self.init_noise.validate()?;
        let p = self.push_probability;
        if !(0.0..=1.0).contains(&p) {
            return Err(ControlError::InvalidConfig {
                field: "push_probability",
                value: p,
                reason: "must be in [0, 1]",
            });
        }
        Ok(())
    }

    /// Whether nothing is drawn (no noise, no random push).
    pub fn is_off(&self) -> bool {
        self.init_noise.is_off() && self.push_probability <= 0.0
    }

    /// The pushed steps among 0 … `max_steps` − 1, each with probability
    /// `push_probability`: `max_steps` uniforms drawn from `rng` (step 0's first), none
    /// when the probability is 0.
    pub fn draw_pushes<R: Rng + ?Sized>(&self, rng: &mut R, max_steps: usize) -> BTreeSet<usize> {
        if self.push_probability <= 0.0 {
            return BTreeSet::new();
        }
        (0..max_steps)
            .filter(|_| unit_uniform(rng) < self.push_probability)
            .collect()
    }

    /// An episode's start (θ, ω) with its noise, then its random pushes among the
    /// first `max_steps` steps, in that order from `rng`.
    pub fn draw<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        theta: f64,
        omega: f64,
        max_steps: usize,
    ) -> RandomStart {
        let (theta, omega) = self.init_noise.draw(rng, theta, omega);
        let pushes = self.draw_pushes(rng, max_steps);
        RandomStart {
            theta,
            omega,
            pushes,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::SeedableRng;
    use rand::rngs::Xoshiro256PlusPlus;

    fn rng(seed: u64) -> Xoshiro256PlusPlus {
        Xoshiro256PlusPlus::seed_from_u64(seed)
    }

    #[test]
    fn uniforms_are_numpys_doubles() {
        /// A generator that returns fixed words.
        struct Words(std::vec::IntoIter<u64>);
        impl rand::TryRng for Words {
            type Error = std::convert::Infallible;
            fn try_next_u32(&mut self) -> Result<u32, Self::Error> {
                unreachable!("only 64-bit words are drawn")
            }
            fn try_next_u64(&mut self) -> Result<u64, Self::Error> {
                Ok(self.0.next().expect("enough words"))
            }
            fn try_fill_bytes(&mut self, _: &mut [u8]) -> Result<(), Self::Error> {
                unreachable!("only 64-bit words are drawn")
            }
        }
        let mut w = Words(vec![0, u64::MAX, 1 << 63, 0x0000_0000_0000_07ff].into_iter());
        // (x >> 11) · 2⁻⁵³, as NumPy's `next_double` for PCG64.
        assert_eq!(unit_uniform(&mut w), 0.0);
        assert_eq!(unit_uniform(&mut w), 1.0 - f64::EPSILON / 2.0);
        assert_eq!(unit_uniform(&mut w), 0.5);
        assert_eq!(unit_uniform(&mut w), 0.0, "the low 11 bits are dropped");
    }

    #[test]
    fn nothing_is_drawn_when_off() {
        let mut a = rng(3);
        let r = Randomization::OFF.draw(&mut a, 0.5, 1.0, 20);
        assert_eq!((r.theta, r.omega), (0.5, 1.0));
        assert!(r.pushes.is_empty());
        assert_eq!(a, rng(3), "the generator was not advanced");
    }

    #[test]
    fn bad_settings_name_the_field() {
        for (r, field) in [
            (
                Randomization {
                    push_probability: 1.5,
                    ..Randomization::OFF
                },
                "push_probability",
            ),
            (
                Randomization {
                    push_probability: f64::NAN,
                    ..Randomization::OFF
                },
                "push_probability",
            ),
            (
                Randomization {
                    init_noise: InitNoise {
                        theta: -0.1,
                        omega: 0.0,
                    },
                    ..Randomization::OFF
                },
                "init_noise.theta",
            ),
            (
                Randomization {
                    init_noise: InitNoise {
                        theta: 0.0,
                        omega: f64::INFINITY,
                    },
                    ..Randomization::OFF
                },
                "init_noise.omega",
            ),
        ] {
            let e = r.validate().unwrap_err();
            assert!(
                matches!(e, ControlError::InvalidConfig { field: f, .. } if f == field),
                "{e}"
            );
            assert!(e.to_string().contains(field), "{e}");
        }
    }

    #[test]
    fn probability_one_pushes_every_step() {
        let r = Randomization {
            push_probability: 1.0,
            ..Randomization::OFF
        };
        let pushes = r.draw_pushes(&mut rng(0), 7);
        assert_eq!(pushes, (0..7).collect());
    }

    proptest! {
        /// The noisy start lies within the stated half-widths of the nominal one.
        #[test]
        fn the_noisy_start_stays_within_its_half_widths(
            seed in any::<u64>(),
            theta in -3.0f64..3.0,
            omega in -100.0f64..100.0,
            d_theta in 0.0f64..3.0,
            d_omega in 0.0f64..100.0,
        ) {
            let noise = InitNoise { theta: d_theta, omega: d_omega };
            let (t, w) = noise.draw(&mut rng(seed), theta, omega);
            // One rounding of θ + dθ·u (|u| ≤ 1): at most half an ulp of the result.
            let slack = |x: f64| 2.0 * f64::EPSILON * x.abs();
            prop_assert!((t - theta).abs() <= d_theta + slack(t), "{t} vs {theta} ± {d_theta}");
            prop_assert!((w - omega).abs() <= d_omega + slack(w), "{w} vs {omega} ± {d_omega}");
        }

        /// The same seed gives the same start and the same pushes; the pushes lie
        /// within the step cap.
        #[test]
        fn the_same_seed_gives_the_same_draws(
            seed in any::<u64>(),
            p in 0.0f64..=1.0,
            d in 0.0f64..0.5,
            max_steps in 0usize..60,
        ) {
            let r = Randomization {
                init_noise: InitNoise { theta: d, omega: 2.0 * d },
                push_probability: p,
            };
            let a = r.draw(&mut rng(seed), 0.5, 1.0, max_steps);
            let b = r.draw(&mut rng(seed), 0.5, 1.0, max_steps);
            prop_assert_eq!(&a, &b);
            prop_assert!(a.pushes.iter().all(|&n| n < max_steps));
        }

        /// The draws come in one order: noise, then one uniform per step, so the noise
        /// does not depend on the push probability.
        #[test]
        fn the_start_does_not_depend_on_the_pushes(seed in any::<u64>(), p in 0.0f64..=1.0) {
            let noise = InitNoise { theta: 0.1, omega: 0.2 };
            let with = Randomization { init_noise: noise, push_probability: p };
            let without = Randomization { init_noise: noise, push_probability: 0.0 };
            let a = with.draw(&mut rng(seed), 0.5, 1.0, 20);
            let b = without.draw(&mut rng(seed), 0.5, 1.0, 20);
            prop_assert_eq!((a.theta, a.omega), (b.theta, b.omega));
        }
    }
}
