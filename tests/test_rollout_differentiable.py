"""The differentiable closed loop (`rollout.differentiable`) pinned to `Rollout`.

For every configuration it supports (vehicle quarter/half/full × actuator (c_a, k_a)/force
× observation set, road sub-steps, tyre damping; and each realism feature: actuator lag,
delay, rate limit, semi-active range, sensor noise/bias/delay, the preview sensor's noise,
bias, range, spacing and distance basis) a `Rollout` run driven by the same torch actor
gives the same states, observations, v_b, seed-sampled and true-time a_b, the body's
true-time accelerations (seat, pitch, roll), deflections and tyre forces to 1e-9
(absolute, or of the signal's largest value where it exceeds 1; the settings to 1e-8 of
their scale), on both paths (`run`, `run_autograd`); the reverse sweep's gradients
(`run`) are autograd's through the op-by-op loop (`run_autograd`) to 1e-8 and
Richardson-extrapolated central differences to 1e-6; the action map's three
instantiations (numba, numpy, torch) are its specification's values; every other
configuration is refused with one InputError line.

The plant is linear: `Rollout`'s models here have every `Nonlinearities` term off (the
default), so the two loops agree on any road and amplitude (an unloaded tyre pulls in
both); a nonlinear plant is refused.
"""

import dataclasses

import numpy as np
import pytest
import torch

from suspensionlab.actuation import ActuatorModel, SensorModel
from suspensionlab.actuation.preview import PreviewModel
from suspensionlab.common.validation import InputError
from suspensionlab.roads.two_track import iso8608_two_track
from suspensionlab.rollout import observations
from suspensionlab.rollout.differentiable import (
    TORCH_MAP,
    DifferentiableRollout,
    TorchController,
)
from suspensionlab.rollout.engine import Rollout, sample_roads
from suspensionlab.vehicle import full_car, half_car
from suspensionlab.vehicle.corner_car import FullCar, HalfCar
from suspensionlab.vehicle.model import QuarterCar
from suspensionlab.vehicle.nonlinear import Nonlinearities
from suspensionlab.vehicle.params import NUMPY_MAP, QuarterCarParams, action_setting

VEHICLES = ("quarter", "half", "full")
ACTUATORS = ("ka_ca", "force")
OBSERVATIONS = ("paper", "state", "extended", "preview:5", "state-preview:5")
DT = 0.01
F_MAX = 1500.0


@pytest.fixture(autouse=True, scope="module")
def _one_torch_thread():
    """One torch thread (the trainers' default): the loop's ops are tiny, and a thread pool
    on a loaded machine spends seconds waiting on them. Put back after the module."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def _model(vehicle: str, actuator: str, tyre_damping: bool = False):
    f = F_MAX if actuator == "force" else None
    if vehicle == "quarter":
        return QuarterCar(QuarterCarParams(c_w=300.0) if tyre_damping else QuarterCarParams(),
                          force_max=f)
    if vehicle == "half":
        p = half_car.COMMONROAD
        p = dataclasses.replace(p, c_tf=250.0, c_tr=200.0) if tyre_damping else p
        return HalfCar(p, force_max=f)
    p = full_car.COMMONROAD
    p = dataclasses.replace(p, c_tf=250.0, c_tr=200.0) if tyre_damping else p
    return FullCar(p, force_max=f)


def _actor(d: int, n_act: int, seed: int = 0, hidden: int = 8) -> torch.nn.Module:
    """A small random MLP whose actions switch sign and saturate on these roads."""
    g = torch.Generator().manual_seed(seed)
    net = torch.nn.Sequential(torch.nn.Linear(d, hidden), torch.nn.Tanh(),
                              torch.nn.Linear(hidden, n_act), torch.nn.Tanh()).double()
    with torch.no_grad():
        for p in net.parameters():
            p.copy_(torch.randn(p.shape, generator=g, dtype=torch.float64))
        net[0].weight.mul_(30.0)
        net[2].weight.mul_(2.0)
    return net


def _roads(n: int, seed: int = 0):
    """Two-track ISO E roads (the standard protocol's kind; a quarter or half car reads the
    left track)."""
    return [iso8608_two_track("E", 60.0, np.random.default_rng(seed + i), track=1.4)
            for i in range(n)]


def _reference(model, actor, observation, steps, substeps, roads, speeds, **realism):
    """`Rollout` driven by the actor (as a Controller): what the twin must reproduce."""
    loop = Rollout(model, len(roads), DT, steps, substeps, observation, dense=True, **realism)
    heights = sample_roads(roads, speeds, model, DT / substeps, loop.n_road)
    obs = loop.reset(np.arange(len(roads)), heights, roads, speeds)
    ctl = TorchController(actor, observation)
    ctl.reset(len(roads))
    rec = {k: [] for k in ("obs", "action", "setting", "v_b", "a_b", "a_b_dense", "deflection",
                           "tyre_force", "body_dense", "a_seat_dense")}
    states = [loop.state.copy()]
    for _ in range(steps):
        action = ctl.act(obs)
        res = loop.step(action)
        rec["obs"].append(obs)
        rec["action"].append(action)
        rec["setting"].append(np.stack([np.reshape(res.outputs[name], (len(roads), -1))
                                        for name in ("c_a", "k_a")], 2).reshape(len(roads), -1)
                              if model.force_max is None else
                              np.reshape(res.outputs["u"], (len(roads), -1)))
        for name in ("v_b", "a_b", "deflection", "tyre_force"):
            rec[name].append(np.reshape(res.outputs[name], (len(roads), -1)))
        rec["a_b_dense"].append(res.dense["a_b"])
        rec["body_dense"].append(np.stack([res.dense[k] for k in ("a_b", "a_pitch", "a_roll")
                                           if k in res.dense], 2))
        rec["a_seat_dense"].append(res.dense.get("a_seat", res.dense["a_b"]))
        states.append(loop.state.copy())
        obs = res.obs
    out = {k: np.stack(v, 1) for k, v in rec.items()}
    out["state"] = np.stack(states, 1)
    out["v_b"], out["a_b"] = out["v_b"][..., 0], out["a_b"][..., 0]
    return out, heights


def _compare(vehicle, kind, observation, substeps=2, tyre_damping=False, steps=50, n=3,
             **realism):
    model = _model(vehicle, kind, tyre_damping)
    d = observations.dimension(observation, model.n_states, model.n_corners)
    actor = _actor(d, model.n_actuators, seed=VEHICLES.index(vehicle))
    roads, speeds = _roads(n), [8.0, 12.0, 15.0][:n]
    ref, heights = _reference(model, actor, observation, steps, substeps, roads, speeds,
                              **realism)
    twin = DifferentiableRollout(model, DT, steps, substeps, observation, **realism)
    # The pin has power only where the actions act: both signs of every column, so both
    # sides of the action map (each bound) are exercised.
    a = ref["action"].reshape(-1, model.n_actuators)
    assert (a.max(0) > 0.2).all() and (a.min(0) < -0.2).all(), (a.min(0), a.max(0))
    dev = {}
    for run in (twin.run, twin.run_autograd):
        with torch.no_grad():
            tr = run(actor, heights, roads, speeds)
        got = {"state": tr.state, "obs": tr.obs, "setting": tr.setting, "v_b": tr.v_b,
               "a_b": tr.a_b, "a_b_dense": tr.a_b_dense, "deflection": tr.deflection,
               "tyre_force": tr.tyre_force, "body_dense": tr.body_dense,
               "a_seat_dense": tr.a_seat_dense}
        for name, value in got.items():
            want = ref[name].reshape(value.shape)
            dev[run.__name__, name] = float(np.abs(value.numpy() - want).max())
            # States [m, rad, their rates] and velocities to 1e-9 absolute; accelerations
            # [m/s², rad/s²] (in the outputs and the observations: up to ~1e2 on the wheels)
            # to 1e-9 of their largest value where it exceeds 1. The settings [N·s/m, N/m,
            # N] are the actor's output: its gain (~1e5 N per unit of an observation
            # column, saturating: the action map's both sides are reached) turns the two
            # loops' different rounding of the same arithmetic (~1e-13 after 50 steps)
            # into up to ~3e-7 N, so to 1e-8 of their scale. A wrong term is of the order
            # of the signal. The tyre force [N] is k_t (~2e5 N/m) times a tyre
            # deflection: to 1e-9 of its scale.
            scale = float(np.abs(want).max())
            atol = (1e-8 * scale if name == "setting"
                    else 1e-9 * max(1.0, scale))
            np.testing.assert_allclose(value.numpy(), want, rtol=0, atol=atol,
                                       err_msg=f"{run.__name__}: {name}")
    return dev


@pytest.mark.parametrize("observation", OBSERVATIONS)
@pytest.mark.parametrize("actuator", ACTUATORS)
@pytest.mark.parametrize("vehicle", VEHICLES)
def test_the_twin_is_the_rollout(vehicle, actuator, observation):
    """States, observations, settings, v_b, both a_b and deflections equal `Rollout`'s to
    1e-9 (two road sub-steps per control step: the road held over each)."""
    _compare(vehicle, actuator, observation)


@pytest.mark.parametrize("actuator", ACTUATORS)
@pytest.mark.parametrize("vehicle", VEHICLES)
def test_the_twin_is_the_rollout_with_tyre_damping(vehicle, actuator):
    """With tyre damping the road velocity of each sub-step enters the road force, as in
    `Rollout` (one sub-step per control step here: the seed's hold)."""
    _compare(vehicle, actuator, "extended", substeps=1, tyre_damping=True)


REALISM = {
    "lag": dict(actuator=ActuatorModel(lag=0.02)),
    "delay": dict(actuator=ActuatorModel(delay=2)),
    "rate": dict(actuator=ActuatorModel(rate=20.0)),
    "lag+delay+rate": dict(actuator=ActuatorModel(lag=0.015, delay=1, rate=30.0)),
    "semi-active": dict(actuator=ActuatorModel(semi_active=(50.0, 550.0))),
    "sensor-noise": dict(sensors=SensorModel(noise=0.02, seed=5)),
    "sensor-bias": dict(sensors=SensorModel(bias=0.01)),
    "sensor-delay": dict(sensors=SensorModel(delay=2)),
    "sensor-all": dict(sensors=SensorModel(noise=0.01, bias=-0.005, delay=1, seed=2)),
    "preview-noise": dict(preview=PreviewModel(noise=0.002, bias=0.001, seed=3)),
    "preview-range": dict(preview=PreviewModel(range=0.3, beyond="hold")),
    "preview-spacing": dict(preview=PreviewModel(spacing=0.02)),
    "preview-distance": dict(preview=PreviewModel(basis="distance", spacing=0.1, range=0.35)),
}
"""Each realism feature alone, and combined: actuator dynamics, sensor errors, the preview
sensor off the grid and in error."""


@pytest.mark.parametrize("feature", sorted(REALISM))
@pytest.mark.parametrize("actuator", ACTUATORS)
@pytest.mark.parametrize("vehicle", VEHICLES)
def test_the_twin_is_the_rollout_with_realism(vehicle, actuator, feature):
    """With actuator dynamics, sensor errors or a real preview sensor the twin is `Rollout`
    as before (to 1e-9): the same stages, the same noise draws in the same order. The
    preview features on the ``state-preview:4`` set, the others on ``extended``."""
    kw = REALISM[feature]
    if feature == "semi-active" and actuator == "force":
        pytest.skip("the semi-active damper is a (c_a, k_a) actuator; Rollout refuses it too")
    observation = "state-preview:4" if "preview" in kw else "extended"
    _compare(vehicle, actuator, observation, substeps=1, steps=40, n=2, **kw)


def test_the_realism_features_change_the_loop():
    """Each feature moves the trajectory (so its pin above has power): the states differ
    from the ideal loop's by more than 1e-6 somewhere."""
    model = _model("half", "ka_ca")
    obs = "state-preview:4"
    d = observations.dimension(obs, model.n_states, model.n_corners)
    actor = _actor(d, model.n_actuators, seed=1)
    roads, speeds = _roads(2), [8.0, 12.0]
    twin = DifferentiableRollout(model, DT, 40, 1, obs)
    heights = sample_roads(roads, speeds, model, DT, twin.n_road)
    with torch.no_grad():
        ideal = twin.run(actor, heights, roads, speeds)
        for feature, kw in REALISM.items():
            tr = DifferentiableRollout(model, DT, 40, 1, obs, **kw).run(actor, heights, roads,
                                                                        speeds)
            assert float((tr.state - ideal.state).abs().max()) > 1e-6, feature


def _loss(twin, actor, heights):
    tr = twin.run(actor, heights)
    return tr.v_b.abs().mean() + 1e-2 * (tr.a_b_dense ** 2).mean() + 1e-2 * (tr.a_b ** 2).mean()


GRADIENT_CASES = [(v, a, o, None) for v in VEHICLES for a in ACTUATORS
                  for o in ("extended", "state-preview:3")] + [
    (v, "ka_ca", "state-preview:3", f) for v in ("half", "full")
    for f in ("lag+delay", "sensor-all", "preview-noise")]
"""Every vehicle × actuator on a causal and a preview set; the cars with actuator dynamics,
sensor errors and a noisy preview (the rate limit and the semi-active range are clips: exact
gradients away from their kinks, which a finite difference may straddle)."""


@pytest.mark.parametrize(("vehicle", "actuator", "observation", "feature"), GRADIENT_CASES)
def test_gradients_are_finite_differences(vehicle, actuator, observation, feature):
    """∂(mean v_b² + mean a_b² true-time and sampled: smooth)/∂weights by autograd equals central
    differences (float64, Richardson-extrapolated from steps 1e-3 and 5e-4 on weights of
    order 1: error O(step⁴); a tiny actor, 8 steps) to 1e-6 relative plus 1e-9 of the
    largest component. A plain central difference at 1e-6 drowns in the loop's rounding
    (2e-4 relative scatter); the largest deviation seen here is 3e-7. A wrong or missing
    term moves a gradient by orders of magnitude more."""
    model = _model(vehicle, actuator)
    steps, m = 8, 2
    d = observations.dimension(observation, model.n_states, model.n_corners)
    actor = _actor(d, model.n_actuators, seed=7, hidden=4)
    with torch.no_grad():
        actor[0].weight.mul_(0.1)                 # smooth: no saturation to hide a term
    kw = {"lag+delay": dict(actuator=ActuatorModel(lag=0.015, delay=1))}.get(
        feature, REALISM.get(feature, {}))
    twin = DifferentiableRollout(model, DT, steps, m, observation, **kw)
    roads, speeds = _roads(2, seed=3), [10.0, 14.0]
    heights = sample_roads(roads, speeds, model, DT / m, twin.n_road)

    def loss_of() -> torch.Tensor:
        tr = twin.run(actor, heights, roads, speeds)
        return (1e2 * (tr.v_b ** 2).mean() + 1e-2 * (tr.a_b_dense ** 2).mean()
                + 1e-2 * (tr.a_b ** 2).mean())

    loss = loss_of()
    params = list(actor.parameters())
    grads = torch.autograd.grad(loss, params)
    rng = np.random.default_rng(0)
    eps = 1e-3
    checked = 0
    scale = max(float(g.abs().max()) for g in grads)
    for p, g in zip(params, grads, strict=True):
        flat, gflat = p.data.view(-1), g.view(-1)
        for i in rng.choice(flat.numel(), size=min(3, flat.numel()), replace=False):
            old = float(flat[i])

            def central(step: float, flat=flat, i=i, old=old) -> float:
                with torch.no_grad():
                    flat[i] = old + step
                    up = float(loss_of())
                    flat[i] = old - step
                    down = float(loss_of())
                    flat[i] = old
                return (up - down) / (2 * step)

            fd = (4 * central(eps / 2) - central(eps)) / 3        # Richardson: O(step⁴)
            assert abs(float(gflat[i]) - fd) <= 1e-6 * abs(fd) + 1e-9 * scale, (
                p.shape, i, float(gflat[i]), fd)
            checked += 1
    assert checked >= 10 and float(loss.detach()) > 0 and scale > 0


FIELDS = ("state", "setting", "obs", "v_b", "a_b", "a_b_dense", "deflection", "tyre_force",
          "a_seat_dense", "body_dense")


def _every_field_loss(tr) -> torch.Tensor:
    """A smooth loss on every output of the trajectory, each term O(1) on these roads."""
    scale = {"state": 1e2, "setting": 1e-6, "obs": 1.0, "v_b": 1e2, "a_b": 1e-2,
             "a_b_dense": 1e-2, "deflection": 1e3, "tyre_force": 1e-6, "a_seat_dense": 1e-2,
             "body_dense": 1e-2}
    return sum(scale[f] * (getattr(tr, f) ** 2).mean() for f in FIELDS)


SWEEP_CASES = ([(v, a, o, None, 2) for v in VEHICLES for a in ACTUATORS for o in OBSERVATIONS]
               + [(v, a, "extended", "tyre-damping", 1) for v in VEHICLES for a in ACTUATORS]
               + [(v, a, "state-preview:4" if f.startswith("preview") else "extended", f, 1)
                  for f in sorted(REALISM) for v, a in (("quarter", "ka_ca"), ("full", "ka_ca"),
                                                        ("full", "force"))
                  if not (f == "semi-active" and a == "force")])
"""Every vehicle × actuator × observation set; tyre damping; each realism feature on the
quarter and the full car (the sweep's code is the same for every vehicle but the plant's
rows)."""


class _ScaledActor(torch.nn.Module):
    """1.3·tanh(MLP(obs / rms)): reads every column at its own scale and acts in
    (−1.3, 1.3), so the action map's clip is active part of the time."""

    def __init__(self, rms: torch.Tensor, n_act: int, seed: int) -> None:
        super().__init__()
        g = torch.Generator().manual_seed(seed)
        d = rms.shape[0]
        self.rms = torch.where(rms > 0, rms, torch.ones_like(rms))
        self.net = torch.nn.Sequential(torch.nn.Linear(d, 8), torch.nn.Tanh(),
                                       torch.nn.Linear(8, n_act), torch.nn.Tanh()).double()
        with torch.no_grad():
            for p in self.net.parameters():
                p.copy_(torch.randn(p.shape, generator=g, dtype=torch.float64))
            self.net[0].weight.mul_(1.0 / d ** 0.5)
            self.net[0].bias.zero_()
            self.net[2].weight.mul_(0.7)
            self.net[2].bias.mul_(0.1)        # a ≠ 0 at rest: off the action map's kink

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return 1.3 * self.net(obs / self.rms)


@pytest.mark.parametrize(("vehicle", "actuator", "observation", "feature", "m"), SWEEP_CASES)
def test_the_sweep_is_autograd(vehicle, actuator, observation, feature, m):
    """The reverse sweep's gradient (`run`) of a loss on every trajectory field equals
    autograd's through the loop built op by op (`run_autograd`) to 1e-8 of its largest
    component (12 steps), for an actor whose actions switch sign in most columns and pass
    ±1 part of the time (the clip's both sides). The two forward passes round differently
    (~1e-13, the settings ~1e-10 relative), which the closed loop's gradient amplifies: the
    largest deviation seen is 2.3e-10 (full car, force, extended, lag). A wrong or missing
    term in the sweep moves gradients by orders of magnitude more."""
    model = _model(vehicle, actuator, tyre_damping=feature == "tyre-damping")
    twin = DifferentiableRollout(model, DT, 12, m, observation, **REALISM.get(feature, {}))
    roads, speeds = _roads(2, seed=5), [9.0, 13.0]
    heights = sample_roads(roads, speeds, model, DT / m, twin.n_road)
    with torch.no_grad():
        passive = twin.run(lambda o: torch.zeros(o.shape[0], model.n_actuators,
                                                 dtype=torch.float64), heights, roads, speeds)
    rms = passive.obs.reshape(-1, passive.obs.shape[-1]).pow(2).mean(0).sqrt()
    actor = _ScaledActor(rms, model.n_actuators, seed=1)
    params = list(actor.parameters())
    got = torch.autograd.grad(_every_field_loss(twin.run(actor, heights, roads, speeds)),
                              params)
    want = torch.autograd.grad(
        _every_field_loss(twin.run_autograd(actor, heights, roads, speeds)), params)
    scale = max(float(g.abs().max()) for g in want)
    dev = max(float((g - w).abs().max()) for g, w in zip(got, want, strict=True))
    assert scale > 0 and dev <= 1e-8 * scale, (dev, scale)
    with torch.no_grad():
        a = actor(twin.run(actor, heights, roads, speeds).obs.reshape(-1, rms.shape[0]))
    both = (a.max(0).values > 0.2) & (a.min(0).values < -0.2)
    clipped = float((a.abs() > 1).double().mean())
    assert float(both.double().mean()) >= 0.5 and 0.02 < clipped < 0.9, (both, clipped)


def test_the_actor_is_called_once_per_step_and_heights_take_autograd():
    """`run` calls the actor once per control step on the observation the loop reads (a
    law that records what it is given sees the episode once), with gradients on or off;
    heights that need a gradient go through `run_autograd` and get one."""
    model = _model("half", "ka_ca")
    d = observations.dimension("state", model.n_states, model.n_corners)
    net = _actor(d, model.n_actuators, seed=2)
    seen = []

    def actor(obs):
        seen.append(obs.detach().clone())
        return net(obs)

    twin = DifferentiableRollout(model, DT, 15, 1, "state")
    roads = _roads(2)
    heights = sample_roads(roads, [8.0, 12.0], model, DT, twin.n_road)
    for grad in (False, True):
        seen.clear()
        with torch.set_grad_enabled(grad):
            tr = twin.run(actor, heights)
        assert len(seen) == 15 and torch.equal(torch.stack(seen, 1), tr.obs.detach())
        assert tr.state.requires_grad == grad
    H = torch.tensor(heights, requires_grad=True)
    (tr.v_b.sum() * 0 + twin.run(net, H).a_b_dense.pow(2).mean()).backward()
    assert H.grad is not None and float(H.grad.abs().max()) > 0


BOUNDS = QuarterCarParams(k_a_min=-2000.0, k_a_max=4000.0, c_a_min=-500.0, c_a_max=700.0)
"""Four different bounds, so that a bound used on the wrong side shows."""


def test_the_action_map_is_its_specification():
    """c_a = c_a_max·a0 for a0 > 0 else −c_a_min·a0, k_a likewise from a1 (each side of 0 to
    its own bound), clipped to [−1, 1]; u = F_max·a: in all three instantiations (numba
    through `action_setting`, numpy, torch)."""
    a = np.array([[1.0, 1.0], [-1.0, -1.0], [0.5, -0.25], [-0.5, 0.25], [3.0, -7.0],
                  [0.0, 0.0]])
    want = np.array([[700.0, 4000.0], [-500.0, -2000.0], [350.0, -500.0], [-250.0, 1000.0],
                     [700.0, -2000.0], [0.0, 0.0]])
    b = BOUNDS
    args = (b.c_a_min, b.c_a_max, b.k_a_min, b.k_a_max)
    np.testing.assert_array_equal(action_setting(a, b), want)
    np.testing.assert_array_equal(np.stack(NUMPY_MAP[0](a[:, 0], a[:, 1], *args), 1), want)
    t = torch.tensor(a)
    np.testing.assert_array_equal(torch.stack(TORCH_MAP[0](t[:, 0], t[:, 1], *args), 1).numpy(),
                                  want)
    x = np.array([-2.0, -0.5, 0.0, 0.25, 1.0, 4.0])
    u = F_MAX * np.array([-1.0, -0.5, 0.0, 0.25, 1.0, 1.0])
    np.testing.assert_array_equal(NUMPY_MAP[1](x, F_MAX), u)
    np.testing.assert_array_equal(TORCH_MAP[1](torch.tensor(x), F_MAX).numpy(), u)
    np.testing.assert_array_equal(QuarterCar(force_max=F_MAX).actuator(x[:, None])[:, 0], u)


@pytest.mark.parametrize("actuator", ACTUATORS)
@pytest.mark.parametrize("vehicle", VEHICLES)
def test_the_twins_setting_is_the_models(vehicle, actuator):
    """The twin's setting of any action (beyond ±1 too) is `VehicleModel.actuator`'s, to the
    bit, in the model's column order."""
    model = _model(vehicle, actuator)
    if actuator == "ka_ca":
        p = dataclasses.replace(model.params, k_a_min=-2000.0, k_a_max=4000.0,
                                c_a_min=-500.0, c_a_max=700.0)
        model = dataclasses.replace(model, params=p)
    a = np.random.default_rng(1).uniform(-1.5, 1.5, (64, model.n_actuators))
    twin = DifferentiableRollout(model, DT, 4)
    setting = twin._setting(torch.tensor(a)).numpy()
    np.testing.assert_array_equal(setting, model.actuator(a))


def test_configurations_it_does_not_support_are_refused():
    """One InputError line each, never a silent approximation."""
    q = QuarterCar()
    refused = [
        dict(sensors=SensorModel(quantum=0.01)),
        dict(actuator=ActuatorModel(lag=0.02).build(3, q)),
        dict(car_params=[q.params, q.params]),
    ]
    for kw in refused:
        with pytest.raises(InputError) as err:
            DifferentiableRollout(q, DT, 10, **kw)
        assert "\n" not in str(err.value), kw
    nonlinear = QuarterCar(QuarterCarParams(nonlinear=Nonlinearities(tyre_lift_off=True)))
    for model in (nonlinear, FullCar(dataclasses.replace(
            full_car.COMMONROAD, nonlinear=Nonlinearities(bump_stop_gap=0.05)))):
        with pytest.raises(InputError, match="needs the linear plant"):
            DifferentiableRollout(model, DT, 10)
    # The ideal specs are the ideal loop, accepted.
    DifferentiableRollout(q, DT, 10, observation="preview:3", actuator=ActuatorModel(),
                          sensors=SensorModel(), preview=PreviewModel())
