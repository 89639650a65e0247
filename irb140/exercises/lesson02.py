"""The checkers of lesson 02 (the RNEA).

Each returns a :class:`irb140.exercises.feedback.Feedback`; see that module for the rules every
checker follows.
"""

from __future__ import annotations

import warnings
from dataclasses import replace
from typing import Callable

import numpy as np

from ..arms import datasheet
from ..rnea import rnea
from ..robot import payload, Robot, robot_from_rows, with_payload
from .feedback import call_student, checked_array, compare, Feedback, random_states, run_check, WRITE_RNEA
from .graded import Exercise


def _without_parallel_axis(robot: Robot) -> Callable:
    """RNEA of a robot whose link inertias were taken about the frame origin instead of the centre of
    mass (the m (r.r I - r r^T) term dropped): what a missing parallel-axis term amounts to."""
    shifted = origin_inertia_robot(robot)
    return lambda q, qd, qdd: rnea(shifted, q, qd, qdd)


def origin_inertia_robot(robot: Robot) -> Robot:
    """A robot with each link's inertia about the centre of mass replaced by the inertia minus the
    parallel-axis term: the robot a missing parallel-axis term computes (a deliberately wrong
    one, so that the checker can name that mistake).

    Parameters
    ----------
    robot : Robot
        The arm.

    Returns
    -------
    Robot

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> origin_inertia_robot(planar_2link()).dof
    2
    """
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


def check_rnea(rnea_function: Callable | None, robot: Robot | None = None,
               rng: np.random.Generator | None = None) -> Feedback:
    """Lesson 02: ``rnea_function(robot, q, qd, qdd)`` -> the joint torques (n,) of the classic-DH
    RNEA (outward: velocities and accelerations; inward: forces and moments), for one state.

    Checked part by part at random states: gravity alone (qd = qdd = 0), then accelerations,
    then velocities, so that the feedback says which recursion term is off. The package's own
    ``rnea`` may not do the work.

    Parameters
    ----------
    rnea_function : callable or None
        The student's function.
    robot : Robot, optional
        The arm it is checked on (default the first three links of the datasheet IRB 140).
    rng : numpy.random.Generator, optional
        Draw the states from it instead of the lesson's (grading's hidden test).

    Returns
    -------
    Feedback
        ``status`` ``"not done"`` while the stub is unfilled, ``"correct"`` with the largest
        difference measured and the tolerance, or ``"not yet right"`` naming what is off.

    Examples
    --------
    >>> check_rnea(None).status
    'not done'
    """
    exercise = "classic-DH RNEA"
    robot = robot or _three_link_robot_with_masses()
    n = robot.dof
    zero = np.zeros(n)
    no_parallel_axis = _without_parallel_axis(robot)
    modified = _modified_reading(robot)
    flipped_gravity = -robot.numeric()[1]

    def body():
        result = None
        for q, qd, qdd in random_states(n, rng=rng):
            for part, state in (("gravity part (qd = qdd = 0)", (q, zero, zero)),
                                ("acceleration part (qd = 0)", (q, zero, qdd)),
                                ("velocity part (Coriolis and centrifugal terms)", (q, qd, zero)),
                                ("full torque", (q, qd, qdd))):
                expected = rnea(robot, *state)
                answer = checked_array(call_student(rnea_function, robot, *state, forbidden=WRITE_RNEA), (n,), "the torques")
                mistakes = {"using the inertia about the centre of mass as if it were about the frame origin "
                            "(the parallel-axis term m(r.r I - r r^T) left out)":
                            no_parallel_axis(*state),
                            "the modified-DH recursion applied to classic rows": rnea(modified, *state),
                            "a gravity vector of the wrong sign (use vd_0 = -g)":
                            rnea(robot, *state, gravity=flipped_gravity)}
                result = compare(exercise, answer, expected, 1e-8,
                                  lambda i: f"joint {i[0] + 1}, {part}, at q = {np.round(q, 2).tolist()}", " N m",
                                  mistakes)
                if not result.passed:
                    return result
        return replace(result, message="gravity, acceleration, velocity and full torques agree at 3 states; "
                                       + result.message)
    return run_check(exercise, "Two loops: outward for the angular velocity and the accelerations of each frame, "
                          "inward for the forces and moments; each torque is a moment about a joint axis.", body)


def _three_link_robot_with_masses() -> Robot:
    arm = datasheet()
    return arm.first_links(3, name="IRB 140, first three links")


def check_pendulum_torque(pendulum_torque: Callable | None, mass: float = 2.0, length: float = 0.5,
                          rng: np.random.Generator | None = None) -> Feedback:
    """Lesson 02: ``pendulum_torque(m, l, q, qdd, g)`` -> the torque of a point mass m at distance
    l on a horizontal-axis joint (q = 0 horizontal), by hand: m l^2 qdd + m g l cos q.
    Compared with the RNEA on a one-link robot (the closed form the recursion must reproduce).

    Parameters
    ----------
    pendulum_torque : callable or None
        The student's function.
    mass : float
        m (kg).
    length : float
        l (m).
    rng : numpy.random.Generator, optional
        Draw m, l, g and the states from it instead (grading's hidden test).

    Returns
    -------
    Feedback
        ``status`` ``"not done"`` while the stub is unfilled, ``"correct"`` with the largest
        difference measured and the tolerance, or ``"not yet right"`` naming what is off.

    Examples
    --------
    >>> print(check_pendulum_torque(lambda m, l, q, qdd, g: m * l**2 * qdd + m * g * l * np.cos(q)))
    [correct] single pendulum by hand: equals the RNEA; largest difference 0.0e+00 N m (tolerance 1e-09 N m)
    """
    exercise = "single pendulum by hand"
    g = 9.81
    angles = np.array([0.0, 0.6, -1.0, 2.5])
    accelerations = np.array([0.0, 1.5, -2.0, 0.7])
    if rng is not None:
        mass, length, g = (round(float(x), 3) for x in (rng.uniform(0.5, 10), rng.uniform(0.1, 1.5), rng.uniform(1.5, 25)))
        angles, accelerations = rng.uniform(-np.pi, np.pi, 4).round(3), rng.uniform(-3, 3, 4).round(3)
    robot = robot_from_rows("pendulum", [[length, 0, 0, 0]], [mass], [[0, 0, 0]], [[0, 0, 0]],
                            gravity=[0, -g, 0], physical=False)

    def body():
        expected = rnea(robot, angles[None, :], np.zeros((1, 4)), accelerations[None, :])[0]
        answer = checked_array([call_student(pendulum_torque, mass, length, q, a, g, forbidden=WRITE_RNEA)
                         for q, a in zip(angles, accelerations)], (4,), "the torques")
        mistakes = {"sin q where cos q belongs (q measured from the vertical)":
                    mass * length**2 * accelerations + mass * g * length * np.sin(angles),
                    "leaving out the m l^2 qdd term (the inertia about the joint)": mass * g * length * np.cos(angles),
                    "m l qdd instead of m l^2 qdd": mass * length * accelerations + mass * g * length * np.cos(angles)}
        return compare(exercise, answer, expected, 1e-9,
                        lambda i: f"the torque at q = {angles[i[0]]}, qdd = {accelerations[i[0]]}", " N m", mistakes,
                        "equals the RNEA; ")
    return run_check(exercise, "Newton's second law about the joint: inertia m l^2 times qdd, plus the weight's moment.",
                body)


def _loaded_arm(rng: np.random.Generator) -> Robot:
    """The whole datasheet arm with a payload of drawn mass and offset: an arm the student never saw."""
    return with_payload(datasheet(), payload(round(float(rng.uniform(1, 6)), 2),
                                             com=[round(float(x), 3) for x in rng.uniform(-0.05, 0.1, 3)]))


EXERCISES = (
    Exercise("pendulum", 1, ("pendulum_torque",), forbidden=WRITE_RNEA, hidden="a mass, length, gravity and states "
             "drawn at random", check=lambda answers, inputs, rng: check_pendulum_torque(
                 answers.get("pendulum_torque"), rng=rng)),
    Exercise("rnea", 5, ("my_rnea",), forbidden=WRITE_RNEA,
             hidden="the whole six-joint datasheet arm with a payload of drawn mass and offset, at drawn states",
             check=lambda answers, inputs, rng: check_rnea(answers.get("my_rnea"), None if rng is None else
                                                           _loaded_arm(rng), rng=rng)),
)
"""The checked exercises of lesson 02, as grading runs them (:class:`irb140.exercises.graded.Exercise`)."""

__all__ = ["EXERCISES", "origin_inertia_robot", "check_rnea", "check_pendulum_torque"]
