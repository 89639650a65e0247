"""Peers to measure against: the same robot in Pinocchio (``pin`` from PyPI), when it is installed.

Pinocchio is a benchmark peer and an independent oracle here, never a dependency of the package:
:func:`pinocchio_model` builds a classic-DH :class:`irb140.robot.Robot` as a ``pinocchio.Model``
(revolute-z joints placed by the previous link's fixed DH part, each link's inertia carried into
its joint frame), and :func:`pinocchio_available` says whether it can.
"""

from __future__ import annotations

import importlib.util

import numpy as np

from ..kinematics import dh_transform
from ..robot import Robot


def pinocchio_available() -> bool:
    """Whether ``import pinocchio`` would work here (Pinocchio is an optional peer, never required).

    Returns
    -------
    bool

    Examples
    --------
    >>> isinstance(pinocchio_available(), bool)
    True
    """
    return importlib.util.find_spec("pinocchio") is not None


def pinocchio_model(robot: Robot):
    """``robot`` (classic DH, numeric) as a ``pinocchio.Model`` whose q is this package's q.

    Classic DH writes T_{i-1,i}(q) = Rz(q_i) X_i with X_i = Rz(offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i):
    joint i is Pinocchio's revolute-z joint placed at X_{i-1} in joint i-1's frame, and link i
    (given in DH frame i = joint frame i times X_i) gets its centre of mass X_i r and its inertia
    R_i I R_i^T in the joint frame.

    Parameters
    ----------
    robot : Robot
        A numeric robot in classic DH.

    Returns
    -------
    pinocchio.Model

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> pinocchio_model(planar_2link()).nq if pinocchio_available() else 2
    2
    """
    import pinocchio as pin

    if robot.convention != "classic":
        raise ValueError(f"convention: {robot.convention!r}; pinocchio_model builds classic-DH robots")
    links, gravity = robot.numeric()
    model = pin.Model()
    model.gravity = pin.Motion(np.asarray(gravity, dtype=float), np.zeros(3))
    parent, placement = 0, pin.SE3.Identity()
    for i, (link, exact) in enumerate(zip(links, robot.links), start=1):
        fixed = np.array(dh_transform(exact.a, exact.d, exact.alpha, exact.theta_offset).evalf(), dtype=float)
        joint = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i}")
        rotation, origin = fixed[:3, :3], fixed[:3, 3]
        inertia = pin.Inertia(link.mass, rotation @ link.com + origin, rotation @ link.inertia @ rotation.T)
        model.appendBodyToJoint(joint, inertia, pin.SE3.Identity())
        parent, placement = joint, pin.SE3(rotation, origin)
    return model


__all__ = ["pinocchio_available", "pinocchio_model"]
