"""Contacts and loop closures (see ``Robot.constrained_dynamics``).

``Contact(link, kind="point" | "frame", placement=None, other=None, other_placement=None)``
holds a point (3 constraint rows) or a whole frame (6 rows, a weld) of ``link`` at
``placement`` (4×4 in the link frame; the link origin when None): to the world, or, with
``other``, to the frame ``other_placement`` of link ``other`` (a loop closure). Against the
world, ``other_placement`` is the frame's target pose in the world for Baumgarte
stabilisation (its position error is zero when None). Rows are in world axes at the
contact point, linear before angular (Pinocchio's ``LOCAL_WORLD_ALIGNED``); forces are what
the environment (or the other link) exerts on the robot: H q̈ + b = τ + J_cᵀ f.

The contacts are bilateral: a foot in contact cannot lift off or slip. Unilateral contact
with friction cones (a foot that may leave the ground or slide) is a physics engine's job:
MuJoCo, Drake or Pinocchio's proximal solvers.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["Contact"]


def _pose(name: str, value) -> np.ndarray | None:
    if value is None:
        return None
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}: expected a 4×4 rigid transform, got {value!r}") from e
    if a.shape != (4, 4):
        raise ValueError(f"{name}: expected a 4×4 rigid transform, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: expected finite numbers, got {a}")
    R = a[:3, :3]
    if np.abs(R.T @ R - np.eye(3)).max() > 1e-9 or np.linalg.det(R) < 0 or np.any(a[3] != [0, 0, 0, 1]):
        raise ValueError(f"{name}: expected a rigid transform (orthonormal rotation, last row [0 0 0 1]), got {a}")
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Contact:
    """A point or frame contact of ``link`` at ``placement``, held to the world or to a frame
    of ``other`` (a loop closure); see the module documentation."""

    link: str
    kind: str = "point"
    placement: Any = None
    other: str | None = None
    other_placement: Any = None
    _rows: int = field(init=False, repr=False, default=0)

    def __post_init__(self):
        who = f"Contact({self.link!r})"
        if not isinstance(self.link, str) or not self.link:
            raise ValueError(f"link: expected a link name, got {self.link!r}")
        if self.kind not in ("point", "frame"):
            raise ValueError(f'{who}: kind: expected "point" or "frame", got {self.kind!r}')
        if self.other is not None and (not isinstance(self.other, str) or not self.other):
            raise ValueError(f"{who}: other: expected a link name or None, got {self.other!r}")
        object.__setattr__(self, "placement", _pose(f"{who}: placement", self.placement))
        object.__setattr__(self, "other_placement", _pose(f"{who}: other_placement", self.other_placement))
        object.__setattr__(self, "_rows", 3 if self.kind == "point" else 6)

    @property
    def rows(self) -> int:
        """Its constraint rows: 3 for a point, 6 for a frame."""
        return self._rows

    def __eq__(self, other) -> bool:
        if not isinstance(other, Contact):
            return NotImplemented
        same = lambda a, b: (a is None and b is None) or (a is not None and b is not None and np.array_equal(a, b))  # noqa: E731
        return (
            (self.link, self.kind, self.other) == (other.link, other.kind, other.other)
            and same(self.placement, other.placement)
            and same(self.other_placement, other.other_placement)
        )

    __hash__ = None  # type: ignore[assignment]
