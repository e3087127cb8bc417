"""Every vehicle's linear model, read off its one derivative; the frequency response.

Each model writes its equations of motion once (`quarter_car.derivative`,
`car.make_equations`). With the setting held they are affine: in the state s, the road's
force on each wheel f_r = k_t·x_r + c_t·ẋ_r and an ideal force u between body and wheel at
each corner (positive pushes the body up), and the system matrix is affine in each corner's
total stiffness K_c = k_s,c + k_a,c and damping C_c = c_s,c + c_a,c:

    ṡ = A(K, C)·s + B_road·f_r + B_force·u,   A(K, C) = A0 + Σ_c K_c·AK[c] + C_c·AC[c].

`read_linear` is the one reader: it takes the Jacobians by evaluating the derivative at
unit vectors (the difference of two evaluations is exact for an affine map, no step to
choose) and checks at a random point that the map really is affine. `linear_plant` applies
it to a vehicle (its `linear_equations`) in the step's state order; the controllers that
design on a linear model (LQR, preview LQR, MPC, the per-corner car LQR), the road-aware
optimum, `frequency_response` and each model's `linear_model` all take it from there.

The seed's Section II model (`state_space`) is the quarter car's in the seed's state order
[x_b, ẋ_b, x_w, ẋ_w]. The seed prints B with −k_w/m_w in the wheel row; the tyre force
k_w(x_r − x_w) pushes the wheel *up* when the road rises, so the physical entry is
+k_w/m_w (and the actuator's reaction on the wheel is −1/m_w, as the seed has): read off
the derivative, the sign is the physical one.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..common.validation import InputError
from . import car, quarter_car
from .params import QuarterCarParams

Derivative = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray]
"""f(s, K, C, f_r, u) → ṡ: state (S,); per corner (C,) total stiffness [N/m], total damping
[N·s/m], road force on the wheel [N] and ideal force on the body [N]."""

SEED_ORDER = (0, 2, 1, 3)
"""The seed's state [x_b, ẋ_b, x_w, ẋ_w] as indices into the step's [x_b, x_w, ẋ_b, ẋ_w]."""


@dataclass(frozen=True, eq=False)
class LinearPlant:
    """ṡ = A(K, C)·s + B_road·f_r + B_force·u of one vehicle, in the step's state order."""

    state_names: tuple[str, ...]
    """The state's components, in order."""
    A: np.ndarray
    """(S, S): the system matrix at the passive setting (K = k_s, C = c_s) [1/s, 1/s²]."""
    A0: np.ndarray
    """(S, S): the system matrix at K = C = 0."""
    AK: np.ndarray
    """(C, S, S): ∂A/∂K_c per corner [1/kg, 1/(kg·m²)]."""
    AC: np.ndarray
    """(C, S, S): ∂A/∂C_c per corner."""
    B_road: np.ndarray
    """(S, C): response to the road's force on each wheel [per N]."""
    B_force: np.ndarray
    """(S, C): response to an ideal force at each corner, on the body and −1× on its wheel
    [per N]."""
    deflection: np.ndarray
    """(C, S): the suspension deflection d_c = (body point − wheel) of each corner as a row
    over s, read as what the stiffness acts on (AK[c] = −B_force[:, c]·d_c)."""
    k_s: np.ndarray
    """(C,) passive stiffness per corner [N/m]."""
    c_s: np.ndarray
    """(C,) passive damping per corner [N·s/m]."""
    k_t: np.ndarray
    """(C,) tyre stiffness per corner [N/m] (f_r = k_t·x_r + c_t·ẋ_r)."""
    c_t: np.ndarray
    """(C,) tyre damping per corner [N·s/m]."""
    heave: int
    """Index of the heave velocity in s (its row of ṡ is the heave acceleration)."""

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    @property
    def n_corners(self) -> int:
        return self.B_road.shape[1]

    @property
    def B_x_r(self) -> np.ndarray:
        """(S, C): response to the road height under each wheel [per m]."""
        return self.B_road * self.k_t

    @property
    def B_v_r(self) -> np.ndarray:
        """(S, C): response to the road velocity under each wheel (tyre damping) [per m/s]."""
        return self.B_road * self.c_t

    def A_at(self, K: np.ndarray, C: np.ndarray) -> np.ndarray:
        """A(K, C) (S, S) at total stiffness K and damping C per corner (C,)."""
        return (self.A0 + np.tensordot(np.asarray(K, dtype=np.float64), self.AK, 1)
                + np.tensordot(np.asarray(C, dtype=np.float64), self.AC, 1))

    def abcd(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C, D) of the passive vehicle: ṡ = A s + B u, y = C s + D u.

        u = [x_r (C), f (C)] (road heights [m], ideal forces [N]); y = [d (C), heave
        acceleration] [m, m/s²]. The road velocity's term (tyre damping) is `B_v_r`.
        """
        nc = self.n_corners
        B = np.hstack([self.B_x_r, self.B_force])
        C = np.vstack([self.deflection, self.A[self.heave]])
        D = np.zeros((nc + 1, 2 * nc))
        D[nc] = B[self.heave]
        return self.A.copy(), B, C, D


def read_linear(f: Derivative, n_states: int, n_corners: int, k_s, c_s, k_t, c_t,
                heave: int, state_names: tuple[str, ...], what: str) -> LinearPlant:
    """Read a `LinearPlant` off a derivative f(s, K, C, f_r, u) → ṡ (numpy floats).

    Every column is the difference of two evaluations at unit vectors: exact for an affine
    map, with no step to choose. ∂A/∂K_c and ∂A/∂C_c are read at a power of two near the
    passive value (the division is exact, and the rounding of f is relative to terms of the
    size they have in use). A random point then checks that f is that affine map (to 1e-9
    relative), that the origin is its equilibrium and that each corner's stiffness acts
    through that corner's force alone; otherwise an InputError names `what`.
    """
    S, nc = int(n_states), int(n_corners)
    k_s, c_s, k_t, c_t = (np.array(x, dtype=np.float64).reshape(nc) for x in (k_s, c_s, k_t, c_t))
    z_s, z_c, eye_c = np.zeros(S), np.zeros(nc), np.eye(nc)

    def jac(K, C):
        f0 = f(z_s, K, C, z_c, z_c)
        return np.stack([f(e, K, C, z_c, z_c) - f0 for e in np.eye(S)], axis=1)

    A = jac(k_s, c_s)
    A0 = jac(z_c, z_c)
    sk, sc = [power_of_two_near(k) for k in k_s], [power_of_two_near(c) for c in c_s]
    AK = np.stack([(jac(sk[i] * e, z_c) - A0) / sk[i] for i, e in enumerate(eye_c)])
    AC = np.stack([(jac(z_c, sc[i] * e) - A0) / sc[i] for i, e in enumerate(eye_c)])
    f00 = f(z_s, k_s, c_s, z_c, z_c)
    B_road = np.stack([f(z_s, k_s, c_s, e, z_c) - f00 for e in eye_c], axis=1)
    B_force = np.stack([f(z_s, k_s, c_s, z_c, e) - f00 for e in eye_c], axis=1)
    deflection = np.stack([-(B_force[:, c] @ AK[c]) / (B_force[:, c] @ B_force[:, c])
                           for c in range(nc)])
    arrays = (A, A0, AK, AC, B_road, B_force, deflection, k_s, c_s, k_t, c_t)
    for a in arrays:
        a.setflags(write=False)
    plant = LinearPlant(tuple(state_names), *arrays, int(heave))
    _check_affine(f, plant, sk, sc, f00, what)
    return plant


def _check_affine(f: Derivative, p: LinearPlant, sk, sc, f00: np.ndarray, what: str) -> None:
    rng = np.random.default_rng(0)
    S, nc = p.n_states, p.n_corners
    s, K, C = (rng.standard_normal(S), np.asarray(sk) * rng.uniform(0.5, 2, nc),
               np.asarray(sc) * rng.uniform(0.5, 2, nc))
    f_r, u = 1e3 * rng.standard_normal(nc), 1e3 * rng.standard_normal(nc)
    want = f(s, K, C, f_r, u)
    got = p.A_at(K, C) @ s + p.B_road @ f_r + p.B_force @ u
    ok = np.allclose(want, got, rtol=1e-9, atol=1e-9 * np.abs(want).max()) and not np.any(f00)
    ok = ok and np.allclose(p.A, p.A_at(p.k_s, p.c_s), rtol=1e-9, atol=1e-9 * np.abs(p.A).max())
    for c in range(nc):
        rank_one = -np.outer(p.B_force[:, c], p.deflection[c])
        ok = ok and np.allclose(p.AK[c], rank_one, rtol=1e-9, atol=1e-9 * np.abs(p.AK[c]).max())
    if not ok:
        raise InputError(f"the {what} has no exact linear model: its equations of motion are "
                         "not affine in the state, road force and actuator force, or a "
                         "corner's stiffness acts beyond its own force (nonlinear terms?)")


def power_of_two_near(x: float) -> float:
    """The power of two nearest x (1 for x <= 0): a scale that divides exactly."""
    return float(2.0 ** round(math.log2(x))) if x > 0 else 1.0


def linear_plant(model) -> LinearPlant:
    """The linear model of a vehicle, read off its one derivative (`read_linear`).

    Parameters
    ----------
    model : QuarterCarParams or VehicleModel
        The quarter car's parameters, or a vehicle (`QuarterCar`, `HalfCar`, `FullCar`).
        Every nonlinear term is left out (`params.nonlinear`): the model is the linear
        plant's, the operating point the static equilibrium with the passive setting.

    Returns
    -------
    LinearPlant
        In the step's state order (``model.state_names``; the quarter car's
        `quarter_car.STATE_NAMES`). Its arrays are read-only: a model with frozen
        parameters is read once per process (a full car takes ~160 evaluations).
    """
    try:
        hash(model)
    except TypeError:
        return _read(model)
    return _read_cached(model)


@functools.lru_cache(maxsize=64)
def _read_cached(model) -> LinearPlant:
    return _read(model)


def _read(model) -> LinearPlant:
    params = getattr(model, "params", model)
    if isinstance(params, QuarterCarParams):
        p = params
        return read_linear(quarter_car.linear_equations(p), 4, 1, [p.k_b], [p.c_b], [p.k_w],
                           [p.c_w], 2, quarter_car.STATE_NAMES, "quarter car")
    g = getattr(model, "geometry", None)
    if not isinstance(g, car.Geometry):
        raise InputError(f"model = {model!r}: must be QuarterCarParams or a vehicle model "
                         "(QuarterCar, HalfCar, FullCar)")
    D, C = g.n_dof, g.n_corners
    return read_linear(car.linear_equations(g), 2 * (D + C), C, g.k_s, g.c_s, g.k_t, g.c_t,
                       D + C, tuple(model.state_names), f"{model.name} car")


def state_space(params: QuarterCarParams) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C, D) of the passive quarter car in the seed's state order (Section II).

    `linear_plant`'s model (`LinearPlant.abcd`) with the state permuted to the seed's
    order (`SEED_ORDER`), the one place that order is made.

    Returns
    -------
    A : (4, 4), B : (4, 2), C : (2, 4), D : (2, 2)
        For x = [x_b, ẋ_b, x_w, ẋ_w], U = [x_r, f_a], y = [x_b − x_w, ẍ_b].
    """
    A, B, C, D = linear_plant(params).abcd()
    i = list(SEED_ORDER)
    return A[np.ix_(i, i)], B[i], C[:, i], D


def frequency_response(model, f: np.ndarray) -> np.ndarray:
    """Complex response of y = [d (C), heave acceleration] to u = [x_r (C), f (C)] at f [Hz].

    model : QuarterCarParams or a vehicle (`linear_plant`). The road columns include the
    tyre damper's term, jω·c_t·x_r. Shape (len(f), C + 1, 2·C): for the quarter car
    (len(f), 2, 2), [deflection, ẍ_b] × [x_r, f_a].
    """
    p = linear_plant(model)
    A, B, C, D = p.abcd()
    nc = p.n_corners
    f = np.atleast_1d(np.asarray(f, dtype=np.float64))
    eye = np.eye(p.n_states)
    out = []
    for fk in f:
        jw = 2j * np.pi * fk
        Bk = B.astype(complex)
        Bk[:, :nc] += jw * p.B_v_r
        Dk = D.astype(complex)
        Dk[:, :nc] += jw * np.vstack([np.zeros((nc, nc)), p.B_v_r[p.heave]])
        out.append(C @ np.linalg.solve(jw * eye - A, Bk) + Dk)
    return np.stack(out)


def natural_frequencies(model) -> np.ndarray:
    """Damped natural frequencies [Hz] of the passive model's modes, ascending (the quarter
    car: body, wheel hop); model as `linear_plant` takes it."""
    lam = np.linalg.eigvals(linear_plant(model).A)
    return np.sort(np.unique(np.round(np.abs(lam.imag) / (2 * np.pi), 12)[lam.imag > 0]))
