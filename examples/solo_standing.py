"""
Solo-12 standing on its four feet: the forces on the feet as its body sways
===========================================================================

The quadruped of example-robot-data stands on a floating base with its four feet held by
point contacts. Each step, whole-body inverse dynamics (``inverse_dynamics_with_contacts``)
gives the joint torques that would hold it still; a slow sinusoidal torque on top makes
its body sway, and ``constrained_dynamics`` integrates the motion with Baumgarte
stabilisation on the configuration space (``integrate``: the base on SE(3)). The feet stay
put to a few nanometres while the forces on them shift from leg to leg.

Run: ``python examples/solo_standing.py`` (needs example-robot-data; matplotlib for the plot).
"""

from __future__ import annotations

import os
import sysconfig

import numpy as np

import robodyn
from robodyn import Contact

FEET = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]


def solo12() -> robodyn.FloatingRobot:
    robots = os.environ.get("ROBODYN_URDF_DIR") or os.path.join(
        sysconfig.get_paths()["purelib"], "cmeel.prefix", "share", "example-robot-data", "robots"
    )
    return robodyn.Robot.from_urdf(robots + "/solo_description/robots/solo12.urdf", floating_base=True)


def stand(t_final: float = 2.0, dt: float = 1e-3):
    """Simulates the swaying robot; returns (t, base positions, vertical foot forces, foot drift)."""
    robot = solo12()
    q = robot.neutral()
    q[2] = 0.25
    q[7:] = np.tile([0.0, 0.8, -1.6], 4)
    feet0 = np.array([robot.forward_kinematics(q, link=f)[:3, 3] for f in FEET])
    # Each foot held at its starting point (the target of the Baumgarte term).
    held = [Contact(f, other_placement=np.block([[np.eye(3), p[:, None]], [np.zeros((1, 3)), 1.0]])) for f, p in zip(FEET, feet0)]
    v = np.zeros(robot.nv)
    ts, base, normal, drift = [], [], [], 0.0
    for k in range(int(round(t_final / dt))):
        t = k * dt
        hold, _, _ = robot.inverse_dynamics_with_contacts(q, v, np.zeros(robot.nv), held)
        tau = hold.copy()
        tau[6:] += 0.3 * np.sin(2 * np.pi * t) * np.tile([1.0, 0.5, -0.5], 4) - 0.5 * v[6:]
        a1, f = robot.constrained_dynamics(q, v, tau, held, baumgarte=(400.0, 40.0))
        qm, vm = robot.integrate(q, v, dt / 2), v + dt / 2 * a1
        a2, _ = robot.constrained_dynamics(qm, vm, tau, held, baumgarte=(400.0, 40.0))
        q, v = robot.integrate(q, vm, dt), v + dt * a2
        feet = np.array([robot.forward_kinematics(q, link=foot)[:3, 3] for foot in FEET])
        drift = max(drift, float(np.abs(feet - feet0).max()))
        ts.append(t)
        base.append(q[:3].copy())
        normal.append(f.reshape(4, 3)[:, 2])
    return robot, np.array(ts), np.array(base), np.array(normal), drift


if __name__ == "__main__":
    robot, t, base, normal, drift = stand()
    weight = 9.81 * robot.total_mass
    print(f"Solo-12: {robot.total_mass:.3f} kg, weight {weight:.2f} N")
    print(f"largest foot drift over {t[-1] + 1e-3:.1f} s: {drift:.2e} m")
    print(f"base moved by up to {np.abs(base - base[0]).max() * 1000:.1f} mm")
    for k in range(0, len(t), 400):
        shares = ", ".join(f"{f:5.2f}" for f in normal[k])
        print(f"t = {t[k]:.1f} s   vertical foot forces [{shares}] N   sum {normal[k].sum():.2f} N")
    try:
        import matplotlib.pyplot as plt
    except ImportError:
        plt = None
    if plt is not None:
        fig, ax = plt.subplots(figsize=(7, 3.5))
        for i, name in enumerate(FEET):
            ax.plot(t, normal[:, i], label=name)
        ax.plot(t, normal.sum(axis=1), "k--", label="sum")
        ax.axhline(weight, color="grey", lw=0.8)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("vertical force on the foot (N)")
        ax.set_title("Solo-12 swaying on its four feet")
        ax.legend(ncol=5, fontsize=8)
        fig.tight_layout()
        plt.show()
