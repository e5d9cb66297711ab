#!/bin/bash
# Copy the logs of the results runs here and draw their curves.
# Usage: bash docs/results/make_results.sh RUNS_DIR   (the folder the runs were made in)
set -e
RUNS=${1:?usage: make_results.sh RUNS_DIR}
HERE=$(cd "$(dirname "$0")" && pwd)
R="$(cd "$HERE/../.." && pwd)/.venv/bin/realant"
for run in "$RUNS"/*/; do
  name=$(basename "$run")
  [ -f "$run/config.json" ] || continue
  mkdir -p "$HERE/runs/$name"
  cp "$run/config.json" "$run/metrics.csv" "$run/eval.csv" "$HERE/runs/$name/"
done
for name in td3-stand-mujoco td3-walk-mujoco redq-walk-mujoco; do
  runs=$(ls -d "$HERE"/runs/$name-s* 2>/dev/null) || continue
  [ -n "$runs" ] || continue
  $R plot $runs --out "$HERE/$name.png" --title "$name: training episodes (mean; band min-max over seeds)"
  $R plot $runs --eval --out "$HERE/$name-eval.png" --title "$name: deterministic evaluation (3 episodes each)"
  case $name in *walk*) $R plot $runs --eval --metric true_speed --out "$HERE/$name-eval-speed.png" \
      --title "$name: true forward speed in evaluation, m/s (goal 0.06)";; esac
done
