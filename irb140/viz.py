"""The robot in 3-D with meshcat: posed, animated along a trajectory, live and as an offline page.

Two visual models, both hung on the DH frames: for any :class:`irb140.models.Robot`, sticks
(:func:`visual_parts`: a base, a body for each link between consecutive frame origins, a cylinder
along each joint axis, a tool marker); for the datasheet geometry, an IRB 140 silhouette
(:func:`silhouette_parts`: pedestal, shoulder housing, upper arm, forearm with its motor housing,
wrist, flange, and a payload when one is given). Optional frame triads (x red, y green, z blue;
each named "frame i" in the viewer's scene tree). Everything a link carries hangs under the scene
node of its frame, so posing the robot is setting one transform per frame: T_0i from
:func:`irb140.kinematics.forward_kinematics`.

The server is started by :class:`Viewer` and bound to 127.0.0.1 only. meshcat 0.3.2's own web
server listens on every interface (its tornado app is started with a port and no address), so
the server here is meshcat's bridge with that one call bound to the requested host. The server is
stopped by :meth:`Viewer.close` (or leaving a ``with`` block, or at interpreter exit).
"""

from __future__ import annotations

import atexit
import contextlib
import io
import os
import re
import select
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from .files import atomic_open, checked_target
from .kinematics import check_joint_array, forward_kinematics
from .models import DATASHEET_DH, Payload, Robot, datasheet

LOOPBACK = "127.0.0.1"
ANSWER_TIMEOUT_S = 60  # how long a call waits for the server before it says the server is gone
COLOURS = {"base": 0x555555, "link": 0xE8731A, "joint": 0x2F5C8F, "tool": 0xD62728, "trace": 0x1F77B4,
           "motor": 0x3C3C3C, "flange": 0x9A9A9A, "payload": 0x4E9A2E}
STYLES = ("auto", "silhouette", "sticks")
PAYLOAD_DENSITY = 2700.0  # kg/m^3 (aluminium): the drawn payload is a cube of the load's mass


# --- the server ------------------------------------------------------------------------------------

def serve(host: str = LOOPBACK):
    """Run meshcat's ZMQ/websocket bridge with *both* its listeners on ``host`` (blocks).

    Prints ``zmq_url=...`` and ``web_url=...`` like meshcat's own server, for the parent to read.
    """
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class BoundBridge(ZMQWebSocketBridge):
        def make_app(self):
            app = super().make_app()
            listen = app.listen
            app.listen = lambda port, **options: listen(port, address=self.host, **options)
            return app

    import tornado.ioloop

    bridge = BoundBridge(host=host)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    parent = os.getppid()

    def stop_if_orphaned():  # the process that started us is gone: nobody will stop us
        if os.getppid() != parent:
            bridge.ioloop.stop()

    tornado.ioloop.PeriodicCallback(stop_if_orphaned, 1000).start()
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()


class ViewerError(RuntimeError):
    """The meshcat server could not be started."""


def start_server(host: str = LOOPBACK, timeout: float = 30.0, command=None):
    """Start :func:`serve` in a child process; returns (process, zmq_url, web_url).

    The wait for the server's two URLs is bounded by ``timeout`` seconds even when the server
    prints nothing at all (the reads wait on ``select``, never in a blocking read); a server that
    exits or stays silent is stopped and reported as a :class:`ViewerError`. ``command`` replaces
    the server's command line (the tests use it to stand in a server that hangs)."""
    code = f"from irb140.viz import serve; serve({host!r})"
    # the trailing word only names the process, for whoever lists processes (ps, the tests)
    process = subprocess.Popen(list(command or [sys.executable, "-c", code, "meshcat-server"]),
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    urls, pending, deadline = {}, b"", time.monotonic() + timeout
    while len(urls) < 2:
        left = deadline - time.monotonic()
        ready = select.select([process.stdout], [], [], left)[0] if left > 0 else []
        chunk = os.read(process.stdout.fileno(), 65536) if ready else b""
        if not chunk:  # end of output (the server exited) or the time is up
            silent = not ready
            stop_server(process, keep_stderr=True)
            error = process.stderr.read().decode(errors="replace")
            process.stderr.close()
            reason = (f"printed no address within {timeout:.0f} s" if silent
                      else f"exited with code {process.returncode}")
            raise ViewerError(f"the meshcat server did not start: it {reason} (is meshcat installed? pip install "
                              f"meshcat){': ' + error[-800:] if error else ''}")
        pending += chunk
        *lines, pending = pending.split(b"\n")
        for line in lines:
            match = re.match(r"^(zmq_url|web_url)=(.*)$", line.decode(errors="replace").strip())
            if match:
                urls[match.group(1)] = match.group(2)
    return process, urls["zmq_url"], urls["web_url"]


def stop_server(process: subprocess.Popen, keep_stderr: bool = False):
    """Stop a server process (and wait for it)."""
    if process.poll() is None:
        process.terminate()
        try:
            process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
    for stream in (process.stdout, None if keep_stderr else process.stderr):
        with contextlib.suppress(Exception):
            stream.close()


# --- geometry ----------------------------------------------------------------------------------------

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
    """The scene parts, as plain values: a list of (node, name, kind, size, local transform).

    ``node`` is the frame the part hangs on (0 = base); ``kind`` is "base", "link", "joint",
    "tool" or "triad"; ``size`` is (height, radius) for cylinders, the radius for spheres, the
    scale for triads.
    """
    frames = forward_kinematics(robot, np.zeros(robot.dof))
    parts = [(0, "base", "base", (0.04, 0.12), _transform(_y_to(np.array([0.0, 0, 1])), (0, 0, -0.02)))]
    for i in range(1, robot.dof + 1):
        inverse = np.linalg.inv(frames[i])
        start = (inverse @ np.append(frames[i - 1][:3, 3], 1.0))[:3]  # previous origin, in frame i
        length = float(np.linalg.norm(start))
        if length > 1e-9:
            parts.append((i, f"link {i}", "link", (length, link_radius), _transform(_y_to(-start), start / 2)))
        # joint i turns about z_{i-1} (classic) or z_i (modified); put its cylinder on that frame
        node = i - 1 if robot.convention == "classic" else i
        parts.append((node, f"joint {i}", "joint", (2.2 * joint_radius, joint_radius), _transform(_y_to(np.array([0.0, 0, 1])))))
    parts.append((robot.dof, "tool", "tool", 0.025, _transform()))
    if triads:
        parts += [(i, f"frame {i}", "triad", 0.08, _transform()) for i in range(robot.dof + 1)]
    return parts


def has_datasheet_geometry(robot: Robot) -> bool:
    """Whether ``robot`` has the datasheet's DH rows (classic), whatever its mass properties:
    :func:`irb140.models.datasheet`, :func:`irb140.models.gazebo_irb140`, either with a payload."""
    if robot.convention != "classic" or robot.dof != len(DATASHEET_DH):
        return False
    return all((mine.a, mine.d, mine.alpha, mine.theta_offset) == (theirs.a, theirs.d, theirs.alpha, theirs.theta_offset)
               for mine, theirs in zip(robot.links, datasheet().links))


# The silhouette in the home pose (q = 0: upper arm up, forearm forward along x, base frame, m),
# from the datasheet's dimensions: shoulder at (0.070, 0, 0.352), elbow 0.360 m above it, the
# forearm's roll joint at x = 0.309, the wrist centre at x = 0.450 and the flange at x = 0.515 (all
# at z = 0.712). The upper arm sits beside the shoulder housing, on the -y side, as on the real arm.
# Each entry: (link that carries it, name, kind, size, centre, axis of a cylinder). Size is
# (x, y, z) for a box, (length, radius) for a cylinder.
IRB140_SILHOUETTE = [
    (0, "foot", "base", (0.40, 0.32, 0.05), (-0.03, 0.0, 0.025), None),
    (0, "pedestal", "base", (0.12, 0.13), (0.0, 0.0, 0.11), "z"),
    (1, "column", "link", (0.12, 0.12), (0.0, 0.0, 0.23), "z"),
    (1, "shoulder housing", "link", (0.22, 0.22, 0.14), (0.03, 0.0, 0.33), None),
    (1, "axis-2 motor", "motor", (0.10, 0.06), (0.07, 0.16, 0.352), "y"),
    (2, "shoulder hub", "link", (0.06, 0.075), (0.07, -0.14, 0.352), "y"),
    (2, "upper arm", "link", (0.09, 0.06, 0.36), (0.07, -0.14, 0.532), None),
    (2, "elbow hub", "link", (0.06, 0.065), (0.07, -0.14, 0.712), "y"),
    (3, "elbow housing", "link", (0.14, 0.12, 0.14), (0.07, -0.07, 0.712), None),
    (3, "forearm housing", "link", (0.33, 0.12, 0.12), (0.145, 0.0, 0.712), None),
    (3, "wrist motor housing", "motor", (0.14, 0.055), (-0.09, 0.0, 0.712), "x"),
    (4, "forearm tube", "link", (0.121, 0.05), (0.3695, 0.0, 0.712), "x"),
    (5, "wrist", "link", (0.10, 0.045), (0.45, 0.0, 0.712), "y"),
    (5, "wrist nose", "link", (0.05, 0.035), (0.475, 0.0, 0.712), "x"),
    (6, "flange", "flange", (0.015, 0.032), (0.5075, 0.0, 0.712), "x"),
]
AXES = {"x": np.array([1.0, 0, 0]), "y": np.array([0.0, 1, 0]), "z": np.array([0.0, 0, 1])}


def silhouette_parts(robot: Robot, load: Payload | None = None, joint_radius: float = 0.012, triads: bool = False):
    """The IRB 140 silhouette as scene parts, in the form of :func:`visual_parts`: the boxes and
    cylinders of ``IRB140_SILHOUETTE`` hung on the frames of the links that carry them, thin
    joint axes (blue), the tool marker, and ``load`` (a :class:`irb140.models.Payload`) as a cube
    of aluminium of its mass at its centre of mass in the flange frame.

    Each part is placed in the home pose and carried by its link: its transform in frame i is
    T_0i(0)^-1 P. Only for the datasheet geometry (:func:`has_datasheet_geometry`); other robots
    get :func:`visual_parts`.
    """
    if not has_datasheet_geometry(robot):
        raise ValueError(f"robot {robot.name!r}: the IRB 140 silhouette is built for the datasheet geometry "
                         "(irb140.models.datasheet's DH rows); draw this robot with style='sticks'")
    home = forward_kinematics(robot, np.zeros(robot.dof))
    parts = []
    for node, name, kind, size, centre, axis in IRB140_SILHOUETTE:
        rotation = None if axis is None else _y_to(AXES[axis])
        world = _transform(rotation, centre)
        parts.append((node, name, kind, size, np.linalg.inv(home[node]) @ world))
    for i in range(1, robot.dof + 1):  # joint i turns about z_{i-1}
        parts.append((i - 1, f"joint {i}", "joint", (0.30 if i <= 3 else 0.16, joint_radius),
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
    where it fits). ``load``: a :class:`irb140.models.Payload` to draw at the flange (silhouette).

    Example (not run here: it starts a server):
        with Viewer(datasheet()) as viewer:
            viewer.show(np.zeros(6))
            viewer.to_html("robot.html")
    """

    def __init__(self, robot: Robot, host: str = LOOPBACK, triads: bool = True, prefix: str = "robot",
                 style: str = "auto", load: Payload | None = None):
        import meshcat

        if style not in STYLES:
            raise ValueError(f"style: {style!r} is not one of {STYLES}")
        if load is not None and not isinstance(load, Payload):
            raise ValueError(f"load: expected a payload, e.g. load=irb140.models.payload(6, com=[0, 0, 0.05]), "
                             f"got {load!r}")
        if style == "auto":
            style = "silhouette" if has_datasheet_geometry(robot) else "sticks"
        if style == "silhouette":
            parts = silhouette_parts(robot, load, triads=triads)  # refuses another geometry before a server starts
        elif load is not None:
            raise ValueError("load: the payload is drawn on the silhouette only; use style='silhouette' "
                             "(datasheet geometry) or leave load out")
        else:
            parts = visual_parts(robot, triads=triads)
        self.robot, self.prefix, self.style = robot, prefix, style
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

    def _node(self, index: int) -> str:
        return f"{self.prefix}/frame {index}"

    def _build(self, parts):
        import meshcat.geometry as g

        self.visualizer[self.prefix].delete()
        # a light background (the robot's blue joints vanish into meshcat's default blue sky) and
        # a camera near enough that the arm fills the view
        self.visualizer["/Background"].set_property("top_color", [1.0, 1.0, 1.0])
        self.visualizer["/Background"].set_property("bottom_color", [0.85, 0.87, 0.9])
        self.visualizer["/Cameras/default/rotated/<object>"].set_property("position", [1.1, 0.8, 0.9])
        for node, name, kind, size, local in parts:
            target = self.visualizer[f"{self._node(node)}/{name}"]
            if kind == "triad":
                target.set_object(g.triad(size))
                target.set_transform(local)
                continue
            material = g.MeshLambertMaterial(color=COLOURS[kind])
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

    def animate(self, trajectory, trace: bool = True, max_rate: float = 50.0, play: bool = True):
        """A meshcat animation of ``trajectory`` at its real time rate (samples thinned to at
        most ``max_rate`` per second), with the tool path drawn as a line if ``trace``."""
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
        with self._talking():
            return self._send_animation(trajectory, frames, picked, rate, trace, play)

    def _send_animation(self, trajectory, frames, picked, rate, trace, play):
        import meshcat.animation
        import meshcat.geometry as g

        animation = meshcat.animation.Animation(default_framerate=rate)
        for k in range(picked.size):
            with animation.at_frame(self.visualizer, k) as frame:
                for index in range(self.robot.dof + 1):
                    frame[self._node(index)].set_transform(np.ascontiguousarray(frames[index, :, :, k]))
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


def viewer_mode(environ=None) -> str:
    """``"inline"`` when asked (``IRB140_VIEWER=inline``) or when the notebook runs on hosted
    Jupyter, whose browser cannot reach this machine's 127.0.0.1; else ``"live"``.

    Example:
        >>> viewer_mode({}), viewer_mode({"JUPYTERHUB_SERVICE_PREFIX": "/user/ann/"})
        ('live', 'inline')
    """
    environ = os.environ if environ is None else environ
    asked = environ.get("IRB140_VIEWER", "").strip().lower()
    if asked in ("live", "inline"):
        return asked
    return "inline" if any(name in environ for name in HOSTED_JUPYTER) else "live"


def inline_cell(page: str, height: int = 400):
    """A self-contained page shown in a notebook cell as an ``iframe srcdoc`` (no server needed)."""
    from IPython.display import HTML
    import html

    return HTML(f'<iframe srcdoc="{html.escape(page, quote=True)}" style="width: 100%; height: {int(height)}px; '
                'border: none"></iframe>')


def pose_sliders(viewer: Viewer, numeric=None, limits=None):
    """ipywidgets sliders, one per joint (degrees), that pose ``viewer``'s robot and print the
    gravity torques G(q) of that pose (from ``numeric``, the model's numeric functions).
    ``limits`` are (low, high) per joint in rad (default +-180 degrees)."""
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
    "IRB140_SILHOUETTE", "LOOPBACK", "PAYLOAD_DENSITY", "pose_sliders", "serve", "silhouette_parts", "start_server",
    "stop_server", "STYLES", "Viewer", "viewer_mode", "ViewerError", "visual_parts",
]
