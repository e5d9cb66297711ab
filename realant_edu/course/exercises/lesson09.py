"""Lesson 09 (the real robot): one joint's calibration from two readings, and the servo check
between episodes.

- ``l09_joint_calibration``: :func:`realant_edu.hardware.calibrate.joint_calibration`, the rule
  `realant board calibrate` applies to each joint: the reading at the joint's zero is the offset, the
  sign of the change when the joint is turned the positive way is the direction, and a turn
  of fewer than :data:`~realant_edu.hardware.calibrate.MIN_TURN_UNITS` units, either way, is
  refused.
- ``l09_servo_problems``: :func:`realant_edu.hardware.servo_check.servo_problems`, the safety
  rules of ``hardware/safety.md`` on one status reading (temperatures and voltages).
"""

from __future__ import annotations

import numpy as np

from realant_edu import robot
from realant_edu.course.check import Exercise, Wrong, WrongAnswer, fmt, register
from realant_edu.hardware import servo_check as sc
from realant_edu.hardware.calibrate import MIN_TURN_UNITS, joint_calibration


# ---------------------------------------------------------------------------------------
# l09_joint_calibration
# ---------------------------------------------------------------------------------------
def _calibrate_or_hint(f, sid: int, zero: float, turned: float):
    """The answer's calibration for a turn it must accept, or Wrong saying why it refused."""
    delta = turned - zero
    try:
        return f(sid, zero, turned)
    except ValueError as e:
        hint = ""
        if delta <= -MIN_TURN_UNITS:
            hint = (": a mirrored servo's register goes DOWN when the joint turns the positive way; compare the "
                    "size of the turn, abs(turn), with MIN_TURN_UNITS")
        elif abs(abs(delta) - MIN_TURN_UNITS) < 1e-9:
            hint = f": a turn of at least MIN_TURN_UNITS ({MIN_TURN_UNITS}) units is enough (refuse only fewer)"
        raise Wrong(f"your answer raised ValueError ({e}) for servo {sid} reading {zero:g} at zero and {turned:g} "
                    f"turned, a turn of {delta:+g} units that is big enough{hint}") from None


def _check_one(got, sid: int, zero: float, turned: float) -> None:
    want = joint_calibration(sid, zero, turned)
    what = f"your calibration for servo {sid} reading {zero:g} at zero and {turned:g} turned"
    if not isinstance(got, robot.JointCalibration):
        raise Wrong(f"{what} is a {type(got).__name__} ({got!r}): return a robot.JointCalibration(servo_id, "
                    "offset, direction)")
    if got.servo_id != sid:
        raise Wrong(f"{what} has servo_id {got.servo_id!r}, expected {sid}: the servo_id argument is the servo's ID")
    offset = float(got.offset)
    if abs(offset - want.offset) > 1e-9:
        hint = ""
        if abs(offset - turned) < 1e-9:
            hint = ": the offset is the reading AT the zero pose"
        elif abs(offset - round(want.offset)) < 1e-9:
            hint = ": keep the reading as it is (an average of frames can be fractional), do not round it"
        elif abs(offset) < 10:
            hint = ": the offset is in register units, the reading itself, not an angle"
        raise Wrong(f"{what} has offset {offset:g}, expected {want.offset:g}{hint}")
    if got.direction != want.direction:
        raise Wrong(f"{what} has direction {got.direction!r}, expected {want.direction:+d}: the direction is +1 "
                    "when the register grows as the joint turns the positive way, -1 when it shrinks")


def _test_calibration(f, rng: np.random.Generator) -> None:
    """Turns big enough, both ways, from whole and averaged (fractional) readings."""
    cases = [(1, 512.0, 614.0), (4, 530.0, 420.0), (7, 300.0, 341.0), (2, 700.0, 600.0)]
    for _ in range(4):
        zero = float(np.round(rng.uniform(200, 800), 1))
        turn = float(rng.choice([-1, 1]) * rng.uniform(MIN_TURN_UNITS + 5, 150))
        cases.append((int(rng.integers(1, 9)), zero, float(np.round(zero + turn, 1))))
    for sid, zero, turned in cases:
        _check_one(_calibrate_or_hint(f, sid, zero, turned), sid, zero, turned)


def _test_threshold_edge(f, rng: np.random.Generator) -> None:
    """A turn of exactly MIN_TURN_UNITS, either way, is accepted."""
    zero = float(rng.integers(300, 700))
    for sign in (1, -1):
        turned = zero + sign * MIN_TURN_UNITS
        _check_one(_calibrate_or_hint(f, 5, zero, turned), 5, zero, turned)


def _test_too_small(f, rng: np.random.Generator) -> None:
    """Turns smaller than MIN_TURN_UNITS either way raise ValueError (both signs, near the threshold too)."""
    zero = float(rng.integers(300, 700))
    sizes = [0.0, 3.0, 10.0, 15.5, 20.0, float(MIN_TURN_UNITS) - 1, float(MIN_TURN_UNITS) - 0.4]
    accepted = []
    for size in sizes:
        for sign in (1, -1):
            turn = sign * size
            try:
                got = f(2, zero, zero + turn)
            except ValueError:
                continue
            accepted.append((turn, got))
    if not accepted:
        return
    turns = sorted({t for t, _ in accepted})
    positive = [t for t in turns if t > 0]
    negative = [t for t in turns if t < 0]
    refused_some_small = len(accepted) < 2 * len(sizes)
    if negative and not positive:
        hint = ("small turns either way are too small to trust: compare the size of the turn, abs(turn), "
                "with MIN_TURN_UNITS")
    elif refused_some_small and min(abs(t) for t in turns) >= 10:
        hint = (f"use the library's threshold MIN_TURN_UNITS ({MIN_TURN_UNITS} units, about 9 deg), not a "
                "number of your own")
    else:
        hint = f"raise ValueError when the joint turned fewer than MIN_TURN_UNITS ({MIN_TURN_UNITS}) units"
    turn, got = accepted[0]
    raise Wrong(f"a turn of {turn:+g} units (about {abs(turn) * robot.SERVO_DEG_PER_UNIT:.0f} deg) gave {got!r} "
                f"instead of ValueError (accepted turns: {', '.join(f'{t:+g}' for t in turns)}): {hint}, "
                "since noise could flip the direction of so small a turn")


# ---------------------------------------------------------------------------------------
# l09_servo_problems
# ---------------------------------------------------------------------------------------
def _healthy(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    n = robot.NUM_JOINTS
    return np.round(rng.uniform(28.0, sc.PAUSE_TEMPERATURE_C - 3, n), 0), np.round(rng.uniform(11.4, 12.3, n), 1)


def _pairs(got, what: str) -> set[tuple[str, str]]:
    if got is None:
        raise Wrong(f"{what} is None: did you forget to `return` the list of problems?")
    if isinstance(got, (str, bytes, dict)) or not hasattr(got, "__iter__"):
        raise Wrong(f"{what} is {got!r}: return a list of (joint name, problem) pairs, [] when all is well")
    out = set()
    for item in got:
        if not (isinstance(item, (tuple, list)) and len(item) == 2 and all(isinstance(s, str) for s in item)):
            raise Wrong(f"{what} holds {item!r}: each problem is a pair (joint name, problem), e.g. "
                        "('bl_ankle', 'hot')")
        if item[0] not in robot.JOINT_NAMES:
            raise Wrong(f"{what} names joint {item[0]!r}: joints are {', '.join(robot.JOINT_NAMES)}")
        if item[1] not in sc.PROBLEMS:
            raise Wrong(f"{what} reports problem {item[1]!r}: problems are {', '.join(map(repr, sc.PROBLEMS))}")
        out.add((item[0], item[1]))
    return out


def _hint(kind: str, value: float, missing: set, extra: set) -> str:
    missed, added = {p for _, p in missing}, {p for _, p in extra}
    if kind == "temperature":
        if value > sc.TEMPERATURE_CUTOFF_C and "hot" in added:
            return (f"above TEMPERATURE_CUTOFF_C ({sc.TEMPERATURE_CUTOFF_C:g} C) a servo is 'overheated', and not "
                    "also 'hot'")
        if "overheated" in missed | added:
            return (f"'overheated' means above TEMPERATURE_CUTOFF_C ({sc.TEMPERATURE_CUTOFF_C:g} C, the board's "
                    "cut-off); at it or below, a warm servo is 'hot'")
        return (f"a servo at PAUSE_TEMPERATURE_C ({sc.PAUSE_TEMPERATURE_C:g} C) or warmer, up to the cut-off, is "
                "'hot'; use the library's constants, not numbers of your own")
    if kind == "voltage":
        lo, hi = sc.VOLTAGE_RANGE_V
        if value > hi and "voltage" in missed:
            return f"a voltage too high (above {hi:g} V, VOLTAGE_RANGE_V's upper end) is a problem too"
        return f"the voltage must lie in VOLTAGE_RANGE_V, {lo:g} to {hi:g} V, ends included"
    if kind == "nan":
        return "a NaN reading (the servo sent nothing) is 'no reading'; NaN compares False with every number"
    return "check every rule on every servo: one servo can have several problems"


def _expect(f, temperature, voltage, what: str, kind: str, value: float) -> None:
    want = set(sc.servo_problems(temperature, voltage))
    got = _pairs(f(temperature.copy(), voltage.copy()), f"your problems for {what}")
    if got == want:
        return
    missing, extra = want - got, got - want
    parts = []
    if missing:
        parts.append(f"missed {sorted(missing)}")
    if extra:
        parts.append(f"reported {sorted(extra)} wrongly")
    raise Wrong(f"for {what} your answer {' and '.join(parts)} (expected {sorted(want) or '[]'}): "
                f"{_hint(kind, value, missing, extra)}")


def _one_off(f, rng: np.random.Generator, kind: str, values: list[float]) -> None:
    for value in values:
        t, v = _healthy(rng)
        k = int(rng.integers(robot.NUM_JOINTS))
        arr = {"temperature": t, "voltage": v, "nan": t}[kind]
        arr[k] = value
        unit = {"temperature": "C", "voltage": "V", "nan": "C"}[kind]
        what = f"{robot.JOINT_NAMES[k]} reading {kind if kind != 'nan' else 'temperature'} {fmt(value)} {unit}"
        _expect(f, t, v, what, kind, value)


def _test_temperature(f, rng: np.random.Generator) -> None:
    """Temperatures on both sides of the pause and cut-off limits (whole degrees, as the register reads)."""
    p, c = sc.PAUSE_TEMPERATURE_C, sc.TEMPERATURE_CUTOFF_C
    _one_off(f, rng, "temperature", [p - 1, p, p + 3, c - 1, c, c + 1, c + 5])


def _test_voltage(f, rng: np.random.Generator) -> None:
    """Voltages at both ends (the register reads 0.1 V steps: 11.0 and 12.6 V are readings), just
    inside, just outside, far above (a LiPo on the bus) and 0 V (a silent servo)."""
    lo, hi = sc.VOLTAGE_RANGE_V
    _one_off(f, rng, "voltage", [lo, hi, lo + 0.05, hi - 0.05, lo - 0.2, 0.0, hi + 0.2, 16.8])


def _test_no_reading(f, rng: np.random.Generator) -> None:
    """A NaN temperature or voltage is 'no reading' (and only that, even next to a hot one)."""
    _one_off(f, rng, "nan", [float("nan")])
    t, v = _healthy(rng)
    k = int(rng.integers(robot.NUM_JOINTS))
    v[k] = float("nan")
    _expect(f, t, v, f"{robot.JOINT_NAMES[k]} reading voltage nan V", "nan", float("nan"))
    t, v = _healthy(rng)
    t[k], v[k] = sc.PAUSE_TEMPERATURE_C + 4, float("nan")
    _expect(f, t, v, f"{robot.JOINT_NAMES[k]} reading {t[k]:g} C and voltage nan V", "nan", float("nan"))


def _test_healthy_and_several(f, rng: np.random.Generator) -> None:
    """Healthy robots report nothing; several problems at once are all reported."""
    for _ in range(3):
        t, v = _healthy(rng)
        got = _pairs(f(t.copy(), v.copy()), "your problems for a healthy robot")
        if got:
            raise Wrong(f"a healthy robot (temperatures {fmt(t)} C, voltages {fmt(v)} V) got problems "
                        f"{sorted(got)}: expected []")
    t, v = _healthy(rng)
    hot, low, over = (int(k) for k in rng.choice(robot.NUM_JOINTS, 3, replace=False))
    t[hot], v[hot] = sc.PAUSE_TEMPERATURE_C + 2, sc.VOLTAGE_RANGE_V[1] + 0.3
    v[low] = sc.VOLTAGE_RANGE_V[0] - 0.5
    t[over] = sc.TEMPERATURE_CUTOFF_C + 2
    names = robot.JOINT_NAMES
    _expect(f, t, v, f"a hot {names[hot]} at too high a voltage, a low {names[low]} voltage and an overheated "
            f"{names[over]}", "several", float("nan"))


# ---------------------------------------------------------------------------------------
# Typical wrong answers (the course's tests prove each fails with its hint)
# ---------------------------------------------------------------------------------------
def _cal(s, z, t, refuse) -> robot.JointCalibration:
    d = t - z
    if refuse(d):
        raise ValueError(f"turned only {d:+.0f} units")
    return robot.JointCalibration(s, float(z), 1 if d > 0 else -1)


def _wrong_cal_no_abs(s, z, t):  # refuses every turn down: a mirrored servo cannot be calibrated
    return _cal(s, z, t, lambda d: d < MIN_TURN_UNITS)


def _wrong_cal_positive_only(s, z, t):  # accepts small turns down
    return _cal(s, z, t, lambda d: 0 <= d < MIN_TURN_UNITS)


def _wrong_cal_15_units(s, z, t):  # a threshold of its own
    return _cal(s, z, t, lambda d: abs(d) < 15)


def _wrong_cal_at_most(s, z, t):  # refuses a turn of exactly MIN_TURN_UNITS too
    return _cal(s, z, t, lambda d: abs(d) <= MIN_TURN_UNITS)


def _wrong_cal_rounded(s, z, t):
    c = joint_calibration(s, z, t)
    return robot.JointCalibration(c.servo_id, float(round(z)), c.direction)


def _wrong_cal_angle(s, z, t):  # the offset as an angle (rad)
    c = joint_calibration(s, z, t)
    return robot.JointCalibration(c.servo_id, (z - robot.SERVO_CENTRE) * robot.SERVO_RAD_PER_UNIT, c.direction)


def _servo_rules(temperature, voltage, *, pause=sc.PAUSE_TEMPERATURE_C, cutoff_ge=False, upper_voltage=True,
                 both_hot=False, nan_check=True, first_only=False, ends_excluded=False):
    """The servo check with one rule switched to a typical mistake."""
    lo, hi = sc.VOLTAGE_RANGE_V
    out = []
    for k, name in enumerate(robot.JOINT_NAMES):
        t, v = float(temperature[k]), float(voltage[k])
        if nan_check and not np.all(np.isfinite([t, v])):
            out.append((name, "no reading"))
            continue
        over = t >= sc.TEMPERATURE_CUTOFF_C if cutoff_ge else t > sc.TEMPERATURE_CUTOFF_C
        if over:
            out.append((name, "overheated"))
        if t >= pause and (both_hot or not over):
            out.append((name, "hot"))
        outside = (v <= lo or (upper_voltage and v >= hi)) if ends_excluded else (v < lo or (upper_voltage and v > hi))
        if outside and not (first_only and out and out[-1][0] == name):
            out.append((name, "voltage"))
    return out


register(
    Exercise(
        id="l09_joint_calibration",
        title="a joint's zero and direction from two readings",
        reference=joint_calibration,
        tests=[_test_calibration, _test_threshold_edge, _test_too_small],
        wrong_answers=[
            WrongAnswer(lambda s, z, t: robot.JointCalibration(s, float(z), 1), "the register grows"),
            WrongAnswer(lambda s, z, t: robot.JointCalibration(s, float(z), 1 if t > z else -1), "raise ValueError"),
            WrongAnswer(lambda s, z, t: (s, float(z), 1 if t > z else -1), "return a robot.JointCalibration"),
            WrongAnswer(lambda s, z, t: robot.JointCalibration(s, float(t), 1 if t > z else -1), "AT the zero pose"),
            WrongAnswer(_wrong_cal_no_abs, "goes DOWN"),
            WrongAnswer(_wrong_cal_positive_only, "either way"),
            WrongAnswer(_wrong_cal_15_units, "not a number of your own"),
            WrongAnswer(_wrong_cal_at_most, "at least MIN_TURN_UNITS"),
            WrongAnswer(_wrong_cal_rounded, "do not round it"),
            WrongAnswer(_wrong_cal_angle, "not an angle"),
        ],
    ),
    Exercise(
        id="l09_servo_problems",
        title="which servos are not fit for the next episode",
        reference=sc.servo_problems,
        points=2,
        tests=[_test_temperature, _test_voltage, _test_no_reading, _test_healthy_and_several],
        wrong_answers=[
            WrongAnswer(lambda t, v: _servo_rules(t, v, pause=60.0), "PAUSE_TEMPERATURE_C"),
            WrongAnswer(lambda t, v: _servo_rules(t, v, cutoff_ge=True), "means above TEMPERATURE_CUTOFF_C"),
            WrongAnswer(lambda t, v: _servo_rules(t, v, both_hot=True), "not also 'hot'"),
            WrongAnswer(lambda t, v: _servo_rules(t, v, upper_voltage=False), "too high"),
            WrongAnswer(lambda t, v: _servo_rules(t, v, ends_excluded=True), "ends included"),
            WrongAnswer(lambda t, v: _servo_rules(t, v, nan_check=False), "NaN compares False"),
            WrongAnswer(lambda t, v: _servo_rules(t, v, first_only=True), "several problems"),
            WrongAnswer(lambda t, v: [], "missed"),
        ],
    ),
)
