"""The graded course, as a department runs it with nbgrader: release, exchange, collect, grade, return.

    python tools/course.py source [COURSE]       nbgrader's source notebooks, built once from the lessons
    python tools/course.py release [COURSE]      the sources, the student versions (generate_assignment) and
                                                 release_assignment to the exchange
    python tools/course.py collect [COURSE]      collect every lesson's submissions from the exchange
    python tools/course.py autograde [COURSE]    grade COURSE/submitted/<student>/<lesson>/ apart from the
                                                 students, write the feedback pages, COURSE/grades.csv and
                                                 COURSE/grading/report.csv
    python tools/course.py grades [COURSE]       COURSE/grades.csv again, after the written answers were marked
    python tools/course.py return [COURSE]       release_feedback: the feedback pages back through the exchange
    python tools/course.py formgrader [COURSE]   JupyterLab in COURSE with nbgrader's teacher tools (manual grading)

    options: --exchange=DIR (the exchange's root; default COURSE/exchange, or $IRB140_EXCHANGE), --force
    (source and release: rebuild sources that were edited by hand; or $IRB140_FORCE non-empty)

COURSE (default ``course/``, git-ignored) is an nbgrader course folder: ``source/<lesson>/``,
``release/<lesson>/`` (what students get), ``submitted/<student>/<lesson>/`` (what they handed in),
``autograded/``, ``feedback/``, ``gradebook.db``, its ``nbgrader_config.py`` (written here) and
``grading_seed`` (private: the hidden tests' inputs are drawn from it; never in the release).

Sources are built from the lessons, ``notebooks/solutions/answers.py`` and
``notebooks/solutions/rubrics.md``: each checked exercise becomes a solution cell (the lesson's
stub, then the answer between ``### BEGIN SOLUTION`` and ``### END SOLUTION``) and a locked test
cell with the exercise's points, whose code is the lesson's check (the feedback students see in
class); each open question gets a manually graded answer cell with its points, its rubric as the
solution. A source a teacher has edited is kept (``--force`` rebuilds it).

Grading never runs a notebook: :mod:`irb140.exercises.autograde` rebuilds each submission from the
release (only the answer cells' text is read) and grades every answer in a bubblewrap sandbox, one
student and one exercise at a time, on the lesson's inputs and on inputs drawn from the seed.
"""

from __future__ import annotations

import ast
import copy
import csv
import hashlib
import json
import os
import re
import secrets
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))
from make_solutions import ANSWERS, exercise_cells, lessons, read_answers  # noqa: E402

DEFAULT_COURSE = ROOT / "course"
RUBRICS = ROOT / "notebooks" / "solutions" / "rubrics.md"
COURSE_ID = "irb140"
STUDENT_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,63}$")
BUILT = ".built.json"  # the hashes of the sources as last built (an edited source differs)

CONFIG = '''# Written by tools/course.py: the course's nbgrader settings. Edit freely; `make assignments` rewrites
# only the lines between the markers below.
c = get_config()  # noqa: F821
# --- tools/course.py begin ---
c.CourseDirectory.root = {root!r}
c.CourseDirectory.course_id = {course_id!r}
c.Exchange.root = {exchange!r}
c.CourseDirectory.db_assignments = {assignments!r}
# the lesson's own stub stays in place of the solution: the student version runs top to bottom
c.ClearSolutions.code_stub = {{"python": ""}}
c.ClearSolutions.text_stub = "YOUR ANSWER HERE"
# students' text is shown to the teacher (Formgrader, feedback): as text, never as live HTML
c.HTMLExporter.sanitize_html = True
# grading runs no notebook: each answer is graded apart, in a sandbox (irb140.exercises.autograde)
from nbgrader.converters import Autograde  # noqa: E402
from irb140.exercises.autograde import GradeApart  # noqa: E402
c.Autograde.autograde_preprocessors = [GradeApart if step.__name__ == "Execute" else step
                                       for step in Autograde.class_traits()["autograde_preprocessors"].default()]
c.GradeApart.seed_file = {seed!r}
c.GradeApart.answers_file = {answers!r}
c.GradeApart.report_folder = {report!r}
# --- tools/course.py end ---
'''


class CourseError(SystemExit):
    """A course step that cannot run: the message says why (exit status 1)."""


# --- the source notebooks ------------------------------------------------------------------------------

def _nbgrader(kind: str, name: str, **extra) -> dict:
    return {"nbgrader": {"grade": kind in ("test", "answer"), "solution": kind in ("solution", "answer"),
                         "locked": kind == "test", "grade_id": name, "schema_version": 3, **extra}}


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


def test_source(call: str) -> str:
    """The code of an exercise's test cell: the lesson's check, which shows feedback in class.

    The grade does not come from running it: grading rebuilds the notebook from the release and grades
    the answer cell apart (irb140.exercises.autograde)."""
    return ("# In class this shows the check's feedback. Graded, your answer cell above runs on its own (with the\n"
            "# lesson's imports and your earlier answers' functions), on the lesson's inputs and on inputs drawn\n"
            "# when grading: compute from the names the exercise gives, do not type numbers in.\n" + call)


def read_rubrics(path: Path | None = None) -> dict[str, tuple[float, str]]:
    """The open questions' points and rubrics: ``## name (N points)`` sections of ``rubrics.md``."""
    path = path or RUBRICS
    text = path.read_text()
    marks = list(re.finditer(r"^## (\w+) \((\d+(?:\.\d+)?) points?\)\s*$", text, re.M))
    rubrics = {}
    for mark, following in zip(marks, marks[1:] + [None]):
        if mark.group(1) in rubrics:
            raise CourseError(f"{path}: the question {mark.group(1)!r} appears twice")
        body = text[mark.end():following.start() if following else len(text)].strip()
        rubrics[mark.group(1)] = (float(mark.group(2)), body)
    return rubrics


def question_cells(notebook: dict) -> list[tuple[int, str]]:
    """(cell index, question name) of each open question of a lesson (``"question"`` in its metadata)."""
    return [(k, cell["metadata"]["question"]) for k, cell in enumerate(notebook["cells"])
            if cell.get("metadata", {}).get("question")]


def source_notebook(lesson: dict, answers: dict[str, str], rubrics: dict, points: dict[str, float]) -> dict:
    """The nbgrader source notebook of a lesson (notebook JSON)."""
    notebook = copy.deepcopy(lesson)
    cells = []
    exercises, questions = dict(exercise_cells(notebook)), dict(question_cells(notebook))
    for index, cell in enumerate(notebook["cells"]):
        if cell["cell_type"] == "code":
            cell["outputs"], cell["execution_count"] = [], None
        name = exercises.get(index)
        question = questions.get(index)
        if name is not None:
            stub, call = _check_call("".join(cell["source"]))
            answer, _ = _check_call(answers[name])
            solution = dict(cell, source=f"{stub}\n### BEGIN SOLUTION\n{answer}\n### END SOLUTION\n")
            solution["metadata"] = {**{k: v for k, v in cell["metadata"].items() if k != "exercise"},
                                    **_nbgrader("solution", name)}
            cells.append(solution)
            cells.append({"cell_type": "code", "execution_count": None, "id": f"{cell.get('id', name)}-test"[:64],
                          "metadata": {**_nbgrader("test", f"{name}_test", points=points[name]), "tags": []},
                          "outputs": [], "source": test_source(call)})
            continue
        cells.append(cell)
        if question is not None:
            if question not in rubrics:
                raise CourseError(f"no rubric '## {question} (N points)' in {RUBRICS.name} for the question cell {index}")
            worth, rubric = rubrics[question]
            cells.append({"cell_type": "markdown", "id": f"{cell.get('id', question)}-answer"[:64],
                          "metadata": _nbgrader("answer", f"{question}_answer", points=worth),
                          "source": f"### BEGIN SOLUTION\n**Rubric ({worth:g} points).** {rubric}\n### END SOLUTION\n"})
    notebook["cells"] = cells
    return notebook


def _digest(data: str) -> str:
    return hashlib.sha256(data.encode()).hexdigest()


def build_source(course: Path, force: bool = False, report=print) -> list[str]:
    """COURSE/source/<lesson>/<lesson>.ipynb for every lesson; a source edited since it was built is kept
    (``force`` rebuilds it). Returns the lessons' names."""
    from irb140.exercises.grading import exercises
    answers, rubrics = read_answers(), read_rubrics()
    points = {name: exercise.points for name, exercise in exercises().items()}
    built_file = course / "source" / BUILT
    built = json.loads(built_file.read_text()) if built_file.is_file() else {}
    names = []
    for path in lessons():
        target = course / "source" / path.stem / path.name
        names.append(path.stem)
        text = json.dumps(source_notebook(json.loads(path.read_text()), answers, rubrics, points), indent=1,
                          ensure_ascii=False) + "\n"
        current = _digest(target.read_text()) if target.exists() else None
        if current is not None and not force and current not in (built.get(path.stem), _digest(text)):
            report(f"kept {target}: edited since it was built (--force, or FORCE=1 for make, rebuilds it)")
            continue
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(text)
        built[path.stem] = _digest(text)
    built_file.write_text(json.dumps(built, indent=1, sort_keys=True) + "\n")
    return names


def write_config(course: Path, exchange: Path, names: list[str]) -> Path:
    """The course's nbgrader_config.py: the block between its markers rewritten, the rest kept."""
    config = course / "nbgrader_config.py"
    block = CONFIG.format(root=str(course.resolve()), course_id=COURSE_ID, exchange=str(exchange.resolve()),
                          assignments=[{"name": name} for name in names], seed=str((course / "grading_seed").resolve()),
                          answers=str(ANSWERS), report=str((course / "grading").resolve()))
    if config.is_file():
        old = config.read_text()
        begin, end = "# --- tools/course.py begin ---", "# --- tools/course.py end ---\n"
        if begin in old and end in old:
            new_block = block[block.index(begin):block.index(end) + len(end)]
            block = old[:old.index(begin)] + new_block + old[old.index(end) + len(end):]
    config.write_text(block)
    return config


def ensure_seed(course: Path) -> Path:
    """COURSE/grading_seed: made once, readable by the teacher only."""
    seed = course / "grading_seed"
    if not seed.exists():
        descriptor = os.open(seed, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(descriptor, "w") as stream:
            stream.write(f"{secrets.randbelow(2**63)}\n")
    return seed


def prepare(course: Path, exchange: Path | None, force: bool = False) -> list[str]:
    names = build_source(course, force)
    exchange = exchange or course / "exchange"
    exchange.mkdir(parents=True, exist_ok=True)
    write_config(course, exchange, names)
    ensure_seed(course)
    shutil.copyfile(RUBRICS, course / "rubrics.md")
    return names


# --- nbgrader's steps --------------------------------------------------------------------------------------

def nbgrader(course: Path, *arguments: str, check: bool = True) -> subprocess.CompletedProcess:
    """Run one nbgrader command in the course folder; a clear error with its output if it fails."""
    # nbgrader runs alembic (its database migrations) from PATH: this environment's bin/ first
    environment = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    result = subprocess.run([sys.executable, "-m", "nbgrader", *arguments], cwd=course, capture_output=True,
                            text=True, env=environment)
    if check and result.returncode != 0:
        raise CourseError(f"nbgrader {' '.join(arguments)} failed ({result.returncode}):\n"
                          f"{(result.stdout + result.stderr)[-3000:]}")
    return result


def release(course: Path, names: list[str] | None = None, exchange: Path | None = None, force: bool = False) -> list[str]:
    """The student versions (COURSE/release/), released to the exchange."""
    built = prepare(course, exchange, force)
    for name in names or built:
        nbgrader(course, "generate_assignment", name, "--force")
        nbgrader(course, "release_assignment", name, "--force")
    return names or built


def collect(course: Path) -> list[str]:
    """Every lesson's submissions from the exchange into COURSE/submitted/."""
    names = [path.stem for path in lessons()]
    for name in names:
        nbgrader(course, "collect", name, "--update")
    return names


def _submissions(course: Path, report=print) -> list[tuple[str, str, Path]]:
    """(student, lesson, folder) of each submission; odd names are said and skipped."""
    submitted, known = course / "submitted", {path.stem for path in lessons()}
    if not submitted.is_dir():
        raise CourseError(f"autograde: no submissions in {submitted} (one folder per student, each holding "
                          "<lesson>/<lesson>.ipynb; `make collect` fetches them from the exchange)")
    found = []
    for student in sorted(submitted.iterdir()):
        if not student.is_dir() or not STUDENT_ID.match(student.name):
            report(f"skipped {student.name!r}: not a student folder (a name of letters, digits, '.', '_', '-')")
            continue
        for folder in sorted(student.iterdir()):
            if folder.name in known and folder.is_dir():
                found.append((student.name, folder.name, folder))
    return found


def stage(course: Path, report=print) -> list[tuple[str, str]]:
    """COURSE/autograde/submitted/: every submission rebuilt from the release (only its answer cells'
    text read), what nbgrader then grades; the teacher's collected copies are never written."""
    from irb140.exercises.autograde import read_submission, rebuild, SubmissionError
    staging = course / "autograde" / "submitted"
    if staging.exists():
        shutil.rmtree(staging)
    staged = []
    for student, lesson, folder in _submissions(course, report):
        release_path = course / "release" / lesson / f"{lesson}.ipynb"
        if not release_path.is_file():
            report(f"skipped {student}/{lesson}: no release of {lesson} (run `make assignments`)")
            continue
        try:
            submitted = read_submission(folder / f"{lesson}.ipynb")
        except SubmissionError as error:
            report(f"{student}/{lesson}: {error}; graded as the untouched release")
            submitted = None
        except Exception as error:  # noqa: BLE001 - one odd file is its student's 0, not the class's stop
            report(f"{student}/{lesson}: the file could not be read ({type(error).__name__}); graded as the untouched "
                   "release")
            submitted = None
        try:
            notebook, notes = rebuild(json.loads(release_path.read_text()), submitted)
        except Exception as error:  # noqa: BLE001 - one odd submission is its student's 0, not the class's stop
            notebook, notes = rebuild(json.loads(release_path.read_text()), None)
            notes = [f"its answers could not be read ({type(error).__name__}); graded as the untouched release"]
        for note in notes:
            report(f"{student}/{lesson}: {note}")
        target = staging / student / lesson
        target.mkdir(parents=True)
        (target / f"{lesson}.ipynb").write_text(json.dumps(notebook, ensure_ascii=True))
        for name, text in _handed_in_with(folder).items():
            (target / name).write_text(text)
        staged.append((student, lesson))
    return staged


def _handed_in_with(folder: Path) -> dict[str, str]:
    """The submission's timestamp (when it parses as one) and feedback key (when it is one), as text."""
    from nbgrader.utils import parse_utc
    kept = {}
    for name, pattern in (("timestamp.txt", r"[0-9][0-9 :.+TZUC-]{9,40}"), ("submission_secret.txt", r"[0-9A-Za-z_-]{1,200}")):
        path = folder / name
        if not path.is_file() or path.is_symlink():
            continue
        text = path.read_bytes()[:300].decode("ascii", "replace").strip()
        if not re.fullmatch(pattern, text):
            continue
        if name == "timestamp.txt":
            try:
                parse_utc(text)
            except Exception:  # noqa: BLE001 - whatever does not parse is no timestamp
                continue
        kept[name] = text
    return kept


def autograde(course: Path, report=print) -> list[dict]:
    """Grade every submission apart (see the module docstring), write the feedback pages, the grades file
    COURSE/grades.csv and the teacher's report COURSE/grading/report.csv; returns the grades' rows."""
    from irb140.exercises.sandbox import sandbox_problem
    course = course.resolve()
    if not (course / "nbgrader_config.py").is_file():
        raise CourseError(f"autograde: {course} has no nbgrader_config.py; run `make assignments` first")
    problem = sandbox_problem()
    if problem:
        raise CourseError(f"autograde: {problem}")
    staged = stage(course, report)
    if (course / "grading").is_dir():
        shutil.rmtree(course / "grading")
    option = "--CourseDirectory.submitted_directory=autograde/submitted"
    missing = []
    for lesson in sorted({lesson for _, lesson in staged}):
        result = nbgrader(course, "autograde", lesson, "--create", "--force", option, check=False)
        graded = {s for s, l in staged if l == lesson and (course / "autograded" / s / l / f"{l}.ipynb").is_file()}
        for student in sorted({s for s, l in staged if l == lesson} - graded):
            report(f"{student}/{lesson}: not graded; nbgrader said: {(result.stdout + result.stderr)[-600:]}")
            missing.append(f"{student}/{lesson}")
        nbgrader(course, "generate_feedback", lesson, "--force", option)
    rows = export(course)
    if missing:  # after everything else is written: the teacher sees the rest
        raise CourseError(f"autograde: {len(missing)} notebook(s) not graded ({', '.join(missing)}); see above, then "
                          "run `make autograde` again")
    return rows


def export(course: Path) -> list[dict]:
    """COURSE/grades.csv from the gradebook (the automatic points and the teacher's marks of the written
    answers), and the report COURSE/grading/report.csv; returns the grades' rows."""
    nbgrader(course, "export", "--to", str(course / "grades.csv"))
    write_report(course)
    with open(course / "grades.csv", newline="") as stream:
        return list(csv.DictReader(stream))


def write_report(course: Path) -> Path:
    """COURSE/grading/report.csv: every exercise of every graded notebook, its points and flags."""
    rows = []
    for path in sorted((course / "grading").glob("*/*.json")):
        data = json.loads(path.read_text())
        for entry in data["exercises"]:
            rows.append({"student_id": data["student"], "assignment": data["assignment"],
                         "exercise": entry["exercise"], "points": entry["points"], "max_points": entry["max_points"],
                         "flags": " | ".join(entry["flags"])})
    target = course / "grading" / "report.csv"
    target.parent.mkdir(parents=True, exist_ok=True)
    with open(target, "w", newline="") as stream:
        writer = csv.DictWriter(stream, ["student_id", "assignment", "exercise", "points", "max_points", "flags"])
        writer.writeheader()
        writer.writerows(rows)
    return target


def return_feedback(course: Path, report=print) -> list[str]:
    """The feedback pages to the students, through the exchange (nbgrader release_feedback), one
    student at a time; a submission that did not come through the exchange (no timestamp and key of
    its own) is said, for the teacher to hand its page over. Returns "student/lesson" of each released."""
    released = []
    for lesson in sorted({p.name for p in (course / "feedback").glob("*/*") if p.is_dir()}):
        folders = sorted(p for p in (course / "feedback").glob(f"*/{lesson}") if p.is_dir())
        outside = [f for f in folders if not all((f / name).is_file() for name in ("timestamp.txt", "submission_secret.txt"))]
        for folder in outside:
            report(f"{folder.parent.name}/{lesson}: handed in outside the exchange; give them {folder} yourself")
        if len(outside) == len(folders):
            continue
        skip = ",".join(f.parent.name for f in outside)
        nbgrader(course, "release_feedback", lesson, *([f"--CourseDirectory.student_id_exclude={skip}"] if skip else []))
        released += [f"{f.parent.name}/{lesson}" for f in folders if f not in outside]
    return released


def formgrader(course: Path) -> None:
    """JupyterLab in the course folder with nbgrader's teacher tools (Formgrader, Create Assignment)."""
    sys.path.insert(0, str(ROOT / "tools"))
    from lab import jupyter_command
    jupyter = str(Path(sys.executable).parent / "jupyter")
    command = jupyter_command(course, jupyter)
    print("starting:", " ".join(command), "(Formgrader: the Nbgrader menu)", flush=True)
    os.chdir(course)
    os.execv(jupyter, command)


def main(argv: list[str]) -> int:
    words = [a for a in argv if not a.startswith("--")]
    options = [a for a in argv if a.startswith("--")]
    exchange = next((Path(o.split("=", 1)[1]) for o in options if o.startswith("--exchange=")), None)
    if exchange is None and os.environ.get("IRB140_EXCHANGE"):  # make assignments EXCHANGE=...
        exchange = Path(os.environ["IRB140_EXCHANGE"])
    if os.environ.get("IRB140_FORCE"):  # make assignments FORCE=1
        options.append("--force")
    unknown = [o for o in options if o != "--force" and not o.startswith("--exchange=")]
    if unknown:
        raise CourseError(f"course: unknown option {unknown[0]!r}; use --force or --exchange=DIR")
    action = words[0] if words else "release"
    course = Path(words[1] if len(words) > 1 and words[1] else DEFAULT_COURSE)
    actions = ("source", "release", "collect", "autograde", "grades", "return", "formgrader")
    if action not in actions:
        raise CourseError(f"course: unknown action {action!r}; use {', '.join(actions)}")
    if course.exists() and not course.is_dir():
        raise CourseError(f"course: {course} is a file, not a course folder; move it away or name another folder")
    course.mkdir(parents=True, exist_ok=True)
    course = course.resolve()
    if action == "source":
        print(f"{course / 'source'}: {len(prepare(course, exchange, '--force' in options))} lessons")
    elif action == "release":
        names = release(course, exchange=exchange, force="--force" in options)
        print(f"{course / 'release'}: {len(names)} lessons, the student versions, released to the exchange")
    elif action == "collect":
        collect(course)
        print(f"submissions collected into {course / 'submitted'}")
    elif action == "autograde":
        for row in autograde(course):
            print(f"{row['student_id']:>16s}  {row['assignment']:28s} {float(row['score']):5.1f} / "
                  f"{float(row['max_score']):.0f}")
        print(f"scores in {course / 'grades.csv'}; per exercise, with what was flagged, in "
              f"{course / 'grading' / 'report.csv'}; feedback pages in {course / 'feedback'}")
        from irb140.exercises.autograde import NOT_GRADED
        with open(course / "grading" / "report.csv", newline="") as stream:
            failed = [row for row in csv.DictReader(stream) if row["flags"].startswith(NOT_GRADED)]
        for row in failed:
            print(f"{row['student_id']}/{row['assignment']} {row['exercise']}: {row['flags']}")
        if failed:
            print(f"{len(failed)} answer(s) could not be graded (above); run `make autograde` again once fixed")
            return 1
    elif action == "grades":
        rows = export(course)
        print(f"{len(rows)} rows in {course / 'grades.csv'}, with the marks given in Formgrader")
    elif action == "return":
        print(f"feedback released through the exchange: {', '.join(return_feedback(course)) or 'none'}")
    else:
        formgrader(course)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
