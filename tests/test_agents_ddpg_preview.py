"""The fast-preview preset: the observation set reaches the env, the policy and its file."""

import numpy as np
import pytest

from suspensionlab.agents.ddpg.presets import FAST, PREVIEW_SCALE, preset
from suspensionlab.agents.ddpg.trainer import Trainer, block_scale
from suspensionlab.common.validation import InputError
from suspensionlab.controllers.policy import load_policy_file


def test_block_scale_expands_one_value_per_block():
    scale = block_scale((1, 2, 3, 4, 5, 6, 7), "preview:3", 4, 1)
    assert scale == (1, 2, 3, 4, 5, 6, 7, 7, 7)
    assert block_scale((1, 2, 3, 4, 5, 6), "paper", 8, 2) == (1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6)
    assert block_scale(tuple(range(9)), "preview:3", 4, 1) == tuple(range(9))
    with pytest.raises(InputError, match="obs_scale"):
        block_scale((1, 2, 3), "preview:3", 4, 1)


def test_fast_preview_trains_on_its_observation_and_saves_it(tmp_path):
    cfg = preset("fast-preview", observation="preview:5", episodes=1, envs=2, steps=20,
                 batch_size=16, learning_starts=16, buffer_size=200, validation_roads=2,
                 minutes=None)
    assert cfg.obs_scale == (*FAST.obs_scale, PREVIEW_SCALE)
    trainer = Trainer(cfg, tmp_path / "run", progress=False, tensorboard=False)
    assert trainer.obs_dim == 11
    result = trainer.train()
    assert result.policy.observation == "preview:5"
    loaded = load_policy_file(tmp_path / "run" / "best_policy.safetensors")
    assert loaded.observation == "preview:5"
    obs = np.zeros((1, 11))
    np.testing.assert_allclose(loaded.act(obs), result.policy.act(obs), atol=1e-6)
    with pytest.raises(InputError, match="observation"):
        preset("fast", observation="preview:0")
