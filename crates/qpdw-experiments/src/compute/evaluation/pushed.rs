//! The pushed walk of a judgement, walked only as far as its result needs (issue 33).
//!
//! The evaluation's score needs the pushed walk to its cap (the steps it survives are
//! scored), but two searches read only the pushes' recoveries: the energy descent
//! ([`super::descent`]) reads the mean recovery cost, and the constrained optimum
//! ([`crate::compute::energy_front`]) only whether every push recovers and, if so, the
//! mean recovery. A recovery of the last push is final once the window that proves it
//! (a full period on the orbit) has been walked, and a push is final as unrecovered
//! once the next push comes; [`walk_pushed`] stops there, and every recovery it reports
//! is bit for bit the one of the walk to the cap ([`walks::recovery_steps`] finds the
//! first step of a window from which a full period follows the orbit; every earlier
//! step's test looks only at steps already walked).

use qpdw_control::{ControlVector, DisturbanceSchedule, StepPoint, WalkingEpisode};

use crate::ExperimentError;
use crate::compute::walks;

/// When a pushed walk may stop before its cap.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PushedStop {
    /// Once the last push's recovery is final: every push's recovery is then that of the
    /// walk to the cap (the walk's length is not).
    LastRecovered,
    /// Also at the first push found unrecovered: whether every push recovers is then
    /// that of the walk to the cap, and so is every recovery when all recover.
    FirstUnrecovered,
}

/// A pushed walk stopped where its recoveries are final.
#[derive(Clone, Debug, PartialEq)]
pub struct PushedWalk {
    /// Step 0 and every heel strike walked (from the branch's start).
    pub steps: Vec<StepPoint>,
    /// Walker steps simulated after the branch point (heel strikes, and a step that
    /// failed).
    pub simulated_steps: u64,
}

impl PushedWalk {
    /// The recovery of each push (as [`walks::recovery_steps`] of the walk to the cap
    /// gives it; with [`PushedStop::FirstUnrecovered`], only up to the first push that
    /// does not recover).
    pub fn recoveries(&self, pushes: &[usize], orbit: &[f64]) -> Vec<Option<usize>> {
        pushes
            .iter()
            .enumerate()
            .map(|(i, &k)| {
                let next = pushes.get(i + 1).copied().unwrap_or(usize::MAX);
                walks::recovery_steps(&self.steps, k, next, orbit)
            })
            .collect()
    }
}

/// Walks `branch` (an episode at or before the first push, undisturbed so far) with the
/// pushes during `pushes` (increasing steps) to `cap` heel strikes, a failure, or the
/// first step at which `stop` makes the recoveries against `orbit` final.
pub fn walk_pushed(
    branch: WalkingEpisode,
    tau: ControlVector,
    pushes: &[usize],
    cap: usize,
    orbit: &[f64],
    stop: PushedStop,
) -> Result<PushedWalk, ExperimentError> {
    let mut episode =
        branch.with_disturbances(DisturbanceSchedule::on_steps(pushes.iter().copied()))?;
    let mut simulated = 0u64;
    while !episode.has_failed() && episode.points().len() <= cap {
        episode.step(tau)?;
        simulated += 1;
        if !episode.has_failed() && settled(episode.points(), pushes, orbit, stop) {
            break;
        }
    }
    Ok(PushedWalk {
        steps: episode.points().to_vec(),
        simulated_steps: simulated,
    })
}

/// Whether the recoveries of the walk so far (`steps`, ending at a heel strike) are
/// those of any longer walk, for `stop`.
fn settled(steps: &[StepPoint], pushes: &[usize], orbit: &[f64], stop: PushedStop) -> bool {
    let Some((&last, earlier)) = pushes.split_last() else {
        return true;
    };
    let n = steps.last().map_or(0, |p| p.n);
    if stop == PushedStop::FirstUnrecovered {
        // A push's window ends at the next push: at that heel strike its recovery is final.
        if let Some(i) = pushes[1..].iter().position(|&next| next == n) {
            let k = earlier[i];
            if walks::recovery_steps(steps, k, n, orbit).is_none() {
                return true;
            }
        }
    }
    // The last push: final once the period that proves it lies in the walk (before it
    // every test of the search saw full periods too, so the first success is the same).
    if n <= last {
        return false;
    }
    walks::recovery_steps(steps, last, usize::MAX, orbit)
        .is_some_and(|m| last + m + orbit.len() - 1 <= n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compute::learning::knee_free;
    use biped_dynamics::ModelParams;
    use qpdw_control::WalkerEnvConfig;

    const PUSHES: [usize; 4] = [10, 20, 30, 40];

    fn cv(tau: [f64; 4]) -> ControlVector {
        ControlVector::from_array(tau).unwrap()
    }

    /// On walkers that recover from every push, some pushes and none (and falls), the
    /// stopped walk's recoveries are the full walk's: every one for `LastRecovered`, and
    /// whether all recover (then every one) for `FirstUnrecovered`; the full walk's steps
    /// begin with the stopped walk's.
    #[test]
    fn stopped_walks_give_the_full_walks_recoveries() {
        let model = knee_free(&ModelParams::default()).unwrap();
        let env = WalkerEnvConfig {
            omega0: 65f64.to_radians(),
            ..WalkerEnvConfig::default()
        };
        let mut stopped_early = 0;
        for tau in crate::compute::stability::PROBE_TAUS {
            let mut steady = WalkingEpisode::new(model.clone(), env.theta0, env.omega0).unwrap();
            steady.walk(cv(tau), PUSHES[0]).unwrap();
            let branch = steady.clone();
            let walk = steady.walk(cv(tau), 50).unwrap();
            let attractor = walks::attractor_of(&walk.steps).unwrap();
            let orbit = attractor.orbit_theta();
            let full = qpdw_control::walk(
                model.clone(),
                env.theta0,
                env.omega0,
                cv(tau),
                50,
                DisturbanceSchedule::on_steps(PUSHES),
            )
            .unwrap();
            let whole = PushedWalk {
                steps: full.steps.clone(),
                simulated_steps: 0,
            };
            let expected = whole.recoveries(&PUSHES, &orbit);
            for stop in [PushedStop::LastRecovered, PushedStop::FirstUnrecovered] {
                let w = walk_pushed(branch.clone(), cv(tau), &PUSHES, 50, &orbit, stop).unwrap();
                assert_eq!(w.steps, full.steps[..w.steps.len()], "{tau:?} {stop:?}");
                stopped_early += usize::from(w.steps.len() < full.steps.len());
                let got = w.recoveries(&PUSHES, &orbit);
                match stop {
                    PushedStop::LastRecovered => assert_eq!(got, expected, "{tau:?}"),
                    PushedStop::FirstUnrecovered => {
                        let all =
                            |r: &[Option<usize>]| r.iter().copied().collect::<Option<Vec<_>>>();
                        assert_eq!(all(&got), all(&expected), "{tau:?}");
                    }
                }
            }
        }
        assert!(
            stopped_early > 0,
            "no walk stopped early: the test shows nothing"
        );
    }

    /// The stop rule: a last push recovered within a full period stops the walk, a
    /// recovery found only in the walk's last steps (less than a period) does not; an
    /// unrecovered push stops only `FirstUnrecovered`, at the next push.
    #[test]
    fn the_stop_rule_waits_for_a_full_period() {
        let orbit = [0.3, 0.5];
        let point = |n: usize, theta: f64| StepPoint {
            n,
            t: n as f64,
            theta,
            omega: 1.0,
            x_hip: 0.0,
            stumble: false,
        };
        // On the orbit from step 1 (phase 0.3, 0.5, 0.3, ...): pushed at 2, back at 4.
        let walk: Vec<StepPoint> = (0..=6)
            .map(|n| match n {
                3 => point(n, 0.9),
                _ => point(n, orbit[(n + 1) % 2]),
            })
            .collect();
        let pushes = [2];
        // Step 4 alone is less than a period: not final; steps 4 and 5 are.
        assert!(!settled(
            &walk[..5],
            &pushes,
            &orbit,
            PushedStop::LastRecovered
        ));
        assert!(settled(
            &walk[..6],
            &pushes,
            &orbit,
            PushedStop::LastRecovered
        ));
        // Never on the orbit, pushed at 1 and 3: the first push's window (steps 2 and 3)
        // is complete at step 3, unrecovered.
        let off: Vec<StepPoint> = (0..=3).map(|n| point(n, 0.9)).collect();
        assert!(settled(&off, &[1, 3], &orbit, PushedStop::FirstUnrecovered));
        assert!(!settled(&off, &[1, 3], &orbit, PushedStop::LastRecovered));
    }
}
