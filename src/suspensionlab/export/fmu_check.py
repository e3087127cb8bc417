"""An exported FMU checked with a real FMI implementation: FMPy (the ``fmi`` extra).

`validate` is FMPy's validator (the XML schema, variable names, model structure, start
values, causality/variability combinations, units). `run_controller` drives a controller
FMU through FMPy's FMI 2.0 Co-Simulation binding, one observation per communication point:
set the inputs, read the outputs, step. `verify_controller` compares that with the numpy
controller (`fmu_controller.reference_outputs`) on `verify.N_OBSERVATIONS` observations,
in action units (k_a over max(|k_a_min|, k_a_max), c_a over max(|c_a_min|, c_a_max)):

==========================  ===================  ========================================
controller                  tolerance            observations
==========================  ===================  ========================================
learned policy              `TOLERANCE` (1e-12)  `spec.sample_observations`: half inside,
                                                 half far outside the training range
closed-form law             `TOLERANCE`          normal, σ 0.5 m/s, 0.05 m, 5 m/s², 0.01 m
==========================  ===================  ========================================

A plant FMU (`fmu_plant`) is driven the same way by `PlantRun`, and `verify_plant` replays
into it the road and the settings of a native closed loop and compares every output with
the native record, relative to max(1, |signal|), to `PLANT_TOLERANCE` (1e-9).
"""

from __future__ import annotations

import ctypes
import shutil
import tempfile
from pathlib import Path

import numpy as np

from ..common.validation import InputError
from ..roads.paper import PAPER_DT, PAPER_STEPS
from ..vehicle.params import PAPER

TOLERANCE = 1e-12
"""Allowed max |FMU − numpy| in action units (float64 throughout)."""
_SCALE = {"m/s": 0.5, "m": 0.05, "m/s2": 5.0}
"""σ of the law verification observations per input unit (preview samples: 0.01 m)."""


def require_fmpy():
    """The fmpy module, or `InputError` naming the extra that installs it."""
    try:
        import fmpy
    except ImportError as exc:
        raise InputError("checking an FMU needs FMPy: pip install 'suspensionlab[fmi]'"
                         ) from exc
    return fmpy


def validate(path: str | Path) -> list[str]:
    """FMPy's problems with the FMU at `path` (empty: valid)."""
    require_fmpy()
    from fmpy.validation import validate_fmu

    return list(validate_fmu(str(path)))


class ControllerRun:
    """A controller FMU instantiated through FMPy, ready for `outputs` (use as a context)."""

    def __init__(self, path: str | Path, dt: float = PAPER_DT,
                 parameters: dict[str, float] | None = None) -> None:
        fmpy = require_fmpy()
        from fmpy.fmi2 import FMU2Slave

        self.path = Path(path)
        self.dt = float(dt)
        self.md = fmpy.read_model_description(str(self.path))
        self._dir = tempfile.mkdtemp(prefix="suspensionlab-fmu-run-")
        fmpy.extract(str(self.path), self._dir)
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self._dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName="suspensionlab")
        by_name = {v.name: v for v in self.md.modelVariables}
        self.inputs = [v.name for v in self.md.modelVariables if v.causality == "input"]
        self.outputs = ["k_a", "c_a"]
        self._vr_in = (ctypes.c_uint * len(self.inputs))(
            *(by_name[n].valueReference for n in self.inputs))
        self._vr_out = (ctypes.c_uint * 2)(*(by_name[n].valueReference for n in self.outputs))
        self._u = (ctypes.c_double * len(self.inputs))()
        self._y = (ctypes.c_double * 2)()
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        if parameters:
            names = list(parameters)
            self.fmu.setReal([by_name[n].valueReference for n in names],
                             [float(parameters[n]) for n in names])
        self.fmu.exitInitializationMode()
        self.time = 0.0

    def outputs_for(self, obs: np.ndarray) -> np.ndarray:
        """(k_a, c_a) for each observation row, one communication step per row: (n, 2)."""
        obs = np.ascontiguousarray(obs, dtype=np.float64)
        if obs.ndim != 2 or obs.shape[1] != len(self.inputs):
            raise ValueError(f"observations of shape {obs.shape}: need (n, {len(self.inputs)})")
        u = np.ctypeslib.as_array(self._u)
        y = np.ctypeslib.as_array(self._y)
        out = np.empty((len(obs), 2))
        f, c, n_in = self.fmu, self.fmu.component, len(self.inputs)
        for k, row in enumerate(obs):
            u[:] = row
            f.fmi2SetReal(c, self._vr_in, n_in, self._u)
            f.fmi2GetReal(c, self._vr_out, 2, self._y)
            out[k] = y
            f.fmi2DoStep(c, self.time, self.dt, 1)
            self.time += self.dt
        return out

    def close(self) -> None:
        """Terminate and free the instance; remove the extracted files."""
        try:
            self.fmu.terminate()
            self.fmu.freeInstance()
        finally:
            shutil.rmtree(self._dir, ignore_errors=True)

    def __enter__(self) -> ControllerRun:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class PlantRun:
    """A plant FMU instantiated through FMPy, at rest on the road heights `x_r0` (one per
    ``x_r*`` input, in order), its parameters set at initialization (use as a context)."""

    def __init__(self, path: str | Path, x_r0, dt: float = PAPER_DT,
                 parameters: dict[str, float] | None = None) -> None:
        fmpy = require_fmpy()
        from fmpy.fmi2 import FMU2Slave

        self.dt = float(dt)
        md = fmpy.read_model_description(str(path))
        self._dir = tempfile.mkdtemp(prefix="suspensionlab-fmu-run-")
        fmpy.extract(str(path), self._dir)
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self._dir,
                             modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName="suspensionlab")
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.inputs = [v.name for v in md.modelVariables if v.causality == "input"]
        self.outputs = [v.name for v in md.modelVariables if v.causality == "output"]
        self.roads = [n for n in self.inputs if n.startswith("x_r")]
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        values = {**dict(zip(self.roads, np.atleast_1d(np.asarray(x_r0, dtype=float)).tolist(),
                             strict=True)), **(parameters or {})}
        self.fmu.setReal([self.vr[n] for n in values], [float(v) for v in values.values()])
        self.fmu.exitInitializationMode()
        self.time = 0.0

    def record(self, inputs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Every output at t_k = k·dt (T rows), with inputs[name][k] held over step k."""
        names = list(inputs)
        vr_in = [self.vr[n] for n in names]
        vr_out = [self.vr[n] for n in self.outputs]
        columns = np.stack([np.asarray(inputs[n], dtype=np.float64) for n in names], 1)
        out = np.empty((len(columns), len(vr_out)))
        for k, row in enumerate(columns):
            self.fmu.setReal(vr_in, row.tolist())
            out[k] = self.fmu.getReal(vr_out)
            self.fmu.doStep(self.time, self.dt)
            self.time += self.dt
        return {n: out[:, j] for j, n in enumerate(self.outputs)}

    close = ControllerRun.close
    __enter__ = ControllerRun.__enter__
    __exit__ = ControllerRun.__exit__


PLANT_TOLERANCE = 1e-9
"""Allowed |FMU − native| of each plant record, relative to max(1, the signal's size)."""


def plant_driver(vehicle) -> str:
    """The controller whose closed loop drives the plant check: one that moves every
    setting (the shipped policy on the seed's quarter car, skyhook per corner on a car's
    (c_a, k_a) actuators, LQR on a force actuator)."""
    if vehicle.force_max is not None:
        return "lqr"
    return "pretrained" if vehicle.n_corners == 1 else "skyhook"


def native_value(rec, name: str, corners: tuple[str, ...]) -> np.ndarray | None:
    """The native record's signal that the FMU variable `name` is (car 0; a mid-step value:
    the last true-time sample of each step, one row later), or None if it has none."""
    if name.endswith("_mid"):
        dense = rec.signals.get(f"{name[:-4]}_dense")
        return None if dense is None else np.concatenate([[0.0], dense[0, :-1, -1]])
    if name in rec.signals:
        return rec.signals[name][0]
    base, _, corner = name.rpartition("_")
    if corner in corners and (base in rec.signals or base == "x_r"):
        return rec.signals[base][0][:, corners.index(corner)]
    return None


def verify_plant(path: str | Path, vehicle, steps: int = PAPER_STEPS, seed: int = 0) -> dict:
    """The plant FMU, driven in FMPy with the road and settings of a native closed loop
    (`plant_driver` on one class-E road), against the native record: the largest error of
    any output (every one has a native counterpart), relative to max(1, its size)."""
    from ..controllers.registry import make_controller
    from ..roads.paper import paper_iso_road
    from ..rollout.simulate import simulate

    law = plant_driver(vehicle)
    rec = simulate(vehicle, paper_iso_road("E", np.random.default_rng(seed)),
                   make_controller(law, vehicle=vehicle), steps=steps)
    corners = tuple(getattr(vehicle, "corner_names", ())) or ("",)
    x_r = rec.x_r[0].reshape(steps, -1)
    inputs = {}
    with PlantRun(path, x_r[0]) as run:
        for name in run.inputs:
            ref = native_value(rec, name, corners)
            if ref is None and name.startswith("x_r"):
                ref = x_r[:, 0]
            inputs[name] = np.zeros(steps) if ref is None else ref   # v_r: 0 as natively
        got = run.record(inputs)
    errors = {}
    for name, value in got.items():
        ref = native_value(rec, name, corners)
        if ref is None:
            raise ValueError(f"plant FMU output {name!r} has no native counterpart")
        errors[name] = float(np.abs(value - ref).max() / max(1.0, float(np.abs(ref).max())))
    worst = max(errors, key=errors.get)
    fmpy = require_fmpy()
    return {"runtime": f"FMPy {fmpy.__version__}", "observations": steps, "driver": law,
            "max_abs_error": errors[worst], "worst": worst, "outputs": len(errors),
            "tolerance": PLANT_TOLERANCE, "passed": bool(errors[worst] <= PLANT_TOLERANCE)}


def run_controller(path: str | Path, obs: np.ndarray, dt: float = PAPER_DT) -> np.ndarray:
    """The controller FMU's (k_a, c_a) for each observation row, in FMPy: (n, 2)."""
    with ControllerRun(path, dt) as run:
        return run.outputs_for(obs)


def action_units(out: np.ndarray) -> np.ndarray:
    """(k_a, c_a) columns divided by the larger size of their Table I bounds."""
    p = PAPER
    return np.asarray(out) / np.array([max(abs(p.k_a_min), abs(p.k_a_max)),
                                       max(abs(p.c_a_min), abs(p.c_a_max))])


def verification_observations(spec: str, n: int, seed: int) -> np.ndarray:
    """The observations `verify_controller` uses for --controller `spec`, (n, d)."""
    from .fmu_controller import LAWS, input_variables, load_controller
    from .spec import sample_observations

    law, policy = load_controller(spec)
    rng = np.random.default_rng(seed)
    if policy is not None:
        return sample_observations(policy, n, rng).astype(np.float64)
    units = [v.unit for v in input_variables(LAWS[law].observation)]
    return rng.normal(size=(n, len(units))) * np.array([_SCALE.get(u, 0.01) for u in units])


def verify_controller(path: str | Path, spec: str, n: int | None = None,
                      seed: int | None = None) -> dict:
    """Max |FMU − numpy| in action units on the verification observations, in FMPy."""
    from .fmu_controller import reference_outputs
    from .verify import N_OBSERVATIONS, SEED

    n = N_OBSERVATIONS if n is None else n
    seed = SEED if seed is None else seed
    obs = verification_observations(spec, n, seed)
    err = np.abs(action_units(run_controller(path, obs)) -
                 action_units(reference_outputs(spec, obs))).max(axis=1)
    fmpy = require_fmpy()
    return {"runtime": f"FMPy {fmpy.__version__}", "observations": n, "seed": seed,
            "max_abs_error": float(err.max()), "tolerance": TOLERANCE,
            "passed": bool(err.max() <= TOLERANCE)}
