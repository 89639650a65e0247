"""Is a link's inertia one its body can have? The radius of gyration against the size of its drawing.

A body of mass m whose points all lie within a distance R of its centre of mass has, about any
axis through that centre, ``I = integral of r_perp^2 dm <= m R^2``: its radius of gyration
``k = sqrt(I_max / m)`` (I_max the largest principal moment) is at most R. A robot description
does not state R, but the geometry a link is drawn with bounds it from *above*: a body inside its
``<visual>`` meshes and shapes (or inside its ``<collision>`` ones) has no point farther from its
centre of mass than the farthest point of that drawing, its *reach*. So ``k > reach`` proves the
inertia impossible for that body, and this module flags exactly that (:func:`inertial_check`),
with a tolerance of ``MESH_TOLERANCE`` where the reach is a mesh's farthest vertex: a mesh's
vertices lie on the surface it approximates, and between them a curved surface bulges outwards
(by ``sec(pi/n) - 1`` of the reach for a circle drawn with n segments; 5 % covers n >= 11). The
primitive shapes are exact, so they get none. A link's joint origins bound nothing: they are
points on its axes, not necessarily of its body (the UR5's shoulder link carries the next joint
0.136 m from its centre of mass, while its mesh reaches 0.092 m), and even a point of the body,
at most R away, bounds R only from below, which can never show that k exceeds R. A link with no
geometry, or whose meshes were not all read, is *not checked*. Such a slip is easy to make and invisible in a simulation:
ROS-Industrial's ``ur_description`` gave the UR5's wrist links the inertia of a cylinder 0.6 m
in radius (lesson 12). :func:`irb140.urdf.inertial_checks` applies it to a URDF;
:func:`irb140.urdf.robot_from_urdf` warns with :class:`ImplausibleInertiaWarning` and loads
the file as written.

The reach of each shape is exact: the farthest point of a box is a corner, of a cylinder a point
on a rim circle, of a sphere its centre's distance plus its radius, of a mesh (of any body inside
its convex hull) its farthest vertex (:func:`stl_vertices` reads STL, binary or ASCII).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

# How far beyond its farthest vertex a mesh's surface may bulge, as a fraction of the reach: an arc
# drawn with n segments bulges by sec(pi/n) - 1 (4.2 % for n = 11, 5.1 % for n = 10).
MESH_TOLERANCE = 0.05


class ImplausibleInertiaWarning(UserWarning):
    """A link's inertia is too large for its size (:func:`irb140.urdf.robot_from_urdf` warns, and loads it).

    Examples
    --------
    >>> issubclass(ImplausibleInertiaWarning, UserWarning)
    True
    """


@dataclass(frozen=True)
class Drawing:
    """One complete drawing of a link (its ``<visual>`` elements, or its ``<collision>`` elements) and its reach.

    Parameters
    ----------
    name : str
        "visual" or "collision".
    shapes : float
        The farthest point of its boxes, cylinders and spheres from the centre of mass (m); 0 for none.
    meshes : float
        The farthest vertex of its meshes from the centre of mass (m); 0 for none.
    elements : int
        How many elements the drawing has.
    unread : tuple of str
        Why some were not read (a mesh not found, not STL, an element that could not be parsed):
        a drawing with a part missing bounds only that part of the body, so it bounds nothing.

    Examples
    --------
    >>> Drawing("collision", meshes=0.1386, elements=1).describe()
    'collision meshes'
    >>> Drawing("visual", elements=1, unread=("visual mesh 'a.dae' is not STL",)).complete
    False
    """

    name: str
    shapes: float = 0.0
    meshes: float = 0.0
    elements: int = 0
    unread: tuple = ()

    @property
    def complete(self) -> bool:
        """It has elements, and all of them were read."""
        return self.elements > 0 and not self.unread and max(self.shapes, self.meshes) > 0

    def describe(self) -> str:
        """What it is made of, e.g. "visual meshes and shapes"."""
        kinds = [kind for kind, reach in (("meshes", self.meshes), ("shapes", self.shapes)) if reach > 0]
        return f"{self.name} {' and '.join(kinds)}"


@dataclass(frozen=True)
class InertialCheck:
    """A link's radius of gyration against the reach of its geometry.

    Parameters
    ----------
    link : str
        The link's name.
    mass : float
        Its mass (kg).
    largest_moment : float
        Its largest principal moment of inertia about the centre of mass (kg m^2).
    reach : float
        The farthest point of its geometry from its centre of mass (m): an upper bound of the
        body's own farthest point; 0 where it is not checked.
    geometry : str
        What the reach is measured on ("its visual meshes and collision meshes"), or, for a link
        not checked, why ("not checked: no geometry").
    ratio_allowed : float
        The k / reach above which it is flagged: 1, or up to ``1 + MESH_TOLERANCE`` where the
        farthest point is a mesh vertex.

    Examples
    --------
    >>> check = InertialCheck("wrist", 1.219, 0.21942, 0.1386, "its meshes")  # the UR5's wrist 1 (lesson 12)
    >>> round(check.radius_of_gyration, 4), round(check.ratio, 2), check.plausible
    (0.4243, 3.06, False)
    >>> InertialCheck("link4", 1.0, 0.5, 0.0, "not checked: no geometry").plausible
    True
    """

    link: str
    mass: float
    largest_moment: float
    reach: float
    geometry: str = "its geometry"
    ratio_allowed: float = 1.0

    @property
    def radius_of_gyration(self) -> float:
        """k = sqrt(I_max / m) (m)."""
        return math.sqrt(max(self.largest_moment, 0.0) / self.mass)

    @property
    def checked(self) -> bool:
        """Its geometry bounds its size (a reach was measured)."""
        return self.reach > 0

    @property
    def ratio(self) -> float:
        """k / reach (nan where it is not checked)."""
        return self.radius_of_gyration / self.reach if self.checked else math.nan

    @property
    def plausible(self) -> bool:
        """Not flagged: k within ``ratio_allowed`` times the reach, or not checked."""
        return not self.checked or self.ratio <= self.ratio_allowed

    def message(self) -> str:
        """The warning's text: the link, its k and its reach, and what the reach is measured on."""
        return (f"link {self.link!r}: radius of gyration sqrt(I_max/m) = sqrt({self.largest_moment:.4g} kg m^2 / "
                f"{self.mass:.4g} kg) = {self.radius_of_gyration:.3f} m, {self.ratio:.1f} times the {self.reach:.3f} m "
                f"that {self.geometry} reach from its centre of mass. A body inside that geometry has no point "
                f"farther away, and no body's radius of gyration exceeds the distance to its farthest point, so this "
                f"inertia is impossible for it (a length or a decimal point off, or wrong units?): it is loaded as "
                f"written")


def inertial_check(link: str, mass: float, largest_moment: float, drawings: Sequence[Drawing],
                   tolerance: float = MESH_TOLERANCE) -> InertialCheck:
    """A link's check from its drawings: bounded by the farthest of its complete ones, or not checked.

    Parameters
    ----------
    link : str
    mass : float
        kg.
    largest_moment : float
        kg m^2, about the centre of mass.
    drawings : sequence of Drawing
        Its visual and collision drawings; only complete ones bound the body (a body inside each
        of two drawings is inside the larger: the farthest is the bound that assumes least).
    tolerance : float
        Allowed for a reach that is a mesh vertex (``MESH_TOLERANCE``).

    Returns
    -------
    InertialCheck

    Examples
    --------
    >>> wrist = inertial_check("wrist_1_link", 1.219, 0.21942, [Drawing("visual", meshes=0.1386, elements=1)])
    >>> round(wrist.ratio, 2), wrist.ratio_allowed, wrist.plausible
    (3.06, 1.05, False)
    >>> inertial_check("link4", 1.0, 0.5, [Drawing("visual"), Drawing("collision")]).geometry
    'not checked: no geometry'
    """
    complete = [drawing for drawing in drawings if drawing.complete]
    if not complete:
        reasons = [reason for drawing in drawings for reason in drawing.unread]
        return InertialCheck(link, mass, largest_moment, 0.0, "not checked: " + ("; ".join(reasons) or "no geometry"))
    reach = max(max(drawing.shapes, drawing.meshes) for drawing in complete)
    allowed = max(max(drawing.shapes, (1 + tolerance) * drawing.meshes) for drawing in complete)
    return InertialCheck(link, mass, largest_moment, reach,
                         "its " + " and ".join(drawing.describe() for drawing in complete), allowed / reach)


def largest_moment(inertia) -> float:
    """The largest principal moment of a 3x3 inertia (kg m^2).

    Parameters
    ----------
    inertia : 3x3 array_like
        About the centre of mass.

    Returns
    -------
    float

    Examples
    --------
    >>> largest_moment([[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 0.5]])
    2.0
    """
    return float(np.linalg.eigvalsh(np.asarray(inertia, dtype=float)).max())


def shape_reach(point: Sequence[float], kind: str, size: Sequence[float], placement: np.ndarray) -> float:
    """The farthest a box, cylinder or sphere (a URDF shape, axis along its z) lies from a point.

    Parameters
    ----------
    point : 3 floats
        The point (m), in the frame the shape is placed in.
    kind : {"box", "cylinder", "sphere"}
    size : floats
        The box's sides (3), the cylinder's radius and length, the sphere's radius (m).
    placement : 4x4 array
        The shape's pose in that frame.

    Returns
    -------
    float
        The distance to its farthest point (m).

    Examples
    --------
    >>> round(shape_reach([0, 0, 0], "cylinder", (0.3, 0.8), np.eye(4)), 6)  # a rim: sqrt(0.3^2 + 0.4^2)
    0.5
    """
    local = np.linalg.inv(np.asarray(placement, dtype=float)) @ np.append(np.asarray(point, dtype=float), 1.0)
    p = local[:3]
    if kind == "sphere":
        return float(np.linalg.norm(p) + size[0])
    if kind == "box":
        return float(np.linalg.norm(np.abs(p) + np.asarray(size, dtype=float) / 2))  # the opposite corner
    radius, length = size
    return float(math.hypot(abs(p[2]) + length / 2, math.hypot(p[0], p[1]) + radius))  # the rim opposite


MAX_STL_TRIANGLES = 2_000_000


def stl_vertices(path: str | Path) -> np.ndarray:
    """The vertices of an STL mesh, binary or ASCII (m, as the file writes them; n x 3).

    Parameters
    ----------
    path : path
        The ``.stl`` file.

    Returns
    -------
    numpy.ndarray
        Every triangle's three vertices (repeats kept); empty (0 x 3) for a file that is not STL.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.NamedTemporaryFile("w", suffix=".stl", delete=False) as f:
    ...     _ = f.write("solid t\\nfacet normal 0 0 1\\nouter loop\\nvertex 0 0 0\\nvertex 1 0 0\\n"
    ...                 "vertex 0 2 0\\nendloop\\nendfacet\\nendsolid t\\n")
    >>> stl_vertices(f.name).max(axis=0)
    array([1., 2., 0.])
    """
    data = Path(path).read_bytes()
    if len(data) >= 84:
        count = int(np.frombuffer(data[80:84], "<u4")[0])
        if count <= MAX_STL_TRIANGLES and len(data) == 84 + 50 * count:  # binary: 50 bytes a triangle
            triangles = np.frombuffer(data[84:], dtype=np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)),
                                                                  ("attribute", "<u2")]))
            return triangles["vertices"].reshape(-1, 3).astype(float)
    number = rb"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
    found = re.findall(rb"vertex\s+(" + number + rb")\s+(" + number + rb")\s+(" + number + rb")", data)
    return np.array(found, dtype=float).reshape(-1, 3)


def obj_triangles(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """The vertices and triangles of a Wavefront OBJ mesh, of every object and group in it.

    Blender writes a part made of several objects as one file of several ``o`` (or ``g``) blocks
    that share one list of vertices; all of them are read (``v x y z`` and ``f`` lines; a face of
    more corners is cut into a fan of triangles; ``f 1/2/3`` and negative indices are read as
    OBJ defines them; texture coordinates, normals and materials are skipped).

    Parameters
    ----------
    path : path
        The ``.obj`` file.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Vertices (n x 3, as the file writes them) and triangles (m x 3 indices into them).

    Raises
    ------
    ValueError
        Naming the line: a number that is not one, not finite, or a face corner that is no vertex.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.NamedTemporaryFile("w", suffix=".obj", delete=False) as f:
    ...     _ = f.write("o one\\nv 0 0 0\\nv 1 0 0\\nv 0 1 0\\nf 1 2 3\\n"
    ...                 "o two\\nv 0 0 1\\nf 1/1/1 2/2/2 -1\\n")
    >>> vertices, triangles = obj_triangles(f.name)
    >>> vertices.shape, triangles.tolist()
    ((4, 3), [[0, 1, 2], [0, 1, 3]])
    """
    vertices, triangles = [], []
    for number, line in enumerate(Path(path).read_text(encoding="utf-8", errors="replace").splitlines(), start=1):
        words = line.split()
        if not words or words[0] not in ("v", "f"):
            continue
        try:
            if words[0] == "v":
                vertex = [float(word) for word in words[1:4]]
                if len(vertex) != 3 or not all(map(math.isfinite, vertex)):
                    raise ValueError
                vertices.append(vertex)
                continue
            corners = [int(word.split("/")[0]) for word in words[1:]]
        except ValueError:
            raise ValueError(f"{path}, line {number}: cannot read {line.strip()[:60]!r}") from None
        corners = [index - 1 if index > 0 else len(vertices) + index for index in corners]
        if any(not 0 <= index < len(vertices) for index in corners):
            raise ValueError(f"{path}, line {number}: a face corner is not one of the {len(vertices)} vertices before it")
        triangles += [(corners[0], corners[k], corners[k + 1]) for k in range(1, len(corners) - 1)]
    return np.array(vertices, dtype=float).reshape(-1, 3), np.array(triangles, dtype=int).reshape(-1, 3)


def points_reach(point: Sequence[float], points: np.ndarray) -> float:
    """The farthest of some points from a point (m); 0 for none.

    Parameters
    ----------
    point : sequence of float
        The point (m), shape (3,).
    points : numpy.ndarray
        The points (m), shape (k, 3).

    Returns
    -------
    float
        The largest distance (m).

    Examples
    --------
    >>> points_reach([0, 0, 0], np.array([[0.0, 0.093, 0.0], [0.0, 0.0, 0.0]]))
    0.093
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    return float(np.linalg.norm(points - np.asarray(point, dtype=float), axis=1).max()) if len(points) else 0.0


__all__ = ["MESH_TOLERANCE", "Drawing", "ImplausibleInertiaWarning", "InertialCheck", "inertial_check", "largest_moment",
           "obj_triangles", "points_reach", "shape_reach", "stl_vertices"]
