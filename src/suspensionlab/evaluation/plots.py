"""Figures (the only module that imports matplotlib)."""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.image  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402

from ..common.files import atomic_write_bytes  # noqa: E402
from ..common.validation import require  # noqa: E402
from ..rollout.simulate import SimulationRecord  # noqa: E402
from ..vehicle.params import PAPER, QuarterCarParams  # noqa: E402


def figure_formats() -> list[str]:
    """The file suffixes (without the dot) a figure can be saved as: matplotlib's."""
    from matplotlib.backend_bases import FigureCanvasBase

    return sorted(FigureCanvasBase.get_supported_filetypes())


def check_figure_path(path: str | Path, field: str) -> None:
    """`InputError` unless `path` ends in a figure format `save_figure` can write (none:
    PNG), so that a typo is refused before the work, not after it."""
    suffix = Path(path).suffix.lower().lstrip(".")
    formats = figure_formats()
    require(not suffix or suffix in formats, field, str(path),
            f"a figure file ending in one of .{', .'.join(formats)}")


def save_figure(fig: plt.Figure, path: str | Path, dpi: int = 120) -> Path:
    """Write a figure atomically (temp file, fsync, rename) and close it."""
    path = Path(path)
    buf = io.BytesIO()
    try:
        fig.savefig(buf, dpi=dpi, format=path.suffix.lstrip(".") or "png", bbox_inches="tight")
    finally:
        plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())


SIX_PANEL_DPI = 120
"""Resolution of the six-panel figures [dots per inch]: 11 × 8 in → 1320 × 960 pixels."""
PNG_COMPRESSION = 1
"""zlib level of the six-panel PNGs: lossless like matplotlib's default 6 (the same pixels);
on the seed's iso_E figure the file is 18 % larger and written in 46 ms instead of 84."""
_PANELS = ((1, "x_b", "body displacement $x_b$ [m]", None),
           (2, "v_b", "body velocity $\\dot x_b$ [m/s]", None),
           (3, "a_b", "body acceleration $\\ddot x_b$ [m/s²]", None),
           (4, "c_a", "damping $c_b + c_a$ [N·s/m]", "c_b"),
           (5, "k_a", "stiffness $k_b + k_a$ [N/m]", "k_b"))
"""The six-panel figure's panels after the road: (axes, signal, y label, the passive
parameter added to the signal)."""


def six_panel(records: Sequence[SimulationRecord], labels: Sequence[str], path: str | Path,
              run: int = 0, params: QuarterCarParams = PAPER, title: str = "") -> Path:
    """The seed's six-panel figure for one run of each record, overlaid.

    Panels: (1) road x_r, (2) body displacement x_b, (3) body velocity ẋ_b,
    (4) body acceleration ẍ_b, (5) damping c_b + c_a, (6) stiffness k_b + k_a.
    """
    return six_panels([(records, labels, path, title)], run=run, params=params)[0]


def six_panels(figures: Sequence[tuple[Sequence[SimulationRecord], Sequence[str], str | Path,
                                       str]],
               run: int = 0, params: QuarterCarParams = PAPER) -> list[Path]:
    """`six_panel` of each (records, labels, path, title), drawn in turn on one figure.

    Building a figure of six axes and its ticks costs about as much as drawing it, so
    figures of the same shape (as many records, a title or none) reuse one: each gets
    its lines' data, the autoscaled limits, its legend and title, and the tight layout
    from the default margins, as a new figure would (the same pixels). The layout is
    computed at the PNG's resolution (`SIX_PANEL_DPI`) and the PNG written as laid out
    (no second bounding-box pass), a PNG with `PNG_COMPRESSION`; another suffix of
    `path` (``.pdf``, ``.svg``) writes that format.
    """
    out, current, key = [], None, None
    try:
        for records, labels, path, title in figures:
            if (len(records), bool(title)) != key:
                if current is not None:
                    plt.close(current.fig)
                current, key = _SixPanel(len(records), params), (len(records), bool(title))
            current.show(records, labels, run, title)
            path = Path(path)
            out.append(atomic_write_bytes(path, current.encode(path.suffix.lstrip(".")
                                                               or "png")))
    finally:
        if current is not None:
            plt.close(current.fig)
    return out


class _SixPanel:
    """The six-panel figure of n records, redrawn with new data (`six_panels`)."""

    def __init__(self, n: int, params: QuarterCarParams) -> None:
        self.fig, axes = plt.subplots(3, 2, figsize=(11, 8), sharex=True, dpi=SIX_PANEL_DPI)
        self.ax = axes.ravel()
        self.margins = {k: getattr(self.fig.subplotpars, k)
                        for k in ("left", "right", "bottom", "top", "wspace", "hspace")}
        self.offsets = {i: 0.0 if name is None else getattr(params, name)
                        for i, _, _, name in _PANELS}
        ax = self.ax
        self.road = ax[0].plot([], [], color="0.3")[0]
        ax[0].set_ylabel("road $x_r$ [m]")
        self.lines = [{i: ax[i].plot([], [], lw=1.0)[0] for i, _, _, _ in _PANELS}
                      for _ in range(n)]
        for i, _, ylabel, _ in _PANELS:
            ax[i].set_ylabel(ylabel)
        for a in ax:
            a.grid(alpha=0.3)
        ax[4].set_xlabel("time [s]")
        ax[5].set_xlabel("time [s]")

    def show(self, records: Sequence[SimulationRecord], labels: Sequence[str], run: int,
             title: str) -> None:
        """Run `run` of each record (one label each), and the title."""
        ref = records[0]
        self.road.set_data(ref.t, ref.x_r[run])
        for rec, label, lines in zip(records, labels, self.lines, strict=True):
            for i, key, _, _ in _PANELS:
                lines[i].set_data(rec.t, getattr(rec, key)[run] + self.offsets[i])
                lines[i].set_label(label)
        for a in self.ax:
            a.relim()
            a.autoscale_view()
        self.ax[1].legend(loc="best")
        if title:
            self.fig.suptitle(title)
        self.fig.subplots_adjust(**self.margins)
        self.fig.tight_layout()

    def encode(self, fmt: str = "png") -> bytes:
        """The figure as a file of format `fmt`: a PNG drawn once by the Agg canvas and
        written at `PNG_COMPRESSION` (what ``savefig`` does, without its round of
        figure-setting changes that invalidate every artist), another format by
        ``savefig``."""
        buf = io.BytesIO()
        if fmt != "png":
            self.fig.savefig(buf, dpi=SIX_PANEL_DPI, format=fmt)
            return buf.getvalue()
        canvas = self.fig.canvas
        canvas.draw()
        matplotlib.image.imsave(buf, canvas.buffer_rgba(), format="png", origin="upper",
                                dpi=SIX_PANEL_DPI,
                                pil_kwargs={"compress_level": PNG_COMPRESSION})
        return buf.getvalue()


def wk_rms_figure(classes: Sequence[str], speeds: Sequence[float], controller: np.ndarray,
                  passive: np.ndarray, path: str | Path, label: str = "controller") -> Path:
    """Wk-weighted RMS a_w against ISO class, one line per speed: controller solid, passive dashed.

    Parameters
    ----------
    classes : sequence of str
        ISO 8608 class letters (x axis).
    speeds : sequence of float, [m/s]
    controller, passive : ndarray, shape (len(classes), len(speeds)), [m/s²]
    path : str or Path
        PNG to write.
    label : str
        Controller name for the legend.
    """
    fig, ax = plt.subplots(figsize=(7, 4.5))
    x = range(len(classes))
    for j, v in enumerate(speeds):
        color = f"C{j}"
        ax.plot(x, controller[:, j], "o-", color=color, label=f"{label}, {v:g} m/s")
        ax.plot(x, passive[:, j], "s--", color=color, alpha=0.7, label=f"passive, {v:g} m/s")
    for level, text in ((0.315, "not uncomfortable < 0.315"), (0.63, "a little < 0.63"),
                        (1.0, "fairly < 1.0"), (1.6, "uncomfortable < 1.6")):
        ax.axhline(level, color="0.6", lw=0.8, ls=":")
        ax.annotate(text, (0, level), xytext=(2, 2), textcoords="offset points",
                    ha="left", fontsize=7, color="0.4")
    ax.set_yscale("log")
    ax.set_xticks(list(x), [f"ISO {c}" for c in classes])
    ax.set_ylabel("Wk-weighted RMS $a_w$ [m/s²]")
    ax.set_title("ISO 2631-1 comfort against road class (scale: Annex C)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, ncol=2, loc="lower right")
    fig.tight_layout()
    return save_figure(fig, path)


def tradeoff_figure(comp, path: str | Path, names: Sequence[str]) -> Path:
    """Wk-RMS a_w against RMS deflection and against RMS tyre load, a point per controller.

    `comp` is a `suspensionlab.evaluation.compare.Comparison`; one row of two panels per
    scenario in `names`.
    """
    fig, axes = plt.subplots(len(names), 2, figsize=(11, 3.6 * len(names)), squeeze=False)
    markers = {"passive": "s", "classic": "o", "policy": "D", "oracle": "*"}
    for i, name in enumerate(names):
        label = next(sc.label for sc in comp.scenarios if sc.name == name)
        for j, (metric, xlabel, scale) in enumerate((
                ("rms_deflection", "RMS suspension deflection [mm]", 1000.0),
                ("rms_tyre_load_ratio", "RMS dynamic tyre load / static load [-]", 1.0))):
            ax = axes[i, j]
            for n, row in enumerate(comp.rows):
                x = row.metrics[name][metric] * scale
                y = row.metrics[name]["wk_rms_a_b"]
                ax.plot(x, y, markers.get(row.kind, "o"), color=f"C{n % 10}",
                        ms=11 if row.kind == "oracle" else 7, label=row.name)
                ax.annotate(row.name, (x, y), xytext=(4, 3), textcoords="offset points",
                            fontsize=7)
            ax.set_xlabel(xlabel)
            ax.set_ylabel("Wk-weighted RMS $a_w$ [m/s²]")
            ax.set_title(f"{label}: comfort vs {'deflection' if j == 0 else 'road holding'}",
                         fontsize=10)
            ax.grid(alpha=0.3)
    axes[0, 1].legend(fontsize=7, loc="best")
    fig.suptitle(f"Trade-offs, protocol {comp.protocol}, K = {comp.k} (lower left is better)")
    fig.tight_layout()
    return save_figure(fig, path)


def frontier_figure(doc: dict, path: str | Path,
                    scenarios: Sequence[str] = ("hump", "iso_E")) -> Path:
    """The comfort frontier (`evaluation.frontier.run`'s document): per scenario (a row
    each), the % changes vs passive of mean |ẋ_b| against true-time mean |ẍ_b|, and Wk
    a_w against RMS deflection (absolute; passive's in the title); a marker per (family,
    horizon, weight) group at its median over seeds, bars from its min to max, the
    horizon in the colour, a thin line through a family's weight sweep at one horizon."""
    fams = {"skyhook-stiffness": "s", "LQR": "o", "causal DDPG": "D", "preview LQR": "^",
            "MPC": "v", "preview DDPG": "P", "preview APG": "X", "road-aware optimum": "*"}
    horizons = sorted({g["horizon"] for g in doc["groups"] if g["horizon"] is not None})
    cmap = plt.get_cmap("viridis")

    def colour(h):
        if h is None:
            return "crimson"
        return cmap(horizons.index(h) / max(len(horizons) - 1, 1) * 0.9)

    def weight(g):
        try:
            return float(g["param"].split("=", 1)[1])
        except (IndexError, ValueError):
            return None

    sweeps: dict[tuple, list] = {}
    for g in doc["groups"]:
        if weight(g) is not None:
            sweeps.setdefault((g["family"], g["horizon"]), []).append(g)
    rows = len(scenarios)
    height = 4.6 * rows + 0.8
    fig, axes = plt.subplots(rows, 2, figsize=(12, height), squeeze=False)
    panels = (("mean_abs_a_b", "Δ mean $|\\ddot x_b|$ vs passive, true time [%]", 1.0,
               "mean_abs_v_b", "Δ mean $|\\dot x_b|$ vs passive [%]", "change_pct"),
              ("rms_deflection", "RMS deflection [mm]", 1000.0, "wk_rms_a_b",
               "Wk-weighted RMS $a_w$ [m/s²]", "value"))
    seen = set()
    for i, sc in enumerate(scenarios):
        for j, (xm, xlabel, xs, ym, ylabel, kind) in enumerate(panels):
            ax = axes[i, j]
            ref = doc["passive"][sc]
            for (_fam, h), members in sweeps.items():
                if len(members) > 1:
                    members = sorted(members, key=weight)
                    ax.plot([m["scenarios"][sc][xm][kind]["median"] * xs for m in members],
                            [m["scenarios"][sc][ym][kind]["median"] for m in members],
                            "-", color=colour(h), lw=0.8, alpha=0.6)
            for g in doc["groups"]:
                s = g["scenarios"][sc]
                x, y = s[xm][kind], s[ym][kind]
                shipped = g["param"] == "pretrained"
                key = (g["family"], g["horizon"], shipped)
                label = None
                if key not in seen and (i, j) == (0, 0):
                    h = "whole road" if g["horizon"] is None else f"{g['horizon']:g} s"
                    label = f"{g['family']}{', shipped' if shipped else ''} ({h})"
                    seen.add(key)
                ax.errorbar(x["median"] * xs, y["median"],
                            xerr=[[(x["median"] - x["min"]) * xs], [(x["max"] - x["median"]) * xs]],
                            yerr=[[y["median"] - y["min"]], [y["max"] - y["median"]]],
                            fmt=fams.get(g["family"], "o"), color=colour(g["horizon"]),
                            ms=12 if g["family"] == "road-aware optimum" else 7, capsize=2,
                            label=label, mfc="none" if shipped else None)
            ax.set_xlabel(xlabel)
            ax.set_ylabel(ylabel)
            title = ("velocity vs acceleration" if j == 0 else
                     f"comfort vs travel (passive: a_w {ref[ym]:.3f} m/s², "
                     f"{ref[xm] * xs:.1f} mm)")
            ax.set_title(f"{sc}: {title}", fontsize=10)
            ax.grid(alpha=0.3)
    fig.legend(loc="lower center", ncol=4, fontsize=7)
    fig.suptitle(f"Comfort frontier, paper protocol, K = {doc['k']} (lower left is better; "
                 "colour: preview horizon; lines: a weight swept; open: shipped policy)",
                 fontsize=10)
    legend_rows = -(-len(seen) // 4)
    fig.tight_layout(rect=(0, (0.35 + 0.17 * legend_rows) / height, 1,
                           1 - 0.35 / height))
    return save_figure(fig, path)


def reward_curve(rows: Sequence[dict], path: str | Path, title: str = "") -> Path:
    """The seed's Fig. 3 (return per episode), with the validation metrics below it."""
    ep = [r["episode"] for r in rows]
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True,
                                 gridspec_kw={"height_ratios": (3, 2)})
    lo = [r["return_min"] for r in rows]
    hi = [r["return_max"] for r in rows]
    if any(a != b for a, b in zip(lo, hi, strict=True)):
        ax.fill_between(ep, lo, hi, color="C0", alpha=0.2, lw=0, label="min–max over envs")
    ax.plot(ep, [r["return_mean"] for r in rows], color="C0", lw=1.2, label="mean return")
    ax.set_ylabel("episode return")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    val = [r for r in rows if r.get("val_velocity") is not None]
    if val:
        vx = [r["episode"] for r in val]
        bx.plot(vx, [r["val_velocity"] for r in val], "o-", ms=3, label="mean |ẋ_b|")
        bx.plot(vx, [r["val_acceleration"] for r in val], "s-", ms=3, label="mean |ẍ_b|")
        bx.legend(loc="upper right")
    bx.set_ylabel("validation vs passive [%]")
    bx.set_xlabel("episode")
    bx.grid(alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, path)


def car_panels(records: Sequence[SimulationRecord], labels: Sequence[str], path: str | Path,
               vehicle, run: int = 0, title: str = "") -> Path:
    """A half or full car's response, one run of each record overlaid: road under each
    corner, body heave, pitch (and roll), and every corner's suspension deflection."""
    names = list(vehicle.corner_names)
    rows = [("x_r", "road $x_r$ [m]", None), ("z", "heave $z$ [m]", None),
            ("theta", "pitch $\\theta$ [mrad]\nnose down +", 1e3)]      # ISO 8855
    if "phi" in records[0].signals:
        rows.append(("phi", "roll $\\phi$ [mrad]\nright down +", 1e3))
    fig, axes = plt.subplots(len(rows) + 1, 1, figsize=(10, 2.1 * (len(rows) + 1)),
                             sharex=True)
    ref = records[0]
    x_r = ref.x_r[run]
    for c, name in enumerate(names):
        axes[0].plot(ref.t, x_r[:, c], lw=0.8, label=name)
    axes[0].legend(loc="upper right", ncol=len(names), fontsize=8)
    for i, (key, ylabel, scale) in enumerate(rows):
        axes[i].set_ylabel(ylabel)
        if key == "x_r":
            continue
        for rec, label in zip(records, labels, strict=True):
            axes[i].plot(rec.t, (scale or 1.0) * rec.signals[key][run], lw=1.0, label=label)
    ax = axes[-1]
    for rec, label in zip(records, labels, strict=True):
        d = rec.deflection[run]
        for c, name in enumerate(names):
            ax.plot(rec.t, 1e3 * d[:, c], lw=0.8, label=f"{label} {name}")
    ax.set_ylabel("deflection [mm]")
    ax.set_xlabel("time [s]")
    ax.legend(loc="upper right", ncol=2, fontsize=7)
    axes[1].legend(loc="upper right", fontsize=8)
    for a in axes:
        a.grid(alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, path)


def robustness_curves(result, path: str | Path, metric_keys: Sequence[str],
                      headings: dict[str, str]) -> Path:
    """Degradation curves of one controller (`evaluation.robustness.RobustnessResult`): a
    panel per factor (x: its level, nominal at 0), the % change vs passive of each metric
    in `metric_keys` (one colour each; one line style per scenario), and the single-level
    factors (nonlinear, combined) as points in the last panel."""
    factors = [f for f in ("delay", "lag", "noise", "mass")
               if any(c.factor == f for c in result.conditions)]
    extra = [c for c in result.conditions if c.factor in ("nonlinear", "combined")]
    n = len(factors) + (1 if extra else 0)
    fig, axes = plt.subplots(1, n, figsize=(3.6 * n, 3.8), sharey=True, squeeze=False)
    styles = ("-", "--", ":", "-.")
    nominal = next(c for c in result.conditions if c.factor == "nominal")
    for j, f in enumerate(factors):
        ax = axes[0, j]
        conds = sorted([nominal] + [c for c in result.conditions if c.factor == f],
                       key=lambda c: c.value)
        unit = next(c.unit for c in conds if c.factor == f)
        for s, sc in enumerate(result.scenarios):
            for i, m in enumerate(metric_keys):
                y = [result.change(sc.name, c.name, m) for c in conds]
                ax.plot([c.value for c in conds], y, styles[s % 4], marker="o", ms=3,
                        color=f"C{i}", label=f"{headings.get(m, m)}, {sc.name}")
        ax.set_xlabel(f"{f} [{unit}]")
        ax.axhline(0, color="0.5", lw=0.8)
        ax.grid(alpha=0.3)
    if extra:
        ax = axes[0, -1]
        for s, sc in enumerate(result.scenarios):
            for i, m in enumerate(metric_keys):
                ys = [result.change(sc.name, c.name, m)
                      for c in [nominal, *extra]]
                ax.plot(range(len(ys)), ys, styles[s % 4], marker="o", ms=3, color=f"C{i}")
        ax.set_xticks(range(len(extra) + 1), ["nominal", *[c.name for c in extra]])
        ax.axhline(0, color="0.5", lw=0.8)
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("% change vs passive, same condition")
    axes[0, 0].legend(fontsize=6, loc="best")
    fig.suptitle(f"Robustness of {result.controller}: one factor at a time "
                 f"(K = {result.k}; lower is better)")
    fig.tight_layout()
    return save_figure(fig, path)


def robustness_heatmap(results: Sequence, path: str | Path, metric_keys: Sequence[str],
                       headings: dict[str, str]) -> Path:
    """Controllers (rows) × conditions (columns) of the % change vs passive, one panel per
    scenario and metric of `metric_keys`, numbers printed in the cells."""
    first = results[0]
    panels = [(sc, m) for sc in first.scenarios for m in metric_keys]
    names = [c.name for c in first.conditions]
    fig, axes = plt.subplots(len(panels), 1, squeeze=False,
                             figsize=(1.0 + 0.75 * len(names), 1.2 + 0.45 * len(results)
                                      * len(panels) + 0.6 * len(panels)))
    for ax, (sc, m) in zip(axes[:, 0], panels, strict=True):
        z = np.array([[r.change(sc.name, c, m) for c in names] for r in results])
        lim = float(np.nanmax(np.abs(z))) if np.isfinite(z).any() else 1.0
        ax.imshow(z, cmap="RdBu_r", vmin=-lim, vmax=lim, aspect="auto")
        for (a, b), v in np.ndenumerate(z):
            ax.text(b, a, "n/a" if not np.isfinite(v) else f"{v:+.0f}", ha="center",
                    va="center", fontsize=7)
        ax.set_yticks(range(len(results)), [r.controller for r in results], fontsize=8)
        ax.set_xticks(range(len(names)), names, rotation=35, ha="right", fontsize=7)
        ax.set_title(f"{sc.label}: {headings.get(m, m)}, % change vs passive", fontsize=9)
    fig.tight_layout()
    return save_figure(fig, path)
