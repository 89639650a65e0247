"""The dynamics as tau = Y(q, qd, qdd) pi: linear in the inertial parameters (beyond the paper).

For each link the RNEA needs only ten numbers, the *barycentric* inertial parameters
pi_i = (m, m r_x, m r_y, m r_z, XX, XY, XZ, YY, YZ, ZZ) (mass, first moment, inertia about the
link frame's origin), and it is linear in them (``irb140.rnea._link_wrench``). Running it in the
canonical polynomial ring with these as extra variables (:func:`irb140.robot.symbolic_robot`)
gives tau_i as a polynomial of degree one in pi, so the regressor is its derivative,
Y_ij = d tau_i / d pi_j: a polynomial in cos q, sin q, qd, qdd (and symbolic lengths, if any).

The regressor is what parameter identification fits to measured torques, and its rank tells how
many combinations of the 10 n parameters the torques can reveal at all (the *base parameters*).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np
import sympy as sp

from .rnea import rnea_generic, rnea_in_ring
from .symbols import joint_symbols
from .drives import check_drive_train, drive_symbols, DriveTrain, friction_columns
from .kinematics import check_joint_state, LinkConstants, numeric_constants
from .robot import exact, inertial_symbols, Robot, symbolic_robot


@dataclass(frozen=True)
class Regressor:
    """Y(q, qd, qdd) (n x p) with tau = Y pi, and the parameters pi (p symbols, link by link).

    The inertial entries are kept as canonical polynomials (``polynomials[i][j]``, plain terms);
    :attr:`Y`, the SymPy matrix, is built on first use, since that conversion costs some twenty
    times the derivation itself. :meth:`depends_on` answers structural questions without it.
    With drives (``coulomb_scale`` set), the parameters end with each joint's Ia, Fv, Fc
    (:func:`irb140.drives.drive_symbols`) and Y with their columns qdd_i, qd_i, tanh(qd_i / v_s).
    Build one with :func:`regressor`.

    Parameters
    ----------
    robot : Robot
        The symbolic robot it was derived from.
    parameters : tuple of sympy.Symbol
        pi, in column order.
    q, qd, qdd : tuple of sympy.Symbol
        The joint symbols.
    polynomials : tuple of tuples of lists
        The canonical terms of each entry Y[i][j].
    coulomb_scale : float, optional
        v_s of the drives' Coulomb columns; None without drives.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> regressor(planar_2link()).parameters[:3]
    (m1, mx1, my1)
    """

    robot: Robot
    parameters: tuple[sp.Symbol, ...]
    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    qdd: tuple[sp.Symbol, ...]
    polynomials: tuple[tuple[list, ...], ...] = field(repr=False, compare=False)
    coulomb_scale: float | None = None

    @property
    def shape(self) -> tuple[int, int]:
        return (len(self.polynomials), len(self.parameters))

    def depends_on(self, row: int) -> list[sp.Symbol]:
        """The parameters that torque ``row`` (0-based) depends on: its non-zero entries of Y."""
        inertial = [p for p, terms in zip(self.parameters, self.polynomials[row]) if terms]
        return inertial + (list(drive_symbols(row + 1)) if self.coulomb_scale is not None else [])

    @cached_property
    def Y(self) -> sp.Matrix:
        """The regressor as a SymPy matrix in ``q``, ``qd``, ``qdd`` (built once, on first use)."""
        trig = self.robot.ring()
        inertial = sp.Matrix([[trig.to_expr(trig.from_terms(terms), self.q, self.qd, self.qdd) for terms in row]
                              for row in self.polynomials])
        if self.coulomb_scale is None:
            return inertial
        n, scale = self.robot.dof, exact(self.coulomb_scale, "drives coulomb_scale")
        drive = sp.zeros(n, 3 * n)
        for i in range(n):
            drive[i, 3 * i:3 * i + 3] = sp.Matrix([friction_columns(scale, self.qd[i], self.qdd[i], sp.tanh)])
        return inertial.row_join(drive)


def regressor(robot: Robot, drives: DriveTrain | None = None) -> Regressor:
    """The regressor Y with tau = Y(q, qd, qdd) pi, from the canonical RNEA (eqs. 14-22, barycentric form).

    ``robot`` is either numeric (its geometry is kept and its inertial parameters become the
    symbols of :func:`irb140.robot.inertial_symbols`) or already symbolic
    (:func:`irb140.robot.symbolic_robot`, lengths may be symbols too).

    Parameters
    ----------
    robot : Robot
        The arm, numeric or symbolic.
    drives : DriveTrain, optional
        Beyond the paper; only its Coulomb velocity scale is used. The drive parameters follow
        as 3 n more columns, as in :func:`numeric_regressor`: their values are
        :func:`drive_parameters` and are what identification estimates.

    Returns
    -------
    Regressor

    Raises
    ------
    ValueError
        If the torques are not linear in the inertial symbols, e.g. for a robot written with
        symbols for the mass and the centre of mass separately (use :func:`symbolic_robot`).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> Y = regressor(planar_2link())
    >>> Y.shape
    (2, 20)
    >>> [str(p) for p in Y.depends_on(1)]
    ['m2', 'mx2', 'my2', 'ZZ2']
    >>> from irb140.drives import drive_train
    >>> [str(p) for p in regressor(planar_2link(), drives=drive_train(2)).depends_on(1)]
    ['m2', 'mx2', 'my2', 'ZZ2', 'Ia2', 'Fv2', 'Fc2']
    """
    if not robot.is_symbolic:
        robot = symbolic_robot(robot)
    n = robot.dof
    present = set(robot.parameter_symbols())
    parameters = tuple(p for i in range(1, n + 1) for p in inertial_symbols(i) if p in present)
    if not parameters:
        raise ValueError(f"robot {robot.name!r}: no inertial symbols m1, mx1, ..., ZZ1; build it with "
                         "irb140.robot.symbolic_robot")
    trig = robot.ring()
    tau = rnea_in_ring(trig, robot, trig.qd, trig.qdd, list(robot.gravity))
    position = {p: trig.parameters.index(p) for p in parameters}
    columns = [4 * n + position[p] for p in parameters]
    for i, poly in enumerate(tau):
        for monomial, _ in trig.terms(poly):
            degree = sum(monomial[k] for k in columns)
            if degree != 1:
                raise ValueError(f"tau_{i + 1} has a term of degree {degree} in the inertial parameters; "
                                 "the robot must be written in the barycentric symbols of symbolic_robot")
    q, qd, qdd = joint_symbols(n)
    polynomials = tuple(tuple(trig.to_terms(trig.derivative(poly, column)) for column in columns) for poly in tau)
    if drives is None:
        return Regressor(robot, parameters, q, qd, qdd, polynomials)
    check_drive_train(drives, n, "robot")
    parameters += tuple(symbol for joint in range(1, n + 1) for symbol in drive_symbols(joint))
    return Regressor(robot, parameters, q, qd, qdd, polynomials, coulomb_scale=drives.coulomb_scale)


def numeric_regressor(robot: Robot, q, qd, qdd, drives: DriveTrain | None = None) -> np.ndarray:
    """Y(q, qd, qdd) as numbers, without any symbolic work: column j is the RNEA's tau with pi = e_j.

    Since tau is linear in pi, running the barycentric RNEA with one parameter set to 1 and the
    other 10 n - 1 to 0 gives one column of Y (an independent route to :func:`regressor`). With
    ``drives`` (beyond the paper) three columns per joint follow: its reflected rotor inertia
    N^2 I_m, viscous F_v and Coulomb F_c friction (qdd_i, qd_i, tanh(qd_i / v_s) in row i;
    :func:`drive_parameters` gives their values), so that Y pi equals
    ``rnea(robot, q, qd, qdd, drives=drives)``.

    Parameters
    ----------
    robot : Robot
        Supplies the geometry.
    q, qd, qdd : array_like
        Joint state, each (n,) or (n, N).
    drives : DriveTrain, optional
        Add the drive columns.

    Returns
    -------
    numpy.ndarray
        Shape (n, 10 n) or (n, 10 n, N) (plus 3 n columns with drives), columns in the order of
        ``regressor(robot).parameters``.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.identification import true_parameters
    >>> from irb140.rnea import rnea
    >>> robot, q = planar_2link(), [0.3, -0.5]
    >>> Y = numeric_regressor(robot, q, [1.0, 2.0], [0.5, 0.0])
    >>> bool(np.allclose(Y @ true_parameters(robot), rnea(robot, q, [1.0, 2.0], [0.5, 0.0])))
    True
    """
    n = robot.dof
    q, qd, qdd = check_joint_state(n, q, qd, qdd)
    geometry = numeric_constants(robot)
    _, gravity = robot.numeric()
    cos_q, sin_q = list(np.cos(q)), list(np.sin(q))
    columns = []
    for link_index in range(n):
        for k in range(10):
            unit = [0.0] * 10
            unit[k] = 1.0
            constants = [_with_parameters(c, unit if i == link_index else [0.0] * 10) for i, c in enumerate(geometry)]
            tau = rnea_generic(robot, constants, cos_q, sin_q, list(qd), list(qdd), list(gravity), positions=list(q))
            columns.append([np.broadcast_to(t, q.shape[1:]) for t in tau])
    if drives is not None:
        check_drive_train(drives, n, "robot")
        for joint in range(n):
            for value in friction_columns(drives.coulomb_scale, qd[joint], qdd[joint]):
                column = [np.zeros(q.shape[1:]) for _ in range(n)]
                column[joint] = np.broadcast_to(value, q.shape[1:])
                columns.append(column)
    return np.moveaxis(np.array(columns, dtype=float), 0, 1)


def drive_parameters(drives: DriveTrain) -> np.ndarray:
    """The drive parameters in the order of :func:`numeric_regressor`'s drive columns.

    Parameters
    ----------
    drives : DriveTrain
        One drive per joint.

    Returns
    -------
    numpy.ndarray
        (N^2 I_m, F_v, F_c) for joint 1, then joint 2, ...

    Examples
    --------
    >>> from irb140.drives import drive_train
    >>> drive_parameters(drive_train(2, viscous=0.5)).tolist()
    [0.0, 0.5, 0.0, 0.0, 0.5, 0.0]
    """
    return np.array([value for d in drives.drives for value in (d.reflected_inertia, d.viscous, d.coulomb)])


def _with_parameters(constants: LinkConstants, pi) -> LinkConstants:
    """A link's geometry with the barycentric parameters ``pi`` (m, mx, my, mz, XX, XY, XZ, YY, YZ, ZZ)."""
    m, hx, hy, hz, xx, xy, xz, yy, yz, zz = pi
    return replace(constants, mass=m, first_moment=[hx, hy, hz],
                   origin_inertia=[[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def base_parameter_count(robot: Robot, samples: int = 100, seed: int = 0) -> dict:
    """How many parameter combinations the torques reveal: the rank of Y stacked over random states.

    Joint angles, rates and accelerations are drawn uniformly from [-pi, pi], [-2, 2] rad/s and
    [-5, 5] rad/s^2.

    Parameters
    ----------
    robot : Robot
        The arm.
    samples : int
        How many random states are stacked.
    seed : int
        The random seed.

    Returns
    -------
    dict
        ``parameters`` (10 n), ``rank`` (the number of *base parameters*) and ``zero_columns``,
        the parameters whose column of Y is zero at every state (they never affect tau).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> counts = base_parameter_count(planar_2link(), samples=20)
    >>> counts["parameters"], counts["rank"], len(counts["zero_columns"])
    (20, 6, 12)
    """
    n = robot.dof
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (n, samples))
    qd = rng.uniform(-2, 2, (n, samples))
    qdd = rng.uniform(-5, 5, (n, samples))
    Y = numeric_regressor(robot, q, qd, qdd)  # (n, p, samples)
    stacked = np.moveaxis(Y, 2, 0).reshape(n * samples, Y.shape[1])
    singular = np.linalg.svd(stacked, compute_uv=False)
    rank = int(np.sum(singular > singular[0] * 1e-10))
    names = [str(p) for i in range(1, n + 1) for p in inertial_symbols(i)]
    zero = [names[j] for j in range(Y.shape[1]) if not np.any(stacked[:, j])]
    return {"parameters": int(Y.shape[1]), "rank": rank, "zero_columns": zero}


__all__ = ["Regressor", "base_parameter_count", "drive_parameters", "numeric_regressor", "regressor"]
