"""The checkers of lesson 12 (your own robot: URDF in and out).

Each returns a :class:`irb140.exercises.feedback.Feedback`; see that module for the rules every
checker follows. Both exercises read a URDF element into numbers by hand, so the package's URDF
reader is off limits to the student's code.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable

import numpy as np

from ..urdf import joint_transform
from .feedback import call_student, checked_array, compare, Feedback, own, run_check, transposed_rotation
from .graded import Exercise

# (xyz, rpy, axis, q): a UR5 joint as its file writes it, then general ones (any rpy, a tilted axis)
JOINT_SAMPLES = [((0.0, 0.13585, 0.0), (0.0, 1.57079632679, 0.0), (0.0, 1.0, 0.0), 0.7),
                 ((0.1, -0.2, 0.3), (0.3, -0.5, 1.1), (0.0, 0.0, 1.0), -1.2),
                 ((0.05, 0.0, -0.4), (-1.0, 0.25, -0.6), (0.48, 0.6, 0.64), 2.1)]

# (mass, xyz, rpy, inertia about the centre of mass in the inertial's frame)
INERTIAL_SAMPLES = [(3.7, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), ((0.0102675, 0, 0), (0, 0.0102675, 0), (0, 0, 0.00666))),
                    (8.393, (0.0, 0.0, 0.28), (0.0, 0.0, 0.0), ((0.2268, 0, 0), (0, 0.2268, 0), (0, 0, 0.0151))),
                    (1.2, (0.05, -0.02, 0.1), (0.4, -0.3, 0.9),
                     ((0.004, 0.0005, -0.0002), (0.0005, 0.006, 0.0003), (-0.0002, 0.0003, 0.003)))]

_URDF_READER = own("urdf", "kinematics", "robot")


def _rotation(rpy) -> np.ndarray:
    return joint_transform((0.0, 0.0, 0.0), rpy, (0.0, 0.0, 1.0), 0.0)[:3, :3]


def inertia_at_origin(mass: float, xyz, rpy, inertia) -> np.ndarray:
    """The inertia of a URDF ``<inertial>`` about its link frame's origin, in the link's axes:
    ``R I R^T + m (|c|^2 E - c c^T)`` with R the inertial's rpy and c its xyz (the rotation
    first, then the parallel-axis theorem, lesson 12's exercise 2).

    Parameters
    ----------
    mass : float
        The link's mass (kg).
    xyz, rpy : 3 floats
        The inertial's ``origin`` in the link frame (m, rad).
    inertia : 3x3 array_like
        The ``inertia`` element: about the centre of mass, in the inertial's frame (kg m^2).

    Returns
    -------
    numpy.ndarray
        3x3 (kg m^2).

    Examples
    --------
    >>> inertia_at_origin(2.0, (0.5, 0, 0), (0, 0, 0), np.diag([0.001, 0.17, 0.17])).diagonal()
    array([0.001, 0.67 , 0.67 ])
    """
    R, c = _rotation(rpy), np.asarray(xyz, dtype=float)
    return R @ np.asarray(inertia, dtype=float) @ R.T + mass * ((c @ c) * np.eye(3) - np.outer(c, c))


def _xyz_rpy_motion(xyz, rpy, axis, q, order: str) -> np.ndarray:
    """Deliberately wrong compositions of a joint's transform, for the feedback."""
    T_xyz, R_rpy = np.eye(4), np.eye(4)
    T_xyz[:3, 3] = xyz
    R_rpy[:3, :3] = _rotation(rpy)
    motion = joint_transform((0, 0, 0), (0, 0, 0), axis, q)
    if order == "motion first":
        return motion @ T_xyz @ R_rpy
    if order == "rotate then translate":
        return R_rpy @ T_xyz @ motion
    xyz_order = T_xyz.copy()
    for angle, which in zip(rpy, np.eye(3)):  # Rx(roll) Ry(pitch) Rz(yaw): the moving-axes reading
        xyz_order = xyz_order @ joint_transform((0, 0, 0), (0, 0, 0), which, angle)
    return xyz_order @ motion


def _floats(values, digits: int) -> tuple:
    return tuple(round(float(x), digits) for x in values)


def _drawn_joints(rng: np.random.Generator) -> list:
    """Three URDF joints (xyz, rpy, axis, q) drawn for grading's hidden test: any origin and turn, a
    unit axis in any direction."""
    joints = []
    for _ in range(3):
        axis = rng.normal(size=3)
        joints.append((_floats(rng.uniform(-0.5, 0.5, 3), 4), _floats(rng.uniform(-np.pi, np.pi, 3), 4),
                       _floats(axis / np.linalg.norm(axis), 6), round(float(rng.uniform(-np.pi, np.pi)), 4)))
    return joints


def _drawn_inertials(rng: np.random.Generator) -> list:
    """Three URDF inertials (mass, xyz, rpy, inertia) drawn for grading's hidden test: principal
    moments that a real body can have (each at most the sum of the other two), turned at random."""
    inertials = []
    for _ in range(3):
        a, b = rng.uniform(0.001, 0.05, 2)
        principal = np.array([a, b, rng.uniform(abs(a - b), a + b)])
        turn = _rotation(rng.uniform(-np.pi, np.pi, 3))
        inertia = turn @ np.diag(principal) @ turn.T
        inertials.append((round(float(rng.uniform(0.5, 10)), 3), _floats(rng.uniform(-0.2, 0.2, 3), 4),
                          _floats(rng.uniform(-np.pi, np.pi, 3), 4),
                          tuple(_floats(row, 17) for row in (inertia + inertia.T) / 2)))
    return inertials


def check_joint_transform(joint_transform_of: Callable | None, rng: np.random.Generator | None = None) -> Feedback:
    """Lesson 12: ``joint_transform(xyz, rpy, axis, q)`` -> the 4x4 transform of a URDF joint from
    its parent link to its child link, ``Trans(xyz) Rz(yaw) Ry(pitch) Rx(roll) Rot(axis, q)``
    (:func:`irb140.urdf.joint_transform`).

    Parameters
    ----------
    joint_transform_of : callable or None
        The student's function.
    rng : numpy.random.Generator, optional
        Draw three joints from it instead of the lesson's (grading's hidden test).

    Returns
    -------
    Feedback
        ``status`` ``"not done"`` while the stub is unfilled, ``"correct"`` with the largest
        difference measured and the tolerance, or ``"not yet right"`` naming what is off.

    Examples
    --------
    >>> check_joint_transform(None).status
    'not done'
    """
    exercise = "a URDF joint's transform"
    references = []
    samples = JOINT_SAMPLES if rng is None else _drawn_joints(rng)
    for xyz, rpy, axis, q in samples:
        expected = joint_transform(xyz, rpy, axis, q)
        references.append(((xyz, rpy, axis, q), expected, {
            "Rx(roll) Ry(pitch) Rz(yaw) (URDF's rpy turns about the fixed axes: R = Rz(yaw) Ry(pitch) Rx(roll))":
                _xyz_rpy_motion(xyz, rpy, axis, q, "rpy"),
            "the joint's motion applied before the origin (Rot(axis, q) Trans(xyz) R(rpy))":
                _xyz_rpy_motion(xyz, rpy, axis, q, "motion first"),
            "the translation taken in the rotated frame (R(rpy) Trans(xyz): xyz is in the parent's axes)":
                _xyz_rpy_motion(xyz, rpy, axis, q, "rotate then translate"),
            "the joint turned by -q (the rotation's sine with the wrong sign)": joint_transform(xyz, rpy, axis, -q),
            "a transposed rotation block (R^T instead of R)": transposed_rotation(expected)}))

    def body():
        result = None
        for (xyz, rpy, axis, q), expected, mistakes in references:
            answer = checked_array(call_student(joint_transform_of, list(xyz), list(rpy), list(axis), q,
                                                forbidden=_URDF_READER), (4, 4), "the transform")
            joint = f"xyz={list(xyz)}, rpy={list(rpy)}, axis={list(axis)}, q={q}"
            result = compare(exercise, answer, expected, 1e-9, lambda i: f"entry T[{i[0]}, {i[1]}] for {joint}", "",
                             mistakes)
            if not result.passed:
                return result
        return replace(result, message=f"all {len(samples)} joints agree; " + result.message)
    return run_check(exercise, "Three factors, in this order: the translation xyz, the rotation of rpy "
                          "(Rz(yaw) @ Ry(pitch) @ Rx(roll)), then the joint's turn by q about its axis "
                          "(Rodrigues: I + sin q K + (1 - cos q) K @ K with K the axis' cross-product matrix).", body)


def check_inertia_at_origin(inertia_at_origin_of: Callable | None, rng: np.random.Generator | None = None) -> Feedback:
    """Lesson 12: ``inertia_at_origin(mass, xyz, rpy, inertia)`` -> the inertia of a URDF
    ``<inertial>`` about the link frame's origin in the link's axes (:func:`inertia_at_origin`).

    Parameters
    ----------
    inertia_at_origin_of : callable or None
        The student's function.
    rng : numpy.random.Generator, optional
        Draw three inertials from it instead of the lesson's (grading's hidden test).

    Returns
    -------
    Feedback
        ``status`` ``"not done"`` while the stub is unfilled, ``"correct"`` with the largest
        difference measured and the tolerance, or ``"not yet right"`` naming what is off.

    Examples
    --------
    >>> check_inertia_at_origin(None).status
    'not done'
    """
    exercise = "an inertial about the link origin"
    references = []
    samples = INERTIAL_SAMPLES if rng is None else _drawn_inertials(rng)
    for mass, xyz, rpy, inertia in samples:
        R, c, I = _rotation(rpy), np.array(xyz), np.array(inertia, dtype=float)
        shift = mass * ((c @ c) * np.eye(3) - np.outer(c, c))
        references.append(((mass, xyz, rpy, inertia), inertia_at_origin(mass, xyz, rpy, inertia), {
            "no parallel-axis term (the inertia about the centre of mass, not about the origin)": R @ I @ R.T,
            "the parallel-axis term subtracted (that moves an inertia from a point to the centre of mass)":
                R @ I @ R.T - shift,
            "m c c^T for the parallel-axis term (it is m (|c|^2 E - c c^T))": R @ I @ R.T + mass * np.outer(c, c),
            "R^T I R (the rotation turned the wrong way)": R.T @ I @ R + shift,
            "the inertial's rotation left out": I + shift}))

    def body():
        result = None
        for (mass, xyz, rpy, inertia), expected, mistakes in references:
            answer = checked_array(call_student(inertia_at_origin_of, mass, list(xyz), list(rpy),
                                                np.array(inertia, dtype=float), forbidden=_URDF_READER),
                                   (3, 3), "the inertia")
            sample = f"mass {mass} kg at xyz={list(xyz)}, rpy={list(rpy)}"
            result = compare(exercise, answer, expected, 1e-12, lambda i: f"entry I[{i[0]}, {i[1]}] for {sample}",
                             " kg m^2", mistakes)
            if not result.passed:
                return result
        return replace(result, message=f"all {len(samples)} inertials agree; " + result.message)
    return run_check(exercise, "Turn the inertia into the link's axes first (R I R^T, R from rpy as in exercise 1), "
                          "then move it from the centre of mass to the origin: + m (|c|^2 E - c c^T), c = xyz.", body)


EXERCISES = (
    Exercise("joint_transform", 3, ("joint_transform",), forbidden=_URDF_READER,
             hidden="three joints of drawn origins, turns and axes",
             check=lambda answers, inputs, rng: check_joint_transform(answers.get("joint_transform"), rng=rng)),
    Exercise("inertia_at_origin", 2, ("inertia_at_origin",), forbidden=_URDF_READER,
             hidden="three inertials of drawn masses, origins and inertias",
             check=lambda answers, inputs, rng: check_inertia_at_origin(answers.get("inertia_at_origin"), rng=rng)),
)
"""The checked exercises of lesson 12, as grading runs them (:class:`irb140.exercises.graded.Exercise`)."""

__all__ = ["EXERCISES", "check_inertia_at_origin", "check_joint_transform", "inertia_at_origin", "INERTIAL_SAMPLES",
           "JOINT_SAMPLES"]
