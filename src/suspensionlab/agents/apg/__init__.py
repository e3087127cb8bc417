"""APG: a policy trained by analytic policy gradient through the differentiable quarter car.

No critic and no exploration noise: the closed loop of the paper protocol (the seed's
quarter car and actuator, 0.01 s steps, RK4) is differentiated exactly with respect to the
actor's weights (backpropagation through time), and the actor takes Adam steps on the
true-time comfort objective over fresh seeded roads. Made for road-preview actors, whose
dozens of inputs a critic learns slowly; a causal actor (``apg``) trains in seconds.

=================  ==========================================================
module             job
=================  ==========================================================
``config``         `APGConfig`, presets ``apg-preview`` and ``apg`` (causal)
``closed_loop``    `CarMatrices`: linear equations and RK4 step maps
``adjoint``        the quarter car's paper-protocol loop in numpy, its hand-written adjoint
``policy_net``     the actor (fixed input map, ReLU MLP, tanh) and its export
``car_config``     `CarAPGConfig` and the car presets ``apg-half``, ``apg-full``
``cars``           APG on the half and full car through `rollout.differentiable`
``car_randomise``  the car trainer's domain randomisation, per group of roads
``comfort``        the car trainer's objective: seat Wk, We pitch/roll, deflection, tyre
``trainer``        iterations, validation, checkpoints, resume
``export``         the shipped ``pretrained-preview`` file and its JSON
=================  ==========================================================

Names are imported lazily so that the CLI does not import torch.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "APGConfig": "config", "PRESETS": "config", "preset": "config",
    "CarMatrices": "closed_loop", "run": "adjoint",
    "PreviewActor": "policy_net", "input_map": "policy_net", "APGTrainer": "trainer",
    "TrainResult": "trainer", "write_pretrained_preview": "export",
    "CarAPGConfig": "cars", "CarAPGTrainer": "cars",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
