"""Benchmarks, written as JSON to ``results/`` (speed is measured here, never in tests).

``bench_derive`` measures the sequential derivation (Algorithm 1) of both IRB 140 models at each
simplification level, the naive route (raw trees through ``trigsimp`` entry by entry, stopped at a
time budget), and the size of the generated code.
"""

from __future__ import annotations

import multiprocessing
import os
import platform
import time
from pathlib import Path

import sympy as sp

from . import __version__
from .derive import assemble, derive, run_sequential, run_task, task_list
from .files import write_json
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
    path = Path(out_dir) / "bench_derive.json"
    write_json(path, report)
    log(f"wrote {path}")
    return report


def bench_parallel(out_dir: str | Path = "results", simplify: str = "readable", engine_counts=(1, 2),
                   robot=None, log=print) -> dict:
    """Sequential against parfor and MPI, per engine count and task granularity.

    Writes ``bench_parallel.json`` and ``bench_parallel.png``: wall time without and with the
    cluster's start and stop, speedup and efficiency (against the sequential run of the same
    tasks, cluster start excluded; also against the faster of the two sequential runs), and the
    critical path (largest task) with the bound it sets on any speedup.
    """
    from . import parallel

    robot = robot or datasheet()
    report = {"machine": machine(), "robot": robot.name, "simplify": simplify, "targets": {
        "parfor_2_engines_speedup": 1.8, "mpi_2_workers_speedup": 1.7}, "sequential": {}, "runs": []}
    for granularity in ("entries", "columns"):
        start = time.perf_counter()
        results = run_sequential(robot, task_list(robot.dof, granularity), simplify)
        assemble(robot, results, simplify, "sequential")
        seconds = time.perf_counter() - start
        task_seconds = sorted((r.seconds for r in results), reverse=True)
        report["sequential"][granularity] = {
            "seconds": seconds, "tasks": len(results), "work_s": sum(task_seconds),
            "critical_path_s": task_seconds[0], "largest_tasks_s": task_seconds[:5],
            "bound_on_speedup": sum(task_seconds) / task_seconds[0]}
        log(f"sequential, {granularity}: {seconds:.1f} s over {len(results)} tasks, "
            f"largest {task_seconds[0]:.1f} s")
    best_sequential = min(entry["seconds"] for entry in report["sequential"].values())
    plans = [("parfor", n, "entries", None) for n in engine_counts] + [("parfor", max(engine_counts), "columns", None)]
    plans += [("mpi", n, "entries", "dynamic") for n in engine_counts]
    plans += [("mpi", max(engine_counts), "entries", "paper"), ("mpi", max(engine_counts), "columns", "paper")]
    for method, engines, granularity, schedule in plans:
        stack = parallel.local_cluster(engines) if method == "parfor" else parallel.mpi_cluster(engines)
        started = time.perf_counter()
        client = stack.__enter__()
        start_s = time.perf_counter() - started
        try:
            computing = time.perf_counter()
            derive(robot, simplify, granularity=granularity, method=method, view=client,
                   schedule=schedule or "paper", count_ops=False, progress=False)
            wall = time.perf_counter() - computing
        finally:
            stopping = time.perf_counter()
            stack.__exit__(None, None, None)
            stop_s = time.perf_counter() - stopping
        sequential = report["sequential"][granularity]
        baseline = sequential["seconds"]  # the same tasks, run one after the other
        run = {"method": method, "engines": engines, "granularity": granularity, "schedule": schedule,
               "wall_s": wall, "cluster_start_s": start_s, "cluster_stop_s": stop_s,
               "wall_with_cluster_s": wall + start_s + stop_s, "speedup": baseline / wall,
               "efficiency": baseline / wall / engines,
               "speedup_with_cluster": baseline / (wall + start_s + stop_s),
               "speedup_vs_best_sequential": best_sequential / wall,
               "ideal_bound_s": max(sequential["work_s"] / engines, sequential["critical_path_s"])}
        report["runs"].append(run)
        log(f"{method} x{engines} ({granularity}{', ' + schedule if schedule else ''}): {wall:.1f} s, "
            f"speedup {run['speedup']:.2f}, with cluster start/stop {run['speedup_with_cluster']:.2f}")
    out = Path(out_dir)
    write_json(out / "bench_parallel.json", report)
    plot_parallel(report, out / "bench_parallel.png")
    log(f"wrote {out / 'bench_parallel.json'} and {out / 'bench_parallel.png'}")
    return report


def plot_parallel(report: dict, path: Path | None = None):
    """Speedup against engines for each method, with the ideal line and the critical-path bound."""
    import matplotlib
    if path is not None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    runs = [r for r in report["runs"] if r["granularity"] == "entries" and r["schedule"] in (None, "dynamic")]
    counts = sorted({r["engines"] for r in runs})
    for method, marker in (("parfor", "o"), ("mpi", "s")):
        mine = sorted((r["engines"], r["speedup"]) for r in runs if r["method"] == method)
        if mine:
            ax.plot(*zip(*mine), marker=marker, label=f"{method}, load-balanced entries")
    paper_rows = [r for r in report["runs"] if r["schedule"] == "paper" or r["granularity"] == "columns"]
    for r in paper_rows:
        ax.plot(r["engines"], r["speedup"], "x", ms=9,
                label=f"{r['method']}, {r['granularity']}{' (paper J_p)' if r['schedule'] == 'paper' else ''}")
    ax.plot(counts, counts, "k--", lw=1, label="ideal (speedup = engines)")
    bound = report["sequential"]["entries"]["bound_on_speedup"]  # entries: the finest split
    ax.axhline(bound, color="grey", lw=1, ls=":", label=f"critical-path bound ({bound:.1f}x)")
    ax.set_xlabel("engines (MPI: worker ranks)")
    ax.set_ylabel("speedup over sequential (cluster start excluded)")
    ax.set_title(f"Parallel derivation, {report['simplify']} level, {report['robot']}")
    ax.set_ylim(0, max(max(counts) + 0.5, 2.5))
    ax.legend(fontsize=7)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig


def bench_numeric(out_dir: str | Path = "results", samples: int = 1_000_000, log=print) -> dict:
    """Samples per second of tau along a batch, per backend, beside a Python loop over the numeric
    RNEA; and the latency of one call. Writes ``bench_numeric.json``."""
    import timeit

    import numpy as np

    from .cache import load_or_derive
    from .rnea import rnea

    robot = datasheet()
    model = load_or_derive(robot)
    rng = np.random.default_rng(0)
    q, qd, qdd = rng.uniform(-np.pi, np.pi, size=(3, 6, samples))
    report = {"machine": machine(), "robot": robot.name, "samples": samples, "backends": {},
              "targets": {"numpy_samples_per_s": 5e5, "c_samples_per_s": 1e7, "c_single_call_us": 10,
                          "agreement_relative": 1e-12}}
    reference = None
    for backend in ("numpy", "c"):
        numeric = model.numeric(backend=backend)
        numeric.tau(q[:, :10], qd[:, :10], qdd[:, :10])  # warm up (and build, for C)
        seconds, tau = _best_of(3, lambda: numeric.tau(q, qd, qdd))
        single = [q[:, 0].copy(), qd[:, 0].copy(), qdd[:, 0].copy()]
        latency = min(timeit.repeat(lambda: numeric.tau(*single), number=2000, repeat=5)) / 2000
        entry = {"backend_in_use": numeric.backend, "batch_seconds": seconds, "samples_per_s": samples / seconds,
                 "single_call_us": latency * 1e6}
        if reference is None:
            reference = tau
        else:
            entry["max_relative_difference_to_numpy"] = float(np.max(np.abs(tau - reference)) / np.max(np.abs(reference)))
        report["backends"][backend] = entry
        log(f"{backend}: {samples / seconds / 1e6:.2f} M samples/s, one call {latency * 1e6:.1f} us")
    loop = 2000
    seconds, _ = _best_of(2, lambda: [rnea(robot, q[:, k], qd[:, k], qdd[:, k]) for k in range(loop)])
    report["python_loop_rnea"] = {"samples": loop, "samples_per_s": loop / seconds}
    log(f"Python loop over the numeric RNEA: {loop / seconds:,.0f} samples/s")
    write_json(Path(out_dir) / "bench_numeric.json", report)
    log(f"wrote {Path(out_dir) / 'bench_numeric.json'}")
    return report


__all__ = ["bench_derive", "bench_numeric", "bench_parallel", "machine", "naive_m11", "plot_parallel"]
