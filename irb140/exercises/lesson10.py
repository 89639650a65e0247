"""The checkers of lesson 10 (beyond the paper).

Each returns a :class:`irb140.exercises.feedback.Feedback`; see that module for the rules every
checker follows.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..arms import datasheet
from ..drives import drive_train
from ..kinematics import geometric_jacobian, wrench_torques
from ..robot import Robot
from .feedback import call_student, checked_array, compare, Feedback, own_function, run_check
from .graded import Exercise

HOLDING_POSES = [(0.0, 0.0, 0.0, 0.0, 0.0, 0.0), (0.3, -0.8, 0.4, 0.2, 0.9, 0.0), (-1.0, 0.5, -1.2, 0.0, -0.4, 1.0)]


def check_holding_torque(holding_torque: Callable | None, mass: float = 6.0, robot: Robot | None = None,
                         rng: np.random.Generator | None = None) -> Feedback:
    """Lesson 10: ``holding_torque(q)`` -> the joint torques (n,) that hold a point load of ``mass``
    kg at the flange still, tau = J^T F with F = -m g the force the arm exerts on the load (up).

    Parameters
    ----------
    holding_torque : callable or None
        The student's function.
    mass : float
        The load (kg).
    robot : Robot, optional
        The arm (default the datasheet IRB 140).
    rng : numpy.random.Generator, optional
        Draw three poses from it instead of the lesson's (grading's hidden test).

    Returns
    -------
    Feedback
        ``status`` ``"not done"`` while the stub is unfilled, ``"correct"`` with the largest
        difference measured and the tolerance, or ``"not yet right"`` naming what is off.

    Examples
    --------
    >>> check_holding_torque(None).status
    'not done'
    """
    exercise = "holding torque of a load"
    robot = robot or datasheet()
    _, gravity = robot.numeric()
    poses = HOLDING_POSES if rng is None else [tuple(float(x) for x in rng.uniform(-1.5, 1.5, robot.dof))
                                              for _ in range(3)]

    def body():
        result = None
        for q in poses:
            J = geometric_jacobian(robot, np.array(q))
            expected = wrench_torques(robot, np.array(q), -mass * gravity)
            answer = checked_array(call_student(holding_torque, np.array(q), forbidden=own_function("kinematics", "wrench_torques")),
                            (robot.dof,), "the torques")
            mistakes = {"F = m g (the load's weight, pointing down) instead of the force the arm exerts on it":
                        -expected,
                        "the angular rows of J used for the force (J[3:] instead of J[:3])":
                        J[3:].T @ (-mass * gravity),
                        "g = 1 (the mass alone as the force)": expected / np.linalg.norm(gravity)}
            result = compare(exercise, answer, expected, 1e-9,
                              lambda i: f"joint {i[0] + 1} at q = {[round(x, 3) for x in q]}", " N m", mistakes)
            if not result.passed:
                return result
        return result
    return run_check(exercise, "The torques are J transposed times the force the arm exerts on the load; which "
                          "rows of J belong to a force?", body)


def check_friction_power(friction_power: Callable | None, drives=None, rng: np.random.Generator | None = None) -> Feedback:
    """Lesson 10: ``friction_power(qd)`` -> the power friction takes from the joints, summed, at each
    sample (N,): sum_i F_i(qd_i) qd_i >= 0, with F from ``drives.friction``.

    Parameters
    ----------
    friction_power : callable or None
        The student's function.
    drives : DriveTrain, optional
        The drives (default the lesson's).
    rng : numpy.random.Generator, optional
        Draw the rates from it instead (grading's hidden test).

    Returns
    -------
    Feedback
        ``status`` ``"not done"`` while the stub is unfilled, ``"correct"`` with the largest
        difference measured and the tolerance, or ``"not yet right"`` naming what is off.

    Examples
    --------
    >>> check_friction_power(None).status
    'not done'
    """
    exercise = "power lost to friction"
    drives = drives or drive_train(3, viscous=[4.0, 2.0, 1.0], coulomb=[2.0, 1.0, 0.5])
    samples = 50
    if rng is None:
        rng = np.random.default_rng(10)
    else:
        samples = int(rng.integers(20, 80))
    qd = rng.uniform(-2, 2, (drives.dof, samples))

    def body():
        F = drives.friction(qd)
        expected = (F * qd).sum(axis=0)
        answer = checked_array(call_student(friction_power, qd), (qd.shape[1],), "the power per sample")
        viscous = np.array([d.viscous for d in drives.drives])[:, None]
        mistakes = {"the viscous part alone (F_v qd^2), without Coulomb friction": (viscous * qd**2).sum(axis=0),
                    "F qd of joint 1 alone, not summed over the joints": F[0] * qd[0]}
        return compare(exercise, answer, expected, 1e-9, lambda i: f"sample {i[0]}", " W", mistakes,
                        f"never negative (smallest {expected.min():.3f} W); ")
    return run_check(exercise, "Multiply each joint's friction by its rate, then add the joints.", body)

def _drawn_drives(rng: np.random.Generator):
    """Three drives of drawn viscous and Coulomb friction: the `small` of grading's hidden test."""
    return drive_train(3, viscous=[round(float(x), 2) for x in rng.uniform(0.5, 6, 3)],
                       coulomb=[round(float(x), 2) for x in rng.uniform(0.2, 3, 3)])


EXERCISES = (
    Exercise("holding_torque", 2, ("holding_torque",), forbidden=own_function("kinematics", "wrench_torques"),
             inputs=lambda rng: {"robot": datasheet(), "gravity": datasheet().numeric()[1]},
             hidden="three poses drawn at random",
             check=lambda answers, inputs, rng: check_holding_torque(answers.get("holding_torque"), rng=rng)),
    Exercise("friction_power", 1, ("friction_power",),
             inputs=lambda rng: {"small": drive_train(3, viscous=[4.0, 2.0, 1.0], coulomb=[2.0, 1.0, 0.5])
                                 if rng is None else _drawn_drives(rng)},
             hidden="drives of drawn friction in small, and drawn rates",
             check=lambda answers, inputs, rng: check_friction_power(answers.get("friction_power"),
                                                                     inputs["small"], rng=rng)),
)
"""The checked exercises of lesson 10, as grading runs them (:class:`irb140.exercises.graded.Exercise`)."""

__all__ = ["EXERCISES", "HOLDING_POSES", "check_holding_torque", "check_friction_power"]
