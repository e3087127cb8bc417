"""The envs' batch: the one closed loop (`rollout.Rollout`) plus episode drawing.

`SuspensionEnv` is this batch with n = 1 and `SuspensionVectorEnv` with
n = num_envs, so a single env, each sub-env of a vector env and `simulate`
run the same arithmetic. Here only what is the env's own: drawing each
episode's road and speed from the env's Generators, and float32 observations.

The drawn roads go to the rollout on their own grids (`Rollout.reset_held`), and the
rollout holds `ROAD_CHUNK` road rows per env, refilled as the episode goes on: a reset of
4096 ISO envs (one- or two-track) makes no `RoadProfile` and samples only the first 1024
rows of each road. Roads given in the reset options are sampled whole (`sample_roads`).
"""

from __future__ import annotations

import math

import numpy as np

from ..roads.profile import RoadProfile
from ..rollout import observations
from ..rollout.engine import NON_FINITE, STROKE, Rollout, sample_roads
from ..vehicle.spread import spread_fields
from .config import EnvConfig
from .episode_roads import draw_episode_grids, draw_episodes

ROAD_CHUNK = 1024
"""Road rows the rollout holds per env (about 100 control steps of the ISO env)."""


def info_keys(model) -> tuple[str, ...]:
    """The per-step info entries: every named output of the model (`VehicleModel.outputs`),
    at the start of the step with the step's action applied."""
    return tuple(model.output_units)

SPREAD_INFO = ("m_b", "k_w", "c_b")
"""Reset info of a quarter-car env with a parameter spread: the episode's drawn parameters
(a car's: every field the spread scales, `vehicle.spread.spread_fields`)."""


def spread_info(params) -> tuple[str, ...]:
    """The drawn parameters a spread reports at reset for a vehicle's parameters."""
    return tuple(k for names in spread_fields(params) for k in names)

__all__ = ["NON_FINITE", "SPREAD_INFO", "STROKE", "EnvBatch", "info_keys"]


class EnvBatch:
    """n envs of one config over one `Rollout` (no Gymnasium API; see the two env classes)."""

    def __init__(self, config: EnvConfig, n: int) -> None:
        self.config = config
        self.n = n
        self.model = config.vehicle
        self.info_keys = info_keys(self.model)
        n_ahead = observations.preview_length(config.observation)
        look = config.preview.horizon(n_ahead, config.dt, config.speed_range[0])
        self.ahead_steps = int(math.ceil(look / config.dt - 1e-9))
        """Control steps of road the preview sees beyond the episode (the roads cover them)."""
        self.loop = Rollout(self.model, n, config.dt, config.max_steps, config.substeps,
                            config.observation, config.reward, config.stroke,
                            actuator=config.actuator, preview=config.preview,
                            road_chunk=ROAD_CHUNK, sensors=config.sensors)

    def reset(self, idx: np.ndarray, rngs: list[np.random.Generator],
              roads: list[RoadProfile | None] | None = None,
              speeds: list[float | None] | None = None
              ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Start new episodes for envs `idx` on roads and speeds drawn from `rngs` (one
        Generator per env) unless given, and with a parameter spread the car's parameters
        (after the road and the preview noise, from the same Generators). Returns the first
        observations (len(idx), d) float32 and {"speed": [m/s]}, with a spread also the
        drawn "m_b" [kg], "k_w" [N/m] and "c_b" [N·s/m], each (len(idx),)."""
        idx = np.asarray(idx, dtype=np.intp)
        c, loop = self.config, self.loop
        sensor = loop.preview is not None        # the preview sensor reads the road profiles
        if sensor:
            road_list, speed = draw_episodes(c, rngs, self.ahead_steps, roads, speeds)
            grids = []
        else:
            road_list, speed, grids = draw_episode_grids(c, rngs, self.ahead_steps, roads,
                                                         speeds)
        noise_rngs = None
        if sensor and c.preview.noise > 0:
            # Each episode's preview noise from the env's own Generator (drawn only if noisy).
            noise_rngs = [np.random.default_rng(r.integers(2**63)) for r in rngs]
        info: dict[str, np.ndarray] = {"speed": speed}
        if c.spread is not None:
            cars = [c.spread.draw(c.params, rng) for rng in rngs]
            loop.set_params(idx, cars)
            info.update({name: np.array([getattr(p, name) for p in cars])
                         for name in spread_info(c.params)})
        if sensor:
            heights = sample_roads(road_list, speed, self.model, c.dt / c.substeps,
                                   loop.n_road)
            obs = loop.reset(idx, heights, road_list, speed, noise_rngs, sensor_rngs=rngs)
            return obs.astype(np.float32), info
        for g in grids:
            if not loop.roads.fits(g.dx):          # a second grid step: sample it whole
                x = g.dx * np.arange(g.z.shape[-1])
                for k, i in enumerate(g.envs):
                    road_list[i] = g.road(k, x)
                continue
            pos = np.asarray(g.envs, dtype=np.intp)
            loop.roads.set_grid(idx[pos], g.z, g.dx, speed[pos])
        rest = [i for i, r in enumerate(road_list) if r is not None]
        if rest:
            heights = sample_roads([road_list[i] for i in rest], speed[rest], self.model,
                                   c.dt / c.substeps, loop.n_road)
            loop.roads.set_sampled(idx[rest], heights)
        # Sensor noise: each env's episode draws from its own generator (only if noisy).
        return loop.reset_held(idx, sensor_rngs=rngs).astype(np.float32), info

    def observe(self, idx: np.ndarray | None = None) -> np.ndarray:
        """The observation of envs `idx` (all if None), float32 (k, d)."""
        return self.loop.observe(idx).astype(np.float32)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                                dict[str, np.ndarray], np.ndarray | None]:
        """Advance every env by one control step: (obs float32, reward, terminated, truncated,
        info, reasons), see `rollout.engine.StepResult`."""
        r = self.loop.step(action)
        return (r.obs.astype(np.float32), r.reward, r.terminated, r.truncated, r.outputs,
                r.reasons)
