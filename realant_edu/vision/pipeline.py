"""Pixels -> pose -> velocity -> observation: the tracker feeding the estimator.

The estimator (:class:`realant_edu.estimation.PoseEstimator`) is the same one the sims use;
the tracker only hands it timestamped samples, with ``None`` for a frame without a pose.
"""

from __future__ import annotations

import numpy as np

from realant_edu.vision.tracker import PoseTracker, TrackerConfig, TrackResult


class TrackingPipeline:
    """A :class:`PoseTracker` whose samples go straight into a ``PoseEstimator``."""

    def __init__(self, tracker: PoseTracker, estimator=None):
        from realant_edu.estimation import PoseEstimator

        self.tracker = tracker
        self.estimator = estimator if estimator is not None else PoseEstimator()
        self._started = False

    def step(self, image: np.ndarray, t: float) -> tuple[TrackResult, np.ndarray]:
        """Track one frame and update the estimator; returns the result and the body part (13,)."""
        result = self.tracker.track(image, t)
        s = result.sample
        if not self._started and s.ok:
            body = self.estimator.reset(s.t, s.position, s.rotation)
            self._started = True
        else:
            body = self.estimator.update(s.t, s.position, s.rotation)
        return result, body


class VirtualCamera:
    """The virtual robot's eye: a synthetic camera and the real tracker, sharing one scene.

    ``track(measurement)`` renders what the camera sees of a backend's true state (position,
    rotation, joint angles) and tracks it, so the pose that comes back went through pixels,
    with the tracker's noise, its blur and occlusion failures and its missing samples.
    """

    def __init__(self, calibration=None, camera=None, board=None, effects=None, rng=None,
                 config: TrackerConfig | None = None):
        from dataclasses import replace

        from realant_edu.vision.calibration import CameraCalibration
        from realant_edu.vision.scene import VIRTUAL_BOARD
        from realant_edu.vision.synthetic import SyntheticCamera

        calibration = calibration or CameraCalibration.ideal()
        board = board or VIRTUAL_BOARD
        self.camera = SyntheticCamera(calibration, camera, board, effects, rng)
        config = replace(config, board=board) if config is not None else TrackerConfig(board=board)
        self.tracker = PoseTracker(calibration, config)

    def track(self, measurement, t: float | None = None, effects=None) -> TrackResult:
        """Render and track one backend Measurement; ``t`` defaults to its ``time``."""
        image = self.camera.render(measurement.position, measurement.rotation, measurement.joint_pos, effects)
        return self.tracker.track(image, measurement.time if t is None else t)
