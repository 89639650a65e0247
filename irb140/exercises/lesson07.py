"""The checkers of lesson 07 (posing the arm).

Each returns a :class:`irb140.exercises.feedback.Feedback`; see that module for the rules every
checker follows.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from ..arms import datasheet, IRB140_LIMITS
from ..kinematics import forward_kinematics
from ..robot import Robot
from .feedback import (CORRECT, Feedback, NotDone, WRONG, call_student, checked_array, compare, random_states,
                       run_check)
from .graded import Exercise

TOOL_TARGET = (0.45, 0.25, 0.60)
"""A flange position (m, base frame) within the datasheet IRB 140's reach."""


def check_pose_at_target(q: Sequence[float] | None, target=TOOL_TARGET, robot: Robot | None = None,
                         tolerance_m: float = 1e-3) -> Feedback:
    """Lesson 07: joint angles ``q`` (rad, 6) that put the flange of the datasheet IRB 140 at
    ``target`` (m); the distance is measured by forward kinematics, to ``tolerance_m``.

    Parameters
    ----------
    q : sequence of 6 floats, or None
        The student's pose (rad).
    target : 3-vector
        Where the flange must be (m, base frame).
    robot : Robot, optional
        The arm (default the datasheet IRB 140).
    tolerance_m : float
        How close is close enough (m).

    Returns
    -------
    Feedback
        ``status`` ``"not done"`` while the stub is unfilled, ``"correct"`` with the largest
        difference measured and the tolerance, or ``"not yet right"`` naming what is off.

    Examples
    --------
    >>> check_pose_at_target([0, 0, 0, 0, 0, 0]).passed
    False
    """
    exercise = "flange at the target"
    robot = robot or datasheet()

    def body():
        if q is None or q is Ellipsis:
            raise NotDone
        angles = checked_array(q, (robot.dof,), "q")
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
    return run_check(exercise, "Start from q1 = atan2(y, x); then search q2, q3 (scipy.optimize.least_squares on "
                          "forward_kinematics(robot, q)[-1][:3, 3] - target).", body)


def check_tool_tip(tool_tip: Callable | None, length: float = 0.1, robot: Robot | None = None,
                   rng: np.random.Generator | None = None) -> Feedback:
    """Lesson 07: ``tool_tip(q, length=0.1)`` -> the tip (3,) of a tool of ``length`` m along the flange's z axis,
    in the base frame: p_6 + length * z_6 from the flange pose T_06.

    Parameters
    ----------
    tool_tip : callable or None
        The student's function.
    length : float
        The tool's default length (m): two calls leave it out, one passes 0.25 m.
    robot : Robot, optional
        The arm (default the datasheet IRB 140).
    rng : numpy.random.Generator, optional
        Draw the poses and the tool's lengths from it (passed as ``tool_tip(q, length)``): grading's
        hidden test.

    Returns
    -------
    Feedback
        ``status`` ``"not done"`` while the stub is unfilled, ``"correct"`` with the largest
        difference measured and the tolerance, or ``"not yet right"`` naming what is off.

    Examples
    --------
    >>> check_tool_tip(None).status
    'not done'
    """
    exercise = "tool tip position"
    robot = robot or datasheet()
    # the tool's length as each call passes it: the default twice and another length once, or drawn ones
    lengths = [None, None, 0.25] if rng is None else [round(float(x), 3) for x in rng.uniform(0.05, 0.4, 3)]

    def body():
        result = None
        for (q, _, _), given in zip(random_states(robot.dof, 3, seed=7, rng=rng), lengths):
            tool = length if given is None else given
            T = forward_kinematics(robot, q)[-1]
            expected = T[:3, 3] + tool * T[:3, 2]
            answer = checked_array(call_student(tool_tip, q, *([] if given is None else [given])), (3,),
                                   f"the tool tip (length {tool} m)")
            mistakes = {"adding the tool along the base's z axis instead of the flange's": T[:3, 3] + [0, 0, tool],
                        "using the flange's x axis (column 0) instead of z (column 2)": T[:3, 3] + tool * T[:3, 0],
                        "using row 2 of the rotation (z_0 in flange coordinates) instead of column 2":
                            T[:3, 3] + tool * T[2, :3],
                        f"a tool of {length} m whatever the length asked": T[:3, 3] + length * T[:3, 2]}
            result = compare(exercise, answer, expected, 1e-9,
                              lambda i: f"{'xyz'[i[0]]} of the tip at q = {np.round(q, 2).tolist()}", " m", mistakes)
            if not result.passed:
                return result
        return result
    return run_check(exercise, "The flange pose is forward_kinematics(robot, q)[-1]; its z axis is one column of "
                          "its rotation.", body)

def reachable_target(robot: Robot, rng: np.random.Generator) -> tuple[float, float, float]:
    """A flange position the arm reaches, drawn for grading's hidden test: the flange of a pose drawn
    within the IRB 140's axis ranges, away from their ends, with the wrist bent by 0.5 rad (as the
    lesson's hint bends it), at least 0.3 m from the base's axis.

    Parameters
    ----------
    robot : Robot
        The arm.
    rng : numpy.random.Generator
        Where to draw it from.

    Returns
    -------
    (float, float, float)
        m, base frame, rounded to the millimetre.

    Examples
    --------
    >>> x, y, z = reachable_target(datasheet(), np.random.default_rng(1))
    >>> 0.3 <= float(np.hypot(x, y)) < 0.9
    True
    """
    while True:
        q = np.array([rng.uniform(-2.0, 2.0), rng.uniform(-0.5, 0.8), rng.uniform(-1.0, 0.5), 0.0, 0.5, 0.0])
        flange = forward_kinematics(robot, q)[-1][:3, 3]
        if np.hypot(flange[0], flange[1]) >= 0.3:
            return tuple(round(float(x), 3) for x in flange)


EXERCISES = (
    Exercise("pose_at_target", 2, ("q_target",), inert=("viewer", "viewer_paper"),
             inputs=lambda rng: {"robot": datasheet(),
                                 "TOOL_TARGET": TOOL_TARGET if rng is None else reachable_target(datasheet(), rng)},
             hidden="another reachable target in TOOL_TARGET",
             check=lambda answers, inputs, rng: check_pose_at_target(answers.get("q_target"),
                                                                     inputs["TOOL_TARGET"])),
    Exercise("tool_tip", 2, ("tool_tip",), inputs=lambda rng: {"robot": datasheet()},
             hidden="three drawn poses, and a tool of drawn length passed as tool_tip(q, length)",
             check=lambda answers, inputs, rng: check_tool_tip(answers.get("tool_tip"), rng=rng)),
)
"""The checked exercises of lesson 07, as grading runs them (:class:`irb140.exercises.graded.Exercise`)."""

__all__ = ["EXERCISES", "TOOL_TARGET", "check_pose_at_target", "check_tool_tip", "reachable_target"]
