"""Joint-space trajectories.

Each function returns a :class:`Trajectory` whose ``sample(t)`` gives ``(q, qd, qdd)`` for
a time (arrays of shape (n,)) or an array of times (shape (len(t), n)). Trajectories hold
their end points outside [0, duration].

:class:`CartesianTrajectory` ``(start, end, duration)`` is a straight line of the tool between
two 4×4 poses (position along the segment, orientation by slerp, quintic time scaling), whose
``sample(t)`` gives ``(T, twist, acceleration)``; :class:`robodyn.control.OperationalSpace`
tracks it.
"""

from __future__ import annotations

import numpy as np

from . import _robodyn
from ._robodyn import CartesianTrajectory, Trajectory

__all__ = ["Trajectory", "CartesianTrajectory", "quintic", "trapezoidal", "via_points"]


def quintic(q0, q1, duration: float) -> Trajectory:
    """q(t) = q0 + (q1 − q0)·s(t/T), s(τ) = 10τ³ − 15τ⁴ + 6τ⁵: rest to rest, zero
    velocity and acceleration at both ends."""
    return _robodyn._quintic(q0, q1, float(duration))


def trapezoidal(q0, q1, duration: float, blend: float | None = None) -> Trajectory:
    """A trapezoidal velocity profile: constant acceleration for ``blend`` seconds, constant
    velocity, constant deceleration for ``blend`` seconds (default duration/3)."""
    if blend is None:
        blend = duration / 3.0
    return _robodyn._trapezoidal(q0, q1, float(duration), float(blend))


def via_points(points, times) -> Trajectory:
    """Quintic segments through ``points`` (m, n) at ``times`` (m,), at rest at both ends,
    with interior velocities from the neighbouring slopes (zero where the slope changes sign)."""
    return _robodyn._via_points(_real("points", points).tolist(), _real("times", times).tolist())


def _real(name: str, x) -> np.ndarray:
    """``x`` as a float array, refusing what is not real numbers (as the compiled calls do)."""
    if isinstance(x, np.ma.MaskedArray) and np.ma.getmaskarray(x).any():
        raise ValueError(f"{name}: expected an array without masked entries, got a masked array")
    a = np.asarray(x)
    if a.dtype.kind not in "fiu":
        raise TypeError(
            f"{name}: expected real numbers (an integer or floating-point array), got dtype {a.dtype}"
        )
    return a.astype(float)
