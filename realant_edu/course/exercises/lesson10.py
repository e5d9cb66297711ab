"""Lesson 10 (experiments): summarising evaluation episodes as a score.

The score is the Hugging Face Deep RL course's pass metric, mean minus standard deviation
over the evaluation episodes (population standard deviation): a policy that is good only
sometimes scores low.
"""

from __future__ import annotations

import numpy as np

from realant_edu.course.check import Exercise, Wrong, WrongAnswer, close, register


def score(values) -> float:
    """mean - std (ddof 0) of evaluation results, e.g. metres walked in each episode."""
    v = np.asarray(values, dtype=np.float64)
    if v.size == 0:
        raise ValueError("no evaluation results to score: evaluate at least one episode")
    return float(v.mean() - v.std())


def _test_score(f, rng: np.random.Generator) -> None:
    cases = [np.array([1.0, 1.0, 1.0]), np.array([0.5, 1.5]), rng.normal(1.2, 0.3, 10), rng.uniform(-0.2, 2, 5)]
    for v in cases:
        want = score(v)
        close(f(v.copy()), want, 1e-9, f"your score of {np.round(v, 3).tolist()}", diagnoses=[
            (v.mean() + v.std(), "SUBTRACT the spread: an unreliable policy should score lower"),
            (v.mean() - v.std(ddof=1), "use the population standard deviation (np.std's default, ddof=0)"),
            (v.mean(), "subtract the standard deviation from the mean"),
        ])


def _test_empty(f, rng: np.random.Generator) -> None:
    try:
        got = f(np.array([]))
    except ValueError:
        return
    if got is not None and np.isfinite(got):
        raise Wrong(f"the score of no episodes is {got!r}: raise ValueError instead (there is nothing to score)")


register(
    Exercise(
        id="l10_score",
        title="mean minus standard deviation",
        reference=score,
        tests=[_test_score],
        wrong_answers=[WrongAnswer(lambda v: float(np.mean(v) + np.std(v)), "SUBTRACT the spread"),
                       WrongAnswer(lambda v: float(np.mean(v) - np.std(v, ddof=1)), "ddof=0")],
    ),
)
