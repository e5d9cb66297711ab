"""The course's support code: exercise checks for the notebooks, fast mode, release and
grading tools for instructors.

In a notebook::

    from realant_edu.course import check, FAST
    result = check("l02_checksum", my_checksum)   # prints what is right and what is wrong
    checksum = result.or_reference()              # yours if it passed, else the library's
"""

from __future__ import annotations

import os

from realant_edu.course.check import CheckResult, Exercise, Wrong, WrongAnswer, check, get_exercise

FAST: bool = os.environ.get("REALANT_FAST", "0") not in ("", "0", "false", "False")
"""True when REALANT_FAST=1: short training and small images (what CI runs)."""


def fast_mode() -> bool:
    """Whether the notebooks run in fast mode (REALANT_FAST=1), read now from the environment."""
    return os.environ.get("REALANT_FAST", "0") not in ("", "0", "false", "False")


def written_for(version: str) -> None:
    """Say which library version a notebook was written for, and warn if this one differs."""
    from realant_edu import __version__

    if version.split(".")[:2] != __version__.split(".")[:2]:
        print(f"warning: this notebook was written for realant_edu {version}, you have {__version__}; "
              "some calls may have changed (see the changelog)")
    else:
        print(f"realant_edu {__version__} (this notebook was written for {version})"
              + (" - fast mode" if fast_mode() else ""))


__all__ = ["check", "CheckResult", "Exercise", "Wrong", "WrongAnswer", "get_exercise", "FAST", "fast_mode",
           "written_for"]
