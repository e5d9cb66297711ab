"""A real headless Chromium shows the robot: in a saved HTML replay and in the live meshcat page."""

from __future__ import annotations

import numpy as np
import pytest

from realant_edu import robot as R
from realant_edu.viz.browser import screenshot
from realant_edu.viz.scene import COLORS

from .helpers import color_mask, load_rgb, needs_chromium

pytestmark = [pytest.mark.browser, pytest.mark.slow, needs_chromium]

SIZE = (480, 360)


def _assert_robot_visible(img: np.ndarray, where: str) -> None:
    assert img.std() > 10, f"{where}: the screenshot is blank"
    n = img.shape[0] * img.shape[1]
    for part, least in (("leg", 0.002), ("bracket", 0.0005), ("plate", 0.002)):
        share = color_mask(img, COLORS[part]).mean()
        assert share > least, f"{where}: {part} colour covers {100 * share:.3f}% of the pixels (< {100 * least}%)"
    assert n == SIZE[0] * SIZE[1]


def _changed_share(a: np.ndarray, b: np.ndarray) -> float:
    return float((np.abs(a - b).sum(axis=-1) > 30).mean())


def test_saved_html_replay_shows_the_robot_moving(scripted_log, tmp_path):
    from realant_edu.viz.replay import replay_html

    page = tmp_path / "replay.html"
    replay_html(scripted_log, page)
    end = scripted_log.time[-1]
    first = load_rgb(screenshot(f"{page.as_uri()}#t=0", tmp_path / "t0.png", SIZE, settle_ms=2500))
    last = load_rgb(screenshot(f"{page.as_uri()}#t={end:.2f}", tmp_path / "t1.png", SIZE, settle_ms=2500))
    _assert_robot_visible(first, "replay at t=0")
    _assert_robot_visible(last, f"replay at t={end:.2f}")
    # lying flat at t=0, standing and turned by the end: the legs' pixels move
    legs0, legs1 = color_mask(first, COLORS["leg"]), color_mask(last, COLORS["leg"])
    assert (legs0 ^ legs1).mean() > 0.5 * max(legs0.mean(), legs1.mean())
    assert _changed_share(first, last) > 0.01


def test_live_meshcat_page_follows_the_env(tmp_path):
    import gymnasium as gym

    from realant_edu.viz.live import MeshcatViewer, attach

    with MeshcatViewer() as viewer:
        env = attach(gym.make("RealAnt-Stand-v0"), viewer)
        env.reset(seed=0)
        lying = load_rgb(screenshot(viewer.url, tmp_path / "live0.png", SIZE, settle_ms=2500))
        stand = R.joint_targets_to_action(R.standing_joint_angles())
        for _ in range(30):
            env.step(stand)
        assert viewer.flush(timeout=10)
        standing = load_rgb(screenshot(viewer.url, tmp_path / "live1.png", SIZE, settle_ms=2500))
        env.close()
    _assert_robot_visible(lying, "live view after reset")
    _assert_robot_visible(standing, "live view after 30 steps")
    assert _changed_share(lying, standing) > 0.01, "the live view did not change after the robot stood up"


def test_inline_notebook_replay_shows_the_robot(scripted_log, tmp_path):
    """The remote-kernel fallback: the replay inline in a cell (an iframe with the page in srcdoc)."""
    from realant_edu.viz.replay import show_replay

    cell = show_replay(scripted_log, height=340)
    page = tmp_path / "notebook.html"
    page.write_text(f"<html><body style='margin:0'>{cell.data}</body></html>")
    _assert_robot_visible(load_rgb(screenshot(str(page), tmp_path / "cell.png", SIZE, settle_ms=2500)), "inline cell")
