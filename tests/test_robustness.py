"""The robustness protocol (`evaluation.robustness`), on a cheap subset.

Two roads of 150 steps and a grid of five conditions: passive is its own reference in
every condition (0 % everywhere) and does not feel actuator or sensor errors; a
condition's numbers are those of `simulate` with that condition's actuator, sensors and
car; the worst condition is the largest change; the JSON documents match the key
tables of docs/formats.md in both directions; the CLI rejects bad input with exit 2.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from suspensionlab import cli
from suspensionlab.actuation import ActuatorModel, SensorModel
from suspensionlab.controllers.base import Passive
from suspensionlab.controllers.registry import make_controller
from suspensionlab.evaluation.metrics import METRICS, metrics
from suspensionlab.evaluation.protocols import Scenario, robustness_scenarios
from suspensionlab.evaluation.robustness import (
    SENSOR_SEED,
    Cache,
    conditions,
    evaluate_robustness,
)
from suspensionlab.evaluation.robustness_report import (
    format_robustness,
    format_robustness_comparison,
    robustness_comparison_json,
    robustness_json,
)
from suspensionlab.roads.paper import paper_iso_road
from suspensionlab.rollout import simulate
from suspensionlab.rollout.simulate import observation_rms
from suspensionlab.vehicle import QuarterCar
from suspensionlab.vehicle.params import PAPER

REPO = Path(__file__).resolve().parents[1]
NAMES = ("nominal", "delay_20ms", "lag_5ms", "noise_3pct", "mass_+30pct")


def _small():
    roads = tuple(paper_iso_road("E", np.random.default_rng(s)) for s in (1, 2))
    sc = Scenario("iso_E", "ISO E", roads, speed=1.0, steps=150, seeds=(1, 2),
                  road_class="E")
    grid = [c for c in conditions() if c.name in NAMES]
    return [sc], grid


@pytest.fixture(scope="module")
def results():
    scs, grid = _small()
    cache = Cache()
    out = [evaluate_robustness(make_controller(n), vehicle=QuarterCar(), cache=cache,
                               scenario_list=scs, condition_list=grid)
           for n in ("passive", "skyhook")]
    return scs, grid, out


def test_grid_is_one_factor_at_a_time():
    grid = conditions()
    assert grid[0].name == "nominal"
    for c in grid[1:]:
        changed = [c.delay_s > 0, c.lag_s > 0, c.noise_fraction > 0, c.mass_change != 0,
                   c.nonlinear]
        assert sum(changed) == (1 if not c.combined else sum(changed)) and any(changed)
    assert [c.name for c in grid if c.factor == "delay"] == ["delay_10ms", "delay_20ms",
                                                             "delay_40ms"]
    assert grid[1].actuator(0.01) == ActuatorModel(delay=1)
    from suspensionlab.common.validation import InputError
    with pytest.raises(InputError, match="whole number of control steps"):
        grid[1].actuator(0.003)


def test_passive_is_zero_and_blind_to_actuator_and_sensor_errors(results):
    scs, grid, (passive, _) = results
    sc = scs[0].name
    for c in grid:
        for m in METRICS:
            v = passive.change(sc, c.name, m)
            assert v == 0.0 or math.isnan(v)
    for name in ("delay_20ms", "lag_5ms", "noise_3pct"):
        assert passive.values[sc][name] == passive.values[sc]["nominal"]
    assert passive.values[sc]["mass_+30pct"] != passive.values[sc]["nominal"]


def test_conditions_are_simulate_with_their_models(results):
    scs, grid, (_, sky) = results
    sc = scs[0]
    roads = list(sc.roads)
    kw = dict(dt=sc.dt, steps=sc.steps, speed=sc.speed, substeps=sc.substeps)
    ctrl = make_controller("skyhook")
    rec = simulate(None, roads, ctrl, actuator=ActuatorModel(delay=2), **kw)
    assert sky.values[sc.name]["delay_20ms"] == metrics(rec)
    rms = observation_rms(None, roads, "paper", **kw)
    assert sky.rms[sc.name] == pytest.approx(list(rms), rel=1e-15)
    rec = simulate(None, roads, ctrl, sensors=SensorModel.relative(0.03, rms,
                                                                   seed=SENSOR_SEED), **kw)
    assert sky.values[sc.name]["noise_3pct"] == metrics(rec)
    heavy = QuarterCar(dataclasses.replace(PAPER, m_b=PAPER.m_b * 1.3))
    rec = simulate(heavy, roads, ctrl, **kw)
    assert sky.values[sc.name]["mass_+30pct"] == metrics(rec, heavy)
    ref = metrics(simulate(heavy, roads, Passive(), **kw), heavy)
    assert sky.passive[sc.name]["mass_+30pct"] == ref
    # the change against nominal is the controller's own
    m = "mean_abs_v_b"
    v, n = sky.values[sc.name]["delay_20ms"][m], sky.values[sc.name]["nominal"][m]
    assert sky.change_vs_nominal(sc.name, "delay_20ms", m) == pytest.approx(100 * (v - n) / n)


def test_worst_is_the_largest_change(results):
    scs, grid, (_, sky) = results
    sc = scs[0].name
    for m in ("mean_abs_v_b", "rms_deflection"):
        name, v = sky.worst(sc, m)
        changes = {c.name: sky.change(sc, c.name, m) for c in grid if not c.combined}
        assert v == max(changes.values()) and changes[name] == v
    assert sky.worst(sc, "mean_abs_v_b")[0] == "delay_20ms"    # skyhook hates delay
    text = format_robustness(sky)
    assert "worst condition" in text and "delay_20ms" in text
    assert "skyhook" in format_robustness_comparison(results[2])


def _doc_keys(section: str) -> set[str]:
    """Key patterns of the first table in "## section" of docs/formats.md; a cell
    "`a.b.x`, `.y`" stands for a.b.x and a.b.y."""
    text = (REPO / "docs/formats.md").read_text(encoding="utf-8")
    m = re.search(rf"^## {re.escape(section)}\s*$(.*?)(?=^## |\Z)", text, flags=re.M | re.S)
    assert m, f"docs/formats.md has no '## {section}' section"
    keys: set[str] = set()
    for line in m.group(1).splitlines():
        if not line.startswith("| `"):
            continue
        cell = re.split(r"(?<!\\)\|", line.strip())[1]
        names = re.findall(r"`([^`]+)`", cell)
        base = names[0].rsplit(".", 1)[0]
        keys |= {base + n if n.startswith(".") else n for n in names}
    return keys


def _leaves(doc, prefix=""):
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _leaves(v, f"{prefix}.{k}" if prefix else k)
    else:
        yield prefix


def _match(path: str, pattern: str) -> bool:
    p, q = path.split("."), pattern.split(".")
    return len(p) == len(q) and all(b.startswith("<") or a == b for a, b in zip(p, q,
                                                                            strict=True))


def _check(doc: dict, patterns: set[str]) -> None:
    leaves = list(_leaves(doc))
    undocumented = [p for p in leaves if not any(_match(p, q) for q in patterns)]
    assert not undocumented, f"keys not in docs/formats.md: {undocumented[:5]}"
    unused = [q for q in patterns if not any(_match(p, q) for p in leaves)]
    assert not unused, f"docs/formats.md documents keys the JSON lacks: {unused}"


def test_json_matches_docs(results):
    _, _, (passive, sky) = results
    doc = json.loads(json.dumps(robustness_json(sky, policy="skyhook")))
    patterns = _doc_keys("Robustness JSON")
    _check(doc, patterns)
    assert doc["scenarios"]["iso_E"]["worst"]["mean_abs_v_b"]["condition"] == "delay_20ms"
    comp = json.loads(json.dumps(robustness_comparison_json([passive, sky])))
    head = {q for q in patterns if q.split(".")[0] not in ("controller", "policy",
                                                           "scenarios")}
    extra = {q for q in _doc_keys("Robustness comparison JSON")
             if not q.startswith("controllers.")}
    _check({k: v for k, v in comp.items() if k != "controllers"}, head | extra)
    assert comp["format"] == "suspensionlab-robustness-comparison"
    assert set(comp["controllers"]) == {"passive", "skyhook"}
    assert comp["controllers"]["skyhook"] == doc["scenarios"]


def test_default_road_set():
    scs = robustness_scenarios(2)
    assert [s.name for s in scs] == ["iso_E", "iso_C@20"]
    assert all(s.k == 2 and s.dt == 0.01 for s in scs)


@pytest.mark.parametrize("argv, word", [
    (["compare", "--protocol", "robustness", "--controllers", "lqr,oracle"], "causal"),
    (["evaluate", "--protocol", "robustness", "--controller", "skyhook", "--k", "0"], "--k"),
    (["compare", "--protocol", "robustness", "--k", "0"], "--k"),
])
def test_cli_bad_input_exits_2(argv, word, capsys):
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert word in err and len(err.strip().splitlines()) == 1


def test_trainer_env_field_is_validated_and_reaches_the_env():
    from suspensionlab.agents.ddpg.presets import FAST_ROBUST, DDPGConfig, preset
    from suspensionlab.agents.ddpg.trainer import make_env
    from suspensionlab.common.validation import InputError

    again = DDPGConfig.from_dict(json.loads(FAST_ROBUST.to_json()))
    assert again == FAST_ROBUST
    env = make_env(dataclasses.replace(FAST_ROBUST, envs=2))
    c = env.unwrapped.config
    assert (c.actuator_delay, c.actuator_lag) == (2, 0.005)
    assert c.sensor_noise == FAST_ROBUST.env["sensor_noise"] and len(c.sensor_noise) == 6
    for bad, word in (({"sensor_noise": -1.0}, "sensor_noise"), ({"max_steps": 5}, "env field"),
                      ({"nope": 1}, "env field"), ([1], "env")):
        with pytest.raises(InputError, match=word):
            preset("fast", env=bad)


def test_the_grid_on_a_half_car_with_the_nonlinear_plant_and_sensor_noise_per_corner():
    """The same one-factor grid on the half car: passive is 0 % in every condition; the
    mass condition scales m_s and I_y; the nonlinear condition switches the terms on at
    both axles; the noise scale has one RMS per observed channel (per corner); a
    condition's numbers are `simulate`'s with that condition's car."""
    from suspensionlab.vehicle.corner_car import HalfCar
    from suspensionlab.vehicle.nonlinear import STOPS_AND_LIFT_OFF

    scs, _ = _small()
    car = HalfCar()
    grid = [c for c in conditions(car) if c.name in ("nominal", "noise_3pct", "mass_+30pct",
                                                      "nonlinear")]
    assert len(grid) == 4
    mass = next(c for c in grid if c.factor == "mass").vehicle(car)
    assert mass.params.m_s == pytest.approx(1.3 * car.params.m_s, rel=1e-15)
    assert mass.params.I_y == pytest.approx(1.3 * car.params.I_y, rel=1e-15)
    nl = next(c for c in grid if c.factor == "nonlinear").vehicle(car)
    assert nl.params.nonlinear == STOPS_AND_LIFT_OFF and "lift_off" in nl.output_units
    cache = Cache()
    res = [evaluate_robustness(make_controller(n, vehicle=car), vehicle=car, cache=cache,
                               scenario_list=scs, condition_list=grid)
           for n in ("passive", "skyhook")]
    passive, sky = res
    for c in grid:
        assert passive.change("iso_E", c.name, "mean_abs_v_b") == 0.0
    from suspensionlab.rollout import observations

    blocks = observations.layout("paper", car.n_states, car.n_corners)
    width = max(b.stop for b in blocks.values())
    assert len(passive.rms["iso_E"]) == width and width >= 2 * car.n_corners   # per corner
    rec = simulate(nl, list(scs[0].roads), make_controller("skyhook", vehicle=car),
                   dt=scs[0].dt, steps=scs[0].steps, speed=scs[0].speed,
                   rng=np.random.default_rng((0, 0, 3)))
    assert metrics(rec, nl)["mean_abs_v_b"] == sky.values["iso_E"]["nonlinear"]["mean_abs_v_b"]
    assert sky.change("iso_E", "nominal", "mean_abs_v_b") < 0


def test_robustness_honours_the_preview_options(tmp_path, monkeypatch):
    """compare --protocol robustness with --preview-noise drives the preview controller on
    the noisy preview (its numbers move); without it, on the error-free one."""
    import suspensionlab.evaluation.robustness as rob

    scs, _ = _small()
    short = [c for c in conditions() if c.name in ("nominal", "delay_20ms")]
    monkeypatch.setattr(rob, "robustness_scenarios", lambda k, roads="test": scs)
    monkeypatch.setattr(rob, "conditions", lambda vehicle=None, combined=True: short)
    out = {}
    for key, extra in (("clean", []), ("noisy", ["--preview-noise", "0.01"])):
        path = tmp_path / f"{key}.json"
        argv = ["compare", "--protocol", "robustness", "--controllers", "preview-lqr",
                "--k", "2", "--json", str(path), *extra]
        assert cli.main(argv) == 0
        out[key] = json.loads(path.read_text())
    a, b = (json.dumps(out[k]["controllers"]) for k in ("clean", "noisy"))
    assert a != b
