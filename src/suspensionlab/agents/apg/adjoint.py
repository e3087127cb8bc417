"""The closed loop's loss and its exact gradient in numpy: forward pass, then the adjoint.

The paper protocol's closed loop of `rollout.differentiable` on the seed's quarter car (the
matrices of `CarMatrices`, the action map `vehicle.params.NUMPY_MAP`), vectorised over the
cars with numpy, and its reverse-mode derivative written out by hand: backpropagation
through time through the RK4 matrix maps, the action map and the MLP. Autograd through the
torch loop builds dozens of tiny nodes per control step; this pass costs a fraction of that
(tests/test_apg.py pins its forward pass and its gradient to the torch loop's, which
tests/test_rollout_differentiable.py pins to `Rollout`).

One RK4 step's matrices (M, g, the body-acceleration rows) are polynomials of degree <= 4
in the car's total stiffness K and damping C (`StepMaps`): each control step evaluates
them for every car with one matrix product of its monomials, and the adjoint reads ∂/∂K,
∂/∂C off the derivative polynomials with another, instead of building and differentiating
the RK4 map's Horner form car by car.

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

from ...common.blas import one_blas_thread
from ...common.validation import require
from ...rollout import observations
from ...vehicle.params import NUMPY_MAP
from .closed_loop import CarMatrices

STATE_KINDS = ("state", "state-preview")
"""Observation kinds the adjoint handles."""

DEGREE = 4
"""Degree of the RK4 step map M(K, C) in the settings."""
MONOMIALS = tuple((a, d - a) for d in range(DEGREE + 1) for a in range(d, -1, -1))
"""(i, j) of the monomials γ^i·κ^j (γ = C/C_s, κ = K/K_s), by degree (the first
`N_LOW`: degree < `DEGREE`)."""
N_LOW = sum(1 for a, b in MONOMIALS if a + b < DEGREE)
"""Monomials of degree < `DEGREE` (those of the derivative polynomials)."""
F_MG, F_UWA = slice(0, 20), slice(20, 32)
"""Columns of a step's F: [M | g] (4×5, row-major), then the rows u, w, A₂ (3×4)."""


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


@dataclass(frozen=True)
class StepMaps:
    """One control step's maps as polynomials in γ = C/C_s, κ = K/K_s.

    With A(K, C) = A₀ + K·E_K + C·E_C and X = h·A, one RK4 step is s' = M·s + g·f_r with
    M = I + X·P, g = h·P·b, P = I + X/2·(I + X/3·(I + X/4)); the true-time ẍ_b between
    s_j and s_{j+1} is u·s_j + w·s_{j+1} with u, w = A₂/2 ± h/8·(A·A)₂ (row 2: ẋ_b's), and
    the seed-sampled one A₂·s. Each is Σ_m coef_m·γ^i·κ^j over `MONOMIALS`.
    """

    coef: np.ndarray
    """(15, 32): F = monomials @ coef, columns `F_MG`, `F_UWA`."""
    dcoef: np.ndarray
    """(10, 64): [∂F/∂γ | ∂F/∂κ] = monomials[:, :N_LOW] @ dcoef."""
    C_s: float
    """Damping scale [N·s/m] (the passive c_b, or 1 when it is 0)."""
    K_s: float
    """Stiffness scale [N/m] (the passive k_b)."""


def _mul(P: dict, Q: dict) -> dict:
    """Product of two matrix polynomials {(i, j): coefficient}."""
    out: dict = {}
    for (a, b), p in P.items():
        for (c, d), q in Q.items():
            out[(a + c, b + d)] = out.get((a + c, b + d), 0.0) + p @ q
    return out


def _plus_identity(P: dict, scale: float) -> dict:
    """I + scale·P."""
    out = {k: scale * v for k, v in P.items()}
    out[(0, 0)] = np.eye(4) + out.get((0, 0), 0.0)
    return out


def step_maps(car: CarMatrices) -> StepMaps:
    """`StepMaps` of a car: the RK4 step's Horner form expanded in γ and κ."""
    p, h = car.params, car.h
    A0, EK, EC, b = (t.numpy() for t in (car.A0, car.EK, car.EC, car.b))
    C_s, K_s = (float(p.c_b) if p.c_b > 0 else 1.0), float(p.k_b)
    X = {(0, 0): h * A0, (1, 0): h * C_s * EC, (0, 1): h * K_s * EK}
    P = _plus_identity(_mul(X, _plus_identity(_mul(X, _plus_identity(X, 0.25)), 1 / 3)), 0.5)
    M = _plus_identity(_mul(X, P), 1.0)
    A2 = {key: v[2:3] / h for key, v in X.items()}                   # (1, 4) rows
    A2A = _mul(A2, {key: v / h for key, v in X.items()})
    q = h / 8.0
    index = {m: i for i, m in enumerate(MONOMIALS)}
    coef = np.zeros((len(MONOMIALS), 32))
    zero_row, zero = np.zeros((1, 4)), np.zeros((4, 4))
    for key, i in index.items():
        a2, a2a = A2.get(key, zero_row)[0], A2A.get(key, zero_row)[0]
        g = h * (P.get(key, zero) @ b)
        coef[i, F_MG] = np.hstack([M.get(key, zero), g[:, None]]).ravel()
        coef[i, F_UWA] = np.concatenate([0.5 * a2 + q * a2a, 0.5 * a2 - q * a2a, a2])
    dcoef = np.zeros((N_LOW, 64))
    for (a, c), i in index.items():
        if a:
            dcoef[index[(a - 1, c)], :32] += a * coef[i]
        if c:
            dcoef[index[(a, c - 1)], 32:] += c * coef[i]
    return StepMaps(coef, dcoef, C_s, K_s)


_EXP = np.array(MONOMIALS, dtype=np.float64).T          # (2, 15) exponents of γ, κ


def monomials(gamma: np.ndarray, kappa: np.ndarray, out: np.ndarray | None = None
              ) -> np.ndarray:
    """(n, 15): γ^i·κ^j of each car over `MONOMIALS`."""
    return np.multiply(np.power(gamma[:, None], _EXP[0]), np.power(kappa[:, None], _EXP[1]),
                       out=out)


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
    """
    with one_blas_thread():          # the tape's products are large enough to be split
        return _run(layers, T_in, heights, observation, car, steps, alpha, beta, gamma, grad)


def _run(layers, T_in, heights, observation, car, steps, alpha, beta, gamma, grad) -> Pass:
    kind, _ = observations.parse(observation)
    require(kind in STATE_KINDS, "observation", observation,
            f"of kind {' or '.join(STATE_KINDS)} for the adjoint")
    p, n_int = car.params, car.n_int
    maps = step_maps(car)
    H = np.asarray(heights, dtype=np.float64)
    n = H.shape[0]
    active = layers is not None
    grad = grad and active
    Ws = [np.asarray(w, dtype=np.float64) for w, _ in layers] if active else []
    bs = [np.asarray(b, dtype=np.float64) for _, b in layers] if active else []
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
            for i, (W, b) in enumerate(zip(Ws, bs, strict=True)):
                y = tape.acts[i + 1][k]
                np.matmul(x, W.T, out=y)
                y += b
                (np.tanh if i == len(Ws) - 1 else _relu)(y, out=y)
                x = y
            c_a, k_a = NUMPY_MAP[0](x[:, 0], x[:, 1], p.c_a_min, p.c_a_max, p.k_a_min,
                                    p.k_a_max)          # the one action map
            np.copyto(tape.slopes[k], np.where(x > 0, hi, lo))   # its slopes ∂(c_a, k_a)/∂a
            m = monomials((p.c_b + c_a) / maps.C_s, (p.k_b + k_a) / maps.K_s,
                          out=tape.mono[k])
            F = np.matmul(m, maps.coef, out=tape.F[k])
            S = tape.S[k]
        S[:, 0, :4] = s
        S[:, :, 4:] = (p.k_w * H[:, k])[:, None, None]       # f_r, held over the step
        MG = F[:, F_MG].reshape(n, 4, 5)
        for j in range(n_int):
            np.matmul(MG, S[:, j, :, None], out=S[:, j + 1, :4, None])
        D = np.matmul(S[:, :, :4], F[:, F_UWA].reshape(n, 3, 4).transpose(0, 2, 1))
        np.add(D[:, :-1, 0], D[:, 1:, 1], out=dense[:, k])      # u·s_j + w·s_{j+1}
        samp[:, k] = D[:, 0, 2]                                  # A₂·s_k
        vb[:, k] = s[:, 2]
        s = S[:, -1, :4]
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
    Tt = T_s.T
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
