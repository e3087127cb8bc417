"""Ctrl-C (SIGINT) and SIGTERM on the long commands: one line on stderr saying what was kept and
how to continue, exit 130 or 143, no traceback, no partial file (`common.interrupts`).

The matrix runs each command as a user would (``python -m suspensionlab``, tiny sizes; all
cases side by side, so that the sweeps' Ray starts overlap the rest) and sends the signal
once the command has started real work: a file it writes while working (train's first
checkpoint, frontier's first point, a sweep trial's run folder), or its progress bar on
stderr (evaluate, compare). The waits are for those events; their deadlines only stop a
hung command. Then the files left are checked: no temp file, no final output, every JSON
and checkpoint whole. In-process tests pin the entry point's mapping.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from deadline import within
from suspensionlab import cli
from suspensionlab.common import interrupts

READY_S = 600
"""Longest wait for a command to start its work (a cold numba cache, Ray's start on a
loaded machine) [s]; a deadline for a hung command, not a sleep."""
EXIT_S = 120
"""Longest wait for the exit after the signal [s]."""

SWEEP = """
[sweep]
name = "tiny"
[set]
episodes = 50
envs = 2
steps = 100
learning_starts = 64
batch_size = 32
validation_roads = 1
[space]
seed = [0, 1]
[evaluation]
protocol = "paper"
k = 1
"""

TINY_TRAIN = ["--preset", "fast", "--episodes", "500", "--envs", "2", "--steps", "100",
              "--set", "learning_starts=64", "--set", "batch_size=32",
              "--set", "validation_roads=1", "--set", "checkpoint_every=1"]


def _bar(err: str) -> bool:
    return "%|" in err


CASES = {
    # command: (arguments, ready when (a glob under the folder, or a test on stderr),
    #           the message's kept/resume text (regex), outputs that must not exist)
    "train": (["train", *TINY_TRAIN, "--out", "run", "--no-progress"], "run/checkpoint.pt",
              r"kept run up to its checkpoint of episode \d+ of 500; resume with: "
              r"suspensionlab train --resume run$", ["run/summary.json", "run/reward_curve.png"]),
    "sweep": (["sweep", "s.toml", "--out", "sw", "--cpus", "1"], "sw/trials/t0000/run",
              r"kept [01] of 2 finished trials in sw \(an unfinished one resumes from its last "
              r"checkpoint\); resume with: suspensionlab sweep --resume sw$",
              ["sw/results.json", "sw/results.txt", "sw/results.png"]),
    "compare": (["compare", "--protocol", "standard", "--k", "2", "--controllers",
                 "passive,skyhook,lqr", "--json", "c.json"], _bar,
                r"nothing kept \(its files are written whole, at the end\); run it again$",
                ["c.json"]),
    "frontier": (["frontier", "--quick", "--no-oracle", "--k", "1", "--out", "fr",
                  "--no-progress"], "fr/points/*.json",
                 r"kept [1-8] of 9 points in fr/points; run the same command again to "
                 r"continue$", ["fr/frontier.json", "fr/frontier.txt", "fr/frontier.png"]),
    "evaluate": (["evaluate", "--controller", "lqr", "--protocol", "standard", "--k", "2",
                  "--json", "e.json", "--figures", "figs"], _bar,
                 r"nothing kept \(its files are written whole, at the end\); run it again$",
                 ["e.json", "figs"]),
}
SIGNALS = {"SIGINT": (signal.SIGINT, 130, "interrupted"),
           "SIGTERM": (signal.SIGTERM, 143, "terminated")}


def _start(folder: Path, args: list[str]) -> subprocess.Popen:
    """The command in its own session, in `folder`, stdout and stderr to files (a pipe that
    nobody reads while waiting could fill and stall it). SIGINT starts at its default (a
    test run from a shell's background job would otherwise pass "ignored" on)."""
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
    src = str(Path(cli.__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join([src, *filter(None, [env.get("PYTHONPATH")])])
    with open(folder / "out.txt", "w") as out, open(folder / "err.txt", "w") as err:
        return subprocess.Popen(
            [sys.executable, "-m", "suspensionlab", *args], cwd=folder, stdout=out,
            stderr=err, env=env, start_new_session=True,
            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def _text(path: Path) -> str:
    """The file's text with its carriage returns (read_text would make them newlines)."""
    with open(path, encoding="utf-8", errors="replace", newline="") as fh:
        return fh.read()


def _is_ready(folder: Path, ready) -> bool:
    if callable(ready):
        return ready(_text(folder / "err.txt"))
    return bool(list(folder.glob(ready)))


def _signal_each_when_ready(runs: dict) -> None:
    """Send each run its signal as soon as it has started its work (or note that it ended
    before)."""
    pending = set(runs)
    while pending:
        for key in sorted(pending):
            run = runs[key]
            if _is_ready(run["folder"], CASES[key[0]][1]):
                run["proc"].send_signal(SIGNALS[key[1]][0])
                pending.discard(key)
            elif run["proc"].poll() is not None:
                run["early"] = True
                pending.discard(key)
        time.sleep(0.05)


@pytest.fixture(scope="module")
def matrix(request, tmp_path_factory):
    """Every case of the matrix that this session selected, run side by side (the sweeps'
    Ray starts overlap the other commands): {(command, signal): {"folder", "proc", ...}}."""
    wanted = {(item.callspec.params["command"], item.callspec.params["name"])
              for item in request.session.items
              if item.originalname == "test_an_interrupt_is_one_line_an_exit_code_and_no_partial_"
              "file"}
    runs = {}
    try:
        for command, name in sorted(wanted):
            if command == "sweep" and importlib.util.find_spec("ray") is None:
                continue
            folder = tmp_path_factory.mktemp(f"{command}-{name}")
            (folder / "s.toml").write_text(SWEEP)
            runs[command, name] = {"folder": folder, "proc": _start(folder, CASES[command][0]),
                                   "early": False}
        within(READY_S, _signal_each_when_ready, runs)
        for run in runs.values():
            try:
                run["proc"].wait(timeout=EXIT_S)
            except subprocess.TimeoutExpired:
                pass
        yield runs
    finally:
        for run in runs.values():
            if run["proc"].poll() is None:
                os.killpg(run["proc"].pid, signal.SIGKILL)
                run["proc"].wait()


def visible_lines(text: str) -> list[str]:
    """The lines a terminal shows at the end: each line's text after its last carriage return
    (a progress bar redraws and clears itself with them), blank ones left out."""
    return [s for s in (line.rsplit("\r", 1)[-1].strip() for line in text.split("\n")) if s]


def _check_whole(folder: Path) -> list[str]:
    """Every file left, relative; each JSON and checkpoint read whole; no temp file."""
    left = sorted(str(p.relative_to(folder)) for p in folder.rglob("*")
                  if p.is_file() and "tune" not in p.relative_to(folder).parts
                  and p.name not in ("out.txt", "err.txt", "s.toml"))
    assert not [p for p in left if p.endswith(".tmp")], left
    for name in left:
        path = folder / name
        if path.suffix == ".json":
            json.loads(path.read_text())
        elif path.name == "checkpoint.pt":
            from suspensionlab.agents.ddpg.checkpoint import load_checkpoint

            assert load_checkpoint(path)["episode"] >= 1
    return left


# Under pytest-xdist every case runs on one worker (one `matrix`), beside the sweep tests'
# Ray, not against it.
@pytest.mark.xdist_group("ray")
@pytest.mark.parametrize("name", list(SIGNALS))
@pytest.mark.parametrize("command", list(CASES))
def test_an_interrupt_is_one_line_an_exit_code_and_no_partial_file(matrix, command, name):
    if (command, name) not in matrix:
        pytest.skip("Ray is not installed")
    run = matrix[command, name]
    folder, proc = run["folder"], run["proc"]
    err, out = _text(folder / "err.txt"), _text(folder / "out.txt")
    assert not run["early"], f"ended before its work started: {err[-3000:]}"
    assert proc.returncode is not None, f"still running {EXIT_S} s after the signal"
    _, code, how = SIGNALS[name]
    assert proc.returncode == code, err[-3000:]
    assert "Traceback" not in err + out and "Tuner.restore" not in err + out, err[-3000:]
    lines = visible_lines(err)
    head = f"suspensionlab {command}: {how} ({name}); "
    kept, outputs = CASES[command][2:]
    assert lines[-1].startswith(head) and re.search(kept, lines[-1][len(head):]), lines
    mine = [s for s in lines if s.startswith("suspensionlab ")]
    assert mine == [lines[-1]], lines                          # the one line, once
    if command != "sweep":                                     # (the sweep's start line)
        assert lines == [lines[-1]], lines
    for path in outputs:
        assert not (folder / path).exists(), path
    left = _check_whole(folder)
    print(f"\nMATRIX | {command} | {name} | {proc.returncode} | {lines[-1]} | "
          f"{', '.join(left) or '-'}")


def test_the_entry_point_maps_each_signal_to_one_line_and_its_code(monkeypatch, capsys):
    import suspensionlab.commands.simulate as simulate

    def stopped(exc):
        def run(args):
            interrupts.when_interrupted(lambda: "kept x; resume with: y")
            raise exc
        return run

    for exc, code, line in [
            (KeyboardInterrupt(), 130, "interrupted (SIGINT); kept x; resume with: y"),
            (interrupts.Terminated(), 143, "terminated (SIGTERM); kept x; resume with: y")]:
        monkeypatch.setitem(simulate.COMMANDS, "simulate",
                            (*simulate.COMMANDS["simulate"][:2], stopped(exc)))
        assert cli.main(["simulate"]) == code
        assert capsys.readouterr().err == f"suspensionlab simulate: {line}\n"

    def plain(args):                       # no describer: the default, and none left over
        raise KeyboardInterrupt

    monkeypatch.setitem(simulate.COMMANDS, "simulate", (*simulate.COMMANDS["simulate"][:2], plain))
    assert cli.main(["simulate"]) == 130
    assert capsys.readouterr().err == (f"suspensionlab simulate: interrupted (SIGINT); "
                                       f"{interrupts.NOTHING_KEPT}\n")


def test_the_handlers_are_put_back_and_a_failing_describer_still_gives_the_line(
        monkeypatch, capsys):
    import suspensionlab.commands.simulate as simulate

    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)

    def run(args):
        assert signal.getsignal(signal.SIGTERM) is not before[1]     # ours while running
        interrupts.when_interrupted(lambda: 1 / 0)
        os.kill(os.getpid(), signal.SIGTERM)          # the real signal, in this process
        time.sleep(5)
        raise AssertionError("SIGTERM did not stop the command")

    monkeypatch.setitem(simulate.COMMANDS, "simulate", (*simulate.COMMANDS["simulate"][:2], run))
    assert cli.main(["simulate"]) == 143
    assert capsys.readouterr().err == ("suspensionlab simulate: terminated (SIGTERM); what was "
                                       "kept could not be listed; run the command again\n")
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


def test_an_interrupt_that_a_finaliser_drops_is_raised_again(monkeypatch, capsys):
    """A signal taken while Python runs a ``__del__`` raises there, and Python drops it
    ("Exception ignored in"); it must still stop the command, without a traceback."""
    import suspensionlab.commands.simulate as simulate

    class Freed:
        def __del__(self):
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(10**6):                  # the handler runs (and raises) in here
                pass

    def run(args):
        obj = Freed()
        del obj
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline:
            time.sleep(0.01)
        raise AssertionError("the interrupt dropped in __del__ was lost")

    monkeypatch.setitem(simulate.COMMANDS, "simulate", (*simulate.COMMANDS["simulate"][:2], run))
    assert cli.main(["simulate"]) == 130
    err = capsys.readouterr().err
    assert err == f"suspensionlab simulate: interrupted (SIGINT); {interrupts.NOTHING_KEPT}\n"


def test_each_command_says_what_it_kept(tmp_path):
    """The describers behind the line, on the states the matrix does not reach."""
    import argparse
    import types

    from suspensionlab.commands import compare, frontier, sweep, train
    from suspensionlab.sweep.spec import parse_spec

    args = argparse.Namespace(export=None)
    run = tmp_path / "my run"
    assert train._kept(args, run) == "nothing kept (no run started); run the command again"
    run.mkdir()
    (run / "apg.json").write_text("{}")
    assert train._kept(args, run) == (f"kept {run} with its config, no checkpoint yet "
                                      f"(iteration 0); resume with: suspensionlab train "
                                      f"--resume '{run}'")
    apg = types.SimpleNamespace(iteration=40, checkpointed=30,
                                config=types.SimpleNamespace(iterations=200))
    assert train._kept(argparse.Namespace(export="out dir"), run, apg) == (
        f"kept {run} up to its checkpoint of iteration 30 of 200; resume with: "
        f"suspensionlab train --resume '{run}' --export 'out dir'")

    cache = tmp_path / "oracle"
    assert compare._kept(str(cache), 0.0) == interrupts.NOTHING_KEPT
    cache.mkdir()
    for name, when in (("old.npz", 100.0), ("new.npz", 300.0), ("note.txt", 300.0)):
        (cache / name).write_bytes(b"x")
        os.utime(cache / name, (when, when))
    assert compare._kept(str(cache), 200.0) == (
        f"kept 1 optimised scenario(s) of the road-aware optimum in {cache} (read back by "
        "the next run); run it again to continue")

    train_dir = tmp_path / "train"
    (train_dir / "ddpg_h0_wa0.01_s0").mkdir(parents=True)
    (train_dir / "ddpg_h0_wa0.01_s0" / "summary.json").write_text("{}")
    assert frontier._kept(tmp_path / "fr", train_dir) == (
        f"kept 1 finished training runs in {train_dir} (an interrupted one resumes from its "
        "checkpoint); run the same command again to continue")
    assert frontier._kept(tmp_path / "fr", tmp_path / "none") == "nothing kept; run it again"

    spec = parse_spec({"space": {"seed": [0, 1, 2]}})
    (tmp_path / "sw" / "trials" / "t0002").mkdir(parents=True)
    (tmp_path / "sw" / "trials" / "t0002" / "result.json").write_text("{}")
    assert sweep._kept(spec, tmp_path / "sw", None).startswith(
        f"kept 1 of 3 finished trials in {tmp_path / 'sw'} ")


@pytest.mark.parametrize("made", [RuntimeError, OSError])
def test_an_interrupt_a_library_turned_into_its_own_error_is_still_one_line(
        made, monkeypatch, capsys):
    """numba's cache writer, interrupted while it compiles, raises RuntimeError ("no
    compiled object yet"): the entry point still prints the one line and exits 130."""
    def dispatch(argv, chosen):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(5)
        except KeyboardInterrupt:
            raise made("no compiled object yet for <Library '_action_map'>") from None
        raise AssertionError("the signal did not arrive")

    restore = interrupts.install()
    try:
        monkeypatch.setattr(cli, "_dispatch", dispatch)
        assert cli._run(["compare", "--k", "1"]) == 130
    finally:
        restore()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "compare: interrupted (SIGINT)" in err[0]
    assert "Traceback" not in err[0] and "compiled" not in err[0]
