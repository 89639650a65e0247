"""Benchmarks, written as JSON to ``results/`` (speed is measured here, never in tests).

``bench_derive`` measures the sequential derivation (Algorithm 1) of both IRB 140 models at each
simplification level, the naive route (raw trees through ``trigsimp`` entry by entry, stopped at a
time budget), and the size of the generated code.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import platform
import time
from pathlib import Path

import sympy as sp

from . import __version__
from .derive import derive, run_task, task_list
from .models import datasheet, paper


def machine() -> dict:
    """What the numbers were measured on."""
    return {"python": platform.python_version(), "machine": platform.machine(),
            "processor": platform.processor() or platform.machine(), "cpus": os.cpu_count(),
            "sympy": sp.__version__, "irb140": __version__}


def _best_of(repeats: int, action):
    times, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = action()
        times.append(time.perf_counter() - start)
    return min(times), result


def _naive_entry(robot, queue):
    """M_11 as the paper's route would get it: the raw tree, then trigsimp."""
    result = run_task(robot, task_list(robot.dof, "entries")[0], "none")
    start = time.perf_counter()
    simplified = sp.trigsimp(result.entries[("M", 0, 0)])
    queue.put((time.perf_counter() - start, int(sp.count_ops(simplified))))


def naive_m11(robot, budget_s: float) -> dict:
    """Time ``trigsimp`` of the raw M_11 tree in a child process, stopped after ``budget_s``."""
    context = multiprocessing.get_context("spawn")
    queue = context.Queue()
    worker = context.Process(target=_naive_entry, args=(robot, queue), daemon=True)
    start = time.perf_counter()
    worker.start()
    worker.join(budget_s)
    if worker.is_alive():
        worker.terminate()
        worker.join()
        return {"finished": False, "budget_s": budget_s,
                "note": f"trigsimp of the raw M_11 tree did not finish within {budget_s:.0f} s"}
    seconds, ops = queue.get(timeout=5)
    return {"finished": True, "seconds": seconds, "ops": ops, "wall_s": time.perf_counter() - start}


def bench_derive(out_dir: str | Path = "results", readable: bool = True, naive_budget_s: float = 60.0,
                 log=print) -> dict:
    """Measure the derivation and write ``bench_derive.json``; returns the report."""
    report = {"machine": machine(), "models": {}, "targets": {
        "canonical_full_model_s": 1.0, "tau_ops_after_cse": 600}}
    for robot in (paper(), datasheet()):
        entry = {}
        seconds, model = _best_of(3, lambda: derive(robot, "canonical", count_ops=False))
        entry["canonical"] = {"seconds": seconds, "terms": model.sizes["terms"]}
        log(f"{robot.name}: canonical {seconds:.3f} s, {model.sizes['terms']} terms")
        seconds, raw = _best_of(1, lambda: derive(robot, "none", count_ops=True))
        entry["none"] = {"seconds": seconds, "tree_ops": raw.sizes["total"]}
        log(f"{robot.name}: none {seconds:.3f} s, tree {raw.sizes['total']} operations")
        numeric = model.numeric()
        entry["generated_ops_after_cse"] = numeric.operation_counts
        log(f"{robot.name}: generated code {numeric.operation_counts} operations after CSE")
        if readable:
            seconds, nice = _best_of(1, lambda: derive(robot, "readable", granularity="entries", count_ops=True))
            entry["readable"] = {"seconds": seconds, "ops": nice.sizes["total"]}
            log(f"{robot.name}: readable {seconds:.1f} s, {nice.sizes['total']} operations")
        if naive_budget_s > 0:
            entry["naive_trigsimp_M11"] = naive_m11(robot, naive_budget_s)
            log(f"{robot.name}: naive M11 {entry['naive_trigsimp_M11']}")
        report["models"][robot.name] = entry
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "bench_derive.json"
    temporary = path.with_suffix(".json.tmp")
    temporary.write_text(json.dumps(report, indent=2))
    temporary.replace(path)
    log(f"wrote {path}")
    return report


__all__ = ["bench_derive", "machine", "naive_m11"]
