"""The package's front door: `import irb140` is quick and gives the names a user types first, each
from the module it lives in, documented in NumPy style with an example (the version's single source: tests/test_setup.py)."""

import importlib
import inspect
import re
import subprocess
import sys

import pytest

import irb140


def run_python(code: str) -> str:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                          timeout=120).stdout.strip()


def test_import_irb140_loads_none_of_the_heavy_stack():
    loaded = run_python("import irb140, sys; print(sorted(m for m in ('sympy', 'numpy', 'flint', 'scipy', "
                        "'matplotlib', 'meshcat', 'ipyparallel') if m in sys.modules))")
    assert loaded == "[]"


def test_every_front_door_name_is_the_one_in_its_module():
    for name, module in irb140._FRONT_DOOR.items():
        value = getattr(irb140, name)
        assert value is getattr(importlib.import_module(f"irb140.{module}"), name), name
    assert set(irb140.__all__) == {"__version__", *irb140._FRONT_DOOR}
    assert set(irb140._FRONT_DOOR) <= set(dir(irb140))


def test_derive_stays_the_function_whatever_was_imported_before():
    # no module is called derive: importing the derivation's module cannot shadow the function
    assert run_python("import irb140.derivation, irb140.tasks, irb140\nprint(callable(irb140.derive), "
                      "irb140.derive.__module__)") == "True irb140.derivation"
    assert run_python("from irb140 import derive, paper\nprint(derive(paper()).G[0])") == "0"


def test_an_unknown_name_is_an_attribute_error_that_names_it():
    with pytest.raises(AttributeError, match="no attribute 'dervie'"):
        irb140.dervie


def _documented(obj) -> str:
    return inspect.getdoc(obj) or ""


@pytest.mark.parametrize("name", sorted(irb140._FRONT_DOOR))
def test_front_door_names_have_numpy_style_docstrings(name):
    obj = getattr(irb140, name)
    text = _documented(obj)
    sections = set(re.findall(r"^(\w[\w ]*)\n-{3,}$", text, re.M))
    assert "Examples" in sections, f"{name}: no Examples section"
    parameters = [p for p in inspect.signature(obj).parameters if p not in ("self", "args", "kwargs")]
    if inspect.isclass(obj):
        assert sections & {"Parameters", "Attributes"}, f"{name}: no Parameters or Attributes section"
    else:
        assert "Returns" in sections, f"{name}: no Returns section"
        if parameters:
            assert "Parameters" in sections, f"{name}: no Parameters section"
            documented = set(re.findall(r"^\*{0,2}(\w+(?:, \w+)*)(?: :|$)", text.split("Parameters\n", 1)[1], re.M))
            names = {part for entry in documented for part in entry.split(", ")}
            missing = [p for p in parameters if p not in names and p != "options"]
            assert not missing, f"{name}: parameters without a description: {missing}"
