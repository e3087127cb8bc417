"""A policy and its JSON, a run folder's best policy and summary: each pair is replaced as a
whole. After an error or a SIGKILL before any file-system call of a replacement, the
folder holds the old pair or the new one (for a run folder also: a best policy with no
summary, a run under way), never one file beside the other's partner."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import time
import traceback
from pathlib import Path
from types import SimpleNamespace

import pytest

from suspensionlab.agents.ddpg import best
from suspensionlab.common import fileset
from suspensionlab.common.validation import InputError
from suspensionlab.controllers import policy_pair
from suspensionlab.controllers.policy import MLPPolicy, load_policy

KILLED_CALLS = ("open", "replace", "rename", "unlink", "link", "fsync", "rmdir", "mkdir")
"""The file-system calls a child is killed before (as in test_reliability_bundles)."""


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _policy(scale: float, name: str) -> MLPPolicy:
    p = load_policy("pretrained")
    return MLPPolicy([w * scale for w in p.weights], p.biases, p.observation, p.activation,
                     p.output_activation, p.obs_scale, name=name)


A, B = _policy(1.0, "a"), _policy(0.5, "b")


def _killed_at(write, kill_at: int) -> int | None:
    """Run `write()` in a forked child that SIGKILLs itself just before its `kill_at`-th
    file-system call (`KILLED_CALLS`); the number of calls if it ran to the end, None if it
    was killed. (A fork, not a new interpreter: each kill costs milliseconds, so every
    call of a replacement can be a kill point.)"""
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:                                            # the child: never returns
        code = 1
        try:
            os.close(r)
            calls = [0]

            def counted(real):
                def wrap(*a, **k):
                    calls[0] += 1
                    if calls[0] == kill_at:
                        os.kill(os.getpid(), signal.SIGKILL)
                    return real(*a, **k)
                return wrap

            for name in KILLED_CALLS:
                setattr(os, name, counted(getattr(os, name)))
            write()
            os.write(w, str(calls[0]).encode())
            code = 0
        except BaseException:
            traceback.print_exc()
        finally:
            os._exit(code)
    os.close(w)
    deadline = time.monotonic() + 60
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        if time.monotonic() > deadline:                     # a hang is a failure
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            pytest.fail(f"the child killed at call {kill_at} hung")
        time.sleep(0.002)
    with os.fdopen(r, "rb") as fh:
        out = fh.read()
    if os.WIFSIGNALED(status):
        assert os.WTERMSIG(status) == signal.SIGKILL
        return None
    assert os.WEXITSTATUS(status) == 0, f"the child failed (kill at {kill_at})"
    return int(out)


def _journal(folder: Path, tag: str) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith(f".{tag}."))


def _kill_everywhere(folder: Path, tag: str, writers: dict, state, recover) -> dict:
    """Replace the pair in `folder` again and again, killing the writer before each of its
    file-system calls in turn (every one of them, alternating old and new). After each
    kill `state(folder)` (which pair the folder holds, None for a mix) is checked, with a
    journal allowed only where it is not whole; `recover` must then leave a whole pair
    and no journal. Returns how often each outcome was seen."""
    writers["b"]()
    total = _killed_at(writers["a"], -1)                # the calls of one whole replacement
    assert total and state(folder) == "a" and _journal(folder, tag) == []
    outcomes: dict[str, int] = {}
    current = "a"
    for kill_at in range(1, total + 1):
        other = "b" if current == "a" else "a"
        assert _killed_at(writers[other], kill_at) is None, f"not killed at call {kill_at}"
        top = state(folder)
        assert top is not None, f"killed at call {kill_at} of {total}: a mix"
        if top == "partial":
            assert _journal(folder, tag), f"killed at call {kill_at}: a part, no journal"
        note = recover(folder)
        got = state(folder)
        assert got in (current, other, "under way") and _journal(folder, tag) == [], \
            (kill_at, got, _journal(folder, tag))
        kind = {current: "old", other: "new"}.get(got, got) + (", after recover" if note
                                                              else "")
        outcomes[kind] = outcomes.get(kind, 0) + 1
        current = got if got in ("a", "b") else current
    print(f"\nSIGKILL before each of {total} calls: {outcomes}")
    assert any(k.startswith("old") for k in outcomes) and any(k.startswith("new")
                                                              for k in outcomes)
    assert any(k.endswith("after recover") for k in outcomes)
    return outcomes


# ---------------------------------------------------------------------- the export pairs
def _pair_state(folder: Path, name: str, ids: dict[str, str]) -> str | None:
    """Which policy ("a", "b") the pair in `folder` is, whole (the JSON's policy_sha256 is
    the policy file's); "partial" for a policy without its JSON; None for a mix."""
    policy_file, json_file = (folder / n for n in policy_pair.pair_names(name))
    if not json_file.exists():
        return "partial"                    # the JSON goes first and comes back last
    doc = json.loads(json_file.read_text())
    if not policy_file.is_file() or _sha(policy_file.read_bytes()) != doc["policy_sha256"]:
        return None
    return ids.get(doc["policy_sha256"])


def _sweep_writer(out: Path, tmp: Path, tag: str):
    from suspensionlab.sweep.export import export_best

    src = tmp / f"trial_{tag}.safetensors"
    (A if tag == "a" else B).save(src)
    summary = {"best_trial": "t0000", "name": f"sweep_{tag}", "trainer": "ddpg",
               "preset": "fast", "select": "iso_E.mean_abs_v_b", "protocol": "paper", "k": 1,
               "results": [{"key": "t0000", "group": "default", "params": {}, "metrics": {},
                            "wall_s": 1.0, "policy": str(src)}]}
    return lambda: export_best(summary, out)


def _ddpg_writer(out: Path, tmp: Path, tag: str):
    from suspensionlab.agents.ddpg.export import write_pretrained
    from suspensionlab.agents.ddpg.presets import preset

    trainer = SimpleNamespace(config=preset("fast", seed=1 if tag == "a" else 2),
                              env_config=SimpleNamespace(observation="paper"))
    result = SimpleNamespace(wall_s=1.0, stopped_by="episodes", episodes=3, env_steps=300,
                             grad_steps=200, best_episode=2, best_score=1.0,
                             best_metrics={}, policy=A if tag == "a" else B)
    evaluation = {"roads": 2, "velocity_pct": -1.0, "acceleration_pct": -2.0}
    return lambda: write_pretrained(trainer, result, out, evaluation, command="test")


def _apg_writer(out: Path, tmp: Path, tag: str):
    from suspensionlab.agents.apg.config import preset
    from suspensionlab.agents.apg.export import policy_bytes, write_pretrained_preview

    config = preset("apg-preview", seed=1 if tag == "a" else 2)
    trainer = SimpleNamespace(config=config, run_dir=None,
                              metadata=lambda: {"trainer": "apg", "seed": str(config.seed)})
    result = SimpleNamespace(iterations=4, stopped_by="iterations", wall_s=1.0, cpu_s=1.0,
                             best_iteration=2, best_score=1.0, best_change={},
                             policy=A if tag == "a" else B)
    data = policy_bytes(trainer, result, "test")
    return lambda: write_pretrained_preview(trainer, result, out, data, {"roads": 2}, "test")


@pytest.mark.parametrize("writer, name", [(_sweep_writer, "pretrained"),
                                          (_ddpg_writer, "pretrained"),
                                          (_apg_writer, "pretrained-preview")],
                         ids=["sweep --export", "train --export (DDPG)",
                              "train --export (APG)"])
def test_sigkill_during_an_export_pair_leaves_old_or_new(tmp_path, writer, name):
    out = tmp_path / "ship"
    writers = {t: writer(out, tmp_path, t) for t in ("a", "b")}
    ids: dict[str, str] = {}
    for t in ("a", "b"):                                # each policy's sha256, as written
        writers[t]()
        ids[json.loads((out / f"{name}.json").read_text())["policy_sha256"]] = t
    assert len(ids) == 2
    (out / "notes.txt").write_text("mine")
    _kill_everywhere(out, policy_pair.pair_tag(name), writers,
                     lambda f: _pair_state(f, name, ids),
                     lambda f: policy_pair.recover(f, name))
    assert (out / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in out.iterdir()) == sorted(
        ["notes.txt", *policy_pair.pair_names(name)])


def test_an_error_while_moving_in_puts_the_old_pair_back(tmp_path, monkeypatch):
    out = tmp_path / "ship"
    policy_pair.write_policy_pair(out, "pretrained", A.to_bytes(), {"tag": "a"})
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    real, failed = os.replace, []

    def flaky(src, dst, *a, **k):             # the new JSON's move in fails, once
        if Path(dst).name == "pretrained.json" and not failed:
            failed.append(dst)
            raise OSError(5, "Input/output error", str(dst))
        return real(src, dst, *a, **k)

    monkeypatch.setattr(fileset.os, "replace", flaky)
    with pytest.raises(OSError, match="Input/output"):
        policy_pair.write_policy_pair(out, "pretrained", B.to_bytes(), {"tag": "b"})
    monkeypatch.setattr(fileset.os, "replace", real)
    assert failed and {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_a_pair_is_written_through_symlinks_into_one_folder(tmp_path):
    out, real = tmp_path / "ship", tmp_path / "real"
    out.mkdir()
    real.mkdir()
    for n in policy_pair.pair_names("pretrained"):
        (real / ("my_" + n)).write_text("old")
        (out / n).symlink_to(real / ("my_" + n))
    info = policy_pair.write_policy_pair(out, "pretrained", A.to_bytes(), {"tag": "a"})
    assert all((out / n).is_symlink() for n in policy_pair.pair_names("pretrained"))
    assert _sha((real / "my_pretrained.safetensors").read_bytes()) == info["policy_sha256"]
    assert json.loads((real / "my_pretrained.json").read_text())["tag"] == "a"
    assert sorted(p.name for p in real.iterdir()) == ["my_pretrained.json",
                                                      "my_pretrained.safetensors"]


def test_links_into_two_folders_are_refused_before_any_write(tmp_path):
    out = tmp_path / "ship"
    out.mkdir()
    for n, where in zip(policy_pair.pair_names("pretrained"), ("x", "y"), strict=True):
        (tmp_path / where).mkdir()
        (out / n).symlink_to(tmp_path / where / n)
    with pytest.raises(InputError, match="--export = .*must lead to one folder"):
        policy_pair.check_pair(out, "pretrained", "--export")
    with pytest.raises(InputError, match="must lead to one folder"):
        policy_pair.write_policy_pair(out, "pretrained", A.to_bytes(), {})
    assert not [p for w in ("x", "y") for p in (tmp_path / w).iterdir()]
    assert sorted(p.name for p in out.iterdir()) == sorted(policy_pair.pair_names("pretrained"))


def test_a_trial_without_a_policy_takes_the_old_policy_file_with_the_old_pair(tmp_path):
    out = tmp_path / "ship"
    policy_pair.write_policy_pair(out, "pretrained", A.to_bytes(), {"tag": "a"})
    info = policy_pair.write_policy_pair(out, "pretrained", None, {"tag": "sb3"})
    assert info["policy_sha256"] is None and sorted(p.name for p in out.iterdir()) == [
        "pretrained.json"]


# ---------------------------------------------------------- a run folder's best policy
def _run_state(folder: Path, ids: dict[str, str]) -> str | None:
    """Which best policy the run folder's pair is ("a", "b": the summary describes the
    policy file), "under way" (a best policy, no summary), None for a mix or a torn file."""
    policy, summary = folder / best.BEST_POLICY_FILE, folder / best.SUMMARY_FILE
    if not policy.is_file() or _sha(policy.read_bytes()) not in ids:
        return None
    if not summary.exists():
        return "under way"
    doc = json.loads(summary.read_text())
    ok = doc[best.SHA_KEY] == _sha(policy.read_bytes())
    return ids[doc[best.SHA_KEY]] if ok else None


def test_sigkill_during_a_best_policy_update_never_leaves_a_mix(tmp_path):
    """The writes of a resumed run that goes on, finds a better actor and ends (`best`
    module: reopen, write_best, write_result), killed before each of their file-system
    calls: the folder holds a pair whose summary describes its policy, or a best policy
    with no summary (the resume then finishes the run); `best.recover` (which `resume`
    runs) leaves no journal."""
    run = tmp_path / "run"
    run.mkdir()
    (run / "log.csv").write_text("mine\n")
    mid = _policy(0.75, "mid").to_bytes()
    data = {"a": A.to_bytes({"episode": "1"}), "b": B.to_bytes({"episode": "2"})}
    ids = {_sha(v): k for k, v in data.items()} | {_sha(mid): "mid"}

    def go_on_and_end(tag: str):
        def write():
            best.reopen(run)
            best.write_best(run, mid)
            best.write_result(run, data[tag], {"stopped_by": "episodes", "tag": tag})
        return write

    outcomes = _kill_everywhere(run, best.TAG, {t: go_on_and_end(t) for t in ("a", "b")},
                                lambda f: _run_state(f, ids), best.recover)
    assert "under way" in outcomes
    assert (run / "log.csv").read_text() == "mine\n"


def test_a_better_actor_removes_a_summary_that_describes_another(tmp_path):
    run = tmp_path / "run"
    best.write_result(run, A.to_bytes(), {"stopped_by": "episodes"})
    best.write_best(run, A.to_bytes())                  # the same actor: the pair stands
    assert best.summary_sha(run) == _sha(A.to_bytes())
    best.write_best(run, B.to_bytes())
    assert not (run / best.SUMMARY_FILE).exists()
    assert _sha((run / best.BEST_POLICY_FILE).read_bytes()) == _sha(B.to_bytes())


def test_a_run_folder_pair_is_written_through_its_symlinks(tmp_path):
    run, real = tmp_path / "run", tmp_path / "real"
    run.mkdir()
    real.mkdir()
    for n in best.PAIR:
        (run / n).symlink_to(real / n)                  # dangling until written
    best.write_result(run, A.to_bytes(), {"stopped_by": "episodes"})
    assert all((run / n).is_symlink() for n in best.PAIR)
    assert best.summary_sha(run) == _sha((real / best.BEST_POLICY_FILE).read_bytes())
    best.reopen(run)                                    # the target goes, the link stays
    assert (run / best.SUMMARY_FILE).is_symlink() and not (real / best.SUMMARY_FILE).exists()
