"""Per-block update time of training runs against the benchmark's figure (issue 23).

Every run logs the wall seconds of each episode's block of updates (``metrics.csv``,
``update_time_s``). This prints their medians over every 10 episodes beside the seconds that
``bench_updates.py`` measured for one block (``--bench``, e.g. 2000 / its REDQ updates per
second), with the ratio, and draws each block with the benchmark's figure and +-15% around it.
A run whose blocks drift above the band has slowed down as it went on (denormal numbers in
Adam's moments did that before issue 23; a busy machine does it too: the 1-minute load
average is not in the logs, so run this on runs made on a quiet machine).

    .venv/bin/python benchmarks/block_times.py docs/results/runs/redq-walk-mujoco-s0 --bench 73 \
        --out docs/results/block-times-redq-walk.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from realant_edu.rl.plot import read_csv

TOLERANCE = 0.15
"""The band: a block within 15% of the benchmark's figure (issue 23)."""


def blocks(run: Path) -> tuple[np.ndarray, np.ndarray]:
    """(episode, seconds) of the run's learning blocks (random episodes have none)."""
    rows = read_csv(run / "metrics.csv")
    learning = rows["random"] == 0
    return rows["episode"][learning].astype(int), rows["update_time_s"][learning]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", type=Path, nargs="+", help="run folders")
    p.add_argument("--bench", type=float, required=True, help="seconds of one block in bench_updates.py")
    p.add_argument("--out", type=Path, default=None, help="PNG of the blocks (default: none)")
    args = p.parse_args()
    print(f"benchmark: {args.bench:.1f} s a block; band +-{TOLERANCE:.0%}: "
          f"{args.bench * (1 - TOLERANCE):.1f}-{args.bench * (1 + TOLERANCE):.1f} s")
    print("| run | episodes | blocks | median s | / benchmark | within the band |")
    print("|---|---|---|---|---|---|")
    series = {}
    for run in args.runs:
        episodes, seconds = blocks(run)
        series[run.name] = (episodes, seconds)
        for start in range((int(episodes.min()) - 1) // 10 * 10, int(episodes.max()), 10):
            part = seconds[(episodes > start) & (episodes <= start + 10)]
            if len(part):
                inside = np.mean(np.abs(part / args.bench - 1) <= TOLERANCE)
                print(f"| {run.name} | {start + 1}-{start + 10} | {len(part)} | {np.median(part):.1f} | "
                      f"{np.median(part) / args.bench:.2f} | {inside:.0%} |")
    if args.out:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(8, 4))
        for name, (episodes, seconds) in series.items():
            ax.plot(episodes, seconds, ".-", label=name)
        ax.axhline(args.bench, color="k", linestyle="--", linewidth=1, label=f"benchmark {args.bench:g} s")
        ax.axhspan(args.bench * (1 - TOLERANCE), args.bench * (1 + TOLERANCE), color="0.85",
                   label=f"benchmark +-{TOLERANCE:.0%}")
        ax.set_xlabel("episode")
        ax.set_ylabel("update block time (s, wall clock)")
        ax.set_title("Each episode's block of updates against the benchmark's figure")
        ax.legend(fontsize=8)
        fig.tight_layout()
        args.out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(args.out, dpi=110)
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
