"""Mimic joints (``Robot.from_urdf(path, mimic=True)``): q_m = multiplier·q + offset.

Every example-robot-data URDF with a movable mimic joint is loaded with ``mimic=True`` and
checked against the expanded definition computed from Pinocchio's model with every joint
independent (q_full = G·q + c, τ = Gᵀ·τ_full, H = Gᵀ·H_full·G, J = J_full·G), and against
``pinocchio.buildModelFromUrdf(path, mimic=True)`` wherever Pinocchio loads it; then by the
identities ½q̇ᵀHq̇ = K, forward of inverse dynamics, batches row by row, energy conservation
in simulation, and the to_urdf round trip.
"""

from __future__ import annotations

import glob
import os
import pickle
import warnings
import xml.etree.ElementTree as ET

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from test_pinocchio import ROBOTS_DIR, PinRef, assert_close  # noqa: E402  (skips without the data)

import robodyn  # noqa: E402


def movable_mimics(path: str) -> dict[str, tuple[str, float, float]]:
    """joint -> (mimicked joint, multiplier, offset), for movable joints with <mimic>."""
    root = ET.parse(path).getroot()
    found = {}
    for j in root.findall("joint"):
        m = j.find("mimic")
        if m is not None and j.get("type") != "fixed":
            found[j.get("name")] = (m.get("joint"), float(m.get("multiplier", 1)), float(m.get("offset", 0)))
    return found


def _with_mimics() -> list[str]:
    found = []
    for path in sorted(glob.glob(os.path.join(ROBOTS_DIR, "**", "*.urdf"), recursive=True)):
        try:
            if pin.buildModelFromUrdf(path).njoints <= 1 or not movable_mimics(path):
                continue
        except Exception:
            continue
        found.append(os.path.relpath(path, ROBOTS_DIR))
    return found


WITH_MIMICS = _with_mimics()


def load(rel: str, **kw):
    path = os.path.join(ROBOTS_DIR, rel)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", robodyn.PhysicalConsistencyWarning)
        return robodyn.Robot.from_urdf(path, **kw)


class Expanded:
    """The coupled robot's quantities from Pinocchio's model with every joint independent."""

    def __init__(self, path: str, full_names: list[str], names: list[str]):
        self.ref = PinRef(path, full_names)
        mimic = movable_mimics(path)
        n, nf = len(names), len(full_names)
        self.G = np.zeros((nf, n))
        self.c = np.zeros(nf)
        for i, name in enumerate(full_names):
            mul, off, at = 1.0, 0.0, name
            while at in mimic:
                src, m, o = mimic[at]
                off += mul * o
                mul *= m
                at = src
            self.G[i, names.index(at)] = mul
            self.c[i] = off

    def qf(self, q):
        return self.G @ q + self.c

    def rnea(self, q, qd, qdd):
        return self.G.T @ self.ref.rnea(self.qf(q), self.G @ qd, self.G @ qdd)

    def mass_matrix(self, q):
        return self.G.T @ self.ref.mass_matrix(self.qf(q)) @ self.G

    def gravity(self, q):
        return self.G.T @ self.ref.gravity(self.qf(q))

    def jacobian(self, q, link):
        return self.ref.jacobian(self.qf(q), link) @ self.G

    def poses(self, q, links):
        return self.ref.poses(self.qf(q), links)

    def forward_dynamics(self, q, qd, tau):
        return np.linalg.solve(self.mass_matrix(q), tau - self.rnea(q, qd, np.zeros_like(qd)))


def test_the_sweep_finds_the_known_mimic_robots():
    for known in ["panda_description/urdf/panda.urdf", "baxter_description/urdf/baxter.urdf",
                  "talos_data/robots/talos_full_v2.urdf"]:
        assert known in WITH_MIMICS, WITH_MIMICS


def states(robot, seed, count=3):
    rng = np.random.default_rng(seed)
    lo, hi = np.asarray(robot.qlim, dtype=float)
    usable = np.isfinite(lo) & np.isfinite(hi) & (lo < hi)
    lo, hi = np.where(usable, lo, -np.pi), np.where(usable, hi, np.pi)
    return rng.uniform(lo, hi, (count, robot.n)), rng.standard_normal((count, robot.n)), rng.standard_normal((count, robot.n))


def compare(robot, ref, what, seed):
    names = list(robot.link_names)
    links = [name for name in names if ref_model(ref).existFrame(name, pin.FrameType.BODY)]
    jac_links = list(dict.fromkeys(links[:: max(1, len(links) // 6)] + links[-1:]))
    Q, QD, QDD = states(robot, seed)
    for i in range(len(Q)):
        q, qd, qdd = Q[i], QD[i], QDD[i]
        poses = np.asarray(robot.link_poses(q))
        expected = ref.poses(q, links)
        for link in links:
            assert_close(poses[names.index(link)], expected[link], f"{what}: pose of {link}, state {i}")
        for link in jac_links:
            assert_close(robot.jacobian(q, link=link), ref.jacobian(q, link), f"{what}: jacobian of {link}, state {i}")
        tau = ref.rnea(q, qd, qdd)
        assert_close(robot.inverse_dynamics(q, qd, qdd), tau, f"{what}: RNEA, state {i}")
        H = ref.mass_matrix(q)
        assert_close(robot.mass_matrix(q), H, f"{what}: CRBA, state {i}")
        assert_close(robot.gravity_torques(q), ref.gravity(q), f"{what}: gravity, state {i}")
        if np.linalg.cond(H) < 1e6:
            expected_qdd = np.linalg.solve(H, tau - ref.rnea(q, qd, np.zeros_like(qd)))
            assert_close(robot.forward_dynamics(q, qd, tau), expected_qdd, f"{what}: FD, state {i}", rtol=1e-8)


def ref_model(ref):
    return ref.ref.model if isinstance(ref, Expanded) else ref.model


@pytest.mark.parametrize("rel", WITH_MIMICS)
def test_mimic_robot_agrees_with_the_expanded_definition(rel):
    path = os.path.join(ROBOTS_DIR, rel)
    mimic = movable_mimics(path)
    full = load(rel)
    known = set(full.joint_names)
    if any(src not in known for src, _, _ in mimic.values()):
        # The file names a joint that does not exist (Pinocchio refuses it too).
        with pytest.raises(ValueError, match="not a movable joint"):
            load(rel, mimic=True)
        return
    robot = load(rel, mimic=True)
    assert list(robot.joint_names) == [j for j in full.joint_names if j not in mimic]
    assert robot.n == full.n - len(mimic)
    assert list(robot.link_names) == list(full.link_names)
    compare(robot, Expanded(path, list(full.joint_names), list(robot.joint_names)), rel, 1)


@pytest.mark.parametrize("rel", WITH_MIMICS)
def test_mimic_robot_agrees_with_pinocchio_mimic_model(rel):
    path = os.path.join(ROBOTS_DIR, rel)
    try:
        model = pin.buildModelFromUrdf(path, mimic=True)
    except Exception as e:  # Pinocchio needs each mimicked joint before its mimic joints
        pytest.skip(f"Pinocchio does not load it with mimic=True: {e}")
    robot = load(rel, mimic=True)
    assert robot.n == model.nv
    compare(robot, PinRef(None, list(robot.joint_names), model=model), rel, 2)


@pytest.fixture(scope="module")
def panda():
    return load("panda_description/urdf/panda.urdf", mimic=True, tip="panda_hand_tcp")


def test_identities_on_the_panda_with_coupled_fingers(panda):
    full = load("panda_description/urdf/panda.urdf", tip="panda_hand_tcp")
    assert panda.n == 8 and full.n == 9
    Q, QD, QDD = states(panda, 3, 4)
    for q, qd, qdd in zip(Q, QD, QDD):
        H = panda.mass_matrix(q)
        np.testing.assert_allclose(0.5 * qd @ H @ qd, panda.kinetic_energy(q, qd), rtol=1e-12)
        tau = panda.inverse_dynamics(q, qd, qdd)
        np.testing.assert_allclose(panda.forward_dynamics(q, qd, tau), qdd, rtol=1e-8, atol=1e-8)
        np.testing.assert_allclose(panda.coriolis_matrix(q, qd) @ qd + panda.gravity_torques(q),
                                   panda.inverse_dynamics(q, qd, np.zeros(8)), rtol=1e-9, atol=1e-9)
        # G = ∂P/∂q by central differences
        eps = 1e-6
        grad = [(panda.potential_energy(q + eps * e) - panda.potential_energy(q - eps * e)) / (2 * eps)
                for e in np.eye(8)]
        np.testing.assert_allclose(grad, panda.gravity_torques(q), rtol=1e-6, atol=1e-7)
        # the mimic finger moves with the other: the full model at q_full = (q, q_finger)
        qf = np.append(q, q[7])
        np.testing.assert_allclose(panda.link_poses(q), full.link_poses(qf), rtol=0, atol=1e-14)
        np.testing.assert_allclose(panda.forward_kinematics(q), full.forward_kinematics(qf), rtol=0, atol=1e-14)
        np.testing.assert_allclose(panda.potential_energy(q), full.potential_energy(qf), rtol=1e-13)
        np.testing.assert_allclose(panda.static_torques(q, np.ones(6)), full.static_torques(qf, np.ones(6))[:8]
                                   + np.eye(8)[7] * full.static_torques(qf, np.ones(6))[8], rtol=1e-12, atol=1e-12)
    # batches, row by row
    tau = panda.inverse_dynamics(Q, QD, QDD)
    assert tau.shape == (4, 8)
    for k in range(4):
        np.testing.assert_array_equal(tau[k], panda.inverse_dynamics(Q[k], QD[k], QDD[k]))
        np.testing.assert_array_equal(panda.mass_matrix(Q)[k], panda.mass_matrix(Q[k]))
        np.testing.assert_allclose(panda.forward_dynamics(Q, QD, tau)[k], panda.forward_dynamics(Q[k], QD[k], tau[k]), rtol=1e-14)
        np.testing.assert_array_equal(panda.gravity_torques(Q)[k], panda.gravity_torques(Q[k]))
        np.testing.assert_array_equal(panda.jacobian(Q)[k], panda.jacobian(Q[k]))


def test_simulation_of_a_coupled_robot_conserves_energy(panda):
    q0 = np.array([0.1, -0.4, 0.2, -1.6, 0.1, 1.3, 0.3, 0.02])
    qd0 = np.array([0.3, -0.2, 0.1, 0.2, -0.3, 0.1, 0.4, 0.05])
    result = panda.simulate(q0, qd0, 0.2, dt=1e-3, method="rk4")
    energy = [panda.kinetic_energy(q, qd) + panda.potential_energy(q) for q, qd in zip(result.q, result.qd)]
    assert np.ptp(energy) < 1e-7 * max(1.0, abs(energy[0]))
    assert np.asarray(result.q).shape[1] == 8


def test_to_urdf_writes_the_mimic_joints_back(panda):
    xml = panda.to_urdf()
    assert '<mimic joint="panda_finger_joint1" multiplier="1.0" offset="0.0"/>' in xml
    again = robodyn.Robot.from_urdf_string(xml, mimic=True, tip="panda_hand_tcp")
    assert list(again.joint_names) == list(panda.joint_names)
    q, qd, qdd = (x[0] for x in states(panda, 4, 1))
    np.testing.assert_allclose(again.mass_matrix(q), panda.mass_matrix(q), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(again.inverse_dynamics(q, qd, qdd), panda.inverse_dynamics(q, qd, qdd), rtol=1e-12, atol=1e-12)
    # without mimic=True the document loads every joint
    assert robodyn.Robot.from_urdf_string(xml).n == 9


def test_multiplier_offset_and_chains_from_urdf_text():
    # CHAIN with j3 following j2 as well: a chain of mimics
    last = '<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>\n</robot>'
    assert CHAIN.endswith(last)
    xml = CHAIN[: -len(last)] + (
        '<limit lower="-3" upper="3" effort="1" velocity="1"/>'
        '<mimic joint="j2" multiplier="0.5" offset="-0.1"/></joint>\n</robot>'
    )
    full = robodyn.Robot.from_urdf_string(xml)
    coupled = robodyn.Robot.from_urdf_string(xml, mimic=True)
    assert coupled.n == 1 and list(coupled.joint_names) == ["j1"]
    q = np.array([0.7])
    # j2 = -2·j1 + 0.3; j3 = 0.5·j2 − 0.1 = −j1 + 0.05
    qf = np.array([0.7, -2 * 0.7 + 0.3, -0.7 + 0.05])
    G = np.array([[1.0], [-2.0], [-1.0]])
    np.testing.assert_allclose(coupled.link_poses(q), full.link_poses(qf), atol=1e-14)
    np.testing.assert_allclose(coupled.mass_matrix(q), G.T @ full.mass_matrix(qf) @ G, rtol=1e-13)
    np.testing.assert_allclose(coupled.gravity_torques(q), G.T @ full.gravity_torques(qf), rtol=1e-13)
    np.testing.assert_allclose(coupled.jacobian(q), full.jacobian(qf) @ G, atol=1e-14)
    # the coupled robot survives derivations and pickling
    moved = coupled.with_gravity([0.0, 0.0, -1.62])
    np.testing.assert_allclose(moved.gravity_torques(q), G.T @ full.with_gravity([0, 0, -1.62]).gravity_torques(qf), rtol=1e-13)
    back = pickle.loads(pickle.dumps(coupled))
    assert back == coupled and back.n == 1
    np.testing.assert_array_equal(back.mass_matrix(q), coupled.mass_matrix(q))
    with pytest.raises(ValueError, match=r'line \d+: joint "j2": <mimic joint> names "nope"'):
        robodyn.Robot.from_urdf_string(xml.replace('mimic joint="j1"', 'mimic joint="nope"'), mimic=True)


def test_algorithms_without_a_coupled_form_refuse_a_mimic_robot(panda):
    q = np.zeros(8)
    for call in (lambda: panda.inverse_dynamics_derivatives(q, q, q),
                 lambda: panda.regressor(q, q, q)):
        with pytest.raises(ValueError, match="mimic"):
            call()


def test_mimic_joints_lists_the_coupling_as_loaded():
    xml = TWO_FINGERS
    coupled = robodyn.Robot.from_urdf_string(xml, mimic=True)
    assert coupled.mimic_joints == [("right", "left", -1.0, 0.01)]
    back = pickle.loads(pickle.dumps(coupled))
    assert back.mimic_joints == coupled.mimic_joints
    # loaded without mimic=True, the follower is a joint of its own
    assert robodyn.Robot.from_urdf_string(xml).mimic_joints == []
    assert robodyn.models.panda().mimic_joints == []


def test_inertial_parameters_of_a_mimic_robot_name_its_mimic_joints():
    coupled = robodyn.Robot.from_urdf_string(TWO_FINGERS, mimic=True)
    for call in (lambda: coupled.inertial_parameters(),
                 lambda: coupled.inertial_parameters(friction=True, motor_inertia=True),
                 lambda: coupled.with_inertial_parameters(np.zeros(10))):
        with pytest.raises(ValueError, match=r'mimic=False.*mimic joints "right" \(mimics "left"\)'):
            call()
    # the full model has a body per joint: those are the parameters to identify
    full = robodyn.Robot.from_urdf_string(TWO_FINGERS)
    pi = full.inertial_parameters()
    assert pi.shape == (20,)
    np.testing.assert_allclose(pi[[0, 10]], [0.1, 0.2])
    Y = full.regressor(np.array([0.01, -0.01]), np.array([0.1, 0.2]), np.array([-0.3, 0.4]))
    np.testing.assert_allclose(Y @ pi, full.inverse_dynamics([0.01, -0.01], [0.1, 0.2], [-0.3, 0.4]),
                               rtol=1e-12, atol=1e-14)


# A gripper: two prismatic fingers, the right one following the left, mirrored.
TWO_FINGERS = """<robot name="gripper"><link name="palm"/>
  <link name="l"><inertial><origin xyz="0 0.02 0"/><mass value="0.1"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
  <link name="r"><inertial><origin xyz="0 -0.02 0"/><mass value="0.2"/><inertia ixx="2e-5" ixy="0" ixz="0" iyy="2e-5" iyz="0" izz="2e-5"/></inertial></link>
  <joint name="left" type="prismatic"><parent link="palm"/><child link="l"/><axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="20" velocity="0.2"/></joint>
  <joint name="right" type="prismatic"><parent link="palm"/><child link="r"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
    <mimic joint="left" multiplier="-1" offset="0.01"/></joint>
</robot>"""


# A planar chain: j2 follows j1, j3 is independent.
CHAIN = """<robot name="chain"><link name="base"/>
  <link name="a"><inertial><origin xyz="0.5 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <link name="b"><inertial><origin xyz="0.4 0 0"/><mass value="0.7"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/></inertial></link>
  <link name="c"><inertial><origin xyz="0.3 0 0"/><mass value="0.4"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="1 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/><mimic joint="j1" multiplier="-2" offset="0.3"/></joint>
  <joint name="j3" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0.8 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>"""


def test_lock_joints_of_a_mimic_robot_locks_the_followers_with_their_leader():
    full = robodyn.Robot.from_urdf_string(CHAIN)
    coupled = robodyn.Robot.from_urdf_string(CHAIN, mimic=True)
    assert list(coupled.joint_names) == ["j1", "j3"]
    # j1 locked: j2 = -2·0.7 + 0.3 is locked with it; j3 stays
    held = coupled.lock_joints(["j1"], {"j1": 0.7})
    expected = full.lock_joints(["j1", "j2"], {"j1": 0.7, "j2": -2 * 0.7 + 0.3})
    assert list(held.joint_names) == ["j3"] and held.mimic_joints == []
    q3 = np.array([0.4])
    np.testing.assert_allclose(held.mass_matrix(q3), expected.mass_matrix(q3), rtol=1e-14)
    np.testing.assert_allclose(held.link_poses(q3), expected.link_poses(q3), atol=1e-14)
    np.testing.assert_allclose(held.inverse_dynamics(q3, [0.3], [-1.0]),
                               expected.inverse_dynamics(q3, [0.3], [-1.0]), rtol=1e-13)
    # j3 locked: the coupling j2 = -2·j1 + 0.3 stays, H = Gᵀ H_full G of the reduced full model
    wrist = coupled.lock_joints(["j3"], [0.25])
    assert list(wrist.joint_names) == ["j1"]
    assert wrist.mimic_joints == [("j2", "j1", -2.0, 0.3)]
    reduced_full = full.lock_joints(["j3"], {"j3": 0.25})
    G = np.array([[1.0], [-2.0]])
    q1 = np.array([0.7])
    np.testing.assert_allclose(wrist.mass_matrix(q1), G.T @ reduced_full.mass_matrix([0.7, -1.1]) @ G, rtol=1e-13)
    np.testing.assert_allclose(wrist.link_poses(q1), reduced_full.link_poses([0.7, -1.1]), atol=1e-14)
    # a follower is no coordinate of the coupled robot
    with pytest.raises(ValueError, match=r'names: expected joint names of the robot, \["j1", "j3"\]; got "j2"'):
        coupled.lock_joints(["j2"])
    # the reduced robot pickles as it was derived
    back = pickle.loads(pickle.dumps(wrist))
    assert back == wrist
