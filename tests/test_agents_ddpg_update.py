"""The DDPG step on hand-made tensors: TD target (terminated vs truncated), losses, soft update."""

import dataclasses

import pytest
import torch

from suspensionlab.agents.ddpg.presets import PAPER
from suspensionlab.agents.ddpg.update import DDPG, soft_update_, td_target


def _agent(gamma=0.9, tau=0.01, seed=0):
    g = torch.Generator().manual_seed(seed)
    return DDPG(6, (16, 16), (32, 32), None, 1e-4, 1e-3, gamma, tau, g)


def test_td_target_of_a_failed_terminal_state_stays_finite():
    r = torch.tensor([-1.0, -0.5])
    y = td_target(r, torch.tensor([1.0, 0.0]), torch.tensor([float("nan"), 2.0]), gamma=0.9)
    assert torch.equal(y, torch.tensor([-1.0, -0.5 + 0.9 * 2.0]))


def test_td_target_bootstraps_through_truncation_only():
    r = torch.tensor([1.0, 2.0, -0.5])
    terminated = torch.tensor([0.0, 1.0, 0.0])      # env 0 and 2: alive or merely truncated
    next_q = torch.tensor([10.0, 10.0, -4.0])
    y = td_target(r, terminated, next_q, gamma=0.9)
    torch.testing.assert_close(y, torch.tensor([1.0 + 9.0, 2.0, -0.5 - 3.6]), rtol=0, atol=1e-6)


def test_update_uses_terminated_flag_and_mean_losses():
    agent = _agent(gamma=0.9)
    with torch.no_grad():                            # Q'(s', a') = 3 for every input
        for p in agent.critic_target.parameters():
            p.zero_()
        agent.critic_target.net[-1].bias.fill_(3.0)
    g = torch.Generator().manual_seed(1)
    obs, nxt = torch.randn(5, 6, generator=g), torch.randn(5, 6, generator=g)
    act = torch.rand(5, 2, generator=g) * 2 - 1
    r = torch.tensor([0.1, -0.2, 0.3, -0.4, 0.5])
    term = torch.tensor([0.0, 1.0, 0.0, 1.0, 0.0])
    with torch.no_grad():
        q = agent.critic(obs, act)
    y = r + 0.9 * 3.0 * (1 - term)                   # terminal rows: y = r
    expected = ((q - y) ** 2).mean()
    critic_loss, actor_loss = agent.update(obs, act, r, nxt, term)
    torch.testing.assert_close(critic_loss, expected, rtol=1e-6, atol=1e-9)
    assert actor_loss.shape == () and torch.isfinite(actor_loss)
    # summed instead of averaged would be 5× larger: make sure we are not there
    assert not torch.isclose(critic_loss, 5 * expected)


def test_actor_loss_is_minus_mean_q_of_updated_critic():
    agent = _agent()
    g = torch.Generator().manual_seed(2)
    obs = torch.randn(7, 6, generator=g)
    args = (obs, torch.zeros(7, 2), torch.zeros(7), torch.randn(7, 6, generator=g),
            torch.zeros(7))
    actor_before = [p.detach().clone() for p in agent.actor.parameters()]
    critic_opt_step = agent.critic_opt.step
    seen = {}

    def spy():
        critic_opt_step()
        with torch.no_grad():                        # the critic after its step, old actor
            seen["q"] = -agent.critic(obs, agent.actor(obs)).mean()

    agent.critic_opt.step = spy
    _, actor_loss = agent.update(*args)
    torch.testing.assert_close(actor_loss, seen["q"], rtol=1e-6, atol=1e-9)
    assert any(not torch.equal(a, b) for a, b in zip(actor_before, agent.actor.parameters(),
                                                      strict=True))


def test_soft_update_weights_online_by_tau():
    target = [torch.zeros(3), torch.full((2, 2), 4.0)]
    online = [torch.ones(3), torch.zeros(2, 2)]
    soft_update_(target, online, 0.01)
    torch.testing.assert_close(target[0], torch.full((3,), 0.01))
    torch.testing.assert_close(target[1], torch.full((2, 2), 3.96))
    soft_update_(target, online, 0.01)                # θ' = 0.99·0.01 + 0.01
    torch.testing.assert_close(target[0], torch.full((3,), 0.0199))


def test_update_soft_updates_both_targets_after_the_steps():
    agent = _agent(tau=0.01)
    old_t = [p.clone() for p in agent._target]
    g = torch.Generator().manual_seed(3)
    batch = (torch.randn(4, 6, generator=g), torch.rand(4, 2, generator=g),
             torch.randn(4, generator=g),
             torch.randn(4, 6, generator=g), torch.zeros(4))
    agent.update(*batch)
    for t_old, t_new, online in zip(old_t, agent._target, agent._online, strict=True):
        torch.testing.assert_close(t_new, 0.99 * t_old + 0.01 * online.detach(), rtol=1e-6,
                                   atol=1e-7)


def test_paper_preset_is_table_one():
    c = PAPER
    assert (c.actor_hidden, c.critic_hidden) == ((16, 16), (32, 32))
    assert (c.actor_lr, c.critic_lr, c.batch_size, c.buffer_size) == (1e-4, 1e-3, 512, 100_000)
    assert (c.gamma, c.tau, c.episodes, c.steps, c.envs) == (0.95, 0.01, 700, 1000, 1)
    assert c.noise == "gaussian" and c.reward == "paper" and c.w_v == 0.1
    assert c.noise_schedule == ((1, 0.5), (100, 0.3), (200, 0.15), (500, 0.05))
    assert c.updates_per_step == 1.0 and c.learning_starts == c.batch_size
    assert c.obs_scale is None and c.env_id == "suspensionlab/QuarterCarPaper-v0"


@pytest.mark.parametrize("field,value", [("gamma", 1.0), ("tau", 0.0), ("batch_size", 0),
                                         ("noise", "pink"), ("select_on", "return"),
                                         ("noise_schedule", ((2, 0.5),))])
def test_config_rejects_bad_values(field, value):
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(PAPER, **{field: value})
