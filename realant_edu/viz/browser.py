"""Headless Chromium screenshots of a viewer page (tests, `realant doctor`, course checks).

Uses Debian's ``chromium`` with software WebGL; the flags are the ones measured to work on
the course machines (shared/reference/dependencies-measured.md, section 4).
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


def find_chromium() -> str | None:
    """Path of a Chromium on PATH, or None."""
    for name in CHROMIUM_NAMES:
        path = shutil.which(name)
        if path:
            return path
    return None


def chromium_flags(user_data_dir: str) -> list[str]:
    """Flags for a headless, offline, sandbox-free Chromium with software WebGL."""
    return [
        "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync",
        f"--user-data-dir={user_data_dir}", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
        "--hide-scrollbars", "--mute-audio",
    ]


def screenshot(url: str, out: str | Path, size: tuple[int, int] = (800, 600), settle_ms: int = 4000,
               timeout: float = 180.0) -> Path:
    """Open ``url`` (http://... or a local HTML file path) headless and save a PNG screenshot.

    ``settle_ms`` is Chromium's virtual-time budget: how long the page may load and draw.
    Raises RuntimeError with Chromium's output when it is missing or no PNG comes back.
    """
    exe = find_chromium()
    if exe is None:
        raise RuntimeError("no chromium on PATH: install Debian's `chromium` (apt-get install -y chromium)")
    if "://" not in url:
        url = Path(url).resolve().as_uri()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.unlink(missing_ok=True)
    with tempfile.TemporaryDirectory(prefix="realant-chromium-") as profile:
        cmd = [exe, *chromium_flags(profile), f"--window-size={size[0]},{size[1]}",
               f"--virtual-time-budget={settle_ms}", f"--screenshot={out}", url]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if not out.exists():
        raise RuntimeError(f"chromium wrote no screenshot of {url} (exit {proc.returncode}): {proc.stderr[-2000:]}")
    return out
