"""Reading benchmark numbers: growth fits, and when parallel derivation pays (pure functions).

The paper's section IV ranks sequential, MPI and parfor by scalability and claims a 3.7x parfor
speedup without a timing table. These functions turn measured numbers (``irb140.study.bench``) into
the answers: how cost grows with the number of joints, what the cluster's fixed costs are worth
in work, and what more cores could give (an Amdahl bound and a list-scheduling extrapolation of
the measured task times).
"""

from __future__ import annotations

import heapq
import math
from typing import Sequence

import numpy as np


def fit_growth(n: Sequence[float], values: Sequence[float]) -> dict:
    """Least-squares fits of a cost against the number of joints n, in log space.

    Exponential: value = A b^n (a line in log(value) against n); polynomial: value = A n^k (a
    line in log(value) against log n). Returns both fits with their rms residual of
    log10(value) and ``"better"``, the one with the smaller residual (None with fewer than three
    positive points, when a two-parameter fit says nothing).

    Example:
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
    master does with tasks sent largest first; ``overhead_s`` is added to each task (its
    dispatch and transfer).

    Example:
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

    ``fixed_s`` is a cost only the parallel run pays (a cluster's start and stop).
    """
    return (serial_s + parallel_s) / (fixed_s + serial_s + parallel_s / engines)


def break_even_work(fixed_s: float, tasks: int, overhead_per_task_s: float, engines: int) -> float:
    """The total work W (seconds, sequential) above which ``engines`` engines beat one process.

    With evenly shared work the parallel wall time is fixed + (W + tasks * overhead) / engines,
    against W in one process; parallel pays when W (1 - 1/engines) > fixed + tasks * overhead /
    engines. ``fixed_s`` is the cluster's start and stop (0 for a cluster already running).
    Returns infinity for one engine.

    Example:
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
    largest-task limit (serial + W) / (fixed + serial + t_max): the largest task alone after the
    serial and fixed parts, which no number of engines can beat. With no fixed or serial part it is
    the critical-path bound W / t_max of lessons 04 and 08.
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


__all__ = ["amdahl_speedup", "break_even_work", "extrapolate", "fit_growth", "list_schedule"]
