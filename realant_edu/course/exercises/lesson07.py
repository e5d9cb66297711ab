"""Lesson 07 (TD3 from scratch): the clipped double-Q target, target policy smoothing, the
critic loss and the Polyak update, each tested on batches against the library's TD3.

References: :func:`realant_edu.rl.td3.clipped_double_q_target` and the lines of
:meth:`realant_edu.rl.td3.TD3.target` / :func:`realant_edu.rl.nets.polyak_`.
"""

from __future__ import annotations

import numpy as np
import torch

from realant_edu import robot
from realant_edu.course.check import Exercise, Wrong, WrongAnswer, as_array, close, register
from realant_edu.rl.td3 import TD3, TD3Config, clipped_double_q_target

B = 32  # batch size of the test batches


def _tensor(value, what: str, shape) -> torch.Tensor:
    if isinstance(value, torch.Tensor):
        value = value.detach().numpy()
    return torch.as_tensor(as_array(value, shape, what), dtype=torch.float32)


def _batch(rng: np.random.Generator, obs_dim: int = robot.OBS_SIZE, act_dim: int = robot.NUM_JOINTS):
    return {
        "obs": torch.as_tensor(rng.normal(0, 1, (B, obs_dim)), dtype=torch.float32),
        "act": torch.as_tensor(rng.uniform(-1, 1, (B, act_dim)), dtype=torch.float32),
        "rew": torch.as_tensor(rng.normal(0, 0.1, B), dtype=torch.float32),
        "next_obs": torch.as_tensor(rng.normal(0, 1, (B, obs_dim)), dtype=torch.float32),
        "terminated": torch.as_tensor((rng.random(B) < 0.25).astype(np.float32)),
    }


# -- the clipped double-Q target -----------------------------------------------------------
def _test_target(f, rng: np.random.Generator) -> None:
    for gamma in (0.99, 0.9):
        b = _batch(rng)
        next_q = torch.as_tensor(rng.normal(0, 1, (2, B)), dtype=torch.float32)
        want = clipped_double_q_target(b["rew"], b["terminated"], next_q, gamma)
        got = _tensor(f(b["rew"].clone(), b["terminated"].clone(), next_q.clone(), gamma), "your target y", (B,))
        r, d = b["rew"], b["terminated"]
        close(got, want, 1e-5, f"your TD3 target on a batch of {B} (gamma {gamma})", diagnoses=[
            (r + gamma * (1 - d) * next_q.max(0).values, "take the MIN of the two critics: the max overestimates"),
            (r + gamma * (1 - d) * next_q.mean(0), "take the MIN of the two critics, not their mean"),
            (r + gamma * next_q.min(0).values, "no bootstrap after a terminal step: multiply by (1 - terminated)"),
            (r + gamma * d * next_q.min(0).values, "bootstrap where terminated is 0: (1 - terminated)"),
            (r + (1 - d) * next_q.min(0).values, "discount the next value by gamma"),
        ])


# -- target policy smoothing ---------------------------------------------------------------
def smoothed_next_action(next_action: torch.Tensor, noise: torch.Tensor, noise_clip: float) -> torch.Tensor:
    """TD3's target action: a' = clip(pi'(s') + clip(noise, -c, c), -1, 1)."""
    return (next_action + noise.clamp(-noise_clip, noise_clip)).clamp(-1.0, 1.0)


def _test_smoothing(f, rng: np.random.Generator) -> None:
    cfg = TD3Config(hidden=(32, 32), batch_size=B)
    agent = TD3(robot.OBS_SIZE, robot.NUM_JOINTS, cfg, seed=int(rng.integers(1 << 30)))
    b = _batch(rng)
    state = agent.generator.get_state()
    noise = torch.randn(b["act"].shape, generator=agent.generator) * cfg.policy_noise
    agent.generator.set_state(state)
    want_y = agent.target(b)  # the library's TD3, same noise
    with torch.no_grad():
        pi_next = agent.actor_target(b["next_obs"])
        big = torch.as_tensor(rng.normal(0, 1, pi_next.shape), dtype=torch.float32)
        want_big = smoothed_next_action(pi_next, big, cfg.noise_clip)
        got_big = _tensor(f(pi_next.clone(), big.clone(), cfg.noise_clip), "your smoothed action", tuple(pi_next.shape))
        close(got_big, want_big, 1e-6, "your smoothed target actions", diagnoses=[
            ((pi_next + big).clamp(-1, 1), "clip the NOISE to [-noise_clip, noise_clip] before adding it"),
            (pi_next + big.clamp(-cfg.noise_clip, cfg.noise_clip), "clip the result to the action range [-1, 1]"),
            ((pi_next.clamp(-1, 1) + big).clamp(-cfg.noise_clip, cfg.noise_clip),
             "clip the noise to +-noise_clip and the action to +-1, not the other way round"),
        ])
        next_act = _tensor(f(pi_next.clone(), noise.clone(), cfg.noise_clip), "your smoothed action", tuple(pi_next.shape))
        y = clipped_double_q_target(b["rew"], b["terminated"], agent.critic_target(b["next_obs"], next_act), cfg.gamma)
    close(y, want_y, 1e-5, "the TD3 target built with your smoothed actions")


# -- critic loss ---------------------------------------------------------------------------
def critic_loss(q: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """TD3's critic loss: the sum over both critics of the mean squared error to y (q is (2, B))."""
    return (q - y).pow(2).mean(1).sum()


def _test_critic_loss(f, rng: np.random.Generator) -> None:
    for _ in range(3):
        q = torch.as_tensor(rng.normal(0, 1, (2, B)), dtype=torch.float32)
        y = torch.as_tensor(rng.normal(0, 1, B), dtype=torch.float32)
        want = critic_loss(q, y)
        got = _tensor(f(q.clone(), y.clone()), "your critic loss", ())
        close(got, want, 1e-5, "your critic loss", diagnoses=[
            ((q - y).pow(2).mean(), "average over the batch, but ADD the two critics' losses (each learns on its own)"),
            ((q - y).pow(2).sum(), "average over the batch: the loss should not grow with the batch size"),
            ((q - y).abs().mean(1).sum(), "square the errors"),
            ((q[0] - y).pow(2).mean(), "train BOTH critics: add the second critic's loss"),
        ])


# -- Polyak averaging ----------------------------------------------------------------------
def polyak(target: torch.Tensor, online: torch.Tensor, tau: float) -> torch.Tensor:
    """theta_target <- (1 - tau) theta_target + tau theta (library: :func:`realant_edu.rl.nets.polyak_`)."""
    return torch.lerp(target, online, tau)


def _test_polyak(f, rng: np.random.Generator) -> None:
    from realant_edu.rl.nets import DenseMLP, polyak_

    g = torch.Generator().manual_seed(int(rng.integers(1 << 30)))
    net, target = DenseMLP(6, 2, (8, 8), True, g), DenseMLP(6, 2, (8, 8), True, g)
    for tau in (0.005, 0.5):
        saved = [p.detach().clone() for p in target.parameters()]
        with torch.no_grad():
            got = [_tensor(f(t.clone(), p.detach().clone(), tau), "your averaged weights", tuple(t.shape))
                   for t, p in zip(saved, net.parameters())]
        polyak_(target, net, tau)
        for gw, tw, old, p in zip(got, target.parameters(), saved, net.parameters()):
            close(gw, tw.detach(), 1e-6, f"your target weights after one update (tau {tau})", diagnoses=[
                ((1 - tau) * p.detach() + tau * old, "tau is small: the TARGET moves a little towards the online net, "
                                                      "(1 - tau) target + tau online"),
                (p.detach(), "average, do not copy: (1 - tau) target + tau online"),
            ])
        with torch.no_grad():
            for t, old in zip(target.parameters(), saved):
                t.copy_(old)


register(
    Exercise(
        id="l07_td3_target",
        title="the clipped double-Q target",
        reference=clipped_double_q_target,
        tests=[_test_target],
        wrong_answers=[
            WrongAnswer(lambda r, d, q, g: r + g * (1 - d) * q.mean(0), "not their mean"),
            WrongAnswer(lambda r, d, q, g: r + g * q.min(0).values, "(1 - terminated)"),
        ],
        points=2,
    ),
    Exercise(
        id="l07_smoothing",
        title="target policy smoothing",
        reference=smoothed_next_action,
        tests=[_test_smoothing],
        timeout_s=120.0,  # the first TD3 built in a process warms torch up (seconds on a busy machine)
        wrong_answers=[WrongAnswer(lambda a, n, c: (a + n).clamp(-1, 1), "clip the NOISE")],
    ),
    Exercise(
        id="l07_critic_loss",
        title="the critic loss of both critics",
        reference=critic_loss,
        tests=[_test_critic_loss],
        wrong_answers=[WrongAnswer(lambda q, y: (q - y).pow(2).mean(), "ADD the two critics")],
    ),
    Exercise(
        id="l07_polyak",
        title="the Polyak update of target networks",
        reference=polyak,
        tests=[_test_polyak],
        timeout_s=120.0,
        wrong_answers=[WrongAnswer(lambda t, p, tau: (1 - tau) * p + tau * t, "tau is small")],
    ),
)
