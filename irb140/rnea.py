"""The recursive Newton-Euler algorithm (RNEA), eqs. (14)-(22) of the paper, for both DH conventions.

One implementation, written with ``+``, ``-`` and ``*`` on lists of scalars only, runs on SymPy
expressions, on NumPy arrays (a trailing axis of samples) and on polynomial-ring elements.

Why two forms of the recursions. In *modified* (Craig) DH, joint i turns about z_i at the origin
of frame i, and the recursions have exactly the shape printed in the paper (eqs. 14-22): the axis
is added *after* rotating into frame i, and the joint torque is the z component of n_i. In
*classic* DH (the paper's Table I), joint i turns about z_{i-1}, at the origin of frame i-1, while
link i's frame sits at its distal end. Then the axis must be added *before* rotating into frame i
(``w_i = R^T (w_{i-1} + qd_i z_0)``), the lever arm from the joint to frame i's origin is
``p*_i = [a_i, d_i sin(alpha_i), d_i cos(alpha_i)]`` in frame i, moments are taken about the
origin of frame i-1, and the torque is the component of n_i along z_{i-1}, which in frame i is
``[0, sin(alpha_i), cos(alpha_i)]`` (Luh, Walker & Paul 1980; Corke's ``rne``). Applying the
printed (modified) equations to classic DH rows gives wrong torques.

Gravity enters, as usual, as an upward acceleration of the base: ``vd_0 = -g``.

A prismatic joint (beyond the paper) slides along the same axis instead: the angular velocity
and acceleration pass through unchanged, the linear acceleration gains ``qdd_i z + 2 w_i x (qd_i z)``
(the Coriolis term of a slide in a turning frame) and the joint's force is the axis component of
f_i instead of the moment's (Craig, ch. 6; Luh, Walker & Paul).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
import sympy as sp

from .kinematics import (
    LinkConstants, add, check_joint_state, cross, joint_offsets, joint_trig, link_constants, link_rotation,
    link_translation, matTvec, matvec, numeric_constants,
)
from .drives import check_drive_train, DriveTrain
from .robot import Robot

Z = [0, 0, 1]


def _scale(k, v):
    return [k * x for x in v]


def _link_wrench(link: LinkConstants, w, wd, vd, keep):
    """The force F_i and moment N_i that link i's motion needs, and the point r that N_i is about
    (as an offset from frame i's origin).

    Centre-of-mass form, eqs. (17)-(19): vc_i = vd_i + wd x r + w x (w x r), F_i = m vc_i,
    N_i = I_c wd + w x (I_c w), about the centre of mass r.

    Barycentric form (when the constants carry ``first_moment`` h = m r and ``origin_inertia``
    I_o = I_c + m (r.r E - r r^T)): F_i = m vd_i + wd x h + w x (w x h) and
    N_o = I_o wd + w x (I_o w) + h x vd_i, about the frame origin. The same physics, but *linear*
    in (m, h, I_o): that is what gives tau = Y(q, qd, qdd) pi (``irb140.regressor``).
    """
    if link.first_moment is not None:
        h, inertia = link.first_moment, link.origin_inertia
        force = keep(add(_scale(link.mass, vd), cross(wd, h), cross(w, cross(w, h))))
        moment = keep(add(matvec(inertia, wd), cross(w, matvec(inertia, w)), cross(h, vd)))
        return force, moment, [0, 0, 0]
    r = link.com
    vc = keep(add(vd, cross(wd, r), cross(w, cross(w, r))))
    force = keep(_scale(link.mass, vc))
    moment = keep(add(matvec(link.inertia, wd), cross(w, matvec(link.inertia, w))))
    return force, moment, r


def _rnea_modified(links, cos_t, sin_t, offsets, qd, qdd, gravity, keep):
    """Eqs. (14)-(22) as printed (modified DH: joint i about z_i)."""
    n = len(links)
    w, wd, vd = [0, 0, 0], [0, 0, 0], _scale(-1, gravity)
    rotations, origins, forces, moments, points = [], [], [], [], []
    for i, link in enumerate(links):
        R = link_rotation(link, cos_t[i], sin_t[i], "modified")
        P = link_translation(link, cos_t[i], sin_t[i], "modified", offsets[i])
        vd = keep(matTvec(R, add(cross(wd, P), cross(w, cross(w, P)), vd)))  # (16), with the old w, wd
        w_rotated = keep(matTvec(R, w))
        if link.prismatic:  # the frame slides along z_i: w, wd pass through, vd gains the slide's terms
            w, wd = w_rotated, keep(matTvec(R, wd))
            vd = keep(add(vd, _scale(2, cross(w, _scale(qd[i], Z))), _scale(qdd[i], Z)))
        else:
            w = add(w_rotated, _scale(qd[i], Z))  # (14)
            wd = keep(add(matTvec(R, wd), cross(w_rotated, _scale(qd[i], Z)), _scale(qdd[i], Z)))  # (15)
        force, moment, point = _link_wrench(link, w, wd, vd, keep)
        rotations.append(R)
        origins.append(P)
        forces.append(force)
        moments.append(moment)
        points.append(point)
    tau = [0] * n
    f, nm = [0, 0, 0], [0, 0, 0]
    for i in reversed(range(n)):
        if i + 1 < n:
            f_child = matvec(rotations[i + 1], f)
            n_child = matvec(rotations[i + 1], nm)
            lever = origins[i + 1]
        else:
            f_child, n_child, lever = [0, 0, 0], [0, 0, 0], [0, 0, 0]
        nm = keep(add(moments[i], n_child, cross(points[i], forces[i]), cross(lever, f_child)))  # (21)
        f = keep(add(forces[i], f_child))  # (20)
        tau[i] = f[2] if links[i].prismatic else nm[2]  # (22)
    return tau


def _rnea_classic(links, cos_t, sin_t, offsets, qd, qdd, gravity, keep):
    """The same recursions for classic DH (joint i about z_{i-1}); see the module text."""
    n = len(links)
    w, wd, vd = [0, 0, 0], [0, 0, 0], _scale(-1, gravity)
    rotations, levers, forces, moments, points = [], [], [], [], []
    for i, link in enumerate(links):
        R = link_rotation(link, cos_t[i], sin_t[i], "classic")
        p_star = [link.a, offsets[i] * link.sin_alpha, offsets[i] * link.cos_alpha]
        if link.prismatic:  # the slide along z_{i-1}: [0, sin alpha, cos alpha] in frame i
            axis = [0, link.sin_alpha, link.cos_alpha]
            wd, w = keep(matTvec(R, wd)), keep(matTvec(R, w))
            vd = keep(add(matTvec(R, add(vd, _scale(qdd[i], Z))), cross(wd, p_star),
                          _scale(2, cross(w, _scale(qd[i], axis))), cross(w, cross(w, p_star))))
        else:
            wd = keep(matTvec(R, add(wd, _scale(qdd[i], Z), cross(w, _scale(qd[i], Z)))))
            w = keep(matTvec(R, add(w, _scale(qd[i], Z))))
            vd = keep(add(matTvec(R, vd), cross(wd, p_star), cross(w, cross(w, p_star))))
        force, moment, point = _link_wrench(link, w, wd, vd, keep)
        rotations.append(R)
        levers.append(p_star)
        forces.append(force)
        moments.append(moment)
        points.append(point)
    tau = [0] * n
    f, nm = [0, 0, 0], [0, 0, 0]
    for i in reversed(range(n)):
        if i + 1 < n:
            f_child = matvec(rotations[i + 1], f)
            n_child = matvec(rotations[i + 1], nm)
        else:
            f_child, n_child = [0, 0, 0], [0, 0, 0]
        to_point = add(levers[i], points[i])
        nm = keep(add(moments[i], n_child, cross(to_point, forces[i]), cross(levers[i], f_child)))
        f = keep(add(forces[i], f_child))
        along = f if links[i].prismatic else nm
        tau[i] = along[1] * links[i].sin_alpha + along[2] * links[i].cos_alpha
    return tau


def _unchanged(vector):
    return vector


def rnea_generic(
    robot: Robot, constants: Sequence[LinkConstants], cos_q, sin_q, qd, qdd, gravity, keep=_unchanged, positions=None
) -> list:
    """Joint torques tau = M(q) qdd + C(q, qd) qd + G(q) in whatever arithmetic the inputs use.

    The recursions of eqs. 14-22 written once: floats for :func:`rnea`, SymPy for
    :func:`rnea_symbolic`, ring elements for :func:`rnea_in_ring`, symbols for code generation.

    Parameters
    ----------
    robot : Robot
        The arm (its convention).
    constants : sequence of LinkConstants
        From :func:`irb140.kinematics.link_constants`.
    cos_q, sin_q : sequences of scalars
        The cosines and sines of the joint variables.
    qd, qdd : sequences of scalars
        The joint rates.
    gravity : sequence of 3 scalars
        In the base frame.
    keep : callable
        Applied to every vector the recursions compute (velocities, accelerations, forces,
        moments): the ring uses it to stay reduced, the code generator to name intermediate results.
    positions : sequence of scalars, optional
        The joint positions q_i themselves: needed, and only used, for prismatic joints.

    Returns
    -------
    list
        The n torques (forces, N, for prismatic joints).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.kinematics import numeric_constants
    >>> robot = planar_2link()
    >>> rnea_generic(robot, numeric_constants(robot), [1.0, 1.0], [0.0, 0.0], [0, 0], [0, 0], [0, -9.81, 0])
    [19.62, 4.905]
    """
    cos_t, sin_t = joint_trig(constants, cos_q, sin_q)
    recursion = _rnea_classic if robot.convention == "classic" else _rnea_modified
    return recursion(constants, cos_t, sin_t, joint_offsets(constants, positions), qd, qdd, gravity, keep)


def rnea(robot: Robot, q: Any, qd: Any, qdd: Any, gravity: Any = None, drives: DriveTrain | None = None) -> np.ndarray:
    """Numeric inverse dynamics by the RNEA (eqs. 14-22): the torques of a motion.

    Parameters
    ----------
    robot : Robot
        The arm.
    q, qd, qdd : array_like
        Joint positions (rad), velocities (rad/s), accelerations (rad/s^2), each (n,) or (n, N)
        for a batch of N samples.
    gravity : 3-vector, optional
        In the base frame (m/s^2); default the robot's.
    drives : DriveTrain, optional
        Beyond the paper (:mod:`irb140.drives`): adds each joint's friction and reflected rotor inertia.

    Returns
    -------
    numpy.ndarray
        The torques (N m), of the same shape as ``q``.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> rnea(planar_2link(), [0, 0], [0, 0], [0, 0]).round(4)   # arm straight out, held still
    array([19.62 ,  4.905])
    """
    n = robot.dof
    q, qd, qdd = check_joint_state(n, q, qd, qdd)
    links, robot_gravity = robot.numeric()
    g = robot_gravity if gravity is None else np.asarray(gravity, dtype=float)
    if g.shape != (3,):
        raise ValueError(f"gravity: expected 3 numbers, got shape {g.shape}")
    tau = rnea_generic(robot, numeric_constants(robot), list(np.cos(q)), list(np.sin(q)),
                       list(qd), list(qdd), list(g), positions=list(q))
    tau = np.array([np.broadcast_to(t, q.shape[1:]) for t in tau], dtype=float)
    if drives is not None:
        check_drive_train(drives, n, "robot")
        tau = tau + drives.torques(qd, qdd)
    return tau


def rnea_symbolic(robot: Robot, q, qd, qdd, gravity=None) -> list[sp.Expr]:
    """The RNEA on SymPy symbols: unexpanded expression trees, as the paper's MATLAB code builds.

    Parameters
    ----------
    robot : Robot
        The arm.
    q, qd, qdd : sequences of sympy.Expr
        Symbols or numbers, one per joint.
    gravity : 3-vector, optional
        Default the robot's.

    Returns
    -------
    list of sympy.Expr

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> rnea_symbolic(planar_2link(), [0, 0], [0, 0], [0, 0])
    [981/50, 981/200]
    """
    constants = link_constants(robot, lambda x: x)
    g = list(robot.gravity if gravity is None else gravity)
    tau = rnea_generic(robot, constants, [sp.cos(x) for x in q], [sp.sin(x) for x in q],
                       list(qd), list(qdd), g, positions=list(q))
    return [sp.sympify(t) for t in tau]


def rnea_in_ring(ring, robot: Robot, qd, qdd, gravity) -> list:
    """The RNEA (eqs. 14-22) in the trigonometric polynomial ring, in barycentric form.

    Every intermediate vector is reduced to the canonical form as it is made, so that nothing
    grows past what the result needs (the canonical derivation, Algorithm 1's inner step).

    Parameters
    ----------
    ring : TrigRing
        The ring, from ``robot.ring()``.
    robot : Robot
        The arm (numeric or symbolic).
    qd, qdd : sequences
        The rates as ring elements (or 0).
    gravity : sequence of 3
        In the base frame, exact numbers (the robot's own: ``robot.gravity``).

    Returns
    -------
    list of flint.fmpq_mpoly
        The n torques.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> robot = planar_2link()
    >>> ring = robot.ring()
    >>> torques = rnea_in_ring(ring, robot, [0, 0], [0, 0], robot.gravity)
    >>> ring.to_expr(torques[1], *ring.symbols)
    -981*sin(q1)*sin(q2)/200 + 981*cos(q1)*cos(q2)/200
    """
    constants = link_constants(robot, ring.constant, barycentric=True)
    g = [0 if x == 0 else ring.constant(x) for x in gravity]
    keep = lambda vector: [ring.reduce(x) for x in vector]  # noqa: E731
    return [ring.reduce(t) for t in rnea_generic(robot, constants, ring.c, ring.s, qd, qdd, g, keep=keep,
                                                 positions=ring.x)]

__all__ = [
    "rnea", "rnea_generic", "rnea_in_ring", "rnea_symbolic", "Z",
]
