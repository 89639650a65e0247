"""Control beyond the ideal loop (lesson 11): a digital controller's measurement noise, delay and
torque limits, drive limits derived from the model, and Slotine-Li adaptive control on the regressor.

The laws of :mod:`irb140.simulate` (:func:`~irb140.simulate.pd_control`,
:func:`~irb140.simulate.computed_torque`) see the exact state and may command any torque, at once.
A real controller does not: it reads an encoder (noise), differentiates it for the rate, applies
its torque a sample later (computation delay), and its drives saturate. :class:`Digital` wraps any
law ``torque(t, q, qd)`` in exactly that, for :func:`irb140.simulate.fixed_step`.

:func:`digital_gain_limit` is the linear stability bound of that loop for computed torque: how
stiff the gains may be before the sample of delay and the differenced rate make it oscillate.

Slotine-Li adaptive control (Slotine & Li 1987; Spong, Hutchinson & Vidyasagar, *Robot Modeling
and Control*, 2006, sect. 8.5 "Passivity-Based Motion Control"; Siciliano et al., *Robotics:
Modelling, Planning and Control*, 2009, sect. 8.5.4) needs the dynamics linear in the parameters
with a reference velocity v and acceleration a in the places of qd and qdd:
M(q) a + C(q, qd) v + G(q) = Y(q, qd, v, a) pi. Newton-Euler gives M a + G and C(q, x) x; since
the Christoffel symbols are symmetric in their two rate indices, C(q, qd) v is the polarisation
(C(q, qd + v)(qd + v) - C(q, qd - v)(qd - v)) / 4, so three states' link wrenches give Y(q, qd, v, a).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .drives import check_drive_train, DriveTrain, friction_features
from .kinematics import check_gains, check_joint_array, frame_chain, numeric_constants, real_array
from .robot import Robot
from .trajectory import JointPath


def torque_limits(numeric, joint_limits, speed_limits, accel_time: float = 0.1, samples: int = 4000,
                  seed: int = 0) -> np.ndarray:
    """Drive torque limits sized from the model: hold the worst static load and bring the axis from
    rest to its top speed in ``accel_time`` in its heaviest pose, tau_max_i = max_q |G_i(q)| +
    max_q M_ii(q) * speed_i / accel_time, over poses drawn uniformly in the axis ranges.

    A sizing rule, not a datasheet value (ABB does not publish the IRB 140's axis torques; ARTE
    assumes the 0.1 s acceleration time, ``accelmax = velmax / 0.1``).

    Parameters
    ----------
    numeric : NumericDynamics or DrivenDynamics
        The arm (with its drives, their rotor inertia is in M).
    joint_limits : sequence of (lower, upper)
        Axis ranges (rad).
    speed_limits : sequence of float
        Axis speeds (rad/s).
    accel_time : float
        Seconds from rest to top speed.
    samples, seed : int
        How many poses are drawn, and from which seed.

    Returns
    -------
    numpy.ndarray
        (n,) torques (N m).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.derivation import derive
    >>> limits = torque_limits(derive(planar_2link()).numeric(), [(-3.2, 3.2)] * 2, [1.0, 1.0])
    >>> bool(limits[0] > 19.62)  # at least the weight held straight out
    True
    """
    n = numeric.dof
    ranges = np.asarray(joint_limits, dtype=float)
    speeds = np.asarray(speed_limits, dtype=float)
    if ranges.shape != (n, 2) or speeds.shape != (n,) or not (accel_time > 0):
        raise ValueError(f"joint_limits, speed_limits, accel_time: expected ({n}, 2) ranges, {n} speeds and a "
                         f"positive time, got shapes {ranges.shape}, {speeds.shape} and {accel_time}")
    q = np.random.default_rng(seed).uniform(ranges[:, :1], ranges[:, 1:], (n, samples))
    inertia = np.einsum("iik->ik", numeric.M(q)).max(axis=1)
    return np.abs(numeric.G(q)).max(axis=1) + inertia * speeds / accel_time


@dataclass
class Digital:
    """A law as a digital controller runs it: it reads the angles with noise, takes the rate as the
    backward difference of two readings (or, to take that lag out of a comparison, the exact rate),
    applies its torque ``delay`` samples late and the drives clip it to ``limits``. Stateful: call
    it once per step, in order (as :func:`irb140.simulate.fixed_step` does).

    Parameters
    ----------
    law : callable
        ``torque(t, q, qd)``, fed the measured state.
    step : float
        The sample time (s).
    sigma_q : float
        The standard deviation of the angle noise (rad); 0: exact readings.
    delay : int
        Samples between the reading and the torque it gives.
    limits : array_like
        The drives' torque limits (N m), one per joint.
    seed : int
        Of the noise.
    rate : {"difference", "exact"}
        The rate the law is fed: the backward difference (q_k - q_{k-1}) / step of the readings
        (exact at the first sample, when there is only one), with or without noise; or the true
        rate (no noise, no differentiation lag).
    saturated : int
        Samples at which some joint's torque was clipped (counted as it runs).
    calls : int
        Samples so far.

    Examples
    --------
    >>> law = Digital(lambda t, q, qd: np.array([5.0, -5.0]), 1e-3, 0.0, 1, [2.0, 10.0])
    >>> law(0.0, np.zeros(2), np.zeros(2)).tolist(), law.saturated
    ([2.0, -5.0], 1)
    >>> seen = Digital(lambda t, q, qd: qd, 0.5, 0.0, 0, [10.0])
    >>> [float(seen(t, [t ** 2], [2 * t])[0]) for t in (0.0, 0.5, 1.0)]  # differences lag the rate 2t
    [0.0, 0.5, 1.5]
    """

    law: Callable
    step: float
    sigma_q: float
    delay: int
    limits: np.ndarray
    seed: int = 0
    rate: str = "difference"
    saturated: int = 0
    calls: int = 0
    _rng: np.random.Generator = field(init=False, repr=False)
    _last: np.ndarray | None = field(default=None, init=False, repr=False)
    _queue: list = field(default_factory=list, init=False, repr=False)

    def __post_init__(self):
        self.limits = np.asarray(self.limits, dtype=float)
        if not (self.step > 0 and self.sigma_q >= 0 and int(self.delay) == self.delay >= 0):
            raise ValueError(f"step, sigma_q, delay: a positive step, noise >= 0 and a whole delay >= 0, got "
                             f"{self.step}, {self.sigma_q}, {self.delay}")
        if self.rate not in ("difference", "exact"):
            raise ValueError(f"rate: 'difference' (of the readings) or 'exact', got {self.rate!r}")
        self._rng = np.random.default_rng(self.seed)

    def __call__(self, t, q, qd):
        q = np.asarray(q, dtype=float)
        measured = q + self._rng.normal(0.0, self.sigma_q, q.shape) if self.sigma_q else q.copy()
        # the rate from two readings (exact at the first sample, when there is only one)
        rate = np.asarray(qd, dtype=float) if self._last is None or self.rate == "exact" else (
            measured - self._last) / self.step
        self._last = measured
        self._queue = (self._queue + [np.asarray(self.law(t, measured, rate), dtype=float)])[-(self.delay + 1):]
        command = self._queue[0]  # until delay samples exist, the oldest there is
        applied = np.clip(command, -self.limits, self.limits)
        self.saturated += bool(np.any(applied != command))
        self.calls += 1
        return applied


def digital_loop_map(kp: float, kd: float, step: float, delay: int = 1, rate: str = "difference") -> np.ndarray:
    """The sampled error loop of one mode under :class:`Digital`, as a linear map: e'' = u, with
    u_k = -(kp e_{k-delay} + kd r_{k-delay}) held over each step (the exact zero-order hold of a
    double integrator, which RK4 integrates exactly), r_j the backward difference (e_j - e_{j-1}) / h
    of the readings or the exact rate.

    For computed torque with a model M_hat on a robot M, each eigenvalue lam of M^-1 M_hat is one
    such mode with kp = lam omega^2, kd = 2 lam omega (the gains the error sees, section 3 of lesson
    11); noise, limits and the feedforward's errors drive the loop but do not change its stability.

    Parameters
    ----------
    kp, kd : float
        The mode's stiffness (1/s^2) and damping (1/s).
    step : float
        The sample time h (s).
    delay : int
        Samples between the reading and the torque it gives.
    rate : {"difference", "exact"}
        The rate the law is fed, as in :class:`Digital`.

    Returns
    -------
    numpy.ndarray
        (2 (delay + 2), 2 (delay + 2)): the state (e_k, de_k, e_{k-1}, de_{k-1}, ...) at the next
        sample from this one; the loop is stable where every eigenvalue is inside the unit circle.

    Examples
    --------
    >>> digital_loop_map(100.0, 20.0, 0.01, delay=0, rate="exact")[:2, :2].round(4).tolist()  # h w = 0.1
    [[0.995, 0.009], [-1.0, 0.8]]
    """
    if not (step > 0 and int(delay) == delay >= 0) or rate not in ("difference", "exact"):
        raise ValueError(f"step, delay, rate: a positive step, a whole delay >= 0 and 'difference' or 'exact', got "
                         f"{step}, {delay}, {rate!r}")
    size = 2 * (int(delay) + 2)
    u = np.zeros(size)  # the held acceleration as a row over the state
    reading = 2 * int(delay)  # where e_{k-delay} sits
    u[reading] -= kp
    if rate == "exact":
        u[reading + 1] -= kd
    else:
        u[reading] -= kd / step
        u[reading + 2] += kd / step
    A = np.zeros((size, size))
    A[0, :2] = 1.0, step
    A[1, 1] = 1.0
    A[0] += step ** 2 / 2 * u
    A[1] += step * u
    A[2:, :-2] = np.eye(size - 2)  # the older samples move down by one
    return A


def digital_gain_limit(factors, step: float, delay: int = 1, rate: str = "difference") -> float:
    """The stiffest computed torque a digital loop keeps stable: the largest omega (rad/s) such that
    with kp = omega^2, kd = 2 omega (critical damping) every mode of :func:`digital_loop_map`, its
    gains multiplied by a factor lam (the eigenvalues of M^-1 M_hat), has its eigenvalues inside the
    unit circle. Linear: the limits, friction and noise are left out.

    With the exact rate and no delay it is h omega lam < 1 (Jury's test on the held loop, as
    :func:`irb140.simulate.held_loop_map` has it for RK4); a sample of delay and the differenced
    rate lower it several times.

    Parameters
    ----------
    factors : array_like
        The gain factors lam > 0 (for an exact model, 1).
    step : float
        The sample time (s).
    delay : int
        Samples of delay, as in :class:`Digital`.
    rate : {"difference", "exact"}
        The rate the law is fed.

    Returns
    -------
    float
        omega (rad/s), to about 1e-9 relative.

    Examples
    --------
    >>> round(digital_gain_limit([1.0], 1e-3, delay=0, rate="exact"), 3)  # h omega = 1
    1000.0
    >>> round(digital_gain_limit([1.0], 1e-3))  # one sample of delay, the differenced rate
    322
    """
    lam = np.asarray(factors, dtype=float).ravel()
    if lam.size == 0 or not np.all(np.isfinite(lam) & (lam > 0)):
        raise ValueError(f"factors: positive, finite gain factors (the eigenvalues of M^-1 M_hat), got {lam}")

    lam = np.unique(lam)
    # the map is affine in the gains: A(kp, kd) = A0 + kp Bp + kd Bd
    A0 = digital_loop_map(0.0, 0.0, step, delay, rate)
    Bp, Bd = digital_loop_map(1.0, 0.0, step, delay, rate) - A0, digital_loop_map(0.0, 1.0, step, delay, rate) - A0

    def stable(omega):  # every mode at once: NumPy's eigvals takes a stack of matrices
        maps = A0 + (lam * omega ** 2)[:, None, None] * Bp + (2 * lam * omega)[:, None, None] * Bd
        return bool(np.max(np.abs(np.linalg.eigvals(maps))) < 1.0)
    # the smallest unstable omega on a geometric grid from far inside (h omega lam = 1e-4), then bisection
    grid = np.geomspace(1e-4, 10.0, 101) / (step * lam.max())
    first = next((k for k, omega in enumerate(grid) if not stable(omega)), None)
    if first is None or first == 0:
        raise ValueError(f"digital_gain_limit: no stability bound found between {grid[0]:.3g} and {grid[-1]:.3g} rad/s")
    low, high = grid[first - 1], grid[first]
    while high - low > 1e-9 * high:
        middle = (low + high) / 2
        low, high = (middle, high) if stable(middle) else (low, middle)
    return float(low)


def prepare_regressor(robot: Robot) -> tuple:
    """What :func:`slotine_li_regressor` needs of a robot, made once for a caller that asks many times:
    the links' constants as floats, gravity (reading it from the robot costs SymPy work), the frame
    whose z axis each joint turns or slides along, and which joints are prismatic.

    Parameters
    ----------
    robot : Robot
        The arm.

    Returns
    -------
    (list of LinkConstants, list of 3 floats, numpy.ndarray of int, numpy.ndarray of bool)

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> constants, gravity, axis_frames, prismatic = prepare_regressor(planar_2link())
    >>> gravity, axis_frames.tolist(), prismatic.tolist()
    ([0.0, -9.81, 0.0], [0, 1], [False, False])
    """
    constants = numeric_constants(robot)
    return (constants, [float(g) for g in robot.numeric()[1]],
            np.array([robot.axis_frame(j + 1) for j in range(robot.dof)]),
            np.array([bool(link.prismatic) for link in constants]))


_ROLL, _ROLL_BACK = [1, 2, 0], [2, 0, 1]


def _cross(x, y):
    """x cross y along the last axis, without numpy.cross's axis handling (most of its cost on small arrays)."""
    return x[..., _ROLL] * y[..., _ROLL_BACK] - x[..., _ROLL_BACK] * y[..., _ROLL]


# the skew matrix S(x) (S(x) y = x cross y): S[row, column] = sign x[of]
_SKEW_ROW, _SKEW_COLUMN = np.array([0, 0, 1, 1, 2, 2]), np.array([1, 2, 0, 2, 0, 1])
_SKEW_OF = np.array([2, 1, 2, 0, 1, 0])
_SKEW_SIGN = np.array([-1.0, 1.0, 1.0, -1.0, -1.0, 1.0])
# I x as a linear map of the inertia's (XX, XY, XZ, YY, YZ, ZZ): entry [row, parameter] = x[of]
_INERTIA_ROW, _INERTIA_COLUMN = np.array([0, 0, 1, 0, 2, 1, 1, 2, 2]), np.array([0, 1, 1, 2, 2, 3, 4, 4, 5])
_INERTIA_OF = np.array([0, 1, 0, 2, 0, 1, 2, 1, 2])


def _link_wrench_columns(w, wd, vd) -> np.ndarray:
    """(..., 6, 10): the force and the moment about the frame's origin that a link's motion needs (w,
    wd, vd in its frame, gravity in vd), per barycentric parameter (m, m r, I_o): F = m vd + wd x h
    + w x (w x h), N_o = I_o wd + w x (I_o w) + h x vd (``irb140.rnea._link_wrench``), both linear."""
    A = np.zeros(w.shape[:-1] + (6, 10))
    A[..., :3, 0] = vd
    # wd x h + w x (w x h) = (S(wd) + w w^T - |w|^2 E) h; h x vd = -S(vd) h
    A[..., :3, 1:4] = w[..., :, None] * w[..., None, :] - np.einsum("...k,...k", w, w)[..., None, None] * np.eye(3)
    A[..., _SKEW_ROW, 1 + _SKEW_COLUMN] += _SKEW_SIGN * wd[..., _SKEW_OF]
    A[..., 3 + _SKEW_ROW, 1 + _SKEW_COLUMN] -= _SKEW_SIGN * vd[..., _SKEW_OF]
    A[..., 3 + _INERTIA_ROW, 4 + _INERTIA_COLUMN] = wd[..., _INERTIA_OF]
    inertia_w = np.zeros(w.shape[:-1] + (6, 3))  # I_o w, one column per inertia parameter
    inertia_w[..., _INERTIA_COLUMN, _INERTIA_ROW] = w[..., _INERTIA_OF]
    A[..., 3:, 4:] += np.swapaxes(_cross(w[..., None, :], inertia_w), -1, -2)
    return A


def slotine_li_regressor(robot: Robot, q, qd, v, a, drives: DriveTrain | None = None,
                         prepared: tuple | None = None) -> np.ndarray:
    """Y(q, qd, v, a) with M(q) a + C(q, qd) v + G(q) (+ the drives' N^2 I_m a + F(qd)) = Y pi, C the
    Christoffel one (the regressor of Slotine-Li adaptive control).

    Y(q, 0, a) gives M a + G; C(q, qd) v = (C(q, qd + v)(qd + v) - C(q, qd - v)(qd - v)) / 4, the
    polarisation of the velocity terms. For each of the three states, link i's block of columns is
    J_i^T W_i: the wrench W_i its motion needs, linear in its ten barycentric parameters (the RNEA's
    link wrench, eqs. 17-19 in the barycentric form of Khosla & Kanade 1985 and Atkeson, An &
    Hollerbach 1986), carried to the joints by the transpose of the Jacobian of its frame's origin
    (virtual work). The links' rates and accelerations are the RNEA's forward recursion, in the base frame and
    for every link at once (cumulative sums over the joints). With v = qd and a = qdd it is
    :func:`irb140.regressor.numeric_regressor`, by another route; one state costs a fifth of
    running the RNEA on unit parameters.

    Parameters
    ----------
    robot : Robot
        The geometry (its inertial parameters are not used).
    q, qd, v, a : array_like, shape (n,)
        The state (rad, rad/s), the reference rate (rad/s) and acceleration (rad/s^2).
    drives : DriveTrain, optional
        Append each joint's columns of (N^2 I_m, F_v, F_c): a_i, qd_i, tanh(qd_i / v_s).
    prepared : tuple, optional
        :func:`prepare_regressor` of ``robot``.

    Returns
    -------
    numpy.ndarray
        (n, 10 n) (plus 3 n columns with drives), columns as in :func:`irb140.regressor.numeric_regressor`.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.regressor import numeric_regressor
    >>> robot, q, qd, qdd = planar_2link(), [0.3, -0.5], [1.0, 2.0], [0.5, 0.0]
    >>> bool(np.allclose(slotine_li_regressor(robot, q, qd, qd, qdd), numeric_regressor(robot, q, qd, qdd)))
    True
    """
    n = robot.dof
    q, qd, v, a = (check_joint_array(x, n, name) for x, name in ((q, "q"), (qd, "qd"), (v, "v"), (a, "a")))
    if q.ndim != 1:
        raise ValueError(f"q, qd, v, a: one state of shape ({n},) each")
    constants, gravity, axis_frames, prismatic = prepared if prepared is not None else prepare_regressor(robot)
    rotations, origins = frame_chain(robot, constants, np.cos(q).tolist(), np.sin(q).tolist(), q.tolist())
    R, o = np.array(rotations, dtype=float), np.array(origins, dtype=float)  # frames 0..n in the base frame
    z, c = R[axis_frames, :, 2], o[axis_frames]  # joint j's axis and a point on it, (n, 3)
    turns = ~prismatic[:, None]
    # three states at once, (3, n, 3): (q, 0, a) for M a + G, (q, qd +- v, 0) for the polarisation
    zw = z * np.stack([np.zeros(n), qd + v, qd - v])[:, :, None]
    za = z * np.stack([a, np.zeros(n), np.zeros(n)])[:, :, None]
    w = np.cumsum(zw * turns, axis=1)  # link i's angular velocity
    w_before = np.concatenate([np.zeros((3, 1, 3)), w[:, :-1]], axis=1)  # link i-1's
    spin = _cross(w_before, zw)
    wd = np.cumsum((za + spin) * turns, axis=1)
    wd_before = np.concatenate([np.zeros((3, 1, 3)), wd[:, :-1]], axis=1)
    # the acceleration of link i's point on axis i: carried from axis i-1 by link i-1 (a rigid body), and
    # for a slide its motion along the axis with the Coriolis term; the base accelerates at -g
    step = np.concatenate([np.zeros((1, 3)), np.diff(c, axis=0)])
    carried = _cross(wd_before, step) + _cross(w_before, _cross(w_before, step))
    on_axis = -np.asarray(gravity) + np.cumsum(carried + (za + 2 * spin) * ~turns, axis=1)
    arm = o[1:] - c  # from axis i to frame i's origin, on link i
    vd = on_axis + _cross(wd, arm) + _cross(w, _cross(w, arm))
    links = R[1:]  # into each link's frame, where its parameters are
    w_i, wd_i, vd_i = (np.einsum("ikl,sik->sil", links, x) for x in (w, wd, vd))
    A = _link_wrench_columns(w_i, wd_i, vd_i)
    A = A[0] + (A[1] - A[2]) / 4  # (n, 6, 10)
    # J_i^T of frame i's origin (joints j <= i), its rows turned into frame i: (link i, joint j, 6)
    lever = o[1:, None, :] - c[None, :, :]
    below = np.tril(np.ones((n, n)))[:, :, None]
    linear = np.where(prismatic[None, :, None], z[None], _cross(z[None], lever)) * below
    angular = np.where(prismatic[None, :, None], 0.0, z[None]) * below
    J = np.concatenate([np.einsum("ijk,ikl->ijl", linear, links), np.einsum("ijk,ikl->ijl", angular, links)], axis=2)
    Y = np.einsum("ijr,irk->jik", J, A).reshape(n, 10 * n)
    if drives is None:
        return Y
    check_drive_train(drives, n, "robot")
    columns = np.zeros((n, 3 * n))
    for joint in range(n):
        columns[joint, 3 * joint:3 * joint + 3] = (a[joint], *friction_features(qd[joint], drives.coulomb_scale))
    return np.hstack([Y, columns])


@dataclass
class SlotineLi:
    """Slotine-Li adaptive control: tau = Y(q, qd, v, a) pi_hat + K_D s with the reference rate
    v = qd_d + Lambda e, a = qdd_d + Lambda de, s = v - qd = de + Lambda e (e = q_d - q), and the
    estimate adapting as d pi_hat / dt = Gamma Y^T s (integrated once per step). With the estimate
    exact, M ds/dt + C s + K_D s = 0; whatever the estimate, V = 1/2 s^T M s + 1/2 pi_tilde^T
    Gamma^-1 pi_tilde does not grow, since dM/dt - 2C is skew-symmetric (Spong et al. sect. 8.5,
    passivity-based motion control).

    Stateful: call it once per step, in order (:func:`irb140.simulate.fixed_step`).

    Parameters
    ----------
    robot : Robot
        The geometry the regressor uses.
    path : JointPath
        The desired motion.
    lam, kd : float or array_like
        Lambda (1/s) and K_D (N m s/rad), one real, finite number or one per joint (checked, naming them).
    gamma : array_like
        The diagonal of Gamma, one per parameter.
    estimate : array_like
        The starting pi_hat (the designer's model; drive parameters last with ``drives``).
    step : float
        The sample time (s) of the adaptation's update.
    drives : DriveTrain, optional
        Adapt the drives' parameters too (only its Coulomb velocity scale is used).
    history : list
        pi_hat after each step (appended as it runs).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.identification import true_parameters
    >>> from irb140.trajectory import joint_path
    >>> robot = planar_2link()
    >>> law = SlotineLi(robot, joint_path([[0, 0], [0, 0]], [1.0], check=False), [5.0, 5.0], [10.0, 10.0],
    ...                 np.zeros(20), true_parameters(robot), 1e-3)
    >>> law(0.0, np.zeros(2), np.zeros(2)).round(3).tolist()  # at rest on the path: the weight
    [19.62, 4.905]
    """

    robot: Robot
    path: JointPath
    lam: np.ndarray
    kd: np.ndarray
    gamma: np.ndarray
    estimate: np.ndarray
    step: float
    drives: DriveTrain | None = None
    history: list = field(default_factory=list, repr=False)
    _prepared: tuple = field(init=False, repr=False)

    def __post_init__(self):
        self.lam, self.kd = check_gains(self.lam, self.robot.dof, "lam"), check_gains(self.kd, self.robot.dof, "kd")
        self.gamma, self.estimate = (real_array(getattr(self, name), name) for name in ("gamma", "estimate"))
        columns = 10 * self.robot.dof + (3 * self.robot.dof if self.drives is not None else 0)
        if self.gamma.shape != (columns,) or self.estimate.shape != (columns,):
            raise ValueError(f"gamma, estimate: {columns} parameters each (10 per link, 3 per drive), got "
                             f"{self.gamma.shape} and {self.estimate.shape}")
        if not (np.all(np.isfinite(self.gamma)) and np.all(np.isfinite(self.estimate))):
            raise ValueError("gamma, estimate: NaN or infinity among them; give finite adaptation gains and parameters")
        self._prepared = prepare_regressor(self.robot)

    def __call__(self, t, q, qd):
        q_d, qd_d, qdd_d = self.path.evaluate(t)
        e, de = q_d - q, qd_d - qd
        v, a = qd_d + self.lam * e, qdd_d + self.lam * de
        Y = slotine_li_regressor(self.robot, q, qd, v, a, self.drives, self._prepared)
        s = de + self.lam * e
        tau = Y @ self.estimate + self.kd * s
        self.estimate = self.estimate + self.step * self.gamma * (Y.T @ s)  # held, like the torque
        self.history.append(self.estimate)
        return tau


__all__ = ["Digital", "digital_gain_limit", "digital_loop_map", "prepare_regressor", "SlotineLi",
           "slotine_li_regressor", "torque_limits"]
