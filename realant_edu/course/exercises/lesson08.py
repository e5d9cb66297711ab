"""Lesson 08 (SAC and REDQ): the soft target with its entropy term, and REDQ's target over a
random subset of an ensemble.

References: :func:`realant_edu.rl.sac.soft_target` and :func:`realant_edu.rl.redq.redq_target`.
"""

from __future__ import annotations

import numpy as np
import torch

from realant_edu.course.check import Exercise, WrongAnswer, close, register
from realant_edu.course.exercises.lesson07 import B, _tensor
from realant_edu.rl.redq import redq_target
from realant_edu.rl.sac import soft_target


def _common(rng: np.random.Generator):
    rew = torch.as_tensor(rng.normal(0, 0.1, B), dtype=torch.float32)
    terminated = torch.as_tensor((rng.random(B) < 0.25).astype(np.float32))
    next_log_pi = torch.as_tensor(rng.normal(-4, 2, B), dtype=torch.float32)
    return rew, terminated, next_log_pi


def _test_soft_target(f, rng: np.random.Generator) -> None:
    for alpha, gamma in ((0.2, 0.99), (1.0, 0.9), (0.0, 0.99)):
        rew, d, lp = _common(rng)
        next_q = torch.as_tensor(rng.normal(0, 1, (2, B)), dtype=torch.float32)
        want = soft_target(rew, d, next_q, lp, alpha, gamma)
        got = _tensor(f(rew.clone(), d.clone(), next_q.clone(), lp.clone(), alpha, gamma), "your soft target", (B,))
        qmin = next_q.min(0).values
        close(got, want, 1e-5, f"your SAC target (alpha {alpha}, gamma {gamma})", diagnoses=[
            (rew + gamma * (1 - d) * (qmin + alpha * lp), "SUBTRACT alpha log pi: log pi is negative for a spread-out "
                                                         "policy, so -alpha log pi is an entropy BONUS"),
            (rew + gamma * (1 - d) * qmin - alpha * lp, "the entropy term belongs to the next state: inside the "
                                                        "discounted, (1 - terminated) part"),
            (rew + gamma * (1 - d) * (next_q.mean(0) - alpha * lp), "SAC also takes the MIN of its two critics"),
            (rew + gamma * (1 - d) * qmin, "add the entropy term, - alpha log pi(a'|s')"),
        ])


def redq_subset_target(rew, terminated, next_q_all, subset, next_log_pi, alpha: float, gamma: float):
    """REDQ's target from all N target critics' values (N, B) and the sampled indices ``subset``."""
    return redq_target(rew, terminated, next_q_all[subset], next_log_pi, alpha, gamma)


def _test_redq_target(f, rng: np.random.Generator) -> None:
    for n, m in ((10, 2), (5, 2), (10, 3)):
        rew, d, lp = _common(rng)
        alpha, gamma = 0.2, 0.99
        next_q_all = torch.as_tensor(rng.normal(0, 1, (n, B)), dtype=torch.float32)
        subset = torch.as_tensor(rng.choice(n, m, replace=False))
        want = redq_subset_target(rew, d, next_q_all, subset, lp, alpha, gamma)
        got = _tensor(f(rew.clone(), d.clone(), next_q_all.clone(), subset.clone(), lp.clone(), alpha, gamma),
                      "your REDQ target", (B,))
        close(got, want, 1e-5, f"your REDQ target (N = {n}, subset {subset.tolist()})", diagnoses=[
            (redq_target(rew, d, next_q_all, lp, alpha, gamma), "take the min over the sampled SUBSET only, "
                                                                "next_q_all[subset]: the min of all N is far too pessimistic"),
            (redq_target(rew, d, next_q_all[:m], lp, alpha, gamma), "use the sampled indices, not the first M critics"),
            (rew + gamma * (1 - d) * (next_q_all[subset].mean(0) - alpha * lp), "the MIN over the subset, not the mean"),
        ])


register(
    Exercise(
        id="l08_soft_target",
        title="SAC's soft target",
        reference=soft_target,
        tests=[_test_soft_target],
        wrong_answers=[WrongAnswer(lambda r, d, q, lp, a, g: r + g * (1 - d) * (q.min(0).values + a * lp),
                                   "SUBTRACT alpha log pi")],
        points=2,
    ),
    Exercise(
        id="l08_redq_target",
        title="REDQ's target over a random subset",
        reference=redq_subset_target,
        tests=[_test_redq_target],
        wrong_answers=[WrongAnswer(lambda r, d, q, s, lp, a, g: redq_target(r, d, q, lp, a, g), "SUBSET only")],
        points=2,
    ),
)
