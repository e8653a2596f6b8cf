"""Energy-efficient walking from Python (issue 30): the `efficient` preset and its
options through `qpdw.train` / `qpdw.sweep`, level ground through `params`."""

import json

import pytest

import qpdw

from test_train import EPISODES, cli_train


def test_efficient_on_level_ground_equals_the_cli(qpdw_cli, tmp_path):
    level = tmp_path / "level.json"
    level.write_text(json.dumps({"slope": 0.0}))
    ref = cli_train(qpdw_cli, tmp_path, "efficient", 0, 2, EPISODES, ["--params", str(level)])
    got = qpdw.train("efficient", seeds=[0, 1], episodes=EPISODES, params={"slope": 0.0})
    assert got == ref
    card = qpdw.train("stable", seeds=[0], episodes=1)["seeds"][0]
    for row in got["seeds"]:
        # Level ground starts where the card slope's stage 1 starts (docs/model.md §8).
        assert (row["theta0"], row["omega0"]) == (card["theta0"], card["omega0"])
        assert set(row) >= {"c_mt", "speed"}


def test_energy_options_are_learner_options():
    base = qpdw.train("efficient", seeds=[0], episodes=EPISODES)
    cheap = qpdw.train("efficient", seeds=[0], episodes=EPISODES, energy_cost=2.0)
    # The energy weight of the reward changes what the actor-critic learns.
    assert cheap["seeds"][0]["final_tau"] != base["seeds"][0]["final_tau"]
    rows = qpdw.sweep(["efficient"], seeds=[0], episodes=EPISODES, energy_cost=2.0)
    assert rows[0]["final_tau"] == cheap["seeds"][0]["final_tau"]


@pytest.mark.parametrize(
    ("options", "field"),
    [
        ({"energy_cost": -1.0}, "energy_cost"),
        ({"evaluation.energy.scale": 0.0}, "evaluation.energy.scale"),
        ({"evaluation.energy.weight": 0.9}, "weights sum"),
    ],
)
def test_bad_energy_options_name_the_field(options, field):
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        qpdw.train("efficient", seeds=[0], episodes=EPISODES, **options)
