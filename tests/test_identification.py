"""Identification: base parameters come back from noise-free torques, confidence intervals hold
their promise with noise, and the excitation stays inside the arm's ranges and speeds."""

import numpy as np
import pytest

from irb140.drives import drive_train
from irb140.arms import datasheet, IRB140_LIMITS, IRB140_SPEED_LIMITS
from irb140.identification import (base_parameter_names, base_parameters, best_excitation, consistent_estimate,
                                   estimate, parameter_names, random_excitation, stacked_regressor, true_parameters)
from irb140.rnea import rnea

ROBOT = datasheet()


def test_the_excitation_is_periodic_and_inside_the_ranges_and_speeds():
    excitation = random_excitation(6, seed=3)
    path = excitation.sample(500)
    limits = np.asarray(IRB140_LIMITS)
    assert np.all(path.q.min(axis=1) >= limits[:, 0]) and np.all(path.q.max(axis=1) <= limits[:, 1])
    assert np.all(np.abs(path.qd).max(axis=1) <= np.asarray(IRB140_SPEED_LIMITS) + 1e-12)
    # qd and qdd are the derivatives of q (central differences over one sample)
    step = path.t[1] - path.t[0]
    np.testing.assert_allclose((path.q[:, 2:] - path.q[:, :-2]) / (2 * step), path.qd[:, 1:-1], atol=2e-3)
    np.testing.assert_allclose((path.qd[:, 2:] - path.qd[:, :-2]) / (2 * step), path.qdd[:, 1:-1], atol=5e-3)
    # one period later the state repeats, so a measurement can start and end anywhere
    for start, later in zip(excitation.evaluate([0.3]), excitation.evaluate([0.3 + excitation.period])):
        np.testing.assert_allclose(later, start, atol=1e-12)


def test_noise_free_torques_give_back_the_base_parameters_to_1e_8():
    drives = drive_train(6, viscous=[4, 5, 3, 0.5, 0.4, 0.2], coulomb=[2, 2.5, 1.5, 0.3, 0.3, 0.1],
                         gear_ratio=100, rotor_inertia=1e-4)
    excitation, _ = best_excitation(ROBOT, candidates=2, samples=150, drives=drives)
    path = excitation.sample(150)
    Y = stacked_regressor(ROBOT, path, drives)
    base = base_parameters(Y)
    assert 36 < base.count < Y.shape[1]  # 36 rigid-body base parameters, plus the drives' (minus joint 1's unseen)
    truth = base.mapping @ true_parameters(ROBOT, drives)
    found = estimate(Y, base, rnea(ROBOT, path.q, path.qd, path.qdd, drives=drives))
    np.testing.assert_allclose(found.values, truth, rtol=1e-8, atol=1e-8 * np.abs(truth).max())
    # Y pi = Y_b beta for the true parameters: the base parameters carry all the torques
    np.testing.assert_allclose(Y[:, base.columns] @ truth, Y @ true_parameters(ROBOT, drives), atol=1e-9)


def test_confidence_intervals_cover_the_truth_about_as_often_as_they_promise():
    excitation, condition = best_excitation(ROBOT, candidates=3, samples=200)
    path = excitation.sample(200)
    Y = stacked_regressor(ROBOT, path)
    base = base_parameters(Y)
    truth = base.mapping @ true_parameters(ROBOT)
    clean = rnea(ROBOT, path.q, path.qd, path.qdd)
    sigma = 0.5  # N m of torque noise, each joint and sample
    rng = np.random.default_rng(11)
    covered, runs, sigmas = [], 30, []
    for _ in range(runs):
        found = estimate(Y, base, clean + rng.normal(0, sigma, clean.shape))
        low, high = found.interval()
        covered.append(np.mean((low <= truth) & (truth <= high)))
        sigmas.append(found.residual_sigma)
    assert np.mean(covered) >= 0.9, np.mean(covered)  # 95 % intervals
    assert abs(np.mean(sigmas) - sigma) < 0.05 * sigma  # the residual recovers the noise level
    assert condition < 1e4


def test_a_validation_trajectory_is_predicted_within_the_noise():
    excitation, _ = best_excitation(ROBOT, candidates=2, samples=200)
    path = excitation.sample(200)
    Y = stacked_regressor(ROBOT, path)
    base = base_parameters(Y)
    rng = np.random.default_rng(5)
    clean = rnea(ROBOT, path.q, path.qd, path.qdd)
    found = estimate(Y, base, clean + rng.normal(0, 0.5, clean.shape))
    other = random_excitation(6, seed=99).sample(200)
    predicted = (stacked_regressor(ROBOT, other)[:, base.columns] @ found.values).reshape(-1, 6).T
    error = np.sqrt(np.mean((predicted - rnea(ROBOT, other.q, other.qd, other.qdd)) ** 2))
    assert error < 0.5  # below the measurement noise: the model, not the noise, is what was learnt


def test_a_pseudo_inertia_tells_a_real_body_from_an_impossible_one():
    from irb140.identification import pseudo_inertia
    from irb140.robot import barycentric_parameters
    for link in ROBOT.links:  # every link of a real model: positive definite
        assert np.linalg.eigvalsh(pseudo_inertia([float(x) for x in barycentric_parameters(link)])).min() > 0
    # 1 kg whose inertia about its centre breaks the triangle inequality (Izz > Ixx + Iyy): no body has it
    assert np.linalg.eigvalsh(pseudo_inertia([1, 0, 0, 0, 0.1, 0, 0, 0.1, 0, 0.3])).min() < 0
    assert np.linalg.eigvalsh(pseudo_inertia([-1, 0, 0, 0, 0.1, 0, 0, 0.1, 0, 0.1])).min() < 0  # negative mass


def test_the_consistent_estimate_fits_like_least_squares_with_real_bodies(rng):
    """Least squares on all 78 columns (the minimum-norm solution) describes impossible links; the
    consistent estimate, pulled towards another published set (the Gazebo package's) where the
    torques are blind, fits the same data as well, with every link a real body and every drive
    parameter >= 0, and its base parameters are the truth's (noise-free) or the LS estimate's."""
    from irb140.identification import consistency_margins, consistent_estimate
    from irb140.arms import gazebo_irb140
    drives = drive_train(6, viscous=[4, 5, 3, 0.5, 0.4, 0.2], coulomb=[2, 2.5, 1.5, 0.3, 0.3, 0.1],
                         gear_ratio=100, rotor_inertia=1e-4)
    truth = true_parameters(ROBOT, drives)
    prior = true_parameters(gazebo_irb140(), drive_train(6, viscous=1.0, coulomb=1.0, gear_ratio=100, rotor_inertia=1e-4))
    excitation, _ = best_excitation(ROBOT, candidates=2, samples=150, drives=drives)
    path = excitation.sample(150)
    Y = stacked_regressor(ROBOT, path, drives)
    base = base_parameters(Y)
    clean = rnea(ROBOT, path.q, path.qd, path.qdd, drives=drives)

    exact = consistent_estimate(Y, clean, prior, links=6, drives=6)
    assert exact.margins.min() > -1e-12 and np.all(exact.values[60:] >= 0)
    beta = base.mapping @ truth
    assert np.max(np.abs(base.mapping @ exact.values - beta)) < 1e-4 * np.max(np.abs(beta))
    assert exact.residual_rms < 1e-3  # N m, against torques of tens of N m

    measured = clean + rng.normal(0.0, 0.5, clean.shape)
    noisy = consistent_estimate(Y, measured, prior, links=6, drives=6)
    least_squares = estimate(Y, base, measured)
    ls_rms = np.sqrt(np.mean((Y[:, base.columns] @ least_squares.values - measured.T.reshape(-1)) ** 2))
    assert noisy.margins.min() > -1e-12 and np.all(noisy.values[0:60:10] > 0)
    assert noisy.residual_rms < 1.01 * ls_rms  # no worse than 1 % above the unconstrained fit
    minimum_norm = np.linalg.lstsq(Y, measured.T.reshape(-1), rcond=None)[0]
    assert consistency_margins(minimum_norm, 6).min() < -1e-3  # what plain least squares would have said


def test_torques_must_be_finite_and_of_the_exact_shape_of_the_regressor():
    import pytest
    arm = datasheet()
    path = random_excitation(6, seed=1).sample(40)
    Y = stacked_regressor(arm, path)
    base = base_parameters(Y)
    tau = rnea(arm, path.q, path.qd, path.qdd)
    np.testing.assert_allclose(Y[:, base.columns] @ estimate(Y, base, tau).values, tau.T.reshape(-1), atol=1e-8)
    with pytest.raises(ValueError, match=r"torques: shape \(40, 6\).*needs \(6, 40\).*looks transposed"):
        estimate(Y, base, tau.T)
    with pytest.raises(ValueError, match=r"torques: shape \(240,\)"):
        estimate(Y, base, tau.reshape(-1))
    broken = tau.copy()
    broken[2, 7] = np.nan
    with pytest.raises(ValueError, match="torques: 1 value"):
        estimate(Y, base, broken)
    with pytest.raises(ValueError, match="prior: 60 value"):
        consistent_estimate(Y, tau, np.full(60, np.nan), links=6)
    with pytest.raises(ValueError, match="Y: an empty regressor"):
        base_parameters(np.zeros((0, 60)))
    with pytest.raises(ValueError, match="Y: every entry is zero"):
        base_parameters(np.zeros((12, 60)))


def test_excitations_that_cannot_be_are_refused():
    import pytest
    from irb140.arms import random_chain
    for options, message in (({"margin": 0}, "margin: 0"), ({"margin": 1.5}, "leave the joint ranges"),
                             ({"period_s": 0}, "period_s: 0"), ({"period_s": -2}, "period_s: -2")):
        with pytest.raises(ValueError, match=message):
            random_excitation(6, seed=0, **options)
    with pytest.raises(ValueError, match="limits: 6 joint ranges for 7 joints"):
        best_excitation(random_chain(7))  # no limits of its own: the IRB 140's do not fit
    with pytest.raises(ValueError, match="candidates: expected a whole number >= 1"):
        best_excitation(datasheet(), candidates=0)


def test_an_arm_that_carries_its_limits_is_excited_inside_them():
    from irb140.arms import panda
    arm = panda()  # Franka's ranges, not the IRB 140's: joint 4 only between -176 and -4 degrees
    excitation, condition = best_excitation(arm, candidates=1, samples=120)
    path = excitation.sample(400)
    low, high = np.asarray(arm.joint_limits).T
    assert np.all(path.q.min(axis=1) >= low[:, None].ravel()) and np.all(path.q.max(axis=1) <= high)
    assert np.all(np.abs(path.qd).max(axis=1) <= np.asarray(arm.speed_limits) + 1e-12)
    assert path.q[3].max() < 0 and np.isfinite(condition)


def test_a_base_parameter_is_named_by_the_combination_it_is():
    """The IRB 140's mx2 is seen only as mx2 + a2 (m2 + ... + m6) (classic DH: link 2's centre of mass
    is measured from the elbow, a2 = 0.36 m from joint 2, and every later link hangs there too);
    each name, read back as a sum, gives that base parameter's value."""
    robot = datasheet()
    path = random_excitation(6, seed=1, limits=IRB140_LIMITS, speed_limits=IRB140_SPEED_LIMITS).sample(60)
    base = base_parameters(stacked_regressor(robot, path))
    names = parameter_names(robot)
    written = base_parameter_names(base, names, digits=17)
    a2 = float(robot.links[1].a)
    (mx2,) = [text for text in written if text.startswith("mx2 ")]
    terms = dict(term.split(" ")[::-1] for term in mx2.split(" + ")[1:])
    assert terms.keys() == {f"m{j}" for j in range(2, 7)}
    assert all(float(value) == pytest.approx(a2, rel=1e-9) for value in terms.values())
    pi = dict(zip(names, true_parameters(robot)))
    for text, value in zip(written, base.mapping @ true_parameters(robot)):
        total, sign = 0.0, 1.0
        tokens = text.split(" ")
        total += pi[tokens[0]]
        for k in range(1, len(tokens)):
            if tokens[k] in "+-":
                sign = 1.0 if tokens[k] == "+" else -1.0
                coefficient, name = (float(tokens[k + 1]), tokens[k + 2]) if tokens[k + 1] not in pi else (1.0, tokens[k + 1])
                total += sign * coefficient * pi[name]
        assert total == pytest.approx(value, rel=1e-9, abs=1e-12)


def test_the_fits_options_are_checked_naming_them_and_their_range():
    """A tolerance outside (0, 1), a negative prior weight, no evaluations: refused before SciPy sees
    them; and a NaN among a link's parameters is named, not turned into a NaN pseudo-inertia."""
    from irb140.arms import planar_2link
    from irb140.identification import pseudo_inertia
    robot = planar_2link()
    data = random_excitation(2, seed=0, limits=[(-1, 1), (-1, 1)], speed_limits=[2, 2]).sample(50)
    Y = stacked_regressor(robot, data)
    torques = (Y @ true_parameters(robot)).reshape(-1, 2).T
    for tolerance in (-1, 0, 1, 2.0, float("nan"), "1e-8"):
        with pytest.raises(ValueError, match="tolerance: .*(0, 1)|tolerance: expected a number"):
            base_parameters(Y, tolerance=tolerance)
    for weight in (-1, -1e-12, float("nan"), float("inf"), None):
        with pytest.raises(ValueError, match="prior_weight: "):
            consistent_estimate(Y, torques, true_parameters(robot), links=2, prior_weight=weight)
    for steps in (0, -3, 2.5, "400"):
        with pytest.raises(ValueError, match="max_steps: expected a whole number of evaluations >= 1"):
            consistent_estimate(Y, torques, true_parameters(robot), links=2, max_steps=steps)
    fit = consistent_estimate(Y, torques, true_parameters(robot), links=2, prior_weight=0.0, max_steps=1)
    assert np.all(np.isfinite(fit.values))  # the limits themselves are allowed
    cube = [1.0, 0, 0, 0, 1 / 600, 0, 0, 1 / 600, 0, 1 / 600]
    with pytest.raises(ValueError, match="link_parameters: NaN or infinity in XX, ZZ"):
        pseudo_inertia([1.0, 0, 0, 0, np.nan, 0, 0, 1 / 600, 0, np.inf])
    with pytest.raises(ValueError, match="link_parameters: expected the 10 numbers m, mx, .*, got 9"):
        pseudo_inertia(cube[:9])
    with pytest.raises(ValueError, match="link_parameters m: expected a number"):
        pseudo_inertia(["1.0", *cube[1:]])
