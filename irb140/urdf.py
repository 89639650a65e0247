"""URDF robots in and out (beyond the paper): any serial arm of revolute and prismatic joints read from a URDF
file into an exact :class:`irb140.robot.Robot`, and every robot written out as URDF.

**In.** :func:`robot_from_urdf` follows the chain of joints from a base link to a tip link. Fixed
joints are merged into the link they hang on (their inertials summed about a common centre of
mass); joints that branch off the chain, or hang beyond the tip, are held at zero and their links
merged likewise (as Pinocchio's ``buildReducedModel`` does), said in a :class:`UrdfWarning` that
names them and the mass lumped. The joint frames are then rewritten as modified (Craig) DH rows,
exactly: URDF decimals become rationals (``0.089159`` -> 89159/1000000) and an angle that is a
multiple of pi/2 to the precision the file prints it (``1.57079632679``, ``1.57``) is that multiple
(each listed in ``Robot.snapped_angles``, those moved by more than ``SNAP_NOTICE`` in a warning;
``snap_angles=False`` takes the file as written), so the canonical derivation, code generation,
Lagrange, the regressor and the viewer work on the result as on the IRB 140. Each link's inertial
is moved into its DH frame by the fixed transform between the two frames (both turn with the
joint). Frame 0 is the URDF's base link where its axes allow a DH row to the first joint, else
the first joint's frame at q = 0, with gravity rotated into it: by default the world's -z, taken
through the joints above the base where the base is not the root (a tilted mount).

Revolute, continuous and prismatic joints are read (a prismatic joint becomes a DH row whose
d_i + q_i slides), with any ``xyz``, ``rpy`` and ``axis``. Where every frame turns by multiples of
pi/2 about coordinate axes (the UR arms, the Panda, most industrial arms) the rewriting is exact.
Otherwise (an ``rpy`` of 0.3 rad, an axis ``0 0.6 0.8``, a twist of pi/4) it is done in floats and
each DH angle becomes the rotation ``2 atan(t)``, t rational, nearest it (within about 1e-16 rad;
its cosine and sine are rational, so the canonical form holds it exactly), each length the
shortest decimal within a double's noise of it (so that the file's decimals come back: 0.0775,
not 0.07750000000000001), checked to rebuild every joint frame to ``REBUILD_TOLERANCE``: the model
is then exact for a robot within double precision of the file's. So is an arm whose exact rows
have an irrational length (parallel axes offset diagonally, sqrt(2)/5), with a warning. A
floating or planar joint, a mimic joint, a closed loop or a cycle of joints on the chain is
refused with an error that names the joints; the default tip stops before one.

**Untrusted input.** The XML is parsed by expat with ``defusedxml``'s guards (no entity expansion,
no external entities or DTDs: a "billion laughs" file is refused, not expanded) and, as urdfdom,
without namespace processing (an undeclared ``drake:`` prefix is part of a name; blank lines
before the ``<?xml`` declaration are skipped; an unexpanded xacro file is refused with a hint) in
the encoding its XML declaration names (UTF-8 by default; a file not valid in it is refused), the file must be under
``MAX_BYTES`` and hold at most ``MAX_ELEMENTS`` links and joints, and every number is read as
urdfdom (Pinocchio's and ROS's parser) reads it, a C decimal with an optional exponent in ASCII
digits, then exactly by :func:`irb140.robot.exact` (text never reaches ``sympify``): ``pi``,
``1/2``, other digits or a no-break space are refused with the field named, not read as numbers
urdfdom would not see. Lengths beyond ``MAX_LENGTH`` (10^6 m), limits with lower > upper or a
negative velocity or effort, two joints of one name and joint axes shorter than ``MIN_AXIS`` are
refused too. A mesh file is read only from inside the folders named (:func:`urdf_visual_parts`).

**Out.** :func:`to_urdf` (:mod:`irb140.urdf_writer`, re-exported here) writes a robot as one URDF
link per DH frame and one joint per DH row, below a ``world`` link turned so that its -z is the
robot's gravity: the row's fixed part as the joint's ``origin``, the
axis ``0 0 1``, the centre of mass and inertia as the link's ``inertial``, the robot's ranges,
speeds and torques as ``limit`` (a torque it does not state as ``UNRATED_EFFORT``, marked as no
rating) and a drive train's friction as ``dynamics``, built with ElementTree from names and
numbers it checks first. Reading it back gives the same dynamics.

**Plausibility.** :func:`robot_from_urdf` warns (:class:`irb140.plausibility.ImplausibleInertiaWarning`)
about a link whose radius of gyration exceeds the reach of its own meshes and shapes, which no
body inside them can have; :func:`inertial_checks` lists every link's (a link without geometry
is not checked).
"""

from __future__ import annotations

import math
import os
import re
import warnings
from dataclasses import dataclass, replace
from fractions import Fraction
from pathlib import Path
from typing import Any, Sequence
from xml.etree.ElementTree import TreeBuilder
from xml.parsers import expat

import numpy as np
import sympy as sp
from defusedxml.common import DefusedXmlException, DTDForbidden, EntitiesForbidden, ExternalReferenceForbidden

from .plausibility import (
    MESH_TOLERANCE,
    Drawing,
    ImplausibleInertiaWarning,
    InertialCheck,
    inertial_check,
    largest_moment,
    points_reach,
    shape_reach,
    stl_vertices,
)
from .robot import canonical_angle, exact, Robot, robot_from_rows
from .urdf_writer import MAX_LENGTH, modified_dh_transform, to_urdf, UNRATED_EFFORT, UrdfError, UrdfWarning

MAX_BYTES = 5_000_000  # a URDF of an arm is tens of kB; its meshes are separate files
MAX_ELEMENTS = 1000  # links and joints, each
MIN_AXIS = 1e-9  # a joint axis shorter than this gives no direction that doubles can normalise reliably
_SPACE = " \t\n\r\f\v"  # ASCII white space: what C's strtod skips; a no-break space is no separator to urdfdom
_DECIMAL = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")  # strtod's decimals, ASCII digits
MOVING = ("revolute", "continuous", "prismatic")
REFUSED = {"floating": "a floating joint (a free base)",
           "planar": "a planar joint", "mimic": "a mimic joint (it follows another joint)"}
SNAP_NOTICE = 1e-9  # rad: a snap larger than this is warned of (1.57079632679, 5e-12 short of pi/2, is recorded only)


@dataclass(frozen=True)
class SnappedAngle:
    """An angle of a URDF read as the multiple of pi/12 it is at the precision the file prints it
    (``1.57`` as pi/2): kept on the robot as ``Robot.snapped_angles`` (:func:`robot_from_urdf`).

    Parameters
    ----------
    field : str
        Where it is written (``"joint 'j1' origin rpy[0]"``).
    written : str
        The file's text.
    value : str
        The multiple of pi it was read as (``"pi/2"``).
    amount : float
        ``value - written`` (rad).

    Examples
    --------
    >>> read_urdf(PENDULUM)[2][0].snapped[0].value
    'pi/2'
    """

    field: str
    written: str
    value: str
    amount: float


@dataclass(frozen=True)
class UrdfJoint:
    """One ``<joint>`` of a URDF, checked and exact (:func:`read_urdf`).

    Parameters
    ----------
    name, kind : str
        Its name and type (``revolute``, ``continuous``, ``prismatic``, ``fixed``; ``floating``,
        ``planar`` and ``mimic`` are read but refused on an arm's chain).
    parent, child : str
        The links it joins.
    xyz : tuple of sympy.Expr
        Its origin's translation (m), the file's decimals as rationals.
    rpy : tuple of sympy.Expr
        Its origin's roll, pitch, yaw (rad): multiples of pi/12 where the file's decimals are
        (:func:`_angle_of`), else those decimals.
    axis : tuple of sympy.Expr
        Its axis in its frame: a unit vector where it is a coordinate axis, else as written.
    lower, upper, velocity, effort : float or None
        Its ``limit`` (rad, rad/s, N m); None where the file gives none. Checked: lower <= upper,
        velocity and effort >= 0.
    snapped : tuple of SnappedAngle
        The angles of its ``origin`` read as multiples of pi/12.

    Examples
    --------
    >>> read_urdf(PENDULUM)[2][0].rpy
    (pi/2, 0, 0)
    """

    name: str
    kind: str
    parent: str
    child: str
    xyz: tuple
    rpy: tuple
    axis: tuple
    lower: float | None
    upper: float | None
    velocity: float | None
    effort: float | None
    snapped: tuple = ()


@dataclass(frozen=True)
class UrdfLink:
    """One ``<link>``'s ``inertial``, in the link's frame (the inertial's own rotation applied), exact.

    Parameters
    ----------
    name : str
        The link's name.
    mass : sympy.Expr
        Its mass (kg).
    com : tuple of sympy.Expr
        Its centre of mass (m).
    inertia : sympy.Matrix
        Its inertia about the centre of mass (kg m^2).
    visuals : tuple of UrdfVisual
        Its ``<visual>`` shapes, for the viewer.
    collisions : tuple of UrdfVisual
        Its ``<collision>`` shapes (those that can be read), a bound of its size for
        :func:`inertial_checks`.
    unread_collisions : int
        How many of its ``<collision>`` elements could not be read (then they bound nothing).
    snapped : tuple of SnappedAngle
        The angles of its inertial's ``origin`` read as multiples of pi/12.

    Examples
    --------
    >>> read_urdf(PENDULUM)[1]["rod"].com
    (1/2, 0, 0)
    """

    name: str
    mass: sp.Expr
    com: tuple
    inertia: sp.Matrix
    visuals: tuple = ()  # UrdfVisual, for the viewer
    collisions: tuple = ()  # UrdfVisual, for the size of the body (inertial_checks)
    unread_collisions: int = 0
    snapped: tuple = ()


@dataclass(frozen=True)
class UrdfVisual:
    """One ``<visual>`` of a link: a mesh file or a box, cylinder or sphere, placed in the link frame.

    Parameters
    ----------
    kind : {"mesh", "box", "cylinder", "sphere"}
        The geometry.
    size : tuple of float
        The mesh's scale (3), the box's sides (3), the cylinder's (radius, length), the sphere's (radius,).
    filename : str
        The mesh's file as the URDF names it (``package://...`` or a relative path); "" for shapes.
    origin : tuple of float
        The visual's ``xyz`` then ``rpy`` in the link frame (m, rad; any angle: it moves no mass).
    rgba : tuple of float or None
        Its ``<material>`` colour (red, green, blue, alpha in [0, 1]), its own or that of the
        ``<material>`` of the robot it names; None where it has none.

    Examples
    --------
    >>> read_urdf(PENDULUM)[1]["rod"].visuals[0].kind
    'cylinder'
    """

    kind: str
    size: tuple
    filename: str
    origin: tuple
    rgba: tuple | None = None


def _number(text: str | None, where: str, default: str | None = None) -> sp.Expr:
    """A number of the file, exactly, read as urdfdom reads it: a decimal with an optional exponent
    (``-0.5``, ``1.``, ``.25``, ``3e-4``) in ASCII digits, with ASCII white space around it; not
    ``pi``, ``1/2``, ``nan``, ``0x1p3``, other digits or a no-break space."""
    if text is None:
        if default is None:
            raise UrdfError(f"{where}: missing; give a number")
        text = default
    stripped = text.strip(_SPACE)
    if "${" in stripped or "$(" in stripped:
        raise UrdfError(f"{where}: {text!r} is an unexpanded xacro expression; this is a .xacro file: expand it into "
                        "URDF first with xacro (`xacro robot.urdf.xacro > robot.urdf`, ROS's xacro package or "
                        "`pip install xacro`)")
    if not _DECIMAL.fullmatch(stripped):
        raise UrdfError(f"{where}: cannot read {text!r} as a number; URDF readers (urdfdom) read decimals such as "
                        "0.352, -1.5e-3 or 2 in ASCII digits, not pi, fractions, units or other digits: write the "
                        "decimal")
    try:
        return exact(stripped, where)
    except ValueError as error:
        raise UrdfError(str(error)) from None


def _words(text: str) -> list[str]:
    """The numbers of a list attribute (``xyz="0 0 1"``), split at ASCII white space only."""
    stripped = text.strip(_SPACE)
    return re.split(f"[{_SPACE}]+", stripped) if stripped else []


def _bounded(values: Sequence[sp.Expr], where: str) -> tuple:
    """Lengths within ``MAX_LENGTH``: a centre of mass or origin 1e200 m out is a slip (of units, or
    an attack), and would drive the dynamics to infinity."""
    for k, value in enumerate(values):
        if abs(float(value)) > MAX_LENGTH:
            raise UrdfError(f"{where}[{k}]: {float(value):g} m is beyond {MAX_LENGTH:g} m, which no robot reaches (its "
                            "dynamics would overflow); check the units")
    return tuple(values)


def _angle_of(text: str, where: str, snap: bool = True) -> sp.Expr:
    """An angle of the file: an exact multiple of pi/12 where it is one at the precision the file
    prints it (``1.57079632679``, within 5e-12, or ``1.5708`` is pi/2; a quarter turn needs 3
    significant digits, ``1.57``, another multiple of 15 degrees 6, ``0.785398`` for pi/4, so that a
    ``0.5`` or ``1.6`` the author meant is not read as pi/6 or pi/2), else the file's decimal itself
    as a rational number of radians (a *general* angle, :func:`_is_general`); with ``snap`` False
    always the decimal."""
    value = float(_number(text, where))
    if not snap:
        return _number(text, where)
    if value == 0:
        return sp.Integer(0)
    mantissa = text.strip(_SPACE).lower().split("e")[0].lstrip("+-")
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    digits = len(mantissa.replace(".", "").lstrip("0"))
    twelfths = round(value / (math.pi / 12))
    close = abs(value - twelfths * math.pi / 12) <= 0.5 * 10.0 ** -decimals + 1e-15 * abs(value)
    if not (close and digits >= (3 if twelfths % 6 == 0 else 6)):
        return _number(text, where)
    return sp.pi * sp.Rational(twelfths, 12)


def _is_general(angle: sp.Expr) -> bool:
    """An angle :func:`_angle_of` kept as the file's decimal: not a multiple of pi/12."""
    return angle != 0 and not angle.has(sp.pi)


def _triple(text: str | None, where: str, default: str) -> list[str]:
    parts = _words(text if text is not None else default)
    if len(parts) != 3:
        raise UrdfError(f"{where}: expected 3 numbers, got {text!r}")
    return parts


def _rotation(rpy: Sequence[sp.Expr]) -> sp.Matrix:
    """R = Rz(yaw) Ry(pitch) Rx(roll), the URDF convention, exactly."""
    roll, pitch, yaw = rpy
    return sp.rot_axis3(-yaw) * sp.rot_axis2(-pitch) * sp.rot_axis1(-roll)  # SymPy's rot_axis are passive


def _transform(xyz: Sequence[sp.Expr], rpy: Sequence[sp.Expr]) -> sp.Matrix:
    T = sp.eye(4)
    T[:3, :3] = _rotation(rpy)
    T[:3, 3] = sp.Matrix(xyz)
    return T


def _origin(element, where: str, snap: bool = True) -> tuple[tuple, tuple, tuple]:
    """An ``origin``'s xyz and rpy, exact, and the angles snapped to multiples of pi/12
    (:class:`SnappedAngle`; one whose double is the multiple's is no change and is not listed)."""
    origin = element.find("origin")
    xyz = _triple(None if origin is None else origin.get("xyz"), f"{where} origin xyz", "0 0 0")
    texts = _triple(None if origin is None else origin.get("rpy"), f"{where} origin rpy", "0 0 0")
    rpy = tuple(_angle_of(v, f"{where} origin rpy[{k}]", snap) for k, v in enumerate(texts))
    snapped = tuple(SnappedAngle(f"{where} origin rpy[{k}]", text.strip(_SPACE), str(angle),
                                 float(angle) - float(text.strip(_SPACE)))
                    for k, (text, angle) in enumerate(zip(texts, rpy))
                    if angle.has(sp.pi) and float(angle) != float(text.strip(_SPACE)))
    return (_bounded([_number(v, f"{where} origin xyz[{k}]") for k, v in enumerate(xyz)], f"{where} origin xyz"),
            rpy, snapped)


def _floats(text: str | None, where: str, count: int, default: str, bounded: bool = False) -> tuple[float, ...]:
    parts = _words(text if text is not None else default)
    if len(parts) != count:
        raise UrdfError(f"{where}: expected {count} numbers, got {text!r}")
    values = [_number(v, f"{where}[{k}]") for k, v in enumerate(parts)]
    return tuple(float(v) for v in (_bounded(values, where) if bounded else values))


def _visuals(element, where: str, materials: dict) -> tuple:
    return tuple(replace(_shape(visual, f"{where} visual {k + 1}"), rgba=_colour(visual, f"{where} visual {k + 1}", materials))
                 for k, visual in enumerate(element.findall("visual")))


def _rgba(material, where: str) -> tuple | None:
    """A ``<material>``'s own ``<color rgba=...>``: four numbers in [0, 1] (as urdfdom asks), or None."""
    colour = None if material is None else material.find("color")
    if colour is None:
        return None
    values = _floats(colour.get("rgba"), f"{where} material color rgba", 4, "")
    if not all(0.0 <= v <= 1.0 for v in values):
        raise UrdfError(f"{where} material color rgba: {values} must each be in [0, 1] (red, green, blue, alpha)")
    return values


def _materials(root) -> dict[str, tuple]:
    """The colours of the robot's named ``<material>`` elements, which visuals may name."""
    found = {}
    for material in root.findall("material"):
        rgba = _rgba(material, f"material {material.get('name')!r}")
        if material.get("name") and rgba is not None:
            found[material.get("name")] = rgba
    return found


def _colour(visual, where: str, materials: dict) -> tuple | None:
    """A visual's colour: its material's own, else that of the robot's material it names."""
    material = visual.find("material")
    own = _rgba(material, where)
    return own if own is not None or material is None else materials.get(material.get("name"))


def _shape(visual, here: str) -> UrdfVisual:
    """One ``<visual>`` (or ``<collision>``): its origin and geometry, checked."""
    origin = visual.find("origin")
    placed = (_floats(None if origin is None else origin.get("xyz"), f"{here} origin xyz", 3, "0 0 0", bounded=True)
              + _floats(None if origin is None else origin.get("rpy"), f"{here} origin rpy", 3, "0 0 0"))
    geometry = visual.find("geometry")
    shape = None if geometry is None or len(geometry) == 0 else geometry[0]
    if shape is None or shape.tag not in ("mesh", "box", "cylinder", "sphere"):
        raise UrdfError(f"{here}: needs <geometry> with a mesh, box, cylinder or sphere")
    if shape.tag == "mesh":
        if not shape.get("filename"):
            raise UrdfError(f"{here}: <mesh> without a filename")
        size = _floats(shape.get("scale"), f"{here} mesh scale", 3, "1 1 1", bounded=True)
    elif shape.tag == "box":
        size = _floats(shape.get("size"), f"{here} box size", 3, "", bounded=True)
    elif shape.tag == "cylinder":
        size = (_floats(shape.get("radius"), f"{here} cylinder radius", 1, "", bounded=True)
                + _floats(shape.get("length"), f"{here} cylinder length", 1, "", bounded=True))
    else:
        size = _floats(shape.get("radius"), f"{here} sphere radius", 1, "", bounded=True)
    if any(not (math.isfinite(x) and x > 0) for x in size):
        raise UrdfError(f"{here}: sizes must be positive, got {size}")
    return UrdfVisual(shape.tag, size, shape.get("filename") or "", placed)


def _collisions(element, where: str) -> tuple[tuple, int]:
    """The ``<collision>`` shapes that can be read, and how many cannot; one that cannot is left out
    (they are only a bound of the body's size, for :func:`inertial_checks`, and no reader here refused
    them before)."""
    shapes, unread = [], 0
    for k, collision in enumerate(element.findall("collision")):
        try:
            shapes.append(_shape(collision, f"{where} collision {k + 1}"))
        except UrdfError:
            unread += 1
    return tuple(shapes), unread


def _rounded_symmetric(matrix) -> sp.Matrix:
    """A symmetric 3x3 (an inertia) of floats or irrational entries as rationals of its doubles, each
    pair from the upper triangle (so that it stays symmetric), each the shortest decimal within the
    noise of its largest entry (:func:`_short_decimal`), and float noise below 1e-12 of it as 0."""
    values = np.array([[float(matrix[r, c]) for c in range(3)] for r in range(3)])
    scale = np.abs(values).max()
    upper = [[sp.Integer(0) if abs(values[r, c]) < 1e-12 * scale else _short_decimal(values[r, c], scale)
              for c in range(3)] for r in range(3)]
    return sp.Matrix([[upper[min(r, c)][max(r, c)] for c in range(3)] for r in range(3)])


def _link(element, materials: dict, snap: bool = True) -> UrdfLink:
    name = element.get("name")
    inertial = element.find("inertial")
    visuals = _visuals(element, f"link {name!r}", materials)
    collisions, unread = _collisions(element, f"link {name!r}")
    if inertial is None:
        return UrdfLink(name, sp.Integer(0), (0, 0, 0), sp.zeros(3, 3), visuals, collisions, unread)
    where = f"link {name!r} inertial"
    mass_element = inertial.find("mass")
    mass = _number(None if mass_element is None else mass_element.get("value"), f"{where} mass")
    if mass < 0:
        raise UrdfError(f"{where} mass: {mass} kg is negative; give the link's mass (>= 0)")
    xyz, rpy, snapped = _origin(inertial, where, snap)
    tensor = inertial.find("inertia")
    entries = {key: _number(None if tensor is None else tensor.get(key), f"{where} inertia {key}", "0")
               for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    I = sp.Matrix([[entries["ixx"], entries["ixy"], entries["ixz"]], [entries["ixy"], entries["iyy"], entries["iyz"]],
                   [entries["ixz"], entries["iyz"], entries["izz"]]])
    R = _rotation(rpy)
    inertia = R * I * R.T
    if any(_is_general(angle) for angle in rpy):  # cos(0.3) is no rational: the turned inertia to double precision
        inertia = _rounded_symmetric(inertia)
    return UrdfLink(name, mass, xyz, inertia, visuals, collisions, unread, snapped)


def _joint(element, snap: bool = True) -> UrdfJoint:
    name, kind = element.get("name"), element.get("type")
    where = f"joint {name!r}"
    if not name:
        raise UrdfError("a <joint> without a name; give each joint a name")
    if kind not in MOVING + ("fixed",) + tuple(REFUSED):
        raise UrdfError(f"{where}: type {kind!r} is not a URDF joint type (revolute, continuous, prismatic, fixed, "
                        "floating, planar)")
    if element.find("mimic") is not None:
        kind = "mimic"  # refused on the arm's chain; held at zero off it
    parent, child = element.find("parent"), element.find("child")
    if parent is None or child is None or not parent.get("link") or not child.get("link"):
        raise UrdfError(f"{where}: needs <parent link=...> and <child link=...>")
    xyz, rpy, snapped = _origin(element, where, snap)
    return UrdfJoint(name, kind, parent.get("link"), child.get("link"), xyz, rpy, _axis(element, where, kind),
                     **_limits(element, where, kind), snapped=snapped)


def _axis(element, where: str, kind: str) -> tuple:
    """A joint's ``axis``: a unit vector where it is a coordinate axis, else as written; a moving
    joint's must have a length from ``MIN_AXIS`` to ``MAX_LENGTH`` (1e-300 1e-300 1e-300 is no
    direction doubles can normalise)."""
    axis_element = element.find("axis")
    axis = tuple(_number(v, f"{where} axis[{k}]") for k, v in enumerate(
        _triple(None if axis_element is None else axis_element.get("xyz"), f"{where} axis", "1 0 0")))
    if kind not in MOVING:
        return axis  # a fixed joint's axis moves nothing
    nonzero = [k for k, v in enumerate(axis) if v != 0]
    if not nonzero:
        raise UrdfError(f"{where}: axis 0 0 0 has no direction; give the joint's axis, e.g. <axis xyz=\"0 0 1\"/>")
    length = math.hypot(*(float(v) for v in axis))  # hypot: no underflow to 0 nor overflow to inf
    if not MIN_AXIS <= length <= MAX_LENGTH:
        raise UrdfError(f"{where} axis: its length {length:.3g} is outside [{MIN_AXIS:g}, {MAX_LENGTH:g}]; give the "
                        "joint's axis as a unit vector, e.g. <axis xyz=\"0 0 1\"/>")
    return tuple(sp.sign(v) for v in axis) if len(nonzero) == 1 else axis  # a coordinate axis: a unit vector


def _limits(element, where: str, kind: str) -> dict[str, float | None]:
    """A joint's ``limit`` (None where not given; a continuous joint has no range): lower <= upper,
    velocity and effort >= 0 (0 is URDF's "unknown"), else refused with the field named."""
    limit = element.find("limit")
    values = {}
    for key in ("lower", "upper", "velocity", "effort"):
        text = None if limit is None else limit.get(key)
        values[key] = None if text is None else float(_number(text, f"{where} limit {key}"))
    for key, unit in (("velocity", "rad/s or m/s"), ("effort", "N m or N")):
        if values[key] is not None and values[key] < 0:
            raise UrdfError(f"{where} limit {key}: {values[key]:g} is negative; give the joint's {key} limit in {unit} "
                            "(>= 0; 0 means unknown)")
    if kind == "continuous":
        values["lower"] = values["upper"] = None
    elif values["lower"] is not None and values["upper"] is not None and values["lower"] > values["upper"]:
        raise UrdfError(f"{where} limit: lower {values['lower']:g} is above upper {values['upper']:g}; give lower <= "
                        "upper (swapped?)")
    return values


@dataclass(frozen=True)
class _File:
    """What :func:`_read` reads of a URDF: its name, links, joints, and what an ``<irb140>`` element
    states (gravity, and the link it is given in: the default base)."""

    name: str
    links: dict
    joints: list
    gravity: tuple | None
    base: str | None


def read_urdf(source: str | os.PathLike, snap_angles: bool = True) -> tuple[str, dict[str, UrdfLink], list[UrdfJoint]]:
    """The robot name, links and joints of a URDF, checked (module text: untrusted input).

    The XML is read as urdfdom reads it: blank lines before the ``<?xml`` declaration and namespace
    prefixes no one declared (``drake:``) are no error; DTDs and entities are refused, and an
    unexpanded xacro file is refused with a hint to expand it.

    Parameters
    ----------
    source : str or path
        A file's path, or the URDF text itself (text that starts with ``<``).
    snap_angles : bool
        Read an angle that is a multiple of pi/12 at the precision the file prints it as that
        multiple (``1.57`` as pi/2, listed in each joint's and link's ``snapped``); False reads every
        angle as written.

    Returns
    -------
    (str, dict of str to UrdfLink, list of UrdfJoint, tuple or None)
        The name, the links, the joints, and the gravity an ``<irb140 gravity=...>`` element states.

    Raises
    ------
    UrdfError
        Naming the file, link or joint: too large, not XML, not valid in its declared encoding,
        entities, a missing or bad field, two joints of one name, a cycle of joints.

    Examples
    --------
    >>> name, links, joints, gravity = read_urdf(PENDULUM)
    >>> name, sorted(links), [joint.kind for joint in joints]
    ('pendulum', ['base', 'rod'], ['revolute'])
    """
    read = _read(source, snap_angles)
    return read.name, read.links, read.joints, read.gravity


def _read(source: str | os.PathLike, snap_angles: bool = True) -> _File:
    """:func:`read_urdf`, with the base an ``<irb140 base=...>`` element names."""
    root, label = _document(source)
    if root.tag != "robot":
        raise UrdfError(f"{label}: the root element is <{root.tag}>, not <robot>")
    xacro = next((element.tag for element in root.iter() if element.tag.startswith("xacro:")), None)
    if xacro is not None:
        raise UrdfError(f"{label}: <{xacro}> is a xacro element: this is an unexpanded .xacro file; expand it into URDF "
                        "first with xacro (`xacro robot.urdf.xacro > robot.urdf`, ROS's xacro package or "
                        "`pip install xacro`)")
    link_elements, joint_elements = root.findall("link"), root.findall("joint")
    if len(link_elements) > MAX_ELEMENTS or len(joint_elements) > MAX_ELEMENTS:
        raise UrdfError(f"{label}: {len(link_elements)} links and {len(joint_elements)} joints; at most {MAX_ELEMENTS} each")
    materials = _materials(root)
    links = {}
    for element in link_elements:
        if not element.get("name"):
            raise UrdfError(f"{label}: a <link> without a name")
        if element.get("name") in links:
            raise UrdfError(f"{label}: link {element.get('name')!r} is defined twice")
        links[element.get("name")] = _link(element, materials, snap_angles)
    joints = _tree([_joint(element, snap_angles) for element in joint_elements], links)
    stated = root.find("irb140")
    gravity = base = None
    if stated is not None and stated.get("gravity") is not None:
        gravity = tuple(_number(v, f"<irb140 gravity>[{k}]") for k, v in enumerate(
            _triple(stated.get("gravity"), "<irb140 gravity>", "0 0 -9.81")))
    if stated is not None and stated.get("base") is not None:
        base = stated.get("base")
        if base not in links:
            raise UrdfError(f"<irb140 base>: no link {base!r} in the file")
    return _File(root.get("name") or "URDF robot", links, joints, gravity, base)


_BLANK_START = re.compile(rb"^(\xef\xbb\xbf)?[ \t\r\n]+")  # what expat refuses before <?xml and TinyXML skips


def _document(source: str | os.PathLike) -> tuple[Any, str]:
    """The parsed XML of a file (its bytes, in the encoding its declaration names) or of URDF text,
    and the label errors name it by."""
    if isinstance(source, str) and source.lstrip().startswith("<"):
        try:
            size, label = len(source.encode("utf-8")), "URDF text"
        except UnicodeEncodeError as error:  # a lone surrogate, which no file can hold
            raise UrdfError(f"URDF text: not valid Unicode ({error.reason} at character {error.start})") from None
        document = source.lstrip(" \t\r\n")  # characters already: read as they are, whatever encoding a declaration names
    else:
        path = Path(source)
        if not path.is_file():
            raise UrdfError(f"{path}: no such file; give the path of a .urdf file, or its text")
        if path.stat().st_size > MAX_BYTES:
            raise UrdfError(f"{path}: {path.stat().st_size} bytes, more than the {MAX_BYTES} a robot description needs")
        document, label = path.read_bytes(), str(path)
        size = len(document)
        # expat decodes the bytes as the XML declaration (or a UTF-16 byte-order mark) says; UTF-8 if neither
        if re.match(rb"(\xff\xfe|\xfe\xff)|(\xef\xbb\xbf)?\s*<\?xml[^>]*\bencoding\s*=", document) is None:
            _utf8(document, label)
        document = _BLANK_START.sub(lambda found: found.group(1) or b"", document)
    if size > MAX_BYTES:
        raise UrdfError(f"{label}: more than {MAX_BYTES} bytes, more than a robot description needs")
    try:
        return _parsed(document), label
    except DefusedXmlException as error:
        raise UrdfError(f"{label}: refused ({type(error).__name__}): a URDF needs no DTD or entities") from None
    except expat.ExpatError as error:
        raise UrdfError(f"{label}: not well-formed XML, or not valid in the encoding its XML declaration names "
                        f"({error})") from None


def _parsed(document: str | bytes):
    """The element tree of a document, read by expat without namespace processing, as urdfdom's
    TinyXML reads it (a prefix is part of a name: ``drake:joint`` is an element urdfdom and this
    reader skip, declared or not), and with defusedxml's guards: a DTD, an entity declaration or an
    external entity is refused, never expanded or fetched."""
    parser, builder = expat.ParserCreate(), TreeBuilder()
    parser.buffer_text = True
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    parser.StartElementHandler, parser.EndElementHandler = builder.start, builder.end
    parser.CharacterDataHandler = builder.data

    def doctype(name, sysid, pubid, internal):
        raise DTDForbidden(name, sysid, pubid)

    def entity(name, is_parameter, value, base, sysid, pubid, notation):
        raise EntitiesForbidden(name, value, base, sysid, pubid, notation)

    def unparsed(name, base, sysid, pubid, notation):
        raise EntitiesForbidden(name, None, base, sysid, pubid, notation)

    def external(context, base, sysid, pubid):
        raise ExternalReferenceForbidden(context, base, sysid, pubid)

    parser.StartDoctypeDeclHandler, parser.EntityDeclHandler = doctype, entity
    parser.UnparsedEntityDeclHandler, parser.ExternalEntityRefHandler = unparsed, external
    parser.Parse(document, True)
    return builder.close()


def _utf8(data: bytes, label: str):
    """A file that declares no encoding must be UTF-8 (XML's default): a Latin-1 name is refused,
    not turned into U+FFFD."""
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise UrdfError(f"{label}: not UTF-8 (byte 0x{data[error.start]:02x} at offset {error.start}) and its XML "
                        "declaration names no other encoding; save it as UTF-8, or declare its encoding, e.g. "
                        "<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>") from None


def _tree(joints: list[UrdfJoint], links: dict) -> list[UrdfJoint]:
    """The joints checked to form a tree of the links: one name each, both ends defined, one parent
    per link and no cycle (which would send every walk down the tree round it for ever)."""
    names: dict[str, UrdfJoint] = {}
    for joint in joints:
        if joint.name in names:
            raise UrdfError(f"joint {joint.name!r} is defined twice (from {names[joint.name].parent!r} to "
                            f"{names[joint.name].child!r} and from {joint.parent!r} to {joint.child!r}); give each joint "
                            "its own name")
        names[joint.name] = joint
        for end in (joint.parent, joint.child):
            if end not in links:
                raise UrdfError(f"joint {joint.name!r}: link {end!r} is not defined in the file")
    above: dict[str, UrdfJoint] = {}
    for joint in joints:
        if joint.child in above:
            raise UrdfError(f"link {joint.child!r} is the child of two joints ({above[joint.child].name!r}, "
                            f"{joint.name!r}): a closed loop, which URDF cannot describe; this reader follows trees only")
        above[joint.child] = joint
    rooted: set[str] = set()  # links whose chain of parents ends at a root
    for start in above:
        path: dict[str, int] = {}
        link = start
        while link in above and link not in rooted:
            if link in path:
                cycle = list(path)[path[link]:]
                raise UrdfError("joints " + " -> ".join(repr(above[name].name) for name in reversed(cycle))
                                + f" form a cycle (link {link!r} hangs below itself); URDF describes a tree: remove one")
            path[link] = len(path)
            link = above[link].parent
        rooted.update(path)
    return joints


def _chain(links: dict, joints: list[UrdfJoint], base: str | None, tip: str | None) -> tuple[str, list[UrdfJoint]]:
    """The base link and the joints from it to ``tip``, in order."""
    by_child = {joint.child: joint for joint in joints}
    roots = [name for name in links if name not in by_child]
    if base is None:
        if len(roots) != 1:
            raise UrdfError(f"{len(roots)} links are no joint's child ({roots[:4]}); name the base link with base=")
        base = roots[0]
    for name, what in ((base, "base"), (tip, "tip")):
        if name is not None and name not in links:
            raise UrdfError(f"{what}: no link {name!r} in the file; its links are {sorted(links)[:8]}...")
    if tip is None:
        tip = _default_tip(base, joints)
    path, link = [], tip
    while link != base:
        if link not in by_child:
            raise UrdfError(f"tip: link {tip!r} does not hang below base {base!r}; pick links of one chain")
        path.append(by_child[link])
        link = by_child[link].parent
    path.reverse()
    for joint in path:
        if joint.kind in REFUSED:
            raise UrdfError(f"joint {joint.name!r}: {REFUSED[joint.kind]} on the chain from {base!r} to {tip!r}; this "
                            "version reads arms of revolute, continuous and prismatic joints (joints off the chain are "
                            "held at zero)")
    if not any(joint.kind in MOVING for joint in path):
        refused = [j for j in joints if j.kind in REFUSED]
        hint = f" (joint {refused[0].name!r} is {REFUSED[refused[0].kind]}, which this version does not read)" if refused else ""
        raise UrdfError(f"no revolute, continuous or prismatic joint between {base!r} and {tip!r}; nothing moves{hint}")
    return base, path


def _default_tip(base: str, joints: list[UrdfJoint]) -> str:
    """The link after the last moving joint of the only chain of moving joints below ``base``, and
    before any joint the model cannot represent (a mimic, planar or floating joint: a Panda's
    mimic finger leaves the hand on link 7, not one finger moving and its twin frozen)."""
    below: dict[str, list[UrdfJoint]] = {}
    for joint in joints:
        below.setdefault(joint.parent, []).append(joint)
    moves = _moving_below(joints)
    link, tip = base, None
    while True:
        if tip is not None and any(j.kind in REFUSED for j in below.get(link, [])):
            return tip
        onward = [j for j in below.get(link, []) if j.kind in MOVING or j.child in moves]
        if not onward:
            return tip or link
        if len(onward) > 1:
            raise UrdfError(f"the tree branches at link {link!r} ({', '.join(j.name for j in onward)}); name the "
                            "last link of the arm with tip=")
        joint = onward[0]
        link = joint.child
        if joint.kind in MOVING:
            tip = link


def _moving_below(joints: list[UrdfJoint]) -> set[str]:
    """The links with a moving joint somewhere below them, found up from each moving joint (a loop,
    not a recursion: 600 fixed joints above one revolute are no deeper than Python allows)."""
    above = {joint.child: joint for joint in joints}
    found: set[str] = set()
    for joint in joints:
        link = joint.parent if joint.kind in MOVING else None
        while link is not None and link not in found:
            found.add(link)
            link = above[link].parent if link in above else None
    return found


def _walk(base: str, joints: list[UrdfJoint], start, step) -> dict:
    """Every link's pose in the base link's frame, down the tree from ``start`` (the base's pose):
    ``step(parent_pose, joint)`` is the child's (links above the base are left out)."""
    below: dict[str, list[UrdfJoint]] = {}
    for joint in joints:
        below.setdefault(joint.parent, []).append(joint)
    poses, stack = {base: start}, [base]
    while stack:
        parent = stack.pop()
        for joint in below.get(parent, []):
            poses[joint.child] = step(poses[parent], joint)
            stack.append(joint.child)
    return poses


def _poses(base: str, joints: list[UrdfJoint]) -> dict[str, sp.Matrix]:
    """Every link's pose in the base link's frame at q = 0, exactly."""
    return _walk(base, joints, sp.eye(4), lambda pose, joint: pose * _transform(joint.xyz, joint.rpy))


def _members(joints: list[UrdfJoint], chain: list[UrdfJoint]) -> list[list[str]]:
    """Per moving joint of the chain, the links of the rigid body it turns: its child link and all
    that hangs on it up to the next joint of the chain (joints off the chain held at zero)."""
    moving = [joint for joint in chain if joint.kind in MOVING]
    starts = {joint.name for joint in moving}
    below: dict[str, list[UrdfJoint]] = {}
    for joint in joints:
        below.setdefault(joint.parent, []).append(joint)
    bodies = []
    for joint in moving:
        members, stack = [], [joint.child]
        while stack:
            link = stack.pop()
            members.append(link)
            stack.extend(j.child for j in below.get(link, []) if j.name not in starts)
        bodies.append(members)
    return bodies


def _bodies(links: dict, joints: list[UrdfJoint], chain: list[UrdfJoint], poses: dict) -> list[tuple]:
    """Per moving joint of the chain, the rigid body it turns (:func:`_members`): (mass, centre of
    mass, inertia about it), in base axes at q = 0."""
    bodies = []
    for names in _members(joints, chain):
        members = [links[name] for name in names]
        mass = sum((m.mass for m in members), sp.Integer(0))
        centres = [poses[m.name][:3, :3] * sp.Matrix(m.com) + poses[m.name][:3, 3] for m in members]
        centre = (sum((m.mass * c for m, c in zip(members, centres)), sp.zeros(3, 1)) / mass) if mass != 0 else sp.zeros(3, 1)
        inertia = sp.zeros(3, 3)
        for member, c in zip(members, centres):
            R, d = poses[member.name][:3, :3], c - centre
            inertia += R * member.inertia * R.T + member.mass * ((d.T * d)[0] * sp.eye(3) - d * d.T)
        bodies.append((mass, centre, inertia))
    return bodies


def _angle(frm: sp.Matrix, to: sp.Matrix, about: sp.Matrix) -> sp.Expr:
    """The angle that turns unit vector ``frm`` into ``to`` about ``about`` (both perpendicular to it)."""
    return sp.simplify(sp.atan2(sp.simplify(frm.cross(to).dot(about)), sp.simplify(frm.dot(to))))


def _unit(v: sp.Matrix) -> sp.Matrix:
    return v / sp.sqrt(v.dot(v))


def _perpendicular(u: sp.Matrix) -> sp.Matrix:
    """A coordinate axis perpendicular to the unit vector ``u``."""
    for axis in (sp.Matrix([1, 0, 0]), sp.Matrix([0, 1, 0]), sp.Matrix([0, 0, 1])):
        if u.dot(axis) == 0:
            return axis
    return _unit(u.cross(sp.Matrix([1, 0, 0])))


def _modified_dh(axes: list[tuple[sp.Matrix, sp.Matrix]]) -> tuple[list[tuple], list[sp.Matrix], sp.Matrix]:
    """Modified DH rows (a_{i-1}, d_i, alpha_{i-1}, theta_i offset) of joint axes given as (point,
    unit direction) in the base frame at q = 0 (Craig's construction: x_i along the common normal of
    axes i and i+1), the DH frames' poses, and frame 0's pose in the base frame."""
    n = len(axes)
    origins, xs = [None] * n, [None] * n
    # frame 0: the base frame where a DH row reaches joint 1 from it, else joint 1's frame at q = 0
    x0, o0 = sp.Matrix([1, 0, 0]), sp.zeros(3, 1)
    p1, u1 = axes[0]
    reachable = u1.dot(x0) == 0 and sp.simplify((p1 - o0).dot(x0.cross(u1))) == 0
    foot = o0 + (p1 - o0).dot(x0) * x0 if reachable else p1  # where x_0 meets axis 1
    for i in range(n):
        p, u = axes[i]
        if i == n - 1:
            origins[i] = foot
            xs[i] = xs[i - 1] if i > 0 else (x0 if reachable else _perpendicular(u))
            break
        q, w = axes[i + 1]
        normal = u.cross(w)
        d = q - p
        if normal != sp.zeros(3, 1):  # skew or intersecting axes
            x = _unit(normal)
            uw = u.dot(w)
            t = sp.simplify((d.dot(u) - d.dot(w) * uw) / (1 - uw ** 2))
            origins[i] = p + t * u
            a = sp.simplify((q - origins[i]).dot(x))
            xs[i] = -x if a.is_negative else x
        else:  # parallel: the normal through where the previous x meets this axis (d_i = 0)
            origins[i] = foot
            across = (q - foot) - (q - foot).dot(u) * u
            if across == sp.zeros(3, 1):
                xs[i] = xs[i - 1] if i > 0 else (x0 if reachable else _perpendicular(u))
            else:
                xs[i] = _unit(across)
        a = sp.simplify((q - origins[i]).dot(xs[i]))
        foot = origins[i] + a * xs[i]
    frames = []
    for i in range(n):
        z = axes[i][1]
        F = sp.eye(4)
        F[:3, 0], F[:3, 1], F[:3, 2], F[:3, 3] = xs[i], z.cross(xs[i]), z, origins[i]
        frames.append(F)
    if reachable:
        frame0 = sp.eye(4)
    else:
        frame0 = frames[0]
    rows = []
    previous = frame0
    for i in range(n):
        z_prev, x_prev, o_prev = previous[:3, 2], previous[:3, 0], previous[:3, 3]
        z, x, o = frames[i][:3, 2], frames[i][:3, 0], frames[i][:3, 3]
        alpha = _angle(z_prev, z, x_prev)
        a = sp.simplify((o - o_prev).dot(x_prev))
        foot_i = o_prev + a * x_prev
        d = sp.simplify((o - foot_i).dot(z))
        theta = _angle(x_prev, x, z)
        rows.append((a, d, alpha, theta))
        previous = frames[i]
    return rows, frames, frame0


def robot_from_urdf(source: str | os.PathLike, base: str | None = None, tip: str | None = None,
                    gravity: Sequence[Any] | None = None, name: str | None = None, physical: bool = True,
                    snap_angles: bool = True) -> Robot:
    """The serial arm of a URDF from ``base`` to ``tip`` as an exact robot in modified DH (module text).

    Joints off the chain (a branch not followed, everything beyond an early ``tip``) are held at
    zero and the mass of the links beyond them is lumped into the body they hang on, as Pinocchio's
    ``buildReducedModel`` does; a :class:`UrdfWarning` names those joints and the mass.

    Parameters
    ----------
    source : str or path
        A URDF file, or its text.
    base : str, optional
        The link the arm stands on (default the link an ``<irb140 base=...>`` element names, which
        :func:`to_urdf` writes, else the tree's root).
    tip : str, optional
        The arm's last link (default: after the last joint of the only chain of moving joints, and
        before any mimic, planar or floating joint, which the model cannot represent).
    gravity : 3-vector, optional
        In the URDF's base link frame (m/s^2); default the file's ``<irb140 gravity=...>`` (which
        :func:`to_urdf` writes), else the world's 0 0 -9.81 (in the root link's frame, as every
        simulator takes it) turned into the base link's frame through the joints above the base
        (held at zero): a tilted mount's gravity is tilted in its frame (said in a warning).
    name : str, optional
        Default the URDF's robot name.
    physical : bool
        False loads inertias no real body has, with a warning (as :func:`irb140.robot.robot_from_rows`).
    snap_angles : bool
        True (default): an angle that is a multiple of pi/12 at the precision the file prints it
        (``1.57``, ``3.14``, ``1.5708``) is read as that multiple, so that the closed forms stay
        exact; each is listed in ``robot.snapped_angles`` (:class:`SnappedAngle`), and those moved
        by more than ``SNAP_NOTICE`` (1e-9 rad) in a :class:`UrdfWarning`. False takes every angle
        as written (the model of the file's own numbers, as Pinocchio reads them).

    Returns
    -------
    Robot
        A link whose radius of gyration exceeds the reach of its own meshes and shapes
        (:func:`inertial_checks`) is loaded as written, with an
        :class:`irb140.plausibility.ImplausibleInertiaWarning` naming it.
        ``convention="modified"``; the joint angles are the URDF's (q = 0 is the URDF's zero pose,
        positive q turns about the URDF's axis, or slides along it for a prismatic joint); ranges,
        speeds and torques from the ``limit`` elements (a velocity or effort of 0, or a range with
        lower = upper, URDF's "unknown", is left out, and so is an effort of ``UNRATED_EFFORT``,
        which :func:`to_urdf` writes for a robot that states none). A DH length that comes out
        irrational (two parallel axes offset diagonally: sqrt(2)/5) is rewritten as rows at general
        angles are, to the rational of its double, with a :class:`UrdfWarning` naming it.

    Raises
    ------
    UrdfError
        Naming the joint or link: see :func:`read_urdf`, and floating, planar or mimic joints on
        the chain, a joint axis of length 0 or below ``MIN_AXIS``, a base or tip not in one chain.

    Examples
    --------
    >>> pendulum = robot_from_urdf(PENDULUM)
    >>> pendulum.dof, pendulum.links[0].mass, pendulum.links[0].com
    (1, 2, (1/2, 0, 0))
    """
    read = _read(source, snap_angles)
    robot_name, links, joints = read.name, read.links, read.joints
    rewriting = _rewritten(links, joints, base if base is not None else read.base, tip)
    base, chain, poses, moving, rows, frames, frame0, irrational = rewriting
    rounded = isinstance(frame0, np.ndarray)  # frames at general angles: mass properties to double precision
    if rounded:
        poses, frames, frame0 = {k: sp.Matrix(v) for k, v in poses.items()}, [sp.Matrix(f) for f in frames], sp.Matrix(frame0)
    coms, inertias, masses = [], [], []
    for (mass, centre, inertia), frame in zip(_bodies(links, joints, chain, poses), frames):
        R, o = frame[:3, :3], frame[:3, 3]
        coms.append(tuple(_length(float(x)) if rounded else _rational(x) for x in R.T * (centre - o)))
        turned = R.T * inertia * R
        inertias.append((_rounded_symmetric(turned) if rounded else turned.applyfunc(_rational)).tolist())
        masses.append(mass)
    if gravity is not None:
        g_base = sp.Matrix([exact(v, f"gravity[{k}]") for k, v in enumerate(gravity)])
    else:
        g_base, through = _default_gravity(read, base)
        g_base = sp.Matrix(g_base)
        if through:
            warnings.warn(f"{name or robot_name}: gravity is the world's 0 0 -9.81 (link {through[0]!r}) turned through "
                          f"joints {', '.join(map(repr, through[1:]))} above base {base!r}: "
                          f"{' '.join(f'{float(x):.6g}' for x in g_base)} m/s^2 in the base link's frame; pass "
                          "gravity= (in the base link's frame) for another", UrdfWarning, stacklevel=2)
    g = frame0[:3, :3].T * g_base
    if rounded or not all(x.is_Rational for x in g):  # a mount or frame 0 turned by pi/4 or a general angle
        g = g.applyfunc(lambda x: _length(float(x), 1.0))
    # lower = upper (URDF's default 0, 0) says nothing about the range
    limits = [(j.lower, j.upper) if j.lower is None or j.upper is None or j.lower < j.upper else (None, None)
              for j in moving]
    speeds = [j.velocity for j in moving]
    efforts = [None if j.effort == UNRATED_EFFORT else j.effort for j in moving]  # to_urdf's "none stated"
    try:
        robot = robot_from_rows(name or robot_name, rows, masses, coms, inertias, list(g), convention="modified",
                                physical=physical, joint_types=["prismatic" if j.kind == "prismatic" else "revolute"
                                                                for j in moving],
                                joint_limits=limits if all(None not in pair for pair in limits) else None,
                                speed_limits=speeds if all(v is not None and v > 0 for v in speeds) else None,
                                effort_limits=efforts if all(v is not None and v > 0 for v in efforts) else None)
    except ValueError as error:
        raise UrdfError(f"{name or robot_name}: {error}") from None
    snapped = tuple(angle for element in (*joints, *links.values()) for angle in element.snapped)
    robot = replace(robot, snapped_angles=snapped)
    label = name or robot_name
    for message in (_snap_notice(label, snapped), _irrational_notice(label, irrational),
                    _held_notice(label, links, joints, base, chain, tip is None)):
        if message:
            warnings.warn(message, UrdfWarning, stacklevel=2)
    for check in _inertial_checks(links, joints, chain, _urdf_file(source), ()):
        if not check.plausible:
            warnings.warn(check.message(), ImplausibleInertiaWarning, stacklevel=2)
    return robot


def _snap_notice(label: str, snapped: Sequence[SnappedAngle]) -> str:
    """The warning of the angles snapped by more than ``SNAP_NOTICE``, or ""."""
    large = [angle for angle in snapped if abs(angle.amount) > SNAP_NOTICE]
    if not large:
        return ""
    listed = "; ".join(f"{a.field} {a.written} as {a.value} (by {a.amount:+.2e} rad)" for a in large[:8])
    more = f"; and {len(large) - 8} more" if len(large) > 8 else ""
    return (f"{label}: {len(large)} angle(s) of the file read as the multiple of pi they are near: {listed}{more} (all "
            "are in robot.snapped_angles); robot_from_urdf(..., snap_angles=False) takes them as written")


def _irrational_notice(label: str, irrational: Sequence[str]) -> str:
    if not irrational:
        return ""
    return (f"{label}: {'; '.join(irrational)}; the canonical form holds rational numbers: the frames are rewritten "
            "in floats, as at general angles, each length the rational of its double (within 1e-15 m)")


def _held_notice(label: str, links: dict, joints: list[UrdfJoint], base: str, chain: list[UrdfJoint],
                 default_tip: bool) -> str:
    """The warning of the joints below the base, off the chain, held at zero (a branch, the joints
    beyond an early tip), and the mass beyond them lumped into the body they hang on; or ""."""
    on_chain = {joint.name for joint in chain}
    body_of = {name: k for k, names in enumerate(_members(joints, chain), start=1) for name in names}
    below = _walk(base, joints, None, lambda pose, joint: None)  # the links below the base
    held = [joint for joint in joints if joint.kind != "fixed" and joint.name not in on_chain and joint.parent in below]
    if not held:
        return ""
    by_parent: dict[str, list[UrdfJoint]] = {}
    for joint in joints:
        by_parent.setdefault(joint.parent, []).append(joint)
    beyond, stack = set(), [joint.child for joint in held]
    while stack:
        link = stack.pop()
        if link not in beyond:
            beyond.add(link)
            stack.extend(j.child for j in by_parent.get(link, []))
    mass = sum((links[name].mass for name in beyond), sp.Integer(0))
    bodies = sorted({body_of.get(joint.parent, 0) for joint in held})
    where = ", ".join(f"body {k} (joint {[j for j in chain if j.kind in MOVING][k - 1].name!r})" if k else "the base"
                      for k in bodies)
    kinds = ", ".join(f"{joint.name!r} ({joint.kind})" for joint in held)
    why = (" (the default tip stops before joints the model cannot represent)"
           if default_tip and any(joint.kind in REFUSED for joint in held) else "")
    joints_are = "joint" if len(held) == 1 else "joints"
    return (f"{label}: {joints_are} {kinds} {'is' if len(held) == 1 else 'are'} off the chain from {base!r} to "
            f"{chain[-1].child!r}{why} and held at zero; "
            f"the {float(mass):.6g} kg of the {len(beyond)} link(s) beyond them is lumped into {where}, as Pinocchio's "
            "buildReducedModel does; name another tip= to make them joints")


def _path_from_root(link: str, joints: list[UrdfJoint]) -> list[UrdfJoint]:
    """The joints from the tree's root down to ``link``."""
    by_child = {joint.child: joint for joint in joints}
    path = []
    while link in by_child:
        path.append(by_child[link])
        link = by_child[link].parent
    return path[::-1]


def _default_gravity(read: _File, base: str) -> tuple[list, tuple]:
    """The default gravity in the base link's frame, and (root, joints) where it was turned through
    joints above the base (else ()): the file's stated ``<irb140 gravity>`` in the link it names (the
    root where it names none), else the world's 0 0 -9.81 in the root's frame, turned into the base
    link's frame through the joints above it (held at zero). Exact where those joints turn by
    multiples of pi/12, else floats."""
    joints = read.joints
    above = _path_from_root(base, joints)
    root = above[0].parent if above else base
    vector = read.gravity if read.gravity is not None else (0, 0, sp.Rational(-981, 100))
    frame = (read.base or root) if read.gravity is not None else root
    given = _path_from_root(frame, joints)
    if [j.name for j in given] == [j.name for j in above]:
        return list(vector), ()
    general = any(_is_general(angle) for joint in above + given for angle in joint.rpy)

    def rotation(path):
        R = np.eye(3) if general else sp.eye(3)
        for joint in path:
            R = R @ _placement((0, 0, 0, *map(float, joint.rpy)))[:3, :3] if general else R * _rotation(joint.rpy)
        return R

    R_base, R_frame = rotation(above), rotation(given)
    if general:
        g = [_length(x, 1.0) for x in R_base.T @ R_frame @ np.array([float(x) for x in vector])]
    else:
        g = list(sp.simplify(R_base.T * R_frame * sp.Matrix(vector)))
    tilted = read.gravity is None and any(sp.simplify(a - b) != 0 for a, b in zip(g, vector))
    return g, ((root, *[joint.name for joint in above]) if tilted else ())


def _irrational(rows: list[tuple], frame0: sp.Matrix, moving: list[UrdfJoint]) -> list[str]:
    """What of an exact rewriting the canonical form cannot hold: an irrational DH length (parallel
    axes offset diagonally give a = sqrt(2)/5), or a frame 0 turned by an irrational rotation (in
    which gravity is irrational)."""
    found = []
    for i, (a, d, _, _) in enumerate(rows):
        for symbol, value, what in (("a", a, f"between joints {moving[i - 1].name!r} and {moving[i].name!r}"
                                     if i else f"from the base to joint {moving[i].name!r}"),
                                    ("d", d, f"along joint {moving[i].name!r}")):
            if not value.is_Rational:
                found.append(f"the DH length {symbol} {what} is {value} = {float(value):.15g} m, irrational")
    if not all(x.is_Rational for x in frame0[:3, :3]):
        found.append(f"frame 0 (the frame of joint {moving[0].name!r} at q = 0) is turned from the base by an irrational "
                     "rotation, so gravity in it is irrational")
    return found


def _rewritten(links: dict, joints: list[UrdfJoint], base: str | None, tip: str | None) -> tuple:
    """The base, the chain, the links' poses at q = 0, its moving joints, their modified DH rows,
    the DH frames' poses and frame 0's pose (all in the base link's frame), and what of an exact
    rewriting was irrational (:func:`_irrational`).

    Exact (SymPy matrices) where every frame turns by multiples of pi/12 about coordinate axes and
    the rows come out as multiples of pi/2 with rational lengths; otherwise in floats (NumPy arrays,
    :func:`_float_rewriting`)."""
    base, chain = _chain(links, joints, base, tip)
    moving = [joint for joint in chain if joint.kind in MOVING]
    below = _walk(base, joints, None, lambda pose, joint: None)  # joints above the base move nothing here
    general = (any(_is_general(angle) for joint in joints if joint.parent in below for angle in joint.rpy)
               or any(sum(v != 0 for v in joint.axis) != 1 for joint in moving))
    irrational = []
    if not general:
        poses = _poses(base, joints)
        axes = []
        for joint in moving:
            frame = poses[joint.parent] * _transform(joint.xyz, joint.rpy)
            axes.append((frame[:3, 3], frame[:3, :3] * sp.Matrix(joint.axis)))
        rows, frames, frame0 = _modified_dh(axes)
        if all(canonical_angle(angle) for row in rows for angle in row[2:]):
            irrational = _irrational(rows, frame0, moving)
        if all(canonical_angle(angle) for row in rows for angle in row[2:]) and not irrational:
            for i, (frame, row) in enumerate(zip(frames, rows)):  # the rows must rebuild the frames exactly
                rebuilt = (frames[i - 1] if i else frame0) * modified_dh_transform(*row)
                if sp.simplify(rebuilt - frame) != sp.zeros(4, 4):
                    raise UrdfError(f"joint {moving[i].name!r}: the DH rewriting does not reproduce its frame; "
                                    "please report this")
            return base, chain, poses, moving, rows, frames, frame0, []
    return (base, chain, *_float_rewriting(base, joints, moving), irrational)


REBUILD_TOLERANCE = 1e-9  # m and rad: how closely rows of a float rewriting must rebuild the file's frames


def _float_rewriting(base: str, joints: list[UrdfJoint], moving: list[UrdfJoint]) -> tuple:
    """:func:`_rewritten` for frames or axes at general angles: the construction in floats, then
    rows the canonical form can hold exactly: lengths as the rationals of their doubles (0 below
    1e-12 m) and angles as multiples of pi/2 or rotations 2 atan(t) (:func:`_exact_angle`), checked
    to rebuild every joint frame to ``REBUILD_TOLERANCE``."""
    poses = {name: np.array(pose, dtype=float) for name, pose in _float_poses(base, joints).items()}
    axes = []
    for joint in moving:
        frame = poses[joint.parent] @ _placement((*map(float, joint.xyz), *map(float, joint.rpy)))
        direction = frame[:3, :3] @ np.array([float(v) for v in joint.axis])
        axes.append((frame[:3, 3], direction / np.linalg.norm(direction)))
    rows_f, frames, frame0 = _modified_dh_float(axes)
    rows = [(_length(a), _length(d), _exact_angle(alpha), _exact_angle(theta)) for a, d, alpha, theta in rows_f]
    for i, (frame, row) in enumerate(zip(frames, rows)):
        rebuilt = (frames[i - 1] if i else frame0) @ np.array(modified_dh_transform(*row).evalf(), dtype=float)
        if np.abs(rebuilt - frame).max() > REBUILD_TOLERANCE:
            raise UrdfError(f"joint {moving[i].name!r}: the DH rewriting does not reproduce its frame (off by "
                            f"{np.abs(rebuilt - frame).max():.1e}); please report this")
    return poses, moving, rows, frames, frame0


def _float_poses(base: str, joints: list[UrdfJoint]) -> dict[str, np.ndarray]:
    """:func:`_poses` in floats (frames at any angle)."""
    return _walk(base, joints, np.eye(4),
                 lambda pose, joint: pose @ _placement((*map(float, joint.xyz), *map(float, joint.rpy))))


def _length(value: float, scale: float = 1.0) -> sp.Expr:
    """A length (or gravity) of a float construction as a rational, 0 below 1e-12 m: the shortest
    decimal within the construction's noise (``NOISE`` of ``scale`` or of the value, whichever is
    larger), so that a file's decimals come back as written (0.07750000000000001 is 0.0775; an
    irrational length such as sqrt(2)/5 is 0.282842712474619)."""
    return sp.Integer(0) if abs(value) < 1e-12 else _short_decimal(value, scale)


NOISE = 5e-16  # relative: about two units in the last place of a double, what a float construction adds to a length


def _short_decimal(value: float, scale: float) -> sp.Rational:
    """The rational of the shortest decimal (fewest significant digits) within ``NOISE * max(|value|,
    scale)`` of ``value``; the double's own shortest text where none is."""
    value = float(value)
    bound = NOISE * max(abs(value), scale)
    for digits in range(1, 17):
        text = f"{value:.{digits}e}"
        if abs(float(text) - value) <= bound:
            return sp.Rational(text)
    return sp.Rational(repr(value))


def _exact_angle(value: float) -> sp.Expr:
    """A DH angle of a float construction with rational cosine and sine: a multiple of pi/2 where it
    is one (to 1e-12 rad), else pi times a whole number plus 2 atan(t) with t the rational nearest
    tan(rest/2) of denominator at most 10^8: cos = (1 - t^2)/(1 + t^2), sin = 2t/(1 + t^2) are exactly
    a rotation, within about 1e-16 rad of the float, which the canonical form can hold."""
    quarters = round(value / (math.pi / 2))
    if abs(value - quarters * math.pi / 2) < 1e-12:
        return sp.pi * sp.Rational(quarters, 2)
    turns = round(value / math.pi)  # |rest| <= pi/2: tan(rest/2) stays within [-1, 1]
    t = Fraction(math.tan((value - turns * math.pi) / 2)).limit_denominator(10 ** 8)
    return sp.pi * turns + 2 * sp.atan(sp.Rational(t.numerator, t.denominator))


TOLERANCE = 1e-12  # below this a float construction's length or cosine is taken as zero


def _unit_float(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _perpendicular_float(u: np.ndarray) -> np.ndarray:
    """A coordinate axis perpendicular to the unit vector ``u``, else one perpendicular to it."""
    for axis in np.eye(3):
        if abs(u @ axis) < TOLERANCE:
            return axis
    return _unit_float(np.cross(u, [1.0, 0.0, 0.0]))


def _modified_dh_float(axes: list[tuple[np.ndarray, np.ndarray]]) -> tuple[list[tuple], list[np.ndarray], np.ndarray]:
    """:func:`_modified_dh` in floats, for axes and frames at any angle: the rows as floats."""
    n = len(axes)
    origins, xs = [None] * n, [None] * n
    x0, o0 = np.array([1.0, 0.0, 0.0]), np.zeros(3)
    p1, u1 = axes[0]
    reachable = abs(u1 @ x0) < TOLERANCE and abs((p1 - o0) @ np.cross(x0, u1)) < TOLERANCE
    foot = o0 + ((p1 - o0) @ x0) * x0 if reachable else p1  # where x_0 meets axis 1
    for i in range(n):
        p, u = axes[i]
        if i == n - 1:
            origins[i] = foot
            xs[i] = xs[i - 1] if i > 0 else (x0 if reachable else _perpendicular_float(u))
            break
        q, w = axes[i + 1]
        normal, d = np.cross(u, w), q - p
        if np.linalg.norm(normal) > TOLERANCE:  # skew or intersecting axes
            x, uw = _unit_float(normal), u @ w
            origins[i] = p + ((d @ u - (d @ w) * uw) / (1 - uw ** 2)) * u
            xs[i] = -x if (q - origins[i]) @ x < -TOLERANCE else x
        else:  # parallel: the normal through where the previous x meets this axis (d_i = 0)
            origins[i] = foot
            across = (q - foot) - ((q - foot) @ u) * u
            if np.linalg.norm(across) < TOLERANCE:
                xs[i] = xs[i - 1] if i > 0 else (x0 if reachable else _perpendicular_float(u))
            else:
                xs[i] = _unit_float(across)
        foot = origins[i] + ((q - origins[i]) @ xs[i]) * xs[i]
    frames = []
    for i in range(n):
        z = axes[i][1]
        F = np.eye(4)
        F[:3, 0], F[:3, 1], F[:3, 2], F[:3, 3] = xs[i], np.cross(z, xs[i]), z, origins[i]
        frames.append(F)
    frame0 = np.eye(4) if reachable else frames[0]
    rows, previous = [], frame0
    for i in range(n):
        z_prev, x_prev, o_prev = previous[:3, 2], previous[:3, 0], previous[:3, 3]
        z, x, o = frames[i][:3, 2], frames[i][:3, 0], frames[i][:3, 3]
        a = (o - o_prev) @ x_prev
        rows.append((a, (o - o_prev - a * x_prev) @ z, math.atan2(np.cross(z_prev, z) @ x_prev, z_prev @ z),
                     math.atan2(np.cross(x_prev, x) @ z, x_prev @ x)))
        previous = frames[i]
    return rows, frames, frame0


MESH_FILES = (".stl", ".dae", ".obj")  # what meshcat loads
MAX_MESH_BYTES = 50_000_000


def _folders(package_dirs: Any) -> list[Path]:
    """``package_dirs`` checked: a list (or tuple) of existing folders. One path is refused, not
    read as the list of its characters (each a folder, ``/`` among them)."""
    if isinstance(package_dirs, (str, bytes, os.PathLike)) or not isinstance(package_dirs, (list, tuple)):
        raise UrdfError(f"package_dirs: expected a list of folders, got {type(package_dirs).__name__} {package_dirs!r}; "
                        "for one folder write package_dirs=[folder]")
    folders = []
    for k, folder in enumerate(package_dirs):
        name = os.fspath(folder) if isinstance(folder, (str, os.PathLike)) else None
        if not isinstance(name, str) or not name:
            raise UrdfError(f"package_dirs[{k}]: expected a folder's path, got {folder!r} (an empty name would be the "
                            "current folder: name it)")
        if not Path(name).is_dir():
            raise UrdfError(f"package_dirs[{k}]: {name!r} is not a folder; give folders that hold the URDF's packages "
                            "or meshes")
        folders.append(Path(name))
    return folders


def _package_folders(package: str, urdf_file: Path | None, folders: Sequence[Path]) -> list[tuple[Path, Path]]:
    """Where ``package://<package>/`` may point, each with the folder it must stay inside: a folder
    of that name among ``folders`` or inside one of them (the caller named it), or a folder of that
    name above the URDF file that holds a ``package.xml`` (a ROS package; a mere ancestor of that
    name is none). An empty name, ``.`` or ``..`` names no package."""
    if package in ("", ".", ".."):
        return []
    found = [(folder, folder) for folder in folders if folder.name == package]
    found += [(folder / package, folder) for folder in folders]
    found += [(parent, parent) for parent in (urdf_file.parents if urdf_file else [])
              if parent.name == package and (parent / "package.xml").is_file()]
    return found


def _mesh_path(filename: str, where: str, urdf_file: Path | None, folders: Sequence[Path]) -> Path:
    """The file a mesh names, found only inside the folders the user named or gave (checked by
    :func:`_folders`): ``package://P/...`` in a package P (:func:`_package_folders`), ``file://``, an
    absolute or a relative path inside the URDF file's ROS package (the nearest folder above it
    with a ``package.xml``; else the URDF's own folder) or ``folders``; other schemes are not read.
    Each is judged by where its path resolves (links followed) before the file is looked at, and
    every refusal reads the same, so that the error tells nothing of files outside."""
    own = [] if urdf_file is None else [next((parent for parent in urdf_file.parents if (parent / "package.xml").is_file()),
                                             urdf_file.parent)]
    if filename.startswith("package://"):
        package, _, rest = filename[len("package://"):].partition("/")
        candidates = [(root / rest, (inside,)) for root, inside in _package_folders(package, urdf_file, folders)]
    elif filename.startswith("file://") or os.path.isabs(filename):
        candidates = [(Path(filename.removeprefix("file://")), [*own, *folders])]
    elif "://" in filename:
        candidates = []
    else:  # relative to the URDF file (or to a folder given, for URDF text)
        candidates = ([(urdf_file.parent / filename, [*own, *folders])] if urdf_file
                      else [(folder / filename, folders) for folder in folders])
    for candidate, allowed in candidates:
        resolved = candidate.resolve()
        if any(resolved.is_relative_to(root.resolve()) for root in allowed) and resolved.is_file():
            if resolved.suffix.lower() not in MESH_FILES:
                raise UrdfError(f"{where}: mesh {filename!r} is a {resolved.suffix or 'suffixless'} file; the viewer "
                                f"loads {', '.join(MESH_FILES)}")
            if resolved.stat().st_size > MAX_MESH_BYTES:
                raise UrdfError(f"{where}: mesh {filename!r} is over {MAX_MESH_BYTES} bytes")
            return resolved
    raise UrdfError(f"{where}: mesh {filename!r} not found in the URDF's folders"
                    + (f" or in package_dirs={[str(f) for f in folders]}" if folders else "")
                    + "; give the folder that holds it with package_dirs=[...] (package:// names a folder with a "
                      "package.xml above the URDF, or one in or among package_dirs)")


def _placement(origin: Sequence[float]) -> np.ndarray:
    """The 4x4 transform of a visual's xyz and rpy (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    x, y, z, roll, pitch, yaw = origin
    cr, sr, cp, sp_, cy, sy = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
    T = np.eye(4)
    T[:3, :3] = [[cy * cp, cy * sp_ * sr - sy * cr, cy * sp_ * cr + sy * sr],
                 [sy * cp, sy * sp_ * sr + cy * cr, sy * sp_ * cr - cy * sr], [-sp_, cp * sr, cp * cr]]
    T[:3, 3] = (x, y, z)
    return T


def urdf_visual_parts(source: str | os.PathLike, base: str | None = None, tip: str | None = None,
                      package_dirs: Sequence[str | os.PathLike] = ()) -> list[tuple]:
    """The ``<visual>`` shapes and meshes of a URDF arm as the viewer's scene parts.

    In the form of :func:`irb140.viz.visual_parts` (node, name, kind, size, transform in the DH
    frame of :func:`robot_from_urdf`'s robot) with a sixth entry, the visual's ``<material>``
    colour (rgba, or None), so that ``Viewer(robot, parts=...)`` draws the arm as its URDF shows
    it, in its colours: meshes (``kind="mesh"``, size = (file, scale)) and boxes, cylinders and
    spheres (``kind="link"``). A mesh file is read only from inside the folders named: the
    URDF file's package (``package://P/...`` resolves to a folder named P above it that holds a
    ``package.xml``, never to a mere ancestor of that name, nor ``package:///`` to ``/``; a relative
    or absolute path stays inside the folder with the ``package.xml``) and ``package_dirs``
    (``package://P/...`` also to a folder P among or inside them). A mesh refused reads the same
    whether or not the file exists.

    Parameters
    ----------
    source : str or path
        The URDF file (or its text, when every mesh is found through ``package_dirs``).
    base, tip : str, optional
        As for :func:`robot_from_urdf`.
    package_dirs : list of paths
        Folders that hold the URDF's packages or meshes (a list, even of one: a single path is
        refused).

    Returns
    -------
    list of (int, str, str, size, numpy.ndarray, tuple or None)

    Raises
    ------
    UrdfError
        Naming the link: a mesh not found inside those folders, of another format, or too large.

    Examples
    --------
    >>> [(node, kind, colour) for node, _, kind, _, _, colour in urdf_visual_parts(PENDULUM)]
    [(1, 'link', None)]
    """
    folders = _folders(package_dirs)
    read = _read(source)
    links, joints = read.links, read.joints
    urdf_file = _urdf_file(source)
    _, chain, poses, moving, rows, frames, frame0, _ = _rewritten(links, joints, base if base is not None else read.base, tip)
    node_of = {name: k for k, names in enumerate(_members(joints, chain), start=1) for name in names}
    to_cylinder_axis = _placement((0, 0, 0, math.pi / 2, 0, 0))  # meshcat's cylinders lie along y, URDF's along z
    parts = []
    for link_name, pose in poses.items():
        node = node_of.get(link_name, 0)
        frame = frames[node - 1] if node else frame0
        in_frame = np.linalg.inv(np.array(frame, dtype=float)) @ np.array(pose, dtype=float)
        for k, visual in enumerate(links[link_name].visuals, start=1):
            where, placed = f"link {link_name!r} visual {k}", in_frame @ _placement(visual.origin)
            name = f"{link_name} visual {k}"
            if visual.kind == "mesh":
                path = _mesh_path(visual.filename, where, urdf_file, folders)
                parts.append((node, name, "mesh", (str(path), visual.size), placed, visual.rgba))
            elif visual.kind == "cylinder":
                radius, length = visual.size
                parts.append((node, name, "link", (length, radius), placed @ to_cylinder_axis, visual.rgba))
            else:
                parts.append((node, name, "link", visual.size if visual.kind == "box" else visual.size[0], placed,
                              visual.rgba))
    return parts


def _urdf_file(source) -> Path | None:
    return None if isinstance(source, str) and source.lstrip().startswith("<") else Path(source).resolve()


def _drawing(name: str, shapes: Sequence[UrdfVisual], unread: int, centre: np.ndarray, where: str,
             urdf_file: Path | None, folders: Sequence[Path], meshes: dict) -> Drawing:
    """How far a link's visual or collision drawing reaches from its centre of mass: exact for a box,
    cylinder or sphere, the farthest vertex of an STL mesh found in the URDF's folders; a mesh not
    found, refused, of another format or without vertices is named as unread (then the drawing bounds
    nothing)."""
    shape_reaches, mesh_reaches = [0.0], [0.0]
    reasons = [f"{unread} {name} element(s) not readable"] if unread else []
    for shape in shapes:
        placement = _placement(shape.origin)
        if shape.kind != "mesh":
            shape_reaches.append(shape_reach(centre, shape.kind, shape.size, placement))
            continue
        try:
            path = _mesh_path(shape.filename, where, urdf_file, folders)
        except UrdfError as error:  # not found in the folders allowed, of a format the viewer does not load, too large
            reasons.append(f"{name} {str(error).split(': ', 1)[1]}")
            continue
        if path.suffix.lower() != ".stl":
            reasons.append(f"{name} mesh {shape.filename!r} is not STL")
            continue
        if path not in meshes:
            meshes[path] = stl_vertices(path)
        if not len(meshes[path]):
            reasons.append(f"{name} mesh {shape.filename!r} has no vertices")
            continue
        vertices = meshes[path] * np.asarray(shape.size)
        mesh_reaches.append(points_reach(centre, vertices @ placement[:3, :3].T + placement[:3, 3]))
    return Drawing(name, max(shape_reaches), max(mesh_reaches), len(shapes) + unread, tuple(reasons))


def _inertial_checks(links: dict, joints: list[UrdfJoint], chain: list[UrdfJoint], urdf_file: Path | None,
                     folders: Sequence[Path], tolerance: float = MESH_TOLERANCE) -> list[InertialCheck]:
    """:func:`inertial_checks` of the links the chain's moving bodies are made of."""
    checks, meshes = [], {}
    for name in (name for names in _members(joints, chain) for name in names):
        link = links[name]
        mass = float(link.mass)
        if mass <= 0:
            continue
        centre = np.array([float(x) for x in link.com])
        where = f"link {name!r}"
        drawings = [_drawing("visual", link.visuals, 0, centre, where, urdf_file, folders, meshes),
                    _drawing("collision", link.collisions, link.unread_collisions, centre, where, urdf_file,
                             folders, meshes)]
        checks.append(inertial_check(name, mass, largest_moment(np.array(link.inertia.evalf().tolist(), dtype=float)),
                                     drawings, tolerance))
    return checks


def inertial_checks(source: str | os.PathLike, base: str | None = None, tip: str | None = None,
                    package_dirs: Sequence[str | os.PathLike] = (), tolerance: float = MESH_TOLERANCE) -> list[InertialCheck]:
    """Each link of a URDF arm, its radius of gyration against the reach of its geometry (:mod:`irb140.plausibility`).

    A body's radius of gyration about an axis through its centre of mass, ``k = sqrt(I/m)``, is at
    most the distance from that centre to its farthest point. The file bounds that distance from
    *above* by the link's *reach*: the farthest point, from its centre of mass, of a complete
    drawing of the link, its ``<visual>`` elements or its ``<collision>`` elements (boxes,
    cylinders and spheres exactly, STL meshes found in the URDF's folders by their farthest
    vertex): a body inside its drawing reaches no farther. A link whose k (from its largest
    principal moment) exceeds its reach (by more than ``tolerance`` where that is a mesh vertex)
    is flagged; :func:`robot_from_urdf` warns about those. A link with no geometry, or one whose
    drawings each miss a part (a mesh not found or not STL), is listed as not checked: joint
    origins are points on its axes, not of its body, and bound nothing. The links checked are
    those the arm's moving bodies are made of (merged across fixed joints; the base is not checked).

    Parameters
    ----------
    source : str or path
        A URDF file, or its text (whose meshes are then found only through ``package_dirs``).
    base, tip : str, optional
        As for :func:`robot_from_urdf`.
    package_dirs : list of paths
        Further folders that hold the URDF's meshes (as :func:`urdf_visual_parts`).
    tolerance : float
        How far k may exceed a reach that is a mesh vertex, as a fraction (default
        ``MESH_TOLERANCE``, 0.05: a curved surface bulges beyond the vertices that draw it).

    Returns
    -------
    list of InertialCheck
        One per link with mass, in chain order; ``.plausible`` is False for those flagged,
        ``.checked`` False for those without geometry to bound them.

    Examples
    --------
    >>> [(c.link, round(c.radius_of_gyration, 3), round(c.reach, 4), c.geometry, c.plausible)
    ...  for c in inertial_checks(PENDULUM)]
    [('rod', 0.292, 0.5004, 'its visual shapes', True)]
    """
    folders = _folders(package_dirs)
    read = _read(source)
    _, chain = _chain(read.links, read.joints, base if base is not None else read.base, tip)
    return _inertial_checks(read.links, read.joints, chain, _urdf_file(source), folders, tolerance)


def implausible_inertials(source: str | os.PathLike, base: str | None = None, tip: str | None = None,
                          package_dirs: Sequence[str | os.PathLike] = (), tolerance: float = MESH_TOLERANCE) -> list[InertialCheck]:
    """The links of :func:`inertial_checks` that are flagged: a radius of gyration too large for the link.

    Parameters
    ----------
    source, base, tip, package_dirs, tolerance
        As for :func:`inertial_checks`.

    Returns
    -------
    list of InertialCheck

    Examples
    --------
    >>> [check.link for check in implausible_inertials(bundled_urdf("ur5"))]  # lesson 12
    ['wrist_1_link', 'wrist_2_link', 'wrist_3_link']
    """
    return [check for check in inertial_checks(source, base, tip, package_dirs, tolerance) if not check.plausible]


# --- the file's own frames: a route to the dynamics that uses no DH row ------------------------------

def joint_transform(xyz: Sequence[float], rpy: Sequence[float], axis: Sequence[float], q: float,
                    prismatic: bool = False) -> np.ndarray:
    """A URDF joint's transform from its parent link to its child link at angle ``q`` (floats).

    ``T(q) = Trans(xyz) Rz(yaw) Ry(pitch) Rx(roll) Rot(axis, q)``: the ``origin`` places the joint
    frame in the parent link (translation, then the fixed-axis roll-pitch-yaw rotation), and the
    motion turns about ``axis``, given in the joint frame (Rodrigues' formula,
    ``R = I + sin q [a]x + (1 - cos q) [a]x^2`` for the unit axis a), or for a prismatic joint
    slides along it, ``Trans(q a)``. Lesson 12 reads joints with it.

    Parameters
    ----------
    xyz : 3 floats
        The origin's translation (m).
    rpy : 3 floats
        Its roll, pitch, yaw (rad).
    axis : 3 floats
        The joint axis in the joint frame (normalised here; URDF asks for a unit vector).
    q : float
        The joint angle (rad), or position (m) for a prismatic joint; 0 for a fixed joint.
    prismatic : bool
        Slide along the axis instead of turning about it.

    Returns
    -------
    numpy.ndarray
        4x4.

    Examples
    --------
    >>> joint_transform([0, 0, 1], [np.pi / 2, 0, 0], [0, 0, 1], 0.0).round(12)[:3, :]
    array([[ 1.,  0.,  0.,  0.],
           [ 0.,  0., -1.,  0.],
           [ 0.,  1.,  0.,  1.]])
    """
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    skew = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    motion = np.eye(4)
    if prismatic:
        motion[:3, 3] = q * a
    else:
        motion[:3, :3] = np.eye(3) + math.sin(q) * skew + (1.0 - math.cos(q)) * skew @ skew
    return _placement((*map(float, xyz), *map(float, rpy))) @ motion


def _finite_values(values: Any, where: str, what: str) -> np.ndarray:
    """Numbers of a caller (q, qd, gravity) as a flat float array, each finite, or an error naming
    the field: NaN or infinity would give NaN energies and poses, silently."""
    try:
        array = np.asarray(values)
        if array.dtype.kind not in "iuf" and array.dtype != object:
            raise TypeError
        array = array.astype(float).reshape(-1)
    except (TypeError, ValueError):
        raise UrdfError(f"{where}: expected real numbers ({what}), got {values!r}") from None
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise UrdfError(f"{where}[{bad[0]}]: {array[bad[0]]} is not a finite number; give finite {what}")
    return array


def urdf_link_poses(source: str | os.PathLike, q: Sequence[float], base: str | None = None,
                    tip: str | None = None, snap_angles: bool = True) -> dict[str, np.ndarray]:
    """Every link's pose in the base link's frame, chaining the file's own joint transforms.

    The moving joints of the chain from ``base`` to ``tip`` (as :func:`robot_from_urdf` picks
    them) take the angles ``q``; every other joint is held at zero. No DH row is involved, so the
    poses check :func:`robot_from_urdf`'s rewriting independently.

    Parameters
    ----------
    source : str or path
        A URDF file, or its text.
    q : sequence of float
        One angle per moving joint of the chain (rad).
    base, tip : str, optional
        As for :func:`robot_from_urdf`.
    snap_angles : bool
        As for :func:`robot_from_urdf`: False takes every angle as the file writes it.

    Returns
    -------
    dict of str to numpy.ndarray
        Link name -> 4x4 pose (links above the base are left out).

    Raises
    ------
    UrdfError
        As :func:`robot_from_urdf`, or ``q`` of the wrong length or not finite.

    Examples
    --------
    >>> urdf_link_poses(PENDULUM, [0.0])["rod"].round(12)[:3, 3]
    array([0., 0., 1.])
    """
    read = _read(source, snap_angles)
    links, joints = read.links, read.joints
    base, chain = _chain(links, joints, base if base is not None else read.base, tip)
    moving = [joint.name for joint in chain if joint.kind in MOVING]
    angles = _finite_values(q, "q", "angles")
    if angles.shape != (len(moving),):
        raise UrdfError(f"q: {angles.size} angles given; the chain from {base!r} has {len(moving)} moving joints")
    angle_of = dict(zip(moving, angles))
    # a joint held at zero (fixed, off the chain, or one the model cannot represent) is its origin: its
    # axis, which a fixed joint may write as 0 0 0, is never used
    return _walk(base, joints, np.eye(4), lambda pose, joint: pose @ (joint_transform(
        [float(x) for x in joint.xyz], [float(x) for x in joint.rpy], [float(x) for x in joint.axis],
        float(angle_of[joint.name]), prismatic=joint.kind == "prismatic") if joint.name in angle_of else
        _placement((*map(float, joint.xyz), *map(float, joint.rpy)))))


def urdf_energies(source: str | os.PathLike, q: Sequence[float], qd: Sequence[float], base: str | None = None,
                  tip: str | None = None, gravity: Sequence[float] | None = None,
                  snap_angles: bool = True) -> tuple[float, float]:
    """The arm's kinetic and potential energy computed from the file alone (no DH, no RNEA).

    ``T = sum_k 1/2 m_k |v_k|^2 + 1/2 w_k^T R_k I_k R_k^T w_k`` and ``V = -sum_k m_k g . c_k`` over
    the links, with the poses of :func:`urdf_link_poses`, each link's angular velocity
    ``w_k = sum_j a_j qd_j`` and centre-of-mass velocity ``v_k = sum_j a_j x (c_k - o_j) qd_j``
    summed over the moving joints j above it (axis a_j through o_j, in the base frame; a prismatic
    joint adds ``a_j qd_j`` to v_k and nothing to w_k). The
    derived model must give ``T = 1/2 qd^T M(q) qd`` and ``G = dV/dq``: an independent check of
    the whole rewriting (frames, centres of mass, inertias, gravity).

    Parameters
    ----------
    source : str or path
        A URDF file, or its text.
    q, qd : sequence of float
        Angles (rad) and rates (rad/s) of the chain's moving joints.
    base, tip : str, optional
        As for :func:`robot_from_urdf`.
    gravity : 3 floats, optional
        In the base link's frame (m/s^2); default as for :func:`robot_from_urdf`.
    snap_angles : bool
        As for :func:`robot_from_urdf`: False takes every angle as the file writes it.

    Returns
    -------
    (float, float)
        T and V (J); V is zero when every centre of mass is at the base origin's height.

    Raises
    ------
    UrdfError
        As :func:`urdf_link_poses`, or ``qd`` or ``gravity`` of the wrong length or not finite.

    Examples
    --------
    >>> T, V = urdf_energies(PENDULUM, [0.0], [2.0])  # 2 kg, centre 0.5 m out, I_zz 0.17 about it
    >>> round(T, 12), round(V, 12)  # 1/2 (0.17 + 2 * 0.5^2) 2^2 and -m g . c with c = (0.5, 0, 1)
    (1.34, 19.62)
    """
    read = _read(source, snap_angles)
    links, joints = read.links, read.joints
    base, chain = _chain(links, joints, base if base is not None else read.base, tip)
    poses = urdf_link_poses(source, q, base, tip, snap_angles)
    rates = _finite_values(qd, "qd", "rates")
    moving = [joint for joint in chain if joint.kind in MOVING]
    if rates.shape != (len(moving),):
        raise UrdfError(f"qd: {rates.size} rates given; the chain from {base!r} has {len(moving)} moving joints")
    g = _finite_values(gravity if gravity is not None else _default_gravity(read, base)[0], "gravity", "components")
    if g.shape != (3,):
        raise UrdfError(f"gravity: {g.size} components given; give 3 (m/s^2, in the base link's frame)")
    axes = []  # (origin, axis) of each moving joint, in the base frame
    for joint in moving:
        frame = poses[joint.child]  # the joint frame turned or slid by q: same axis, a point on it
        axis = frame[:3, :3] @ np.array([float(x) for x in joint.axis])
        axes.append((frame[:3, 3], axis / np.linalg.norm(axis)))
    driven_by = {name: k for k, names in enumerate(_members(joints, chain), start=1) for name in names}
    kinetic = potential = 0.0
    for name, pose in poses.items():
        link = links[name]
        mass = float(link.mass)
        if mass == 0.0:
            continue
        R = pose[:3, :3]
        centre = R @ np.array([float(x) for x in link.com]) + pose[:3, 3]
        w, v = np.zeros(3), np.zeros(3)
        for joint, (origin, axis), rate in list(zip(moving, axes, rates))[:driven_by.get(name, 0)]:
            if joint.kind == "prismatic":
                v += axis * rate
            else:
                w += axis * rate
                v += np.cross(axis, centre - origin) * rate
        inertia = R @ np.array(link.inertia.evalf().tolist(), dtype=float) @ R.T
        kinetic += 0.5 * mass * v @ v + 0.5 * w @ inertia @ w
        potential -= mass * g @ centre
    return float(kinetic), float(potential)


BUNDLED = {"ur5": Path(__file__).parent / "robots" / "ur_description" / "urdf" / "ur5.urdf",
           "iiwa14": Path(__file__).parent / "robots" / "kuka_iiwa" / "urdf" / "iiwa14.urdf"}


def bundled_urdf(name: str = "ur5") -> Path:
    """A URDF shipped with the package, with its meshes: a robot no one here described.

    ``"ur5"``: Universal Robots' UR5 as example-robot-data 6.0.0 ships it (ROS-Industrial's
    ``ur_description``, BSD), with its collision meshes as visuals; the folder's README says what
    was changed (only the mesh names). Lesson 12 reads it. ``"iiwa14"``: KUKA's LBR iiwa 14 (7
    joints) with the kinematics, limits and inertials of Drake's model (BSD), without meshes.

    Parameters
    ----------
    name : str
        ``"ur5"`` or ``"iiwa14"``.

    Returns
    -------
    pathlib.Path
        The ``.urdf`` file (its meshes beside it, inside its ``package.xml`` folder).

    Raises
    ------
    ValueError
        For another name, listing those there are.

    Examples
    --------
    >>> robot_from_urdf(bundled_urdf("ur5")).dof
    6
    """
    if name not in BUNDLED:
        raise ValueError(f"name: no bundled URDF {name!r}; there are {sorted(BUNDLED)}")
    return BUNDLED[name]


def _rational(value: sp.Expr) -> sp.Expr:
    """A mass property as a rational: exact where it is one; a body merged across a fixed joint
    turned by pi/4 has irrational entries (sqrt(2)/2), kept to double precision (their float's
    decimal text), which the canonical form's rational coefficients need."""
    value = value if value.is_Rational else sp.simplify(value)
    return value if value.is_Rational else sp.Rational(repr(float(value)))


PENDULUM = """<robot name="pendulum">
  <link name="base"/>
  <joint name="swing" type="revolute">
    <parent link="base"/><child link="rod"/>
    <origin xyz="0 0 1" rpy="1.5707963268 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" velocity="2" effort="50"/>
  </joint>
  <link name="rod">
    <inertial><mass value="2"/><origin xyz="0.5 0 0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.17" iyz="0" izz="0.17"/></inertial>
    <visual><origin xyz="0.5 0 0" rpy="0 1.5707963268 0"/><geometry><cylinder radius="0.02" length="1"/></geometry></visual>
  </link>
</robot>
"""


SCARA = """<robot name="scara">
  <link name="base"><inertial><mass value="10"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="arm1"/><origin xyz="0 0 0.4"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" velocity="3" effort="60"/>
  </joint>
  <link name="arm1">
    <inertial><mass value="4"/><origin xyz="0.175 0 0.02"/>
      <inertia ixx="0.004" ixy="0" ixz="0.0004" iyy="0.045" iyz="0" izz="0.046"/></inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="arm1"/><child link="arm2"/><origin xyz="0.35 0 0.05"/><axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" velocity="4" effort="30"/>
  </joint>
  <link name="arm2">
    <inertial><mass value="2.5"/><origin xyz="0.14 0.01 0" rpy="1.5707963268 0 0"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.02" iyz="0.0001" izz="0.0205"/></inertial>
  </link>
  <joint name="quill" type="prismatic">
    <parent link="arm2"/><child link="spline"/><origin xyz="0.3 0 0"/><axis xyz="0 0 -1"/>
    <limit lower="0" upper="0.2" velocity="1.1" effort="200"/>
  </joint>
  <link name="spline">
    <inertial><mass value="1.2"/><origin xyz="0 0 0.1"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.0002"/></inertial>
  </link>
  <joint name="wrist" type="continuous">
    <parent link="spline"/><child link="tool"/><origin xyz="0 0 -0.05" rpy="3.14159265359 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <link name="tool">
    <inertial><mass value="0.6"/><origin xyz="0.02 0 0.03"/>
      <inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0003"/></inertial>
  </link>
</robot>
"""
"""A SCARA arm (two turns, a quill that slides down, a wrist), for examples and tests of a
prismatic joint: ``robot_from_urdf(SCARA)``."""

__all__ = ["BUNDLED", "bundled_urdf", "implausible_inertials", "inertial_checks", "joint_transform", "MAX_BYTES", "MAX_ELEMENTS", "MAX_LENGTH", "MAX_MESH_BYTES", "MESH_FILES", "MIN_AXIS",
           "NOISE", "PENDULUM", "read_urdf", "SCARA", "SNAP_NOTICE", "SnappedAngle", "UNRATED_EFFORT", "robot_from_urdf", "to_urdf", "urdf_energies",
           "urdf_link_poses", "urdf_visual_parts", "UrdfError", "UrdfJoint", "UrdfLink", "UrdfVisual", "UrdfWarning"]
