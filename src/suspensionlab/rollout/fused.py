"""The quarter car's common closed-loop step in one compiled pass (`Rollout.step`'s fast path).

For the configurations the envs run most (the ``paper`` and ``iso`` presets: the seed's
(k_a, c_a) actuator, ideal, on the linear plant with one parameter set; no sensor model, no
preview, no parameter spread, no true-time outputs; the ``paper`` observation; any reward
but ``comfort``) one numba kernel does, per block of `quarter_car.BLOCK` cars, what
`Rollout.step` does in a dozen numpy passes:

1. the action map (`params.setting_of`, the one statement of it);
2. the step's outputs at the start of the step (`quarter_car.linear_outputs`);
3. the physics: the road force of each sub-step from the held road rows and the RK4
   sub-steps of the blocked kernel (`quarter_car.block_substep` → `rk4_nb` →
   `derivative_nb`: the one set of equations, not a copy);
4. the sensed signals at the end, the road velocity, the reward (`rewards.paper_reward`
   and the others, compiled from the same functions), the termination and truncation
   flags and the observation.

Each step is the general path's arithmetic, operation for operation, so the transitions are
the same to the bit (tests/test_rollout_fused.py, resets, refills and terminations
included). Everything outside the common path (`applies`) takes the general path.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from ..vehicle import quarter_car as qc
from ..vehicle.jit_cache import kernel_array
from ..vehicle.model import QuarterCar
from ..vehicle.params import setting_of
from ..vehicle.threads import pick_kernel
from . import rewards

REWARD_CODES = {"paper": 0, "acceleration": 1, "velocity_acceleration": 2}
"""The rewards the fused step computes (``comfort`` needs the Wk filter: general path)."""
OBSERVATIONS = ("paper",)
"""The observation sets the fused step builds."""

_paper_reward = numba.njit(inline="always", cache=True)(rewards.paper_reward)
_acceleration_reward = numba.njit(inline="always", cache=True)(rewards.acceleration_reward)
_velocity_acceleration_reward = numba.njit(inline="always", cache=True)(
    rewards.velocity_acceleration_reward)


def applies(loop) -> bool:
    """Whether `Rollout` `loop` can take the fused step (see the module docstring)."""
    model = loop.model
    return (type(model) is QuarterCar and model.force_max is None
            and not model.params.nonlinear.active and loop.rows is None
            and loop.actuator is None and loop.sensors is None and loop.preview is None
            and loop.n_ahead == 0 and not loop.dense and loop.observation in OBSERVATIONS
            and loop.reward_config.name in REWARD_CODES and loop.road.shape[2] == 1)


def _make(parallel: bool):
    """The fused step over all cars (``parallel``: blocks spread over numba's threads)."""
    rng = numba.prange if parallel else range

    @numba.njit(parallel=parallel, cache=True, fastmath=False)
    def fused(action, road, start, state, x_r, v_r, v_b0, v_w0, P, consts, codes, t,
              next_state, setting, out, reward, flags, obs):
        n = state.shape[0]
        c_lo, c_hi, k_lo, k_hi, dt, w_v, w_a, stroke, penalty = (
            consts[0], consts[1], consts[2], consts[3], consts[4], consts[5], consts[6],
            consts[7], consts[8])
        m, use_v, steps, reward_code = codes[0], codes[1] != 0, codes[2], codes[3]
        terminated, truncated, finite, over = flags[0], flags[1], flags[2], flags[3]
        h_road = dt / m
        n_int = qc.steps_per_substep(h_road)
        h = h_road / n_int
        m_b, m_w, k_b, c_b, k_w, c_w = P[0, 0], P[0, 1], P[0, 2], P[0, 3], P[0, 4], P[0, 5]
        no_dense = np.empty((0, 0))
        for blk in rng((n + qc.BLOCK - 1) // qc.BLOCK):
            b0 = blk * qc.BLOCK
            L = min(qc.BLOCK, n - b0)
            XB, XW, VB, VW, KK, CC, FR = qc.block_scratch()
            for l in range(L):                  # 1-2: setting and the outputs at t_k
                i = b0 + l
                c_a, k_a = setting_of(np.float64(action[i, 0]), np.float64(action[i, 1]),
                                      c_lo, c_hi, k_lo, k_hi)
                setting[i, 0] = c_a
                setting[i, 1] = k_a
                xb, xw, vb, vw = state[i, 0], state[i, 1], state[i, 2], state[i, 3]
                d = xb - xw
                d_dot = vb - vw
                s = start[i]
                v0 = (road[s + 1, i, 0] - road[s, i, 0]) / h_road if use_v else 0.0
                f_s, f_a, tyre = qc.linear_outputs(xw, vw, d, d_dot, k_a, c_a, x_r[i, 0], v0,
                                                   k_b, c_b, k_w, c_w)
                out[0, i] = f_s / m_b
                out[1, i] = d
                out[2, i] = f_s
                out[3, i] = f_a
                out[4, i] = f_a * d_dot
                out[5, i] = tyre
                XB[l] = xb
                XW[l] = xw
                VB[l] = vb
                VW[l] = vw
                KK[l] = k_b + k_a
                CC[l] = c_b + c_a
            for j in range(m):                  # 3: the physics, sub-step by sub-step
                for l in range(L):
                    i = b0 + l
                    r = start[i] + j
                    v = (road[r + 1, i, 0] - road[r, i, 0]) / h_road if use_v else 0.0
                    FR[l] = k_w * road[r, i, 0] + c_w * v
                qc.block_substep(XB, XW, VB, VW, KK, CC, FR, L, h, n_int, m_b, m_w, k_w, c_w,
                                 no_dense, b0, 0)
            for l in range(L):                  # 4: sensed, reward, flags, observation
                i = b0 + l
                xb, xw, vb, vw = XB[l], XW[l], VB[l], VW[l]
                next_state[i, 0] = xb
                next_state[i, 1] = xw
                next_state[i, 2] = vb
                next_state[i, 3] = vw
                xn = road[start[i] + m, i, 0]
                vr = (xn - x_r[i, 0]) / dt
                out[6, i] = xn
                out[7, i] = vr
                d = xb - xw
                f_end = qc.linear_outputs(xw, vw, d, vb - vw, setting[i, 1], setting[i, 0],
                                          0.0, 0.0, k_b, c_b, k_w, c_w)[0]
                out[8, i] = d
                out[9, i] = f_end / m_b
                if reward_code == 0:
                    rew = _paper_reward(vb, w_v)
                elif reward_code == 1:
                    rew = _acceleration_reward(out[0, i], w_a)
                else:
                    rew = _velocity_acceleration_reward(vb, out[0, i], w_v, w_a)
                ok = (math.isfinite(xb) and math.isfinite(xw) and math.isfinite(vb)
                      and math.isfinite(vw))
                beyond = abs(d) > stroke
                end = beyond or not ok
                if end:
                    rew = (rew if ok else 0.0) - penalty
                reward[i] = rew
                finite[i] = ok
                over[i] = beyond
                terminated[i] = end
                truncated[i] = t[i] >= steps and not end
                obs[i, 0] = vb
                obs[i, 1] = vw
                obs[i, 2] = vr
                obs[i, 3] = v_b0[i, 0]
                obs[i, 4] = v_w0[i, 0]
                obs[i, 5] = v_r[i, 0]

    return fused


_serial = _make(False)
_parallel = _make(True)


@numba.njit(cache=True)
def _actions_finite(action):
    """True if every action entry is finite."""
    for i in range(action.shape[0]):
        if not (math.isfinite(action[i, 0]) and math.isfinite(action[i, 1])):
            return False
    return True


class Plan(NamedTuple):
    """The fused step's constants for one `Rollout` (`plan`)."""

    P: np.ndarray
    """The parameter row (1, 6) (`quarter_car.rows`)."""
    consts: np.ndarray
    """c_a_min, c_a_max, k_a_min, k_a_max, dt, w_v, w_a, stroke (inf: none), penalty."""
    codes: np.ndarray
    """int64: sub-steps m, road velocity felt (1/0), steps per episode, reward code."""


def plan(loop) -> Plan | None:
    """The fused step's constants for `loop`, None if it cannot take it (`applies`)."""
    if not applies(loop):
        return None
    p, c = loop.model.params, loop.reward_config
    stroke = math.inf if loop.stroke is None else float(loop.stroke)
    consts = np.array([p.c_a_min, p.c_a_max, p.k_a_min, p.k_a_max, loop.dt, c.w_v, c.w_a,
                       stroke, c.termination_penalty], dtype=np.float64)
    codes = np.array([loop.m, int(loop.model.uses_road_velocity), loop.steps,
                      REWARD_CODES[c.name]], dtype=np.int64)
    return Plan(qc.rows(p).p, consts, codes)


def step(loop, plan: Plan, action: np.ndarray) -> tuple[np.ndarray, ...]:
    """`Rollout.step` of `loop` in one pass with its `plan`, action (n, 2) float32 or
    float64: (obs, reward, terminated, truncated, outputs, finite, over), the step's
    `StepResult` fields and the two termination causes (bool (n,) each); the loop's state
    advanced as the general path advances it."""
    model, n = loop.model, loop.n
    action = kernel_array(action)        # float64: float32 actions convert exactly
    if not _actions_finite(action):
        model.actuator(action)                      # raises its ValueError
    start = loop._window_rows()
    if isinstance(start, int):
        start = np.full(n, start, dtype=np.int64)
    t = loop.t + 1
    next_state = np.empty((n, 4))
    setting = np.empty((n, 2))
    out = np.empty((10, n))           # 6 outputs, x_r and ẋ_r at t_{k+1}, 2 sensed signals
    reward = np.empty(n)
    flags = np.empty((4, n), dtype=np.bool_)
    obs = np.empty((n, 6))
    kernel = pick_kernel(n, _serial, _parallel, qc.PARALLEL_MIN_ENVS, work=loop.m)
    sensed = loop.sensed
    kernel(action, loop.road, start, kernel_array(loop.state), kernel_array(loop.x_r),
           kernel_array(loop.v_r), kernel_array(sensed["v_b"]), kernel_array(sensed["v_w"]),
           plan.P, plan.consts, plan.codes, t, next_state, setting, out, reward, flags, obs)
    state = loop.state
    loop.state, loop.setting = next_state, setting
    loop.prev_v_r, loop.v_r = loop.v_r, out[7][:, None]
    loop.x_r = out[6][:, None]
    loop.prev_v_b, loop.prev_v_w = sensed["v_b"], sensed["v_w"]
    loop.sensed = {"v_b": next_state[:, 2:3], "v_w": next_state[:, 3:4],
                   "deflection": out[8][:, None], "a_b": out[9][:, None]}
    loop.t = t
    outputs = dict(zip(qc.OUTPUT_ROWS[:6], out[:6], strict=True))
    outputs["v_b"] = state[:, 2]
    outputs["c_a"], outputs["k_a"] = setting[:, 0], setting[:, 1]
    return obs, reward, flags[0], flags[1], outputs, flags[2], flags[3]
