"""The derived model: physical identities, agreement with the RNEA, the three levels, the tasks."""

import numpy as np
import pytest
import sympy as sp

from irb140.dynamics_model import DynamicsModel
from irb140.tasks import assemble, run_sequential, task_list
from irb140.derivation import derive
from irb140.arms import paper, planar_2link, random_chain
from irb140.robot import robot_from_rows, to_modified
from irb140.ring import TrigRing
from irb140.rnea import rnea
from irb140.verify import joint1_parallel_to_gravity

NAMES = ["paper", "datasheet"]


def lambdified(model: DynamicsModel):
    """SymPy's own lambdify of the model's expressions: a route independent of irb140.codegen."""
    args = (model.q, model.qd)
    return (sp.lambdify(args, model.M, "numpy"), sp.lambdify(args, model.Cqd, "numpy"),
            sp.lambdify(args, model.G, "numpy"))


@pytest.mark.parametrize("name", NAMES)
def test_mass_matrix_is_symmetric_and_positive_definite(irb140_models, name, rng):
    model = irb140_models[name]
    assert model.M == model.M.T
    M = model.numeric().M(rng.uniform(-np.pi, np.pi, size=(6, 200)))
    eigenvalues = np.linalg.eigvalsh(np.moveaxis(M, -1, 0))
    assert eigenvalues.min() > 0


@pytest.mark.parametrize("name", NAMES)
def test_gravity_torque_of_vertical_joint_1_is_exactly_zero(irb140_models, name):
    model = irb140_models[name]
    assert joint1_parallel_to_gravity(model)
    assert model.G[0] == 0
    assert model.G[1] != 0


@pytest.mark.parametrize("name", NAMES)
def test_model_equals_numeric_rnea(irb140_models, name, rng):
    model = irb140_models[name]
    M_f, C_f, G_f = lambdified(model)
    for _ in range(20):
        q, qd, qdd = rng.uniform(-np.pi, np.pi, size=(3, 6))
        tau = np.asarray(M_f(q, qd), dtype=float) @ qdd + np.ravel(C_f(q, qd)) + np.ravel(G_f(q, qd))
        reference = rnea(model.robot, q, qd, qdd)
        np.testing.assert_allclose(tau, reference, rtol=1e-10, atol=1e-10)


def test_two_link_model_is_the_textbook_closed_form():
    model = derive(planar_2link(l1="1", lc1="0.5", lc2="0.5", m1="1", m2="1", i1="0.1", i2="0.1", g="9.81"))
    q1, q2 = model.q
    qd1, qd2 = model.qd
    h = -sp.Rational(1, 2) * sp.sin(q2)  # -m2 l1 lc2 sin q2
    expected_M = sp.Matrix([[sp.Rational(17, 10) + sp.cos(q2), sp.Rational(7, 20) + sp.cos(q2) / 2],
                            [sp.Rational(7, 20) + sp.cos(q2) / 2, sp.Rational(7, 20)]])
    expected_C = sp.Matrix([h * qd2**2 + 2 * h * qd1 * qd2, -h * qd1**2])
    g = sp.Rational(981, 100)
    expected_G = sp.Matrix([sp.Rational(3, 2) * g * sp.cos(q1) + g / 2 * sp.cos(q1 + q2), g / 2 * sp.cos(q1 + q2)])
    for got, want in ((model.M, expected_M), (model.Cqd, expected_C), (model.G, expected_G)):
        assert sp.simplify(sp.expand_trig(got - want)) == sp.zeros(*want.shape)
    # the textbook writes these in sums of angles: the readable level gives them letter for letter
    readable = derive(planar_2link(), simplify="readable")
    for got, want in ((readable.M, expected_M), (readable.Cqd, expected_C), (readable.G, expected_G)):
        assert got == want.applyfunc(sp.expand)


@pytest.mark.parametrize("name", NAMES)
def test_power_identity_along_a_smooth_path(irb140_models, name):
    # qd^T (M qdd + C qd) = d/dt (1/2 qd^T M qd): with g = 0, the joint power feeds kinetic energy
    model = irb140_models[name]
    numeric = model.numeric()
    t = np.linspace(0, 1, 2001)
    k = np.arange(1, 7)[:, None]
    q = 0.8 * np.sin(k * t + 0.3 * k)
    qd = 0.8 * k * np.cos(k * t + 0.3 * k)
    qdd = -0.8 * k**2 * np.sin(k * t + 0.3 * k)
    M = numeric.M(q)
    power = np.einsum("ik,ik->k", qd, np.einsum("ijk,jk->ik", M, qdd) + numeric.Cqd(q, qd))
    kinetic = 0.5 * np.einsum("ik,ijk,jk->k", qd, M, qd)
    dt = t[1] - t[0]
    derivative = np.gradient(kinetic, dt, edge_order=2)
    scale = np.abs(power).max()
    assert np.abs(power - derivative)[5:-5].max() < 1e-5 * scale


@pytest.mark.parametrize("robot", [planar_2link(), paper(), random_chain(3, seed=5)], ids=lambda r: r.name)
def test_coriolis_matrix_reproduces_cqd_and_makes_mdot_minus_2c_skew(robot):
    model = derive(robot, count_ops=False)
    C = model.coriolis_matrix()
    assert sp.expand(C * sp.Matrix(model.qd) - model.Cqd) == sp.zeros(robot.dof, 1)
    n = robot.dof
    Mdot = sp.Matrix(n, n, lambda i, j: sum(sp.diff(model.M[i, j], model.q[k]) * model.qd[k] for k in range(n)))
    N = sp.lambdify((model.q, model.qd), Mdot - 2 * C, "numpy")
    rng = np.random.default_rng(3)
    for _ in range(10):
        value = np.asarray(N(*rng.uniform(-np.pi, np.pi, size=(2, n))), dtype=float)
        np.testing.assert_allclose(value + value.T, 0, atol=1e-12)
    assert np.abs(value).max() > 1e-3  # N itself is not zero: the identity is not trivially true


def test_all_levels_agree_numerically(rng):
    robot = random_chain(3, seed=11)
    models = {level: derive(robot, simplify=level, count_ops=False)
              for level in ("none", "canonical", "readable", "trigsimp")}
    for _ in range(10):
        q, qd = rng.uniform(-np.pi, np.pi, size=(2, 3))
        values = {}
        for level, model in models.items():
            M_f, C_f, G_f = lambdified(model)
            values[level] = np.concatenate([np.ravel(M_f(q, qd)), np.ravel(C_f(q, qd)), np.ravel(G_f(q, qd))])
        np.testing.assert_allclose(values["none"], values["canonical"], rtol=1e-11, atol=1e-12)
        np.testing.assert_allclose(values["readable"], values["canonical"], rtol=1e-11, atol=1e-12)
        np.testing.assert_allclose(values["trigsimp"], values["canonical"], rtol=1e-11, atol=1e-12)


def test_readable_level_uses_sums_of_angles():
    model = derive(planar_2link(), simplify="readable")
    assert model.G[0].has(sp.cos(model.q[0] + model.q[1]))
    assert derive(planar_2link(), simplify="trigsimp").G[0].has(sp.cos(model.q[0] + model.q[1]))


def test_the_sum_of_angles_form_is_unique_whatever_the_route():
    robot = random_chain(4, seed=9)
    readable = derive(robot, simplify="readable", count_ops=False)
    for other in (derive(robot, simplify="readable", granularity="entries", count_ops=False),
                  derive(to_modified(robot), simplify="readable", count_ops=False)):
        assert other.M == readable.M and other.Cqd == readable.Cqd and other.G == readable.G


def test_canonical_form_is_unique_across_granularity_and_convention():
    robot = random_chain(4, seed=9)
    columns = derive(robot, granularity="columns", count_ops=False)
    entries = derive(robot, granularity="entries", count_ops=False)
    modified = derive(to_modified(robot), count_ops=False)
    for other in (entries, modified):
        assert other.M == columns.M and other.Cqd == columns.Cqd and other.G == columns.G


def test_assemble_refuses_an_incomplete_set_of_results():
    robot = planar_2link()
    results = run_sequential(robot, task_list(2, "entries"), "canonical")
    with pytest.raises(ValueError, match=r"incomplete derivation: no result for M\[2,1\]"):
        assemble(robot, [r for r in results if r.task.label != "M[2; 1]"], "canonical", "test")


def test_task_lists_cover_every_entry_once():
    n = 6
    columns, entries = task_list(n, "columns"), task_list(n, "entries")
    assert len(columns) == n + 2
    assert len(entries) == n * (n + 1) // 2 + n + n * n * (n + 1) // 2
    m_entries = [(i, t.column) for t in entries if t.quantity == "M" for i in t.rows]
    assert sorted(m_entries) == sorted((i, j) for j in range(n) for i in range(j, n))
    with pytest.raises(ValueError, match="granularity"):
        task_list(n, "rows")


def test_canonical_needs_rational_trigonometry():
    robot = robot_from_rows("odd twist", [[0.1, 0, 0.3, 0]], [1], [[0, 0, 0]], [[1, 1, 1]])
    with pytest.raises(ValueError, match="link 1 alpha: 3/10 is not a multiple of pi/2.*simplify='none'"):
        derive(robot)
    assert derive(robot, simplify="none").M.shape == (1, 1)


def test_a_symbolic_twist_is_a_clear_error_not_a_polynomial_error():
    alpha = sp.Symbol("alpha1", real=True)
    robot = robot_from_rows("symbolic twist", [[0.1, 0, alpha, 0]], [1], [[0, 0, 0]], [[1, 1, 1]])
    with pytest.raises(ValueError, match="link 1 alpha: alpha1 is not a multiple of pi/2"):
        derive(robot)


def test_a_derivation_estimated_at_hours_is_refused_before_it_starts():
    import time
    from irb140.derivation import DerivationTooLong
    start = time.perf_counter()
    with pytest.raises(DerivationTooLong, match=r"a 'canonical' derivation of 16 joints is estimated at about \d+ h"
                                                r".*allow_long=True"):
        derive(random_chain(16))
    assert time.perf_counter() - start < 5


def test_each_level_has_its_own_law_above_the_measured_growth_study():
    """The estimate behind the refusal, level by level, against the dense chains of the stored growth
    study (results/bench.json): never below a measurement of a second or more, at most 20 times above."""
    import json
    from pathlib import Path
    from irb140.study.bench import growth_chain
    from irb140.derivation import estimated_seconds
    study = json.loads((Path(__file__).parent.parent / "results" / "bench.json").read_text())["growth"]["levels"]
    compared = {}
    for level in ("canonical", "none", "readable", "trigsimp"):
        for entry in study[level]:
            if entry.get("seconds", 0) >= 1.0:
                estimate = estimated_seconds(growth_chain(entry["n"]), level)
                assert entry["seconds"] <= estimate <= 20 * entry["seconds"], (level, entry["n"], entry["seconds"], estimate)
                compared[level] = compared.get(level, 0) + 1
    assert set(compared) == {"canonical", "none", "readable", "trigsimp"}, compared


def test_a_long_readable_derivation_is_refused_by_the_readable_law():
    """random_chain(11) took past 11 minutes at the readable level while the canonical law put it at
    seconds; random_chain(10) (206 s measured) stays allowed."""
    import time
    from irb140.derivation import DerivationTooLong, estimated_seconds
    start = time.perf_counter()
    with pytest.raises(DerivationTooLong, match=r"a 'readable' derivation of 11 joints is estimated at about \d+ min"):
        derive(random_chain(11), simplify="readable")
    assert time.perf_counter() - start < 15
    assert 206 <= estimated_seconds(random_chain(10), "readable") < 600


def test_unknown_level_is_refused():
    with pytest.raises(ValueError, match="simplify: 'fast' is not one of"):
        derive(planar_2link(), simplify="fast")


def test_operation_counts_are_reported():
    model = derive(planar_2link())
    assert model.sizes["total"] == model.sizes["M"] + model.sizes["Cqd"] + model.sizes["G"] > 0
    assert set(model.timings) >= {"M", "G", "Cqd", "total"}


def evaluate_terms(terms, values):
    """A canonical polynomial at numbers (its terms, in the ring's generator order) with NumPy alone."""
    if not terms:
        return 0.0
    exponents = np.array([e for e, _, _ in terms], dtype=float)
    coefficients = np.array([num / den for _, num, den in terms])
    return float(np.prod(np.power(values, exponents), axis=1) @ coefficients)


def test_the_panda_in_modified_dh_equals_the_numeric_rnea(rng):
    from irb140.arms import panda
    model = derive(panda(), count_ops=False)
    trig = TrigRing(7)
    assert model.G[0] == 0  # joint 1 vertical
    assert model.sizes["terms"] > 10_000
    for _ in range(3):
        q, qd, qdd = rng.uniform(-2, 2, size=(3, 7))
        values = np.concatenate([np.sin(q), np.cos(q), qd, qdd])
        entry = lambda *key: evaluate_terms(trig.to_terms(model.polynomials[key]), values)  # noqa: E731
        M = np.array([[entry("M", max(i, j), min(i, j)) for j in range(7)] for i in range(7)])
        tau = M @ qdd + np.array([entry("Cqd", i) + entry("G", i) for i in range(7)])
        np.testing.assert_allclose(tau, rnea(model.robot, q, qd, qdd), rtol=1e-10, atol=1e-10)
        assert np.linalg.eigvalsh(M).min() > 0


def test_operation_counts_from_the_polynomials_equal_sympys_count_ops():
    """The canonical model counts from its terms; the same model without polynomials counts the
    SymPy expressions: the two must agree entry for entry."""
    from dataclasses import replace

    from irb140.dynamics_model import operation_counts
    model = derive(paper(), count_ops=False)
    assert model.polynomials is not None
    from_terms = operation_counts(model)
    from_expressions = operation_counts(replace(model, M=model.M, Cqd=model.Cqd, G=model.G))
    assert from_terms == from_expressions, (from_terms, from_expressions)
    assert from_terms["total"] > 1000


def test_a_canonical_task_result_travels_as_plain_terms_and_comes_back_equal():
    import pickle

    from irb140.tasks import run_task
    robot = paper()
    result = run_task(robot, task_list(6)[0], "canonical")
    back = pickle.loads(pickle.dumps(result))
    assert back.entries.keys() == result.entries.keys()
    assert all(back.entries[key] == result.entries[key] for key in result.entries)
    assert len(back.entries[("M", 0, 0)]) > 10


def test_a_task_of_an_unknown_level_or_a_list_for_no_joints_is_refused():
    from irb140.tasks import run_task, task_list
    with pytest.raises(ValueError, match="simplify: 'bogus' is not one of"):
        run_task(planar_2link(), task_list(2)[0], "bogus")  # it silently ran trigsimp
    for bad in (-1, 0, 2.5, True):
        with pytest.raises(ValueError, match="n: expected a whole number of joints >= 1"):
            task_list(bad)


def test_a_long_sequential_derivation_says_how_far_it_is_and_a_quick_one_says_nothing(capsys, monkeypatch):
    import irb140.progress
    derive(planar_2link(), progress=True)
    assert capsys.readouterr().err == ""  # well within the delay: no bar at all
    monkeypatch.setattr(irb140.progress, "SHOW_AFTER_S", 0.0)  # as if every task took long
    derive(planar_2link(), progress=True)
    shown = capsys.readouterr().err
    assert "sequential (canonical)" in shown and "4/4" in shown
    derive(planar_2link(), progress=False)
    assert capsys.readouterr().err == ""
