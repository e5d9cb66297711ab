"""Read ASCII STL files (what OpenSCAD writes) into triangles: bounding box and volume."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def read_ascii_stl(path: str | Path) -> np.ndarray:
    """Triangles of an ASCII STL file, shape (n, 3, 3) in the file's units (mm for OpenSCAD).

    Raises ValueError if the file is not ASCII STL or a facet does not have three vertices.
    """
    path = Path(path)
    text = path.read_text(errors="replace")
    if not text.lstrip().startswith("solid"):
        raise ValueError(f"{path} is not an ASCII STL file (it does not start with 'solid'); "
                         "export with `--export-format asciistl`")
    vertices = [line.split()[1:4] for line in text.splitlines() if line.lstrip().startswith("vertex")]
    if not vertices or len(vertices) % 3:
        raise ValueError(f"{path}: found {len(vertices)} vertices, expected a non-zero multiple of 3")
    return np.asarray(vertices, dtype=np.float64).reshape(-1, 3, 3)


def bounding_box(triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(lower corner, upper corner) of a triangle set."""
    points = triangles.reshape(-1, 3)
    return points.min(axis=0), points.max(axis=0)


def volume(triangles: np.ndarray) -> float:
    """Enclosed volume of a closed, outward-oriented mesh (sum of signed tetrahedra)."""
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)
