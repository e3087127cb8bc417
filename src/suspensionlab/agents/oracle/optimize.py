"""The road-aware optimum: each road's whole (k_a, c_a) sequence optimised with the road known.

`OracleConfig.method` picks the optimiser: ``"lbfgsb"`` (the default: box-bounded
L-BFGS-B with the exact adjoint, true-time objectives, `lbfgs`) or ``"adam"`` (this
module's tanh-bounded optimiser, below; its ``a_b`` objective is the seed's sampled ẍ_b). A
local optimiser's result is the "best found", not a limit. The Adam method:

For every road the T settings are free parameters, k_a = k_a_min + (k_a_max −
k_a_min)·(1 + tanh θ_k)/2 and likewise c_a, so they stay in the actuator's
bounds. Adam descends the objective through the differentiable simulator
(`dynamics.rollout`, exact gradients of the same discrete RK4 the numpy
simulator integrates, at its internal step). Several restarts run side by
side in one batch with every road: restart 0 starts from the passive setting,
the others from it plus Gaussian noise on θ (a seeded torch generator), and
optionally from given action sequences (e.g. a classic law's). Per road, the
best sequence seen over all restarts and iterations is kept.

Objectives (`OBJECTIVES`, per road, over the T samples k = 0..T−1 of a record):

- ``"v_b"``: mean |ẋ_b|;
- ``"a_b"``: mean |ẍ_b| (with each step's own setting, as `SimulationRecord.a_b`);
- ``"mix:W"``: W·mean|ẋ_b|/P_v + (1 − W)·mean|ẍ_b|/P_a with P_v, P_a the
  passive values on the same road, 0 ≤ W ≤ 1.

The pooled means of the paper's metrics are sums of per-road means (equal T),
so optimising each road separately optimises the pooled value. Adam minimises
the sum over roads of objective / passive objective (scale-free steps).

The sequences this returns are model optima; the reported oracle numbers come
from replaying them in `simulation.simulate` (`controllers.ReplayController`).
`cache.oracle_sequences` adds de-duplication of identical roads and an .npz cache.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import torch

from ...common.validation import require
from ...roads.paper import PAPER_DT, PAPER_STEPS
from ...vehicle.params import PAPER, QuarterCarParams, action_to_actuator, actuator_to_action
from .dynamics import rollout
from .lbfgs import BoundConfig, bound_sequences
from .objective import OBJECTIVES, parse_objective  # noqa: F401  (public here too)

METHODS = ("lbfgsb", "adam")
"""Optimisers of `OracleConfig.method`."""


@dataclass(frozen=True)
class OracleConfig:
    """Settings of the sequence optimisation."""

    objective: str = "v_b"
    """What to minimise per road: "v_b", "a_b" or "mix:W" (see the module docstring)."""
    method: str = "lbfgsb"
    """"lbfgsb" (box-bounded L-BFGS-B, `lbfgs.BoundConfig`) or "adam" (tanh-bounded Adam)."""
    iterations: int | None = None
    """Adam steps (default 500), or L-BFGS-B iterations per continuation stage and start
    (default 150)."""
    smoothing: tuple[float, ...] = (0.05, 0.0)
    """L-BFGS-B: continuation stages, ε relative to passive (`lbfgs.BoundConfig`)."""
    optimized_starts: int = 2
    """L-BFGS-B: starts it runs from (passive and the best warm starts)."""
    final_iterations: int | None = None
    """L-BFGS-B: iterations of the last (exact) continuation stage (None: `iterations`)."""
    memory: int = 20
    """L-BFGS-B memory (scipy's maxcor)."""
    restarts: int = 2
    """Starting points per road (passive, then passive + noise), run as one batch."""
    lr: float = 0.3
    """Initial Adam learning rate on θ [-]."""
    lr_final: float = 0.005
    """Learning rate at the last step (cosine decay from lr) [-]."""
    init_scale: float = 1.0
    """Standard deviation of the noise on θ for restarts after the first [-]."""
    seed: int = 0
    """Seed of the torch generator that draws that noise."""
    torch_threads: int = 1
    """torch intra-op threads during the optimisation (restored after): the tensors are
    small and the numba kernels serial, and extra threads only contend on a busy machine."""

    def __post_init__(self) -> None:
        parse_objective(self.objective)
        require(self.method in METHODS, "method", self.method, " or ".join(METHODS))
        require(self.iterations is None or self.iterations >= 1, "iterations",
                self.iterations, ">= 1")
        require(self.optimized_starts >= 1, "optimized_starts", self.optimized_starts, ">= 1")
        require(self.final_iterations is None or self.final_iterations >= 1,
                "final_iterations", self.final_iterations, ">= 1")
        require(self.memory >= 1, "memory", self.memory, ">= 1")
        require(self.restarts >= 1, "restarts", self.restarts, ">= 1")
        require(self.lr > 0 and self.lr_final > 0, "lr", (self.lr, self.lr_final), "> 0")
        require(self.init_scale >= 0, "init_scale", self.init_scale, ">= 0")
        require(self.torch_threads >= 1, "torch_threads", self.torch_threads, ">= 1")


@dataclass(frozen=True, eq=False)
class OracleResult:
    """Optimised sequences for K roads and what they achieved in the model."""

    actions: np.ndarray
    """Normalised actions (K, T, 2) in [−1, 1] (a0 → c_a, a1 → k_a), for `ReplayController`."""
    objective: np.ndarray
    """Objective of the kept sequence per road (K,), in the model."""
    passive_objective: np.ndarray
    """Objective of the passive setting per road (K,), the first restart's start."""
    history: np.ndarray
    """Best-so-far objective summed over roads, per iteration (iterations,)."""
    seconds: float
    """Wall time of the optimisation [s]."""
    start_gap: np.ndarray | None = None
    """L-BFGS-B: per road, (worst − best)/best of the optimised starts (K,), else None."""
    projected_gradient: np.ndarray | None = None
    """L-BFGS-B: per road, ∞-norm of the projected gradient at the result (K,), else None."""


def _signals(theta: torch.Tensor, s0: torch.Tensor, x_r: torch.Tensor,
             params: QuarterCarParams, dt: float, v_r: torch.Tensor | None = None
             ) -> tuple[torch.Tensor, torch.Tensor]:
    """Mean |ẋ_b| and mean |ẍ_b| per row for parameters θ (n, T, 2)."""
    k_a, c_a = _settings(theta, params)
    states, a_b = rollout(s0, k_a, c_a, x_r, params, dt, v_r)
    return states[:, :-1, 2].abs().mean(dim=1), a_b.abs().mean(dim=1)


def _settings(theta: torch.Tensor, p: QuarterCarParams) -> tuple[torch.Tensor, torch.Tensor]:
    u = 0.5 * (1.0 + torch.tanh(theta))
    return (p.k_a_min + (p.k_a_max - p.k_a_min) * u[..., 1],
            p.c_a_min + (p.c_a_max - p.c_a_min) * u[..., 0])


def _theta_of(k_a: np.ndarray, c_a: np.ndarray, p: QuarterCarParams) -> np.ndarray:
    """Inverse of `_settings` (clipped just inside the bounds), shape (..., 2)."""
    def inv(x, lo, hi):
        if hi <= lo:
            return np.zeros_like(x)
        return np.arctanh(np.clip(2 * (x - lo) / (hi - lo) - 1, -1 + 1e-6, 1 - 1e-6))
    return np.stack([inv(c_a, p.c_a_min, p.c_a_max), inv(k_a, p.k_a_min, p.k_a_max)], axis=-1)


def run_bound(solve: Callable, config: OracleConfig) -> OracleResult:
    """Run an L-BFGS-B bound (`solve(BoundConfig) -> BoundResult`) under `config`, as an
    `OracleResult`: the one translation for the quarter car and the cars."""
    res = solve(BoundConfig(
        objective=config.objective, iterations=config.iterations or 150,
        smoothing=tuple(config.smoothing), optimized_starts=config.optimized_starts,
        final_iterations=config.final_iterations, memory=config.memory))
    return OracleResult(actions=res.actions, objective=res.objective,
                        passive_objective=res.passive_objective, history=res.history,
                        seconds=res.seconds, start_gap=res.start_gap,
                        projected_gradient=res.projected_gradient)


def optimize_sequences(road: np.ndarray, params: QuarterCarParams = PAPER, dt: float = PAPER_DT,
                       steps: int = PAPER_STEPS, substeps: int = 1,
                       config: OracleConfig | None = None,
                       initial: Sequence[np.ndarray] = (),
                       progress: Callable[[int, float], None] | None = None) -> OracleResult:
    """Optimise the action sequence of every road (all roads and restarts in one batch).

    Parameters
    ----------
    road : ndarray, shape (K, steps·substeps + 1), [m]
        Road heights at the integrator's rate, as `simulation.road_inputs` gives
        them; the car starts at rest on road[:, 0].
    params : QuarterCarParams
    dt : float, [s]
        Control step.
    steps : int
        Control steps T.
    substeps : int
        Road samples per control step.
    config : OracleConfig
    initial : sequence of ndarray, each (K, T, 2)
        Extra starting action sequences (normalised), one more restart each.
    progress : callable(iteration, best summed objective), optional

    Returns
    -------
    OracleResult
    """
    config = OracleConfig() if config is None else config
    if config.method == "lbfgsb":
        return run_bound(lambda bound: bound_sequences(road, params, dt, steps, substeps,
                                                       bound, initial=initial), config)
    prev_threads = torch.get_num_threads()
    torch.set_num_threads(config.torch_threads)
    try:
        return _optimize(road, params, dt, steps, substeps, config, initial, progress)
    finally:
        torch.set_num_threads(prev_threads)


def _optimize(road, params, dt, steps, substeps, config, initial, progress) -> OracleResult:
    t0 = time.perf_counter()
    road = np.asarray(road, dtype=np.float64)
    K, m, T = road.shape[0], int(substeps), int(steps)
    require(road.ndim == 2 and road.shape[1] >= T * m, "road", road.shape,
            f"(K, >= steps·substeps = {T * m})")
    w = parse_objective(config.objective)
    x_r = torch.from_numpy(np.ascontiguousarray(road[:, :T * m].reshape(K, T, m)))
    v_r = None
    if params.c_w > 0:      # the sub-steps' road velocity, as the simulator feeds it
        require(road.shape[1] >= T * m + 1, "road", road.shape,
                f"(K, >= steps·substeps + 1 = {T * m + 1}) when c_w > 0")
        v = np.diff(road[:, :T * m + 1], axis=1) / (dt / m)
        v_r = torch.from_numpy(np.ascontiguousarray(v.reshape(K, T, m)))
    s0 = torch.zeros(K, 4, dtype=torch.float64)
    s0[:, 0] = s0[:, 1] = torch.from_numpy(road[:, 0])

    theta_passive = torch.from_numpy(_theta_of(np.zeros((K, T)), np.zeros((K, T)), params))
    gen = torch.Generator().manual_seed(int(config.seed))
    starts = [theta_passive]
    for _ in range(config.restarts - 1):
        noise = torch.randn(theta_passive.shape, generator=gen, dtype=torch.float64)
        starts.append(theta_passive + config.init_scale * noise)
    for a in initial:
        a = np.asarray(a, dtype=np.float64)
        require(a.shape == (K, T, 2), "initial actions", a.shape, f"({K}, {T}, 2)")
        k_a, c_a = action_to_actuator(a, params)
        starts.append(torch.from_numpy(_theta_of(k_a, c_a, params)))
    R = len(starts)
    theta = torch.cat(starts).clone().requires_grad_(True)
    x_rep, s0_rep = x_r.repeat(R, 1, 1), s0.repeat(R, 1)
    v_rep = None if v_r is None else v_r.repeat(R, 1, 1)

    with torch.no_grad():
        v_p, a_p = _signals(theta_passive, s0, x_r, params, dt, v_r)
    v_p, a_p = v_p.clamp_min(1e-12), a_p.clamp_min(1e-12)
    # Adam minimises L = W·v/v_p + (1 − W)·a/a_p per row; the objective is L·norm.
    norm = v_p if w == 1.0 else a_p if w == 0.0 else torch.ones(K, dtype=torch.float64)
    scale_v, scale_a = (w / v_p).repeat(R), ((1 - w) / a_p).repeat(R)

    opt = torch.optim.Adam([theta], lr=config.lr)
    best = torch.full((K,), math.inf, dtype=torch.float64)
    best_theta = theta_passive.clone()
    iterations = config.iterations or 500
    history = np.empty(iterations)

    def keep(loss_rows: torch.Tensor) -> None:
        """Per road, keep the best sequence of this evaluation over all restarts."""
        per = loss_rows.reshape(R, K)
        r_best = per.argmin(dim=0)
        val = per[r_best, torch.arange(K)]
        better = val < best
        if bool(better.any()):
            cand = theta.detach().reshape(R, K, T, 2)[r_best, torch.arange(K)]
            best_theta[better] = cand[better]
            best[better] = val[better]

    for it in range(iterations):
        frac = it / max(1, iterations - 1)
        lr = config.lr_final + 0.5 * (config.lr - config.lr_final) * (1 + math.cos(math.pi * frac))
        for group in opt.param_groups:
            group["lr"] = lr
        opt.zero_grad(set_to_none=True)
        v, a = _signals(theta, s0_rep, x_rep, params, dt, v_rep)
        loss_rows = scale_v * v + scale_a * a               # objective / passive objective
        loss_rows.sum().backward()
        keep(loss_rows.detach())
        opt.step()
        history[it] = float((best * norm).sum())
        if progress is not None:
            progress(it, history[it])
    with torch.no_grad():                                   # the last step's result too
        v, a = _signals(theta, s0_rep, x_rep, params, dt, v_rep)
        keep(scale_v * v + scale_a * a)
    history[-1] = float((best * norm).sum())

    k_a, c_a = (x.detach().numpy() for x in _settings(best_theta, params))
    actions = actuator_to_action(k_a, c_a, params)
    return OracleResult(actions=actions, objective=(best * norm).numpy(),
                        passive_objective=norm.numpy(), history=history,
                        seconds=time.perf_counter() - t0)
