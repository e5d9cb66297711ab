"""TD3: Twin Delayed DDPG (Fujimoto, van Hoof and Meger, 2018).

Read top to bottom: the config, the target (clipped double-Q with target policy smoothing),
then one gradient step. The two critics are one vectorised ``QEnsemble`` of size 2.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from realant_edu.rl.common import AgentConfig, adam, as_tensors, obs_tensor
from realant_edu.rl.nets import DeterministicActor, QEnsemble, polyak_


@dataclass
class TD3Config(AgentConfig):
    """TD3 hyperparameters (Fujimoto et al. 2018, with the RealAnt paper's Adam 3e-4, batch 256)."""

    policy_noise: float = 0.2
    """std of the target policy smoothing noise (action units)"""
    noise_clip: float = 0.5
    """target smoothing noise is clipped to [-noise_clip, noise_clip]"""
    exploration_noise: float = 0.1
    """std of the Gaussian noise added to actions while collecting"""
    policy_delay: int = 2
    """update the actor and the targets every this many critic updates (the RealAnt code used 1)"""


def clipped_double_q_target(rew: torch.Tensor, terminated: torch.Tensor, next_q: torch.Tensor,
                            gamma: float) -> torch.Tensor:
    """y = r + gamma (1 - terminated) min_i Q'_i(s', a~'), with next_q of shape (2, B).

    Truncated steps have terminated = 0, so they bootstrap (TD3 paper, eq. 10).
    """
    return rew + gamma * (1.0 - terminated) * next_q.min(0).values


class TD3(nn.Module):
    """Actor pi(s), critics Q_1, Q_2, their targets, and one Adam each for actor and critics."""

    def __init__(self, obs_dim: int, act_dim: int, cfg: TD3Config = TD3Config(), seed: int = 0):
        super().__init__()
        self.cfg, self.obs_dim, self.act_dim = cfg, obs_dim, act_dim
        self.generator = torch.Generator().manual_seed(seed)
        g = self.generator
        self.actor = DeterministicActor(obs_dim, act_dim, cfg.hidden, cfg.dense, g)
        self.critic = QEnsemble(2, obs_dim, act_dim, cfg.hidden, cfg.dense, g, cfg.matmul_dtype)
        self.actor_target = copy.deepcopy(self.actor).requires_grad_(False)
        self.critic_target = copy.deepcopy(self.critic).requires_grad_(False)
        self.optimizers = {"actor": adam(self.actor.parameters(), cfg.lr),
                           "critic": adam(self.critic.parameters(), cfg.lr)}
        self.updates = 0

    @torch.no_grad()
    def act(self, obs: np.ndarray, deterministic: bool = False) -> np.ndarray:
        """a = pi(s), plus N(0, exploration_noise^2) unless deterministic, clipped to [-1, 1]."""
        a = self.actor(obs_tensor(obs))[0]
        if not deterministic:
            a = a + self.cfg.exploration_noise * torch.randn(a.shape, generator=self.generator)
        return a.clamp(-1.0, 1.0).numpy()

    @torch.no_grad()
    def target(self, b: dict[str, torch.Tensor]) -> torch.Tensor:
        """The critic target y of a batch (target policy smoothing + clipped double Q)."""
        c = self.cfg
        noise = torch.randn(b["act"].shape, generator=self.generator) * c.policy_noise
        clipped_noise = noise.clamp(-c.noise_clip, c.noise_clip)
        next_act = (self.actor_target(b["next_obs"]) + clipped_noise).clamp(-1.0, 1.0)
        next_q = self.critic_target(b["next_obs"], next_act)  # (2, B)
        return clipped_double_q_target(b["rew"], b["terminated"], next_q, c.gamma)

    def update(self, batch: dict[str, np.ndarray]) -> dict[str, float]:
        """One critic step; every policy_delay steps also an actor step and the Polyak update."""
        b, c = as_tensors(batch), self.cfg
        y = self.target(b)
        q = self.critic(b["obs"], b["act"])  # (2, B)
        critic_loss = (q - y).pow(2).mean(1).sum()  # MSE_1 + MSE_2
        self.optimizers["critic"].zero_grad(set_to_none=True)
        critic_loss.backward()
        self.optimizers["critic"].step()
        self.updates += 1
        info = {"critic_loss": critic_loss.item()}
        if self.updates % c.policy_delay == 0:
            # Deterministic policy gradient through Q_1 only (TD3 paper, Alg. 1).
            actor_params = list(self.actor.parameters())
            actor_loss = -self.critic(b["obs"], self.actor(b["obs"]), idx=torch.tensor([0]))[0].mean()
            self.optimizers["actor"].zero_grad(set_to_none=True)
            actor_loss.backward(inputs=actor_params)
            self.optimizers["actor"].step()
            polyak_(self.actor_target, self.actor, c.tau)
            polyak_(self.critic_target, self.critic, c.tau)
            info["actor_loss"] = actor_loss.item()
        return info
