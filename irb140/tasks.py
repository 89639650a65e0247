"""Algorithm 1 of the paper as a list of independent tasks, and the levels of simplification.

Algorithm 1 extracts each part of tau = M qdd + C qd + G (eq. 1) by running the RNEA with chosen
inputs: a column j of M with qdd = e_j, qd = 0, g = 0; G with qd = qdd = 0; C qd with qdd = 0,
g = 0. Each piece of that work is a :class:`Task`, and :func:`run_task` is a pure function of
``(robot, task, simplify)``: a runner (:func:`irb140.derivation.derive`'s sequential loop, ``irb140.parallel``'s
engines) only decides who runs which task; :func:`assemble` puts the results together.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Sequence

import sympy as sp

from .dynamics_model import DynamicsModel
from .robot import Robot, whole_number
from .ring import sum_of_angles, TrigRing
from .rnea import rnea_in_ring, rnea_symbolic
from .progress import progress_bar
from .symbols import entry_label, joint_symbols, model_entries

LEVELS = ("none", "canonical", "readable", "trigsimp")
GRANULARITIES = ("columns", "entries")


# --- tasks ----------------------------------------------------------------------------------------

@dataclass(frozen=True, order=True)
class Task:
    """One independent piece of Algorithm 1 (indices are 0-based).

    Results are keyed ``("M", i, j)``, ``("G", i)``, ``("Cqd", i)`` or ``("Cqd", i, j, k)``.

    Parameters
    ----------
    quantity : {"M", "G", "Cqd"}
        What it computes.
    rows : tuple of int
        The entries it produces.
    column : int, optional
        The unit-acceleration column j, for M.
    velocity_pair : (int, int), optional
        (j, k), j <= k, for one coefficient of qd_j qd_k in C qd (a Christoffel-type term).

    Examples
    --------
    >>> task_list(2)[1]
    Task(quantity='M', rows=(1,), column=1, velocity_pair=None)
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
    """The tasks of Algorithm 1 for an n-joint robot, shared by all three runners.

    Parameters
    ----------
    n : int
        The number of joints.
    granularity : {"columns", "entries"}
        ``"columns"``: the paper's unit, one task per column of M (lower triangle, since M is
        symmetric), one for G and one for C qd. ``"entries"``: one task per entry of M's lower
        triangle, per entry of G, and per coefficient of qd_j qd_k in each entry of C qd.

    Returns
    -------
    list of Task

    Examples
    --------
    >>> len(task_list(6)), len(task_list(6, "entries"))
    (8, 153)
    """
    if granularity not in GRANULARITIES:
        raise ValueError(f"granularity: {granularity!r} is not one of {GRANULARITIES}")
    whole_number(n, "n", of=" of joints")
    every = tuple(range(n))
    if granularity == "columns":
        return ([Task("M", tuple(range(j, n)), column=j) for j in range(n)]
                + [Task("G", every), Task("Cqd", every)])
    return ([Task("M", (i,), column=j) for j in range(n) for i in range(j, n)]
            + [Task("G", (i,)) for i in range(n)]
            + [Task("Cqd", (i,), velocity_pair=(j, k)) for i in range(n) for j in range(n) for k in range(j, n)])


@dataclass(frozen=True)
class TaskResult:
    """What a task returns: its entries (canonical ring elements, or SymPy expressions).

    A canonical result travels between processes as plain terms (FLINT's polynomials cannot be
    pickled), converted back on arrival.

    Parameters
    ----------
    task : Task
        The task.
    entries : dict
        Key -> value.
    seconds : float
        How long it took.
    simplify, dof, parameters
        How to read the entries: :meth:`expressions` gives SymPy expressions whatever the level.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> result = run_task(planar_2link(), task_list(2)[2], "readable")
    >>> result.expressions()[("G", 1)]
    981*cos(q1 + q2)/200
    """

    task: Task
    entries: dict
    seconds: float
    simplify: str = "canonical"
    dof: int = 0
    parameters: tuple = ()
    prismatic: tuple = ()

    def ring(self) -> TrigRing:
        """The ring a canonical result's polynomials live in."""
        return TrigRing(self.dof, self.parameters, self.prismatic)

    def expressions(self) -> dict:
        """The entries as SymPy expressions in the joint symbols, keyed like ``entries``."""
        if self.simplify != "canonical":
            return dict(self.entries)
        trig = self.ring()
        return {key: trig.to_expr(poly) for key, poly in self.entries.items()}

    def __reduce__(self):
        if self.simplify != "canonical":
            return (TaskResult, (self.task, self.entries, self.seconds, self.simplify, self.dof, self.parameters,
                                 self.prismatic))
        trig = self.ring()
        terms = {key: trig.to_terms(poly) for key, poly in self.entries.items()}
        return (canonical_result, (self.task, terms, self.seconds, self.dof, self.parameters, self.prismatic))


def canonical_result(task: Task, terms: dict, seconds: float, dof: int, parameters: tuple = (),
                     prismatic: tuple = ()) -> TaskResult:
    """A canonical task result from plain terms (how one travels between processes).

    Parameters
    ----------
    task : Task
        The task.
    terms : dict
        Key -> (exponents, numerator, denominator) triples (:meth:`irb140.ring.TrigRing.to_terms`).
    seconds : float
        How long it took.
    dof : int
        The robot's joints.
    parameters : tuple
        Its symbolic parameters.
    prismatic : tuple of bool
        Which joints slide.

    Returns
    -------
    TaskResult

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> result = run_task(planar_2link(), task_list(2)[2])
    >>> canonical_result(*result.__reduce__()[1]).entries == result.entries
    True
    """
    trig = TrigRing(dof, parameters, prismatic)
    entries = {key: trig.from_terms(value) for key, value in terms.items()}
    return TaskResult(task, entries, seconds, "canonical", dof, parameters, prismatic)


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
    """Compute one task: a pure function of its arguments (it runs the same on any engine or rank).

    Parameters
    ----------
    robot : Robot
        The arm.
    task : Task
        The piece of work.
    simplify : str
        The level.

    Returns
    -------
    TaskResult

    Raises
    ------
    ValueError
        For a level that is not one of ``LEVELS``.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> sorted(run_task(planar_2link(), task_list(2)[0]).entries)
    [('M', 0, 0), ('M', 1, 0)]
    """
    if simplify not in LEVELS:
        raise ValueError(f"simplify: {simplify!r} is not one of {LEVELS}")
    start = time.perf_counter()
    n = robot.dof
    q, qd_symbols, _ = joint_symbols(n)
    if simplify == "none":
        def rnea_pass(qd, qdd, gravity):
            return rnea_symbolic(robot, q, qd_symbols if qd is None else qd, qdd, gravity)
        torques = _task_torques(robot, task, rnea_pass)
        entries = {_key(task, i): sp.sympify(torques[i]) for i in task.rows}
    else:
        trig = robot.ring()

        def rnea_pass(qd, qdd, gravity):
            return rnea_in_ring(trig, robot, trig.qd if qd is None else qd, qdd, gravity)
        torques = _task_torques(robot, task, rnea_pass)
        entries = {}
        for i in task.rows:
            poly = trig.reduce(torques[i])
            if simplify == "canonical":
                entries[_key(task, i)] = poly
            elif simplify == "readable":
                entries[_key(task, i)] = sum_of_angles(trig, poly, *trig.symbols)
            else:
                entries[_key(task, i)] = trigsimp_by_rates(trig, poly, *trig.symbols)
    return TaskResult(task, entries, time.perf_counter() - start, simplify, n, robot.parameter_symbols(),
                      robot.prismatic_joints)


def trigsimp_by_rates(trig: TrigRing, poly, q, qd, qdd) -> sp.Expr:
    """The paper's route: ``trigsimp`` of each coefficient of a canonical polynomial, grouped by its
    qd/qdd monomials.

    The grouping makes the result independent of how the work was split into tasks, and keeps
    each ``trigsimp`` call small.

    Parameters
    ----------
    trig : TrigRing
        The ring.
    poly : flint.fmpq_mpoly
        A canonical element.
    q, qd, qdd : sequences of sympy.Symbol
        The joint symbols.

    Returns
    -------
    sympy.Expr

    Examples
    --------
    >>> from irb140.ring import TrigRing
    >>> ring = TrigRing(2)
    >>> q, qd, qdd = ring.symbols
    >>> trigsimp_by_rates(ring, ring.c[0] * ring.c[1] - ring.s[0] * ring.s[1], q, qd, qdd)
    cos(q1 + q2)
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

def assemble(robot: Robot, results: Sequence[TaskResult], simplify: str, method: str,
             timings: dict | None = None) -> DynamicsModel:
    """Put task results together into a :class:`DynamicsModel` (any runner's last step).

    Parameters
    ----------
    robot : Robot
        The arm.
    results : sequence of TaskResult
        Every task's result, in any order.
    simplify : str
        The level they were computed at.
    method : str
        The route, kept on the model (``"sequential"``, ``"parfor"``, ``"mpi"``).
    timings : dict, optional
        Phase -> seconds, kept on the model.

    Returns
    -------
    DynamicsModel

    Raises
    ------
    ValueError
        Naming the entries that no result provides.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> robot = planar_2link()
    >>> model = assemble(robot, run_sequential(robot, task_list(2), "canonical"), "canonical", "sequential")
    >>> model.method, model.dof
    ('sequential', 2)
    """
    start = time.perf_counter()
    n = robot.dof
    q, qd, qdd = joint_symbols(n)
    entries: dict = {}
    for result in results:
        entries.update(result.entries)
    missing = [entry_label(key) for key in model_entries(n) if key[0] != "Cqd" and key not in entries]
    pairs = [(j, k) for j in range(n) for k in range(j, n)]  # the qd_j qd_k of a C qd entry
    for i in range(n):
        if ("Cqd", i) not in entries and not all(("Cqd", i, j, k) in entries for j, k in pairs):
            missing.append(f"Cqd[{i + 1}]")
    if missing:
        raise ValueError(f"incomplete derivation: no result for {', '.join(missing)}")

    phase = dict(timings or {})
    for result in results:
        name = result.task.quantity
        phase[name] = phase.get(name, 0.0) + result.seconds
    if simplify == "canonical":  # keep the polynomials; SymPy matrices are built when first used
        trig = robot.ring()
        polynomials = {key: value for key, value in entries.items() if len(key) == 3 and key[0] == "M"
                       or len(key) == 2}
        for i in range(n):
            if ("Cqd", i) not in entries:
                polynomials[("Cqd", i)] = sum((entries[("Cqd", i, j, k)] * trig.qd[j] * trig.qd[k] for j, k in pairs),
                                              trig.zero)
        phase["assemble"] = time.perf_counter() - start
        sizes = {"terms": sum(len(v) for v in entries.values())}
        return DynamicsModel(robot, simplify, q, qd, qdd, method=method, timings=phase, sizes=sizes,
                             polynomials=polynomials)

    def cqd_entry(i):
        if ("Cqd", i) in entries:
            return entries[("Cqd", i)]
        total = sum((entries[("Cqd", i, j, k)] * qd[j] * qd[k] for j, k in pairs), sp.Integer(0))
        # the sum-of-angles form multiplies its rate monomials out, as a whole entry does
        return sp.expand(total) if simplify == "readable" else total

    M = sp.zeros(n, n)
    for j in range(n):
        for i in range(j, n):
            M[i, j] = M[j, i] = entries[("M", i, j)]
    G = sp.Matrix([entries[("G", i)] for i in range(n)])
    Cqd = sp.Matrix([cqd_entry(i) for i in range(n)])
    phase["assemble"] = time.perf_counter() - start
    return DynamicsModel(robot, simplify, q, qd, qdd, M, Cqd, G, method, phase, {})


def run_sequential(robot: Robot, tasks: Sequence[Task], simplify: str, progress: bool = False) -> list[TaskResult]:
    """Algorithm 1's runner: every task in turn, in this process.

    Parameters
    ----------
    robot : Robot
        The arm.
    tasks : sequence of Task
        The task list.
    simplify : str
        The level.
    progress : bool
        A bar once the work takes more than a couple of seconds (the trigsimp level takes minutes).

    Returns
    -------
    list of TaskResult

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> [result.task.quantity for result in run_sequential(planar_2link(), task_list(2), "canonical")]
    ['M', 'M', 'G', 'Cqd']
    """
    results = []
    with progress_bar(len(tasks), f"sequential ({simplify})", enabled=progress) as bar:
        for task in tasks:
            results.append(run_task(robot, task, simplify))
            bar.update(1)
    return results

__all__ = [
    "assemble", "canonical_result", "GRANULARITIES", "LEVELS", "run_sequential", "run_task", "Task", "task_list", "TaskResult",
    "trigsimp_by_rates",
]
