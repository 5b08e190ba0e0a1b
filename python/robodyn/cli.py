"""The ``robodyn`` command line: ``robodyn info MODEL``, ``robodyn demo`` (``--viewer``: then in the
browser), ``robodyn demo identify`` and ``robodyn --version``."""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time

import numpy as np

from . import lagrangian, models
from ._robodyn import Robot, __version__, cpu_features


def _load(model: str, tip: str | None = None) -> Robot:
    if model in models.NAMES:
        return models.by_name(model)
    if os.path.exists(model):
        return Robot.from_urdf(model, tip=tip)
    raise ValueError(f"model: expected a built-in name ({', '.join(sorted(models.NAMES))}) or a URDF file, got {model!r}")


def _matrix(m, indent: str = "    ") -> str:
    m = np.atleast_2d(m)
    return "\n".join(indent + " ".join(f"{x:10.4f}" for x in row) for row in m)


def cmd_info(args) -> int:
    robot = _load(args.model, args.tip)
    print(robot)
    names = robot.link_names
    print(f"  links ({len(names)}): {', '.join(names)}")
    print(f"  total mass: {robot.total_mass:.4f} kg")
    print(f"  kernels: {cpu_features()} instructions (chosen for this CPU at run time)")
    return 0


def _section(title: str) -> None:
    print()
    print(title)
    print("-" * len(title))


def demo_kinematics() -> None:
    arm = models.two_link()
    _section("Two-link arm (l1 = l2 = 1 m): tool pose and Jacobian")
    for q in [(0.0, 0.0), (math.pi / 4, math.pi / 4), (math.pi / 2, -math.pi / 2)]:
        T = arm.forward_kinematics(q)
        J = arm.jacobian(q)
        print(f"  q = ({q[0]:.4f}, {q[1]:.4f}) rad: tool at x = {T[0, 3]:.4f} m, y = {T[1, 3]:.4f} m")
        print("  J (rows vx vy vz wx wy wz):")
        print(_matrix(J))
    puma = models.puma560()
    _section("Puma 560 (Corke): tool pose and Jacobian")
    for label, q6 in [("qz", models.PUMA560_QZ), ("qr", models.PUMA560_QR), ("qn", models.PUMA560_QN)]:
        T = puma.forward_kinematics(q6)
        print(f"  {label} = {np.round(q6, 4)}: tool at {np.round(T[:3, 3], 4)} m")
        print("  T =")
        print(_matrix(T))
    J = puma.jacobian(models.PUMA560_QN)
    print(f"  J(qn) =")
    print(_matrix(J))
    print(f"  manipulability sqrt(det(J Jᵀ)) at qn: {math.sqrt(max(np.linalg.det(J @ J.T), 0.0)):.4f}")


def demo_dynamics() -> None:
    arm = models.two_link(m1=1.0, m2=1.0, l1=1.0, l2=1.0, motor_inertia=(0.01, 0.01))
    q, qd, qdd = np.array([0.3, 0.6]), np.array([1.0, -0.5]), np.array([0.2, 0.4])
    _section("Two-link arm: equation of motion H(q)q̈ + C(q,q̇)q̇ + G(q) = τ")
    print(f"  q = {q}, q̇ = {qd}, q̈ = {qdd}, I_act = 0.01 kg·m²")
    H = arm.mass_matrix(q)
    C = arm.coriolis_matrix(q, qd)
    G = arm.gravity_torques(q)
    tau = arm.inverse_dynamics(q, qd, qdd)
    print("  H(q) =")
    print(_matrix(H))
    print(f"  C(q,q̇)q̇ = {np.round(C @ qd, 6)}")
    print(f"  G(q)     = {np.round(G, 6)}")
    print(f"  τ {'(Newton–Euler)':<32} = {np.round(tau, 9)}")
    for method, label in [("trace", "Lagrange, Uicker–Paul trace"), ("jacobian", "Lagrange, Asada–Slotine")]:
        Hl, h, Gl = lagrangian.equations_of_motion(arm, q, qd, method=method)
        t = Hl @ qdd + h + Gl
        tag = f"({label})"
        print(f"  τ {tag:<32} = {np.round(t, 9)}   max |Δ| = {np.abs(t - tau).max():.1e}")
    qdd_back = arm.forward_dynamics(q, qd, tau)
    print(f"  forward dynamics (ABA) of τ gives q̈ = {np.round(qdd_back, 12)}")


def demo_control() -> None:
    from . import control, trajectory

    puma = models.puma560()
    q0 = np.array(models.PUMA560_QZ)
    q1 = np.array(models.PUMA560_QN)
    traj = trajectory.quintic(q0, q1, duration=2.0)
    ctm = control.ComputedTorque(puma, traj, kp=100.0, kd=20.0)
    _section("Puma 560: computed-torque control along a quintic from qz to qn in 2 s")
    res = puma.simulate(q0, np.zeros(6), 2.0, dt=1e-3, torque=ctm, method="rk4")
    q_ref, qd_ref, qdd_ref = traj.sample(res.t)
    err = np.abs(res.q - q_ref).max()
    print(f"  {len(res.t)} steps of RK4, dt = 1 ms; max tracking error {err:.2e} rad; final q = {np.round(res.q[-1], 4)}")
    from .sizing import motor_sizing

    # Example motor limits (N·m at the joint) to size against.
    limits = np.array([97.6, 186.4, 89.4, 24.2, 20.1, 21.3])
    # Size the motors for the planned motion (the reference, where a joint at rest has
    # exactly zero velocity, so Coulomb friction does not chatter around q̇ = 0).
    table = motor_sizing(puma, res.t, q_ref, qd_ref, qdd_ref, torque_limits=limits, friction=True)
    print("  Motor sizing of the planned motion (torques with joint friction, against example limits):")
    print(table.to_text())
    payload = puma.max_payload(models.PUMA560_QN, torque_limits=limits)
    print(f"  Largest payload the limits hold still at qn: {payload:.2f} kg")
    return puma, traj, res


def demo_picture(puma, traj, res, path) -> None:
    """The Puma 560 at the end of the run and its joint angles and tracking error over time,
    saved to ``path`` (matplotlib's Agg backend: no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plot import plot_robot

    fig = plt.figure(figsize=(11, 4.5))
    plot_robot(puma, res.q[-1], fig.add_subplot(1, 2, 1, projection="3d"))
    q_ref = traj.sample(res.t)[0]
    top, bottom = fig.add_subplot(2, 2, 2), fig.add_subplot(2, 2, 4)
    for i, name in enumerate(puma.joint_names):
        top.plot(res.t, res.q[:, i], label=name)
        bottom.plot(res.t, q_ref[:, i] - res.q[:, i], label=name)
    top.set_ylabel("q (rad)")
    top.legend(fontsize=7, ncol=3)
    bottom.set_ylabel("q_ref − q (rad)")
    bottom.set_xlabel("t (s)")
    fig.suptitle("Puma 560 under computed-torque control, qz to qn")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def cmd_demo(args) -> int:
    if getattr(args, "which", None) == "identify":
        from . import identification_demo

        return identification_demo.run_command(args)
    np.set_printoptions(suppress=True)
    print("robodyn demo: kinematics and dynamics of built-in robots")
    demo_kinematics()
    demo_dynamics()
    puma, traj, res = demo_control()
    if args.picture != "none":
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            print("\n(no picture: matplotlib is not installed; pip install 'robodyn[plot]')")
            return 0
        path = os.path.abspath(args.picture or os.path.join(tempfile.gettempdir(), "robodyn-demo.png"))
        demo_picture(puma, traj, res, path)
        _section("Picture")
        print(f"  The Puma 560 and its tracking error, saved to {path}")
    if args.viewer:
        return demo_viewer(puma, res, args.port)
    return 0


def _block() -> None:
    """Waits until Ctrl-C."""
    while True:
        time.sleep(3600)


def demo_viewer(puma, res, port) -> int:
    """The computed-torque run played in the browser viewer, over and over, until Ctrl-C."""
    from .viewer import Viewer

    _section("Viewer")
    try:
        viewer = Viewer(puma, port=port, verbose=False, q=res.q[0])
    except ImportError as e:
        print(f"robodyn: error: {e}", file=sys.stderr)
        return 1
    with viewer:
        viewer.show_path(puma.forward_kinematics(res.q)[:, :3, 3])
        viewer.play(res, loop=True, wait=False)
        print(f"  The Puma 560's run plays at {viewer.url} (open it in a web browser); Ctrl-C stops.", flush=True)
        try:
            _block()
        except KeyboardInterrupt:
            print("  stopped")
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="robodyn", description="Kinematics and dynamics of robot manipulators.")
    parser.add_argument("--version", action="version", version=f"robodyn {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("info", help="print a robot's joints, DH table and masses")
    p.add_argument("model", help="a built-in name (" + ", ".join(sorted(models.NAMES)) + ") or a URDF file")
    p.add_argument("--tip", default=None, help="URDF link that carries the tool")
    p.set_defaults(func=cmd_info)
    p = sub.add_parser("demo", help="kinematics and dynamics of built-in robots, printed")
    p.add_argument(
        "--picture",
        default=None,
        metavar="PATH",
        help="where to save the picture (with matplotlib; default robodyn-demo.png in the temporary directory; 'none' for none)",
    )
    p.add_argument(
        "--viewer",
        action="store_true",
        help="then play the Puma 560's run in the browser viewer until Ctrl-C (needs viser: pip install 'robodyn[viewer]')",
    )
    p.add_argument("--port", type=int, default=None, help="the viewer's port (default 8080, or the next free one)")
    p.set_defaults(func=cmd_demo)
    demos = p.add_subparsers(dest="which", metavar="{identify}")
    d = demos.add_parser(
        "identify",
        help="the Puma 560's base parameters identified from a simulated, noisy experiment",
        description="The Puma 560 driven along an excitation trajectory in simulation, its torques measured "
        "with noise, its base parameters identified and validated on another trajectory.",
    )
    from .identification_demo import add_arguments

    add_arguments(d)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ValueError as e:
        print(f"robodyn: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
