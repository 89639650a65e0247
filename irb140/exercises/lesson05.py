"""The checkers of lesson 05 (Algorithm 2's split).

Each returns a :class:`irb140.exercises.feedback.Feedback`; see that module for the rules every
checker follows.
"""

from __future__ import annotations

import collections
import numbers
from typing import Callable, Sequence

import numpy as np

from ..parallel import paper_partition
from .feedback import call_student, CORRECT, Feedback, NotDone, own, run_check, WRONG, Wrong
from .graded import Exercise

def _indices(answer, where: str) -> list[list[int]]:
    """A list with one list of whole-number column indices per worker; floats (which int() would
    truncate), text and booleans are refused."""
    if isinstance(answer, (str, bytes)) or not isinstance(answer, (list, tuple)):
        raise Wrong(f"{where} should be a list with one list of column indices per worker, got {answer!r}")
    parts = []
    for part in answer:
        if isinstance(part, (str, bytes)) or not isinstance(part, (list, tuple, range, np.ndarray)):
            raise Wrong(f"{where} should hold one list of column indices per worker, got {part!r}")
        for x in list(part):
            if isinstance(x, (bool, np.bool_)) or not isinstance(x, numbers.Integral):
                raise Wrong(f"{where}: {x!r} is not a column index; indices are whole numbers (int), "
                             f"not {type(x).__name__}")
        parts.append([int(x) for x in part])
    return parts


def _partition_problem(answer: list[list[int]], count: int, processes: int, where: str) -> str | None:
    """What is wrong with ``answer`` as the corrected J_p of ``count`` columns over ``processes``
    (numProcs) ranks, or None when it is exactly that split. Both partition checkers use it, so
    they agree on what is right; the messages describe the answer, never the expected one's shape."""
    workers = processes - 1
    if len(answer) != workers:
        return f"{where} has {len(answer)} parts; there are {workers} workers (rank 0 is the master)"
    flat = sorted(x for part in answer for x in part)
    if len(flat) > 2 * count + 10:
        return f"{where} holds {len(flat)} indices for {count} columns"
    counts = collections.Counter(flat)
    if flat and min(flat) >= 1 and max(flat) == count:
        return f"{where} = {answer} counts columns from 1; Python indexes from 0"
    missing = sorted(set(range(count)) - set(flat))
    if missing:
        paper = [list(range((p - 1) * count // processes, p * count // processes)) for p in range(1, processes)]
        hint = " That is the paper's J_p, which divides by numProcs." if answer == paper else ""
        return f"{where} = {answer} assigns columns {missing} to nobody.{hint}"
    repeated = sorted(x for x, times in counts.items() if times > 1)
    if repeated or max(flat, default=-1) >= count:
        return f"{where} = {answer} gives columns {repeated or [max(flat)]} to more than one worker or to no column"
    if [x for part in answer for x in part] != list(range(count)):
        return (f"{where} = {answer}: worker 1 takes the first block, worker 2 the next and so on, each block "
                "contiguous and in order")
    if answer != paper_partition(count, processes):
        return (f"{where} = {answer} shares every column out in order, but it is not the corrected J_p: worker p "
                f"gets the columns from (p - 1) * {count} // W up to p * {count} // W - 1, with W = numProcs - 1 "
                "workers")
    return None


def check_partition(partition: Callable | None, rng: np.random.Generator | None = None) -> Feedback:
    """Lesson 05: ``partition(count, processes)`` -> one list of 0-based column indices per worker
    p = 1 .. processes - 1: the corrected J_p, worker p taking the columns (p - 1) count // W ..
    p count // W - 1 (W = processes - 1 workers: divide by the workers, not numProcs).

    Parameters
    ----------
    partition : callable or None
        The student's function.
    rng : numpy.random.Generator, optional
        Draw six (count, processes) cases from it instead of the lesson's (grading's hidden test).

    Returns
    -------
    Feedback
        ``status`` ``"not done"`` while the stub is unfilled, ``"correct"`` with the largest
        difference measured and the tolerance, or ``"not yet right"`` naming what is off.

    Examples
    --------
    >>> check_partition(None).status
    'not done'
    """
    exercise = "corrected J_p partition"
    cases = [(6, 2), (6, 3), (6, 4), (6, 5), (8, 3), (6, 7)]
    if rng is not None:
        cases = [(int(rng.integers(1, 40)), int(rng.integers(2, 13))) for _ in range(6)]

    def body():
        for count, processes in cases:
            expected = paper_partition(count, processes)
            where = f"partition({count}, {processes})"
            answer = _indices(call_student(partition, count, processes, forbidden=own("parallel")), where)
            problem = _partition_problem(answer, count, processes, where)
            if problem:
                raise Wrong(problem)
            assert answer == expected
        return Feedback(exercise, CORRECT, f"the corrected J_p in all {len(cases)} cases, every column exactly "
                                           "once, in order", 0.0, 0.0)
    return run_check(exercise, "Divide the columns among the workers, not among all processes: rank 0 is the "
                          "master.", body)


def check_partition_by_hand(five: Sequence | None, seven: Sequence | None) -> Feedback:
    """Lesson 05: the corrected J_p of the 6 columns (0-based) written out by hand for numProcs = 5
    (four workers) and numProcs = 7 (six workers: one column each); the same split, and the same
    messages, as :func:`check_partition`.

    Parameters
    ----------
    five, seven : list of lists of int, or None
        The student's split for numProcs = 5 and for numProcs = 7.

    Returns
    -------
    Feedback
        ``status`` ``"not done"`` while the stub is unfilled, ``"correct"`` with the largest
        difference measured and the tolerance, or ``"not yet right"`` naming what is off.

    Examples
    --------
    >>> check_partition_by_hand([[0], [1, 2], [3], [4, 5]], [[0], [1], [2], [3], [4], [5]]).passed
    True
    """
    exercise = "J_p by hand"

    def body():
        if five is None or seven is None or five is Ellipsis or seven is Ellipsis:
            raise NotDone
        for processes, answer in ((5, five), (7, seven)):
            where = f"numProcs = {processes}: your split"
            problem = _partition_problem(_indices(answer, where), 6, processes, where)
            if problem:
                return Feedback(exercise, WRONG, problem)
        return Feedback(exercise, CORRECT, f"numProcs = 5: {paper_partition(6, 5)}, numProcs = 7: "
                                           f"{paper_partition(6, 7)}: every worker gets a column", 0.0, 0.0)
    return run_check(exercise, "Workers are ranks 1 .. numProcs - 1; share the 6 columns among them in "
                          "contiguous blocks by the corrected J_p.", body)

EXERCISES = (
    Exercise("partition", 2, ("partition",), forbidden=own("parallel"),
             hidden="six column counts and numbers of processes drawn at random",
             check=lambda answers, inputs, rng: check_partition(answers.get("partition"), rng=rng)),
    Exercise("partition_by_hand", 1, ("five", "seven"), by_hand=True,
             check=lambda answers, inputs, rng: check_partition_by_hand(answers.get("five"),
                                                                        answers.get("seven"))),
)
"""The checked exercises of lesson 05, as grading runs them (:class:`irb140.exercises.graded.Exercise`)."""

__all__ = ["EXERCISES", "check_partition", "check_partition_by_hand"]
