"""`realant course`: open the course in JupyterLab, build the notebooks from their sources,
release student versions, autograde submissions."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path
from typing import Callable


def _open(args: argparse.Namespace) -> int:
    from realant_edu.course.grading import notebooks_dir

    folder = Path(args.dir) if args.dir else notebooks_dir()
    cmd = [sys.executable, "-m", "jupyterlab", f"--ServerApp.root_dir={folder}", f"--ServerApp.port={args.port}"]
    if args.no_browser:
        cmd.append("--no-browser")
    if args.ip:
        cmd.append(f"--ServerApp.ip={args.ip}")
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        cmd.append("--allow-root")  # containers and CI machines often run as root
    env = dict(os.environ)
    env.setdefault("MUJOCO_GL", "egl")
    print(f"starting JupyterLab on {folder} (stop it with Ctrl-C)")
    return subprocess.call(cmd, env=env)


def _build(args: argparse.Namespace) -> int:
    from realant_edu.course.grading import notebooks_dir
    from realant_edu.course.notebook_source import build_all

    folder = Path(args.dir) if args.dir else notebooks_dir()
    stale = build_all(folder, check_only=args.check)
    if args.check:
        if stale:
            print("out of date with notebooks/src (run `realant course build`): " + ", ".join(p.name for p in stale))
            return 1
        print("all notebooks match their sources")
        return 0
    print(f"built {len(stale)} notebook(s): " + ", ".join(p.name for p in stale) if stale else "nothing to build")
    return 0


def _release(args: argparse.Namespace) -> int:
    from realant_edu.course.grading import release

    written = release(Path(args.out), Path(args.dir) if args.dir else None, args.lesson or None, args.timeout)
    for p in written:
        print(f"wrote {p}")
    print(f"{len(written)} student notebook(s) in {args.out}: solutions and hidden tests removed")
    return 0


def _grade(args: argparse.Namespace) -> int:
    from realant_edu.course.grading import grade

    scores = grade(Path(args.submissions), Path(args.csv), Path(args.dir) if args.dir else None, args.timeout,
                   Path(args.keep) if args.keep else None, fast=not args.full)
    for s in scores:
        print(f"{s.student:20s} {s.lesson:28s} {s.score:5g} / {s.max_score:g}"
              + (f"   failed: {' '.join(s.failed_tests)}" if s.failed_tests else ""))
    print(f"scores written to {args.csv}")
    return 0


def _worksheets(args: argparse.Namespace) -> int:
    from realant_edu.course.worksheets import build_pdfs

    written = build_pdfs(Path(args.out), names=args.sheet or None)
    print(f"{len(written)} PDF(s) in {args.out}: " + ", ".join(p.name for p in written))
    return 0


def configure(parser: argparse.ArgumentParser) -> Callable[[argparse.Namespace], int]:
    """The `realant course` command and its subcommands."""
    sub = parser.add_subparsers(dest="action", required=True)

    p = sub.add_parser("open", help="start JupyterLab on the course notebooks")
    p.add_argument("--dir", help="folder to open (default: the notebooks/ of this checkout)")
    p.add_argument("--port", type=int, default=8888, help="port for JupyterLab (default 8888)")
    p.add_argument("--ip", help="address to listen on (default: JupyterLab's, localhost)")
    p.add_argument("--no-browser", action="store_true", help="do not open a browser")
    p.set_defaults(func=_open)

    p = sub.add_parser("build", help="build notebooks/NN_*.ipynb from notebooks/src/NN_*.py")
    p.add_argument("--dir", help="the notebooks folder (default: this checkout's)")
    p.add_argument("--check", action="store_true", help="only report notebooks that differ from their sources")
    p.set_defaults(func=_build)

    p = sub.add_parser("release", help="write the student versions (nbgrader generate_assignment)")
    p.add_argument("--out", default="release", help="folder for the student notebooks (default ./release)")
    p.add_argument("--lesson", action="append", help="only this lesson (02 or 02_servo_control); repeatable")
    p.add_argument("--dir", help="folder of source notebooks (default: this checkout's notebooks/)")
    p.add_argument("--timeout", type=int, default=300, help="per-cell timeout in seconds")
    p.set_defaults(func=_release)

    p = sub.add_parser("grade", help="autograde a folder of submissions (nbgrader autograde) into a CSV")
    p.add_argument("submissions", help="folder with one subfolder per student holding NN_name.ipynb files")
    p.add_argument("--csv", default="scores.csv", help="where to write the scores (default ./scores.csv)")
    p.add_argument("--dir", help="folder of source notebooks (default: this checkout's notebooks/)")
    p.add_argument("--keep", help="keep nbgrader's course folder (autograded notebooks, gradebook) here")
    p.add_argument("--full", action="store_true",
                   help="run the submissions in full mode (default: fast mode, short training cells)")
    p.add_argument("--timeout", type=int, default=300, help="per-cell timeout in seconds")
    p.set_defaults(func=_grade)

    p = sub.add_parser("worksheets", help="print the worksheets and lab sheets to PDF (headless Chromium)")
    p.add_argument("--out", default="worksheets-pdf", help="folder for the PDFs (default ./worksheets-pdf)")
    p.add_argument("--sheet", action="append", help="only this sheet (e.g. 02_servo_control); repeatable")
    p.set_defaults(func=_worksheets)

    return lambda args: args.func(args)
