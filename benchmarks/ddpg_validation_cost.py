"""What one DDPG validation costs, its simulate against its metrics (`evaluation.metrics`).

    .venv/bin/python benchmarks/ddpg_validation_cost.py [PRESET ...]   (default: fast fast-half)

For each preset, the initial actor of ``Trainer(preset(NAME, episodes=1, envs=2,
validation_roads=20))`` on its 20 validation roads: the median CPU time (`time.process_time`,
5 rounds after a warm-up) of the validation's `simulate` and of the validation values on its
record (`validation._values`: every metric of `evaluation.metrics.metrics`, the true-time seat
weighting included). Also the control-instant seat a_w (Wk of the samples at the control
instants, as model selection computed it before it used `evaluation.metrics`) beside the
true-time value, for passive and the actor: what moved in the comfort selection.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from suspensionlab.agents.ddpg.presets import preset
from suspensionlab.agents.ddpg.trainer import Trainer
from suspensionlab.agents.ddpg.validation import _values
from suspensionlab.controllers.base import Passive
from suspensionlab.rollout.iso2631 import PITCH_FACTOR, ROLL_FACTOR, we_response, wk_weight


def control_instant_seat(record) -> float:
    """The seat's a_w [m/s²] from the samples at the control instants (Wk at 1/dt)."""
    fs, sig, total = 1.0 / record.dt, record.signals, 0.0
    for key, factor, response in (("a_seat", 1.0, None), ("a_pitch", PITCH_FACTOR, we_response),
                                  ("a_roll", ROLL_FACTOR, we_response)):
        a = sig.get(key, sig["a_b"] if key == "a_seat" else None)
        if a is not None:
            total += factor**2 * float(np.mean(wk_weight(a, fs, axis=1, response=response)**2))
    return float(np.sqrt(total))


def cpu_s(fn, rounds: int = 5) -> float:
    """Median CPU seconds of `fn()` over `rounds` calls after one warm-up call."""
    fn()
    times = []
    for _ in range(rounds):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return float(np.median(times))


def measure(name: str) -> None:
    """Print the costs and the two seat values of one preset."""
    trainer = Trainer(preset(name, episodes=1, envs=2, validation_roads=20), progress=False)
    v, policy = trainer.validation, trainer.policy()
    vehicle = v.env_config.vehicle
    rec = v.run(policy)
    t_sim = cpu_s(lambda: v.run(policy))
    t_metrics = cpu_s(lambda: _values(rec, vehicle))
    print(f"{name}: simulate {1e3 * t_sim:.1f} ms, metrics {1e3 * t_metrics:.1f} ms per "
          f"validation of {len(v.roads)} roads ({100 * t_metrics / t_sim:.1f} % of the "
          "simulate)")
    passive = v.run(Passive(vehicle.n_actuators))
    for label, r in (("passive", passive), ("initial actor", rec)):
        print(f"  {label}: seat a_w {_values(r, vehicle)['vibration_total_value']:.4f} "
              f"m/s² in true time, {control_instant_seat(r):.4f} at the control instants")


if __name__ == "__main__":
    for preset_name in sys.argv[1:] or ["fast", "fast-half"]:
        measure(preset_name)
