"""A controlled run agrees with the Rust CLI's `qpdw simulate --json`, per step."""

import json
import subprocess

import numpy as np
import pytest

import qpdw
from conftest import WALK

TOL = 1e-12  # both run the same library code; JSON round-trips f64 exactly


def cli_simulate(exe, theta, omega, tau, max_steps, extra=()):
    out = subprocess.run(
        [str(exe), "simulate", "--variant", "free", "--theta", repr(theta), "--omega", repr(omega),
         "--tau", ",".join(repr(x) for x in tau), "--max-steps", str(max_steps), "--json", *extra],
        check=True, capture_output=True, text=True,
    )
    return json.loads(out.stdout)


@pytest.mark.parametrize("tau", [WALK, (1.0, 0.2, 0.9, 0.5)])
def test_env_and_simulate_match_the_cli(qpdw_cli, tau):
    max_steps = 20
    ref = cli_simulate(qpdw_cli, qpdw.THETA0, qpdw.OMEGA0, tau, max_steps)
    run = qpdw.simulate(qpdw.THETA0, qpdw.OMEGA0, tau=tau, max_steps=max_steps)
    assert run["outcome"] == ref["outcome"]
    steps = ref["steps"]
    for key in ("t", "theta", "omega", "x_hip"):
        np.testing.assert_allclose(run["steps"][key], [s[key] for s in steps], rtol=0, atol=TOL)
    for key in ("distance", "w_act", "w_grav", "w_dist"):
        assert run[key] == pytest.approx(ref[key], abs=TOL)

    env = qpdw.KneeWalkerEnv(max_steps=max_steps)
    obs, _ = env.reset()
    x0 = steps[0]["x_hip"]
    assert obs[0] == pytest.approx(steps[0]["theta"], abs=TOL)
    for s in steps[1:]:
        obs, _, terminated, _, info = env.step(tau)
        assert not terminated
        assert obs[0] == pytest.approx(s["theta"], abs=TOL)
        assert obs[1] == pytest.approx(s["omega"], abs=TOL)
        assert info["t"] == pytest.approx(s["t"], abs=TOL)
        assert info["distance"] == pytest.approx(s["x_hip"] - x0, abs=TOL)
        assert info["stumble"] == s["stumble"]
    if ref["outcome"] != "max_steps":
        obs, _, terminated, _, info = env.step(tau)
        assert terminated and info["outcome"] == ref["outcome"]
        assert info["distance"] == pytest.approx(ref["distance"], abs=TOL)
    assert info["w_act"] == pytest.approx(ref["w_act"], abs=TOL)


def test_simulate_matches_the_cli_on_a_slope_with_pushes(qpdw_cli):
    ref = cli_simulate(qpdw_cli, 0.5, 1.0, WALK, 12, ["--slope", "0.035", "--disturb-steps", "3,7"])
    run = qpdw.simulate(0.5, 1.0, tau=WALK, max_steps=12, slope=0.035, disturb_steps=[3, 7])
    assert run["outcome"] == ref["outcome"]
    np.testing.assert_allclose(run["steps"]["theta"], [s["theta"] for s in ref["steps"]], rtol=0, atol=TOL)
    assert run["w_dist"] == pytest.approx(ref["w_dist"], abs=TOL)
    assert run["w_dist"] > 0.0


def test_simulate_returns_the_sampled_trajectory():
    run = qpdw.simulate(qpdw.THETA0, qpdw.OMEGA0, tau=WALK, max_steps=3, trajectory=0.01)
    tr = run["trajectory"]
    k = len(tr["t"])
    assert k >= int(run["end_time"] / 0.01)
    np.testing.assert_allclose(np.diff(tr["t"]), 0.01, atol=1e-12)
    assert tr["q"].shape == (k, 4) and tr["hip"].shape == (k, 2)
    # The hip moves forward and stays above 80 % of the leg length (no fall).
    assert tr["hip"][-1, 0] > tr["hip"][0, 0]
    assert np.all(tr["hip"][:, 1] > 0.8 * 0.66)
    assert "trajectory" not in qpdw.simulate(qpdw.THETA0, qpdw.OMEGA0, max_steps=3)
