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
