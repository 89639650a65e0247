"""URDF in and out: closed forms of hand-written arms, exact round trips of every catalogue robot,
and untrusted files refused with errors that name the joint or link (the oracle checks against
Pinocchio on robots no one here wrote: tests/test_urdf_oracle.py)."""

import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from irb140.arms import arte, datasheet, gazebo_irb140, panda, paper, planar_2link, rtb_irb140
from irb140.derivation import derive
from irb140.drives import drive_train
from irb140.robot import payload, robot_from_rows, with_payload
from irb140.rnea import rnea
from irb140.urdf import MAX_BYTES, PENDULUM, read_urdf, robot_from_urdf, to_urdf, UrdfError
from irb140.verify import differing_entries


def link(name, mass="0", xyz="0 0 0", rpy="0 0 0", inertia=(0, 0, 0, 0, 0, 0)):
    ixx, ixy, ixz, iyy, iyz, izz = inertia
    return (f'<link name="{name}"><inertial><origin xyz="{xyz}" rpy="{rpy}"/><mass value="{mass}"/>'
            f'<inertia ixx="{ixx}" ixy="{ixy}" ixz="{ixz}" iyy="{iyy}" iyz="{iyz}" izz="{izz}"/></inertial></link>')


def joint(name, parent, child, kind="revolute", xyz="0 0 0", rpy="0 0 0", axis="0 0 1", extra=""):
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>{extra}</joint>')


def urdf(*parts, name="arm"):
    return f'<robot name="{name}">' + "".join(parts) + "</robot>"


def test_a_pendulum_about_a_horizontal_axis_has_its_closed_form():
    pendulum = robot_from_urdf(PENDULUM)
    assert (pendulum.joint_limits, pendulum.speed_limits, pendulum.effort_limits) == (((-3.0, 3.0),), (2.0,), (50.0,))
    back = robot_from_urdf(to_urdf(pendulum))
    assert (back.joint_limits, back.speed_limits, back.effort_limits) == (((-3.0, 3.0),), (2.0,), (50.0,))
    model = derive(pendulum)  # 2 kg at 0.5 m, I_zz 0.17 about its centre, axis horizontal
    q = model.q[0]
    assert sp.simplify(model.M[0, 0] - sp.Rational(67, 100)) == 0  # I + m l^2
    assert sp.simplify(model.G[0] - sp.Rational(981, 100) * sp.cos(q)) == 0  # m g l cos q
    assert model.Cqd[0] == 0


def test_a_two_link_arm_written_as_urdf_is_the_dh_arm_it_describes():
    # two parallel vertical axes 0.4 m apart (a SCARA's shoulder and elbow), the second turned by -pi/2 in its frame
    text = urdf(link("base"), joint("shoulder", "base", "upper", xyz="0 0 0.3"),
                link("upper", "3", xyz="0.2 0 0", inertia=(0.01, 0, 0, 0.05, 0, 0.05)),
                joint("elbow", "upper", "fore", xyz="0.4 0 0", rpy="0 0 -1.5707963268"),
                link("fore", "2", xyz="0 0.15 0", inertia=(0.02, 0, 0, 0.01, 0, 0.02)))
    from_urdf = robot_from_urdf(text)
    by_hand = robot_from_rows("scara by hand", [[0, "0.3", 0, 0], ["0.4", 0, 0, "-pi/2"]], [3, 2],
                              [[0.2, 0, 0], [0, 0.15, 0]], [[0.01, 0.05, 0.05], [0.02, 0.01, 0.02]],
                              convention="modified")
    assert differing_entries(derive(from_urdf), derive(by_hand)) == []
    assert derive(from_urdf).G == sp.zeros(2, 1)  # vertical axes: gravity does no work


def test_off_chain_links_and_fixed_joints_are_merged_into_the_link_they_hang_on():
    text = urdf(link("base"), joint("turn", "base", "arm"), link("arm", "1", xyz="1 0 0"),
                joint("weld", "arm", "tool", kind="fixed", xyz="2 0 0", rpy="0 0 0.7853981633974483"),
                link("tool", "1", inertia=(0.1, 0, 0, 0.2, 0, 0.3)),
                joint("finger", "tool", "pad", kind="prismatic", xyz="0 0 0", axis="1 0 0",
                      extra='<limit lower="0" upper="0.04" velocity="0.1" effort="20"/>'),
                link("pad", "2"))
    assert [link.prismatic for link in robot_from_urdf(text).links] == [False, True]  # the finger is a joint too
    robot = robot_from_urdf(text, tip="tool")  # as the Panda's fingers: off the chain, held at zero
    [body] = robot.links
    assert body.mass == 4 and body.com == (sp.Rational(7, 4), 0, 0)  # (1 * 1 + 3 * 2) / 4
    # the tool's inertia turned by 45 degrees about z, at double precision: I_zz is kept exactly
    assert float(body.inertia[0][1]) == pytest.approx(-0.05, abs=1e-15) and body.inertia[2][2].is_Rational
    expected = 0.3 + 1 * 0.75**2 + 3 * 0.25**2 + 0  # about the merged centre of mass
    assert float(body.inertia[2][2]) == pytest.approx(expected, rel=1e-15)


@pytest.mark.parametrize("make, decimal", [(planar_2link, True), (paper, True), (datasheet, True),
                                           (gazebo_irb140, True), (panda, True), (rtb_irb140, True),
                                           (lambda: with_payload(datasheet(), payload(6, com=[0, 0, "0.1"])), False)])
def test_every_catalogue_robot_comes_back_from_its_urdf_with_the_same_model(make, decimal):
    robot = make()
    back = robot_from_urdf(to_urdf(robot), physical=False)
    assert back.dof == robot.dof and back.gravity == robot.gravity
    assert back.joint_limits == robot.joint_limits and back.speed_limits == robot.speed_limits
    assert back.effort_limits is None  # none of them states its drives' torques
    if decimal and robot.dof <= 6:  # every number has a finite decimal: the canonical models are identical
        assert differing_entries(derive(robot), derive(back)) == []
    # a payload merged into link 6 has centres of mass in 13ths: written to double precision
    rng = np.random.default_rng(0)
    q, qd, qdd = rng.uniform(-2, 2, (3, robot.dof, 20))
    reference = rnea(robot, q, qd, qdd)
    assert np.abs(rnea(back, q, qd, qdd) - reference).max() <= 1e-12 * np.abs(reference).max()


def test_arte_s_lumped_inertias_come_back_only_when_asked():
    text = to_urdf(arte())
    with pytest.raises(UrdfError, match="link 1 inertia: breaks the triangle inequality"):
        robot_from_urdf(text)
    with pytest.warns(UserWarning, match="unphysical"):
        assert robot_from_urdf(text, physical=False).dof == 6


def test_drives_go_out_as_damping_and_friction(tmp_path):
    drives = drive_train(6, viscous=[4, 5, 3, 0.5, 0.4, 0.2], coulomb=2.0, gear_ratio=100, rotor_inertia=1e-4)
    path = tmp_path / "irb140.urdf"
    text = to_urdf(datasheet(), path, drives=drives)
    assert path.read_text() == text
    assert text.count('<dynamics damping="4.0" friction="2.0"/>') == 1 and "N^2 I_m = 1.0 kg m^2" in text
    name, links, joints, gravity = read_urdf(path)
    assert name == "IRB 140 (datasheet geometry)" and gravity == (0, 0, sp.Rational(-981, 100))
    assert [j.lower for j in joints if j.kind != "fixed"] == [low for low, _ in datasheet().joint_limits]


PLANTED = '<!DOCTYPE robot [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">]>'


@pytest.mark.parametrize("text, message", [
    (PLANTED + urdf(link("base"), name="&b;"), "refused .*a URDF needs no DTD or entities"),
    ('<!DOCTYPE robot SYSTEM "file:///etc/passwd">' + urdf(link("base")), "refused"),
    ("<robot><link name='base'>", "not well-formed XML"),
    ("<model/>", "root element is <model>, not <robot>"),
    (urdf(link("base"), joint("j1", "base", "a", kind="planar"), link("a", "1")), "joint 'j1' is a planar joint"),
    (urdf(link("base"), joint("j0", "base", "a"), link("a", "1"), joint("j1", "a", "b", kind="prismatic"),
          link("b", "1")) .replace("</robot>", "</robot>"), None),
    (urdf(link("base"), joint("j1", "base", "a", kind="floating"), link("a", "1")), "joint 'j1' is a floating joint"),
    (urdf(link("base"), joint("j1", "base", "a", extra='<mimic joint="j0"/>'), link("a", "1")), "joint 'j1' is a mimic"),
    (urdf(link("base"), joint("j1", "base", "a", kind="ball"), link("a", "1")), "joint 'j1': type 'ball' is not"),
    (urdf(link("base"), joint("j1", "base", "a", axis="0 0 0"), link("a", "1")), "joint 'j1': axis 0 0 0 has no direction"),
    (urdf(link("base"), joint("j1", "base", "a", xyz="0 0 abc"), link("a", "1")), "joint 'j1' origin xyz\\[2\\]"),
    (urdf(link("base"), joint("j1", "base", "a", xyz="0 0"), link("a", "1")), "joint 'j1' origin xyz: expected 3"),
    (urdf(link("base"), joint("j1", "base", "a"), link("a", "-1")), "link 'a' inertial mass: -1 kg is negative"),
    (urdf(link("base"), joint("j1", "base", "ghost")), "joint 'j1': link 'ghost' is not defined"),
    (urdf(link("base"), link("base")), "link 'base' is defined twice"),
    (urdf(link("base"), link("other"), joint("j1", "base", "a"), joint("j2", "other", "a"), link("a", "1")),
     "link 'a' is the child of two joints .*closed loop"),
    (urdf(link("base"), joint("j1", "base", "a"), link("a", "1"), joint("j2", "base", "b"), link("b", "1")),
     "the tree branches at link 'base' \\(j1, j2\\); name the last link of the arm with tip="),
    (urdf(link("base"), joint("weld", "base", "a", kind="fixed"), link("a", "1")), "nothing moves"),
])
def test_bad_or_hostile_urdfs_are_refused_with_the_joint_or_link_named(text, message):
    if message is None:  # a prismatic joint after the revolute one: on the chain; off it (tip="a") held at zero
        assert [link.prismatic for link in robot_from_urdf(text).links] == [False, True]
        assert robot_from_urdf(text, tip="a").links[0].mass == 2
        return
    with pytest.raises(UrdfError, match=message):
        robot_from_urdf(text)


@pytest.mark.parametrize("text, value", [("1.57079632679", sp.pi / 2), ("1.5708", sp.pi / 2), ("-3.14159", -sp.pi),
                                         ("0.7853981633974483", sp.pi / 4), ("0.785398", sp.pi / 4), ("0", 0),
                                         ("0.5", sp.Rational(1, 2)), ("1.6", sp.Rational(8, 5)), ("0.7854", sp.Rational(3927, 5000))])
def test_angles_are_multiples_of_pi_to_the_precision_the_file_prints(text, value):
    """Else the file's own decimal: 0.5 and 1.6 are not pi/6 and pi/2, nor is 0.7854 (4 digits) pi/4."""
    name, links, joints, _ = read_urdf(urdf(link("base"), joint("j1", "base", "a", rpy=f"{text} 0 0"), link("a")))
    assert joints[0].rpy[0] == value


def test_sizes_are_bounded_and_only_the_named_file_is_read(tmp_path):
    big = tmp_path / "big.urdf"
    big.write_text(urdf(link("base")) + " " * MAX_BYTES)
    with pytest.raises(UrdfError, match="more than the"):
        robot_from_urdf(big)
    with pytest.raises(UrdfError, match="no such file"):
        robot_from_urdf(tmp_path / "missing.urdf")
    many = urdf(*[link(f"l{k}") for k in range(1001)])
    with pytest.raises(UrdfError, match="1001 links .* at most 1000"):
        robot_from_urdf(many)


def test_base_and_tip_pick_one_chain_of_a_tree():
    text = urdf(link("base"), joint("j1", "base", "a"), link("a", "1", xyz="1 0 0"),
                joint("j2", "a", "b", xyz="1 0 0"), link("b", "1", xyz="0.5 0 0"),
                joint("j3", "a", "c", xyz="0 1 0", axis="1 0 0"), link("c", "2"))
    assert robot_from_urdf(text, tip="b").dof == 2 and robot_from_urdf(text, tip="c").dof == 2
    with pytest.raises(UrdfError, match="tip: no link 'd'"):
        robot_from_urdf(text, tip="d")
    with pytest.raises(UrdfError, match="tip: link 'a' does not hang below base 'b'"):
        robot_from_urdf(text, base="b", tip="a")
    # the branch not followed is held at zero: c (2 kg) rides on link a when the tip is b
    assert robot_from_urdf(text, tip="b").links[0].mass == 3


def test_the_rest_of_the_package_works_on_a_robot_read_from_urdf():
    from irb140.lagrange import lagrange_model
    from irb140.regressor import regressor
    from irb140.viz import visual_parts
    text = urdf(link("base"), joint("j1", "base", "a", xyz="0 0 0.4"), link("a", "2", xyz="0 0 0.1"),
                joint("j2", "a", "b", xyz="0 0.1 0.2", rpy="1.5707963267948966 0 0"),
                link("b", "1.5", xyz="0.3 0 0", inertia=(0.01, 0, 0, 0.02, 0, 0.02)),
                joint("j3", "b", "c", xyz="0.5 0 0", axis="0 0 -1"), link("c", "0.5", xyz="0.1 0 0"))
    robot = robot_from_urdf(text)
    model = derive(robot)
    assert differing_entries(lagrange_model(robot), model) == []  # the independent route agrees exactly
    assert model.G[0] == 0  # joint 1 is vertical
    assert regressor(robot).shape == (3, 30)
    q, qd, qdd = np.random.default_rng(3).uniform(-2, 2, (3, 3))
    np.testing.assert_allclose(model.numeric("c").tau(q, qd, qdd), rnea(robot, q, qd, qdd), atol=1e-12)
    assert {part[2] for part in visual_parts(robot)} >= {"link", "joint", "tool"}


STL = """solid tri
facet normal 0 0 1
 outer loop
  vertex 0 0 0
  vertex 0.1 0 0
  vertex 0 0.1 0
 endloop
endfacet
endsolid tri
"""


def meshed(filename, scale="1 1 1"):
    visual = (f'<visual><origin xyz="0.5 0 0" rpy="0 0 0.3"/><geometry><mesh filename="{filename}" scale="{scale}"/>'
              "</geometry></visual>")
    return urdf(link("base"), joint("j1", "base", "arm", xyz="0 0 0.2"),
                link("arm", "1", xyz="0.5 0 0").replace("</link>", visual + "</link>"))


def test_meshes_are_found_inside_the_urdf_s_own_folders_only(tmp_path):
    from irb140.urdf import urdf_visual_parts
    package = tmp_path / "mypkg"
    (package / "urdf").mkdir(parents=True)
    (package / "meshes").mkdir()
    (package / "meshes" / "arm.stl").write_text(STL)
    (package / "package.xml").write_text("<package><name>mypkg</name></package>")
    (tmp_path / "secret.stl").write_text(STL)
    for name, filename in (("relative.urdf", "../meshes/arm.stl"), ("package.urdf", "package://mypkg/meshes/arm.stl")):
        path = package / "urdf" / name
        path.write_text(meshed(filename, "2 2 2"))
        [(node, _, kind, (found, scale), local, _)] = urdf_visual_parts(path)
        assert (node, kind, Path(found), scale) == (1, "mesh", package / "meshes" / "arm.stl", (2.0, 2.0, 2.0))
        # in DH frame 1 (its origin where x_0 meets the axis, 0.2 m below the URDF's link frame)
        np.testing.assert_allclose(local[:3, 3], [0.5, 0, 0.2], atol=1e-12)
        np.testing.assert_allclose(local[:2, :2], [[np.cos(0.3), -np.sin(0.3)], [np.sin(0.3), np.cos(0.3)]], atol=1e-12)
    outside = package / "urdf" / "outside.urdf"
    outside.write_text(meshed("../../secret.stl"))  # a file beside the package, not in it
    with pytest.raises(UrdfError, match="link 'arm' visual 1: mesh '../../secret.stl' not found .* package_dirs"):
        urdf_visual_parts(outside)
    assert urdf_visual_parts(outside, package_dirs=[tmp_path])[0][3][0] == str(tmp_path / "secret.stl")  # named: read
    (package / "meshes" / "arm.ply").write_text("ply")
    (package / "urdf" / "ply.urdf").write_text(meshed("../meshes/arm.ply"))
    with pytest.raises(UrdfError, match="is a .ply file; the viewer loads .stl, .dae, .obj"):
        urdf_visual_parts(package / "urdf" / "ply.urdf")
    with pytest.raises(UrdfError, match="not found"):
        urdf_visual_parts(meshed("package://mypkg/meshes/arm.stl"))  # text: no folder of its own to look in
    assert len(urdf_visual_parts(meshed("package://mypkg/meshes/arm.stl"), package_dirs=[package])) == 1


def test_the_viewer_draws_a_urdf_s_meshes(tmp_path):
    from irb140.urdf import urdf_visual_parts
    from irb140.viz import COLOURS, Viewer
    from test_viz import CHROMIUM, colour_fraction, render
    (tmp_path / "arm.stl").write_text(STL.replace("0.1", "0.8"))  # a triangle 0.8 m on a side, facing up
    (tmp_path / "arm.urdf").write_text(meshed("arm.stl"))
    robot, parts = robot_from_urdf(tmp_path / "arm.urdf"), urdf_visual_parts(tmp_path / "arm.urdf")
    with pytest.raises(ValueError, match=r"parts\[0\] \(x\): node 7 is not a frame 0..1"):
        Viewer(robot, parts=[(7, "x", "link", 0.1, np.eye(4))])
    pages = {}
    for style, given in (("parts", parts), ("sticks", None)):
        with Viewer(robot, parts=given, style="auto" if given else "sticks", triads=False) as viewer:
            viewer.show([0.4])
            assert viewer.style == style
            pages[style] = viewer.to_html(tmp_path / f"{style}.html")
    if CHROMIUM is None:
        pytest.skip("headless Chromium is not installed: the pages were written but not rendered")
    shown = {style: colour_fraction(render(page, tmp_path / f"{style}.png", 2500), COLOURS["mesh"])
             for style, page in pages.items()}
    assert shown["parts"] > 0.01 and shown["sticks"] < 0.001, shown


def test_the_irb140_silhouette_goes_out_as_urdf_geometry_and_comes_back_in_place():
    from irb140.kinematics import forward_kinematics
    from irb140.urdf import urdf_visual_parts
    from irb140.viz import silhouette_parts
    robot = datasheet()
    parts = [part for part in silhouette_parts(robot) if part[2] != "triad"]
    text = to_urdf(robot, parts=parts)
    assert text.count("<visual") == len(parts) and "<box" in text and "<cylinder" in text
    back, back_parts = robot_from_urdf(text), urdf_visual_parts(text)
    assert len(back_parts) == len(parts)
    q = np.deg2rad([20, -30, 40, 10, -50, 60])  # any pose: the housings ride on their links
    here, there = forward_kinematics(robot, q), forward_kinematics(back, q)
    read = [(np.ravel(size), there[node] @ local) for node, _, _, size, local, _ in back_parts]
    for node, name, _, size, local in parts:
        pose = here[node] @ local
        same = [T for s, T in read if s.shape == np.ravel(size).shape and np.allclose(s, np.ravel(size))]
        # where it was, turned the same way (markers of joints 4 and 6 share a centre and a size)
        assert any(np.allclose(T, pose, atol=1e-9) for T in same), f"{name} did not come back as it was"


# --- the file's own frames: joint transforms, link poses, energies -------------------------------------

def test_a_joint_transform_is_the_origin_then_the_turn_about_the_axis():
    from irb140.urdf import _transform, joint_transform
    # a coordinate axis: Rodrigues' turn must equal the exact elementary rotation after the exact origin
    for axis, turn in (((1, 0, 0), sp.rot_axis1), ((0, 1, 0), sp.rot_axis2), ((0, 0, 1), sp.rot_axis3)):
        xyz, rpy, q = (sp.Rational(1, 10), sp.Rational(-2, 10), sp.Rational(3, 10)), (sp.pi / 2, 0, -sp.pi / 3), 0.7
        exact = _transform(xyz, rpy) * sp.diag(turn(-q), 1)  # SymPy's rot_axis are passive
        got = joint_transform([float(x) for x in xyz], [float(x) for x in rpy], axis, q)
        assert np.abs(got - np.array(exact.evalf(), dtype=float)).max() < 1e-14
    # any axis: the axis itself stays put, a vector across it turns by q, and a scaled axis means the same
    a = np.array([0.48, 0.6, 0.64])
    T = joint_transform([0, 0, 0], [0, 0, 0], a, 1.1)
    assert np.allclose(T[:3, :3] @ a, a, atol=1e-15)
    across = np.cross(a, [1.0, 0.0, 0.0])
    assert np.isclose(np.dot(T[:3, :3] @ across, across) / np.dot(across, across), np.cos(1.1), atol=1e-15)
    assert np.allclose(joint_transform([0, 0, 0], [0, 0, 0], 3 * a, 1.1), T, atol=1e-15)


def test_the_ur5_s_joint_axes_are_the_z_axes_of_its_dh_frames():
    """The DH rewriting checked by the file's own chain of transforms: at any pose, DH frame i's z
    axis is joint i's axis as the file places it, and its origin lies on that axis."""
    from irb140.kinematics import forward_kinematics
    from irb140.urdf import bundled_urdf, urdf_link_poses
    path = bundled_urdf("ur5")
    robot = robot_from_urdf(path)
    assert robot.gravity == (0, 0, sp.Rational(-981, 100))  # frame 0 is the base link: no rotation between them
    _, links, joints, _ = read_urdf(path)
    moving = [j for j in joints if j.kind == "revolute"]
    for q in np.random.default_rng(5).uniform(-3, 3, (5, 6)):
        poses, frames = urdf_link_poses(path, q), forward_kinematics(robot, q)
        for i, joint in enumerate(moving, start=1):
            child = poses[joint.child]
            axis, origin = child[:3, :3] @ np.array(joint.axis, dtype=float), child[:3, 3]
            z, o = frames[i][:3, 2], frames[i][:3, 3]
            assert np.allclose(z, axis, atol=1e-12), (i, z, axis)
            assert np.linalg.norm(np.cross(o - origin, axis)) < 1e-12, i
    with pytest.raises(UrdfError, match="q: 5 angles given; the chain from 'world' has 6 moving joints"):
        urdf_link_poses(path, np.zeros(5))


@pytest.mark.parametrize("source", ["ur5", "branching"])
def test_energies_from_the_file_alone_equal_the_derived_model(source, rng):
    """T = qd^T M qd / 2 and G = dV/dq, with T and V from the URDF's frames and inertials only; the
    branching arm has fixed joints (one turned by pi/4, after the last joint) and a link off the
    chain, all merged."""
    from irb140.simulate import kinetic_energy, potential_energy
    from irb140.urdf import bundled_urdf, urdf_energies
    if source == "ur5":
        text, tip = bundled_urdf("ur5"), None
    else:
        text, tip = urdf(link("base"), link("a", "2", "0.1 0 0.2", inertia=(0.02, 0.001, 0, 0.025, 0.002, 0.015)),
                         link("b", "1.5", "0 0.1 0.3", inertia=(0.01, 0, 0, 0.01, 0, 0.005)),
                         link("bracket", "0.5", "0.05 0 0", inertia=(0.001, 0, 0, 0.002, 0, 0.002)),
                         link("aside", "0.7", "0 0 0.1", inertia=(0.003, 0, 0, 0.003, 0, 0.001)),
                         link("c", "1", "0 0 0.1", inertia=(0.004, 0, 0, 0.004, 0, 0.002)),
                         joint("j1", "base", "a", xyz="0 0 0.3"), joint("j2", "a", "b", xyz="0.2 0 0.1", rpy="1.5707963268 0 0"),
                         joint("bolt", "b", "bracket", "fixed", xyz="0 0.4 0", rpy="0 0 -1.5707963268"),
                         joint("side", "b", "aside", xyz="0.1 0 0", axis="1 0 0"),
                         link("hand", "0.4", "0.02 0 0.03", inertia=(0.001, 0, 0, 0.0015, 0, 0.002)),
                         joint("j3", "bracket", "c", xyz="0.1 0 0", rpy="0 1.5707963268 0"),
                         joint("flange", "c", "hand", "fixed", xyz="0 0 0.2", rpy="0.785398163397 0 0"), name="branching"), "hand"
    robot = robot_from_urdf(text, tip=tip)
    numeric = derive(robot).numeric()
    V0 = urdf_energies(text, np.zeros(robot.dof), np.zeros(robot.dof), tip=tip)[1] - float(potential_energy(robot, np.zeros(robot.dof)))
    for _ in range(5):
        q, qd = rng.uniform(-3, 3, (2, robot.dof))
        T, V = urdf_energies(text, q, qd, tip=tip)
        assert abs(T - float(kinetic_energy(numeric, q, qd))) < 1e-12 * max(1.0, T)
        assert abs(V - float(potential_energy(robot, q)) - V0) < 1e-12 * max(1.0, abs(V))
        h = 1e-5
        dV = [(urdf_energies(text, q + h * e, qd, tip=tip)[1] - urdf_energies(text, q - h * e, qd, tip=tip)[1]) / (2 * h)
              for e in np.eye(robot.dof)]
        assert np.abs(np.array(dV) - numeric.G(q)).max() < 1e-7 * max(1.0, np.abs(numeric.G(q)).max())


def test_a_wrong_inertial_rewriting_is_caught_by_the_energies(rng):
    """The check can fail: a robot whose link 2 inertia is left in the URDF link's axes (not turned
    into its DH frame) gives a kinetic energy that the file does not."""
    from dataclasses import replace
    from irb140.simulate import kinetic_energy
    from irb140.urdf import bundled_urdf, urdf_energies
    path = bundled_urdf("ur5")
    robot = robot_from_urdf(path)
    _, links, _, _ = read_urdf(path)
    unturned = tuple(tuple(row) for row in links["upper_arm_link"].inertia.tolist())
    wrong = replace(robot, links=(robot.links[0], replace(robot.links[1], inertia=unturned), *robot.links[2:]))
    q, qd = rng.uniform(-3, 3, (2, 6))
    T = urdf_energies(path, q, qd)[0]
    assert abs(T - float(kinetic_energy(derive(robot).numeric(), q, qd))) < 1e-12 * T
    assert abs(T - float(kinetic_energy(derive(wrong).numeric(), q, qd))) > 1e-4 * T


def test_the_bundled_ur5_is_a_whole_package_with_its_meshes():
    from irb140.urdf import bundled_urdf, urdf_visual_parts
    path = bundled_urdf()
    assert (path.parent.parent / "package.xml").is_file() and (path.parent.parent / "LICENSE").is_file()
    meshes = [Path(size[0]) for _, _, kind, size, _, _ in urdf_visual_parts(path) if kind == "mesh"]
    assert len(meshes) == 7 and all(path.parent.parent in m.parents and m.suffix == ".stl" for m in meshes)
    with pytest.raises(ValueError, match="name: no bundled URDF 'ur6'; there are \\['iiwa14', 'ur5'\\]"):
        bundled_urdf("ur6")


LIMIT = '<limit lower="-3" upper="3" velocity="2" effort="50"/>'  # urdfdom (Pinocchio's parser) needs one
TILTED = urdf(link("base"), link("a", "2", "0.1 0 0.2", inertia=(0.02, 0.001, 0, 0.025, 0.002, 0.015)),
              link("b", "1.5", "0 0.1 0.3", rpy="0.2 0 0.1", inertia=(0.01, 0, 0, 0.012, 0, 0.005)),
              link("c", "1", "0.05 0 0.1", inertia=(0.004, 0, 0, 0.004, 0, 0.002)),
              link("d", "0.5", "0 0 0.05", inertia=(0.001, 0, 0, 0.001, 0, 0.0005)),
              joint("j1", "base", "a", xyz="0 0 0.3", extra=LIMIT),
              joint("j2", "a", "b", xyz="0.2 0 0.1", rpy="0.3 -0.2 0.5", axis="0 0.6 0.8", extra=LIMIT),
              joint("j3", "b", "c", xyz="0.25 0.05 0", rpy="1.5707963268 0 0.7", axis="1 0 0", extra=LIMIT),
              joint("j4", "c", "d", kind="prismatic", xyz="0 0 0.1", rpy="0 0.4 0", axis="0.3 0 1",
                    extra='<limit lower="0" upper="0.2" velocity="1" effort="100"/>'), name="tilted")
"""An arm whose frames turn by general angles (0.3 rad ...) about tilted axes (0 0.6 0.8), a slide
along a tilted axis among them, and an inertial turned by its own rpy."""


def test_frames_and_axes_at_general_angles_become_rotations_the_canonical_form_holds(rng):
    """DH angles with rational cosines and sines (2 atan(t)), within 1e-15 of the file's frames:
    the derived model has Lagrange = RNEA exactly and the file-only energies to rounding."""
    from irb140.lagrange import lagrange_model
    from irb140.robot import angle_cos_sin
    from irb140.simulate import kinetic_energy
    from irb140.urdf import urdf_energies, urdf_link_poses
    from irb140.kinematics import forward_kinematics
    robot = robot_from_urdf(TILTED)
    angles = [angle for link in robot.links for angle in (link.alpha, link.theta_offset)]
    assert any(angle.has(sp.atan) for angle in angles)
    for angle in angles:
        c, s = angle_cos_sin(angle)
        assert c.is_Rational and s.is_Rational and c**2 + s**2 == 1  # exactly a rotation
    model = derive(robot)
    assert differing_entries(model, lagrange_model(robot)) == []
    numeric = model.numeric()
    for _ in range(5):
        q, qd = rng.uniform(-1, 1, (2, 4))
        T, V = urdf_energies(TILTED, q, qd)
        assert abs(T - float(kinetic_energy(numeric, q, qd))) < 1e-13 * T
        h = 1e-6
        dV = [(urdf_energies(TILTED, q + h * e, qd)[1] - urdf_energies(TILTED, q - h * e, qd)[1]) / (2 * h)
              for e in np.eye(4)]
        assert np.abs(np.array(dV) - numeric.G(q)).max() < 1e-7
        # the DH z axes are the file's joint axes, the slide's included, to the construction's precision
        poses, frames = urdf_link_poses(TILTED, q), forward_kinematics(robot, q)
        _, _, joints, _ = read_urdf(TILTED)
        for i, joint in enumerate(j for j in joints if j.kind != "fixed"):
            axis = poses[joint.child][:3, :3] @ np.array(joint.axis, dtype=float)
            assert np.allclose(frames[i + 1][:3, 2], axis / np.linalg.norm(axis), atol=1e-14)


def test_a_robot_at_general_angles_survives_a_model_file_and_a_urdf_round_trip(tmp_path, rng):
    from irb140.cache import load_model, save_model
    robot = robot_from_urdf(TILTED)
    model = derive(robot)
    back = load_model(save_model(model, tmp_path / "tilted.json"))
    assert back.robot.links == robot.links and differing_entries(back, model) == []
    again = derive(robot_from_urdf(to_urdf(robot))).numeric()
    q, qd, qdd = rng.uniform(-1, 1, (3, 4, 30))
    assert np.abs(again.tau(q, qd, qdd) - model.numeric().tau(q, qd, qdd)).max() < 1e-12


def test_a_pi_over_4_twist_on_the_chain_is_a_rotation_the_canonical_form_holds():
    """An elbow turned by pi/4 (exact in the file) gives a twist whose cosine sqrt(2)/2 no rational
    holds: the float rewriting gives the rotation 2 atan(t) nearest it instead of refusing."""
    text = urdf(link("base"), link("a", "1", "0 0 0.1", inertia=(0.01, 0, 0, 0.01, 0, 0.01)),
                link("b", "1", "0.2 0 0", inertia=(0.01, 0, 0, 0.01, 0, 0.01)),
                joint("j1", "base", "a"), joint("j2", "a", "b", xyz="0 0 0.3", rpy="0.7853981633974483 0 0"))
    robot = robot_from_urdf(text)
    assert robot.links[1].alpha.has(sp.atan) and abs(float(robot.links[1].alpha) - math.pi / 4) < 1e-15
    assert derive(robot).G[0] == 0  # joint 1 is vertical


def test_a_urdf_arm_is_identified_and_simulated_like_the_irb140(rng):
    """The rest of the package on a robot read from a file: identification recovers the UR5's base
    parameters from noise-free torques (limits and speeds from its URDF), and a free swing of the
    TILTED arm (slide included) keeps its energy."""
    from irb140.identification import base_parameters, estimate, random_excitation, stacked_regressor, true_parameters
    from irb140.simulate import forward_dynamics, kinetic_energy, potential_energy
    from irb140.urdf import bundled_urdf
    ur5 = robot_from_urdf(bundled_urdf("ur5"))
    excitation = random_excitation(6, seed=4, limits=ur5.joint_limits, speed_limits=ur5.speed_limits)
    trajectory = excitation.sample(60)
    Y = stacked_regressor(ur5, trajectory)
    base = base_parameters(Y)
    torques = rnea(ur5, trajectory.q, trajectory.qd, trajectory.qdd)
    found = estimate(Y, base, torques)
    assert np.abs(found.values - base.mapping @ true_parameters(ur5)).max() < 1e-8 * np.abs(found.values).max()
    robot = robot_from_urdf(TILTED)
    numeric = derive(robot).numeric()
    q0, qd0 = np.array([0.3, -0.4, 0.8, 0.05]), np.array([1.0, -0.5, 0.8, 0.2])
    run = forward_dynamics(numeric, q0, qd0, 1.0)
    energy = kinetic_energy(numeric, run.q, run.qd) + potential_energy(robot, run.q)
    assert np.abs(energy - energy[0]).max() < 1e-7 * max(1.0, abs(energy[0]))


def test_a_visual_on_an_arm_at_general_angles_rides_where_the_file_puts_it():
    from irb140.kinematics import forward_kinematics
    from irb140.urdf import _placement, urdf_link_poses, urdf_visual_parts
    text = TILTED.replace('<link name="c">', '<link name="c"><visual><origin xyz="0.1 0 0" rpy="0 0.3 0"/>'
                                              '<geometry><box size="0.1 0.02 0.02"/></geometry></visual>')
    [(node, _, kind, size, placed, _)] = urdf_visual_parts(text)
    robot, q = robot_from_urdf(text), np.array([0.2, -0.3, 0.5, 0.05])
    drawn = forward_kinematics(robot, q)[node] @ placed
    written = urdf_link_poses(text, q)["c"] @ _placement((0.1, 0, 0, 0, 0.3, 0))
    assert (node, kind) == (3, "link") and np.abs(drawn - written).max() < 1e-14


def _cylinder_inertia(mass, radius, length):
    """A solid cylinder's inertia about its centre, axis z (textbook: m(3r^2 + h^2)/12, m r^2/2)."""
    side = mass * (3 * radius ** 2 + length ** 2) / 12
    return side, 0.0, 0.0, side, 0.0, mass * radius ** 2 / 2


def _with_inertia(text, name, inertia):
    """The URDF text with link ``name``'s <inertia> replaced by (ixx, iyy, izz), products 0."""
    start = text.index(f'<link name="{name}">')
    end = text.index("</link>", start)
    block = text[start:end]
    old = block[block.index("<inertia "):block.index("/>", block.index("<inertia ")) + 2]
    ixx, iyy, izz = inertia
    return text[:start] + block.replace(old, f'<inertia ixx="{ixx!r}" ixy="0.0" ixz="0.0" iyy="{iyy!r}" iyz="0.0" '
                                             f'izz="{izz!r}"/>') + text[end:]


def _stl_vertices_by_hand(path):
    """A binary STL's vertices (its 50-byte triangles: normal, three vertices, attribute)."""
    import struct
    data = path.read_bytes()
    (count,) = struct.unpack("<I", data[80:84])
    return np.array([struct.unpack("<9f", data[84 + 50 * k + 12:84 + 50 * k + 48]) for k in range(count)]).reshape(-1, 3)


WRISTS = ["wrist_1_link", "wrist_2_link", "wrist_3_link"]


def test_the_bundled_ur5_s_wrist_inertias_are_flagged_as_a_cylinder_of_radius_0_6_m():
    import warnings

    from irb140.plausibility import ImplausibleInertiaWarning
    from irb140.urdf import bundled_urdf, implausible_inertials, inertial_checks
    path = bundled_urdf("ur5")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot_from_urdf(path)
    flagged = [str(w.message) for w in caught if issubclass(w.category, ImplausibleInertiaWarning)]
    assert [message.split("'")[1] for message in flagged] == WRISTS
    assert all("radius of gyration" in message and "0.424 m" in message and "meshes reach" in message
               for message in flagged)
    found = implausible_inertials(path)
    assert [check.link for check in found] == WRISTS
    # the file's wrist inertias are a solid cylinder of radius 0.6 m, length 0.12 m: k = I_zz/m = r/sqrt(2)
    _, links, joints, _ = read_urdf(path)
    for check in found:
        assert check.radius_of_gyration == pytest.approx(0.6 / math.sqrt(2), rel=1e-9)
        assert [float(x) for x in np.diag(np.array(links[check.link].inertia.evalf().tolist(), dtype=float))] == \
            pytest.approx(np.array(_cylinder_inertia(float(links[check.link].mass), 0.6, 0.12))[[0, 3, 5]], rel=1e-6)
        assert check.reach < 0.15 and check.ratio > 3  # its mesh reaches 0.14 m at most from the centre of mass
    checks = inertial_checks(path)
    assert all(check.checked for check in checks)
    assert all(check.plausible for check in checks if check.link not in WRISTS)
    meshes = path.parent.parent / "meshes" / "ur5"
    for check in checks:  # the reach is the farthest vertex of the link's mesh, read here by hand
        centre = np.array([float(x) for x in links[check.link].com])
        vertices = _stl_vertices_by_hand(meshes / f"{check.link.removesuffix('_link').replace('_', '')}.stl")
        assert check.reach == pytest.approx(np.linalg.norm(vertices - centre, axis=1).max(), rel=1e-12)
    # joint origins are points on axes, not of the body: the shoulder carries joint 2 farther out than its mesh reaches
    (shoulder,) = [check for check in checks if check.link == "shoulder_link"]
    lift = next(j for j in joints if j.name == "shoulder_lift_joint")
    centre = np.array([float(x) for x in links["shoulder_link"].com])
    assert shoulder.reach < np.linalg.norm(np.array([float(x) for x in lift.xyz]) - centre)
    # with the radius ROS-Industrial's fix gave wrists 1 and 2 (0.06 m), and the same for wrist 3, nothing is flagged
    text = path.read_text()
    for name in WRISTS:
        ixx, _, _, iyy, _, izz = _cylinder_inertia(float(links[name].mass), 0.06, 0.12)
        text = _with_inertia(text, name, (ixx, iyy, izz))
    assert implausible_inertials(text, package_dirs=[path.parent.parent.parent]) == []
    assert all(check.checked for check in inertial_checks(text, package_dirs=[path.parent.parent.parent]))


def test_a_link_whose_meshes_are_not_found_is_not_checked_and_not_flagged():
    """The UR5's text without the folder of its meshes: nothing bounds the wrists' size, so the
    slip goes unflagged and every link is listed as not checked, naming the mesh; a drawing with
    one part missing bounds nothing either, while a complete drawing of the same link does."""
    import warnings

    from irb140.plausibility import ImplausibleInertiaWarning
    from irb140.urdf import bundled_urdf, implausible_inertials, inertial_checks
    text = bundled_urdf("ur5").read_text()
    checks = inertial_checks(text)
    assert [check.link for check in checks] == ["shoulder_link", "upper_arm_link", "forearm_link", *WRISTS]
    assert not any(check.checked for check in checks) and implausible_inertials(text) == []
    for check in checks:  # the reason names the link's own mesh
        mesh = f"{check.link.removesuffix('_link').replace('_', '')}.stl"
        assert check.geometry.startswith("not checked: ") and f"{mesh}' not found" in check.geometry, check.geometry
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot_from_urdf(text)
    assert not [w for w in caught if issubclass(w.category, ImplausibleInertiaWarning)]
    # a 0.1 m box and a mesh not found, drawn together; then the same box alone as the collision
    heavy = '<inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>'
    box = '<geometry><box size="0.1 0.1 0.1"/></geometry>'
    for collision, checked in (("", False), (f"<collision>{box}</collision>", True)):
        body = (f'<link name="body">{heavy}<visual>{box}</visual>'
                f'<visual><geometry><mesh filename="missing.stl"/></geometry></visual>{collision}</link>')
        (check,) = inertial_checks(urdf('<link name="base"/>', joint("j", "base", "body"), body))
        assert check.checked == checked and check.plausible != checked
        assert ("missing.stl" in check.geometry) != checked


def test_a_three_fold_slip_in_a_link_s_size_is_flagged_by_its_mesh():
    """The UR5's forearm with its radius of gyration tripled (its inertia times 9, a length off by 3)
    exceeds its mesh's reach; as the file writes it, it is well inside."""
    from irb140.urdf import bundled_urdf, implausible_inertials, inertial_checks
    path = bundled_urdf("ur5")
    _, links, _, _ = read_urdf(path)
    text = _with_inertia(path.read_text(), "forearm_link",
                         [9 * float(x) for x in np.diag(np.array(links["forearm_link"].inertia.evalf().tolist(), dtype=float))])
    folders = [path.parent.parent.parent]
    (before,) = [check for check in inertial_checks(path) if check.link == "forearm_link"]
    (after,) = [check for check in implausible_inertials(text, package_dirs=folders) if check.link == "forearm_link"]
    assert before.plausible and after.ratio == pytest.approx(3 * before.ratio, rel=1e-9)
    assert after.reach == before.reach and "meshes" in after.geometry


@pytest.mark.parametrize("kind", ["box", "cylinder", "sphere"])
def test_a_solid_body_is_never_flagged_and_ten_times_its_radius_is(kind, rng):
    """k <= R for any body within R of its centre of mass: a uniform solid drawn as its own shape
    passes, whatever its size, place and turn; the same shape with 100 times the inertia (a length
    off by 10) is flagged (k_max / R >= sqrt(2/9) for a solid box, cylinder or sphere: 10 times
    that is above 1)."""
    import warnings

    from irb140.plausibility import ImplausibleInertiaWarning
    from irb140.urdf import inertial_checks
    for _ in range(10):
        mass = float(rng.uniform(0.1, 20.0))
        size = [float(x) for x in rng.uniform(0.01, 0.5, 3)]
        if kind == "box":
            a, b, c = size
            moments = mass * np.array([b * b + c * c, a * a + c * c, a * a + b * b]) / 12
            geometry = f'<box size="{a!r} {b!r} {c!r}"/>'
        elif kind == "cylinder":
            ixx, _, _, _, _, izz = _cylinder_inertia(mass, size[0], size[1])
            moments = np.array([ixx, ixx, izz])
            geometry = f'<cylinder radius="{size[0]!r}" length="{size[1]!r}"/>'
        else:
            moments = np.full(3, 2 * mass * size[0] ** 2 / 5)
            geometry = f'<sphere radius="{size[0]!r}"/>'
        xyz = " ".join(repr(float(x)) for x in rng.uniform(-0.3, 0.3, 3))
        rpy = " ".join(repr(float(x)) for x in rng.uniform(-np.pi, np.pi, 3))
        for scale, plausible in ((1.0, True), (100.0, False)):
            ixx, iyy, izz = (float(x) for x in scale * moments)
            body = (f'<link name="body"><inertial><origin xyz="{xyz}" rpy="{rpy}"/><mass value="{mass!r}"/>'
                    f'<inertia ixx="{ixx!r}" ixy="0" ixz="0" iyy="{iyy!r}" iyz="0" izz="{izz!r}"/></inertial>'
                    f'<visual><origin xyz="{xyz}" rpy="{rpy}"/><geometry>{geometry}</geometry></visual></link>')
            text = urdf('<link name="base"/>', joint("j", "base", "body"), body)
            (check,) = inertial_checks(text)
            assert check.plausible == plausible and check.ratio_allowed == 1.0  # exact shapes: no tolerance
            if scale == 1.0:
                assert check.ratio <= 1.0 + 1e-12  # the theorem
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                robot_from_urdf(text)
            assert any(issubclass(w.category, ImplausibleInertiaWarning) and "'body'" in str(w.message)
                       and "shapes" in str(w.message) for w in caught) != plausible


def test_a_ring_at_its_shape_s_rim_passes_and_just_beyond_is_flagged_with_a_tolerance_for_meshes(tmp_path):
    """A thin hoop of radius r has k = r about its axis, the largest any body of that size can have.
    Drawn as a flat cylinder (exact) it passes, and 1 % beyond r is flagged; drawn as a mesh whose
    vertices lie on the rim (a 16-gon prism), the arcs between them bulge beyond the vertices, and
    up to MESH_TOLERANCE beyond is allowed."""
    from irb140.plausibility import MESH_TOLERANCE
    from irb140.urdf import inertial_checks
    r, n = 0.1, 16
    rim = [(r * math.cos(2 * math.pi * k / n), r * math.sin(2 * math.pi * k / n)) for k in range(n)]
    facets = "".join(f"facet normal 0 0 1\nouter loop\nvertex 0 0 {z}\nvertex {x0!r} {y0!r} {z}\n"
                     f"vertex {x1!r} {y1!r} {z}\nendloop\nendfacet\n"
                     for z in (-1e-4, 1e-4) for (x0, y0), (x1, y1) in zip(rim, rim[1:] + rim[:1]))
    (tmp_path / "hoop.stl").write_text(f"solid hoop\n{facets}endsolid hoop\n")
    shapes = {"cylinder": f'<cylinder radius="{r}" length="0.0002"/>', "mesh": '<mesh filename="hoop.stl"/>'}
    for kind, geometry in shapes.items():
        for stretch, plausible in ((1.0, True), (1.01, kind == "mesh"), (1 + 1.2 * MESH_TOLERANCE, False)):
            izz = (stretch * r) ** 2  # 1 kg
            body = (f'<link name="body"><inertial><mass value="1"/><inertia ixx="{izz / 2!r}" ixy="0" ixz="0" '
                    f'iyy="{izz / 2!r}" iyz="0" izz="{izz!r}"/></inertial><visual><geometry>{geometry}</geometry>'
                    f'</visual></link>')
            file = tmp_path / f"{kind}.urdf"
            file.write_text(urdf('<link name="base"/>', joint("j", "base", "body"), body))
            (check,) = inertial_checks(file)
            assert check.checked and check.plausible == plausible, (kind, stretch, check)


@pytest.mark.parametrize("make", [paper, datasheet, gazebo_irb140, planar_2link])
def test_arms_written_as_urdf_without_geometry_are_not_checked_and_not_flagged(make):
    """No geometry bounds a link's size, so none is judged (joint origins would judge the paper's
    wrist, whose joints nearly coincide, by a size it does not have)."""
    import warnings

    from irb140.plausibility import ImplausibleInertiaWarning
    from irb140.urdf import implausible_inertials, inertial_checks
    text = to_urdf(make())
    assert implausible_inertials(text) == []
    assert [check.geometry for check in inertial_checks(text)] == ["not checked: no geometry"] * make().dof
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot_from_urdf(text)
    assert not [w for w in caught if issubclass(w.category, ImplausibleInertiaWarning)]


def test_an_unknown_torque_goes_out_as_a_large_effort_marked_as_no_rating():
    """Gazebo reads effort="0" as "no torque allowed": a robot that states no torque limit is
    written with UNRATED_EFFORT and a comment, and reads back without torque limits; a stated one
    goes out as it is."""
    from defusedxml import ElementTree

    from irb140.urdf import UNRATED_EFFORT
    robot = datasheet()
    assert robot.effort_limits is None
    text = to_urdf(robot)
    efforts = [float(limit.get("effort")) for limit in ElementTree.fromstring(text).iter("limit")]
    assert len(efforts) == robot.dof and all(effort == UNRATED_EFFORT > 0 for effort in efforts)
    assert text.count("not a rating") == robot.dof
    back = robot_from_urdf(text)
    assert back.effort_limits is None and back.speed_limits == robot.speed_limits
    pendulum = robot_from_urdf(PENDULUM)  # effort="50" in the file
    written = to_urdf(pendulum)
    assert [float(limit.get("effort")) for limit in ElementTree.fromstring(written).iter("limit")] == [50.0]
    assert "not a rating" not in written


# --- hostile files, hostile robots: what is read, what is written, and the command line on both ------

def _package(tmp_path):
    """outer/secret.stl beside a ROS package outer/mypkg (package.xml, urdf/, meshes/arm.stl)."""
    package = tmp_path / "outer" / "mypkg"
    (package / "urdf").mkdir(parents=True)
    (package / "meshes").mkdir()
    (package / "meshes" / "arm.stl").write_text(STL)
    (package / "package.xml").write_text("<package><name>mypkg</name></package>")
    (tmp_path / "outer" / "secret.stl").write_text(STL)
    return package


def _refusal(call):
    with pytest.raises(UrdfError) as caught:
        call()
    return str(caught.value)


@pytest.mark.parametrize("name", ["package:///{outer}/secret.stl", "package://outer/secret.stl",
                                  "package://mypkg/../secret.stl", "package://../secret.stl", "../../secret.stl",
                                  "file://{outer}/secret.stl", "{outer}/secret.stl", "http://{outer}/secret.stl"])
def test_no_mesh_name_reads_a_file_outside_the_urdf_s_package_and_the_refusal_does_not_say_if_it_exists(tmp_path, name):
    """An empty package name (package:///...), a package named like a folder above the URDF that
    holds no package.xml, a .. out of the package, an absolute path or another scheme: each is
    refused, with the message it gets for a file that is not there."""
    from irb140.urdf import urdf_visual_parts
    package = _package(tmp_path)
    messages = []
    for stem in ("secret", "missing"):
        path = package / "urdf" / f"{stem}.urdf"
        path.write_text(meshed(name.format(outer=tmp_path / "outer").replace("secret", stem)))
        messages.append(_refusal(lambda: urdf_visual_parts(path)).replace(stem, "X"))
    assert messages[0] == messages[1] and "not found" in messages[0]
    # named by the caller, the same folder is read
    path = package / "urdf" / "secret.urdf"
    if name.startswith("package://outer/"):
        assert urdf_visual_parts(path, package_dirs=[tmp_path / "outer"])[0][3][0] == str(tmp_path / "outer" / "secret.stl")


@pytest.mark.parametrize("package_dirs", ["{tmp}", "/", b"/", "{path}", [""], ["{tmp}/nowhere"], [None]])
def test_package_dirs_must_be_a_list_of_folders(tmp_path, package_dirs):
    """One string was read as the folders of its characters, "/" among them, which let any absolute
    mesh name through; a Path was a TypeError; an empty name is the current folder."""
    from irb140.urdf import inertial_checks, urdf_visual_parts
    secret = tmp_path / "secret.stl"
    secret.write_text(STL)
    if isinstance(package_dirs, list):
        given = [item.format(tmp=tmp_path) if isinstance(item, str) else item for item in package_dirs]
    else:
        given = {"{tmp}": str(tmp_path), "{path}": tmp_path}.get(package_dirs, package_dirs)
    for call in (urdf_visual_parts, inertial_checks):
        assert re.match(r"package_dirs(\[0\])?: ", _refusal(lambda: call(meshed(str(secret)), package_dirs=given)))


@pytest.mark.parametrize("name, field", [("tab\there", "robot name"), ("two\nlines", "robot name"), ("bell\x07", "robot name"),
                                         ("", "robot name: empty"), ("del\x7f", "robot name")])
def test_to_urdf_refuses_a_name_it_would_not_read_back_unchanged(name, field):
    from dataclasses import replace
    assert field in _refusal(lambda: to_urdf(replace(planar_2link(), name=name)))


LAMP = (1, "lamp", "link", 0.05, np.eye(4))


@pytest.mark.parametrize("part, message", [
    ((9, *LAMP[1:]), r"parts\[0\] \(lamp\): frame 9 is not a frame of the robot \(0..2\)"),
    ((-1, *LAMP[1:]), r"frame -1 is not a frame"),
    ((1, "lamp", "link", float("nan"), np.eye(4)), r"parts\[0\] \(lamp\) size: nan is not a finite number"),
    ((1, "lamp", "link", (0.1, float("inf"), 0.1), np.eye(4)), r"size\[1\]: inf is not a finite number"),
    ((1, "lamp", "link", (0.1, -0.2), np.eye(4)), r"size\[1\]: -0.2 must be positive"),
    ((1, "lamp", "link", 0.05, 2 * np.eye(4)), r"not a rigid motion"),
    ((1, "lamp", "link", 0.05, np.diag([1.0, 1.0, 1.0, float("nan")])), r"finite 4x4"),
    ((1, "la\nmp", "link", 0.05, np.eye(4)), r"parts\[0\] name: .* control character"),
    ((1, "lamp", "mesh", ("arm\x00.stl", (1, 1, 1)), np.eye(4)), r"mesh file name"),
    ((1, "lamp", "mesh", ("arm.stl", (1, float("nan"), 1)), np.eye(4)), r"mesh scale\[1\]: nan"),
    ((1, "lamp"), r"parts\[0\]: expected \(frame, name, kind, size, transform\)"),
])
def test_to_urdf_refuses_a_part_it_cannot_write_instead_of_dropping_it_or_writing_nan(part, message):
    with pytest.raises(UrdfError, match=message):
        to_urdf(planar_2link(), parts=[part])


HOSTILE_NAMES = ["a--b", 'x--> <!DOCTYPE robot [<!ENTITY e SYSTEM "file:///etc/passwd">]><robot name="&e;">',
                 "quote \" apostrophe ' <tag> & ampersand", "Bras à ressort, 机器人 🤖", "-", "ends with -"]


@pytest.mark.parametrize("name", HOSTILE_NAMES)
def test_any_name_goes_out_as_data_well_formed_and_comes_back_unchanged(tmp_path, name):
    """A robot name or mesh file name is an attribute ElementTree escapes, never markup: the file
    is well-formed for a strict parser, holds no DOCTYPE or entity, and reads back with the same
    names (the file ASCII: other characters as references)."""
    from dataclasses import replace
    from xml.etree import ElementTree
    from irb140.urdf import urdf_visual_parts
    (tmp_path / "meshes").mkdir()
    mesh = f'{name.replace("/", "|")}.stl'
    (tmp_path / "meshes" / mesh).write_text(STL)
    robot = replace(planar_2link(), name=name)
    path = tmp_path / "arm.urdf"
    text = to_urdf(robot, path, parts=[(1, name, "mesh", (f"meshes/{mesh}", (1.0, 1.0, 1.0)), np.eye(4))])
    assert text.isascii() and path.read_bytes() == text.encode("ascii")
    root = ElementTree.fromstring(text)  # the standard library's parser: any stray markup is an error
    assert "<!DOCTYPE" not in text and "<!ENTITY" not in text and "&e;" not in text.replace("&amp;e;", "")
    assert root.get("name") == name and [v.get("name") for v in root.iter("visual")] == [name]
    assert read_urdf(path)[0] == name and robot_from_urdf(path).name == name
    [(_, _, kind, (found, _), _, _)] = urdf_visual_parts(path)
    assert kind == "mesh" and Path(found) == tmp_path / "meshes" / mesh


def test_two_joints_of_one_name_are_refused():
    """Read before, the fixed joint's 3 kg were lost and the fixed joint turned by q."""
    text = urdf(link("base"), joint("j1", "base", "a", xyz="0 0 0.3"), link("a", "1", xyz="0.1 0 0"),
                joint("j1", "a", "tool", kind="fixed", xyz="0.5 0 0"), link("tool", "3"))
    with pytest.raises(UrdfError, match=r"joint 'j1' is defined twice \(from 'base' to 'a' and from 'a' to 'tool'\)"):
        robot_from_urdf(text)
    assert robot_from_urdf(text.replace('joint name="j1" type="fixed"', 'joint name="weld" type="fixed"')).links[0].mass == 4


@pytest.mark.parametrize("limit, message", [
    ('<limit lower="1" upper="-1" velocity="2" effort="50"/>', r"joint 'j1' limit: lower 1 is above upper -1"),
    ('<limit lower="-1" upper="1" velocity="-2" effort="50"/>', r"joint 'j1' limit velocity: -2 is negative"),
    ('<limit lower="-1" upper="1" velocity="2" effort="-50"/>', r"joint 'j1' limit effort: -50 is negative"),
])
def test_a_limit_that_cannot_be_is_refused_not_read_as_no_limit(limit, message):
    text = urdf(link("base"), joint("j1", "base", "a", extra=limit), link("a", "1", xyz="0.1 0 0"))
    with pytest.raises(UrdfError, match=message):
        robot_from_urdf(text)
    sane = robot_from_urdf(text.replace("-", ""))  # the same magnitudes, in order
    assert sane.dof == 1


@pytest.mark.parametrize("where, field", [("com", r"link 'a' inertial origin xyz\[0\]"),
                                          ("joint", r"joint 'j1' origin xyz\[0\]"),
                                          ("visual", r"link 'a' visual 1 origin xyz\[0\]")])
def test_a_length_beyond_a_thousand_km_is_refused_with_the_reason(where, field):
    """1e200 m was accepted and the RNEA then returned inf; 1e5 m (generous) is still read."""
    visual = '<visual><origin xyz="{x} 0 0"/><geometry><sphere radius="0.1"/></geometry></visual>'
    for x, refused in (("1e200", True), ("-2e6", True), ("1e5", False)):
        text = urdf(link("base"), joint("j1", "base", "a", xyz=f"{x} 0 0" if where == "joint" else "0 0 0.1"),
                    link("a", "1", xyz=f"{x} 0 0" if where == "com" else "0.1 0 0"))
        if where == "visual":
            text = text.replace("</link></robot>", visual.format(x=x) + "</link></robot>")
        if refused:
            with pytest.raises(UrdfError, match=field + r": .* m is beyond 1e\+06 m, which no robot reaches"):
                robot_from_urdf(text)
        else:
            assert robot_from_urdf(text).dof == 1


@pytest.mark.parametrize("text", ["pi", "3.14159/2", "1/2", "\u0660.\u0665", "０.５", "0.5\u00a0", "\u00a00.5", "nan",
                                  "inf", "-Infinity", "0x1p-1", "1,5", "1_0", "5e", "e5", "+-1", "0.5kg", "", " "])
def test_numbers_urdfdom_does_not_read_are_refused_with_the_field_named(text):
    """urdfdom (Pinocchio's and ROS's parser) reads C decimals in ASCII digits: pi, a fraction,
    Arabic-Indic or full-width digits or a no-break space are no numbers to it (it drops the
    inertial), so they are none here either."""
    for field, file in ((r"link 'a' inertial mass", urdf(link("base"), joint("j1", "base", "a"), link("a", text))),
                        (r"joint 'j1' origin rpy\[0\]", urdf(link("base"), joint("j1", "base", "a", rpy=f"{text} 0 0"),
                                                            link("a", "1", xyz="0.1 0 0"))),
                        (r"joint 'j1' limit upper", urdf(link("base"), joint("j1", "base", "a", extra=f'<limit lower="0" '
                                                         f'upper="{text}" velocity="1" effort="1"/>'), link("a", "1")))):
        if not text.strip() and "rpy" in field:
            continue  # an empty or blank list attribute has no third number: refused as "expected 3 numbers"
        with pytest.raises(UrdfError, match=field):
            robot_from_urdf(file)


@pytest.mark.parametrize("text, value", [("0.5", sp.Rational(1, 2)), ("1.", 1), (".5", sp.Rational(1, 2)),
                                         ("+5e-1", sp.Rational(1, 2)), ("5E-1", sp.Rational(1, 2)),
                                         (" \t0.5\n ", sp.Rational(1, 2)), ("-0", 0), ("007", 7)])
def test_numbers_urdfdom_reads_are_read_exactly(text, value):
    name, links, joints, _ = read_urdf(urdf(link("base"), joint("j1", "base", "a"), link("a", text)))
    assert links["a"].mass == value


def test_a_file_is_read_in_the_encoding_its_declaration_names_or_refused(tmp_path):
    """A Latin-1 name became U+FFFD; now a declared Latin-1 file is read as Latin-1, and one that
    declares nothing must be UTF-8."""
    name = "Bras à ressort"
    declared, bare = tmp_path / "declared.urdf", tmp_path / "bare.urdf"
    body = urdf(link("base"), joint("j1", "base", "a"), link("a", "1", xyz="0.1 0 0"), name=name)
    declared.write_bytes(b'<?xml version="1.0" encoding="ISO-8859-1"?>\n' + body.encode("latin-1"))
    bare.write_bytes(body.encode("latin-1"))
    assert read_urdf(declared)[0] == name and robot_from_urdf(declared).name == name
    with pytest.raises(UrdfError, match=r"bare.urdf: not UTF-8 \(byte 0xe0 at offset 18\) and its XML declaration names "
                                        "no other encoding"):
        read_urdf(bare)
    utf8 = tmp_path / "utf8.urdf"
    utf8.write_bytes(body.encode("utf-8"))
    assert read_urdf(utf8)[0] == name
    wrong = tmp_path / "wrong.urdf"  # declared UTF-8, written in Latin-1
    wrong.write_bytes(b'<?xml version="1.0" encoding="UTF-8"?>\n' + body.encode("latin-1"))
    with pytest.raises(UrdfError, match="not valid in the encoding its XML declaration names"):
        read_urdf(wrong)


@pytest.mark.parametrize("call, field", [
    (lambda f: f(PENDULUM, [np.nan], [0.0]), r"q\[0\]: nan is not a finite number"),
    (lambda f: f(PENDULUM, [0.0], [np.inf]), r"qd\[0\]: inf is not a finite number"),
    (lambda f: f(PENDULUM, [0.0], [1.0], gravity=[0, 0, np.nan]), r"gravity\[2\]: nan is not a finite number"),
    (lambda f: f(PENDULUM, [0.0], [1.0], gravity=[0, -np.inf, 0]), r"gravity\[1\]: -inf"),
    (lambda f: f(PENDULUM, [0.0], [1.0], gravity=[0, 9.81]), r"gravity: 2 components given; give 3"),
    (lambda f: f(PENDULUM, [1 + 2j], [1.0]), r"q: expected real numbers"),
])
def test_energies_and_poses_refuse_numbers_that_are_not_finite(call, field):
    from irb140.urdf import urdf_energies, urdf_link_poses
    with pytest.raises(UrdfError, match=field):
        call(urdf_energies)
    if "gravity" not in field:
        with pytest.raises(UrdfError, match=field.replace("qd", "q")):
            call(lambda source, q, qd, **_: urdf_link_poses(source, q if "qd" not in field else qd))


LONG_LIMIT = '<limit lower="-1" upper="1" velocity="1" effort="1"/>'


def _chain_urdf(moving, fixed=0):
    """A chain of ``fixed`` fixed joints, then ``moving`` revolute ones."""
    parts = [link("l0")]
    for k in range(fixed):
        parts += [joint(f"f{k}", f"l{k}", f"l{k + 1}", kind="fixed", xyz="0 0 0.001"), link(f"l{k + 1}")]
    for k in range(fixed, fixed + moving):
        parts += [joint(f"j{k}", f"l{k}", f"l{k + 1}", xyz="0 0 0.1", rpy="1.5707963268 0 0", extra=LONG_LIMIT),
                  link(f"l{k + 1}", "1", xyz="0.05 0 0", inertia=(0.01, 0, 0, 0.01, 0, 0.01))]
    return urdf(*parts, name="long")


def _cli(tmp_path, text, *options):
    import subprocess
    import sys
    (tmp_path / "arm.urdf").write_text(text)
    return subprocess.run([sys.executable, "-m", "irb140", "derive", "--urdf", "arm.urdf", *options], cwd=tmp_path,
                          capture_output=True, text=True, timeout=60)  # a hang fails the test, it does not hold it


CYCLE = urdf(link("X"), link("a", "1", xyz="0.1 0 0"), link("b", "1", xyz="0.1 0 0"),
             joint("j1", "a", "b", extra=LONG_LIMIT), joint("j2", "b", "a", extra=LONG_LIMIT))


@pytest.mark.parametrize("text, options, code, message", [
    (CYCLE, ("--base", "a"), 2, r"joints 'j2' -> 'j1' form a cycle \(link 'b' hangs below itself\)"),
    (CYCLE, (), 2, r"form a cycle"),
    (_chain_urdf(1, fixed=600), (), 0, r"long: 1 joints"),
    (urdf(link("base"), joint("j1", "base", "a", axis="1e-300 1e-300 1e-300"), link("a", "1", xyz="0.1 0 0")), (), 2,
     r"joint 'j1' axis: its length 1.73e-300 is outside \[1e-09, 1e\+06\]"),
    (_chain_urdf(600), (), 2, r"a 'canonical' derivation of 600 joints is estimated at about more years than a double "
                              r"counts .*use fewer joints"),
])
def test_the_cli_answers_a_cycle_a_deep_tree_a_tiny_axis_and_a_huge_chain_at_once(tmp_path, text, options, code, message):
    """A cycle hung past 60 s, 600 fixed joints were a RecursionError, an axis of 1e-300 a
    TypeError, a 600-joint chain (3.3^600 > 1e308) an OverflowError from the time estimate: now each is one line
    (or the derivation) within the timeout, no traceback."""
    result = _cli(tmp_path, text, *options)
    output = result.stdout + result.stderr
    assert result.returncode == code and re.search(message, output) and "Traceback" not in output, output


INTERRUPT_DURING_IMPORT = """
import builtins, runpy, sys
real = builtins.__import__
def interrupted(name, *args, **kwargs):
    if name == "urdf" or name.endswith(".urdf"):  # the package half loaded, as a Ctrl-C in its first second finds it
        raise KeyboardInterrupt
    return real(name, *args, **kwargs)
builtins.__import__ = interrupted
sys.argv = ["irb140", "derive", "--model", "paper"]
runpy.run_module("irb140", run_name="__main__", alter_sys=True)
"""


def test_ctrl_c_ends_the_cli_with_interrupted_and_130_whenever_it_comes(tmp_path):
    """While the package loads (a traceback before), and while a long URDF is read."""
    import signal
    import subprocess
    import sys
    import time
    result = subprocess.run([sys.executable, "-c", INTERRUPT_DURING_IMPORT], capture_output=True, text=True, timeout=60)
    assert (result.returncode, result.stderr) == (130, "interrupted\n"), result.stderr
    (tmp_path / "arm.urdf").write_text(_chain_urdf(999))  # seconds of reading, then refused as too long to derive
    process = subprocess.Popen([sys.executable, "-m", "irb140", "derive", "--urdf", "arm.urdf"], cwd=tmp_path,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(1.0)
    if process.poll() is not None:
        pytest.skip("the command ended before the signal could reach it")
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert (process.returncode, stderr) == (130, "interrupted\n"), stderr


# --- traps on the URDF path (files no one here wrote) -------------------------------------------------

def _energies_match(text, robot, rng, base=None, gravity=None, states=3, snap_angles=True):
    """T = qd^T M qd / 2 and G = dV/dq of the derived model against the file's own frames (urdf_energies)."""
    from irb140.simulate import kinetic_energy
    from irb140.urdf import urdf_energies
    numeric = derive(robot).numeric()
    for _ in range(states):
        q, qd = rng.uniform(-2, 2, (2, robot.dof))
        T, _ = urdf_energies(text, q, qd, base=base, gravity=gravity, snap_angles=snap_angles)
        assert abs(T - float(kinetic_energy(numeric, q, qd))) < 1e-12 * max(1.0, T)
        h = 1e-6
        dV = [(urdf_energies(text, q + h * e, qd, base=base, gravity=gravity, snap_angles=snap_angles)[1]
               - urdf_energies(text, q - h * e, qd, base=base, gravity=gravity, snap_angles=snap_angles)[1]) / (2 * h)
              for e in np.eye(robot.dof)]
        assert np.abs(np.array(dV) - numeric.G(q)).max() < 1e-7 * max(1.0, np.abs(numeric.G(q)).max())


DIAGONAL = urdf(link("base"), joint("shoulder", "base", "upper", xyz="0 0 0.3", axis="1 0 0"),
                link("upper", "2", xyz="0 0.1 0.1", inertia=(0.02, 0, 0, 0.01, 0, 0.01)),
                joint("elbow", "upper", "fore", xyz="0 0.2 0.2", axis="1 0 0"),
                link("fore", "1", xyz="0 0.15 0", inertia=(0.01, 0, 0, 0.005, 0, 0.005)), name="diagonal")
"""Two parallel axes, the elbow forward and up of the shoulder: the DH length between them is sqrt(2)/5."""


def test_an_irrational_dh_length_is_rewritten_in_floats_with_a_warning_naming_it(rng):
    """Canonical and readable derivations of an arm whose DH length is sqrt(2)/5 (refused by the
    canonical form today, with a message about twists): the length is the rational of its double,
    said in a warning that names the joints and the length, and the model is the file's."""
    with pytest.warns(UserWarning, match=r"DH length a between joints 'shoulder' and 'elbow' is sqrt\(2\)/5 = "
                                         r"0\.282842712474619 m"):
        robot = robot_from_urdf(DIAGONAL)
    assert all(value.is_Rational for l in robot.links for value in (l.a, l.d, *robot.gravity))
    assert abs(float(robot.links[1].a) - math.sqrt(2) / 5) < 1e-15
    assert derive(robot, "readable").G.shape == (2, 1)
    _energies_match(DIAGONAL, robot, rng)


def test_derive_names_an_irrational_length_instead_of_blaming_the_twists():
    rows = [[0, 0, 0, 0], [sp.sqrt(2) / 5, 0, 0, 0]]
    robot = robot_from_rows("diagonal by hand", rows, [1, 1], [[0, 0, 0]] * 2, [[0.01, 0.01, 0.01]] * 2,
                            convention="modified")
    with pytest.raises(ValueError, match=r"link 2 a: sqrt\(2\)/5 is irrational; the 'canonical' level .*rational"):
        derive(robot)
    assert derive(robot, "none").M.shape == (2, 2)


def _finger(name, parent, child, mimic=False):
    return joint(name, parent, child, kind="prismatic", axis="0 1 0" if not mimic else "0 -1 0",
                 extra='<limit lower="0" upper="0.04" velocity="0.2" effort="20"/>'
                       + ('<mimic joint="finger1" multiplier="1"/>' if mimic else ""))


HANDED = urdf(link("base"), joint("j1", "base", "a", xyz="0 0 0.3", extra=LIMIT), link("a", "2", xyz="0 0 0.1", inertia=(0.01, 0, 0, 0.01, 0, 0.01)),
              joint("j2", "a", "b", xyz="0 0 0.2", rpy="1.5707963267948966 0 0", extra=LIMIT),
              link("b", "1.5", xyz="0.2 0 0", inertia=(0.01, 0, 0, 0.02, 0, 0.02)),
              joint("wrist", "b", "hand", kind="fixed", xyz="0.4 0 0", axis="0 0 0"),
              link("hand", "0.6", xyz="0.03 0 0", inertia=(0.001, 0, 0, 0.001, 0, 0.001)),
              _finger("finger1", "hand", "left"), link("left", "0.1", xyz="0.05 0.01 0", inertia=(1e-5, 0, 0, 1e-5, 0, 1e-5)),
              _finger("finger2", "hand", "right", mimic=True),
              link("right", "0.1", xyz="0.05 -0.01 0", inertia=(1e-5, 0, 0, 1e-5, 0, 1e-5)), name="handed")
"""An arm whose hand has two fingers, the second a mimic of the first (pybullet's Panda), and a
fixed wrist joint with the axis 0 0 0 (pybullet's Panda has one)."""


def test_a_mimic_finger_ends_the_default_chain_before_the_hand_and_the_warning_names_what_is_held():
    with pytest.warns(UserWarning) as caught:
        robot = robot_from_urdf(HANDED)
    assert robot.dof == 2  # not 3: one finger moving and its mimic twin frozen
    held = [str(w.message) for w in caught if "held at zero" in str(w.message)]
    assert len(held) == 1 and "'finger1' (prismatic), 'finger2' (mimic)" in held[0]
    assert "default tip stops before joints the model cannot represent" in held[0]
    assert "the 0.2 kg of the 2 link(s) beyond them" in held[0] and "body 2 (joint 'j2')" in held[0]
    assert robot.links[1].mass == sp.Rational(23, 10)  # the hand and both fingers ride on link 2


def test_mass_beyond_an_early_tip_is_lumped_into_the_last_body_with_a_warning():
    text = urdf(link("base"), joint("j1", "base", "a"), link("a", "1", xyz="1 0 0"),
                joint("j2", "a", "b", xyz="1 0 0"), link("b", "1", xyz="0.5 0 0"),
                joint("j3", "b", "c", xyz="0.5 0 0", axis="1 0 0"), link("c", "2.5"))
    with pytest.warns(UserWarning, match=r"joint 'j3' \(revolute\) is off the chain from 'base' to 'b' and held at "
                                         r"zero; the 2\.5 kg of the 1 link\(s\) beyond them is lumped into body 2 "
                                         r"\(joint 'j2'\), as Pinocchio's buildReducedModel does"):
        robot = robot_from_urdf(text, tip="b")
    assert robot.links[1].mass == sp.Rational(7, 2)


def test_a_fixed_joint_s_axis_of_zeros_is_never_used_by_the_file_s_poses_and_energies(rng):
    from irb140.urdf import urdf_energies, urdf_link_poses
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # the held fingers, said above
        robot = robot_from_urdf(HANDED)
    poses = urdf_link_poses(HANDED, [0.3, -0.4])
    assert all(np.isfinite(pose).all() for pose in poses.values())
    np.testing.assert_allclose(poses["hand"], poses["b"] @ np.array([[1, 0, 0, 0.4], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]))
    assert np.isfinite(urdf_energies(HANDED, [0.3, -0.4], [1.0, 2.0])).all()
    _energies_match(HANDED, robot, rng)


SLOPPY = urdf(link("base"), joint("j1", "base", "a", xyz="0 0 0.3", extra=LIMIT), link("a", "2", xyz="0 0.02 0.1", inertia=(0.02, 0, 0, 0.02, 0, 0.01)),
              joint("j2", "a", "b", xyz="0 0.1 0.2", rpy="1.57 0 0", extra=LIMIT),
              link("b", "1.5", xyz="0.2 0 0.01", rpy="0 0 3.14", inertia=(0.01, 0, 0, 0.03, 0, 0.03)),
              joint("j3", "b", "c", xyz="0.4 0 0", rpy="0 0 1.5708", extra=LIMIT), link("c", "1", xyz="0.1 0.01 0", inertia=(0.005, 0, 0, 0.01, 0, 0.01)),
              joint("j4", "c", "d", xyz="0.3 0 0", rpy="-1.57 0 0", extra=LIMIT), link("d", "0.5", xyz="0 0 0.05", inertia=(0.002, 0, 0, 0.002, 0, 0.001)),
              name="sloppy")
"""An arm whose author wrote pi/2 as 1.57 and 1.5708 and pi as 3.14 (files no one here wrote do)."""


def test_snapped_angles_are_said_and_recorded_and_snap_angles_false_reads_the_file_as_written(rng):
    with pytest.warns(UserWarning, match=r"joint 'j2' origin rpy\[0\] 1\.57 as pi/2 \(by \+7\.96e-04 rad\)"):
        snapped = robot_from_urdf(SLOPPY)
    record = {angle.field: (angle.written, angle.value, angle.amount) for angle in snapped.snapped_angles}
    assert set(record) == {"joint 'j2' origin rpy[0]", "link 'b' inertial origin rpy[2]", "joint 'j3' origin rpy[2]",
                           "joint 'j4' origin rpy[0]"}
    assert record["link 'b' inertial origin rpy[2]"][:2] == ("3.14", "pi")
    assert record["joint 'j3' origin rpy[2]"][2] == pytest.approx(math.pi / 2 - 1.5708, rel=1e-9)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)  # nothing to say: every angle as written
        literal = robot_from_urdf(SLOPPY, snap_angles=False)
    assert literal.snapped_angles == ()
    assert float(literal.links[1].alpha) == pytest.approx(1.57, abs=1e-15)
    _energies_match(SLOPPY, literal, rng, snap_angles=False)  # the file's own frames, as written: the same model
    _energies_match(SLOPPY, snapped, rng)  # and snapped: the same snapped model
    # the two differ by what the snap moved: about 1e-3 of the torques
    q, qd, qdd = rng.uniform(-1, 1, (3, 4))
    difference = np.abs(rnea(snapped, q, qd, qdd) - rnea(literal, q, qd, qdd)).max()
    assert 1e-5 < difference / np.abs(rnea(literal, q, qd, qdd)).max() < 1e-2


TILTED_MOUNT = urdf(link("world"), joint("mount", "world", "plate", kind="fixed", xyz="0.5 0 1", rpy="0.3 -0.5 0.2"),
                    link("plate", "3", xyz="0 0 0.02", inertia=(0.01, 0, 0, 0.01, 0, 0.02)),
                    joint("j1", "plate", "a", xyz="0 0 0.1", extra=LIMIT), link("a", "2", xyz="0.05 0 0.1", inertia=(0.02, 0, 0, 0.02, 0, 0.01)),
                    joint("j2", "a", "b", xyz="0 0 0.2", rpy="1.5707963267948966 0 0", extra=LIMIT),
                    link("b", "1.5", xyz="0.2 0 0", inertia=(0.01, 0, 0, 0.03, 0, 0.03)),
                    joint("j3", "b", "c", xyz="0.4 0 0", extra=LIMIT), link("c", "1", xyz="0.15 0 0", inertia=(0.005, 0, 0, 0.01, 0, 0.01)),
                    name="tilted mount")
"""An arm on a plate tilted by (0.3, -0.5, 0.2) rad in the world: its base is not the root."""


def test_gravity_of_a_base_that_is_not_the_root_is_the_world_s_minus_z_through_the_mount(rng):
    from irb140.urdf import urdf_link_poses
    with pytest.warns(UserWarning, match=r"gravity is the world's 0 0 -9\.81 \(link 'world'\) turned through joints "
                                         r"'mount' above base 'plate'"):
        robot = robot_from_urdf(TILTED_MOUNT, base="plate")
    plate = urdf_link_poses(TILTED_MOUNT, [0, 0, 0], base="world")["plate"]
    expected = plate[:3, :3].T @ [0, 0, -9.81]  # the world's down in the plate's axes
    frame0 = np.eye(3)  # joint 1's axis is the plate's z: frame 0 is the plate's frame
    np.testing.assert_allclose(np.array(robot.gravity, dtype=float), frame0.T @ expected, rtol=0, atol=1e-14)
    _energies_match(TILTED_MOUNT, robot, rng, base="plate")  # the file's energies take the same default
    # the same arm with the whole tree from the world: the same G
    whole = robot_from_urdf(TILTED_MOUNT, base="world")
    q = rng.uniform(-2, 2, 3)
    zero = np.zeros(3)
    np.testing.assert_allclose(rnea(robot, q, zero, zero), rnea(whole, q, zero, zero), rtol=1e-12, atol=1e-12)


def test_a_written_file_is_level_for_a_reader_that_takes_minus_z_as_down(rng):
    """to_urdf's world link turns frame 0 so that the world's -z is the robot's gravity: read without
    the package's own <irb140 gravity> element (as every other reader reads it), the planar arm
    (gravity along -y of frame 0) and the IRB 140 have the same G; no joint is written effort 0."""
    for robot in (planar_2link(), datasheet(), panda()):
        text = to_urdf(robot)
        assert 'effort="0"' not in text and '<link name="world"/>' in text
        foreign = re.sub(r"<irb140 [^>]*/>", "", text)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # the planar arm's tilted gravity, said in a warning
            back = robot_from_urdf(foreign, base="base", physical=False)
        np.testing.assert_allclose(np.array(back.gravity, dtype=float), np.array(robot.gravity, dtype=float), atol=1e-14)
        assert robot_from_urdf(text, physical=False).gravity == robot.gravity  # the exact vector, from the element


def test_files_pinocchio_reads_are_read_blank_lines_before_the_declaration_and_undeclared_prefixes(tmp_path):
    body = urdf(link("base"), joint("j1", "base", "a", xyz="0 0 0.3", extra=LIMIT),
                link("a", "2", xyz="0 0 0.1", inertia=(0.01, 0, 0, 0.01, 0, 0.01)))
    prefixed = body.replace('<link name="a">', '<link name="a" drake:acceleration="1"><drake:visual_material x="1"/>')
    namespaced = body.replace('<robot name="arm">', '<robot name="arm" xmlns="http://www.ros.org" xmlns:xacro="http://ros.org/xacro">')
    for text in ("\n\n" + '<?xml version="1.0"?>\n' + body, prefixed, namespaced):
        assert robot_from_urdf(text).links[0].mass == 2
        path = tmp_path / "arm.urdf"
        path.write_text(text)
        assert robot_from_urdf(path).links[0].mass == 2
    with pytest.raises(UrdfError, match=r"joint 'j1' origin xyz\[2\]: '\$\{l\}' is an unexpanded xacro expression.*xacro"):
        robot_from_urdf(body.replace('xyz="0 0 0.3"', 'xyz="0 0 ${l}"'))
    with pytest.raises(UrdfError, match=r"<xacro:property> is a xacro element.*expand it"):
        robot_from_urdf(body.replace("<robot name=\"arm\">", "<robot name=\"arm\"><xacro:property name=\"l\" value=\"1\"/>"))
    with pytest.raises(UrdfError, match="refused .*a URDF needs no DTD or entities"):  # still
        robot_from_urdf("\n" + PLANTED + body)


def test_lengths_from_the_file_s_decimals_keep_them_through_a_float_rewriting():
    """Frames at general angles (0.3 rad) are rewritten in floats; numbers that are the file's
    decimals come back as those decimals, not as 7750000000000001/100000000000000000."""
    text = urdf(link("base"), joint("j1", "base", "a", xyz="0 0 0.3123", rpy="0 0 0.3"),
                link("a", "2", xyz="0.0775 0.0123 0.1", inertia=(0.0112, 0, 0, 0.0213, 0, 0.0311)),
                joint("j2", "a", "b", xyz="0.0775 0 0.0123", rpy="0.3 0 0", axis="0 1 0"),
                link("b", "1", xyz="0.1234 0 0.0775", inertia=(0.01, 0, 0, 0.02, 0, 0.02)),
                joint("j3", "b", "c", xyz="0.3 0 0.0775", axis="0 1 0"), link("c", "1", xyz="0.0775 0 0"))
    robot = robot_from_urdf(text)
    first, second = robot.links[:2]
    assert first.d == sp.Rational("0.3246") and second.a == sp.Rational("0.0775")  # d: 0.3123 + 0.0123
    assert first.com == tuple(map(sp.Rational, ("0.0775", "0.0123", "0.0877")))  # 0.1 - 0.0123
    assert [first.inertia[k][k] for k in range(3)] == list(map(sp.Rational, ("0.0112", "0.0213", "0.0311")))
    assert second.inertia[2][2] == sp.Rational("0.02")
