"""Drive trains: friction and reflected rotor inertia through the RNEA, the derived model, the
regressor and forward dynamics, and the energy they dissipate."""

import numpy as np
import pytest
import sympy as sp

from irb140.cache import load_or_derive
from irb140.drives import drive_symbols, drive_train, with_drives
from irb140.derivation import derive
from irb140.arms import datasheet
from irb140.robot import parameter_values, payload, with_payload
from irb140.regressor import drive_parameters, numeric_regressor, regressor
from irb140.rnea import rnea
from irb140.simulate import forward_dynamics, kinetic_energy, potential_energy

DRIVES = drive_train(6, viscous=[4.0, 5.0, 3.0, 0.5, 0.4, 0.2], coulomb=[2.0, 2.5, 1.5, 0.3, 0.3, 0.1],
                     gear_ratio=[120, 120, 100, 80, 80, 50], rotor_inertia=[1.3e-4, 1.3e-4, 6e-5, 3e-5, 3e-5, 3e-5])


def test_the_drive_torque_of_one_joint_is_the_textbook_sum():
    robot = datasheet()
    q, qd, qdd = np.zeros(6), np.array([0, 0.5, 0, 0, 0, 0]), np.array([0, 2.0, 0, 0, 0, 0])
    added = rnea(robot, q, qd, qdd, drives=DRIVES) - rnea(robot, q, qd, qdd)
    expected = 120**2 * 1.3e-4 * 2.0 + 5.0 * 0.5 + 2.5 * np.tanh(0.5 / 0.01)
    assert added[1] == pytest.approx(expected, rel=1e-12)
    assert np.all(added[[0, 2, 3, 4, 5]] == 0)


def test_rnea_the_derived_model_and_the_regressor_agree_with_drives(rng):
    robot = datasheet()
    driven = with_drives(load_or_derive(robot).numeric(), DRIVES)
    q, qd, qdd = rng.uniform(-2, 2, (3, 6, 20))
    expected = rnea(robot, q, qd, qdd, drives=DRIVES)
    model_route = np.einsum("ijk,jk->ik", driven.M(q), qdd) + driven.Cqd(q, qd) + driven.G(q) + driven.F(qd)
    np.testing.assert_allclose(model_route, expected, atol=1e-10)
    np.testing.assert_allclose(driven.tau(q, qd, qdd), expected, atol=1e-10)
    values = parameter_values(robot)
    pi = np.concatenate([[float(values[p]) for p in regressor(robot).parameters], drive_parameters(DRIVES)])
    Y = numeric_regressor(robot, q, qd, qdd, drives=DRIVES)
    assert Y.shape == (6, 60 + 18, 20)
    np.testing.assert_allclose(np.einsum("ipk,p->ik", Y, pi), expected, atol=1e-10)


def test_symbolic_drive_terms_with_a_payload_agree_with_the_rnea_to_1e_12(rng):
    """The symbolic route, payload and drives together: the derived model's tau (M + N^2 I_m, F(qd)
    as SymPy), its generated code and the symbolic regressor (with Ia, Fv, Fc columns) against the
    numeric RNEA, to 1e-12 relative."""
    robot = with_payload(datasheet(), payload(3.0, com=[0.01, 0, 0.08], inertia=[0.02, 0.02, 0.008]))
    driven = derive(robot, count_ops=False).with_drives(DRIVES)
    model = driven.model
    assert driven.M[1, 1] - model.M[1, 1] == sp.Rational(120) ** 2 * sp.Rational("1.3e-4")
    q, qd, qdd = rng.uniform(-2, 2, (3, 6, 8))
    expected = rnea(robot, q, qd, qdd, drives=DRIVES)
    symbolic_tau = sp.lambdify((model.q, model.qd, model.qdd), driven.tau(), "numpy")
    by_symbols = np.array([np.ravel(symbolic_tau(*state)) for state in zip(q.T, qd.T, qdd.T)]).T
    np.testing.assert_allclose(by_symbols, expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(driven.numeric().tau(q, qd, qdd), expected, rtol=1e-12, atol=1e-12)

    Y = regressor(robot, drives=DRIVES)
    assert Y.shape == (6, 78) and Y.parameters[-3:] == drive_symbols(6)
    assert set(drive_symbols(2)) <= set(Y.depends_on(1)) and not set(drive_symbols(3)) & set(Y.depends_on(1))
    values = parameter_values(robot)
    pi = np.concatenate([[float(values[p]) for p in Y.parameters[:60]], drive_parameters(DRIVES)])
    symbolic_Y = sp.lambdify((Y.q, Y.qd, Y.qdd), Y.Y, "numpy")
    numeric_Y = numeric_regressor(robot, q, qd, qdd, drives=DRIVES)
    for k, state in enumerate(zip(q.T, qd.T, qdd.T)):
        at_state = np.array(symbolic_Y(*state), dtype=float)
        np.testing.assert_allclose(at_state, numeric_Y[:, :, k], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(at_state @ pi, expected[:, k], rtol=1e-12, atol=1e-12)


def test_a_model_refuses_drives_for_another_number_of_joints():
    with pytest.raises(ValueError, match="2 drives for a 6-joint model"):
        load_or_derive(datasheet()).with_drives(drive_train(2))
    with pytest.raises(ValueError, match="2 drives for a 6-joint robot"):
        regressor(datasheet(), drives=drive_train(2))


def test_a_free_swing_loses_exactly_the_energy_friction_dissipates():
    robot = datasheet()
    driven = with_drives(load_or_derive(robot).numeric(), DRIVES)
    swing = forward_dynamics(driven, np.deg2rad([0, 30, -20, 10, 40, 0]), np.zeros(6), duration=1.5, rate=2000,
                             rtol=1e-10, atol=1e-12)
    energy = kinetic_energy(driven, swing.q, swing.qd) + potential_energy(robot, swing.q)
    dissipated = np.concatenate([[0.0], np.cumsum(np.diff(swing.t) * 0.5 * (
        (driven.F(swing.qd) * swing.qd).sum(axis=0)[1:] + (driven.F(swing.qd) * swing.qd).sum(axis=0)[:-1]))])
    lost = energy[0] - energy
    assert lost[-1] > 1.0  # friction took a real amount of energy
    np.testing.assert_allclose(lost, dissipated, atol=1e-3 * lost[-1])


def test_smooth_coulomb_friction_is_the_sign_away_from_rest():
    drives = drive_train(1, coulomb=2.0)
    qd = np.array([[-1.0, -0.1, 0.1, 1.0]])
    np.testing.assert_allclose(drives.friction(qd), 2.0 * np.sign(qd), atol=1e-8)
    assert drives.friction(np.array([0.0]))[0] == 0.0


def test_bad_drive_parameters_are_named():
    with pytest.raises(ValueError, match="drives viscous, joint 2: -1.0"):
        drive_train(3, viscous=[1, -1, 0])
    with pytest.raises(ValueError, match="drives gear_ratio, joint 1"):
        drive_train(2, gear_ratio=0)
    with pytest.raises(ValueError, match="expected 1 or 6 values, got 2"):
        drive_train(6, coulomb=[1, 2])
    with pytest.raises(ValueError, match="coulomb_scale"):
        drive_train(2, coulomb_scale=0)
    with pytest.raises(ValueError, match="2 drives for a 6-joint"):
        rnea(datasheet(), np.zeros(6), np.zeros(6), np.zeros(6), drives=drive_train(2))


@pytest.mark.parametrize("make, message", [
    (lambda: drive_train(0), "dof: expected a whole number of joints >= 1"),
    (lambda: drive_train(2.5), "dof: expected a whole number"),
    (lambda: drive_train("2"), "dof: expected a whole number"),
    (lambda: drive_train(2, viscous="0.5"), "drives viscous, joint 1: expected a number, got '0.5'"),
    (lambda: drive_train(2, coulomb=None), "drives coulomb, joint 1: expected a number, got None"),
    (lambda: drive_train(2, gear_ratio=[10, 1e200], rotor_inertia=1e-4), "gear_ratio, joint 2: .* not a finite number"),
    (lambda: drive_train(2, coulomb_scale=0), "coulomb_scale: 0 rad/s"),
])
def test_drive_parameters_that_cannot_be_are_clear_errors(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_a_drive_train_built_by_hand_is_validated_and_with_drives_needs_one():
    from irb140.drives import Drive, DriveTrain
    with pytest.raises(ValueError, match="coulomb_scale: 0 rad/s"):
        DriveTrain((Drive(viscous=1.0),), coulomb_scale=0)  # it gave NaN friction
    with pytest.raises(ValueError, match="drives viscous: expected a number"):
        Drive(viscous="x")
    numeric = load_or_derive(datasheet()).numeric()
    with pytest.raises(ValueError, match="drives: expected a DriveTrain"):
        with_drives(numeric, [1, 2])
    with pytest.raises(ValueError, match="drives: expected a DriveTrain"):
        load_or_derive(datasheet()).with_drives([1, 2])
