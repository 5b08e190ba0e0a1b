"""robodyn against MuJoCo itself, to 1e-9 relative.

MuJoCo compiles the model (``mujoco.MjModel``), ``Robot.from_mujoco`` maps the compiled
arrays, and the two libraries are compared at random states: body poses (``data.xpos``,
``data.xmat`` after ``mj_kinematics``), the mass matrix (``mj_fullM``, armature included),
the bias forces (``qfrc_bias``), inverse dynamics (``mj_inverse``) and forward dynamics
(``mj_forward`` with ``qfrc_applied``). MuJoCo's passive forces (springs, dampers, fluid),
its constraints (limits, contacts, frictionloss, equalities) and its actuators are disabled
for these comparisons: robodyn's rigid-body dynamics has none of them (its joint friction
enters only where ``friction=True`` is asked for, and is checked against MuJoCo's damper
separately). The sweep covers every MJCF file shipped in the gymnasium and dm_control
wheels that MuJoCo compiles: hinge/slide models load and agree, models with free or ball
joints are refused with the documented ValueError.
"""

from __future__ import annotations

import glob
import importlib
import os
import sysconfig
import warnings

import numpy as np
import pytest

import robot_data

# Skipped without mujoco; with ROBODYN_REQUIRE_OPTIONAL=1 (the main run of scripts/test.sh)
# a missing mujoco, gymnasium or dm_control fails instead.
REQUIRED = os.environ.get("ROBODYN_REQUIRE_OPTIONAL", "") not in ("", "0")


def _require(module: str):
    if REQUIRED:
        try:
            return importlib.import_module(module)
        except ImportError as e:
            pytest.fail(f"{module} is required when ROBODYN_REQUIRE_OPTIONAL is set: {e}", pytrace=False)
    return pytest.importorskip(module)


mujoco = _require("mujoco")

import robodyn  # noqa: E402
from robodyn import Robot  # noqa: E402
from robodyn.mujoco import MujocoConversionWarning  # noqa: E402

RTOL = 1e-9
HINGE, SLIDE = int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)
FREE_OR_BALL = (int(mujoco.mjtJoint.mjJNT_FREE), int(mujoco.mjtJoint.mjJNT_BALL))


def _flag(*names: str) -> int:
    """The disable bits that exist in this MuJoCo (PASSIVE became SPRING and DAMPER)."""
    bits = 0
    for n in names:
        bits |= int(getattr(mujoco.mjtDisableBit, n, 0))
    return bits


RIGID_ONLY = _flag(
    "mjDSBL_CONSTRAINT", "mjDSBL_CONTACT", "mjDSBL_LIMIT", "mjDSBL_EQUALITY", "mjDSBL_FRICTIONLOSS",
    "mjDSBL_PASSIVE", "mjDSBL_SPRING", "mjDSBL_DAMPER", "mjDSBL_ACTUATION",
)


@pytest.fixture(autouse=True, scope="module")
def _scratch_directory(tmp_path_factory):
    """MuJoCo writes its compiler warnings to MUJOCO_LOG.TXT in the working directory."""
    here = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("mujoco"))
    yield
    os.chdir(here)


def full_mass_matrix(model, data) -> np.ndarray:
    M = np.zeros((model.nv, model.nv))
    try:
        mujoco.mj_fullM(model, data, M)  # MuJoCo >= 4
    except TypeError:
        mujoco.mj_fullM(model, M, data.qM)
    return M


def assert_close(actual, expected, rtol=RTOL, what=""):
    actual, expected = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    assert actual.shape == expected.shape, (what, actual.shape, expected.shape)
    scale = max(float(np.max(np.abs(expected), initial=0.0)), 1e-300)
    err = float(np.max(np.abs(actual - expected), initial=0.0))
    assert err <= rtol * scale, f"{what}: max error {err:.3e} > {rtol:g} × {scale:.3e}"


def body_names(model) -> list[str]:
    return [model.body(i).name or f"body{i}" for i in range(model.nbody)]


def random_states(model, count: int, seed: int):
    """(qpos, qvel, qacc, tau) within the joint ranges (±π or ±1 where unlimited)."""
    rng = np.random.default_rng(seed)
    lo = np.where(np.asarray(model.jnt_type) == SLIDE, -1.0, -np.pi)
    hi = -lo
    limited = np.asarray(model.jnt_limited, dtype=bool)
    rng_lo = np.where(limited, model.jnt_range[:, 0], lo)
    rng_hi = np.where(limited, model.jnt_range[:, 1], hi)
    for _ in range(count):
        qpos = rng.uniform(rng_lo, rng_hi)
        yield qpos, rng.uniform(-2, 2, model.nv), rng.uniform(-3, 3, model.nv), rng.uniform(-1, 1, model.nv)


def check_agrees(model, robot, count: int = 3, seed: int = 0, rtol: float = RTOL, from_mujoco: bool = True) -> None:
    """Poses, H, the bias forces, inverse and forward dynamics of MuJoCo and robodyn (q =
    qpos, v = qvel for a robot that did not come from MuJoCo: `from_mujoco=False`)."""
    flags = int(model.opt.disableflags)
    model.opt.disableflags = flags | RIGID_ONLY
    try:
        data = mujoco.MjData(model)
        names = body_names(model)
        index = [robot.link_names.index(n) for n in names[1:]]
        extent = max(1.0, float(model.stat.extent))
        for qpos, qvel, qacc, unit_tau in random_states(model, count, seed):
            q, v = robot.from_mujoco_state(qpos, qvel) if from_mujoco else (qpos, qvel)
            data.qpos[:], data.qvel[:] = qpos, qvel
            mujoco.mj_kinematics(model, data)
            poses = robot.link_poses(q)[index]
            assert_close(poses[:, :3, 3] / extent, data.xpos[1:] / extent, rtol, "body positions")
            assert_close(poses[:, :3, :3], data.xmat[1:].reshape(-1, 3, 3), rtol, "body orientations")
            if model.nv == 0:
                continue
            data.qfrc_applied[:] = 0.0
            mujoco.mj_forward(model, data)
            M = full_mass_matrix(model, data)
            assert_close(robot.mass_matrix(q), M, rtol, "mass matrix")
            assert_close(robot.bias_torques(q, v), data.qfrc_bias, rtol, "qfrc_bias")
            data.qacc[:] = qacc
            mujoco.mj_inverse(model, data)
            assert_close(robot.inverse_dynamics(q, v, qacc), data.qfrc_inverse, rtol, "mj_inverse")
            tau = np.max(np.abs(M)) * unit_tau
            data.qfrc_applied[:] = tau
            mujoco.mj_forward(model, data)
            assert_close(robot.forward_dynamics(q, v, tau), data.qacc, rtol, "qacc")
    finally:
        model.opt.disableflags = flags


def check_agrees_floating(model, robot, count: int = 2, seed: int = 0, rtol: float = RTOL) -> None:
    """check_agrees for a model on a free joint (a FloatingRobot). MuJoCo's qvel holds the
    root's ṗ in world axes, robodyn's v its Rᵀṗ: v = T·qvel with T = diag(Rᵀ, 1), so that
    M = TᵀHT, qfrc = Tᵀτ, and v̇ = T·qacc + Ṫ·qvel, Ṫ·qvel = [−ω × Rᵀṗ; 0]."""
    flags = int(model.opt.disableflags)
    model.opt.disableflags = flags | RIGID_ONLY
    try:
        data = mujoco.MjData(model)
        names = body_names(model)
        bodies = [b for b in range(1, model.nbody) if names[b] in robot.link_names]
        index = [robot.link_names.index(names[b]) for b in bodies]
        extent = max(1.0, float(model.stat.extent))
        rng = np.random.default_rng(seed)
        free = int(mujoco.mjtJoint.mjJNT_FREE)
        for _ in range(count):
            qpos = np.zeros(model.nq)
            for j in range(model.njnt):
                a = int(model.jnt_qposadr[j])
                if int(model.jnt_type[j]) == free:
                    quat = rng.standard_normal(4)
                    qpos[a : a + 3] = rng.uniform(-1, 1, 3)
                    qpos[a + 3 : a + 7] = quat / np.linalg.norm(quat)
                elif bool(model.jnt_limited[j]):
                    qpos[a] = rng.uniform(*model.jnt_range[j])
                else:
                    qpos[a] = rng.uniform(-1.0, 1.0) if int(model.jnt_type[j]) == SLIDE else rng.uniform(-np.pi, np.pi)
            qvel, qacc, unit_tau = (rng.uniform(-s_, s_, model.nv) for s_ in (2.0, 3.0, 1.0))
            q, v = robot.from_mujoco_state(qpos, qvel)
            back = robot.mujoco_state(q, v)
            assert_close(back[0], qpos, 1e-14, "qpos round trip")
            assert_close(back[1], qvel, 1e-14, "qvel round trip")
            R = robot.forward_kinematics(q, link=names[bodies[0]])[:3, :3]
            T = np.eye(model.nv)
            T[:3, :3] = R.T
            drift = np.zeros(model.nv)
            drift[:3] = -np.cross(v[3:6], v[:3])
            data.qpos[:], data.qvel[:] = qpos, qvel
            mujoco.mj_kinematics(model, data)
            poses = robot.link_poses(q)[index]
            assert_close(poses[:, :3, 3] / extent, data.xpos[bodies] / extent, rtol, "body positions")
            assert_close(poses[:, :3, :3], data.xmat[bodies].reshape(-1, 3, 3), rtol, "body orientations")
            data.qfrc_applied[:] = 0.0
            mujoco.mj_forward(model, data)
            M = full_mass_matrix(model, data)
            H = robot.mass_matrix(q)
            assert_close(T.T @ H @ T, M, rtol, "mass matrix")
            assert_close(T.T @ (robot.bias_torques(q, v) + H @ drift), data.qfrc_bias, rtol, "qfrc_bias")
            data.qacc[:] = qacc
            mujoco.mj_inverse(model, data)
            tau = robot.inverse_dynamics(q, v, T @ qacc + drift)
            assert_close(T.T @ tau, data.qfrc_inverse, rtol, "mj_inverse")
            applied = np.max(np.abs(M)) * unit_tau
            data.qfrc_applied[:] = applied
            mujoco.mj_forward(model, data)
            vdot = robot.forward_dynamics(q, v, np.linalg.solve(T.T, applied))
            assert_close(np.linalg.solve(T, vdot - drift), data.qacc, 1e3 * rtol, "qacc")
    finally:
        model.opt.disableflags = flags


def load(model, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MujocoConversionWarning)
        return Robot.from_mujoco(model, **kwargs)


# --------------------------------------------------------------------------------------
# Hand-written models: each feature of the mapping


# Several joints in one body (with anchors off the body origin and a ref), a slide, Euler
# angles in degrees, classes, axis-angle and xyaxes frames, inertias from geoms, armature,
# actuators with gear, armature and damping, and a body welded to its parent.
FEATURES = """
<mujoco model="features">
  <compiler angle="degree"/>
  <option gravity="0.3 -0.2 -9.6"/>
  <default>
    <joint damping="0.05" armature="0.01"/>
    <default class="heavy"><geom density="3000"/></default>
  </default>
  <worldbody>
    <body name="base" pos="0.1 -0.2 0.3" euler="10 -20 30">
      <joint name="yaw" type="hinge" axis="0 0.3 1" pos="0.05 0.02 0" ref="15" range="-120 90"/>
      <joint name="pitch" type="hinge" axis="1 0 0" pos="0 0.1 0.2"/>
      <joint name="lift" type="slide" axis="0.2 0 1" range="-0.3 0.4" armature="0.2" frictionloss="0.7"/>
      <geom type="capsule" fromto="0 0 0 0.4 0 0.1" size="0.04"/>
      <body name="arm" pos="0.4 0 0.1" axisangle="0 1 0 35">
        <joint name="elbow" type="hinge" axis="0 0 1" pos="0 0.05 0"/>
        <geom class="heavy" type="box" size="0.1 0.03 0.02" pos="0.1 0 0" euler="0 20 40"/>
        <body name="tool" pos="0.2 0 0" xyaxes="0 1 0 -1 0 0">
          <geom type="sphere" size="0.03" pos="0.02 0 0"/>
          <body name="finger" pos="0.03 0 0">
            <joint name="finger" type="slide" axis="1 0 0" ref="0.01"/>
            <geom type="ellipsoid" size="0.02 0.01 0.015"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="yaw" gear="30" ctrlrange="-1 1"/>
    <motor joint="elbow" gear="-5" armature="0.003" damping="0.02" forcerange="-4 4"/>
  </actuator>
</mujoco>
"""


@pytest.fixture(scope="module")
def features():
    model = mujoco.MjModel.from_xml_string(FEATURES)
    return model, load(model)


def test_features_model_agrees_with_mujoco(features):
    model, robot = features
    check_agrees(model, robot, count=8, seed=1)


def test_coordinates_are_mujocos_in_dof_order(features):
    model, robot = features
    assert robot.joint_names == ["yaw", "pitch", "lift", "elbow", "finger"]
    assert robot.n == model.nv == model.nq
    # the joints of one body are a chain through massless frames; bodies keep their names
    for name in body_names(model):
        assert name in robot.link_names
    assert "base/yaw" in robot.link_names and robot.link("base/yaw")["mass"] == 0.0
    for b in range(1, model.nbody):
        link = robot.link(model.body(b).name)
        assert link["mass"] == pytest.approx(model.body_mass[b], rel=1e-14)
        np.testing.assert_allclose(link["com"], model.body_ipos[b], rtol=0, atol=1e-15)


def test_the_joint_parameters_are_mapped(features):
    model, robot = features
    # armature with the actuators' gear² · armature: robodyn's reflected rotor inertia
    expected = np.array(model.dof_armature)
    expected[3] += 5.0**2 * 0.003
    np.testing.assert_allclose(robot.armature, expected, rtol=1e-15)
    # limits: range where limited, none where not
    qlim = robot.qlim
    np.testing.assert_allclose(qlim[:, 0], np.deg2rad([-120, 90]), rtol=1e-15)
    np.testing.assert_allclose(qlim[:, 2], [-0.3, 0.4], rtol=1e-15)
    assert np.all(np.isinf(qlim[:, [1, 3, 4]]))
    # effort: gear · ctrlrange of a motor, |gear| · forcerange
    np.testing.assert_allclose(robot.effort_limits, [30.0, np.inf, np.inf, 20.0, np.inf])
    # viscous damping (with the actuator's gear² · damping) and Coulomb friction levels
    B = np.array(model.dof_damping)
    B[3] += 25.0 * 0.02
    qd = np.array([0.3, -0.2, 0.5, -0.7, 0.1])
    expected = -(B * qd + np.array(model.dof_frictionloss) * np.sign(qd))
    np.testing.assert_allclose(robot.friction_torques(qd), expected, rtol=1e-14)
    np.testing.assert_allclose(robot.gravity, [0.3, -0.2, -9.6])


def test_viscous_friction_is_mujocos_damper(features):
    """With MuJoCo's damper on (springs, constraints and actuation off), mj_inverse is
    robodyn's inverse dynamics with friction minus its Coulomb term."""
    model, robot = features
    flags = int(model.opt.disableflags)
    model.opt.disableflags = flags | (RIGID_ONLY & ~_flag("mjDSBL_DAMPER", "mjDSBL_PASSIVE"))
    try:
        data = mujoco.MjData(model)
        for qpos, qvel, qacc, _ in random_states(model, 4, seed=2):
            data.qpos[:], data.qvel[:], data.qacc[:] = qpos, qvel, qacc
            mujoco.mj_inverse(model, data)
            coulomb = np.array(model.dof_frictionloss) * np.sign(qvel)
            tau = robot.inverse_dynamics(qpos, qvel, qacc, friction=True) - coulomb
            assert_close(tau, data.qfrc_inverse, what="mj_inverse with damping")
    finally:
        model.opt.disableflags = flags


def test_disabled_gravity_is_zero_gravity():
    model = mujoco.MjModel.from_xml_string(FEATURES)
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_GRAVITY)
    robot = load(model)
    np.testing.assert_array_equal(robot.gravity, [0.0, 0.0, 0.0])
    check_agrees(model, robot, count=2, seed=3)


def test_from_mjcf_compiles_with_includes_and_the_compiler_options(tmp_path):
    """<include>, inertiafromgeom, balanceinertia and boundmass are MuJoCo's: the robot has
    the compiled masses and inertias."""
    (tmp_path / "arm.xml").write_text(
        """<mujoco><body name="link" pos="0 0 0.5">
             <joint name="j" type="hinge" axis="0 1 0"/>
             <inertial pos="0.1 0 0" mass="0.0001" diaginertia="1e-4 1e-4 5e-4"/>
             <geom type="box" size="0.1 0.1 0.1"/>
             <body name="rod" pos="0.3 0 0"><joint name="k" axis="0 0 1"/>
               <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02"/></body>
           </body></mujoco>"""
    )
    (tmp_path / "scene.xml").write_text(
        """<mujoco model="scene">
             <compiler inertiafromgeom="auto" balanceinertia="true" boundmass="0.5"/>
             <worldbody><include file="arm.xml"/></worldbody>
           </mujoco>"""
    )
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "scene.xml"))
    assert model.body_mass[1] == 0.5  # boundmass raised it
    robot = load_file(tmp_path / "scene.xml")
    assert robot.link("link")["mass"] == 0.5
    assert robot.link("rod")["mass"] == pytest.approx(model.body_mass[2], rel=1e-15)
    check_agrees(model, robot, count=3, seed=4)


def load_file(path, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MujocoConversionWarning)
        return Robot.from_mjcf(path, **kwargs)


# --------------------------------------------------------------------------------------
# What robodyn cannot represent


def test_one_warning_lists_what_is_left_out_and_strict_refuses_it(features):
    model, _ = features
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        Robot.from_mujoco(model)
    found = [w for w in caught if issubclass(w.category, MujocoConversionWarning)]
    assert len(found) == 1
    assert "contacts" in str(found[0].message)
    assert robodyn.MujocoConversionWarning is MujocoConversionWarning
    with pytest.raises(ValueError, match="strict=True.*contacts"):
        Robot.from_mujoco(model, strict=True)


def test_a_model_without_anything_extra_loads_quietly():
    xml = """<mujoco><option><flag contact="disable"/></option><worldbody>
             <body><joint name="a"/><inertial pos="0 0 -1" mass="1" diaginertia="0.1 0.1 0.1"/></body>
             </worldbody></mujoco>"""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        robot = Robot.from_mujoco(mujoco.MjModel.from_xml_string(xml), strict=True)
    assert robot.joint_names == ["a"]


def test_equalities_tendons_springs_and_servos_are_listed():
    xml = """<mujoco model="extras"><option density="1.2"/><worldbody>
      <body name="a"><joint name="a" stiffness="3"/><geom size="0.1" pos="0 0 -1"/><site name="s1"/>
        <body name="b" pos="0 0 -1" gravcomp="1"><joint name="b"/><geom size="0.1" pos="0 0 -1"/><site name="s2" pos="0 0 -1"/></body>
      </body></worldbody>
      <tendon><spatial name="t"><site site="s1"/><site site="s2"/></spatial></tendon>
      <equality><joint name="couple" joint1="a" joint2="b"/></equality>
      <actuator><position name="servo" joint="a" kp="10"/><motor name="plain" joint="b"/></actuator>
    </mujoco>"""
    with pytest.warns(MujocoConversionWarning) as record:
        Robot.from_mujoco(mujoco.MjModel.from_xml_string(xml))
    assert len(record) == 1
    message = str(record[0].message)
    for word in ("equality", "'couple'", "tendon", "'t'", "'servo'", "springs", "gravity compensation", "fluid", "contacts"):
        assert word in message, word
    assert "'plain'" not in message


def test_ball_joints_and_free_joints_off_the_root_are_refused_by_name():
    ball = """<mujoco><worldbody><body name="torso"><joint name="root" type="ball"/>
              <geom size="0.1"/><body name="leg"><joint name="knee"/><geom size="0.1"/></body>
              </body></worldbody></mujoco>"""
    with pytest.raises(ValueError, match=r"'root' \(ball\).*not supported yet"):
        Robot.from_mujoco(mujoco.MjModel.from_xml_string(ball))
    two = """<mujoco><worldbody><body name="torso"><freejoint name="root"/><geom size="0.1"/></body>
              <body name="ball"><freejoint name="loose"/><geom size="0.1"/></body>
              </worldbody></mujoco>"""
    with pytest.raises(ValueError, match=r"'root' \(free\), 'loose' \(free\).*not supported yet"):
        Robot.from_mujoco(mujoco.MjModel.from_xml_string(two))


def test_a_free_root_body_loads_as_a_floating_robot():
    xml = """<mujoco><option gravity="0 0 -9.81"/><worldbody><geom type="plane" size="5 5 0.1"/>
              <body name="torso" pos="0 0 1"><freejoint name="root"/><geom size="0.1" mass="2"/>
              <body name="leg" pos="0.1 0 -0.1"><joint name="knee" axis="0 1 0"/>
              <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.03"/></body>
              </body></worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    robot = load(model)
    assert isinstance(robot, robodyn.FloatingRobot)
    assert robot.joint_names == ["root_joint", "knee"] and robot.link_names[0] == "torso"
    check_agrees_floating(model, robot, count=3)
    # MuJoCo's quaternion leads with its scalar, robodyn's ends with it
    q, v = robot.from_mujoco_state(model.qpos0, np.zeros(model.nv))
    np.testing.assert_array_equal(q[3:7], [0, 0, 0, 1])


def test_bad_arguments_name_themselves(tmp_path):
    with pytest.raises(ValueError, match="model: expected a mujoco.MjModel, got str"):
        Robot.from_mujoco("robot.xml")
    with pytest.raises(ValueError, match="path: expected an MJCF file"):
        Robot.from_mjcf(tmp_path / "missing.xml")
    (tmp_path / "bad.xml").write_text("<mujoco><worldbody><body><joint type='hinge'/></body></worldbody></mujoco>")
    with pytest.raises(ValueError, match="path: MuJoCo could not compile"):
        Robot.from_mjcf(tmp_path / "bad.xml")


def test_missing_mujoco_names_the_extra(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(ImportError, match=r"robodyn\[mujoco\]"):
        Robot.from_mjcf("anything.xml")


# --------------------------------------------------------------------------------------
# State conversion


def test_state_conversion_is_the_identity_and_checks_shapes(features):
    model, robot = features
    rng = np.random.default_rng(5)
    qpos, qvel = rng.normal(size=model.nq), rng.normal(size=model.nv)
    q, v = robot.from_mujoco_state(qpos, qvel)
    np.testing.assert_array_equal(q, qpos)
    np.testing.assert_array_equal(v, qvel)
    back = robot.mujoco_state(q, v)
    np.testing.assert_array_equal(back[0], qpos)
    Q, V = robot.from_mujoco_state(rng.normal(size=(4, model.nq)), rng.normal(size=(4, model.nv)))
    assert Q.shape == (4, model.nq) and V.shape == (4, model.nv)
    with pytest.raises(ValueError, match=r"qpos: expected shape \(5,\) or \(N, 5\).*got \(4,\)"):
        robot.from_mujoco_state(np.zeros(4), qvel)
    with pytest.raises(ValueError, match="qvel: expected the batch shape of qpos"):
        robot.from_mujoco_state(np.zeros((3, 5)), np.zeros((2, 5)))
    with pytest.raises(ValueError, match="v: expected finite numbers"):
        robot.mujoco_state(q, np.full(5, np.nan))
    # a copy of the robot is the same robot; a derived one is not a MuJoCo robot
    import pickle

    pickle.loads(pickle.dumps(robot)).from_mujoco_state(qpos, qvel)
    with pytest.raises(ValueError, match="robot: expected a robot loaded by Robot.from_mujoco"):
        robot.with_gravity([0, 0, -1]).from_mujoco_state(qpos, qvel)
    with pytest.raises(ValueError, match="did not come from MuJoCo"):
        robodyn.models.panda().mujoco_state(np.zeros(7), np.zeros(7))


# --------------------------------------------------------------------------------------
# The sweep: every MJCF of the gymnasium and dm_control wheels that MuJoCo compiles


def _wheel_models() -> list[str]:
    site = sysconfig.get_paths()["purelib"]
    found = []
    for package in ("gymnasium", "dm_control"):
        found += glob.glob(os.path.join(site, package, "**", "*.xml"), recursive=True)
    return sorted(found)


WHEEL_MODELS = _wheel_models()
if REQUIRED:
    for _package in ("gymnasium", "dm_control"):
        _require(_package)
SITE = sysconfig.get_paths()["purelib"]


def _compile(path):
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return mujoco.MjModel.from_xml_path(path)
    except ValueError:
        return None


@pytest.mark.skipif(not WHEEL_MODELS, reason="needs gymnasium or dm_control (their MJCF files)")
@pytest.mark.parametrize("path", WHEEL_MODELS, ids=[os.path.relpath(p, SITE) for p in WHEEL_MODELS])
def test_wheel_models_load_and_agree_or_are_refused(path):
    model = _compile(path)
    if model is None:
        pytest.skip("MuJoCo does not compile this file on its own (a fragment, a schema, missing meshes)")
    free_or_ball = [j for j in range(model.njnt) if int(model.jnt_type[j]) in FREE_OR_BALL]
    from robodyn.mujoco import _free_root

    root = _free_root(mujoco, model)
    if root is not None and len(free_or_ball) == 1:
        robot = load(model)
        assert isinstance(robot, robodyn.FloatingRobot) and robot.nv == model.nv and robot.nq == model.nq
        check_agrees_floating(model, robot, count=2, seed=6)
        return
    if free_or_ball:
        name = model.joint(free_or_ball[0]).name
        with pytest.raises(ValueError, match="free/ball joint.*not supported yet") as e:
            load(model)
        if name:
            assert repr(name) in str(e.value)
        return
    robot = load(model)
    assert robot.n == model.nv
    check_agrees(model, robot, count=2 if model.nv > 20 else 3, seed=6)


# --------------------------------------------------------------------------------------
# to_mjcf: robodyn's robots in MuJoCo


def _robots_dir() -> str | None:
    return robot_data.robots_dir("ur_description/urdf/ur5_robot.urdf")

ROBOTS_DIR = _robots_dir()
ARMS = {
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "panda": "panda_description/urdf/panda.urdf",
    "talos_left_arm": "talos_data/robots/talos_left_arm.urdf",
}


def compile_mjcf(xml: str):
    return mujoco.MjModel.from_xml_string(xml)


@pytest.mark.skipif(ROBOTS_DIR is None, reason="needs example-robot-data's URDFs")
@pytest.mark.parametrize("rel", ["solo_description/robots/solo12.urdf", "talos_data/robots/talos_reduced.urdf"])
def test_a_floating_robot_in_mujoco_floats_on_a_free_joint_with_the_same_dynamics(rel):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", robodyn.PhysicalConsistencyWarning)
        robot = Robot.from_urdf(os.path.join(ROBOTS_DIR, rel), floating_base=True)
    model = compile_mjcf(robot.to_mjcf())
    assert int(model.jnt_type[0]) == int(mujoco.mjtJoint.mjJNT_FREE) and model.joint(0).name == "root_joint"
    assert (model.nq, model.nv) == (robot.nq, robot.nv)
    back = load(model)
    assert isinstance(back, robodyn.FloatingRobot) and back.joint_names == robot.joint_names
    check_agrees_floating(model, back, count=2, seed=3)
    # the same coordinates on both robodyn sides
    rng = np.random.default_rng(4)
    for _ in range(2):
        q = robot.random_configuration(seed=int(rng.integers(1 << 30)))
        v, a = rng.uniform(-1, 1, robot.nv), rng.uniform(-1, 1, robot.nv)
        assert_close(back.mass_matrix(q), robot.mass_matrix(q), what="H after the round trip")
        assert_close(back.inverse_dynamics(q, v, a), robot.inverse_dynamics(q, v, a), what="ID after the round trip")
        assert_close(back.link_poses(q)[0], robot.link_poses(q)[0], what="the base pose")


@pytest.mark.skipif(ROBOTS_DIR is None, reason="needs example-robot-data's URDFs")
@pytest.mark.parametrize("arm", sorted(ARMS))
def test_urdf_arms_in_mujoco_agree_with_robodyn(arm):
    robot = Robot.from_urdf(os.path.join(ROBOTS_DIR, ARMS[arm]))
    model = compile_mjcf(robot.to_mjcf())
    assert [model.joint(j).name for j in range(model.njnt)] == robot.joint_names
    assert all(int(t) in (HINGE, SLIDE) for t in model.jnt_type)
    check_agrees(model, robot, count=4, seed=7, from_mujoco=False)
    # the tool is a site (the Panda with its fingers is a tree without a tool)
    data = mujoco.MjData(model)
    q = np.random.default_rng(8).uniform(-1, 1, robot.n)
    data.qpos[:] = q
    mujoco.mj_kinematics(model, data)
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tool")
    assert (site >= 0) == (arm != "panda")
    if site >= 0:
        T = robot.forward_kinematics(q)
        assert_close(data.site_xpos[site], T[:3, 3], what="tool position")
        assert_close(data.site_xmat[site].reshape(3, 3), T[:3, :3], what="tool orientation")
    # and back: the model MuJoCo compiled loads to the same dynamics
    back = load(model)
    assert_close(back.mass_matrix(q), robot.mass_matrix(q), what="H after the round trip")
    assert_close(back.gravity_torques(q), robot.gravity_torques(q), what="G after the round trip")


def test_to_mjcf_writes_the_joint_parameters_and_merges_massless_bodies(features):
    """MuJoCo -> robodyn -> MJCF -> MuJoCo gives MuJoCo's model back: the same dynamics, and
    the joints' armature, damping, frictionloss, range and actuator force range; the massless
    frames between the joints of one body become one body with several joints again."""
    model, robot = features
    again = compile_mjcf(robot.to_mjcf())
    assert again.nv == model.nv
    names = [again.body(b).name for b in range(again.nbody)]
    assert set(body_names(model)) <= set(names)
    # the three joints of "base" are one body's again
    assert again.body_jntnum[names.index("base")] == 3
    np.testing.assert_allclose(again.dof_armature, robot.armature, rtol=1e-15)
    np.testing.assert_allclose(again.dof_frictionloss, model.dof_frictionloss, rtol=1e-15)
    damping = np.array(model.dof_damping)
    damping[3] += 25.0 * 0.02  # the elbow actuator's gear² · damping
    np.testing.assert_allclose(again.dof_damping, damping, rtol=1e-15)
    np.testing.assert_array_equal(again.jnt_limited, model.jnt_limited)
    limited = np.asarray(model.jnt_limited) == 1
    np.testing.assert_allclose(again.jnt_range[limited], model.jnt_range[limited], rtol=1e-15)
    np.testing.assert_allclose(again.jnt_actfrcrange[[0, 3]], [[-30, 30], [-20, 20]])
    np.testing.assert_allclose(again.opt.gravity, model.opt.gravity)
    back = load(again)  # and robodyn reads MuJoCo's joint force range as the effort limit
    np.testing.assert_array_equal(back.effort_limits, robot.effort_limits)
    np.testing.assert_allclose(back.armature, robot.armature, rtol=1e-15)
    flags = int(model.opt.disableflags)
    try:
        model.opt.disableflags = flags | RIGID_ONLY
        again.opt.disableflags |= RIGID_ONLY
        d1, d2 = mujoco.MjData(model), mujoco.MjData(again)
        for qpos, qvel, _, _ in random_states(model, 4, seed=9):
            # the original's qpos0 (refs) are folded into the new model's frames
            for d in (d1, d2):
                d.qpos[:], d.qvel[:] = qpos, qvel
                mujoco.mj_forward(model if d is d1 else again, d)
            assert_close(full_mass_matrix(again, d2), full_mass_matrix(model, d1), what="mass matrix")
            assert_close(d2.qfrc_bias, d1.qfrc_bias, what="qfrc_bias")
            index = [names.index(n) for n in body_names(model)]
            assert_close(d2.xpos[index], d1.xpos, what="body positions")
    finally:
        model.opt.disableflags = flags


def test_to_mjcf_refuses_what_mujoco_would(tmp_path):
    with pytest.raises(ValueError, match="robot: expected physically consistent inertias"):
        robodyn.models.puma560().to_mjcf()
    # a point mass on a moving body: no rotational inertia
    with pytest.raises(ValueError, match="expected moving bodies with mass and rotational inertia"):
        robodyn.models.two_link().to_mjcf()
    urdf = """<robot name="m"><link name="base"/>
      <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1"/></inertial></link>
      <link name="b"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1"/></inertial></link>
      <joint name="j" type="revolute"><parent link="base"/><child link="a"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="k" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
        <mimic joint="j"/></joint></robot>"""
    with pytest.raises(ValueError, match="mimic joints 'k'"):
        Robot.from_urdf_string(urdf, mimic=True).to_mjcf()
    with pytest.raises(ValueError, match="robot: expected a robodyn.Robot"):
        robodyn.mujoco.to_mjcf("robot")


# --------------------------------------------------------------------------------------
# The step Jacobians against mjd_transitionFD


def _plain_motor_moment(model, data) -> np.ndarray:
    """∂qfrc_actuator/∂ctrl (nv × nu) of plain motors: qfrc_actuator at unit controls."""
    flags = int(model.opt.disableflags)
    model.opt.disableflags = flags & ~_flag("mjDSBL_ACTUATION")
    moment = np.zeros((model.nv, model.nu))
    saved = data.ctrl.copy()
    for k in range(model.nu):
        data.ctrl[:] = 0.0
        data.ctrl[k] = 1e-3
        mujoco.mj_forward(model, data)
        moment[:, k] = data.qfrc_actuator / 1e-3
    data.ctrl[:] = saved
    model.opt.disableflags = flags
    return moment


STEP_MODELS = ["features", "acrobot", "cartpole", "reacher", "cheetah", "walker"]


@pytest.mark.parametrize("name", STEP_MODELS)
def test_step_derivatives_are_mujocos_euler_step(name, features):
    """MuJoCo's Euler is semi-implicit (qvel⁺ = qvel + dt·qacc, qpos⁺ = qpos + dt·qvel⁺), as
    robodyn's "euler" is; damping (implicit in MuJoCo's Euler), springs, constraints and
    contacts are disabled. ∂x⁺/∂τ is compared through the actuators: B_mujoco = B_d · ∂τ/∂ctrl."""
    if name == "features":
        model = mujoco.MjModel.from_xml_string(FEATURES)
    else:
        path = os.path.join(SITE, "dm_control", "suite", f"{name}.xml")
        if not os.path.isfile(path):
            pytest.skip("needs dm_control's suite")
        model = _compile(path)
    robot = load(model)
    model.opt.integrator = int(mujoco.mjtIntegrator.mjINT_EULER)
    model.opt.disableflags |= RIGID_ONLY & ~_flag("mjDSBL_ACTUATION")
    data = mujoco.MjData(model)
    dt = float(model.opt.timestep)
    nv = model.nv
    for qpos, qvel, _, unit in random_states(model, 2, seed=10):
        data.qpos[:], data.qvel[:], data.ctrl[:] = qpos, qvel, 0.0
        mujoco.mj_forward(model, data)
        tau = np.max(np.abs(full_mass_matrix(model, data))) * unit
        data.qfrc_applied[:] = tau
        A = np.zeros((2 * nv, 2 * nv))
        B = np.zeros((2 * nv, model.nu))
        mujoco.mjd_transitionFD(model, data, 1e-7, True, A, B, None, None)
        Ad, Bd = robot.step_derivatives(qpos, qvel, tau, dt, "euler")
        assert_close(Ad, A, rtol=1e-6, what="A")
        if model.nu:
            assert_close(Bd @ _plain_motor_moment(model, data), B, rtol=1e-6, what="B")
        # the step itself
        mujoco.mj_step(model, data)
        qdd = robot.forward_dynamics(qpos, qvel, tau)
        v1 = qvel + dt * qdd
        assert_close(data.qvel, v1, what="qvel after a step")
        assert_close(data.qpos, qpos + dt * v1, what="qpos after a step")
        # the MuJoCo-coordinates form is the same step for hinges and slides
        Am, Bm = robodyn.mujoco.mujoco_step_derivatives(robot, qpos, qvel, tau, dt)
        assert_close(Am, Ad, rtol=1e-14, what="mujoco_step_derivatives A")


FREE_ROOT = """<mujoco><option gravity="0 0 -9.81" timestep="0.005"/><worldbody>
  <body name="torso" pos="0 0 1"><freejoint name="root"/><geom type="box" size="0.1 0.2 0.3" mass="2"/>
    <body name="leg" pos="0.1 0 -0.1"><joint name="hip" axis="0 1 0"/><joint name="twist" axis="0 0 1"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.03"/>
      <body name="shin" pos="0 0 -0.3"><joint name="knee" type="slide" axis="1 0 0"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.02"/></body></body>
  </body></worldbody>
  <actuator><motor joint="hip" gear="3"/><motor joint="knee"/></actuator></mujoco>"""


@pytest.mark.parametrize("name", ["free_root", "humanoid", "humanoid_CMU"])
def test_mujoco_step_derivatives_are_mjd_transitionFD_on_a_free_root(name):
    """A free joint's qvel holds the base's linear velocity in world axes and MuJoCo moves
    it on R³ × SO(3): `mujoco_step_derivatives` works in those coordinates (δqpos as
    mj_differentiatePos) and agrees with mjd_transitionFD (centred differences) to its
    accuracy; B through the actuators' gear."""
    if name == "free_root":
        model = mujoco.MjModel.from_xml_string(FREE_ROOT)
    else:
        path = os.path.join(SITE, "dm_control", "suite", f"{name}.xml")
        if not os.path.isfile(path):
            pytest.skip("needs dm_control's suite")
        model = _compile(path)
    robot = load(model)
    assert isinstance(robot, robodyn.FloatingRobot)
    model.opt.integrator = int(mujoco.mjtIntegrator.mjINT_EULER)
    model.opt.disableflags |= RIGID_ONLY & ~_flag("mjDSBL_ACTUATION")
    data = mujoco.MjData(model)
    dt, nv = float(model.opt.timestep), model.nv
    rng = np.random.default_rng(11)
    for _ in range(2):
        qpos = model.qpos0.copy()
        quat = rng.standard_normal(4)
        qpos[3:7] = quat / np.linalg.norm(quat)
        qpos[7:] += rng.uniform(-0.3, 0.3, model.nq - 7)
        data.qpos[:], data.qvel[:], data.ctrl[:] = qpos, rng.uniform(-1.5, 1.5, nv), 0.0
        mujoco.mj_forward(model, data)
        qfrc = np.max(np.abs(full_mass_matrix(model, data))) * rng.uniform(-1, 1, nv)
        data.qfrc_applied[:] = qfrc
        A = np.zeros((2 * nv, 2 * nv))
        B = np.zeros((2 * nv, model.nu))
        mujoco.mjd_transitionFD(model, data, 1e-7, True, A, B, None, None)
        Ad, Bd = robot.mujoco_step_derivatives(data.qpos, data.qvel, qfrc, dt)
        assert_close(Ad, A, rtol=1e-6, what="A")
        if model.nu:
            assert_close(Bd @ _plain_motor_moment(model, data), B, rtol=1e-6, what="B")
        # robodyn's own Euler step moves the base on SE(3) and its linear velocity in the
        # base's axes: its Jacobians are other matrices
        assert np.max(np.abs(robot.step_derivatives(*robot.from_mujoco_state(data.qpos, data.qvel),
                                                    qfrc, dt, "euler")[0] - A)) > 1e-3
    # a batch gives each row's, and the arguments are named
    Q, V, F = (np.stack([x, x]) for x in (data.qpos, data.qvel, qfrc))
    batch = robot.mujoco_step_derivatives(Q, V, F, dt)
    np.testing.assert_array_equal(batch[0][1], Ad)
    with pytest.raises(ValueError, match="qfrc"):
        robot.mujoco_step_derivatives(data.qpos, data.qvel, np.zeros(nv + 1), dt)
    with pytest.raises(ValueError, match="dt"):
        robot.mujoco_step_derivatives(data.qpos, data.qvel, qfrc, -1.0)
