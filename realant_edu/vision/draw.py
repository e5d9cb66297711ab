"""Drawing the tracker's view: markers, board axes, the pose and the frame rate."""

from __future__ import annotations

import math

import numpy as np


def annotate(result, body, calibration, fps: float = 0.0) -> tuple[np.ndarray, str]:
    """(BGR image with markers, both boards' axes and a text line, that text line)."""
    import cv2

    from realant_edu.estimation import rpy_from_matrix

    image = result.image
    if image is None:
        raise ValueError("the track result carries no image to draw on")
    out = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR) if image.ndim == 2 else image.copy()
    if result.ids is not None:
        cv2.aruco.drawDetectedMarkers(out, result.corners, result.ids)
    K, d = calibration.camera_matrix, calibration.dist_coeffs
    if result.floor_in_camera is not None:
        cv2.drawFrameAxes(out, K, d, *result.floor_in_camera, 0.1, 2)
    if result.robot_in_camera is not None:
        cv2.drawFrameAxes(out, K, d, *result.robot_in_camera, 0.08, 3)
    s = result.sample
    if s.ok:
        r, p, y = np.degrees(rpy_from_matrix(s.rotation))
        line = (f"x {s.position[0]:+.3f} y {s.position[1]:+.3f} z {s.position[2]:.3f} m  "
                f"roll {r:+.1f} pitch {p:+.1f} yaw {y:+.1f} deg")
        if body is not None:
            line += f"  v {math.hypot(body[0], body[1]):.2f} m/s"
    else:
        line = f"no pose: {result.reason}"
    line += f"  {fps:.0f} fps"
    cv2.putText(out, line, (10, 30), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (0, 0, 0), 4, cv2.LINE_AA)
    cv2.putText(out, line, (10, 30), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (255, 255, 255), 1, cv2.LINE_AA)
    return out, line
