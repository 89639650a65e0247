"""The robot as a value: DH rows, masses, centres of mass, inertias, gravity and joint limits, validated.

A :class:`Robot` is a frozen value (the arms themselves, the paper's and the published sets, are in
:mod:`irb140.arms`). Every parameter is kept *exact* (``0.352`` becomes
``44/125``, ``pi/2`` stays ``pi/2``) so that the symbolic derivation works in exact arithmetic;
:meth:`Robot.numeric` gives the same numbers as floats for numeric work.

Two DH conventions are supported (the ``convention`` field):

``"classic"`` (standard DH, Table I of the paper, the default)
    row i = (a_i, d_i, alpha_i, theta_i offset); ``T_{i-1,i} = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``.
    Joint i turns about z_{i-1}; frame i sits at the distal end of link i.

``"modified"`` (Craig's DH)
    row i = (a_{i-1}, d_i, alpha_{i-1}, theta_i offset); ``T_{i-1,i} = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)``.
    Joint i turns about z_i; frame i sits on joint i, at the proximal end of link i.

In both, link i's centre of mass and inertia (about the centre of mass) are given in frame i.
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass, field, replace
from typing import Any, Iterable, Sequence

import numpy as np
import sympy as sp

from .ring import TrigRing

CONVENTIONS = ("classic", "modified")
JOINT_TYPES = ("revolute", "prismatic")


# Text that is read as a number: an integer, a decimal (exponent allowed), a fraction p/q, or a
# multiple or fraction of pi ("pi/2", "-pi", "3*pi/4", "0.5*pi"). Nothing else: text never reaches
# sympify, which would evaluate it as Python.
_NUMBER = r"(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?"
_NUMBER_TEXT = re.compile(rf"^\s*([+-]?)\s*({_NUMBER})\s*(?:/\s*(\d+)\s*)?$")
_PI_TEXT = re.compile(rf"^\s*([+-]?)\s*(?:({_NUMBER})\s*\*?\s*)?pi\s*(?:/\s*(\d+)\s*)?$")
_MAX_DIGITS = 64  # a parameter needs no more; longer text is a mistake (or an attack on int())


def parse_number(text: str, where: str) -> sp.Expr:
    """The exact number a parameter's text stands for.

    Integers, decimals, ``p/q`` and multiples or fractions of ``pi`` are read; nothing else is
    (the text never reaches ``sympify``).

    Parameters
    ----------
    text : str
        The number as typed.
    where : str
        The field named in the error.

    Returns
    -------
    sympy.Expr

    Raises
    ------
    ValueError
        Naming ``where`` for anything that is not such a number.

    Examples
    --------
    >>> parse_number("-3*pi/4", "alpha"), parse_number("0.352", "d"), parse_number("1/3", "m")
    (-3*pi/4, 44/125, 1/3)
    """
    stripped = text.strip()
    if len(stripped) > _MAX_DIGITS:
        raise ValueError(f"{where}: cannot read {text[:40]!r}... as a number ({len(stripped)} characters is too "
                         f"long for one; at most {_MAX_DIGITS})")
    for pattern, factor in ((_NUMBER_TEXT, sp.Integer(1)), (_PI_TEXT, sp.pi)):
        match = pattern.match(stripped)
        if match:
            sign, number, denominator = match.groups()
            exponent = re.search(r"[eE]([+-]?\d+)$", number or "")
            if exponent and abs(int(exponent.group(1))) > 300:  # beyond any float: a typo, or a trap
                raise ValueError(f"{where}: {text!r} is out of range for a parameter (|exponent| > 300)")
            value = sp.Rational(number) if number else sp.Integer(1)
            if denominator is not None:
                if int(denominator) == 0:
                    raise ValueError(f"{where}: {text!r} divides by zero")
                value /= int(denominator)
            return (-value if sign == "-" else value) * factor
    raise ValueError(f"{where}: cannot read {text!r} as a number; write an integer, a decimal, a fraction "
                     "p/q or a multiple of pi (e.g. '0.352', '1/3', '-pi/2'); for a symbolic parameter pass "
                     "a SymPy Symbol")


def check_real(value: Any, where: str):
    """A plain real number, or an error naming where it came from.

    Parameters
    ----------
    value : any
        The value to check: an int or a float (NumPy's too) passes.
    where : str
        The field named in the error.

    Returns
    -------
    int or float
        ``value`` itself.

    Raises
    ------
    ValueError
        For booleans, text, complex numbers, None and anything else that is not a real number.

    Examples
    --------
    >>> check_real(2.5, "friction")
    2.5
    >>> check_real("2.5", "friction")
    Traceback (most recent call last):
    ...
    ValueError: friction: expected a number, got '2.5'
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{where}: expected a number, got {value!r}")
    return value


def whole_number(value: Any, where: str, minimum: int = 1, of: str = "") -> int:
    """A count checked: an int of at least ``minimum``.

    Parameters
    ----------
    value : any
        The count (joints, harmonics, candidates, samples).
    where : str
        The field named in the error.
    minimum : int
        The smallest allowed value.
    of : str
        What is counted, for the message (``" of joints"``).

    Returns
    -------
    int

    Raises
    ------
    ValueError
        Naming ``where``, for floats, text, booleans and numbers below ``minimum``.

    Examples
    --------
    >>> whole_number(3, "harmonics")
    3
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{where}: expected a whole number{of} >= {minimum}, got {value!r}")
    return int(value)


def exact(value: Any, where: str, angle: bool = False) -> sp.Expr:
    """A value as an exact SymPy number (floats by their decimal text: 0.352 -> 44/125).

    Text is read by :func:`parse_number` (numbers and multiples of pi only). For an ``angle``
    (a twist or a joint offset), a float within a relative 1e-12 of a multiple of pi/12 becomes
    that multiple (``math.pi/2`` -> ``pi/2``), and one within 1e-3 but not 1e-12 of it is refused
    with a hint (``1.5708`` typed for ``pi/2`` would make a slightly twisted, non-canonical arm);
    other values, and every non-angle, keep their decimal value exactly (a 5e-13 inertia stays
    5e-13). SymPy symbols and expressions pass through (symbolic parameters).

    Parameters
    ----------
    value : int, float, str or sympy.Expr
        The number.
    where : str
        The field named in the error.
    angle : bool
        Whether the value is an angle (twist or joint offset), whose multiples of pi are recognised.

    Returns
    -------
    sympy.Expr

    Raises
    ------
    ValueError
        Naming ``where``, for NaN, infinity, text that is not a number, or an angle typed close to,
        but not at, a multiple of pi/12.

    Examples
    --------
    >>> exact(0.352, "d1"), exact(math.pi / 2, "alpha1", angle=True)
    (44/125, pi/2)
    """
    if isinstance(value, sp.Basic):
        if value.has(sp.nan, sp.oo, -sp.oo, sp.zoo) or (value.is_number and not value.is_real):
            raise ValueError(f"{where}: {value} is not a finite real number")
        return value
    if isinstance(value, str):
        return parse_number(value, where)
    check_real(value, where)
    if isinstance(value, (int, np.integer)):
        return sp.Integer(int(value))
    if not math.isfinite(value):
        raise ValueError(f"{where}: {value} is not a finite number; give a finite value")
    if angle and value != 0:
        twelfths = round(value / math.pi * 12)
        if twelfths != 0 and math.isclose(value, twelfths * math.pi / 12, rel_tol=1e-12, abs_tol=0):
            return sp.Rational(twelfths, 12) * sp.pi
        if twelfths != 0 and math.isclose(value, twelfths * math.pi / 12, rel_tol=1e-3, abs_tol=0):
            exact_angle = sp.Rational(twelfths, 12) * sp.pi  # a rounded decimal of it: 1.5708 for pi/2
            raise ValueError(f"{where}: {value} is close to {exact_angle} ({float(exact_angle):.10g}) but not equal to "
                             f"it; write the angle exactly, as the text '{exact_angle}' or as math.pi * "
                             f"{sp.Rational(twelfths, 12)}, or give its full float")
    return sp.Rational(repr(float(value)))


def angle_cos_sin(angle: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """The exact cosine and sine of a DH angle, with ``2 atan(t)`` (a rotation with rational
    cosine (1 - t^2)/(1 + t^2) and sine 2t/(1 + t^2), which :func:`irb140.urdf.robot_from_urdf`
    gives frames at general angles) written out as those rationals.

    Parameters
    ----------
    angle : sympy.Expr
        A twist or joint offset.

    Returns
    -------
    (sympy.Expr, sympy.Expr)

    Examples
    --------
    >>> angle_cos_sin(2 * sp.atan(sp.Rational(1, 3))), angle_cos_sin(sp.pi / 2)
    ((4/5, 3/5), (0, 1))
    """
    return sp.expand_trig(sp.cos(angle)), sp.expand_trig(sp.sin(angle))


def canonical_angle(angle: sp.Expr) -> bool:
    """Whether an angle's cosine and sine are rational numbers, as the canonical form needs: a
    multiple of pi/2, or a rotation ``2 atan(t)`` with t rational (:func:`angle_cos_sin`).

    Parameters
    ----------
    angle : sympy.Expr
        A twist or joint offset.

    Returns
    -------
    bool

    Examples
    --------
    >>> canonical_angle(sp.pi / 2), canonical_angle(sp.pi / 4), canonical_angle(sp.pi + 2 * sp.atan(sp.Rational(1, 7)))
    (True, False, True)
    """
    if angle.free_symbols:
        return False
    return all(value.is_Rational for value in angle_cos_sin(angle))


def exact_vector(values: Any, length: int, where: str, angles: Sequence[bool] = ()) -> tuple[sp.Expr, ...]:
    """A fixed-length list of values, each read by :func:`exact`.

    Parameters
    ----------
    values : sequence
        The numbers (text is refused as a whole: ``"1000"`` is not four numbers).
    length : int
        How many there must be.
    where : str
        The field named in errors; each entry is named ``where[k]``.
    angles : sequence of bool
        Which entries are angles (default: none).

    Returns
    -------
    tuple of sympy.Expr

    Raises
    ------
    ValueError
        For a wrong length, text in place of a list, or an entry :func:`exact` refuses.

    Examples
    --------
    >>> exact_vector([0, "0.5", 1], 3, "com")
    (0, 1/2, 1)
    """
    if isinstance(values, (str, bytes)):  # list("1000") would read as 1, 0, 0, 0
        raise ValueError(f"{where}: expected {length} numbers, got the text {values!r}; give a list")
    try:
        items = list(values)
    except TypeError:
        raise ValueError(f"{where}: expected {length} numbers, got {values!r}") from None
    if len(items) != length:
        raise ValueError(f"{where}: expected {length} numbers, got {len(items)}")
    angles = tuple(angles) or (False,) * length
    return tuple(exact(item, f"{where}[{k}]", angle) for k, (item, angle) in enumerate(zip(items, angles)))


def _inertia(values: Any, where: str) -> tuple[tuple[sp.Expr, ...], ...]:
    """A 3x3 inertia from a 3x3 nested sequence or from 3 diagonal entries."""
    if isinstance(values, (str, bytes)):
        raise ValueError(f"{where}: expected a 3x3 matrix or 3 diagonal entries, got the text {values!r}")
    rows = np.asarray(values, dtype=object)
    if rows.shape == (3,):
        diagonal = exact_vector(values, 3, where)
        zero = sp.Integer(0)
        return tuple(tuple(diagonal[r] if r == c else zero for c in range(3)) for r in range(3))
    if rows.shape != (3, 3):
        raise ValueError(f"{where}: expected a 3x3 matrix or 3 diagonal entries, got shape {rows.shape}")
    matrix = tuple(exact_vector(row, 3, f"{where}[{r}]") for r, row in enumerate(values))
    for r in range(3):
        for c in range(r + 1, 3):
            if sp.simplify(matrix[r][c] - matrix[c][r]) != 0:
                raise ValueError(
                    f"{where}: not symmetric (entry [{r}][{c}] = {matrix[r][c]} but [{c}][{r}] = "
                    f"{matrix[c][r]}); an inertia tensor must equal its transpose"
                )
    return matrix


def inertia_problems(inertia: Sequence[Sequence[Any]]) -> list[str]:
    """What is physically impossible about a numeric inertia tensor about the centre of mass.

    A real body has principal moments that are non-negative (positive semi-definite) and obey the
    triangle inequality I_a + I_b >= I_c.

    Parameters
    ----------
    inertia : 3x3 nested sequence
        The tensor (kg m^2).

    Returns
    -------
    list of str
        One sentence per problem; empty when the tensor is physical.

    Examples
    --------
    >>> inertia_problems([[1, 0, 0], [0, 1, 0], [0, 0, 1]])
    []
    >>> len(inertia_problems([[1, 0, 0], [0, 1, 0], [0, 0, 3]]))
    1
    """
    moments = np.linalg.eigvalsh(np.asarray(inertia, dtype=float))
    tolerance = 1e-12 * max(1.0, float(np.max(np.abs(moments))))
    problems = []
    if moments[0] < -tolerance:
        problems.append(f"not positive semi-definite (principal moments {moments.round(12).tolist()})")
    if moments[0] + moments[1] < moments[2] - tolerance:
        problems.append(
            f"breaks the triangle inequality (principal moments {moments.round(12).tolist()}: "
            f"{moments[0]:.6g} + {moments[1]:.6g} < {moments[2]:.6g})"
        )
    return problems


@dataclass(frozen=True)
class Link:
    """One link: its DH row, its joint's kind and its mass properties, all exact SymPy numbers.

    Build links with :func:`robot_from_rows`, which validates them; see the module text for what
    the DH entries mean in each convention. A revolute joint turns: theta_i = q_i + theta_offset.
    A prismatic joint slides along the same z axis: d_i + q_i, with theta_offset its fixed angle.

    Parameters
    ----------
    a, d, alpha, theta_offset : sympy.Expr
        The DH row (m, m, rad, rad); for a prismatic joint, d is its offset at q = 0.
    mass : sympy.Expr
        The link's mass (kg).
    com : 3-tuple of sympy.Expr
        Its centre of mass in the link frame (m).
    inertia : 3x3 tuple of sympy.Expr
        Its inertia tensor about the centre of mass, in the link frame's axes (kg m^2).

    Examples
    --------
    >>> from irb140.arms import datasheet
    >>> link = datasheet().links[1]
    >>> link.a, link.mass
    (9/25, 17/2)
    """

    a: sp.Expr
    d: sp.Expr
    alpha: sp.Expr
    theta_offset: sp.Expr
    mass: sp.Expr
    com: tuple[sp.Expr, sp.Expr, sp.Expr]
    inertia: tuple[tuple[sp.Expr, ...], ...]
    prismatic: bool = False


@dataclass(frozen=True)
class NumericLink:
    """A link's parameters as floats (NumPy arrays for the vectors), for the numeric RNEA.

    Parameters
    ----------
    a, d, alpha, theta_offset : float
        The DH row (m, m, rad, rad).
    mass : float
        The link's mass (kg).
    com : numpy.ndarray
        Centre of mass in the link frame (m), shape (3,).
    inertia : numpy.ndarray
        Inertia about the centre of mass (kg m^2), shape (3, 3).
    prismatic : bool
        The joint slides along z (d_i + q_i) instead of turning about it.

    Examples
    --------
    >>> from irb140.arms import datasheet
    >>> links, gravity = datasheet().numeric()
    >>> links[1].a, gravity.tolist()
    (0.36, [0.0, 0.0, -9.81])
    """

    a: float
    d: float
    alpha: float
    theta_offset: float
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    prismatic: bool = False


@dataclass(frozen=True)
class Robot:
    """A serial chain of revolute and prismatic joints (any number), validated on construction.

    Build one with :func:`robot_from_rows` (from plain numbers) or take a ready arm from
    :mod:`irb140.arms` (``paper()``, ``datasheet()``, ``planar_2link()``, ``random_chain(n)`` ...).
    ``joint_limits`` and ``speed_limits`` are the arm's axis ranges (rad) and speeds (rad/s), where
    known.

    Attributes
    ----------
    name : str
    links : tuple of Link
        DH row, joint kind and mass properties per link, exact.
    gravity : 3-tuple
        The gravity vector in the base frame (m/s^2).
    convention : {"classic", "modified"}
    joint_limits : tuple of (low, high), optional
        Axis ranges (rad; m for a prismatic joint).
    speed_limits : tuple, optional
        Axis speeds (rad/s; m/s).
    effort_limits : tuple, optional
        Joint torques the drives can give (N m; N for a prismatic joint), where known (a URDF's
        ``limit effort``).
    snapped_angles : tuple
        For a robot read from a URDF, the file's angles read as the multiples of pi they are near
        (:class:`irb140.urdf.SnappedAngle`: where, as written, as read, by how much); a record, not
        a parameter (robots equal without it).

    Examples
    --------
    >>> from irb140.arms import datasheet
    >>> arm = datasheet()
    >>> arm.dof, arm.convention, arm.is_symbolic
    (6, 'classic', False)
    """

    name: str
    links: tuple[Link, ...]
    gravity: tuple[sp.Expr, sp.Expr, sp.Expr]
    convention: str = "classic"
    joint_limits: tuple[tuple[float, float], ...] | None = None  # (low, high) per joint, rad
    speed_limits: tuple[float, ...] | None = None  # per joint, rad/s
    effort_limits: tuple[float, ...] | None = None  # per joint, N m
    snapped_angles: tuple = field(default=(), compare=False, repr=False)  # irb140.urdf.SnappedAngle, a record

    def __post_init__(self):
        if self.convention not in CONVENTIONS:
            raise ValueError(f"convention: {self.convention!r} is not one of {CONVENTIONS}")
        if len(self.links) == 0:
            raise ValueError("links: a robot needs at least one link")
        if len(self.gravity) != 3:
            raise ValueError(f"gravity: expected 3 numbers, got {len(self.gravity)}")
        if self.joint_limits is not None:
            object.__setattr__(self, "joint_limits", joint_ranges(self.joint_limits, len(self.links)))
        if self.speed_limits is not None:
            object.__setattr__(self, "speed_limits", joint_speeds(self.speed_limits, len(self.links)))
        if self.effort_limits is not None:
            object.__setattr__(self, "effort_limits", joint_speeds(self.effort_limits, len(self.links),
                                                                   "effort_limits", "N m", "torque"))

    @property
    def dof(self) -> int:
        """Number of joints."""
        return len(self.links)

    def axis_frame(self, joint: int) -> int:
        """The frame whose z axis is joint ``joint``'s axis (joints 1..n): classic DH turns joint i
        about z_{i-1}, modified DH about z_i.

        Example:
            >>> from irb140.arms import datasheet, panda
            >>> datasheet().axis_frame(1), panda().axis_frame(1)
            (0, 1)
        """
        return joint - 1 if self.convention == "classic" else joint

    def first_links(self, count: int, name: str | None = None) -> "Robot":
        """The chain of this robot's first ``count`` links (and their joints' limits).

        Example:
            >>> from irb140.arms import datasheet
            >>> datasheet().first_links(3).dof
            3
        """
        count = whole_number(count, "count", of=" of links")
        if count > self.dof:
            raise ValueError(f"count: {self.name!r} has {self.dof} links, not {count}")
        return replace(self, name=name or f"{self.name}, first {count} links", links=self.links[:count],
                       joint_limits=None if self.joint_limits is None else self.joint_limits[:count],
                       speed_limits=None if self.speed_limits is None else self.speed_limits[:count],
                       effort_limits=None if self.effort_limits is None else self.effort_limits[:count])

    @property
    def prismatic_joints(self) -> tuple[int, ...]:
        """The indices (0-based) of the prismatic joints."""
        return tuple(i for i, link in enumerate(self.links) if link.prismatic)

    def ring(self) -> TrigRing:
        """The polynomial ring of this robot's dynamics: its joints and its parameter symbols."""
        return TrigRing(self.dof, self.parameter_symbols(), self.prismatic_joints)

    @property
    def is_symbolic(self) -> bool:
        """True when some parameter is a SymPy symbol rather than a number."""
        return bool(self.parameter_symbols())

    def parameter_symbols(self) -> tuple[sp.Symbol, ...]:
        """The free symbols among the parameters, sorted by name."""
        found: set[sp.Symbol] = set()
        for value in self._values():
            found |= value.free_symbols
        return tuple(sorted(found, key=lambda s: s.name))

    def _values(self) -> Iterable[sp.Expr]:
        for link in self.links:
            yield from (link.a, link.d, link.alpha, link.theta_offset, link.mass, *link.com)
            yield from (entry for row in link.inertia for entry in row)
        yield from self.gravity

    def numeric(self) -> tuple[list[NumericLink], np.ndarray]:
        """The links and the gravity vector as floats."""
        if self.is_symbolic:
            raise ValueError(
                f"robot {self.name!r} has symbolic parameters {self.parameter_symbols()}; "
                "substitute numbers first (Robot.subs) to get numeric values"
            )
        links = [
            NumericLink(
                a=float(link.a),
                d=float(link.d),
                alpha=float(link.alpha),
                theta_offset=float(link.theta_offset),
                mass=float(link.mass),
                com=np.array([float(x) for x in link.com]),
                inertia=np.array([[float(x) for x in row] for row in link.inertia]),
                prismatic=link.prismatic,
            )
            for link in self.links
        ]
        return links, np.array([float(x) for x in self.gravity])

    def key(self) -> str:
        """A stable text of every parameter, used to key caches."""
        rows = [
            [str(v) for v in (link.a, link.d, link.alpha, link.theta_offset, link.mass, *link.com)]
            + [str(v) for row in link.inertia for v in row]
            for link in self.links
        ]
        if self.prismatic_joints:  # revolute robots keep the keys they always had
            return repr((self.convention, rows, [str(g) for g in self.gravity], ("prismatic", self.prismatic_joints)))
        return repr((self.convention, rows, [str(g) for g in self.gravity]))

    def subs(self, values: dict, physical: bool = True) -> "Robot":
        """Substitute numbers for symbolic parameters; returns a new robot, validated as
        :func:`robot_from_rows` validates one (finite, real, mass >= 0, a physical inertia unless
        ``physical=False``). ``values`` is read by :func:`substitution`: keys are the robot's
        parameter symbols or their names, values numbers (text only as :func:`parse_number` reads it)."""
        values = substitution(values, self.parameter_symbols())

        def sub(x, where):
            if not x.free_symbols:
                return x
            value = x.xreplace(values)
            if value.free_symbols:
                return exact(value, where)
            if value.has(sp.nan, sp.zoo, sp.oo, -sp.oo) or not value.is_real:
                raise ValueError(f"{where}: substituting gives {value}, not a finite real number")
            return value

        links = []
        for i, link in enumerate(self.links, start=1):
            where = f"link {i}"
            links.append(_checked_link(Link(
                a=sub(link.a, f"{where} a"), d=sub(link.d, f"{where} d"), alpha=sub(link.alpha, f"{where} alpha"),
                theta_offset=sub(link.theta_offset, f"{where} theta_offset"), mass=sub(link.mass, f"{where} mass"),
                com=tuple(sub(x, f"{where} com[{k}]") for k, x in enumerate(link.com)),
                inertia=tuple(tuple(sub(x, f"{where} inertia[{r}][{c}]") for c, x in enumerate(row))
                              for r, row in enumerate(link.inertia)),
                prismatic=link.prismatic,
            ), where, physical, self.name))
        return replace(self, links=tuple(links),
                       gravity=tuple(sub(g, f"gravity[{k}]") for k, g in enumerate(self.gravity)))


def joint_ranges(limits: Any, count: int) -> tuple[tuple[float, float], ...]:
    """Joint ranges checked: ``count`` (low, high) pairs in rad, finite, with low < high.

    Parameters
    ----------
    limits : sequence of pairs
        One (low, high) per joint (rad).
    count : int
        The number of joints.

    Returns
    -------
    tuple of (float, float)

    Raises
    ------
    ValueError
        Naming the joint whose range is missing, not finite or empty.

    Examples
    --------
    >>> joint_ranges([(-1, 1), (0, 2)], 2)
    ((-1.0, 1.0), (0.0, 2.0))
    """
    if isinstance(limits, (str, bytes)) or not hasattr(limits, "__len__") or len(limits) != count:
        raise ValueError(f"joint_limits: expected {count} (low, high) ranges in rad, one per joint, got {limits!r}")
    ranges = []
    for joint, pair in enumerate(limits, start=1):
        if isinstance(pair, (str, bytes)) or not hasattr(pair, "__len__") or len(pair) != 2:
            raise ValueError(f"joint_limits: joint {joint}'s range {pair!r} is not a (low, high) pair")
        low, high = (float(check_real(x, f"joint_limits: joint {joint}")) for x in pair)
        if not (math.isfinite(low) and math.isfinite(high) and low < high):
            raise ValueError(f"joint_limits: joint {joint}'s range ({low}, {high}) needs finite low < high")
        ranges.append((low, high))
    return tuple(ranges)


def joint_speeds(speeds: Any, count: int, what: str = "speed_limits", unit: str = "rad/s",
                 noun: str = "speed") -> tuple[float, ...]:
    """Joint speed (or torque) limits checked: ``count`` positive, finite values.

    Parameters
    ----------
    speeds : sequence
        One value per joint (rad/s for speeds).
    count : int
        The number of joints.
    what : str
        The field named in errors (``"effort_limits"`` for torques).
    unit : str
        Its unit, for the messages (``"N m"`` for torques).
    noun : str
        What one value is, for the messages (``"torque"``).

    Returns
    -------
    tuple of float

    Raises
    ------
    ValueError
        Naming the joint whose speed is missing, not positive or not finite.

    Examples
    --------
    >>> joint_speeds([2, 3.5], 2)
    (2.0, 3.5)
    """
    if isinstance(speeds, (str, bytes)) or not hasattr(speeds, "__len__") or len(speeds) != count:
        raise ValueError(f"{what}: expected {count} {noun}s in {unit}, one per joint, got {speeds!r}")
    values = tuple(float(check_real(x, f"{what}: joint {joint}")) for joint, x in enumerate(speeds, start=1))
    for joint, value in enumerate(values, start=1):
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{what}: joint {joint}'s {noun} {value} {unit} must be positive and finite")
    return values


def substitution(values: dict, symbols: Sequence[sp.Symbol], where: str = "values") -> dict[sp.Symbol, sp.Expr]:
    """Values as exact substitutions for a robot's parameter symbols.

    Values go through :func:`exact`: text is read by :func:`parse_number` (numbers and multiples
    of pi only: text never reaches ``sympify``), floats by their decimal text, SymPy numbers stay
    exact (SymPy floats become rationals).

    Parameters
    ----------
    values : dict
        Keys are the symbols or their names (``"m1"``); a key that names none of them is an
        error, never silently ignored.
    symbols : sequence of sympy.Symbol
        The symbols that may be substituted.
    where : str
        What to call ``values`` in errors.

    Returns
    -------
    dict
        Symbol -> exact value.

    Examples
    --------
    >>> m1 = sp.Symbol("m1", real=True)
    >>> substitution({"m1": "2.5"}, [m1])
    {m1: 5/2}
    """
    if not isinstance(values, dict):
        raise ValueError(f"{where}: expected a dict of parameter -> number, got {type(values).__name__}")
    by_name = {symbol.name: symbol for symbol in symbols}
    result = {}
    for key, value in values.items():
        name = key if isinstance(key, str) else key.name if isinstance(key, sp.Symbol) else None
        if name not in by_name:
            known = ", ".join(sorted(by_name)[:12]) or "none: it is numeric already"
            raise ValueError(f"{where}: {key!r} is not one of the parameters ({known}{', ...' if len(by_name) > 12 else ''})"
                             "; check its name")
        number = exact(value, f"{where}[{name}]")
        result[by_name[name]] = sp.nsimplify(number, rational=True) if number.has(sp.Float) else number
    return result


def _checked_link(link: Link, where: str, physical: bool, robot_name: str) -> Link:
    """``link`` when its mass and inertia are possible (numeric ones: mass >= 0, an inertia some
    real body has); a ``ValueError`` naming ``where`` otherwise. ``physical=False`` turns the
    inertia check into a warning (lumped textbook models need that)."""
    if not link.mass.free_symbols and link.mass < 0:
        raise ValueError(f"{where} mass: {link.mass} is negative; a mass must be >= 0 kg")
    if not any(x.free_symbols for r in link.inertia for x in r):
        problems = inertia_problems([[float(x) for x in r] for r in link.inertia])
        if problems and physical:
            raise ValueError(
                f"{where} inertia: {'; '.join(problems)}. No real body has this inertia; "
                "pass physical=False to load a lumped textbook model anyway"
            )
        for problem in problems:
            warnings.warn(f"{robot_name}, {where} inertia is unphysical: {problem}", stacklevel=3)
    return link


def robot_from_rows(
    name: str,
    dh: Sequence[Sequence[Any]],
    masses: Sequence[Any],
    coms: Sequence[Sequence[Any]],
    inertias: Sequence[Any],
    gravity: Sequence[Any] = (0, 0, "-9.81"),
    convention: str = "classic",
    physical: bool = True,
    joint_limits: Sequence[Sequence[Any]] | None = None,
    speed_limits: Sequence[Any] | None = None,
    effort_limits: Sequence[Any] | None = None,
    joint_types: Sequence[str] | None = None,
) -> Robot:
    """Build a validated :class:`Robot` from plain numbers.

    Numbers are kept exact: text and floats are read by their decimal text (``"0.352"`` and
    ``0.352`` become 44/125), ``"pi/2"`` stays pi/2 (text never reaches ``sympify``).

    Parameters
    ----------
    name : str
        What to call the robot.
    dh : sequence of rows
        One DH row (a, d, alpha, theta_offset) per link, in ``convention``.
    masses : sequence
        One mass per link (kg, >= 0).
    coms : sequence of 3-vectors
        Each link's centre of mass in its link frame (m).
    inertias : sequence
        Each link's inertia about its centre of mass (kg m^2): a 3x3 matrix, or its 3 diagonal entries.
    gravity : 3-vector
        The gravity vector in the base frame (m/s^2).
    convention : {"classic", "modified"}
        Standard (Table I) or Craig's DH.
    physical : bool
        False loads inertias no real body has with a warning saying what is wrong (lumped textbook
        models, such as the classic Puma 560's link 1 with only I_zz, need that).
    joint_limits, speed_limits : optional
        (low, high) per joint in rad, and speeds in rad/s; paths and excitations use them.
    effort_limits : optional
        The torque each joint's drive can give (N m), where known.
    joint_types : sequence of {"revolute", "prismatic"}, optional
        One per joint (default all revolute). A prismatic joint slides along its row's z axis by
        q_i from d_i; its ranges are in m, speeds in m/s and efforts in N.

    Returns
    -------
    Robot

    Raises
    ------
    ValueError
        Naming the link and the field: wrong lengths, text that is not a number, NaN or infinity,
        a negative mass, a non-symmetric or (unless ``physical=False``) unphysical inertia, a
        gravity vector that is not 3 long.

    Examples
    --------
    >>> r = robot_from_rows("rod", [[1, 0, 0, 0]], [2], [[-0.5, 0, 0]], [[0, 1, 1]])
    >>> r.links[0].com
    (-1/2, 0, 0)
    """
    if convention not in CONVENTIONS:
        raise ValueError(f"convention: {convention!r} is not one of {CONVENTIONS}; use 'classic' or 'modified'")
    if not isinstance(name, str):
        raise ValueError(f"name: expected text, got {name!r}")
    for field_name, values in (("dh", dh), ("masses", masses), ("coms", coms), ("inertias", inertias)):
        if isinstance(values, (str, bytes)) or not hasattr(values, "__len__") or not hasattr(values, "__getitem__"):
            raise ValueError(f"{field_name}: expected a list with one entry per link, got {values!r}")
    count = len(dh)
    if count == 0:
        raise ValueError("dh: a robot needs at least one link (one DH row per joint)")
    for field_name, values in (("masses", masses), ("coms", coms), ("inertias", inertias)):
        if len(values) != count:
            raise ValueError(f"{field_name}: {len(values)} entries for {count} DH rows; give one per link")
    gravity_exact = exact_vector(gravity, 3, "gravity")
    if joint_types is None:
        joint_types = ["revolute"] * count
    if isinstance(joint_types, str) or len(joint_types) != count:
        raise ValueError(f"joint_types: expected a list of {count} entries ('revolute' or 'prismatic'), got {joint_types!r}")
    for index, kind in enumerate(joint_types):
        if kind not in JOINT_TYPES:
            raise ValueError(f"joint_types[{index}]: {kind!r} is not one of {JOINT_TYPES}")
    links = []
    for index in range(count):
        where = f"link {index + 1}"
        row = exact_vector(dh[index], 4, f"{where} DH row (a, d, alpha, theta_offset)", angles=(False, False, True, True))
        mass = exact(masses[index], f"{where} mass")
        com = exact_vector(coms[index], 3, f"{where} com")
        inertia = _inertia(inertias[index], f"{where} inertia")
        links.append(_checked_link(Link(*row, mass=mass, com=com, inertia=inertia,
                                        prismatic=joint_types[index] == "prismatic"), where, physical, name))
    return Robot(name=name, links=tuple(links), gravity=gravity_exact, convention=convention,
                 joint_limits=joint_limits, speed_limits=speed_limits, effort_limits=effort_limits)


@dataclass(frozen=True)
class Payload:
    """A rigid load fixed to the last link (build one with :func:`payload`, which validates it).

    The IRB 140 is rated for 6 kg.

    Parameters
    ----------
    mass : sympy.Expr
        Its mass (kg).
    com : 3-tuple of sympy.Expr
        Its centre of mass in the last link's frame (the flange frame for classic DH) (m).
    inertia : 3x3 tuple of sympy.Expr
        Its inertia about that centre of mass, in the frame's axes (kg m^2).

    Examples
    --------
    >>> payload(6).mass
    6
    """

    mass: sp.Expr
    com: tuple[sp.Expr, sp.Expr, sp.Expr]
    inertia: tuple[tuple[sp.Expr, ...], ...]


def payload(mass: Any, com: Any = (0, 0, 0), inertia: Any = (0, 0, 0)) -> Payload:
    """A validated :class:`Payload`: a rigid load fixed to the last link.

    Parameters
    ----------
    mass : number or text
        Its mass (kg, > 0).
    com : 3-vector
        Its centre of mass in the last link's frame (m; the flange origin by default).
    inertia : 3-vector or 3x3
        Its inertia about its centre of mass (kg m^2; a point mass by default).

    Returns
    -------
    Payload

    Examples
    --------
    >>> payload(6, com=[0, 0, "0.1"]).com
    (0, 0, 1/10)
    """
    load = Payload(exact(mass, "payload mass"), exact_vector(com, 3, "payload com"), _inertia(inertia, "payload inertia"))
    if not load.mass.free_symbols and load.mass <= 0:
        raise ValueError(f"payload mass: {load.mass} kg; a payload needs a positive mass (no payload: leave it out)")
    problems = inertia_problems([[float(x) for x in row] for row in load.inertia])
    if problems and any(x != 0 for row in load.inertia for x in row):
        raise ValueError(f"payload inertia: {'; '.join(problems)}; no real body has this inertia")
    return load


def with_payload(robot: Robot, load: Payload) -> Robot:
    """``robot`` carrying ``load`` on its last link.

    That link's mass, centre of mass and inertia become those of the two bodies together (inertias
    moved to the common centre of mass by the parallel-axis theorem), exactly, so every route —
    RNEA, derivation, code, simulation — sees it.

    Parameters
    ----------
    robot : Robot
    load : Payload
        From :func:`payload`.

    Returns
    -------
    Robot
        A new robot; ``robot`` itself is unchanged.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> arm = with_payload(planar_2link(), payload(1, com=[1, 0, 0]))
    >>> arm.links[1].mass, arm.links[1].com
    (2, (1/4, 0, 0))
    """
    if not isinstance(load, Payload):
        raise ValueError(f"load: expected a Payload (irb140.robot.payload(mass, com, inertia)), got {load!r}")
    last = robot.links[-1]
    mass = last.mass + load.mass
    own, other = sp.Matrix(last.com), sp.Matrix(load.com)
    centre = (last.mass * own + load.mass * other) / mass

    def moved(inertia, body_mass, position):
        d = position - centre
        return sp.Matrix(inertia) + body_mass * ((d.T * d)[0] * sp.eye(3) - d * d.T)
    total = moved(last.inertia, last.mass, own) + moved(load.inertia, load.mass, other)
    link = replace(last, mass=sp.nsimplify(mass), com=tuple(sp.simplify(x) for x in centre),
                   inertia=tuple(tuple(sp.simplify(total[r, c]) for c in range(3)) for r in range(3)))
    name = f"{robot.name} + {load.mass} kg payload"
    return replace(robot, name=name, links=robot.links[:-1] + (link,))


# --- symbolic parameters --------------------------------------------------------------------------

# The ten barycentric inertial parameters of a link (Khalil's and SymPyBotics' names): the mass, the
# first moment h = m r, and the inertia about the link frame's origin.
INERTIAL_NAMES = ("m", "mx", "my", "mz", "XX", "XY", "XZ", "YY", "YZ", "ZZ")


def inertial_symbols(link_number: int) -> tuple[sp.Symbol, ...]:
    """The ten barycentric symbols of one link (see :func:`barycentric_parameters`).

    Parameters
    ----------
    link_number : int
        The link, counted from 1.

    Returns
    -------
    tuple of sympy.Symbol
        m_i, mx_i, my_i, mz_i, XX_i, XY_i, XZ_i, YY_i, YZ_i, ZZ_i.

    Examples
    --------
    >>> inertial_symbols(2)[:4]
    (m2, mx2, my2, mz2)
    """
    return tuple(sp.Symbol(f"{name}{link_number}", real=True) for name in INERTIAL_NAMES)


def barycentric_parameters(link: Link) -> tuple[sp.Expr, ...]:
    """The ten barycentric parameters of a link, in the order of ``INERTIAL_NAMES``.

    The inertia entries are about the link frame's origin, by the parallel-axis theorem
    I_o = I_c + m (r.r E - r r^T); the dynamics is linear in these ten numbers (the regressor
    form the identification lesson uses).

    Parameters
    ----------
    link : Link
        The link, with exact mass, centre of mass and inertia.

    Returns
    -------
    tuple of sympy.Expr
        (m, m r_x, m r_y, m r_z, XX, XY, XZ, YY, YZ, ZZ).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> barycentric_parameters(planar_2link().links[0])[:4]
    (1, -1/2, 0, 0)
    """
    r = sp.Matrix(link.com)
    origin = sp.Matrix(link.inertia) + link.mass * ((r.T * r)[0] * sp.eye(3) - r * r.T)
    h = link.mass * r
    return tuple(sp.expand(x) for x in (link.mass, h[0], h[1], h[2], origin[0, 0], origin[0, 1], origin[0, 2],
                                        origin[1, 1], origin[1, 2], origin[2, 2]))


def _length_symbols(robot: Robot) -> list[tuple[sp.Expr, sp.Expr]]:
    """Per link (a, d): a symbol a_i / d_i where the robot has a non-zero length, else 0."""
    return [(sp.Symbol(f"a{i}", real=True) if link.a != 0 else sp.Integer(0),
             sp.Symbol(f"d{i}", real=True) if link.d != 0 else sp.Integer(0))
            for i, link in enumerate(robot.links, start=1)]


def symbolic_robot(robot: Robot, lengths: bool = False) -> Robot:
    """A robot with symbols for its inertial parameters (and, optionally, its lengths).

    Each link gets the ten barycentric symbols of :func:`inertial_symbols`; its centre of mass
    and inertia become r = h/m and I_c = I_o - (h.h E - h h^T)/m, so that the RNEA in barycentric
    form sees exactly m, h and I_o. Twists, joint offsets and gravity stay numeric (the canonical
    form needs twists that are multiples of pi/2).

    Parameters
    ----------
    robot : Robot
        The numeric robot whose structure is kept.
    lengths : bool
        Also make every non-zero a_i, d_i a symbol (zeros stay zero: they are the arm's structure).

    Returns
    -------
    Robot
        ``symbolic.subs(parameter_values(robot, lengths))`` gives back ``robot``'s numbers exactly.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> symbolic_robot(planar_2link()).parameter_symbols()[:3]
    (XX1, XX2, XY1)
    """
    length_symbols = _length_symbols(robot) if lengths else [(link.a, link.d) for link in robot.links]
    links = []
    for i, (link, (a, d)) in enumerate(zip(robot.links, length_symbols), start=1):
        m, hx, hy, hz, xx, xy, xz, yy, yz, zz = inertial_symbols(i)
        h = sp.Matrix([hx, hy, hz])
        origin = sp.Matrix([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        centre = origin - ((h.T * h)[0] * sp.eye(3) - h * h.T) / m
        links.append(Link(a=a, d=d, alpha=link.alpha, theta_offset=link.theta_offset, mass=m,
                          com=tuple(x / m for x in h),
                          inertia=tuple(tuple(centre[r, c] for c in range(3)) for r in range(3)),
                          prismatic=link.prismatic))
    suffix = "symbolic inertial parameters and lengths" if lengths else "symbolic inertial parameters"
    return replace(robot, name=f"{robot.name}, {suffix}", links=tuple(links))


def parameter_values(robot: Robot, lengths: bool = False) -> dict[sp.Symbol, sp.Expr]:
    """The exact values of :func:`symbolic_robot`'s symbols for a numeric robot.

    Parameters
    ----------
    robot : Robot
        A robot with numbers for its parameters.
    lengths : bool
        Include the non-zero a_i, d_i (as :func:`symbolic_robot` with ``lengths=True`` names them).

    Returns
    -------
    dict
        Symbol -> exact value; ``symbolic_robot(robot).subs(...)`` with it gives ``robot`` back.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> values = parameter_values(planar_2link())
    >>> values[sp.Symbol("m1", real=True)]
    1
    """
    if robot.is_symbolic:
        raise ValueError(f"robot {robot.name!r} is already symbolic; give the numeric robot")
    values = {}
    for i, link in enumerate(robot.links, start=1):
        values.update(zip(inertial_symbols(i), barycentric_parameters(link)))
    if lengths:
        for link, (a, d) in zip(robot.links, _length_symbols(robot)):
            values.update({symbol: value for symbol, value in ((a, link.a), (d, link.d)) if symbol != 0})
    return values


def to_modified(robot: Robot) -> Robot:
    """The same physical robot written in modified (Craig) DH.

    The classic chain ``prod Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)`` regroups as
    ``prod Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)`` (Tx and Rx commute), so modified row i
    takes a_{i-1}, alpha_{i-1} from classic row i-1. Modified frame i is classic frame i moved back
    by X_i = Tx(a_i) Rx(alpha_i), so each centre of mass becomes ``Rx(alpha_i) r + [a_i, 0, 0]``
    and each inertia ``Rx(alpha_i) I Rx(alpha_i)^T``. The last classic transform becomes a fixed
    tool offset, which carries no mass and so changes no torque.

    Parameters
    ----------
    robot : Robot
        A robot in classic DH.

    Returns
    -------
    Robot
        The same arm in modified DH: the same M, C q̇ and G.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> to_modified(planar_2link()).convention
    'modified'
    """
    if robot.convention != "classic":
        raise ValueError(f"convention: {robot.name!r} is already {robot.convention!r}; give a classic-DH robot")
    links = []
    previous_a, previous_alpha = sp.Integer(0), sp.Integer(0)
    for link in robot.links:
        c, s = angle_cos_sin(link.alpha)
        rx = sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])
        com = rx * sp.Matrix(link.com) + sp.Matrix([link.a, 0, 0])
        inertia = rx * sp.Matrix(link.inertia) * rx.T
        links.append(Link(
            a=previous_a, d=link.d, alpha=previous_alpha, theta_offset=link.theta_offset, mass=link.mass,
            com=tuple(com),
            inertia=tuple(tuple(inertia[r, col] for col in range(3)) for r in range(3)),
            prismatic=link.prismatic,
        ))
        previous_a, previous_alpha = link.a, link.alpha
    return replace(robot, name=f"{robot.name}, modified DH", links=tuple(links), convention="modified")


def dh_table(robot: Robot) -> str:
    """The DH rows and mass properties of a robot as a Markdown table (angles as multiples of pi).

    Parameters
    ----------
    robot : Robot
        Any robot of the catalogue, or one built with :func:`robot_from_rows`.

    Returns
    -------
    str
        A Markdown table, one row per link (the README and lesson 01 show the paper's).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> dh_table(planar_2link()).splitlines()[0].startswith("|")
    True
    """

    def text(value):
        return str(value) if value.has(sp.pi) or value.free_symbols else f"{float(value):g}"

    if robot.convention == "classic":
        header = "| link | a_i (m) | d_i (m) | alpha_i (rad) | theta_i | mass (kg) | CoM (m) | inertia diag (kg m^2) |"
    else:
        header = "| link | a_{i-1} (m) | d_i (m) | alpha_{i-1} (rad) | theta_i | mass (kg) | CoM (m) | inertia diag (kg m^2) |"
    lines = [header, "|" + "---|" * 8]
    for i, link in enumerate(robot.links, start=1):
        theta = f"q{i}" if link.theta_offset == 0 else f"q{i} + ({link.theta_offset})"
        d = text(link.d)
        if link.prismatic:
            theta, d = text(link.theta_offset), f"q{i}" if link.d == 0 else f"{d} + q{i}"
        diagonal = ", ".join(text(link.inertia[k][k]) for k in range(3))
        com = ", ".join(text(x) for x in link.com)
        lines.append(f"| {i} | {text(link.a)} | {d} | {text(link.alpha)} | {theta} | {text(link.mass)} "
                     f"| [{com}] | {diagonal} |")
    return "\n".join(lines)


__all__ = [
    "angle_cos_sin", "barycentric_parameters", "canonical_angle", "check_real", "CONVENTIONS", "JOINT_TYPES", "dh_table", "exact", "exact_vector", "inertia_problems",
    "INERTIAL_NAMES", "inertial_symbols", "joint_ranges", "joint_speeds", "Link", "NumericLink",
    "parameter_values", "parse_number", "Payload", "payload", "Robot", "robot_from_rows", "substitution",
    "symbolic_robot", "to_modified", "whole_number", "with_payload",
]
