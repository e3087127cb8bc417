"""Each default is defined once and pinned here where it is defined: a changed default fails
one test on purpose, and the places that share it follow it instead of restating it."""

from __future__ import annotations

import dataclasses
import inspect
import re
from pathlib import Path

import numba
import pytest

import suspensionlab
from suspensionlab.agents.ddpg.presets import REWARD_FIELDS, DDPGConfig
from suspensionlab.envs.config import EnvConfig
from suspensionlab.roads.paper import PAPER_DT, PAPER_DX, PAPER_SPEED, PAPER_STEPS
from suspensionlab.rollout import rewards
from suspensionlab.rollout.rewards import RewardConfig, RewardWeights
from suspensionlab.vehicle.quarter_car import MAX_INTERNAL_DT, internal_steps, steps_per_substep

SRC = Path(suspensionlab.__file__).resolve().parent


def test_the_seed_grid():
    """The seed's grid (PAPER_NOTES): 10 s of road at 0.01 s, one 0.01 m sample a step."""
    assert (PAPER_DT, PAPER_DX, PAPER_STEPS) == (0.01, 0.01, 1000)
    assert PAPER_SPEED == 1.0


def test_reward_weights_where_they_are_defined():
    """The seed's −0.1·|ẋ_b(t+1)| and the other rewards' weights, in `RewardWeights`; the
    reward's name and termination penalty, in `RewardConfig`."""
    got = {f.name: f.default for f in dataclasses.fields(RewardWeights)}
    assert got == {"w_v": 0.1, "w_a": 0.01, "w_c": 0.1, "travel_limit": 0.08,
                   "w_travel": 1.0, "w_travel2": 0.0, "w_tyre": 1.0}
    own = {f.name: f.default for f in dataclasses.fields(RewardConfig) if f.name not in got}
    assert own == {"name": "paper", "termination_penalty": 10.0}


def test_the_env_the_trainer_and_the_reward_functions_take_the_weights_defaults():
    """The env's reward, DDPG's reward fields and the free reward functions' weights default
    to `RewardWeights`': one place to change them (and DDPG has every weight)."""
    default = RewardWeights()
    assert RewardConfig().weights == default
    assert EnvConfig().reward == RewardConfig() and EnvConfig().reward.weights == default
    assert REWARD_FIELDS == tuple(f.name for f in dataclasses.fields(RewardWeights))
    config = DDPGConfig()
    assert {k: getattr(config, k) for k in REWARD_FIELDS} == dataclasses.asdict(default)
    assert config.reward_config == RewardConfig(config.reward)
    for fn in (rewards.paper_reward, rewards.acceleration_reward,
               rewards.velocity_acceleration_reward, rewards.comfort_reward):
        for name, p in inspect.signature(fn).parameters.items():
            if p.default is not inspect.Parameter.empty:
                assert p.default == getattr(default, name), (fn.__name__, name)


def test_the_actuator_bounds_are_declared_once():
    """Every vehicle's parameters take the (c_a, k_a) bounds and g from `ActuatorBounds`
    (fields, defaults and checks): no parameter class declares them again. Their values,
    the seed's Table I, are pinned by tests/test_vehicle_params.py."""
    from suspensionlab.vehicle.full_car import FullCarParams
    from suspensionlab.vehicle.half_car import HalfCarParams
    from suspensionlab.vehicle.params import ActuatorBounds, QuarterCarParams

    bounds = {f.name for f in dataclasses.fields(ActuatorBounds)}
    for cls in (QuarterCarParams, HalfCarParams, FullCarParams):
        assert issubclass(cls, ActuatorBounds), cls
        for klass in cls.__mro__:
            if klass is not ActuatorBounds:
                assert not bounds & set(vars(klass).get("__annotations__", {})), klass
        assert {n: getattr(cls(), n) for n in bounds} == dataclasses.asdict(ActuatorBounds())
    order = [f.name for f in dataclasses.fields(QuarterCarParams)]
    assert order[:6] == ["m_b", "m_w", "k_b", "c_b", "k_w", "c_w"]   # Table I's order
    assert order[6:] == [*(f.name for f in dataclasses.fields(ActuatorBounds)), "nonlinear"]


def test_internal_steps_rule():
    """RK4 steps of at most MAX_INTERNAL_DT = 2 ms per road sub-step, the fewest such."""
    assert MAX_INTERNAL_DT == 2.0e-3
    assert [internal_steps(0.01, m) for m in (1, 2, 3, 5, 10, 100)] == [5, 3, 2, 1, 1, 1]
    assert internal_steps(0.002, 1) == 1 and internal_steps(0.0021, 1) == 2


@numba.njit
def _from_a_kernel(h):
    return steps_per_substep(h)


@pytest.mark.parametrize("h, n", [(1e-4, 1), (2e-3, 1), (2.0000001e-3, 2), (3.3e-3, 2),
                                  (0.01, 5), (0.0123, 7)])
def test_kernels_and_python_count_the_same_steps(h, n):
    """Inside a kernel, compiled from Python and interpreted (``py_func``): the same count,
    the fewest steps of at most 2 ms."""
    assert _from_a_kernel(h) == steps_per_substep(h) == steps_per_substep.py_func(h) == n


@pytest.mark.parametrize("pattern, where", [
    (r"\bdt: float = 0\.01\b", "PAPER_DT"),
    (r"\b(DT|step_size)(: float)? = 0\.01\b", "PAPER_DT"),
    (r"\bdt=0\.01\b", "PAPER_DT"),
    (r"\bsteps: int = 1000\b", "PAPER_STEPS"),
    (r"MAX_INTERNAL_DT - 1e-9", "vehicle.quarter_car.steps_per_substep"),
])
def test_no_restated_default(pattern, where):
    """The seed's dt, its episode length and the RK4 step rule are written once; everything
    else names them."""
    rule = re.compile(pattern)
    hits = [f"{p.relative_to(SRC)}:{i}" for p in sorted(SRC.rglob("*.py"))
            for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
            if rule.search(line)]
    # The plant FMUs' C restates the step rule (C cannot call Python); their FMPy tests pin
    # it to the native model (tests/test_export_fmu_plant.py: every output equal).
    allowed = ({"vehicle/quarter_car.py", "export/fmu_plant.py", "export/fmu_plant_car.py"}
               if "steps_per_substep" in where else set())
    assert [h for h in hits if h.split(":")[0] not in allowed] == [], f"use {where}"
