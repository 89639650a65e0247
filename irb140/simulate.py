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
from .models import Robot, payload, with_payload
from .rnea import rnea
from .trajectory import JointPath, Trajectory, demo_path, joint_path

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
    """Torques along a trajectory from the generated functions (vectorised over all samples),
    with joint and total power and the net and drawn energy."""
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

    ``torque(t, q, qd)`` gives the applied torques (default zero: a free swing under gravity).
    F(qd), the friction, is ``numeric.F`` when ``numeric`` has one (:func:`irb140.drives.with_drives`).
    The state is reported at ``rate`` Hz. Uses ``solve_ivp`` (DOP853) with tight tolerances.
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


# --- the paper's figures: which arm, payload and speed could have produced them ------------------

PAPER_FIGURES = {"peak_tau2": 125.0, "peak_power": 53.0, "drawn_energy": 70.0}
"""Figs. 5-7 of the paper, read off the plots: joint-2 torque peaking near 125 N m, total power
near 53 W, about 70 J over the motion (its trajectory and payload are not given)."""


@dataclass(frozen=True)
class FigureMatch:
    """One point of :func:`paper_figure_search`: the arm, payload (kg) and speed factor, the three
    figures it gives (N m, W, J), its fastest joint (rad/s) and the rms relative difference to the
    paper's figures."""

    robot: str
    payload_kg: float
    speed: float
    peak_tau2: float
    peak_power: float
    drawn_energy: float
    peak_joint_speed: float
    error: float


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


def paper_figure_search(robots, payload_masses=(0.0, 2.0, 4.0, 6.0), speeds=(0.5, 1.0, 1.5, 2.0),
                        path: JointPath | None = None, rate: float = 100.0,
                        targets: dict | None = None) -> list[FigureMatch]:
    """Figs. 5-7's three numbers (peak joint-2 torque, peak total power, drawn energy) for every
    robot x point payload at the flange x speed factor (the path's segments ``speed`` times
    faster), best match to ``targets`` (default :data:`PAPER_FIGURES`) first.

    The path defaults to the demo path; its waypoints are kept, so every robot moves through the
    same joint angles (which for parameter sets with other DH frames are other poses). A speed
    factor s scales qd by s and qdd by s^2; ``peak_joint_speed`` says whether the real arm could
    move that fast (its axes reach 200-450 deg/s).
    """
    targets = dict(PAPER_FIGURES if targets is None else targets)
    base = path or demo_path()
    trajectories = {speed: joint_path(base.waypoints, base.durations / speed, base.profile, base.blend,
                                      check=False).sample(rate=rate) for speed in speeds}
    rows = []
    for robot in robots:
        for mass in payload_masses:
            loaded = robot if mass == 0 else with_payload(robot, payload(mass))
            for speed, trajectory in trajectories.items():
                result = inverse_dynamics(RneaTorques(loaded), trajectory)
                figures = {"peak_tau2": result.peak("tau", 1), "peak_power": result.peak("total_power"),
                           "drawn_energy": float(result.drawn_energy[-1])}
                error = float(np.sqrt(np.mean([((figures[k] - v) / v) ** 2 for k, v in targets.items()])))
                rows.append(FigureMatch(robot.name, float(mass), float(speed), **figures,
                                        peak_joint_speed=result.peak("qd"), error=error))
    return sorted(rows, key=lambda row: row.error)

__all__ = [
    "computed_torque", "feedforward", "FigureMatch", "forward_dynamics", "inverse_dynamics", "InverseDynamics",
    "kinetic_energy", "paper_figure_search", "PAPER_FIGURES", "potential_energy", "RneaTorques", "Simulation",
    "UNITS",
]
