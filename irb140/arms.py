"""The arms: the IRB 140 as the paper prints it and as published sets give it, and a few others.

Every arm is a :class:`irb140.robot.Robot` built from the numbers its source gives, as text, so
that each is exact. What is known about the IRB 140 beyond its dynamics travels with it here: its
axis ranges and speeds (ABB's product specification, on :func:`datasheet` and the sets in its
frames), the silhouette the viewer draws, and the figures the paper reports.

The IRB 140 sets: :func:`paper` (Table I and eqs. 2-13 as printed), :func:`datasheet` (the real
geometry of Fig. 2 with the paper's masses), :func:`arte`, :func:`rtb_irb140`, :func:`gazebo_irb140`
(published parameter sets). Others: :func:`panda` (7 joints, modified DH), :func:`planar_2link`
(the textbook arm), :func:`random_chain` (random, physically valid chains of any length).
"""

from __future__ import annotations

import random
import warnings
from typing import Any, Sequence

import numpy as np
import sympy as sp

from .kinematics import dh_transform
from .robot import exact, exact_vector, Robot, robot_from_rows

# --- the IRB 140's facts beyond its dynamics -------------------------------------------------------

# ABB IRB 140 axis ranges (product specification), in degrees: (lower, upper) per joint. They
# apply to the datasheet's frames, whose q = 0 is the arm's home pose.
IRB140_LIMITS_DEG = ((-180, 180), (-90, 110), (-230, 50), (-200, 200), (-115, 115), (-400, 400))
IRB140_LIMITS = tuple((float(np.deg2rad(lo)), float(np.deg2rad(hi))) for lo, hi in IRB140_LIMITS_DEG)
IRB140_SPEED_LIMITS = tuple(float(x) for x in np.deg2rad([200.0, 200.0, 260.0, 360.0, 360.0, 450.0]))
"""The IRB 140's axis speeds (rad/s, ABB datasheet: 200, 200, 260, 360, 360, 450 deg/s)."""

PAPER_FIGURES = {"peak_tau2": 125.0, "peak_power": 53.0, "drawn_energy": 70.0}
"""Figs. 5-7 of the paper, read off the plots: joint-2 torque peaking near 125 N m, total power
near 53 W, about 70 J over the motion (its trajectory and payload are not given)."""

# The silhouette in the home pose (q = 0: upper arm up, forearm forward along x, base frame, m),
# from the datasheet's dimensions: shoulder at (0.070, 0, 0.352), elbow 0.360 m above it, the
# forearm's roll joint at x = 0.309, the wrist centre at x = 0.450 and the flange at x = 0.515 (all
# at z = 0.712). The upper arm sits beside the shoulder housing, on the -y side, as on the real arm.
# Each entry: (link that carries it, name, kind, size, centre, axis of a cylinder). Size is
# (x, y, z) for a box, (length, radius) for a cylinder. Drawn by irb140.viz.silhouette_parts.
IRB140_SILHOUETTE = [
    (0, "foot", "base", (0.40, 0.32, 0.05), (-0.03, 0.0, 0.025), None),
    (0, "pedestal", "base", (0.12, 0.13), (0.0, 0.0, 0.11), "z"),
    (1, "column", "link", (0.12, 0.12), (0.0, 0.0, 0.23), "z"),
    (1, "shoulder housing", "link", (0.22, 0.22, 0.14), (0.03, 0.0, 0.33), None),
    (1, "axis-2 motor", "motor", (0.10, 0.06), (0.07, 0.16, 0.352), "y"),
    (2, "shoulder hub", "link", (0.06, 0.075), (0.07, -0.14, 0.352), "y"),
    (2, "upper arm", "link", (0.09, 0.06, 0.36), (0.07, -0.14, 0.532), None),
    (2, "elbow hub", "link", (0.06, 0.065), (0.07, -0.14, 0.712), "y"),
    (3, "elbow housing", "link", (0.14, 0.12, 0.14), (0.07, -0.07, 0.712), None),
    (3, "forearm housing", "link", (0.33, 0.12, 0.12), (0.145, 0.0, 0.712), None),
    (3, "wrist motor housing", "motor", (0.14, 0.055), (-0.09, 0.0, 0.712), "x"),
    (4, "forearm tube", "link", (0.121, 0.05), (0.3695, 0.0, 0.712), "x"),
    (5, "wrist", "link", (0.10, 0.045), (0.45, 0.0, 0.712), "y"),
    (5, "wrist nose", "link", (0.05, 0.035), (0.475, 0.0, 0.712), "x"),
    (6, "flange", "flange", (0.015, 0.032), (0.5075, 0.0, 0.712), "x"),
]

# --- The paper's parameters (section II) ---------------------------------------------------------

MASSES = ["9.0", "8.5", "4.8", "1.2", "1.0", "0.5"]
COMS = [  # eqs. (2)-(7), in the link frames
    ["0.025", "0.0", "0.10"],
    ["0.035", "0.0", "0.07"],
    ["0.0", "0.02", "0.05"],
    ["0.0", "0.028", "0.0"],
    ["0.0", "0.0", "0.015"],
    ["0.0", "0.0", "0.012"],
]
INERTIAS = [  # eqs. (8)-(13), diagonal, about the centre of mass
    ["0.1", "0.08", "0.05"],
    ["0.08", "0.075", "0.06"],
    ["0.05", "0.04", "0.03"],
    ["0.015", "0.012", "0.01"],
    ["0.008", "0.005", "0.008"],
    ["0.002", "0.0015", "0.001"],
]
GRAVITY = ["0", "0", "-9.81"]

# Table I as printed (classic DH: a, d, alpha, theta offset). Three alpha cells are garbled in the
# paper's text and are read as follows:
#   link 2: "Ó"          -> 0     (a zero with a stray accent)
#   link 4: "π/2 − π/2"  -> 0     (the expression as printed evaluates to zero)
#   link 6: "oʻ"         -> 0     (a letter o with a stray mark, i.e. zero)
# Also note a_3 = 0 in the table, although the real arm has a 0.360 m upper arm (see datasheet()).
PAPER_DH = [
    ["0", "0.352", "pi/2", "0"],
    ["0.070", "0", "0", "0"],
    ["0", "0", "-pi/2", "0"],
    ["0", "0.380", "0", "0"],
    ["0", "0", "-pi/2", "0"],
    ["0", "0.065", "0", "0"],
]

# The real IRB 140 geometry of Fig. 2 (classic DH, base at the floor): shoulder height 0.352 m,
# shoulder offset 0.070 m, upper arm 0.360 m, forearm 0.380 m, flange 0.065 m. The offsets on
# joints 2 and 3 make q = 0 the arm's home pose (upper arm vertical, forearm horizontal, wrist
# centre at x = 0.450 m, z = 0.712 m, as in Fig. 2) instead of an upper arm lying horizontal.
DATASHEET_DH = [
    ["0.070", "0.352", "-pi/2", "0"],
    ["0.360", "0", "0", "-pi/2"],
    ["0", "0", "pi/2", "pi"],
    ["0", "0.380", "-pi/2", "0"],
    ["0", "0", "pi/2", "0"],
    ["0", "0.065", "0", "0"],
]


def paper() -> Robot:
    """The IRB 140 exactly as printed in the paper: Table I and eqs. (2)-(13), g = [0, 0, -9.81].

    The garbled alpha cells of Table I are read as 0 (links 2, 4 and 6; see ``PAPER_DH``). With
    a_3 = 0 and these twists this is *not* the geometry of the real arm: its static joint-2
    gravity torque is 13.9 N m at q = 0 and at most 26.3 N m in any pose, while the paper's
    Fig. 5 shows 80-125 N m. Its links total 25 kg; the real IRB 140 weighs about 98 kg (ABB
    datasheet), so these are the numbers of a much lighter arm (lesson 10 compares published sets).
    The axis speeds are the datasheet's; no axis ranges, since Table I's zero angles are not the
    arm's calibration pose (the datasheet's ranges are for :func:`datasheet`'s frames).

    Returns
    -------
    Robot
        A frozen, validated robot with exact parameters.

    Examples
    --------
    >>> robot = paper()
    >>> robot.dof, float(sum(link.mass for link in robot.links))
    (6, 25.0)
    """
    return robot_from_rows("IRB 140 (paper, Table I)", PAPER_DH, MASSES, COMS, INERTIAS, GRAVITY,
                           speed_limits=IRB140_SPEED_LIMITS)


def segment_midpoints(dh: Sequence[Sequence[Any]]) -> list[tuple[sp.Expr, sp.Expr, sp.Expr]]:
    """Centres of mass by a stated rule: each link's at the midpoint of the segment its classic DH
    row spans, from frame i-1's origin to frame i's.

    Frame i-1's origin, seen from frame i, is -(a_i, d_i sin alpha_i, d_i cos alpha_i) (invert
    Rz(theta) Tz(d) Tx(a) Rx(alpha)); half of it is the midpoint, whatever the joint angle. A link
    whose row has a = d = 0 (the elbow and wrist housings) gets its centre of mass on its joint axis
    at the frame origin. Exact: the twists are multiples of pi/2.

    Parameters
    ----------
    dh : sequence of rows
        Classic DH rows (a, d, alpha, theta_offset), numbers or text.

    Returns
    -------
    list of 3-tuples of sympy.Expr
        One centre of mass per link, in its link frame (m).

    Examples
    --------
    >>> segment_midpoints([[1, 0, 0, 0], ["0", "0.4", "-pi/2", "0"]])
    [(-1/2, 0, 0), (0, 1/5, 0)]
    """
    midpoints = []
    for index, row in enumerate(dh, start=1):
        a, d, alpha, _ = exact_vector(row, 4, f"link {index} DH row (a, d, alpha, theta_offset)",
                                 angles=(False, False, True, True))
        midpoints.append(tuple(-x / 2 for x in (a, d * sp.sin(alpha), d * sp.cos(alpha))))
    return midpoints


def datasheet() -> Robot:
    """The IRB 140 with the geometry of the ABB datasheet (Fig. 2) and the paper's masses and inertias.

    DH (classic): d1 = 0.352, a1 = 0.070, a2 = 0.360, d4 = 0.380, d6 = 0.065;
    alpha = -pi/2, 0, pi/2, -pi/2, pi/2, 0; joint offsets 0, -pi/2, pi, 0, 0, 0 so that q = 0 is
    the home pose of Fig. 2 (upper arm up, forearm forward). Carries the IRB 140's axis ranges
    and speeds (``joint_limits``, ``speed_limits``).

    Masses and inertias are the paper's (25 kg in all, against about 98 kg for the real arm). Its
    centres of mass were written for Table I's frames and do not fit these (the upper arm's would
    land 35 mm beyond the elbow), so each link's is placed by :func:`segment_midpoints`: the middle
    of the column, of the upper arm and of the forearm, the elbow and wrist housings on their axes,
    and half-way from the wrist centre to the flange. Use :func:`arte` or :func:`rtb_irb140` for
    published sets in their own frames.

    Returns
    -------
    Robot
        A frozen, validated robot with exact parameters.

    Examples
    --------
    >>> datasheet().links[1].com  # the middle of the 0.360 m upper arm
    (-9/50, 0, 0)
    >>> [round(float(x), 3) for x in datasheet().joint_limits[1]]  # axis 2: -90 to 110 degrees
    [-1.571, 1.92]
    """
    return robot_from_rows("IRB 140 (datasheet geometry)", DATASHEET_DH, MASSES, segment_midpoints(DATASHEET_DH),
                           INERTIAS, GRAVITY, joint_limits=IRB140_LIMITS, speed_limits=IRB140_SPEED_LIMITS)


# ARTE (A Robotics Toolbox for Education, A. Gil, Universidad Miguel Hernandez de Elche),
# robots/ABB/IRB140/parameters.m: its own DH frames (theta = q + offset), masses (kg), centres of
# mass in the link frames (m) and diagonal inertias (kg m^2) about them.
ARTE_DH = [["0.070", "0.352", "-pi/2", "0"], ["0.360", "0", "0", "-pi/2"], ["0", "0", "-pi/2", "0"],
           ["0", "0.380", "pi/2", "0"], ["0", "0", "-pi/2", "0"], ["0", "0.065", "0", "pi"]]
ARTE_MASSES = ["25", "27", "15", "10", "2.5", "1.5"]
ARTE_COMS = [["0", "0", "0"], ["-0.05", "0.006", "0.1"], ["-0.0203", "-0.0141", "0.070"], ["0", "0.019", "0"],
             ["0", "0", "0"], ["0", "0", "0.032"]]
ARTE_INERTIAS = [["0", "0.35", "0"], ["0.13", "0.524", "0.539"], ["0.066", "0.086", "0.0125"],
                 ["1.8e-3", "1.3e-3", "1.8e-3"], ["0.3e-3", "0.4e-3", "0.3e-3"], ["0.15e-3", "0.15e-3", "0.04e-3"]]


def arte() -> Robot:
    """The IRB 140 as ARTE gives it (robots/ABB/IRB140/parameters.m, A. Gil, 2012), in ARTE's own
    DH frames (joint 2 offset -pi/2, joint 6 offset +pi; q = 0 is the arm upright).

    Its authors warn that these dynamic parameters "do not correspond to the actual IRB 140 robot"
    and are "for educational purposes" (81 kg in all). Two of its inertias are values no real body
    has, both breaking the triangle inequality of the principal moments: link 1's (0, 0.35, 0), a
    lumped value of which only I_yy acts (about joint 1's axis), and link 3's (0.066, 0.086, 0.0125):
    0.066 + 0.0125 < 0.086. They are loaded as published (``physical=False``), without the warning
    :func:`robot_from_rows` would give, since this docstring says it.

    Returns
    -------
    Robot
        A frozen, validated robot with exact parameters.

    Examples
    --------
    >>> float(sum(link.mass for link in arte().links))
    81.0
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # link 1's lumped inertia: said in the docstring
        return robot_from_rows("IRB 140 (ARTE parameters)", ARTE_DH, ARTE_MASSES, ARTE_COMS, ARTE_INERTIAS, GRAVITY,
                               physical=False, speed_limits=IRB140_SPEED_LIMITS)


# Robotics Toolbox for Python (P. Corke et al.), roboticstoolbox/models/DH/IRB140.py, after ARTE's
# frames without the offsets: masses (kg) of links 1-3 and a massless wrist, centres of mass (m) and
# full inertias (kg m^2) about them. The toolbox scales link 2's centre of mass by 1e3 instead of
# 1e-3 and leaves link 3's in mm; both are read here as the millimetres they are.
RTB_DH = [["0.070", "0.352", "-pi/2", "0"], ["0.360", "0", "0", "0"], ["0", "0", "-pi/2", "0"],
          ["0", "0.380", "pi/2", "0"], ["0", "0", "-pi/2", "0"], ["0", "0.065", "0", "0"]]
RTB_MASSES = ["34.65536", "15.99459", "20.86205", "0", "0", "0"]
RTB_COMS = [["0.02787", "0.04312", "-0.08903"], ["0.19829", "0.00973", "0.09243"], ["-0.00456", "-0.07996", "-0.00586"],
            ["0", "0", "0"], ["0", "0", "0"], ["0", "0", "0"]]
RTB_INERTIAS = [
    [["0.51205253974", "0.00136133588", "0.05130502072"], ["0.00136133588", "0.46407468859", "0.07033555604"],
     ["0.05130502072", "0.07033555604", "0.46274552612"]],
    [["0.0948179144", "-0.00385971277", "0.03793201701"], ["-0.00385971277", "0.32860416324", "-0.00108897086"],
     ["0.03793201701", "-0.00108897086", "0.27746300488"]],
    [["0.50006091595", "-0.00186325217", "0.00093487578"], ["-0.00186325217", "0.07515267069", "-0.01520413009"],
     ["0.00093487578", "-0.01520413009", "0.51542475434"]],
    ["0", "0", "0"], ["0", "0", "0"], ["0", "0", "0"]]


def rtb_irb140() -> Robot:
    """The IRB 140 as Robotics Toolbox for Python models it (``roboticstoolbox.models.DH.IRB140``),
    with its two unit slips corrected: link 2's centre of mass is scaled by 1e3 there (198 m from the
    joint) and link 3's is left in millimetres; both are read as millimetres here.

    Links 1-3 carry 34.7, 16.0 and 20.9 kg (71.5 kg in all); the wrist is massless, so M(q) is
    singular in its last three rows (forward dynamics needs rotor inertia or a wrist mass). No joint
    offsets: q = 0 has the upper arm horizontal, unlike :func:`datasheet`.

    How its centres of mass read: link 2's x = 0.19829 m is the Gazebo set's 0.1983 m measured from
    joint 2 along the upper arm (:func:`gazebo_irb140`), so it was most likely written from the
    shoulder, not in DH frame 2, whose origin is at the elbow: taken in frame 2, as published, it lies
    0.198 m beyond the elbow, and the joint-2 holding torque at q = 0 comes out about half as large
    again as with the value read from the shoulder (lesson 10 computes both). Link 3's y = -0.080 m
    puts its centre 80 mm off the arm's plane, probably for the same reason. Kept as published.

    Returns
    -------
    Robot
        A frozen, validated robot with exact parameters.

    Examples
    --------
    >>> [float(link.mass) for link in rtb_irb140().links][3:]  # a massless wrist
    [0.0, 0.0, 0.0]
    """
    return robot_from_rows("IRB 140 (Robotics Toolbox parameters)", RTB_DH, RTB_MASSES, RTB_COMS, RTB_INERTIAS,
                           GRAVITY, speed_limits=IRB140_SPEED_LIMITS)

# The IRB 140 of a public ROS/Gazebo simulation package (S. Realpe Rua, Universidad Nacional de
# Colombia: GitSRealpe/abb_irb140_ros_sim, irb140_sim/urdf/irb140.xacro and irb140_joints.xacro).
# URDF: every joint frame has rpy = 0, so at q = 0 all link frames are parallel to the base; the
# joint origins are given here in the base frame at q = 0 (the sums of the URDF's joint offsets),
# each link's centre of mass in its link frame and its inertia (Ixx, Iyy, Izz, Ixy, Iyz, Ixz) about
# it, in kg and m. The fixed base (26.36 kg) carries no joint torque and is left out.
GAZEBO_JOINT_ORIGINS = [["0", "0", "0"], ["0.070", "0", "0.352"], ["0.070", "-0.065", "0.712"],
                        ["0.309", "0", "0.712"], ["0.450", "0", "0.712"], ["0.515", "0", "0.712"]]
GAZEBO_JOINT_AXES = [[0, 0, 1], [0, 1, 0], [0, 1, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0]]
GAZEBO_MASSES = ["34.56", "15.99", "16.9793", "3.7398", "0.3039", "0.0549"]
GAZEBO_COMS = [["0.0281", "0.0438", "0.2634"], ["-0.0097", "-0.0924", "0.1983"], ["0.0196", "0.0725", "-0.0057"],
               ["0.0726", "-0.0012", "-0.0014"], ["-0.0014", "0.0006", "-0.0002"], ["-0.013", "0", "0"]]
GAZEBO_INERTIAS = [["0.5087", "0.4612", "0.4567", "-0.0014", "-0.0688", "-0.0524"],
                   ["0.3286", "0.2775", "0.0948", "0.0010", "0.0379", "-0.0038"],
                   ["0.0682", "0.1990", "0.1823", "0.0063", "0.0007", "0.004"],
                   ["0.0073", "0.0153", "0.0172", "0.0004", "0", "-0.0001"],
                   ["0.001", "0.002", "0.001", "0", "0", "0"],
                   ["0.00001", "0.00001", "0.00001", "0", "0", "0"]]


def zero_pose_frames(dh: Sequence[Sequence[Any]]) -> list[sp.Matrix]:
    """The exact base-frame pose of every classic DH frame 0..n at q = 0 (theta = the offsets).

    Parameters
    ----------
    dh : sequence of rows
        Classic DH rows (a, d, alpha, theta_offset), numbers or text.

    Returns
    -------
    list of sympy.Matrix
        n + 1 homogeneous 4x4 transforms, the base frame first.

    Examples
    --------
    >>> zero_pose_frames([[1, 0, 0, 0]])[1][:3, 3].T
    Matrix([[1, 0, 0]])
    """
    frames = [sp.eye(4)]
    for index, row in enumerate(dh, start=1):
        a, d, alpha, offset = exact_vector(row, 4, f"link {index} DH row (a, d, alpha, theta_offset)",
                                           angles=(False, False, True, True))
        frames.append(frames[-1] * dh_transform(a, d, alpha, offset))
    return frames


def gazebo_irb140() -> Robot:
    """The IRB 140 with the inertials of a public ROS/Gazebo simulation package, in the datasheet's
    DH frames (GitSRealpe/abb_irb140_ros_sim, irb140_sim/urdf/irb140.xacro; S. Realpe Rua).

    Its moving links weigh 34.56, 15.99, 16.98, 3.74, 0.30 and 0.055 kg (71.6 kg; with its 26.36 kg
    base, the real arm's 98 kg). The package does not say where they come from; they look
    CAD-derived (full inertia tensors, four significant digits). Robotics Toolbox's links 1 and 2
    (:func:`rtb_irb140`: 34.66, 15.99 kg) have its masses; its link 3 (20.86 kg) is this set's link 3
    with the wrist added (16.98 + 3.74 + 0.30 + 0.05 = 21.08 kg), not link 3 alone. The URDF's zero pose is the
    datasheet's home pose, so each link's centre of mass and inertia are carried from the URDF
    link frame (parallel to the base at q = 0) into the DH frame of :func:`datasheet` exactly:
    r_DH = R^T (p_joint + r_URDF - o), I_DH = R^T I R, with R, o frame i's pose at q = 0.

    Returns
    -------
    Robot
        A frozen, validated robot with exact parameters.

    Examples
    --------
    >>> round(gazebo_irb140().links[1].com[0], 4)  # along the upper arm, from the elbow
    -0.1617
    """
    frames = zero_pose_frames(DATASHEET_DH)
    coms, inertias = [], []
    for index in range(6):
        where = f"Gazebo link {index + 1}"
        joint = sp.Matrix(exact_vector(GAZEBO_JOINT_ORIGINS[index], 3, f"{where} joint origin"))
        com = sp.Matrix(exact_vector(GAZEBO_COMS[index], 3, f"{where} com"))
        xx, yy, zz, xy, yz, xz = exact_vector(GAZEBO_INERTIAS[index], 6, f"{where} inertia")
        inertia = sp.Matrix([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        rotation, origin = frames[index + 1][:3, :3], frames[index + 1][:3, 3]
        coms.append(list(rotation.T * (joint + com - origin)))
        inertias.append((rotation.T * inertia * rotation).tolist())
    return robot_from_rows("IRB 140 (Gazebo package, CAD inertials)", DATASHEET_DH, GAZEBO_MASSES, coms, inertias,
                           GRAVITY, joint_limits=IRB140_LIMITS, speed_limits=IRB140_SPEED_LIMITS)



# The Franka Emika Panda as Robotics Toolbox for Python models it (roboticstoolbox.models.DH.Panda,
# modified DH, P. Corke et al.): rows (a_{i-1}, d_i, alpha_{i-1}, offset), masses (kg) and inertias
# [Ixx, Iyy, Izz, Ixy, Iyz, Ixz] (kg m^2) about each centre of mass; that model gives no centres of
# mass, so they are at the frame origins here too.
PANDA_DH = [["0", "0.333", "0", "0"], ["0", "0", "-pi/2", "0"], ["0", "0.316", "pi/2", "0"],
            ["0.0825", "0", "pi/2", "0"], ["-0.0825", "0.384", "-pi/2", "0"], ["0", "0", "pi/2", "0"],
            ["0.088", "0.107", "pi/2", "0"]]
# Franka's documented joint ranges (rad) and speeds (rad/s).
PANDA_LIMITS = ((-2.8973, 2.8973), (-1.7628, 1.7628), (-2.8973, 2.8973), (-3.0718, -0.0698), (-2.8973, 2.8973),
                (-0.0175, 3.7525), (-2.8973, 2.8973))
PANDA_SPEED_LIMITS = (2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100)
PANDA_MASSES = ["4.970684", "0.646926", "3.228604", "3.587895", "1.225946", "1.666555", "0.735522"]
PANDA_INERTIAS = [  # Ixx, Iyy, Izz, Ixy, Iyz, Ixz
    ["7.03370e-01", "7.06610e-01", "9.11700e-03", "-1.39000e-04", "1.91690e-02", "6.77200e-03"],
    ["7.96200e-03", "2.81100e-02", "2.59950e-02", "-3.92500e-03", "7.04000e-04", "1.02540e-02"],
    ["3.72420e-02", "3.61550e-02", "1.08300e-02", "-4.76100e-03", "-1.28050e-02", "-1.13960e-02"],
    ["2.58530e-02", "1.95520e-02", "2.83230e-02", "7.79600e-03", "8.64100e-03", "-1.33200e-03"],
    ["3.55490e-02", "2.94740e-02", "8.62700e-03", "-2.11700e-03", "2.29000e-04", "-4.03700e-03"],
    ["1.96400e-03", "4.35400e-03", "5.43300e-03", "1.09000e-04", "3.41000e-04", "-1.15800e-03"],
    ["1.25160e-02", "1.00270e-02", "4.81500e-03", "-4.28000e-04", "-7.41000e-04", "-1.19600e-03"],
]


def panda() -> Robot:
    """The 7-joint Franka Emika Panda in modified DH, with the parameters of Robotics Toolbox for
    Python's ``models.DH.Panda`` (kinematics from Franka's documentation; masses and inertias about
    the centres of mass as that model gives them, centres of mass at the frame origins since it
    gives none; the massless tool offset left out), and Franka's joint ranges and speeds. A 7-axis
    arm for the derivation benchmarks.

    Returns
    -------
    Robot
        A frozen, validated robot with exact parameters.

    Examples
    --------
    >>> panda().dof, panda().convention
    (7, 'modified')
    """
    inertias = [[[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]] for xx, yy, zz, xy, yz, xz in PANDA_INERTIAS]
    return robot_from_rows("Franka Emika Panda (Robotics Toolbox parameters)", PANDA_DH, PANDA_MASSES,
                           [["0", "0", "0"]] * 7, inertias, GRAVITY, convention="modified",
                           joint_limits=PANDA_LIMITS, speed_limits=PANDA_SPEED_LIMITS)


def planar_2link(
    l1: Any = "1", l2: Any = "1", lc1: Any = "0.5", lc2: Any = "0.5",
    m1: Any = "1", m2: Any = "1", i1: Any = "0.1", i2: Any = "0.1", g: Any = "9.81",
) -> Robot:
    """The textbook two-link planar arm (Spong, Hutchinson & Vidyasagar, section 7.4).

    Joints about z, links in the x-y plane, gravity g along -y. In classic DH frame i sits at the
    *end* of link i, so the centre of mass is at x = lci - li in frame i.

    Parameters
    ----------
    l1, l2 : number or text
        The link lengths (m).
    lc1, lc2 : number or text
        Each centre of mass's distance from its joint (m).
    m1, m2 : number or text
        The link masses (kg).
    i1, i2 : number or text
        Each link's moment of inertia about the z axis through its centre of mass (kg m^2; a thin
        rod: I = diag(0, i, i)).
    g : number or text
        Gravity (m/s^2), along -y.

    Returns
    -------
    Robot
        A frozen, validated robot with exact parameters.

    Examples
    --------
    >>> arm = planar_2link(l1=2)
    >>> arm.links[0].a, arm.links[0].com
    (2, (-3/2, 0, 0))
    """
    l1, l2, lc1, lc2 = (exact(v, name) for v, name in ((l1, "l1"), (l2, "l2"), (lc1, "lc1"), (lc2, "lc2")))
    i1, i2 = exact(i1, "i1"), exact(i2, "i2")
    return robot_from_rows(
        "planar 2-link",
        [[l1, 0, 0, 0], [l2, 0, 0, 0]],
        [m1, m2],
        [[lc1 - l1, 0, 0], [lc2 - l2, 0, 0]],
        [[0, i1, i1], [0, i2, i2]],
        gravity=[0, -exact(g, "g"), 0],
    )


def _random_rotation(rng: random.Random) -> sp.Matrix:
    """An exact rational rotation: the Cayley transform (I - S)(I + S)^-1 of a rational skew S."""
    x, y, z = (sp.Rational(rng.randint(-5, 5), 10) for _ in range(3))
    skew = sp.Matrix([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return (sp.eye(3) - skew) * (sp.eye(3) + skew).inv()


def random_chain(n: int, seed: int = 0, convention: str = "classic") -> Robot:
    """A random but physically valid n-joint revolute chain with exact rational parameters.

    Twists are multiples of pi/2 (as in almost all industrial arms), lengths and offsets up to
    0.5 m, masses 0.5-10 kg, and each inertia that of a solid box turned by a random rotation,
    so it is full (not diagonal), positive definite and obeys the triangle inequality.
    Gravity is [0, 0, -9.81].

    Parameters
    ----------
    n : int
        The number of joints (at least 1).
    seed : int
        The random seed: the same seed, the same chain.
    convention : {"classic", "modified"}
        The DH convention of its rows.

    Returns
    -------
    Robot
        A frozen, validated robot with exact parameters.

    Examples
    --------
    >>> random_chain(4, seed=1) == random_chain(4, seed=1)
    True
    """
    if n < 1:
        raise ValueError(f"n: a chain needs at least 1 joint, got {n}")
    rng = random.Random(seed)

    def length():
        return sp.Rational(rng.randint(0, 50), 100)

    dh, masses, coms, inertias = [], [], [], []
    for _ in range(n):
        dh.append([length(), length(), sp.pi / 2 * rng.choice([-1, 0, 1]), 0])
        mass = sp.Rational(rng.randint(5, 100), 10)
        masses.append(mass)
        coms.append([sp.Rational(rng.randint(-10, 10), 100) for _ in range(3)])
        bx, by, bz = (sp.Rational(rng.randint(2, 40), 100) for _ in range(3))
        box = sp.diag(by**2 + bz**2, bx**2 + bz**2, bx**2 + by**2) * mass / 12
        rotation = _random_rotation(rng)
        inertias.append((rotation * box * rotation.T).tolist())
    return robot_from_rows(f"random {n}-link (seed {seed})", dh, masses, coms, inertias,
                           gravity=GRAVITY, convention=convention)




__all__ = [
    "arte", "ARTE_COMS", "ARTE_DH", "ARTE_INERTIAS", "ARTE_MASSES", "COMS", "datasheet", "DATASHEET_DH",
    "GAZEBO_COMS", "GAZEBO_INERTIAS", "gazebo_irb140", "GAZEBO_JOINT_AXES", "GAZEBO_JOINT_ORIGINS", "GAZEBO_MASSES",
    "GRAVITY", "INERTIAS", "IRB140_LIMITS", "IRB140_LIMITS_DEG", "IRB140_SILHOUETTE", "IRB140_SPEED_LIMITS",
    "MASSES", "panda", "PANDA_DH", "PANDA_INERTIAS", "PANDA_LIMITS", "PANDA_MASSES", "PANDA_SPEED_LIMITS", "paper",
    "PAPER_DH", "PAPER_FIGURES", "planar_2link", "random_chain", "RTB_COMS", "RTB_DH", "RTB_INERTIAS", "rtb_irb140",
    "RTB_MASSES", "segment_midpoints", "zero_pose_frames",
]
