"""The numpy side of robodyn.jax and robodyn.torch: each differentiable function as an
operation on batches of float64 states, with its values and its partial derivatives from
robodyn's analytical kernels.

An operation maps inputs x₀ … xₖ₋₁, each (batch..., n), to outputs y₀ … yₘ₋₁, each
(batch..., *tailₒ). Its partial ``P[o, i]`` = ∂yₒ/∂xᵢ has shape (batch..., *tailₒ, n), so
that the tangent of yₒ is Σᵢ P[o, i] · δxᵢ and the cotangent of xᵢ is Σₒ P[o, i]ᵀ · ȳₒ
(contractions over the last axis, and over the output axes); the frameworks write these
two linear maps in their own operations.

On a floating robot (:class:`robodyn.FloatingRobot`) q has nq = n + 7 entries and the
velocities nv = n + 6: the partials in q are taken in the ambient coordinates of q, as the
kernels' tangent-space derivatives (d/dε f(q ⊕ ε eₖ), Pinocchio's convention) composed with
the map of a change dq to the tangent, δ = T(q) dq: δ_lin = Rᵀ dp for the base position and
δ_ω = 2 Im(q̄ ⊗ dq) for its unit quaternion q (both in the base frame), the identity on the
joints. The functions are f(normalize(q)), the base quaternion divided by its norm before
the kernels see it (so a quaternion that drifts off the unit sphere under an optimiser's
steps still works; one of norm 1 to within 1e-14 is used as given, so that the values are
the numpy methods' bitwise), and these are exactly their derivatives: a change along the quaternion
itself (its norm) has none, and the others are divided by its norm.
"""

from __future__ import annotations

import functools
import math

import numpy as np

METHODS = {"euler": "euler", "semi_implicit_euler": "euler", "rk4": "rk4"}


@functools.lru_cache(maxsize=16)
def _without_gravity(robot):
    """The robot with zero gravity: its RNEA at q̇ = 0, q̈ = eₖ is column k of H exactly."""
    return robot.with_gravity(np.zeros(3))


def is_floating(robot) -> bool:
    from . import FloatingRobot

    return isinstance(robot, FloatingRobot)


@functools.lru_cache(maxsize=None)
def ffi_key(robot) -> int:
    """The robot's key in the registry of the compiled XLA handler (robodyn.jax)."""
    from . import _robodyn

    return _robodyn._ffi_register(robot)


def dims(robot) -> tuple[int, int]:
    """(nq, nv): the widths of q and of the velocities."""
    return (robot.nq, robot.nv) if is_floating(robot) else (robot.n, robot.n)


def tangent_map(q: np.ndarray) -> np.ndarray:
    """T(q), (batch..., nv, nq): the change of a floating robot's tangent coordinates δ for
    a change dq of q (module docs)."""
    lead, nq = q.shape[:-1], q.shape[-1]
    nv = nq - 1
    T = np.zeros(lead + (nv, nq))
    x, y, z, w = (q[..., k] for k in range(3, 7))
    # R(q)ᵀ, rows = R's columns.
    R = np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )
    T[..., :3, :3] = np.swapaxes(R, -1, -2)
    # δω = 2 (w u − s v − v × u) for dq = (u, s), q = (v, w).
    zero = np.zeros_like(w)
    cross = np.stack(
        [np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1), np.stack([-y, x, zero], -1)], -2
    )
    T[..., 3:6, 3:6] = 2.0 * (w[..., None, None] * np.eye(3) - cross)
    T[..., 3:6, 6] = -2.0 * np.stack([x, y, z], -1)
    T[..., 6:, 7:] = np.eye(nv - 6)
    return T


def tangent_to_ambient(q: np.ndarray) -> np.ndarray:
    """E(q), (batch..., nq, nv): the change dq of q for a change δ of its tangent
    coordinates, d/dε (q ⊕ εδ) = E δ: dp = R δ_lin, d(quat) = ½ quat ⊗ (δ_ω, 0)."""
    E = np.swapaxes(tangent_map(q), -1, -2).copy()  # R in the position block, 1 on the joints
    x, y, z, w = (q[..., k] for k in range(3, 7))
    zero = np.zeros_like(w)
    cross = np.stack(
        [np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1), np.stack([-y, x, zero], -1)], -2
    )
    E[..., 3:7, 3:6] = 0.0
    E[..., 3:6, 3:6] = 0.5 * (w[..., None, None] * np.eye(3) + cross)
    E[..., 6, 3:6] = -0.5 * np.stack([x, y, z], -1)
    return E


def floating_step_values(robot, q, v, tau, dt: float, method: str) -> tuple[np.ndarray, np.ndarray]:
    """One step of a floating robot's integrator, written as its ``simulate`` computes it
    (src/contact/simulate.rs: each RK4 stage in the tangent space at q)."""
    fd = robot.forward_dynamics
    if method == "euler":  # v' = v + h v̇, q' = q ⊕ h v'
        v1 = v + dt * fd(q, v, tau)
        return robot.integrate(q, v1, dt), v1
    a = fd(q, v, tau)
    kv, acc, last_v, last_a = v, a, v, a
    for weight, h in ((2.0, 0.5 * dt), (2.0, 0.5 * dt), (1.0, dt)):
        qs = robot.integrate(q, last_v, h)
        vs = v + h * last_a
        a = fd(qs, vs, tau)
        kv, acc = kv + weight * vs, acc + weight * a
        last_v, last_a = vs, a
    return robot.integrate(q, kv / 6.0, dt), v + dt / 6.0 * acc


def ambient(robot, q: np.ndarray, p: np.ndarray) -> np.ndarray:
    """A partial in q, (batch..., *tail, nv) in the tangent, as (batch..., *tail, nq): p·T(q)
    for a floating robot, p itself otherwise."""
    if not is_floating(robot):
        return p
    T = tangent_map(q)
    lead = q.shape[:-1]
    tail = p.shape[len(lead) : -1]
    flat = p.reshape(lead + (-1, p.shape[-1]))
    return np.matmul(flat, T).reshape(lead + tail + (q.shape[-1],))


def _repeat_states(q: np.ndarray, nv: int) -> tuple[np.ndarray, np.ndarray]:
    """(N·nv, nq) rows: every state of q repeated nv times, and the unit vectors e₀ … eₙᵥ₋₁
    beside them (state b's k-th copy in row b·nv + k)."""
    q = q.reshape(-1, q.shape[-1])
    return np.repeat(q, nv, axis=0), np.tile(np.eye(nv), (q.shape[0], 1))


def mass_matrix_partials(robot, q: np.ndarray) -> np.ndarray:
    """∂H/∂q, (batch..., nv, nv, nq) with entry (i, k, j) = ∂Hᵢₖ/∂qⱼ: column k of H is RNEA
    at q̇ = 0, q̈ = eₖ without gravity, differentiated by the inverse-dynamics derivatives
    (``Robot.mass_matrix_derivatives``, all columns in one pass; column by column for
    floating robots and robots with mimic joints)."""
    if not is_floating(robot) and not robot.mimic_joints:
        return robot.mass_matrix_derivatives(q)
    nq, nv = dims(robot)
    rows, units = _repeat_states(q, nv)
    dq, _ = _without_gravity(robot).inverse_dynamics_derivatives(rows, np.zeros_like(units), units)
    # dq[b·nv + k, i, j] = ∂(H eₖ)ᵢ/∂qⱼ
    dq = dq.reshape(q.shape[:-1] + (nv, nv, nv)).swapaxes(-3, -2)
    return ambient(robot, q, dq)


def jacobian_partials(robot, q: np.ndarray, frame: str, link: str | None) -> np.ndarray:
    """∂J/∂q, (batch..., 6, n, n) with entry (a, b, k) = ∂Jₐᵦ/∂qₖ: J̇ = Σₖ ∂J/∂qₖ q̇ₖ is
    ``jacobian_dot``, so column k is J̇ at q̇ = eₖ."""
    n = robot.n
    rows, units = _repeat_states(q, n)
    jd = robot.jacobian_dot(rows, units, frame=frame, link=link)  # (N·n, 6, n), row b·n + k
    return np.moveaxis(jd.reshape(q.shape[:-1] + (n, 6, n)), -3, -1)


def floating_jacobian_partials(robot, q: np.ndarray, frame: str, link: str | None) -> np.ndarray:
    """∂J/∂q of a floating robot's frame Jacobian, (batch..., 6, nv, nq), from the world
    Jacobian J (rows [v; ω] at the frame's point p, world axes) alone. As spatial twists
    about the world origin the columns are Sⱼ = (ωⱼ, vⱼ − ωⱼ × p); moving along
    coordinate k turns Sⱼ by Sₖ × Sⱼ when k is an ancestor of j (the free joint's six axes
    turn every axis, their own included), and moves p by the linear part of column k. On
    one path to the frame an ancestor comes first in the velocity order, and the columns of
    joints off that path are zero, so "k before j" is the ancestry that matters. The local
    Jacobian is Rᵀ J, and ∂Rᵀ/∂qₖ = −Rᵀ[ωₖ]ₓ."""
    nv = robot.nv
    J = robot.jacobian(q, frame="world", link=link)
    p = robot.forward_kinematics(q, link=link)[..., :3, 3]
    w = np.swapaxes(J[..., 3:, :], -1, -2)  # (batch..., nv, 3)
    lin = np.swapaxes(J[..., :3, :], -1, -2)
    v0 = lin - np.cross(w, p[..., None, :])
    turns = np.triu(np.ones((nv, nv), dtype=bool), 1)
    turns[:6, :6] = True
    mask = turns[..., None]  # (k, j, 1)
    wk, wj = w[..., :, None, :], w[..., None, :, :]
    dw = np.where(mask, np.cross(wk, wj), 0.0)  # (batch..., k, j, 3)
    dv0 = np.where(mask, np.cross(wk, v0[..., None, :, :]) + np.cross(v0[..., :, None, :], wj), 0.0)
    dlin = dv0 + np.cross(dw, p[..., None, None, :]) + np.cross(wj, lin[..., :, None, :])
    if frame == "local":
        R = robot.forward_kinematics(q, link=link)[..., :3, :3]
        Rt = np.swapaxes(R, -1, -2)[..., None, None, :, :]
        dw = (Rt @ (dw - np.cross(wk, wj))[..., None])[..., 0]
        dlin = (Rt @ (dlin - np.cross(wk, lin[..., None, :, :]))[..., None])[..., 0]
    out = np.concatenate([dlin, dw], axis=-1)  # (batch..., k, j, 6)
    return ambient(robot, q, np.moveaxis(out, (-3, -2, -1), (-1, -2, -3)))


def pose_partials(T: np.ndarray, J: np.ndarray) -> np.ndarray:
    """∂T/∂q, (batch..., 4, 4, n), from the pose T and its base-frame Jacobian J = [Jᵥ; J_ω]:
    ∂p/∂qₖ = Jᵥ eₖ and ∂R/∂qₖ = [J_ω eₖ]ₓ R."""
    n = J.shape[-1]
    out = np.zeros(T.shape + (n,))
    w = np.swapaxes(J[..., 3:, :], -1, -2)[..., :, None, :]  # (batch..., n, 1, 3)
    cols = np.swapaxes(T[..., :3, :3], -1, -2)[..., None, :, :]  # (batch..., 1, 3, 3): columns of R
    dR = np.cross(w, cols)  # (batch..., n, c, a) = (ωₖ × R[:, c])ₐ
    out[..., :3, :3, :] = np.moveaxis(dR, -3, -1).swapaxes(-3, -2)
    out[..., :3, 3, :] = J[..., :3, :]
    return out


def step_values(robot, q, qd, tau, dt: float, method: str) -> tuple[np.ndarray, np.ndarray]:
    """One step of the simulator's integrator, written as ``Robot.simulate`` computes it
    (src/simulate.rs), from the batched forward dynamics."""
    fd = robot.forward_dynamics
    if method == "euler":  # q̇' = q̇ + h q̈, q' = q + h q̇'
        qd1 = qd + dt * fd(q, qd, tau)
        return q + dt * qd1, qd1
    kq, kv = [qd], [fd(q, qd, tau)]
    for c in (0.5, 0.5, 1.0):
        qs = q + c * dt * kq[-1]
        vs = qd + c * dt * kv[-1]
        kq.append(vs)
        kv.append(fd(qs, vs, tau))
    q1 = q + dt / 6.0 * (kq[0] + 2.0 * kq[1] + 2.0 * kq[2] + kq[3])
    qd1 = qd + dt / 6.0 * (kv[0] + 2.0 * kv[1] + 2.0 * kv[2] + kv[3])
    return q1, qd1


class Op:
    """One of the functions with its robot and options. Hashable, equal for equal robots
    and options (JAX reuses what it compiled for equal callbacks). ``n`` is the width of the
    velocities (nv), ``widths`` that of each input (q has nq)."""

    name = ""
    args: tuple[str, ...] = ()

    def __init__(self, robot, **options):
        self.robot = robot
        self.nq, self.n = dims(robot)
        self.widths = tuple(self.nq if a == "q" else self.n for a in self.args)
        self.options = options
        self._key = (type(self), robot, tuple(sorted(options.items())))

    def __eq__(self, other):
        return isinstance(other, Op) and self._key == other._key

    def __hash__(self):
        return hash(self._key)

    def __repr__(self):
        return f"{type(self).__name__}({self.name})"

    def out_tails(self) -> tuple[tuple[int, ...], ...]:
        """The output shapes after the batch dimensions."""
        raise NotImplementedError

    def values(self, *x) -> tuple[np.ndarray, ...]:
        """The outputs for float64 inputs of shape (n,) or (N, n)."""
        raise NotImplementedError

    def partials(self, which, *x) -> dict[tuple[int, int], np.ndarray]:
        """P[o, i] for every output o and every input i with which[i] true."""
        raise NotImplementedError

    def partial_keys(self, which) -> list[tuple[int, int]]:
        """The order of the partials: input by input, outputs within."""
        return [(o, i) for i in range(len(self.args)) if which[i] for o in range(len(self.out_tails()))]

    def partial_tails(self, which) -> list[tuple[int, ...]]:
        tails = self.out_tails()
        return [tails[o] + (self.widths[i],) for o, i in self.partial_keys(which)]


class InverseDynamics(Op):
    name, args = "inverse_dynamics", ("q", "qd", "qdd")

    def out_tails(self):
        return ((self.n,),)

    def values(self, q, qd, qdd):
        return (self.robot.inverse_dynamics(q, qd, qdd),)

    def partials(self, which, q, qd, qdd):
        p = {}
        if which[0] or which[1]:
            dq, p[0, 1] = self.robot.inverse_dynamics_derivatives(q, qd, qdd)
            p[0, 0] = ambient(self.robot, q, dq)
        if which[2]:
            p[0, 2] = self.robot.mass_matrix(q)
        return p


class ForwardDynamics(Op):
    name, args = "forward_dynamics", ("q", "qd", "tau")

    def out_tails(self):
        return ((self.n,),)

    def values(self, q, qd, tau):
        return (self.robot.forward_dynamics(q, qd, tau),)

    def partials(self, which, q, qd, tau):
        if which[0] or which[1] or is_floating(self.robot):
            dq, dqd, minv = self.robot.forward_dynamics_derivatives(q, qd, tau)
            return {(0, 0): ambient(self.robot, q, dq), (0, 1): dqd, (0, 2): minv}
        return {(0, 2): self.robot.mass_matrix_inverse(q)}


class MassMatrix(Op):
    name, args = "mass_matrix", ("q",)

    def out_tails(self):
        return ((self.n, self.n),)

    def values(self, q):
        return (self.robot.mass_matrix(q),)

    def partials(self, which, q):
        return {(0, 0): mass_matrix_partials(self.robot, q)}


class GravityTorques(Op):
    name, args = "gravity_torques", ("q",)

    def out_tails(self):
        return ((self.n,),)

    def values(self, q):
        return (self.robot.gravity_torques(q),)

    def partials(self, which, q):
        zero = np.zeros(q.shape[:-1] + (self.n,))
        return {(0, 0): ambient(self.robot, q, self.robot.inverse_dynamics_derivatives(q, zero, zero)[0])}


class BiasTorques(Op):
    name, args = "bias_torques", ("q", "qd")

    def out_tails(self):
        return ((self.n,),)

    def values(self, q, qd):
        return (self.robot.bias_torques(q, qd),)

    def partials(self, which, q, qd):
        dq, dqd = self.robot.inverse_dynamics_derivatives(q, qd, np.zeros_like(qd))
        return {(0, 0): ambient(self.robot, q, dq), (0, 1): dqd}


class ForwardKinematics(Op):
    name, args = "forward_kinematics", ("q",)

    def out_tails(self):
        return ((4, 4),)

    def values(self, q):
        return (self.robot.forward_kinematics(q, link=self.options["link"]),)

    def partials(self, which, q):
        T = self.robot.forward_kinematics(q, link=self.options["link"])
        frame = "world" if is_floating(self.robot) else "base"
        J = self.robot.jacobian(q, frame=frame, link=self.options["link"])
        return {(0, 0): ambient(self.robot, q, pose_partials(T, J))}


class Jacobian(Op):
    name, args = "jacobian", ("q",)

    def out_tails(self):
        return ((6, self.n),)

    def values(self, q):
        return (self.robot.jacobian(q, frame=self.options["frame"], link=self.options["link"]),)

    def partials(self, which, q):
        partials = floating_jacobian_partials if is_floating(self.robot) else jacobian_partials
        return {(0, 0): partials(self.robot, q, self.options["frame"], self.options["link"])}


class Step(Op):
    name, args = "step", ("q", "qd", "tau")

    def out_tails(self):
        return ((self.nq,), (self.n,))

    def values(self, q, qd, tau):
        values = floating_step_values if is_floating(self.robot) else step_values
        return values(self.robot, q, qd, tau, self.options["dt"], self.options["method"])

    def partials(self, which, q, qd, tau):
        A, B = self.robot.step_derivatives(q, qd, tau, self.options["dt"], method=self.options["method"])
        if is_floating(self.robot):
            return self._floating_partials(which, q, qd, tau, A, B)
        n = self.n
        blocks = {0: A[..., :, :n], 1: A[..., :, n:], 2: B}
        return {(o, i): blocks[i][..., o * n : (o + 1) * n, :] for i in range(3) if which[i] for o in range(2)}

    def _floating_partials(self, which, q, qd, tau, A, B):
        """The tangent-space (A, B) in ambient coordinates: rows of q' through E(q'),
        columns of q through T(q)."""
        nv = self.n
        q1, _ = self.values(q, qd, tau)
        E = tangent_to_ambient(q1)
        blocks = {0: A[..., :, :nv], 1: A[..., :, nv:], 2: B}
        p = {}
        for i in range(3):
            if not which[i]:
                continue
            top, bottom = blocks[i][..., :nv, :], blocks[i][..., nv:, :]
            p[0, i], p[1, i] = np.matmul(E, top), bottom
            if i == 0:
                p[0, i], p[1, i] = ambient(self.robot, q, p[0, i]), ambient(self.robot, q, p[1, i])
        return p


def evaluate(op: Op, xs, values: bool = True, which=None) -> list[np.ndarray]:
    """The outputs (when `values`) and then the partials that `which` asks for, in the
    order of ``op.partial_keys(which)``: inputs float64 arrays of one shape (batch..., n),
    the batch dimensions folded into one batch (a single state passed as one), the results
    given the batch dimensions back."""
    lead = xs[0].shape[:-1]
    if lead:
        rows = math.prod(lead)
        xs = [np.ascontiguousarray(x).reshape(rows, x.shape[-1]) for x in xs]
    else:
        xs = [np.ascontiguousarray(x) for x in xs]
    norm = None
    if is_floating(op.robot):  # f(normalize(q)): the kernels take unit quaternions
        q = np.array(xs[0])
        norm = np.linalg.norm(q[..., 3:7], axis=-1, keepdims=True)
        if not np.all(norm > 1e-6):
            raise ValueError(f"q: expected a base quaternion q[3:7] of nonzero norm, got norm {float(norm.min()):.3e}")
        # unit to rounding: used as given, so that values equal the methods' bitwise
        q[..., 3:7] /= np.where(np.abs(norm - 1.0) > 1e-14, norm, 1.0)
        xs = [q] + list(xs[1:])
    out, tails = [], []
    if values:
        out += list(op.values(*xs))
        tails += list(op.out_tails())
    if which is not None and any(which):
        p = op.partials(which, *xs)
        for key in op.partial_keys(which):
            if norm is not None and key[1] == 0:  # d(q/|q|) = (1 − q̂q̂ᵀ) dq / |q|
                p[key] = np.array(p[key])
                scale = norm.reshape(norm.shape[:-1] + (1,) * (p[key].ndim - norm.ndim + 1))
                p[key][..., 3:7] /= scale
            out.append(p[key])
        tails += op.partial_tails(which)
    return [np.asarray(o).reshape(lead + t) for o, t in zip(out, tails)]


def cotangents(op: Op, which, xs, grads) -> list[np.ndarray]:
    """Σₒ P[o, i]ᵀ ȳₒ for every input i with which[i] true: the vector-Jacobian products
    for the output cotangents `grads` (float64, (batch..., *tailₒ)), in numpy, the batch
    folded into one (plain loops, no BLAS threads)."""
    lead = xs[0].shape[:-1]
    rows = math.prod(lead)
    partials = dict(zip(op.partial_keys(which), evaluate(op, xs, values=False, which=which)))
    out = []
    for i in range(len(op.args)):
        if not which[i]:
            continue
        w = op.widths[i]
        g = np.zeros((rows, w))
        for o, tail in enumerate(op.out_tails()):
            m = math.prod(tail)
            p = partials[o, i].reshape(rows, m, w)
            g += np.einsum("bm,bmn->bn", np.asarray(grads[o]).reshape(rows, m), p)
        out.append(g.reshape(lead + (w,)))
    return out


# --------------------------------------------------------------------------------------
# arguments


def check_robot(robot) -> None:
    from . import FloatingRobot, Robot

    if not isinstance(robot, (Robot, FloatingRobot)):
        raise TypeError(f"robot: expected a robodyn.Robot or robodyn.FloatingRobot, got {type(robot).__name__}")


def default_frame(robot, frame: str | None) -> str:
    """The Jacobian's frame: "base" for a fixed-base robot, "world" for a floating one."""
    if frame is None:
        return "world" if is_floating(robot) else "base"
    return frame


def check_link(robot, link, frame: str | None = None) -> None:
    frame = default_frame(robot, frame)
    if link is not None and not isinstance(link, str):
        raise ValueError(f"link: expected a link name (str) or None, got {type(link).__name__}")
    if not isinstance(frame, str):
        expected = '"world" or "local"' if is_floating(robot) else '"base" or "tool"'
        raise ValueError(f"frame: expected {expected}, got {type(frame).__name__}")
    q = robot.neutral() if is_floating(robot) else np.zeros(robot.n)
    robot.jacobian(q, frame=frame, link=link)  # an unknown link or frame fails now


def check_step(dt, method: str) -> tuple[float, str]:
    if isinstance(dt, bool) or not isinstance(dt, (int, float, np.integer, np.floating)):
        raise ValueError(f"dt: expected a Python number (static, not traced), got {type(dt).__name__}")
    dt = float(dt)
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt: expected a finite step > 0, got {dt}")
    if method not in METHODS:
        raise ValueError(f'method: expected "euler" or "rk4", got {method!r}')
    return dt, METHODS[method]


def broadcast_error(names, shapes) -> ValueError:
    listed = ", ".join(f"{name} {tuple(s)}" for name, s in zip(names, shapes))
    return ValueError(f"{', '.join(names)}: expected batch dimensions that broadcast, got {listed}")
