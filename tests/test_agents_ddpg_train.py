"""Tiny runs through the whole loop and the CLI: files, determinism, exact resume, SIGKILL."""

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch

from suspensionlab.agents.ddpg.checkpoint import load_checkpoint
from suspensionlab.agents.ddpg.logging import read_csv
from suspensionlab.agents.ddpg.presets import DDPGConfig, preset
from suspensionlab.agents.ddpg.trainer import Trainer
from suspensionlab.cli import main
from suspensionlab.controllers.policy import load_policy_file

TINY = {"episodes": 3, "steps": 100, "buffer_size": 1000, "batch_size": 64,
        "learning_starts": 64, "validate_every": 1, "checkpoint_every": 1,
        "validation_roads": 2}
TINY_ARGS = ["--episodes", "3", "--steps", "100", "--no-progress",
             *[x for k in ("buffer_size", "batch_size", "learning_starts", "validate_every",
                           "checkpoint_every", "validation_roads")
               for x in ("--set", f"{k}={TINY[k]}")]]


def _weights(trainer):
    return {k: v.clone() for k, v in trainer.agent.state_dict()["actor"].items()} | {
        f"critic.{k}": v.clone() for k, v in trainer.agent.state_dict()["critic"].items()}


def _same(a, b):
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_cli_tiny_run_writes_files_that_load_back(tmp_path, capsys):
    run = tmp_path / "run"
    assert main(["train", "--preset", "paper", "--seed", "1", "--out", str(run), *TINY_ARGS,
                 "--export", str(tmp_path / "export")]) == 0
    out = capsys.readouterr().out
    assert "3 episodes" in out and "best actor: episode" in out
    wrote = [ln.split()[1] for ln in out.splitlines() if ln.startswith("wrote ")]
    assert out.rstrip().splitlines()[-len(wrote):] == [f"wrote {w}" for w in wrote]  # at the end
    assert {Path(w).relative_to(tmp_path).as_posix() for w in wrote} == {
        f"run/{n}" for n in ("best_policy.safetensors", "checkpoint.pt", "checkpoint.prev.pt",
                             "config.json", "log.csv", "reward_curve.png", "summary.json",
                             "tb")} | {
        "export/pretrained.json", "export/pretrained.safetensors"}
    config = DDPGConfig.from_dict(json.loads((run / "config.json").read_text()))
    assert config == preset("paper", seed=1, **TINY)
    rows = read_csv(run / "log.csv")
    assert [r["episode"] for r in rows] == [1, 2, 3]
    assert [r["env_steps"] for r in rows] == [100, 200, 300]
    # the buffer holds a batch after 64 steps: 37 gradient steps in episode 1, then 100 each
    assert [r["grad_steps"] for r in rows] == [37, 137, 237]
    assert all(r["val_velocity"] is not None and r["return_mean"] < 0 for r in rows)
    state = load_checkpoint(run / "checkpoint.pt")
    assert state["episode"] == 3 and state["replay"]["size"] == 300
    policy = load_policy_file(run / "best_policy.safetensors")
    assert policy.act(np.zeros((1, 6))).shape == (1, 2)
    assert (run / "reward_curve.png").stat().st_size > 10_000
    assert list((run / "tb").glob("events.out.tfevents.*"))
    summary = json.loads((run / "summary.json").read_text())
    assert summary["episodes"] == 3 and summary["stopped_by"] == "episodes"
    sha = hashlib.sha256((run / "best_policy.safetensors").read_bytes()).hexdigest()
    assert summary["best_policy_sha256"] == sha                 # the pair belongs together
    assert not [p.name for p in run.iterdir() if p.name.startswith(".best_policy.")]
    info = json.loads((tmp_path / "export" / "pretrained.json").read_text())
    sha = hashlib.sha256((tmp_path / "export" / "pretrained.safetensors").read_bytes())
    assert info["policy_sha256"] == sha.hexdigest()
    assert info["command"].startswith("suspensionlab train --preset paper --seed 1")
    assert info["evaluation"]["roads"] == 50 and info["best_episode"] == summary["best_episode"]
    shipped = load_policy_file(tmp_path / "export" / "pretrained.safetensors")
    np.testing.assert_array_equal(shipped.weights[0], policy.weights[0])


def test_same_seed_same_weights_other_seed_differs():
    a = Trainer(preset("paper", seed=5, **TINY), progress=False)
    a.train()
    b = Trainer(preset("paper", seed=5, **TINY), progress=False)
    b.train()
    assert _same(_weights(a), _weights(b))
    assert [r["return_mean"] for r in a.rows] == [r["return_mean"] for r in b.rows]
    c = Trainer(preset("paper", seed=6, episodes=1, steps=100, validation_roads=2),
                progress=False)
    c.train()
    assert a.rows[0]["return_mean"] != c.rows[0]["return_mean"]    # other roads and noise


@pytest.mark.parametrize("noise", ["gaussian", "ou"])
def test_resume_continues_exactly(tmp_path, noise):
    cfg = preset("paper", seed=2, noise=noise, envs=2, **TINY)
    straight = Trainer(cfg, tmp_path / "a", progress=False, tensorboard=False)
    straight.train()
    part = Trainer(cfg.__class__(**{**cfg.__dict__, "episodes": 2}), tmp_path / "b",
                   progress=False, tensorboard=False)
    part.train()
    resumed = Trainer.resume(tmp_path / "b", episodes=3, progress=False, tensorboard=False)
    assert resumed.episode == 2
    resumed.train()
    assert _same(_weights(straight), _weights(resumed))
    strip = [{k: v for k, v in r.items() if k != "wall_s"} for r in straight.rows]
    assert strip == [{k: v for k, v in r.items() if k != "wall_s"} for r in resumed.rows]
    assert [r["episode"] for r in read_csv(tmp_path / "b" / "log.csv")] == [1, 2, 3]


def test_killed_run_resumes_to_valid_checkpoints(tmp_path):
    run = tmp_path / "run"
    args = ["--preset", "paper", "--seed", "3", "--out", str(run), "--episodes", "40",
            "--steps", "100", "--no-progress", "--set", "buffer_size=2000", "--set",
            "batch_size=32", "--set", "learning_starts=32", "--set", "checkpoint_every=1",
            "--set", "validate_every=5", "--set", "validation_roads=2"]
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parent.parent / "src")}
    log = tmp_path / "stderr.txt"                     # a file: a full pipe would stall the run
    with open(log, "wb") as err:
        proc = subprocess.Popen([sys.executable, "-m", "suspensionlab.cli", "train", *args],
                                stdout=subprocess.DEVNULL, stderr=err, env=env)
    ckpt = run / "checkpoint.pt"
    # The kill waits for the event (episode 3 checkpointed), not for a time; the deadline only
    # stops a hung run, so it is generous: a child on a cold numba cache compiles its kernels
    # first (tens of CPU-s), on a loaded machine several times that in wall-clock.
    deadline = time.monotonic() + 900
    try:
        while proc.poll() is None:
            if ckpt.exists() and load_checkpoint(ckpt)["episode"] >= 3:
                break
            assert time.monotonic() < deadline, "no checkpoint of episode 3 in 900 s"
            time.sleep(0.05)
        assert proc.poll() is None, log.read_text()[-3000:]
        proc.send_signal(signal.SIGKILL)              # no chance to clean up
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    killed_at = load_checkpoint(ckpt)["episode"]      # whatever was last written is whole
    assert 3 <= killed_at < 40
    rows = read_csv(run / "log.csv")
    assert rows[-1]["episode"] >= killed_at
    assert main(["train", "--resume", str(run), "--episodes", str(killed_at + 2),
                 "--no-progress"]) == 0
    state = load_checkpoint(ckpt)
    assert state["episode"] == killed_at + 2
    assert [r["episode"] for r in read_csv(run / "log.csv")] == list(range(1, killed_at + 3))
    assert load_policy_file(run / "best_policy.safetensors").act(np.zeros((2, 6))).shape == (2, 2)


def test_bad_input_exits_2(tmp_path, capsys):
    run = tmp_path / "run"
    assert main(["train", "--out", str(run), "--episodes", "1", "--steps", "10",
                 "--no-progress", "--set", "learning_starts=5", "--set",
                 "validation_roads=1"]) == 0
    capsys.readouterr()
    cases = [
        (["--out", str(run)], "holds a run already"),
        (["--resume", str(run), "--preset", "fast"], "--resume"),
        (["--resume", str(tmp_path)], "no config.json"),
        (["--out", str(tmp_path / "x"), "--set", "nonsense=1"], "--set"),
        (["--out", str(tmp_path / "y"), "--set", "gamma=1.5"], "gamma"),
        (["--out", str(tmp_path / "z"), "--episodes", "0"], "episodes"),
    ]
    for argv, needle in cases:
        assert main(["train", *argv, "--no-progress"]) == 2, argv
        err = capsys.readouterr().err
        assert needle in err and "Traceback" not in err, (argv, err)
    ckpt = run / "checkpoint.pt"
    ckpt.write_bytes(ckpt.read_bytes()[:1000])        # a truncated checkpoint
    assert main(["train", "--resume", str(run), "--no-progress"]) == 2
    assert "truncated or corrupt" in capsys.readouterr().err


def test_time_budget_stops_after_the_episode(tmp_path):
    cfg = preset("paper", seed=0, minutes=1e-6, **TINY)
    result = Trainer(cfg, tmp_path / "run", progress=False, tensorboard=False).train()
    assert result.stopped_by == "minutes" and result.episodes == 1
    assert load_checkpoint(tmp_path / "run" / "checkpoint.pt")["episode"] == 1
    assert result.best_episode == 1                   # the last episode is always validated


def test_terminated_envs_stop_storing(monkeypatch):
    import gymnasium as gym

    from suspensionlab.agents.ddpg import trainer as trainer_mod

    def make_env(config):                             # the ISO env with a tiny stroke
        return gym.make_vec("suspensionlab/QuarterCar-v0", num_envs=config.envs,
                            max_steps=config.steps, stroke=0.04)

    monkeypatch.setattr(trainer_mod, "make_env", make_env)
    cfg = preset("paper", seed=0, envs=6, **{**TINY, "episodes": 1, "steps": 200})
    t = Trainer(cfg, progress=False)
    t.train()
    terminated = int(t.buffer.data[:t.buffer.size, -1].sum())
    assert 0 < terminated < 6                         # some envs hit the stroke, some did not
    # one stored transition per live step, none after an env's terminal step
    assert t.buffer.size == t.env_steps < 6 * 200
    assert t.env_steps >= (6 - terminated) * 200


@pytest.mark.parametrize("ups", [0.25, 0.5, 2.0])
def test_fractional_updates_per_step_take_that_many_gradient_steps(ups):
    """updates_per_step = u takes floor(u·(stored vector steps)) gradient steps in total,
    counted once the buffer holds learning_starts transitions."""
    cfg = preset("paper", **{**TINY, "episodes": 1, "updates_per_step": ups,
                             "validate_every": 100})
    trainer = Trainer(cfg, None, progress=False, tensorboard=False)
    result = trainer.train()
    # One env (paper preset), 100 steps; learning starts once 64 are stored: the steps
    # from the 64th on each add u credit.
    eligible = cfg.steps - cfg.learning_starts + 1
    assert result.grad_steps == int(np.floor(ups * eligible + 1e-9))


def test_fast_preset_one_round_runs_on_the_vector_env():
    cfg = preset("fast", episodes=1, steps=50, envs=4, buffer_size=1000, batch_size=32,
                 learning_starts=32, validate_every=1, validation_roads=2, minutes=None)
    trainer = Trainer(cfg, None, progress=False, tensorboard=False)
    result = trainer.train()
    assert result.episodes == 1 and result.env_steps == 4 * 50
    assert result.grad_steps > 0 and np.isfinite(result.best_score)
    assert trainer.env.num_envs == 4


@pytest.mark.parametrize("name, obs, act", [("fast-half", 12, 4), ("fast-full", 24, 8)])
def test_the_trainer_trains_on_the_half_and_full_car(name, obs, act, tmp_path):
    """Observation and action sizes come from the env; the policy file says its vehicle and
    loads back to drive that vehicle."""
    from suspensionlab.controllers.policy import load_policy
    from suspensionlab.roads import road_from_spec
    from suspensionlab.rollout import simulate
    from suspensionlab.vehicle.registry import make_vehicle

    cfg = preset(name, episodes=1, steps=40, envs=4, buffer_size=1000, batch_size=32,
                 learning_starts=32, validate_every=1, validation_roads=2, minutes=None)
    trainer = Trainer(cfg, None, progress=False, tensorboard=False)
    assert (trainer.obs_dim, trainer.action_dim) == (obs, act)
    assert len(trainer.obs_scale) == obs
    result = trainer.train()
    assert result.grad_steps > 0 and np.isfinite(result.best_score)
    path = result.policy.save(tmp_path / "p.safetensors")
    policy = load_policy(path)
    assert policy.vehicle == name.split("-")[1]
    vehicle = make_vehicle(policy.vehicle)
    road = road_from_spec("iso:C", np.random.default_rng(0), length=60.0)
    rec = simulate(vehicle, road, policy, steps=50, speed=20.0, substeps=2)
    assert rec.c_a.shape == (1, 50, act // 2)
