"""The car APG trainer's comfort objective on the differentiable closed loop, in torch.

The quantities the standard protocol scores (`evaluation.metrics`), per car and on the
graph: the seat's Wk-weighted RMS vertical acceleration, the We-weighted RMS pitch and roll
accelerations (true time, at the integrator's points), the RMS suspension deflection over
corners and the RMS dynamic tyre force over each wheel's static load. The weighting is
`rollout.iso2631.wk_weight`'s: the analog response (`wk_response`, `we_response`) applied
to the zero-padded FFT (`iso2631.fft_length`), so a_w here is the evaluation's a_w
(tests/test_apg_cars.py pins them).

The loss of a batch is the mean over its cars of

    w_seat·a_w,seat/P + w_rot·(a_w,pitch/P + a_w,roll/P) + w_deflection·d_rms/P
    + w_tyre·F_rms/P,

each term over the passive suspension's value on the same road (P, floored at `FLOOR` of
the batch's mean), so every road and term weighs by its relative change, as the protocol's
% changes do.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from ...rollout.differentiable import Trajectory
from ...rollout.iso2631 import fft_length, we_response, wk_response

TERMS = ("seat", "pitch", "roll", "deflection", "tyre")
"""The objective's terms, in `values` order."""


def weighted(a: torch.Tensor, fs: float, rotational: bool = False) -> torch.Tensor:
    """`iso2631.wk_weight` (We with `rotational`) of signals a (n, N) sampled at fs [Hz],
    on tensors: the same padding and the same analog response."""
    n = a.shape[-1]
    n_fft = fft_length(n, fs)
    response = (we_response if rotational else wk_response)(np.fft.rfftfreq(n_fft, 1.0 / fs))
    spectrum = torch.fft.rfft(a, n=n_fft) * torch.as_tensor(response)
    return torch.fft.irfft(spectrum, n=n_fft)[..., :n]


def _rms(x: torch.Tensor) -> torch.Tensor:
    """RMS over every axis but the first (cars); eps inside the root keeps ∂ finite at 0."""
    return torch.sqrt((x.reshape(x.shape[0], -1) ** 2).mean(1) + 1e-30)


def values(tr: Trajectory, dt: float, static_load: np.ndarray) -> torch.Tensor:
    """(n, 5): per car the `TERMS` (a_w seat [m/s²], a_w pitch and roll [rad/s²], RMS
    deflection [m], RMS tyre load ratio [-]); pitch and roll 0 where the body has none."""
    n, T, q = tr.a_b_dense.shape
    fs = q / dt
    seat = _rms(weighted(tr.a_seat_dense.reshape(n, T * q), fs))
    rot = [_rms(weighted(tr.body_dense[..., j].reshape(n, T * q), fs, rotational=True))
           if j < tr.body_dense.shape[-1] else torch.zeros(n, dtype=torch.float64)
           for j in (1, 2)]
    load = torch.as_tensor(np.broadcast_to(static_load, (tr.tyre_force.shape[-1],)).copy())
    return torch.stack([seat, *rot, _rms(tr.deflection), _rms(tr.tyre_force / load)], 1)


@dataclass(frozen=True)
class Weights:
    """The objective's weights [-] (each term relative to passive on the same road)."""

    seat: float = 1.0
    rotation: float = 0.5
    deflection: float = 0.5
    tyre: float = 0.25

    def vector(self) -> torch.Tensor:
        return torch.tensor([self.seat, self.rotation, self.rotation, self.deflection,
                             self.tyre], dtype=torch.float64)


FLOOR = 0.1
"""Each car's passive value in a ratio is at least this fraction of the batch's mean
passive value of the term: a road that gives the passive car (almost) none of a term (the
full car's roll on a hump, level across the car) does not blow that term's ratio up."""


def ratios(got: torch.Tensor, passive: torch.Tensor) -> torch.Tensor:
    """(n, 5): each car's terms over passive's, passive's value floored at `FLOOR` × the
    batch mean (0 where the batch's passive runs do not have the term)."""
    p = passive.detach()
    p = torch.maximum(p, FLOOR * p.mean(0, keepdim=True))
    return torch.where(p > 0, got / torch.where(p > 0, p, 1.0), torch.zeros_like(got))


def loss(got: torch.Tensor, passive: torch.Tensor, weights: Weights) -> torch.Tensor:
    """Mean over cars of the weighted `ratios` to passive."""
    return (ratios(got, passive) * weights.vector()).sum(1).mean()
