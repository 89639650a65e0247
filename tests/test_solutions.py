"""The lessons' exercises and their solved copies: built by one step from one source, in step
with the lessons, and, as stored, every stub says "not done" and every solution passes its check."""

import json
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
import make_solutions  # noqa: E402

LESSONS = make_solutions.lessons()


def outputs(cell) -> str:
    return "".join("".join(o.get("text", "")) + "".join(o.get("data", {}).get("text/plain", ""))
                   for o in cell.get("outputs", []))


def test_the_solved_copies_are_what_the_build_step_makes_from_the_lessons():
    assert make_solutions.main(["--check"]) == 0, "run `make solutions` after editing a lesson or answers.py"


def test_the_build_step_replaces_exercise_cells_and_clears_outputs():
    notebook = {"cells": [
        {"cell_type": "markdown", "metadata": {}, "source": ["# Lesson"]},
        {"cell_type": "code", "metadata": {"exercise": "x"}, "source": ["x = ...\n", "check(x)"],
         "outputs": [{"output_type": "stream", "name": "stdout", "text": "[not done]"}], "execution_count": 3},
        {"cell_type": "code", "metadata": {}, "source": ['open("../results/a.json")'], "outputs": [],
         "execution_count": 4}]}
    solved = make_solutions.solved(notebook, {"x": "x = 42\ncheck(x)\n"})
    assert "".join(solved["cells"][1]["source"]) == "x = 42\ncheck(x)"
    assert solved["cells"][1]["outputs"] == [] and solved["cells"][1]["execution_count"] is None
    assert "".join(solved["cells"][2]["source"]) == 'open("../results/a.json")'  # other cells as they are
    assert "Solved copy" in "".join(solved["cells"][0]["source"])
    assert notebook["cells"][1]["source"] == ["x = ...\n", "check(x)"]  # the lesson itself is untouched
    with pytest.raises(ValueError, match="no answer"):
        make_solutions.solved(notebook, {})


def test_lessons_find_the_stored_study_wherever_they_run():
    """No lesson names the stored results by a path relative to its own folder: a student's lab copy
    and the graded course's folders sit elsewhere (irb140.study.report.stored_results finds them)."""
    import json
    from pathlib import Path
    for lesson in sorted((Path(__file__).parents[1] / "notebooks").glob("**/[0-9][0-9]_*.ipynb")):
        sources = "".join("".join(c["source"]) for c in json.loads(lesson.read_text())["cells"] if c["cell_type"] == "code")
        assert "../results" not in sources, lesson


@pytest.mark.parametrize("lesson", LESSONS, ids=lambda p: p.stem)
def test_every_lesson_closes_with_three_exercises_two_of_them_checked(lesson):
    notebook = json.loads(lesson.read_text())
    checked = make_solutions.exercise_cells(notebook)
    assert len(checked) >= 2
    text = "".join("".join(c["source"]) for c in notebook["cells"] if c["cell_type"] == "markdown")
    numbers = {int(n) for n in re.findall(r"\*\*Exercise (\d+)", text)}
    assert len(numbers) >= 3 and numbers == set(range(1, len(numbers) + 1)), numbers
    first_exercise = min(index for index, _ in checked)
    assert any("## Exercises" in "".join(c["source"]) for c in notebook["cells"][:first_exercise])
    for index, name in checked:
        assert "[not done]" in outputs(notebook["cells"][index]), f"{lesson.name} cell {index} ({name})"


@pytest.mark.parametrize("lesson", LESSONS, ids=lambda p: p.stem)
def test_every_solved_exercise_passes_its_check_as_stored(lesson):
    solved = json.loads((make_solutions.SOLUTIONS / lesson.name).read_text())
    for index, name in make_solutions.exercise_cells(solved):
        text = outputs(solved["cells"][index])
        assert "[correct]" in text and "[not yet right]" not in text, f"{lesson.name} {name}: {text[:300]}"
