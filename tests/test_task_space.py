"""Task-space control (irb140.task_space, lesson 14): the operational-space inertia against Pinocchio and
against the kinetic energy, task-space PD + gravity reaching its goal with a falling energy, and the
wall: its steady force that of two springs in series, and no force out of contact."""

import numpy as np
import pytest

from irb140.arms import datasheet, planar_2link
from irb140.cache import load_or_derive
from irb140.derivation import derive
from irb140.simulate import fixed_step, kinetic_energy
from irb140.task_space import (closed_loop, minimum_energy_rates, null_space_posture, null_space_projector,
                               operational_inertia, positional_jacobian, rest_pose, series_force, task_force,
                               task_space_pd, tool_kinematics, tool_motion, tool_position, Wall)

Q0 = np.deg2rad([0.0, 10.0, -20.0, 0.0, 40.0, 0.0])
JOINT_DAMPING = np.array([2.0, 2.0, 1.0, 0.1, 0.1, 0.05])


@pytest.fixture(scope="module")
def irb140():
    robot = datasheet()
    return robot, load_or_derive(robot).numeric(backend="c")


def test_lambda_is_symmetric_positive_definite_and_pinocchio_gives_the_same(irb140, rng):
    pin = pytest.importorskip("pinocchio", reason="Pinocchio (requirements-oracles.txt) is not installed")
    from irb140.urdf import to_urdf
    robot, numeric = irb140
    peer = pin.buildModelFromXML(to_urdf(robot))
    data = peer.createData()
    for _ in range(10):
        q = rng.uniform(-1.5, 1.5, 6)
        Lam = operational_inertia(numeric.M(q), positional_jacobian(robot, q))
        assert np.allclose(Lam, Lam.T, rtol=0, atol=1e-12 * np.abs(Lam).max())
        assert np.linalg.eigvalsh(Lam).min() > 0
        # Pinocchio's own M and its Jacobian of the last joint's frame (the flange: a6 = alpha6 = 0)
        pin.computeJointJacobians(peer, data, q)
        pin.framesForwardKinematics(peer, data, q)
        assert np.allclose(data.oMi[6].translation, tool_position(robot, q), rtol=0, atol=1e-12)
        J = pin.getJointJacobian(peer, data, 6, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
        M = pin.crba(peer, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        theirs = np.linalg.inv(J @ np.linalg.inv(M) @ J.T)
        assert np.abs(Lam - theirs).max() <= 1e-9 * np.abs(theirs).max()


def test_the_loops_kinematics_agree_with_the_geometric_jacobian_and_the_forward_kinematics(irb140, rng):
    robot, _ = irb140
    kinematics = tool_kinematics(robot)
    for _ in range(10):
        q = rng.uniform(-3.0, 3.0, 6)
        x, J = kinematics(q)
        assert np.allclose(x, tool_position(robot, q), rtol=0, atol=1e-14)
        assert np.allclose(J, positional_jacobian(robot, q), rtol=0, atol=1e-14)
        h = 1e-6 * np.eye(6)[rng.integers(6)]  # and J is the derivative of x
        assert np.allclose((kinematics(q + h)[0] - kinematics(q - h)[0]) / 2e-6, J @ (h / 1e-6), rtol=0, atol=1e-8)


def test_half_xd_lambda_xd_is_the_least_kinetic_energy_that_moves_the_tool_at_xd(irb140, rng):
    robot, numeric = irb140
    for _ in range(10):
        q, xd = rng.uniform(-1.5, 1.5, 6), rng.uniform(-1.0, 1.0, 3)
        M, J = numeric.M(q), positional_jacobian(robot, q)
        Lam = operational_inertia(M, J)
        qd = minimum_energy_rates(M, J, xd)
        assert np.allclose(J @ qd, xd, rtol=0, atol=1e-12)
        least = float(kinetic_energy(numeric, q, qd))
        assert least == pytest.approx(0.5 * xd @ Lam @ xd, rel=1e-10)
        null = np.linalg.svd(J)[2][3:]  # rates the tool does not see
        for other in (qd + null.T @ rng.normal(0.0, 0.3, 3), np.linalg.pinv(J) @ xd):
            assert np.allclose(J @ other, xd, rtol=0, atol=1e-12)
            assert float(kinetic_energy(numeric, q, other)) > least


def test_lambda_grows_without_bound_towards_a_singularity_and_is_refused_at_it():
    robot = planar_2link()
    numeric = derive(robot).numeric()
    heaviest = []
    for elbow in (0.4, 0.1, 0.01, 1e-3):  # the stretched arm, q2 = 0, is singular
        q = [0.3, elbow]
        heaviest.append(np.linalg.eigvalsh(operational_inertia(numeric.M(q), positional_jacobian(robot, q)[:2]))[-1])
    assert np.all(np.diff(heaviest) > 0) and heaviest[-1] > 1e4 * heaviest[0]
    with pytest.raises(ValueError, match="J: .*singularity"):
        operational_inertia(numeric.M([0.3, 0.0]), positional_jacobian(robot, [0.3, 0.0])[:2])


def _energy(robot, numeric, run, kp, goal):
    error = goal[:, None] - tool_position(robot, run.q)
    return kinetic_energy(numeric, run.q, run.qd) + 0.5 * np.einsum("ik,ij,jk->k", error, kp, error)


def test_task_space_pd_with_gravity_brings_the_tool_to_its_goal_and_its_energy_only_falls(irb140):
    robot, numeric = irb140
    kp, kd = 1000.0 * np.eye(3), 60.0 * np.eye(3)
    goal = tool_position(robot, Q0) + np.array([0.05, 0.1, -0.05])
    run = fixed_step(numeric, Q0, np.zeros(6), 2.0, 1e-3,
                     closed_loop(robot, task_space_pd(numeric.G, goal, kp, kd, JOINT_DAMPING)))
    V = _energy(robot, numeric, run, kp, goal)
    assert np.linalg.norm(tool_position(robot, run.q[:, -1]) - goal) < 1e-5
    assert np.abs(run.qd[:, -1]).max() < 1e-2
    # the Lyapunov function never rises, beyond what holding the torque over a 1 ms step adds
    assert np.diff(V).max() < 1e-6 * V[0] and V[-1] < 1e-6 * V[0]


def test_without_joint_damping_the_self_motion_goes_on_while_the_energy_still_never_rises(irb140):
    robot, numeric = irb140
    kp, kd = 1000.0 * np.eye(3), 60.0 * np.eye(3)
    goal = tool_position(robot, Q0) + np.array([0.05, 0.1, -0.05])
    run = fixed_step(numeric, Q0, np.zeros(6), 2.0, 1e-3, closed_loop(robot, task_space_pd(numeric.G, goal, kp, kd)))
    V = _energy(robot, numeric, run, kp, goal)
    assert np.diff(V).max() < 1e-6 * V[0]
    assert np.abs(run.qd[:, -1]).max() > 0.1 and V[-1] > 1e-3 * V[0]  # dV/dt = -xd^T Kd xd: J qd = 0 is not damped
    # ... but Kd still drains it through its coupling into xd: V goes on falling, slowly (LaSalle: no promise of rest)
    assert V[-1] < 0.5 * V[1000]


def test_a_null_space_posture_adds_no_tool_acceleration_or_force_and_brings_the_self_motion_to_rest(irb140, rng):
    robot, numeric = irb140
    kq, dq = np.array([5.0, 5.0, 5.0, 0.2, 0.2, 0.1]), JOINT_DAMPING
    dynamic = null_space_posture(numeric.M, Q0, kq, dq)
    static = null_space_posture(numeric.M, Q0, kq, dq, "static")
    for _ in range(5):
        q, qd = rng.uniform(-1.5, 1.5, 6), rng.uniform(-1.0, 1.0, 6)
        J, M = positional_jacobian(robot, q), numeric.M(q)
        plain = kq * (Q0 - q) - dq * qd
        tau = dynamic(q, qd, J)
        assert np.abs(J @ np.linalg.solve(M, tau)).max() < 1e-10 * np.abs(plain).max()  # Khatib: no tool acceleration
        assert np.abs(np.linalg.pinv(J).T @ static(q, qd, J)).max() < 1e-10 * np.abs(plain).max()  # no tool force
        assert np.abs(tau - plain).max() > 1e-3 * np.abs(plain).max()  # the projection did something
    goal = tool_position(robot, Q0) + np.array([0.05, 0.1, -0.05])
    for posture in (dynamic, static):  # no joint damping D: the posture's own damper holds the self-motion
        run = fixed_step(numeric, Q0, np.zeros(6), 3.0, 1e-3,
                         closed_loop(robot, task_space_pd(numeric.G, goal, 1000.0, 60.0, posture=posture)))
        assert np.linalg.norm(tool_position(robot, run.q[:, -1]) - goal) < 1e-5
        assert np.abs(run.qd[:, -1]).max() < 1e-2


def test_the_walls_steady_force_is_that_of_two_springs_in_series(irb140):
    robot, numeric = irb140
    x0 = tool_position(robot, Q0)
    wall = Wall(x0 + np.array([0.05, 0.0, 0.0]), (-2.0, 0.0, 0.0), 2e4, 200.0)  # the normal is normalised
    for k, depth in ((1000.0, 0.02), (4000.0, 0.005)):
        goal = np.array(wall.point) + depth * np.array([1.0, 0.0, 0.0])
        law = task_space_pd(numeric.G, goal, k, 2 * 0.7 * np.sqrt(5.0 * k), JOINT_DAMPING)
        run = fixed_step(numeric, Q0, np.zeros(6), 2.0, 1e-3, closed_loop(robot, law, wall))
        x, xd = tool_motion(robot, run.q[:, -1:], run.qd[:, -1:])
        force = wall.force(x, xd)[:, 0]
        expected = k * 2e4 / (k + 2e4) * depth
        assert series_force(k, 2e4, depth) == pytest.approx(expected, rel=1e-15)
        assert -force[0] == pytest.approx(expected, rel=1e-4)
        assert np.abs(force[1:]).max() == 0.0 and np.abs(x[1:, 0] - goal[1:]).max() < 1e-6  # no friction
        assert wall.penetration(x[:, 0]) == pytest.approx(k / (k + 2e4) * depth, rel=1e-4)


def test_a_wrong_gravitys_rest_push_is_the_series_formula_with_the_projectors_split_where_the_arm_settles(irb140):
    """At rest, J^T (Kp e + F_w) + N^T tau_0 = dG; Jbar^T (Khatib's) or (J^T)^+ (static) removes the posture's torque,
    so Kp e + F_w = task_force(dG) at the settled pose, not at the start: the posture spring yields."""
    robot, numeric = irb140
    wall = Wall(tool_position(robot, Q0) + np.array([0.05, 0.0, 0.0]), (-1.0, 0.0, 0.0), 2e4, 200.0)
    depth, normal = 0.02, np.array(wall.normal)
    goal = np.array(wall.point) - depth * normal
    light = lambda q: 0.8 * numeric.G(q)  # the controller's gravity, 20 % short of the plant's
    missing = lambda q: numeric.G(q) - light(q)
    kq = np.array([20.0, 20.0, 20.0, 2.0, 2.0, 1.0])
    pushes = {}
    for projector, mass in (("dynamic", numeric.M), ("static", lambda q: None)):
        posture = null_space_posture(numeric.M, Q0, kq, JOINT_DAMPING, projector)
        loop = closed_loop(robot, task_space_pd(light, goal, 1000.0, 60.0, JOINT_DAMPING, posture=posture), wall)
        run = fixed_step(numeric, Q0, np.zeros(6), 4.0, 1e-3, loop)
        q = run.q[:, -1]
        assert np.abs(run.qd[:, -1]).max() < 1e-8 and np.abs(q - Q0).max() > np.deg2rad(5.0)  # at rest, away from Q0
        x, xd = tool_motion(robot, run.q[:, -1:], run.qd[:, -1:])
        pushes[projector] = float(normal @ wall.force(x, xd)[:, 0])
        settled = task_force(missing(q), positional_jacobian(robot, q), mass(q))
        at_start = task_force(missing(Q0), positional_jacobian(robot, Q0), mass(Q0))
        assert float(series_force(1000.0, 2e4, depth, normal @ settled)) == pytest.approx(pushes[projector], rel=1e-9)
        assert abs(float(series_force(1000.0, 2e4, depth, normal @ at_start)) - pushes[projector]) > 1.0
        assert np.abs(rest_pose(loop, numeric.G, Q0) - q).max() < 1e-9  # the static equilibrium is the run's end
        # the split is what the projector leaves: dG = J^T f + N^T dG
        J = positional_jacobian(robot, q)
        rest_of_it = null_space_projector(J, mass(q)) @ missing(q)
        assert np.allclose(J.T @ settled + rest_of_it, missing(q), rtol=0, atol=1e-10)
    assert abs(pushes["dynamic"] - pushes["static"]) > 0.5  # one dG, two forces


def test_the_series_force_with_a_load_and_a_rest_pose_that_is_not_found():
    assert series_force(1000.0, 2e4, 0.02, load=0.0) == pytest.approx(series_force(1000.0, 2e4, 0.02))
    assert series_force(1000.0, 2e4, 0.02, load=21.0) == pytest.approx(2e4 * 41.0 / 21000.0)
    assert series_force(1000.0, 2e4, 0.02, load=-25.0) == 0.0  # pulled off the wall: no push
    with pytest.raises(ValueError, match="q_start"):
        rest_pose(lambda t, q, qd: np.ones(1), lambda q: np.zeros(1), [0.0])  # a constant torque: no rest anywhere


def test_no_contact_force_away_from_the_wall_nor_a_pull_as_the_tool_leaves(irb140):
    wall = Wall((0.6, 0.0, 0.7), (-1.0, 0.0, 0.0), 2e4, 200.0)
    outside = np.array([[0.59, 0.5, 0.55], [0.0, 0.1, -0.3], [0.7, 0.6, 0.9]])  # three positions, columns
    assert np.all(wall.force(outside, np.ones((3, 3))) == 0.0)  # the damper too acts only in contact
    assert np.all(wall.force([0.601, 0, 0.7], [-1.0, 0.0, 0.0]) == 0.0)  # inside but leaving fast: it never pulls
    assert wall.force([0.601, 0, 0.7], [0.0, 0.0, 0.0]).tolist() == pytest.approx([-20.0, 0.0, 0.0])
    assert wall.force([0.601, 0, 0.7], [0.1, 0.0, 0.0]).tolist() == pytest.approx([-40.0, 0.0, 0.0])  # pressing on
    # out of contact the loop's torque is the law's alone
    robot, numeric = irb140
    law = task_space_pd(numeric.G, [0.6, 0.0, 0.7], 1000.0, 60.0)
    far = Wall(tool_position(robot, Q0) + np.array([0.2, 0.0, 0.0]), (-1.0, 0.0, 0.0), 2e4, 200.0)
    qd = np.full(6, 0.3)
    assert np.array_equal(closed_loop(robot, law, far)(0.0, Q0, qd), closed_loop(robot, law)(0.0, Q0, qd))


def test_bad_input_names_the_field():
    with pytest.raises(ValueError, match="normal"):
        Wall((0, 0, 0), (0, 0, 0), 1e4, 10.0)
    with pytest.raises(ValueError, match="stiffness"):
        Wall((0, 0, 0), (1, 0, 0), -1.0, 10.0)
    with pytest.raises(ValueError, match="point"):
        Wall((0, 0), (1, 0, 0), 1.0, 10.0)
    with pytest.raises(ValueError, match="kp"):
        task_space_pd(lambda q: q, [0, 0, 0], [[1, 2, 0], [0, 1, 0], [0, 0, 1]], 1.0)
    with pytest.raises(ValueError, match="kd"):
        task_space_pd(lambda q: q, [0, 0, 0], 1.0, -5.0)
    with pytest.raises(ValueError, match="joint_damping"):
        task_space_pd(lambda q: q, [0, 0, 0], 1.0, 1.0, joint_damping=-1.0)
    with pytest.raises(ValueError, match="posture"):
        task_space_pd(lambda q: q, [0, 0, 0], 1.0, 1.0, posture=3.0)
    with pytest.raises(ValueError, match="projector"):
        null_space_posture(lambda q: np.eye(2), [0.0, 0.0], 1.0, 1.0, projector="khatib")
    with pytest.raises(ValueError, match="stiffness"):
        null_space_posture(lambda q: np.eye(2), [0.0, 0.0], [1.0, -1.0], 1.0)
    for gain, message in (("100", "kp: expected a non-negative number"), (100.0 + 1j, r"kp: \(100\+1j\) is complex"),
                          (None, "kp: expected"), ([1.0, 2.0], "kp: give a non-negative number")):
        with pytest.raises(ValueError, match=message):  # "100" was read as 100, a complex gain a raw TypeError
            task_space_pd(lambda q: q, [0, 0, 0], gain, 1.0)
    with pytest.raises(ValueError, match="joint_damping: expected a number or one per joint, got '2'"):
        task_space_pd(lambda q: q, [0, 0, 0], 1.0, 1.0, joint_damping="2")
    with pytest.raises(ValueError, match="damping: expected a number or 2 numbers, got 3"):
        null_space_posture(lambda q: np.eye(2), [0.0, 0.0], 1.0, [1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="stiffness: expected a number or 2 numbers, got '5'"):
        null_space_posture(lambda q: np.eye(2), [0.0, 0.0], "5", 1.0)
    with pytest.raises(ValueError, match="M: "):
        operational_inertia(np.ones((2, 3)), np.ones((1, 3)))
    with pytest.raises(ValueError, match="J: "):
        operational_inertia(np.eye(3), np.ones((4, 3)))
