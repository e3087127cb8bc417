"""Fuzz every reader of a file: random bytes, and valid JSON of the right kind with one
field replaced by a value of another type. Each reader returns what it reads or raises
`InputError` (one line, naming the file); no other exception, no hang.

Readers: `common.reading.read_json`, `report`'s `load_result` (evaluation and comparison
JSON), the sweep file (TOML) and the spec a sweep folder keeps, a sweep trial's
``result.json``, the frontier's point cache, an export manifest, a policy file
(safetensors), a run's ``config.json`` (DDPG and APG) and the fields of a DDPG
checkpoint (`Trainer.load_state`). The CSV road and ``--set`` parsers are fuzzed in
``test_reliability_fuzz.py``.

Derandomized, 100 examples each by default; ``SUSPENSIONLAB_FUZZ_EXAMPLES=5000`` for a
deeper run.
"""

from __future__ import annotations

import copy
import json
import os
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from suspensionlab.common.validation import InputError

FUZZ = settings(max_examples=int(os.environ.get("SUSPENSIONLAB_FUZZ_EXAMPLES", "100")),
                deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow,
                                       HealthCheck.function_scoped_fixture])

_json = st.recursive(st.one_of(st.none(), st.booleans(), st.integers(-10, 10**19),
                               st.floats(allow_nan=True, allow_infinity=True),
                               st.text(max_size=6)),
                     lambda inner: st.lists(inner, max_size=3)
                     | st.dictionaries(st.text(max_size=4), inner, max_size=3), max_leaves=8)


def _paths(doc, prefix=()):
    """Every path into a JSON document (keys and list indices)."""
    yield prefix
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from _paths(v, (*prefix, i))


def _mutated(doc, data):
    """`doc` with the value at one drawn path replaced by a drawn JSON value."""
    paths = [p for p in _paths(doc) if p]
    path = data.draw(st.sampled_from(paths))
    out = copy.deepcopy(doc)
    node = out
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = data.draw(_json)
    return out


_SCRATCH = tempfile.TemporaryDirectory(prefix="fuzz-readers-")
"""Every example's file, in a folder of its own; removed when the tests end."""


def _write(data: bytes, name: str) -> Path:
    folder = Path(tempfile.mkdtemp(dir=_SCRATCH.name))
    path = folder / name
    path.write_bytes(data)
    return path


def _one_line(exc: InputError, path: Path) -> None:
    text = str(exc)
    assert "\n" not in text.strip(), text
    assert str(path) in text or path.name in text, text


def _doc(text: str, data) -> bytes:
    return json.dumps(_mutated(json.loads(text), data)).encode()


KINDS = st.sampled_from(["bytes", "json"])


def _content(kind: str, data, valid: str) -> bytes:
    """Random bytes, or the valid document with one field of another type."""
    return data.draw(st.binary(max_size=200)) if kind == "bytes" else _doc(valid, data)


# ---- common.reading --------------------------------------------------------------------

@FUZZ
@given(st.one_of(st.binary(max_size=300), _json.map(lambda d: json.dumps(d).encode()),
                 st.integers(1, 3000).map(lambda n: b"[" * n + b"]" * n)))
def test_read_json(data):
    from suspensionlab.common.reading import MAX_JSON_DEPTH, read_json
    from suspensionlab.common.schema import depth

    path = _write(data, "x.json")
    try:
        doc = read_json(path, "a JSON file")
    except InputError as exc:
        _one_line(exc, path)
        return
    assert depth(doc) <= MAX_JSON_DEPTH


# ---- report inputs ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def results():
    from test_reliability_audit import COMP, EVAL

    return json.dumps(EVAL), json.dumps(COMP)


@FUZZ
@given(kind=KINDS, data=st.data(), which=st.sampled_from([0, 1]))
def test_report_inputs(results, kind, data, which):
    from suspensionlab.evaluation.html_report import load_result, render

    path = _write(_content(kind, data, results[which]), "result.json")
    try:
        src = load_result(path)
    except InputError as exc:
        _one_line(exc, path)
        return
    assert "<!DOCTYPE html>" in render([src])    # what passed the schema renders


# ---- sweep files -----------------------------------------------------------------------

_SWEEP = """[sweep]
name = "x"
trainer = "ddpg"
preset = "fast"
[space]
seed = [0, 1]
[evaluation]
k = 2
select = "iso_E.mean_abs_v_b"
"""


@FUZZ
@given(st.one_of(st.binary(max_size=200), st.text(max_size=200).map(str.encode),
                 st.lists(st.sampled_from(_SWEEP.splitlines(keepends=True)), max_size=12)
                 .map(lambda lines: "".join(lines).encode())))
def test_sweep_file(data):
    from suspensionlab.sweep.spec import SweepSpec, load_spec

    path = _write(data, "s.toml")
    try:
        spec = load_spec(path)
    except InputError as exc:
        _one_line(exc, path)
        return
    assert isinstance(spec, SweepSpec)


@pytest.fixture(scope="module")
def saved_spec():
    from suspensionlab.sweep.spec import parse_spec

    return parse_spec({"space": {"seed": [0, 1], "actor_lr": [1e-4]},
                       "evaluation": {"k": 2}}, "s.toml").to_json()


@FUZZ
@given(kind=KINDS, data=st.data())
def test_saved_sweep_spec(saved_spec, kind, data):
    from suspensionlab.sweep.runner import load_saved_spec
    from suspensionlab.sweep.spec import SweepSpec

    path = _write(_content(kind, data, saved_spec), "sweep.json")
    try:
        spec = load_saved_spec(path.parent)
    except InputError as exc:
        _one_line(exc, path)
        return
    assert isinstance(spec, SweepSpec)


_TRIAL = json.dumps({"key": "t0000", "group": "default", "params": {"seed": 0},
                     "metrics": {"iso_E.mean_abs_v_b": -30.0}, "wall_s": 1.0})


@FUZZ
@given(kind=KINDS, data=st.data())
def test_trial_result(kind, data, capsys):
    from suspensionlab.sweep.trial import stored_result

    path = _write(_content(kind, data, _TRIAL), "result.json")
    doc = stored_result(path.parent)            # None (with a NOTICE): the trial reruns
    if doc is None:
        assert "NOTICE: " in capsys.readouterr().err
    else:
        assert isinstance(doc["metrics"], dict)


# ---- the frontier's point cache, an export manifest ------------------------------------

_POINT = json.dumps({"point": {"id": "lqr_1", "family": "LQR", "param": "w=1", "horizon": None,
                               "seed": None, "source": None},
                     "k": 2, "source_sha256": None, "seconds": 1.0,
                     "scenarios": {"iso_E": {m: {"value": 1.0, "change_pct": -3.0} for m in
                                             ("mean_abs_v_b", "q3_abs_v_b", "mean_abs_a_b",
                                              "q3_abs_a_b", "sampled_mean_abs_a_b",
                                              "sampled_q3_abs_a_b")}}})


@FUZZ
@given(kind=KINDS, data=st.data())
def test_frontier_point_cache(kind, data, capsys):
    from suspensionlab.evaluation import frontier as fr

    path = _write(_content(kind, data, _POINT), "lqr_1.json")
    doc = fr._cached(path)
    if doc is None:
        assert "NOTICE: " in capsys.readouterr().err
    else:
        fr.summarise([doc])                     # what passed the check is usable


_MANIFEST = json.dumps({"format": "suspensionlab-export", "format_version": 1, "files": [
    {"path": "policy.c", "role": "c source", "bytes": 10, "sha256": "0" * 64}]})


@FUZZ
@given(kind=KINDS, data=st.data())
def test_export_manifest(kind, data):
    from suspensionlab.export import manifest

    valid = json.loads(_MANIFEST)
    valid["format"], valid["format_version"] = manifest.FORMAT, manifest.FORMAT_VERSION
    path = _write(_content(kind, data, json.dumps(valid)), "policy_manifest.json")
    try:
        doc = manifest.read(path)
    except InputError as exc:
        _one_line(exc, path)
        return
    assert isinstance(doc["files"], list)


# ---- policy files ----------------------------------------------------------------------

@pytest.fixture(scope="module")
def policy_bytes():
    from suspensionlab.controllers.policy import PRETRAINED_DIR

    return (PRETRAINED_DIR / "pretrained.safetensors").read_bytes()


@FUZZ
@given(how=st.sampled_from(["random", "truncate", "flip", "header"]), data=st.data())
def test_policy_file(policy_bytes, how, data):
    from suspensionlab.controllers.policy import MLPPolicy, load_policy_file

    raw = bytearray(policy_bytes)
    if how == "random":
        raw = bytearray(data.draw(st.binary(max_size=300)))
    elif how == "truncate":
        raw = raw[:data.draw(st.integers(0, len(raw) - 1))]
    elif how == "flip":
        i = data.draw(st.integers(0, min(len(raw), 600) - 1))   # the header and early data
        raw[i] ^= data.draw(st.integers(1, 255))
    else:
        n = int.from_bytes(raw[:8], "little")
        header = json.loads(raw[8:8 + n])
        header = _mutated(header, data)
        text = json.dumps(header).encode()
        raw = bytearray(len(text).to_bytes(8, "little") + text + raw[8 + n:])
    path = _write(bytes(raw), "p.safetensors")
    try:
        policy = load_policy_file(path)
    except InputError as exc:
        _one_line(exc, path)
        return
    assert isinstance(policy, MLPPolicy)


# ---- run configs and checkpoints -------------------------------------------------------

@FUZZ
@given(kind=KINDS, data=st.data(), apg=st.booleans())
def test_run_config(kind, data, apg):
    from suspensionlab.agents.apg.config import APGConfig
    from suspensionlab.agents.apg.config import preset as apg_preset
    from suspensionlab.agents.ddpg.presets import DDPGConfig, preset

    config = apg_preset("apg-preview") if apg else preset("fast")
    path = _write(_content(kind, data, config.to_json()), "config.json")
    cls = APGConfig if apg else DDPGConfig
    from suspensionlab.common.reading import read_json

    try:
        loaded = cls.from_dict(read_json(path, "a run's config (JSON)"), source=str(path))
    except InputError as exc:
        _one_line(exc, path)
        return
    assert isinstance(loaded, cls)


@pytest.fixture(scope="module")
def trainer_and_state():
    from suspensionlab.agents.ddpg.presets import preset
    from suspensionlab.agents.ddpg.trainer import Trainer

    config = preset("fast", envs=2, steps=20, episodes=1, buffer_size=200, batch_size=8,
                    validation_roads=1, learning_starts=1, actor_hidden=[4], critic_hidden=[4])
    trainer = Trainer(config, None, progress=False, tensorboard=False)
    return trainer, trainer.state()


_FIELDS = ("config", "episode", "env_steps", "grad_steps", "credit", "wall_s", "road_rng",
           "rows", "noise", "best")


@FUZZ
@given(name=st.sampled_from(_FIELDS), value=_json)
def test_checkpoint_fields(trainer_and_state, name, value):
    trainer, state = trainer_and_state
    bad = dict(state)
    bad[name] = value
    try:
        trainer.load_state(bad)
    except InputError as exc:
        assert "\n" not in str(exc) and (name in str(exc) or "config" in str(exc)), str(exc)
        return
    assert isinstance(trainer.episode, int) and isinstance(trainer.rows, list)
