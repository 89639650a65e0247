"""Control beyond the ideal loop (irb140.control): the Slotine-Li regressor against the derived
model's Christoffel C, the digital controller's delay, noise and limits, the sized torque limits,
and the adaptive law's behaviour."""

import pickle

import numpy as np
import pytest

from irb140.arms import planar_2link
from irb140.control import Digital, SlotineLi, slotine_li_regressor, torque_limits
from irb140.derivation import derive
from irb140.drives import drive_train, with_drives
from irb140.identification import true_parameters
from irb140.regressor import numeric_regressor
from irb140.simulate import fixed_step, pd_control, PDLaw, tracking_error
from irb140.trajectory import joint_path


@pytest.fixture(scope="module")
def two_link():
    robot = planar_2link()
    return robot, derive(robot).numeric()


def test_the_slotine_li_regressor_gives_m_a_plus_christoffel_c_v_plus_g(irb140_models):
    """Two routes: the RNEA's polarisation against the derived model's symbolic Christoffel C."""
    model = irb140_models["datasheet"]
    numeric, pi = model.numeric(), true_parameters(model.robot)
    rng = np.random.default_rng(4)
    for _ in range(4):
        q, qd, v, a = rng.uniform(-1.5, 1.5, (4, 6))
        expected = numeric.M(q) @ a + numeric.C(q, qd) @ v + numeric.G(q)
        np.testing.assert_allclose(slotine_li_regressor(model.robot, q, qd, v, a) @ pi, expected, atol=1e-10)
        # v = qd, a = qdd: the ordinary regressor
        np.testing.assert_allclose(slotine_li_regressor(model.robot, q, qd, qd, a),
                                   numeric_regressor(model.robot, q, qd, a), atol=1e-10)
        # C(q, qd) v = C(q, v) qd: the Christoffel symbols are symmetric in the two rates
        np.testing.assert_allclose(slotine_li_regressor(model.robot, q, qd, v, a) @ pi,
                                   slotine_li_regressor(model.robot, q, v, qd, a) @ pi, atol=1e-10)


def test_the_slotine_li_regressor_carries_the_drives(two_link):
    robot, numeric = two_link
    drives = drive_train(2, viscous=[0.5, 0.2], coulomb=[0.3, 0.1], gear_ratio=50.0, rotor_inertia=[1e-4, 5e-5])
    driven = with_drives(numeric, drives)
    pi = true_parameters(robot, drives)
    q, qd, v, a = np.random.default_rng(1).uniform(-1, 1, (4, 2))
    expected = driven.M(q) @ a + numeric.C(q, qd) @ v + driven.G(q) + driven.F(qd)
    np.testing.assert_allclose(slotine_li_regressor(robot, q, qd, v, a, drives) @ pi, expected, atol=1e-12)
    with pytest.raises(ValueError, match="one state"):
        slotine_li_regressor(robot, np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((2, 3)))


def test_the_digital_controller_delays_clips_and_differentiates_noisy_readings():
    commands = iter([np.array([1.0, -1.0]), np.array([3.0, 0.5]), np.array([-9.0, 0.0])])
    law = Digital(lambda t, q, qd: next(commands), 1e-3, 0.0, 1, [2.0, 2.0])
    applied = [law(k * 1e-3, np.zeros(2), np.zeros(2)).tolist() for k in range(3)]
    assert applied == [[1.0, -1.0], [1.0, -1.0], [2.0, 0.5]]  # one sample late; the third clipped to 2
    assert (law.saturated, law.calls) == (1, 3)

    seen = []
    noisy = Digital(lambda t, q, qd: seen.append((q.copy(), qd.copy())) or np.zeros(1), 1e-3, 1e-4, 0, [1.0], seed=3)
    for k in range(2000):
        noisy(k * 1e-3, np.array([0.5]), np.array([0.0]))
    readings = np.array([q for q, _ in seen])[:, 0]
    rates = np.array([qd for _, qd in seen])[1:, 0]
    np.testing.assert_allclose(rates, np.diff(readings) / 1e-3)  # the backward difference of the readings
    assert abs(readings.std() - 1e-4) < 1e-5 and abs(rates.std() - np.sqrt(2) * 0.1) < 0.01
    with pytest.raises(ValueError, match="delay"):
        Digital(lambda t, q, qd: q, 1e-3, 0.0, 0.5, [1.0])


def test_without_noise_the_rate_is_still_differenced_unless_asked_for_the_exact_one():
    """No noise takes the noise out, not the backward difference's lag: a sine's differenced rate
    lags its derivative by half a step (to first order), the exact rate does not."""
    step, omega = 1e-2, 3.0
    times = np.arange(200) * step
    for rate, expected in (("difference", lambda t: omega * np.cos(omega * (t - step / 2))),
                           ("exact", lambda t: omega * np.cos(omega * t))):
        seen = []
        law = Digital(lambda t, q, qd: seen.append(qd[0]) or np.zeros(1), step, 0.0, 0, [1.0], rate=rate)
        for t in times:
            law(t, np.array([np.sin(omega * t)]), np.array([omega * np.cos(omega * t)]))
        # the first sample has one reading only: its rate is the exact one either way
        np.testing.assert_allclose(seen[1:], expected(times[1:]), atol=omega ** 3 * step ** 2)
        assert seen[0] == omega
    with pytest.raises(ValueError, match="rate"):
        Digital(lambda t, q, qd: q, 1e-3, 0.0, 0, [1.0], rate="filtered")


def test_the_torque_limits_hold_the_worst_weight_and_accelerate_the_heaviest_pose(two_link):
    _, numeric = two_link
    limits = torque_limits(numeric, [(-np.pi, np.pi)] * 2, [2.0, 3.0], accel_time=0.1, samples=20000)
    # joint 1: 19.62 N m at full stretch and M11 = 2.7 kg m^2 there (both links straight out, 1 kg, 1 m each)
    assert limits[0] == pytest.approx(19.62 + 2.7 * 2.0 / 0.1, rel=2e-3)
    assert limits[1] == pytest.approx(4.905 + float(numeric.M([0.0, 0.0])[1, 1]) * 3.0 / 0.1, rel=2e-3)
    with pytest.raises(ValueError, match="joint_limits"):
        torque_limits(numeric, [(-1, 1)], [1.0, 1.0])


def test_pd_control_is_a_plain_value_that_survives_pickling(two_link):
    _, numeric = two_link
    path = joint_path([[0.0, 0.0], [0.5, -0.5]], [1.0], check=False)
    law = pd_control(numeric, path, np.array([50.0, 20.0]), np.array([5.0, 2.0]), gravity=False)
    q, qd = np.array([0.1, 0.2]), np.array([0.3, -0.1])
    q_d, qd_d, _ = path.evaluate(0.4)
    np.testing.assert_allclose(law(0.4, q, qd), [50, 20] * (q_d - q) + np.array([5.0, 2.0]) * (qd_d - qd))
    again = pickle.loads(pickle.dumps(law))
    assert isinstance(again, PDLaw)
    np.testing.assert_allclose(again(0.4, q, qd), law(0.4, q, qd))


def test_slotine_li_tracks_exactly_with_the_right_estimate_and_learns_from_a_wrong_one(two_link):
    robot, numeric = two_link
    path = joint_path([[0.0, 0.0], [0.8, -0.6], [0.2, 0.4]], [0.8, 0.8], check=False)
    q0, qd0, _ = path.evaluate(0.0)
    exact = true_parameters(robot)

    def error(estimate, gamma):
        law = SlotineLi(robot, path, [5.0, 5.0], [4.0, 2.0], np.full(20, gamma), estimate, 1e-3)
        run = fixed_step(numeric, q0, qd0, 1.6, 1e-3, law)
        return tracking_error(run.q, path.evaluate(run.t)[0]), law

    perfect, _ = error(exact, 0.0)
    wrong = exact * 0.5
    fixed, _ = error(wrong, 0.0)
    adapted, law = error(wrong, 2.0)
    # the model exact and the start on the path, s stays 0 but for the held torque: a small error
    assert perfect < 1e-3 and perfect < 0.01 * fixed, (perfect, fixed)
    assert adapted < 0.5 * fixed, (adapted, fixed)
    assert len(law.history) == 1601 and not np.allclose(law.estimate, wrong)
    with pytest.raises(ValueError, match="20 parameters"):
        SlotineLi(robot, path, [5.0, 5.0], [4.0, 2.0], np.ones(3), exact, 1e-3)


def test_slotine_lis_gains_are_checked_once_naming_them(two_link):
    robot, _ = two_link
    path = joint_path([[0.0, 0.0], [0.0, 0.0]], [1.0], check=False)
    exact = true_parameters(robot)
    for lam, kd, message in (([5.0, 5.0, 5.0], [4.0, 2.0], "lam: expected a number or 2 numbers, got 3"),
                             (5.0, "4", "kd: expected a number or 2 numbers, got '4'"),
                             (5.0 + 1j, 4.0, r"lam: \(5\+1j\) is complex"),
                             (None, 4.0, "lam: expected a number or 2 numbers, got None"),
                             ([5.0, np.nan], 4.0, "lam: .*NaN or infinity")):
        with pytest.raises(ValueError, match=message):
            SlotineLi(robot, path, lam, kd, np.zeros(20), exact, 1e-3)
    with pytest.raises(ValueError, match="gamma, estimate: NaN or infinity"):
        SlotineLi(robot, path, 5.0, 4.0, np.full(20, np.inf), exact, 1e-3)
    with pytest.raises(ValueError, match="gamma: .* is complex"):
        SlotineLi(robot, path, 5.0, 4.0, np.zeros(20) + 1j, exact, 1e-3)
    one_for_all = SlotineLi(robot, path, 5.0, 4.0, np.zeros(20), exact, 1e-3)
    per_joint = SlotineLi(robot, path, [5.0, 5.0], [4.0, 4.0], np.zeros(20), exact, 1e-3)
    q, qd = np.array([0.1, -0.2]), np.array([0.3, 0.1])
    np.testing.assert_allclose(one_for_all(0.0, q, qd), per_joint(0.0, q, qd), rtol=1e-14)


def test_the_slotine_li_regressor_holds_for_modified_dh_and_slides():
    """The link-by-link regressor against the RNEA's unit-parameter columns (an independent route,
    numeric_regressor) polarised the same way, on a modified-DH arm and arms with a prismatic joint."""
    import sympy as sp
    from irb140.arms import panda
    from irb140.robot import robot_from_rows
    rows = {"classic": [[0, 0, sp.pi / 2, 0], [0, "0.1", 0, 0]], "modified": [[0, 0, 0, 0], [0, "0.1", sp.pi / 2, 0]]}
    robots = [panda()] + [robot_from_rows("polar arm", rows[convention], [1, 2], [[0, 0, 0], [0.05, 0, 0.02]],
                                          [[0.1, 0.1, 0.1], [0.02, 0.03, 0.04]], gravity=[0, 0, "-9.81"],
                                          convention=convention, joint_types=["revolute", "prismatic"])
                          for convention in ("classic", "modified")]
    rng = np.random.default_rng(6)
    for robot in robots:
        n = robot.dof
        for _ in range(3):
            q, qd, v, a = rng.uniform(-1.0, 1.0, (4, n))
            zero = np.zeros(n)
            polarised = (numeric_regressor(robot, q, zero, a)
                         + (numeric_regressor(robot, q, qd + v, zero) - numeric_regressor(robot, q, qd - v, zero)) / 4)
            np.testing.assert_allclose(slotine_li_regressor(robot, q, qd, v, a), polarised, atol=1e-12,
                                       err_msg=robot.name)


def test_the_digital_loop_map_and_its_gain_limit_match_the_hand_cases_and_the_digital_controller():
    from irb140.control import digital_gain_limit, digital_loop_map
    h, kp, kd = 1e-3, 400.0, 40.0
    # no delay, the exact rate: the held double integrator, e' = e + h de + h^2/2 u, de' = de + h u
    np.testing.assert_allclose(digital_loop_map(kp, kd, h, delay=0, rate="exact")[:2, :2],
                               [[1 - h ** 2 * kp / 2, h - h ** 2 * kd / 2], [-h * kp, 1 - h * kd]], rtol=1e-15)
    # Jury's test on it with kp = lam w^2, kd = 2 lam w: h kd < 2 and h kp < 2 kd, so h w < min(1 / lam, 4)
    for lam, expected in ((1.0, 1000.0), (0.5, 2000.0), (0.1, 4000.0)):
        assert digital_gain_limit([lam], h, delay=0, rate="exact") == pytest.approx(expected, rel=1e-8)
    assert digital_gain_limit([0.1, 1.0], h, delay=0, rate="exact") == pytest.approx(1000.0, rel=1e-8)  # the worst
    with pytest.raises(ValueError, match="factors"):
        digital_gain_limit([0.0], h)
    # a sample of delay and the differenced rate, against Digital driving a unit mass (e'' = u): an error
    # decays just inside the limit and grows just outside it, as the map's spectral radius says
    limit = digital_gain_limit([1.0], h)
    assert 0.1 / h < limit < 0.5 / h

    class UnitMass:
        dof = 1

        @staticmethod
        def accel(q, qd, tau):
            return np.asarray(tau, dtype=float)
    for omega, grows in ((0.97 * limit, False), (1.03 * limit, True)):
        radius = np.max(np.abs(np.linalg.eigvals(digital_loop_map(omega ** 2, 2 * omega, h))))
        assert (radius > 1) == grows
        law = Digital(lambda t, q, qd, w=omega: -(w ** 2 * q + 2 * w * qd), h, 0.0, 1, [np.inf])
        run = fixed_step(UnitMass(), [1e-3], [0.0], 0.6, h, law)
        earlier, late = np.abs(run.q[0, 300:400]).max(), np.abs(run.q[0, 500:600]).max()
        assert (late > 1e-3) == grows, (omega, late)
        # the envelope over 200 samples grows (or shrinks) as the map's largest eigenvalue says
        assert late / earlier == pytest.approx(radius ** 200, rel=0.05)
