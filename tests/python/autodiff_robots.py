"""The robots and states shared by test_jax.py and test_torch.py: the Puma 560 (DH), the
Panda from example-robot-data's URDF (7 revolute joints and two prismatic fingers, a tree)
and a random tree with a branch, general axes and prismatic joints (URDF text, seeded).

``require(module)`` imports an optional package or skips the test module without it; with
``ROBODYN_REQUIRE_OPTIONAL=1`` (the main run of scripts/test.sh) a missing package fails
instead, so that those tests cannot be skipped silently there.
"""

from __future__ import annotations

import importlib
import os

import numpy as np
import pytest

import robot_data

import robodyn

PANDA_URDF = os.path.join("panda_description", "urdf", "panda.urdf")


def required() -> bool:
    return os.environ.get("ROBODYN_REQUIRE_OPTIONAL", "") not in ("", "0")


def require(module: str):
    if required():
        try:
            return importlib.import_module(module)
        except ImportError as e:
            pytest.fail(f"{module} is required when ROBODYN_REQUIRE_OPTIONAL is set: {e}", pytrace=False)
    return pytest.importorskip(module)


def _robots_dir() -> str | None:
    return robot_data.robots_dir(PANDA_URDF)

def panda_urdf() -> robodyn.Robot:
    root = _robots_dir()
    if root is None:
        message = "example-robot-data's URDFs not found (pip install example-robot-data, or set ROBODYN_URDF_DIR)"
        if required():
            pytest.fail(message, pytrace=False)
        pytest.skip(message)
    return robodyn.Robot.from_urdf(os.path.join(root, PANDA_URDF), tip="panda_hand_tcp")


def _rpy(rng) -> str:
    return " ".join(f"{x:.6f}" for x in rng.uniform(-np.pi, np.pi, 3))


def _axis(rng) -> str:
    a = rng.standard_normal(3)
    return " ".join(f"{x:.6f}" for x in a / np.linalg.norm(a))


def _body(rng, name: str) -> str:
    # Principal moments that satisfy the triangle inequality, rotated by a random rpy.
    d = rng.uniform(0.02, 0.1, 3)
    d[2] = rng.uniform(abs(d[0] - d[1]) + 0.01, d[0] + d[1] - 0.005)
    com = " ".join(f"{x:.4f}" for x in rng.uniform(-0.1, 0.1, 3))
    return (
        f'<link name="{name}"><inertial><origin xyz="{com}" rpy="{_rpy(rng)}"/>'
        f'<mass value="{rng.uniform(0.5, 3.0):.4f}"/>'
        f'<inertia ixx="{d[0]:.5f}" iyy="{d[1]:.5f}" izz="{d[2]:.5f}" ixy="0" ixz="0" iyz="0"/></inertial></link>'
    )


def random_tree(seed: int = 7, massive_base: bool = False) -> robodyn.Robot:
    """base → j1 (revolute) → a → j2 (prismatic) → b → j3 (revolute) → tool; a → j4
    (revolute) → c → j5 (prismatic) → d: a branch, general axes, random placements. With
    `massive_base` the base is a body too (to float it: a massless base on a revolute
    joint would turn against its first body at no cost)."""
    rng = np.random.default_rng(seed)
    joints = [("j1", "revolute", "base", "a"), ("j2", "prismatic", "a", "b"), ("j3", "revolute", "b", "tool"),
              ("j4", "revolute", "a", "c"), ("j5", "prismatic", "c", "d")]
    base = _body(np.random.default_rng(seed + 1), "base") if massive_base else '<link name="base"/>'
    links = [base] + [_body(rng, name) for name in ("a", "b", "tool", "c", "d")]
    xml = ['<robot name="random_tree">', *links]
    for name, kind, parent, child in joints:
        xyz = " ".join(f"{x:.4f}" for x in rng.uniform(-0.3, 0.3, 3))
        xml.append(
            f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="{_rpy(rng)}"/><axis xyz="{_axis(rng)}"/>'
            f'<limit lower="-1" upper="1" effort="100" velocity="2"/></joint>'
        )
    xml.append("</robot>")
    return robodyn.Robot.from_urdf_string("\n".join(xml), tip="tool")


ROBOTS = ["puma560", "panda_urdf", "random_tree"]


def robot(name: str) -> robodyn.Robot:
    if name == "puma560":
        return robodyn.models.puma560()
    if name == "panda_urdf":
        return panda_urdf()
    return random_tree()


def states(robot: robodyn.Robot, shape=(), seed: int = 0, scale: float = 1.0) -> np.ndarray:
    """Three arrays (q, q̇, q̈ or τ) of shape shape + (n,)."""
    rng = np.random.default_rng(seed)
    return rng.uniform(-scale, scale, (3, *shape, robot.n))


FLOATING = ["solo12", "floating_tree"]
SOLO_URDF = os.path.join("solo_description", "robots", "solo12.urdf")


def floating_robot(name: str) -> robodyn.FloatingRobot:
    """Solo-12 from example-robot-data, or the random tree with a massive base, floating."""
    if name == "floating_tree":
        return robodyn.FloatingRobot(random_tree(massive_base=True))
    root = _robots_dir()
    if root is None:
        message = "example-robot-data's URDFs not found (pip install example-robot-data, or set ROBODYN_URDF_DIR)"
        if required():
            pytest.fail(message, pytrace=False)
        pytest.skip(message)
    return robodyn.Robot.from_urdf(os.path.join(root, SOLO_URDF), floating_base=True)


def floating_states(robot: robodyn.FloatingRobot, shape=(), seed: int = 0) -> list[np.ndarray]:
    """q (shape + (nq,), a random base pose with a unit quaternion) and two arrays of
    shape + (nv,)."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-1.0, 1.0, (*shape, robot.nq))
    quat = rng.standard_normal((*shape, 4))
    q[..., 3:7] = quat / np.linalg.norm(quat, axis=-1, keepdims=True)
    return [q, *rng.uniform(-1.0, 1.0, (2, *shape, robot.nv))]


def tangent_directions(q: np.ndarray) -> np.ndarray:
    """E (nq, nv): column k is d/dε (q ⊕ ε eₖ) at ε = 0, so that a JVP along it is column k
    of the kernels' tangent-space derivative (dp = R δ_lin, dquat = ½ quat ⊗ (δ_ω, 0))."""
    nq = q.shape[-1]
    E = np.zeros((nq, nq - 1))
    x, y, z, w = q[3:7]
    R = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])
    E[:3, :3] = R
    vx = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    E[3:6, 3:6] = 0.5 * (w * np.eye(3) + vx)
    E[6, 3:6] = -0.5 * np.array([x, y, z])
    E[7:, 6:] = np.eye(nq - 7)
    return E
