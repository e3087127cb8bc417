"""Actuator models (`suspensionlab.actuation`) and their place in the one closed loop.

Closed forms: the lag's step response is 1 − e^(−t/τ) (exact discretisation, to 1e-9);
a transport delay of d steps shifts the whole response by exactly d steps (bit for bit);
a rate limit is never exceeded; the stages compose in the order delay → lag → rate.
The default is the seed's ideal actuator, built as no actuator at all; `simulate` and
the vector env agree with an actuator model, through resets; bad parameters raise an
InputError that names the field.
"""

import math

import numpy as np
import pytest

from suspensionlab.actuation import (
    ActuatorModel,
    Chain,
    Delay,
    Lag,
    RateLimit,
    SemiActive,
    setting_ranges,
)
from suspensionlab.common.validation import InputError
from suspensionlab.envs import EnvConfig, SuspensionEnv, SuspensionVectorEnv
from suspensionlab.roads import road_from_spec
from suspensionlab.rollout import Rollout, simulate
from suspensionlab.vehicle import QuarterCar

DT = 0.01


class Constant:
    """Commands one fixed action, whatever it sees."""

    name, observation = "constant", "paper"

    def __init__(self, action) -> None:
        self.a = np.asarray(action, dtype=np.float64)

    def reset(self, n, rng=None):
        self.n = n

    def act(self, obs):
        return np.broadcast_to(self.a, (len(obs), self.a.size)).copy()


class Sequence:
    """An open-loop command sequence: action k at the k-th call (independent of obs)."""

    name, observation = "sequence", "paper"

    def __init__(self, actions: np.ndarray) -> None:
        self.actions, self.k = actions, 0

    def reset(self, n, rng=None):
        self.k = 0

    def act(self, obs):
        a = self.actions[self.k]
        self.k += 1
        return np.broadcast_to(a, (len(obs), a.size)).copy()


class Feedback:
    """A deterministic feedback law (it reacts to the state, so a delay matters)."""

    name, observation = "feedback", "paper"

    def reset(self, n, rng=None):
        self.calls = 0

    def act(self, obs):
        self.calls += 1
        s = np.tanh(obs.sum(axis=1) * 3.0)
        return np.stack([s, -0.7 * s + 0.2 * np.sin(self.calls)], axis=1)


def _road(seed=0, length=200.0):
    return road_from_spec("iso:D", np.random.default_rng(seed), length=length)


# --- the stages alone -----------------------------------------------------------------

@pytest.mark.parametrize("tau", [0.003, 0.02, 0.5])
def test_lag_step_response_is_the_exponential_at_every_control_instant(tau):
    """Unit step command at t_0: the setting realised over step k is y(t_{k+1})."""
    lag = Lag(3, 2, tau)
    u = np.ones((3, 2))
    for k in range(300):
        y = lag.apply(u, DT)
        exact = 1.0 - math.exp(-(k + 1) * DT / tau)
        np.testing.assert_allclose(y, exact, rtol=0, atol=1e-9)


def test_lag_in_the_loop_realises_the_step_response():
    """A constant full command through `simulate`: the record's c_a and k_a are the step
    response scaled by the commanded setting, 1e-9 relative."""
    tau, steps = 0.04, 200
    rec = simulate(None, _road(), Constant([1.0, 1.0]), steps=steps, speed=10.0,
                   actuator=ActuatorModel(lag=tau))
    target = QuarterCar().actuator(np.ones((1, 2)))[0]          # (c_a, k_a) commanded
    resp = 1.0 - np.exp(-DT * np.arange(1, steps + 1) / tau)
    np.testing.assert_allclose(rec.c_a[0] / target[0], resp, rtol=0, atol=1e-9)
    np.testing.assert_allclose(rec.k_a[0] / target[1], resp, rtol=0, atol=1e-9)


def test_delay_is_a_ring_buffer_of_d_steps_and_resets_per_car():
    d = Delay(2, 2, 3)
    cmds = np.arange(1.0, 41.0).reshape(10, 2, 2)
    out = np.stack([d.apply(c, DT) for c in cmds[:5]])
    np.testing.assert_array_equal(out[:3], 0.0)                  # the first d: passive
    np.testing.assert_array_equal(out[3:], cmds[:2])
    d.reset(np.array([1]))                                       # car 1 starts again
    out = np.stack([d.apply(c, DT) for c in cmds[5:]])
    np.testing.assert_array_equal(out[:, 0], cmds[2:7, 0])       # car 0 goes on
    np.testing.assert_array_equal(out[:3, 1], 0.0)
    np.testing.assert_array_equal(out[3:, 1], cmds[5:7, 1])


def test_rate_limit_is_never_exceeded_and_reaches_the_command():
    rate = np.array([100.0, 2000.0])
    r = RateLimit(4, 2, rate)
    rng = np.random.default_rng(0)
    prev = np.zeros((4, 2))
    limited = False
    for _ in range(500):
        u = rng.uniform(-600, 600, (4, 2)) * np.array([1.0, 8.0])
        y = r.apply(u, DT)
        change = np.abs(y - prev)
        assert np.all(change <= rate * DT * (1 + 1e-12))
        limited |= bool(np.any(change >= rate * DT * (1 - 1e-12)))
        prev = y
    assert limited                                               # the limit was active
    r.reset(np.arange(4))
    for _ in range(10):
        y = r.apply(np.full((4, 2), 0.5), DT)                    # small step: reached
    np.testing.assert_array_equal(y, 0.5)


def test_rate_limit_in_the_loop_never_exceeded():
    rate = 3.0                                                   # full ranges per second
    model = QuarterCar()
    rec = simulate(model, _road(1), Feedback(), steps=300, speed=15.0, substeps=4,
                   actuator=ActuatorModel(rate=rate))
    limit = rate * setting_ranges(model) * DT                    # (c_a, k_a) per step
    for j, name in enumerate(model.actuator_names):
        x = np.concatenate([[0.0], rec.signals[name][0]])
        assert np.abs(np.diff(x)).max() <= limit[j] * (1 + 1e-12)
        assert np.abs(np.diff(x)).max() >= limit[j] * (1 - 1e-12)   # and it bit


def test_setting_ranges_are_the_table_bounds():
    np.testing.assert_array_equal(setting_ranges(QuarterCar()), [1200.0, 7500.0])


# --- composition ----------------------------------------------------------------------

def test_model_builds_delay_then_lag_then_rate():
    model = QuarterCar()
    act = ActuatorModel(lag=0.02, delay=2, rate=4.0).build(3, model)
    assert isinstance(act, Chain)
    assert [type(s) for s in act.stages] == [Delay, Lag, RateLimit]
    np.testing.assert_array_equal(act.stages[2].rate, 4.0 * setting_ranges(model))
    single = ActuatorModel(delay=2).build(3, model)
    assert isinstance(single, Delay)


def test_composition_order_matters_and_is_delay_lag_rate():
    """The chain equals rate(lag(delay(u))) step by step, and differs from the other
    order of lag and rate limit (which do not commute)."""
    model = QuarterCar()
    spec = ActuatorModel(lag=0.03, delay=3, rate=2.0)
    chain = spec.build(2, model)
    r = 2.0 * setting_ranges(model)
    d, lag, rl = Delay(2, 2, 3), Lag(2, 2, 0.03), RateLimit(2, 2, r)
    d2, rl2, lag2 = Delay(2, 2, 3), RateLimit(2, 2, r), Lag(2, 2, 0.03)
    u = np.array([[600.0, 5000.0], [-600.0, -2500.0]])
    mine, other = [], []
    for k in range(60):
        y = chain.apply(u, DT)
        mine.append(y)
        np.testing.assert_array_equal(y, rl.apply(lag.apply(d.apply(u, DT), DT), DT))
        other.append(lag2.apply(rl2.apply(d2.apply(u, DT), DT), DT))
        if k < 3:
            np.testing.assert_array_equal(y, 0.0)
    assert np.abs(np.array(other) - np.array(mine)).max() > 100.0


# --- in the closed loop ---------------------------------------------------------------

@pytest.mark.parametrize("d", [1, 4])
def test_delay_shifts_the_whole_response_by_d_steps(d):
    """Road flat for s > d steps, then rough. The undelayed run starts d steps into it
    (still flat, still at rest); the delayed run starts at its beginning. With the same
    open-loop commands the delayed run's row k + d equals the undelayed run's row k,
    bit for bit: realised settings, body and wheel motion, outputs."""
    model, m, steps, s = QuarterCar(), 3, 150, 10
    n_road = Rollout(model, 1, DT, steps, m).n_road
    rough = road_from_spec("iso:D", np.random.default_rng(5), length=100.0).sample(
        10.0, DT / m, n_road + d * m)
    h = np.zeros(n_road + d * m)
    h[s * m:] = rough[s * m:] - rough[s * m]                    # flat, then the road
    cmds = np.random.default_rng(2).uniform(-1, 1, (steps, 2))

    def run(heights, actuator):
        loop = Rollout(model, 1, DT, steps, m, actuator=actuator)
        loop.reset(np.array([0]), heights[None, None, :n_road])
        rows = []
        for k in range(steps):
            state = loop.state.copy()
            out = loop.step(cmds[k][None]).outputs
            rows.append(np.concatenate([state[0], [out[n][0] for n in sorted(out)]]))
        return np.array(rows)

    fast = run(h[d * m:], None)
    slow = run(h, ActuatorModel(delay=d))
    np.testing.assert_array_equal(slow[d:], fast[:-d])
    assert np.abs(fast[s:, 0]).max() > 1e-3                     # the body did move
    assert np.abs(fast[:s - d, 0]).max() == 0.0                 # at rest while flat


def test_default_actuator_is_the_ideal_one_bit_for_bit():
    """The default spec (and the env's default fields) build no actuator: the loop does
    exactly what it did without one; a lag, for contrast, changes the record."""
    assert ActuatorModel().build(4, QuarterCar()) is None
    assert EnvConfig().actuator == ActuatorModel()
    assert SuspensionVectorEnv(2)._batch.loop.actuator is None
    roads = [_road(3), _road(4)]
    plain = simulate(None, roads, Feedback(), steps=120, speed=12.0, substeps=2)
    for spec in (None, ActuatorModel(), ActuatorModel(lag=0.0, delay=0, rate=None)):
        rec = simulate(None, roads, Feedback(), steps=120, speed=12.0, substeps=2,
                       actuator=spec)
        for name, value in plain.signals.items():
            np.testing.assert_array_equal(rec.signals[name], value)
    lagged = simulate(None, roads, Feedback(), steps=120, speed=12.0, substeps=2,
                      actuator=ActuatorModel(lag=0.02))
    assert np.abs(lagged.c_a - plain.c_a).max() > 1.0


def test_rollout_rejects_an_actuator_of_the_wrong_shape():
    with pytest.raises(ValueError, match="actuator is for"):
        Rollout(QuarterCar(), 3, DT, 10, actuator=Lag(2, 2, 0.01))


SPEC = dict(actuator_lag=0.015, actuator_delay=2, actuator_rate=6.0)


@pytest.mark.parametrize("spec", [SPEC, dict(actuator_delay=3), dict(actuator_lag=0.01),
                                  dict(actuator_rate=2.0),
                                  dict(actuator_lag=0.01, actuator_semi_active=(0.0, 500.0))])
def test_vector_env_replays_simulate_exactly_with_an_actuator(spec):
    """The env fed the actions `simulate`'s controller chose gives the same record bit for
    bit (as tests/test_rollout_engine.py without an actuator)."""
    steps, m, speed = 40, 3, 12.0
    roads = [_road(s, 100.0) for s in (1, 2)]
    config = EnvConfig(roads=("iso:D",), speed=speed, max_steps=steps, substeps=m,
                       stroke=None, **spec)

    class Recorder(Feedback):
        def act(self, obs):
            a = super().act(obs)
            self.actions.append(a)
            return a

        def reset(self, n, rng=None):
            super().reset(n, rng)
            self.actions = []

    ctrl = Recorder()
    rec = simulate(QuarterCar(), roads, ctrl, dt=DT, steps=steps, speed=speed, substeps=m,
                   actuator=config.actuator)
    env = SuspensionVectorEnv(2, config)
    env.reset(seed=0, options={"road": roads})
    for k in range(steps):
        _, r, _, _, info = env.step(ctrl.actions[k])
        np.testing.assert_array_equal(r, rec.rewards[:, k])
        for key in ("a_b", "deflection", "tyre_force", "k_a", "c_a", "actuator_force",
                    "actuator_power"):
            np.testing.assert_array_equal(info[key], rec.signals[key][:, k])
    delay = spec.get("actuator_delay", 0)
    assert np.abs(rec.c_a[:, :delay]).max(initial=0.0) == 0.0    # the delay's passive start
    assert np.abs(rec.c_a[:, delay:]).max() > 0.0


def test_env_reset_restarts_the_actuator():
    """A second episode of the single env starts with the passive setting for d steps."""
    env = SuspensionEnv(EnvConfig(roads=("iso:C",), max_steps=20, stroke=None,
                                  actuator_delay=3))
    for _ in range(2):
        env.reset(seed=1)
        seen = [env.step(np.array([1.0, 1.0]))[4]["c_a"] for _ in range(5)]
        np.testing.assert_array_equal(np.ravel(seen[:3]), 0.0)
        np.testing.assert_array_equal(np.ravel(seen[3:]), 600.0)


# --- the semi-active damper ------------------------------------------------------------

class Random:
    """Uniform random actions from a seeded Generator (a rollout that explores)."""

    name, observation = "random", "paper"

    def reset(self, n, rng=None):
        self.rng = np.random.default_rng(11)

    def act(self, obs):
        return self.rng.uniform(-1, 1, (len(obs), 2))


@pytest.mark.parametrize("spec", [ActuatorModel(semi_active=(0.0, 600.0)),
                                  ActuatorModel(lag=0.01, delay=2, rate=5.0,
                                                semi_active=(50.0, 400.0))])
def test_semi_active_damper_never_injects_power(spec):
    """Random actions on rough roads: F_a·ḋ <= 0 at every sample, k_a = 0, c_a in range;
    the seed's actuator on the same rollout does inject power."""
    roads = [_road(s) for s in range(4)]
    rec = simulate(None, roads, Random(), steps=400, speed=20.0, substeps=4, actuator=spec)
    c_min, c_max = spec.semi_active
    assert np.all(rec.actuator_power <= 0.0)
    assert rec.actuator_power.min() < -1.0                      # and it does dissipate
    np.testing.assert_array_equal(rec.k_a, 0.0)
    assert np.all((rec.c_a >= c_min) & (rec.c_a <= c_max))
    seed = simulate(None, roads, Random(), steps=400, speed=20.0, substeps=4)
    assert seed.actuator_power.max() > 1.0


def test_semi_active_is_the_last_stage_and_has_no_state():
    act = ActuatorModel(delay=1, semi_active=(10.0, 300.0)).build(2, QuarterCar())
    assert [type(s) for s in act.stages] == [Delay, SemiActive]
    y = act.apply(np.full((2, 2), 500.0), DT)                   # the delay's passive 0
    np.testing.assert_array_equal(y, [[10.0, 0.0], [10.0, 0.0]])
    y = act.apply(np.full((2, 2), -500.0), DT)
    np.testing.assert_array_equal(y, [[300.0, 0.0], [300.0, 0.0]])


# --- bad input ------------------------------------------------------------------------

@pytest.mark.parametrize("field, value", [
    ("lag", -0.01), ("lag", math.nan), ("lag", math.inf), ("lag", "0.01"), ("lag", True),
    ("delay", -1), ("delay", 1.5), ("delay", 2.0), ("delay", True), ("delay", "2"),
    ("rate", 0.0), ("rate", -3.0), ("rate", math.inf), ("rate", math.nan),
    ("semi_active", (-1.0, 100.0)), ("semi_active", (200.0, 100.0)), ("semi_active", 5.0),
    ("semi_active", (0.0, math.inf)), ("semi_active", (0.0, 1.0, 2.0)),
])
def test_bad_actuator_parameters_name_the_field(field, value):
    with pytest.raises(InputError, match=rf"^{field} = .*: must be"):
        ActuatorModel(**{field: value})
    with pytest.raises(InputError, match=rf"^actuator_{field} = .*: must be"):
        EnvConfig(**{f"actuator_{field}": value})


def test_stages_reject_bad_parameters():
    with pytest.raises(ValueError, match="tau"):
        Lag(1, 2, 0.0)
    with pytest.raises(ValueError, match="steps"):
        Delay(1, 2, 0)
    with pytest.raises(ValueError, match="rate"):
        RateLimit(1, 2, [1.0, -1.0])
    with pytest.raises(ValueError, match="c_min"):
        SemiActive(1, 2, [0], [1], 5.0, 5.0)
    with pytest.raises(ValueError, match="command has shape"):
        Lag(1, 2, 0.1).apply(np.zeros((2, 2)), DT)
