"""Agents flush denormal floats to zero, on every thread torch computes on: Adam's tiny second
moments would otherwise halve the update speed late in a run (benchmarks/bench_denormals.py)."""

import pytest
import torch

from realant_edu.rl.common import flush_denormals
from realant_edu.rl.redq import REDQ, REDQConfig

TINY = torch.finfo(torch.float32).tiny  # smallest normal float32, 1.2e-38


@pytest.fixture
def two_threads():
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    yield
    torch.set_num_threads(before)


def _flushed_share(x: torch.Tensor) -> float:
    """The share of x * 0.5 that came out zero, for x all denormal: torch splits the product
    between its threads, so 0.5 on two threads means one of them does not flush."""
    return float((x * 0.5 == 0).float().mean())


def test_agents_keep_no_denormals_in_adams_second_moments():
    flush_denormals(False)
    assert (torch.tensor([1e-30]) * 1e-10).item() > 0, "this CPU has no denormals to flush"
    agent = REDQ(6, 2, REDQConfig(hidden=(8, 8), n_critics=3))
    opt = agent.optimizers["actor"]
    for p in agent.actor.parameters():
        p.grad = torch.full_like(p, 1e-20)  # squared, 1e-40: a denormal without flushing
    opt.step()
    second_moments = torch.cat([s["exp_avg_sq"].flatten() for s in opt.state.values()])
    assert not ((second_moments != 0) & (second_moments.abs() < TINY)).any()


def test_every_worker_thread_flushes_not_only_the_caller(two_threads):
    """The workers exist before anything is flushed (a large op started them), as in a notebook."""
    flush_denormals(False)
    x = torch.full((1 << 21,), 1e-39)  # made while no thread flushes: every value a denormal
    assert bool((x != 0).all()) and _flushed_share(x) == 0.0, "this CPU has no denormals to flush"
    torch.set_flush_denormal(True)  # torch's own switch: the calling thread alone
    if _flushed_share(x) == 1.0:
        pytest.skip("torch computed the product on one thread here: nothing to tell apart")
    flush_denormals(True)
    assert _flushed_share(x) == 1.0
    a, b = torch.full((256, 256), 1e-30), torch.full((256, 256), 1e-10)  # the matmuls' threads too
    assert bool(((a @ b) == 0).all())
    flush_denormals(False)
    assert _flushed_share(x) == 0.0
