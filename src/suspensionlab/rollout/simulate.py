"""`simulate`: any Controller on a batch of roads through the one closed loop, with a record."""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np

from ..actuation import Actuator, ActuatorModel
from ..actuation.preview import PreviewModel
from ..actuation.sensors import Sensor, SensorModel
from ..common.files import atomic_write_bytes
from ..common.validation import InputError
from ..roads.paper import PAPER_DT, PAPER_STEPS
from ..roads.profile import RoadProfile
from ..roads.two_track import TwoTrackRoad
from ..vehicle.model import VehicleModel
from ..vehicle.registry import resolve_vehicle
from .engine import Rollout, sample_roads
from .protocols import Controller, check_action, check_fits
from .rewards import RewardConfig


class SimulationRecord:
    """Signals at each control instant t_k = k·dt, k = 0..T−1, for K runs.

    Each signal has shape (K, T) (or (K, T, C) for a per-corner signal of a
    model with C > 1 corners) and is an attribute: the model's state by name
    (the quarter car: ``x_b, x_w, v_b, v_w``), the road height ``x_r`` under
    each corner, and the model's outputs (`VehicleModel.outputs`; the quarter
    car: ``a_b, deflection, suspension_force, actuator_force, actuator_power,
    tyre_force, c_a, k_a``). Outputs are those of step k: the setting chosen at
    t_k applied to the state of t_k. So ``a_b`` is the seed's sample of ẍ_b at the
    instant a new setting switches in.

    True time: ``a_b_dense`` (K, T, q) holds ẍ_b over each step on the integrator's
    grid, sample j of step k at t_k + (j + ½)·dt/q (`VehicleModel.step_dense`), each
    standing for dt/q of time; its mean over the last two axes is the time average of
    ẍ_b. Present unless `simulate` was called with ``dense=False``.
    """

    def __init__(self, t: np.ndarray, signals: dict[str, np.ndarray], dt: float = PAPER_DT,
                 names: tuple[str, ...] = (), rewards: np.ndarray | None = None) -> None:
        self.t = t
        """Time [s], shape (T,)."""
        self.signals = dict(signals)
        """Signal name → array (K, T) or (K, T, C)."""
        self.dt = dt
        """Control step [s]."""
        self.names = tuple(names)
        """Road name of each run."""
        self.rewards = rewards
        """Reward of each step (K, T) under the rollout's reward (the seed's by default)."""

    def __getattr__(self, name: str) -> np.ndarray:
        signals = self.__dict__.get("signals", {})
        if name in signals:
            return signals[name]
        raise AttributeError(f"SimulationRecord has no signal {name!r} "
                             f"(signals: {', '.join(signals)})")

    def save_npz(self, path: str | Path) -> None:
        """Write all signals, t, dt, names and rewards to an .npz file atomically."""
        data = {**self.signals, "t": self.t, "dt": self.dt, "names": np.array(self.names)}
        if self.rewards is not None:
            data["rewards"] = self.rewards
        buf = io.BytesIO()
        np.savez(buf, **data)
        atomic_write_bytes(path, buf.getvalue())


def road_inputs(roads: list[RoadProfile], speed: float | list[float], dt: float, steps: int,
                substeps: int = 1, preview: int = 0) -> np.ndarray:
    """Road heights at the integrator's rate: shape (K, (steps + preview)·substeps + 1).

    Column j is x_r at time j·dt/substeps; control instant k is column k·substeps.
    """
    speeds = np.broadcast_to(np.asarray(speed, dtype=np.float64), (len(roads),))
    n = (steps + preview) * substeps + 1
    return np.stack([r.sample(float(v), dt / substeps, n)
                     for r, v in zip(roads, speeds, strict=True)])


def simulate(model: VehicleModel | None, roads: RoadProfile | list[RoadProfile],
             controller: Controller, dt: float = PAPER_DT, steps: int = PAPER_STEPS,
             speed: float | list[float] = 1.0, substeps: int = 1,
             rng: np.random.Generator | None = None,
             reward: RewardConfig | None = None, dense: bool = True,
             actuator: ActuatorModel | Actuator | None = None,
             preview: PreviewModel | None = None,
             sensors: SensorModel | Sensor | None = None) -> SimulationRecord:
    """Drive `controller` over each road (one car per road, all in one `Rollout` batch).

    Parameters
    ----------
    model : VehicleModel, str or None
        The vehicle, or its name ("quarter", "half", "full"); the seed's quarter car if
        None.
    roads : RoadProfile or list of RoadProfile
    controller : Controller
    dt : float, [s]
        Control step.
    steps : int
        Control steps T.
    speed : float or list of float, [m/s]
        Vehicle speed per road (1 m/s is the seed's implied speed).
    substeps : int
        Road samples per control step seen by the integrator (1 = the seed's
        zero-order hold at the control rate; more avoids aliasing road content
        above the control Nyquist frequency into the body response).
    rng : numpy.random.Generator, optional
        Passed to `controller.reset`.
    reward : RewardConfig, optional
        Reward recorded per step (the seed's if None), as the env computes it.
    dense : bool
        Record the true-time accelerations (``a_b_dense``, `SimulationRecord`), which the
        acceleration metrics need; False skips them.
    actuator : ActuatorModel or Actuator, optional
        Actuator dynamics (`Rollout`); the record's settings (the quarter car: ``c_a``,
        ``k_a``) and forces are the realised ones. None: the seed's ideal actuator.
    preview : PreviewModel, optional
        The preview sensor of a controller whose observation has a preview
        (`actuation.preview`: where the samples are, noise, bias, range; car i's noise from
        SeedSequence([preview.seed, i])). None: the controller's own ``preview``
        attribute if it has one (`controllers.with_preview`), else the error-free samples
        one control step apart. The record and the metrics use the true road.
    sensors : SensorModel or Sensor, optional
        Sensor errors on what the controller reads (`Rollout`; a spec's noise comes from
        its own seed); the record is the true state. None: ideal sensors.
    """
    model = resolve_vehicle(model)
    roads = [roads] if isinstance(roads, (RoadProfile, TwoTrackRoad)) else list(roads)
    if not (steps >= 1 and substeps >= 1 and dt > 0 and math.isfinite(dt)):
        raise InputError(f"steps = {steps}, substeps = {substeps}, dt = {dt}: need "
                         "steps >= 1, substeps >= 1, dt > 0")
    K = len(roads)
    check_fits(controller, model, K, probe=False)
    speeds = np.broadcast_to(np.asarray(speed, dtype=np.float64), (K,))
    if preview is None:
        preview = getattr(controller, "preview", None)
    loop = Rollout(model, K, dt, steps, substeps, controller.observation, reward, dense=dense,
                   actuator=actuator, preview=preview, sensors=sensors)
    heights = sample_roads(roads, speeds, model, dt / substeps, loop.n_road)
    obs = loop.reset(np.arange(K), heights, roads, speeds)
    controller.reset(K, rng)
    rec: dict[str, np.ndarray] = {}
    rewards = np.empty((K, steps))
    for k in range(steps):
        row = {**{name: loop.state[:, i] for i, name in enumerate(model.state_names)},
               "x_r": loop.x_r[:, 0] if model.n_corners == 1 else loop.x_r}
        action = controller.act(obs)
        res = loop.step(check_action(controller, model, obs, action) if k == 0
                        else np.asarray(action))
        row.update(res.outputs)
        if res.dense is not None:
            row.update({f"{name}_dense": value for name, value in res.dense.items()})
        for name, value in row.items():
            if k == 0:
                rec[name] = np.empty((K, steps) + np.shape(value)[1:])
            rec[name][:, k] = value
        rewards[:, k] = res.reward
        obs = res.obs
    return SimulationRecord(t=dt * np.arange(steps), signals=rec, dt=dt,
                            names=tuple(r.name for r in roads), rewards=rewards)


def observation_rms(model: VehicleModel | None, roads: RoadProfile | list[RoadProfile],
                    observation: str = "paper", dt: float = PAPER_DT, steps: int = PAPER_STEPS,
                    speed: float | list[float] = 1.0, substeps: int = 1) -> np.ndarray:
    """RMS of each column of the true observation set `observation` under the passive
    suspension (every setting 0), pooled over the roads and the steps: shape (d,), in each
    column's unit. The scale of "noise σ = 1 % of each channel's passive RMS"
    (`SensorModel.relative`)."""
    model = resolve_vehicle(model)
    roads = [roads] if isinstance(roads, (RoadProfile, TwoTrackRoad)) else list(roads)
    K = len(roads)
    speeds = np.broadcast_to(np.asarray(speed, dtype=np.float64), (K,))
    loop = Rollout(model, K, dt, steps, substeps, observation)
    obs = loop.reset(np.arange(K), sample_roads(roads, speeds, model, dt / substeps,
                                                loop.n_road))
    total = np.zeros(obs.shape[1])
    zero = np.zeros((K, model.n_actuators))
    for _ in range(steps):
        total += (obs * obs).sum(axis=0)
        obs = loop.step(zero).obs
    return np.sqrt(total / (K * steps))
