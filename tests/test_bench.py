"""The benchmark runner: its time budget, its child-process measurements and the shape of what it
writes. (How fast things are is measured by the benchmarks themselves, never asserted here.)"""

import json
import time
from pathlib import Path

import pytest

from irb140.study.bench import bench_all
from irb140.study.measure import measured
from irb140.study.report import BENCH_SCHEMA_VERSION, check_report, load_report

RESULTS = Path(__file__).resolve().parents[1] / "results" / "bench.json"


def _sleepy(parts):
    for k in range(parts):
        yield {f"part{k}": k}
        time.sleep(0.4)


def _allocating(megabytes):
    block = bytearray(megabytes * 1024 * 1024)
    yield {"allocated": len(block)}


def _failing():
    yield {"started": True}
    raise RuntimeError("boom")


def test_measurement_cut_short_keeps_its_parts():
    result = measured(_sleepy, (10,), timeout_s=1.0)
    assert result["finished"] is False
    assert result["timed_out_after_s"] == 1.0
    assert result["part0"] == 0 and "part9" not in result
    assert measured(_sleepy, (1,), timeout_s=5.0)["finished"] is True


def test_measurement_reports_peak_memory_and_errors():
    assert measured(_allocating, (80,), timeout_s=10)["peak_memory_mb"] >= 70
    failed = measured(_failing, (), timeout_s=10)
    assert failed["started"] is True and "RuntimeError: boom" in failed["error"] and not failed["finished"]


def test_tiny_budget_stops_early_and_says_what_it_skipped(tmp_path):
    # what is skipped follows from each stage's estimate against the budget, not from this machine's
    # speed (a wall-clock bound here failed on a loaded machine): the verdict never times anything
    printed = []
    report = bench_all(tmp_path, budget_s=6, max_n=10, log=printed.append)
    skipped = {item["what"] for item in report["skipped"]}
    assert {"derive (IRB 140 levels)", "parallel crossover"} <= skipped
    assert any(what.startswith("growth") for what in skipped)
    assert all(item["reason"] for item in report["skipped"])
    summary = "\n".join(printed)
    assert "skipped parallel crossover" in summary
    # what did fit in the budget was measured: the smallest chain at the canonical level
    first = report["growth"]["levels"]["canonical"][0]
    assert first["n"] == 2 and first["seconds"] > 0 and first["terms"] > 0
    assert json.loads((tmp_path / "bench.json").read_text()) == report


def test_small_run_writes_a_report_of_the_documented_shape(tmp_path):
    # the budget only cuts a slow machine short; this one is generous so that a loaded machine still measures n = 4
    report = bench_all(tmp_path, budget_s=600, max_n=4, stages=("derive", "growth"), filename="small.json",
                       log=lambda _: None)
    loaded = load_report(tmp_path / "small.json", require=("derive", "growth"))
    assert loaded == report
    assert (tmp_path / "small_growth.png").stat().st_size > 10_000
    canonical = {e["n"]: e for e in report["growth"]["levels"]["canonical"]}
    assert sorted(canonical) == [2, 3, 4]
    terms = [canonical[n]["terms"] for n in (2, 3, 4)]
    assert terms == sorted(terms) and terms[0] < terms[-1]  # each n adds a link to the same chain
    assert report["derive"]["models"]["IRB 140 (paper, Table I)"]["generated_ops_after_cse"]["tau"] > 0


def test_damaged_or_stale_reports_get_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="bench all"):
        load_report(tmp_path / "absent.json")
    (tmp_path / "junk.json").write_text("{not json")
    with pytest.raises(ValueError, match="not valid JSON"):
        load_report(tmp_path / "junk.json")
    good = {"schema": BENCH_SCHEMA_VERSION, "machine": {}, "budget_s": 1, "seconds": 1, "skipped": []}
    check_report(good)
    with pytest.raises(ValueError, match="schema"):
        check_report(dict(good, schema=0))
    with pytest.raises(ValueError, match="growth.fits"):
        check_report(dict(good, growth={"levels": {}, "rnea_program_ops": [], "irb140": {}, "cap_s": 1}))
    with pytest.raises(ValueError, match="parallel is missing"):
        check_report(good, require=("parallel",))
    with pytest.raises(ValueError, match="stages"):
        bench_all(tmp_path, stages=("growth", "everything"))


def test_stored_results_are_complete():
    """The file lesson 08 reads has every section, so the lesson shows measured numbers."""
    report = load_report(RESULTS, require=("derive", "numeric", "symbolic", "growth", "parallel"))
    assert report["budget_s"] >= 600
    assert report["parallel"]["analysis"]["extrapolation"]


def test_the_model_use_benchmark_reports_every_call_and_a_loop_that_tracks(irb140_models):
    from irb140.study.bench import bench_model_use
    from irb140.study.report import _model_use_rows
    entry = bench_model_use(irb140_models["datasheet"], log=lambda line: None)
    assert set(entry["single_call_us"]) == {"tau", "M", "G", "Cqd", "accel"}
    assert all(0 < us < 1e4 for us in entry["single_call_us"].values())
    assert entry["control_loop_rms_error_rad"] < 1e-4  # the model is the plant: only the hold's lag is left
    assert 0 < entry["new_process_numeric_ms"] < 60_000
    call_row, numeric_row, loop_row = _model_use_rows(entry)
    assert call_row[2].startswith("τ ") and numeric_row[2].endswith(" ms")
    assert loop_row[2].split(" s")[0] == f"{entry['control_loop_s']:.2f}"


def test_every_quoted_study_figure_is_read_from_its_one_file():
    """Lessons 04, 06 and 08 and the README quote the trigsimp task times and the numeric figures from
    bench_parallel.json and bench_numeric.json, never from the copies bench.json also holds."""
    from irb140.exercises import stored_task_seconds
    from irb140.study.report import extrapolation_table, load_stored, numeric_table, parallel_runs_table
    from irb140.study.stored import stored_numeric, stored_parallel_study, stored_study
    results = RESULTS.parent
    runs = json.loads((results / "bench_parallel.json").read_text())
    entries = runs["sequential"]["entries"]
    assert stored_task_seconds() == sorted(entries["task_seconds"], reverse=True)
    study = stored_study()
    bound = f"W/t_max = {entries['bound_on_speedup']:.2f}x"
    assert bound in extrapolation_table(study)
    assert bound in parallel_runs_table(load_stored(results / "bench_parallel.json", "bench parallel"))
    trigsimp = [v for v in stored_parallel_study()["analysis"]["verdicts"] if v["work"] == "trigsimp IRB 140"]
    assert {v["method"] for v in trigsimp} == {"parfor", "mpi"}
    assert all(v["work_s"] == pytest.approx(entries["work_s"]) for v in trigsimp)
    for verdict in trigsimp:  # judged with the clusters of the same file's runs, and by what they measured
        run = next(r for r in runs["runs"] if (r["method"], r["engines"], r["granularity"]) == (
            verdict["method"], verdict["engines"], "entries") and r["schedule"] in (None, "dynamic"))
        assert verdict["fixed_s"] == pytest.approx(run["cluster_start_s"] + run["cluster_stop_s"])
        assert verdict["measured_wall_running_cluster_s"] == run["wall_s"]
        assert verdict["measured_wall_with_cluster_start_s"] == run["wall_with_cluster_s"]
    numeric = json.loads((results / "bench_numeric.json").read_text())
    assert study["numeric"] == stored_numeric() == numeric
    rate = f"{numeric['backends']['c']['samples_per_s'] / 1e6:.1f} M samples/s"
    loop = f"{numeric['python_loop_rnea']['samples_per_s']:,.0f} samples/s"
    assert rate in numeric_table(stored_numeric()) and loop in numeric_table(stored_numeric())
    readme = (results.parent / "README.md").read_text()
    assert rate in readme and loop in readme


def test_a_run_is_held_to_the_bound_of_its_own_task_times():
    """A run that recorded its tasks' times is shown beside min(P, W/t_max) of those, and its speedup
    beside S/max(W/P, t_max); one that did not, and ended before the sequential run's largest task, is
    named with what that says."""
    from irb140.study.performance import own_bound
    from irb140.study.report import parallel_runs_table
    sequential = {"seconds": 10.5, "tasks": 3, "work_s": 10.0, "critical_path_s": 6.0,
                  "task_seconds": [6.0, 2.0, 2.0], "bound_on_speedup": 10 / 6}
    common = {"method": "parfor", "engines": 2, "granularity": "columns", "schedule": None,
              "cluster_start_s": 1.0, "cluster_stop_s": 1.0}
    recorded = {**common, "wall_s": 6.2, "speedup": 10.5 / 6.2, "efficiency": 10.5 / 6.2 / 2,
                "speedup_with_cluster": 10.5 / 8.2, **own_bound([5.8, 2.1, 2.0], 2, sequential_s=10.5)}
    older = {**common, "wall_s": 5.5, "speedup": 10.5 / 5.5, "efficiency": 10.5 / 11,
             "speedup_with_cluster": 10.5 / 7.5}
    table = parallel_runs_table({"simplify": "trigsimp", "robot": "arm", "sequential": {"columns": sequential},
                                 "runs": [recorded, older]})
    first, second = table.splitlines()[2:4]
    # W = 9.9 s, t_max = 5.8 s: W/wall = 9.9/6.2, min(2, 9.9/5.8); the speedup 10.5/6.2 against 10.5/5.8
    assert "own tasks: W/wall 1.60 <= min(P, W/t_max) 1.71; speedup <= S/max(W/P, t_max) 1.81" in first
    assert "*" not in first
    assert second.endswith("*")
    assert "1 run(s) without their own task times" in table
    assert "ended after 5.5 s, before the 6.0 s its largest task took in the sequential run" in table
    assert "8% less" in table


def test_the_first_function_is_measured_from_an_empty_cache_then_found_in_it(tmp_path):
    from irb140.study import first_function
    first = first_function._run("IRB 140", str(tmp_path), timeout=300)
    built = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*") if p.is_file())
    again = first_function._run("IRB 140", str(tmp_path), timeout=300)
    assert (first["backend"], first["dof"], again["operations"]) == ("c", 6, first["operations"])
    assert [p.name.split("-")[0] for p in built if p.suffix == ".json"] == ["model"]  # the model and its library
    assert any(p.name.startswith("irb140_") and p.suffix == ".so" for p in built)
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*") if p.is_file()) == built  # nothing rebuilt
    with pytest.raises(ValueError, match="is not one of"):
        first_function.arm("IRB 6700")
