"""The reverse sweep of the differentiable closed loop: ∂(episode)/∂(actions) by hand.

`DifferentiableRollout.run` drives `Rollout` itself with the actor in the loop (each step's
call on its own small graph, obs → action) and puts the episode on the autograd graph as
one node (`differentiable.Episode`) whose inputs are the actions. Its backward is this
sweep (numpy and numba; the actor's part through a callback): given the adjoints of the
recorded states s_k, settings, observations and true-time body accelerations, the adjoint
of each action a_k through every later step of the loop. Autograd then carries it on
through the steps' graphs into whatever the actor depends on (its weights).

Everything between the actions and the states is piecewise linear with held inputs, so
each piece's adjoint is short (k = T − 1 … 0):

1. the plant over step k (`step_adjoint`, compiled): with the setting held, ṡ = A0·s +
   B_force·F + B_road·f_r where each corner's suspension force F_c = u_c − K_c·d_c(s) −
   C_c·ḋ_c(s) (`LinearPlant`: ∂A/∂K_c = −B_force[:, c]·d_c, ∂A/∂C_c = −B_force[:, c]·ḋ_c,
   read off the plant and checked); the internal RK4 steps are recomputed from s_k and
   reversed stage by stage, the true-time samples (f at each step's cubic Hermite
   midpoint) with them. This gives ∂/∂s_k, ∂/∂K_c, ∂/∂C_c, ∂/∂u_c;
2. the setting's columns from (K, C, u); the actuator's stages in reverse (`Lag`: a
   constant gain; `RateLimit`, `SemiActive`: the clip's mask, ½ where the value sits on a
   bound, as torch's maximum/minimum take it; `Delay`: a shift); the action map's slope
   (c_a,max or −c_a,min by the clipped action's sign, 0 beyond ±1, F_max for the force);
3. the actor: λ_obs = (∂a/∂obs)^T·λ_a at the observation read, by the step's own graph
   (`Tape.actor_vjp`);
4. the sensors: their bias and noise add constants, their delay moves the measured
   columns' adjoint to the reading D steps earlier;
5. the observation (`observations.layout`): each column one signal, a row over the state
   (the state itself, v_b = V·s, v_w, the deflection D·s; the previous step's v_b and v_w
   on s_{k−1}), the accelerometers' a_b = V·ṡ(s_k; setting of step k − 1) bilinear; the
   road, its velocity and the preview are the road's (no adjoint).

Why by hand: autograd through the loop built op by op records some hundred small nodes per
control step (per-car matrix products of the RK4 maps, the observation's columns); here
the plant's part of a step is one compiled call on its sparse factors (a few dozen nonzeros
for the full car), the rest a handful of numpy operations on (·, n) arrays.

tests/test_rollout_differentiable.py pins the gradients to autograd through the loop built
op by op (`DifferentiableRollout.run_autograd`) for every configuration, and to finite
differences.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numba
import numpy as np

from ..actuation import Chain, Delay, Lag, RateLimit, SemiActive
from ..actuation.dynamics import lag_gain
from ..common.validation import InputError
from . import observations


def _coo(a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(rows, cols, values) of a matrix's nonzero entries."""
    r, c = np.nonzero(a)
    return r.astype(np.int64), c.astype(np.int64), np.ascontiguousarray(a[r, c], np.float64)


def damping_rows(plant) -> np.ndarray:
    """(C, S): each corner's deflection rate ḋ_c as a row over s, read off ∂A/∂C_c =
    −B_force[:, c]·ḋ_c (InputError where the damping acts beyond the corner's own force;
    `read_linear` checks the same of ∂A/∂K_c and the deflection)."""
    R = []
    for c in range(plant.n_corners):
        b = plant.B_force[:, c]
        r = -(b @ plant.AC[c]) / (b @ b)
        if not np.allclose(plant.AC[c], -np.outer(b, r), rtol=1e-12,
                           atol=1e-12 * np.abs(plant.AC[c]).max()):
            raise InputError(f"corner {c}: its damping acts beyond its own force; the "
                             "differentiable closed loop needs ∂A/∂C_c = −B_force[:, c]·ḋ_c")
        R.append(r)
    return np.array(R)


def kernel_rows(plant, R: np.ndarray) -> tuple:
    """The plant's sparse factors as `step_adjoint` takes them: A0, B_force, the deflections
    D, their rates R, B_road, and the transposes of A0 and B_force, each (rows, cols,
    values)."""
    A0, Bf = _coo(plant.A0), _coo(plant.B_force)
    return (A0, Bf, _coo(plant.deflection), _coo(R), _coo(plant.B_road),
            (A0[1], A0[0], A0[2]), (Bf[1], Bf[0], Bf[2]))


@numba.njit(cache=True, inline="always")
def _mv(coo, x, out, sign):
    """out[rows] += sign·values·x[cols], for every car (the last axis)."""
    rows, cols, vals = coo
    n = x.shape[1]
    for e in range(rows.size):
        r, c, v = rows[e], cols[e], sign * vals[e]
        for b in range(n):
            out[r, b] += v * x[c, b]


@numba.njit(cache=True, inline="always")
def _f(y, K, Cd, u, fr, P, out, F, dd, dv, inputs):
    """out = A(K, C)·y (+ B_force·u + B_road·f_r with `inputs`): the plant's ṡ."""
    A0, Bf, D, R, Br, _, _ = P
    out[:] = 0.0
    _mv(A0, y, out, 1.0)
    dd[:] = 0.0
    dv[:] = 0.0
    _mv(D, y, dd, 1.0)
    _mv(R, y, dv, 1.0)
    for c in range(K.shape[0]):
        for b in range(K.shape[1]):
            F[c, b] = (u[c, b] if inputs else 0.0) - K[c, b] * dd[c, b] - Cd[c, b] * dv[c, b]
    _mv(Bf, F, out, 1.0)
    if inputs:
        _mv(Br, fr, out, 1.0)


@numba.njit(cache=True, inline="always")
def _f_adjoint(y, mu, K, Cd, P, lam, lamK, lamC, lamU, beta, dd, dv, inputs):
    """Add the adjoint of `_f` at y with output adjoint mu: λ_y to lam, the corner terms to
    lamK, lamC (and lamU with `inputs`)."""
    _, _, D, R, _, A0t, Bft = P
    _mv(A0t, mu, lam, 1.0)
    beta[:] = 0.0
    _mv(Bft, mu, beta, 1.0)
    dd[:] = 0.0
    dv[:] = 0.0
    _mv(D, y, dd, 1.0)
    _mv(R, y, dv, 1.0)
    for c in range(K.shape[0]):
        for b in range(K.shape[1]):
            be = beta[c, b]
            lamK[c, b] -= be * dd[c, b]
            lamC[c, b] -= be * dv[c, b]
            if inputs:
                lamU[c, b] += be
            dd[c, b] = K[c, b] * be
            dv[c, b] = Cd[c, b] * be
    rows, cols, vals = D
    _mv((cols, rows, vals), dd, lam, -1.0)
    rows, cols, vals = R
    _mv((cols, rows, vals), dv, lam, -1.0)


@numba.njit(cache=True, inline="always")
def _axpy(out, a, x, b, y):
    """out = a·x + b·y (elementwise; out may be x or y)."""
    for r in range(out.shape[0]):
        for c in range(out.shape[1]):
            out[r, c] = a * x[r, c] + b * y[r, c]


@numba.njit(cache=True)
def step_adjoint(s, K, Cd, u, fr, lam, gd, body, h, n_int, P, lamK, lamC, lamU):
    """The adjoint of one control step of the plant, for every car (the last axis).

    s (S, n) the state at t_k; K, Cd, u (C, n) the held total stiffness, damping and
    force; fr (m, C, n) each sub-step's road force; lam (S, n): in λ(s_{k+1}), out λ(s_k);
    gd (q, B, n) the adjoint of the true-time samples of the body rows `body` (q = 0: none);
    h the RK4 step, n_int per sub-step; P the plant's factors and transposes. Writes
    lamK, lamC, lamU (C, n).
    """
    S, n = s.shape
    m = fr.shape[0]
    nc = K.shape[0]
    q = m * n_int
    Y = np.empty((q + 1, 4, S, n))         # each RK4 step's stage points (Y[i, 0] its start)
    w = np.empty((8, S, n))
    cw = np.empty((3, nc, n))
    k1, k2, k3, k4 = w[0], w[1], w[2], w[3]
    F, dd, dv = cw[0], cw[1], cw[2]
    Y[0, 0] = s
    i = 0
    for j in range(m):
        for _ in range(n_int):
            x = Y[i, 0]
            _f(x, K, Cd, u, fr[j], P, k1, F, dd, dv, True)
            _axpy(Y[i, 1], 1.0, x, 0.5 * h, k1)
            _f(Y[i, 1], K, Cd, u, fr[j], P, k2, F, dd, dv, True)
            _axpy(Y[i, 2], 1.0, x, 0.5 * h, k2)
            _f(Y[i, 2], K, Cd, u, fr[j], P, k3, F, dd, dv, True)
            _axpy(Y[i, 3], 1.0, x, h, k3)
            _f(Y[i, 3], K, Cd, u, fr[j], P, k4, F, dd, dv, True)
            nxt = Y[i + 1, 0]
            for r in range(S):
                for b in range(n):
                    nxt[r, b] = x[r, b] + h / 6.0 * (k1[r, b] + 2.0 * k2[r, b]
                                                    + 2.0 * k3[r, b] + k4[r, b])
            i += 1
    lamK[:] = 0.0
    lamC[:] = 0.0
    lamU[:] = 0.0
    dense = gd.shape[0] > 0
    lx, mu, l4, delta = w[4], w[5], w[6], w[7]
    for i in range(q - 1, -1, -1):
        j = i // n_int
        x, x1 = Y[i, 0], Y[i + 1, 0]
        lx[:] = 0.0
        if dense:
            # a = [f(s_mid)]_body, s_mid = ½(x + x1) + h/8·A·(x − x1)
            _axpy(delta, 1.0, x, -1.0, x1)
            _f(delta, K, Cd, u, fr[j], P, k1, F, dd, dv, False)
            for r in range(S):
                for b in range(n):
                    k2[r, b] = 0.5 * (x[r, b] + x1[r, b]) + 0.125 * h * k1[r, b]
            mu[:] = 0.0
            for r in range(body.size):
                mu[body[r]] = gd[i, r]
            l4[:] = 0.0
            _f_adjoint(k2, mu, K, Cd, P, l4, lamK, lamC, lamU, F, dd, dv, True)
            _axpy(lam, 1.0, lam, 0.5, l4)
            _axpy(lx, 1.0, lx, 0.5, l4)
            _axpy(mu, 0.0, mu, 0.125 * h, l4)
            l4[:] = 0.0
            _f_adjoint(delta, mu, K, Cd, P, l4, lamK, lamC, lamU, F, dd, dv, False)
            _axpy(lam, 1.0, lam, -1.0, l4)
            _axpy(lx, 1.0, lx, 1.0, l4)
        # x1 = x + h/6·(k1 + 2k2 + 2k3 + k4), k_i = f(Y[i, i − 1]): their adjoints
        _axpy(lx, 1.0, lx, 1.0, lam)
        _axpy(k4, 0.0, k4, h / 6.0, lam)
        _axpy(k3, 0.0, k3, h / 3.0, lam)
        _axpy(k2, 0.0, k2, h / 3.0, lam)
        _axpy(k1, 0.0, k1, h / 6.0, lam)
        l4[:] = 0.0
        _f_adjoint(Y[i, 3], k4, K, Cd, P, l4, lamK, lamC, lamU, F, dd, dv, True)
        _axpy(lx, 1.0, lx, 1.0, l4)
        _axpy(k3, 1.0, k3, h, l4)
        l4[:] = 0.0
        _f_adjoint(Y[i, 2], k3, K, Cd, P, l4, lamK, lamC, lamU, F, dd, dv, True)
        _axpy(lx, 1.0, lx, 1.0, l4)
        _axpy(k2, 1.0, k2, 0.5 * h, l4)
        l4[:] = 0.0
        _f_adjoint(Y[i, 1], k2, K, Cd, P, l4, lamK, lamC, lamU, F, dd, dv, True)
        _axpy(lx, 1.0, lx, 1.0, l4)
        _axpy(k1, 1.0, k1, 0.5 * h, l4)
        _f_adjoint(x, k1, K, Cd, P, lx, lamK, lamC, lamU, F, dd, dv, True)
        lam[:] = lx


def _clip_slope(x: np.ndarray, lo, hi) -> np.ndarray:
    """∂ min(max(x, lo), hi)/∂x as torch takes it: 1 inside, ½ on a bound, 0 outside."""
    inside = (x > lo) & (x < hi)
    return np.where(inside, 1.0, np.where((x == lo) | (x == hi), 0.5, 0.0))


class _StageAdjoint:
    """One actuator stage in reverse: λ(input of step k) from λ(output of step k)."""

    def __init__(self, stage, inputs: np.ndarray, outputs: np.ndarray, dt: float) -> None:
        """inputs, outputs: (T, A, n) the stage's input and output at every step."""
        self.kind = type(stage)
        T, A, n = inputs.shape
        self.carry = np.zeros((A, n))
        if isinstance(stage, Lag):
            self.gain = lag_gain(dt, stage.tau)
        elif isinstance(stage, RateLimit):
            prev = np.concatenate([np.zeros((1, A, n)), outputs[:-1]])
            step = (stage.rate * dt)[None, :, None]
            self.gain = _clip_slope(inputs - prev, -step, step)       # (T, A, n)
        elif isinstance(stage, SemiActive):
            g = np.zeros((T, A, n))
            g[:, stage.damping] = _clip_slope(inputs[:, stage.damping], stage.c_min,
                                              stage.c_max)
            self.gain = g
        elif isinstance(stage, Delay):
            self.steps = stage.steps
            self.pending = np.zeros((T, A, n))
        else:
            raise InputError(f"actuator stage {type(stage).__name__}: the differentiable "
                             "closed loop takes Delay, Lag, RateLimit and SemiActive")

    def reverse(self, lam_out: np.ndarray, k: int) -> np.ndarray:
        if self.kind is Delay:                      # out_k = in_{k−d}
            self.pending[k] = lam_out
            j = k + self.steps
            return self.pending[j] if j < self.pending.shape[0] else np.zeros_like(lam_out)
        if self.kind is SemiActive:
            return self.gain[k] * lam_out
        lam_y = lam_out + self.carry                # y_k = y_{k−1} + g·(in_k − y_{k−1})
        g = self.gain if self.kind is Lag else self.gain[k]
        self.carry = (1.0 - g) * lam_y
        return g * lam_y


def stages_of(built) -> tuple:
    """The stages of a built actuator (`ActuatorModel.build`), in order (() if ideal)."""
    if built is None:
        return ()
    return built.stages if isinstance(built, Chain) else (built,)


class Recorder:
    """An `Actuator` for `Rollout` that applies the stages of a built actuator (none: the
    ideal one) and records each stage's input and the realised setting of every step."""

    def __init__(self, built, n: int, n_actuators: int) -> None:
        self.n, self.n_actuators = n, n_actuators
        self.stages = stages_of(built)
        self.inputs: list[list[np.ndarray]] = [[] for _ in self.stages]
        """Per stage, its input (n, A) of every step."""
        self.settings: list[np.ndarray] = []
        """The realised setting (n, A) of every step."""

    def reset(self, idx: np.ndarray) -> None:
        for st in self.stages:
            st.reset(idx)

    def apply(self, command: np.ndarray, dt: float) -> np.ndarray:
        command = np.array(command, dtype=np.float64)
        for st, rec in zip(self.stages, self.inputs, strict=True):
            rec.append(command)
            command = np.array(st.apply(command, dt), dtype=np.float64)
        self.settings.append(command)
        return command.copy()


@dataclass(eq=False)
class Tape:
    """One episode as `Rollout` ran it, and what its reverse sweep needs."""

    twin: object
    """The `DifferentiableRollout` (plant, layout, sizes)."""
    actor_vjp: Callable[[int, np.ndarray], np.ndarray]
    """(k, λ_a (n, A)) → λ_obs = (∂a/∂obs)^T·λ_a (n, d) at the observation of step k."""
    heights: np.ndarray
    """(n, C, ≥ n_road) the road grid [m]."""
    state: np.ndarray
    """(n, T + 1, S)."""
    action: np.ndarray
    """(n, T, A) the actor's actions."""
    setting: np.ndarray
    """(n, T, A) the realised settings."""
    obs: np.ndarray
    """(n, T, d) what the actor read."""
    recorder: Recorder
    """The actuator stages' records."""
    sensor_delay: int
    """The sensors' delay D [steps] (0 without a sensor model)."""
    n_measured: int
    """The observation's measured columns (the sensors' reach)."""

    def backward(self, g_state, g_setting, g_obs, g_dense) -> np.ndarray:
        """λ(actions) (n, T, A) of the adjoints (numpy or None: zero) of the state
        (n, T + 1, S), the setting (n, T, A), the observation (n, T, d) and the body's
        true-time accelerations (n, T, q, B). Arrays are car-last inside, (T, ·, n)."""
        tw, p = self.twin, self.twin.plant
        n, T, A = self.action.shape
        S, nc, d = p.n_states, p.n_corners, self.obs.shape[2]
        lam_s = _cars_last(g_state, (T + 1, S, n))
        lam_set = _cars_last(g_setting, (T, A, n))
        lam_obs = None if g_obs is None else _cars_last(g_obs)
        gd = np.zeros((T, 0, 0, n)) if g_dense is None else _cars_last(g_dense)
        state = _cars_last(self.state)
        K, Cd, U = self._held(_cars_last(self.setting))
        slope = self._slopes()
        fr = self._road_forces(T)
        stages = self._stages()
        L_now, L_prev, ab = self._observation_rows(d)
        VA0, VB = tw.V.numpy() @ p.A0, tw.V.numpy() @ p.B_force
        body = np.asarray(tw.body, dtype=np.int64)
        D, R, force = p.deflection, tw.R, tw.force_max is not None
        nm, delay = self.n_measured, self.sensor_delay
        lam_ot = np.zeros((T, d, n)) if delay else None
        lam_a = np.zeros((T, A, n))
        lamK, lamC, lamU = np.empty((nc, n)), np.empty((nc, n)), np.empty((nc, n))
        for k in range(T - 1, -1, -1):
            lam = lam_s[k + 1].copy()                       # complete: every later use done
            step_adjoint(state[k], K[k], Cd[k], U[k], fr[k], lam, gd[k], body, tw.h,
                         tw.n_int, tw.rows, lamK, lamC, lamU)
            lam_s[k] += lam
            ls = lam_set[k]
            if force:
                ls += lamU
            else:
                ls[0::2] += lamC
                ls[1::2] += lamK
            for st in stages:
                ls = st.reverse(ls, k)
            lam_a[k] = la = slope[k] * ls
            lo = self.actor_vjp(k, np.ascontiguousarray(la.T)).T
            if lam_obs is not None:
                lo = lo + lam_obs[k]
            if delay:                                       # read D steps late
                lam_ot[max(k - delay, 0), :nm] += lo[:nm]
                lam_ot[k, nm:] += lo[nm:]
                lo = lam_ot[k]
            if k == 0:                    # the first observation reads the road's rest state
                break
            lam_s[k] += L_now.T @ lo
            lam_s[k - 1] += L_prev.T @ lo
            if ab is not None:                              # a_b = V·ṡ(s_k; setting k − 1)
                lab = lo[ab]
                beta = VB.T @ lab
                lam_s[k] += VA0.T @ lab - D.T @ (K[k - 1] * beta) - R.T @ (Cd[k - 1] * beta)
                lp = lam_set[k - 1]
                if force:
                    lp += beta
                else:
                    lp[0::2] -= beta * (R @ state[k])
                    lp[1::2] -= beta * (D @ state[k])
        return np.ascontiguousarray(np.moveaxis(lam_a, -1, 0))

    def _held(self, setting: np.ndarray):
        """Each step's total stiffness, damping and force per corner (T, C, n) of the
        settings (T, A, n)."""
        p = self.twin.plant
        T, _, n = setting.shape
        if self.twin.force_max is not None:
            shape = (T, p.n_corners, n)
            return (np.ascontiguousarray(np.broadcast_to(p.k_s[:, None], shape)),
                    np.ascontiguousarray(np.broadcast_to(p.c_s[:, None], shape)), setting)
        return (np.ascontiguousarray(p.k_s[:, None] + setting[:, 1::2]),
                np.ascontiguousarray(p.c_s[:, None] + setting[:, 0::2]),
                np.zeros((T, p.n_corners, n)))

    def _slopes(self) -> np.ndarray:
        """(T, A, n): ∂(commanded setting)/∂(action) of every step, column by column (the
        action map `make_action_map`: clipped to [−1, 1], where torch's clamp passes the
        gradient on the bounds too; each side of 0 to its own bound)."""
        a = _cars_last(self.action)
        inside = (a >= -1.0) & (a <= 1.0)
        if self.twin.force_max is not None:
            return float(self.twin.force_max) * inside
        pm = self.twin.model.params
        even = (np.arange(a.shape[1]) % 2 == 0)[None, :, None]       # c_a, then k_a
        hi = np.where(even, pm.c_a_max, pm.k_a_max)
        lo = np.where(even, pm.c_a_min, pm.k_a_min)
        return np.where(np.clip(a, -1.0, 1.0) > 0, hi, -lo) * inside

    def _stages(self) -> list:
        """The actuator's stages in reverse order, each with its records (`_StageAdjoint`)."""
        rec = self.recorder
        if not rec.stages:
            return []
        ins = [_cars_last(np.stack(x, 1)) for x in rec.inputs]
        outs = [*ins[1:], _cars_last(np.stack(rec.settings, 1))]
        return [_StageAdjoint(st, i, o, self.twin.dt)
                for st, i, o in zip(rec.stages, ins, outs, strict=True)][::-1]

    def _road_forces(self, T: int) -> np.ndarray:
        """(T, m, C, n): the road force k_t·x_r (+ c_t·ẋ_r) of every sub-step."""
        tw = self.twin
        m = tw.m
        H = self.heights
        n, nc = H.shape[:2]
        x = H[:, :, :T * m + 1]
        f = tw.plant.k_t[None, :, None] * x[:, :, :T * m]
        if tw.uses_road_velocity:
            f = f + tw.plant.c_t[None, :, None] * np.diff(x, axis=2) / (tw.dt / m)
        return np.ascontiguousarray(f.reshape(n, nc, T, m).transpose(2, 3, 1, 0))

    def _observation_rows(self, d: int):
        """(L_now (d, S), L_prev (d, S), a_b's columns or None): each observation column as
        a row over s_k and over s_{k−1} (`observations.layout`)."""
        tw = self.twin
        S, nc = tw.plant.n_states, tw.plant.n_corners
        wheel = np.zeros((nc, S))
        wheel[np.arange(nc), tw.wheel_v] = 1.0
        rows = {"state": np.eye(S), "v_b": tw.V.numpy(), "v_w": wheel,
                "deflection": tw.plant.deflection}
        L_now, L_prev, ab = np.zeros((d, S)), np.zeros((d, S)), None
        for name, cols in observations.layout(tw.observation, S, nc).items():
            if name in rows:
                L_now[cols] = rows[name]
            elif name in ("prev_v_b", "prev_v_w"):
                L_prev[cols] = rows[name[5:]]
            elif name == "a_b":
                ab = cols
        return L_now, L_prev, ab


def _cars_last(x: np.ndarray | None, shape: tuple | None = None) -> np.ndarray:
    """x (n, T, …) as a contiguous (T, …, n) array (zeros of `shape` for None)."""
    return np.zeros(shape) if x is None else np.ascontiguousarray(np.moveaxis(x, 0, -1))
