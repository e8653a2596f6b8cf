"""The adaptive learner from Python (issue 31, item 3): the `adaptive` preset is
`stable` with re-opening, the stability descent, the stable-gait credit and a narrower
hip search, all learner options."""

import pytest

import qpdw


def test_adaptive_is_stable_with_reopening_the_stability_descent_and_the_credit():
    search = [0.1, 0.004, 0.2, 0.2]
    stable = qpdw.learner_spec("stable")["evaluation"]
    recovery = 0.6 * stable["recovery_weight"]
    options = {
        "trust_region.reopen": True,
        "evaluation.stability_descent": 25,
        "evaluation.pushed_weight": 0.6 * stable["pushed_weight"],
        "evaluation.recovery_weight": recovery,
        "evaluation.radius_weight": 0.6 * stable["radius_weight"],
        "evaluation.stable_weight": 0.4,
        # The lowest score of a stable gait: the cap, the credit, recovery in 2.5 steps.
        "trust_region.anneal_from": 50.0 + 0.4 + recovery * (10.0 - 2.5) / (10.0 - 1.0),
        # The search near a walking best: `stable`'s with 0.1 on the hip amplitude.
        "trust_region.radius": search,
        "trust_region.sigma": search,
    }
    assert qpdw.learner_spec("stable", **options) == qpdw.learner_spec("adaptive")
    assert "adaptive" in qpdw.PRESETS
    # The descent changes what a short run simulates (its steps are evaluation steps).
    base = qpdw.train("stable", seeds=[0], episodes=200)["seeds"][0]
    searched = qpdw.train("stable", seeds=[0], episodes=200, **{"evaluation.stability_descent": 5})["seeds"][0]
    assert searched["simulated_steps"]["evaluation"] > base["simulated_steps"]["evaluation"]


def test_a_descent_past_the_limit_is_named():
    with pytest.raises(ValueError, match="`evaluation.stability_descent`"):
        qpdw.learner_spec("stable", **{"evaluation.stability_descent": 10**9})


def test_a_credit_that_outweighs_a_step_is_named():
    with pytest.raises(ValueError, match="evaluation"):
        qpdw.learner_spec("stable", **{"evaluation.stable_weight": 0.5})
