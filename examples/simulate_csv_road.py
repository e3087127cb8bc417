"""Simulate the quarter car on a measured road profile read from a CSV file.

Writes a small CSV (distance [m], height [m]: a rough patch, a bump and a
pothole), loads it with `roads.measured.load_csv`, and drives passive, skyhook
and the shipped policy over it at 15 m/s. Prints the RMS body acceleration (in true time,
`evaluation.metrics`) and the largest suspension travel of each, and saves the signals
as .npz.

    python examples/simulate_csv_road.py [--quick] [--csv PATH] [--out DIR]

Use ``--csv`` for your own profile; the same file drives
``suspensionlab simulate --road csv:PATH``.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from suspensionlab import make_controller, simulate
from suspensionlab.evaluation.metrics import metrics
from suspensionlab.roads.measured import load_csv
from suspensionlab.roads.paper import PAPER_DT


def write_example_csv(path: Path, length: float = 200.0, dx: float = 0.05) -> Path:
    """A made-up 'measured' profile: smooth random unevenness plus two events."""
    rng = np.random.default_rng(0)
    x = np.arange(0.0, length + dx, dx)
    rough = np.convolve(rng.normal(0.0, 0.004, x.size), np.ones(40) / 40 ** 0.5, "same")
    bump = 0.05 * np.exp(-(((x - 60.0) / 0.4) ** 2))
    pothole = -0.04 * ((x > 120.0) & (x < 120.6))
    lines = ["distance [m],height [m]"]
    lines += [f"{d:.3f},{h:.6f}" for d, h in zip(x, rough + bump + pothole, strict=True)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="5 s of road instead of 12 s")
    ap.add_argument("--csv", type=Path, help="your profile (distance,height in m)")
    ap.add_argument("--out", type=Path, help="folder for the .npz records (default: temp)")
    args = ap.parse_args(argv)

    out = args.out or Path(tempfile.mkdtemp(prefix="suspensionlab-csv-"))
    out.mkdir(parents=True, exist_ok=True)
    csv_path = args.csv or write_example_csv(out / "road.csv")
    road = load_csv(csv_path)

    speed, dt = 15.0, PAPER_DT
    steps = 500 if args.quick else 1200
    print(f"road {csv_path.name}: {road.length:.0f} m, {steps * dt:.0f} s at {speed} m/s")
    for name in ("passive", "skyhook", "pretrained"):
        controller = make_controller(name)
        # 10 road samples per control step: the road's short waves reach the tyre.
        rec = simulate(None, road, controller, dt=dt, steps=steps, speed=speed, substeps=10)
        values = metrics(rec)
        rec.save_npz(out / f"{name}.npz")
        print(f"  {name:<10} RMS a_b {values['rms_a_b']:6.3f} m/s² (true time)   "
              f"max |x_b - x_w| {1000 * values['max_abs_deflection']:5.1f} mm")
    print(f"records in {out}")


if __name__ == "__main__":
    main()
