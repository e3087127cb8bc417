"""A reference integrator for the nonlinear half and full car: solve_ivp on mode-switched
right-hand sides written here from the equations (not from `vehicle.car`), restarted at
every kink of any corner (an event), so each segment is smooth."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

EPS = (1e-9, 1e-14, 1e-14, 1e-14)
"""How far past a kink [N, m, m, m/s] the reference switches sides."""


class CarRef:
    """The car's equations with each corner's kinks fixed by a mode: per corner (contact,
    upper stop, lower stop, rebound)."""

    def __init__(self, params, c_a, k_a, u=None):
        g = params.geometry()
        self.g, self.nl = g, params.nonlinear
        self.D, self.C = g.n_dof, g.n_corners
        self.K = g.k_s + np.asarray(k_a, dtype=float)
        self.Cd = g.c_s + np.asarray(c_a, dtype=float)
        self.u = np.zeros(self.C) if u is None else np.asarray(u, dtype=float)
        self.W = np.broadcast_to(params.static_tyre_load, (self.C,))
        r, c = np.array([self.nl.damping(x) for x in g.c_s]).T
        self.dc_r, self.dc_c = r - g.c_s, c - g.c_s

    def _split(self, z):
        D, C = self.D, self.C
        q, zw, qd, zwd = z[:D], z[D:D + C], z[D + C:2 * D + C], z[2 * D + C:]
        return q, zw, qd, zwd, self.g.T @ q - zw, self.g.T @ qd - zwd

    def rhs(self, z, mode, x_r):
        nl, g = self.nl, self.g
        q, zw, qd, zwd, d, dd = self._split(z)
        F = -self.K * d - self.Cd * dd - nl.spring_k3 * d**3 + self.u - g.k_arb @ d
        gap = nl.bump_stop_gap
        for c in range(self.C):
            if mode[c][1]:
                e = d[c] - gap
                F[c] -= nl.bump_stop_k * e + nl.bump_stop_k3 * e**3
            if mode[c][2]:
                e = d[c] + gap
                F[c] -= nl.bump_stop_k * e + nl.bump_stop_k3 * e**3
            F[c] -= (self.dc_r[c] if mode[c][3] else self.dc_c[c]) * dd[c]
        tyre = np.array([g.k_t[c] * (x_r[c] - zw[c]) if mode[c][0] else -self.W[c]
                         for c in range(self.C)])
        return np.concatenate([qd, zwd, (g.T.T @ F) / g.m_body, (-F + tyre) / g.m_w])

    def switches(self, z, x_r):
        """(C, 4): W + T, d − gap, d + gap, ḋ per corner (absent terms never switch)."""
        nl, g = self.nl, self.g
        _, zw, _, _, d, dd = self._split(z)
        gap = np.inf if nl.bump_stop_gap is None else nl.bump_stop_gap
        tyre = (self.W + g.k_t * (x_r - zw)) if nl.tyre_lift_off else np.full(self.C, np.inf)
        return np.stack([tyre, d - gap, d + gap, dd], axis=1)


def reference(params, s0, x_r, dt: float, c_a=0.0, k_a=0.0, u=None, rtol: float = 1e-12,
              atol: float = 1e-13):
    """States at the control instants (T + 1, S) and the kinks crossed per kind (4,);
    x_r (T, C, m) held over each of m sub-steps, c_t = 0, the setting held throughout."""
    ref = CarRef(params, c_a, k_a, u)
    T, C, m = x_r.shape
    h = dt / m
    y = np.asarray(s0, dtype=float)
    mode = [[True, False, False, False] for _ in range(C)]
    out, flips = [y], np.zeros(4, dtype=int)
    for k in range(T):
        for j in range(m):
            xr, t, t_end = x_r[k, :, j], 0.0, h
            g = ref.switches(y, xr)
            for c in range(C):
                for i in range(4):
                    if g[c, i] != 0:
                        mode[c][i] = g[c, i] < 0 if i == 2 else g[c, i] > 0
            while t < t_end:
                events, keys = [], []
                for c in range(C):
                    for i in range(4):
                        above = mode[c][i] if i != 2 else not mode[c][i]

                        def ev(_t, z, c=c, i=i, off=EPS[i] if above else -EPS[i], xr=xr):
                            return ref.switches(z, xr)[c, i] + off
                        ev.terminal = True
                        ev.direction = -1.0 if above else 1.0
                        events.append(ev)
                        keys.append((c, i))
                frozen = tuple(tuple(x) for x in mode)
                sol = solve_ivp(lambda _t, z, md=frozen, xr=xr: ref.rhs(z, md, xr), (t, t_end),
                                y, method="DOP853", rtol=rtol, atol=atol, events=events)
                # A failed reference says so, rather than a mismatch blamed on the model or
                # a loop that restarts from where it stopped again and again.
                assert sol.status >= 0, f"the reference failed at step {k}: {sol.message}"
                y = sol.y[:, -1]
                t = sol.t[-1]
                if sol.status == 1:
                    for (c, i), te in zip(keys, sol.t_events, strict=True):
                        if len(te):
                            mode[c][i] = not mode[c][i]
                            flips[i] += 1
        out.append(y)
    return np.array(out), flips
