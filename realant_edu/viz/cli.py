"""`realant replay`: an episode log (.npz) -> a self-contained HTML replay and/or a video."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Callable


def configure(parser: argparse.ArgumentParser) -> Callable[[argparse.Namespace], int]:
    """Add the replay command's arguments; return the function that runs it."""
    parser.add_argument("log", type=Path, help="episode log (.npz written by EpisodeLog.save or record_rollout)")
    parser.add_argument("--html", type=Path, default=None, help="write an HTML replay here (default: LOG with .html)")
    parser.add_argument("--video", type=Path, default=None, help="also write a video (.mp4 or .gif) from MuJoCo's renderer")
    parser.add_argument("--size", type=int, nargs=2, default=(640, 480), metavar=("W", "H"), help="video size, pixels")
    parser.add_argument("--every", type=int, default=1, help="video: keep every N-th sample")
    parser.add_argument("--targets", action="store_true", help="HTML: also draw a see-through robot at the set-points")
    parser.add_argument("--no-html", action="store_true", help="only write the video")
    return run


def run(args: argparse.Namespace) -> int:
    from realant_edu.viz.episode import EpisodeLog

    try:
        log = EpisodeLog.load(args.log)
    except (FileNotFoundError, ValueError) as e:
        print(f"realant replay: {e}")
        return 2
    if not args.no_html:
        from realant_edu.viz.replay import replay_html

        out = args.html or args.log.with_suffix(".html")
        replay_html(log, out, show_targets=args.targets)
        print(f"wrote {out} ({len(log)} samples, {log.time[-1] - log.time[0]:.2f} s): open it in any browser")
    if args.video is not None:
        from realant_edu.viz.video import frame_count, write_video

        try:
            write_video(log, args.video, size=tuple(args.size), every=args.every)
        except (ValueError, RuntimeError) as e:
            print(f"realant replay: {e}")
            return 2
        print(f"wrote {args.video} ({frame_count(len(log), args.every)} frames)")
    return 0
