"""robodyn.torch: torch.autograd.gradcheck (backward and forward mode, float64) on the Puma
560, the Panda's URDF and a random tree with prismatic joints; values bitwise robodyn's for
single states, batches and torch.func.vmap; torch.compile; dtypes, devices and errors; and a
gradient reaching a network placed before the dynamics."""

from __future__ import annotations

import numpy as np
import pytest

from autodiff_robots import ROBOTS, require, states
from autodiff_robots import robot as make_robot

torch = require("torch")
import torch.func  # noqa: E402
from torch.autograd import gradcheck  # noqa: E402

import robodyn  # noqa: E402
import robodyn.torch as rt  # noqa: E402

# torch's forward-mode decompositions still script themselves with torch.jit.
pytestmark = pytest.mark.filterwarnings("ignore:`torch.jit.script` is deprecated:FutureWarning")


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request):
    return make_robot(request.param)


CASES = {
    "inverse_dynamics": (3, lambda r, *x: rt.inverse_dynamics(r, *x), lambda r, *x: r.inverse_dynamics(*x)),
    "forward_dynamics": (3, lambda r, *x: rt.forward_dynamics(r, *x), lambda r, *x: r.forward_dynamics(*x)),
    "mass_matrix": (1, lambda r, q: rt.mass_matrix(r, q), lambda r, q: r.mass_matrix(q)),
    "gravity_torques": (1, lambda r, q: rt.gravity_torques(r, q), lambda r, q: r.gravity_torques(q)),
    "bias_torques": (2, lambda r, *x: rt.bias_torques(r, *x), lambda r, *x: r.bias_torques(*x)),
    "forward_kinematics": (1, lambda r, q: rt.forward_kinematics(r, q), lambda r, q: r.forward_kinematics(q)),
    "forward_kinematics_link": (
        1,
        lambda r, q: rt.forward_kinematics(r, q, link=r.link_names[2]),
        lambda r, q: r.forward_kinematics(q, link=r.link_names[2]),
    ),
    "jacobian": (1, lambda r, q: rt.jacobian(r, q), lambda r, q: r.jacobian(q)),
    "jacobian_tool_frame_link": (
        1,
        lambda r, q: rt.jacobian(r, q, frame="tool", link=r.link_names[2]),
        lambda r, q: r.jacobian(q, frame="tool", link=r.link_names[2]),
    ),
    "step_euler": (3, lambda r, *x: rt.step(r, *x, 0.01, method="euler"), None),
    "step_rk4": (3, lambda r, *x: rt.step(r, *x, 0.01), None),
}


def leaves(x):
    return list(x) if isinstance(x, tuple) else [x]


@pytest.mark.parametrize("case", CASES)
def test_gradcheck_backward_and_forward_mode(robot, case):
    k, f, _ = CASES[case]
    # Two states in a batch: the batched kernels and the rows' independence both checked.
    x = tuple(torch.tensor(a, requires_grad=True) for a in states(robot, (2,), seed=len(case))[:k])
    assert gradcheck(lambda *a: f(robot, *a), x, check_forward_ad=True, check_batched_grad=False)


@pytest.mark.parametrize("case", CASES)
def test_values_for_states_batches_and_vmap_are_robodyns_bitwise(robot, case):
    k, f, ref = CASES[case]
    x, X, X2 = states(robot, seed=3)[:k], states(robot, (5,), seed=4)[:k], states(robot, (2, 3), seed=5)[:k]
    if ref is None:  # step: against the numpy path of the same step (the simulator: test_jax)
        ref = lambda r, *a: tuple(t.numpy() for t in f(r, *(torch.from_numpy(b) for b in a)))  # noqa: E731
    t = lambda a: tuple(torch.from_numpy(b) for b in a)  # noqa: E731
    flat = ref(robot, *(a.reshape(6, -1) for a in X2))
    checks = [
        (f(robot, *t(x)), ref(robot, *x), ()),
        (f(robot, *t(X)), ref(robot, *X), (5,)),
        (torch.func.vmap(lambda *a: f(robot, *a))(*t(X)), ref(robot, *X), (5,)),
        (torch.func.vmap(torch.func.vmap(lambda *a: f(robot, *a)))(*t(X2)), flat, (2, 3)),
        (f(robot, *t(X2)), flat, (2, 3)),
    ]
    for got, want, shape in checks:
        for a, b in zip(leaves(got), leaves(want)):
            assert a.dtype == torch.float64 and a.shape[: len(shape)] == shape
            assert np.array_equal(a.numpy().reshape(b.shape), b), case


def test_gradients_are_robodyns_derivative_matrices(robot):
    Q, QD, QDD = (torch.tensor(a, requires_grad=True) for a in states(robot, (4,), seed=8))
    tau = rt.inverse_dynamics(robot, Q, QD, QDD)
    w = torch.tensor(np.random.default_rng(1).standard_normal(tau.shape))
    gq, gqd, gqdd = torch.autograd.grad((tau * w).sum(), (Q, QD, QDD))
    dq, dqd = robot.inverse_dynamics_derivatives(Q.detach().numpy(), QD.detach().numpy(), QDD.detach().numpy())
    H = robot.mass_matrix(Q.detach().numpy())
    for g, d in ((gq, dq), (gqd, dqd), (gqdd, H)):
        np.testing.assert_allclose(g.numpy(), np.einsum("bi,bij->bj", w.numpy(), d), rtol=1e-13, atol=1e-12)
    # torch.func: the Jacobian of one state is the matrix itself, in both modes.
    q0, qd0, qdd0 = Q[0].detach(), QD[0].detach(), QDD[0].detach()
    for jac in (torch.func.jacrev, torch.func.jacfwd):
        got = jac(lambda a: rt.inverse_dynamics(robot, a, qd0, qdd0))(q0)
        np.testing.assert_allclose(got.numpy(), robot.inverse_dynamics_derivatives(q0.numpy(), qd0.numpy(), qdd0.numpy())[0], rtol=1e-14, atol=1e-14)


def test_the_vmap_of_a_gradient_is_one_batched_call(monkeypatch):
    robot = robodyn.models.panda()
    calls = []
    evaluate = rt._ops.evaluate
    monkeypatch.setattr(
        rt._ops, "evaluate", lambda op, xs, **kw: calls.append((op.name, xs[0].shape, kw.get("which"))) or evaluate(op, xs, **kw)
    )
    Q, QD, QDD = (torch.from_numpy(a) for a in states(robot, (50,), seed=9))
    grads = torch.func.vmap(torch.func.grad(lambda *a: rt.inverse_dynamics(robot, *a).square().sum(), argnums=(0, 2)))(Q, QD, QDD)
    assert [c[:2] for c in calls] == [("inverse_dynamics", (50, 7))] * 2
    assert calls[1][2] == (True, False, True)  # only the derivatives asked for
    tau = robot.inverse_dynamics(Q.numpy(), QD.numpy(), QDD.numpy())
    np.testing.assert_allclose(grads[1].numpy(), 2 * np.einsum("bi,bij->bj", tau, robot.mass_matrix(Q.numpy())), rtol=1e-12)


def test_torch_compile_runs_the_functions_eagerly_with_the_same_results():
    robot = robodyn.models.puma560()
    q, qd, qdd = (torch.tensor(a, requires_grad=True) for a in states(robot, (8,), seed=10))

    def f(q, qd, qdd):
        return rt.inverse_dynamics(robot, q, qd, qdd), rt.mass_matrix(robot, q)

    compiled = torch.compile(f)
    want, got = f(q, qd, qdd), compiled(q, qd, qdd)
    assert all(torch.equal(a, b) for a, b in zip(got, want))
    g_want = torch.autograd.grad(want[0].sum() + want[1].sum(), (q, qd, qdd))
    got = compiled(q, qd, qdd)
    g_got = torch.autograd.grad(got[0].sum() + got[1].sum(), (q, qd, qdd))
    assert all(torch.equal(a, b) for a, b in zip(g_got, g_want))
    # Compiled code around the functions (its own kernels round as they like).
    around = torch.compile(lambda q: (rt.gravity_torques(robot, torch.sin(q)) ** 2).sum())
    torch.testing.assert_close(around(q), (rt.gravity_torques(robot, torch.sin(q)) ** 2).sum(), rtol=1e-13, atol=0)


def test_float32_computes_in_float64_and_casts_back_and_inputs_are_read_in_place():
    robot = robodyn.models.puma560()
    q, qd, qdd = states(robot, (3,), seed=11)
    q32 = torch.tensor(q, dtype=torch.float32, requires_grad=True)
    got = rt.inverse_dynamics(robot, q32, torch.tensor(qd, dtype=torch.float32), torch.tensor(qdd, dtype=torch.float32))
    assert got.dtype == torch.float32
    want = robot.inverse_dynamics(*(a.astype(np.float32).astype(np.float64) for a in (q, qd, qdd))).astype(np.float32)
    assert np.array_equal(got.detach().numpy(), want)
    got.sum().backward()
    assert q32.grad.dtype == torch.float32
    assert rt.inverse_dynamics(robot, q32, torch.tensor(qd), torch.tensor(qdd)).dtype == torch.float64
    assert rt.gravity_torques(robot, torch.zeros(6, dtype=torch.int64)).dtype == torch.get_default_dtype()
    # A contiguous float64 tensor is read without a copy; results wrap numpy's memory.
    t = torch.from_numpy(q)
    assert np.shares_memory(rt._numpy(t), q)
    assert rt.gravity_torques(robot, t).is_contiguous()


def test_second_derivatives_raise_not_implemented():
    robot = robodyn.models.puma560()
    q = torch.tensor(states(robot, seed=12)[0], requires_grad=True)
    (g,) = torch.autograd.grad(rt.gravity_torques(robot, q).sum(), q, create_graph=True)
    with pytest.raises(NotImplementedError, match="second derivatives"):
        g.sum().backward()
    with pytest.raises(NotImplementedError, match="second derivatives"):
        torch.func.hessian(lambda a: rt.mass_matrix(robot, a).sum())(q.detach())


def test_bad_arguments_raise_naming_them():
    robot = robodyn.models.puma560()
    z = torch.zeros(6, dtype=torch.float64)
    with pytest.raises(ValueError, match=r"qd: expected shape \(\.\.\., 6\), got \(5,\)"):
        rt.inverse_dynamics(robot, z, torch.zeros(5), z)
    with pytest.raises(ValueError, match="q, qd, tau: expected batch dimensions that broadcast"):
        rt.forward_dynamics(robot, torch.zeros(3, 6), torch.zeros(4, 6), z)
    with pytest.raises(ValueError, match="q: expected a tensor of real numbers, got dtype torch.complex"):
        rt.mass_matrix(robot, z + 1j)
    with pytest.raises(ValueError, match=r"q: expected a CPU tensor .* got a tensor on meta"):
        rt.gravity_torques(robot, torch.zeros(6, device="meta"))
    with pytest.raises(ValueError, match="link"):
        rt.forward_kinematics(robot, z, link="no_such_link")
    with pytest.raises(ValueError, match="frame"):
        rt.jacobian(robot, z, frame="elbow")
    with pytest.raises(ValueError, match="dt: expected a finite step > 0"):
        rt.step(robot, z, z, z, -0.1)
    with pytest.raises(ValueError, match="method"):
        rt.step(robot, z, z, z, 0.01, method="dopri5")
    with pytest.raises(TypeError, match="robot: expected a robodyn.Robot"):
        rt.gravity_torques(None, z)
    with pytest.raises(ValueError, match="row 1"):
        rt.gravity_torques(robot, torch.tensor([[0.0] * 6, [float("nan")] * 6]))
    # Array-likes are taken too.
    assert torch.equal(rt.gravity_torques(robot, [0.0] * 6), rt.gravity_torques(robot, z))


def test_a_gradient_reaches_a_network_before_the_dynamics():
    """A residual network corrects the commanded q̈; the loss compares the torque that
    inverse dynamics computes from the corrected q̈ with measured torques."""
    torch.manual_seed(0)
    robot = robodyn.models.puma560()
    Q, QD, QDD = (torch.from_numpy(a) for a in states(robot, (32,), seed=13))
    tau_measured = torch.from_numpy(robot.inverse_dynamics(Q.numpy(), QD.numpy(), 1.1 * QDD.numpy()))
    net = torch.nn.Sequential(torch.nn.Linear(18, 32), torch.nn.Tanh(), torch.nn.Linear(32, 6)).double()

    def loss():
        qdd = QDD + net(torch.cat([Q, QD, QDD], dim=-1))
        return (rt.inverse_dynamics(robot, Q, QD, qdd) - tau_measured).square().mean()

    first = loss()
    first.backward()
    assert all(p.grad is not None and p.grad.abs().max() > 0 for p in net.parameters())
    opt = torch.optim.Adam(net.parameters(), lr=1e-2)
    for _ in range(30):
        opt.zero_grad()
        value = loss()
        value.backward()
        opt.step()
    assert loss().item() < 0.5 * first.item()


# --------------------------------------------------------------------------------------
# floating robots: q of nq entries (the base quaternion normalised inside), v of nv

from autodiff_robots import FLOATING, floating_robot, floating_states, tangent_directions  # noqa: E402
from robodyn import _autodiff as _ops  # noqa: E402

FLOATING_CASES = {
    "inverse_dynamics": (3, lambda r, *x: rt.inverse_dynamics(r, *x), lambda r, *x: r.inverse_dynamics(*x)),
    "forward_dynamics": (3, lambda r, *x: rt.forward_dynamics(r, *x), lambda r, *x: r.forward_dynamics(*x)),
    "mass_matrix": (1, lambda r, q: rt.mass_matrix(r, q), lambda r, q: r.mass_matrix(q)),
    "gravity_torques": (1, lambda r, q: rt.gravity_torques(r, q), lambda r, q: r.gravity_torques(q)),
    "bias_torques": (2, lambda r, *x: rt.bias_torques(r, *x), lambda r, *x: r.bias_torques(*x)),
    "forward_kinematics_link": (
        1,
        lambda r, q: rt.forward_kinematics(r, q, link=r.link_names[-1]),
        lambda r, q: r.forward_kinematics(q, link=r.link_names[-1]),
    ),
    "jacobian_world": (
        1,
        lambda r, q: rt.jacobian(r, q, link=r.link_names[-1]),
        lambda r, q: r.jacobian(q, frame="world", link=r.link_names[-1]),
    ),
    "jacobian_local": (
        1,
        lambda r, q: rt.jacobian(r, q, frame="local", link=r.link_names[3]),
        lambda r, q: r.jacobian(q, frame="local", link=r.link_names[3]),
    ),
    "step_euler": (
        3,
        lambda r, *x: torch.cat(rt.step(r, *x, 0.01, method="euler"), dim=-1),
        lambda r, *x: np.concatenate(_ops.floating_step_values(r, *x, 0.01, "euler"), axis=-1),
    ),
    "step_rk4": (
        3,
        lambda r, *x: torch.cat(rt.step(r, *x, 0.01), dim=-1),
        lambda r, *x: np.concatenate(_ops.floating_step_values(r, *x, 0.01, "rk4"), axis=-1),
    ),
}


@pytest.fixture(scope="module", params=FLOATING)
def floating(request):
    return floating_robot(request.param)


@pytest.mark.parametrize("case", FLOATING_CASES)
def test_floating_gradcheck_backward_and_forward_mode(floating, case):
    k, f, _ = FLOATING_CASES[case]
    x = tuple(torch.tensor(a, requires_grad=True) for a in floating_states(floating, (2,), seed=len(case))[:k])
    assert gradcheck(lambda *a: f(floating, *a), x, check_forward_ad=True, check_batched_grad=False, atol=1e-5)


@pytest.mark.parametrize("case", FLOATING_CASES)
def test_floating_values_and_vmap_are_robodyns_bitwise(floating, case):
    k, f, ref = FLOATING_CASES[case]
    x, X = floating_states(floating, seed=3)[:k], floating_states(floating, (5,), seed=4)[:k]
    t = lambda a: tuple(torch.from_numpy(b) for b in a)  # noqa: E731
    assert np.array_equal(f(floating, *t(x)).numpy(), ref(floating, *x))
    assert np.array_equal(torch.func.vmap(lambda *a: f(floating, *a))(*t(X)).numpy(), ref(floating, *X))


def test_floating_backward_is_robodyns_tangent_derivative(floating):
    q, v, a = (torch.tensor(s, requires_grad=True) for s in floating_states(floating, seed=9))
    E = tangent_directions(q.detach().numpy())
    dq, dv = floating.inverse_dynamics_derivatives(q.detach().numpy(), v.detach().numpy(), a.detach().numpy())
    w = torch.from_numpy(np.random.default_rng(2).standard_normal(floating.nv))
    gq, gv = torch.autograd.grad(rt.inverse_dynamics(floating, q, v, a) @ w, (q, v))
    np.testing.assert_allclose(gq.numpy() @ E, w.numpy() @ dq, rtol=1e-12, atol=1e-12 * np.abs(dq).max())
    np.testing.assert_allclose(gv.numpy(), w.numpy() @ dv, rtol=1e-13, atol=1e-13)
    # a step's gradient: the simulator's step, through step_derivatives
    q1, v1 = rt.step(floating, q, v, a, 0.01, method="euler")
    sim = floating.simulate(q.detach().numpy(), v.detach().numpy(), 0.01, dt=0.01, torque=a.detach().numpy(), method="euler")
    assert np.array_equal(q1.detach().numpy(), sim.q[-1]) and np.array_equal(v1.detach().numpy(), sim.v[-1])
