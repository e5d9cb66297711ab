"""Write the evaluation tables of docs/results/README.md from runs/*/eval.csv.

Usage: .venv/bin/python docs/results/eval_table.py   (make_results.sh runs it after copying the logs)

Deterministic evaluation metric (walk: true forward speed, m/s; the other tasks: return) every
10 episodes, in two tables that replace the lines between their marker comments in README.md:
- ``runs``: one row per run folder, with the training episodes it has done;
- ``means``: one row per run name without its ``-sSEED``, the mean over its seeds at the
  episodes every one of them has reached (as the figures draw them).
"""

from __future__ import annotations

import json
import re
from collections import defaultdict
from pathlib import Path
from statistics import fmean

from realant_edu.rl.plot import read_csv

HERE = Path(__file__).resolve().parent
EPISODES = range(10, 101, 10)


def marker(table: str, end: bool = False) -> str:
    return f"<!-- eval-table {table}: {'end' if end else 'begin (written by eval_table.py)'} -->"


def read_run(run: Path) -> tuple[str, str, dict[int, float], int]:
    """(task, metric, {episode: metric}, training episodes done) of a run folder."""
    task = json.loads((run / "config.json").read_text())["train"]["task"]
    metric = "true_speed" if task == "walk" else "return"
    evals = read_csv(run / "eval.csv")  # {} before the first evaluation
    by_episode = {int(e): float(v) for e, v in zip(evals["episode"], evals[metric])} if evals else {}
    return task, metric, by_episode, len(read_csv(run / "metrics.csv").get("episode", ()))


def cells(task: str, values: dict[int, float]) -> str:
    digits = 0 if task == "turn" else 3  # turn returns are hundreds
    return " | ".join(f"{values[e]:.{digits}f}" if e in values else "" for e in EPISODES)


def header(first: str, second: str) -> list[str]:
    return [f"| {first} | {second} | metric | " + " | ".join(map(str, EPISODES)) + " |",
            "|---" * (3 + len(EPISODES)) + "|"]


def tables(runs_dir: Path) -> dict[str, list[str]]:
    runs = sorted(p for p in runs_dir.iterdir() if (p / "eval.csv").exists())
    per_run = header("run", "episodes done")
    groups: dict[str, list[tuple[str, str, dict[int, float], int]]] = defaultdict(list)
    for run in runs:
        task, metric, evals, done = data = read_run(run)
        per_run.append(f"| {run.name} | {done} | {metric} | {cells(task, evals)} |")
        groups[re.sub(r"-s\d+$", "", run.name)].append(data)
    means = header("runs", "seeds")
    for name, seeds in sorted(groups.items()):
        task, metric = seeds[0][:2]
        common = set.intersection(*(set(evals) for _, _, evals, _ in seeds))
        mean = {e: fmean(evals[e] for _, _, evals, _ in seeds) for e in common}
        means.append(f"| {name} | {len(seeds)} | {metric} | {cells(task, mean)} |")
    return {"runs": per_run, "means": means}


def main() -> None:
    readme = HERE / "README.md"
    lines = readme.read_text().splitlines()
    for name, new in tables(HERE / "runs").items():
        begin, end = marker(name), marker(name, end=True)
        if begin not in lines or end not in lines:
            raise SystemExit(f"{readme} lacks the marker lines {begin!r} and {end!r}; put them back around the table")
        lines[lines.index(begin) + 1: lines.index(end)] = new
        print(f"{readme}: table {name}, {len(new) - 2} rows")
    readme.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
