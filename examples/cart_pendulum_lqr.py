"""
Balancing the cart-pendulum upright with LQR on the linearised dynamics
=======================================================================

The cart-pendulum ("Robotics, Chapter 4: Dynamic Analysis and Forces", Ex. 4.2) has the
cart position x and the pendulum angle θ (θ = 0 hanging down, θ = π upright). Only the cart
is driven. ``robot.linearize`` gives ẋ ≈ A(x − x*) + Bτ about the upright equilibrium
x* = (0, π, 0, 0); the continuous-time algebraic Riccati equation gives the gain K of the
state feedback τ_cart = −K(x − x*), and ``robot.simulate`` runs the nonlinear closed loop.

Run: ``python examples/cart_pendulum_lqr.py`` (needs scipy).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

import robodyn


def lqr_gain(robot: robodyn.Robot, q_eq: np.ndarray) -> np.ndarray:
    """The LQR gain (1 × 4) of the cart force for the linearisation at (q_eq, 0, 0)."""
    n = robot.n
    A, B = robot.linearize(q_eq, np.zeros(n), np.zeros(n))
    B_cart = B[:, :1]  # only the cart is actuated
    Q = np.diag([10.0, 100.0, 1.0, 10.0])
    R = np.array([[0.1]])
    P = scipy.linalg.solve_continuous_are(A, B_cart, Q, R)
    return np.linalg.solve(R, B_cart.T @ P)


def balance(theta0: float = np.pi - 0.3, t_final: float = 6.0):
    """Simulates the closed loop from rest at θ = theta0; returns (result, K)."""
    robot = robodyn.models.cart_pendulum(cart_mass=1.0, mass=0.3, length=0.6)
    q_eq = np.array([0.0, np.pi])
    K = lqr_gain(robot, q_eq)

    def torque(t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        x = np.concatenate([q - q_eq, qd])
        return np.array([-(K @ x)[0], 0.0])

    result = robot.simulate([0.0, theta0], [0.0, 0.0], t_final, dt=1e-3, torque=torque, method="rk4")
    return result, K


if __name__ == "__main__":
    result, K = balance()
    print("K =", np.array2string(K, precision=3))
    for t, (x, theta) in zip(result.t[::1000], result.q[::1000]):
        print(f"t = {t:4.1f} s   x = {x:+.4f} m   θ − π = {theta - np.pi:+.5f} rad")

    # The closed loop over time: cart position and pendulum angle, their rates and the
    # cart force (matplotlib).
    try:
        import matplotlib.pyplot as plt
    except ImportError:
        plt = None
    if plt is not None:
        fig = result.plot(joint_names=["x (m)", "θ (rad)"])
        fig.suptitle("Cart-pendulum balanced by LQR from θ = π − 0.3")
        fig.tight_layout()
        plt.show()
