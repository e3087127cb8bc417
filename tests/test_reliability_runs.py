"""One run folder, one writer; nothing lost: the run-folder lock, the checkpoint fallback,
a full disk during a checkpoint."""

import errno
import hashlib
import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from suspensionlab.agents.ddpg import checkpoint as ckpt
from suspensionlab.agents.ddpg.checkpoint import (
    load_checkpoint,
    load_newest_checkpoint,
    previous_path,
    save_checkpoint,
)
from suspensionlab.cli import main
from suspensionlab.common.lock import LOCK_NAME, RunLock, is_locked_by_me
from suspensionlab.common.validation import InputError

SRC = Path(__file__).resolve().parent.parent / "src"
TINY_ARGS = ["--preset", "paper", "--seed", "1", "--episodes", "2", "--steps", "50",
             "--no-progress", "--set", "buffer_size=500", "--set", "batch_size=16",
             "--set", "learning_starts=16", "--set", "validate_every=1", "--set",
             "checkpoint_every=1", "--set", "validation_roads=1"]


class Holder:
    """Another process holding the lock of a folder until closed."""

    def __init__(self, folder: Path) -> None:
        code = ("import sys; from suspensionlab.common.lock import RunLock; "
                f"RunLock({str(folder)!r}).acquire(); print('held', flush=True); "
                "sys.stdin.read()")
        self.proc = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True,
                                     env={**os.environ, "PYTHONPATH": str(SRC)})
        assert self.proc.stdout.readline().strip() == "held"

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait(timeout=30)


@pytest.fixture
def holder(tmp_path):
    h = Holder(tmp_path / "run")
    yield h
    if h.proc.poll() is None:
        h.close()


@pytest.mark.parametrize("argv", [["--out", "{run}"], ["--resume", "{run}"]])
def test_second_writer_of_a_run_folder_exits_2_at_once(tmp_path, holder, capsys, argv):
    run = tmp_path / "run"
    (run / "config.json").write_text("{}")
    start = time.perf_counter()
    rc = main(["train", *[a.format(run=run) for a in argv], "--no-progress"])
    elapsed = time.perf_counter() - start
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err.count("\n") == 0, err
    assert "in use by another run" in err and f"pid {holder.proc.pid}" in err
    assert socket.gethostname() in err
    assert elapsed < 5.0                        # refused before any work
    assert (run / LOCK_NAME).exists()           # the holder's lock is left alone
    holder.close()
    assert not (run / LOCK_NAME).exists()       # released on exit


def test_stale_lock_of_a_dead_process_is_taken_over_and_reported(tmp_path, capsys):
    run = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    dead = int(proc.stdout)
    run.mkdir()
    (run / LOCK_NAME).write_text(json.dumps({"pid": dead, "host": socket.gethostname(),
                                             "started": "2024-01-01T00:00:00"}))
    assert main(["train", "--out", str(run), *TINY_ARGS]) == 0
    err = capsys.readouterr().err
    assert "stale lock" in err and f"pid {dead}" in err and "no longer running" in err
    assert not (run / LOCK_NAME).exists()


def test_lock_is_reentrant_in_a_process_and_exclusive_across(tmp_path):
    folder = tmp_path / "r"
    with RunLock(folder) as outer:
        with RunLock(folder):
            assert is_locked_by_me(folder)
        assert is_locked_by_me(folder) and (folder / LOCK_NAME).exists()
        info = json.loads((folder / LOCK_NAME).read_text())
        assert info["pid"] == os.getpid() and info["host"] == socket.gethostname()
        assert outer.stale is None
        code = (f"from suspensionlab.common.lock import RunLock; RunLock({str(folder)!r})"
                ".acquire()")
        other = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                               env={**os.environ, "PYTHONPATH": str(SRC)})
        assert other.returncode != 0 and "in use by another run" in other.stderr
    assert not is_locked_by_me(folder) and not (folder / LOCK_NAME).exists()


def test_flipped_byte_resumes_from_previous_checkpoint(tmp_path, capsys):
    run = tmp_path / "run"
    assert main(["train", "--out", str(run), *TINY_ARGS]) == 0
    current, prev = run / "checkpoint.pt", run / "checkpoint.prev.pt"
    assert load_checkpoint(current)["episode"] == 2 and load_checkpoint(prev)["episode"] == 1
    data = bytearray(current.read_bytes())
    weights = load_checkpoint(current)["agent"]["actor"]
    stored = next(iter(weights.values())).numpy().tobytes()
    at = bytes(data).find(stored[:32])           # the actor's first tensor, stored raw
    assert at > 0
    data[at + 5] ^= 0x01                         # one flipped bit
    current.write_bytes(bytes(data))
    capsys.readouterr()
    assert main(["train", "--resume", str(run), "--episodes", "3", "--no-progress"]) == 0
    captured = capsys.readouterr()
    assert "resuming from the previous checkpoint" in captured.err
    assert "checkpoint.pt" in captured.err and "episode 1" in captured.err
    assert "at episode 1 of 3" in captured.out
    assert load_checkpoint(current)["episode"] == 3
    assert load_checkpoint(prev)["episode"] == 2  # the rejected file never became the fallback
    assert (run / "checkpoint.pt.rejected").exists()


def test_newest_valid_checkpoint_and_both_damaged(tmp_path):
    path = tmp_path / "c.pt"
    save_checkpoint(path, {"episode": 1})
    save_checkpoint(path, {"episode": 2})
    state, used, rejected = load_newest_checkpoint(path)
    assert state["episode"] == 2 and used == path and rejected == []
    path.write_bytes(path.read_bytes()[:100])
    state, used, rejected = load_newest_checkpoint(path, set_aside=False)
    assert state["episode"] == 1 and used == previous_path(path) and len(rejected) == 1
    previous_path(path).write_bytes(b"junk")
    with pytest.raises(InputError, match=r"no valid checkpoint: .*c\.pt.*; .*c\.prev\.pt"):
        load_newest_checkpoint(path)
    assert load_newest_checkpoint(tmp_path / "none.pt") is None


def test_full_disk_during_checkpoint_exits_2_and_keeps_the_last(tmp_path, monkeypatch, capsys):
    run = tmp_path / "run"
    calls = []
    real = ckpt.atomic_write_bytes

    def flaky(path, data):
        calls.append(path)
        if len(calls) == 2:
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return real(path, data)

    monkeypatch.setattr(ckpt, "atomic_write_bytes", flaky)
    assert main(["train", "--out", str(run), *TINY_ARGS]) == 2
    err = capsys.readouterr().err.strip()
    assert err.splitlines()[-1].startswith("suspensionlab train: error: ")
    assert "No space left on device" in err and "Traceback" not in err
    assert load_checkpoint(run / "checkpoint.pt")["episode"] == 1
    assert not (run / LOCK_NAME).exists()


# ---------------------------------------------------------------- control files, not followed
@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """A finished 2-episode DDPG run (checkpoint.pt at episode 2, checkpoint.prev.pt at 1),
    made once; each test resumes a copy of it."""
    run = tmp_path_factory.mktemp("tiny") / "run"
    assert main(["train", "--out", str(run), *TINY_ARGS]) == 0
    return run


@pytest.fixture
def run_copy(tiny_run, tmp_path):
    import shutil

    run = tmp_path / "run"
    shutil.copytree(tiny_run, run, symlinks=True)
    return run


def _resume(run, capsys, episodes="3"):
    capsys.readouterr()
    rc = main(["train", "--resume", str(run), "--episodes", episodes, "--no-progress"])
    return rc, capsys.readouterr()


def _special(kind, path):
    """Make `path` a symlink to a user's file, a hard link to it, a named pipe or a folder;
    the user's file (or None)."""
    user = path.parent.parent / "user_notes.txt"
    user.write_text("precious\n")
    if kind == "symlink":
        path.symlink_to(user)
    elif kind == "hardlink":
        os.link(user, path)
    elif kind == "fifo":
        os.mkfifo(path)
    else:
        path.mkdir()
    return user


@pytest.mark.parametrize("kind", ["symlink", "hardlink", "fifo", "folder"])
def test_a_lock_file_that_is_not_the_tools_own_is_refused_and_left_alone(tmp_path, kind):
    folder = tmp_path / "r"
    folder.mkdir()
    user = _special(kind, folder / LOCK_NAME)
    with pytest.raises(InputError, match=r"lock file .*\.lock is a"):
        RunLock(folder, create=False, field="--resume").acquire()
    assert not is_locked_by_me(folder)
    assert user.read_text() == "precious\n"                 # nothing written through it
    assert os.path.lexists(folder / LOCK_NAME)              # nothing removed
    if kind == "symlink":
        assert (folder / LOCK_NAME).is_symlink()


def test_resume_with_a_symlinked_lock_exits_2_and_writes_nothing_through_it(tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    (run / "config.json").write_text("not json")
    user = _special("symlink", run / LOCK_NAME)
    rc = main(["train", "--resume", str(run), "--no-progress"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err.count("\n") == 0 and "is a symlink" in err, err
    assert user.read_text() == "precious\n"
    assert (run / LOCK_NAME).is_symlink() and os.readlink(run / LOCK_NAME) == str(user)


def test_release_removes_only_the_file_it_locked(tmp_path):
    folder = tmp_path / "r"
    lock = RunLock(folder).acquire()
    (folder / LOCK_NAME).unlink()                           # someone put another file there
    (folder / LOCK_NAME).write_text("someone else's")
    lock.release()
    assert (folder / LOCK_NAME).read_text() == "someone else's"


def test_resume_removes_only_its_own_temp_files(run_copy, capsys):
    run = run_copy
    user = run.parent / "user.txt"
    user.write_text("keep")
    own = ["checkpoint.pt.a1b2c3d4.tmp", "log.csv.zz_9x8y7.tmp",
           "checkpoint.prev.pt.link.tmp"]
    for name in own:
        (run / name).write_bytes(b"partial")
    keep = {"notes.tmp": b"my notes", "checkpoint.pt.tmp": b"not of the form",
            "other.json.a1b2c3d4.tmp": b"not a file the trainer writes"}
    for name, data in keep.items():
        (run / name).write_bytes(data)
    (run / "link.a1b2c3d4.tmp").symlink_to(user)
    (run / "log.csv.qwertyui.tmp").symlink_to(user)          # own name, but a symlink
    rc, captured = _resume(run, capsys)
    assert rc == 0, captured.err
    for name, data in keep.items():
        assert (run / name).read_bytes() == data
    assert (run / "link.a1b2c3d4.tmp").is_symlink() and (run / "log.csv.qwertyui.tmp").is_symlink()
    assert user.read_text() == "keep"
    assert not any((run / name).exists() for name in own)


@pytest.mark.parametrize("kind", ["fifo", "folder"])
def test_a_checkpoint_that_is_a_fifo_or_folder_falls_back_to_the_previous(run_copy, capsys,
                                                                         kind):
    run = run_copy
    (run / "checkpoint.pt").unlink()
    _special(kind, run / "checkpoint.pt")
    rc, captured = _resume(run, capsys)
    assert rc == 0, captured.err
    notice = [line for line in captured.err.splitlines() if line.startswith("NOTICE")]
    what = "named pipe" if kind == "fifo" else "folder"
    assert len(notice) == 1 and f"is a {what}" in notice[0], captured.err
    assert "resuming from the previous checkpoint" in notice[0] and "episode 1" in notice[0]
    assert "at episode 1 of 3" in captured.out
    assert load_checkpoint(run / "checkpoint.pt")["episode"] == 3
    assert os.path.lexists(run / "checkpoint.pt.rejected")   # set aside, not deleted


def _bad_rows(state):
    state["rows"] = "[{not json"


def _bad_episode(state):
    state["episode"] = "eleven"


def _unknown_key(state):
    state["agent"]["actor"]["extra.weight"] = state["agent"]["actor"][
        next(iter(state["agent"]["actor"]))].clone()


def _bad_best_actor(state):
    state["best"]["actor"] = {"nope": state["agent"]["actor"][
        next(iter(state["agent"]["actor"]))].clone()}


@pytest.mark.parametrize("damage, field", [(_bad_rows, "'rows'"), (_bad_episode, "'episode'"),
                                           (_unknown_key, "'agent'"),
                                           (_bad_best_actor, "'best.actor'")])
def test_valid_checksum_but_wrong_content_falls_back_with_one_line(run_copy, capsys, damage,
                                                                  field):
    run = run_copy
    state = load_checkpoint(run / "checkpoint.pt")
    damage(state)
    for key in ("format", "version", "sha256"):
        state.pop(key)
    save_checkpoint(run / "checkpoint.pt", state, keep_previous=False)   # a valid digest
    load_checkpoint(run / "checkpoint.pt")
    rc, captured = _resume(run, capsys)
    assert rc == 0, captured.err
    assert "Traceback" not in captured.err
    notice = [line for line in captured.err.splitlines() if line.startswith("NOTICE")]
    assert len(notice) == 1, captured.err
    assert "checkpoint.pt" in notice[0] and f"field {field}" in notice[0], notice[0]
    assert "resuming from the previous checkpoint" in notice[0] and "episode 1" in notice[0]
    assert "at episode 1 of 3" in captured.out


def test_wrong_content_in_both_checkpoints_is_one_line_exit_2(run_copy, capsys):
    run = run_copy
    for path in (run / "checkpoint.pt", run / "checkpoint.prev.pt"):
        state = load_checkpoint(path)
        _bad_episode(state)
        for key in ("format", "version", "sha256"):
            state.pop(key)
        save_checkpoint(path, state, keep_previous=False)
    rc, captured = _resume(run, capsys)
    err = captured.err.strip()
    assert rc == 2 and err.count("\n") == 0 and "Traceback" not in err, err
    assert "no valid checkpoint" in err and "field 'episode'" in err


def test_apg_checkpoint_with_wrong_content_falls_back(tmp_path):
    from suspensionlab.agents.apg.config import preset
    from suspensionlab.agents.apg.trainer import APGTrainer

    tiny = dict(steps=40, roads=2, iterations=4, validation_roads=2, validate_every=2,
                checkpoint_every=2, observation="state", hidden=(8,))
    run = tmp_path / "apg"
    APGTrainer(preset("apg-preview", **tiny), run, progress=False).train()
    state = load_checkpoint(run / "checkpoint.pt")
    assert state["iteration"] == 4
    state["actor"]["extra"] = state["actor"][next(iter(state["actor"]))].clone()
    for key in ("format", "version", "sha256"):
        state.pop(key)
    save_checkpoint(run / "checkpoint.pt", state, keep_previous=False)
    (run / "notes.tmp").write_text("mine")
    resumed = APGTrainer.resume(run, progress=False)
    assert resumed.iteration == 2
    assert "field 'actor'" in resumed.resume_notice and "checkpoint.pt" in resumed.resume_notice
    assert (run / "notes.tmp").read_text() == "mine"


def test_resume_rewrites_a_best_policy_newer_than_the_checkpoint(run_copy, capsys):
    """A kill after a validation wrote best_policy.safetensors but before its checkpoint:
    the resume makes the file the checkpoint's best actor again (file, checkpoint and
    summary agree)."""
    from suspensionlab.agents.ddpg.trainer import BEST_POLICY_FILE, Trainer
    from suspensionlab.controllers.policy import load_policy_file

    best = run_copy / BEST_POLICY_FILE
    kept = load_policy_file(best)
    newer = load_policy_file(best)
    newer.weights[0][:] += 1.0                  # as a later validation's actor
    newer.save(best, {"episode": "99"})
    trainer = Trainer.resume(run_copy, progress=False, tensorboard=False)
    back = load_policy_file(best)
    assert all((a == b).all() for a, b in zip(back.weights, kept.weights, strict=True))
    from safetensors import safe_open

    with safe_open(str(best), framework="np") as fh:
        assert fh.metadata()["episode"] == str(trainer.best_episode)
    from suspensionlab.agents.ddpg import best as best_files

    assert best_files.summary_sha(run_copy) == hashlib.sha256(best.read_bytes()).hexdigest()


# ------------------------------------------------------- a run from a larger machine
@pytest.fixture
def torch_threads():
    """The process's torch thread count, put back after the test."""
    import torch

    before = torch.get_num_threads()
    yield torch
    torch.set_num_threads(before)


def test_resumed_ddpg_run_with_more_threads_than_cores_is_capped_with_one_warning(
        tmp_path, capsys, torch_threads):
    from suspensionlab.agents.ddpg.presets import preset
    from suspensionlab.agents.ddpg.trainer import Trainer
    from suspensionlab.common.limits import machine_cores

    cores = machine_cores()
    run = tmp_path / "run"
    tiny = dict(seed=1, episodes=2, steps=50, buffer_size=500, batch_size=16,
                learning_starts=16, validate_every=1, checkpoint_every=1, validation_roads=1)
    Trainer(preset("paper", **tiny, torch_threads=cores + 3), run, progress=False,
            tensorboard=False).train()                  # as a run made on a larger machine
    rc, cap = _resume(run, capsys)
    warnings = [line for line in cap.err.splitlines() if line.startswith("WARNING:")]
    assert rc == 0, cap.err
    assert len(warnings) == 1 and f"torch_threads = {cores + 3}" in warnings[0], cap.err
    assert f"uses {cores} threads" in warnings[0] and "config.json" in warnings[0]
    assert torch_threads.get_num_threads() == cores
    assert load_checkpoint(run / "checkpoint.pt")["episode"] == 3
    assert json.loads((run / "config.json").read_text())["torch_threads"] == cores + 3


def test_resumed_apg_run_with_more_threads_than_cores_is_capped_with_one_warning(
        tmp_path, torch_threads):
    from suspensionlab.agents.apg.config import preset
    from suspensionlab.agents.apg.trainer import APGTrainer
    from suspensionlab.common.limits import machine_cores, threads_warning

    cores = machine_cores()
    tiny = dict(steps=40, roads=2, iterations=2, validation_roads=2, validate_every=2,
                checkpoint_every=2, observation="state", hidden=(8,), torch_threads=cores + 1)
    run = tmp_path / "apg"
    APGTrainer(preset("apg-preview", **tiny), run, progress=False).train()
    resumed = APGTrainer.resume(run, progress=False)
    assert resumed.iteration == 2 and torch_threads.get_num_threads() == cores
    assert f"torch_threads = {cores + 1}" in resumed.resume_warning
    assert "\n" not in resumed.resume_warning
    assert threads_warning(cores, "torch_threads") is None      # none where they fit
