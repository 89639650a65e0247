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


def check_tool_tip(tool_tip: Callable | None, length: float = 0.1, robot: Robot | None = None) -> Feedback:
    """Lesson 07: ``tool_tip(q)`` -> the tip (3,) of a tool of ``length`` m along the flange's z axis,
    in the base frame: p_6 + length * z_6 from the flange pose T_06.

    Parameters
    ----------
    tool_tip : callable or None
        The student's function.
    length : float
        The tool's length (m).
    robot : Robot, optional
        The arm (default the datasheet IRB 140).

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

    def body():
        result = None
        for q, _, _ in random_states(robot.dof, 3, seed=7):
            T = forward_kinematics(robot, q)[-1]
            expected = T[:3, 3] + length * T[:3, 2]
            answer = checked_array(call_student(tool_tip, q), (3,), "the tool tip")
            mistakes = {"adding the tool along the base's z axis instead of the flange's": T[:3, 3] + [0, 0, length],
                        "using the flange's x axis (column 0) instead of z (column 2)": T[:3, 3] + length * T[:3, 0],
                        "using row 2 of the rotation (z_0 in flange coordinates) instead of column 2":
                            T[:3, 3] + length * T[2, :3]}
            result = compare(exercise, answer, expected, 1e-9,
                              lambda i: f"{'xyz'[i[0]]} of the tip at q = {np.round(q, 2).tolist()}", " m", mistakes)
            if not result.passed:
                return result
        return result
    return run_check(exercise, "The flange pose is forward_kinematics(robot, q)[-1]; its z axis is one column of "
                          "its rotation.", body)

__all__ = ["TOOL_TARGET", "check_pose_at_target", "check_tool_tip"]
