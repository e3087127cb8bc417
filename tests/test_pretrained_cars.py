"""The shipped car policies (`pretrained-half`, `pretrained-full`): each loads by name without
torch, drives its own car only, is the file its JSON describes, met its shipping rule on every
seed, and its provenance numbers are what evaluation measures."""

import hashlib
import json
import subprocess
import sys

import pytest

from suspensionlab.common.validation import InputError
from suspensionlab.controllers.policy import PRETRAINED_DIR, load_policy
from suspensionlab.controllers.registry import make_controller
from suspensionlab.evaluation.protocols import standard_scenarios
from suspensionlab.evaluation.runner import baseline, evaluate
from suspensionlab.vehicle.registry import make_vehicle

CARS = [("half", 12, 4), ("full", 22, 8)]
"""(vehicle, observation size, action size) of each shipped car policy."""


def info(vehicle: str) -> dict:
    return json.loads((PRETRAINED_DIR / f"pretrained-{vehicle}.json").read_text())


@pytest.mark.parametrize("vehicle, n_obs, n_act", CARS)
def test_loads_by_name_without_torch(vehicle, n_obs, n_act):
    code = ("import sys, numpy as np; from suspensionlab.controllers.registry import "
            f"make_controller; p = make_controller('pretrained-{vehicle}', vehicle='{vehicle}'); "
            f"a = p.act(np.zeros((3, {n_obs}))); assert a.shape == (3, {n_act}), a.shape; "
            "assert 'torch' not in sys.modules, 'torch imported'")
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize("vehicle", [c[0] for c in CARS])
def test_is_the_file_its_json_describes(vehicle):
    doc = info(vehicle)
    data = (PRETRAINED_DIR / f"pretrained-{vehicle}.safetensors").read_bytes()
    assert hashlib.sha256(data).hexdigest() == doc["policy_sha256"]
    p = load_policy(f"pretrained-{vehicle}")
    assert p.vehicle == doc["vehicle"] == vehicle and p.observation == "state"
    assert doc["command"].startswith(f"benchmarks/apg_car_run.py --vehicle {vehicle}")
    assert doc["config"]["init_law"] == "lqr" and doc["config"]["seed"] == doc["seed"]


@pytest.mark.parametrize("vehicle", [c[0] for c in CARS])
def test_is_refused_on_another_vehicle_before_any_work(vehicle):
    with pytest.raises(InputError) as e:
        evaluate(make_controller(f"pretrained-{vehicle}"), "paper", k=1, vehicle="quarter")
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("vehicle", [c[0] for c in CARS])
def test_met_its_shipping_rule_on_every_seed(vehicle):
    """Seat a_w below every classic law's at no more RMS deflection than LQR's (standard
    protocol, K = 20): the shipped seed, the median of the five and each seed; each held-out
    set's mean inside its interval."""
    doc = info(vehicle)
    best = min(v["wk_rms_a_seat"] for v in doc["classic_laws"].values())
    lqr = doc["classic_laws"]["lqr"]["rms_deflection"]
    assert len(doc["seeds"]) >= 5
    for row in [doc["evaluation"]["mean_change_pct"], doc["median_over_seeds"],
                *doc["seeds"].values()]:
        assert row["wk_rms_a_seat"] < best and row["rms_deflection"] <= lqr
    for held in doc["held_out"]:
        lo, hi = held["wk_rms_a_seat"]["ci95"]
        assert lo <= held["wk_rms_a_seat"]["mean_change_pct"] <= hi


@pytest.mark.parametrize("vehicle", [c[0] for c in CARS])
def test_reproduces_its_check(vehicle):
    """ISO D at 20 m/s, K = 2: the % changes its JSON's `check` records, to 1e-9."""
    check = info(vehicle)["check"]
    model = make_vehicle(vehicle)
    sc = [s for s in standard_scenarios(check["k"]) if s.name == check["scenario"]]
    r = evaluate(make_controller(f"pretrained-{vehicle}", vehicle=model), "standard",
                 vehicle=model, passive=baseline("standard", vehicle=model, scenario_list=sc))
    for term, want in check["change_pct"].items():
        assert r.results[0].change[term] == pytest.approx(want, abs=1e-9), term
