"""Episode logs for an env used directly (a notebook): ``RecordEpisodes(env, log_dir)``.

The rollout server logs every episode it runs. A notebook that drives the robot through
``gymnasium.make("RealAnt-Stand-v0", backend="real")`` logs its episodes the same way by
wrapping the env::

    env = RecordEpisodes(gymnasium.make("RealAnt-Stand-v0", backend="real"), "episodes", run="notebook")

Each episode is saved when the next ``reset`` starts or the env closes (see
``docs/episode-log.md``); :attr:`RecordEpisodes.last_log` is the newest file.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

from realant_edu import robot
from realant_edu.runtime import episode_log
from realant_edu.runtime.health import EpisodeHealth


class RecordEpisodes(gym.Wrapper):
    """Saves every episode of a RealAnt env on the ``real`` backend as an episode log."""

    def __init__(self, env: gym.Env, log_dir: str | Path = "episodes", run: str = "notebook") -> None:
        super().__init__(env)
        backend = env.unwrapped.backend
        if not hasattr(backend, "recording"):
            raise TypeError(f"RecordEpisodes needs the real backend (backend='real'), got {type(backend).__name__}")
        self.log_dir, self.run, self.episode = Path(log_dir), run, 0
        self.last_log: Path | None = None
        self._rows: dict[str, list] | None = None
        self._info: dict = {}

    def reset(self, **kwargs):
        self._save()
        obs, info = self.env.reset(**kwargs)
        self._rows = {"obs": [obs], "act": [], "act_policy": [], "rew": []}
        return obs, info

    def step(self, action):
        obs, rew, terminated, truncated, info = self.env.step(action)
        applied, _ = robot.clip_action(action)
        r = self._rows
        r["obs"].append(obs), r["act"].append(applied), r["act_policy"].append(np.asarray(action, np.float64))
        r["rew"].append(rew)
        self._info = info
        return obs, rew, terminated, truncated, info

    def _save(self) -> None:
        if not self._rows or not self._rows["act"]:
            return
        backend = self.env.unwrapped.backend
        r, n = self._rows, len(self._rows["obs"])
        arrays = backend.recording()
        for k in ("step_time", "step_telemetry", "step_pose", "late"):
            arrays[k] = arrays[k][:n]
        obs = np.asarray(r["obs"], np.float32)
        act = np.asarray(r["act"], np.float32)
        arrays.update(obs=obs, frame=obs[:, -robot.OBS_FRAME_SIZE:].astype(np.float64), act=act,
                      act_policy=np.asarray(r["act_policy"]), joint_target=robot.action_to_joint_targets(act),
                      rew=np.asarray(r["rew"], np.float64))
        health = EpisodeHealth(steps=len(r["rew"]), clipped_actions=int(self._info.get("clipped_actions_total", 0)),
                               pose_outliers=int(self._info.get("pose_outliers", 0)), rejected_messages=backend.rejected,
                               telemetry_received=len(backend.telemetry), poses_received=len(backend.poses))
        for k in ("dropped_frames", "tracking_gaps", "late_steps"):
            setattr(health, k, backend.counters[k])
        health.finish(arrays["step_time"], *backend.step_ages())
        meta = {"task": self.env.unwrapped.task.name, "episode": self.episode, "policy": "notebook", "run": self.run,
                "steps": health.steps, "backend": "virtual" if "virtual" in backend.board_kind else "real",
                "board": backend.board_kind, "addresses": backend.addresses.to_dict(), "health": health.to_dict(),
                "health_summary": health.summary(), "control_dt": robot.CONTROL_DT}
        self.last_log = episode_log.save_episode(episode_log.episode_path(self.log_dir, self.run, self.episode),
                                                 arrays, meta)
        self.episode += 1
        self._rows = None

    def close(self) -> None:
        try:
            self._save()
        finally:
            super().close()
