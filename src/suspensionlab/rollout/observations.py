"""Observation sets: what a controller sees, for any vehicle, in one place.

Every set is a pure function of `Signals`, what the car's sensors read at
control instant t (`VehicleModel.sensors`, one column per corner c = 1..C; the
quarter car has C = 1). Names and layout (blocks in this order, each C wide
unless noted):

======================  =========  ==============================================
name                    dim        blocks
======================  =========  ==============================================
``paper`` (the seed's)  6C         ẋ_b(t), ẋ_w(t), ẋ_r(t), ẋ_b(t−dt), ẋ_w(t−dt),
                                   ẋ_r(t−dt)
``state``               S + 2C     the model's state (S), x_r, ẋ_r
``extended``            8C         ``paper`` + deflection x_b − x_w, ẍ_b(t)
``preview:N``           6C + N·C   ``paper`` + x_r(t + j·dt) − x_r(t), j = 1..N,
                                   corner-major
``state-preview:N``     S + 2C     ``state`` + the preview block of ``preview:N``
                        + N·C      (for the preview LQR and MPC, which need both)
======================  =========  ==============================================

The preview block holds p_j = x̂_r(ahead_j) − x_r(t), j = 1..N: by default the
error-free road j·dt later (as in the table), otherwise where and how the preview sensor
(`actuation.preview.PreviewModel`: at times or distances ahead, with noise, bias and a
range) reads it; the closed loop measures it (`rollout.Rollout`), this module lays it out.

ẋ_b and ẍ_b are the body's velocity and acceleration at each corner, ẋ_w the
wheel's. ẋ_r(t) = (x_r(t) − x_r(t−dt))/dt, as the seed. At t = 0 the previous
values equal the current ones and ẋ_r(0) = 0 (the authors' training loop
instead read x_r(−dt) as the road's last sample, a Python negative index; we
do not copy it). ẍ_b(t) is what an accelerometer reads at t: the state of t
with the setting in force just before t (the previous step's).

`layout` gives each block's columns by name; the quarter car's column
indices (`PAPER_V_B` …) follow from it, for the classic laws.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..common.validation import InputError

PER_CORNER_SETS = ("paper", "extended")
"""Observation sets made of per-corner blocks (one column per corner in each block): a
quarter-car law or policy can read its corner's columns (`controllers.per_corner`)."""

BASE_SETS = ("paper", "state", "extended")
PREVIEW_SETS = ("preview", "state-preview")
"""Sets with a look-ahead, named KIND:N."""
PAPER_BLOCKS = ("v_b", "v_w", "v_r", "prev_v_b", "prev_v_w", "prev_v_r")
"""The seed's six blocks, in order."""


@dataclass(frozen=True)
class Signals:
    """What can be measured at one control instant, for a batch of n cars with C corners."""

    state: np.ndarray
    """The model's state at t, shape (n, S)."""
    v_b: np.ndarray
    """Body velocity at each corner [m/s], shape (n, C)."""
    v_w: np.ndarray
    """Wheel velocity [m/s], shape (n, C)."""
    deflection: np.ndarray
    """Suspension deflection x_b − x_w [m], shape (n, C)."""
    a_b: np.ndarray
    """Body acceleration at each corner [m/s²] (accelerometer), shape (n, C)."""
    x_r: np.ndarray
    """Road height under each wheel [m], shape (n, C)."""
    v_r: np.ndarray
    """Road velocity (x_r(t) − x_r(t−dt))/dt [m/s], shape (n, C)."""
    prev_v_b: np.ndarray
    """v_b at t − dt (equal to v_b at t = 0)."""
    prev_v_w: np.ndarray
    """v_w at t − dt."""
    prev_v_r: np.ndarray
    """v_r at t − dt."""
    preview: np.ndarray | None = None
    """The preview sensor's p_j, by default x_r(t + j·dt) − x_r(t), j = 1..N [m], shape
    (n, C, N), for ``preview:N`` and ``state-preview:N``."""


def parse(name: str) -> tuple[str, int]:
    """Split an observation-set name into (kind, preview length); InputError if unknown."""
    if name in BASE_SETS:
        return name, 0
    for kind in PREVIEW_SETS:
        if isinstance(name, str) and name.startswith(kind + ":"):
            try:
                n = int(name.split(":", 1)[1])
            except ValueError:
                n = -1
            if n >= 1:
                return kind, n
    raise InputError(f"observation = {name!r}: must be one of {', '.join(BASE_SETS)} "
                     "or preview:N, state-preview:N with N >= 1")


def layout(name: str, n_states: int = 4, n_corners: int = 1) -> dict[str, slice]:
    """Columns of each block of the named set: block name → slice."""
    kind, n_ahead = parse(name)
    C = n_corners
    if kind in ("state", "state-preview"):
        blocks = [("state", n_states), ("x_r", C), ("v_r", C)]
        if kind == "state-preview":
            blocks += [("preview", C * n_ahead)]
    else:
        blocks = [(b, C) for b in PAPER_BLOCKS]
        if kind == "extended":
            blocks += [("deflection", C), ("a_b", C)]
        elif kind == "preview":
            blocks += [("preview", C * n_ahead)]
    out, start = {}, 0
    for block, width in blocks:
        out[block] = slice(start, start + width)
        start += width
    return out


def dimension(name: str, n_states: int = 4, n_corners: int = 1) -> int:
    """Length of one observation vector of the named set."""
    return max(s.stop for s in layout(name, n_states, n_corners).values())


def preview_length(name: str) -> int:
    """Number of road samples ahead the named set needs (0 for all but the KIND:N sets)."""
    return parse(name)[1]


def build(name: str, s: Signals) -> np.ndarray:
    """The named observation, float64, shape (n, dimension(name, S, C)).

    The signals may be numpy arrays (`rollout.Rollout`) or torch tensors (its differentiable
    twin, `rollout.differentiable`, on the autograd graph): one layout for both.
    """
    kind, n_ahead = parse(name)
    if kind == "state":
        return _columns([s.state, s.x_r, s.v_r])
    if kind == "state-preview":
        parts = [s.state, s.x_r, s.v_r]
    else:
        parts = [s.v_b, s.v_w, s.v_r, s.prev_v_b, s.prev_v_w, s.prev_v_r]
    if kind == "extended":
        parts += [s.deflection, s.a_b]
    elif kind in PREVIEW_SETS:
        if s.preview is None or s.preview.shape[-1] < n_ahead:
            raise ValueError(f"observation {name!r} needs {n_ahead} preview samples")
        parts.append(s.preview[..., :n_ahead].reshape(s.preview.shape[0], -1))
    return _columns(parts)


def _columns(parts: list[np.ndarray]) -> np.ndarray:
    """Blocks (n, w_i) side by side, (n, Σ w_i): written column-wise into one array (faster
    than concatenate for the narrow blocks of a quarter car); torch tensors alike (autograd
    follows the column writes)."""
    n, width = parts[0].shape[0], sum(p.shape[1] for p in parts)
    out = np.empty((n, width)) if isinstance(parts[0], np.ndarray) else parts[0].new_empty(
        (n, width))
    j = 0
    for p in parts:
        out[:, j:j + p.shape[1]] = p
        j += p.shape[1]
    return out


_PAPER = layout("paper")
_EXTENDED = layout("extended")
_STATE = layout("state")
PAPER_V_B, PAPER_V_W = _PAPER["v_b"].start, _PAPER["v_w"].start
"""Quarter-car columns of ẋ_b, ẋ_w in the ``paper`` (and ``extended``, ``preview``) set."""
EXTENDED_DEFLECTION, EXTENDED_A_B = _EXTENDED["deflection"].start, _EXTENDED["a_b"].start
"""Quarter-car columns of x_b − x_w and ẍ_b in the ``extended`` set."""
STATE_X_B, STATE_X_W, STATE_V_B, STATE_V_W = range(_STATE["state"].start, _STATE["state"].stop)
STATE_X_R = _STATE["x_r"].start
"""Quarter-car columns of the ``state`` set."""
