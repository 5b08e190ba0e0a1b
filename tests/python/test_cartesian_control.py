"""trajectory.CartesianTrajectory and control.OperationalSpace: the line's endpoints, slerp
path and derivatives, and the controller tracking it on the Panda in simulation."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

import robodyn
from robodyn import control, models, trajectory


def _rot(axis, angle):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def _pose(R, p):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def _angle(R):
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return np.arctan2(0.5 * np.linalg.norm(v), 0.5 * (np.trace(R) - 1))


def _quaternion(R):
    """Unit quaternion (w, x, y, z) of a rotation matrix, w ≥ 0."""
    w = np.sqrt(max(0.0, 1 + np.trace(R))) / 2
    x = np.copysign(np.sqrt(max(0.0, 1 + R[0, 0] - R[1, 1] - R[2, 2])) / 2, R[2, 1] - R[1, 2])
    y = np.copysign(np.sqrt(max(0.0, 1 - R[0, 0] + R[1, 1] - R[2, 2])) / 2, R[0, 2] - R[2, 0])
    z = np.copysign(np.sqrt(max(0.0, 1 - R[0, 0] - R[1, 1] + R[2, 2])) / 2, R[1, 0] - R[0, 1])
    return np.array([w, x, y, z])


A = _pose(_rot([1, 0, 0], 2.5), [0.4, -0.1, 0.5])
B = _pose(_rot([0.2, 1, -0.4], 1.3) @ _rot([1, 0, 0], 2.5), [0.3, 0.2, 0.6])


def test_endpoints_and_rest_at_both_ends():
    line = trajectory.CartesianTrajectory(A, B, 1.5)
    np.testing.assert_allclose(line.start, A, atol=1e-15)
    np.testing.assert_allclose(line.end, B, atol=1e-15)
    assert line.duration == 1.5
    for t, T in [(-0.5, A), (0.0, A), (1.5, B), (4.0, B)]:
        pose, v, a = line.sample(t)
        np.testing.assert_allclose(pose, T, atol=1e-14)
        np.testing.assert_array_equal(v, np.zeros(6))
        np.testing.assert_array_equal(a, np.zeros(6))


def test_the_orientation_follows_the_quaternion_slerp():
    line = trajectory.CartesianTrajectory(A, B, 1.5)
    q0, q1 = _quaternion(A[:3, :3]), _quaternion(B[:3, :3])
    if q0 @ q1 < 0:
        q1 = -q1
    theta = np.arccos(np.clip(q0 @ q1, -1, 1))
    t = np.linspace(0.05, 1.45, 15)
    poses, _, _ = line.sample(t)
    assert poses.shape == (15, 4, 4)
    for k, tk in enumerate(t):
        tau = tk / 1.5
        s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
        slerp = (np.sin((1 - s) * theta) * q0 + np.sin(s * theta) * q1) / np.sin(theta)
        q = _quaternion(poses[k, :3, :3])
        assert abs(np.linalg.norm(q) - 1) < 1e-14
        assert min(np.abs(q - slerp).max(), np.abs(q + slerp).max()) < 1e-12
        np.testing.assert_allclose(poses[k, :3, 3], A[:3, 3] + s * (B[:3, 3] - A[:3, 3]), atol=1e-15)


def test_twists_and_accelerations_are_finite_differences_of_the_path():
    line = trajectory.CartesianTrajectory(A, B, 1.5)
    h = 1e-6
    for t in np.linspace(0.1, 1.4, 9):
        T, v, a = line.sample(t)
        Tp, vp, _ = line.sample(t + h)
        Tm, vm, _ = line.sample(t - h)
        W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T[:3, :3].T
        fd = np.concatenate([(Tp[:3, 3] - Tm[:3, 3]) / (2 * h), [W[2, 1], W[0, 2], W[1, 0]]])
        np.testing.assert_allclose(v, fd, atol=1e-8)
        np.testing.assert_allclose(a, (vp - vm) / (2 * h), atol=1e-6)


def test_bad_lines_are_refused():
    with pytest.raises(ValueError, match="duration"):
        trajectory.CartesianTrajectory(A, B, 0.0)
    with pytest.raises(ValueError, match="end"):
        trajectory.CartesianTrajectory(A, 2 * B, 1.0)
    with pytest.raises(ValueError, match="start"):
        trajectory.CartesianTrajectory(np.eye(3), B, 1.0)
    with pytest.raises(ValueError, match="t"):
        trajectory.CartesianTrajectory(A, B, 1.0).sample(np.nan)


Q0 = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])


def _panda_line(robot):
    start = robot.forward_kinematics(Q0)
    end = start.copy()
    end[:3, :3] = start[:3, :3] @ _rot([1, 0, 0], 0.4)
    end[:3, 3] += [0.1, -0.15, -0.1]
    return trajectory.CartesianTrajectory(start, end, 2.0)


def test_operational_space_control_tracks_a_line_on_the_panda():
    robot = models.panda()
    line = _panda_line(robot)
    osc = control.OperationalSpace(robot, line, kp=400.0, kd=40.0, q_null=Q0, kp_null=25.0, kd_null=10.0)
    res = robot.simulate(Q0, np.zeros(7), 2.5, dt=1e-3, torque=osc, method="rk4")
    T = robot.forward_kinematics(res.q)
    Td, _, _ = line.sample(res.t)
    err_p = np.linalg.norm(T[:, :3, 3] - Td[:, :3, 3], axis=1)
    err_r = [_angle(Td[k, :3, :3] @ T[k, :3, :3].T) for k in range(len(res.t))]
    assert err_p.max() < 1e-6, err_p.max()
    assert max(err_r) < 1e-6
    np.testing.assert_allclose(T[-1], line.end, atol=1e-6)


def test_the_controller_torque_matches_the_simulated_one_and_pickles():
    robot = models.panda()
    osc = control.OperationalSpace(robot, _panda_line(robot), kp=[100, 100, 100, 50, 50, 50], kd=20.0)
    qd = np.full(7, 0.1)
    tau = osc.torque(0.5, Q0, qd)
    assert tau.shape == (7,)
    for clone in (pickle.loads(pickle.dumps(osc)), copy.deepcopy(osc)):
        np.testing.assert_array_equal(clone.torque(0.5, Q0, qd), tau)
    line = pickle.loads(pickle.dumps(_panda_line(robot)))
    np.testing.assert_array_equal(line.sample(0.3)[0], _panda_line(robot).sample(0.3)[0])


def test_bad_controller_arguments_are_refused():
    robot = models.panda()
    line = _panda_line(robot)
    with pytest.raises(ValueError, match="kp"):
        control.OperationalSpace(robot, line, kp=[1, 2], kd=1.0)
    with pytest.raises(ValueError, match="q_null"):
        control.OperationalSpace(robot, line, kp=1.0, kd=1.0, q_null=np.zeros(3))
    with pytest.raises(ValueError, match="link"):
        control.OperationalSpace(robot, line, kp=1.0, kd=1.0, link="nope")
    with pytest.raises(TypeError):
        control.OperationalSpace(robot, np.eye(4), kp=1.0, kd=1.0)
    assert isinstance(robodyn.trajectory.CartesianTrajectory(A, B, 1.0), robodyn.trajectory.CartesianTrajectory)


def test_negative_gains_are_refused_by_every_controller():
    robot = models.panda()
    line = _panda_line(robot)
    joint_traj = trajectory.quintic(np.zeros(7), np.full(7, 0.1), 1.0)
    made = {
        "OperationalSpace": lambda **g: control.OperationalSpace(robot, line, **{"kp": 1.0, "kd": 1.0, **g}),
        "ComputedTorque": lambda **g: control.ComputedTorque(robot, joint_traj, **{"kp": 1.0, "kd": 1.0, **g}),
        "PDGravity": lambda **g: control.PDGravity(robot, np.zeros(7), **{"kp": 1.0, "kd": 1.0, **g}),
    }
    for name, make in made.items():
        with pytest.raises(ValueError, match=r"kp: expected gains ≥ 0.*got -1 at index 0"):
            make(kp=-1.0)
        with pytest.raises(ValueError, match=r"kd: expected gains ≥ 0.*got -0.5 at index 2"):
            make(kd=[1.0, 1.0, -0.5] + [1.0] * (4 if name != "OperationalSpace" else 3))
        make(kp=0.0, kd=0.0)  # zero gains: an open loop, allowed
    with pytest.raises(ValueError, match="kp_null"):
        made["OperationalSpace"](kp_null=-2.0)
