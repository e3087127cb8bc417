"""Multi-file outputs are replaced as a whole: an export into a folder that holds a bundle
leaves the old bundle or the new one after an error or a SIGKILL, never a mix."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("onnx", reason="the export extra (onnx) is not installed")

from suspensionlab.cli import main  # noqa: E402
from suspensionlab.common import fileset  # noqa: E402
from suspensionlab.common.validation import InputError  # noqa: E402
from suspensionlab.controllers.policy import MLPPolicy, load_policy  # noqa: E402
from suspensionlab.export.bundle import export_policy  # noqa: E402
from suspensionlab.export.manifest import policy_path  # noqa: E402
from suspensionlab.export.verify import check_bundle  # noqa: E402

SRC = Path(__file__).resolve().parent.parent / "src"
A = "pretrained"
B = ""                                                   # policy_b's file
SHA: dict[str, str] = {}


@pytest.fixture(scope="module", autouse=True)
def policy_b(tmp_path_factory):
    """Policy B: the shipped one with other weights (another ONNX, another source sha256)."""
    global B
    p = load_policy(A)
    b = MLPPolicy([w * 0.5 for w in p.weights], p.biases, p.observation, p.activation,
                  p.output_activation, p.obs_scale, name="b")
    B = str(b.save(tmp_path_factory.mktemp("policies") / "b.safetensors"))
    SHA.clear()
    SHA.update({hashlib.sha256(policy_path(x).read_bytes()).hexdigest(): x for x in (A, B)})


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def _whole(folder: Path, name: str = "policy") -> str | None:
    """The policy whose bundle the folder's top level holds whole (each file the manifest
    lists, with its bytes and sha256), read without the tool's reader; None if not whole."""
    try:
        doc = json.loads((folder / f"{name}_manifest.json").read_text())
    except (OSError, ValueError):
        return None
    for f in doc["files"]:
        path = folder / f["path"]
        if not path.is_file() or hashlib.sha256(path.read_bytes()).hexdigest() != f["sha256"]:
            return None
    return SHA[doc["source"]["sha256"]]


def _journal(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith(".policy.export"))


@pytest.fixture
def immutable():
    """chattr +i on a file (undone at teardown); skips where attributes cannot be set."""
    if shutil.which("chattr") is None:
        pytest.skip("no chattr")
    done: list[Path] = []

    def make(path: Path) -> None:
        res = subprocess.run(["chattr", "+i", str(path)], capture_output=True, text=True)
        if res.returncode != 0:
            pytest.skip(f"cannot make a file immutable here ({res.stderr.strip()})")
        done.append(path)

    yield make
    for path in done:
        subprocess.run(["chattr", "-i", str(path)], check=False)


def test_an_immutable_manifest_leaves_the_old_bundle_whole(tmp_path, capsys, immutable):
    out = tmp_path / "bundle"
    assert main(["export", "--controller", A, "--format", "onnx", "--out", str(out),
                 "--no-verify"]) == 0
    (out / "notes.txt").write_text("mine")
    before = _snapshot(out)
    immutable(out / "policy_manifest.json")
    capsys.readouterr()
    rc = main(["export", "--controller", B, "--format", "onnx", "--out", str(out), "--no-verify"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err.count("\n") == 0 and "Traceback" not in err, err
    assert "policy_manifest.json" in err and "immutable" in err
    assert _snapshot(out) == before                     # policy A's ONNX, A's manifest
    assert _whole(out) == A and check_bundle(out).manifest["source"]["policy"] == A


@pytest.mark.parametrize("fail_at", [1, 2, 3])
def test_an_error_while_moving_in_puts_the_old_bundle_back(tmp_path, monkeypatch, fail_at):
    out = tmp_path / "bundle"
    export_policy(A, "onnx", out, verify=False)
    before = _snapshot(out)
    real, calls = os.replace, []

    def flaky(src, dst, *a, **k):
        if Path(dst).parent == out and not Path(dst).name.startswith("."):
            calls.append(dst)
            if len(calls) == fail_at:
                raise OSError(5, "Input/output error", str(dst))
        return real(src, dst, *a, **k)

    monkeypatch.setattr(fileset.os, "replace", flaky)
    with pytest.raises(OSError, match="Input/output"):
        export_policy(B, "onnx", out, verify=False)
    monkeypatch.setattr(fileset.os, "replace", real)
    assert _snapshot(out) == before and _whole(out) == A


def test_a_member_that_is_a_symlink_is_refused_and_its_target_kept(tmp_path):
    out = tmp_path / "bundle"
    export_policy(A, "onnx", out, verify=False)
    elsewhere = tmp_path / "mine.onnx"
    elsewhere.write_bytes(b"user's model")
    (out / "policy_b1.onnx").unlink()
    (out / "policy_b1.onnx").symlink_to(elsewhere)
    with pytest.raises(InputError, match="policy_b1.onnx: is a symlink"):
        export_policy(B, "onnx", out, verify=False)
    assert elsewhere.read_bytes() == b"user's model" and (out / "policy_b1.onnx").is_symlink()
    assert _journal(out) == []


def test_another_format_under_the_same_name_replaces_the_whole_bundle(tmp_path):
    out = tmp_path / "bundle"
    export_policy(A, "onnx", out, verify=False)
    (out / "notes.txt").write_text("mine")
    export_policy(A, "c", out, verify=False)
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "policy.c", "policy.h",
                                                     "policy_manifest.json"]
    (out / "policy.c").write_text("/* edited by hand */\n")     # no longer the manifest's
    export_policy(B, "onnx", out, verify=False)
    assert (out / "policy.c").read_text() == "/* edited by hand */\n"   # kept
    assert not (out / "policy.h").exists() and _whole(out) == B


def test_a_staged_export_left_by_a_kill_is_removed_and_the_old_bundle_stands(tmp_path):
    out = tmp_path / "bundle"
    export_policy(A, "onnx", out, verify=False)
    before = _snapshot(out)
    stage = out / ".policy.export.new-abc123"
    stage.mkdir()
    (stage / "policy.onnx").write_bytes(b"half")
    res = check_bundle(out)
    assert "removed the staged files" in res.recovered and _snapshot(out) == before


@pytest.mark.parametrize("damage, needle", [
    (lambda out: (out / "policy_manifest.json").write_text('{"format": '), "not valid JSON"),
    (lambda out: (out / "policy_manifest.json").write_text("[]"), "a JSON list"),
    (lambda out: (out / "policy_b1.onnx").unlink(), "policy_b1.onnx: missing"),
    (lambda out: (out / "policy.onnx").write_bytes(b"other"), "the bundle is not whole"),
])
def test_check_bundle_names_what_is_wrong(tmp_path, damage, needle):
    out = tmp_path / "bundle"
    export_policy(A, "onnx", out, verify=False)
    assert check_bundle(out).recovered is None
    damage(out)
    with pytest.raises(InputError, match=needle):
        check_bundle(out)


_CHILD = """
import os, signal, sys
from suspensionlab.export.bundle import export_policy, load_exportable
from suspensionlab.export import onnx_export  # noqa: F401  (imported before counting)
load_exportable(sys.argv[1])
kill_at, calls = int(sys.argv[3]), [0]
for name in ("open", "replace", "rename", "unlink", "link", "fsync", "rmdir", "mkdir"):
    def wrap(*a, _real=getattr(os, name), **k):
        calls[0] += 1
        if calls[0] == kill_at:         # SIGKILL just before this file-system call
            os.kill(os.getpid(), signal.SIGKILL)
        return _real(*a, **k)
    setattr(os, name, wrap)
export_policy(sys.argv[1], "onnx", sys.argv[2], verify=False)
print(calls[0], flush=True)
"""


def _export_killed_at(policy: str, out: Path, kill_at: int) -> int | None:
    """Export `policy` into `out` in a child process that SIGKILLs itself just before its
    `kill_at`-th file-system call; the number of calls if it ran to the end."""
    proc = subprocess.run([sys.executable, "-c", _CHILD, policy, str(out), str(kill_at)],
                          capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONPATH": str(SRC)})
    if proc.returncode == -signal.SIGKILL:
        return None
    assert proc.returncode == 0, proc.stderr
    return int(proc.stdout)


def test_sigkill_during_export_into_a_bundle_leaves_old_or_new(tmp_path):
    """Kill an export of the other policy into a folder with a bundle, again and again, each
    time just before a random one of its file-system calls (open, fsync, link, rename,
    unlink, mkdir, rmdir; drawn over the whole export, stratified so that every part of
    it is hit). After each kill the folder holds one whole bundle, old or new
    (`check_bundle`); before any repair, a reader that checks sha256 never finds a mix
    it would take as whole."""
    out = tmp_path / "bundle"
    export_policy(A, "onnx", out, verify=False)
    total = _export_killed_at(B, out, -1)              # the calls of one whole export
    assert total and _whole(out) == B and _journal(out) == []
    iterations = 16
    rng = np.random.default_rng(0)
    edges = np.linspace(1, total + 1, iterations + 1)
    points = sorted({int(rng.integers(int(lo), max(int(lo) + 1, int(hi))))
                     for lo, hi in zip(edges[:-1], edges[1:], strict=True)})
    outcomes: dict[str, int] = {}
    current = B
    for kill_at in points:
        other = A if current == B else B
        assert _export_killed_at(other, out, kill_at) is None
        top, journal = _whole(out), _journal(out)
        assert top is not None or journal, f"killed at call {kill_at}: a mix, no journal"
        bundle = check_bundle(out)
        got = SHA[bundle.manifest["source"]["sha256"]]
        assert _whole(out) == got and _journal(out) == []
        kind = ("old" if got == current else "new") + (", after recover"
                                                       if bundle.recovered else "")
        outcomes[kind] = outcomes.get(kind, 0) + 1
        current = got
    print(f"\nSIGKILL loop: {len(points)} kills at calls {points} of {total}: {outcomes}")
    assert len(points) >= iterations - 2 and {"old, after recover", "new, after recover"} \
        <= set(outcomes)
