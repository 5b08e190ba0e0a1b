"""robodyn.viewer: the browser viewer (viser), checked in a real headless Chromium.

The page is loaded in headless Chromium (tests/python/_chromium.py: the DevTools protocol
over a pipe, WebGL on SwiftShader, the network off but for this machine), which stays
connected while the test moves the robot, and its screenshots are checked by pixels: the
robot's colours inside the region where the camera projects the robot's joints and link
frames, and different pictures for different configurations. The screenshots are kept in
target/viewer/ for a person to look at. Without viser the module's tests skip, without
Chromium the screenshot tests skip; the URDF parsing and mesh lookup run without either.
"""

from __future__ import annotations

import importlib.util
import math
import os
import pickle
import socket
import sys
import warnings
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import robot_data

import robodyn
from robodyn import control, models, trajectory, viewer

import _chromium

ROOT = Path(__file__).resolve().parents[2]
SHOTS = ROOT / "target" / "viewer"
SIZE = (960, 640)  # the browser window, pixels
PANDA_URDF = "panda_description/urdf/panda.urdf"


def robots_dir() -> str | None:
    return robot_data.robots_dir(PANDA_URDF)

def optional(missing: bool, reason: str):
    """Skips a test when ``missing``; with ROBODYN_REQUIRE_OPTIONAL=1 (the main run of
    scripts/test.sh) the test fails instead."""
    if missing and os.environ.get("ROBODYN_REQUIRE_OPTIONAL", "") not in ("", "0"):

        def fail(test):
            def failing(*args, **kwargs):
                pytest.fail(f"{reason}, required when ROBODYN_REQUIRE_OPTIONAL is set", pytrace=False)

            failing.__name__ = test.__name__
            return failing

        return fail
    return pytest.mark.skipif(missing, reason=reason)


needs_viser = optional(importlib.util.find_spec("viser") is None, "needs viser (pip install 'robodyn[viewer]')")
needs_browser = optional(
    _chromium.find() is None or importlib.util.find_spec("PIL") is None, "needs Chromium (apt-get install chromium) and Pillow"
)


@pytest.fixture
def browser():
    with _chromium.Browser(SIZE) as b:
        yield b


def shot(browser, name: str, ready, timeout: float = 90.0, stable: bool = True) -> np.ndarray:
    """The page once ``ready(image)`` holds (a busy machine decodes meshes slowly) and, with
    ``stable``, has stopped changing; saved as target/viewer/<name>.png."""
    image = browser.wait_for(ready, timeout=timeout, path=SHOTS / f"{name}.png", stable=stable)
    assert ready(image), f"the page never showed what was expected; see {SHOTS / (name + '.png')}"
    return image


def differs(reference: np.ndarray, at_least: float = 0.01):
    """A predicate: at least ``at_least`` of the pixels differ clearly from ``reference``."""
    return lambda image: (np.abs(image.astype(int) - reference.astype(int)).max(axis=2) > 40).mean() > at_least


def both(*predicates):
    return lambda image: all(p(image) for p in predicates)


def project(v: viewer.Viewer, points: np.ndarray) -> np.ndarray:
    """Pixel coordinates (x right, y down) of base-frame points, for the viewer's initial
    camera (a pinhole with viser's vertical field of view) in a SIZE window."""
    cam = v._server.initial_camera
    eye, target, up = (np.asarray(a, dtype=float) for a in (cam.position, cam.look_at, cam.up))
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    true_up = np.cross(right, forward)
    d = points - eye
    x, y, z = d @ right, d @ true_up, d @ forward
    assert np.all(z > 0), "points behind the camera"
    t = math.tan(cam.fov / 2)
    w, h = SIZE
    ndc_x, ndc_y = x / (z * t * (w / h)), y / (z * t)
    return np.stack([(ndc_x + 1) / 2 * w, (1 - ndc_y) / 2 * h], axis=1)


def robot_region(v: viewer.Viewer, q, margin: float = 0.15) -> tuple[slice, slice]:
    """The rows and columns of the window around the projected joint origins, link frames
    and base, with a margin of ``margin`` times the window's width."""
    points = viewer._skeleton(v.robot, q).points()
    px = project(v, points)
    lo, hi = px.min(axis=0), px.max(axis=0)
    pad = margin * max(SIZE)
    x0, y0 = np.maximum(lo - pad, 0).astype(int)
    x1, y1 = np.minimum(hi + pad, SIZE).astype(int)
    return slice(y0, y1), slice(x0, x1)


def page_notices(image: np.ndarray) -> np.ndarray:
    """A mask of the page's own notices: the software-rendering notice (top left), the
    minimised panel (top right) and the orientation axes (bottom left)."""
    mask = np.zeros(image.shape[:2], dtype=bool)
    mask[:170, :340] = True
    mask[:70, -420:] = True
    mask[-90:, :90] = True
    return mask


def coloured(image: np.ndarray, rgb, tol: float = 0.5) -> np.ndarray:
    """Pixels whose colour is a shade of ``rgb`` (the same chromaticity, any brightness
    from the lighting): the angle between the colours' directions below ``tol`` radians,
    and not near white or black."""
    img = image.astype(float)
    ref = np.asarray(rgb, dtype=float)
    norm = np.linalg.norm(img, axis=2) + 1e-9
    cos = (img @ ref) / (norm * np.linalg.norm(ref))
    spread = img.max(axis=2) - img.min(axis=2)
    return (np.arccos(np.clip(cos, -1, 1)) < tol) & (spread > 40)


def greys(image: np.ndarray, below: int = 215) -> np.ndarray:
    """Grey pixels darker than the page's white (the Panda's white and dark grey shells)."""
    img = image.astype(int)
    return (img.max(axis=2) - img.min(axis=2) < 25) & (img.max(axis=2) < below)


def assert_robot_in_region(v, q, image, mask, at_least: int, share: float = 0.9) -> None:
    mask = mask & ~page_notices(image)
    rows, cols = robot_region(v, q)
    inside = mask[rows, cols].sum()
    total = mask.sum()
    assert inside >= at_least, f"{inside} pixels of the robot's colours where the robot should be (expected ≥ {at_least})"
    assert inside >= share * total, f"only {inside} of {total} pixels of the robot's colours are in the robot's region"


def drawn(image: np.ndarray) -> bool:
    """Whether the kinematic figure has been drawn (some pixels of the links' colour)."""
    return coloured(image, viewer._LINK_COLOUR).sum() > 500


def meshes_drawn(image: np.ndarray) -> bool:
    """Whether the meshes have been drawn (grey pixels outside the page's notices)."""
    outside = ~page_notices(image)
    return (greys(image, below=235) & outside).sum() > 8000 and (greys(image, below=140) & outside).sum() > 200


def start(robot, **kw) -> viewer.Viewer:
    return viewer.Viewer(robot, port=0, grid=False, controls=False, verbose=False, **kw)


# --------------------------------------------------------------------------------------
# Without viser or a browser: the URDF's visuals and where meshes are found


BOX_URDF = """<robot name="boxes">
  <material name="teal"><color rgba="0 0.5 0.5 1"/></material>
  <link name="base"><visual><origin xyz="0 0 0.05"/><geometry><box size="0.2 0.2 0.1"/></geometry>
    <material name="teal"/></visual></link>
  <link name="arm">
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.2" rpy="0 0 0"/><geometry><cylinder radius="0.03" length="0.4"/></geometry>
      <material name="red"><color rgba="0.9 0.1 0.1 1"/></material></visual>
    <visual><origin xyz="0 0 0.4"/><geometry><sphere radius="0.05"/></geometry></visual>
    <visual><geometry><mesh filename="package://nowhere/meshes/arm.stl" scale="0.001 0.001 0.001"/></geometry></visual>
    <visual><geometry><mesh filename="package://nowhere/meshes/arm.stl"/></geometry></visual>
  </link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><origin xyz="0 0 0.1"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="10" velocity="1"/></joint>
</robot>"""


def test_urdf_visuals_are_read_with_their_origins_sizes_and_colours():
    visuals = viewer._parse_visuals(BOX_URDF)
    kinds = [(v.link, v.kind) for v in visuals]
    assert kinds == [("base", "box"), ("arm", "cylinder"), ("arm", "sphere"), ("arm", "mesh"), ("arm", "mesh")]
    box, cyl, sphere, mesh, _ = visuals
    assert box.size == (0.2, 0.2, 0.1) and box.rgba == (0.0, 0.5, 0.5, 1.0)  # a named material
    assert cyl.size == (0.03, 0.4) and cyl.rgba == (0.9, 0.1, 0.1, 1.0)  # an inline colour
    assert sphere.rgba is None and np.allclose(sphere.origin[:3, 3], [0, 0, 0.4])
    assert mesh.filename == "package://nowhere/meshes/arm.stl" and mesh.size == (0.001,) * 3


def test_urdf_origin_rpy_is_rz_ry_rx():
    rpy = (0.3, -0.4, 1.1)
    xml = f'<robot name="r"><link name="a"><visual><origin rpy="{rpy[0]} {rpy[1]} {rpy[2]}"/><geometry><sphere radius="1"/></geometry></visual></link></robot>'
    R = viewer._parse_visuals(xml)[0].origin[:3, :3]

    def rot(axis, a):
        c, s = math.cos(a), math.sin(a)
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        m = np.eye(3)
        m[i, i] = m[j, j] = c
        m[i, j], m[j, i] = -s, s
        return m

    assert np.allclose(R, rot(2, rpy[2]) @ rot(1, rpy[1]) @ rot(0, rpy[0]))
    w, x, y, z = viewer._wxyz(R)
    Rq = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    assert np.allclose(Rq, R)


def test_malformed_urdf_numbers_name_the_element():
    xml = '<robot name="r"><link name="a"><visual><geometry><box size="1 2"/></geometry></visual></link></robot>'
    with pytest.raises(ValueError, match=r'link "a": <box> size: expected 3 finite numbers, got .1 2.'):
        viewer._parse_visuals(xml)


def test_mesh_names_resolve_like_pinocchio(tmp_path):
    pkg = tmp_path / "share" / "my_robot"
    (pkg / "meshes").mkdir(parents=True)
    (pkg / "urdf").mkdir()
    mesh = pkg / "meshes" / "link.stl"
    mesh.write_bytes(b"solid x\nendsolid x\n")
    urdf_dir = str(pkg / "urdf")
    found = os.path.normpath(str(mesh))
    # package:// against package_dirs (dir/pkg/path), the package itself, and the directories above the URDF
    assert viewer._resolve_mesh("package://my_robot/meshes/link.stl", None, [str(tmp_path / "share")]) == found
    assert viewer._resolve_mesh("package://my_robot/meshes/link.stl", None, [str(pkg)]) == found
    assert viewer._resolve_mesh("package://my_robot/meshes/link.stl", urdf_dir, []) == found
    # relative to the URDF's directory, and file:// and absolute names
    assert viewer._resolve_mesh("../meshes/link.stl", urdf_dir, []) == found
    assert viewer._resolve_mesh(f"file://{mesh}", None, []) == found
    assert viewer._resolve_mesh("package://other/meshes/link.stl", urdf_dir, []) is None


def test_from_urdf_records_its_file_and_equal_robots_find_it(tmp_path):
    path = tmp_path / "boxes.urdf"
    path.write_text(BOX_URDF)
    robot = robodyn.Robot.from_urdf(str(path))
    assert viewer._source_of(robot)[0] == str(path)
    twin = robodyn.Robot.from_urdf_string(BOX_URDF)  # the same model from the text
    assert twin == robot
    assert viewer._source_of(twin)[1] == BOX_URDF
    assert viewer._source_of(models.puma560()) == (None, None)


def test_a_missing_viser_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "viser", None)
    with pytest.raises(ImportError, match=r"robodyn\[viewer\]"):
        viewer.Viewer(models.two_link())


# --------------------------------------------------------------------------------------
# With viser: the server, its scene and its inputs


@needs_viser
def test_viewer_binds_this_machine_only_and_closes(tmp_path):
    with start(models.puma560()) as v:
        assert v.url == f"http://127.0.0.1:{v.port}" and v.host == "127.0.0.1"
        with socket.create_connection(("127.0.0.1", v.port), timeout=5):
            pass
        others = {a[4][0] for a in socket.getaddrinfo(socket.gethostname(), None, socket.AF_INET)} - {"127.0.0.1"}
        for address in sorted(a for a in others if not a.startswith("127.")):
            with pytest.raises(OSError):
                socket.create_connection((address, v.port), timeout=2).close()
    assert v.closed
    with pytest.raises(OSError):
        socket.create_connection(("127.0.0.1", v.port), timeout=2).close()
    v.close()  # idempotent
    with pytest.raises(RuntimeError, match="closed"):
        v.display(np.zeros(6))


@needs_viser
def test_bad_arguments_name_the_argument():
    robot = models.puma560()
    for kwargs, message in [
        ({"port": -1}, r"port: expected None or a port number in 0\.\.65535, got -1"),
        ({"port": "80"}, r"port: expected None or a port number"),
        ({"host": ""}, r"host: expected an address"),
        ({"open": "yes"}, r"open: expected True or False, got 'yes'"),
        ({"package_dirs": 3}, r"package_dirs: expected a directory or a list of directories, got 3"),
        ({"urdf": "/nonexistent.urdf"}, r"urdf: expected the path of a URDF file"),
        ({"q": np.zeros(4)}, r"q: expected shape \(6,\), got \(4,\)"),
    ]:
        with pytest.raises(ValueError, match=message):
            viewer.Viewer(robot, verbose=False, **kwargs)
    with start(robot) as v:
        with pytest.raises(ValueError, match=r"q: expected shape \(6,\), got \(2, 6\)"):
            v.display(np.zeros((2, 6)))
        with pytest.raises(ValueError, match=r"q: expected finite numbers"):
            v.display([0, 0, np.nan, 0, 0, 0])
        with pytest.raises(ValueError, match=r"points: expected an array of shape \(N, 3\)"):
            v.show_path(np.zeros((5, 2)))
        with pytest.raises(ValueError, match=r"link: expected one of the robot's link names"):
            v.show_wrench("hand", np.zeros(6))
        with pytest.raises(ValueError, match=r"wrench: expected 6 finite numbers"):
            v.show_wrench(None, np.zeros(3))
        with pytest.raises(ValueError, match=r"speed: expected a positive number, got 0"):
            v.play(robot.simulate(np.zeros(6), np.zeros(6), 0.01, dt=0.01), speed=0)
        with pytest.raises(ValueError, match=r"result: expected a SimulationResult"):
            v.play(np.zeros((3, 6)))


@needs_viser
def test_a_missing_mesh_is_one_warning_and_its_link_a_primitive(tmp_path):
    path = tmp_path / "boxes.urdf"
    path.write_text(BOX_URDF)
    robot = robodyn.Robot.from_urdf(str(path))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with start(robot) as v:
            assert v.missing_meshes == ["package://nowhere/meshes/arm.stl"]
            assert v._skeleton_parts is not None and v._skeleton_parts["spheres"]  # the stand-in
            v.display([0.5])
    mesh_warnings = [w for w in caught if issubclass(w.category, viewer.MeshWarning)]
    assert len(mesh_warnings) == 1
    assert "package://nowhere/meshes/arm.stl" in str(mesh_warnings[0].message) and "arm" in str(mesh_warnings[0].message)


@needs_viser
def test_overlays_follow_the_robot():
    robot = models.puma560()
    q = np.array(models.PUMA560_QN)
    with start(robot, frames=True, com=True) as v:
        v.display(q)
        assert np.allclose(v._tool_node.position, robot.forward_kinematics(q)[:3, 3])
        poses = robot.link_poses(q)
        for k, node in enumerate(v._link_nodes):
            assert np.allclose(node.position, poses[k, :3, 3])
        # The centre of mass: the links' centres of mass, weighted by mass.
        m = np.array([robot.link(n)["mass"] for n in robot.link_names])
        c = np.array([poses[k, :3, :3] @ robot.link(n)["com"] + poses[k, :3, 3] for k, n in enumerate(robot.link_names)])
        assert np.allclose(v.center_of_mass(), m @ c / m.sum())
        assert np.allclose(v._com_node.position, v.center_of_mass())
        handle = v.show_wrench(None, [0, 0, -20, 0, 1, 0])
        assert handle is not None and np.allclose(handle.position, robot.link_poses(q)[-1, :3, 3])
        v.display(np.zeros(6))
        assert np.allclose(handle.position, robot.link_poses(np.zeros(6))[-1, :3, 3])
        path = robot.forward_kinematics(np.linspace(np.zeros(6), q, 20))[:, :3, 3]
        assert v.show_path(path) is not None
        v.set_overlays(frames=False, tool_frame=False, com=False)
        assert not v._tool_node.visible and not v._com_node.visible
        assert not any(node.show_axes for node in v._link_nodes)
        assert [s.value for s in v._joint_sliders] == pytest.approx(list(np.zeros(6)), abs=1e-2)


@needs_viser
def test_robot_show_is_the_one_line_entry_point():
    v = models.two_link().show([0.3, 0.4], port=0, verbose=False)
    try:
        assert isinstance(v, viewer.Viewer) and np.allclose(v.q, [0.3, 0.4])
    finally:
        v.close()


# --------------------------------------------------------------------------------------
# A floating base (legged robots, humanoids): q = [x, y, z, qx, qy, qz, qw, joints...]

SOLO12_URDF = "solo_description/robots/solo12.urdf"


def solo12() -> robodyn.FloatingRobot:
    base = robot_data.robots_dir(SOLO12_URDF)
    if base is None:
        pytest.skip("example-robot-data's URDFs not found")
    return robodyn.Robot.from_urdf(os.path.join(base, SOLO12_URDF), floating_base=True)


def far_configuration(robot, seed: int = 3) -> np.ndarray:
    """A random configuration with the base far from the world origin."""
    q = robot.random_configuration(seed=seed)
    q[:3] = [25.0, -12.0, 0.4]
    return q


def node_pose(node) -> np.ndarray:
    """A scene node's pose in its parent's frame, (4, 4)."""
    w, x, y, z = np.asarray(node.wxyz, dtype=float) / np.linalg.norm(node.wxyz)
    T = np.eye(4)
    T[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    T[:3, 3] = node.position
    return T


def base_pose(robot, q) -> np.ndarray:
    """The base's world pose as the robot computes it: a link's pose over its pose in the tree."""
    return robot.link_poses(q)[0] @ np.linalg.inv(robot.fixed_base.link_poses(q[7:])[0])


def assert_posed(v: viewer.Viewer, q) -> None:
    """The viewer shows q: every link frame at the robot's link_poses(q)."""
    assert np.array_equal(v.q, q)
    poses = v.robot.link_poses(q)
    for k, node in enumerate(v._link_nodes):
        assert np.allclose(node_pose(node), poses[k], atol=1e-9), v.robot.link_names[k]


def test_from_urdf_records_a_floating_robots_file(tmp_path):
    path = tmp_path / "boxes.urdf"
    path.write_text(BOX_URDF)
    robot = robodyn.Robot.from_urdf(str(path), floating_base=True)
    assert isinstance(robot, robodyn.FloatingRobot)
    assert viewer._source_of(robot) == (str(path), None)
    assert viewer._source_of(pickle.loads(pickle.dumps(robot))) == (str(path), None)  # equal robots, equal hashes
    assert viewer._source_of(robodyn.Robot.from_urdf_string(BOX_URDF, floating_base=True)) == (None, BOX_URDF)
    # A floating robot made of a loaded tree finds the tree's file.
    other = tmp_path / "other.urdf"
    other.write_text(BOX_URDF.replace('name="boxes"', 'name="other_boxes"'))
    assert viewer._source_of(robodyn.FloatingRobot(robodyn.Robot.from_urdf(str(other)))) == (str(other), None)
    assert viewer._source_of(robodyn.FloatingRobot(models.puma560())) == (None, None)


def test_a_floating_robots_figure_is_its_trees_carried_to_the_base_pose():
    robot = robodyn.FloatingRobot(models.puma560())
    q = far_configuration(robot)
    skel = viewer._skeleton(robot, q)
    tree = viewer._skeleton(robot.fixed_base, q[7:])
    M = base_pose(robot, q)
    assert np.allclose(viewer._base_pose(q), M, atol=1e-12)
    assert np.allclose(skel.link_poses, robot.link_poses(q), atol=1e-12)
    assert np.allclose(skel.joint_poses, M @ tree.joint_poses, atol=1e-12)
    assert np.allclose(skel.axes, tree.axes @ M[:3, :3].T, atol=1e-12)
    assert np.allclose(skel.points()[-1], q[:3])  # the base's origin, not the world's
    for (a, b), (a0, b0) in zip(skel.segments, tree.segments):
        assert np.allclose(a, M[:3, :3] @ a0 + M[:3, 3]) and np.allclose(b, M[:3, :3] @ b0 + M[:3, 3])


@needs_viser
def test_solo12_is_drawn_from_its_meshes_with_its_base_where_q_puts_it():
    robot = solo12()
    assert robot.joint_names[0] == "root_joint" and robot.nq == robot.n + 7 == 19
    with warnings.catch_warnings():
        warnings.simplefilter("error", viewer.MeshWarning)  # every mesh is found and read
        v = start(robot)
    with v:
        assert v.missing_meshes == [] and v._skeleton_parts is None
        assert_posed(v, robot.neutral())  # the default q
        in_file = [vis for vis in viewer._parse_visuals(Path(viewer._source_of(robot)[0]).read_text()) if vis.link in v._link_index]
        assert len(v._visual_nodes) == len(in_file) > 12 and all(vis.kind == "mesh" for vis, _ in v._visual_nodes)
        assert not v._has_tool and not v._tool_node.visible  # a quadruped has no tool frame
        for q in (far_configuration(robot, seed=3), far_configuration(robot, seed=4)):
            v.display(q)
            assert_posed(v, q)
            # Each mesh hangs from its link's frame, at the visual's origin in that frame.
            poses = robot.link_poses(q)
            for vis, node in v._visual_nodes:
                parent = v._link_nodes[v._link_index[vis.link]]
                assert node.name.startswith(parent.name + "/")
                world = node_pose(parent) @ node_pose(node)
                assert np.allclose(world, poses[v._link_index[vis.link]] @ vis.origin, atol=1e-9)
            assert np.allclose(v.center_of_mass(), robot.center_of_mass(q), atol=1e-9)
        with pytest.raises(ValueError, match=r"link: expected one of the robot's link names"):
            v.show_wrench(None, np.zeros(6))  # no tool: the link must be named
        foot = v.show_wrench("FL_FOOT", [0, 0, 20, 0, 0, 0])
        assert np.allclose(foot.position, robot.forward_kinematics(q, link="FL_FOOT")[:3, 3])


@needs_viser
def test_a_base_far_from_the_origin_is_framed_and_has_the_grid_under_it():
    robot = solo12()
    q = far_configuration(robot)
    with viewer.Viewer(robot, q=q, port=0, controls=False, verbose=False) as v:
        cam = v._server.initial_camera
        feet = robot.link_poses(q)[:, :3, 3]
        assert np.linalg.norm(np.asarray(cam.look_at) - feet.mean(axis=0)) < v._size
        assert np.linalg.norm(np.asarray(cam.position) - np.asarray(cam.look_at)) < 5 * v._size
        px = project(v, feet)
        assert np.all((px >= 0) & (px <= SIZE)), px  # every link frame in the picture
        assert np.allclose(v._grid.position, [25.0, -12.0, 0.0])


@needs_viser
def test_a_floating_base_has_sliders_for_its_pose_beside_the_joints():
    robot = solo12()
    q0 = far_configuration(robot)
    with start(robot, q=q0) as v:
        assert [s.label for s in v._base_sliders] == ["x (m)", "y (m)", "z (m)", "roll", "pitch", "yaw"]
        assert [s.label for s in v._joint_sliders] == robot.joint_names[1:]  # no slider for root_joint
        lim = robot.fixed_base.qlim
        assert [(s.min, s.max) for s in v._joint_sliders] == [(lo, hi) for lo, hi in zip(lim[0], lim[1])]
        # The base sliders show q0's base: its position, and the roll-pitch-yaw of its rotation.
        x, y, z, roll, pitch, yaw = (s.value for s in v._base_sliders)
        assert [x, y, z] == pytest.approx(list(q0[:3]), abs=1e-12)
        R0 = base_pose(robot, q0)[:3, :3]
        assert np.allclose(viewer._rpy(roll, pitch, yaw), R0, atol=1e-9)
        # Sliding x moves the base along x and nothing else.
        v._base_sliders[0].value = x + 0.5
        q1 = v.q
        assert q1[0] == pytest.approx(x + 0.5) and np.allclose(q1[1:3], q0[1:3])
        assert np.allclose(base_pose(robot, q1)[:3, :3], R0, atol=1e-9) and np.array_equal(q1[7:], q0[7:])
        assert_posed(v, q1)
        # Sliding the yaw turns the base about the world's z axis.
        v._base_sliders[5].value = yaw + 0.3
        q2 = v.q
        c, s = math.cos(0.3), math.sin(0.3)
        Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        assert np.allclose(base_pose(robot, q2)[:3, :3], Rz @ R0, atol=1e-9)
        assert np.allclose(q2[:3], q1[:3]) and np.array_equal(q2[7:], q0[7:])
        assert np.linalg.norm(q2[3:7]) == pytest.approx(1.0, abs=1e-12)
        # A joint slider moves its joint, the base stays.
        v._joint_sliders[2].value = 0.7
        q3 = v.q
        assert q3[7 + 2] == pytest.approx(0.7) and np.array_equal(q3[:7], q2[:7])
        assert np.allclose(np.delete(q3[7:], 2), np.delete(q0[7:], 2))
        assert_posed(v, q3)
        # display() moves the sliders with the robot.
        v.display(q0)
        assert [s.value for s in v._base_sliders[:3]] == pytest.approx(list(q0[:3]), abs=1e-12)
        assert [s.value for s in v._joint_sliders] == pytest.approx(list(q0[7:]), abs=1e-12)


@needs_viser
def test_a_floating_robots_simulation_and_trajectories_play_with_the_base_moving():
    robot = solo12()
    q0 = robot.neutral()
    q0[2] = 0.5
    v0 = np.zeros(robot.nv)
    v0[[0, 5]] = [1.0, 2.0]  # forwards along x, turning about z, in free fall
    result = robot.simulate(q0, v0, 0.1, dt=0.01)
    assert result.q.shape == (11, robot.nq)
    with robot.show(q0, port=0, verbose=False, controls=False) as v:
        assert isinstance(v, viewer.Viewer)
        shown = v._shown
        v.play(result, speed=1.0)
        assert not v.playing and v._shown - shown >= 2
        assert_posed(v, result.q[-1])
        assert result.q[-1][0] - q0[0] > 0.05  # the base has moved
        assert v._gui_playback["slider"].value == pytest.approx(result.t[-1])
        assert v._base_sliders[0].value == pytest.approx(result.q[-1][0])
        # An (N, nq) trajectory with its times: the geodesic to a far pose.
        q1 = far_configuration(robot)
        path = np.array([robot.interpolate(q0, q1, s) for s in np.linspace(0, 1, 6)])
        v.play(SimpleNamespace(t=np.linspace(0.0, 0.05, 6), q=path), speed=1.0)
        assert_posed(v, path[-1])
        assert np.allclose(base_pose(robot, v.q), base_pose(robot, q1), atol=1e-9) and np.allclose(v.q[7:], q1[7:])


@needs_viser
def test_a_floating_robots_q_has_nq_values_and_a_unit_quaternion():
    robot = solo12()
    q = robot.neutral()
    with pytest.raises(ValueError, match=r"q: expected shape \(19,\), got \(12,\)"):
        viewer.Viewer(robot, q=np.zeros(12), verbose=False)
    with pytest.raises(ValueError, match=r"q: .*unit quaternion"):
        viewer.Viewer(robot, q=np.zeros(19), verbose=False)
    with start(robot) as v:
        for bad, message in [
            (q[7:], r"q: expected shape \(19,\), got \(12,\)"),
            (np.append(q, 0.0), r"q: expected shape \(19,\), got \(20,\)"),
            (np.r_[q[:3], [0, 0, 0, 2.0], q[7:]], r"q: .*unit quaternion.*norm 2"),
        ]:
            with pytest.raises(ValueError, match=message):
                v.display(bad)
        assert np.array_equal(v.q, q)  # nothing shown
        t = np.array([0.0, 0.1])
        with pytest.raises(ValueError, match=r"result: expected q of shape \(N, 19\)"):
            v.play(SimpleNamespace(t=t, q=np.zeros((2, 12))))
        with pytest.raises(ValueError, match=r"result: .*unit quaternion"):
            v.play(SimpleNamespace(t=t, q=np.array([q, np.r_[q[:3], [0, 0, 0, 2.0], q[7:]]])))


# --------------------------------------------------------------------------------------
# The server serves its own page and nothing else


def http_get(port: int, target: str) -> tuple[int, bytes]:
    """A raw HTTP/1.1 GET of ``target`` exactly as written (no client-side normalisation)."""
    with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
        s.sendall(f"GET {target} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nConnection: close\r\n\r\n".encode("latin-1"))
        data = b""
        while True:
            chunk = s.recv(65536)
            if not chunk:
                break
            data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    status = int(head.split(b" ", 2)[1]) if head.startswith(b"HTTP/") else 0
    return status, body


@needs_viser
def test_no_file_outside_the_client_can_be_fetched():
    base = robots_dir()
    if base is None:
        pytest.skip("example-robot-data's URDFs not found")
    urdf = os.path.join(base, PANDA_URDF)
    mesh = os.path.join(base, "panda_description", "meshes", "visual", "link0.dae")
    secret = Path("/etc/passwd").read_bytes()[:64] if os.path.exists("/etc/passwd") else b"root:"
    mesh_head = Path(mesh).read_bytes()[:200]
    with start(robodyn.Robot.from_urdf(urdf)) as v:
        status, page = http_get(v.port, "/")
        assert status == 200 and b"<html" in page.lower()  # the viewer's own page
        rel_mesh = os.path.relpath(mesh, "/")
        targets = [
            "/etc/passwd",
            "//etc/passwd",
            "/../../../../../../etc/passwd",
            "/..%2f..%2f..%2f..%2f..%2f..%2fetc%2fpasswd",
            "/%2e%2e/%2e%2e/%2e%2e/%2e%2e/%2e%2e/%2e%2e/etc/passwd",
            "/%252e%252e/%252e%252e/%252e%252e/%252e%252e/etc/passwd",
            "/.%2e/.%2e/.%2e/.%2e/.%2e/.%2e/etc/passwd",
            "/..\\..\\..\\..\\..\\..\\etc\\passwd",
            "/%2fetc%2fpasswd",
            "/index.html/../../../../../../etc/passwd",
            "/" + rel_mesh,
            "/../../../../../../" + rel_mesh,
            "/%2e%2e/%2e%2e/%2e%2e/%2e%2e/%2e%2e/%2e%2e/" + rel_mesh.replace("/", "%2f"),
            "/panda_description/meshes/visual/link0.dae",
            "/meshes/visual/link0.dae",
            "/link0.dae",
            "/" + PANDA_URDF,
        ]
        for target in targets:
            status, body = http_get(v.port, target)
            assert secret not in body and b"root:x:" not in body, f"{target} returned /etc/passwd"
            assert mesh_head not in body, f"{target} returned a mesh file"
            assert status in (400, 403, 404), f"{target}: HTTP {status}"


# --------------------------------------------------------------------------------------
# In a real browser


@needs_viser
@needs_browser
def test_puma560_in_the_browser_is_drawn_where_it_stands_and_moves_with_q(browser):
    robot = models.puma560()
    qa, qb = np.array(models.PUMA560_QN), np.array([1.2, 0.3, -0.4, 0.5, 1.0, 0.0])
    with start(robot, q=qa) as v:
        browser.goto(v.url)
        a = shot(browser, "puma560_qn", drawn)
        v.display(qb)
        b = shot(browser, "puma560_q2", both(drawn, differs(a)))
        for q, image in ((qa, a), (qb, b)):
            links = coloured(image, viewer._LINK_COLOUR)
            joints = coloured(image, viewer._JOINT_COLOUR, tol=0.35)
            assert_robot_in_region(v, q, image, links, at_least=1500)
            assert_robot_in_region(v, q, image, joints, at_least=500)


@needs_viser
@needs_browser
def test_panda_urdf_in_the_browser_shows_its_meshes_and_moves_with_q(browser):
    base = robots_dir()
    if base is None:
        pytest.skip("example-robot-data's URDFs not found")
    robot = robodyn.Robot.from_urdf(os.path.join(base, PANDA_URDF))
    qa = np.array(models.PANDA_QR + (0.03, 0.03))
    qb = np.array([0.9, 0.4, 0.0, -1.4, 0.0, 1.6, 0.0, 0.01, 0.01])
    with warnings.catch_warnings():
        warnings.simplefilter("error", viewer.MeshWarning)  # every mesh is found and read
        v = start(robot, q=qa)
    with v:
        assert v.missing_meshes == [] and v._skeleton_parts is None
        browser.goto(v.url)
        a = shot(browser, "panda_qr", meshes_drawn)
        v.display(qb)
        b = shot(browser, "panda_q2", both(meshes_drawn, differs(a)))
        for q, image in ((qa, a), (qb, b)):
            # the white shells in the light (light greys) and the dark grey joint caps of
            # the meshes' own materials
            assert_robot_in_region(v, q, image, greys(image, below=235), at_least=8000)
            assert_robot_in_region(v, q, image, greys(image, below=140), at_least=200)


@needs_viser
@needs_browser
def test_a_played_simulation_moves_the_robot_in_the_browser(browser):
    robot = models.puma560()
    q0, q1 = np.array(models.PUMA560_QZ), np.array(models.PUMA560_QN)
    traj = trajectory.quintic(q0, q1, duration=1.0)
    result = robot.simulate(q0, np.zeros(6), 1.0, dt=0.005, torque=control.ComputedTorque(robot, traj, kp=100.0, kd=20.0))
    with start(robot, q=q0) as v:
        browser.goto(v.url)
        before = shot(browser, "puma560_play_start", drawn)
        # In the background, slowed down and over and over: the page changes while it plays.
        v.play(result, speed=0.2, loop=True, wait=False)
        assert v.playing
        during = shot(browser, "puma560_play_during", both(drawn, differs(before)), timeout=30.0, stable=False)
        assert v.playing
        v.pause()
        assert not v.playing
        # Once through in real time: the call returns at the end, the last sample shown.
        shown = v._shown
        v.play(result, speed=1.0)
        assert not v.playing
        assert 10 <= v._shown - shown <= len(result.t) + 1  # real time: fewer frames than samples
        assert np.allclose(v.q, result.q[-1])
        assert v._gui_playback["slider"].value == pytest.approx(result.t[-1])
        after = shot(browser, "puma560_play_end", both(drawn, differs(before)))
        assert_robot_in_region(v, result.q[-1], after, coloured(after, viewer._LINK_COLOUR), at_least=1500)


@needs_viser
def test_demo_viewer_plays_the_puma_run_until_ctrl_c(monkeypatch, capsys):
    from robodyn import cli

    seen = {}
    play = viewer.Viewer.play

    def recording_play(self, result, *args, **kwargs):
        seen["viewer"], seen["result"] = self, result
        return play(self, result, *args, **kwargs)

    def ctrl_c() -> None:
        v = seen["viewer"]
        assert v.playing and not v.closed
        status, page = http_get(v.port, "/")
        assert status == 200
        raise KeyboardInterrupt

    monkeypatch.setattr(viewer.Viewer, "play", recording_play)
    monkeypatch.setattr(cli, "_block", ctrl_c)
    assert cli.main(["demo", "--picture", "none", "--viewer", "--port", "0"]) == 0
    out = capsys.readouterr().out
    assert f"plays at {seen['viewer'].url}" in out and "Ctrl-C stops" in out
    assert seen["viewer"].closed and len(seen["result"].t) == 2001
