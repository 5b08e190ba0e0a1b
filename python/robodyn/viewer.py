"""The robot in 3-D, in a web browser (needs viser: ``pip install 'robodyn[viewer]'``).

:class:`Viewer` starts a local web server and draws the robot in the page it serves;
``robot.show(q)`` is the one-line form::

    viewer = robot.show(q)          # prints the address, e.g. http://127.0.0.1:8080
    viewer.display(q2)              # pose the robot
    viewer.play(result)             # a SimulationResult in real time, with a time slider
    viewer.close()                  # or: with robodyn.viewer.Viewer(robot) as viewer: ...

What is drawn:

- URDF robots: the ``<visual>`` geometry of the file, meshes (STL, DAE, OBJ) and boxes,
  cylinders and spheres, in their colours (the visual's ``<material>`` rgba; a mesh file
  that carries its own materials keeps them unless the URDF gives a colour). The loader
  in the compiled core keeps kinematics and inertias only, so the viewer reads the file
  again: ``Robot.from_urdf(path)`` records where its robot came from (robots are
  immutable and compare by model, so an equal robot, a pickled copy for instance, finds
  the same file), and ``urdf=`` names the file for any other robot (one built by
  ``from_urdf_string``, ``with_tool`` or ``lock_joints``). Mesh file names
  ``package://pkg/path`` and relative names are resolved as Pinocchio does: against the
  URDF file's directory, then each directory of ``package_dirs`` (``dir/pkg/path``, or
  ``dir/path`` when ``dir`` is the package itself), then ``ROS_PACKAGE_PATH``, then the
  directories above the URDF file. A mesh that cannot be found or read gives one
  :class:`MeshWarning` naming the file, and its link is drawn as a sphere and the
  kinematic links from its frame instead.
- DH robots, built-in models and URDF robots without visuals: the kinematic chain, as the
  Robotics Toolbox's PyPlot draws it: links as capsules from each body's frame to the
  next joint and to its link frames, joint axes as short cylinders (revolute; boxes for
  prismatic joints) through the joint origins, the base as a disc.
- Floating robots (:class:`robodyn.FloatingRobot`, legged robots and humanoids): the same
  pictures, with the base where q's first seven values [x, y, z, qx, qy, qz, qw] put it
  in the world; the link frames, the overlays and the floor grid are in the world frame.
  ``Robot.from_urdf(path, floating_base=True)`` records its file too, and
  ``FloatingRobot(robot)`` finds the file of ``robot``.
- Overlays: the link frames (x red, y green, z blue; ``frames=True``), the tool frame
  (``tool_frame=True``, the default), the centre of mass (``com=True``: the mass-weighted
  mean of the links' centres of mass, ``robot.link(name)["com"]`` posed by
  ``link_poses``; a robot without mass shows none), a Cartesian path
  (:meth:`Viewer.show_path`, an (N, 3) array) and wrenches (:meth:`Viewer.show_wrench`,
  [f; m] in base-frame axes, drawn at a link's origin).

The page's panel has a checkbox per overlay, a slider per joint (and, for a floating
base, sliders for its position and roll-pitch-yaw) and, once :meth:`Viewer.play` has been
called, a time slider with play and pause.

Why viser rather than meshcat: meshcat-python (the viewer Pinocchio and Drake long used)
serves a three.js page whose scene is driven by ZeroMQ through a tornado server, and is no
longer developed; viser is maintained, is what Pinocchio now ships
(``pinocchio.visualize.ViserVisualizer``), needs no ZeroMQ, puts GUI controls (sliders,
buttons) in the same page, and works as a plain pip dependency. Its page is a single
bundled file: it loads nothing from the network, and the scene, meshes included, travels
over the page's websocket.

Security: the server binds 127.0.0.1 by default (``host="0.0.0.0"`` opens it to the
network, at your own risk). Its HTTP side serves only viser's bundled client (one page,
its ``..`` segments and other paths refused); mesh files are read by this process and sent
over the websocket, so no file of the machine, the meshes' directories included, can be
fetched by URL. viser's share button (which would open a public tunnel) is hidden. No
browser opens unless ``open=True``.
"""

from __future__ import annotations

import collections
import contextlib
import io
import math
import os
import threading
import time
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._robodyn import FloatingRobot

__all__ = ["Viewer", "MeshWarning", "show"]

_LINK_COLOUR = (70, 110, 170)
_JOINT_COLOUR = (255, 140, 0)
_BASE_COLOUR = (90, 90, 90)
_DEFAULT_VISUAL_COLOUR = (180, 180, 185)
_COM_COLOUR = (200, 0, 200)
_PATH_COLOUR = (220, 30, 30)
_FORCE_COLOUR = (220, 30, 30)
_MOMENT_COLOUR = (30, 90, 220)


class MeshWarning(UserWarning):
    """A mesh file of a URDF visual could not be found or read; its link is drawn as a
    primitive instead."""


def _viser():
    try:
        import viser
    except ImportError as e:
        raise ImportError("robodyn.viewer needs viser: pip install 'robodyn[viewer]'") from e
    return viser


# --------------------------------------------------------------------------------------
# Where URDF robots came from


_SOURCES: "collections.OrderedDict[Any, tuple[str | None, str]]" = collections.OrderedDict()
_SOURCES_KEPT = 64
_SOURCES_LOCK = threading.Lock()


def _record_source(robot, path: str | None, xml: str | None) -> None:
    """Remembers the URDF a robot was loaded from (its path, or its text): the last 64."""
    try:
        with _SOURCES_LOCK:
            _SOURCES.pop(robot, None)
            _SOURCES[robot] = (path, xml)
            while len(_SOURCES) > _SOURCES_KEPT:
                _SOURCES.popitem(last=False)
    except TypeError:  # an unhashable robot: nothing to remember
        pass


def _source_of(robot) -> tuple[str | None, str | None]:
    """(path, text) of the URDF the robot was loaded from, (None, None) if unknown. A
    floating robot made of a loaded one (``FloatingRobot(robot)``) finds its tree's."""
    candidates = [robot, robot.fixed_base] if _is_floating(robot) else [robot]
    for candidate in candidates:
        try:
            with _SOURCES_LOCK:
                found = _SOURCES.get(candidate)
        except TypeError:
            found = None
        if found is not None:
            return found
    return (None, None)


# --------------------------------------------------------------------------------------
# Fixed and floating bases


def _is_floating(robot) -> bool:
    """Whether q starts with a floating base's pose [x, y, z, qx, qy, qz, qw] (a
    FloatingRobot), the tree's joints after it."""
    return isinstance(robot, FloatingRobot)


def _base_pose(q) -> np.ndarray:
    """The floating base's pose in the world, (4, 4), of q[:7] = [x, y, z, qx, qy, qz, qw]
    (a unit quaternion, scalar last)."""
    x, y, z, w = (float(c) for c in q[3:7])
    T = np.eye(4)
    T[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    T[:3, 3] = q[:3]
    return T


# --------------------------------------------------------------------------------------
# Rotations


def _rpy(r: float, p: float, y: float) -> np.ndarray:
    """URDF's roll-pitch-yaw: R = Rz(y)·Ry(p)·Rx(r)."""
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _rpy_of(R: np.ndarray) -> tuple[float, float, float]:
    """The roll-pitch-yaw (r, p, y) of a rotation matrix, ``_rpy``'s inverse with p in
    [−π/2, π/2] (at p = ±π/2 the roll is 0 and the yaw takes the whole turn about z)."""
    R = np.asarray(R, dtype=float)
    pitch = math.asin(min(max(-R[2, 0], -1.0), 1.0))
    if abs(R[2, 0]) < 1.0 - 1e-12:
        return math.atan2(R[2, 1], R[2, 2]), pitch, math.atan2(R[1, 0], R[0, 0])
    return 0.0, pitch, math.atan2(-R[0, 1], R[1, 1])


def _wxyz(R: np.ndarray) -> np.ndarray:
    """The unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method)."""
    R = np.asarray(R, dtype=float)
    t = R[0, 0] + R[1, 1] + R[2, 2]
    if t > 0:
        s = 2.0 * math.sqrt(t + 1.0)
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * math.sqrt(max(1.0 + R[0, 0] - R[1, 1] - R[2, 2], 0.0))
        q = [(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * math.sqrt(max(1.0 + R[1, 1] - R[0, 0] - R[2, 2], 0.0))
        q = [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s]
    else:
        s = 2.0 * math.sqrt(max(1.0 + R[2, 2] - R[0, 0] - R[1, 1], 0.0))
        q = [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s]
    q = np.array(q)
    return q / np.linalg.norm(q)


def _z_onto(v: np.ndarray) -> np.ndarray:
    """The quaternion (w, x, y, z) of the shortest rotation taking the z axis onto v."""
    v = np.asarray(v, dtype=float)
    n = np.linalg.norm(v)
    if n == 0:
        return np.array([1.0, 0.0, 0.0, 0.0])
    v = v / n
    if v[2] < -1.0 + 1e-12:
        return np.array([0.0, 1.0, 0.0, 0.0])
    # q = (1 + z·v, z × v) normalised; z × v = (-v_y, v_x, 0)
    q = np.array([1.0 + v[2], -v[1], v[0], 0.0])
    return q / np.linalg.norm(q)


# --------------------------------------------------------------------------------------
# URDF visuals


@dataclass
class _Visual:
    link: str
    kind: str  # "mesh", "box", "cylinder" or "sphere"
    origin: np.ndarray  # the geometry's frame in the link frame, (4, 4)
    size: tuple = ()  # box (x, y, z); cylinder (radius, length); sphere (radius,); mesh scale (sx, sy, sz)
    filename: str | None = None  # as written in the file
    rgba: tuple | None = None  # the material's colour, components in [0, 1]


def _floats(text: str | None, count: int, what: str, default: tuple) -> tuple:
    if text is None:
        return default
    try:
        values = tuple(float(v) for v in text.split())
    except ValueError:
        values = ()
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise ValueError(f"urdf: {what}: expected {count} finite numbers, got {text!r}")
    return values


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _children(element, name: str):
    return [c for c in element if isinstance(c.tag, str) and _local(c.tag) == name]


def _child(element, name: str):
    found = _children(element, name)
    return found[0] if found else None


def _colour(material) -> tuple | None:
    colour = _child(material, "color") if material is not None else None
    if colour is None or colour.get("rgba") is None:
        return None
    rgba = _floats(colour.get("rgba"), 4, f'<material name="{material.get("name", "")}"> <color rgba>', ())
    return tuple(min(max(c, 0.0), 1.0) for c in rgba)


def _parse_visuals(xml: str) -> list[_Visual]:
    """The ``<visual>`` elements of a URDF document, in file order."""
    try:
        root = ET.fromstring(xml)
    except ET.ParseError as e:
        raise ValueError(f"urdf: expected a URDF (XML) document, got one that does not parse: {e}") from None
    named = {}
    for m in _children(root, "material"):
        if m.get("name") is not None and _colour(m) is not None:
            named[m.get("name")] = _colour(m)
    visuals = []
    for link in _children(root, "link"):
        name = link.get("name")
        for visual in _children(link, "visual"):
            origin = np.eye(4)
            o = _child(visual, "origin")
            if o is not None:
                xyz = _floats(o.get("xyz"), 3, f'link "{name}": <visual><origin xyz>', (0.0, 0.0, 0.0))
                rpy = _floats(o.get("rpy"), 3, f'link "{name}": <visual><origin rpy>', (0.0, 0.0, 0.0))
                origin[:3, :3] = _rpy(*rpy)
                origin[:3, 3] = xyz
            material = _child(visual, "material")
            rgba = _colour(material)
            if rgba is None and material is not None:
                rgba = named.get(material.get("name"))
            geometry = _child(visual, "geometry")
            shape = next((c for c in (geometry if geometry is not None else []) if isinstance(c.tag, str)), None)
            if shape is None:
                continue
            kind = _local(shape.tag)
            where = f'link "{name}": <{kind}>'
            if kind == "mesh":
                filename = shape.get("filename")
                if not filename:
                    raise ValueError(f"urdf: {where}: expected a filename attribute, got none")
                scale = _floats(shape.get("scale"), 3, where + " scale", (1.0, 1.0, 1.0))
                visuals.append(_Visual(name, "mesh", origin, scale, filename, rgba))
            elif kind == "box":
                visuals.append(_Visual(name, "box", origin, _floats(shape.get("size"), 3, where + " size", (0.0, 0.0, 0.0)), None, rgba))
            elif kind == "cylinder":
                radius = _floats(shape.get("radius"), 1, where + " radius", (0.0,))[0]
                length = _floats(shape.get("length"), 1, where + " length", (0.0,))[0]
                visuals.append(_Visual(name, "cylinder", origin, (radius, length), None, rgba))
            elif kind == "sphere":
                visuals.append(_Visual(name, "sphere", origin, _floats(shape.get("radius"), 1, where + " radius", (0.0,)), None, rgba))
            elif kind == "capsule":  # an extension some exporters write: a cylinder with round ends
                radius = _floats(shape.get("radius"), 1, where + " radius", (0.0,))[0]
                length = _floats(shape.get("length"), 1, where + " length", (0.0,))[0]
                visuals.append(_Visual(name, "capsule", origin, (radius, length), None, rgba))
    return visuals


def _mesh_candidates(filename: str, base_dir: str | None, package_dirs: list[str]) -> list[str]:
    """Where a URDF mesh file name may point, in the order Pinocchio looks."""
    above = []
    if base_dir is not None:
        d = os.path.abspath(base_dir)
        while True:
            above.append(d)
            parent = os.path.dirname(d)
            if parent == d:
                break
            d = parent
    ros = [p for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    if filename.startswith("package://"):
        rest = filename[len("package://") :]
        package, _, inner = rest.partition("/")
        out = []
        for d in list(package_dirs) + ros + above:
            out.append(os.path.join(d, package, inner))
            if os.path.basename(os.path.normpath(d)) == package:
                out.append(os.path.join(d, inner))
        return out
    if filename.startswith("file://"):
        filename = filename[len("file://") :]
    if os.path.isabs(filename):
        return [filename]
    bases = ([base_dir] if base_dir is not None else [os.getcwd()]) + list(package_dirs)
    return [os.path.join(b, filename) for b in bases]


def _resolve_mesh(filename: str, base_dir: str | None, package_dirs: list[str]) -> str | None:
    for c in _mesh_candidates(filename, base_dir, package_dirs):
        if os.path.isfile(c):
            return os.path.normpath(c)
    return None


def _load_mesh_glb(path: str, rgba: tuple | None) -> tuple[bytes, np.ndarray]:
    """The mesh file as a GLB document, recoloured with the URDF colour if one is given
    (or if the file has no colours of its own), and its bounds (2, 3) in its own frame."""
    import trimesh

    scene = trimesh.load(path, force="scene")
    if not scene.geometry:
        raise ValueError("the file holds no triangles")
    for name, geom in list(scene.geometry.items()):
        own = getattr(geom.visual, "defined", False) or getattr(geom.visual, "kind", None) == "texture"
        if rgba is not None or not own:
            colour = rgba if rgba is not None else tuple(c / 255 for c in _DEFAULT_VISUAL_COLOUR) + (1.0,)
            c255 = np.clip(np.round(np.asarray(colour) * 255), 0, 255).astype(np.uint8)
            geom.visual = trimesh.visual.ColorVisuals(geom, face_colors=np.tile(c255, (len(geom.faces), 1)))
    return scene.export(file_type="glb"), np.asarray(scene.bounds, dtype=float).reshape(2, 3)


# --------------------------------------------------------------------------------------
# The robot's kinematic skeleton (the same picture as robodyn.plot)


def _skeleton(robot, q):
    """The kinematic figure at ``q``; a floating robot's is its tree's, carried to the base pose."""
    from .plot import _Skeleton

    if _is_floating(robot):
        return _Skeleton(robot.fixed_base, q[7:], base=_base_pose(q))
    return _Skeleton(robot, q)


def _rgb(colour, name: str) -> tuple[int, int, int]:
    c = np.asarray(colour, dtype=float).reshape(-1)
    if c.shape not in ((3,), (4,)) or not np.all(np.isfinite(c)) or c.min() < 0 or c.max() > 255:
        raise ValueError(f"{name}: expected an RGB colour (3 numbers in [0, 1] or [0, 255]), got {colour!r}")
    if c.max() <= 1.0 and not np.all(np.equal(np.mod(c, 1), 0)):
        c = c * 255
    return tuple(int(round(v)) for v in c[:3])


def _scene_name(text: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in text) or "_"


@dataclass
class _Playback:
    t: np.ndarray
    q: np.ndarray
    speed: float = 1.0
    loop: bool = False
    index: int = 0
    playing: bool = False
    clock: float = 0.0  # the wall-clock time at which t[0] would have been shown
    thread: threading.Thread | None = None
    stop: threading.Event = field(default_factory=threading.Event)


class Viewer:
    """A 3-D view of ``robot`` in the web browser, served from this process by viser.

    ``port``: the port to serve on (None: 8080, or the next free one above; 0: any free
    port); ``host``: the address to bind (127.0.0.1, this machine only, by default).
    ``open``: open the page in the default web browser. ``q``: the configuration to show
    first (by default zeros, or a floating robot's ``neutral()``, the joints clipped into
    their limits). ``urdf``: the URDF file whose
    ``<visual>`` elements to draw (by default the file ``Robot.from_urdf`` loaded the robot
    from, if any); ``package_dirs``: directories in which to look up ``package://`` mesh
    names (a path or a list of paths). ``frames``, ``tool_frame``, ``com``: the initial
    state of those overlays; ``skeleton``: draw the kinematic chain (by default only when
    the robot has no visual geometry); ``grid``: a floor grid in the base's xy plane;
    ``controls``: open the page's control panel (overlays, joint sliders, playback), else
    start it minimised. ``verbose``: print the page's address.

    A :class:`robodyn.FloatingRobot` is drawn with its base where q puts it: q (in
    :meth:`display`, ``viewer.q`` and the rows of a played result) has its ``nq`` values
    [x, y, z, qx, qy, qz, qw, joints…], the page has sliders for the base's position and
    roll-pitch-yaw beside the joints', the floor grid lies under the robot in the world's
    xy plane, and the overlays are in the world frame.

    The address is ``viewer.url``. ``close()`` stops the server (so does leaving a
    ``with`` block).
    """

    def __init__(
        self,
        robot,
        port: int | None = None,
        host: str = "127.0.0.1",
        open: bool = False,
        package_dirs: Any = None,
        *,
        q: Any = None,
        urdf: Any = None,
        frames: bool = False,
        tool_frame: bool = True,
        com: bool = False,
        skeleton: bool | None = None,
        grid: bool = True,
        controls: bool = True,
        verbose: bool = True,
    ):
        for name, value in [
            ("open", open), ("frames", frames), ("tool_frame", tool_frame), ("com", com), ("grid", grid),
            ("controls", controls), ("verbose", verbose),
        ]:
            if not isinstance(value, (bool, np.bool_)):
                raise ValueError(f"{name}: expected True or False, got {value!r}")
        if skeleton is not None and not isinstance(skeleton, (bool, np.bool_)):
            raise ValueError(f"skeleton: expected True, False or None, got {skeleton!r}")
        if not (hasattr(robot, "link_poses") and hasattr(robot, "link_names") and hasattr(robot, "n")):
            raise ValueError(f"robot: expected a robodyn.Robot or FloatingRobot, got {type(robot).__name__}")
        if port is None:
            port_number = 8080
        elif isinstance(port, (int, np.integer)) and not isinstance(port, bool) and 0 <= int(port) <= 65535:
            port_number = int(port)
        else:
            raise ValueError(f"port: expected None or a port number in 0..65535, got {port!r}")
        if not isinstance(host, str) or not host:
            raise ValueError(f"host: expected an address to bind such as '127.0.0.1', got {host!r}")
        if package_dirs is None:
            dirs: list[str] = []
        elif isinstance(package_dirs, (str, os.PathLike)):
            dirs = [os.fspath(package_dirs)]
        else:
            try:
                dirs = [os.fspath(d) for d in package_dirs]
            except TypeError:
                raise ValueError(f"package_dirs: expected a directory or a list of directories, got {package_dirs!r}") from None
        self.robot = robot
        self._lock = threading.RLock()
        self._closed = False
        self._updating_gui = False
        self._playback: _Playback | None = None
        self._wrenches: dict[str, tuple[Any, np.ndarray]] = {}
        self._shown = 0  # configurations displayed so far
        # q = [base pose (7, floating only); the tree's joints]
        self._floating = _is_floating(robot)
        self._tree = robot.fixed_base if self._floating else robot  # joint limits, link inertias
        self._nq = robot.nq if self._floating else robot.n
        self._joints = slice(7, None) if self._floating else slice(None)
        q0 = self._initial_q() if q is None else self._configuration(q, "q")

        # What to draw: URDF visuals, if the robot has a URDF with any.
        if urdf is not None:
            if not isinstance(urdf, (str, os.PathLike)) or not os.path.isfile(os.fspath(urdf)):
                raise ValueError(f"urdf: expected the path of a URDF file, got {urdf!r}")
            urdf_path, urdf_xml = os.fspath(urdf), None
        else:
            urdf_path, urdf_xml = _source_of(robot)
        if urdf_path is not None:
            with io.open(urdf_path, encoding="utf-8") as f:
                urdf_xml = f.read()
        self._urdf_path = urdf_path
        base_dir = os.path.dirname(os.path.abspath(urdf_path)) if urdf_path is not None else None
        names = list(robot.link_names)
        self._link_index = {name: k for k, name in enumerate(names)}
        visuals = [v for v in _parse_visuals(urdf_xml) if v.link in self._link_index] if urdf_xml else []
        draw_skeleton = (not visuals) if skeleton is None else bool(skeleton)

        viser = _viser()
        with contextlib.redirect_stdout(io.StringIO()):
            self._server = viser.ViserServer(host=host, port=port_number, verbose=False)
        server = self._server
        self.host = host
        self.port = int(server.get_port())
        shown_host = f"[{host}]" if ":" in host else host
        self.url = f"http://{shown_host}:{self.port}"
        try:
            server.gui.configure_theme(show_share_button=False, control_width="medium")
            if not controls:
                server.gui.main_panel.minimize()
            skel = _skeleton(robot, q0)
            from .plot import _scale

            poses = np.asarray(robot.link_poses(q0), dtype=float).reshape(-1, 4, 4)
            self._missing_meshes: list[str] = []
            loaded, fallback_links, bounds = self._load_visuals(visuals, base_dir, dirs)
            # The robot's extent: its kinematic points and its visuals' bounding spheres.
            points = [poses[:, :3, 3], skel.points()]
            for k, corners in bounds:
                points.append(corners @ poses[k, :3, :3].T + poses[k, :3, 3])
            points = np.vstack(points)
            size = max(_scale(skel), float(np.max(np.ptp(points, axis=0))))
            self._size = size

            # Link frames: every drawn part hangs from one of them.
            self._link_nodes = []
            for k, name in enumerate(names):
                node = server.scene.add_frame(
                    f"/robot/{k:03d}_{_scene_name(name)}",
                    show_axes=frames,
                    axes_length=0.08 * size,
                    axes_radius=0.004 * size,
                    origin_radius=0.006 * size,
                    position=poses[k, :3, 3],
                    wxyz=_wxyz(poses[k, :3, :3]),
                )
                self._link_nodes.append(node)
            self._add_visuals(loaded)
            self._skeleton_parts = None
            if draw_skeleton or fallback_links:
                self._add_skeleton(skel, size, None if draw_skeleton else fallback_links)
            self._grid = None
            if grid:
                extent = max(2.0, math.ceil(2.5 * size))
                section = 0.5 if size < 2 else 2.5
                # Under the robot: a floating base may stand anywhere in the world.
                centre = np.zeros(3)
                if self._floating:
                    centre[:2] = np.round((points.min(axis=0) + points.max(axis=0))[:2] / 2 / section) * section
                self._grid = server.scene.add_grid(
                    "/grid",
                    width=extent,
                    height=extent,
                    cell_size=0.1 if size < 2 else 0.5,
                    section_size=section,
                    cell_color=(225, 225, 225),
                    section_color=(200, 200, 200),
                    plane="xy",
                    position=centre,
                )
            T_tool = self._tool_pose(q0)
            self._has_tool = T_tool is not None
            if T_tool is None:
                T_tool = np.eye(4)
            self._tool_node = server.scene.add_frame(
                "/tool",
                show_axes=True,
                axes_length=0.12 * size,
                axes_radius=0.006 * size,
                origin_radius=0.009 * size,
                position=T_tool[:3, 3],
                wxyz=_wxyz(T_tool[:3, :3]),
                visible=tool_frame and self._has_tool,
            )
            self._masses = self._link_masses()
            self._com_node = server.scene.add_icosphere(
                "/com", radius=0.025 * size, color=_COM_COLOUR, visible=com and self._masses is not None
            )
            self._add_gui(q0, frames, tool_frame, com)
            self._camera(points)
            self.display(q0)
        except BaseException:
            self.close()
            raise
        if verbose:
            print(f"robodyn viewer: {self.url}", flush=True)
        if open:
            import webbrowser

            webbrowser.open(self.url)

    # ---------------------------------------------------------------- building the scene

    def _tool_pose(self, q) -> np.ndarray | None:
        """The tool pose, None for a tree robot (a legged robot, say) that has no tool."""
        try:
            return np.asarray(self.robot.forward_kinematics(q), dtype=float)
        except ValueError:
            return None

    def _initial_q(self) -> np.ndarray:
        """Zeros, or the floating robot's neutral configuration, the joints clipped into their limits."""
        q = np.array(self.robot.neutral(), dtype=float) if self._floating else np.zeros(self._nq)
        lim = np.asarray(self._tree.qlim, dtype=float).reshape(2, -1)
        q[self._joints] = np.clip(q[self._joints], lim[0], lim[1])
        return q

    def _configuration(self, q, name: str = "q") -> np.ndarray:
        try:
            q = np.asarray(q, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{name}: expected a configuration of shape ({self._nq},), got {q!r}") from None
        if q.shape != (self._nq,):
            raise ValueError(f"{name}: expected shape ({self._nq},), got {q.shape}")
        if not np.all(np.isfinite(q)):
            raise ValueError(f"{name}: expected finite numbers, got {q}")
        if self._floating:
            self.robot.link_poses(q)  # the robot's own check: a ValueError unless q[3:7] is a unit quaternion
        return q

    def _load_visuals(self, visuals: list[_Visual], base_dir, dirs):
        """Finds and reads the meshes: ([(visual, GLB or None)], the links whose meshes are
        missing (one MeshWarning per file), [(link index, the corners of the visual's
        bounding box in the link frame (8, 3))])."""
        loaded, fallback, bounds = [], set(), []
        cache: dict = {}
        for v in visuals:
            k = self._link_index[v.link]
            R, p = v.origin[:3, :3], v.origin[:3, 3]
            if v.kind == "mesh":
                path = _resolve_mesh(v.filename, base_dir, dirs)
                problem = None
                if path is None:
                    problem = "not found"
                else:
                    key = (path, v.rgba)
                    if key not in cache:
                        try:
                            cache[key] = _load_mesh_glb(path, v.rgba)
                        except Exception as e:  # a file that trimesh cannot read
                            cache[key] = e
                    if isinstance(cache[key], Exception):
                        problem = f"could not be read ({type(cache[key]).__name__}: {cache[key]})"
                if problem is not None:
                    if v.filename not in self._missing_meshes:
                        self._missing_meshes.append(v.filename)
                        looked = f" (looked in the URDF's directory{', package_dirs' if dirs else ''} and the directories above it)" if path is None else ""
                        warnings.warn(
                            f"mesh {v.filename!r} of link {v.link!r} {problem}{looked}; the link is drawn as a primitive",
                            MeshWarning,
                            stacklevel=4,
                        )
                    fallback.add(v.link)
                    continue
                glb, box = cache[(path, v.rgba)]
                lo, hi = box * np.asarray(v.size, dtype=float)
            else:
                if v.kind == "box":
                    half = np.asarray(v.size, dtype=float) / 2
                elif v.kind in ("cylinder", "capsule"):
                    r, length = v.size
                    half = np.array([r, r, length / 2 + (r if v.kind == "capsule" else 0.0)])
                else:
                    half = np.full(3, v.size[0])
                lo, hi, glb = -half, half, None
            corners = np.array([[(lo, hi)[i >> 2 & 1][0], (lo, hi)[i >> 1 & 1][1], (lo, hi)[i & 1][2]] for i in range(8)])
            bounds.append((k, corners @ R.T + p))
            loaded.append((v, glb))
        return loaded, fallback, bounds

    def _add_visuals(self, loaded) -> None:
        """Adds the URDF geometry under the link frames; ``self._visual_nodes`` holds
        (visual, scene handle) in the order drawn."""
        server = self._server
        counts: dict[str, int] = {}
        self._visual_nodes = []
        for v, glb in loaded:
            parent = self._link_nodes[self._link_index[v.link]].name
            k = counts[v.link] = counts.get(v.link, -1) + 1
            name = f"{parent}/visual_{k}"
            pose = {"position": v.origin[:3, 3], "wxyz": _wxyz(v.origin[:3, :3])}
            rgb = tuple(int(round(255 * c)) for c in v.rgba[:3]) if v.rgba is not None else _DEFAULT_VISUAL_COLOUR
            opacity = float(v.rgba[3]) if v.rgba is not None and v.rgba[3] < 1 else None
            if v.kind == "mesh":
                node = server.scene.add_glb(name, glb, scale=tuple(v.size), **pose)
            elif v.kind == "box":
                node = server.scene.add_box(name, color=rgb, dimensions=v.size, opacity=opacity, flat_shading=False, **pose)
            elif v.kind == "cylinder":
                node = server.scene.add_cylinder(name, radius=v.size[0], height=v.size[1], color=rgb, opacity=opacity, **pose)
            elif v.kind == "sphere":
                node = server.scene.add_icosphere(name, radius=v.size[0], color=rgb, opacity=opacity, **pose)
            elif v.kind == "capsule":
                radius, length = v.size
                node = server.scene.add_cylinder(name, radius=radius, height=length, color=rgb, opacity=opacity, **pose)
                for end, sign in (("a", 1), ("b", -1)):
                    p = v.origin[:3, :3] @ np.array([0, 0, sign * length / 2]) + v.origin[:3, 3]
                    server.scene.add_icosphere(f"{name}_{end}", radius=radius, color=rgb, opacity=opacity, position=p)
            self._visual_nodes.append((v, node))

    def _add_skeleton(self, skel, size: float, only_links: set[str] | None) -> None:
        """The kinematic chain: capsules, joint axes and a base disc (for a fixed base only:
        a floating base is its root link's sphere). ``only_links``: draw only the parts that
        belong to these links (the stand-ins for missing meshes)."""
        server = self._server
        r = 0.022 * size
        names = list(self.robot.link_names)
        parts = {"segments": [], "spheres": [], "axes": []}
        # Which link each segment and joint belongs to (for stand-ins): a joint segment to
        # the parent body's first link, a link segment to that link.
        body_link: dict = {}
        for k, j in enumerate(skel.link_joints):
            body_link.setdefault(j, names[k])
        owners = [body_link.get(p) for p in skel.parents] + [names[k] for k, j in enumerate(skel.link_joints) if j is not None]
        for s, (a, b) in enumerate(skel.segments):
            if only_links is not None and owners[s] not in only_links:
                continue
            a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
            h = float(np.linalg.norm(b - a))
            node = server.scene.add_cylinder(
                f"/skeleton/link_{s:03d}", radius=r, height=max(h, 1e-9), color=_LINK_COLOUR, visible=h > 1e-9,
                position=(a + b) / 2, wxyz=_z_onto(b - a),
            )
            parts["segments"].append((s, node))
        sphere_links = [k for k in range(len(names)) if only_links is None or names[k] in only_links]
        for k in sphere_links:
            parts["spheres"].append((k, server.scene.add_icosphere(
                f"/skeleton/frame_{k:03d}", radius=(1.6 if only_links is not None else 1.0) * r, color=_LINK_COLOUR,
                position=skel.link_poses[k, :3, 3],
            )))
        if only_links is None:
            for i, kind in enumerate(skel.kinds):
                pose = {"position": skel.joint_poses[i, :3, 3], "wxyz": _z_onto(skel.axes[i])}
                if kind == "prismatic":
                    node = server.scene.add_box(
                        f"/skeleton/joint_{i:03d}", color=_JOINT_COLOUR, dimensions=(2.6 * r, 2.6 * r, 0.12 * size), flat_shading=True, **pose
                    )
                else:
                    node = server.scene.add_cylinder(f"/skeleton/joint_{i:03d}", radius=1.9 * r, height=0.12 * size, color=_JOINT_COLOUR, **pose)
                parts["axes"].append((i, node))
        if only_links is None and not self._floating:
            base = np.asarray(getattr(self.robot, "base", np.eye(4)), dtype=float).reshape(4, 4)
            server.scene.add_cylinder(
                "/skeleton/base", radius=0.07 * size, height=0.02 * size, color=_BASE_COLOUR,
                position=base[:3, :3] @ np.array([0, 0, -0.01 * size]) + base[:3, 3], wxyz=_wxyz(base[:3, :3]),
            )
        self._skeleton_parts = parts

    def _link_masses(self):
        """(masses, centres of mass in the link frames) of the links, None without mass."""
        masses, coms = [], []
        for name in self.robot.link_names:
            try:
                info = self._tree.link(name)
            except Exception:
                return None
            masses.append(float(info["mass"]))
            coms.append(np.asarray(info["com"], dtype=float).reshape(3))
        masses = np.array(masses)
        if not masses.sum() > 0:
            return None
        return masses, np.array(coms)

    def _camera(self, points) -> None:
        """The initial camera: from the front right and above, the robot's extent in view."""
        lo, hi = points.min(axis=0), points.max(axis=0)
        centre = (lo + hi) / 2
        radius = max(float(np.linalg.norm(hi - lo)) / 2, 0.05)
        direction = np.array([1.0, -1.1, 0.55])
        direction /= np.linalg.norm(direction)
        cam = self._server.initial_camera
        cam.look_at = tuple(centre)
        cam.position = tuple(centre + 2.1 * radius * direction)
        cam.up = (0.0, 0.0, 1.0)

    def _add_gui(self, q0, frames: bool, tool_frame: bool, com: bool) -> None:
        gui = self._server.gui
        base = ", floating base" if self._floating else ""
        gui.add_markdown(f"**{self.robot.name}** ({self.robot.n} joints{base})")
        with gui.add_folder("Show"):
            self._gui_frames = gui.add_checkbox("Link frames", frames)
            self._gui_tool = gui.add_checkbox("Tool frame", tool_frame and self._has_tool, disabled=not self._has_tool)
            self._gui_com = gui.add_checkbox("Centre of mass", com, disabled=self._masses is None)

        @self._gui_frames.on_update
        def _(_event) -> None:
            self.set_overlays(frames=self._gui_frames.value)

        @self._gui_tool.on_update
        def _(_event) -> None:
            self.set_overlays(tool_frame=self._gui_tool.value)

        @self._gui_com.on_update
        def _(_event) -> None:
            self.set_overlays(com=self._gui_com.value)

        # A floating base: its position (within 2 m or twice the robot's size of where it
        # starts) and its roll-pitch-yaw (URDF's R = Rz(yaw)·Ry(pitch)·Rx(roll)).
        self._base_sliders = []
        if self._floating:
            reach = max(2.0, 2.0 * self._size)
            ranges = [(q0[k] - reach, q0[k] + reach) for k in range(3)]
            ranges += [(-math.pi, math.pi), (-math.pi / 2, math.pi / 2), (-math.pi, math.pi)]
            with gui.add_folder("Base", expand_by_default=False):
                for label, (lo, hi), value in zip(("x (m)", "y (m)", "z (m)", "roll", "pitch", "yaw"), ranges, self._base_values(q0)):
                    self._base_sliders.append(self._slider(label, lo, hi, value, "base"))

        lim = np.asarray(self._tree.qlim, dtype=float).reshape(2, -1)
        kinds = _skeleton(self.robot, q0).kinds
        names = list(self._tree.joint_names)
        self._joint_sliders = []
        with gui.add_folder("Joints", expand_by_default=False):
            for i, value in enumerate(q0[self._joints]):
                span = math.pi if kinds[i] != "prismatic" else 1.0
                lo = lim[0, i] if np.isfinite(lim[0, i]) else -span
                hi = lim[1, i] if np.isfinite(lim[1, i]) else span
                self._joint_sliders.append(self._slider(names[i], lo, hi, value, "joints"))

        self._gui_playback = None

    def _slider(self, label: str, lo: float, hi: float, value: float, part: str):
        """A slider over [lo, hi] that poses the robot's ``part`` ("joints" or "base")."""
        if not hi > lo:
            lo, hi = lo - 1e-3, hi + 1e-3
        slider = self._server.gui.add_slider(
            label, min=float(lo), max=float(hi), step=float((hi - lo) / 1000), initial_value=float(np.clip(value, lo, hi))
        )

        @slider.on_update
        def _(_event) -> None:
            if self._updating_gui:
                return
            self.pause()
            self.display(self._slid(part))

        return slider

    def _slid(self, part: str) -> np.ndarray:
        """The configuration shown with its ``part`` ("joints" or "base") as the sliders set it."""
        q = self._q.copy()
        if part == "joints":
            q[self._joints] = [s.value for s in self._joint_sliders]
        else:
            x, y, z, roll, pitch, yaw = (s.value for s in self._base_sliders)
            w, qx, qy, qz = _wxyz(_rpy(roll, pitch, yaw))
            q[:7] = [x, y, z, qx, qy, qz, w]
        return q

    @staticmethod
    def _base_values(q) -> list[float]:
        """The base sliders' values (x, y, z, roll, pitch, yaw) for a floating robot's q."""
        return [float(c) for c in q[:3]] + list(_rpy_of(_base_pose(q)[:3, :3]))

    # ---------------------------------------------------------------- public

    @property
    def q(self) -> np.ndarray:
        """The configuration shown."""
        return self._q.copy()

    @property
    def missing_meshes(self) -> list[str]:
        """The mesh file names (as the URDF writes them) that could not be found or read."""
        return list(self._missing_meshes)

    def display(self, q) -> None:
        """Shows the robot at configuration ``q``: shape (n,), or (nq,) for a floating robot
        (its quaternion q[3:7] of unit norm)."""
        q = self._configuration(q, "q")
        with self._lock:
            self._check_open()
            robot = self.robot
            poses = np.asarray(robot.link_poses(q), dtype=float).reshape(-1, 4, 4)
            with self._server.atomic():
                for k, node in enumerate(self._link_nodes):
                    node.position = poses[k, :3, 3]
                    node.wxyz = _wxyz(poses[k, :3, :3])
                if self._skeleton_parts is not None:
                    self._pose_skeleton(q, poses)
                T = self._tool_pose(q) if self._has_tool else None
                if T is not None:
                    self._tool_node.position = T[:3, 3]
                    self._tool_node.wxyz = _wxyz(T[:3, :3])
                if self._masses is not None:
                    m, c = self._masses
                    points = np.einsum("kij,kj->ki", poses[:, :3, :3], c) + poses[:, :3, 3]
                    self._com_node.position = (m[:, None] * points).sum(axis=0) / m.sum()
                for link, (node, _w) in self._wrenches.items():
                    node.position = poses[self._link_index[link], :3, 3]
            self._q = q
            self._shown += 1
            self._set_gui_values(q=q)

    def center_of_mass(self, q=None) -> np.ndarray | None:
        """The centre of mass drawn for ``q`` (the configuration shown by default), in the
        base frame (the world frame for a floating robot), (3,); None for a robot without
        mass."""
        q = self._q if q is None else self._configuration(q, "q")
        if self._masses is None:
            return None
        m, c = self._masses
        poses = np.asarray(self.robot.link_poses(q), dtype=float).reshape(-1, 4, 4)
        points = np.einsum("kij,kj->ki", poses[:, :3, :3], c) + poses[:, :3, 3]
        return (m[:, None] * points).sum(axis=0) / m.sum()

    def _pose_skeleton(self, q, poses) -> None:
        skel = _skeleton(self.robot, q)
        parts = self._skeleton_parts
        for s, node in parts["segments"]:
            a, b = (np.asarray(p, dtype=float) for p in skel.segments[s])
            h = float(np.linalg.norm(b - a))
            node.visible = h > 1e-9
            if h > 1e-9:
                node.position = (a + b) / 2
                node.wxyz = _z_onto(b - a)
                if abs(node.height - h) > 1e-12:
                    node.height = h
        for k, node in parts["spheres"]:
            node.position = poses[k, :3, 3]
        for i, node in parts["axes"]:
            node.position = skel.joint_poses[i, :3, 3]
            node.wxyz = _z_onto(skel.axes[i])

    def set_overlays(self, *, frames: bool | None = None, tool_frame: bool | None = None, com: bool | None = None) -> None:
        """Shows or hides the link frames, the tool frame and the centre of mass (None:
        leave as it is)."""
        for name, value in [("frames", frames), ("tool_frame", tool_frame), ("com", com)]:
            if value is not None and not isinstance(value, (bool, np.bool_)):
                raise ValueError(f"{name}: expected True, False or None, got {value!r}")
        with self._lock:
            self._check_open()
            if frames is not None:
                for node in self._link_nodes:
                    node.show_axes = bool(frames)
            if tool_frame is not None:
                self._tool_node.visible = bool(tool_frame) and self._has_tool
            if com is not None:
                self._com_node.visible = bool(com) and self._masses is not None
            self._set_gui_values(frames=frames, tool_frame=tool_frame, com=com)

    def show_path(self, points, color: Any = _PATH_COLOUR, *, name: str = "path", width: float | None = None):
        """Draws a polyline through ``points`` ((N, 3), base frame; world frame for a
        floating robot), e.g. the tool's path
        ``robot.forward_kinematics(result.q)[:, :3, 3]``. A second call with the same
        ``name`` replaces it. Returns the viser scene handle (``.remove()`` deletes it)."""
        p = np.asarray(points, dtype=float)
        if p.ndim != 2 or p.shape[1] != 3 or len(p) < 2:
            raise ValueError(f"points: expected an array of shape (N, 3) with N ≥ 2, got {p.shape}")
        if not np.all(np.isfinite(p)):
            raise ValueError("points: expected finite numbers, got NaN or infinity")
        if not isinstance(name, str) or not name:
            raise ValueError(f"name: expected a non-empty string, got {name!r}")
        rgb = _rgb(color, "color")
        thickness = 0.006 * self._size if width is None else float(width)
        if not thickness > 0:
            raise ValueError(f"width: expected a positive line width in metres, got {width!r}")
        with self._lock:
            self._check_open()
            segments = np.stack([p[:-1], p[1:]], axis=1)
            return self._server.scene.add_line_segments(f"/paths/{_scene_name(name)}", segments, rgb, thickness=thickness)

    def show_wrench(self, link: str | None, wrench, *, scale: float | None = None):
        """Draws the wrench ``[f; m]`` (6, base-frame axes; world axes for a floating robot)
        at the origin of ``link`` (the tool link when None; a robot without a tool needs a
        link name): the force as a red arrow of ``scale`` metres per newton, the
        moment as a blue arrow of ``scale`` metres per newton-metre (default: the arrow of
        the larger of ‖f‖ and ‖m‖ a quarter of the robot's size). The arrows follow the link
        as the robot moves. ``wrench=None`` removes the link's wrench. Returns the viser
        scene handle."""
        if link is None and self._has_tool:
            link = self._tree.tool_link
        if not isinstance(link, str) or link not in self._link_index:
            raise ValueError(f"link: expected one of the robot's link names ({', '.join(self.robot.link_names)}), got {link!r}")
        with self._lock:
            self._check_open()
            if wrench is None:
                old = self._wrenches.pop(link, None)
                if old is not None:
                    old[0].remove()
                return None
            w = np.asarray(wrench, dtype=float)
            if w.shape != (6,) or not np.all(np.isfinite(w)):
                raise ValueError(f"wrench: expected 6 finite numbers [f; m], got shape {w.shape}")
            f, m = w[:3], w[3:]
            biggest = max(np.linalg.norm(f), np.linalg.norm(m))
            if scale is None:
                scale = 0.25 * self._size / biggest if biggest > 0 else 1.0
            elif not (isinstance(scale, (int, float, np.floating)) and math.isfinite(scale) and scale > 0):
                raise ValueError(f"scale: expected a positive number of metres per newton, got {scale!r}")
            arrows, colours = [], []
            for vec, colour in ((f, _FORCE_COLOUR), (m, _MOMENT_COLOUR)):
                if np.linalg.norm(vec) > 0:
                    arrows.append([np.zeros(3), scale * vec])
                    colours.append(colour)
            old = self._wrenches.pop(link, None)
            if old is not None:
                old[0].remove()
            origin = np.asarray(self.robot.link_poses(self._q), dtype=float).reshape(-1, 4, 4)[self._link_index[link], :3, 3]
            r = 0.008 * self._size
            node = self._server.scene.add_arrows(
                f"/wrenches/{_scene_name(link)}",
                np.array(arrows, dtype=float).reshape(-1, 2, 3),
                np.array(colours, dtype=np.uint8).reshape(-1, 3),
                shaft_radius=r,
                head_radius=2.2 * r,
                head_length=6 * r,
                position=origin,
            )
            self._wrenches[link] = (node, w)
            return node

    # ---------------------------------------------------------------- playback

    def play(self, result, speed: float = 1.0, *, loop: bool = False, wait: bool = True) -> None:
        """Plays a simulation in real time (times ``speed``): ``result`` is a
        :class:`robodyn.SimulationResult` or a floating robot's ``FloatingSimulationResult``
        (or anything with ``t``, shape (N,), and ``q``, (N, n) or (N, nq)). The page gets
        a time slider (dragging it pauses and shows that instant) and a play/pause button.
        ``loop``: start over at the end; ``wait``: return when the run has been played
        (with ``loop``, never: Ctrl-C stops it), else play in the background.
        """
        if not (hasattr(result, "t") and hasattr(result, "q")):
            raise ValueError(f"result: expected a SimulationResult (with t and q), got {type(result).__name__}")
        t = np.asarray(result.t, dtype=float).reshape(-1)
        qs = np.asarray(result.q, dtype=float)
        if qs.ndim != 2 or qs.shape[1] != self._nq or len(qs) == 0 or len(t) != len(qs):
            raise ValueError(f"result: expected q of shape (N, {self._nq}) and t of shape (N,), got {qs.shape} and {t.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(qs))) or np.any(np.diff(t) < 0):
            raise ValueError("result: expected finite samples at increasing times")
        if self._floating:
            try:
                self.robot.link_poses(qs)  # the robot's check of every row's quaternion
            except ValueError as e:
                raise ValueError(f"result: {e}") from None
        if not (isinstance(speed, (int, float, np.floating)) and not isinstance(speed, bool) and math.isfinite(speed) and speed > 0):
            raise ValueError(f"speed: expected a positive number, got {speed!r}")
        for name, value in [("loop", loop), ("wait", wait)]:
            if not isinstance(value, (bool, np.bool_)):
                raise ValueError(f"{name}: expected True or False, got {value!r}")
        self.pause()
        with self._lock:
            self._check_open()
            pb = _Playback(t=t, q=qs, speed=float(speed), loop=bool(loop))
            self._playback = pb
            self._playback_gui(pb)
            self._start(pb, 0)
        if wait:
            try:
                self.wait()
            except KeyboardInterrupt:
                self.pause()
                raise

    def wait(self, timeout: float | None = None) -> bool:
        """Waits until the playback ends (at most ``timeout`` seconds); returns whether it
        has ended."""
        pb = self._playback
        thread = pb.thread if pb is not None else None
        if thread is None:
            return True
        deadline = None if timeout is None else time.monotonic() + timeout
        while thread.is_alive():
            left = None if deadline is None else deadline - time.monotonic()
            if left is not None and left <= 0:
                return False
            thread.join(0.1 if left is None else min(0.1, left))
        return True

    def pause(self) -> None:
        """Stops the playback where it is (the time slider or the play button resume it)."""
        pb = self._playback
        if pb is None or pb.thread is None:
            return
        pb.stop.set()
        if pb.thread is not threading.current_thread():
            pb.thread.join(timeout=5.0)
        pb.playing = False
        pb.thread = None
        self._set_gui_values(playing=False)

    @property
    def playing(self) -> bool:
        """Whether a simulation is being played."""
        pb = self._playback
        return pb is not None and pb.thread is not None and pb.thread.is_alive()

    def _start(self, pb: _Playback, index: int) -> None:
        pb.stop = threading.Event()
        pb.index = index
        pb.clock = time.monotonic() - (pb.t[index] - pb.t[0]) / pb.speed
        pb.playing = True
        pb.thread = threading.Thread(target=self._run, args=(pb,), name="robodyn-viewer-playback", daemon=True)
        self._set_gui_values(playing=True)
        pb.thread.start()

    def _run(self, pb: _Playback) -> None:
        t, n = pb.t, len(pb.t)
        try:
            self._show_sample(pb, pb.index)
            while not pb.stop.is_set():
                now = pb.t[0] + (time.monotonic() - pb.clock) * pb.speed
                k = int(np.searchsorted(t, now, side="right")) - 1
                k = min(max(k, 0), n - 1)
                if k != pb.index:
                    self._show_sample(pb, k)
                if now >= t[-1]:
                    if not pb.loop:
                        break
                    pb.clock = time.monotonic()
                    self._show_sample(pb, 0)
                pb.stop.wait(1 / 60)
        except RuntimeError:  # the viewer was closed under the thread
            pass
        finally:
            pb.playing = False
            if not pb.stop.is_set():
                self._set_gui_values(playing=False)

    def _show_sample(self, pb: _Playback, k: int) -> None:
        pb.index = k
        self.display(pb.q[k])
        self._set_gui_values(time=float(pb.t[k]))

    def _playback_gui(self, pb: _Playback) -> None:
        gui = self._server.gui
        t0, t1 = float(pb.t[0]), float(pb.t[-1])
        step = (t1 - t0) / max(len(pb.t) - 1, 1) if t1 > t0 else 1.0
        if self._gui_playback is not None:
            self._gui_playback["folder"].remove()  # and the controls in it
        folder = gui.add_folder("Playback")
        with folder:
            slider = gui.add_slider("t (s)", min=t0, max=max(t1, t0 + step), step=step, initial_value=t0)
            button = gui.add_button("Pause")
            speed = gui.add_number("Speed", initial_value=pb.speed, min=0.01, max=100.0, step=0.01)
        self._gui_playback = {"folder": folder, "slider": slider, "button": button, "speed": speed}

        @slider.on_update
        def _(_event) -> None:
            if self._updating_gui or self._playback is not pb:
                return
            self.pause()
            k = int(np.argmin(np.abs(pb.t - slider.value)))
            self._show_sample(pb, k)

        @button.on_click
        def _(_event) -> None:
            if self._playback is not pb:
                return
            if self.playing:
                self.pause()
            else:
                with self._lock:
                    if not self._closed:
                        self._start(pb, 0 if pb.index >= len(pb.t) - 1 else pb.index)

        @speed.on_update
        def _(_event) -> None:
            if self._updating_gui or not speed.value > 0:
                return
            now = pb.t[pb.index]
            pb.speed = float(speed.value)
            pb.clock = time.monotonic() - (now - pb.t[0]) / pb.speed

    def _set_gui_values(self, *, q=None, frames=None, tool_frame=None, com=None, time=None, playing=None) -> None:
        """Mirrors the state in the page's controls without triggering their callbacks."""
        if self._closed:
            return
        with self._lock:
            self._updating_gui = True
            try:
                if q is not None:
                    values = list(q[self._joints])
                    if self._floating:
                        values = self._base_values(q) + values
                    for s, v in zip(self._base_sliders + self._joint_sliders, values):
                        s.value = float(np.clip(v, s.min, s.max))
                if frames is not None:
                    self._gui_frames.value = bool(frames)
                if tool_frame is not None:
                    self._gui_tool.value = bool(tool_frame)
                if com is not None:
                    self._gui_com.value = bool(com)
                if self._gui_playback is not None:
                    if time is not None:
                        self._gui_playback["slider"].value = time
                    if playing is not None:
                        self._gui_playback["button"].label = "Pause" if playing else "Play"
            finally:
                self._updating_gui = False

    # ---------------------------------------------------------------- lifetime

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError("the viewer is closed")

    @property
    def closed(self) -> bool:
        """Whether ``close()`` has stopped the server."""
        return self._closed

    def close(self) -> None:
        """Stops the playback and the server (idempotent)."""
        if self._closed:
            return
        try:
            self.pause()
        finally:
            self._closed = True
            server = getattr(self, "_server", None)
            if server is not None:
                with contextlib.redirect_stdout(io.StringIO()):
                    server.stop()

    def __enter__(self) -> "Viewer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self._closed else self.url
        return f"<robodyn.viewer.Viewer of {self.robot.name!r} at {state}>"


def show(robot, q=None, **kwargs) -> Viewer:
    """Starts a :class:`Viewer` of ``robot`` showing ``q`` and returns it; the keyword
    arguments are the Viewer's."""
    return Viewer(robot, q=q, **kwargs)


def _attach() -> None:
    """Makes ``show`` a method of Robot and FloatingRobot, and has ``Robot.from_urdf`` and
    ``Robot.from_urdf_string`` record the file (or text) each robot, fixed or floating, came
    from."""
    import functools
    import inspect

    from ._robodyn import Robot

    def robot_show(self, q=None, **kwargs) -> Viewer:
        return show(self, q, **kwargs)

    robot_show.__doc__ = (
        "Shows the robot at ``q`` in a 3-D viewer in the web browser and returns the "
        ":class:`robodyn.viewer.Viewer` (its address is ``viewer.url``). ``q``: n values, or nq "
        "for a floating robot, whose base is drawn where q puts it (by default zeros, or the "
        "floating robot's ``neutral()``, the joints clipped into their limits); the keyword arguments "
        "are the Viewer's (``port``, ``host``, ``open``, ``package_dirs``, ``urdf``, ...). Needs "
        "viser: ``pip install 'robodyn[viewer]'``."
    )
    robot_show.__name__ = robot_show.__qualname__ = "show"
    Robot.show = robot_show
    FloatingRobot.show = robot_show

    original_from_urdf = Robot.__dict__["from_urdf"]
    original_from_urdf_string = Robot.__dict__["from_urdf_string"]
    load_file = getattr(original_from_urdf, "__func__", original_from_urdf)
    load_text = getattr(original_from_urdf_string, "__func__", original_from_urdf_string)
    if getattr(load_file, "_records_source", False):
        return

    @functools.wraps(load_file)
    def from_urdf(path, *args, **kwargs):
        robot = load_file(path, *args, **kwargs)
        try:
            _record_source(robot, os.path.abspath(os.fspath(path)), None)
        except TypeError:
            pass
        return robot

    @functools.wraps(load_text)
    def from_urdf_string(xml, *args, **kwargs):
        robot = load_text(xml, *args, **kwargs)
        if isinstance(xml, str):
            _record_source(robot, None, xml)
        return robot

    for wrapper, original in ((from_urdf, load_file), (from_urdf_string, load_text)):
        wrapper._records_source = True  # type: ignore[attr-defined]
        try:
            wrapper.__signature__ = inspect.signature(original)  # type: ignore[attr-defined]
        except (TypeError, ValueError):
            pass
    Robot.from_urdf = staticmethod(from_urdf)
    Robot.from_urdf_string = staticmethod(from_urdf_string)
