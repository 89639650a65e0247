"""The processes the package starts, and how it stops them: exactly those, never the user's others.

A cluster marks every process it launches with ``IRB140_CLUSTER=<its folder>`` in their
environment (:data:`MARK`); :func:`cluster_processes` finds them (and their descendants) in
``/proc``, :func:`reap` stops them, and a watchdog process (:func:`start_watchdog`) does the
same if the owner dies without stopping its cluster. A process is named by its pid *and* its start
time, so a reused pid is never taken for it. Linux only (``/proc``).
"""

from __future__ import annotations

import contextlib
import os
import select
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

WATCHDOG = "irb140-cluster-watchdog"  # names the watchdog process (for ps)
# Set in the environment of every process a cluster launches, its value the cluster's own folder:
# stopping a cluster stops exactly the processes that carry its mark (and their descendants), never
# other processes of the owner's
MARK = "IRB140_CLUSTER"


# --- processes --------------------------------------------------------------------------------------

def start_time(pid: int) -> int | None:
    """When a process started (clock ticks since boot), or None when it does not run.

    A pid and its start time name one process, even after the pid is reused.

    Parameters
    ----------
    pid : int
        The process id.

    Returns
    -------
    int or None

    Examples
    --------
    >>> import os
    >>> start_time(os.getpid()) > 0
    True
    """
    try:
        return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[19])
    except (OSError, ValueError, IndexError):
        return None


def identities(pids) -> dict[int, int]:
    """Pid -> start time of the processes that run: a pair that names one process even after the pid is reused.

    Parameters
    ----------
    pids : iterable of int
        The processes.

    Returns
    -------
    dict of int to int
        Those that run (the others are left out).

    Examples
    --------
    >>> import os
    >>> list(identities([os.getpid()])) == [os.getpid()]
    True
    """
    return {pid: start for pid in pids if (start := start_time(pid)) is not None}


def same_process(pid: int, start: int) -> bool:
    """Whether a pid still names the process that had this start time.

    Parameters
    ----------
    pid : int
        The process id.
    start : int
        Its start time (:func:`start_time`).

    Returns
    -------
    bool

    Examples
    --------
    >>> import os
    >>> same_process(os.getpid(), start_time(os.getpid())), same_process(os.getpid(), -1)
    (True, False)
    """
    return start_time(pid) == start


def start_watchdog(profile_dir: str) -> subprocess.Popen:
    """A small process that outlives this one and cleans up after it.

    If this process dies without stopping its cluster (SIGKILL, a crash), the watchdog kills every
    process the cluster started and removes ``profile_dir``. It learns of this process's death from
    the end of its stdin pipe. Its own session keeps it out of the terminal's SIGHUP and SIGINT.

    Parameters
    ----------
    profile_dir : str
        The cluster's folder (its mark).

    Returns
    -------
    subprocess.Popen
        The watchdog; :func:`stop_watchdog` ends it.

    Examples
    --------
    >>> import tempfile
    >>> guard = start_watchdog(tempfile.mkdtemp())
    >>> stop_watchdog(guard); guard.returncode
    0
    """
    code = f"from irb140.processes import watchdog; watchdog({os.getpid()}, {profile_dir!r})"
    return subprocess.Popen([sys.executable, "-c", code, WATCHDOG], stdin=subprocess.PIPE,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)


def stop_watchdog(guard: subprocess.Popen):
    """Tell the watchdog that the cluster was stopped ("done"), and wait for it to exit.

    Parameters
    ----------
    guard : subprocess.Popen
        From :func:`start_watchdog`.

    Returns
    -------
    None

    Examples
    --------
    >>> import tempfile
    >>> guard = start_watchdog(tempfile.mkdtemp())
    >>> stop_watchdog(guard); guard.poll() is not None
    True
    """
    with contextlib.suppress(OSError, ValueError):
        guard.stdin.write(b"done\n")
        guard.stdin.close()
    try:
        guard.wait(timeout=10)
    except subprocess.TimeoutExpired:
        guard.kill()
        guard.wait()


def watchdog(owner: int, profile_dir: str, poll_s: float = 0.5):
    """The watchdog's loop (run in its own process by :func:`start_watchdog`).

    Every ``poll_s`` seconds it notes the cluster's processes (:func:`cluster_processes`, wherever
    they were re-parented); when ``owner`` dies without saying "done", it stops them all and
    removes the folder. Nothing else of the owner's is touched.

    Parameters
    ----------
    owner : int
        The process whose cluster it guards.
    profile_dir : str
        The cluster's folder (its mark).
    poll_s : float
        Seconds between looks.

    Returns
    -------
    None

    Examples
    --------
    Not run here (it blocks until its owner is gone); :func:`start_watchdog` starts it as::

        python -c "from irb140.processes import watchdog; watchdog(OWNER_PID, PROFILE_DIR)"
    """
    tracked: dict[int, int] = {}
    while True:
        ready, _, _ = select.select([sys.stdin], [], [], poll_s)
        if ready:
            line = sys.stdin.readline()
            if line.strip() == "done":
                return
            if line == "":
                break  # the pipe's other end closed: the owner is gone
        if os.getppid() != owner:
            break
        tracked.update(cluster_processes(profile_dir, tracked))
    tracked.update(cluster_processes(profile_dir, tracked))
    tracked.pop(os.getpid(), None)
    reap(tracked, grace=3.0, terminate_first=True)
    shutil.rmtree(profile_dir, ignore_errors=True)


def stop_on_signals() -> dict:
    """Turn SIGTERM and SIGHUP (a dropped SSH session) into SystemExit while a cluster runs.

    So that they also stop the engines (their default action would end this process and orphan
    them). Main thread only, and only where nobody else handles the signal.

    Returns
    -------
    dict
        The handlers to put back (:func:`restore_signals`).

    Examples
    --------
    >>> previous = stop_on_signals()
    >>> restore_signals(previous)
    """
    if threading.current_thread() is not threading.main_thread():
        return {}
    previous = {}

    def stop(signum, frame):
        raise SystemExit(128 + signum)

    for number in (signal.SIGTERM, signal.SIGHUP):
        handler = signal.getsignal(number)
        if handler in (signal.SIG_DFL, None):
            signal.signal(number, stop)
            previous[number] = handler
    return previous


def restore_signals(previous: dict):
    """Put back the signal handlers :func:`stop_on_signals` replaced.

    Parameters
    ----------
    previous : dict
        What :func:`stop_on_signals` returned.

    Returns
    -------
    None

    Examples
    --------
    >>> restore_signals(stop_on_signals())
    """
    for number, handler in previous.items():
        signal.signal(number, handler)


def children_of_all() -> dict[int, list[int]]:
    """Parent pid -> child pids, for every process (from /proc).

    Returns
    -------
    dict of int to list of int

    Examples
    --------
    >>> import os
    >>> os.getpid() in children_of_all().get(os.getppid(), [])
    True
    """
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").glob("[0-9]*"):
        with contextlib.suppress(OSError, ValueError, IndexError):
            parent = int(entry.joinpath("stat").read_text().rsplit(")", 1)[1].split()[1])
            children.setdefault(parent, []).append(int(entry.name))
    return children


def descendants_in(children: dict[int, list[int]], roots) -> set[int]:
    """Every descendant of some roots in a parent -> children map.

    Parameters
    ----------
    children : dict of int to list of int
        As :func:`children_of_all` gives.
    roots : iterable of int
        The processes whose descendants are wanted.

    Returns
    -------
    set of int
        The descendants (not the roots).

    Examples
    --------
    >>> sorted(descendants_in({1: [2, 3], 3: [4]}, [1]))
    [2, 3, 4]
    """
    found, stack = set(), list(roots)
    while stack:
        for child in children.get(stack.pop(), []):
            if child not in found:
                found.add(child)
                stack.append(child)
    return found


def marked(mark: str) -> set[int]:
    """The processes whose environment carries ``IRB140_CLUSTER=<mark>``.

    Parameters
    ----------
    mark : str
        The cluster's mark.

    Returns
    -------
    set of int

    Examples
    --------
    >>> marked("no-such-cluster")
    set()
    """
    needle = f"\0{MARK}={mark}\0".encode()
    found = set()
    for entry in Path("/proc").glob("[0-9]*"):
        with contextlib.suppress(OSError, ValueError):
            if needle in b"\0" + entry.joinpath("environ").read_bytes():
                found.add(int(entry.name))
    return found


def cluster_processes(mark: str, tracked: dict[int, int] | None = None) -> dict[int, int]:
    """The processes a cluster launched, pid -> start time.

    Those whose environment carries its mark (controller, engines, their nannies, mpiexec and its
    ranks, which inherit it), their descendants, and the descendants of ``tracked`` processes
    that still run. Only what the cluster itself launched: the owner's other children (a viewer's
    server, a Pool's workers, another cluster) never carry this mark.

    Parameters
    ----------
    mark : str
        The cluster's ``IRB140_CLUSTER`` value.
    tracked : dict of int to int, optional
        Processes started directly (pid -> start time), whose descendants count too.

    Returns
    -------
    dict of int to int

    Examples
    --------
    >>> cluster_processes("no-such-cluster")
    {}
    """
    roots = marked(mark) | {pid for pid, start in (tracked or {}).items() if same_process(pid, start)}
    return identities(roots | descendants_in(children_of_all(), roots))


def descendants(pid: int) -> set[int]:
    """Process ids of every descendant of a process (from /proc; empty where there is none).

    Parameters
    ----------
    pid : int
        The process.

    Returns
    -------
    set of int

    Examples
    --------
    >>> import os, subprocess, sys
    >>> child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(5)"])
    >>> child.pid in descendants(os.getpid())
    True
    >>> child.kill(); _ = child.wait()
    """
    return descendants_in(children_of_all(), [pid])


def reap(processes: dict[int, int], grace: float = 5.0, terminate_first: bool = False):
    """Wait for processes to exit, optionally asking them first (SIGTERM); kill those still there after ``grace`` s.

    An engine's nanny outlives a killed engine for a few seconds. A pid that now names another
    process is left alone.

    Parameters
    ----------
    processes : dict of int to int
        Pid -> start time (:func:`identities`).
    grace : float
        Seconds to wait before SIGKILL.
    terminate_first : bool
        Send SIGTERM first.

    Returns
    -------
    None

    Examples
    --------
    >>> import subprocess, sys
    >>> child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    >>> reap(identities([child.pid]), grace=1.0, terminate_first=True)
    >>> child.wait() != 0
    True
    """
    def alive(pid):
        if not same_process(pid, processes[pid]):
            return False
        with contextlib.suppress(OSError):
            return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
        return False

    if terminate_first:
        for pid in processes:
            if alive(pid):
                with contextlib.suppress(OSError):
                    os.kill(pid, signal.SIGTERM)
    deadline = time.monotonic() + grace
    while any(alive(p) for p in processes) and time.monotonic() < deadline:
        time.sleep(0.1)
    for pid in processes:
        if alive(pid):
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)


__all__ = ["children_of_all", "cluster_processes", "descendants", "descendants_in", "identities", "marked", "reap", "restore_signals", "same_process", "start_time", "start_watchdog", "stop_on_signals", "stop_watchdog", "watchdog", "MARK", "WATCHDOG"]
