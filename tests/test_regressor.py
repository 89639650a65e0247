"""Symbolic inertial parameters and the regressor tau = Y(q, qd, qdd) pi."""

from dataclasses import replace

import numpy as np
import pytest
import sympy as sp

from irb140.derivation import derive
from irb140.robot import barycentric_parameters, parameter_values, robot_from_rows, symbolic_robot, to_modified
from irb140.arms import datasheet, planar_2link, random_chain
from irb140.regressor import base_parameter_count, numeric_regressor, regressor
from irb140.rnea import rnea


def with_mass_properties(geometry, masses_from):
    """``geometry``'s DH rows with the masses, centres of mass and inertias of another robot."""
    links = tuple(replace(g, mass=m.mass, com=m.com, inertia=m.inertia)
                  for g, m in zip(geometry.links, masses_from.links))
    return replace(geometry, links=links)


def test_symbolic_irb140_model_gives_back_the_numeric_model_exactly(irb140_models):
    robot = datasheet()
    symbolic = symbolic_robot(robot, lengths=True)
    assert len(symbolic.parameter_symbols()) == 60 + 5  # ten per link; a1, a2, d1, d4, d6
    model = derive(symbolic, count_ops=False)
    assert model.G[0] == 0  # joint 1 is vertical whatever the masses
    numeric = model.subs(parameter_values(robot, lengths=True))
    expected = irb140_models["datasheet"]
    assert numeric.M == expected.M
    assert numeric.Cqd == expected.Cqd
    assert numeric.G == expected.G
    assert numeric.robot.key() == robot.key()


def test_symbolic_robot_substitutes_back_to_the_same_numbers():
    robot = random_chain(4, seed=5)
    for lengths in (False, True):
        assert symbolic_robot(robot, lengths).subs(parameter_values(robot, lengths)).key() == robot.key()


def test_other_parameter_values_give_that_robots_model():
    """Substituting another robot's mass properties is the same as deriving that robot."""
    geometry, masses = random_chain(3, seed=1), random_chain(3, seed=2)
    target = with_mass_properties(geometry, masses)
    model = derive(symbolic_robot(geometry), count_ops=False).subs(parameter_values(target))
    expected = derive(target, count_ops=False)
    assert (model.M, model.Cqd, model.G) == (expected.M, expected.Cqd, expected.G)


@pytest.mark.parametrize("convention", ["classic", "modified"])
def test_regressor_reproduces_tau_at_random_states_and_parameters(convention, rng):
    geometry = random_chain(5, seed=11)
    if convention == "modified":
        geometry = to_modified(geometry)
    for seed in (21, 22):
        masses = random_chain(5, seed=seed)
        if convention == "modified":
            masses = to_modified(masses)
        target = with_mass_properties(geometry, masses)
        pi = np.array([float(x) for link in target.links for x in barycentric_parameters(link)])
        q, qd, qdd = rng.uniform(-2, 2, size=(3, 5, 40))
        Y = numeric_regressor(geometry, q, qd, qdd)
        tau = np.einsum("ipk,p->ik", Y, pi)
        expected = rnea(target, q, qd, qdd)  # centre-of-mass form of the RNEA
        assert np.max(np.abs(tau - expected)) < 1e-10 * np.max(np.abs(expected))


def test_symbolic_regressor_agrees_with_the_model_and_the_numeric_route(rng):
    robot = random_chain(4, seed=7)
    Y = regressor(robot)
    assert Y.Y.shape == (4, 40)
    # tau = Y pi exactly, against M qdd + C qd + G of the symbolic model (derived task by task)
    model = derive(Y.robot, count_ops=False)
    difference = (Y.Y * sp.Matrix(Y.parameters) - model.tau()).applyfunc(sp.expand)
    assert difference == sp.zeros(4, 1)
    # numerically, against the unit-parameter RNEA route
    evaluate = sp.lambdify((Y.q, Y.qd, Y.qdd), Y.Y, "numpy")
    for _ in range(3):
        q, qd, qdd = rng.uniform(-2, 2, size=(3, 4))
        symbolic = np.array(evaluate(q, qd, qdd), dtype=float)
        assert np.allclose(symbolic, numeric_regressor(robot, q, qd, qdd), rtol=1e-12, atol=1e-12)


def test_symbolic_lengths_stay_inside_the_regressor():
    robot = symbolic_robot(planar_2link(), lengths=True)
    Y = regressor(robot)
    assert {str(s) for s in Y.Y.free_symbols} >= {"a1", "a2"}
    assert not set(Y.parameters) & {sp.Symbol("a1", real=True), sp.Symbol("a2", real=True)}


def test_planar_two_link_base_parameters_match_the_textbook():
    """Planar 2R arm (Khalil & Dombre): ZZ1R, MX1R, MY1, ZZ2, MX2, MY2 with gravity; without
    gravity MX1R and MY1 no longer act."""
    with_gravity = base_parameter_count(planar_2link())
    assert with_gravity["parameters"] == 20
    assert with_gravity["rank"] == 6
    assert "mz1" in with_gravity["zero_columns"] and "XX2" in with_gravity["zero_columns"]
    assert base_parameter_count(planar_2link(g=0))["rank"] == 4


def test_regressor_refuses_a_robot_not_written_in_barycentric_symbols():
    m, r = sp.symbols("m r", positive=True)
    robot = robot_from_rows("rod", [[1, 0, 0, 0]], [m], [[r, 0, 0]], [[0, 1, 1]])
    with pytest.raises(ValueError, match="symbolic_robot"):
        regressor(robot)


def test_symbolic_model_has_no_numeric_functions_until_substituted():
    model = derive(symbolic_robot(planar_2link()), count_ops=False)
    with pytest.raises(ValueError, match="substitute"):
        model.numeric()
    values = parameter_values(planar_2link())
    assert np.allclose(model.subs(values).numeric().G([0.3, -0.2]), rnea(planar_2link(), [0.3, -0.2], [0, 0], [0, 0]))


def test_parameter_values_refuses_a_symbolic_robot():
    with pytest.raises(ValueError, match="numeric robot"):
        parameter_values(symbolic_robot(planar_2link()))
