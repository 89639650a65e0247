"""The checkers of lesson 03 (Algorithm 1).

Each returns a :class:`irb140.exercises.feedback.Feedback`; see that module for the rules every
checker follows.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable

import numpy as np

from ..arms import datasheet, planar_2link
from ..rnea import rnea
from ..robot import Robot
from .feedback import call_student, checked_array, compare, Feedback, random_states, run_check, USE_RNEA, Wrong
from .graded import Exercise

def check_mass_matrix(mass_matrix: Callable | None, robot: Robot | None = None,
                      rng: np.random.Generator | None = None) -> Feedback:
    """Lesson 03: ``mass_matrix(robot, q, qd)`` -> M(q) (n x n) from n RNEA calls, column j with
    qdd = e_j, qd = 0 and gravity 0 (Algorithm 1, lines 3-9, with the slips fixed). The state's
    ``qd`` is passed on purpose: the paper's loop leaves it in, and M must not depend on it.

    Parameters
    ----------
    mass_matrix : callable or None
        The student's function.
    robot : Robot, optional
        The arm it is checked on (default the datasheet IRB 140).
    rng : numpy.random.Generator, optional
        Draw the states from it instead of the lesson's (grading's hidden test).

    Returns
    -------
    Feedback
        ``status`` ``"not done"`` while the stub is unfilled, ``"correct"`` with the largest
        difference measured and the tolerance, or ``"not yet right"`` naming what is off.

    Examples
    --------
    >>> check_mass_matrix(None).status
    'not done'
    """
    exercise = "M(q) by Algorithm 1"
    robot = robot or datasheet()
    n = robot.dof
    zero, no_gravity = np.zeros(n), np.zeros(3)

    def body():
        result = answer = None
        for q, qd, _ in random_states(n, 2, seed=3, rng=rng):
            expected = np.column_stack([rnea(robot, q, zero, np.eye(n)[j], no_gravity) for j in range(n)])
            answer = checked_array(call_student(mass_matrix, robot, q, qd, forbidden=USE_RNEA), (n, n), "M(q)")
            mistakes = {
                "leaving qd in the M loop (the paper's slip: each column then holds C(q, qd) qd too)":
                    np.column_stack([rnea(robot, q, qd, np.eye(n)[j], no_gravity) for j in range(n)]),
                "leaving gravity on in the M loop (each column then holds G too)":
                    np.column_stack([rnea(robot, q, zero, np.eye(n)[j]) for j in range(n)]),
                "e_i for e_j (every column from the same unit acceleration)":
                    np.tile(rnea(robot, q, zero, np.eye(n)[0], no_gravity)[:, None], (1, n)),
            }
            result = compare(exercise, answer, expected, 1e-9,
                              lambda i: f"M[{i[0] + 1},{i[1] + 1}] at q = {np.round(q, 2).tolist()}", " kg m^2",
                              mistakes)
            if not result.passed:
                return result
        asymmetry = float(np.max(np.abs(answer - answer.T)))
        return replace(result, message=result.message + f"; symmetric to {asymmetry:.1e}")
    return run_check(exercise, "Column j of M is the torque for a unit acceleration of joint j alone: no velocity, no gravity.",
                body)


def check_gravity_and_coriolis(gravity_and_coriolis: Callable | None, robot: Robot | None = None,
                               rng: np.random.Generator | None = None) -> Feedback:
    """Lesson 03: ``gravity_and_coriolis(robot, q, qd)`` -> (G(q), C(q, qd) qd), two vectors (n,):
    G with qd = qdd = 0 and the robot's gravity; C qd with qdd = 0 and gravity 0 (Algorithm 1,
    lines 11-18, with the paper's third slip fixed: its gravity loop keeps qd symbolic).

    Parameters
    ----------
    gravity_and_coriolis : callable or None
        The student's function.
    robot : Robot, optional
        The arm it is checked on (default the datasheet IRB 140).
    rng : numpy.random.Generator, optional
        Draw the states from it instead of the lesson's (grading's hidden test).

    Returns
    -------
    Feedback
        ``status`` ``"not done"`` while the stub is unfilled, ``"correct"`` with the largest
        difference measured and the tolerance, or ``"not yet right"`` naming what is off.

    Examples
    --------
    >>> check_gravity_and_coriolis(None).status
    'not done'
    """
    exercise = "G and C qd by Algorithm 1"
    robot = robot or datasheet()
    n = robot.dof
    zero = np.zeros(n)

    def body():
        result = None
        for q, qd, _ in random_states(n, 2, seed=4, rng=rng):
            expected_G, expected_C = rnea(robot, q, zero, zero), rnea(robot, q, qd, zero, np.zeros(3))
            answer = call_student(gravity_and_coriolis, robot, q, qd, forbidden=USE_RNEA)
            if not isinstance(answer, (tuple, list)) or len(answer) != 2:
                raise Wrong("return two vectors: (G, Cqd)")
            G, Cqd = checked_array(answer[0], (n,), "G"), checked_array(answer[1], (n,), "Cqd")
            where = np.round(q, 2).tolist()
            result = compare(exercise, G, expected_G, 1e-9, lambda i: f"G[{i[0] + 1}] at q = {where}", " N m",
                              {"keeping qd in the gravity call (the paper's slip: G absorbs C qd)":
                               rnea(robot, q, qd, zero)})
            if not result.passed:
                return result
            result = compare(exercise, Cqd, expected_C, 1e-9, lambda i: f"Cqd[{i[0] + 1}] at q = {where}", " N m",
                              {"subtracting G from a call that already had qd (Cqd then comes out zero)": zero,
                               "leaving gravity on in the Cqd call (it then holds G too)": rnea(robot, q, qd, zero)})
            if not result.passed:
                return result
        return replace(result, message="G and C qd agree at 2 states; " + result.message)
    return run_check(exercise, "G is the torque with no motion at all; C qd the torque with the velocities, but "
                          "no acceleration and no gravity.", body)

EXERCISES = (
    Exercise("mass_matrix", 3, ("mass_matrix",), forbidden=USE_RNEA, hidden="the planar two-link arm at drawn states",
             check=lambda answers, inputs, rng: check_mass_matrix(answers.get("mass_matrix"),
                                                                  None if rng is None else planar_2link(), rng=rng)),
    Exercise("gravity_and_coriolis", 3, ("gravity_and_coriolis",), forbidden=USE_RNEA,
             hidden="the planar two-link arm at drawn states",
             check=lambda answers, inputs, rng: check_gravity_and_coriolis(
                 answers.get("gravity_and_coriolis"), None if rng is None else planar_2link(), rng=rng)),
)
"""The checked exercises of lesson 03, as grading runs them (:class:`irb140.exercises.graded.Exercise`)."""

__all__ = ["EXERCISES", "check_mass_matrix", "check_gravity_and_coriolis"]
