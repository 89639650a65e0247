"""The Lagrange route to M, C q̇ and G (beyond the paper): link Jacobians, potential energy and
Christoffel symbols, in the canonical ring, so that it can be compared with the RNEA *exactly*.

Kinetic energy T = 1/2 q̇ᵀ M(q) q̇ with

    M = sum_i  m_i Jv_iᵀ Jv_i + Jw_iᵀ R_i I_i R_iᵀ Jw_i,

where Jv_i and Jw_i are the Jacobians of link i's centre of mass and angular velocity (built from
forward kinematics alone), I_i its inertia about the centre of mass in its own frame; potential
energy V = -sum_i m_i gᵀ p_ci, so G = dV/dq; and C q̇ from the Christoffel symbols of M,
(C q̇)_i = sum_jk Gamma_ijk q̇_j q̇_k, Gamma_ijk = 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i)
(Spong, Hutchinson & Vidyasagar, ch. 7). No Newton-Euler recursion is used anywhere.
"""

from __future__ import annotations

import time

from .kinematics import (add, cross, joint_offsets, joint_trig, link_constants, link_rotation, link_translation, matmul,
                         matvec)
from .dynamics_model import DynamicsModel
from .robot import Robot
from .ring import TrigRing
from .symbols import joint_symbols, model_entries


def _frames(trig: TrigRing, robot: Robot, constants):
    """Rotations and origins of frames 0..n in the base frame, reduced to the canonical form."""
    keep = trig.reduce
    cos_theta, sin_theta = joint_trig(constants, trig.c, trig.s)
    rotations, origins = [[[1, 0, 0], [0, 1, 0], [0, 0, 1]]], [[0, 0, 0]]
    for link, c, s, d in zip(constants, cos_theta, sin_theta, joint_offsets(constants, trig.x)):
        c, s = keep(c), keep(s)
        R, p = link_rotation(link, c, s, robot.convention), link_translation(link, c, s, robot.convention, d)
        origins.append([keep(x) for x in add(origins[-1], matvec(rotations[-1], p))])
        rotations.append([[keep(x) for x in row] for row in matmul(rotations[-1], R)])
    return rotations, origins


def lagrange_model(robot: Robot) -> DynamicsModel:
    """M(q), C(q, q̇) q̇ and G(q) by the Lagrange route (module text), an independent check of the RNEA's.

    A canonical :class:`irb140.dynamics_model.DynamicsModel` (``method="lagrange"``) comparable
    entry by entry with ``derive(robot)``.

    Parameters
    ----------
    robot : Robot
        A numeric robot with twists and offsets that are multiples of pi/2.

    Returns
    -------
    DynamicsModel

    Examples
    --------
    >>> from irb140.derivation import derive
    >>> from irb140.arms import planar_2link
    >>> from irb140.verify import differing_entries
    >>> differing_entries(lagrange_model(planar_2link()), derive(planar_2link()))
    []
    """
    if robot.is_symbolic:
        raise ValueError(f"robot {robot.name!r}: the Lagrange route here needs numeric parameters (centres of mass "
                         "and inertias about them); use derive() for symbolic ones")
    start = time.perf_counter()
    n = robot.dof
    trig = TrigRing(n, (), robot.prismatic_joints)
    keep = trig.reduce
    constants = link_constants(robot, trig.constant)
    rotations, origins = _frames(trig, robot, constants)
    axis_frame = [robot.axis_frame(j + 1) for j in range(n)]  # joint j turns about that frame's z, through its origin
    axes = [[rotations[f][r][2] for r in range(3)] for f in axis_frame]
    gravity = [0 if x == 0 else trig.constant(x) for x in robot.gravity]
    M = [[trig.zero] * n for _ in range(n)]
    potential = trig.zero
    for i, link in enumerate(constants):
        R, origin = rotations[i + 1], origins[i + 1]
        centre = [keep(x) for x in add(origin, matvec(R, link.com))]
        # a slide moves the centre along its axis and turns nothing; a turn moves it by z_j x (p - o_j)
        velocity_columns = [([keep(x) for x in axes[j]] if robot.links[j].prismatic else
                             [keep(x) for x in cross(axes[j], add(centre, [-y for y in origins[axis_frame[j]]]))])
                            if j <= i else [0, 0, 0] for j in range(n)]
        # the angular velocity Jacobian in link i's own frame: R_iᵀ z_j, so that I_i is used as given
        local_axes = [[keep(sum(R[k][r] * axes[j][k] for k in range(3))) for r in range(3)]
                      if j <= i and not robot.links[j].prismatic else [0, 0, 0] for j in range(n)]
        inertia_axes = [matvec(link.inertia, axis) for axis in local_axes]
        for j in range(i + 1):  # only joints 1..i move link i
            for k in range(j, i + 1):
                term = (link.mass * sum(a * b for a, b in zip(velocity_columns[j], velocity_columns[k]))
                        + sum(a * b for a, b in zip(local_axes[j], inertia_axes[k])))
                M[k][j] = M[j][k] = keep(M[j][k] + trig.lift(term))
        potential = potential - link.mass * sum(g * x for g, x in zip(gravity, centre))
    potential = keep(trig.lift(potential))
    G = [trig.diff_q(potential, k) for k in range(n)]
    dM = [[[trig.diff_q(M[i][j], k) for k in range(n)] for j in range(n)] for i in range(n)]
    Cqd = []
    for i in range(n):
        total = trig.zero
        for j in range(n):
            for k in range(n):
                gamma = (dM[i][j][k] + dM[i][k][j] - dM[j][k][i]) / 2
                total = total + gamma * trig.qd[j] * trig.qd[k]
        Cqd.append(keep(total))
    parts = {"M": M, "Cqd": Cqd, "G": G}
    polynomials = {key: parts[key[0]][key[1]][key[2]] if key[0] == "M" else parts[key[0]][key[1]]
                   for key in model_entries(n)}
    q, qd, qdd = joint_symbols(n)
    return DynamicsModel(robot, "canonical", q, qd, qdd, method="lagrange",
                         timings={"total": time.perf_counter() - start},
                         sizes={"terms": sum(len(p) for p in polynomials.values())}, polynomials=polynomials)


__all__ = ["lagrange_model"]
