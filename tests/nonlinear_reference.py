"""A reference integrator for the nonlinear quarter car: solve_ivp on mode-switched
right-hand sides, restarted at every kink (an event), so each segment is smooth."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from suspensionlab.vehicle.params import QuarterCarParams


def _rhs(z, mode, p: QuarterCarParams, K, C, x_r):
    """The equations of `vehicle.nonlinear` with every kink's side fixed by `mode`:
    (contact, upper stop, lower stop, rebound), each True/False."""
    nl = p.nonlinear
    c_r, c_c = nl.damping(p.c_b)
    xb, xw, vb, vw = z
    d, dd = xb - xw, vb - vw
    F = -K * d - C * dd - nl.spring_k3 * d**3
    if mode[1]:
        e = d - nl.bump_stop_gap
        F -= nl.bump_stop_k * e + nl.bump_stop_k3 * e**3
    if mode[2]:
        e = d + nl.bump_stop_gap
        F -= nl.bump_stop_k * e + nl.bump_stop_k3 * e**3
    F -= ((c_r if mode[3] else c_c) - p.c_b) * dd
    T = p.k_w * (x_r - xw) if mode[0] else -p.static_tyre_load
    return np.array([vb, vw, F / p.m_b, (-F + T) / p.m_w])


def _switches(z, p: QuarterCarParams, x_r):
    nl = p.nonlinear
    gap = np.inf if nl.bump_stop_gap is None else nl.bump_stop_gap
    d = z[0] - z[1]
    tyre = p.static_tyre_load + p.k_w * (x_r - z[1]) if nl.tyre_lift_off else np.inf
    return np.array([tyre, d - gap, d + gap, z[2] - z[3]])


EPS = (1e-9, 1e-14, 1e-14, 1e-14)
"""How far past a kink [N, m, m, m/s] the reference switches sides."""


def _mode(g):
    """Contact if W + T > 0, upper stop if d > gap, lower if d < −gap, rebound if ḋ > 0."""
    return [g[0] > 0, g[1] > 0, g[2] < 0, g[3] >= 0]


def reference(p: QuarterCarParams, s0, x_r, dt: float, k_a=0.0, c_a=0.0,
              rtol: float = 1e-12, atol: float = 1e-13):
    """States at the control instants (T + 1, 4) and the number of kinks crossed per
    switch (4,); x_r (T, m) held over each of m sub-steps, c_w = 0."""
    K, C = p.k_b + k_a, p.c_b + c_a
    T, m = x_r.shape
    h = dt / m
    y = np.asarray(s0, dtype=float)
    mode = _mode(_switches(y, p, x_r[0, 0]))
    out, flips = [y], np.zeros(4, dtype=int)
    for k in range(T):
        for j in range(m):
            xr, t, t_end = x_r[k, j], 0.0, h
            g = _switches(y, p, xr)
            mode = [g[0] > 0 if g[0] != 0 else mode[0], g[1] > 0 if g[1] != 0 else mode[1],
                    g[2] < 0 if g[2] != 0 else mode[2], g[3] > 0 if g[3] != 0 else mode[3]]
            while t < t_end:
                events = []
                for i in range(4):
                    # leave contact / land; enter / leave a stop; reverse the damper. The
                    # switch happens EPS[i] past the kink, so that a switching function that
                    # sits at 0 (ḋ of a car at rest) does not fire again and again.
                    above = mode[i] if i != 2 else not mode[i]

                    def ev(_t, z, i=i, off=EPS[i] if above else -EPS[i], xr=xr):
                        return _switches(z, p, xr)[i] + off
                    ev.terminal = True
                    ev.direction = -1.0 if above else 1.0
                    events.append(ev)
                def rhs(_t, z, mode=tuple(mode), xr=xr):
                    return _rhs(z, mode, p, K, C, xr)
                sol = solve_ivp(rhs, (t, t_end), y,
                                method="DOP853", rtol=rtol, atol=atol, events=events)
                # A failed reference says so, rather than a mismatch blamed on the model or
                # a loop that restarts from where it stopped again and again.
                assert sol.status >= 0, f"the reference failed at step {k}: {sol.message}"
                y = sol.y[:, -1]
                t = sol.t[-1]
                if sol.status == 1:
                    for i in range(4):
                        if len(sol.t_events[i]):
                            mode[i] = not mode[i]
                            flips[i] += 1
        out.append(y)
    return np.array(out), flips
