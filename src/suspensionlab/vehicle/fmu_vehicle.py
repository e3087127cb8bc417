"""A user's vehicle FMU in the closed loop: a `VehicleModel` that steps an FMI 2.0
Co-Simulation FMU through FMPy (the ``fmi`` extra), its variables named by a TOML map.

The map says which layout the FMU presents (``vehicle = "quarter" | "half" | "full"``, and
``force_max`` for the force actuator) and which FMU variable is each of the project's
signals. Every name the layout needs defaults to the FMU variable of the same name, so a
plant FMU from ``suspensionlab export --format fmu --vehicle ...`` needs only ``fmu`` and
``vehicle``::

    fmu = "my_car.fmu"            # relative to the map's folder
    vehicle = "quarter"           # the layout, and the model controllers are designed on
    # force_max = 2000.0          # the force actuator (setting u [N]) instead of (c_a, k_a)

    [design]                      # the design model's parameters (fields of its dataclass):
    m_b = 320.0                   # what LQR, MPC and the classic laws are tuned on

    [parameters]                  # FMU parameters set at initialization, by FMU name
    body_mass = 320.0

    [variables]                   # project name = FMU variable name, where they differ
    x_r = "road_height"
    a_b = "body_acceleration"

=============  ==========================================================================
signal         project names (``<c>``: the layout's corners, f r / fl fr rl rr)
=============  ==========================================================================
inputs         road height x_r (x_r_<c>); the setting by the model's ``actuator_names``
               (c_a, k_a / u, with _<c>); optional road velocity v_r (v_r_<c>)
outputs        the state by the model's ``state_names``; a_b, deflection, suspension_force,
               actuator_force, actuator_power, tyre_force (with _<c> on a car; a car also
               a_pitch[, a_roll], a_seat); optional a_b_mid … : the accelerations at the
               middle of the last communication step's last internal step
=============  ==========================================================================

The car's signals are the project's, in its signs (ISO 8855: z up, pitch positive nose
down, roll positive right side down; `vehicle.car`); the map renames variables, it flips
no sign.

Inputs are held over a communication step. A control step with m road sub-steps is m
communication steps of dt/m; with true-time outputs (`step_dense`) each is split into
``quarter_car.internal_steps`` steps, and the true-time samples are the FMU's ``*_mid``
outputs when mapped (the project's plant FMU: the native samples), else the mean of the
accelerations at both ends of each step (a second-order estimate of the mid-step value).

The FMU holds the state, so unlike the native models this one is not a pure function: one
FMU instance per car, created by `initial_state` for the whole batch, each advanced once
per `step`, which checks that it is given the state it returned last. Per-car resets,
per-car parameters (the envs' spread) and look-ahead copies of the plant are refused; the
oracle and the robustness grid, which need the project's own equations, do not apply.
Controllers are designed on the design model (``vehicle`` with ``[design]``), and the
kinematics of the sensors (a car's corner velocity T q̇ and acceleration T q̈) use its
geometry.
"""

from __future__ import annotations

import ctypes
import shutil
import tempfile
import weakref
import zipfile
from pathlib import Path

import numpy as np

from ..common.validation import InputError
from .fmu_map import FmuMap, design_model, fmu_fields, load_map, require_fmpy, signal_names
from .quarter_car import internal_steps

__all__ = ["FmuMap", "FmuVehicle", "fmu_fields", "load_map"]

_DELEGATED = ("params", "force_max", "n_states", "state_names", "n_actuators",
              "actuator_names", "n_corners", "corner_offsets", "corner_tracks",
              "static_tyre_load", "output_units", "actuator", "action", "linear_model",
              "geometry", "corner_names", "body_names", "name")
"""What the FMU vehicle takes from its design model (layout, bounds, action map)."""


class FmuVehicle:
    """The `VehicleModel` of a vehicle FMU (module docstring): n FMU instances, one per car.

    Parameters
    ----------
    fmu_map : FmuMap or path of a TOML map
    """

    def __init__(self, fmu_map: FmuMap | str | Path) -> None:
        self.fmu_map = fmu_map if isinstance(fmu_map, FmuMap) else load_map(fmu_map)
        self.design = design_model(self.fmu_map)
        fmpy = require_fmpy()
        m = self.fmu_map
        if not m.fmu.is_file():
            raise InputError(f"{m.path}: fmu = {str(m.fmu)!r}: no such file")
        try:
            md = fmpy.read_model_description(str(m.fmu))
        except Exception as exc:                      # FMPy raises bare Exceptions
            raise InputError(f"{m.path}: fmu = {str(m.fmu)!r}: not a readable FMU "
                             f"({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})"
                             ) from None
        if md.fmiVersion != "2.0" or md.coSimulation is None:
            raise InputError(f"{m.path}: {m.fmu.name} is FMI {md.fmiVersion} "
                             f"{'Co-Simulation' if md.coSimulation else 'Model Exchange'}: "
                             "must be an FMI 2.0 Co-Simulation FMU")
        ident = md.coSimulation.modelIdentifier
        binary = f"binaries/{fmpy.platform}/{ident}{fmpy.sharedLibraryExtension}"
        with zipfile.ZipFile(m.fmu) as z:
            names = z.namelist()
        if binary not in names:
            have = sorted({n.split("/")[1] for n in names
                           if n.startswith("binaries/") and n.count("/") >= 2}) or ["none"]
            raise InputError(f"{m.path}: {m.fmu.name} has no binary for this platform "
                             f"({binary}; it has: {', '.join(have)}): rebuild it from its "
                             "sources on this platform")
        self.md = md
        self._by_name = {v.name: v for v in md.modelVariables}
        self._resolve()
        self._slave = None
        self._cars: list = []
        self._state: np.ndarray | None = None
        self._time = 0.0
        self._dir = tempfile.mkdtemp(prefix="suspensionlab-fmu-vehicle-")
        self._cleanup = weakref.finalize(self, shutil.rmtree, self._dir, True)
        fmpy.extract(str(m.fmu), self._dir)

    def __getattr__(self, name: str):
        if name in _DELEGATED:
            return getattr(self.__dict__["design"], name)
        raise AttributeError(f"FmuVehicle has no attribute {name!r}")

    @property
    def uses_road_velocity(self) -> bool:
        """Whether the FMU takes the road velocity (its v_r inputs are mapped)."""
        return self._v_r is not None

    def _resolve(self) -> None:
        """The FMU's value references of every project signal; `InputError` for a map
        that does not match the FMU's variables."""
        m, by = self.fmu_map, self._by_name
        req_in, opt_in, req_out, opt_out = signal_names(self.design)
        known = set(req_in) | set(opt_in) | set(req_out) | set(opt_out)
        for name in m.variables:
            if name not in known:
                raise InputError(f"{m.path}: [variables] {name!r}: not a signal of the "
                                 f"{self.design.name} layout (inputs: "
                                 f"{', '.join((*req_in, *opt_in))}; outputs: "
                                 f"{', '.join((*req_out, *opt_out))})")

        def ref(name: str, causality: str, required: bool):
            fmu_name = m.variables.get(name, name)
            v = by.get(fmu_name)
            if v is None and not required and name not in m.variables:
                return None
            if v is None:
                have = [u.name for u in self.md.modelVariables if u.causality == causality]
                raise InputError(f"{m.path}: {name} = {fmu_name!r}: {m.fmu.name} has no such "
                                 f"variable (its {causality}s: {', '.join(have[:12])}"
                                 f"{' …' if len(have) > 12 else ''})")
            if v.causality != causality or v.type != "Real":
                raise InputError(f"{m.path}: {name} = {fmu_name!r}: is a {v.type} "
                                 f"{v.causality} of {m.fmu.name}; must be a Real {causality}")
            return v.valueReference

        self._in = [ref(n, "input", True) for n in req_in]
        v_r = [ref(n, "input", False) for n in opt_in]
        self._v_r = v_r if all(r is not None for r in v_r) else None
        self._out = {n: ref(n, "output", True) for n in req_out}
        mids = {n: ref(n, "output", False) for n in opt_out}
        self._mid = mids if all(r is not None for r in mids.values()) else None
        self._body = [n[:-4] for n in opt_out]          # the true-time signals: "<name>_mid"
        self._ends = [self._out[b] for b in self._body]
        self._mids = None if self._mid is None else [self._mid[f"{b}_mid"] for b in self._body]
        for name in m.parameters:
            v = by.get(name)
            if v is None or v.causality != "parameter":
                raise InputError(f"{m.path}: [parameters] {name!r}: not a parameter of "
                                 f"{m.fmu.name}")

    # -- the FMU instances ------------------------------------------------------------

    def _new_slave(self):
        from fmpy.fmi2 import FMU2Slave

        return FMU2Slave(guid=self.md.guid, unzipDirectory=self._dir,
                         modelIdentifier=self.md.coSimulation.modelIdentifier,
                         instanceName="suspensionlab")

    def close(self) -> None:
        """Free every FMU instance (a later `initial_state` makes new ones)."""
        s = self._slave
        for c in self._cars:
            s.fmi2FreeInstance(c)
        self._cars = []
        if s is not None:
            s.freeLibrary()
        self._slave = None
        self._state = None

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:       # noqa: BLE001 - interpreter shutdown
            pass

    def _set(self, refs: list[int], values: np.ndarray) -> None:
        """Set input refs of car i to values[i] (n, len(refs))."""
        k = len(refs)
        vr = (ctypes.c_uint * k)(*refs)
        buf = (ctypes.c_double * k)()
        view = np.ctypeslib.as_array(buf)
        f = self._slave.fmi2SetReal
        for c, row in zip(self._cars, values, strict=True):
            view[:] = row
            f(c, vr, k, buf)

    def _get(self, refs: list[int]) -> np.ndarray:
        """Outputs refs of every car: (n, len(refs))."""
        k = len(refs)
        vr = (ctypes.c_uint * k)(*refs)
        buf = (ctypes.c_double * k)()
        view = np.ctypeslib.as_array(buf)
        out = np.empty((len(self._cars), k))
        f = self._slave.fmi2GetReal
        for i, c in enumerate(self._cars):
            f(c, vr, k, buf)
            out[i] = view
        return out

    def _do_step(self, h: float) -> None:
        f = self._slave.fmi2DoStep
        for c in self._cars:
            f(c, self._time, h, 1)
        self._time += h

    def _check(self, state: np.ndarray) -> None:
        if self._state is None or state.shape != self._state.shape or \
                not np.array_equal(state, self._state, equal_nan=True):
            raise ValueError("vehicle FMU: the state given is not the one its FMU instances "
                             "hold (they are advanced once per step, all cars together, from "
                             "initial_state; per-car resets and copies are not possible)")

    def _states(self) -> np.ndarray:
        self._state = self._get([self._out[n] for n in self.design.state_names])
        return self._state.copy()

    def _inputs(self, setting: np.ndarray, x_r: np.ndarray | None = None,
                v_r: np.ndarray | None = None) -> None:
        """Set the setting (n, A) and, if given, road heights (n, C) and velocities."""
        n = len(self._cars)
        refs, cols = list(self._in[self.n_corners:]), [np.asarray(setting, float).reshape(n, -1)]
        if x_r is not None:
            refs = [*self._in[:self.n_corners], *refs]
            cols.insert(0, np.asarray(x_r, float).reshape(n, -1))
            if self._v_r is not None:
                refs += self._v_r
                cols.append(np.zeros((n, self.n_corners)) if v_r is None
                            else np.asarray(v_r, float).reshape(n, -1))
        self._set(refs, np.concatenate(cols, axis=1))

    # -- VehicleModel ----------------------------------------------------------------

    def initial_state(self, x_r0: np.ndarray) -> np.ndarray:
        """New FMU instances, one per row of x_r0 (n, C), initialised at rest on those road
        heights with the map's [parameters]; their states (n, S)."""
        x_r0 = np.asarray(x_r0, dtype=np.float64).reshape(-1, self.n_corners)
        self.close()
        self._slave = s = self._new_slave()
        params = self.fmu_map.parameters
        p_refs = [self._by_name[n].valueReference for n in params]
        for _ in range(len(x_r0)):
            s.instantiate()
            self._cars.append(s.component)
        self._time = 0.0
        for c, row in zip(self._cars, x_r0, strict=True):
            s.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0)
            s.fmi2EnterInitializationMode(c)
            if params:
                s.fmi2SetReal(c, (ctypes.c_uint * len(p_refs))(*p_refs), len(p_refs),
                              (ctypes.c_double * len(p_refs))(*params.values()))
            refs = self._in[:self.n_corners]
            s.fmi2SetReal(c, (ctypes.c_uint * len(refs))(*refs), len(refs),
                          (ctypes.c_double * len(refs))(*row))
            s.fmi2ExitInitializationMode(c)
        return self._states()

    def step(self, state: np.ndarray, setting: np.ndarray, x_r: np.ndarray,
             v_r: np.ndarray | None, dt: float) -> np.ndarray:
        self._check(state)
        m = x_r.shape[2]
        for j in range(m):
            self._inputs(setting, x_r[:, :, j], None if v_r is None else v_r[:, :, j])
            self._do_step(dt / m)
        return self._states()

    def step_dense(self, state: np.ndarray, setting: np.ndarray, x_r: np.ndarray,
                   v_r: np.ndarray | None, dt: float
                   ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        self._check(state)
        m = x_r.shape[2]
        n_int = internal_steps(dt, m)
        h = dt / m / n_int
        body, ends, mids = self._body, self._ends, self._mids
        samples = []
        for j in range(m):
            self._inputs(setting, x_r[:, :, j], None if v_r is None else v_r[:, :, j])
            before = None if mids is not None else self._get(ends)
            for _ in range(n_int):
                self._do_step(h)
                if mids is not None:
                    samples.append(self._get(mids))
                else:
                    after = self._get(ends)
                    samples.append(0.5 * (before + after))
                    before = after
        acc = np.stack(samples, axis=2)                 # (n, len(body), q)
        return self._states(), {b: acc[:, i] for i, b in enumerate(body)}

    def outputs(self, state: np.ndarray, setting: np.ndarray, x_r: np.ndarray,
                v_r: np.ndarray | None) -> dict[str, np.ndarray]:
        self._check(state)
        setting = np.asarray(setting, dtype=np.float64)
        self._inputs(setting, x_r, v_r)
        names = signal_names(self.design)[2][self.n_states:]
        got = self._get([self._out[n] for n in names])
        values = dict(zip(names, got.T, strict=True))
        if self.n_corners == 1:
            out = {n: values[n] for n in ("a_b", "deflection", "suspension_force",
                                          "actuator_force", "actuator_power", "tyre_force")}
            out["v_b"] = state[:, 2]
            out.update(zip(self.actuator_names, setting.T, strict=True))
            return out
        D, C = len(self.body_names), self.n_corners

        def corners(p):
            return np.stack([values[f"{p}_{c}"] for c in self.corner_names], axis=1)

        out = {"a_b": values["a_b"], "v_b": state[:, D + C], "x_b": state[:, 0],
               "a_pitch": values["a_pitch"], "a_seat": values["a_seat"],
               **{p: corners(p) for p in ("deflection", "suspension_force", "actuator_force",
                                          "actuator_power", "tyre_force")}}
        if self.force_max is None:
            s = setting.reshape(setting.shape[0], -1, 2)
            out["c_a"], out["k_a"] = s[:, :, 0], s[:, :, 1]
        else:
            out["u"] = setting
        if D == 3:
            out["a_roll"] = values["a_roll"]
        return out

    def sensors(self, state: np.ndarray, setting: np.ndarray) -> dict[str, np.ndarray]:
        n, C = state.shape[0], self.n_corners
        held = self._state is not None and state.shape == self._state.shape and \
            np.array_equal(state, self._state)
        if not held and not state.any():       # at rest at the equilibrium, not yet started
            zero = np.zeros((n, C))            # (a loop's placeholder before its reset)
            return {"v_b": zero, "v_w": zero, "deflection": zero, "a_b": zero}
        self._check(state)
        self._inputs(setting)
        if C == 1:
            got = self._get([self._out["deflection"], self._out["a_b"]])
            return {"v_b": state[:, 2:3], "v_w": state[:, 3:4], "deflection": got[:, :1],
                    "a_b": got[:, 1:]}
        D = len(self.body_names)
        body = ["a_b", "a_pitch", *(["a_roll"] if D == 3 else [])]
        got = self._get([self._out[b] for b in body]
                        + [self._out[f"deflection_{c}"] for c in self.corner_names])
        T, V0 = self.geometry.T, D + C
        v_c = np.zeros((n, C))
        a_c = np.zeros((n, C))
        for d in range(D):                    # T q̇ and T q̈ in the kernels' order
            v_c = v_c + T[:, d] * state[:, V0 + d, None]
            a_c = a_c + T[:, d] * got[:, d, None]
        return {"v_b": v_c, "v_w": state[:, 2 * D + C:], "deflection": got[:, D:],
                "a_b": a_c}
