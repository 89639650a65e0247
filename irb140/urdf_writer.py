"""Robots out as URDF (beyond the paper): :func:`to_urdf` writes any numeric robot as one URDF link
per DH frame and one joint per DH row; :mod:`irb140.urdf` reads URDF files in (and re-exports
:func:`to_urdf`).

**Built, not pasted.** The file is an :mod:`xml.etree.ElementTree` tree that the library serialises:
every name and number is an attribute it escapes, and characters beyond ASCII go out as character
references (the file is ASCII whatever the locale's encoding). A robot named
``x--> <!DOCTYPE ...>`` is that name in an attribute, no markup; the only comments are the
package's own words and numbers. Before anything is written every name is checked to be one line
of text XML can hold (no control character: a tab or newline in a name is refused, not changed),
every number to be finite and every length within ``MAX_LENGTH`` (which the reader refuses
beyond), and every scene part to hang on a frame of the robot, with positive finite sizes and a
rigid placement: what is written reads back as the same robot, parts and drives.

**Gravity.** URDF has no gravity: every other reader (urdfdom, Pinocchio, pybullet, Gazebo) takes
-z of the root link as "down". The file's root is therefore a link ``world``, and a fixed joint
``world_to_base`` turns DH frame 0 (the link ``base``) so that the robot's gravity points along
the world's -z; the exact vector, in frame 0, also goes to an ``<irb140 gravity=... base="base">``
element, which :func:`irb140.urdf.robot_from_urdf` reads (and takes ``base`` as the default base).

This module sits below :mod:`irb140.urdf` (the reader uses its :class:`UrdfError`,
:class:`UrdfWarning`, ``UNRATED_EFFORT``, ``MAX_LENGTH`` and :func:`modified_dh_transform`).
"""

from __future__ import annotations

import math
import numbers
import os
import unicodedata
from typing import Any, Sequence
from xml.etree import ElementTree

import numpy as np
import sympy as sp

from . import __version__
from .drives import check_drive_train
from .files import atomic_open
from .robot import angle_cos_sin, Robot, to_modified

UNRATED_EFFORT = 1e6  # N m (N on a slide): written where a robot states no torque limit, read back as none
MAX_LENGTH = 1e6  # m: no machine is a thousand km long; beyond it a length is a slip of units (or an attack)
RIGID_TOLERANCE = 1e-9  # how far a part's rotation may be from orthonormal
_CYLINDER_ALONG_Z = np.array([[1.0, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]])  # Rx(-pi/2)


class UrdfError(ValueError):
    """A URDF that cannot be read as a serial arm, or a robot that cannot be written as one; the
    message names the file, joint, link, part or field and the fix.

    A ``ValueError``; nothing is built or written when it is raised.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> to_urdf(planar_2link(), parts=[(9, "lamp", "link", 0.05, np.eye(4))])
    Traceback (most recent call last):
    ...
    irb140.urdf_writer.UrdfError: parts[0] (lamp): frame 9 is not a frame of the robot (0..2); hang the part on one of its frames
    """


class UrdfWarning(UserWarning):
    """A URDF read with a choice the user should know of: an angle snapped to a multiple of pi,
    joints held at zero and their mass lumped, an irrational DH length rounded to its double,
    gravity taken through the links above the base. The message names the joints or fields and
    the amounts; the robot keeps a record where there is one (``Robot.snapped_angles``).

    Examples
    --------
    >>> import warnings
    >>> from irb140.urdf import robot_from_urdf
    >>> text = '''<robot name="p"><link name="base"/>
    ...   <joint name="swing" type="revolute"><parent link="base"/><child link="rod"/>
    ...     <origin rpy="1.57 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="2" effort="5"/></joint>
    ...   <link name="rod"><inertial><mass value="1"/><origin xyz="0.5 0 0"/>
    ...     <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link></robot>'''
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     robot = robot_from_urdf(text)
    >>> caught[0].category.__name__, robot.snapped_angles[0].value
    ('UrdfWarning', 'pi/2')
    """


def modified_dh_transform(a: Any, d: Any, alpha: sp.Expr, theta: sp.Expr) -> sp.Matrix:
    """One modified (Craig) DH row's transform ``Rx(alpha) Tx(a) Rz(theta) Tz(d)``, exactly.

    The cosines and sines come from :func:`irb140.robot.angle_cos_sin`, so a rotation
    ``2 atan(t)`` has rational entries.

    Parameters
    ----------
    a, d : number or sympy.Expr
        The row's lengths (m).
    alpha, theta : sympy.Expr
        Its twist and joint angle (rad).

    Returns
    -------
    sympy.Matrix
        4x4.

    Examples
    --------
    >>> modified_dh_transform(1, 2, sp.pi / 2, 0)[:3, :]
    Matrix([
    [1, 0,  0,  1],
    [0, 0, -1, -2],
    [0, 1,  0,  0]])
    """
    Rx, Rz = sp.eye(4), sp.eye(4)
    (ca, sa), (ct, st) = angle_cos_sin(alpha), angle_cos_sin(theta)
    Rx[1:3, 1:3] = sp.Matrix([[ca, -sa], [sa, ca]])
    Rz[0:2, 0:2] = sp.Matrix([[ct, -st], [st, ct]])
    Tx, Tz = sp.eye(4), sp.eye(4)
    Tx[0, 3], Tz[2, 3] = a, d
    return Rx * Tx * Rz * Tz


def _unwritable(character: str) -> bool:
    """A character a URDF name cannot hold: a control character (tab and newline among them, which
    a reader turns into spaces), a lone surrogate or a non-character XML 1.0 refuses."""
    return unicodedata.category(character) in ("Cc", "Cs") or character in "\ufffe\uffff"


def _name(value: Any, where: str, required: bool = False) -> str:
    """A name checked for writing: text, one line, characters XML holds (``required``: not empty)."""
    if not isinstance(value, str):
        raise UrdfError(f"{where}: expected text, got {type(value).__name__} {value!r}")
    if required and not value:
        raise UrdfError(f"{where}: empty; give a name")
    bad = next((c for c in value if _unwritable(c)), None)
    if bad is not None:
        raise UrdfError(f"{where}: {value!r} holds the character {bad!r} (U+{ord(bad):04X}), a control character or one "
                        "XML cannot hold; a URDF name is one line of printable text: remove it")
    return value


def _finite(value: Any, where: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise UrdfError(f"{where}: expected a number, got {value!r}") from None
    if not math.isfinite(number):
        raise UrdfError(f"{where}: {value} is not a finite number; give a finite value")
    return number


def _length(value: Any, where: str) -> float:
    number = _finite(value, where)
    if abs(number) > MAX_LENGTH:
        raise UrdfError(f"{where}: {number!r} m is beyond {MAX_LENGTH:g} m, which no machine reaches (and the reader "
                        "refuses); check the units")
    return number


def _size(value: Any, where: str) -> float:
    number = _length(value, where)
    if number <= 0:
        raise UrdfError(f"{where}: {number!r} must be positive (a URDF reader refuses a shape without size)")
    return number


def _decimal(value: sp.Expr, where: str, length: bool = False) -> str:
    """An exact number as URDF text: its exact decimal where it has one (89159/1000000 -> 0.089159),
    else the nearest double's shortest text; finite (a ``length`` within ``MAX_LENGTH``)."""
    (_length if length else _finite)(value, where)
    value = sp.nsimplify(value) if not value.is_Rational else value
    if value.is_Rational:
        p, q = int(value.p), int(value.q)
        twos = fives = 0
        while q % 2 == 0:
            q, twos = q // 2, twos + 1
        while q % 5 == 0:
            q, fives = q // 5, fives + 1
        if q == 1:
            digits = max(twos, fives)
            scaled = abs(p) * 10 ** digits // int(value.q)
            text = str(scaled).rjust(digits + 1, "0")
            text = (text[:-digits] + "." + text[-digits:]).rstrip("0").rstrip(".") if digits else text
            return ("-" if p < 0 else "") + text
    return repr(float(value))


def _floats(values: Sequence[float]) -> str:
    return " ".join(repr(float(x) + 0.0) for x in values)  # + 0.0: no "-0.0"


def _rpy(R: Any) -> tuple[float, float, float]:
    """URDF's (roll, pitch, yaw) of a rotation, R = Rz(yaw) Ry(pitch) Rx(roll)."""
    R = np.array(sp.Matrix(R).evalf(30).tolist(), dtype=float)
    if abs(R[2, 0]) < 1 - 1e-12:
        return math.atan2(R[2, 1], R[2, 2]), -math.asin(R[2, 0]), math.atan2(R[1, 0], R[0, 0])
    pitch = -math.copysign(math.pi / 2, R[2, 0])  # gimbal lock: roll and yaw turn about one axis
    return 0.0, pitch, math.atan2(-R[0, 1], R[1, 1])


def _rigid(local: Any, where: str) -> np.ndarray:
    """A part's 4x4 placement checked: finite, a rotation and a translation within ``MAX_LENGTH``."""
    try:
        T = np.array(local, dtype=float)
    except (TypeError, ValueError):
        raise UrdfError(f"{where}: its transform is not a 4x4 array of numbers") from None
    if T.shape != (4, 4) or not np.isfinite(T).all():
        raise UrdfError(f"{where}: its transform must be a finite 4x4 array, got shape {T.shape}")
    R = T[:3, :3]
    if (np.abs(R.T @ R - np.eye(3)).max() > RIGID_TOLERANCE or np.linalg.det(R) < 0
            or np.abs(T[3] - [0, 0, 0, 1]).max() > RIGID_TOLERANCE):
        raise UrdfError(f"{where}: its transform is not a rigid motion (a rotation and a translation); URDF places "
                        "shapes by xyz and rpy only")
    for k, x in enumerate(T[:3, 3]):
        _length(x, f"{where} translation[{k}]")
    return T


def _part(part: Any, k: int, dof: int) -> tuple:
    """One scene part (:func:`irb140.viz.visual_parts`'s form) checked for writing."""
    try:
        node, name, kind, size, local, *colour = part
        if len(colour) > 1:
            raise ValueError
    except (TypeError, ValueError):
        raise UrdfError(f"parts[{k}]: expected (frame, name, kind, size, transform) as irb140.viz.visual_parts "
                        f"gives, or with a colour (rgba) as irb140.urdf.urdf_visual_parts does, got {part!r}") from None
    where = f"parts[{k}] ({_name(name, f'parts[{k}] name')})"
    if isinstance(node, (bool, np.bool_)) or not isinstance(node, (int, np.integer)) or not 0 <= node <= dof:
        raise UrdfError(f"{where}: frame {node!r} is not a frame of the robot (0..{dof}); hang the part on one of "
                        "its frames")
    _name(kind, f"{where} kind", required=True)
    if kind == "mesh":
        if isinstance(size, str) or not hasattr(size, "__len__") or len(size) != 2:
            raise UrdfError(f"{where}: a mesh's size is (file name, scale), got {size!r}")
        size = (_name(size[0], f"{where} mesh file name", required=True),
                tuple(_size(x, f"{where} mesh scale[{j}]") for j, x in enumerate(_three(size[1], f"{where} mesh scale"))))
    elif kind != "triad":  # left out (axes are no body)
        if isinstance(size, (numbers.Real, np.ndarray)) and np.ndim(size) == 0:
            size = _size(size, f"{where} size")  # a sphere's radius
        elif not isinstance(size, (str, bytes)) and hasattr(size, "__len__") and len(size) in (2, 3):
            size = tuple(_size(x, f"{where} size[{j}]") for j, x in enumerate(size))
        else:
            raise UrdfError(f"{where}: size {size!r} is neither a sphere's radius, a cylinder's (length, radius) nor a "
                            "box's three sides")
    rgba = colour[0] if colour else None
    if rgba is not None:
        rgba = tuple(_finite(x, f"{where} colour[{j}]") for j, x in enumerate(_four(rgba, f"{where} colour")))
        if not all(0 <= x <= 1 for x in rgba):
            raise UrdfError(f"{where} colour: {rgba} must each be in [0, 1] (red, green, blue, alpha)")
    return int(node), name, kind, size, _rigid(local, where), rgba


def _four(values: Any, where: str) -> list:
    if isinstance(values, str) or not hasattr(values, "__len__") or len(values) != 4:
        raise UrdfError(f"{where}: expected 4 numbers (red, green, blue, alpha), got {values!r}")
    return list(values)


def _three(values: Any, where: str) -> list:
    if isinstance(values, str) or not hasattr(values, "__len__") or len(values) != 3:
        raise UrdfError(f"{where}: expected 3 numbers, got {values!r}")
    return list(values)


def _visual(link: ElementTree.Element, part: tuple, frame_shift: np.ndarray):
    """One checked part as a ``<visual>`` of the link of its frame; ``frame_shift`` takes it from
    the robot's frame into the written one."""
    _, name, kind, size, local, rgba = part
    placed = frame_shift @ local
    visual = ElementTree.SubElement(link, "visual", {"name": name})
    origin = ElementTree.SubElement(visual, "origin")
    geometry = ElementTree.SubElement(visual, "geometry")
    if kind == "mesh":
        ElementTree.SubElement(geometry, "mesh", {"filename": size[0], "scale": _floats(size[1])})
    elif np.ndim(size) == 0:
        ElementTree.SubElement(geometry, "sphere", {"radius": repr(float(size))})
    elif len(size) == 3:
        ElementTree.SubElement(geometry, "box", {"size": _floats(size)})
    else:  # the viewer's cylinders lie along y, URDF's along z
        placed = placed @ _CYLINDER_ALONG_Z
        ElementTree.SubElement(geometry, "cylinder", {"radius": repr(float(size[1])), "length": repr(float(size[0]))})
    origin.attrib.update({"xyz": _floats(placed[:3, 3]), "rpy": _floats(_rpy(placed[:3, :3]))})
    # a reader keeps one colour per material name: a coloured part's material is named by its colour
    material = ElementTree.SubElement(visual, "material", {"name": kind if rgba is None else "rgba " + _floats(rgba)})
    if rgba is not None:
        ElementTree.SubElement(material, "color", {"rgba": _floats(rgba)})


def _limit(robot: Robot, joint: int) -> dict[str, str]:
    """A joint's ``limit`` attributes. URDF requires effort and velocity: an unknown velocity is
    written 0 (unknown); an unknown effort ``UNRATED_EFFORT``, since Gazebo reads effort 0 as "no
    torque allowed" and would hold the joint limp."""
    where = f"joint {joint + 1} limit"
    attributes = {}
    if robot.joint_limits is not None:
        low, high = robot.joint_limits[joint]
        attributes.update(lower=repr(_finite(low, f"{where} lower")), upper=repr(_finite(high, f"{where} upper")))
    attributes["velocity"] = (repr(_finite(robot.speed_limits[joint], f"{where} velocity"))
                              if robot.speed_limits is not None else "0")
    attributes["effort"] = (repr(_finite(robot.effort_limits[joint], f"{where} effort"))
                            if robot.effort_limits is not None else repr(UNRATED_EFFORT))
    return attributes


def _level_rotation(gravity: Sequence[Any]) -> np.ndarray:
    """The rotation R (world <- frame 0) that turns the direction of ``gravity`` (in frame 0) onto
    the world's -z, about their common normal (Rodrigues' formula); the identity for no gravity or
    gravity along -z, a half turn about x for gravity along +z."""
    g = np.array([float(x) for x in gravity])
    if not np.any(g):
        return np.eye(3)
    g = g / np.linalg.norm(g)
    down = np.array([0.0, 0.0, -1.0])
    v, c = np.cross(g, down), float(g @ down)
    if np.linalg.norm(v) < 1e-15:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    skew = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    R = np.eye(3) + skew + skew @ skew / (1.0 + c)
    return np.where(np.abs(R) < 1e-15, 0.0, R)  # a quarter turn about x: exact zeros, so rpy is exact


def _serialised(root: ElementTree.Element, header: str) -> str:
    """The tree as text: indented, each comment on the line of the element before it, ASCII."""
    ElementTree.indent(root, space="  ")
    for parent in root.iter():
        for before, element in zip(parent, parent[1:]):
            if element.tag is ElementTree.Comment:
                before.tail = "  "
    body = ElementTree.tostring(root, encoding="us-ascii").decode("ascii")
    # ElementTree closes an empty element with " />"; the attributes it escaped hold no ">", and
    # the comments are the package's own words, so this only tightens empty elements to "/>"
    body = body.replace(" />", "/>")
    comment = ElementTree.tostring(ElementTree.Comment(header), encoding="us-ascii").decode("ascii")
    return "\n".join(['<?xml version="1.0"?>', comment, body, ""])


def to_urdf(robot: Robot, path: str | os.PathLike | None = None, drives: Any = None, parts: Sequence | None = None) -> str:
    """The robot as URDF (module text): one link per DH frame, one revolute or prismatic joint per row.

    The root is a link ``world`` whose -z is the robot's gravity: a fixed joint ``world_to_base``
    turns frame 0 (the link ``base``) so, for readers that take -z as down (all but this package,
    which reads the exact vector from ``<irb140 gravity>``). A classic-DH robot is written in its modified form (:func:`irb140.robot.to_modified`: the same
    dynamics). Ranges, speeds and torques go to ``limit`` (URDF requires effort and velocity: an
    unknown speed is written 0, an unknown torque ``UNRATED_EFFORT``, 10^6 N m, with a comment that
    it is no rating, since Gazebo reads an effort of 0 as "no torque allowed"; a robot without
    ranges gets ``continuous`` joints); a drive train's friction to ``dynamics`` (``damping`` =
    F_v, ``friction`` = F_c). URDF has no field for the reflected rotor inertia N^2 I_m: it is
    written as a comment, and reading the file back gives the rigid-body robot.

    Parameters
    ----------
    robot : Robot
        A numeric robot; its name must be one line of text (no control characters).
    path : path, optional
        Also write the file there (atomically).
    drives : DriveTrain, optional
        Friction to write.
    parts : list, optional
        Scene parts to write as ``<visual>`` geometry, in the form of :func:`irb140.viz.visual_parts`
        and in the robot's own frames: ``silhouette_parts(datasheet())`` exports the IRB 140's
        housings as boxes and cylinders (triads are left out).

    Returns
    -------
    str
        The URDF text (ASCII).

    Raises
    ------
    UrdfError
        Naming the field, before anything is written: a symbolic robot, a name with a control
        character, a number that is not finite or a length beyond ``MAX_LENGTH``, a part on a frame
        the robot does not have, of a size that is not positive or placed by a transform that is
        not rigid.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.urdf import robot_from_urdf
    >>> text = to_urdf(planar_2link())
    >>> back = robot_from_urdf(text)
    >>> [link.mass for link in back.links], back.gravity
    ([1, 1], (0, -981/100, 0))
    """
    if not isinstance(robot, Robot):
        raise UrdfError(f"robot: expected a Robot (irb140.arms, irb140.robot.robot_from_rows), got {type(robot).__name__}")
    name = _name(robot.name, "robot name", required=True)
    if robot.is_symbolic:
        raise UrdfError(f"robot {name!r} has symbolic parameters; URDF needs numbers: substitute them first")
    if drives is not None:
        drives = check_drive_train(drives, robot.dof, f"robot {name!r}")
    if isinstance(parts, (str, bytes)):
        raise UrdfError("parts: expected a list of scene parts (irb140.viz.visual_parts), got text")
    checked = [_part(part, k, robot.dof) for k, part in enumerate(parts or [])]
    modified = robot if robot.convention == "modified" else to_modified(robot)
    gravity = " ".join(_decimal(g, f"gravity[{k}]") for k, g in enumerate(robot.gravity))
    root = ElementTree.Element("robot", {"name": name})
    ElementTree.SubElement(root, "irb140", {"gravity": gravity, "base": "base"})
    root.append(ElementTree.Comment(" URDF has no gravity: other readers ignore this element and take -z of the link "
                                    "world as down, which the joint world_to_base turns frame 0 (base) to "))
    ElementTree.SubElement(root, "link", {"name": "world"})
    mount = ElementTree.SubElement(root, "joint", {"name": "world_to_base", "type": "fixed"})
    ElementTree.SubElement(mount, "parent", {"link": "world"})
    ElementTree.SubElement(mount, "child", {"link": "base"})
    ElementTree.SubElement(mount, "origin", {"xyz": "0 0 0", "rpy": _floats(_rpy(_level_rotation(robot.gravity)))})
    links = [ElementTree.SubElement(root, "link", {"name": "base"})]
    for i, link in enumerate(modified.links, start=1):
        row = modified_dh_transform(link.a, link.d, link.alpha, link.theta_offset)  # the joint's origin at q = 0
        kind = "prismatic" if link.prismatic else "revolute" if robot.joint_limits is not None else "continuous"
        joint = ElementTree.SubElement(root, "joint", {"name": f"joint{i}", "type": kind})
        ElementTree.SubElement(joint, "parent", {"link": links[-1].get("name")})
        ElementTree.SubElement(joint, "child", {"link": f"link{i}"})
        xyz = " ".join(_decimal(x, f"joint {i} origin xyz[{k}]", length=True) for k, x in enumerate(row[:3, 3]))
        ElementTree.SubElement(joint, "origin", {"xyz": xyz, "rpy": _floats(_rpy(row[:3, :3]))})
        ElementTree.SubElement(joint, "axis", {"xyz": "0 0 1"})
        if (robot.joint_limits is not None or robot.speed_limits is not None or robot.effort_limits is not None
                or link.prismatic):  # URDF requires a limit on a prismatic joint
            ElementTree.SubElement(joint, "limit", _limit(robot, i - 1))
            if robot.effort_limits is None:
                joint.append(ElementTree.Comment(f" effort {UNRATED_EFFORT!r}: not a rating; the robot states no torque "
                                                 "limit (URDF requires one, and Gazebo reads 0 as no torque at all) "))
        if drives is not None:
            drive = drives.drives[i - 1]
            ElementTree.SubElement(joint, "dynamics", {"damping": repr(drive.viscous), "friction": repr(drive.coulomb)})
            joint.append(ElementTree.Comment(f" reflected rotor inertia N^2 I_m = {drive.reflected_inertia!r} kg m^2 "))
        body = ElementTree.SubElement(root, "link", {"name": f"link{i}"})
        inertial = ElementTree.SubElement(body, "inertial")
        com = " ".join(_decimal(x, f"link {i} com[{k}]", length=True) for k, x in enumerate(link.com))
        ElementTree.SubElement(inertial, "origin", {"xyz": com, "rpy": "0 0 0"})
        ElementTree.SubElement(inertial, "mass", {"value": _decimal(link.mass, f"link {i} mass")})
        ElementTree.SubElement(inertial, "inertia", {
            key: _decimal(link.inertia[r][c], f"link {i} inertia {key}")
            for key, r, c in (("ixx", 0, 0), ("ixy", 0, 1), ("ixz", 0, 2), ("iyy", 1, 1), ("iyz", 1, 2), ("izz", 2, 2))})
        links.append(body)
    # a part drawn in classic frame i sits in modified frame i moved by X_i = Tx(a_i) Rx(alpha_i)
    # (Tx and Rx commute, so X_i is the modified row (a_i, 0, alpha_i, 0))
    shifts = [np.eye(4)] + [np.eye(4) if robot.convention == "modified" else
                            np.array(modified_dh_transform(link.a, 0, link.alpha, 0).evalf(), dtype=float)
                            for link in robot.links]
    for part in checked:
        if part[2] != "triad":
            _visual(links[part[0]], part, shifts[part[0]])
    text = _serialised(root, f" written by irb140 {__version__} (modified DH frames); gravity in the base frame: "
                             f"{gravity} m/s^2 ")
    if path is not None:
        with atomic_open(path) as handle:
            handle.write(text)
    return text


__all__ = ["MAX_LENGTH", "modified_dh_transform", "RIGID_TOLERANCE", "to_urdf", "UNRATED_EFFORT", "UrdfError",
           "UrdfWarning"]
