"""Sub-pixel marker corners from the marker's four edges (lines fitted to edge points).

ArUco's corner refinement (``cornerSubPix``) works on the corner's neighbourhood, where the
lens blur rounds the black square's corner: on our markers it lands 0.2-0.3 px inside the
true corner, which makes every board look a little smaller, hence further away (about 1 %
of the distance, a few millimetres at 1 m). The sides of the square stay straight under a
symmetric blur, so we locate each side precisely instead: along the side, take intensity
profiles across it, find the edge in each profile as the centroid of the dark-to-light
gradient, fit a line to those edge points, and intersect neighbouring lines.
"""

from __future__ import annotations

import numpy as np

SAMPLES_PER_SIDE = 8
STEP_PX = 0.5


def refine_corners(
    gray: np.ndarray, corners: np.ndarray, cells: int = 6, max_shift_px: float = 1.5
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Refine (N, 4, 2) marker corners (OpenCV's order, dark square inside) on a grey image.

    Returns the corners (N, 4, 2) float32, each marker's edge contrast (N,) in grey levels
    (light minus dark across its sides) and edge width (N,) in px (the spread of the
    gradient across its blurriest side: about 0.9 px for a sharp image, more with blur). ``cells`` is
    the marker's width in cells (4x4 bits plus the black border: 6). A corner that would
    move more than ``max_shift_px`` keeps its input value.
    """
    import cv2

    c = np.asarray(corners, dtype=np.float32).reshape(-1, 4, 2)
    if len(c) == 0:
        return c, np.zeros(0), np.zeros(0)
    nxt = np.roll(c, -1, axis=1)
    side = nxt - c  # (N, 4, 2)
    length = np.linalg.norm(side, axis=2, keepdims=True)
    d = side / np.maximum(length, 1e-9)
    n = np.stack([d[..., 1], -d[..., 0]], axis=-1)  # outward for OpenCV's clockwise corner order
    centre = c.mean(axis=1, keepdims=True)
    flip = np.sum(n * ((c + nxt) / 2 - centre), axis=2, keepdims=True) < 0
    n = np.where(flip, -n, n)
    # profile half-length: half a cell, within [1.5, 3] px
    cell = length.mean(axis=1, keepdims=True) / cells  # (N, 1, 1)
    radius = np.clip(cell * 0.5, 1.5, 3.0)
    fractions = np.linspace(0.2, 0.8, SAMPLES_PER_SIDE, dtype=np.float32)
    offsets = np.arange(-3.0, 3.0 + 1e-6, STEP_PX, dtype=np.float32)  # trimmed per marker by the radius mask
    base = c[:, :, None, :] + side[:, :, None, :] * fractions[None, None, :, None]  # (N, 4, S, 2)
    pts = base[:, :, :, None, :] + n[:, :, None, None, :] * offsets[None, None, None, :, None]  # (N,4,S,O,2)
    shape = pts.shape[:-1]
    flat = pts.reshape(-1, len(offsets), 2).astype(np.float32)
    values = cv2.remap(gray, flat[..., 0].copy(), flat[..., 1].copy(), cv2.INTER_LINEAR,
                       borderMode=cv2.BORDER_REPLICATE)
    profile = values.reshape(shape).astype(np.float32)
    inside = np.abs(offsets)[None, None, None, :] <= radius[..., None]  # (N, 1, 1, O) -> broadcast
    grad = np.diff(profile, axis=-1)  # dark (inside) to light (outside) is positive
    mid = (offsets[:-1] + offsets[1:]) / 2
    mask = inside[..., 1:] & inside[..., :-1]
    g = np.where(mask, np.maximum(grad, 0.0), 0.0)
    weight = g.sum(axis=-1)  # (N, 4, S): the contrast seen by each profile
    edge = (g * mid).sum(axis=-1) / np.maximum(weight, 1e-9)
    spread = np.sqrt((g * (mid - edge[..., None]) ** 2).sum(axis=-1) / np.maximum(weight, 1e-9))
    contrast = np.median(weight.reshape(len(c), -1), axis=1)
    width = np.median(spread, axis=2).max(axis=1)  # the blurriest side: motion smears some sides only
    q = base + n[:, :, None, :] * edge[..., None]  # edge points (N, 4, S, 2)
    ok = weight > 0.25 * np.median(weight, axis=-1, keepdims=True)
    lines = _fit_lines(q, ok)  # (N, 4, 3): a x + b y = c
    prev = np.roll(lines, 1, axis=1)  # corner k lies on side k-1 and side k
    refined = _intersect(prev, lines)
    c = c.astype(np.float64)
    shift = np.linalg.norm(refined - c, axis=2)
    good = np.isfinite(refined).all(axis=2) & (shift <= max_shift_px)
    return np.where(good[..., None], refined, c).astype(np.float32), contrast, width


def _fit_lines(points: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """Total-least-squares lines through the ``ok`` points: (..., S, 2) -> (..., 3) as (a, b, c)."""
    w = ok.astype(np.float64)
    sw = np.maximum(w.sum(axis=-1), 1e-9)
    x, y = points[..., 0].astype(np.float64), points[..., 1].astype(np.float64)
    mx, my = (w * x).sum(axis=-1) / sw, (w * y).sum(axis=-1) / sw
    dx, dy = x - mx[..., None], y - my[..., None]
    sxx, syy, sxy = (w * dx * dx).sum(axis=-1), (w * dy * dy).sum(axis=-1), (w * dx * dy).sum(axis=-1)
    theta = 0.5 * np.arctan2(2 * sxy, sxx - syy)  # the line's direction (principal axis)
    a, b = -np.sin(theta), np.cos(theta)
    return np.stack([a, b, a * mx + b * my], axis=-1)


def _intersect(l1: np.ndarray, l2: np.ndarray) -> np.ndarray:
    det = l1[..., 0] * l2[..., 1] - l1[..., 1] * l2[..., 0]
    x = (l1[..., 2] * l2[..., 1] - l1[..., 1] * l2[..., 2]) / det
    y = (l1[..., 0] * l2[..., 2] - l1[..., 2] * l2[..., 0]) / det
    return np.stack([x, y], axis=-1)
