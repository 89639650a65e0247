"""Robot models: DH rows, masses, centres of mass, inertias and gravity as plain, validated values.

A :class:`Robot` is a frozen value. Every parameter is kept *exact* (``0.352`` becomes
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
import random
import re
import warnings
from dataclasses import dataclass, replace
from typing import Any, Iterable, Sequence

import numpy as np
import sympy as sp

CONVENTIONS = ("classic", "modified")


# Text that is read as a number: an integer, a decimal (exponent allowed), a fraction p/q, or a
# multiple or fraction of pi ("pi/2", "-pi", "3*pi/4", "0.5*pi"). Nothing else: text never reaches
# sympify, which would evaluate it as Python.
_NUMBER = r"(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?"
_NUMBER_TEXT = re.compile(rf"^\s*([+-]?)\s*({_NUMBER})\s*(?:/\s*(\d+)\s*)?$")
_PI_TEXT = re.compile(rf"^\s*([+-]?)\s*(?:({_NUMBER})\s*\*?\s*)?pi\s*(?:/\s*(\d+)\s*)?$")
_MAX_DIGITS = 64  # a parameter needs no more; longer text is a mistake (or an attack on int())


def parse_number(text: str, where: str) -> sp.Expr:
    """The exact number a parameter's text stands for: integers, decimals, ``p/q`` and
    multiples or fractions of ``pi``; anything else raises ``ValueError`` naming ``where``.

    Example:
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
    """``value`` itself when it is a plain real number (an int or float, NumPy's too); a
    ``ValueError`` naming ``where`` for anything else (booleans, text, complex numbers, None)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{where}: expected a number, got {value!r}")
    return value


def whole_number(value: Any, where: str, minimum: int = 1, of: str = "") -> int:
    """``value`` as an int of at least ``minimum`` (counts: joints, harmonics, candidates); a
    ``ValueError`` naming ``where`` for floats, text, booleans and smaller numbers. ``of`` names
    what is counted in the message (" of joints")."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{where}: expected a whole number{of} >= {minimum}, got {value!r}")
    return int(value)


def exact(value: Any, where: str, angle: bool = False) -> sp.Expr:
    """Return ``value`` as an exact SymPy number (floats by their decimal text: 0.352 -> 44/125).

    Text is read by :func:`parse_number` (numbers and multiples of pi only). For an ``angle``
    (a twist or a joint offset), a float within a relative 1e-12 of a multiple of pi/12 becomes
    that multiple (``math.pi/2`` -> ``pi/2``), and one within 1e-3 but not 1e-12 of it is refused
    with a hint (``1.5708`` typed for ``pi/2`` would make a slightly twisted, non-canonical arm);
    other values, and every non-angle, keep their decimal value exactly (a 5e-13 inertia stays 5e-13). SymPy symbols and expressions pass
    through (symbolic parameters). ``where`` names the field in the error raised for NaN,
    infinity or a value that is not a number.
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


def _vector(values: Any, length: int, where: str, angles: Sequence[bool] = ()) -> tuple[sp.Expr, ...]:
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
        diagonal = _vector(values, 3, where)
        zero = sp.Integer(0)
        return tuple(tuple(diagonal[r] if r == c else zero for c in range(3)) for r in range(3))
    if rows.shape != (3, 3):
        raise ValueError(f"{where}: expected a 3x3 matrix or 3 diagonal entries, got shape {rows.shape}")
    matrix = tuple(_vector(row, 3, f"{where}[{r}]") for r, row in enumerate(values))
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
    triangle inequality I_a + I_b >= I_c. Returns an empty list when the tensor is physical.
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
    """One revolute link: its DH row and its mass properties, all exact SymPy numbers.

    ``a, d, alpha, theta_offset`` are the DH row (see the module text for what they mean in each
    convention); ``com`` is the centre of mass in the link frame (m); ``inertia`` the 3x3 inertia
    tensor about the centre of mass, in the link frame (kg m^2).
    """

    a: sp.Expr
    d: sp.Expr
    alpha: sp.Expr
    theta_offset: sp.Expr
    mass: sp.Expr
    com: tuple[sp.Expr, sp.Expr, sp.Expr]
    inertia: tuple[tuple[sp.Expr, ...], ...]


@dataclass(frozen=True)
class NumericLink:
    """A link's parameters as floats (numpy arrays for the vectors)."""

    a: float
    d: float
    alpha: float
    theta_offset: float
    mass: float
    com: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True)
class Robot:
    """A serial chain of revolute joints (any number), validated on construction.

    Build one with :func:`robot_from_rows` (from plain numbers) or with the ready models
    :func:`paper`, :func:`datasheet`, :func:`planar_2link`, :func:`random_chain`.
    """

    name: str
    links: tuple[Link, ...]
    gravity: tuple[sp.Expr, sp.Expr, sp.Expr]
    convention: str = "classic"

    def __post_init__(self):
        if self.convention not in CONVENTIONS:
            raise ValueError(f"convention: {self.convention!r} is not one of {CONVENTIONS}")
        if len(self.links) == 0:
            raise ValueError("links: a robot needs at least one link")
        if len(self.gravity) != 3:
            raise ValueError(f"gravity: expected 3 numbers, got {len(self.gravity)}")

    @property
    def dof(self) -> int:
        """Number of joints."""
        return len(self.links)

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
            ), where, physical, self.name))
        return replace(self, links=tuple(links),
                       gravity=tuple(sub(g, f"gravity[{k}]") for k, g in enumerate(self.gravity)))


def substitution(values: dict, symbols: Sequence[sp.Symbol], where: str = "values") -> dict[sp.Symbol, sp.Expr]:
    """``values`` as exact substitutions for ``symbols`` (a robot's parameter symbols).

    Keys are those symbols or their names (``"m1"``); a key that names none of them is an error,
    never silently ignored. Values go through :func:`exact`: text is read by :func:`parse_number`
    (numbers and multiples of pi only: text never reaches ``sympify``), floats by their decimal
    text, SymPy numbers stay exact (SymPy floats become rationals).

    Example:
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
) -> Robot:
    """Build a validated :class:`Robot` from plain numbers.

    ``dh`` has one row (a, d, alpha, theta_offset) per link; ``masses``, ``coms`` (3 numbers each)
    and ``inertias`` (3x3, or the 3 diagonal entries) one entry per link. Raises ``ValueError``
    naming the link and the field for: wrong lengths, NaN/inf, negative mass, non-symmetric
    inertia, a gravity vector that is not 3 long, and (unless ``physical=False``) inertias that no
    real body has. With ``physical=False`` such inertias load with a warning saying what is wrong:
    lumped textbook models (the classic Puma 560's link 1 has no mass and only I_zz) need that.

    Example:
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
    gravity_exact = _vector(gravity, 3, "gravity")
    links = []
    for index in range(count):
        where = f"link {index + 1}"
        row = _vector(dh[index], 4, f"{where} DH row (a, d, alpha, theta_offset)", angles=(False, False, True, True))
        mass = exact(masses[index], f"{where} mass")
        com = _vector(coms[index], 3, f"{where} com")
        inertia = _inertia(inertias[index], f"{where} inertia")
        links.append(_checked_link(Link(*row, mass=mass, com=com, inertia=inertia), where, physical, name))
    return Robot(name=name, links=tuple(links), gravity=gravity_exact, convention=convention)


# --- The paper's parameters (section II) ---------------------------------------------------------

MASSES = ["9.0", "8.5", "4.8", "1.2", "1.0", "0.5"]
COMS = [  # eqs. (2)-(7), in the link frames
    ["0.025", "0.0", "0.10"],
    ["0.035", "0.0", "0.07"],
    ["0.0", "0.02", "0.05"],
    ["0.0", "0.028", "0.0"],
    ["0.0", "0.0", "0.015"],
    ["0.0", "0.0", "0.012"],
]
INERTIAS = [  # eqs. (8)-(13), diagonal, about the centre of mass
    ["0.1", "0.08", "0.05"],
    ["0.08", "0.075", "0.06"],
    ["0.05", "0.04", "0.03"],
    ["0.015", "0.012", "0.01"],
    ["0.008", "0.005", "0.008"],
    ["0.002", "0.0015", "0.001"],
]
GRAVITY = ["0", "0", "-9.81"]

# Table I as printed (classic DH: a, d, alpha, theta offset). Three alpha cells are garbled in the
# paper's text and are read as follows:
#   link 2: "Ó"          -> 0     (a zero with a stray accent)
#   link 4: "π/2 − π/2"  -> 0     (the expression as printed evaluates to zero)
#   link 6: "oʻ"         -> 0     (a letter o with a stray mark, i.e. zero)
# Also note a_3 = 0 in the table, although the real arm has a 0.360 m upper arm (see datasheet()).
PAPER_DH = [
    ["0", "0.352", "pi/2", "0"],
    ["0.070", "0", "0", "0"],
    ["0", "0", "-pi/2", "0"],
    ["0", "0.380", "0", "0"],
    ["0", "0", "-pi/2", "0"],
    ["0", "0.065", "0", "0"],
]

# The real IRB 140 geometry of Fig. 2 (classic DH, base at the floor): shoulder height 0.352 m,
# shoulder offset 0.070 m, upper arm 0.360 m, forearm 0.380 m, flange 0.065 m. The offsets on
# joints 2 and 3 make q = 0 the arm's home pose (upper arm vertical, forearm horizontal, wrist
# centre at x = 0.450 m, z = 0.712 m, as in Fig. 2) instead of an upper arm lying horizontal.
DATASHEET_DH = [
    ["0.070", "0.352", "-pi/2", "0"],
    ["0.360", "0", "0", "-pi/2"],
    ["0", "0", "pi/2", "pi"],
    ["0", "0.380", "-pi/2", "0"],
    ["0", "0", "pi/2", "0"],
    ["0", "0.065", "0", "0"],
]


def paper() -> Robot:
    """The IRB 140 exactly as printed in the paper: Table I and eqs. (2)-(13), g = [0, 0, -9.81].

    The garbled alpha cells of Table I are read as 0 (links 2, 4 and 6; see ``PAPER_DH``). With
    a_3 = 0 and these twists this is *not* the geometry of the real arm: its static joint-2
    gravity torque is 13.9 N m at q = 0 and at most 26.3 N m in any pose, while the paper's
    Fig. 5 shows 80-125 N m. Its links total 25 kg; the real IRB 140 weighs about 98 kg (ABB
    datasheet), so these are the numbers of a much lighter arm (lesson 10 compares published sets).
    """
    return robot_from_rows("IRB 140 (paper, Table I)", PAPER_DH, MASSES, COMS, INERTIAS, GRAVITY)


def segment_midpoints(dh: Sequence[Sequence[Any]]) -> list[tuple[sp.Expr, sp.Expr, sp.Expr]]:
    """Centres of mass by a stated rule: each link's at the midpoint of the segment its classic DH
    row spans, from frame i-1's origin to frame i's.

    Frame i-1's origin, seen from frame i, is -(a_i, d_i sin alpha_i, d_i cos alpha_i) (invert
    Rz(theta) Tz(d) Tx(a) Rx(alpha)); half of it is the midpoint, whatever the joint angle. A link
    whose row has a = d = 0 (the elbow and wrist housings) gets its centre of mass on its joint axis
    at the frame origin. Exact: the twists are multiples of pi/2.

    Example:
        >>> segment_midpoints([[1, 0, 0, 0], ["0", "0.4", "-pi/2", "0"]])
        [(-1/2, 0, 0), (0, 1/5, 0)]
    """
    midpoints = []
    for index, row in enumerate(dh, start=1):
        a, d, alpha, _ = _vector(row, 4, f"link {index} DH row (a, d, alpha, theta_offset)",
                                 angles=(False, False, True, True))
        midpoints.append(tuple(-x / 2 for x in (a, d * sp.sin(alpha), d * sp.cos(alpha))))
    return midpoints


def datasheet() -> Robot:
    """The IRB 140 with the geometry of the ABB datasheet (Fig. 2) and the paper's masses and inertias.

    DH (classic): d1 = 0.352, a1 = 0.070, a2 = 0.360, d4 = 0.380, d6 = 0.065;
    alpha = -pi/2, 0, pi/2, -pi/2, pi/2, 0; joint offsets 0, -pi/2, pi, 0, 0, 0 so that q = 0 is
    the home pose of Fig. 2 (upper arm up, forearm forward).

    Masses and inertias are the paper's (25 kg in all, against about 98 kg for the real arm). Its
    centres of mass were written for Table I's frames and do not fit these (the upper arm's would
    land 35 mm beyond the elbow), so each link's is placed by :func:`segment_midpoints`: the middle
    of the column, of the upper arm and of the forearm, the elbow and wrist housings on their axes,
    and half-way from the wrist centre to the flange. Use :func:`arte` or :func:`rtb_irb140` for
    published sets in their own frames.

    Example:
        >>> datasheet().links[1].com  # the middle of the 0.360 m upper arm
        (-9/50, 0, 0)
    """
    return robot_from_rows("IRB 140 (datasheet geometry)", DATASHEET_DH, MASSES, segment_midpoints(DATASHEET_DH),
                           INERTIAS, GRAVITY)


# ARTE (A Robotics Toolbox for Education, A. Gil, Universidad Miguel Hernandez de Elche),
# robots/ABB/IRB140/parameters.m: its own DH frames (theta = q + offset), masses (kg), centres of
# mass in the link frames (m) and diagonal inertias (kg m^2) about them.
ARTE_DH = [["0.070", "0.352", "-pi/2", "0"], ["0.360", "0", "0", "-pi/2"], ["0", "0", "-pi/2", "0"],
           ["0", "0.380", "pi/2", "0"], ["0", "0", "-pi/2", "0"], ["0", "0.065", "0", "pi"]]
ARTE_MASSES = ["25", "27", "15", "10", "2.5", "1.5"]
ARTE_COMS = [["0", "0", "0"], ["-0.05", "0.006", "0.1"], ["-0.0203", "-0.0141", "0.070"], ["0", "0.019", "0"],
             ["0", "0", "0"], ["0", "0", "0.032"]]
ARTE_INERTIAS = [["0", "0.35", "0"], ["0.13", "0.524", "0.539"], ["0.066", "0.086", "0.0125"],
                 ["1.8e-3", "1.3e-3", "1.8e-3"], ["0.3e-3", "0.4e-3", "0.3e-3"], ["0.15e-3", "0.15e-3", "0.04e-3"]]


def arte() -> Robot:
    """The IRB 140 as ARTE gives it (robots/ABB/IRB140/parameters.m, A. Gil, 2012), in ARTE's own
    DH frames (joint 2 offset -pi/2, joint 6 offset +pi; q = 0 is the arm upright).

    Its authors warn that these dynamic parameters "do not correspond to the actual IRB 140 robot"
    and are "for educational purposes" (81 kg in all). Two of its inertias are values no real body
    has, both breaking the triangle inequality of the principal moments: link 1's (0, 0.35, 0), a
    lumped value of which only I_yy acts (about joint 1's axis), and link 3's (0.066, 0.086, 0.0125):
    0.066 + 0.0125 < 0.086. They are loaded as published (``physical=False``), without the warning
    :func:`robot_from_rows` would give, since this docstring says it.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # link 1's lumped inertia: said in the docstring
        return robot_from_rows("IRB 140 (ARTE parameters)", ARTE_DH, ARTE_MASSES, ARTE_COMS, ARTE_INERTIAS, GRAVITY,
                               physical=False)


# Robotics Toolbox for Python (P. Corke et al.), roboticstoolbox/models/DH/IRB140.py, after ARTE's
# frames without the offsets: masses (kg) of links 1-3 and a massless wrist, centres of mass (m) and
# full inertias (kg m^2) about them. The toolbox scales link 2's centre of mass by 1e3 instead of
# 1e-3 and leaves link 3's in mm; both are read here as the millimetres they are.
RTB_DH = [["0.070", "0.352", "-pi/2", "0"], ["0.360", "0", "0", "0"], ["0", "0", "-pi/2", "0"],
          ["0", "0.380", "pi/2", "0"], ["0", "0", "-pi/2", "0"], ["0", "0.065", "0", "0"]]
RTB_MASSES = ["34.65536", "15.99459", "20.86205", "0", "0", "0"]
RTB_COMS = [["0.02787", "0.04312", "-0.08903"], ["0.19829", "0.00973", "0.09243"], ["-0.00456", "-0.07996", "-0.00586"],
            ["0", "0", "0"], ["0", "0", "0"], ["0", "0", "0"]]
RTB_INERTIAS = [
    [["0.51205253974", "0.00136133588", "0.05130502072"], ["0.00136133588", "0.46407468859", "0.07033555604"],
     ["0.05130502072", "0.07033555604", "0.46274552612"]],
    [["0.0948179144", "-0.00385971277", "0.03793201701"], ["-0.00385971277", "0.32860416324", "-0.00108897086"],
     ["0.03793201701", "-0.00108897086", "0.27746300488"]],
    [["0.50006091595", "-0.00186325217", "0.00093487578"], ["-0.00186325217", "0.07515267069", "-0.01520413009"],
     ["0.00093487578", "-0.01520413009", "0.51542475434"]],
    ["0", "0", "0"], ["0", "0", "0"], ["0", "0", "0"]]


def rtb_irb140() -> Robot:
    """The IRB 140 as Robotics Toolbox for Python models it (``roboticstoolbox.models.DH.IRB140``),
    with its two unit slips corrected: link 2's centre of mass is scaled by 1e3 there (198 m from the
    joint) and link 3's is left in millimetres; both are read as millimetres here.

    Links 1-3 carry 34.7, 16.0 and 20.9 kg (71.5 kg in all); the wrist is massless, so M(q) is
    singular in its last three rows (forward dynamics needs rotor inertia or a wrist mass). No joint
    offsets: q = 0 has the upper arm horizontal, unlike :func:`datasheet`.

    How its centres of mass read: link 2's x = 0.19829 m is the Gazebo set's 0.1983 m measured from
    joint 2 along the upper arm (:func:`gazebo_irb140`), so it was most likely written from the
    shoulder, not in DH frame 2, whose origin is at the elbow: taken in frame 2, as published, it lies
    0.198 m beyond the elbow, and the joint-2 holding torque at q = 0 comes out about half as large
    again as with the value read from the shoulder (lesson 10 computes both). Link 3's y = -0.080 m
    puts its centre 80 mm off the arm's plane, probably for the same reason. Kept as published.
    """
    return robot_from_rows("IRB 140 (Robotics Toolbox parameters)", RTB_DH, RTB_MASSES, RTB_COMS, RTB_INERTIAS,
                           GRAVITY)

# The IRB 140 of a public ROS/Gazebo simulation package (S. Realpe Rua, Universidad Nacional de
# Colombia: GitSRealpe/abb_irb140_ros_sim, irb140_sim/urdf/irb140.xacro and irb140_joints.xacro).
# URDF: every joint frame has rpy = 0, so at q = 0 all link frames are parallel to the base; the
# joint origins are given here in the base frame at q = 0 (the sums of the URDF's joint offsets),
# each link's centre of mass in its link frame and its inertia (Ixx, Iyy, Izz, Ixy, Iyz, Ixz) about
# it, in kg and m. The fixed base (26.36 kg) carries no joint torque and is left out.
GAZEBO_JOINT_ORIGINS = [["0", "0", "0"], ["0.070", "0", "0.352"], ["0.070", "-0.065", "0.712"],
                        ["0.309", "0", "0.712"], ["0.450", "0", "0.712"], ["0.515", "0", "0.712"]]
GAZEBO_JOINT_AXES = [[0, 0, 1], [0, 1, 0], [0, 1, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0]]
GAZEBO_MASSES = ["34.56", "15.99", "16.9793", "3.7398", "0.3039", "0.0549"]
GAZEBO_COMS = [["0.0281", "0.0438", "0.2634"], ["-0.0097", "-0.0924", "0.1983"], ["0.0196", "0.0725", "-0.0057"],
               ["0.0726", "-0.0012", "-0.0014"], ["-0.0014", "0.0006", "-0.0002"], ["-0.013", "0", "0"]]
GAZEBO_INERTIAS = [["0.5087", "0.4612", "0.4567", "-0.0014", "-0.0688", "-0.0524"],
                   ["0.3286", "0.2775", "0.0948", "0.0010", "0.0379", "-0.0038"],
                   ["0.0682", "0.1990", "0.1823", "0.0063", "0.0007", "0.004"],
                   ["0.0073", "0.0153", "0.0172", "0.0004", "0", "-0.0001"],
                   ["0.001", "0.002", "0.001", "0", "0", "0"],
                   ["0.00001", "0.00001", "0.00001", "0", "0", "0"]]


def zero_pose_frames(dh: Sequence[Sequence[Any]]) -> list[sp.Matrix]:
    """The exact base-frame pose of every classic DH frame 0..n at q = 0 (theta = the offsets;
    T_{i-1,i} = Rz(theta) Tz(d) Tx(a) Rx(alpha), as in the module text)."""
    frames = [sp.eye(4)]
    for index, row in enumerate(dh, start=1):
        a, d, alpha, offset = _vector(row, 4, f"link {index} DH row (a, d, alpha, theta_offset)",
                                      angles=(False, False, True, True))
        c, s, ca, sa = sp.cos(offset), sp.sin(offset), sp.cos(alpha), sp.sin(alpha)
        frames.append(frames[-1] * sp.Matrix([[c, -s * ca, s * sa, a * c], [s, c * ca, -c * sa, a * s],
                                              [0, sa, ca, d], [0, 0, 0, 1]]))
    return frames


def gazebo_irb140() -> Robot:
    """The IRB 140 with the inertials of a public ROS/Gazebo simulation package, in the datasheet's
    DH frames (GitSRealpe/abb_irb140_ros_sim, irb140_sim/urdf/irb140.xacro; S. Realpe Rua).

    Its moving links weigh 34.56, 15.99, 16.98, 3.74, 0.30 and 0.055 kg (71.6 kg; with its 26.36 kg
    base, the real arm's 98 kg). The package does not say where they come from; they look
    CAD-derived (full inertia tensors, four significant digits). Robotics Toolbox's links 1 and 2
    (:func:`rtb_irb140`: 34.66, 15.99 kg) have its masses; its link 3 (20.86 kg) is this set's link 3
    with the wrist added (16.98 + 3.74 + 0.30 + 0.05 = 21.08 kg), not link 3 alone. The URDF's zero pose is the
    datasheet's home pose, so each link's centre of mass and inertia are carried from the URDF
    link frame (parallel to the base at q = 0) into the DH frame of :func:`datasheet` exactly:
    r_DH = R^T (p_joint + r_URDF - o), I_DH = R^T I R, with R, o frame i's pose at q = 0.

    Example:
        >>> round(gazebo_irb140().links[1].com[0], 4)  # along the upper arm, from the elbow
        -0.1617
    """
    frames = zero_pose_frames(DATASHEET_DH)
    coms, inertias = [], []
    for index in range(6):
        where = f"Gazebo link {index + 1}"
        joint = sp.Matrix(_vector(GAZEBO_JOINT_ORIGINS[index], 3, f"{where} joint origin"))
        com = sp.Matrix(_vector(GAZEBO_COMS[index], 3, f"{where} com"))
        xx, yy, zz, xy, yz, xz = _vector(GAZEBO_INERTIAS[index], 6, f"{where} inertia")
        inertia = sp.Matrix([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        rotation, origin = frames[index + 1][:3, :3], frames[index + 1][:3, 3]
        coms.append(list(rotation.T * (joint + com - origin)))
        inertias.append((rotation.T * inertia * rotation).tolist())
    return robot_from_rows("IRB 140 (Gazebo package, CAD inertials)", DATASHEET_DH, GAZEBO_MASSES, coms, inertias,
                           GRAVITY)



# The Franka Emika Panda as Robotics Toolbox for Python models it (roboticstoolbox.models.DH.Panda,
# modified DH, P. Corke et al.): rows (a_{i-1}, d_i, alpha_{i-1}, offset), masses (kg) and inertias
# [Ixx, Iyy, Izz, Ixy, Iyz, Ixz] (kg m^2) about each centre of mass; that model gives no centres of
# mass, so they are at the frame origins here too.
PANDA_DH = [["0", "0.333", "0", "0"], ["0", "0", "-pi/2", "0"], ["0", "0.316", "pi/2", "0"],
            ["0.0825", "0", "pi/2", "0"], ["-0.0825", "0.384", "-pi/2", "0"], ["0", "0", "pi/2", "0"],
            ["0.088", "0.107", "pi/2", "0"]]
PANDA_MASSES = ["4.970684", "0.646926", "3.228604", "3.587895", "1.225946", "1.666555", "0.735522"]
PANDA_INERTIAS = [  # Ixx, Iyy, Izz, Ixy, Iyz, Ixz
    ["7.03370e-01", "7.06610e-01", "9.11700e-03", "-1.39000e-04", "1.91690e-02", "6.77200e-03"],
    ["7.96200e-03", "2.81100e-02", "2.59950e-02", "-3.92500e-03", "7.04000e-04", "1.02540e-02"],
    ["3.72420e-02", "3.61550e-02", "1.08300e-02", "-4.76100e-03", "-1.28050e-02", "-1.13960e-02"],
    ["2.58530e-02", "1.95520e-02", "2.83230e-02", "7.79600e-03", "8.64100e-03", "-1.33200e-03"],
    ["3.55490e-02", "2.94740e-02", "8.62700e-03", "-2.11700e-03", "2.29000e-04", "-4.03700e-03"],
    ["1.96400e-03", "4.35400e-03", "5.43300e-03", "1.09000e-04", "3.41000e-04", "-1.15800e-03"],
    ["1.25160e-02", "1.00270e-02", "4.81500e-03", "-4.28000e-04", "-7.41000e-04", "-1.19600e-03"],
]


def panda() -> Robot:
    """The 7-joint Franka Emika Panda in modified DH, with the parameters of Robotics Toolbox for
    Python's ``models.DH.Panda`` (kinematics from Franka's documentation; masses and inertias about
    the centres of mass as that model gives them, centres of mass at the frame origins since it
    gives none; the massless tool offset left out). A 7-axis arm for the derivation benchmarks.

    Example:
        >>> panda().dof, panda().convention
        (7, 'modified')
    """
    inertias = [[[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]] for xx, yy, zz, xy, yz, xz in PANDA_INERTIAS]
    return robot_from_rows("Franka Emika Panda (Robotics Toolbox parameters)", PANDA_DH, PANDA_MASSES,
                           [["0", "0", "0"]] * 7, inertias, GRAVITY, convention="modified")


@dataclass(frozen=True)
class Payload:
    """A rigid load fixed to the last link: its mass (kg), centre of mass (m) in the last link's
    frame (the flange frame for classic DH) and inertia about that centre of mass (kg m², the
    frame's axes). The IRB 140 is rated for 6 kg."""

    mass: sp.Expr
    com: tuple[sp.Expr, sp.Expr, sp.Expr]
    inertia: tuple[tuple[sp.Expr, ...], ...]


def payload(mass: Any, com: Any = (0, 0, 0), inertia: Any = (0, 0, 0)) -> Payload:
    """A validated :class:`Payload` (a point mass at the flange origin by default).

    Example:
        >>> payload(6, com=[0, 0, "0.1"]).com
        (0, 0, 1/10)
    """
    load = Payload(exact(mass, "payload mass"), _vector(com, 3, "payload com"), _inertia(inertia, "payload inertia"))
    if not load.mass.free_symbols and load.mass <= 0:
        raise ValueError(f"payload mass: {load.mass} kg; a payload needs a positive mass (no payload: leave it out)")
    problems = inertia_problems([[float(x) for x in row] for row in load.inertia])
    if problems and any(x != 0 for row in load.inertia for x in row):
        raise ValueError(f"payload inertia: {'; '.join(problems)}; no real body has this inertia")
    return load


def with_payload(robot: Robot, load: Payload) -> Robot:
    """``robot`` carrying ``load`` on its last link: that link's mass, centre of mass and inertia
    become those of the two bodies together (inertias moved to the common centre of mass by the
    parallel-axis theorem), exactly, so every route — RNEA, derivation, code, simulation — sees it.

    Example:
        >>> arm = with_payload(planar_2link(), payload(1, com=[1, 0, 0]))
        >>> arm.links[1].mass, arm.links[1].com
        (2, (1/4, 0, 0))
    """
    if not isinstance(load, Payload):
        raise ValueError(f"load: expected a Payload (irb140.models.payload(mass, com, inertia)), got {load!r}")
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


def planar_2link(
    l1: Any = "1", l2: Any = "1", lc1: Any = "0.5", lc2: Any = "0.5",
    m1: Any = "1", m2: Any = "1", i1: Any = "0.1", i2: Any = "0.1", g: Any = "9.81",
) -> Robot:
    """The textbook two-link planar arm (Spong, Hutchinson & Vidyasagar, section 7.4).

    Joints about z, links in the x-y plane, gravity g along -y. Link i has length ``li``, its
    centre of mass ``lci`` from joint i, and moment of inertia ``ii`` about the z axis through its
    centre of mass (a thin rod: I = diag(0, ii, ii)). In classic DH frame i sits at the *end* of
    link i, so the centre of mass is at x = lci - li in frame i.
    """
    l1, l2, lc1, lc2 = (exact(v, name) for v, name in ((l1, "l1"), (l2, "l2"), (lc1, "lc1"), (lc2, "lc2")))
    i1, i2 = exact(i1, "i1"), exact(i2, "i2")
    return robot_from_rows(
        "planar 2-link",
        [[l1, 0, 0, 0], [l2, 0, 0, 0]],
        [m1, m2],
        [[lc1 - l1, 0, 0], [lc2 - l2, 0, 0]],
        [[0, i1, i1], [0, i2, i2]],
        gravity=[0, -exact(g, "g"), 0],
    )


def _random_rotation(rng: random.Random) -> sp.Matrix:
    """An exact rational rotation: the Cayley transform (I - S)(I + S)^-1 of a rational skew S."""
    x, y, z = (sp.Rational(rng.randint(-5, 5), 10) for _ in range(3))
    skew = sp.Matrix([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return (sp.eye(3) - skew) * (sp.eye(3) + skew).inv()


def random_chain(n: int, seed: int = 0, convention: str = "classic") -> Robot:
    """A random but physically valid n-joint revolute chain with exact rational parameters.

    Twists are multiples of pi/2 (as in almost all industrial arms), lengths and offsets up to
    0.5 m, masses 0.5-10 kg, and each inertia that of a solid box turned by a random rotation,
    so it is full (not diagonal), positive definite and obeys the triangle inequality.
    Gravity is [0, 0, -9.81].
    """
    if n < 1:
        raise ValueError(f"n: a chain needs at least 1 joint, got {n}")
    rng = random.Random(seed)

    def length():
        return sp.Rational(rng.randint(0, 50), 100)

    dh, masses, coms, inertias = [], [], [], []
    for _ in range(n):
        dh.append([length(), length(), sp.pi / 2 * rng.choice([-1, 0, 1]), 0])
        mass = sp.Rational(rng.randint(5, 100), 10)
        masses.append(mass)
        coms.append([sp.Rational(rng.randint(-10, 10), 100) for _ in range(3)])
        bx, by, bz = (sp.Rational(rng.randint(2, 40), 100) for _ in range(3))
        box = sp.diag(by**2 + bz**2, bx**2 + bz**2, bx**2 + by**2) * mass / 12
        rotation = _random_rotation(rng)
        inertias.append((rotation * box * rotation.T).tolist())
    return robot_from_rows(f"random {n}-link (seed {seed})", dh, masses, coms, inertias,
                           gravity=GRAVITY, convention=convention)


# --- symbolic parameters --------------------------------------------------------------------------

# The ten barycentric inertial parameters of a link (Khalil's and SymPyBotics' names): the mass, the
# first moment h = m r, and the inertia about the link frame's origin.
INERTIAL_NAMES = ("m", "mx", "my", "mz", "XX", "XY", "XZ", "YY", "YZ", "ZZ")


def inertial_symbols(link_number: int) -> tuple[sp.Symbol, ...]:
    """The ten symbols m_i, mx_i, my_i, mz_i, XX_i, XY_i, XZ_i, YY_i, YZ_i, ZZ_i of link ``i`` (1-based)."""
    return tuple(sp.Symbol(f"{name}{link_number}", real=True) for name in INERTIAL_NAMES)


def barycentric_parameters(link: Link) -> tuple[sp.Expr, ...]:
    """(m, m r_x, m r_y, m r_z, XX, XY, XZ, YY, YZ, ZZ) of a link, in the order of ``INERTIAL_NAMES``.

    The inertia entries are about the link frame's origin, by the parallel-axis theorem
    I_o = I_c + m (r.r E - r r^T); the dynamics is linear in these ten numbers.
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
    """``robot`` with symbols for its inertial parameters (and, with ``lengths=True``, its lengths).

    Each link gets the ten barycentric symbols of :func:`inertial_symbols`; its centre of mass
    and inertia become r = h/m and I_c = I_o - (h.h E - h h^T)/m, so that the RNEA in barycentric
    form sees exactly m, h and I_o. With ``lengths=True`` every non-zero a_i, d_i becomes a symbol
    (zeros stay zero: they are the arm's structure). Twists, joint offsets and gravity stay
    numeric (the canonical form needs twists that are multiples of pi/2). ``symbolic.subs(
    parameter_values(robot, lengths))`` gives back ``robot``'s numbers exactly.

    Example:
        >>> from irb140.models import planar_2link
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
                          inertia=tuple(tuple(centre[r, c] for c in range(3)) for r in range(3))))
    suffix = "symbolic inertial parameters and lengths" if lengths else "symbolic inertial parameters"
    return replace(robot, name=f"{robot.name}, {suffix}", links=tuple(links))


def parameter_values(robot: Robot, lengths: bool = False) -> dict[sp.Symbol, sp.Expr]:
    """The exact values of :func:`symbolic_robot`'s symbols for ``robot`` (a numeric robot)."""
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
    by X_i = Tx(a_i) Rx(alpha_i) (classic frame i = modified frame i * X_i), so each centre of mass
    becomes ``Rx(alpha_i) r + [a_i, 0, 0]`` and each inertia ``Rx(alpha_i) I Rx(alpha_i)^T``.
    The last classic transform Tx(a_n) Rx(alpha_n) becomes a fixed tool offset, which carries no
    mass and so changes no torque.
    """
    if robot.convention != "classic":
        raise ValueError(f"convention: {robot.name!r} is already {robot.convention!r}; give a classic-DH robot")
    links = []
    previous_a, previous_alpha = sp.Integer(0), sp.Integer(0)
    for link in robot.links:
        c, s = sp.cos(link.alpha), sp.sin(link.alpha)
        rx = sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])
        com = rx * sp.Matrix(link.com) + sp.Matrix([link.a, 0, 0])
        inertia = rx * sp.Matrix(link.inertia) * rx.T
        links.append(Link(
            a=previous_a, d=link.d, alpha=previous_alpha, theta_offset=link.theta_offset, mass=link.mass,
            com=tuple(com),
            inertia=tuple(tuple(inertia[r, col] for col in range(3)) for r in range(3)),
        ))
        previous_a, previous_alpha = link.a, link.alpha
    return Robot(name=f"{robot.name}, modified DH", links=tuple(links), gravity=robot.gravity,
                 convention="modified")


def dh_table(robot: Robot) -> str:
    """The DH rows and mass properties of ``robot`` as a Markdown table (angles as multiples of pi)."""

    def text(value):
        return str(value) if value.has(sp.pi) or value.free_symbols else f"{float(value):g}"

    if robot.convention == "classic":
        header = "| link | a_i (m) | d_i (m) | alpha_i (rad) | theta_i | mass (kg) | CoM (m) | inertia diag (kg m^2) |"
    else:
        header = "| link | a_{i-1} (m) | d_i (m) | alpha_{i-1} (rad) | theta_i | mass (kg) | CoM (m) | inertia diag (kg m^2) |"
    lines = [header, "|" + "---|" * 8]
    for i, link in enumerate(robot.links, start=1):
        theta = f"q{i}" if link.theta_offset == 0 else f"q{i} + ({link.theta_offset})"
        diagonal = ", ".join(text(link.inertia[k][k]) for k in range(3))
        com = ", ".join(text(x) for x in link.com)
        lines.append(f"| {i} | {text(link.a)} | {text(link.d)} | {text(link.alpha)} | {theta} | {text(link.mass)} "
                     f"| [{com}] | {diagonal} |")
    return "\n".join(lines)

__all__ = [
    "arte", "ARTE_COMS", "ARTE_DH", "ARTE_INERTIAS", "ARTE_MASSES", "barycentric_parameters", "COMS", "check_real", "CONVENTIONS",
    "datasheet", "DATASHEET_DH", "dh_table", "exact", "GAZEBO_COMS", "GAZEBO_INERTIAS", "gazebo_irb140",
    "GAZEBO_JOINT_AXES", "GAZEBO_JOINT_ORIGINS", "GAZEBO_MASSES", "GRAVITY", "inertia_problems", "INERTIAL_NAMES",
    "inertial_symbols", "INERTIAS", "Link", "MASSES", "NumericLink", "panda", "PANDA_DH", "PANDA_INERTIAS",
    "PANDA_MASSES", "paper", "PAPER_DH", "parameter_values", "parse_number", "Payload", "payload", "planar_2link",
    "random_chain", "Robot", "robot_from_rows", "RTB_COMS", "RTB_DH", "RTB_INERTIAS", "rtb_irb140", "RTB_MASSES",
    "segment_midpoints", "substitution", "symbolic_robot", "to_modified", "whole_number", "with_payload", "zero_pose_frames",
]
