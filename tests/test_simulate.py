"""Simulation: torque along a path, power and energy identities, forward dynamics."""

import csv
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
