"""Replay buffer: ring wrap-around, truncation vs termination, saving."""

import numpy as np
import pytest
import torch

from realant_edu.rl.buffer import ReplayBuffer
from realant_edu.rl.collect import EnvCollector
from realant_edu.rl.td3 import TD3, TD3Config


def _fill(buf, n, start=0):
    for i in range(start, start + n):
        buf.add(np.full(3, i), np.full(2, -i), float(i), np.full(3, i + 1), terminated=(i % 4 == 3))


def test_wrap_around_keeps_the_newest_transitions():
    buf = ReplayBuffer(3, 2, capacity=5)
    _fill(buf, 7)
    assert len(buf) == 5 and buf.total == 7 and buf.next == 2
    assert sorted(buf.rew.tolist()) == [2, 3, 4, 5, 6]  # 0 and 1 were overwritten
    np.testing.assert_array_equal(buf.obs[0], [5, 5, 5])  # row 0 now holds transition 5
    np.testing.assert_array_equal(buf.next_obs[0], [6, 6, 6])
    assert buf.terminated[buf.rew == 3] == 1 and buf.terminated[buf.rew == 6] == 0
    batch = buf.sample(1000, np.random.default_rng(0))
    assert set(batch["rew"].tolist()) == {2, 3, 4, 5, 6}  # never a stale or empty row
    np.testing.assert_array_equal(batch["next_obs"][:, 0], batch["rew"] + 1)  # rows stay aligned


def test_drop_newest_rolls_back_exactly_before_the_ring_wraps():
    buf = ReplayBuffer(3, 2, capacity=10)
    _fill(buf, 7)
    buf.drop_newest(3)
    assert len(buf) == 4 and buf.next == 4 and buf.total == 4
    _fill(buf, 2, start=4)
    assert buf.rew[:6].tolist() == [0, 1, 2, 3, 4, 5]
    wrapped = ReplayBuffer(3, 2, capacity=5)
    _fill(wrapped, 7)
    wrapped.drop_newest(2)  # overwritten rows are gone: keep the rows, roll back the count
    assert len(wrapped) == 5 and wrapped.total == 5


def test_save_load_round_trip_and_corrupt_file(tmp_path):
    buf = ReplayBuffer(3, 2, capacity=5)
    _fill(buf, 7)
    buf.save(tmp_path / "r.npz")
    again = ReplayBuffer.load(tmp_path / "r.npz")
    for k in ReplayBuffer.FIELDS:
        np.testing.assert_array_equal(getattr(again, k), getattr(buf, k))
    assert (again.size, again.next, again.total) == (5, 2, 7)
    _fill(buf, 1, 7), _fill(again, 1, 7)  # and it keeps wrapping in the same place
    np.testing.assert_array_equal(again.rew, buf.rew)
    (tmp_path / "bad.npz").write_bytes(b"not a zip file at all")
    with pytest.raises(ValueError, match="cannot read replay buffer"):
        ReplayBuffer.load(tmp_path / "bad.npz")
    with pytest.raises(ValueError, match="empty replay buffer"):
        ReplayBuffer(3, 2, 4).sample(2, np.random.default_rng(0))


def test_time_limit_truncation_bootstraps_and_termination_does_not():
    import gymnasium as gym

    env = gym.make("RealAnt-Stand-v0")
    ep = EnvCollector(env).collect_episode(None, seed=0)
    assert len(ep) == 200 and ep.truncated[-1] and not ep.terminated.any()
    buf = ReplayBuffer(116, 8, 1000)
    for t in range(len(ep)):
        buf.add(ep.obs[t], ep.act[t], ep.rew[t], ep.next_obs[t], ep.terminated[t])
    assert buf.terminated[len(ep) - 1] == 0  # the last step of a truncated episode is stored as non-terminal
    agent = TD3(116, 8, TD3Config(hidden=(16, 16, 16), policy_noise=0.0))
    with torch.no_grad():
        agent.critic_target.w_out.zero_()
        agent.critic_target.b_out.fill_(4.0)  # Q' = 4 everywhere
    last = {k: torch.from_numpy(getattr(buf, k)[[len(ep) - 1]]) for k in ReplayBuffer.FIELDS}
    y_truncated = agent.target(last)
    torch.testing.assert_close(y_truncated, last["rew"] + 0.99 * 4.0)  # bootstraps
    last["terminated"] = torch.ones(1)
    torch.testing.assert_close(agent.target(last), last["rew"])  # a true end does not
    env.close()
