"""Beyond the paper: the Lagrange route equals the RNEA exactly, statics by the geometric
Jacobian, and a payload that every route sees."""

import numpy as np
import pytest

from irb140.derivation import derive
from irb140.kinematics import forward_kinematics, geometric_jacobian, wrench_torques
from irb140.lagrange import lagrange_model
from irb140.arms import datasheet, panda, paper, planar_2link, random_chain
from irb140.robot import payload, to_modified, with_payload
from irb140.rnea import rnea
from irb140.verify import differing_entries

ROBOTS = [planar_2link(), paper(), datasheet(), to_modified(datasheet()), random_chain(5, seed=3), panda()]


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_the_lagrange_route_equals_the_rnea_exactly(robot):
    lagrange = lagrange_model(robot)
    assert lagrange.method == "lagrange"
    assert differing_entries(lagrange, derive(robot, count_ops=False)) == []


def test_the_comparison_can_fail():
    assert len(differing_entries(lagrange_model(paper()), derive(datasheet(), count_ops=False))) > 20
    heavier = with_payload(datasheet(), payload(1))
    differs = differing_entries(lagrange_model(heavier), derive(datasheet(), count_ops=False))
    assert "G[2]" in differs and "M[6,6]" not in differs  # a point mass on joint 6's axis adds no M66


def test_lagrange_refuses_symbolic_parameters():
    from irb140.robot import symbolic_robot
    with pytest.raises(ValueError, match="numeric parameters"):
        lagrange_model(symbolic_robot(planar_2link()))


def test_jacobian_columns_are_the_derivatives_of_the_flange_position(rng):
    robot = datasheet()
    for _ in range(3):
        q = rng.uniform(-2, 2, 6)
        J = geometric_jacobian(robot, q)
        step = 1e-6
        for j in range(6):
            dq = np.zeros(6)
            dq[j] = step
            moved = (forward_kinematics(robot, q + dq)[-1][:3, 3] - forward_kinematics(robot, q - dq)[-1][:3, 3])
            np.testing.assert_allclose(J[:3, j], moved / (2 * step), atol=1e-8)


def test_holding_a_point_load_costs_what_the_payload_adds_to_gravity(rng):
    robot = datasheet()
    _, gravity = robot.numeric()
    loaded = with_payload(robot, payload(6))  # the rated payload, at the flange origin
    for _ in range(3):
        q = rng.uniform(-2, 2, 6)
        zero = np.zeros(6)
        added = rnea(loaded, q, zero, zero) - rnea(robot, q, zero, zero)
        np.testing.assert_allclose(added, wrench_torques(robot, q, -6 * gravity), atol=1e-10)


def test_a_payload_is_seen_by_every_route(rng):
    robot = with_payload(datasheet(), payload(2.5, com=[0, 0, 0.1], inertia=[0.01, 0.01, 0.004]))
    model = derive(robot, count_ops=False)
    numeric = model.numeric()
    q, qd, qdd = rng.uniform(-2, 2, (3, 6))
    expected = rnea(robot, q, qd, qdd)
    np.testing.assert_allclose(numeric.M(q) @ qdd + numeric.Cqd(q, qd) + numeric.G(q), expected, atol=1e-10)
    assert differing_entries(lagrange_model(robot), model) == []
    assert float(robot.links[-1].mass) == pytest.approx(0.5 + 2.5)


def test_payload_values_are_checked():
    with pytest.raises(ValueError, match="payload mass"):
        payload(-1)
    with pytest.raises(ValueError, match="payload com"):
        payload(1, com=[0, 0])
    with pytest.raises(ValueError, match="payload inertia"):
        payload(1, inertia=[1, 0.1, 0.1])
    with pytest.raises(ValueError, match="Payload"):
        with_payload(datasheet(), 6)


def test_published_parameter_sets_load_with_their_own_frames_and_masses(rng):
    from irb140.arms import arte, gazebo_irb140, rtb_irb140
    for robot, total in ((arte(), 81.0), (rtb_irb140(), 71.512), (gazebo_irb140(), 71.6279)):
        links, _ = robot.numeric()
        assert sum(link.mass for link in links) == pytest.approx(total)
        model = derive(robot, count_ops=False)
        assert model.G[0] == 0  # joint 1 vertical in every set
        assert differing_entries(lagrange_model(robot), model) == []
        q = rng.uniform(-2, 2, 6)
        M = np.column_stack([rnea(robot, q, np.zeros(6), e, np.zeros(3)) for e in np.eye(6)])
        np.testing.assert_allclose(M, M.T, atol=1e-12)
        assert np.linalg.eigvalsh(M[:3, :3]).min() > 0
    # the toolbox's massless wrist: nothing resists a wrist acceleration, M is singular there
    M = np.column_stack([rnea(rtb_irb140(), np.zeros(6), np.zeros(6), e, np.zeros(3)) for e in np.eye(6)])
    assert np.all(M[3:, 3:] == 0)
    # its link 2 centre of mass, read in millimetres, lies within reach of the 0.36 m upper arm
    assert np.linalg.norm(rtb_irb140().numeric()[0][1].com) < 0.36


@pytest.mark.parametrize("field, bad, message", [
    ("force", [0, 0, np.nan], "NaN or infinity"), ("force", [0, np.inf, 0], "NaN or infinity"),
    ("moment", [np.nan, 0, 0], "NaN or infinity"), ("force", [0, 0, 1j], "expected real numbers"),
    ("force", [1, 2], "expected 3 numbers"), ("moment", np.zeros((3, 1)), "expected 3 numbers"),
    ("force", "abc", "expected 3 numbers"), ("force", [True, 0, 0], "expected real numbers"),
])
def test_wrench_torques_refuses_what_is_not_a_finite_real_wrench(field, bad, message):
    with pytest.raises(ValueError, match=f"{field}: .*{message}|{field}: {message}"):
        wrench_torques(datasheet(), np.zeros(6), **{"force": [0, 0, -50], field: bad})
