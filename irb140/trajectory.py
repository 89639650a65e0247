"""Joint-space paths through waypoints, sampled at a rate: q(t), qd(t), qdd(t).

Two time scalings of each segment between consecutive waypoints (every joint moves together,
starting and ending each segment at rest):

``"quintic"``
    s(u) = 10u^3 - 15u^4 + 6u^5 with u = t/T: zero velocity *and* acceleration at both ends, so
    the acceleration is continuous (no jerk spikes at the waypoints).
``"trapezoidal"``
    constant acceleration for a fraction ``blend`` of the segment, cruise, constant deceleration:
    the industrial "trapezoidal velocity" profile (acceleration jumps at the corners).

A :class:`JointPath` is the analytic path (it evaluates at any time); :class:`Trajectory` holds
its samples. Paths are checked against the joint limits of the real IRB 140 unless asked not to.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .arms import IRB140_LIMITS
from .robot import Robot

PROFILES = ("quintic", "trapezoidal")


@dataclass(frozen=True)
class Trajectory:
    """Samples of a path (:meth:`JointPath.sample`).

    Parameters
    ----------
    t : numpy.ndarray
        Times (s), (N,).
    q, qd, qdd : numpy.ndarray
        Positions (rad), velocities (rad/s), accelerations (rad/s^2), each (n, N).

    Examples
    --------
    >>> demo_path().sample(10.0).q.shape
    (6, 63)
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray

    @property
    def dt(self) -> float:
        """The sample interval (s)."""
        return float(self.t[1] - self.t[0]) if len(self.t) > 1 else 0.0

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])


def _scaling(u, profile: str, blend: float):
    """s, ds/du, d2s/du2 of the normalised profile on u in [0, 1] (a float, or an array).

    The same multiplications in the same order for both, so that one time and a batch of times
    give identical numbers; a float takes no array machinery (a controller asks for one time per step)."""
    if profile == "quintic":
        u2 = u * u
        return u2 * u * (10 - 15 * u + 6 * u2), 30 * u2 * (1 - 2 * u + u2), 60 * u * (1 - 3 * u + 2 * u2)
    # trapezoid with acceleration phases of length b at each end: peak speed 1 / (1 - b)
    b = blend
    v = 1.0 / (1.0 - b)
    a = v / b
    w = 1 - u
    if isinstance(u, float):
        if u < b:
            return 0.5 * a * (u * u), a * u, a
        if u <= 1 - b:
            return 0.5 * a * (b * b) + v * (u - b), v, 0.0
        return 1 - 0.5 * a * (w * w), a * w, -a
    rising, cruising = u < b, u <= 1 - b
    s = np.where(rising, 0.5 * a * (u * u), np.where(cruising, 0.5 * a * (b * b) + v * (u - b), 1 - 0.5 * a * (w * w)))
    ds = np.where(rising, a * u, np.where(cruising, v, a * w))
    dds = np.where(rising, a, np.where(cruising, 0.0, -a))
    return s, ds, dds


@dataclass(frozen=True)
class JointPath:
    """A path through waypoints, one time-scaled straight segment in joint space between each pair.

    Build one with :func:`joint_path`, which checks it.

    Parameters
    ----------
    waypoints : numpy.ndarray
        (k, n) joint positions (rad).
    durations : numpy.ndarray
        (k-1,) segment durations (s).
    profile : {"quintic", "trapezoidal"}
        Rest-to-rest quintic, or a trapezoidal velocity profile.
    blend : float
        The trapezoid's acceleration fraction of a segment.

    Examples
    --------
    >>> path = joint_path([[0.0, 0.0], [1.0, 0.5]], [2.0], check=False)
    >>> q, qd, qdd = path.evaluate(1.0)  # half-way, at top speed
    >>> q.tolist(), qd.round(4).tolist()
    ([0.5, 0.25], [0.9375, 0.4688])
    """

    waypoints: np.ndarray
    durations: np.ndarray
    profile: str = "quintic"
    blend: float = 0.25

    @property
    def duration(self) -> float:
        return float(np.sum(self.durations))

    def evaluate(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, qd, qdd at times ``t`` (scalar or array), each of shape (n,) or (n, len(t))."""
        if np.ndim(t) == 0:
            return self._at(float(t))
        times = np.atleast_1d(np.asarray(t, dtype=float))
        starts = np.concatenate([[0.0], np.cumsum(self.durations)])
        segment = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(self.durations) - 1)
        T = self.durations[segment]
        u = np.clip((times - starts[segment]) / T, 0.0, 1.0)
        s, ds, dds = _scaling(u, self.profile, self.blend)
        start, step = self.waypoints[segment].T, (self.waypoints[segment + 1] - self.waypoints[segment]).T
        return start + step * s, step * ds / T, step * dds / T**2

    def _at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`evaluate` at one time, the same arithmetic without the array machinery (a
        controller asks for one time per step)."""
        segment, start, last = 0, 0.0, len(self.durations) - 1
        while segment < last and t >= start + self.durations[segment]:
            start += self.durations[segment]  # the running sum np.cumsum makes, in the same order
            segment += 1
        T = float(self.durations[segment])
        s, ds, dds = _scaling(min(max((t - start) / T, 0.0), 1.0), self.profile, self.blend)
        begin = self.waypoints[segment]
        step = self.waypoints[segment + 1] - begin
        return begin + step * s, step * ds / T, step * dds / T**2

    def sample(self, rate: float) -> Trajectory:
        """Samples at ``rate`` Hz from 0 to the end (both included)."""
        if not (np.isfinite(rate) and rate > 0):
            raise ValueError(f"rate: {rate} Hz is not a positive number of samples per second")
        count = int(round(self.duration * rate)) + 1
        t = np.linspace(0.0, self.duration, count)
        return Trajectory(t, *self.evaluate(t))


def check_limits(q: np.ndarray, limits=IRB140_LIMITS, times=None):
    """Check that joint positions stay inside their ranges.

    Parameters
    ----------
    q : numpy.ndarray
        Positions (rad), (n,) or (n, N).
    limits : sequence of (low, high)
        One range per joint (rad); the IRB 140's by default.
    times : numpy.ndarray, optional
        The samples' times (s), named in the error (else the sample is named as a waypoint).

    Returns
    -------
    None

    Raises
    ------
    ValueError
        Naming the joint, the value and the time where ``q`` leaves ``limits``, or a count of
        ranges that does not match the joints.

    Examples
    --------
    >>> check_limits(np.array([[0.0, 4.0]]), [(-1, 1)])
    Traceback (most recent call last):
    ...
    ValueError: joint 1: 229.2 deg at waypoint 2 is outside its range [-57, 57] deg; change the path, or pass check=False to allow it
    """
    q = np.atleast_2d(np.asarray(q, dtype=float).T).T
    if len(limits) != q.shape[0]:
        raise ValueError(f"limits: {len(limits)} joint ranges for {q.shape[0]} joints")
    for joint, (low, high) in enumerate(limits):
        outside = np.flatnonzero((q[joint] < low - 1e-12) | (q[joint] > high + 1e-12))
        if outside.size:
            k = outside[0]
            when = f" at t = {times[k]:.3f} s" if times is not None else f" at waypoint {k + 1}"
            raise ValueError(
                f"joint {joint + 1}: {np.rad2deg(q[joint, k]):.1f} deg{when} is outside its range "
                f"[{np.rad2deg(low):.0f}, {np.rad2deg(high):.0f}] deg; change the path, or pass "
                "check=False to allow it"
            )


def joint_path(waypoints, durations, profile: str = "quintic", blend: float = 0.25,
               limits=None, check: bool = True, robot: Robot | None = None) -> JointPath:
    """A validated :class:`JointPath` through ``waypoints``, each segment starting and ending at rest.

    Parameters
    ----------
    waypoints : array_like, shape (K, n)
        Joint angles (rad), one row per waypoint.
    durations : array_like, shape (K-1,)
        Seconds per segment.
    profile : {"quintic", "trapezoidal"}
        The time scaling (module text).
    blend : float
        The trapezoidal profile's acceleration fraction of each segment.
    limits : sequence of (low, high), optional
        Joint ranges (rad) the waypoints must keep to; default ``robot``'s ranges (none checked
        where it states none), else, without a robot, the IRB 140's for six joints and none for
        another number.
    check : bool
        False skips the range check.
    robot : Robot, optional
        The arm the path is for: its ``joint_limits`` are the default ``limits``, and the
        waypoints must have one angle per joint.

    Returns
    -------
    JointPath
        Evaluates at any time; ``sample(rate)`` gives a :class:`Trajectory`.

    Examples
    --------
    >>> path = joint_path([[0] * 6, [0.5] * 6], [1.0])
    >>> path.evaluate(0.5)[0].round(3)
    array([0.25, 0.25, 0.25, 0.25, 0.25, 0.25])
    >>> from irb140.arms import panda
    >>> joint_path([[0, 0, 0, -1.5, 0, 1.5, 0], [0.5, 0, 0, -1, 0, 2, 0]], [1.0], robot=panda()).duration  # its ranges
    1.0
    """
    if profile not in PROFILES:
        raise ValueError(f"profile: {profile!r} is not one of {PROFILES}")
    points = np.asarray(waypoints, dtype=float)
    times = np.asarray(durations, dtype=float).ravel()
    if points.ndim != 2 or points.shape[0] < 2:
        raise ValueError(f"waypoints: expected at least 2 rows (one per waypoint), got shape {points.shape}")
    if not np.all(np.isfinite(points)):
        raise ValueError("waypoints: contains NaN or infinity")
    if times.shape != (points.shape[0] - 1,):
        raise ValueError(f"durations: expected {points.shape[0] - 1} segment durations, got {times.size}")
    if not np.all(np.isfinite(times) & (times > 0)):
        raise ValueError(f"durations: every segment needs a positive, finite duration in s, got {times.tolist()}")
    if not 0 < blend <= 0.5:
        raise ValueError(f"blend: {blend} must be in (0, 0.5] (the accelerating fraction of each segment)")
    if robot is not None:
        if not isinstance(robot, Robot):
            raise TypeError(f"robot: expected a Robot (irb140.datasheet(), irb140.robot_from_urdf(...)), got "
                            f"{type(robot).__name__} {robot!r}")
        if points.shape[1] != robot.dof:
            raise ValueError(f"waypoints: {points.shape[1]} angles per waypoint, but {robot.name!r} has {robot.dof} joints")
    if limits is None:
        limits = robot.joint_limits if robot is not None else IRB140_LIMITS if points.shape[1] == len(IRB140_LIMITS) else None
    if check and limits is not None:
        # each segment moves monotonically between its waypoints, so checking them suffices
        check_limits(points.T, limits)
    return JointPath(points, times, profile, blend)


# The demo: a pick-and-place motion of the datasheet arm (degrees): from home, over to a pick
# point on the right, down, up, across to a place point on the left, down, up, and back home.
DEMO_WAYPOINTS_DEG = [
    [0, 0, 0, 0, 0, 0],
    [-45, 35, -10, 0, 65, -45],
    [-45, 50, -5, 0, 45, -45],
    [-45, 35, -10, 0, 65, -45],
    [50, 30, -15, 20, 60, 50],
    [50, 45, -10, 20, 45, 50],
    [50, 30, -15, 20, 60, 50],
    [0, 0, 0, 0, 0, 0],
]
DEMO_DURATIONS = [1.2, 0.6, 0.6, 1.4, 0.6, 0.6, 1.2]


def demo_path(profile: str = "quintic") -> JointPath:
    """The default pick-and-place path (6.2 s, within the IRB 140's joint ranges).

    Parameters
    ----------
    profile : {"quintic", "trapezoidal"}
        The time scaling of each segment.

    Returns
    -------
    JointPath

    Examples
    --------
    >>> round(demo_path().duration, 3)
    6.2
    """
    return joint_path(np.deg2rad(DEMO_WAYPOINTS_DEG), DEMO_DURATIONS, profile=profile)


def demo_trajectory(rate: float = 100.0, profile: str = "quintic") -> Trajectory:
    """The demo path (the lessons' and the demo's motion) sampled at ``rate`` Hz.

    Parameters
    ----------
    rate : float
        Samples per second.
    profile : {"quintic", "trapezoidal"}
        The time scaling of each segment.

    Returns
    -------
    Trajectory
        Times ``t`` (N,) and ``q``, ``qd``, ``qdd`` (6, N).

    Examples
    --------
    >>> demo_trajectory(rate=10.0).q.shape
    (6, 63)
    """
    return demo_path(profile).sample(rate)

__all__ = [
    "check_limits", "DEMO_DURATIONS", "demo_path", "demo_trajectory", "DEMO_WAYPOINTS_DEG", "joint_path", "JointPath", "PROFILES", "Trajectory",
]
