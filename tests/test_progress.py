"""Progress that tells the truth: a sweep's line per finished trial with the best so far,
compare's one bar over all its simulations, a time-limited train's bar in seconds."""

from __future__ import annotations

import io
import json
import os

import pytest

from suspensionlab.sweep.progress import TrialLog, Watcher, start_line
from suspensionlab.sweep.results import summarize, table
from suspensionlab.sweep.spec import parse_spec, trials

SPEC = parse_spec({"sweep": {"name": "tiny"}, "space": {"tau": [0.01, 0.02], "seed": [0, 1]}})


def _result(trial: dict, score: float, wall: float = 12.34) -> dict:
    return {**trial, "metrics": {"iso_E.mean_abs_v_b": score, "iso_E.mean_abs_a_b": 0.0},
            "wall_s": wall}


def test_a_sweep_writes_one_line_per_trial_with_the_best_so_far():
    ts = trials(SPEC)
    log = TrialLog(SPEC, len(ts))
    assert (start_line(SPEC, 4, 1, 2, "the local Ray") ==
            "sweep tiny: 3 of 4 trials to run (1 finished before), 2 at a time on the local Ray")
    assert log.line(_result(ts[1], -12.3), before=True) == (
        "trial t0001 [1/4] seed 0 tau=0.02: iso_E.mean_abs_v_b -12.30 %, 12.3 s "
        "(finished before); best -12.30 % t0001")
    assert log.line(_result(ts[0], -9.0, 3.0)) == (
        "trial t0000 [2/4] seed 0 tau=0.01: iso_E.mean_abs_v_b -9.00 %, 3.0 s; "
        "best -12.30 % t0001")                       # higher is worse: the best stays
    assert log.line(_result(ts[3], -20.5)).endswith("-20.50 %, 12.3 s; best -20.50 % t0003")
    assert log.failed("t0002", "ValueError: nan") == "trial t0002 [4/4] failed: ValueError: nan"
    assert log.seen == {"t0000", "t0001", "t0002", "t0003"}
    nan = TrialLog(SPEC, 1).line(_result(ts[0], float("nan")))
    assert "iso_E.mean_abs_v_b n/a" in nan and "best" not in nan


def test_the_watcher_writes_each_result_once_in_the_order_written(tmp_path):
    ts = trials(SPEC)
    folders = [tmp_path / t["key"] for t in ts]
    stream = io.StringIO()
    watcher = Watcher(TrialLog(SPEC, len(ts), stream), folders)
    for i, (t, score) in enumerate([(ts[2], -5.0), (ts[0], -7.0)]):
        (tmp_path / t["key"]).mkdir()
        path = tmp_path / t["key"] / "result.json"
        path.write_text(json.dumps(_result(t, score)))
        os.utime(path, ns=(10**18 + i, 10**18 + i))
    (tmp_path / "t0003").mkdir()
    (tmp_path / "t0003" / "result.json").write_text("{not json")     # a NOTICE, no line
    watcher.scan()
    watcher.scan()                                  # nothing new: nothing written again
    lines = stream.getvalue().splitlines()
    assert [s.split()[1] for s in lines] == ["t0002", "t0000"]
    assert lines[1].endswith("best -7.00 % t0000")


def test_a_sweep_table_with_no_finished_trial_is_a_table_not_a_crash():
    text = table(summarize(SPEC, []))
    assert "(no trial finished)" in text and text.startswith("configuration")


class _Recorder:
    """A stand-in for the tqdm bar: records its total and every advance."""

    made: list = []

    def __init__(self, total, progress, desc="evaluate"):
        self.total, self.desc, self.n = total, desc, 0
        _Recorder.made.append(self)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def update(self, n=1):
        self.n += n

    def set_postfix_str(self, text):
        pass

    def write(self, text, file=None):
        pass


def test_compare_shows_one_bar_over_all_its_simulations(monkeypatch):
    from suspensionlab.evaluation import runner
    from suspensionlab.evaluation.compare import compare

    _Recorder.made = []
    monkeypatch.setattr(runner, "progress_bar", _Recorder)
    comp = compare(["passive", "skyhook", "lqr"], "paper", k=1, progress=True)
    assert len(comp.rows) == 3
    [bar] = _Recorder.made                          # one bar, not one per controller
    assert bar.desc == "compare" and bar.total == 3 * (1 + 3) and bar.n == bar.total


def test_a_time_limited_train_counts_seconds_to_where_it_stops(capsys):
    from suspensionlab.agents.ddpg.logging import TrainBar

    timed = TrainBar(30, 0, 0.5, 0.0, "train")
    assert timed.bar.unit == "s" and timed.bar.total == 30.0
    assert timed.total_s(0, 0.0) == 30.0
    assert timed.total_s(7, 28.0) == 30.0           # 4 s an episode: the budget stops it
    assert timed.total_s(10, 10.0) == 30.0
    assert timed.total_s(20, 10.0) == pytest.approx(15.0)   # 0.5 s an episode: 10 left
    timed.update(20, 10.0, "x")
    assert timed.bar.total == pytest.approx(15.0) and timed.bar.n == pytest.approx(10.0)
    resumed = TrainBar(30, 10, 0.5, 20.0, "train")
    assert resumed.bar.n == 20.0 and resumed.total_s(12, 22.0) == pytest.approx(30.0)
    counted = TrainBar(30, 3, None, 0.0, "train")
    assert counted.bar.unit == "ep" and counted.bar.total == 30 and counted.bar.n == 3
    for bar in (timed, resumed, counted):
        bar.close()
    assert "15 s" in capsys.readouterr().err        # the timed bar's total, in seconds
