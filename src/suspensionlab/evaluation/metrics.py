"""Metrics of a simulation record: the seed's (Table II) and the field's comfort and safety ones.

Every metric pools all K×T samples of a record (K runs of T control instants)
unless its definition says otherwise.

Accelerations are measured in true time: every ẍ_b metric (mean, Q3 and top 25 %
of |ẍ_b|, RMS, Wk-weighted a_w, VDV) is computed from `SimulationRecord.a_b_dense`,
ẍ_b on the integrator's grid (q equally spaced instants per control step, each
standing for dt/q), so a mean is a time average and a percentile one over time.
The seed samples ẍ_b at the instant a new setting switches in
(`SimulationRecord.a_b`, the state of t_k with step k's setting); for a controller
that switches every step that sample is biased. It is kept, for the like-for-like
comparison with the seed's Table II only, as the ``sampled_*`` metrics ("seed-sampled").

The seed's Table II reports the % change against passive on the same roads
(negative = reduction) of

- "overall": the mean of |ẋ_b| and of |ẍ_b|;
- "Q3": the 75th percentile of |ẋ_b| and |ẍ_b| (what the authors' code computes,
  `numpy.percentile(..., 75)`, linear interpolation).

The paper's text calls Q3 "the top 25 %"; the mean of the largest 25 % of
samples (the largest ceil(N/4) of N) is reported beside it as ``top25_*``.

Settling time after a hump: from the hump's end t_e until |x_b| stays below
2 % of the hump's height for the rest of the window that ends where the next
hump starts (or at the end of the record): the first control instant t_s >=
t_e from which every sample of the window is below, t_s − t_e. A run that is
still above at the window's last sample has not settled (NaN).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..common.numbers import percent_change, seed_statistics
from ..rollout.iso2631 import PITCH_FACTOR, ROLL_FACTOR
from ..rollout.simulate import SimulationRecord
from ..vehicle.model import VehicleModel
from ..vehicle.params import PAPER, QuarterCarParams
from .comfort import vdv, weighted_acceleration

SETTLING_FRACTION = 0.02
"""Settling band: |x_b| below this fraction of the hump's height [-]."""

PAPER_METRICS = ("mean_abs_v_b", "q3_abs_v_b", "top25_abs_v_b",
                 "mean_abs_a_b", "q3_abs_a_b", "top25_abs_a_b")
"""The seed's metrics (absolute values; Table II reports their % change vs passive),
accelerations in true time."""
SAMPLED_METRICS = ("sampled_mean_abs_a_b", "sampled_q3_abs_a_b", "sampled_top25_abs_a_b")
"""The seed's sampled acceleration metrics ("seed-sampled": ẍ_b at each control instant
with that step's setting), kept for the like-for-like Table II comparison."""

METRICS: dict[str, tuple[str, str]] = {
    "mean_abs_v_b": ("m/s", "mean |ẋ_b| over all K×T samples (seed: 'overall')"),
    "q3_abs_v_b": ("m/s", "75th percentile of |ẋ_b| (seed: 'Q3', as the authors' code)"),
    "top25_abs_v_b": ("m/s", "mean of the largest 25 % of |ẋ_b| samples (the paper's text)"),
    "mean_abs_a_b": ("m/s²", "time average of |ẍ_b| over all K runs, in true time (the "
                             "integrator's grid; seed: 'overall')"),
    "q3_abs_a_b": ("m/s²", "75th percentile of |ẍ_b| over time, in true time (seed: 'Q3')"),
    "top25_abs_a_b": ("m/s²", "mean of |ẍ_b| over the 25 % of the time it is largest, in "
                              "true time"),
    "sampled_mean_abs_a_b": ("m/s²", "seed-sampled: mean |ẍ_b| over the K×T control instants, "
                                     "each at the instant step k's setting switches in (the "
                                     "seed's Table II definition)"),
    "sampled_q3_abs_a_b": ("m/s²", "seed-sampled: 75th percentile of those |ẍ_b| samples"),
    "sampled_top25_abs_a_b": ("m/s²", "seed-sampled: mean of the largest 25 % of those "
                                      "|ẍ_b| samples"),
    "rms_a_b": ("m/s²", "RMS body acceleration ẍ_b, in true time"),
    "wk_rms_a_b": ("m/s²", "ISO 2631-1 Wk-weighted RMS body acceleration a_w, in true time"),
    "vdv": ("m/s^1.75", "vibration dose value (∫ a_w⁴ dt)^(1/4) of each run in true time, "
                        "mean over runs"),
    "rms_deflection": ("m", "RMS suspension deflection x_b − x_w"),
    "max_abs_deflection": ("m", "largest |x_b − x_w|"),
    "rms_tyre_load_ratio": ("-", "RMS dynamic tyre force over the static load (m_b + m_w)·g "
                                 "(each wheel's own, pooled over wheels for a car)"),
    "tyre_liftoff_samples": ("-", "samples with the wheel off the road: dynamic tyre force "
                                  "<= −static load (the linear tyre keeps pulling, so this "
                                  "flags it; the unilateral tyre holds it at −static in the air)"),
    "tyre_liftoff_fraction": ("-", "fraction of the time the wheel is off the road: "
                                   "tyre_liftoff_samples over all samples (control instants)"),
    "bump_stop_contacts": ("-", "bump-stop contacts: times |x_b − x_w| goes beyond the model's "
                                "bump_stop_gap (rising edges at the control instants, summed "
                                "over runs and wheels); 0 without bump stops"),
    "mean_actuator_power": ("W", "mean |F_a·(ẋ_b − ẋ_w)| of the controlled spring and damper"),
    "wk_rms_a_seat": ("m/s²", "Wk-weighted RMS vertical acceleration at the seat (heave and the "
                              "pitch and roll lever arms to the seat; the body for a quarter car)"),
    "we_rms_a_pitch": ("rad/s²", "We-weighted RMS pitch acceleration (ISO 2631-1 rotational "
                                 "weighting; 0 for a quarter car)"),
    "we_rms_a_roll": ("rad/s²", "We-weighted RMS roll acceleration (0 unless a full car)"),
    "vibration_total_value": ("m/s²", "point vibration total value at the seat, ISO 2631-1 "
                                      "(comfort, seated): sqrt(a_wz² + (0.63·a_w,roll)² + "
                                      "(0.4·a_w,pitch)²), axis factors 0.63 and 0.4 m/rad"),
}
"""Every scalar metric of `metrics`: name → (unit, definition)."""

METRIC_NAMES: dict[str, str] = {
    "mean_abs_v_b": "mean |ẋ_b|",
    "q3_abs_v_b": "Q3 |ẋ_b| (75th pct)",
    "top25_abs_v_b": "mean of top 25 % |ẋ_b|",
    "mean_abs_a_b": "mean |ẍ_b| (true time)",
    "q3_abs_a_b": "Q3 |ẍ_b| (true time)",
    "top25_abs_a_b": "top 25 % |ẍ_b| (true time)",
    "sampled_mean_abs_a_b": "mean |ẍ_b| (seed-sampled)",
    "sampled_q3_abs_a_b": "Q3 |ẍ_b| (seed-sampled)",
    "sampled_top25_abs_a_b": "top 25 % |ẍ_b| (seed-sampled)",
    "rms_a_b": "RMS ẍ_b",
    "wk_rms_a_b": "Wk-weighted RMS a_w",
    "vdv": "VDV (Wk)",
    "rms_deflection": "RMS deflection",
    "max_abs_deflection": "max |deflection|",
    "rms_tyre_load_ratio": "RMS dyn. tyre load / static",
    "tyre_liftoff_samples": "tyre lift-off samples",
    "tyre_liftoff_fraction": "tyre lift-off time fraction",
    "bump_stop_contacts": "bump-stop contacts",
    "mean_actuator_power": "mean actuator power",
    "wk_rms_a_seat": "seat a_w (Wk RMS)",
    "we_rms_a_pitch": "We RMS pitch accel.",
    "we_rms_a_roll": "We RMS roll accel.",
    "vibration_total_value": "vibration total value",
}
"""The human-readable name of each metric of `METRICS` (and `CORNER_METRICS`, whose names
are pooled metrics' too), at most 30 characters: the console's and the report's row
labels. Units and definitions are `METRICS`'."""

SETTLING_DEFINITION = ("settling time after each hump: from the hump's end until |x_b| stays "
                       f"below {SETTLING_FRACTION:.0%} of the hump height until the next hump "
                       "starts (or the record ends); null if it never does")


def top_fraction_mean(x: np.ndarray, fraction: float = 0.25) -> float:
    """Mean of the largest ceil(fraction·N) of the N values of x."""
    v = np.asarray(x, dtype=np.float64).ravel()
    n_top = max(1, math.ceil(fraction * v.size - 1e-9))
    return float(np.mean(np.partition(v, v.size - n_top)[v.size - n_top:]))


def settling_times(record: SimulationRecord, humps: Sequence[tuple[float, float, float]],
                   fraction: float = SETTLING_FRACTION) -> np.ndarray:
    """Settling time [s] of each run after each hump, shape (K, len(humps)); NaN if unsettled.

    Parameters
    ----------
    record : SimulationRecord
    humps : sequence of (start [s], end [s], height [m])
        In time order.
    fraction : float
        Band half-width as a fraction of the hump height.
    """
    t = record.t
    out = np.full((record.x_b.shape[0], len(humps)), np.nan)
    for j, (_, end, height) in enumerate(humps):
        stop = humps[j + 1][0] if j + 1 < len(humps) else math.inf
        idx = np.flatnonzero((t >= end - 1e-9) & (t < stop - 1e-9))
        if idx.size == 0:
            continue
        above = np.abs(record.x_b[:, idx]) >= fraction * abs(height)
        # Index (into idx) of the first sample after the last one above the band.
        last_above = np.where(above.any(axis=1),
                              idx.size - 1 - np.argmax(above[:, ::-1], axis=1), -1)
        settled = last_above < idx.size - 1
        first_ok = np.clip(last_above + 1, 0, idx.size - 1)
        out[:, j] = np.where(settled, np.round(t[idx[first_ok]] - end, 9), np.nan)
    return out


def dense_acceleration(record: SimulationRecord) -> tuple[np.ndarray, float]:
    """ẍ_b in true time as (K, T·q) [m/s²] and its sample interval dt/q [s].

    Raises
    ------
    ValueError
        If the record has no ``a_b_dense`` (simulated with ``dense=False``).
    """
    if "a_b_dense" not in record.signals:
        raise ValueError("the record has no a_b_dense (true-time ẍ_b): simulate it with "
                         "dense=True (the default) to compute acceleration metrics")
    a = record.a_b_dense                                  # (K, T, q), heave
    return a.reshape(a.shape[0], -1), record.dt / a.shape[2]


def _paper_values(record: SimulationRecord) -> dict[str, float]:
    abs_v = np.abs(record.v_b)
    abs_a = np.abs(dense_acceleration(record)[0])
    (mean_v, q3_v), (mean_a, q3_a) = seed_statistics(abs_v), seed_statistics(abs_a)
    return {
        "mean_abs_v_b": mean_v,
        "q3_abs_v_b": q3_v,
        "top25_abs_v_b": top_fraction_mean(abs_v),
        "mean_abs_a_b": mean_a,
        "q3_abs_a_b": q3_a,
        "top25_abs_a_b": top_fraction_mean(abs_a),
    }


def _sampled_values(record: SimulationRecord) -> dict[str, float]:
    abs_a = np.abs(record.a_b)
    mean_a, q3_a = seed_statistics(abs_a)
    return {"sampled_mean_abs_a_b": mean_a,
            "sampled_q3_abs_a_b": q3_a,
            "sampled_top25_abs_a_b": top_fraction_mean(abs_a)}


def metrics(record: SimulationRecord, vehicle: VehicleModel | QuarterCarParams = PAPER
            ) -> dict[str, float]:
    """Every metric of `METRICS` for one record (absolute values, pooled over K×T, and over
    corners for per-corner signals).

    `vehicle` supplies the static tyre load: a `VehicleModel` or its parameters.
    """
    static = vehicle.static_tyre_load          # a float, or one per corner for a car
    a, h = dense_acceleration(record)
    a_w = weighted_acceleration(a, h)
    return {
        **_paper_values(record),
        **_sampled_values(record),
        "rms_a_b": float(np.sqrt(np.mean(a**2))),
        "wk_rms_a_b": float(np.sqrt(np.mean(a_w**2))),
        "vdv": float(np.mean(vdv(a_w, h))),
        "rms_deflection": float(np.sqrt(np.mean(record.deflection**2))),
        "max_abs_deflection": float(np.abs(record.deflection).max()),
        "rms_tyre_load_ratio": float(np.sqrt(np.mean((record.tyre_force / static) ** 2))),
        **_contact_values(record, vehicle),
        "mean_actuator_power": float(np.mean(np.abs(record.actuator_power))),
        **_seat_values(record, a, a_w, h),
    }


def lifted_off(tyre_force: np.ndarray, static: float | np.ndarray) -> np.ndarray:
    """Where the wheel is off the road: dynamic tyre force <= −static load (the one
    definition of lift-off, for the pooled and the per-corner metrics)."""
    return tyre_force <= -np.asarray(static)


def bump_stop_contacts(deflection: np.ndarray, gap: float | None) -> int:
    """Times |deflection| goes beyond `gap` [m], rising edges along time (axis 1; an
    excursion under way at the first sample counts), summed over runs and corners."""
    if gap is None:
        return 0
    on = np.abs(deflection) > gap
    return int(np.count_nonzero(on[:, :1]) + np.count_nonzero(on[:, 1:] & ~on[:, :-1]))


def _contact_values(record: SimulationRecord, vehicle) -> dict[str, float]:
    lifted = lifted_off(record.tyre_force, vehicle.static_tyre_load)
    nl = getattr(getattr(vehicle, "params", vehicle), "nonlinear", None)
    gap = None if nl is None else nl.bump_stop_gap
    return {"tyre_liftoff_samples": float(np.count_nonzero(lifted)),
            "tyre_liftoff_fraction": float(np.mean(lifted)),
            "bump_stop_contacts": float(bump_stop_contacts(record.deflection, gap))}




def _dense_or_zero(record: SimulationRecord, name: str, like: np.ndarray) -> np.ndarray:
    """A true-time signal (K, T·q) of the record, or zeros where the vehicle has none."""
    dense = record.signals.get(f"{name}_dense")
    return np.zeros_like(like) if dense is None else dense.reshape(dense.shape[0], -1)


def _seat_values(record: SimulationRecord, a_heave: np.ndarray, a_heave_w: np.ndarray,
                 h: float) -> dict[str, float]:
    """The seat's comfort: Wk vertical, We pitch and roll, the point vibration total value.
    Without a seat signal the seat is the body (`a_heave`, Wk-weighted `a_heave_w`)."""
    seat = record.signals.get("a_seat_dense")
    rms = {}
    for key, a, rot in (("z", None if seat is None else seat.reshape(seat.shape[0], -1), False),
                        ("pitch", _dense_or_zero(record, "a_pitch", a_heave), True),
                        ("roll", _dense_or_zero(record, "a_roll", a_heave), True)):
        if a is None:
            w = a_heave_w
        else:
            w = weighted_acceleration(a, h, rotational=rot) if np.any(a) else a
        rms[key] = float(np.sqrt(np.mean(w**2)))
    return {"wk_rms_a_seat": rms["z"], "we_rms_a_pitch": rms["pitch"],
            "we_rms_a_roll": rms["roll"],
            "vibration_total_value": float(np.sqrt(rms["z"] ** 2 + (ROLL_FACTOR * rms["roll"]) ** 2
                                                   + (PITCH_FACTOR * rms["pitch"]) ** 2))}


def changes(values: dict[str, float], passive: dict[str, float]) -> dict[str, float]:
    """% change of each metric against the passive values of the same roads."""
    return {k: percent_change(values[k], passive[k]) for k in values}


def paper_metrics(record: SimulationRecord, passive_record: SimulationRecord
                  ) -> dict[str, float]:
    """The seed's Table II entries: % change vs passive of each of `PAPER_METRICS` (true
    time) and of `SAMPLED_METRICS` (seed-sampled).

    The two records must come from the same roads (same shape).
    """
    if record.v_b.shape != passive_record.v_b.shape:
        raise ValueError(f"record shape {record.v_b.shape} and passive record shape "
                         f"{passive_record.v_b.shape}: must be equal (same roads)")
    ours = {**_paper_values(record), **_sampled_values(record)}
    ref = {**_paper_values(passive_record), **_sampled_values(passive_record)}
    return {k: percent_change(ours[k], ref[k]) for k in PAPER_METRICS + SAMPLED_METRICS}


CORNER_METRICS: dict[str, tuple[str, str]] = {
    "rms_deflection": ("m", "RMS suspension deflection at the corner"),
    "max_abs_deflection": ("m", "largest |deflection| at the corner"),
    "rms_tyre_load_ratio": ("-", "RMS dynamic tyre force over the wheel's static load"),
    "tyre_liftoff_samples": ("-", "samples with the wheel's dynamic tyre force <= −its static "
                                  "load (off the road)"),
    "tyre_liftoff_fraction": ("-", "fraction of the time the wheel is off the road: its "
                                   "tyre_liftoff_samples over all samples"),
    "bump_stop_contacts": ("-", "bump-stop contacts at the corner: times |deflection| goes "
                                "beyond the model's bump_stop_gap (rising edges; 0 without "
                                "bump stops)"),
}
"""The per-corner safety metrics of a half or full car: name → (unit, definition)."""


def corner_metrics(record: SimulationRecord, vehicle) -> dict[str, dict[str, float]]:
    """`CORNER_METRICS` of each corner of a car, {corner name: {metric: value}}; {} for a
    vehicle with one corner (the pooled metrics are its own)."""
    names = getattr(vehicle, "corner_names", ())
    if getattr(vehicle, "n_corners", 1) < 2 or not names:
        return {}
    static = np.broadcast_to(np.asarray(vehicle.static_tyre_load, dtype=np.float64),
                             (len(names),))
    nl = getattr(getattr(vehicle, "params", None), "nonlinear", None)
    gap = None if nl is None else nl.bump_stop_gap
    out = {}
    for c, name in enumerate(names):
        d = record.deflection[..., c]
        f = record.tyre_force[..., c]
        lifted = lifted_off(f, static[c])
        out[name] = {"rms_deflection": float(np.sqrt(np.mean(d**2))),
                     "max_abs_deflection": float(np.abs(d).max()),
                     "rms_tyre_load_ratio": float(np.sqrt(np.mean(f**2)) / static[c]),
                     "tyre_liftoff_samples": float(np.count_nonzero(lifted)),
                     "tyre_liftoff_fraction": float(np.mean(lifted)),
                     "bump_stop_contacts": float(bump_stop_contacts(d, gap))}
    return out
