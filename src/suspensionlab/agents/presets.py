"""Every training preset by name, with the trainer that runs it: the registry
``suspensionlab train --preset`` reads (light: it imports no trainer).

Each trainer defines its presets' configs in its own module (`config_module`: a ``PRESETS``
dict of name → config and a ``preset(name, **overrides)``); tests/test_agents_presets.py
checks that every trainer's ``PRESETS`` are exactly its names here.
"""

from __future__ import annotations

from ..common.validation import require

TRAINER_PRESETS: dict[str, tuple[str, ...]] = {
    "suspensionlab.agents.ddpg": ("paper", "fast", "fast-half", "fast-full", "fast-preview",
                                  "fast-robust"),
    "suspensionlab.agents.apg": ("apg-preview", "apg"),
    "suspensionlab.agents.apg.cars": ("apg-half", "apg-full"),
}
"""Trainer (its module, `run_folder.RunKind.trainer`) → the names of its presets."""

CONFIG_MODULES: dict[str, str] = {
    "suspensionlab.agents.ddpg": "suspensionlab.agents.ddpg.presets",
    "suspensionlab.agents.apg": "suspensionlab.agents.apg.config",
    "suspensionlab.agents.apg.cars": "suspensionlab.agents.apg.car_config",
}
"""Trainer → the module of its config class, ``PRESETS`` and ``preset``."""

PRESET_NAMES: tuple[str, ...] = tuple(n for names in TRAINER_PRESETS.values() for n in names)
"""Every preset, each trainer's in turn."""


def trainer_of(preset: str) -> str:
    """The trainer that runs `preset` (`InputError` for an unknown name)."""
    for trainer, names in TRAINER_PRESETS.items():
        if preset in names:
            return trainer
    require(False, "preset", preset, f"one of {', '.join(PRESET_NAMES)}")
    raise AssertionError  # unreachable
