"""The road-aware optimum (best found): box-bounded L-BFGS-B on the (k_a, c_a) sequence.

For every road known in advance the T settings are optimised directly inside the
actuator's box, k_a in [k_a_min, k_a_max] and c_a in [c_a_min, c_a_max] (scaled to
[0, 1] for conditioning), with scipy's L-BFGS-B and the exact gradient of the
discrete simulator (`dynamics.forward_np` / `dynamics.backward_np`: the same RK4 on
the same `derivative` as `vehicle.quarter_car`, and its discrete adjoint). The optimum
is bang-bang almost everywhere (most settings at a bound), where a tanh
parameterisation's gradient vanishes; a box-bounded quasi-Newton method does not stall
there (the Adam optimiser of `optimize` does).

Objective per road (`objective.parse_objective`), in true time:
W·mean_k |ẋ_b(t_k)|/P_v + (1 − W)·mean |ẍ_b|/P_a, the acceleration mean over the
integrator's grid (`SimulationRecord.a_b_dense`), P_v, P_a the passive values on the
same road. Roads are independent and the objective a sum over them, so all roads of a
batch are optimised in one L-BFGS-B problem (one kernel call per evaluation).

Continuation: |x| is first replaced by sqrt(x² + (ε·P)²) for each ε of
`BoundConfig.smoothing` in turn (P the passive mean of that signal), each stage
warm-started from the last; the last stage (ε = 0) is the exact objective.

Starts: passive, and every given sequence (each causal controller's on the same roads).
All are evaluated; L-BFGS-B runs from passive and from the `optimized_starts` − 1 given
ones with the lowest summed objective. Per road the best result over all starts (the
unoptimised ones included) is kept, so the result is never worse than any causal
controller's sequence on its objective. Optimality evidence: per road, the spread of
the optimised starts' final objectives (relative to the best) and the ∞-norm of the
projected gradient of the exact objective at the kept sequence, on the [0, 1] scale.
It remains a local optimum: the "best found", not a limit.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np
from scipy.optimize import Bounds, minimize

from ...common.blas import one_blas_thread
from ...common.validation import require
from ...roads.paper import PAPER_DT, PAPER_STEPS
from ...vehicle.params import (
    PAPER,
    ActuatorBounds,
    QuarterCarParams,
    action_to_actuator,
    actuator_to_action,
)
from ...vehicle.quarter_car import internal_steps
from .dynamics import quarter_plant
from .linear import LinearPlant, backward, expand, forward
from .objective import parse_objective


@dataclass(frozen=True)
class BoundConfig:
    """Settings of the L-BFGS-B road-aware optimum."""

    objective: str = "v_b"
    """"v_b", "a_b" (true time) or "mix:W" (`objective.parse_objective`)."""
    iterations: int = 150
    """L-BFGS-B iterations per continuation stage and start."""
    smoothing: tuple[float, ...] = (0.05, 0.0)
    """ε of each continuation stage, relative to the passive mean of the signal [-]; the
    last should be 0 (the exact objective)."""
    optimized_starts: int = 2
    """Starts L-BFGS-B runs from: passive and the best given sequences."""
    memory: int = 20
    """L-BFGS-B memory (scipy's maxcor)."""
    ftol: float = 1e-13
    """L-BFGS-B's relative-decrease stopping test (scipy's ftol) per stage."""
    final_iterations: int | None = None
    """L-BFGS-B iterations of the last (exact) stage; None: `iterations`."""

    def __post_init__(self) -> None:
        parse_objective(self.objective)
        require(self.iterations >= 1, "iterations", self.iterations, ">= 1")
        require(len(self.smoothing) >= 1 and all(e >= 0 for e in self.smoothing),
                "smoothing", self.smoothing, "a non-empty tuple of numbers >= 0")
        require(self.optimized_starts >= 1, "optimized_starts", self.optimized_starts, ">= 1")
        require(self.memory >= 1, "memory", self.memory, ">= 1")
        require(self.ftol >= 0, "ftol", self.ftol, ">= 0")
        require(self.final_iterations is None or self.final_iterations >= 1,
                "final_iterations", self.final_iterations, ">= 1")


@dataclass(frozen=True, eq=False)
class BoundResult:
    """The best sequences found for K roads and the evidence of how good they are."""

    actions: np.ndarray
    """Normalised actions (K, T, 2) in [−1, 1] (a0 → c_a, a1 → k_a), for `ReplayController`."""
    objective: np.ndarray
    """Objective of the kept sequence per road (K,), in the model (absolute for v_b, a_b)."""
    passive_objective: np.ndarray
    """Objective of the passive setting per road (K,)."""
    start_objectives: np.ndarray
    """Final objective of each start per road (S, K) (unoptimised starts: their own value)."""
    optimized: np.ndarray
    """Whether L-BFGS-B ran from each start (S,), bool."""
    start_gap: np.ndarray
    """Per road, (worst − best)/best of the optimised starts' final objectives (K,) [-]."""
    projected_gradient: np.ndarray
    """Per road, ∞-norm of the projected gradient of objective/passive at the kept sequence,
    on the [0, 1]-scaled settings (K,) [-]."""
    evaluations: int
    """Objective and gradient evaluations (each one forward and one adjoint pass)."""
    seconds: float
    """Wall time [s]."""

    @property
    def history(self) -> np.ndarray:
        """The summed objective of the kept sequences (1,), for `OracleResult` callers."""
        return np.array([float(self.objective.sum())])


class _Problem:
    """Objective and gradient of all roads' scaled settings x (K·T·nc·2,) in [0, 1].

    x is laid out (K, T, nc, 2), each corner's (c_a, k_a) pair scaled to [0, 1] by the
    actuator's bounds (the action order). The plant (`linear.LinearPlant`) gives the two
    signals: v = plant.velocity·s at the control instants t_0..t_{T−1} and y, the
    acceleration output, in true time.
    """

    def __init__(self, plant: LinearPlant, u: np.ndarray, s0: np.ndarray, dt: float,
                 bounds: ActuatorBounds, w: float) -> None:
        K, T, m, nc = u.shape
        self.plant, self.u, self.s0 = plant, np.ascontiguousarray(u), np.ascontiguousarray(s0)
        self.n_int = internal_steps(dt, m)
        self.ex = expand(plant, dt / m / self.n_int)
        self.K, self.T, self.nc, self.w = K, T, nc, w
        self.lo = np.array([bounds.c_a_min, bounds.k_a_min])
        self.span = np.array([bounds.c_a_max - bounds.c_a_min, bounds.k_a_max - bounds.k_a_min])
        self.evaluations = 0
        self.buffers: dict = {}
        """`linear.forward`'s arrays, reused by every evaluation."""
        v, a = self.signals(self.x_of(np.zeros((K, T, nc)), np.zeros((K, T, nc))))
        self.v_p, self.a_p = np.maximum(v, 1e-12), np.maximum(a, 1e-12)
        self.eps = 0.0

    def x_of(self, k_a: np.ndarray, c_a: np.ndarray) -> np.ndarray:
        """Scaled x from settings (K, T, nc) each."""
        x = (np.stack([c_a, k_a], axis=-1) - self.lo) / np.where(self.span > 0, self.span, 1.0)
        return np.clip(x, 0.0, 1.0).ravel()

    def settings(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(k_a, c_a), each (K, T, nc)."""
        u = x.reshape(self.K, self.T, self.nc, 2) * self.span + self.lo
        return u[..., 1], u[..., 0]

    def _run(self, x: np.ndarray, dense: bool):
        k_a, c_a = self.settings(x)
        return forward(self.ex, k_a, c_a, self.u, self.s0, self.n_int, dense=dense,
                       buffers=self.buffers)

    def signals(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Exact mean |v| and true-time mean |y| per road (K,)."""
        tr = self._run(x, True)
        return (np.abs(tr.states[:, :-1] @ self.plant.velocity).mean(axis=1),
                np.abs(tr.dense).reshape(self.K, -1).mean(axis=1))

    def per_road(self, x: np.ndarray) -> np.ndarray:
        """Exact objective / passive objective per road (K,)."""
        v, a = self.signals(x)
        return self.w * v / self.v_p + (1 - self.w) * a / self.a_p

    def __call__(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """Smoothed (ε = self.eps) summed objective and its gradient."""
        self.evaluations += 1
        tr = self._run(x, self.w < 1.0)
        T = self.T
        g_states = None
        g_dense = None
        per_road = np.zeros(self.K)
        if self.w > 0:
            states = tr.states
            v = states[:, :-1] @ self.plant.velocity
            e = (self.eps * self.v_p)[:, None]
            mag = np.sqrt(v * v + e * e) if self.eps > 0 else np.abs(v)
            c = (self.w / self.v_p / T)[:, None]
            per_road += (c * mag).sum(axis=1)
            gv = c * (v / np.maximum(mag, 1e-300) if self.eps > 0 else np.sign(v))
            g_states = self.buffers.setdefault("g_states", np.zeros(states.shape))
            g_states[:, :-1] = gv[..., None] * self.plant.velocity
        if self.w < 1:
            dense = tr.dense
            g_dense = self.buffers.setdefault("g_dense", np.empty(dense.shape))
            _smooth_abs_sum(dense, self.eps * self.a_p,
                            (1 - self.w) / self.a_p / (T * dense.shape[2]), g_dense, per_road)
        gk, gc = backward(tr, g_states, None, g_dense)
        grad = np.stack([gc, gk], axis=-1) * self.span
        self.last_per_road = per_road
        """The smoothed objective of each road at the last evaluation (K,)."""
        return float(per_road.sum()), grad.ravel()

    def projected_gradient(self, x: np.ndarray) -> np.ndarray:
        """∞-norm per road of x − clip(x − ∇, 0, 1) of the exact objective (K,)."""
        eps, self.eps = self.eps, 0.0
        _, g = self(x)
        self.eps = eps
        pg = x - np.clip(x - g, 0.0, 1.0)
        return np.abs(pg.reshape(self.K, -1)).max(axis=1)


@numba.njit(cache=False)
def _smooth_abs_sum(y: np.ndarray, e: np.ndarray, c: np.ndarray, grad: np.ndarray,
                    per_road: np.ndarray) -> None:
    """per_road[i] += c_i·Σ sqrt(y² + e_i²) over road i's samples y[i] (|y| where e_i = 0),
    and its gradient into `grad` (y's shape), in one pass (the true-time acceleration term)."""
    for i in range(y.shape[0]):
        ci, ei2 = c[i], e[i] * e[i]
        acc = 0.0
        for k in range(y.shape[1]):
            for j in range(y.shape[2]):
                v = y[i, k, j]
                if ei2 > 0.0:
                    mag = math.sqrt(v * v + ei2)
                    grad[i, k, j] = ci * v / mag
                else:
                    mag = abs(v)
                    grad[i, k, j] = ci * (1.0 if v > 0.0 else -1.0 if v < 0.0 else 0.0)
                acc += mag
        per_road[i] += ci * acc


def quarter_car_problem(road: np.ndarray, params: QuarterCarParams, dt: float, steps: int,
                        substeps: int, w: float) -> _Problem:
    """The quarter car's problem from road heights (K, >= steps·substeps [+ 1]) [m]."""
    K, m, T = road.shape[0], int(substeps), int(steps)
    require(road.ndim == 2 and road.shape[1] >= T * m, "road", road.shape,
            f"(K, >= steps·substeps = {T * m})")
    f_r = params.k_w * road[:, :T * m].reshape(K, T, m)
    if params.c_w > 0:
        require(road.shape[1] >= T * m + 1, "road", road.shape,
                f"(K, >= steps·substeps + 1 = {T * m + 1}) when c_w > 0")
        f_r = f_r + params.c_w * (np.diff(road[:, :T * m + 1], axis=1)
                                  / (dt / m)).reshape(K, T, m)
    s0 = np.zeros((K, 4))
    s0[:, 0] = s0[:, 1] = road[:, 0]
    return _Problem(quarter_plant(params), f_r[..., None], s0, dt, params, w)


def bound_sequences(road: np.ndarray, params: QuarterCarParams = PAPER, dt: float = PAPER_DT,
                    steps: int = PAPER_STEPS, substeps: int = 1, config: BoundConfig | None = None,
                    initial: Sequence[np.ndarray] = ()) -> BoundResult:
    """The road-aware optimum (best found) of every road, all roads in one L-BFGS-B problem.

    Parameters
    ----------
    road : ndarray, shape (K, steps·substeps + 1), [m]
        Road heights at the integrator's rate (`rollout.simulate.road_inputs`); the car
        starts at rest on road[:, 0].
    params, dt, steps, substeps
        The quarter car, control step [s], control steps T, road samples per step.
    config : BoundConfig
    initial : sequence of ndarray, each (K, T, 2)
        Normalised action sequences to start from besides passive (each causal
        controller's on the same roads).
    """
    t0 = time.perf_counter()
    config = BoundConfig() if config is None else config
    road = np.asarray(road, dtype=np.float64)
    w = parse_objective(config.objective)
    prob = quarter_car_problem(road, params, dt, steps, substeps, w)
    return solve(prob, params, config, initial, t0)


def solve(prob: _Problem, bounds: ActuatorBounds, config: BoundConfig,
          initial: Sequence[np.ndarray] = (), t0: float | None = None) -> BoundResult:
    """L-BFGS-B on one `_Problem` from passive and the given normalised action sequences
    (each (K, T, 2·nc), corner-major (c_a, k_a) pairs): the module docstring's method."""
    t0 = time.perf_counter() if t0 is None else t0
    # scipy's L-BFGS-B calls BLAS on the (K·T·2·nc)-vector at every iteration: one BLAS
    # thread (`common.blas`).
    with one_blas_thread():
        return _solve(prob, bounds, config, initial, t0)


def _solve(prob: _Problem, bounds: ActuatorBounds, config: BoundConfig,
           initial: Sequence[np.ndarray], t0: float) -> BoundResult:
    K, T, nc = prob.K, prob.T, prob.nc
    w = prob.w
    zero = np.zeros((K, T, nc))
    starts = [prob.x_of(zero, zero)]
    for a in initial:
        a = np.asarray(a, dtype=np.float64)
        require(a.shape == (K, T, 2 * nc), "initial actions", a.shape, f"({K}, {T}, {2 * nc})")
        k_a, c_a = action_to_actuator(a.reshape(K, T, nc, 2), bounds)
        starts.append(prob.x_of(k_a, c_a))
    start_values = np.stack([prob.per_road(x) for x in starts])          # (S, K)
    order = [0] + [1 + int(i) for i in np.argsort(start_values[1:].sum(axis=1))]
    run = set(order[:config.optimized_starts])
    finals, values = [], []
    n = K * T * nc * 2
    box = Bounds(np.zeros(n), np.ones(n))
    last = len(config.smoothing) - 1
    for s, x in enumerate(starts):
        if s in run:
            for i, eps in enumerate(config.smoothing):
                prob.eps = float(eps)
                its = (config.final_iterations if i == last and config.final_iterations
                       else config.iterations)
                res = minimize(prob, x, jac=True, method="L-BFGS-B", bounds=box,
                               options={"maxiter": its, "maxcor": config.memory,
                                        "ftol": config.ftol, "gtol": 1e-10})
                x = np.clip(res.x, 0.0, 1.0)
            val = prob.per_road(x)
            keep = val < start_values[s]                      # never worse than its start
            x = np.where(np.repeat(keep, T * nc * 2), x, starts[s])
            val = np.where(keep, val, start_values[s])
        else:
            val = start_values[s]
        finals.append(x)
        values.append(val)
    values = np.stack(values)                                               # (S, K)
    best = values.argmin(axis=0)
    X = np.stack([f.reshape(K, T * nc * 2) for f in finals])
    x_best = X[best, np.arange(K)].ravel()
    opt = np.array(sorted(run))
    v_opt = values[opt]
    gap = (v_opt.max(axis=0) - v_opt.min(axis=0)) / np.maximum(v_opt.min(axis=0), 1e-300)
    pg = prob.projected_gradient(x_best)
    norm = prob.v_p if w == 1.0 else prob.a_p if w == 0.0 else np.ones(K)
    k_a, c_a = prob.settings(x_best)
    actions = np.clip(actuator_to_action(k_a, c_a, bounds), -1.0, 1.0).reshape(K, T, 2 * nc)
    flags = np.zeros(len(starts), dtype=bool)
    flags[opt] = True
    return BoundResult(actions=actions, objective=values[best, np.arange(K)] * norm,
                       passive_objective=norm * start_values[0], start_objectives=values * norm,
                       optimized=flags, start_gap=gap, projected_gradient=pg,
                       evaluations=prob.evaluations, seconds=time.perf_counter() - t0)


def summary(res: BoundResult) -> dict[str, float]:
    """Optimality evidence in numbers: medians and maxima over roads."""
    def stat(a: np.ndarray, f) -> float:
        a = np.asarray(a, dtype=np.float64)
        return float(f(a)) if a.size else math.nan
    return {"start_gap_median": stat(res.start_gap, np.median),
            "start_gap_max": stat(res.start_gap, np.max),
            "projected_gradient_median": stat(res.projected_gradient, np.median),
            "projected_gradient_max": stat(res.projected_gradient, np.max),
            "evaluations": res.evaluations, "seconds": res.seconds}


def car_bound_sequences(vehicle, heights: np.ndarray, dt: float = PAPER_DT,
                        steps: int = PAPER_STEPS, substeps: int = 1,
                        config: BoundConfig | None = None,
                        initial: Sequence[np.ndarray] = ()) -> BoundResult:
    """The road-aware optimum (best found) of a half or full car on every road.

    heights (K, C, >= steps·substeps + 1) [m]: the road under each corner at the sub-step
    grid (`rollout.engine.sample_roads`, the rear axle's delay included); initial: the
    causal controllers' normalised action sequences (K, T, 2·C). Objectives as
    `agents.oracle.cars` defines them for a car (mean |ż|, true-time mean |z̈|).
    """
    from .cars import car_inputs, car_plant

    t0 = time.perf_counter()
    config = BoundConfig() if config is None else config
    w = parse_objective(config.objective)
    u, s0 = car_inputs(vehicle, heights, dt, steps, substeps)
    prob = _Problem(car_plant(vehicle), u, s0, dt, vehicle.params, w)
    return solve(prob, vehicle.params, config, initial, t0)
