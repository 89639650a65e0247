"""The checkers of lesson 04 (the task list on engines).

Each returns a :class:`irb140.exercises.feedback.Feedback`; see that module for the rules every
checker follows.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..arms import datasheet, planar_2link
from ..cache import load_or_derive
from ..robot import Robot
from ..study.report import load_stored, stored_results
from ..tasks import assemble, task_list, TaskResult
from ..verify import differing_entries
from .feedback import checked_array, compare, CORRECT, Feedback, NotDone, own_function, run_check, WRONG, Wrong
from .graded import Exercise


def check_parfor_results(results: Sequence | None, robot: Robot, reference) -> Feedback:
    """Lesson 04: ``results`` is what mapping :func:`irb140.tasks.run_task` over
    ``task_list(robot.dof)`` on the engines returned; they must assemble into ``reference`` (the
    sequentially derived model of the same level).

    Parameters
    ----------
    results : sequence of TaskResult or None
        What the student's parallel map returned.
    robot : Robot
        The arm.
    reference : DynamicsModel
        The sequential derivation of the same level.

    Returns
    -------
    Feedback
        ``status`` ``"not done"`` while the stub is unfilled, ``"correct"`` with the largest
        difference measured and the tolerance, or ``"not yet right"`` naming what is off.

    Examples
    --------
    >>> from irb140.arms import planar_2link
    >>> from irb140.derivation import derive
    >>> from irb140.tasks import run_task, task_list
    >>> robot = planar_2link()
    >>> results = [run_task(robot, task) for task in task_list(2)]  # in class: on the engines
    >>> check_parfor_results(results, robot, derive(robot)).passed
    True
    """
    exercise = "Algorithm 1's tasks on engines"
    n = robot.dof

    def body():
        if results is None or results is Ellipsis:
            raise NotDone
        items = list(results)
        if not items:
            raise NotDone
        strangers = [type(r).__name__ for r in items if not isinstance(r, TaskResult)]
        if strangers:
            raise Wrong(f"expected TaskResult values (what run_task returns), got {strangers[0]}")
        expected_tasks = set(task_list(n, "columns")) | set(task_list(n, "entries"))
        foreign = [r.task.label for r in items if r.task not in expected_tasks]
        if foreign:
            raise Wrong(f"task {foreign[0]} is not one of this robot's tasks")
        labels = [r.task.label for r in items]
        twice = sorted({label for label in labels if labels.count(label) > 1})
        try:
            model = assemble(robot, items, items[0].simplify, "parfor")
        except ValueError as error:
            raise Wrong(f"{error} (did you map over every task of task_list(robot.dof)?)") from None
        differences = differing_entries(model, reference)
        if differences:
            return Feedback(exercise, WRONG, f"{len(differences)} entries differ from the sequential model, first "
                                             f"{differences[0]} (same level? same robot?)", float(len(differences)), 0.0)
        note = f"; {len(twice)} task(s) computed twice" if twice else ""
        return Feedback(exercise, CORRECT, f"{len(items)} results assemble into the sequential model exactly "
                                           f"(0 of {n * (n + 1) // 2 + 2 * n} entries differ){note}", 0.0, 0.0)
    return run_check(exercise, "Make a load-balanced view of client and map run_task over the tasks; each call "
                          "needs the robot, the task and the level.", body)


def check_speedup(speedup: float | None, efficiency: float | None, sequential_s: float, parallel_s: float,
                  engines: int, printed_s: float = 0.1) -> Feedback:
    """Lesson 04: speedup S = T_sequential / T_parallel and efficiency E = S / P from measured times.
    The lesson prints the times to ``printed_s`` seconds, so a speedup computed from the printed
    numbers is right: the tolerance is what that rounding can move S by.

    Parameters
    ----------
    speedup, efficiency : float or None
        The student's S and E.
    sequential_s, parallel_s : float
        The measured times (s).
    engines : int
        P.
    printed_s : float
        The precision the times were printed to (s).

    Returns
    -------
    Feedback
        ``status`` ``"not done"`` while the stub is unfilled, ``"correct"`` with the largest
        difference measured and the tolerance, or ``"not yet right"`` naming what is off.

    Examples
    --------
    >>> print(check_speedup(2.0, 1.0, 10.0, 5.0, 2))
    [correct] speedup and efficiency: S = 2.00, E = 1.00; largest relative difference 0.0e+00 (tolerance 2e-02 of each value)
    """
    exercise = "speedup and efficiency"
    rounding = (sequential_s / parallel_s) * (printed_s / 2 / sequential_s + printed_s / 2 / parallel_s)

    def body():
        if any(value is None or value is Ellipsis for value in (speedup, efficiency)):
            raise NotDone
        expected_s = sequential_s / parallel_s
        expected_e = expected_s / engines
        answer = checked_array([speedup, efficiency], (2,), "(speedup, efficiency)")
        mistakes = {"T_parallel / T_sequential (the ratio upside down)": [parallel_s / sequential_s,
                                                                          parallel_s / sequential_s / engines],
                    "multiplying by the engine count instead of dividing": [expected_s, expected_s * engines]}
        return compare(exercise, answer, np.array([expected_s, expected_e]), rounding / expected_s + 1e-9,
                       lambda i: ("the speedup", "the efficiency")[i[0]], "", mistakes,
                       f"S = {expected_s:.2f}, E = {expected_e:.2f}; ", relative=True)
    return run_check(exercise, "The speedup says how many times faster than sequential; the efficiency is the "
                          "speedup per engine.", body)

def stored_parfor_run(engines: int = 2, granularity: str = "entries") -> dict:
    """The stored ``trigsimp`` parfor run on ``engines`` engines (``results/bench_parallel.json``),
    with the sequential time of the same tasks as ``sequential_s``: the data of exercise 2.

    Parameters
    ----------
    engines : int
        How many engines the run had.
    granularity : {"entries", "columns"}
        The task split.

    Returns
    -------
    dict
        The run's method, engines, granularity and ``wall_s``, and ``sequential_s`` (not the stored
        speedup, which is the exercise's answer).

    Examples
    --------
    >>> run = stored_parfor_run()
    >>> run["engines"], run["sequential_s"] > run["wall_s"] > 0
    (2, True)
    """
    stored = load_stored(stored_results("bench_parallel.json"), "bench parallel")
    sequential_s = stored["sequential"][granularity]["seconds"]
    run = next(r for r in stored["runs"]
               if r["method"] == "parfor" and r["engines"] == engines and r["granularity"] == granularity)
    # what the exercise needs, not the stored speedup itself
    return {key: run[key] for key in ("method", "engines", "granularity", "wall_s")} | {"sequential_s": sequential_s}


def _parfor_inputs(rng: np.random.Generator | None) -> dict:
    robot = datasheet() if rng is None else planar_2link()
    return {"robot": robot, "tasks": task_list(robot.dof)}


def _speedup_inputs(rng: np.random.Generator | None) -> dict:
    if rng is None:
        return {"run": stored_parfor_run()}
    engines = int(rng.choice([2, 3, 4, 8]))
    sequential_s = round(float(rng.uniform(30, 300)), 1)
    wall_s = round(sequential_s / float(rng.uniform(0.7, 0.95 * engines)), 1)
    return {"run": {"method": "parfor", "engines": engines, "granularity": "entries", "wall_s": wall_s,
                    "sequential_s": sequential_s}}


def _check_speedup(answers: dict, inputs: dict, rng) -> Feedback:
    run = inputs["run"]
    return check_speedup(answers.get("speedup"), answers.get("efficiency"), run["sequential_s"], run["wall_s"],
                         run["engines"])


EXERCISES = (
    Exercise("parfor_results", 2, ("results",), forbidden=own_function("parallel", "run_parfor"),
             inputs=_parfor_inputs, recipes=lambda: {"client": (("cluster", 2), None)}, push=("robot",),
             hidden="the planar two-link arm and its tasks on a fresh cluster", wall_s=240,
             check=lambda answers, inputs, rng: check_parfor_results(answers.get("results"), inputs["robot"],
                                                                     load_or_derive(inputs["robot"]))),
    Exercise("speedup", 1, ("speedup", "efficiency"), inputs=_speedup_inputs, check=_check_speedup,
             hidden="a run of drawn times on 2 to 8 engines in `run`"),
)
"""The checked exercises of lesson 04, as grading runs them (:class:`irb140.exercises.graded.Exercise`)."""

__all__ = ["EXERCISES", "check_parfor_results", "check_speedup", "stored_parfor_run"]
