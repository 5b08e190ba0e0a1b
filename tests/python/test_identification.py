"""The inertial-parameter vector, the joint-torque regressor τ = Y·π and
robodyn.identification: base parameters, excitation trajectories, estimation."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import robodyn
from robodyn import identification, models

RNG = np.random.default_rng(1234)


def _robots():
    return [
        models.two_link(),
        models.puma560(),
        models.stanford(),
        models.panda(),
        models.cart_pendulum(),
        models.double_pendulum(),
    ]


def _states(n: int, count: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    return (
        rng.uniform(-3, 3, (count, n)),
        rng.uniform(-2, 2, (count, n)),
        rng.uniform(-2, 2, (count, n)),
    )


def _with_drives(robot, seed=0):
    n = robot.n
    pi = robot.inertial_parameters(friction=True, motor_inertia=True)
    pi[10 * n :] = np.random.default_rng(seed).uniform(0.05, 0.8, 3 * n)
    return robot.with_inertial_parameters(pi, friction=True, motor_inertia=True)


@pytest.mark.parametrize("friction", [False, True])
@pytest.mark.parametrize("motor_inertia", [False, True])
def test_regressor_times_parameters_is_inverse_dynamics(friction, motor_inertia):
    for robot in _robots():
        robot = _with_drives(robot)
        n = robot.n
        q, qd, qdd = _states(n, 20)
        pi = robot.inertial_parameters(friction=friction, motor_inertia=motor_inertia)
        y = robot.regressor(q, qd, qdd, friction=friction, motor_inertia=motor_inertia)
        assert y.shape == (20, n, pi.shape[0])
        tau = robot.inverse_dynamics(q, qd, qdd, friction=friction)
        if not motor_inertia:
            # the drives' reflected inertia is in τ but not in the layout: take it out
            tau = tau - robot.armature * qdd
        np.testing.assert_allclose(y @ pi, tau, rtol=1e-10, atol=1e-10 * np.abs(tau).max())


def test_batch_rows_equal_single_states_and_stack():
    robot = models.panda()
    q, qd, qdd = _states(robot.n, 9, seed=3)
    y = robot.regressor(q, qd, qdd, friction=True)
    for k in range(9):
        np.testing.assert_array_equal(y[k], robot.regressor(q[k], qd[k], qdd[k], friction=True))
    stack = robot.regressor_stack(q, qd, qdd, friction=True)
    assert stack.shape == (9 * robot.n, y.shape[2])
    np.testing.assert_array_equal(stack, y.reshape(-1, y.shape[2]))
    # a single state stacks to itself; non-contiguous input is read correctly
    np.testing.assert_array_equal(robot.regressor_stack(q[0], qd[0], qdd[0]), robot.regressor(q[0], qd[0], qdd[0]))
    qf = np.asfortranarray(q)
    np.testing.assert_array_equal(robot.regressor(qf, qd, qdd, friction=True), y)
    # a batch for the worker threads (four states per kernel call), every extra column, a
    # joint at rest (Coulomb column 0), and an error naming its row
    q, qd, qdd = _states(robot.n, 70, seed=4)
    qd[5, 2] = 0.0
    y = robot.regressor(q, qd, qdd, friction=True, motor_inertia=True)
    for k in (0, 5, 63, 69):
        np.testing.assert_array_equal(y[k], robot.regressor(q[k], qd[k], qdd[k], friction=True, motor_inertia=True))
    assert y[5, 2, -robot.n + 2] == 0.0 and abs(y[6, 2, -robot.n + 2]) == 1.0
    q[66, 1] = np.nan
    with pytest.raises(ValueError, match="row 66.*q"):
        robot.regressor(q, qd, qdd)


def test_inertial_parameters_layout_and_round_trip():
    robot = models.two_link(m1=2.0, m2=1.5, l1=1.0, l2=0.8)
    pi = robot.inertial_parameters()
    assert pi.shape == (20,)
    assert pi[0] == 2.0 and pi[10] == 1.5
    assert robot.inertial_parameters(friction=True).shape == (24,)
    assert robot.inertial_parameters(motor_inertia=True, friction=True).shape == (26,)
    same = robot.with_inertial_parameters(pi)
    np.testing.assert_array_equal(same.inertial_parameters(), pi)
    assert same == robot
    # the new robot survives pickling (its recipe includes the parameters)
    import pickle

    heavy = robot.with_inertial_parameters(2 * pi)
    again = pickle.loads(pickle.dumps(heavy))
    np.testing.assert_array_equal(again.inertial_parameters(), 2 * pi)
    q = np.array([0.3, -0.2])
    np.testing.assert_allclose(again.gravity_torques(q), 2 * robot.gravity_torques(q), rtol=1e-12)


def test_invalid_parameter_vectors():
    robot = models.two_link()
    pi = robot.inertial_parameters()
    with pytest.raises(ValueError, match=r"pi: expected shape \(20,\)"):
        robot.with_inertial_parameters(pi[:5])
    bad = pi.copy()
    bad[10] = -1.0
    with pytest.raises(ValueError, match="mass"):
        robot.with_inertial_parameters(bad)
    bad = pi.copy()
    bad[2] = np.nan
    with pytest.raises(ValueError, match="pi"):
        robot.with_inertial_parameters(bad)
    with pytest.raises(ValueError, match="expected shape"):
        robot.with_inertial_parameters(np.tile(pi, (2, 1)))
    # not physical (a negative moment of inertia): accepted, with a warning
    bad = pi.copy()
    bad[19] = -5.0
    with pytest.warns(Warning, match="not a physical body"):
        r2 = robot.with_inertial_parameters(bad)
    assert r2.inertial_parameters()[19] == -5.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        robot.with_inertial_parameters(pi)


def test_regressor_input_errors():
    robot = models.puma560()
    with pytest.raises(ValueError, match="q"):
        robot.regressor(np.zeros(5), np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match="qd"):
        robot.regressor(np.zeros((3, 6)), np.zeros((4, 6)), np.zeros((3, 6)))
    with pytest.raises(ValueError, match="qdd"):
        robot.regressor(np.zeros(6), np.zeros(6), np.full(6, np.inf))
    with pytest.raises(TypeError):
        robot.regressor(["a"] * 6, np.zeros(6), np.zeros(6))


# --------------------------------------------------------------------------------------
# Pinocchio's computeJointTorqueRegressor on example-robot-data's URDFs


@pytest.mark.parametrize("name", ["ur5", "panda", "talos_left_arm"])
def test_regressor_equals_pinocchio(name):
    pytest.importorskip("pinocchio")
    tp = pytest.importorskip("test_pinocchio")
    import pinocchio as pin

    robot, ref = tp._load(name)
    m = ref.model
    Q, QD, QDD, _ = tp.states(name, robot.n)
    body_of = [m.getJointId(j) for j in robot.joint_names]
    for k in range(10):
        y = robot.regressor(Q[k], QD[k], QDD[k])
        yp = np.asarray(pin.computeJointTorqueRegressor(m, ref.data, ref.q(Q[k]), ref.v(QD[k]), ref.v(QDD[k])))
        expected = np.zeros_like(y)
        for j, jid in enumerate(body_of):
            expected[:, 10 * j : 10 * j + 10] = yp[ref.iv][:, 10 * (jid - 1) : 10 * jid]
        tp.assert_close(y, expected, f"{name} regressor, state {k}")
    # the parameter vectors agree too (body by body)
    pi = robot.inertial_parameters()
    for j, jid in enumerate(body_of):
        tp.assert_close(pi[10 * j : 10 * j + 10], m.inertias[jid].toDynamicParameters(), f"{name} π of {jid}")


# --------------------------------------------------------------------------------------
# base parameters


def test_two_link_base_parameters_have_the_closed_form():
    # Planar 2R arm with gravity in its plane: six base parameters,
    # Izz1 + m2·l1², mx1 + m2·l1, my1, mx2, my2, Izz2 (Khalil & Dombre 2002, §12.4).
    l1 = 0.7
    robot = models.two_link(m1=1.3, m2=0.9, l1=l1, l2=0.6)
    base = identification.base_parameters(robot)
    names = base.standard_names
    kept = [names[i] for i in base.independent]
    assert kept == ["mx[q1]", "my[q1]", "Izz[q1]", "mx[q2]", "my[q2]", "Izz[q2]"]
    m2 = names.index("m[q2]")
    col = base.beta[:, m2]
    np.testing.assert_allclose(col[kept.index("Izz[q1]")], l1**2, rtol=1e-9)
    np.testing.assert_allclose(col[kept.index("mx[q1]")], l1, rtol=1e-9)
    assert np.count_nonzero(col) == 2
    # the other standard parameters have no effect
    assert set(base.dependent) - {m2} == set(base.unidentifiable)
    assert base.names[kept.index("Izz[q1]")] == f"Izz[q1] + {l1**2:.6g}·m[q2]"
    # the base regressor reproduces the torque: Y·π = Y_b·β·π
    q, qd, qdd = _states(2, 10)
    pi = robot.inertial_parameters()
    y = robot.regressor(q, qd, qdd)
    np.testing.assert_allclose(base.regressor(y) @ base.from_standard(pi), y @ pi, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(base.from_standard(base.to_standard(base.from_standard(pi))), base.from_standard(pi))


@pytest.mark.parametrize("robot", [models.puma560(), models.panda(), models.stanford()], ids=lambda r: r.name)
def test_base_regressor_has_full_rank_and_reproduces_torques(robot):
    base = identification.base_parameters(robot, friction=True, motor_inertia=True)
    q, qd, qdd = _states(robot.n, 60, seed=9)
    y = robot.regressor_stack(q, qd, qdd, friction=True, motor_inertia=True)
    yb = base.regressor(y)
    assert np.linalg.matrix_rank(yb) == base.count == np.linalg.matrix_rank(y)
    pi = _with_drives(robot).inertial_parameters(friction=True, motor_inertia=True)
    np.testing.assert_allclose(yb @ base.from_standard(pi), y @ pi, rtol=1e-9, atol=1e-9 * np.abs(y @ pi).max())


# --------------------------------------------------------------------------------------
# estimation and excitation


def test_noiseless_identification_recovers_the_base_parameters():
    robot = _with_drives(models.puma560(), seed=4)
    base = identification.base_parameters(robot, friction=True, motor_inertia=True)
    q, qd, qdd = _states(robot.n, 200, seed=5)
    tau = robot.inverse_dynamics(q, qd, qdd, friction=True)
    est = identification.identify(robot, q, qd, qdd, tau, base=base)
    truth = base.from_standard(robot.inertial_parameters(friction=True, motor_inertia=True))
    np.testing.assert_allclose(est.parameters, truth, rtol=1e-8, atol=1e-8 * np.abs(truth).max())
    assert np.all(est.rms < 1e-8)
    np.testing.assert_allclose(est.predict(robot, q, qd, qdd), tau, atol=1e-8)


def test_identify_by_default_fits_the_robots_own_inverse_dynamics():
    # The Puma 560 reflects motor inertia G²·Jm into H: the default model includes it.
    puma = models.puma560()
    q, qd, qdd = _states(puma.n, 120, seed=7)
    tau = puma.inverse_dynamics(q, qd, qdd)
    est = identification.identify(puma, q, qd, qdd, tau)
    assert est.base.motor_inertia and not est.base.friction
    assert np.all(est.rms < 1e-9 * np.abs(tau).max())
    # Without it, the fit cannot follow the torques (the old default's 0.8 N·m residual).
    without = identification.identify(puma, q, qd, qdd, tau, motor_inertia=False)
    assert without.rms.max() > 1e-2
    # A robot without motors: no motor-inertia columns by default.
    arm = models.two_link()
    assert not identification.base_parameters(arm).motor_inertia
    assert identification.base_parameters(arm, motor_inertia=True).motor_inertia


def test_noisy_identification_is_within_its_standard_deviations():
    robot = models.two_link()
    base = identification.base_parameters(robot)
    q, qd, qdd = _states(2, 2000, seed=6)
    tau = robot.inverse_dynamics(q, qd, qdd)
    rng = np.random.default_rng(7)
    noise = np.array([0.05, 0.5])  # joint 2 much noisier than joint 1
    noisy = tau + rng.standard_normal(tau.shape) * noise
    truth = base.from_standard(robot.inertial_parameters())
    for weights in (None, "joint"):
        est = identification.identify(robot, q, qd, qdd, noisy, base=base, weights=weights)
        z = (est.parameters - truth) / est.std
        assert np.all(np.abs(z) < 5), (weights, z)
        np.testing.assert_allclose(est.rms, noise, rtol=0.1)
    ols = identification.identify(robot, q, qd, qdd, noisy, base=base)
    wls = identification.identify(robot, q, qd, qdd, noisy, base=base, weights="joint")
    # weighting by the joints' noise shrinks the uncertainty of what joint 1 measures well
    assert wls.std[base.names.index("Izz[q2]")] < ols.std[base.names.index("Izz[q2]")]


def test_pseudo_inertia_of_point_masses_and_its_inverse():
    # a point mass m at r: J = m·[r; 1][r; 1]ᵀ, I = m(|r|²·1 − r rᵀ)
    m, r = 2.0, np.array([0.3, -0.2, 0.5])
    inertia = m * (r @ r * np.eye(3) - np.outer(r, r))
    body = np.array([m, *(m * r), inertia[0, 0], inertia[0, 1], inertia[1, 1], inertia[0, 2], inertia[1, 2], inertia[2, 2]])
    rr = np.append(r, 1.0)
    np.testing.assert_allclose(identification.pseudo_inertia(body), m * np.outer(rr, rr), atol=1e-14)
    stack = np.stack([body, 2 * body])
    np.testing.assert_allclose(identification._body_parameters(identification.pseudo_inertia(stack)), stack, atol=1e-14)
    # a thin rod's tensor with principal moments 1, 1, 3 breaks the triangle inequality: J ⋡ 0
    bad = np.array([1.0, 0, 0, 0, 1.0, 0, 1.0, 0, 0, 3.0])
    assert np.linalg.eigvalsh(identification.pseudo_inertia(bad)).min() < 0
    with pytest.raises(ValueError, match="body"):
        identification.pseudo_inertia(np.zeros(9))


def _physical_prior(robot, seed):
    """The robot's parameters perturbed and made physical: a prior that is not the truth."""
    n = robot.n
    pi = robot.inertial_parameters(motor_inertia=True)
    j = identification.pseudo_inertia(pi[: 10 * n].reshape(n, 10))
    lam, vec = np.linalg.eigh(j)
    rng = np.random.default_rng(seed)
    lam = np.maximum(lam, 1e-3) * rng.uniform(0.7, 1.3, lam.shape)
    pi[: 10 * n] = identification._body_parameters((vec * lam[:, None, :]) @ np.swapaxes(vec, 1, 2)).ravel()
    pi[10 * n :] = np.abs(pi[10 * n :]) * rng.uniform(0.7, 1.3, n)
    return pi


@pytest.mark.parametrize("noise", [0.0, 0.02])
def test_physical_estimate_is_consistent_and_its_base_parameters_near_least_squares(noise):
    pytest.importorskip("scipy")
    # Panda (published, physically consistent parameters) with drives
    robot = models.panda()
    assert robot.check_physical() == []
    base = identification.base_parameters(robot, motor_inertia=True)
    q, qd, qdd = _states(robot.n, 300, seed=11)
    tau = robot.inverse_dynamics(q, qd, qdd)
    rng = np.random.default_rng(12)
    noisy = tau + rng.standard_normal(tau.shape) * noise * np.abs(tau).max(axis=0)
    prior = _physical_prior(robot, 13)
    est = identification.identify(robot, q, qd, qdd, noisy, base=base, physical=True, prior=prior)
    assert est.standard is not None and est.physical is not None
    found = robot.with_inertial_parameters(est.standard, motor_inertia=True)
    assert found.check_physical() == []
    n = robot.n
    assert np.linalg.eigvalsh(identification.pseudo_inertia(est.standard[: 10 * n].reshape(n, 10))).min() >= 0
    np.testing.assert_allclose(est.physical, base.from_standard(est.standard))
    scale = np.abs(est.parameters).max()
    if noise == 0.0:
        # the truth is consistent: the least-squares estimate is reached exactly
        np.testing.assert_allclose(est.physical, est.parameters, rtol=1e-6, atol=1e-7 * scale)
    else:
        # the truth is a consistent point: the nearest one, in the metric of the estimate's
        # covariance, is no farther from the estimate than the truth
        truth = base.from_standard(robot.inertial_parameters(motor_inertia=True))
        w = np.linalg.inv(est.covariance)

        def distance(x):
            return float((x - est.parameters) @ w @ (x - est.parameters))

        assert distance(est.physical) < 0.5 * distance(truth)
        assert np.all(np.abs(est.physical - est.parameters) < 0.02 * scale)
    # and it predicts the torques nearly as the least-squares estimate does
    pred = found.inverse_dynamics(q, qd, qdd)
    gap = np.sqrt(np.mean((pred - est.predict(robot, q, qd, qdd)) ** 2, axis=0))
    assert np.all(gap < 2 * noise * np.abs(tau).max(axis=0) + 1e-6)


def test_physical_estimate_repairs_a_nonphysical_fit():
    pytest.importorskip("scipy")
    # The Puma 560's published parameters break the triangle inequality (link 1 has only
    # an Izz); the least-squares estimate of noiseless data is those parameters' base
    # projection, and the nearest physical point is found instead.
    puma = models.puma560()
    assert puma.check_physical() != []
    base = identification.base_parameters(puma, motor_inertia=True)
    q, qd, qdd = _states(6, 200, seed=14)
    tau = puma.inverse_dynamics(q, qd, qdd)
    est = identification.identify(puma, q, qd, qdd, tau + 0.01 * RNG.standard_normal(tau.shape), base=base, physical=True)
    assert puma.with_inertial_parameters(est.standard, motor_inertia=True).check_physical() == []
    rel = np.abs(est.physical - est.parameters) / np.abs(est.parameters).max()
    assert np.all(rel < 0.05)


def test_physical_parameters_errors():
    pytest.importorskip("scipy")
    robot = models.two_link()
    base = identification.base_parameters(robot)
    with pytest.raises(ValueError, match="estimate"):
        identification.physical_parameters(robot, base, np.zeros(base.count + 1))
    with pytest.raises(ValueError, match="covariance"):
        identification.physical_parameters(robot, base, np.zeros(base.count), np.eye(2))
    with pytest.raises(ValueError, match="prior"):
        identification.physical_parameters(robot, base, np.zeros(base.count), prior=np.zeros(3))


def test_identify_errors():
    robot = models.two_link()
    q, qd, qdd = _states(2, 3)
    with pytest.raises(ValueError, match="tau"):
        identification.identify(robot, q, qd, qdd, np.zeros((3, 3)))
    with pytest.raises(ValueError, match="samples"):
        identification.identify(robot, q, qd, qdd, np.zeros((3, 2)))
    with pytest.raises(ValueError, match="weights"):
        identification.identify(robot, *_states(2, 50), np.zeros((50, 2)), weights="bad")


def test_excitation_trajectory_respects_limits_and_excites():
    pytest.importorskip("scipy")
    robot = models.two_link()
    traj = identification.excitation_trajectory(
        robot, period=4.0, harmonics=3, qlim=[[-1.5, -2.0], [1.5, 2.0]], qdlim=2.0, qddlim=8.0, samples=60, maxiter=60
    )
    t = np.linspace(0, 8, 801)
    q, qd, qdd = traj.sample(t)
    assert q.shape == (801, 2)
    tol = 1e-3  # the limits hold on a fine grid; between its instants within much less than this
    assert np.all(q >= np.array([-1.5, -2.0]) * (1 + tol)) and np.all(q <= np.array([1.5, 2.0]) * (1 + tol))
    assert np.all(np.abs(qd) <= 2.0 * (1 + tol)) and np.all(np.abs(qdd) <= 8.0 * (1 + tol))
    # periodic, and the derivatives are those of q
    np.testing.assert_allclose(traj.sample(0.3)[0], traj.sample(4.3)[0], atol=1e-12)
    h = 1e-5
    np.testing.assert_allclose((traj.sample(1.0 + h)[0] - traj.sample(1.0 - h)[0]) / (2 * h), traj.sample(1.0)[1], atol=1e-6)
    np.testing.assert_allclose((traj.sample(1.0 + h)[1] - traj.sample(1.0 - h)[1]) / (2 * h), traj.sample(1.0)[2], atol=1e-5)
    # the optimisation improved on its start and the design identifies the arm
    assert np.isfinite(traj.condition) and traj.condition < 1e3
    tau = robot.inverse_dynamics(q, qd, qdd)
    est = identification.identify(robot, q, qd, qdd, tau)
    truth = est.base.from_standard(robot.inertial_parameters())
    np.testing.assert_allclose(est.parameters, truth, rtol=1e-8, atol=1e-8)


def test_excitation_drives_a_simulation():
    pytest.importorskip("scipy")
    robot = models.two_link()
    traj = identification.excitation_trajectory(robot, period=2.0, harmonics=2, samples=30, maxiter=20)
    q0, qd0, _ = traj.sample(0.0)
    res = robot.simulate(q0, qd0, 1.0, dt=1e-3, torque=traj.computed_torque(robot, 100.0, 20.0), method="rk4")
    qd_ref = traj.sample(res.t)[0]
    assert np.max(np.abs(res.q - qd_ref)) < 1e-6
    res2 = robot.simulate(q0, qd0, 0.5, dt=1e-3, torque=traj.torque(robot), method="rk4")
    assert np.max(np.abs(res2.q - traj.sample(res2.t)[0])) < 1e-5


def test_excitation_errors():
    pytest.importorskip("scipy")
    robot = models.two_link()
    with pytest.raises(ValueError, match="period"):
        identification.excitation_trajectory(robot, period=-1.0, harmonics=2)
    with pytest.raises(ValueError, match="harmonics"):
        identification.excitation_trajectory(robot, period=1.0, harmonics=0)


def test_module_is_exported():
    assert robodyn.identification is identification


def test_worked_example_runs():
    pytest.importorskip("scipy")
    import os
    import runpy

    from robodyn import identification_demo

    path = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "identify_puma.py")
    example = runpy.run_path(path)  # not as __main__: defines, runs nothing
    assert example["identification_demo"] is identification_demo
    exp = identification_demo.run(quick=True)
    truth, est = exp.truth, exp.estimate
    # noisy data: each estimate within a few standard deviations of the truth
    assert np.all(np.abs(est.parameters - truth) < 5 * est.std + 1e-6 * np.abs(truth).max())
    # the estimate predicts another trajectory's torques to well under the noise
    assert np.all(exp.validation_rms < exp.noise)
    assert np.all(exp.validation_relative < 0.02)
    assert "largest |estimate − true|/σ" in exp.report()


def _numbers(line: str) -> np.ndarray:
    return np.array([float(x) for x in line.split(":", 1)[1].split()])


def test_demo_identify_prints_a_good_estimate(tmp_path):
    pytest.importorskip("scipy")
    import re
    import subprocess
    import sys

    cmd = [sys.executable, "-m", "robodyn", "demo", "identify", "--quick", "--seed", "3"]
    picture = tmp_path / "identify.png"
    try:
        import matplotlib  # noqa: F401

        cmd += ["--picture", str(picture)]
    except ImportError:
        picture = None
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    out = run.stdout
    lines = out.splitlines()
    count = int(re.search(r"Puma 560: (\d+) base parameters of 66 standard ones", out).group(1))
    # the table: one row per base parameter, true, estimate, σ, z-score
    start = next(i for i, line in enumerate(lines) if line.startswith("base parameter"))
    rows = [line.split()[-4:] for line in lines[start + 1 : start + 1 + count]]
    true, estimate, std, z = (np.array([float(r[k]) for r in rows]) for k in range(4))
    assert count > 30 and np.all(std > 0)
    big = std > 2e-3  # where the five printed decimals leave the ratio accurate to 1%
    assert big.sum() > 5
    np.testing.assert_allclose(z[big], ((estimate - true) / std)[big], atol=0.01 + 0.01 * np.abs(z).max())
    # within a few σ of the truth (rounding of the printed numbers allowed for)
    assert np.all(np.abs(estimate - true) <= 5 * std + 2e-5)
    assert float(re.search(r"largest \|estimate − true\|/σ: ([0-9.]+)", out).group(1)) < 5
    noise = _numbers(next(line for line in lines if line.startswith("torque noise")))
    err = _numbers(next(line for line in lines if "rms torque prediction error" in line))
    rel = _numbers(next(line for line in lines if "relative to the rms torque" in line))
    assert len(noise) == len(err) == len(rel) == 6
    assert np.all(err < noise) and np.all(rel < 2.0)
    if picture is not None:
        assert picture.stat().st_size > 1000


def test_demo_identify_refuses_bad_options():
    from robodyn.cli import main

    assert main(["demo", "identify", "--noise", "-1"]) == 2


def test_a_floating_robot_is_identified_from_its_base_wrench_and_joint_torques():
    # The Panda through its URDF, whose root link carries the base body's parameters.
    robot = robodyn.FloatingRobot(robodyn.Robot.from_urdf_string(models.panda().to_urdf()))
    names = identification.parameter_names(robot, motor_inertia=True)
    assert names[:2] == ["m[root_joint]", "mx[root_joint]"] and len(names) == robot.inertial_parameters(motor_inertia=True).size
    assert "Ia[root_joint]" not in names
    base = identification.base_parameters(robot, motor_inertia=True)
    assert 0 < base.count < len(names)
    q, v, a = identification._random_states(robot, 120, np.random.default_rng(3))
    assert q.shape == (120, robot.nq) and v.shape == (120, robot.nv)
    tau = robot.inverse_dynamics(q, v, a)
    truth = base.from_standard(robot.inertial_parameters(motor_inertia=True))
    est = identification.identify(robot, q, v, a, tau, base=base)
    np.testing.assert_allclose(est.parameters, truth, rtol=1e-7, atol=1e-9 * np.abs(truth).max())
    # The base rows alone (a force plate's wrench) already fix the base body's mass.
    assert est.rms.shape == (robot.nv,) and np.all(est.rms < 1e-8 * np.abs(tau).max())
    pytest.importorskip("scipy")
    phys = identification.identify(robot, q, v, a, tau, base=base, physical=True)
    found = robot.with_inertial_parameters(phys.standard, motor_inertia=True)
    assert found.fixed_base.check_physical() == []
    np.testing.assert_allclose(phys.physical, truth, rtol=1e-5, atol=1e-6 * np.abs(truth).max())
    with pytest.raises(ValueError, match="q: expected shape"):
        identification.identify(robot, v, v, a, tau, base=base)
    with pytest.raises(ValueError, match="fixed-base"):
        identification.excitation_trajectory(robot, period=10.0, harmonics=3)
