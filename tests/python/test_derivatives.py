"""Derivatives of the dynamics from Python: against Pinocchio's computeRNEADerivatives,
computeABADerivatives and computeMinverse on example-robot-data's URDFs (joints mapped by
name, continuous joints included), against central differences of robodyn's own
functions, batches row by row against single states, and the LQR example."""

from __future__ import annotations

import os
import runpy

import numpy as np
import pytest

import robodyn

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def central(f, x, h=1e-6):
    x = np.asarray(x, dtype=float)
    cols = []
    for j in range(x.size):
        e = np.zeros_like(x)
        e[j] = h
        cols.append((np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2 * h))
    return np.stack(cols, axis=-1)


def close(a, b, rtol):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    scale = max(1.0, float(np.max(np.abs(b))))
    err = float(np.max(np.abs(a - b)))
    assert err <= rtol * scale, f"max error {err:.3e} > {rtol:.1e} x {scale:.3e}"


@pytest.fixture(params=["puma560", "panda", "stanford"])
def robot(request):
    return getattr(robodyn.models, request.param)()


def test_inverse_dynamics_derivatives_equal_central_differences(robot):
    rng = np.random.default_rng(1)
    n = robot.n
    q, qd, qdd = rng.uniform(-2, 2, (3, n))
    f_tip = rng.standard_normal(6)
    for friction in (False, True):
        dq, dqd = robot.inverse_dynamics_derivatives(q, qd, qdd, f_tip=f_tip, friction=friction)
        assert dq.shape == dqd.shape == (n, n)

        def tau(q_, qd_):
            return robot.inverse_dynamics(q_, qd_, qdd, f_tip=f_tip, friction=friction)

        close(dq, central(lambda x: tau(x, qd), q), 1e-6)
        close(dqd, central(lambda x: tau(q, x), qd), 1e-6)


def test_forward_dynamics_derivatives_and_inverse_mass_matrix(robot):
    rng = np.random.default_rng(2)
    n = robot.n
    q, qd, tau = rng.uniform(-2, 2, (3, n))
    dq, dqd, dtau = robot.forward_dynamics_derivatives(q, qd, tau)
    close(dq, central(lambda x: robot.forward_dynamics(x, qd, tau), q), 1e-6)
    close(dqd, central(lambda x: robot.forward_dynamics(q, x, tau), qd), 1e-6)
    close(dtau, central(lambda x: robot.forward_dynamics(q, qd, x), tau), 1e-6)
    minv = robot.mass_matrix_inverse(q)
    np.testing.assert_allclose(minv, dtau, rtol=0, atol=1e-12 * np.abs(minv).max())
    np.testing.assert_allclose(minv @ robot.mass_matrix(q), np.eye(n), atol=1e-9)


def test_linearize_and_step_derivatives(robot):
    rng = np.random.default_rng(3)
    n = robot.n
    q, qd, tau = rng.uniform(-1, 1, (3, n))
    A, B = robot.linearize(q, qd, tau)
    assert A.shape == (2 * n, 2 * n) and B.shape == (2 * n, n)
    dq, dqd, minv = robot.forward_dynamics_derivatives(q, qd, tau)
    np.testing.assert_array_equal(A[:n, n:], np.eye(n))
    np.testing.assert_array_equal(A[n:, :n], dq)
    np.testing.assert_array_equal(A[n:, n:], dqd)
    np.testing.assert_array_equal(B[n:], minv)
    dt = 0.01
    for method in ("euler", "rk4"):
        Ad, Bd = robot.step_derivatives(q, qd, tau, dt, method=method)

        def step(x, u):
            r = robot.simulate(x[:n], x[n:], dt, dt=dt, torque=u, method=method)
            return np.concatenate([r.q[-1], r.qd[-1]])

        x = np.concatenate([q, qd])
        close(Ad, central(lambda y: step(y, tau), x), 1e-6)
        close(Bd, central(lambda u: step(x, u), tau), 1e-6)


def test_friction_enters_linearize_and_step_derivatives():
    # The Puma 560 has viscous and Coulomb friction; joint speeds well away from zero keep
    # every Coulomb term on one side within a step.
    robot = robodyn.models.puma560()
    rng = np.random.default_rng(12)
    n = robot.n
    q, tau = rng.uniform(-1, 1, (2, n))
    qd = rng.choice([-1.0, 1.0], n) * rng.uniform(1.0, 2.0, n)
    A, B = robot.linearize(q, qd, tau, friction=True)
    fdyn = lambda q_, qd_: robot.forward_dynamics(q_, qd_, tau, friction=True)
    close(A[n:, n:], central(lambda v: fdyn(q, v), qd), 1e-6)
    close(A[n:, :n], central(lambda p: fdyn(p, qd), q), 1e-6)
    plain, _ = robot.linearize(q, qd, tau)
    assert np.abs(plain[n:, n:] - A[n:, n:]).max() > 1e-3
    dt = 0.005
    for method in ("euler", "rk4"):
        Ad, Bd = robot.step_derivatives(q, qd, tau, dt, method=method, friction=True)

        def step(x, u):
            r = robot.simulate(
                x[:n], x[n:], dt, dt=dt, torque=u, method=method, friction=True, friction_velocity=0.0
            )
            return np.concatenate([r.q[-1], r.qd[-1]])

        x = np.concatenate([q, qd])
        close(Ad, central(lambda y: step(y, tau), x), 1e-6)
        close(Bd, central(lambda u: step(x, u), tau), 1e-6)
    Q, QD, T = np.stack([q, q]), np.stack([qd, -qd]), np.stack([tau, tau])
    Ab, _ = robot.step_derivatives(Q, QD, T, dt, friction=True)
    np.testing.assert_array_equal(Ab[1], robot.step_derivatives(q, -qd, tau, dt, friction=True)[0])


def test_batches_equal_single_states_row_by_row(robot):
    rng = np.random.default_rng(4)
    n, N = robot.n, 9
    Q, QD, X = rng.uniform(-2, 2, (3, N, n))
    F = rng.standard_normal((N, 6))
    dq, dqd = robot.inverse_dynamics_derivatives(Q, QD, X, f_tip=F, friction=True)
    fq, fqd, fminv = robot.forward_dynamics_derivatives(Q, QD, X)
    minv = robot.mass_matrix_inverse(Q)
    A, B = robot.linearize(Q, QD, X)
    Ad, Bd = robot.step_derivatives(Q, QD, X, 0.01, method="euler")
    assert dq.shape == fq.shape == minv.shape == (N, n, n)
    assert A.shape == (N, 2 * n, 2 * n) and B.shape == (N, 2 * n, n)
    Ar, Br = robot.step_derivatives(Q, QD, X, 0.01, method="rk4", friction=True)
    for k in range(N):
        a, b = robot.inverse_dynamics_derivatives(Q[k], QD[k], X[k], f_tip=F[k], friction=True)
        close(dq[k], a, 1e-12)
        close(dqd[k], b, 1e-12)
        for got, want in zip((Ar[k], Br[k]), robot.step_derivatives(Q[k], QD[k], X[k], 0.01, friction=True)):
            close(got, want, 1e-11)
        for got, want in zip((fq[k], fqd[k], fminv[k]), robot.forward_dynamics_derivatives(Q[k], QD[k], X[k])):
            np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(minv[k], robot.mass_matrix_inverse(Q[k]))
        for got, want in zip((A[k], B[k]), robot.linearize(Q[k], QD[k], X[k])):
            np.testing.assert_array_equal(got, want)
        for got, want in zip((Ad[k], Bd[k]), robot.step_derivatives(Q[k], QD[k], X[k], 0.01, method="euler")):
            np.testing.assert_array_equal(got, want)


def test_inverse_dynamics_derivative_batches_without_a_tool_wrench_equal_single_states(robot):
    # Without f_tip the batch runs four states per kernel call: equal to rounding.
    rng = np.random.default_rng(6)
    n, N = robot.n, 9
    Q, QD, QDD = rng.uniform(-2, 2, (3, N, n))
    for friction in (False, True):
        dq, dqd = robot.inverse_dynamics_derivatives(Q, QD, QDD, friction=friction)
        for k in range(N):
            a, b = robot.inverse_dynamics_derivatives(Q[k], QD[k], QDD[k], friction=friction)
            close(dq[k], a, 1e-12)
            close(dqd[k], b, 1e-12)
    with pytest.raises(ValueError, match="row 5"):
        bad = Q.copy()
        bad[5, 0] = np.inf
        robot.inverse_dynamics_derivatives(bad, QD, QDD)


def test_tool_wrench_batches_equal_single_states_for_every_batch_size(robot):
    # Four states per kernel call with a wrench per lane, and the rows left over.
    rng = np.random.default_rng(7)
    n = robot.n
    shared = rng.standard_normal(6)
    for N in (1, 2, 3, 4, 5, 6, 7, 10):
        Q, QD, QDD = rng.uniform(-2, 2, (3, N, n))
        F = rng.standard_normal((N, 6))
        for wrenches, friction in ((F, False), (shared, True)):
            dq, dqd = robot.inverse_dynamics_derivatives(Q, QD, QDD, f_tip=wrenches, friction=friction)
            assert dq.shape == dqd.shape == (N, n, n)
            for k in range(N):
                w = wrenches[k] if wrenches.ndim == 2 else wrenches
                a, b = robot.inverse_dynamics_derivatives(Q[k], QD[k], QDD[k], f_tip=w, friction=friction)
                close(dq[k], a, 1e-12)
                close(dqd[k], b, 1e-12)
    Q, QD, QDD = rng.uniform(-2, 2, (3, 8, n))
    F = rng.standard_normal((8, 6))
    F[6, 2] = np.nan
    with pytest.raises(ValueError, match=r"f_tip.*row 6|row 6.*f_tip"):
        robot.inverse_dynamics_derivatives(Q, QD, QDD, f_tip=F)


def test_bad_arguments_raise_errors_naming_them():
    arm = robodyn.models.panda()
    z = np.zeros(7)
    with pytest.raises(ValueError, match="qdd"):
        arm.inverse_dynamics_derivatives(z, z, np.zeros(6))
    with pytest.raises(ValueError, match="f_tip"):
        arm.inverse_dynamics_derivatives(z, z, z, f_tip=np.zeros(5))
    with pytest.raises(ValueError, match="tau"):
        arm.forward_dynamics_derivatives(z, z, np.full(7, np.nan))
    with pytest.raises(ValueError, match="dt"):
        arm.step_derivatives(z, z, z, 0.0)
    with pytest.raises(ValueError, match="method"):
        arm.step_derivatives(z, z, z, 0.01, method="dopri5")
    with pytest.raises(ValueError, match="row 1"):
        arm.mass_matrix_inverse(np.array([z, z + np.nan]))


def test_lqr_example_balances_the_cart_pendulum_upright():
    pytest.importorskip("scipy")
    example = runpy.run_path(os.path.join(ROOT, "examples", "cart_pendulum_lqr.py"))
    result, K = example["balance"]()
    assert K.shape == (1, 4)
    q = np.asarray(result.q)
    assert abs(q[0, 1] - np.pi) > 0.25  # it starts well away from upright
    assert np.all(np.abs(q[:, 1] - np.pi) < 0.5)  # never falls
    assert abs(q[-1, 1] - np.pi) < 1e-3 and abs(q[-1, 0]) < 1e-2  # and ends upright and centred
    # Without the controller the pendulum falls.
    robot = robodyn.models.cart_pendulum(cart_mass=1.0, mass=0.3, length=0.6)
    free = robot.simulate([0.0, np.pi - 0.3], [0.0, 0.0], 2.0, dt=1e-3)
    assert np.max(np.abs(np.asarray(free.q)[:, 1] - np.pi)) > 1.0


# --------------------------------------------------------------------------------------
# against Pinocchio

PIN_ROBOTS = ["ur5", "panda", "talos_left_arm", "kinova", "baxter"]


@pytest.fixture(scope="module")
def pinref():
    pytest.importorskip("pinocchio")
    tp = pytest.importorskip("test_pinocchio")
    return tp


@pytest.mark.parametrize("name", PIN_ROBOTS)
def test_against_pinocchio(pinref, name):
    pin = pinref.pin
    robot, ref = pinref._load(name)
    Q, QD, QDD, TAU = pinref.states(name, robot.n)
    m, d = ref.model, ref.data
    ix = np.ix_(ref.iv, ref.iv)

    def sym(M):
        M = np.asarray(M)
        return np.triu(M) + np.triu(M, 1).T

    for i in range(10):
        q, v = ref.q(Q[i]), ref.v(QD[i])
        pin.computeRNEADerivatives(m, d, q, v, ref.v(QDD[i]))
        dq, dqd = robot.inverse_dynamics_derivatives(Q[i], QD[i], QDD[i])
        pinref.assert_close(dq, np.asarray(d.dtau_dq)[ix], f"{name}: dtau_dq, state {i}")
        pinref.assert_close(dqd, np.asarray(d.dtau_dv)[ix], f"{name}: dtau_dqd, state {i}")
        pin.computeABADerivatives(m, d, q, v, ref.v(TAU[i]))
        aq, av, minv = robot.forward_dynamics_derivatives(Q[i], QD[i], TAU[i])
        pinref.assert_close(aq, np.asarray(d.ddq_dq)[ix], f"{name}: dqdd_dq, state {i}")
        pinref.assert_close(av, np.asarray(d.ddq_dv)[ix], f"{name}: dqdd_dqd, state {i}")
        pinref.assert_close(minv, sym(d.Minv)[ix], f"{name}: dqdd_dtau, state {i}")
        expected = sym(pin.computeMinverse(m, d, q))[ix]
        pinref.assert_close(robot.mass_matrix_inverse(Q[i]), expected, f"{name}: mass_matrix_inverse, state {i}")


def test_a_single_state_whose_derivatives_overflow_is_a_value_error_naming_the_input(robot):
    # One state's derivative matrices are written straight into their arrays and checked
    # once, in the core: an overflow still reaches Python as an error naming the input.
    n = robot.n
    q, big = np.zeros(n), np.full(n, 1e300)
    calls = {
        "inverse_dynamics_derivatives": lambda: robot.inverse_dynamics_derivatives(q, big, q),
        "forward_dynamics_derivatives": lambda: robot.forward_dynamics_derivatives(q, big, q),
        "linearize": lambda: robot.linearize(q, big, q),
    }
    for name, call in calls.items():
        with pytest.raises(ValueError, match=rf"^{name}: .*overflow.*\bqd\b"):
            call()
    # and a finite state gives finite, separate arrays
    parts = robot.forward_dynamics_derivatives(q, np.ones(n), q)
    assert len(parts) == 3 and all(p.shape == (n, n) and p.flags.owndata for p in parts)
    assert all(np.isfinite(p).all() for p in parts)
