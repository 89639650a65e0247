"""Task-space control: the operational-space inertia, task-space PD + gravity, and a wall to push on.

The tool's position x(q) (the flange, the last DH frame's origin) moves with xd = J(q) qd, J the
positional rows of the geometric Jacobian (:func:`irb140.kinematics.geometric_jacobian`). Seen
from the tool, the arm is a mass Lambda = (J M^-1 J^T)^-1, the form for a redundant J (more joints than
task coordinates) from Khatib (1987); Lynch & Park, *Modern Robotics*, sec. 8.6, derive Lambda = J^-T M J^-1
for a square J, which it equals there (see also Siciliano et al., *Robotics*, sec. 7.8): the inertia a
force at the tool meets. A force F at the tool acts on
the joints as J^T F (virtual work), which is how a law written in task space becomes joint torques,
and how a wall's push enters the arm's equation, M qdd + C qd + G = tau + J^T F.

The law here is task-space PD with gravity compensation (Siciliano et al. sec. 8.6.2; Lynch & Park
sec. 11.4.3), optionally with a posture spring in the task's null space (Khatib 1987). With its goal
behind a surface it is active compliance (stiffness) control (Siciliano et al. sec. 9.2): the law's
spring K (x_d - x) and the surface's stiffness act in series. Read as an impedance (Hogan 1985;
Lynch & Park sec. 11.7) it chooses the spring and the damper, while the inertia stays the arm's own
Lambda(q); impedance control proper (Hogan; Siciliano et al. sec. 9.3) shapes that inertia too. The
wall is a stiff, one-sided spring-damper along its normal (the compliant environment of Siciliano et
al. sec. 9.1).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .kinematics import (check_gains, check_vector, forward_kinematics, frame_chain, geometric_jacobian, numeric_constants,
                         real_array)
from .robot import Robot

SINGULAR_CONDITION = 1e12
"""The condition number of J M^-1 J^T beyond which Lambda is refused: the arm is at a singularity."""


def tool_position(robot: Robot, q) -> np.ndarray:
    """The tool's position x(q) (m, base frame): the last DH frame's origin, the point whose velocity
    the first three rows of :func:`irb140.kinematics.geometric_jacobian` give.

    Parameters
    ----------
    robot : Robot
        The arm.
    q : array_like
        One pose (rad), (n,), or N poses, (n, N).

    Returns
    -------
    numpy.ndarray
        (3,) or (3, N) (m).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> tool_position(planar_2link(), [0.0, 0.0]).tolist()
    [2.0, 0.0, 0.0]
    """
    return forward_kinematics(robot, q)[-1][:3, 3]


def positional_jacobian(robot: Robot, q) -> np.ndarray:
    """J(q), 3 x n: the tool's linear velocity per joint rate, xd = J qd (the geometric Jacobian's
    first three rows, base frame).

    Parameters
    ----------
    robot : Robot
        The arm.
    q : array_like
        One pose (rad), (n,).

    Returns
    -------
    numpy.ndarray
        (3, n) (m/rad).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> positional_jacobian(planar_2link(), [0.0, 0.0]).tolist()
    [[0.0, 0.0], [2.0, 1.0], [0.0, 0.0]]
    """
    return geometric_jacobian(robot, q)[:3]


def tool_kinematics(robot: Robot) -> Callable:
    """A function of one pose giving the tool's position and positional Jacobian, (x(q), J(q)), as
    :func:`tool_position` and :func:`positional_jacobian` do, from one frame chain per call.

    A control loop asks for both at every step: converting the links' exact constants once, here,
    instead of at every call is most of what such a loop costs.

    Parameters
    ----------
    robot : Robot
        The arm.

    Returns
    -------
    callable
        ``kinematics(q)`` -> (x (3,) (m), J (3, n) (m/rad)) for one pose q (rad), (n,).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> x, J = tool_kinematics(planar_2link())(np.array([0.0, 0.0]))
    >>> x.tolist(), J.tolist()
    ([2.0, 0.0, 0.0], [[0.0, 0.0], [2.0, 1.0], [0.0, 0.0]])
    """
    constants = numeric_constants(robot)
    axes = [robot.axis_frame(j + 1) for j in range(robot.dof)]
    slides = [link.prismatic for link in robot.links]

    def kinematics(q):
        q = check_vector(q, robot.dof, "q")
        rotations, origins = frame_chain(robot, constants, list(np.cos(q)), list(np.sin(q)), list(q))
        tip = np.array(origins[-1], dtype=float)
        J = np.zeros((3, robot.dof))
        for j, frame in enumerate(axes):  # column j: z_j x (p - o_j), or z_j for a slide (as geometric_jacobian)
            axis = np.array([row[2] for row in rotations[frame]], dtype=float)
            J[:, j] = axis if slides[j] else np.cross(axis, tip - np.array(origins[frame], dtype=float))
        return tip, J

    return kinematics


def _mass_and_jacobian(M, J) -> tuple[np.ndarray, np.ndarray]:
    M, J = np.asarray(M, dtype=float), np.asarray(J, dtype=float)
    if M.ndim != 2 or M.shape[0] != M.shape[1] or not np.all(np.isfinite(M)):
        raise ValueError(f"M: the mass matrix must be a finite square matrix, got shape {M.shape}")
    if J.ndim != 2 or J.shape[1] != M.shape[0] or J.shape[0] > J.shape[1] or not np.all(np.isfinite(J)):
        raise ValueError(f"J: expected a finite m x {M.shape[0]} Jacobian with m <= {M.shape[0]}, got shape {J.shape}")
    return M, J


def operational_inertia(M, J) -> np.ndarray:
    """The operational-space inertia Lambda = (J M^-1 J^T)^-1 (Khatib 1987, the form for a redundant J;
    Lynch & Park sec. 8.6 give J^-T M J^-1 for a square J, the same there): the mass the tool's task
    coordinates have, F = Lambda xdd at rest with gravity balanced.

    Near a singularity J M^-1 J^T loses rank and Lambda grows without bound along the direction
    the tool can no longer move in; past :data:`SINGULAR_CONDITION` it is refused.

    Parameters
    ----------
    M : array_like
        The joint-space mass matrix M(q), (n, n) (symmetric positive definite).
    J : array_like
        The task Jacobian at the same q, (m, n) with m <= n (e.g. the positional 3 x n).

    Returns
    -------
    numpy.ndarray
        (m, m), symmetric positive definite (kg for the positional part).

    Raises
    ------
    ValueError
        When J M^-1 J^T is singular (J loses rank: the arm is at a singularity).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.derivation import derive
    >>> robot = planar_2link()
    >>> q = [0.0, 1.0]
    >>> J = positional_jacobian(robot, q)[:2]  # the plane's two directions
    >>> Lam = operational_inertia(derive(robot).numeric().M(q), J)
    >>> bool(np.allclose(Lam, Lam.T)), bool(np.all(np.linalg.eigvalsh(Lam) > 0))
    (True, True)
    """
    M, J = _mass_and_jacobian(M, J)
    mobility = J @ np.linalg.solve(M, J.T)  # J M^-1 J^T, the inverse inertia seen at the tool
    mobility = 0.5 * (mobility + mobility.T)
    if np.linalg.cond(mobility) > SINGULAR_CONDITION:
        raise ValueError(f"J: J M^-1 J^T has condition number {np.linalg.cond(mobility):.1e}; the arm is at a "
                         "singularity, where Lambda is unbounded (move away from it, or control fewer directions)")
    Lam = np.linalg.inv(mobility)
    return 0.5 * (Lam + Lam.T)


def minimum_energy_rates(M, J, xd) -> np.ndarray:
    """The joint rates giving the tool velocity xd with the least kinetic energy: qd = M^-1 J^T Lambda xd
    (J's dynamically consistent inverse, Khatib 1987); their energy is 1/2 xd^T Lambda xd.

    Parameters
    ----------
    M : array_like
        M(q), (n, n).
    J : array_like
        The task Jacobian, (m, n).
    xd : array_like
        The task velocity, (m,).

    Returns
    -------
    numpy.ndarray
        (n,) (rad/s).

    Examples
    --------
    >>> M, J = np.diag([1.0, 4.0]), np.array([[1.0, 1.0]])
    >>> qd = minimum_energy_rates(M, J, [1.0])
    >>> qd.round(3).tolist(), float((J @ qd)[0]), round(float(0.5 * qd @ M @ qd), 12)  # Lambda = 0.8 kg
    ([0.8, 0.2], 1.0, 0.4)
    """
    M, J = _mass_and_jacobian(M, J)
    xd = check_vector(xd, J.shape[0], "xd")
    return np.linalg.solve(M, J.T @ (operational_inertia(M, J) @ xd))


def _gain(value, name: str) -> np.ndarray:
    """A task-space gain: a number, three per-axis numbers, or a symmetric positive semi-definite 3 x 3."""
    gain = real_array(value, name, "a non-negative number, three per axis, or a symmetric positive semi-definite 3 x 3")
    if gain.ndim == 0 or gain.shape == (3,):
        gain = np.diag(np.broadcast_to(gain, (3,)))
    if gain.shape != (3, 3) or not np.all(np.isfinite(gain)) or not np.allclose(gain, gain.T) or np.any(
            np.linalg.eigvalsh(gain) < 0):
        raise ValueError(f"{name}: give a non-negative number, three per axis, or a symmetric positive "
                         f"semi-definite 3 x 3 matrix, got {value!r}")
    return gain


@dataclass(frozen=True)
class Wall:
    """A flat, stiff wall the tool can push on: a one-sided spring-damper along its normal.

    The tool penetrates it by delta = n . (point - x) (positive inside); while delta > 0 the wall
    pushes back along n with F = max(k delta - c n . xd, 0) n (a wall pushes, it never pulls, so the
    damper's share cannot make F negative as the tool leaves); outside, F = 0.

    Parameters
    ----------
    point : 3-vector
        A point of the wall's surface (m, base frame).
    normal : 3-vector
        Its normal, out of the wall into free space (normalised here).
    stiffness : float
        k (N/m).
    damping : float
        c (N s/m).

    Examples
    --------
    >>> wall = Wall([0.5, 0, 0], [-1, 0, 0], 2e4, 100.0)
    >>> wall.force([0.51, 0, 0], [0, 0, 0]).round(9).tolist()  # 1 cm in: pushed back 200 N along -x
    [-200.0, 0.0, 0.0]
    >>> wall.force([0.49, 0, 0], [1, 0, 0]).tolist()  # outside: nothing
    [0.0, 0.0, 0.0]
    """

    point: tuple
    normal: tuple
    stiffness: float
    damping: float

    def __post_init__(self):
        point = tuple(float(v) for v in check_vector(self.point, 3, "point"))
        normal = check_vector(self.normal, 3, "normal")
        length = float(np.linalg.norm(normal))
        if not np.isfinite(length) or length < 1e-12:
            raise ValueError(f"normal: {self.normal!r} has no direction; give the wall's outward normal")
        for value, name, unit in ((self.stiffness, "stiffness", "N/m"), (self.damping, "damping", "N s/m")):
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) or not (
                    np.isfinite(value) and value >= 0):
                raise ValueError(f"{name}: {value!r} {unit} must be a non-negative number")
        object.__setattr__(self, "point", point)
        object.__setattr__(self, "normal", tuple(float(v) for v in normal / length))

    def penetration(self, x) -> np.ndarray:
        """How far the tool is inside, n . (point - x) (m; negative outside); x (3,) or (3, N)."""
        x = np.asarray(x, dtype=float)
        return np.einsum("i,i...->...", self.normal, np.asarray(self.point).reshape((3,) + (1,) * (x.ndim - 1)) - x)

    def force(self, x, xd) -> np.ndarray:
        """The wall's force on the tool (N, base frame) at position x and velocity xd, (3,) or (3, N)."""
        x, xd = np.asarray(x, dtype=float), np.asarray(xd, dtype=float)
        depth = self.penetration(x)
        push = np.where(depth > 0, np.maximum(self.stiffness * depth
                                              - self.damping * np.einsum("i,i...->...", self.normal, xd), 0.0), 0.0)
        return np.multiply.outer(np.asarray(self.normal), push) + 0.0  # + 0.0: no -0.0 outside


def series_force(k_impedance, k_wall, depth, load=0.0):
    """The steady force of an impedance spring k_impedance commanded ``depth`` into a wall of
    stiffness k_wall: two springs in series, F = k_impedance k_wall / (k_impedance + k_wall) depth (N)
    (active compliance control, Siciliano et al. sec. 9.2).

    At rest the spring and the wall together hold any other force the law leaves to the tool, f
    (e.g. the model's gravity error's task part, :func:`task_force`): K (x_d - x) + F_w = f. Along
    the wall's outward normal n that gives F = k_wall (k_impedance depth + n . f) / (k_impedance +
    k_wall), zero where that is negative (the tool then rests outside the wall).

    Parameters
    ----------
    k_impedance, k_wall : float or array_like
        The two stiffnesses (N/m).
    depth : float
        How far behind the wall's surface the goal lies (m).
    load : float or array_like
        n . f, the other force's part along the outward normal (N); 0 by default.

    Returns
    -------
    float or numpy.ndarray
        The wall's push (N).

    Examples
    --------
    >>> float(series_force(1000.0, 1000.0, 0.02))  # two equal springs: half the stiffness
    10.0
    >>> float(series_force(1000.0, 1000.0, 0.02, load=-30.0))  # pulled out harder than the spring pushes: no contact
    0.0
    """
    return np.maximum(k_wall * (k_impedance * depth + load) / (k_impedance + k_wall), 0.0)


def null_space_projector(J, M=None) -> np.ndarray:
    """N^T (n x n), the projector that keeps a joint torque out of the task: with M, Khatib's (1987)
    dynamically consistent N^T = I - J^T Jbar^T, Jbar = M^-1 J^T Lambda (J M^-1 N^T tau = 0: no
    acceleration of the tool, in the model whose M it is built with); without, the static N = I - J^+ J
    (J^+T N tau = 0: no force at the tool, but it accelerates the tool).

    Parameters
    ----------
    J : array_like
        The task Jacobian, (m, n), full rank.
    M : array_like, optional
        M(q), (n, n), for Khatib's projector.

    Returns
    -------
    numpy.ndarray
        (n, n).

    Examples
    --------
    >>> M, J = np.diag([1.0, 4.0]), np.array([[1.0, 1.0]])
    >>> null_space_projector(J, M).round(6).tolist(), null_space_projector(J).round(6).tolist()
    ([[0.2, -0.2], [-0.8, 0.8]], [[0.5, -0.5], [-0.5, 0.5]])
    """
    static = M is None
    M, J = _mass_and_jacobian(np.eye(np.shape(J)[-1]) if static else M, J)
    if static:
        return np.eye(J.shape[1]) - np.linalg.pinv(J) @ J  # symmetric
    jbar = np.linalg.solve(M, J.T) @ operational_inertia(M, J)  # M^-1 J^T Lambda
    return np.eye(J.shape[1]) - J.T @ jbar.T


def task_force(torque, J, M=None) -> np.ndarray:
    """The force at the tool a joint torque amounts to once a null-space projector takes the rest:
    torque = J^T f + N^T torque (:func:`null_space_projector`), f = Jbar^T torque = Lambda J M^-1 torque
    with Khatib's projector (M given), f = (J^T)^+ torque (least squares) with the static one.

    At rest under :func:`task_space_pd` with a posture term, the law's spring and the wall hold
    exactly f = task_force(G_robot - G_model, J, M) at the pose where the arm settles (Jbar^T, or
    (J^T)^+, annihilates the projected posture torque), so the split depends on M as well as on G.

    Parameters
    ----------
    torque : array_like
        (n,) (N m).
    J : array_like
        The task Jacobian, (m, n), full rank.
    M : array_like, optional
        M(q), (n, n), for Khatib's split.

    Returns
    -------
    numpy.ndarray
        (m,) (N for the positional task).

    Examples
    --------
    >>> M, J = np.diag([1.0, 4.0]), np.array([[1.0, 1.0]])
    >>> task_force([0.0, 1.0], J, M).round(6).tolist(), task_force([0.0, 1.0], J).round(6).tolist()
    ([0.2], [0.5])
    """
    static = M is None
    M, J = _mass_and_jacobian(np.eye(np.shape(J)[-1]) if static else M, J)
    torque = check_vector(torque, J.shape[1], "torque")
    if static:
        return np.linalg.pinv(J.T) @ torque
    return operational_inertia(M, J) @ (J @ np.linalg.solve(M, torque))


def rest_pose(loop: Callable, gravity: Callable, q_start, tolerance: float = 1e-8) -> np.ndarray:
    """The pose where a control loop holds the arm at rest: loop(0, q, 0) = G(q), the loop's torque
    at qd = 0 (the wall's push included, as :func:`closed_loop` adds it) against the plant's gravity;
    at rest no inertia or viscous friction enters. Solved by Powell's hybrid method
    (``scipy.optimize.fsolve``) from ``q_start``: a rest, the one near the start, not necessarily
    the one a motion reaches, nor a stable one (compare with a simulation).

    Parameters
    ----------
    loop : callable
        ``torque(t, q, qd)`` of a law that does not depend on t, e.g. :func:`closed_loop`'s.
    gravity : callable
        The plant's G(q) (N m).
    q_start : array_like
        Where the search starts (rad), (n,).
    tolerance : float
        The largest torque left unbalanced (N m).

    Returns
    -------
    numpy.ndarray
        (n,) (rad).

    Raises
    ------
    ValueError
        When no rest is found within the tolerance.

    Examples
    --------
    >>> def loop(t, q, qd):  # a spring towards 1 rad on a pendulum held by 9.81 sin q N m of gravity
    ...     return 50.0 * (1.0 - q)
    >>> q = rest_pose(loop, lambda q: 9.81 * np.sin(q), [0.0])
    >>> round(float(q[0]), 6), round(float(50.0 * (1.0 - q[0]) - 9.81 * np.sin(q[0])), 9)
    (0.852301, 0.0)
    """
    from scipy.optimize import fsolve  # SciPy: imported where used, as in simulate

    q_start = np.asarray(q_start, dtype=float)
    if q_start.ndim != 1 or not np.all(np.isfinite(q_start)):
        raise ValueError(f"q_start: expected a finite pose of shape (n,), got {q_start!r}")
    still = np.zeros_like(q_start)
    q, info, _, message = fsolve(lambda q: loop(0.0, q, still) - gravity(q), q_start, full_output=True, xtol=1e-13)
    left = float(np.abs(info["fvec"]).max())
    if not left <= tolerance:
        raise ValueError(f"q_start: no rest found from {np.round(q_start, 3).tolist()} rad ({left:.1e} N m left "
                         f"unbalanced; {message.strip()}); start nearer, e.g. from a simulation's end")
    return q


def null_space_posture(mass: Callable, q_rest, stiffness, damping, projector: str = "dynamic") -> Callable:
    """A joint-space posture spring-damper that acts only in the task's null space: tau_0 = Kq (q_rest - q)
    - Dq qd, projected by N^T = I - J^T Jbar^T with Jbar = M^-1 J^T Lambda, Khatib's (1987) dynamically
    consistent projector (``"dynamic"``: it adds no acceleration to the tool, J M^-1 N^T tau_0 = 0, for
    the M it is built with; on a plant whose M differs it does), or by the static N = I - J^+ J
    (``"static"``: it adds no force at the tool, J^+T N tau_0 = 0, but it does accelerate the tool);
    :func:`null_space_projector`.

    Add it to :func:`task_space_pd` (``posture=``) to hold the self-motion that the law leaves to the
    joint damping. No energy argument is claimed here for the sum. Held over a fixed step, the damper
    needs Dq step well below M_ii on each joint (the bare wrist's inertia is small; a drive's reflected
    inertia makes it larger).

    Parameters
    ----------
    mass : callable
        The controller's model's M(q) (used by ``"dynamic"`` only).
    q_rest : array_like
        The posture the spring pulls towards (rad), (n,).
    stiffness, damping : float or sequence
        Kq (N m/rad) and Dq (N m s/rad), one number or one per joint, non-negative.
    projector : {"dynamic", "static"}

    Returns
    -------
    callable
        ``posture(q, qd, J)`` -> the torques (N m).

    Examples
    --------
    >>> M, J = np.diag([1.0, 4.0]), np.array([[1.0, 1.0]])
    >>> posture = null_space_posture(lambda q: M, [0.0, 0.0], 10.0, 0.0)
    >>> tau = posture(np.array([0.1, -0.3]), np.zeros(2), J)
    >>> tau.round(6).tolist(), round(float((J @ np.linalg.solve(M, tau))[0]), 12)  # no acceleration of the tool
    ([-0.8, 3.2], 0.0)
    """
    q_rest = np.asarray(q_rest, dtype=float)
    if q_rest.ndim != 1 or not np.all(np.isfinite(q_rest)):
        raise ValueError(f"q_rest: expected a finite pose of shape (n,), got {q_rest!r}")
    Kq, Dq = (np.broadcast_to(check_gains(v, q_rest.size, name), q_rest.shape)
              for v, name in ((stiffness, "stiffness"), (damping, "damping")))
    for gain, name in ((Kq, "stiffness"), (Dq, "damping")):
        if np.any(gain < 0):
            raise ValueError(f"{name}: the posture's gains must be non-negative, one or one per joint, got {gain!r}")
    if projector not in ("dynamic", "static"):
        raise ValueError(f"projector: {projector!r}; choose 'dynamic' (Khatib's, with M) or 'static' (I - J^+ J)")

    def posture(q, qd, J):
        return null_space_projector(J, mass(q) if projector == "dynamic" else None) @ (Kq * (q_rest - q) - Dq * qd)

    return posture


def task_space_pd(gravity: Callable, x_goal, kp, kd, joint_damping=0.0, posture: Callable | None = None) -> Callable:
    """The task-space PD law with gravity compensation, tau = J^T (Kp (x_goal - x) - Kd xd) + G(q) - D qd
    (+ a null-space posture term) (Siciliano et al. sec. 8.6.2; D a small joint damping).

    With a goal behind a wall it is active compliance control (Siciliano et al. sec. 9.2): the tool
    feels the spring Kp and the damper Kd towards x_goal, with its inertia the arm's own Lambda(q) (an
    impedance in Hogan's sense only for the spring and damper). Holding a goal, V = 1/2 qd^T M qd +
    1/2 e^T Kp e (e = x_goal - x) has dV/dt = -xd^T Kd xd - qd^T D qd <= 0 (the skew symmetry of
    dM/dt - 2C). V is zero on every pose that puts the tool at the goal at rest, so it proves that set
    stable, not one pose. By LaSalle, with D = 0 the motion tends to the largest invariant set within
    J qd = 0 (neither e -> 0 nor qd -> 0 is promised: Kd drains the self-motion only slowly, through
    its coupling into the tool's velocity); with D > 0 to qd = 0 and J^T Kp e = 0, the goal wherever J
    has full rank.

    Parameters
    ----------
    gravity : callable
        The controller's model's G(q).
    x_goal : 3-vector
        The goal (m, base frame).
    kp, kd : float, 3 numbers or 3 x 3
        Stiffness (N/m) and damping (N s/m).
    joint_damping : float or sequence
        D (N m s/rad), one number or one per joint.
    posture : callable, optional
        ``posture(q, qd, J)`` -> torques added to the law's, e.g. :func:`null_space_posture`.

    Returns
    -------
    callable
        ``law(q, qd, x, xd, J)`` -> the torques (N m); run it with :func:`closed_loop`.

    Examples
    --------
    >>> law = task_space_pd(lambda q: np.zeros(2), [1.0, 0.0, 0.0], 100.0, 10.0)
    >>> J = np.array([[0.0, 0.0], [2.0, 1.0], [0.0, 0.0]])
    >>> law(np.zeros(2), np.zeros(2), np.array([2.0, 0.0, 0.0]), np.zeros(3), J).tolist()  # pulled along -x: J^T F
    [0.0, 0.0]
    >>> law(np.zeros(2), np.zeros(2), np.array([1.0, -0.1, 0.0]), np.zeros(3), J).tolist()  # 10 N along +y
    [20.0, 10.0]
    """
    x_goal = check_vector(x_goal, 3, "x_goal")
    Kp, Kd = _gain(kp, "kp"), _gain(kd, "kd")
    D = check_gains(joint_damping, None, "joint_damping")
    if np.any(D < 0):
        raise ValueError(f"joint_damping: {joint_damping!r} must be non-negative (N m s/rad)")
    if posture is not None and not callable(posture):
        raise ValueError(f"posture: expected a function posture(q, qd, J), e.g. null_space_posture(...), "
                         f"got {posture!r}")

    def law(q, qd, x, xd, J):
        tau = J.T @ (Kp @ (x_goal - x) - Kd @ xd) + gravity(q) - D * qd
        return tau if posture is None else tau + posture(q, qd, J)

    return law


def closed_loop(robot: Robot, law: Callable, wall: Wall | None = None) -> Callable:
    """The torque callback of :func:`irb140.simulate.fixed_step` for a task-space law, with the wall's
    push on the tool added to the joints as J^T F when a wall is given (the plant's part:
    M qdd + C qd + G = tau + J^T F).

    Once per step the tool's x, xd = J qd and J are computed from the state and handed to the law;
    the wall's force is computed from the same state and held over the step with the law's torque
    (a 1 ms step samples a 2e4 N/m wall on a few kilograms at well under its period; the impact's
    peak still moves with the step, the steady force does not).

    Parameters
    ----------
    robot : Robot
        The arm (its kinematics: the law's and the wall's).
    law : callable
        ``law(q, qd, x, xd, J)`` -> torques, e.g. :func:`task_space_pd`.
    wall : Wall, optional
        The surface the tool meets.

    Returns
    -------
    callable
        ``torque(t, q, qd)``.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> robot = planar_2link()
    >>> loop = closed_loop(robot, lambda q, qd, x, xd, J: np.zeros(2), Wall([1.9, 0, 0], [-1, 0, 0], 1e3, 0.0))
    >>> loop(0.0, np.zeros(2), np.zeros(2)).round(6).tolist()  # 0.1 m into the wall, pushed back 100 N along -x
    [0.0, 0.0]
    >>> loop(0.0, np.array([0.0, 0.3]), np.zeros(2)).round(3).tolist()  # bent, 55 mm in: the push turns the joints
    [16.353, 16.353]
    """

    kinematics = tool_kinematics(robot)

    def torque(t, q, qd):
        x, J = kinematics(q)
        xd = J @ qd
        tau = law(q, qd, x, xd, J)
        return tau + J.T @ wall.force(x, xd) if wall is not None else tau

    return torque


def tool_motion(robot: Robot, q, qd) -> tuple[np.ndarray, np.ndarray]:
    """The tool's position and velocity along a run: x(q) and xd = J(q) qd, each (3, N).

    Parameters
    ----------
    robot : Robot
        The arm.
    q, qd : array_like
        Positions (rad) and rates (rad/s), (n, N).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        x (m) and xd (m/s), (3, N) each.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> x, xd = tool_motion(planar_2link(), np.zeros((2, 3)), np.ones((2, 3)))
    >>> x[:, 0].tolist(), xd[:, 0].tolist()
    ([2.0, 0.0, 0.0], [0.0, 3.0, 0.0])
    """
    q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
    if q.ndim != 2 or q.shape != qd.shape:
        raise ValueError(f"q, qd: expected two arrays of shape (n, N), got {q.shape} and {qd.shape}")
    kinematics = tool_kinematics(robot)
    x, xd = np.zeros((3, q.shape[1])), np.zeros((3, q.shape[1]))
    for k in range(q.shape[1]):
        x[:, k], J = kinematics(q[:, k])
        xd[:, k] = J @ qd[:, k]
    return x, xd


__all__ = ["closed_loop", "minimum_energy_rates", "null_space_posture", "null_space_projector", "operational_inertia",
           "positional_jacobian", "rest_pose", "series_force", "SINGULAR_CONDITION", "task_force", "task_space_pd",
           "tool_kinematics", "tool_motion", "tool_position", "Wall"]
