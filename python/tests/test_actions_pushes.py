"""Gymnasium's action conventions (clipping into the box, or strict) and the model's
pushes in the environment, against the CLI's `qpdw simulate --disturb-steps` walk."""

import numpy as np
import pytest

import qpdw
from conftest import WALK
from test_cli import TOL, cli_simulate

HIGH = np.asarray(qpdw.TAU_HIGH)


@pytest.mark.parametrize(
    "action",
    [(9.0, 0.1262, 0.9002, 0.1583), (2.1681, 1.7, -0.3, 0.1583), (-1.0, -1.0, 7.0, 5.5)],
)
def test_out_of_box_actions_are_clipped_and_flagged(action):
    env, twin = qpdw.KneeWalkerEnv(), qpdw.KneeWalkerEnv()
    env.reset()
    twin.reset()
    obs, reward, terminated, truncated, info = env.step(action)
    ref = twin.step(np.clip(action, 0.0, HIGH))
    assert info["action_clipped"] is True and ref[4]["action_clipped"] is False
    np.testing.assert_array_equal(obs, ref[0])
    assert (reward, terminated, truncated) == ref[1:4]
    assert {k: v for k, v in info.items() if k != "action_clipped"} == {
        k: v for k, v in ref[4].items() if k != "action_clipped"
    }


def test_actions_on_the_boundary_are_not_clipped():
    env = qpdw.KneeWalkerEnv()
    _, info = env.reset()
    assert info["action_clipped"] is False
    assert env.step((0.0, 1.0, 0.0, 5.0))[4]["action_clipped"] is False


@pytest.mark.parametrize("pushes", [[3, 7], [0, 1, 2]])
def test_pushes_walk_as_the_cli_disturb_steps(qpdw_cli, pushes):
    max_steps = 12
    ref = cli_simulate(
        qpdw_cli, qpdw.THETA0, qpdw.OMEGA0, WALK, max_steps, ["--disturb-steps", ",".join(map(str, pushes))]
    )
    undisturbed = cli_simulate(qpdw_cli, qpdw.THETA0, qpdw.OMEGA0, WALK, max_steps)
    assert ref["steps"] != undisturbed["steps"], "the pushes must change the walk"
    env = qpdw.KneeWalkerEnv(max_steps=max_steps)
    obs, info = env.reset(options={"disturb_steps": pushes})
    assert info["pushed"] is False
    for n, s in enumerate(ref["steps"][1:]):
        obs, _, terminated, _, info = env.step(WALK)
        assert info["pushed"] is (n in pushes), n
        assert not terminated
        assert obs[0] == pytest.approx(s["theta"], abs=TOL)
        assert obs[1] == pytest.approx(s["omega"], abs=TOL)
        assert info["t"] == pytest.approx(s["t"], abs=TOL)
    if ref["outcome"] != "max_steps":
        _, _, terminated, _, info = env.step(WALK)
        assert terminated and info["outcome"] == ref["outcome"]
    # The pushes were for that episode only.
    env.reset()
    assert not any(env.step(WALK)[4]["pushed"] for _ in range(4))


def pushed_steps(env, seed=None):
    env.reset(seed=seed)
    pushed = []
    for n in range(env.max_steps):
        _, _, terminated, truncated, info = env.step(WALK)
        if info["pushed"]:
            pushed.append(n)
        if terminated or truncated:
            break
    return pushed


def test_random_pushes_are_seeded_and_have_their_probability():
    env = qpdw.KneeWalkerEnv(push_probability=0.5, max_steps=6)
    runs = [pushed_steps(env, seed=s) for s in range(40)]
    assert runs == [pushed_steps(env, seed=s) for s in range(40)]
    assert len({tuple(r) for r in runs}) > 5
    # Steps of episodes that lasted: about half of them pushed.
    total = sum(len(r) for r in runs)
    assert 0.25 < total / (40 * 6) < 0.75
    always = qpdw.KneeWalkerEnv(push_probability=1.0, max_steps=4)
    never = qpdw.KneeWalkerEnv(push_probability=0.0, max_steps=4)
    every = pushed_steps(always, seed=0)
    assert every and every == list(range(len(every)))
    assert pushed_steps(never, seed=0) == []


def test_a_random_push_equals_the_same_explicit_push():
    env = qpdw.KneeWalkerEnv(push_probability=0.5, max_steps=8)
    env.reset(seed=3)
    random_run = []
    while not random_run or not (random_run[-1][2] or random_run[-1][3]):
        random_run.append(env.step(WALK))
    pushed = [n for n, r in enumerate(random_run) if r[4]["pushed"]]
    assert pushed, "seed 3 must push some step"
    explicit = qpdw.KneeWalkerEnv(max_steps=8)
    explicit.reset(options={"disturb_steps": pushed})
    for r in random_run:
        e = explicit.step(WALK)
        np.testing.assert_array_equal(r[0], e[0])
        assert r[4]["pushed"] == e[4]["pushed"]
