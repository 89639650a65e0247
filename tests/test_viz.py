"""meshcat: the visual model, a real server on loopback, the offline page in a real headless browser."""

import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

from irb140.kinematics import forward_kinematics
from irb140.arms import datasheet, gazebo_irb140, paper
from irb140.robot import payload, with_payload
from irb140.plots import link_path
from irb140.trajectory import demo_trajectory
from irb140.viz import COLOURS, has_datasheet_geometry, silhouette_parts, Viewer, visual_parts

from conftest import listening_addresses, stack_processes

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def viewer():
    with Viewer(datasheet()) as live:
        yield live


def test_server_listens_on_loopback_only(viewer):
    addresses = listening_addresses([viewer.process.pid])
    assert len(addresses) >= 2, addresses  # ZMQ and the web server
    assert all(address.startswith("127.0.0.1:") for address in addresses), addresses
    assert viewer.web_url.startswith("http://127.0.0.1:")


def test_visual_frames_are_the_kinematic_frames(viewer, rng):
    q = rng.uniform(-1, 1, 6)
    np.testing.assert_allclose(viewer.frames(q), forward_kinematics(datasheet(), q))


def test_visual_model_has_a_body_per_link_and_a_cylinder_per_joint():
    for robot in (datasheet(), paper()):
        parts = visual_parts(robot)
        kinds = [kind for _, _, kind, _, _ in parts]
        assert kinds.count("joint") == 6 and kinds.count("tool") == 1 and kinds.count("base") == 1
        assert 1 <= kinds.count("link") <= 6
    # the datasheet's upper arm is a 0.36 m body; the paper's Table I has no such link
    lengths = {name: size[0] for _, name, kind, size, _ in visual_parts(datasheet()) if kind == "link"}
    assert lengths["link 2"] == pytest.approx(0.36)
    assert "link 2" in {name for _, name, kind, _, _ in visual_parts(paper()) if kind == "link"}


def distance_to_polyline(point, points):
    best = np.inf
    for start, end in zip(points[:-1], points[1:]):
        direction = end - start
        t = np.clip((point - start) @ direction / max(direction @ direction, 1e-18), 0, 1)
        best = min(best, np.linalg.norm(point - (start + t * direction)))
    return best


def test_the_silhouette_moves_with_the_links_that_carry_it(rng):
    """Every housing stays beside the part of the arm it belongs to, in any pose: its centre is
    within 0.2 m of the kinematic chain (the upper arm sits 0.14 m beside it, as on the real arm),
    and the links beyond the wrist stay within 0.1 m of the wrist centre."""
    robot = datasheet()
    parts = silhouette_parts(robot)
    assert {"foot", "shoulder housing", "upper arm", "forearm housing", "wrist motor housing", "wrist",
            "flange"} <= {name for _, name, _, _, _ in parts}
    for q in [np.zeros(6), *rng.uniform(-2.5, 2.5, (6, 6))]:
        frames = forward_kinematics(robot, q)
        chain = link_path(robot, frames)
        for node, name, kind, size, local in parts:
            centre = (frames[node] @ local)[:3, 3]
            assert distance_to_polyline(centre, chain) < 0.2, (name, q)
            if node >= 5:
                assert np.linalg.norm(centre - frames[4][:3, 3]) < 0.1, (name, q)
    # at home the upper arm box spans shoulder to elbow, upright
    upper_arm = next(local for node, name, _, _, local in parts if name == "upper arm")
    home = forward_kinematics(robot, np.zeros(6))
    np.testing.assert_allclose((home[2] @ upper_arm)[:3, 3], [0.07, -0.14, 0.532], atol=1e-12)


def test_the_silhouette_fits_the_datasheet_geometry_only_and_draws_a_payload():
    assert has_datasheet_geometry(datasheet()) and has_datasheet_geometry(gazebo_irb140())
    assert has_datasheet_geometry(with_payload(datasheet(), payload(6)))
    assert not has_datasheet_geometry(paper())
    with pytest.raises(ValueError, match="style='sticks'"):
        silhouette_parts(paper())
    with pytest.raises(ValueError, match="style"):
        Viewer(datasheet(), style="cad")
    with pytest.raises(ValueError, match="load"):
        Viewer(paper(), load=payload(6))
    load = payload(6, com=[0, 0, 0.08])
    cube = [(node, size, local) for node, name, _, size, local in silhouette_parts(datasheet(), load) if name == "payload"]
    assert len(cube) == 1
    node, size, local = cube[0]
    assert node == 6 and size[0] == pytest.approx((6 / 2700) ** (1 / 3))  # 0.13 m of aluminium
    np.testing.assert_allclose(local[:3, 3], [0, 0, 0.08])


@pytest.mark.skipif(CHROMIUM is None, reason="headless Chromium is not installed: `apt-get install chromium` "
                    "(as .ci/run does) to render the silhouette in a real browser")
def test_the_silhouette_and_its_payload_render_in_a_real_browser(tmp_path):
    """Screenshots of the offline page: the silhouette shows far more of the arm's orange than the
    sticks do, its dark motor housings and, when attached, the green payload."""
    pose = np.deg2rad([20, 10, -20, 0, 30, 0])
    fractions = {}
    for style, load in (("sticks", None), ("silhouette", payload(6, com=[0, 0, 0.07]))):
        with Viewer(datasheet(), triads=False, style=style, load=load) as live:
            live.show(pose)
            page = live.to_html(tmp_path / f"{style}.html")
        image = render(page, tmp_path / f"{style}.png", 2500)
        fractions[style] = {kind: colour_fraction(image, COLOURS[kind]) for kind in ("link", "payload")}
    assert fractions["silhouette"]["link"] > 2.5 * fractions["sticks"]["link"], fractions
    assert fractions["silhouette"]["payload"] > 0.002 and fractions["sticks"]["payload"] < 0.0005, fractions


def test_page_is_self_contained(viewer, tmp_path):
    viewer.show(np.zeros(6))
    page = viewer.to_html(tmp_path / "robot.html").read_text()
    assert len(page) > 100_000
    external = re.findall(r"(?:src|href)\s*=\s*[\"'](?:https?:)?//", page)
    assert not external, external
    assert "http://" not in page.split("<script")[0]


def render(page: Path, out: Path, budget_ms: int) -> np.ndarray:
    """A screenshot of ``page`` in headless Chromium (software WebGL), as an RGB array."""
    import matplotlib.image

    with tempfile.TemporaryDirectory() as profile:
        subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
                        "--enable-unsafe-swiftshader", "--disable-quic", "--no-first-run",
                        "--disable-background-networking", "--disable-component-update", "--disable-sync",
                        f"--user-data-dir={profile}", "--window-size=800,600",
                        f"--virtual-time-budget={budget_ms}", f"--screenshot={out}", page.as_uri()],
                       check=True, capture_output=True, timeout=120, env={**os.environ, "HOME": profile})
    return matplotlib.image.imread(out)[:, :, :3]


def colour_fraction(image: np.ndarray, colour: int, tolerance: float = 0.25) -> float:
    """The fraction of pixels near ``colour`` in hue (lit surfaces vary in brightness)."""
    target = np.array([(colour >> 16) & 255, (colour >> 8) & 255, colour & 255]) / 255
    pixels = image.reshape(-1, 3)
    norms = np.linalg.norm(pixels, axis=1) * np.linalg.norm(target)
    cosine = pixels @ target / np.maximum(norms, 1e-9)
    saturated = pixels.max(axis=1) - pixels.min(axis=1) > 0.15
    return float(np.mean((cosine > 1 - tolerance * 0.1) & saturated))


@pytest.mark.skipif(CHROMIUM is None, reason="headless Chromium is not installed: `apt-get install chromium` "
                    "(as .ci/run does) to render the exported page in a real browser")
def test_exported_animation_renders_the_robot_in_a_real_browser(viewer, tmp_path):
    viewer.animate(demo_trajectory(rate=50))
    page = viewer.to_html(tmp_path / "animation.html")
    early = render(page, tmp_path / "early.png", 300)
    late = render(page, tmp_path / "late.png", 2500)
    assert viewer.style == "silhouette"  # the default for the datasheet geometry
    assert colour_fraction(early, COLOURS["link"]) > 0.015  # the orange housings are on screen (about 3 %)
    assert np.mean(np.abs(early - late) > 0.1) > 0.01  # the arm moved between the two times


def test_no_server_survives_close():
    before = set(stack_processes())
    live = Viewer(paper(), triads=False)
    pid = live.process.pid
    assert pid in stack_processes() or listening_addresses([pid])
    live.close()
    live.close()  # twice is fine
    assert set(stack_processes()) - before == set()


def test_a_closed_viewer_says_so_instead_of_waiting_forever(tmp_path):
    import threading
    from irb140.meshcat_server import ViewerError
    closed = Viewer(paper(), triads=False)
    closed.close()
    outcome = {}

    def use_it():
        for name, call in (("show", lambda: closed.show(np.zeros(6))),
                           ("to_html", lambda: closed.to_html(tmp_path / "x.html")),
                           ("animate", lambda: closed.animate(demo_trajectory(rate=10.0)))):
            try:
                call()
                outcome[name] = "returned"
            except ViewerError as error:
                outcome[name] = str(error)
    worker = threading.Thread(target=use_it, daemon=True)
    worker.start()
    worker.join(10)
    assert not worker.is_alive(), "a call on a closed viewer blocked"
    assert all("this viewer is closed" in text for text in outcome.values()) and len(outcome) == 3, outcome
    assert not (tmp_path / "x.html").exists()


def test_a_viewer_whose_server_died_says_so(tmp_path):
    from irb140.meshcat_server import ViewerError
    with Viewer(paper(), triads=False) as orphan:
        orphan.process.kill()
        orphan.process.wait()
        with pytest.raises(ViewerError, match="meshcat server has stopped"):
            orphan.show(np.zeros(6))


def test_to_html_refuses_an_empty_name_or_a_folder(viewer, tmp_path):
    with pytest.raises(ValueError, match="empty file name"):
        viewer.to_html("")
    with pytest.raises(IsADirectoryError, match="is a directory"):
        viewer.to_html(tmp_path)


def test_viewer_mode_is_inline_on_hosted_jupyter_or_when_asked():
    from irb140.viz import viewer_mode
    assert viewer_mode({}) == "live"
    for hosted in ({"JUPYTERHUB_SERVICE_PREFIX": "/user/a/"}, {"BINDER_SERVICE_HOST": "x"}, {"COLAB_RELEASE_TAG": "r"}):
        assert viewer_mode(hosted) == "inline"
    assert viewer_mode({"IRB140_VIEWER": "inline"}) == "inline"
    assert viewer_mode({"IRB140_VIEWER": "live", "JUPYTERHUB_SERVICE_PREFIX": "/"}) == "live"


def test_live_cell_points_at_the_server_and_inline_cell_carries_the_whole_scene(viewer):
    live = viewer.jupyter_cell(mode="live")._repr_html_()
    assert "127.0.0.1" in live and "srcdoc" not in live
    inline = viewer.jupyter_cell(height=300, mode="inline")._repr_html_()
    assert inline.startswith("<iframe srcdoc=") and "127.0.0.1:" not in inline and len(inline) > 100_000
    with pytest.raises(ValueError, match="mode"):
        viewer.jupyter_cell(mode="iframe")


@pytest.mark.skipif(CHROMIUM is None, reason="headless Chromium is not installed: `apt-get install chromium` "
                    "(as .ci/run does) to render the inline viewer in a real browser")
def test_inline_cell_renders_the_robot_with_no_server_running(tmp_path):
    with Viewer(datasheet(), style="sticks") as live:  # the sticks show the blue joints
        live.show(np.deg2rad([30, 20, -40, 10, 50, 0]))
        cell = live.jupyter_cell(height=560, mode="inline")._repr_html_()
    page = tmp_path / "notebook_output.html"  # what a notebook's output area holds, the server now gone
    page.write_text(f"<!DOCTYPE html><html><body style='margin:0'>{cell}</body></html>")
    image = render(page, tmp_path / "inline.png", 2500)
    assert colour_fraction(image, COLOURS["link"]) > 0.004
    assert colour_fraction(image, COLOURS["joint"]) > 0.005


def test_stick_figure_draws_link_1_as_the_column_then_its_offset():
    from irb140.plots import link_path
    from irb140.robot import to_modified
    robot = datasheet()
    frames = forward_kinematics(robot, np.zeros(6))
    path = link_path(robot, frames)
    np.testing.assert_allclose(path[:3], [[0, 0, 0], [0, 0, 0.352], [0.07, 0, 0.352]], atol=1e-12)
    assert len(path) == 2 * robot.dof + 1
    # in both conventions the path ends at the flange (the last frame origin)
    modified = to_modified(robot)
    for r in (robot, modified):
        points = link_path(r, forward_kinematics(r, np.deg2rad([30, 20, -40, 10, 50, 0])))
        np.testing.assert_allclose(points[-1], forward_kinematics(r, np.deg2rad([30, 20, -40, 10, 50, 0]))[-1][:3, 3])


def test_a_server_that_stalls_before_printing_its_address_is_stopped_within_the_timeout():
    import time
    from irb140.meshcat_server import ViewerError, start_server
    started = time.monotonic()
    with pytest.raises(ViewerError, match="printed no address within 2 s"):
        start_server(timeout=2.0, command=[sys.executable, "-c", "import time; time.sleep(120)"])
    assert time.monotonic() - started < 10  # it used to wait for ever in a blocking read
    assert not [line for line in subprocess.run(["ps", "-eo", "args"], capture_output=True, text=True).stdout.splitlines()
                if "time.sleep(120)" in line and "ps -eo" not in line]


def test_bad_viewer_arguments_are_clear_errors_naming_the_argument(viewer):
    from irb140.trajectory import Trajectory
    with pytest.raises(ValueError, match="load: expected a payload"):
        Viewer(datasheet(), load=6)
    with pytest.raises(ValueError, match="q: expected numbers"):
        viewer.show("abc")
    with pytest.raises(ValueError, match="q: expected one pose"):
        viewer.show(np.zeros((6, 2)))
    with pytest.raises(ValueError, match="max_rate"):
        viewer.animate(demo_trajectory(rate=20.0), max_rate=0)
    empty = Trajectory(np.zeros(0), *(np.zeros((6, 0)) for _ in range(3)))
    with pytest.raises(ValueError, match="trajectory: needs at least one sample"):
        viewer.animate(empty)
    viewer.show(np.zeros(6))  # and the viewer still works


def test_a_viewer_in_a_script_prints_where_to_look():
    script = "from irb140.viz import Viewer\nfrom irb140.arms import planar_2link\nViewer(planar_2link()).close()\n"
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert re.search(r"meshcat viewer at http://127\.0\.0\.1:\d+/static/", result.stdout), result.stdout


def test_a_ghost_follows_its_own_motion_beside_the_arm(viewer):
    from dataclasses import replace as replaced
    actual = demo_trajectory(rate=20.0)
    desired = replaced(actual, q=actual.q + np.deg2rad(5.0))
    animation = viewer.animate(actual, ghost=desired, play=False)
    clips = {path.lower(): clip for path, clip in animation.clips.items()}
    ghost = sorted(p for p in clips if "/robot ghost/frame" in p)
    assert len(ghost) == 7 and len([p for p in clips if "/robot/frame" in p]) == 7, sorted(clips)[:4]
    # each copy keeps its own motion: the ghost's frame 6 is the desired pose, not the actual one
    first = clips[next(p for p in ghost if p.endswith("frame 6"))].tracks["position"].values[0]
    expected = forward_kinematics(viewer.robot, desired.q[:, 0])[-1][:3, 3]
    np.testing.assert_allclose(first, expected, atol=1e-9)
    with pytest.raises(ValueError, match="ghost.q: shape"):
        viewer.animate(actual, ghost=replaced(actual, q=actual.q[:, :5]))


TWO_OBJECTS = """# Blender 3.6
mtllib hand.mtl
o palm
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
usemtl dark
f 1 2 3 4
o finger
v 0 0 1
v 1 0 1
vt 0.5 0.5
vn 0 0 1
usemtl light
f 5/1/1 6/1/1 -5/1/1
"""
"""A Blender OBJ of two objects with different attributes (the second has texture coordinates and
normals), which meshcat's own loader cannot merge and so draws nothing of."""


def test_an_obj_of_several_objects_is_drawn_whole_and_a_mesh_that_cannot_be_drawn_is_said(tmp_path):
    import meshcat.geometry as g
    from irb140.viz import mesh_geometry, UndrawnVisualWarning
    (tmp_path / "hand.obj").write_text(TWO_OBJECTS)
    geometry = mesh_geometry(tmp_path / "hand.obj")
    assert isinstance(geometry, g.TriangularMeshGeometry)  # not meshcat's ObjMeshGeometry, which the browser merges
    assert geometry.faces.tolist() == [[0, 1, 2], [0, 2, 3], [4, 5, 1]] and geometry.vertices.shape == (6, 3)
    (tmp_path / "empty.obj").write_text("o nothing\nv 0 0 0\n")
    (tmp_path / "broken.obj").write_text("v 0 0 0\nf 1 2 3\n")
    (tmp_path / "scan.ply").write_text("ply\n")
    for name, reason in (("empty.obj", "it has no faces"), ("broken.obj", "line 2: a face corner is not one of the 1"),
                         ("scan.ply", "draws .stl, .dae and .obj meshes, not .ply")):
        with pytest.warns(UndrawnVisualWarning, match=f"visual 'hand': mesh .*{name} is not drawn: .*{reason}"):
            assert mesh_geometry(tmp_path / name, "hand") is None


def test_a_urdf_s_material_colours_are_drawn_and_written_back():
    from irb140.urdf import robot_from_urdf, to_urdf, urdf_visual_parts
    from irb140.viz import part_material
    text = """<robot name="coloured"><material name="signal"><color rgba="1 0.5 0 1"/></material>
      <link name="base"><visual><geometry><box size="0.1 0.1 0.1"/></geometry><material name="signal"/></visual></link>
      <joint name="j1" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/></joint>
      <link name="arm"><inertial><mass value="1"/><origin xyz="0.2 0 0"/>
          <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
        <visual><geometry><sphere radius="0.05"/></geometry><material name="glass"><color rgba="0 0 1 0.25"/></material></visual>
        <visual><geometry><sphere radius="0.02"/></geometry></visual></link></robot>"""
    parts = urdf_visual_parts(text)
    assert [part[5] for part in parts] == [(1.0, 0.5, 0.0, 1.0), (0.0, 0.0, 1.0, 0.25), None]
    materials = [part_material(part[2], part[5]) for part in parts]
    assert [hex(m.color) for m in materials] == ["0xff8000", "0xff", "0xe8731a"]  # the last: a link's own colour
    assert materials[1].opacity == 0.25 and materials[1].transparent
    back = urdf_visual_parts(to_urdf(robot_from_urdf(text), parts=parts))
    assert [part[5] for part in back] == [part[5] for part in parts]
