"""Simulation: torque along a path, power and energy identities, forward dynamics."""

import csv
import warnings
from dataclasses import replace

import numpy as np
import pytest

from irb140.rnea import rnea
from irb140.simulate import (computed_torque, feedforward, forward_dynamics, inverse_dynamics, kinetic_energy,
                             potential_energy)
from irb140.trajectory import DEMO_DURATIONS, demo_path, demo_trajectory, DEMO_WAYPOINTS_DEG, joint_path


@pytest.fixture(scope="module")
def datasheet_numeric(irb140_models):
    return irb140_models["datasheet"].numeric()


def test_torque_along_a_path_equals_pointwise_rnea(irb140_models, datasheet_numeric):
    trajectory = demo_trajectory(rate=50)
    result = inverse_dynamics(datasheet_numeric, trajectory)
    robot = irb140_models["datasheet"].robot
    for k in range(0, trajectory.t.size, 37):
        expected = rnea(robot, trajectory.q[:, k], trajectory.qd[:, k], trajectory.qdd[:, k])
        np.testing.assert_allclose(result.tau[:, k], expected, rtol=1e-12, atol=1e-10)


def test_power_and_energy_identities(datasheet_numeric):
    result = inverse_dynamics(datasheet_numeric, demo_trajectory(rate=200))
    np.testing.assert_allclose(result.power, result.tau * result.qd)
    np.testing.assert_allclose(result.total_power, result.power.sum(axis=0))  # additive, no "coupling" term
    np.testing.assert_allclose(np.gradient(result.net_energy, result.t)[2:-2], result.total_power[2:-2],
                               atol=0.05 * result.peak("total_power"))
    assert np.all(np.diff(result.drawn_energy) >= -1e-12)
    assert np.all(result.drawn_energy >= result.net_energy - 1e-9)
    assert result.drawn_energy[-1] > 0
    assert result.units["tau"] == "N m" and result.units["net_energy"] == "J"


def test_net_work_equals_the_change_of_mechanical_energy(irb140_models, datasheet_numeric):
    # rest to rest at different poses: the net work is the gain in potential energy
    path = joint_path(np.deg2rad([[0, 0, 0, 0, 0, 0], [20, 40, -30, 10, 30, 0]]), [1.5])
    result = inverse_dynamics(datasheet_numeric, path.sample(2000))
    robot = irb140_models["datasheet"].robot
    gained = potential_energy(robot, path.waypoints[1]) - potential_energy(robot, path.waypoints[0])
    assert result.net_energy[-1] == pytest.approx(float(gained), rel=1e-5)


def test_free_swing_conserves_energy(irb140_models, datasheet_numeric):
    robot = irb140_models["datasheet"].robot
    q0 = np.deg2rad([0, 30, -20, 10, 40, 0])
    swing = forward_dynamics(datasheet_numeric, q0, np.zeros(6), 2.0)
    energy = kinetic_energy(datasheet_numeric, swing.q, swing.qd) + potential_energy(robot, swing.q)
    assert np.max(np.abs(swing.qd)) > 1.0  # it really swung
    assert np.max(np.abs(energy - energy[0])) / abs(energy[0]) < 1e-6


def test_potential_energy_gradient_is_gravity_torque(irb140_models, datasheet_numeric, rng):
    robot = irb140_models["datasheet"].robot
    q = rng.uniform(-1, 1, 6)
    step = 1e-6
    gradient = [(potential_energy(robot, q + step * e) - potential_energy(robot, q - step * e)) / (2 * step)
                for e in np.eye(6)]
    np.testing.assert_allclose(gradient, datasheet_numeric.G(q), atol=1e-6)


def test_inverse_then_forward_dynamics_reproduces_the_path(datasheet_numeric):
    # open loop, so only over one segment: an arm under gravity amplifies any error exponentially
    path = joint_path(np.deg2rad(DEMO_WAYPOINTS_DEG[:2]), DEMO_DURATIONS[:1])
    run = forward_dynamics(datasheet_numeric, path.evaluate(0.0)[0], np.zeros(6), path.duration,
                           torque=feedforward(datasheet_numeric, path))
    np.testing.assert_allclose(run.q, path.evaluate(run.t)[0], atol=1e-8)


def test_computed_torque_tracks_the_demo(datasheet_numeric):
    path = demo_path()
    start = path.evaluate(0.0)[0] + np.deg2rad(2.0)  # start 2 degrees off: the loop pulls it in
    run = forward_dynamics(datasheet_numeric, start, np.zeros(6), path.duration,
                           torque=computed_torque(datasheet_numeric, path), rtol=1e-8, atol=1e-10)
    error = np.abs(run.q - path.evaluate(run.t)[0])
    assert error[:, 0].max() == pytest.approx(np.deg2rad(2.0))
    assert error[:, run.t > 1.0].max() < 1e-4


def test_csv_holds_every_sample_with_units(datasheet_numeric, tmp_path):
    result = inverse_dynamics(datasheet_numeric, demo_trajectory(rate=20))
    path = result.to_csv(tmp_path / "run.csv")
    rows = list(csv.reader(path.open()))
    assert rows[0][:2] == ["t [s]", "q1 [rad]"] and "tau2 [N m]" in rows[0] and rows[0][-1] == "E_drawn [J]"
    assert len(rows) == result.t.size + 1
    assert float(rows[-1][rows[0].index("P_total [W]")]) == pytest.approx(result.total_power[-1])


@pytest.mark.parametrize("change, message", [
    (dict(q=np.full((6, 5), np.nan)), "q: contains NaN"),
    (dict(qd=np.zeros((5, 5))), r"qd: expected shape \(6,\)"),
    (dict(t=np.array([0.0, 0.1, 0.1, 0.3, 0.4])), "t: sample times must be finite and strictly increasing"),
    (dict(t=-np.arange(5.0)), "strictly increasing"),
])
def test_bad_trajectories_give_clear_errors(datasheet_numeric, change, message):
    trajectory = replace(demo_trajectory(rate=20), t=np.arange(5) * 0.1, q=np.zeros((6, 5)),
                         qd=np.zeros((6, 5)), qdd=np.zeros((6, 5)))
    with pytest.raises(ValueError, match=message):
        inverse_dynamics(datasheet_numeric, replace(trajectory, **change))


def test_forward_dynamics_refuses_bad_input(datasheet_numeric):
    with pytest.raises(ValueError, match="duration: -1"):
        forward_dynamics(datasheet_numeric, np.zeros(6), np.zeros(6), -1)
    with pytest.raises(ValueError, match="q0: contains NaN"):
        forward_dynamics(datasheet_numeric, np.full(6, np.nan), np.zeros(6), 1)


def test_the_paper_figure_search_measures_what_the_simulation_measures():
    from irb140.arms import datasheet, paper
    from irb140.study.figures import paper_figure_search
    from irb140.trajectory import demo_path
    rows = paper_figure_search([paper(), datasheet()], payload_masses=(0.0, 3.0), speeds=(1.0, 2.0))
    assert len(rows) == 8 and [r.error for r in rows] == sorted(r.error for r in rows)
    by_key = {(r.robot, r.payload_kg, r.speed): r for r in rows}
    name = datasheet().name
    # a path run twice as fast: every joint rate doubles exactly
    assert by_key[(name, 0.0, 2.0)].peak_joint_speed == pytest.approx(2 * by_key[(name, 0.0, 1.0)].peak_joint_speed)
    # the RNEA route of the search equals the derived model's route of lesson 06
    from irb140.cache import load_or_derive
    from irb140.simulate import inverse_dynamics
    result = inverse_dynamics(load_or_derive(datasheet()).numeric(), demo_path().sample(rate=100.0))
    row = by_key[(name, 0.0, 1.0)]
    assert row.peak_tau2 == pytest.approx(result.peak("tau", 1), rel=1e-9)
    assert row.drawn_energy == pytest.approx(result.drawn_energy[-1], rel=1e-9)
    # a payload at the flange raises the holding torque of joint 2 on this path
    assert by_key[(name, 3.0, 1.0)].peak_tau2 > row.peak_tau2
    # asked for a row's own figures, the search puts that row first, with no difference
    target = {"peak_tau2": row.peak_tau2, "peak_power": row.peak_power, "drawn_energy": row.drawn_energy}
    best = paper_figure_search([datasheet()], (0.0, 3.0), (1.0, 2.0), targets=target)[0]
    assert (best.payload_kg, best.speed, best.error) == (0.0, 1.0, 0.0)


# --- using the model: kept numeric functions, the Coriolis matrix, fixed-step loops (issue 22) ---

def test_numeric_functions_are_made_once_per_model_and_backend(irb140_models):
    model = irb140_models["paper"]
    first = model.numeric()
    assert model.numeric() is first and model.numeric(backend="c") is not first
    assert replace(model, method="copied").numeric() is not first  # another model value, its own functions


def test_the_numeric_coriolis_matrix_gives_cqd_and_a_skew_mdot_minus_2c(datasheet_numeric, rng):
    q, qd = rng.uniform(-2.0, 2.0, (2, 6, 5))
    C = datasheet_numeric.C(q, qd)
    assert C.shape == (6, 6, 5)
    np.testing.assert_allclose(np.einsum("ijk,jk->ik", C, qd), datasheet_numeric.Cqd(q, qd), atol=1e-12)
    for k in range(5):
        np.testing.assert_allclose(datasheet_numeric.C(q[:, k], qd[:, k]), C[:, :, k], atol=1e-14)
        h = 1e-6  # dM/dt along the motion, by central differences
        M_dot = (datasheet_numeric.M(q[:, k] + h * qd[:, k]) - datasheet_numeric.M(q[:, k] - h * qd[:, k])) / (2 * h)
        S = M_dot - 2 * C[:, :, k]
        assert np.max(np.abs(S + S.T)) < 1e-7 * max(1.0, np.max(np.abs(M_dot)))  # skew: passivity
        assert np.max(np.abs(S)) > 1e-3  # and not trivially zero


def test_accelerations_invert_the_inverse_dynamics(datasheet_numeric, rng):
    from irb140.simulate import accelerations
    for _ in range(5):
        q, qd, qdd = rng.uniform(-2.0, 2.0, (3, 6))
        np.testing.assert_allclose(accelerations(datasheet_numeric, q, qd, datasheet_numeric.tau(q, qd, qdd)), qdd,
                                   atol=1e-9)


def _swing_energy_drift(numeric, robot, step, method, duration=1.0):
    from irb140.simulate import fixed_step
    swing = fixed_step(numeric, np.deg2rad([0, 30, -20, 10, 40, 0]), np.zeros(6), duration, step, method=method)
    energy = kinetic_energy(numeric, swing.q, swing.qd) + potential_energy(robot, swing.q)
    return np.max(np.abs(energy - energy[0])) / abs(energy[0]), swing


def test_rk4_conserves_a_free_swings_energy_to_fourth_order(irb140_models, datasheet_numeric):
    robot = irb140_models["datasheet"].robot
    coarse, swing = _swing_energy_drift(datasheet_numeric, robot, 4e-3, "rk4")
    fine, _ = _swing_energy_drift(datasheet_numeric, robot, 2e-3, "rk4")
    assert np.max(np.abs(swing.qd)) > 1.0 and fine < 1e-6
    assert 10 < coarse / fine < 25  # halving the step: about 2^4 = 16 times less drift
    reference = forward_dynamics(datasheet_numeric, swing.q[:, 0], swing.qd[:, 0], 1.0, rate=250)
    np.testing.assert_allclose(swing.q[:, -1], reference.q[:, -1], atol=1e-5)  # the adaptive route agrees


def test_semi_implicit_euler_is_first_order_with_a_bounded_energy_error(irb140_models, datasheet_numeric):
    robot = irb140_models["datasheet"].robot
    coarse, _ = _swing_energy_drift(datasheet_numeric, robot, 2e-3, "semi-implicit-euler")
    fine, _ = _swing_energy_drift(datasheet_numeric, robot, 1e-3, "semi-implicit-euler")
    assert 1.5 < coarse / fine < 3  # first order: halving the step about halves the error
    longer, _ = _swing_energy_drift(datasheet_numeric, robot, 2e-3, "semi-implicit-euler", duration=3.0)
    assert longer < 3 * coarse  # symplectic: three times as long, no secular drift


@pytest.mark.parametrize("backend", ["numpy", "c"])
def test_a_fixed_step_swing_with_drives_loses_what_friction_dissipates(backend):
    from irb140.arms import datasheet
    from irb140.cache import load_or_derive
    from irb140.drives import drive_train, with_drives
    from irb140.simulate import fixed_step
    robot = datasheet()
    drives = drive_train(6, viscous=[4.0, 5.0, 3.0, 0.5, 0.4, 0.2], coulomb=[2.0, 2.5, 1.5, 0.3, 0.3, 0.1])
    driven = with_drives(load_or_derive(robot).numeric(backend), drives)  # "c": the compiled driven RK4 step
    swing = fixed_step(driven, np.deg2rad([0, 30, -20, 10, 40, 0]), np.zeros(6), 1.0, 5e-4)
    energy = kinetic_energy(driven, swing.q, swing.qd) + potential_energy(robot, swing.q)
    power = (driven.F(swing.qd) * swing.qd).sum(axis=0)
    dissipated = np.concatenate([[0.0], np.cumsum(np.diff(swing.t) * 0.5 * (power[1:] + power[:-1]))])
    lost = energy[0] - energy
    assert lost[-1] > 1.0
    np.testing.assert_allclose(lost, dissipated, atol=2e-3 * lost[-1])


def test_computed_torque_at_1_khz_tracks_the_demo_with_a_zero_order_hold(datasheet_numeric):
    from irb140.simulate import fixed_step
    path = demo_path()
    q0, qd0, _ = path.evaluate(0.0)
    run = fixed_step(datasheet_numeric, q0, qd0, 2.0, 1e-3, computed_torque(datasheet_numeric, path))
    error = run.q - path.evaluate(run.t)[0]
    assert run.q.shape == (6, 2001) and run.tau.shape == (6, 2001)
    assert np.sqrt(np.mean(error ** 2)) < 1e-4  # the model is the plant: only the hold's lag is left
    np.testing.assert_allclose(run.tau[:, 0], computed_torque(datasheet_numeric, path)(0.0, q0, qd0))


@pytest.mark.parametrize("options, message", [
    ({"method": "euler"}, "method: 'euler' is not one of"),
    ({"step": 0.0}, "step: 0.0 s must be a positive"),
    ({"step": float("nan")}, "step: nan s"),
    ({"step": 2.0}, "longer than the duration"),
    ({"duration": -1.0}, "duration: -1.0 s"),
    ({"step": "0.001"}, "step: '0.001' s must be a positive number"),
    ({"q0": np.zeros((6, 2))}, "one state of shape"),
    ({"torque": lambda t, q, qd: 1.0}, "torque: the controller returned shape \\(\\) at t = 0.0000 s"),
])
def test_fixed_step_refuses_bad_input(datasheet_numeric, options, message):
    from irb140.simulate import fixed_step
    arguments = {"q0": np.zeros(6), "qd0": np.zeros(6), "duration": 1.0, "step": 1e-3, **options}
    qd0 = np.zeros(arguments["q0"].shape) if "q0" in options else arguments["qd0"]
    with pytest.raises(ValueError, match=message):
        fixed_step(datasheet_numeric, arguments["q0"], qd0, arguments["duration"], arguments["step"],
                   arguments.get("torque"), method=arguments.get("method", "rk4"))


def test_the_compiled_forward_dynamics_and_rk4_step_equal_the_numpy_route(irb140_models, rng):
    from irb140.simulate import fixed_step
    model = irb140_models["datasheet"]
    compiled, plain = model.numeric(backend="c"), model.numeric()
    if compiled.backend != "c":
        pytest.skip("no C compiler here")
    for _ in range(5):
        q, qd, qdd = rng.uniform(-2.0, 2.0, (3, 6))
        tau = plain.tau(q, qd, qdd)
        np.testing.assert_allclose(compiled.accel(q, qd, tau), qdd, atol=1e-9)
        np.testing.assert_allclose(compiled.accel(q, qd, tau), plain.accel(q, qd, tau), atol=1e-12)
    path = demo_path()
    q0, qd0, _ = path.evaluate(0.0)
    fast = fixed_step(compiled, q0, qd0, 0.5, 1e-3, computed_torque(compiled, path))
    slow = fixed_step(plain, q0, qd0, 0.5, 1e-3, computed_torque(plain, path))
    np.testing.assert_allclose(fast.q, slow.q, atol=1e-12)
    np.testing.assert_allclose(fast.qd, slow.qd, atol=1e-10)


def test_the_compiled_forward_dynamics_with_drives_equals_the_numpy_route(irb140_models, rng):
    from irb140.drives import drive_train, with_drives
    from irb140.simulate import accelerations
    model = irb140_models["datasheet"]
    drives = drive_train(6, viscous=[4.0, 5.0, 3.0, 0.5, 0.4, 0.2], coulomb=[2.0, 2.5, 1.5, 0.3, 0.3, 0.1],
                         gear_ratio=[120, 120, 100, 80, 80, 50], rotor_inertia=2e-4, coulomb_scale=0.05)
    compiled, plain = with_drives(model.numeric(backend="c"), drives), with_drives(model.numeric(), drives)
    if compiled.arm.backend != "c":
        pytest.skip("no C compiler here")
    assert plain.rk4_step(np.zeros(6), np.zeros(6), np.zeros(6), 1e-3) is None  # NumPy: no compiled step
    for _ in range(5):
        q, qd, qdd = rng.uniform(-2.0, 2.0, (3, 6))
        tau = plain.tau(q, qd, qdd)  # rigid body, rotor inertia and friction
        np.testing.assert_allclose(compiled.accel(q, qd, tau), qdd, atol=1e-9)
        np.testing.assert_allclose(accelerations(compiled, q, qd, tau), plain.accel(q, qd, tau), atol=1e-11)
        q1, qd1 = compiled.rk4_step(q, qd, tau, 1e-3)
        a = [plain.accel(q, qd, tau)]  # the same step by hand, from the NumPy route
        a.append(plain.accel(q + 5e-4 * qd, qd + 5e-4 * a[0], tau))
        a.append(plain.accel(q + 5e-4 * (qd + 5e-4 * a[0]), qd + 5e-4 * a[1], tau))
        a.append(plain.accel(q + 1e-3 * (qd + 5e-4 * a[1]), qd + 1e-3 * a[2], tau))
        np.testing.assert_allclose(qd1, qd + 1e-3 / 6 * (a[0] + 2 * a[1] + 2 * a[2] + a[3]), atol=1e-11)
    with pytest.raises(ValueError, match="qd: contains NaN"):
        compiled.accel(np.zeros(6), np.full(6, np.nan), np.zeros(6))


def test_forward_dynamics_of_a_massless_wrist_says_why_it_cannot_be(irb140_models):
    from irb140.arms import rtb_irb140
    from irb140.cache import load_or_derive
    model = load_or_derive(rtb_irb140())  # links 4-6 carry no mass: M(q) is singular
    for backend in ("numpy", "c"):
        with pytest.raises(ValueError, match="M\\(q\\) is not positive definite .* rotor inertia"):
            model.numeric(backend=backend).accel(np.zeros(6), np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match="q: contains NaN"):
        irb140_models["datasheet"].numeric(backend="c").accel(np.full(6, np.nan), np.zeros(6), np.zeros(6))


def test_one_state_calls_from_several_threads_get_their_own_answers(irb140_models, rng):
    import concurrent.futures
    model = irb140_models["datasheet"]
    compiled, plain = model.numeric(backend="c"), model.numeric()
    states = [tuple(rng.uniform(-2.0, 2.0, (3, 6))) for _ in range(4)]

    def work(state):
        return [compiled.tau(*state) for _ in range(300)]
    with concurrent.futures.ThreadPoolExecutor(4) as pool:
        results = list(pool.map(work, states))
    for state, answers in zip(states, results):
        expected = plain.tau(*state)
        assert max(np.max(np.abs(a - expected)) for a in answers) < 1e-9


# --- control laws: gains checked once, a diverging law named with its time, a step beyond the held loop's bound

def _joint_laws(numeric, path, gains):
    from irb140.simulate import pd_control, PDLaw
    kp, kd = gains.get("kp", 400.0), gains.get("kd", 40.0)
    return {"computed_torque": lambda: computed_torque(numeric, path, kp, kd),
            "pd_control": lambda: pd_control(numeric, path, kp, kd),
            "PDLaw": lambda: PDLaw(path, kp, kd, None)}


@pytest.mark.parametrize("gains, message", [
    ({"kp": 1 + 2j}, r"kp: \(1\+2j\) is complex"),
    ({"kd": np.full(6, 40.0 + 1e-3j)}, "kd: .* is complex"),
    ({"kp": "400"}, "kp: expected a number or 6 numbers, got '400'"),
    ({"kd": None}, "kd: expected a number or 6 numbers, got None"),
    ({"kp": [1.0, 2.0, 3.0]}, "kp: expected a number or 6 numbers, got 3"),
    ({"kp": np.ones((6, 6))}, r"kp: expected a number or 6 numbers, got shape \(6, 6\)"),
    ({"kp": True}, "kp: expected a number or 6 numbers, got True"),
    ({"kp": float("nan")}, "kp: .*NaN or infinity"),
    ({"kd": [np.inf] * 6}, "kd: .*NaN or infinity"),
])
def test_every_joint_space_law_checks_its_gains_once_naming_them(datasheet_numeric, gains, message):
    for name, make in _joint_laws(datasheet_numeric, demo_path(), gains).items():
        with pytest.raises(ValueError, match=message):
            make()


def test_checked_gains_give_the_laws_their_torques(datasheet_numeric):
    """One per joint or one for all, as lists or arrays: the same torque as the formula."""
    path = demo_path()
    q, qd = path.evaluate(0.3)[0] + 0.01, np.full(6, 0.1)
    q_d, qd_d, qdd_d = path.evaluate(0.3)
    kp, kd = [400.0, 300.0, 200.0, 100.0, 50.0, 25.0], 30
    expected = (datasheet_numeric.M(q) @ (qdd_d + kd * (qd_d - qd) + np.array(kp) * (q_d - q))
                + datasheet_numeric.Cqd(q, qd) + datasheet_numeric.G(q))
    np.testing.assert_allclose(computed_torque(datasheet_numeric, path, kp, kd)(0.3, q, qd), expected, rtol=1e-12)
    laws = _joint_laws(datasheet_numeric, path, {"kp": kp, "kd": kd})
    np.testing.assert_allclose(laws["PDLaw"]()(0.3, q, qd), np.array(kp) * (q_d - q) + kd * (qd_d - qd), rtol=1e-12)


def test_a_law_that_returns_nan_or_complex_torques_is_named_with_the_time(datasheet_numeric):
    from irb140.simulate import fixed_step

    def nan_later(t, q, qd):
        return datasheet_numeric.G(q) * (np.nan if t >= 0.05 else 1.0)

    def complex_torque(t, q, qd):
        return datasheet_numeric.G(q) + 1e-3j
    start = np.deg2rad([0, 30, -20, 10, 40, 0])
    with pytest.raises(ValueError, match=r"torque: the law .*nan_later returned .* at t = 0\.0500 s .*NaN or infinity"):
        fixed_step(datasheet_numeric, start, np.zeros(6), 0.1, 1e-3, nan_later)
    with pytest.raises(ValueError, match=r"torque: the law .*nan_later returned .* at t = 0\.0[5-9]\d* s"):
        forward_dynamics(datasheet_numeric, start, np.zeros(6), 0.1, nan_later)  # its first call past 0.05 s
    for run in (lambda: fixed_step(datasheet_numeric, start, np.zeros(6), 0.1, 1e-3, complex_torque),
                lambda: forward_dynamics(datasheet_numeric, start, np.zeros(6), 0.1, complex_torque)):
        with pytest.raises(ValueError, match=r"torque: .* is complex; .*complex_torque returned it at t = 0\.0000 s"):
            run()


def test_a_diverging_law_is_stopped_naming_it_and_the_time(datasheet_numeric):
    """Negative gains: the error grows as e^(20 t) on every joint, and no step helps, so the run is
    stopped once a joint passes any physical speed, at about the time the growth rate predicts (the
    arm's nonlinear terms at hundreds of rad/s, which the held torque compensates only at the samples,
    bring it a little earlier)."""
    from irb140.simulate import fixed_step, SPEED_LIMIT
    path = joint_path([np.zeros(6), np.zeros(6)], [1.0], check=False)
    diverging = computed_torque(datasheet_numeric, path, kp=-400.0, kd=0.0)
    start = np.full(6, 1e-3)
    with pytest.raises(RuntimeError, match=r"fixed-step rk4: a joint reached .* rad/s at t = .* under the law "
                                           r"ComputedTorque") as stopped:
        fixed_step(datasheet_numeric, start, np.zeros(6), 5.0, 1e-3, diverging)
    t_stop = float(str(stopped.value).split("at t = ")[1].split(" s")[0])
    # e(t) = 1e-3 cosh(20 t), so |de/dt| = 0.02 sinh(20 t) reaches the limit at about ln(2 SPEED_LIMIT / 0.02) / 20
    assert t_stop == pytest.approx(np.log(2 * SPEED_LIMIT / 0.02) / 20, rel=0.25)
    with pytest.raises(RuntimeError, match=r"forward dynamics: a joint reached .* under the law ComputedTorque"):
        forward_dynamics(datasheet_numeric, start, np.zeros(6), 5.0, diverging)


@pytest.mark.parametrize("method, bound", [("rk4", 1.0), ("semi-implicit-euler", 2 * (np.sqrt(2) - 1))])
def test_the_held_loops_stability_bound_is_where_the_simulation_turns_unstable(method, bound):
    """Computed torque on its own model (the error's dynamics e'' = -kp e - kd e', critically damped
    at w = 50 rad/s) held over each step: the bound of held_loop_map, h w < 1 with RK4, < 0.83 with
    semi-implicit Euler, separates the steps at which the simulated error dies out from those at which
    it grows; only the latter are warned about."""
    from irb140.arms import planar_2link
    from irb140.derivation import derive
    from irb140.simulate import fixed_step
    numeric, omega, goal = derive(planar_2link()).numeric(), 50.0, np.array([0.3, -0.4])
    law = computed_torque(numeric, joint_path([goal, goal], [1.0], check=False), kp=omega ** 2, kd=2 * omega)
    start = goal + 0.05
    step = 0.8 * bound / omega
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        inside = fixed_step(numeric, start, np.zeros(2), 60 * step, step, law, method=method)
    assert np.abs(inside.q[:, -1] - goal).max() < 1e-3 * 0.05
    step = 1.25 * bound / omega
    with pytest.warns(RuntimeWarning, match=rf"the step {step:g} s is beyond the stability bound .*ComputedTorque.*"
                                            rf"{method}") as warned:
        outside = fixed_step(numeric, start, np.zeros(2), 6 * step, step, law, method=method)
    assert np.abs(outside.q[:, -1] - goal).max() > 3 * 0.05  # in six steps
    # the bound it names: where the map's eigenvalues reach 1, and a sliver more (an error doubled over the run)
    named = float(str(warned[0].message).split("linearised: ")[1].split(" s;")[0])
    assert bound / omega <= named < 1.1 * bound / omega


def test_a_step_far_beyond_the_bound_is_warned_about_and_the_run_stopped(datasheet_numeric):
    """The issue's cases: RK4 at 0.5 s with kp = 1e4 gave |q| of 9e7 rad with no word; semi-implicit
    Euler at a huge step, with a law or without, likewise."""
    from irb140.simulate import fixed_step
    path = demo_path()
    q0 = path.evaluate(0.0)[0]
    stiff = computed_torque(datasheet_numeric, path, kp=1e4)
    with pytest.warns(RuntimeWarning, match=r"the step 0.5 s is beyond the stability bound .* \(rk4\)"), \
            pytest.raises(RuntimeError, match=r"a joint reached .* rad/s at t = 1.0000 s under the law ComputedTorque"):
        fixed_step(datasheet_numeric, q0, np.zeros(6), 2.0, 0.5, stiff)
    with pytest.warns(RuntimeWarning, match="the step 0.2 s is beyond .*semi-implicit-euler"), \
            pytest.raises(RuntimeError, match="fixed-step semi-implicit-euler: a joint reached"):
        fixed_step(datasheet_numeric, q0, np.zeros(6), 10.0, 0.2, computed_torque(datasheet_numeric, path),
                   method="semi-implicit-euler")
    with pytest.raises(RuntimeError, match=r"a joint reached .* under the free motion \(no torque\)"):
        fixed_step(datasheet_numeric, q0, np.zeros(6), 10.0, 0.2, method="semi-implicit-euler")


def test_the_lessons_laws_at_their_steps_raise_no_warning(datasheet_numeric):
    """Lesson 11's runs: computed torque at w = 20 rad/s and PD with gravity tuned on the diagonal of
    M, at 1 kHz and at 10 kHz (a short stretch of each: the check is made before the first step)."""
    from irb140.simulate import fixed_step, pd_control
    path = demo_path()
    q0, qd0, _ = path.evaluate(0.0)
    inertia = np.diag(datasheet_numeric.M(q0))
    laws = [computed_torque(datasheet_numeric, path, kp=400.0, kd=40.0),
            pd_control(datasheet_numeric, path, 400.0 * inertia, 40.0 * inertia),
            pd_control(datasheet_numeric, path, 400.0 * inertia, 40.0 * inertia, gravity=False)]
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        for law in laws:
            for step in (1e-3, 1e-4):
                for method in ("rk4", "semi-implicit-euler"):
                    fixed_step(datasheet_numeric, q0, qd0, 20 * step, step, law, method=method)


def test_an_undamped_law_under_rk4_is_warned_about_once_the_held_torque_would_double_its_error():
    """Without damping the continuous loop only oscillates, but the torque held over each step feeds
    it energy under RK4 (semi-implicit Euler keeps it): a short run passes in silence, a long one is
    warned about with the amplification the simulation then shows."""
    from irb140.arms import planar_2link
    from irb140.derivation import derive
    from irb140.simulate import fixed_step, pd_control
    numeric, goal = derive(planar_2link()).numeric(), np.array([0.3, 0.2])
    law = pd_control(numeric, joint_path([goal, goal], [1.0], check=False), 250.0, 0.0)
    start = goal + [0.0, 0.05]
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        fixed_step(numeric, start, np.zeros(2), 0.1, 2e-3, law)
        fixed_step(numeric, start, np.zeros(2), 2.0, 2e-3, law, method="semi-implicit-euler")
    with pytest.warns(RuntimeWarning, match="over the 2 s run the sampled loop would amplify an error") as warned:
        run = fixed_step(numeric, start, np.zeros(2), 2.0, 2e-3, law)
    named = float(str(warned[0].message).split("amplify an error ")[1].split(" times")[0])
    simulated = np.abs(run.q - goal[:, None])[:, -100:].max() / 0.05  # the last 0.2 s: the swing's amplitude
    assert named > 2 and 0.5 < simulated / named < 2
