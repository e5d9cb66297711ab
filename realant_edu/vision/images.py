"""Image checks and conversions shared by the tracker and the calibration (clear errors on bad input)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


class ImageError(ValueError):
    """An image of the wrong type, shape or size, or a file that is not an image."""


def check_image(image, expected_size: tuple[int, int] | None = None) -> np.ndarray:
    """Return ``image`` if it is a uint8 greyscale (H, W) or BGR/BGRA (H, W, 3|4) array, else raise.

    ``expected_size`` (width, height), when given, must match: a calibration only holds at
    the resolution it was made at.
    """
    if not isinstance(image, np.ndarray):
        raise ImageError(f"expected an image as a numpy array, got {type(image).__name__}")
    if image.dtype != np.uint8:
        raise ImageError(
            f"expected an 8-bit image (dtype uint8), got dtype {image.dtype}; convert it, e.g. "
            "(img * 255).clip(0, 255).astype(np.uint8) for floats in 0..1"
        )
    if not (image.ndim == 2 or (image.ndim == 3 and image.shape[2] in (1, 3, 4))):
        raise ImageError(f"expected a greyscale (H, W) or colour (H, W, 3) image, got shape {image.shape}")
    if expected_size is not None and (image.shape[1], image.shape[0]) != tuple(expected_size):
        raise ImageError(
            f"image is {image.shape[1]}x{image.shape[0]} but the camera calibration is for "
            f"{expected_size[0]}x{expected_size[1]}: set the camera to that resolution or calibrate at this one"
        )
    return image


def to_gray(image) -> np.ndarray:
    """A checked image as one 8-bit channel (BGR and BGRA are converted)."""
    import cv2

    image = check_image(image)
    if image.ndim == 2:
        return image
    if image.shape[2] == 1:
        return image[:, :, 0]
    code = cv2.COLOR_BGR2GRAY if image.shape[2] == 3 else cv2.COLOR_BGRA2GRAY
    return cv2.cvtColor(image, code)


def read_image(path: str | Path) -> np.ndarray:
    """Read an image file (as OpenCV reads it, BGR), with a clear error if it cannot be read."""
    import cv2

    path = Path(path)
    if not path.is_file():
        raise ImageError(f"no image file at {path}")
    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise ImageError(f"{path} could not be read as an image (png, jpg, bmp, tif)")
    if img.dtype != np.uint8:
        raise ImageError(f"{path} is a {img.dtype} image; save 8-bit images for tracking and calibration")
    return img
