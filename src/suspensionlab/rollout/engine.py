"""The one closed loop: n cars on their own roads, stepped as one batch, for any vehicle.

`simulate`, the Gymnasium envs (single and vector), evaluation and the
trainer all drive this class, so every path runs the same arithmetic: the
road sub-steps and their velocity, the action map, the measured signals and
the observation, the reward, the step's outputs and the episode's end.

Per control step k (t_k = k·dt), with m road sub-steps of dt/m:

1. the action chosen at t_k is mapped to the physical setting (`VehicleModel.actuator`),
   the command; an actuator model (`actuation`), if any, turns it into the setting
   realised over the step (lag, delay, rate limit), which everything below uses; held
   over the step;
2. the step's outputs (`VehicleModel.outputs`) are taken at the state of t_k with
   that setting, the road height of t_k and the road velocity of the first
   sub-step: these are record row k and the env's step info;
3. the model integrates the step with the road held over each sub-step (and its
   velocity, where the model feels it); with ``dense=True`` it also returns the
   accelerations in true time over the step (`VehicleModel.step_dense`: ẍ_b at q
   equally spaced instants of the integrator's grid, each standing for dt/q), which
   true-time metrics are computed from; without it (the envs) nothing extra is computed;
4. the reward of the step (`rewards.compute_reward`) and the termination checks
   use the state at t_{k+1};
5. the sensors read the state at t_{k+1} with the setting of step k, the preview sensor
   (if the observation has a preview) reads the road ahead (`actuation.preview`), and
   the next observation is built from them (`observations.build`); a sensor model
   (`actuation.sensors`), if any, turns its measured columns (all but the preview) into
   what the controller reads (noise, bias, quantisation, delay). Only the observation
   changes: the outputs, rewards and terminations above use the true state.

Roads live at the sub-step grid, time-major: row j is time j·dt/m, one column
per car and corner, ``(steps + preview)·m + 2`` rows (the preview's look-ahead
and one row past the end, for the road velocity at the last instant). With
``road_chunk`` (the envs; no preview) only that many rows per car are held, rows
``road_base[i]`` … of car i, refilled from the cars' roads (`road_store.RoadStore`) when
a step needs rows past them: the ISO env at N = 4096 holds 1024 × 4096 rows instead of
10 002 × 4096 (330 MB).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..actuation import Actuator, ActuatorModel
from ..actuation.preview import PreviewModel, PreviewSensor
from ..actuation.sensors import Sensor, SensorModel
from ..common.limits import require_memory
from ..roads.profile import RoadProfile
from ..roads.two_track import TwoTrackRoad, track_of
from . import fused, observations
from .rewards import RewardConfig, SeatFilter, StepOutputs, compute_reward
from .road_store import RoadStore

NON_FINITE = "non_finite_state"
"""Termination reason when the state became NaN or infinite."""
STROKE = "stroke_exceeded"
"""Termination reason when a corner's |x_b − x_w| went beyond the stroke."""


def road_rows(steps: int, substeps: int, n_ahead: int = 0) -> int:
    """Rows of the sub-step road grid an episode of `steps` control steps needs."""
    return (steps + n_ahead) * substeps + 2


def sample_roads(roads: Sequence[RoadProfile | TwoTrackRoad], speeds: Sequence[float], model,
                 dt_sub: float, n_samples: int) -> np.ndarray:
    """Heights under each corner of `model` at the sub-step grid: shape (K, C, n_samples) [m].

    Corner c of car i reads track ``model.corner_tracks[c]`` of road i (a plain
    profile serves every track) ``model.corner_offsets[c]`` metres behind the first
    axle, exactly (linear interpolation of the profile), so a rear wheel sees the
    front's profile offset/speed later; before the road's start it sees the first
    height.
    """
    offsets, tracks = model.corner_offsets, model.corner_tracks
    out = np.empty((len(roads), len(offsets), n_samples))
    for i, (road, v) in enumerate(zip(roads, speeds, strict=True)):
        for c, (off, tr) in enumerate(zip(offsets, tracks, strict=True)):
            profile = track_of(road, tr)
            x0 = profile.distance[0] - off
            out[i, c] = profile.sample(float(v), dt_sub, n_samples, None if off == 0 else x0)
    return out


@dataclass(frozen=True, eq=False)
class StepResult:
    """What one control step of the batch produced."""

    obs: np.ndarray
    """Next observation (n, d), float64."""
    reward: np.ndarray
    """Reward of the step (n,); includes the termination penalty where terminated."""
    terminated: np.ndarray
    """Physical failure (non-finite state or stroke), bool (n,)."""
    truncated: np.ndarray
    """Time limit reached and not terminated, bool (n,)."""
    outputs: dict[str, np.ndarray]
    """The model's outputs at the start of the step with its setting (record row, info)."""
    reasons: np.ndarray | None
    """"" or the termination reason of each car (object array), None if none terminated."""
    dense: dict[str, np.ndarray] | None = None
    """True-time outputs over the step, {"a_b": (n, q), ...} at t_k + (j + ½)·dt/q
    (`VehicleModel.step_dense`); None unless the rollout was made with ``dense=True``."""


class Rollout:
    """n cars of one `VehicleModel`, their roads and the closed loop around them.

    Parameters
    ----------
    model : VehicleModel
    n : int
        Cars in the batch.
    dt : float, [s]
        Control step.
    steps : int
        Control steps per episode (the time limit; the road grid covers them).
    substeps : int
        Road samples per control step fed to the integrator.
    observation : str
        Observation set (`observations`).
    reward : RewardConfig, optional
        The reward (the seed's if None).
    stroke : float, optional, [m]
        |x_b − x_w| beyond it at any corner terminates the episode; None = no limit.
    dense : bool
        Also produce the true-time outputs of every step (`StepResult.dense`); the
        model must implement `step_dense`.
    actuator : ActuatorModel or Actuator, optional
        Actuator dynamics between the commanded and the realised setting: a spec (built
        here for the n cars) or a stateful `Actuator` for (n, n_actuators) settings.
        None or an ideal spec: the seed's actuator, the command realised as it is.
    preview : PreviewModel or PreviewSensor, optional
        Where the preview samples are and the sensor's errors (`actuation.preview`), for an
        observation with a preview; a spec is built here. None or an ideal spec: the
        error-free samples one control step apart, from the road grid.
    road_chunk : int, optional
        Road rows held per car (at least m + 2); None or a grid no longer than it: the
        whole episode's rows. Ignored with a preview observation (it reads rows ahead).
    sensors : SensorModel or Sensor, optional
        Sensor errors on the observation's measured columns (all but a preview block): a
        spec (built here for the n cars, its noise drawn from its own seed) or a `Sensor`.
        None or an ideal spec: the true observation.
    """

    def __init__(self, model, n: int, dt: float, steps: int, substeps: int = 1,
                 observation: str = "paper", reward: RewardConfig | None = None,
                 stroke: float | None = None, dense: bool = False,
                 actuator: ActuatorModel | Actuator | None = None,
                 preview: PreviewModel | PreviewSensor | None = None,
                 road_chunk: int | None = None,
                 sensors: SensorModel | Sensor | None = None) -> None:
        if dense and not callable(getattr(model, "step_dense", None)):
            raise ValueError(f"vehicle model {getattr(model, 'name', model)!r} has no "
                             "step_dense: true-time outputs need it (VehicleModel)")
        self.model = model
        self.dense = bool(dense)
        self.n, self.dt, self.steps, self.m = int(n), float(dt), int(steps), int(substeps)
        self.observation = observation
        self.kind, self.n_ahead = observations.parse(observation)
        self.reward_config = RewardConfig() if reward is None else reward
        self.stroke = stroke
        C = model.n_corners
        self.n_road = road_rows(self.steps, self.m, self.n_ahead)
        held = self.n_road
        if road_chunk is not None and not self.n_ahead:
            held = min(self.n_road, max(int(road_chunk), self.m + 2))
        self.road_held = held
        """Road rows held per car (`n_road` unless chunked)."""
        # The roads dominate; the per-car arrays around them are a few dozen floats. Held
        # rows or not, the whole episode's rows bound a car's road (its rows, or its profile
        # in `roads`, which for the envs' roads is no longer).
        need = 8.0 * self.n * (self.n_road * C + 16 * (model.n_states + C) + 64)
        require_memory(need, f"n = {self.n} cars × {self.n_road} road rows × {C} corners")
        self.road = np.zeros((held, self.n, C))
        """Road heights [m] at the sub-step grid, time-major (row, car, corner): rows
        ``road_base[i]`` … ``road_base[i] + road_held − 1`` of car i."""
        self.road_base = np.zeros(self.n, dtype=np.int64)
        """First road row held of each car (0 unless chunked)."""
        self.roads = RoadStore(self.n, model.corner_offsets, self.dt / self.m,
                               model.corner_tracks)
        """Each car's road, for refilling the held rows (chunked)."""
        self.state = np.zeros((self.n, model.n_states))
        self.setting = np.zeros((self.n, model.n_actuators))
        """The setting in force just before now (the previous step's), for the sensors."""
        self.x_r = np.zeros((self.n, C))
        self.v_r = np.zeros((self.n, C))
        self.prev_v_r = np.zeros((self.n, C))
        self.sensed = model.sensors(self.state, self.setting)
        self.prev_v_b = self.sensed["v_b"]
        self.prev_v_w = self.sensed["v_w"]
        self.t = np.zeros(self.n, dtype=np.int64)
        """Steps taken in the current episode."""
        comfort = self.reward_config.name == "comfort"
        self.rotations = tuple(k for k in ("a_pitch", "a_roll") if k in model.output_units)
        """The body's rotational outputs the comfort reward weights (none: a quarter car)."""
        self.wk = SeatFilter(self.n, 1.0 / self.dt, len(self.rotations)) if comfort else None
        self._cars = np.arange(self.n)
        if isinstance(actuator, ActuatorModel):
            actuator = actuator.build(self.n, model)
        if actuator is not None and (actuator.n, actuator.n_actuators) != (
                self.n, model.n_actuators):
            raise ValueError(f"actuator is for ({actuator.n}, {actuator.n_actuators}) "
                             f"settings: the rollout needs ({self.n}, {model.n_actuators})")
        self.actuator = actuator
        """The actuator dynamics (`actuation.Actuator`), None for the ideal actuator."""
        self.rows = None
        """Per-car parameters in the model's kernel form (`set_params`), None while every
        car has the model's own parameters (the default; nothing extra is passed)."""
        self._kw: dict = {}
        if isinstance(preview, PreviewModel):
            preview = preview.build(self.n, model, self.dt, self.steps, self.n_ahead)
        self.preview = preview
        """The preview sensor (`actuation.PreviewSensor`), None for the ideal preview."""
        self.ahead = np.zeros((self.n, C, self.n_ahead))
        """The preview the observation holds, x̂_r(ahead_j) − x_r(t), (n, C, N) [m]."""
        blocks = observations.layout(observation, model.n_states, C)
        d = max(b.stop for b in blocks.values())
        n_measured = blocks["preview"].start if "preview" in blocks else d
        if isinstance(sensors, SensorModel):
            sensors = sensors.build(self.n, d, self.steps, n_measured)
        if sensors is not None and (sensors.n, sensors.n_obs, sensors.n_measured) != (
                self.n, d, n_measured):
            raise ValueError(f"sensors are for {sensors.n} cars × {sensors.n_obs} columns "
                             f"({sensors.n_measured} measured): the rollout needs {self.n} "
                             f"× {d} ({n_measured} measured)")
        self.sensors = sensors
        """The sensor model (`actuation.sensors.Sensor`), None for ideal sensors."""
        self._plan = fused.plan(self)
        self.fused = self._plan is not None
        """Whether `step` takes the fused one-pass step (`rollout.fused`: the quarter car's
        common configurations, the same numbers as the general path); set False to force
        the general path. `set_params` turns it off (per-car parameters)."""

    def set_params(self, idx: np.ndarray, params: Sequence) -> None:
        """Give cars `idx` their own parameters (one parameter set each, the model's type):
        the envs' parameter spread. The model must implement ``param_rows``."""
        rows_of = getattr(self.model, "param_rows", None)
        if rows_of is None:
            raise ValueError(f"vehicle model {getattr(self.model, 'name', self.model)!r} "
                             "has no per-car parameters (param_rows)")
        idx = np.asarray(idx, dtype=np.intp)
        self.fused = False
        table = rows_of(list(params))
        if self.rows is None:
            base = rows_of([self.model.params] * self.n)
            self.rows = base._replace(p=base.p.copy(), nl=base.nl.copy())
            self._kw = {"rows": self.rows}
        if table.nl.shape[1:] != self.rows.nl.shape[1:]:
            raise ValueError("per-car parameters must keep the model's nonlinear terms on or off")
        self.rows.p[idx] = table.p
        self.rows.nl[idx] = table.nl

    def reset(self, idx: np.ndarray, heights: np.ndarray, roads: Sequence | None = None,
              speeds: Sequence[float] | None = None,
              rngs: Sequence[np.random.Generator] | None = None,
              sensor_rngs: Sequence[np.random.Generator] | None = None) -> np.ndarray:
        """Start new episodes for cars `idx`, at rest on new roads.

        Parameters
        ----------
        idx : ndarray of int
        heights : ndarray, shape (len(idx), C, n_road), [m]
            Road under each corner at the sub-step grid (`sample_roads`).
        roads, speeds : sequences, optional
            The roads and speeds [m/s] of cars idx: the preview sensor needs them (its range
            and, off the grid, the road ahead).
        rngs : sequence of numpy.random.Generator, optional
            The preview noise's generator of each car in idx (`PreviewSensor.reset`).
        sensor_rngs : sequence of numpy.random.Generator, optional
            One per car of idx: its sensor noise for the episode is drawn from it (the
            envs' per-env generators); else from the sensor's own generator. Unused
            without sensor noise.

        Returns
        -------
        ndarray, (len(idx), d): the first observations.
        """
        idx = np.asarray(idx, dtype=np.intp)
        if self.road_held == self.n_road:
            self.road[:, idx] = np.moveaxis(heights, 2, 0)
            self.road_base[idx] = 0
        else:
            self.roads.set_sampled(idx, heights)
            self._fill(idx, np.zeros(idx.size, dtype=np.int64))
        return self._start(idx, roads, speeds, rngs, sensor_rngs)

    def reset_held(self, idx: np.ndarray,
                   sensor_rngs: Sequence[np.random.Generator] | None = None) -> np.ndarray:
        """`reset` for cars whose new roads are in `roads` already (`RoadStore.set_grid` or
        `set_sampled`): the same rows as `reset` with ``sample_roads`` of those roads, only
        the held ones made now. Not with a preview sensor (it needs the profiles)."""
        if self.preview is not None:
            raise ValueError("reset_held: a preview sensor needs the roads (use reset)")
        idx = np.asarray(idx, dtype=np.intp)
        self._fill(idx, np.zeros(idx.size, dtype=np.int64))
        return self._start(idx, sensor_rngs=sensor_rngs)

    def _fill(self, idx: np.ndarray, r0: np.ndarray) -> None:
        """Hold road rows r0[i] … of cars idx (from `roads`)."""
        self.roads.rows(idx, r0, self.road_held, out=self.road, cols=idx)   # in place
        if self.road_held == self.n_road and idx.size == self.n and np.array_equal(
                idx, self._cars):                  # every row held: the roads are not needed
            self.roads.forget()
        self.road_base[idx] = r0

    def _start(self, idx: np.ndarray, roads: Sequence | None = None,
               speeds: Sequence[float] | None = None,
               rngs: Sequence[np.random.Generator] | None = None,
               sensor_rngs: Sequence[np.random.Generator] | None = None) -> np.ndarray:
        """Cars idx at rest on the first row of their new roads; their observations."""
        x_r0 = self.road[0, idx]
        self.state[idx] = self.model.initial_state(x_r0)
        self.setting = self.setting.copy()      # the old arrays may be held by a caller
        self.setting[idx] = 0.0
        for name in ("x_r", "v_r", "prev_v_r", "prev_v_b", "prev_v_w"):
            setattr(self, name, getattr(self, name).copy())
        self.x_r[idx] = x_r0
        self.v_r[idx] = 0.0
        self.prev_v_r[idx] = 0.0
        self.sensed = self.model.sensors(self.state, self.setting, **self._kw)
        self.prev_v_b[idx] = self.sensed["v_b"][idx]
        self.prev_v_w[idx] = self.sensed["v_w"][idx]
        self.t[idx] = 0
        if self.actuator is not None:
            self.actuator.reset(idx)
        if self.sensors is not None:
            self.sensors.reset(idx, sensor_rngs)
        if self.wk is not None:
            self.wk.reset(idx)
        if self.preview is not None:
            if speeds is None:
                raise ValueError("a preview sensor needs the speeds (and roads) at reset")
            self.preview.reset(idx, roads, speeds, rngs)
        if self.n_ahead:
            self.ahead = self.ahead.copy()
            self.ahead[idx] = self._read_preview(idx)
        return self.observe(idx)

    def _read_preview(self, idx: np.ndarray | slice) -> np.ndarray:
        """What the preview sensor reads now for cars idx, (k, C, N) [m]."""
        cars = self._cars[idx]
        t = np.minimum(self.t[idx], self.steps)                     # ended cars: hold
        sensor = self.preview
        if sensor is not None and sensor.needs_roads:
            ahead = sensor.true_ahead(cars, t)
        else:
            rows = (t[:, None] + np.arange(1, self.n_ahead + 1)) * self.m
            ahead = np.moveaxis(self.road[rows, cars[:, None]], 1, 2)     # (k, C, N)
        ahead = ahead - self.x_r[idx][:, :, None]
        return ahead if sensor is None else sensor.measure(ahead, cars)

    def observe(self, idx: np.ndarray | None = None) -> np.ndarray:
        """The observation of cars `idx` (all if None), float64 (k, d): what their sensors
        read (the true one without a sensor model)."""
        sel = slice(None) if idx is None else idx
        s = self.sensed
        preview = self.ahead[sel] if self.n_ahead else None
        sig = observations.Signals(
            state=self.state[sel], v_b=s["v_b"][sel], v_w=s["v_w"][sel],
            deflection=s["deflection"][sel], a_b=s["a_b"][sel], x_r=self.x_r[sel],
            v_r=self.v_r[sel], prev_v_b=self.prev_v_b[sel], prev_v_w=self.prev_v_w[sel],
            prev_v_r=self.prev_v_r[sel], preview=preview)
        obs = observations.build(self.observation, sig)
        if self.sensors is None:
            return obs
        return self.sensors.read(obs, self.t[sel], sel)

    def _window_rows(self) -> int | np.ndarray:
        """Row of `road` where each car's window (this step's m sub-steps and the next two
        rows) starts, after refilling the held rows where they do not cover it: one int if
        every car is at the same step (one block of rows), else (n,) int64."""
        m, last, held = self.m, self.steps - 1, self.road_held
        t0 = int(self.t[0])
        if np.all(self.t == t0):                       # all cars at the same step: rows
            r = min(t0, last) * m
            base = int(self.road_base[0])
            if held < self.n_road and (r + m + 2 > base + held or r < base
                                       or not np.all(self.road_base == base)):
                self._fill(self._cars, np.full(self.n, r, dtype=np.int64))
                base = r
            return r - base
        r = np.minimum(self.t, last) * m
        if held < self.n_road:
            stale = (r + m + 2 > self.road_base + held) | (r < self.road_base)
            if stale.any():
                cars = np.flatnonzero(stale)
                self._fill(cars, r[cars])
        return r - self.road_base

    def _road_window(self) -> np.ndarray:
        """Heights of this step's m sub-steps and the next two rows, (n, C, m + 2)."""
        start, m = self._window_rows(), self.m
        if isinstance(start, int):
            return np.moveaxis(self.road[start:start + m + 2], 0, 2)
        rows = start[:, None] + np.arange(m + 2)
        return np.moveaxis(self.road[rows, self._cars[:, None]], 1, 2)

    def step(self, action: np.ndarray) -> StepResult:
        """Advance every car by one control step (cars past their last step are stepped on
        their last road rows; their results are meaningless and a caller resets them)."""
        model, m, dt = self.model, self.m, self.dt
        action = np.asarray(action)
        if action.shape != (self.n, model.n_actuators):
            raise ValueError(f"action has shape {action.shape}: must be "
                             f"({self.n}, {model.n_actuators})")
        if self.fused:
            obs, reward, terminated, truncated, out, finite, over = fused.step(
                self, self._plan, action)
            reasons = None
            if terminated.any():
                reasons = _reasons(finite, None if self.stroke is None else over)
            return StepResult(obs, reward, terminated, truncated, out, reasons)
        action = np.asarray(action, dtype=np.float64)
        setting = model.actuator(action)
        if self.actuator is not None:
            setting = self.actuator.apply(setting, dt)
        window = self._road_window()
        x_sub = window[:, :, :m]
        v_sub = None
        if model.uses_road_velocity:    # each sub-step's road velocity, felt through c_w
            v_sub = np.diff(window, axis=2) / (dt / m)
        x_r_next = window[:, :, m].copy()
        state = self.state
        kw = self._kw
        out = model.outputs(state, setting, self.x_r, None if v_sub is None else v_sub[:, :, 0],
                            **kw)
        v_step = None if v_sub is None else v_sub[:, :, :m]
        dense = None
        if self.dense:
            next_state, dense = model.step_dense(state, setting, x_sub, v_step, dt, **kw)
        else:
            next_state = model.step(state, setting, x_sub, v_step, dt, **kw)

        self.state, self.setting = next_state, setting
        self.prev_v_r, self.v_r = self.v_r, (x_r_next - self.x_r) / dt
        self.x_r = x_r_next
        self.prev_v_b, self.prev_v_w = self.sensed["v_b"], self.sensed["v_w"]
        self.sensed = model.sensors(next_state, setting, **kw)
        self.t = self.t + 1

        reward = self._reward(out, v_sub)
        if np.isfinite(next_state).all():              # the usual case: one reduction
            finite = np.ones(self.n, dtype=bool)
        else:
            finite = np.isfinite(next_state).all(axis=1)
        terminated = ~finite
        over = None
        if self.stroke is not None:
            with np.errstate(invalid="ignore"):
                over = (np.abs(self.sensed["deflection"]) > self.stroke).any(axis=1)
            terminated |= over
        truncated = (self.t >= self.steps) & ~terminated
        reasons = None
        if terminated.any():
            penalized = (np.where(finite, reward, 0.0)
                         - self.reward_config.termination_penalty)
            reward = np.where(terminated, penalized, reward)
            reasons = _reasons(finite, over)
        if self.n_ahead:
            self.ahead = self._read_preview(slice(None))
        return StepResult(self.observe(), reward, terminated, truncated, out, reasons, dense)

    def _reward(self, out: dict[str, np.ndarray], v_sub: np.ndarray | None) -> np.ndarray:
        c = self.reward_config
        v_b = _per_car(self.sensed["v_b"])
        if c.name != "comfort":
            return compute_reward(c, StepOutputs(v_b=v_b, a_b=out["a_b"]),
                                  self.model.static_tyre_load)
        # Tyre force at t_{k+1}: the next road row and the next sub-step's velocity.
        v_next = None if v_sub is None else v_sub[:, :, self.m]
        end = self.model.outputs(self.state, self.setting, self.x_r, v_next, **self._kw)
        a_rot = (np.stack([out[k] for k in self.rotations], axis=1) if self.rotations
                 else None)
        a_w = self.wk.step(out.get("a_seat", out["a_b"]), a_rot)
        step = StepOutputs(v_b=v_b, a_b=out["a_b"], deflection=_corners(end["deflection"]),
                           tyre_force=_corners(end["tyre_force"]), a_w=a_w)
        return compute_reward(c, step, self.model.static_tyre_load)


def _reasons(finite: np.ndarray, over: np.ndarray | None) -> np.ndarray:
    """The termination reason of each car (object array, "" where none): `STROKE` where the
    stroke was exceeded (`over`; None = no stroke), `NON_FINITE` where the state is not."""
    reasons = np.full(finite.shape[0], "", dtype=object)
    if over is not None:
        reasons[over] = STROKE
    reasons[~finite] = NON_FINITE
    return reasons


def _per_car(x: np.ndarray) -> np.ndarray:
    """A per-corner signal (n, C) as one value per car: the corner mean (C = 1: itself)."""
    return x[:, 0] if x.ndim == 2 and x.shape[1] == 1 else (x.mean(axis=1) if x.ndim == 2 else x)


def _corners(x: np.ndarray) -> np.ndarray:
    """A per-corner signal as the comfort reward takes it: (n,) for one corner, else (n, C)."""
    return x[:, 0] if x.ndim == 2 and x.shape[1] == 1 else x
