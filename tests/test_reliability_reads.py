"""One reader for the tool's files (`common.reading`): pipes never block, devices and
folders are refused in one line, sizes are capped; damaged files of the tool's own are
one line or are recomputed (the frontier's point cache, a sweep's stored results)."""

from __future__ import annotations

import json
import os
import socket
import time
from pathlib import Path

import pytest

from deadline import within
from suspensionlab.cli import main
from suspensionlab.common.validation import InputError
from suspensionlab.evaluation import frontier as fr

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


@pytest.fixture
def fifo(tmp_path):
    """A named pipe nobody writes to (unblocked at teardown, should a reader wait on it)."""
    path = tmp_path / "pipe.csv"
    os.mkfifo(path)
    yield path
    try:                                        # a blocked reader gets EOF, its thread ends
        os.close(os.open(path, os.O_WRONLY | os.O_NONBLOCK))
    except OSError:
        pass


def _cli(argv, capsys, seconds=120.0):
    capsys.readouterr()
    rc = within(seconds, main, argv)
    return rc, capsys.readouterr().err.strip()


# -------------------------------------------------------------------------------- the reader
def test_reader_refuses_what_is_not_a_regular_file_at_once(tmp_path, fifo):
    from suspensionlab.common.reading import read_regular_file

    start = time.perf_counter()
    with pytest.raises(InputError, match="pipe.csv.*is a named pipe; must be a CSV file"):
        within(10, read_regular_file, fifo, "a CSV file", 1000)
    assert time.perf_counter() - start < 5
    with pytest.raises(InputError, match="is a character device"):
        read_regular_file("/dev/zero", "a TOML file", 1000)
    with pytest.raises(InputError, match="is a folder"):
        read_regular_file(tmp_path, "a JSON file", 1000)
    sock_path = tmp_path / "s"
    s = socket.socket(socket.AF_UNIX)
    try:
        s.bind(str(sock_path))
        with pytest.raises(InputError, match="is a socket"):
            read_regular_file(sock_path, "a JSON file", 1000)
    finally:
        s.close()
    with pytest.raises(FileNotFoundError):
        read_regular_file(tmp_path / "missing", "a JSON file", 1000)


def test_reader_caps_the_size_and_follows_symlinks(tmp_path):
    from suspensionlab.common.reading import read_json, read_regular_file, read_text

    big = tmp_path / "big.json"
    big.write_bytes(b"x" * 2000)
    with pytest.raises(InputError, match=r"big.json: is 2.0 KiB, more than the 1000 B read"):
        read_regular_file(big, "a JSON file", 1000)
    (tmp_path / "doc.json").write_text('{"a": 1}')
    (tmp_path / "link.json").symlink_to("doc.json")
    assert read_json(tmp_path / "link.json", "a JSON file") == {"a": 1}
    (tmp_path / "empty.json").write_text("")
    with pytest.raises(InputError, match="empty.json: empty"):
        read_json(tmp_path / "empty.json", "a JSON file")
    (tmp_path / "bad.json").write_text('{"a": ')
    with pytest.raises(InputError, match=r"bad.json: not valid JSON \(.* line 1 column 7\)"):
        read_json(tmp_path / "bad.json", "a JSON file")
    (tmp_path / "bin").write_bytes(b"\xff\xfe")
    with pytest.raises(InputError, match="not a UTF-8 text file"):
        read_text(tmp_path / "bin", "a TOML file")


# ---------------------------------------------------------------------------- user inputs
def test_road_csv_from_a_device_or_a_pipe_is_one_line(capsys, fifo):
    rc, err = _cli(["simulate", "--road", "csv:/dev/zero", "--duration", "0.1"], capsys)
    assert rc == 2 and err.count("\n") == 0 and "/dev/zero: is a character device" in err, err
    rc, err = _cli(["simulate", "--road", f"csv:{fifo}", "--duration", "0.1"], capsys)
    assert rc == 2 and err.count("\n") == 0 and "is a named pipe" in err, err


def test_sweep_file_from_a_device_or_a_pipe_is_one_line(tmp_path, capsys, fifo):
    toml = fifo.with_name("p.toml")
    os.rename(fifo, toml)
    for path, what in (("/dev/zero", "a character device"), (str(toml), "a named pipe")):
        rc, err = _cli(["sweep", path, "--out", str(tmp_path / "s")], capsys)
        assert rc == 2 and err.count("\n") == 0 and f"is {what}" in err, err
    assert not (tmp_path / "s").exists()
    os.rename(toml, fifo)


@pytest.mark.parametrize("text, needle", [
    ('{"name": "x", "trainer": ', "not valid JSON"),
    ("", "empty"),
    ('[1, 2]', "a JSON list"),
    (None, "bogus = 1: must be absent"),
    (None, "sweep.samples = 'three'"),
])
def test_resume_of_a_sweep_with_a_damaged_sweep_json_is_one_line(tmp_path, capsys, text,
                                                                  needle):
    from suspensionlab.sweep.spec import load_spec

    spec = json.loads(load_spec(EXAMPLES / "sweep_fast.toml").to_json())
    if text is None:
        if "bogus" in needle:
            spec["bogus"] = 1
        else:
            spec["samples"] = "three"
        text = json.dumps(spec)
    s = tmp_path / "s"
    s.mkdir()
    (s / "sweep.json").write_text(text)
    rc, err = _cli(["sweep", "--resume", str(s)], capsys)
    assert rc == 2 and err.count("\n") == 0 and "Traceback" not in err, err
    assert "sweep.json" in err and needle in err, err


def test_saved_sweep_spec_round_trips_and_is_read_with_its_path(tmp_path):
    from suspensionlab.sweep.runner import load_saved_spec
    from suspensionlab.sweep.spec import SweepSpec, load_spec

    for path in [EXAMPLES / "sweep_fast.toml", *sorted((EXAMPLES / "algorithms").glob("*.toml"))]:
        spec = load_spec(path)
        assert SweepSpec.from_json(spec.to_json()) == spec, path
    (tmp_path / "sweep.json").write_text("[]")
    with pytest.raises(InputError, match=rf"{tmp_path}/sweep.json: a JSON list"):
        load_saved_spec(tmp_path)


def test_run_config_that_is_a_pipe_is_one_line(tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    os.mkfifo(run / "config.json")
    try:
        rc, err = _cli(["train", "--resume", str(run), "--no-progress"], capsys)
        assert rc == 2 and err.count("\n") == 0 and "config.json: is a named pipe" in err, err
    finally:
        try:
            os.close(os.open(run / "config.json", os.O_WRONLY | os.O_NONBLOCK))
        except OSError:
            pass


# ------------------------------------------------------------------ caches of the tool's own
def _truncated(path):
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def _a_list(path):
    path.write_text("[1, 2, 3]")


def _random_bytes(path):
    path.write_bytes(os.urandom(300))


def _wrong_types(path):
    doc = json.loads(path.read_text())
    doc["k"] = "1"
    doc["scenarios"]["hump"]["mean_abs_v_b"]["value"] = "fast"
    path.write_text(json.dumps(doc))


def _wrong_cell_type(path):
    doc = json.loads(path.read_text())
    doc["scenarios"]["iso_E"] = [1, 2]
    path.write_text(json.dumps(doc))


@pytest.mark.parametrize("damage", [_truncated, _a_list, _random_bytes, _wrong_types,
                                    _wrong_cell_type])
def test_a_damaged_point_cache_is_recomputed_with_a_notice(tmp_path, capsys, damage):
    point = fr.Point("lqr_qv300", "LQR", 0.0, "q_v=300")
    first = fr.run_point(point, 1, tmp_path)
    path = tmp_path / "points" / "lqr_qv300.json"
    damage(path)
    capsys.readouterr()
    again = fr.run_point(point, 1, tmp_path)
    err = capsys.readouterr().err
    assert err.count("NOTICE") == 1 and str(path) in err and "recomputed" in err, err
    assert again["scenarios"] == first["scenarios"]
    assert json.loads(path.read_text())["scenarios"] == first["scenarios"]   # rewritten
    fr.run_point(point, 1, tmp_path)
    assert "NOTICE" not in capsys.readouterr().err                          # healed


def test_train_dir_folders_of_other_names_are_skipped(tmp_path, capsys):
    for name in ("ddpg_hX_wa0.01_s0", "ddpg_h0_wa0.01_s0_old", "ddpg_h0.25_wa0.01_s3",
                 "ddpg_h0_wa1e-2_s1"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "best_policy.safetensors").write_bytes(b"")
        (tmp_path / name / "summary.json").write_text("{}")
    points = fr.ddpg_points(tmp_path)
    assert [(p.id, p.horizon, p.param, p.seed) for p in points] == [
        ("ddpg_h0.25_wa0.01_s3", 0.25, "w_a=0.01", 3), ("ddpg_h0_wa1e-2_s1", 0.0, "w_a=0.01", 1)]
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and all(line.startswith("NOTICE") and "skipped" in line for line in err)
    assert "ddpg_hX_wa0.01_s0" in err[1] and "ddpg_h0_wa0.01_s0_old" in err[0]


def test_a_damaged_trial_result_is_run_again(tmp_path, capsys):
    from suspensionlab.sweep.trial import stored_result

    good = {"key": "t0000", "group": "default", "params": {}, "metrics": {"a.b": 1.0},
            "wall_s": 1.0}
    (tmp_path / "result.json").write_text(json.dumps(good))
    assert stored_result(tmp_path) == good
    for text in ("{", "[]", json.dumps({**good, "metrics": {"a.b": "x"}})):
        (tmp_path / "result.json").write_text(text)
        assert stored_result(tmp_path) is None
        assert "NOTICE" in capsys.readouterr().err
    assert stored_result(tmp_path / "none") is None


def test_an_oracle_cache_path_that_is_a_pipe_does_not_block(tmp_path):
    import numpy as np

    from suspensionlab.agents.oracle import OracleConfig, oracle_sequences
    from suspensionlab.agents.oracle.cache import cache_path
    from suspensionlab.roads import paper_hump_road
    from suspensionlab.rollout.simulate import road_inputs
    from suspensionlab.vehicle.params import PAPER

    zr = road_inputs([paper_hump_road((0.1,))] * 2, 1.0, 0.01, 40)
    cfg = OracleConfig(iterations=3, restarts=1)
    path = cache_path(tmp_path, "c", np.asarray(zr, dtype=np.float64), PAPER, 0.01, 40, 1, cfg)
    os.mkfifo(path)
    try:
        res, cached = within(120, oracle_sequences, zr, PAPER, 0.01, 40, 1, cfg, tmp_path,
                              "c")
        assert not cached and res.actions.shape == (2, 40, 2)
    finally:
        try:
            os.close(os.open(path, os.O_WRONLY | os.O_NONBLOCK))
        except OSError:
            pass


# ------------------------------------------------------------------------ sweep --export
def test_sweep_export_writes_through_symlinks(tmp_path):
    from suspensionlab.sweep.export import export_best

    policy = tmp_path / "trial_policy.safetensors"
    policy.write_bytes(b"new policy bytes")
    summary = {"best_trial": "t0000", "name": "s", "trainer": "ddpg", "preset": "fast",
               "select": "iso_E.mean_abs_v_b", "protocol": "paper", "k": 1,
               "results": [{"key": "t0000", "group": "default", "params": {}, "metrics": {},
                            "wall_s": 1.0, "policy": str(policy)}]}
    out, real = tmp_path / "ship", tmp_path / "real"
    out.mkdir()
    real.mkdir()
    for name in ("pretrained.safetensors", "pretrained.json"):
        (real / name).write_text("old")
        (out / name).symlink_to(real / name)
    export_best(summary, out)
    assert (out / "pretrained.safetensors").is_symlink() and (out / "pretrained.json").is_symlink()
    assert (real / "pretrained.safetensors").read_bytes() == b"new policy bytes"
    assert json.loads((real / "pretrained.json").read_text())["sweep"] == "s"
    assert sorted(p.name for p in out.iterdir()) == ["pretrained.json", "pretrained.safetensors"]
