"""Updates per second of TD3, SAC and REDQ on this CPU, and REDQ against a looped baseline.

Prints figures; asserts nothing. The baseline is the same REDQ with its 10 critics stored as
10 separate networks run in a Python loop (``REDQConfig(vectorised=False)``), the way most
implementations do it, measured in the same process, interleaved with ours.

    .venv/bin/python benchmarks/bench_updates.py --threads 2
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from realant_edu.rl.buffer import ReplayBuffer
from realant_edu.rl.redq import REDQ, REDQConfig
from realant_edu.rl.sac import SAC, SACConfig
from realant_edu.rl.td3 import TD3, TD3Config

OBS, ACT, BATCH = 116, 8, 256  # RealAnt: 4 stacked 29-value frames, 8 servos


def matmul_gflops(seconds: float = 2.0) -> float:
    """Measured GFLOP/s of a (256 x 256) @ (256 x 256) float32 matmul, the critics' typical shape."""
    a, b = torch.randn(BATCH, 256), torch.randn(256, 256)
    for _ in range(50):
        a @ b
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for _ in range(100):
            a @ b
        n += 100
    return 2 * BATCH * 256 * 256 * n / (time.perf_counter() - t0) / 1e9


def flops_per_update(agent) -> float:
    """Multiply-add FLOPs of one update, counted with torch's FLOP counter."""
    from torch.utils.flop_counter import FlopCounterMode

    batch = agent._bench_buffer.sample(BATCH, np.random.default_rng(1))
    with FlopCounterMode(display=False) as counter:
        agent.update(batch)
    return counter.get_total_flops()


def rate(agent, n: int) -> float:
    """Updates per second over n updates (after 5 warm-up updates)."""
    rng = np.random.default_rng(0)
    buf = agent._bench_buffer
    for _ in range(5):
        agent.update(buf.sample(BATCH, rng))
    t0 = time.perf_counter()
    for _ in range(n):
        agent.update(buf.sample(BATCH, rng))
    return n / (time.perf_counter() - t0)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--threads", type=int, default=2, help="torch.set_num_threads")
    p.add_argument("--updates", type=int, default=200, help="updates per REDQ measurement (TD3/SAC: 3x)")
    p.add_argument("--rounds", type=int, default=2, help="interleaved rounds of REDQ vs baseline")
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(0)
    buf = ReplayBuffer(OBS, ACT, 100_000)
    for _ in range(20_000):
        buf.add(rng.normal(size=OBS), rng.uniform(-1, 1, ACT), rng.normal(), rng.normal(size=OBS), False)
    agents = {
        "TD3 (2 critics, policy delay 2)": TD3(OBS, ACT, TD3Config()),
        "SAC (2 critics)": SAC(OBS, ACT, SACConfig()),
        "REDQ (10 critics, vectorised, policy delay 20)": REDQ(OBS, ACT, REDQConfig()),
        "REDQ baseline (10 looped critics, policy delay 20)": REDQ(OBS, ACT, REDQConfig(vectorised=False)),
    }
    for a in agents.values():
        a._bench_buffer = buf
    gflops = matmul_gflops()
    names = list(agents)
    rates: dict[str, list[float]] = {k: [] for k in names}
    for _ in range(args.rounds):
        for k in names:
            n = args.updates * (3 if "REDQ" not in k else 1)
            rates[k].append(rate(agents[k], n))
    print(f"torch {torch.__version__}, {args.threads} thread(s), batch {BATCH}, obs {OBS}, act {ACT}")
    print(f"measured matmul throughput (256x256 @ 256x256, float32): {gflops:.1f} GFLOP/s\n")
    print(f"| {'agent':52s} | updates/s (median; min-max) | GFLOP/update | share of matmul GFLOP/s |")
    print(f"|{'-' * 54}|-----------------------------|--------------|-------------------------|")
    med = {}
    for k in names:
        r = sorted(rates[k])
        med[k] = float(np.median(r))
        fl = flops_per_update(agents[k]) / 1e9
        print(f"| {k:52s} | {med[k]:6.1f} ({r[0]:.1f}-{r[-1]:.1f})          | {fl:12.2f} | "
              f"{100 * fl * med[k] / gflops:22.0f}% |")
    ours, base = med[names[2]], med[names[3]]
    print(f"\nREDQ vectorised / looped baseline: {ours / base:.2f}x")
    print(f"2000 REDQ updates (one episode block): {2000 / ours:.0f} s (baseline {2000 / base:.0f} s)")


if __name__ == "__main__":
    main()
