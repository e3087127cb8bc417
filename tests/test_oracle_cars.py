"""The road-aware optimum's linear plant: the half car read off its own equations."""

import dataclasses

import numpy as np
import pytest

from suspensionlab.agents.oracle import linear
from suspensionlab.agents.oracle.cars import car_inputs, car_plant
from suspensionlab.agents.oracle.dynamics import quarter_plant
from suspensionlab.agents.oracle.lbfgs import BoundConfig, car_bound_sequences
from suspensionlab.controllers import ReplayController, make_controller
from suspensionlab.evaluation.metrics import metrics
from suspensionlab.roads import paper_hump_road, paper_iso_road
from suspensionlab.rollout.engine import sample_roads
from suspensionlab.rollout.simulate import simulate
from suspensionlab.vehicle import car, half_car
from suspensionlab.vehicle.corner_car import HalfCar
from suspensionlab.vehicle.params import action_to_actuator
from suspensionlab.vehicle.quarter_car import internal_steps


def _random(veh, n, T, m, seed):
    rng = np.random.default_rng(seed)
    k_a, c_a = action_to_actuator(rng.uniform(-1, 1, (n, T, veh.n_corners, 2)), veh.params)
    heights = 0.02 * rng.standard_normal((n, veh.n_corners, T * m + 1))
    return k_a, c_a, heights


@pytest.mark.parametrize("c_t", [0.0, 300.0])
def test_half_car_forward_equals_the_cars_own_rk4_kernel(c_t):
    veh = HalfCar(dataclasses.replace(half_car.COMMONROAD, c_tf=c_t, c_tr=c_t))
    n, T, m, dt = 2, 20, 3, 0.01
    k_a, c_a, heights = _random(veh, n, T, m, 0)
    u, s0 = car_inputs(veh, heights, dt, T, m)
    n_int = internal_steps(dt, m)
    tr = linear.forward(linear.expand(car_plant(veh), dt / m / n_int), k_a, c_a, u, s0, n_int)
    s = s0.copy()
    v_r = np.diff(heights, axis=2) / (dt / m)
    for k in range(T):
        w = slice(k * m, (k + 1) * m)
        s, acc = car.step(s, c_a[:, k], k_a[:, k], heights[:, :, w], v_r[:, :, w],
                          veh.geometry, dt, dense=True)
        np.testing.assert_allclose(tr.states[:, k + 1], s, rtol=1e-11, atol=1e-13)
        np.testing.assert_allclose(tr.dense[:, k], acc[:, 0], rtol=1e-9, atol=1e-10)


def test_half_car_adjoint_equals_central_differences():
    veh = HalfCar()
    n, T, m, dt = 2, 15, 2, 0.01
    k_a, c_a, heights = _random(veh, n, T, m, 1)
    u, s0 = car_inputs(veh, heights, dt, T, m)
    n_int = internal_steps(dt, m)
    ex = linear.expand(car_plant(veh), dt / m / n_int)
    rng = np.random.default_rng(2)
    tr = linear.forward(ex, k_a, c_a, u, s0, n_int)
    Ws, Wd = rng.standard_normal(tr.states.shape), rng.standard_normal(tr.dense.shape)

    def loss(k, c):
        t = linear.forward(ex, k, c, u, s0, n_int)
        return float((Ws * t.states).sum() + (Wd * t.dense).sum())

    gk, gc = linear.backward(tr, Ws, None, Wd)
    for i, k, c in ((0, 0, 0), (1, 7, 1), (0, 14, 1)):
        for g, which, e in ((gk, 0, 1.0), (gc, 1, 0.1)):
            plus, minus = [k_a.copy(), c_a.copy()], [k_a.copy(), c_a.copy()]
            plus[which][i, k, c] += e
            minus[which][i, k, c] -= e
            fd = (loss(*plus) - loss(*minus)) / (2 * e)
            assert g[i, k, c] == pytest.approx(fd, rel=1e-6, abs=1e-12)


def test_dynamic_index_one_half_car_is_two_quarter_cars_in_the_oracles_dynamics():
    """SEED (I_y = m_s·a·b): each axle's body point and wheel move as the seed's quarter car
    (450 kg) on that axle's road, with that axle's setting."""
    veh = HalfCar(half_car.SEED)
    p = veh.params
    n, T, m, dt = 2, 25, 2, 0.01
    k_a, c_a, heights = _random(veh, n, T, m, 3)
    u, s0 = car_inputs(veh, heights, dt, T, m)
    n_int = internal_steps(dt, m)
    tr = linear.forward(linear.expand(car_plant(veh), dt / m / n_int), k_a, c_a, u, s0, n_int)
    from suspensionlab.vehicle.params import QuarterCarParams

    q = QuarterCarParams(m_b=p.m_s / 2, m_w=p.m_wf, k_b=p.k_sf, c_b=p.c_sf, k_w=p.k_tf)
    qex = linear.expand(quarter_plant(q), dt / m / n_int)
    lever = np.array([[1.0, -p.a], [1.0, p.b]])     # z − aθ, z + bθ (ISO 8855 pitch)
    for c in range(2):
        qs0 = np.zeros((n, 4))
        qs0[:, 0] = qs0[:, 1] = heights[:, c, 0]
        qt = linear.forward(qex, k_a[:, :, c:c + 1], c_a[:, :, c:c + 1], u[..., c:c + 1], qs0,
                            n_int)
        body = tr.states[:, :, :2] @ lever[c]
        np.testing.assert_allclose(body, qt.states[:, :, 0], rtol=0, atol=1e-12)
        np.testing.assert_allclose(tr.states[:, :, 2 + c], qt.states[:, :, 1], rtol=0,
                                   atol=1e-12)


@pytest.mark.parametrize("objective, signal", [("v_b", "mean_abs_v_b"), ("a_b", "mean_abs_a_b")])
def test_half_car_optimum_beats_per_corner_skyhook_and_car_lqr_and_replays(objective, signal):
    veh = HalfCar()
    T, speed = 120, 5.0
    roads = [paper_iso_road("E", np.random.default_rng(4)), paper_hump_road((0.3,))]
    heights = sample_roads(roads, [speed] * 2, veh, 0.01, T + 1)
    recs = {n: simulate(veh, roads, make_controller(n, vehicle=veh), steps=T, speed=speed)
            for n in ("skyhook-stiffness", "lqr")}
    initial = []
    for r in recs.values():
        setting = np.stack([r.c_a, r.k_a], axis=-1).reshape(2 * T, -1)
        initial.append(veh.action(setting).reshape(2, T, -1))
    res = car_bound_sequences(veh, heights, 0.01, T, 1, BoundConfig(objective=objective,
                                                                   iterations=30),
                              initial=initial)
    replay = simulate(veh, roads, ReplayController(res.actions, "oracle"), steps=T, speed=speed)
    for i in range(2):
        ours = metrics(_one(replay, i), veh)[signal]
        assert ours == pytest.approx(res.objective[i], rel=1e-9)       # model = simulator
        for name, rec in recs.items():
            assert ours <= metrics(_one(rec, i), veh)[signal] * (1 + 1e-12), name
        assert ours < 0.95 * res.passive_objective[i]
    assert res.actions.shape == (2, T, 4) and np.all(res.start_gap >= 0)


def _one(rec, i):
    from suspensionlab.rollout.simulate import SimulationRecord

    return SimulationRecord(rec.t, {k: v[i:i + 1] for k, v in rec.signals.items()}, rec.dt)
