"""Pictures (needs matplotlib: ``pip install 'robodyn[plot]'``).

These functions are also the methods ``Robot.plot(q)``, ``Robot.animate(result)`` and
``SimulationResult.plot()``:

- :func:`plot_robot` draws the arm posed at q as a 3-D stick figure: one line from each
  body's frame to the next joint and from each joint to the link frames of its body, the
  joint axes (revolute and prismatic alike, as short thick lines through the joint origin)
  and, optionally, the link frames (x red, y green, z blue). DH and URDF robots, trees
  included.
- :func:`animate_robot` plays a simulation result (or any (N, n) array of configurations)
  with the same picture; ``filename`` saves it (".gif" with Pillow, ".mp4" with ffmpeg).
- :func:`plot_result` draws q, q̇ and τ over time, and the tracking error q_ref − q when a
  reference trajectory is given.

Use a non-interactive backend (``matplotlib.use("Agg")``) on a machine without a display.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["plot_robot", "animate_robot", "plot_result"]

_FRAME_COLOURS = ("tab:red", "tab:green", "tab:blue")


def _pyplot():
    try:
        import matplotlib.pyplot as plt
    except ImportError as e:
        raise ImportError("plotting needs matplotlib: pip install 'robodyn[plot]'") from e
    return plt


class _Skeleton:
    """The robot posed at one configuration: the points and directions the picture draws.

    ``base``: the world pose (4, 4) of the robot's base frame, for a tree on a floating base
    (``robot`` the tree, ``q`` its joints); everything is then in the world frame."""

    def __init__(self, robot, q, base=None):
        poses, axes, parents, kinds, link_joints = robot._skeleton(q)
        n = robot.n
        self.joint_poses = np.asarray(poses).reshape(n, 4, 4)
        self.link_poses = np.asarray(robot.link_poses(q)).reshape(-1, 4, 4)
        axes = np.asarray(axes).reshape(n, 3)
        self.axes = np.einsum("nij,nj->ni", self.joint_poses[:, :3, :3], axes)
        self.parents = parents
        self.kinds = kinds
        self.link_joints = link_joints
        base_links = [k for k, j in enumerate(link_joints) if j is None]
        # The frame a body's children hang from: its first link (the DH link frame, or the
        # URDF link that the joint moves), or the base link for the root joints.
        first_link = {}
        for k, j in enumerate(link_joints):
            first_link.setdefault(j, k)
        self.base_link = base_links[0] if base_links else None

        def origin(joint):
            k = first_link.get(joint)
            if k is not None:
                return self.link_poses[k, :3, 3]
            return self.joint_poses[joint, :3, 3] if joint is not None else np.zeros(3)

        segments = []
        for i in range(n):
            segments.append((origin(parents[i]), self.joint_poses[i, :3, 3]))
        for k, j in enumerate(link_joints):
            if j is not None:
                segments.append((self.joint_poses[j, :3, 3], self.link_poses[k, :3, 3]))
        self.segments = segments
        self.origin = np.zeros(3)  # the base frame's origin
        if base is not None:
            T = np.asarray(base, dtype=float).reshape(4, 4)
            R, p = T[:3, :3], T[:3, 3]
            self.joint_poses = T @ self.joint_poses
            self.link_poses = T @ self.link_poses
            self.axes = self.axes @ R.T
            self.segments = [(R @ a + p, R @ b + p) for a, b in segments]
            self.origin = p.copy()

    def points(self) -> np.ndarray:
        return np.vstack([self.joint_poses[:, :3, 3], self.link_poses[:, :3, 3], self.origin[None]])


def _scale(skeleton: _Skeleton) -> float:
    pts = skeleton.points()
    span = float(np.max(np.ptp(pts, axis=0))) if len(pts) else 0.0
    return span if span > 0 else 1.0


def _configuration(robot, q, name="q") -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if q.shape != (robot.n,):
        raise ValueError(f"{name}: expected shape ({robot.n},), got {q.shape}")
    return q


def _draw(ax, skeleton: _Skeleton, size: float, frames: bool, joint_axes: bool) -> dict:
    artists = {"links": [], "joint_axes": [], "frames": []}
    for a, b in skeleton.segments:
        (line,) = ax.plot([a[0], b[0]], [a[1], b[1]], [a[2], b[2]], color="0.25", linewidth=3, marker="o", markersize=3)
        artists["links"].append(line)
    if joint_axes:
        half = 0.08 * size
        for i in range(len(skeleton.kinds)):
            p, s = skeleton.joint_poses[i, :3, 3], skeleton.axes[i]
            a, b = p - half * s, p + half * s
            style = "-" if skeleton.kinds[i] == "revolute" else "--"
            (line,) = ax.plot([a[0], b[0]], [a[1], b[1]], [a[2], b[2]], style, color="tab:orange", linewidth=5, alpha=0.8)
            artists["joint_axes"].append(line)
    if frames:
        length = 0.06 * size
        for pose in skeleton.link_poses:
            o, r = pose[:3, 3], pose[:3, :3]
            coll = ax.quiver(
                [o[0]] * 3, [o[1]] * 3, [o[2]] * 3, r[0], r[1], r[2], length=length, colors=list(_FRAME_COLOURS), linewidth=1
            )
            artists["frames"].append(coll)
    return artists


def _limits(ax, points: np.ndarray) -> None:
    centre = (points.max(axis=0) + points.min(axis=0)) / 2
    half = max(float(np.max(points.max(axis=0) - points.min(axis=0))) / 2, 1e-3) * 1.1
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")


def _axes3d(ax):
    plt = _pyplot()
    if ax is None:
        fig = plt.figure()
        ax = fig.add_subplot(projection="3d")
    elif getattr(ax, "name", None) != "3d":
        raise ValueError(f"ax: expected a 3-D axes (projection='3d'), got {type(ax).__name__}")
    return ax


def plot_robot(robot, q, ax=None, *, frames: bool = True, joint_axes: bool = True, filename: Any = None):
    """Draws ``robot`` posed at ``q`` (shape (n,)) as a 3-D stick figure and returns the axes.

    ``ax``: a 3-D matplotlib axes to draw into (a new figure when None). ``frames``: draw every
    link frame (x red, y green, z blue); ``joint_axes``: draw the joint axes (solid revolute,
    dashed prismatic). ``filename``: also save the figure there. The picture has one line
    per joint and per moving link frame (``ax.lines``), one per joint axis, and one arrow set
    per link frame (``ax.collections``).
    """
    q = _configuration(robot, q)
    ax = _axes3d(ax)
    skeleton = _Skeleton(robot, q)
    _draw(ax, skeleton, _scale(skeleton), frames, joint_axes)
    _limits(ax, skeleton.points())
    ax.set_title(f"{robot.name} at q = [{', '.join(f'{v:.2f}' for v in q)}]", fontsize=9)
    if filename is not None:
        ax.figure.savefig(filename)
    return ax


def animate_robot(robot, result, filename: Any = None, *, fps: float | None = None, every: int = 1, frames: bool = False, writer: Any = None):
    """Plays a simulation: ``result`` is a :class:`robodyn.SimulationResult` (its ``t`` and
    ``q``) or an (N, n) array of configurations. Returns the matplotlib ``FuncAnimation``.

    ``every``: draw every k-th sample. ``fps``: frames per second (default: real time from
    ``result.t``, else 25). ``filename``: save the animation there, as GIF with Pillow for
    ".gif" and with ffmpeg for ".mp4" (``writer`` overrides the choice); a writer that is not
    installed raises ValueError naming it.
    """
    plt = _pyplot()
    from matplotlib import animation

    if hasattr(result, "q"):
        qs = np.asarray(result.q, dtype=float)
        t = np.asarray(result.t, dtype=float)
    else:
        qs = np.asarray(result, dtype=float)
        t = None
    if qs.ndim != 2 or qs.shape[1] != robot.n or len(qs) == 0:
        raise ValueError(f"result: expected configurations of shape (N, {robot.n}) with N ≥ 1, got {qs.shape}")
    if not isinstance(every, int) or isinstance(every, bool) or every < 1:
        raise ValueError(f"every: expected a positive integer, got {every!r}")
    index = np.arange(0, len(qs), every)
    if fps is None:
        if t is not None and len(index) > 1 and t[index[-1]] > t[index[0]]:
            fps = (len(index) - 1) / (t[index[-1]] - t[index[0]])
        else:
            fps = 25.0
    if not np.isfinite(fps) or fps <= 0:
        raise ValueError(f"fps: expected a positive number, got {fps}")
    if filename is not None:
        name = str(filename)
        if writer is None:
            if name.lower().endswith(".gif"):
                writer = "pillow"
            elif name.lower().endswith(".mp4"):
                writer = "ffmpeg"
            else:
                raise ValueError(f'filename: expected a ".gif" or ".mp4" file (or give writer=), got {name!r}')
        if isinstance(writer, str) and not animation.writers.is_available(writer):
            raise ValueError(f"writer: expected an installed matplotlib movie writer, got {writer!r}, which is not available")
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    skeletons = [_Skeleton(robot, qs[k]) for k in index]
    points = np.vstack([s.points() for s in skeletons])
    size = max(_scale(s) for s in skeletons)

    def draw(frame):
        for artist in list(ax.lines) + list(ax.collections):
            artist.remove()
        artists = _draw(ax, skeletons[frame], size, frames, True)
        label = f"t = {t[index[frame]]:.3f} s" if t is not None else f"sample {index[frame]}"
        ax.set_title(f"{robot.name}, {label}", fontsize=9)
        return [a for group in artists.values() for a in group]

    _limits(ax, points)
    anim = animation.FuncAnimation(fig, draw, frames=len(index), interval=1000.0 / fps, blit=False)
    if filename is not None:
        anim.save(name, writer=writer, fps=fps)
    return anim


def plot_result(result, reference: Any = None, *, filename: Any = None, joint_names: Any = None):
    """Draws q, q̇ and τ of a :class:`robodyn.SimulationResult` over time, one axes each with
    one line per joint, and returns the figure. ``reference``: the trajectory the controller
    followed (anything with ``.sample(t)`` returning (q, q̇, q̈), such as
    ``robodyn.trajectory.quintic(...)``) or an array of reference positions of the shape of
    ``result.q``; a fourth axes then shows the tracking error q_ref − q. ``filename``: also
    save the figure there.
    """
    plt = _pyplot()
    t = np.asarray(result.t, dtype=float)
    q, qd, tau = (np.asarray(a, dtype=float) for a in (result.q, result.qd, result.tau))
    n = q.shape[1]
    names = list(joint_names) if joint_names is not None else [f"q{i + 1}" for i in range(n)]
    if len(names) != n:
        raise ValueError(f"joint_names: expected {n} names, got {len(names)}")
    panels = [(q, "q (rad or m)"), (qd, "q̇ (rad/s or m/s)"), (tau, "τ (N·m or N)")]
    if reference is not None:
        if hasattr(reference, "sample"):
            q_ref = np.asarray(reference.sample(t)[0], dtype=float).reshape(len(t), -1)
        else:
            q_ref = np.asarray(reference, dtype=float)
        if q_ref.shape != q.shape:
            raise ValueError(f"reference: expected reference positions of shape {q.shape}, got {q_ref.shape}")
        panels.append((q_ref - q, "q_ref − q"))
    fig, axes = plt.subplots(len(panels), 1, sharex=True, figsize=(7, 2.2 * len(panels)))
    for ax, (data, label) in zip(axes, panels):
        for i in range(n):
            ax.plot(t, data[:, i], label=names[i])
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best", fontsize=8, ncol=min(n, 6))
    axes[-1].set_xlabel("t (s)")
    fig.tight_layout()
    if filename is not None:
        fig.savefig(filename)
    return fig


def _attach() -> None:
    """Makes the functions above methods of Robot and SimulationResult."""
    from ._robodyn import Robot, SimulationResult

    def plot(self, q, ax=None, *, frames: bool = True, joint_axes: bool = True, filename: Any = None):
        return plot_robot(self, q, ax, frames=frames, joint_axes=joint_axes, filename=filename)

    def animate(self, result, filename: Any = None, *, fps: float | None = None, every: int = 1, frames: bool = False, writer: Any = None):
        return animate_robot(self, result, filename, fps=fps, every=every, frames=frames, writer=writer)

    def plot_sim(self, reference: Any = None, *, filename: Any = None, joint_names: Any = None):
        return plot_result(self, reference, filename=filename, joint_names=joint_names)

    plot.__doc__ = plot_robot.__doc__
    animate.__doc__ = animate_robot.__doc__
    plot_sim.__doc__ = plot_result.__doc__
    plot_sim.__name__ = plot_sim.__qualname__ = "plot"
    Robot.plot = plot
    Robot.animate = animate
    SimulationResult.plot = plot_sim
