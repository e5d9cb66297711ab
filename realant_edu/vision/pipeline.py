"""Pixels -> pose -> velocity -> observation: the tracker feeding the estimator.

The estimator (:class:`realant_edu.estimation.PoseEstimator`) is the same one the sims use;
the tracker only hands it timestamped samples, with ``None`` for a frame without a pose.
"""

from __future__ import annotations

import numpy as np

from realant_edu.vision.tracker import PoseTracker, TrackResult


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
