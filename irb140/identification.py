"""Parameter identification (beyond the paper): excite the arm, stack the regressor, estimate the
base parameters by least squares, and say how sure the estimate is.

Because tau = Y(q, qd, qdd) pi (:mod:`irb140.regressor`), torques measured along a trajectory give
a linear least-squares problem. Not every parameter can be found: the stacked regressor has rank r
below its 10 n columns. Gautier's numerical route finds r independent columns by a QR
decomposition with column pivoting, Y P = Q [R1 R2]; the *base parameters*
beta = pi_b + R1^-1 R2 pi_d (pi_b the parameters of the independent columns, pi_d the others)
are what the torques determine, and Y pi = Y_b beta for every pi.

Least squares gives base parameters, not a body: nothing stops the standard parameters behind
them from describing a link of negative mass or an impossible inertia. A *physically consistent*
estimate (:func:`consistent_estimate`) fits all 10 n parameters with every link's pseudo-inertia
J = [[Sigma, h], [h^T, m]] (Sigma = tr(I)/2 E - I, about the link frame's origin) positive
definite — the condition for a real mass distribution (Wensing, Kim & Slotine 2017) — written as
J = U U^T with U upper triangular and log-diagonal (the log-Cholesky parametrisation of Rucker &
Wensing 2022), and the drive parameters as exponentials (>= 0). The torques fix only the base
combinations; a small pull towards a prior (a nominal, e.g. CAD, model) picks the rest.

The trajectory matters: a periodic *excitation* (a finite Fourier series per joint, Swevers et
al. 1997), kept inside the joint ranges and speed limits, chosen among candidates for the smallest
condition number of Y_b, makes the estimate well conditioned. With torque noise of standard
deviation sigma, the covariance of the estimate is sigma^2 (Y_b^T Y_b)^-1, estimated from the
residual.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .drives import drive_symbols, DriveTrain
from .robot import check_real, INERTIAL_NAMES, parameter_values, Robot, whole_number
from .regressor import drive_parameters, numeric_regressor, regressor
from .arms import IRB140_LIMITS, IRB140_SPEED_LIMITS
from .trajectory import Trajectory


@dataclass(frozen=True)
class FourierExcitation:
    """A periodic excitation: q_i(t) = q0_i + sum_l a_il / (w l) sin(w l t) - b_il / (w l) cos(w l t).

    Periodic with period 2 pi / w, so that start and end states match and the data can be
    averaged per period (Swevers' finite Fourier series).

    Parameters
    ----------
    q0 : numpy.ndarray
        Offsets (rad), shape (n,).
    a, b : numpy.ndarray
        Coefficients (rad/s), shape (n, harmonics).
    base_frequency : float
        w (rad/s).

    Examples
    --------
    >>> excitation = random_excitation(2, seed=0, limits=[(-1, 1), (-1, 1)], speed_limits=[2, 2])
    >>> q, qd, qdd = excitation.evaluate([0.0, excitation.period])
    >>> bool(np.allclose(q[:, 0], q[:, 1]))
    True
    """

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
    """A random Fourier excitation inside ``margin`` of the joint ranges and of the speed limits.

    Random coefficients, then scaled down about the ranges' middles until both hold.

    Parameters
    ----------
    n : int
        The number of joints.
    seed : int
        The random seed.
    harmonics : int
        Harmonics per joint.
    period_s : float
        The period (s).
    limits : sequence of (low, high)
        One range per joint (rad); the IRB 140's by default: give your own for another arm.
    speed_limits : sequence
        One speed limit per joint (rad/s).
    margin : float
        The fraction (0 < margin <= 1) of the ranges and speeds used.

    Returns
    -------
    FourierExcitation

    Examples
    --------
    >>> excitation = random_excitation(2, seed=0, limits=[(-1, 1), (-1, 1)], speed_limits=[2, 2])
    >>> q, qd, _ = excitation.evaluate(np.linspace(0, excitation.period, 200))
    >>> bool(np.abs(q).max() <= 0.8 + 1e-5 and np.abs(qd).max() <= 1.6)
    True
    """
    whole_number(n, "n", of=" of joints")
    whole_number(harmonics, "harmonics")
    period_s = _positive(period_s, "period_s", "seconds")
    margin = _positive(margin, "margin", "of the ranges")
    if margin > 1:
        raise ValueError(f"margin: {margin} would leave the joint ranges; give 0 < margin <= 1")
    limits = _finite(limits, "limits")
    speed_limits = _finite(speed_limits, "speed_limits")
    if limits.ndim != 2 or limits.shape[1] != 2 or limits.shape[0] < n:
        raise ValueError(f"limits: {limits.shape[0] if limits.ndim else 0} joint ranges for {n} joints; give a "
                         f"(low, high) row per joint, e.g. limits=[(-3.14, 3.14)] * {n}")
    if speed_limits.ndim != 1 or speed_limits.shape[0] < n or np.any(speed_limits[:n] <= 0):
        raise ValueError(f"speed_limits: need {n} positive speeds (rad/s), one per joint; got {speed_limits.tolist()}")
    limits = limits[:n]
    if np.any(limits[:, 1] <= limits[:, 0]):
        raise ValueError(f"limits: each range needs low < high; got {limits.tolist()}")
    rng = np.random.default_rng(seed)
    q0 = limits.mean(axis=1)
    a, b = rng.uniform(-1, 1, (2, n, harmonics)) / np.arange(1, harmonics + 1)
    excitation = FourierExcitation(q0, a, b, 2 * np.pi / period_s)
    path = excitation.sample(2000)
    half_range = margin * (limits[:, 1] - limits[:, 0]) / 2
    stretch = np.max(np.abs(path.q - q0[:, None]), axis=1) / half_range
    fast = np.max(np.abs(path.qd), axis=1) / (margin * speed_limits[:n])
    factor = 1.0 / np.maximum(np.maximum(stretch, fast), 1e-12)
    return FourierExcitation(q0, a * factor[:, None], b * factor[:, None], excitation.base_frequency)


def _positive(value, name: str, unit: str) -> float:
    check_real(value, name)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name}: {value} is not a positive finite number ({unit})")
    return float(value)


def _finite(values, name: str, ndim: int | None = None) -> np.ndarray:
    """``values`` as a float array of real, finite numbers (``ndim`` dimensions when given)."""
    try:
        raw = np.asarray(values)
    except ValueError as error:  # ragged nesting
        raise ValueError(f"{name}: not an array of numbers ({error})") from None
    if raw.dtype.kind not in "iuf" and not (raw.dtype.kind == "O" and raw.size and all(
            isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool) for x in raw.flat)):
        raise ValueError(f"{name}: expected real numbers, got an array of {raw.dtype} values")
    array = raw.astype(float)
    if ndim is not None and array.ndim != ndim:
        raise ValueError(f"{name}: expected a {ndim}-dimensional array, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        bad = int(np.sum(~np.isfinite(array)))
        raise ValueError(f"{name}: {bad} value(s) are NaN or infinite; give finite numbers (remove or repair bad samples)")
    return array


def _regressor_matrix(Y) -> np.ndarray:
    Y = _finite(Y, "Y", ndim=2)
    if Y.shape[0] == 0 or Y.shape[1] == 0:
        raise ValueError(f"Y: an empty regressor (shape {Y.shape}); stack it over a trajectory first "
                         "(stacked_regressor)")
    return Y


def _joints_of(parameters: int) -> set[int]:
    """The joint counts a regressor of ``parameters`` columns can have: 10 per link, 13 with drives."""
    return {parameters // k for k in (10, 13) if parameters % k == 0}


def _measured(torques, Y: np.ndarray) -> np.ndarray:
    """Torques of shape (n, N) flattened sample by sample, as :func:`stacked_regressor` stacks Y
    ((n N) x p); the exact shape is required: a transposed or flattened array would silently
    pair each torque with another joint's row."""
    torques = _finite(torques, "torques")
    joints = _joints_of(Y.shape[1])
    samples = {Y.shape[0] // n for n in joints if Y.shape[0] % n == 0}
    if torques.ndim != 2 or torques.shape[0] not in joints or torques.shape[0] * torques.shape[1] != Y.shape[0]:
        expected = " or ".join(f"({n}, {Y.shape[0] // n})" for n in sorted(joints) if Y.shape[0] % n == 0)
        raise ValueError(f"torques: shape {torques.shape}, but this regressor ({Y.shape[0]} rows, {Y.shape[1]} "
                         f"parameters) needs {expected or 'one torque per row of Y'}: one row per joint, samples "
                         "along the second axis" + (" (it looks transposed)" if torques.ndim == 2 and
                                                     torques.shape[1] in joints and torques.shape[0] in samples else ""))
    return torques.T.reshape(-1)


def stacked_regressor(robot: Robot, trajectory: Trajectory, drives: DriveTrain | None = None) -> np.ndarray:
    """The regressor Y of every sample, stacked sample by sample: tau = Y pi.

    Parameters
    ----------
    robot : Robot
        The arm.
    trajectory : Trajectory
        Joint positions, velocities and accelerations (n, N) each.
    drives : DriveTrain, optional
        Add the drives' 3 columns per joint.

    Returns
    -------
    numpy.ndarray
        Shape (n N, p), p = 10 n (plus 3 n with drives).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> data = random_excitation(2, seed=0, limits=[(-1, 1), (-1, 1)], speed_limits=[2, 2]).sample(50)
    >>> stacked_regressor(planar_2link(), data).shape
    (100, 20)
    """
    Y = numeric_regressor(robot, trajectory.q, trajectory.qd, trajectory.qdd, drives=drives)  # (n, p, N)
    return np.moveaxis(Y, 2, 0).reshape(-1, Y.shape[1])


@dataclass(frozen=True)
class BaseParameters:
    """The independent columns of a stacked regressor and the map from all parameters to the base
    parameters: beta = mapping @ pi (module text).

    Parameters
    ----------
    columns : numpy.ndarray
        Indices of the independent columns of Y.
    mapping : numpy.ndarray
        (base parameters, all parameters).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> robot = planar_2link()
    >>> data = random_excitation(2, seed=0, limits=[(-1, 1), (-1, 1)], speed_limits=[2, 2]).sample(50)
    >>> Y = stacked_regressor(robot, data)
    >>> base = base_parameters(Y)
    >>> len(base.columns), base.mapping.shape
    (6, (6, 20))
    """

    columns: np.ndarray  # indices into the p parameters, the pi_b
    mapping: np.ndarray  # (r, p)

    @property
    def count(self) -> int:
        return len(self.columns)


def base_parameters(Y: np.ndarray, tolerance: float = 1e-8) -> BaseParameters:
    """Gautier's numerical base parameters of a stacked regressor.

    QR with column pivoting; columns whose pivot is below ``tolerance`` times the largest are
    dependent on the others.

    Parameters
    ----------
    Y : numpy.ndarray
        The stacked regressor (n N, p), from :func:`stacked_regressor`.
    tolerance : float
        The relative pivot size below which a column is dependent, in (0, 1).

    Returns
    -------
    BaseParameters

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> robot = planar_2link()
    >>> data = random_excitation(2, seed=0, limits=[(-1, 1), (-1, 1)], speed_limits=[2, 2]).sample(50)
    >>> Y = stacked_regressor(robot, data)
    >>> sorted(base_parameters(Y).columns.tolist())
    [1, 2, 9, 10, 11, 12]
    """
    from scipy.linalg import qr  # SciPy's linear algebra: imported where used, as in simulate

    check_real(tolerance, "tolerance")
    if not 0 < tolerance < 1:  # 0 keeps rounding noise as parameters, 1 or more keeps none
        raise ValueError(f"tolerance: {tolerance!r} must lie in (0, 1), a relative pivot size such as 1e-8")
    Y = _regressor_matrix(Y)
    _, R, order = qr(Y, mode="economic", pivoting=True)
    pivots = np.abs(np.diag(R))
    if pivots[0] == 0:
        raise ValueError("Y: every entry is zero, so no parameter can be identified; excite the joints "
                         "(best_excitation) before stacking")
    rank = int(np.sum(pivots > tolerance * pivots[0]))
    R1, R2 = R[:rank, :rank], R[:rank, rank:]
    mapping = np.zeros((rank, Y.shape[1]))
    mapping[:, order[:rank]] = np.eye(rank)
    mapping[:, order[rank:]] = np.linalg.solve(R1, R2)
    return BaseParameters(order[:rank], mapping)


def base_parameter_names(base: BaseParameters, names: Sequence[str], digits: int = 4) -> list[str]:
    """Each base parameter written as the combination of parameters it is, beta = mapping @ pi.

    A base parameter is named by its column's parameter only when it is that parameter alone
    (a friction, say); otherwise its name is the whole combination, the column's own parameter
    first: ``mx2 + 0.36 m2 + 0.36 m3 + ...`` for the IRB 140's second link, whose mass moment is
    seen only together with the masses the upper arm carries (Khalil & Dombre, ch. 9: the base
    inertial parameters by regrouping; the columns and their combinations here are Gautier's
    numerical route, 1990, :func:`base_parameters`).

    Parameters
    ----------
    base : BaseParameters
        From :func:`base_parameters`.
    names : sequence of str
        The parameters' names (:func:`parameter_names`).
    digits : int
        Significant digits of the coefficients.

    Returns
    -------
    list of str
        One per base parameter, in the order of ``base.columns``.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> robot = planar_2link()
    >>> data = random_excitation(2, seed=0, limits=[(-1, 1), (-1, 1)], speed_limits=[2, 2]).sample(50)
    >>> base = base_parameters(stacked_regressor(robot, data))
    >>> base_parameter_names(base, parameter_names(robot))  # links of 1 m: coefficients of 1 (m, m^2)
    ['m2 - ZZ2', 'my2', 'mx2 + ZZ2', 'my1', 'mx1 + m1 + ZZ2', 'ZZ1 - m1 - ZZ2']
    """
    if len(names) != base.mapping.shape[1]:
        raise ValueError(f"names: {len(names)} given for {base.mapping.shape[1]} parameters; pass "
                         "parameter_names(robot, drives) with the drives the regressor was stacked with")
    written = []
    for column, row in zip(base.columns, base.mapping):
        scale = np.abs(row).max()
        others = [j for j in np.flatnonzero(np.abs(row) > 1e-9 * scale) if j != column]
        text = str(names[column])  # the column's own coefficient is 1 (the mapping is [I, R1^-1 R2])
        for j in others:
            size = f"{abs(row[j]):.{digits}g}"
            text += f" {'-' if row[j] < 0 else '+'} {'' if size == '1' else size + ' '}{names[j]}"
        written.append(text)
    return written


@dataclass(frozen=True)
class Estimate:
    """A least-squares estimate of the base parameters.

    Parameters
    ----------
    values : numpy.ndarray
        The base parameters' values.
    standard_errors : numpy.ndarray
        Their standard errors.
    residual_sigma : float
        The residual's standard deviation (N m).
    condition_number : float
        The condition number of the base regressor used.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> robot = planar_2link()
    >>> data = random_excitation(2, seed=0, limits=[(-1, 1), (-1, 1)], speed_limits=[2, 2]).sample(50)
    >>> Y = stacked_regressor(robot, data)
    >>> torques = (Y @ true_parameters(robot)).reshape(-1, 2).T
    >>> estimate(Y, base_parameters(Y), torques).residual_sigma < 1e-9
    True
    """

    values: np.ndarray
    standard_errors: np.ndarray
    residual_sigma: float
    condition_number: float

    def interval(self, z: float = 1.96) -> tuple[np.ndarray, np.ndarray]:
        """The (low, high) confidence bounds, ``z`` standard errors each way (1.96: about 95 %)."""
        return self.values - z * self.standard_errors, self.values + z * self.standard_errors


def estimate(Y: np.ndarray, base: BaseParameters, torques: np.ndarray) -> Estimate:
    """Least squares of torques on the base columns of a stacked regressor.

    Parameters
    ----------
    Y : numpy.ndarray
        The stacked regressor (n N, p).
    base : BaseParameters
        Its base parameters (:func:`base_parameters`).
    torques : numpy.ndarray
        Measured torques (n, N), stacked the same way as Y.

    Returns
    -------
    Estimate

    Raises
    ------
    ValueError
        When ``base`` is not this regressor's, or there are no more rows than base parameters.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> robot = planar_2link()
    >>> data = random_excitation(2, seed=0, limits=[(-1, 1), (-1, 1)], speed_limits=[2, 2]).sample(50)
    >>> Y = stacked_regressor(robot, data)
    >>> base = base_parameters(Y)
    >>> torques = (Y @ true_parameters(robot)).reshape(-1, 2).T
    >>> fit = estimate(Y, base, torques)
    >>> bool(np.allclose(fit.values, base.mapping @ true_parameters(robot)))
    True
    """
    Y = _regressor_matrix(Y)
    if not isinstance(base, BaseParameters) or base.mapping.shape[1] != Y.shape[1]:
        raise ValueError("base: expected the BaseParameters of this regressor (base_parameters(Y))")
    Yb = Y[:, base.columns]
    measured = _measured(torques, Y)  # sample by sample, like the regressor
    if Yb.shape[0] <= Yb.shape[1]:
        raise ValueError(f"Y: {Yb.shape[0]} rows for {Yb.shape[1]} base parameters; least squares with error "
                         "estimates needs more rows than parameters: use more samples")
    values, *_ = np.linalg.lstsq(Yb, measured, rcond=None)
    residual = measured - Yb @ values
    dof = max(Yb.shape[0] - Yb.shape[1], 1)
    sigma = float(np.sqrt(residual @ residual / dof))
    covariance = sigma**2 * np.linalg.inv(Yb.T @ Yb)
    return Estimate(values, np.sqrt(np.diag(covariance)), sigma, float(np.linalg.cond(Yb)))


def pseudo_inertia(link_parameters) -> np.ndarray:
    """The 4 x 4 pseudo-inertia of one link's ten barycentric parameters.

    J = [[tr(I)/2 E - I, h], [h^T, m]] with the inertia I about the link frame's origin. J is
    positive definite exactly when a real, positive density can have these parameters.

    Parameters
    ----------
    link_parameters : sequence of 10 numbers
        (m, mx, my, mz, XX, XY, XZ, YY, YZ, ZZ).

    Returns
    -------
    numpy.ndarray
        J, shape (4, 4).

    Examples
    --------
    >>> cube = [1.0, 0, 0, 0, 1 / 600, 0, 0, 1 / 600, 0, 1 / 600]  # 1 kg, 0.1 m sides, centred
    >>> impossible = [1.0, 0, 0, 0, 0.001, 0, 0, 0.001, 0, 0.003]  # Izz > Ixx + Iyy
    >>> [bool(np.linalg.eigvalsh(pseudo_inertia(p)).min() > 0) for p in (cube, impossible)]
    [True, False]
    """
    values = list(link_parameters)
    if len(values) != 10:
        raise ValueError(f"link_parameters: expected the 10 numbers {', '.join(INERTIAL_NAMES)}, got {len(values)}")
    values = [float(check_real(x, f"link_parameters {name}")) for x, name in zip(values, INERTIAL_NAMES)]
    bad = [name for x, name in zip(values, INERTIAL_NAMES) if not np.isfinite(x)]
    if bad:
        raise ValueError(f"link_parameters: NaN or infinity in {', '.join(bad)}; give finite numbers")
    m, mx, my, mz, xx, xy, xz, yy, yz, zz = values
    inertia = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    J = np.empty((4, 4))
    J[:3, :3] = np.trace(inertia) / 2 * np.eye(3) - inertia
    J[:3, 3] = J[3, :3] = (mx, my, mz)
    J[3, 3] = m
    return J


def consistency_margins(parameters: np.ndarray, links: int) -> np.ndarray:
    """The smallest eigenvalue of every link's pseudo-inertia (> 0: physically consistent).

    Parameters
    ----------
    parameters : numpy.ndarray
        10 barycentric parameters per link (drive parameters after them are ignored).
    links : int
        The number of links.

    Returns
    -------
    numpy.ndarray
        One margin per link (kg m^2).

    Examples
    --------
    >>> cube = [1.0, 0, 0, 0, 1 / 600, 0, 0, 1 / 600, 0, 1 / 600]  # 1 kg, 0.1 m sides, centred
    >>> consistency_margins(np.array(cube), 1).round(5).tolist()
    [0.00083]
    """
    return np.array([np.linalg.eigvalsh(pseudo_inertia(parameters[10 * i:10 * i + 10])).min() for i in range(links)])


_UPPER = np.triu_indices(4)
_ON_DIAGONAL = _UPPER[0] == _UPPER[1]


def _parameters_of(J: np.ndarray) -> list[float]:
    """The ten barycentric parameters of a pseudo-inertia (linear in J: the inverse of
    :func:`pseudo_inertia`)."""
    sigma = J[:3, :3]
    inertia = np.trace(sigma) * np.eye(3) - sigma
    return [J[3, 3], *J[:3, 3], inertia[0, 0], inertia[0, 1], inertia[0, 2], inertia[1, 1], inertia[1, 2],
            inertia[2, 2]]


def _from_cholesky(theta: np.ndarray, links: int, drives: int) -> tuple[np.ndarray, np.ndarray]:
    """Standard parameters from the log-Cholesky factors (10 per link) and log drive values, and
    their Jacobian d pi / d theta (block diagonal)."""
    size = 10 * links + 3 * drives
    parameters, jacobian = np.empty(size), np.zeros((size, size))
    for i in range(links):
        block = slice(10 * i, 10 * i + 10)
        values = theta[block]
        factor = np.zeros((4, 4))
        factor[_UPPER] = np.where(_ON_DIAGONAL, np.exp(np.minimum(values, 50.0)), values)
        parameters[block] = _parameters_of(factor @ factor.T)
        for k, (row, column) in enumerate(zip(*_UPPER)):  # dJ = dU U^T + U dU^T, and pi is linear in J
            change = np.zeros((4, 4))
            change[row, column] = factor[row, column] if row == column else 1.0
            jacobian[block, 10 * i + k] = _parameters_of(change @ factor.T + factor @ change.T)
    tail = slice(10 * links, size)
    parameters[tail] = np.exp(np.minimum(theta[tail], 50.0))
    jacobian[tail, tail] = np.diag(parameters[tail])
    return parameters, jacobian


def _to_cholesky(parameters: np.ndarray, links: int, drives: int, floor: float = 1e-6) -> np.ndarray:
    """The inverse of :func:`_from_cholesky`, for a starting point (J nudged to be positive
    definite by ``floor``, drive values to at least ``floor``)."""
    theta = []
    flip = np.eye(4)[::-1]
    for i in range(links):
        values, vectors = np.linalg.eigh(pseudo_inertia(parameters[10 * i:10 * i + 10]))
        J = vectors @ np.diag(np.maximum(values, floor)) @ vectors.T
        # J = U U^T with U upper triangular: the Cholesky factor of J with rows and columns reversed
        entries = (flip @ np.linalg.cholesky(flip @ J @ flip) @ flip)[_UPPER]
        entries[_ON_DIAGONAL] = np.log(entries[_ON_DIAGONAL])
        theta += list(entries)
    return np.concatenate([theta, np.log(np.maximum(parameters[10 * links:10 * links + 3 * drives], floor))])


@dataclass(frozen=True)
class ConsistentEstimate:
    """A physically consistent estimate of all parameters (module text).

    Parameters
    ----------
    values : numpy.ndarray
        The parameters, in the regressor's column order.
    margins : numpy.ndarray
        The smallest pseudo-inertia eigenvalue of each link (all > 0).
    residual_rms : float
        The torque residual's rms (N m).

    Examples
    --------
    >>> ConsistentEstimate(np.ones(10), np.array([0.1]), 0.0).residual_rms
    0.0
    """

    values: np.ndarray
    margins: np.ndarray
    residual_rms: float


def consistent_estimate(Y: np.ndarray, torques: np.ndarray, prior: np.ndarray, links: int, drives: int = 0,
                        prior_weight: float = 1e-6, max_steps: int = 400) -> ConsistentEstimate:
    """The physically consistent least-squares estimate of the parameters behind a regressor.

    Minimises |Y pi - tau|^2 + prior_weight |pi - prior|^2 over pi whose links have positive
    definite pseudo-inertias and whose drive parameters are >= 0 (module text).
    |Y pi - tau|^2 is |R (beta(pi) - beta_hat)|^2 plus a constant, with Y_b = Q R and beta_hat the
    least-squares base parameters, so the fit runs on r residuals instead of n N (SciPy's
    Levenberg-Marquardt least squares, analytic Jacobian, started at the prior made consistent).
    Links that the data and the prior push to the boundary come out as nearly degenerate bodies
    (a margin near 0: a rod or a plate), still real ones.

    Parameters
    ----------
    Y : numpy.ndarray
        The stacked regressor (n N, p).
    torques : numpy.ndarray
        Measured torques (n, N).
    prior : numpy.ndarray
        A nominal model's parameters in the same order (:func:`true_parameters` of, say, a CAD model).
    links : int
        The number of links (10 parameters each).
    drives : int
        The number of joints with drive parameters (3 each).
    prior_weight : float
        The weight of the prior, finite and >= 0 (0: the data alone).
    max_steps : int
        At most this many evaluations, at least 1.

    Returns
    -------
    ConsistentEstimate

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> robot = planar_2link()
    >>> data = random_excitation(2, seed=0, limits=[(-1, 1), (-1, 1)], speed_limits=[2, 2]).sample(50)
    >>> Y = stacked_regressor(robot, data)
    >>> torques = (Y @ true_parameters(robot)).reshape(-1, 2).T
    >>> fit = consistent_estimate(Y, torques, true_parameters(robot) * 1.1, links=2)
    >>> fit.residual_rms < 1e-6, bool(fit.margins.min() > -1e-12)  # rods: on the boundary
    (True, True)
    """
    from scipy.optimize import least_squares  # SciPy: imported where used, as in simulate

    check_real(prior_weight, "prior_weight")
    if not (np.isfinite(prior_weight) and prior_weight >= 0):
        raise ValueError(f"prior_weight: {prior_weight!r} must be a finite number >= 0 (0: the data alone)")
    max_steps = whole_number(max_steps, "max_steps", 1, " of evaluations")
    Y = _regressor_matrix(Y)
    measured = _measured(torques, Y)
    prior = _finite(prior, "prior")
    if prior.shape != (Y.shape[1],) or Y.shape[1] != 10 * links + 3 * drives:
        raise ValueError(f"consistent_estimate: Y has {Y.shape[1]} parameters and the prior shape {prior.shape}; "
                         f"need 10 x {links} + 3 x {drives} of each")
    base = base_parameters(Y)
    triangle = np.linalg.qr(Y[:, base.columns], mode="r")
    beta_hat, *_ = np.linalg.lstsq(Y[:, base.columns], measured, rcond=None)
    fit = triangle @ base.mapping  # r x p: R (beta(pi) - beta_hat) = fit pi - R beta_hat
    target = triangle @ beta_hat
    pull = np.sqrt(prior_weight)

    def residuals(theta):
        parameters, _ = _from_cholesky(theta, links, drives)
        return np.concatenate([fit @ parameters - target, pull * (parameters - prior)])

    def jacobian(theta):
        _, derivative = _from_cholesky(theta, links, drives)
        return np.vstack([fit @ derivative, pull * derivative])

    # Levenberg-Marquardt, for a bounded number of steps: where the prior lies outside what the
    # data allow, the optimum is a body on the boundary (a log-diagonal going to -inf), which LM
    # approaches slowly; by then the fit is settled to far below the noise
    solution = least_squares(residuals, _to_cholesky(prior, links, drives), jac=jacobian, method="lm",
                             xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=max_steps)
    values, _ = _from_cholesky(solution.x, links, drives)
    residual = Y @ values - measured
    return ConsistentEstimate(values, consistency_margins(values, links), float(np.sqrt(np.mean(residual**2))))


def true_parameters(robot: Robot, drives: DriveTrain | None = None) -> np.ndarray:
    """A robot's own parameters in the regressor's column order.

    Parameters
    ----------
    robot : Robot
        The arm.
    drives : DriveTrain, optional
        Append the drives' 3 parameters per joint.

    Returns
    -------
    numpy.ndarray
        The barycentric 10 per link, then the drives' 3 per joint.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> true_parameters(planar_2link())[:2].tolist()
    [1.0, -0.5]
    """
    values = parameter_values(robot)
    pi = [float(values[p]) for p in regressor(robot).parameters]
    return np.concatenate([pi, drive_parameters(drives)]) if drives is not None else np.array(pi)


def parameter_names(robot: Robot, drives: DriveTrain | None = None) -> list[str]:
    """Names of the regressor's columns, SYMORO's names.

    Parameters
    ----------
    robot : Robot
        The arm.
    drives : DriveTrain, optional
        Add the drives' columns.

    Returns
    -------
    list of str
        m1, mx1, ..., ZZn, then Ia1, Fv1, Fc1, ... for the drives (reflected rotor inertia,
        viscous and Coulomb friction).

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> parameter_names(planar_2link())[:5]
    ['m1', 'mx1', 'my1', 'mz1', 'XX1']
    """
    names = [str(p) for p in regressor(robot).parameters]
    if drives is not None:
        names += [str(symbol) for joint in range(1, drives.dof + 1) for symbol in drive_symbols(joint)]
    return names


def best_excitation(robot: Robot, candidates: int = 5, samples: int = 200, drives: DriveTrain | None = None,
                    **options) -> tuple[FourierExcitation, float]:
    """The random excitation (seeds 0 .. candidates-1) whose base regressor has the smallest
    condition number, and that number.

    Parameters
    ----------
    robot : Robot
        The arm to identify.
    candidates : int
        How many seeds to try.
    samples : int
        Samples per period for the condition number.
    drives : DriveTrain, optional
        Include the drive parameters' columns.
    **options
        Go to :func:`random_excitation`; ``limits`` and ``speed_limits`` default to the robot's
        own (``robot.joint_limits``, ``robot.speed_limits``) where it has them, else to the IRB 140's.

    Returns
    -------
    (FourierExcitation, float)

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> excitation, condition = best_excitation(planar_2link(), candidates=2, samples=50)
    >>> condition > 1
    True
    """
    whole_number(candidates, "candidates")
    whole_number(samples, "samples", minimum=2)
    if robot.joint_limits is not None:
        options.setdefault("limits", robot.joint_limits)
    if robot.speed_limits is not None:
        options.setdefault("speed_limits", robot.speed_limits)
    best = None
    for seed in range(candidates):
        excitation = random_excitation(robot.dof, seed, **options)
        Y = stacked_regressor(robot, excitation.sample(samples), drives)
        base = base_parameters(Y)
        condition = float(np.linalg.cond(Y[:, base.columns]))
        if best is None or condition < best[1]:
            best = (excitation, condition)
    return best


__all__ = ["BaseParameters", "ConsistentEstimate", "Estimate", "FourierExcitation",
           "base_parameter_names", "base_parameters", "best_excitation", "consistency_margins", "consistent_estimate", "estimate",
           "parameter_names", "pseudo_inertia", "random_excitation", "stacked_regressor", "true_parameters"]
