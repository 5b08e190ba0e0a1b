"""Every URDF that example-robot-data ships and Pinocchio loads, robodyn loads and agrees on.

A sweep of the robots directory (not a list: a new file is tested too). For each file that
``pinocchio.buildModelFromUrdf`` loads with at least one joint, robodyn must load it and
agree at 1e-9 relative on the poses of every link, the Jacobians of the leaves, RNEA, CRBA,
gravity and (where H is well conditioned) ABA, in a few seeded states. Vectors are mapped
between the two joint orders by name (see test_pinocchio.py, whose mapping is reused).
Inertias that are not physically consistent load with a PhysicalConsistencyWarning.
"""

from __future__ import annotations

import functools
import glob
import os
import warnings
import zlib

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from test_pinocchio import ROBOTS_DIR, PinRef, assert_close  # noqa: E402  (skips without the data)

import robodyn  # noqa: E402

N_STATES = 3


def _swept() -> list[str]:
    found = []
    for path in sorted(glob.glob(os.path.join(ROBOTS_DIR, "**", "*.urdf"), recursive=True)):
        try:
            model = pin.buildModelFromUrdf(path)
        except Exception:  # Pinocchio refuses it: nothing to compare
            continue
        if model.njoints > 1:
            found.append(os.path.relpath(path, ROBOTS_DIR))
    return found


SWEPT = _swept()


def test_the_sweep_finds_the_known_robots():
    for known in ["ur_description/urdf/ur5_robot.urdf", "panda_description/urdf/panda.urdf",
                  "talos_data/robots/talos_full_v2.urdf", "icub_description/robots/icub.urdf",
                  "tiago_description/robots/tiago.urdf"]:
        assert known in SWEPT, f"{known} not among the {len(SWEPT)} swept files"
    assert len(SWEPT) >= 60


@functools.lru_cache(maxsize=None)
def load(rel: str):
    path = os.path.join(ROBOTS_DIR, rel)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        robot = robodyn.Robot.from_urdf(path)
    return robot, PinRef(path, list(robot.joint_names)), caught


def states(rel: str, robot):
    rng = np.random.default_rng(zlib.crc32(rel.encode()))
    lo, hi = np.asarray(robot.qlim, dtype=float)
    usable = np.isfinite(lo) & np.isfinite(hi) & (lo < hi)
    lo = np.where(usable, lo, -np.pi)
    hi = np.where(usable, hi, np.pi)
    n = robot.n
    return (
        rng.uniform(lo, hi, size=(N_STATES, n)),
        rng.standard_normal((N_STATES, n)),
        rng.standard_normal((N_STATES, n)),
    )


@pytest.mark.parametrize("rel", SWEPT)
def test_swept_urdf_agrees_with_pinocchio(rel):
    robot, ref, caught = load(rel)
    for w in caught:
        assert issubclass(w.category, robodyn.PhysicalConsistencyWarning), f"{rel}: unexpected warning {w}"
    assert robot.n == ref.model.nv
    Q, QD, QDD = states(rel, robot)
    links = [name for name in robot.link_names if ref.model.existFrame(name, pin.FrameType.BODY)]
    jac_links = list(dict.fromkeys(links[:: max(1, len(links) // 5)] + links[-1:]))
    for i in range(N_STATES):
        q, qd, qdd = Q[i], QD[i], QDD[i]
        expected = ref.poses(q, links)
        poses = np.asarray(robot.link_poses(q))
        names = list(robot.link_names)
        for link in links:
            assert_close(poses[names.index(link)], expected[link], f"{rel}: pose of {link}, state {i}")
        for link in jac_links:
            assert_close(robot.jacobian(q, link=link), ref.jacobian(q, link), f"{rel}: jacobian of {link}, state {i}")
        assert_close(robot.inverse_dynamics(q, qd, qdd), ref.rnea(q, qd, qdd), f"{rel}: RNEA, state {i}")
        H = ref.mass_matrix(q)
        assert_close(robot.mass_matrix(q), H, f"{rel}: CRBA, state {i}")
        assert_close(robot.gravity_torques(q), ref.gravity(q), f"{rel}: gravity, state {i}")
        if np.linalg.cond(H) < 1e6:
            tau = ref.rnea(q, qd, qdd)
            assert_close(robot.forward_dynamics(q, qd, tau), ref.aba(q, qd, tau), f"{rel}: ABA, state {i}", rtol=1e-8)


def test_tiago_loads_with_a_warning_naming_the_antenna_link():
    rel = "tiago_description/robots/tiago.urdf"
    path = os.path.join(ROBOTS_DIR, rel)
    with pytest.warns(robodyn.PhysicalConsistencyWarning, match="positive semi-definite") as record:
        robot = robodyn.Robot.from_urdf(path)
    assert robot.n > 0
    named = [str(w.message) for w in record]
    assert named and all(m.startswith("link ") for m in named), named
    assert robot.check_physical() == named
    with pytest.raises(ValueError, match="positive semi-definite"):
        robodyn.Robot.from_urdf(path, strict=True)
    assert issubclass(robodyn.PhysicalConsistencyWarning, UserWarning)


def _same_model(a, b, what: str, rel_states=None):
    assert list(a.joint_names) == list(b.joint_names), what
    rng = np.random.default_rng(5)
    n = a.n
    for _ in range(2):
        q, qd, qdd = rng.uniform(-1, 1, (3, n))
        names = list(b.link_names)
        pb = np.asarray(b.link_poses(q))
        for k, link in enumerate(a.link_names):
            assert_close(pb[names.index(link)], np.asarray(a.link_poses(q))[k], f"{what}: pose of {link}", rtol=1e-12)
        assert_close(b.mass_matrix(q), a.mass_matrix(q), f"{what}: H", rtol=1e-12)
        assert_close(b.inverse_dynamics(q, qd, qdd), a.inverse_dynamics(q, qd, qdd), f"{what}: RNEA", rtol=1e-11)
    np.testing.assert_array_equal(b.qlim, a.qlim)
    np.testing.assert_array_equal(b.qdlim, a.qdlim)
    np.testing.assert_array_equal(b.effort_limits, a.effort_limits)
    np.testing.assert_array_equal(b.armature, a.armature)


@pytest.mark.parametrize("rel", SWEPT)
def test_to_urdf_round_trips_every_swept_robot(rel):
    robot, _, _ = load(rel)
    xml = robot.to_urdf()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", robodyn.PhysicalConsistencyWarning)
        again = robodyn.Robot.from_urdf_string(xml)
    _same_model(robot, again, rel)


@pytest.mark.parametrize("make", ["puma560", "stanford", "panda", "two_link"])
def test_to_urdf_round_trips_the_dh_models(make):
    robot = getattr(robodyn.models, make)()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", robodyn.PhysicalConsistencyWarning)
        again = robodyn.Robot.from_urdf_string(robot.to_urdf())
    _same_model(robot, again, make)
    np.testing.assert_allclose(again.forward_kinematics(np.full(robot.n, 0.3)),
                               robot.forward_kinematics(np.full(robot.n, 0.3)), rtol=0, atol=1e-12)
    # Pinocchio reads the document too, and agrees on the dynamics (it has no rotor inertia:
    # compare without it).
    import tempfile

    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        f.write(robot.to_urdf())
    ref = PinRef(f.name, list(again.joint_names))
    os.unlink(f.name)
    q = np.linspace(-0.5, 0.7, robot.n)
    assert_close(again.mass_matrix(q) - np.diag(again.armature), ref.mass_matrix(q), f"{make}: CRBA vs Pinocchio")


def test_read_back_accessors_on_the_panda():
    path = os.path.join(ROBOTS_DIR, "panda_description/urdf/panda.urdf")
    robot = robodyn.Robot.from_urdf(path)
    model = pin.buildModelFromUrdf(path)
    ref = PinRef(path, list(robot.joint_names))
    qlim = robot.qlim
    assert qlim.shape == (2, robot.n)
    np.testing.assert_array_equal(qlim[0], np.asarray(model.lowerPositionLimit)[ref.iq])
    np.testing.assert_array_equal(qlim[1], np.asarray(model.upperPositionLimit)[ref.iq])
    np.testing.assert_array_equal(robot.qdlim, np.asarray(model.velocityLimit)[ref.iv])
    np.testing.assert_array_equal(robot.effort_limits, np.asarray(model.effortLimit)[ref.iv])
    link = robot.link("panda_link3")
    assert link["joint"] == "panda_joint3" and link["name"] == "panda_link3"
    inertia = model.inertias[model.getJointId("panda_joint3")]
    assert link["mass"] == pytest.approx(inertia.mass, rel=1e-12)
    np.testing.assert_allclose(link["com"], inertia.lever, atol=1e-15)
    np.testing.assert_allclose(link["inertia"], inertia.inertia, atol=1e-15)
    np.testing.assert_array_equal(link["placement"], np.eye(4))
    assert robot.link("panda_link0")["joint"] is None
    with pytest.raises(ValueError, match="nope"):
        robot.link("nope")
    assert robot.dh_table() is None and robot.dh_convention is None
    np.testing.assert_array_equal(robot.base, np.eye(4))
    np.testing.assert_array_equal(robot.tool, np.eye(4))
    assert robot.check_physical() == []


def test_dh_read_back():
    puma = robodyn.models.puma560()
    table = puma.dh_table()
    assert [row.a for row in table] == [0.0, 0.4318, 0.0203, 0.0, 0.0, 0.0]
    again = robodyn.Robot.from_dh(table, convention=puma.dh_convention, name=puma.name,
                                  base=puma.base, tool=puma.tool)
    assert again == puma
    T = np.eye(4)
    T[:3, 3] = [0.1, 0.2, 0.3]
    np.testing.assert_array_equal(puma.with_base(T).base, T)
    np.testing.assert_array_equal(puma.with_base(T).with_base(T).base[:3, 3], [0.2, 0.4, 0.6])
    assert puma.link("link2")["mass"] == pytest.approx(17.4)
    assert puma.without_friction() == robodyn.Robot.from_dh(puma.without_friction().dh_table(), name=puma.name,
                                                            base=puma.base, tool=puma.tool)


def test_strict_and_mimic_arguments():
    xml = """<robot name="r"><link name="a"/><link name="b"><inertial><mass value="1"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="3"/></inertial></link>
      <joint name="j" type="continuous"><parent link="a"/><child link="b"/></joint></robot>"""
    with pytest.warns(robodyn.PhysicalConsistencyWarning, match='link "b".*triangle inequality'):
        robot = robodyn.Robot.from_urdf_string(xml)
    assert robot.check_physical() and "link \"b\"" in robot.check_physical()[0]
    with pytest.raises(ValueError, match='line 1: link "b".*strict'):
        robodyn.Robot.from_urdf_string(xml, strict=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(robodyn.PhysicalConsistencyWarning):
            robodyn.Robot.from_urdf_string(xml)


def test_a_serial_chain_ending_in_fixed_frames_takes_the_last_as_its_tool():
    # UR5: wrist_3_link carries the fixed frames ee_link and tool0 (in that order); ROS tools
    # expect tool0, the flange, as the tool.
    path = os.path.join(ROBOTS_DIR, "ur_description/urdf/ur5_robot.urdf")
    robot = robodyn.Robot.from_urdf(path)
    assert robot.tool_link == "tool0"
    ref = PinRef(path, list(robot.joint_names))
    q = np.array([0.3, -1.1, 0.8, -0.4, 1.2, 0.5])
    assert_close(robot.forward_kinematics(q), ref.pose(q, "tool0"), "UR5 default tool pose")
    assert_close(robot.jacobian(q), ref.jacobian(q, "tool0"), "UR5 default tool Jacobian")
    assert robodyn.Robot.from_urdf(path, tip="wrist_3_link").tool_link == "wrist_3_link"
    # a tree keeps having no default tool
    panda = robodyn.Robot.from_urdf(os.path.join(ROBOTS_DIR, "panda_description/urdf/panda.urdf"))
    with pytest.raises(ValueError, match="tree"):
        panda.forward_kinematics(np.zeros(panda.n))
