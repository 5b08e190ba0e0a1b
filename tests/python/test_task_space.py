"""Task-space quantities: J̇ and the tool acceleration against finite differences, against
each other and against Pinocchio (LOCAL_WORLD_ALIGNED: the linear rows are the velocity of
the frame's origin in base axes, which is what robodyn's Jacobian gives)."""

from __future__ import annotations

import numpy as np
import pytest

import robodyn
from robodyn import models


def robots():
    return [models.two_link(1.3, 0.7, 0.9, 0.6), models.puma560(), models.stanford(), models.panda()]


def test_jacobian_dot_is_the_derivative_of_the_jacobian_along_qd():
    rng = np.random.default_rng(1)
    for robot in robots():
        for frame in ("base", "tool"):
            q, qd = rng.uniform(-2, 2, (2, robot.n))
            h = 1e-6
            fd = (robot.jacobian(q + h * qd, frame=frame) - robot.jacobian(q - h * qd, frame=frame)) / (2 * h)
            np.testing.assert_allclose(robot.jacobian_dot(q, qd, frame=frame), fd, atol=1e-7)


def test_tool_acceleration_is_j_qdd_plus_jdot_qd_and_batches_match():
    rng = np.random.default_rng(2)
    robot = models.panda()
    Q, QD, QDD = rng.uniform(-2, 2, (3, 20, robot.n))
    A = robot.tool_acceleration(Q, QD, QDD)
    JD = robot.jacobian_dot(Q, QD)
    assert A.shape == (20, 6) and JD.shape == (20, 6, robot.n)
    for k in range(20):
        expected = robot.jacobian(Q[k]) @ QDD[k] + robot.jacobian_dot(Q[k], QD[k]) @ QD[k]
        np.testing.assert_allclose(A[k], expected, rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(A[k], robot.tool_acceleration(Q[k], QD[k], QDD[k]))
        np.testing.assert_array_equal(JD[k], robot.jacobian_dot(Q[k], QD[k]))


def test_tool_acceleration_of_a_link_is_the_derivative_of_its_velocity():
    rng = np.random.default_rng(3)
    robot = models.puma560()
    link = robot.link_names[3]
    q, qd, qdd = rng.uniform(-2, 2, (3, robot.n))
    h = 1e-5

    def vel(t):
        return robot.jacobian(q + qd * t + 0.5 * qdd * t * t, link=link) @ (qd + qdd * t)

    fd = (vel(h) - vel(-h)) / (2 * h)
    np.testing.assert_allclose(robot.tool_acceleration(q, qd, qdd, link=link), fd, atol=1e-7)


def test_bad_arguments_raise_value_error():
    robot = models.puma560()
    z = np.zeros(6)
    with pytest.raises(ValueError, match="qd"):
        robot.jacobian_dot(z, np.zeros(5))
    with pytest.raises(ValueError, match="frame"):
        robot.jacobian_dot(z, z, frame="wrist")
    with pytest.raises(ValueError, match="link"):
        robot.tool_acceleration(z, z, z, link="nope")
    with pytest.raises(ValueError, match="qdd"):
        robot.tool_acceleration(z, z, np.zeros((3, 6)))
    with pytest.raises(ValueError, match="qd"):
        robot.jacobian_dot(z, [np.nan] * 6)


# --------------------------------------------------------------------------------------
# against Pinocchio on example-robot-data's URDFs


def _pinocchio():
    pytest.importorskip("pinocchio")
    import test_pinocchio as tp  # its URDF lookup and joint-order mapping

    return tp


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_against_pinocchio(name):
    tp = _pinocchio()
    pin = tp.pin
    robot = robodyn.Robot.from_urdf(tp.urdf_path(name))
    ref = tp.PinRef(tp.urdf_path(name), list(robot.joint_names))
    Q, QD, QDD, _ = tp.states(name, robot.n)
    model, data = ref.model, ref.data
    for link in tp.jacobian_links(name):
        fid = ref.frame_id(link)
        for i in range(10):
            q, qd, qdd = Q[i], QD[i], QDD[i]
            pq, pv, pa = ref.q(q), ref.v(qd), ref.v(qdd)
            pin.computeJointJacobiansTimeVariation(model, data, pq, pv)
            pin.updateFramePlacements(model, data)
            jd = np.asarray(
                pin.getFrameJacobianTimeVariation(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            )[:, ref.iv]
            tp.assert_close(robot.jacobian_dot(q, qd, link=link), jd, f"{name}: J̇ of {link}, state {i}")
            pin.forwardKinematics(model, data, pq, pv, pa)
            pin.updateFramePlacements(model, data)
            acc = pin.getFrameClassicalAcceleration(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            expected = np.concatenate([acc.linear, acc.angular])
            tp.assert_close(
                robot.tool_acceleration(q, qd, qdd, link=link), expected, f"{name}: ẍ of {link}, state {i}"
            )
