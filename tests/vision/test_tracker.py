"""The tracker on synthetic frames of known poses: accuracy, no false poses, missing samples."""

import math

import numpy as np
import pytest

from realant_edu.vision.calibration import CameraCalibration
from realant_edu.vision.images import ImageError
from realant_edu.vision.scene import rotation_angle, rotation_from_rpy
from realant_edu.vision.synthetic import Effects, SyntheticCamera
from realant_edu.vision.tracker import PoseTracker, TrackerConfig

from .scenes import BOARD, random_poses


def _errors(camera, tracker, poses, joint_angles):
    pos, rot, missing = [], [], 0
    for p, R in poses:
        sample = tracker(camera.render(p, R, joint_angles), 0.0)
        if not sample.ok:
            missing += 1
            continue
        pos.append(np.linalg.norm(sample.position - p))
        rot.append(math.degrees(rotation_angle(sample.rotation, R)))
    return np.array(pos), np.array(rot), missing


@pytest.mark.parametrize("distorted", [False, True])
def test_accuracy_across_tracking_area(distorted, joint_angles):
    rng = np.random.default_rng(5)
    calibration = CameraCalibration.ideal()
    if distorted:  # a Brio-like lens: the tracker must model distortion, not just the pinhole
        calibration = CameraCalibration(calibration.image_size, calibration.camera_matrix,
                                        [0.10, -0.20, 0.0, 0.0, 0.08])
    camera = SyntheticCamera(calibration, board=BOARD, rng=rng)
    tracker = PoseTracker(calibration, TrackerConfig(board=BOARD))
    pos, rot, missing = _errors(camera, tracker, random_poses(rng, 40), joint_angles)
    assert missing == 0
    assert np.median(pos) <= 0.003, f"median position error {np.median(pos) * 1000:.2f} mm"
    assert np.median(rot) <= 1.0 and np.percentile(rot, 90) <= 1.0, f"orientation errors {np.sort(rot)[-5:]} deg"
    assert pos.max() < 0.01


def test_height_is_above_the_floor_not_the_board(joint_angles):
    """Observation z is measured from the floor: the tracker adds the board's thickness."""
    camera = SyntheticCamera(board=BOARD, effects=Effects(noise_sigma=0))
    p = np.array([0.1, -0.05, 0.048])
    thin = PoseTracker(camera.calibration, TrackerConfig(board=BOARD))
    z_right = thin(camera.render(p, np.eye(3), joint_angles), 0).position[2]
    from dataclasses import replace

    wrong = PoseTracker(camera.calibration, TrackerConfig(board=replace(BOARD, thickness=0.0)))
    z_wrong = wrong(camera.render(p, np.eye(3), joint_angles), 0).position[2]
    assert abs(z_right - p[2]) < 0.003
    assert z_right - z_wrong == pytest.approx(BOARD.thickness, abs=1e-6)


def test_no_pose_without_tags():
    """Frames without any tag (bare floor, noise, stripes, a dark robot without its plate): no pose."""
    rng = np.random.default_rng(1)
    camera = SyntheticCamera(board=BOARD)
    tracker = PoseTracker(camera.calibration, TrackerConfig(board=BOARD))
    frames = [
        np.full((720, 1280), 110, np.uint8),
        rng.integers(0, 256, (720, 1280), dtype=np.uint8),
        (np.indices((720, 1280)).sum(axis=0) // 17 % 2 * 255).astype(np.uint8),
        np.kron(rng.integers(0, 2, (72, 128)), np.ones((10, 10))).astype(np.uint8) * 255,
    ]
    for frame in frames:
        result = tracker.track(frame, 0.0)
        assert not result.sample.ok
        assert result.robot_markers == 0 and result.floor_markers == 0
    # the floor board alone: located, but no robot pose
    result = tracker.track(camera.render(None), 0.0)
    assert not result.sample.ok and result.floor_markers >= 20 and "robot" in result.reason


def test_blurred_or_occluded_frame_is_a_missing_sample(joint_angles):
    camera = SyntheticCamera(board=BOARD)
    tracker = PoseTracker(camera.calibration, TrackerConfig(board=BOARD))
    p, R = np.array([0.15, -0.05, 0.11]), rotation_from_rpy(0.05, -0.03, 0.7)
    assert tracker(camera.render(p, R, joint_angles), 0.0).ok
    degraded = {
        "fast motion": Effects(motion_blur_px=25, motion_blur_angle_deg=20),
        "motion": Effects(motion_blur_px=8),
        "motion, other way": Effects(motion_blur_px=7, motion_blur_angle_deg=90),
        "motion, diagonal": Effects(motion_blur_px=6, motion_blur_angle_deg=45),
        "covered tag": Effects(occlusion=0.9),
    }
    for name, effects in degraded.items():
        sample = tracker(camera.render(p, R, joint_angles, effects=effects), 1.0)
        assert not sample.ok, name
        assert sample.position is None and sample.rotation is None and sample.t == 1.0
    # milder degradations either give the right pose or none: never a wrong one
    milder = [Effects(motion_blur_px=b, motion_blur_angle_deg=a) for b in (3, 4, 5, 6) for a in (0, 45, 90, 135)]
    milder += [Effects(occlusion=0.45), Effects(gain=0.5, light_falloff=0.4), Effects(gain=0.08), Effects(noise_sigma=8)]
    found = 0
    for effects in milder:
        sample = tracker(camera.render(p, R, joint_angles, effects=effects), 2.0)
        if sample.ok:
            found += 1
            assert np.linalg.norm(sample.position - p) < 0.003, effects
            assert rotation_angle(sample.rotation, R) < math.radians(1), effects
    assert found >= len(milder) // 2  # and most of them are still tracked


def test_floor_board_pose_is_kept_for_a_static_camera(joint_angles):
    """With the board hidden (say, by a leg), a static camera reuses the board's last pose."""
    camera = SyntheticCamera(board=BOARD)
    tracker = PoseTracker(camera.calibration, TrackerConfig(board=BOARD))
    p, R = np.array([0.0, -0.1, 0.1]), np.eye(3)
    assert tracker(camera.render(p, R, joint_angles), 0.0).ok
    hidden = camera.render(p, R, joint_angles)
    corners = camera.project(np.array([[BOARD.x - 0.14, BOARD.y - 0.1, 0], [BOARD.x + 0.14, BOARD.y + 0.1, 0]]))
    (u0, v1), (u1, v0) = np.round(corners).astype(int)
    hidden[max(v0, 0):v1, u0:u1] = 90
    result = tracker.track(hidden, 0.05)
    assert result.floor_markers == 0 and result.sample.ok
    assert np.linalg.norm(result.sample.position - p) < 0.005
    moving = PoseTracker(camera.calibration, TrackerConfig(board=BOARD, static_camera=False))
    moving.track(camera.render(p, R, joint_angles), 0.0)
    assert not moving(hidden, 0.05).ok


def test_bad_images_are_clear_errors():
    tracker = PoseTracker(CameraCalibration.ideal())
    with pytest.raises(ImageError, match="uint8"):
        tracker(np.zeros((720, 1280), np.float32), 0.0)
    with pytest.raises(ImageError, match="640x480.*1280x720"):
        tracker(np.zeros((480, 640), np.uint8), 0.0)
    with pytest.raises(ImageError, match="numpy array"):
        tracker("frame.png", 0.0)
    with pytest.raises(ImageError, match="shape"):
        tracker(np.zeros((720, 1280, 2), np.uint8), 0.0)


def test_colour_frames_track_like_grey_ones(joint_angles):
    camera = SyntheticCamera(board=BOARD, color=True)
    tracker = PoseTracker(camera.calibration, TrackerConfig(board=BOARD))
    frame = camera.render(np.array([0.3, 0.0, 0.1]), np.eye(3), joint_angles)
    assert frame.shape == (720, 1280, 3)
    assert np.linalg.norm(tracker(frame, 0).position - [0.3, 0.0, 0.1]) < 0.005
