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


# --------------------------------------------------------------------------------------
# operational-space dynamics and manipulability


def test_task_space_dynamics_reproduces_the_forward_dynamics_and_batches_match():
    rng = np.random.default_rng(4)
    robot = models.panda()
    Q, QD = rng.uniform(-1.5, 1.5, (2, 8, robot.n))
    L, MU, P = robot.task_space_dynamics(Q, QD)
    assert L.shape == (8, 6, 6) and MU.shape == (8, 6) and P.shape == (8, 6)
    for k in range(8):
        lam, mu, p = robot.task_space_dynamics(Q[k], QD[k])
        np.testing.assert_array_equal(L[k], lam)
        np.testing.assert_array_equal(MU[k], mu)
        np.testing.assert_array_equal(P[k], p)
        f = rng.uniform(-10, 10, 6)
        qdd = robot.forward_dynamics(Q[k], QD[k], robot.jacobian(Q[k]).T @ f)
        xdd = robot.tool_acceleration(Q[k], QD[k], qdd)
        np.testing.assert_allclose(lam @ xdd + mu + p, f, rtol=1e-8, atol=1e-8)


def test_task_space_dynamics_mask_selects_rows():
    arm = models.two_link(1.0, 1.0, 1.0, 1.0)
    lam, mu, p = arm.task_space_dynamics([0.3, 1.0], [0.2, -0.1], mask=[1, 1, 0, 0, 0, 0], damping=0.0)
    assert lam.shape == (2, 2) and mu.shape == (2,) and p.shape == (2,)
    # Λ = J⁻ᵀ H J⁻¹ for the square 2×2 position Jacobian.
    J = arm.jacobian([0.3, 1.0])[:2]
    Ji = np.linalg.inv(J)
    np.testing.assert_allclose(lam, Ji.T @ arm.mass_matrix([0.3, 1.0]) @ Ji, rtol=1e-12)
    np.testing.assert_allclose(p, Ji.T @ arm.gravity_torques([0.3, 1.0]), rtol=1e-12)
    with pytest.raises(ValueError, match="mask"):
        arm.task_space_dynamics([0.3, 1.0], [0.0, 0.0], mask=[0] * 6)
    with pytest.raises(ValueError, match="mask"):
        arm.task_space_dynamics([0.3, 1.0], [0.0, 0.0], mask=[1, 1])
    # A mask selects rows: weights are refused, booleans are what it is.
    for weights, bad in (([0.5] * 6, "0.5 at index 0"), ([1, 1, 2, 1, 1, 1], "2 at index 2")):
        with pytest.raises(ValueError, match=rf"mask: expected six booleans or 0/1 values.*got {bad}"):
            arm.task_space_dynamics([0.3, 1.0], [0.0, 0.0], mask=weights)
    by_bool = arm.task_space_dynamics([0.3, 1.0], [0.2, -0.1], mask=np.array([True, True, False, False, False, False]), damping=0.0)
    for x, y in zip(by_bool, (lam, mu, p)):
        np.testing.assert_array_equal(x, y)
    with pytest.raises(ValueError, match="mask"):
        arm.manipulability([0.3, 1.0], axes=[0.5] * 6)
    with pytest.raises(ValueError, match="damping"):
        arm.task_space_dynamics([0.3, 1.0], [0.0, 0.0], damping=-1.0)
    # At the stretched-out singularity Λ stays finite.
    lam, mu, p = arm.task_space_dynamics([0.3, 0.0], [0.1, 0.1], mask=[1, 1, 0, 0, 0, 0])
    assert np.all(np.isfinite(lam)) and np.all(np.isfinite(mu)) and np.all(np.isfinite(p))


def test_manipulability_closed_form_batch_and_errors():
    arm = models.two_link(1.0, 1.0, 0.9, 0.6)
    Q = np.array([[0.1, 0.3], [0.2, 1.2], [-1.0, -2.0]])
    w = arm.manipulability(Q, axes=[1, 1, 0, 0, 0, 0])
    np.testing.assert_allclose(w, 0.9 * 0.6 * np.abs(np.sin(Q[:, 1])), rtol=1e-12)
    assert isinstance(arm.manipulability(Q[0], axes=[1, 1, 0, 0, 0, 0]), float)
    assert arm.manipulability(Q[0], kind="asada") == 0.0
    with pytest.raises(ValueError, match="kind"):
        arm.manipulability(Q[0], kind="klein")
    with pytest.raises(ValueError, match="axes"):
        arm.manipulability(Q[0], axes="both")


def _toolbox():
    pytest.importorskip("roboticstoolbox")
    import test_toolbox as tt  # its DH models without friction, sampling and tolerances

    return tt


@pytest.mark.parametrize("name", ["puma560", "stanford", "panda"])
def test_against_the_toolbox(name):
    tt = _toolbox()
    tb = tt.toolbox_robot(name)
    ours = getattr(models, tt.ROBOTS[name][0])()
    q, _, _ = tt.samples(tb, seed=11, n=10)
    for k in range(len(q)):
        # The Toolbox's measures given its jacob0 (which test_toolbox checks against ours);
        # without J= its DH robots evaluate the Jacobian of their ETS form instead.
        J = tb.jacob0(q[k])
        for axes in ("all", "trans", "rot"):
            tt.assert_close(
                ours.manipulability(q[k], axes=axes),
                tb.manipulability(q[k], J=J, method="yoshikawa", axes=axes),
                what=f"{name} yoshikawa {axes} {k}",
            )
        if tb.n != 6:
            continue  # the Toolbox's inertia_x and Asada measure use J⁺ᵀHJ⁺, not (JH⁻¹Jᵀ)⁻¹
        Ji = np.linalg.inv(tb.jacob0(q[k]))
        lam, _, _ = ours.task_space_dynamics(q[k], np.zeros(tb.n), damping=0.0)
        tt.assert_close(lam, tb.inertia_x(q[k], Ji=Ji), rtol=1e-8, what=f"{name} inertia_x {k}")
        for axes in ("all", "trans", "rot"):
            tt.assert_close(
                ours.manipulability(q[k], kind="asada", axes=axes),
                tb.manipulability(q[k], J=J, method="asada", axes=axes),
                rtol=1e-8,
                what=f"{name} asada {axes} {k}",
            )
