"""HTML replays: a self-contained page whose animation covers the whole episode."""

from __future__ import annotations

import base64
import json
import re

import numpy as np

from realant_edu.viz.replay import quaternions_xyzw, replay_html, replay_scene, show_replay
from realant_edu.viz.scene import FRAME_PATHS


def test_page_is_self_contained_and_animates_every_frame(scripted_log, tmp_path):
    import umsgpack

    page = replay_html(scripted_log, tmp_path / "r.html")
    assert (tmp_path / "r.html").read_text() == page
    assert not re.search(r"""(src|href)=["']https?:""", page), "the page must not load anything from the network"
    encoded = json.loads("[" + re.search(r"var commands = \[(.*?)\];", page, re.S).group(1) + "]")
    cmds = [umsgpack.unpackb(base64.b64decode(c)) for c in encoded]
    anim = [c for c in cmds if c["type"] == "set_animation"]
    assert len(anim) == 1
    clips = {a["path"]: a["clip"] for a in anim[0]["animations"]}
    for path in FRAME_PATHS.values():
        clip = clips[f"/meshcat/realant/{path}"]
        times = [k["time"] / clip["fps"] for k in clip["tracks"][0]["keys"]]
        assert len(times) == len(scripted_log)
        np.testing.assert_allclose(times[-1], scripted_log.time[-1] - scripted_log.time[0])
    # the torso's keyframes are the body origin's track
    torso = clips["/meshcat/realant/torso"]["tracks"][0]["keys"]
    np.testing.assert_allclose(torso[-1]["value"], scripted_log.pose(len(scripted_log) - 1).body_origin())
    # following: the world slides by minus the robot's x, y, so the robot stays in the middle of the view
    world = clips["/meshcat"]["tracks"][0]["keys"]
    np.testing.assert_allclose(world[-1]["value"], [-scripted_log.position[-1, 0], -scripted_log.position[-1, 1], 0])


def test_set_point_ghost_is_drawn_when_asked(scripted_log):
    scene = replay_scene(scripted_log, show_targets=True)
    paths = set(scene._objects)
    assert any(p.startswith("/meshcat/setpoint/torso/fl_hip") for p in paths)
    assert not any(p.startswith("/meshcat/setpoint") for p in replay_scene(scripted_log)._objects)


def test_quaternions_match_three_js_order():
    rz90 = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]])
    np.testing.assert_allclose(quaternions_xyzw(np.stack([np.eye(3), rz90])),
                               [[0, 0, 0, 1], [0, 0, np.sqrt(0.5), np.sqrt(0.5)]], atol=1e-12)
    rx180 = np.diag([1.0, -1, -1])
    np.testing.assert_allclose(np.abs(quaternions_xyzw(rx180[None])), [[1, 0, 0, 0]], atol=1e-12)


def test_inline_display_embeds_the_page(scripted_log, tmp_path):
    cell = show_replay(scripted_log, tmp_path / "inline.html", height=300)
    assert "<iframe srcdoc=" in cell.data and "height: 300px" in cell.data
    assert (tmp_path / "inline.html").exists()
