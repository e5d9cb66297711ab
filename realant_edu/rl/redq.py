"""REDQ: Randomized Ensembled Double Q-learning (Chen, Wang, Zhou and Ross, ICLR 2021).

SAC-based, as in the REDQ paper (Alg. 2), not TD3-based as in the RealAnt repository:
- an ensemble of N = 10 critics, all trained on the same batch each step;
- the target uses the min over a random subset of M = 2 target critics (only those two are
  evaluated), minus the entropy term;
- a high update-to-data ratio (2000 updates per 200-step episode, UTD 10);
- the actor maximises the MEAN of all N critics, and is updated once every
  ``policy_delay`` critic updates: 10, once per environment step at UTD 10, as the REDQ code's
  once per G = 20 at UTD 20;
- SAC's automatic temperature, started at alpha = 0.05 instead of 1 (see ``SACConfig``).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from realant_edu.rl.common import AgentConfig, adam, as_tensors, obs_tensor
from realant_edu.rl.nets import SquashedGaussianActor, make_critic, polyak_


@dataclass
class REDQConfig(AgentConfig):
    """REDQ hyperparameters (Chen et al. 2021; the RealAnt paper's 10 critics and 2000 updates)."""

    n_critics: int = 10
    """N, critics in the ensemble"""
    n_target: int = 2
    """M, target critics sampled at random for the min in the target"""
    policy_delay: int = 10
    """update the actor and temperature once every this many critic updates (10: once per env step)"""
    init_alpha: float = 0.05
    """initial temperature alpha (0.05, not 1: see SACConfig); runs of stand and sleep default to 0.0005"""
    target_entropy: float | None = None
    """entropy target of the temperature loss; None means -act_dim"""
    vectorised: bool = True
    """stacked critic weights and batched matmuls; --no-vectorised loops over N networks (baseline)"""
    updates_per_episode: int = 2000
    """gradient steps in the block after each collected episode"""


def redq_target(rew: torch.Tensor, terminated: torch.Tensor, next_q_subset: torch.Tensor,
                next_log_pi: torch.Tensor, alpha: float, gamma: float) -> torch.Tensor:
    """y = r + gamma (1 - terminated) (min_{i in M} Q'_i(s', a') - alpha log pi(a'|s')) (REDQ eq. 2).

    next_q_subset is (M, B): the target critics of the sampled subset M only.
    """
    return rew + gamma * (1.0 - terminated) * (next_q_subset.min(0).values - alpha * next_log_pi)


class REDQ(nn.Module):
    """Actor pi(a|s), N critics with targets (one vectorised ensemble), log alpha."""

    def __init__(self, obs_dim: int, act_dim: int, cfg: REDQConfig = REDQConfig(), seed: int = 0):
        super().__init__()
        if not 1 <= cfg.n_target <= cfg.n_critics:
            raise ValueError(f"n_target must be in [1, n_critics={cfg.n_critics}], got {cfg.n_target}")
        self.cfg, self.obs_dim, self.act_dim = cfg, obs_dim, act_dim
        self.generator = torch.Generator().manual_seed(seed)
        g = self.generator
        self.actor = SquashedGaussianActor(obs_dim, act_dim, cfg.hidden, cfg.dense, g)
        self.critic = make_critic(cfg.n_critics, obs_dim, act_dim, cfg.hidden, cfg.dense, cfg.vectorised, g,
                                  cfg.matmul_dtype)
        self.critic_target = copy.deepcopy(self.critic).requires_grad_(False)
        self.log_alpha = nn.Parameter(torch.tensor(float(np.log(cfg.init_alpha))))
        self.target_entropy = -float(act_dim) if cfg.target_entropy is None else cfg.target_entropy
        self.optimizers = {"actor": adam(self.actor.parameters(), cfg.lr),
                           "critic": adam(self.critic.parameters(), cfg.lr),
                           "alpha": adam([self.log_alpha], cfg.lr)}
        self.updates = 0

    @torch.no_grad()
    def act(self, obs: np.ndarray, deterministic: bool = False) -> np.ndarray:
        """a ~ pi(.|s) while collecting; a = tanh(mu(s)) when deterministic (evaluation)."""
        a, _ = self.actor(obs_tensor(obs), deterministic, self.generator)
        return a[0].numpy()

    def sample_subset(self) -> torch.Tensor:
        """M distinct critic indices drawn uniformly from the N."""
        return torch.randperm(self.cfg.n_critics, generator=self.generator)[: self.cfg.n_target]

    @torch.no_grad()
    def target(self, b: dict[str, torch.Tensor], subset: torch.Tensor) -> torch.Tensor:
        """The critic target y of a batch, with the min over the target critics in ``subset``."""
        next_act, next_log_pi = self.actor(b["next_obs"], generator=self.generator)
        next_q_subset = self.critic_target(b["next_obs"], next_act, idx=subset)  # (M, B)
        return redq_target(b["rew"], b["terminated"], next_q_subset, next_log_pi,
                           self.log_alpha.exp().item(), self.cfg.gamma)

    def update(self, batch: dict[str, np.ndarray]) -> dict[str, float]:
        """One step of all N critics on the same target; every policy_delay steps actor and alpha."""
        b, c = as_tensors(batch), self.cfg
        y = self.target(b, self.sample_subset())
        q = self.critic(b["obs"], b["act"])  # (N, B)
        critic_loss = (q - y).pow(2).mean(1).sum()  # sum over i of MSE_i: each critic its own loss
        self.optimizers["critic"].zero_grad(set_to_none=True)
        critic_loss.backward()
        self.optimizers["critic"].step()
        polyak_(self.critic_target, self.critic, c.tau)
        self.updates += 1
        info = {"critic_loss": critic_loss.item() / c.n_critics}
        if self.updates % c.policy_delay == 0:
            # Actor: minimise E[alpha log pi(a|s) - mean_i Q_i(s, a)] over ALL N critics (REDQ Alg. 2, l. 13).
            alpha = self.log_alpha.exp().detach()
            actor_params = list(self.actor.parameters())
            act, log_pi = self.actor(b["obs"], generator=self.generator)
            actor_loss = (alpha * log_pi - self.critic(b["obs"], act).mean(0)).mean()
            self.optimizers["actor"].zero_grad(set_to_none=True)
            actor_loss.backward(inputs=actor_params)
            self.optimizers["actor"].step()
            alpha_loss = -(self.log_alpha * (log_pi.detach() + self.target_entropy)).mean()
            self.optimizers["alpha"].zero_grad(set_to_none=True)
            alpha_loss.backward()
            self.optimizers["alpha"].step()
            info.update(actor_loss=actor_loss.item(), alpha=alpha.item())
        return info
