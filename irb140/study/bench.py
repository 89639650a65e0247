"""Benchmarks, written as JSON to ``results/`` (speed is measured here, never in tests).

The stages of the study; the harness they run in is :mod:`irb140.study.measure`, and what reads their
results (schema, tables, figures) is :mod:`irb140.study.report`.

``bench_derive`` measures the sequential derivation (Algorithm 1) of both IRB 140 models at each
simplification level, the naive route (raw trees through ``trigsimp`` entry by entry, stopped at a
time budget), and the size of the generated code. ``bench_parallel`` and ``bench_numeric`` measure
the parallel derivation and the numeric backends. ``bench_all`` runs the performance study of
lesson 08 within a time budget: growth with the number of joints, symbolic parameters, when
parallel pays (``bench_crossover``), and writes ``bench.json`` and its plots.
"""

from __future__ import annotations

import contextlib
import json
import multiprocessing
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Iterator

import sympy as sp

from .. import parallel
from ..cache import load_or_derive, save_model
from ..codegen import expression_program, rnea_program
from ..tasks import assemble, run_sequential, run_task, task_list
from ..derivation import derive
from ..dynamics_model import operation_counts
from .first_function import bench_first_function
from ..files import write_json
from ..robot import parameter_values, Robot, symbolic_robot
from ..arms import datasheet, panda, paper, random_chain
from .performance import crossover_analysis, fit_growth, own_bound
from ..regressor import base_parameter_count, regressor
from ..rnea import rnea
from ..simulate import computed_torque, fixed_step
from ..trajectory import demo_path
from .measure import best_of, Budget, machine, measured, spin
from .peers import pinocchio_available, pinocchio_model
from .report import BENCH_SCHEMA_VERSION, check_report, plot_crossover, plot_growth, plot_parallel, summary_table


def _naive_entry(robot, queue):
    """M_11 as the paper's route would get it: the raw tree, then trigsimp."""
    result = run_task(robot, task_list(robot.dof, "entries")[0], "none")
    start = time.perf_counter()
    simplified = sp.trigsimp(result.entries[("M", 0, 0)])
    queue.put((time.perf_counter() - start, int(sp.count_ops(simplified))))


def naive_m11(robot, budget_s: float) -> dict:
    """Time ``trigsimp`` of the raw M_11 tree in a child process, stopped after ``budget_s``.

    Parameters
    ----------
    robot : Robot
        The arm.
    budget_s : float
        The most it may take (s).

    Returns
    -------
    dict
        ``finished``, and ``seconds`` and ``ops`` when it did.

    Examples
    --------
    Not run here (it does not finish in a minute for the IRB 140)::

        naive_m11(datasheet(), budget_s=60.0)
    """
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


def bench_derive(out_dir: str | Path | None = None, trigsimp: bool = True, naive_budget_s: float = 60.0,
                 log=print) -> dict:
    """Measure the derivation of every IRB 140 model at every level (``bench derive``).

    Per model: canonical (best of 3, no cache: the RNEA in the ring and the SymPy matrices), raw
    trees, readable (sum-of-angles, best of 3), the generated code's size, and with ``trigsimp``
    the paper's slow route (minutes).

    Parameters
    ----------
    out_dir : path, optional
        Where ``bench_derive.json`` is written (None: not written).
    trigsimp : bool
        Include the paper's trigsimp route.
    naive_budget_s : float
        The most the naive trigsimp of the raw M_11 tree may take (s).
    log : callable
        Where progress lines go (default ``print``).

    Returns
    -------
    dict
        The report.

    Examples
    --------
    Not run here (minutes with trigsimp)::

        report = bench_derive(None, trigsimp=False)
    """
    report = {"machine": machine(), "models": {}, "targets": {
        "canonical_full_model_s": 0.2, "readable_full_model_s": 5.0, "tau_ops_after_cse": 600}}
    for robot in (paper(), datasheet()):
        entry = {}
        seconds, model = best_of(3, lambda: derive(robot, "canonical", count_ops=False))
        with_matrices, _ = best_of(3, lambda: (lambda m: (m.M, m.Cqd, m.G))(derive(robot, "canonical", count_ops=False)))
        entry["canonical"] = {"seconds": seconds, "with_sympy_matrices_s": with_matrices, "terms": model.sizes["terms"]}
        log(f"{robot.name}: canonical {seconds:.3f} s ({with_matrices:.3f} s with the SymPy matrices), "
            f"{model.sizes['terms']} terms")
        seconds, raw = best_of(1, lambda: derive(robot, "none", count_ops=True))
        entry["none"] = {"seconds": seconds, "tree_ops": raw.sizes["total"]}
        log(f"{robot.name}: none {seconds:.3f} s, tree {raw.sizes['total']} operations")
        numeric = model.numeric()
        entry["generated_ops_after_cse"] = numeric.operation_counts
        log(f"{robot.name}: generated code {numeric.operation_counts} operations after CSE")
        seconds, nice = best_of(3, lambda: derive(robot, "readable", count_ops=False))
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
    seconds, model = best_of(3, lambda: derive(robot, "canonical", count_ops=False))
    with_matrices, _ = best_of(1, lambda: (lambda m: (m.M, m.Cqd, m.G))(derive(robot, "canonical", count_ops=False)))
    report["panda"] = {"robot": robot.name, "canonical_s": seconds, "with_sympy_matrices_s": with_matrices,
                       "terms": model.sizes["terms"], "target_s": 2.0}
    log(f"{robot.name}: canonical {seconds:.3f} s ({with_matrices:.2f} s with the SymPy matrices), "
        f"{model.sizes['terms']} terms")
    if out_dir is not None:
        path = Path(out_dir) / "bench_derive.json"
        write_json(path, report)
        log(f"wrote {path}")
    return report


def bench_parallel(out_dir: str | Path, simplify: str = "trigsimp", engine_counts=(1, 2),
                   robot=None, log=print) -> dict:
    """Sequential against parfor and MPI, per engine count and task granularity (``bench parallel``).

    Writes ``bench_parallel.json`` and ``bench_parallel.png``: wall time without and with the
    cluster's start and stop, speedup and efficiency (against the sequential run of the same
    tasks, cluster start excluded; also against the faster of the two sequential runs), and the
    critical path (largest task) with the bound it sets on any speedup: for the sequential runs,
    and for each parallel run from the times its engines measured for its own tasks
    (:func:`irb140.study.performance.own_bound`), so that a run's speedup is compared with a bound
    from the same run.

    Parameters
    ----------
    out_dir : path
        Where the files are written.
    simplify : str
        The level derived.
    engine_counts : sequence of int
        The cluster sizes.
    robot : Robot, optional
        Default the datasheet IRB 140.
    log : callable
        Where progress lines go (default ``print``).

    Returns
    -------
    dict

    Examples
    --------
    Not run here (about half an hour at the trigsimp level)::

        python -m irb140 bench parallel --max-engines 2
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
            tasks = task_list(robot.dof, granularity)
            # the runners derive() calls, here by hand to keep each task's time as its engine measured it
            if method == "parfor":
                results = parallel.run_parfor(robot, tasks, simplify, client, progress=False)
            else:
                results, _ = parallel.run_mpi(robot, tasks, simplify, client, schedule=schedule or "paper",
                                              progress=False)
            assemble(robot, results, simplify, method)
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
               "ideal_bound_s": max(sequential["work_s"] / engines, sequential["critical_path_s"]),
               **own_bound([r.seconds for r in results], engines, sequential_s=baseline)}
        report["runs"].append(run)
        log(f"{method} x{engines} ({granularity}{', ' + schedule if schedule else ''}): {wall:.1f} s, "
            f"speedup {run['speedup']:.2f}, with cluster start/stop {run['speedup_with_cluster']:.2f}")
    out = Path(out_dir)
    write_json(out / "bench_parallel.json", report)
    plot_parallel(report, out / "bench_parallel.png")
    log(f"wrote {out / 'bench_parallel.json'} and {out / 'bench_parallel.png'}")
    return report


def bench_numeric(out_dir: str | Path | None = None, samples: int = 1_000_000, log=print) -> dict:
    """Samples per second of tau along a batch, per backend, beside a Python loop over the numeric
    RNEA; the latency of one call; :func:`bench_model_use`, and Pinocchio beside them when installed;
    the time to the first fast function of each arm (:func:`irb140.study.first_function.bench_first_function`).

    Parameters
    ----------
    out_dir : path, optional
        Where ``bench_numeric.json`` is written (None: not written).
    samples : int
        The batch size.
    log : callable
        Where progress lines go (default ``print``).

    Returns
    -------
    dict

    Examples
    --------
    Not run here (it compiles and times for a minute); from the shell::

        python -m irb140 bench numeric
    """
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
        seconds, tau = best_of(3, lambda: numeric.tau(q, qd, qdd))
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
    seconds, _ = best_of(2, lambda: [rnea(robot, q[:, k], qd[:, k], qdd[:, k]) for k in range(loop)])
    report["python_loop_rnea"] = {"samples": loop, "samples_per_s": loop / seconds}
    log(f"Python loop over the numeric RNEA: {loop / seconds:,.0f} samples/s")
    report["use"] = bench_model_use(model, log)
    report["first_function"] = bench_first_function(log)
    if out_dir is not None:
        write_json(Path(out_dir) / "bench_numeric.json", report)
        log(f"wrote {Path(out_dir) / 'bench_numeric.json'}")
    return report


def bench_model_use(model, log=print) -> dict:
    """What a simulation or a controller pays for using a derived model.

    A second ``model.numeric()`` (kept with the model), one call of M, G, C qd and of the forward
    dynamics, and 10 s of the demo motion under computed-torque control at 1 kHz (RK4, the control
    law in Python, the C backend).

    Parameters
    ----------
    model : DynamicsModel
        The derived model.
    log : callable
        Where progress lines go (default ``print``).

    Returns
    -------
    dict

    Examples
    --------
    Not run here (it compiles the model's library); from the shell::

        python -m irb140 bench numeric
    """
    import timeit

    import numpy as np

    numeric = model.numeric(backend="c")
    start = time.perf_counter()
    model.numeric(backend="c")
    again_ms = (time.perf_counter() - start) * 1e3
    q, qd = np.full(model.dof, 0.3), np.full(model.dof, 0.2)
    tau = numeric.G(q)
    qdd = numeric.accel(q, qd, tau)
    calls = {"tau": lambda: numeric.tau(q, qd, qdd), "M": lambda: numeric.M(q), "G": lambda: numeric.G(q),
             "Cqd": lambda: numeric.Cqd(q, qd), "accel": lambda: numeric.accel(q, qd, tau)}
    single_us = {name: min(timeit.repeat(call, number=2000, repeat=5)) / 2000 * 1e6 for name, call in calls.items()}
    new_process_ms = _warm_new_process_ms(model)
    path = demo_path()
    control = computed_torque(numeric, path)
    q0, qd0, _ = path.evaluate(0.0)
    seconds, run = best_of(2, lambda: fixed_step(numeric, q0, qd0, 10.0, 1e-3, control, "rk4"))
    error = run.q - path.evaluate(run.t)[0]
    entry = {"second_numeric_ms": again_ms, "new_process_numeric_ms": new_process_ms, "single_call_us": single_us,
             "one_state_route": "extension" if numeric.single else "ctypes", "control_loop_s": seconds,
             "control_loop_rms_error_rad": float(np.sqrt(np.mean(error ** 2))),
             "targets": {"second_numeric_ms": 20.0, "new_process_numeric_ms": 200.0, "control_loop_s": 0.5}}
    log(f"model.numeric() again: {again_ms:.3f} ms; in a new process, cache warm: {new_process_ms:.0f} ms; "
        f"one call ({entry['one_state_route']}): " + ", ".join(f"{name} {us:.2f} us" for name, us in single_us.items()))
    log(f"computed torque, 10 s at 1 kHz (RK4, law in Python): {seconds:.2f} s, rms tracking error "
        f"{entry['control_loop_rms_error_rad']:.1e} rad")
    if pinocchio_available():
        peer = entry["pinocchio"] = bench_pinocchio(model, path, q, qd, tau, log)
        entry["ratios_to_pinocchio"] = {
            f"{ours}/{theirs}": single_us[ours] / peer["single_call_us"][theirs] for ours, theirs in PEER_CALLS}
        entry["ratios_to_pinocchio"]["control_loop"] = seconds / peer["control_loop_s"]
        log("time against Pinocchio's, same run (below 1: faster): "
            + ", ".join(f"{name} {ratio:.2f}" for name, ratio in entry["ratios_to_pinocchio"].items()))
    return entry


# each one-state call beside Pinocchio's nearest: its C qd + G (nonLinearEffects) for C qd alone
PEER_CALLS = (("tau", "rnea"), ("M", "crba"), ("accel", "aba"), ("G", "computeGeneralizedGravity"),
              ("Cqd", "nonLinearEffects"))


def _warm_new_process_ms(model) -> float:
    """``model.numeric("c")`` in a fresh interpreter whose caches (model file, compiled library)
    are warm: what a script that uses the model waits for, past its imports and model load."""
    with tempfile.TemporaryDirectory(prefix="irb140-bench-") as folder:
        path = save_model(model, Path(folder) / "model.json")
        code = ("import time, sys; from irb140.cache import load_model; model = load_model(sys.argv[1]); "
                "start = time.perf_counter(); model.numeric('c'); print((time.perf_counter() - start) * 1e3)")
        run = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True, timeout=300)
    if run.returncode != 0:
        raise RuntimeError(f"the new-process timing failed: {run.stderr.strip()[-300:]}")
    return float(run.stdout.split()[-1])


def bench_pinocchio(model, path, q, qd, tau, log=print) -> dict:
    """The same calls and the same control loop on Pinocchio (``pin``), in the same run.

    One call of ``rnea``, ``crba`` and ``aba``, and 10 s at 1 kHz of computed torque (M by
    ``crba``, C qd + G by ``nonLinearEffects``) integrated by RK4 over ``aba`` with the torque
    held, as :func:`irb140.simulate.fixed_step` does.

    Parameters
    ----------
    model : DynamicsModel
        The model whose robot Pinocchio is built from (:func:`irb140.study.peers.pinocchio_model`).
    path : JointPath
        The path the loop tracks.
    q, qd, tau : numpy.ndarray
        The state and torque of the one-call timings.
    log : callable
        Where progress lines go (default ``print``).

    Returns
    -------
    dict
        ``version``, ``single_call_us`` per call, ``control_loop_s``.

    Examples
    --------
    Not run here (it needs ``pin``, an optional peer); ``bench numeric`` calls it when installed.
    """
    import timeit

    import numpy as np
    import pinocchio as pin

    peer = pinocchio_model(model.robot)
    data = peer.createData()
    qdd = np.zeros(model.dof)
    calls = {"rnea": lambda: pin.rnea(peer, data, q, qd, qdd), "crba": lambda: pin.crba(peer, data, q),
             "aba": lambda: pin.aba(peer, data, q, qd, tau),
             "nonLinearEffects": lambda: pin.nonLinearEffects(peer, data, q, qd),
             "computeGeneralizedGravity": lambda: pin.computeGeneralizedGravity(peer, data, q)}
    single_us = {name: min(timeit.repeat(call, number=2000, repeat=5)) / 2000 * 1e6 for name, call in calls.items()}

    def loop():
        step, (q_now, qd_now, _) = 1e-3, path.evaluate(0.0)
        for k in range(10_000):
            q_d, qd_d, qdd_d = path.evaluate(k * step)
            M = pin.crba(peer, data, q_now)
            M = np.triu(M) + np.triu(M, 1).T
            held = M @ (qdd_d + 40.0 * (qd_d - qd_now) + 400.0 * (q_d - q_now)) + pin.nonLinearEffects(
                peer, data, q_now, qd_now)
            a1 = pin.aba(peer, data, q_now, qd_now, held)
            q2, qd2 = q_now + 0.5 * step * qd_now, qd_now + 0.5 * step * a1
            a2 = pin.aba(peer, data, q2, qd2, held)
            q3, qd3 = q_now + 0.5 * step * qd2, qd_now + 0.5 * step * a2
            a3 = pin.aba(peer, data, q3, qd3, held)
            q4, qd4 = q_now + step * qd3, qd_now + step * a3
            a4 = pin.aba(peer, data, q4, qd4, held)
            q_now = q_now + step / 6 * (qd_now + 2 * qd2 + 2 * qd3 + qd4)
            qd_now = qd_now + step / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
        return q_now
    seconds, _ = best_of(2, loop)
    log("Pinocchio " + pin.__version__ + ": " + ", ".join(f"{name} {us:.2f} us" for name, us in single_us.items())
        + f"; the same control loop {seconds:.2f} s")
    return {"version": pin.__version__, "single_call_us": single_us, "control_loop_s": seconds}


# --- growth with the number of joints -------------------------------------------------------------

GROWTH_LEVELS = ("canonical", "none", "readable", "trigsimp", "naive")


def growth_chain(n: int, seed: int = 2026) -> Robot:
    """The first n links of one random 10-link chain (so that each n adds a link to the last).

    Parameters
    ----------
    n : int
        The number of joints (1..10).
    seed : int
        The chain's random seed.

    Returns
    -------
    Robot

    Examples
    --------
    >>> growth_chain(3).dof, growth_chain(3).links[0] == growth_chain(5).links[0]
    (3, True)
    """
    chain = random_chain(max(n, 10), seed=seed)
    return chain.first_links(n, name=f"random chain, first {n} links (seed {seed})")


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

    Chains are :func:`growth_chain` (dense: every length non-zero, full inertias) and the two IRB
    140 models (n = 6). Each measurement runs in a child process
    (:func:`irb140.study.measure.measured`) for at most ``cap_s`` seconds and at most its share of
    what is left of ``budget``; a level that did not finish at some n, or whose last growth factor
    predicts more than 1.5 times the time it could have, is not tried for larger n (recorded in the
    budget's ``skipped``). Also records the size of the generated tau program for every n, and
    fits of the growth (:func:`irb140.study.performance.fit_growth`).

    Parameters
    ----------
    budget : Budget
        What is left of the run's time.
    max_n : int
        The largest chain.
    levels : sequence of str
        The levels measured.
    cap_s : float
        The most one measurement may take (s).
    log : callable
        Where progress lines go (default ``print``).

    Returns
    -------
    dict

    Examples
    --------
    Not run here (minutes)::

        growth = bench_growth(Budget(120.0), max_n=6, levels=("canonical",))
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
    yield {"regressor_s": time.perf_counter() - start, "regressor_shape": list(Y.shape)}
    start = time.perf_counter()
    base = base_parameter_count(robot)
    yield {"base_parameters": base, "base_parameters_s": time.perf_counter() - start}


def bench_symbolic(budget: Budget, cap_s: float = 90.0, log=print) -> dict:
    """The canonical model of the IRB 140 with symbolic inertial parameters (and lengths), its check
    against the numeric model, and the regressor (target: under 10 s for the model).

    Parameters
    ----------
    budget : Budget
        What is left of the run's time.
    cap_s : float
        The most one measurement may take (s).
    log : callable
        Where progress lines go (default ``print``).

    Returns
    -------
    dict

    Examples
    --------
    Not run here (tens of seconds)::

        symbolic = bench_symbolic(Budget(120.0))
    """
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


SPIN_SECONDS = (0.001, 0.01, 0.1)
SPIN_TASKS = 24


def bench_crossover(budget: Budget, engines: int = 2, log=print) -> dict:
    """What a parallel derivation costs beyond its work, per method, measured on this machine.

    For parfor (Algorithm 3) and MPI (Algorithm 2, dynamic schedule) on ``engines`` engines:
    the cluster's start and stop, the canonical IRB 140 derivation (153 tiny "entries" tasks and
    8 "columns" tasks) against the same tasks run sequentially, and, for parfor, synthetic tasks
    of 1, 10 and 100 ms (:func:`irb140.study.measure.spin`).

    Parameters
    ----------
    budget : Budget
        What is left of the run's time.
    engines : int
        Engines per cluster.
    log : callable
        Where progress lines go (default ``print``).

    Returns
    -------
    dict
        Per method, the measured costs, ``overhead_per_task_s`` of real derivation tasks (used by
        :func:`irb140.study.performance.crossover_analysis`) and, for parfor, ``dispatch_overhead_per_task_s`` of bare messages.

    Examples
    --------
    Not run here (it starts clusters)::

        crossover = bench_crossover(Budget(300.0), engines=2)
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


# --- everything, within a budget ------------------------------------------------------------------

def _trigsimp_task_times(budget: Budget, folders: list[Path], log) -> dict | None:
    """The trigsimp IRB 140 (datasheet, entries) task times: measured if the budget allows, else
    those stored by ``bench parallel`` in ``bench_parallel.json`` or by ``bench derive`` in
    ``bench_derive.json``, in the first of ``folders`` that has them (the source is recorded)."""
    if budget.remaining() > TRIGSIMP_TASKS_S:
        robot = datasheet()
        start = time.perf_counter()
        results = run_sequential(robot, task_list(robot.dof, "entries"), "trigsimp")
        work = time.perf_counter() - start
        assembling = time.perf_counter()
        assemble(robot, results, "trigsimp", "sequential")
        return {"source": "measured in this run", "task_seconds": sorted((r.seconds for r in results), reverse=True),
                "serial_s": time.perf_counter() - assembling, "work_s": work}
    for folder in folders:
        stored = folder / "bench_parallel.json"
        with contextlib.suppress(OSError, ValueError, KeyError):
            entries = json.loads(stored.read_text())["sequential"]["entries"]
            return {"source": f"{stored} (bench parallel, {entries['tasks']} tasks)",
                    "task_seconds": entries["task_seconds"],
                    "serial_s": max(0.0, entries["seconds"] - entries["work_s"]), "work_s": entries["work_s"]}
        derived = folder / "bench_derive.json"
        with contextlib.suppress(OSError, ValueError, KeyError):
            entry = json.loads(derived.read_text())["models"][datasheet().name]["trigsimp"]
            return {"source": f"{derived} (bench derive, {len(entry['task_seconds'])} tasks)",
                    "task_seconds": entry["task_seconds"], "serial_s": entry["serial_s"], "work_s": entry["work_s"]}
    budget.skip("trigsimp task times", f"needs about {TRIGSIMP_TASKS_S:.0f} s and none of "
                f"{', '.join(map(str, folders))} has them stored", log)
    return None


TRIGSIMP_TASKS_S = 240.0  # the trigsimp IRB 140, entry by entry, takes about 190 s here


STAGES = ("derive", "numeric", "symbolic", "growth", "parallel")


def bench_all(out_dir: str | Path, budget_s: float = 600.0, max_n: int = 10, engines: int = 2,
              filename: str = "bench.json", stages: tuple[str, ...] = STAGES, log=print,
              stored_dir: str | Path | None = None) -> dict:
    """The performance study of lesson 08, within ``budget_s`` seconds of wall time (``bench all``).

    Stages, in order, each skipped (and recorded in ``skipped`` with the reason) when the budget
    left is too small: the IRB 140 derivation levels (:func:`bench_derive`; its trigsimp and naive
    routes only in runs of an hour or more), the numeric backends, symbolic parameters, growth with
    n = 2..``max_n``, and when parallel pays (:func:`bench_crossover`, then
    :func:`irb140.study.performance.crossover_analysis`).

    Parameters
    ----------
    out_dir : path
        Where ``filename`` (checked by :func:`irb140.study.report.check_report`) and the plots
        ``<stem>_growth.png`` and ``<stem>_crossover.png`` are written.
    budget_s : float
        The wall time allowed (s).
    max_n : int
        The largest chain of the growth stage.
    engines : int
        Engines of the crossover stage.
    filename : str
        The report's name.
    stages : tuple of str
        Some of ``STAGES`` (the others are recorded as skipped, "not asked for").
    log : callable
        Where progress lines go (default ``print``).
    stored_dir : path, optional
        Where task times this run has no time to measure are read from, after ``out_dir``.

    Returns
    -------
    dict
        The report.

    Examples
    --------
    Not run here (it takes minutes); from the shell::

        python -m irb140 bench all --budget 600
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
        folders = [out] + ([Path(stored_dir)] if stored_dir is not None else [])
        slow = _trigsimp_task_times(budget, folders, log) if crossover["methods"] else None
        columns = crossover["sequential"]["columns"]
        measured_walls = {method: run["wall_s"] for method, entry in crossover["methods"].items()
                          for run in entry["runs"] if run["granularity"] == "columns"}
        readable = min((run_sequential(datasheet(), task_list(6, "columns"), "readable") for _ in range(2)),
                       key=lambda run: sum(r.seconds for r in run))  # best of two, as for canonical
        works = {"canonical IRB 140": {"work_s": columns["work_s"], "task_seconds": columns["task_seconds"],
                                       "measured_wall_s": measured_walls},
                 "readable IRB 140": {"work_s": sum(r.seconds for r in readable),
                                      "task_seconds": sorted((r.seconds for r in readable), reverse=True)}}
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


__all__ = [
    "STAGES", "bench_all", "bench_crossover", "bench_derive", "bench_growth", "bench_numeric", "bench_parallel",
    "bench_model_use", "bench_pinocchio", "bench_symbolic", "growth_chain", "naive_m11",
]
