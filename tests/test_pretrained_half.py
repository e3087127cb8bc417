"""The shipped half-car policy: loads by name without torch, drives the half car only, its
file is the one its JSON describes, it met its shipping rule, and its provenance numbers are
what evaluation measures."""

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

INFO = json.loads((PRETRAINED_DIR / "pretrained-half.json").read_text())


def test_loads_by_name_without_torch():
    code = ("import sys, numpy as np; from suspensionlab.controllers.registry import "
            "make_controller; p = make_controller('pretrained-half', vehicle='half'); "
            "a = p.act(np.zeros((3, 12))); assert a.shape == (3, 4), a.shape; "
            "assert 'torch' not in sys.modules, 'torch imported'")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_is_the_file_its_json_describes():
    data = (PRETRAINED_DIR / "pretrained-half.safetensors").read_bytes()
    assert hashlib.sha256(data).hexdigest() == INFO["policy_sha256"]
    p = load_policy("pretrained-half")
    assert p.vehicle == INFO["vehicle"] == "half" and p.observation == "state"
    assert INFO["command"].startswith("benchmarks/apg_car_run.py --vehicle half")
    assert INFO["config"]["init_law"] == "lqr" and INFO["config"]["seed"] == INFO["seed"]


def test_is_refused_on_another_vehicle_before_any_work():
    with pytest.raises(InputError) as e:
        evaluate(make_controller("pretrained-half"), "paper", k=1, vehicle="quarter")
    assert "\n" not in str(e.value)


def test_met_its_shipping_rule_on_every_seed():
    """Seat a_w below every classic law's at no more RMS deflection than LQR's (standard
    protocol, K = 20): the shipped seed and the median of the five."""
    best = min(v["wk_rms_a_seat"] for v in INFO["classic_laws"].values())
    lqr = INFO["classic_laws"]["lqr"]["rms_deflection"]
    assert len(INFO["seeds"]) >= 5
    for row in [INFO["evaluation"]["mean_change_pct"], INFO["median_over_seeds"],
                *INFO["seeds"].values()]:
        assert row["wk_rms_a_seat"] < best and row["rms_deflection"] <= lqr
    for held in INFO["held_out"]:
        lo, hi = held["wk_rms_a_seat"]["ci95"]
        assert lo <= held["wk_rms_a_seat"]["mean_change_pct"] <= hi


def test_reproduces_its_check():
    """ISO D at 20 m/s, K = 2: the % changes its JSON's `check` records, to 1e-9."""
    check = INFO["check"]
    vehicle = make_vehicle("half")
    sc = [s for s in standard_scenarios(check["k"]) if s.name == check["scenario"]]
    r = evaluate(make_controller("pretrained-half", vehicle=vehicle), "standard",
                 vehicle=vehicle, passive=baseline("standard", vehicle=vehicle,
                                                   scenario_list=sc))
    for term, want in check["change_pct"].items():
        assert r.results[0].change[term] == pytest.approx(want, abs=1e-9), term
