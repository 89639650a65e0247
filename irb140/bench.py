"""Benchmarks, written as JSON to ``results/`` (speed is measured here, never in tests).

``bench_derive`` measures the sequential derivation (Algorithm 1) of both IRB 140 models at each
simplification level, the naive route (raw trees through ``trigsimp`` entry by entry, stopped at a
time budget), and the size of the generated code. ``bench_parallel`` and ``bench_numeric`` measure
the parallel derivation and the numeric backends. ``bench_all`` runs the performance study of
lesson 08 within a time budget: growth with the number of joints, symbolic parameters, when
parallel pays (``bench_crossover``), and writes ``bench.json`` and its plots.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import platform
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable, Iterator

import sympy as sp

from . import __version__, parallel
from .cache import load_or_derive
from .codegen import expression_program, rnea_program
from .derive import assemble, derive, operation_counts, run_sequential, run_task, task_list
from .files import write_json
from .models import Robot, datasheet, panda, paper, parameter_values, random_chain, symbolic_robot
from .performance import break_even_work, extrapolate, fit_growth, list_schedule
from .regressor import base_parameter_count, regressor
from .rnea import rnea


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


def bench_derive(out_dir: str | Path | None = "results", trigsimp: bool = True, naive_budget_s: float = 60.0,
                 log=print) -> dict:
    """Measure the derivation and write ``bench_derive.json`` (unless ``out_dir`` is None); returns the report.

    Per IRB 140 model: canonical (best of 3, no cache: the RNEA in the ring and the SymPy
    matrices), raw trees, readable (sum-of-angles, best of 3), the generated code's size, and with
    ``trigsimp`` the paper's slow route (minutes)."""
    report = {"machine": machine(), "models": {}, "targets": {
        "canonical_full_model_s": 0.2, "readable_full_model_s": 5.0, "tau_ops_after_cse": 600}}
    for robot in (paper(), datasheet()):
        entry = {}
        seconds, model = _best_of(3, lambda: derive(robot, "canonical", count_ops=False))
        with_matrices, _ = _best_of(3, lambda: (lambda m: (m.M, m.Cqd, m.G))(derive(robot, "canonical", count_ops=False)))
        entry["canonical"] = {"seconds": seconds, "with_sympy_matrices_s": with_matrices, "terms": model.sizes["terms"]}
        log(f"{robot.name}: canonical {seconds:.3f} s ({with_matrices:.3f} s with the SymPy matrices), "
            f"{model.sizes['terms']} terms")
        seconds, raw = _best_of(1, lambda: derive(robot, "none", count_ops=True))
        entry["none"] = {"seconds": seconds, "tree_ops": raw.sizes["total"]}
        log(f"{robot.name}: none {seconds:.3f} s, tree {raw.sizes['total']} operations")
        numeric = model.numeric()
        entry["generated_ops_after_cse"] = numeric.operation_counts
        log(f"{robot.name}: generated code {numeric.operation_counts} operations after CSE")
        seconds, nice = _best_of(3, lambda: derive(robot, "readable", count_ops=False))
        entry["readable"] = {"seconds": seconds, "ops": operation_counts(nice)["total"]}
        log(f"{robot.name}: readable (sum of angles) {seconds:.2f} s, {entry['readable']['ops']} operations")
        if trigsimp:  # entry by entry, keeping each task's time for the parallel analysis
            start = time.perf_counter()
            results = run_sequential(robot, task_list(robot.dof, "entries"), "trigsimp")
            work = time.perf_counter() - start
            slow = assemble(robot, results, "trigsimp", "sequential")
            seconds = time.perf_counter() - start
            entry["trigsimp"] = {"seconds": seconds, "ops": operation_counts(slow)["total"], "work_s": work,
                                 "serial_s": seconds - work,
                                 "task_seconds": sorted((r.seconds for r in results), reverse=True)}
            log(f"{robot.name}: trigsimp {seconds:.1f} s, {entry['trigsimp']['ops']} operations")
        if naive_budget_s > 0:
            entry["naive_trigsimp_M11"] = naive_m11(robot, naive_budget_s)
            log(f"{robot.name}: naive M11 {entry['naive_trigsimp_M11']}")
        report["models"][robot.name] = entry
    robot = panda()  # a 7-axis arm in modified DH (Robotics Toolbox's parameters)
    seconds, model = _best_of(3, lambda: derive(robot, "canonical", count_ops=False))
    with_matrices, _ = _best_of(1, lambda: (lambda m: (m.M, m.Cqd, m.G))(derive(robot, "canonical", count_ops=False)))
    report["panda"] = {"robot": robot.name, "canonical_s": seconds, "with_sympy_matrices_s": with_matrices,
                       "terms": model.sizes["terms"], "target_s": 2.0}
    log(f"{robot.name}: canonical {seconds:.3f} s ({with_matrices:.2f} s with the SymPy matrices), "
        f"{model.sizes['terms']} terms")
    if out_dir is not None:
        path = Path(out_dir) / "bench_derive.json"
        write_json(path, report)
        log(f"wrote {path}")
    return report


def bench_parallel(out_dir: str | Path = "results", simplify: str = "trigsimp", engine_counts=(1, 2),
                   robot=None, log=print) -> dict:
    """Sequential against parfor and MPI, per engine count and task granularity.

    Writes ``bench_parallel.json`` and ``bench_parallel.png``: wall time without and with the
    cluster's start and stop, speedup and efficiency (against the sequential run of the same
    tasks, cluster start excluded; also against the faster of the two sequential runs), and the
    critical path (largest task) with the bound it sets on any speedup.
    """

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
            "critical_path_s": task_seconds[0], "largest_tasks_s": task_seconds[:5], "task_seconds": task_seconds,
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


def bench_numeric(out_dir: str | Path | None = "results", samples: int = 1_000_000, log=print) -> dict:
    """Samples per second of tau along a batch, per backend, beside a Python loop over the numeric
    RNEA; and the latency of one call. Writes ``bench_numeric.json`` (unless ``out_dir`` is None)."""
    import timeit

    import numpy as np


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
            difference = np.max(np.abs(tau - reference)) / np.max(np.abs(reference))
            entry["max_relative_difference_to_numpy"] = float(difference)
        report["backends"][backend] = entry
        log(f"{backend}: {samples / seconds / 1e6:.2f} M samples/s, one call {latency * 1e6:.1f} us")
    loop = 2000
    seconds, _ = _best_of(2, lambda: [rnea(robot, q[:, k], qd[:, k], qdd[:, k]) for k in range(loop)])
    report["python_loop_rnea"] = {"samples": loop, "samples_per_s": loop / seconds}
    log(f"Python loop over the numeric RNEA: {loop / seconds:,.0f} samples/s")
    if out_dir is not None:
        write_json(Path(out_dir) / "bench_numeric.json", report)
        log(f"wrote {Path(out_dir) / 'bench_numeric.json'}")
    return report


# --- budgets and measurements in a child process --------------------------------------------------

@dataclass
class Budget:
    """Wall-clock seconds allowed for a benchmark run, and a record of what it skipped."""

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
    import ctypes
    import signal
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
    """Run the generator ``measure(*args)`` in a forked child process, stopped after ``timeout_s``.

    The child runs alone (its own memory, no state left behind) and sends each dict it yields as
    it goes, so a measurement cut short keeps what it had (say, the derivation time but not the
    operation count). The result merges the parts and adds ``finished`` (every part arrived),
    ``peak_memory_mb`` (resident memory above the child's start) and, when stopped,
    ``timed_out_after_s``.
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


# --- growth with the number of joints -------------------------------------------------------------

GROWTH_LEVELS = ("canonical", "none", "readable", "trigsimp", "naive")


def growth_chain(n: int, seed: int = 2026) -> Robot:
    """The first n links of one random 10-link chain (so that each n adds a link to the last)."""
    chain = random_chain(max(n, 10), seed=seed)
    return replace(chain, name=f"random chain, first {n} links (seed {seed})", links=chain.links[:n])


def _expression_ops_after_cse(model) -> int:
    """Operations of M (lower triangle), C qd and G after CSE: the expressions route to code."""
    n = model.dof
    entries = [model.M[i, j] for j in range(n) for i in range(j, n)] + list(model.Cqd) + list(model.G)
    return expression_program(entries, model.q, inputs=("q", "qd")).operation_count


def _measure_level(robot, level: str) -> Iterator[dict]:
    """One growth measurement: derivation time first, then sizes (each sent as soon as known)."""
    start = time.perf_counter()
    if level == "naive":  # the paper's route: raw trees, then trigsimp entry by entry
        raw = derive(robot, "none", count_ops=False, allow_long=True)  # the harness has its own timeout
        n = raw.dof
        simplified = [sp.trigsimp(e) for e in [raw.M[i, j] for j in range(n) for i in range(j, n)]
                      + list(raw.Cqd) + list(raw.G)]
        yield {"seconds": time.perf_counter() - start}
        yield {"ops": sum(int(sp.count_ops(e)) for e in simplified)}
        return
    model = derive(robot, level, granularity="entries" if level == "trigsimp" else "columns", count_ops=False,
                   allow_long=True)
    first = {"seconds": time.perf_counter() - start}
    if "terms" in model.sizes:
        first["terms"] = model.sizes["terms"]
    yield first
    yield {"ops": operation_counts(model)["total"]}
    if level == "canonical":
        yield {"generated_ops_expressions_cse": _expression_ops_after_cse(model)}


def bench_growth(budget: Budget, max_n: int = 10, levels=GROWTH_LEVELS, cap_s: float = 90.0,
                 log=print) -> dict:
    """Cost of the derivation against the number of joints n = 2..max_n, per simplification level.

    Chains are :func:`growth_chain` (dense: every length non-zero, full inertias) and the two
    IRB 140 models (n = 6; canonical and none only, their slow levels are in ``bench_derive``).
    Each measurement runs in a child process (:func:`measured`) for at most ``cap_s`` seconds and
    at most its share of what is left of ``budget`` (split evenly among the levels still running);
    a level that did not finish at some n, or whose last growth factor predicts more than 1.5 times
    the time it could have, is not tried for larger n (recorded in the budget's ``skipped``).
    Also records the operation count of the generated tau program (the straight-line RNEA after
    CSE) for every n, and fits of the growth (:func:`irb140.performance.fit_growth`).
    """

    report = {"chains": "growth_chain(n): first n links of random_chain(10, seed=2026)", "cap_s": cap_s,
              "levels": {level: [] for level in levels}, "irb140": {}, "rnea_program_ops": [], "fits": {}}
    chains = Budget(budget.remaining() - (12.0 if budget.remaining() > 40.0 else 0.0))  # the rest: IRB 140
    stopped: dict[str, str] = {}
    for n in range(2, max_n + 1):
        if chains.remaining() < 1.0:
            chains.skip(f"growth n>={n}", "the budget ran out", log)
            break
        robot = growth_chain(n)
        report["rnea_program_ops"].append({"n": n, "ops": rnea_program(robot).operation_count})
        for level in levels:
            if level in stopped:
                continue
            # a fair share of what is left, so that a slow level cannot starve the others
            alive = sum(1 for other in levels if other not in stopped)
            timeout = min(cap_s, chains.remaining() / alive)
            predicted = _next_time(report["levels"][level])
            if predicted is not None and predicted > 1.5 * timeout:
                stopped[level] = (f"n = {n} would take about {predicted:.0f} s (the growth from n = {n - 2} to "
                                  f"{n - 1} continued), more than the {timeout:.0f} s it could have")
                chains.skip(f"growth {level} n={n}..{max_n}" if n < max_n else f"growth {level} n={n}",
                            stopped[level], log)
                continue
            if timeout < 1.0:
                stopped[level] = f"the budget ran out before n = {n}"
                continue
            entry = {"n": n, **measured(_measure_level, (robot, level), timeout)}
            report["levels"][level].append(entry)
            log(f"growth n={n} {level}: " + (f"{entry['seconds']:.2f} s" if "seconds" in entry else
                                              f"did not finish within {timeout:.0f} s"))
            if "seconds" not in entry:
                stopped[level] = f"n = {n} did not finish within {timeout:.0f} s"
                if n < max_n:
                    larger = f"n={n + 1}" if n + 1 == max_n else f"n={n + 1}..{max_n}"
                    chains.skip(f"growth {level} {larger}", stopped[level], log)
    budget.skipped += chains.skipped
    for name, make in (("paper", paper), ("datasheet", datasheet)):
        for level in ("canonical", "none"):
            if budget.allows(f"growth {name} {level}", 2.5, log):
                report["irb140"].setdefault(name, {})[level] = measured(
                    _measure_level, (make(), level), min(cap_s, budget.remaining()))
    for level, entries in report["levels"].items():
        done = [e for e in entries if "seconds" in e]
        report["fits"][level] = {"seconds": fit_growth([e["n"] for e in done], [e["seconds"] for e in done]),
                                 "ops": fit_growth([e["n"] for e in done if "ops" in e],
                                                   [e["ops"] for e in done if "ops" in e])}
    canonical = [e for e in report["levels"].get("canonical", []) if "terms" in e]
    report["fits"]["canonical_terms"] = fit_growth([e["n"] for e in canonical], [e["terms"] for e in canonical])
    programs = report["rnea_program_ops"]
    report["fits"]["rnea_program_ops"] = fit_growth([e["n"] for e in programs], [e["ops"] for e in programs])
    return report


def _next_time(entries: list[dict]) -> float | None:
    """The next n's time if the last step's growth factor holds (None before two finished points)."""
    times = [e["seconds"] for e in entries if "seconds" in e]
    if len(times) < 2 or times[-2] <= 0.05:  # tiny times are noise, not growth
        return None
    return times[-1] * times[-1] / times[-2]


def plot_growth(growth: dict, path: Path | None = None):
    """Derivation time and expression size against n on log axes, with the better growth fit drawn."""
    import matplotlib
    if path is not None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, (ax_time, ax_size) = plt.subplots(1, 2, figsize=(11, 4.2))
    markers = {"canonical": "o", "none": "s", "readable": "D", "trigsimp": "^", "naive": "v"}
    for level, entries in growth["levels"].items():
        done = [e for e in entries if "seconds" in e]
        if not done:
            continue
        line, = ax_time.semilogy([e["n"] for e in done], [e["seconds"] for e in done], markers[level],
                                 label=f"{level}")
        _draw_fit(ax_time, growth["fits"][level]["seconds"], [e["n"] for e in done], line.get_color())
        sized = [e for e in done if "ops" in e]
        if sized:
            ax_size.semilogy([e["n"] for e in sized], [e["ops"] for e in sized], markers[level],
                             color=line.get_color(), label=f"{level}: count_ops")
    canonical = [e for e in growth["levels"].get("canonical", []) if "terms" in e]
    if canonical:
        ax_size.semilogy([e["n"] for e in canonical], [e["terms"] for e in canonical], "o", mfc="none",
                         color="k", label="canonical: terms")
    programs = growth["rnea_program_ops"]
    ax_size.semilogy([e["n"] for e in programs], [e["ops"] for e in programs], "D-", color="tab:purple",
                     label="generated tau program (after CSE)")
    for name, levels in growth["irb140"].items():
        for level, entry in levels.items():
            if "seconds" in entry:
                ax_time.semilogy(6, entry["seconds"], "*" if level == "canonical" else "X", ms=11,
                                 color="k" if name == "paper" else "grey", label=f"IRB 140 {name}, {level}")
    for ax in (ax_time, ax_size):
        ax.set_xlabel("number of joints n")
        ax.set_xticks(np.arange(2, max(e["n"] for e in programs) + 1))
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    ax_time.set_ylabel("derivation time (s)")
    ax_time.set_title("Derivation time against n (dashed: the better fit)")
    ax_size.set_ylabel("size (operations or terms)")
    ax_size.set_title("Expression size against n")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig


def _draw_fit(ax, fit: dict, n_values, color) -> None:
    import numpy as np
    if not fit.get("better"):
        return
    x = np.linspace(min(n_values), max(n_values), 50)
    if fit["better"] == "exponential":
        y = fit["exponential"]["factor"] * fit["exponential"]["base"] ** x
        label = f"~ {fit['exponential']['base']:.2f}^n"
    else:
        y = fit["polynomial"]["factor"] * x ** fit["polynomial"]["power"]
        label = f"~ n^{fit['polynomial']['power']:.1f}"
    ax.semilogy(x, y, "--", color=color, lw=1, label=label)


# --- symbolic parameters --------------------------------------------------------------------------

def _measure_symbolic(robot, lengths: bool) -> Iterator[dict]:

    symbolic = symbolic_robot(robot, lengths=lengths)
    start = time.perf_counter()
    model = derive(symbolic, count_ops=False)
    yield {"parameters": len(symbolic.parameter_symbols()), "seconds": time.perf_counter() - start,
           "terms": model.sizes["terms"]}
    start = time.perf_counter()
    numeric = model.subs(parameter_values(robot, lengths=lengths))
    expected = derive(robot, count_ops=False)
    yield {"substitution_s": time.perf_counter() - start,
           "equals_numeric_model": bool(numeric.M == expected.M and numeric.Cqd == expected.Cqd
                                        and numeric.G == expected.G)}
    if lengths:
        return
    start = time.perf_counter()
    Y = regressor(robot)
    yield {"regressor_s": time.perf_counter() - start, "regressor_shape": list(Y.Y.shape)}
    yield {"base_parameters": base_parameter_count(robot)}


def bench_symbolic(budget: Budget, cap_s: float = 90.0, log=print) -> dict:
    """The canonical model of the IRB 140 with symbolic inertial parameters (and lengths), its
    check against the numeric model, and the regressor (target: under 10 s for the model)."""
    report = {"targets": {"symbolic_irb140_canonical_s": 10.0}, "models": {}}
    for name, make, lengths in (("paper", paper, False), ("datasheet", datasheet, False),
                                ("datasheet", datasheet, True)):
        label = f"{name}{'+lengths' if lengths else ''}"
        if not budget.allows(f"symbolic {label}", 15.0, log):
            continue
        entry = measured(_measure_symbolic, (make(), lengths), min(cap_s, budget.remaining()))
        report["models"][label] = entry
        log(f"symbolic {label}: " + (f"{entry['parameters']} parameters, {entry['seconds']:.1f} s, "
                                     f"{entry['terms']} terms" if "seconds" in entry else "did not finish"))
    return report


# --- when parallel pays ---------------------------------------------------------------------------

def spin(seconds: float) -> float:
    """Busy work for ``seconds`` of wall time (a synthetic task of known size, run on engines)."""
    end = time.perf_counter() + seconds
    count = 0
    while time.perf_counter() < end:
        count += 1
    return seconds


SPIN_SECONDS = (0.001, 0.01, 0.1)
SPIN_TASKS = 24


def bench_crossover(budget: Budget, engines: int = 2, log=print) -> dict:
    """What a parallel derivation costs beyond its work, per method, measured on this machine.

    For parfor (Algorithm 3) and MPI (Algorithm 2, dynamic schedule) on ``engines`` engines:
    the cluster's start and stop, the canonical IRB 140 derivation (153 tiny "entries" tasks and
    8 "columns" tasks) against the same tasks run sequentially, and, for parfor, synthetic tasks
    of 1, 10 and 100 ms (:func:`spin`). From these: the overhead per task of real derivation tasks
    (``overhead_per_task_s``, used by the analysis) and, for parfor, of bare messages
    (``dispatch_overhead_per_task_s``, the median over the synthetic runs). The analysis
    (break-even work, extrapolation) is :func:`crossover_analysis`.
    """

    robot = datasheet()
    report = {"engines": engines, "robot": robot.name, "sequential": {}, "methods": {}}
    for granularity in ("entries", "columns"):
        # best of two: the first run also fills SymPy's caches, which would inflate the baseline
        results = min((run_sequential(robot, task_list(robot.dof, granularity), "canonical") for _ in range(2)),
                      key=lambda run: sum(r.seconds for r in run))
        report["sequential"][granularity] = {"work_s": sum(r.seconds for r in results), "tasks": len(results),
                                             "task_seconds": sorted((r.seconds for r in results), reverse=True)}
    for method in ("parfor", "mpi"):
        if not budget.allows(f"crossover {method}", 45.0, log):
            continue
        stack = parallel.local_cluster(engines) if method == "parfor" else parallel.mpi_cluster(engines)
        started = time.perf_counter()
        client = stack.__enter__()
        entry = {"cluster_start_s": time.perf_counter() - started, "runs": []}
        try:
            for granularity in ("entries", "columns"):
                computing = time.perf_counter()
                derive(robot, "canonical", granularity=granularity, method=method, view=client, schedule="dynamic",
                       count_ops=False, progress=False)
                wall = time.perf_counter() - computing
                sequential = report["sequential"][granularity]
                entry["runs"].append({"work": "canonical IRB 140", "granularity": granularity,
                                      "tasks": sequential["tasks"], "work_s": sequential["work_s"], "wall_s": wall,
                                      "overhead_per_task_s": _overhead_per_task(wall, sequential["work_s"],
                                                                                 sequential["tasks"], engines)})
            if method == "parfor":
                view = client.load_balanced_view()
                for seconds in SPIN_SECONDS:
                    computing = time.perf_counter()
                    view.map_sync(spin, [seconds] * SPIN_TASKS)
                    wall = time.perf_counter() - computing
                    work = seconds * SPIN_TASKS
                    entry["runs"].append({"work": f"spin {seconds * 1000:g} ms", "granularity": "synthetic",
                                          "tasks": SPIN_TASKS, "work_s": work, "wall_s": wall,
                                          "overhead_per_task_s": _overhead_per_task(wall, work, SPIN_TASKS, engines)})
        finally:
            stopping = time.perf_counter()
            stack.__exit__(None, None, None)
            entry["cluster_stop_s"] = time.perf_counter() - stopping
        # what each real derivation task cost beyond its work (messages, scheduling, cold engine caches)
        entry["overhead_per_task_s"] = next(r["overhead_per_task_s"] for r in entry["runs"]
                                            if r["granularity"] == "entries")
        synthetic = sorted(r["overhead_per_task_s"] for r in entry["runs"] if r["granularity"] == "synthetic")
        if synthetic:  # messages and scheduling alone
            entry["dispatch_overhead_per_task_s"] = synthetic[len(synthetic) // 2]
        report["methods"][method] = entry
        log(f"crossover {method}: start {entry['cluster_start_s']:.1f} s, stop {entry['cluster_stop_s']:.1f} s, "
            f"{entry['overhead_per_task_s'] * 1000:.1f} ms per task")
    return report


def _overhead_per_task(wall_s: float, work_s: float, tasks: int, engines: int) -> float:
    """What each task cost beyond its work, when the work is shared evenly: (wall - W/P) P / N."""
    return max(0.0, (wall_s - work_s / engines) * engines / tasks)


def crossover_analysis(crossover: dict, works: dict, task_seconds: list | None, serial_s: float = 0.0,
                       engine_counts=(1, 2, 4, 8, 16, 32, 64)) -> dict:
    """Break-even work per method and engine count, verdicts for real derivations, and an
    extrapolation of a derivation's measured task times to more engines.

    ``works`` names derivations, each ``{"work_s": ..., "task_seconds": [...]}`` (its sequential
    seconds and the times of the tasks it splits into; optionally ``"measured_wall_s"``, per
    method, of a run on a running cluster), e.g. the canonical and trigsimp IRB 140 models.
    The break-even curves assume evenly shared work (:func:`irb140.performance.break_even_work`,
    a lower bound); the verdicts schedule the actual task times (largest first, measured
    overhead per task), so a single large task counts, and a measured run decides where there is
    one. ``task_seconds`` (trigsimp, entries) feed
    :func:`irb140.performance.extrapolate`.
    """

    analysis = {"break_even_work_s": [], "works": {name: {"work_s": w["work_s"], "tasks": len(w["task_seconds"])}
                                                   for name, w in works.items()},
                "verdicts": [], "extrapolation": {}}
    for method, entry in crossover["methods"].items():
        fixed = entry["cluster_start_s"] + entry["cluster_stop_s"]
        overhead = entry["overhead_per_task_s"]
        for engines in engine_counts[1:]:
            for tasks in (8, 153):
                analysis["break_even_work_s"].append({
                    "method": method, "engines": engines, "tasks": tasks,
                    "cold_cluster_s": break_even_work(fixed, tasks, overhead, engines),
                    "warm_cluster_s": break_even_work(0.0, tasks, overhead, engines)})
        engines = crossover["engines"]
        for name, work in works.items():
            warm = list_schedule(work["task_seconds"], engines, overhead) + serial_s
            measured = work.get("measured_wall_s", {}).get(method)  # where measured, it decides
            analysis["verdicts"].append({
                "method": method, "engines": engines, "work": name, "work_s": work["work_s"],
                "tasks": len(work["task_seconds"]), "predicted_wall_running_cluster_s": warm,
                "predicted_wall_with_cluster_start_s": warm + fixed, "measured_wall_running_cluster_s": measured,
                "pays_with_cluster_start": warm + fixed < work["work_s"],
                "pays_on_running_cluster": (warm if measured is None else measured) < work["work_s"]})
        if task_seconds:
            analysis["extrapolation"][method] = extrapolate(
                task_seconds, engine_counts, serial_s=serial_s, fixed_s=fixed, overhead_per_task_s=overhead)
            analysis["extrapolation"][f"{method}, running cluster"] = extrapolate(
                task_seconds, engine_counts, serial_s=serial_s, overhead_per_task_s=overhead)
    return analysis


def plot_crossover(crossover: dict, analysis: dict, path: Path | None = None):
    """Left: the total work above which parallel pays, against engines. Right: extrapolated speedup."""
    import matplotlib
    if path is not None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_even, ax_speed) = plt.subplots(1, 2, figsize=(11, 4.4))
    styles = {("parfor", 153): "o-", ("mpi", 153): "s-", ("parfor", 8): "o:", ("mpi", 8): "s:"}
    for (method, tasks), style in styles.items():
        rows = [r for r in analysis["break_even_work_s"] if r["method"] == method and r["tasks"] == tasks]
        if not rows:
            continue
        line, = ax_even.plot([r["engines"] for r in rows], [r["cold_cluster_s"] for r in rows], style,
                             label=f"{method}, {tasks} tasks, cluster started for it")
        if tasks == 153:
            ax_even.plot([r["engines"] for r in rows], [r["warm_cluster_s"] for r in rows], style, mfc="none",
                         color=line.get_color(), alpha=0.6, label=f"{method}, {tasks} tasks, running cluster")
    for (name, work), color in zip(analysis["works"].items(), ("tab:green", "tab:red", "tab:brown")):
        ax_even.axhline(work["work_s"], color=color, lw=1, ls="--", label=f"{name}: {work['work_s']:.3g} s of work")
    ax_even.set_yscale("log")
    ax_even.set_xlabel("engines")
    ax_even.set_ylabel("break-even sequential work (s)")
    ax_even.set_title("Parallel pays above the curve (work shared evenly)")
    ax_even.legend(fontsize=6, loc="lower left")
    bounds = []
    for method, rows in analysis["extrapolation"].items():
        ax_speed.plot([r["engines"] for r in rows], [r["speedup"] for r in rows], "-", marker=".",
                      label=f"{method}" if "running" in method else f"{method}, cluster started for it")
        bounds.append((method, rows[-1]["critical_path_bound"]))
    rows = next(iter(analysis["extrapolation"].values()), None)
    if rows:
        counts = [r["engines"] for r in rows]
        ax_speed.plot(counts, counts, "k--", lw=1, label="ideal (speedup = engines)")
        for (method, bound), style in zip(bounds[:2], (":", "-.")):
            ax_speed.axhline(bound, color="grey", ls=style, lw=1, label=f"critical-path bound, {method}: {bound:.1f}x")
        ax_speed.set_ylim(0, max(bound for _, bound in bounds) * 1.25)
    ax_speed.set_xlabel("engines")
    ax_speed.set_ylabel("speedup over sequential")
    ax_speed.set_title("Readable IRB 140, extrapolated from measured task times")
    ax_speed.legend(fontsize=6, loc="lower right")
    for ax in (ax_even, ax_speed):
        ax.set_xscale("log", base=2)
        ticks = sorted({r["engines"] for r in analysis["break_even_work_s"]} | {1})
        ax.set_xticks(ticks, [str(t) for t in ticks])
        ax.tick_params(axis="x", which="minor", bottom=False, labelbottom=False)
    for ax in (ax_even, ax_speed):
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig

# --- everything, within a budget ------------------------------------------------------------------

def _trigsimp_task_times(budget: Budget, out_dir: Path, log) -> dict | None:
    """The trigsimp IRB 140 (datasheet, entries) task times: measured if the budget allows, else
    those stored by ``bench parallel`` in ``bench_parallel.json`` (the source is recorded)."""
    if budget.remaining() > TRIGSIMP_TASKS_S:
        robot = datasheet()
        start = time.perf_counter()
        results = run_sequential(robot, task_list(robot.dof, "entries"), "trigsimp")
        work = time.perf_counter() - start
        assembling = time.perf_counter()
        assemble(robot, results, "trigsimp", "sequential")
        return {"source": "measured in this run", "task_seconds": sorted((r.seconds for r in results), reverse=True),
                "serial_s": time.perf_counter() - assembling, "work_s": work}
    import json
    stored = out_dir / "bench_parallel.json"
    with contextlib.suppress(OSError, ValueError, KeyError):
        entries = json.loads(stored.read_text())["sequential"]["entries"]
        return {"source": f"{stored} (bench parallel, {entries['tasks']} tasks)",
                "task_seconds": entries["task_seconds"],
                "serial_s": max(0.0, entries["seconds"] - entries["work_s"]), "work_s": entries["work_s"]}
    derived = out_dir / "bench_derive.json"
    with contextlib.suppress(OSError, ValueError, KeyError):
        entry = json.loads(derived.read_text())["models"][datasheet().name]["trigsimp"]
        return {"source": f"{derived} (bench derive, {len(entry['task_seconds'])} tasks)",
                "task_seconds": entry["task_seconds"], "serial_s": entry["serial_s"], "work_s": entry["work_s"]}
    budget.skip("trigsimp task times", f"needs about {TRIGSIMP_TASKS_S:.0f} s and neither {stored} nor {derived} "
                "has them stored", log)
    return None


TRIGSIMP_TASKS_S = 240.0  # the trigsimp IRB 140, entry by entry, takes about 190 s here


STAGES = ("derive", "numeric", "symbolic", "growth", "parallel")


def bench_all(out_dir: str | Path = "results", budget_s: float = 600.0, max_n: int = 10, engines: int = 2,
              filename: str = "bench.json", stages: tuple[str, ...] = STAGES, log=print) -> dict:
    """The performance study of lesson 08, within ``budget_s`` seconds of wall time.

    Stages, in order, each skipped (and recorded in ``skipped`` with the reason) when the budget
    left is too small: the IRB 140 derivation levels (``bench_derive``; its trigsimp and naive
    routes only in runs of an hour or more), the numeric backends, symbolic parameters,
    growth with n = 2..``max_n``, and when parallel pays (``bench_crossover``, then
    ``crossover_analysis``). Writes ``filename`` (checked by :func:`check_report`) and the plots
    ``<stem>_growth.png`` and ``<stem>_crossover.png`` into ``out_dir``; returns the report.
    ``stages`` picks some of ``STAGES`` (the others are recorded as skipped, "not asked for").
    """
    unknown = [stage for stage in stages if stage not in STAGES]
    if unknown:
        raise ValueError(f"stages: {unknown} are not among {STAGES}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    budget = Budget(budget_s)
    report = {"schema": BENCH_SCHEMA_VERSION, "machine": machine(), "budget_s": budget_s, "max_n": max_n}
    long_run = budget_s >= 3600
    for stage in STAGES:
        if stage not in stages:
            budget.skip(stage, "not asked for", log)
    if "derive" in stages and budget.allows("derive (IRB 140 levels)", 15.0 + (900.0 if long_run else 0.0), log):
        report["derive"] = bench_derive(None, trigsimp=long_run, naive_budget_s=300.0 if long_run else 0.0, log=log)
    if "numeric" in stages and budget.allows("numeric backends", 10.0, log):
        report["numeric"] = bench_numeric(None, samples=1_000_000, log=log)
    if "symbolic" in stages and budget.allows("symbolic parameters", 15.0, log):
        report["symbolic"] = bench_symbolic(budget, log=log)
    # keep back what the parallel stage needs, if it can run at all
    reserve = 0.0
    if "parallel" in stages and budget.remaining() > 300.0:
        reserve = 150.0 + (TRIGSIMP_TASKS_S if budget.remaining() > 3 * TRIGSIMP_TASKS_S else 0.0)
    if "growth" in stages and budget.allows("growth", 3.0 + reserve, log):
        growth_budget = Budget(budget.remaining() - reserve)
        report["growth"] = bench_growth(growth_budget, max_n=max_n, cap_s=max(60.0, budget_s / 10), log=log)
        budget.skipped += growth_budget.skipped
        plot_growth(report["growth"], out / f"{Path(filename).stem}_growth.png")
    if "parallel" in stages and budget.allows("parallel crossover", 90.0, log):
        crossover = bench_crossover(budget, engines=engines, log=log)  # clusters stop on SIGTERM themselves
        # the task times only matter if some method ran to compare them with
        slow = _trigsimp_task_times(budget, out, log) if crossover["methods"] else None
        columns = crossover["sequential"]["columns"]
        measured_walls = {method: run["wall_s"] for method, entry in crossover["methods"].items()
                          for run in entry["runs"] if run["granularity"] == "columns"}
        works = {"canonical IRB 140": {"work_s": columns["work_s"], "task_seconds": columns["task_seconds"],
                                       "measured_wall_s": measured_walls}}
        if slow:
            works["trigsimp IRB 140"] = {"work_s": slow["work_s"], "task_seconds": slow["task_seconds"]}
        analysis = crossover_analysis(crossover, works, slow and slow["task_seconds"],
                                      serial_s=slow["serial_s"] if slow else 0.0)
        report["parallel"] = {"crossover": crossover, "trigsimp_tasks": slow, "analysis": analysis}
        if crossover["methods"]:
            plot_crossover(crossover, analysis, out / f"{Path(filename).stem}_crossover.png")
    report["skipped"] = budget.skipped
    report["seconds"] = budget_s - budget.remaining()
    path = write_json(out / filename, check_report(report))
    log(summary_table(report))
    log(f"wrote {path} in {report['seconds']:.0f} s (budget {budget_s:.0f} s, {len(budget.skipped)} item(s) skipped)")
    return report


BENCH_SCHEMA_VERSION = 2  # 2: the flint core; "readable" is the sum-of-angles level, "trigsimp" the paper's

SECTIONS = {  # what each section of bench.json holds (checked by load_report)
    "derive": ("machine", "models"),
    "numeric": ("backends", "samples"),
    "symbolic": ("models", "targets"),
    "growth": ("levels", "fits", "rnea_program_ops", "irb140", "cap_s"),
    "parallel": ("crossover", "analysis", "trigsimp_tasks"),
}


def check_report(report: dict, require: tuple[str, ...] = ()) -> dict:
    """Check that ``report`` has the shape ``bench_all`` writes; raise ``ValueError`` naming the
    first field that is missing or wrong. ``require`` names sections that must be present."""
    fix = "rerun `python -m irb140 bench all` to write it afresh"

    def need(condition, field_name, what):
        if not condition:
            raise ValueError(f"bench report: {field_name} {what}; {fix}")

    need(isinstance(report, dict), "the report", "is not a JSON object")
    need(report.get("schema") == BENCH_SCHEMA_VERSION, "schema",
         f"is {report.get('schema')!r}, this version of irb140 reads {BENCH_SCHEMA_VERSION}")
    for name, kind in (("machine", dict), ("budget_s", (int, float)), ("seconds", (int, float)), ("skipped", list)):
        need(isinstance(report.get(name), kind), name, "is missing or of the wrong type")
    for k, item in enumerate(report["skipped"]):
        need(isinstance(item, dict) and {"what", "reason"} <= item.keys(), f"skipped[{k}]", "lacks what/reason")
    for section in require:
        need(section in report, section, "is missing (it was skipped or not run)")
    for section, keys in SECTIONS.items():
        if section in report:
            for key in keys:
                need(key in report[section], f"{section}.{key}", "is missing")
    for level, entries in report.get("growth", {}).get("levels", {}).items():
        for k, entry in enumerate(entries):
            where = f"growth.levels.{level}[{k}]"
            need(isinstance(entry.get("n"), int) and isinstance(entry.get("finished"), bool), where, "lacks n/finished")
            need("seconds" in entry or "timed_out_after_s" in entry or "error" in entry, where,
                 "has neither seconds, timed_out_after_s nor error")
    for method, entry in report.get("parallel", {}).get("crossover", {}).get("methods", {}).items():
        for key in ("cluster_start_s", "cluster_stop_s", "overhead_per_task_s", "runs"):
            need(key in entry, f"parallel.crossover.methods.{method}.{key}", "is missing")
    return report


def load_report(path: str | Path = "results/bench.json", require: tuple[str, ...] = ()) -> dict:
    """Read and check a ``bench.json`` (:func:`check_report`); a clear error if it is absent or damaged."""
    import json
    path = Path(path)
    try:
        report = json.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no benchmark results; run `python -m irb140 bench all`") from None
    except (ValueError, UnicodeDecodeError) as error:
        raise ValueError(f"{path}: not valid JSON ({error}); rerun `python -m irb140 bench all`") from None
    return check_report(report, require)


def summary_table(report: dict) -> str:
    """The headline numbers of a ``bench_all`` report as a text table, each beside its target."""
    rows = [("measurement", "measured", "target / note")]
    for name, entry in report.get("derive", {}).get("models", {}).items():
        rows.append((f"{name}: canonical model", f"{entry['canonical']['seconds']:.2f} s", "<= 0.2 s"))
        if "readable" in entry:
            rows.append((f"{name}: readable (sum of angles)", f"{entry['readable']['seconds']:.2f} s", "<= 5 s"))
        rows.append((f"{name}: generated tau", f"{entry['generated_ops_after_cse']['tau']} ops", "< 600 ops"))
    for name, entry in report.get("symbolic", {}).get("models", {}).items():
        if "seconds" in entry:
            rows.append((f"symbolic {name} ({entry['parameters']} parameters)", f"{entry['seconds']:.1f} s",
                         "< 10 s; equals numeric model: "
                         + ("yes" if entry.get("equals_numeric_model") else "not checked")))
        if "base_parameters" in entry:
            base = entry["base_parameters"]
            rows.append((f"symbolic {name}: base parameters", f"{base['rank']} of {base['parameters']}", "rank of Y"))
    for backend, entry in report.get("numeric", {}).get("backends", {}).items():
        rows.append((f"numeric tau, {backend}", f"{entry['samples_per_s'] / 1e6:.1f} M samples/s",
                     "> 0.5 M (numpy), > 10 M (C)"))
    growth = report.get("growth")
    if growth:
        for level, fits in growth["fits"].items():
            fit = fits.get("seconds", fits) if isinstance(fits, dict) else {}
            if fit.get("better") == "exponential":
                text = f"time ~ {fit['exponential']['base']:.2f}^n"
            elif fit.get("better") == "polynomial":
                text = f"time ~ n^{fit['polynomial']['power']:.1f}"
            else:
                continue
            if level in ("canonical_terms", "rnea_program_ops"):
                text = text.replace("time", "size")
            largest = max((e["n"] for e in growth["levels"].get(level, []) if "seconds" in e), default=None)
            rows.append((f"growth: {level}", text, f"finished up to n = {largest}" if largest else "n = 2..max"))
    parallel = report.get("parallel")
    if parallel:
        for method, entry in parallel["crossover"]["methods"].items():
            fixed = entry["cluster_start_s"] + entry["cluster_stop_s"]
            rows.append((f"{method}: cluster start + stop", f"{fixed:.1f} s",
                         f"{entry['overhead_per_task_s'] * 1000:.1f} ms per task"))
        for verdict in parallel["analysis"]["verdicts"]:
            predicted = verdict["predicted_wall_with_cluster_start_s"]
            rows.append((f"{verdict['method']} x{verdict['engines']} on {verdict['work']}",
                         "pays" if verdict["pays_with_cluster_start"] else "does not pay",
                         f"{verdict['work_s']:.3g} s sequential, {predicted:.3g} s parallel with cluster start"))
    skipped = report.get("skipped", [])
    rows.append(("skipped", str(len(skipped)), "listed below" if skipped else "nothing"))
    widths = [max(len(row[k]) for row in rows) for k in range(3)]
    lines = [" | ".join(cell.ljust(width) for cell, width in zip(row, widths)).rstrip() for row in rows]
    lines.insert(1, "-+-".join("-" * width for width in widths))
    lines += [f"  skipped {item['what']}: {item['reason']}" for item in skipped]
    return "\n".join(lines)


def measured_markdown(results: str | Path = "results") -> str:
    """The README's table of measured figures, printed from the stored results (``bench.json``,
    ``bench_derive.json``, ``bench_parallel.json``) so that the two cannot drift apart:
    ``python -m irb140 bench report``; a test compares it with the README."""
    import json
    results = Path(results)
    report = load_report(results / "bench.json")
    slow = json.loads((results / "bench_derive.json").read_text())
    runs = json.loads((results / "bench_parallel.json").read_text())
    rows = [("what", "target", "measured")]
    models = report["derive"]["models"]
    short = {"IRB 140 (paper, Table I)": "paper", "IRB 140 (datasheet geometry)": "datasheet"}

    def each(text, values):
        return ", ".join(f"{text.format(v)} ({short[name]})" for name, v in values.items())

    rows.append(("canonical model (M, Cq̇, G) of the IRB 140, no cache: polynomials; with the SymPy matrices",
                 "≤ 0.2 s", each("{:.2f} s", {n: m["canonical"]["seconds"] for n, m in models.items()}) + "; "
                 + each("{:.2f} s", {n: m["canonical"]["with_sympy_matrices_s"] for n, m in models.items()})
                 + ", best of 3"))
    if "panda" in report["derive"]:
        entry = report["derive"]["panda"]
        rows.append((f"{entry['robot']}, 7 joints, modified DH, canonical: polynomials; with the SymPy matrices",
                     "≤ 2 s", f"{entry['canonical_s']:.2f} s; {entry['with_sympy_matrices_s']:.1f} s "
                              f"({entry['terms']:,} terms)"))
    rows.append(("readable model (sums of angles) of the IRB 140", "≤ 5 s",
                 each("{:.2f} s", {n: m["readable"]["seconds"] for n, m in models.items()})))
    rows.append(("raw trees (`\"none\"`)", "report",
                 each("{:.2f} s", {n: m["none"]["seconds"] for n, m in models.items()})))
    rows.append(("generated τ after CSE (straight-line RNEA)", "< 600 operations",
                 each("{}", {n: m["generated_ops_after_cse"]["tau"] for n, m in models.items()})))
    trigsimp = {n: m["trigsimp"]["seconds"] for n, m in slow["models"].items() if "trigsimp" in m}
    if trigsimp:
        rows.append(("the paper's route, `trigsimp` per coefficient, sequential (`bench derive`)", "report",
                     each("{:.0f} s", trigsimp)))
    naive = {n: m["naive_trigsimp_M11"] for n, m in slow["models"].items() if "naive_trigsimp_M11" in m}
    if naive:
        rows.append(("naive route: `trigsimp` of the raw M₁₁ tree", "report",
                     ", ".join((f"{v['seconds']:.0f} s" if v["finished"] else f"over {v['budget_s']:.0f} s")
                               + f" ({short[n]})" for n, v in naive.items())))
    for name, entry in report.get("symbolic", {}).get("models", {}).items():
        if name in ("paper", "datasheet") and "seconds" in entry:
            base = entry.get("base_parameters", {})
            rows.append((f"{name} IRB 140 with its {entry['parameters']} inertial parameters symbolic; regressor",
                         "≤ 1 s each", f"{entry['seconds']:.1f} s; regressor {entry.get('regressor_s', 0):.1f} s; "
                         f"{base.get('rank', '?')} base parameters"))
    backends = report.get("numeric", {}).get("backends", {})
    for backend, target in (("numpy", "≥ 0.5 M samples/s"), ("c", "≥ 10 M samples/s")):
        if backend in backends:
            entry = backends[backend]
            rows.append((f"{backend} backend, τ over 10⁶ samples; one call", target,
                         f"{entry['samples_per_s'] / 1e6:.1f} M samples/s; {entry['single_call_us']:.1f} µs"))
    loop = report.get("numeric", {}).get("python_loop_rnea")
    if loop:
        rows.append(("Python loop over the numeric RNEA", "report", f"{loop['samples_per_s']:,.0f} samples/s"))
    growth = report.get("growth", {})
    for level, fits in growth.get("fits", {}).items():
        fit = fits.get("seconds") if isinstance(fits, dict) and "seconds" in fits else None
        finished = [e["n"] for e in growth["levels"].get(level, []) if "seconds" in e]
        if fit and fit.get("better") == "exponential" and finished:
            largest = max(finished)
            seconds = next(e["seconds"] for e in growth["levels"][level] if e["n"] == largest)
            rows.append((f"growth, dense chains: {level}", "report",
                         f"time ≈ {fit['exponential']['base']:.1f}ⁿ; n ≤ {largest} ({seconds:.1f} s at n = {largest})"))
    best = {}
    for run in runs["runs"]:
        if run["granularity"] == "entries":
            best[run["method"]] = max(best.get(run["method"], 0.0), run["speedup"])
    if best:
        rows.append((f"`trigsimp` datasheet model on 2 engines (`bench parallel`, "
                     f"{runs['sequential']['entries']['seconds']:.0f} s sequential)", "≥ 1.8× parfor, ≥ 1.7× MPI",
                     ", ".join(f"{method} {speedup:.2f}×" for method, speedup in best.items())))
    for method, entry in report.get("parallel", {}).get("crossover", {}).get("methods", {}).items():
        rows.append((f"{method}: cluster start + stop, 2 engines; per task", "report",
                     f"{entry['cluster_start_s'] + entry['cluster_stop_s']:.1f} s; "
                     f"{entry['overhead_per_task_s'] * 1000:.0f} ms"))
    lines = ["| " + " | ".join(row) + " |" for row in rows]
    lines.insert(1, "|---|---|---|")
    return "\n".join(lines)


__all__ = [
    "Budget", "measured_markdown", "bench_all", "bench_crossover", "bench_derive", "bench_growth", "bench_numeric", "bench_parallel",
    "bench_symbolic", "check_report", "crossover_analysis", "growth_chain", "load_report", "machine", "measured",
    "naive_m11", "plot_crossover", "plot_growth", "plot_parallel", "spin", "summary_table",
]
