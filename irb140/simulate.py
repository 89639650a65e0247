"""Numerical simulation: inverse dynamics along a path (torque, power, energy) and forward dynamics.

Inverse dynamics (section IV of the paper, Figs. 5-7): tau(t) = M qdd + C qd + G for every sample
at once; the power of joint i is P_i = tau_i qd_i and the total power is their sum, P = sum_i P_i
(power is additive: there is no "coupling" term beyond the joints). Energy is reported two ways:
the net mechanical work, the integral of P (what the arm's kinetic plus potential energy gained),
and the drawn energy, the integral of sum_i max(P_i, 0), for drives that cannot regenerate.

Forward dynamics: qdd = M^-1 (tau - C qd - G), integrated with SciPy's ``solve_ivp``: a free swing
under gravity, and computed-torque tracking of a path; or at a fixed step, as a control loop runs
(:func:`fixed_step`), where a step beyond what the law's gains allow is warned about
(:func:`held_loop_map`) and a run whose joints outrun any physical speed (:data:`SPEED_LIMIT`) is
stopped, naming the law and the time.
"""

from __future__ import annotations

import csv
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from .files import atomic_open
from .kinematics import centres_of_mass, check_gains, check_joint_array, real_array
from .robot import Robot
from .rnea import rnea
from .trajectory import JointPath, Trajectory

UNITS = {"t": "s", "q": "rad", "qd": "rad/s", "qdd": "rad/s^2", "tau": "N m", "power": "W",
         "total_power": "W", "net_energy": "J", "drawn_energy": "J"}
SPEED_LIMIT = 1e4
"""The joint rate (rad/s, or m/s for a slide) past which a simulation is stopped as diverged: some
95,000 rpm at the joint, where an industrial arm's fastest axis turns at about 10 rad/s and its motors
at a few hundred before their gears."""


@dataclass(frozen=True)
class InverseDynamics:
    """Torque, power and energy along a trajectory (Figs. 5-7); build it with :func:`inverse_dynamics`.

    Parameters
    ----------
    t : numpy.ndarray
        Times (s), (N,).
    q, qd, qdd : numpy.ndarray
        The trajectory (rad, rad/s, rad/s^2), (n, N).
    tau : numpy.ndarray
        Joint torques (N m), (n, N).
    power : numpy.ndarray
        Joint powers tau_i qd_i (W), (n, N).
    total_power : numpy.ndarray
        Their sum (W), (N,).
    net_energy : numpy.ndarray
        The cumulative net mechanical work (J), (N,).
    drawn_energy : numpy.ndarray
        The cumulative energy drawn with no regeneration (J), (N,).
    units : dict
        Field -> unit.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.trajectory import joint_path
    >>> path = joint_path([[0, 0], [1, 1]], [1.0], check=False)
    >>> result = inverse_dynamics(RneaTorques(planar_2link()), path.sample(50.0))
    >>> result.units["drawn_energy"], bool(result.drawn_energy[-1] >= result.net_energy[-1])
    ('J', True)
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    power: np.ndarray
    total_power: np.ndarray
    net_energy: np.ndarray
    drawn_energy: np.ndarray
    units: dict = field(default_factory=lambda: dict(UNITS))

    def peak(self, name: str, joint: int | None = None) -> float:
        """The largest absolute value of a field (of one joint, 0-based, if given)."""
        values = getattr(self, name)
        return float(np.max(np.abs(values if joint is None else values[joint])))

    def to_csv(self, path: str | os.PathLike) -> Path:
        """Write t, q, qd, qdd, tau, P (per joint and total) and both energies, with units in the
        header; written to a temporary file and renamed, so a failed write leaves nothing half done."""
        n = self.q.shape[0]
        header = ["t [s]"]
        columns = [self.t]
        for name in ("q", "qd", "qdd", "tau", "power"):
            header += [f"{name}{i + 1} [{self.units[name]}]" for i in range(n)]
            columns += list(getattr(self, name))
        header += ["P_total [W]", "E_net [J]", "E_drawn [J]"]
        columns += [self.total_power, self.net_energy, self.drawn_energy]
        with atomic_open(path, newline="") as stream:
            writer = csv.writer(stream)
            writer.writerow(header)
            writer.writerows(np.column_stack(columns).tolist())
        return Path(path)


def inverse_dynamics(numeric, trajectory: Trajectory) -> InverseDynamics:
    """Torques along a trajectory (eq. 1), with joint and total power and the net and drawn energy
    (the paper's Figs. 5-7), from the generated functions, vectorised over all samples.

    Parameters
    ----------
    numeric : NumericDynamics
        ``model.numeric()`` (or anything with ``dof`` and ``tau(q, qd, qdd)``).
    trajectory : Trajectory

    Returns
    -------
    InverseDynamics
        ``tau``, ``power``, ``total_power``, ``net_energy``, ``drawn_energy`` per sample.

    Examples
    --------
    >>> from irb140.arms import datasheet
    >>> from irb140.cache import load_or_derive
    >>> from irb140.trajectory import demo_trajectory
    >>> result = inverse_dynamics(load_or_derive(datasheet()).numeric(), demo_trajectory(rate=20.0))
    >>> result.tau.shape
    (6, 125)
    """
    from scipy.integrate import cumulative_trapezoid  # SciPy's integrators cost 0.4 s to import: only when used
    if not all(hasattr(trajectory, name) for name in ("t", "q", "qd", "qdd")):
        raise TypeError(f"trajectory: expected a Trajectory (t, q, qd, qdd sampled: irb140.trajectory.demo_trajectory() "
                        f"or Trajectory.sample), got {type(trajectory).__name__}")
    if not (hasattr(numeric, "dof") and callable(getattr(numeric, "tau", None))):
        raise TypeError(f"numeric: expected a model's numeric functions (model.numeric()), got {type(numeric).__name__}")
    t = np.asarray(trajectory.t, dtype=float)
    if t.ndim != 1 or t.size < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ValueError("t: sample times must be finite and strictly increasing (a positive dt)")
    n = numeric.dof
    q, qd, qdd = (check_joint_array(getattr(trajectory, name), n, name) for name in ("q", "qd", "qdd"))
    if not (q.shape == qd.shape == qdd.shape == (n, t.size)):
        raise ValueError(f"q, qd, qdd: expected shape ({n}, {t.size}) each, got {q.shape}, {qd.shape}, {qdd.shape}")
    tau = numeric.tau(q, qd, qdd)
    power = tau * qd
    total = power.sum(axis=0)
    net = cumulative_trapezoid(total, t, initial=0.0)
    drawn = cumulative_trapezoid(np.clip(power, 0, None).sum(axis=0), t, initial=0.0)
    return InverseDynamics(t, q, qd, qdd, tau, power, total, net, drawn)


def potential_energy(robot: Robot, q) -> np.ndarray:
    """The gravitational potential energy V(q) = -sum_i m_i g . p_ci(q) (J), with G = dV/dq.

    Parameters
    ----------
    robot : Robot
        The arm.
    q : array_like
        Positions (rad), (n,) or (n, N).

    Returns
    -------
    numpy.ndarray
        () or (N,) (J).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> float(potential_energy(planar_2link(), [np.pi / 2, 0]))  # straight up: 1 kg at 0.5 m, 1 kg at 1.5 m
    19.62
    """
    links, gravity = robot.numeric()
    masses = np.array([link.mass for link in links])
    return np.asarray(-np.einsum("i,ij...,j->...", masses, centres_of_mass(robot, q), gravity))


def kinetic_energy(numeric, q, qd) -> np.ndarray:
    """The kinetic energy T = 1/2 qd^T M(q) qd (J).

    Parameters
    ----------
    numeric : NumericDynamics or DrivenDynamics
        The model (its M).
    q, qd : array_like
        Positions (rad) and velocities (rad/s), (n,) or (n, N).

    Returns
    -------
    numpy.ndarray
        () or (N,) (J).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.derivation import derive
    >>> float(kinetic_energy(derive(planar_2link()).numeric(), [0, 0], [1, 0]))  # 1/2 M11 at 1 rad/s
    1.35
    """
    return 0.5 * np.einsum("i...,ij...,j...->...", qd, numeric.M(q), qd)


@dataclass(frozen=True)
class Simulation:
    """A forward-dynamics run (:func:`forward_dynamics` or :func:`fixed_step`).

    Parameters
    ----------
    t : numpy.ndarray
        Times (s), (N,).
    q, qd : numpy.ndarray
        States (rad, rad/s), (n, N).
    tau : numpy.ndarray
        The applied torques (N m), (n, N).
    message : str
        What the integrator reported.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.derivation import derive
    >>> run = fixed_step(derive(planar_2link()).numeric(), [0, 0], [0, 0], 0.1, 0.01)
    >>> run.q.shape, run.message
    ((2, 11), '10 fixed steps of 0.01 s (rk4)')
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    message: str


def accelerations(numeric, q, qd, tau) -> np.ndarray:
    """Forward dynamics of one state, qdd = M(q)^-1 (tau - C(q, qd) qd - G(q) - F(qd)) (eq. 1 solved
    for qdd; F is ``numeric.F`` when ``numeric`` has drives, else 0): one compiled call with the C
    backend (:meth:`irb140.codegen.NumericDynamics.accel`, a Cholesky solve), NumPy's solve otherwise.

    Parameters
    ----------
    numeric : NumericDynamics or DrivenDynamics
        ``model.numeric()``, or it with drives (:func:`irb140.drives.with_drives`).
    q, qd, tau : array_like, shape (n,)
        Joint angles (rad), rates (rad/s), applied torques (N m).

    Returns
    -------
    numpy.ndarray, shape (n,)
        The joint accelerations (rad/s^2).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.derivation import derive
    >>> numeric = derive(planar_2link()).numeric()
    >>> accelerations(numeric, [0.0, 0.0], [0.0, 0.0], numeric.G([0.0, 0.0])).round(12).tolist()  # held
    [0.0, 0.0]
    """
    if hasattr(numeric, "accel"):
        return numeric.accel(q, qd, tau)  # with the C backend one compiled call, drives included
    q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
    friction = numeric.F(qd) if hasattr(numeric, "F") else 0.0
    return np.linalg.solve(numeric.M(q), np.asarray(tau, dtype=float) - numeric.Cqd(q, qd) - numeric.G(q) - friction)


INTEGRATORS = ("rk4", "semi-implicit-euler")


def law_name(law) -> str:
    """What an error calls a controller: its function's name, or its class's.

    Parameters
    ----------
    law : callable or None
        ``torque(t, q, qd)``; None for no torque.

    Returns
    -------
    str

    Examples
    --------
    >>> law_name(lambda t, q, qd: q), law_name(None)
    ('the law <lambda>', 'the free motion (no torque)')
    """
    if law is None:
        return "the free motion (no torque)"
    return f"the law {getattr(law, '__qualname__', None) or type(law).__name__}"


def _applied_torque(law, name: str, t: float, q, qd, n: int) -> np.ndarray:
    """The law's torque at (t, q, qd): n real, finite numbers, or an error naming the law and the time."""
    tau = law(t, q, qd)
    if not (isinstance(tau, np.ndarray) and tau.dtype == np.float64):  # the common case without a copy
        tau = real_array(tau, "torque", f"real torques (N m); {name} returned it at t = {t:.4f} s")
    if tau.shape != (n,):
        raise ValueError(f"torque: the controller returned shape {tau.shape} at t = {t:.4f} s; "
                         f"return one torque per joint, shape ({n},) ({name})")
    if not np.all(np.isfinite(tau)):
        raise ValueError(f"torque: {name} returned {tau.tolist()} at t = {t:.4f} s (q = {np.round(q, 4).tolist()}, "
                         f"qd = {np.round(qd, 4).tolist()}): NaN or infinity; a law must give finite torques")
    return tau


def _check_state(where: str, name: str, t: float, q, qd):
    """Stop a run whose state left the finite numbers or whose joints outran :data:`SPEED_LIMIT`."""
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
        raise RuntimeError(f"{where}: the state left the finite numbers at t = {t:.4f} s under {name}; a diverging "
                           "law, or a step too long for the gains or the model")
    peak = float(np.max(np.abs(qd)))
    if peak > SPEED_LIMIT:
        raise RuntimeError(f"{where}: a joint reached {peak:.3g} rad/s at t = {t:.4f} s under {name}, beyond any "
                           f"physical speed (|qd| <= {SPEED_LIMIT:g} rad/s); a diverging law, or a step too long for "
                           "the gains or the model")


def held_loop_map(Wp, Wd, step: float, method: str = "rk4") -> np.ndarray:
    """The one-step map of a law's error (e, de) in :func:`fixed_step`, the torque held over the step.

    The loop is linearised about its pose: the plant an inertia M (its gravity and rate terms,
    which the laws' feedforward compensates, left out), the law a stiffness K and a damping D
    (:meth:`PDLaw.gains_at`), so that the error's acceleration a = -Wp e - Wd de with Wp = M^-1 K,
    Wd = M^-1 D is constant over a step. RK4 integrates that exactly, e' = e + h de + h^2/2 a,
    de' = de + h a; semi-implicit Euler gives de' = de + h a, e' = e + h de'. The loop is stable
    at step h when every eigenvalue of the map is at most 1 in modulus: for one joint with
    kp = w^2, kd = 2 w (critical damping) that is h w < 1 with RK4 and h w < 2 (sqrt 2 - 1) = 0.83
    with semi-implicit Euler (Jury's test: h kd < 2 and h kp < 2 kd; h kd < 2 and h^2 kp + 2 h kd
    < 4), well inside RK4's own bound h |lambda| < 2.78 on the continuous loop, since the hold
    makes the damping act like an explicit Euler step.

    Parameters
    ----------
    Wp, Wd : array_like, (n, n)
        M^-1 K (1/s^2) and M^-1 D (1/s).
    step : float
        The step (s).
    method : {"rk4", "semi-implicit-euler"}

    Returns
    -------
    numpy.ndarray, (2 n, 2 n)
        (e, de) at the next step from (e, de) at this one.

    Examples
    --------
    >>> radius = lambda h: max(abs(np.linalg.eigvals(held_loop_map([[100.0]], [[20.0]], h))))  # w = 10 rad/s
    >>> [bool(radius(h) < 1) for h in (0.09, 0.11)]  # stable up to h w = 1
    [True, False]
    """
    Wp, Wd = np.atleast_2d(np.asarray(Wp, dtype=float)), np.atleast_2d(np.asarray(Wd, dtype=float))
    identity = np.eye(len(Wp))
    c = 0.5 if method == "rk4" else 1.0  # the share of h^2 a in e': RK4's exact 1/2, Euler's 1 (the new rate)
    return np.block([[identity - c * step ** 2 * Wp, step * identity - c * step ** 2 * Wd],
                     [-step * Wp, identity - step * Wd]])


def _run_growth(Wp, Wd, step: float, method: str, duration: float) -> float:
    """log of the factor by which the held loop's map amplifies an error over ``duration``."""
    radius = float(np.max(np.abs(np.linalg.eigvals(held_loop_map(Wp, Wd, step, method)))))
    return duration / step * np.log(radius)


def _step_warning(numeric, law, q, step: float, duration: float, method: str) -> str | None:
    """Why ``step`` is too long for the law's gains on this model at q, or None (:func:`held_loop_map`).

    The bound is the longest step at which the held loop, linearised at q, does not amplify an error
    more than twice over the run: with damping, the step where the map's largest eigenvalue reaches
    1 (a sliver beyond it, the shorter the run); an undamped mode gains energy from the held torque
    at any step under RK4, slowly enough to be let pass while it stays below the doubling. None too
    when the law has no ``gains_at``, the model no M, or the continuous loop itself is unstable (no
    step helps a diverging law; the run stops on it, naming it)."""
    if not (hasattr(law, "gains_at") and hasattr(numeric, "M")):
        return None
    K, D = law.gains_at(q)
    try:
        Wp, Wd = np.linalg.solve(numeric.M(q), K), np.linalg.solve(numeric.M(q), D)
    except np.linalg.LinAlgError:  # a singular M: the first step says why, in the model's words
        return None
    n = len(q)
    continuous = np.linalg.eigvals(np.block([[np.zeros((n, n)), np.eye(n)], [-Wp, -Wd]]))
    if np.max(continuous.real) > 1e-9 * max(1.0, float(np.max(np.abs(continuous)))):
        return None
    growth = _run_growth(Wp, Wd, step, method, duration)
    if growth <= np.log(2):
        return None
    low, high = 0.0, step  # bisection for the longest step within the doubling
    for _ in range(60):
        middle = (low + high) / 2
        low, high = (middle, high) if _run_growth(Wp, Wd, middle, method, duration) <= np.log(2) else (low, middle)
    return (f"fixed_step: the step {step:g} s is beyond the stability bound of {law_name(law)} held over each step "
            f"({method}) on this model at q0, linearised: {low:.3g} s; over the {duration:g} s run the sampled loop "
            f"would amplify an error {np.exp(min(growth, 690.0)):.3g} times; take a shorter step or lower the gains")


def _advance(numeric, q, qd, tau, step: float, method: str, compiled_rk4) -> tuple[np.ndarray, np.ndarray]:
    """One step of :func:`fixed_step` with the torque held."""
    compiled = compiled_rk4 and compiled_rk4(q, qd, tau, step)
    if compiled is not None:
        return compiled
    if method == "semi-implicit-euler":
        qd = qd + step * accelerations(numeric, q, qd, tau)
        return q + step * qd, qd
    a1 = accelerations(numeric, q, qd, tau)
    q2, qd2 = q + 0.5 * step * qd, qd + 0.5 * step * a1
    a2 = accelerations(numeric, q2, qd2, tau)
    q3, qd3 = q + 0.5 * step * qd2, qd + 0.5 * step * a2
    a3 = accelerations(numeric, q3, qd3, tau)
    q4, qd4 = q + step * qd3, qd + step * a3
    a4 = accelerations(numeric, q4, qd4, tau)
    return q + step / 6 * (qd + 2 * qd2 + 2 * qd3 + qd4), qd + step / 6 * (a1 + 2 * a2 + 2 * a3 + a4)


def fixed_step(numeric, q0, qd0, duration: float, step: float, torque: Callable | None = None,
               method: str = "rk4") -> Simulation:
    """Forward dynamics at a fixed step, as a control loop runs: at each step the torque is computed
    once from the state (``torque(t, q, qd)``, the controller) and held over the step (a zero-order
    hold), then the state is advanced by ``method``.

    ``"rk4"``: the classical fourth-order Runge-Kutta step (error O(step^4): halving the step cuts
    a free swing's energy drift about 16 times). ``"semi-implicit-euler"`` (symplectic Euler, for
    teaching): qd += step qdd(q, qd), then q += step qd with the *new* rate; first order, but its
    energy error stays bounded instead of drifting.

    A law with gains (:class:`PDLaw`, :class:`ComputedTorque`) held at a step beyond the stability
    bound its gains imply on the model at q0 (:func:`held_loop_map`: the step past which the sampled
    loop, linearised, would more than double an error over the run) gives a RuntimeWarning naming
    the step and the bound; other laws are not analysed (:class:`irb140.control.Digital` adds a
    delay, a task-space law acts through J). A run is stopped with a RuntimeError naming the law and the time when
    its state leaves the finite numbers or a joint passes :data:`SPEED_LIMIT`; a law that returns
    NaN, infinity or complex torques is refused (ValueError) with its name and the time.

    Parameters
    ----------
    numeric : NumericDynamics or DrivenDynamics
        ``model.numeric()`` (friction included when it has drives).
    q0, qd0 : array_like, shape (n,)
        The initial state (rad, rad/s).
    duration : float
        Seconds to simulate.
    step : float
        The step (s), e.g. 0.001 for a 1 kHz loop.
    torque : callable, optional
        ``torque(t, q, qd)`` -> the torques to hold over the step (N m); default zero: a free swing.
    method : {"rk4", "semi-implicit-euler"}

    Returns
    -------
    Simulation
        The state at every step (``t``, ``q``, ``qd``) and the torque held from it (``tau``).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.derivation import derive
    >>> swing = fixed_step(derive(planar_2link()).numeric(), [0.0, 0.0], [0.0, 0.0], 0.5, 0.01)
    >>> swing.q.shape, bool(swing.q[0, -1] < 0)
    ((2, 51), True)
    """
    n = numeric.dof
    q, qd = check_joint_array(q0, n, "q0").copy(), check_joint_array(qd0, n, "qd0").copy()
    if q.ndim != 1 or qd.ndim != 1:
        raise ValueError(f"q0, qd0: one state of shape ({n},) each")
    if method not in INTEGRATORS:
        raise ValueError(f"method: {method!r} is not one of {INTEGRATORS}")
    for value, name in ((duration, "duration"), (step, "step")):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) or not (
                np.isfinite(value) and value > 0):
            raise ValueError(f"{name}: {value!r} s must be a positive number of seconds")
    steps = int(round(duration / step))
    if steps < 1:
        raise ValueError(f"step: {step} s is longer than the duration {duration} s")
    if steps > 10_000_000:
        raise ValueError(f"step: {steps} steps of {step} s; give a longer step or a shorter duration")
    applied, name = torque or (lambda t, q, qd: np.zeros(n)), law_name(torque)
    warning = _step_warning(numeric, torque, q, step, steps * step, method)
    if warning:
        warnings.warn(warning, RuntimeWarning, stacklevel=2)
    # the C backend does a whole RK4 step in one call (drives included)
    compiled_rk4 = getattr(numeric, "rk4_step", None) if method == "rk4" else None
    t = np.arange(steps + 1) * step
    qs, qds, taus = np.empty((n, steps + 1)), np.empty((n, steps + 1)), np.empty((n, steps + 1))
    for k in range(steps + 1):
        qs[:, k], qds[:, k] = q, qd
        taus[:, k] = tau = _applied_torque(applied, name, t[k], q, qd, n)
        if k == steps:
            break
        try:
            q, qd = _advance(numeric, q, qd, tau, step, method, compiled_rk4)
        except ValueError as error:  # an overflow within the step, or a pose the model cannot move
            raise ValueError(f"{error} (in the step from t = {t[k]:.4f} s under {name})") from error
        _check_state(f"fixed-step {method}", name, t[k + 1], q, qd)
    return Simulation(t, qs, qds, taus, f"{steps} fixed steps of {step} s ({method})")


def forward_dynamics(numeric, q0, qd0, duration: float, torque: Callable | None = None,
                     rate: float = 200.0, rtol: float = 1e-10, atol: float = 1e-12) -> Simulation:
    """Integrate qdd = M(q)^-1 (tau - C(q, qd) qd - G(q) - F(qd)) from (q0, qd0) for ``duration`` s.

    Parameters
    ----------
    numeric : NumericDynamics
        ``model.numeric()``; its friction ``F`` is used when it has one (:func:`irb140.drives.with_drives`).
    q0, qd0 : array_like, shape (n,)
        The initial state (rad, rad/s).
    duration : float
        Seconds to simulate.
    torque : callable, optional
        ``torque(t, q, qd)`` -> the applied torques (N m); default zero: a free swing under gravity.
    rate : float
        The state is reported at ``rate`` Hz.
    rtol, atol : float
        Tolerances of ``scipy.integrate.solve_ivp`` (DOP853).

    Returns
    -------
    Simulation
        ``t``, ``q``, ``qd`` at the reported times.

    Raises
    ------
    ValueError
        Naming the law and the time, for a torque of NaN, infinity or complex numbers.
    RuntimeError
        Naming the law and the time, when the state leaves the finite numbers or a joint passes
        :data:`SPEED_LIMIT` (a diverging law).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.derivation import derive
    >>> swing = forward_dynamics(derive(planar_2link()).numeric(), [0.0, 0.0], [0.0, 0.0], 0.5)
    >>> bool(swing.q[0, -1] < 0)  # it falls under gravity
    True
    """
    from scipy.integrate import solve_ivp  # SciPy's integrators cost 0.4 s to import: only when used
    n = numeric.dof
    q0 = check_joint_array(q0, n, "q0")
    qd0 = check_joint_array(qd0, n, "qd0")
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"duration: {duration} s must be positive")
    applied, name = torque or (lambda t, q, qd: np.zeros(n)), law_name(torque)

    def rhs(t, state):
        q, qd = state[:n], state[n:]
        _check_state("forward dynamics", name, t, q, qd)
        tau = _applied_torque(applied, name, t, q, qd, n)
        try:
            return np.concatenate([qd, accelerations(numeric, q, qd, tau)])
        except ValueError as error:  # an overflow, or a pose the model cannot move
            raise ValueError(f"{error} (at t = {t:.4f} s under {name})") from error

    times = np.linspace(0.0, duration, int(round(duration * rate)) + 1)
    solution = solve_ivp(rhs, (0.0, duration), np.concatenate([q0, qd0]), method="DOP853", t_eval=times,
                         rtol=rtol, atol=atol)
    if not solution.success:
        raise RuntimeError(f"forward dynamics failed: {solution.message}")
    q, qd = solution.y[:n], solution.y[n:]
    tau = np.column_stack([applied(t, q[:, k], qd[:, k]) for k, t in enumerate(solution.t)])
    return Simulation(solution.t, q, qd, tau, solution.message)


def _path_dof(path) -> int | None:
    """The joints of a path, for its law's gains (None for a path that is not a :class:`JointPath`)."""
    return np.shape(path.waypoints)[-1] if hasattr(path, "waypoints") else None


def computed_torque(numeric, path: JointPath, kp: float = 400.0, kd: float = 40.0) -> "ComputedTorque":
    """The computed-torque law tau = M(q) (qdd_d + kd (qd_d - qd) + kp (q_d - q)) + C qd + G.

    F(qd) is added when ``numeric`` has drives. With a perfect model the error obeys
    e'' + kd e' + kp e = 0 for every joint (lesson 11).

    Parameters
    ----------
    numeric : NumericDynamics or DrivenDynamics
        The controller's model.
    path : JointPath
        The desired motion.
    kp, kd : float or sequence
        Gains (1/s^2, 1/s): one real, finite number, or one per joint (checked here, naming the gain).

    Returns
    -------
    ComputedTorque
        ``torque(t, q, qd)`` for :func:`forward_dynamics` or :func:`fixed_step`.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.derivation import derive
    >>> from irb140.trajectory import joint_path
    >>> numeric = derive(planar_2link()).numeric()
    >>> path = joint_path([[0.0, 0.0], [1.0, 1.0]], [1.0], check=False)
    >>> law = computed_torque(numeric, path)
    >>> law(0.0, np.zeros(2), np.zeros(2)).round(3).tolist()  # at rest on the path: the weight
    [19.62, 4.905]
    """
    return ComputedTorque(numeric, path, kp, kd)


@dataclass(frozen=True)
class ComputedTorque:
    """The law of :func:`computed_torque` as a value: ``law(t, q, qd)`` -> M(q) (qdd_d + kd (qd_d - qd)
    + kp (q_d - q)) + C qd + G (+ F(qd) with drives), its gains checked once.

    Parameters
    ----------
    numeric : NumericDynamics or DrivenDynamics
        The controller's model.
    path : JointPath
        The desired motion.
    kp, kd : float or numpy.ndarray
        Gains (1/s^2, 1/s), one number or one per joint.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.derivation import derive
    >>> from irb140.trajectory import joint_path
    >>> law = ComputedTorque(derive(planar_2link()).numeric(), joint_path([[0.0, 0.0], [0.0, 0.0]], [1.0], check=False),
    ...                      [400.0, 100.0], 40.0)
    >>> law.gains_at(np.zeros(2))[0].round(1).tolist()  # M(q) diag(kp)
    [[1080.0, 85.0], [340.0, 35.0]]
    """

    numeric: object
    path: JointPath
    kp: float | np.ndarray
    kd: float | np.ndarray

    def __post_init__(self):
        for name in ("kp", "kd"):
            object.__setattr__(self, name, check_gains(getattr(self, name), _path_dof(self.path), name))

    def __call__(self, t, q, qd):
        q_d, qd_d, qdd_d = self.path.evaluate(t)
        command = qdd_d + self.kd * (qd_d - qd) + self.kp * (q_d - q)
        tau = self.numeric.M(q) @ command + self.numeric.Cqd(q, qd) + self.numeric.G(q)
        return tau + self.numeric.F(qd) if hasattr(self.numeric, "F") else tau

    def gains_at(self, q) -> tuple[np.ndarray, np.ndarray]:
        """The feedback's stiffness and damping at pose q, M(q) diag(kp) and M(q) diag(kd) (N m/rad,
        N m s/rad), what :func:`fixed_step` checks its step against."""
        M = np.asarray(self.numeric.M(q), dtype=float)
        n = len(M)
        return M * np.broadcast_to(self.kp, (n,)), M * np.broadcast_to(self.kd, (n,))


def pd_control(numeric, path: JointPath, kp, kd, gravity: bool = True):
    """The PD law tau = Kp (q_d - q) + Kd (qd_d - qd), with the model's G(q) added when ``gravity``.

    PD with gravity compensation needs nothing of the model but G; holding a fixed goal it is
    stable for any positive gains, since dM/dt - 2C is skew-symmetric (lesson 11).

    Parameters
    ----------
    numeric : NumericDynamics or DrivenDynamics
        The controller's model (its G).
    path : JointPath
        The desired motion.
    kp, kd : float or sequence
        Gains (N m/rad, N m s/rad): one real, finite number, or one per joint (checked, naming the gain).
    gravity : bool
        Add G(q) (False: plain PD).

    Returns
    -------
    callable
        ``torque(t, q, qd)`` for :func:`fixed_step` or :func:`forward_dynamics`.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.derivation import derive
    >>> from irb140.trajectory import joint_path
    >>> numeric = derive(planar_2link()).numeric()
    >>> hold = pd_control(numeric, joint_path([[0.0, 0.0], [0.0, 0.0]], [1.0], check=False), 100.0, 10.0)
    >>> hold(0.0, np.zeros(2), np.zeros(2)).round(3).tolist()  # at the goal: exactly the weight
    [19.62, 4.905]
    """

    return PDLaw(path, kp, kd, numeric.G if gravity else None)


@dataclass(frozen=True)
class PDLaw:
    """The PD law of :func:`pd_control` as a plain value (so that it can be sent to another process,
    as grading sends a law to a student's loop): ``law(t, q, qd)`` -> Kp (q_d - q) + Kd (qd_d - qd)
    (+ G(q)).

    Parameters
    ----------
    path : JointPath
        The desired motion.
    kp, kd : float or numpy.ndarray
        Gains (N m/rad, N m s/rad), one number or one per joint of the path.
    gravity : callable or None
        The model's G(q), or None for plain PD.

    Examples
    --------
    >>> from irb140.trajectory import joint_path
    >>> PDLaw(joint_path([[0.0], [0.0]], [1.0], check=False), 2.0, 1.0, None)(0.0, np.array([0.5]), np.zeros(1))
    array([-1.])
    """

    path: JointPath
    kp: float | np.ndarray
    kd: float | np.ndarray
    gravity: Callable | None = None

    def __post_init__(self):
        for name in ("kp", "kd"):
            object.__setattr__(self, name, check_gains(getattr(self, name), _path_dof(self.path), name))

    def __call__(self, t, q, qd):
        q_d, qd_d, _ = self.path.evaluate(t)
        law = self.kp * (q_d - q) + self.kd * (qd_d - qd)
        return law + self.gravity(q) if self.gravity is not None else law

    def gains_at(self, q) -> tuple[np.ndarray, np.ndarray]:
        """The feedback's stiffness and damping, diag(kp) and diag(kd) (N m/rad, N m s/rad), what
        :func:`fixed_step` checks its step against (G(q) is feedforward: it cancels the plant's)."""
        n = len(q)
        return np.diag(np.broadcast_to(self.kp, (n,))), np.diag(np.broadcast_to(self.kd, (n,)))


def tracking_error(q, q_desired) -> float:
    """The rms tracking error (rad).

    The square root of the mean over the samples of |q - q_desired|^2, the squared error summed
    over the joints.

    Parameters
    ----------
    q, q_desired : array_like
        Actual and desired positions (rad), (n, N).

    Returns
    -------
    float
        The rms error (rad).

    Examples
    --------
    >>> tracking_error(np.array([[0.3, 0.0], [0.4, 0.0]]), np.zeros((2, 2)))  # |e| = 0.5, then 0
    0.3535533905932738
    """
    error = np.asarray(q, dtype=float) - np.asarray(q_desired, dtype=float)
    return float(np.sqrt(np.mean(np.sum(error ** 2, axis=0))))


def feedforward(numeric, path: JointPath):
    """Open-loop inverse-dynamics torques of a path: tau(t) = tau(q_d(t), qd_d(t), qdd_d(t)).

    Parameters
    ----------
    numeric : NumericDynamics or DrivenDynamics
        The model.
    path : JointPath
        The desired motion.

    Returns
    -------
    callable
        ``torque(t, q, qd)`` (the state is ignored), for :func:`forward_dynamics` or :func:`fixed_step`.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.derivation import derive
    >>> from irb140.trajectory import joint_path
    >>> numeric = derive(planar_2link()).numeric()
    >>> path = joint_path([[0.0, 0.0], [1.0, 1.0]], [1.0], check=False)
    >>> feedforward(numeric, path)(0.0, None, None).round(3).tolist()
    [19.62, 4.905]
    """

    def torque(t, q, qd):
        return numeric.tau(*path.evaluate(t))

    return torque


@dataclass(frozen=True)
class RneaTorques:
    """The numeric RNEA in the shape :func:`inverse_dynamics` takes, for a robot with no derived model.

    No derivation, no code generation: slower per sample, but none needed.

    Parameters
    ----------
    robot : Robot
        The arm.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> RneaTorques(planar_2link()).tau(np.zeros(2), np.zeros(2), np.zeros(2)).round(3).tolist()
    [19.62, 4.905]
    """

    robot: Robot

    @property
    def dof(self) -> int:
        return self.robot.dof

    def tau(self, q, qd, qdd):
        return rnea(self.robot, q, qd, qdd)


__all__ = [
    "accelerations", "computed_torque", "ComputedTorque", "feedforward", "fixed_step", "forward_dynamics",
    "held_loop_map", "INTEGRATORS", "inverse_dynamics", "InverseDynamics", "kinetic_energy", "law_name", "pd_control",
    "PDLaw", "tracking_error", "potential_energy", "RneaTorques", "Simulation", "SPEED_LIMIT", "UNITS",
]
