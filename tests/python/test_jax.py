"""robodyn.jax: values bitwise robodyn's under jit and vmap, derivatives checked by
jax.test_util.check_grads (forward and reverse mode, float64) on the Puma 560, the Panda's
URDF and a random tree with prismatic joints, the vmap of a gradient as one batched call,
dtypes, errors, and a gradient reaching a network placed before the dynamics."""

from __future__ import annotations

import numpy as np
import pytest

from autodiff_robots import ROBOTS, require, states
from autodiff_robots import robot as make_robot

jax = require("jax")
import jax.numpy as jnp  # noqa: E402
from jax.test_util import check_grads  # noqa: E402

import robodyn  # noqa: E402
import robodyn.jax as rj  # noqa: E402

jax.config.update("jax_enable_x64", True)


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request):
    return make_robot(request.param)


# name, number of (q, qd, ...) arguments, the robodyn.jax call, the numpy reference
CASES = {
    "inverse_dynamics": (3, lambda r, *x: rj.inverse_dynamics(r, *x), lambda r, *x: r.inverse_dynamics(*x)),
    "forward_dynamics": (3, lambda r, *x: rj.forward_dynamics(r, *x), lambda r, *x: r.forward_dynamics(*x)),
    "mass_matrix": (1, lambda r, q: rj.mass_matrix(r, q), lambda r, q: r.mass_matrix(q)),
    "gravity_torques": (1, lambda r, q: rj.gravity_torques(r, q), lambda r, q: r.gravity_torques(q)),
    "bias_torques": (2, lambda r, *x: rj.bias_torques(r, *x), lambda r, *x: r.bias_torques(*x)),
    "forward_kinematics": (1, lambda r, q: rj.forward_kinematics(r, q), lambda r, q: r.forward_kinematics(q)),
    "forward_kinematics_link": (
        1,
        lambda r, q: rj.forward_kinematics(r, q, link=r.link_names[2]),
        lambda r, q: r.forward_kinematics(q, link=r.link_names[2]),
    ),
    "jacobian": (1, lambda r, q: rj.jacobian(r, q), lambda r, q: r.jacobian(q)),
    "jacobian_tool_frame_link": (
        1,
        lambda r, q: rj.jacobian(r, q, frame="tool", link=r.link_names[2]),
        lambda r, q: r.jacobian(q, frame="tool", link=r.link_names[2]),
    ),
    "step_euler": (3, lambda r, *x: rj.step(r, *x, 0.01, method="euler"), None),
    "step_rk4": (3, lambda r, *x: rj.step(r, *x, 0.01), None),
}


def simulate_step(robot, q, qd, tau, dt, method):
    r = robot.simulate(q, qd, dt, dt=dt, torque=tau, method=method)
    return r.q[-1], r.qd[-1]


@pytest.mark.parametrize("case", CASES)
def test_derivatives_pass_check_grads_in_both_modes(robot, case):
    k, f, _ = CASES[case]
    x = tuple(jnp.asarray(a) for a in states(robot, seed=len(case))[:k])
    check_grads(lambda *a: f(robot, *a), x, order=1, modes=("fwd", "rev"))


@pytest.mark.parametrize("case", CASES)
def test_values_under_jit_and_vmap_are_robodyns_bitwise(robot, case):
    k, f, ref = CASES[case]
    x = states(robot, seed=3)[:k]
    X = states(robot, (5,), seed=4)[:k]
    X2 = states(robot, (2, 3), seed=5)[:k]
    g = jax.jit(lambda *a: f(robot, *a))
    if ref is None:  # step: robodyn's simulator takes one state
        method = "euler" if case.endswith("euler") else "rk4"
        ref_one = lambda *a: simulate_step(robot, *a, 0.01, method)  # noqa: E731
        np.testing.assert_allclose(np.stack(f(robot, *x)), np.stack(ref_one(*x)), rtol=1e-13, atol=1e-13)
        ref = lambda r, *a: tuple(np.asarray(v) for v in f(r, *a))  # noqa: E731
    want, want_batch = ref(robot, *x), ref(robot, *X)
    for got in (f(robot, *x), g(*x)):
        assert all(np.array_equal(a, b) for a, b in zip(jax.tree.leaves(got), jax.tree.leaves(want)))
    # Leading dimensions, vmap and nested vmap: one batched call on the rows.
    flat = ref(robot, *(a.reshape(6, -1) for a in X2))
    for got, w, shape in (
        (f(robot, *X), want_batch, (5,)),
        (jax.jit(jax.vmap(g))(*X), want_batch, (5,)),
        (jax.vmap(jax.vmap(g))(*X2), flat, (2, 3)),
        (g(*X2), flat, (2, 3)),
    ):
        for a, b in zip(jax.tree.leaves(got), jax.tree.leaves(w)):
            assert a.dtype == jnp.float64
            assert np.array_equal(np.asarray(a).reshape(b.shape), b), case
            assert a.shape[: len(shape)] == shape


def test_rows_of_a_batch_equal_single_steps_and_the_simulator(robot):
    Q, QD, TAU = states(robot, (4,), seed=6)
    for method in ("euler", "rk4"):
        q1, qd1 = rj.step(robot, Q, QD, TAU, 0.005, method=method)
        for i in range(4):
            a, b = simulate_step(robot, Q[i], QD[i], TAU[i], 0.005, method)
            np.testing.assert_allclose(q1[i], a, rtol=1e-12, atol=1e-13)
            np.testing.assert_allclose(qd1[i], b, rtol=1e-12, atol=1e-12)


def test_jacobians_are_robodyns_derivative_matrices(robot):
    q, qd, qdd = (jnp.asarray(a) for a in states(robot, seed=8))
    dq, dqd = robot.inverse_dynamics_derivatives(q, qd, qdd)
    jq, jqd, jqdd = jax.jacfwd(lambda *a: rj.inverse_dynamics(robot, *a), argnums=(0, 1, 2))(q, qd, qdd)
    rq, rqd, rqdd = jax.jacrev(lambda *a: rj.inverse_dynamics(robot, *a), argnums=(0, 1, 2))(q, qd, qdd)
    for a, b in ((jq, dq), (jqd, dqd), (jqdd, robot.mass_matrix(q)), (rq, dq), (rqd, dqd), (rqdd, robot.mass_matrix(q))):
        np.testing.assert_allclose(a, b, rtol=1e-14, atol=1e-14)
    tau = robot.inverse_dynamics(q, qd, qdd)
    aq, aqd, minv = robot.forward_dynamics_derivatives(q, qd, tau)
    fq, fqd, ftau = jax.jacrev(lambda *a: rj.forward_dynamics(robot, *a), argnums=(0, 1, 2))(q, qd, tau)
    for a, b in ((fq, aq), (fqd, aqd), (ftau, minv)):
        np.testing.assert_allclose(a, b, rtol=1e-14, atol=1e-14)
    A, B = robot.step_derivatives(q, qd, tau, 0.01, method="rk4")
    jx = jax.jacfwd(lambda x, u: jnp.concatenate(rj.step(robot, x[: robot.n], x[robot.n :], u, 0.01)), argnums=(0, 1))
    ja, jb = jx(jnp.concatenate([q, qd]), tau)
    np.testing.assert_allclose(ja, A, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(jb, B, rtol=1e-14, atol=1e-14)


def test_the_vmap_of_a_gradient_is_one_batched_custom_call():
    robot = robodyn.models.panda()
    Q, QD, QDD = states(robot, (50,), seed=9)

    def cost(q, qd, qdd):
        return jnp.sum(rj.inverse_dynamics(robot, q, qd, qdd) ** 2) + jnp.sum(rj.mass_matrix(robot, q))

    hlo = jax.jit(jax.vmap(jax.grad(cost, argnums=(0, 1, 2)))).lower(Q, QD, QDD).as_text()
    # One custom call of robodyn's partials handler for each function, on the 50 states.
    assert hlo.count('custom_call_target="robodyn_partials"') + hlo.count("@robodyn_partials") == 2, hlo
    assert "tensor<50x7xf64>" in hlo and "pure_callback" not in hlo


def test_the_vmap_of_a_gradient_is_one_batched_callback(monkeypatch):
    monkeypatch.setenv("ROBODYN_JAX_FFI", "0")
    robot = robodyn.models.panda()
    calls = []
    host = rj._Host.__call__
    monkeypatch.setattr(rj._Host, "__call__", lambda self, x: calls.append(x.shape) or host(self, x))
    Q, QD, QDD = states(robot, (50,), seed=9)

    def cost(q, qd, qdd):
        return jnp.sum(rj.inverse_dynamics(robot, q, qd, qdd) ** 2) + jnp.sum(rj.mass_matrix(robot, q))

    grads = jax.jit(jax.vmap(jax.grad(cost, argnums=(0, 1, 2))))(Q, QD, QDD)
    # One call for each function, with the 50 states (the inputs joined into one array).
    assert sorted(calls) == [(50, 7), (50, 21)]
    dq, dqd = robot.inverse_dynamics_derivatives(Q, QD, QDD)
    tau = robot.inverse_dynamics(Q, QD, QDD)
    np.testing.assert_allclose(grads[2], 2 * np.einsum("bi,bij->bj", tau, robot.mass_matrix(Q)), rtol=1e-12)
    want_qd = 2 * np.einsum("bi,bij->bj", tau, dqd)
    np.testing.assert_allclose(grads[1], want_qd, rtol=1e-12, atol=1e-10)


@pytest.mark.parametrize("ffi", ["1", "0"])
def test_only_the_derivatives_the_tangents_need_are_computed(monkeypatch, ffi):
    monkeypatch.setenv("ROBODYN_JAX_FFI", ffi)
    robot = robodyn.models.puma560()
    seen = []
    host = rj._Host.__call__
    monkeypatch.setattr(rj._Host, "__call__", lambda self, x: seen.append(self.which) or host(self, x))
    calls = rj._custom_call_partials
    monkeypatch.setattr(rj, "_custom_call_partials", lambda op, which, xs: seen.append(which) or calls(op, which, xs))
    q, qd, qdd = states(robot, seed=10)
    jax.grad(lambda a: jnp.sum(rj.inverse_dynamics(robot, q, qd, a)))(qdd)
    jax.grad(lambda a: jnp.sum(rj.forward_dynamics(robot, q, qd, a)))(qdd)
    assert seen == [(False, False, True), (False, False, True)]


def test_float32_inputs_compute_in_float64_and_cast_back():
    robot = robodyn.models.puma560()
    q, qd, qdd = states(robot, (3,), seed=11).astype(np.float32)
    got = rj.inverse_dynamics(robot, q, qd, qdd)
    assert got.dtype == jnp.float32
    want = robot.inverse_dynamics(*(a.astype(np.float64) for a in (q, qd, qdd))).astype(np.float32)
    assert np.array_equal(got, want)
    g = jax.grad(lambda a: jnp.sum(rj.gravity_torques(robot, a)))(q[0])
    assert g.dtype == jnp.float32
    np.testing.assert_allclose(g, robot.inverse_dynamics_derivatives(q[0], 0 * q[0], 0 * q[0])[0].sum(0), rtol=1e-6)
    # Mixed: the promoted dtype; integers are JAX's default float.
    assert rj.inverse_dynamics(robot, q, qd, qdd.astype(np.float64)).dtype == jnp.float64
    assert rj.gravity_torques(robot, np.zeros(6, dtype=int)).dtype == jnp.float64


def test_second_derivatives_raise_not_implemented():
    robot = robodyn.models.puma560()
    q = jnp.asarray(states(robot, seed=12)[0])
    with pytest.raises(NotImplementedError, match="second derivatives"):
        jax.hessian(lambda a: jnp.sum(rj.gravity_torques(robot, a)))(q)


def test_bad_arguments_raise_naming_them(monkeypatch):
    robot = robodyn.models.puma560()
    z = np.zeros(6)
    with pytest.raises(ValueError, match=r"qd: expected shape \(\.\.\., 6\), got \(5,\)"):
        rj.inverse_dynamics(robot, z, np.zeros(5), z)
    with pytest.raises(ValueError, match="q, qd, tau: expected batch dimensions that broadcast"):
        rj.forward_dynamics(robot, np.zeros((3, 6)), np.zeros((4, 6)), z)
    with pytest.raises(ValueError, match="q: expected an array of real numbers, got dtype complex"):
        rj.mass_matrix(robot, z + 1j)
    with pytest.raises(ValueError, match="link"):
        rj.forward_kinematics(robot, z, link="no_such_link")
    with pytest.raises(ValueError, match="frame"):
        rj.jacobian(robot, z, frame="elbow")
    with pytest.raises(ValueError, match="dt: expected a finite step > 0, got 0.0"):
        rj.step(robot, z, z, z, 0.0)
    with pytest.raises(ValueError, match="dt: expected a Python number"):
        jax.jit(lambda h: rj.step(robot, z, z, z, h))(0.01)
    with pytest.raises(ValueError, match='method: expected "euler" or "rk4", got \'dopri5\''):
        rj.step(robot, z, z, z, 0.01, method="dopri5")
    with pytest.raises(TypeError, match="robot: expected a robodyn.Robot"):
        rj.gravity_torques("puma", z)
    # Arrays on another device than the CPU (as a GPU would be the default under jit).
    monkeypatch.setattr(rj._jax, "default_backend", lambda: "gpu")
    with pytest.raises(ValueError, match="q: expected an array on the CPU .* got one on gpu"):
        jax.jit(lambda a: rj.gravity_torques(robot, a))(z)


def test_a_gradient_reaches_a_network_before_the_dynamics():
    """A small network predicts q̈ from (q, q̇); the loss is the squared error of the torque
    that inverse dynamics computes from the prediction."""
    robot = robodyn.models.puma560()
    Q, QD, QDD = states(robot, (16,), seed=13)
    tau = robot.inverse_dynamics(Q, QD, QDD)
    rng = np.random.default_rng(14)
    params = {
        "w1": jnp.asarray(rng.standard_normal((12, 16)) * 0.3),
        "b1": jnp.zeros(16),
        "w2": jnp.asarray(rng.standard_normal((16, 6)) * 0.3),
    }

    def loss(p):
        h = jnp.tanh(jnp.concatenate([Q, QD], axis=-1) @ p["w1"] + p["b1"])
        qdd = h @ p["w2"]
        return jnp.mean((rj.inverse_dynamics(robot, Q, QD, qdd) - tau) ** 2)

    grads = jax.jit(jax.grad(loss))(params)
    assert all(float(jnp.abs(g).max()) > 0 for g in jax.tree.leaves(grads))
    check_grads(loss, (params,), order=1, modes=("rev",))
    # A few steps of gradient descent lower the loss.
    step = jax.jit(lambda p: jax.tree.map(lambda a, g: a - 1e-3 * g, p, jax.grad(loss)(p)))
    p = params
    for _ in range(5):
        p = step(p)
    assert loss(p) < loss(params)


def test_a_shooting_gradient_through_steps_matches_finite_differences():
    robot = robodyn.models.two_link()
    q0, qd0 = jnp.array([0.3, -0.2]), jnp.zeros(2)

    def rollout_cost(taus):
        q, qd = q0, qd0
        for tau in taus:
            q, qd = rj.step(robot, q, qd, tau, 0.02, method="rk4")
        return jnp.sum((q - jnp.array([1.0, 0.5])) ** 2) + 1e-4 * jnp.sum(taus**2)

    taus = jnp.asarray(np.random.default_rng(15).standard_normal((10, 2)))
    check_grads(jax.jit(rollout_cost), (taus,), order=1, modes=("fwd", "rev"))


# --------------------------------------------------------------------------------------
# floating robots: q of nq entries (the base quaternion normalised inside), v of nv

from autodiff_robots import FLOATING, floating_robot, floating_states, tangent_directions  # noqa: E402
from robodyn import _autodiff as _ops  # noqa: E402

FLOATING_CASES = {
    "inverse_dynamics": (3, lambda r, *x: rj.inverse_dynamics(r, *x), lambda r, *x: r.inverse_dynamics(*x)),
    "forward_dynamics": (3, lambda r, *x: rj.forward_dynamics(r, *x), lambda r, *x: r.forward_dynamics(*x)),
    "mass_matrix": (1, lambda r, q: rj.mass_matrix(r, q), lambda r, q: r.mass_matrix(q)),
    "gravity_torques": (1, lambda r, q: rj.gravity_torques(r, q), lambda r, q: r.gravity_torques(q)),
    "bias_torques": (2, lambda r, *x: rj.bias_torques(r, *x), lambda r, *x: r.bias_torques(*x)),
    "forward_kinematics_link": (
        1,
        lambda r, q: rj.forward_kinematics(r, q, link=r.link_names[-1]),
        lambda r, q: r.forward_kinematics(q, link=r.link_names[-1]),
    ),
    "jacobian_world": (
        1,
        lambda r, q: rj.jacobian(r, q, link=r.link_names[-1]),
        lambda r, q: r.jacobian(q, frame="world", link=r.link_names[-1]),
    ),
    "jacobian_local": (
        1,
        lambda r, q: rj.jacobian(r, q, frame="local", link=r.link_names[3]),
        lambda r, q: r.jacobian(q, frame="local", link=r.link_names[3]),
    ),
    "step_rk4": (
        3,
        lambda r, *x: jnp.concatenate(rj.step(r, *x, 0.01), axis=-1),
        lambda r, *x: np.concatenate(_ops.floating_step_values(r, *x, 0.01, "rk4"), axis=-1),
    ),
}


@pytest.fixture(scope="module", params=FLOATING)
def floating(request):
    return floating_robot(request.param)


@pytest.mark.parametrize("case", FLOATING_CASES)
def test_floating_derivatives_pass_check_grads_in_both_modes(floating, case):
    k, f, _ = FLOATING_CASES[case]
    x = tuple(jnp.asarray(a) for a in floating_states(floating, seed=len(case))[:k])
    check_grads(lambda *a: f(floating, *a), x, order=1, modes=("fwd", "rev"), eps=1e-6)


@pytest.mark.parametrize("case", FLOATING_CASES)
def test_floating_values_under_jit_and_vmap_are_robodyns_bitwise(floating, case):
    k, f, ref = FLOATING_CASES[case]
    x = floating_states(floating, seed=3)[:k]
    X = floating_states(floating, (5,), seed=4)[:k]
    g = jax.jit(lambda *a: f(floating, *a))
    assert np.array_equal(g(*x), ref(floating, *x))
    assert np.array_equal(jax.vmap(g)(*X), ref(floating, *X))
    # a quaternion off the unit sphere is normalised: the value is f(normalize(q))
    off = [x[0].copy(), *x[1:]]
    off[0][3:7] *= 1.7
    np.testing.assert_allclose(g(*off), ref(floating, *x), rtol=1e-12, atol=1e-12)


def test_floating_jvps_along_the_tangent_are_robodyns_derivative_matrices(floating):
    q, v, a = (jnp.asarray(s) for s in floating_states(floating, seed=9))
    E = tangent_directions(np.asarray(q))
    dq, dv = floating.inverse_dynamics_derivatives(q, v, a)
    jq, jv, ja = jax.jacfwd(lambda *s: rj.inverse_dynamics(floating, *s), argnums=(0, 1, 2))(q, v, a)
    np.testing.assert_allclose(jq @ E, dq, rtol=1e-12, atol=1e-12 * np.abs(dq).max())
    np.testing.assert_allclose(jv, dv, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(ja, floating.mass_matrix(q), rtol=1e-14, atol=1e-14)
    # no derivative along the quaternion itself (its norm)
    radial = np.zeros(floating.nq)
    radial[3:7] = q[3:7]
    np.testing.assert_allclose(jq @ radial, 0.0, atol=1e-12 * np.abs(dq).max())
    tau = floating.inverse_dynamics(q, v, a)
    fq, fv, minv = floating.forward_dynamics_derivatives(q, v, tau)
    rq, rv, rt = jax.jacrev(lambda *s: rj.forward_dynamics(floating, *s), argnums=(0, 1, 2))(q, v, tau)
    np.testing.assert_allclose(rq @ E, fq, rtol=1e-10, atol=1e-10 * np.abs(fq).max())
    np.testing.assert_allclose(rv, fv, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(rt, minv, rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize("method", ["euler", "rk4"])
def test_a_floating_step_is_the_simulators_and_its_jacobians_are_step_derivatives(floating, method):
    q, v, tau = floating_states(floating, seed=1)
    q1, v1 = jax.jit(lambda *a: rj.step(floating, *a, 0.01, method=method))(q, v, tau)
    sim = floating.simulate(q, v, 0.01, dt=0.01, torque=tau, method=method)
    assert np.array_equal(q1, sim.q[-1]) and np.array_equal(v1, sim.v[-1])
    check_grads(lambda *a: rj.step(floating, *a, 0.01, method=method), (q, v, tau), order=1, modes=("fwd", "rev"), eps=1e-6)
    # along tangent directions at q, read in the tangent at q', the JVPs are (A, B)
    A, B = floating.step_derivatives(q, v, tau, 0.01, method=method)
    nv = floating.nv
    E, E1 = tangent_directions(q), tangent_directions(np.asarray(q1))
    (q_q, q_v, q_t), (v_q, _, v_t) = jax.jacfwd(lambda *a: rj.step(floating, *a, 0.01, method=method), argnums=(0, 1, 2))(
        q, v, tau
    )
    back = np.linalg.pinv(E1)  # E1 has full column rank: its left inverse reads the tangent
    np.testing.assert_allclose(back @ q_q @ E, A[:nv, :nv], atol=1e-11)
    np.testing.assert_allclose(back @ q_v, A[:nv, nv:], atol=1e-11)
    np.testing.assert_allclose(back @ q_t, B[:nv], atol=1e-11)
    np.testing.assert_allclose(v_q @ E, A[nv:, :nv], atol=1e-10 * np.abs(A).max())
    np.testing.assert_allclose(v_t, B[nv:], atol=1e-12)


def test_values_are_a_custom_call_with_the_callbacks_values(monkeypatch):
    """The values run through robodyn's XLA handler (no Python callback), equal bitwise to
    the callback's (ROBODYN_JAX_FFI=0) and to the numpy methods'; a bad state is the
    kernel's error."""
    robot = robodyn.models.puma560()
    calls = []
    host = rj._Host.__call__
    monkeypatch.setattr(rj._Host, "__call__", lambda self, x: calls.append(x.shape) or host(self, x))
    Q, QD, QDD = states(robot, (7,), seed=21)
    fns = [
        lambda: rj.inverse_dynamics(robot, Q, QD, QDD),
        lambda: rj.mass_matrix(robot, Q[0]),
        lambda: rj.jacobian(robot, Q, frame="tool", link=robot.link_names[3]),
        lambda: rj.forward_kinematics(robot, Q[2], link=robot.link_names[2]),
    ]
    via_ffi = [np.asarray(jax.jit(f)()) for f in fns]
    assert calls == []
    monkeypatch.setenv("ROBODYN_JAX_FFI", "0")
    via_callback = [np.asarray(jax.jit(lambda f=f: f())()) for f in fns]  # new traces
    assert len(calls) == len(fns)
    for a, b in zip(via_ffi, via_callback):
        assert np.array_equal(a, b)
    monkeypatch.delenv("ROBODYN_JAX_FFI")
    bad = np.array(Q[0])
    bad[2] = np.nan
    with pytest.raises(Exception, match="q: expected finite numbers"):
        jax.jit(lambda q: rj.gravity_torques(robot, q))(bad).block_until_ready()
