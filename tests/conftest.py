"""Shared fixtures: derived models are computed once per test session."""

import numpy as np
import pytest

from irb140.derivation import derive
from irb140.arms import datasheet, paper


@pytest.fixture(scope="session")
def irb140_models():
    """Canonical models of both IRB 140 parameter sets, by name."""
    return {"paper": derive(paper(), count_ops=False), "datasheet": derive(datasheet(), count_ops=False)}


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)


STACK_PROCESSES = ("ipyparallel", "ipcontroller", "ipengine", "mpiexec", "hydra_pmi_proxy", "meshcat", "chromium")


def listening_addresses(pids):
    """Local addresses of the TCP listeners owned by any of ``pids`` (from ``ss -ltnp``)."""
    import subprocess
    output = subprocess.run(["ss", "-ltnpH"], capture_output=True, text=True, check=True).stdout
    return [line.split()[3] for line in output.splitlines() if any(f"pid={pid}," in line for pid in pids)]


def _parent(pid):
    from pathlib import Path
    try:
        return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])
    except (OSError, ValueError, IndexError):
        return 0


def _ours_or_orphaned(pid):
    """Started by this test session (a descendant), or orphaned (re-parented to init): not a
    process of some other program running beside us."""
    import os
    if _parent(pid) <= 1:
        return True
    while pid > 1:
        pid = _parent(pid)
        if pid == os.getpid():
            return True
    return False


def stack_processes():
    """Processes of the project's stack (ipyparallel, MPI, meshcat, browsers) that this session
    started or left orphaned, by pid."""
    from pathlib import Path
    found = {}
    for entry in Path("/proc").glob("[0-9]*"):
        try:
            command = entry.joinpath("cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if any(name in command for name in STACK_PROCESSES) and "pytest" not in command \
                and _ours_or_orphaned(int(entry.name)):
            found[int(entry.name)] = command
    return found


@pytest.fixture(scope="session", autouse=True)
def no_processes_left_behind():
    """After the whole session, nothing the package started may still be running."""
    import time
    before = stack_processes()
    yield
    deadline = time.monotonic() + 10
    while (left := {p: c for p, c in stack_processes().items() if p not in before}) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not left, f"processes left behind: {left}"
