"""Why a SAC/REDQ run's deterministic evaluation differs from its training episodes.

Usage: .venv/bin/python docs/results/probe_policy.py RUN_FOLDER [--episodes 3]

Loads the run's checkpoint (read only) and rolls out, on the run's own evaluation resets, the
policy four ways: deterministic (a = tanh(mu), as evaluation does), sampling (as it trains),
the mean of 256 samples a step (the commands' mean without their jitter) and deterministic
plus Gaussian noise. Then the policy's mean commands on the calm states of a deterministic
episode and on the jittery states of a sampling one, its spread, and the temperature's share
of each step's reward. Prints figures; changes nothing.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from realant_edu.rl.train import episode_seed, load_policy


class MeanOfSamples:
    """a = the mean of n sampled actions: the policy's average command, without its jitter."""

    def __init__(self, agent, n: int = 256):
        self.agent, self.n = agent, n

    @torch.no_grad()
    def act(self, obs, deterministic=False):
        a, _ = self.agent.actor(torch.as_tensor(obs, dtype=torch.float32)[None].expand(self.n, -1))
        return a.mean(0).numpy()


class NoisyDeterministic:
    """a = clip(tanh(mu) + N(0, sigma)): the deterministic policy with jitter added back."""

    def __init__(self, agent, sigma: float, seed: int = 0):
        self.agent, self.sigma, self.rng = agent, sigma, np.random.default_rng(seed)

    def act(self, obs, deterministic=False):
        a = self.agent.act(obs, deterministic=True)
        return np.clip(a + self.sigma * self.rng.standard_normal(a.shape), -1, 1).astype(np.float32)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", type=Path)
    p.add_argument("--episodes", type=int, default=3)
    args = p.parse_args()
    torch.set_num_threads(1)
    cfg, collector, agent, meta = load_policy(args.run)
    if cfg.algo not in ("sac", "redq"):
        raise SystemExit(f"{args.run} is a {cfg.algo} run; this probes the squashed-Gaussian policy of sac and redq")
    print(f"{args.run}: {cfg.algo} {cfg.task}, checkpoint after {meta['loop']['episodes_done']} episodes")

    def rollout(policy, deterministic: bool, k: int):
        return collector.collect_episode(policy, episode_seed(cfg.seed, k, stream=1), deterministic)

    ways = {"deterministic": (agent, True), "sampling": (agent, False),
            "mean of 256 samples a step": (MeanOfSamples(agent), False),
            "deterministic + N(0, 0.1)": (NoisyDeterministic(agent, 0.1), False),
            "deterministic + N(0, 0.3)": (NoisyDeterministic(agent, 0.3), False)}
    for name, (policy, det) in ways.items():
        rets = [rollout(policy, det, k).ret for k in range(args.episodes)]
        print(f"  {name:28s} return {np.mean(rets):+.4f}  ({', '.join(f'{r:+.3f}' for r in rets)})")

    with torch.no_grad():
        for name, det in (("calm states (deterministic episode)", True), ("jittery states (sampling episode)", False)):
            ep = rollout(agent, det, 0)
            mu, log_std = agent.actor.net(torch.as_tensor(ep.obs)).split(agent.actor.act_dim, -1)
            print(f"  tanh(mu) on {name}: {np.round(torch.tanh(mu).mean(0).numpy(), 2)}")
        std = log_std.exp().mean(0).numpy()
        _, log_pi = agent.actor(torch.as_tensor(ep.obs))
    alpha, entropy = agent.log_alpha.detach().exp().item(), -log_pi.mean().item()
    print(f"  on the jittery states, pre-tanh std: {np.round(std, 2)}")
    print(f"  alpha {alpha:.2e} x entropy {entropy:.2f} nats (target {agent.target_entropy:g}) = "
          f"{alpha * entropy:.2e} a step, against a reward of {ep.rew.mean():.2e} a step")


if __name__ == "__main__":
    main()
