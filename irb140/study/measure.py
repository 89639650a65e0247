"""The measurement harness of the benchmarks: what a number was measured on, best-of timing, a
wall-clock budget, and measurements in a child process that a timeout can stop.

Nothing here knows about robots; :mod:`irb140.study.bench` measures with it.
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import os
import platform
import signal
import time
from dataclasses import dataclass, field
from typing import Callable, Iterator

import sympy as sp

from .. import __version__


def machine() -> dict:
    """What the numbers were measured on, stored with every benchmark.

    Returns
    -------
    dict
        ``python``, ``machine``, ``processor``, ``cpus``, ``sympy`` and ``irb140`` versions.

    Examples
    --------
    >>> sorted(machine())
    ['cpus', 'irb140', 'machine', 'processor', 'python', 'sympy']
    """
    return {"python": platform.python_version(), "machine": platform.machine(),
            "processor": platform.processor() or platform.machine(), "cpus": os.cpu_count(),
            "sympy": sp.__version__, "irb140": __version__}


def best_of(repeats: int, action):
    """The shortest of several timings of an action, and its last result.

    Parameters
    ----------
    repeats : int
        How many times to run it.
    action : callable
        Called with no arguments.

    Returns
    -------
    (float, object)
        Seconds, and what the last call returned.

    Examples
    --------
    >>> seconds, value = best_of(3, lambda: sum(range(1000)))
    >>> value, seconds < 1
    (499500, True)
    """
    times, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = action()
        times.append(time.perf_counter() - start)
    return min(times), result


def spin(seconds: float) -> float:
    """Busy work for a given wall time (a synthetic task of known size, run on engines).

    Parameters
    ----------
    seconds : float
        How long to keep a core busy (s).

    Returns
    -------
    float
        ``seconds``.

    Examples
    --------
    >>> spin(0.001)
    0.001
    """
    end = time.perf_counter() + seconds
    count = 0
    while time.perf_counter() < end:
        count += 1
    return seconds



# --- budgets and measurements in a child process --------------------------------------------------

@dataclass
class Budget:
    """Wall-clock seconds allowed for a benchmark run, and a record of what it skipped.

    Parameters
    ----------
    seconds : float
        The whole budget (s).
    started : float
        When the run began (``time.perf_counter``; default now).
    skipped : list
        What was not measured, and why.

    Examples
    --------
    >>> budget = Budget(60.0)
    >>> budget.allows("growth", 10.0), budget.allows("trigsimp", 100.0, log=lambda line: None)
    (True, False)
    >>> budget.skipped[0]["what"]
    'trigsimp'
    """

    seconds: float
    started: float = field(default_factory=time.perf_counter)
    skipped: list = field(default_factory=list)

    def remaining(self) -> float:
        """Seconds left."""
        return self.seconds - (time.perf_counter() - self.started)

    def allows(self, what: str, needs_s: float, log=print) -> bool:
        """True if about ``needs_s`` seconds are left; otherwise records ``what`` as skipped."""
        left = self.remaining()
        if left >= needs_s:
            return True
        self.skip(what, f"needs about {needs_s:.0f} s, {max(left, 0.0):.0f} s of the budget left", log)
        return False

    def skip(self, what: str, reason: str, log=print) -> None:
        """Record that ``what`` did not run, and why."""
        self.skipped.append({"what": what, "reason": reason})
        log(f"skipped {what}: {reason}")



def _memory_kib(field_name: str) -> int:
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith(field_name + ":"):
                return int(line.split()[1])
    raise OSError(f"no {field_name} in /proc/self/status")



def _die_with_parent() -> None:
    """Ask Linux to kill this process when its parent dies (so a killed benchmark leaves nothing)."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG



def _child(measure: Callable[..., Iterator[dict]], args: tuple, connection) -> None:
    """Run in a forked child: send each dict ``measure`` yields, with the peak memory so far."""
    _die_with_parent()
    try:
        with open("/proc/self/clear_refs", "w") as clear:  # restart the peak (VmHWM) at this point
            clear.write("5")
        baseline = _memory_kib("VmRSS")
    except OSError:
        baseline = None
    try:
        for part in measure(*args):
            if baseline is not None:
                part = dict(part, peak_memory_mb=(_memory_kib("VmHWM") - baseline) / 1024)
            connection.send(("part", part))
        connection.send(("done", None))
    except Exception as error:  # reported to the parent, which records it
        connection.send(("error", f"{type(error).__name__}: {error}"))
    finally:
        connection.close()



def measured(measure: Callable[..., Iterator[dict]], args: tuple, timeout_s: float) -> dict:
    """Run a generator of measurements in a forked child process, stopped after ``timeout_s``.

    The child runs alone (its own memory, no state left behind) and sends each dict it yields as
    it goes, so a measurement cut short keeps what it had (say, the derivation time but not the
    operation count).

    Parameters
    ----------
    measure : callable
        A generator function yielding dicts.
    args : tuple
        Its arguments.
    timeout_s : float
        The most it may take (s).

    Returns
    -------
    dict
        The parts merged, with ``finished`` (every part arrived), ``peak_memory_mb`` (resident
        memory above the child's start) and, when stopped, ``timed_out_after_s``.

    Examples
    --------
    >>> def count(x):
    ...     yield {"x": x}
    >>> result = measured(count, (1,), timeout_s=10)
    >>> result["x"], result["finished"]
    (1, True)
    """
    context = multiprocessing.get_context("fork")
    receiver, sender = context.Pipe(duplex=False)
    child = context.Process(target=_child, args=(measure, args, sender), daemon=True)
    deadline = time.perf_counter() + timeout_s
    child.start()
    sender.close()
    result: dict = {"finished": False}
    try:
        while True:
            left = deadline - time.perf_counter()
            if left <= 0 or not receiver.poll(left):
                result["timed_out_after_s"] = timeout_s
                break
            try:
                kind, payload = receiver.recv()
            except EOFError:
                result["error"] = f"the measuring process ended unexpectedly (exit code {child.exitcode})"
                break
            if kind == "part":
                result.update(payload)
            elif kind == "error":
                result["error"] = payload
                break
            else:
                result["finished"] = True
                break
    finally:
        if child.is_alive():
            child.terminate()
        child.join(5)
        if child.is_alive():
            child.kill()
            child.join()
        receiver.close()
    return result



__all__ = ["Budget", "best_of", "machine", "measured", "spin"]
