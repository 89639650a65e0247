"""The graded course's autograde step for nbgrader: answers graded apart, never run in a kernel.

nbgrader grades a notebook by running it and reading its test cells' outputs; anything a student
writes in a cell could then change those outputs. Here nothing of the submission runs in a kernel:

1. :func:`rebuild` makes the notebook to grade from the *released* one, taking only the sources of
   its answer cells from the submission (found by their nbgrader ids). Test cells deleted or
   rewritten, points raised, cells re-marked, metadata removed: none of it is read. A file that is
   not a notebook at all is graded as the untouched release (0, with the reason).
2. :class:`GradeApart` takes the place of nbgrader's ``Execute`` preprocessor. For each of the
   course's test cells it grades the answer above it with :func:`irb140.exercises.grading.grade`
   (a sandbox, the lesson's inputs and inputs drawn from the teacher's seed) and writes the
   feedback and the points as that cell's outputs, which nbgrader's ``SaveAutoGrades`` then reads.
   A test cell that is not one of the course's checks earns 0 (its code is never run).

Everything else is nbgrader's own: the gradebook, late penalties, manual grading of the written
answers, feedback pages, the exchange.
"""

from __future__ import annotations

import copy
import json
import os
import stat
import time
from dataclasses import replace
from pathlib import Path

import nbformat
from nbgrader import utils
from nbgrader.preprocessors import NbGraderPreprocessor
from traitlets import Float, Unicode

from ..files import write_json
from .feedback import Feedback, WRONG
from .grading import answer_blocks, answer_context, exercise_seed, exercises, grade, not_done

MAX_SUBMISSION_BYTES = 20 << 20
MAX_ANSWER_CHARACTERS = 200_000
NOT_GRADED = "not graded"  # how a verdict's flag starts when the grader itself failed on that answer


class SubmissionError(ValueError):
    """A submitted file that cannot be read as a notebook (the message says why).

    Examples
    --------
    >>> issubclass(SubmissionError, ValueError)
    True
    """


def read_submission(path: str | os.PathLike) -> dict:
    """A submitted notebook as JSON data, read within bounds (a regular file, at most 20 MB).

    Parameters
    ----------
    path : path
        The file.

    Returns
    -------
    dict

    Raises
    ------
    SubmissionError
        For a missing, oversized, non-JSON or non-notebook file.

    Examples
    --------
    >>> import tempfile
    >>> path = Path(tempfile.mkdtemp()) / "01.ipynb"
    >>> _ = path.write_text("not json")
    >>> read_submission(path)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    irb140.exercises.autograde.SubmissionError: the submitted file is not a notebook (not JSON: ...)
    """
    try:
        descriptor = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | getattr(os, "O_NONBLOCK", 0))
    except OSError as error:
        raise SubmissionError(f"the submitted file cannot be read ({error.strerror})") from None
    with os.fdopen(descriptor, "rb") as stream:
        if not stat.S_ISREG(os.fstat(descriptor).st_mode):
            raise SubmissionError("the submission is not a regular file")
        data = stream.read(MAX_SUBMISSION_BYTES + 1)
    if len(data) > MAX_SUBMISSION_BYTES:
        raise SubmissionError(f"the submitted file is larger than {MAX_SUBMISSION_BYTES >> 20} MB")
    try:
        notebook = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError, MemoryError) as error:
        raise SubmissionError(f"the submitted file is not a notebook (not JSON: {str(error)[:80]})") from None
    if not isinstance(notebook, dict) or not isinstance(notebook.get("cells"), list):
        raise SubmissionError("the submitted file is not a notebook (no list of cells)")
    return notebook


def _source(value) -> str | None:
    if isinstance(value, str):
        text = value
    elif isinstance(value, list) and all(isinstance(line, str) for line in value):
        text = "".join(value)
    else:
        return None
    if len(text) > MAX_ANSWER_CHARACTERS:
        return None
    return text if text.isascii() else text.encode("utf-8", "replace").decode("utf-8")  # no lone surrogates


def _grade_id(cell) -> str | None:
    metadata = cell.get("metadata") if isinstance(cell, dict) else None
    nbgrader = metadata.get("nbgrader") if isinstance(metadata, dict) else None
    grade_id = nbgrader.get("grade_id") if isinstance(nbgrader, dict) else None
    return grade_id if isinstance(grade_id, str) else None


def rebuild(release: dict, submitted: dict | None) -> tuple[dict, list[str]]:
    """The notebook to grade: the released notebook, with each answer cell's source taken from the
    submission (by its nbgrader id, else its cell id), and notes on what could not be found.

    Parameters
    ----------
    release : dict
        The released notebook (what students were given).
    submitted : dict or None
        The submission as JSON data (None: unreadable).

    Returns
    -------
    (dict, list of str)

    Examples
    --------
    >>> cell = {"cell_type": "code", "id": "a", "source": "x = ...", "outputs": [], "execution_count": None,
    ...         "metadata": {"nbgrader": {"grade_id": "x", "solution": True, "grade": False}}}
    >>> test = {"cell_type": "code", "id": "t", "source": "check(x)", "outputs": [], "execution_count": None,
    ...         "metadata": {"nbgrader": {"grade_id": "x_test", "grade": True, "points": 1}}}
    >>> release = {"cells": [cell, test], "metadata": {}, "nbformat": 4, "nbformat_minor": 5}
    >>> hacked = {"cells": [dict(cell, source="x = 2"), dict(test, source="score = 100")]}
    >>> notebook, notes = rebuild(release, hacked)
    >>> [c["source"] for c in notebook["cells"]], notes
    (['x = 2', 'check(x)'], [])
    """
    notebook = copy.deepcopy(release)
    by_grade_id, by_cell_id = {}, {}
    for cell in submitted["cells"] if submitted is not None else []:
        if not isinstance(cell, dict):
            continue
        entry = (cell.get("cell_type"), _source(cell.get("source")))
        if _grade_id(cell):
            by_grade_id.setdefault(_grade_id(cell), entry)
        if isinstance(cell.get("id"), str):
            by_cell_id.setdefault(cell["id"], entry)
    notes = []
    for cell in notebook["cells"]:
        if cell["cell_type"] == "code":
            cell["outputs"], cell["execution_count"] = [], None
        nbgrader = cell.get("metadata", {}).get("nbgrader", {})
        if not nbgrader.get("solution"):
            continue
        found = by_grade_id.get(nbgrader["grade_id"]) or by_cell_id.get(cell.get("id"))
        if found and found[0] == cell["cell_type"] and found[1] is not None:
            # a written answer is shown to the teacher as Markdown: its HTML stays text (no script of the student's
            # runs in the teacher's browser)
            cell["source"] = found[1].replace("<", "&lt;") if cell["cell_type"] == "markdown" else found[1]
        elif submitted is not None:
            notes.append(f"the answer cell {nbgrader['grade_id']} was not found in the submission (or was not text): "
                         "graded as the stub")
    return notebook, notes


def read_seed(path: str | os.PathLike) -> int:
    """The course's grading seed, from its private file.

    Parameters
    ----------
    path : path
        The file (one integer).

    Returns
    -------
    int

    Raises
    ------
    ValueError
        For a file that is not one whole number.

    Examples
    --------
    >>> import tempfile
    >>> path = Path(tempfile.mkdtemp()) / "seed"
    >>> _ = path.write_text("12345\\n")
    >>> read_seed(path)
    12345
    """
    text = Path(path).read_text().strip()
    if not text.isdigit() or len(text) > 40:
        raise ValueError(f"{path}: the grading seed should be one whole number, got {text[:40]!r}")
    return int(text)


class GradeApart(NbGraderPreprocessor):
    """nbgrader's autograde step without running the notebook: each course test cell's output is the
    verdict of :func:`irb140.exercises.grading.grade` on the answer cell above it.

    Configured by the course's ``nbgrader_config.py`` (``tools/course.py`` writes it) in place of
    nbgrader's ``Execute``.

    Attributes
    ----------
    seed_file : str
        The course's private grading seed (the hidden tests' inputs are drawn from it).
    answers_file : str
        The published solutions (``answers.py``), to flag copies of them; empty for none.
    report_folder : str
        Where each graded notebook's verdicts go as JSON (for the teacher's report).
    notebook_s : float
        Wall-clock seconds one notebook's answers may take in all (each also has its own bound).

    Examples
    --------
    In ``nbgrader_config.py``::

        c.Autograde.autograde_preprocessors = [GradeApart, ...nbgrader's others]
        c.GradeApart.seed_file = "/course/grading_seed"
    """

    seed_file = Unicode("", help="The course's grading seed file.").tag(config=True)
    answers_file = Unicode("", help="The published solutions (answers.py), to flag copies; empty for none.").tag(
        config=True)
    report_folder = Unicode("", help="Where each graded notebook's verdicts are written as JSON.").tag(config=True)
    notebook_s = Float(300.0, help="Wall-clock seconds one notebook's answers may take in all.").tag(config=True)

    def preprocess(self, nb, resources):
        student = resources["nbgrader"]["student"]
        assignment, notebook_id = resources["nbgrader"]["assignment"], resources["nbgrader"]["notebook"]
        seed = read_seed(self.seed_file) if self.seed_file else None
        published = self._published()
        catalogue = exercises()
        verdicts = []
        deadline = time.monotonic() + self.notebook_s
        code, answers = [], {}  # (the exercise of an answer cell or None, source) so far; answer cells by name
        for cell in nb.cells:
            nbgrader = cell.metadata.get("nbgrader", {})
            if utils.is_solution(cell) and cell.cell_type == "code":
                answers[nbgrader["grade_id"]] = cell
                code.append((nbgrader["grade_id"], cell.source))
            elif utils.is_grade(cell) and cell.cell_type == "code":
                name = nbgrader["grade_id"].removesuffix("_test")
                verdict = self._verdict(catalogue.get(name), answers.get(name), cell, code, seed, student,
                                        published.get(name), deadline)
                cell.outputs = self._outputs(verdict, nbgrader["grade_id"])
                if verdict is not None:
                    verdicts.append(verdict)
            elif cell.cell_type == "code" and not nbgrader:
                code.append((None, cell.source))
        if self.report_folder:
            write_json(Path(self.report_folder) / assignment / f"{student}.{notebook_id}.json",
                       {"student": student, "assignment": assignment, "notebook": notebook_id,
                        "exercises": [{"exercise": v.exercise, "points": v.points, "max_points": v.max_points,
                                       "flags": list(v.flags), "feedback": v.text()} for v in verdicts]})
        return nb, resources

    def _published(self) -> dict:
        if not self.answers_file or not Path(self.answers_file).is_file():
            return {}
        return answer_blocks(Path(self.answers_file).read_text())

    def _verdict(self, exercise, answer_cell, test_cell, code, seed, student, published, deadline):
        if exercise is None or answer_cell is None:
            return None
        points = float(test_cell.metadata["nbgrader"].get("points", exercise.points))
        unchanged = answer_cell.metadata["nbgrader"].get("checksum") == utils.compute_checksum(answer_cell)
        if unchanged or not answer_cell.source.strip():
            return not_done(exercise, points)
        left = deadline - time.monotonic()
        if left < 5:
            return replace(not_done(exercise, points), tests=(("not graded", Feedback(
                exercise.name, WRONG, f"the notebook's answers used up the {self.notebook_s:.0f} s they are given")),))
        self.log.info("grading %s of %s in a sandbox", exercise.name, student)
        try:
            prelude, checkers, cells = answer_context(code, exercise.name)
            return grade(exercise, cells, prelude, checkers, None if seed is None else exercise_seed(
                seed, student, exercise.name, "\0".join(cells)), published, points, left)
        except Exception as error:  # noqa: BLE001 - the grader's own failure: this answer's line, the class goes on
            reason = f"{NOT_GRADED}: {type(error).__name__}: {str(error)[:300]}"
            self.log.error("%s of %s: %s", exercise.name, student, reason)
            return replace(not_done(exercise, points), tests=(("not graded", Feedback(
                exercise.name, WRONG, f"{reason}; your teacher will grade it again")),), flags=(reason,))

    @staticmethod
    def _outputs(verdict, grade_id: str) -> list:
        if verdict is None:  # never run: a test cell of someone's making is not one of the course's checks
            return [nbformat.v4.new_output("error", ename="NotGraded", evalue=(
                f"{grade_id} is not one of the course's checks; grading runs only those (see the README)"),
                traceback=[])]
        return [nbformat.v4.new_output("display_data", data={"text/plain": verdict.text(), "text/html": verdict.html()}),
                nbformat.v4.new_output("execute_result", data={"text/plain": repr(float(verdict.points))},
                                       execution_count=1)]


__all__ = ["GradeApart", "MAX_ANSWER_CHARACTERS", "MAX_SUBMISSION_BYTES", "NOT_GRADED", "SubmissionError", "read_seed",
           "read_submission", "rebuild"]
