"""A running JupyterLab serves a course notebook and a headless Chromium shows it, with the
lesson's meshcat replay of the robot rendered inside."""

from __future__ import annotations

import colorsys
import json
import os
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import nbformat
import numpy as np
import pytest

from realant_edu.course import grading
from realant_edu.course.notebook_source import parse
from realant_edu.viz.browser import find_chromium, screenshot
from realant_edu.viz.scene import COLORS

ROOT = Path(__file__).resolve().parents[2]
pytestmark = [pytest.mark.browser, pytest.mark.slow,
              pytest.mark.skipif(find_chromium() is None, reason="Debian's chromium is not installed "
                                 "(apt-get install -y chromium, or `bash scripts/setup.sh --system`)")]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _hue_share(img: np.ndarray, color: int, tol: float = 12.0) -> float:
    """Share of saturated pixels whose hue is within ``tol`` degrees of ``color``'s."""
    target = colorsys.rgb_to_hsv(*(((color >> s) & 255) / 255 for s in (16, 8, 0)))[0] * 360
    rgb = img.astype(np.float64) / 255
    mx, mn = rgb.max(-1), rgb.min(-1)
    d = np.maximum(mx - mn, 1e-9)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    h = np.where(mx == r, ((g - b) / d) % 6, np.where(mx == g, (b - r) / d + 2, (r - g) / d + 4)) * 60
    near = np.abs((h - target + 180) % 360 - 180) < tol
    return float((near & ((mx - mn) / np.maximum(mx, 1e-9) > 0.45) & (mx > 0.25)).mean())


def _lesson_notebook_with_replay(folder: Path, data_dir: Path) -> Path:
    """Lesson 00's title and its 3D cells, executed and signed (trusted, so the HTML shows)."""
    cells = parse((ROOT / "notebooks" / "src" / "00_welcome.py").read_text())
    title = cells[0]["source"]
    code = [c["source"] for c in cells if c["kind"] == "code"]
    setup = next(s for s in code if s.startswith("import realant_edu"))
    replay = next(s for s in code if "show_replay(log)" in s)
    nb = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_markdown_cell(title.split("\n")[0]),
        nbformat.v4.new_code_cell(setup + "\nfrom realant_edu import robot\nimport numpy as np"),
        nbformat.v4.new_code_cell(replay),
    ])
    nb.metadata["kernelspec"] = {"display_name": "Python 3 (ipykernel)", "language": "python", "name": "python3"}
    path = folder / "00_welcome_3d.ipynb"
    nbformat.write(nb, path)
    executed = grading.execute(path, timeout=240, env={"REALANT_FAST": "1"})
    assert not grading.errors_in(executed), grading.errors_in(executed)
    html = [o for o in executed.cells[-1].outputs if "text/html" in o.get("data", {})]
    assert html and "<iframe" in html[0]["data"]["text/html"], "the replay cell displayed no inline viewer"
    from nbformat.sign import NotebookNotary

    NotebookNotary(data_dir=str(data_dir)).sign(executed)
    nbformat.write(executed, path)
    return path


@pytest.fixture
def lab(tmp_path):
    """A JupyterLab server on a free loopback port, serving tmp_path/notebooks; yields (url, folder)."""
    folder, data_dir = tmp_path / "notebooks", tmp_path / "jupyter-data"
    folder.mkdir()
    data_dir.mkdir()
    port, token = _free_port(), "realant-course-test"
    env = dict(os.environ, JUPYTER_DATA_DIR=str(data_dir), JUPYTER_RUNTIME_DIR=str(tmp_path / "runtime"),
               JUPYTER_CONFIG_DIR=str(tmp_path / "config"), MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    proc = subprocess.Popen(
        [sys.executable, "-m", "jupyterlab", "--no-browser", f"--ServerApp.port={port}", "--ServerApp.ip=127.0.0.1",
         f"--IdentityProvider.token={token}", f"--ServerApp.root_dir={folder}", "--ServerApp.port_retries=0"]
        + (["--allow-root"] if hasattr(os, "geteuid") and os.geteuid() == 0 else []),
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 120
        while True:
            try:
                with urllib.request.urlopen(f"{base}/api/status?token={token}", timeout=2) as r:
                    json.load(r)
                break
            except OSError:
                if proc.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError(f"JupyterLab did not start on port {port}: {proc.stderr.read()[-2000:]}")
                time.sleep(0.5)
        yield base, token, folder, data_dir
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def test_jupyterlab_shows_a_lesson_with_its_meshcat_replay(lab, tmp_path):
    base, token, folder, data_dir = lab
    nb = _lesson_notebook_with_replay(folder, data_dir)
    with urllib.request.urlopen(f"{base}/api/contents/{nb.name}?token={token}&content=0", timeout=10) as r:
        assert json.load(r)["type"] == "notebook"
    shot = screenshot(f"{base}/lab/tree/{nb.name}?token={token}", tmp_path / "lab.png", (1280, 900), settle_ms=25000)
    from PIL import Image

    img = np.asarray(Image.open(shot).convert("RGB")).astype(np.int16)
    assert img.std() > 10, "the JupyterLab page is blank"
    page = img[100:]  # below JupyterLab's menu and toolbar (its orange logo would pass for a leg)
    for part, least in (("leg", 0.0005), ("plate", 0.0005)):  # about 0.0015 each when the robot shows
        share = _hue_share(page, COLORS[part])
        assert share > least, (f"the robot's {part} colour covers only {100 * share:.3f}% of the JupyterLab page: "
                               f"the meshcat replay did not render (screenshot {shot})")
