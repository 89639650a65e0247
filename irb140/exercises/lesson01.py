"""The checkers of lesson 01 (DH transforms and forward kinematics).

Each returns a :class:`irb140.exercises.feedback.Feedback`; see that module for the rules every
checker follows.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable

import numpy as np

from ..kinematics import forward_kinematics
from ..robot import Robot, robot_from_rows
from .feedback import (Feedback, WRITE_KINEMATICS, call_student, checked_array, compare, dh_matrix, run_check,
                       transposed_rotation)

DH_SAMPLES = [(0.07, 0.352, -np.pi / 2, 0.4), (0.36, 0.0, 0.0, -1.1), (0.0, 0.38, np.pi / 2, 2.0),
              (0.2, -0.1, 0.7, 0.3)]


def check_dh_transform(dh_transform: Callable | None) -> Feedback:
    """Lesson 01: ``dh_transform(a, d, alpha, theta)`` -> the 4x4 classic-DH transform
    Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha) (the convention of Table I), as numbers.

    Parameters
    ----------
    dh_transform : callable or None
        The student's function (None: the stub is not filled in yet).

    Returns
    -------
    Feedback
        ``status`` ``"not done"`` while the stub is unfilled, ``"correct"`` with the largest
        difference measured and the tolerance, or ``"not yet right"`` naming what is off.

    Examples
    --------
    >>> check_dh_transform(None).status
    'not done'
    """
    exercise = "classic DH transform"

    def body():
        for a, d, alpha, theta in DH_SAMPLES:
            expected = dh_matrix(a, d, alpha, theta)
            answer = checked_array(call_student(dh_transform, a, d, alpha, theta, forbidden=WRITE_KINEMATICS), (4, 4),
                            f"dh_transform{(a, d, alpha, theta)}")
            mistakes = {
                "the modified-DH transform Rot_x(alpha) Trans_x(a) Rot_z(theta) Trans_z(d)":
                    dh_matrix(a, d, alpha, theta, "modified"),
                "treating the angles as degrees (np.radians applied to radians)":
                    dh_matrix(a, d, np.radians(alpha), np.radians(theta)),
                "a transposed rotation block (R^T instead of R)": transposed_rotation(expected),
                "swapping a and d": dh_matrix(d, a, alpha, theta),
            }
            row = f"row (a, d, alpha, theta) = ({a}, {d}, {alpha:.3f}, {theta})"
            result = compare(exercise, answer, expected, 1e-9, lambda i: f"entry T[{i[0]}, {i[1]}] for {row}", "",
                              mistakes)
            if not result.passed:
                return result
        return replace(result, message=f"all {len(DH_SAMPLES)} rows agree; " + result.message)
    return run_check(exercise, "Build the four elementary transforms Rot_z(theta), Trans_z(d), Trans_x(a), "
                          "Rot_x(alpha) as 4x4 arrays and multiply them in that order.", body)


THREE_LINK_ROWS = [(0.07, 0.352, -np.pi / 2, 0.0), (0.36, 0.0, 0.0, -np.pi / 2), (0.0, 0.0, -np.pi / 2, 0.0)]
"""The first three rows (a, d, alpha, theta_offset) of the datasheet IRB 140: base, upper arm, elbow."""

FK_SAMPLES = [(0.0, 0.0, 0.0), (0.5, -0.3, 0.8), (-1.2, 0.9, -0.4), (2.0, 0.2, 1.5)]


def _three_link_robot(rows=THREE_LINK_ROWS) -> Robot:
    return robot_from_rows("three-link arm", [list(r) for r in rows], [1] * 3, [[0, 0, 0]] * 3, [[0.1, 0.1, 0.1]] * 3)


def _chain(rows, q, convention="classic", order="forward", offsets=True) -> np.ndarray:
    transforms = [dh_matrix(a, d, alpha, angle + (offset if offsets else 0.0), convention)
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
    (theta_i = q_i + theta_offset_i). Compared with :func:`irb140.kinematics.forward_kinematics`.

    Parameters
    ----------
    forward_kinematics_function : callable or None
        The student's function.
    rows : sequence of rows
        The DH rows it is checked on (the IRB 140's first three by default).

    Returns
    -------
    Feedback
        ``status`` ``"not done"`` while the stub is unfilled, ``"correct"`` with the largest
        difference measured and the tolerance, or ``"not yet right"`` naming what is off.

    Examples
    --------
    >>> check_forward_kinematics(None).status
    'not done'
    """
    exercise = "forward kinematics of a 3-link arm"
    robot = _three_link_robot(rows)

    def body():
        for q in FK_SAMPLES:
            expected = forward_kinematics(robot, np.array(q))[-1]
            answer = checked_array(call_student(forward_kinematics_function, rows, list(q), forbidden=WRITE_KINEMATICS), (4, 4),
                            f"the pose at q = {q}")
            mistakes = {
                "the modified-DH recursion applied to classic rows": _chain(rows, q, "modified"),
                "multiplying the link transforms in reverse order (T_23 T_12 T_01)": _chain(rows, q, order="reversed"),
                "forgetting the joint offsets theta_offset": _chain(rows, q, offsets=False),
                "treating q as degrees": _chain(rows, np.radians(q)),
            }
            name = {(r, 3): f"position {'xyz'[r]} of frame 3" for r in range(3)}
            result = compare(exercise, answer, expected, 1e-9,
                              lambda i: f"{name.get(tuple(i), f'entry T_03[{i[0]}, {i[1]}]')} at q = {q}", "",
                              mistakes)
            if not result.passed:
                return result
        return replace(result, message=f"all {len(FK_SAMPLES)} poses agree; " + result.message)
    return run_check(exercise, "Multiply your dh_transform of each row from the base out; each row adds its own offset to its joint angle.",
                body)

__all__ = ["DH_SAMPLES", "check_dh_transform", "THREE_LINK_ROWS", "FK_SAMPLES", "check_forward_kinematics"]
