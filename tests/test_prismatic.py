"""Prismatic joints (issue 23) through every route: closed forms of textbook arms, the RNEA against
Lagrange exactly, generated code, the regressor, model files, kinematics, and URDF in and out.
Pinocchio's check of the same arms is in test_urdf_oracle.py."""

import pickle

import numpy as np
import pytest
import sympy as sp

from irb140.cache import load_model, save_model
from irb140.derivation import derive
from irb140.kinematics import forward_kinematics, geometric_jacobian
from irb140.lagrange import lagrange_model
from irb140.regressor import numeric_regressor, regressor
from irb140.identification import true_parameters
from irb140.rnea import rnea
from irb140.robot import robot_from_rows, to_modified
from irb140.symbols import joint_symbols
from irb140.tasks import run_task, task_list
from irb140.urdf import SCARA, robot_from_urdf, to_urdf
from irb140.verify import differing_entries

G = sp.Rational(981, 100)


def slide(convention="classic"):
    """One vertical slide carrying 2 kg."""
    return robot_from_rows("slide", [[0, "0.1", 0, 0]], [2], [[0, 0, "0.05"]], [[0.01, 0.01, 0.01]],
                           convention=convention, joint_types=["prismatic"])


def polar(convention="classic"):
    """A turn about the vertical z, then a horizontal slide along the arm (classic: q2 from 0.1 m)."""
    rows = ([[0, 0, sp.pi / 2, 0], [0, "0.1", 0, 0]] if convention == "classic"
            else [[0, 0, 0, 0], [0, "0.1", sp.pi / 2, 0]])
    return robot_from_rows("polar arm", rows, [1, 2], [[0, 0, 0], [0, 0, 0]], [[0.1, 0.1, 0.1], [0.02, 0.03, 0.04]],
                           gravity=[0, 0, "-9.81"], convention=convention, joint_types=["revolute", "prismatic"])


def stanford():
    """The Stanford arm (Spong's classic DH, Corke's masses), R R P R R R, with offset centres of mass."""
    rows = [[0, "0.412", -sp.pi / 2, 0], [0, "0.154", sp.pi / 2, 0], [0, "0.2", 0, -sp.pi / 2],
            [0, 0, -sp.pi / 2, 0], [0, 0, sp.pi / 2, 0], [0, "0.263", 0, 0]]
    coms = [[0, "0.0175", "-0.1105"], [0, "-1.054", 0], [0, 0, "-0.3"], [0, "0.092", "-0.054"], [0, "0.01", "0.0566"],
            [0, 0, "0.1554"]]
    inertias = [[0.276, 0.255, 0.071], [0.108, 0.018, 0.1], [2.51, 2.51, 0.006], [0.002, 0.001, 0.001],
                [0.003, 0.0004, 0.003], [0.013, 0.013, 0.0003]]
    return robot_from_rows("Stanford arm", rows, ["9.29", "5.01", "4.25", "1.08", "0.63", "0.51"], coms, inertias,
                           joint_types=["revolute", "revolute", "prismatic", "revolute", "revolute", "revolute"],
                           joint_limits=[(-2.8, 2.8), (-1.7, 1.7), (0.0, 0.9), (-3, 3), (-1.7, 1.7), (-3, 3)])


@pytest.mark.parametrize("convention", ["classic", "modified"])
def test_a_vertical_slide_pushes_its_weight_and_its_acceleration(convention):
    model = derive(slide(convention))
    assert (model.M, model.Cqd, model.G) == (sp.Matrix([[2]]), sp.Matrix([0]), sp.Matrix([2 * G]))
    assert rnea(slide(convention), [0.3], [1.0], [0.5]) == pytest.approx([2 * (0.5 + 9.81)], rel=1e-15)


@pytest.mark.parametrize("convention", ["classic", "modified"])
def test_the_polar_arm_has_its_textbook_closed_form(convention):
    """M = diag(I_1 + I_2 + m_2 r^2, m_2), C qd = (2 m_2 r rd thd, -m_2 r thd^2), r = d_2 + q_2: the
    centrifugal force on the slide and the Coriolis torque of moving mass outwards."""
    q, qd, _ = joint_symbols(2)
    r = q[1] + sp.Rational(1, 10)
    inertia = sp.Rational(1, 10) + sp.Rational(3, 100)  # I_zz of link 1 and link 2's I_yy: y_2 is vertical in both
    model = derive(polar(convention))
    assert sp.expand(model.M - sp.Matrix([[inertia + 2 * r**2, 0], [0, 2]])) == sp.zeros(2, 2)
    assert sp.expand(model.Cqd - sp.Matrix([4 * r * qd[0] * qd[1], -2 * r * qd[0]**2])) == sp.zeros(2, 1)
    assert model.G == sp.zeros(2, 1)  # a horizontal arm: gravity does no work on either joint


@pytest.mark.parametrize("make", [stanford, lambda: to_modified(stanford()), lambda: robot_from_urdf(SCARA)])
def test_lagrange_equals_the_rnea_exactly_and_the_model_is_physical(make, rng):
    robot = make()
    model = derive(robot)
    assert differing_entries(model, lagrange_model(robot)) == []
    numeric = model.numeric()
    for _ in range(5):
        q, qd, qdd = rng.uniform(-1, 1, (3, robot.dof))
        assert np.linalg.eigvalsh(numeric.M(q)).min() > 0
        assert numeric.tau(q, qd, qdd) == pytest.approx(rnea(robot, q, qd, qdd), rel=1e-12, abs=1e-12)


def test_the_classic_and_modified_stanford_arms_are_one_robot(rng):
    classic, modified = derive(stanford()).numeric(), derive(to_modified(stanford())).numeric()
    q, qd, qdd = rng.uniform(-1, 1, (3, 6, 50))
    assert np.abs(classic.tau(q, qd, qdd) - modified.tau(q, qd, qdd)).max() < 1e-12


def test_every_level_and_backend_gives_the_same_function(rng):
    robot = stanford()
    canonical = derive(robot)
    q, qd, qdd = rng.uniform(-1, 1, (3, 6))
    expected = rnea(robot, q, qd, qdd)
    for backend in ("numpy", "c"):
        numeric = canonical.numeric(backend)
        assert np.abs(numeric.tau(q, qd, qdd) - expected).max() < 1e-12
        assert np.abs(numeric.accel(q, qd, expected) - qdd).max() < 1e-10
    polar_arm = polar()
    reference = derive(polar_arm).numeric()
    for level in ("readable", "trigsimp", "none"):
        numeric = derive(polar_arm, simplify=level).numeric()
        x = rng.uniform(-1, 1, (3, 2))
        assert np.abs(numeric.tau(*x) - reference.tau(*x)).max() < 1e-12, level


def test_the_regressor_is_linear_in_the_parameters_with_a_slide(rng):
    robot = stanford()
    q, qd, qdd = rng.uniform(-1, 1, (3, 6))
    Y = numeric_regressor(robot, q, qd, qdd)
    assert np.abs(Y @ true_parameters(robot) - rnea(robot, q, qd, qdd)).max() < 1e-12
    symbolic = regressor(polar())
    assert symbolic.Y.shape == (2, 20)


def test_a_slide_moves_the_tip_along_its_axis_and_turns_nothing(rng):
    robot = stanford()
    q = rng.uniform(-1, 1, 6)
    J = geometric_jacobian(robot, q)
    frames = forward_kinematics(robot, q)
    assert np.allclose(J[:3, 2], frames[2][:3, 2], atol=1e-15) and np.allclose(J[3:, 2], 0)
    h = 1e-6
    for j in range(6):  # the Jacobian's linear part is the derivative of the tip's position
        step = np.eye(6)[j] * h
        moved = (forward_kinematics(robot, q + step)[-1][:3, 3] - forward_kinematics(robot, q - step)[-1][:3, 3]) / (2 * h)
        assert np.abs(moved - J[:3, j]).max() < 1e-8


def test_model_files_and_task_results_keep_the_joint_kinds(tmp_path):
    robot = stanford()
    model = derive(robot)
    back = load_model(save_model(model, tmp_path / "stanford.json"))
    assert [link.prismatic for link in back.robot.links] == [False, False, True, False, False, False]
    assert differing_entries(back, model) == []
    result = run_task(robot, task_list(6)[2], "canonical")
    assert pickle.loads(pickle.dumps(result)).expressions() == result.expressions()
    assert "prismatic" in robot.key() and "prismatic" not in polar().first_links(1).key()  # revolute keys unchanged


def test_a_prismatic_arm_goes_out_as_urdf_and_comes_back_the_same():
    robot = stanford()
    text = to_urdf(robot)
    assert text.count('type="prismatic"') == 1 and text.count('type="revolute"') == 5
    back = robot_from_urdf(text)
    assert [link.prismatic for link in back.links] == [link.prismatic for link in robot.links]
    assert back.joint_limits[2] == (0.0, 0.9)
    assert differing_entries(derive(back), derive(robot)) == []
    assert 'lower' not in to_urdf(polar()).split('type="prismatic"')[1].split("</joint>")[0]  # no range: unknown


def test_the_scara_s_quill_holds_the_weight_below_it():
    robot = robot_from_urdf(SCARA)
    assert [link.prismatic for link in robot.links] == [False, False, True, False]
    model = derive(robot)
    below = sum(robot.links[k].mass for k in (2, 3))
    assert model.G == sp.Matrix([0, 0, -below * G, 0])  # the quill slides down: its weight pulls along +q3
    assert robot.joint_limits is None  # the continuous wrist has no range
    three = robot_from_urdf(SCARA, tip="spline")  # rad, rad, then m for the quill
    assert three.joint_limits == ((-2.5, 2.5), (-2.6, 2.6), (0.0, 0.2)) and three.effort_limits == (60.0, 30.0, 200.0)


def test_the_physics_checks_know_that_a_vertical_slide_holds_the_weight():
    from irb140.verify import check_model
    checks = check_model(derive(slide()))
    assert all(check.passed for check in checks) and not any("G_1 = 0" in check.name for check in checks)
