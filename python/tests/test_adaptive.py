"""The adaptive learner from Python (issue 31, item 3): the `adaptive` preset is
`stable` with re-opening and the stability descent, both learner options."""

import pytest

import qpdw


def test_adaptive_is_stable_with_reopening_and_the_stability_descent():
    options = {"trust_region.reopen": True, "evaluation.stability_descent": 25}
    assert qpdw.learner_spec("stable", **options) == qpdw.learner_spec("adaptive")
    assert "adaptive" in qpdw.PRESETS
    # The descent changes what a short run simulates (its steps are evaluation steps).
    base = qpdw.train("stable", seeds=[0], episodes=200)["seeds"][0]
    searched = qpdw.train("stable", seeds=[0], episodes=200, **{"evaluation.stability_descent": 5})["seeds"][0]
    assert searched["simulated_steps"]["evaluation"] > base["simulated_steps"]["evaluation"]


def test_a_descent_past_the_limit_is_named():
    with pytest.raises(ValueError, match="`evaluation.stability_descent`"):
        qpdw.learner_spec("stable", **{"evaluation.stability_descent": 10**9})
