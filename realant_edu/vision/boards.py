"""The printed targets: the robot's tag board, the floor reference board and two calibration boards.

Board frames (all boards): origin at the centre of the printed pattern, on the paper's
surface; x to the right on the page, y up the page, z out of the paper (towards a viewer
looking at it). Lying on the floor this is the world frame of the contract (x forward,
y left, z up); on the robot's tag plate, with the page's right edge pointing forward, it
is the tracked point's frame (the tag plate's centre, top face) with the body's axes.

| board  | dictionary  | grid  | marker | gap   | IDs   | printed size      |
|--------|-------------|-------|--------|-------|-------|-------------------|
| robot  | DICT_4X4_50 | 2 x 2 | 50 mm  | 10 mm | 40-43 | 110 mm on the 130 mm tag plate |
| floor  | DICT_4X4_50 | 6 x 4 | 34 mm  | 6 mm  | 0-23  | 234 x 154 mm      |

The ChArUco calibration board (7 x 5 squares of 33 mm, 25 mm markers, DICT_5X5_100) and the
chessboard (7 x 5 squares of 33 mm: 6 x 4 inner corners) use a different dictionary, or
none, so they never get mistaken for the tracking boards. Every board fits on A4 and on
US Letter (`realant tags` writes them at true scale with a ruler).

IDs are numbered row by row from the top-left marker of the page. The 4x4 dictionary has
big cells (the robot's markers have 8.3 mm cells) so they survive blur and distance; the
reference code used DICT_ARUCO_ORIGINAL, a 2 x 2 board of 36 mm markers offset 2 cm from
the plate's centre and a 7 x 5 floor board of 34 mm markers (too big for Letter); ours has
fewer, bigger markers (5.7 mm cells) that are found faster and more precisely at 1 m.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from realant_edu.robot import TAG_PLATE_SIDE

TEXTURE_PX_PER_M = 4000.0
"""Resolution of the board images used for printing and for the synthetic camera (4 px/mm)."""


@dataclass(frozen=True)
class MarkerGrid:
    """A rectangular grid of ArUco markers, centred on its own frame (see the module docstring)."""

    name: str
    dictionary: str  # a cv2.aruco.DICT_* name
    columns: int
    rows: int
    marker_length: float  # m, black square side
    gap: float  # m, between neighbouring markers
    first_id: int

    @property
    def ids(self) -> np.ndarray:
        return np.arange(self.first_id, self.first_id + self.columns * self.rows, dtype=np.int32)

    @property
    def size(self) -> tuple[float, float]:
        """Printed width and height of the pattern (m)."""
        pitch = self.marker_length + self.gap
        return (self.columns * pitch - self.gap, self.rows * pitch - self.gap)

    def marker_centres(self) -> np.ndarray:
        """(N, 2) marker centres in the board frame (m), in ID order."""
        pitch = self.marker_length + self.gap
        cols, rows = np.meshgrid(np.arange(self.columns), np.arange(self.rows))
        x = (cols.ravel() - (self.columns - 1) / 2) * pitch
        y = ((self.rows - 1) / 2 - rows.ravel()) * pitch
        return np.stack([x, y], axis=1)

    def object_points(self) -> np.ndarray:
        """(N, 4, 3) float32 marker corners in the board frame, in OpenCV's corner order
        (top-left, top-right, bottom-right, bottom-left as the marker is printed)."""
        h = self.marker_length / 2
        offsets = np.array([[-h, h], [h, h], [h, -h], [-h, -h]])
        pts = self.marker_centres()[:, None, :] + offsets[None]
        return np.concatenate([pts, np.zeros(pts.shape[:2] + (1,))], axis=2).astype(np.float32)

    def cv_board(self):
        """The board as a ``cv2.aruco.Board`` with these object points and IDs."""
        import cv2

        return cv2.aruco.Board(list(self.object_points()), get_dictionary(self.dictionary), self.ids)

    def texture(self, px_per_m: float = TEXTURE_PX_PER_M, margin: float | None = None) -> tuple[np.ndarray, float]:
        """Greyscale image of the pattern on white paper, and the half-width margin used (m).

        The image spans [-w/2 - margin, w/2 + margin] x [-h/2 - margin, h/2 + margin]; the
        default margin is one marker cell plus a little (the white quiet zone markers need).
        """
        import cv2

        w, h = self.size
        if margin is None:
            margin = self.gap
        width_px = int(round((w + 2 * margin) * px_per_m))
        height_px = int(round((h + 2 * margin) * px_per_m))
        img = np.full((height_px, width_px), 255, np.uint8)
        side = int(round(self.marker_length * px_per_m))
        dictionary = get_dictionary(self.dictionary)
        for marker_id, (cx, cy) in zip(self.ids, self.marker_centres()):
            m = cv2.aruco.generateImageMarker(dictionary, int(marker_id), side)
            u0 = int(round((cx - self.marker_length / 2 + w / 2 + margin) * px_per_m))
            v0 = int(round((h / 2 + margin - (cy + self.marker_length / 2)) * px_per_m))
            img[v0 : v0 + side, u0 : u0 + side] = m
        return img, margin


def get_dictionary(name: str):
    """A predefined ArUco dictionary by its cv2.aruco name, e.g. 'DICT_4X4_50'."""
    import cv2

    if not hasattr(cv2.aruco, name):
        raise ValueError(f"unknown ArUco dictionary {name!r}: use a cv2.aruco.DICT_* name such as 'DICT_4X4_50'")
    return _dictionary(name)


@lru_cache(maxsize=None)
def _dictionary(name: str):
    import cv2

    return cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))


ROBOT_BOARD = MarkerGrid("robot", "DICT_4X4_50", columns=2, rows=2, marker_length=0.050, gap=0.010, first_id=40)
"""The tag board glued centred on the robot's tag plate, page-right = robot forward."""

FLOOR_BOARD = MarkerGrid("floor", "DICT_4X4_50", columns=6, rows=4, marker_length=0.034, gap=0.006, first_id=0)
"""The floor reference board: its frame is the world frame (x forward, y left, z up)."""

assert ROBOT_BOARD.size[0] < TAG_PLATE_SIDE, "the robot's tag board must fit on its tag plate"


@dataclass(frozen=True)
class CharucoSpec:
    """A ChArUco calibration board: a chessboard with ArUco markers in its white squares."""

    columns: int = 7  # squares
    rows: int = 5
    square_length: float = 0.033  # m
    marker_length: float = 0.025  # m
    dictionary: str = "DICT_5X5_100"

    @property
    def size(self) -> tuple[float, float]:
        return (self.columns * self.square_length, self.rows * self.square_length)

    def cv_board(self):
        """The board as a ``cv2.aruco.CharucoBoard`` (OpenCV's frame: origin at a corner, y down)."""
        import cv2

        return cv2.aruco.CharucoBoard(
            (self.columns, self.rows), self.square_length, self.marker_length, get_dictionary(self.dictionary)
        )

    def texture(self, px_per_m: float = TEXTURE_PX_PER_M, margin: float = 0.005) -> tuple[np.ndarray, float]:
        """Greyscale image of the board with a white margin (m); the same layout as the print."""
        w, h = self.size
        m_px = int(round(margin * px_per_m))
        size_px = (int(round(w * px_per_m)), int(round(h * px_per_m)))
        img = self.cv_board().generateImage(size_px, marginSize=0, borderBits=1)
        return np.pad(img, m_px, constant_values=255), margin


@dataclass(frozen=True)
class ChessboardSpec:
    """A plain chessboard for calibration; OpenCV finds its inner corners."""

    columns: int = 7  # squares (inner corners: columns - 1)
    rows: int = 5
    square_length: float = 0.033  # m

    @property
    def inner_corners(self) -> tuple[int, int]:
        return (self.columns - 1, self.rows - 1)

    @property
    def size(self) -> tuple[float, float]:
        return (self.columns * self.square_length, self.rows * self.square_length)

    def object_points(self) -> np.ndarray:
        """(K, 3) float32 inner corners, row by row, in the order findChessboardCorners returns them."""
        cols, rows = self.inner_corners
        gx, gy = np.meshgrid(np.arange(cols), np.arange(rows))
        pts = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], axis=1) * self.square_length
        return pts.astype(np.float32)

    def texture(self, px_per_m: float = TEXTURE_PX_PER_M, margin: float = 0.005) -> tuple[np.ndarray, float]:
        sq = int(round(self.square_length * px_per_m))
        cells = (np.add.outer(np.arange(self.rows), np.arange(self.columns)) % 2) * 255
        img = np.kron(cells, np.ones((sq, sq))).astype(np.uint8)
        return np.pad(img, int(round(margin * px_per_m)), constant_values=255), margin


CHARUCO_BOARD = CharucoSpec()
CHESSBOARD = ChessboardSpec()
