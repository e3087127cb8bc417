"""Figures (the only module that imports matplotlib)."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from ..simulation import SimulationRecord  # noqa: E402
from ..vehicle.params import PAPER, QuarterCarParams  # noqa: E402


def save_figure(fig: plt.Figure, path: str | Path, dpi: int = 120) -> Path:
    """Write a figure atomically (temp file, fsync, rename) and close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=path.suffix)
    try:
        with os.fdopen(fd, "wb") as fh:
            fig.savefig(fh, dpi=dpi, format=path.suffix.lstrip(".") or "png",
                        bbox_inches="tight")
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    finally:
        plt.close(fig)
    return path


def six_panel(records: Sequence[SimulationRecord], labels: Sequence[str], path: str | Path,
              run: int = 0, params: QuarterCarParams = PAPER, title: str = "") -> Path:
    """The seed's six-panel figure for one run of each record, overlaid.

    Panels: (1) road x_r, (2) body displacement x_b, (3) body velocity ẋ_b,
    (4) body acceleration ẍ_b, (5) damping c_b + c_a, (6) stiffness k_b + k_a.
    """
    fig, axes = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
    ax = axes.ravel()
    ref = records[0]
    ax[0].plot(ref.t, ref.x_r[run], color="0.3")
    ax[0].set_ylabel("road $x_r$ [m]")
    panels = [(1, "x_b", "body displacement $x_b$ [m]", 1.0, 0.0),
              (2, "v_b", "body velocity $\\dot x_b$ [m/s]", 1.0, 0.0),
              (3, "a_b", "body acceleration $\\ddot x_b$ [m/s²]", 1.0, 0.0),
              (4, "c_a", "damping $c_b + c_a$ [N·s/m]", 1.0, params.c_b),
              (5, "k_a", "stiffness $k_b + k_a$ [N/m]", 1.0, params.k_b)]
    for rec, label in zip(records, labels):
        for i, key, _, scale, offset in panels:
            ax[i].plot(rec.t, scale * getattr(rec, key)[run] + offset, label=label, lw=1.0)
    for i, _, ylabel, _, _ in panels:
        ax[i].set_ylabel(ylabel)
    for a in ax:
        a.grid(alpha=0.3)
    ax[1].legend(loc="best")
    ax[4].set_xlabel("time [s]")
    ax[5].set_xlabel("time [s]")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, path)
