"""Robots no one here wrote: the arms of `example-robot-data` read from their URDFs, derived in
canonical form and checked against Pinocchio's own parse of the same files (both test-only
oracles, installed by `make test` from requirements-oracles.txt); and every catalogue robot
written as URDF, read by Pinocchio."""

import importlib.metadata
from xml.etree import ElementTree

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio", reason="Pinocchio (requirements-oracles.txt) is not installed")

from irb140.arms import datasheet, gazebo_irb140, panda, paper, planar_2link  # noqa: E402
from irb140.derivation import derive  # noqa: E402
from irb140.plausibility import MESH_TOLERANCE  # noqa: E402
from irb140.robot import payload, with_payload  # noqa: E402
from irb140.rnea import rnea  # noqa: E402
from irb140.urdf import robot_from_urdf, to_urdf  # noqa: E402


def robots_folder():
    try:
        return importlib.metadata.distribution("example-robot-data").locate_file(
            "cmeel.prefix/share/example-robot-data/robots")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("example-robot-data (requirements-oracles.txt) is not installed")


def peer_model(source, dof, text=False):
    """Pinocchio's model of a URDF, the joints after the arm's first ``dof`` held at zero."""
    model = pin.buildModelFromXML(source) if text else pin.buildModelFromUrdf(str(source))
    if model.nq != dof:
        model = pin.buildReducedModel(model, list(range(dof + 1, model.njoints)), pin.neutral(model))
    return model


def configuration(model, q):
    """Pinocchio's configuration of joint angles q: (cos, sin) for a continuous joint."""
    return np.concatenate([[np.cos(x), np.sin(x)] if model.joints[k + 1].nq == 2 else [x] for k, x in enumerate(q)])


@pytest.mark.parametrize("path, tip", [("ur_description/urdf/ur3_robot.urdf", None),
                                       ("ur_description/urdf/ur5_robot.urdf", None),
                                       ("ur_description/urdf/ur10_robot.urdf", None),
                                       ("panda_description/urdf/panda.urdf", "panda_link8")])
def test_arms_from_example_robot_data_match_pinocchio(path, tip, rng):
    source = robots_folder() / path
    robot = robot_from_urdf(source, tip=tip)
    model = derive(robot)  # canonical: the URDF's decimals as rationals, its pi/2 as pi/2
    numeric = model.numeric()
    peer = peer_model(source, robot.dof)
    data = peer.createData()
    worst = dict.fromkeys(("M", "Cqd", "G", "tau"), 0.0)
    for _ in range(20):
        q, qd, qdd = rng.uniform(-np.pi, np.pi, (3, robot.dof))
        config = configuration(peer, q)
        mass = pin.crba(peer, data, config)
        gravity = pin.computeGeneralizedGravity(peer, data, config).copy()
        theirs = {"M": np.triu(mass) + np.triu(mass, 1).T, "G": gravity,
                  "Cqd": pin.nonLinearEffects(peer, data, config, qd) - gravity,
                  "tau": pin.rnea(peer, data, config, qd, qdd)}
        ours = {"M": numeric.M(q), "G": numeric.G(q), "Cqd": numeric.Cqd(q, qd), "tau": numeric.tau(q, qd, qdd)}
        for key in worst:
            worst[key] = max(worst[key], np.abs(ours[key] - theirs[key]).max() / np.abs(theirs[key]).max())
    # the UR files print pi/2 as 1.57079632679 (5e-12 short): Pinocchio turns by that, we by pi/2
    assert max(worst.values()) < 1e-9, worst
    assert robot.joint_limits is not None and len(robot.speed_limits) == robot.dof


@pytest.mark.parametrize("make", [planar_2link, paper, datasheet, gazebo_irb140, panda,
                                  lambda: with_payload(datasheet(), payload(6, com=[0, 0, "0.1"]))])
def test_every_catalogue_robot_written_as_urdf_is_the_same_robot_to_pinocchio(make, rng):
    robot = make()
    peer = peer_model(to_urdf(robot), robot.dof, text=True)  # Pinocchio's own gravity, -9.81 along the world's z:
    data = peer.createData()  # the file's world link is turned so that its -z is the robot's gravity
    q, qd, qdd = rng.uniform(-2.0, 2.0, (3, robot.dof, 10))
    ours = rnea(robot, q, qd, qdd)
    theirs = np.stack([pin.rnea(peer, data, configuration(peer, q[:, k]), qd[:, k], qdd[:, k]) for k in range(10)], 1)
    assert np.abs(ours - theirs).max() <= 1e-12 * np.abs(theirs).max()


def test_the_ur5_s_meshes_are_found_and_drawn(tmp_path):
    from irb140.urdf import read_urdf, urdf_visual_parts
    from irb140.viz import Viewer
    source = robots_folder() / "ur_description/urdf/ur5_robot.urdf"
    parts = urdf_visual_parts(source)  # package://example-robot-data/... : the folder above the file
    _, links, _, _ = read_urdf(source)
    assert len(parts) == sum(len(link.visuals) for link in links.values()) >= 7
    assert all(kind == "mesh" and found.endswith(".dae") for _, _, kind, (found, _), _, _ in parts)
    assert sorted({node for node, *_ in parts}) == list(range(7))  # the base and each of the six links
    with Viewer(robot_from_urdf(source), parts=parts) as viewer:
        viewer.show(np.full(6, 0.3))
        page = viewer.to_html(tmp_path / "ur5.html")
    assert page.stat().st_size > 1_000_000  # the meshes travel inside the page


def test_pinocchio_reads_the_irb140_with_its_silhouette():
    from irb140.viz import silhouette_parts
    text = to_urdf(datasheet(), parts=[part for part in silhouette_parts(datasheet()) if part[2] != "triad"])
    geometry = pin.GeometryModel()
    model = pin.buildModelFromXML(text)
    pin.buildGeomFromUrdfString(model, text, pin.GeometryType.VISUAL, geometry)
    assert model.nq == 6 and geometry.ngeoms == text.count("<visual")


def test_the_bundled_iiwa_equals_pinocchio_s_reading_of_its_file(rng):
    """The 7-joint KUKA shipped for the benchmarks: every function of its canonical model, compiled
    too, against Pinocchio's algorithms on the same file; its limits are the file's."""
    from irb140.urdf import bundled_urdf
    source = bundled_urdf("iiwa14")
    robot = robot_from_urdf(source)
    numeric = derive(robot).numeric()
    peer = pin.buildModelFromUrdf(str(source))
    data = peer.createData()
    assert (robot.dof, peer.nq) == (7, 7) and robot.speed_limits[0] == pytest.approx(1.4835298641951802)
    for _ in range(10):
        q, qd, qdd = rng.uniform(-np.pi, np.pi, (3, 7))
        mass = pin.crba(peer, data, q)
        gravity = pin.computeGeneralizedGravity(peer, data, q).copy()
        np.testing.assert_allclose(numeric.M(q), np.triu(mass) + np.triu(mass, 1).T, atol=1e-12)
        np.testing.assert_allclose(numeric.G(q), gravity, atol=1e-11)
        np.testing.assert_allclose(numeric.Cqd(q, qd), pin.nonLinearEffects(peer, data, q, qd) - gravity, atol=1e-11)
        np.testing.assert_allclose(numeric.tau(q, qd, qdd), pin.rnea(peer, data, q, qd, qdd), atol=1e-11)


def test_the_bundled_ur5_is_example_robot_data_s_ur5():
    """Lesson 12's UR5 changed only its mesh names: the same canonical model, entry by entry."""
    from irb140.urdf import bundled_urdf
    from irb140.verify import differing_entries
    ours = derive(robot_from_urdf(bundled_urdf("ur5")))
    theirs = derive(robot_from_urdf(robots_folder() / "ur_description/urdf/ur5_robot.urdf"))
    assert differing_entries(ours, theirs) == []


def test_the_panda_s_energies_from_its_file_equal_its_model_and_pinocchio_s(rng):
    """urdf_energies (the file's frames, no DH) against the RNEA's M qd and Pinocchio's
    computeKineticEnergy, on an arm with a hand turned by pi/4 and fingers merged."""
    from irb140.urdf import urdf_energies
    path = robots_folder() / "panda_description/urdf/panda.urdf"
    robot = robot_from_urdf(path, tip="panda_link8")
    model = peer_model(path, 7)
    data = model.createData()
    for _ in range(3):
        q, qd = rng.uniform(-2, 2, (2, 7))
        T = urdf_energies(path, q, qd, tip="panda_link8")[0]
        ours = 0.5 * qd @ rnea(robot, q, np.zeros(7), qd, gravity=[0, 0, 0])  # M qd by the numeric RNEA
        assert abs(T - ours) < 1e-12 * T
        assert abs(T - pin.computeKineticEnergy(model, data, configuration(model, q), qd)) < 1e-9 * T


@pytest.mark.parametrize("source", ["scara", "stanford", "tilted"])
def test_prismatic_and_tilted_arms_match_pinocchio(source, rng):
    """A SCARA written as URDF here (irb140.urdf.SCARA: a quill sliding down), the Stanford arm
    (classic DH, written out by to_urdf) and an arm with frames at general angles about tilted axes
    and a tilted slide (test_urdf.TILTED): M, C qd, G and tau against Pinocchio's own parser and
    algorithms, and the file-only energies against its computeKineticEnergy."""
    from test_prismatic import stanford
    from test_urdf import TILTED
    from irb140.simulate import kinetic_energy
    from irb140.urdf import SCARA, urdf_energies
    text = {"scara": SCARA, "tilted": TILTED}.get(source) or to_urdf(stanford())
    robot = robot_from_urdf(text)
    numeric = derive(robot).numeric()
    peer = peer_model(text, robot.dof, text=True)
    data = peer.createData()
    kinds = [peer.joints[k + 1].shortname() for k in range(robot.dof)]
    assert sum(kind.startswith("JointModelP") for kind in kinds) == 1, kinds  # Pinocchio sees one slide too
    worst = 0.0
    for _ in range(10):
        q, qd, qdd = rng.uniform(-1, 1, (3, robot.dof))
        config = configuration(peer, q)
        mass = pin.crba(peer, data, config)
        gravity = pin.computeGeneralizedGravity(peer, data, config).copy()
        theirs = [np.triu(mass) + np.triu(mass, 1).T, gravity, pin.nonLinearEffects(peer, data, config, qd) - gravity,
                  pin.rnea(peer, data, config, qd, qdd)]
        ours = [numeric.M(q), numeric.G(q), numeric.Cqd(q, qd), numeric.tau(q, qd, qdd)]
        worst = max([worst] + [np.abs(a - b).max() / max(np.abs(b).max(), 1e-300) for a, b in zip(ours, theirs)])
        T = urdf_energies(text, q, qd)[0]
        assert abs(T - float(kinetic_energy(numeric, q, qd))) < 1e-12 * T
        assert abs(T - pin.computeKineticEnergy(peer, data, config, qd)) < 1e-10 * T
    assert worst < 1e-10


@pytest.mark.parametrize("path, tip, flagged", [
    ("ur_description/urdf/ur3_robot.urdf", None, []),
    ("ur_description/urdf/ur10_robot.urdf", None, []),
    ("ur_description/urdf/ur5_robot.urdf", None, ["wrist_1_link", "wrist_2_link", "wrist_3_link"]),
    ("panda_description/urdf/panda.urdf", "panda_link8", ["panda_link1", "panda_link2", "panda_link7"])])
def test_implausible_inertials_are_those_pinocchio_s_parse_and_meshes_show(path, tip, flagged):
    """The UR3 and UR10 pass; the UR5's wrists (ur_description's cylinder of radius 0.6 m) and the
    Panda's links 1, 2 and 7 are flagged. Pinocchio's own parse and hpp-fcl's meshes confirm each
    flagged link: its radius of gyration exceeds the distance from its centre of mass to the farthest
    vertex of its collision mesh, which no body inside that mesh can (k <= R). (The Panda's visual
    meshes are COLLADA, which the check does not read: its collision meshes bound it. Its link 1
    turns only about the vertical joint 1, so its I_xx and I_yy do not enter the dynamics: an
    identification cannot see them.)"""
    from irb140.urdf import implausible_inertials
    source = robots_folder() / path
    found = implausible_inertials(source, tip=tip)
    assert [check.link for check in found] == flagged
    for check in found:
        # Pinocchio merges links joined by fixed joints (the Panda's hand into link 7): with the others' inertials
        # removed from this trusted file's XML, the body of the link's joint is that link alone
        root = ElementTree.fromstring(source.read_text())
        for element in root.findall("link"):
            for inertial in element.findall("inertial") if element.get("name") != check.link else ():
                element.remove(inertial)
        model = pin.buildModelFromXML(ElementTree.tostring(root, encoding="unicode"))
        geometry = pin.buildGeomFromUrdf(model, str(source), pin.GeometryType.COLLISION,
                                         package_dirs=[str(robots_folder().parent.parent)])
        joint = model.frames[model.getFrameId(check.link)].parentJoint
        inertia = model.inertias[joint]
        k = np.sqrt(np.linalg.eigvalsh(inertia.inertia).max() / inertia.mass)
        assert k == pytest.approx(check.radius_of_gyration, rel=1e-9)
        meshes = [g for g in geometry.geometryObjects if model.frames[g.parentFrame].name == check.link]
        reach = max(np.linalg.norm((g.placement.rotation @ np.array(g.geometry.vertices()).T).T + g.placement.translation
                                   - inertia.lever, axis=1).max() for g in meshes)
        assert reach == pytest.approx(check.reach, rel=1e-6)  # STL floats
        assert k > (1 + MESH_TOLERANCE) * reach


def test_the_panda_s_link_1_exceeds_its_collision_capsule_which_is_exact():
    """panda_collision.urdf draws link 1 as a cylinder capped by two spheres of radius 0.09 m: its
    farthest point from the centre of mass is on the lower sphere (centre distance + radius, by hand
    here), and the link's radius of gyration exceeds it, by less than a mesh's tolerance: exact
    shapes get none. Link 2 is flagged by its capsule too; link 7's capsule is larger than its mesh."""
    from irb140.urdf import implausible_inertials, inertial_checks
    source = robots_folder() / "panda_description/urdf/panda_collision.urdf"
    checks = {check.link: check for check in inertial_checks(source, tip="panda_link8")}
    model = pin.buildModelFromUrdf(str(source))
    inertia = model.inertias[model.frames[model.getFrameId("panda_link1")].parentJoint]
    k = np.sqrt(np.linalg.eigvalsh(inertia.inertia).max() / inertia.mass)
    reach = np.linalg.norm(inertia.lever - [0, 0, -0.333]) + 0.09
    link1 = checks["panda_link1"]
    assert link1.reach == pytest.approx(reach, rel=1e-12) and link1.radius_of_gyration == pytest.approx(k, rel=1e-12)
    assert 1 < link1.ratio < 1 + MESH_TOLERANCE and link1.ratio_allowed == 1 and "collision shapes" in link1.geometry
    assert [check.link for check in implausible_inertials(source, tip="panda_link8")] == ["panda_link1", "panda_link2"]


def _geometry_size(geometry):
    """A Pinocchio (hpp-fcl) shape's size in URDF's terms: a box's sides, a cylinder's (radius,
    length), a sphere's radius."""
    kind = type(geometry).__name__
    if kind == "Box":
        return ("box", tuple(2 * np.asarray(geometry.halfSide)))
    if kind == "Cylinder":
        return ("cylinder", (geometry.radius, 2 * geometry.halfLength))
    return ("sphere", (geometry.radius,))


def _hostile_planar():
    from dataclasses import replace
    return replace(planar_2link(), name='x--> <!DOCTYPE robot [<!ENTITY e SYSTEM "file:///etc/passwd">]> "a--b" & é')


@pytest.mark.parametrize("make, silhouette", [(datasheet, True), (panda, False), (gazebo_irb140, False),
                                              (_hostile_planar, False)])
def test_every_written_file_is_one_model_to_pinocchio_and_to_the_package(make, silhouette, rng):
    """to_urdf with parts and drives, read back by Pinocchio's parser (urdfdom) and by
    robot_from_urdf: the same name; per joint, the mass, centre of mass and inertia written (to
    Pinocchio) and, placed in the base frame at a random pose, the same body to both readers (the
    package's own DH frames may turn differently); ranges, speeds, friction, M(q) and tau at
    random states, and the same shapes at the same places."""
    from irb140.drives import drive_train
    from irb140.kinematics import forward_kinematics
    from irb140.robot import to_modified
    from irb140.urdf import _placement, read_urdf, UNRATED_EFFORT
    from irb140.viz import silhouette_parts, visual_parts
    robot = make()
    parts = [p for p in (silhouette_parts(robot) if silhouette else visual_parts(robot)) if p[2] != "triad"]
    drives = drive_train(robot.dof, viscous=rng.uniform(0.1, 5, robot.dof), coulomb=rng.uniform(0.1, 3, robot.dof))
    text = to_urdf(robot, drives=drives, parts=parts)
    peer, ours = pin.buildModelFromXML(text), robot_from_urdf(text)
    data = peer.createData()
    assert peer.name == ours.name == robot.name and peer.nv == ours.dof == robot.dof
    written = to_modified(robot) if robot.convention == "classic" else robot
    q = rng.uniform(-2, 2, robot.dof)
    pin.framesForwardKinematics(peer, data, configuration(peer, q))
    mount = data.oMf[peer.getFrameId("base")].homogeneous  # frame 0 in the file's world
    frames = [mount @ frame for frame in forward_kinematics(ours, q)]
    for k, (link, back) in enumerate(zip(written.links, ours.links), start=1):
        inertia = peer.inertias[k]
        assert inertia.mass == float(link.mass) == float(back.mass)
        np.testing.assert_allclose(inertia.lever, np.array(link.com, dtype=float), rtol=0, atol=1e-15)
        np.testing.assert_allclose(inertia.inertia, np.array(link.inertia, dtype=float), rtol=0, atol=1e-15)
        R, p = data.oMi[k].rotation, data.oMi[k].translation
        R_ours, p_ours = frames[k][:3, :3], frames[k][:3, 3]
        np.testing.assert_allclose(R_ours @ np.array(back.com, dtype=float) + p_ours, R @ inertia.lever + p, atol=1e-12)
        np.testing.assert_allclose(R_ours @ np.array(back.inertia, dtype=float) @ R_ours.T, R @ inertia.inertia @ R.T,
                                   atol=1e-12)
    np.testing.assert_array_equal(peer.damping, [d.viscous for d in drives.drives])
    np.testing.assert_array_equal(peer.friction, [d.coulomb for d in drives.drives])
    if robot.speed_limits is not None:
        np.testing.assert_array_equal(peer.velocityLimit, robot.speed_limits)
        np.testing.assert_array_equal(peer.effortLimit, UNRATED_EFFORT)  # no torque stated: the marked stand-in
        assert ours.speed_limits == robot.speed_limits and ours.effort_limits is None
    if robot.joint_limits is not None:
        np.testing.assert_array_equal(np.c_[peer.lowerPositionLimit, peer.upperPositionLimit], robot.joint_limits)
        assert ours.joint_limits == robot.joint_limits
    for _ in range(5):  # Pinocchio's gravity, the world's -z, is the robot's: the world link is turned so
        q, qd, qdd = rng.uniform(-2, 2, (3, robot.dof))
        config = configuration(peer, q)
        mass = pin.crba(peer, data, config)
        theirs = np.triu(mass) + np.triu(mass, 1).T
        mine = np.stack([rnea(ours, q, np.zeros(robot.dof), e, gravity=[0, 0, 0]) for e in np.eye(robot.dof)], 1)
        assert np.abs(mine - theirs).max() <= 1e-12 * np.abs(theirs).max()
        tau = pin.rnea(peer, data, config, qd, qdd)
        assert np.abs(rnea(robot, q, qd, qdd) - tau).max() <= 1e-12 * np.abs(tau).max()
    geometry = pin.GeometryModel()
    pin.buildGeomFromUrdfString(peer, text, pin.GeometryType.VISUAL, geometry)
    _, links, _, _ = read_urdf(text)
    read = [(name, visual) for name, link in links.items() for visual in link.visuals]
    assert geometry.ngeoms == len(read) == len(parts)
    for shape, (name, visual) in zip(geometry.geometryObjects, read):
        assert peer.frames[shape.parentFrame].name == name
        kind, size = _geometry_size(shape.geometry)
        assert kind == visual.kind and np.allclose(size, visual.size, rtol=1e-12, atol=0)
        link_in_joint = peer.frames[shape.parentFrame].placement.homogeneous  # the base: turned by world_to_base
        assert np.abs(shape.placement.homogeneous - link_in_joint @ _placement(visual.origin)).max() < 1e-12


@pytest.mark.parametrize("text", ["0.5", "1.", ".5", "+5e-1", "5E-1", " 0.5", "pi", "1/2", "\u0660.\u0665", "0.5\u00a0",
                                  "\u00a00.5", "nan", "inf", "0x1p-1"])
def test_the_package_reads_a_number_exactly_where_urdfdom_does(text):
    """urdfdom (inside Pinocchio) reads a C decimal in ASCII digits and drops the inertial of any
    other mass; the package reads the same mass or refuses the file, naming the field."""
    from irb140.urdf import UrdfError
    file = to_urdf(planar_2link()).replace('<mass value="1"/>', f'<mass value="{text}"/>', 1)
    read_by_urdfdom = pin.buildModelFromXML(file).inertias[1].mass != 0
    try:
        mass = float(robot_from_urdf(file).links[0].mass)
    except UrdfError as error:
        assert not read_by_urdfdom and "link 'link1' inertial mass: cannot read" in str(error)
    else:
        assert read_by_urdfdom and mass == pin.buildModelFromXML(file).inertias[1].mass


def _worst_against_pinocchio(robot, peer, rng, states=10):
    """The largest relative difference of M, G, C qd and tau from Pinocchio's over random states."""
    numeric = derive(robot).numeric()
    data = peer.createData()
    worst = dict.fromkeys(("M", "G", "Cqd", "tau"), 0.0)
    for _ in range(states):
        q, qd, qdd = rng.uniform(-2, 2, (3, robot.dof))
        config = configuration(peer, q)
        mass = pin.crba(peer, data, config)
        gravity = pin.computeGeneralizedGravity(peer, data, config).copy()
        theirs = {"M": np.triu(mass) + np.triu(mass, 1).T, "G": gravity,
                  "Cqd": pin.nonLinearEffects(peer, data, config, qd) - gravity, "tau": pin.rnea(peer, data, config, qd, qdd)}
        ours = {"M": numeric.M(q), "G": numeric.G(q), "Cqd": numeric.Cqd(q, qd), "tau": numeric.tau(q, qd, qdd)}
        for key in worst:
            worst[key] = max(worst[key], np.abs(ours[key] - theirs[key]).max() / np.abs(theirs[key]).max())
    return worst


def test_a_sloppy_file_read_with_snap_angles_false_is_pinocchio_s_model_to_1e_12(rng):
    """Angles written 1.57, 3.14 and 1.5708: snapped (the default, said in a warning) they move tau
    and C qd by about 1e-3; read as written they are the file Pinocchio reads."""
    from test_urdf import SLOPPY
    peer = peer_model(SLOPPY, 4, text=True)
    worst = _worst_against_pinocchio(robot_from_urdf(SLOPPY, snap_angles=False), peer, rng)
    assert max(worst.values()) < 1e-12, worst
    with pytest.warns(UserWarning, match=r"snap_angles=False\) takes them as written"):
        snapped = robot_from_urdf(SLOPPY)
    assert 1e-5 < max(_worst_against_pinocchio(snapped, peer, rng).values()) < 1e-1


def test_a_tilted_mount_s_gravity_is_pinocchio_s_of_the_whole_tree(rng):
    """An arm on a plate tilted in the world, its base the plate: G against Pinocchio's model of
    the whole file (the world its root, the mount merged), with gravity -9.81 along the world's z."""
    from test_urdf import TILTED_MOUNT
    with pytest.warns(UserWarning, match="gravity is the world's 0 0 -9.81"):
        robot = robot_from_urdf(TILTED_MOUNT, base="plate")
    peer = pin.buildModelFromXML(TILTED_MOUNT)
    assert peer.nq == robot.dof == 3
    assert max(_worst_against_pinocchio(robot, peer, rng).values()) < 1e-12
    level = robot_from_urdf(TILTED_MOUNT, base="plate", gravity=[0, 0, "-9.81"])  # -z of the plate: today's default
    assert _worst_against_pinocchio(level, peer, rng)["G"] > 0.1


def test_a_mimic_finger_is_held_as_pinocchio_s_reduced_model_holds_it(rng):
    from test_urdf import HANDED
    with pytest.warns(UserWarning, match="'finger1' \\(prismatic\\), 'finger2' \\(mimic\\) are off the chain"):
        robot = robot_from_urdf(HANDED)
    assert max(_worst_against_pinocchio(robot, peer_model(HANDED, 2, text=True), rng).values()) < 1e-12


def test_files_with_blank_lines_before_the_declaration_or_undeclared_prefixes_are_read_as_pinocchio_reads_them(rng):
    from test_urdf import TILTED
    for text in ("\n\n" + '<?xml version="1.0"?>\n' + TILTED,
                 TILTED.replace('<link name="b">', '<link name="b" drake:acceleration="1"><drake:visual x="1"/>')):
        peer = pin.buildModelFromXML(text)
        assert max(_worst_against_pinocchio(robot_from_urdf(text), peer, rng, states=3).values()) < 1e-10
