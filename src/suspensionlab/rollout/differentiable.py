"""The closed loop of `rollout.Rollout`, differentiable through the controller (float64).

For any vehicle whose plant is linear (`vehicle.linear.linear_plant`: the quarter, half and
full car, with or without tyre damping), the seed's (c_a, k_a) actuator or the force
actuator, every observation set (`rollout.observations`), actuator dynamics (delay, lag,
rate limit, semi-active range), sensor errors (noise, bias, delay) and preview sensors.

`DifferentiableRollout.run` drives `Rollout` itself: the episode's numbers are the engine's
(the actor is called once per step on what it reads). Where gradients are on and the
actor's actions need one, the episode is one node of the autograd graph (`Episode`):
its inputs are the actions (each step's actor call on its own small graph), its outputs the
states, settings, observations and true-time body accelerations, and its backward is the
reverse sweep of the loop written out by hand (`rollout.adjoint`: the RK4 steps, the
actuator's stages, the action map, the sensors and the observation in reverse, the actor's
∂a/∂obs by its own graph). The heave velocity, the seed-sampled a_b, the deflections and
the tyre forces are then taken from the states and settings by the plant's rows, on the
graph.

`DifferentiableRollout.run_autograd` is the same loop built op by op from the same
definitions as torch operations (autograd gives its gradient); it is the reference the sweep
is pinned to, and the path for a gradient with respect to the road heights. Per control
step k, as `Rollout.step`:

1. the action a_k = actor(o_k) is mapped to the commanded setting by the one action map
   (`vehicle.params.make_action_map`, here on tensors; per corner (c_a, k_a) in the
   action's corner-major order, or u = F_max·a); an actuator model (`ActuatorModel`:
   delay → lag → rate limit → semi-active range) turns it into the realised setting with
   the stages `ActuatorModel.build` makes and their update statements
   (`actuation.dynamics`); each corner's total stiffness K_c = k_s,c + k_a,c and damping
   C_c = c_s,c + c_a,c, held over the step;
2. the outputs of the step at the state of t_k with that setting: the heave velocity v_b,
   the deflections d = D·s and the seed-sampled heave acceleration a_b = A(K, C)[h]·s +
   B_force[h]·u;
3. the plant: with the setting and one road sub-step's force held, one RK4 step of length
   h on ṡ = A·s + b is exactly s' = M·s + h·P·b, M = I + hA·P,
   P = I + hA/2·(I + hA/3·(I + hA/4)) (RK4 on a linear system with a held input), so the
   step's `internal_steps` RK4 steps per sub-step are matrix maps; the road force of
   sub-step j is k_t·x_r,j (+ c_t·ẋ_r,j where the tyre damps, ẋ_r,j the sub-step's
   difference quotient), b = B_road·f_r + B_force·u. The true-time heave acceleration of
   each internal step is taken at its cubic Hermite midpoint ½(s + s') + h/8·A·(s − s'),
   as `vehicle.quarter_car.midpoint_a_b` and the cars' dense kernels take it;
4. the sensors read the state of t_{k+1} with the setting of step k (per corner the body
   point's velocity and acceleration, the wheel's velocity, the deflection: rows read off
   the linear plant), the road of t_{k+1} and the preview (the ideal one off the same road
   grid on the graph; any other `PreviewModel` by its own `PreviewSensor`, the same draws
   in the same order: it does not depend on the actor), `observations.build` lays out the
   observation, and a sensor model (`SensorModel`) adds its bias and the noise table its
   `Sensor` draws, read `delay` steps late, to the measured columns.

The road heights are `rollout.engine.sample_roads`' (the grid `Rollout.reset` takes), so the
same heights feed both loops; tests/test_rollout_differentiable.py pins both paths' states,
observations, settings, v_b, both a_b, the body's true-time accelerations, deflections and
tyre forces to a `Rollout` run driven by the same actor for every configuration, the sweep's
gradients to autograd's through `run_autograd` and both to finite differences.

The plant is linear by construction, so it equals `Rollout` wherever `Rollout`'s model is
linear: every `Nonlinearities` term off (the default: the tyre then pulls when unloaded,
in both loops alike). Refused with one InputError line, never approximated: a nonlinear
plant (``params.nonlinear`` active), sensor quantisation (its gradient is zero almost
everywhere), parameters per car (the envs' parameter spread), built `Actuator`/`Sensor`
objects instead of specs; the rewards, terminations (stroke) and the comfort reward's
filter are not computed here (the trainer's objective is).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import torch
from torch.autograd.function import once_differentiable

from ..actuation import ActuatorModel, Chain, Delay, Lag, RateLimit, SemiActive, SensorModel
from ..actuation.dynamics import lag_gain, lag_update, rate_update, semi_active_update
from ..actuation.preview import PreviewModel
from ..common.validation import InputError
from ..vehicle.linear import linear_plant
from ..vehicle.params import make_action_map
from ..vehicle.quarter_car import internal_steps
from . import observations
from .adjoint import Recorder, Tape, damping_rows, kernel_rows
from .engine import Rollout, road_rows

TORCH_MAP = make_action_map(lambda a: a.clamp(-1.0, 1.0), torch.where)
"""The one action map on torch tensors: (setting_of, force_of)."""


@dataclass(frozen=True, eq=False)
class Trajectory:
    """One batched episode of n cars over T steps (float64 tensors on the autograd graph)."""

    state: torch.Tensor
    """(n, T + 1, S): the state at t_0 … t_T, in the model's `state_names` order."""
    setting: torch.Tensor
    """(n, T, n_actuators): the setting of each step, in the model's `actuator_names` order."""
    obs: torch.Tensor
    """(n, T, d): the observation the actor read at t_k."""
    v_b: torch.Tensor
    """(n, T): heave velocity at t_k [m/s] (`SimulationRecord.v_b`)."""
    a_b: torch.Tensor
    """(n, T): heave acceleration at t_k with step k's setting [m/s²], the seed's sample
    (`SimulationRecord.a_b`)."""
    a_b_dense: torch.Tensor
    """(n, T, q): heave acceleration in true time, at the middle of each internal RK4 step
    [m/s²] (`SimulationRecord.a_b_dense`)."""
    deflection: torch.Tensor
    """(n, T, C): suspension deflection of each corner at t_k [m]."""
    tyre_force: torch.Tensor
    """(n, T, C): dynamic tyre force k_t·(x_r − x_w) + c_t·(ẋ_r − ẋ_w) of each corner at t_k
    [N] (the road of t_k, the first sub-step's road velocity: `VehicleModel.outputs`)."""
    body_dense: torch.Tensor
    """(n, T, q, B): the body's accelerations in true time, per body DOF (heave [m/s²],
    pitch, roll [rad/s²]; B = 1 on the quarter car), where `a_b_dense` is heave's."""
    seat_lever: np.ndarray
    """(B,): the seat's displacement per body DOF (`params.seat_lever`; [1.0] on the quarter
    car): a_seat = body_dense @ seat_lever (`SimulationRecord`'s ``a_seat_dense``)."""

    @property
    def a_seat_dense(self) -> torch.Tensor:
        """(n, T, q): the seat's vertical acceleration in true time [m/s²]."""
        return self.body_dense @ torch.as_tensor(self.seat_lever, dtype=torch.float64)


class TorchController:
    """A torch actor (obs (n, d) float64 → action (n, n_actuators) in [−1, 1]) as a
    `Controller`, to drive `Rollout`/`simulate` with the actor the twin differentiates."""

    name = "torch-actor"

    def __init__(self, actor: Callable[[torch.Tensor], torch.Tensor], observation: str) -> None:
        self.actor = actor
        self.observation = observation

    def reset(self, n: int, rng: np.random.Generator | None = None) -> None:
        """Stateless: nothing to clear."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return self.actor(torch.as_tensor(obs, dtype=torch.float64)).numpy()


def _clip(x, lo, hi):
    """np.clip's min(max(x, lo), hi) on tensors (bounds tensors or numbers)."""
    return torch.minimum(torch.maximum(x, torch.as_tensor(lo, dtype=x.dtype)),
                         torch.as_tensor(hi, dtype=x.dtype))


class _Actuation:
    """The stages of a built `Actuator` (`ActuatorModel.build`) on tensors, in its order:
    the same stage parameters and the same update statements (`actuation.dynamics`)."""

    def __init__(self, built, n: int) -> None:
        self.stages = built.stages if isinstance(built, Chain) else (built,)
        self.n, self.n_actuators = n, built.n_actuators
        for st in self.stages:
            if not isinstance(st, (Delay, Lag, RateLimit, SemiActive)):
                raise InputError(f"actuator stage {type(st).__name__}: the differentiable "
                                 "closed loop takes Delay, Lag, RateLimit and SemiActive")

    def start(self) -> list:
        """Each stage's state at rest (the passive setting 0)."""
        zero = torch.zeros(self.n, self.n_actuators, dtype=torch.float64)
        return [[zero] * st.steps if isinstance(st, Delay) else zero for st in self.stages]

    def apply(self, state: list, command: torch.Tensor, dt: float) -> torch.Tensor:
        """One control step: the realised setting of `command`; `state` advanced."""
        for i, st in enumerate(self.stages):
            if isinstance(st, Delay):
                buffer = state[i]
                state[i] = buffer[1:] + [command]
                command = buffer[0]
            elif isinstance(st, Lag):
                command = state[i] = lag_update(state[i], command, lag_gain(dt, st.tau))
            elif isinstance(st, RateLimit):
                step = torch.as_tensor(st.rate * dt, dtype=torch.float64)
                command = state[i] = rate_update(state[i], command, step, _clip)
            else:
                command = semi_active_update(command, st.damping, st.stiffness, st.c_min,
                                             st.c_max, _clip, torch.clone)
        return command


class DifferentiableRollout:
    """`Rollout`'s closed loop for one vehicle and configuration, in torch.

    Parameters
    ----------
    model : VehicleModel
        `QuarterCar`, `HalfCar` or `FullCar`, the linear plant (every nonlinear term off),
        either actuator.
    dt : float, [s]
        Control step.
    steps : int
        Control steps per episode T.
    substeps : int
        Road samples per control step fed to the integrator (`Rollout`'s ``substeps``).
    observation : str
        Observation set (`observations`).
    actuator, preview, sensors : optional
        As `Rollout` takes them; only None or an ideal spec (anything else: InputError).
    car_params : sequence, optional
        Parameters per car (`Rollout.set_params`): must be None (one parameter set for
        every car).
    """

    def __init__(self, model, dt: float, steps: int, substeps: int = 1,
                 observation: str = "paper", actuator: ActuatorModel | None = None,
                 preview: PreviewModel | None = None, sensors: SensorModel | None = None,
                 car_params: Sequence | None = None) -> None:
        for spec, kind, what in ((actuator, ActuatorModel, "actuator"),
                                 (sensors, SensorModel, "sensors"),
                                 (preview, PreviewModel, "preview")):
            if spec is not None and not isinstance(spec, kind):
                raise InputError(f"{what} = {spec!r}: the differentiable closed loop takes "
                                 f"a {kind.__name__} spec or None")
        if sensors is not None and not all(q == 0 for q in np.ravel(sensors.quantum)):
            raise InputError(f"sensor quantum = {sensors.quantum}: the differentiable closed "
                             "loop does not quantise (a quantiser's gradient is zero almost "
                             "everywhere)")
        self.actuator_spec = None if actuator is None or actuator.ideal else actuator
        self.sensor_spec = None if sensors is None or sensors.ideal else sensors
        self.preview_spec = None if preview is None or preview.ideal else preview
        if car_params is not None:
            raise InputError("car_params: the differentiable closed loop has one parameter "
                             "set for every car")
        params = getattr(model, "params", None)
        nl = getattr(params, "nonlinear", None)
        if nl is not None and nl.active:
            raise InputError(f"nonlinear = {nl}: the differentiable closed loop needs the "
                             "linear plant (its linear model is its Jacobian at rest)")
        if not (int(steps) >= 1 and int(substeps) >= 1 and float(dt) > 0 and np.isfinite(dt)):
            raise InputError(f"steps = {steps}, substeps = {substeps}, dt = {dt}: need "
                             "steps >= 1, substeps >= 1, dt > 0")
        self.model = model
        self.dt, self.steps, self.m = float(dt), int(steps), int(substeps)
        self.observation = observation
        self.kind, self.n_ahead = observations.parse(observation)
        self.n_road = road_rows(self.steps, self.m, self.n_ahead)
        """Road rows per car and corner the episode reads (`Rollout.n_road`)."""
        self.n_int = internal_steps(self.dt, self.m)
        self.h = self.dt / self.m / self.n_int
        plant = linear_plant(model)
        self.plant = plant
        t = lambda a: torch.tensor(np.asarray(a), dtype=torch.float64)  # noqa: E731
        self.A0, self.AK, self.AC = t(plant.A0), t(plant.AK), t(plant.AC)
        self.B_road, self.B_force = t(plant.B_road), t(plant.B_force)
        self.D = t(plant.deflection)
        self.k_s, self.c_s, self.k_t, self.c_t = (t(x) for x in (plant.k_s, plant.c_s,
                                                                 plant.k_t, plant.c_t))
        self.heave = plant.heave
        self.wheel_v = _wheel_velocities(plant)
        """Index of each corner's wheel velocity in the state (where its road force acts)."""
        V = plant.deflection @ plant.A0                  # ḋ_c = d_c·ṡ: velocity rows
        V[np.arange(plant.n_corners), self.wheel_v] += 1.0      # + ż_w: the body point's
        self.V = t(V)
        """(C, S): each corner's body-point velocity as a row over s."""
        lever = getattr(getattr(model, "params", None), "seat_lever", None)
        self.seat_lever = np.array([1.0]) if lever is None else np.asarray(lever, float)
        self.body = plant.heave + np.arange(self.seat_lever.size)
        """State indices of the body DOFs' velocities (heave first; their rows of ṡ are
        the body's accelerations)."""
        self.wheel_x = self.wheel_v - _velocity_offset(plant)
        """Index of each corner's wheel position (the state: positions, then velocities)."""
        self.force_max = getattr(model, "force_max", None)
        self.uses_road_velocity = bool(model.uses_road_velocity)
        self.R = damping_rows(plant)
        """(C, S): each corner's deflection rate as a row over s (∂A/∂C_c =
        −B_force[:, c]·ḋ_c)."""
        self.rows = kernel_rows(plant, self.R)
        """The plant's sparse factors for the reverse sweep (`adjoint.step_adjoint`)."""

    def _setting(self, action: torch.Tensor) -> torch.Tensor:
        """The commanded setting (n, n_actuators) of actions (n, n_actuators), in the
        model's `actuator_names` order (`VehicleModel.actuator`)."""
        n, nc = action.shape[0], self.plant.n_corners
        if not bool(torch.isfinite(action).all()):
            raise ValueError("action contains non-finite values")
        if self.force_max is not None:
            return TORCH_MAP[1](action, self.force_max)
        p = self.model.params
        a = action.reshape(n, nc, 2)
        c_a, k_a = TORCH_MAP[0](a[..., 0], a[..., 1], p.c_a_min, p.c_a_max, p.k_a_min,
                                p.k_a_max)
        return torch.stack([c_a, k_a], 2).reshape(n, 2 * nc)

    def _split(self, setting: torch.Tensor):
        """(K (n, C), C (n, C), u (n, C) or None): each corner's total stiffness and
        damping and the actuator force of a (realised) setting."""
        n, nc = setting.shape[0], self.plant.n_corners
        if self.force_max is not None:
            return self.k_s.expand(n, nc), self.c_s.expand(n, nc), setting
        a = setting.reshape(n, nc, 2)
        return self.k_s + a[..., 1], self.c_s + a[..., 0], None

    def _A(self, K: torch.Tensor, C: torch.Tensor) -> torch.Tensor:
        """A(K, C) (n, S, S) of each car (`LinearPlant.A_at`)."""
        return (self.A0 + torch.einsum("nc,cij->nij", K, self.AK)
                + torch.einsum("nc,cij->nij", C, self.AC))

    def _sensed(self, s, A, u) -> dict[str, torch.Tensor]:
        """What `VehicleModel.sensors` reads at state s with the setting of A and u."""
        VA = torch.einsum("cs,nst->nct", self.V, A)
        a_b = (VA * s[:, None, :]).sum(2)
        if u is not None:
            a_b = a_b + u @ (self.V @ self.B_force).T
        return {"v_b": s @ self.V.T, "v_w": s[:, self.wheel_v], "deflection": s @ self.D.T,
                "a_b": a_b}

    def _preview_table(self, H: torch.Tensor, roads, speeds, rngs) -> torch.Tensor | None:
        """What the preview sensor reads at t_0 … t_{T−1}, (n, T, C, N) [m], with the same
        sensor, draws and order as `Rollout` (a constant of the actor: the road's); None
        for the ideal preview (read off the grid on the graph)."""
        if self.preview_spec is None or not self.n_ahead:
            return None
        n, m = H.shape[0], self.m
        if speeds is None:
            raise InputError("a preview sensor needs the roads and speeds: run(..., roads, "
                             "speeds)")
        sensor = self.preview_spec.build(n, self.model, self.dt, self.steps, self.n_ahead)
        cars = np.arange(n)
        sensor.reset(cars, roads, speeds, rngs)
        h = H.detach().numpy()
        out = np.empty((n, self.steps, self.plant.n_corners, self.n_ahead))
        for k in range(self.steps):
            t = np.full(n, k)
            if sensor.needs_roads:
                ahead = sensor.true_ahead(cars, t)
            else:
                ahead = h[:, :, (k + np.arange(1, self.n_ahead + 1)) * m]
            out[:, k] = sensor.measure(ahead - h[:, :, k * m][:, :, None], cars)
        return torch.as_tensor(out, dtype=torch.float64)

    def run(self, actor: Callable[[torch.Tensor], torch.Tensor],
            heights: np.ndarray | torch.Tensor, roads: Sequence | None = None,
            speeds: Sequence[float] | None = None,
            preview_rngs: Sequence[np.random.Generator] | None = None,
            sensor_rngs: Sequence[np.random.Generator] | None = None) -> Trajectory:
        """Drive `actor` over n roads for `steps` steps from rest; the episode on the graph.

        `Rollout` runs the episode, the actor called once per step (on its own small graph
        where gradients are on); where the actions need a gradient the episode becomes one
        node of the graph whose backward is the reverse sweep (`rollout.adjoint`). Heights
        that need a gradient take `run_autograd`.

        Parameters
        ----------
        actor : callable
            obs (n, d) float64 tensor → action (n, n_actuators) in [−1, 1] (a torch module).
        heights : ndarray or Tensor, shape (n, C, n_road), [m]
            Road under each corner at the sub-step grid, `rollout.engine.sample_roads` with
            ``n_samples = n_road`` (what `Rollout.reset` takes).
        roads, speeds, preview_rngs : optional
            As `Rollout.reset` takes them, for a preview sensor (its range, the road off the
            grid, its noise: by default car i's from SeedSequence([seed, i])).
        sensor_rngs : sequence of numpy.random.Generator, optional
            One per car: its sensor noise (`Rollout.reset`); by default a fresh sensor's own
            generator, the draws of a new `Rollout`'s first reset.
        """
        H = self._heights(heights)
        if H.requires_grad and torch.is_grad_enabled():
            return self.run_autograd(actor, H, roads, speeds, preview_rngs, sensor_rngs)
        model, n, A = self.model, H.shape[0], self.model.n_actuators
        preview = self.preview_spec if self.n_ahead else None
        if preview is not None and speeds is None:
            raise InputError("a preview sensor needs the roads and speeds: run(..., roads, "
                             "speeds)")
        h = H.detach().numpy()
        built = None if self.actuator_spec is None else self.actuator_spec.build(n, model)
        recorder = Recorder(built, n, A)
        loop = Rollout(model, n, self.dt, self.steps, self.m, self.observation, dense=True,
                       actuator=recorder, preview=preview, sensors=self.sensor_spec)
        obs = loop.reset(np.arange(n), np.ascontiguousarray(h[:, :, :self.n_road]), roads,
                         speeds, rngs=preview_rngs, sensor_rngs=sensor_rngs)
        graph = torch.is_grad_enabled()
        states, actions, seen, dense, graphs = [loop.state], [], [], [], []
        for _ in range(self.steps):
            x = torch.from_numpy(obs)
            if graph:                      # the actor's own graph of the step, for the sweep
                x.requires_grad_(True)
                a = actor(x)
                graph = isinstance(a, torch.Tensor) and a.requires_grad
                graphs.append((x, a))
            else:
                with torch.no_grad():
                    a = actor(x)
            a = np.array(a.detach().numpy() if isinstance(a, torch.Tensor) else a,
                         dtype=np.float64)
            res = loop.step(a)             # Rollout refuses a non-finite action
            seen.append(obs)
            actions.append(a)
            states.append(loop.state)      # a new array each step
            dense.append(res.dense)
            obs = res.obs
        body = [k for k in ("a_b", "a_pitch", "a_roll") if k in dense[0]]
        out = [torch.from_numpy(np.stack(x, 1)) for x in (states, recorder.settings, seen)]
        out.append(torch.from_numpy(np.stack([np.stack([r[k] for r in dense], 1)
                                              for k in body], 3)))
        if graph:
            tape = Tape(self, _actor_vjp(graphs), h, out[0].numpy(), np.stack(actions, 1),
                        out[1].numpy(), out[2].numpy(), recorder,
                        0 if loop.sensors is None else loop.sensors.spec.delay,
                        self._n_measured())
            out = Episode.apply(torch.stack([a for _, a in graphs], 1), tape, *out)
        return self._trajectory(H, *out)

    def _heights(self, heights) -> torch.Tensor:
        """The road grid as float64 (InputError for a shape the episode cannot read)."""
        nc = self.plant.n_corners
        H = torch.as_tensor(heights, dtype=torch.float64)
        if H.ndim != 3 or H.shape[1] != nc or H.shape[2] < self.n_road:
            raise InputError(f"heights of shape {tuple(H.shape)}: need (n, {nc}, >= "
                             f"{self.n_road}) for {self.steps} steps of {self.m} sub-steps "
                             f"and {self.n_ahead} samples ahead (sample_roads)")
        return H

    def _n_measured(self) -> int:
        """The observation's measured columns (all but a preview block)."""
        blocks = observations.layout(self.observation, self.plant.n_states,
                                     self.plant.n_corners)
        return blocks["preview"].start if "preview" in blocks else max(
            b.stop for b in blocks.values())

    def _trajectory(self, H, state, setting, obs, body_dense) -> Trajectory:
        """The `Trajectory` of recorded states, settings, observations and true-time body
        accelerations: v_b, a_b, the deflections and tyre forces from the plant's rows."""
        T, m = self.steps, self.m
        s = state[:, :T]
        K, C, u = self._split(setting.reshape(-1, setting.shape[-1]))
        K, C = (x.reshape(*s.shape[:2], -1) for x in (K, C))
        d = s @ self.D.T
        force = -K * d - C * (s @ torch.as_tensor(self.R).T)
        if u is not None:
            force = force + u.reshape(*s.shape[:2], -1)
        a_b = s @ self.A0[self.heave] + force @ self.B_force[self.heave]
        x_r = H[:, :, 0:T * m:m].transpose(1, 2)                      # (n, T, C)
        v_rel = -s[..., self.wheel_v]
        if self.uses_road_velocity:
            v_rel = v_rel + (H[:, :, 1:T * m + 1:m] - H[:, :, 0:T * m:m]).transpose(1, 2) / (
                self.dt / m)
        tyre = self.k_t * (x_r - s[..., self.wheel_x]) + self.c_t * v_rel
        return Trajectory(state, setting, obs, s[..., self.heave], a_b, body_dense[..., 0], d,
                          tyre, body_dense, self.seat_lever)

    def run_autograd(self, actor: Callable[[torch.Tensor], torch.Tensor],
            heights: np.ndarray | torch.Tensor, roads: Sequence | None = None,
            speeds: Sequence[float] | None = None,
            preview_rngs: Sequence[np.random.Generator] | None = None,
            sensor_rngs: Sequence[np.random.Generator] | None = None) -> Trajectory:
        """`run` as a graph of torch operations, step by step (autograd's gradient: the
        reference the reverse sweep is pinned to; also any gradient with respect to the
        heights).

        Parameters
        ----------
        actor : callable
            obs (n, d) float64 tensor → action (n, n_actuators) in [−1, 1] (a torch module).
        heights : ndarray or Tensor, shape (n, C, n_road), [m]
            Road under each corner at the sub-step grid, `rollout.engine.sample_roads` with
            ``n_samples = n_road`` (what `Rollout.reset` takes).
        roads, speeds, preview_rngs : optional
            As `Rollout.reset` takes them, for a preview sensor (its range, the road off the
            grid, its noise: by default car i's from SeedSequence([seed, i])).
        sensor_rngs : sequence of numpy.random.Generator, optional
            One per car: its sensor noise (`Rollout.reset`); by default a fresh sensor's own
            generator, the draws of a new `Rollout`'s first reset.
        """
        model, m, dt, h = self.model, self.m, self.dt, self.h
        nc, S = self.plant.n_corners, self.plant.n_states
        H = torch.as_tensor(heights, dtype=torch.float64)
        if H.ndim != 3 or H.shape[1] != nc or H.shape[2] < self.n_road:
            raise InputError(f"heights of shape {tuple(H.shape)}: need (n, {nc}, >= "
                             f"{self.n_road}) for {self.steps} steps of {m} sub-steps and "
                             f"{self.n_ahead} samples ahead (sample_roads)")
        n = H.shape[0]
        table = self._preview_table(H, roads, speeds, preview_rngs)
        built = None if self.actuator_spec is None else self.actuator_spec.build(n, model)
        actuation = None if built is None else _Actuation(built, n)
        act_state = None if actuation is None else actuation.start()
        blocks = observations.layout(self.observation, S, nc)
        d = max(b.stop for b in blocks.values())
        n_measured = blocks["preview"].start if "preview" in blocks else d
        sensor = (None if self.sensor_spec is None
                  else self.sensor_spec.build(n, d, self.steps, n_measured))
        if sensor is not None:
            sensor.reset(np.arange(n), sensor_rngs)
            bias = torch.as_tensor(sensor.bias, dtype=torch.float64)
            noise = (None if sensor.noise is None
                     else torch.as_tensor(sensor.noise, dtype=torch.float64))
        readings: list[torch.Tensor] = []
        eye = torch.eye(S, dtype=torch.float64)
        s = torch.as_tensor(model.initial_state(H[:, :, 0].detach().numpy()),
                            dtype=torch.float64)
        A = self._A(self.k_s.expand(n, nc), self.c_s.expand(n, nc))     # setting 0: passive
        x_r, v_r, prev_v_r = H[:, :, 0], H.new_zeros(n, nc), H.new_zeros(n, nc)
        sensed = self._sensed(s, A, None)
        prev_v_b, prev_v_w = sensed["v_b"], sensed["v_w"]
        body = torch.as_tensor(self.body)
        bb_road, bb_force = self.B_road[body], self.B_force[body]            # (B, C)
        bh_force = self.B_force[self.heave]
        states, settings, obs_seen, v_b, a_b, dense, defl = [s], [], [], [], [], [], []
        tyre = []
        for k in range(self.steps):
            preview = None
            if table is not None:
                preview = table[:, k]
            elif self.n_ahead:
                rows = (k + torch.arange(1, self.n_ahead + 1)) * m
                preview = H[:, :, rows] - x_r[:, :, None]
            obs = observations.build(self.observation, observations.Signals(
                state=s, v_b=sensed["v_b"], v_w=sensed["v_w"], deflection=sensed["deflection"],
                a_b=sensed["a_b"], x_r=x_r, v_r=v_r, prev_v_b=prev_v_b, prev_v_w=prev_v_w,
                prev_v_r=prev_v_r, preview=preview))
            if sensor is not None:           # y = x + b + σ·ε on the measured columns, read D late
                y = obs[:, :n_measured] + bias
                if noise is not None:
                    y = y + noise[:, k]
                readings.append(y)
                obs = torch.cat([readings[max(k - sensor.spec.delay, 0)],
                                 obs[:, n_measured:]], 1)
            setting = self._setting(actor(obs))
            if actuation is not None:
                setting = actuation.apply(act_state, setting, dt)
            K, C, u = self._split(setting)
            A = self._A(K, C)
            a_row = A[:, self.heave]                                    # (n, S)
            force_h = 0.0 if u is None else u @ bh_force
            obs_seen.append(obs)
            settings.append(setting)
            v_b.append(s[:, self.heave])
            defl.append(s @ self.D.T)
            a_b.append((a_row * s).sum(1) + force_h)
            hA = h * A
            P = eye + hA / 2 @ (eye + hA / 3 @ (eye + hA / 4))
            M = eye + hA @ P
            rows_b = A[:, body]                                         # (n, B, S)
            aA = torch.einsum("nbs,nst->nbt", rows_b, hA) / 8.0         # h/8·A[body]·A
            w0, w1 = 0.5 * rows_b + aA, 0.5 * rows_b - aA
            window = H[:, :, k * m:k * m + m + 2]
            v_sub = torch.diff(window, dim=2)[:, :, :m] / (dt / m)
            f_r = self.k_t[:, None] * window[:, :, :m]
            if self.uses_road_velocity:
                f_r = f_r + self.c_t[:, None] * v_sub
            tyre.append(self.k_t * (window[:, :, 0] - s[:, self.wheel_x])
                        + self.c_t * ((v_sub[:, :, 0] if self.uses_road_velocity else 0.0)
                                      - s[:, self.wheel_v]))
            b = torch.einsum("sc,ncj->nsj", self.B_road, f_r)           # (n, S, m)
            if u is not None:
                b = b + (u @ self.B_force.T)[:, :, None]
            g = h * (P @ b)
            acc_in = torch.einsum("bc,ncj->nbj", bb_road, f_r)   # ṡ[body]'s inputs (n, B, m)
            if u is not None:
                acc_in = acc_in + (u @ bb_force.T)[:, :, None]
            step_dense = []
            for j in range(m):
                for _ in range(self.n_int):
                    s1 = (M @ s[:, :, None])[:, :, 0] + g[:, :, j]
                    step_dense.append(torch.einsum("nbs,ns->nb", w0, s)
                                      + torch.einsum("nbs,ns->nb", w1, s1) + acc_in[:, :, j])
                    s = s1
            dense.append(torch.stack(step_dense, 1))
            states.append(s)
            x_r_next = window[:, :, m]
            prev_v_r, v_r = v_r, (x_r_next - x_r) / dt
            x_r = x_r_next
            prev_v_b, prev_v_w = sensed["v_b"], sensed["v_w"]
            sensed = self._sensed(s, A, u)
        body_dense = torch.stack(dense, 1)
        return Trajectory(torch.stack(states, 1), torch.stack(settings, 1),
                          torch.stack(obs_seen, 1), torch.stack(v_b, 1), torch.stack(a_b, 1),
                          body_dense[..., 0], torch.stack(defl, 1), torch.stack(tyre, 1),
                          body_dense, self.seat_lever)


def _actor_vjp(graphs: list) -> Callable[[int, np.ndarray], np.ndarray]:
    """λ_obs = (∂a/∂obs)^T·λ_a (n, d) at step k by that step's graph (obs, action)."""

    def vjp(k: int, lam: np.ndarray) -> np.ndarray:
        obs, action = graphs[k]
        (g,) = torch.autograd.grad(action, obs, torch.from_numpy(lam), retain_graph=True,
                                   allow_unused=True)
        return np.zeros(obs.shape) if g is None else g.numpy()

    return vjp


class Episode(torch.autograd.Function):
    """The recorded episode as one node of the graph: input the actions (n, T, A) (each
    step's on the actor's graph), outputs (state, setting, obs, body_dense) as recorded;
    backward the reverse sweep (`adjoint.Tape.backward`; first derivatives only)."""

    @staticmethod
    def forward(ctx, actions, tape, state, setting, obs, dense):
        ctx.tape = tape
        return state.clone(), setting.clone(), obs.clone(), dense.clone()

    @staticmethod
    @once_differentiable
    def backward(ctx, g_state, g_setting, g_obs, g_dense):
        np_of = lambda g: None if g is None else g.detach().numpy()  # noqa: E731
        lam = ctx.tape.backward(np_of(g_state), np_of(g_setting), np_of(g_obs),
                                np_of(g_dense))
        return torch.from_numpy(lam), None, None, None, None, None


def _velocity_offset(plant) -> int:
    """Offset of the velocities in the state (positions first, then their rates)."""
    return plant.n_states // 2


def _wheel_velocities(plant) -> np.ndarray:
    """Per corner the state index of its wheel's velocity: the one row its road force
    enters (InputError for a plant where it is not one row)."""
    out = []
    for c in range(plant.n_corners):
        rows = np.flatnonzero(plant.B_road[:, c])
        if rows.size != 1:
            raise InputError(f"corner {c}: its road force enters {rows.size} state rows; the "
                             "differentiable closed loop needs one (the wheel's velocity)")
        out.append(int(rows[0]))
    return np.array(out)
