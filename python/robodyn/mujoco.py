"""MuJoCo models (needs the official ``mujoco`` package: ``pip install 'robodyn[mujoco]'``).

These functions are also ``Robot.from_mjcf(path, strict=False)``,
``Robot.from_mujoco(model, strict=False)``, ``robot.from_mujoco_state(qpos, qvel)``,
``robot.mujoco_state(q, v)`` and ``robot.to_mjcf()``.

Loading. MuJoCo's own compiler reads the file (defaults and classes, ``<include>``, angle
units, every orientation form, inertias from geoms, ``balanceinertia``, ``boundmass``), and
the robot is built from the compiled ``mujoco.MjModel``, never from the XML:

- every body is a link of the same name whose frame is MuJoCo's body frame (``body_pos``,
  ``body_quat`` in the parent body; the world body is the root link ``world``), with the
  body's mass, centre of mass (``body_ipos``) and inertia (the principal moments
  ``body_inertia`` in the frame ``body_iquat``);
- a hinge joint is a revolute joint, a slide joint a prismatic one, about or along
  ``jnt_axis`` through the anchor ``jnt_pos`` (body frame); robodyn's q is MuJoCo's qpos
  (the joint's ``ref`` is folded into the placement, so that the link frames are MuJoCo's
  body frames at every qpos); a body with several joints becomes a chain in MuJoCo's dof
  order through massless frames named ``<body>/<joint>``; a body without joints is welded
  to its parent;
- ``armature`` (with ``gear² · armature`` of the joint's actuators) is the reflected rotor
  inertia (motor inertia, gear ratio 1), ``damping`` (with ``gear² · damping`` of its
  actuators) the viscous friction B, ``frictionloss`` the Coulomb friction level
  (robodyn's friction enters where ``friction=True`` is asked for; MuJoCo's frictionloss is
  a soft constraint, robodyn's Coulomb term Tc·sign q̇), ``range`` of a limited joint the
  position limits, the joint's ``actuatorfrcrange`` and a symmetric torque range of a
  single motor on the joint (``gear · forcerange``, ``gear · gain · ctrlrange``) the effort
  limit, and ``opt.gravity`` (zero where gravity is disabled) the gravity.

What robodyn cannot represent is listed in one :class:`MujocoConversionWarning` (a
ValueError with ``strict=True``): equality constraints, tendons, actuators that are not
plain joint torque sources (activation dynamics, gains and biases of servos, transmissions
through tendons or sites), contacts (geoms that collide, explicit pairs), joint springs,
nonlinear damping, gravity compensation, fluid forces, mocap bodies, flex bodies, plugins.
A free joint on a child of the world body (the root of a walking or flying model: Ant,
Humanoid, quadrupeds) makes the robot a :class:`robodyn.FloatingRobot` whose root link is
that body; bodies fixed to the world beside it are left out (listed in the warning).
Ball joints, and free joints elsewhere, are not loaded yet: a model with them is a
ValueError naming them.

State. robodyn's coordinates are MuJoCo's, in qpos/qvel order: q = qpos, v = qvel for
hinge and slide joints. A free joint's differ: MuJoCo's qpos holds [x, y, z, qw, qx, qy,
qz] (scalar first) and its qvel [ṗ in world axes, ω in body axes]; robodyn's (Pinocchio's)
q holds [x, y, z, qx, qy, qz, qw] and v [Rᵀṗ, ω], both in body axes. ``robot.from_mujoco_state(qpos, qvel)``
and ``robot.mujoco_state(q, v)`` convert (batches (N, nq) too) and check the shapes; they
work on robots made by ``from_mujoco``/``from_mjcf`` (and on equal robots: copies and
pickles), which this module remembers, and refuse any other robot with a ValueError.

Writing. ``robot.to_mjcf()`` writes MJCF that MuJoCo compiles back to the same dynamics:
one body per link frame, with an explicit ``<inertial>`` (``fullinertia``), hinge and slide
joints with their axis, range, armature, damping and frictionloss, the effort limits as
``actuatorfrcrange``, ``<option gravity>`` and ``<compiler angle="radian"
inertiafromgeom="false">``. MuJoCo refuses a moving body without mass or inertia: a
massless body between two joints (a massless URDF link between two joints) is merged into
the next body, which then carries both joints (the merged link's frame is not a MuJoCo
body); the tool is a site ``tool`` on its link's body.
"""

from __future__ import annotations

import math
import os
import threading
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "MujocoConversionWarning",
    "from_mjcf",
    "from_mujoco",
    "from_mujoco_state",
    "mujoco_state",
    "mujoco_step_derivatives",
    "to_mjcf",
]


class MujocoConversionWarning(UserWarning):
    """A MuJoCo model holds what robodyn cannot represent (constraints, tendons, contacts,
    actuator dynamics, ...): the robot is loaded without it. The message lists every item."""


def _mujoco():
    try:
        import mujoco
    except ImportError as e:
        raise ImportError("MuJoCo models need the mujoco package: pip install 'robodyn[mujoco]'") from e
    return mujoco


# --------------------------------------------------------------------------------------
# Rotations and poses (4×4 homogeneous transforms)


def _quat_matrix(q) -> np.ndarray:
    """The rotation of a quaternion (w, x, y, z), MuJoCo's order; normalised first."""
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _matrix_quat(R: np.ndarray) -> np.ndarray:
    """A unit quaternion (w, x, y, z) of the rotation R (Shepperd's method), w ≥ 0."""
    t = np.trace(R)
    if t > 0:
        s = 2.0 * math.sqrt(1.0 + t)
        q = np.array([0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s])
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(max(1.0 + R[i, i] - R[j, j] - R[k, k], 0.0))
        q = np.empty(4)
        q[0] = (R[k, j] - R[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (R[j, i] + R[i, j]) / s
        q[1 + k] = (R[k, i] + R[i, k]) / s
    if q[0] < 0:
        q = -q
    return q / np.linalg.norm(q)


def _rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rpy(R: np.ndarray) -> tuple[float, float, float]:
    """URDF's (roll, pitch, yaw) of R = Rz(yaw)·Ry(pitch)·Rx(roll). The roll is fitted to the
    rest of R once pitch and yaw are known, so that the angles give R back to rounding also
    near pitch = ±π/2 (where yaw alone is ill-determined)."""
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    yaw = math.atan2(R[1, 0], R[0, 0]) if math.hypot(R[0, 0], R[1, 0]) > 1e-300 else 0.0
    M = _rot_y(pitch).T @ _rot_z(yaw).T @ R
    roll = math.atan2(M[2, 1], M[1, 1])
    return roll, pitch, yaw


def _axis_angle(axis, angle: float) -> np.ndarray:
    """Rotation by `angle` about the unit vector `axis` (Rodrigues)."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def _pose(R=None, p=None) -> np.ndarray:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    if p is not None:
        T[:3, 3] = p
    return T


def _inverse(T: np.ndarray) -> np.ndarray:
    R, p = T[:3, :3], T[:3, 3]
    return _pose(R.T, -R.T @ p)


def _num(x: float) -> str:
    """A float written so that it reads back bitwise ("inf", "-inf" for infinities)."""
    x = float(x)
    if x == 0.0:
        return "0.0"  # no "-0.0"
    return repr(x)


def _nums(v) -> str:
    return " ".join(_num(x) for x in np.asarray(v, dtype=float).ravel())


def _origin(T: np.ndarray) -> str:
    return f'<origin xyz="{_nums(T[:3, 3])}" rpy="{_nums(_rpy(T[:3, :3]))}"/>'


def _xml_attr(s: str) -> str:
    return s.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;").replace(">", "&gt;")


# --------------------------------------------------------------------------------------
# The registry of robots that came from MuJoCo


@dataclass(frozen=True)
class _MujocoCoordinates:
    """How a robot's coordinates sit in MuJoCo's qpos and qvel."""

    nq: int
    nv: int
    joints: tuple[str, ...]
    # The model's root body moves on a free joint (qpos [x y z qw qx qy qz], qvel [ṗ in
    # world axes, ω in body axes]): the robot is a FloatingRobot.
    floating: bool = False


_REGISTRY: dict[Any, _MujocoCoordinates] = {}
_REGISTRY_LOCK = threading.Lock()


def _register(robot, coordinates: _MujocoCoordinates) -> None:
    with _REGISTRY_LOCK:
        _REGISTRY[robot] = coordinates


def _coordinates_of(robot) -> _MujocoCoordinates:
    try:
        with _REGISTRY_LOCK:
            found = _REGISTRY.get(robot)
    except TypeError:
        found = None
    if found is None:
        raise ValueError(
            "robot: expected a robot loaded by Robot.from_mujoco or Robot.from_mjcf (or a copy of "
            f"one), got robot {getattr(robot, 'name', robot)!r}, which did not come from MuJoCo; "
            "its coordinates are robodyn's own"
        )
    return found


def _state_rows(name: str, x, width: int, what: str) -> np.ndarray:
    try:
        a = np.array(x, dtype=float)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}: expected an array of floats of shape ({width},) or (N, {width}), got {x!r}") from e
    if a.ndim not in (1, 2) or a.shape[-1] != width:
        raise ValueError(f"{name}: expected shape ({width},) or (N, {width}) ({what}), got {a.shape}")
    if not np.all(np.isfinite(a)):
        row = int(np.argwhere(~np.isfinite(a))[0][0])
        where = f" (row {row})" if a.ndim == 2 else ""
        raise ValueError(f"{name}: expected finite numbers, got {a[row] if a.ndim == 2 else a}{where}")
    return a


def _check_batches(a: np.ndarray, b: np.ndarray, na: str, nb: str) -> None:
    if a.ndim != b.ndim or (a.ndim == 2 and a.shape[0] != b.shape[0]):
        raise ValueError(f"{nb}: expected the batch shape of {na} {a.shape[:-1]}, got {b.shape[:-1]}")


def from_mujoco_state(robot, qpos, qvel) -> tuple[np.ndarray, np.ndarray]:
    """(q, v): robodyn's coordinates of MuJoCo's state (qpos, qvel) of the model the robot was
    loaded from; (nq,) and (nv,), or batches (N, nq) and (N, nv). For hinge and slide joints
    q = qpos and v = qvel; a free joint's quaternion moves its scalar last and its linear
    velocity into the body's axes (v = Rᵀṗ). A robot that did not come from MuJoCo is a
    ValueError."""
    c = _coordinates_of(robot)
    qpos = _state_rows("qpos", qpos, c.nq, "MuJoCo's nq")
    qvel = _state_rows("qvel", qvel, c.nv, "MuJoCo's nv")
    _check_batches(qpos, qvel, "qpos", "qvel")
    if not c.floating:
        return qpos, qvel
    q = np.concatenate([qpos[..., :3], qpos[..., 4:7], qpos[..., 3:4], qpos[..., 7:]], axis=-1)
    norm = np.linalg.norm(q[..., 3:7], axis=-1, keepdims=True)
    R = _rotations_xyzw(q[..., 3:7] / norm)
    v = qvel.copy()
    v[..., :3] = np.einsum("...ji,...j->...i", R, qvel[..., :3])  # Rᵀ ṗ: the body's axes
    return q, v


def mujoco_state(robot, q, v) -> tuple[np.ndarray, np.ndarray]:
    """(qpos, qvel): MuJoCo's state of robodyn's (q, v), the inverse of
    :func:`from_mujoco_state`; batches (N, n) too."""
    c = _coordinates_of(robot)
    q = _state_rows("q", q, c.nq, "the robot's coordinates")
    v = _state_rows("v", v, c.nv, "the robot's velocities")
    _check_batches(q, v, "q", "v")
    if not c.floating:
        return q, v
    qpos = np.concatenate([q[..., :3], q[..., 6:7], q[..., 3:6], q[..., 7:]], axis=-1)
    R = _rotations_xyzw(q[..., 3:7] / np.linalg.norm(q[..., 3:7], axis=-1, keepdims=True))
    qvel = v.copy()
    qvel[..., :3] = np.einsum("...ij,...j->...i", R, v[..., :3])  # R v: world axes
    return qpos, qvel


def _rotations_xyzw(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4) in (x, y, z, w) order."""
    x, y, z, w = (quat[..., k] for k in range(4))
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
        ],
        axis=-2,
    )


# --------------------------------------------------------------------------------------
# MjModel -> Robot


def _names(mujoco, model, kind, count: int, prefix: str) -> list[str]:
    """Names of MuJoCo objects, unnamed ones given `prefix<id>` (unique)."""
    names = [mujoco.mj_id2name(model, kind, i) or "" for i in range(count)]
    used = set(names)
    for i, n in enumerate(names):
        if not n:
            candidate = f"{prefix}{i}"
            while candidate in used:
                candidate += "_"
            names[i] = candidate
            used.add(candidate)
    return names


def _unique(base: str, used: set[str]) -> str:
    name, k = base, 1
    while name in used:
        name = f"{base}_{k}"
        k += 1
    used.add(name)
    return name


def _free_root(mujoco, model) -> int | None:
    """The body on the model's one free joint, when that joint can be the floating base: the
    only joint of a child of the world, with no other moving tree beside it; else None."""
    free = int(mujoco.mjtJoint.mjJNT_FREE)
    frees = [j for j in range(model.njnt) if int(model.jnt_type[j]) == free]
    if len(frees) != 1:
        return None
    b = int(model.jnt_bodyid[frees[0]])
    if int(model.body_parentid[b]) != 0 or int(model.body_jntnum[b]) != 1:
        return None
    for other in range(1, model.nbody):
        if other != b and _root_child(model, other) != b and int(model.body_jntnum[other]) > 0:
            return None  # a second moving tree on the world
    return b


def _root_child(model, b: int) -> int:
    """The child of the world whose subtree holds body b."""
    while int(model.body_parentid[b]) != 0:
        b = int(model.body_parentid[b])
    return b


def _refused_joints(mujoco, model, joint_names: list[str]) -> list[str]:
    kinds = {int(mujoco.mjtJoint.mjJNT_FREE): "free", int(mujoco.mjtJoint.mjJNT_BALL): "ball"}
    root = _free_root(mujoco, model)
    return [
        f"{joint_names[j]!r} ({kinds[int(t)]})"
        for j, t in enumerate(np.asarray(model.jnt_type).ravel())
        if int(t) in kinds and not (root is not None and int(model.jnt_bodyid[j]) == root)
    ]


def _actuator_joint(mujoco, model, a: int) -> int | None:
    """The joint a plain torque source drives (joint transmission, no activation dynamics,
    a fixed gain and no bias), else None."""
    if int(model.actuator_trntype[a]) != int(mujoco.mjtTrn.mjTRN_JOINT):
        return None
    if int(model.actuator_dyntype[a]) != int(mujoco.mjtDyn.mjDYN_NONE):
        return None
    if int(model.actuator_gaintype[a]) != int(mujoco.mjtGain.mjGAIN_FIXED):
        return None
    if int(model.actuator_biastype[a]) != int(mujoco.mjtBias.mjBIAS_NONE):
        return None
    return int(model.actuator_trnid[a, 0])


def _unsupported(mujoco, model, body_names, joint_names) -> list[str]:
    """What the robot cannot hold, one entry per kind, naming the objects."""
    found: list[str] = []

    def listing(names: list[str], limit: int = 6) -> str:
        shown = ", ".join(repr(n) for n in names[:limit])
        return shown + (f" and {len(names) - limit} more" if len(names) > limit else "")

    if model.neq:
        names = _names(mujoco, model, mujoco.mjtObj.mjOBJ_EQUALITY, model.neq, "equality")
        found.append(f"{model.neq} equality constraint(s) ({listing(names)})")
    if model.ntendon:
        names = _names(mujoco, model, mujoco.mjtObj.mjOBJ_TENDON, model.ntendon, "tendon")
        found.append(f"{model.ntendon} tendon(s) ({listing(names)})")
    if model.nu:
        names = _names(mujoco, model, mujoco.mjtObj.mjOBJ_ACTUATOR, model.nu, "actuator")
        odd = [names[a] for a in range(model.nu) if _actuator_joint(mujoco, model, a) is None]
        if odd:
            found.append(
                f"{len(odd)} actuator(s) that are not plain joint torque sources: activation dynamics, "
                f"servo gains or biases, or tendon/site transmissions ({listing(odd)}); robodyn's input "
                "is the joint torque (MuJoCo's qfrc_actuator)"
            )
    if not (int(model.opt.disableflags) & int(mujoco.mjtDisableBit.mjDSBL_CONTACT)):
        colliding = [
            g for g in range(model.ngeom) if int(model.geom_contype[g]) != 0 or int(model.geom_conaffinity[g]) != 0
        ]
        if colliding or model.npair:
            found.append(
                f"contacts: {len(colliding)} geom(s) that collide and {model.npair} explicit contact pair(s)"
            )
    stiff = [joint_names[j] for j in range(model.njnt) if float(model.jnt_stiffness[j]) != 0.0]
    if hasattr(model, "jnt_stiffnesspoly"):
        stiff += [
            joint_names[j]
            for j in range(model.njnt)
            if np.any(np.asarray(model.jnt_stiffnesspoly[j]) != 0.0) and joint_names[j] not in stiff
        ]
    if stiff:
        found.append(f"joint springs (stiffness) on {listing(stiff)}")
    if hasattr(model, "dof_dampingpoly"):
        poly = [
            joint_names[int(model.dof_jntid[d])]
            for d in range(model.nv)
            if np.any(np.asarray(model.dof_dampingpoly[d]) != 0.0)
        ]
        if poly:
            found.append(f"nonlinear damping on {listing(poly)}")
    gravcomp = [body_names[b] for b in range(model.nbody) if float(model.body_gravcomp[b]) != 0.0]
    if gravcomp:
        found.append(f"gravity compensation on {listing(gravcomp)}")
    fluid = float(model.opt.density) != 0.0 or float(model.opt.viscosity) != 0.0
    if fluid:
        found.append(f"fluid forces (density {float(model.opt.density)}, viscosity {float(model.opt.viscosity)})")
    if model.nmocap:
        mocap = [body_names[b] for b in range(model.nbody) if int(model.body_mocapid[b]) >= 0]
        found.append(f"mocap bodies, held at their model pose ({listing(mocap)})")
    if model.nflex:
        found.append(f"{model.nflex} flex (deformable) object(s)")
    if model.nplugin:
        found.append(f"{model.nplugin} plugin instance(s)")
    return found


def _effort_limits(mujoco, model) -> np.ndarray:
    """Per joint, the symmetric torque bound of its actuator force range and of a single
    plain motor on it (inf where none)."""
    limit = np.full(model.njnt, np.inf)
    for j in range(model.njnt):
        if int(model.jnt_actfrclimited[j]):
            lo, hi = (float(x) for x in model.jnt_actfrcrange[j])
            if lo == -hi:
                limit[j] = hi
    motors: dict[int, list[int]] = {}
    for a in range(model.nu):
        driven = _actuator_joint(mujoco, model, a)
        if driven is not None:
            motors.setdefault(driven, []).append(a)
    for j, acts in motors.items():
        if len(acts) != 1:
            continue
        a = acts[0]
        gear = abs(float(model.actuator_gear[a, 0]))
        bounds = []
        if int(model.actuator_forcelimited[a]):
            lo, hi = (float(x) for x in model.actuator_forcerange[a])
            if lo == -hi:
                bounds.append(gear * hi)
        if int(model.actuator_ctrllimited[a]):
            lo, hi = (float(x) for x in model.actuator_ctrlrange[a])
            if lo == -hi:
                bounds.append(gear * abs(float(model.actuator_gainprm[a, 0])) * hi)
        if bounds:
            limit[j] = min(limit[j], min(bounds))
    return limit


def _urdf_from_model(mujoco, model, body_names, joint_names, root: int | None = None) -> tuple[str, list[str]]:
    """URDF text of the model for robodyn's loader, and the joint names in qpos order. With
    `root` (the body on the free joint) the URDF's root link is that body, and the bodies
    outside its subtree (fixed to the world) are left out."""
    hinge, slide = int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)
    gravity = np.array(model.opt.gravity, dtype=float)
    if int(model.opt.disableflags) & int(mujoco.mjtDisableBit.mjDSBL_GRAVITY):
        gravity = np.zeros(3)
    armature = np.array(model.dof_armature, dtype=float)
    damping = np.array(model.dof_damping, dtype=float)
    for a in range(model.nu):
        if int(model.actuator_trntype[a]) != int(mujoco.mjtTrn.mjTRN_JOINT):
            continue
        d = int(model.jnt_dofadr[int(model.actuator_trnid[a, 0])])
        g2 = float(model.actuator_gear[a, 0]) ** 2
        if hasattr(model, "actuator_armature"):
            armature[d] += g2 * float(model.actuator_armature[a])
        if hasattr(model, "actuator_damping"):
            damping[d] += g2 * float(model.actuator_damping[a])
    effort = _effort_limits(mujoco, model)

    used_links = set(body_names)
    used_joints = set(joint_names)
    links: list[str] = []
    joints: list[str] = []
    order: list[str] = []

    def inertial(b: int) -> str:
        m = float(model.body_mass[b])
        R = _quat_matrix(model.body_iquat[b])
        I = R @ np.diag(np.asarray(model.body_inertia[b], dtype=float)) @ R.T
        I = 0.5 * (I + I.T)
        return (
            f'<inertial><origin xyz="{_nums(model.body_ipos[b])}" rpy="0.0 0.0 0.0"/><mass value="{_num(m)}"/>'
            f'<inertia ixx="{_num(I[0, 0])}" ixy="{_num(I[0, 1])}" ixz="{_num(I[0, 2])}" '
            f'iyy="{_num(I[1, 1])}" iyz="{_num(I[1, 2])}" izz="{_num(I[2, 2])}"/></inertial>'
        )

    if root is None:
        links.append(f'  <link name="{_xml_attr(body_names[0])}">{inertial(0) if model.body_mass[0] > 0 else ""}</link>')
    else:
        links.append(f'  <link name="{_xml_attr(body_names[root])}">{inertial(root)}</link>')
    for b in range(1, model.nbody):
        if root is not None and (b == root or _root_child(model, b) != root):
            continue
        name = body_names[b]
        parent = body_names[int(model.body_parentid[b])]
        links.append(f'  <link name="{_xml_attr(name)}">{inertial(b)}</link>')
        pending = _pose(_quat_matrix(model.body_quat[b]), model.body_pos[b])
        previous = parent
        first, count = int(model.body_jntadr[b]), int(model.body_jntnum[b])
        for j in range(first, first + count):
            kind = int(model.jnt_type[j])
            axis = np.asarray(model.jnt_axis[j], dtype=float)
            axis = axis / np.linalg.norm(axis)
            ref = float(model.qpos0[int(model.jnt_qposadr[j])])
            d = int(model.jnt_dofadr[j])
            if kind == hinge:
                anchor = np.asarray(model.jnt_pos[j], dtype=float)
                origin = pending @ _pose(None, anchor) @ _pose(_axis_angle(axis, -ref))
                after = _pose(None, -anchor)
            else:
                assert kind == slide, "free and ball joints are refused before"
                anchor = np.zeros(3)
                origin = pending @ _pose(None, -ref * axis)
                after = np.eye(4)
            last = j == first + count - 1
            if last and not np.any(anchor):
                child = name
            else:
                child = _unique(f"{name}/{joint_names[j]}", used_links)
                links.append(f'  <link name="{_xml_attr(child)}"/>')
            limited = bool(model.jnt_limited[j])
            lo, hi = (float(x) for x in model.jnt_range[j]) if limited else (-math.inf, math.inf)
            if kind == hinge:
                urdf_kind = "revolute" if limited else "continuous"
            else:
                urdf_kind = "prismatic"
            limit = f'<limit lower="{_num(lo)}" upper="{_num(hi)}"' if urdf_kind != "continuous" else "<limit"
            e = float(effort[j])
            limit += f' effort="{_num(e if math.isfinite(e) else 0.0)}" velocity="0.0"/>'
            if urdf_kind == "continuous" and not math.isfinite(e):
                limit = ""
            dynamics = ""
            if damping[d] != 0.0 or float(model.dof_frictionloss[d]) != 0.0:
                dynamics = f'<dynamics damping="{_num(damping[d])}" friction="{_num(model.dof_frictionloss[d])}"/>'
            drive = ""
            if armature[d] != 0.0:
                drive = f'<robodyn:drive motor_inertia="{_num(armature[d])}" gear_ratio="1.0"/>'
            joints.append(
                f'  <joint name="{_xml_attr(joint_names[j])}" type="{urdf_kind}"><parent link="{_xml_attr(previous)}"/>'
                f'<child link="{_xml_attr(child)}"/>{_origin(origin)}<axis xyz="{_nums(axis)}"/>'
                f"{limit}{dynamics}{drive}</joint>"
            )
            order.append(joint_names[j])
            previous = child
            pending = after
        if previous != name:
            fixed = _unique(f"{name}_weld", used_joints)
            joints.append(
                f'  <joint name="{_xml_attr(fixed)}" type="fixed"><parent link="{_xml_attr(previous)}"/>'
                f'<child link="{_xml_attr(name)}"/>{_origin(pending)}</joint>'
            )
    # Joints in body order: a depth-first walk of the links visits the children in file
    # order, which is MuJoCo's body (and so dof) order.
    text = (
        '<?xml version="1.0"?>\n'
        '<robot name="{}" xmlns:robodyn="https://docs.rs/robodyn/urdf">\n'.format(_xml_attr(_model_name(mujoco, model)))
        + "\n".join(links)
        + "\n"
        + "\n".join(joints)
        + f'\n  <robodyn:gravity xyz="{_nums(gravity)}"/>\n</robot>\n'
    )
    return text, order


def _model_name(mujoco, model) -> str:
    try:
        name = model.names[: model.names.index(b"\0")].decode() if isinstance(model.names, bytes) else ""
    except Exception:  # pragma: no cover - the model's name is cosmetic
        name = ""
    return name or "mujoco"


def from_mujoco(model, strict: bool = False):
    """The robot of a compiled MuJoCo model (``mujoco.MjModel``) made of hinge and slide
    joints, on a free joint when its root body has one (then a ``FloatingRobot``); see the
    module's documentation for the mapping. What robodyn cannot represent is listed in one
    :class:`MujocoConversionWarning`, or refused with a ValueError when ``strict=True``;
    ball joints are always a ValueError (not supported yet)."""
    mujoco = _mujoco()
    from ._robodyn import Robot

    if not isinstance(model, mujoco.MjModel):
        raise ValueError(f"model: expected a mujoco.MjModel, got {type(model).__name__}")
    body_names = _names(mujoco, model, mujoco.mjtObj.mjOBJ_BODY, model.nbody, "body")
    joint_names = _names(mujoco, model, mujoco.mjtObj.mjOBJ_JOINT, model.njnt, "joint")
    refused = _refused_joints(mujoco, model, joint_names)
    if refused:
        raise ValueError(
            f"model: expected hinge and slide joints (and one free joint on a child of the world), got "
            f"free/ball joint(s) {', '.join(refused)}: ball joints, and free joints other than one floating "
            "base, are not supported yet"
        )
    root = _free_root(mujoco, model)
    unsupported = _unsupported(mujoco, model, body_names, joint_names)
    if root is not None:
        d = int(model.jnt_dofadr[int(model.body_jntadr[root])])
        if np.any(np.asarray(model.dof_armature[d : d + 6]) != 0) or np.any(np.asarray(model.dof_damping[d : d + 6]) != 0):
            unsupported.append(f"armature or damping on the free joint of body {body_names[root]!r}")
        static = [body_names[b] for b in range(1, model.nbody) if _root_child(model, b) != root]
        if static:
            unsupported.append(
                f"bodies fixed to the world beside the floating body ({', '.join(repr(n) for n in static[:6])})"
            )
    if unsupported and strict:
        raise ValueError(
            "model: expected only what robodyn represents (strict=True), got: " + "; ".join(unsupported)
        )
    if unsupported:
        warnings.warn(
            MujocoConversionWarning(
                f"MuJoCo model {_model_name(mujoco, model)!r}: robodyn does not represent, and leaves out: "
                + "; ".join(unsupported)
            ),
            stacklevel=3,
        )
    text, order = _urdf_from_model(mujoco, model, body_names, joint_names, root)
    robot = Robot.from_urdf_string(text, strict=strict, floating_base=root is not None)
    names = list(robot.joint_names)[1:] if root is not None else list(robot.joint_names)
    if names != order:  # pragma: no cover - guards the order argument above
        raise RuntimeError(f"joint order {robot.joint_names} differs from MuJoCo's {order}")
    _register(robot, _MujocoCoordinates(int(model.nq), int(model.nv), tuple(order), root is not None))
    return robot


def from_mjcf(path, strict: bool = False):
    """The robot of an MJCF file, compiled by MuJoCo (``mujoco.MjModel.from_xml_path``); see
    :func:`from_mujoco`."""
    mujoco = _mujoco()
    try:
        p = os.fspath(path)
    except TypeError as e:
        raise ValueError(f"path: expected a file name, got {type(path).__name__}") from e
    if not os.path.isfile(p):
        raise ValueError(f"path: expected an MJCF file, got {p!r}, which does not exist")
    try:
        model = mujoco.MjModel.from_xml_path(p)
    except ValueError as e:
        raise ValueError(f"path: MuJoCo could not compile {p!r}: {e}") from e
    return from_mujoco(model, strict=strict)


# --------------------------------------------------------------------------------------
# Robot -> MJCF

_RD = "{https://docs.rs/robodyn/urdf}"
# MuJoCo's mjMINVAL: the least mass and principal moment of a moving body it compiles.
_MINVAL = 1e-15


def _attr_floats(element, name: str, default) -> np.ndarray:
    if element is None or element.get(name) is None:
        return np.array(default, dtype=float)
    return np.array([float(x) for x in element.get(name).split()], dtype=float)


def _rpy_matrix(rpy) -> np.ndarray:
    r, p, y = (float(x) for x in rpy)
    return _rot_z(y) @ _rot_y(p) @ _rot_x(r)


def _urdf_origin(element) -> np.ndarray:
    o = element.find("origin") if element is not None else None
    if o is None:
        return np.eye(4)
    return _pose(_rpy_matrix(_attr_floats(o, "rpy", [0, 0, 0])), _attr_floats(o, "xyz", [0, 0, 0]))


@dataclass
class _Body:
    """A MuJoCo body being written: its pose in the parent body at q = 0, its joints (in
    its own frame), its inertia (mass, centre of mass, tensor about it, body axes)."""

    name: str
    parent: int | None
    pose: np.ndarray
    joints: list[dict]
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    children: list[int]
    alive: bool = True


def _moved(T: np.ndarray, mass: float, com: np.ndarray, inertia: np.ndarray):
    """An inertia given in frame A, expressed in frame B where T is A in B."""
    R = T[:3, :3]
    return mass, R @ com + T[:3, 3], R @ inertia @ R.T


def _combined(a, b):
    """Sum of two inertias (mass, com, tensor about the com), in one frame."""
    ma, ca, Ia = a
    mb, cb, Ib = b
    m = ma + mb
    if m <= 0.0:
        return 0.0, np.zeros(3), Ia + Ib
    c = (ma * ca + mb * cb) / m

    def shift(mass, r):
        d = r - c
        return mass * (np.dot(d, d) * np.eye(3) - np.outer(d, d))

    return m, c, Ia + shift(ma, ca) + Ib + shift(mb, cb)


def to_mjcf(robot) -> str:
    """The robot as MJCF that MuJoCo compiles to the same kinematics and dynamics: one body per
    link (named as the link; the root link is MuJoCo's world body when named "world", else a
    body welded to it), an explicit ``<inertial>`` (``fullinertia``) on every body with mass,
    hinge and slide joints with their axis, ``range`` (limited joints), ``armature`` (the
    reflected motor inertia G²·Jm), ``damping`` and ``frictionloss`` (viscous and Coulomb
    friction), the effort limits as ``actuatorfrcrange``, ``<option gravity>`` and
    ``<compiler angle="radian" inertiafromgeom="false"/>``; the tool is a site named "tool".
    Joints keep robodyn's order, which is MuJoCo's dof order.

    MuJoCo refuses a moving body without mass or rotational inertia: a massless link between
    two joints (no mass on it or on the links fixed to it) is merged into the next moving
    body, which then carries both joints, and its frame is not a MuJoCo body. A robot whose
    moving bodies MuJoCo would still refuse (point masses, a massless body with several moving
    children), one whose inertias are not physically consistent, or one with mimic joints is
    a ValueError naming the links or joints. Velocity limits have no MuJoCo counterpart and
    are left out; asymmetric Coulomb friction is written as the mean level, with a
    :class:`MujocoConversionWarning`.

    A :class:`robodyn.FloatingRobot` is written with its root link as a body on a
    ``<freejoint name="root_joint"/>``, which ``Robot.from_mujoco`` loads back as the
    floating base (convert states with ``mujoco_state`` / ``from_mujoco_state``).
    """
    from ._robodyn import FloatingRobot, Robot

    floating = isinstance(robot, FloatingRobot)
    if floating:
        robot = robot.fixed_base
    if not isinstance(robot, Robot):
        raise ValueError(f"robot: expected a robodyn.Robot or FloatingRobot, got {type(robot).__name__}")
    if robot.mimic_joints:
        names = ", ".join(repr(m[0]) for m in robot.mimic_joints)
        raise ValueError(
            f"robot: expected a robot without mimic joints, got mimic joints {names}: MuJoCo couples "
            "joints through equality constraints, not coordinates; load the file with mimic=False"
        )
    findings = robot.check_physical()
    if findings:
        raise ValueError(
            "robot: expected physically consistent inertias (MuJoCo refuses others), got: " + "; ".join(findings)
        )
    root = ET.fromstring(robot.to_urdf())
    def link_of(joint, role: str) -> str:
        element = joint.find(role)
        assert element is not None, "to_urdf writes <parent> and <child> on every joint"
        return str(element.get("link"))

    links = {str(l.get("name")): l for l in root.findall("link")}
    joints = root.findall("joint")
    child_joints: dict[str, list] = {name: [] for name in links}
    is_child = set()
    for j in joints:
        child_joints[link_of(j, "parent")].append(j)
        is_child.add(link_of(j, "child"))
    root_link = next(name for name in links if name not in is_child)

    def link_inertia(name: str):
        inertial = links[name].find("inertial")
        if inertial is None:
            return 0.0, np.zeros(3), np.zeros((3, 3))
        T = _urdf_origin(inertial)
        mass_el = inertial.find("mass")
        mass = float(mass_el.get("value", 0.0)) if mass_el is not None else 0.0
        i = inertial.find("inertia")
        I = np.zeros((3, 3))
        if i is not None:
            g = {k: float(i.get(k, 0.0)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
            I = np.array(
                [[g["ixx"], g["ixy"], g["ixz"]], [g["ixy"], g["iyy"], g["iyz"]], [g["ixz"], g["iyz"], g["izz"]]]
            )
        return _moved(T, mass, np.zeros(3), I)

    asymmetric = []
    bodies: list[_Body] = []
    body_of: dict[str, int] = {}

    def add(name: str, parent: int | None, pose: np.ndarray, joint) -> int:
        m, c, I = link_inertia(name)
        spec = []
        if joint is not None:
            kind = joint.get("type")
            axis = _attr_floats(joint.find("axis"), "xyz", [1, 0, 0])
            limit = joint.find("limit")
            lo = float(limit.get("lower", 0.0)) if limit is not None else -math.inf
            hi = float(limit.get("upper", 0.0)) if limit is not None else math.inf
            if kind == "continuous":
                lo, hi = -math.inf, math.inf
            effort = float(limit.get("effort", 0.0)) if limit is not None else 0.0
            dyn = joint.find("dynamics")
            damping = float(dyn.get("damping", 0.0)) if dyn is not None else 0.0
            coulomb = float(dyn.get("friction", 0.0)) if dyn is not None else 0.0
            drive = joint.find(f"{_RD}drive")
            jm, gear = 0.0, 1.0
            if drive is not None:
                jm = float(drive.get("motor_inertia", 0.0))
                gear = float(drive.get("gear_ratio", 1.0))
                negative = drive.get("coulomb_negative")
                if negative is not None and float(negative) != -coulomb:
                    asymmetric.append(joint.get("name"))
                    coulomb = 0.5 * (coulomb - float(negative))
            spec.append(
                dict(
                    name=joint.get("name"),
                    type="slide" if kind == "prismatic" else "hinge",
                    axis=axis / np.linalg.norm(axis),
                    pos=np.zeros(3),
                    range=(lo, hi) if math.isfinite(lo) and math.isfinite(hi) else None,
                    effort=effort if effort > 0.0 else None,
                    damping=damping,
                    frictionloss=coulomb,
                    armature=gear * gear * jm,
                )
            )
        bodies.append(_Body(name, parent, pose, spec, m, c, I, []))
        index = len(bodies) - 1
        body_of[name] = index
        if parent is not None:
            bodies[parent].children.append(index)
        for j in child_joints[name]:
            movable = j.get("type") != "fixed"
            add(link_of(j, "child"), index, _urdf_origin(j), j if movable else None)
        return index

    add(root_link, None, np.eye(4), None)
    if floating and root_link == "world":
        raise ValueError(
            "robot: expected a floating robot whose root link is not named 'world' (MuJoCo's world "
            "body cannot move), got one"
        )

    # Merge massless moving bodies into the single moving body below them (through massless
    # welded frames), last first so that chains of them collapse into one body.
    def weld_group(b: int):
        """The inertia of b and its welded descendants (b's frame), and the moving bodies
        below them with their poses in b's frame."""
        total = (bodies[b].mass, bodies[b].com, bodies[b].inertia)
        moving, frames = [], []
        stack = [(c, bodies[c].pose) for c in bodies[b].children]
        while stack:
            c, T = stack.pop()
            if bodies[c].joints:
                moving.append((c, T))
                continue
            frames.append(c)
            total = _combined(total, _moved(T, bodies[c].mass, bodies[c].com, bodies[c].inertia))
            stack += [(g, T @ bodies[g].pose) for g in bodies[c].children]
        return total, moving, frames

    def refused(b: int) -> bool:
        (m, _, I), _, _ = weld_group(b)
        moments = np.linalg.eigvalsh(0.5 * (I + I.T)) if m > 0 else np.zeros(3)
        return m <= _MINVAL or bool(np.min(moments) <= _MINVAL)

    for b in reversed(range(1, len(bodies))):
        body = bodies[b]
        if not body.joints or not refused(b):
            continue
        (m, c, I), moving, frames = weld_group(b)
        if m > _MINVAL or len(moving) != 1:
            continue  # reported below
        k, Y = moving[0]
        kid = bodies[k]
        Rt = Y[:3, :3].T
        merged = [dict(j, axis=Rt @ j["axis"], pos=Rt @ (j["pos"] - Y[:3, 3])) for j in body.joints]
        kid.joints = merged + kid.joints
        kid.pose = body.pose @ Y
        kid.parent = body.parent
        assert body.parent is not None, "only moving bodies merge, and the root does not move"
        siblings = bodies[body.parent].children
        siblings[siblings.index(b)] = k
        body.alive = False
        for f in frames:
            bodies[f].alive = False
    # MuJoCo wants positive principal moments in every <inertial>: the inertia of a welded
    # body without them (a point mass, a thin rod) goes to the body it is welded to, which
    # changes nothing of the dynamics. Children first, so that it climbs welded chains.
    for b in reversed(range(1, len(bodies))):
        body = bodies[b]
        if not body.alive or body.joints or body.mass <= 0.0 or body.parent is None:
            continue
        if np.min(np.linalg.eigvalsh(0.5 * (body.inertia + body.inertia.T))) > _MINVAL:
            continue
        parent = bodies[body.parent]
        folded = _moved(body.pose, body.mass, body.com, body.inertia)
        parent.mass, parent.com, parent.inertia = _combined((parent.mass, parent.com, parent.inertia), folded)
        body.mass, body.com, body.inertia = 0.0, np.zeros(3), np.zeros((3, 3))
    bad = [bodies[b].name for b in range(1, len(bodies)) if bodies[b].alive and bodies[b].joints and refused(b)]
    if floating and refused(0):
        bad.insert(0, bodies[0].name)
    if bad:
        raise ValueError(
            "robot: expected moving bodies with mass and rotational inertia (MuJoCo refuses others: "
            f"mass and inertia of moving bodies must be larger than mjMINVAL), got links {bad}"
        )
    if asymmetric:
        warnings.warn(
            MujocoConversionWarning(
                f"asymmetric Coulomb friction on joints {asymmetric} is written as its mean level (MuJoCo's "
                "frictionloss is symmetric)"
            ),
            stacklevel=2,
        )

    out = [
        f'<mujoco model="{_xml_attr(robot.name)}">',
        '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>',
        f'  <option gravity="{_nums(robot.gravity)}"/>',
        "  <worldbody>",
    ]
    # The tool as to_urdf writes it (a tree without a named tool has none).
    tool_element = root.find(f"{_RD}tool")
    tool_link = tool_element.get("link") if tool_element is not None else None
    tool = np.asarray(robot.tool, dtype=float)

    def write(b: int, depth: int) -> None:
        body = bodies[b]
        pad = "  " * depth
        if b == 0 and body.name == "world" and not floating:
            inner = depth
        elif b == 0 and floating:
            # The root body floats on MuJoCo's free joint (qpos [x y z qw qx qy qz]).
            out.append(f'{pad}<body name="{_xml_attr(body.name)}">')
            out.append(f'{pad}  <freejoint name="root_joint"/>')
            inner = depth + 1
        else:
            quat = _matrix_quat(body.pose[:3, :3])
            out.append(f'{pad}<body name="{_xml_attr(body.name)}" pos="{_nums(body.pose[:3, 3])}" quat="{_nums(quat)}">')
            inner = depth + 1
        ipad = "  " * inner
        if b != 0 or floating:
            for j in body.joints:
                attrs = [
                    f'name="{_xml_attr(j["name"])}"',
                    f'type="{j["type"]}"',
                    f'pos="{_nums(j["pos"])}"',
                    f'axis="{_nums(j["axis"])}"',
                ]
                if j["range"] is not None:
                    attrs.append(f'range="{_nums(j["range"])}"')
                if j["armature"]:
                    attrs.append(f'armature="{_num(j["armature"])}"')
                if j["damping"]:
                    attrs.append(f'damping="{_num(j["damping"])}"')
                if j["frictionloss"]:
                    attrs.append(f'frictionloss="{_num(j["frictionloss"])}"')
                if j["effort"] is not None:
                    attrs.append(f'actuatorfrcrange="{_num(-j["effort"])} {_num(j["effort"])}"')
                out.append(f"{ipad}<joint {' '.join(attrs)}/>")
            if body.mass > 0.0:
                I = body.inertia
                full = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
                out.append(
                    f'{ipad}<inertial pos="{_nums(body.com)}" mass="{_num(body.mass)}" fullinertia="{_nums(full)}"/>'
                )
        if body.name == tool_link and body.alive:
            out.append(
                f'{ipad}<site name="tool" pos="{_nums(tool[:3, 3])}" quat="{_nums(_matrix_quat(tool[:3, :3]))}"/>'
            )
        for c in body.children:
            if bodies[c].alive:
                write(c, inner)
        if inner != depth:
            out.append(f"{pad}</body>")

    write(0, 2)
    out += ["  </worldbody>", "</mujoco>", ""]
    return "\n".join(out)


def mujoco_step_derivatives(robot, qpos, qvel, qfrc, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of MuJoCo's semi-implicit Euler step of length ``dt`` in MuJoCo's coordinates:
    what ``mujoco.mjd_transitionFD`` approximates by finite differences, analytically, for
    ``mj_step`` with ``opt.integrator`` Euler and passive forces, actuator dynamics and
    constraints off (MuJoCo's Euler makes joint damping implicit; with damping, compare
    without it). ``qfrc`` is MuJoCo's generalized force held over the step
    (``qfrc_applied``, or the actuators' ``qfrc_actuator``: B through their gear is
    ``B @ moment``). A (2nv, 2nv) maps [δqpos; δqvel], δqpos as ``mj_differentiatePos``
    (a free joint's δp in world axes, its δθ in the body's), to the next step's; B (2nv, nv)
    maps δqfrc. Batches of (N, nq), (N, nv) give (N, ...).

    For hinge and slide joints MuJoCo's coordinates are robodyn's, and this is
    ``step_derivatives(q, v, qfrc, dt, "euler")``; a free joint's differ (its linear
    velocity in world axes, its rotation integrated on SO(3) apart from the position),
    and :meth:`FloatingRobot.mujoco_step_derivatives` composes robodyn's forward-dynamics
    derivatives with those maps (see the Rust docs of ``robodyn::floating::mujoco_step``).
    """
    from ._robodyn import FloatingRobot

    if isinstance(robot, FloatingRobot):
        return robot.mujoco_step_derivatives(qpos, qvel, qfrc, dt)
    q, v = from_mujoco_state(robot, qpos, qvel)
    return robot.step_derivatives(q, v, qfrc, dt, "euler")


# --------------------------------------------------------------------------------------
# Methods of Robot


def _attach() -> None:
    """Makes ``from_mjcf``, ``from_mujoco`` static methods of Robot and ``from_mujoco_state``,
    ``mujoco_state``, ``to_mjcf`` methods (mujoco is imported at the first call)."""
    from ._robodyn import Robot

    def robot_from_mjcf(path, strict: bool = False):
        return from_mjcf(path, strict=strict)

    def robot_from_mujoco(model, strict: bool = False):
        return from_mujoco(model, strict=strict)

    def robot_from_mujoco_state(self, qpos, qvel):
        return from_mujoco_state(self, qpos, qvel)

    def robot_mujoco_state(self, q, v):
        return mujoco_state(self, q, v)

    def robot_to_mjcf(self) -> str:
        return to_mjcf(self)

    def robot_mujoco_step_derivatives(self, qpos, qvel, qfrc, dt):
        return mujoco_step_derivatives(self, qpos, qvel, qfrc, dt)

    for method, function in (
        (robot_from_mjcf, from_mjcf),
        (robot_from_mujoco, from_mujoco),
        (robot_from_mujoco_state, from_mujoco_state),
        (robot_mujoco_state, mujoco_state),
        (robot_to_mjcf, to_mjcf),
        (robot_mujoco_step_derivatives, mujoco_step_derivatives),
    ):
        method.__doc__ = function.__doc__
        method.__name__ = method.__qualname__ = function.__name__
    Robot.from_mjcf = staticmethod(robot_from_mjcf)
    Robot.from_mujoco = staticmethod(robot_from_mujoco)
    Robot.from_mujoco_state = robot_from_mujoco_state
    Robot.mujoco_state = robot_mujoco_state
    from ._robodyn import FloatingRobot

    FloatingRobot.from_mujoco_state = robot_from_mujoco_state
    FloatingRobot.mujoco_state = robot_mujoco_state
    FloatingRobot.to_mjcf = robot_to_mjcf
    Robot.to_mjcf = robot_to_mjcf
    Robot.mujoco_step_derivatives = robot_mujoco_step_derivatives
