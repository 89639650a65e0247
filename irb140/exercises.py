"""Checkers for the lessons' exercises: one function per exercise, each giving specific feedback.

A checker takes what the student wrote (a function, or a value), compares it with the package's
own result on a few inputs, and returns a :class:`Feedback`: *not done yet* with a hint while
the stub is unfilled, *correct* with the largest difference it measured and the tolerance, or
*not yet right* naming the entry, joint or sample that is off, by how much, and, where it
recognises one, the typical mistake behind it (each checker knows a few, computed as
deliberately wrong answers and compared with the student's).

Example:
    >>> from irb140.exercises import check_critical_path_bound
    >>> check_critical_path_bound(None, [3.0, 1.0, 1.0, 1.0]).status
    'not done'
    >>> print(check_critical_path_bound(2.0, [3.0, 1.0, 1.0, 1.0]))
    [correct] critical-path bound: 2 (exact: 2, tolerance 1e-09)
"""

from __future__ import annotations

import contextlib
import copy as copy_module
import html
import numbers
import re
import signal
import sys
import threading
import warnings
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
from IPython.display import display

from .drives import drive_train
from .kinematics import (LinkConstants, forward_kinematics, geometric_jacobian, link_rotation, link_translation,
                         wrench_torques)
from .models import Robot, datasheet, robot_from_rows
from .parallel import paper_partition
from .performance import fit_growth
from .rnea import rnea
from .simulate import inverse_dynamics
from .tasks import TaskResult, assemble, task_list
from .trajectory import IRB140_LIMITS, Trajectory
from .verify import differing_entries

NOT_DONE, CORRECT, WRONG = "not done", "correct", "not yet right"


@dataclass(frozen=True)
class Feedback:
    """What a checker found: ``status`` (``"not done"``, ``"correct"``, ``"not yet right"``), the
    message for the student, and the largest difference measured with its tolerance."""

    exercise: str
    status: str
    message: str
    measured: float | None = None
    tolerance: float | None = None

    @property
    def passed(self) -> bool:
        return self.status == CORRECT

    def __str__(self) -> str:
        return f"[{self.status}] {self.exercise}: {self.message}"

    def _repr_pretty_(self, printer, cycle):  # what IPython shows when a cell ends with a check
        printer.text(str(self))

    def _repr_html_(self) -> str:
        """The same text for JupyterLab: the status as a coloured badge, numbers never broken
        across lines (nbval compares the plain text, which stays as it was)."""
        colour = {CORRECT: "#1a7f37", WRONG: "#b35900", NOT_DONE: "#57606a"}[self.status]
        words = html.escape(self.message)
        words = re.sub(r"(-?\d+(?:\.\d+)?(?:e[+-]?\d+)?(?:\s(?:N m|kg m\^2|mm|m|W|J|s|deg))?)",
                       r'<span style="white-space:nowrap">\1</span>', words)
        return (f'<div style="font-family:sans-serif;line-height:1.5"><span style="background:{colour};color:white;'
                f'padding:1px 6px;border-radius:3px;white-space:nowrap">{self.status}</span> '
                f"<b>{html.escape(self.exercise)}</b>: {words}</div>")

    __repr__ = __str__


# --- shared pieces ---------------------------------------------------------------------------------

TIME_LIMIT_S = 30.0
"""How long a student's function may run per call before the check gives up on it."""

_PACKAGE = Path(__file__).resolve().parent


class _NotDone(Exception):
    """The student's answer is still the stub."""


class _Wrong(Exception):
    """An answer of the wrong kind (shape, type), with the message to show."""


class _TimeUp(BaseException):
    """Raised inside the student's code when it runs past the time limit (BaseException, so that a
    bare ``except Exception`` in their code does not swallow it)."""


def own(*modules: str) -> frozenset:
    """The source files of these ``irb140`` modules: code the student's function may not call where
    writing that code is the exercise (the checkers' own module is always among them)."""
    return frozenset(str(_PACKAGE / f"{name}.py") for name in (*modules, "exercises"))


def own_function(module: str, *names: str) -> frozenset:
    """Single functions of an ``irb140`` module, for :func:`own` (the module's other functions stay
    allowed: a student may use ``geometric_jacobian`` but not ``wrench_torques``)."""
    return frozenset(f"{_PACKAGE / f'{module}.py'}:{name}" for name in names) | own()


GENERATED = "<irb140 generated"  # the file name of the package's generated numeric functions
# what each kind of exercise may not hand to the package
WRITE_KINEMATICS = own("kinematics", "lagrange", "viz", "plots")
WRITE_RNEA = own("rnea", "lagrange", "regressor", "identification", "simulate", "model", "codegen", "verify", "cache",
                 "derive", "tasks") | {GENERATED}
USE_RNEA = own("lagrange", "regressor", "identification", "simulate", "model", "codegen", "verify", "cache", "derive",
               "tasks") | {GENERATED}


def _student_copy(value):
    """What the student's function receives: a copy, arrays read-only, so that nothing it does
    reaches the checker's reference data."""
    if isinstance(value, np.ndarray):
        copy = value.copy()
        copy.setflags(write=False)
        return copy
    if isinstance(value, (list, tuple, dict, set)):
        return copy_module.deepcopy(value)
    return value  # numbers, strings, frozen values (robots, drive trains), functions


@contextlib.contextmanager
def _time_limit(seconds: float):
    """Interrupt the student's code after ``seconds`` (SIGALRM: the main thread only, as in a
    notebook kernel; elsewhere no limit is set)."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "setitimer"):
        yield
        return

    def expire(signum, frame):
        raise _TimeUp

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _watched_call(function: Callable, args: list, forbidden: frozenset) -> tuple:
    """``function(*args)`` and the first code in ``forbidden`` files (or functions, or the package's
    generated code) that ran inside it, if any (a profile hook, for this call only)."""
    seen: list[str] = []

    def profile(frame, event, arg):
        if event == "call" and not seen:
            name = frame.f_code.co_filename
            if (name in forbidden or f"{name}:{frame.f_code.co_name}" in forbidden
                    or (GENERATED in forbidden and name.startswith(GENERATED))):
                seen.append(f"{Path(name).stem}.{frame.f_code.co_name}" if name.endswith(".py") else name)

    previous, previous_threads = sys.getprofile(), threading.getprofile()
    if forbidden:  # this thread, and threads the student's function starts
        sys.setprofile(profile)
        threading.setprofile(profile)
    try:
        return function(*args), seen
    finally:
        sys.setprofile(previous)
        threading.setprofile(previous_threads)


def _call(function: Callable | None, *args, forbidden: frozenset = frozenset()):
    """Call the student's function on copies of ``args``, within :data:`TIME_LIMIT_S`; an unfilled
    stub (None, or returning None/Ellipsis, or raising NotImplementedError) is "not done". Where
    ``forbidden`` names package code, a function that lets that code do the work is refused."""
    if function is None or function is Ellipsis:
        raise _NotDone
    if not callable(function):
        raise _Wrong(f"expected a function, got {type(function).__name__}")
    copies = [_student_copy(a) for a in args]
    try:
        with _time_limit(TIME_LIMIT_S):
            value, seen = _watched_call(function, copies, forbidden)
    except NotImplementedError:
        raise _NotDone from None
    except _TimeUp:
        raise _Wrong(f"your function did not return within {TIME_LIMIT_S:.0f} s (an endless loop?); the check "
                     "stopped it") from None
    if seen:
        raise _Wrong(f"your function let the package's own {seen[0]} do the work; this exercise is to write "
                     "that part yourself (use NumPy and what the lesson built, not the package's answer)")
    if value is None or value is Ellipsis:
        raise _NotDone
    return value


def _run(exercise: str, hint: str, body: Callable[[], Feedback]) -> Feedback:
    try:
        return body()
    except _NotDone:
        return Feedback(exercise, NOT_DONE, f"not done yet. {hint}")
    except _Wrong as wrong:
        return Feedback(exercise, WRONG, str(wrong))
    except Exception as error:  # the student's code raised: say what, without a traceback wall
        return Feedback(exercise, WRONG, f"your code raised {type(error).__name__}: {error}")


def _real(value, what: str) -> np.ndarray:
    """``value`` as float64 numbers: text, booleans and complex numbers are refused (they are not
    the real numbers asked for, even where NumPy would convert them)."""
    try:
        raw = np.asarray(value)
    except ValueError:  # ragged nesting
        raise _Wrong(f"{what} should be numbers in a regular array, got {type(value).__name__}") from None
    kind = raw.dtype.kind
    if kind == "O":
        items = raw.ravel().tolist()
        odd = next((x for x in items if isinstance(x, (bool, np.bool_)) or not isinstance(x, numbers.Real)), None)
        if odd is not None:
            raise _Wrong(f"{what} should be real numbers, got {type(odd).__name__} {odd!r}")
    elif kind == "b":
        raise _Wrong(f"{what} should be numbers, got booleans ({raw.ravel()[:3].tolist()})")
    elif kind in "USa":
        raise _Wrong(f"{what} should be numbers, got text ({raw.ravel()[:3].tolist()}): compute the value, "
                     "do not type it in quotes")
    elif kind == "c":
        raise _Wrong(f"{what} should be real numbers, got complex ones ({raw.ravel()[:3].tolist()})")
    elif kind not in "iuf":
        raise _Wrong(f"{what} should be numbers, got {raw.dtype}")
    return raw.astype(float)


def _array(value, shape: tuple, what: str) -> np.ndarray:
    array = _real(value, what)
    if array.shape != shape:
        raise _Wrong(f"{what} should have shape {shape}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise _Wrong(f"{what} contains NaN or infinity")
    return array


def _digits(answer: float, expected: float) -> tuple[str, str]:
    """Both numbers with as many significant digits as it takes to tell them apart (6 at least):
    a float32 answer off in the 8th digit must not read as the expected value."""
    for digits in range(6, 18):
        shown = f"{answer:.{digits}g}", f"{expected:.{digits}g}"
        if shown[0] != shown[1]:
            return shown
    return shown


def _matches(answer: np.ndarray, expected: np.ndarray, tolerance: float) -> bool:
    return answer.shape == expected.shape and float(np.max(np.abs(answer - expected), initial=0.0)) <= tolerance


def _diagnose(answer: np.ndarray, mistakes: dict[str, np.ndarray], tolerance: float) -> str:
    """The typical mistake that reproduces ``answer``, as a sentence (empty if none does)."""
    for mistake, wrong in mistakes.items():
        if _matches(answer, np.asarray(wrong, dtype=float), tolerance):
            return f" This is exactly what {mistake} gives."
    return ""


def _compare(exercise: str, answer: np.ndarray, expected: np.ndarray, tolerance: float, where: Callable[[tuple], str],
             unit: str, mistakes: dict[str, np.ndarray] | None = None, what_right: str = "") -> Feedback:
    """Correct, or the worst entry named by ``where(index)``, its error and the mistake if recognised."""
    error = np.abs(answer - expected)
    worst = float(np.max(error, initial=0.0))
    if worst <= tolerance:
        return Feedback(exercise, CORRECT, f"{what_right}largest difference {worst:.1e}{unit} "
                                           f"(tolerance {tolerance:.0e}{unit})", worst, tolerance)
    index = np.unravel_index(int(np.argmax(error)), error.shape)
    shown, wanted = _digits(float(answer[index]), float(expected[index]))
    message = (f"{where(index)} is {shown}{unit}, expected {wanted}{unit} "
               f"(off by {worst:.3g}{unit}; {int(np.sum(error > tolerance))} of {error.size} values off)."
               + _diagnose(answer, mistakes or {}, max(tolerance, 1e-9)))
    return Feedback(exercise, WRONG, message, worst, tolerance)


def _dh(a, d, alpha, theta, convention="classic") -> np.ndarray:
    link = LinkConstants(a, d, np.cos(alpha), np.sin(alpha), 1.0, 0.0, False, 0.0, [0.0] * 3, [[0.0] * 3] * 3)
    R = link_rotation(link, np.cos(theta), np.sin(theta), convention)
    p = link_translation(link, np.cos(theta), np.sin(theta), convention)
    return np.array([[*R[0], p[0]], [*R[1], p[1]], [*R[2], p[2]], [0.0, 0.0, 0.0, 1.0]], dtype=float)


def _transposed_rotation(T: np.ndarray) -> np.ndarray:
    out = T.copy()
    out[:3, :3] = T[:3, :3].T
    return out


def grade(check: Callable, *arguments, points: float = 1.0, **options) -> float:
    """The points an answer earns, for an autograded cell of the graded course (nbgrader,
    ``tools/course.py``): runs ``check(*arguments, **options)``, shows its feedback, and returns
    ``points`` when the answer is correct, else 0.0. That value ends the cell, and nbgrader reads it
    as the cell's (partial) credit. Warnings raised by the student's code are kept out of the
    cell's stderr, which nbgrader would count as a failed test.

    Example:
        >>> grade(check_critical_path_bound, 2.0, [3.0, 1.0, 1.0, 1.0], points=2)  # doctest: +ELLIPSIS
        [correct] critical-path bound: ...
        2.0
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        feedback = check(*arguments, **options)
    display(feedback)
    return float(points) if feedback.passed else 0.0


# --- lesson 01: DH transforms and forward kinematics ---------------------------------------------

DH_SAMPLES = [(0.07, 0.352, -np.pi / 2, 0.4), (0.36, 0.0, 0.0, -1.1), (0.0, 0.38, np.pi / 2, 2.0),
              (0.2, -0.1, 0.7, 0.3)]


def check_dh_transform(dh_transform: Callable | None) -> Feedback:
    """Lesson 01: ``dh_transform(a, d, alpha, theta)`` -> the 4x4 classic-DH transform
    Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha) (the convention of Table I), as numbers."""
    exercise = "classic DH transform"

    def body():
        for a, d, alpha, theta in DH_SAMPLES:
            expected = _dh(a, d, alpha, theta)
            answer = _array(_call(dh_transform, a, d, alpha, theta, forbidden=WRITE_KINEMATICS), (4, 4),
                            f"dh_transform{(a, d, alpha, theta)}")
            mistakes = {
                "the modified-DH transform Rot_x(alpha) Trans_x(a) Rot_z(theta) Trans_z(d)":
                    _dh(a, d, alpha, theta, "modified"),
                "treating the angles as degrees (np.radians applied to radians)":
                    _dh(a, d, np.radians(alpha), np.radians(theta)),
                "a transposed rotation block (R^T instead of R)": _transposed_rotation(expected),
                "swapping a and d": _dh(d, a, alpha, theta),
            }
            row = f"row (a, d, alpha, theta) = ({a}, {d}, {alpha:.3f}, {theta})"
            result = _compare(exercise, answer, expected, 1e-9, lambda i: f"entry T[{i[0]}, {i[1]}] for {row}", "",
                              mistakes)
            if not result.passed:
                return result
        return replace(result, message=f"all {len(DH_SAMPLES)} rows agree; " + result.message)
    return _run(exercise, "Build the four elementary transforms Rot_z(theta), Trans_z(d), Trans_x(a), "
                          "Rot_x(alpha) as 4x4 arrays and multiply them in that order.", body)


THREE_LINK_ROWS = [(0.07, 0.352, -np.pi / 2, 0.0), (0.36, 0.0, 0.0, -np.pi / 2), (0.0, 0.0, -np.pi / 2, 0.0)]
"""The first three rows (a, d, alpha, theta_offset) of the datasheet IRB 140: base, upper arm, elbow."""

FK_SAMPLES = [(0.0, 0.0, 0.0), (0.5, -0.3, 0.8), (-1.2, 0.9, -0.4), (2.0, 0.2, 1.5)]


def _three_link_robot(rows=THREE_LINK_ROWS) -> Robot:
    return robot_from_rows("three-link arm", [list(r) for r in rows], [1] * 3, [[0, 0, 0]] * 3, [[0.1, 0.1, 0.1]] * 3)


def _chain(rows, q, convention="classic", order="forward", offsets=True) -> np.ndarray:
    transforms = [_dh(a, d, alpha, angle + (offset if offsets else 0.0), convention)
                  for (a, d, alpha, offset), angle in zip(rows, q)]
    if order == "reversed":
        transforms = transforms[::-1]
    T = np.eye(4)
    for step in transforms:
        T = T @ step
    return T


def check_forward_kinematics(forward_kinematics_function: Callable | None, rows=THREE_LINK_ROWS) -> Feedback:
    """Lesson 01: ``forward_kinematics_function(rows, q)`` -> the 4x4 pose of the last frame,
    T_03 = T_01 T_12 T_23, for DH ``rows`` (a, d, alpha, theta_offset) and joint angles ``q``
    (theta_i = q_i + theta_offset_i). Compared with :func:`irb140.kinematics.forward_kinematics`."""
    exercise = "forward kinematics of a 3-link arm"
    robot = _three_link_robot(rows)

    def body():
        for q in FK_SAMPLES:
            expected = forward_kinematics(robot, np.array(q))[-1]
            answer = _array(_call(forward_kinematics_function, rows, list(q), forbidden=WRITE_KINEMATICS), (4, 4),
                            f"the pose at q = {q}")
            mistakes = {
                "the modified-DH recursion applied to classic rows": _chain(rows, q, "modified"),
                "multiplying the link transforms in reverse order (T_23 T_12 T_01)": _chain(rows, q, order="reversed"),
                "forgetting the joint offsets theta_offset": _chain(rows, q, offsets=False),
                "treating q as degrees": _chain(rows, np.radians(q)),
            }
            name = {(r, 3): f"position {'xyz'[r]} of frame 3" for r in range(3)}
            result = _compare(exercise, answer, expected, 1e-9,
                              lambda i: f"{name.get(tuple(i), f'entry T_03[{i[0]}, {i[1]}]')} at q = {q}", "",
                              mistakes)
            if not result.passed:
                return result
        return replace(result, message=f"all {len(FK_SAMPLES)} poses agree; " + result.message)
    return _run(exercise, "Multiply your dh_transform of each row from the base out; each row adds its own offset to its joint angle.",
                body)


# --- lesson 02: the RNEA -----------------------------------------------------------------------------

def _states(n: int, count: int = 3, seed: int = 2):
    rng = np.random.default_rng(seed)
    return [tuple(rng.uniform(-1.5, 1.5, n) for _ in range(3)) for _ in range(count)]


def _without_parallel_axis(robot: Robot) -> Callable:
    """RNEA of a robot whose link inertias were taken about the frame origin instead of the centre of
    mass (the m (r.r I - r r^T) term dropped): what a missing parallel-axis term amounts to."""
    shifted = origin_inertia_robot(robot)
    return lambda q, qd, qdd: rnea(shifted, q, qd, qdd)


def origin_inertia_robot(robot: Robot) -> Robot:
    """``robot`` with each link's inertia about the centre of mass replaced by the inertia minus
    the parallel-axis term: the robot a missing parallel-axis term computes (a deliberately wrong one)."""
    links, _ = robot.numeric()
    rows = [[lk.a, lk.d, lk.alpha, lk.theta_offset] for lk in links]
    inertias = [lk.inertia - lk.mass * (np.dot(lk.com, lk.com) * np.eye(3) - np.outer(lk.com, lk.com))
                for lk in links]
    with warnings.catch_warnings():  # a deliberately wrong robot: its inertias may be unphysical
        warnings.simplefilter("ignore")
        return robot_from_rows("no parallel axis", rows, [lk.mass for lk in links], [list(lk.com) for lk in links],
                               [x.tolist() for x in inertias], list(robot.numeric()[1]), physical=False)


def _modified_reading(robot: Robot) -> Robot:
    links, gravity = robot.numeric()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return robot_from_rows("classic rows read as modified", [[lk.a, lk.d, lk.alpha, lk.theta_offset] for lk in links],
                               [lk.mass for lk in links], [list(lk.com) for lk in links],
                               [lk.inertia.tolist() for lk in links], list(gravity), convention="modified",
                               physical=False)


def check_rnea(rnea_function: Callable | None, robot: Robot | None = None) -> Feedback:
    """Lesson 02: ``rnea_function(robot, q, qd, qdd)`` -> the joint torques (n,) of the classic-DH
    RNEA (outward: velocities and accelerations; inward: forces and moments), for one state.

    Checked part by part at random states: gravity alone (qd = qdd = 0), then accelerations,
    then velocities, so that the feedback says which recursion term is off."""
    exercise = "classic-DH RNEA"
    robot = robot or _three_link_robot_with_masses()
    n = robot.dof
    zero = np.zeros(n)
    no_parallel_axis = _without_parallel_axis(robot)
    modified = _modified_reading(robot)
    flipped_gravity = -robot.numeric()[1]

    def body():
        result = None
        for q, qd, qdd in _states(n):
            for part, state in (("gravity part (qd = qdd = 0)", (q, zero, zero)),
                                ("acceleration part (qd = 0)", (q, zero, qdd)),
                                ("velocity part (Coriolis and centrifugal terms)", (q, qd, zero)),
                                ("full torque", (q, qd, qdd))):
                expected = rnea(robot, *state)
                answer = _array(_call(rnea_function, robot, *state, forbidden=WRITE_RNEA), (n,), "the torques")
                mistakes = {"using the inertia about the centre of mass as if it were about the frame origin "
                            "(the parallel-axis term m(r.r I - r r^T) left out)":
                            no_parallel_axis(*state),
                            "the modified-DH recursion applied to classic rows": rnea(modified, *state),
                            "a gravity vector of the wrong sign (use vd_0 = -g)":
                            rnea(robot, *state, gravity=flipped_gravity)}
                result = _compare(exercise, answer, expected, 1e-8,
                                  lambda i: f"joint {i[0] + 1}, {part}, at q = {np.round(q, 2).tolist()}", " N m",
                                  mistakes)
                if not result.passed:
                    return result
        return replace(result, message="gravity, acceleration, velocity and full torques agree at 3 states; "
                                       + result.message)
    return _run(exercise, "Two loops: outward for the angular velocity and the accelerations of each frame, "
                          "inward for the forces and moments; each torque is a moment about a joint axis.", body)


def _three_link_robot_with_masses() -> Robot:
    arm = datasheet()
    return replace(arm, name="IRB 140, first three links", links=arm.links[:3])


def check_pendulum_torque(pendulum_torque: Callable | None, mass: float = 2.0, length: float = 0.5) -> Feedback:
    """Lesson 02: ``pendulum_torque(m, l, q, qdd, g)`` -> the torque of a point mass m at distance
    l on a horizontal-axis joint (q = 0 horizontal), by hand: m l^2 qdd + m g l cos q.
    Compared with the RNEA on a one-link robot (the closed form the recursion must reproduce)."""
    exercise = "single pendulum by hand"
    g = 9.81
    robot = robot_from_rows("pendulum", [[length, 0, 0, 0]], [mass], [[0, 0, 0]], [[0, 0, 0]],
                            gravity=[0, -g, 0], physical=False)
    angles = np.array([0.0, 0.6, -1.0, 2.5])
    accelerations = np.array([0.0, 1.5, -2.0, 0.7])

    def body():
        expected = rnea(robot, angles[None, :], np.zeros((1, 4)), accelerations[None, :])[0]
        answer = _array([_call(pendulum_torque, mass, length, q, a, g, forbidden=WRITE_RNEA)
                         for q, a in zip(angles, accelerations)], (4,), "the torques")
        mistakes = {"sin q where cos q belongs (q measured from the vertical)":
                    mass * length**2 * accelerations + mass * g * length * np.sin(angles),
                    "leaving out the m l^2 qdd term (the inertia about the joint)": mass * g * length * np.cos(angles),
                    "m l qdd instead of m l^2 qdd": mass * length * accelerations + mass * g * length * np.cos(angles)}
        return _compare(exercise, answer, expected, 1e-9,
                        lambda i: f"the torque at q = {angles[i[0]]}, qdd = {accelerations[i[0]]}", " N m", mistakes,
                        "equals the RNEA; ")
    return _run(exercise, "Newton's second law about the joint: inertia m l^2 times qdd, plus the weight's moment.",
                body)


# --- lesson 03: Algorithm 1 --------------------------------------------------------------------------

def check_mass_matrix(mass_matrix: Callable | None, robot: Robot | None = None) -> Feedback:
    """Lesson 03: ``mass_matrix(robot, q, qd)`` -> M(q) (n x n) from n RNEA calls, column j with
    qdd = e_j, qd = 0 and gravity 0 (Algorithm 1, lines 3-9, with the slips fixed). The state's
    ``qd`` is passed on purpose: the paper's loop leaves it in, and M must not depend on it."""
    exercise = "M(q) by Algorithm 1"
    robot = robot or datasheet()
    n = robot.dof
    zero, no_gravity = np.zeros(n), np.zeros(3)

    def body():
        result = answer = None
        for q, qd, _ in _states(n, 2, seed=3):
            expected = np.column_stack([rnea(robot, q, zero, np.eye(n)[j], no_gravity) for j in range(n)])
            answer = _array(_call(mass_matrix, robot, q, qd, forbidden=USE_RNEA), (n, n), "M(q)")
            mistakes = {
                "leaving qd in the M loop (the paper's slip: each column then holds C(q, qd) qd too)":
                    np.column_stack([rnea(robot, q, qd, np.eye(n)[j], no_gravity) for j in range(n)]),
                "leaving gravity on in the M loop (each column then holds G too)":
                    np.column_stack([rnea(robot, q, zero, np.eye(n)[j]) for j in range(n)]),
                "e_i for e_j (every column from the same unit acceleration)":
                    np.tile(rnea(robot, q, zero, np.eye(n)[0], no_gravity)[:, None], (1, n)),
            }
            result = _compare(exercise, answer, expected, 1e-9,
                              lambda i: f"M[{i[0] + 1},{i[1] + 1}] at q = {np.round(q, 2).tolist()}", " kg m^2",
                              mistakes)
            if not result.passed:
                return result
        asymmetry = float(np.max(np.abs(answer - answer.T)))
        return replace(result, message=result.message + f"; symmetric to {asymmetry:.1e}")
    return _run(exercise, "Column j of M is the torque for a unit acceleration of joint j alone: no velocity, no gravity.",
                body)


def check_gravity_and_coriolis(gravity_and_coriolis: Callable | None, robot: Robot | None = None) -> Feedback:
    """Lesson 03: ``gravity_and_coriolis(robot, q, qd)`` -> (G(q), C(q, qd) qd), two vectors (n,):
    G with qd = qdd = 0 and the robot's gravity; C qd with qdd = 0 and gravity 0 (Algorithm 1,
    lines 11-18, with the paper's third slip fixed: its gravity loop keeps qd symbolic)."""
    exercise = "G and C qd by Algorithm 1"
    robot = robot or datasheet()
    n = robot.dof
    zero = np.zeros(n)

    def body():
        result = None
        for q, qd, _ in _states(n, 2, seed=4):
            expected_G, expected_C = rnea(robot, q, zero, zero), rnea(robot, q, qd, zero, np.zeros(3))
            answer = _call(gravity_and_coriolis, robot, q, qd, forbidden=USE_RNEA)
            if not isinstance(answer, (tuple, list)) or len(answer) != 2:
                raise _Wrong("return two vectors: (G, Cqd)")
            G, Cqd = _array(answer[0], (n,), "G"), _array(answer[1], (n,), "Cqd")
            where = np.round(q, 2).tolist()
            result = _compare(exercise, G, expected_G, 1e-9, lambda i: f"G[{i[0] + 1}] at q = {where}", " N m",
                              {"keeping qd in the gravity call (the paper's slip: G absorbs C qd)":
                               rnea(robot, q, qd, zero)})
            if not result.passed:
                return result
            result = _compare(exercise, Cqd, expected_C, 1e-9, lambda i: f"Cqd[{i[0] + 1}] at q = {where}", " N m",
                              {"subtracting G from a call that already had qd (Cqd then comes out zero)": zero,
                               "leaving gravity on in the Cqd call (it then holds G too)": rnea(robot, q, qd, zero)})
            if not result.passed:
                return result
        return replace(result, message="G and C qd agree at 2 states; " + result.message)
    return _run(exercise, "G is the torque with no motion at all; C qd the torque with the velocities, but "
                          "no acceleration and no gravity.", body)


# --- lesson 04: the task list on engines -------------------------------------------------------------

def check_parfor_results(results: Sequence | None, robot: Robot, reference) -> Feedback:
    """Lesson 04: ``results`` is what mapping :func:`irb140.tasks.run_task` over
    ``task_list(robot.dof)`` on the engines returned; they must assemble into ``reference`` (the
    sequentially derived model of the same level)."""
    exercise = "Algorithm 1's tasks on engines"
    n = robot.dof

    def body():
        if results is None or results is Ellipsis:
            raise _NotDone
        items = list(results)
        if not items:
            raise _NotDone
        strangers = [type(r).__name__ for r in items if not isinstance(r, TaskResult)]
        if strangers:
            raise _Wrong(f"expected TaskResult values (what run_task returns), got {strangers[0]}")
        expected_tasks = set(task_list(n, "columns")) | set(task_list(n, "entries"))
        foreign = [r.task.label for r in items if r.task not in expected_tasks]
        if foreign:
            raise _Wrong(f"task {foreign[0]} is not one of this robot's tasks")
        labels = [r.task.label for r in items]
        twice = sorted({label for label in labels if labels.count(label) > 1})
        try:
            model = assemble(robot, items, items[0].simplify, "parfor")
        except ValueError as error:
            raise _Wrong(f"{error} (did you map over every task of task_list(robot.dof)?)") from None
        differences = differing_entries(model, reference)
        if differences:
            return Feedback(exercise, WRONG, f"{len(differences)} entries differ from the sequential model, first "
                                             f"{differences[0]} (same level? same robot?)", float(len(differences)), 0.0)
        note = f"; {len(twice)} task(s) computed twice" if twice else ""
        return Feedback(exercise, CORRECT, f"{len(items)} results assemble into the sequential model exactly "
                                           f"(0 of {n * (n + 1) // 2 + 2 * n} entries differ){note}", 0.0, 0.0)
    return _run(exercise, "Make a load-balanced view of client and map run_task over the tasks; each call "
                          "needs the robot, the task and the level.", body)


def check_speedup(speedup: float | None, efficiency: float | None, sequential_s: float, parallel_s: float,
                  engines: int, printed_s: float = 0.1) -> Feedback:
    """Lesson 04: speedup S = T_sequential / T_parallel and efficiency E = S / P from measured times.
    The lesson prints the times to ``printed_s`` seconds, so a speedup computed from the printed
    numbers is right: the tolerance is what that rounding can move S by."""
    exercise = "speedup and efficiency"
    rounding = (sequential_s / parallel_s) * (printed_s / 2 / sequential_s + printed_s / 2 / parallel_s)

    def body():
        if any(value is None or value is Ellipsis for value in (speedup, efficiency)):
            raise _NotDone
        expected_s = sequential_s / parallel_s
        expected_e = expected_s / engines
        answer = _array([speedup, efficiency], (2,), "(speedup, efficiency)")
        mistakes = {"T_parallel / T_sequential (the ratio upside down)": [parallel_s / sequential_s,
                                                                          parallel_s / sequential_s / engines],
                    "multiplying by the engine count instead of dividing": [expected_s, expected_s * engines]}
        return _compare(exercise, answer, np.array([expected_s, expected_e]), rounding + 1e-9,
                        lambda i: ("the speedup", "the efficiency")[i[0]], "", mistakes,
                        f"S = {expected_s:.2f}, E = {expected_e:.2f}; ")
    return _run(exercise, "The speedup says how many times faster than sequential; the efficiency is the "
                          "speedup per engine.", body)


# --- lesson 05: Algorithm 2's split ------------------------------------------------------------------

def _indices(answer, where: str) -> list[list[int]]:
    """A list with one list of whole-number column indices per worker; floats (which int() would
    truncate), text and booleans are refused."""
    if isinstance(answer, (str, bytes)) or not isinstance(answer, (list, tuple)):
        raise _Wrong(f"{where} should be a list with one list of column indices per worker, got {answer!r}")
    parts = []
    for part in answer:
        if isinstance(part, (str, bytes)) or not isinstance(part, (list, tuple, range, np.ndarray)):
            raise _Wrong(f"{where} should hold one list of column indices per worker, got {part!r}")
        for x in list(part):
            if isinstance(x, (bool, np.bool_)) or not isinstance(x, numbers.Integral):
                raise _Wrong(f"{where}: {x!r} is not a column index; indices are whole numbers (int), "
                             f"not {type(x).__name__}")
        parts.append([int(x) for x in part])
    return parts


def _partition_problem(answer: list[list[int]], count: int, processes: int, where: str) -> str | None:
    """What is wrong with ``answer`` as the corrected J_p of ``count`` columns over ``processes``
    (numProcs) ranks, or None when it is exactly that split. Both partition checkers use it, so
    they agree on what is right; the messages describe the answer, never the expected one's shape."""
    workers = processes - 1
    if len(answer) != workers:
        return f"{where} has {len(answer)} parts; there are {workers} workers (rank 0 is the master)"
    flat = sorted(x for part in answer for x in part)
    if flat and min(flat) >= 1 and max(flat) == count:
        return f"{where} = {answer} counts columns from 1; Python indexes from 0"
    missing = sorted(set(range(count)) - set(flat))
    if missing:
        paper = [list(range((p - 1) * count // processes, p * count // processes)) for p in range(1, processes)]
        hint = " That is the paper's J_p, which divides by numProcs." if answer == paper else ""
        return f"{where} = {answer} assigns columns {missing} to nobody.{hint}"
    repeated = sorted({x for x in flat if flat.count(x) > 1})
    if repeated or max(flat, default=-1) >= count:
        return f"{where} = {answer} gives columns {repeated or [max(flat)]} to more than one worker or to no column"
    if [x for part in answer for x in part] != list(range(count)):
        return (f"{where} = {answer}: worker 1 takes the first block, worker 2 the next and so on, each block "
                "contiguous and in order")
    if answer != paper_partition(count, processes):
        return (f"{where} = {answer} shares every column out in order, but it is not the corrected J_p: worker p "
                f"gets the columns from (p - 1) * {count} // W up to p * {count} // W - 1, with W = numProcs - 1 "
                "workers")
    return None


def check_partition(partition: Callable | None) -> Feedback:
    """Lesson 05: ``partition(count, processes)`` -> one list of 0-based column indices per worker
    p = 1 .. processes - 1: the corrected J_p, worker p taking the columns (p - 1) count // W ..
    p count // W - 1 (W = processes - 1 workers: divide by the workers, not numProcs)."""
    exercise = "corrected J_p partition"
    cases = [(6, 2), (6, 3), (6, 4), (6, 5), (8, 3), (6, 7)]

    def body():
        for count, processes in cases:
            expected = paper_partition(count, processes)
            where = f"partition({count}, {processes})"
            answer = _indices(_call(partition, count, processes, forbidden=own("parallel")), where)
            problem = _partition_problem(answer, count, processes, where)
            if problem:
                raise _Wrong(problem)
            assert answer == expected
        return Feedback(exercise, CORRECT, f"the corrected J_p in all {len(cases)} cases, every column exactly "
                                           "once, in order", 0.0, 0.0)
    return _run(exercise, "Divide the columns among the workers, not among all processes: rank 0 is the "
                          "master.", body)


def check_partition_by_hand(five: Sequence | None, seven: Sequence | None) -> Feedback:
    """Lesson 05: the corrected J_p of the 6 columns (0-based) written out by hand for numProcs = 5
    (four workers) and numProcs = 7 (six workers: one column each); the same split, and the same
    messages, as :func:`check_partition`."""
    exercise = "J_p by hand"

    def body():
        if five is None or seven is None or five is Ellipsis or seven is Ellipsis:
            raise _NotDone
        for processes, answer in ((5, five), (7, seven)):
            where = f"numProcs = {processes}: your split"
            problem = _partition_problem(_indices(answer, where), 6, processes, where)
            if problem:
                return Feedback(exercise, WRONG, problem)
        return Feedback(exercise, CORRECT, f"numProcs = 5: {paper_partition(6, 5)}, numProcs = 7: "
                                           f"{paper_partition(6, 7)}: every worker gets a column", 0.0, 0.0)
    return _run(exercise, "Workers are ranks 1 .. numProcs - 1; share the 6 columns among them in "
                          "contiguous blocks by the corrected J_p.", body)


# --- lesson 06: power and energy ---------------------------------------------------------------------

def _sample_motion(samples: int = 201):
    t = np.linspace(0.0, 2.0, samples)
    rng = np.random.default_rng(6)
    tau = np.array([a * np.sin(w * t + p) for a, w, p in rng.uniform(0.5, 3.0, (3, 3))]) * 20
    qd = np.array([a * np.cos(w * t + p) for a, w, p in rng.uniform(0.5, 3.0, (3, 3))])
    return t, tau, qd


def check_power(joint_power: Callable | None) -> Feedback:
    """Lesson 06: ``joint_power(tau, qd)`` -> (P per joint (n, N), total P (N,)), P_i = tau_i qd_i, W."""
    exercise = "joint and total power"
    t, tau, qd = _sample_motion()

    def body():
        answer = _call(joint_power, tau, qd, forbidden=own("simulate"))
        if not isinstance(answer, (tuple, list)) or len(answer) != 2:
            raise _Wrong("return two arrays: (power per joint, total power)")
        per_joint = _array(answer[0], tau.shape, "the power per joint")
        total = _array(answer[1], t.shape, "the total power")
        result = _compare(exercise, per_joint, tau * qd, 1e-9, lambda i: f"P of joint {i[0] + 1} at t = {t[i[1]]:.2f} s",
                          " W", {"|tau| |qd| (power has a sign: negative when the load drives the joint)":
                                 np.abs(tau * qd)})
        if not result.passed:
            return result
        return _compare(exercise, total, (tau * qd).sum(axis=0), 1e-9, lambda i: f"the total power at t = {t[i[0]]:.2f} s",
                        " W", {"summing |P_i| (the total may be negative: energy flowing back)":
                               np.abs(tau * qd).sum(axis=0)}, "per joint and total agree; ")
    return _run(exercise, "A joint's power is its torque times its rate; the total adds the joints (which "
                          "axis of the arrays is that?).", body)


def check_energy(energies: Callable | None) -> Feedback:
    """Lesson 06: ``energies(t, power)`` -> (net energy (N,), drawn energy (N,)), both cumulative
    from 0 J by the trapezoidal rule: net = integral of the total power; drawn = integral of the sum
    of each joint's positive power (a drive cannot recover energy)."""
    exercise = "net and drawn energy"
    t, tau, qd = _sample_motion()
    power = tau * qd
    zeros = np.zeros((tau.shape[0], t.size))
    reference = inverse_dynamics(_Power(tau), Trajectory(t, zeros, qd, zeros))

    def body():
        answer = _call(energies, t, power, forbidden=own("simulate"))
        if not isinstance(answer, (tuple, list)) or len(answer) != 2:
            raise _Wrong("return two arrays: (net energy, drawn energy)")
        net, drawn = _array(answer[0], t.shape, "the net energy"), _array(answer[1], t.shape, "the drawn energy")
        dt = t[1] - t[0]
        result = _compare(exercise, net, reference.net_energy, 1e-6, lambda i: f"the net energy at t = {t[i[0]]:.2f} s",
                          " J", {"a plain cumulative sum of P without dt": np.cumsum(power.sum(axis=0)),
                                 "the drawn energy in place of the net": reference.drawn_energy})
        if not result.passed:
            return result
        clipped_total = np.concatenate([[0.0], np.cumsum((np.clip(power.sum(axis=0), 0, None)[1:]
                                                          + np.clip(power.sum(axis=0), 0, None)[:-1]) / 2 * dt)])
        return _compare(exercise, drawn, reference.drawn_energy, 1e-6,
                        lambda i: f"the drawn energy at t = {t[i[0]]:.2f} s", " J",
                        {"clipping the total power instead of each joint's (one joint's braking would then pay "
                         "for another's driving)": clipped_total,
                         "the net energy in place of the drawn": reference.net_energy},
                        f"final net {reference.net_energy[-1]:.2f} J, drawn {reference.drawn_energy[-1]:.2f} J; ")
    return _run(exercise, "Integrate over time with the trapezoidal rule (scipy.integrate.cumulative_trapezoid, initial=0); for the "
                          "drawn energy keep only each joint's positive power.", body)


@dataclass(frozen=True)
class _Power:
    """Numeric dynamics whose torque is a given array (to reuse inverse_dynamics' integration)."""

    torque: np.ndarray

    @property
    def dof(self) -> int:
        return self.torque.shape[0]

    def tau(self, q, qd, qdd):
        return self.torque


# --- lesson 07: posing the arm --------------------------------------------------------------------

TOOL_TARGET = (0.45, 0.25, 0.60)
"""A flange position (m, base frame) within the datasheet IRB 140's reach."""


def check_pose_at_target(q: Sequence[float] | None, target=TOOL_TARGET, robot: Robot | None = None,
                         tolerance_m: float = 1e-3) -> Feedback:
    """Lesson 07: joint angles ``q`` (rad, 6) that put the flange of the datasheet IRB 140 at
    ``target`` (m); the distance is measured by forward kinematics, to ``tolerance_m``."""
    exercise = "flange at the target"
    robot = robot or datasheet()

    def body():
        if q is None or q is Ellipsis:
            raise _NotDone
        angles = _array(q, (robot.dof,), "q")
        target_point = np.asarray(target, dtype=float)
        flange = forward_kinematics(robot, angles)[-1][:3, 3]
        error = float(np.linalg.norm(flange - target_point))
        in_degrees = np.linalg.norm(forward_kinematics(robot, np.radians(angles))[-1][:3, 3] - target_point)
        outside = [(joint, angle, low, high) for joint, (angle, (low, high)) in
                   enumerate(zip(angles, IRB140_LIMITS), start=1) if not low <= angle <= high]
        if outside and robot.dof == len(IRB140_LIMITS) and (error <= tolerance_m or in_degrees > tolerance_m):
            joint, angle, low, high = outside[0]  # a pose the real arm cannot take is no answer
            return Feedback(exercise, WRONG, f"q{joint} = {np.degrees(angle):.1f} deg is outside the IRB 140's axis "
                                             f"range {np.degrees(low):.0f} .. {np.degrees(high):.0f} deg: the real arm "
                                             "cannot take that pose; find one within the ranges", error, tolerance_m)
        if error <= tolerance_m:
            return Feedback(exercise, CORRECT, f"the flange is {error * 1000:.2f} mm from the target "
                                               f"(tolerance {tolerance_m * 1000:.1f} mm), every joint within its range",
                            error, tolerance_m)
        hint = ""
        if in_degrees <= tolerance_m:
            hint = " Your angles are in degrees; the package works in radians (np.radians)."
        axis = "xyz"[int(np.argmax(np.abs(flange - target_point)))]
        return Feedback(exercise, WRONG, f"the flange is at {np.round(flange, 4).tolist()} m, {error * 1000:.1f} mm "
                                         f"from the target, most of it along {axis}.{hint}", error, tolerance_m)
    return _run(exercise, "Start from q1 = atan2(y, x); then search q2, q3 (scipy.optimize.least_squares on "
                          "forward_kinematics(robot, q)[-1][:3, 3] - target).", body)


def check_tool_tip(tool_tip: Callable | None, length: float = 0.1, robot: Robot | None = None) -> Feedback:
    """Lesson 07: ``tool_tip(q)`` -> the tip (3,) of a tool of ``length`` m along the flange's z axis,
    in the base frame: p_6 + length * z_6 from the flange pose T_06."""
    exercise = "tool tip position"
    robot = robot or datasheet()

    def body():
        result = None
        for q, _, _ in _states(robot.dof, 3, seed=7):
            T = forward_kinematics(robot, q)[-1]
            expected = T[:3, 3] + length * T[:3, 2]
            answer = _array(_call(tool_tip, q), (3,), "the tool tip")
            mistakes = {"adding the tool along the base's z axis instead of the flange's": T[:3, 3] + [0, 0, length],
                        "using the flange's x axis (column 0) instead of z (column 2)": T[:3, 3] + length * T[:3, 0],
                        "using row 2 of the rotation (z_0 in flange coordinates) instead of column 2":
                            T[:3, 3] + length * T[2, :3]}
            result = _compare(exercise, answer, expected, 1e-9,
                              lambda i: f"{'xyz'[i[0]]} of the tip at q = {np.round(q, 2).tolist()}", " m", mistakes)
            if not result.passed:
                return result
        return result
    return _run(exercise, "The flange pose is forward_kinematics(robot, q)[-1]; its z axis is one column of "
                          "its rotation.", body)


# --- lesson 08: growth laws ------------------------------------------------------------------------

def check_growth_fit(fit_exponential: Callable | None, n: Sequence[float], seconds: Sequence[float]) -> Feedback:
    """Lesson 08: ``fit_exponential(n, seconds)`` -> (A, b) of the least-squares fit
    seconds = A b^n, a straight line through (n, log seconds); compared with
    :func:`irb140.performance.fit_growth` on the same points."""
    exercise = "exponential growth fit"
    n, seconds = np.asarray(n, dtype=float), np.asarray(seconds, dtype=float)
    fit = fit_growth(n, seconds)["exponential"]

    def body():
        answer = _call(fit_exponential, n, seconds, forbidden=own("performance"))
        if not isinstance(answer, (tuple, list)) or len(answer) != 2:
            raise _Wrong("return two numbers: (A, b) of seconds = A b^n")
        answer = _array(answer, (2,), "(A, b)")
        expected = np.array([fit["factor"], fit["base"]])
        slope, intercept = np.polyfit(n, np.log10(seconds), 1)
        linear_slope, linear_intercept = np.polyfit(n, seconds, 1)
        mistakes = {"taking the log10 slope as the base itself (b = 10**slope)": [10 ** intercept, slope],
                    "np.exp of a log10 slope (mixing logarithm bases)": [np.exp(intercept), np.exp(slope)],
                    "a straight-line fit of the seconds themselves": [linear_intercept, linear_slope]}
        return _compare(exercise, answer, expected, 1e-6 * float(np.max(np.abs(expected))),
                        lambda i: ("A", "b")[i[0]], "", mistakes, f"seconds = {expected[0]:.3g} x {expected[1]:.3f}^n; ")
    return _run(exercise, "A straight line through (n, log seconds) by np.polyfit; then undo the logarithm "
                          "for A and b.", body)


def check_critical_path_bound(bound: float | None, task_seconds: Sequence[float]) -> Feedback:
    """Lesson 08 (and 04): the critical-path bound on any speedup, total work divided by the
    largest task, W / t_max: no schedule finishes before its largest task does."""
    exercise = "critical-path bound"

    def body():
        if bound is None or bound is Ellipsis:
            raise _NotDone
        times = np.asarray(task_seconds, dtype=float)
        expected = float(times.sum() / times.max())
        answer = _array([bound], (1,), "the bound")
        mistakes = {"the largest task divided by the work (upside down)": [times.max() / times.sum()],
                    "the number of tasks (true only if all tasks are equal)": [float(times.size)],
                    "the work divided by the mean task (that is the number of tasks)": [times.sum() / times.mean()]}
        result = _compare(exercise, answer, np.array([expected]), 1e-9, lambda i: "the bound", "", mistakes)
        if result.passed:
            return replace(result, message=f"{float(bound):g} (exact: {expected:g}, tolerance 1e-09)")
        return result
    return _run(exercise, "The work is the sum of the task times; no schedule finishes before its largest "
                          "task.", body)


# --- lesson 09: identification ---------------------------------------------------------------------

def _identification_data(seed: int = 9):
    """A small identification problem: a base regressor (rows sample by sample) and torques."""
    rng = np.random.default_rng(seed)
    n, samples, p = 3, 40, 5
    Y3 = rng.normal(size=(n, p, samples))
    beta = rng.uniform(-2, 2, p)
    tau = np.einsum("ipk,p->ik", Y3, beta) + rng.normal(0, 0.01, (n, samples))
    return Y3, beta, tau


def check_stacked_regressor(stack: Callable | None) -> Feedback:
    """Lesson 09: ``stack(Y)`` turns the regressor of N samples, shape (n, p, N), into one matrix
    (n N, p) whose rows go sample by sample (all n joints of sample 1, then of sample 2, ...), the
    order in which ``tau.T.reshape(-1)`` stacks the torques."""
    exercise = "stacked regressor"
    Y3, _, _ = _identification_data()
    n, p, samples = Y3.shape

    def body():
        expected = np.moveaxis(Y3, 2, 0).reshape(-1, p)
        answer = _call(stack, Y3, forbidden=own("identification"))
        shaped = _real(answer, "the stacked regressor")
        if shaped.shape == (p, n * samples):
            raise _Wrong(f"shape {shaped.shape} is the transpose: one row per joint and sample, one column per parameter")
        answer = _array(answer, expected.shape, "the stacked regressor")
        mistakes = {"stacking joint by joint (all samples of joint 1, then joint 2): the rows no longer match "
                    "tau.T.reshape(-1)": np.moveaxis(Y3, 1, 2).reshape(-1, p)}
        return _compare(exercise, answer, expected, 1e-12,
                        lambda i: f"row {i[0]} (sample {i[0] // n + 1}, joint {i[0] % n + 1}), column {i[1]}", "",
                        mistakes, "rows sample by sample; ")
    return _run(exercise, "Put the samples first (np.moveaxis), then merge samples and joints into rows.", body)


def check_least_squares(beta: np.ndarray | None, Yb: np.ndarray, tau: np.ndarray) -> Feedback:
    """Lesson 09: ``beta``, the least-squares estimate of the base parameters from the stacked base
    regressor ``Yb`` (n N, r) and the measured torques ``tau`` (n, N)."""
    exercise = "least-squares estimate"

    def body():
        if beta is None or beta is Ellipsis:
            raise _NotDone
        answer = _array(beta, (Yb.shape[1],), "beta")
        measured = np.asarray(tau, dtype=float).T.reshape(-1)
        expected = np.linalg.lstsq(Yb, measured, rcond=None)[0]
        wrong_order = np.asarray(tau, dtype=float).reshape(-1)
        mistakes = {"stacking the torques joint by joint (tau.reshape(-1)) while the regressor goes sample by "
                    "sample (use tau.T.reshape(-1))": np.linalg.lstsq(Yb, wrong_order, rcond=None)[0],
                    "Yb.T @ tau without solving the normal equations": Yb.T @ measured}
        scale = float(np.max(np.abs(expected)))
        return _compare(exercise, answer, expected, 1e-6 * scale, lambda i: f"beta[{i[0]}]", "", mistakes)
    return _run(exercise, "Stack the torques as the rows are stacked (sample by sample), then solve in the "
                          "least-squares sense (np.linalg.lstsq).", body)


def check_prediction(predicted: np.ndarray | None, Yb_validation: np.ndarray, beta: np.ndarray, n: int) -> Feedback:
    """Lesson 09: the torques (n, N) the estimate predicts along the validation trajectory, from
    its stacked base regressor ``Yb_validation`` (n N, r) and the estimate ``beta``."""
    exercise = "validation torques"

    def body():
        if predicted is None or predicted is Ellipsis:
            raise _NotDone
        flat = Yb_validation @ np.asarray(beta, dtype=float)
        expected = flat.reshape(-1, n).T
        answer = _array(predicted, expected.shape, "the predicted torques")
        mistakes = {"reshape(n, N) of rows that go sample by sample (reshape(-1, n).T undoes the stacking)":
                    flat.reshape(n, -1)}
        return _compare(exercise, answer, expected, 1e-9,
                        lambda i: f"joint {i[0] + 1}, sample {i[1]}", " N m", mistakes)
    return _run(exercise, "Multiply the base regressor by the estimate, then undo the stacking: rows go "
                          "sample by sample.", body)


# --- lesson 10: beyond the paper -----------------------------------------------------------------

HOLDING_POSES = [(0.0, 0.0, 0.0, 0.0, 0.0, 0.0), (0.3, -0.8, 0.4, 0.2, 0.9, 0.0), (-1.0, 0.5, -1.2, 0.0, -0.4, 1.0)]


def check_holding_torque(holding_torque: Callable | None, mass: float = 6.0, robot: Robot | None = None) -> Feedback:
    """Lesson 10: ``holding_torque(q)`` -> the joint torques (n,) that hold a point load of ``mass``
    kg at the flange still, tau = Jᵀ F with F = -m g the force the arm exerts on the load (up)."""
    exercise = "holding torque of a load"
    robot = robot or datasheet()
    _, gravity = robot.numeric()

    def body():
        result = None
        for q in HOLDING_POSES:
            J = geometric_jacobian(robot, np.array(q))
            expected = wrench_torques(robot, np.array(q), -mass * gravity)
            answer = _array(_call(holding_torque, np.array(q), forbidden=own_function("kinematics", "wrench_torques")),
                            (robot.dof,), "the torques")
            mistakes = {"F = m g (the load's weight, pointing down) instead of the force the arm exerts on it":
                        -expected,
                        "the angular rows of J used for the force (J[3:] instead of J[:3])":
                        J[3:].T @ (-mass * gravity),
                        "g = 1 (the mass alone as the force)": expected / np.linalg.norm(gravity)}
            result = _compare(exercise, answer, expected, 1e-9,
                              lambda i: f"joint {i[0] + 1} at q = {list(q)}", " N m", mistakes)
            if not result.passed:
                return result
        return result
    return _run(exercise, "The torques are J transposed times the force the arm exerts on the load; which "
                          "rows of J belong to a force?", body)


def check_friction_power(friction_power: Callable | None, drives=None) -> Feedback:
    """Lesson 10: ``friction_power(qd)`` -> the power friction takes from the joints, summed, at each
    sample (N,): sum_i F_i(qd_i) qd_i >= 0, with F from ``drives.friction``."""
    exercise = "power lost to friction"
    drives = drives or drive_train(3, viscous=[4.0, 2.0, 1.0], coulomb=[2.0, 1.0, 0.5])
    rng = np.random.default_rng(10)
    qd = rng.uniform(-2, 2, (drives.dof, 50))

    def body():
        F = drives.friction(qd)
        expected = (F * qd).sum(axis=0)
        answer = _array(_call(friction_power, qd), (qd.shape[1],), "the power per sample")
        viscous = np.array([d.viscous for d in drives.drives])[:, None]
        mistakes = {"the viscous part alone (F_v qd^2), without Coulomb friction": (viscous * qd**2).sum(axis=0),
                    "F qd of joint 1 alone, not summed over the joints": F[0] * qd[0]}
        return _compare(exercise, answer, expected, 1e-9, lambda i: f"sample {i[0]}", " W", mistakes,
                        f"never negative (smallest {expected.min():.3f} W); ")
    return _run(exercise, "Multiply each joint's friction by its rate, then add the joints.", body)


__all__ = [
    "Feedback", "grade", "THREE_LINK_ROWS", "TOOL_TARGET", "check_critical_path_bound", "check_dh_transform", "check_energy",
    "check_forward_kinematics", "check_gravity_and_coriolis", "check_growth_fit", "check_mass_matrix",
    "check_parfor_results", "check_partition", "check_partition_by_hand", "check_pendulum_torque", "check_pose_at_target", "check_power",
    "check_rnea", "check_speedup", "check_tool_tip", "check_stacked_regressor", "check_least_squares",
    "check_prediction", "check_holding_torque", "check_friction_power",
]
