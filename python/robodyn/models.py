"""Built-in robots.

- :func:`two_link`: the course chapter's planar 2-DOF arm (uniform thin rods, vertical plane).
- :func:`puma560`: Corke's Puma 560 (standard DH; Corke & Armstrong-Hélouvry, ICRA 1994).
- :func:`stanford`: the Stanford arm (standard DH, joint 3 prismatic; Paul 1981).
- :func:`panda`: the Franka Emika Panda (modified DH; inertial parameters of Gaz et al., RA-L 2019).
- :func:`cart_pendulum`, :func:`double_pendulum`: the course chapter's Ex. 4.2 and 4.3.
"""

from __future__ import annotations

import math

from . import _robodyn
from ._robodyn import Robot

__all__ = [
    "two_link",
    "puma560",
    "stanford",
    "panda",
    "cart_pendulum",
    "double_pendulum",
    "by_name",
    "NAMES",
    "PUMA560_QZ",
    "PUMA560_QR",
    "PUMA560_QS",
    "PUMA560_QN",
    "PANDA_QR",
]

#: Puma 560 named configurations (the Robotics Toolbox's qz, qr, qs, qn).
PUMA560_QZ = (0.0,) * 6
PUMA560_QR = (0.0, math.pi / 2, -math.pi / 2, 0.0, 0.0, 0.0)
PUMA560_QS = (0.0, 0.0, -math.pi / 2, 0.0, 0.0, 0.0)
PUMA560_QN = (0.0, math.pi / 4, -math.pi, 0.0, math.pi / 4, 0.0)
#: Panda ready configuration.
PANDA_QR = (0.0, -0.3, 0.0, -2.2, 0.0, 2.0, math.pi / 4)


def two_link(m1: float = 1.0, m2: float = 1.0, l1: float = 1.0, l2: float = 1.0, motor_inertia=(0.0, 0.0)) -> Robot:
    """The course chapter's planar 2-DOF arm in a vertical plane.

    Two revolute joints about the base z axis, θ₁ from the base x axis, θ₂ relative to link 1;
    uniform thin rods (centre of mass at mid-length, I = m·l²/12 about it, perpendicular to
    the rod); gravity (0, −9.81, 0). ``motor_inertia`` is the course chapter's I_act per joint.
    """
    return _robodyn._two_link(m1, m2, l1, l2, tuple(motor_inertia))


def puma560() -> Robot:
    """Corke's Unimation Puma 560, standard DH, with published masses, centres of mass,
    inertias, motor inertias, gear ratios and friction (used only with ``friction=True``)."""
    return _robodyn._puma560()


def stanford() -> Robot:
    """The Stanford arm (standard DH, joint 3 prismatic), Paul's (1981) dynamics."""
    return _robodyn._stanford()


def panda() -> Robot:
    """The Franka Emika Panda, modified DH, inertial parameters identified by Gaz et al.
    (IEEE RA-L 2019); the tool is the Franka Hand's fingertip centre."""
    return _robodyn._panda()


def cart_pendulum(cart_mass: float = 1.0, mass: float = 1.0, length: float = 1.0) -> Robot:
    """The course chapter's Ex. 4.2: joint 1 prismatic along base x (cart), joint 2 revolute about z
    (θ = 0 hanging down along −y), a point mass at distance ``length``; gravity (0, −9.81, 0)."""
    return _robodyn._cart_pendulum(cart_mass, mass, length)


def double_pendulum(m1: float = 1.0, m2: float = 1.0, l1: float = 1.0, l2: float = 1.0) -> Robot:
    """The course chapter's Ex. 4.3: two revolute joints about z, θ₁ from the downward vertical, θ₂
    relative; point masses at the link ends; gravity (0, −9.81, 0)."""
    return _robodyn._double_pendulum(m1, m2, l1, l2)


NAMES = {
    "two_link": two_link,
    "puma560": puma560,
    "stanford": stanford,
    "panda": panda,
    "cart_pendulum": cart_pendulum,
    "double_pendulum": double_pendulum,
}


def by_name(name: str) -> Robot:
    """A built-in robot by name (one of :data:`NAMES`)."""
    try:
        return NAMES[name]()
    except KeyError:
        raise ValueError(f"model: expected one of {sorted(NAMES)}, got {name!r}") from None
