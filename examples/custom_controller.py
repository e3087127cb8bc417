"""Evaluate your own controller class against the baselines on the seed's protocol.

A controller is any object with ``name``, ``observation`` (the observation set
it needs), ``reset(n, rng)`` and a batched ``act(obs) -> actions`` in [−1, 1]²
(a0 → c_a = 600·a0 N·s/m, a1 → k_a = 5000·a1 or 2500·a1 N/m). Nothing to
register or subclass: `compare` takes it beside the names of the built-in ones.

    python examples/custom_controller.py [--quick] [--k K]
"""

from __future__ import annotations

import argparse

import numpy as np

from suspensionlab import Controller
from suspensionlab.evaluation.compare import compare, format_comparison


class SoftSkyhook:
    """A smooth skyhook: damping c_a = 600·tanh(g·ẋ_b·ḋ), stiffness held at 0.

    ``observation = "paper"`` gives, per car, [ẋ_b, ẋ_w, ẋ_r] at t and at t − dt
    [m/s]; ḋ = ẋ_b − ẋ_w is the suspension's rate of travel.
    """

    name = "soft-skyhook"
    observation = "paper"

    def __init__(self, gain: float = 400.0) -> None:
        self.gain = gain                           # [s²/m²]

    def reset(self, n: int, rng: np.random.Generator | None = None) -> None:
        """Memoryless: nothing to clear."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        v_b, v_w = obs[:, 0], obs[:, 1]
        a0 = np.tanh(self.gain * v_b * (v_b - v_w))   # > 0: damp harder, < 0: softer
        return np.stack([a0, np.zeros_like(a0)], axis=1)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="K = 2 runs per scenario")
    ap.add_argument("--k", type=int, default=None, help="runs per scenario (default 50)")
    args = ap.parse_args(argv)
    k = args.k or (2 if args.quick else 50)

    mine = SoftSkyhook()
    assert isinstance(mine, Controller)            # the protocol is runtime-checkable
    others = ["passive", "skyhook", "lqr", "pretrained"]
    print(f"comparing {mine.name} with {', '.join(others)} on the paper protocol, K = {k} "
          "roads per scenario (progress on stderr)", flush=True)
    comparison = compare([mine, *others], protocol="paper", k=k, progress=True)
    print(format_comparison(comparison))
    row = next(r for r in comparison.rows if r.name == mine.name)
    v, a = row.change["iso_E"]["mean_abs_v_b"], row.change["iso_E"]["mean_abs_a_b"]
    print(f"\n{mine.name} on ISO E: {v:+.1f} % mean |ẋ_b|, {a:+.1f} % mean |ẍ_b| vs passive")


if __name__ == "__main__":
    main()
