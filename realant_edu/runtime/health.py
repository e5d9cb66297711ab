"""The health report of one robot episode: what went wrong, counted, and how regular the clock was."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from realant_edu import robot


@dataclass
class EpisodeHealth:
    """Counts and timing of one episode (every field is in the episode log and the reply).

    A *dropped frame* is a control step with no new telemetry since the step before; a
    *tracking gap* a step with no new pose (or a frame where the tag was not found); a
    *late step* one whose deadline passed by more than half a period before its
    measurement was read (the schedule then restarts from now, it never bunches up).
    """

    steps: int = 0
    dropped_frames: int = 0
    tracking_gaps: int = 0
    pose_outliers: int = 0
    late_steps: int = 0
    clipped_actions: int = 0
    rejected_messages: int = 0
    telemetry_received: int = 0
    poses_received: int = 0
    poses_found: int = 0
    faults: list[str] = field(default_factory=list)
    aborted: str = ""
    """why the episode ended early ('' if it ran to the end)"""
    step_period_median: float = float("nan")
    """s, median of the intervals between consecutive step measurements"""
    step_period_jitter: float = float("nan")
    """s, standard deviation of those intervals"""
    step_period_p99_error: float = float("nan")
    """s, 99th percentile of |interval - 0.05|"""
    step_period_max: float = float("nan")
    telemetry_age_median: float = float("nan")
    """s, age of the telemetry used at each step (receive time to step time)"""
    pose_age_median: float = float("nan")
    """s, capture-to-step age of the pose used at each step"""

    def finish(self, step_times: np.ndarray, telemetry_ages: np.ndarray, pose_ages: np.ndarray) -> None:
        """Fill in the timing figures from the step times (s) and the ages of what each step used."""
        d = np.diff(np.asarray(step_times, dtype=np.float64))
        if len(d):
            self.step_period_median = float(np.median(d))
            self.step_period_jitter = float(np.std(d))
            self.step_period_p99_error = float(np.percentile(np.abs(d - robot.CONTROL_DT), 99))
            self.step_period_max = float(d.max())
        ages = np.asarray(telemetry_ages, dtype=np.float64)
        if np.isfinite(ages).any():
            self.telemetry_age_median = float(np.nanmedian(ages))
        ages = np.asarray(pose_ages, dtype=np.float64)
        if np.isfinite(ages).any():
            self.pose_age_median = float(np.nanmedian(ages))

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "EpisodeHealth":
        names = set(cls.__dataclass_fields__)
        return cls(**{k: v for k, v in d.items() if k in names})

    def summary(self) -> str:
        """One line for a person."""
        ms = 1e3
        text = (f"{self.steps} steps, period {self.step_period_median * ms:.1f} ms median, jitter "
                f"{self.step_period_jitter * ms:.1f} ms; late {self.late_steps}, dropped frames {self.dropped_frames}, "
                f"tracking gaps {self.tracking_gaps}, clipped actions {self.clipped_actions}, "
                f"rejected messages {self.rejected_messages}")
        return text + (f"; ABORTED: {self.aborted}" if self.aborted else "")
