"""Evaluation protocols: the seed's (``paper``) and the field's (``standard``), as scenarios.

``paper`` (seed, Section IV-B): three scenarios of 1000 steps of 0.01 s on the
paper's 1 m/s grid, one road sample per step (the seed's zero-order hold),
the car at rest on x_r(0):

- ``hump``: the single 0.09 m hump at t = 1 s (`paper_hump_road`);
- ``multihump``: five such humps at t = 1, 2, 3, 4, 5 s;
- ``iso_E``: the authors' class-E generator, road i from
  ``default_rng(evaluation_seeds(K)[i])``.

The hump roads are deterministic. We still run K copies of them so that
every scenario pools K×T samples as the definition says (and a stochastic
controller gets K different runs); for a deterministic controller the K
copies are identical and pool to the same numbers as one run.

``standard``: ISO 8608 classes A–E at the ISO geometric means (`iso8608_road`,
200 m, dx = 0.01 m, band 0.01–10 cycles/m) at 10, 20 and 30 m/s, K = 20 per
cell, 10 road samples per 0.01 s control step (1 kHz road input), for as
many steps as the 200 m take (2000, 1000, 666). Road i of a class is the
same spatial profile at every speed (seed EVALUATION_SEED_BASE + 100000 +
1000·class index + i), so speed is the only change along a row. Plus the
seed's hump and multi-hump scaled in space to 5 m/s: the same 0.09 m
parabola now 2.5 m long (a realistic speed cushion), crossed in the same
0.5 s, so the time-domain input and the settling windows match the paper's.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..actuation import ActuatorModel, SensorModel
from ..common.validation import require
from ..controllers.base import Controller
from ..roads.paper import (
    HUMP_DURATION,
    HUMP_HEIGHT,
    MULTIHUMP_STARTS,
    PAPER_DT,
    PAPER_SPEED,
    PAPER_STEPS,
    SEED_TABLE_II,  # noqa: F401  (evaluation's public name)
    paper_hump_road,
    paper_iso_road,
)
from ..roads.profile import RoadProfile
from ..roads.seeds import evaluation_seeds, road_set_base
from ..roads.standard import (  # noqa: F401  (evaluation's public names too)
    STANDARD_CLASSES,
    STANDARD_DX,
    STANDARD_HUMP_SPEED,
    STANDARD_LENGTH,
    STANDARD_SPEEDS,
    hump_at,
)
from ..rollout.observations import parse as parse_observation
from ..rollout.protocols import check_fits
from ..rollout.simulate import SimulationRecord, simulate
from ..vehicle.model import VehicleModel
from ..vehicle.registry import resolve_vehicle
from .defaults import ALL_PROTOCOLS, DEFAULT_K, MAX_K, PROTOCOLS  # noqa: F401  (public here too)

STANDARD_SUBSTEPS = 10
"""Road samples per control step in the standard protocol."""
STANDARD_SEED_OFFSET = 100_000
"""Seed offset of the standard protocol's ISO roads (class i adds 1000·i)."""



@dataclass(frozen=True, eq=False)
class Scenario:
    """One evaluation scenario: K roads driven at one speed for a fixed number of steps."""

    name: str
    """Key in results and JSON, e.g. "hump", "iso_E", "iso_C@20"."""
    label: str
    """Column heading in tables and figures."""
    roads: tuple[RoadProfile, ...]
    """The K roads (run i drives road i)."""
    speed: float
    """Vehicle speed [m/s]."""
    steps: int
    """Control steps T per run."""
    dt: float = PAPER_DT
    """Control step [s]."""
    substeps: int = 1
    """Road samples per control step seen by the integrator."""
    seeds: tuple[int, ...] | None = None
    """Seed of each random road (None for deterministic roads)."""
    humps: tuple[tuple[float, float, float], ...] = ()
    """Humps as (start [s], end [s], height [m]), for settling times; empty if none."""
    road_class: str | None = None
    """ISO class letter of the random roads, if any."""
    road_set: str = "test"
    """The road set its random roads come from (`roads.seeds.road_set_base`)."""

    @property
    def k(self) -> int:
        """Number of runs K."""
        return len(self.roads)


def _humps(starts: tuple[float, ...]) -> tuple[tuple[float, float, float], ...]:
    return tuple((s, s + HUMP_DURATION, HUMP_HEIGHT) for s in starts)


def paper_scenarios(k: int = DEFAULT_K["paper"], roads: str | int = "test") -> list[Scenario]:
    """The seed's three scenarios with K runs each (see the module docstring), the ISO
    roads from road set `roads` (`roads.seeds.road_set_base`)."""
    seeds = tuple(evaluation_seeds(k, base=road_set_base(roads)))
    common = dict(speed=PAPER_SPEED, steps=PAPER_STEPS, dt=PAPER_DT, substeps=1,
                  road_set=str(roads))
    hump, multi = paper_hump_road(), paper_hump_road(MULTIHUMP_STARTS)
    iso = tuple(paper_iso_road("E", np.random.default_rng(s)) for s in seeds)
    return [
        Scenario("hump", "single hump", (hump,) * k, humps=_humps((1.0,)), **common),
        Scenario("multihump", "multi-hump", (multi,) * k, humps=_humps(MULTIHUMP_STARTS),
                 **common),
        Scenario("iso_E", "ISO E", iso, seeds=seeds, road_class="E", **common),
    ]


def standard_scenarios(k: int = DEFAULT_K["standard"], roads: str | int = "test"
                       ) -> list[Scenario]:
    """ISO classes A–E × 10, 20, 30 m/s on 200 m roads from road set `roads`
    (`roads.seeds.road_set_base`), and the humps at 5 m/s.

    The ISO roads have two tracks (`roads.two_track`, the isotropic coherence, 1.4 m
    apart) for the full car; their left track, which a quarter or half car reads, is the
    one-track road `iso8608_road` draws from the same seed.
    """
    out, base = [], road_set_base(roads)
    for cls in STANDARD_CLASSES:
        seeds, iso = _standard_roads(cls, k, base)
        out += [_standard_cell(cls, speed, seeds, iso, str(roads)) for speed in STANDARD_SPEEDS]
    v = STANDARD_HUMP_SPEED
    for name, label, starts in (("hump", "single hump", (1.0,)),
                                ("multihump", "multi-hump", MULTIHUMP_STARTS)):
        road = hump_at(starts, v, f"{name}@{v:g}")
        out.append(Scenario(f"{name}@{v:g}", f"{label} {v:g} m/s", (road,) * k, speed=v,
                            steps=PAPER_STEPS, substeps=STANDARD_SUBSTEPS,
                            humps=_humps(starts), road_set=str(roads)))
    return out


def _standard_roads(cls: str, k: int, base: int) -> tuple[tuple[int, ...], tuple]:
    """Seeds and two-track roads of the standard protocol's ISO class `cls`, K of them, in
    the road set of seed base `base`."""
    from ..roads.presets import TWO_TRACK_WIDTH
    from ..roads.two_track import iso8608_two_track

    i = STANDARD_CLASSES.index(cls)
    seeds = tuple(evaluation_seeds(k, STANDARD_SEED_OFFSET + 1000 * i, base))
    return seeds, tuple(iso8608_two_track(cls, STANDARD_LENGTH, np.random.default_rng(s),
                                          track=TWO_TRACK_WIDTH, dx=STANDARD_DX)
                        for s in seeds)


def _standard_cell(cls: str, speed: float, seeds: tuple[int, ...], roads: tuple,
                   road_set: str = "test") -> Scenario:
    """The standard protocol's scenario of class `cls` at `speed` [m/s] on `roads` (of
    `road_set`)."""
    steps = int(math.floor(STANDARD_LENGTH / (speed * PAPER_DT) + 1e-9))
    return Scenario(f"iso_{cls}@{speed:g}", f"ISO {cls} {speed:g} m/s", roads, speed=speed,
                    steps=steps, substeps=STANDARD_SUBSTEPS, seeds=seeds, road_class=cls,
                    road_set=road_set)


def robustness_scenarios(k: int = DEFAULT_K["robustness"], roads: str | int = "test"
                         ) -> list[Scenario]:
    """The robustness protocol's fixed road set (`evaluation.robustness`): the paper
    protocol's ``iso_E`` (the seed's class-E roads at 1 m/s, where the shipped policy was
    trained) and the standard protocol's ``iso_C@20`` (ISO C at 20 m/s, 10 road samples per
    step), K roads each, the same seeds as in those protocols (of road set `roads`)."""
    require(isinstance(k, (int, np.integer)) and 1 <= k <= MAX_K, "k", k,
            f"an integer in 1..{MAX_K}")
    base = road_set_base(roads)
    seeds = tuple(evaluation_seeds(int(k), base=base))
    iso_e = Scenario("iso_E", "ISO E", tuple(paper_iso_road("E", np.random.default_rng(s))
                                              for s in seeds),
                     speed=PAPER_SPEED, steps=PAPER_STEPS, dt=PAPER_DT, substeps=1,
                     seeds=seeds, road_class="E", road_set=str(roads))
    c_seeds, c_roads = _standard_roads("C", int(k), base)
    return [iso_e, _standard_cell("C", 20.0, c_seeds, c_roads, str(roads))]


def scenarios(protocol: str = "paper", k: int | None = None, roads: str | int = "test"
              ) -> list[Scenario]:
    """The scenarios of a protocol ("paper" or "standard") with K runs each (default per
    protocol), the random roads from road set `roads` (a name of `roads.seeds.ROAD_SETS` or
    a seed base; "test" is every table's set unless it says otherwise).

    Raises
    ------
    InputError
        For an unknown protocol or K outside 1..MAX_K.
    """
    require(protocol in PROTOCOLS, "protocol", protocol, " or ".join(PROTOCOLS))
    k = DEFAULT_K[protocol] if k is None else k
    require(isinstance(k, (int, np.integer)) and 1 <= k <= MAX_K, "k", k,
            f"an integer in 1..{MAX_K}")
    build = paper_scenarios if protocol == "paper" else standard_scenarios
    return build(int(k), roads)


def run_scenario(controller: Controller, scenario: Scenario, vehicle: VehicleModel | None = None,
                 rng: np.random.Generator | None = None, actuator: ActuatorModel | None = None,
                 sensors: SensorModel | None = None) -> SimulationRecord:
    """Drive `controller` over all K roads of `scenario` in one batch (`simulate`); the
    seed's quarter car if `vehicle` is None; ideal actuator and sensors unless given."""
    return simulate(vehicle, list(scenario.roads), controller, dt=scenario.dt,
                    steps=scenario.steps, speed=scenario.speed, substeps=scenario.substeps,
                    rng=rng, actuator=actuator, sensors=sensors)


def run_scenarios(jobs: Sequence[tuple[Controller, Scenario, np.random.Generator | None]],
                  vehicle: VehicleModel | None = None,
                  done: Callable[[int, str], None] | None = None) -> list[SimulationRecord]:
    """The record of each (controller, scenario, rng) job, as `run_scenario` makes it; jobs
    that can share a batch share one `simulate`.

    Jobs share a batch when their scenarios have the same timing (dt, steps, speed,
    substeps) and their controllers read the same observation set, without a preview, and
    are *stateless*: ``controller.stateless`` true (`Passive`, `MLPPolicy`), the promise
    that row i of ``act(obs)`` depends on row i of obs alone and that ``reset`` keeps
    nothing (nor draws from its rng). The batch drives every job's cars side by side
    (`_SideBySide`: each controller acts on its own rows, at its job's batch size) and
    hands each job a copy of its rows, so each record has the numbers, to the bit, and
    the memory layout that its own `run_scenario` gives: the closed loop computes car by
    car (tests/test_start.py pins the paper protocol's records). Any other job runs
    alone. The seed's paper protocol is three scenarios of one timing: one batch instead
    of three, six with passive's (the per-step cost of the loop is mostly per call, not
    per car).

    `done`, if given, is called after each simulation with the number of jobs it finished
    and a label ("passive on hump"), for a progress bar.
    """
    records: list[SimulationRecord | None] = [None] * len(jobs)
    batches: dict[tuple, list[int]] = {}
    done = done or (lambda n, label: None)
    alone = []
    for i, (controller, sc, _) in enumerate(jobs):
        key = _batch_key(controller, sc)
        if key is None:
            alone.append(i)
        else:
            batches.setdefault(key, []).append(i)
    for members in batches.values():
        if len(members) == 1:
            alone.append(members[0])
            continue
        parts = [(jobs[i][0], jobs[i][1].k) for i in members]
        for controller, k in parts:     # `simulate` checks the batch, not each controller
            check_fits(controller, resolve_vehicle(vehicle), k, probe=False)
        sc = jobs[members[0]][1]
        roads = [road for i in members for road in jobs[i][1].roads]
        both = simulate(vehicle, roads, _SideBySide(parts), dt=sc.dt, steps=sc.steps,
                        speed=sc.speed, substeps=sc.substeps)
        start = 0
        for i, (_, k) in zip(members, parts, strict=True):
            records[i] = _rows(both, start, start + k)
            start += k
        names = dict.fromkeys(getattr(jobs[i][0], "name", "?") for i in members)
        done(len(members), f"{', '.join(names)} on "
                           f"{', '.join(dict.fromkeys(jobs[i][1].name for i in members))}")
    for i in sorted(alone):
        controller, sc, rng = jobs[i]
        records[i] = run_scenario(controller, sc, vehicle, rng)
        done(1, f"{getattr(controller, 'name', type(controller).__name__)} on {sc.name}")
    return records


def _batch_key(controller: Controller, sc: Scenario) -> tuple | None:
    """What jobs must share to run in one batch (`run_scenarios`); None: run alone."""
    if not getattr(controller, "stateless", False) or getattr(controller, "preview", None):
        return None
    if parse_observation(controller.observation)[1]:
        return None
    return (sc.dt, sc.steps, sc.speed, sc.substeps, controller.observation)


def _rows(record: SimulationRecord, start: int, stop: int) -> SimulationRecord:
    """Runs start..stop−1 of a record, as a record of its own (copies)."""
    rewards = None if record.rewards is None else record.rewards[start:stop].copy()
    return SimulationRecord(record.t.copy(),
                            {name: v[start:stop].copy() for name, v in record.signals.items()},
                            dt=record.dt, names=record.names[start:stop], rewards=rewards)


class _SideBySide:
    """Stateless controllers side by side in one batch: controller j acts on rows
    ``offset_j … offset_j + rows_j − 1`` of each observation, at that batch size."""

    stateless = True

    def __init__(self, parts: Sequence[tuple[Controller, int]]) -> None:
        self.parts = list(parts)
        self.name = " | ".join(dict.fromkeys(c.name for c, _ in self.parts))
        self.observation = self.parts[0][0].observation
        bounds = np.cumsum([0] + [k for _, k in self.parts])
        self.slices = [slice(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:],
                                                             strict=True)]

    def reset(self, n: int, rng: np.random.Generator | None = None) -> None:
        for controller, k in self.parts:
            controller.reset(k)

    def act(self, obs: np.ndarray) -> np.ndarray:
        return np.concatenate([np.asarray(c.act(obs[s]), dtype=np.float64)
                               for (c, _), s in zip(self.parts, self.slices, strict=True)])
