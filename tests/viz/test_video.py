"""Videos are written headless from MuJoCo's offscreen renderer, one frame per kept sample."""

from __future__ import annotations

import numpy as np
import pytest

from realant_edu.viz.scene import COLORS
from realant_edu.viz.video import frame_count, rollout_video, write_video

from .helpers import color_mask


def test_rollout_mp4_has_one_frame_per_step(tmp_path):
    import gymnasium as gym
    import imageio.v2 as imageio

    env = gym.make("RealAnt-Walk-v0")
    rng = np.random.default_rng(4)
    path, log = rollout_video(env, tmp_path / "walk.mp4", lambda obs: rng.uniform(-1, 1, 8), steps=15, seed=0,
                              size=(160, 128))
    env.close()
    assert len(log) == 16
    reader = imageio.get_reader(path)
    assert reader.count_frames() == frame_count(len(log)) == 16
    frame = reader.get_data(8)
    reader.close()
    assert frame.shape == (128, 160, 3)
    assert frame.std() > 10 and color_mask(frame, COLORS["leg"]).mean() > 0.002  # the orange legs are in view


def test_gif_keeps_every_nth_sample(scripted_log, tmp_path):
    import imageio.v3 as iio

    path = write_video(scripted_log, tmp_path / "stand.gif", size=(96, 80), every=6)
    frames = iio.imread(path, index=None)
    assert frames.shape[0] == frame_count(len(scripted_log), 6) == 11


def test_bad_video_requests_say_what_to_fix(scripted_log, tmp_path):
    with pytest.raises(ValueError, match=r"\.mp4 or \.gif"):
        write_video(scripted_log, tmp_path / "x.avi")
    with pytest.raises(ValueError, match="multiples of 16"):
        write_video(scripted_log, tmp_path / "x.mp4", size=(100, 80))
