"""The package's modules import only downward: a module may use those below it, never above.

Imports of the package's own modules count wherever they are written, inside functions too; only
third-party packages (ipyparallel, mpi4py, meshcat, matplotlib) may be imported inside functions.
"""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "irb140"

# bottom to top: plain helpers and plumbing, the robot and its arms, kinematics and dynamics, code,
# the derivation and its runners, what uses a derived model, pictures, the study, the course (the
# checkers read the stored study), the command line. A subpackage's modules are named "study.bench"; the package itself ("study") is its
# __init__.
LAYERS = ["__init__", "files", "symbols", "ring", "progress", "processes", "meshcat_server", "study.performance", "robot", "kinematics",
          "arms", "jacobians", "inverse_kinematics", "drives", "plausibility", "urdf_writer", "urdf", "trajectory", "rnea", "native", "horner", "tape", "codegen", "dynamics_model", "lagrange", "tasks", "parallel",
          "derivation", "cache", "verify", "regressor", "identification", "simulate", "control", "task_space", "plots", "viz",
          "study.measure", "study.report", "study.stored", "study.figures", "study.peers", "study.first_function", "study.bench", "study",
          "exercises._runner", "exercises.feedback", "exercises.graded", *sorted(f"exercises.{p.stem}" for p in (PACKAGE / "exercises").glob("lesson[0-9][0-9].py")),
          "exercises.sandbox", "exercises.similarity", "exercises.grading", "exercises.autograde", "exercises", "__main__"]


def module_name(path: Path) -> str:
    """``irb140/study/bench.py`` -> "study.bench"; ``irb140/study/__init__.py`` -> "study"."""
    parts = list(path.relative_to(PACKAGE).with_suffix("").parts)
    if parts[-1] == "__init__" and len(parts) > 1:
        parts.pop()
    return ".".join(parts)


def _resolved(here: str, level: int, module: str | None, names) -> list[str]:
    """The package modules an import in module ``here`` names (relative or absolute)."""
    package = here.split(".")[:-1] if not (PACKAGE / here.replace(".", "/") / "__init__.py").exists() else here.split(".")
    base = package[:len(package) - (level - 1)] if level else []
    if module:
        prefix = ".".join(base + module.split("."))
        return [f"{prefix}.{name}" if f"{prefix}.{name}" in LAYERS else prefix for name in names] or [prefix]
    return [".".join(base + [name]) for name in names]


def own_imports(path, inside_functions_only=False):
    """(line, module) for every import of one of the package's modules in ``path``."""
    tree = ast.parse(path.read_text())
    here = module_name(path) if PACKAGE in path.parents else "sample"
    nodes = ast.walk(tree)
    if inside_functions_only:
        nodes = (inner for node in ast.walk(tree) if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
                 for inner in ast.walk(node))
    found = []
    for node in nodes:
        if isinstance(node, ast.ImportFrom) and node.level >= 1:
            names = [alias.name for alias in node.names if alias.name != "__version__"]
            modules = _resolved(here, node.level, node.module, names)
            if not node.module and not names:
                modules = ["__init__"]
            found += [(node.lineno, _known(module)) for module in modules]
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "irb140":
            found.append((node.lineno, _known(".".join(node.module.split(".")[1:]) or "__init__")))
    return found


def _known(module: str) -> str:
    """The layer of an imported module ("study.bench"), or of the module a name was imported from."""
    return module if module in LAYERS or "." not in module else _known(module.rsplit(".", 1)[0])


def package_modules():
    return sorted(PACKAGE.rglob("*.py"))


def test_every_module_has_a_layer():
    modules = {module_name(p) for p in package_modules()}
    assert modules == set(LAYERS), f"give these a place in LAYERS: {sorted(modules ^ set(LAYERS))}"


def test_imports_only_run_downward():
    upward = []
    for path in package_modules():
        here = LAYERS.index(module_name(path))
        for line, module in own_imports(path):
            if module in LAYERS and LAYERS.index(module) >= here and module != "__init__":
                upward.append(f"{path.relative_to(PACKAGE.parent)}:{line} imports {module}")
    assert not upward, "imports that run upward (or sideways):\n" + "\n".join(upward)


def test_the_reader_sees_imports_inside_functions_too(tmp_path):
    sample = tmp_path / "sample.py"
    sample.write_text("from .robot import Robot\n\ndef f():\n    from .study import bench\n    from irb140.viz import Viewer\n")
    assert [module for _, module in own_imports(sample)] == ["robot", "study.bench", "viz"]


def test_a_subpackage_module_sees_its_relative_imports():
    bench = PACKAGE / "study" / "bench.py"
    found = {module for _, module in own_imports(bench)}
    assert {"parallel", "cache", "study.performance", "study.report"} <= found


# the grading sandbox's runner loads nothing of the package until an exercise needs it (so that
# running it loads no checker and none of the code the student is writing)
LAZY = {"exercises._runner"}


def test_the_packages_own_imports_are_at_the_top_of_each_module():
    inside = [f"{path.relative_to(PACKAGE.parent)}:{line} imports {module}" for path in package_modules()
              if module_name(path) not in LAZY for line, module in own_imports(path, inside_functions_only=True)]
    assert not inside, "move these to the top of their module:\n" + "\n".join(sorted(set(inside)))


def test_every_public_module_says_what_it_exports():
    import importlib
    from pathlib import Path
    package = Path(__file__).resolve().parents[1] / "irb140"
    assert (package / "py.typed").exists()  # the package ships its type hints (PEP 561)
    for path in package_modules():
        if path.stem.startswith("_") and path.stem != "__init__":
            continue
        module = importlib.import_module(f"irb140.{module_name(path)}" if module_name(path) != "__init__" else "irb140")
        assert hasattr(module, "__all__"), path.name
        assert [name for name in module.__all__ if not hasattr(module, name)] == [], path.name
