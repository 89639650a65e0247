"""Set-up: the interpreter check that `make` runs first, and the three dependency files in step."""

import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from packaging.requirements import Requirement

ROOT = Path(__file__).resolve().parent.parent
CHECK = ROOT / "tools" / "check_python.py"


def lock(files=("requirements.txt", "requirements-oracles.txt")):
    pins = {}
    for lock_file in files:
        for line in (ROOT / lock_file).read_text().splitlines():
            line = line.split("#", 1)[0].strip()
            if line:
                name, version = line.split("==")
                pins[re.sub(r"[-_.]+", "-", name).lower()] = version
    return pins


def test_the_oracles_lock_pins_nothing_the_project_lock_pins():
    project, oracles = lock(("requirements.txt",)), lock(("requirements-oracles.txt",))
    assert {"pin", "example-robot-data"} <= set(oracles) and not set(project) & set(oracles)


def test_pyproject_dependencies_are_all_satisfied_by_the_lock():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    wanted = list(project["dependencies"]) + [d for group in project["optional-dependencies"].values() for d in group]
    pins = lock()
    for text in wanted:
        requirement = Requirement(text)
        name = re.sub(r"[-_.]+", "-", requirement.name).lower()
        if name == "irb140":
            continue
        assert name in pins, f"pyproject.toml needs {text} but requirements.txt does not pin it"
        assert requirement.specifier.contains(pins[name]), f"{text} excludes the pinned {name}=={pins[name]}"


def test_environment_yml_pins_the_same_versions_as_the_lock():
    pins = lock()
    entries = re.findall(r"^\s+- (?:pip:\s*)?([A-Za-z0-9_.-]+)\s*(==?)\s*([0-9][^\s#]*)", (ROOT / "environment.yml").read_text(),
                         re.MULTILINE)
    assert len(entries) > 10
    for name, _, version in entries:
        name = re.sub(r"[-_.]+", "-", name).lower()
        if name == "python":
            assert version == "3.11"
            continue
        assert pins.get(name) == version, f"environment.yml has {name} {version}, requirements.txt {pins.get(name)}"


def run_check(python, env=None):
    return subprocess.run([python, str(CHECK)], capture_output=True, text=True, env=env, timeout=60)


def test_check_accepts_this_interpreter():
    result = run_check(sys.executable)
    assert result.returncode == 0, result.stderr


def fake_python_without_ensurepip(tmp_path):
    """This interpreter with `ensurepip` shadowed, as Debian's python3 is without python3-venv."""
    stub = tmp_path / "stub"
    (stub / "ensurepip").mkdir(parents=True)
    (stub / "ensurepip" / "__init__.py").write_text("raise ModuleNotFoundError('No module named ensurepip')\n")
    wrapper = tmp_path / "python3"
    wrapper.write_text(f"#!/bin/sh\nPYTHONPATH={stub} exec {sys.executable} \"$@\"\n")
    wrapper.chmod(0o755)
    return wrapper


def test_check_names_python3_venv_when_ensurepip_is_missing(tmp_path):
    result = run_check(str(fake_python_without_ensurepip(tmp_path)))
    assert result.returncode == 1
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "python3-venv" in lines[0] and "Python 3." in lines[0]


OLD_PYTHONS = [p for p in (shutil.which("python3.10"), shutil.which("python3.9"),
                           str(Path.home() / ".pyenv/versions/3.10.13/bin/python3"))
               if p and Path(p).exists() and subprocess.run([p, "-c", ""], capture_output=True).returncode == 0]


@pytest.mark.skipif(not OLD_PYTHONS, reason="no Python older than 3.11 on this machine to try the check with")
def test_check_refuses_an_old_python_in_one_line():
    result = run_check(OLD_PYTHONS[0])
    assert result.returncode == 1
    assert len(result.stderr.strip().splitlines()) == 1
    assert "needs Python 3.11, 3.12 or 3.13" in result.stderr and "found Python 3." in result.stderr


@pytest.mark.skipif(shutil.which("make") is None, reason="make is not installed")
@pytest.mark.parametrize("python", ["missing", "no ensurepip"])
def test_make_stops_before_creating_anything(tmp_path, python):
    interpreter = "no-such-python3" if python == "missing" else str(fake_python_without_ensurepip(tmp_path))
    venv = tmp_path / "venv"
    env = {k: v for k, v in os.environ.items() if not k.startswith("MAKE")}
    result = subprocess.run(["make", "-C", str(ROOT), "setup", f"PYTHON={interpreter}", f"VENV={venv}"],
                            capture_output=True, text=True, env=env, timeout=120)
    assert result.returncode != 0
    assert not venv.exists()
    message = [line for line in result.stderr.splitlines() if line.startswith("make: ") and "***" not in line]
    assert len(message) == 1 and ("python3-venv" in message[0] or "no 'no-such-python3' found" in message[0])


def test_make_clean_removes_only_what_the_build_made(tmp_path):
    import shutil
    import subprocess
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    clone = tmp_path / "clone"
    shutil.copytree(root, clone, ignore=shutil.ignore_patterns(  # the tracked files, as a fresh clone has them
        ".venv", ".git", "lab", "runs", "__pycache__", "summary.json", "trajectory_*.csv", "fig*.png", "*.html",
        "bench_demo*"))
    stored = sorted(p.name for p in (clone / "results").iterdir())
    assert "bench.json" in stored
    (clone / "results" / "summary.json").write_text("{}")  # what the demo writes
    (clone / "results" / "runs" / "20260101-000000").mkdir(parents=True)
    (clone / "lab").mkdir()
    (clone / "lab" / "01_dh_kinematics.ipynb").write_text("a student's work")
    subprocess.run(["make", "clean"], cwd=clone, check=True, capture_output=True)
    assert sorted(p.name for p in (clone / "results").iterdir()) == stored
    assert (clone / "lab" / "01_dh_kinematics.ipynb").read_text() == "a student's work"
    assert not (clone / "results" / "runs").exists() and not (clone / "results" / "summary.json").exists()


def test_license_citation_and_version_agree():
    import tomllib
    from pathlib import Path
    import yaml
    import irb140
    root = Path(__file__).resolve().parents[1]
    project = tomllib.loads((root / "pyproject.toml").read_text())["project"]
    citation = yaml.safe_load((root / "CITATION.cff").read_text())
    assert project["license"] == citation["license"] == "MIT" and (root / "LICENSE").read_text().startswith("MIT License")
    # one version source: irb140.__version__, which pyproject.toml reads and CITATION.cff repeats
    assert project["dynamic"] == ["version"] and "version" not in project
    assert tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]["dynamic"]["version"] == \
        {"attr": "irb140.__version__"}
    assert str(citation["version"]) == irb140.__version__, "CITATION.cff's version: update it with irb140.__version__"
    import importlib.metadata
    assert importlib.metadata.version("irb140") == irb140.__version__
    assert citation["references"][0]["title"].startswith("Evaluation of Sequential and Parallel Strategies for IRB 140")
    assert project["scripts"]["irb140"] == "irb140.__main__:main"
