"""Training from Python: `qpdw.train` is `qpdw train --json`, learner options are
checked by name, and `qpdw.sweep` gives the same rows in-process and on Ray."""

import json
import os
import subprocess
import threading
import time

import pytest

import qpdw

EPISODES = 40  # small: the runs only have to be compared, not to learn


def cli_train(exe, tmp_path, preset, first_seed, seeds, episodes, extra=()):
    out = subprocess.run(
        [str(exe), "--quiet", "--out", str(tmp_path / preset), "--seed", str(first_seed), "train",
         "--json", "--preset", preset, "--seeds", str(seeds), "--episodes", str(episodes),
         "--checkpoint-every", "0", *extra],
        check=True, capture_output=True, text=True,
    )
    return json.loads(out.stdout)


@pytest.mark.parametrize(
    ("preset", "first_seed", "accuracy"),
    [("stable", 0, "default"), ("paper", 3, "default"), ("recommended", 1, "training")],
)
def test_train_equals_the_cli_json(qpdw_cli, tmp_path, preset, first_seed, accuracy):
    ref = cli_train(qpdw_cli, tmp_path, preset, first_seed, 2, EPISODES, ["--accuracy", accuracy])
    got = qpdw.train(preset, seeds=range(first_seed, first_seed + 2), episodes=EPISODES, accuracy=accuracy)
    # Every field, every number bit for bit (JSON round-trips f64 exactly).
    assert got == ref


def test_rows_name_the_attractor_and_judge_only_periodic_walks():
    report = qpdw.train("stable", seeds=[0, 1], episodes=EPISODES)
    for row in report["seeds"]:
        kind = row["attractor"]["kind"]
        assert kind in ("periodic", "aperiodic", "unsettled")
        assert (kind == "periodic") == isinstance(row["attractor"]["period"], int)
        if kind != "periodic":
            # A walk that is not periodic is not a stable gait: no radius, no recovery.
            assert row["spectral_radius"] is None and row["recovery"] is None


def test_the_thread_count_does_not_change_the_numbers():
    a = qpdw.train("stable", seeds=[2, 0, 1], episodes=EPISODES, threads=1)
    b = qpdw.train("stable", seeds=[2, 0, 1], episodes=EPISODES, threads=2)
    assert a == b and [s["seed"] for s in a["seeds"]] == [2, 0, 1]


def test_training_releases_the_gil():
    # A Python thread ticking while `train` runs: with the GIL held for the whole call,
    # no tick could fall strictly inside it.
    ticks, stop = [], threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=tick)
    t.start()
    try:
        start = time.perf_counter()
        qpdw.train("stable", seeds=range(2), episodes=150, threads=1)
        end = time.perf_counter()
    finally:
        stop.set()
        t.join()
    assert sum(start < x < end for x in ticks) >= 3


def test_options_set_spec_fields_by_group_or_dotted_path():
    spec = qpdw.learner_spec("stable")
    # The overrides below differ from the preset's values, so that they show.
    assert spec["learner"]["alpha_p"] != 0.2 and spec["selection"]["every"] != 5
    nested = qpdw.learner_spec("stable", learner={"alpha_p": 0.2}, selection={"every": 5})
    dotted = qpdw.learner_spec("stable", **{"learner.alpha_p": 0.2, "selection.every": 5})
    assert nested == dotted
    assert nested["learner"]["alpha_p"] == 0.2 and nested["selection"]["every"] == 5
    assert nested["learner"]["beta"] == spec["learner"]["beta"]  # the rest is the preset's
    base = qpdw.train("paper", seeds=[0], episodes=EPISODES)
    faster = qpdw.train("paper", seeds=[0], episodes=EPISODES, learner={"alpha_p": 0.05})
    assert faster["seeds"][0]["tau"] != base["seeds"][0]["tau"]
    assert faster["preset"] == "paper"


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"regularty": 1.0}, "`regularty`.*unknown"),
        ({"learner": {"alpah_p": 0.1}}, "`learner.alpah_p`.*unknown"),
        ({"learner.alpha_p": "fast"}, "`learner.alpha_p`"),
        ({"learner": {"alpha_p": -1.0}}, "`learner.alpha_p`"),
        ({"regularity": float("nan")}, "`regularity`"),
        ({"regularity": -2.0}, "regularity"),
        ({"selection": {"every": 0}}, "`selection.every`"),
        ({"evaluation": {"push_count": 9}}, "evaluation.push_count"),
        ({"learner": {"alpha_p": object()}}, "`learner`"),
    ],
)
def test_bad_options_raise_value_error_naming_the_field(options, match):
    with pytest.raises(ValueError, match=match):
        qpdw.train("stable", seeds=[0], episodes=2, **options)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"preset": "stabel"}, "preset"),
        ({"accuracy": "fast"}, "accuracy"),
        ({"episodes": 0}, "episodes"),
        ({"seeds": []}, "seeds"),
        ({"seeds": [-1]}, "seeds"),
        ({"seeds": [2**64]}, "`seeds` = 18446744073709551616"),
        ({"seeds": range(10**12)}, "`seeds`.*at most 1024 seeds"),
        ({"seeds": range(1025)}, "`seeds`.*at most 1024 seeds"),
        ({"episodes": 100_001}, "`episodes` = 100001.*1 ≤ episodes ≤ 100000"),
        ({"episodes": 2**64}, "`episodes` = 18446744073709551616"),
        ({"seeds": range(1024), "episodes": 100_000}, "seeds × episodes × presets ≤ 1000000"),
        ({"threads": 0}, "threads"),
        ({"threads": -3}, "threads"),
        ({"params": {"thigh": {"mass": -1.0}}}, "thigh.mass"),
        ({"evaluation": {"polish_iterations": 10**12}}, "`evaluation.polish_iterations`.*≤ 10000"),
        ({"learner": {"policy": {"max_redraws": 10**9}}}, "`learner.policy.max_redraws`.*≤ 100000"),
    ],
)
def test_bad_arguments_raise_value_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        qpdw.train(**{"seeds": [0], "episodes": 2, **kwargs})


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"seeds": 4}, "seeds"),
        ({"seeds": "0123"}, "seeds"),
        ({"seeds": [0.5]}, "seeds"),
        ({"seeds": [True]}, "seeds"),
        ({"episodes": 2.0}, "episodes"),
        ({"episodes": "2"}, "episodes"),
        ({"threads": 1.0}, "threads"),
        ({"preset": 3}, "preset"),
        ({"params": [1.0]}, "params"),
    ],
)
def test_arguments_of_the_wrong_type_raise_type_error(kwargs, match):
    with pytest.raises(TypeError, match=match):
        qpdw.train(**{"seeds": [0], "episodes": 2, **kwargs})


@pytest.mark.parametrize(
    ("args", "kwargs", "error", "match"),
    [
        (("stable",), {}, TypeError, "`presets`"),
        ((["stable"] * 65,), {}, ValueError, "`presets`.*64"),
        (([],), {}, ValueError, "`presets`"),
        ((["stable", "paper"],), {"seeds": range(1000), "episodes": 1000}, ValueError, "presets ≤ 1000000.*1000 × 1000 × 2"),
        ((["stable"],), {"seeds": range(10**12)}, ValueError, "seeds"),
        ((["stable"],), {"episodes": 0}, ValueError, "episodes"),
        ((["stable"],), {"threads": 0}, ValueError, "threads"),
        ((["stable"],), {"evaluation.polish_iterations": 10**6}, ValueError, "polish_iterations"),
    ],
)
def test_sweep_refuses_before_training(args, kwargs, error, match):
    with pytest.raises(error, match=match):
        qpdw.sweep(*args, **kwargs)


def test_learner_spec_refuses_unbounded_work():
    with pytest.raises(ValueError, match="evaluation.polish_iterations"):
        qpdw.learner_spec("stable", **{"evaluation.polish_iterations": 10**12})
    assert qpdw.learner_spec("stable", **{"evaluation.polish_iterations": 10})["evaluation"]["polish_iterations"] == 10


PRESETS, SEEDS = ["stable", "paper"], [0, 1]


def test_sweep_in_process_is_train_per_preset():
    rows = qpdw.sweep(PRESETS, seeds=SEEDS, episodes=EPISODES)
    assert [(r["preset"], r["seed"]) for r in rows] == [(p, s) for p in PRESETS for s in SEEDS]
    for p in PRESETS:
        report = qpdw.train(p, seeds=SEEDS, episodes=EPISODES)
        assert [{k: v for k, v in r.items() if k != "preset"} for r in rows if r["preset"] == p] == report["seeds"]


def test_sweep_checks_every_preset_before_training():
    # `selection.every` exists in `stable` but the `paper` preset has no selection.
    with pytest.raises(ValueError, match="selection"):
        qpdw.sweep(["stable", "paper"], seeds=[0], episodes=2, **{"selection.every": 5})


@pytest.fixture(scope="module")
def ray_cluster():
    """A local Ray cluster of 2 CPUs for this module's tests, shut down after."""
    if os.environ.get("QPDW_TEST_RAY") == "1":
        import ray  # CI installs it: a missing Ray is a failure there, not a skip
    else:
        ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, object_store_memory=80 * 2**20, log_to_driver=False)
    yield ray
    ray.shutdown()


def test_sweep_on_ray_equals_in_process_and_the_cli(ray_cluster, qpdw_cli, tmp_path):
    assert ray_cluster.is_initialized()
    on_ray = qpdw.sweep(PRESETS, seeds=SEEDS, episodes=EPISODES, regularity=1.0)
    ray_cluster.shutdown()
    try:
        local = qpdw.sweep(PRESETS, seeds=SEEDS, episodes=EPISODES, regularity=1.0)
    finally:
        ray_cluster.init(num_cpus=2, include_dashboard=False, object_store_memory=80 * 2**20, log_to_driver=False)
    assert on_ray == local
    cli = [
        {"preset": p, **row}
        for p in PRESETS
        for row in cli_train(qpdw_cli, tmp_path, p, SEEDS[0], len(SEEDS), EPISODES)["seeds"]
    ]
    assert on_ray == cli


def test_sweep_errors_on_ray_are_value_errors(ray_cluster):
    with pytest.raises(ValueError, match="accuracy"):
        qpdw.sweep(["paper"], seeds=[0], episodes=2, accuracy="fast")


class _NoTasks:
    """Stands in for the Ray task: records what would have been submitted."""

    def __init__(self):
        self.submitted = []

    def remote(self, *args):
        self.submitted.append(args)
        raise AssertionError("a task was submitted")


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"accuracy": "fast"}, "accuracy"),
        ({"params": {"thigh": {"mass": -1.0}}}, "thigh.mass"),
        ({"params": {"hip_mass": 1e300}}, "hip_mass"),
        ({"learner": {"alpha_p": 1e300}}, "learner.alpha_p"),
        ({"presets": ["stable", "stabel"]}, "stabel"),
    ],
)
def test_sweep_on_ray_checks_arguments_before_submitting(ray_cluster, monkeypatch, kwargs, match):
    fake = _NoTasks()
    monkeypatch.setattr(qpdw.training, "_remote_cell", fake)
    args = {"presets": ["paper"], "seeds": [0, 1], "episodes": 2, **kwargs}
    with pytest.raises(ValueError, match=match):
        qpdw.sweep(**args)
    assert fake.submitted == []


def _nested(depth):
    """{'alpha_p': {'alpha_p': … 0.1}} nested `depth` levels, built without recursion."""
    v = 0.1
    for _ in range(depth):
        v = {"alpha_p": v}
    return v


@pytest.mark.parametrize(
    ("options", "match"),
    [
        # Issue 32, item 5: every option checked before any episode.
        ({"trust_region": {"rate": 2.0}}, "`trust_region.rate`"),
        ({"trust_region": {"radius": [-1.0, 0.1, 0.1, 0.1]}}, r"`trust_region.radius\[0\]`"),
        ({"trust_region": {"sigma": [1e300, 0.01, 0.03, 0.03]}}, r"`trust_region.sigma\[0\]`"),
        (
            {"learner": {"critic": {"discretizer": {"axes": [{"component": 5, "lower": 0.0, "upper": 1.0, "intervals": 4}]}}}},
            r"`learner.critic.discretizer.axes\[0\].component`",
        ),
        (
            {"learner.policy.action_bounds": [{"lower": "-inf", "upper": "inf"}] * 4},
            r"`learner.policy.action_bounds\[0\].lower`",
        ),
        (
            {"learner.policy.action_bounds": [{"lower": 0.0, "upper": 1e6}] * 4},
            r"`learner.policy.action_bounds\[0\].upper` = 1000000.0.*≤ 100 N·m",
        ),
        ({"learner.policy.sigma": [1e300, 0.05, 0.3, 0.3]}, r"`learner.policy.sigma\[0\]`"),
        ({"learner.alpha_p": 1e300}, r"`learner.alpha_p` = 1e300.*≤ 10"),
        ({"learner.lr_scale": [1e308, 1.0, 1.0, 1.0]}, r"`learner.lr_scale\[0\]` = 1e308"),
        ({"learner.critic.initial_value": -1e300}, "`learner.critic.initial_value`"),
        # Item 8: errors name their argument.
        ({"selection": {"every": 0}}, r"`selection.every`"),
        ({"learner": {"alpha_p": 10**400}}, r"`learner.alpha_p` = 1.000e400"),
        ({"learner": _nested(100_000)}, "nested deeper than 64 levels"),
        ({"learner": {"\ud800": 1.0}}, "lone surrogate"),
        ({"learner": {"policy": {"score": "\udfff"}}}, r"`learner.policy.score`.*lone surrogate"),
        ({"learner": {3: 1.0}}, "key 3 is not a str"),
    ],
)
def test_every_option_is_named_before_any_episode(options, match):
    with pytest.raises((ValueError, TypeError), match=match) as e:
        qpdw.train("stable", seeds=[0], episodes=100_000, **options)
    assert "selection.selection" not in str(e.value)
    assert "RecursionError" not in str(e.value)
    with pytest.raises((ValueError, TypeError), match=match):
        qpdw.learner_spec("stable", **options)


@pytest.mark.parametrize("call", [qpdw.train, qpdw.learner_spec, lambda p: qpdw.sweep([p])])
def test_a_lone_surrogate_preset_is_a_value_error_naming_it(call):
    with pytest.raises(ValueError, match="`preset"):
        call("stab\ud800le")


def test_a_lone_surrogate_accuracy_is_a_value_error_naming_it():
    with pytest.raises(ValueError, match="`accuracy`"):
        qpdw.train("paper", seeds=[0], episodes=2, accuracy="\udc00")


SCHEDULE = {"phases": [{"from_episode": 20, "params": {"slope": 0.09}}]}


def test_train_with_a_schedule_equals_the_cli_and_changes_the_run(qpdw_cli, tmp_path):
    path = tmp_path / "schedule.json"
    path.write_text(json.dumps(SCHEDULE))
    ref = cli_train(qpdw_cli, tmp_path, "stable", 0, 2, EPISODES, ["--schedule", str(path)])
    got = qpdw.train("stable", seeds=[0, 1], episodes=EPISODES, schedule=SCHEDULE)
    assert got == ref
    assert got != qpdw.train("stable", seeds=[0, 1], episodes=EPISODES)


def test_init_from_equals_the_cli_and_is_recorded(qpdw_cli, tmp_path):
    subprocess.run(
        [str(qpdw_cli), "--quiet", "--out", str(tmp_path / "src"), "train", "--seeds", "1",
         "--episodes", str(EPISODES), "--checkpoint-every", str(EPISODES)],
        check=True, capture_output=True, text=True,
    )
    source = tmp_path / "src" / "checkpoints" / "checkpoint_adaptive_seed0.json"
    ref = cli_train(qpdw_cli, tmp_path, "stable", 3, 1, 10, ["--init-from", str(source)])
    got = qpdw.train("stable", seeds=[3], episodes=10, init_from=source)
    assert got == ref
    assert got["init_from"]["episodes"] == EPISODES
    assert got["init_from"]["checksum"] == json.loads(source.read_text())["checksum"]
    assert "init_from" not in qpdw.train("stable", seeds=[3], episodes=10)
    # The sweep passes both on.
    rows = qpdw.sweep(["stable"], seeds=[3], episodes=10, init_from=str(source), schedule=SCHEDULE_SHORT)
    assert rows == [{"preset": "stable", **r} for r in
                    qpdw.train("stable", seeds=[3], episodes=10, init_from=source, schedule=SCHEDULE_SHORT)["seeds"]]


SCHEDULE_SHORT = {"phases": [{"ramp": {"from_episode": 2, "to_episode": 8, "every": 2,
                                       "params_from": {"slope": 0.03}, "params_to": {"slope": 0.0}}}]}


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"schedule": {"phases": [{"from_episode": 2, "params": {}}]}}, ValueError, r"schedule\.phases\[0\]\.from_episode"),
        ({"schedule": {"phases": [{"from_episode": 0, "params": {"slop": 1}}]}}, ValueError, r"schedule\.phases\[0\]\.params"),
        ({"schedule": {"phases": [{"from_episode": 0, "params": {"slope": float("nan")}}]}}, ValueError, "schedule"),
        ({"schedule": [1]}, TypeError, "schedule"),
        ({"init_from": "no-such-checkpoint.json"}, ValueError, "no-such-checkpoint.json"),
        ({"init_from": 3}, TypeError, "init_from"),
    ],
)
def test_bad_schedules_and_warm_starts_are_refused_before_training(kwargs, error, match):
    with pytest.raises(error, match=match):
        qpdw.train("stable", seeds=[0], episodes=2, **kwargs)
    with pytest.raises(error, match=match):
        qpdw.sweep(["stable"], seeds=[0], episodes=2, **kwargs)
