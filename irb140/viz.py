"""The robot in 3-D with meshcat: posed, animated along a trajectory, live and as an offline page.

Two visual models, both hung on the DH frames: for any :class:`irb140.robot.Robot`, sticks
(:func:`visual_parts`: a base, a body for each link between consecutive frame origins, a cylinder
along each joint axis, a tool marker); for the datasheet geometry, an IRB 140 silhouette
(:func:`silhouette_parts`: pedestal, shoulder housing, upper arm, forearm with its motor housing,
wrist, flange, and a payload when one is given). Optional frame triads (x red, y green, z blue;
each named "frame i" in the viewer's scene tree). Everything a link carries hangs under the scene
node of its frame, so posing the robot is setting one transform per frame: T_0i from
:func:`irb140.kinematics.forward_kinematics`.

A scene part is ``(frame, name, kind, size, transform)``, or with a sixth entry, its colour (red,
green, blue, alpha in [0, 1]; a URDF's ``<material>``, :func:`irb140.urdf.urdf_visual_parts`), else
the kind's colour. Meshes are STL, COLLADA (drawn by meshcat's loaders) or OBJ (read here, every
object of the file, :func:`irb140.plausibility.obj_triangles`: meshcat's own loader draws nothing
of a file whose objects differ in their attributes); a visual that cannot be drawn is left out
with an :class:`UndrawnVisualWarning` naming it.

The server (:mod:`irb140.meshcat_server`) is started by :class:`Viewer` and bound to 127.0.0.1
only; it is stopped by :meth:`Viewer.close` (or leaving a ``with`` block, or at interpreter exit).
"""

from __future__ import annotations

import atexit
import contextlib
import io
import os
import sys
import warnings
from pathlib import Path

import numpy as np

from .files import atomic_open, checked_target
from .kinematics import check_joint_array, forward_kinematics
from .meshcat_server import LOOPBACK, start_server, stop_server, ViewerError
from .arms import datasheet, DATASHEET_DH, IRB140_SILHOUETTE
from .plausibility import obj_triangles
from .robot import Payload, Robot

ANSWER_TIMEOUT_S = 60  # how long a call waits for the server before it says the server is gone
COLOURS = {"base": 0x555555, "link": 0xE8731A, "joint": 0x2F5C8F, "tool": 0xD62728, "trace": 0x1F77B4,
           "motor": 0x3C3C3C, "flange": 0x9A9A9A, "payload": 0x4E9A2E, "mesh": 0x8E5BB5}
STYLES = ("auto", "silhouette", "sticks")
PAYLOAD_DENSITY = 2700.0  # kg/m^3 (aluminium): the drawn payload is a cube of the load's mass


class UndrawnVisualWarning(UserWarning):
    """A visual the viewer leaves out (a mesh file it cannot read, or one without faces); the
    message names it and why.

    Examples
    --------
    >>> issubclass(UndrawnVisualWarning, UserWarning)
    True
    """


def mesh_geometry(path: str | os.PathLike, name: str = "mesh"):
    """The meshcat geometry of a mesh file, or None (with an :class:`UndrawnVisualWarning`) when it
    cannot be drawn.

    STL and COLLADA files go to meshcat's loaders; an OBJ file is read here into one triangle mesh
    of all its objects (:func:`irb140.plausibility.obj_triangles`).

    Parameters
    ----------
    path : path
        The ``.stl``, ``.dae`` or ``.obj`` file.
    name : str
        The visual's name, for the warning.

    Returns
    -------
    meshcat.geometry.Geometry or None

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.NamedTemporaryFile("w", suffix=".obj", delete=False) as f:
    ...     _ = f.write("o a\\nv 0 0 0\\nv 1 0 0\\nv 0 1 0\\nf 1 2 3\\no b\\nv 0 0 1\\nf 1 2 4\\n")
    >>> mesh_geometry(f.name).faces.shape
    (2, 3)
    """
    import meshcat.geometry as g

    suffix = Path(path).suffix.lower()
    problem = None
    if suffix == ".obj":
        try:
            vertices, faces = obj_triangles(path)
        except (OSError, ValueError) as error:
            problem = str(error)
        else:
            if len(faces):
                return g.TriangularMeshGeometry(vertices, faces)
            problem = "it has no faces"
    elif suffix in (".stl", ".dae"):
        try:
            return (g.StlMeshGeometry if suffix == ".stl" else g.DaeMeshGeometry).from_file(str(path))
        except OSError as error:
            problem = str(error)
    else:
        problem = f"the viewer draws .stl, .dae and .obj meshes, not {suffix or 'a suffixless file'}"
    warnings.warn(f"visual {name!r}: mesh {path} is not drawn: {problem}", UndrawnVisualWarning, stacklevel=3)
    return None


def part_material(kind: str, colour=None, opacity: float = 1.0):
    """The meshcat material of a scene part: its own colour (red, green, blue, alpha in [0, 1]) or
    its kind's (``COLOURS``).

    Parameters
    ----------
    kind : str
        The part's kind (a key of ``COLOURS``).
    colour : 4 floats, optional
        Its colour, e.g. a URDF ``<material>``'s ``rgba``.
    opacity : float
        The whole scene's opacity (a ghost is drawn at 0.3).

    Returns
    -------
    meshcat.geometry.MeshLambertMaterial

    Examples
    --------
    >>> hex(part_material("mesh", (1.0, 0.5, 0.0, 1.0)).color), hex(part_material("mesh").color)
    ('0xff8000', '0x8e5bb5')
    """
    import meshcat.geometry as g

    if colour is None:
        return g.MeshLambertMaterial(color=COLOURS[kind], opacity=opacity, transparent=opacity < 1.0)
    red, green, blue, alpha = (float(x) for x in colour)
    rgb = (round(255 * red) << 16) | (round(255 * green) << 8) | round(255 * blue)
    return g.MeshLambertMaterial(color=rgb, opacity=opacity * alpha, transparent=opacity * alpha < 1.0)


def _transform(rotation=None, translation=(0.0, 0.0, 0.0)) -> np.ndarray:
    """A 4x4 float64 transform (built here: meshcat.transformations is not numpy-2 safe with lists)."""
    matrix = np.eye(4)
    if rotation is not None:
        matrix[:3, :3] = rotation
    matrix[:3, 3] = translation
    return matrix


def _y_to(direction: np.ndarray) -> np.ndarray:
    """A rotation taking the y axis (meshcat's cylinder axis) onto ``direction``."""
    y = np.array([0.0, 1.0, 0.0])
    d = direction / np.linalg.norm(direction)
    v, c = np.cross(y, d), float(np.dot(y, d))
    if np.linalg.norm(v) < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + k + k @ k / (1 + c)


def visual_parts(robot: Robot, link_radius: float = 0.035, joint_radius: float = 0.05, triads: bool = True):
    """The scene parts of a stick-figure robot, as plain values.

    Parameters
    ----------
    robot : Robot
        The arm.
    link_radius : float
        The links' cylinders (m).
    joint_radius : float
        The joints' spheres (m).
    triads : bool
        Add each frame's axes.

    Returns
    -------
    list of (node, name, kind, size, transform)
        ``node`` is the frame the part hangs on (0 = base); ``kind`` is "base", "link", "joint",
        "tool" or "triad"; ``size`` is (height, radius) for cylinders, the radius for spheres, the
        scale for triads; ``transform`` the 4x4 pose in that frame.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> sorted({part[2] for part in visual_parts(planar_2link())})
    ['base', 'joint', 'link', 'tool', 'triad']
    """
    frames = forward_kinematics(robot, np.zeros(robot.dof))
    parts = [(0, "base", "base", (0.04, 0.12), _transform(_y_to(np.array([0.0, 0, 1])), (0, 0, -0.02)))]
    for i in range(1, robot.dof + 1):
        inverse = np.linalg.inv(frames[i])
        start = (inverse @ np.append(frames[i - 1][:3, 3], 1.0))[:3]  # previous origin, in frame i
        length = float(np.linalg.norm(start))
        if length > 1e-9:
            parts.append((i, f"link {i}", "link", (length, link_radius), _transform(_y_to(-start), start / 2)))
        parts.append((robot.axis_frame(i), f"joint {i}", "joint", (2.2 * joint_radius, joint_radius), _transform(_y_to(np.array([0.0, 0, 1])))))
    parts.append((robot.dof, "tool", "tool", 0.025, _transform()))
    if triads:
        parts += [(i, f"frame {i}", "triad", 0.08, _transform()) for i in range(robot.dof + 1)]
    return parts


def has_datasheet_geometry(robot: Robot) -> bool:
    """Whether a robot has the datasheet's DH rows (classic), whatever its mass properties.

    True for :func:`irb140.arms.datasheet`, :func:`irb140.arms.gazebo_irb140`, either with a
    payload: those the IRB 140 silhouette fits.

    Parameters
    ----------
    robot : Robot
        The arm.

    Returns
    -------
    bool

    Examples
    --------
    >>> from irb140.arms import gazebo_irb140, paper
    >>> has_datasheet_geometry(gazebo_irb140()), has_datasheet_geometry(paper())
    (True, False)
    """
    if robot.convention != "classic" or robot.dof != len(DATASHEET_DH):
        return False
    return all((mine.a, mine.d, mine.alpha, mine.theta_offset) == (theirs.a, theirs.d, theirs.alpha, theirs.theta_offset)
               for mine, theirs in zip(robot.links, datasheet().links))


AXES = {"x": np.array([1.0, 0, 0]), "y": np.array([0.0, 1, 0]), "z": np.array([0.0, 0, 1])}


def silhouette_parts(robot: Robot, load: Payload | None = None, joint_radius: float = 0.012, triads: bool = False):
    """The IRB 140 silhouette as scene parts, in the form of :func:`visual_parts`.

    The boxes and cylinders of ``IRB140_SILHOUETTE`` hung on the frames of the links that carry
    them, thin joint axes (blue), the tool marker, and ``load`` as a cube of aluminium of its mass
    at its centre of mass in the flange frame. Each part is placed in the home pose and carried by
    its link: its transform in frame i is T_0i(0)^-1 P. Only for the datasheet geometry
    (:func:`has_datasheet_geometry`); other robots get :func:`visual_parts`.

    Parameters
    ----------
    robot : Robot
        An arm with the datasheet geometry.
    load : Payload, optional
        A payload to show.
    joint_radius : float
        The joint axes' radius (m).
    triads : bool
        Add each frame's axes.

    Returns
    -------
    list of (node, name, kind, size, transform)

    Examples
    --------
    >>> from irb140.arms import datasheet
    >>> silhouette_parts(datasheet())[0][:3]
    (0, 'foot', 'base')
    """
    if not has_datasheet_geometry(robot):
        raise ValueError(f"robot {robot.name!r}: the IRB 140 silhouette is built for the datasheet geometry "
                         "(irb140.arms.datasheet's DH rows); draw this robot with style='sticks'")
    home = forward_kinematics(robot, np.zeros(robot.dof))
    parts = []
    for node, name, kind, size, centre, axis in IRB140_SILHOUETTE:
        rotation = None if axis is None else _y_to(AXES[axis])
        world = _transform(rotation, centre)
        parts.append((node, name, kind, size, np.linalg.inv(home[node]) @ world))
    for i in range(1, robot.dof + 1):
        parts.append((robot.axis_frame(i), f"joint {i}", "joint", (0.30 if i <= 3 else 0.16, joint_radius),
                      _transform(_y_to(np.array([0.0, 0, 1])))))
    parts.append((robot.dof, "tool", "tool", 0.012, _transform()))
    if load is not None:
        side = (float(load.mass) / PAYLOAD_DENSITY) ** (1 / 3)
        parts.append((robot.dof, "payload", "payload", (side, side, side),
                      _transform(None, [float(x) for x in load.com])))
    if triads:
        parts += [(i, f"frame {i}", "triad", 0.08, _transform()) for i in range(robot.dof + 1)]
    return parts


class Viewer:
    """A meshcat viewer of one robot, with its own server on 127.0.0.1 (``host`` to change it).

    ``style``: ``"silhouette"`` (the IRB 140's housings, :func:`silhouette_parts`; datasheet
    geometry only), ``"sticks"`` (:func:`visual_parts`, any robot) or ``"auto"`` (the silhouette
    where it fits). ``load``: a :class:`irb140.robot.Payload` to draw at the flange (silhouette).

    Parameters
    ----------
    robot : Robot
    host : str
        The address the server listens on (loopback unless asked).
    triads : bool
        Draw each frame's axes.
    prefix : str
        The robot's node in the meshcat scene.
    style : {"auto", "silhouette", "sticks"}
        As above.
    load : Payload, optional
        Drawn at the flange (silhouette).
    parts : list, optional
        Scene parts to draw instead of a style's, in the form of :func:`visual_parts` (a URDF's
        meshes and shapes: :func:`irb140.urdf.urdf_visual_parts`).

    Examples
    --------
    Not run here (it starts a server)::

        with Viewer(datasheet()) as viewer:
            viewer.show(np.zeros(6))
            viewer.to_html("robot.html")
    """

    def __init__(self, robot: Robot, host: str = LOOPBACK, triads: bool = True, prefix: str = "robot",
                 style: str = "auto", load: Payload | None = None, parts: list | None = None):
        import meshcat

        if not isinstance(robot, Robot):
            raise TypeError(f"robot: expected a Robot (irb140.datasheet(), irb140.robot_from_urdf(...)), got "
                            f"{type(robot).__name__} {robot!r}")
        if style not in STYLES:
            raise ValueError(f"style: {style!r} is not one of {STYLES}")
        if load is not None and not isinstance(load, Payload):
            raise ValueError(f"load: expected a payload, e.g. load=irb140.robot.payload(6, com=[0, 0, 0.05]), "
                             f"got {load!r}")
        if parts is not None:
            parts, style = _checked_parts(parts, robot), "parts"
        elif style == "auto":
            style = "silhouette" if has_datasheet_geometry(robot) else "sticks"
        if style == "parts":
            pass
        elif style == "silhouette":
            parts = silhouette_parts(robot, load, triads=triads)  # refuses another geometry before a server starts
        elif load is not None:
            raise ValueError("load: the payload is drawn on the silhouette only; use style='silhouette' "
                             "(datasheet geometry) or leave load out")
        else:
            parts = visual_parts(robot, triads=triads)
        self.robot, self.prefix, self.style = robot, prefix, style
        self._parts = [part for part in parts if part[2] != "triad"]  # what a ghost copy draws
        self.process, self.zmq_url, self.web_url = start_server(host)
        atexit.register(self.close)
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL on connecting
            self.visualizer = meshcat.Visualizer(zmq_url=self.zmq_url)
        # a receive with no server behind it would wait forever: bound it
        import zmq
        for option in (zmq.RCVTIMEO, zmq.SNDTIMEO):
            self.visualizer.window.zmq_socket.setsockopt(option, ANSWER_TIMEOUT_S * 1000)
        with self._talking():
            self._build(parts)
        self.show(np.zeros(robot.dof))
        if "ipykernel" not in sys.modules:  # a script: say where to look (a notebook shows jupyter_cell instead)
            print(f"meshcat viewer at {self.web_url} (open it in a browser; it stops with viewer.close() or "
                  "with this process)", flush=True)

    @contextlib.contextmanager
    def _talking(self):
        """Around every exchange with the server: a clear error when it is closed, gone or silent."""
        import zmq

        if getattr(self, "process", None) is None:
            raise ViewerError("this viewer is closed; open a new Viewer(robot) to show the robot again")
        if self.process.poll() is not None:
            raise ViewerError(f"the meshcat server has stopped (exit code {self.process.returncode}); "
                              "open a new Viewer(robot)")
        try:
            yield self.visualizer
        except zmq.error.ZMQError as error:
            raise ViewerError(f"the meshcat server did not answer within {ANSWER_TIMEOUT_S} s ({error}); "
                              "close this viewer and open a new one") from None

    def _node(self, index: int, prefix: str | None = None) -> str:
        return f"{prefix or self.prefix}/frame {index}"

    def _build(self, parts, prefix: str | None = None, opacity: float = 1.0):
        import meshcat.geometry as g

        prefix = prefix or self.prefix
        self.visualizer[prefix].delete()
        # a light background (the robot's blue joints vanish into meshcat's default blue sky) and
        # a camera near enough that the arm fills the view
        self.visualizer["/Background"].set_property("top_color", [1.0, 1.0, 1.0])
        self.visualizer["/Background"].set_property("bottom_color", [0.85, 0.87, 0.9])
        self.visualizer["/Cameras/default/rotated/<object>"].set_property("position", [1.1, 0.8, 0.9])
        for node, name, kind, size, local, *colour in parts:
            target = self.visualizer[f"{self._node(node, prefix)}/{name}"]
            if kind == "triad":
                target.set_object(g.triad(size))
                target.set_transform(local)
                continue
            material = part_material(kind, colour[0] if colour else None, opacity)
            if kind == "mesh":  # a mesh file (irb140.urdf.urdf_visual_parts): (path, scale)
                path, scale = size
                geometry = mesh_geometry(path, name)
                if geometry is not None:
                    target.set_object(geometry, material)
                    target.set_transform(local @ np.diag([*scale, 1.0]))
                continue
            if np.ndim(size) == 0:  # a sphere of this radius
                target.set_object(g.Sphere(size), material)
            elif len(size) == 3:  # a box of these sides
                target.set_object(g.Box(list(size)), material)
            else:  # a cylinder (length, radius) along its local y
                target.set_object(g.Cylinder(*size), material)
            target.set_transform(local)

    def frames(self, q) -> np.ndarray:
        """The transforms the viewer uses for the frames at pose q (those of the kinematics)."""
        return forward_kinematics(self.robot, check_joint_array(q, self.robot.dof, "q"))

    def show(self, q):
        """Pose the robot at joint angles ``q`` (rad), shape (n,)."""
        q = check_joint_array(q, self.robot.dof, "q")
        if q.ndim != 1:
            raise ValueError(f"q: expected one pose of {self.robot.dof} joint angles, got shape {np.shape(q)}; "
                             "use animate() for a trajectory")
        frames = self.frames(q)
        with self._talking() as visualizer:
            for index, frame in enumerate(frames):
                visualizer[self._node(index)].set_transform(np.ascontiguousarray(frame, dtype=np.float64))

    def animate(self, trajectory, trace: bool = True, max_rate: float = 50.0, play: bool = True, ghost=None):
        """A meshcat animation of ``trajectory`` at its real time rate (samples thinned to at
        most ``max_rate`` per second), with the tool path drawn as a line if ``trace``.

        ``ghost``: a second motion of the same arm at the same times (a desired path beside the
        actual one, say), drawn as a translucent copy of the robot (node ``"<prefix> ghost"``)."""
        if isinstance(max_rate, bool) or not isinstance(max_rate, (int, float)) or not 0 < max_rate < float("inf"):
            raise ValueError(f"max_rate: {max_rate!r} frames per second; give a positive number (default 50)")
        t = np.asarray(getattr(trajectory, "t", None), dtype=float)
        if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise ValueError("trajectory: needs at least one sample and times t that are finite and increasing "
                             "(e.g. irb140.trajectory.demo_trajectory())")
        check_joint_array(trajectory.q, self.robot.dof, "trajectory.q")
        step = max(1, int(round((1.0 / max_rate) / (t[1] - t[0])))) if t.size > 1 else 1
        picked = np.arange(0, t.size, step)
        rate = 1.0 / (t[picked[1]] - t[picked[0]]) if picked.size > 1 else 1.0
        frames = self.frames(trajectory.q[:, picked])
        ghost_frames = None
        if ghost is not None:
            ghost_q = check_joint_array(getattr(ghost, "q", None), self.robot.dof, "ghost.q")
            if ghost_q.shape != np.shape(trajectory.q):
                raise ValueError(f"ghost.q: shape {ghost_q.shape}, but the trajectory's is {np.shape(trajectory.q)}; "
                                 "give the ghost's pose at each of the trajectory's times")
            ghost_frames = self.frames(ghost_q[:, picked])
        with self._talking():
            if ghost_frames is not None:
                self._build(self._parts, prefix=f"{self.prefix} ghost", opacity=0.3)
            return self._send_animation(trajectory, frames, picked, rate, trace, play, ghost_frames)

    def _send_animation(self, trajectory, frames, picked, rate, trace, play, ghost_frames=None):
        import meshcat.animation
        import meshcat.geometry as g

        animation = meshcat.animation.Animation(default_framerate=rate)
        copies = [(self.prefix, frames)] + ([(f"{self.prefix} ghost", ghost_frames)] if ghost_frames is not None else [])
        for k in range(picked.size):
            with animation.at_frame(self.visualizer, k) as frame:
                for prefix, poses in copies:
                    for index in range(self.robot.dof + 1):
                        frame[self._node(index, prefix)].set_transform(np.ascontiguousarray(poses[index, :, :, k]))
        if trace:
            tool = np.ascontiguousarray(forward_kinematics(self.robot, trajectory.q)[-1, :3, 3, :], dtype=np.float32)
            self.visualizer["trace"].set_object(g.Line(g.PointsGeometry(tool), g.LineBasicMaterial(color=COLOURS["trace"])))
        self.visualizer.set_animation(animation, play=play, repetitions=1)
        return animation

    def to_html(self, path: str | os.PathLike) -> Path:
        """Write the scene (and the animation, if any) as one self-contained page that opens
        offline in any browser, with no server running. Written atomically."""
        path = checked_target(path)
        with self._talking() as visualizer:
            html = visualizer.static_html()
        with atomic_open(path) as stream:
            stream.write(html)
        return Path(path)

    def jupyter_cell(self, height: int = 400, mode: str = "auto"):
        """The viewer, for display in a notebook cell.

        ``"live"``: an iframe on this viewer's server (it follows :meth:`show` and :meth:`animate`),
        which the browser must be able to reach at 127.0.0.1. ``"inline"``: the scene as it is now,
        self-contained in an ``iframe srcdoc`` (no server needed by the browser: hosted Jupyter such
        as JupyterHub, Binder or Colab). ``"auto"``: :func:`viewer_mode`.
        """
        mode = viewer_mode() if mode == "auto" else mode
        if mode not in ("live", "inline"):
            raise ValueError(f"mode: {mode!r} is not one of 'auto', 'live', 'inline'")
        with self._talking() as visualizer:
            if mode == "live":
                return visualizer.jupyter_cell(height=height)
            return inline_cell(visualizer.static_html(), height)

    def close(self):
        """Stop the server (safe to call twice)."""
        if getattr(self, "process", None) is not None:
            stop_server(self.process)
            self.process = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


HOSTED_JUPYTER = {  # environment variables that say the browser is not on this machine
    "JUPYTERHUB_SERVICE_PREFIX": "JupyterHub", "BINDER_SERVICE_HOST": "Binder", "BINDER_REQUEST": "Binder",
    "COLAB_RELEASE_TAG": "Colab", "COLAB_GPU": "Colab",
}


def _checked_parts(parts, robot: Robot) -> list:
    """Scene parts given by the caller, checked before a server starts: frames of this robot, kinds
    the viewer draws, 4x4 transforms, mesh files that exist."""
    checked = []
    for index, part in enumerate(parts):
        if len(part) not in (5, 6):
            raise ValueError(f"parts[{index}]: expected (node, name, kind, size, transform) or with a colour, got {part!r}")
        node, name, kind, size, local, *colour = part
        if not (isinstance(node, int) and 0 <= node <= robot.dof):
            raise ValueError(f"parts[{index}] ({name}): node {node!r} is not a frame 0..{robot.dof} of {robot.name!r}")
        if kind not in COLOURS and kind != "triad":
            raise ValueError(f"parts[{index}] ({name}): kind {kind!r} is not one of {sorted(COLOURS)}")
        if kind == "mesh" and not Path(size[0]).is_file():
            raise ValueError(f"parts[{index}] ({name}): mesh file {size[0]} does not exist")
        local = np.asarray(local, dtype=float)
        if local.shape != (4, 4) or not np.all(np.isfinite(local)):
            raise ValueError(f"parts[{index}] ({name}): the transform must be a finite 4x4 matrix")
        if colour and colour[0] is not None:
            rgba = np.asarray(colour[0], dtype=float)
            if rgba.shape != (4,) or not np.all((rgba >= 0) & (rgba <= 1)):
                raise ValueError(f"parts[{index}] ({name}): its colour must be 4 numbers in [0, 1] (red, green, blue, "
                                 f"alpha), got {colour[0]!r}")
            colour = [tuple(float(x) for x in rgba)]
        checked.append((node, str(name), kind, size, local, colour[0] if colour else None))
    return checked


def viewer_mode(environ=None) -> str:
    """How a viewer shows itself: ``"inline"`` when asked (``IRB140_VIEWER=inline``) or when the
    notebook runs on hosted Jupyter, whose browser cannot reach this machine's 127.0.0.1; else ``"live"``.

    Parameters
    ----------
    environ : mapping, optional
        The environment to read (default ``os.environ``).

    Returns
    -------
    {"inline", "live"}

    Examples
    --------
    >>> viewer_mode({}), viewer_mode({"JUPYTERHUB_SERVICE_PREFIX": "/user/ann/"})
    ('live', 'inline')
    """
    environ = os.environ if environ is None else environ
    asked = environ.get("IRB140_VIEWER", "").strip().lower()
    if asked in ("live", "inline"):
        return asked
    return "inline" if any(name in environ for name in HOSTED_JUPYTER) else "live"


def inline_cell(page: str, height: int = 400):
    """A self-contained page shown in a notebook cell as an ``iframe srcdoc`` (no server needed).

    Parameters
    ----------
    page : str
        The whole HTML page (:meth:`Viewer.static_page`).
    height : int
        The frame's height (px).

    Returns
    -------
    IPython.display.HTML

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")  # IPython suggests IFrame, which needs a server
    ...     cell = inline_cell("<p>arm</p>", height=300)
    >>> "srcdoc=" in cell.data and "height: 300px" in cell.data
    True
    """
    from IPython.display import HTML
    import html

    return HTML(f'<iframe srcdoc="{html.escape(page, quote=True)}" style="width: 100%; height: {int(height)}px; '
                'border: none"></iframe>')


def pose_sliders(viewer: Viewer, numeric=None, limits=None):
    """ipywidgets sliders, one per joint (degrees), that pose a viewer's robot and print the gravity
    torques G(q) of that pose.

    Parameters
    ----------
    viewer : Viewer
        The live viewer whose robot they move.
    numeric : NumericDynamics, optional
        The model's numeric functions, for G(q).
    limits : sequence of (low, high), optional
        Per joint in rad (default +-180 degrees).

    Returns
    -------
    ipywidgets.VBox
        The sliders and the torque read-out.

    Examples
    --------
    Not run here (it starts a meshcat server)::

        with Viewer(datasheet()) as viewer:
            display(pose_sliders(viewer, model.numeric()))
    """
    import ipywidgets as widgets
    from IPython.display import display

    n = viewer.robot.dof
    limits = limits or [(-np.pi, np.pi)] * n
    sliders = [widgets.FloatSlider(value=0.0, min=float(np.rad2deg(lo)), max=float(np.rad2deg(hi)), step=1.0,
                                   description=f"q{i + 1} (deg)") for i, (lo, hi) in enumerate(limits)]
    output = widgets.Output()

    def update(_=None):
        q = np.deg2rad([s.value for s in sliders])
        viewer.show(q)
        if numeric is not None:
            output.clear_output(wait=True)
            with output:
                print("holding torques G(q) (N m):", np.round(numeric.G(q), 2) + 0.0)

    for slider in sliders:
        slider.observe(update, names="value")
    update()
    box = widgets.VBox(sliders + [output])
    display(box)
    return box

__all__ = [
    "ANSWER_TIMEOUT_S", "AXES", "COLOURS", "has_datasheet_geometry", "HOSTED_JUPYTER", "inline_cell",
    "mesh_geometry", "part_material", "PAYLOAD_DENSITY", "pose_sliders", "silhouette_parts", "STYLES", "UndrawnVisualWarning",
    "Viewer", "viewer_mode", "visual_parts",
]
