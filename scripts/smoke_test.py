"""A quick check of an installed robodyn (a wheel or an sdist build in a fresh environment).

Values are closed forms of the two-link arm of "Robotics, Chapter 4: Dynamic Analysis and
Forces" (uniform rods of unit length and mass, gravity 9.81 m/s² along −y).
"""

import math

import numpy as np

import robodyn
from robodyn import models

arm = models.two_link()
q = np.array([0.3, -0.4])
g = 9.81
# G(q) with the centres of mass at mid-length: the first joint carries both rods.
g1 = g * (1.5 * math.cos(q[0]) + 0.5 * math.cos(q[0] + q[1]))
g2 = g * 0.5 * math.cos(q[0] + q[1])
G = arm.gravity_torques(q)
assert np.allclose(G, [g1, g2], rtol=1e-12, atol=1e-12), G
T = arm.forward_kinematics(q)
assert np.allclose(T[:2, 3], [math.cos(q[0]) + math.cos(q[0] + q[1]), math.sin(q[0]) + math.sin(q[0] + q[1])])
Q = np.tile(q, (9, 1))
assert np.allclose(arm.inverse_dynamics(Q, 0 * Q, 0 * Q), G)
try:
    arm.gravity_torques([0.0])
except ValueError as e:
    assert "q" in str(e)
else:
    raise AssertionError("a wrong shape should raise ValueError")
print(f"robodyn {robodyn.__version__} from {robodyn.__file__}: smoke test passed")
