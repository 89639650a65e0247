"""The students' lab: a git-ignored working folder seeded from the lessons, and JupyterLab on it.

    python tools/lab.py start [LAB]         seed LAB (default: lab/) and run JupyterLab on it
    python tools/lab.py seed [LAB]          copy the lessons (the student versions) that LAB lacks
    python tools/lab.py reset LESSON [LAB]  put a fresh copy of one lesson (e.g. 03) back, keeping
                                            the student's version in LAB/.backup/

Seeding never overwrites a notebook that is already there, so a student's edits survive every
``make lab``; the tracked lessons are never opened, so ``git status`` stays clean. The copies it
makes are signed as trusted (they are the course's own lessons), and the lab gets a
``nbgrader_config.py`` naming the course and its exchange (``$IRB140_EXCHANGE``, default the
teacher's ``course/exchange`` in this clone), written once and then the student's. JupyterLab
listens on 127.0.0.1 only and prints its URL with the token; ``--allow-root`` is added only when
the user is root (JupyterLab refuses to start as root without it); it loads
``tools/student_jupyter/``, which turns nbgrader's teacher tools off (Create Assignment, Formgrader,
the course list): students keep the assignment list and the Validate button.
"""

from __future__ import annotations

import datetime
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LESSONS = ROOT / "notebooks"
DEFAULT_LAB = ROOT / "lab"
STUDENT_JUPYTER = ROOT / "tools" / "student_jupyter"  # Jupyter settings of the students' lab
COURSE_ID = "irb140"
STUDENT_CONFIG = '''# Written once by `make lab`; yours to edit. Where this course's assignments come from and go to
# (nbgrader fetch_assignment / submit, or the Assignment List): ask your teacher for the exchange.
c = get_config()  # noqa: F821
c.CourseDirectory.course_id = {course_id!r}
c.Exchange.root = {exchange!r}
'''


def lesson_files() -> list[Path]:
    """The lessons, relative to ``notebooks/``: the student versions (their exercise cells hold
    stubs). The solved copies stay with the teacher (``notebooks/solutions/``, or nbgrader's source
    in the graded course), never in a student's lab."""
    return [path.relative_to(LESSONS) for path in sorted(LESSONS.glob("[0-9][0-9]_*.ipynb"))]


class LabError(SystemExit):
    """A lab folder that cannot be used as it is; the message says what to change (exit status 1)."""


def lab_folder(lab: Path) -> Path:
    """``lab``, created when missing; a clear error when something else is in its place."""
    if os.path.lexists(lab) and not lab.is_dir():
        raise LabError(f"lab: {lab} is {'a broken link' if lab.is_symlink() else 'a file'}, not a folder; move it "
                       "away or name another lab folder")
    lab.mkdir(parents=True, exist_ok=True)
    return lab


def _inside(lab: Path, folder: Path) -> bool:
    """Whether ``folder`` (followed through links) is within ``lab``."""
    return folder.resolve() == lab.resolve() or lab.resolve() in folder.resolve().parents


def _create(target: Path, data: bytes):
    """Write a new file at ``target``: never through a link (a dangling one would write wherever it
    points), never over what is there (O_EXCL)."""
    descriptor = os.open(target, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o666)
    with os.fdopen(descriptor, "wb") as stream:
        stream.write(data)


def trust(paths: list[Path]) -> None:
    """Sign copied lessons as trusted (``jupyter trust``): they are the course's own notebooks."""
    import nbformat
    from nbformat.sign import NotebookNotary
    notary = NotebookNotary()
    for path in paths:
        notary.sign(nbformat.read(path, as_version=4))


def write_student_config(lab: Path, exchange: str | None = None) -> Path | None:
    """``lab/nbgrader_config.py`` for the student's nbgrader commands, when the lab has none yet
    (never over the student's own); returns it when written."""
    target = lab / "nbgrader_config.py"
    exchange = exchange or os.environ.get("IRB140_EXCHANGE") or str(ROOT / "course" / "exchange")
    try:
        _create(target, STUDENT_CONFIG.format(course_id=COURSE_ID, exchange=exchange).encode())
    except FileExistsError:
        return None
    return target


def lab_environment(environ=None) -> dict:
    """The environment JupyterLab runs in for students: their own settings, then ``tools/student_jupyter``
    (nbgrader's teacher tools off) before the environment's."""
    environ = dict(os.environ if environ is None else environ)
    paths = [str(STUDENT_JUPYTER), *filter(None, environ.get("JUPYTER_CONFIG_PATH", "").split(os.pathsep))]
    return {**environ, "JUPYTER_CONFIG_PATH": os.pathsep.join(paths)}


def seed(lab: Path = DEFAULT_LAB, report=print) -> list[Path]:
    """Copy into ``lab`` every lesson it does not have yet, signed as trusted, and the student's
    ``nbgrader_config.py`` when it has none; returns what was copied. Whatever is already at a
    lesson's name (the student's notebook, a link, a folder) is left as it is, and ``report``
    says why for what is not a notebook."""
    lab = lab_folder(lab)
    copied = []
    for relative in lesson_files():
        target = lab / relative
        if target.parent != lab:
            if os.path.lexists(target.parent) and not target.parent.is_dir():
                report(f"skipped {relative}: {target.parent} is not a folder")
                continue
            target.parent.mkdir(parents=True, exist_ok=True)
            if not _inside(lab, target.parent):
                report(f"skipped {relative}: {target.parent} leads outside {lab}")
                continue
        if os.path.lexists(target):
            if target.is_symlink() and not target.exists():
                report(f"left {target} as it is: a link to a missing file (remove it to get the lesson)")
            elif target.is_dir():
                report(f"left {target} as it is: a folder, not a lesson (move it away to get the lesson)")
            continue
        _create(target, (LESSONS / relative).read_bytes())
        copied.append(target)
    trust(copied)
    write_student_config(lab)
    return copied


def backup_path(folder: Path, stem: str) -> Path:
    """A backup file name in ``folder`` that no earlier backup has: the time to the microsecond,
    then -2, -3 ... should two resets fall in the same microsecond (created here, empty)."""
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S-%f")
    for count in range(1, 10_000):
        candidate = folder / f"{stem}-{stamp}{'' if count == 1 else f'-{count}'}.ipynb"
        try:
            _create(candidate, b"")
            return candidate
        except FileExistsError:
            continue
    raise LabError(f"lab reset: {folder} holds too many backups of {stem}; clear some")


def reset(lesson: str, lab: Path = DEFAULT_LAB) -> Path:
    """A fresh copy of lesson ``lesson`` ("03", or its file name) in ``lab``; the student's version
    goes to ``lab/.backup/<name>-<time>.ipynb`` first, so nothing is lost. A lesson that is a link
    is backed up through the link and then replaced by a file: the file it pointed to is never
    written."""
    names = [p for p in lesson_files() if p.parent == Path(".")]
    matches = [p for p in names if lesson and (p.name.startswith(f"{lesson}_") or p.name == lesson)]
    if len(matches) != 1:
        raise LabError(f"lab reset: no single lesson {lesson!r}; give its number, one of "
                       f"{', '.join(p.name[:2] for p in names)}")
    lab = lab_folder(lab)
    target = lab / matches[0]
    if target.is_dir() and not target.is_symlink():
        raise LabError(f"lab reset: {target} is a folder, not a lesson; move it away first")
    if target.exists():  # the student's version (through a link too)
        folder = lab / ".backup"
        if os.path.lexists(folder) and not folder.is_dir():
            raise LabError(f"lab reset: {folder} is not a folder, so nothing can be backed up there; move it away")
        folder.mkdir(exist_ok=True)
        backup = backup_path(folder, target.stem)
        backup.write_bytes(target.read_bytes())
        print(f"your version is kept as {backup}")
    fresh = lab / f".{target.name}.{os.getpid()}.tmp"
    fresh.unlink(missing_ok=True)
    _create(fresh, (LESSONS / matches[0]).read_bytes())
    os.replace(fresh, target)  # replaces a link itself, never the file it points to
    trust([target])
    return target


def jupyter_command(lab: Path, jupyter: str, port: int | None = None, open_browser: bool = True) -> list[str]:
    """The JupyterLab command line of ``make lab``."""
    command = [jupyter, "lab", "--ip=127.0.0.1", f"--ServerApp.root_dir={lab}"]
    if port is not None:
        command.append(f"--port={port}")
    if not open_browser:
        command.append("--no-browser")
    if os.geteuid() == 0:
        command.append("--allow-root")
    return command


def main(argv: list[str]) -> int:
    action = argv[0] if argv else "start"
    if action == "reset":
        if len(argv) < 2 or not argv[1].strip():
            raise LabError("lab reset: name the lesson, e.g. make lab-reset LESSON=03")
        lab = Path(argv[2]) if len(argv) > 2 else DEFAULT_LAB
        print(f"fresh copy: {reset(argv[1], lab)}")
        return 0
    if action not in ("start", "seed"):
        raise LabError(f"lab: unknown action {action!r}; use start, seed or reset")
    lab = Path(argv[1]) if len(argv) > 1 else DEFAULT_LAB
    copied = seed(lab)
    print(f"lab folder {lab}: {len(copied)} lesson(s) copied, {len(lesson_files()) - len(copied)} kept as they were")
    if action == "seed":
        return 0
    jupyter = str(Path(sys.executable).parent / "jupyter")
    command = jupyter_command(lab, jupyter)
    print("starting:", " ".join(command), "(open the http://127.0.0.1:... URL with the token it prints)", flush=True)
    os.execve(jupyter, command, lab_environment())


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
