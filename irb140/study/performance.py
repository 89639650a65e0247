"""Reading benchmark numbers: growth fits, and when parallel derivation pays (pure functions).

The paper's section IV ranks sequential, MPI and parfor by scalability and claims a 3.7x parfor
speedup without a timing table. These functions turn measured numbers (``irb140.study.bench``) into
the answers: how cost grows with the number of joints, what the cluster's fixed costs are worth
in work, and what more cores could give (an Amdahl bound and a list-scheduling extrapolation of
the measured task times).
"""

from __future__ import annotations

import ast
import heapq
import inspect
import math
import textwrap
from typing import Sequence

import numpy as np


def fit_growth(n: Sequence[float], values: Sequence[float]) -> dict:
    """Least-squares fits of a cost against the number of joints n, in log space.

    Exponential: value = A b^n (a line in log(value) against n); polynomial: value = A n^k (a
    line in log(value) against log n).

    Parameters
    ----------
    n : sequence of float
        The joint counts.
    values : sequence of float
        The costs (s, or operations).

    Returns
    -------
    dict
        Both fits with their rms residual of log10(value), and ``"better"``, the one with the
        smaller residual (None with fewer than three positive points, when a two-parameter fit
        says nothing).

    Examples
    --------
    >>> fit = fit_growth([2, 3, 4, 5], [4, 8, 16, 32])
    >>> fit["better"], round(fit["exponential"]["base"], 6)
    ('exponential', 2.0)
    """
    points = [(float(x), float(y)) for x, y in zip(n, values) if y is not None and y > 0]
    if len(points) < 3:
        return {"points": len(points), "better": None}
    x = np.array([p[0] for p in points])
    log_y = np.log10([p[1] for p in points])
    slope_e, intercept_e = np.polyfit(x, log_y, 1)
    slope_p, intercept_p = np.polyfit(np.log10(x), log_y, 1)
    rms_e = float(np.sqrt(np.mean((intercept_e + slope_e * x - log_y) ** 2)))
    rms_p = float(np.sqrt(np.mean((intercept_p + slope_p * np.log10(x) - log_y) ** 2)))
    return {
        "points": len(points),
        "exponential": {"factor": float(10**intercept_e), "base": float(10**slope_e), "rms_log10": rms_e},
        "polynomial": {"factor": float(10**intercept_p), "power": float(slope_p), "rms_log10": rms_p},
        "better": "exponential" if rms_e < rms_p else "polynomial",
    }


def list_schedule(task_seconds: Sequence[float], engines: int, overhead_s: float = 0.0) -> float:
    """Wall time of independent tasks on ``engines`` engines, largest first to the least-loaded engine.

    This is the longest-processing-time rule, what a load-balanced view (parfor) or a dynamic MPI
    master does with tasks sent largest first.

    Parameters
    ----------
    task_seconds : sequence of float
        The task times (s).
    engines : int
        P.
    overhead_s : float
        Added to each task (its dispatch and transfer) (s).

    Returns
    -------
    float
        The wall time (s).

    Examples
    --------
    >>> list_schedule([3, 2, 2, 1], engines=2)
    4.0
    """
    if engines < 1:
        raise ValueError(f"engines: {engines} must be at least 1")
    loads = [0.0] * engines
    for seconds in sorted(task_seconds, reverse=True):
        least = heapq.heappop(loads)
        heapq.heappush(loads, least + seconds + overhead_s)
    return max(loads)


def amdahl_speedup(serial_s: float, parallel_s: float, engines: int, fixed_s: float = 0.0) -> float:
    """Amdahl's law: (serial + parallel) / (fixed + serial + parallel / engines).

    Parameters
    ----------
    serial_s : float
        The part no engine can share (s).
    parallel_s : float
        The part that splits evenly (s).
    engines : int
        P.
    fixed_s : float
        A cost only the parallel run pays, such as a cluster's start and stop (s).

    Returns
    -------
    float

    Examples
    --------
    >>> amdahl_speedup(serial_s=1.0, parallel_s=9.0, engines=3)
    2.5
    """
    return (serial_s + parallel_s) / (fixed_s + serial_s + parallel_s / engines)


def break_even_work(fixed_s: float, tasks: int, overhead_per_task_s: float, engines: int) -> float:
    """The total work W (seconds, sequential) above which ``engines`` engines beat one process.

    With evenly shared work the parallel wall time is fixed + (W + tasks * overhead) / engines,
    against W in one process; parallel pays when W (1 - 1/engines) > fixed + tasks * overhead /
    engines.

    Parameters
    ----------
    fixed_s : float
        The cluster's start and stop (0 for a cluster already running) (s).
    tasks : int
        How many tasks the work is split into.
    overhead_per_task_s : float
        Dispatch and transfer per task (s).
    engines : int
        P.

    Returns
    -------
    float
        W (s); infinity for one engine.

    Examples
    --------
    >>> break_even_work(fixed_s=10, tasks=100, overhead_per_task_s=0.01, engines=2)
    21.0
    """
    if engines <= 1:
        return math.inf
    return (fixed_s + tasks * overhead_per_task_s / engines) / (1 - 1 / engines)


def extrapolate(task_seconds: Sequence[float], engine_counts: Sequence[int], serial_s: float = 0.0,
                fixed_s: float = 0.0, overhead_per_task_s: float = 0.0) -> list[dict]:
    """Predicted wall time and speedup of a derivation on more engines, from its measured task times.

    wall(P) = fixed + serial + list_schedule(tasks, P, overhead); the speedup is against
    serial + sum(tasks) in one process. Each row also gives Amdahl's bound (the tasks split
    perfectly, the serial and fixed parts not at all) and, as ``critical_path_bound``, the
    largest-task limit (serial + W) / (fixed + serial + t_max), which no number of engines can
    beat. With no fixed or serial part it is the critical-path bound W / t_max of lessons 04 and 08.

    Parameters
    ----------
    task_seconds : sequence of float
        The measured task times (s).
    engine_counts : sequence of int
        The P to predict for.
    serial_s, fixed_s : float
        The serial part and the cluster's fixed cost (s).
    overhead_per_task_s : float
        Dispatch and transfer per task (s).

    Returns
    -------
    list of dict
        One row per engine count: ``engines``, ``wall_s``, ``speedup``, ``amdahl_bound``,
        ``critical_path_bound``.

    Examples
    --------
    >>> row = extrapolate([3, 2, 2, 1], [2])[0]
    >>> row["wall_s"], row["speedup"], round(row["critical_path_bound"], 3)
    (4.0, 2.0, 2.667)
    """
    work = float(sum(task_seconds))
    sequential = serial_s + work
    critical = max(task_seconds)
    rows = []
    for engines in engine_counts:
        wall = fixed_s + serial_s + list_schedule(task_seconds, engines, overhead_per_task_s)
        rows.append({"engines": int(engines), "wall_s": wall, "speedup": sequential / wall,
                     "amdahl_bound": amdahl_speedup(serial_s, work, engines, fixed_s),
                     "critical_path_bound": sequential / (fixed_s + serial_s + critical)})
    return rows


def code_lines(function) -> int:
    """Lines of code of a function: its source without the docstring, comments and blank lines.

    Parameters
    ----------
    function : callable
        A function defined in a source file.

    Returns
    -------
    int

    Examples
    --------
    >>> def double(x):
    ...     '''Twice x.'''
    ...     # a comment
    ...     return 2 * x
    >>> code_lines(double)
    2
    """
    source = textwrap.dedent(inspect.getsource(function))
    node = ast.parse(source).body[0]
    skip = set()
    if node.body and isinstance(node.body[0], ast.Expr) and isinstance(node.body[0].value, ast.Constant) \
            and isinstance(node.body[0].value.value, str):
        skip = set(range(node.body[0].lineno, node.body[0].end_lineno + 1))
    return sum(1 for number, line in enumerate(source.splitlines(), start=1)
               if number not in skip and line.strip() and not line.strip().startswith("#"))


__all__ = ["amdahl_speedup", "break_even_work", "code_lines", "extrapolate", "fit_growth", "list_schedule"]
