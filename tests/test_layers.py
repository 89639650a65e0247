"""The package's modules import only downward: a module may use those below it, never above.

Imports of the package's own modules count wherever they are written, inside functions too; only
third-party packages (ipyparallel, mpi4py, meshcat, matplotlib) may be imported inside functions.
"""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "irb140"

# bottom to top: plain helpers, the robot, kinematics and dynamics, code, the derivation and its
# runners, what uses a derived model, pictures, measurements, the command line
LAYERS = ["__init__", "files", "symbols", "ring", "performance", "models", "kinematics", "drives", "trajectory", "rnea",
          "codegen", "model", "lagrange", "tasks", "parallel", "derive", "cache", "verify", "regressor", "identification", "simulate", "plots",
          "viz", "exercises", "measure", "report", "bench", "__main__"]


def own_imports(path, inside_functions_only=False):
    """(line, module) for every import of one of the package's modules in ``path``."""
    tree = ast.parse(path.read_text())
    nodes = ast.walk(tree)
    if inside_functions_only:
        nodes = (inner for node in ast.walk(tree) if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
                 for inner in ast.walk(node))
    found = []
    for node in nodes:
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module:
                found.append((node.lineno, node.module.split(".")[0]))
            else:
                found += [(node.lineno, alias.name) for alias in node.names if alias.name != "__version__"]
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "irb140":
            found.append((node.lineno, (node.module.split(".") + ["__init__"])[1]))
    return found


def test_every_module_has_a_layer():
    modules = {p.stem for p in PACKAGE.glob("*.py")}
    assert modules == set(LAYERS), f"give these a place in LAYERS: {sorted(modules ^ set(LAYERS))}"


def test_imports_only_run_downward():
    upward = []
    for path in PACKAGE.glob("*.py"):
        here = LAYERS.index(path.stem)
        for line, module in own_imports(path):
            if module in LAYERS and LAYERS.index(module) >= here and module != "__init__":
                upward.append(f"irb140/{path.name}:{line} imports {module}")
    assert not upward, "imports that run upward (or sideways):\n" + "\n".join(upward)


def test_the_reader_sees_imports_inside_functions_too(tmp_path):
    sample = tmp_path / "sample.py"
    sample.write_text("from .models import Robot\n\ndef f():\n    from . import bench\n    from irb140.viz import Viewer\n")
    assert [module for _, module in own_imports(sample)] == ["models", "bench", "viz"]


def test_the_packages_own_imports_are_at_the_top_of_each_module():
    inside = [f"irb140/{path.name}:{line} imports {module}" for path in PACKAGE.glob("*.py")
              for line, module in own_imports(path, inside_functions_only=True)]
    assert not inside, "move these to the top of their module:\n" + "\n".join(sorted(set(inside)))


def test_every_public_module_says_what_it_exports():
    import importlib
    from pathlib import Path
    package = Path(__file__).resolve().parents[1] / "irb140"
    assert (package / "py.typed").exists()  # the package ships its type hints (PEP 561)
    for path in sorted(package.glob("[a-z]*.py")):
        module = importlib.import_module(f"irb140.{path.stem}")
        assert hasattr(module, "__all__"), path.name
        assert [name for name in module.__all__ if not hasattr(module, name)] == [], path.name
