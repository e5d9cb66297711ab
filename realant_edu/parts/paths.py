"""Where the hardware files live: the repository's top-level ``hardware/`` folder."""

from __future__ import annotations

from pathlib import Path

HARDWARE_DIR = Path(__file__).resolve().parents[2] / "hardware"
BOM_CSV = HARDWARE_DIR / "bom.csv"
PARTS_DIR = HARDWARE_DIR / "parts"
PARAMS_SCAD = PARTS_DIR / "realant_params.scad"
WIRING_SVG = HARDWARE_DIR / "wiring.svg"


def require(path: Path, what: str) -> Path:
    """Return ``path`` if it exists, else raise FileNotFoundError saying what it is and what to do."""
    if not path.exists():
        raise FileNotFoundError(
            f"no {what} at {path}: the hardware/ folder ships with the git repository, not with "
            "the installed package; run from a clone (git clone ... && pip install -e .) or pass the "
            "file's path explicitly"
        )
    return path
