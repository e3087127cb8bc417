"""The road and speed of each new episode, drawn for a batch of envs at once.

Per env, from its own Generator and in this order: the road spec (only if
the config lists more than one), the speed (only if the config gives a
range), then the road itself. A single env and env i of a vector env with the
same Generator therefore draw the same episode.

The seed's roads (``paper:*``) of a batch are generated together
(`roads.paper.paper_iso_heights`), with the same phase draws as
`roads.paper_iso_road`; so are the ISO roads (``iso:*``) of one class and length
(`roads.iso8608.IsoLines`: one batched inverse FFT), the same roads as
`roads.iso8608_road` draws one by one, and the two-track ISO roads (``iso2:*``) of one
class and length (`roads.two_track.TwoTrackLines`), the same roads as
`roads.iso8608_two_track` draws one by one.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..common.validation import InputError
from ..roads.iso8608 import IsoLines
from ..roads.paper import (
    draw_paper_phases,
    paper_distances,
    paper_iso_heights,
)
from ..roads.presets import (
    iso2_spec_class,
    iso_lines,
    iso_spec_class,
    paper_spec_class,
    road_from_spec,
    two_track_lines,
)
from ..roads.profile import RoadProfile
from ..roads.two_track import TwoTrackLines, TwoTrackRoad
from .config import EnvConfig

MIN_ROAD_LENGTH = 100.0
"""Shortest generated ``iso:*`` road [m]: 1/n_min of the default band (0.01 cycles/m), so
that short episodes keep the long wavelengths."""


@dataclass
class GridRoads:
    """Roads of some envs on one grid x_i = i·dx: what `draw_episode_grids` gives instead of a
    `RoadProfile` (or `TwoTrackRoad`) per env."""

    envs: list[int]
    """Positions (in the rngs given) of the envs these roads are for."""
    z: np.ndarray
    """Heights [m]: (len(envs), grid rows), or (len(envs), 2, grid rows) for two tracks
    (left, right)."""
    dx: float
    """Grid step [m]."""
    name: str
    """The roads' name (as their `RoadProfile` would have; a two-track road's left track's)."""

    @property
    def length(self) -> float:
        """Road length [m]."""
        return self.dx * (self.z.shape[-1] - 1)

    def road(self, k: int, x: np.ndarray | None = None) -> RoadProfile | TwoTrackRoad:
        """Road k as the one-by-one path makes it (`road_from_spec`), on distances x [m]
        (the grid's if None)."""
        x = self.dx * np.arange(self.z.shape[-1]) if x is None else x
        if self.z.ndim == 2:
            return RoadProfile(x, self.z[k], name=self.name)
        return TwoTrackRoad(RoadProfile(x, self.z[k, 0], name=f"{self.name}:left"),
                            RoadProfile(x, self.z[k, 1], name=f"{self.name}:right"),
                            name=f"{self.name}:two-track")


def draw_episodes(config: EnvConfig, rngs: Sequence[np.random.Generator], n_ahead: int = 0,
                  roads: Sequence[RoadProfile | None] | None = None,
                  speeds: Sequence[float | None] | None = None
                  ) -> tuple[list[RoadProfile | TwoTrackRoad], np.ndarray]:
    """Road and speed of a new episode for each Generator.

    Parameters
    ----------
    config : EnvConfig
    rngs : sequence of numpy.random.Generator
        One per env; all draws come from these.
    n_ahead : int
        Preview samples the observation needs beyond the episode's last step.
    roads, speeds : sequences, optional
        Given roads / speeds [m/s] per env (None entries: draw); a given road
        is used as is and costs no draws.

    Returns
    -------
    roads : list of RoadProfile or TwoTrackRoad
    speeds : ndarray, shape (K,), [m/s]

    Raises
    ------
    InputError
        If a road is shorter than the episode drives at its speed.
    """
    roads, out_speed, grids = draw_episode_grids(config, rngs, n_ahead, roads, speeds)
    for g in grids:
        x = g.dx * np.arange(g.z.shape[-1])
        for k, i in enumerate(g.envs):
            roads[i] = g.road(k, x)
    return roads, out_speed


def draw_episode_grids(config: EnvConfig, rngs: Sequence[np.random.Generator],
                       n_ahead: int = 0, roads: Sequence[RoadProfile | None] | None = None,
                       speeds: Sequence[float | None] | None = None
                       ) -> tuple[list[RoadProfile | None], np.ndarray, list[GridRoads]]:
    """`draw_episodes` with the drawn ``iso:*``, ``iso2:*`` and ``paper:*`` roads left on
    their grids: (roads with None where a grid road is, speeds, grid roads), without a
    `RoadProfile` each: the same draws and the same heights, to the bit.
    """
    k_envs = len(rngs)
    roads = [None] * k_envs if roads is None else list(roads)
    speeds = [None] * k_envs if speeds is None else list(speeds)
    lo, hi = config.speed_range
    out_speed = np.empty(k_envs)
    paper: dict[str, list[tuple[int, np.ndarray]]] = {}
    iso: dict[tuple[str, str | float, float],
              tuple[IsoLines | TwoTrackLines, list[int], list[np.ndarray]]] = {}
    # Each env's ISO phases are its Generator's last draw here: with one Generator per env
    # they are drawn after the loop, per group into one array (IsoLines.draw_many); a
    # Generator serving several envs draws them in the loop, in the envs' order.
    shared = len({id(r) for r in rngs}) < k_envs
    kinds: dict[str, tuple[str | None, str | float | None, str | float | None]] = {}
    for i, rng in enumerate(rngs):
        spec = None
        if roads[i] is None:
            specs = config.roads
            spec = specs[int(rng.integers(len(specs)))] if len(specs) > 1 else specs[0]
        if speeds[i] is not None:
            out_speed[i] = float(speeds[i])
        else:
            out_speed[i] = float(rng.uniform(lo, hi)) if hi > lo else lo
        if spec is None:
            continue
        if spec not in kinds:                      # parsed once per spec, not per env
            key = paper_spec_class(spec)
            iso_class = None if key is not None else iso_spec_class(spec)
            iso2_class = None if key is not None or iso_class is not None else (
                iso2_spec_class(spec))
            kinds[spec] = key, iso_class, iso2_class
        key, iso_class, iso2_class = kinds[spec]
        length = max(out_speed[i] * config.dt * (config.max_steps + n_ahead), MIN_ROAD_LENGTH)
        if key is not None:
            paper.setdefault(key, []).append((i, draw_paper_phases(rng)))
        elif iso_class is not None or iso2_class is not None:
            group = ("iso", iso_class, length) if iso_class is not None else (
                "iso2", iso2_class, length)
            if group not in iso:
                make = iso_lines if iso_class is not None else two_track_lines
                iso[group] = (make(group[1], length), [], [])
            lines, envs, drawn = iso[group]
            envs.append(i)
            if shared:
                drawn.append(lines.draw_phases(rng))
        else:
            roads[i] = road_from_spec(spec, rng, length=length)
    grids = []
    if paper:
        x = paper_distances()
        for key, items in paper.items():
            heights = paper_iso_heights(key, np.stack([ph for _, ph in items]))
            grids.append(GridRoads([i for i, _ in items], heights, float(x[1] - x[0]),
                                   f"paper:{key}"))
    for lines, envs, drawn in iso.values():
        phases = np.stack(drawn) if shared else lines.draw_many([rngs[i] for i in envs])
        grids.append(GridRoads(envs, lines.heights(phases), lines.dx, lines.name))
    lengths = [(r.name, r.length, i) for i, r in enumerate(roads) if r is not None]
    for g in grids:                                # the first short one of each grid, if any
        short = g.length < out_speed[g.envs] * config.episode_time * (1 - 1e-9)
        if short.any():
            lengths.append((g.name, g.length, g.envs[int(np.argmax(short))]))
    for name, length, i in lengths:
        need = out_speed[i] * config.episode_time
        if length < need * (1 - 1e-9):
            raise InputError(f"road {name!r} is {length:g} m long: must cover the "
                             f"episode, {config.max_steps} steps of {config.dt:g} s at "
                             f"{out_speed[i]:g} m/s = {need:g} m")
    return roads, out_speed, grids
