"""Videos of an episode from MuJoCo's offscreen renderer (headless: MUJOCO_GL=egl or osmesa).

Any episode log renders, whichever backend made it: the MuJoCo model is posed kinematically
from each sample (tracked-point pose and joint angles), so a real robot's run plays back
on its MuJoCo twin. Shadows and multisampling are off: software GL is 8x faster without them
(shared/reference/dependencies-measured.md, section 2).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np

from realant_edu import robot as R
from realant_edu.viz.episode import EpisodeLog, record_rollout

DEFAULT_SIZE = (640, 480)  # width, height in pixels


def _headless_gl_default() -> None:
    """Offscreen rendering needs no display: EGL unless the user chose (must precede `import mujoco`)."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])


_headless_gl_default()


class ModelPoser:
    """Puts the MuJoCo RealAnt model in a logged pose (no physics: qpos and mj_forward)."""

    def __init__(self, model: Any = None) -> None:
        import mujoco

        from realant_edu.sim.mujoco_model import build_mjcf

        self.mj = mujoco
        self.model = model if model is not None else mujoco.MjModel.from_xml_string(build_mjcf())
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.torso = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")
        root = next((j for j in range(m.njnt) if m.jnt_bodyid[j] == self.torso
                     and m.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE), None)
        if root is None:
            raise ValueError("the MuJoCo model's torso has no free joint (a held-torso model?): cannot place it")
        self.root_adr = m.jnt_qposadr[root]
        self.joint_adr = np.array([m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)]
                                   for n in R.JOINT_NAMES])
        site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tracked_point")
        self.tracked_in_torso = m.site_pos[site].copy()  # the site sits directly in the torso body

    def pose(self, position: np.ndarray, rotation: np.ndarray, joint_pos: np.ndarray) -> None:
        """Tracked-point position (m), body rotation (3x3) and joint angles (rad) -> the model."""
        d, a = self.data, self.root_adr
        rot = np.asarray(rotation, dtype=np.float64)
        d.qpos[a:a + 3] = np.asarray(position) - rot @ self.tracked_in_torso
        quat = np.zeros(4)
        self.mj.mju_mat2Quat(quat, rot.reshape(-1))
        d.qpos[a + 3:a + 7] = quat
        d.qpos[self.joint_adr] = joint_pos
        self.mj.mj_kinematics(self.model, d)


def _rgba(color: int) -> list[float]:
    return [((color >> 16) & 255) / 255, ((color >> 8) & 255) / 255, (color & 255) / 255, 1.0]


def paint(model: Any) -> None:
    """Give the model's geoms the meshcat scene's colours (torso teal, tag white, hip blue, leg orange)."""
    import mujoco

    from realant_edu.viz.scene import COLORS

    for g in range(model.ngeom):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
        if name == "torso_box1":
            model.geom_rgba[g] = _rgba(COLORS["tag_plate"])
        elif name.startswith("torso"):
            model.geom_rgba[g] = _rgba(COLORS["plate"])
        elif name.endswith("_hip_box0"):
            model.geom_rgba[g] = _rgba(COLORS["bracket"])
        elif "_leg" in name:
            model.geom_rgba[g] = _rgba(COLORS["leg"])


def _make_renderer(model: Any, width: int, height: int) -> Any:
    import mujoco

    model.vis.headlight.ambient[:] = 0.35
    model.vis.headlight.diffuse[:] = 0.55
    model.light_castshadow[:] = 0
    model.vis.quality.offsamples = 0
    model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), width)
    model.vis.global_.offheight = max(int(model.vis.global_.offheight), height)
    try:
        return mujoco.Renderer(model, height, width)
    except Exception as e:  # no GL context: name the fix
        raise RuntimeError(
            f"MuJoCo could not open an offscreen GL context ({e}); run headless with MUJOCO_GL=egl "
            "(or MUJOCO_GL=osmesa after `apt-get install libosmesa6`), set before mujoco is imported"
        ) from e


def render_frames(log: EpisodeLog, size: tuple[int, int] = DEFAULT_SIZE, every: int = 1,
                  distance: float = 0.8, azimuth: float = 135.0, elevation: float = -25.0) -> Iterator[np.ndarray]:
    """RGB frames (height, width, 3) uint8 of every ``every``-th sample, from a camera that
    follows the torso at ``distance`` m, ``azimuth`` and ``elevation`` degrees."""
    import mujoco

    if int(every) != every or every < 1:
        raise ValueError(f"every must be a whole number >= 1, got {every!r}")
    width, height = size
    poser = ModelPoser()
    paint(poser.model)
    renderer = _make_renderer(poser.model, width, height)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    cam.trackbodyid = poser.torso
    cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
    try:
        for i in range(0, len(log), int(every)):
            poser.pose(log.position[i], log.rotation[i], log.joint_pos[i])
            renderer.update_scene(poser.data, camera=cam)
            yield renderer.render().copy()
    finally:
        renderer.close()


def frame_count(n_samples: int, every: int = 1) -> int:
    """Frames a video of ``n_samples`` samples has when keeping every ``every``-th one."""
    return math.ceil(n_samples / every)


def write_video(log: EpisodeLog, path: str | Path, size: tuple[int, int] = DEFAULT_SIZE, every: int = 1,
                fps: float | None = None, **camera: float) -> Path:
    """Write the episode as ``.mp4`` (H.264) or ``.gif``; real time by default (fps = 20 / every).

    Returns the path. The video has ``frame_count(len(log), every)`` frames (a GIF may merge
    consecutive identical frames into one longer frame: Pillow does that).
    """
    import imageio.v2 as imageio

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".mp4", ".gif"):
        raise ValueError(f"video path must end in .mp4 or .gif, got {path.name!r}")
    if size[0] % 16 or size[1] % 16:
        raise ValueError(f"video size must be multiples of 16 pixels (H.264 blocks), got {size}")
    fps = float(R.CONTROL_HZ) / every if fps is None else float(fps)
    path.parent.mkdir(parents=True, exist_ok=True)
    frames = render_frames(log, size, every, **camera)
    if suffix == ".mp4":
        with imageio.get_writer(path, format="FFMPEG", mode="I", fps=fps, codec="libx264", quality=7,
                                pixelformat="yuv420p", macro_block_size=16) as writer:
            for frame in frames:
                writer.append_data(frame)
    else:
        import imageio.v3 as iio

        iio.imwrite(path, np.stack(list(frames)), extension=".gif", duration=1000.0 / fps, loop=0)
    return path


def rollout_video(env: Any, path: str | Path, policy: Callable[[np.ndarray], np.ndarray] | None = None,
                  steps: int | None = None, seed: int | None = None, **kw: Any) -> tuple[Path, EpisodeLog]:
    """Roll out ``policy`` on ``env``, write the video, return (path, the episode log)."""
    log = record_rollout(env, policy, steps=steps, seed=seed)
    return write_video(log, path, **kw), log
