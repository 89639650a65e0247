"""Time to the first fast function, per arm, each step in a fresh process with an empty cache.

What a user with their own arm waits for (issue 32): deriving the model (and caching it), the
NumPy functions, the first compile of the C library; then, in a second new process on the same
cache, loading the model back, opening the cached library and generating the NumPy functions
again. Each arm runs in its own processes, so nothing one arm built or imported helps another.
"""

from __future__ import annotations

import importlib.metadata
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from ..arms import datasheet, panda
from ..urdf import bundled_urdf, robot_from_urdf

GOALS_S = {  # issue 32's goals: numeric() NumPy cold, C first compile, the readable model derived and loaded
    "IRB 140": {"numpy": 1.0, "c_first": 5.0},
    "UR5": {},
    "KUKA iiwa 14": {"c_first": 10.0, "readable": 10.0, "readable_load": 0.5},
    "Panda 7": {"numpy": 2.0, "c_first": 15.0},
    "Panda 8": {"numpy": 4.0, "c_first": 30.0},
}

# run in a new interpreter: the arm's name and the step come as arguments, never as code
_CHILD = """
import json, sys, time, warnings
warnings.simplefilter("ignore")
start = time.perf_counter()
from irb140.study.first_function import arm
from irb140.cache import load_or_derive
times = {"import_s": time.perf_counter() - start}
robot = arm(sys.argv[1])
start = time.perf_counter()
model = load_or_derive(robot, simplify=sys.argv[2])
times["model_s"] = time.perf_counter() - start
times["dof"] = robot.dof
if sys.argv[2] != "canonical":  # the level's derivation and loading only
    print(json.dumps(times))
    raise SystemExit
start = time.perf_counter()
model.numeric()
times["numpy_s"] = time.perf_counter() - start
start = time.perf_counter()
compiled = model.numeric("c")
times["c_s"] = time.perf_counter() - start
times["backend"] = compiled.backend
times["operations"] = sum(compiled.operation_counts.values())
print(json.dumps(times))
"""


def panda8_urdf() -> Path | None:
    """example-robot-data's Panda URDF (a test-only oracle: None when it is not installed).

    Returns
    -------
    pathlib.Path or None

    Examples
    --------
    >>> path = panda8_urdf()
    >>> path is None or path.name == "panda.urdf"
    True
    """
    try:
        robots = importlib.metadata.distribution("example-robot-data").locate_file(
            "cmeel.prefix/share/example-robot-data/robots")
    except importlib.metadata.PackageNotFoundError:
        return None
    path = Path(str(robots)) / "panda_description" / "urdf" / "panda.urdf"
    return path if path.is_file() else None


def arm(name: str):
    """The robot measured under ``name``: the IRB 140 (datasheet), the UR5 and the KUKA iiwa 14 shipped
    with the package, the catalogue's 7-joint Panda, or example-robot-data's Panda to its left
    finger (8 joints).

    Parameters
    ----------
    name : str
        One of the keys of :data:`GOALS_S`.

    Returns
    -------
    Robot

    Raises
    ------
    ValueError
        For another name, or for "Panda 8" without example-robot-data.

    Examples
    --------
    >>> arm("Panda 7").dof
    7
    """
    if name == "Panda 8":
        path = panda8_urdf()
        if path is None:
            raise ValueError("Panda 8: example-robot-data is not installed (requirements-oracles.txt)")
        return robot_from_urdf(path, tip="panda_leftfinger")
    makers = {"IRB 140": datasheet, "UR5": lambda: robot_from_urdf(bundled_urdf("ur5")),
              "KUKA iiwa 14": lambda: robot_from_urdf(bundled_urdf("iiwa14")), "Panda 7": panda}
    if name not in makers:
        raise ValueError(f"arm: {name!r} is not one of {[*makers, 'Panda 8']}")
    return makers[name]()


def _run(name: str, cache: str, timeout: float, simplify: str = "canonical") -> dict:
    environment = {**os.environ, "IRB140_CACHE_DIR": cache}
    result = subprocess.run([sys.executable, "-c", _CHILD, name, simplify], capture_output=True, text=True,
                            env=environment, timeout=timeout)
    if result.returncode != 0:
        raise RuntimeError(f"{name}: the measuring process failed: {result.stderr.strip()[-800:]}")
    return json.loads(result.stdout.strip().splitlines()[-1])


def bench_first_function(log=print, timeout: float = 600.0) -> dict:
    """Per arm, in new processes: derive and cache, NumPy functions, first C compile; then load it
    all back in another new process. Arms whose files are missing (Panda 8 without
    example-robot-data) are left out and said.

    Parameters
    ----------
    log : callable
        Where progress lines go.
    timeout : float
        Seconds one process may take.

    Returns
    -------
    dict
        Arm -> {"first": ..., "again": ..., "goals_s": ...}, seconds.

    Examples
    --------
    Not run here (it compiles each arm, about a minute in all); from the shell::

        python -m irb140 bench numeric
    """
    report = {}
    for name in GOALS_S:
        if name == "Panda 8" and panda8_urdf() is None:
            log("Panda 8: example-robot-data is not installed, left out")
            continue
        with tempfile.TemporaryDirectory(prefix="irb140-first-") as cache:
            first = _run(name, cache, timeout)
            again = _run(name, cache, timeout)
            if "readable" in GOALS_S[name]:
                readable = {"first": _run(name, cache, timeout, "readable"), "again": _run(name, cache, timeout, "readable")}
        report[name] = {"first": first, "again": again, "goals_s": GOALS_S[name]}
        log(f"{name} ({first['dof']} joints, {first['operations']:,} operations): derive {first['model_s']:.2f} s, "
            f"NumPy {first['numpy_s']:.2f} s, first C compile {first['c_s']:.1f} s; in a new process: "
            f"load {again['model_s']:.2f} s, C {again['c_s']:.2f} s, NumPy {again['numpy_s']:.2f} s")
        if "readable" in GOALS_S[name]:
            report[name]["readable"] = readable
            log(f"{name}, readable model: derive {readable['first']['model_s']:.1f} s, "
                f"load in a new process {readable['again']['model_s']:.2f} s")
    return report


__all__ = ["arm", "bench_first_function", "GOALS_S", "panda8_urdf"]
