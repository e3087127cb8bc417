"""`simulate --set`: the plant's parameters, nonlinearities and force actuator from the CLI, and
bad values as one line with exit 2."""

import numpy as np
import pytest

from suspensionlab.cli import main


def test_simulate_with_nonlinear_plant_and_force_actuator(tmp_path):
    out = tmp_path / "nl.npz"
    assert main(["simulate", "--road", "hump", "--duration", "2", "--out", str(out),
                 "--set", "nonlinear.tyre_lift_off=true", "--set",
                 "nonlinear.bump_stop_gap=0.01", "--set", "m_b=500"]) == 0
    rec = np.load(out)
    assert rec["bump_stop"].max() == 1.0 and "lift_off" in rec
    np.testing.assert_allclose(rec["a_b"], rec["suspension_force"] / 500.0, rtol=1e-12)
    out = tmp_path / "u.npz"
    assert main(["simulate", "--road", "iso:D", "--speed", "20", "--duration", "1",
                 "--controller", "lqr", "--set", "force_max=800", "--out", str(out)]) == 0
    rec = np.load(out)
    assert "k_a" not in rec and 0 < np.abs(rec["u"]).max() <= 800.0


@pytest.mark.parametrize("args,needle", [
    (["--set", "nonlinear.bump_stop_gap=-1"], "bump_stop_gap = -1"),
    (["--set", "nonlinear.lift=true"], "--set = 'nonlinear.lift=true'"),
    (["--set", "m_b=0"], "m_b = 0"),
    (["--set", "force_max=-5"], "force_max = -5"),
    (["--set", "force_max=500", "--controller", "skyhook"], "controller = 'skyhook'"),
    (["--set", "force_max=500", "--figures", "x.png"], "--figures"),
    (["--vehicle", "half", "--set", "m_b=400"], "FIELD=VALUE with FIELD a field of the "),
])
def test_bad_plant_settings_print_one_line_and_exit_2(capsys, args, needle):
    assert main(["simulate", "--road", "iso:C", "--duration", "1", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and needle in err and "Traceback" not in err
