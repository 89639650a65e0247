"""Parameter identification (beyond the paper): excite the arm, stack the regressor, estimate the
base parameters by least squares, and say how sure the estimate is.

Because tau = Y(q, qd, qdd) pi (:mod:`irb140.regressor`), torques measured along a trajectory give
a linear least-squares problem. Not every parameter can be found: the stacked regressor has rank r
below its 10 n columns. Gautier's numerical route finds r independent columns by a QR
decomposition with column pivoting, Y P = Q [R1 R2]; the *base parameters*
beta = pi_b + R1^-1 R2 pi_d (pi_b the parameters of the independent columns, pi_d the others)
are what the torques determine, and Y pi = Y_b beta for every pi.

The trajectory matters: a periodic *excitation* (a finite Fourier series per joint, Swevers et
al. 1997), kept inside the joint ranges and speed limits, chosen among candidates for the smallest
condition number of Y_b, makes the estimate well conditioned. With torque noise of standard
deviation sigma, the covariance of the estimate is sigma^2 (Y_b^T Y_b)^-1, estimated from the
residual.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .drives import DriveTrain
from .models import Robot, parameter_values
from .regressor import drive_parameters, numeric_regressor, regressor
from .trajectory import IRB140_LIMITS, Trajectory

IRB140_SPEED_LIMITS = tuple(np.deg2rad([200.0, 200.0, 260.0, 360.0, 360.0, 450.0]))
"""The IRB 140's axis speeds (rad/s, ABB datasheet: 200, 200, 260, 360, 360, 450 deg/s)."""


@dataclass(frozen=True)
class FourierExcitation:
    """q_i(t) = q0_i + sum_l a_il / (w l) sin(w l t) - b_il / (w l) cos(w l t): periodic with
    period 2 pi / w, so that start and end states match and the data can be averaged per period."""

    q0: np.ndarray  # (n,)
    a: np.ndarray  # (n, harmonics)
    b: np.ndarray  # (n, harmonics)
    base_frequency: float  # w, rad/s

    @property
    def period(self) -> float:
        return 2 * np.pi / self.base_frequency

    def evaluate(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, qd, qdd at the times ``t`` (N,), each (n, N)."""
        w, t = self.base_frequency, np.atleast_1d(np.asarray(t, dtype=float))
        harmonic = np.arange(1, self.a.shape[1] + 1)
        angle = w * harmonic[:, None] * t[None, :]  # (harmonics, N)
        sin, cos = np.sin(angle), np.cos(angle)
        scale = (w * harmonic)[:, None]
        q = self.q0[:, None] + self.a @ (sin / scale) - self.b @ (cos / scale)
        return q, self.a @ cos + self.b @ sin, self.a @ (-sin * scale) + self.b @ (cos * scale)

    def sample(self, samples: int) -> Trajectory:
        """One period, ``samples`` points (the last one excluded: it repeats the first)."""
        t = np.linspace(0.0, self.period, samples, endpoint=False)
        return Trajectory(t, *self.evaluate(t))


def random_excitation(n: int, seed: int, harmonics: int = 5, period_s: float = 10.0, limits=IRB140_LIMITS,
                      speed_limits=IRB140_SPEED_LIMITS, margin: float = 0.8) -> FourierExcitation:
    """A random Fourier excitation inside ``margin`` of the joint ranges (about their middles) and
    of the speed limits: random coefficients, then scaled down until both hold."""
    rng = np.random.default_rng(seed)
    limits = np.asarray(limits, dtype=float)[:n]
    q0 = limits.mean(axis=1)
    a, b = rng.uniform(-1, 1, (2, n, harmonics)) / np.arange(1, harmonics + 1)
    excitation = FourierExcitation(q0, a, b, 2 * np.pi / period_s)
    path = excitation.sample(2000)
    half_range = margin * (limits[:, 1] - limits[:, 0]) / 2
    stretch = np.max(np.abs(path.q - q0[:, None]), axis=1) / half_range
    fast = np.max(np.abs(path.qd), axis=1) / (margin * np.asarray(speed_limits, dtype=float)[:n])
    factor = 1.0 / np.maximum(np.maximum(stretch, fast), 1e-12)
    return FourierExcitation(q0, a * factor[:, None], b * factor[:, None], excitation.base_frequency)


def stacked_regressor(robot: Robot, trajectory: Trajectory, drives: DriveTrain | None = None) -> np.ndarray:
    """Y of every sample stacked, sample by sample: shape (n N, p) (p = 10 n, plus 3 n with drives)."""
    Y = numeric_regressor(robot, trajectory.q, trajectory.qd, trajectory.qdd, drives=drives)  # (n, p, N)
    return np.moveaxis(Y, 2, 0).reshape(-1, Y.shape[1])


@dataclass(frozen=True)
class BaseParameters:
    """The independent columns of a stacked regressor and the map from all parameters to the base
    parameters: beta = mapping @ pi (module text)."""

    columns: np.ndarray  # indices into the p parameters, the pi_b
    mapping: np.ndarray  # (r, p)

    @property
    def count(self) -> int:
        return len(self.columns)


def base_parameters(Y: np.ndarray, tolerance: float = 1e-8) -> BaseParameters:
    """Gautier's numerical base parameters of a stacked regressor ``Y`` (QR with column pivoting;
    columns whose pivot is below ``tolerance`` times the largest are dependent)."""
    from scipy.linalg import qr  # SciPy's linear algebra: imported where used, as in simulate

    _, R, order = qr(Y, mode="economic", pivoting=True)
    pivots = np.abs(np.diag(R))
    rank = int(np.sum(pivots > tolerance * pivots[0]))
    R1, R2 = R[:rank, :rank], R[:rank, rank:]
    mapping = np.zeros((rank, Y.shape[1]))
    mapping[:, order[:rank]] = np.eye(rank)
    mapping[:, order[rank:]] = np.linalg.solve(R1, R2)
    return BaseParameters(order[:rank], mapping)


@dataclass(frozen=True)
class Estimate:
    """A least-squares estimate of the base parameters: values, standard errors, the residual's
    standard deviation (N m) and the condition number of the regressor used."""

    values: np.ndarray
    standard_errors: np.ndarray
    residual_sigma: float
    condition_number: float

    def interval(self, z: float = 1.96) -> tuple[np.ndarray, np.ndarray]:
        """The (low, high) confidence bounds, ``z`` standard errors each way (1.96: about 95 %)."""
        return self.values - z * self.standard_errors, self.values + z * self.standard_errors


def estimate(Y: np.ndarray, base: BaseParameters, torques: np.ndarray) -> Estimate:
    """Least squares of ``torques`` (n, N) on the base columns of ``Y`` (n N, p) stacked the same way."""
    Yb = Y[:, base.columns]
    measured = np.asarray(torques, dtype=float).T.reshape(-1)  # sample by sample, like the regressor
    if measured.shape[0] != Yb.shape[0]:
        raise ValueError(f"torques: {measured.shape[0]} values for a regressor of {Yb.shape[0]} rows; "
                         "give one torque per joint and sample, shape (n, N)")
    values, *_ = np.linalg.lstsq(Yb, measured, rcond=None)
    residual = measured - Yb @ values
    dof = max(Yb.shape[0] - Yb.shape[1], 1)
    sigma = float(np.sqrt(residual @ residual / dof))
    covariance = sigma**2 * np.linalg.inv(Yb.T @ Yb)
    return Estimate(values, np.sqrt(np.diag(covariance)), sigma, float(np.linalg.cond(Yb)))


def true_parameters(robot: Robot, drives: DriveTrain | None = None) -> np.ndarray:
    """The robot's own parameters in the regressor's column order (the barycentric 10 per link,
    then the drives' 3 per joint)."""
    values = parameter_values(robot)
    pi = [float(values[p]) for p in regressor(robot).parameters]
    return np.concatenate([pi, drive_parameters(drives)]) if drives is not None else np.array(pi)


def parameter_names(robot: Robot, drives: DriveTrain | None = None) -> list[str]:
    """Names of the regressor's columns: m1, mx1, ..., ZZ6, then Ia1, Fv1, Fc1, ... for the drives
    (reflected rotor inertia, viscous and Coulomb friction, SYMORO's names)."""
    names = [str(p) for p in regressor(robot).parameters]
    if drives is not None:
        names += [f"{name}{joint}" for joint in range(1, drives.dof + 1) for name in ("Ia", "Fv", "Fc")]
    return names


def best_excitation(robot: Robot, candidates: int = 5, samples: int = 200, drives: DriveTrain | None = None,
                    **options) -> tuple[FourierExcitation, float]:
    """The random excitation (seeds 0 .. candidates-1) whose base regressor has the smallest
    condition number, and that number."""
    best = None
    for seed in range(candidates):
        excitation = random_excitation(robot.dof, seed, **options)
        Y = stacked_regressor(robot, excitation.sample(samples), drives)
        base = base_parameters(Y)
        condition = float(np.linalg.cond(Y[:, base.columns]))
        if best is None or condition < best[1]:
            best = (excitation, condition)
    return best


__all__ = ["BaseParameters", "Estimate", "FourierExcitation", "IRB140_SPEED_LIMITS", "base_parameters",
           "best_excitation", "estimate", "parameter_names", "random_excitation", "stacked_regressor", "true_parameters"]
