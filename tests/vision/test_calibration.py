"""Camera calibration from synthetic ChArUco and chessboard views; calibration files."""

import json

import numpy as np
import pytest

from realant_edu.vision.boards import CHARUCO_BOARD, CHESSBOARD
from realant_edu.vision.calibration import CameraCalibration, CameraCalibrationError, calibrate, load_views
from realant_edu.vision.scene import rotation_from_rpy
from realant_edu.vision.synthetic import PlaneTexture, _warp_plane

TRUE = CameraCalibration((1280, 720), [[905.0, 0, 652.0], [0, 898.0, 351.0], [0, 0, 1]], np.zeros(5))


def _views(spec, n: int, rng, camera=TRUE):
    """Views of a board held 0.35-0.55 m from the camera, tilted up to ~35 deg."""
    import cv2

    image, margin = spec.texture()
    w, h = spec.size
    texture = PlaneTexture(image, w / 2 + margin, h / 2 + margin)
    views = []
    for i in range(n):
        R = rotation_from_rpy(np.pi + rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6), rng.uniform(-0.4, 0.4))
        t = np.array([rng.uniform(-0.08, 0.08), rng.uniform(-0.05, 0.05), rng.uniform(0.35, 0.55)])
        canvas = np.full((720, 1280), 120, np.uint8)
        assert _warp_plane(canvas, texture, R, t, camera.camera_matrix)
        canvas = cv2.GaussianBlur(canvas, (3, 3), 0)
        noise = np.round(rng.normal(0, 2, canvas.shape)).astype(np.int16)
        views.append((f"view{i:02d}.png", cv2.add(canvas, noise, dtype=cv2.CV_8U)))
    return views


@pytest.mark.parametrize("pattern, spec", [("charuco", CHARUCO_BOARD), ("chessboard", CHESSBOARD)])
def test_calibration_recovers_the_camera(pattern, spec):
    result = calibrate(_views(spec, 15, np.random.default_rng(0)), pattern)
    for name in ("fx", "fy", "cx", "cy"):
        assert getattr(result, name) == pytest.approx(getattr(TRUE, name), rel=0.01), name
    assert result.rms < 0.5
    assert len(result.per_view_errors) == 15 and not result.rejected_views
    assert np.all(np.abs(result.dist_coeffs[:2]) < 0.1)


def test_bad_views_are_rejected():
    rng = np.random.default_rng(2)
    views = _views(CHARUCO_BOARD, 12, rng)
    views.append(("blank.png", np.full((720, 1280), 128, np.uint8)))
    # a view from another camera (a zoomed lens): it cannot fit this camera's model
    other = CameraCalibration((1280, 720), [[1300.0, 0, 600], [0, 1300.0, 380], [0, 0, 1]], np.zeros(5))
    views += [("zoomed.png", img) for _, img in _views(CHARUCO_BOARD, 1, rng, other)]
    result = calibrate(views, "charuco")
    assert "blank.png" in result.rejected_views and "not found" in result.rejected_views["blank.png"]
    assert "zoomed.png" in result.rejected_views and "reprojection" in result.rejected_views["zoomed.png"]
    assert result.fx == pytest.approx(TRUE.fx, rel=0.01) and result.rms < 0.5


def test_too_few_views_is_a_clear_error():
    views = _views(CHARUCO_BOARD, 2, np.random.default_rng(3))
    with pytest.raises(CameraCalibrationError, match="only 2 usable"):
        calibrate(views, "charuco")
    with pytest.raises(CameraCalibrationError, match="one resolution"):
        calibrate(views + [("small.png", np.zeros((480, 640), np.uint8))], "charuco")


@pytest.mark.parametrize("suffix", [".yaml", ".json"])
def test_save_and_load_round_trip(tmp_path, suffix):
    c = CameraCalibration((1280, 720), TRUE.camera_matrix, [0.1, -0.2, 0.001, 0.002, 0.05], 0.21,
                          {"a.png": 0.2}, {"b.png": "board not found"})
    loaded = CameraCalibration.load(c.save(tmp_path / f"cam{suffix}"))
    assert loaded.image_size == (1280, 720) and loaded.rms == pytest.approx(0.21)
    np.testing.assert_allclose(loaded.camera_matrix, c.camera_matrix)
    np.testing.assert_allclose(loaded.dist_coeffs, c.dist_coeffs)
    assert loaded.rejected_views == {"b.png": "board not found"}


def test_missing_or_malformed_files_are_clear_errors(tmp_path):
    with pytest.raises(CameraCalibrationError, match="no camera calibration file at .*nothere.yaml"):
        CameraCalibration.load(tmp_path / "nothere.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("camera_matrix: [[1, 2\n  - oops")
    with pytest.raises(CameraCalibrationError, match="not a valid YAML"):
        CameraCalibration.load(bad)
    partial = tmp_path / "partial.json"
    partial.write_text(json.dumps({"image_size": [1280, 720]}))
    with pytest.raises(CameraCalibrationError, match=r"missing \['camera_matrix', 'dist_coeffs'\]"):
        CameraCalibration.load(partial)
    wrong = tmp_path / "wrong.json"
    wrong.write_text(json.dumps({"image_size": [1280, 720], "camera_matrix": [[1, 0], [0, 1]], "dist_coeffs": [0] * 5}))
    with pytest.raises(CameraCalibrationError, match="3x3"):
        CameraCalibration.load(wrong)
    with pytest.raises(CameraCalibrationError, match=r"\.yaml, \.yml or \.json"):
        TRUE.save(tmp_path / "cam.pkl")
    with pytest.raises(CameraCalibrationError, match="not a folder"):
        load_views(tmp_path / "none")


def test_scaled_calibration():
    half = TRUE.scaled_to(640, 360)
    assert half.fx == pytest.approx(TRUE.fx / 2) and half.cy == pytest.approx((TRUE.cy + 0.5) / 2 - 0.5)
    with pytest.raises(CameraCalibrationError, match="aspect ratio"):
        TRUE.scaled_to(640, 480)
