"""Numerical simulation: inverse dynamics along a path (torque, power, energy) and forward dynamics.

Inverse dynamics (section IV of the paper, Figs. 5-7): tau(t) = M qdd + C qd + G for every sample
at once; the power of joint i is P_i = tau_i qd_i and the total power is their sum, P = sum_i P_i
(power is additive: there is no "coupling" term beyond the joints). Energy is reported two ways:
the net mechanical work, the integral of P (what the arm's kinetic plus potential energy gained),
and the drawn energy, the integral of sum_i max(P_i, 0), for drives that cannot regenerate.

Forward dynamics: qdd = M^-1 (tau - C qd - G), integrated with SciPy's ``solve_ivp``: a free swing
under gravity, and computed-torque tracking of a path.
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from .files import atomic_open
from .kinematics import centres_of_mass, check_joint_array
from .robot import Robot
from .rnea import rnea
from .trajectory import JointPath, Trajectory

UNITS = {"t": "s", "q": "rad", "qd": "rad/s", "qdd": "rad/s^2", "tau": "N m", "power": "W",
         "total_power": "W", "net_energy": "J", "drawn_energy": "J"}


@dataclass(frozen=True)
class InverseDynamics:
    """Torque, power and energy along a trajectory. Arrays are (n, N) per joint or (N,) totals;
    ``units`` names the unit of each field."""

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
    """V(q) = -sum_i m_i g . p_ci(q): the gravitational potential energy (J), with G = dV/dq."""
    links, gravity = robot.numeric()
    masses = np.array([link.mass for link in links])
    return np.asarray(-np.einsum("i,ij...,j->...", masses, centres_of_mass(robot, q), gravity))


def kinetic_energy(numeric, q, qd) -> np.ndarray:
    """T = 1/2 qd^T M(q) qd (J)."""
    return 0.5 * np.einsum("i...,ij...,j...->...", qd, numeric.M(q), qd)


@dataclass(frozen=True)
class Simulation:
    """A forward-dynamics run: times (N,) and states q, qd (n, N), and the applied torques (n, N)."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    message: str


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
    applied = torque or (lambda t, q, qd: np.zeros(n))

    def rhs(t, state):
        q, qd = state[:n], state[n:]
        tau = applied(t, q, qd)
        friction = numeric.F(qd) if hasattr(numeric, "F") else 0.0
        qdd = np.linalg.solve(numeric.M(q), tau - numeric.Cqd(q, qd) - numeric.G(q) - friction)
        return np.concatenate([qd, qdd])

    times = np.linspace(0.0, duration, int(round(duration * rate)) + 1)
    solution = solve_ivp(rhs, (0.0, duration), np.concatenate([q0, qd0]), method="DOP853", t_eval=times,
                         rtol=rtol, atol=atol)
    if not solution.success:
        raise RuntimeError(f"forward dynamics failed: {solution.message}")
    q, qd = solution.y[:n], solution.y[n:]
    tau = np.column_stack([applied(t, q[:, k], qd[:, k]) for k, t in enumerate(solution.t)])
    return Simulation(solution.t, q, qd, tau, solution.message)


def computed_torque(numeric, path: JointPath, kp: float = 400.0, kd: float = 40.0):
    """The computed-torque law tau = M(q) (qdd_d + kd (qd_d - qd) + kp (q_d - q)) + C qd + G,
    tracking ``path``; returns ``torque(t, q, qd)`` for :func:`forward_dynamics`."""

    def torque(t, q, qd):
        q_d, qd_d, qdd_d = path.evaluate(t)
        command = qdd_d + kd * (qd_d - qd) + kp * (q_d - q)
        return numeric.M(q) @ command + numeric.Cqd(q, qd) + numeric.G(q)

    return torque


def feedforward(numeric, path: JointPath):
    """Open-loop inverse-dynamics torques of ``path`` at any time: tau(t) = tau(q_d, qd_d, qdd_d)."""

    def torque(t, q, qd):
        return numeric.tau(*path.evaluate(t))

    return torque


@dataclass(frozen=True)
class RneaTorques:
    """The numeric RNEA in the shape :func:`inverse_dynamics` takes, for a
    robot with no derived model (no derivation, no code generation: slower per sample, but none needed)."""

    robot: Robot

    @property
    def dof(self) -> int:
        return self.robot.dof

    def tau(self, q, qd, qdd):
        return rnea(self.robot, q, qd, qdd)


__all__ = [
    "computed_torque", "feedforward", "forward_dynamics", "inverse_dynamics", "InverseDynamics",
    "kinetic_energy", "potential_energy", "RneaTorques", "Simulation",
    "UNITS",
]
