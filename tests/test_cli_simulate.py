import subprocess
import sys

import numpy as np
import pytest

from suspensionlab.cli import main
from suspensionlab.roads.paper import PAPER_DT


@pytest.mark.parametrize("road,extra", [("iso:C", ["--speed", "20"]), ("paper:E", []),
                                        ("hump", []), ("multihump", [])])
def test_simulate_writes_record_and_figure(tmp_path, capsys, road, extra):
    out, png = tmp_path / "run.npz", tmp_path / "run.png"
    rc = main(["simulate", "--road", road, "--duration", "2", "--out", str(out),
               "--figures", str(png), *extra])
    assert rc == 0
    text = capsys.readouterr().out
    assert "RMS body acceleration" in text and "max |deflection|" in text
    rec = np.load(out)
    for key in ("t", "x_b", "x_w", "v_b", "v_w", "a_b", "x_r", "k_a", "c_a", "suspension_force"):
        assert rec[key].shape[-1] == 200, key
    assert np.all(rec["k_a"] == 0) and np.all(rec["c_a"] == 0)        # passive
    # The record's acceleration is the recorded suspension force over the body mass.
    np.testing.assert_allclose(rec["a_b"], rec["suspension_force"] / 450.0, rtol=1e-12)
    assert png.stat().st_size > 10_000


def test_simulate_csv_road(tmp_path):
    csv = tmp_path / "road.csv"
    x = np.arange(0, 50, 0.1)
    csv.write_text("distance,height\n" + "\n".join(f"{a},{0.01 * np.sin(a)}" for a in x))
    assert main(["simulate", "--road", f"csv:{csv}", "--speed", "5", "--duration", "1",
                 "--out", str(tmp_path / "r.npz")]) == 0
    rec = np.load(tmp_path / "r.npz")
    # x_r(t) = z(v·t), linearly interpolated between the file's samples.
    expected = np.interp(5 * PAPER_DT * np.arange(100), x, 0.01 * np.sin(x))
    np.testing.assert_allclose(rec["x_r"][0], expected, atol=1e-12)


@pytest.mark.parametrize("args,needle", [
    (["--road", "iso:Z"], "road class = 'Z'"),
    (["--road", "iso:C", "--speed", "-3"], "--speed = -3.0"),
    (["--road", "csv:/no/such/file.csv"], "/no/such/file.csv"),
    (["--road", "paper:E", "--speed", "20"], "--speed"),
    (["--road", "nonsense"], "nonsense"),
])
def test_bad_input_prints_one_line_and_exits_2(capsys, args, needle):
    assert main(["simulate", *args, "--duration", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and needle in err and "Traceback" not in err


def test_console_script_exit_code():
    proc = subprocess.run([sys.executable, "-m", "suspensionlab.cli", "simulate", "--road",
                           "iso:Q"], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr


def test_simulate_prints_the_metrics_modules_values(tmp_path, capsys):
    """The printout is `evaluation.metrics` of the record: true-time RMS ẍ_b (from the
    integrator's grid, not the seed's sample at each switch), max |deflection|, mean |ẋ_b|."""
    import re

    out = tmp_path / "run.npz"
    assert main(["simulate", "--road", "iso:C", "--speed", "20", "--duration", "2",
                 "--controller", "skyhook-stiffness", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    rms, dmax, v = (float(x) for x in re.search(
        r"RMS body acceleration ([\d.]+) m/s² \(true time\), max \|deflection\| ([\d.]+) mm, "
        r"mean \|body velocity\| ([\d.]+) m/s", text).groups())
    rec = np.load(out)
    assert rms == pytest.approx(np.sqrt(np.mean(rec["a_b_dense"] ** 2)), abs=5e-5)
    assert dmax == pytest.approx(np.abs(rec["x_b"] - rec["x_w"]).max() * 1000, abs=5e-3)
    assert v == pytest.approx(np.abs(rec["v_b"]).mean(), abs=5e-5)


def test_a_diverged_simulation_names_its_first_bad_step(capsys):
    """A plant too stiff for the step: one line with the first step whose state is not finite
    (not step 0: the state starts at rest)."""
    import re

    assert main(["simulate", "--road", "iso:C", "--speed", "20", "--duration", "2",
                 "--set", "k_w=1e9"]) == 2
    err = capsys.readouterr().err.strip()
    at = int(re.search(r"not finite from step (\d+)", err).group(1))
    assert 0 < at < 200 and len(err.splitlines()) == 1
