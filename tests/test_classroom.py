"""The classroom path, driven by a real browser: `make lab`'s JupyterLab on a seeded lab folder,
a lesson opened in headless Chromium (Debian's, driven by Playwright), Run All through the menus, no
error output, the kernel idle at the end, the tracked lessons untouched, and everything stopped."""

import hashlib
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from conftest import listening_addresses, stack_processes

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
import lab  # noqa: E402

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
LESSON = "01_dh_kinematics.ipynb"


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def tracked_lessons_digest() -> str:
    digest = hashlib.sha256()
    for path in sorted((ROOT / "notebooks").rglob("*.ipynb")):
        digest.update(path.read_bytes())
    return digest.hexdigest()


def test_seeding_never_overwrites_a_students_work_and_reset_keeps_a_backup(tmp_path):
    copied = lab.seed(tmp_path)
    assert {p.name for p in copied} >= {LESSON, "08_performance.ipynb"}
    assert not (tmp_path / "solutions").exists()  # the solved copies stay with the teacher
    edited = tmp_path / LESSON
    edited.write_text(edited.read_text().replace("Lesson 01", "Lesson 01 (my notes)"))
    assert lab.seed(tmp_path) == []  # a second `make lab` copies nothing
    assert "my notes" in edited.read_text()
    lab.reset("01", tmp_path)
    assert "my notes" not in edited.read_text()
    backups = list((tmp_path / ".backup").glob("01_dh_kinematics-*.ipynb"))
    assert len(backups) == 1 and "my notes" in backups[0].read_text()
    with pytest.raises(SystemExit, match="no single lesson"):
        lab.reset("99", tmp_path)


def test_ten_resets_in_a_row_keep_ten_backups_each_the_students_version(tmp_path):
    lab.seed(tmp_path)
    lesson = tmp_path / LESSON
    for attempt in range(10):
        lesson.write_text(lesson.read_text() + f"\n<!-- attempt {attempt} -->")  # JSON stays readable by eye only
        lab.reset("01", tmp_path)
    backups = sorted((tmp_path / ".backup").glob("01_dh_kinematics-*.ipynb"))
    assert len(backups) == 10
    assert sorted(b.read_text().rsplit("attempt ", 1)[1][0] for b in backups) == [str(k) for k in range(10)]


def test_reset_from_the_command_line_twice_in_a_second_keeps_both_backups(tmp_path):
    lab.seed(tmp_path)
    for attempt in range(2):
        (tmp_path / LESSON).write_text(f"my attempt {attempt}")
        subprocess.run([sys.executable, str(ROOT / "tools" / "lab.py"), "reset", "01", str(tmp_path)], check=True,
                       capture_output=True)
    assert sorted(b.read_text() for b in (tmp_path / ".backup").iterdir()) == ["my attempt 0", "my attempt 1"]


def test_links_and_odd_files_in_the_lab_are_never_written_through(tmp_path):
    outside = tmp_path / "outside"
    outside.mkdir()
    workspace = tmp_path / "lab"
    workspace.mkdir()
    (workspace / LESSON).symlink_to(outside / "missing.ipynb")  # dangling: seed must not create its target
    lab.seed(workspace, report=lambda line: None)
    assert list(outside.iterdir()) == [] and (workspace / LESSON).is_symlink()
    mine = outside / "mine.ipynb"
    mine.write_text("the student's own file, kept elsewhere")
    (workspace / LESSON).unlink()
    (workspace / LESSON).symlink_to(mine)
    lab.reset("01", workspace)
    assert mine.read_text() == "the student's own file, kept elsewhere"  # the link's target is untouched
    assert not (workspace / LESSON).is_symlink() and "Lesson 01" in (workspace / LESSON).read_text()
    assert [b.read_text() for b in (workspace / ".backup").iterdir()] == ["the student's own file, kept elsewhere"]


@pytest.mark.parametrize("odd", ["lab is a file", "backup is a file", "lesson is a folder"])
def test_a_lab_folder_in_an_odd_state_gets_a_clear_error(tmp_path, odd):
    workspace = tmp_path / "lab"
    if odd == "lab is a file":
        workspace.write_text("not a folder")
        with pytest.raises(SystemExit, match="is a file, not a folder"):
            lab.seed(workspace)
        return
    lab.seed(workspace)
    if odd == "backup is a file":
        (workspace / ".backup").write_text("not a folder")
        with pytest.raises(SystemExit, match="is not a folder, so nothing can be backed up"):
            lab.reset("01", workspace)
        assert "Lesson 01" in (workspace / LESSON).read_text()  # nothing lost
    else:
        (workspace / LESSON).unlink()
        (workspace / LESSON).mkdir()
        with pytest.raises(SystemExit, match="is a folder, not a lesson"):
            lab.reset("01", workspace)


def test_make_lab_reset_passes_the_lesson_as_one_argument_never_to_the_shell(tmp_path):
    """LESSON='03; touch x' must not run touch; LESSON='03 DIR' must not seed into DIR."""
    shutil.copytree(ROOT, tmp_path / "clone", ignore=shutil.ignore_patterns(".venv", "lab", ".git", "results"))
    clone = tmp_path / "clone"
    (clone / ".venv").symlink_to(ROOT / ".venv")  # the set-up is done: make needs only its stamp
    for value in ("03; touch injected", "03 elsewhere"):
        result = subprocess.run(["make", "-s", "-o", ".venv/.irb140-installed", "lab-reset", f"LESSON={value}"], cwd=clone,
                                capture_output=True, text=True)
        assert result.returncode != 0 and "no single lesson" in result.stderr, result.stderr
    assert not (clone / "injected").exists() and not (clone / "elsewhere").exists()


def test_the_lab_command_listens_on_loopback_and_allows_root_only_for_root(tmp_path):
    command = lab.jupyter_command(tmp_path, "jupyter")
    assert "--ip=127.0.0.1" in command and f"--ServerApp.root_dir={tmp_path}" in command
    assert ("--allow-root" in command) == (os.geteuid() == 0)


def test_seeded_lessons_are_trusted_and_the_lab_names_its_course_once(tmp_path, monkeypatch):
    import nbformat
    from nbformat.sign import NotebookNotary
    monkeypatch.setenv("JUPYTER_DATA_DIR", str(tmp_path / "data"))
    monkeypatch.setenv("IRB140_EXCHANGE", str(tmp_path / "exchange"))
    workspace = tmp_path / "lab"
    lab.seed(workspace)
    notary = NotebookNotary()
    assert notary.check_signature(nbformat.read(workspace / LESSON, as_version=4))
    config = workspace / "nbgrader_config.py"
    assert "course_id = 'irb140'" in config.read_text() and str(tmp_path / "exchange") in config.read_text()
    config.write_text("# the student's own\n")
    lab.seed(workspace)
    assert config.read_text() == "# the student's own\n"


def test_the_students_lab_has_the_student_tools_only(tmp_path):
    workspace = tmp_path / "lab"
    lab.seed(workspace)
    port = free_port()
    jupyter = str(Path(sys.executable).parent / "jupyter")
    env = lab.lab_environment({**os.environ, "HOME": str(tmp_path), "JUPYTER_DATA_DIR": str(tmp_path / "data"),
                               "JUPYTER_RUNTIME_DIR": str(tmp_path / "runtime")})
    server = subprocess.Popen([*lab.jupyter_command(workspace, jupyter, port=port, open_browser=False),
                               "--ServerApp.token=student"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                              text=True, env=env, start_new_session=True)
    log = []
    try:
        deadline = time.time() + 120
        while time.time() < deadline:
            line = server.stdout.readline()
            log.append(line)
            if "is running at" in line or "http://127.0.0.1" in line or server.poll() is not None:
                break

        def status(path: str) -> tuple[int, str]:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}{path}?token=student", timeout=30) as answer:
                    return answer.status, answer.read().decode()
            except urllib.error.HTTPError as error:
                return error.code, ""
            except urllib.error.URLError:  # not listening yet
                return 0, ""
        code, page = wait_until(lambda: (lambda r: r if r[0] == 200 else None)(status("/lab")), deadline,
                                "JupyterLab to answer")
        disabled = json.loads(re.search(r'id="jupyter-config-data"[^>]*>(.*?)</script>', page, re.S).group(1))
        assert {"@jupyter/nbgrader:create-assignment", "@jupyter/nbgrader:menu",
                "@jupyter/nbgrader:course-list"} <= set(disabled["disabledExtensions"])
        assert "@jupyter/nbgrader:assignment-list" not in disabled["disabledExtensions"]
        assert status("/formgrader")[0] == 404  # the teacher's grading tools are not served
    finally:
        os.killpg(server.pid, signal.SIGTERM)
        server.wait(60)
    assert "No nbgrader_config.py file found" not in "".join(log) + server.stdout.read()


def remaining_ms(deadline: float) -> float:
    """What is left until ``deadline`` (a time.time()) as a Playwright timeout, in milliseconds."""
    return max(1000.0, (deadline - time.time()) * 1000.0)


def wait_for(page, expression: str, deadline: float, what: str):
    """The truthy value of the page script ``expression`` once it has one; an AssertionError naming
    ``what`` when ``deadline`` passes first."""
    from playwright.sync_api import TimeoutError as PlaywrightTimeout
    try:
        return page.wait_for_function(expression, timeout=remaining_ms(deadline), polling=500).json_value()
    except PlaywrightTimeout:
        raise AssertionError(f"timed out waiting for {what}") from None


def kernel_states(base: str, token: str) -> list[str]:
    """The execution state of each running kernel, from the server's REST API."""
    with urllib.request.urlopen(f"{base}/api/kernels?token={token}", timeout=10) as answer:
        return [kernel["execution_state"] for kernel in json.loads(answer.read())]


def wait_until(condition, deadline: float, what: str):
    while time.time() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.5)
    raise AssertionError(f"timed out waiting for {what}")


@pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed: `apt-get install chromium` (as .ci/run "
                    "does) to drive JupyterLab in a real browser")
def test_a_student_runs_a_lesson_top_to_bottom_in_jupyterlab(tmp_path):
    from playwright.sync_api import sync_playwright

    before_digest, before_processes = tracked_lessons_digest(), set(stack_processes())
    workspace = tmp_path / "lab"
    lab.seed(workspace)
    home = tmp_path / "home"
    home.mkdir()
    settings = home / "lab-settings" / "@jupyterlab" / "notebook-extension"
    settings.mkdir(parents=True)
    # every cell in the page (no virtual scrolling), so that the test can read every prompt
    (settings / "tracker.jupyterlab-settings").write_text(json.dumps({"windowingMode": "none"}))
    env = {**os.environ, "HOME": str(home), "JUPYTER_CONFIG_DIR": str(home / ".jupyter"),
           "JUPYTER_RUNTIME_DIR": str(home / "runtime"), "IPYTHONDIR": str(home / ".ipython"),
           "JUPYTERLAB_SETTINGS_DIR": str(home / "lab-settings"),
           "JUPYTERLAB_WORKSPACES_DIR": str(home / "workspaces")}
    port = free_port()
    jupyter = str(Path(sys.executable).parent / "jupyter")
    server = subprocess.Popen(lab.jupyter_command(workspace, jupyter, port=port, open_browser=False),
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=lab.lab_environment(env),
                              start_new_session=True)
    deadline = time.time() + 360
    try:
        url = None
        log = []
        while url is None and time.time() < deadline:
            line = server.stdout.readline()
            if not line and server.poll() is not None:
                break
            log.append(line)
            found = re.search(rf"(http://127\.0\.0\.1:{port}/lab\?token=\w+)", line)
            url = found and found.group(1)
        assert url, "JupyterLab printed no URL with a token:\n" + "".join(log[-30:])
        token = url.split("token=")[1]
        addresses = listening_addresses([server.pid])
        assert addresses and all(a.startswith("127.0.0.1:") for a in addresses), addresses
        base = f"http://127.0.0.1:{port}"
        with sync_playwright() as playwright:
            # Debian's chromium, driven by Playwright's own protocol client: nothing is downloaded
            browser = playwright.chromium.launch(
                executable_path=CHROMIUM, headless=True, env={**env, "HOME": str(tmp_path / "chromium")},
                args=["--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                      "--disable-quic", "--no-first-run", "--disable-background-networking",
                      "--disable-component-update", "--disable-sync"])
            try:
                page = browser.new_page(viewport={"width": 1400, "height": 1000})
                page.goto(f"{base}/lab/tree/{LESSON}?token={token}", timeout=remaining_ms(deadline))
                student_session(page, base, token, deadline)
            finally:
                browser.close()
    finally:
        os.killpg(server.pid, signal.SIGTERM)  # JupyterLab shuts its kernels down on SIGTERM
        server.wait(60)
    assert tracked_lessons_digest() == before_digest  # the student worked on copies
    survivors = set(stack_processes()) - before_processes
    for _ in range(20):
        if not survivors:
            break
        time.sleep(0.5)
        survivors = set(stack_processes()) - before_processes
    assert not survivors, survivors
    assert kernels_under(home) == []


OUTPUTS = "[...document.querySelectorAll('.jp-OutputArea-output')].map(o => o.textContent)"


def student_session(page, base: str, token: str, deadline: float):
    """What a student does: Run All in lesson 01, a wrong answer, its feedback, the fix; then
    lesson 07's sliders after Run All."""
    code_cells = run_all(page, base, token, deadline)
    menus = page.evaluate("[...document.querySelectorAll('.lm-MenuBar-item')].map(m => m.textContent.trim())")
    assert "Nbgrader" not in menus and "Run" in menus, menus  # no teacher's menu in a student's lab
    assert page.locator("text=Create Assignment").count() == 0
    errors = page.evaluate(f"{OUTPUTS}.filter(t => /Traceback|Error:/.test(t)).map(t => t.slice(0, 300))")
    assert errors == [], errors
    checks = page.evaluate(f"{OUTPUTS}.filter(t => t.includes('not done yet'))")
    assert len(checks) >= 2, checks  # the shipped stubs run and say what to do
    assert code_cells > 8

    # the student answers the first exercise wrongly, reads what is off, fixes it, reads "correct"
    wrong = answer_cell(page, "def dh_transform", DH_IN_DEGREES, "not yet right", deadline)
    assert "degrees" in wrong, wrong  # the feedback names the mistake
    right = answer_cell(page, "def dh_transform", DH_RIGHT, "correct", deadline)
    assert "not yet right" not in right and "agree" in right, right

    # lesson 07 after Run All: the sliders pose the arm and change the holding torques
    page.keyboard.press("Control+s")  # save: a notebook with unsaved changes holds the page
    wait_for(page, "!document.querySelector('.jp-mod-dirty')", deadline, "the student's notebook to be saved")
    page.goto(f"{base}/lab/tree/07_meshcat_animation.ipynb?token={token}", timeout=remaining_ms(deadline))
    run_all(page, base, token, deadline, kernels=2)
    torques = f"{OUTPUTS}.find(t => t.includes('holding torques G(q)'))"
    home = wait_for(page, torques, deadline, "the holding torques under the sliders")
    handle = page.locator(".widget-slider").nth(1).locator(".noUi-handle")
    handle.scroll_into_view_if_needed(timeout=remaining_ms(deadline))
    handle.focus()
    for _ in range(30):  # joint 2 forward by 30 steps of 1 degree, with the keyboard
        page.keyboard.press("ArrowRight")
    before = home.split("holding torques", 1)[1]
    moved = wait_for(page, f"(() => {{ const t = {torques}; return t && t.split('holding torques')[1] !== "
                           f"{json.dumps(before)} ? t : null; }})()", min(deadline, time.time() + 60),
                     "the holding torques to follow the slider")
    assert "q2 (deg)30.00" in moved, moved  # the slider itself moved by the 30 key presses
    assert holding_torques(moved)[1] != holding_torques(home)[1], (home, moved)
    wait_until(lambda: set(kernel_states(base, token)) == {"idle"}, deadline, "the kernels to be idle")
    errors = page.evaluate(f"{OUTPUTS}.filter(t => /Traceback|Error:|ViewerError/.test(t)).map(t => t.slice(0, 300))")
    assert errors == [], errors


def run_all(page, base: str, token: str, deadline: float, kernels: int = 1) -> int:
    """Run All Cells from JupyterLab's Run menu, as a student would (mouse clicks on the menu);
    returns the number of code cells once every one has run and the kernels are idle."""
    wait_for(page, "document.querySelectorAll('.jp-Notebook .jp-Cell').length > 10", deadline, "the lesson to open")
    wait_until(lambda: kernel_states(base, token).count("idle") == kernels, deadline, "the lesson's kernel to start")
    page.locator(".lm-MenuBar-item").filter(has_text=re.compile(r"^\s*Run\s*$")).click(timeout=remaining_ms(deadline))
    page.locator(".lm-Menu .lm-Menu-item").filter(
        has=page.locator(".lm-Menu-itemLabel").filter(has_text=re.compile(r"^\s*Run All Cells\s*$"))
    ).click(timeout=remaining_ms(deadline))
    wait_for(page, "(() => { const prompts = [...document.querySelectorAll('.jp-Notebook .jp-CodeCell "
                   ".jp-InputPrompt')].map(p => p.textContent.trim());"
                   "return prompts.length > 0 && prompts.every(p => /^\\[\\d+\\]:$/.test(p)); })()",
             deadline, "every cell to run")
    wait_until(lambda: set(kernel_states(base, token)) == {"idle"}, deadline, "the kernel to be idle")
    return page.evaluate("document.querySelectorAll('.jp-Notebook .jp-CodeCell').length")


DH_RIGHT = """def dh_transform(a, d, alpha, theta):
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0.0, sa, ca, d], [0.0, 0.0, 0.0, 1.0]])


check_dh_transform(dh_transform)"""
DH_IN_DEGREES = DH_RIGHT.replace("ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)",
                                 "theta, alpha = np.radians(theta), np.radians(alpha)\n"
                                 "    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)")


def answer_cell(page, marker: str, code: str, status: str, deadline: float) -> str:
    """Type ``code`` into the code cell whose source contains ``marker`` (click into its editor,
    select all, insert), run it with Shift+Enter and return its output once it shows ``status``
    (the feedback as the page shows it)."""
    cell = (f"[...document.querySelectorAll('.jp-Notebook .jp-CodeCell')]"
            f".find(c => c.querySelector('.jp-InputArea').textContent.includes({json.dumps(marker)}))")
    editor = (page.locator(".jp-Notebook .jp-CodeCell")
              .filter(has=page.locator(".jp-InputArea").filter(has_text=marker)).first.locator(".cm-content"))
    editor.scroll_into_view_if_needed(timeout=remaining_ms(deadline))
    editor.click(timeout=remaining_ms(deadline))
    wait_for(page, f"{cell}.querySelector('.cm-content').contains(document.activeElement)", time.time() + 20,
             "the exercise cell's editor to take the keyboard")
    deadline = min(deadline, time.time() + 90)
    page.keyboard.press("Control+a")
    page.keyboard.insert_text(code)
    page.keyboard.press("Shift+Enter")
    other = "correct" if status == "not yet right" else "not yet right"
    try:
        return wait_for(page, f"(() => {{ const o = {cell}.querySelector('.jp-OutputArea'); "
                              f"const t = o ? o.textContent : ''; return t.includes({json.dumps(status)}) && "
                              f"!t.includes('not done') && (!t.includes({json.dumps(other)}) || "
                              f"{json.dumps(status)} === 'not yet right') ? t : null; }})()",
                        deadline, f"the check to say {status}")
    except AssertionError:
        seen = page.evaluate(f"(() => {{ const c = {cell}; return c ? c.textContent.slice(0, 1500) : 'no cell'; }})()")
        raise AssertionError(f"the check did not say {status}; the cell reads: {seen}") from None


def holding_torques(text: str) -> list[float]:
    """The numbers of the line 'holding torques G(q) (N m): [...]' the sliders print."""
    return [float(x) for x in re.findall(r"-?\d+\.?\d*", text.split("holding torques G(q) (N m):", 1)[1])]


def kernels_under(folder: Path) -> list[int]:
    """Kernels whose connection file lies under ``folder`` that are still running."""
    found = []
    for entry in Path("/proc").glob("[0-9]*"):
        try:
            command = entry.joinpath("cmdline").read_bytes().decode(errors="replace")
        except OSError:
            continue
        if "ipykernel" in command and str(folder) in command:
            found.append(int(entry.name))
    return found
