"""`realant replay LOG`: an HTML replay and a video from an episode log file."""

from __future__ import annotations

from realant_edu.cli import main


def test_replay_writes_html_and_video(scripted_log, tmp_path, capsys):
    log = scripted_log.save(tmp_path / "ep.npz")
    code = main(["replay", str(log), "--video", str(tmp_path / "ep.mp4"), "--size", "160", "128", "--every", "10"])
    assert code == 0
    assert (tmp_path / "ep.html").stat().st_size > 800_000 and (tmp_path / "ep.mp4").stat().st_size > 0
    out = capsys.readouterr().out
    assert "61 samples" in out and "7 frames" in out


def test_replay_of_a_missing_log_says_so(tmp_path, capsys):
    assert main(["replay", str(tmp_path / "nope.npz")]) == 2
    assert "no episode log" in capsys.readouterr().out
