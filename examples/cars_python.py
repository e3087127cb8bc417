"""The half and the full car from Python: simulate, evaluate, compare and train.

Every function that takes a vehicle takes a `VehicleModel` or its command-line name
("quarter", "half", "full"); docs/guide/cars.md explains each step.

    python examples/cars_python.py [--quick] [--vehicle half|full] [--seed S]

Defaults: the standard protocol at K = 2 and a DDPG run of 4 rounds of 4 envs × 1000
steps (a few minutes on 2 cores); ``--quick``: the paper protocol at K = 1 and 1 round of
2 envs × 100 steps (under a minute).
"""

from __future__ import annotations

import argparse
import tempfile

import numpy as np

from suspensionlab.agents.ddpg import Trainer, preset
from suspensionlab.controllers import make_controller
from suspensionlab.evaluation import evaluate
from suspensionlab.evaluation.compare import compare
from suspensionlab.evaluation.metrics import metrics
from suspensionlab.roads.two_track import iso8608_two_track
from suspensionlab.rollout.simulate import simulate
from suspensionlab.vehicle.registry import make_vehicle


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="paper protocol, K = 1, tiny run")
    ap.add_argument("--vehicle", choices=("half", "full"), default="half")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    car = make_vehicle(args.vehicle)
    print(f"the {car.name} car: {car.n_corners} corners, {car.n_actuators} settings",
          flush=True)

    road = iso8608_two_track("C", 150.0, np.random.default_rng(args.seed), track=1.5)
    print("simulating passive, skyhook and LQR on ISO C at 20 m/s (the first run compiles "
          f"the {car.name} car's kernel, once: up to a minute)", flush=True)
    for name in ("passive", "skyhook", "lqr"):
        rec = simulate(car, road, make_controller(name, vehicle=car), steps=300,
                       speed=20.0, substeps=10)
        print(f"  {name:8s} on ISO C at 20 m/s: RMS heave acceleration "
              f"{metrics(rec, car)['rms_a_b']:.3f} m/s² (true time)", flush=True)

    protocol, k = ("paper", 1) if args.quick else ("standard", 2)
    scenario = "iso_E" if args.quick else "iso_E@20"
    print(f"evaluating LQR on the {protocol} protocol, K = {k}", flush=True)
    lqr = evaluate(make_controller("lqr", vehicle=car), protocol, k=k, vehicle=car,
                   progress=True)[scenario]
    print(f"  LQR on {scenario}: {lqr.change['wk_rms_a_seat']:+.1f} % seat a_w, "
          f"{lqr.change['rms_deflection']:+.1f} % RMS deflection vs passive", flush=True)
    print(f"comparing skyhook and modal-skyhook on the {protocol} protocol", flush=True)
    table = compare(["skyhook", "modal-skyhook"], protocol, k=k, vehicle=car, progress=True)
    for row in table.rows:
        print(f"  {row.name:14s} on {scenario}: "
              f"{row.change[scenario]['wk_rms_a_seat']:+.1f} % seat a_w", flush=True)

    rounds, envs, steps = (1, 2, 100) if args.quick else (4, 4, 1000)
    print(f"training DDPG ({rounds} rounds of {envs} envs x {steps} steps)", flush=True)
    config = preset(f"fast-{car.name}", seed=args.seed, episodes=rounds, envs=envs,
                    steps=steps, batch_size=64, learning_starts=64, validation_roads=1,
                    noise_schedule=((1, 0.5),))
    run = Trainer(config, run_dir=tempfile.mkdtemp(prefix="suspensionlab-cars-"),
                  progress=True, tensorboard=False).train()
    print(f"  {run.env_steps} env steps; policy for the {run.policy.vehicle} car")


if __name__ == "__main__":
    main()
