"""SAC: Soft Actor-Critic with automatic temperature (Haarnoja et al. 2018, "SAC: algorithms
and applications").

Read top to bottom: the config, the soft target, then one gradient step of critics, actor
and temperature. The two critics are one vectorised ``QEnsemble`` of size 2; there is no
target actor (the next action is sampled from the current policy).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from realant_edu.rl.common import AgentConfig, adam, as_tensors, obs_tensor
from realant_edu.rl.nets import QEnsemble, SquashedGaussianActor, polyak_


@dataclass
class SACConfig(AgentConfig):
    """SAC hyperparameters (Haarnoja et al. 2018, with the RealAnt paper's Adam 3e-4, batch 256).

    The temperature starts at 0.05, not at 1 as in most SAC code: the robot's rewards are a few
    hundredths a step (a walk at 0.06 m/s earns 0.06), so alpha * entropy (about 8 alpha at first)
    would outweigh them for ~80 episodes while Adam walks log alpha down at ~3e-4 a step. Measured
    in docs/results: SAC walk from alpha 1 stood still to episode 50 and never reached 0.06 m/s;
    from 0.05 its 3 seeds averaged 0.064 m/s at episode 60 and 0.103 at 90. Stand and sleep,
    whose rewards are a hundredth of walk's, start at 0.0005 (``rl.train.TASK_INIT_ALPHA``).
    """

    init_alpha: float = 0.05
    """initial temperature alpha (log alpha starts at log of this); runs of stand and sleep default to 0.0005"""
    target_entropy: float | None = None
    """entropy target of the temperature loss; None means -act_dim"""


def soft_target(rew: torch.Tensor, terminated: torch.Tensor, next_q: torch.Tensor,
                next_log_pi: torch.Tensor, alpha: float, gamma: float) -> torch.Tensor:
    """y = r + gamma (1 - terminated) (min_i Q'_i(s', a') - alpha log pi(a'|s')), a' ~ pi(.|s').

    next_q has shape (M, B); the min runs over its M members (SAC: M = 2; REDQ: the sampled
    subset). Truncated steps have terminated = 0, so they bootstrap.
    """
    return rew + gamma * (1.0 - terminated) * (next_q.min(0).values - alpha * next_log_pi)


class SAC(nn.Module):
    """Actor pi(a|s), critics Q_1, Q_2 with targets, log alpha; an Adam each."""

    def __init__(self, obs_dim: int, act_dim: int, cfg: SACConfig = SACConfig(), seed: int = 0):
        super().__init__()
        self.cfg, self.obs_dim, self.act_dim = cfg, obs_dim, act_dim
        self.generator = torch.Generator().manual_seed(seed)
        g = self.generator
        self.actor = SquashedGaussianActor(obs_dim, act_dim, cfg.hidden, cfg.dense, g)
        self.critic = QEnsemble(2, obs_dim, act_dim, cfg.hidden, cfg.dense, g, cfg.matmul_dtype)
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

    @torch.no_grad()
    def target(self, b: dict[str, torch.Tensor]) -> torch.Tensor:
        """The soft critic target y of a batch."""
        next_act, next_log_pi = self.actor(b["next_obs"], generator=self.generator)
        next_q = self.critic_target(b["next_obs"], next_act)  # (2, B)
        return soft_target(b["rew"], b["terminated"], next_q, next_log_pi, self.log_alpha.exp().item(),
                           self.cfg.gamma)

    def update(self, batch: dict[str, np.ndarray]) -> dict[str, float]:
        """One step of critics, actor and temperature, then the Polyak update of the critics."""
        b, c = as_tensors(batch), self.cfg
        y = self.target(b)
        q = self.critic(b["obs"], b["act"])
        critic_loss = 0.5 * (q - y).pow(2).mean(1).sum()  # 0.5 MSE_1 + 0.5 MSE_2 (SAC eq. 5)
        self.optimizers["critic"].zero_grad(set_to_none=True)
        critic_loss.backward()
        self.optimizers["critic"].step()

        # Actor: minimise E[alpha log pi(a|s) - min_i Q_i(s, a)], a = f(eps; s) (SAC eq. 7).
        alpha = self.log_alpha.exp().detach()
        actor_params = list(self.actor.parameters())
        act, log_pi = self.actor(b["obs"], generator=self.generator)
        actor_loss = (alpha * log_pi - self.critic(b["obs"], act).min(0).values).mean()
        self.optimizers["actor"].zero_grad(set_to_none=True)
        actor_loss.backward(inputs=actor_params)
        self.optimizers["actor"].step()

        # Temperature: minimise E[-alpha (log pi + target entropy)] (SAC eq. 18).
        alpha_loss = -(self.log_alpha * (log_pi.detach() + self.target_entropy)).mean()
        self.optimizers["alpha"].zero_grad(set_to_none=True)
        alpha_loss.backward()
        self.optimizers["alpha"].step()

        polyak_(self.critic_target, self.critic, c.tau)
        self.updates += 1
        return {"critic_loss": critic_loss.item(), "actor_loss": actor_loss.item(), "alpha": alpha.item()}
