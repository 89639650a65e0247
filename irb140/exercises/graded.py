"""What grading needs to know of each checked exercise, beside its checker.

Each lesson's checker module lists its exercises as :class:`Exercise` values (``EXERCISES``).
Grading (:mod:`irb140.exercises.grading`) runs the student's answer cell in a sandbox twice: once
on the lesson's own inputs (the *visible* test, what the student saw in class), once on inputs
drawn when grading from a seed the teacher keeps (the *hidden* test: another arm, other states,
other data in the same names), so that an answer that only fits what the student saw, or a table
of the checker's values, earns nothing. An exercise's points are given when both pass.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .feedback import Feedback


def _no_inputs(rng: np.random.Generator | None) -> dict:
    return {}


def _no_recipes() -> dict:
    return {}


@dataclass(frozen=True)
class Exercise:
    """One checked exercise, as grading runs it.

    Parameters
    ----------
    name : str
        The answer cell's name (its ``"exercise"`` metadata in the lesson).
    points : float
        What it is worth in the graded course.
    defines : tuple of str
        The names the answer cell must define: the function the check calls, or the values it reads.
    check : callable
        ``check(answers, inputs, rng) -> Feedback``: ``answers`` maps each name of ``defines`` the
        cell defined to the student's function (running in the sandbox) or value; ``inputs`` is
        what :attr:`inputs` gave; ``rng`` is None for the visible test, the hidden test's generator
        otherwise.
    forbidden : frozenset
        The package's code the answer may not use (left out of the sandbox); see
        :func:`irb140.exercises.feedback.own`.
    inputs : callable
        ``inputs(rng) -> dict``: the names bound before the answer cell runs, the lesson's own
        values when ``rng`` is None (the data of a value exercise, the lesson's objects a function
        reads, such as ``robot``).
    inert : tuple of str
        Lesson objects an answer may touch that grading has no use for (a viewer): every use does
        nothing.
    recipes : callable
        ``recipes() -> {name: (recipe, local)}``: objects the sandbox builds itself (a cluster's
        client, a model's functions), and the grader's counterpart of each, which stands for it in
        the arguments the check passes.
    push : tuple of str
        Inputs pushed to every engine of the prepared ``client`` before the cell runs (as the lesson
        pushed them).
    hidden : str
        What the hidden test draws, in words (shown in the feedback).
    by_hand : bool
        An answer typed by hand: the hidden test cannot vary it and checks it again as it is.
    wall_s : float
        Wall-clock seconds the sandbox may take in all (its start, both tests).

    Examples
    --------
    >>> from irb140.exercises.lesson05 import EXERCISES
    >>> [exercise.name for exercise in EXERCISES]
    ['partition', 'partition_by_hand']
    """

    name: str
    points: float
    defines: tuple
    check: Callable[..., Feedback]
    forbidden: frozenset = frozenset()
    inputs: Callable[[np.random.Generator | None], dict] = _no_inputs
    inert: tuple = ()
    recipes: Callable[[], dict] = _no_recipes
    push: tuple = ()
    hidden: str = "other inputs"
    by_hand: bool = False
    wall_s: float = 90.0


__all__ = ["Exercise"]
