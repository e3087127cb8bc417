"""The DDPG training loop over the batched quarter-car vector env, with resume.

One trainer *episode* is a round of `envs` parallel episodes: every env is
reset on a fresh road drawn from the trainer's own road stream
(``SeedSequence([seed, 1])``, disjoint by construction from the validation
and evaluation roads, which come from ``default_rng(seed)`` with the
`seeds` module's seeds), then stepped until all have ended (the time limit,
or a physical failure). Each vector step stores the live envs' transitions
(terminated = physical failure only; a time limit is not a terminal state)
and, once `learning_starts` transitions are stored, takes `updates_per_step`
gradient steps. (The env's own generators, seeded once with the run seed,
only draw the roads of its automatic resets after a failure, whose
transitions are never stored.)

A run folder holds::

    config.json              the resolved DDPGConfig
    checkpoint.pt            the last checkpoint (`checkpoint` module)
    checkpoint.prev.pt       the one before it, the fallback if the last is damaged
    .lock                    while a process writes the run (`common.lock.RunLock`)
    log.csv                  one row per episode (`logging.COLUMNS`)
    tb/                      TensorBoard scalars
    best_policy.safetensors  the best validated actor as an `MLPPolicy` file
    reward_curve.png         the seed's Fig. 3, return per episode (drawn by `train`)
    summary.json             how the run ended, the best episode and its score, the
                             best policy file's sha256: written with it as one pair
                             (`best`), present only once the run has ended

Resume restores the networks, both Adam states, the replay buffer (unless
``save_replay=False``: then it restarts empty), the noise state, the torch
generator and the road stream, the step counters, the best actor and the log
rows, so a resumed run continues exactly as the uninterrupted one would.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

from ... import envs as _envs  # noqa: F401  (registers the env ids)
from ...common.files import atomic_write_bytes
from ...common.lock import RunLock
from ...common.validation import InputError, require
from ...controllers.policy import MLPPolicy
from ...envs.episode_roads import draw_episodes
from ...roads.seeds import validation_seeds
from ...rollout import observations
from .. import run_folder
from . import best as best_files
from . import checkpoint as ckpt
from .best import BEST_POLICY_FILE, SUMMARY_FILE
from .logging import TensorBoardLog, TrainBar, write_csv
from .networks import Actor, actor_to_policy
from .noise import make_noise, sigma_at
from .presets import DDPGConfig
from .replay import ReplayBuffer
from .update import DDPG
from .validation import road_set, score

ROAD_STREAM = 1
"""Second word of the training roads' SeedSequence([seed, ROAD_STREAM])."""
RUN = run_folder.DDPG
"""This trainer's run folder (`agents.run_folder`)."""
CONFIG_FILE = RUN.config_file
CHECKPOINT_FILE = run_folder.CHECKPOINT_FILE
LOG_FILE = "log.csv"
TB_DIR = "tb"
CURVE_FILE = "reward_curve.png"


RUN_FILES = (CONFIG_FILE, CHECKPOINT_FILE, ckpt.previous_path(CHECKPOINT_FILE).name, LOG_FILE,
             BEST_POLICY_FILE, CURVE_FILE, SUMMARY_FILE)
"""The files the trainer writes in a run folder (their temp files are its own to remove)."""


def _metrics(value) -> dict:
    if not (isinstance(value, dict) and all(isinstance(k, str) for k in value)):
        raise TypeError("not a dict of name → number")
    return {k: ckpt.number(v) for k, v in value.items()}


def _rows(value) -> list[dict]:
    rows = ckpt.json_of(list)(value)
    if not all(isinstance(r, dict) for r in rows):
        raise TypeError("a row is not a JSON object")
    return rows


@dataclass(frozen=True)
class TrainResult:
    """How a `Trainer.train` call ended."""

    run_dir: Path | None
    """The run folder (None for an in-memory run)."""
    episodes: int
    """Trainer episodes done in total."""
    env_steps: int
    """Transitions collected in total."""
    grad_steps: int
    """Gradient steps taken in total."""
    wall_s: float
    """Cumulative wall-clock of the run, over resumes [s]."""
    stopped_by: str
    """"episodes" (all done) or "minutes" (the time budget)."""
    best_episode: int
    """Episode of the best validated actor."""
    best_score: float
    """Its validation score (`validation.score`, higher is better)."""
    best_metrics: dict
    """Its validation % changes against passive, {"velocity", "acceleration"}."""
    policy: MLPPolicy
    """The best actor as a numpy policy."""
    rows: list
    """The log rows."""


def block_scale(obs_scale, observation: str, n_states: int, n_corners: int):
    """The per-component observation scale: `obs_scale` as is if it has a value per
    component, else one value per block of the observation set (`rollout.observations`
    layout: the presets' six for ``paper``, a seventh for the preview block of
    ``preview:N``), each applied to every column of its block (every corner's, the N
    samples ahead)."""
    blocks = observations.layout(observation, n_states, n_corners)
    dim = max(s.stop for s in blocks.values())
    if obs_scale is None or len(obs_scale) == dim:
        return obs_scale
    require(len(obs_scale) == len(blocks), "obs_scale", list(obs_scale),
            f"{dim} values, or one per block of {observation!r} ({len(blocks)}: "
            f"{', '.join(blocks)})")
    return tuple(float(v) for v, s in zip(obs_scale, blocks.values(), strict=True)
                 for _ in range(s.stop - s.start))


def make_env(config: DDPGConfig):
    """The vector env of a config: `gymnasium.make_vec(env_id, num_envs=envs, ...)`."""
    try:
        return gym.make_vec(config.env_id, num_envs=config.envs, max_steps=config.steps,
                            reward=config.reward_config, observation=config.observation,
                            **config.env)
    except gym.error.Error as exc:
        raise InputError(f"env_id = {config.env_id!r}: {exc}") from exc


class Trainer:
    """Train a DDPG agent; optionally write a run folder and resume from it.

    Parameters
    ----------
    config : DDPGConfig
    run_dir : path, optional
        Where to write the run (nothing is written if None).
    progress : bool
        Show a progress bar (`logging.TrainBar`: episodes, or time with a budget).
    tensorboard : bool
        Write TensorBoard scalars (needs a run_dir).

    Notes
    -----
    Sets ``torch.set_num_threads(config.torch_threads)`` for the process.
    """

    clock = staticmethod(time.perf_counter)
    """The clock of `wall_s` and of the `minutes` budget [s] (a subclass may count process
    CPU time instead, as the sweep's ``clock = "cpu"`` does)."""

    def __init__(self, config: DDPGConfig, run_dir: str | Path | None = None,
                 progress: bool = True, tensorboard: bool = True) -> None:
        self.config = config
        self.run_dir = None if run_dir is None else Path(run_dir)
        self.progress = progress
        self.tensorboard = tensorboard and self.run_dir is not None
        run_folder.use_threads(config.torch_threads)
        self.env = make_env(config)
        self.env_config = self.env.unwrapped.config
        self.obs_dim = int(self.env.single_observation_space.shape[0])
        self.action_dim = int(self.env.single_action_space.shape[0])     # 2 per corner
        vehicle = self.env_config.vehicle
        self.obs_scale = block_scale(config.obs_scale, config.observation, vehicle.n_states,
                                     vehicle.n_corners)
        self.generator = torch.Generator().manual_seed(config.seed)
        self.road_rng = np.random.Generator(np.random.PCG64(
            np.random.SeedSequence([config.seed, ROAD_STREAM])))
        self.agent = DDPG(self.obs_dim, config.actor_hidden, config.critic_hidden,
                          self.obs_scale, config.actor_lr, config.critic_lr, config.gamma,
                          config.tau, self.generator, self.action_dim)
        self.buffer = ReplayBuffer(config.buffer_size, self.obs_dim, self.action_dim)
        self.noise = make_noise(config.noise, config.envs, self.action_dim,
                                theta=config.ou_theta, dt=self.env_config.dt)
        self.validation = road_set(self.env_config, validation_seeds(config.validation_roads))
        self.episode = 0
        self.checkpointed: int | None = None
        """Episode of the newest checkpoint this trainer wrote or resumed from (None: none)."""
        self.env_steps = 0
        self.grad_steps = 0
        self.credit = 0.0
        self.wall_s = 0.0
        self.best_score = -math.inf
        self.best_episode = 0
        self.best_metrics: dict = {}
        self.best_actor: dict | None = None
        self.rows: list[dict] = []
        self._seeded = False
        self.resume_notice: str | None = None
        """Set by `resume` when it fell back to the previous checkpoint: which and why."""
        self.resume_warning: str | None = None
        """Set by `resume` when the saved torch_threads exceed this machine's cores (the
        run uses the cores there are: `common.limits.threads_warning`)."""

    # ----------------------------------------------------------------- resume
    @classmethod
    def resume(cls, run_dir: str | Path, episodes: int | None = None,
               minutes: float | None = None, progress: bool = True,
               tensorboard: bool = True) -> Trainer:
        """A trainer that continues the run in `run_dir` from its last checkpoint.

        `episodes` and `minutes` may extend the run; every other setting is the
        saved config's. Without a checkpoint (killed before the first one) the
        run restarts from episode 0 with its saved config.
        """
        run_dir = Path(run_dir)
        config = run_folder.read_config(run_dir, RUN, DDPGConfig.from_dict)
        changes = {}
        if episodes is not None:
            changes["episodes"] = episodes
        if minutes is not None:
            changes["minutes"] = minutes
        config = dataclasses.replace(config, **changes)

        def restored(state: dict) -> Trainer:
            trainer = cls(config, run_dir, progress=progress, tensorboard=tensorboard)
            trainer.load_state(state)           # a fresh trainer per file: none half-loaded
            return trainer

        trainer, notice = run_folder.resume(
            run_dir, RUN, RUN_FILES, restored,
            recover=best_files.recover,         # a kill while the pair was replaced
            sync=lambda t: t.sync_best_policy())
        if trainer is None:
            trainer = cls(config, run_dir, progress=progress, tensorboard=tensorboard)
        trainer.resume_notice = notice
        trainer.resume_warning = run_folder.threads_notice(config.torch_threads, run_dir, RUN)
        return trainer

    def state(self) -> dict:
        """Everything a checkpoint holds."""
        c = self.config
        return {"config": c.to_json(), "episode": self.episode, "env_steps": self.env_steps,
                "grad_steps": self.grad_steps, "credit": self.credit, "wall_s": self.wall_s,
                "agent": self.agent.state_dict(),
                "replay": self.buffer.state_dict() if c.save_replay else None,
                "noise": self.noise.state_dict(), "torch_rng": self.generator.get_state(),
                "road_rng": json.dumps(self.road_rng.bit_generator.state),
                "best": {"score": self.best_score, "episode": self.best_episode,
                         "metrics": dict(self.best_metrics), "actor": self.best_actor},
                "rows": json.dumps(self.rows)}

    def load_state(self, state: dict) -> None:
        """Restore from `state` (a verified checkpoint of a run with the same settings).

        Every field is checked (`checkpoint.field`): a field of the wrong type or a
        state_dict that does not fit this run's networks is an `InputError` naming it.
        """
        f = ckpt.field
        saved = f(state, "config", lambda v: DDPGConfig.from_dict(ckpt.json_of(dict)(v)),
                  "the run's config as JSON")
        mine = dataclasses.replace(self.config, episodes=saved.episodes, minutes=saved.minutes)
        require(saved == mine, "checkpoint config", "differs from this run's config",
                "the config the checkpoint was written with (only episodes and minutes may "
                "change on resume)")
        self.episode = f(state, "episode", ckpt.count, "an integer >= 0")
        self.checkpointed = self.episode
        self.env_steps = f(state, "env_steps", ckpt.count, "an integer >= 0")
        self.grad_steps = f(state, "grad_steps", ckpt.count, "an integer >= 0")
        self.credit = f(state, "credit", ckpt.number, "a number")
        self.wall_s = f(state, "wall_s", ckpt.number, "a number [s]")
        f(state, "agent", self.agent.load_state_dict, "the state_dict of this run's agent")
        if f(state, "replay", lambda v: v, "the replay buffer's state or None") is not None:
            f(state, "replay", self.buffer.load_state_dict, "this run's replay buffer state")
        f(state, "noise", self.noise.load_state_dict, "this run's noise state")
        f(state, "torch_rng", self.generator.set_state, "a torch generator state")
        road = f(state, "road_rng", ckpt.json_of(dict), "a numpy bit generator state as JSON")
        f(state, "road_rng", lambda v: setattr(self.road_rng.bit_generator, "state", road),
          "a numpy bit generator state as JSON")
        self.best_score = f(state, "best.score", ckpt.number, "a number")
        self.best_episode = f(state, "best.episode", ckpt.count, "an integer >= 0")
        self.best_metrics = f(state, "best.metrics", _metrics, "a dict of name → number")
        self.best_actor = f(state, "best.actor", self._actor_state,
                            "None or the state_dict of this run's actor")
        self.rows = f(state, "rows", _rows, "the log rows as a JSON list of objects")

    def _actor_state(self, value) -> dict | None:
        """A best-actor state_dict, checked by loading it into an actor of this run's shape."""
        value = ckpt.tensors(value)
        if value is not None:
            c = self.config
            Actor(self.obs_dim, c.actor_hidden, self.obs_scale,
                  action_dim=self.action_dim).load_state_dict(value)
        return value

    # ------------------------------------------------------------------ train
    def train(self) -> TrainResult:
        """Run episodes until `config.episodes` are done or the time budget is spent.

        With a run folder, holds its lock (`common.lock.RunLock`) throughout: a second
        writer of the same folder gets an `InputError` at once.
        """
        if self.run_dir is None:
            return self._train()
        with RunLock(self.run_dir):
            return self._train()

    def _train(self) -> TrainResult:
        c = self.config
        t_start = self.clock()
        wall0 = self.wall_s
        tb = None
        if self.run_dir is not None:
            best_files.check(self.run_dir, "run folder")
            self.run_dir.mkdir(parents=True, exist_ok=True)
            if self.episode < c.episodes:
                best_files.reopen(self.run_dir)     # a run that goes on has not ended
            atomic_write_bytes(self.run_dir / CONFIG_FILE, c.to_json().encode())
            write_csv(self.run_dir / LOG_FILE, self.rows)
            if self.tensorboard:
                tb = TensorBoardLog(self.run_dir / TB_DIR, purge_step=self.episode + 1)
        bar = TrainBar(c.episodes, self.episode, c.minutes, self.wall_s, f"train {c.preset}",
                       self.progress)
        stopped_by = "episodes"
        try:
            while self.episode < c.episodes:
                t0 = time.perf_counter()
                row = self._run_episode()
                steps = row.pop("_steps")
                self.wall_s = wall0 + self.clock() - t_start
                last = self.episode >= c.episodes
                if not last and c.minutes is not None and self.wall_s >= 60.0 * c.minutes:
                    last, stopped_by = True, "minutes"
                if self.episode % c.validate_every == 0 or last:
                    self._validate(row)
                row["best_score"], row["best_episode"] = self.best_score, self.best_episode
                self.wall_s = wall0 + self.clock() - t_start
                row["wall_s"] = self.wall_s
                self.rows.append(row)
                if self.run_dir is not None:   # the log first: never behind the checkpoint
                    write_csv(self.run_dir / LOG_FILE, self.rows)
                    if self.episode % c.checkpoint_every == 0 or last:
                        run_folder.save_checkpoint(self.run_dir, RUN, self.state())
                        self.checkpointed = self.episode
                if tb is not None:
                    tb.log(row)
                rate = steps / max(time.perf_counter() - t0, 1e-9)
                bar.update(self.episode, self.wall_s,
                           f"{rate:,.0f} env-steps/s, return {row['return_mean']:.3f}"
                           + (f", best {self.best_score:.3f}" if self.best_actor
                              is not None else ""))
                if last:
                    break
        finally:
            bar.close()
            if tb is not None:
                tb.close()
        return self._finish(stopped_by)

    def _run_episode(self) -> dict:
        """One round of `envs` episodes with exploration and learning; its log row."""
        c, n, buf, agent, g = self.config, self.config.envs, self.buffer, self.agent, \
            self.generator
        self.episode += 1
        sigma = sigma_at(c.noise_schedule, self.episode)
        roads, speeds = draw_episodes(self.env_config, [self.road_rng] * n)
        obs, _ = self.env.reset(seed=None if self._seeded else c.seed,
                                options={"road": roads, "speed": [float(v) for v in speeds]})
        self._seeded = True
        self.noise.reset()
        obs_t = torch.from_numpy(obs)
        alive = np.ones(n, dtype=bool)
        returns = np.zeros(n)
        losses: list[tuple[torch.Tensor, torch.Tensor]] = []
        steps = 0
        for _ in range(c.steps):
            with torch.no_grad():
                action = (agent.actor(obs_t) + self.noise.sample(sigma, g)).clamp_(-1.0, 1.0)
            next_obs, reward, terminated, truncated, _ = self.env.step(action.numpy())
            next_t = torch.from_numpy(next_obs)
            r_t = torch.from_numpy(reward.astype(np.float32))
            d_t = torch.from_numpy(terminated.astype(np.float32))
            if alive.all():
                buf.add(obs_t, action, r_t, next_t, d_t)
                returns += reward
                steps += n
            else:
                m = torch.from_numpy(alive)
                buf.add(obs_t[m], action[m], r_t[m], next_t[m], d_t[m])
                returns += np.where(alive, reward, 0.0)
                steps += int(alive.sum())
            alive &= ~(terminated | truncated)
            if len(buf) >= c.learning_starts:
                self.credit += c.updates_per_step
                while self.credit >= 1.0:
                    self.credit -= 1.0
                    losses.append(agent.update(*buf.sample(c.batch_size, g)))
                    self.grad_steps += 1
            obs_t = next_t
            if not alive.any():
                break
        self.env_steps += steps
        if losses:
            stacked = torch.stack([torch.stack(pair) for pair in losses])
            critic_loss, actor_loss = (float(v) for v in stacked.mean(0))
        else:
            critic_loss = actor_loss = None
        return {"episode": self.episode, "env_steps": self.env_steps,
                "grad_steps": self.grad_steps, "sigma": sigma,
                "return_mean": float(returns.mean()), "return_min": float(returns.min()),
                "return_max": float(returns.max()), "critic_loss": critic_loss,
                "actor_loss": actor_loss, "val_velocity": None, "val_acceleration": None,
                "val_score": None, "_steps": steps}

    def policy(self, name: str = "ddpg") -> MLPPolicy:
        """The current actor as a numpy policy."""
        return actor_to_policy(self.agent.actor, self.env_config.observation, name=name,
                               vehicle=self.env_config.vehicle.name)

    def _validate(self, row: dict) -> None:
        metrics = self.validation.metrics(self.policy())
        s = score(metrics, self.config.select_on)
        row.update(val_velocity=metrics["velocity"], val_acceleration=metrics["acceleration"],
                   val_score=s)
        if s > self.best_score:
            self.best_score, self.best_episode, self.best_metrics = s, self.episode, metrics
            self.best_actor = {k: v.clone() for k, v in self.agent.actor.state_dict().items()}
            if self.run_dir is not None:
                best_files.write_best(self.run_dir, self._best_bytes())

    def sync_best_policy(self) -> None:
        """Write the run folder's best policy file from the best actor of this state.

        A kill between a validation's best-policy write and the next checkpoint leaves a
        file newer than the checkpoint a resume restores; rewriting it on resume makes the
        file and the checkpoint describe the same best actor again (and a summary that
        describes another one is removed: `best.write_best`)."""
        if self.run_dir is not None and self.best_actor is not None:
            best_files.write_best(self.run_dir, self._best_bytes())

    def _best_bytes(self) -> bytes:
        """The best policy file's bytes."""
        return self.best_policy().to_bytes(self._metadata())

    def best_policy(self) -> MLPPolicy:
        """The best validated actor as a numpy policy (the current one if none yet)."""
        if self.best_actor is None:
            return self.policy("ddpg-best")
        c = self.config
        actor = Actor(self.obs_dim, c.actor_hidden, self.obs_scale, action_dim=self.action_dim)
        actor.load_state_dict(self.best_actor)
        return actor_to_policy(actor, self.env_config.observation, name="ddpg-best",
                               vehicle=self.env_config.vehicle.name)

    def _metadata(self) -> dict[str, str]:
        c = self.config
        return {"trainer": "suspensionlab.agents.ddpg", "preset": c.preset, "seed": str(c.seed),
                "episode": str(self.best_episode), "select_on": c.select_on,
                "validation_score": f"{self.best_score:.6g}",
                "validation_metrics": json.dumps(self.best_metrics), "config": c.to_json()}

    def _finish(self, stopped_by: str) -> TrainResult:
        result = TrainResult(self.run_dir, self.episode, self.env_steps, self.grad_steps,
                             self.wall_s, stopped_by, self.best_episode, self.best_score,
                             dict(self.best_metrics), self.best_policy(), list(self.rows))
        if self.run_dir is not None:
            summary = {"stopped_by": stopped_by, "episodes": self.episode,
                       "env_steps": self.env_steps, "grad_steps": self.grad_steps,
                       "wall_s": round(self.wall_s, 3), "best_episode": self.best_episode,
                       "best_score": self.best_score, "select_on": self.config.select_on,
                       "best_validation": self.best_metrics,
                       "validation_roads": self.config.validation_roads}
            best_files.write_result(self.run_dir, self._best_bytes(), summary)
        return result
