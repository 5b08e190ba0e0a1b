"""Model-based controllers for :meth:`robodyn.Robot.simulate`.

- :class:`ComputedTorque` ``(robot, trajectory, kp, kd)``: the computed-torque method,
  τ = H(q)(q̈_d + K_d ė + K_p e) + C(q, q̇)q̇ + G(q), e = q_d − q.
- :class:`PDGravity` ``(robot, q_ref, kp, kd)``: τ = K_p(q_ref − q) − K_d q̇ + G(q).
- :class:`OperationalSpace` ``(robot, trajectory, kp, kd, q_null=None, kp_null=None,
  kd_null=None, link=None)``: Khatib's operational-space controller tracking a
  :class:`robodyn.trajectory.CartesianTrajectory`, F = Λ(ẍ_d + K_d ė + K_p e) + μ + p,
  τ = JᵀF + N τ₀ with a posture torque τ₀ in the dynamically consistent null space.

Gains are a scalar or one per joint. The controller's ``robot`` is its model of the plant,
which may differ from the robot being simulated. The whole simulation loop of a built-in
controller runs in Rust, without the GIL.
"""

from ._robodyn import ComputedTorque, OperationalSpace, PDGravity

__all__ = ["ComputedTorque", "PDGravity", "OperationalSpace"]
