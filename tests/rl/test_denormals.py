"""Agents flush denormal floats to zero: Adam's tiny second moments would otherwise halve the
update speed late in a run (benchmarks/bench_denormals.py)."""

import torch

from realant_edu.rl.redq import REDQ, REDQConfig

TINY = torch.finfo(torch.float32).tiny  # smallest normal float32, 1.2e-38


def test_agents_keep_no_denormals_in_adams_second_moments():
    torch.set_flush_denormal(False)
    assert (torch.tensor([1e-30]) * 1e-10).item() > 0, "this CPU has no denormals to flush"
    agent = REDQ(6, 2, REDQConfig(hidden=(8, 8), n_critics=3))
    opt = agent.optimizers["actor"]
    for p in agent.actor.parameters():
        p.grad = torch.full_like(p, 1e-20)  # squared, 1e-40: a denormal without flushing
    opt.step()
    second_moments = torch.cat([s["exp_avg_sq"].flatten() for s in opt.state.values()])
    assert not ((second_moments != 0) & (second_moments.abs() < TINY)).any()
