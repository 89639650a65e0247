"""The benchmark reports: their schema and loading, the tables and figures drawn from them, and
the helpers that lessons and the README use to show stored results.

``python -m irb140 bench ...`` (:mod:`irb140.study.bench`) writes ``results/bench.json`` (the study of
lesson 08, checked by :func:`check_report`), ``bench_derive.json`` and ``bench_parallel.json``.
Everything that reads them lives here, so that a lesson prints a table with one call instead of
walking the JSON, and the README's figures come from :func:`measured_markdown`.
"""

from __future__ import annotations

import json
from pathlib import Path

BENCH_SCHEMA_VERSION = 2  # 2: the flint core; "readable" is the sum-of-angles level, "trigsimp" the paper's


SECTIONS = {  # what each section of bench.json holds (checked by load_report)
    "derive": ("machine", "models"),
    "numeric": ("backends", "samples"),
    "symbolic": ("models", "targets"),
    "growth": ("levels", "fits", "rnea_program_ops", "irb140", "cap_s"),
    "parallel": ("crossover", "analysis", "trigsimp_tasks"),
}



def stored_results(name: str = "") -> Path:
    """The study stored with the lessons, ``results/`` beside the package in the repository.

    The same folder whichever folder a lesson runs in (the lessons, a student's lab copy, a graded
    course's folders).

    Parameters
    ----------
    name : str
        A file in it (default: the folder itself).

    Returns
    -------
    pathlib.Path

    Examples
    --------
    >>> stored_results("bench.json").name, stored_results().name
    ('bench.json', 'results')
    """
    return Path(__file__).resolve().parents[2] / "results" / name


class ReportError(ValueError):
    """A stored result file that is damaged or of another shape.

    A ``ValueError`` whose message names the file or field and the command that writes it afresh.

    Examples
    --------
    >>> check_report({})
    Traceback (most recent call last):
    ...
    irb140.study.report.ReportError: bench report: schema is None, this version of irb140 reads 2; rerun `python -m irb140 bench all` to write it afresh
    """


def check_report(report: dict, require: tuple[str, ...] = ()) -> dict:
    """Check that a report has the shape ``bench_all`` writes.

    Parameters
    ----------
    report : dict
        The report.
    require : tuple of str
        Sections that must be present.

    Returns
    -------
    dict
        ``report`` itself.

    Raises
    ------
    ReportError
        Naming the first field that is missing or wrong, and the command that rewrites it.

    Examples
    --------
    >>> report = json.loads(stored_results("bench.json").read_text())
    >>> check_report(report, require=("numeric",))["schema"]
    2
    """
    fix = "rerun `python -m irb140 bench all` to write it afresh"

    def need(condition, field_name, what):
        if not condition:
            raise ReportError(f"bench report: {field_name} {what}; {fix}")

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
    """Read and check a ``bench.json`` (:func:`check_report`).

    Parameters
    ----------
    path : path
        The file.
    require : tuple of str
        Sections that must be present.

    Returns
    -------
    dict

    Raises
    ------
    ReportError
        If it is absent or damaged, naming the command that writes it.

    Examples
    --------
    >>> load_report(stored_results("bench.json"))["schema"]
    2
    """
    path = Path(path)
    try:
        report = json.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no benchmark results; run `python -m irb140 bench all`") from None
    except (ValueError, UnicodeDecodeError) as error:
        raise ReportError(f"{path}: not valid JSON ({error}); rerun `python -m irb140 bench all`") from None
    return check_report(report, require)



def summary_table(report: dict) -> str:
    """The headline numbers of a ``bench_all`` report as a text table, each beside its target.

    Parameters
    ----------
    report : dict
        A ``bench all`` report.

    Returns
    -------
    str
        A text table for the terminal and the lessons.

    Examples
    --------
    >>> report = load_report(stored_results("bench.json"))
    >>> summary_table(report).split("|")[0].strip()
    'measurement'
    """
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
    """The README's table of measured figures, printed from the stored results.

    From ``bench.json``, ``bench_derive.json``, ``bench_parallel.json`` and, where it is stored,
    ``bench_numeric.json`` (whose numeric figures then replace ``bench.json``'s), so that the two
    cannot drift apart: ``python -m irb140 bench report`` prints it; a test compares it with the README.

    Parameters
    ----------
    results : path
        The folder of stored results.

    Returns
    -------
    str
        Markdown.

    Examples
    --------
    >>> measured_markdown(stored_results()).splitlines()[0]
    '| what | target | measured |'
    """
    results = Path(results)
    report = load_report(results / "bench.json")
    slow = load_stored(results / "bench_derive.json", "bench derive")
    runs = load_stored(results / "bench_parallel.json", "bench parallel")
    source = "`bench all`"  # where the numeric figures come from, named in their rows
    if (results / "bench_numeric.json").exists():  # the dedicated run, with the calls a controller makes
        report = {**report, "numeric": load_stored(results / "bench_numeric.json", "bench numeric")}
        source = "`bench numeric`"
    try:
        return _measured_rows(report, slow, runs, source)
    except (KeyError, TypeError, AttributeError, IndexError, ValueError) as error:
        raise ReportError(f"{results}: the stored results lack what the table needs ({type(error).__name__}: "
                          f"{str(error)[:120]}); rerun the benchmark that writes them") from None


def _model_use_rows(use: dict | None) -> list[tuple[str, str, str]]:
    """The rows of ``bench numeric``'s "use" section: one-state calls and the control loop, each
    beside Pinocchio's where that ran in the same run."""
    if not use:
        return []
    ours, peer = use["single_call_us"], use.get("pinocchio", {})
    theirs = peer.get("single_call_us", {})
    calls = [("τ", "tau", "rnea"), ("M", "M", "crba"), ("q̈ (`accel`)", "accel", "aba"),
             ("G", "G", "computeGeneralizedGravity"), ("C q̇", "Cqd", "nonLinearEffects")]
    measured = ", ".join(f"{label} {ours[name]:.2f} µs" + (f" ({other} {theirs[other]:.2f})" if other in theirs else "")
                         for label, name, other in calls if name in ours)
    rows = [(f"one state, C backend ({use.get('one_state_route', 'ctypes')}): τ, M, q̈, G, C q̇"
             + ("; Pinocchio " + peer["version"] + " in the same run" if peer else ""),
             "≤ Pinocchio's rnea, crba, aba", measured),
            ("`model.numeric(\"c\")` again; in a new process, cache warm", "≤ 20 ms; ≤ 200 ms",
             f"{use['second_numeric_ms']:.3f} ms; " + (f"{use['new_process_numeric_ms']:.0f} ms"
                                                      if "new_process_numeric_ms" in use else "not measured"))]
    loop = f"{use['control_loop_s']:.2f} s" + (f" (Pinocchio {peer['control_loop_s']:.2f} s)" if peer else "")
    rows.append(("10 s of the demo under computed torque at 1 kHz (RK4, law in Python)", "≤ 0.5 s, ≤ Pinocchio's",
                 loop))
    return rows


def _first_function_rows(arms: dict | None) -> list[tuple[str, str, str]]:
    """The rows of ``bench numeric``'s time to the first fast function: per arm, from an empty cache in
    new processes, then loaded back in another."""
    rows = []
    for name, entry in (arms or {}).items():
        first, again, goals = entry["first"], entry["again"], entry["goals_s"]
        goal = "; ".join(f"{what} ≤ {goals[key]:g} s" for what, key in (("NumPy", "numpy"), ("C", "c_first"))
                         if key in goals) or "report"
        rows.append((f"first fast function, {name} ({first['dof']} joints, {first['operations']:,} operations), "
                     "new process, empty cache: derive; NumPy; first C compile", goal,
                     f"{first['model_s']:.2f} s; {first['numpy_s']:.2f} s; {first['c_s']:.1f} s"))
        rows.append((f"{name} again, another new process: load the model; open the C library; NumPy",
                     "load faster than derive", f"{again['model_s']:.2f} s; {again['c_s']:.2f} s; {again['numpy_s']:.2f} s"))
        if "readable" in entry:
            readable = entry["readable"]
            rows.append((f"{name}, `simplify=\"readable\"`: derive (new process); load it back (another)",
                         f"≤ {goals['readable']:g} s; ≤ {goals['readable_load']:g} s",
                         f"{readable['first']['model_s']:.1f} s; {readable['again']['model_s']:.2f} s"))
    return rows


def _measured_rows(report: dict, slow: dict, runs: dict, source: str) -> str:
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
                         f"{base.get('rank', '?')} base parameters"
                         + (f" in {entry['base_parameters_s']:.2f} s" if "base_parameters_s" in entry else "")))
    backends = report.get("numeric", {}).get("backends", {})
    for backend, target in (("numpy", "≥ 0.5 M samples/s"), ("c", "≥ 30 M samples/s")):
        if backend in backends:
            entry = backends[backend]
            rows.append((f"{backend} backend, τ over 10⁶ samples ({source}; both cores for C); one call", target,
                         f"{entry['samples_per_s'] / 1e6:.1f} M samples/s; {entry['single_call_us']:.1f} µs"))
    loop = report.get("numeric", {}).get("python_loop_rnea")
    if loop:
        rows.append((f"Python loop over the numeric RNEA ({source})", "report",
                     f"{loop['samples_per_s']:,.0f} samples/s"))
    rows.extend(_model_use_rows(report.get("numeric", {}).get("use")))
    rows.extend(_first_function_rows(report.get("numeric", {}).get("first_function")))
    growth = report.get("growth", {})
    for level, fits in growth.get("fits", {}).items():
        fit = fits.get("seconds") if isinstance(fits, dict) and "seconds" in fits else None
        finished = [e["n"] for e in growth["levels"].get(level, []) if "seconds" in e]
        if fit and fit.get("better") == "exponential" and finished:
            largest = max(finished)
            seconds = next(e["seconds"] for e in growth["levels"][level] if e["n"] == largest)
            rows.append((f"growth, dense chains: {level}", "report",
                         f"time ≈ {fit['exponential']['base']:.1f}ⁿ; n ≤ {largest} ({seconds:.1f} s at n = {largest})"))
    best = best_speedups(runs)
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



# --- stored results, as lessons show them ---------------------------------------------------------

def load_stored(path: str | Path, command: str) -> dict:
    """Read a stored result file (``bench_derive.json``, ``bench_parallel.json``).

    Parameters
    ----------
    path : path
        The file.
    command : str
        The ``python -m irb140 bench ...`` that writes it, named in the error.

    Returns
    -------
    dict

    Raises
    ------
    ReportError
        If it is absent or damaged.

    Examples
    --------
    >>> runs = load_stored(stored_results("bench_parallel.json"), "python -m irb140 bench parallel")
    >>> "runs" in runs
    True
    """
    path = Path(path)
    try:
        stored = json.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no stored results; run `python -m irb140 {command}`") from None
    except (ValueError, UnicodeDecodeError) as error:
        raise ReportError(f"{path}: not valid JSON ({error}); rerun `python -m irb140 {command}`") from None
    if not isinstance(stored, dict):
        raise ReportError(f"{path}: not a JSON object; rerun `python -m irb140 {command}`")
    return stored


def levels_table(derive_report: dict) -> str:
    """Per IRB 140 model, the time and size of each simplification level (``bench_derive.json``).

    Parameters
    ----------
    derive_report : dict
        ``bench_derive.json``.

    Returns
    -------
    str
        A text table for the terminal and the lessons.

    Examples
    --------
    >>> levels = load_stored(stored_results("bench_derive.json"), "python -m irb140 bench derive")
    >>> levels_table(levels).startswith("measured on")
    True
    """
    machine = derive_report["machine"]
    lines = [f"measured on {machine['processor']} with {machine['cpus']} CPUs"]
    for name, entry in derive_report["models"].items():
        lines += ["", name,
                  f"  none       {entry['none']['seconds']:7.2f} s, tree of {entry['none']['tree_ops']} operations",
                  f"  canonical  {entry['canonical']['seconds']:7.2f} s, {entry['canonical']['terms']} terms"]
        if "readable" in entry:
            lines.append(f"  readable   {entry['readable']['seconds']:7.2f} s, {entry['readable']['ops']} operations")
        if "trigsimp" in entry:
            lines.append(f"  trigsimp   {entry['trigsimp']['seconds']:7.1f} s, {entry['trigsimp']['ops']} operations")
        naive = entry.get("naive_trigsimp_M11", {})
        if naive:
            lines.append("  naive M11  " + (f"{naive['seconds']:.1f} s" if naive["finished"] else naive["note"]))
    return "\n".join(lines)


def parallel_runs_table(parallel_report: dict, method: str | None = None) -> str:
    """The runs of ``bench parallel`` (all, or one method) beside the sequential baselines, each run's
    speedup beside the critical-path bound of its own task times where it recorded them.

    The bound W/t_max holds for the run whose task times it is computed from
    (:func:`irb140.study.performance.own_bound`): its W/wall is at most min(P, W/t_max), and its
    speedup S/wall over the sequential run (S) at most S/max(W/P, t_max). Computed from the
    sequential run's task times it is a prediction for another run, which holds only as far as
    every task takes as long there: a run that ended before the sequential run's largest task is
    marked, with what that says about its own largest task.

    Parameters
    ----------
    parallel_report : dict
        ``bench_parallel.json``.
    method : str, optional
        Only this method's runs.

    Returns
    -------
    str
        A text table for the terminal and the lessons.

    Examples
    --------
    >>> runs = load_stored(stored_results("bench_parallel.json"), "python -m irb140 bench parallel")
    >>> parallel_runs_table(runs, "mpi").splitlines()[0].startswith("trigsimp model")
    True
    """
    lines = [f"{parallel_report['simplify']} model of the {parallel_report['robot']}"]
    sequential = parallel_report["sequential"]
    for name, entry in sequential.items():
        lines.append(f"sequential ({name}): {entry['seconds']:.0f} s, {entry['tasks']} tasks, largest "
                     f"{entry['critical_path_s']:.1f} s: W/t_max = {entry['bound_on_speedup']:.2f}x for these "
                     f"task times")
    marked, unrecorded = [], 0
    for run in parallel_report["runs"]:
        if method is not None and run["method"] != method:
            continue
        line = (f"{run['method']:6s} x{run['engines']} {run['granularity']:7s} {run['schedule'] or '':8s} "
                f"{run['wall_s']:6.1f} s  speedup {run['speedup']:.2f}  efficiency {run['efficiency']:.2f}  "
                f"(with cluster start and stop {run['speedup_with_cluster']:.2f})")
        if "least_wall_s" in run:  # the run's own task times, as its engines measured them
            baseline = sequential[run["granularity"]]["seconds"]  # the run's speedup is against it
            line += (f"  own tasks: W/wall {run['work_s'] / run['wall_s']:.2f} <= min(P, W/t_max) "
                     f"{run['work_s'] / run['least_wall_s']:.2f}; speedup <= S/max(W/P, t_max) "
                     f"{baseline / run['least_wall_s']:.2f}")
        else:
            unrecorded += 1
            largest = sequential.get(run["granularity"], {}).get("critical_path_s", 0.0)
            if run["wall_s"] < largest:
                marked.append((run, largest))
                line += "  *"
        lines.append(line)
    if unrecorded:
        lines.append(f"{unrecorded} run(s) without their own task times (stored before bench parallel recorded "
                     f"them): no bound from the same run; the sequential run's W/t_max predicts theirs only if "
                     f"every task takes as long on an engine as it took there")
    for run, largest in marked:
        lines.append(f"* {run['method']} x{run['engines']} {run['granularity']} ended after {run['wall_s']:.1f} s, "
                     f"before the {largest:.1f} s its largest task took in the sequential run: on its engine that "
                     f"task took at most {run['wall_s']:.1f} s, {1 - run['wall_s'] / largest:.0%} less: the "
                     f"prediction's assumption failed for this run (a bound from its own task times cannot be beaten)")
    return "\n".join(lines)


def best_speedups(parallel_report: dict, granularity: str = "entries") -> dict:
    """The best measured speedup of each method in ``bench parallel``.

    Parameters
    ----------
    parallel_report : dict
        ``bench_parallel.json``.
    granularity : {"entries", "columns"}
        Which task split.

    Returns
    -------
    dict
        Method -> speedup.

    Examples
    --------
    >>> runs = load_stored(stored_results("bench_parallel.json"), "python -m irb140 bench parallel")
    >>> sorted(best_speedups(runs))
    ['mpi', 'parfor']
    """
    best: dict = {}
    for run in parallel_report["runs"]:
        if run["granularity"] == granularity:
            best[run["method"]] = max(best.get(run["method"], 0.0), run["speedup"])
    return best


def derive_table(report: dict, derive_report: dict | None = None) -> str:
    """The IRB 140 levels of ``bench.json`` in one table, and the paper's trigsimp route against the canonical time.

    Parameters
    ----------
    report : dict
        A ``bench all`` report.
    derive_report : dict, optional
        ``bench_derive.json``, for the trigsimp route.

    Returns
    -------
    str
        A text table for the terminal and the lessons.

    Examples
    --------
    >>> report = load_report(stored_results("bench.json"))
    >>> derive_table(report).split()[:3]
    ['model', 'canonical', 'terms']
    """
    lines = [f"{'model':32s} {'canonical':>10s} {'terms':>6s} {'readable':>9s} {'none':>8s} {'tree ops':>9s} "
             f"{'tau ops':>8s}"]
    models = report["derive"]["models"]
    for name, entry in models.items():
        lines.append(f"{name:32s} {entry['canonical']['seconds']:9.2f}s {entry['canonical']['terms']:6d} "
                     f"{entry['readable']['seconds']:8.2f}s {entry['none']['seconds']:7.2f}s "
                     f"{entry['none']['tree_ops']:9d} {entry['generated_ops_after_cse']['tau']:8d}")
    for name, entry in (derive_report or {}).get("models", {}).items():
        if "trigsimp" not in entry or name not in models:
            continue
        seconds = entry["trigsimp"]["seconds"]
        lines.append(f"{name}: trigsimp {seconds:.0f} s = {seconds / models[name]['canonical']['seconds']:.0f} x "
                     f"canonical, {seconds / models[name]['readable']['seconds']:.0f} x readable")
        naive = entry.get("naive_trigsimp_M11")
        if naive:
            lines.append("  naive route, M11 alone: " + (f"{naive['seconds']:.0f} s" if naive["finished"]
                                                         else f"over {naive['budget_s']:.0f} s (stopped)"))
    return "\n".join(lines)


def crossover_table(report: dict, tasks: int = 153, engines=(2, 16)) -> str:
    """What each method's cluster costs, its runs, and the work above which it pays.

    Parameters
    ----------
    report : dict
        A ``bench all`` report.
    tasks : int
        The task count the break-even work is given for.
    engines : sequence of int
        The engine counts shown.

    Returns
    -------
    str
        A text table for the terminal and the lessons.

    Examples
    --------
    >>> report = load_report(stored_results("bench.json"))
    >>> crossover_table(report).startswith("parfor: cluster start")
    True
    """
    crossover, analysis = report["parallel"]["crossover"], report["parallel"]["analysis"]
    lines = []
    for method, entry in crossover["methods"].items():
        lines.append(f"{method:6s}: cluster start {entry['cluster_start_s']:.1f} s + stop {entry['cluster_stop_s']:.1f} s, "
                     f"{entry['overhead_per_task_s'] * 1000:.1f} ms per task")
        for run in entry["runs"]:
            lines.append(f"        {run['work']:18s} {run['granularity']:9s} {run['tasks']:4d} tasks: work "
                         f"{run['work_s']:7.3f} s, wall on {crossover['engines']} engines {run['wall_s']:6.3f} s")
    lines.append("")
    for row in analysis["break_even_work_s"]:
        if row["engines"] in engines and row["tasks"] == tasks:
            lines.append(f"{row['method']:6s} x{row['engines']:<2d} {tasks} tasks: pays above {row['cold_cluster_s']:6.1f} s "
                         f"of work (cluster started for it), {row['warm_cluster_s']:5.2f} s (cluster already running)")
    return "\n".join(lines)


def extrapolation_table(report: dict, method: str = "parfor") -> str:
    """Predicted wall time and speedup of the trigsimp derivation on more engines, with the bounds
    (Amdahl's, and the critical path: the work divided by the largest task), and, for an engine
    count where the same tasks were run in parallel, that run beside the prediction.

    Parameters
    ----------
    report : dict
        A ``bench all`` report, or :func:`irb140.study.stored.stored_study` (whose task times carry
        the runs of ``bench_parallel.json``).
    method : str
        The method extrapolated (``"parfor"`` with the cluster's start and stop, ``"parfor, running
        cluster"`` without).

    Returns
    -------
    str
        A text table for the terminal and the lessons.

    Examples
    --------
    >>> report = load_report(stored_results("bench.json"))
    >>> "critical-path bound" in extrapolation_table(report)
    True
    """
    tasks = report["parallel"]["trigsimp_tasks"]
    rows = report["parallel"]["analysis"]["extrapolation"][method]
    name = method.split(",")[0]
    running = method != name
    # a measured run of the same tasks decides where there is one (with its cluster's start, or without)
    measured = {run["engines"]: run["wall_s"] if running else run["wall_with_cluster_s"]
                for run in tasks.get("runs", []) if run["method"] == name}
    work, largest = float(sum(tasks["task_seconds"])), max(tasks["task_seconds"])
    sequential = tasks.get("seconds", work)
    header = " engines  predicted wall  speedup  Amdahl bound  largest-task limit (with start, stop, serial part)"
    lines = [f"trigsimp task times from {tasks['source']}: {len(tasks['task_seconds'])} tasks, "
             f"{tasks['work_s']:.0f} s of work, largest {largest:.1f} s",
             f"critical-path bound W/t_max = {work / largest:.2f}x (the tasks alone, however many engines)",
             f"{name}, {'cluster already running' if running else 'cluster started and stopped for the run'}",
             header + ("  measured wall  speedup" if measured else "")]
    for row in rows:
        line = (f"{row['engines']:8d} {row['wall_s']:13.1f}s {row['speedup']:8.2f} {row['amdahl_bound']:12.2f} "
                f"{row['critical_path_bound']:14.2f}")
        if row["engines"] in measured:
            wall = measured[row["engines"]]
            line = f"{line:{len(header)}s}  {wall:12.1f}s {sequential / wall:8.2f}"
        lines.append(line)
    return "\n".join(lines)


def engines_for_speedup(report: dict, speedup: float, method: str = "parfor, running cluster") -> int | None:
    """The fewest engines for which the extrapolation reaches a speedup.

    Parameters
    ----------
    report : dict
        A ``bench all`` report.
    speedup : float
        The speedup wanted.
    method : str
        The extrapolation's method.

    Returns
    -------
    int or None
        None if no engine count reaches it.

    Examples
    --------
    >>> report = load_report(stored_results("bench.json"))
    >>> engines_for_speedup(report, 1000.0) is None
    True
    """
    rows = report["parallel"]["analysis"]["extrapolation"][method]
    return next((row["engines"] for row in rows if row["speedup"] >= speedup), None)


def numeric_table(numeric: dict) -> str:
    """Samples per second of each numeric backend, and the Python loop beside them.

    Parameters
    ----------
    numeric : dict
        ``bench_numeric.json`` (what :func:`irb140.study.stored.stored_numeric` reads, the figures
        the lessons and the README quote), or the ``numeric`` section of a ``bench all`` report.

    Returns
    -------
    str
        A text table for the terminal and the lessons.

    Examples
    --------
    >>> numeric = load_stored(stored_results("bench_numeric.json"), "bench numeric")
    >>> numeric_table(numeric).split(":")[0]
    'numpy'
    """
    lines = [f"{backend:5s}: {entry['samples_per_s'] / 1e6:5.1f} M samples/s, one call {entry['single_call_us']:.1f} us"
             for backend, entry in numeric["backends"].items()]
    lines.append(f"Python loop over the numeric RNEA: {numeric['python_loop_rnea']['samples_per_s']:,.0f} samples/s")
    return "\n".join(lines)


# --- figures --------------------------------------------------------------------------------------

def plot_parallel(report: dict, path: Path | None = None):
    """Speedup against engines for each method, with the ideal line and the critical-path bound.

    Parameters
    ----------
    report : dict
        ``bench_parallel.json``.
    path : path, optional
        Also write the figure there (PNG).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> runs = load_stored(stored_results("bench_parallel.json"), "python -m irb140 bench parallel")
    >>> figure = plot_parallel(runs)
    >>> figure.axes[0].get_ylabel()
    'speedup over sequential (cluster start excluded)'
    >>> plt.close(figure)
    """
    import matplotlib
    if path is not None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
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
    top = max(max(counts) + 0.5, 2.5)
    if bound <= top:  # a bound far above the plotted speedups would be a line nobody sees
        ax.axhline(bound, color="grey", lw=1, ls=":", label=f"critical-path bound W/t_max ({bound:.2f}x)")
    else:
        ax.plot([], [], " ", label=f"critical-path bound W/t_max: {bound:.1f}x, above this plot")
    ax.set_xlabel("engines (MPI: worker ranks)")
    ax.set_ylabel("speedup over sequential (cluster start excluded)")
    ax.set_title(f"Parallel derivation, {report['simplify']} level, {report['robot']}")
    ax.set_ylim(0, top)
    ax.set_xticks(counts)
    ax.legend(fontsize=8)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig



def plot_growth(growth: dict, path: Path | None = None):
    """Derivation time and expression size against n on log axes, with the better growth fit drawn.

    Parameters
    ----------
    growth : dict
        The report's ``growth``.
    path : path, optional
        Also write the figure there (PNG).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> report = load_report(stored_results("bench.json"))
    >>> figure = plot_growth(report["growth"])
    >>> figure.axes[0].get_yscale()
    'log'
    >>> plt.close(figure)
    """
    import matplotlib
    if path is not None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, (ax_time, ax_size) = plt.subplots(1, 2, figsize=(13, 5))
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
        ax.legend(fontsize=8)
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



def plot_crossover(crossover: dict, analysis: dict, path: Path | None = None):
    """Left: the total work above which parallel pays, against engines. Right: extrapolated speedup.

    Each method has its own marker and dash (parfor: filled circles, solid; MPI: open squares,
    dashed), so that curves which coincide (the two methods cost nearly the same per task) both show.

    Parameters
    ----------
    crossover : dict
        The report's ``parallel["crossover"]``.
    analysis : dict
        The report's ``parallel["analysis"]``.
    path : path, optional
        Also write the figure there (PNG).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> report = load_report(stored_results("bench.json"))
    >>> figure = plot_crossover(report["parallel"]["crossover"], report["parallel"]["analysis"])
    >>> len(figure.axes)
    2
    >>> plt.close(figure)
    """
    import matplotlib
    if path is not None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_even, ax_speed) = plt.subplots(1, 2, figsize=(13, 6.6))
    # parfor and MPI cost nearly the same per task, so their curves coincide: each method keeps its own
    # marker and dash (filled circles on solid lines, open squares on dashed ones) so both stay visible
    method_style = {"parfor": {"marker": "o", "ls": "-", "lw": 2.0, "ms": 5},
                    "mpi": {"marker": "s", "ls": "--", "lw": 1.3, "ms": 9, "mfc": "none"}}
    for tasks, running, color in ((153, False, "tab:blue"), (153, True, "tab:cyan"), (8, False, "tab:purple")):
        for method, style in method_style.items():
            rows = [r for r in analysis["break_even_work_s"] if r["method"] == method and r["tasks"] == tasks]
            if rows:
                state = "running cluster" if running else "cluster started for it"
                ax_even.plot([r["engines"] for r in rows], [r["warm_cluster_s" if running else "cold_cluster_s"]
                                                            for r in rows], color=color, **style,
                             label=f"{method}, {tasks} tasks, {state}")
    for (name, work), color in zip(analysis["works"].items(), ("tab:green", "tab:red", "tab:brown")):
        ax_even.axhline(work["work_s"], color=color, lw=1, ls="-.", label=f"{name}: {work['work_s']:.3g} s of work")
    ax_even.set_yscale("log")
    ax_even.set_xlabel("engines")
    ax_even.set_ylabel("break-even sequential work (s)")
    ax_even.set_title("Parallel pays above the curve (work shared evenly)")
    ax_even.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2)  # below: clear of the curves
    bounds = []
    for method, rows in analysis["extrapolation"].items():
        running = "running" in method
        ax_speed.plot([r["engines"] for r in rows], [r["speedup"] for r in rows],
                      color="tab:green" if running else "tab:blue", **method_style[method.split(",")[0]],
                      label=f"{method}" if running else f"{method}, cluster started for it")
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
    ax_speed.set_title("trigsimp IRB 140 (the paper's route), extrapolated")
    ax_speed.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2)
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


__all__ = [
    "BENCH_SCHEMA_VERSION", "ReportError", "stored_results", "best_speedups", "check_report", "crossover_table", "derive_table", "engines_for_speedup",
    "extrapolation_table", "levels_table", "load_report", "load_stored", "measured_markdown", "numeric_table",
    "parallel_runs_table", "plot_crossover", "plot_growth", "plot_parallel", "summary_table",
]
