"""Env throughput of this tree against an earlier revision, alternated in one run.

    .venv/bin/python benchmarks/bench_ab.py --base b603b78 [--pairs 5] [--threads 1]
        [--variants spread nonlinear]

Checks `--base` out into a temporary git worktree and times
``gymnasium.make_vec("suspensionlab/QuarterCarPaper-v0", num_envs=N)`` stepping random
actions (best of 5 × 100 steps) in a fresh process per measurement, the two trees taking
turns, so that both see the same load; prints each pair and the ratios. ``--threads``
sets NUMBA_NUM_THREADS for both (the threaded kernel's variance on a shared machine
hides the rest of the step). ``--variants`` adds this tree with a feature on to each
round (``spread``: the parameter spread payload+tyre+damper-wear drawn per episode;
``nonlinear``: the unilateral tyre and bump stops, `STOPS_AND_LIFT_OFF`), timed in the
same rotation and reported against this tree with it off.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
PROBE = """
import sys, time, numpy as np, gymnasium as gym
import suspensionlab  # noqa: F401
n = int(sys.argv[1])
variant = sys.argv[2] if len(sys.argv) > 2 else ""
kw = {}
if variant == "spread":
    kw["spread"] = "payload+tyre+damper-wear"
elif variant == "nonlinear":
    import dataclasses
    from suspensionlab.vehicle.nonlinear import STOPS_AND_LIFT_OFF
    from suspensionlab.vehicle.params import PAPER
    kw["params"] = dataclasses.replace(PAPER, nonlinear=STOPS_AND_LIFT_OFF)
elif variant:
    raise SystemExit(f"unknown variant {variant!r}")
env = gym.make_vec("suspensionlab/QuarterCarPaper-v0", num_envs=n, **kw)
env.reset(seed=0)
acts = np.random.default_rng(0).uniform(-1, 1, (50, n, 2)).astype(np.float32)
for i in range(20):
    env.step(acts[i % 50])
best = 1e9
for _ in range(5):
    t0 = time.perf_counter()
    for i in range(100):
        env.step(acts[i % 50])
    best = min(best, (time.perf_counter() - t0) / 100)
print(n / best)
"""


VARIANTS = ("spread", "nonlinear")
"""Features `--variants` can switch on in this tree (see the module docstring)."""


def rate(src: Path, n: int, threads: int | None, variant: str = "") -> float:
    env = {**os.environ, "PYTHONPATH": str(src)}
    if threads:
        env["NUMBA_NUM_THREADS"] = str(threads)
    out = subprocess.run([sys.executable, "-c", PROBE, str(n), variant], env=env, check=True,
                         capture_output=True, text=True).stdout
    return float(out.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", required=True, help="the earlier revision (a commit)")
    ap.add_argument("--n", type=int, default=4096)
    ap.add_argument("--pairs", type=int, default=5)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--variants", nargs="*", default=[], choices=VARIANTS,
                    help="also time this tree with these features on, in the same rotation")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        old = Path(tmp) / "base"
        subprocess.run(["git", "-C", str(REPO), "worktree", "add", "-f", "--detach", str(old),
                        args.base], check=True, capture_output=True)
        try:
            rounds = []
            for _ in range(args.pairs):
                rounds.append([rate(old / "src", args.n, args.threads),
                               rate(REPO / "src", args.n, args.threads)]
                              + [rate(REPO / "src", args.n, args.threads, v)
                                 for v in args.variants])
            pairs = [(r[0], r[1]) for r in rounds]
        finally:
            subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force", str(old)],
                           check=False, capture_output=True)
    print(f"# N = {args.n}, threads {args.threads or 'default'}, load "
          f"{os.getloadavg()[0]:.2f} at the end; M env-steps/s")
    for before, after in pairs:
        print(f"before {before / 1e6:6.2f}  after {after / 1e6:6.2f}  ratio {after / before:5.2f}")
    print(f"median ratio {statistics.median(a / b for b, a in pairs):.2f}")
    for j, v in enumerate(args.variants):
        on = [r[2 + j] / r[1] for r in rounds]
        print(f"{v} on: " + "  ".join(f"{r[2 + j] / 1e6:6.2f}" for r in rounds)
              + f"  M env-steps/s; median ratio on/off {statistics.median(on):.2f}, "
              f"on/base {statistics.median(r[2 + j] / r[0] for r in rounds):.2f}")


if __name__ == "__main__":
    main()
