"""Reduced models (``Robot.lock_joints``) against Pinocchio's ``buildReducedModel``.

The Panda with its fingers locked, Talos' left arm with its wrist locked, a Talos whose left
arm is locked, and Baxter with one arm locked: link poses, Jacobians, RNEA, CRBA, gravity and
ABA agree at 1e-9, joints mapped by name; and the reduced model is the full model with the
locked joints held (H_red = H[f, f], τ_red = τ[f] at rest on the locked joints).
"""

from __future__ import annotations

import os
import warnings

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from test_pinocchio import ROBOTS_DIR, PinRef, assert_close  # noqa: E402  (skips without the data)

import robodyn  # noqa: E402


def load(rel: str):
    path = os.path.join(ROBOTS_DIR, rel)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", robodyn.PhysicalConsistencyWarning)
        return robodyn.Robot.from_urdf(path), path


def sample(robot, rng, size=None):
    lo, hi = np.asarray(robot.qlim, dtype=float)
    usable = np.isfinite(lo) & np.isfinite(hi) & (lo < hi)
    lo = np.where(usable, lo, -np.pi)
    hi = np.where(usable, hi, np.pi)
    return rng.uniform(lo, hi, size=(size, robot.n) if size else robot.n)


def agree_with_pinocchio(reduced, ref: PinRef, what: str, rng, states: int = 3):
    """Poses of every link Pinocchio has as a body frame, Jacobians of some, the dynamics."""
    names = list(reduced.link_names)
    links = [name for name in names if ref.model.existFrame(name, pin.FrameType.BODY)]
    assert len(links) >= 2, f"{what}: only {links} in common"
    jac_links = list(dict.fromkeys(links[:: max(1, len(links) // 5)] + links[-1:]))
    for i in range(states):
        q = sample(reduced, rng)
        qd, qdd = rng.standard_normal((2, reduced.n))
        poses = np.asarray(reduced.link_poses(q))
        expected = ref.poses(q, links)
        for link in links:
            assert_close(poses[names.index(link)], expected[link], f"{what}: pose of {link}, state {i}")
        for link in jac_links:
            assert_close(reduced.jacobian(q, link=link), ref.jacobian(q, link), f"{what}: jacobian of {link}")
        tau = ref.rnea(q, qd, qdd)
        assert_close(reduced.inverse_dynamics(q, qd, qdd), tau, f"{what}: RNEA, state {i}")
        H = ref.mass_matrix(q)
        assert_close(reduced.mass_matrix(q), H, f"{what}: CRBA, state {i}")
        assert_close(reduced.gravity_torques(q), ref.gravity(q), f"{what}: gravity, state {i}")
        assert_close(reduced.forward_dynamics(q, qd, tau), ref.aba(q, qd, tau), f"{what}: ABA, state {i}", rtol=1e-8)


CASES = {
    "panda without fingers": ("panda_description/urdf/panda.urdf", ["panda_finger_joint1", "panda_finger_joint2"]),
    "talos left arm, wrist locked": ("talos_data/robots/talos_left_arm.urdf", ["arm_left_5_joint", "arm_left_6_joint", "arm_left_7_joint"]),
    "talos with its left arm locked": ("talos_data/robots/talos_reduced.urdf", [f"arm_left_{k}_joint" for k in range(1, 8)]),
    "baxter with its right arm locked": ("baxter_description/urdf/baxter.urdf", None),
}


def locked_names(robot, names):
    if names is not None:
        return names
    return [j for j in robot.joint_names if j.startswith("right_") and not j.startswith("right_gripper")]


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("at", ["zero", "random"])
def test_lock_joints_agrees_with_pinocchio_reduced_model(case, at):
    rel, names = CASES[case]
    robot, path = load(rel)
    names = locked_names(robot, names)
    assert len(names) >= 2 and all(n in robot.joint_names for n in names)
    rng = np.random.default_rng(len(names) + (at == "random"))
    q_full = sample(robot, rng) if at == "random" else np.zeros(robot.n)
    values = {name: q_full[robot.joint_names.index(name)] for name in names}
    reduced = robot.lock_joints(names, values if at == "random" else None)
    assert reduced.n == robot.n - len(names)
    assert list(reduced.joint_names) == [j for j in robot.joint_names if j not in names]
    assert list(reduced.link_names) == list(robot.link_names)

    full_ref = PinRef(path, list(robot.joint_names))
    model = full_ref.model
    ids = [model.getJointId(name) for name in names]
    pin_reduced = pin.buildReducedModel(model, ids, full_ref.q(q_full))
    ref = PinRef(None, list(reduced.joint_names), model=pin_reduced)
    agree_with_pinocchio(reduced, ref, f"{case} at {at}", rng)


def test_reduced_model_is_the_full_model_with_the_locked_joints_held():
    robot = robodyn.Robot.from_urdf(os.path.join(ROBOTS_DIR, "panda_description/urdf/panda.urdf"), tip="panda_hand_tcp")
    rng = np.random.default_rng(7)
    q = sample(robot, rng)
    locked = ["panda_joint4", "panda_finger_joint2"]
    free = [k for k, j in enumerate(robot.joint_names) if j not in locked]
    # the values in the order of names, as a sequence
    reduced = robot.lock_joints(locked, [q[3], q[8]])
    qd, qdd = np.zeros(robot.n), np.zeros(robot.n)
    qd[free], qdd[free] = rng.standard_normal((2, len(free)))
    qf = q[free]
    np.testing.assert_allclose(reduced.mass_matrix(qf), robot.mass_matrix(q)[np.ix_(free, free)], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(reduced.inverse_dynamics(qf, qd[free], qdd[free]),
                               robot.inverse_dynamics(q, qd, qdd)[free], rtol=1e-11, atol=1e-11)
    np.testing.assert_allclose(reduced.link_poses(qf), robot.link_poses(q), rtol=0, atol=1e-13)
    np.testing.assert_allclose(reduced.forward_kinematics(qf), robot.forward_kinematics(q), rtol=0, atol=1e-13)
    np.testing.assert_allclose(reduced.jacobian(qf), robot.jacobian(q)[:, free], rtol=0, atol=1e-13)
    assert reduced.tool_link == robot.tool_link
    # batches work on the reduced coordinates
    Q = np.tile(qf, (4, 1))
    np.testing.assert_allclose(reduced.mass_matrix(Q)[2], reduced.mass_matrix(qf), rtol=0, atol=0)
    # a single name, and q by default zero
    one = robot.lock_joints("panda_joint7")
    assert one.n == robot.n - 1
    q0 = q.copy()
    q0[6] = 0.0
    np.testing.assert_allclose(one.forward_kinematics(np.delete(q0, 6)), robot.forward_kinematics(q0), atol=1e-13)
    # locking nothing gives the same model
    assert robot.lock_joints([]).n == robot.n


def test_lock_joints_refuses_bad_arguments_naming_them():
    robot, _ = load("panda_description/urdf/panda.urdf")
    with pytest.raises(ValueError, match=r'names: .*"nope"'):
        robot.lock_joints(["panda_joint1", "nope"])
    with pytest.raises(ValueError, match=r"names: .*twice"):
        robot.lock_joints(["panda_joint1", "panda_joint1"])
    with pytest.raises(TypeError, match=r"names: "):
        robot.lock_joints(3)
    with pytest.raises(ValueError, match=r"q: .*\(2,\)"):
        robot.lock_joints(["panda_joint1", "panda_joint2"], [0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match=r"q: .*panda_joint3"):
        robot.lock_joints(["panda_joint1"], {"panda_joint3": 0.1})
    with pytest.raises(ValueError, match=r"q"):
        robot.lock_joints(["panda_joint1"], [np.nan])
    with pytest.raises(ValueError, match=r"q"):
        robot.lock_joints(["panda_joint1"], {"panda_joint1": np.inf})
