"""The checkers of lesson 06 (power and energy).

Each returns a :class:`irb140.exercises.feedback.Feedback`; see that module for the rules every
checker follows.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..simulate import inverse_dynamics
from ..trajectory import Trajectory
from .feedback import call_student, checked_array, compare, Feedback, own, run_check, Wrong
from .graded import Exercise


def _sample_motion(rng: np.random.Generator | None = None):
    """Torques and rates of a few joints along a time grid: the lesson's (3 joints, 201 samples over
    2 s), or drawn (2 to 7 joints, another grid) for grading's hidden test."""
    joints, samples, duration = 3, 201, 2.0
    if rng is None:
        rng = np.random.default_rng(6)
    else:
        joints, samples, duration = int(rng.integers(2, 8)), int(rng.integers(50, 400)), float(rng.uniform(0.5, 5))
    t = np.linspace(0.0, duration, samples)
    tau = np.array([a * np.sin(w * t + p) for a, w, p in rng.uniform(0.5, 3.0, (joints, 3))]) * 20
    qd = np.array([a * np.cos(w * t + p) for a, w, p in rng.uniform(0.5, 3.0, (joints, 3))])
    return t, tau, qd


def check_power(joint_power: Callable | None, rng: np.random.Generator | None = None) -> Feedback:
    """Lesson 06: ``joint_power(tau, qd)`` -> (P per joint (n, N), total P (N,)), P_i = tau_i qd_i, W.

    Parameters
    ----------
    joint_power : callable or None
        The student's function.
    rng : numpy.random.Generator, optional
        Draw the joints and the time grid from it instead (grading's hidden test).

    Returns
    -------
    Feedback
        ``status`` ``"not done"`` while the stub is unfilled, ``"correct"`` with the largest
        difference measured and the tolerance, or ``"not yet right"`` naming what is off.

    Examples
    --------
    >>> print(check_power(lambda tau, qd: (tau * qd, (tau * qd).sum(axis=0))))
    [correct] joint and total power: per joint and total agree; largest difference 0.0e+00 W (tolerance 1e-09 W)
    """
    exercise = "joint and total power"
    t, tau, qd = _sample_motion(rng)

    def body():
        answer = call_student(joint_power, tau, qd, forbidden=own("simulate"))
        if not isinstance(answer, (tuple, list)) or len(answer) != 2:
            raise Wrong("return two arrays: (power per joint, total power)")
        per_joint = checked_array(answer[0], tau.shape, "the power per joint")
        total = checked_array(answer[1], t.shape, "the total power")
        result = compare(exercise, per_joint, tau * qd, 1e-9, lambda i: f"P of joint {i[0] + 1} at t = {t[i[1]]:.2f} s",
                          " W", {"|tau| |qd| (power has a sign: negative when the load drives the joint)":
                                 np.abs(tau * qd)})
        if not result.passed:
            return result
        return compare(exercise, total, (tau * qd).sum(axis=0), 1e-9, lambda i: f"the total power at t = {t[i[0]]:.2f} s",
                        " W", {"summing |P_i| (the total may be negative: energy flowing back)":
                               np.abs(tau * qd).sum(axis=0)}, "per joint and total agree; ")
    return run_check(exercise, "A joint's power is its torque times its rate; the total adds the joints (which "
                          "axis of the arrays is that?).", body)


def check_energy(energies: Callable | None, rng: np.random.Generator | None = None) -> Feedback:
    """Lesson 06: ``energies(t, power)`` -> (net energy (N,), drawn energy (N,)), both cumulative
    from 0 J by the trapezoidal rule: net = integral of the total power; drawn = integral of the sum
    of each joint's positive power (a drive cannot recover energy).

    Parameters
    ----------
    energies : callable or None
        The student's function.
    rng : numpy.random.Generator, optional
        Draw the joints and the time grid from it instead (grading's hidden test).

    Returns
    -------
    Feedback
        ``status`` ``"not done"`` while the stub is unfilled, ``"correct"`` with the largest
        difference measured and the tolerance, or ``"not yet right"`` naming what is off.

    Examples
    --------
    >>> check_energy(None).status
    'not done'
    """
    exercise = "net and drawn energy"
    t, tau, qd = _sample_motion(rng)
    power = tau * qd
    zeros = np.zeros((tau.shape[0], t.size))
    reference = inverse_dynamics(_Power(tau), Trajectory(t, zeros, qd, zeros))

    def body():
        answer = call_student(energies, t, power, forbidden=own("simulate"))
        if not isinstance(answer, (tuple, list)) or len(answer) != 2:
            raise Wrong("return two arrays: (net energy, drawn energy)")
        net, drawn = checked_array(answer[0], t.shape, "the net energy"), checked_array(answer[1], t.shape, "the drawn energy")
        dt = t[1] - t[0]
        result = compare(exercise, net, reference.net_energy, 1e-6, lambda i: f"the net energy at t = {t[i[0]]:.2f} s",
                          " J", {"a plain cumulative sum of P without dt": np.cumsum(power.sum(axis=0)),
                                 "the drawn energy in place of the net": reference.drawn_energy})
        if not result.passed:
            return result
        clipped_total = np.concatenate([[0.0], np.cumsum((np.clip(power.sum(axis=0), 0, None)[1:]
                                                          + np.clip(power.sum(axis=0), 0, None)[:-1]) / 2 * dt)])
        return compare(exercise, drawn, reference.drawn_energy, 1e-6,
                        lambda i: f"the drawn energy at t = {t[i[0]]:.2f} s", " J",
                        {"clipping the total power instead of each joint's (one joint's braking would then pay "
                         "for another's driving)": clipped_total,
                         "the net energy in place of the drawn": reference.net_energy},
                        f"final net {reference.net_energy[-1]:.2f} J, drawn {reference.drawn_energy[-1]:.2f} J; ")
    return run_check(exercise, "Integrate over time with the trapezoidal rule (scipy.integrate.cumulative_trapezoid, initial=0); for the "
                          "drawn energy keep only each joint's positive power.", body)


@dataclass(frozen=True)
class _Power:
    """Numeric dynamics whose torque is a given array (to reuse inverse_dynamics' integration)."""

    torque: np.ndarray

    @property
    def dof(self) -> int:
        return self.torque.shape[0]

    def tau(self, q, qd, qdd):
        return self.torque

EXERCISES = (
    Exercise("power", 1, ("joint_power",), forbidden=own("simulate"),
             hidden="2 to 7 joints' torques and rates on a drawn time grid",
             check=lambda answers, inputs, rng: check_power(answers.get("joint_power"), rng=rng)),
    Exercise("energy", 2, ("energies",), forbidden=own("simulate"),
             hidden="2 to 7 joints' power on a drawn time grid",
             check=lambda answers, inputs, rng: check_energy(answers.get("energies"), rng=rng)),
)
"""The checked exercises of lesson 06, as grading runs them (:class:`irb140.exercises.graded.Exercise`)."""

__all__ = ["EXERCISES", "check_power", "check_energy"]
