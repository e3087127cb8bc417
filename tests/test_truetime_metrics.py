"""True-time accelerations: the dense ẍ_b of the RK4 kernel against solve_ivp, the rollout's
dense output only when asked, and the seed's sample kept beside it."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from suspensionlab.evaluation.metrics import metrics
from suspensionlab.roads import paper_hump_road, paper_iso_road
from suspensionlab.rollout.engine import Rollout, sample_roads
from suspensionlab.rollout.simulate import simulate
from suspensionlab.vehicle import PAPER, QuarterCarParams, derivatives, quarter_car
from suspensionlab.vehicle.model import QuarterCar
from suspensionlab.vehicle.params import action_to_actuator

DT = 0.01


class Alternating:
    """Switches between the two corners of the action box every step: the case where the
    seed's sample (taken where the setting switches) is most biased."""

    name = "alternating"
    observation = "paper"

    def reset(self, n: int, rng: np.random.Generator | None = None) -> None:
        self.k = 0
        self.n = n

    def act(self, obs: np.ndarray) -> np.ndarray:
        sign = 1.0 if self.k % 2 == 0 else -1.0
        self.k += 1
        return np.full((self.n, 2), sign)


def reference_mean_abs_a_b(x_r: np.ndarray, steps: int, fine: int = 400) -> float:
    """Time average of |ẍ_b| from solve_ivp (DOP853, rtol 1e-12), each step's dense output
    evaluated at `fine` midpoints: the continuous integral of the same held inputs."""
    k_a, c_a = action_to_actuator(np.array([[1.0, 1.0], [-1.0, -1.0]]))
    y = np.array([x_r[0], x_r[0], 0.0, 0.0])
    t = (np.arange(fine) + 0.5) * DT / fine
    total = 0.0
    for k in range(steps):
        j = k % 2

        def f(_t, z, j=j, k=k):
            return derivatives(z, k_a[j], c_a[j], x_r[k], PAPER)[0]

        sol = solve_ivp(f, (0.0, DT), y, method="DOP853", rtol=1e-12, atol=1e-14,
                        dense_output=True)
        assert sol.success, f"the reference failed at step {k}: {sol.message}"
        a = derivatives(sol.sol(t).T, k_a[j], c_a[j], x_r[k], PAPER)[:, 2]
        total += np.abs(a).mean()
        y = sol.y[:, -1]
    return total / steps


@pytest.mark.parametrize("road, steps", [
    (paper_iso_road("E", np.random.default_rng(1)), 1000),
    (paper_hump_road(), 400),
])
def test_true_time_mean_abs_a_b_matches_solve_ivp(road, steps):
    rec = simulate(None, road, Alternating(), steps=steps)
    assert rec.a_b_dense.shape == (1, steps, 5)          # 0.01 s in RK4 steps of 2 ms
    ref = reference_mean_abs_a_b(road.height, steps)
    m = metrics(rec)
    assert m["mean_abs_a_b"] == pytest.approx(ref, rel=1e-4)
    assert abs(m["sampled_mean_abs_a_b"] / ref - 1) > 0.01     # the seed's sample is off


def test_dense_output_only_when_asked_and_same_state():
    model = QuarterCar()
    roads = [paper_iso_road("E", np.random.default_rng(s)) for s in (3, 4)]
    loops = [Rollout(model, 2, DT, 50, dense=d) for d in (False, True)]
    heights = sample_roads(roads, [1.0, 1.0], model, DT, loops[0].n_road)
    for loop in loops:
        loop.reset(np.arange(2), heights)
    rng = np.random.default_rng(0)
    for _ in range(50):
        action = rng.uniform(-1, 1, (2, 2))
        plain, dense = (loop.step(action) for loop in loops)
        assert plain.dense is None and dense.dense["a_b"].shape == (2, 5)
        np.testing.assert_array_equal(loops[0].state, loops[1].state)
        np.testing.assert_array_equal(plain.outputs["a_b"], dense.outputs["a_b"])
    assert simulate(None, roads, Alternating(), steps=10, dense=False).signals.keys().isdisjoint(
        {"a_b_dense"})


def test_dense_samples_average_to_the_velocity_change():
    """The mean of ẍ_b over a step is exactly Δẋ_b/dt; the q midpoint samples approximate
    it to the midpoint rule's O(h²) (here with tyre damping, road velocity and 10 road
    sub-steps: q = 10, h = 1 ms)."""
    params = QuarterCarParams(c_w=300.0)
    rng = np.random.default_rng(5)
    n, m = 64, 10
    state = np.zeros((n, 4))
    state[:, 0] = 0.01 * rng.standard_normal(n)
    state[:, 2] = 0.2 * rng.standard_normal(n)
    x_r = 0.01 * rng.standard_normal((n, m))
    v_r = 0.3 * rng.standard_normal((n, m))
    k_a, c_a = action_to_actuator(rng.uniform(-1, 1, (n, 2)), params)
    nxt, a0, dense = quarter_car.step(state, k_a, c_a, x_r, params, DT, v_r=v_r, dense=True)
    assert dense.shape == (n, quarter_car.dense_points(DT, m)) == (n, 10)
    exact = (nxt[:, 2] - state[:, 2]) / DT
    scale = np.abs(dense).max(axis=1)
    assert np.all(np.abs(dense.mean(axis=1) - exact) <= 1e-3 * scale)
    plain, a_plain = quarter_car.step(state, k_a, c_a, x_r, params, DT, v_r=v_r)
    np.testing.assert_array_equal(plain, nxt)
    np.testing.assert_array_equal(a_plain, a0)
