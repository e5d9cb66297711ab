"""The critic targets against batches computed by hand."""

import torch

from realant_edu.rl.redq import REDQ, REDQConfig, redq_target
from realant_edu.rl.sac import soft_target
from realant_edu.rl.td3 import TD3, TD3Config, clipped_double_q_target

OBS, ACT = 6, 2


def test_td3_clipped_double_q_target_by_hand():
    rew = torch.tensor([1.0, -0.5, 0.0])
    terminated = torch.tensor([0.0, 0.0, 1.0])
    next_q = torch.tensor([[10.0, 2.0, 7.0], [12.0, -3.0, 5.0]])
    # y = r + 0.9 (1 - d) min(Q1', Q2'): 1 + 0.9*10, -0.5 + 0.9*(-3), 0 (terminal)
    y = clipped_double_q_target(rew, terminated, next_q, gamma=0.9)
    torch.testing.assert_close(y, torch.tensor([10.0, -3.2, 0.0]))


def test_redq_target_min_over_subset_by_hand():
    rew = torch.tensor([1.0, 2.0])
    terminated = torch.tensor([0.0, 0.0])
    subset_q = torch.tensor([[4.0, 1.0], [3.0, 6.0]])  # the M = 2 sampled target critics
    log_pi = torch.tensor([-2.0, 0.5])
    # y = r + gamma (min - alpha log pi): 1 + 0.5*(3 + 0.2*2), 2 + 0.5*(1 - 0.2*0.5)
    y = redq_target(rew, terminated, subset_q, log_pi, alpha=0.2, gamma=0.5)
    torch.testing.assert_close(y, torch.tensor([2.7, 2.45]))
    torch.testing.assert_close(soft_target(rew, terminated, subset_q, log_pi, 0.2, 0.5), y)


def _constant_critics(critic, values):
    """Make member i of an ensemble output values[i] for every input."""
    with torch.no_grad():
        critic.w_out.zero_()
        critic.b_out.copy_(torch.tensor(values, dtype=torch.float32).view(-1, 1, 1))


def _batch(n=4):
    g = torch.Generator().manual_seed(0)
    return {"obs": torch.randn(n, OBS, generator=g), "act": torch.rand(n, ACT, generator=g) * 2 - 1,
            "rew": torch.tensor([1.0, 0.0, -1.0, 0.5])[:n], "next_obs": torch.randn(n, OBS, generator=g),
            "terminated": torch.tensor([0.0, 1.0, 0.0, 0.0])[:n]}


def test_td3_agent_target_uses_the_smaller_target_critic():
    agent = TD3(OBS, ACT, TD3Config(hidden=(16, 16, 16)))
    _constant_critics(agent.critic_target, [5.0, 3.0])
    y = agent.target(_batch())
    torch.testing.assert_close(y, torch.tensor([1 + 0.99 * 3, 0.0, -1 + 0.99 * 3, 0.5 + 0.99 * 3]))


def test_redq_agent_min_over_a_random_pair_of_distinct_critics():
    agent = REDQ(OBS, ACT, REDQConfig(hidden=(16, 16, 16)))
    values = [float(v) for v in range(10, 20)]  # critic i predicts 10 + i
    _constant_critics(agent.critic_target, values)
    b = _batch()
    seen = set()
    for _ in range(40):
        subset = agent.sample_subset()
        assert len(set(subset.tolist())) == 2
        seen.update(subset.tolist())
        gen_state = agent.generator.get_state()
        y = agent.target(b, subset)
        agent.generator.set_state(gen_state)  # replay the same next action sample
        _, log_pi = agent.actor(b["next_obs"], generator=agent.generator)
        expected = b["rew"] + 0.99 * (1 - b["terminated"]) * (10 + subset.min() - agent.cfg.init_alpha * log_pi)
        torch.testing.assert_close(y, expected)
    assert len(seen) >= 8  # the subset really is random over the ensemble
