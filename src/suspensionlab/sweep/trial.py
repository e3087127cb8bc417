"""One trial of a sweep: train (or resume) in its own run folder, evaluate, record.

A trial's folder ``SWEEP/trials/<key>/`` holds its run (``run/``: the DDPG trainer's
run folder with its atomic checkpoints, or the SB3 run's) and, once finished,
``result.json``. `run_trial` is idempotent: a finished trial returns its stored result
without training again, an interrupted one resumes from its last checkpoint. Ray only
schedules trials (`runner`); a trial runs the same without it.

With a time budget (``budget_s``) a DDPG trial runs its preset's rounds or until the
budget is spent (`DDPGConfig.minutes`), an SB3 trial its ``timesteps`` or until the
budget. With a curve (``curve_every_s``, ``curve_steps``: `curve`) the result also holds
``curve`` (each kept policy on the ISO E roads), ``time_to`` (wall-clock to each
threshold) and ``at_steps`` (the protocol metrics of the policy at each env-step mark).
A ``result.json`` that cannot be used (`stored_result`: not JSON, not a result, not a
regular file) counts as not finished: the trial resumes from its checkpoint and the
file is rewritten, with a NOTICE on stderr.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Any

from ..common.files import atomic_write_bytes
from ..common.reading import read_json
from ..common.validation import InputError
from ..vehicle.threads import ENV_VAR
from .curve import Curve, cached_baseline, time_to
from .spec import SweepSpec, _tupled

RESULT_FILE = "result.json"
RUN_DIR = "run"


def _limit_threads(threads: int) -> None:
    """One trial, `threads` threads: the physics kernel (`vehicle.threads`), BLAS, OpenMP."""
    for name in (ENV_VAR, "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[name] = str(threads)


def _evaluate(policy, spec: SweepSpec) -> dict[str, float]:
    """Every protocol metric of the policy, % vs passive: {"<scenario>.<metric>": value}."""
    from ..evaluation.runner import evaluate

    result = evaluate(policy, spec.protocol, spec.k,
                      passive=cached_baseline(spec.protocol, spec.k))
    return {f"{r.scenario.name}.{m}": float(v) for r in result.results
            for m, v in r.change.items()}


def _ddpg(spec: SweepSpec, params: dict[str, Any], run: Path, threads: int,
          curve: Curve | None):
    from ..agents.ddpg.presets import preset
    from ..agents.ddpg.trainer import CONFIG_FILE, Trainer

    class Tracked(Trainer):
        """The trainer on the sweep's clock, offering its best validated actor to `curve`
        after each validation (the policy it returns if stopped then)."""

        clock = staticmethod(time.process_time if spec.clock == "cpu" else time.perf_counter)

        def _train(self):
            self._start = (self.clock(), self.wall_s)
            return super()._train()

        def _validate(self, row: dict) -> None:
            super()._validate(row)
            if curve is not None:
                t0, spent = self._start
                curve.offer(self.env_steps, spent + self.clock() - t0, self.best_policy)

    cls = Tracked
    fields = {k: _tupled(v) for k, v in params.items()}
    if spec.budget_s > 0:
        fields["minutes"] = spec.budget_s / 60.0
    config = preset(spec.preset, **fields, torch_threads=threads)
    cpu0, wall0 = time.process_time(), time.perf_counter()
    if (run / CONFIG_FILE).is_file():
        trainer = cls.resume(run, progress=False, tensorboard=False)
        if trainer.resume_warning:
            print(f"WARNING: {trainer.resume_warning}", file=sys.stderr)
    else:
        trainer = cls(config, run, progress=False, tensorboard=False)
    result = trainer.train()
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    # result.wall_s is on the trainer's clock (over resumes); the other one of this session
    extra = ({"cpu_s": round(result.wall_s, 3), "session_wall_s": round(wall, 3)}
             if spec.clock == "cpu" else {"cpu_s": round(cpu, 3)})
    train_s = result.wall_s if spec.clock == "wall" else wall
    return result.policy, train_s, {"episodes": result.episodes, "env_steps": result.env_steps,
                                    "stopped_by": result.stopped_by, **extra}


def _sb3(spec: SweepSpec, params: dict[str, Any], run: Path, threads: int,
         curve: Curve | None):
    from ..agents.sb3_trainer import train_sb3

    kwargs = {k: _tupled(v) if k != "policy_kwargs" else v for k, v in params.items()}
    if spec.budget_s > 0:
        kwargs.setdefault("seconds", spec.budget_s)
        kwargs.setdefault("timesteps", 10**12)
    out = train_sb3(spec.trainer.split(":", 1)[1], run, env_preset=spec.preset,
                    env_overrides={k: _tupled(v) for k, v in spec.env.items()},
                    torch_threads=threads, on_step=None if curve is None else curve.offer,
                    clock=spec.clock,
                    **kwargs)
    return out["policy"], out["wall_s"], {"env_steps": out["timesteps"],
                                          "cpu_s": round(out["cpu_s"], 3),
                                          "stopped_by": out["stopped_by"]}


def _curve_results(spec: SweepSpec, curve: Curve) -> dict[str, Any]:
    """The curve's points on the ISO E roads, the wall-clock to each threshold, and the
    protocol metrics at each env-step mark."""
    points = curve.evaluate(spec.curve_k)
    at_steps = {str(p["mark"]): {"env_steps": p["env_steps"], "time_s": p["time_s"],
                                 "metrics": _evaluate(kept["policy"], spec)}
                for p, kept in zip(points, curve.points, strict=True) if p["mark"] is not None}
    return {"curve": points, "time_to": time_to(points, spec.thresholds),
            "at_steps": at_steps}


def stored_result(folder: str | Path) -> dict[str, Any] | None:
    """The result a finished trial stored in `folder`, or None if it has none or (with a
    NOTICE on stderr) one that cannot be used: then the trial is run (resumed) again."""
    path = Path(folder) / RESULT_FILE
    if not os.path.lexists(path):
        return None
    try:
        doc = read_json(path, "a trial's result (JSON)")
        ok = (isinstance(doc, dict) and isinstance(doc.get("key"), str)
              and isinstance(doc.get("group"), str) and isinstance(doc.get("params"), dict)
              and isinstance(doc.get("metrics"), dict)
              and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                      for v in doc["metrics"].values())
              and isinstance(doc.get("wall_s"), (int, float))
              and math.isfinite(doc["wall_s"]))
        if not ok:
            raise InputError(f"{path}: not a trial's result (key, group, params, metrics, "
                             "wall_s)")
    except (InputError, OSError) as exc:
        print(f"NOTICE: {exc}; the trial is run again (resumed from its checkpoint)",
              file=sys.stderr)
        return None
    return doc


def run_trial(spec: SweepSpec, trial: dict[str, Any], root: str | Path) -> dict[str, Any]:
    """Train and evaluate one trial in ``root/<key>/`` (or return its stored result).

    Returns
    -------
    dict
        {"key", "group", "params", "metrics" (% vs passive per scenario and metric),
        "wall_s" (training wall-clock over resumes [s]), "eval_s", "policy" (file or
        None), "resumed" (bool), ...}
    """
    folder = Path(root) / trial["key"]
    done = folder / RESULT_FILE
    stored = stored_result(folder)
    if stored is not None:
        return stored
    _limit_threads(spec.cpus_per_trial)
    run = folder / RUN_DIR
    resumed = run.is_dir() and any(run.iterdir())
    train = _ddpg if spec.trainer == "ddpg" else _sb3
    curve = Curve(spec.curve_every_s, spec.curve_steps) if spec.tracks_curve else None
    policy, wall_s, extra = train(spec, dict(trial["params"]), run, spec.cpus_per_trial, curve)
    t0 = time.perf_counter()
    metrics = _evaluate(policy, spec)
    if curve is not None:
        extra.update(_curve_results(spec, curve))
    policy_file = None
    if spec.trainer == "ddpg":
        policy_file = str(run / "best_policy.safetensors")
    result = {"key": trial["key"], "group": trial["group"], "params": trial["params"],
              "metrics": metrics, "wall_s": round(float(wall_s), 3),
              "eval_s": round(time.perf_counter() - t0, 3), "policy": policy_file,
              "resumed": bool(resumed), "pid": os.getpid(), **extra}
    atomic_write_bytes(done, json.dumps(result, indent=2).encode())
    return result


def tune_trainable(config: dict[str, Any]) -> None:
    """The function Ray Tune runs per trial: `run_trial`, then one report of its metrics."""
    from ray import tune

    spec = SweepSpec.from_json(config["spec"])
    result = run_trial(spec, config["trial"], config["root"])
    report = {k.replace(".", "/"): v for k, v in result["metrics"].items()}
    report.update(wall_s=result["wall_s"], key=result["key"])
    report.update({f"time_to/{k}": v for k, v in result.get("time_to", {}).items()
                   if v is not None})
    tune.report(report)
