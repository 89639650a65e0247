"""The students' lab: a git-ignored working folder seeded from the lessons, and JupyterLab on it.

    python tools/lab.py start [LAB]         seed LAB (default: lab/) and run JupyterLab on it
    python tools/lab.py seed [LAB]          copy the lessons (and solved copies) that LAB lacks
    python tools/lab.py reset LESSON [LAB]  put a fresh copy of one lesson (e.g. 03) back, keeping
                                            the student's version in LAB/.backup/

Seeding never overwrites a notebook that is already there, so a student's edits survive every
``make lab``; the tracked lessons are never opened, so ``git status`` stays clean. JupyterLab
listens on 127.0.0.1 only and prints its URL with the token; ``--allow-root`` is added only when
the user is root (JupyterLab refuses to start as root without it).
"""

from __future__ import annotations

import os
import shutil
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LESSONS = ROOT / "notebooks"
DEFAULT_LAB = ROOT / "lab"


def lesson_files() -> list[Path]:
    """The lessons and their solved copies, relative to ``notebooks/``."""
    found = sorted(LESSONS.glob("[0-9][0-9]_*.ipynb")) + sorted((LESSONS / "solutions").glob("[0-9][0-9]_*.ipynb"))
    return [path.relative_to(LESSONS) for path in found]


def seed(lab: Path = DEFAULT_LAB) -> list[Path]:
    """Copy into ``lab`` every lesson it does not have yet; returns what was copied."""
    copied = []
    for relative in lesson_files():
        target = lab / relative
        if not target.exists():
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(LESSONS / relative, target)
            copied.append(target)
    return copied


def reset(lesson: str, lab: Path = DEFAULT_LAB) -> Path:
    """A fresh copy of lesson ``lesson`` ("03", or its file name) in ``lab``; the student's version
    goes to ``lab/.backup/<name>-<time>.ipynb`` first, so nothing is lost."""
    matches = [p for p in lesson_files() if p.parent == Path(".") and (p.name.startswith(f"{lesson}_") or p.name == lesson)]
    if len(matches) != 1:
        names = ", ".join(p.name[:2] for p in lesson_files() if p.parent == Path("."))
        raise SystemExit(f"lab reset: no single lesson {lesson!r}; give its number, one of {names}")
    target = lab / matches[0]
    if target.exists():
        backup = lab / ".backup" / f"{target.stem}-{time.strftime('%Y%m%d-%H%M%S')}.ipynb"
        backup.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(target, backup)
        print(f"your version is kept as {backup}")
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copy2(LESSONS / matches[0], target)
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
        if len(argv) < 2:
            raise SystemExit("lab reset: name the lesson, e.g. make lab-reset LESSON=03")
        lab = Path(argv[2]) if len(argv) > 2 else DEFAULT_LAB
        print(f"fresh copy: {reset(argv[1], lab)}")
        return 0
    lab = Path(argv[1]) if len(argv) > 1 else DEFAULT_LAB
    copied = seed(lab)
    print(f"lab folder {lab}: {len(copied)} lesson(s) copied, {len(lesson_files()) - len(copied)} kept as they were")
    if action == "seed":
        return 0
    if action != "start":
        raise SystemExit(f"lab: unknown action {action!r}; use start, seed or reset")
    jupyter = str(Path(sys.executable).parent / "jupyter")
    command = jupyter_command(lab, jupyter)
    print("starting:", " ".join(command), "(open the http://127.0.0.1:... URL with the token it prints)", flush=True)
    os.execv(jupyter, command)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
