"""Robot.inverse_kinematics: random reachable targets on the Puma 560, the Panda and UR5,
joint limits, batches against single solves, masks, reproducibility and bad input."""

from __future__ import annotations

import numpy as np
import pytest

import robodyn
from robodyn import models


def _urdf_robot(name: str) -> robodyn.Robot:
    pytest.importorskip("pinocchio")
    import test_pinocchio as tp  # its lookup of example-robot-data's URDFs

    if name == "ur5":
        return robodyn.Robot.from_urdf(tp.urdf_path("ur5"))
    # The arm's seven joints, the fingers held closed, tip at the hand.
    panda = robodyn.Robot.from_urdf(tp.urdf_path("panda"), tip="panda_hand")
    return panda.lock_joints(["panda_finger_joint1", "panda_finger_joint2"])


def _robot(name: str) -> robodyn.Robot:
    return models.puma560() if name == "puma560" else _urdf_robot(name)


def _random_within_limits(robot, rng, count):
    lo, hi = robot.qlim
    return rng.uniform(lo, hi, (count, robot.n))


def _pose_distance(A, B):
    """Position and rotation distance of poses (broadcast over leading axes)."""
    dp = np.linalg.norm(A[..., :3, 3] - B[..., :3, 3], axis=-1)
    R = A[..., :3, :3] @ np.swapaxes(B[..., :3, :3], -1, -2)
    v = np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1)
    angle = np.arctan2(0.5 * np.linalg.norm(v, axis=-1), 0.5 * (np.trace(R, axis1=-2, axis2=-1) - 1))
    return dp, angle


@pytest.mark.parametrize("name", ["puma560", "panda", "ur5"])
def test_random_reachable_targets_are_reached_within_limits(name):
    robot = _robot(name)
    if name == "panda":
        assert robot.n == 7
    rng = np.random.default_rng(5)
    Q = _random_within_limits(robot, rng, 1000)
    T = robot.forward_kinematics(Q)
    res = robot.inverse_kinematics(T, seed=1)
    assert res.q.shape == (1000, robot.n)
    assert res.success.shape == res.residual.shape == res.iterations.shape == (1000,)
    assert res.success.mean() >= 0.995, f"{name}: {res.success.sum()} of 1000 reached"
    lo, hi = robot.qlim
    assert np.all((res.q >= lo) & (res.q <= hi))
    dp, dr = _pose_distance(robot.forward_kinematics(res.q), T)
    ok = res.success
    assert np.all(dp[ok] <= 1e-10) and np.all(dr[ok] <= 1e-10)
    assert np.all(res.residual[ok] <= 1e-10)
    assert np.all(res.residual[~ok] > 1e-10)


def test_batch_equals_single_solves_with_the_row_seeds():
    robot = _robot("panda")
    rng = np.random.default_rng(8)
    T = robot.forward_kinematics(_random_within_limits(robot, rng, 30))
    batch = robot.inverse_kinematics(T, seed=40)
    for k in range(len(T)):
        one = robot.inverse_kinematics(T[k], seed=40 + k)
        np.testing.assert_array_equal(one.q, batch.q[k])
        assert one.success == batch.success[k]
        assert one.iterations == batch.iterations[k]
        assert one.restarts == batch.restarts[k]
        assert one.residual == batch.residual[k]


def test_results_are_reproducible_with_a_seed_and_independent_of_threads():
    robot = models.puma560()
    rng = np.random.default_rng(9)
    T = robot.forward_kinematics(_random_within_limits(robot, rng, 200))
    a = robot.inverse_kinematics(T, seed=3)
    before = robodyn.get_num_threads()
    try:
        robodyn.set_num_threads(1)
        b = robot.inverse_kinematics(T, seed=3)
    finally:
        robodyn.set_num_threads(before)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.iterations, b.iterations)


def test_single_result_types_and_a_start_at_the_answer():
    robot = models.puma560()
    q = np.array(models.PUMA560_QN)
    res = robot.inverse_kinematics(robot.forward_kinematics(q), q0=q)
    assert res.success is True
    assert (res.iterations, res.restarts) == (0, 0)
    assert isinstance(res.residual, float)
    np.testing.assert_array_equal(res.q, q)
    assert "IKResult(success=True" in repr(res)


def test_position_only_mask_on_the_seven_joint_panda():
    robot = _robot("panda")
    rng = np.random.default_rng(12)
    T = robot.forward_kinematics(_random_within_limits(robot, rng, 200))
    # Orientation of the targets scrambled: only the point is asked for.
    T[:, :3, :3] = np.eye(3)[[2, 0, 1]]
    res = robot.inverse_kinematics(T, mask=[1, 1, 1, 0, 0, 0], seed=0)
    assert res.success.all()
    dp, dr = _pose_distance(robot.forward_kinematics(res.q), T)
    assert np.all(dp <= 1e-10)
    assert np.median(dr) > 0.1  # the rotation was left free


def test_a_start_per_target_and_without_limits():
    robot = models.puma560()
    rng = np.random.default_rng(13)
    Q = _random_within_limits(robot, rng, 20)
    T = robot.forward_kinematics(Q)
    res = robot.inverse_kinematics(T, q0=Q + 1e-3, seed=0, joint_limits=False)
    assert res.success.all()
    # Started next to the answer, Levenberg–Marquardt goes to it.
    np.testing.assert_allclose(res.q, Q, atol=1e-8)


def test_an_unreachable_target_reports_failure():
    robot = models.puma560()
    T = np.eye(4)
    T[0, 3] = 5.0
    res = robot.inverse_kinematics(T, max_restarts=2, seed=0)
    assert res.success is False
    assert res.restarts == 2
    assert res.residual > 3.0
    lo, hi = robot.qlim
    assert np.all((res.q >= lo) & (res.q <= hi))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(T=np.eye(3)), "T: expected shape"),
        (dict(T=np.full((4, 4), np.nan)), "T"),
        (dict(T=2 * np.eye(4)), "T"),
        (dict(T=np.eye(4), q0=np.zeros(5)), "q0"),
        (dict(T=np.eye(4), q0=np.zeros((2, 6))), "q0"),
        (dict(T=np.stack([np.eye(4)] * 3), q0=np.zeros((2, 6))), "q0"),
        (dict(T=np.eye(4), mask=[0, 0, 0, 0, 0, 0]), "mask"),
        (dict(T=np.eye(4), mask=[1, 1, 1, -1, 1, 1]), "mask"),
        (dict(T=np.eye(4), mask=[1, 1, 1]), "mask"),
        (dict(T=np.eye(4), tol=0.0), "tol"),
        (dict(T=np.eye(4), tol=np.nan), "tol"),
        (dict(T=np.eye(4), max_iter=0), "max_iter"),
        (dict(T=np.eye(4), max_restarts=-1), "max_restarts"),
        (dict(T=np.eye(4), link="nope"), "link"),
    ],
)
def test_bad_input_names_the_argument(kwargs, match):
    with pytest.raises(ValueError, match=match):
        models.puma560().inverse_kinematics(**kwargs)


def test_a_batch_row_with_a_bad_pose_is_named():
    T = np.stack([np.eye(4)] * 3)
    T[1, :3, :3] *= 2
    with pytest.raises(ValueError, match=r"T\[1\]"):
        models.puma560().inverse_kinematics(T)


# --------------------------------------------------------------------------------------
# Whole-body inverse kinematics of floating robots


def _floating(name: str) -> robodyn.FloatingRobot:
    import robot_data

    root = robot_data.robots_dir()
    if root is None:
        pytest.skip("example-robot-data's URDFs not found")
    rel = {"solo12": "solo_description/robots/solo12.urdf", "talos": "talos_data/robots/talos_reduced.urdf"}[name]
    return robodyn.Robot.from_urdf(f"{root}/{rel}", floating_base=True)


SOLO_FEET = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]
POINT = [1, 1, 1, 0, 0, 0]


def test_solo_feet_and_trunk_reach_their_targets_with_the_base_free():
    """Four feet (points) and the trunk (a full pose) at those of random configurations:
    18 equations in 18 unknowns, reached to 1e-10 with the quaternion of unit norm."""
    robot = _floating("solo12")
    goals = np.array([robot.random_configuration(seed=k) for k in range(50)])
    links = SOLO_FEET + ["base_link"]
    index = {name: k for k, name in enumerate(robot.link_names)}
    poses = robot.link_poses(goals)
    T = {name: poses[:, index[name]] for name in links}
    res = robot.inverse_kinematics(T, mask={f: POINT for f in SOLO_FEET}, seed=2)
    assert res.q.shape == (50, robot.nq)
    assert res.success.mean() >= 0.95, f"{res.success.sum()} of 50 reached"
    ok = res.success
    reached = robot.link_poses(res.q[ok])
    for name in SOLO_FEET:
        dp = np.linalg.norm(reached[:, index[name], :3, 3] - T[name][ok, :3, 3], axis=-1)
        assert np.all(dp <= 1e-10), f"{name}: {dp.max():.2e} m"
    dp, dr = _pose_distance(reached[:, index["base_link"]], T["base_link"][ok])
    assert np.all(dp <= 1e-10) and np.all(dr <= 1e-10)
    assert np.allclose(np.linalg.norm(res.q[:, 3:7], axis=1), 1.0, atol=1e-12, rtol=0)
    assert np.all(res.residual[ok] <= 1e-10) and np.all(res.residual[~ok] > 1e-10)


def test_talos_stands_on_its_soles_and_reaches_with_a_hand():
    """Both soles kept where they stand (full poses) while the left wrist moves 10 cm
    forward: the base and all 32 joints move together; held still, the base stays put."""
    robot = _floating("talos")
    q0 = robot.neutral()
    q0[2] = 1.0
    index = {name: k for k, name in enumerate(robot.link_names)}
    poses = robot.link_poses(q0)
    hand = poses[index["arm_left_7_link"]].copy()
    hand[:3, 3] += [0.1, 0.0, 0.05]
    T = {"left_sole_link": poses[index["left_sole_link"]], "right_sole_link": poses[index["right_sole_link"]], "arm_left_7_link": hand}
    res = robot.inverse_kinematics(T, q0, mask={"arm_left_7_link": POINT}, seed=0)
    assert res.success, res
    reached = robot.link_poses(res.q)
    for sole in ["left_sole_link", "right_sole_link"]:
        dp, dr = _pose_distance(reached[index[sole]], T[sole])
        assert dp <= 1e-10 and dr <= 1e-10, (sole, dp, dr)
    assert np.linalg.norm(reached[index["arm_left_7_link"], :3, 3] - hand[:3, 3]) <= 1e-10
    lo, hi = robot.fixed_base.qlim
    assert np.all((res.q[7:] >= lo) & (res.q[7:] <= hi))
    # The base held at q0: only the joints move, the base's seven coordinates stay bit for bit.
    held = robot.inverse_kinematics({"arm_left_7_link": hand}, q0, mask=POINT, base="fixed", seed=0)
    assert held.success, held
    assert np.array_equal(held.q[:7], q0[:7])
    assert np.linalg.norm(robot.forward_kinematics(held.q, "arm_left_7_link")[:3, 3] - hand[:3, 3]) <= 1e-10


def test_floating_batches_equal_single_solves_and_bad_input_is_named():
    robot = _floating("solo12")
    goals = np.array([robot.random_configuration(seed=10 + k) for k in range(6)])
    T = robot.forward_kinematics(goals, "FL_FOOT")
    q0 = robot.neutral()
    batch = robot.inverse_kinematics(T, q0, link="FL_FOOT", mask=POINT, seed=4)
    assert batch.q.shape == (6, robot.nq) and batch.success.all()
    for k in range(6):
        one = robot.inverse_kinematics(T[k], q0, link="FL_FOOT", mask=POINT, seed=4 + k)
        assert np.array_equal(one.q, batch.q[k])
        assert one.iterations == batch.iterations[k] and one.residual == batch.residual[k]
    # Target sets by dict, batched: the same as the single-link form.
    by_dict = robot.inverse_kinematics({"FL_FOOT": T}, q0, mask={"FL_FOOT": POINT}, seed=4)
    assert np.array_equal(by_dict.q, batch.q)
    bad = [
        (dict(T=T[0], base="moving"), "base"),
        (dict(T={"nope": T[0]}), "nope"),
        (dict(T={"FL_FOOT": T[0]}, link="FR_FOOT"), "link"),
        (dict(T={}), "T"),
        (dict(T={"FL_FOOT": T[0], "FR_FOOT": T}), "FR_FOOT"),
        (dict(T={"FL_FOOT": T[0]}, mask={"FR_FOOT": POINT}), "mask"),
        (dict(T=T[0], link="FL_FOOT", mask=[1, -1, 1, 1, 1, 1]), "mask"),
        (dict(T=T[0], link="FL_FOOT", q0=np.zeros(robot.nq - 1)), "q0"),
        (dict(T=T[0], link="FL_FOOT", q0=np.r_[0, 0, 0, 0, 0, 0, 2.0, np.zeros(12)]), "root_joint"),
        (dict(T=T[0]), "link"),  # Solo's tree has leaves and no tool
    ]
    for kwargs, word in bad:
        with pytest.raises(ValueError, match=word):
            robot.inverse_kinematics(**kwargs)
