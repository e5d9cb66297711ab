#!/bin/bash
# Copy the logs of the results runs here and draw their curves.
# Usage: bash docs/results/make_results.sh RUNS_DIR   (the folder the runs were made in)
# Every run folder NAME-sSEED becomes runs/NAME-sSEED/ (config, metrics, eval); every NAME gets
# its training and evaluation curves (seeds together), walk runs their true forward speed, and
# each task-and-backend one figure comparing the algorithms.
set -e
RUNS=${1:?usage: make_results.sh RUNS_DIR}
HERE=$(cd "$(dirname "$0")" && pwd)
R="$(cd "$HERE/../.." && pwd)/.venv/bin/realant"
for run in "$RUNS"/*/; do
  [ -f "$run/config.json" ] || continue
  name=$(basename "$run")
  mkdir -p "$HERE/runs/$name"
  cp "$run/config.json" "$run/metrics.csv" "$run/eval.csv" "$HERE/runs/$name/"
done
cd "$HERE"
for name in $(ls runs | sed 's/-s[0-9]*$//' | sort -u); do
  $R plot runs/$name-s* --out $name.png --title "$name: training episodes (mean; band min-max over seeds)"
  $R plot runs/$name-s* --eval --out $name-eval.png --title "$name: deterministic evaluation (3 episodes each)"
  case $name in *walk*) $R plot runs/$name-s* --eval --metric true_speed --out $name-eval-speed.png \
      --title "$name: true forward speed in evaluation, m/s (goal 0.06)";; esac
done
# One figure per task and backend with every algorithm (default-config bfloat16 runs only).
for setting in $(ls runs | grep -v -e float32 -e alpha | sed -E 's/^[a-z0-9]+-//; s/-s[0-9]*$//' | sort -u); do
  metric=return; case $setting in walk*) metric=true_speed;; esac
  $R plot $(ls -d runs/*-$setting-s*) --eval --metric $metric --out compare-$setting.png \
    --title "$setting: REDQ, TD3 and SAC, deterministic evaluation $metric"
done
# The temperature experiment: SAC walk from the default initial alpha (1) and from 0.05.
if [ -d runs/sac-walk-mujoco-alpha0.05-s0 ]; then
  $R plot runs/sac-walk-mujoco-s0 runs/sac-walk-mujoco-alpha0.05-s0 --eval --metric true_speed \
    --out init-alpha-sac-walk-mujoco.png --title "SAC walk: initial temperature 1 (default) vs 0.05, evaluation speed m/s"
fi
