"""Step-period benchmark of the robot runtime on the virtual robot (prints figures, asserts nothing).

Brings up the four processes of ``realant robot up --virtual`` on free loopback ports,
collects episodes through the rollout server (random actions, or a TD3 actor with
``--actor``), and reads the step times back from the episode logs. Side by side, a baseline:
the same absolute-deadline 20 Hz clock in a bare Python loop in this process, with no
robot, measured at the same time, so the figures say what the runtime adds to what the
machine's scheduler gives anyway.

    .venv/bin/python benchmarks/bench_runtime.py --episodes 5 --steps 200
"""

from __future__ import annotations

import argparse
import os
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from realant_edu import robot


def baseline_clock(steps: int, out: list[float], stop: threading.Event) -> None:
    """An absolute-deadline 20 Hz loop doing nothing: what the scheduler gives for free.

    It asks for the same priority as the rollout server (nice -10 where allowed), for this
    thread only, so the comparison is like for like.
    """
    try:
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), -10)
    except OSError:
        pass
    dt = robot.CONTROL_DT
    deadline = time.monotonic() + dt
    while not stop.is_set() and len(out) < steps:
        remaining = deadline - time.monotonic()
        if remaining > 0:
            time.sleep(remaining)
        now = time.monotonic()
        out.append(now)
        if now - deadline > dt / 2:
            deadline = now
        deadline += dt


def figures(periods: np.ndarray) -> dict[str, float]:
    err = np.abs(periods - robot.CONTROL_DT)
    return {"median_ms": np.median(periods) * 1e3, "jitter_std_ms": np.std(periods) * 1e3,
            "jitter_mad_ms": np.median(np.abs(periods - np.median(periods))) * 1e3,
            "p99_error_ms": np.percentile(err, 99) * 1e3, "max_ms": periods.max() * 1e3,
            "within_5ms_pct": 100 * np.mean(err <= 0.005)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--episodes", type=int, default=5)
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--actor", action="store_true", help="run a (untrained) TD3 actor instead of random actions")
    args = p.parse_args()

    from realant_edu.runtime.client import RemoteCollector
    from realant_edu.runtime.episode_log import EpisodeRecord
    from realant_edu.runtime.supervisor import Supervisor
    from realant_edu.runtime.transport import Addresses

    logs = Path(tempfile.mkdtemp(prefix="bench-runtime-"))
    a = Addresses.free_loopback()
    sup = Supervisor(a, virtual=True, log_dir=str(logs), out=open(os.devnull, "w"))
    policy = None
    if args.actor:
        from realant_edu.rl.train import make_agent

        policy = make_agent("td3", robot.OBS_SIZE, robot.NUM_JOINTS, seed=0)
    base: list[float] = []
    stop = threading.Event()
    try:
        t0 = time.monotonic()
        sup.start()
        c = RemoteCollector(a.rollout_rep, "stand", run="bench", steps=args.steps, retries=5, retry_wait=1.0)
        c.status(timeout=300)
        print(f"processes up in {time.monotonic() - t0:.1f} s; load average {os.getloadavg()[0]:.1f} "
              f"on {os.cpu_count()} CPUs")
        clock = threading.Thread(target=baseline_clock, args=(10**9, base, stop), daemon=True)
        clock.start()
        healths = []
        for k in range(args.episodes):
            c.collect_episode(policy, seed=k)
            healths.append(c.last_health)
        stop.set()
        clock.join()
        c.close()
    finally:
        stop.set()
        sup.stop()
    recs = [EpisodeRecord.load(p) for p in sorted((logs / "bench").glob("*.json"))]
    runtime = np.concatenate([np.diff(r["step_time"]) for r in recs])
    baseline = np.diff(np.asarray(base))
    fr, fb = figures(runtime), figures(baseline)
    print(f"\n{len(recs)} episodes x {args.steps} steps ({'TD3 actor' if args.actor else 'random actions'}); "
          f"load average now {os.getloadavg()[0]:.1f}")
    print(f"{'step period':<18}{'runtime':>10}{'baseline':>10}{'ratio':>8}")
    for key in fr:
        ratio = fr[key] / fb[key] if fb[key] else float("nan")
        print(f"{key:<18}{fr[key]:>10.2f}{fb[key]:>10.2f}{ratio:>8.2f}")
    total = {k: sum(h[k] for h in healths) for k in ("late_steps", "dropped_frames", "tracking_gaps", "clipped_actions",
                                                     "rejected_messages")}
    n = sum(h["steps"] for h in healths)
    print(f"\nper {n} steps: " + ", ".join(f"{k} {v} ({100 * v / n:.1f}%)" for k, v in total.items()))
    print(f"telemetry age at the step, median {np.median([h['telemetry_age_median'] for h in healths]) * 1e3:.1f} ms; "
          f"pose age (capture to step) median {np.median([h['pose_age_median'] for h in healths]) * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
