"""Trajectories: endpoints, continuity, derivatives, joint limits and bad input."""

import numpy as np
import pytest

from irb140.trajectory import demo_path, demo_trajectory, DEMO_WAYPOINTS_DEG, joint_path
from irb140.arms import IRB140_LIMITS


@pytest.mark.parametrize("profile", ["quintic", "trapezoidal"])
def test_path_passes_through_its_waypoints_at_rest(profile):
    path = demo_path(profile)
    starts = np.concatenate([[0.0], np.cumsum(path.durations)])
    for point, t in zip(path.waypoints, starts):
        q, qd, qdd = path.evaluate(t)
        np.testing.assert_allclose(q, point, atol=1e-12)
        np.testing.assert_allclose(qd, 0, atol=1e-12)
        if profile == "quintic":
            np.testing.assert_allclose(qdd, 0, atol=1e-9)


@pytest.mark.parametrize("profile", ["quintic", "trapezoidal"])
def test_velocity_and_acceleration_are_the_derivatives(profile):
    path = demo_path(profile)
    trajectory = path.sample(2000.0)
    dt = trajectory.dt
    # away from the corners (waypoints; the trapezoid's blend ends), where a derivative jumps and a
    # central difference is off by about dt times the jump
    starts = np.concatenate([[0.0], np.cumsum(path.durations)])
    corners = np.concatenate([starts, starts[:-1] + path.blend * path.durations,
                              starts[1:] - path.blend * path.durations])
    smooth = np.all(np.abs(trajectory.t[:, None] - corners[None, :]) > 2.5 * dt, axis=1)
    smooth[[0, -1]] = False
    np.testing.assert_allclose(np.gradient(trajectory.q, dt, axis=1)[:, smooth], trajectory.qd[:, smooth], atol=1e-5)
    np.testing.assert_allclose(np.gradient(trajectory.qd, dt, axis=1)[:, smooth], trajectory.qdd[:, smooth], atol=1e-3)
    assert np.max(np.abs(np.diff(trajectory.q, axis=1))) < 0.01  # continuous position
    if profile == "quintic":  # continuous acceleration, even across the waypoints
        assert np.max(np.abs(np.diff(trajectory.qdd, axis=1))) < 0.05


def test_trapezoid_has_a_cruise_at_constant_speed():
    path = joint_path([[0] * 6, [0.5] * 6], [2.0], profile="trapezoidal", blend=0.25)
    q, qd, qdd = path.evaluate(np.linspace(0.6, 1.4, 9))
    np.testing.assert_allclose(qd, 0.5 / (2.0 * 0.75), rtol=1e-12)
    np.testing.assert_allclose(qdd, 0, atol=1e-12)


def test_sampling_rate_and_duration():
    trajectory = demo_trajectory(rate=50)
    assert trajectory.duration == pytest.approx(sum(demo_path().durations))
    assert trajectory.dt == pytest.approx(0.02)
    assert trajectory.q.shape == (6, trajectory.t.size)


def test_demo_stays_inside_the_irb140_ranges():
    q = demo_trajectory(rate=200).q
    for joint, (low, high) in enumerate(IRB140_LIMITS):
        assert low <= q[joint].min() and q[joint].max() <= high


def test_a_path_outside_the_joint_ranges_is_refused_unless_asked():
    points = np.deg2rad([[0] * 6, [0, 120, 0, 0, 0, 0]])
    with pytest.raises(ValueError, match=r"joint 2: 120.0 deg at waypoint 2 is outside its range \[-90, 110\]"):
        joint_path(points, [1.0])
    assert joint_path(points, [1.0], check=False).evaluate(1.0)[0][1] == pytest.approx(np.deg2rad(120))


@pytest.mark.parametrize("waypoints, durations, message", [
    ([[0] * 6], [], "waypoints: expected at least 2 rows"),
    ([[0] * 6, [np.nan] * 6], [1.0], "waypoints: contains NaN"),
    ([[0] * 6, [0.1] * 6], [-1.0], "durations: every segment needs a positive"),
    ([[0] * 6, [0.1] * 6], [1.0, 2.0], "durations: expected 1 segment durations, got 2"),
])
def test_bad_paths_give_clear_errors(waypoints, durations, message):
    with pytest.raises(ValueError, match=message):
        joint_path(waypoints, durations)


def test_bad_rate_and_profile():
    with pytest.raises(ValueError, match="rate: -5"):
        demo_path().sample(-5)
    with pytest.raises(ValueError, match="profile: 'cubic'"):
        joint_path(np.deg2rad(DEMO_WAYPOINTS_DEG), [1.0] * 7, profile="cubic")


def test_a_path_of_another_arm_keeps_to_that_arm_s_ranges():
    """A 7-joint path is not held to the IRB 140's six ranges: robot= gives its own, which it
    must keep to (the Panda's joint 4 turns between -176 and -4 degrees)."""
    from irb140.arms import panda
    robot = panda()
    low, high = np.array(robot.joint_limits).T
    inside = np.vstack([(low + high) / 2, (low + high) / 2 + 0.1])
    assert joint_path(inside, [1.0], robot=robot).evaluate(1.0)[0] == pytest.approx(inside[1])
    assert joint_path(inside, [1.0]).duration == 1.0  # no robot, seven joints: no IRB 140 ranges to hold it to
    with pytest.raises(ValueError, match=r"joint 4: 0\.0 deg at waypoint 1 is outside its range"):
        joint_path(np.zeros((2, 7)), [1.0], robot=robot)
    with pytest.raises(ValueError, match="waypoints: 6 angles per waypoint, but 'Franka Emika Panda.*' has 7 joints"):
        joint_path(np.zeros((2, 6)), [1.0], robot=robot)
