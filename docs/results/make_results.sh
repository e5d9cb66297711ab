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
  [ "$(wc -l < "$run/eval.csv")" -gt 1 ] || continue  # not evaluated yet: nothing to draw
  name=$(basename "$run")
  mkdir -p "$HERE/runs/$name"
  cp "$run/config.json" "$run/metrics.csv" "$run/eval.csv" "$HERE/runs/$name/"
done
cd "$HERE"
rm -f ./*.png ./*.csv  # every figure here is drawn from runs/: no stale one survives a rename
for name in $(ls runs | sed 's/-s[0-9]*$//' | sort -u); do
  $R plot runs/$name-s* --out $name.png --title "$name: training episodes (mean; band min-max over seeds)"
  $R plot runs/$name-s* --eval --out $name-eval.png --title "$name: deterministic evaluation (3 episodes each)"
  case $name in *walk*) $R plot runs/$name-s* --eval --metric true_speed --out $name-eval-speed.png \
      --title "$name: true forward speed in evaluation, m/s (goal 0.06)";; esac
done
# One figure per task and backend with every algorithm: the runs named ALGO-TASK-BACKEND-sSEED
# (default config; a variant adds a part to the name, e.g. -float32 or -alpha0.05).
for setting in $(ls runs | grep -E '^[a-z0-9]+-[a-z]+-[a-z]+-s[0-9]+$' | sed -E 's/^[a-z0-9]+-//; s/-s[0-9]+$//' | sort -u); do
  metric=return; case $setting in walk*) metric=true_speed;; esac
  $R plot $(ls -d runs/*-$setting-s* | grep -E "^runs/[a-z0-9]+-$setting-s[0-9]+$") --eval --metric $metric \
    --out compare-$setting.png --title "$setting: REDQ, TD3 and SAC, deterministic evaluation $metric"
done
# Each variant NAME-VARIANT beside its default-config NAME, where both were run.
for variant in $(ls runs | sed 's/-s[0-9]*$//' | sort -u | grep -E '^[a-z0-9]+-[a-z]+-[a-z]+-.+$'); do
  base=${variant%-*}
  ls -d runs/$base-s[0-9]* > /dev/null 2>&1 || continue
  metric=return; case $base in *walk*) metric=true_speed;; esac
  $R plot runs/$base-s[0-9]* runs/$variant-s[0-9]* --eval --metric $metric --out variant-$variant.png \
    --title "$base: default config vs ${variant##*-}, deterministic evaluation $metric"
done
# The evaluation tables of README.md, from the same logs.
"$(dirname "$R")/python" "$HERE/eval_table.py"
