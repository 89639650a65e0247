"""The package's front door: `import irb140` is quick and gives the names a user types first, each
from the module it lives in; every public function and class of every module (its ``__all__``) is
documented in NumPy style with an example (the version's single source: tests/test_setup.py)."""

import importlib
import inspect
import pkgutil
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


def _public_api() -> list[str]:
    """module.name of every function and class a module lists in ``__all__`` and defines itself."""
    names = []
    for info in pkgutil.walk_packages(irb140.__path__, "irb140."):
        if info.name.endswith("__main__"):
            continue
        module = importlib.import_module(info.name)
        for name in getattr(module, "__all__", []):
            obj = getattr(module, name)
            if (inspect.isfunction(obj) or inspect.isclass(obj)) and obj.__module__ == module.__name__:
                names.append(f"{info.name}.{name}")
    return sorted(names)


PUBLIC_API = _public_api()


def test_the_public_api_is_found():
    assert len(PUBLIC_API) > 300 and "irb140.rnea.rnea" in PUBLIC_API and "irb140.exercises.lesson11.check_rms_error" in PUBLIC_API


def _check_numpy_style(label: str, obj):
    text = _documented(obj)
    sections = set(re.findall(r"^(\w[\w ]*)\n-{3,}$", text, re.M))
    assert "Examples" in sections, f"{label}: no Examples section"
    if inspect.isclass(obj) and issubclass(obj, BaseException):
        return  # raised, not built by users: what it means and an example
    parameters = [p for p in inspect.signature(obj).parameters if p not in ("self", "args", "kwargs")]
    if inspect.isclass(obj):
        assert sections & {"Parameters", "Attributes"}, f"{label}: no Parameters or Attributes section"
    else:
        assert "Returns" in sections, f"{label}: no Returns section"
        if parameters:
            assert "Parameters" in sections, f"{label}: no Parameters section"
            block = re.split(r"^\w[\w ]*\n-{3,}$", text.split("Parameters\n", 1)[1], flags=re.M)[0]
            documented = set(re.findall(r"^\*{0,2}(\w+(?:, \w+)*)(?: :|$)", block, re.M))
            names = {part for entry in documented for part in entry.split(", ")}
            missing = [p for p in parameters if p not in names and p != "options"]
            assert not missing, f"{label}: parameters without a description: {missing}"


@pytest.mark.parametrize("name", sorted(irb140._FRONT_DOOR))
def test_front_door_names_have_numpy_style_docstrings(name):
    _check_numpy_style(name, getattr(irb140, name))


@pytest.mark.parametrize("qualified", PUBLIC_API)
def test_every_public_function_and_class_has_a_numpy_style_docstring(qualified):
    module, name = qualified.rsplit(".", 1)
    _check_numpy_style(qualified, getattr(importlib.import_module(module), name))


def test_a_name_where_a_robot_is_expected_is_a_type_error_that_says_what_to_give():
    import numpy as np
    for call in (lambda: irb140.derive("irb140"), lambda: irb140.Viewer("irb140"),
                 lambda: irb140.joint_path(np.zeros((2, 6)), [1.0], robot="irb140")):
        with pytest.raises(TypeError, match=r"robot: expected a Robot.*irb140\.datasheet\(\).*got str 'irb140'"):
            call()


def test_inverse_dynamics_of_an_array_where_a_trajectory_is_expected_says_what_to_give():
    """It once ended in an AttributeError from inside (issue 32 §2, item 11)."""
    import numpy as np
    from irb140.arms import planar_2link
    from irb140.derivation import derive
    from irb140.simulate import inverse_dynamics
    from irb140.trajectory import demo_trajectory
    numeric = derive(planar_2link()).numeric()
    with pytest.raises(TypeError, match=r"trajectory: expected a Trajectory.*got ndarray"):
        inverse_dynamics(numeric, np.zeros(6))
    with pytest.raises(TypeError, match=r"numeric: expected a model's numeric functions.*got str"):
        inverse_dynamics("irb140", demo_trajectory(rate=20.0))
