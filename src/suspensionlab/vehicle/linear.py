"""The seed's linear state-space model (Section II) and its frequency response.

x = [x_b, ẋ_b, x_w, ẋ_w] (the seed's order, not the step's), U = [x_r, f_a],
y = [x_b − x_w, ẍ_b]. f_a is an ideal force between body and wheel, positive
pushing the body up; the passive spring and damper are in A.

The seed prints B with −k_w/m_w in the wheel row; the tyre force k_w(x_r − x_w)
pushes the wheel *up* when the road rises, so the physical entry is +k_w/m_w
(and the actuator's reaction on the wheel is −1/m_w, as the seed has). We use
the physical sign.
"""

from __future__ import annotations

import numpy as np

from .params import QuarterCarParams


def state_space(params: QuarterCarParams) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return (A, B, C, D) of the passive quarter car with an ideal actuator force.

    Returns
    -------
    A : (4, 4), B : (4, 2), C : (2, 4), D : (2, 2)
        For x = [x_b, ẋ_b, x_w, ẋ_w], U = [x_r, f_a], y = [x_b − x_w, ẍ_b].
    """
    m_b, m_w, k_b, c_b, k_w, c_w = (params.m_b, params.m_w, params.k_b, params.c_b,
                                    params.k_w, params.c_w)
    A = np.array([
        [0.0, 1.0, 0.0, 0.0],
        [-k_b / m_b, -c_b / m_b, k_b / m_b, c_b / m_b],
        [0.0, 0.0, 0.0, 1.0],
        [k_b / m_w, c_b / m_w, -(k_b + k_w) / m_w, -(c_b + c_w) / m_w],
    ])
    B = np.array([
        [0.0, 0.0],
        [0.0, 1.0 / m_b],
        [0.0, 0.0],
        [k_w / m_w, -1.0 / m_w],
    ])
    C = np.array([
        [1.0, 0.0, -1.0, 0.0],
        [-k_b / m_b, -c_b / m_b, k_b / m_b, c_b / m_b],
    ])
    D = np.array([
        [0.0, 0.0],
        [0.0, 1.0 / m_b],
    ])
    return A, B, C, D


def frequency_response(params: QuarterCarParams, f: np.ndarray) -> np.ndarray:
    """Complex response C(jωI − A)⁻¹B + D at frequencies f [Hz]; shape (len(f), 2, 2)."""
    A, B, C, D = state_space(params)
    f = np.atleast_1d(np.asarray(f, dtype=np.float64))
    eye = np.eye(4)
    return np.stack([C @ np.linalg.solve(2j * np.pi * fk * eye - A, B) + D for fk in f])


def natural_frequencies(params: QuarterCarParams) -> np.ndarray:
    """Damped natural frequencies [Hz] of the passive model's modes, ascending (body, wheel hop)."""
    A, _, _, _ = state_space(params)
    lam = np.linalg.eigvals(A)
    return np.sort(np.unique(np.round(np.abs(lam.imag) / (2 * np.pi), 12)[lam.imag > 0]))
