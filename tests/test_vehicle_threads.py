"""Kernel and thread count from batch size, SUSPENSIONLAB_NUM_THREADS and timing of both."""

import numba
import numpy as np
import pytest

from suspensionlab.common.validation import InputError
from suspensionlab.vehicle import PAPER, quarter_car, threads
from suspensionlab.vehicle.threads import (
    ENV_VAR,
    PROBE_FIRST,
    PROBE_MAX,
    WINDOW,
    parse_setting,
    pick_kernel,
)

MIN = quarter_car.PARALLEL_MIN_ENVS


class Machine:
    """Two kernels whose calls take the (settable) times `cost` [s] on a fake clock."""

    def __init__(self, serial=1.0, threaded=0.5):
        self.t = 0.0
        self.cost = {1: serial, 2: threaded}
        self.first = {1: 100.0, 2: 100.0}      # the first call in the process compiles
        self.pattern = {}                      # k: an iterator of call times (else cost[k])

    def clock(self):
        return self.t

    def _call(self, k):
        cost = next(self.pattern[k]) if k in self.pattern else self.cost[k]
        self.t += self.first.pop(k, 0.0) + cost
        return k

    def serial(self):
        return self._call(1)

    def parallel(self):
        return self._call(2)

    def run(self, calls, n=MIN, work=1):
        """Thread counts the policy ran `calls` calls on."""
        return [pick_kernel(n, self.serial, self.parallel, MIN, work=work)()
                for _ in range(calls)]


@pytest.fixture
def machine(monkeypatch):
    """A 2-thread numba pool, no setting, fresh sites, the fake clock."""
    m = Machine()
    monkeypatch.delenv(ENV_VAR, raising=False)
    monkeypatch.setattr(threads, "max_threads", lambda: 2)
    monkeypatch.setattr(threads.numba, "set_num_threads", lambda k: None)
    monkeypatch.setattr(threads, "clock", m.clock)
    monkeypatch.setattr(threads, "_sites", {})
    monkeypatch.setattr(threads, "_warm", set())
    return m


@pytest.mark.parametrize("value, expected", [(None, None), ("", None), ("auto", None),
                                             (" AUTO ", None), ("1", 1), (" 3 ", 3)])
def test_setting_parses(value, expected):
    assert parse_setting(value) == expected


@pytest.mark.parametrize("value", ["0", "-2", "two", "1.5"])
def test_bad_setting_names_the_variable(value):
    with pytest.raises(InputError, match=f"{ENV_VAR} = '{value}': must be an integer >= 1"):
        parse_setting(value)


def test_small_batches_run_serial_whatever_the_setting(monkeypatch):
    monkeypatch.setenv(ENV_VAR, "2")
    assert pick_kernel(MIN - 1, "serial", "parallel", MIN) == "serial"
    monkeypatch.delenv(ENV_VAR)
    assert pick_kernel(1, "serial", "parallel", MIN) == "serial"


def test_setting_fixes_the_count_capped_by_numba(monkeypatch):
    monkeypatch.setenv(ENV_VAR, "1")
    assert pick_kernel(MIN, "serial", "parallel", MIN) == "serial"
    monkeypatch.setenv(ENV_VAR, "64")
    assert pick_kernel(MIN, "serial", "parallel", MIN) == (
        "parallel" if numba.config.NUMBA_NUM_THREADS > 1 else "serial")
    if numba.config.NUMBA_NUM_THREADS > 1:
        assert numba.get_num_threads() == numba.config.NUMBA_NUM_THREADS
    monkeypatch.setenv(ENV_VAR, "nope")
    with pytest.raises(InputError, match=ENV_VAR):
        pick_kernel(MIN, "serial", "parallel", MIN)


def test_quiet_machine_runs_threaded_and_probes_ever_less(machine):
    ran = machine.run(5000)
    start = [1] * (WINDOW + 1) + [2] * (WINDOW + 1)       # time both (a first call each)
    assert ran[:len(start)] == start
    rest = ran[len(start):]
    assert rest.count(2) > 0.95 * len(rest)
    probes = [i for i in range(1, len(rest)) if rest[i] == 1 and rest[i - 1] == 2]
    gaps = np.diff(probes) - 1                           # intervals doubling to PROBE_MAX
    assert gaps[0] >= 2 * PROBE_FIRST and gaps[-1] == PROBE_MAX
    assert all(b == min(2 * a, PROBE_MAX) for a, b in zip(gaps[:-1], gaps[1:], strict=True))
    assert all(rest[p:p + 2] == [1, 2] for p in probes)  # a slower first call ends a probe


def test_a_new_hog_moves_to_serial_within_a_few_calls_and_back_after_it(machine):
    machine.run(200)                                     # threaded, probing rarely
    machine.cost[2] = 3.0                                # a hog: threads 3x slower than 1
    ran = machine.run(100)
    switch = ran.index(1)
    assert switch <= WINDOW - 1                          # the mean sees it at once
    assert ran[switch:switch + 2 * WINDOW] == [1] * (2 * WINDOW)
    assert ran[switch:].count(2) <= 2 * WINDOW           # only probes of the threads
    machine.cost[2] = 0.5                                # the hog ends
    ran = machine.run(PROBE_MAX + 2 * WINDOW)
    back = len(ran) - ran[::-1].index(1)                 # after the last serial call
    assert ran[back:] == [2] * (len(ran) - back) and len(ran) - back > PROBE_FIRST


def test_a_hog_that_stalls_one_threaded_call_in_three_moves_to_serial(machine):
    """Beside a hog most threaded calls stay fast and one in a few waits a scheduler slice:
    the mean (2.0 per call here, against 1.0 serial) decides, not the median (0.5)."""
    assert machine.run(200)[-1] == 2                     # threaded
    machine.pattern[2] = iter([0.5, 0.5, 5.0] * 200)
    ran = machine.run(60)
    assert ran[-40:].count(1) >= 40 - 2 * WINDOW         # serial, but for probes


def test_a_noisy_serial_kernel_beside_a_hog_probes_the_threads_rarely(machine):
    """Beside a hog the serial calls stall now and then too: that is no reason to re-time
    the threads (which the hog slows more), so probes stay within `PROBE_COST`'s budget."""
    machine.run(200)                                     # threaded
    machine.pattern[1] = iter([1.0, 1.0, 1.0, 6.0] * 1000)
    machine.pattern[2] = iter([0.5, 0.5, 5.0] * 1000)
    ran = machine.run(3000)
    assert ran[-2000:].count(2) <= 0.02 * 2000           # 0.54 when a slow serial call probed


def test_hysteresis_keeps_the_kernel_within_the_margin(machine):
    machine.cost = {1: 1.0, 2: 0.95}                     # threads 5 % faster: keep serial
    machine.run(20)
    (site,) = threads._sites.values()
    for cost in (0.95, 0.92, 1.05, 0.96):                # noise inside the margin
        machine.cost[2] = cost
        ran = machine.run(60)
        assert site.current == 1 and ran.count(2) <= 2 * WINDOW   # probes only
    machine.cost[2] = 0.8                                # 20 % faster: worth it
    machine.run(200)
    assert site.current == 2


def test_sites_are_timed_apart_and_a_setting_overrides_timing(machine, monkeypatch):
    machine.cost[2] = 3.0
    assert machine.run(20)[-1] == 1                      # this site: serial
    other = Machine(serial=1.0, threaded=0.5)
    monkeypatch.setattr(threads, "clock", other.clock)
    assert other.run(20, work=10)[-1] == 2               # 10x the work per car: its own
    assert threads.choice_counts()[2] >= 10
    monkeypatch.setenv(ENV_VAR, "2")
    assert machine.run(5) == [2] * 5                     # fixed: no timing, threaded
    monkeypatch.setenv(ENV_VAR, "1")
    assert machine.run(5) == [1] * 5
    threads.reset_choices()
    assert threads.choice_counts() == {}


def test_pick_kernel_sets_numba_threads(monkeypatch):
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("numba has one thread")
    monkeypatch.setenv(ENV_VAR, "2")
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        assert pick_kernel(MIN, "serial", "parallel", MIN) == "parallel"
        assert numba.get_num_threads() == 2
    finally:
        numba.set_num_threads(before)


def test_step_is_the_same_with_any_thread_count(monkeypatch):
    """Cars are independent: the serial and threaded kernels give bit-identical states."""
    rng = np.random.default_rng(0)
    n = MIN + 3
    state = rng.normal(0, 0.01, (n, 4))
    k_a, c_a = rng.uniform(-2500, 5000, n), rng.uniform(-600, 600, n)
    x_r = rng.normal(0, 0.01, (n, 10))
    out = {}
    for setting in ("1", "2", "auto"):
        monkeypatch.setenv(ENV_VAR, setting)
        out[setting] = quarter_car.step(state, k_a, c_a, x_r, PAPER, 0.01)[0]
    np.testing.assert_array_equal(out["1"], out["2"])
    np.testing.assert_array_equal(out["1"], out["auto"])
