"""Jacobians, singularities and inverse kinematics (lesson 13): the Jacobian against central differences
of forward kinematics and against Pinocchio (the IRB 140 written as URDF, read by Pinocchio, a test-only
oracle), the symbolic and analytic forms against the numeric one, det J zero exactly at the wrist, elbow
and shoulder singularities and not elsewhere, every closed-form branch back through forward kinematics,
and the numerical solvers: DLS reaches targets from a singular start within the axis ranges, where
Newton-Raphson has no step."""

import numpy as np
import pytest
import sympy as sp

from irb140.arms import datasheet, panda, planar_2link, random_chain, rtb_irb140
from irb140.inverse_kinematics import (check_pose, closed_form_ik, dls_step, in_range_copy, pose_error, rotation_log,
                                       solve_ik, within_limits)
from irb140.jacobians import (analytic_jacobian, euler_zyx, euler_zyx_rate_matrix, jacobian_rate, jacobian_symbolic,
                              manipulability, point_jacobian, singularity_measures, wrist_centre,
                              wrist_centre_jacobian_symbolic)
from irb140.kinematics import forward_kinematics, geometric_jacobian

ROBOT = datasheet()
LOW, HIGH = np.array(ROBOT.joint_limits).T


def drawn_pose(rng, robot=ROBOT):
    if robot.joint_limits is None:
        return rng.uniform(-np.pi, np.pi, robot.dof)
    low, high = np.array(robot.joint_limits).T
    return rng.uniform(np.maximum(low, -np.pi), np.minimum(high, np.pi))


def skew_inverse(S):
    return np.array([S[2, 1], S[0, 2], S[1, 0]])


def finite_difference_jacobian(robot, q, h=1e-6):
    """Central differences of forward kinematics: dp/dq_j, and omega_j from (R(q+h) - R(q-h)) R^T / 2h."""
    J = np.zeros((6, robot.dof))
    R = forward_kinematics(robot, q)[-1][:3, :3]
    for j in range(robot.dof):
        step = np.zeros(robot.dof)
        step[j] = h
        ahead, behind = forward_kinematics(robot, q + step)[-1], forward_kinematics(robot, q - step)[-1]
        J[:3, j] = (ahead[:3, 3] - behind[:3, 3]) / (2 * h)
        J[3:, j] = skew_inverse((ahead[:3, :3] - behind[:3, :3]) @ R.T / (2 * h))
    return J


@pytest.mark.parametrize("robot", [datasheet(), rtb_irb140(), panda(), random_chain(5, seed=3)], ids=lambda r: r.name)
def test_the_jacobian_is_the_derivative_of_forward_kinematics(robot, rng):
    for _ in range(10):
        q = drawn_pose(rng, robot)
        assert np.allclose(geometric_jacobian(robot, q), finite_difference_jacobian(robot, q), atol=1e-8)


def test_the_jacobian_agrees_with_pinocchios_of_the_urdf(rng):
    pin = pytest.importorskip("pinocchio", reason="Pinocchio (requirements-oracles.txt) is not installed")
    from irb140.urdf import to_urdf
    model = pin.buildModelFromXML(to_urdf(ROBOT))
    data = model.createData()
    flange = model.getFrameId("link6")
    for _ in range(20):
        q = drawn_pose(rng)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        theirs = pin.getFrameJacobian(model, data, flange, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        assert np.allclose(data.oMf[flange].translation, forward_kinematics(ROBOT, q)[-1][:3, 3], atol=1e-12)
        assert np.allclose(geometric_jacobian(ROBOT, q), theirs, atol=1e-12)
        # and its rate, against Pinocchio's dJ/dt along qd
        qd = rng.uniform(-2, 2, 6)
        pin.computeJointJacobiansTimeVariation(model, data, q, qd)
        pin.updateFramePlacements(model, data)
        rate = pin.getFrameJacobianTimeVariation(model, data, flange, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        assert np.allclose(jacobian_rate(ROBOT, q, qd), rate, atol=1e-10)


def test_the_jacobian_rate_is_the_derivative_of_j_along_the_motion(rng):
    for robot in (ROBOT, panda()):
        q, qd, h = drawn_pose(rng, robot), rng.uniform(-1, 1, robot.dof), 1e-6
        difference = (geometric_jacobian(robot, q + h * qd) - geometric_jacobian(robot, q - h * qd)) / (2 * h)
        assert np.allclose(jacobian_rate(robot, q, qd), difference, atol=1e-7)


def test_the_symbolic_jacobian_is_the_numeric_one_and_its_linear_rows_are_dp_dq(rng):
    q = sp.symbols("q1:7")
    J = jacobian_symbolic(ROBOT, q)
    p = sp.Matrix(forward_kinematics_symbolic_flange(q))
    assert sp.simplify(J[:3, :] - p.jacobian(q)) == sp.zeros(3, 6)  # geometric linear rows = analytic ones
    numeric = sp.lambdify(q, J, "numpy")
    for _ in range(5):
        values = drawn_pose(rng)
        assert np.allclose(np.array(numeric(*values), dtype=float), geometric_jacobian(ROBOT, values), atol=1e-12)
    wrist = sp.lambdify(q, jacobian_symbolic(ROBOT, q, frame=4), "numpy")
    values = drawn_pose(rng)
    assert np.allclose(np.array(wrist(*values), dtype=float), point_jacobian(ROBOT, values, 4), atol=1e-12)


@pytest.mark.parametrize("robot", [planar_2link(), random_chain(3, seed=4, convention="modified"), random_chain(3, seed=5)],
                         ids=lambda r: r.name)
def test_the_symbolic_jacobian_of_any_frame_matches_the_numeric_one_in_both_conventions(robot, rng):
    q = sp.symbols(f"q1:{robot.dof + 1}")
    for frame in range(1, robot.dof + 1):
        numeric = sp.lambdify(q, jacobian_symbolic(robot, q, frame=frame), "numpy")
        values = rng.uniform(-np.pi, np.pi, robot.dof)
        assert np.allclose(np.array(numeric(*values), dtype=float), point_jacobian(robot, values, frame), atol=1e-12)
    assert np.allclose(point_jacobian(robot, values, robot.dof), geometric_jacobian(robot, values), atol=1e-14)


def forward_kinematics_symbolic_flange(q):
    from irb140.kinematics import forward_kinematics_symbolic
    return forward_kinematics_symbolic(ROBOT, q)[-1][:3, 3]


def test_the_analytic_jacobian_gives_the_rates_of_the_euler_angles(rng):
    for _ in range(10):
        q, qd, h = drawn_pose(rng), rng.uniform(-1, 1, 6), 1e-6
        angles = [euler_zyx(forward_kinematics(ROBOT, x)[-1][:3, :3]) for x in (q + h * qd, q - h * qd)]
        rates = (angles[0] - angles[1]) / (2 * h)
        JA = analytic_jacobian(ROBOT, q)
        assert np.allclose(JA[3:] @ qd, rates, atol=1e-6)
        # the relation J = blockdiag(I, T) J_A, T the Euler-rate matrix
        T = euler_zyx_rate_matrix(euler_zyx(forward_kinematics(ROBOT, q)[-1][:3, :3]))
        assert np.allclose(np.vstack([JA[:3], T @ JA[3:]]), geometric_jacobian(ROBOT, q), atol=1e-12)


def test_euler_angles_round_trip_and_their_rate_matrix_is_singular_at_gimbal_lock(rng):
    for _ in range(20):
        angles = rng.uniform([-np.pi, -np.pi / 2 + 0.01, -np.pi], [np.pi, np.pi / 2 - 0.01, np.pi])
        c, s = np.cos(angles), np.sin(angles)
        Rz = np.array([[c[0], -s[0], 0], [s[0], c[0], 0], [0, 0, 1]])
        Ry = np.array([[c[1], 0, s[1]], [0, 1, 0], [-s[1], 0, c[1]]])
        Rx = np.array([[1, 0, 0], [0, c[2], -s[2]], [0, s[2], c[2]]])
        assert np.allclose(euler_zyx(Rz @ Ry @ Rx), angles)
        assert np.isclose(np.linalg.det(euler_zyx_rate_matrix(angles)), -np.cos(angles[1]))
    assert abs(np.linalg.det(euler_zyx_rate_matrix([0.3, np.pi / 2, 0.1]))) < 1e-15


def test_det_j_factors_into_shoulder_elbow_and_wrist(rng):
    q = sp.symbols("q1:7")
    factored = sp.factor(sp.trigsimp(wrist_centre_jacobian_symbolic(ROBOT, q).det()))
    factors = {sp.simplify(f) for f in sp.Mul.make_args(factored) if f.free_symbols}
    assert sp.cos(q[2]) in factors  # the elbow: q3 = +-90 degrees, the arm stretched or folded
    shoulder = [f for f in factors if f != sp.cos(q[2])]
    assert len(shoulder) == 1
    radial = sp.lambdify(q, shoulder[0], "numpy")
    for _ in range(10):
        values = drawn_pose(rng)
        m = singularity_measures(ROBOT, values)
        # the shoulder factor is 100 x the wrist centre's signed distance from axis 1
        assert np.isclose(abs(float(radial(*values))) / 100, m.shoulder, atol=1e-12)
        assert np.isclose(m.elbow, 0.36 * 0.38 * abs(np.cos(values[2])), atol=1e-12)
        assert np.isclose(abs(m.wrist), abs(np.sin(values[4])), atol=1e-12)
        assert np.isclose(abs(m.determinant), m.shoulder * m.elbow * abs(m.wrist), atol=1e-12)


def shoulder_singular_pose(q1=0.4, q3=-0.5, q4=0.3, q5=0.8, q6=0.0):
    """A pose within the ranges with the wrist centre on axis 1: 0.070 + 0.360 sin q2 + 0.380 cos(q2 + q3) = 0."""
    q2 = sp.nsolve(0.07 + 0.36 * sp.sin(sp.Symbol("x")) + 0.38 * sp.cos(sp.Symbol("x") + q3), sp.Symbol("x"), -0.6)
    return np.array([q1, float(q2), q3, q4, q5, q6])


def test_det_j_is_zero_at_the_three_singularities_and_not_elsewhere(rng):
    wrist = np.array([0.3, -0.2, 0.4, 0.5, 0.0, 0.2])
    elbow = np.array([0.3, 0.2, -np.pi / 2, 0.5, 0.7, 0.2])
    shoulder = shoulder_singular_pose()
    for q, kind in ((wrist, "wrist"), (elbow, "elbow"), (shoulder, "shoulder")):
        assert within_limits(ROBOT, q)
        J = geometric_jacobian(ROBOT, q)
        assert abs(np.linalg.det(J)) < 1e-12 and np.linalg.matrix_rank(J, tol=1e-9) == 5, kind
        assert manipulability(J) < 1e-9
        assert abs(getattr(singularity_measures(ROBOT, q), kind)) < 1e-9
    assert np.allclose(wrist_centre(ROBOT, shoulder)[:2], 0.0, atol=1e-12)  # on axis 1
    for _ in range(50):  # away from all three, J has full rank
        q = drawn_pose(rng)
        m = singularity_measures(ROBOT, q)
        if min(m.shoulder, m.elbow, abs(m.wrist)) > 1e-2:
            assert abs(m.determinant) > 1e-7 and np.linalg.matrix_rank(geometric_jacobian(ROBOT, q)) == 6


def test_manipulability_is_the_product_of_singular_values(rng):
    for _ in range(10):
        J = geometric_jacobian(ROBOT, drawn_pose(rng))
        assert np.isclose(manipulability(J), np.prod(np.linalg.svd(J, compute_uv=False)))
        assert np.isclose(manipulability(J[:3]), np.prod(np.linalg.svd(J[:3], compute_uv=False)))
    with pytest.raises(ValueError, match="m <= n"):
        manipulability(np.zeros((6, 3)))


def test_every_closed_form_branch_gives_the_target_and_the_pose_is_among_them(rng):
    counts = []
    for _ in range(100):
        q = drawn_pose(rng)
        target = forward_kinematics(ROBOT, q)[-1]
        solutions = closed_form_ik(ROBOT, target)
        counts.append(len(solutions))
        for solution in solutions:
            assert np.allclose(forward_kinematics(ROBOT, solution)[-1], target, atol=1e-10)
        wrapped = np.angle(np.exp(1j * (solutions - q)))  # joints 4 and 6 turn more than one turn
        assert np.min(np.abs(wrapped).max(axis=1)) < 1e-8
    assert max(counts) == 8  # front/back x elbow up/down x wrist flipped or not
    assert len({tuple(np.round(s, 6)) for s in solutions}) == len(solutions)  # distinct branches


def test_a_closed_form_branch_reachable_only_outside_minus_pi_to_pi_comes_back_in_range():
    # axis 3 runs -230..50 deg: this target's front/elbow - branch has q3 = 160.2 deg wrapped, -199.8 deg in range
    goal = np.radians([159.5, 12.3, 44.5, -150.9, 24.7, -44.5])
    target = forward_kinematics(ROBOT, goal)[-1]
    solutions = closed_form_ik(ROBOT, target)
    branch = solutions[np.argmin(np.abs(solutions[:, 0] - np.radians(-20.5)) + np.abs(solutions[:, 1] - np.radians(-28.4)))]
    assert np.isclose(np.degrees(branch[2]), -199.8, atol=0.1) and within_limits(ROBOT, branch)
    assert np.allclose(forward_kinematics(ROBOT, branch)[-1], target, atol=1e-10)


def test_each_branch_is_in_range_whenever_any_copy_of_it_is(rng):
    turns = np.array(np.meshgrid(*[(-1, 0, 1)] * 6)).reshape(6, -1).T * 2 * np.pi  # every copy q + 2 pi k
    for _ in range(60):
        for solution in closed_form_ik(ROBOT, forward_kinematics(ROBOT, drawn_pose(rng))[-1]):
            copies = solution + turns
            fits = np.all((copies >= LOW - 1e-9) & (copies <= HIGH + 1e-9), axis=1)
            assert within_limits(ROBOT, solution) == bool(fits.any())
            if fits.any():  # the least wound-up copy: joint 6's +-400 deg holds several
                assert np.isclose(np.abs(solution).sum(), np.abs(copies[fits]).sum(axis=1).min())
    assert np.allclose(in_range_copy(ROBOT, [7.0, 0, 0, 0, 0, 7.0]), [7.0 - 2 * np.pi, 0, 0, 0, 0, 7.0 - 2 * np.pi])


def test_the_closed_form_at_the_wrist_and_shoulder_singularities_and_out_of_reach():
    for q in (np.array([0.3, -0.2, 0.4, 0.5, 0.0, 0.2]), shoulder_singular_pose()):
        target = forward_kinematics(ROBOT, q)[-1]
        for solution in closed_form_ik(ROBOT, target):
            assert np.allclose(forward_kinematics(ROBOT, solution)[-1], target, atol=1e-9)
    far = np.eye(4)
    far[:3, 3] = [2.0, 0.0, 0.5]
    with pytest.raises(ValueError, match="out of the arm's reach"):
        closed_form_ik(ROBOT, far)
    with pytest.raises(ValueError, match="twist"):
        closed_form_ik(rtb_irb140(), far)
    with pytest.raises(ValueError, match="spherical wrist"):
        closed_form_ik(planar_2link(), far)


def test_dls_reaches_drawn_targets_from_a_singular_start_within_the_axis_ranges(rng):
    reached = 0
    for _ in range(20):
        goal = drawn_pose(rng)
        target = forward_kinematics(ROBOT, goal)[-1]
        start = np.clip(goal + rng.uniform(-0.5, 0.5, 6), LOW, HIGH)
        start[4] = 0.0  # the wrist singular at the start
        result = solve_ik(ROBOT, target, start, method="dls")
        assert within_limits(ROBOT, result.q)
        if result.converged:
            reached += 1
            assert np.allclose(forward_kinematics(ROBOT, result.q)[-1], target, atol=1e-5)
            assert result.position_error <= 1e-6 and result.orientation_error <= 1e-6
    assert reached >= 18


def test_newton_raphson_has_no_step_at_the_singular_home_pose_where_dls_converges():
    goal = np.array([0.4, -0.3, 0.2, 0.6, 0.7, -0.5])
    target = forward_kinematics(ROBOT, goal)[-1]
    newton = solve_ik(ROBOT, target, np.zeros(6), method="newton")
    assert not newton.converged and newton.iterations == 0  # J is exactly singular at q = 0
    dls = solve_ik(ROBOT, target, np.zeros(6), method="dls")
    assert dls.converged
    # away from singularities Newton-Raphson converges, and fast
    near = solve_ik(ROBOT, target, goal + 0.05, method="newton")
    assert near.converged and near.iterations < dls.iterations
    # Lynch & Park's Newton-Raphson, with the pseudo-inverse, does step from the singular pose
    pseudo = solve_ik(ROBOT, target, np.zeros(6), method="pinv", max_iterations=1)
    J, error = geometric_jacobian(ROBOT, np.zeros(6)), pose_error(forward_kinematics(ROBOT, np.zeros(6))[-1], target)
    assert pseudo.iterations == 1 and np.allclose(pseudo.q, np.clip(np.linalg.pinv(J) @ error, LOW, HIGH))
    capped = solve_ik(ROBOT, target, np.zeros(6), method="pinv", max_step=0.3, max_iterations=1)
    assert np.linalg.norm(capped.q) <= 0.3 + 1e-12


def test_the_axis_ranges_are_the_datasheets_and_the_solver_never_leaves_them():
    degrees = np.degrees(np.array(ROBOT.joint_limits))
    assert np.allclose(degrees, [(-180, 180), (-90, 110), (-230, 50), (-200, 200), (-115, 115), (-400, 400)])
    target = forward_kinematics(ROBOT, [0.0, 0.0, 0.0, 0.0, 0.7, 0.0])[-1]
    result = solve_ik(ROBOT, target, [0.0, 0.0, 0.0, 0.0, 2.0, 0.0], max_iterations=5)  # start at the axis-5 stop
    assert within_limits(ROBOT, result.q)
    assert not within_limits(ROBOT, [0, 0, 0, 0, np.radians(116), 0])


def test_the_dls_step_is_bounded_at_a_singularity_and_is_the_pseudo_inverse_without_damping(rng):
    J = geometric_jacobian(ROBOT, [0.3, -0.2, 0.4, 0.5, 0.0, 0.2])  # the wrist singular
    error = rng.normal(size=6)
    for damping in (0.01, 0.1):
        assert np.linalg.norm(dls_step(J, error, damping)) <= np.linalg.norm(error) / (2 * damping) + 1e-12
    full = geometric_jacobian(ROBOT, drawn_pose(rng))
    assert np.allclose(dls_step(full, error, 0.0), np.linalg.solve(full, error))
    with pytest.raises(ValueError, match="damping"):
        dls_step(full, error, -1.0)


def test_rotation_log_and_pose_error(rng):
    for angle in (1e-9, 0.3, 2.0, np.pi - 1e-6, np.pi):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        R = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K
        w = rotation_log(R)
        assert np.isclose(np.linalg.norm(w), angle, atol=1e-9)
        if angle < np.pi - 1e-3:
            assert np.allclose(w, angle * axis, atol=1e-9)
    T = forward_kinematics(ROBOT, drawn_pose(rng))[-1]
    assert np.allclose(pose_error(T, T), 0.0)
    with pytest.raises(ValueError, match="not a rotation"):
        check_pose(np.diag([1.0, 1.0, -1.0, 1.0]))


def test_the_jacobian_of_a_robot_with_symbolic_inertia_is_its_numeric_ones_and_symbolic_lengths_are_named(rng):
    """The Jacobian depends on the geometry only: symbols for the masses and inertias change nothing;
    symbols for the lengths are refused by name (a raw TypeError before)."""
    from irb140.robot import symbolic_robot
    for robot in (planar_2link(), datasheet()):
        q = rng.uniform(-1, 1, robot.dof)
        np.testing.assert_array_equal(geometric_jacobian(symbolic_robot(robot), q), geometric_jacobian(robot, q))
    with pytest.raises(ValueError, match=r"lengths or angles a1, a2 are symbols; .*substitute numbers"):
        geometric_jacobian(symbolic_robot(planar_2link(), lengths=True), [0.1, 0.2])
