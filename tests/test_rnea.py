"""The RNEA against independent routes: textbook closed form, link Jacobians, the other DH convention."""

import numpy as np
import pytest
import sympy as sp

from irb140.kinematics import forward_kinematics, forward_kinematics_symbolic
from irb140.arms import datasheet, paper, planar_2link, random_chain
from irb140.robot import to_modified
from irb140.rnea import rnea, rnea_symbolic

from reference import jacobian_dynamics

ROBOTS = [paper(), datasheet(), random_chain(4, seed=1), random_chain(7, seed=2)]


def spong_2link(q, qd, qdd, l1=1.0, lc1=0.5, lc2=0.5, m1=1.0, m2=1.0, i1=0.1, i2=0.1, g=9.81):
    """Spong, Hutchinson & Vidyasagar, eq. (7.87)-(7.88), written out by hand."""
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    d11 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + i1 + i2
    d12 = m2 * (lc2**2 + l1 * lc2 * c2) + i2
    d22 = m2 * lc2**2 + i2
    h = -m2 * l1 * lc2 * s2
    phi1 = (m1 * lc1 + m2 * l1) * g * np.cos(q[0]) + m2 * lc2 * g * np.cos(q[0] + q[1])
    phi2 = m2 * lc2 * g * np.cos(q[0] + q[1])
    return np.array([
        d11 * qdd[0] + d12 * qdd[1] + h * qd[1] ** 2 + 2 * h * qd[0] * qd[1] + phi1,
        d12 * qdd[0] + d22 * qdd[1] - h * qd[0] ** 2 + phi2,
    ])


def test_two_link_arm_matches_the_textbook(rng):
    robot = planar_2link()
    for _ in range(20):
        q, qd, qdd = rng.uniform(-3, 3, size=(3, 2))
        np.testing.assert_allclose(rnea(robot, q, qd, qdd), spong_2link(q, qd, qdd), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_mass_matrix_and_gravity_match_link_jacobians(robot, rng):
    n = robot.dof
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, n)
        M_ref, G_ref = jacobian_dynamics(robot, q)
        M = np.column_stack([rnea(robot, q, np.zeros(n), e, gravity=[0, 0, 0]) for e in np.eye(n)])
        G = rnea(robot, q, np.zeros(n), np.zeros(n))
        np.testing.assert_allclose(M, M_ref, atol=1e-12)
        np.testing.assert_allclose(G, G_ref, atol=1e-10)


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_classic_and_modified_conventions_give_the_same_torques(robot, rng):
    modified = to_modified(robot)
    assert modified.convention == "modified"
    q, qd, qdd = rng.normal(size=(3, robot.dof, 50))
    np.testing.assert_allclose(rnea(modified, q, qd, qdd), rnea(robot, q, qd, qdd), rtol=1e-11, atol=1e-11)


def test_modified_convention_matches_link_jacobians(rng):
    robot = to_modified(random_chain(5, seed=4))
    q = rng.normal(size=5)
    M_ref, G_ref = jacobian_dynamics(robot, q)
    np.testing.assert_allclose(rnea(robot, q, np.zeros(5), np.zeros(5)), G_ref, atol=1e-10)


def test_batch_equals_one_sample_at_a_time(rng):
    robot = datasheet()
    q, qd, qdd = rng.normal(size=(3, 6, 7))
    batch = rnea(robot, q, qd, qdd)
    assert batch.shape == (6, 7)
    for k in range(7):
        np.testing.assert_allclose(batch[:, k], rnea(robot, q[:, k], qd[:, k], qdd[:, k]), rtol=1e-13)


def test_symbolic_rnea_equals_numeric(rng):
    robot = random_chain(3, seed=6)  # the IRB 140's raw trees take minutes to evaluate by subs
    q, qd, qdd = (sp.symbols(f"{p}1:4") for p in ("q", "qd", "qdd"))
    tau = rnea_symbolic(robot, q, qd, qdd)
    values = rng.normal(size=(3, 3))
    subs = {s: v for group, vals in zip((q, qd, qdd), values) for s, v in zip(group, vals)}
    numeric = [float(t.evalf(subs=subs)) for t in tau]
    np.testing.assert_allclose(numeric, rnea(robot, *values), rtol=1e-10, atol=1e-12)


def test_forward_kinematics_symbolic_equals_numeric(rng):
    robot = datasheet()
    q = sp.symbols("q1:7")
    frames = forward_kinematics_symbolic(robot, q)
    values = rng.normal(size=6)
    numeric = forward_kinematics(robot, values)
    for k, frame in enumerate(frames):
        np.testing.assert_allclose(np.array(frame.subs(dict(zip(q, values))), dtype=float), numeric[k], atol=1e-12)


def test_datasheet_home_pose_has_the_figure_2_dimensions():
    frames = forward_kinematics(datasheet(), np.zeros(6))
    np.testing.assert_allclose(frames[4][:3, 3], [0.450, 0, 0.712], atol=1e-12)  # wrist centre
    np.testing.assert_allclose(frames[6][:3, 3], [0.515, 0, 0.712], atol=1e-12)  # flange


def test_paper_static_joint2_torque_is_small():
    # Table I as printed cannot give the 80-125 N m of Fig. 5: over every pose, gravity needs at
    # most about 26 N m at joint 2 (13.9 N m with the arm at q = 0)
    robot = paper()
    grid = np.stack(np.meshgrid(*[np.linspace(-np.pi, np.pi, 13)] * 4, indexing="ij")).reshape(4, -1)
    q = np.vstack([np.zeros(grid.shape[1]), grid, np.zeros(grid.shape[1])])
    zeros = np.zeros_like(q)
    joint2 = np.abs(rnea(robot, q, zeros, zeros)[1])
    assert 26.0 < joint2.max() < 27.0
    assert abs(joint2[np.all(q == 0, axis=0)][0] - 13.905675) < 1e-9


@pytest.mark.parametrize("argument, value, message", [
    ("q", [0, 0, 0], r"q: expected shape \(2,\)"),
    ("qd", [0, float("nan")], "qd: contains NaN"),
    ("qdd", "fast", "qdd: expected numbers"),
])
def test_bad_state_gives_a_clear_error(argument, value, message):
    state = {"q": [0, 0], "qd": [0, 0], "qdd": [0, 0], argument: value}
    with pytest.raises(ValueError, match=message):
        rnea(planar_2link(), **state)


def test_complex_joint_values_are_refused_not_cast():
    import warnings
    from irb140.arms import planar_2link
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a cast would only warn (ComplexWarning)
        with pytest.raises(ValueError, match="q: complex values are not joint angles"):
            rnea(planar_2link(), np.array([0.1 + 1e-3j, 0.2]), np.zeros(2), np.zeros(2))
