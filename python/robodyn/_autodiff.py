"""The numpy side of robodyn.jax and robodyn.torch: each differentiable function as an
operation on batches of float64 states, with its values and its partial derivatives from
robodyn's analytical kernels.

An operation maps inputs x₀ … xₖ₋₁, each (batch..., n), to outputs y₀ … yₘ₋₁, each
(batch..., *tailₒ). Its partial ``P[o, i]`` = ∂yₒ/∂xᵢ has shape (batch..., *tailₒ, n), so
that the tangent of yₒ is Σᵢ P[o, i] · δxᵢ and the cotangent of xᵢ is Σₒ P[o, i]ᵀ · ȳₒ
(contractions over the last axis, and over the output axes); the frameworks write these
two linear maps in their own operations.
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


def _repeat_states(q: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(N·n, n) rows: every state of q repeated n times, and the unit vectors e₀ … eₙ₋₁
    beside them (state b's k-th copy in row b·n + k)."""
    q = q.reshape(-1, n)
    return np.repeat(q, n, axis=0), np.tile(np.eye(n), (q.shape[0], 1))


def mass_matrix_partials(robot, q: np.ndarray) -> np.ndarray:
    """∂H/∂q, (batch..., n, n, n) with entry (i, k, j) = ∂Hᵢₖ/∂qⱼ: column k of H is RNEA at
    q̇ = 0, q̈ = eₖ without gravity, differentiated by the inverse-dynamics derivatives."""
    n = robot.n
    rows, units = _repeat_states(q, n)
    dq, _ = _without_gravity(robot).inverse_dynamics_derivatives(rows, np.zeros_like(rows), units)
    # dq[b·n + k, i, j] = ∂(H eₖ)ᵢ/∂qⱼ
    return dq.reshape(q.shape[:-1] + (n, n, n)).swapaxes(-3, -2)


def jacobian_partials(robot, q: np.ndarray, frame: str, link: str | None) -> np.ndarray:
    """∂J/∂q, (batch..., 6, n, n) with entry (a, b, k) = ∂Jₐᵦ/∂qₖ: J̇ = Σₖ ∂J/∂qₖ q̇ₖ is
    ``jacobian_dot``, so column k is J̇ at q̇ = eₖ."""
    n = robot.n
    rows, units = _repeat_states(q, n)
    jd = robot.jacobian_dot(rows, units, frame=frame, link=link)  # (N·n, 6, n), row b·n + k
    return np.moveaxis(jd.reshape(q.shape[:-1] + (n, 6, n)), -3, -1)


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
    and options (JAX reuses what it compiled for equal callbacks)."""

    name = ""
    args: tuple[str, ...] = ()

    def __init__(self, robot, **options):
        self.robot = robot
        self.n = robot.n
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
        return [tails[o] + (self.n,) for o, _ in self.partial_keys(which)]


class InverseDynamics(Op):
    name, args = "inverse_dynamics", ("q", "qd", "qdd")

    def out_tails(self):
        return ((self.n,),)

    def values(self, q, qd, qdd):
        return (self.robot.inverse_dynamics(q, qd, qdd),)

    def partials(self, which, q, qd, qdd):
        p = {}
        if which[0] or which[1]:
            p[0, 0], p[0, 1] = self.robot.inverse_dynamics_derivatives(q, qd, qdd)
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
        if which[0] or which[1]:
            dq, dqd, minv = self.robot.forward_dynamics_derivatives(q, qd, tau)
            return {(0, 0): dq, (0, 1): dqd, (0, 2): minv}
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
        zero = np.zeros_like(q)
        return {(0, 0): self.robot.inverse_dynamics_derivatives(q, zero, zero)[0]}


class BiasTorques(Op):
    name, args = "bias_torques", ("q", "qd")

    def out_tails(self):
        return ((self.n,),)

    def values(self, q, qd):
        return (self.robot.bias_torques(q, qd),)

    def partials(self, which, q, qd):
        dq, dqd = self.robot.inverse_dynamics_derivatives(q, qd, np.zeros_like(q))
        return {(0, 0): dq, (0, 1): dqd}


class ForwardKinematics(Op):
    name, args = "forward_kinematics", ("q",)

    def out_tails(self):
        return ((4, 4),)

    def values(self, q):
        return (self.robot.forward_kinematics(q, link=self.options["link"]),)

    def partials(self, which, q):
        T = self.robot.forward_kinematics(q, link=self.options["link"])
        J = self.robot.jacobian(q, frame="base", link=self.options["link"])
        return {(0, 0): pose_partials(T, J)}


class Jacobian(Op):
    name, args = "jacobian", ("q",)

    def out_tails(self):
        return ((6, self.n),)

    def values(self, q):
        return (self.robot.jacobian(q, frame=self.options["frame"], link=self.options["link"]),)

    def partials(self, which, q):
        return {(0, 0): jacobian_partials(self.robot, q, self.options["frame"], self.options["link"])}


class Step(Op):
    name, args = "step", ("q", "qd", "tau")

    def out_tails(self):
        return ((self.n,), (self.n,))

    def values(self, q, qd, tau):
        return step_values(self.robot, q, qd, tau, self.options["dt"], self.options["method"])

    def partials(self, which, q, qd, tau):
        A, B = self.robot.step_derivatives(q, qd, tau, self.options["dt"], method=self.options["method"])
        n = self.n
        blocks = {0: A[..., :, :n], 1: A[..., :, n:], 2: B}
        return {(o, i): blocks[i][..., o * n : (o + 1) * n, :] for i in range(3) if which[i] for o in range(2)}


def evaluate(op: Op, xs, values: bool = True, which=None) -> list[np.ndarray]:
    """The outputs (when `values`) and then the partials that `which` asks for, in the
    order of ``op.partial_keys(which)``: inputs float64 arrays of one shape (batch..., n),
    the batch dimensions folded into one batch (a single state passed as one), the results
    given the batch dimensions back."""
    lead = xs[0].shape[:-1]
    if lead:
        rows = math.prod(lead)
        xs = [np.ascontiguousarray(x).reshape(rows, op.n) for x in xs]
    else:
        xs = [np.ascontiguousarray(x) for x in xs]
    out, tails = [], []
    if values:
        out += list(op.values(*xs))
        tails += list(op.out_tails())
    if which is not None and any(which):
        p = op.partials(which, *xs)
        out += [p[key] for key in op.partial_keys(which)]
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
        g = np.zeros((rows, op.n))
        for o, tail in enumerate(op.out_tails()):
            m = math.prod(tail)
            p = partials[o, i].reshape(rows, m, op.n)
            g += np.einsum("bm,bmn->bn", np.asarray(grads[o]).reshape(rows, m), p)
        out.append(g.reshape(lead + (op.n,)))
    return out


# --------------------------------------------------------------------------------------
# arguments


def check_robot(robot) -> None:
    from . import Robot

    if not isinstance(robot, Robot):
        raise TypeError(f"robot: expected a robodyn.Robot, got {type(robot).__name__}")


def check_link(robot, link, frame: str = "base") -> None:
    if link is not None and not isinstance(link, str):
        raise ValueError(f"link: expected a link name (str) or None, got {type(link).__name__}")
    if not isinstance(frame, str):
        raise ValueError(f'frame: expected "base" or "tool", got {type(frame).__name__}')
    robot.jacobian(np.zeros(robot.n), frame=frame, link=link)  # an unknown link or frame fails now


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
