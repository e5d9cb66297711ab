"""Update speed of a trained agent with denormal floats kept, and flushed to zero.

Prints figures; asserts nothing. Loads the checkpoint and replay buffer of a run folder
(read only) afresh for every measurement, so both settings start from the same state; the
agents' Adam factory (``rl.common.adam``) turns flushing on, so the "kept" rows turn it off
after loading. A third row flushes on the calling thread only (``torch.set_flush_denormal``,
which is what the agents did before flushing reached torch's OpenMP workers): with more than
one thread it shows what the workers' denormals cost. Interleaved rounds, as bench_updates.py does.

    .venv/bin/python benchmarks/bench_denormals.py RUN_FOLDER --threads 2
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch

from realant_edu.rl.buffer import ReplayBuffer
from realant_edu.rl.checkpoint import load_agent
from realant_edu.rl.common import flush_denormals
from realant_edu.rl.train import make_agent

TINY = torch.finfo(torch.float32).tiny  # smallest normal float32, 1.2e-38


def load(run: Path):
    """The run's agent at its checkpoint, its replay buffer and the checkpoint's metadata."""
    saved = json.loads((run / "config.json").read_text())
    buf = ReplayBuffer.load(run / "replay.npz")
    agent = make_agent(saved["train"]["algo"], buf.obs_dim, buf.act_dim, saved["agent"], saved["train"]["seed"])
    return agent, buf, load_agent(agent, run / "checkpoint")


def denormal_share(agent) -> tuple[int, int]:
    """(denormal values, all values) in the optimisers' state."""
    d = n = 0
    for opt in agent.optimizers.values():
        for state in opt.state.values():
            for v in state.values():
                if torch.is_tensor(v) and v.numel() > 1:
                    d += int(((v != 0) & (v.abs() < TINY)).sum())
                    n += v.numel()
    return d, n


MODES = {"kept": lambda: flush_denormals(False),
         "flushed on the calling thread only": lambda: (flush_denormals(False), torch.set_flush_denormal(True)),
         "flushed to zero (every thread)": lambda: flush_denormals(True)}


def rate(run: Path, mode: str, n: int) -> float:
    """Updates per second over n updates from the checkpoint, with denormals handled as ``mode``."""
    agent, buf, _ = load(run)
    MODES[mode]()
    rng = np.random.default_rng(0)
    t0 = time.perf_counter()
    for _ in range(n):
        agent.update(buf.sample(agent.cfg.batch_size, rng))
    return n / (time.perf_counter() - t0)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", type=Path, help="a run folder made by `realant train`")
    p.add_argument("--threads", type=int, default=1, help="torch.set_num_threads")
    p.add_argument("--updates", type=int, default=100, help="updates per measurement")
    p.add_argument("--rounds", type=int, default=3, help="interleaved rounds of kept vs flushed")
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    agent, _, meta = load(args.run)
    flush_denormals(False)  # else denormal inputs read as zero, and none are counted
    d, n = denormal_share(agent)
    print(f"{args.run}: episode {meta['loop']['episodes_done']}, {d} of {n} optimiser values denormal "
          f"({100 * d / n:.1f}%); {args.threads} thread(s), {args.updates} updates a measurement\n")
    rates = {mode: [] for mode in MODES}
    for _ in range(args.rounds):
        for mode in rates:
            rates[mode].append(rate(args.run, mode, args.updates))
    print("| denormals | updates/s (median; min-max) |")
    print("|---|---|")
    for mode, r in rates.items():
        r = sorted(r)
        print(f"| {mode} | {np.median(r):.1f} ({r[0]:.1f}-{r[-1]:.1f}) |")
    kept = np.median(rates["kept"])
    print(f"\nflushed on every thread / kept: {np.median(rates['flushed to zero (every thread)']) / kept:.2f}x; "
          f"on the calling thread only / kept: {np.median(rates['flushed on the calling thread only']) / kept:.2f}x")


if __name__ == "__main__":
    main()
