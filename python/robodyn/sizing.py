"""Motor sizing: joint torques along a motion, their peak and RMS values, peak speed and
power, against motor limits."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["motor_sizing", "SizingTable"]

# The trapezoidal rule: np.trapezoid from numpy 2.0, np.trapz before.
_trapezoid = getattr(np, "trapezoid", None) or np.trapz


@dataclass
class SizingTable:
    """Per-joint figures of a motion; arrays of shape (n,)."""

    joint_names: list
    peak_torque: np.ndarray
    rms_torque: np.ndarray
    peak_speed: np.ndarray
    peak_power: np.ndarray
    torque_limit: np.ndarray
    speed_limit: np.ndarray
    t: np.ndarray
    tau: np.ndarray

    @property
    def within_limits(self) -> np.ndarray:
        """Per joint: peak torque and peak speed within their limits."""
        return (self.peak_torque <= self.torque_limit) & (self.peak_speed <= self.speed_limit)

    def to_text(self) -> str:
        head = f"  {'joint':<12} {'peak τ':>10} {'RMS τ':>10} {'limit':>10} {'peak q̇':>10} {'peak P':>10}  ok"
        lines = [head, "  " + "-" * (len(head) - 2)]
        for i, name in enumerate(self.joint_names):
            lim = "-" if not np.isfinite(self.torque_limit[i]) else f"{self.torque_limit[i]:.2f}"
            lines.append(
                f"  {name:<12} {self.peak_torque[i]:10.3f} {self.rms_torque[i]:10.3f} {lim:>10} "
                f"{self.peak_speed[i]:10.3f} {self.peak_power[i]:10.2f}  {'yes' if self.within_limits[i] else 'NO'}"
            )
        lines.append("  (torque N·m or N, speed rad/s or m/s, power W)")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.to_text()

    def plot(self, ax=None):
        """Joint torques over time against their limits (needs matplotlib: ``pip install robodyn[plot]``)."""
        try:
            import matplotlib.pyplot as plt
        except ImportError as e:  # pragma: no cover - optional extra
            raise ImportError("plotting needs matplotlib: pip install 'robodyn[plot]'") from e
        if ax is None:
            _, ax = plt.subplots()
        for i, name in enumerate(self.joint_names):
            (line,) = ax.plot(self.t, self.tau[:, i], label=name)
            if np.isfinite(self.torque_limit[i]):
                ax.axhline(self.torque_limit[i], color=line.get_color(), ls="--", lw=0.8)
                ax.axhline(-self.torque_limit[i], color=line.get_color(), ls="--", lw=0.8)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("joint torque")
        ax.legend()
        return ax


def motor_sizing(robot, t, q, qd, qdd, torque_limits=None, speed_limits=None, friction: bool = False) -> SizingTable:
    """Joint torques of a motion (one batched inverse-dynamics call), their peak and RMS
    values, peak speed and peak mechanical power per joint, against limits (default: the
    model's effort limits; no speed limit)."""
    t = np.asarray(t, dtype=float)
    q, qd, qdd = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, qd, qdd))
    if not (len(t) == len(q) == len(qd) == len(qdd)):
        raise ValueError(f"t, q, qd, qdd: expected the same number of samples, got {len(t)}, {len(q)}, {len(qd)}, {len(qdd)}")
    tau = robot.inverse_dynamics(q, qd, qdd, friction=friction)
    n = robot.n
    limits = robot.effort_limits if torque_limits is None else np.broadcast_to(np.asarray(torque_limits, dtype=float), (n,))
    speeds = np.full(n, np.inf) if speed_limits is None else np.broadcast_to(np.asarray(speed_limits, dtype=float), (n,))
    if len(t) > 1:
        rms = np.sqrt(_trapezoid(tau**2, t, axis=0) / (t[-1] - t[0]))
    else:
        rms = np.abs(tau[0])
    return SizingTable(
        joint_names=list(robot.joint_names),
        peak_torque=np.abs(tau).max(axis=0),
        rms_torque=rms,
        peak_speed=np.abs(qd).max(axis=0),
        peak_power=np.abs(tau * qd).max(axis=0),
        torque_limit=np.asarray(limits, dtype=float),
        speed_limit=np.asarray(speeds, dtype=float),
        t=t,
        tau=tau,
    )
