"""`realant demo`: one episode of the gait through the env, a forward speed and a PNG."""

from __future__ import annotations

import re

import pytest

from realant_edu.cli import main


def test_demo_walks_and_writes_a_png(tmp_path, capsys):
    out = tmp_path / "demo.png"
    assert main(["demo", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    speed = float(re.search(r"forward speed ([+-][0-9.]+) m/s", text).group(1))
    assert speed > 0.1  # measured about 0.2 m/s
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert out.stat().st_size > 10_000


def test_demo_refuses_a_missing_folder(tmp_path):
    with pytest.raises(SystemExit, match="does not exist"):
        main(["demo", "--out", str(tmp_path / "nowhere" / "demo.png")])
