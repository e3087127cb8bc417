"""`simulate` and `evaluate` with --vehicle half | full, end to end."""

import json

import numpy as np

from suspensionlab.cli import main


def test_simulate_a_full_car_writes_per_corner_signals_and_its_figure(tmp_path, capsys):
    out, fig = tmp_path / "full.npz", tmp_path / "full.png"
    assert main(["simulate", "--vehicle", "full", "--road", "iso2:C", "--controller",
                 "skyhook", "--duration", "1", "--out", str(out), "--figures", str(fig)]) == 0
    assert "full car" in capsys.readouterr().out
    rec = np.load(out)
    assert rec["deflection"].shape == (1, 100, 4) and rec["c_a"].shape == (1, 100, 4)
    assert np.abs(rec["phi"]).max() > 0                       # two tracks roll the car
    assert fig.stat().st_size > 20_000


def test_evaluate_a_half_car_on_the_paper_protocol(tmp_path, capsys):
    path = tmp_path / "half.json"
    assert main(["evaluate", "--vehicle", "half", "--controller", "skyhook", "--k", "1",
                 "--json", str(path)]) == 0
    doc = json.loads(path.read_text())
    assert doc["vehicle"] == "half" and "I_y" in doc["params"]
    ch = doc["scenarios"]["iso_E"]["metrics"]["mean_abs_v_b"]["change_pct"]
    assert ch < -5.0                                           # skyhook per axle helps


def test_unknown_vehicle_is_one_line_exit_2(capsys):
    assert main(["simulate", "--vehicle", "boat", "--duration", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["suspensionlab simulate: error: vehicle = 'boat': must be one of quarter, "
                   "half, full or a vehicle FMU's map (.toml)"]


def test_compare_on_a_half_car_runs_the_laws_per_axle(tmp_path, capsys):
    path = tmp_path / "cmp.json"
    assert main(["compare", "--controllers", "passive,modal-skyhook", "--k", "1"]) == 2
    assert "half or full car" in capsys.readouterr().err              # a car's law
    assert main(["compare", "--vehicle", "half", "--controllers",
                 "passive,skyhook,lqr,modal-skyhook", "--k", "1", "--json", str(path)]) == 0
    doc = json.loads(path.read_text())
    assert doc["vehicle"] == "half"
    rows = doc["scenarios"]["iso_E"]["rows"]
    for name in ("skyhook", "lqr", "modal-skyhook"):
        assert rows[name]["change_pct"]["mean_abs_v_b"] < 0, name
    # The table: the seat, pitch and vibration total value columns (no roll on a half car)
    # and, per scenario, a per-corner table with a row per controller.
    out = capsys.readouterr().out
    assert "seat a_w" in out and "We pitch" in out and "VTV" in out and "We roll" not in out
    table = out[out.index("per corner, iso_E:"):]
    lines = table.splitlines()
    assert lines[2].split()[1:] == ["f", "r"] * 4
    row = next(ln.split() for ln in lines if ln.startswith("lqr "))
    seat = next(ln.split() for ln in out[out.index("(iso_E)"):].splitlines()   # …, seat, pitch, VTV
                if ln.startswith("lqr "))
    assert float(seat[-3]) == float(f"{rows['lqr']['metrics']['wk_rms_a_seat']:.4g}")
    assert len(row) == 1 + 8
    assert main(["compare", "--vehicle", "full", "--controllers", "oracle:v_b",
                 "--k", "1"]) == 2


def test_car_json_has_per_corner_safety_metrics(tmp_path, capsys):
    path = tmp_path / "full.json"
    assert main(["evaluate", "--vehicle", "full", "--controller", "skyhook", "--k", "1",
                 "--json", str(path)]) == 0
    corners = json.loads(path.read_text())["scenarios"]["iso_E"]["corners"]
    assert sorted(corners) == ["fl", "fr", "rl", "rr"]
    for c in corners.values():
        assert c["rms_deflection"]["controller"] > 0 and c["rms_tyre_load_ratio"]["passive"] > 0
    # The printed per-corner table of iso_E: RMS and max deflection [mm], tyre load ratio and
    # lift-off count per corner, controller then passive, the JSON's values.
    out = capsys.readouterr().out
    block = out[out.index("(iso_E)"):]
    lines = block[block.index("per corner"):].splitlines()
    assert lines[2].split() == ["fl", "fr", "rl", "rr"] * 4
    for who, line in (("controller", lines[3]), ("passive", lines[4])):
        cells = line.split()[-16:]
        for j, (metric, scale, fmt) in enumerate((("rms_deflection", 1000, ".1f"),
                                                  ("max_abs_deflection", 1000, ".1f"),
                                                  ("rms_tyre_load_ratio", 1, ".3f"),
                                                  ("tyre_liftoff_samples", 1, ".0f"))):
            want = [f"{corners[c][metric][who] * scale:{fmt}}" for c in ("fl", "fr", "rl", "rr")]
            assert cells[4 * j:4 * j + 4] == want, (who, metric)
