"""The shipped road-preview policy: loads by name without torch, stays within the actuator's
bounds, and its provenance numbers are what evaluation measures."""

import json
import subprocess
import sys

import numpy as np
import pytest

from suspensionlab.controllers.policy import PRETRAINED_DIR, load_policy
from suspensionlab.controllers.registry import make_controller
from suspensionlab.evaluation.runner import TABLE_II_CELLS, paper_table
from suspensionlab.roads.paper import PAPER_DT, paper_hump_road, paper_iso_road
from suspensionlab.rollout.simulate import simulate
from suspensionlab.vehicle.params import PAPER

JSON = PRETRAINED_DIR / "pretrained-preview.json"
INFO = json.loads(JSON.read_text())


def test_loads_by_name_without_torch():
    code = ("import sys, numpy as np; from suspensionlab.controllers.registry import "
            "make_controller; p = make_controller('pretrained-preview'); "
            "a = p.act(np.zeros((3, 106))); assert a.shape == (3, 2); "
            "assert 'torch' not in sys.modules, 'torch imported'")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_reads_the_preview_its_json_names():
    policy = load_policy("pretrained-preview")
    n = INFO["preview_samples"]
    assert policy.observation == INFO["observation"] == f"state-preview:{n}"
    assert INFO["preview_horizon_s"] == pytest.approx(PAPER_DT * n)
    assert INFO["command"].startswith("suspensionlab train --resume")
    assert INFO["train_command"].startswith("suspensionlab train --preset apg-preview")
    assert INFO["trainer"] == "suspensionlab.agents.apg"


def test_stays_within_the_actuator_bounds():
    policy = make_controller("pretrained-preview")
    roads = [paper_iso_road("E", np.random.default_rng(11)), paper_hump_road()]
    rec = simulate(None, roads, policy, steps=300)
    assert rec.c_a.min() >= PAPER.c_a_min - 1e-9 and rec.c_a.max() <= PAPER.c_a_max + 1e-9
    assert rec.k_a.min() >= PAPER.k_a_min - 1e-9 and rec.k_a.max() <= PAPER.k_a_max + 1e-9
    assert np.abs(rec.c_a).max() > 0.5 * PAPER.c_a_max          # it does act


def test_reproduces_its_provenance_numbers():
    """K = 2 on the paper protocol: the ISO E cells equal the JSON's `check`; the hump
    roads are deterministic, so their cells equal the K = 50 evaluation's too."""
    got = paper_table(load_policy("pretrained-preview"), k=2)["scenarios"]
    check, full = INFO["check"]["scenarios"], INFO["evaluation"]["scenarios"]
    assert INFO["check"]["roads"] == 2 and INFO["evaluation"]["roads"] == 50
    for cell in TABLE_II_CELLS:
        assert got["iso_E"][cell] == pytest.approx(check["iso_E"][cell], abs=1e-9), cell
        for sc in ("hump", "multihump"):
            assert got[sc][cell] == pytest.approx(full[sc][cell], abs=1e-9), (sc, cell)
