"""Episode logs: written without pickle, read back whole, turned into transitions and replays."""

import json

import numpy as np
import pytest

from realant_edu import robot
from realant_edu.runtime import episode_log as el


def _arrays(T=5, N=12, M=8):
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(T + 1, robot.OBS_SIZE)).astype(np.float32)
    pose_found = np.ones(M, bool)
    pose_found[3] = False
    pos = np.tile([0.0, 0.0, robot.LYING_HEIGHT], (M, 1))
    pos[3] = np.nan
    rot = np.tile(np.eye(3), (M, 1, 1))
    rot[3] = np.nan
    return {
        "step_time": np.arange(T + 1) * robot.CONTROL_DT, "obs": obs, "frame": obs[:, -robot.OBS_FRAME_SIZE:],
        "act": rng.uniform(-1, 1, (T, 8)).astype(np.float32), "act_policy": rng.uniform(-1.2, 1.2, (T, 8)),
        "joint_target": np.zeros((T, 8)), "rew": -np.ones(T), "step_telemetry": np.arange(T + 1) * 2,
        "step_pose": np.array([0, 1, 3, -1, 5, 7][: T + 1]), "late": np.zeros(T + 1, bool),
        "telemetry_time": np.arange(N) * 0.025, "telemetry_board_time": np.arange(N) * 0.025,
        "telemetry_joint_pos": np.zeros((N, 8)), "telemetry_joint_vel": np.zeros((N, 8)),
        "telemetry_joint_target": np.full((N, 8), np.nan), "telemetry_temperature": np.full((N, 8), 30.0),
        "telemetry_joint_torque": np.full((N, 8), np.nan), "telemetry_torque_on": np.ones(N, bool),
        "telemetry_command_seq": np.arange(N), "pose_time": np.arange(M) * 0.033, "pose_found": pose_found,
        "pose_position": pos, "pose_rotation": rot,
    }


def test_save_load_round_trip_without_pickle(tmp_path):
    stem = el.episode_path(tmp_path, "run/1", 3)
    assert stem.name == "episode_0003" and stem.parent.name == "run_1"
    arrays = _arrays()
    path = el.save_episode(stem, arrays, {"task": "stand", "episode": 3, "health": {"aborted": ""}})
    rec = el.EpisodeRecord.load(path)
    for k, v in arrays.items():
        np.testing.assert_array_equal(rec[k], v)
    meta = json.loads(path.read_text())
    assert meta["format"] == el.FORMAT and meta["arrays"]["obs"]["shape"] == [6, robot.OBS_SIZE]
    with np.load(stem.with_suffix(".npz"), allow_pickle=False) as data:  # plain arrays only
        assert set(data.files) == set(arrays)
    assert el.episode_path(tmp_path, "run/1", 3).name == "episode_0003_1"  # a retry never overwrites


def test_transitions_chain_and_truncate_at_the_end(tmp_path):
    rec = el.EpisodeRecord.load(el.save_episode(tmp_path / "e", _arrays(), {"health": {"aborted": ""}}))
    tr = rec.transitions()
    np.testing.assert_array_equal(tr["next_obs"][:-1], tr["obs"][1:])
    assert tr["truncated"].tolist() == [False] * 4 + [True] and not tr["terminated"].any()
    aborted = el.EpisodeRecord.load(el.save_episode(tmp_path / "f", _arrays(), {"health": {"aborted": "pose lost"}}))
    assert not aborted.transitions()["truncated"].any()


def test_replay_holds_the_last_pose_through_gaps(tmp_path):
    pytest.importorskip("realant_edu.viz.episode")
    rec = el.EpisodeRecord.load(el.save_episode(tmp_path / "e", _arrays(), {"task": "stand"}))
    replay = rec.to_replay()
    assert replay.position.shape == (6, 3) and np.all(np.isfinite(replay.position))
    assert np.isnan(replay.reward[0]) and replay.meta["task"] == "stand"


def test_unknown_or_object_arrays_are_refused(tmp_path):
    with pytest.raises(ValueError, match="unknown episode-log arrays"):
        el.save_episode(tmp_path / "e", {"secret": np.zeros(3)}, {})
    with pytest.raises(ValueError, match="dtype object"):
        el.save_episode(tmp_path / "e", {"rew": np.array([{}], dtype=object)}, {})
    with pytest.raises(FileNotFoundError, match="complete once its .json exists"):
        el.EpisodeRecord.load(tmp_path / "nothing")


def test_a_log_plots_to_a_file(tmp_path):
    rec = el.EpisodeRecord.load(el.save_episode(tmp_path / "e", _arrays(), {"task": "stand", "run": "r"}))
    rec.plot(tmp_path / "e.png")
    assert (tmp_path / "e.png").stat().st_size > 10_000
