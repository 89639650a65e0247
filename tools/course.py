"""The graded course, the way Jupyter courses grade: nbgrader.

    python tools/course.py source [COURSE]             nbgrader's source notebooks, built from the lessons
    python tools/course.py release [COURSE]            source, then nbgrader generate_assignment: the student versions
    python tools/course.py autograde [COURSE]          nbgrader autograde and generate_feedback of every
                                                       submission, then the scores in COURSE/grades.csv

COURSE (default ``course/``, git-ignored) is an nbgrader course folder: ``source/<lesson>/``,
``release/<lesson>/`` (what students get), ``submitted/<student>/<lesson>/`` (what they hand in),
``autograded/``, ``feedback/`` (nbgrader's HTML feedback) and ``gradebook.db``.

The source notebooks are built, never edited by hand, from the lessons and
``notebooks/solutions/answers.py`` (the same blocks ``make solutions`` uses). Each exercise cell
becomes two cells:

* a **solution cell**: the lesson's stub, then ``### BEGIN SOLUTION`` / the answer /
  ``### END SOLUTION``. nbgrader's code stub is empty here, so ``generate_assignment`` leaves
  exactly the lesson's stub: the student version runs top to bottom and says *not done yet*;
* an **autograded test cell** (locked, with points): ``grade(check_..., ...)`` from
  :mod:`irb140.exercises`, which shows the checker's feedback and ends with the points earned
  (nbgrader's partial credit), and for some exercises **hidden tests** on another robot that the
  students never see.

The course's ``nbgrader_config.py`` is written by ``source``; every nbgrader step runs in COURSE.
"""

from __future__ import annotations

import ast
import copy
import csv
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))
from make_solutions import exercise_cells, lessons, read_answers  # noqa: E402

DEFAULT_COURSE = ROOT / "course"
POINTS = 1
# Hidden tests: the same check on a robot the student never saw (their code must not assume one).
HIDDEN = {
    "rnea": ("from irb140.arms import datasheet", "check_rnea(my_rnea, datasheet())"),
    "mass_matrix": ("from irb140.arms import planar_2link", "check_mass_matrix(mass_matrix, planar_2link())"),
    "gravity_and_coriolis": ("from irb140.arms import planar_2link",
                             "check_gravity_and_coriolis(gravity_and_coriolis, planar_2link())"),
    "forward_kinematics": ("", "check_forward_kinematics(flange_pose, [(0.1, 0.2, 1.5707963267948966, 0.3), "
                               "(0.25, 0.0, 0.0, 0.0), (0.0, 0.1, -1.5707963267948966, -0.4)])"),
}

CONFIG = '''# Written by tools/course.py (python tools/course.py source): the course's nbgrader settings.
c = get_config()  # noqa: F821
c.CourseDirectory.root = {root!r}
c.CourseDirectory.db_assignments = {assignments!r}
# the lesson's own stub stays in place of the solution: the student version runs top to bottom
c.ClearSolutions.code_stub = {{"python": ""}}
c.ClearSolutions.text_stub = ""
c.ExecutePreprocessor.timeout = 600  # some lessons have cells of a minute on two cores
c.Execute.timeout = 600
'''


class CourseError(SystemExit):
    """A course step that cannot run: the message says why (exit status 1)."""


def _nbgrader(kind: str, name: str, **extra) -> dict:
    return {"nbgrader": {"grade": kind == "test", "solution": kind == "solution", "locked": kind == "test",
                         "grade_id": name, "schema_version": 3, **extra}}


def _check_call(source: str) -> tuple[str, str]:
    """Split an exercise cell into (the code before its final ``check_...(...)`` call, that call)."""
    tree = ast.parse(source)
    last = tree.body[-1] if tree.body else None
    if not (isinstance(last, ast.Expr) and isinstance(last.value, ast.Call) and isinstance(last.value.func, ast.Name)
            and last.value.func.id.startswith("check_")):
        raise CourseError(f"an exercise cell must end with its check_...(...) call; this one ends with: "
                          f"{source.strip().splitlines()[-1] if source.strip() else '(nothing)'}")
    lines = source.splitlines()
    return "\n".join(lines[:last.lineno - 1]).rstrip(), ast.get_source_segment(source, last)


def _graded(call: str) -> str:
    """``check_x(a, b)`` as ``grade(check_x, a, b, points=POINTS)``."""
    node = ast.parse(call, mode="eval").body
    arguments = [ast.unparse(a) for a in node.args] + [f"{k.arg}={ast.unparse(k.value)}" for k in node.keywords]
    return f"grade({', '.join([node.func.id, *arguments, f'points={POINTS}'])})"


def test_source(name: str, call: str) -> str:
    """The autograded cell of exercise ``name`` (its score is the cell's value)."""
    lines = ["from irb140.exercises import grade", "", f"score = {_graded(call)}"]
    if name in HIDDEN:
        imports, hidden = HIDDEN[name]
        lines += ["### BEGIN HIDDEN TESTS", *([imports] if imports else []),
                  f"score = min(score, {_graded(hidden)})", "### END HIDDEN TESTS"]
    return "\n".join(lines + ["score"])


def source_notebook(lesson: dict, answers: dict[str, str]) -> dict:
    """The nbgrader source notebook of a lesson (module text)."""
    notebook = copy.deepcopy(lesson)
    cells = []
    marked = dict(exercise_cells(notebook))
    for index, cell in enumerate(notebook["cells"]):
        if cell["cell_type"] == "code":
            cell["outputs"], cell["execution_count"] = [], None
        name = marked.get(index)
        if name is None:
            cells.append(cell)
            continue
        stub, call = _check_call("".join(cell["source"]))
        answer, _ = _check_call(answers[name])
        solution = dict(cell, source=f"{stub}\n### BEGIN SOLUTION\n{answer}\n### END SOLUTION\n")
        solution["metadata"] = {**{k: v for k, v in cell["metadata"].items() if k != "exercise"},
                                **_nbgrader("solution", name)}
        cells.append(solution)
        cells.append({"cell_type": "code", "execution_count": None, "id": f"{cell.get('id', name)}-test"[:64],
                      "metadata": {**_nbgrader("test", f"{name}_test", points=POINTS), "tags": []},
                      "outputs": [], "source": test_source(name, call)})
    notebook["cells"] = cells
    return notebook


def build_source(course: Path) -> list[str]:
    """COURSE/source/<lesson>/<lesson>.ipynb for every lesson, and the course's nbgrader_config.py."""
    answers = read_answers()
    names = []
    for path in lessons():
        folder = course / "source" / path.stem
        folder.mkdir(parents=True, exist_ok=True)
        notebook = source_notebook(json.loads(path.read_text()), answers)
        (folder / path.name).write_text(json.dumps(notebook, indent=1, ensure_ascii=False) + "\n")
        names.append(path.stem)
    assignments = [{"name": name} for name in names]
    (course / "nbgrader_config.py").write_text(CONFIG.format(root=str(course.resolve()), assignments=assignments))
    return names


def nbgrader(course: Path, *arguments: str) -> subprocess.CompletedProcess:
    """Run one nbgrader command in the course folder; a clear error with its output if it fails."""
    # nbgrader runs alembic (its database migrations) from PATH: this environment's bin/ first
    environment = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    result = subprocess.run([sys.executable, "-m", "nbgrader", *arguments], cwd=course, capture_output=True,
                            text=True, env=environment)
    if result.returncode != 0:
        raise CourseError(f"nbgrader {' '.join(arguments)} failed ({result.returncode}):\n"
                          f"{(result.stdout + result.stderr)[-3000:]}")
    return result


def release(course: Path, names: list[str] | None = None) -> list[str]:
    """The student versions, by nbgrader's generate_assignment, in COURSE/release/."""
    built = build_source(course)
    for name in names or built:
        nbgrader(course, "generate_assignment", name, "--force")
    return names or built


def autograde(course: Path) -> list[dict]:
    """Autograde and give feedback on every submission in COURSE/submitted/; the scores (one row per
    student and lesson) are written to COURSE/grades.csv and returned."""
    submitted = course / "submitted"
    if not submitted.is_dir():
        raise CourseError(f"autograde: no submissions in {submitted} (one folder per student, each holding "
                          "<lesson>/<lesson>.ipynb)")
    lessons_handed_in = sorted({p.name for student in submitted.iterdir() if student.is_dir() for p in student.iterdir()
                                if p.is_dir()})
    for name in lessons_handed_in:
        nbgrader(course, "autograde", name, "--create", "--force")
        nbgrader(course, "generate_feedback", name, "--force")
    nbgrader(course, "export", "--to", str(course / "grades.csv"))
    with open(course / "grades.csv", newline="") as stream:
        return list(csv.DictReader(stream))


def main(argv: list[str]) -> int:
    action = argv[0] if argv else "release"
    course = Path(argv[1]) if len(argv) > 1 else DEFAULT_COURSE
    if action not in ("source", "release", "autograde"):
        raise CourseError(f"course: unknown action {action!r}; use source, release or autograde")
    if course.exists() and not course.is_dir():
        raise CourseError(f"course: {course} is a file, not a course folder; move it away or name another folder")
    course.mkdir(parents=True, exist_ok=True)
    if action == "source":
        print(f"{course / 'source'}: {len(build_source(course))} lessons")
    elif action == "release":
        print(f"{course / 'release'}: {len(release(course))} lessons, the student versions")
    else:
        rows = autograde(course)
        for row in rows:
            print(f"{row['student_id']:>16s}  {row['assignment']:28s} {float(row['score']):5.1f} / "
                  f"{float(row['max_score']):.0f}")
        print(f"scores in {course / 'grades.csv'}, feedback (HTML) in {course / 'feedback'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
