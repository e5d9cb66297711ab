"""Write the evaluation table of docs/results/README.md from runs/*/eval.csv.

Usage: python docs/results/eval_table.py   (make_results.sh runs it after copying the logs)

One row per run folder: training episodes done, then the deterministic evaluation metric
(walk: true forward speed, m/s; the other tasks: return) every 10 episodes. The table replaces
the lines between the two marker comments in README.md.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

HERE = Path(__file__).resolve().parent
BEGIN, END = "<!-- eval-table: begin (eval_table.py) -->", "<!-- eval-table: end -->"
EPISODES = range(10, 101, 10)


def row(run: Path) -> str:
    task = json.loads((run / "config.json").read_text())["train"]["task"]
    metric = "true_speed" if task == "walk" else "return"
    with open(run / "eval.csv", newline="") as f:
        evals = {int(float(r["episode"])): float(r[metric]) for r in csv.DictReader(f)}
    with open(run / "metrics.csv", newline="") as f:
        done = sum(1 for _ in csv.DictReader(f))
    digits = 0 if task == "turn" else 3  # turn returns are hundreds
    cells = [f"{evals[e]:.{digits}f}" if e in evals else "" for e in EPISODES]
    return f"| {run.name} | {done} | {metric} | " + " | ".join(cells) + " |"


def table(runs_dir: Path) -> list[str]:
    runs = sorted(p for p in runs_dir.iterdir() if (p / "eval.csv").exists())
    head = "| run | episodes done | metric | " + " | ".join(map(str, EPISODES)) + " |"
    return [head, "|---" * (3 + len(EPISODES)) + "|", *map(row, runs)]


def main() -> None:
    readme = HERE / "README.md"
    lines = readme.read_text().splitlines()
    try:
        start, stop = lines.index(BEGIN), lines.index(END)
    except ValueError:
        raise SystemExit(f"{readme} lacks the marker lines {BEGIN!r} and {END!r}; put them back around the table")
    new = table(HERE / "runs")
    readme.write_text("\n".join([*lines[: start + 1], *new, *lines[stop:]]) + "\n")
    print(f"{readme}: evaluation table of {len(new) - 2} runs")


if __name__ == "__main__":
    main()
