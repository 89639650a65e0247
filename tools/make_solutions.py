"""Build the solved lessons (notebooks/solutions/NN_*.ipynb) from the lessons and answers.py.

A lesson's exercise cell carries ``"exercise": "<name>"`` in its metadata; its solved copy has
that cell's source replaced by the block ``# %% <name>`` of ``notebooks/solutions/answers.py``,
its outputs cleared (the lessons find the stored study through ``irb140.study.report.stored_results``,
so a copy one folder deeper needs no change of path). ``make solutions`` runs this, then executes the copies so that their outputs
are stored for nbval. Nothing in a solved lesson is written by hand.

    python tools/make_solutions.py            # rewrite the solved copies that are out of step (unexecuted)
    python tools/make_solutions.py --check    # exit 1 if a copy's sources differ from what would be built
"""

from __future__ import annotations

import copy
import json
import sys
from pathlib import Path

from irb140.exercises.grading import answer_blocks

ROOT = Path(__file__).resolve().parent.parent
LESSONS = ROOT / "notebooks"
SOLUTIONS = LESSONS / "solutions"
ANSWERS = SOLUTIONS / "answers.py"


def read_answers(path: Path = ANSWERS) -> dict[str, str]:
    """The answer blocks of ``answers.py``, by name (the text between one ``# %% name`` line and the next)."""
    try:
        return answer_blocks(path.read_text())
    except ValueError as error:
        raise ValueError(f"{path}: {error}") from None


def exercise_cells(notebook: dict) -> list[tuple[int, str]]:
    """(cell index, exercise name) of each exercise cell of a notebook."""
    return [(k, cell["metadata"]["exercise"]) for k, cell in enumerate(notebook["cells"])
            if cell.get("metadata", {}).get("exercise")]


def solved(notebook: dict, answers: dict[str, str]) -> dict:
    """The solved copy of a lesson: each exercise cell's source replaced by its answer, outputs cleared."""
    copy_ = copy.deepcopy(notebook)
    for index, name in exercise_cells(copy_):
        if name not in answers:
            raise ValueError(f"no answer '# %% {name}' in {ANSWERS.name} for the exercise cell {index}")
        copy_["cells"][index]["source"] = answers[name].rstrip("\n").splitlines(keepends=True)
    for cell in copy_["cells"]:
        if cell["cell_type"] == "code":
            cell["outputs"], cell["execution_count"] = [], None
        cell["source"] = _lines(cell["source"])
    first = copy_["cells"][0]
    if first["cell_type"] == "markdown":
        first["source"] = (["> **Solved copy**, built by `make solutions` from the lesson and `answers.py`; "
                            "do not edit it, edit those.\n", "\n"] + _lines(first["source"]))
    return copy_


def _lines(source) -> list[str]:
    return source.splitlines(keepends=True) if isinstance(source, str) else list(source)


def sources(notebook: dict) -> list[str]:
    """Each cell's source as one string (what the --check compares)."""
    return ["".join(_lines(cell["source"])) for cell in notebook["cells"]]


def lessons() -> list[Path]:
    return sorted(LESSONS.glob("[0-9][0-9]_*.ipynb"))


def main(argv: list[str]) -> int:
    answers = read_answers()
    used = set()
    stale = []
    for lesson in lessons():
        notebook = json.loads(lesson.read_text())
        used |= {name for _, name in exercise_cells(notebook)}
        target = SOLUTIONS / lesson.name
        built = solved(notebook, answers)
        if target.exists() and sources(json.loads(target.read_text())) == sources(built):
            continue  # in step: keep its stored outputs
        stale.append(target.name)
        if "--check" not in argv:
            target.write_text(json.dumps(built, indent=1, ensure_ascii=False) + "\n")
    unused = sorted(set(answers) - used)
    if unused:
        print(f"answers without an exercise cell: {unused}", file=sys.stderr)
        return 1
    if stale and "--check" in argv:
        print(f"solved copies out of date (run `make solutions`): {stale}", file=sys.stderr)
        return 1
    print(f"rebuilt {len(stale)} solved lesson(s), now to be executed: {stale}" if stale else "solved lessons in step")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
