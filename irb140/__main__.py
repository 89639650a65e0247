"""Command line: ``irb140 derive | demo | bench`` (the installed console script), the same as
``python -m irb140 ...``; ``--help`` on each command shows every option with its default."""

from __future__ import annotations

import sys

INTERRUPTED = 130  # the shell's code for a command ended by Ctrl-C (128 + SIGINT)

try:  # loading the package takes a second or two: a Ctrl-C then ends as one during a command does
    import argparse
    import math
    import os
    import tempfile
    import time
    from pathlib import Path

    from . import __version__
    from .arms import arte, datasheet, gazebo_irb140, panda, paper, rtb_irb140
    from .cache import load_or_derive, save_model
    from .derivation import DerivationTooLong, derive
    from .files import write_json
    from .plots import paper_figures
    from .progress import progress_bar
    from .simulate import inverse_dynamics
    from .study.bench import bench_all, bench_derive, bench_numeric, bench_parallel, STAGES
    from .study.report import measured_markdown, ReportError
    from .tasks import LEVELS
    from .trajectory import demo_trajectory
    from .urdf import robot_from_urdf, to_urdf, UrdfError
    from .verify import check_model
    from .meshcat_server import ViewerError
    from .viz import has_datasheet_geometry, silhouette_parts, Viewer
except KeyboardInterrupt:
    print("interrupted", file=sys.stderr)
    sys.exit(INTERRUPTED)

MODELS = {"paper": paper, "datasheet": datasheet}  # the demo's two IRB 140 models
# every parameter set `derive --model` accepts: the IRB 140 models, the published sets, the Panda
SETS = {**MODELS, "arte": arte, "rtb": rtb_irb140, "gazebo": gazebo_irb140, "panda": panda}


def _summary(model, path=None) -> str:
    timings = ", ".join(f"{k} {v:.3f} s" for k, v in model.timings.items())
    sizes = ", ".join(f"{k} {v}" for k, v in model.sizes.items())
    lines = [f"{model.robot.name}: {model.dof} joints, simplify={model.simplify!r}",
             f"  timings: {timings}", f"  sizes: {sizes}"]
    if path is not None:
        lines.append(f"  wrote {path}")
    return "\n".join(lines)


class UsageError(Exception):
    """A command-line value that cannot work: one line to the user, exit code 2, nothing written."""


def _probe_writable(folder: Path, what: str):
    """Fail now, before any work, when nothing can be written in ``folder``."""
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as error:
        raise UsageError(f"{what}: cannot write in {folder} ({error.strerror or error})") from None


def output_file(text: str, what: str = "--out") -> Path:
    """A file the command can write: a non-empty name, not a directory, in a writable folder."""
    if not text.strip():
        raise UsageError(f"{what}: an empty file name; give the file to write, e.g. {what} model.json")
    path = Path(text)
    if path.is_dir():
        raise UsageError(f"{what}: {path} is a directory; give a file name inside it")
    if path.exists() and not path.is_file():
        raise UsageError(f"{what}: {path} is not a regular file; give another name")
    if not path.parent.is_dir():
        raise UsageError(f"{what}: the folder {path.parent} does not exist; create it first")
    _probe_writable(path.parent, what)
    return path


def output_folder(text: str, what: str = "--results") -> Path:
    """A folder the command can write in (created when missing)."""
    if not text.strip():
        raise UsageError(f"{what}: an empty folder name; give the folder to write to")
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise UsageError(f"{what}: {path} exists and is not a folder; give a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise UsageError(f"{what}: cannot create {path} ({error.strerror or error})") from None
    _probe_writable(path, what)
    return path


def positive_number(text: str) -> float:
    """argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"{text} is not a finite positive number of seconds")
    return value


def at_least(low: int):
    """argparse type: an integer >= ``low``."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"{value} is less than {low}")
        return value
    parse.__name__ = f"integer >= {low}"
    return parse


class HelpWithDefaults(argparse.ArgumentDefaultsHelpFormatter):
    """Every option's help ends with its default, unless the help says it already or there is none."""

    def _get_help_string(self, action):
        if action.default in (None, False) or "default" in (action.help or ""):
            return action.help
        return super()._get_help_string(action)


class OneLineParser(argparse.ArgumentParser):
    """argparse with its errors on one line (the usage is one --help away)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def command_derive(args) -> int:
    if args.out is not None:
        output_file(args.out)
    if args.urdf is not None and args.model is not None:
        raise UsageError("give --model or --urdf, not both")
    if args.urdf is None and (args.base or args.tip):
        raise UsageError("--base and --tip pick links of a URDF; give its file with --urdf")
    if args.urdf is None and (args.physical is not None or args.snap_angles is not None):
        raise UsageError("--physical/--no-physical and --snap-angles/--no-snap-angles read a URDF; give its file with "
                         "--urdf")
    try:
        robot = (robot_from_urdf(args.urdf, base=args.base, tip=args.tip, physical=args.physical is not False,
                                 snap_angles=args.snap_angles is not False) if args.urdf is not None
                 else SETS[args.model or "datasheet"]())
    except UrdfError as error:
        if "physical=False" in str(error):  # the library's words; the option here is spelt otherwise
            raise UrdfError(f"{error} (on the command line: --no-physical)") from None
        raise
    model = derive(robot, simplify=args.simplify, granularity=args.granularity)
    path = save_model(model, args.out) if args.out is not None else None
    print(_summary(model, path))
    return 0


def command_export(args) -> int:
    """Write a catalogue robot as URDF (atomically; an existing file is replaced only with --replace)."""
    target = output_file(args.urdf, "--urdf")
    if target.exists() and not args.replace:
        raise UsageError(f"{target} exists; pass --replace to overwrite it")
    robot = SETS[args.model]()
    if args.silhouette and not has_datasheet_geometry(robot):
        raise UsageError(f"--silhouette: the IRB 140's silhouette is built for the datasheet geometry (datasheet, "
                         f"gazebo), not {args.model}'s frames")
    parts = [part for part in silhouette_parts(robot) if part[2] != "triad"] if args.silhouette else None
    to_urdf(robot, target, parts=parts)
    print(f"wrote {target} ({robot.name}, {robot.dof} joints{', with its silhouette' if parts else ''})")
    return 0


def command_demo(args) -> int:
    """The main headless job: derive both IRB 140 models, verify them, write a summary."""
    out = output_folder(args.results)
    summary = {"irb140": __version__, "models": {}}
    failed = False
    for name, make in MODELS.items():
        start = time.perf_counter()
        model = load_or_derive(make())
        seconds = time.perf_counter() - start
        checks = check_model(model)
        print(_summary(model))
        for check in checks:
            print(f"  [{'ok' if check.passed else 'FAILED'}] {check.name}: {check.detail}")
            failed |= not check.passed
        summary["models"][name] = {
            "robot": model.robot.name, "seconds_here": seconds, "derivation_timings": model.timings,
            "sizes": model.sizes, "checks": [check.__dict__ for check in checks],
            "G": [str(x) for x in model.G],
        }
    summary["simulation"] = simulate_demo(out)
    summary["animation"] = animation_demo(out)
    summary["performance"] = performance_demo(out)
    path = write_json(out / "summary.json", summary)
    print(f"wrote {path}")
    return 1 if failed else 0


def performance_demo(out: Path) -> dict:
    """A short performance study (lesson 08's, within 45 s and without clusters); prints its table."""

    print("performance study, short version (the full one: python -m irb140 bench all)")
    with progress_bar(None, "performance study (about 45 s)", unit="step", delay=0.0) as bar:
        def log(line: str):
            if "|" in line or line.startswith(("wrote", "  skipped")):
                bar.write(line)  # the table, above the bar
            else:
                bar.set_postfix_str(line[:60], refresh=False)
                bar.update(1)
        report = bench_all(out, budget_s=45.0, max_n=6, stages=("derive", "symbolic", "growth"),
                           filename="bench_demo.json", log=log)
    return {"report": str(out / "bench_demo.json"), "seconds": report["seconds"], "skipped": len(report["skipped"])}


def animation_demo(out: Path) -> str | None:
    """The demo trajectory of the datasheet arm as an offline meshcat page in ``out``."""

    try:
        with Viewer(datasheet()) as viewer:
            viewer.animate(demo_trajectory(rate=50.0))
            path = viewer.to_html(out / "irb140_demo.html")
    except (ImportError, ViewerError) as error:
        print(f"skipped the 3-D animation: {error}")
        return None
    print(f"wrote {path} (open it in any browser; no server needed)")
    return str(path)


def simulate_demo(out: Path) -> dict:
    """Inverse dynamics of the demo trajectory for both models: Figs. 5-7 (PNG) and a CSV each."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt


    trajectory = demo_trajectory(rate=100.0)
    results, facts = {}, {}
    for name, make in MODELS.items():
        robot = make()
        result = inverse_dynamics(load_or_derive(robot).numeric(), trajectory)
        results[robot.name] = result
        csv_path = result.to_csv(out / f"trajectory_{name}.csv")
        facts[name] = {"peak_tau_Nm": [result.peak("tau", j) for j in range(robot.dof)],
                       "peak_total_power_W": result.peak("total_power"),
                       "drawn_energy_J": float(result.drawn_energy[-1]), "net_energy_J": float(result.net_energy[-1]),
                       "csv": str(csv_path)}
        print(f"{robot.name}: peak |tau_2| {facts[name]['peak_tau_Nm'][1]:.1f} N m, peak |P| "
              f"{facts[name]['peak_total_power_W']:.1f} W, drawn {facts[name]['drawn_energy_J']:.1f} J, "
              f"net {facts[name]['net_energy_J']:.2f} J; wrote {csv_path}")
    for figure, stem in zip(paper_figures(results), ("fig5_torques", "fig6_power", "fig7_energy")):
        figure.savefig(out / f"{stem}.png", dpi=110)
        plt.close(figure)
        print(f"wrote {out / (stem + '.png')}")
    return facts


STORED_RESULTS = "results"  # the stored study: lessons 06 and 08 and the README's table read it
RUNS = Path("results") / "runs"  # where a benchmark run goes unless --results says otherwise (git-ignored)
WRITES = {"all": ("bench.json", "bench_growth.png", "bench_crossover.png"), "derive": ("bench_derive.json",),
          "parallel": ("bench_parallel.json", "bench_parallel.png"), "numeric": ("bench_numeric.json",)}


def bench_folder(args) -> Path:
    """Where this benchmark writes: a new folder under results/runs/ by default, so that a run never
    replaces the stored study; an explicit --results folder whose earlier results it would replace
    only with --replace. Checked before any work."""
    if args.results is None:
        folder = RUNS / time.strftime("%Y%m%d-%H%M%S")
        while folder.exists():
            folder = folder.with_name(folder.name + "+")
        return output_folder(str(folder))
    folder = Path(args.results)
    present = [name for name in WRITES[args.what] if (folder / name).exists()]
    if present and not args.replace:
        raise UsageError(f"--results: {folder} already holds {', '.join(present)} (an earlier study: lessons and "
                         "the README may read it); pass --replace to overwrite it, or leave --results out to write "
                         f"a new folder under {RUNS}")
    return output_folder(args.results)


def command_bench(args) -> int:
    if args.what == "report":
        table = measured_markdown(args.results or STORED_RESULTS)
        try:
            print(table, flush=True)
        except BrokenPipeError:  # `bench report | head`: the reader left; nothing more to say
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    stages = tuple(stage.strip() for stage in args.stages.split(",") if stage.strip())
    unknown = [stage for stage in stages if stage not in STAGES]
    if args.what == "all" and (unknown or not stages):
        raise UsageError(f"--stages: {', '.join(unknown) or 'nothing given'} is not a stage; choose from "
                         f"{', '.join(STAGES)}")
    args.results = str(bench_folder(args))
    print(f"writing to {args.results}")
    if args.what == "all":
        bench_all(args.results, budget_s=args.budget, max_n=args.max_n, engines=args.max_engines,
                  stages=stages, stored_dir=STORED_RESULTS)
    elif args.what == "derive":
        bench_derive(args.results, trigsimp=not args.quick, naive_budget_s=0 if args.quick else args.naive_budget)
    elif args.what == "parallel":
        bench_parallel(args.results, simplify="canonical" if args.quick else "trigsimp",
                       engine_counts=tuple(range(1, args.max_engines + 1)))
    elif args.what == "numeric":
        bench_numeric(args.results, samples=100_000 if args.quick else 1_000_000)
    return 0


def main(argv=None) -> int:
    """Run one command; a Ctrl-C at any point (the options parsed or not) prints "interrupted" and
    returns 130, with no traceback."""
    try:
        return _main(argv)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return INTERRUPTED


def _main(argv) -> int:
    prog = "irb140" if os.path.basename(sys.argv[0]) == "irb140" else "python -m irb140"  # the console script, or -m
    parser = OneLineParser(prog=prog, description=__doc__, formatter_class=HelpWithDefaults)
    parser.add_argument("--version", action="version", version=__version__)
    commands = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    sub = {"formatter_class": HelpWithDefaults}

    p = commands.add_parser("derive", help="derive M, C qd, G of an IRB 140 model and print a summary", **sub)
    p.add_argument("--model", choices=sorted(SETS), default=None,
                   help="the parameter set (default: datasheet): the paper's Table I, the datasheet geometry, ARTE's, "
                        "Robotics Toolbox's, the Gazebo package's, or the Panda; not with --urdf")
    p.add_argument("--urdf", help="derive the arm of this URDF file instead (revolute and prismatic joints, irb140.urdf)")
    p.add_argument("--base", help="--urdf: the link the arm stands on (default: the tree's root)")
    p.add_argument("--tip", help="--urdf: the arm's last link (default: after its last joint)")
    p.add_argument("--physical", action=argparse.BooleanOptionalAction, default=None,
                   help="--urdf: refuse inertias no real body has (the default); --no-physical loads them, with a warning "
                        "(a lumped textbook model)")
    p.add_argument("--snap-angles", action=argparse.BooleanOptionalAction, default=None,
                   help="--urdf: read angles written near a multiple of pi (1.57, 3.14) as that multiple (the default, "
                        "said in a warning); --no-snap-angles takes them as written")
    p.add_argument("--simplify", choices=LEVELS, default="canonical", help="the simplification level")
    p.add_argument("--granularity", choices=("columns", "entries"), default="columns",
                   help="the task list: the paper's columns of M, or one task per entry")
    p.add_argument("--out", help="write the model to this JSON file (default: print the summary only)")
    p.set_defaults(run=command_derive)

    p = commands.add_parser("export", help="write a parameter set as URDF (for Pinocchio, Robotics Toolbox, ROS)", **sub)
    p.add_argument("--model", choices=sorted(SETS), default="datasheet", help="the parameter set")
    p.add_argument("--urdf", required=True, help="the .urdf file to write")
    p.add_argument("--replace", action="store_true", help="overwrite the file if it exists")
    p.add_argument("--silhouette", action="store_true",
                   help="write the IRB 140's housings as <visual> boxes and cylinders (datasheet geometry)")
    p.set_defaults(run=command_export)

    p = commands.add_parser("demo", help="derive and verify both IRB 140 models, write results/", **sub)
    p.add_argument("--results", default="results", help="the folder for the figures, CSV files and summary")
    p.set_defaults(run=command_demo)

    p = commands.add_parser("bench", help="benchmarks, written to a new folder under results/runs/", **sub)
    p.add_argument("what", choices=("all", "derive", "parallel", "numeric", "report"),
                   help="all: the whole performance study within --budget (bench.json and its figures); "
                        "report: print the README's table of measured figures from the stored results")
    p.add_argument("--results", default=None,
                   help="the folder to write (default: a new one under results/runs/, so that the stored study in "
                        "results/ stays as it is); report: the folder to read (default: results)")
    p.add_argument("--replace", action="store_true",
                   help="let this run overwrite the results already in --results (to refresh the stored study: "
                        "--results results --replace)")
    p.add_argument("--quick", action="store_true",
                   help="skip the slow trigsimp and naive routes (parallel: use the canonical level)")
    p.add_argument("--max-engines", type=at_least(1), default=2, help="parallel: engine counts 1..N")
    p.add_argument("--naive-budget", type=positive_number, default=60.0, help="seconds allowed for trigsimp of raw M11")
    p.add_argument("--budget", type=positive_number, default=600.0,
                   help="all: seconds of wall time allowed (default 600, sized for 2 cores); longer runs "
                        "measure larger n and, from 3600 s, the trigsimp and naive IRB 140 levels")
    p.add_argument("--max-n", type=at_least(2), default=10, help="all: largest number of joints in the growth study")
    p.add_argument("--stages", default="derive,numeric,symbolic,growth,parallel",
                   help="all: which stages to run, comma-separated (default: all five)")
    p.set_defaults(run=command_bench)

    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except (UsageError, DerivationTooLong, ReportError, UrdfError, OSError) as error:  # what the user can fix: one line
        print(f"{prog} {args.command}: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
