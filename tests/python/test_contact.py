"""Contacts and loop closures against Pinocchio's ``constraintDynamics`` and
``impulseDynamics`` (proximal settings at zero damping) and against a dense KKT solve, at
1e-9: Solo-12 on four point feet, Talos on both soles (frame contacts), the UR5 with its
tool welded to the world, a planar four-bar loop on a fixed base; the whole-body inverse
dynamics round trip; a Solo-12 held at its feet while its body sways.

Pinocchio's frame-contact drift is the spatial (not classical) acceleration, which differs
from ours when the contact moves (J_c v ≠ 0): frame contacts are compared at velocities the
contacts allow (v in the null space of J_c), as the contacts impose anyway.
"""

from __future__ import annotations

import os
import warnings

import numpy as np
import pytest

import robodyn
import robot_data
from robodyn import Contact, Robot

pin = pytest.importorskip("pinocchio")

RTOL = 1e-9
ROBOTS_DIR = robot_data.robots_dir()
needs_data = pytest.mark.skipif(ROBOTS_DIR is None, reason="example-robot-data's URDFs not found")


def assert_close(actual, expected, what, rtol=RTOL, scale=None):
    """|actual − expected| ≤ rtol × scale, the scale the reference's largest magnitude unless
    given (a fully constrained q̈ is zero: its scale is that of the unconstrained one)."""
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    assert actual.shape == expected.shape, f"{what}: shape {actual.shape}, expected {expected.shape}"
    if scale is None:
        scale = max(float(np.max(np.abs(expected), initial=0.0)), 1e-300)
    err = float(np.max(np.abs(actual - expected), initial=0.0))
    assert err <= rtol * scale, f"{what}: max error {err:.3e} > {rtol:g} × {scale:.3e}\n{actual}\n{expected}"


def load(rel, floating):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", robodyn.PhysicalConsistencyWarning)
        return Robot.from_urdf(os.path.join(ROBOTS_DIR, rel), floating_base=floating)


def pin_model(rel, floating):
    path = os.path.join(ROBOTS_DIR, rel)
    return pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer()) if floating else pin.buildModelFromUrdf(path)


class Mapped:
    """Pinocchio's model in robodyn's coordinates (joints mapped by name)."""

    def __init__(self, model, robot):
        self.model, self.data = model, model.createData()
        names = robot.joint_names
        floating = names[0] == "root_joint"
        iv = list(range(6)) if floating else []
        iq = []
        for name in names[1:] if floating else names:
            j = model.getJointId(name)
            assert model.nqs[j] == 1, "continuous joints are not used here"
            iq.append(model.idx_qs[j])
            iv.append(model.idx_vs[j])
        self.iq = np.array(([0, 1, 2, 3, 4, 5, 6] if floating else []) + iq)
        self.iv = np.array(iv)

    def q(self, x):
        q = np.zeros(self.model.nq)
        q[self.iq] = x
        return q

    def v(self, x):
        v = np.zeros(self.model.nv)
        v[self.iv] = x
        return v

    def back(self, y):
        return np.asarray(y)[self.iv]

    def constraint(self, robot, contact, world_pose):
        m = self.model
        fid = m.getFrameId(contact.link, pin.FrameType.BODY)
        frame = m.frames[fid]
        local = frame.placement * pin.SE3(contact.placement if contact.placement is not None else np.eye(4))
        kind = pin.ContactType.CONTACT_3D if contact.kind == "point" else pin.ContactType.CONTACT_6D
        return pin.RigidConstraintModel(kind, m, frame.parentJoint, local, 0, pin.SE3(world_pose), pin.LOCAL_WORLD_ALIGNED)

    def solve(self, robot, contacts, q, v, tau):
        m, d = self.model, self.data
        poses = [robot.forward_kinematics(q, link=c.link) @ (c.placement if c.placement is not None else np.eye(4)) for c in contacts]
        models = pin.StdVec_RigidConstraintModel()
        for c, p in zip(contacts, poses):
            models.append(self.constraint(robot, c, p))
        datas = pin.StdVec_RigidConstraintData()
        for cm in models:
            datas.append(cm.createData())
        pin.initConstraintDynamics(m, d, models, datas)
        prox = pin.ProximalSettings(1e-14, 0.0, 1)
        qdd = pin.constraintDynamics(m, d, self.q(q), self.v(v), self.v(tau), models, datas, prox)
        forces = np.array(d.lambda_c).copy()
        vplus = pin.impulseDynamics(m, d, self.q(q), self.v(v), models, datas, 0.0, prox)
        return self.back(qdd), forces, self.back(vplus), np.array(d.impulse_c).copy()


    def derivatives(self, robot, contacts, q, v, tau):
        """computeConstraintDynamicsDerivatives at (q, v, τ), in robodyn's coordinates."""
        m, d = self.model, self.data
        poses = [robot.forward_kinematics(q, link=c.link) @ (c.placement if c.placement is not None else np.eye(4)) for c in contacts]
        models = pin.StdVec_RigidConstraintModel()
        for c, p in zip(contacts, poses):
            models.append(self.constraint(robot, c, p))
        datas = pin.StdVec_RigidConstraintData()
        for cm in models:
            datas.append(cm.createData())
        pin.initConstraintDynamics(m, d, models, datas)
        prox = pin.ProximalSettings(1e-14, 0.0, 1)
        pin.constraintDynamics(m, d, self.q(q), self.v(v), self.v(tau), models, datas, prox)
        pin.computeConstraintDynamicsDerivatives(m, d, models, datas, prox)
        square = lambda x: np.asarray(x)[np.ix_(self.iv, self.iv)]  # noqa: E731
        wide = lambda x: np.asarray(x)[:, self.iv]  # noqa: E731
        return (square(d.ddq_dq), square(d.ddq_dv), square(d.ddq_dtau), wide(d.dlambda_dq), wide(d.dlambda_dv), wide(d.dlambda_dtau))


def states(robot, seed, count=3):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        q = robot.random_configuration(seed=int(rng.integers(1 << 30))) if hasattr(robot, "random_configuration") else rng.uniform(-2, 2, robot.n)
        yield q, rng.standard_normal(robot.nv if hasattr(robot, "nv") else robot.n), 5 * rng.standard_normal(robot.nv if hasattr(robot, "nv") else robot.n)


def null_space_velocity(J, v):
    """v projected onto the null space of J (velocities the contacts allow)."""
    return v - np.linalg.pinv(J) @ (J @ v)


def dense_kkt(robot, q, v, tau, contacts):
    """The KKT system solved densely (least squares, minimum norm)."""
    H = robot.mass_matrix(q)
    b = robot.bias_torques(q, v)
    J = robot.contact_jacobian(q, contacts)
    g = robot.contact_acceleration_bias(q, v, contacts)
    nv, m = H.shape[0], J.shape[0]
    K = np.block([[H, -J.T], [J, np.zeros((m, m))]])
    x = np.linalg.lstsq(K, np.r_[tau - b, -g], rcond=1e-13)[0]
    return x[:nv], x[nv:]


CASES = {
    "solo12": ("solo_description/robots/solo12.urdf", True, [Contact(f) for f in ("FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")]),
    "talos": ("talos_data/robots/talos_reduced.urdf", True, [Contact("leg_left_6_link", "frame"), Contact("leg_right_6_link", "frame")]),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", False, [Contact("tool0", "frame", placement=np.array([[1, 0, 0, 0.02], [0, 0, -1, 0], [0, 1, 0, 0.05], [0, 0, 0, 1.0]]))]),
}


@needs_data
@pytest.mark.parametrize("case", list(CASES))
def test_constrained_dynamics_derivatives_agree_with_pinocchio(case):
    """∂q̈/∂(q, v, τ) and ∂f/∂(q, v, τ) against computeConstraintDynamicsDerivatives (q in
    the tangent space), and a batch row by row."""
    rel, floating, contacts = CASES[case]
    robot = load(rel, floating)
    ref = Mapped(pin_model(rel, floating), robot)
    names = ("dqdd_dq", "dqdd_dv", "dqdd_dtau", "df_dq", "df_dv", "df_dtau")
    Q, V, T = [], [], []
    for q, v, tau in states(robot, 7, count=2):
        v = null_space_velocity(robot.contact_jacobian(q, contacts), v)
        got = robot.constrained_dynamics_derivatives(q, v, tau, contacts)
        want = ref.derivatives(robot, contacts, q, v, tau)
        for name, a, b in zip(names, got, want):
            # (a welded six-joint arm cannot move: its q̈ derivatives are rounding noise)
            assert_close(a, b, f"{case} {name}", rtol=1e-7, scale=max(np.abs(b).max(), 1.0))
        Q.append(q), V.append(v), T.append(tau)
    batch = robot.constrained_dynamics_derivatives(np.array(Q), np.array(V), np.array(T), contacts)
    for k in range(len(Q)):
        for a, b in zip(batch, robot.constrained_dynamics_derivatives(Q[k], V[k], T[k], contacts)):
            assert np.array_equal(a[k], b)


@needs_data
@pytest.mark.parametrize("case", list(CASES))
def test_constrained_and_impulse_dynamics_agree_with_pinocchio_and_a_dense_kkt_solve(case):
    rel, floating, contacts = CASES[case]
    robot = load(rel, floating)
    ref = Mapped(pin_model(rel, floating), robot)
    has_frames = any(c.kind == "frame" for c in contacts)
    for q, v, tau in states(robot, 3):
        J = robot.contact_jacobian(q, contacts)
        if has_frames:
            v = null_space_velocity(J, v)
        qdd, f = robot.constrained_dynamics(q, v, tau, contacts)
        pqdd, pf, pvplus, pimp = ref.solve(robot, contacts, q, v, tau)
        free = np.abs(robot.forward_dynamics(q, v, tau)).max()
        assert_close(qdd, pqdd, f"{case} qdd", rtol=1e-8, scale=free)
        assert_close(f, pf, f"{case} forces", rtol=1e-8)
        kqdd, kf = dense_kkt(robot, q, v, tau, contacts)
        assert_close(qdd, kqdd, f"{case} qdd vs KKT", rtol=1e-8, scale=free)
        assert_close(f, kf, f"{case} forces vs KKT", rtol=1e-8)
        # the equations of motion and the constraint hold
        assert_close(robot.mass_matrix(q) @ qdd + robot.bias_torques(q, v), tau + J.T @ f, f"{case} EoM")
        acc = J @ qdd + robot.contact_acceleration_bias(q, v, contacts)
        assert np.abs(acc).max() < 1e-8 * max(1.0, np.abs(qdd).max())
        # the impact
        vplus, imp = robot.impulse_dynamics(q, v + 0.3, contacts)
        vp_ref = ref.solve(robot, contacts, q, v + 0.3, tau)[2]
        assert_close(vplus, vp_ref, f"{case} v+", rtol=1e-8, scale=np.abs(v + 0.3).max())
        assert np.abs(J @ vplus).max() < 1e-9 * max(1.0, np.abs(vplus).max())
        assert_close(robot.mass_matrix(q) @ (vplus - v - 0.3), J.T @ imp, f"{case} impulse")
        half, _ = robot.impulse_dynamics(q, v + 0.3, contacts, restitution=0.5)
        assert_close(J @ half, -0.5 * J @ (v + 0.3), f"{case} restitution", rtol=1e-8, scale=np.abs(v + 0.3).max())


@needs_data
def test_point_contact_drift_is_the_classical_acceleration_of_the_point():
    rel, floating, contacts = CASES["solo12"]
    robot = load(rel, floating)
    (q, v, _), = states(robot, 4, count=1)
    # by differences of the velocity J(q) v along the motion q(t) = q ⊕ t v, v fixed
    dt = 1e-6
    Jv = lambda qq: robot.contact_jacobian(qq, contacts) @ v  # noqa: E731
    fd = (Jv(robot.integrate(q, v, dt)) - Jv(robot.integrate(q, v, -dt))) / (2 * dt)
    assert_close(robot.contact_acceleration_bias(q, v, contacts), fd, "J̇v", rtol=1e-6)


def four_bar():
    """A planar four-bar: crank and coupler on one branch, rocker on another; the coupler's
    tip pinned to the rocker's tip by a point loop closure (its z row is redundant)."""
    link = lambda name, m, c: (  # noqa: E731
        f'<link name="{name}"><inertial><origin xyz="{c} 0 0"/><mass value="{m}"/>'
        f'<inertia ixx="0.001" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>'
    )
    joint = lambda name, parent, child, x, y: (  # noqa: E731
        f'<joint name="{name}" type="continuous"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{x} {y} 0"/><axis xyz="0 0 1"/></joint>'
    )
    xml = (
        '<robot name="four_bar"><link name="ground"/>'
        + link("crank", 1.0, 0.1) + link("coupler", 1.5, 0.25) + link("rocker", 1.2, 0.2)
        + '<link name="coupler_tip"/><link name="rocker_tip"/>'
        + joint("j1", "ground", "crank", 0, 0) + joint("j2", "crank", "coupler", 0.2, 0)
        + joint("j3", "ground", "rocker", 0.6, 0)
        + '<joint name="ct" type="fixed"><parent link="coupler"/><child link="coupler_tip"/><origin xyz="0.5 0 0"/></joint>'
        + '<joint name="rt" type="fixed"><parent link="rocker"/><child link="rocker_tip"/><origin xyz="0.4 0 0"/></joint>'
        + "</robot>"
    )
    return Robot.from_urdf_string(xml, tip="coupler_tip")


def closed_configuration(robot, contacts, q):
    """Newton on the loop's position error."""
    for _ in range(50):
        T1 = robot.forward_kinematics(q, link="coupler_tip")
        T2 = robot.forward_kinematics(q, link="rocker_tip")
        e = T1[:3, 3] - T2[:3, 3]
        if np.abs(e).max() < 1e-14:
            break
        q = q - np.linalg.pinv(robot.contact_jacobian(q, contacts)) @ e
    return q


def test_a_four_bar_loop_is_held_closed_with_least_norm_forces():
    robot = four_bar()
    loop = [Contact("coupler_tip", other="rocker_tip")]
    q = closed_configuration(robot, loop, np.array([1.2, -1.7, 2.0]))
    J = robot.contact_jacobian(q, loop)
    assert J.shape == (3, 3) and np.allclose(J[2], 0)  # planar: the z row is empty
    v = null_space_velocity(J, np.array([0.7, -0.3, 0.2]))
    tau = np.array([0.5, -0.2, 0.1])
    qdd, f = robot.constrained_dynamics(q, v, tau, loop)
    kqdd, kf = dense_kkt(robot, q, v, tau, loop)
    assert_close(qdd, kqdd, "four-bar qdd")
    assert_close(f, kf, "four-bar forces", rtol=1e-8)
    assert f[2] == pytest.approx(0.0, abs=1e-12) and np.all(np.isfinite(f))
    # damping trades the constraint for a regularised solution, never NaN
    qdd_d, f_d = robot.constrained_dynamics(q, v, tau, loop, damping=1e-6)
    assert np.all(np.isfinite(qdd_d)) and np.abs(qdd_d - qdd).max() < 1e-3


@needs_data
@pytest.mark.parametrize("case", ["solo12", "talos"])
def test_whole_body_inverse_dynamics_round_trip(case):
    rel, floating, contacts = CASES[case]
    robot = load(rel, floating)
    for q, v, tau in states(robot, 5, count=2):
        J = robot.contact_jacobian(q, contacts)
        v = null_space_velocity(J, v)
        tau[:6] = 0.0  # an unactuated base
        qdd, f = robot.constrained_dynamics(q, v, tau, contacts)
        tau2, f2, residual = robot.inverse_dynamics_with_contacts(q, v, qdd, contacts)
        assert residual < 1e-8 * max(1.0, np.abs(tau).max())
        assert np.all(tau2[:6] == 0.0)
        # (q̈, f2) solve the equations of motion under τ2; the forces may differ from FD's
        # only where the base rows cannot see them: τ − τ2 = Jᵀ(f2 − f)
        assert_close(robot.mass_matrix(q) @ qdd + robot.bias_torques(q, v), tau2 + J.T @ f2, f"{case} EoM")
        assert_close(tau - tau2, J.T @ (f2 - f), f"{case} torque difference", rtol=1e-7)
        # and the constrained dynamics of τ2 give back q̈ and f2 (J has full row rank)
        qdd2, f3 = robot.constrained_dynamics(q, v, tau2, contacts)
        assert_close(qdd2, qdd, f"{case} FD(ID)", rtol=1e-7)
        assert_close(f3, f2, f"{case} forces", rtol=1e-7)
    # an inconsistent acceleration shows in the residual
    q, v, _ = next(states(robot, 6, count=1))
    _, _, residual = robot.inverse_dynamics_with_contacts(q, v, np.ones(robot.nv), contacts)
    assert residual > 1e-3


@needs_data
def test_solo12_held_at_its_feet_keeps_them_still_while_its_body_sways():
    rel, floating, contacts = CASES["solo12"]
    robot = load(rel, floating)
    q = robot.neutral()
    q[2] = 0.25
    q[7:] = np.tile([0.0, 0.8, -1.6], 4)
    feet0 = np.array([robot.forward_kinematics(q, link=c.link)[:3, 3] for c in contacts])
    held = [Contact(c.link, other_placement=np.block([[np.eye(3), p[:, None]], [np.zeros((1, 3)), 1.0]])) for c, p in zip(contacts, feet0)]
    v = np.zeros(robot.nv)
    q0 = q.copy()
    dt, kp, kd = 1e-3, 400.0, 40.0
    for k in range(1000):
        t = k * dt
        # the torques that hold the robot still (whole-body ID at q̈ = 0), plus a sway
        hold, _, _ = robot.inverse_dynamics_with_contacts(q, v, np.zeros(robot.nv), held)
        tau = hold.copy()
        tau[6:] += 0.3 * np.sin(2 * np.pi * t) * np.tile([1.0, 0.5, -0.5], 4) - 0.5 * v[6:]
        # RK2 (midpoint) on the configuration space
        a1, _ = robot.constrained_dynamics(q, v, tau, held, baumgarte=(kp, kd))
        qm, vm = robot.integrate(q, v, dt / 2), v + dt / 2 * a1
        a2, _ = robot.constrained_dynamics(qm, vm, tau, held, baumgarte=(kp, kd))
        q, v = robot.integrate(q, vm, dt), v + dt * a2
    feet = np.array([robot.forward_kinematics(q, link=c.link)[:3, 3] for c in contacts])
    assert np.abs(feet - feet0).max() < 1e-6
    assert np.abs(q[7:] - q0[7:]).max() > 1e-2  # the body did move
    assert abs(np.linalg.norm(q[3:7]) - 1) < 1e-12


def test_contacts_are_checked_and_named():
    robot = robodyn.models.puma560()
    q = np.zeros(6)
    with pytest.raises(ValueError, match=r"contacts\[1\].link.*nowhere"):
        robot.contact_jacobian(q, [Contact("link6"), Contact("nowhere")])
    with pytest.raises(ValueError, match="kind"):
        Contact("link6", kind="line")
    with pytest.raises(ValueError, match="placement"):
        Contact("link6", placement=np.eye(3))
    with pytest.raises(ValueError, match="baumgarte"):
        robot.constrained_dynamics(q, q, q, [Contact("link6")], baumgarte=(-1.0, 0.0))
    with pytest.raises(ValueError, match="restitution"):
        robot.impulse_dynamics(q, q, [Contact("link6")], restitution=1.5)
    with pytest.raises(ValueError, match="contacts"):
        robot.contact_jacobian(q, 3)
    # a singular set (an arm stretched along a welded frame) never gives NaN
    qdd, f = robot.constrained_dynamics(q, q, q, [Contact("link6", "frame"), Contact("link6", "frame")])
    assert np.all(np.isfinite(qdd)) and np.all(np.isfinite(f))
    # batches
    Q = np.zeros((4, 6))
    qdd, f = robot.constrained_dynamics(Q, Q, Q, [Contact("link6")])
    assert qdd.shape == (4, 6) and f.shape == (4, 3)


def test_simulating_the_four_bar_keeps_the_loop_closed():
    robot = four_bar()
    loop = [Contact("coupler_tip", other="rocker_tip")]
    q = closed_configuration(robot, loop, np.array([1.2, -1.7, 2.0]))
    J = robot.contact_jacobian(q, loop)
    v = null_space_velocity(J, np.array([2.0, -1.0, 0.5]))
    res = robot.simulate(q, v, 1.0, dt=1e-3, torque=np.array([0.3, 0.0, 0.0]), contacts=loop, baumgarte=(100.0, 20.0))
    gap = [np.abs(robot.forward_kinematics(qk, link="coupler_tip")[:3, 3] - robot.forward_kinematics(qk, link="rocker_tip")[:3, 3]).max() for qk in res.q[::25]]
    assert max(gap) < 1e-6
    assert np.ptp(res.q[:, 0]) > 0.5  # the crank turned
    assert res.qdd.shape == res.q.shape
    # Dormand–Prince, its steps adapted within each sample: the same motion, the loop closed
    res5 = robot.simulate(q, v, 1.0, dt=1e-2, torque=np.array([0.3, 0.0, 0.0]), contacts=loop, baumgarte=(100.0, 20.0),
                          method="dopri5", rtol=1e-10, atol=1e-12)
    gap5 = [np.abs(robot.forward_kinematics(qk, link="coupler_tip")[:3, 3] - robot.forward_kinematics(qk, link="rocker_tip")[:3, 3]).max() for qk in res5.q]
    assert max(gap5) < 1e-6
    assert np.abs(res5.q[-1] - res.q[-1]).max() < 1e-6  # RK4 at 1 ms against DOPRI5
    with pytest.raises(ValueError, match="method"):
        robot.simulate(q, v, 0.1, contacts=loop, method="midpoint")
    with pytest.raises(ValueError, match="rtol"):
        robot.simulate(q, v, 0.1, contacts=loop, method="dopri5", rtol=-1.0)
    with pytest.raises(ValueError, match="friction"):
        robot.simulate(q, v, 0.1, contacts=loop, friction=True)
