"""DH transforms and forward kinematics, symbolic and numeric from the same code.

The core functions work on plain nested lists of *scalars* and use only ``+``, ``-`` and ``*``,
so the same code runs on SymPy expressions, NumPy arrays (a trailing axis of samples), floats
and polynomial-ring elements. The caller supplies the cosine and sine of each joint angle.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np
import sympy as sp

from .robot import angle_cos_sin, barycentric_parameters, Robot

Scalar = Any  # a SymPy expression, a float, a NumPy array or a polynomial-ring element
Vector = list  # three scalars
Matrix3 = list  # three rows of three scalars


@dataclass(frozen=True)
class LinkConstants:
    """A link's constants in the arithmetic in use (float, SymPy number, ring element...).

    Parameters
    ----------
    a, d : scalar
        The DH lengths.
    cos_alpha, sin_alpha : scalar
        Those of the twist.
    cos_offset, sin_offset : scalar
        Those of the joint-angle offset.
    has_offset : bool
        False when the offset is exactly zero.
    mass : scalar
        The link's mass.
    com : list of 3 scalars
        Its centre of mass in the link frame.
    inertia : 3x3 nested list
        Its inertia about the centre of mass.
    first_moment : list of 3 scalars, optional
        h = m r (only for the barycentric RNEA; see :func:`link_constants`).
    origin_inertia : 3x3 nested list, optional
        The inertia about the frame origin (likewise).
    prismatic : bool
        The joint slides along z by q_i (its angle is the offset alone).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> numeric_constants(planar_2link())[1].mass
    1
    """

    a: Scalar
    d: Scalar
    cos_alpha: Scalar
    sin_alpha: Scalar
    cos_offset: Scalar
    sin_offset: Scalar
    has_offset: bool
    mass: Scalar
    com: Vector
    inertia: Matrix3
    first_moment: Vector | None = None
    origin_inertia: Matrix3 | None = None
    prismatic: bool = False


def link_constants(robot: Robot, convert: Callable[[sp.Expr], Scalar],
                   barycentric: bool = False) -> list[LinkConstants]:
    """Every link's constants, each exact value passed through ``convert``.

    Exact zeros stay int 0, so that no arithmetic is spent on them. With ``barycentric=True``
    the constants also carry h = m r and I_o (:func:`irb140.robot.barycentric_parameters`),
    expanded so that a robot written in symbols m_i, mx_i, ..., XX_i
    (:func:`irb140.robot.symbolic_robot`) gives polynomials in them.

    Parameters
    ----------
    robot : Robot
        The arm.
    convert : callable
        Exact value -> the arithmetic in use (``float``, a ring's constant, ...).
    barycentric : bool
        Also fill ``first_moment`` and ``origin_inertia``.

    Returns
    -------
    list of LinkConstants

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> link_constants(planar_2link(), float)[0].sin_alpha
    0
    """

    def conv(value: sp.Expr) -> Scalar:
        value = sp.expand(sp.sympify(value))
        return 0 if value == 0 else (1 if value == 1 else convert(value))

    def constants(link) -> LinkConstants:
        (cos_alpha, sin_alpha), (cos_offset, sin_offset) = angle_cos_sin(link.alpha), angle_cos_sin(link.theta_offset)
        extra = {}
        if barycentric:
            _, hx, hy, hz, xx, xy, xz, yy, yz, zz = (conv(x) for x in barycentric_parameters(link))
            extra = {"first_moment": [hx, hy, hz], "origin_inertia": [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]}
        return LinkConstants(
            a=conv(link.a), d=conv(link.d),
            cos_alpha=conv(cos_alpha), sin_alpha=conv(sin_alpha), cos_offset=conv(cos_offset), sin_offset=conv(sin_offset),
            has_offset=link.theta_offset != 0,
            prismatic=link.prismatic,
            mass=conv(link.mass),
            # the barycentric form does not need r and I_c (with symbolic parameters they are
            # rational functions, which a polynomial ring cannot hold)
            com=None if barycentric else [conv(x) for x in link.com],
            inertia=None if barycentric else [[conv(x) for x in row] for row in link.inertia],
            **extra,
        )

    return [constants(link) for link in robot.links]


def joint_trig(constants: Sequence[LinkConstants], cos_q: Sequence[Scalar], sin_q: Sequence[Scalar]):
    """cos and sin of each DH angle theta_i = q_i + offset_i, from cos q_i and sin q_i (a
    prismatic joint's angle is its offset alone, and its cos q_i, sin q_i are not used).

    Parameters
    ----------
    constants : sequence of LinkConstants
        The links' constants (their offsets).
    cos_q, sin_q : sequences of scalars
        cos q_i and sin q_i.

    Returns
    -------
    (list, list)
        cos theta_i and sin theta_i.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> joint_trig(numeric_constants(planar_2link()), [1.0, 0.0], [0.0, 1.0])
    ([1.0, 0.0], [0.0, 1.0])
    """
    cos_theta, sin_theta = [], []
    for link, c, s in zip(constants, cos_q, sin_q):
        if link.prismatic:
            c, s = link.cos_offset, link.sin_offset
        elif link.has_offset:
            c, s = c * link.cos_offset - s * link.sin_offset, s * link.cos_offset + c * link.sin_offset
        cos_theta.append(c)
        sin_theta.append(s)
    return cos_theta, sin_theta


def link_rotation(link: LinkConstants, c: Scalar, s: Scalar, convention: str) -> Matrix3:
    """The rotation of frame i in frame i-1, for a DH angle with cosine ``c`` and sine ``s``.

    Classic: Rz(theta) Rx(alpha); modified: Rx(alpha_{i-1}) Rz(theta).

    Parameters
    ----------
    link : LinkConstants
        The link (its twist).
    c, s : scalar
        cos theta_i and sin theta_i.
    convention : {"classic", "modified"}
        Which DH.

    Returns
    -------
    list of 3 lists
        The rotation matrix, row by row.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> link_rotation(numeric_constants(planar_2link())[0], 0.0, 1.0, "classic")
    [[0.0, -1.0, 0.0], [1.0, 0.0, -0.0], [0, 0, 1]]
    """
    ca, sa = link.cos_alpha, link.sin_alpha
    if convention == "classic":
        return [[c, -s * ca, s * sa], [s, c * ca, -c * sa], [0, sa, ca]]
    return [[c, -s, 0], [s * ca, c * ca, -sa], [s * sa, c * sa, ca]]


def link_translation(link: LinkConstants, c: Scalar, s: Scalar, convention: str, d: Scalar | None = None) -> Vector:
    """The origin of frame i in frame i-1.

    Classic: [a c, a s, d]; modified: [a_{i-1}, -sin(alpha_{i-1}) d, cos(alpha_{i-1}) d].

    Parameters
    ----------
    link : LinkConstants
        The link (its a, d and twist).
    c, s : scalar
        cos theta_i and sin theta_i.
    convention : {"classic", "modified"}
        Which DH.
    d : scalar, optional
        The offset to use instead of the link's own (a prismatic joint's d_i + q_i,
        :func:`joint_offsets`).

    Returns
    -------
    list of 3 scalars

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> link_translation(numeric_constants(planar_2link())[0], 0.0, 1.0, "classic")
    [0.0, 1.0, 0]
    """
    d = link.d if d is None else d
    if convention == "classic":
        return [link.a * c, link.a * s, d]
    return [link.a, -link.sin_alpha * d, link.cos_alpha * d]


def joint_offsets(constants: Sequence[LinkConstants], positions: Sequence[Scalar] | None) -> list[Scalar]:
    """Each link's DH offset d_i, plus q_i where the joint is prismatic.

    Parameters
    ----------
    constants : sequence of LinkConstants
        The links' constants.
    positions : sequence of scalars, optional
        q_i for every joint (only the prismatic ones' are used; None for a revolute robot).

    Returns
    -------
    list of scalars

    Raises
    ------
    ValueError
        When the robot has a prismatic joint and no positions are given.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> joint_offsets(numeric_constants(planar_2link()), None)
    [0, 0]
    """
    if positions is None:
        if any(link.prismatic for link in constants):
            raise ValueError("positions: a robot with prismatic joints needs the joint positions q (their d_i + q_i)")
        return [link.d for link in constants]
    return [link.d + x if link.prismatic else link.d for link, x in zip(constants, positions)]


def matvec(R: Matrix3, v: Vector) -> Vector:
    """R v for a 3x3 matrix and a 3-vector given as lists (any arithmetic).

    Parameters
    ----------
    R : 3x3 nested list
        The matrix.
    v : list of 3 scalars
        The vector.

    Returns
    -------
    list

    Examples
    --------
    >>> matvec([[0, 1, 0], [0, 0, 0], [0, 0, 0]], [1, 2, 3])
    [2, 0, 0]
    """
    return [R[r][0] * v[0] + R[r][1] * v[1] + R[r][2] * v[2] for r in range(3)]


def matTvec(R: Matrix3, v: Vector) -> Vector:
    """R^T v for a 3x3 matrix and a 3-vector given as lists (any arithmetic).

    Parameters
    ----------
    R : 3x3 nested list
        The matrix.
    v : list of 3 scalars
        The vector.

    Returns
    -------
    list

    Examples
    --------
    >>> matTvec([[0, 1, 0], [0, 0, 0], [0, 0, 0]], [1, 0, 0])
    [0, 1, 0]
    """
    return [R[0][r] * v[0] + R[1][r] * v[1] + R[2][r] * v[2] for r in range(3)]


def matmul(A: Matrix3, B: Matrix3) -> Matrix3:
    """The product A B of 3x3 matrices given as nested lists (any arithmetic).

    Parameters
    ----------
    A, B : 3x3 nested lists
        The matrices.

    Returns
    -------
    list of 3 lists

    Examples
    --------
    >>> matmul([[1, 0, 0], [0, 1, 0], [0, 0, 1]], [[0, 1, 0], [1, 0, 0], [0, 0, 1]])
    [[0, 1, 0], [1, 0, 0], [0, 0, 1]]
    """
    return [[sum(A[r][k] * B[k][c] for k in range(3)) for c in range(3)] for r in range(3)]


def cross(u: Vector, v: Vector) -> Vector:
    """The cross product u x v of 3-vectors given as lists of scalars (any arithmetic).

    Parameters
    ----------
    u, v : lists of 3 scalars
        The vectors.

    Returns
    -------
    list

    Examples
    --------
    >>> cross([1, 0, 0], [0, 1, 0])
    [0, 0, 1]
    """
    return [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]


def add(*vectors: Vector) -> Vector:
    """The sum of 3-vectors given as lists of scalars (any arithmetic: float, SymPy, ring element).

    Parameters
    ----------
    *vectors : lists of 3 scalars
        The vectors.

    Returns
    -------
    list

    Examples
    --------
    >>> add([1, 2, 3], [1, 1, 1], [0, 0, 1])
    [2, 3, 5]
    """
    return [sum(components) for components in zip(*vectors)]


def frame_chain(robot: Robot, constants: Sequence[LinkConstants], cos_q, sin_q, positions=None):
    """Rotations and origins of frames 0..n in the base frame, as nested lists of scalars.

    The loop the numeric, symbolic and ring routes share (eq. 1, composed link by link).

    Parameters
    ----------
    robot : Robot
        The arm (for its convention).
    constants : sequence of LinkConstants
        The links' constants in the arithmetic in use.
    cos_q, sin_q : sequences of scalars
        cos q_i and sin q_i.
    positions : sequence of scalars, optional
        q_i itself, for prismatic joints (:func:`joint_offsets`).

    Returns
    -------
    (list, list)
        The rotations R_0i and the origins o_i, i = 0..n.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> robot = planar_2link()
    >>> rotations, origins = frame_chain(robot, numeric_constants(robot), [1.0, 1.0], [0.0, 0.0])
    >>> origins[-1]
    [2.0, 0.0, 0.0]
    """
    cos_theta, sin_theta = joint_trig(constants, cos_q, sin_q)
    rotations = [[[1, 0, 0], [0, 1, 0], [0, 0, 1]]]
    origins = [[0, 0, 0]]
    for link, c, s, d in zip(constants, cos_theta, sin_theta, joint_offsets(constants, positions)):
        R, p = link_rotation(link, c, s, robot.convention), link_translation(link, c, s, robot.convention, d)
        origins.append(add(origins[-1], matvec(rotations[-1], p)))
        rotations.append(matmul(rotations[-1], R))
    return rotations, origins


def dh_transform(a, d, alpha, theta, convention: str = "classic") -> sp.Matrix:
    """The 4x4 homogeneous DH transform T_{i-1,i} (SymPy) of one row.

    Classic: Rz(theta) Tz(d) Tx(a) Rx(alpha); modified: Rx(alpha) Tx(a) Rz(theta) Tz(d).

    Parameters
    ----------
    a, d, alpha, theta : number or sympy.Expr
        The row's link length, offset, twist and joint angle.
    convention : {"classic", "modified"}
        Which DH.

    Returns
    -------
    sympy.Matrix

    Examples
    --------
    >>> dh_transform(1, 0, 0, sp.Symbol("q"))[:2, 3].T
    Matrix([[cos(q), sin(q)]])
    """
    a, d, alpha, theta = (sp.sympify(x) for x in (a, d, alpha, theta))
    link = LinkConstants(a, d, sp.cos(alpha), sp.sin(alpha), 1, 0, False, 0, [0, 0, 0], [[0] * 3] * 3)
    R = link_rotation(link, sp.cos(theta), sp.sin(theta), convention)
    p = link_translation(link, sp.cos(theta), sp.sin(theta), convention)
    return sp.Matrix([[*R[0], p[0]], [*R[1], p[1]], [*R[2], p[2]], [0, 0, 0, 1]])


def forward_kinematics_symbolic(robot: Robot, q: Sequence[sp.Symbol]) -> list[sp.Matrix]:
    """The frames T_0i, i = 0..n, as SymPy 4x4 matrices in the joint symbols.

    Parameters
    ----------
    robot : Robot
        The arm.
    q : sequence of sympy.Symbol
        One symbol per joint.

    Returns
    -------
    list of sympy.Matrix
        n + 1 transforms, the base frame first.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> frames = forward_kinematics_symbolic(planar_2link(), sp.symbols("q1 q2"))
    >>> sp.simplify(frames[2][0, 3])
    cos(q1) + cos(q1 + q2)
    """
    constants = link_constants(robot, lambda x: x)
    rotations, origins = frame_chain(robot, constants, [sp.cos(x) for x in q], [sp.sin(x) for x in q], list(q))
    return [
        sp.Matrix([[*R[0], p[0]], [*R[1], p[1]], [*R[2], p[2]], [0, 0, 0, 1]])
        for R, p in zip(rotations, origins)
    ]


def numeric_constants(robot: Robot) -> list[LinkConstants]:
    """The link constants as floats (exact zeros of cos(pi/2) and the like stay exactly zero).

    Parameters
    ----------
    robot : Robot
        The arm.

    Returns
    -------
    list of LinkConstants

    Examples
    --------
    >>> from irb140.arms import datasheet
    >>> numeric_constants(datasheet())[0].cos_alpha
    0
    """
    return link_constants(robot, float)


def kinematic_constants(robot: Robot) -> list[LinkConstants]:
    """The link constants the frames need, as floats: the lengths and angles must be numbers; the
    inertial parameters, on which no frame depends, may be symbols (:func:`irb140.robot.symbolic_robot`)
    and are NaN here.

    Parameters
    ----------
    robot : Robot
        The arm.

    Returns
    -------
    list of LinkConstants

    Raises
    ------
    ValueError
        Naming the symbols, when a length or an angle is one.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.robot import symbolic_robot
    >>> constants = kinematic_constants(symbolic_robot(planar_2link()))
    >>> constants[0].a, bool(np.isnan(constants[0].mass))  # an exact 1 stays the integer 1
    (1, True)
    """
    geometry = sorted({symbol.name for link in robot.links for value in (link.a, link.d, link.alpha, link.theta_offset)
                       for symbol in sp.sympify(value).free_symbols})
    if geometry:
        raise ValueError(f"robot {robot.name!r}: its lengths or angles {', '.join(geometry[:6])} are symbols; frames and "
                         "Jacobians are numeric: substitute numbers first (robot.subs({symbol: value}))")
    return link_constants(robot, lambda value: float(value) if value.is_number else np.nan)


def forward_kinematics(robot: Robot, q: Any) -> np.ndarray:
    """The pose of every frame, T_0i for i = 0..n (eq. 14's rotations and origins), numeric.

    The inertial parameters do not enter: a robot with symbols for them is fine, one with symbolic
    lengths or angles is refused (:func:`kinematic_constants`).

    Parameters
    ----------
    robot : Robot
    q : array_like, shape (n,) or (n, N)
        Joint angles (rad): one pose, or N poses along the last axis.

    Returns
    -------
    numpy.ndarray, shape (n+1, 4, 4) or (n+1, 4, 4, N)
        Frame 0 is the base, frame n the flange (classic DH) or the last joint (modified DH).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> forward_kinematics(planar_2link(), [0, 0])[-1][:3, 3]
    array([2., 0., 0.])
    """
    q = check_joint_array(q, robot.dof, "q")
    rotations, origins = frame_chain(robot, kinematic_constants(robot), list(np.cos(q)), list(np.sin(q)), list(q))
    shape = q.shape[1:]
    out = np.zeros((robot.dof + 1, 4, 4) + shape)
    for k, (R, p) in enumerate(zip(rotations, origins)):
        for r in range(3):
            for c in range(3):
                out[k, r, c] = R[r][c]
            out[k, r, 3] = p[r]
        out[k, 3, 3] = 1.0
    return out


def centres_of_mass(robot: Robot, q: Any) -> np.ndarray:
    """Every link's centre of mass in the base frame, p_ci = o_i + R_i r_ci (r_ci in frame i).

    Parameters
    ----------
    robot : Robot
        The arm.
    q : array_like
        Joint angles (rad), shape (n,) or (n, N).

    Returns
    -------
    numpy.ndarray
        Shape (n, 3) or (n, 3, N) (m).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> centres_of_mass(planar_2link(), [0, 0]).round(3).tolist()
    [[0.5, 0.0, 0.0], [1.5, 0.0, 0.0]]
    """
    links, _ = robot.numeric()
    frames = forward_kinematics(robot, q)
    return np.array([frames[i + 1][:3, 3] + np.einsum("ij...,j->i...", frames[i + 1][:3, :3], link.com)
                     for i, link in enumerate(links)])


def geometric_jacobian(robot: Robot, q: Any, frame: int | None = None) -> np.ndarray:
    """The geometric Jacobian J(q) (6 x n) of the last frame's origin (the flange, classic DH), or of
    frame ``frame``'s origin (joints beyond it: zero columns).

    Rows 0-2 are its linear velocity, rows 3-5 the angular velocity, both in the base frame.
    Column j is (z_j x (p - o_j), z_j) for joint j's axis z_j through o_j. It depends on the geometry
    only: a robot with symbolic inertial parameters has the same Jacobian as with numbers; symbolic
    lengths or angles are refused, naming them.

    Parameters
    ----------
    robot : Robot
        The arm.
    q : array_like
        One pose (rad), shape (n,).
    frame : int, optional
        Which frame's origin (0..n); n, the flange, by default.

    Returns
    -------
    numpy.ndarray
        Shape (6, n).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> geometric_jacobian(planar_2link(), [0, 0])[:2]
    array([[0., 0.],
           [2., 1.]])
    """
    q = check_joint_array(q, robot.dof, "q")
    if q.ndim != 1:
        raise ValueError(f"q: one pose, shape ({robot.dof},), got {q.shape}")
    frame = robot.dof if frame is None else frame
    if not 0 <= frame <= robot.dof:
        raise ValueError(f"frame: expected 0..{robot.dof}, got {frame}")
    frames = forward_kinematics(robot, q)
    tip = frames[frame][:3, 3]
    J = np.zeros((6, robot.dof))
    for j in range(frame):
        axis_frame = frames[robot.axis_frame(j + 1)]
        axis, point = axis_frame[:3, 2], axis_frame[:3, 3]
        if robot.links[j].prismatic:  # a slide moves the tip along its axis and turns nothing
            J[:3, j] = axis
        else:
            J[:3, j] = np.cross(axis, tip - point)
            J[3:, j] = axis
    return J


def wrench_torques(robot: Robot, q: Any, force: Any, moment: Any = (0.0, 0.0, 0.0)) -> np.ndarray:
    """The joint torques with which the arm exerts a force and a moment at the flange.

    Both in the base frame, on what the arm holds or pushes: tau = J^T [force; moment] (statics,
    by virtual work). To hold a load of mass m still, the arm exerts F = -m g (up, against
    gravity g): ``wrench_torques(robot, q, -m * g)``, which is exactly what the load adds to G(q).

    Parameters
    ----------
    robot : Robot
        The arm.
    q : array_like
        One pose (rad), shape (n,).
    force : 3-vector
        The force (N).
    moment : 3-vector
        The moment (N m).

    Returns
    -------
    numpy.ndarray
        Shape (n,) (N m).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> wrench_torques(planar_2link(), [0, 0], [0, -10, 0]).tolist()
    [-20.0, -10.0]
    """
    force, moment = check_vector(force, 3, "force"), check_vector(moment, 3, "moment")
    return geometric_jacobian(robot, q).T @ np.concatenate([force, moment])


def check_vector(values: Any, length: int, name: str) -> np.ndarray:
    """A vector checked: ``length`` real, finite floats.

    Parameters
    ----------
    values : array_like
        The vector.
    length : int
        How many entries it must have.
    name : str
        The argument named in the error.

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    ValueError
        Naming ``name``, for text, booleans, complex numbers, NaN, infinity or another shape.

    Examples
    --------
    >>> check_vector([0, 0, -9.81], 3, "gravity").tolist()
    [0.0, 0.0, -9.81]
    """
    raw = np.asarray(values, dtype=object) if not isinstance(values, np.ndarray) else values
    if raw.shape != (length,):
        raise ValueError(f"{name}: expected {length} numbers, got shape {raw.shape}; e.g. {name}=[0, 0, -50]")
    items = raw.tolist()
    if any(isinstance(x, (bool, np.bool_, str, bytes, complex, np.complexfloating)) or
           not isinstance(x, (int, float, np.integer, np.floating)) for x in items):
        raise ValueError(f"{name}: expected real numbers, got {items!r}")
    vector = np.array(items, dtype=float)
    if not np.all(np.isfinite(vector)):
        raise ValueError(f"{name}: {vector.tolist()} holds NaN or infinity; give finite values")
    return vector


def check_joint_array(values: Any, dof: int, name: str) -> np.ndarray:
    """Joint values checked: a float array of shape (dof,) or (dof, N).

    Parameters
    ----------
    values : array_like
        One value per joint, or one row per joint of N samples.
    dof : int
        The number of joints.
    name : str
        The argument named in the error (``"q"``, ``"qd"``, ...).

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    ValueError
        Naming ``name``, for another shape, text, complex numbers, NaN or infinity.

    Examples
    --------
    >>> check_joint_array([1, 2], 2, "q").tolist()
    [1.0, 2.0]
    >>> check_joint_array([1, 2, 3], 2, "q")
    Traceback (most recent call last):
    ...
    ValueError: q: expected shape (2,) or (2, samples), got (3,); one row per joint, samples along the last axis
    """
    if np.ma.is_masked(values):  # np.asarray would use the masked values as if they were measured
        raise ValueError(f"{name}: a masked array with masked entries; fill them (values.filled(x)) "
                         "or pass only the samples you have")
    try:
        raw = np.asarray(values)
        complex_values = np.iscomplexobj(raw)
        array = None if complex_values else raw.astype(float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected numbers, got {values!r}") from None
    if complex_values:  # a cast would drop the imaginary part with only a warning
        raise ValueError(f"{name}: complex values are not joint angles or rates; give real numbers")
    if array.ndim not in (1, 2) or array.shape[0] != dof:
        raise ValueError(
            f"{name}: expected shape ({dof},) or ({dof}, samples), got {array.shape}; "
            "one row per joint, samples along the last axis"
        )
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: contains NaN or infinity")
    return array


def check_joint_state(dof: int, q: Any, qd: Any, qdd: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A joint state checked by :func:`check_joint_array`, its three parts sharing one shape.

    Parameters
    ----------
    dof : int
        The number of joints.
    q, qd, qdd : array_like
        Positions (rad), velocities (rad/s), accelerations (rad/s^2).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray, numpy.ndarray)

    Raises
    ------
    ValueError
        Naming the argument that is wrong, or the shapes that differ.

    Examples
    --------
    >>> [part.shape for part in check_joint_state(2, [0, 0], [0, 0], [0, 0])]
    [(2,), (2,), (2,)]
    """
    q, qd, qdd = (check_joint_array(a, dof, name) for a, name in ((q, "q"), (qd, "qd"), (qdd, "qdd")))
    if not (q.shape == qd.shape == qdd.shape):
        raise ValueError(f"q, qd, qdd: shapes differ ({q.shape}, {qd.shape}, {qdd.shape}); give equal shapes")
    return q, qd, qdd


def real_array(values: Any, name: str, wanted: str = "real numbers") -> np.ndarray:
    """``values`` as a float array of real numbers, of any shape; text, None, booleans and complex
    numbers are refused (a cast would read "400" as 400 and drop an imaginary part with only a warning).

    Parameters
    ----------
    values : array_like
        The numbers.
    name : str
        The argument named in the error.
    wanted : str
        What the argument should be, for the error.

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    ValueError
        Naming ``name`` and ``wanted``.

    Examples
    --------
    >>> real_array([1, 2.5], "kp").tolist()
    [1.0, 2.5]
    >>> real_array(1 + 2j, "kp")
    Traceback (most recent call last):
    ...
    ValueError: kp: (1+2j) is complex; give real numbers
    """
    def refused(before: str, after: str = "") -> ValueError:
        shown = " ".join(repr(values).split())  # on one line, and short
        return ValueError(f"{name}: {before}{shown if len(shown) <= 60 else shown[:57] + '...'}{after}")

    if np.ma.is_masked(values):  # np.asarray would use the masked values
        raise refused("a masked array with masked entries, ", f"; give {wanted}")
    try:
        raw = np.asarray(values)
    except ValueError:  # ragged nesting
        raise refused(f"expected {wanted}, got ") from None
    items = raw.ravel().tolist() if raw.dtype.kind == "O" else []
    if raw.dtype.kind == "c" or any(isinstance(x, (complex, np.complexfloating)) for x in items):
        raise refused("", f" is complex; give {wanted}")
    if raw.dtype.kind not in "iufO" or any(x is None or isinstance(x, (bool, np.bool_, str, bytes)) for x in items):
        raise refused(f"expected {wanted}, got ")  # None would become NaN, True 1
    try:
        return raw.astype(float)
    except (TypeError, ValueError):  # a symbol, any other object
        raise refused(f"expected {wanted}, got ") from None


def check_gains(values: Any, dof: int | None, name: str) -> float | np.ndarray:
    """A control law's gain checked once: one real, finite number for every joint, or one per joint.

    Signs are the law's business (a negative gain is a law that diverges, which the simulation
    reports); what is checked is that the gain is a gain at all.

    Parameters
    ----------
    values : number or array_like
        The gain.
    dof : int or None
        The number of joints (None: any number of them).
    name : str
        The gain named in the error (``"kp"``, ``"kd"``, ...).

    Returns
    -------
    float or numpy.ndarray
        The number, or the array of one per joint.

    Raises
    ------
    ValueError
        Naming ``name``, for text, None, booleans, complex numbers, another count, NaN or infinity.

    Examples
    --------
    >>> check_gains(400, 6, "kp")
    400.0
    >>> check_gains([1, 2, 3], 6, "kp")
    Traceback (most recent call last):
    ...
    ValueError: kp: expected a number or 6 numbers, got 3
    """
    wanted = f"a number or {dof} numbers" if dof is not None else "a number or one per joint"
    gains = real_array(values, name, wanted)
    if gains.ndim > 1 or (gains.ndim == 1 and dof is not None and gains.size != dof):
        raise ValueError(f"{name}: expected {wanted}, got {gains.size if gains.ndim == 1 else f'shape {gains.shape}'}")
    if not np.all(np.isfinite(gains)):
        raise ValueError(f"{name}: {gains.tolist()} holds NaN or infinity; give finite gains")
    return float(gains) if gains.ndim == 0 else gains

__all__ = [
    "add", "centres_of_mass", "check_gains", "check_joint_array", "check_joint_state", "check_vector", "cross",
    "dh_transform", "forward_kinematics", "forward_kinematics_symbolic", "frame_chain", "geometric_jacobian",
    "joint_offsets", "joint_trig", "kinematic_constants", "link_constants", "link_rotation", "link_translation",
    "LinkConstants", "matmul", "Matrix3", "matTvec", "matvec", "numeric_constants", "real_array", "Scalar", "Vector",
    "wrench_torques",
]
