"""Train our DDPG (the fast preset, made small) and export the best actor.

The ``.safetensors`` policy file holds the actor's weights and how it was made
(metadata, no pickled code); `load_policy` reads it back as a numpy `MLPPolicy`
that needs no torch, and every command takes its path:
``suspensionlab evaluate --controller PATH``, ``suspensionlab compare --controllers
passive,PATH``. Then the same policy goes to ONNX (``suspensionlab export``'s
library function, checked against numpy with onnxruntime), for deployment.

    python examples/train_ddpg_export.py [--quick] [--out DIR] [--seed S]

Defaults: 8 rounds of 8 envs × 1000 steps (under a minute on 2 cores);
``--quick``: 2 rounds of 4 envs × 200 steps. The full fast preset is
``suspensionlab train --preset fast`` (about 72 s to −35.9 % / −15.0 % on ISO E).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from suspensionlab import evaluate, load_policy
from suspensionlab.agents.ddpg import Trainer, preset


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2 rounds of 4 envs x 200 steps")
    ap.add_argument("--out", type=Path, help="run folder (default: a temporary one)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)

    if args.quick:
        config = preset("fast", seed=args.seed, episodes=2, envs=4, steps=200,
                        batch_size=256, learning_starts=256, validation_roads=2,
                        noise_schedule=((1, 0.5),))
    else:
        config = preset("fast", seed=args.seed, episodes=8, envs=8, validation_roads=5,
                        noise_schedule=((1, 0.5), (3, 0.3), (5, 0.15), (7, 0.05)))
    run_dir = args.out or Path(tempfile.mkdtemp(prefix="suspensionlab-ddpg-"))
    # The run folder gets config.json, checkpoint.pt, log.csv, TensorBoard scalars,
    # best_policy.safetensors and the reward curve; `Trainer.resume(run_dir)` continues it.
    print(f"training DDPG ({config.episodes} rounds of {config.envs} envs × {config.steps} "
          f"steps) in {run_dir} (progress on stderr)", flush=True)
    trainer = Trainer(config, run_dir=run_dir, progress=True, tensorboard=False)
    result = trainer.train()
    print(f"{result.episodes} rounds, {result.env_steps} env steps, {result.grad_steps} "
          f"gradient steps in {result.wall_s:.1f} s; best round {result.best_episode}")

    exported = result.policy.save(run_dir / "my_policy.safetensors",
                                  {"made_by": "examples/train_ddpg_export.py"})
    policy = load_policy(exported)                 # numpy forward pass, no torch needed
    k = 2 if args.quick else 10
    print(f"evaluating the exported policy on the paper protocol, K = {k}", flush=True)
    iso_e = evaluate(policy, protocol="paper", k=k, progress=True)["iso_E"]
    print(f"policy file {exported}")
    print(f"ISO E: {iso_e.change['mean_abs_v_b']:+.2f} % mean |ẋ_b|, "
          f"{iso_e.change['mean_abs_a_b']:+.2f} % mean |ẍ_b| vs passive")

    try:                                           # the `export` extra: onnx, onnxruntime
        from suspensionlab.export.bundle import export_policy

        print("exporting to ONNX and checking it against numpy", flush=True)

        onnx = export_policy(str(exported), "onnx", run_dir / "onnx", name="my_policy")
    except ImportError as exc:
        print(f"ONNX export skipped ({exc}); pip install 'suspensionlab[export]'")
        return
    print(f"ONNX: {', '.join(sorted(p.name for p in onnx.files.values()))} "
          f"(matches numpy: {onnx.passed})")
    if not onnx.passed:
        raise SystemExit("the ONNX export does not match the numpy policy")


if __name__ == "__main__":
    main()
