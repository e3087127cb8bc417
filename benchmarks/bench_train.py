"""DDPG trainer benchmark: the fast preset over seeds, the paper preset's time per episode.

    .venv/bin/python benchmarks/bench_train.py                    # BENCHMARKS.md's table
    .venv/bin/python benchmarks/bench_train.py --seeds 0 --paper-episodes 3
    .venv/bin/python benchmarks/bench_train.py --skip-fast --json out.json

For each seed of the fast preset, one full run (`Trainer`, no run folder)
from construction (env, validation roads, numba cache) to the selected actor,
then the seed's ISO E check of that actor (`evaluation.runner.paper_iso_e`: 50
held-out paper class-E roads, vs passive). Reported per seed: wall-clock and
CPU time of the run, env-steps/s and gradient steps/s (per second of run
wall-clock), the evaluation % changes of mean |ẋ_b| and mean |ẍ_b|, and the
wall-clock at which the validation first met (a) both of the seed's ISO E
claims (−43.58 %, −17.22 %) and (b) both numbers of the authors' published
actor on the same validation roads (when its file is present). Then the
median and the spread (min–max) over seeds.

The paper preset runs `--paper-episodes` episodes (1 env, one gradient step
per step); its time per episode is the median over episodes 2.. (episode 1
has fewer gradient steps: learning starts after one batch).

`--frontier`: how far the seed's actor shape and observation can go at all, by
direct policy search through a differentiable copy of the car (`bench_frontier`).

`parts`: one gradient step alone at batch 512 / 1024 / 2048 (best of 3 × 300), and one
collection step of the fast preset's 32 envs alone (actor, noise, env step, buffer add).

The machine may be shared: CPU time (all threads of this process) is
printed beside wall-clock; on a quiet 2-core machine they agree.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from pathlib import Path

from suspensionlab.agents.ddpg.presets import preset
from suspensionlab.agents.ddpg.trainer import Trainer
from suspensionlab.agents.ddpg.validation import PAPER_CLAIMS
from suspensionlab.controllers.policy import authors_actor_path
from suspensionlab.evaluation.runner import paper_iso_e

AUTHORS_ACTOR = authors_actor_path()


def _first_time(rows: list[dict], v: float, a: float) -> float | None:
    """Run wall-clock [s] of the first validation with Δv <= v and Δa <= a (None if never)."""
    for r in rows:
        if r["val_velocity"] is not None and r["val_velocity"] <= v and \
                r["val_acceleration"] <= a:
            return r["wall_s"]
    return None


def bench_fast(seeds: list[int], overrides: dict) -> list[dict]:
    out = []
    for seed in seeds:
        t0, c0 = time.perf_counter(), time.process_time()
        trainer = Trainer(preset("fast", seed=seed, **overrides), progress=False)
        authors = None
        if AUTHORS_ACTOR.is_file():
            from suspensionlab.controllers.policy import load_authors_actor

            authors = trainer.validation.metrics(load_authors_actor(AUTHORS_ACTOR))
        result = trainer.train()
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        ev = paper_iso_e(result.policy)
        row = {"seed": seed, "wall_s": wall, "cpu_s": cpu, "train_wall_s": result.wall_s,
               "episodes": result.episodes, "env_steps": result.env_steps,
               "grad_steps": result.grad_steps, "env_steps_per_s": result.env_steps / wall,
               "grad_steps_per_s": result.grad_steps / wall, "best_episode": result.best_episode,
               "val_velocity": result.best_metrics["velocity"],
               "val_acceleration": result.best_metrics["acceleration"],
               "eval_velocity": ev["velocity_pct"], "eval_acceleration": ev["acceleration_pct"],
               "t_claims_s": _first_time(result.rows, PAPER_CLAIMS["velocity"],
                                         PAPER_CLAIMS["acceleration"]),
               "t_authors_s": (_first_time(result.rows, authors["velocity"],
                                           authors["acceleration"]) if authors else None),
               "authors_val": authors}
        out.append(row)
        print(f"seed {seed}: {wall:6.1f} s wall, {cpu:6.1f} s CPU, {result.episodes} episodes, "
              f"{row['env_steps_per_s']:,.0f} env-steps/s, {row['grad_steps_per_s']:,.0f} "
              f"grad-steps/s; eval Δv {ev['velocity_pct']:+.2f} %, Δa "
              f"{ev['acceleration_pct']:+.2f} %; claims met at {row['t_claims_s']}, authors' "
              f"actor beaten at {row['t_authors_s']} s", flush=True)
    return out


def bench_paper(episodes: int) -> dict:
    t0 = time.perf_counter()
    trainer = Trainer(preset("paper", episodes=episodes, validate_every=10**6,
                             checkpoint_every=10**6), progress=False)
    setup = time.perf_counter() - t0
    times, cpus = [], []
    while trainer.episode < episodes:                 # time each episode on its own
        t, c = time.perf_counter(), time.process_time()
        trainer._run_episode()
        times.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
    per_ep = statistics.median(times[1:]) if len(times) > 1 else times[0]
    cpu_ep = statistics.median(cpus[1:]) if len(cpus) > 1 else cpus[0]
    res = {"episodes": episodes, "setup_s": setup, "episode_s": times, "median_episode_s":
           per_ep, "median_episode_cpu_s": cpu_ep, "grad_steps": trainer.grad_steps,
           "env_steps": trainer.env_steps, "projected_700_episodes_min": 700 * per_ep / 60}
    print(f"paper preset: {per_ep:.2f} s per 1000-step episode (CPU {cpu_ep:.2f} s), "
          f"700 episodes ≈ {res['projected_700_episodes_min']:.1f} min; setup {setup:.1f} s",
          flush=True)
    return res


def bench_parts(repeat: int = 3) -> dict:
    """Where a fast-preset step goes: one gradient step alone, one collection step alone."""
    import torch

    trainer = Trainer(preset("fast", episodes=1, validation_roads=1), progress=False)
    buf, agent, g = trainer.buffer, trainer.agent, trainer.generator
    n = 100_000
    buf.add(torch.randn(n, 6) * 0.2, torch.rand(n, 2) * 2 - 1, -torch.rand(n) * 0.02,
            torch.randn(n, 6) * 0.2, torch.zeros(n))
    out = {}
    for batch in (512, 1024, 2048):
        best = float("inf")
        for _ in range(repeat):
            t = time.perf_counter()
            for _ in range(300):
                agent.update(*buf.sample(batch, g))
            best = min(best, (time.perf_counter() - t) / 300)
        out[f"update_ms_batch_{batch}"] = 1e3 * best
    # collection: the fast preset's 32 envs, actor + noise + env step + buffer add, no updates
    c = trainer.config
    best = float("inf")
    for _ in range(repeat):
        obs, _ = trainer.env.reset(seed=0)
        obs_t = torch.from_numpy(obs)
        t = time.perf_counter()
        for _ in range(300):
            with torch.no_grad():
                a = (agent.actor(obs_t) + trainer.noise.sample(0.1, g)).clamp_(-1, 1)
            nxt, r, term, trunc, _ = trainer.env.step(a.numpy())
            nxt_t = torch.from_numpy(nxt)
            buf.add(obs_t, a, torch.from_numpy(r.astype("float32")), nxt_t,
                    torch.from_numpy(term.astype("float32")))
            obs_t = nxt_t
        best = min(best, (time.perf_counter() - t) / 300)
    out["collect_ms_per_vector_step"] = 1e3 * best
    out["collect_env_steps_per_s"] = c.envs / best
    print("parts: " + ", ".join(f"{k} {v:,.3f}" for k, v in out.items()), flush=True)
    return out


def bench_frontier(lam: float, iters: int, horizon: int = 300) -> dict:
    """What the seed's actor shape can reach at all: direct policy search, no RL.

    The 6→16→16→2 tanh MLP on the seed's observation (scaled as the fast preset) is
    optimized by backpropagation through a float64 torch copy of the quarter car (the
    env's RK4, `internal_steps` per control step, road held per step) on 16 fresh training
    roads per iteration over `horizon` steps from rest, minimizing mean|ẋ_b|/passive +
    lam·mean|ẍ_b|/passive; reported on the 50 evaluation roads over 1000 steps.
    """
    import numpy as np
    import torch

    from suspensionlab.roads.paper import PAPER_DT, paper_iso_road
    from suspensionlab.roads.seeds import evaluation_seeds
    from suspensionlab.vehicle import PAPER as P
    from suspensionlab.vehicle.quarter_car import derivative, internal_steps, rk4

    torch.set_num_threads(1)
    g = torch.Generator().manual_seed(0)
    net = torch.nn.Sequential(torch.nn.Linear(6, 16), torch.nn.ReLU(), torch.nn.Linear(16, 16),
                              torch.nn.ReLU(), torch.nn.Linear(16, 2), torch.nn.Tanh()).double()
    for m in net:
        if isinstance(m, torch.nn.Linear):
            bound = 1 / m.in_features ** 0.5
            with torch.no_grad():
                m.weight.uniform_(-bound, bound, generator=g)
                m.bias.uniform_(-bound, bound, generator=g)
    scale = torch.tensor([10.0, 4.0, 3.0, 10.0, 4.0, 3.0], dtype=torch.float64)
    n_int = internal_steps(PAPER_DT, 1)
    h = PAPER_DT / n_int

    def roads(seeds):
        return torch.tensor(np.stack([paper_iso_road("E", np.random.default_rng(s)).height
                                      for s in seeds]))

    def rollout(zr, steps, active=True):
        xb, xw = zr[:, 0].clone(), zr[:, 0].clone()
        vb = vw = vr = pvb = pvw = pvr = torch.zeros(zr.shape[0], dtype=torch.float64)
        sv = sa = 0.0
        for k in range(steps):
            obs = torch.stack([vb, vw, vr, pvb, pvw, pvr], 1)
            a = net(obs * scale) if active else torch.zeros_like(obs[:, :2])
            c = P.c_b + torch.where(a[:, 0] > 0, P.c_a_max * a[:, 0], -P.c_a_min * a[:, 0])
            kk = P.k_b + torch.where(a[:, 1] > 0, P.k_a_max * a[:, 1], -P.k_a_min * a[:, 1])
            xr = zr[:, k]

            # The model's own equations and RK4 (vehicle.quarter_car), on torch tensors.
            sa = sa + derivative(xb, xw, vb, vw, kk, c, 0.0, P.m_b, P.m_w, P.k_w,
                                 P.c_w)[2].abs().mean()
            sv = sv + vb.abs().mean()
            s0, old_vb = (xb, xw, vb, vw), vb
            for _ in range(n_int):
                s0 = rk4(*s0, h, kk, c, P.k_w * xr, P.m_b, P.m_w, P.k_w, P.c_w)
            pvb, pvw, pvr = old_vb, vw, vr
            xb, xw, vb, vw = s0
            vr = (zr[:, k + 1] - xr) / PAPER_DT
        return sv / steps, sa / steps

    ev = roads(evaluation_seeds(50))
    with torch.no_grad():
        pv, pa = rollout(ev, 1000, active=False)
    opt = torch.optim.Adam(net.parameters(), lr=1e-2)
    t0 = time.perf_counter()
    for it in range(iters):
        v, a = rollout(roads(range(16 * it, 16 * it + 16)), horizon)
        loss = v / pv + lam * a / pa
        opt.zero_grad()
        loss.backward()
        opt.step()
    with torch.no_grad():
        v, a = rollout(ev, 1000)
    res = {"lambda": lam, "iterations": iters, "velocity_pct": float(100 * (v / pv - 1)),
           "acceleration_pct": float(100 * (a / pa - 1)), "time_s": time.perf_counter() - t0}
    print(f"frontier λ = {lam:g}, {iters} iterations: Δv {res['velocity_pct']:+.2f} %, "
          f"Δa {res['acceleration_pct']:+.2f} % ({res['time_s']:.0f} s)", flush=True)
    return res


def _summary(rows: list[dict], key: str) -> str:
    vals = [r[key] for r in rows if r[key] is not None]
    if not vals:
        return "never"
    med = statistics.median(vals)
    return f"{med:.2f} ({min(vals):.2f} … {max(vals):.2f})" + (
        "" if len(vals) == len(rows) else f", {len(vals)}/{len(rows)} seeds")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    p.add_argument("--paper-episodes", type=int, default=4)
    p.add_argument("--skip-fast", action="store_true")
    p.add_argument("--skip-paper", action="store_true")
    p.add_argument("--skip-parts", action="store_true")
    p.add_argument("--frontier", type=float, nargs="*", default=None, metavar="LAMBDA",
                   help="also run the direct policy search for these weights on |ẍ_b| "
                        "(slow: ~2 s per iteration)")
    p.add_argument("--frontier-iters", type=int, default=200)
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override a fast-preset field (as `suspensionlab train --set`)")
    p.add_argument("--json", default=None, help="also write all numbers to this JSON file")
    args = p.parse_args()
    import ast

    overrides = {}
    for item in args.set:
        k, _, v = item.partition("=")
        try:
            overrides[k] = ast.literal_eval(v)
        except (ValueError, SyntaxError):
            overrides[k] = v
    print(f"machine: {platform.platform()}, {platform.processor() or platform.machine()}")
    report: dict = {"machine": platform.platform(), "date": time.strftime("%Y-%m-%d")}
    if not args.skip_parts:
        report["parts"] = bench_parts()
    if not args.skip_paper:
        report["paper"] = bench_paper(args.paper_episodes)
    if not args.skip_fast:
        rows = bench_fast(args.seeds, overrides)
        report["fast"] = rows
        print("\n| fast preset, median (min … max) over seeds | value |\n|---|---|")
        for key, label in [("wall_s", "run wall-clock [s]"), ("cpu_s", "run CPU time [s]"),
                           ("eval_velocity", "mean |ẋ_b| vs passive, 50 eval roads [%]"),
                           ("eval_acceleration", "mean |ẍ_b| vs passive, 50 eval roads [%]"),
                           ("t_claims_s", "wall-clock to both seed claims [s]"),
                           ("t_authors_s", "wall-clock to beat the authors' actor [s]"),
                           ("env_steps_per_s", "env-steps/s"),
                           ("grad_steps_per_s", "gradient steps/s")]:
            print(f"| {label} | {_summary(rows, key)} |")
    if args.frontier is not None:
        report["frontier"] = [bench_frontier(lam, args.frontier_iters)
                              for lam in (args.frontier or [0.0, 1.0])]
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
