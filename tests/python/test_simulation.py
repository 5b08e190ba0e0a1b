"""Simulation, trajectories, controllers and motor sizing from Python."""

import numpy as np
import pytest

import robodyn
from robodyn import control, models, trajectory
from robodyn.sizing import motor_sizing


def energy(robot, q, qd):
    return robot.kinetic_energy(q, qd) + robot.potential_energy(q)


def test_free_motion_conserves_energy_with_each_integrator():
    robot = models.double_pendulum()
    q0, qd0 = np.array([1.0, -0.5]), np.array([0.0, 2.0])
    e0 = energy(robot, q0, qd0)
    for method, dt, tol in [("rk4", 1e-3, 1e-8), ("dopri5", 1e-2, 1e-7), ("euler", 1e-4, 1e-2)]:
        res = robot.simulate(q0, qd0, 1.0, dt=dt, method=method, rtol=1e-10, atol=1e-10)
        assert res.q.shape == (len(res.t), 2) and res.tau.shape == res.q.shape
        e = energy(robot, res.q, res.qd)
        assert np.abs(e - e0).max() < tol * max(abs(e0), 1.0), method


def test_computed_torque_tracks_and_pd_gravity_holds():
    puma = models.puma560()
    q0, q1 = np.array(models.PUMA560_QZ), np.array(models.PUMA560_QN)
    traj = trajectory.quintic(q0, q1, 1.5)
    ctm = control.ComputedTorque(puma, traj, kp=100.0, kd=20.0)
    res = puma.simulate(q0, np.zeros(6), 1.5, dt=1e-3, torque=ctm)
    qref, _, _ = traj.sample(res.t)
    assert np.abs(res.q - qref).max() < 1e-6
    pd = control.PDGravity(puma, q1, kp=[50.0] * 6, kd=10.0)
    still = puma.simulate(q1, np.zeros(6), 0.5, torque=pd)
    assert np.abs(still.q - q1).max() < 1e-12
    np.testing.assert_allclose(pd.torque(0.0, q1, np.zeros(6)), puma.gravity_torques(q1), atol=1e-12)


def test_python_callable_and_array_torques():
    arm = models.two_link()
    hold = arm.gravity_torques([0.3, 0.2])
    res = arm.simulate([0.3, 0.2], [0, 0], 0.2, torque=hold)
    assert np.abs(res.q - [0.3, 0.2]).max() < 1e-12
    calls = []

    def tau(t, q, qd):
        calls.append(t)
        return arm.gravity_torques(q) - 2.0 * qd

    res2 = arm.simulate([0.3, 0.2], [1.0, 0.0], 0.1, dt=1e-2, torque=tau)
    assert len(calls) >= 4 * 10 and res2.q.shape == (11, 2)
    with pytest.raises(ValueError, match="torque"):
        arm.simulate([0, 0], [0, 0], 0.1, torque=lambda t, q, qd: [1.0])
    with pytest.raises(ValueError, match="method"):
        arm.simulate([0, 0], [0, 0], 0.1, method="leapfrog")
    with pytest.raises(ValueError, match="dt"):
        arm.simulate([0, 0], [0, 0], 0.1, dt=-1)


def test_progress_is_reported():
    seen = []
    models.two_link().simulate([0, 0], [0, 0], 0.5, dt=1e-3, progress=seen.append)
    assert seen[-1] == 1.0 and len(seen) <= 102 and seen == sorted(seen)
    models.two_link().simulate([0, 0], [0, 0], 0.01, progress=True)


def test_viscous_friction_slows_the_arm():
    puma = models.puma560()
    q0, qd0 = np.array(models.PUMA560_QN), np.full(6, 1.0)
    free = puma.simulate(q0, qd0, 0.5, torque=puma.gravity_torques(q0) * 0)
    rubbed = puma.simulate(q0, qd0, 0.5, friction=True)
    assert energy(puma, rubbed.q[-1], rubbed.qd[-1]) < energy(puma, free.q[-1], free.qd[-1]) - 1.0
    np.testing.assert_allclose(puma.friction_torques(np.zeros(6)), 0.0)
    f = puma.friction_torques(np.full(6, 0.5))
    assert np.all(f < 0)
    tau = puma.inverse_dynamics(q0, np.full(6, 0.5), np.zeros(6), friction=True)
    np.testing.assert_allclose(tau - puma.inverse_dynamics(q0, np.full(6, 0.5), np.zeros(6)), -f, atol=1e-12)


def test_trajectories_sample_scalars_and_arrays():
    for traj in [
        trajectory.quintic([0, 0], [1, 2], 2.0),
        trajectory.trapezoidal([0, 0], [1, 2], 2.0),
        trajectory.via_points([[0, 0], [0.5, 1.5], [1, 2]], [0, 1, 2]),
    ]:
        q, qd, qdd = traj.sample(0.7)
        Q, QD, QDD = traj.sample(np.array([0.0, 0.7, 2.0, 5.0]))
        np.testing.assert_allclose(Q[1], q)
        np.testing.assert_allclose(Q[0], [0, 0], atol=1e-15)
        np.testing.assert_allclose(Q[2], [1, 2], atol=1e-14)
        np.testing.assert_allclose(Q[3], [1, 2], atol=1e-14)
        np.testing.assert_allclose(QD[3], 0, atol=1e-14)
    with pytest.raises(ValueError, match="duration"):
        trajectory.quintic([0], [1], 0.0)


def test_motor_sizing_table():
    puma = models.puma560()
    traj = trajectory.quintic(models.PUMA560_QZ, models.PUMA560_QN, 2.0)
    t = np.linspace(0, 2, 401)
    q, qd, qdd = traj.sample(t)
    table = motor_sizing(puma, t, q, qd, qdd, torque_limits=[97.6, 186.4, 89.4, 24.2, 20.1, 21.3])
    tau = puma.inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(table.peak_torque, np.abs(tau).max(axis=0))
    assert np.all(table.rms_torque <= table.peak_torque + 1e-12)
    assert table.within_limits.all()
    tight = motor_sizing(puma, t, q, qd, qdd, torque_limits=10.0)
    assert not tight.within_limits[1]
    assert "q2" in tight.to_text() and "NO" in tight.to_text()


def test_forward_dynamics_with_friction_adds_the_friction_torque():
    puma = models.puma560()
    q, qd, tau = np.array(models.PUMA560_QN), np.full(6, 0.7), np.arange(6.0)
    for method in ["aba", "cholesky"]:
        with_f = puma.forward_dynamics(q, qd, tau, method=method, friction=True)
        by_hand = puma.forward_dynamics(q, qd, tau + puma.friction_torques(qd), method=method)
        np.testing.assert_allclose(with_f, by_hand, atol=1e-12)
        assert np.abs(with_f - puma.forward_dynamics(q, qd, tau, method=method)).max() > 1e-3


def test_exceptions_from_a_torque_callable_propagate_unchanged():
    arm = models.two_link()

    class Stop(Exception):
        pass

    for exc in (KeyboardInterrupt, SystemExit, Stop):
        def tau(t, q, qd, exc=exc):
            if t > 0.05:
                raise exc("from the torque law")
            return np.zeros(2)

        with pytest.raises(exc, match="from the torque law"):
            arm.simulate([0, 0], [0, 0], 1.0, dt=1e-2, torque=tau)


def test_errors_of_the_progress_callable_propagate():
    def progress(fraction):
        raise RuntimeError(f"progress broke at {fraction}")

    with pytest.raises(RuntimeError, match="progress broke"):
        models.two_link().simulate([0, 0], [0, 0], 0.1, dt=1e-3, progress=progress)


def test_progress_bar_shows_simulated_time_with_a_builtin_controller_off_the_gil(monkeypatch):
    import threading
    import time

    import robodyn._progress

    seen = []

    class Recorder:
        def __init__(self, t_final):
            self.t_final = t_final

        def __call__(self, t):
            seen.append(t)

    monkeypatch.setattr(robodyn._progress, "ProgressBar", Recorder)
    puma = models.puma560()
    q1 = np.array(models.PUMA560_QN)
    pd = control.PDGravity(puma, q1, kp=50.0, kd=10.0)
    box = {}
    # Long enough to take a good fraction of a second of wall time.
    run = threading.Thread(
        target=lambda: box.setdefault(
            "res", puma.simulate(q1, np.zeros(6), 400.0, dt=1e-3, torque=pd, progress=True, store_every=1000)
        )
    )
    ticks = 0
    run.start()
    while run.is_alive():
        time.sleep(0.002)
        ticks += 1
    run.join()
    res = box["res"]
    assert res.t[-1] == 400.0 and len(res.t) == 401
    # Simulated times (not fractions), increasing, ending at t_final.
    assert seen[-1] == 400.0 and seen == sorted(seen) and len(seen) >= 2
    assert any(1.0 < t < 400.0 for t in seen)
    # The main thread kept running while the loop ran: the GIL was free between reports
    # (held, the main thread would wake at most once per report).
    assert ticks > 3 * len(seen), (ticks, len(seen))


@pytest.mark.parametrize("kind", ["controller", "callable", "batch"])
def test_ctrl_c_stops_a_long_run(kind):
    import os
    import signal
    import threading
    import time

    puma = models.puma560()
    q1 = np.array(models.PUMA560_QN)
    # A process started in the background (`cmd &`, nohup, some CI runners) ignores SIGINT:
    # Python's own handler, which raises KeyboardInterrupt, is installed for the test.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    deadline = time.monotonic() + 20.0
    try:
        with pytest.raises(KeyboardInterrupt):
            if kind == "controller":
                pd = control.PDGravity(puma, q1, kp=50.0, kd=10.0)
                puma.simulate(q1, np.zeros(6), 1e4, dt=1e-3, torque=pd, store_every=10_000)
            elif kind == "callable":
                puma.simulate(q1, np.zeros(6), 1e4, dt=1e-3, torque=lambda t, q, qd: np.zeros(6),
                              store_every=10_000)
            else:
                # A batch of some seconds: it stops between stretches of rows.
                Q = np.random.default_rng(0).uniform(-1, 1, (6_000_000, 6))
                while time.monotonic() < deadline:
                    puma.forward_dynamics(Q, Q, Q)
                pytest.fail("no KeyboardInterrupt within 20 s of SIGINT")
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)


def test_the_ctrl_c_tests_pass_in_a_process_that_ignores_sigint():
    import os
    import signal
    import subprocess
    import sys

    def ignore_sigint():
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    here = os.path.abspath(__file__)
    run = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", f"{here}::test_ctrl_c_stops_a_long_run"],
        preexec_fn=ignore_sigint, capture_output=True, text=True, timeout=240,
    )
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    assert "3 passed" in run.stdout


def test_a_torque_table_shorter_than_the_intervals_raises():
    arm = models.two_link()
    with pytest.raises(ValueError, match=r"torque: expected a table of at least 10 rows .* got 5 rows"):
        arm.simulate([0, 0], [0, 0], 1.0, dt=0.1, torque=np.zeros((5, 2)))
    assert arm.simulate([0, 0], [0, 0], 1.0, dt=0.1, torque=np.zeros((10, 2))).q.shape == (11, 2)


def test_memory_is_stated_and_store_every_thins_the_samples():
    puma = models.puma560()
    with pytest.raises(MemoryError, match=r"needs \d+ bytes.*store_every"):
        puma.simulate(np.zeros(6), np.zeros(6), 1e4, dt=1e-7)
    full = puma.simulate(np.zeros(6), np.zeros(6), 0.1, dt=1e-3)
    thin = puma.simulate(np.zeros(6), np.zeros(6), 0.1, dt=1e-3, store_every=10)
    assert thin.q.shape == (11, 6)
    np.testing.assert_array_equal(thin.q, full.q[::10])
    np.testing.assert_array_equal(thin.t, full.t[::10])
    with pytest.raises(ValueError, match="store_every"):
        puma.simulate(np.zeros(6), np.zeros(6), 0.1, store_every=0)


def test_a_diverging_simulation_says_when():
    puma = models.puma560()
    pd = control.PDGravity(puma, np.zeros(6), kp=1e9, kd=0.0)
    with pytest.raises(ValueError, match=r"^the simulation diverged at t = [0-9.e-]+ s: .* is no longer finite"):
        puma.simulate(np.full(6, 0.1), np.zeros(6), 10.0, dt=1e-2, method="euler", torque=pd)


def test_a_tiny_dt_gives_a_short_message():
    with pytest.raises(ValueError, match="^dt:") as info:
        models.puma560().simulate(np.zeros(6), np.zeros(6), 1.0, dt=1e-300)
    assert len(str(info.value)) < 160 and "18446744073709551615" not in str(info.value)


def test_friction_with_the_adaptive_integrator_does_not_stall():
    puma = models.puma560()
    res = puma.simulate(models.PUMA560_QZ, np.zeros(6), 1.0, dt=1e-3, method="dopri5", friction=True)
    assert res.steps < 100_000 and np.isfinite(res.q).all()
    with pytest.raises(ValueError, match="friction_velocity"):
        puma.simulate(models.PUMA560_QZ, np.zeros(6), 1.0, dt=1e-3, method="dopri5", friction=True,
                      friction_velocity=0.0)


def test_large_batches_run_in_stretches_with_the_same_results():
    puma = models.puma560()
    rng = np.random.default_rng(1)
    Q, QD, X = (rng.uniform(-1, 1, (150_001, 6)) for _ in range(3))
    for call in (puma.inverse_dynamics, puma.forward_dynamics):
        full = call(Q, QD, X)
        for k in (0, 65_535, 65_536, 65_537, 131_072, 150_000):
            np.testing.assert_array_equal(full[k], call(Q[k], QD[k], X[k]))
    H = puma.mass_matrix(Q)
    np.testing.assert_array_equal(H[131_073], puma.mass_matrix(Q[131_073]))
    J = puma.jacobian(Q)
    np.testing.assert_array_equal(J[140_000], puma.jacobian(Q[140_000]))
    bad = X.copy()
    bad[70_001, 3] = np.nan
    with pytest.raises(ValueError, match="^row 70001: "):
        puma.forward_dynamics(Q, QD, bad)
