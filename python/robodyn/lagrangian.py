"""The textbook Lagrangian formulations of the equation of motion.

``equations_of_motion(robot, q, qd, method)`` returns ``(H, h, G)`` with
τ = H(q) q̈ + h(q, q̇) + G(q) and h = C(q, q̇) q̇:

- ``method="trace"`` (Uicker–Paul): with Uᵢⱼ = ∂T⁰ᵢ/∂qⱼ, Uᵢⱼₖ = ∂Uᵢⱼ/∂qₖ and the
  pseudo-inertia matrices Jᵢ,
  Dᵢⱼ = Σₚ Tr(Uₚⱼ Jₚ Uₚᵢᵀ) + I_act δᵢⱼ,  hᵢ = Σⱼₖ Dᵢⱼₖ q̇ⱼ q̇ₖ with Dᵢⱼₖ = Σₚ Tr(Uₚⱼₖ Jₚ Uₚᵢᵀ),
  Gᵢ = Dᵢ = −Σₚ mₚ gᵀ Uₚᵢ r̄ₚ.
- ``method="jacobian"`` (Asada–Slotine): H = Σᵢ mᵢ J_P⁽ⁱ⁾ᵀJ_P⁽ⁱ⁾ + J_O⁽ⁱ⁾ᵀ Iᵢ J_O⁽ⁱ⁾ + I_act,
  hᵢ = Σⱼₖ hᵢⱼₖ q̇ⱼ q̇ₖ with hᵢⱼₖ = ∂Hᵢⱼ/∂qₖ − ½ ∂Hⱼₖ/∂qᵢ,  Gᵢ = −Σⱼ mⱼ gᵀ J_P,ᵢ⁽ʲ⁾.

Both are O(n⁴): for teaching and verification. The fast algorithms are the Robot methods
(``inverse_dynamics``, ``mass_matrix``, ``coriolis_matrix``, ``gravity_torques``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["equations_of_motion"]


def equations_of_motion(robot, q, qd, method: str = "trace"):
    """(H, h, G) at (q, q̇) by the "trace" or "jacobian" formulation; batches give (N, ...)."""
    (flat,) = robot._lagrangian(q, qd, method)
    n = robot.n
    flat = np.asarray(flat)
    lead = flat.shape[:-1]
    H = flat[..., : n * n].reshape(lead + (n, n))
    h = flat[..., n * n : n * n + n]
    G = flat[..., n * n + n :]
    return H.copy(), h.copy(), G.copy()
