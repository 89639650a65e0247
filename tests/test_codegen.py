"""Generated numeric functions: equal to the RNEA, batched, small, and checking their input."""

import os
import re
import subprocess
import sys

import numpy as np
import pytest

from irb140.codegen import rnea_program
from irb140.arms import planar_2link
from irb140.rnea import rnea


@pytest.mark.parametrize("name", ["paper", "datasheet"])
def test_generated_functions_equal_the_numeric_rnea(irb140_models, name, rng):
    model = irb140_models[name]
    numeric = model.numeric()
    q, qd, qdd = rng.uniform(-np.pi, np.pi, size=(3, 6, 500))
    reference = rnea(model.robot, q, qd, qdd)
    np.testing.assert_allclose(numeric.tau(q, qd, qdd), reference, rtol=1e-12, atol=1e-11)
    assembled = np.einsum("ijk,jk->ik", numeric.M(q), qdd) + numeric.Cqd(q, qd) + numeric.G(q)
    np.testing.assert_allclose(assembled, reference, rtol=1e-12, atol=1e-11)
    single = numeric.tau(q[:, 0], qd[:, 0], qdd[:, 0])
    assert single.shape == (6,)
    np.testing.assert_allclose(single, reference[:, 0], rtol=1e-12, atol=1e-11)
    assert numeric.M(q[:, 0]).shape == (6, 6)


@pytest.mark.parametrize("name", ["paper", "datasheet"])
def test_generated_tau_stays_under_600_operations(irb140_models, name):
    assert irb140_models[name].numeric().operation_counts["tau"] < 600


def test_straight_line_program_is_far_smaller_than_the_expanded_model(irb140_models):
    from irb140.codegen import expression_program
    model = irb140_models["datasheet"]
    expanded = expression_program(list(model.tau()), model.q, inputs=("q", "qd", "qdd"))
    assert rnea_program(model.robot).operation_count * 4 < expanded.operation_count


def test_constant_outputs_broadcast_over_a_batch():
    numeric = __import__("irb140.derivation", fromlist=["derive"]).derive(planar_2link()).numeric()
    M = numeric.M(np.zeros((2, 5)))
    assert M.shape == (2, 2, 5)
    np.testing.assert_allclose(M[1, 1], 0.35)


def test_generated_functions_check_their_input(irb140_models):
    numeric = irb140_models["paper"].numeric()
    with pytest.raises(ValueError, match=r"q: expected shape \(6,\)"):
        numeric.G(np.zeros(5))
    with pytest.raises(ValueError, match="qd: contains NaN"):
        numeric.Cqd(np.zeros(6), np.full(6, np.nan))
    with pytest.raises(ValueError, match="shapes differ"):
        numeric.tau(np.zeros(6), np.zeros((6, 2)), np.zeros(6))
    with pytest.raises(ValueError, match="backend: 'cuda' is not available"):
        irb140_models["paper"].numeric(backend="cuda")


@pytest.mark.parametrize("name", ["paper", "datasheet"])
def test_compiled_backend_equals_numpy(irb140_models, name, rng):
    model = irb140_models[name]
    compiled, reference = model.numeric(backend="c"), model.numeric()
    assert compiled.backend == "c"
    q, qd, qdd = rng.uniform(-np.pi, np.pi, size=(3, 6, 10_000))
    for function, args in (("tau", (q, qd, qdd)), ("Cqd", (q, qd)), ("G", (q,)), ("M", (q[:, :100],))):
        got, want = getattr(compiled, function)(*args), getattr(reference, function)(*args)
        assert got.shape == want.shape
        scale = np.abs(want).max()
        assert np.abs(got - want).max() <= 1e-12 * scale
    single = compiled.tau(q[:, 0], qd[:, 0], qdd[:, 0])
    np.testing.assert_allclose(single, reference.tau(q[:, 0], qd[:, 0], qdd[:, 0]), rtol=1e-12, atol=1e-12)


def test_one_state_calls_through_the_extension_equal_the_ctypes_route_and_fall_back_for_anything_else(
        irb140_models, rng):
    from irb140.native import single_call_module
    model = irb140_models["datasheet"]
    compiled, reference = model.numeric(backend="c"), model.numeric()
    if single_call_module() is None:
        pytest.skip("no Python or NumPy C headers here: one-state calls go through ctypes")
    assert set(compiled.single) == {"M", "G", "Cqd", "tau", "accel", "rk4", "accel_driven", "rk4_driven"}
    q, qd, qdd = rng.uniform(-2.0, 2.0, (3, 6))
    for name, args in (("tau", (q, qd, qdd)), ("Cqd", (q, qd)), ("G", (q,)), ("M", (q,))):
        fast = compiled.single[name](*args)
        assert type(fast) is np.ndarray and fast.shape == compiled.functions[name](*args).shape
        np.testing.assert_array_equal(fast, compiled.functions[name](*args))  # the same C function, via ctypes
        np.testing.assert_allclose(getattr(compiled, name)(*args), getattr(reference, name)(*args), atol=1e-11)
        assert compiled.single[name](*[list(a) for a in args]) is None  # not arrays: the checked route answers
        # lists, float32, strided views and integers all reach the same answer through that route
        for variant in ([list(a) for a in args], [a.astype(np.float32).astype(np.float64) for a in args],
                        [np.repeat(a, 2)[::2] for a in args]):
            np.testing.assert_allclose(getattr(compiled, name)(*variant), getattr(reference, name)(*variant),
                                       atol=1e-11)
    assert compiled.single["tau"](q, qd) is None and compiled.single["tau"](q[:5], qd[:5], qdd[:5]) is None
    assert compiled.single["rk4"](q, qd, qdd, 1) is None  # the step must be a float
    with pytest.raises(ValueError, match="qdd: expected shape \\(6,\\)"):
        compiled.tau(q, qd, qdd[:5])
    with pytest.raises(ValueError, match="qd: contains NaN"):
        compiled.tau(q, np.full(6, np.nan), qdd)
    batch = rng.uniform(-2.0, 2.0, (3, 6, 7))
    np.testing.assert_allclose(compiled.tau(*batch), reference.tau(*batch), atol=1e-11)  # batches: unchanged


def test_without_a_compiler_the_numpy_backend_is_used(irb140_models, monkeypatch, tmp_path):
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))  # a PATH with no compiler on it
    from dataclasses import replace
    model = replace(irb140_models["paper"], method="a fresh copy")  # whose functions are not made yet
    with pytest.warns(UserWarning, match="compiled backend unavailable .*no C compiler found"):
        numeric = model.numeric(backend="c")
    assert numeric.backend == "numpy"
    assert numeric.tau(np.zeros(6), np.zeros(6), np.zeros(6)).shape == (6,)


@pytest.mark.parametrize("backend", ["numpy", "c"])
@pytest.mark.parametrize("factor", [0, 3])
def test_a_wrong_coriolis_term_fails_the_checks(irb140_models, backend, factor):
    from dataclasses import replace
    from irb140.verify import check_model
    model = irb140_models["datasheet"]
    assert all(check.passed for check in check_model(model, backend=backend))
    wrong = replace(model, Cqd=model.Cqd * factor)
    failed = {check.name for check in check_model(wrong, backend=backend) if not check.passed}
    assert failed == {"the model's M qdd + C qd + G equals the numeric RNEA",
                      "the generated tau program equals the model"}, failed


def test_numeric_functions_evaluate_the_models_own_expressions(irb140_models, rng):
    from dataclasses import replace
    model = irb140_models["paper"]
    q, qd = rng.uniform(-1, 1, size=(2, 6))
    doubled = replace(model, Cqd=model.Cqd * 2, G=model.G * 2)
    np.testing.assert_allclose(doubled.numeric().Cqd(q, qd), 2 * model.numeric().Cqd(q, qd), rtol=1e-12)
    np.testing.assert_allclose(doubled.numeric("c").G(q), 2 * model.numeric().G(q), rtol=1e-12, atol=1e-12)


def _array_kinds(a):
    """(label, the values of ``a`` as that kind of array NumPy can make, whether it must be refused)."""
    unaligned = np.frombuffer(bytearray(a.nbytes + 1), dtype=np.float64, offset=1, count=a.size)
    unaligned[:] = a
    read_only = a.copy()
    read_only.flags.writeable = False

    class Subclass(np.ndarray):
        pass

    class ArrayLike:
        def __array__(self, dtype=None, copy=None):
            return a.copy()

    return [("native", a.copy(), False), ("big-endian", a.astype(">f8"), False),
            ("byte-swapped view", a.byteswap().view(a.dtype.newbyteorder()), False),
            ("unaligned", unaligned, False), ("strided", np.repeat(a, 2)[::2], False),
            ("reversed", a[::-1].copy()[::-1], False), ("read-only", read_only, False),
            ("subclass", a.copy().view(Subclass), False), ("unmasked masked array", np.ma.masked_array(a), False),
            ("__array__ object", ArrayLike(), False), ("float32", a.astype(np.float32), False),
            ("integers", np.round(a).astype(np.int64), False), ("list", a.tolist(), False),
            ("masked entry", np.ma.masked_array(a, mask=np.arange(a.size) == 2), True),
            ("0-d", np.array(a[0]), True), ("matrix", np.asmatrix(a), True)]


def _reference_value(a):
    """What a kind of array means: its values as native float64 (the refusals aside)."""
    return np.asarray(a, dtype=np.float64).reshape(-1) if np.ndim(a) else a


@pytest.mark.filterwarnings("ignore:the matrix subclass:PendingDeprecationWarning")
def test_every_one_state_call_reads_each_kind_of_numpy_array_as_the_numpy_backend_does(irb140_models, rng):
    """Byte order, alignment, strides, subclasses, masks, 0-d, read-only and __array__ objects: each
    one-state call of the C backend (its extension, its ctypes route and its checked route) gives
    the NumPy backend's answer or the same refusal, never a misread number (a big-endian array once
    gave tau off by 5e234)."""
    from irb140.drives import drive_train, with_drives
    model = irb140_models["datasheet"]
    compiled, reference = model.numeric(backend="c"), model.numeric()
    drives = drive_train(6, viscous=0.5, coulomb=1.0, gear_ratio=50.0, rotor_inertia=1e-4)
    driven_c, driven_numpy = with_drives(compiled, drives), with_drives(reference, drives)
    q, qd, qdd = rng.uniform(-2.0, 2.0, (3, 6))
    tau = reference.tau(q, qd, qdd)
    h = 1e-3

    def rk4(accel, q0, qd0, torque):  # the classical step from the NumPy backend's forward dynamics
        k1q, k1v = qd0, accel(q0, qd0, torque)
        k2q, k2v = qd0 + h / 2 * k1v, accel(q0 + h / 2 * k1q, qd0 + h / 2 * k1v, torque)
        k3q, k3v = qd0 + h / 2 * k2v, accel(q0 + h / 2 * k2q, qd0 + h / 2 * k2v, torque)
        k4q, k4v = qd0 + h * k3v, accel(q0 + h * k3q, qd0 + h * k3v, torque)
        return (q0 + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q), qd0 + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v))

    calls = {"tau": (3, lambda f, *x: f.tau(*x)), "M": (1, lambda f, *x: f.M(*x)), "G": (1, lambda f, *x: f.G(*x)),
             "Cqd": (2, lambda f, *x: f.Cqd(*x)), "accel": (3, lambda f, *x: f.accel(*x)),
             "driven accel": (3, None)}
    for label, _, refused in _array_kinds(q):
        for name, (count, call) in calls.items():
            values = (q, qd, tau if "accel" in name else qdd)[:count]
            # the kind under test in each argument place in turn, the others plain
            for place in range(count):
                args = list(values)
                args[place] = next(kind for kind_label, kind, _ in _array_kinds(values[place]) if kind_label == label)
                fast, slow = (driven_c, driven_numpy) if name == "driven accel" else (compiled, reference)
                caller = (lambda f, *x: f.accel(*x)) if call is None else call
                if refused:
                    with pytest.raises(ValueError):
                        caller(fast, *args)
                    with pytest.raises(ValueError):
                        caller(slow, *args)
                    continue
                want = caller(slow, *[_reference_value(a) for a in args])
                got = caller(fast, *args)
                assert type(got) is np.ndarray and got.dtype == np.float64, (label, name, place)
                np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-10, err_msg=f"{label}: {name}, argument {place}")
        if not refused:  # one Runge-Kutta step, with and without the drives, the kind in every argument
            args = [next(kind for kind_label, kind, _ in _array_kinds(v) if kind_label == label) for v in (q, qd, tau)]
            for fast, slow in ((compiled, reference), (driven_c, driven_numpy)):
                step = fast.rk4_step(*args, h)
                want = rk4(slow.accel, *[_reference_value(a) for a in args])
                if step is not None:  # None: no compiled step for this input, the simulator's NumPy route takes it
                    np.testing.assert_allclose(step[0], want[0], rtol=1e-10, atol=1e-12, err_msg=label)
                    np.testing.assert_allclose(step[1], want[1], rtol=1e-10, atol=1e-10, err_msg=label)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf, 1e308])
def test_forward_dynamics_refuses_a_torque_beyond_the_finite_numbers_on_every_backend(irb140_models, bad):
    """accel and the driven accel said NaN on the C backend where NumPy refused: one behaviour now."""
    from irb140.drives import drive_train, with_drives
    model = irb140_models["datasheet"]
    tau = np.full(6, bad)
    message = "tau: contains NaN or infinity" if not np.isfinite(bad) else "tau: the acceleration it gives"
    for numeric in (model.numeric(backend="c"), model.numeric()):
        for dynamics in (numeric, with_drives(numeric, drive_train(6, viscous=0.1))):
            with pytest.raises(ValueError, match=message):
                dynamics.accel(np.zeros(6), np.zeros(6), tau)
            assert dynamics.rk4_step(np.zeros(6), np.zeros(6), tau, 1e-3) is None  # the checked route says why


@pytest.mark.parametrize("which", ["random 4", "random 5 modified", "stanford (prismatic)"])
def test_horner_programs_equal_their_terms_summed_one_by_one(which, rng):
    """The factored program of each entry (M, C qd, G) is the same polynomial as its canonical
    terms summed one by one, in far fewer operations than the terms written out."""
    from fractions import Fraction
    from irb140.arms import random_chain
    from irb140.codegen import compile_source, numpy_source, polynomial_program
    from irb140.derivation import derive
    from test_prismatic import stanford
    robot = {"random 4": lambda: random_chain(4, seed=3), "random 5 modified": lambda: random_chain(5, seed=8, convention="modified"),
             "stanford (prismatic)": stanford}[which]()
    model = derive(robot, count_ops=False)
    trig, n = model.robot.ring(), model.dof
    entries = sorted(model.polynomials, key=str)
    program = polynomial_program(trig, [model.polynomials[key] for key in entries], inputs=("q", "qd", "qdd"))
    function = compile_source(numpy_source("f", program, n, (len(entries),)), "f")
    q, qd, qdd = rng.uniform(-1.5, 1.5, (3, n))
    generators = np.concatenate([np.sin(q), np.cos(q), qd, qdd, q[list(trig.prismatic)]])
    summed = [sum(float(c) * np.prod(generators ** np.array(e)) for e, c in trig.terms(model.polynomials[key]))
              for key in entries]
    np.testing.assert_allclose(function(q, qd, qdd), summed, rtol=1e-11, atol=1e-11)
    written_out = sum(sum(e) + 1 for key in entries for e, c in trig.terms(model.polynomials[key]))
    assert program.operation_count < written_out / 2
    assert all(isinstance(c, Fraction) for key in entries for _, c in trig.terms(model.polynomials[key]))


@pytest.mark.parametrize("keep_bytes", [256 * 1024, 64], ids=["blocks of 64", "blocks of 1"])
def test_a_large_model_compiles_in_parts_that_together_equal_the_numpy_backend(monkeypatch, tmp_path, rng, capsys,
                                                                              keep_bytes):
    """Beyond PART_OPERATIONS a function's code is cut into consecutive parts in their own
    translation units, compiled side by side and called in turn, the values one part passes to
    the next kept per block: the same numbers, batch and one state, as NumPy, in exactly the
    program's operations; and a compile that large says so on stderr."""
    import irb140.codegen as codegen
    from irb140.arms import random_chain
    from irb140.derivation import derive
    monkeypatch.setenv("IRB140_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(codegen, "PART_OPERATIONS", 30)
    monkeypatch.setattr(codegen, "KEEP_BYTES", keep_bytes)  # 64 bytes: blocks of one sample
    monkeypatch.setattr(codegen, "SAY_COMPILING_ABOVE", 100)
    model = derive(random_chain(4, seed=5), count_ops=False)
    units, counts = codegen.c_units(model)
    whole = codegen.model_programs(model)
    assert len(units) > 3 and counts == {name: program.operation_count for name, (program, _) in whole.items()}
    block = re.search(r"long Cqd\(.*?start \+= (\d+)\)", units[0], re.S).group(1)  # the caller of C qd's parts
    assert block == ("64" if keep_bytes > 1024 else "1")
    compiled, reference = model.numeric(backend="c"), model.numeric()
    if compiled.backend != "c":
        pytest.skip("no C compiler here")
    assert "compiling the C backend" in capsys.readouterr().err
    q, qd = rng.uniform(-2.0, 2.0, (2, 4, 300))
    for name, args in (("M", (q,)), ("Cqd", (q, qd)), ("G", (q,))):
        np.testing.assert_allclose(getattr(compiled, name)(*args), getattr(reference, name)(*args), rtol=1e-12, atol=1e-12)
        one = [a[:, 7].copy() for a in args]
        np.testing.assert_allclose(getattr(compiled, name)(*one), getattr(reference, name)(*one), rtol=1e-12, atol=1e-12)
    with pytest.raises(ValueError, match="qd: contains NaN"):
        compiled.Cqd(q, np.where(np.arange(300) == 5, np.nan, qd))


def test_several_translation_units_are_compiled_side_by_side_into_one_checked_library(tmp_path):
    import ctypes
    from irb140.native import CompilerMissing, compile_library, find_compiler
    if find_compiler() is None:
        pytest.skip("no C compiler here")
    library = compile_library(["long first(void) { return 1; }", "long second(void) { return 2; }",
                               "long third(void) { return 3; }"], tmp_path)
    for name, value in (("first", 1), ("second", 2), ("third", 3)):
        getattr(library, name).restype = ctypes.c_long
        assert getattr(library, name)() == value
    with pytest.raises(CompilerMissing, match="(?s)could not build.*generated_1.c.*error"):
        compile_library(["long fine(void) { return 1; }", "long broken(void) { return }"], tmp_path)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".build.")]  # no work folder left behind


@pytest.mark.parametrize("which", ["random 5 modified", "stanford (prismatic)", "datasheet"])
def test_the_recorded_rnea_program_is_the_rnea_with_and_without_its_inertial_and_gravity_terms(which, rng):
    """The tape records rnea_generic's own arithmetic: tau, and C qd (no qdd, no gravity), equal
    the numeric RNEA for classic and modified DH, revolute and prismatic joints."""
    from irb140.arms import datasheet, random_chain
    from irb140.codegen import compile_source, numpy_source
    from test_prismatic import stanford
    robot = {"random 5 modified": lambda: random_chain(5, seed=8, convention="modified"), "stanford (prismatic)": stanford,
             "datasheet": datasheet}[which]()
    n = robot.dof
    q, qd, qdd = rng.uniform(-1.5, 1.5, (3, n))
    full = compile_source(numpy_source("tau", rnea_program(robot), n, (n,)), "tau")
    np.testing.assert_allclose(full(q, qd, qdd), rnea(robot, q, qd, qdd), rtol=1e-12, atol=1e-12)
    coriolis = compile_source(numpy_source("cqd", rnea_program(robot, accelerations=False, gravity=False), n, (n,)), "cqd")
    np.testing.assert_allclose(coriolis(q, qd), rnea(robot, q, qd, np.zeros(n), gravity=[0, 0, 0]), rtol=1e-12, atol=1e-12)


PARTS_ON_SMALL_STACKS = """
import numpy as np
import irb140.codegen as codegen
from irb140.arms import datasheet
from irb140.derivation import derive
codegen.PART_OPERATIONS = 300  # the IRB 140's C qd in 9 parts: 17,536 values per block pass between them
model = derive(datasheet(), count_ops=False)
compiled, reference = model.numeric("c"), model.numeric()
q, qd = np.random.default_rng(0).uniform(-1, 1, (2, 6, 10000))  # over 4096: both threads
print(compiled.backend, float(np.abs(compiled.Cqd(q, qd) - reference.Cqd(q, qd)).max()),
      float(np.abs(compiled.Cqd(q[:, 0], qd[:, 0]) - reference.Cqd(q[:, 0], qd[:, 0])).max()))
"""


def test_parts_keep_their_values_off_the_threads_small_stacks(tmp_path):
    """The values one part passes to the next are not on an OpenMP thread's stack, which may be small
    (OMP_STACKSIZE, musl's 128 kB): a batch on two threads with 64 kB stacks used to end the process."""
    environment = {**os.environ, "IRB140_CACHE_DIR": str(tmp_path), "OMP_STACKSIZE": "64K", "OMP_NUM_THREADS": "2"}
    result = subprocess.run([sys.executable, "-c", PARTS_ON_SMALL_STACKS], capture_output=True, text=True,
                            env=environment, timeout=600)
    assert result.returncode == 0, f"the process died ({result.returncode}): {result.stderr[-1500:]}"
    backend, batch, one = result.stdout.split()
    if backend != "c":
        pytest.skip("no C compiler here")
    assert float(batch) < 1e-12 and float(one) < 1e-12
