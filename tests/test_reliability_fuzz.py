"""Fuzz the input parsers: any input gives a result or an `InputError`, never another
exception (road specs, CSV profiles, ``--set`` items, config.json contents).

150 examples each by default, the same 150 on every run (derandomized: a failure in the
suite is one anyone can repeat, never a draw of the day); ``SUSPENSIONLAB_FUZZ_EXAMPLES=5000``
for a deeper run, which draws new examples each time."""

import dataclasses
import json
import os
import tempfile

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from suspensionlab.agents.ddpg.presets import DDPGConfig, preset
from suspensionlab.commands.train import parse_set
from suspensionlab.common.validation import InputError
from suspensionlab.roads.measured import load_csv
from suspensionlab.roads.presets import road_from_spec
from suspensionlab.roads.profile import RoadProfile

_DEEP = os.environ.get("SUSPENSIONLAB_FUZZ_EXAMPLES")
FUZZ = settings(max_examples=int(_DEEP or "150"), derandomize=_DEEP is None,
                deadline=None, suppress_health_check=[HealthCheck.too_slow])

_numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-10**30, 10**30).map(str),
    st.sampled_from(["1e300", "-1e300", "nan", "inf", "1_0", "0x10", "1e-320", "", " "]))
_kinds = st.sampled_from(["iso", "ISO", "paper", "hump", "multihump", "bump", "pothole",
                          "step", "csv", "x", ""])


@FUZZ
@given(st.one_of(
    st.text(max_size=30),
    st.tuples(_kinds, st.sampled_from([":", "", " : "]),
              st.one_of(_numbers, st.text(max_size=8),
                        st.sampled_from(list("ABCDEFGHIJ") + ["e", " c ", "AA"])))
    .map("".join),
    st.integers(), st.none(), st.binary(max_size=8)))
def test_road_spec_parser(spec):
    try:
        road = road_from_spec(spec, np.random.default_rng(0), length=30.0)
    except InputError:
        return
    except FileNotFoundError:
        assert isinstance(spec, str) and spec.partition(":")[0].strip().lower() == "csv"
        return
    assert isinstance(road, RoadProfile)
    assert np.isfinite(road.height).all() and np.abs(road.height).max() < 1e3


_cell = st.one_of(_numbers, st.text(max_size=6),
                  st.sampled_from(["distance", "height", "Distance [m]", "height (m)", "#",
                                   "# note", '"1"', "1e300"]))
_row = st.lists(_cell, min_size=0, max_size=4).map(",".join)
_csv_text = st.one_of(
    st.lists(_row, max_size=8).map("\n".join),
    st.lists(st.tuples(st.floats(-1e6, 1e6), st.floats(-1e3, 1e3)), max_size=6)
    .map(lambda rows: "\n".join(f"{d!r},{z!r}" for d, z in rows)),
    st.text(max_size=60))


@FUZZ
@given(st.one_of(_csv_text.map(lambda t: t.encode("utf-8")), st.binary(max_size=60)))
def test_csv_loader(data):
    fd, name = tempfile.mkstemp(suffix=".csv")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        try:
            road = load_csv(name)
        except InputError:
            return
        assert isinstance(road, RoadProfile) and road.distance.size >= 2
        assert np.all(np.diff(road.distance) > 0) and np.abs(road.height).max() <= 100.0
    finally:
        os.unlink(name)


_field_names = [f.name for f in dataclasses.fields(DDPGConfig)]
_literals = st.one_of(
    _numbers, st.text(max_size=12),
    st.sampled_from(["true", "False", "None", "[16, 16]", "[]", "[[1, 0.5]]", "((1, 0.5),)",
                     "[1, 'a']", "{1: 2}", "{1, 2}", "b'x'", "1j", "...", "[" * 200, "(" * 500,
                     "[1.5, 2]", "[[1, 0.5], [0, 1]]", "-0", "1e4", "10**9"]),
    st.recursive(st.one_of(st.integers(-5, 10**6), st.floats(), st.booleans(), st.none(),
                           st.text(max_size=3)),
                 lambda inner: st.lists(inner, max_size=3) | st.tuples(inner, inner),
                 max_leaves=6).map(repr))
_set_items = st.lists(
    st.one_of(st.tuples(st.sampled_from(_field_names), st.just("="), _literals).map("".join),
              st.text(max_size=20)),
    max_size=4)


@FUZZ
@given(_set_items)
def test_set_parser(items):
    try:
        config = preset("paper", **parse_set(items))
    except InputError:
        return
    assert isinstance(config, DDPGConfig)
    for name in ("steps", "envs", "batch_size", "buffer_size", "seed"):
        assert type(getattr(config, name)) is int
    assert isinstance(config.save_replay, bool)


_json = st.recursive(st.one_of(st.none(), st.booleans(), st.integers(-10, 10**7),
                               st.floats(allow_nan=False), st.text(max_size=4)),
                     lambda inner: st.lists(inner, max_size=3)
                     | st.dictionaries(st.text(max_size=3), inner, max_size=2), max_leaves=6)


@FUZZ
@given(st.one_of(st.dictionaries(st.sampled_from(_field_names), _json, max_size=5), _json))
def test_config_json(data):
    text = json.dumps(data)
    try:
        config = DDPGConfig.from_dict(json.loads(text), source="run/config.json")
    except InputError as exc:
        assert str(exc).startswith("run/config.json: ")
        return
    assert DDPGConfig.from_dict(json.loads(config.to_json())) == config
