"""Symbolic derivation of M(q), C(q, qd) qd and G(q): the front door, for every method of the paper.

Algorithm 1 extracts each part of tau = M qdd + C qd + G (eq. 1) by running the RNEA with chosen
inputs: a column j of M with qdd = e_j, qd = 0, g = 0; G with qd = qdd = 0; C qd with qdd = 0,
g = 0. (As printed, Algorithm 1 leaves qd symbolic while it takes the M columns, which would fold
the Coriolis terms into M; here qd = 0 there, as the method needs.)

Each piece of that work is a task (:mod:`irb140.tasks`), a pure function of ``(robot, task,
simplify)``, so a runner only decides *who* runs which task: :func:`derive` runs them in turn
(Algorithm 1) or hands the same list to the parallel runners (:mod:`irb140.parallel`, Algorithms 2
and 3), then assembles a :class:`irb140.dynamics_model.DynamicsModel`. (The module is
named for the work; :func:`derive` is the call.)

Simplification levels:

``"none"``
    the raw expression trees of a symbolic RNEA, as the paper's MATLAB code produces them.
``"canonical"`` (default)
    a unique normal form. A revolute chain's dynamics is a polynomial in c_i = cos q_i,
    s_i = sin q_i, qd, qdd with rational coefficients; with s_i^2 -> 1 - c_i^2 reduced away, two
    derivations are equal exactly when their expressions are identical (and G_1 of the IRB 140 is
    exactly 0). The RNEA runs directly in that polynomial ring (python-flint, :mod:`irb140.ring`).
``"readable"``
    the sum-of-angles normal form, the closed form a textbook prints (a cos q2 + b cos(q2 + q3)
    ...), computed from the canonical polynomial by product-to-sum: unique too, and quick.
``"trigsimp"``
    the paper's route to readable expressions: ``trigsimp`` of each coefficient (grouped by its qd
    monomial). Slow (minutes for the IRB 140): the heavy, per-entry work that the lessons fan
    out over engines.
"""

from __future__ import annotations

import contextlib
import math
import time
import warnings

import sympy as sp

from . import parallel
from .dynamics_model import DynamicsModel, operation_counts
from .robot import canonical_angle, Robot
from .tasks import assemble, LEVELS, run_sequential, task_list

__all__ = ["DerivationTooLong", "derive", "estimated_seconds", "GROWTH_LAWS", "LONG_DERIVATION_S", "METHODS",
           "SECONDS_PER_TERM"]

METHODS = ("sequential", "parfor", "mpi")

# How long a derivation may be expected to take before derive() asks for allow_long=True, and the
# laws behind the estimate, one per level (2-core machine; dense random chains are the worst case,
# so these are upper bounds for real arms; tests/test_derive.py checks each against the growth study
# stored in results/bench.json). Canonical, t = a b^n: measured 0.12 s at n = 7, 0.33 s at n = 8,
# 2.25 s at n = 10 (polynomials kept in FLINT; SymPy matrices are built on first use); the law
# kept here lies 3-4 times above those times on purpose: memory grows by about the same factor per
# joint (0.98 GB at n = 10), so long chains run out of memory before they run out of time. Raw
# trees, t = a b^n, from the fit in results/bench.json. The readable and trigsimp levels work term
# by term on the canonical form, so they are estimated from its number of terms (derived for that,
# quickly where the canonical estimate is small): readable 0.36-1.0 ms a term for the dense chains
# of the growth study at n = 4..7, 1.9 ms at n = 8 (254 s for 134,737 terms, the machine busy), 0.78 ms
# for random_chain(10) (206 s), over 0.8 ms for random_chain(11) (past 11 minutes), so 2 ms;
# trigsimp 0.05-0.1 s a term.
LONG_DERIVATION_S = 600.0
GROWTH_LAWS = {"canonical": (6.5e-5, 3.3), "none": (0.0133, 2.48)}
SECONDS_PER_TERM = {"readable": 2e-3, "trigsimp": 0.1}


class DerivationTooLong(ValueError):
    """A derivation estimated to take longer than the limit; ``derive(..., allow_long=True)`` runs it.

    A ``ValueError`` raised before any work starts; its message gives the estimate.

    Examples
    --------
    >>> issubclass(DerivationTooLong, ValueError)
    True
    """


def estimated_seconds(robot: Robot, simplify: str) -> float:
    """The estimated time of a sequential derivation on a 2-core machine, by the level's own law.

    An upper bound: the laws are those of dense chains. The readable and trigsimp levels are
    estimated from the number of terms of the canonical form, which is derived for that (quick
    where the estimate is small).

    Parameters
    ----------
    robot : Robot
        The robot to derive.
    simplify : str
        One of ``LEVELS``.

    Returns
    -------
    float
        Seconds; infinity where the law passes any double (about 600 joints and more).

    Raises
    ------
    ValueError
        For a level that is not one of ``LEVELS``.

    Examples
    --------
    >>> from irb140.arms import datasheet
    >>> estimated_seconds(datasheet(), "canonical") < 1
    True
    """
    if simplify not in LEVELS:
        raise ValueError(f"simplify: {simplify!r} is not one of {LEVELS}")
    if simplify in SECONDS_PER_TERM:
        canonical = estimated_seconds(robot, "canonical")
        if canonical > LONG_DERIVATION_S:
            return canonical
        terms = derive(robot, "canonical", count_ops=False).sizes["terms"]
        return canonical + SECONDS_PER_TERM[simplify] * terms
    factor, base = GROWTH_LAWS[simplify]
    try:
        return factor * base ** robot.dof
    except OverflowError:  # beyond any double (3.3^600): longer than anything can run
        return math.inf


def _check_derivable(robot: Robot, simplify: str):
    """A clear error for what the canonical form cannot hold (before any work starts)."""
    if simplify == "none":
        return
    for i, link in enumerate(robot.links, start=1):
        for name in ("alpha", "theta_offset"):
            value = getattr(link, name)
            if not canonical_angle(value):
                raise ValueError(
                    f"link {i} {name}: {value} is not a multiple of pi/2; the {simplify!r} level works in "
                    "polynomials of cos and sin of the joints and needs numeric twists and joint offsets whose "
                    "cosines and sines are rational: multiples of pi/2, or rotations 2 atan(t) with t rational "
                    "(use simplify='none' for others)")
        constants = [("a", link.a), ("d", link.d), ("mass", link.mass), *((f"com[{k}]", v) for k, v in enumerate(link.com)),
                     *((f"inertia[{r}][{c}]", link.inertia[r][c]) for r in range(3) for c in range(3))]
        _check_rational(constants, f"link {i} ", simplify)
    _check_rational([(f"gravity[{k}]", g) for k, g in enumerate(robot.gravity)], "", simplify)


def _check_rational(constants, where: str, simplify: str):
    """Numbers the canonical ring holds: rationals (a length sqrt(2)/5 is none)."""
    for name, value in constants:
        value = sp.sympify(value)
        if not value.free_symbols and not value.is_Rational:
            raise ValueError(
                f"{where}{name}: {value} is irrational; the {simplify!r} level works in polynomials with rational "
                f"coefficients: give the rational nearest it (sympy.Rational(repr(float(value))), "
                f"{float(value)!r}), or use simplify='none'")


def _human(seconds: float) -> str:
    if seconds == math.inf:
        return "more years than a double counts"
    if seconds > 1000 * 365.25 * 86400:
        return f"{seconds / (365.25 * 86400):.1e} years"
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    if seconds < 2 * 86400:
        return f"{seconds / 3600:.0f} h"
    return f"{seconds / 86400:.0f} days"


def derive(robot: Robot, simplify: str = "canonical", granularity: str = "columns",
           count_ops: bool = True, method: str = "sequential", engines: int = 2, view=None,
           schedule: str = "paper", progress: bool = True, allow_long: bool = False) -> DynamicsModel:
    """Derive M(q), C(q, qd) qd and G(q) of ``robot`` by Algorithm 1.

    ``method``: ``"sequential"`` (Algorithm 1, in this process), ``"parfor"`` (Algorithm 3, a
    load-balanced view) or ``"mpi"`` (Algorithm 2, rank 0 sends each MPI worker its share; see
    :mod:`irb140.parallel`). The parallel methods use ``view`` (an ``ipyparallel`` Client or view
    of a running cluster) or, without one, start a local cluster of ``engines`` engines (MPI:
    ``engines`` workers plus the master rank) and stop it again. ``schedule`` is MPI's
    ``"paper"`` (static J_p partition) or ``"dynamic"``. All methods give identical models.

    Before starting, the time is estimated from the growth law (:func:`estimated_seconds`); above
    ``LONG_DERIVATION_S`` it raises :class:`DerivationTooLong` with the estimate, unless
    ``allow_long=True``.

    Parameters
    ----------
    robot : Robot
        A numeric or symbolic robot (:func:`irb140.robot.symbolic_robot`).
    simplify : {"canonical", "readable", "trigsimp", "none"}
        The level (module text).
    granularity : {"columns", "entries"}
        One task per column of M (and one for G, one for C qd), or one per entry.
    count_ops : bool
        Count the operations of the result (``model.sizes``).
    method : {"sequential", "parfor", "mpi"}
        Algorithm 1 in this process, Algorithm 3 (a load-balanced view) or Algorithm 2 (rank 0
        sends each MPI worker its share; see :mod:`irb140.parallel`).
    engines : int
        Engines of the cluster started when ``view`` is None (MPI: workers plus the master rank);
        it is stopped again.
    view : ipyparallel Client or view, optional
        A running cluster to use instead.
    schedule : {"paper", "dynamic"}
        MPI's static J_p partition, or one task at a time to whichever worker is free.
    progress : bool
        Show a progress bar for work that takes more than a couple of seconds.
    allow_long : bool
        Derive even when the growth law estimates more than ``LONG_DERIVATION_S``.

    Returns
    -------
    DynamicsModel
        M, C qd and G; all methods give identical models.

    Raises
    ------
    TypeError
        For a ``robot`` that is not a :class:`irb140.robot.Robot` (a name such as ``"irb140"``).
    ValueError
        For a level or method not listed, or a robot the level cannot hold (a twist that is no
        rotation with rational cosine and sine, an irrational length), naming the link and field.
    DerivationTooLong
        When the estimate (:func:`estimated_seconds`) is above ``LONG_DERIVATION_S`` and
        ``allow_long`` is False; the message gives the estimate.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> model = derive(planar_2link())
    >>> model.M[1, 1]
    7/20
    """
    if not isinstance(robot, Robot):
        raise TypeError(f"robot: expected a Robot, e.g. irb140.datasheet(), irb140.paper() or "
                        f"irb140.robot_from_urdf(path), got {type(robot).__name__} {robot!r}")
    if simplify not in LEVELS:
        raise ValueError(f"simplify: {simplify!r} is not one of {LEVELS}")
    if method not in METHODS:
        raise ValueError(f"method: {method!r} is not one of {METHODS}")
    _check_derivable(robot, simplify)
    if method != "sequential" and view is None:  # before any work: a count we would refuse to start
        with warnings.catch_warnings():  # the cluster itself warns about oversubscription
            warnings.simplefilter("ignore")
            parallel.check_engine_count(engines, "MPI workers" if method == "mpi" else "engines")
    if not allow_long:
        estimate = estimated_seconds(robot, simplify)
        if estimate > LONG_DERIVATION_S:
            raise DerivationTooLong(
                f"{robot.name}: a {simplify!r} derivation of {robot.dof} joints is estimated at about "
                f"{_human(estimate)} of computing (growth law of dense chains on 2 cores; the limit is "
                f"{LONG_DERIVATION_S:.0f} s); pass allow_long=True to run it anyway, or use fewer joints")
    start = time.perf_counter()
    tasks = task_list(robot.dof, granularity)
    timings = {}
    if method == "sequential":
        results = run_sequential(robot, tasks, simplify, progress=progress)
    else:
        with contextlib.ExitStack() as stack:
            if view is None:
                started = time.perf_counter()
                view = stack.enter_context(parallel.local_cluster(engines) if method == "parfor"
                                           else parallel.mpi_cluster(engines))
                timings["cluster_start"] = time.perf_counter() - started
            computing = time.perf_counter()
            if method == "parfor":
                results = parallel.run_parfor(robot, tasks, simplify, view, progress=progress)
            else:
                results, _ = parallel.run_mpi(robot, tasks, simplify, view, schedule=schedule, progress=progress)
            timings["parallel_wall"] = time.perf_counter() - computing
            stopping = time.perf_counter()
        if "cluster_start" in timings:
            timings["cluster_stop"] = time.perf_counter() - stopping
    model = assemble(robot, results, simplify, method, timings)
    model.timings["total"] = time.perf_counter() - start
    if count_ops:
        model.sizes.update(operation_counts(model))
    return model
