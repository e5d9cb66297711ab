"""Helpers for the viewer tests: chromium availability and pixel colour masks."""

from __future__ import annotations

import numpy as np
import pytest

from realant_edu.viz.browser import find_chromium

needs_chromium = pytest.mark.skipif(find_chromium() is None, reason="Debian's chromium is not installed "
                                    "(apt-get install -y chromium, or `bash scripts/setup.sh --system`)")


def load_rgb(path) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB")).astype(np.int16)


def color_mask(img: np.ndarray, color: int, tol_hue: float = 12.0, min_sat: float = 0.45) -> np.ndarray:
    """Pixels whose hue is within ``tol_hue`` degrees of ``color``'s and that are saturated
    (lit faces of a Lambert surface keep the hue and change the brightness)."""
    import colorsys

    target_h = colorsys.rgb_to_hsv(((color >> 16) & 255) / 255, ((color >> 8) & 255) / 255, (color & 255) / 255)[0]
    rgb = img.astype(np.float64) / 255
    mx, mn = rgb.max(-1), rgb.min(-1)
    sat = np.where(mx > 0, (mx - mn) / np.maximum(mx, 1e-9), 0)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    d = np.maximum(mx - mn, 1e-9)
    h = np.where(mx == r, ((g - b) / d) % 6, np.where(mx == g, (b - r) / d + 2, (r - g) / d + 4)) * 60
    dh = np.abs((h - target_h * 360 + 180) % 360 - 180)
    return (dh < tol_hue) & (sat > min_sat) & (mx > 0.25)
