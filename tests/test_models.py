"""The robot models: the paper's numbers, exactness, and clear errors for bad input."""

import math
import warnings

import numpy as np
import pytest
import sympy as sp

from irb140.kinematics import centres_of_mass, forward_kinematics
from irb140.arms import (COMS, DATASHEET_DH, GAZEBO_COMS, GAZEBO_INERTIAS, GAZEBO_JOINT_AXES, GAZEBO_JOINT_ORIGINS,
                         INERTIAS, MASSES, datasheet, gazebo_irb140, paper, planar_2link, random_chain,
                         segment_midpoints)
from irb140.robot import inertia_problems, robot_from_rows, to_modified

GOOD = dict(dh=[[0, 0, 0, 0], [1, 0, 0, 0]], masses=[1, 1], coms=[[0, 0, 0], [-0.5, 0, 0]],
            inertias=[[1, 1, 1], [0, 0.1, 0.1]])


def build(**changes):
    return robot_from_rows("test", **{**GOOD, **changes})


def test_paper_parameters_are_exact_and_as_printed():
    robot = paper()
    assert robot.dof == 6 and robot.convention == "classic"
    assert robot.links[0].d == sp.Rational(44, 125)  # 0.352
    assert robot.links[1].a == sp.Rational(7, 100)
    assert [link.alpha for link in robot.links] == [sp.pi / 2, 0, -sp.pi / 2, 0, -sp.pi / 2, 0]
    assert [link.mass for link in robot.links] == [sp.Rational(x) for x in ("9", "17/2", "24/5", "6/5", "1", "1/2")]
    assert robot.links[2].com == (0, sp.Rational(1, 50), sp.Rational(1, 20))
    assert robot.links[4].inertia[1][1] == sp.Rational(5, 1000)
    assert robot.gravity == (0, 0, sp.Rational(-981, 100))


def test_datasheet_geometry():
    robot = datasheet()
    assert [link.a for link in robot.links] == [sp.Rational(7, 100), sp.Rational(9, 25), 0, 0, 0, 0]
    assert [link.d for link in robot.links] == [sp.Rational(44, 125), 0, 0, sp.Rational(19, 50), 0, sp.Rational(13, 200)]
    assert [link.alpha for link in robot.links] == [-sp.pi / 2, 0, sp.pi / 2, -sp.pi / 2, sp.pi / 2, 0]
    assert [link.mass for link in robot.links] == [link.mass for link in paper().links]


def test_datasheet_centres_of_mass_lie_on_their_links_in_every_pose(rng):
    """The rule of segment_midpoints: each centre of mass is the midpoint of the segment from
    frame i-1's origin to frame i's, in every pose (it moves with link i), so inside the link."""
    robot = datasheet()
    for q in [np.zeros(6), *rng.uniform(-3, 3, (5, 6))]:
        origins = [frame[:3, 3] for frame in forward_kinematics(robot, q)]
        for i, centre in enumerate(centres_of_mass(robot, q)):
            np.testing.assert_allclose(centre, (origins[i] + origins[i + 1]) / 2, atol=1e-12)
    upper_arm = centres_of_mass(robot, np.zeros(6))[1]
    np.testing.assert_allclose(upper_arm, [0.070, 0, 0.532], atol=1e-12)  # half-way up the 0.360 m upper arm
    # the paper's vector in these frames would put it 35 mm above the elbow (z = 0.712): the reason for the rule
    paper_coms = robot_from_rows("paper coms", DATASHEET_DH, MASSES, COMS, INERTIAS)
    assert centres_of_mass(paper_coms, np.zeros(6))[1][2] == pytest.approx(0.747)


def test_segment_midpoints_is_exact_and_refuses_bad_rows():
    assert segment_midpoints([["0.36", "0", "0", "0"], ["0", "0.38", "-pi/2", "0"]]) == [
        (sp.Rational(-9, 50), 0, 0), (0, sp.Rational(19, 100), 0)]
    with pytest.raises(ValueError, match="link 1 DH row"):
        segment_midpoints([["0.36", "0", "0"]])


def test_gazebo_set_is_the_urdf_carried_exactly_into_the_datasheet_frames(rng):
    robot = gazebo_irb140()
    links, _ = robot.numeric()
    assert sum(link.mass for link in links) + 26.36 == pytest.approx(98.0, abs=0.05)  # with its base: the real arm
    # the URDF's zero pose is the datasheet's home pose: every URDF joint lies on (and turns about) the DH axis
    frames = forward_kinematics(robot, np.zeros(6))
    for i in range(6):
        axis, origin = frames[i][:3, 2], frames[i][:3, 3]
        np.testing.assert_allclose(axis, GAZEBO_JOINT_AXES[i], atol=1e-12)
        offset = np.array(GAZEBO_JOINT_ORIGINS[i], dtype=float) - origin
        np.testing.assert_allclose(np.cross(axis, offset), 0, atol=1e-12)
    # at q = 0 each centre of mass is where the URDF puts it: joint origin + the URDF vector, base axes
    for i, centre in enumerate(centres_of_mass(robot, np.zeros(6))):
        urdf = np.array(GAZEBO_JOINT_ORIGINS[i], dtype=float) + np.array(GAZEBO_COMS[i], dtype=float)
        np.testing.assert_allclose(centre, urdf, atol=1e-12)
    # a rotation changes the axes, not the body: the inertia's eigenvalues are the URDF tensor's
    for link, values in zip(links, GAZEBO_INERTIAS):
        xx, yy, zz, xy, yz, xz = (float(v) for v in values)
        urdf = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        np.testing.assert_allclose(np.linalg.eigvalsh(link.inertia), np.linalg.eigvalsh(urdf), atol=1e-15)


def test_numeric_values_are_floats():
    links, gravity = paper().numeric()
    assert links[0].d == 0.352 and math.isclose(links[0].alpha, math.pi / 2)
    assert gravity.tolist() == [0.0, 0.0, -9.81]


def test_float_pi_multiples_become_exact():
    robot = build(dh=[[0, 0, math.pi / 2, 0], [1, 0, -math.pi, 0]])
    assert robot.links[0].alpha == sp.pi / 2 and robot.links[1].alpha == -sp.pi


@pytest.mark.parametrize("changes, message", [
    (dict(dh=[[0, 0, 0], [1, 0, 0, 0]]), r"link 1 DH row .*expected 4 numbers, got 3"),
    (dict(dh=[[0, 0, 0, 0], [float("nan"), 0, 0, 0]]), r"link 2 DH row .*\[0\]: nan is not a finite"),
    (dict(masses=[1, float("inf")]), r"link 2 mass: inf is not a finite"),
    (dict(masses=[1, -2]), r"link 2 mass: -2 is negative"),
    (dict(coms=[[0, 0], [0, 0, 0]]), r"link 1 com: expected 3 numbers, got 2"),
    (dict(inertias=[[[1, 0.2, 0], [0, 1, 0], [0, 0, 1]], [0, 0.1, 0.1]]), r"link 1 inertia: not symmetric"),
    (dict(inertias=[[1, 1, 1], [[1, 0], [0, 1]]]), r"link 2 inertia: expected a 3x3"),
    (dict(inertias=[[1, 1, -1], [0, 0.1, 0.1]]), r"link 1 inertia: not positive semi-definite"),
    (dict(inertias=[[1, 1, 3], [0, 0.1, 0.1]]), r"link 1 inertia: breaks the triangle inequality"),
    (dict(masses=[1]), r"masses: 1 entries for 2 DH rows"),
    (dict(gravity=[0, -9.81]), r"gravity: expected 3 numbers, got 2"),
    (dict(masses=[1, "heavy"]), r"link 2 mass: cannot read 'heavy'"),
    (dict(convention="craig"), r"convention: 'craig' is not one of"),
])
def test_bad_input_names_the_link_and_field(changes, message):
    with pytest.raises(ValueError, match=message):
        build(**changes)


def test_lumped_textbook_inertia_loads_with_a_warning_when_asked():
    # Puma 560 (Corke's model): link 1 has no mass, only a moment of 0.35 kg m^2 about its joint axis
    dh = [[0, 0, math.pi / 2, 0], [0.4318, 0, 0, 0]]
    args = dict(dh=dh, masses=[0, 17.4], coms=[[0, 0, 0], [-0.3638, 0.006, 0.2275]],
                inertias=[[0, 0.35, 0], [0.13, 0.524, 0.539]])
    with pytest.raises(ValueError, match="link 1 inertia: breaks the triangle inequality"):
        robot_from_rows("puma", **args)
    with pytest.warns(UserWarning, match="link 1 inertia is unphysical: breaks the triangle"):
        robot = robot_from_rows("puma", physical=False, **args)
    assert robot.links[0].inertia[1][1] == sp.Rational(7, 20)


def test_paper_inertias_are_physical():
    for robot in (paper(), datasheet(), random_chain(8, seed=3)):
        for link in robot.links:
            assert inertia_problems([[float(x) for x in row] for row in link.inertia]) == []


def test_random_chain_is_reproducible_and_has_full_inertias():
    a, b = random_chain(5, seed=7), random_chain(5, seed=7)
    assert a == b and a != random_chain(5, seed=8)
    assert any(link.inertia[0][1] != 0 for link in a.links)
    with pytest.raises(ValueError, match="n: a chain needs at least 1 joint"):
        random_chain(0)


def test_to_modified_refuses_a_modified_robot():
    with pytest.raises(ValueError, match="already 'modified'"):
        to_modified(to_modified(planar_2link()))


def test_no_warning_for_physical_models():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        paper(), datasheet(), planar_2link()


# --- trust boundaries: text is read as numbers only, and nothing is snapped silently -------------

@pytest.mark.parametrize("field", ["masses", "dh", "coms", "inertias", "gravity"])
def test_text_that_is_code_is_refused_and_never_run(tmp_path, field):
    marker = tmp_path / "ran"
    payload = f"__import__('pathlib').Path({str(marker)!r}).write_text('x')"
    changes = {"masses": {"masses": [payload, 1]}, "dh": {"dh": [[0, 0, payload, 0], [1, 0, 0, 0]]},
               "coms": {"coms": [[payload, 0, 0], [-0.5, 0, 0]]}, "inertias": {"inertias": [[payload, 1, 1], [0, 0.1, 0.1]]},
               "gravity": {"gravity": [0, 0, payload]}}[field]
    with pytest.raises(ValueError, match="cannot read .* as a number") as error:
        build(**changes)
    assert not marker.exists()
    if field == "masses":
        assert "link 1 mass" in str(error.value)


@pytest.mark.parametrize("text, value", [("1000", 1000), ("-0.352", sp.Rational(-44, 125)), ("1/3", sp.Rational(1, 3)),
                                          ("2.5e-3", sp.Rational(1, 400)), ("pi/2", sp.pi / 2), ("-pi", -sp.pi),
                                          ("3*pi/4", 3 * sp.pi / 4), ("0.5*pi", sp.pi / 2), (" 7 ", 7)])
def test_number_text_is_read_exactly(text, value):
    assert build(coms=[[text, 0, 0], [-0.5, 0, 0]]).links[0].com[0] == value


@pytest.mark.parametrize("text", ["1/0", "x", "1e400000000", "9" * 100, "pi*pi", "sin(1)", "1+1"])
def test_other_text_is_a_clear_error(text):
    with pytest.raises(ValueError, match="link 1 mass"):
        build(masses=[text, 1])


def test_a_dh_row_given_as_text_is_refused_not_split_into_digits():
    with pytest.raises(ValueError, match=r"link 1 DH row .*got the text '1000'"):
        build(dh=["1000", [1, 0, 0, 0]])


def test_small_values_are_kept_and_only_angles_snap_to_pi():
    robot = build(inertias=[[1, 1, 1], [5e-13, 0.1, 0.1]], masses=[1e300, 1])
    assert robot.links[1].inertia[0][0] == sp.Rational("5e-13")
    assert robot.links[0].mass == sp.Rational("1e300")
    angles = build(dh=[[0, 0, math.pi / 2, -math.pi], [1, 0, 0.3, 5e-13]]).links
    assert (angles[0].alpha, angles[0].theta_offset) == (sp.pi / 2, -sp.pi)
    assert angles[1].alpha == sp.Rational("0.3") and angles[1].theta_offset == sp.Rational("5e-13")
    length = build(dh=[[math.pi / 2, 0, 0, 0], [1, 0, 0, 0]]).links[0].a  # a length, not an angle
    assert length == sp.Rational(repr(math.pi / 2))


@pytest.mark.parametrize("value, message", [(sp.nan, "not a finite real number"), (sp.zoo, "not a finite real number"),
                                            (-1, "negative"), (sp.I, "not a finite real number")])
def test_subs_validates_like_robot_from_rows(value, message):
    from irb140.robot import symbolic_robot
    symbolic = symbolic_robot(planar_2link())
    values = {s: 1 for s in symbolic.parameter_symbols()}
    values[sp.Symbol("m1", real=True)] = value
    with pytest.raises(ValueError, match=message):
        symbolic.subs(values)


def test_substituted_text_is_read_as_a_number_never_run_and_unknown_names_are_errors(tmp_path, monkeypatch):
    """Robot.subs and DynamicsModel.subs once sent a string value through sympify/nsimplify, which
    evaluates it as Python."""
    from irb140.derivation import derive
    from irb140.robot import parameter_values, symbolic_robot
    from irb140.arms import planar_2link
    monkeypatch.chdir(tmp_path)
    symbolic = symbolic_robot(planar_2link())
    values = parameter_values(planar_2link())
    attack = dict(values)
    attack[next(iter(values))] = "__import__('pathlib').Path('MARKER').touch()"
    model = derive(symbolic)
    for substitute in (symbolic.subs, model.subs):
        with pytest.raises(ValueError, match="cannot read .* as a number"):
            substitute(attack)
        with pytest.raises(ValueError, match="'mass9' is not one of the parameters"):
            substitute({**values, "mass9": 1})
    assert not (tmp_path / "MARKER").exists()
    as_text = {symbol.name: str(value) for symbol, value in values.items()}  # names and numbers as text
    assert symbolic.subs(as_text).key() == planar_2link().key()
    assert model.subs(as_text).G == derive(planar_2link()).G


def test_robot_from_rows_names_a_missing_list():
    with pytest.raises(ValueError, match="masses: expected a list with one entry per link, got None"):
        robot_from_rows("rod", [[1, 0, 0, 0]], None, [[-0.5, 0, 0]], [[0, 1, 1]])


def test_a_twist_typed_as_a_rounded_decimal_is_refused_with_the_exact_angle_named():
    with pytest.raises(ValueError, match=r"alpha.*1\.5708 is close to pi/2.*'pi/2'"):
        robot_from_rows("rounded", [[0.1, 0, 1.5708, 0]], [1], [[0, 0, 0]], [[1, 1, 1]])
    assert robot_from_rows("exact", [[0.1, 0, math.pi / 2, 0]], [1], [[0, 0, 0]], [[1, 1, 1]]).links[0].alpha == sp.pi / 2


# --- what travels with the arm: its axis ranges and speeds ---------------------------------------

def test_the_irb140_in_the_datasheets_frames_carries_abbs_axis_ranges_and_speeds():
    from irb140.arms import IRB140_LIMITS_DEG
    for arm in (datasheet(), gazebo_irb140()):
        assert np.allclose(np.rad2deg(arm.joint_limits), IRB140_LIMITS_DEG)
        assert np.allclose(np.rad2deg(arm.speed_limits), [200, 200, 260, 360, 360, 450])
    # Table I's zero angles are not the arm's calibration pose: the paper's robot has speeds only
    assert paper().joint_limits is None and paper().speed_limits == datasheet().speed_limits
    assert random_chain(3).joint_limits is None


def test_limits_follow_the_robot_through_payloads_conventions_and_truncation():
    from irb140.robot import payload, with_payload
    arm = datasheet()
    assert with_payload(arm, payload(6)).joint_limits == arm.joint_limits
    assert to_modified(arm).joint_limits == arm.joint_limits  # the same joints, other frames
    first = arm.first_links(3)
    assert first.dof == 3 and first.joint_limits == arm.joint_limits[:3] and first.speed_limits == arm.speed_limits[:3]
    with pytest.raises(ValueError, match="count: .* has 6 links, not 7"):
        arm.first_links(7)


@pytest.mark.parametrize("limits, speeds, message", [
    ([(-1, 1)], None, "joint_limits: expected 2 .* one per joint"),
    ([(-1, 1), (1, -1)], None, "joint 2's range .* needs finite low < high"),
    ([(-1, 1), ("a", 1)], None, "joint_limits: joint 2: expected a number"),
    ([(-1, 1), (-1, float("nan"))], None, "joint 2's range"),
    ([(-1, 1), (-1, 1, 2)], None, "is not a \\(low, high\\) pair"),
    (None, [1.0, 0.0], "joint 2's speed 0.0 rad/s must be positive"),
    (None, [1.0], "speed_limits: expected 2 speeds"),
    (None, "fast", "speed_limits: expected 2 speeds"),
])
def test_bad_limits_are_refused_naming_the_joint(limits, speeds, message):
    with pytest.raises(ValueError, match=message):
        build(joint_limits=limits, speed_limits=speeds)


def test_torque_limits_are_kept_per_joint_and_checked():
    assert build(effort_limits=[150, 28.0]).effort_limits == (150.0, 28.0)
    assert build(effort_limits=[150, 28]).first_links(1).effort_limits == (150.0,)
    for efforts, message in (([150, -1], "effort_limits: joint 2's torque -1.0 N m must be positive"),
                             ([150], "effort_limits: expected 2 torques in N m"), ([150, True], "joint 2"),
                             ([150, "28"], "effort_limits: joint 2: expected a number")):
        with pytest.raises(ValueError, match=message):
            build(effort_limits=efforts)


def test_the_joint_axis_frame_is_said_once_for_both_conventions():
    # classic DH turns joint i about z_{i-1}, modified about z_i: the axis of joint 1 of the same
    # physical arm is the same line whichever way its frames are written
    arm = datasheet()
    classic = forward_kinematics(arm, np.zeros(6))[arm.axis_frame(1)]
    modified_arm = to_modified(arm)
    modified = forward_kinematics(modified_arm, np.zeros(6))[modified_arm.axis_frame(1)]
    assert (arm.axis_frame(1), modified_arm.axis_frame(1)) == (0, 1)
    np.testing.assert_allclose(classic[:3, 2], modified[:3, 2], atol=1e-12)


def test_a_derived_model_prints_as_one_line_and_as_a_small_table_in_a_notebook():
    from irb140.derivation import derive
    model = derive(datasheet())  # counted: terms and operations
    line = repr(model)
    assert "\n" not in line and len(line) < 200, line
    assert line.startswith("DynamicsModel('IRB 140 (datasheet geometry)': 6 joints, simplify='canonical'")
    assert f"{model.sizes['terms']:,} terms" in line
    page = model._repr_html_()
    assert page.startswith("<table>") and "IRB 140 (datasheet geometry)" in page and len(page) < 1000
    fresh = derive(datasheet(), count_ops=False)  # its matrices not built yet
    repr(fresh), fresh._repr_html_()
    assert fresh.__dict__.get("_M") is None  # neither summary builds them
