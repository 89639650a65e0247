"""Every checker of irb140.exercises: an unfilled stub is "not done yet" with a hint, the answer
in notebooks/solutions/answers.py passes, and typical wrong answers fail with the mistake named."""

import re
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from irb140 import exercises
from irb140.derivation import derive
from irb140.tasks import run_task, task_list
from irb140.kinematics import forward_kinematics
from irb140.arms import datasheet, planar_2link
from irb140.rnea import rnea

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
from make_solutions import read_answers  # noqa: E402

ANSWERS = read_answers()


def answer(name, **context):
    """Run one answer block in a namespace like the lesson's, and return that namespace."""
    namespace = {"np": np, "rnea": rnea, "forward_kinematics": forward_kinematics, "run_task": run_task,
                 "robot": datasheet(), **{k: getattr(exercises, k) for k in exercises.__all__}, **context}
    exec(compile(ANSWERS[name], f"answers.py:{name}", "exec"), namespace)
    return namespace


def assert_feedback(feedback, status, *words):
    assert feedback.status == status, str(feedback)
    text = str(feedback)
    assert text.startswith(f"[{status}]")
    for word in words:
        assert word in text, text


def stub(*args):
    """What an unfilled exercise cell defines: a function whose body is `...`."""
    ...


def test_every_checker_says_not_done_for_a_stub_with_a_hint():
    cases = [exercises.check_dh_transform(stub), exercises.check_forward_kinematics(stub), exercises.check_rnea(stub),
             exercises.check_pendulum_torque(stub), exercises.check_mass_matrix(stub),
             exercises.check_gravity_and_coriolis(stub), exercises.check_partition(stub), exercises.check_power(stub),
             exercises.check_energy(stub), exercises.check_tool_tip(stub), exercises.check_pose_at_target(None),
             exercises.check_speedup(..., ..., 10.0, 6.0, 2), exercises.check_critical_path_bound(..., [1, 2]),
             exercises.check_partition_by_hand(..., ...), exercises.check_parfor_results(..., planar_2link(), None),
             exercises.check_growth_fit(stub, [2, 3, 4], [0.1, 0.4, 1.6]),
             exercises.check_parfor_results(None, planar_2link(), None)]
    for feedback in cases:
        assert_feedback(feedback, "not done", "not done yet.")
        assert len(feedback.message) > len("not done yet. ") + 10  # a hint follows


def test_dh_transform():
    assert_feedback(answer("dh_transform")["check_dh_transform"](answer("dh_transform")["dh_transform"]), "correct",
                    "tolerance")
    reference = answer("dh_transform")["dh_transform"]

    def degrees(a, d, alpha, theta):
        return reference(a, d, np.radians(alpha), np.radians(theta))

    def transposed(a, d, alpha, theta):
        T = reference(a, d, alpha, theta)
        T[:3, :3] = T[:3, :3].T
        return T
    assert_feedback(exercises.check_dh_transform(degrees), "not yet right", "degrees", "entry T[")
    assert_feedback(exercises.check_dh_transform(transposed), "not yet right", "transposed rotation")
    assert_feedback(exercises.check_dh_transform(lambda *row: np.eye(3)), "not yet right", "shape (4, 4)")


def test_forward_kinematics():
    namespace = answer("forward_kinematics", **answer("dh_transform"))
    assert_feedback(namespace["check_forward_kinematics"](namespace["chain_pose"]), "correct")
    dh = namespace["dh_transform"]

    def reversed_order(rows, q):
        T = np.eye(4)
        for (a, d, alpha, offset), angle in reversed(list(zip(rows, q))):
            T = T @ dh(a, d, alpha, angle + offset)
        return T

    def no_offsets(rows, q):
        T = np.eye(4)
        for (a, d, alpha, _), angle in zip(rows, q):
            T = T @ dh(a, d, alpha, angle)
        return T
    assert_feedback(exercises.check_forward_kinematics(reversed_order), "not yet right", "reverse order")
    assert_feedback(exercises.check_forward_kinematics(no_offsets), "not yet right", "offsets", "T_03[")


def test_rnea():
    namespace = answer("rnea")
    assert_feedback(namespace["check_rnea"](namespace["my_rnea"]), "correct", "N m")
    assert_feedback(exercises.check_rnea(namespace["my_rnea"], datasheet()), "correct")  # all six joints too

    my_rnea = namespace["my_rnea"]  # typical mistakes, written on the student's own RNEA

    def double_gravity(robot, q, qd, qdd):
        return my_rnea(replace(robot, gravity=tuple(2 * g for g in robot.gravity)), q, qd, qdd)

    def flipped(robot, q, qd, qdd):
        return my_rnea(replace(robot, gravity=tuple(-g for g in robot.gravity)), q, qd, qdd)

    def no_velocity_terms(robot, q, qd, qdd):
        return my_rnea(robot, q, np.zeros_like(qd), qdd)
    assert_feedback(exercises.check_rnea(double_gravity), "not yet right", "gravity part", "joint")
    assert_feedback(exercises.check_rnea(flipped), "not yet right", "wrong sign")
    assert_feedback(exercises.check_rnea(no_velocity_terms), "not yet right", "velocity part")


def test_rnea_names_a_missing_parallel_axis_term():
    my_rnea = answer("rnea")["my_rnea"]
    wrong = exercises.origin_inertia_robot(exercises.lesson02._three_link_robot_with_masses())
    feedback = exercises.check_rnea(lambda r, q, qd, qdd: my_rnea(wrong, q, qd, qdd))
    assert_feedback(feedback, "not yet right", "parallel-axis", "acceleration part")


def test_pendulum():
    namespace = answer("pendulum")
    assert_feedback(namespace["check_pendulum_torque"](namespace["pendulum_torque"]), "correct", "equals the RNEA")
    assert_feedback(exercises.check_pendulum_torque(lambda m, l, q, a, g: m * l**2 * a + m * g * l * np.sin(q)),
                    "not yet right", "sin q")
    assert_feedback(exercises.check_pendulum_torque(lambda m, l, q, a, g: m * g * l * np.cos(q)),
                    "not yet right", "m l^2 qdd")


def test_mass_matrix():
    namespace = answer("mass_matrix")
    assert_feedback(namespace["check_mass_matrix"](namespace["mass_matrix"]), "correct", "symmetric")

    def gravity_left_on(robot, q, qd):
        return np.column_stack([rnea(robot, q, np.zeros(6), np.eye(6)[j]) for j in range(6)])

    def velocity_left_in(robot, q, qd):  # Algorithm 1 as printed
        return np.column_stack([rnea(robot, q, qd, np.eye(6)[j], np.zeros(3)) for j in range(6)])
    assert_feedback(exercises.check_mass_matrix(gravity_left_on), "not yet right", "gravity on in the M loop", "M[")
    assert_feedback(exercises.check_mass_matrix(velocity_left_in), "not yet right", "paper's slip", "kg m^2")


def test_gravity_and_coriolis():
    namespace = answer("gravity_and_coriolis")
    assert_feedback(namespace["check_gravity_and_coriolis"](namespace["gravity_and_coriolis"]), "correct")

    def paper_slip(robot, q, qd):  # Algorithm 1's gravity loop keeps qd
        return rnea(robot, q, qd, np.zeros(6)), np.zeros(6)
    assert_feedback(exercises.check_gravity_and_coriolis(paper_slip), "not yet right", "paper's slip", "G[")

    def gravity_in_cqd(robot, q, qd):
        return rnea(robot, q, np.zeros(6), np.zeros(6)), rnea(robot, q, qd, np.zeros(6))
    assert_feedback(exercises.check_gravity_and_coriolis(gravity_in_cqd), "not yet right", "gravity on", "Cqd[")


def test_partition():
    namespace = answer("partition")
    assert_feedback(namespace["check_partition"](namespace["partition"]), "correct", "in all 6 cases")

    def paper(count, processes):
        return [list(range((p - 1) * count // processes, p * count // processes)) for p in range(1, processes)]

    def one_based(count, processes):
        return [[x + 1 for x in part] for part in namespace["partition"](count, processes)]
    assert_feedback(exercises.check_partition(paper), "not yet right", "to nobody", "paper's J_p")
    assert_feedback(exercises.check_partition(one_based), "not yet right", "from 1")
    assert_feedback(exercises.check_partition(lambda count, processes: [list(range(count))] * processes),
                    "not yet right", "parts")


def test_partition_by_hand():
    namespace = answer("partition_by_hand")
    assert_feedback(namespace["check_partition_by_hand"](namespace["five"], namespace["seven"]), "correct")
    assert_feedback(exercises.check_partition_by_hand([[0, 1], [2, 3], [4, 5], []], namespace["seven"]),
                    "not yet right", "numProcs = 5", "not the corrected J_p")
    assert_feedback(exercises.check_partition_by_hand([[1], [2, 3], [4], [5, 6]], namespace["seven"]),
                    "not yet right", "from 1")
    assert_feedback(exercises.check_partition_by_hand(None, None), "not done")


def test_power_and_energy():
    power = answer("power")
    assert_feedback(power["check_power"](power["joint_power"]), "correct")
    assert_feedback(exercises.check_power(lambda tau, qd: (np.abs(tau * qd), np.abs(tau * qd).sum(axis=0))),
                    "not yet right", "has a sign")
    assert_feedback(exercises.check_power(lambda tau, qd: (tau * qd, (tau * qd).sum(axis=1))),
                    "not yet right", "shape")
    energy = answer("energy")
    assert_feedback(energy["check_energy"](energy["energies"]), "correct", "drawn")
    assert_feedback(exercises.check_energy(lambda t, p: (np.cumsum(p.sum(axis=0)), np.cumsum(p.sum(axis=0)))),
                    "not yet right", "without dt")

    def total_clipped(t, p):
        from scipy.integrate import cumulative_trapezoid
        return (cumulative_trapezoid(p.sum(axis=0), t, initial=0.0),
                cumulative_trapezoid(np.clip(p.sum(axis=0), 0, None), t, initial=0.0))
    assert_feedback(exercises.check_energy(total_clipped), "not yet right", "each joint's")


def test_pose_and_tool_tip():
    from irb140.viz import Viewer
    with Viewer(datasheet()) as viewer:
        namespace = answer("pose_at_target", viewer=viewer)
        flange = viewer.frames(namespace["q_target"])[-1][:3, 3]
    assert np.linalg.norm(flange - exercises.TOOL_TARGET) < 1e-3
    assert_feedback(exercises.check_pose_at_target(namespace["q_target"]), "correct", "mm from the target")
    assert_feedback(exercises.check_pose_at_target(np.degrees(namespace["q_target"])), "not yet right", "degrees")
    assert_feedback(exercises.check_pose_at_target(np.zeros(6)), "not yet right", "mm")
    tip = answer("tool_tip")
    assert_feedback(tip["check_tool_tip"](tip["tool_tip"]), "correct")
    robot = datasheet()
    assert_feedback(exercises.check_tool_tip(lambda q: forward_kinematics(robot, q)[-1][:3, 3] + [0, 0, 0.1]),
                    "not yet right", "base's z axis")


def test_growth_fit_and_critical_path():
    n, seconds = [2, 3, 4, 5, 6], [0.011, 0.05, 0.2, 0.95, 4.1]
    namespace = answer("growth_fit", n_canonical=n, seconds_canonical=seconds)
    assert_feedback(namespace["check_growth_fit"](namespace["fit_exponential"], n, seconds), "correct", "^n")

    def log10_slope(n, seconds):
        slope, intercept = np.polyfit(n, np.log10(seconds), 1)
        return np.exp(intercept), np.exp(slope)
    assert_feedback(exercises.check_growth_fit(log10_slope, n, seconds), "not yet right", "logarithm bases")
    tasks = [3.0, 1.0, 1.0, 0.5]
    namespace = answer("critical_path", task_seconds=tasks)
    assert_feedback(namespace["check_critical_path_bound"](namespace["bound"], tasks), "correct", "1.83333")
    assert_feedback(exercises.check_critical_path_bound(4, tasks), "not yet right", "number of tasks")
    assert_feedback(exercises.check_critical_path_bound(3 / 5.5, tasks), "not yet right", "upside down")


def test_speedup():
    run = {"sequential_s": 120.0, "wall_s": 70.0, "engines": 2}
    namespace = answer("speedup", run=run)
    assert_feedback(namespace["check_speedup"](namespace["speedup"], namespace["efficiency"], 120.0, 70.0, 2),
                    "correct", "S = 1.71, E = 0.86")
    assert_feedback(exercises.check_speedup(70 / 120, 70 / 240, 120.0, 70.0, 2), "not yet right", "upside down")


def test_parfor_results_on_a_real_cluster():
    from irb140 import parallel
    robot = planar_2link()
    tasks = task_list(robot.dof)
    sequential_model = derive(robot, count_ops=False)
    with parallel.local_cluster(2) as client:
        namespace = answer("parfor_results", client=client, robot=robot, tasks=tasks, sequential_model=sequential_model)
        assert_feedback(namespace["check_parfor_results"](namespace["results"], robot, sequential_model), "correct",
                        "exactly")
        partial = namespace["results"][:-1]
    assert_feedback(exercises.check_parfor_results(partial, robot, sequential_model), "not yet right",
                    "incomplete derivation", "every task")
    assert_feedback(exercises.check_parfor_results([1, 2], robot, sequential_model), "not yet right", "TaskResult")
    other = derive(planar_2link(m1=2), count_ops=False)
    assert_feedback(exercises.check_parfor_results(namespace["results"], robot, other), "not yet right", "differ")


def test_the_excitation_exercise_names_each_slip_and_holds_on_drawn_series():
    solved = answer("excitation")
    assert_feedback(solved["check_excitation"](solved["fourier_excitation"]), "correct", "6 joints, 5 harmonics")
    right = solved["fourier_excitation"]
    for seed in range(5):
        assert_feedback(exercises.check_excitation(right, rng=np.random.default_rng(seed)), "correct")

    def unscaled(t, q0, a, b, w):
        l = np.arange(1, a.shape[1] + 1)[:, None]
        s, c = np.sin(w * l * t), np.cos(w * l * t)
        return q0[:, None] + a @ s - b @ c, a @ (w * l * c) + b @ (w * l * s), -a @ ((w * l) ** 2 * s) + b @ ((w * l) ** 2 * c)

    def base_frequency_only(t, q0, a, b, w):
        l = np.ones((a.shape[1], 1))
        s, c = np.sin(w * l * t), np.cos(w * l * t)
        return q0[:, None] + a @ (s / w) - b @ (c / w), a @ c + b @ s, -a @ (w * s) + b @ (w * c)

    def plus_cos(t, q0, a, b, w):
        q, qd, qdd = right(t, q0, a, -b, w)
        return q, qd, qdd

    assert_feedback(exercises.check_excitation(unscaled), "not yet right", "not divided by w l")
    assert_feedback(exercises.check_excitation(base_frequency_only), "not yet right", "base frequency")
    assert_feedback(exercises.check_excitation(plus_cos), "not yet right", "+ b cos")

    def only_q_right(t, q0, a, b, w):  # q right, its derivatives by finite differences of the wrong step
        q, qd, qdd = right(t, q0, a, b, w)
        return q, qd * 1.001, qdd
    assert_feedback(exercises.check_excitation(only_q_right), "not yet right", "qd of joint")
    assert_feedback(exercises.check_excitation(stub), "not done", "not done yet.")


def test_identification_exercises():
    Y3, beta, tau = exercises.lesson09._identification_data()
    n, p, samples = Y3.shape
    stack = answer("stacked_regressor")
    assert_feedback(stack["check_stacked_regressor"](stack["stack"]), "correct", "sample by sample")
    assert_feedback(exercises.check_stacked_regressor(lambda Y: np.moveaxis(Y, 1, 2).reshape(-1, Y.shape[1])),
                    "not yet right", "joint by joint")
    assert_feedback(exercises.check_stacked_regressor(lambda Y: np.moveaxis(Y, 2, 0).reshape(-1, Y.shape[1]).T),
                    "not yet right", "transpose")
    Yb = np.moveaxis(Y3, 2, 0).reshape(-1, p)
    solved = answer("least_squares", Yb=Yb, measured=tau)
    assert_feedback(solved["check_least_squares"](solved["beta"], Yb, tau), "correct")
    assert np.allclose(solved["beta"], beta, atol=0.05)  # the data's own parameters, up to the noise
    assert_feedback(exercises.check_least_squares(np.linalg.lstsq(Yb, tau.reshape(-1), rcond=None)[0], Yb, tau),
                    "not yet right", "joint by joint")
    predicted = answer("prediction", Yb_validation=Yb, beta_hat=beta, robot=exercises.lesson01._three_link_robot())
    assert_feedback(predicted["check_prediction"](predicted["predicted"], Yb, beta, n), "correct", "N m")
    assert_feedback(exercises.check_prediction((Yb @ beta).reshape(n, -1), Yb, beta, n), "not yet right",
                    "reshape(n, N)")
    for feedback in (exercises.check_stacked_regressor(stub), exercises.check_least_squares(..., Yb, tau),
                     exercises.check_prediction(None, Yb, beta, n)):
        assert_feedback(feedback, "not done", "not done yet.")


def test_beyond_the_paper_exercises():
    robot = datasheet()
    _, gravity = robot.numeric()
    from irb140.drives import drive_train
    from irb140.kinematics import geometric_jacobian
    holding = answer("holding_torque", robot=robot, gravity=gravity, geometric_jacobian=geometric_jacobian)
    assert_feedback(holding["check_holding_torque"](holding["holding_torque"]), "correct", "N m")
    assert_feedback(exercises.check_holding_torque(lambda q: -holding["holding_torque"](q)), "not yet right",
                    "the load's weight")
    assert_feedback(exercises.check_holding_torque(lambda q: geometric_jacobian(robot, q)[3:].T @ (-6 * gravity)),
                    "not yet right", "angular rows")
    small = drive_train(3, viscous=[4.0, 2.0, 1.0], coulomb=[2.0, 1.0, 0.5])
    friction = answer("friction_power", small=small)
    assert_feedback(friction["check_friction_power"](friction["friction_power"], small), "correct", "never negative")
    viscous = np.array([4.0, 2.0, 1.0])[:, None]
    assert_feedback(exercises.check_friction_power(lambda qd: (viscous * qd**2).sum(axis=0), small), "not yet right",
                    "viscous part alone")
    for feedback in (exercises.check_holding_torque(stub), exercises.check_friction_power(stub, small)):
        assert_feedback(feedback, "not done", "not done yet.")


# --- checks that cannot be fooled (the course issue's adversarial pass) ------------------------------

def corrected_split(count, processes):
    """The corrected J_p as a student writes it."""
    workers = processes - 1
    return [list(range((p - 1) * count // workers, p * count // workers)) for p in range(1, processes)]


def test_the_packages_own_implementation_is_refused_where_writing_it_is_the_exercise():
    from irb140.kinematics import geometric_jacobian, wrench_torques
    from irb140.parallel import paper_partition
    from irb140.robot import robot_from_rows
    from irb140.study.performance import fit_growth
    from irb140.simulate import inverse_dynamics  # noqa: F401  (power and energies live there)
    robot = datasheet()
    cases = [
        (exercises.check_rnea(lambda r, q, qd, qdd: rnea(r, q, qd, qdd)), "rnea.rnea"),
        (exercises.check_pendulum_torque(lambda m, l, q, qdd, g: float(rnea(
            robot_from_rows("p", [[l, 0, 0, 0]], [m], [[0, 0, 0]], [[0, 0, 0]], gravity=[0, -g, 0],
                                      physical=False), [q], [0.0], [qdd])[0])), "rnea"),
        (exercises.check_dh_transform(lambda a, d, alpha, theta: exercises.feedback.dh_matrix(a, d, alpha, theta)), "feedback.dh_matrix"),
        (exercises.check_forward_kinematics(lambda rows, q: forward_kinematics(exercises.lesson01._three_link_robot(rows),
                                                                               np.array(q))[-1]), "kinematics"),
        (exercises.check_partition(paper_partition), "parallel.paper_partition"),
        (exercises.check_growth_fit(lambda n, s: (fit_growth(n, s)["exponential"]["factor"],
                                                  fit_growth(n, s)["exponential"]["base"]),
                                    [2, 3, 4, 5], [0.01, 0.05, 0.2, 0.9]), "performance"),
        (exercises.check_holding_torque(lambda q: wrench_torques(robot, q, -6.0 * robot.numeric()[1])),
         "kinematics.wrench_torques"),
        (exercises.check_mass_matrix(lambda r, q, qd: derive(r).numeric().M(q)), "do the work"),
    ]
    for feedback, name in cases:
        assert_feedback(feedback, "not yet right", "let the package's own", name)
    # what the lessons do allow: the RNEA inside Algorithm 1, the Jacobian for J^T F
    assert_feedback(exercises.check_holding_torque(lambda q: geometric_jacobian(robot, q)[:3].T
                                                   @ (-6.0 * robot.numeric()[1])), "correct")


def test_the_packages_rnea_run_in_a_thread_is_refused_too():
    def threaded(robot, q, qd, qdd):
        import threading
        out = {}
        worker = threading.Thread(target=lambda: out.setdefault("tau", rnea(robot, q, qd, qdd)))
        worker.start()
        worker.join()
        return out["tau"]
    assert_feedback(exercises.check_rnea(threaded), "not yet right", "let the package's own", "rnea")


def test_a_function_that_changes_its_inputs_cannot_change_the_reference():
    """It zeroes q, then answers for q = 0: the reference is computed first, on the checker's own copy."""
    my_rnea = answer("rnea")["my_rnea"]

    def zeroing_rnea(robot, q, qd, qdd):
        q[:] = 0.0
        return my_rnea(robot, q, qd, qdd)

    def zeroing_mass_matrix(robot, q, qd):
        q[:] = 0.0
        return np.column_stack([rnea(robot, q, np.zeros_like(qd), np.eye(robot.dof)[j], np.zeros(3))
                                for j in range(robot.dof)])

    def zeroing_tool_tip(q):
        q[:] = 0.0
        T = forward_kinematics(datasheet(), q)[-1]
        return T[:3, 3] + 0.1 * T[:3, 2]
    for feedback in (exercises.check_rnea(zeroing_rnea), exercises.check_mass_matrix(zeroing_mass_matrix),
                     exercises.check_tool_tip(zeroing_tool_tip)):
        assert_feedback(feedback, "not yet right", "read-only")


def test_a_pose_the_arm_cannot_take_is_refused():
    from scipy.optimize import least_squares
    robot = datasheet()
    # a pose that puts the flange on the target with the upper arm beyond +110 deg (q2 about 115 deg)
    solution = least_squares(lambda x: forward_kinematics(robot, np.r_[x[:3], 0, x[3], 0])[-1][:3, 3]
                             - exercises.TOOL_TARGET, np.radians([30, 120, -200, 60]))
    outside = np.r_[solution.x[:3], 0, solution.x[3], 0]
    assert np.linalg.norm(forward_kinematics(robot, outside)[-1][:3, 3] - exercises.TOOL_TARGET) < 1e-6
    assert np.degrees(outside[1]) > 110
    assert_feedback(exercises.check_pose_at_target(outside), "not yet right", "q2 = ", "outside the IRB 140's axis range")


def test_text_booleans_complex_numbers_and_float_indices_are_not_numbers():
    run = dict(sequential_s=177.3456, wall_s=102.0987, engines=2)
    right = run["sequential_s"] / run["wall_s"]
    for speedup, efficiency, word in (("1.737", 0.87, "text"), (True, True, "booleans"),
                                      (right + 0j, right / 2 + 0j, "complex")):
        assert_feedback(exercises.check_speedup(speedup, efficiency, run["sequential_s"], run["wall_s"], 2),
                        "not yet right", word)
    assert_feedback(exercises.check_critical_path_bound("2", [3.0, 1.0, 1.0, 1.0]), "not yet right", "text")
    # a boolean among numbers: NumPy alone would read [True, 2.0] as [1.0, 2.0]
    assert_feedback(exercises.check_power(lambda tau, qd: ([list(row) for row in tau * qd], [True] + list(
        (tau * qd).sum(axis=0)[1:]))), "not yet right", "bool")
    seven = [[k] for k in range(6)]
    for five, word in (([[0.0], [1, 2], [3], [4.0, 5]], "not float"), ([["0"], [1, 2], [3], [4, 5]], "not str"),
                       ([[4, 5], [3], [1, 2], [0]], "in order"), ("[[0], [1, 2], [3], [4, 5]]", "one list")):
        assert_feedback(exercises.check_partition_by_hand(five, seven), "not yet right", word)
    assert_feedback(exercises.check_partition(lambda count, processes: [[float(x) for x in part] for part in
                                                                         corrected_split(count, processes)]),
                    "not yet right", "not float")


def test_both_partition_checkers_agree_on_every_answer():
    seven = [[k] for k in range(6)]
    for five in ([[0], [1, 2], [3], [4, 5]], [[0, 1], [2, 3], [4], [5]], [[0, 1], [2], [3, 4], [5]]):
        by_hand = exercises.check_partition_by_hand(five, seven)
        function = exercises.check_partition(
            lambda count, processes, five=five: five if (count, processes) == (6, 5) else corrected_split(
                count, processes))
        assert by_hand.passed == function.passed, (five, str(by_hand), str(function))


def test_a_speedup_from_the_printed_times_is_right():
    sequential_s, parallel_s = 177.3456, 102.0987  # printed as 177.3 s and 102.1 s
    printed = 177.3 / 102.1
    assert_feedback(exercises.check_speedup(printed, printed / 2, sequential_s, parallel_s, 2), "correct")
    assert_feedback(exercises.check_speedup(printed * 1.01, printed / 2, sequential_s, parallel_s, 2), "not yet right")


def test_a_function_that_never_returns_is_stopped(monkeypatch):
    import time
    monkeypatch.setattr(exercises.feedback, "TIME_LIMIT_S", 1.0)

    def forever(count, processes):
        while True:
            pass
    start = time.monotonic()
    assert_feedback(exercises.check_partition(forever), "not yet right", "did not return within 1 s")
    assert time.monotonic() - start < 5


def test_a_float32_answer_is_printed_with_the_digits_that_differ():
    my_rnea = answer("rnea")["my_rnea"]
    feedback = exercises.check_rnea(lambda r, q, qd, qdd: np.asarray(my_rnea(r, q, qd, qdd), dtype=np.float32))
    assert feedback.status == "not yet right"
    shown, expected = (part.split(" N m")[0] for part in str(feedback).split(" is ", 1)[1].split(", expected ", 1))
    assert shown != expected, str(feedback)


# --- lesson 11: control with the derived model ----------------------------------------------------

def test_the_control_checkers_accept_the_answers_and_say_not_done_for_stubs():
    for name, check in (("pd_gravity", "check_pd_gravity"), ("computed_torque_law", "check_computed_torque"),
                        ("rms_error", "check_rms_error")):
        solved = answer(name)
        assert_feedback(getattr(exercises, check)(solved[name]), "correct", "largest difference")
        assert_feedback(getattr(exercises, check)(stub), "not done", "not done yet.")


def test_the_control_checkers_name_the_typical_mistakes():
    kp_sign = exercises.check_pd_gravity(lambda q, qd, goal, kp, kd, G: kp * (goal - q) + kd * qd + G(q))
    assert_feedback(kp_sign, "not yet right", "+Kd qd")
    sagging = exercises.check_pd_gravity(lambda q, qd, goal, kp, kd, G: kp * (goal - q) - kd * qd)
    assert_feedback(sagging, "not yet right", "no gravity term")
    outside = exercises.check_computed_torque(lambda q, qd, q_d, qd_d, qdd_d, kp, kd, M, Cqd, G:
                                              M(q) @ qdd_d + kd * (qd_d - qd) + kp * (q_d - q) + Cqd(q, qd) + G(q))
    assert_feedback(outside, "not yet right", "PD terms left outside M")
    swapped = exercises.check_computed_torque(lambda q, qd, q_d, qd_d, qdd_d, kp, kd, M, Cqd, G:
                                              M(q) @ (qdd_d + kp * (qd_d - qd) + kd * (q_d - q)) + Cqd(q, qd) + G(q))
    assert_feedback(swapped, "not yet right", "Kp and Kd swapped")
    averaged = exercises.check_rms_error(lambda q, q_desired: np.sqrt(np.mean((q - q_desired) ** 2)))
    assert_feedback(averaged, "not yet right", "the joints averaged, not summed")
    no_root = exercises.check_rms_error(lambda q, q_desired: np.mean(np.sum((q - q_desired) ** 2, axis=0)))
    assert_feedback(no_root, "not yet right", "without the square root")


def test_the_control_checkers_refuse_the_packages_laws_and_what_is_not_a_number():
    from irb140.simulate import computed_torque, tracking_error
    from irb140.trajectory import joint_path

    def packaged(q, qd, q_d, qd_d, qdd_d, kp, kd, M, Cqd, G):
        class Model:
            pass
        model = Model()
        model.M, model.Cqd, model.G = M, Cqd, G
        path = joint_path([q_d, q_d], [1.0], check=False)
        return computed_torque(model, path, kp, kd)(0.0, q, qd)
    assert_feedback(exercises.check_computed_torque(packaged), "not yet right", "simulate.computed_torque")
    assert_feedback(exercises.check_rms_error(tracking_error), "not yet right", "simulate.tracking_error")
    assert_feedback(exercises.check_rms_error(lambda q, q_d: True), "not yet right", "booleans")
    assert_feedback(exercises.check_pd_gravity(lambda q, qd, goal, kp, kd, G: [0.0] * 5), "not yet right", "shape (6,)")


def _loop(order):
    """A control loop written with one typical mistake (or none), for the loop's checker."""
    def simulate_loop(accel, q0, qd0, law, step, steps):
        q, qd = np.array(q0, dtype=float), np.array(qd0, dtype=float)
        qs, qds = [q], [qd]
        for k in range(steps):
            t = k * step
            tau = law(t + step if order == "late" else t, q, qd)
            if order == "semi-implicit":
                qd = qd + step * accel(q, qd, tau)
                q = q + step * qd
            else:
                held = (lambda s, x, y, t=t: law(t + s, x, y)) if order == "no hold" else (lambda s, x, y, tau=tau: tau)
                a1 = accel(q, qd, held(0.0, q, qd))
                q2, qd2 = q + step / 2 * qd, qd + step / 2 * a1
                a2 = accel(q2, qd2, held(step / 2, q2, qd2))
                q3, qd3 = q + step / 2 * qd2, qd + step / 2 * a2
                a3 = accel(q3, qd3, held(step / 2, q3, qd3))
                q4, qd4 = q + step * qd3, qd + step * a3
                a4 = accel(q4, qd4, held(step, q4, qd4))
                q, qd = q + step / 6 * (qd + 2 * qd2 + 2 * qd3 + qd4), qd + step / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
            qs.append(q)
            qds.append(qd)
        return np.array(qs).T, np.array(qds).T
    return simulate_loop


def test_the_loop_checker_accepts_the_answer_on_drawn_runs_and_names_the_typical_mistakes():
    solved = answer("simulate_loop")
    assert_feedback(exercises.check_simulate_loop(solved["simulate_loop"]), "correct", "largest difference")
    assert_feedback(exercises.check_simulate_loop(_loop("right")), "correct")  # another order of the same sums
    drawn = exercises.check_simulate_loop(solved["simulate_loop"], rng=np.random.default_rng(3))
    assert_feedback(drawn, "correct")
    assert "120 steps" not in str(drawn)  # the hidden test runs another number of steps
    assert_feedback(exercises.check_simulate_loop(stub), "not done", "not done yet.")
    for order, words in (("no hold", "no zero-order hold"), ("semi-implicit", "semi-implicit Euler"),
                         ("late", "next sample's time")):
        assert_feedback(exercises.check_simulate_loop(_loop(order)), "not yet right", words)


def test_the_loop_checker_refuses_the_packages_loop_and_answers_of_the_wrong_shape():
    from irb140.simulate import fixed_step

    class Forward:
        dof = 6

        def __init__(self, accel):
            self.accel = accel

    def packaged(accel, q0, qd0, law, step, steps):
        run = fixed_step(Forward(accel), q0, qd0, steps * step, step, law)
        return run.q, run.qd
    assert_feedback(exercises.check_simulate_loop(packaged), "not yet right", "simulate.fixed_step")
    assert_feedback(exercises.check_simulate_loop(lambda accel, q0, qd0, law, step, steps: np.zeros((6, steps + 1))),
                    "not yet right", "the pair (q, qd)")
    assert_feedback(exercises.check_simulate_loop(
        lambda accel, q0, qd0, law, step, steps: (np.zeros((6, steps)), np.zeros((6, steps)))),
        "not yet right", "shape (6, 121)")


def _integrator(kind):
    """A control loop that holds the torque but integrates otherwise than one classical RK4 step per sample."""
    def simulate_loop(accel, q0, qd0, law, step, steps):
        n = len(q0)
        x = np.concatenate([q0, qd0]).astype(float)
        out = [x]
        for k in range(steps):
            tau = law(k * step, x[:n], x[n:])

            def f(y):
                return np.concatenate([y[n:], accel(y[:n], y[n:], tau)])
            if kind == "3/8 rule":
                k1 = f(x)
                k2 = f(x + step / 3 * k1)
                k3 = f(x + step * (k2 - k1 / 3))
                k4 = f(x + step * (k1 - k2 + k3))
                x = x + step / 8 * (k1 + 3 * k2 + 3 * k3 + k4)
            else:  # classical RK4 in sub-steps
                parts = int(kind.split()[0])
                for _ in range(parts):
                    h = step / parts
                    k1 = f(x)
                    k2 = f(x + h / 2 * k1)
                    k3 = f(x + h / 2 * k2)
                    k4 = f(x + h * k3)
                    x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            out.append(x)
        states = np.array(out).T
        return states[:n], states[n:]
    return simulate_loop


def test_the_loop_checker_tells_classical_rk4_from_other_integrators():
    """At the coarse run's step classical RK4 is about 1e-6 from the exact motion, far above the
    tolerance: a 3/8 rule or RK4 in sub-steps (as good as exact) does not pass, on the lesson's runs or drawn ones."""
    from irb140.exercises.lesson11 import NOT_RK4, TOLERANCE_LOOP
    assert TOLERANCE_LOOP <= 1e-9
    correct = str(exercises.check_simulate_loop(answer("simulate_loop")["simulate_loop"]))
    assert "30 steps of 0.02 s" in correct
    # the check prints classical RK4's own error at the coarse step, far above its tolerance
    own_error = float(re.search(r"classical RK4 itself is (\S+) from the exact motion", correct).group(1))
    assert own_error > 1000 * TOLERANCE_LOOP, correct
    for kind in ("3/8 rule", "4 steps"):
        for rng in (None, np.random.default_rng(5)):
            feedback = exercises.check_simulate_loop(_integrator(kind), rng=rng)
            assert_feedback(feedback, "not yet right", NOT_RK4)
            assert feedback.measured > 100 * TOLERANCE_LOOP and feedback.mistake.startswith(NOT_RK4), str(feedback)


def test_the_control_checkers_refuse_the_law_classes_the_rnea_the_regressor_and_the_compiled_rk4_step():
    from irb140.arms import datasheet
    from irb140.cache import load_or_derive
    from irb140.control import slotine_li_regressor
    from irb140.identification import true_parameters
    from irb140.rnea import rnea
    from irb140.simulate import PDLaw
    from irb140.trajectory import joint_path
    robot = datasheet()
    parameters = true_parameters(robot)
    held = exercises.check_pd_gravity(lambda q, qd, goal, kp, kd, G:
                                      PDLaw(joint_path([goal, goal], [1.0], check=False), kp, kd, G)(0.0, q, qd))
    assert_feedback(held, "not yet right", "the package's own simulate.")

    def command(qd, q_d, qd_d, qdd_d, kp, kd, q):
        return qdd_d + kd * (qd_d - qd) + kp * (q_d - q)
    by_rnea = exercises.check_computed_torque(lambda q, qd, q_d, qd_d, qdd_d, kp, kd, M, Cqd, G:
                                              rnea(robot, q, qd, command(qd, q_d, qd_d, qdd_d, kp, kd, q)))
    assert_feedback(by_rnea, "not yet right", "rnea.rnea")
    by_regressor = exercises.check_computed_torque(
        lambda q, qd, q_d, qd_d, qdd_d, kp, kd, M, Cqd, G:
        slotine_li_regressor(robot, q, qd, qd, command(qd, q_d, qd_d, qdd_d, kp, kd, q)) @ parameters)
    assert_feedback(by_regressor, "not yet right", "control.slotine_li_regressor")
    compiled = load_or_derive(robot).numeric(backend="c")

    def stepped(accel, q0, qd0, law, step, steps):
        q, qd = np.array(q0, dtype=float), np.array(qd0, dtype=float)
        qs, qds = [q], [qd]
        for k in range(steps):
            q, qd = compiled.rk4_step(q, qd, np.asarray(law(k * step, q, qd), dtype=float), step)
            qs.append(q)
            qds.append(qd)
        return np.array(qs).T, np.array(qds).T
    assert_feedback(exercises.check_simulate_loop(stepped), "not yet right", "codegen.rk4_step")


def _reachable(function):
    """What a student's code reaches from a function handed in, by its attributes: itself, the object
    of a bound method, what its closure, defaults and a partial's func and arguments hold, recursively,
    and the values in its globals (one level)."""
    import functools
    seen, todo = [], [function]
    while todo:
        item = todo.pop()
        if any(item is x for x in seen):
            continue
        seen.append(item)
        todo += [getattr(item, name) for name in ("__self__", "__wrapped__") if hasattr(item, name)]
        todo += [cell.cell_contents for cell in getattr(item, "__closure__", None) or ()]
        todo += list(getattr(item, "__defaults__", None) or ()) + list((getattr(item, "__kwdefaults__", None) or {}).values())
        if isinstance(item, functools.partial):
            todo += [item.func, *item.args, *item.keywords.values()]
    globals_ = [value for item in seen for value in (getattr(item, "__globals__", None) or {}).values()]
    return seen + globals_


def test_the_model_functions_handed_to_a_law_lead_to_no_model_object():
    """The checks of lesson 11 hand in plain functions, in class and in grading (the same code): no
    bound method whose ``__self__`` is the model's NumericDynamics, with its RNEA ``tau`` and its
    compiled RK4 step. The two tricks that went through a bound method are refused, on both inputs."""
    from irb140.codegen import NumericDynamics
    from irb140.dynamics_model import DynamicsModel
    from irb140.exercises._runner import prepare
    from irb140.exercises.lesson11 import _model_functions, _model_recipes
    for hidden in (False, True):
        for function in _model_functions(hidden)[1:]:
            reached = _reachable(function)
            assert not any(isinstance(x, (NumericDynamics, DynamicsModel)) for x in reached), function
            assert not hasattr(function, "__self__"), function
    recipes = _model_recipes()
    prepared = prepare({name: recipe for name, (recipe, _) in recipes.items()}, stack := {})
    q, qd, tau = np.random.default_rng(2).uniform(-1.0, 1.0, (3, 6))
    arguments = {"G": (q,), "M": (q,), "Cqd": (q, qd), "accel": (q, qd, tau)}
    for name, (_, local) in recipes.items():  # what the sandbox builds: the same plain functions, the same numbers
        assert type(prepared[name]) is type(local) and not hasattr(prepared[name], "__self__")
        given = arguments[name.removeprefix("hidden_")]
        assert np.array_equal(prepared[name](*given), local(*given)), name
    assert not any(isinstance(x, (NumericDynamics, DynamicsModel)) for value in stack.values() for x in value.values())

    def rnea_of_the_model(q, qd, q_d, qd_d, qdd_d, kp, kd, M, Cqd, G):
        return M.__self__.tau(q, qd, qdd_d + kd * (qd_d - qd) + kp * (q_d - q))

    def compiled_loop(accel, q0, qd0, law, step, steps):
        rk4 = accel.__self__.model.numeric(backend="c").single["rk4"]
        q, qd = np.array(q0, dtype=float), np.array(qd0, dtype=float)
        qs, qds = [q], [qd]
        for k in range(steps):
            out = rk4(q, qd, np.asarray(law(k * step, q, qd), dtype=float), float(step))
            q, qd = out[:6], out[6:]
            qs.append(q)
            qds.append(qd)
        return np.array(qs).T, np.array(qds).T
    def rnea_through_referrers(q, qd, q_d, qd_d, qdd_d, kp, kd, M, Cqd, G):  # the model's dict of functions holds tau
        import gc
        for holder in gc.get_referrers(M):
            if isinstance(holder, dict) and callable(holder.get("tau")):
                return holder["tau"](q, qd, qdd_d + kd * (qd_d - qd) + kp * (q_d - q))
        raise LookupError("no tau reachable from M")
    for rng in (None, np.random.default_rng(5)):
        assert_feedback(exercises.check_computed_torque(rnea_of_the_model, rng=rng), "not yet right", "__self__")
        assert_feedback(exercises.check_simulate_loop(compiled_loop, rng=rng), "not yet right", "__self__")
        assert_feedback(exercises.check_computed_torque(rnea_through_referrers, rng=rng), "not yet right", "no tau reachable")


def test_the_hidden_control_checks_hand_in_another_arm():
    """A law that ignores the model functions handed in and uses the lesson's arm itself is right on
    the lesson's inputs and wrong on the hidden test's, whose functions are another arm's."""
    from irb140.arms import datasheet
    from irb140.cache import load_or_derive
    own = load_or_derive(datasheet()).numeric()

    def lesson_arm(q, qd, q_d, qd_d, qdd_d, kp, kd, M, Cqd, G):
        return own.M(q) @ (qdd_d + kd * (qd_d - qd) + kp * (q_d - q)) + own.Cqd(q, qd) + own.G(q)

    def lesson_gravity(q, qd, goal, kp, kd, G):
        return kp * (goal - q) - kd * qd + own.G(q)
    for check, cheat, name in ((exercises.check_computed_torque, lesson_arm, "computed_torque_law"),
                               (exercises.check_pd_gravity, lesson_gravity, "pd_gravity")):
        assert_feedback(check(cheat), "correct")
        assert_feedback(check(cheat, rng=np.random.default_rng(1)), "not yet right")
        assert_feedback(check(answer(name)[name], rng=np.random.default_rng(1)), "correct")


# --- lesson 12: your own robot, URDF in and out -----------------------------------------------------

def test_the_urdf_checkers_accept_the_answers_and_say_not_done_for_stubs():
    solved = answer("joint_transform")
    assert_feedback(exercises.check_joint_transform(solved["joint_transform"]), "correct", "all 3 joints agree")
    assert_feedback(exercises.check_joint_transform(stub), "not done", "not done yet.")
    solved = answer("inertia_at_origin", rpy_rotation=solved["rpy_rotation"])
    assert_feedback(exercises.check_inertia_at_origin(solved["inertia_at_origin"]), "correct", "all 3 inertials agree")
    assert_feedback(exercises.check_inertia_at_origin(stub), "not done", "not done yet.")


def _rotation(rpy, order="zyx"):
    turns = {}
    for axis, angle in zip("xyz", rpy):
        c, s = np.cos(angle), np.sin(angle)
        turns[axis] = {"x": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]), "y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
                       "z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]
    return turns[order[0]] @ turns[order[1]] @ turns[order[2]]


def _joint(xyz, rpy, axis, q, order="zyx", motion_first=False, sign=1.0):
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    origin, motion = np.eye(4), np.eye(4)
    origin[:3, :3], origin[:3, 3] = _rotation(rpy, order), xyz
    motion[:3, :3] = np.eye(3) + np.sin(sign * q) * K + (1 - np.cos(q)) * K @ K
    return motion @ origin if motion_first else origin @ motion


def test_the_urdf_checkers_name_the_typical_mistakes():
    assert _joint((0.1, 0.2, 0.3), (0.3, -0.5, 1.1), (0.48, 0.6, 0.64), 0.7).shape == (4, 4)
    assert_feedback(exercises.check_joint_transform(lambda *a: _joint(*a, order="xyz")), "not yet right",
                    "Rx(roll) Ry(pitch) Rz(yaw)")
    assert_feedback(exercises.check_joint_transform(lambda *a: _joint(*a, motion_first=True)), "not yet right",
                    "motion applied before the origin")
    assert_feedback(exercises.check_joint_transform(lambda *a: _joint(*a, sign=-1.0)), "not yet right", "turned by -q")

    def inertia(mass, xyz, rpy, I, shift=1.0, rotate=True):
        R, c = _rotation(rpy) if rotate else np.eye(3), np.asarray(xyz)
        return R @ I @ R.T + shift * mass * ((c @ c) * np.eye(3) - np.outer(c, c))
    assert_feedback(exercises.check_inertia_at_origin(lambda *a: inertia(*a, shift=0.0)), "not yet right",
                    "no parallel-axis term")
    assert_feedback(exercises.check_inertia_at_origin(lambda *a: inertia(*a, shift=-1.0)), "not yet right",
                    "parallel-axis term subtracted")
    assert_feedback(exercises.check_inertia_at_origin(lambda *a: inertia(*a, rotate=False)), "not yet right",
                    "rotation left out")


def test_the_urdf_checkers_refuse_the_packages_reader_and_what_is_not_a_number():
    from irb140.exercises.lesson12 import inertia_at_origin
    from irb140.urdf import joint_transform
    assert_feedback(exercises.check_joint_transform(joint_transform), "not yet right", "urdf.joint_transform")
    assert_feedback(exercises.check_inertia_at_origin(inertia_at_origin), "not yet right", "lesson12.inertia_at_origin")
    assert_feedback(exercises.check_joint_transform(lambda *a: np.eye(3)), "not yet right", "shape (4, 4)")
    assert_feedback(exercises.check_inertia_at_origin(lambda *a: [[1j, 0, 0], [0, 1, 0], [0, 0, 1]]), "not yet right",
                    "real")


# --- lesson 13: Jacobians, singularities and inverse kinematics ------------------------------------------

def lesson13_answers():
    from irb140.kinematics import geometric_jacobian
    solved = answer("jacobian")
    solved.update(answer("manipulability"))
    solved = answer("dls_step", **solved)
    return answer("ik_dls", geometric_jacobian=geometric_jacobian, **solved)


def test_the_lesson13_checkers_accept_the_answers_on_the_lessons_and_drawn_inputs():
    solved = lesson13_answers()
    assert_feedback(exercises.check_jacobian(solved["jacobian"]), "correct", "all 4 chains agree")
    assert_feedback(exercises.check_manipulability(solved["manipulability"]), "correct", "all 13 Jacobians agree",
                    "10 singular ones")
    assert_feedback(exercises.check_dls_step(solved["dls_step"]), "correct", "all 3 steps agree")
    assert_feedback(exercises.check_ik_solver(solved["ik_dls"]), "correct", "all 5 runs replay step by step")
    rng = np.random.default_rng(13)
    for check, name in ((exercises.check_jacobian, "jacobian"), (exercises.check_manipulability, "manipulability"),
                        (exercises.check_dls_step, "dls_step"), (exercises.check_ik_solver, "ik_dls")):
        assert_feedback(check(solved[name], rng=rng), "correct")
        assert_feedback(check(solved[name], rng=np.random.default_rng(7)), "correct")
        assert_feedback(check(stub), "not done", "not done yet.")


def test_the_ik_checker_starts_one_visible_case_at_the_singular_home_pose():
    from irb140.exercises.lesson13 import IK_CASES
    from irb140.jacobians import singularity_measures
    assert any(abs(singularity_measures(datasheet(), start).wrist) < 1e-12 and not any(start) for _, start, _ in IK_CASES)


def test_the_manipulability_checker_has_a_negative_det_j_and_singular_ones_in_both_tests():
    from irb140.exercises.lesson13 import _drawn_manipulability, JACOBIAN_POSES, SINGULAR_POSES
    from irb140.kinematics import geometric_jacobian
    visible = [geometric_jacobian(datasheet(), q) for q in JACOBIAN_POSES + SINGULAR_POSES]
    for samples in (visible, _drawn_manipulability(np.random.default_rng(4))):
        square = [J for J in samples if J.shape == (6, 6)]
        assert any(np.linalg.det(J) < -1e-3 for J in square)
        assert sum(np.linalg.svd(J, compute_uv=False)[-1] < 1e-12 for J in square) >= 8


def test_the_manipulability_checker_has_a_singular_non_square_j_whose_det_rounds_below_zero():
    from irb140.exercises.lesson13 import _singular_position_rows
    for rng in (np.random.default_rng(13), np.random.default_rng(4)):
        rows = _singular_position_rows(rng)
        assert all(J.shape == (3, 6) and np.linalg.svd(J, compute_uv=False)[-1] < 1e-9 for J in rows)
        assert np.linalg.det(rows[-1] @ rows[-1].T) < 0.0

    def square_or_root(J):  # |det J| where square, the root without max(det, 0) otherwise
        return abs(np.linalg.det(J)) if J.shape[0] == J.shape[1] else np.sqrt(np.linalg.det(J @ J.T))
    with np.errstate(invalid="ignore"):
        for rng in (None, np.random.default_rng(1), np.random.default_rng(2)):
            assert_feedback(exercises.check_manipulability(square_or_root, rng=rng), "not yet right", "is NaN")


def test_the_published_rotation_vector_keeps_the_sign_of_a_half_turn():
    from scipy.spatial.transform import Rotation
    from irb140.inverse_kinematics import rotation_log
    rotation_vector = lesson13_answers()["rotation_vector"]
    rng = np.random.default_rng(0)
    for _ in range(50):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        R = Rotation.from_rotvec((np.pi - 10 ** rng.uniform(-9, -6.5)) * axis).as_matrix()
        assert np.allclose(rotation_vector(R), rotation_log(R), atol=1e-6)


def test_the_lesson13_checkers_name_the_typical_mistakes():
    from irb140.kinematics import geometric_jacobian as package_jacobian
    solved = lesson13_answers()
    jacobian = solved["jacobian"]

    def swapped_cross(frames):
        J = jacobian(frames)
        return np.vstack([-J[:3], J[3:]])

    def next_axis(frames):
        J = np.zeros((6, len(frames) - 1))
        for j in range(len(frames) - 1):
            z, o = frames[j + 1][:3, 2], frames[j + 1][:3, 3]
            J[:3, j], J[3:, j] = np.cross(z, frames[-1][:3, 3] - o), z
        return J

    def wrist_centre(frames):
        J = np.zeros((6, len(frames) - 1))
        for j in range(len(frames) - 1):
            z, o = frames[j][:3, 2], frames[j][:3, 3]
            J[:3, j], J[3:, j] = np.cross(z, frames[4][:3, 3] - o), z
        return J
    assert_feedback(exercises.check_jacobian(swapped_cross), "not yet right", "factors swapped")
    assert_feedback(exercises.check_jacobian(next_axis), "not yet right", "z_{j-1}")
    assert_feedback(exercises.check_jacobian(lambda frames: np.vstack([jacobian(frames)[3:], jacobian(frames)[:3]])),
                    "not yet right", "angular rows first")
    assert_feedback(exercises.check_jacobian(wrist_centre), "not yet right", "frame 4's origin")
    assert_feedback(exercises.check_jacobian(lambda frames: package_jacobian(datasheet(), np.zeros(6))),
                    "not yet right", "kinematics.geometric_jacobian")

    assert_feedback(exercises.check_manipulability(lambda J: np.linalg.det(J @ J.T)), "not yet right", "square root")
    assert_feedback(exercises.check_manipulability(lambda J: np.sqrt(abs(np.linalg.det(J.T @ J)))), "not yet right",
                    "J^T J")
    signed = exercises.check_manipulability(lambda J: np.linalg.det(J) if J.shape[0] == J.shape[1]
                                            else np.sqrt(max(np.linalg.det(J @ J.T), 0.0)))
    assert_feedback(signed, "not yet right", "det J itself")
    with np.errstate(invalid="ignore"):  # the naive root: NaN where det(J J^T) rounds below zero
        naive = exercises.check_manipulability(lambda J: np.sqrt(np.linalg.det(J @ J.T)))
    assert_feedback(naive, "not yet right", "is NaN", "rounded below zero", "max(det, 0)")
    assert_feedback(exercises.check_manipulability(lambda J: np.sqrt(max(np.linalg.det(J @ J.T), 0.0))), "correct")

    def step(J, e, damping, power=2, sign=1.0):
        return sign * J.T @ np.linalg.solve(J @ J.T + damping**power * np.eye(len(e)), e)
    assert_feedback(exercises.check_dls_step(lambda J, e, d: step(J, e, d, power=1)), "not yet right", "lambda^2")
    assert_feedback(exercises.check_dls_step(lambda J, e, d: step(J, e, d, sign=-1.0)), "not yet right", "against the error")
    assert_feedback(exercises.check_dls_step(lambda J, e, d: J.T @ e), "not yet right", "transpose method")
    assert_feedback(exercises.check_dls_step(lambda J, e, d: np.linalg.pinv(J) @ e), "not yet right", "no damping")
    from irb140.inverse_kinematics import dls_step
    assert_feedback(exercises.check_dls_step(dls_step), "not yet right", "inverse_kinematics.dls_step")


def test_the_ik_checker_replays_each_step_and_names_the_mistakes():
    from irb140.kinematics import geometric_jacobian

    def solver(robot, target, q0, damping, steps, clip=True, rows=6, flange_frame=False, stop=True, keep=True,
               until="each part", wrap=False, sine=False):
        low, high = np.array(robot.joint_limits).T
        iterates = [np.array(q0, dtype=float)]
        while len(iterates) <= steps:
            q = iterates[-1]
            T = forward_kinematics(robot, q)[-1]
            R = target[:3, :3] @ T[:3, :3].T
            angle = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
            skew = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / 2
            error = np.concatenate([target[:3, 3] - T[:3, 3],
                                    skew * (angle / np.sin(angle) if angle > 1e-9 and not sine else 1.0)])
            done = {"each part": np.linalg.norm(error[:3]) <= 1e-6 and np.linalg.norm(error[3:]) <= 1e-6,
                    "combined": np.linalg.norm(error) <= 1e-6, "position": np.linalg.norm(error[:3]) <= 1e-6}[until]
            if stop and done:
                break
            if flange_frame:
                error[3:] = T[:3, :3].T @ error[3:]
            J = geometric_jacobian(robot, q)[:rows]
            step = J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(rows), error[:rows])
            following = np.angle(np.exp(1j * (q + step))) if wrap else q + step
            iterates.append(np.clip(following, low, high) if clip else following)
        return np.array(iterates) if keep else iterates[-1]
    assert_feedback(exercises.check_ik_solver(solver), "correct", "replay step by step")
    for rng in (None, np.random.default_rng(5)):
        assert_feedback(exercises.check_ik_solver(lambda *a: solver(*a, clip=False), rng=rng), "not yet right",
                        "no projection into the axis ranges")
    assert_feedback(exercises.check_ik_solver(lambda *a: solver(*a, rows=3)), "not yet right", "position error alone")
    assert_feedback(exercises.check_ik_solver(lambda *a: solver(*a, flange_frame=True)), "not yet right", "R^T R*")
    assert_feedback(exercises.check_ik_solver(lambda *a: solver(*a, stop=False)), "not yet right",
                    "already within the tolerances")
    assert_feedback(exercises.check_ik_solver(lambda *a: solver(*a, keep=False)), "not yet right",
                    "not only the last q")
    # the stopping rule and the wrap: wrong in class and on every drawn set (each has a case of each kind)
    for rng in (None, np.random.default_rng(1), np.random.default_rng(2)):
        assert_feedback(exercises.check_ik_solver(lambda *a: solver(*a, until="combined"), rng=rng), "not yet right",
                        "combined norm")
        assert_feedback(exercises.check_ik_solver(lambda *a: solver(*a, until="position"), rng=rng), "not yet right",
                        "position error alone")
        assert_feedback(exercises.check_ik_solver(lambda *a: solver(*a, wrap=True), rng=rng), "not yet right",
                        "wrapped into (-pi, pi]")
    assert_feedback(exercises.check_ik_solver(lambda *a: solver(*a, sine=True)), "not yet right", "sin(theta) a")
    short = exercises.check_ik_solver(lambda robot, target, q0, damping, steps: solver(robot, target, q0, damping, 2))
    assert_feedback(short, "not yet right", "go on until both are within 1e-6")
    from irb140.inverse_kinematics import solve_ik
    assert_feedback(exercises.check_ik_solver(lambda robot, target, q0, damping, steps: [q0, solve_ik(robot, target, q0).q]),
                    "not yet right", "inverse_kinematics")


def test_an_ik_solver_that_reaches_the_target_some_other_way_is_not_the_exercise():
    from scipy.optimize import least_squares
    from scipy.spatial.transform import Rotation

    def error_of(robot, q, target):
        T = forward_kinematics(robot, q)[-1]
        return np.r_[target[:3, 3] - T[:3, 3], Rotation.from_matrix(target[:3, :3] @ T[:3, :3].T).as_rotvec()]

    def optimiser(robot, target, q0, damping, steps):
        low, high = np.array(robot.joint_limits).T
        found = least_squares(lambda q: error_of(robot, q, target), q0, bounds=(low, high)).x
        return np.array([q0, found])
    feedback = exercises.check_ik_solver(lambda *a: optimiser(*a))
    assert_feedback(feedback, "not yet right", "q_1", "replayed from your q_0")


def test_a_float32_or_float16_answer_is_named_as_such():
    """float32 keeps about 7 significant digits, float16 3: an answer in either fails the 1e-9
    tolerance with the digits shown, and the feedback says why; a float32 step inside a float64
    result is named when the entries that differ are float32 numbers; a float64 answer with another
    mistake is not, even one off by as much as float32's rounding (a rounded constant, a small slip)."""
    reference = answer("dh_transform")["dh_transform"]
    single = exercises.check_dh_transform(lambda *row: reference(*row).astype(np.float32))
    assert_feedback(single, "not yet right", "Your answer is float32 (about 7 significant digits): compute in float64.")
    half = exercises.check_dh_transform(lambda *row: reference(*row).astype(np.float16), rng=np.random.default_rng(5))
    assert_feedback(half, "not yet right", "Your answer is float16 (about 3 significant digits)")
    inside = exercises.check_dh_transform(lambda *row: reference(*row).astype(np.float32).astype(float) * (1 + 1e-12))
    assert_feedback(inside, "not yet right", "are float32 numbers", "compute it in float64")

    def rotation_in_float32(*row):  # the turn computed in float32, the offsets in float64
        T = reference(*row)
        T[:3, :3] = T[:3, :3].astype(np.float32)
        return T

    assert_feedback(exercises.check_dh_transform(rotation_in_float32), "not yet right", "are float32 numbers")
    rnea_answer = answer("rnea")["my_rnea"]
    for feedback in (  # float64 answers off by 1e-7 to 1e-5 of their size: no word of float32
            exercises.check_dh_transform(lambda a, d, alpha, theta: reference(a, d, alpha * 3.14159 / np.pi, theta)),
            exercises.check_dh_transform(lambda a, d, alpha, theta: reference(a, d, alpha, theta + 1e-6)),
            exercises.check_rnea(lambda *state: np.asarray(rnea_answer(*state)) * (1 + 2e-6))):
        assert_feedback(feedback, "not yet right")
        assert "float" not in str(feedback), str(feedback)
    swapped = exercises.check_dh_transform(lambda a, d, alpha, theta: reference(d, a, alpha, theta))
    assert_feedback(swapped, "not yet right", "swapping a and d")
    assert "float" not in str(swapped)
    off = exercises.check_dh_transform(lambda *row: reference(*row) + 1e-3)  # a float64 answer off by more than rounding
    assert_feedback(off, "not yet right")
    assert "float" not in str(off)
    chained = answer("forward_kinematics", **answer("dh_transform"))["chain_pose"]
    assert_feedback(exercises.check_forward_kinematics(lambda rows, q: chained(rows, q).astype(np.float32)),
                    "not yet right", "float32")
    assert_feedback(exercises.check_dh_transform(reference), "correct")


# --- lesson 14: task-space and impedance control ----------------------------------------------------

def test_the_task_space_checkers_accept_the_answers_on_drawn_inputs_too_and_say_not_done_for_stubs():
    for name, check in (("task_inertia", "check_task_inertia"), ("task_pd", "check_task_pd"),
                        ("wall_force", "check_wall_force")):
        solved = answer(name)
        for rng in (None, np.random.default_rng(3), np.random.default_rng(4)):
            assert_feedback(getattr(exercises, check)(solved[name], rng=rng), "correct", "largest difference")
        assert_feedback(getattr(exercises, check)(stub), "not done", "not done yet.")


def test_the_task_space_checkers_name_the_typical_mistakes():
    inv, solve, pinv = np.linalg.inv, np.linalg.solve, np.linalg.pinv
    assert_feedback(exercises.check_task_inertia(lambda M, J: inv(J @ M @ J.T)), "not yet right", "M where M^-1 belongs")
    assert_feedback(exercises.check_task_inertia(lambda M, J: J @ solve(M, J.T)), "not yet right", "outer inverse left out")
    assert_feedback(exercises.check_task_inertia(lambda M, J: pinv(J).T @ M @ pinv(J)), "not yet right", "pseudo-inverse")
    assert_feedback(exercises.check_task_inertia(lambda M, J: inv(J.T @ solve(M, J))), "not yet right", "raised")

    def law(sign_kd=-1.0, gravity=1.0, mapping=None, swap=False):
        def task_pd(qd, x, J, G, x_goal, kp, kd):
            a, b = (kd, kp) if swap else (kp, kd)
            force = a @ (x_goal - x) + sign_kd * b @ (J @ qd)
            return (mapping(J) if mapping else J.T) @ force + gravity * G
        return task_pd
    assert_feedback(exercises.check_task_pd(law(sign_kd=1.0)), "not yet right", "+Kd xd")
    assert_feedback(exercises.check_task_pd(law(gravity=0.0)), "not yet right", "no gravity term")
    assert_feedback(exercises.check_task_pd(law(gravity=-1.0)), "not yet right", "G subtracted")
    assert_feedback(exercises.check_task_pd(law(swap=True), rng=np.random.default_rng(5)), "not yet right",
                    "Kp and Kd swapped")
    assert_feedback(exercises.check_task_pd(law(mapping=pinv)), "not yet right", "pseudo-inverse J^+ F")
    assert_feedback(exercises.check_task_pd(law(mapping=lambda J: J)), "not yet right", "raised")

    def wall(sign=1.0, clamp=True, outward=False, damp_outside=False, whole_velocity=False):
        def wall_force(x, xd, point, normal, stiffness, damping):
            depth = normal @ ((x - point) if outward else (point - x))
            if depth <= 0:
                return -damping * (normal @ xd) * normal if damp_outside else np.zeros(3)
            if whole_velocity:
                return stiffness * depth * normal - damping * xd
            push = stiffness * depth - damping * (normal @ xd)
            return sign * (max(push, 0.0) if clamp else push) * normal
        return wall_force
    for rng in (None, np.random.default_rng(6)):
        assert_feedback(exercises.check_wall_force(wall(sign=-1.0), rng=rng), "not yet right", "the wall pulls the tool in")
        assert_feedback(exercises.check_wall_force(wall(clamp=False), rng=rng), "not yet right", "no max(., 0)")
        assert_feedback(exercises.check_wall_force(wall(outward=True), rng=rng), "not yet right", "n . (x - point)")
        assert_feedback(exercises.check_wall_force(wall(damp_outside=True), rng=rng), "not yet right",
                        "the damper outside the wall")
        assert_feedback(exercises.check_wall_force(wall(whole_velocity=True), rng=rng), "not yet right",
                        "the whole velocity")


def test_a_wall_force_without_the_contact_test_fails_on_the_lessons_inputs_and_on_drawn_ones():
    # max(k delta - c n . xd, 0) n everywhere: outside, close and approaching fast, it pushes (k |delta| < c |v|)
    def no_contact_test(x, xd, point, normal, stiffness, damping):
        return max(stiffness * (normal @ (point - x)) - damping * (normal @ xd), 0.0) * normal
    assert_feedback(exercises.check_wall_force(no_contact_test), "not yet right", "a push while outside the wall")
    for seed in range(200):
        assert_feedback(exercises.check_wall_force(no_contact_test, rng=np.random.default_rng(seed)), "not yet right",
                        "a push while outside the wall")


def test_a_task_inertia_that_assumes_three_task_coordinates_fails_in_class_and_on_the_drawn_tasks():
    def three_rows(M, J):
        return np.linalg.solve(J @ np.linalg.solve(M, J.T), np.eye(3))
    assert_feedback(exercises.check_task_inertia(three_rows), "not yet right", "raised")  # the lesson's 2- and 1-row tasks
    for seed in range(50):
        assert exercises.check_task_inertia(three_rows, rng=np.random.default_rng(seed)).status == "not yet right"


def test_a_task_pd_that_keeps_only_the_gains_diagonals_is_named_in_class():
    def diagonals(qd, x, J, G, x_goal, kp, kd):
        return J.T @ (np.diag(kp) * (x_goal - x) - np.diag(kd) * (J @ qd)) + G
    for rng in (None, np.random.default_rng(8)):
        assert_feedback(exercises.check_task_pd(diagonals, rng=rng), "not yet right", "only the gains' diagonals")


def test_a_task_space_mistake_is_named_only_when_it_gives_the_answer_on_every_state():
    # an all-zero force agrees with the inward penetration n . (x - point) inside the wall, not outside it
    for rng in (None, np.random.default_rng(9)):
        feedback = exercises.check_wall_force(lambda x, xd, point, normal, stiffness, damping: np.zeros(3), rng=rng)
        assert_feedback(feedback, "not yet right")
        assert feedback.mistake == "" and "exactly what" not in str(feedback), str(feedback)
    feedback = exercises.check_task_pd(lambda qd, x, J, G, x_goal, kp, kd: G)  # G alone: no mistake gives it everywhere
    assert_feedback(feedback, "not yet right")
    assert feedback.mistake == "", str(feedback)


def test_the_task_space_checkers_refuse_the_packages_task_space_module_and_a_table_of_values():
    from irb140.task_space import operational_inertia, Wall
    assert_feedback(exercises.check_task_inertia(operational_inertia), "not yet right", "task_space.operational_inertia")
    assert_feedback(exercises.check_wall_force(lambda x, xd, p, n, k, c: Wall(p, n, k, c).force(x, xd)),
                    "not yet right", "task_space.")
    # an answer that only remembers the lesson's inputs fails the drawn ones
    seen = {}
    right = answer("task_inertia")["task_inertia"]
    exercises.check_task_inertia(lambda M, J: seen.setdefault(M.tobytes(), right(M, J)))
    table = exercises.check_task_inertia(lambda M, J: seen.get(M.tobytes(), np.eye(3)), rng=np.random.default_rng(7))
    assert table.status == "not yet right"
    assert_feedback(exercises.check_task_pd(lambda qd, x, J, G, x_goal, kp, kd: np.zeros(5)), "not yet right", "shape (6,)")


def test_a_jacobian_by_finite_differences_has_nothing_to_difference():
    """The student gets only frames: an answer that recovers the IRB 140's q from them and differences its
    forward kinematics (4th order, 1e-13 off) fails on the rigid frames no DH table makes, in class too."""
    robot = datasheet()
    offsets = np.array([float(link.theta_offset) for link in robot.links])

    def differences(frames, h=1e-3):
        relative = [np.linalg.solve(frames[j], frames[j + 1]) for j in range(len(frames) - 1)]
        q = np.array([np.arctan2(T[1, 0], T[0, 0]) for T in relative]) - offsets[:len(relative)]
        J = np.zeros((6, len(q)))
        if len(q) != robot.dof:  # frames of another chain: no forward kinematics to difference
            return J
        R = forward_kinematics(robot, q)[-1][:3, :3]
        for j in range(len(q)):
            D = sum(w * forward_kinematics(robot, q + k * h * np.eye(len(q))[j])[-1]
                    for w, k in ((1, -2), (-8, -1), (8, 1), (-1, 2))) / (12 * h)
            W = D[:3, :3] @ R.T
            J[:, j] = np.r_[D[:3, 3], W[2, 1], W[0, 2], W[1, 0]]
        return J
    assert_feedback(exercises.check_jacobian(differences), "not yet right", "for 6 rigid frames (5 joints)")
