"""Tracking speed at 1280x720 on one core: detection throughput, synthetic camera rate, latency.

    .venv/bin/python benchmarks/bench_tracking.py [--frames 200]

Prints a table; asserts nothing about time (targets: detection >= 60 fps so a 60 fps camera
never queues; synthetic camera >= 30 fps for the virtual robot). The latency rows are the
tracker's share of capture-to-pose: from a frame in memory to a published pose, and to the
estimator's output. A webcam adds its exposure, compression, USB and driver queue on top
(docs/tracking.md says how to measure the whole chain; the paper found ~110 ms on a Brio).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np


def _scene(n: int, seed: int = 0):
    from realant_edu.robot import standing_joint_angles
    from realant_edu.vision.scene import BoardPlacement, rotation_from_rpy
    from realant_edu.vision.synthetic import SyntheticCamera

    board = BoardPlacement(0.2, 0.33, 0.0, 0.003)
    rng = np.random.default_rng(seed)
    camera = SyntheticCamera(board=board, rng=rng)
    poses = [(np.array([rng.uniform(-0.25, 0.55), rng.uniform(-0.2, 0.15), 0.1]),
              rotation_from_rpy(0.05, -0.03, rng.uniform(-math.pi, math.pi))) for _ in range(n)]
    return camera, board, poses, standing_joint_angles()


def _rate(fn, items) -> tuple[float, float, float, float]:
    """(frames per second of CPU time, median CPU ms, median wall ms, 99th percentile wall ms).

    CPU time (this thread's) is what one dedicated core would take; wall time also counts
    waiting for a busy machine's cores, so on a shared machine it is the pessimistic figure.
    """
    wall, cpu = [], []
    for item in items:
        t0, c0 = time.perf_counter(), time.thread_time()
        fn(item)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.thread_time() - c0)
    wall, cpu = np.array(wall), np.array(cpu)
    return len(cpu) / cpu.sum(), 1000 * np.median(cpu), 1000 * np.median(wall), 1000 * np.percentile(wall, 99)


def main() -> None:
    import cv2

    from realant_edu.estimation import PoseEstimator
    from realant_edu.vision.boards import get_dictionary
    from realant_edu.vision.pose_stream import PosePublisher
    from realant_edu.vision.tracker import PoseTracker, TrackerConfig

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=200)
    args = parser.parse_args()
    cv2.setNumThreads(1)  # one core, as the issue asks
    camera, board, poses, q = _scene(args.frames)
    frames = [camera.render(p, R, q) for p, R in poses]
    rows = []

    rows.append(("synthetic camera render (pose -> 1280x720 grey)", *_rate(lambda pr: camera.render(pr[0], pr[1], q), poses)))
    colour = type(camera)(board=board, color=True)
    rows.append(("synthetic camera render, BGR", *_rate(lambda pr: colour.render(pr[0], pr[1], q), poses)))

    detector = cv2.aruco.ArucoDetector(get_dictionary("DICT_4X4_50"), cv2.aruco.DetectorParameters())
    rows.append(("baseline: ArucoDetector defaults (3 windows), detect only", *_rate(detector.detectMarkers, frames)))
    for mode in ("subpix", "edges"):
        tracker = PoseTracker(camera.calibration, TrackerConfig(board=board, corner_refinement=mode))
        rows.append((f"tracker: detect + {mode} corners + 2 board poses", *_rate(lambda f: tracker.track(f, 0.0), frames)))

    tracker = PoseTracker(camera.calibration, TrackerConfig(board=board))
    estimator = PoseEstimator()
    publisher = PosePublisher("tcp://127.0.0.1:*")

    def frame_to_message(f):
        result = tracker.track(f, 0.0)
        body = estimator.update(0.0, result.sample.position, result.sample.rotation)
        publisher.publish(result, body)

    rows.append(("latency: frame in memory -> estimator -> ZeroMQ message", *_rate(frame_to_message, frames)))
    rows.append(("render + track (the virtual robot's camera)",
                 *_rate(lambda pr: tracker.track(camera.render(pr[0], pr[1], q), 0.0), poses)))
    publisher.close()

    import os

    title = f"1280x720, one core (cv2.setNumThreads(1)), {args.frames} frames"
    print(f"{title:<60} {'fps(cpu)':>8} {'cpu ms':>7} {'wall ms':>8} {'wall p99':>9}")
    for name, fps, cpu_ms, wall_ms, p99 in rows:
        print(f"{name:<60} {fps:8.0f} {cpu_ms:7.2f} {wall_ms:8.2f} {p99:9.2f}")
    print(f"OpenCV {cv2.__version__}; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; "
          "goals: detection >= 60 fps, synthetic camera >= 30 fps")


if __name__ == "__main__":
    main()
