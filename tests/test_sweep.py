"""suspensionlab sweep: the sweep file, trials, results over seeds, and a 2 × 2 sweep on local
Ray killed with SIGKILL and resumed without redoing its finished trials."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from suspensionlab.common.validation import InputError
from suspensionlab.sweep.results import median_interval, summarize, table
from suspensionlab.sweep.spec import load_spec, parse_spec, trials

# Under pytest-xdist (`make test`) every test here runs on one worker: one Ray at a time.
pytestmark = pytest.mark.xdist_group("ray")

REPO = Path(__file__).resolve().parent.parent
TINY = """
[sweep]
name = "tiny"
[set]
episodes = 2
envs = 4
steps = 100
learning_starts = 64
batch_size = 32
validation_roads = 2
validate_every = 1
[space]
actor_lr = [1e-4, 1e-3]
seed = [0, 1]
[evaluation]
protocol = "paper"
k = 1
"""


def _write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_grid_trials_in_order_grouped_without_seed(tmp_path):
    spec = load_spec(_write(tmp_path, TINY))
    ts = trials(spec)
    assert [t["key"] for t in ts] == ["t0000", "t0001", "t0002", "t0003"]
    assert [t["group"] for t in ts] == ["actor_lr=0.0001"] * 2 + ["actor_lr=0.001"] * 2
    assert ts[3]["params"] == {"episodes": 2, "envs": 4, "steps": 100, "learning_starts": 64,
                               "batch_size": 32, "validation_roads": 2, "validate_every": 1,
                               "actor_lr": 1e-3, "seed": 1}


def test_random_search_is_seeded_and_in_bounds():
    data = {"sweep": {"search": "random", "samples": 5, "seed": 3},
            "space": {"actor_lr": {"loguniform": [1e-5, 1e-3]}, "gamma": {"uniform": [0.9, 0.99]},
                      "seed": [0, 1]}}
    a, b = trials(parse_spec(data)), trials(parse_spec(data))
    assert a == b and len(a) == 5
    assert all(1e-5 <= t["params"]["actor_lr"] <= 1e-3 and 0.9 <= t["params"]["gamma"] <= 0.99
               for t in a)
    data["sweep"]["seed"] = 4
    assert trials(parse_spec(data)) != a


@pytest.mark.parametrize("data, match", [
    ({"sweeps": {}}, "section = 'sweeps': must be one of"),
    ({"sweep": {"trainer": "a2c"}, "space": {"seed": [0]}}, "sweep.trainer = 'a2c'"),
    ({"space": {}}, "space = {}: must be a table with at least one"),
    ({"space": {"seed": {"uniform": [0, 1]}}}, r"space.seed = .*a list of values \(grid"),
    ({"sweep": {"search": "random"}, "space": {"x": {"loguniform": [0, 1]}}}, "space.x"),
    ({"space": {"actor_lr": [-1.0]}}, "actor_lr"),                  # DDPGConfig's own check
    ({"space": {"no_such_field": [1]}}, "no_such_field"),
    ({"space": {"seed": [0]}, "evaluation": {"protocol": "road"}}, "evaluation.protocol"),
    ({"space": {"seed": [0]}, "resources": {"gpus": 1}}, "resources.gpus"),
    ({"space": {"seed": [0]}, "env": {"max_steps": 5}}, "env = .*empty for ddpg"),
    ({"space": {"seed": [0]}, "evaluation": {"k": 100000}}, r"evaluation.k = 100000: .*1\.\.1000"),
    ({"space": {"seed": [0]}, "evaluation": {"select": "iso_E.mean_abs_vb"}},
     "evaluation.select = 'iso_E.mean_abs_vb': .*METRIC one of"),
    ({"space": {"seed": [0]}, "evaluation": {"select": "iso_Z.mean_abs_v_b"}},
     "evaluation.select = 'iso_Z.mean_abs_v_b': .*SCENARIO a paper scenario"),
    ({"space": {"seed": [0]}, "resources": {"cpus_per_trial": 10**6}},
     "resources.cpus_per_trial = 1000000"),
    ({"space": {"seed": [0]}, "set": {"gamma": "abc"}}, r"s.toml: \[set\]: gamma = 'abc'"),
    ({"space": {"gamma": [0.9, "abc"]}}, r"s.toml: \[space\] trial t0001 \(gamma=abc\): gamma"),
    ({"sweep": {"search": "random", "samples": 10**12}, "space": {"seed": [0]}},
     "space = '1e\\+12 trials': must be at most 10000"),
])
def test_bad_sweep_files_name_the_field(data, match):
    with pytest.raises(InputError, match=match):
        parse_spec(data, "s.toml")


def test_not_toml_names_the_file(tmp_path):
    with pytest.raises(InputError, match="s.toml: not a valid TOML file"):
        load_spec(_write(tmp_path, "[sweep\n"))


def test_median_interval_against_a_direct_bootstrap():
    values = [3.0, -1.0, 2.0, 10.0]
    med, lo, hi = median_interval(values, np.random.default_rng(0))
    assert med == 2.5 and lo <= med <= hi and lo >= -1.0 and hi <= 10.0
    rng = np.random.default_rng(0)
    x = np.array(values)
    boot = np.median(x[rng.integers(0, 4, (2000, 4))], axis=1)
    assert (lo, hi) == tuple(np.quantile(boot, [0.025, 0.975]))
    assert median_interval([4.0], np.random.default_rng(0)) == (4.0, 4.0, 4.0)
    assert all(np.isnan(median_interval([float("nan")], np.random.default_rng(0))))


def test_summary_picks_the_lowest_median():
    spec = parse_spec({"space": {"actor_lr": [1e-4, 1e-3], "seed": [0, 1]}})
    res = []
    for t, v in zip(trials(spec), [-10.0, -12.0, -30.0, 5.0], strict=True):
        res.append({**t, "metrics": {"iso_E.mean_abs_v_b": v, "iso_E.mean_abs_a_b": 0.0},
                    "wall_s": 1.0})
    s = summarize(spec, res)
    assert s["select"] == "iso_E.mean_abs_v_b"
    assert [r["metrics"]["iso_E.mean_abs_v_b"]["median"] for r in s["rows"]] == [-11.0, -12.5]
    assert s["best"] == "actor_lr=0.001" and s["best_trial"] == "t0002"   # its best seed
    assert "actor_lr=0.001 *" in table(s) and "actor_lr=0.0001 *" not in table(s)


def test_missing_ray_says_how_to_install(tmp_path, monkeypatch, capsys):
    from suspensionlab import cli

    monkeypatch.setitem(sys.modules, "ray", None)
    code = cli.main(["sweep", str(_write(tmp_path, TINY)), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and "pip install 'suspensionlab[sweep]'" in err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "o" / "trials").exists()


def test_sb3_trial_trains_evaluates_and_is_not_redone(tmp_path):
    pytest.importorskip("stable_baselines3")
    from suspensionlab.sweep.trial import run_trial

    spec = parse_spec({"sweep": {"trainer": "sb3:td3", "preset": "paper"},
                       "env": {"max_steps": 100},
                       "set": {"timesteps": 200, "n_envs": 2, "learning_starts": 100,
                               "batch_size": 32, "chunk": 100},
                       "space": {"seed": [0]}, "evaluation": {"k": 1}})
    t = trials(spec)[0]
    r = run_trial(spec, t, tmp_path)
    assert r["env_steps"] == 200 and np.isfinite(r["metrics"]["iso_E.mean_abs_v_b"])
    assert (tmp_path / "t0000" / "run" / "sb3_params.pt").is_file()
    stamp = (tmp_path / "t0000" / "result.json").stat().st_mtime_ns
    assert json.dumps(run_trial(spec, t, tmp_path)) == json.dumps(r)     # NaNs included
    assert (tmp_path / "t0000" / "result.json").stat().st_mtime_ns == stamp


def _cli(log: Path, *args):
    """The sweep command in its own session, its output to `log` (a file: a pipe nobody reads
    while waiting would fill and stall the sweep)."""
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
    with open(log, "w") as fh:
        return subprocess.Popen([sys.executable, "-m", "suspensionlab", "sweep", *args],
                                stdout=fh, stderr=subprocess.STDOUT, text=True, env=env,
                                start_new_session=True)


# The waits below are for events (a result file, the process's exit); their deadlines only stop
# a hung sweep, so they are generous: Ray's start and trials that compile numba kernels on a
# cold cache take minutes of wall-clock on a loaded 2-core machine.
FIRST_TRIAL_S, RESUME_S = 900, 1800


def test_tiny_sweep_on_ray_killed_and_resumed(tmp_path):
    """2 × 2 DDPG sweep, local Ray: SIGKILL the whole sweep (driver and Ray) once a trial has
    finished; --resume runs only the others, and the results, figure and export appear."""
    pytest.importorskip("ray")
    out = tmp_path / "sw"
    log = tmp_path / "first.log"
    proc = _cli(log, str(_write(tmp_path, TINY)), "--out", str(out))
    deadline = time.monotonic() + FIRST_TRIAL_S
    try:
        while not list(out.glob("trials/*/result.json")):
            assert proc.poll() is None, log.read_text()[-2000:]
            assert time.monotonic() < deadline, f"no trial finished in {FIRST_TRIAL_S} s"
            time.sleep(0.2)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)         # the driver, Ray's processes, the trials
        proc.wait()
    before = {p.parent.name: p.read_bytes() for p in out.glob("trials/*/result.json")}
    assert 1 <= len(before) < 4 and not (out / "results.json").exists()

    log = tmp_path / "resume.log"
    proc = _cli(log, "--resume", str(out), "--export", str(tmp_path / "best"))
    try:
        proc.wait(timeout=RESUME_S)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    text = log.read_text()
    assert proc.returncode == 0, text[-3000:]
    after = {p.parent.name: p.read_bytes() for p in out.glob("trials/*/result.json")}
    assert sorted(after) == ["t0000", "t0001", "t0002", "t0003"]
    for key, data in before.items():               # finished before the kill: not redone
        assert after[key] == data
    summary = json.loads((out / "results.json").read_text())
    assert [r["group"] for r in summary["rows"]] == ["actor_lr=0.0001", "actor_lr=0.001"]
    assert all(len(r["seeds"]) == 2 for r in summary["rows"])
    assert (out / "results.png").read_bytes()[:4] == b"\x89PNG"
    assert "actor_lr=" in (out / "results.txt").read_text() and "4 trials" in text
    for path in (out / "results.json", out / "results.txt", tmp_path / "best" / "pretrained.json"):
        assert f"wrote {path}\n" in text, text[-2000:]                     # listed at the end
    info = json.loads((tmp_path / "best" / "pretrained.json").read_text())
    assert info["params"]["seed"] in (0, 1) and (tmp_path / "best" /
                                                 "pretrained.safetensors").is_file()


def test_example_sweep_file_is_valid():
    spec = load_spec(REPO / "examples" / "sweep_fast.toml")
    ts = trials(spec)
    assert len(ts) == 6 and len({t["group"] for t in ts}) == 2
    assert spec.select == "iso_E.mean_abs_v_b" and spec.trainer == "ddpg"


def test_curve_keeps_points_by_time_and_marks_and_reads_off_thresholds():
    from suspensionlab.sweep.curve import Curve, time_to

    c = Curve(every_s=10.0, steps=(100, 250))
    calls = []

    def policy(i):
        def make():
            calls.append(i)
            return f"p{i}"
        return make

    for i, (steps, t) in enumerate([(50, 3.0), (100, 6.0), (150, 9.9), (200, 10.0),
                                    (260, 12.0), (300, 35.0), (310, 36.0)]):
        c.offer(steps, t, policy(i))
    kept = [(p["env_steps"], p["time_s"], p["mark"]) for p in c.points]
    # 100: mark; 200 @ 10 s: time; 260: mark 250; 300 @ 35 s: time (20 and 30 s passed)
    assert kept == [(100, 6.0, 100), (200, 10.0, None), (260, 12.0, 250), (300, 35.0, None)]
    assert calls == [1, 3, 4, 5] and [p["policy"] for p in c.points] == ["p1", "p3", "p4", "p5"]
    pts = [{"time_s": 5.0, "velocity_pct": -10.0}, {"time_s": 15.0, "velocity_pct": -31.0},
           {"time_s": 25.0, "velocity_pct": -29.0}]
    assert time_to(pts, {"p30": -30.0, "authors": -36.12, "any": 0.0}) == {
        "p30": 15.0, "authors": None, "any": 5.0}


def test_time_to_statistics_count_never_as_latest():
    spec = parse_spec({"space": {"seed": [0, 1, 2]}})
    res = [{**t, "metrics": {"iso_E.mean_abs_v_b": -30.0}, "wall_s": 1.0, "cpu_s": 2.0,
            "env_steps": 10, "time_to": {"a": v, "b": None}, "at_steps": {}}
           for t, v in zip(trials(spec), [12.0, None, 30.0], strict=True)]
    row = summarize(spec, res)["rows"][0]
    assert row["time_to"]["a"]["median"] == 30.0 and row["time_to"]["a"]["reached"] == 2
    assert row["time_to"]["a"]["high"] is None            # a resample of two nevers: never
    assert row["time_to"]["b"]["median"] is None and row["time_to"]["b"]["reached"] == 0
    text = table(summarize(spec, res))
    assert "30 [12, never] (2/3)" in text and "never [never, never] (0/3)" in text
    two = summarize(parse_spec({"space": {"seed": [0, 1]}}), res[:2])["rows"][0]["time_to"]
    assert two["a"]["median"] is None and two["a"]["low"] == 12.0    # (12 + never) / 2: never


@pytest.mark.parametrize("data, match", [
    ({"sweep": {"clock": "gpu"}}, "sweep.clock"),
    ({"sweep": {"budget_s": -1}}, "sweep.budget_s"),
    ({"evaluation": {"thresholds": {"p30": -30.0}}}, "curve_every_s"),
    ({"evaluation": {"curve_every_s": 5, "thresholds": {"p30": "x"}}}, "thresholds"),
    ({"evaluation": {"curve_steps": [0]}}, "curve_steps"),
])
def test_bad_budget_and_curve_fields_name_the_field(data, match):
    with pytest.raises(InputError, match=match):
        parse_spec({"space": {"seed": [0]}, **data})


def test_algorithm_sweep_files_are_valid():
    stems = sorted(p.stem for p in (REPO / "examples" / "algorithms").glob("*.toml"))
    table = [s for s in stems if "_search" not in s or s.endswith("_searched")]
    assert table == ["ddpg_fast", "sb3_ddpg", "sb3_ppo", "sb3_ppo_searched", "sb3_sac",
                     "sb3_sac_searched", "sb3_td3"]
    for name in table:                         # the table's rows: 5 seeds, one setting
        spec = load_spec(REPO / "examples" / "algorithms" / f"{name}.toml")
        ts = trials(spec)
        assert [t["params"]["seed"] for t in ts] == [0, 1, 2, 3, 4]
        assert len({t["group"] for t in ts}) == 1
        assert spec.clock == "cpu" and spec.budget_s == 50.0
        assert spec.protocol == "paper" and spec.k == 50 and spec.tracks_curve
        assert spec.thresholds == {"beat_passive_30": -30.0, "beat_authors": -36.12}
    searches = [s for s in stems if s not in table]
    assert searches == ["sb3_ppo_search", "sb3_ppo_search2", "sb3_sac_search"]
    for name in searches:                      # the searches: one seed a setting
        spec = load_spec(REPO / "examples" / "algorithms" / f"{name}.toml")
        ts = trials(spec)
        assert 4 <= len(ts) <= 8 and len({t["group"] for t in ts}) == len(ts)
        assert spec.clock == "cpu" and spec.budget_s == 50.0
        assert spec.protocol == "paper" and spec.k == 50 and not spec.tracks_curve


def test_a_huge_grid_is_refused_before_its_trials_are_built():
    import time

    values = [1e-4 + i * 1e-9 for i in range(1600)]
    data = {"space": {"actor_lr": values, "critic_lr": values, "tau": values}}
    start = time.perf_counter()
    with pytest.raises(InputError, match="4.096e\\+09 trials"):
        parse_spec(data, "s.toml")
    assert time.perf_counter() - start < 5


def test_cpus_per_trial_must_fit_the_machine(monkeypatch):
    from suspensionlab.sweep.runner import check_cpus

    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    monkeypatch.setattr("os.cpu_count", lambda: 2)
    spec = parse_spec({"space": {"seed": [0]}, "resources": {"cpus_per_trial": 64}}, "s.toml")
    with pytest.raises(InputError, match="s.toml: resources.cpus_per_trial = 64: must be at "
                                         "most the 2 CPUs of the local Ray"):
        check_cpus(spec)
    with pytest.raises(InputError, match="--cpus = 3: must be an integer in 1..2"):
        check_cpus(parse_spec({"space": {"seed": [0]}}), cpus=3)
    check_cpus(spec, address="ray://cluster")            # a cluster: checked once joined
    with pytest.raises(InputError, match="the 8 CPUs of the Ray cluster"):
        check_cpus(spec, address="ray://cluster", cluster_cpus=8.0)
