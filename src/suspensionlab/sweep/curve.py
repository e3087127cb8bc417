"""A trial's learning curve: the policy every `every_s` seconds and at env-step marks.

While a trial trains, `Curve.offer(env_steps, time_s, policy)` is called after every
vector step (SB3) or validation round (our DDPG) with the training time so far on the
sweep's clock (wall-clock or the process's CPU time); it keeps a frozen copy of the
policy the trainer would return if stopped then (`policy()` is only called when a point
is kept): one every `every_s` seconds of training time and the first one at or past each
env-step mark. After training (outside the timed part) `Curve.evaluate` measures every
kept policy on the paper protocol's ISO E roads (`evaluation.runner.paper_iso_e`, the
first `k` held-out roads), and `time_to` reads off the first training time at which the
velocity change reaches each threshold (e.g. −30 %: beats passive by 30 %; −36.12 %:
the authors' actor). The points live in memory: a trial that is resumed records the
points after its resume only.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any


class Curve:
    """Policies kept at wall-clock and env-step points of one training run.

    Parameters
    ----------
    every_s : float
        Seconds of training time between kept points (0: none by time).
    steps : sequence of int
        Env-step marks: the first point at or past each is kept.
    """

    def __init__(self, every_s: float = 0.0, steps: tuple[int, ...] = ()) -> None:
        self.every_s = float(every_s)
        self.marks = sorted(int(s) for s in steps)
        self.points: list[dict[str, Any]] = []
        self._next_time = self.every_s if self.every_s > 0 else float("inf")
        self._next_mark = 0
        self._cpu0 = time.process_time()

    def offer(self, env_steps: int, time_s: float, policy: Callable[[], Any]) -> None:
        """Keep ``policy()`` if `time_s` [s] passed the next time point or `env_steps` the
        next mark."""
        mark = None
        while self._next_mark < len(self.marks) and env_steps >= self.marks[self._next_mark]:
            mark = self.marks[self._next_mark]
            self._next_mark += 1
        timed = time_s >= self._next_time
        if not (timed or mark is not None):
            return
        if timed:
            while self._next_time <= time_s:
                self._next_time += self.every_s
        self.points.append({"env_steps": int(env_steps), "time_s": round(float(time_s), 3),
                            "cpu_s": round(time.process_time() - self._cpu0, 3),
                            "mark": mark, "policy": policy()})

    def evaluate(self, k: int) -> list[dict[str, Any]]:
        """Every kept point on the paper protocol's ISO E roads (the first `k`):
        {"env_steps", "time_s", "cpu_s", "mark", "velocity_pct", "acceleration_pct"}
        (% change of mean |ẋ_b| and true-time mean |ẍ_b| vs passive), in order."""
        from ..evaluation.runner import evaluate

        passive = iso_e_baseline(k)
        out = []
        for p in self.points:
            r = evaluate(p["policy"], "paper", k, passive=passive)["iso_E"]
            out.append({key: p[key] for key in ("env_steps", "time_s", "cpu_s", "mark")}
                       | {"velocity_pct": round(float(r.change["mean_abs_v_b"]), 4),
                          "acceleration_pct": round(float(r.change["mean_abs_a_b"]), 4)})
        return out


_BASELINES: dict[tuple[str, int, bool], Any] = {}


def cached_baseline(protocol: str, k: int, iso_e_only: bool = False):
    """Passive on the protocol's scenarios (or its ISO E scenario alone), simulated once per
    process: the roads and passive runs are the same for every trial evaluated here."""
    key = (protocol, int(k), iso_e_only)
    if key not in _BASELINES:
        from ..evaluation.protocols import scenarios
        from ..evaluation.runner import baseline

        scs = [sc for sc in scenarios(protocol, k) if not iso_e_only or sc.name == "iso_E"]
        _BASELINES[key] = baseline(protocol, k, scenario_list=scs)
    return _BASELINES[key]


def iso_e_baseline(k: int):
    """Passive on the paper protocol's ISO E roads (`cached_baseline`)."""
    return cached_baseline("paper", k, iso_e_only=True)


def time_to(points: list[dict[str, Any]], thresholds: dict[str, float],
            metric: str = "velocity_pct") -> dict[str, float | None]:
    """First training time [s] (the curve's clock) at which ``point[metric] <= threshold``,
    per threshold name (None: never within the run)."""
    out: dict[str, float | None] = {}
    for name, limit in thresholds.items():
        hit = next((p for p in points if p[metric] <= limit), None)
        out[name] = None if hit is None else hit["time_s"]
    return out
