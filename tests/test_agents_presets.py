"""The preset registry (`agents.presets`): every trainer's presets are exactly its names
there, each trainer has a run-folder kind and a runner in `train`, and each preset builds."""

from __future__ import annotations

import importlib

import pytest

from suspensionlab.agents import presets, run_folder
from suspensionlab.commands import train


def test_each_trainers_presets_are_its_names_in_the_registry():
    for trainer, names in presets.TRAINER_PRESETS.items():
        module = importlib.import_module(presets.CONFIG_MODULES[trainer])
        assert tuple(module.PRESETS) == names
    assert len(set(presets.PRESET_NAMES)) == len(presets.PRESET_NAMES)


def test_every_trainer_has_a_run_folder_kind_and_a_runner():
    assert set(presets.TRAINER_PRESETS) == {k.trainer for k in run_folder.KINDS}
    assert set(train.RUNNERS) == set(presets.TRAINER_PRESETS)


@pytest.mark.parametrize("name", presets.PRESET_NAMES)
def test_each_preset_builds_and_names_its_trainer(name):
    trainer = presets.trainer_of(name)
    config = importlib.import_module(presets.CONFIG_MODULES[trainer]).preset(name)
    assert config.preset == name


def test_an_unknown_preset_is_one_line():
    from suspensionlab.common.validation import InputError

    with pytest.raises(InputError, match=r"^preset = 'nope': must be one of paper, "):
        presets.trainer_of("nope")
