"""Networks (and their numpy export), replay buffer, exploration noise and its schedule."""

import numpy as np
import pytest
import torch

from suspensionlab.agents.ddpg.networks import Actor, Critic, actor_to_policy
from suspensionlab.agents.ddpg.noise import GaussianNoise, OUNoise, sigma_at
from suspensionlab.agents.ddpg.presets import PAPER
from suspensionlab.agents.ddpg.replay import ReplayBuffer
from suspensionlab.controllers.policy import load_policy_file


def test_network_shapes_are_the_seeds():
    g = torch.Generator().manual_seed(0)
    actor, critic = Actor(6, (16, 16), generator=g), Critic(6, (32, 32), generator=g)
    assert [(m.in_features, m.out_features) for m in actor.linears()] == [(6, 16), (16, 16),
                                                                         (16, 2)]
    lin = [m for m in critic.net if isinstance(m, torch.nn.Linear)]
    assert [(m.in_features, m.out_features) for m in lin] == [(8, 32), (32, 32), (32, 1)]
    assert isinstance(actor.net[-1], torch.nn.Tanh)
    out = actor(torch.randn(5, 6, generator=g) * 100)
    assert out.shape == (5, 2) and out.abs().max() <= 1
    assert critic(torch.randn(5, 6, generator=g), out).shape == (5,)


def test_init_comes_from_the_generator_only():
    torch.manual_seed(123)
    a = Actor(generator=torch.Generator().manual_seed(7))
    torch.manual_seed(456)                            # the global RNG must not matter
    b = Actor(generator=torch.Generator().manual_seed(7))
    c = Actor(generator=torch.Generator().manual_seed(8))
    for pa, pb, pc in zip(a.parameters(), b.parameters(), c.parameters(), strict=True):
        assert torch.equal(pa, pb) and not torch.equal(pa, pc)
    w = a.linears()[0].weight                         # PyTorch's default U(±1/√fan_in)
    assert w.abs().max() <= 1 / np.sqrt(6) and w.abs().max() > 0.8 / np.sqrt(6)


@pytest.mark.parametrize("scale", [None, (10.0, 4.0, 3.0, 10.0, 4.0, 3.0)])
def test_numpy_policy_matches_torch_actor(tmp_path, scale):
    actor = Actor(6, (16, 16), obs_scale=scale, generator=torch.Generator().manual_seed(3))
    # the seed's observations: velocities of 0.1–0.3 m/s (×3 without a scale, so that the
    # unscaled actor is driven as hard as the scaled one)
    obs = (np.random.default_rng(0).standard_normal((4096, 6))
           * (0.3 if scale else 1.0)).astype(np.float32)
    with torch.no_grad():
        ref32 = actor(torch.from_numpy(obs)).numpy().astype(np.float64)
        ref64 = actor.double()(torch.from_numpy(obs).double()).numpy()
    policy = actor_to_policy(actor)
    np.testing.assert_allclose(policy.act(obs), ref32, atol=1e-6, rtol=0)   # the trained net
    np.testing.assert_allclose(policy.act(obs), ref64, atol=1e-12, rtol=0)  # same arithmetic
    assert np.abs(ref32).max() > 0.2 and np.std(ref32) > 0.02   # a non-trivial output
    policy.save(tmp_path / "p.safetensors", {"note": "test"})
    back = load_policy_file(tmp_path / "p.safetensors")
    np.testing.assert_allclose(back.act(obs), ref32, atol=1e-6, rtol=0)
    assert back.observation == "paper" and back.weights[0].shape == (16, 6)


def test_replay_ring_wraps_and_samples_filled_rows():
    buf = ReplayBuffer(5, obs_dim=1, action_dim=2)
    for start in (0, 3, 6):                          # 9 rows into capacity 5: 4 overwritten
        k = 3
        ids = torch.arange(start, start + k, dtype=torch.float32)
        buf.add(ids[:, None], ids[:, None].repeat(1, 2), ids, ids[:, None] + 0.5,
                torch.zeros(k))
    assert len(buf) == 5 and buf.pos == 4
    assert sorted(buf.data[:, 0].tolist()) == [4.0, 5.0, 6.0, 7.0, 8.0]
    obs, act, r, nxt, term = buf.sample(2000, torch.Generator().manual_seed(0))
    assert set(obs[:, 0].tolist()) == {4.0, 5.0, 6.0, 7.0, 8.0}
    torch.testing.assert_close(r, obs[:, 0])          # rows stay together
    torch.testing.assert_close(nxt[:, 0], obs[:, 0] + 0.5)
    torch.testing.assert_close(act, obs.repeat(1, 2))
    other = ReplayBuffer(5, obs_dim=1, action_dim=2)
    other.load_state_dict(buf.state_dict())
    assert torch.equal(other.data, buf.data) and (other.pos, other.size) == (4, 5)


def test_replay_sampling_only_sees_stored_rows():
    buf = ReplayBuffer(1000, obs_dim=2)
    buf.add(torch.ones(3, 2), torch.ones(3, 2), torch.ones(3), torch.ones(3, 2), torch.ones(3))
    obs, *_ = buf.sample(500, torch.Generator().manual_seed(1))
    assert torch.all(obs == 1)                       # never an empty (zero) row


def test_gaussian_noise_statistics_and_reproducibility():
    noise = GaussianNoise(4000, 2)
    x = noise.sample(0.3, torch.Generator().manual_seed(0))
    # std of 8000 N(0, 0.09) draws: 0.3 ± 3·0.3/sqrt(2·8000)
    assert abs(float(x.std()) - 0.3) < 3 * 0.3 / np.sqrt(16000)
    assert abs(float(x.mean())) < 3 * 0.3 / np.sqrt(8000)
    y = noise.sample(0.3, torch.Generator().manual_seed(0))
    assert torch.equal(x, y)


def test_ou_noise_stationary_std():
    theta, dt, sigma = 0.15, 0.01, 0.5
    noise = OUNoise(2000, 2, theta=theta, dt=dt)
    g = torch.Generator().manual_seed(0)
    for _ in range(2000):                             # 20 s ≫ the warm-up 1/θ·... only partly
        x = noise.sample(sigma, g)
    # exact variance after n steps of x ← (1 − θdt)x + σ√dt ε from x = 0
    a = 1 - theta * dt
    var = sigma**2 * dt * (1 - a ** (2 * 2000)) / (1 - a**2)
    assert abs(float(x.var()) / var - 1) < 0.05      # 4000 samples: rel. s.e. ≈ 2.2 %
    noise.reset()
    assert torch.all(noise.x == 0)


def test_paper_noise_schedule():
    s = PAPER.noise_schedule
    assert [sigma_at(s, e) for e in (1, 99, 100, 199, 200, 499, 500, 700)] == [
        0.5, 0.5, 0.3, 0.3, 0.15, 0.15, 0.05, 0.05]


def test_model_selection_score_by_hand():
    """"claims": the worse of the two ratios to the seed's ISO E claims (min, not max);
    "velocity": −Δv. Higher is better."""
    from suspensionlab.agents.ddpg.validation import PAPER_CLAIMS, score

    assert PAPER_CLAIMS == {"velocity": -43.58, "acceleration": -17.22}
    m = {"velocity": -50.0, "acceleration": -10.0}
    assert score(m, "claims") == pytest.approx(10.0 / 17.22, rel=1e-12)      # min(1.147, 0.581)
    assert score({"velocity": -20.0, "acceleration": -30.0}, "claims") == pytest.approx(
        20.0 / 43.58, rel=1e-12)
    assert score(m, "velocity") == 50.0
    # Meeting both claims scores >= 1; a policy that meets one claim only scores below 1.
    assert score({"velocity": -43.58, "acceleration": -17.22}, "claims") == pytest.approx(1.0)
    assert score({"velocity": -60.0, "acceleration": -5.0}, "claims") < 1.0
