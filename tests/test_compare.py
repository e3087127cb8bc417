"""`suspensionlab compare` end to end with a small K, its JSON, figure, cache and errors."""

import json

import pytest

from suspensionlab.cli import main
from suspensionlab.evaluation.compare import compare, format_comparison, parse_controllers


def test_compare_end_to_end(tmp_path, capsys):
    out, png, cache = tmp_path / "c.json", tmp_path / "c.png", tmp_path / "oracle"
    argv = ["compare", "--k", "2", "--controllers", "passive,skyhook-onoff,lqr,oracle",
            "--oracle-iterations", "5", "--oracle-restarts", "1", "--json", str(out),
            "--figures", str(png), "--cache-dir", str(cache)]
    assert main(argv) == 0
    text = capsys.readouterr()
    assert "road-aware optimum (best found)" in text.out and "ISO E (iso_E)" in text.out
    assert "limit" not in text.out.replace("not a limit", "")
    doc = json.loads(out.read_text())
    assert doc["format"] == "suspensionlab-comparison" and doc["k"] == 2
    names = [c["name"] for c in doc["controllers"]]
    assert names == ["passive", "skyhook-onoff", "lqr", "oracle:v_b", "oracle:a_b"]
    assert set(doc["scenarios"]) == {"hump", "multihump", "iso_E"}
    for sc in doc["scenarios"].values():
        rows = sc["rows"]
        assert rows["passive"]["change_pct"]["mean_abs_v_b"] == 0.0
        # Each oracle row beats passive on its own objective.
        assert rows["oracle:v_b"]["change_pct"]["mean_abs_v_b"] < -10
        assert rows["oracle:a_b"]["change_pct"]["mean_abs_a_b"] < -10
        # ... and is at least as good as every causal row (all were warm starts) there.
        for name in ("passive", "skyhook-onoff", "lqr"):
            for row, metric in (("oracle:v_b", "mean_abs_v_b"), ("oracle:a_b", "mean_abs_a_b")):
                assert rows[row]["metrics"][metric] <= rows[name]["metrics"][metric] * (
                    1 + 1e-12)
        assert {"wk_rms_a_b", "rms_deflection", "rms_tyre_load_ratio"} <= set(
            rows["lqr"]["metrics"])
    ev = doc["controllers"][3]["info"]["scenarios"]["iso_E"]
    assert ev["projected_gradient_max"] >= 0 and ev["start_gap_max"] >= 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(list(cache.glob("paper_iso_E_v_b_K2_*.npz"))) == 1
    # The same numbers as `evaluate` gives for that controller on those roads.
    from suspensionlab.controllers import make_controller
    from suspensionlab.evaluation import evaluate

    ref = evaluate(make_controller("skyhook-onoff"), "paper", 2)
    assert doc["scenarios"]["iso_E"]["rows"]["skyhook-onoff"]["metrics"]["mean_abs_a_b"] == (
        pytest.approx(ref["iso_E"].metrics["mean_abs_a_b"], rel=1e-12))
    # Second run: the oracle comes from the cache, with identical numbers.
    assert main(argv) == 0
    assert "from cache" in capsys.readouterr().err
    again = json.loads(out.read_text())
    assert again["scenarios"] == doc["scenarios"]


def test_compare_api_and_table():
    comp = compare(["passive", "skyhook"], "paper", 1)
    assert [r.name for r in comp.rows] == ["passive", "skyhook"]
    assert comp.rows[1].change["hump"]["mean_abs_v_b"] < -20
    table = format_comparison(comp)
    assert table.count("skyhook") == 3 and "limits" not in table


def test_parse_controllers():
    assert parse_controllers("passive, oracle") == ["passive", "oracle:v_b", "oracle:a_b"]
    assert parse_controllers("oracle:mix:0.5,LQR") == ["oracle:mix:0.5", "lqr"]
    full = parse_controllers("all")
    assert full[0] == "passive" and full[-2:] == ["oracle:v_b", "oracle:a_b"]


@pytest.mark.parametrize("argv,message", [
    (["--controllers", "passive,warp-drive"], "--controllers entry 'warp-drive'"),
    (["--controllers", "passive,passive"], "without repeats"),
    (["--controllers", "oracle:speed"], "oracle objective = 'speed'"),
    (["--figure-scenarios", "moon"], "--figure-scenarios = 'moon'"),
    (["--k", "0"], "--k = 0"),
    (["--controllers", "missing_policy.safetensors"], "not found"),
])
def test_compare_bad_input_exits_2(argv, message, capsys):
    assert main(["compare", "--k", "1", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_compare_module_imports_no_torch_or_matplotlib():
    import subprocess
    import sys

    code = ("import sys, suspensionlab.evaluation.compare; "
            "print('torch' in sys.modules, 'matplotlib' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["False", "False"]
