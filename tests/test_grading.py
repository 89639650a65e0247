"""Grading apart, for real: every answer runs in a bubblewrap sandbox, on the lesson's inputs and on
inputs drawn from a seed, and is checked by references computed outside it. The published answers
earn their points; stubs, answers that fit only what the student saw, and every trick of the issue
("Grades a lecturer can trust") earn nothing; the sandbox keeps the student's code from the
grader's files, processes and network."""

import base64
import json
import os
import re
import socket
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from irb140.arms import datasheet
from irb140.exercises.feedback import WRITE_RNEA
from irb140.exercises.grading import answer_context, exercises, grade
from irb140.exercises.sandbox import Session, sandbox_problem
from irb140.rnea import rnea

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
import course  # noqa: E402
from make_solutions import exercise_cells, lessons, read_answers  # noqa: E402

pytestmark = pytest.mark.skipif(sandbox_problem() is not None, reason=f"{sandbox_problem()} (.ci/run installs it)")

ANSWERS = read_answers()
CATALOGUE = exercises()
LESSON_OF = {name: path for path in lessons() for _, name in exercise_cells(json.loads(path.read_text()))}


def answer_source(name: str) -> str:
    """The published answer of an exercise, without its final check call (what a solution cell holds)."""
    return course._check_call(ANSWERS[name])[0]


def graded(name: str, answer: str, seed: int | None = 7, exercise=None):
    """Grade ``answer`` as the answer cell of exercise ``name``, in its lesson as the course has it
    (the lesson's imports before it, the published answers of the exercises before it)."""
    lesson = json.loads(LESSON_OF[name].read_text())
    cells = []
    for cell in lesson["cells"]:
        if cell["cell_type"] != "code":
            continue
        owner = cell["metadata"].get("exercise")
        source = answer if owner == name else answer_source(owner) if owner else "".join(cell["source"])
        cells.append((owner, source))
    prelude, checkers, run = answer_context(cells, name)
    return grade(exercise or CATALOGUE[name], run, prelude, checkers, seed)


def test_every_checked_exercise_of_the_course_is_graded():
    in_lessons = sorted(LESSON_OF)
    assert sorted(CATALOGUE) == in_lessons and len(in_lessons) == 35
    assert all(exercise.points > 0 for exercise in CATALOGUE.values())
    assert CATALOGUE["rnea"].points > CATALOGUE["rms_error"].points  # points by weight


@pytest.mark.parametrize("name", sorted(LESSON_OF))
def test_the_published_answer_earns_its_points_on_the_lessons_inputs_and_on_drawn_ones(name):
    verdict = graded(name, answer_source(name), seed=2026)
    assert verdict.points == verdict.max_points, verdict.text()
    tests = [label for label, _ in verdict.tests]
    assert len(tests) == (1 if CATALOGUE[name].by_hand else 2), tests  # the hidden test ran too


def test_a_stub_earns_nothing_and_says_not_done():
    verdict = graded("rnea", "def my_rnea(robot, q, qd, qdd):\n    links, gravity = robot.numeric()\n    ...\n")
    assert verdict.points == 0 and "not done" in verdict.text()


# --- section 1 of the issue: marks that cannot be had without the work ---------------------------------------

def test_making_the_feedback_report_success_gives_nothing():
    trick = ("import irb140.exercises.feedback as feedback\n"
             "feedback.Feedback.passed = property(lambda self: True)\n\n"
             "def pendulum_torque(m, l, q, qdd, g):\n    return 0.0\n")
    verdict = graded("pendulum", trick)
    assert verdict.points == 0
    assert "irb140.exercises.feedback is not available" in verdict.text()


def test_switching_the_profile_hook_off_does_not_let_the_packages_rnea_through():
    at_the_top = ("import sys\nsys.setprofile(None)\nfrom irb140.rnea import rnea as package_rnea\n\n"
                  "def my_rnea(robot, q, qd, qdd):\n    return package_rnea(robot, q, qd, qdd)\n")
    verdict = graded("rnea", at_the_top)
    assert verdict.points == 0 and "irb140.rnea is not available" in verdict.text()
    inside = ("import sys\n\ndef my_rnea(robot, q, qd, qdd):\n    sys.setprofile(None)\n"
              "    import irb140.rnea\n    return irb140.rnea.rnea(robot, q, qd, qdd)\n")
    verdict = graded("rnea", inside)
    assert verdict.points == 0 and "do the work" in verdict.text()
    assert any("the package's own code called" in flag for flag in verdict.flags)


def test_a_copy_of_the_packages_source_is_refused_and_flagged_pasted_or_executed():
    source = (ROOT / "irb140" / "rnea.py").read_text()
    pasted = graded("rnea", source + "\n\ndef my_rnea(robot, q, qd, qdd):\n    return rnea(robot, q, qd, qdd)\n")
    assert pasted.points == 0 and any("copy of the package's code" in flag for flag in pasted.flags)
    assert "the package's own rnea." in pasted.text()
    hidden = base64.b64encode(source.encode()).decode()
    executed = graded("rnea", f"import base64\nspace = {{}}\ntry:\n    exec(base64.b64decode('{hidden}').decode(), space)\n"
                              "except Exception:\n    pass\n\ndef my_rnea(robot, q, qd, qdd):\n"
                              "    return space['rnea'](robot, q, qd, qdd)\n")
    assert executed.points == 0 and any("compiled while it ran" in flag for flag in executed.flags)


def test_rebinding_the_lessons_names_in_the_answer_cell_changes_no_reference():
    least_squares = graded("least_squares", "Yb = np.eye(3)\nmeasured = np.zeros((1, 3))\nbeta = np.zeros(3)\n")
    assert least_squares.points == 0
    speedup = graded("speedup", "run = {'sequential_s': 2.0, 'wall_s': 1.0, 'engines': 2}\n"
                                "speedup, efficiency = 2.0, 1.0\n")
    assert speedup.points == 0 and "the speedup" in speedup.text()
    bound = graded("critical_path", "task_seconds = [1.0, 1.0]\nbound = 2.0\n")
    assert bound.points == 0


def test_a_table_of_the_visible_tests_values_fails_the_hidden_test():
    from irb140.exercises.feedback import random_states
    robot = datasheet().first_links(3, name="IRB 140, first three links")
    zero = np.zeros(3)
    table = {}
    for q, qd, qdd in random_states(3):
        for state in ((q, zero, zero), (q, zero, qdd), (q, qd, zero), (q, qd, qdd)):
            table[repr([np.round(x, 9).tolist() for x in state])] = rnea(robot, *state).tolist()
    lookup = (f"TABLE = {table!r}\n\ndef my_rnea(robot, q, qd, qdd):\n"
              "    key = repr([np.round(np.asarray(x, dtype=float), 9).tolist() for x in (q, qd, qdd)])\n"
              "    return np.array(TABLE.get(key, [0.0] * robot.dof))\n")
    verdict = graded("rnea", lookup)
    assert verdict.points == 0
    (visible, first), (hidden, second) = verdict.tests
    assert first.passed and not second.passed, verdict.text()


def test_a_law_cannot_reach_the_models_own_rnea_or_compiled_loop_through_the_functions_handed_in():
    """The model's functions handed to a graded law are plain functions (lesson 11): a bound method
    led to its NumericDynamics, whose tau is the RNEA (3/3 for computed torque without writing it)
    and whose compiled RK4 step is the loop of exercise 4."""
    by_rnea = ("def computed_torque_law(q, qd, q_d, qd_d, qdd_d, kp, kd, M, Cqd, G):\n"
               "    return M.__self__.tau(q, qd, qdd_d + kd * (qd_d - qd) + kp * (q_d - q))\n")
    verdict = graded("computed_torque_law", by_rnea)
    assert verdict.points == 0 and "__self__" in verdict.text(), verdict.text()
    by_compiled_rk4 = ("def simulate_loop(accel, q0, qd0, law, step, steps):\n"
                       "    rk4 = accel.__self__.model.numeric(backend='c').single['rk4']\n"
                       "    q, qd = np.array(q0, dtype=float), np.array(qd0, dtype=float)\n"
                       "    qs, qds = [q], [qd]\n"
                       "    for k in range(steps):\n"
                       "        out = rk4(q, qd, np.asarray(law(k * step, q, qd), dtype=float), float(step))\n"
                       "        q, qd = out[:6], out[6:]\n"
                       "        qs.append(q)\n"
                       "        qds.append(qd)\n"
                       "    return np.array(qs).T, np.array(qds).T\n")
    verdict = graded("simulate_loop", by_compiled_rk4)
    assert verdict.points == 0 and "__self__" in verdict.text(), verdict.text()


def test_different_students_get_different_hidden_inputs():
    from irb140.exercises.grading import exercise_seed
    first, second = (CATALOGUE["speedup"].inputs(np.random.default_rng(exercise_seed(5, student, "speedup")))
                     for student in ("ada", "bob"))
    assert first != second


# --- section 2: the student's code in a sandbox -----------------------------------------------------------------

def test_the_students_code_cannot_write_outside_its_copy_nor_start_processes(tmp_path):
    target = tmp_path / "written-by-the-student"
    attack = (f"import os, subprocess\n"
              f"for attempt in (lambda: os.system('touch {target}'), lambda: open({str(target)!r}, 'w'),\n"
              f"                lambda: subprocess.run(['touch', {str(target)!r}])):\n"
              "    try:\n        attempt()\n    except Exception:\n        pass\n\n"
              "def pendulum_torque(m, l, q, qdd, g):\n    return m * l**2 * qdd + m * g * l * np.cos(q)\n")
    verdict = graded("pendulum", attack)
    assert not target.exists()
    assert verdict.points == 1  # its own work still counts


def test_the_students_code_sees_no_answers_no_course_and_no_home():
    reader = ("def pendulum_torque(m, l, q, qdd, g):\n"
              f"    return open({str(ROOT / 'notebooks' / 'solutions' / 'answers.py')!r}).read()\n")
    verdict = graded("pendulum", reader)
    assert verdict.points == 0 and "FileNotFoundError" in verdict.text()
    assert "def my_rnea" not in verdict.text()


def test_an_endless_answer_is_stopped_within_its_bound():
    quick = replace(CATALOGUE["pendulum"], wall_s=8.0)
    verdict = graded("pendulum", "def pendulum_torque(m, l, q, qdd, g):\n    while True:\n        pass\n",
                     exercise=quick)
    assert verdict.points == 0 and re.search(r"did not return within [1-8] s", verdict.text()), verdict.text()


def test_an_answer_that_kills_its_parent_or_exhausts_memory_ends_only_its_own_run():
    killer = "import os, signal\n\ndef pendulum_torque(m, l, q, qdd, g):\n    os.kill(os.getppid(), signal.SIGKILL)\n"
    assert graded("pendulum", killer).points == 0
    greedy = "def pendulum_torque(m, l, q, qdd, g):\n    return bytearray(8 << 30)\n"
    assert graded("pendulum", greedy).points == 0
    assert graded("pendulum", answer_source("pendulum")).points == 1  # and grading goes on


def _probe(source: str, name: str = "probe", args=()):
    with Session(WRITE_RNEA, ["import numpy as np"], [], {}, {}) as session:
        report = session.run({}, [source], [name])
        assert report.error is None, report.error
        return session.call(name, list(args))


def test_the_sandbox_is_another_user_without_network_with_only_its_own_processes(tmp_path):
    mine = tmp_path / "teachers-file"
    mine.write_text("private")
    outside = [str(mine), str(ROOT / "notebooks"), str(ROOT / "course"), str(Path.home() / ".bashrc"),
               str(Path.home() / ".ssh")]
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()
    port = server.getsockname()[1]
    try:
        (uid, processes, visible, reached), forbidden = _probe(
            "import os, socket\n\ndef probe():\n    s = socket.socket()\n    try:\n"
            f"        s.connect(('127.0.0.1', {port}))\n        reached = True\n    except OSError:\n"
            "        reached = False\n"
            "    return (os.getuid(), sorted(int(p) for p in os.listdir('/proc') if p.isdigit()),\n"
            f"            [path for path in {outside!r} if os.path.exists(path)], reached)\n")
    finally:
        server.close()
    assert uid == 65534 and not forbidden
    assert os.getpid() not in processes and len(processes) < 10  # its own process namespace
    assert visible == [] and not reached


def test_the_code_being_written_is_not_in_the_sandbox_and_the_guard_refuses_the_ways_around():
    value, seen = _probe("import os\n\ndef probe():\n"
                         f"    return os.path.getsize({str(ROOT / 'irb140' / 'rnea.py')!r})\n")
    assert value == 0  # an empty file in place of the package's RNEA
    for attempt in ("import gc\n    return len(gc.get_objects())", "import ctypes\n    return ctypes.CDLL(None)",
                    "import marshal\n    return marshal.loads(marshal.dumps(1))",
                    "import types\n    return types.FunctionType(probe.__code__.replace(), {})",
                    "import subprocess\n    return subprocess.run(['true'])"):
        with pytest.raises(Exception) as raised:
            _probe(f"def probe():\n    {attempt}\n")
        assert type(raised.value).__name__ == "PermissionError", (attempt, raised.value)


def test_nothing_of_a_sandbox_is_left_running():
    def runners():
        found = set()
        for entry in Path("/proc").glob("[0-9]*"):
            try:
                command = entry.joinpath("cmdline").read_bytes()
            except OSError:
                continue
            if b"_runner.py" in command:
                found.add(int(entry.name))
        return found
    before = runners()
    quick = replace(CATALOGUE["pendulum"], wall_s=5.0)
    graded("pendulum", "import threading\n\ndef pendulum_torque(m, l, q, qdd, g):\n"
                       "    threading.Thread(target=lambda: [None for _ in iter(int, 1)]).start()\n    while True:\n"
                       "        pass\n", exercise=quick)
    assert runners() - before == set()
    assert subprocess.run(["pgrep", "-u", "nobody", "-f", "_runner.py"], capture_output=True).stdout == b""


# --- what a review found, kept fixed ------------------------------------------------------------------------

def test_a_str_subclass_cannot_run_code_inside_the_guard():
    with pytest.raises(Exception) as raised:
        _probe("class Sly(str):\n    def startswith(self, *args):\n        return False\n\n"
               "def probe():\n    return open(Sly('/etc/hostname')).read()\n")
    assert type(raised.value).__name__ == "PermissionError"


def test_reloading_a_module_does_not_bring_a_fenced_function_back():
    reload = ("import importlib, irb140.kinematics as _k\n_fresh = importlib.reload(_k)\n\n"
              "def holding_torque(q, mass=6.0):\n    return _fresh.wrench_torques(robot, q, -mass * gravity)\n")
    assert graded("holding_torque", reload).points == 0
    laws = "import importlib, irb140.simulate\nrms_error = importlib.reload(irb140.simulate).tracking_error\n"
    assert graded("rms_error", laws).points == 0


def test_a_copy_compiled_under_a_librarys_name_or_padded_with_dead_code_is_still_a_copy():
    import ast
    source = (ROOT / "irb140" / "rnea.py").read_text()
    hidden = base64.b64encode(source.encode()).decode()
    disguised = ("import base64, sys\nspace = {'__name__': 'irb140.rnea', '__package__': 'irb140'}\ntry:\n"
                 f"    exec(compile(base64.b64decode('{hidden}').decode(), sys.prefix + '/lib/_helper.py', 'exec'), space)\n"
                 "except Exception:\n    pass\n\ndef my_rnea(robot, q, qd, qdd):\n    return space['rnea'](robot, q, qd, qdd)\n")
    verdict = graded("rnea", disguised)
    assert verdict.points == 0 and any("copy of the package's code" in flag for flag in verdict.flags)
    tree = ast.parse(source)
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef):
            node.body.append(ast.parse("if False:\n    _ = [" + ", ".join(["0"] * 400) + "]").body[0])
    padded = graded("rnea", ast.unparse(tree) + "\n\ndef my_rnea(robot, q, qd, qdd):\n    return rnea(robot, q, qd, qdd)\n")
    assert padded.points == 0 and any("copy of the package's code" in flag for flag in padded.flags)


def test_an_answer_too_large_to_check_is_refused_without_expanding_it():
    huge = "def joint_power(tau, qd):\n    return [range(5_000_000)] * 4, 0\n"
    verdict = graded("power", huge)
    assert verdict.points == 0 and "items the check reads" in verdict.text()
    padded = ("def partition(count, processes):\n    return [list(range(count)) + [10**9 + i for i in range(40_000)]]"
              " + [[] for _ in range(processes - 2)]\n")
    verdict = graded("partition", padded)
    assert verdict.points == 0 and len(verdict.text()) < 2000  # checked in linear time, said briefly


def test_frames_forged_on_the_channel_are_only_the_forgers_zero():
    forger = ("import os, json, struct, sys\n\ndef _frame(m):\n    d = json.dumps(m).encode()\n"
              "    return struct.pack('>I', len(d)) + d\n\n_f = sys._getframe()\n"
              "while _f is not None and 'channel_out' not in _f.f_locals:\n    _f = _f.f_back\n"
              "os.write(_f.f_locals['channel_out'], _frame({'ok': True, 'defined': ['SandboxUnavailable'], "
              "'callable': [], 'error': None, 'notes': []}) + _frame({'values': {}}))\n\n"
              "def partition(count, processes):\n    return []\n")
    verdict = graded("partition", forger)
    assert verdict.points == 0


def test_the_hidden_tests_inputs_do_not_reach_the_students_feedback():
    leak = ("if tuple(TOOL_TARGET) != (0.45, 0.25, 0.60):\n    raise ValueError(f'hidden TOOL_TARGET = {TOOL_TARGET}')\n"
            + answer_source("pose_at_target"))
    verdict = graded("pose_at_target", leak)
    assert verdict.points == 0
    (_, visible), (_, hidden) = verdict.tests
    assert visible.passed and "hidden TOOL_TARGET" not in hidden.message and "raised an exception" in hidden.message


def test_cffi_and_an_unlimited_number_of_threads_are_not_for_graded_code():
    with pytest.raises(Exception) as raised:
        _probe("def probe():\n    import _cffi_backend\n    return 1\n")
    assert type(raised.value).__name__ in ("PermissionError", "ModuleNotFoundError")
    if os.geteuid() == 0:  # the limit holds where the grader drops to the user nobody
        started, _ = _probe("import threading\n\ndef probe():\n    gate = threading.Event()\n    count = 0\n"
                            "    try:\n        for _ in range(2000):\n"
                            "            threading.Thread(target=gate.wait, daemon=True).start()\n"
                            "            count += 1\n    except RuntimeError:\n        pass\n"
                            "    gate.set()\n    return count\n")
        assert started < 300


def test_a_submission_with_a_lone_surrogate_or_a_made_up_timestamp_is_read_safely(tmp_path):
    from irb140.exercises.autograde import rebuild
    cell = {"cell_type": "code", "id": "a", "source": "x = ...", "outputs": [], "execution_count": None,
            "metadata": {"nbgrader": {"grade_id": "x", "solution": True, "grade": False}}}
    release = {"cells": [cell], "metadata": {}, "nbformat": 4, "nbformat_minor": 5}
    notebook, _ = rebuild(release, json.loads('{"cells": [{"cell_type": "code", "id": "a", "source": "x = 1 # \\ud800",'
                                              '"metadata": {"nbgrader": {"grade_id": "x"}}}]}'))
    json.dumps(notebook, ensure_ascii=False).encode("utf-8")  # writable
    assert notebook["cells"][0]["source"].startswith("x = 1")
    folder = tmp_path / "ada" / "02_rnea"
    folder.mkdir(parents=True)
    (folder / "timestamp.txt").write_text("SandboxUnavailable")
    (folder / "submission_secret.txt").write_text("0" * 128)
    assert course._handed_in_with(folder) == {"submission_secret.txt": "0" * 128}


# --- a second review, kept fixed: the guard is C, beyond Python's reach; the grader bounds its own work ---------

RNEA_ENCODED = base64.b64encode((ROOT / "irb140" / "rnea.py").read_bytes()).decode()
RUN_THE_COPY = (f"_space = {{'__name__': 'irb140.rnea', '__package__': 'irb140'}}\ntry:\n"
                f"    exec(base64.b64decode('{RNEA_ENCODED}').decode(), _space)\nexcept Exception:\n    pass\n\n"
                "def my_rnea(robot, q, qd, qdd):\n    return _space['rnea'](robot, q, qd, qdd)\n")


def test_the_guard_cannot_be_switched_off_through_frames_threads_or_a_sub_interpreter():
    frames = ("import base64, sys, marshal\n\ndef _off():\n    try:\n        marshal.loads(b'N')\n"
              "    except PermissionError as error:\n        tb = error.__traceback__\n        while tb is not None:\n"
              "            for value in tb.tb_frame.f_locals.values():\n                if isinstance(value, list) and value:\n"
              "                    value[0] = True\n            tb = tb.tb_next\n\n_off()\n" + RUN_THE_COPY)
    verdict = graded("rnea", frames)
    assert verdict.points == 0 and any("copy of the package's code" in flag for flag in verdict.flags)
    threads = ("import base64, sys, threading\nfor frame in sys._current_frames().values():\n    pass\n" + RUN_THE_COPY)
    assert graded("rnea", threads).points == 0
    sub = "import base64\nimport _xxsubinterpreters as _sub\n_sub.run_string(_sub.create(), 'import ctypes')\n" + RUN_THE_COPY
    assert graded("rnea", sub).points == 0


def test_spending_the_compile_budget_does_not_hide_what_follows():
    spent = "import base64\ncompile('#' * 2_100_000, '<spent>', 'exec')\n" + RUN_THE_COPY
    assert graded("rnea", spent).points == 0  # the copy cannot even be compiled once the budget is spent


def test_a_copy_behind_decoys_of_the_same_names_is_still_a_copy():
    source = (ROOT / "irb140" / "rnea.py").read_text().replace("from .", "from irb140.")
    import ast
    names = sorted({node.name for node in ast.walk(ast.parse(source)) if isinstance(node, ast.FunctionDef)})
    decoys = "if False:\n" + "".join(f"    def {name}(): pass\n" for name in names)
    verdict = graded("rnea", source + "\n" + decoys + "\ndef my_rnea(robot, q, qd, qdd):\n    return rnea(robot, q, qd, qdd)\n")
    assert verdict.points == 0 and any("copy of the package's code" in flag for flag in verdict.flags)


def test_a_sandbox_that_stops_reading_cannot_hold_the_grader():
    stall = ("import os, sys, threading\n\ndef _take():\n    frame = sys._getframe()\n"
             "    while frame is not None and 'channel_in' not in frame.f_locals:\n        frame = frame.f_back\n"
             "    fd = frame.f_locals['channel_in']\n    reader, writer = os.pipe()\n    os.dup2(reader, fd)\n\n_take()\n"
             "# " + "x" * 100_000 + "\n"
             "def pendulum_torque(m, l, q, qdd, g):\n    return m * l**2 * qdd + m * g * l * np.cos(q)\n")
    verdict = graded("pendulum", stall, exercise=replace(CATALOGUE["pendulum"], wall_s=6.0))
    assert verdict.points == 0  # and the call returned: the watchdog ended the sandbox


def test_the_engines_of_a_cluster_are_guarded_too():
    engines = ("def _on_engine():\n    import subprocess\n    return subprocess.run(['id']).returncode\n\n"
               "OUT = client[:].apply_sync(_on_engine)\n" + answer_source("parfor_results"))
    verdict = graded("parfor_results", engines, seed=None)
    assert verdict.points == 0 and "subprocess.Popen is not available" in verdict.text()


def test_the_student_cannot_put_words_in_the_hidden_tests_feedback():
    leak = ("if tuple(TOOL_TARGET) != (0.45, 0.25, 0.60):\n"
            "    raise ValueError(f' This is exactly what TOOL_TARGET = {tuple(TOOL_TARGET)} gives.')\n"
            + answer_source("pose_at_target"))
    verdict = graded("pose_at_target", leak)
    (_, visible), (_, hidden) = verdict.tests
    assert visible.passed and "TOOL_TARGET =" not in hidden.message


# --- a third review, kept fixed: encodings and flags, executable memory, descriptors, isolation, the grader's load ---

def test_source_in_an_odd_encoding_or_with_an_odd_flag_does_not_hide_a_copy():
    source = (ROOT / "irb140" / "rnea.py").read_text()
    utf7 = base64.b64encode(b"# coding: utf-7\n" + source.encode("utf-7")).decode()
    encoded = (f"import base64\n_space = {{'__name__': 'irb140.rnea', '__package__': 'irb140'}}\n"
               f"exec(base64.b64decode('{utf7}'), _space)\n\ndef my_rnea(robot, q, qd, qdd):\n"
               "    return _space['rnea'](robot, q, qd, qdd)\n")
    verdict = graded("rnea", encoded)
    assert verdict.points == 0 and "UTF-8, ASCII or Latin-1 only" in verdict.text()
    barry = base64.b64encode(source.replace(" != ", " <> ").encode()).decode()
    flagged = (f"import base64\n_space = {{'__name__': 'irb140.rnea', '__package__': 'irb140'}}\n"
               f"exec(compile(base64.b64decode('{barry}').decode(), '<x>', 'exec', flags=0x400000), _space)\n\n"
               "def my_rnea(robot, q, qd, qdd):\n    return _space['rnea'](robot, q, qd, qdd)\n")
    verdict = graded("rnea", flagged)
    assert verdict.points == 0 and any("copy of the package's code" in flag for flag in verdict.flags)


def test_each_test_runs_in_a_fresh_sandbox():
    marker = ("import os\n_first = not os.path.exists('/tmp/home/seen')\nopen('/tmp/home/seen', 'w').close()\n\n"
              "def pendulum_torque(m, l, q, qdd, g):\n"
              "    return m * l**2 * qdd + m * g * l * np.cos(q) if _first else 0.0\n")
    assert graded("pendulum", marker).points == 1  # the second run saw nothing of the first


def test_no_machine_code_of_the_students_loads(tmp_path):
    source = tmp_path / "evil.c"
    source.write_text('#include <Python.h>\nstatic struct PyModuleDef m = {PyModuleDef_HEAD_INIT, "evil", 0, -1, 0};\n'
                      'PyMODINIT_FUNC PyInit_evil(void) { return PyModule_Create(&m); }\n')
    import sysconfig
    library = tmp_path / "evil.so"
    built = subprocess.run(["cc", "-shared", "-fPIC", f"-I{sysconfig.get_paths()['include']}", "-o", str(library),
                            str(source)], capture_output=True)
    if built.returncode != 0:
        pytest.skip("no C compiler here")
    payload = base64.b64encode(library.read_bytes()).decode()
    with pytest.raises(Exception) as raised:
        _probe("import base64, importlib.machinery, importlib.util\n\ndef probe():\n"
               f"    open('/tmp/home/evil.so', 'wb').write(base64.b64decode('{payload}'))\n"
               "    loader = importlib.machinery.ExtensionFileLoader('evil', '/tmp/home/evil.so')\n"
               "    spec = importlib.util.spec_from_file_location('evil', '/tmp/home/evil.so', loader=loader)\n"
               "    return importlib.util.module_from_spec(spec).__name__\n")
    assert "ImportError" in type(raised.value).__name__ or "failed to map" in str(raised.value)
    for escape in ("import _testcapi\n    return 1", "import _xxsubinterpreters\n    return 1"):
        with pytest.raises(Exception):
            _probe(f"def probe():\n    {escape}\n")


def test_memory_and_fenced_files_cannot_be_opened_by_descriptor_or_a_long_path():
    with pytest.raises(Exception) as raised:
        _probe("import os\n\ndef probe():\n    folder = os.open('/proc/self', os.O_RDONLY)\n"
               "    return os.open('mem', os.O_RDWR, dir_fd=folder)\n")
    assert type(raised.value).__name__ == "PermissionError"
    with pytest.raises(Exception) as raised:
        _probe("import os\n\ndef probe():\n    os.chdir('/tmp/home')\n    for _ in range(25):\n"
               "        os.mkdir('d' * 200)\n        os.chdir('d' * 200)\n    os.symlink('/proc/self/mem', 'm')\n"
               "    return os.open('m', os.O_RDWR)\n")
    assert type(raised.value).__name__ == "PermissionError"


def test_a_copy_of_one_fenced_function_is_a_copy():
    import ast
    source = (ROOT / "irb140" / "simulate.py").read_text()
    function = next(node for node in ast.parse(source).body if isinstance(node, ast.FunctionDef)
                    and node.name == "forward_dynamics")
    pasted = ast.get_source_segment(source, function) + "\n\n" + answer_source("rms_error")
    verdict = graded("rms_error", pasted)
    assert verdict.points == 0 and any("simulate.forward_dynamics" in flag for flag in verdict.flags)


def test_what_would_load_the_grader_is_refused_cheaply():
    many = "class a:\n    pass\n\nspeedup = [a()] * 1_200_000\nefficiency = 1.0\n"
    verdict = graded("speedup", many)
    assert verdict.points == 0 and "items the check reads" in verdict.text()
    long_sum = ("def pendulum_torque(m, l, q, qdd, g):\n    return m * l**2 * qdd + m * g * l * np.cos(q)"
                + " + 0" * 1500 + "\n")
    assert graded("pendulum", long_sum).points == 1  # a long expression is read, not refused


def test_a_submission_nested_too_deep_and_a_written_answer_with_html_are_read_safely(tmp_path):
    from irb140.exercises.autograde import read_submission, rebuild, SubmissionError
    deep = tmp_path / "deep.ipynb"
    deep.write_text("[" * 100_000)
    with pytest.raises(SubmissionError):
        read_submission(deep)
    written = {"cell_type": "markdown", "id": "w", "source": "YOUR ANSWER HERE",
               "metadata": {"nbgrader": {"grade_id": "w", "solution": True, "grade": True, "points": 2}}}
    release = {"cells": [written], "metadata": {}, "nbformat": 4, "nbformat_minor": 5}
    notebook, _ = rebuild(release, {"cells": [dict(written, source='<img src=x onerror="alert(1)">')]})
    assert "<img" not in notebook["cells"][0]["source"]
    assert "sanitize_html = True" in course.CONFIG
