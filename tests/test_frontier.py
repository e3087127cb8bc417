"""The frontier: its points, the resumable per-point cache, the group summaries over
seeds and the Table II cells (best of each kind), on one road per scenario."""

import json
import math

import numpy as np
import pytest

from suspensionlab.evaluation import frontier as fr
from suspensionlab.roads.paper import SEED_TABLE_II
from suspensionlab.sweep import frontier_runs
from test_robustness import _doc_keys, _match


def _leaves(doc, prefix=""):
    """Key paths of a JSON document; the entries of a list of objects as `name[]`."""
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _leaves(v, f"{prefix}.{k}" if prefix else k)
    elif isinstance(doc, list) and doc and all(isinstance(v, dict) for v in doc):
        for v in doc:
            yield from _leaves(v, prefix + "[]")
    else:
        yield prefix


def _check_documented(doc: dict, patterns: set[str]) -> None:
    leaves = set(_leaves(doc))
    undocumented = sorted(p for p in leaves if not any(_match(p, q) for q in patterns))
    assert not undocumented, f"keys not in docs/formats.md: {undocumented[:5]}"
    unused = sorted(q for q in patterns if not any(_match(p, q) for p in leaves))
    assert not unused, f"docs/formats.md documents keys frontier.json lacks: {unused}"


def test_plan_quick_and_full_and_the_ddpg_runs_found(tmp_path):
    quick = fr.plan(True, None)
    full = fr.plan(False, None)
    assert {p.family for p in full} == {"skyhook-stiffness", "LQR", "preview LQR", "MPC",
                                       "causal DDPG", "preview APG", "road-aware optimum"}
    assert sorted({p.horizon for p in full if p.family == "preview LQR"}) == list(fr.HORIZONS)
    mpc = {p.id: (p.horizon, p.param) for p in full if p.family == "MPC"}
    assert mpc == {"mpc_h0.1": (0.1, "H=10"), "mpc_h0.25": (0.25, "H=25"),
                   "mpc_h0.5": (0.5, "H=50"), "mpc_h1": (1.0, "H=100"),
                   "mpc_h0_H50": (0.0, "H=50")}        # the last: horizon without preview
    assert [p.param for p in full if p.family == "road-aware optimum"] == [
        "W=0", "W=0.25", "W=0.5", "W=0.75", "W=1"]
    (shipped,) = [p for p in full if p.family == "causal DDPG"]
    assert shipped.param == "pretrained"                  # its own group, not w_a=0.01's
    (apg,) = [p for p in full if p.family == "preview APG"]
    assert (apg.horizon, apg.source) == (1.0, "pretrained-preview")
    assert len(quick) < len(full)
    assert len({p.id for p in full}) == len(full)
    run = tmp_path / fr.ddpg_run_id(0.25, 0.01, 3)
    run.mkdir()
    assert fr.ddpg_points(tmp_path) == []                   # no policy and summary yet
    (run / "best_policy.safetensors").write_bytes(b"")
    (run / "summary.json").write_text("{}")
    (p,) = fr.ddpg_points(tmp_path)
    assert (p.family, p.horizon, p.param, p.seed) == ("preview DDPG", 0.25, "w_a=0.01", 3)
    assert frontier_runs.train_config(0.25, 0.01, 3).observation == "preview:25"
    assert frontier_runs.train_config(0.0, 0.05, 1).observation == "paper"


def test_train_grid_trains_the_missing_runs_causal_weights_and_preview_weights(tmp_path,
                                                                              monkeypatch):
    import suspensionlab.agents.ddpg.trainer as trainer

    made = []

    class Fake:
        resume_warning = None

        def __init__(self, config, run_dir, **_):
            self.config, self.run_dir = config, run_dir

        @classmethod
        def resume(cls, run_dir, **_):
            made.append(("resume", run_dir.name))
            return cls(None, run_dir)

        def train(self):
            if self.config is not None:
                made.append((self.config.observation, self.config.w_a, self.config.seed))
            self.run_dir.mkdir(parents=True, exist_ok=True)
            (self.run_dir / "summary.json").write_text("{}")

    monkeypatch.setattr(trainer, "Trainer", Fake)
    done = tmp_path / fr.ddpg_run_id(0.0, 0.1, 1)
    done.mkdir()
    (done / "summary.json").write_text("{}")
    half = tmp_path / fr.ddpg_run_id(0.1, 0.01, 0)
    half.mkdir()
    (half / "config.json").write_text("{}")
    names = frontier_runs.train_grid(tmp_path, (0.0, 0.1), (0, 1), (0.01, 0.1),
                                     preview_w_as=(0.01,))
    assert names == ["ddpg_h0_wa0.01_s0", "ddpg_h0_wa0.01_s1", "ddpg_h0_wa0.1_s0",
                     "ddpg_h0.1_wa0.01_s0", "ddpg_h0.1_wa0.01_s1"]
    assert made == [("paper", 0.01, 0), ("paper", 0.01, 1), ("paper", 0.1, 0),
                    ("resume", "ddpg_h0.1_wa0.01_s0"), ("preview:10", 0.01, 1)]


def test_run_is_resumable_and_its_table_picks_the_best(tmp_path):
    points = [fr.Point("lqr_qv300", "LQR", 0.0, "q_v=300"),
              fr.Point("preview-lqr_h0.1", "preview LQR", 0.1, "")]
    doc = fr.run(points, 1, tmp_path)
    cached = json.loads((tmp_path / "points" / "lqr_qv300.json").read_text())
    again = fr.run(points, 1, tmp_path)
    assert again["points"][0]["seconds"] == cached["seconds"]      # read back, not rerun
    assert again["points"] == doc["points"]
    cell = doc["table_ii"]["iso_E"]["mean_abs_v_b"]
    assert cell["seed"] == SEED_TABLE_II["iso_E"]["mean_abs_v_b"]
    lqr, prev = (r["scenarios"]["iso_E"]["mean_abs_v_b"]["change_pct"] for r in doc["points"])
    assert cell["causal_true_time"] == lqr and cell["preview_true_time"] == prev
    assert cell["optimum_true_time"] is None
    a = doc["table_ii"]["hump"]["mean_abs_a_b"]
    sampled = doc["points"][0]["scenarios"]["hump"]["sampled_mean_abs_a_b"]["change_pct"]
    assert a["causal_seed_sampled"] == sampled != a["causal_true_time"]
    assert "iso_E mean_abs_v_b" in fr.format_table_ii(doc)
    assert "| iso_E mean \\|ẋ_b\\| | -43.58 |" in fr.table_ii_markdown(doc)
    md = fr.groups_markdown(doc, ("iso_E",)).splitlines()
    v = doc["points"][0]["scenarios"]["iso_E"]
    assert md[2] == (f"| LQR | 0 | q_v=300 | — | {v['mean_abs_v_b']['change_pct']:+.2f} | "
                     f"{v['mean_abs_a_b']['change_pct']:+.2f} | {v['wk_rms_a_b']['value']:.3f} | "
                     f"{v['rms_deflection']['value'] * 1000:.1f} |")
    assert md[-1].startswith("| passive |") and len(md) == 5


def test_cli_writes_json_table_and_figure(tmp_path, monkeypatch, capsys):
    from suspensionlab.cli import main

    cheap = [fr.Point("lqr_qv300", "LQR", 0.0, "q_v=300"),
             fr.Point("preview-lqr_h0.1", "preview LQR", 0.1, "")]
    monkeypatch.setattr(fr, "plan", lambda *a, **kw: cheap)
    out = tmp_path / "f"
    assert main(["frontier", "--quick", "--k", "1", "--no-oracle", "--out", str(out),
                 "--no-progress"]) == 0
    doc = json.loads((out / "frontier.json").read_text())
    assert [p["point"]["id"] for p in doc["points"]] == ["lqr_qv300", "preview-lqr_h0.1"]
    _check_documented(doc, _doc_keys("Frontier JSON"))
    for name in ("frontier.png", "frontier_hump.png", "frontier_multihump.png",
                 "frontier_iso_E.png"):
        assert (out / name).stat().st_size > 10_000
    assert "| LQR | 0 | q_v=300 |" in (out / "frontier.md").read_text()
    assert "best causal" in (out / "table_ii.md").read_text()
    assert "Table II cells" in capsys.readouterr().out
    assert main(["frontier", "--k", "0", "--out", str(out)]) == 2


def test_summaries_are_median_min_max_over_seeds():
    def res(seed, v):
        sc = {m: {"value": v, "change_pct": -v} for m in fr.METRICS}
        return {"point": {"id": f"d{seed}", "family": "preview DDPG", "horizon": 0.5,
                          "param": "w_a=0.01", "seed": seed}, "scenarios": {"hump": sc}}

    (g,) = fr.summarise([res(0, 1.0), res(1, 5.0), res(2, 2.0)])
    s = g["scenarios"]["hump"]["mean_abs_v_b"]
    assert g["n"] == 3 and g["seeds"] == [0, 1, 2]
    assert s["value"] == {"median": 2.0, "min": 1.0, "max": 5.0}
    assert s["change_pct"]["median"] == -2.0
    assert "-2.00 (-5.00 … -1.00)" in fr.groups_markdown(
        {"groups": [g], "passive": {"hump": {"wk_rms_a_b": 1.0, "rms_deflection": 0.01}}},
        ("hump",))


def test_groups_are_ordered_by_family_horizon_and_weight_value():
    groups = [{"family": f, "horizon": h, "param": w} for f, h, w in (
        ("road-aware optimum", None, "W=1"), ("LQR", 0.0, "q_v=2000"), ("MPC", 0.5, "H=50"),
        ("LQR", 0.0, "q_v=300"), ("MPC", 0.0, "H=50"), ("causal DDPG", 0.0, "pretrained"),
        ("causal DDPG", 0.0, "w_a=0.1"), ("skyhook-stiffness", 0.0, ""))]
    order = [(g["family"], g["horizon"], g["param"]) for g in fr.sorted_groups(
        {"groups": groups})]
    assert order == [("skyhook-stiffness", 0.0, ""), ("LQR", 0.0, "q_v=300"),
                     ("LQR", 0.0, "q_v=2000"), ("causal DDPG", 0.0, "w_a=0.1"),
                     ("causal DDPG", 0.0, "pretrained"), ("MPC", 0.0, "H=50"),
                     ("MPC", 0.5, "H=50"), ("road-aware optimum", None, "W=1")]


def test_build_makes_each_family():
    from suspensionlab.controllers.mpc import MPC
    from suspensionlab.controllers.preview_lqr import PreviewLQR

    assert fr.build(fr.Point("o", "road-aware optimum", math.inf, "W=1")) == "oracle:v_b"
    assert fr.build(fr.Point("o", "road-aware optimum", math.inf, "W=0.5")) == "oracle:mix:0.5"
    ctrl = fr.build(fr.Point("p", "preview LQR", 0.25, ""))
    assert isinstance(ctrl, PreviewLQR) and ctrl.observation == "state-preview:25"
    m = fr.build(fr.Point("m", "MPC", 0.05, ""))
    assert isinstance(m, MPC) and m.horizon == 10
    m = fr.build(fr.Point("m", "MPC", 0.0, "H=50"))
    assert (m.horizon, m.lqr.n_preview, m.observation) == (50, 0, "state")
    (apg,) = [p for p in fr.plan(True, None) if p.family == "preview APG"]
    assert fr.build(apg).observation == "state-preview:100"     # 1 s at dt = 0.01 s
    with pytest.raises(ValueError):
        fr.build(fr.Point("x", "unknown", 0.0, ""))
    assert np.isclose(fr.n_preview(1.0), 100)


def test_select_only_and_exclude():
    points = fr.plan(True, None)
    assert [p.id for p in fr.select(points, "lqr_qv300,pretrained")] == ["lqr_qv300",
                                                                         "pretrained"]
    assert "mpc_h0.25" not in [p.id for p in fr.select(points, None, "mpc_h0.25")]
    with pytest.raises(ValueError, match="--only"):
        fr.select(points, "nope")
    with pytest.raises(ValueError, match="points"):
        fr.select(points, "pretrained", "pretrained")
