"""The command line, run as a user would run it."""

import json
import subprocess
import sys

from irb140.cache import load_model
from irb140.arms import paper


def run(*args, cwd):
    return subprocess.run([sys.executable, "-m", "irb140", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=300)


def test_derive_writes_a_model_and_prints_a_summary(tmp_path):
    out = tmp_path / "paper.json"
    result = run("derive", "--model", "paper", "--simplify", "canonical", "--out", str(out), cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "IRB 140 (paper, Table I): 6 joints" in result.stdout and f"wrote {out}" in result.stdout
    assert load_model(out, robot=paper()).G[0] == 0


def test_demo_verifies_both_models(tmp_path):
    result = run("demo", "--results", str(tmp_path / "results"), cwd=tmp_path)
    assert result.returncode == 0, result.stdout + result.stderr
    results = tmp_path / "results"
    summary = json.loads((results / "summary.json").read_text())
    assert set(summary["models"]) == {"paper", "datasheet"}
    assert all(check["passed"] for m in summary["models"].values() for check in m["checks"])
    for name in ("fig5_torques.png", "fig6_power.png", "fig7_energy.png", "trajectory_paper.csv",
                 "trajectory_datasheet.csv"):
        assert (results / name).stat().st_size > 1000, name
    assert (results / "fig5_torques.png").read_bytes()[:4] == b"\x89PNG"
    simulation = summary["simulation"]["datasheet"]
    assert simulation["drawn_energy_J"] > 0 and simulation["peak_tau_Nm"][1] > simulation["peak_tau_Nm"][5]
    # the short performance study: its table printed, its report written with what it skipped
    assert "measurement" in result.stdout and "symbolic" in result.stdout
    performance = json.loads((results / "bench_demo.json").read_text())
    assert {"derive", "growth"} <= performance.keys()
    assert {item["what"] for item in performance["skipped"]} >= {"numeric", "parallel"}


def test_bad_arguments_are_refused(tmp_path):
    result = run("derive", "--model", "puma", cwd=tmp_path)
    assert result.returncode == 2 and "invalid choice: 'puma'" in result.stderr
    result = run("bench", "all", "--stages", "growth,everything", "--results", str(tmp_path), cwd=tmp_path)
    assert result.returncode == 2 and "--stages: everything is not a stage" in result.stderr
    result = run("bench", "all", "--budget", "0", "--results", str(tmp_path), cwd=tmp_path)
    assert result.returncode == 2 and "--budget" in result.stderr
    assert not (tmp_path / "bench.json").exists()


def test_unusable_arguments_get_one_line_and_exit_code_2_with_nothing_written(tmp_path):
    (tmp_path / "folder").mkdir()
    cases = [
        (("derive", "--out", "/proc/irb140-x"), "--out: cannot write in /proc"),
        (("derive", "--out", str(tmp_path / "folder")), "is a directory; give a file name inside it"),
        (("derive", "--out", ""), "--out: an empty file name"),
        (("derive", "--out", str(tmp_path / "missing" / "m.json")), "does not exist; create it first"),
        (("bench", "parallel", "--max-engines", "0", "--results", str(tmp_path)), "--max-engines: 0 is less than 1"),
        (("bench", "all", "--max-n", "-3", "--results", str(tmp_path)), "--max-n: -3 is less than 2"),
        (("bench", "all", "--budget", "nan", "--results", str(tmp_path)), "nan is not a finite positive number"),
        (("demo", "--results", "/dev/null"), "/dev/null exists and is not a folder"),
    ]
    for arguments, message in cases:
        result = run(*arguments, cwd=tmp_path)
        assert result.returncode == 2, (arguments, result.stdout, result.stderr)
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and message in lines[0], (arguments, result.stderr)
        assert "Traceback" not in result.stderr
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["folder"]


def test_a_benchmark_run_never_replaces_the_stored_study(tmp_path):
    """`bench all` in a folder with a study writes a new folder under results/runs/ and leaves the study
    as it was; an explicit --results folder that holds a study is refused without --replace."""
    import shutil
    from pathlib import Path
    stored = Path(__file__).resolve().parents[1] / "results"
    shutil.copytree(stored, tmp_path / "results", ignore=shutil.ignore_patterns("runs"))  # the study, not past runs
    before = {p.name: p.read_bytes() for p in (tmp_path / "results").iterdir() if p.is_file()}
    result = run("bench", "all", "--budget", "5", "--stages", "derive", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert {p.name: p.read_bytes() for p in (tmp_path / "results").iterdir() if p.is_file()} == before
    runs = list((tmp_path / "results" / "runs").iterdir())
    assert len(runs) == 1 and (runs[0] / "bench.json").exists() and f"writing to {runs[0].relative_to(tmp_path)}" in result.stdout
    result = run("bench", "all", "--budget", "5", "--results", "results", cwd=tmp_path)
    assert result.returncode == 2 and "already holds bench.json" in result.stderr and "--replace" in result.stderr
    assert (tmp_path / "results" / "bench.json").read_bytes() == before["bench.json"]
    # the table the README shows is still printed from the stored study
    assert run("bench", "report", cwd=tmp_path).stdout == run("bench", "report", "--results", str(stored), cwd=tmp_path).stdout


def test_bench_report_on_damaged_results_and_unknown_stages_are_one_line_errors(tmp_path):
    (tmp_path / "damaged").mkdir()
    (tmp_path / "damaged" / "bench.json").write_text("{not json")
    result = run("bench", "report", "--results", str(tmp_path / "damaged"), cwd=tmp_path)
    assert result.returncode == 2 and "not valid JSON" in result.stderr and "Traceback" not in result.stderr
    (tmp_path / "damaged" / "bench.json").write_text("[1, 2]")
    result = run("bench", "report", "--results", str(tmp_path / "damaged"), cwd=tmp_path)
    assert result.returncode == 2 and "not a JSON object" in result.stderr and "Traceback" not in result.stderr
    result = run("bench", "all", "--stages", "bogus", "--results", str(tmp_path / "new"), cwd=tmp_path)
    assert result.returncode == 2 and "--stages: bogus is not a stage" in result.stderr
    assert not (tmp_path / "new").exists()


def test_bench_report_into_a_closed_pipe_prints_no_error(tmp_path):
    from pathlib import Path
    stored = Path(__file__).resolve().parents[1] / "results"
    # `true` leaves before the table is written, so the write meets a closed pipe
    result = subprocess.run(f"{sys.executable} -m irb140 bench report --results {stored} | true", shell=True,
                            capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert result.stderr == "" and result.returncode == 0


def test_derive_takes_every_parameter_set_and_each_has_a_vertical_first_joint(tmp_path):
    """--model accepts every set the package has; each arm's first joint is vertical, so G1 is exactly 0."""
    for name in ("paper", "datasheet", "arte", "rtb", "gazebo", "panda"):
        out = tmp_path / f"{name}.json"
        result = run("derive", "--model", name, "--out", str(out), cwd=tmp_path)
        assert result.returncode == 0, (name, result.stderr)
        model = load_model(out)
        assert model.G[0] == 0 and model.G[1] != 0, name


def test_every_option_says_its_default_and_the_console_script_runs(tmp_path):
    from pathlib import Path
    help_text = run("derive", "--help", cwd=tmp_path).stdout
    assert "(default: datasheet)" in help_text and "(default: canonical)" in help_text
    assert "(default: 10)" in run("bench", "--help", cwd=tmp_path).stdout
    script = Path(sys.executable).parent / "irb140"  # installed by make setup (pyproject's [project.scripts])
    result = subprocess.run([str(script), "derive", "--model", "bogus"], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and result.stderr.startswith("irb140 derive: error:"), result.stderr


def test_derive_reads_a_urdf_and_export_writes_one_that_reads_back(tmp_path):
    from irb140.arms import datasheet
    from irb140.derivation import derive
    from irb140.urdf import PENDULUM
    from irb140.verify import differing_entries
    (tmp_path / "pendulum.urdf").write_text(PENDULUM)
    result = run("derive", "--urdf", "pendulum.urdf", "--tip", "rod", "--out", "pendulum.json", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "pendulum: 1 joints" in result.stdout or "pendulum: 1 joint" in result.stdout, result.stdout
    assert str(load_model(tmp_path / "pendulum.json").G[0]) == "981*cos(q1)/100"
    result = run("export", "--model", "datasheet", "--urdf", "irb140.urdf", cwd=tmp_path)
    assert result.returncode == 0 and "wrote irb140.urdf" in result.stdout, result.stderr
    result = run("export", "--model", "gazebo", "--urdf", "housings.urdf", "--silhouette", cwd=tmp_path)
    assert result.returncode == 0 and "with its silhouette" in result.stdout, result.stderr
    assert (tmp_path / "housings.urdf").read_text().count("<visual") > 20
    result = run("export", "--model", "paper", "--urdf", "paper.urdf", "--silhouette", cwd=tmp_path)
    assert result.returncode == 2 and "silhouette is built for the datasheet geometry" in result.stderr, result.stderr
    result = run("derive", "--urdf", "irb140.urdf", "--out", "back.json", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert differing_entries(load_model(tmp_path / "back.json"), derive(datasheet())) == []
    before = (tmp_path / "irb140.urdf").read_text()
    for args, message in ((("export", "--model", "paper", "--urdf", "irb140.urdf"), "exists; pass --replace"),
                          (("derive", "--model", "paper", "--urdf", "irb140.urdf"), "give --model or --urdf, not both"),
                          (("derive", "--tip", "rod"), "--base and --tip pick links of a URDF"),
                          (("derive", "--urdf", "pendulum.urdf", "--tip", "nowhere"), "tip: no link 'nowhere'"),
                          (("derive", "--urdf", "missing.urdf"), "no such file")):
        result = run(*args, cwd=tmp_path)
        assert result.returncode == 2 and message in result.stderr and len(result.stderr.splitlines()) == 1, \
            (args, result.stderr)
    assert (tmp_path / "irb140.urdf").read_text() == before  # nothing overwritten


def test_derive_urdf_loads_a_lumped_model_with_no_physical(tmp_path):
    from irb140.arms import arte
    from irb140.urdf import to_urdf
    to_urdf(arte(), tmp_path / "arte.urdf")  # ARTE's lumped inertias break the triangle inequality
    refused = run("derive", "--urdf", "arte.urdf", cwd=tmp_path)
    assert refused.returncode == 2 and "breaks the triangle inequality" in refused.stderr
    assert "--no-physical" in refused.stderr
    loaded = run("derive", "--urdf", "arte.urdf", "--no-physical", cwd=tmp_path)
    assert loaded.returncode == 0 and "6 joints" in loaded.stdout, loaded.stderr
    assert "unphysical" in loaded.stderr  # said, not silent
    misplaced = run("derive", "--model", "arte", "--no-physical", cwd=tmp_path)
    assert misplaced.returncode == 2 and "read a URDF; give its file with --urdf" in misplaced.stderr
