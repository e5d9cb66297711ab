"""``check(exercise_id, answer)``: run an exercise's tests on a student's answer and say,
in plain words, what is right and what is wrong.

An :class:`Exercise` holds the library's reference answer (the finished piece the lesson
builds), a list of behavioural tests and, for the course's own test suite, typical wrong
answers. A test is a function ``test(answer, rng)`` that raises :class:`Wrong` with a
sentence a student can act on ("your checksum for packet [01 04 02 2b 01] is 0x2c,
expected 0xcc: did you take the complement?"). Tests are seeded (the generator comes from
``seed``) and the whole check runs under a timeout.

The same call serves the student (it prints a verdict) and nbgrader (an autograded test
cell asserts on the returned :class:`CheckResult`). A wrong or unfinished answer never stops
a lesson: ``result.or_reference()`` hands back the student's answer when it passed and the
library's reference otherwise.
"""

from __future__ import annotations

import signal
import threading
import time
import traceback
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator, Sequence

import numpy as np

Test = Callable[[Any, np.random.Generator], None]


class Wrong(AssertionError):
    """Raised by an exercise test: the message says what is wrong, in plain words."""


class CheckTimeout(Exception):
    """An answer ran longer than its exercise allows."""


@dataclass(frozen=True)
class WrongAnswer:
    """A typical mistake, kept with the exercise so the course's tests can prove that
    ``check`` catches it and says something useful (``hint`` must appear in the verdict)."""

    answer: Any
    hint: str


@dataclass
class Exercise:
    """One graded exercise: what it asks, the library's answer, and how answers are tested."""

    id: str
    """Unique id, ``l<lesson>_<name>``, also the nbgrader grade_id of its test cell."""
    title: str
    """What the student writes, in a few words."""
    reference: Any
    """The library's own answer (a function or a value): what ``or_reference()`` falls back to."""
    tests: Sequence[Test]
    """Behavioural tests; each raises :class:`Wrong` with a plain-words message."""
    wrong_answers: Sequence[WrongAnswer] = ()
    """Typical wrong answers, each with a phrase its verdict must contain."""
    timeout_s: float = 30.0
    """Wall-clock limit for all tests together."""
    points: int = 1
    """nbgrader points of the exercise's test cell."""
    requires: Callable[[], Any] | None = None
    """Optional: called before testing, to fail clearly when a library part is missing."""


@dataclass
class TestOutcome:
    name: str
    passed: bool
    message: str = ""


@dataclass
class CheckResult:
    """What ``check`` found. Truthy when every test passed, so ``assert check(...)`` works."""

    exercise: Exercise
    answer: Any
    outcomes: list[TestOutcome] = field(default_factory=list)
    unanswered: bool = False
    seconds: float = 0.0

    @property
    def passed(self) -> bool:
        return bool(self.outcomes) and not self.unanswered and all(o.passed for o in self.outcomes)

    def __bool__(self) -> bool:
        return self.passed

    @property
    def messages(self) -> list[str]:
        """The plain-words message of every failed test."""
        return [o.message for o in self.outcomes if not o.passed]

    @property
    def verdict(self) -> str:
        """A short paragraph: one line for the exercise, one for each failure."""
        ex = self.exercise
        if self.passed:
            n = len(self.outcomes)
            return f"PASS {ex.id} ({ex.title}): {n} of {n} tests pass."
        lines = [f"FAIL {ex.id} ({ex.title}):"]
        if self.unanswered:
            lines.append(
                "  not answered yet: the cell still raises NotImplementedError. Replace "
                "`raise NotImplementedError()` with your answer, run the cell, then run this check again."
            )
        else:
            failed = [o for o in self.outcomes if not o.passed]
            lines.append(f"  {len(self.outcomes) - len(failed)} of {len(self.outcomes)} tests pass.")
            lines += [f"  - {o.message}" for o in failed]
        return "\n".join(lines)

    def or_reference(self, quiet: bool = False) -> Any:
        """The student's answer when it passed, else the library's reference (with a note)."""
        if self.passed:
            return self.answer
        if not quiet:
            print(f"note: going on with the library's reference for {self.exercise.id}, so the rest of "
                  "the lesson works; come back to your answer when you like.")
        return self.exercise.reference

    def __repr__(self) -> str:
        return self.verdict

    def _repr_pretty_(self, p, cycle) -> None:  # IPython display
        p.text(self.verdict)


# ---------------------------------------------------------------------------------------
# Registry: exercises live in realant_edu.course.exercises.lessonNN, loaded on first use
# ---------------------------------------------------------------------------------------
_REGISTRY: dict[str, Exercise] = {}


def register(*exercises: Exercise) -> None:
    """Add exercises to the registry (their modules call this at import)."""
    for ex in exercises:
        if ex.id in _REGISTRY and _REGISTRY[ex.id] is not ex:
            raise ValueError(f"exercise id {ex.id!r} is registered twice")
        _REGISTRY[ex.id] = ex


def get_exercise(exercise_id: str) -> Exercise:
    """The exercise with this id, importing its lesson's module on first use."""
    if exercise_id not in _REGISTRY:
        from realant_edu.course.exercises import load_lesson

        load_lesson(exercise_id)
    try:
        return _REGISTRY[exercise_id]
    except KeyError:
        known = ", ".join(sorted(_REGISTRY)) or "none loaded"
        raise KeyError(f"no exercise {exercise_id!r}; known exercises: {known}") from None


def all_exercises() -> list[Exercise]:
    """Every exercise of every lesson (loads all lesson modules)."""
    from realant_edu.course.exercises import load_all

    load_all()
    return [_REGISTRY[k] for k in sorted(_REGISTRY)]


# ---------------------------------------------------------------------------------------
# Running
# ---------------------------------------------------------------------------------------
@contextmanager
def _time_limit(seconds: float) -> Iterator[None]:
    """Raise CheckTimeout in this thread after ``seconds`` (main thread only, via SIGALRM;
    elsewhere the limit is not enforced)."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "setitimer"):
        yield
        return

    def _raise(signum, frame):
        raise CheckTimeout()

    old = signal.signal(signal.SIGALRM, _raise)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def _describe_exception(e: BaseException) -> str:
    tb = traceback.extract_tb(e.__traceback__)
    where = ""
    for frame in reversed(tb):
        if "realant_edu/course" not in frame.filename.replace("\\", "/"):
            where = f" (line {frame.lineno}: {frame.line.strip()})" if frame.line else ""
            break
    return f"{type(e).__name__}: {e}{where}"


def _is_unanswered(e: BaseException) -> bool:
    return isinstance(e, NotImplementedError)


def run_tests(exercise: Exercise, answer: Any, seed: int = 0) -> CheckResult:
    """Run an exercise's tests on an answer; never raises for a wrong answer."""
    result = CheckResult(exercise, answer)
    t0 = time.perf_counter()
    if exercise.requires is not None:
        exercise.requires()
    deadline = t0 + exercise.timeout_s
    try:
        with _time_limit(exercise.timeout_s):
            for i, test in enumerate(exercise.tests):
                name = getattr(test, "__name__", f"test {i + 1}")
                rng = np.random.default_rng([seed, i])
                try:
                    test(answer, rng)
                except Wrong as e:
                    result.outcomes.append(TestOutcome(name, False, str(e)))
                except CheckTimeout:
                    raise
                except Exception as e:  # the student's code raised: say what and where
                    if _is_unanswered(e):
                        result.unanswered = True
                        result.outcomes.append(TestOutcome(name, False, "not answered yet"))
                        break
                    result.outcomes.append(TestOutcome(name, False, f"your answer raised {_describe_exception(e)}"))
                else:
                    result.outcomes.append(TestOutcome(name, True))
                if time.perf_counter() > deadline:
                    raise CheckTimeout()
    except CheckTimeout:
        result.outcomes.append(TestOutcome(
            "timeout", False,
            f"the tests did not finish within {exercise.timeout_s:g} s: is there an endless loop, "
            "or a much slower method than needed?",
        ))
    result.seconds = time.perf_counter() - t0
    return result


def check(exercise_id: str, answer: Any, *, seed: int = 0, quiet: bool = False) -> CheckResult:
    """Test ``answer`` (a function or a value) on exercise ``exercise_id`` and print a verdict.

    ``seed`` picks the random test cases (graders use other seeds for hidden tests);
    ``quiet=True`` prints nothing (for autograded cells). The result is truthy when every
    test passed; ``result.or_reference()`` gives something safe to go on with.
    """
    result = run_tests(get_exercise(exercise_id), answer, seed=seed)
    if not quiet:
        print(result.verdict)
    return result


# ---------------------------------------------------------------------------------------
# Helpers for writing tests
# ---------------------------------------------------------------------------------------
def fmt(x: Any, digits: int = 4) -> str:
    """A compact, readable rendering of numbers and arrays for messages."""
    if isinstance(x, (bytes, bytearray)):
        return "[" + " ".join(f"{b:02x}" for b in x) + "]"
    a = np.asarray(x)
    if a.dtype.kind in "fc" or a.dtype.kind in "iu":
        if a.ndim == 0:
            return f"{a.item():.{digits}g}" if a.dtype.kind == "f" else str(a.item())
        return np.array2string(a, precision=digits, suppress_small=True, separator=", ", max_line_width=120)
    return repr(x)


def as_array(value: Any, shape: tuple[int, ...] | None, what: str) -> np.ndarray:
    """Turn an answer into a float array of the expected shape, or raise Wrong saying why."""
    if value is None:
        raise Wrong(f"{what} is None: did you forget to `return` it?")
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise Wrong(f"{what} should be numbers, got {type(value).__name__}: {value!r}") from None
    if shape is not None and a.shape != shape:
        raise Wrong(f"{what} should have shape {shape}, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise Wrong(f"{what} contains NaN or infinity: {fmt(a)}")
    return a


def close(got: Any, want: Any, atol: float, what: str, hint: str = "",
          diagnoses: Sequence[tuple[Any, str]] = ()) -> None:
    """Raise Wrong unless ``got`` matches ``want`` within ``atol`` (element-wise).

    ``diagnoses`` pairs the value a typical mistake would give with the question that
    points at it; the first that matches ``got`` becomes the hint.
    """
    want = np.asarray(want, dtype=np.float64)
    g = as_array(got, want.shape, what)
    if np.allclose(g, want, atol=atol, rtol=0):
        return
    for value, question in diagnoses:
        v = np.asarray(value, dtype=np.float64)
        if v.shape == g.shape and np.allclose(g, v, atol=atol, rtol=0):
            hint = question
            break
    err = float(np.max(np.abs(g - want)))
    msg = f"{what} is {fmt(g)}, expected {fmt(want)} (off by {err:.3g}, tolerance {atol:g})"
    raise Wrong(msg + (f": {hint}" if hint else ""))
