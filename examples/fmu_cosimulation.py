"""FMUs in the loop: the shipped policy and the quarter car as FMI 2.0 FMUs, driving each other.

Exports the policy (or a closed-form law) as a Co-Simulation FMU, validates it with FMPy,
then runs the project's closed loop on the same roads: once with the numpy controller and
once with the FMU, which FMPy loads and steps at every control instant (one FMU instance
per car), as a Simulink or Modelica model would. Then exports the quarter car as a plant
FMU and runs the controller FMU on it (`--vehicle MAP.toml`'s `FmuVehicle`): both sides of
the loop FMUs, against numpy on the native model. Prints the FMUs' sizes, FMPy's verdict
and how far the runs' records are apart. Needs FMPy (the ``fmi`` extra) and a C compiler.

    python examples/fmu_cosimulation.py [--quick] [--controller pretrained] [--out FOLDER]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from suspensionlab.controllers.registry import make_controller
from suspensionlab.roads import paper_hump_road, paper_iso_road
from suspensionlab.rollout import simulate
from suspensionlab.vehicle.params import PAPER, actuator_to_action


class FmuInTheLoop:
    """A Controller whose settings come from a controller FMU, one instance per car."""

    def __init__(self, path: Path, observation: str) -> None:
        self.path = path
        self.observation = observation
        self.name = f"fmu:{path.name}"
        self.runs: list = []

    def reset(self, n: int, rng=None) -> None:
        from suspensionlab.export.fmu_check import ControllerRun

        self.close()
        self.runs = [ControllerRun(self.path) for _ in range(n)]

    def act(self, obs: np.ndarray) -> np.ndarray:
        # One communication step per car: inputs at t_k, the setting (k_a, c_a) held to t_k+1.
        setting = np.concatenate([run.outputs_for(row[None]) for run, row in
                                  zip(self.runs, obs, strict=True)])
        return actuator_to_action(setting[:, 0], setting[:, 1], PAPER)

    def close(self) -> None:
        for run in self.runs:
            run.close()
        self.runs = []


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one road, 200 steps")
    ap.add_argument("--controller", "--policy", dest="policy", default="pretrained",
                    help="pretrained, pretrained-preview, a policy file or a closed-form law")
    ap.add_argument("--out", default=None, help="folder for the .fmu (default: a temp folder)")
    args = ap.parse_args(argv)
    try:
        import fmpy  # noqa: F401
    except ImportError:
        print("FMPy is not installed: pip install 'suspensionlab[fmi]'")
        return
    from suspensionlab.export.fmu_check import validate
    from suspensionlab.export.fmu_controller import export_controller_fmu

    out = Path(args.out or tempfile.mkdtemp(prefix="fmu-example-"))
    path = export_controller_fmu(args.policy, out / "policy.fmu")
    problems = validate(path)
    print(f"wrote {path} ({path.stat().st_size} bytes); FMPy's validation: "
          f"{'no problems' if not problems else problems}")

    steps = 200 if args.quick else 1000
    roads = [paper_iso_road("E", np.random.default_rng(1))]
    if not args.quick:
        roads.append(paper_hump_road())
    native = make_controller(args.policy)
    fmu = FmuInTheLoop(path, native.observation)
    try:
        a = simulate(None, roads, native, steps=steps)
        b = simulate(None, roads, fmu, steps=steps)
    finally:
        fmu.close()
    for name in ("x_b", "v_b", "a_b", "k_a", "c_a"):
        diff = np.abs(getattr(a, name) - getattr(b, name)).max()
        print(f"max |numpy − FMU| of {name:<4} over {len(roads)} road(s) × {steps} steps: "
              f"{diff:.3g}")
    print(f"mean |v_b|: numpy {np.abs(a.v_b).mean():.6f} m/s, FMU {np.abs(b.v_b).mean():.6f} m/s")

    # The plant as an FMU too: the quarter car's plant FMU and a two-line map.
    from suspensionlab.export.fmu_plant import export_plant_fmu
    from suspensionlab.vehicle.fmu_vehicle import FmuVehicle
    from suspensionlab.vehicle.model import QuarterCar

    plant = export_plant_fmu(QuarterCar(), out / "quarter.fmu")
    (out / "quarter.toml").write_text('fmu = "quarter.fmu"\nvehicle = "quarter"\n')
    print(f"wrote {plant} ({plant.stat().st_size} bytes); FMPy's validation: "
          f"{validate(plant) or 'no problems'}")
    vehicle = FmuVehicle(out / "quarter.toml")
    fmu = FmuInTheLoop(path, native.observation)
    try:
        c = simulate(vehicle, roads, fmu, steps=steps)
    finally:
        fmu.close()
        vehicle.close()
    for name in ("x_b", "a_b", "tyre_force"):
        diff = np.abs(getattr(a, name) - getattr(c, name)).max()
        print(f"max |numpy on the native car − controller FMU on the plant FMU| of {name}: "
              f"{diff:.3g}")


if __name__ == "__main__":
    main()
