"""Tracking latency: what it is, how to turn a measured figure into the sim's ``latency_steps``.

The latency that matters is capture-to-observation: light hits the sensor, the webcam
exposes, compresses (MJPG) and sends the frame over USB, the driver queues it, the tracker
detects and solves, the estimator filters. The RealAnt paper measured about 110 ms on a
Logitech Brio at 1280x720, 60 fps; the tracker's own share is a few ms (see
``benchmarks/bench_tracking.py``). docs/tracking.md explains how to measure a webcam's share.
"""

from __future__ import annotations

import math

from realant_edu.robot import CONTROL_DT

PAPER_LATENCY_S = 0.110  # Logitech Brio 4K, 1280x720 at 60 fps, as measured in the RealAnt paper


def latency_to_steps(latency_s: float, dt: float = CONTROL_DT) -> int:
    """The env's ``latency_steps`` for a measured latency (s): the nearest whole number of
    control steps (0.110 s -> 2 at 20 Hz, the paper's setting)."""
    if not (isinstance(latency_s, (int, float)) and math.isfinite(latency_s) and latency_s >= 0):
        raise ValueError(f"latency must be a finite number of seconds >= 0, got {latency_s!r}")
    if not dt > 0:
        raise ValueError(f"the control period dt must be > 0 s, got {dt!r}")
    return int(math.floor(latency_s / dt + 0.5))
