"""The Python surface: shapes, batches, errors, models, the command line."""

import math
import os
import platform
import subprocess
import sys
import warnings

import numpy as np
import pytest

import robodyn
from robodyn import DHLink, Robot, models

ROBOTS = ["two_link", "puma560", "stanford", "panda", "cart_pendulum", "double_pendulum"]


def states(robot, n_states, seed=0):
    rng = np.random.default_rng(seed)
    n = robot.n
    return rng.uniform(-2, 2, (n_states, n)), rng.uniform(-1, 1, (n_states, n)), rng.uniform(-1, 1, (n_states, n))


@pytest.mark.parametrize("name", ROBOTS)
def test_batched_calls_equal_single_calls(name):
    robot = models.by_name(name)
    Q, QD, QDD = states(robot, 7)
    n = robot.n
    checks = [
        (robot.forward_kinematics(Q), lambda k: robot.forward_kinematics(Q[k]), (4, 4)),
        (robot.link_poses(Q), lambda k: robot.link_poses(Q[k]), (len(robot.link_names), 4, 4)),
        (robot.jacobian(Q), lambda k: robot.jacobian(Q[k]), (6, n)),
        (robot.jacobian(Q, frame="tool"), lambda k: robot.jacobian(Q[k], frame="tool"), (6, n)),
        (robot.inverse_dynamics(Q, QD, QDD), lambda k: robot.inverse_dynamics(Q[k], QD[k], QDD[k]), (n,)),
        (robot.mass_matrix(Q), lambda k: robot.mass_matrix(Q[k]), (n, n)),
        (robot.coriolis_matrix(Q, QD), lambda k: robot.coriolis_matrix(Q[k], QD[k]), (n, n)),
        (robot.gravity_torques(Q), lambda k: robot.gravity_torques(Q[k]), (n,)),
        (robot.forward_dynamics(Q, QD, QDD), lambda k: robot.forward_dynamics(Q[k], QD[k], QDD[k]), (n,)),
        (robot.kinetic_energy(Q, QD), lambda k: robot.kinetic_energy(Q[k], QD[k]), ()),
        (robot.potential_energy(Q), lambda k: robot.potential_energy(Q[k]), ()),
    ]
    for batch, single, shape in checks:
        assert batch.shape == (7,) + shape
        for k in range(7):
            np.testing.assert_allclose(batch[k], single(k), rtol=0, atol=1e-12)


def test_large_batch_runs_in_parallel_and_matches():
    robot = models.panda()
    Q, QD, QDD = states(robot, 5000, seed=3)
    tau = robot.inverse_dynamics(Q, QD, QDD)
    for k in [0, 1234, 4999]:
        np.testing.assert_allclose(tau[k], robot.inverse_dynamics(Q[k], QD[k], QDD[k]), rtol=0, atol=1e-12)
    qdd = robot.forward_dynamics(Q, QD, tau)
    np.testing.assert_allclose(qdd, QDD, atol=1e-8)


def test_batched_friction_and_methods_equal_single_calls():
    robot = models.puma560()
    Q, QD, QDD = states(robot, 9, seed=5)
    tau = robot.inverse_dynamics(Q, QD, QDD, friction=True)
    chol = robot.forward_dynamics(Q, QD, tau, method="cholesky", friction=True)
    for k in range(9):
        np.testing.assert_allclose(tau[k], robot.inverse_dynamics(Q[k], QD[k], QDD[k], friction=True), rtol=0, atol=1e-12)
        np.testing.assert_allclose(chol[k], QDD[k], rtol=0, atol=1e-8)
    # Friction changes the torques (the Puma's joints have viscous and Coulomb friction).
    assert np.abs(tau - robot.inverse_dynamics(Q, QD, QDD)).min() > 1e-6


def test_any_memory_layout_and_dtype():
    robot = models.puma560()
    Q, QD, QDD = states(robot, 4)
    ref = robot.inverse_dynamics(Q, QD, QDD)
    fortran = np.asfortranarray(Q)
    strided = np.zeros((4, 12))
    strided[:, ::2] = Q
    np.testing.assert_array_equal(robot.inverse_dynamics(fortran, QD, QDD), ref)
    np.testing.assert_array_equal(robot.inverse_dynamics(strided[:, ::2], QD, QDD), ref)
    np.testing.assert_allclose(robot.gravity_torques(Q.astype(np.float32)[0]), robot.gravity_torques(Q.astype(np.float32).astype(float)[0]))
    assert robot.gravity_torques([0, 0, 0, 0, 0, 0]).dtype == np.float64
    assert robot.gravity_torques([0, 0, 0, 0, 0, 0]).flags.writeable


def test_puma560_gravity_torques_at_qn_match_corke():
    # Corke's published gravload(qn) for his Puma 560 model (Robotics Toolbox).
    g = models.puma560().gravity_torques(models.PUMA560_QN)
    np.testing.assert_allclose(g, [0, 31.6399, 6.0351, 0, 0.0283, 0], atol=5e-5)


def test_tool_wrench_and_static_torques():
    robot = models.puma560()
    q = np.array(models.PUMA560_QN)
    w = np.array([1.0, -2.0, 3.0, 0.1, 0.2, -0.3])
    J = robot.jacobian(q)
    np.testing.assert_allclose(robot.static_torques(q, w), J.T @ w, atol=1e-14)
    tau0 = robot.inverse_dynamics(q, np.zeros(6), np.zeros(6))
    np.testing.assert_allclose(robot.inverse_dynamics(q, np.zeros(6), np.zeros(6), f_tip=w) - tau0, J.T @ w, atol=1e-12)


def test_payload_at_the_limit():
    robot = models.puma560()
    q = np.array(models.PUMA560_QN)
    limits = np.array([97.6, 186.4, 89.4, 24.2, 20.1, 21.3])
    m = robot.max_payload(q, torque_limits=limits)
    tau = robot.gravity_torques(q) + robot.static_torques(q, [0, 0, m * 9.81, 0, 0, 0])
    assert np.all(np.abs(tau) <= limits + 1e-9)
    assert np.isclose(np.max(np.abs(tau) / limits), 1.0)


def test_lagrangian_formulations_agree():
    robot = models.stanford()
    Q, QD, _ = states(robot, 3)
    for method in ["trace", "jacobian"]:
        H, h, G = robodyn.lagrangian.equations_of_motion(robot, Q, QD, method=method)
        assert H.shape == (3, 6, 6) and h.shape == (3, 6)
        np.testing.assert_allclose(H, robot.mass_matrix(Q), atol=1e-9)
        np.testing.assert_allclose(G, robot.gravity_torques(Q), atol=1e-9)
        C = robot.coriolis_matrix(Q, QD)
        np.testing.assert_allclose(h, np.einsum("kij,kj->ki", C, QD), atol=1e-9)


def test_from_dh_in_python_matches_builtin_two_link():
    l = 0.7
    links = [DHLink(a=l, mass=1.0, com=(-l / 2, 0, 0), inertia=[0, l * l / 12, l * l / 12]) for _ in range(2)]
    robot = Robot.from_dh(links, gravity=[0, -9.81, 0])
    ref = models.two_link(l1=l, l2=l)
    q = np.array([0.4, -0.9])
    np.testing.assert_allclose(robot.mass_matrix(q), ref.mass_matrix(q), atol=1e-14)
    tool = np.eye(4)
    tool[0, 3] = 0.1
    moved = Robot.from_dh(links, convention="modified", tool=tool)
    assert moved.n == 2
    assert "standard DH" in repr(robot) and "q1" in repr(robot)


def test_bad_input_raises_value_error_naming_the_argument():
    robot = models.puma560()
    z = np.zeros(6)
    cases = [
        (lambda: robot.inverse_dynamics(z, z[:4], z), ["qd", "(6,)", "(4,)"]),
        (lambda: robot.inverse_dynamics(z, z, [0, 0, 0, 0, 0, np.inf]), ["qdd", "finite", "index 5"]),
        (lambda: robot.mass_matrix(np.zeros((3, 6, 1))), ["q", "(3, 6, 1)"]),
        (lambda: robot.jacobian(z, frame="world2"), ["frame", "tool"]),
        (lambda: robot.jacobian(z, link="hand"), ["link", "hand", "link1"]),
        (lambda: robot.inverse_dynamics(np.zeros((3, 6)), np.zeros((2, 6)), np.zeros((3, 6))), ["qd", "batch of 3", "batch of 2"]),
        (lambda: robot.inverse_dynamics(z, z, z, f_tip=[1, 2, 3]), ["f_tip", "(6,)"]),
        (lambda: robot.forward_dynamics(z, z, z, method="euler"), ["method", "aba"]),
        (lambda: DHLink(joint="spherical"), ["joint", "revolute"]),
        (lambda: DHLink(mass=1, inertia=[[1, 2, 0], [0, 1, 0], [0, 0, 1]]), ["inertia", "symmetric"]),
        (lambda: Robot.from_dh([DHLink(mass=1, inertia=[1, -1, 1])], strict=True), ["links[0] inertia", "positive semi-definite"]),
        (lambda: DHLink(mass=float("nan")), ["mass"]),
        (lambda: Robot.from_dh([], convention="standard"), ["links"]),
        (lambda: Robot.from_dh([DHLink()], convention="craig2"), ["convention", "modified"]),
        (lambda: Robot.from_dh([DHLink()], tool=np.ones((4, 4))), ["tool", "rotation"]),
        (lambda: Robot.from_urdf("/no/such.urdf"), ["/no/such.urdf"]),
        (lambda: Robot.from_urdf_string("<robot"), ["urdf"]),
        (lambda: robot.with_gravity([0, 0]), ["gravity", "(3,)"]),
        (lambda: robot.gravity_torques(np.ones(6) * (1 + 2j)), ["q", "complex"]),
        (lambda: robot.inverse_dynamics(np.zeros((3, 6)), np.zeros((3, 6)), np.full((3, 6), np.nan)), ["row 0", "qdd"]),
    ]
    for call, words in cases:
        with pytest.raises(ValueError) as info:
            call()
        for w in words:
            assert w in str(info.value), (str(info.value), w)


def test_singular_mass_matrix_raises():
    robot = Robot.from_dh([DHLink(a=1.0), DHLink(a=1.0)])
    for method in ["aba", "cholesky"]:
        with pytest.raises(ValueError, match="singular"):
            robot.forward_dynamics([0, 0], [0, 0], [1, 1], method=method)


def test_models_parameters_are_validated():
    with pytest.raises(ValueError, match="cart_mass"):
        models.cart_pendulum(cart_mass=-1)
    with pytest.raises(ValueError, match="model"):
        models.by_name("r2d2")


def test_command_line_runs():
    out = subprocess.run([sys.executable, "-m", "robodyn", "demo"], capture_output=True, text=True, check=True, timeout=300).stdout
    assert "Puma 560" in out and "Asada" in out
    out = subprocess.run([sys.executable, "-m", "robodyn", "info", "puma560"], capture_output=True, text=True, check=True, timeout=120).stdout
    assert "standard DH" in out and "total mass" in out
    assert f"kernels: {robodyn.cpu_features()} instructions" in out
    bad = subprocess.run([sys.executable, "-m", "robodyn", "info", "nope"], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "nope" in bad.stderr


def test_dhlink_takes_any_sequences_and_checks_their_length():
    link = DHLink(a=0.1, com=[0.0, 0.1, 0.2], qlim=np.array([-1.0, 1.0]), Tc=(0.1, -0.1), mass=1.0)
    assert link.com == (0.0, 0.1, 0.2) and link.qlim == (-1.0, 1.0) and link.Tc == (0.1, -0.1)
    with pytest.raises(ValueError, match="com: expected 3 numbers, got 2"):
        DHLink(com=[1.0, 2.0])
    with pytest.raises(ValueError, match="qlim"):
        DHLink(qlim=[2.0, 1.0])


def test_max_payload_needs_limits():
    with pytest.raises(ValueError, match="torque_limits.*no effort limits"):
        models.two_link().max_payload([0.0, 0.0])


def _cpu_flags() -> set[str]:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("flags"):
                    return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()


def test_cpu_features_reports_the_widest_path_this_cpu_supports():
    flags = _cpu_flags()
    if platform.machine() not in ("x86_64", "AMD64") or not flags:
        pytest.skip("reads x86-64 Linux CPU flags")
    if {"avx2", "fma"} <= flags:
        expected = "avx2+fma"
    else:
        expected = "baseline"
    env_cap = os.environ.get("ROBODYN_CPU")
    if env_cap:
        pytest.skip("ROBODYN_CPU caps the choice")
    assert robodyn.cpu_features() == expected


@pytest.mark.parametrize("cap", ["baseline", "avx2"])
def test_every_kernel_path_gives_the_results_of_the_default_one(cap, tmp_path):
    # Each instruction set runs its own compiled copy of the kernels; ROBODYN_CPU selects
    # a narrower copy in a fresh process.
    script = (
        "import numpy as np, robodyn, sys\n"
        "r = robodyn.models.panda()\n"
        "rng = np.random.default_rng(3)\n"
        "q, qd, qdd = (rng.uniform(-2, 2, (9, 7)) for _ in range(3))\n"
        "tau = r.inverse_dynamics(q, qd, qdd)\n"
        "out = [tau, r.mass_matrix(q), r.forward_dynamics(q, qd, tau), r.jacobian(q),\n"
        "       r.forward_kinematics(q), r.gravity_torques(q), r.inverse_dynamics(q[0], qd[0], qdd[0])]\n"
        "np.savez(sys.argv[1], path=robodyn.cpu_features(), *out)\n"
    )
    runs = {}
    for name, cpu in [("default", None), ("capped", cap)]:
        env = {k: v for k, v in os.environ.items() if k != "ROBODYN_CPU"}
        if cpu is not None:
            env["ROBODYN_CPU"] = cpu
        out = tmp_path / f"{name}.npz"
        subprocess.run([sys.executable, "-c", script, str(out)], env=env, check=True, timeout=300)
        runs[name] = np.load(out)
    default, capped = runs["default"], runs["capped"]
    if cap == "baseline":
        assert str(capped["path"]) == "baseline"
    else:
        assert str(capped["path"]) in ("avx2+fma", "baseline")
    for k in default.files:
        if k != "path":
            np.testing.assert_allclose(capped[k], default[k], rtol=1e-13, atol=1e-13)


def test_from_dh_warns_of_inertias_no_body_has_as_from_urdf_does():
    indefinite = DHLink(a=0.5, mass=1.0, inertia=[1, -1, 1], name="bad")  # a row is accepted
    with pytest.warns(robodyn.PhysicalConsistencyWarning, match='link "bad".*positive semi-definite'):
        robot = Robot.from_dh([DHLink(a=0.5, mass=1.0, inertia=[0.1, 0.1, 0.1]), indefinite])
    assert robot.n == 2
    assert len(robot.check_physical()) == 1 and "bad" in robot.check_physical()[0]
    with pytest.raises(ValueError, match=r"links\[1\] inertia.*positive semi-definite"):
        Robot.from_dh([DHLink(a=0.5, mass=1.0), indefinite], strict=True)
    # Corke's Puma 560 table: one warning per finding of the library's own model.
    puma = models.puma560()
    with pytest.warns(robodyn.PhysicalConsistencyWarning) as record:
        again = Robot.from_dh(puma.dh_table())
    assert [str(w.message) for w in record] == puma.check_physical() != []
    np.testing.assert_allclose(again.mass_matrix(np.full(6, 0.3)), puma.mass_matrix(np.full(6, 0.3)), rtol=1e-13)
    # A consistent table loads quietly.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Robot.from_dh([DHLink(a=0.5, mass=1.0, inertia=[0.1, 0.1, 0.1])], strict=True)
