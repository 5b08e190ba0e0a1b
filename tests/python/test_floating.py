"""Floating-base robots against Pinocchio's free-flyer models, and the identities of
floating-base dynamics.

Every URDF of example-robot-data that Pinocchio loads with ``JointModelFreeFlyer()`` is
loaded by robodyn with ``floating_base=True`` and compared at random configurations with
random base orientations, to 1e-9 relative: RNEA, CRBA, forward dynamics, gravity, the link
poses and frame Jacobians (``LOCAL_WORLD_ALIGNED`` and ``LOCAL``), the centre of mass and
its Jacobian, A_g and h_g, ``integrate`` and ``difference``. The coordinates follow
Pinocchio's: q = [x y z qx qy qz qw, joints], v = [v; ω (base frame), joints]; the tree's
joints are mapped by name (Pinocchio's URDF parser orders siblings by name) and a
continuous joint, one angle in robodyn, is (cos θ, sin θ) in Pinocchio.
"""

from __future__ import annotations

import glob
import math
import os
import pickle
import warnings
import xml.etree.ElementTree as ET
import zlib

import numpy as np
import pytest

import robodyn
import robot_data
from robodyn import FloatingRobot, Robot, models

pin = pytest.importorskip("pinocchio")

RTOL = 1e-9
ROBOTS_DIR = robot_data.robots_dir()


def assert_close(actual, expected, what, rtol=RTOL, floor=1e-300):
    """|actual − expected| ≤ rtol·(max|expected| + |expected|), max|expected| at least `floor`
    (the scale of the quantity where this one vanishes)."""
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    assert actual.shape == expected.shape, f"{what}: shape {actual.shape}, expected {expected.shape}"
    scale = max(float(np.max(np.abs(expected), initial=0.0)), floor)
    err = np.abs(actual - expected)
    bad = err > rtol * scale + rtol * np.abs(expected)
    assert not np.any(bad) and np.all(np.isfinite(actual)), (
        f"{what}: {int(bad.sum())} of {err.size} entries differ, worst |diff| {err.max():.3e} "
        f"at scale {scale:.3e}\ngot\n{actual}\nexpected\n{expected}"
    )


def _urdf_files():
    if ROBOTS_DIR is None:
        return []
    return sorted(os.path.relpath(p, ROBOTS_DIR) for p in glob.glob(os.path.join(ROBOTS_DIR, "**", "*.urdf"), recursive=True))


URDFS = _urdf_files()


class FreeFlyerRef:
    """Pinocchio's free-flyer model, seen in robodyn's coordinates."""

    def __init__(self, model, joint_names):
        self.model, self.data = model, model.createData()
        m = model
        assert m.names[1] == "root_joint" and m.nqs[1] == 7 and m.nvs[1] == 6
        iq, nq, iv = [], [], []
        for name in joint_names[1:]:
            jid = m.getJointId(name)
            assert jid < m.njoints and m.nvs[jid] == 1, f"{name}: not a one-DoF joint of Pinocchio's model"
            iq.append(m.idx_qs[jid])
            nq.append(m.nqs[jid])
            iv.append(m.idx_vs[jid])
        self.iq, self.nq = np.array(iq, dtype=int), np.array(nq, dtype=int)
        self.iv = np.concatenate([np.arange(6), np.array(iv, dtype=int)])
        # the regressor's columns: ten per body, the root_joint's first
        jids = [m.getJointId(name) for name in joint_names[1:]]
        self.ip = np.concatenate([np.arange(10)] + [10 * (j - 1) + np.arange(10) for j in jids])
        assert sorted(self.iv) == list(range(m.nv))
        self.continuous = self.nq == 2

    def q(self, x):
        x = np.asarray(x, float)
        q = np.zeros(self.model.nq)
        q[:7] = x[:7]
        t = x[7:]
        one = ~self.continuous
        q[self.iq[one]] = t[one]
        q[self.iq[self.continuous]] = np.cos(t[self.continuous])
        q[self.iq[self.continuous] + 1] = np.sin(t[self.continuous])
        return q

    def v(self, x):
        v = np.empty(self.model.nv)
        v[self.iv] = x
        return v

    def back(self, y):
        return np.asarray(y)[..., self.iv]

    def mat(self, M):
        M = np.asarray(M)
        return M[np.ix_(self.iv, self.iv)]


def sample_states(robot: FloatingRobot, seed: int, count: int = 4):
    """Configurations with random base poses, joints within their limits (or in [-π, π]);
    normal velocities, accelerations and forces."""
    rng = np.random.default_rng(seed)
    nq, nv = robot.nq, robot.nv
    lo, hi = robot.fixed_base.qlim
    usable = (np.abs(lo) < 1e3) & (np.abs(hi) < 1e3) & (lo < hi)  # iris: ±1e16
    lo, hi = np.where(usable, lo, -math.pi), np.where(usable, hi, math.pi)
    Q = np.empty((count, nq))
    for k in range(count):
        quat = rng.standard_normal(4)
        Q[k, :3] = rng.uniform(-1, 1, 3)
        Q[k, 3:7] = quat / np.linalg.norm(quat)
        Q[k, 7:] = rng.uniform(lo, hi)
    return Q, rng.standard_normal((count, nv)), rng.standard_normal((count, nv)), rng.standard_normal((count, nv))


def load_pair(rel):
    path = os.path.join(ROBOTS_DIR, rel)
    try:
        model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    except Exception as e:  # not a URDF Pinocchio loads
        pytest.skip(f"Pinocchio does not load {rel}: {e}")
    if any(model.nvs[j] != 1 for j in range(2, model.njoints)):
        pytest.skip(f"{rel}: joints of more than one degree of freedom inside the tree")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", robodyn.PhysicalConsistencyWarning)
        robot = Robot.from_urdf(path, floating_base=True)
    return robot, FreeFlyerRef(model, robot.joint_names)


@pytest.mark.skipif(not URDFS, reason="example-robot-data's URDFs not found")
@pytest.mark.parametrize("rel", URDFS)
def test_floating_base_agrees_with_pinocchio_free_flyer(rel):
    robot, ref = load_pair(rel)
    m, d = ref.model, ref.data
    assert isinstance(robot, FloatingRobot)
    assert robot.nq == m.nq - int(ref.continuous.sum()) and robot.nv == m.nv
    assert robot.joint_names[0] == "root_joint"
    Q, V, A, TAU = sample_states(robot, zlib.crc32(rel.encode()))
    links = robot.link_names
    frames = {link: m.getFrameId(link, pin.FrameType.BODY) for link in links}
    frames = {k: f for k, f in frames.items() if f < m.nframes}
    for q, v, a, tau in zip(Q, V, A, TAU):
        qp, vp, ap, taup = ref.q(q), ref.v(v), ref.v(a), ref.v(tau)
        assert_close(robot.inverse_dynamics(q, v, a), ref.back(pin.rnea(m, d, qp, vp, ap)), f"{rel} rnea")
        M = np.array(pin.crba(m, d, qp))
        M = np.triu(M) + np.triu(M, 1).T
        assert_close(robot.mass_matrix(q), ref.mat(M), f"{rel} crba")
        assert_close(robot.gravity_torques(q), ref.back(pin.computeGeneralizedGravity(m, d, qp)), f"{rel} gravity")
        assert_close(robot.bias_torques(q, v), ref.back(pin.nonLinearEffects(m, d, qp, vp)), f"{rel} bias")
        C = pin.computeCoriolisMatrix(m, d, qp, vp)
        assert_close(robot.coriolis_matrix(q, v), ref.mat(C), f"{rel} coriolis", floor=float(np.abs(M).max() * np.abs(v).max()))
        H = robot.mass_matrix(q)
        conditioned = np.linalg.eigvalsh(H)[0] > 1e-9 * np.abs(H).max()
        try:
            qdd = robot.forward_dynamics(q, v, tau)
        except ValueError as e:  # bodies without mass or inertia (romeo's): refused, not garbage
            assert not conditioned and "mass matrix" in str(e)
        else:
            if conditioned:
                assert_close(qdd, ref.back(pin.aba(m, d, qp, vp, taup)), f"{rel} aba", rtol=1e-8)
            else:  # nearly singular (icub's light links): the equations of motion hold
                assert_close(H @ qdd, tau - robot.bias_torques(q, v), f"{rel} H qdd = tau - b", rtol=1e-6)
        pin.framesForwardKinematics(m, d, qp)
        poses = robot.link_poses(q)
        for i, link in enumerate(links):
            if link in frames:
                assert_close(poses[i], d.oMf[frames[link]].homogeneous, f"{rel} pose of {link}")
        for link in list(frames)[:: max(1, len(frames) // 6)]:
            for frame, rf in (("world", pin.LOCAL_WORLD_ALIGNED), ("local", pin.LOCAL)):
                J = pin.computeFrameJacobian(m, d, qp, frames[link], rf)
                assert_close(robot.jacobian(q, frame=frame, link=link), ref.back(J), f"{rel} {frame} Jacobian of {link}")
                pin.computeJointJacobiansTimeVariation(m, d, qp, vp)
                Jd = pin.getFrameJacobianTimeVariation(m, d, frames[link], rf)
                # J̇ vanishes for the root link in its own axes: the scale is |ω|·|J|
                floor = float(np.abs(v).max() * np.abs(J).max())
                assert_close(robot.jacobian_dot(q, v, frame=frame, link=link), ref.back(Jd), f"{rel} {frame} J̇ of {link}", floor=floor)
            pin.forwardKinematics(m, d, qp, vp, ap)
            acc = pin.getFrameClassicalAcceleration(m, d, frames[link], pin.LOCAL_WORLD_ALIGNED)
            assert_close(robot.tool_acceleration(q, v, a, link=link), acc.vector, f"{rel} acceleration of {link}")
        assert_close(robot.center_of_mass(q), pin.centerOfMass(m, d, qp), f"{rel} com")
        assert_close(robot.com_jacobian(q), ref.back(pin.jacobianCenterOfMass(m, d, qp)), f"{rel} com Jacobian")
        ag = np.array(pin.ccrba(m, d, qp, vp))
        assert_close(robot.centroidal_momentum_matrix(q), ref.back(ag), f"{rel} A_g")
        hg = pin.computeCentroidalMomentum(m, d, qp, vp)
        assert_close(robot.centroidal_momentum(q, v), np.r_[hg.linear, hg.angular], f"{rel} h_g")
        dag = np.array(pin.dccrba(m, d, qp, vp))
        floor = float(np.abs(ag).max() * np.abs(v).max())
        assert_close(robot.centroidal_momentum_matrix_dot(q, v), ref.back(dag), f"{rel} Ȧ_g", floor=floor)
        # integrate and difference on the base and the joints (continuous joints compared
        # where Pinocchio's wrapped difference equals robodyn's plain one: small steps)
        step = 0.3 * v
        q1 = robot.integrate(q, step)
        assert_close(ref.q(q1), pin.integrate(m, qp, ref.v(step)), f"{rel} integrate")
        assert_close(robot.difference(q, q1), step, f"{rel} difference of integrate", rtol=1e-8)
        assert_close(robot.difference(q, q1), ref.back(pin.difference(m, qp, ref.q(q1))), f"{rel} difference", rtol=1e-8)
    # batches give each row's answer
    assert_close(robot.inverse_dynamics(Q, V, A), np.array([robot.inverse_dynamics(*s) for s in zip(Q, V, A)]), f"{rel} batch")
    assert_close(robot.mass_matrix(Q), np.array([robot.mass_matrix(q) for q in Q]), f"{rel} batch crba")
    # the functions of q alone run four states per kernel call: each row its state's, bitwise
    for f in (robot.gravity_torques, robot.center_of_mass, robot.com_jacobian, robot.centroidal_momentum_matrix):
        np.testing.assert_array_equal(f(Q), np.array([f(q) for q in Q]), f"{rel} batch {f.__name__}")


@pytest.mark.skipif(not URDFS, reason="example-robot-data's URDFs not found")
@pytest.mark.parametrize("rel", URDFS)
def test_floating_regressor_agrees_with_pinocchio(rel):
    """Y against ``computeJointTorqueRegressor`` with the free flyer, π against the bodies'
    ``dynamicParameters``, Y π against the inverse dynamics; a batch row by row."""
    robot, ref = load_pair(rel)
    m, d = ref.model, ref.data
    pi = robot.inertial_parameters()
    ref_pi = np.concatenate([m.inertias[j].toDynamicParameters() for j in range(1, m.njoints)])
    assert_close(pi, ref_pi[ref.ip], f"{rel} parameters")
    Q, V, A, _ = sample_states(robot, zlib.crc32(rel.encode()) + 2, count=2)
    for q, v, a in zip(Q, V, A):
        Y = robot.regressor(q, v, a)
        ref_y = pin.computeJointTorqueRegressor(m, d, ref.q(q), ref.v(v), ref.v(a))
        assert_close(Y, np.asarray(ref_y)[np.ix_(ref.iv, ref.ip)], f"{rel} regressor")
        assert_close(Y @ pi, robot.inverse_dynamics(q, v, a), f"{rel} Y pi", rtol=1e-8)
    assert_close(robot.regressor(Q, V, A), np.array([robot.regressor(*s) for s in zip(Q, V, A)]), f"{rel} batch")
    assert robot.regressor_stack(Q, V, A).shape == (2 * robot.nv, pi.size)


def test_floating_parameters_round_trip_and_refusals():
    robot = FloatingRobot(models.panda())
    pi = robot.inertial_parameters(friction=True, motor_inertia=True)
    assert pi.size == 10 * (robot.n + 1) + 3 * robot.n
    assert robot.with_inertial_parameters(pi, friction=True, motor_inertia=True) == robot
    heavier = pi.copy()
    heavier[0] *= 2.0  # the base twice as heavy, its first moment and inertia kept
    other = robot.with_inertial_parameters(heavier, friction=True, motor_inertia=True)
    assert other.total_mass == pytest.approx(robot.total_mass + pi[0])
    q, v, a = robot.neutral(), np.full(robot.nv, 0.2), np.full(robot.nv, -0.1)
    Y = robot.regressor(q, v, a, friction=True, motor_inertia=True)
    friction = -np.r_[np.zeros(6), other.fixed_base.friction_torques(v[6:])]  # B q̇ + Fc sign q̇
    assert_close(Y @ heavier, other.inverse_dynamics(q, v, a) + friction, "Y π of the heavier robot")
    assert pickle.loads(pickle.dumps(other)) == other
    with pytest.raises(ValueError, match="pi"):
        robot.with_inertial_parameters(pi[:-1], friction=True, motor_inertia=True)
    bad = heavier.copy()
    bad[0] = -1.0
    with pytest.raises(ValueError, match="mass"):
        robot.with_inertial_parameters(bad, friction=True, motor_inertia=True)
    with pytest.raises(ValueError, match="a"):
        robot.regressor(q, v, a[:3])


@pytest.mark.skipif(not URDFS, reason="example-robot-data's URDFs not found")
@pytest.mark.parametrize("rel", URDFS)
def test_floating_derivatives_agree_with_pinocchio(rel):
    """∂τ/∂q, ∂τ/∂v (q in the tangent space) against ``computeRNEADerivatives``, and
    ∂v̇/∂q, ∂v̇/∂v, H⁻¹ against ``computeABADerivatives`` where H is well conditioned."""
    robot, ref = load_pair(rel)
    m, d = ref.model, ref.data
    Q, V, A, TAU = sample_states(robot, zlib.crc32(rel.encode()) + 1, count=2)
    for q, v, a, tau in zip(Q, V, A, TAU):
        qp, vp, ap, taup = ref.q(q), ref.v(v), ref.v(a), ref.v(tau)
        dq, dv = robot.inverse_dynamics_derivatives(q, v, a)
        rq, rv, _ = pin.computeRNEADerivatives(m, d, qp, vp, ap)
        assert_close(dq, ref.mat(rq), f"{rel} dtau_dq")
        assert_close(dv, ref.mat(rv), f"{rel} dtau_dv")
        H = robot.mass_matrix(q)
        if np.linalg.eigvalsh(H)[0] > 1e-6 * np.abs(H).max():
            fq, fv, minv = robot.forward_dynamics_derivatives(q, v, tau)
            pq, pv, pm = pin.computeABADerivatives(m, d, qp, vp, taup)
            pm = np.triu(pm) + np.triu(pm, 1).T
            assert_close(fq, ref.mat(pq), f"{rel} dqdd_dq", rtol=1e-7)
            assert_close(fv, ref.mat(pv), f"{rel} dqdd_dv", rtol=1e-7)
            assert_close(minv, ref.mat(pm), f"{rel} minv", rtol=1e-7)
            assert_close(robot.mass_matrix_inverse(q), ref.mat(pm), f"{rel} mass_matrix_inverse", rtol=1e-7)
    # a batch gives each row's matrices
    batch = robot.inverse_dynamics_derivatives(Q, V, A)
    for k, state in enumerate(zip(Q, V, A)):
        for got, one in zip(batch, robot.inverse_dynamics_derivatives(*state)):
            assert np.array_equal(got[k], one)


# --------------------------------------------------------------------------------------
# identities on floating trees built here


def floating(robot: Robot) -> FloatingRobot:
    return FloatingRobot(robot)


# Trees with a massive root body (a massless base on a revolute joint would have a
# singular mass matrix: the base could turn against the first body at no cost).
TREES = {
    "solo12": "solo_description/robots/solo12.urdf",
    "anymal_c": "anymal_c_simple_description/urdf/anymal.urdf",
    "talos": "talos_data/robots/talos_reduced.urdf",
}


def tree(name):
    if ROBOTS_DIR is None:
        pytest.skip("example-robot-data's URDFs not found")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", robodyn.PhysicalConsistencyWarning)  # anymal's cameras
        return Robot.from_urdf(os.path.join(ROBOTS_DIR, TREES[name]), floating_base=True)


@pytest.mark.parametrize("name", list(TREES))
def test_crba_columns_are_rnea_at_unit_accelerations(name):
    r = tree(name)
    Q, V, _, _ = sample_states(r, 1)
    for q in Q:
        H = r.mass_matrix(q)
        g = r.gravity_torques(q)
        cols = np.array([r.inverse_dynamics(q, np.zeros(r.nv), e) - g for e in np.eye(r.nv)]).T
        assert_close(H, cols, f"{name} H")
        assert_close(H, H.T, f"{name} symmetry", rtol=0)
        assert np.all(np.linalg.eigvalsh(H) > 0)


@pytest.mark.parametrize("name", list(TREES))
def test_forward_dynamics_inverts_inverse_dynamics_and_energy_is_half_vHv(name):
    r = tree(name)
    Q, V, A, _ = sample_states(r, 2)
    for q, v, a in zip(Q, V, A):
        tau = r.inverse_dynamics(q, v, a)
        assert_close(r.forward_dynamics(q, v, tau), a, f"{name} FD(ID)", rtol=1e-8)
        assert math.isclose(r.kinetic_energy(q, v), 0.5 * v @ r.mass_matrix(q) @ v, rel_tol=1e-12)


def _rk4(r, q, v, dt, steps):
    """The unactuated robot integrated on its configuration space (RK4 in the tangent)."""
    zero = np.zeros(r.nv)
    for _ in range(steps):
        k1v = r.forward_dynamics(q, v, zero)
        k1q = v
        q2 = r.integrate(q, k1q, dt / 2)
        v2 = v + dt / 2 * k1v
        k2v, k2q = r.forward_dynamics(q2, v2, zero), v2
        q3 = r.integrate(q, k2q, dt / 2)
        v3 = v + dt / 2 * k2v
        k3v, k3q = r.forward_dynamics(q3, v3, zero), v3
        q4 = r.integrate(q, k3q, dt)
        v4 = v + dt * k3v
        k4v, k4q = r.forward_dynamics(q4, v4, zero), v4
        q = r.integrate(q, (k1q + 2 * k2q + 2 * k3q + k4q) / 6, dt)
        v = v + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    return q, v


def test_a_free_floating_robot_in_zero_gravity_conserves_momentum_and_energy():
    r = tree("solo12").with_gravity([0, 0, 0])
    q = r.random_configuration(seed=5)
    v = np.random.default_rng(5).standard_normal(r.nv)
    # A world-frame momentum: the linear part conserved with any gravity-free motion, the
    # angular part about the (moving) centre of mass too.
    h0, e0 = r.centroidal_momentum(q, v), r.kinetic_energy(q, v)
    q1, v1 = _rk4(r, q, v, 1e-3, 300)
    assert_close(r.centroidal_momentum(q1, v1), h0, "momentum", rtol=1e-7)
    assert math.isclose(r.kinetic_energy(q1, v1), e0, rel_tol=1e-7)
    assert abs(np.linalg.norm(q1[3:7]) - 1) < 1e-12


def test_dopri5_steps_agree_with_rk4_and_conserve_momentum_and_energy():
    r = tree("solo12").with_gravity([0, 0, 0])
    q = r.random_configuration(seed=5)
    v = np.random.default_rng(5).standard_normal(r.nv)
    h0, e0 = r.centroidal_momentum(q, v), r.kinetic_energy(q, v)
    fine = r.simulate(q, v, 0.3, dt=1e-3, method="rk4")
    adaptive = r.simulate(q, v, 0.3, dt=0.05, method="dopri5", rtol=1e-11, atol=1e-12)
    assert adaptive.q.shape == (7, r.nq)
    assert_close(adaptive.q[-1], fine.q[-1], "dopri5 q", rtol=1e-7)
    assert_close(adaptive.v[-1], fine.v[-1], "dopri5 v", rtol=1e-7)
    q1, v1 = adaptive.q[-1], adaptive.v[-1]
    assert_close(r.centroidal_momentum(q1, v1), h0, "momentum", rtol=1e-9)
    assert math.isclose(r.kinetic_energy(q1, v1), e0, rel_tol=1e-9)
    # looser tolerances, fewer steps, a larger error
    rough = r.simulate(q, v, 0.3, dt=0.05, method="dopri5", rtol=1e-4, atol=1e-6)
    assert np.abs(rough.v[-1] - fine.v[-1]).max() > np.abs(adaptive.v[-1] - fine.v[-1]).max()
    with pytest.raises(ValueError, match="rtol"):
        r.simulate(q, v, 0.1, method="dopri5", atol=0.0)


def test_in_free_fall_the_centre_of_mass_follows_a_parabola():
    r = tree("solo12")
    q = r.random_configuration(seed=6)
    v = np.random.default_rng(6).standard_normal(r.nv)
    c0 = r.center_of_mass(q)
    cd0 = r.com_jacobian(q) @ v
    t = 0.3
    q1, _ = _rk4(r, q, v, 5e-4, 600)
    expect = c0 + cd0 * t + 0.5 * np.array(r.gravity) * t * t
    assert_close(r.center_of_mass(q1), expect, "com", rtol=5e-7)  # RK4's error at dt = 0.5 ms


def test_configuration_space_operations():
    r = floating(models.puma560())
    q0 = r.random_configuration(seed=3)
    q1 = r.random_configuration(seed=4)
    assert np.array_equal(q0, r.random_configuration(seed=3))
    assert abs(np.linalg.norm(q0[3:7]) - 1) < 1e-15
    d = r.difference(q0, q1)
    assert np.abs(r.difference(q1, r.integrate(q0, d))).max() < 1e-9
    assert_close(r.interpolate(q0, q1, 0.0), q0, "interpolate at 0")
    mid = r.interpolate(q0, q1, 0.5)
    assert_close(r.difference(q0, mid), 0.5 * d, "half way", rtol=1e-8)
    assert_close(r.neutral(), np.r_[0, 0, 0, 0, 0, 0, 1, np.zeros(r.n)], "neutral", rtol=0)
    qn = q0.copy()
    qn[3:7] *= 3.0
    assert_close(r.normalize(qn), q0, "normalize")
    # batches
    Q = np.array([q0, q1])
    assert r.integrate(Q, np.zeros((2, r.nv))).shape == (2, r.nq)


def test_bad_input_names_the_argument():
    r = floating(models.puma560())
    q = r.neutral()
    bad = q.copy()
    bad[6] = 1.1
    with pytest.raises(ValueError, match=r"q: .*unit quaternion.*root_joint"):
        r.mass_matrix(bad)
    with pytest.raises(ValueError, match=r"q: expected shape \(13,\)"):
        r.mass_matrix(np.zeros(12))
    with pytest.raises(ValueError, match=r"v: expected shape \(12,\)"):
        r.inverse_dynamics(q, np.zeros(13), np.zeros(12))
    with pytest.raises(ValueError, match="frame"):
        r.jacobian(q, frame="base_link")
    nan = q.copy()
    nan[8] = np.nan
    with pytest.raises(ValueError, match="q"):
        r.gravity_torques(nan)


def test_pickle_and_equality():
    r = floating(models.puma560())
    s = pickle.loads(pickle.dumps(r))
    assert s == r and s is not r
    assert s != floating(models.stanford())
    q = r.random_configuration(seed=1)
    assert_close(s.mass_matrix(q), r.mass_matrix(q), "pickled H", rtol=0)
    assert repr(r).startswith("FloatingRobot(")


def test_simulate_conserves_momentum_and_energy_floating_in_zero_gravity():
    r = tree("solo12").with_gravity([0, 0, 0])
    q = r.random_configuration(seed=7)
    v = np.random.default_rng(7).standard_normal(r.nv)
    res = r.simulate(q, v, 0.3, dt=1e-3)
    assert res.q.shape == (301, r.nq) and res.v.shape == (301, r.nv) and res.forces.shape == (301, 0)
    h0, e0 = r.centroidal_momentum(q, v), r.kinetic_energy(q, v)
    assert_close(r.centroidal_momentum(res.q[-1], res.v[-1]), h0, "momentum", rtol=1e-7)
    assert math.isclose(r.kinetic_energy(res.q[-1], res.v[-1]), e0, rel_tol=1e-7)
    assert np.abs(np.linalg.norm(res.q[:, 3:7], axis=1) - 1).max() < 1e-12
    # the same steps as by hand (forward dynamics and integrate)
    q1, v1 = _rk4(r, q, v, 1e-3, 300)
    assert_close(res.q[-1], q1, "q", rtol=1e-12)
    assert_close(res.v[-1], v1, "v", rtol=1e-12)
    euler = r.simulate(q, v, 0.01, dt=1e-3, method="euler")
    assert euler.t.shape == (11,)


def test_simulate_with_contacts_holds_the_feet_while_the_body_sways():
    r = tree("solo12")
    feet = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]
    q = r.neutral()
    q[2] = 0.25
    q[7:] = np.tile([0.0, 0.8, -1.6], 4)
    P = [r.forward_kinematics(q, link=f) for f in feet]
    held = [robodyn.Contact(f, other_placement=p) for f, p in zip(feet, P)]

    def torque(t, q, v):
        hold, _, _ = r.inverse_dynamics_with_contacts(q, v, np.zeros(r.nv), held)
        hold[6:] += 0.3 * np.sin(2 * np.pi * t) * np.tile([1.0, 0.5, -0.5], 4) - 0.5 * v[6:]
        return hold

    res = r.simulate(q, np.zeros(r.nv), 1.0, dt=1e-3, torque=torque, contacts=held, baumgarte=(400, 40))
    drift = max(np.abs(r.forward_kinematics(qk, link=f)[:3, 3] - p[:3, 3]).max() for qk in res.q[::50] for f, p in zip(feet, P))
    assert drift < 1e-6
    assert np.abs(res.q[:, 7:] - q[7:]).max() > 1e-2
    assert res.forces.shape == (1001, 12)
    assert np.isclose(res.forces[0].reshape(4, 3)[:, 2].sum(), 9.81 * r.total_mass, rtol=1e-6)
    with pytest.raises(ValueError, match="baumgarte"):
        r.simulate(q, np.zeros(r.nv), 0.1, contacts=held, baumgarte=(-1, 0))
    with pytest.raises(ValueError, match="method"):
        r.simulate(q, np.zeros(r.nv), 0.1, method="leapfrog")
    with pytest.raises(ZeroDivisionError):
        r.simulate(q, np.zeros(r.nv), 0.1, torque=lambda t, q, v: 1 / 0)


# --------------------------------------------------------------------------------------
# linearize, H⁻¹, static torques, locked joints and the URDF of a floating robot


@pytest.mark.parametrize("name", ["solo12", "talos"])
def test_linearize_is_forward_dynamics_derivatives_and_the_euler_steps_limit(name):
    r = tree(name)
    nv = r.nv
    q, v, _, tau = (x[0] for x in sample_states(r, 5, count=1))
    A, B = r.linearize(q, v, tau)
    fq, fv, minv = r.forward_dynamics_derivatives(q, v, tau)
    np.testing.assert_array_equal(A[nv:, :nv], fq)
    np.testing.assert_array_equal(A[nv:, nv:], fv)
    np.testing.assert_array_equal(B[nv:], minv)
    np.testing.assert_array_equal(B[:nv], 0.0)
    assert_close(r.mass_matrix_inverse(q) @ r.mass_matrix(q), np.eye(nv), "H⁻¹H", rtol=1e-9)
    # H⁻¹ batched four states at a time: each row its state's, bitwise (five rows: one
    # group of four and one state alone)
    Q5 = sample_states(r, 9, count=5)[0]
    M5 = r.mass_matrix_inverse(Q5)
    assert M5.shape == (5, nv, nv)
    for k in range(5):
        np.testing.assert_array_equal(M5[k], r.mass_matrix_inverse(Q5[k]))
    # and so are the forward-dynamics derivatives (their last product summed in another
    # order than one call's)
    _, V5, _, T5 = sample_states(r, 9, count=5)
    FQ, FV, MI = r.forward_dynamics_derivatives(Q5, V5, T5)
    for k in range(5):
        fq, fv, mi = r.forward_dynamics_derivatives(Q5[k], V5[k], T5[k])
        assert_close(FQ[k], fq, f"∂v̇/∂q, row {k}", rtol=1e-11)
        assert_close(FV[k], fv, f"∂v̇/∂v, row {k}", rtol=1e-11)
        np.testing.assert_array_equal(MI[k], mi)
    # A_d(h) = 1 + hA + O(h²) for the Euler step: extrapolated from h and h/2
    h = 1e-4
    d = [(r.step_derivatives(q, v, tau, s, "euler")[0] - np.eye(2 * nv)) / s for s in (h, h / 2)]
    assert_close(2 * d[1] - d[0], A, "A from the Euler steps", rtol=1e-6)
    # a batch gives each row's
    Q, V, TAU = np.stack([q, q]), np.stack([v, 2 * v]), np.stack([tau, tau])
    AB = r.linearize(Q, V, TAU)
    np.testing.assert_array_equal(AB[0][1], r.linearize(q, 2 * v, tau)[0])


def test_static_torques_are_jt_f_and_hand_the_wrench_to_the_base():
    r = tree("solo12")
    q = r.random_configuration(seed=3)
    F = np.array([3.0, -2.0, 5.0, 0.4, -0.1, 0.2])
    tau = r.static_torques(q, F, link="FL_FOOT")
    np.testing.assert_allclose(tau, r.jacobian(q, link="FL_FOOT").T @ F, rtol=0, atol=1e-12)
    # The base rows: the wrench moved to the base origin, in the base frame (virtual work).
    Rb = r.link_poses(q)[0][:3, :3]
    p_foot = r.forward_kinematics(q, link="FL_FOOT")[:3, 3]
    f, m = F[:3], F[3:] + np.cross(p_foot - q[:3], F[:3])
    np.testing.assert_allclose(tau[:6], np.concatenate([Rb.T @ f, Rb.T @ m]), rtol=0, atol=1e-12)
    batch = r.static_torques(np.stack([q, q]), np.stack([F, 2 * F]), link="FL_FOOT")
    np.testing.assert_allclose(batch[1], 2 * tau, rtol=1e-15, atol=1e-15)
    with pytest.raises(ValueError, match="wrench"):
        r.static_torques(q, np.full(6, np.nan), link="FL_FOOT")


def test_locked_joints_and_the_urdf_keep_the_dynamics():
    r = tree("solo12")
    values = {"FL_KFE": 0.7, "HR_HFE": -0.4}
    locked = r.lock_joints(list(values), values)
    assert isinstance(locked, FloatingRobot) and locked.nv == r.nv - 2
    free = [n for n in r.joint_names[1:] if n not in values]
    assert locked.joint_names == ["root_joint"] + free
    q = locked.random_configuration(seed=4)
    mine = dict(zip(free, q[7:]))
    full = np.concatenate([q[:7], [mine.get(n, values.get(n)) for n in r.joint_names[1:]]])
    keep = list(range(6)) + [6 + k for k, n in enumerate(r.joint_names[1:]) if n not in values]
    assert_close(locked.mass_matrix(q), r.mass_matrix(full)[np.ix_(keep, keep)], "H of the locked robot")
    v = np.random.default_rng(2).normal(size=locked.nv)
    vf = np.zeros(r.nv)
    vf[keep] = v
    assert_close(locked.bias_torques(q, v), r.bias_torques(full, vf)[keep], "bias of the locked robot")
    with pytest.raises(ValueError, match="root_joint"):
        r.lock_joints("root_joint")
    back = Robot.from_urdf_string(r.to_urdf(), floating_base=True)
    assert isinstance(back, FloatingRobot) and back.joint_names == r.joint_names
    q = r.random_configuration(seed=5)
    v, a = np.ones(r.nv), np.linspace(-1, 1, r.nv)
    assert_close(back.mass_matrix(q), r.mass_matrix(q), "H after to_urdf")
    assert_close(back.inverse_dynamics(q, v, a), r.inverse_dynamics(q, v, a), "ID after to_urdf")


def test_floating_task_space_dynamics_give_the_wrench_of_the_acceleration():
    robot = FloatingRobot(models.puma560())
    rng = np.random.default_rng(5)
    Q = np.stack([robot.random_configuration(seed=s) for s in range(3)])
    V = rng.standard_normal((3, robot.nv))
    F = rng.standard_normal(6)
    for q, v in zip(Q, V):
        lam, mu, p = robot.task_space_dynamics(q, v)
        J = robot.jacobian(q, frame="world")
        a = robot.forward_dynamics(q, v, J.T @ F)
        xdd = robot.tool_acceleration(q, v, a)
        assert_close(lam @ xdd + mu + p, F, "F = Λẍ + μ + p", rtol=1e-8)
        lp, mp, pp = robot.task_space_dynamics(q, v, mask=[1, 1, 1, 0, 0, 0])
        assert lp.shape == (3, 3) and mp.shape == (3,) and pp.shape == (3,)
    batch = robot.task_space_dynamics(Q, V, link=robot.link_names[-1])
    for k in range(3):
        one = robot.task_space_dynamics(Q[k], V[k], link=robot.link_names[-1])
        for x, y in zip(batch, one):
            assert_close(x[k], y, "batch row")
    with pytest.raises(ValueError, match="damping"):
        robot.task_space_dynamics(Q[0], V[0], damping=-1.0)
    with pytest.raises(ValueError, match="link"):
        robot.task_space_dynamics(Q[0], V[0], link="nowhere")
    with pytest.raises(ValueError, match="v"):
        robot.task_space_dynamics(Q[0], V[0, :4])


@pytest.mark.skipif(not URDFS, reason="example-robot-data's URDFs not found")
def test_a_urdf_floating_joint_from_the_world_loads_as_the_free_joint():
    path = os.path.join(ROBOTS_DIR, "solo_description/robots/solo12.urdf")
    text = open(path).read()
    root = ET.fromstring(text).find("link").get("name")
    world = (
        '<link name="world"/><joint name="free" type="floating">'
        f'<parent link="world"/><child link="{root}"/></joint>'
    )
    at = text.index("<link")
    xml = text[:at] + world + text[at:]
    robot = Robot.from_urdf_string(xml, floating_base=True)
    assert robot == Robot.from_urdf(path, floating_base=True)
    assert "world" not in robot.link_names
    # Pinocchio reads the floating joint as its free flyer.
    m = pin.buildModelFromXML(xml)
    assert m.names[1] == "free" and m.nq == robot.nq and m.nvs[1] == 6
    assert list(m.names[2:]) == robot.joint_names[1:]  # the tree in the same order
    d = m.createData()
    q = robot.random_configuration(seed=2)
    v, a = np.random.default_rng(2).standard_normal((2, robot.nv))
    H = np.array(pin.crba(m, d, q))
    assert_close(robot.mass_matrix(q), np.triu(H) + np.triu(H, 1).T, "H")
    assert_close(robot.inverse_dynamics(q, v, a), pin.rnea(m, d, q, v, a), "rnea")
    with pytest.raises(ValueError, match="floating"):
        Robot.from_urdf_string(xml)
