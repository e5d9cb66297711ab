"""The pose tracker: camera image -> the robot's tracked point and orientation in the world.

Per frame: detect the ArUco markers (``cv2.aruco.ArucoDetector``, sub-pixel corners), match
them to the floor board and the robot's tag board (``Board.matchImagePoints``), solve each
board's pose (``cv2.solvePnPGeneric`` with IPPE, for planar targets), and express the robot's
tag board in the floor board's frame: that is the tracked point (the tag plate's centre, top
face) with the body's axes, since the tag board is glued centred on the plate, its right
edge forward. The board placement adds the floor board's thickness (observation z is above
the floor) and, in a virtual scene, where the board lies in the sim's world.

A frame gives a pose only when the robot board shows at least ``min_robot_markers``
markers that are sharp and bright enough (``max_edge_width_px``, ``min_contrast``: a marker
smeared by motion blur still decodes, but its corners lie) and both boards' poses
reproject within ``max_reprojection_px``; otherwise the sample is *missing* (position and
rotation None), never a guess. A planar tag seen from above
has two poses that fit nearly equally well (the tilt "flip" the RealAnt paper saw); when
IPPE's two solutions fit within ``ambiguity_ratio`` of each other, the one whose z axis is
closer to the floor's normal wins, since the robot stands on the floor.

Jumps between frames are the estimator's job (its outlier filter), not the tracker's.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from realant_edu.vision.boards import FLOOR_BOARD, ROBOT_BOARD, MarkerGrid, get_dictionary
from realant_edu.vision.calibration import CameraCalibration
from realant_edu.vision.edges import refine_corners
from realant_edu.vision.images import check_image, to_gray
from realant_edu.vision.scene import BoardPlacement, compose, invert


@dataclass(frozen=True)
class PoseSample:
    """One timestamped pose measurement; position and rotation are None when the tag was lost."""

    t: float  # s, when the frame was captured
    position: np.ndarray | None  # (3,) tracked point, world, m
    rotation: np.ndarray | None  # (3, 3) body-to-world

    @property
    def ok(self) -> bool:
        return self.position is not None


@dataclass
class TrackerConfig:
    """Settings of the tracker; the defaults suit the boards in :mod:`boards` at 0.5-1.5 m."""

    board: BoardPlacement = field(default_factory=BoardPlacement)
    """where the floor board lies in the world, and its thickness"""
    min_robot_markers: int = 2
    """markers of the robot's tag board (of 4) needed for a pose"""
    min_floor_markers: int = 4
    """markers of the floor board (of 35) needed to (re)locate the board"""
    max_reprojection_px: float = 0.4
    """largest RMS reprojection error of a board pose that is trusted (px). Sharp synthetic
    frames give 0.02-0.1 px; motion blur that bends the corners gives 0.5 px and poses
    several degrees off. A real camera with a poor calibration may need more (watch the
    value in `realant track`'s messages)"""
    max_floor_reprojection_px: float = 1.0
    """the same for the floor board, whose many markers average their errors out (px)"""
    max_edge_width_px: float = 1.45
    """markers whose blurriest side is wider than this (gradient spread, px; 0.9-1.1 when
    sharp, 1.3 with 4 px of motion blur, 1.5-1.65 with 6 px) are not used: blurred corners give
    wrong poses"""
    min_contrast: float = 40.0
    """markers with less light-dark contrast than this (grey levels) are not used"""
    ambiguity_ratio: float = 2.0
    """IPPE's second solution counts as a rival when its error is within this factor"""
    static_camera: bool = True
    """keep the last floor-board pose when the board is not seen (the camera does not move)"""
    threshold_window_px: int = 11
    """adaptive-threshold window (px, odd): one window, about 2 marker cells at 1 m, instead of
    ArUco's three (3, 13, 23), which finds as many markers here in half the time"""
    corner_refinement: str = "edges"
    """'edges' (ArUco's sub-pixel corners, then lines fitted to the marker's sides, see
    :mod:`edges`), or ArUco's own 'subpix', 'contour' or 'none'"""


@dataclass
class TrackResult:
    """Everything the tracker found in one frame (for the pose, the display and debugging)."""

    sample: PoseSample
    reason: str  # "ok" or why there is no pose
    corners: tuple = ()  # detected marker corners, as ArucoDetector returns them
    ids: np.ndarray | None = None
    robot_markers: int = 0
    floor_markers: int = 0
    robot_in_camera: tuple[np.ndarray, np.ndarray] | None = None  # (rvec, tvec) of the tag board
    floor_in_camera: tuple[np.ndarray, np.ndarray] | None = None
    reprojection_px: float | None = None  # of the robot board's pose
    processing_s: float = 0.0  # frame arrival to pose (set by the pose process)
    image: np.ndarray | None = None  # the frame itself (a reference, for drawing)
    robot_edge_width_px: float | None = None  # sharpness of the robot's markers (see TrackerConfig)


class PoseTracker:
    """Turns camera frames into :class:`PoseSample` s (tracked point and rotation in the world)."""

    def __init__(
        self,
        calibration: CameraCalibration,
        config: TrackerConfig | None = None,
        robot_board: MarkerGrid = ROBOT_BOARD,
        floor_board: MarkerGrid = FLOOR_BOARD,
    ):
        import cv2

        if robot_board.dictionary != floor_board.dictionary:
            raise ValueError("the robot and floor boards must share one ArUco dictionary (one detection pass)")
        self.calibration = calibration
        self.config = config or TrackerConfig()
        params = cv2.aruco.DetectorParameters()
        methods = {"subpix": cv2.aruco.CORNER_REFINE_SUBPIX, "contour": cv2.aruco.CORNER_REFINE_CONTOUR,
                   "none": cv2.aruco.CORNER_REFINE_NONE, "edges": cv2.aruco.CORNER_REFINE_SUBPIX}
        if self.config.corner_refinement not in methods:
            raise ValueError(f"corner_refinement must be one of {list(methods)}, got {self.config.corner_refinement!r}")
        params.cornerRefinementMethod = methods[self.config.corner_refinement]
        w = int(self.config.threshold_window_px)
        if w < 3 or w % 2 == 0:
            raise ValueError(f"threshold_window_px must be odd and >= 3, got {self.config.threshold_window_px!r}")
        params.adaptiveThreshWinSizeMin = params.adaptiveThreshWinSizeMax = w
        self.detector = cv2.aruco.ArucoDetector(get_dictionary(robot_board.dictionary), params)
        self.robot_board, self.floor_board = robot_board, floor_board
        self._robot_cv, self._floor_cv = robot_board.cv_board(), floor_board.cv_board()
        self._robot_ids, self._floor_ids = set(robot_board.ids.tolist()), set(floor_board.ids.tolist())
        self._floor_pose: tuple[np.ndarray, np.ndarray] | None = None  # (R, t) floor board in camera
        self._board_to_world = self.config.board.to_world()

    def reset(self) -> None:
        """Forget the floor board's pose (after moving the camera)."""
        self._floor_pose = None

    def track(self, image: np.ndarray, t: float) -> TrackResult:
        """Find the robot in one frame captured at time ``t`` (s)."""
        import cv2

        check_image(image, self.calibration.image_size)
        gray = to_gray(image)
        corners, ids, _ = self.detector.detectMarkers(gray)
        missing = PoseSample(float(t), None, None)
        dropped, edge_width = 0, None
        if ids is not None and self.config.corner_refinement == "edges":
            refined, contrast, width = refine_corners(gray, np.array(corners))
            keep = (contrast >= self.config.min_contrast) & (width <= self.config.max_edge_width_px)
            on_robot = np.isin(ids.ravel(), self.robot_board.ids)
            if on_robot.any():
                edge_width = float(np.median(width[on_robot]))
            dropped = int(np.count_nonzero(~keep))
            corners = tuple(c.reshape(1, 4, 2) for c in refined[keep])
            ids = ids[keep] if keep.any() else None
        if ids is None:
            reason = f"no sharp markers ({dropped} too blurred or too dim)" if dropped else "no markers"
            return TrackResult(missing, reason, corners, ids, image=image, robot_edge_width_px=edge_width)
        flat = ids.ravel()
        n_robot = int(sum(i in self._robot_ids for i in flat))
        n_floor = int(sum(i in self._floor_ids for i in flat))
        result = TrackResult(missing, "", corners, ids, n_robot, n_floor, image=image, robot_edge_width_px=edge_width)

        if n_floor >= self.config.min_floor_markers:
            pose = self._solve(self._floor_cv, corners, ids, max_px=self.config.max_floor_reprojection_px)
            if pose is not None:
                R, tvec, err, _ = pose
                self._floor_pose = (R, tvec)
        if self._floor_pose is None:
            result.reason = f"floor board not found ({n_floor} of {len(self._floor_ids)} markers)"
            return result
        R_cf, t_cf = self._floor_pose
        result.floor_in_camera = (cv2.Rodrigues(R_cf)[0], t_cf.reshape(3, 1))
        if n_floor < self.config.min_floor_markers and not self.config.static_camera:
            result.reason = "floor board not seen in this frame"
            return result
        if n_robot < self.config.min_robot_markers:
            result.reason = f"robot tag not found ({n_robot} of {len(self._robot_ids)} markers" + (
                f"; {dropped} markers too blurred or too dim)" if dropped else ")")
            return result
        pose = self._solve(self._robot_cv, corners, ids, self.config.max_reprojection_px, up_in_camera=R_cf[:, 2])
        if pose is None:
            result.reason = "robot tag pose does not fit its corners"
            return result
        R_cr, t_cr, err, _ = pose
        result.reprojection_px = err
        result.robot_in_camera = (cv2.Rodrigues(R_cr)[0], t_cr.reshape(3, 1))
        R_fr, t_fr = compose(invert(R_cf, t_cf), (R_cr, t_cr))
        R_w, t_w = compose(self._board_to_world, (R_fr, t_fr))
        result.sample = PoseSample(float(t), t_w, R_w)
        result.reason = "ok"
        return result

    def __call__(self, image: np.ndarray, t: float) -> PoseSample:
        """The pose sample of one frame (see :meth:`track` for the details)."""
        return self.track(image, t).sample

    def _solve(self, board, corners, ids, max_px: float, up_in_camera: np.ndarray | None = None):
        """(R, t, rms_px, n_points) of a board in the camera frame, or None if it does not fit."""
        import cv2

        obj, img = board.matchImagePoints(corners, ids)
        if obj is None or len(obj) < 4:
            return None
        K, d = self.calibration.camera_matrix, self.calibration.dist_coeffs
        n, rvecs, tvecs, errs = cv2.solvePnPGeneric(obj, img, K, d, flags=cv2.SOLVEPNP_IPPE)
        if n == 0:
            return None
        errs = np.asarray(errs).ravel()
        best = int(np.argmin(errs))
        if up_in_camera is not None and n > 1:
            rival = 1 - best
            if errs[rival] <= self.config.ambiguity_ratio * max(errs[best], 1e-9):
                # two nearly equal fits: pick the one standing upright on the floor
                ups = [cv2.Rodrigues(r)[0][:, 2] @ up_in_camera for r in rvecs[:2]]
                best = int(np.argmax(ups))
        if errs[best] > max_px:
            return None
        R = cv2.Rodrigues(rvecs[best])[0]
        return R, np.asarray(tvecs[best], dtype=np.float64).ravel(), float(errs[best]), len(obj)
