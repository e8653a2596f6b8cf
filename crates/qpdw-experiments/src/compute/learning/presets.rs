//! The learner variants as data: a table of named [`LearnerSpec`] values ([`PRESETS`]).
//! [`Preset`] is only the key; its name, description and spec come from the table, so
//! adding a preset is one variant and one table entry. Each entry's spec is built from an
//! earlier one with the fields it changes, so the lineage paper → … → stable reads as a
//! list of changes.

use pg_rl::{
    ActorCriticConfig, Bounds, RestartPoint, Score, SelectionConfig, SigmaSchedule, TrustRegion,
};
use serde::{Deserialize, Serialize};

use crate::compute::evaluation::{EVALUATION_CAP, EvaluationConfig};

/// The learner variants compared by the learning experiment (keys of [`PRESETS`]). The
/// default is [`Preset::Adaptive`] (`qpdw train`'s, and the report's learned gait).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Preset {
    /// The paper's learner exactly (card §8).
    Paper,
    /// The paper's learner with the exact score of the redrawn (truncated) Gaussian.
    Truncated,
    /// Natural-gradient scaling (update × Σ, units-independent).
    Natural,
    /// Natural gradient + truncated score + a bounded hip pulse.
    NaturalBounded,
    /// Natural-bounded with adaptive exploration.
    Recommended,
    /// The default of issue 10: evaluations select the returned controller, the
    /// policy itself does not converge.
    Selecting,
    /// The default of issue 20: evaluations steer the policy, which settles on a
    /// stable gait (and stays there when the walker changes).
    Stable,
    /// Issue 30: stable whose evaluations also score the actuator work per metre, so
    /// that it settles on a cheap stable gait (the paper's future work).
    Efficient,
    /// The default (issue 31): stable that notices a changed walker (its evaluations
    /// re-measure the best) and searches for a stable gait of the new one (a model-based
    /// stability descent).
    #[default]
    Adaptive,
}

/// One named learner variant: the row of [`PRESETS`] for a [`Preset`].
#[derive(Clone, Copy, Debug)]
pub struct PresetEntry {
    /// The key.
    pub preset: Preset,
    /// Name on the command line and in reports (kebab-case, as the key serializes).
    pub name: &'static str,
    /// One line for reports.
    pub description: &'static str,
    /// The spec (a function only because `LearnerSpec` is not `const`-constructible).
    pub spec: fn() -> LearnerSpec,
}

/// Every preset, in report order.
pub const PRESETS: [PresetEntry; 9] = [
    PresetEntry {
        preset: Preset::Paper,
        name: "paper",
        description: "paper-faithful: untruncated score, α_p = 0.01, constant σ",
        spec: paper,
    },
    PresetEntry {
        preset: Preset::Truncated,
        name: "truncated",
        description: "paper + exact score of the redrawn Gaussian",
        spec: truncated,
    },
    PresetEntry {
        preset: Preset::Natural,
        name: "natural",
        description: "natural gradient (update × Σ), α_p = 0.1",
        spec: natural,
    },
    PresetEntry {
        preset: Preset::NaturalBounded,
        name: "natural-bounded",
        description: "natural + truncated score + τ̄_HipDur ≤ 0.3 s",
        spec: natural_bounded,
    },
    PresetEntry {
        preset: Preset::Recommended,
        name: "recommended",
        description: "natural-bounded, α_p = 0.15, adaptive σ (episode-length driven), knee rates × 0.3",
        spec: recommended,
    },
    PresetEntry {
        preset: Preset::Selecting,
        name: "selecting",
        description: "recommended with α_p = 0.3, hip rates × 3, knee rates × 1 + evaluation every 10 \
                      episodes keeping the best τ̄ (steps, then recovery from 4 pushes, spectral \
                      radius, survival); the policy itself is left alone (the default of issue 10)",
        spec: selecting,
    },
    PresetEntry {
        preset: Preset::Stable,
        name: "stable",
        description: "selecting whose evaluations steer τ̄: once the best evaluated τ̄ walks, τ̄ \
                      searches within a box around it (pulled back after an evaluation that \
                      does not improve, σ and α_p settled); once the best is a stable gait \
                      (periodic, recovering in about 2.5 steps), α_p anneals and evaluations \
                      fall from every 10 to every 25 episodes (the default of issue 20)",
        spec: stable,
    },
    PresetEntry {
        preset: Preset::Efficient,
        name: "efficient",
        description: "stable whose evaluations also credit a stable gait (every push recovered, \
                      mean recovery ≤ 2.5 steps) at ≥ 0.38 m/s for a small actuator cost of \
                      transport (weight 0.45, linear in c_act from 0.1 down to 0), with a \
                      model-based energy descent (Nelder–Mead, 25 iterations) from a new \
                      walking best not yet so credited; knee rates × 0.1, τ̄_HipAmp ≤ 3 N·m, \
                      search box and σ (0.2, 0.004, 0.05, 0.05), annealing from score 50.6",
        spec: efficient,
    },
    PresetEntry {
        preset: Preset::Adaptive,
        name: "adaptive",
        description: "stable whose evaluations notice a changed walker: an evaluation below \
                      what the best claims has the best re-measured on the current walker (a \
                      best that no longer walks releases the learner, one that is no longer \
                      a stable gait stops the annealing), and a model-based stability descent \
                      (Nelder–Mead on the evaluation score, 25 iterations) runs from the \
                      re-measured best and from each new walking best that is not a stable gait; \
                      search box and σ (0.1, 0.004, 0.2, 0.2) (the default)",
        spec: adaptive,
    },
];

impl Preset {
    /// Every preset, in report order.
    pub const ALL: [Preset; 9] = [
        Preset::Paper,
        Preset::Truncated,
        Preset::Natural,
        Preset::NaturalBounded,
        Preset::Recommended,
        Preset::Selecting,
        Preset::Stable,
        Preset::Efficient,
        Preset::Adaptive,
    ];

    /// The preset's row of [`PRESETS`].
    pub fn entry(self) -> &'static PresetEntry {
        PRESETS
            .iter()
            .find(|e| e.preset == self)
            .expect("every preset has a row in PRESETS")
    }

    /// The preset's kebab-case name (as on the command line).
    pub fn name(self) -> &'static str {
        self.entry().name
    }

    /// Parses a preset name.
    pub fn from_name(name: &str) -> Option<Preset> {
        PRESETS.iter().find(|e| e.name == name).map(|e| e.preset)
    }

    /// One-line description for reports.
    pub fn description(self) -> &'static str {
        self.entry().description
    }

    /// The learner configuration (the spec's actor-critic).
    pub fn config(self) -> ActorCriticConfig<4> {
        self.spec().learner
    }

    /// Everything that defines the preset's training: learner, reward weight, evaluation,
    /// selection and steering.
    pub fn spec(self) -> LearnerSpec {
        (self.entry().spec)()
    }
}

/// The paper's learner exactly (card §8): untruncated score, α_p = 0.01, constant σ, κ = 1,
/// no evaluations.
fn paper() -> LearnerSpec {
    LearnerSpec {
        learner: ActorCriticConfig::<4>::default(),
        regularity: 1.0,
        energy_cost: 0.0,
        selection: None,
        evaluation: EvaluationConfig::default(),
        trust_region: None,
    }
}

fn truncated() -> LearnerSpec {
    let mut s = paper();
    s.learner.policy.score = Score::Truncated;
    s
}

fn natural() -> LearnerSpec {
    let mut s = paper();
    s.learner.natural_gradient = true;
    s.learner.alpha_p = 0.1;
    s
}

/// τ̄_HipDur ≤ 0.3 s: a pulse no longer than about half a step.
fn natural_bounded() -> LearnerSpec {
    let mut s = natural();
    s.learner.policy.score = Score::Truncated;
    s.learner.policy.mean_bounds[1] = Bounds::new(0.0, 0.3);
    s
}

/// Performance-adaptive exploration: σ shrinks from the paper's value towards 0.15 σ as the
/// moving-average episode length grows from 4 towards 12 steps.
fn recommended() -> LearnerSpec {
    let mut s = natural_bounded();
    s.learner.alpha_p = 0.15;
    s.learner.lr_scale = [1.0, 1.0, 0.3, 0.3];
    let sigma = s.learner.policy.sigma;
    s.learner.sigma_schedule = SigmaSchedule::Adaptive {
        horizon: 12.0,
        onset: 4.0,
        smoothing: 0.05,
        floor: sigma.map(|x| 0.15 * x),
    };
    s
}

/// Issue 10: on the revision-4 walker τ̄ = 0 scuffs after one step, and with the
/// recommended rates 7 of 16 seeds never leave τ̄ ≈ 0 (a weak, short hip pulse) in 500
/// episodes; faster hip rates and α_p leave it. A deterministic evaluation every 10
/// episodes (20 walked 14–15 of 16 seeds, 10 walks 15–16: a walking τ̄ the learner passes
/// through is caught more often) keeps the best τ̄, scored by steps walked (cap 50), then
/// recovery from the card's four pushes, the gait's spectral radius and push survival
/// ([`EvaluationConfig::stable`]). κ = 1 and no restarts: both were measured and did not
/// help (docs/results-notes.md).
fn selecting() -> LearnerSpec {
    let mut s = recommended();
    s.learner.alpha_p = 0.3;
    s.learner.lr_scale = [3.0, 3.0, 1.0, 1.0];
    s.selection = Some(SelectionConfig {
        every: 10,
        patience: None,
        target: EVALUATION_CAP as f64,
        restart: RestartPoint::Initial,
    });
    s.evaluation = EvaluationConfig::stable();
    s
}

/// Issues 20 and 28: the evaluations steer the policy ([`TrustRegion`]; tuned on seeds
/// 0..15, docs/results-notes.md). Evaluations every 10 episodes (to catch a walking τ̄
/// the learner passes through). Once the best evaluated τ̄ walks the 50-step cap (score
/// ≥ 50) the learner *searches near it*: τ̄ is kept within the box best ± (0.2, 0.004,
/// 0.2, 0.2), pulled all the way back to the best after an evaluation that does not
/// improve on it, σ = (0.2, 0.004, 0.2, 0.2) and α_p at 0.3 ×. Only once the best is a
/// stable gait (score ≥ [`STABLE_SETTLE_SCORE`]: a periodic walk that recovers from the
/// four pushes in about 2.5 steps with ρ ≈ 0.5; a chaotic walk scores at most 50.09)
/// does α_p anneal by × 0.7 per evaluation and do evaluations thin out to every 25
/// episodes. No episode number enters the rule: what the evaluations measure settles
/// the learner.
fn stable() -> LearnerSpec {
    let mut s = selecting();
    let search = [0.2, 0.004, 0.2, 0.2];
    s.trust_region = Some(TrustRegion {
        threshold: EVALUATION_CAP as f64,
        radius: search,
        sigma: search,
        rate: 0.3,
        pull: 1.0,
        deadline: None,
        rate_decay: 0.7,
        settled_every: Some(25),
        anneal_from: Some(STABLE_SETTLE_SCORE),
        anneal_sigma: None,
        reopen: false,
    });
    s
}

/// Issue 30 (tuned on seeds 0..15, docs/results-notes.md): the stable preset whose
/// evaluations also score energy ([`EvaluationConfig::efficient`]: c_act credited to a
/// stable gait at ≥ 0.38 m/s, and a model-based energy descent from each new walking
/// best that the term does not admit yet), with the knee rates × 0.1 (the cheap stable
/// gaits are hip-driven: KneFlx and KneExt near 0), τ̄_HipAmp ≤ 3 N·m, a narrow knee
/// search box and noise (0.2, 0.004, 0.05, 0.05), and annealing (σ (0.05, 0.002, 0.05, 0.05)) from a best of
/// [`EFFICIENT_SETTLE_SCORE`].
fn efficient() -> LearnerSpec {
    let mut s = stable();
    s.evaluation = EvaluationConfig::efficient();
    s.learner.lr_scale = [3.0, 3.0, 0.1, 0.1];
    s.learner.policy.mean_bounds[0] = Bounds::new(0.0, 3.0);
    if let Some(t) = &mut s.trust_region {
        // The knees hardly move (rates × 0.1): a narrow knee box and knee noise keep
        // the stochastic policy on the gait it searches near. (0.1 on the hip amplitude
        // too: on the card's slope the policy walks in 15/16 seeds instead of 11/16,
        // but the final τ̄ is a stable gait in 8/16 instead of 10/16, and on level
        // ground in 12/16 instead of 16/16: docs/results-notes.md.)
        let search = [0.2, 0.004, 0.05, 0.05];
        t.radius = search;
        t.sigma = search;
        t.anneal_from = Some(EFFICIENT_SETTLE_SCORE);
        t.anneal_sigma = Some([0.05, 0.002, 0.05, 0.05]);
    }
    s
}

/// Issue 31 (docs/results-notes.md, "Adaptation"): the stable preset with re-opening
/// ([`TrustRegion::reopen`]: the evaluations notice a changed walker by the best scoring
/// less than it claims when measured again) and the model-based stability descent
/// ([`EvaluationConfig::stability_descent`], 25 iterations) from each new walking best
/// that is not a stable gait and from the re-measured best after a change, scored by
/// [`EvaluationConfig::adaptive`]: a stable gait earns a credit that puts it above
/// every other evaluation, and the learner anneals from the lowest score of a stable
/// gait ([`EvaluationConfig::stable_gait_floor`]), so it settles on a stable gait and
/// re-opens when its best is no longer one. What settles and what re-opens the learner
/// is what its evaluations measure: no episode number enters either rule. The search
/// near a walking best is narrower on the hip amplitude than `stable`'s
/// ([`ADAPTIVE_SEARCH`]).
fn adaptive() -> LearnerSpec {
    let mut s = stable();
    s.evaluation = EvaluationConfig::adaptive();
    if let Some(t) = &mut s.trust_region {
        t.reopen = true;
        t.anneal_from = Some(s.evaluation.stable_gait_floor());
        t.radius = ADAPTIVE_SEARCH;
        t.sigma = ADAPTIVE_SEARCH;
    }
    s
}

/// The adaptive preset's search box and noise near a walking best: `stable`'s (0.2,
/// 0.004, 0.2, 0.2) with 0.1 on τ̄_HipAmp. Why: 0.2 N·m is 30–40 % of the hip amplitude
/// of the gaits some seeds find (0.5–0.7 N·m), so their stochastic policy falls in most
/// episodes. Over 128 seeds (0..63 and 100..163, 500 episodes) the policy walks in
/// 113 instead of 94 (p ≈ 0.003), and the final τ̄ is a stable gait in 112 instead of 110
/// (docs/results-notes.md, "A narrower hip search over 128 seeds").
pub const ADAPTIVE_SEARCH: [f64; 4] = [0.1, 0.004, 0.2, 0.2];

/// The evaluation score from which the efficient preset anneals: 50 (walks the cap) +
/// the pushed-walk and recovery terms of a stable gait (mean recovery ≤ 2.5 steps) + an
/// energy credit of a gait with c_act of about 0.03.
pub const EFFICIENT_SETTLE_SCORE: f64 = 50.6;

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// The evaluation score from which the stable preset anneals: 50 (walks the cap) + the
/// pushed-walk, recovery and radius terms of a periodic gait that recovers in about 2.5
/// steps with ρ ≈ 0.5.
pub const STABLE_SETTLE_SCORE: f64 = 50.7;

/// A learner variant in full: what [`train_spec`](super::train_spec) trains (a [`Preset`]
/// names one). `C` is the learner's configuration: the actor-critic's by default, any
/// [`Checkpointable`](pg_rl::training::Checkpointable) learner's for
/// [`train_learner`](super::train_learner).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnerSpec<C = ActorCriticConfig<4>> {
    /// The learner's configuration (the presets': the actor-critic's).
    pub learner: C,
    /// Regularity weight κ of the reward ([`WalkerEnvConfig::regularity`](qpdw_control::WalkerEnvConfig::regularity)).
    pub regularity: f64,
    /// Energy weight λ of the reward ([`WalkerEnvConfig::energy_cost`](qpdw_control::WalkerEnvConfig::energy_cost);
    /// 0: eq. (8), and then not written out).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub energy_cost: f64,
    /// Periodic evaluation, best-controller selection and restarts (`None`: the learner
    /// returns its final τ̄).
    pub selection: Option<SelectionConfig>,
    /// How the selection scores a candidate τ̄ ([`score_controller`](crate::compute::evaluation::score_controller)) and whether the
    /// selected τ̄ is polished after training (only used with `selection`).
    #[serde(default)]
    pub evaluation: EvaluationConfig,
    /// Steering of τ̄ by the evaluations ([`TrustRegion`]; only used with `selection`):
    /// `None` leaves the learner alone.
    #[serde(default)]
    pub trust_region: Option<TrustRegion<4>>,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `ALL` is `PRESETS`' order, the default is the last preset (the report's learned
    /// gait is the default's, drawn after the others), and every preset has its own name.
    #[test]
    fn every_preset_is_listed_once_and_the_default_is_last() {
        let listed: Vec<Preset> = PRESETS.iter().map(|e| e.preset).collect();
        assert_eq!(Preset::ALL.to_vec(), listed);
        assert_eq!(Preset::ALL.last(), Some(&Preset::default()));
        for p in Preset::ALL {
            assert_eq!(Preset::from_name(p.name()), Some(p));
        }
    }

    /// `adaptive` is `stable` with re-opening, the stability descent and a narrower hip
    /// search, nothing else.
    #[test]
    fn adaptive_is_stable_that_reopens_and_descends() {
        let mut s = Preset::Stable.spec();
        s.evaluation = EvaluationConfig::adaptive();
        let region = s.trust_region.as_mut().unwrap();
        region.reopen = true;
        region.anneal_from = Some(s.evaluation.stable_gait_floor());
        region.radius = ADAPTIVE_SEARCH;
        region.sigma = ADAPTIVE_SEARCH;
        assert_eq!(Preset::Adaptive.spec(), s);
    }
}
