"""An independent reference for M(q) and G(q): the Lagrangian route through link Jacobians.

M = sum_i m_i Jv_i^T Jv_i + Jw_i^T R_i I_i R_i^T Jw_i and G = -sum_i m_i Jv_i^T g, where Jv_i, Jw_i
are the Jacobians of link i's centre of mass, built from forward kinematics alone (no RNEA).
"""

import numpy as np

from irb140.kinematics import forward_kinematics


def joint_axes(robot, frames):
    """(axis, point) of every joint in the base frame."""
    frame = [robot.axis_frame(joint) for joint in range(1, robot.dof + 1)]  # z of that frame, through its origin
    return [(frames[f][:3, 2], frames[f][:3, 3]) for f in frame]


def jacobian_dynamics(robot, q):
    """M(q) and G(q) for one configuration q (shape (n,))."""
    links, gravity = robot.numeric()
    frames = forward_kinematics(robot, q)
    axes = joint_axes(robot, frames)
    n = robot.dof
    M = np.zeros((n, n))
    G = np.zeros(n)
    for i, link in enumerate(links):
        R, o = frames[i + 1][:3, :3], frames[i + 1][:3, 3]
        com = o + R @ link.com
        Jv = np.zeros((3, n))
        Jw = np.zeros((3, n))
        for j in range(i + 1):
            axis, point = axes[j]
            Jv[:, j] = np.cross(axis, com - point)
            Jw[:, j] = axis
        inertia = R @ link.inertia @ R.T
        M += link.mass * Jv.T @ Jv + Jw.T @ inertia @ Jw
        G -= link.mass * Jv.T @ gravity
    return M, G
