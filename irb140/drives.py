"""Drive trains (beyond the paper): friction and reflected rotor inertia at each joint.

A joint driven through a gearbox of ratio N by a motor whose rotor has inertia I_m needs, besides
the rigid-body torque of eq. (1), the torque

    tau_drive,i = N_i^2 I_m,i qdd_i + F_v,i qd_i + F_c,i tanh(qd_i / v_s)

(reflected rotor inertia, viscous and Coulomb friction). Coulomb friction is F_c sign(qd); the
smooth tanh with velocity scale v_s (default 0.01 rad/s) replaces the sign so that forward dynamics
stays integrable, and equals it to within 1e-8 beyond |qd| = 0.1 rad/s at that scale. All four
per-joint parameters enter the torque linearly, so identification treats them as parameters
too (:func:`irb140.regressor.numeric_regressor` with ``drives=``), as SYMORO and SymPyBotics do.

So tau = (M(q) + diag(N^2 I_m)) qdd + C(q, qd) qd + G(q) + F(qd): :func:`with_drives` adds the
two terms to a model's numeric functions; :func:`irb140.rnea.rnea` takes ``drives=`` too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Sequence

import numpy as np
import sympy as sp

from .kinematics import check_joint_array
from .robot import check_real, whole_number


def drive_number(value: Any, where: str, positive: bool) -> float:
    """A drive parameter checked: a real, finite number, >= 0 or non-zero.

    Parameters
    ----------
    value : any
        The parameter.
    where : str
        The field named in the error.
    positive : bool
        True for friction and inertia (>= 0), False for a gear ratio (non-zero).

    Returns
    -------
    float

    Raises
    ------
    ValueError
        Naming ``where``, for text, None, booleans, NaN, infinity or a value out of range.

    Examples
    --------
    >>> drive_number(2, "viscous", positive=True)
    2.0
    """
    number = float(check_real(value, where))
    if not math.isfinite(number) or (number < 0 if positive else number == 0):
        need = "a finite value >= 0" if positive else "a finite non-zero ratio"
        raise ValueError(f"{where}: {number} is not {need}")
    return number


@dataclass(frozen=True)
class Drive:
    """One joint's drive, validated on construction (beyond the paper).

    Parameters
    ----------
    viscous : float
        Viscous friction F_v (N m s/rad, >= 0).
    coulomb : float
        Coulomb friction F_c (N m, >= 0).
    gear_ratio : float
        Gear ratio N (non-zero).
    rotor_inertia : float
        The rotor's inertia I_m on the motor side (kg m^2, >= 0); the joint sees N^2 I_m.

    Examples
    --------
    >>> Drive(viscous=1.0, gear_ratio=100).gear_ratio
    100.0
    """

    viscous: float = 0.0
    coulomb: float = 0.0
    gear_ratio: float = 1.0
    rotor_inertia: float = 0.0

    def __post_init__(self):
        for name in ("viscous", "coulomb", "gear_ratio", "rotor_inertia"):
            object.__setattr__(self, name, drive_number(getattr(self, name), f"drives {name}", name != "gear_ratio"))
        if not math.isfinite(self.reflected_inertia):
            raise ValueError(f"drives gear_ratio: {self.gear_ratio:g}^2 x rotor_inertia {self.rotor_inertia:g} is "
                             "not a finite number; give a real gearbox's ratio (tens to a few hundred)")

    @property
    def reflected_inertia(self) -> float:
        """N^2 I_m: the rotor's inertia as the joint feels it (kg m^2)."""
        return self.gear_ratio * self.gear_ratio * self.rotor_inertia  # no OverflowError, unlike **


@dataclass(frozen=True)
class DriveTrain:
    """The drives of every joint, and the velocity scale of the smooth Coulomb term.

    Parameters
    ----------
    drives : tuple of Drive
        One per joint.
    coulomb_scale : float
        v_s in F_c tanh(qd / v_s) (rad/s, > 0).

    Examples
    --------
    >>> train = DriveTrain((Drive(viscous=0.5), Drive()))
    >>> train.friction([2.0, 1.0]).tolist()
    [1.0, 0.0]
    """

    drives: tuple[Drive, ...]
    coulomb_scale: float = 0.01

    def __post_init__(self):
        if isinstance(self.drives, (str, bytes)) or not all(isinstance(d, Drive) for d in self.drives):
            raise ValueError("drives: expected a sequence of Drive values (or use drive_train(dof, ...))")
        if len(self.drives) == 0:
            raise ValueError("drives: a drive train needs at least one drive")
        object.__setattr__(self, "drives", tuple(self.drives))
        scale = drive_number(self.coulomb_scale, "drives coulomb_scale", True)
        if scale == 0:
            raise ValueError("drives coulomb_scale: 0 rad/s; the smooth Coulomb term needs a positive velocity scale "
                             "(default 0.01 rad/s)")
        object.__setattr__(self, "coulomb_scale", scale)

    @property
    def dof(self) -> int:
        return len(self.drives)

    def reflected_inertia(self) -> np.ndarray:
        """N_i^2 I_m,i per joint, shape (n,)."""
        return np.array([drive.reflected_inertia for drive in self.drives])

    def friction(self, qd) -> np.ndarray:
        """F(qd) = F_v qd + F_c tanh(qd / v_s), shape of ``qd`` ((n,) or (n, N))."""
        qd = check_joint_array(qd, self.dof, "qd")
        viscous, coulomb = (np.array([getattr(d, name) for d in self.drives]) for name in ("viscous", "coulomb"))
        shape = (-1,) + (1,) * (qd.ndim - 1)
        return friction_law(viscous.reshape(shape), coulomb.reshape(shape), qd, self.coulomb_scale)

    def torques(self, qd, qdd) -> np.ndarray:
        """The drive torques N^2 I_m qdd + F(qd) (module text)."""
        qdd = check_joint_array(qdd, self.dof, "qdd")
        return self.reflected_inertia().reshape((-1,) + (1,) * (qdd.ndim - 1)) * qdd + self.friction(qd)


def check_drive_train(drives: Any, dof: int, what: str = "model") -> "DriveTrain":
    """A drive train checked against a model's joint count.

    Parameters
    ----------
    drives : any
        What the caller gave.
    dof : int
        The model's number of joints.
    what : str
        What the drives are for, named in the error.

    Returns
    -------
    DriveTrain
        ``drives`` itself.

    Raises
    ------
    ValueError
        When ``drives`` is not a :class:`DriveTrain` or has another number of drives.

    Examples
    --------
    >>> check_drive_train(drive_train(2), 2).coulomb_scale
    0.01
    """
    if not isinstance(drives, DriveTrain):
        raise ValueError(f"drives: expected a DriveTrain (irb140.drives.drive_train(dof, ...)), got "
                         f"{type(drives).__name__}")
    if drives.dof != dof:
        raise ValueError(f"drives: {drives.dof} drives for a {dof}-joint {what}; give one per joint")
    return drives


def drive_train(dof: int, viscous: Any = 0.0, coulomb: Any = 0.0, gear_ratio: Any = 1.0, rotor_inertia: Any = 0.0,
                coulomb_scale: float = 0.01) -> DriveTrain:
    """A validated :class:`DriveTrain` for ``dof`` joints.

    Each parameter is one number for every joint or one per joint.

    Parameters
    ----------
    dof : int
        The number of joints.
    viscous, coulomb : number or sequence
        Friction F_v (N m s/rad) and F_c (N m), >= 0.
    gear_ratio : number or sequence
        N, non-zero.
    rotor_inertia : number or sequence
        I_m on the motor side (kg m^2), >= 0.
    coulomb_scale : float
        v_s of the smooth Coulomb term (rad/s).

    Returns
    -------
    DriveTrain

    Raises
    ------
    ValueError
        Naming the joint and the field of a bad value, or a list of the wrong length.

    Examples
    --------
    >>> drives = drive_train(2, viscous=[0.5, 0.2], gear_ratio=100, rotor_inertia=1e-4)
    >>> drives.reflected_inertia().tolist(), drives.friction([1.0, 0.0]).round(3).tolist()
    ([1.0, 1.0], [0.5, 0.0])
    """
    whole_number(dof, "dof", of=" of joints")

    def per_joint(name, values, positive):
        if isinstance(values, (str, bytes)) or np.ndim(values) == 0:
            items = [values] * dof
        else:
            items = list(values)
        if len(items) != dof:
            raise ValueError(f"drives {name}: expected 1 or {dof} values, got {len(items)}")
        return [drive_number(value, f"drives {name}, joint {joint}", positive) for joint, value in enumerate(items, 1)]

    columns = [per_joint("viscous", viscous, True), per_joint("coulomb", coulomb, True),
               per_joint("gear_ratio", gear_ratio, False), per_joint("rotor_inertia", rotor_inertia, True)]
    drives = []
    for joint, values in enumerate(zip(*columns), start=1):
        try:
            drives.append(Drive(*values))
        except ValueError as error:
            raise ValueError(str(error).replace("drives gear_ratio:", f"drives gear_ratio, joint {joint}:")) from None
    return DriveTrain(tuple(drives), coulomb_scale)


@dataclass(frozen=True)
class DrivenDynamics:
    """A model's numeric functions with a drive train.

    M(q) + diag(N^2 I_m), the same C qd and G, the friction F(qd), and tau(q, qd, qdd) with the
    drive torques added. Accepted wherever the model's own numeric functions are (simulation,
    energies). Build it with :func:`with_drives`.

    Parameters
    ----------
    arm : NumericDynamics
        The rigid-body functions.
    drives : DriveTrain
        One drive per joint.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.derivation import derive
    >>> driven = with_drives(derive(planar_2link()).numeric(), drive_train(2, viscous=0.5))
    >>> driven.F(np.array([1.0, 0.0])).tolist()
    [0.5, 0.0]
    """

    arm: Any
    drives: DriveTrain

    @property
    def dof(self) -> int:
        return self.arm.dof

    def M(self, q):
        M = self.arm.M(q)
        extra = np.diag(self.drives.reflected_inertia())
        return M + (extra if M.ndim == 2 else extra[:, :, None])

    def Cqd(self, q, qd):
        return self.arm.Cqd(q, qd)

    def G(self, q):
        return self.arm.G(q)

    def F(self, qd):
        return self.drives.friction(qd)

    def tau(self, q, qd, qdd):
        return self.arm.tau(q, qd, qdd) + self.drives.torques(qd, qdd)

    @cached_property
    def packed_drives(self) -> np.ndarray:
        """(N^2 I_m, F_v, F_c per joint, then v_s): what the compiled driven forward dynamics reads."""
        columns = [self.drives.reflected_inertia()] + [np.array([getattr(d, name) for d in self.drives.drives])
                                                        for name in ("viscous", "coulomb")]
        return np.concatenate(columns + [[self.drives.coulomb_scale]])

    def _compiled(self, name: str, *arrays):
        """The arm's compiled driven ``name`` on one state, or None (no C backend, or a bad input)."""
        single = getattr(self.arm, "single", {}).get(name)
        if single is not None:
            return single(*arrays[:3], self.packed_drives, *arrays[3:])
        function = getattr(self.arm, "functions", {}).get(name)
        if function is not None and all(type(a) is np.ndarray and a.shape == (self.dof,) and a.dtype == np.float64
                                        for a in arrays[:3]):
            return function(*arrays[:3], self.packed_drives, *(float(x) for x in arrays[3:]))
        return None

    def accel(self, q, qd, tau):
        """Forward dynamics of one state with the drives, qdd = (M + diag(N^2 I_m))^-1 (tau - C qd - G - F(qd)):
        one compiled call with the C backend, else NumPy's solve."""
        out = self._compiled("accel_driven", q, qd, tau)
        if out is not None:
            return out
        q, qd, tau = (check_joint_array(a, self.dof, label) for a, label in ((q, "q"), (qd, "qd"), (tau, "tau")))
        if not (q.shape == qd.shape == tau.shape == (self.dof,)):
            raise ValueError(f"q, qd, tau: one state each, shape ({self.dof},); got {q.shape}, {qd.shape}, {tau.shape}")
        return solve_accel(self.M(q), tau - self.Cqd(q, qd) - self.G(q) - self.F(qd), q)

    def rk4_step(self, q, qd, tau, step: float):
        """One Runge-Kutta step with the drives and the torque held, as
        :meth:`irb140.codegen.NumericDynamics.rk4_step`: the new (q, qd), or None without a compiled one."""
        out = self._compiled("rk4_driven", q, qd, tau, step)
        return None if out is None else (out[:self.dof], out[self.dof:])


def solve_accel(mass, rhs, q) -> np.ndarray:
    """Forward dynamics of one state, qdd = M(q)^-1 (tau - C qd - G [- F]), by NumPy's solve, with a
    clear error where there is none: M(q) singular, or a right-hand side so large (|tau| near 1e308)
    that qdd leaves the finite numbers. Every backend's checked route ends here, so each says the same.

    Parameters
    ----------
    mass : (n, n) array
        M(q), with the drives' reflected inertia where there are drives.
    rhs : (n,) array
        tau - C(q, qd) qd - G(q) [- F(qd)].
    q : (n,) array
        The state, named in the errors.

    Returns
    -------
    (n,) array

    Raises
    ------
    ValueError
        Naming M(q) (not positive definite) or tau (an acceleration beyond the finite numbers).

    Examples
    --------
    >>> solve_accel(np.diag([2.0, 4.0]), np.array([1.0, 1.0]), np.zeros(2)).tolist()
    [0.5, 0.25]
    >>> solve_accel(np.diag([1e-10, 1.0]), np.array([1e308, 0.0]), np.zeros(2))
    Traceback (most recent call last):
    ...
    ValueError: tau: the acceleration it gives at q = [0.0, 0.0] overflows the finite numbers (largest |tau - C qd - G| 1e+308); give torques a drive can exert
    """
    try:
        qdd = np.linalg.solve(mass, rhs)
    except np.linalg.LinAlgError:
        raise ValueError(f"M(q) is not positive definite at q = {q.round(4).tolist()}: no forward dynamics "
                         "(a massless link needs rotor inertia, irb140.drives)") from None
    if not np.all(np.isfinite(qdd)):
        raise ValueError(f"tau: the acceleration it gives at q = {q.round(4).tolist()} overflows the finite numbers "
                         f"(largest |tau - C qd - G| {np.max(np.abs(rhs)):.3g}); give torques a drive can exert")
    return qdd


def with_drives(numeric, drives: DriveTrain) -> DrivenDynamics:
    """A model's numeric functions with a drive train added.

    Parameters
    ----------
    numeric : NumericDynamics
        A model's :meth:`~irb140.dynamics_model.DynamicsModel.numeric` functions.
    drives : DriveTrain
        One drive per joint.

    Returns
    -------
    DrivenDynamics

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.derivation import derive
    >>> driven = with_drives(derive(planar_2link()).numeric(), drive_train(2, rotor_inertia=0.01))
    >>> (driven.M(np.zeros(2)) - driven.arm.M(np.zeros(2))).round(3).tolist()
    [[0.01, 0.0], [0.0, 0.01]]
    """
    return DrivenDynamics(numeric, check_drive_train(drives, numeric.dof))


DRIVE_NAMES = ("Ia", "Fv", "Fc")


def drive_symbols(joint: int) -> tuple[sp.Symbol, ...]:
    """The symbols of one joint's drive parameters, as the regressor's columns name them.

    Parameters
    ----------
    joint : int
        The joint, counted from 1.

    Returns
    -------
    tuple of sympy.Symbol
        Ia (N^2 I_m), Fv (F_v), Fc (F_c).

    Examples
    --------
    >>> drive_symbols(2)
    (Ia2, Fv2, Fc2)
    """
    return tuple(sp.Symbol(f"{name}{joint}", real=True) for name in DRIVE_NAMES)


def friction_features(qd, scale, tanh=np.tanh) -> tuple:
    """What the friction law multiplies F_v and F_c by: (qd, tanh(qd / v_s)).

    The one statement of the law in the package.

    Parameters
    ----------
    qd : number, array or sympy.Expr
        Joint velocity (rad/s).
    scale : float
        v_s (rad/s).
    tanh : callable
        ``np.tanh`` for numbers, ``sp.tanh`` for symbols.

    Returns
    -------
    tuple

    Examples
    --------
    >>> qd = sp.Symbol("qd1")
    >>> friction_features(qd, sp.Rational(1, 100), sp.tanh)
    (qd1, tanh(100*qd1))
    """
    return qd, tanh(qd / scale)


def friction_law(viscous, coulomb, qd, scale, tanh=np.tanh):
    """F(qd) = F_v qd + F_c tanh(qd / v_s) (module text), on numbers or symbols.

    Parameters
    ----------
    viscous, coulomb : number or sympy.Expr
        F_v (N m s/rad) and F_c (N m).
    qd : number, array or sympy.Expr
        Joint velocity (rad/s).
    scale : float
        v_s (rad/s).
    tanh : callable
        ``np.tanh`` for numbers, ``sp.tanh`` for symbols.

    Returns
    -------
    number, array or sympy.Expr
        The friction torque (N m).

    Examples
    --------
    >>> float(friction_law(0.5, 2.0, 1.0, 0.01))
    2.5
    """
    smooth, sign = friction_features(qd, scale, tanh)
    return viscous * smooth + coulomb * sign


def friction_columns(drives_scale: float, qd, qdd, tanh=np.tanh) -> Sequence:
    """The regressor columns of one joint's drive parameters (N^2 I_m, F_v, F_c).

    Parameters
    ----------
    drives_scale : float
        v_s of the smooth Coulomb term (rad/s).
    qd, qdd : number, array or sympy.Expr
        The joint's velocity and acceleration.
    tanh : callable
        ``np.tanh`` for numbers, ``sp.tanh`` for symbols.

    Returns
    -------
    tuple
        (qdd, qd, tanh(qd / v_s)).

    Examples
    --------
    >>> [float(x) for x in friction_columns(0.01, 1.0, 2.0)]
    [2.0, 1.0, 1.0]
    """
    return (qdd, *friction_features(qd, drives_scale, tanh))


__all__ = ["DRIVE_NAMES", "Drive", "DriveTrain", "DrivenDynamics", "check_drive_train", "drive_number", "drive_symbols",
           "drive_train", "friction_columns", "friction_features", "friction_law", "solve_accel", "with_drives"]
