"""The checkers' shared parts: the feedback a check returns, and how a student's code is run.

A checker takes what the student wrote (a function, or a value), compares it with the package's
own result on a few inputs, and returns a :class:`Feedback`: *not done yet* with a hint while
the stub is unfilled, *correct* with the largest difference it measured and the tolerance, or
*not yet right* naming the entry, joint or sample that is off, by how much, and, where it
recognises one, the typical mistake behind it.

The rules every checker follows live here: references are computed before the student's function
is called, and it receives copies (arrays read-only); it runs within :data:`TIME_LIMIT_S`; its
answer must be real numbers of the asked shape; and where writing a piece of the package is the
exercise, a profile hook refuses a function that lets that piece do the work.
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
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
from IPython.display import display

from ..kinematics import link_rotation, link_translation, LinkConstants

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

_PACKAGE = Path(__file__).resolve().parent.parent
_CHECKERS = Path(__file__).resolve().parent


class NotDone(Exception):
    """The student's answer is still the stub."""


class Wrong(Exception):
    """An answer of the wrong kind (shape, type), with the message to show."""


class TimeUp(BaseException):
    """Raised inside the student's code when it runs past the time limit (BaseException, so that a
    bare ``except Exception`` in their code does not swallow it)."""


def own(*modules: str) -> frozenset:
    """The source files of these ``irb140`` modules: code the student's function may not call where
    writing that code is the exercise (the checkers' own modules are always among them). Names are
    paths in the package without ``.py`` (``"rnea"``, ``"study/performance"``); one that names no
    module is an error, so that a moved module cannot silently leave a check unguarded."""
    files = [_PACKAGE / f"{name}.py" for name in modules]
    missing = [str(path) for path in files if not path.is_file()]
    if missing:
        raise ValueError(f"own: no such module in the package: {missing}")
    return frozenset(map(str, files)) | frozenset(str(path) for path in _CHECKERS.glob("*.py"))


def own_function(module: str, *names: str) -> frozenset:
    """Single functions of an ``irb140`` module, for :func:`own` (the module's other functions stay
    allowed: a student may use ``geometric_jacobian`` but not ``wrench_torques``)."""
    files = [path for path in own(module) if path.endswith(f"/{module}.py")]
    return frozenset(f"{path}:{name}" for path in files for name in names) | own()


GENERATED = "<irb140 generated"  # the file name of the package's generated numeric functions
# what each kind of exercise may not hand to the package
WRITE_KINEMATICS = own("kinematics", "lagrange", "viz", "plots")
WRITE_RNEA = own("rnea", "lagrange", "regressor", "identification", "simulate", "dynamics_model", "codegen", "native",
                 "verify", "cache", "derivation", "tasks") | {GENERATED}
USE_RNEA = own("lagrange", "regressor", "identification", "simulate", "dynamics_model", "codegen", "native", "verify",
               "cache", "derivation", "tasks") | {GENERATED}


def student_copy(value):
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
def time_limit(seconds: float):
    """Interrupt the student's code after ``seconds`` (SIGALRM: the main thread only, as in a
    notebook kernel; elsewhere no limit is set)."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "setitimer"):
        yield
        return

    def expire(signum, frame):
        raise TimeUp

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def watched_call(function: Callable, args: list, forbidden: frozenset) -> tuple:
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


def call_student(function: Callable | None, *args, forbidden: frozenset = frozenset()):
    """Call the student's function on copies of ``args``, within :data:`TIME_LIMIT_S`; an unfilled
    stub (None, or returning None/Ellipsis, or raising NotImplementedError) is "not done". Where
    ``forbidden`` names package code, a function that lets that code do the work is refused."""
    if function is None or function is Ellipsis:
        raise NotDone
    if not callable(function):
        raise Wrong(f"expected a function, got {type(function).__name__}")
    copies = [student_copy(a) for a in args]
    try:
        with time_limit(TIME_LIMIT_S):
            value, seen = watched_call(function, copies, forbidden)
    except NotImplementedError:
        raise NotDone from None
    except TimeUp:
        raise Wrong(f"your function did not return within {TIME_LIMIT_S:.0f} s (an endless loop?); the check "
                     "stopped it") from None
    if seen:
        raise Wrong(f"your function let the package's own {seen[0]} do the work; this exercise is to write "
                     "that part yourself (use NumPy and what the lesson built, not the package's answer)")
    if value is None or value is Ellipsis:
        raise NotDone
    return value


def run_check(exercise: str, hint: str, body: Callable[[], Feedback]) -> Feedback:
    try:
        return body()
    except NotDone:
        return Feedback(exercise, NOT_DONE, f"not done yet. {hint}")
    except Wrong as wrong:
        return Feedback(exercise, WRONG, str(wrong))
    except Exception as error:  # the student's code raised: say what, without a traceback wall
        return Feedback(exercise, WRONG, f"your code raised {type(error).__name__}: {error}")


def real_array(value, what: str) -> np.ndarray:
    """``value`` as float64 numbers: text, booleans and complex numbers are refused (they are not
    the real numbers asked for, even where NumPy would convert them)."""
    try:
        raw = np.asarray(value)
    except ValueError:  # ragged nesting
        raise Wrong(f"{what} should be numbers in a regular array, got {type(value).__name__}") from None
    kind = raw.dtype.kind
    if kind == "O":
        items = raw.ravel().tolist()
        odd = next((x for x in items if isinstance(x, (bool, np.bool_)) or not isinstance(x, numbers.Real)), None)
        if odd is not None:
            raise Wrong(f"{what} should be real numbers, got {type(odd).__name__} {odd!r}")
    elif kind == "b":
        raise Wrong(f"{what} should be numbers, got booleans ({raw.ravel()[:3].tolist()})")
    elif kind in "USa":
        raise Wrong(f"{what} should be numbers, got text ({raw.ravel()[:3].tolist()}): compute the value, "
                     "do not type it in quotes")
    elif kind == "c":
        raise Wrong(f"{what} should be real numbers, got complex ones ({raw.ravel()[:3].tolist()})")
    elif kind not in "iuf":
        raise Wrong(f"{what} should be numbers, got {raw.dtype}")
    return raw.astype(float)


def checked_array(value, shape: tuple, what: str) -> np.ndarray:
    array = real_array(value, what)
    if array.shape != shape:
        raise Wrong(f"{what} should have shape {shape}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise Wrong(f"{what} contains NaN or infinity")
    return array


def distinguishing_digits(answer: float, expected: float) -> tuple[str, str]:
    """Both numbers with as many significant digits as it takes to tell them apart (6 at least):
    a float32 answer off in the 8th digit must not read as the expected value."""
    for digits in range(6, 18):
        shown = f"{answer:.{digits}g}", f"{expected:.{digits}g}"
        if shown[0] != shown[1]:
            return shown
    return shown


def matches(answer: np.ndarray, expected: np.ndarray, tolerance: float) -> bool:
    return answer.shape == expected.shape and float(np.max(np.abs(answer - expected), initial=0.0)) <= tolerance


def diagnose(answer: np.ndarray, mistakes: dict[str, np.ndarray], tolerance: float) -> str:
    """The typical mistake that reproduces ``answer``, as a sentence (empty if none does)."""
    for mistake, wrong in mistakes.items():
        if matches(answer, np.asarray(wrong, dtype=float), tolerance):
            return f" This is exactly what {mistake} gives."
    return ""


def compare(exercise: str, answer: np.ndarray, expected: np.ndarray, tolerance: float, where: Callable[[tuple], str],
             unit: str, mistakes: dict[str, np.ndarray] | None = None, what_right: str = "") -> Feedback:
    """Correct, or the worst entry named by ``where(index)``, its error and the mistake if recognised."""
    error = np.abs(answer - expected)
    worst = float(np.max(error, initial=0.0))
    if worst <= tolerance:
        return Feedback(exercise, CORRECT, f"{what_right}largest difference {worst:.1e}{unit} "
                                           f"(tolerance {tolerance:.0e}{unit})", worst, tolerance)
    index = np.unravel_index(int(np.argmax(error)), error.shape)
    shown, wanted = distinguishing_digits(float(answer[index]), float(expected[index]))
    message = (f"{where(index)} is {shown}{unit}, expected {wanted}{unit} "
               f"(off by {worst:.3g}{unit}; {int(np.sum(error > tolerance))} of {error.size} values off)."
               + diagnose(answer, mistakes or {}, max(tolerance, 1e-9)))
    return Feedback(exercise, WRONG, message, worst, tolerance)


def dh_matrix(a, d, alpha, theta, convention="classic") -> np.ndarray:
    link = LinkConstants(a, d, np.cos(alpha), np.sin(alpha), 1.0, 0.0, False, 0.0, [0.0] * 3, [[0.0] * 3] * 3)
    R = link_rotation(link, np.cos(theta), np.sin(theta), convention)
    p = link_translation(link, np.cos(theta), np.sin(theta), convention)
    return np.array([[*R[0], p[0]], [*R[1], p[1]], [*R[2], p[2]], [0.0, 0.0, 0.0, 1.0]], dtype=float)


def transposed_rotation(T: np.ndarray) -> np.ndarray:
    out = T.copy()
    out[:3, :3] = T[:3, :3].T
    return out


def random_states(n: int, count: int = 3, seed: int = 2):
    """``count`` random joint states (q, qd, qdd) of ``n`` joints in [-1.5, 1.5] (a fixed seed: the
    same states for every student)."""
    rng = np.random.default_rng(seed)
    return [tuple(rng.uniform(-1.5, 1.5, n) for _ in range(3)) for _ in range(count)]


def grade(check: Callable, *arguments, points: float = 1.0, **options) -> float:
    """The points an answer earns, for an autograded cell of the graded course (nbgrader,
    ``tools/course.py``): runs ``check(*arguments, **options)``, shows its feedback, and returns
    ``points`` when the answer is correct, else 0.0. That value ends the cell, and nbgrader reads it
    as the cell's (partial) credit. Warnings raised by the student's code are kept out of the
    cell's stderr, which nbgrader would count as a failed test.

    Example:
        >>> from irb140.exercises import check_critical_path_bound
        >>> grade(check_critical_path_bound, 2.0, [3.0, 1.0, 1.0, 1.0], points=2)  # doctest: +ELLIPSIS
        [correct] critical-path bound: ...
        2.0
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        feedback = check(*arguments, **options)
    display(feedback)
    return float(points) if feedback.passed else 0.0

__all__ = [
    "CORRECT",
    "Feedback",
    "GENERATED",
    "NOT_DONE",
    "NotDone",
    "TIME_LIMIT_S",
    "TimeUp",
    "USE_RNEA",
    "WRITE_KINEMATICS",
    "WRITE_RNEA",
    "WRONG",
    "Wrong",
    "call_student",
    "checked_array",
    "compare",
    "dh_matrix",
    "diagnose",
    "distinguishing_digits",
    "grade",
    "matches",
    "own",
    "own_function",
    "random_states",
    "real_array",
    "run_check",
    "student_copy",
    "time_limit",
    "transposed_rotation",
    "watched_call",
]
