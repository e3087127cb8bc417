"""The closed loop's loss and its exact gradient in numpy: forward pass, then the adjoint.

The paper protocol's closed loop of `rollout.differentiable` on the seed's quarter car (the
matrices of `CarMatrices`, the action map `vehicle.params.NUMPY_MAP`), vectorised over the
cars with numpy, and its reverse-mode derivative written out by hand: backpropagation
through time through the RK4 matrix maps (their Horner construction included), the action
map and the MLP. Autograd through the torch loop builds dozens of tiny nodes per control
step; this pass costs a fraction of that (tests/test_apg.py pins its forward
pass and its gradient to the torch loop's, which tests/test_rollout_differentiable.py pins
to `Rollout`).

The loss of one episode of n cars over T steps is

    L = Σ_i α_i·Σ|ẋ_b(t_k)| + β_i·Σ|ẍ_b true-time| + γ_i·Σ|ẍ_b sampled|

(over cars i, steps and the true-time points); the trainer sets α, β, γ to its weights
over the passive sums on the same roads (per group of roads). The observation must be of
the ``state`` kinds (``state``, ``state-preview:N``): the actor reads s_k, x_r, ẋ_r and
the road ahead.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ...common.validation import require
from ...rollout import observations
from ...vehicle.params import NUMPY_MAP
from .closed_loop import CarMatrices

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


def _np(car: CarMatrices):
    return (car.A0.numpy(), car.EK.numpy(), car.EC.numpy(), car.b.numpy())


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
    """
    kind, n_ahead = observations.parse(observation)
    require(kind in STATE_KINDS, "observation", observation,
            f"of kind {' or '.join(STATE_KINDS)} for the adjoint")
    p, dt, h, n_int = car.params, car.dt, car.h, car.n_int
    A0, EK, EC, bvec = _np(car)
    H = np.asarray(heights, dtype=np.float64)
    n = H.shape[0]
    eye = np.eye(4)
    active = layers is not None
    grad = grad and active
    Ws = [np.asarray(w, dtype=np.float64) for w, _ in layers] if active else []
    bs = [np.asarray(b, dtype=np.float64) for _, b in layers] if active else []
    s = np.stack([H[:, 0], H[:, 0], np.zeros(n), np.zeros(n)], 1)
    v_r = np.zeros(n)
    vb = np.empty((n, steps))
    dense = np.empty((n, steps, n_int))
    samp = np.empty((n, steps))
    tape = []
    q = h / 8.0
    for k in range(steps):
        x_r = H[:, k]
        if active:
            obs = np.empty((n, 6 + n_ahead))
            obs[:, :4] = s
            obs[:, 4] = x_r
            obs[:, 5] = v_r
            if n_ahead:
                obs[:, 6:] = H[:, k + 1:k + 1 + n_ahead] - x_r[:, None]
            x = obs @ T_in.T
            acts = [x]
            for i, (W, b) in enumerate(zip(Ws, bs, strict=True)):
                pre = x @ W.T + b
                x = np.tanh(pre) if i == len(Ws) - 1 else np.maximum(pre, 0.0)
                acts.append(x)
            a = np.clip(x, -1.0, 1.0)
            c_a, k_a = NUMPY_MAP[0](a[:, 0], a[:, 1], p.c_a_min, p.c_a_max, p.k_a_min,
                                    p.k_a_max)          # the one action map
            dc = np.where(a[:, 0] > 0, p.c_a_max, -p.c_a_min)     # its slopes, for the adjoint
            dk = np.where(a[:, 1] > 0, p.k_a_max, -p.k_a_min)
        else:
            c_a = k_a = np.zeros(n)
        K, C = p.k_b + k_a, p.c_b + c_a
        X = h * (A0 + K[:, None, None] * EK + C[:, None, None] * EC)
        Q3 = eye + X / 4
        Q2 = eye + (X / 3) @ Q3
        P = eye + (X / 2) @ Q2
        M = eye + X @ P
        g = h * (P @ bvec)
        A2 = X[:, 2, :] / h
        A2A = np.einsum("nl,nlm->nm", A2, X) / h
        u, w = 0.5 * A2 + q * A2A, 0.5 * A2 - q * A2A
        vb[:, k] = s[:, 2]
        samp[:, k] = np.einsum("ni,ni->n", A2, s)
        gf = g * (p.k_w * x_r)[:, None]
        S = np.empty((n, n_int + 1, 4))
        S[:, 0] = s
        for j in range(n_int):
            S[:, j + 1] = np.einsum("nij,nj->ni", M, S[:, j]) + gf
        dense[:, k] = np.einsum("nji,ni->nj", S[:, :-1], u) + np.einsum("nji,ni->nj",
                                                                         S[:, 1:], w)
        if grad:
            tape.append((acts, dc, dk, X, Q3, Q2, P, M, A2, u, w, S, x_r))
        s = S[:, -1]
        v_r = (H[:, k + 1] - x_r) / dt
    alpha, beta, gamma = (np.broadcast_to(np.asarray(x, dtype=np.float64), (n,))
                          for x in (alpha, beta, gamma))
    loss = (alpha @ np.abs(vb).sum(1) + beta @ np.abs(dense).sum((1, 2))
            + gamma @ np.abs(samp).sum(1))
    out = Pass(float(loss), vb, dense, samp)
    if not grad:
        return out
    gW = [np.zeros_like(W) for W in Ws]
    gb = [np.zeros_like(b) for b in bs]
    lam = np.zeros((n, 4))
    sd = beta[:, None, None] * np.sign(dense)
    sv, ss = alpha[:, None] * np.sign(vb), gamma[:, None] * np.sign(samp)
    for k in range(steps - 1, -1, -1):
        acts, dc, dk, X, Q3, Q2, P, M, A2, u, w, S, x_r = tape[k]
        GM = np.zeros((n, 4, 4))
        Gg = np.zeros((n, 4))
        Gu = np.zeros((n, 4))
        Gw = np.zeros((n, 4))
        f = p.k_w * x_r
        for j in range(n_int - 1, -1, -1):
            sig = sd[:, k, j][:, None]
            lam = lam + sig * w
            GM += lam[:, :, None] * S[:, j][:, None, :]
            Gg += lam * f[:, None]
            Gu += sig * S[:, j]
            Gw += sig * S[:, j + 1]
            lam = np.einsum("nij,ni->nj", M, lam) + sig * u
        lam[:, 2] += sv[:, k]
        GA2 = ss[:, k][:, None] * S[:, 0]
        lam = lam + ss[:, k][:, None] * A2
        # u, w ← A2, A2A ← A2, X; g ← P; M ← X, P; Horner: P ← X, Q2 ← X, Q3 ← X.
        GA2 = GA2 + 0.5 * (Gu + Gw)
        GA2A = q * (Gu - Gw)
        GA2 = GA2 + np.einsum("nm,nlm->nl", GA2A, X) / h
        GX = A2[:, :, None] * GA2A[:, None, :] / h
        GX[:, 2, :] += GA2 / h
        GP = h * Gg[:, :, None] * bvec[None, None, :]
        GX += GM @ np.swapaxes(P, 1, 2)
        GP += np.swapaxes(X, 1, 2) @ GM
        GX += GP @ np.swapaxes(Q2, 1, 2) / 2
        GQ2 = np.swapaxes(X, 1, 2) @ GP / 2
        GX += GQ2 @ np.swapaxes(Q3, 1, 2) / 3
        GQ3 = np.swapaxes(X, 1, 2) @ GQ2 / 3
        GX += GQ3 / 4
        GK = h * np.einsum("nij,ij->n", GX, EK)
        GC = h * np.einsum("nij,ij->n", GX, EC)
        a = acts[-1]
        G = np.stack([GC * dc, GK * dk], 1) * (1.0 - a * a)
        for i in range(len(Ws) - 1, -1, -1):
            gW[i] += G.T @ acts[i]
            gb[i] += G.sum(0)
            G = G @ Ws[i]
            if i > 0:
                G = G * (acts[i] > 0)
        lam = lam + (G @ T_in)[:, :4]
    out.grads = list(zip(gW, gb, strict=True))
    return out
