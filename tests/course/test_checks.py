"""Every exercise's check gives the right verdict on the library's answer, on each typical
wrong answer (with a useful hint), and on an unanswered stub."""

import time

import pytest

from realant_edu.course import check
from realant_edu.course.check import Exercise, Wrong, all_exercises, run_tests

EXERCISES = all_exercises()
IDS = [ex.id for ex in EXERCISES]


def test_there_are_exercises_for_several_lessons():
    lessons = {ex.id[:3] for ex in EXERCISES}
    assert {"l00", "l01"} <= lessons


@pytest.mark.parametrize("ex", EXERCISES, ids=IDS)
def test_reference_passes(ex):
    result = check(ex.id, ex.reference, quiet=True)
    assert result.passed, result.verdict
    assert result.verdict.startswith("PASS")
    hidden = check(ex.id, ex.reference, seed=1729, quiet=True)
    assert hidden.passed, hidden.verdict


@pytest.mark.parametrize("ex", EXERCISES, ids=IDS)
def test_typical_wrong_answers_fail_with_their_hint(ex):
    assert ex.wrong_answers, f"{ex.id} needs at least one typical wrong answer"
    for wrong in ex.wrong_answers:
        result = check(ex.id, wrong.answer, quiet=True)
        assert not result.passed, f"{ex.id}: the wrong answer hinted {wrong.hint!r} passed"
        assert wrong.hint in result.verdict, result.verdict
        assert result.or_reference(quiet=True) is ex.reference


@pytest.mark.parametrize("ex", EXERCISES, ids=IDS)
def test_unanswered_stub_says_not_answered(ex):
    def stub(*args, **kwargs):
        raise NotImplementedError()

    result = check(ex.id, stub, quiet=True)
    assert not result and result.unanswered
    assert "not answered yet" in result.verdict


def test_passing_answer_is_kept_and_verdict_printed(capsys):
    ex = EXERCISES[0]
    result = check(ex.id, ex.reference)
    assert result.or_reference() is ex.reference
    assert "PASS" in capsys.readouterr().out


def test_exception_in_answer_is_reported_with_its_line():
    def broken(episodes):
        return episodes / 0

    result = check("l00_robot_minutes", broken, quiet=True)
    assert not result
    assert "ZeroDivisionError" in result.verdict and "episodes / 0" in result.verdict


def test_endless_loop_times_out():
    def slow(x, rng):
        x()

    ex = Exercise("l99_slow", "a slow answer", reference=None, tests=[slow], timeout_s=0.3)

    def forever():
        while True:
            pass

    t0 = time.perf_counter()
    result = run_tests(ex, forever)
    assert time.perf_counter() - t0 < 5
    assert not result and "did not finish within 0.3 s" in result.verdict


def test_unknown_exercise_names_the_known_ones():
    with pytest.raises(KeyError, match="l00_robot_minutes"):
        check("l00_nope", lambda: None)
    with pytest.raises(KeyError, match="look like"):
        check("checksum", lambda: None)


def test_seeds_make_tests_reproducible():
    calls = []

    def record(answer, rng):
        calls.append(rng.random())

    ex = Exercise("l99_seed", "seeded", reference=None, tests=[record])
    run_tests(ex, None, seed=3)
    run_tests(ex, None, seed=3)
    run_tests(ex, None, seed=4)
    assert calls[0] == calls[1] != calls[2]


def test_wrong_is_an_assertion_error():
    assert issubclass(Wrong, AssertionError)
