"""The graded course, for real: nbgrader builds the student version of a lesson, real submissions
(the answers, the untouched stubs, a typical wrong answer, an answer that only fits the visible
test) are autograded by nbgrader, feedback pages are written, and the scores are what they must be."""

import copy
import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
import course  # noqa: E402
from make_solutions import read_answers  # noqa: E402

pytest.importorskip("nbgrader", reason="the graded course needs nbgrader (pip install -r requirements.txt)")

LESSON = "02_rnea"  # two checked exercises (the pendulum by hand, the RNEA), one with hidden tests


def answer_source(name):
    return course._check_call(read_answers()[name])[0]


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    root = tmp_path_factory.mktemp("course")
    course.release(root, [LESSON])
    student_version = json.loads((root / "release" / LESSON / f"{LESSON}.ipynb").read_text())

    def submit(student, fill):
        notebook = copy.deepcopy(student_version)
        for cell in notebook["cells"]:
            grade_id = cell.get("metadata", {}).get("nbgrader", {}).get("grade_id")
            if cell["metadata"]["nbgrader"].get("solution") if grade_id else False:
                if grade_id in fill:
                    cell["source"] = fill[grade_id]
        folder = root / "submitted" / student / LESSON
        folder.mkdir(parents=True)
        (folder / f"{LESSON}.ipynb").write_text(json.dumps(notebook))

    right = {name: answer_source(name) for name in ("pendulum", "rnea")}
    submit("all_right", right)
    submit("untouched", {})
    # the pendulum right, the RNEA with gravity of the wrong sign: half the marks
    submit("half_right", dict(right, rnea=right["rnea"] + "\n\n_mine = my_rnea\n\n\ndef my_rnea(robot, q, qd, qdd):\n"
                                                    "    from dataclasses import replace\n"
                                                    "    flipped = replace(robot, gravity=tuple(-g for g in robot.gravity))\n"
                                                    "    return _mine(flipped, q, qd, qdd)\n"))
    # an RNEA that only works for the three-link arm of the visible test: the hidden test on the
    # six-joint arm takes its mark
    submit("visible_only", dict(right, rnea=right["rnea"] + "\n\n_general = my_rnea\n\n\ndef my_rnea(robot, q, qd, qdd):\n"
                                                      "    if robot.dof != 3:\n        return np.zeros(robot.dof)\n"
                                                      "    return _general(robot, q, qd, qdd)\n"))
    rows = course.autograde(root)
    return root, student_version, {row["student_id"]: float(row["score"]) for row in rows}, rows


def test_the_student_version_keeps_the_lessons_stubs_and_hides_answers_and_hidden_tests(graded):
    root, student_version, _, _ = graded
    text = json.dumps(student_version)
    assert "BEGIN SOLUTION" not in text and "HIDDEN TESTS" not in text
    assert "grade(check_rnea, my_rnea, datasheet()" not in text  # the hidden test itself
    assert answer_source("pendulum").splitlines()[1] not in text  # nor the answers
    lesson = json.loads((ROOT / "notebooks" / f"{LESSON}.ipynb").read_text())
    stubs = [course._check_call("".join(c["source"]))[0] for c in lesson["cells"] if c["metadata"].get("exercise")]
    solutions = ["".join(c["source"]).strip() for c in student_version["cells"]
                 if c.get("metadata", {}).get("nbgrader", {}).get("solution")]
    assert solutions == [stub.strip() for stub in stubs]
    tests = [c for c in student_version["cells"] if c.get("metadata", {}).get("nbgrader", {}).get("grade")]
    assert len(tests) == 2 and all(c["metadata"]["nbgrader"]["locked"] for c in tests)


def test_autograde_gives_full_zero_and_partial_marks(graded):
    _, _, scores, rows = graded
    assert {row["max_score"] for row in rows} == {"2.0"}
    assert scores == {"all_right": 2.0, "untouched": 0.0, "half_right": 1.0, "visible_only": 1.0}


def test_the_untouched_student_version_runs_top_to_bottom_and_says_not_done(graded):
    root = graded[0]
    notebook = json.loads((root / "autograded" / "untouched" / LESSON / f"{LESSON}.ipynb").read_text())
    outputs = [o for c in notebook["cells"] if c["cell_type"] == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o["output_type"] == "error"]
    shown = json.dumps(outputs)
    assert shown.count("[not done]") >= 2


def test_feedback_pages_name_what_is_off(graded):
    root = graded[0]
    page = (root / "feedback" / "half_right" / LESSON / f"{LESSON}.html").read_text()
    assert "not yet right" in page and "wrong sign" in page
    assert "correct" in (root / "feedback" / "all_right" / LESSON / f"{LESSON}.html").read_text()
