"""The closed loop's loss and its exact gradient in numpy: forward pass, then the adjoint.

The paper protocol's closed loop of `rollout.differentiable` on the seed's quarter car (the
matrices of `CarMatrices`, the action map `vehicle.params.NUMPY_MAP`), vectorised over the
cars with numpy, and its reverse-mode derivative written out by hand: backpropagation
through time through the RK4 matrix maps, the action map and the MLP. Autograd through the
torch loop builds dozens of tiny nodes per control step; this pass costs a fraction of that
(tests/test_apg.py pins its forward pass and its gradient to the torch loop's, which
tests/test_rollout_differentiable.py pins to `Rollout`).

Each control step evaluates its RK4 maps for every car from the settings' monomials
(`closed_loop.StepMaps`: one matrix product), and the adjoint reads ∂/∂C, ∂/∂K off the
derivative polynomials (another); the forward pass keeps its tape in preallocated arrays
(`Tape`) and the weight gradients are one product per layer over all steps.

The loss of one episode of n cars over T steps is

    L = Σ_i α_i·Σ|ẋ_b(t_k)| + β_i·Σ|ẍ_b true-time| + γ_i·Σ|ẍ_b sampled|

(over cars i, steps and the true-time points); the trainer sets α, β, γ to its weights
over the passive sums on the same roads (per group of roads). The observation must be of
the ``state`` kinds (``state``, ``state-preview:N``), laid out by
`rollout.observations.layout`: the actor reads s_k, x_r, ẋ_r and the road ahead.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ...common.validation import require
from ...rollout import observations
from ...vehicle.params import NUMPY_MAP
from .closed_loop import F_MG, F_UWA, MONOMIALS, N_LOW, CarMatrices, StepMaps, monomials

STATE_KINDS = ("state", "state-preview")
"""Observation kinds the adjoint handles."""

@dataclass
class Pass:
    """One forward (and optionally backward) pass."""

    loss: float
    v_b: np.ndarray
    """(n, T) ẋ_b at t_k [m/s]."""
    a_b: np.ndarray
    """(n, T, n_int) true-time ẍ_b [m/s²]."""
    a_b_sampled: np.ndarray
    """(n, T) seed-sampled ẍ_b [m/s²]."""
    grads: list[tuple[np.ndarray, np.ndarray]] | None = None
    """∂L/∂(W_i, b_i) per layer (None for a forward pass only)."""


def road_features(H: np.ndarray, observation: str, T_in: np.ndarray, steps: int,
                  dt: float) -> np.ndarray:
    """(steps, n, F): T·obs_k of every step with the state's columns left at 0 (what the
    road contributes: x_r, ẋ_r, the preview), the columns placed by
    `rollout.observations.layout`."""
    lay = observations.layout(observation)
    n = H.shape[0]
    obs = np.zeros((steps, n, observations.dimension(observation)))
    x_r = H[:, :steps].T
    obs[:, :, lay["x_r"].start] = x_r
    obs[1:, :, lay["v_r"].start] = (x_r[1:] - x_r[:-1]) / dt
    if "preview" in lay:
        n_ahead = lay["preview"].stop - lay["preview"].start
        ahead = np.lib.stride_tricks.sliding_window_view(H, n_ahead + 1, axis=1)[:, :steps]
        obs[:, :, lay["preview"]] = np.swapaxes(ahead[..., 1:] - ahead[..., :1], 0, 1)
    return obs @ T_in.T


def run(layers: Sequence[tuple[np.ndarray, np.ndarray]] | None, T_in: np.ndarray | None,
        heights: np.ndarray, observation: str, car: CarMatrices, steps: int,
        alpha: float | np.ndarray = 1.0, beta: float | np.ndarray = 0.0,
        gamma: float | np.ndarray = 0.0, grad: bool = True) -> Pass:
    """Drive the MLP tanh(…relu(W₁·T·obs + b₁)…) over n roads; the loss and its gradient.

    Parameters
    ----------
    layers : sequence of (W (out, in), b (out,)), or None for passive
        The MLP after the input map (ReLU hidden, tanh out, 2 actions).
    T_in : ndarray (F, d)
        The fixed input map (`policy_net.input_map`).
    heights : ndarray (n, steps + N + 1)
        Road heights at the control instants (`trainer.heights_of`).
    observation : str
        A ``state`` kind (`STATE_KINDS`).
    car : CarMatrices
    steps : int
    alpha, beta, gamma : float or ndarray (n,)
        Loss weights of Σ|ẋ_b|, Σ|ẍ_b| (true time) and Σ|ẍ_b| (sampled): one for all
        cars, or one per car (road).
    grad : bool
        Also run the adjoint (needs `layers`).

    The road's features and the weight gradients are a few large matrix products: on a
    shared machine run the pass under `common.blas.one_blas_thread` (the trainer does).
    """
    kind, _ = observations.parse(observation)
    require(kind in STATE_KINDS, "observation", observation,
            f"of kind {' or '.join(STATE_KINDS)} for the adjoint")
    p, n_int = car.params, car.n_int
    maps = car.maps
    H = np.asarray(heights, dtype=np.float64)
    n = H.shape[0]
    active = layers is not None
    grad = grad and active
    Ws = [np.asarray(w, dtype=np.float64) for w, _ in layers] if active else []
    bs = [np.asarray(b, dtype=np.float64) for _, b in layers] if active else []
    WTs = [np.ascontiguousarray(W.T) for W in Ws]
    tape = Tape.empty(steps, n, n_int, [W.shape[1] for W in Ws]) if active else None
    if active:
        road = road_features(H, observation, T_in, steps, car.dt)
        T_s = np.ascontiguousarray(T_in[:, observations.layout(observation)["state"]].T)
        hi, lo = np.array([p.c_a_max, p.k_a_max]), np.array([-p.c_a_min, -p.k_a_min])
    else:
        F = np.broadcast_to(monomials(np.ones(1), np.ones(1)) @ maps.coef, (n, 32))
        S = np.empty((n, n_int + 1, 5))
    s = np.stack([H[:, 0], H[:, 0], np.zeros(n), np.zeros(n)], 1)
    vb = np.empty((n, steps))
    dense = np.empty((n, steps, n_int))
    samp = np.empty((n, steps))
    for k in range(steps):
        if active:
            x = tape.acts[0][k]
            np.matmul(s, T_s, out=x)
            x += road[k]
            for i, (WT, b) in enumerate(zip(WTs, bs, strict=True)):
                y = tape.acts[i + 1][k]
                np.matmul(x, WT, out=y)
                y += b
                (np.tanh if i == len(WTs) - 1 else _relu)(y, out=y)
                x = y
            c_a, k_a = NUMPY_MAP[0](x[:, 0], x[:, 1], p.c_a_min, p.c_a_max, p.k_a_min,
                                    p.k_a_max)          # the one action map
            np.copyto(tape.slopes[k], np.where(x > 0, hi, lo))   # its slopes ∂(c_a, k_a)/∂a
            m = monomials((p.c_b + c_a) / maps.C_s, (p.k_b + k_a) / maps.K_s,
                          out=tape.mono[k])
            F = np.matmul(m, maps.coef, out=tape.F[k])
            S = tape.S[k]
        S[:, 0, :4] = s
        vb[:, k] = s[:, 2]
        S[:, :, 4:] = (p.k_w * H[:, k])[:, None, None]       # f_r, held over the step
        MG = F[:, F_MG].reshape(n, 4, 5)
        for j in range(n_int):
            np.matmul(MG, S[:, j, :, None], out=S[:, j + 1, :4, None])
        D = np.matmul(S[:, :, :4], F[:, F_UWA].reshape(n, 3, 4).transpose(0, 2, 1))
        np.add(D[:, :-1, 0], D[:, 1:, 1], out=dense[:, k])      # u·s_j + w·s_{j+1}
        samp[:, k] = D[:, 0, 2]                                  # A₂·s_k
        s = S[:, -1, :4]                    # (the passive pass reuses S: copied first)
    alpha, beta, gamma = (np.broadcast_to(np.asarray(x, dtype=np.float64), (n,))
                          for x in (alpha, beta, gamma))
    loss = (alpha @ np.abs(vb).sum(1) + beta @ np.abs(dense).sum((1, 2))
            + gamma @ np.abs(samp).sum(1))
    out = Pass(float(loss), vb, dense, samp)
    if grad:
        out.grads = _adjoint(Ws, T_s, tape, maps, alpha[:, None] * np.sign(vb),
                             beta[:, None, None] * np.sign(dense),
                             gamma[:, None] * np.sign(samp))
    return out


def _relu(x: np.ndarray, out: np.ndarray) -> np.ndarray:
    return np.maximum(x, 0.0, out=out)


@dataclass(frozen=True)
class Tape:
    """What the forward pass keeps for the adjoint, per control step k."""

    acts: list[np.ndarray]
    """(steps, n, width) per layer: the input features T·obs, then each layer's output."""
    slopes: np.ndarray
    """(steps, n, 2): ∂(c_a, k_a)/∂(a0, a1) of the action map."""
    mono: np.ndarray
    """(steps, n, 15): the settings' monomials (`monomials`)."""
    F: np.ndarray
    """(steps, n, 32): the step's maps (`StepMaps`)."""
    S: np.ndarray
    """(steps, n, n_int + 1, 5): the RK4 points s_j of the step and f_r (column 4)."""

    @classmethod
    def empty(cls, steps: int, n: int, n_int: int, widths: list[int]) -> Tape:
        e = np.empty
        return cls([e((steps, n, w)) for w in widths] + [e((steps, n, 2))],
                   e((steps, n, 2)), e((steps, n, len(MONOMIALS))), e((steps, n, 32)),
                   e((steps, n, n_int + 1, 5)))


def _adjoint(Ws, T_s, tape: Tape, maps: StepMaps, sv, sd, ss
             ) -> list[tuple[np.ndarray, np.ndarray]]:
    """∂L/∂(W_i, b_i): the forward pass's tape run backwards (sv, sd, ss: ∂L/∂ẋ_b,
    ∂L/∂ẍ_b true time, ∂L/∂ẍ_b sampled)."""
    steps, n = tape.F.shape[:2]
    n_int = tape.S.shape[2] - 1
    acts = tape.acts
    G_out = [np.empty_like(a) for a in acts[1:]]          # ∂L/∂(pre-activation) per layer
    lam = np.zeros((n, 4))
    Lam = np.empty((n, n_int, 4))                         # ∂L/∂s_{j+1} of the step's RK4 points
    GF = np.empty((n, 32))
    weights = np.zeros((n, 3, n_int + 1))                 # of s_j in ∂L/∂(u, w, A₂)
    scale = np.array([1.0 / maps.C_s, 1.0 / maps.K_s])
    Tt = np.ascontiguousarray(T_s.T)
    for k in range(steps - 1, -1, -1):
        F, S = tape.F[k], tape.S[k]
        M = F[:, F_MG].reshape(n, 4, 5)[:, :, :4]
        uw = F[:, F_UWA].reshape(n, 3, 4)[:, :2]
        sig = sd[:, k]                                    # ∂L/∂ẍ_b at the step's points
        su = sig[:, :, None, None] * uw[:, None]           # (n, n_int, 2 (u, w), 4)
        np.add(lam, su[:, -1, 1], out=Lam[:, -1])
        for j in range(n_int - 1, 0, -1):                 # ∂L/∂s_j = Mᵀ·∂L/∂s_{j+1} + …
            y = np.matmul(Lam[:, j, None, :], M)[:, 0]
            np.add(y, su[:, j, 0] + su[:, j - 1, 1], out=Lam[:, j - 1])
        lam = np.matmul(Lam[:, 0, None, :], M)[:, 0] + su[:, 0, 0]
        GF[:, F_MG] = np.matmul(Lam.transpose(0, 2, 1), S[:, :-1]).reshape(n, 20)
        weights[:, 0, :-1] = sig
        weights[:, 1, 1:] = sig
        weights[:, 2, 0] = ss[:, k]
        GF[:, F_UWA] = np.matmul(weights, S[:, :, :4]).reshape(n, 12)
        lam[:, 2] += sv[:, k]
        lam += ss[:, k, None] * F[:, 28:32]
        dF = (tape.mono[k][:, :N_LOW] @ maps.dcoef).reshape(n, 2, 32)
        a = acts[-1][k]
        G = G_out[-1][k]                                  # ∂L/∂(c_a, k_a) → the tanh's input
        np.multiply(np.matmul(dF, GF[:, :, None])[:, :, 0] * scale, tape.slopes[k], out=G)
        G *= 1.0 - a * a
        for i in range(len(Ws) - 1, -1, -1):
            G = G @ Ws[i]
            if i > 0:
                G *= acts[i][k] > 0
                G_out[i - 1][k] = G
        lam += G @ Tt
    grads = []
    for i in range(len(Ws)):
        g = G_out[i].reshape(-1, G_out[i].shape[-1])
        grads.append((g.T @ acts[i].reshape(-1, acts[i].shape[-1]), g.sum(0)))
    return grads
