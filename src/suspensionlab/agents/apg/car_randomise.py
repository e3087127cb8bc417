"""Domain randomisation inside the car APG trainer's loss (`cars`).

Per iteration k the training roads are split into `CarAPGConfig.groups` contiguous groups
(`group_rows`); group g draws, from ``default_rng([seed, DR_STREAM, k, g])`` (an entropy
list, so never the stream of a training road, `cars.CAR_ROAD_STREAM`, or of an evaluation
road), in this order:

1. three uniforms u: the actuator lag τ = lo + (hi − lo)·u_0 [s], the actuator delay
   lo + ⌊(hi − lo + 1)·u_1⌋ [control steps] (both ends included), the sensor noise level
   lo + (hi − lo)·u_2 (σ of each measured observation column as a fraction of its passive
   RMS, `SensorModel.relative`);
2. the parameter spread (`vehicle.spread.ParameterSpread.draw`: three uniforms, the
   payload on the sprung mass and its inertias, the tyre stiffness, the damper wear), drawn
   with zero widths when no spread is set, so the draws of one seed do not depend on which
   ranges are on.

Each car i of the group reads its sensor noise from ``default_rng([seed, DR_STREAM, k, g,
i])``. The group's roads run through their own `DifferentiableRollout` of that car and
actuator (`GroupDraw.twin`), passive and with the actor: the passive reference of a road
uses the same plant draw as the actor's run on it. The objective's values of all groups
are put back in road order and the loss taken over the whole batch as without groups, so
with every range zero the loss is the nominal one (to rounding: tests pin it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...actuation import ActuatorModel, SensorModel
from ...roads.paper import PAPER_DT
from ...rollout import observations
from ...rollout.differentiable import DifferentiableRollout
from ...vehicle.registry import model_for
from ...vehicle.spread import ParameterSpread
from .car_config import CarAPGConfig

DR_STREAM = 12
"""Entropy word of the randomisation draws' stream."""


@dataclass(frozen=True, eq=False)
class GroupDraw:
    """One group's draw: its rows of the batch, actuator, sensor noise level and car."""

    rows: slice
    """The group's roads in the iteration's batch."""
    lag: float
    """Actuator lag time constant τ [s]."""
    delay: int
    """Actuator transport delay [control steps]."""
    noise: float
    """Sensor noise σ as a fraction of each measured column's passive RMS [-]."""
    params: object
    """The car's parameters (spread drawn)."""
    sensor_seeds: tuple
    """One entropy list per car of the group: its sensor noise's generator (`rngs`)."""

    def rngs(self) -> list[np.random.Generator]:
        """Fresh generators of the cars' sensor noise (each run of the group, passive or
        the actor's, reads the same draws)."""
        return [np.random.default_rng(list(s)) for s in self.sensor_seeds]

    def twin(self, config: CarAPGConfig, obs_rms: np.ndarray) -> tuple:
        """(`DifferentiableRollout`, model) of this draw; `obs_rms` is each observation
        column's passive RMS (the noise's scale)."""
        model = model_for(self.params)
        blocks = observations.layout(config.observation, model.n_states, model.n_corners)
        measured = (blocks["preview"].start if "preview" in blocks
                    else max(b.stop for b in blocks.values()))
        sensors = SensorModel.relative(self.noise, np.asarray(obs_rms)[:measured])
        twin = DifferentiableRollout(model, PAPER_DT, config.steps, config.substeps,
                                     config.observation,
                                     actuator=ActuatorModel(lag=self.lag, delay=self.delay),
                                     preview=config.preview, sensors=sensors)
        return twin, model


def group_rows(roads: int, groups: int) -> list[slice]:
    """`groups` contiguous slices of `roads` rows, sizes differing by at most one (the
    first ones larger), as `numpy.array_split`."""
    size, extra = divmod(roads, groups)
    out, start = [], 0
    for g in range(groups):
        stop = start + size + (1 if g < extra else 0)
        out.append(slice(start, stop))
        start = stop
    return out


def draw_groups(config: CarAPGConfig, iteration: int, params) -> list[GroupDraw]:
    """The groups of iteration `iteration` (a function of the config's seed and ranges and
    the iteration alone); `params` are the nominal car's."""
    spread = config.spread if config.spread is not None else ParameterSpread()
    out = []
    for g, rows in enumerate(group_rows(config.roads, config.groups)):
        rng = np.random.default_rng([config.seed, DR_STREAM, iteration, g])
        u = rng.random(3)
        (lag_lo, lag_hi), (d_lo, d_hi) = config.actuator_lag, config.actuator_delay
        n_lo, n_hi = config.sensor_noise
        delay = d_lo + min(int((d_hi - d_lo + 1) * u[1]), d_hi - d_lo)
        car = spread.draw(params, rng)
        seeds = tuple((config.seed, DR_STREAM, iteration, g, i)
                      for i in range(rows.start, rows.stop))
        out.append(GroupDraw(rows, lag_lo + (lag_hi - lag_lo) * float(u[0]), int(delay),
                             n_lo + (n_hi - n_lo) * float(u[2]), car, seeds))
    return out
