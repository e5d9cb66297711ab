"""The fuzz suite (issue 20): every decoder and loader, fed generated and mutated input,
raises only its documented error, and what it accepts can be used.

CI runs a few hundred cases a test (a few seconds each). For the full run, set the number
of cases per test and lift pytest's time limit::

    REALANT_FUZZ_EXAMPLES=100000 .venv/bin/python -m pytest tests/fuzz -q -p no:randomly --timeout=0

The summary at the end gives the cases run per decoder and what they ended in; with
``REALANT_FUZZ_REPORT=path.json`` it is written there too.
"""

from __future__ import annotations

import collections
import json
import os
import tempfile
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

EXAMPLES = int(os.environ.get("REALANT_FUZZ_EXAMPLES", "0") or 0)
TALLY: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
SECONDS: dict[str, float] = collections.defaultdict(float)


def fuzz_settings(ci_examples: int):
    """Hypothesis settings of one fuzz test: ``ci_examples`` cases in CI (deterministic, no
    example database), or REALANT_FUZZ_EXAMPLES cases for the full run; no deadline (the
    budget is pytest's timeout of the test)."""
    return settings(max_examples=EXAMPLES or ci_examples, deadline=None, database=None, derandomize=not EXAMPLES,
                    suppress_health_check=list(HealthCheck), print_blob=True)


def budget(seconds: float):
    """pytest's time limit of a fuzz test in CI; none for the full run (REALANT_FUZZ_EXAMPLES)."""
    return pytest.mark.timeout(0 if EXAMPLES else seconds)


def tally(decoder: str, outcome: str) -> None:
    """Count one case of ``decoder`` and how it ended ('ok' or the documented error's name)."""
    TALLY[decoder][outcome] += 1


@pytest.fixture(scope="session")
def scratch() -> Path:
    """A folder for the files the loaders read, in memory where there is a tmpfs."""
    base = "/dev/shm" if os.path.isdir("/dev/shm") and os.access("/dev/shm", os.W_OK) else None
    with tempfile.TemporaryDirectory(prefix="realant-fuzz-", dir=base) as d:
        yield Path(d)


@pytest.fixture(autouse=True)
def _timed(request):
    t = time.monotonic()
    yield
    SECONDS[request.node.name] += time.monotonic() - t


def pytest_terminal_summary(terminalreporter):
    if not TALLY:
        return
    tr = terminalreporter
    tr.section("fuzz cases per decoder")
    for name in sorted(TALLY):
        c = TALLY[name]
        outcomes = ", ".join(f"{k} {v}" for k, v in c.most_common())
        tr.write_line(f"{name}: {sum(c.values())} cases ({outcomes})")
    path = os.environ.get("REALANT_FUZZ_REPORT")
    if path:
        Path(path).write_text(json.dumps({"examples_per_test": EXAMPLES or "ci", "decoders": TALLY,
                                          "seconds_per_test": SECONDS}, indent=1, default=dict))


@pytest.fixture(autouse=True)
def _denormals():
    """Hypothesis draws subnormal floats, which it cannot do once an agent built earlier in
    this process has turned on flush-to-zero (realant_edu.rl.common.adam); turn it off."""
    from realant_edu.rl.common import flush_denormals

    flush_denormals(False)
