"""The road-aware optimum's time on one scenario: this tree against a revision, alternated.

    .venv/bin/python benchmarks/bench_oracle.py --base d43d321 [--scenario iso_C@20]
        [--k 4] [--pairs 2] [--objectives v_b,a_b]

Checks `--base` out into a temporary git worktree and runs, in a fresh process per
measurement (the two trees taking turns, so that both see the same load),
`agents.oracle.lbfgs.bound_sequences` with its defaults on the first K roads of one
scenario of the standard protocol, warm-started from skyhook-stiffness and LQR on the
same roads. Prints per objective the wall and CPU time, the L-BFGS-B evaluations (one
forward and one adjoint pass each) and the summed objective reached (equal trees reach
equal values to the optimiser's rounding), then the ratios.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
PROBE = """
import json, sys, time, numpy as np
from suspensionlab.agents.oracle.lbfgs import BoundConfig, bound_sequences
from suspensionlab.controllers import make_controller
from suspensionlab.evaluation.protocols import Scenario, run_scenario, scenarios
from suspensionlab.rollout.simulate import road_inputs
from suspensionlab.vehicle import QuarterCar
name, k, objectives = sys.argv[1], int(sys.argv[2]), sys.argv[3].split(",")
sc = {s.name: s for s in scenarios("standard", k)}[name]
car = QuarterCar()
road = road_inputs(list(sc.roads), sc.speed, sc.dt, sc.steps, sc.substeps)
warm = [run_scenario(make_controller(n), sc, car) for n in ("skyhook-stiffness", "lqr")]
initial = [car.action(np.stack([r.c_a, r.k_a], axis=-1)) for r in warm]
out = {}
for obj in objectives:
    t0, c0 = time.perf_counter(), time.process_time()
    res = bound_sequences(road, car.params, sc.dt, sc.steps, sc.substeps,
                          BoundConfig(objective=obj), initial=initial)
    out[obj] = [time.perf_counter() - t0, time.process_time() - c0, res.evaluations,
                float(res.objective.sum())]
print(json.dumps(out))
"""


def measure(src: Path, args) -> dict:
    env = {**os.environ, "PYTHONPATH": str(src), "SUSPENSIONLAB_NUM_THREADS": "1"}
    out = subprocess.run([sys.executable, "-c", PROBE, args.scenario, str(args.k),
                          args.objectives], env=env, check=True, capture_output=True,
                         text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", required=True, help="the earlier revision (a commit)")
    ap.add_argument("--scenario", default="iso_C@20")
    ap.add_argument("--k", type=int, default=4)
    ap.add_argument("--pairs", type=int, default=2)
    ap.add_argument("--objectives", default="v_b,a_b")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        old = Path(tmp) / "base"
        subprocess.run(["git", "-C", str(REPO), "worktree", "add", "-f", "--detach", str(old),
                        args.base], check=True, capture_output=True)
        try:
            pairs = [(measure(old / "src", args), measure(REPO / "src", args))
                     for _ in range(args.pairs)]
        finally:
            subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force", str(old)],
                           check=False, capture_output=True)
    print(f"# {args.scenario}, K = {args.k}, load {os.getloadavg()[0]:.2f} at the end")
    for obj in args.objectives.split(","):
        for before, after in pairs:
            b, a = before[obj], after[obj]
            print(f"{obj}: before {b[0]:7.1f} s wall {b[1]:7.1f} s CPU {b[2]:5d} evals "
                  f"objective {b[3]:.6g} | after {a[0]:7.1f} s wall {a[1]:7.1f} s CPU "
                  f"{a[2]:5d} evals objective {a[3]:.6g} | CPU ratio {b[1] / a[1]:.2f}")
        print(f"{obj}: median CPU-time ratio before/after "
              f"{statistics.median(b[obj][1] / a[obj][1] for b, a in pairs):.2f}, "
              f"wall {statistics.median(b[obj][0] / a[obj][0] for b, a in pairs):.2f}")


if __name__ == "__main__":
    main()
