"""The classroom path, driven by a real browser: `make lab`'s JupyterLab on a seeded lab folder,
a lesson opened in headless Chromium (over the DevTools protocol), Run All through the menus, no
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


class DevTools:
    """A minimal client of Chromium's DevTools protocol (one page)."""

    def __init__(self, port: int, deadline: float):
        import websocket
        while True:
            try:
                pages = json.loads(urllib.request.urlopen(f"http://127.0.0.1:{port}/json", timeout=2).read())
                page = next(p for p in pages if p["type"] == "page")
                break
            except (OSError, StopIteration, ValueError):
                if time.time() > deadline:
                    raise
                time.sleep(0.3)
        self.socket = websocket.create_connection(page["webSocketDebuggerUrl"], timeout=30)
        self.next_id = 0

    def call(self, method: str, **params):
        self.next_id += 1
        self.socket.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            message = json.loads(self.socket.recv())
            if message.get("id") == self.next_id:
                if "error" in message:
                    raise RuntimeError(f"{method}: {message['error']}")
                return message.get("result", {})

    def evaluate(self, expression: str):
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in result:
            raise RuntimeError(f"page script failed: {result['exceptionDetails']}")
        return result["result"].get("value")

    def wait_for(self, expression: str, deadline: float, what: str):
        while time.time() < deadline:
            value = self.evaluate(expression)
            if value:
                return value
            time.sleep(0.5)
        raise AssertionError(f"timed out waiting for {what}")

    def click(self, element_js: str, what: str):
        """A real mouse click (move, press, release) at the centre of the element ``element_js`` finds."""
        box = self.evaluate(f"(() => {{ const e = {element_js}; if (!e) return null;"
                            "const r = e.getBoundingClientRect(); return [r.x + r.width / 2, r.y + r.height / 2]; })()")
        assert box, f"nothing on the page is {what}"
        for kind in ("mouseMoved", "mousePressed", "mouseReleased"):
            self.call("Input.dispatchMouseEvent", type=kind, x=box[0], y=box[1], button="left", clickCount=1)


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
    port, debug_port = free_port(), free_port()
    jupyter = str(Path(sys.executable).parent / "jupyter")
    server = subprocess.Popen(lab.jupyter_command(workspace, jupyter, port=port, open_browser=False),
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
                              start_new_session=True)
    browser = None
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

        profile = tmp_path / "chromium"
        browser = subprocess.Popen(
            [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
             "--enable-unsafe-swiftshader", "--disable-quic", "--no-first-run", "--disable-background-networking",
             "--disable-component-update", "--disable-sync", f"--user-data-dir={profile}", "--window-size=1400,1000",
             f"--remote-debugging-port={debug_port}", "--remote-debugging-address=127.0.0.1",
             f"http://127.0.0.1:{port}/lab/tree/{LESSON}?token={token}"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env={**env, "HOME": str(profile)},
            start_new_session=True)
        page = DevTools(debug_port, deadline)
        base = f"http://127.0.0.1:{port}"
        code_cells = run_all(page, base, token, deadline)
        errors = page.evaluate("[...document.querySelectorAll('.jp-OutputArea-output')].map(o => o.textContent)"
                               ".filter(t => /Traceback|Error:/.test(t)).map(t => t.slice(0, 300))")
        assert errors == [], errors
        checks = page.evaluate("[...document.querySelectorAll('.jp-OutputArea-output')].map(o => o.textContent)"
                               ".filter(t => t.includes('not done yet'))")
        assert len(checks) >= 2, checks  # the shipped stubs run and say what to do
        assert code_cells > 8

        # the student answers the first exercise wrongly, reads what is off, fixes it, reads "correct"
        wrong = answer_cell(page, "def dh_transform", DH_IN_DEGREES, "not yet right", deadline)
        assert "degrees" in wrong, wrong  # the feedback names the mistake
        right = answer_cell(page, "def dh_transform", DH_RIGHT, "correct", deadline)
        assert "not yet right" not in right and "agree" in right, right

        # lesson 07 after Run All: the sliders pose the arm and change the holding torques
        for kind in ("rawKeyDown", "keyUp"):  # save (Ctrl+S): a notebook with unsaved changes holds the page
            page.call("Input.dispatchKeyEvent", type=kind, modifiers=2, key="s", code="KeyS", windowsVirtualKeyCode=83)
        page.wait_for("!document.querySelector('.jp-mod-dirty')", deadline, "the student's notebook to be saved")
        page.call("Page.navigate", url=f"{base}/lab/tree/07_meshcat_animation.ipynb?token={token}")
        run_all(page, base, token, deadline, kernels=2)
        torques = ("[...document.querySelectorAll('.jp-OutputArea-output')].map(o => o.textContent)"
                   ".find(t => t.includes('holding torques G(q)'))")
        home = page.wait_for(torques, deadline, "the holding torques under the sliders")
        page.evaluate("[...document.querySelectorAll('.widget-slider')][1].scrollIntoView({block: 'center'})")
        page.evaluate("[...document.querySelectorAll('.widget-slider')][1].querySelector('.noUi-handle').focus()")
        for _ in range(30):  # joint 2 forward by 30 steps of 1 degree, with the keyboard
            for kind in ("rawKeyDown", "keyUp"):
                page.call("Input.dispatchKeyEvent", type=kind, key="ArrowRight", code="ArrowRight",
                          windowsVirtualKeyCode=39)
        before = home.split("holding torques", 1)[1]
        moved = page.wait_for(f"(() => {{ const t = {torques}; return t && t.split('holding torques')[1] !== "
                              f"{json.dumps(before)} ? t : null; }})()", min(deadline, time.time() + 60),
                              "the holding torques to follow the slider")
        assert "q2 (deg)30.00" in moved, moved  # the slider itself moved by the 30 key presses
        assert holding_torques(moved)[1] != holding_torques(home)[1], (home, moved)
        wait_until(lambda: set(kernel_states(base, token)) == {"idle"}, deadline, "the kernels to be idle")
        errors = page.evaluate("[...document.querySelectorAll('.jp-OutputArea-output')].map(o => o.textContent)"
                               ".filter(t => /Traceback|Error:|ViewerError/.test(t)).map(t => t.slice(0, 300))")
        assert errors == [], errors
    finally:
        if browser is not None:
            os.killpg(browser.pid, signal.SIGTERM)
            browser.wait(30)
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


def run_all(page, base: str, token: str, deadline: float, kernels: int = 1) -> int:
    """Run All Cells from JupyterLab's Run menu, as a student would; returns the number of code cells
    once every one has run and the kernels are idle."""
    page.wait_for("document.querySelectorAll('.jp-Notebook .jp-Cell').length > 10", deadline, "the lesson to open")
    wait_until(lambda: kernel_states(base, token).count("idle") == kernels, deadline, "the lesson's kernel to start")
    page.click("[...document.querySelectorAll('.lm-MenuBar-item')].find(e => e.textContent.trim() === 'Run')",
               "the Run menu")
    item = ("[...document.querySelectorAll('.lm-Menu .lm-Menu-item')]"
            ".find(e => (e.querySelector('.lm-Menu-itemLabel') || e).textContent.trim() === 'Run All Cells')")
    page.wait_for(f"{item} !== undefined", deadline, "the Run menu to open")
    page.click(item, "the menu item Run All Cells")
    page.wait_for("(() => { const prompts = [...document.querySelectorAll('.jp-Notebook .jp-CodeCell "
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
    """Type ``code`` into the code cell whose source contains ``marker`` (select all, insert), run it
    with Shift+Enter and return its output once it shows ``status`` (the feedback as the page shows it)."""
    cell = (f"[...document.querySelectorAll('.jp-Notebook .jp-CodeCell')]"
            f".find(c => c.querySelector('.jp-InputArea').textContent.includes({json.dumps(marker)}))")
    page.evaluate(f"{cell}.scrollIntoView({{block: 'center'}})")  # a click lands only on what is in view
    time.sleep(0.5)
    page.click(f"{cell}.querySelector('.cm-content')", "the exercise cell's editor")
    page.wait_for(f"{cell}.querySelector('.cm-content').contains(document.activeElement)", time.time() + 20,
                  "the exercise cell's editor to take the keyboard")
    deadline = min(deadline, time.time() + 90)
    for kind in ("rawKeyDown", "keyUp"):
        page.call("Input.dispatchKeyEvent", type=kind, modifiers=2, key="a", code="KeyA", windowsVirtualKeyCode=65)
    page.call("Input.insertText", text=code)
    for kind in ("rawKeyDown", "keyUp"):
        page.call("Input.dispatchKeyEvent", type=kind, modifiers=8, key="Enter", code="Enter", windowsVirtualKeyCode=13)
    other = "correct" if status == "not yet right" else "not yet right"
    try:
        return _wait_for_status(page, cell, status, other, deadline)
    except AssertionError:
        seen = page.evaluate(f"(() => {{ const c = {cell}; return c ? c.textContent.slice(0, 1500) : 'no cell'; }})()")
        raise AssertionError(f"the check did not say {status}; the cell reads: {seen}") from None


def _wait_for_status(page, cell, status, other, deadline):
    return page.wait_for(f"(() => {{ const o = {cell}.querySelector('.jp-OutputArea'); const t = o ? o.textContent : '';"
                         f" return t.includes({json.dumps(status)}) && !t.includes('not done') && "
                         f"(!t.includes({json.dumps(other)}) || {json.dumps(status)} === 'not yet right') ? t : null; }})()",
                         deadline, f"the check to say {status}")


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
