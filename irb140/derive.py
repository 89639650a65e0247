"""Symbolic derivation of M(q), C(q, qd) qd and G(q): Algorithm 1 of the paper, as a list of tasks.

Algorithm 1 extracts each part of tau = M qdd + C qd + G (eq. 1) by running the RNEA with chosen
inputs: a column j of M with qdd = e_j, qd = 0, g = 0; G with qd = qdd = 0; C qd with qdd = 0,
g = 0. (As printed, Algorithm 1 leaves qd symbolic while it takes the M columns, which would fold
the Coriolis terms into M; here qd = 0 there, as the method needs.)

Each piece of that work is a :class:`Task`, a pure function of ``(robot, task, simplify)``, so a
runner only decides *who* runs which task: :func:`derive` runs them in turn (Algorithm 1); the
parallel runners (``irb140.parallel``) fan the same list out to engines (Algorithms 2 and 3).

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
import time
from dataclasses import dataclass, field, replace
from typing import Iterable, Sequence

import sympy as sp

from .models import Robot
from .ring import TrigRing, sum_of_angles
from .rnea import rnea_in_ring, rnea_symbolic
from .symbols import joint_symbols

LEVELS = ("none", "canonical", "readable", "trigsimp")
GRANULARITIES = ("columns", "entries")


# --- tasks ----------------------------------------------------------------------------------------

@dataclass(frozen=True, order=True)
class Task:
    """One independent piece of Algorithm 1 (indices are 0-based).

    ``quantity`` is ``"M"``, ``"G"`` or ``"Cqd"``; ``rows`` the entries it produces; ``column``
    the unit-acceleration column j for M; ``velocity_pair`` (j, k), j <= k, for one coefficient
    of qd_j qd_k in C qd (a Christoffel-type term). Results are keyed ``("M", i, j)``,
    ``("G", i)``, ``("Cqd", i)`` or ``("Cqd", i, j, k)``.
    """

    quantity: str
    rows: tuple[int, ...]
    column: int | None = None
    velocity_pair: tuple[int, int] | None = None

    @property
    def label(self) -> str:
        rows = ",".join(str(r + 1) for r in self.rows)
        if self.quantity == "M":
            return f"M[{rows}; {self.column + 1}]"
        if self.velocity_pair is not None:
            j, k = self.velocity_pair
            return f"Cqd[{rows}] qd{j + 1}*qd{k + 1}"
        return f"{self.quantity}[{rows}]"


def task_list(n: int, granularity: str = "columns") -> list[Task]:
    """The tasks of Algorithm 1 for an n-joint robot.

    ``"columns"``: the paper's unit, one task per column of M (lower triangle, since M is
    symmetric), one for G and one for C qd. ``"entries"``: one task per entry of M's lower
    triangle, per entry of G, and per coefficient of qd_j qd_k in each entry of C qd.
    """
    if granularity not in GRANULARITIES:
        raise ValueError(f"granularity: {granularity!r} is not one of {GRANULARITIES}")
    every = tuple(range(n))
    if granularity == "columns":
        return ([Task("M", tuple(range(j, n)), column=j) for j in range(n)]
                + [Task("G", every), Task("Cqd", every)])
    return ([Task("M", (i,), column=j) for j in range(n) for i in range(j, n)]
            + [Task("G", (i,)) for i in range(n)]
            + [Task("Cqd", (i,), velocity_pair=(j, k)) for i in range(n) for j in range(n) for k in range(j, n)])


@dataclass(frozen=True)
class TaskResult:
    """What a task returns: its entries (term lists for canonical, SymPy expressions otherwise)."""

    task: Task
    entries: dict
    seconds: float


def _unit(n: int, *indices: int) -> list[int]:
    vector = [0] * n
    for index in indices:
        vector[index] += 1
    return vector


def _task_torques(robot: Robot, task: Task, rnea_pass):
    """Run the RNEA passes a task needs; ``rnea_pass(qd, qdd, gravity)`` is the arithmetic."""
    n = robot.dof
    zero_g = [0, 0, 0]
    if task.quantity == "M":
        return rnea_pass([0] * n, _unit(n, task.column), zero_g)
    if task.quantity == "G":
        return rnea_pass([0] * n, [0] * n, list(robot.gravity))
    if task.velocity_pair is None:
        return rnea_pass(None, [0] * n, zero_g)  # None: symbolic velocities
    j, k = task.velocity_pair
    if j == k:
        return rnea_pass(_unit(n, j), [0] * n, zero_g)
    both, first, second = (rnea_pass(v, [0] * n, zero_g) for v in (_unit(n, j, k), _unit(n, j), _unit(n, k)))
    return [b - f - s for b, f, s in zip(both, first, second)]


def _key(task: Task, row: int):
    if task.quantity == "M":
        return ("M", row, task.column)
    if task.velocity_pair is not None:
        return ("Cqd", row, *task.velocity_pair)
    return (task.quantity, row)


def run_task(robot: Robot, task: Task, simplify: str = "canonical") -> TaskResult:
    """Compute one task: a pure function of its arguments (it runs the same anywhere)."""
    start = time.perf_counter()
    n = robot.dof
    q, qd_symbols, _ = joint_symbols(n)
    if simplify == "none":
        def rnea_pass(qd, qdd, gravity):
            return rnea_symbolic(robot, q, qd_symbols if qd is None else qd, qdd, gravity)
        torques = _task_torques(robot, task, rnea_pass)
        entries = {_key(task, i): sp.sympify(torques[i]) for i in task.rows}
    else:
        trig = TrigRing(n, robot.parameter_symbols())

        def rnea_pass(qd, qdd, gravity):
            return rnea_in_ring(trig, robot, trig.qd if qd is None else qd, qdd, gravity)
        torques = _task_torques(robot, task, rnea_pass)
        entries = {}
        for i in task.rows:
            poly = trig.reduce(torques[i])
            if simplify == "canonical":
                entries[_key(task, i)] = trig.to_terms(poly)
            elif simplify == "readable":
                entries[_key(task, i)] = sum_of_angles(trig, poly, *joint_symbols(n))
            else:
                entries[_key(task, i)] = trigsimp_by_rates(trig, poly, *joint_symbols(n))
    return TaskResult(task, entries, time.perf_counter() - start)


def trigsimp_by_rates(trig: TrigRing, poly, q, qd, qdd) -> sp.Expr:
    """The paper's route: ``trigsimp`` of each coefficient of a canonical polynomial, grouped by its
    qd/qdd monomials.

    The grouping makes the result independent of how the work was split into tasks, and keeps
    each ``trigsimp`` call small.
    """
    n = trig.n
    groups: dict[tuple, list] = {}  # rates-and-parameters exponents -> [(trig-only exponents, coefficient)]
    for exponents, coefficient in trig.terms(poly):
        rates = exponents[2 * n:]
        groups.setdefault(rates, []).append((exponents[:2 * n] + (0,) * len(rates), coefficient))
    rate_symbols = list(qd) + list(qdd) + list(trig.parameters)
    total = sp.Integer(0)
    for rates in sorted(groups):
        part = trig.from_terms([(e, c.numerator, c.denominator) for e, c in groups[rates]])
        factor = sp.Mul(*[x**e for x, e in zip(rate_symbols, rates)])
        total += sp.trigsimp(trig.to_expr(part, q, qd, qdd)) * factor
    return total


# --- assembling a model ---------------------------------------------------------------------------

@dataclass(frozen=True)
class DynamicsModel:
    """The derived dynamics tau = M(q) qdd + C(q, qd) qd + G(q) (eq. 1) and facts about its making.

    ``M`` is n x n (symmetric), ``Cqd`` and ``G`` are n x 1, all SymPy matrices in the symbols
    ``q``, ``qd``. ``timings`` holds seconds per phase, ``sizes`` operation counts (and, for the
    canonical and readable levels, the number of terms of the canonical polynomials).
    """

    robot: Robot
    simplify: str
    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    qdd: tuple[sp.Symbol, ...]
    M: sp.Matrix
    Cqd: sp.Matrix
    G: sp.Matrix
    method: str = "sequential"
    timings: dict = field(default_factory=dict)
    sizes: dict = field(default_factory=dict)

    @property
    def dof(self) -> int:
        return self.robot.dof

    def tau(self) -> sp.Matrix:
        """M qdd + C qd + G, the right-hand side of eq. (1)."""
        return self.M * sp.Matrix(self.qdd) + self.Cqd + self.G

    def canonical_ring(self) -> tuple[TrigRing, list, list, list]:
        """M, Cqd and G as canonical ring elements (whatever this model's simplification level)."""
        trig = TrigRing(self.dof, self.robot.parameter_symbols())
        to_ring = lambda e: trig.from_expr(e, self.q, self.qd, self.qdd)  # noqa: E731
        n = self.dof
        M = [[to_ring(self.M[i, j]) if i >= j else None for j in range(n)] for i in range(n)]
        M = [[M[i][j] if i >= j else M[j][i] for j in range(n)] for i in range(n)]
        return trig, M, [to_ring(x) for x in self.Cqd], [to_ring(x) for x in self.G]

    def christoffel(self) -> list[list[list[sp.Expr]]]:
        """Christoffel symbols of the first kind, Gamma[i][j][k] = 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i)."""
        trig, M, _, _ = self.canonical_ring()
        n = self.dof
        dM = [[[trig.diff_q(M[i][j], k) for k in range(n)] for j in range(n)] for i in range(n)]
        return [[[trig.to_expr((dM[i][j][k] + dM[i][k][j] - dM[j][k][i]) / 2, self.q, self.qd, self.qdd)
                  for k in range(n)] for j in range(n)] for i in range(n)]

    def coriolis_matrix(self) -> sp.Matrix:
        """C(q, qd) with C_ij = sum_k Gamma_ijk qd_k (beyond the paper): C qd equals Cqd and
        dM/dt - 2C is skew-symmetric for this choice. Canonical form."""
        gamma = self.christoffel()
        n = self.dof
        return sp.Matrix(n, n, lambda i, j: sp.expand(sum(gamma[i][j][k] * self.qd[k] for k in range(n))))

    def subs(self, values: dict) -> "DynamicsModel":
        """The model with numbers for its symbolic parameters: that of ``robot.subs(values)``.

        ``values`` maps parameter symbols to exact numbers, e.g.
        ``irb140.models.parameter_values(paper())`` for a model of ``symbolic_robot(paper())``.
        The canonical form stays canonical (expanded), so the result can be compared exactly.
        """
        values = {symbol: sp.nsimplify(value, rational=True) for symbol, value in values.items()}
        if self.simplify == "canonical":
            def sub(e):
                return sp.expand(e.xreplace(values))
        else:
            def sub(e):
                return e.xreplace(values)
        return replace(self, robot=self.robot.subs(values), M=self.M.applyfunc(sub), Cqd=self.Cqd.applyfunc(sub),
                       G=self.G.applyfunc(sub))

    def numeric(self, backend: str = "numpy"):
        """Fast numeric callables M(q), Cqd(q, qd), G(q), tau(q, qd, qdd) (the matlabFunction step)."""
        from .codegen import numeric_dynamics
        return numeric_dynamics(self, backend=backend)


def assemble(robot: Robot, results: Sequence[TaskResult], simplify: str, method: str,
             timings: dict | None = None) -> DynamicsModel:
    """Put task results together into a :class:`DynamicsModel` (any runner's last step).

    Refuses, naming them, to build a model with entries missing.
    """
    start = time.perf_counter()
    n = robot.dof
    q, qd, qdd = joint_symbols(n)
    entries: dict = {}
    for result in results:
        entries.update(result.entries)
    missing = [f"M[{i + 1},{j + 1}]" for j in range(n) for i in range(j, n) if ("M", i, j) not in entries]
    missing += [f"G[{i + 1}]" for i in range(n) if ("G", i) not in entries]
    pairs = [(j, k) for j in range(n) for k in range(j, n)]  # the qd_j qd_k of a C qd entry
    for i in range(n):
        if ("Cqd", i) not in entries and not all(("Cqd", i, j, k) in entries for j, k in pairs):
            missing.append(f"Cqd[{i + 1}]")
    if missing:
        raise ValueError(f"incomplete derivation: no result for {', '.join(missing)}")

    trig = TrigRing(n, robot.parameter_symbols()) if simplify != "none" else None

    def finish(value):
        if simplify == "canonical":
            return trig.to_expr(trig.from_terms(value), q, qd, qdd)
        return value

    def cqd_entry(i):
        if ("Cqd", i) in entries:
            return finish(entries[("Cqd", i)])
        if simplify == "canonical":
            poly = sum((trig.from_terms(entries[("Cqd", i, j, k)]) * trig.qd[j] * trig.qd[k] for j, k in pairs),
                       trig.zero)
            return trig.to_expr(poly, q, qd, qdd)
        total = sum((entries[("Cqd", i, j, k)] * qd[j] * qd[k] for j, k in pairs), sp.Integer(0))
        # the sum-of-angles form multiplies its rate monomials out, as a whole entry does
        return sp.expand(total) if simplify == "readable" else total

    M = sp.zeros(n, n)
    for j in range(n):
        for i in range(j, n):
            M[i, j] = M[j, i] = finish(entries[("M", i, j)])
    G = sp.Matrix([finish(entries[("G", i)]) for i in range(n)])
    Cqd = sp.Matrix([cqd_entry(i) for i in range(n)])
    phase = dict(timings or {})
    for result in results:
        name = result.task.quantity
        phase[name] = phase.get(name, 0.0) + result.seconds
    phase["assemble"] = time.perf_counter() - start
    sizes = {"terms": sum(len(v) for v in entries.values())} if simplify == "canonical" else {}
    return DynamicsModel(robot, simplify, q, qd, qdd, M, Cqd, G, method, phase, sizes)


def operation_counts(model: DynamicsModel) -> dict:
    """Operation counts (SymPy's ``count_ops``) of M (lower triangle), Cqd and G, and their sum."""
    n = model.dof
    counts = {
        "M": sum(int(sp.count_ops(model.M[i, j])) for j in range(n) for i in range(j, n)),
        "Cqd": sum(int(sp.count_ops(x)) for x in model.Cqd),
        "G": sum(int(sp.count_ops(x)) for x in model.G),
    }
    counts["total"] = sum(counts.values())
    return counts


def run_sequential(robot: Robot, tasks: Sequence[Task], simplify: str) -> list[TaskResult]:
    """Algorithm 1's runner: every task in turn, in this process."""
    return [run_task(robot, task, simplify) for task in tasks]


METHODS = ("sequential", "parfor", "mpi")

# How long a derivation may be expected to take before derive() asks for allow_long=True, and the
# growth laws behind the estimate: least-squares fits t = a b^n over the dense random chains of the
# performance study (results/bench.json, 2-core machine; dense chains are the worst case, so these
# are upper bounds for real arms), and the trigsimp level's cost per canonical term (0.05-0.1 s a
# term for those chains and the IRB 140). The readable (sum-of-angles) level costs about what the
# canonical one does.
LONG_DERIVATION_S = 600.0
GROWTH_LAWS = {"canonical": (0.00086, 4.40), "none": (0.0133, 2.48)}
TRIGSIMP_SECONDS_PER_TERM = 0.1


class DerivationTooLong(ValueError):
    """A derivation estimated to take longer than the limit; ``derive(..., allow_long=True)`` runs it."""


def estimated_seconds(robot: Robot, simplify: str) -> float:
    """The growth-law estimate of a sequential derivation's time on a 2-core machine (an upper
    bound: it is the law of dense chains). The trigsimp level is estimated from the number of
    terms of the canonical form, which is derived for that (quick where the estimate is small)."""
    if simplify == "trigsimp":
        canonical = estimated_seconds(robot, "canonical")
        if canonical > LONG_DERIVATION_S:
            return canonical
        terms = derive(robot, "canonical", count_ops=False).sizes["terms"]
        return canonical + TRIGSIMP_SECONDS_PER_TERM * terms
    factor, base = GROWTH_LAWS["none" if simplify == "none" else "canonical"]
    return factor * base ** robot.dof


def _check_derivable(robot: Robot, simplify: str):
    """A clear error for what the canonical form cannot hold (before any work starts)."""
    if simplify == "none":
        return
    for i, link in enumerate(robot.links, start=1):
        for name in ("alpha", "theta_offset"):
            value = getattr(link, name)
            if value.free_symbols or not (value / sp.pi * 2).is_Integer:
                raise ValueError(
                    f"link {i} {name}: {value} is not a multiple of pi/2; the {simplify!r} level works in "
                    "polynomials of cos and sin of the joints and needs numeric twists and joint offsets that "
                    "are multiples of pi/2 (use simplify='none' for others)")


def _human(seconds: float) -> str:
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

    Example:
        >>> from irb140.models import planar_2link
        >>> model = derive(planar_2link())
        >>> model.M[1, 1]
        7/20
    """
    if simplify not in LEVELS:
        raise ValueError(f"simplify: {simplify!r} is not one of {LEVELS}")
    if method not in METHODS:
        raise ValueError(f"method: {method!r} is not one of {METHODS}")
    _check_derivable(robot, simplify)
    if method != "sequential" and view is None:  # before any work: a count we would refuse to start
        import warnings

        from . import parallel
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
        results = run_sequential(robot, tasks, simplify)
    else:
        from . import parallel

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
