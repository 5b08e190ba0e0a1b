"""robodyn's dynamics as differentiable JAX functions: ``jax.jit``, ``jax.vmap``, ``jax.grad``.

Each function takes a robot and JAX (or numpy) arrays whose last axis is the joint axis,
with any leading batch dimensions (broadcast against each other), and returns JAX arrays::

    import jax, jax.numpy as jnp
    import robodyn, robodyn.jax as rj

    jax.config.update("jax_enable_x64", True)
    robot = robodyn.models.puma560()

    def cost(q, qd, qdd):
        return jnp.sum(rj.inverse_dynamics(robot, q, qd, qdd) ** 2)

    grad = jax.jit(jax.grad(cost, argnums=(0, 1, 2)))      # the robot is static: closed over
    dq, dqd, dqdd = jax.vmap(grad)(Q, QD, QDD)              # (N, 6) each: one batched call

- ``inverse_dynamics(robot, q, qd, qdd)`` τ (RNEA); ``forward_dynamics(robot, q, qd, tau)`` q̈
  (ABA); ``mass_matrix(robot, q)`` H (CRBA); ``gravity_torques(robot, q)`` G;
  ``bias_torques(robot, q, qd)`` C q̇ + G; ``forward_kinematics(robot, q, link=None)`` the
  4×4 pose; ``jacobian(robot, q, frame="base", link=None)`` the 6×n geometric Jacobian;
  ``step(robot, q, qd, tau, dt, method="rk4")`` one step (q', q̇') of the simulator's
  integrator ("euler": semi-implicit Euler, or "rk4"), τ held over the step, as in
  :meth:`robodyn.Robot.simulate` and :meth:`robodyn.Robot.step_derivatives`.

**Values** are robodyn's own: under ``jax.jit`` and ``jax.vmap`` the result is bitwise the
numpy method's on the same batch. Any leading dimensions, and every ``jax.vmap`` around a
call, fold into one batched call of the compiled kernels (which run without the GIL on all
cores), never a Python loop over states.

**Derivatives** are analytical, given as JVP rules (``jax.custom_jvp``) linear in the
tangents, so forward mode (``jvp``, ``jacfwd``) and reverse mode (``grad``, ``vjp``,
``jacrev``) both work; the derivative matrices come from one batched call on the primal
states and only those the nonzero tangents need are computed:

- inverse dynamics: ``inverse_dynamics_derivatives`` (∂τ/∂q, ∂τ/∂q̇) and ∂τ/∂q̈ = H;
- forward dynamics: ``forward_dynamics_derivatives`` (∂q̈/∂q, ∂q̈/∂q̇, H⁻¹), or
  ``mass_matrix_inverse`` alone when only τ moves;
- gravity and bias torques: the inverse-dynamics derivatives at q̈ = 0 (and q̇ = 0);
- mass matrix: column k of H is RNEA(q, 0, eₖ) without gravity, so ∂Hₖ/∂q is the
  inverse-dynamics derivative at q̇ = 0, q̈ = eₖ of the robot without gravity (n rows of
  the batched derivative kernel per state);
- forward kinematics: the base-frame Jacobian J = [Jᵥ; J_ω]: dp = Jᵥ δq, dR = [J_ω δq]ₓ R;
- Jacobian: J̇(q, q̇) = Σₖ ∂J/∂qₖ q̇ₖ, so ∂J/∂qₖ = ``jacobian_dot(q, eₖ)``;
- step: ``step_derivatives`` (A_d, B_d) of the same integrator step.

Second derivatives (``jax.hessian``, a ``jvp`` of a ``grad``) raise NotImplementedError.

**dtypes and devices.** The kernels compute in float64: enable it with
``jax.config.update("jax_enable_x64", True)``. Inputs of another floating dtype (float32,
as JAX makes them without x64) are computed in float64 from their values and the results
cast back to that dtype (the promoted dtype of the inputs); integer inputs are taken as
JAX's default float. Arrays on a device other than the CPU are a ValueError: the kernels
run on the host.

**Why a callback, and what an XLA primitive would save.** The kernels are called through
``jax.pure_callback`` (``vmap_method="broadcast_all"``): a host callback that XLA calls
with the input buffers, which numpy reads without a copy. A ``jax.ffi`` custom call would
be a real XLA primitive: the compiled kernels called from XLA's own thread with the
buffers, without the Python interpreter — no GIL taken, no numpy arrays wrapped, no Python
frames per call. robodyn does not export FFI handlers yet (they would live in the compiled
extension, as PyCapsules), so this module uses the callback, whose cost is a fixed
overhead per call, not per state: on a 2-core AMD EPYC host, jitted Puma 560 inverse
dynamics takes about 13 μs for one state against the kernel's 1.3 μs from numpy (the
~12 μs difference is the callback: what ``jax.ffi`` would save, most of the cost of a
single-state call), and 0.35 ms for 1,000 states against 0.33 ms (the same ~15 μs: 5 %).
Batch the states (leading dimensions or ``vmap``) and the overhead vanishes.

Errors: a wrong shape, dtype, link name, frame, ``dt`` or method raises ValueError at trace
time naming the argument; a non-finite state is found by the kernel at run time (under
``jit``, JAX re-raises the kernel's ValueError from the callback). Needs the ``jax`` extra
(``pip install 'robodyn[jax]'``).
"""

from __future__ import annotations

import functools
import math
import numpy as np

try:
    import jax as _jax
    import jax.numpy as _jnp
    from jax.custom_derivatives import SymbolicZero as _SymbolicZero
except ImportError as e:  # pragma: no cover - depends on the environment
    raise ImportError("robodyn.jax needs JAX: pip install 'robodyn[jax]'") from e

__all__ = [
    "inverse_dynamics",
    "forward_dynamics",
    "mass_matrix",
    "gravity_torques",
    "bias_torques",
    "forward_kinematics",
    "jacobian",
    "step",
]

_METHODS = {"euler": "euler", "semi_implicit_euler": "euler", "rk4": "rk4"}


# --------------------------------------------------------------------------------------
# the host side: numpy in, robodyn's kernels, numpy out


@functools.lru_cache(maxsize=16)
def _without_gravity(robot):
    """The robot with zero gravity: its RNEA at q̇ = 0, q̈ = eₖ is column k of H exactly."""
    return robot.with_gravity(np.zeros(3))


def _repeat_states(q: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(N·n, n) rows: every state of q repeated n times, and the unit vectors e₀ … eₙ₋₁
    beside them (state b's k-th copy in row b·n + k)."""
    q = q.reshape(-1, n)
    return np.repeat(q, n, axis=0), np.tile(np.eye(n), (q.shape[0], 1))


def _mass_matrix_partials(robot, q: np.ndarray) -> np.ndarray:
    """∂H/∂q, (..., n, n, n) with entry (i, k, j) = ∂Hᵢₖ/∂qⱼ."""
    n = robot.n
    rows, units = _repeat_states(q, n)
    dq, _ = _without_gravity(robot).inverse_dynamics_derivatives(rows, np.zeros_like(rows), units)
    # dq[b·n + k, i, j] = ∂(H eₖ)ᵢ/∂qⱼ
    return dq.reshape(q.shape[:-1] + (n, n, n)).swapaxes(-3, -2)


def _jacobian_partials(robot, q: np.ndarray, frame: str, link: str | None) -> np.ndarray:
    """∂J/∂q, (..., 6, n, n) with entry (a, b, k) = ∂Jₐᵦ/∂qₖ (J̇ at q̇ = eₖ)."""
    n = robot.n
    rows, units = _repeat_states(q, n)
    jd = robot.jacobian_dot(rows, units, frame=frame, link=link)  # (N·n, 6, n), row b·n + k
    return np.moveaxis(jd.reshape(q.shape[:-1] + (n, 6, n)), -3, -1)


def _step_values(robot, q, qd, tau, dt: float, method: str) -> tuple[np.ndarray, np.ndarray]:
    """One step of the simulator's integrator, written as ``Robot.simulate`` computes it
    (robodyn's src/simulate.rs), from the batched forward dynamics."""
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


class _Op:
    """One of the functions with its robot and options: hashable (equal ops make equal
    callbacks, so that JAX reuses what it compiled for them)."""

    name = ""
    args: tuple[str, ...] = ()

    def __init__(self, robot, **options):
        self.robot = robot
        self.n = robot.n
        self.options = options
        self._key = (type(self), robot, tuple(sorted(options.items())))

    def __eq__(self, other):
        return isinstance(other, _Op) and self._key == other._key

    def __hash__(self):
        return hash(self._key)

    def __repr__(self):
        return f"robodyn.jax.{self.name}"

    # Shapes after the batch dimensions: of the outputs, and of the derivative matrices
    # that the tangents `which` (a bool per argument) need.
    def out_tails(self) -> tuple[tuple[int, ...], ...]:
        raise NotImplementedError

    def partial_tails(self, which) -> tuple[tuple[int, ...], ...]:
        raise NotImplementedError

    def values(self, *x) -> tuple[np.ndarray, ...]:
        """The outputs for float64 inputs (n,) or (N, n)."""
        raise NotImplementedError

    def partials(self, which, *x) -> tuple[np.ndarray, ...]:
        raise NotImplementedError

    def tangents(self, outs, mats, dx) -> tuple:
        """The output tangents: linear in `dx` (None where a tangent is zero)."""
        raise NotImplementedError


def _mv(m, v):
    return _jnp.einsum("...ij,...j->...i", m, v)


def _sum(terms, shape, dtype):
    terms = [t for t in terms if t is not None]
    if not terms:
        return _jnp.zeros(shape, dtype)
    return functools.reduce(lambda a, b: a + b, terms)


class _InverseDynamics(_Op):
    name, args = "inverse_dynamics", ("q", "qd", "qdd")

    def out_tails(self):
        return ((self.n,),)

    def values(self, q, qd, qdd):
        return (self.robot.inverse_dynamics(q, qd, qdd),)

    def partial_tails(self, which):
        n = self.n
        return ((n, n),) * (2 if which[0] or which[1] else 0) + ((n, n),) * which[2]

    def partials(self, which, q, qd, qdd):
        out = ()
        if which[0] or which[1]:
            out += self.robot.inverse_dynamics_derivatives(q, qd, qdd)
        if which[2]:
            out += (self.robot.mass_matrix(q),)
        return out

    def tangents(self, outs, mats, dx):
        dq, dqd, dqdd = dx
        mats = list(mats)
        terms = []
        if dq is not None or dqd is not None:
            a, b = mats.pop(0), mats.pop(0)
            terms += [_mv(a, dq) if dq is not None else None, _mv(b, dqd) if dqd is not None else None]
        if dqdd is not None:
            terms.append(_mv(mats.pop(0), dqdd))
        return (_sum(terms, outs[0].shape, outs[0].dtype),)


class _ForwardDynamics(_Op):
    name, args = "forward_dynamics", ("q", "qd", "tau")

    def out_tails(self):
        return ((self.n,),)

    def values(self, q, qd, tau):
        return (self.robot.forward_dynamics(q, qd, tau),)

    def partial_tails(self, which):
        n = self.n
        return ((n, n),) * (3 if which[0] or which[1] else 1)

    def partials(self, which, q, qd, tau):
        if which[0] or which[1]:
            return self.robot.forward_dynamics_derivatives(q, qd, tau)
        return (self.robot.mass_matrix_inverse(q),)

    def tangents(self, outs, mats, dx):
        dq, dqd, dtau = dx
        if len(mats) == 3:
            a, b, minv = mats
            terms = [_mv(a, dq) if dq is not None else None, _mv(b, dqd) if dqd is not None else None]
        else:
            (minv,), terms = mats, []
        if dtau is not None:
            terms.append(_mv(minv, dtau))
        return (_sum(terms, outs[0].shape, outs[0].dtype),)


class _MassMatrix(_Op):
    name, args = "mass_matrix", ("q",)

    def out_tails(self):
        return ((self.n, self.n),)

    def values(self, q):
        return (self.robot.mass_matrix(q),)

    def partial_tails(self, which):
        return ((self.n, self.n, self.n),)

    def partials(self, which, q):
        return (_mass_matrix_partials(self.robot, q),)

    def tangents(self, outs, mats, dx):
        return (_jnp.einsum("...ikj,...j->...ik", mats[0], dx[0]),)


class _GravityTorques(_Op):
    name, args = "gravity_torques", ("q",)

    def out_tails(self):
        return ((self.n,),)

    def values(self, q):
        return (self.robot.gravity_torques(q),)

    def partial_tails(self, which):
        return ((self.n, self.n),)

    def partials(self, which, q):
        zero = np.zeros_like(q)
        return (self.robot.inverse_dynamics_derivatives(q, zero, zero)[0],)

    def tangents(self, outs, mats, dx):
        return (_mv(mats[0], dx[0]),)


class _BiasTorques(_Op):
    name, args = "bias_torques", ("q", "qd")

    def out_tails(self):
        return ((self.n,),)

    def values(self, q, qd):
        return (self.robot.bias_torques(q, qd),)

    def partial_tails(self, which):
        return ((self.n, self.n),) * 2

    def partials(self, which, q, qd):
        return self.robot.inverse_dynamics_derivatives(q, qd, np.zeros_like(q))

    def tangents(self, outs, mats, dx):
        dq, dqd = dx
        terms = [_mv(mats[0], dq) if dq is not None else None, _mv(mats[1], dqd) if dqd is not None else None]
        return (_sum(terms, outs[0].shape, outs[0].dtype),)


class _ForwardKinematics(_Op):
    name, args = "forward_kinematics", ("q",)

    def out_tails(self):
        return ((4, 4),)

    def values(self, q):
        return (self.robot.forward_kinematics(q, link=self.options["link"]),)

    def partial_tails(self, which):
        return ((6, self.n),)

    def partials(self, which, q):
        return (self.robot.jacobian(q, frame="base", link=self.options["link"]),)

    def tangents(self, outs, mats, dx):
        (T,), (J,) = outs, mats
        twist = _mv(J, dx[0])
        v, w = twist[..., :3], twist[..., 3:]
        R = T[..., :3, :3]
        # dR = [ω]ₓ R: column c of dR is ω × (column c of R).
        dR = _jnp.swapaxes(_jnp.cross(w[..., None, :], _jnp.swapaxes(R, -1, -2)), -1, -2)
        top = _jnp.concatenate([dR, v[..., :, None]], axis=-1)
        return (_jnp.concatenate([top, _jnp.zeros_like(T[..., 3:, :])], axis=-2),)


class _Jacobian(_Op):
    name, args = "jacobian", ("q",)

    def out_tails(self):
        return ((6, self.n),)

    def values(self, q):
        return (self.robot.jacobian(q, frame=self.options["frame"], link=self.options["link"]),)

    def partial_tails(self, which):
        return ((6, self.n, self.n),)

    def partials(self, which, q):
        return (_jacobian_partials(self.robot, q, self.options["frame"], self.options["link"]),)

    def tangents(self, outs, mats, dx):
        return (_jnp.einsum("...abk,...k->...ab", mats[0], dx[0]),)


class _Step(_Op):
    name, args = "step", ("q", "qd", "tau")

    def out_tails(self):
        return ((self.n,), (self.n,))

    def values(self, q, qd, tau):
        return _step_values(self.robot, q, qd, tau, self.options["dt"], self.options["method"])

    def partial_tails(self, which):
        n = self.n
        return ((2 * n, 2 * n), (2 * n, n))

    def partials(self, which, q, qd, tau):
        return self.robot.step_derivatives(q, qd, tau, self.options["dt"], method=self.options["method"])

    def tangents(self, outs, mats, dx):
        (A, B), n = mats, self.n
        dq, dqd, dtau = dx
        terms = [
            _mv(A[..., :n], dq) if dq is not None else None,
            _mv(A[..., n:], dqd) if dqd is not None else None,
            _mv(B, dtau) if dtau is not None else None,
        ]
        dx1 = _sum(terms, outs[0].shape[:-1] + (2 * n,), outs[0].dtype)
        return (dx1[..., :n], dx1[..., n:])


class _Host:
    """The callable that XLA calls with the inputs stacked into one array of shape
    (batch..., k, n) (every input of a pure callback costs a transfer of its own): the batch
    dimensions (``vmap``'s among them) folded into one (N, n) batch per input, a single
    state passed as one; outputs reshaped back and cast to `dtype`. Equal for equal
    arguments."""

    def __init__(self, op: _Op, which: tuple[bool, ...] | None, dtype):
        self.op, self.which, self.dtype = op, which, np.dtype(dtype)
        self._key = (op, which, self.dtype)

    def __eq__(self, other):
        return isinstance(other, _Host) and self._key == other._key

    def __hash__(self):
        return hash(self._key)

    def __call__(self, stacked):
        op = self.op
        stacked = np.asarray(stacked, dtype=np.float64)
        lead = stacked.shape[:-2]
        if lead:
            stacked = stacked.reshape((math.prod(lead),) + stacked.shape[-2:])
        # The kernels read contiguous rows fastest: one transposing copy for all inputs.
        x = list(np.ascontiguousarray(np.moveaxis(stacked, -2, 0)))
        if self.which is None:
            outs, tails = op.values(*x), op.out_tails()
        else:
            outs = op.values(*x) + op.partials(self.which, *x)
            tails = op.out_tails() + op.partial_tails(self.which)
        return tuple(np.asarray(o).reshape(lead + t).astype(self.dtype, copy=False) for o, t in zip(outs, tails))


def _callback(op: _Op, which, xs):
    lead, dtype = xs[0].shape[:-1], xs[0].dtype
    tails = op.out_tails() + (op.partial_tails(which) if which is not None else ())
    specs = tuple(_jax.ShapeDtypeStruct(lead + t, dtype) for t in tails)
    stacked = _jnp.stack(xs, axis=-2)
    return _jax.pure_callback(_Host(op, which, dtype), specs, stacked, vmap_method="broadcast_all")


# --------------------------------------------------------------------------------------
# the JAX side: custom JVP rules over the host's values and derivative matrices


@functools.partial(_jax.custom_jvp, nondiff_argnums=(0,))
def _apply(op: _Op, *xs):
    return _callback(op, None, xs)


@functools.partial(_jax.custom_jvp, nondiff_argnums=(0, 1))
def _linearization(op: _Op, which, *xs):
    """The values and the derivative matrices at the primal point (differentiable once)."""
    return _callback(op, which, xs)


@_linearization.defjvp
def _second_order(op, which, primals, tangents):
    raise NotImplementedError(
        f"robodyn.jax.{op.name}: second derivatives are not implemented (the derivative "
        "matrices are robodyn's analytical first derivatives and have no derivative rule)"
    )


def _apply_jvp(op: _Op, primals, tangents):
    zero = [isinstance(t, _SymbolicZero) for t in tangents]
    which = tuple(not z for z in zero)
    k = len(op.out_tails())
    res = _linearization(op, which, *primals)
    outs, mats = tuple(res[:k]), tuple(res[k:])
    if not any(which):
        return outs, tuple(_jnp.zeros_like(o) for o in outs)
    dx = tuple(None if z else t for z, t in zip(zero, tangents))
    return outs, tuple(op.tangents(outs, mats, dx))


_apply.defjvp(_apply_jvp, symbolic_zeros=True)


# --------------------------------------------------------------------------------------
# checking the arguments


def _check_robot(robot) -> None:
    from . import Robot

    if not isinstance(robot, Robot):
        raise TypeError(f"robot: expected a robodyn.Robot, got {type(robot).__name__}")


def _platform(x) -> str:
    if isinstance(x, _jax.core.Tracer):
        return _jax.default_backend()
    devices = getattr(x, "devices", None)
    if callable(devices):
        platforms = {d.platform for d in devices()}
        return "cpu" if platforms == {"cpu"} else ", ".join(sorted(platforms))
    return "cpu"  # numpy and Python numbers live on the host


def _inputs(op: _Op, arrays) -> list:
    """The arrays as one floating dtype and one shape (batch..., n), on the CPU."""
    n, xs = op.n, []
    for name, a in zip(op.args, arrays):
        platform = _platform(a)
        if platform != "cpu":
            raise ValueError(
                f"{name}: expected an array on the CPU (robodyn's kernels run on the host), "
                f"got one on {platform}; move it with jax.device_put(x, jax.devices('cpu')[0])"
            )
        x = _jnp.asarray(a)
        if not (_jnp.issubdtype(x.dtype, _jnp.floating) or _jnp.issubdtype(x.dtype, _jnp.integer) or x.dtype == bool):
            raise ValueError(f"{name}: expected an array of real numbers, got dtype {x.dtype}")
        if x.ndim == 0 or x.shape[-1] != n:
            raise ValueError(f"{name}: expected shape (..., {n}), got {tuple(x.shape)}")
        xs.append(x)
    floats = [x for x in xs if _jnp.issubdtype(x.dtype, _jnp.floating)]
    dtype = _jnp.result_type(*floats) if floats else _jnp.result_type(float)
    try:
        lead = np.broadcast_shapes(*(x.shape[:-1] for x in xs))
    except ValueError:
        shapes = ", ".join(f"{name} {tuple(x.shape)}" for name, x in zip(op.args, xs))
        raise ValueError(f"{', '.join(op.args)}: expected batch dimensions that broadcast, got {shapes}") from None
    return [_jnp.broadcast_to(x.astype(dtype), lead + (n,)) for x in xs]


def _run(op: _Op, *arrays):
    return _apply(op, *_inputs(op, arrays))


def _check_link(robot, link, frame="base") -> None:
    if link is not None and not isinstance(link, str):
        raise ValueError(f"link: expected a link name (str) or None, got {type(link).__name__}")
    robot.jacobian(np.zeros(robot.n), frame=frame, link=link)  # an unknown link or frame fails now


# --------------------------------------------------------------------------------------
# the functions


def inverse_dynamics(robot, q, qd, qdd):
    """τ = RNEA(q, q̇, q̈) = H(q) q̈ + C(q, q̇) q̇ + G(q): (..., n) arrays in, (..., n) out.
    Derivatives: ``inverse_dynamics_derivatives`` and H. See
    :meth:`robodyn.Robot.inverse_dynamics`."""
    _check_robot(robot)
    return _run(_InverseDynamics(robot), q, qd, qdd)[0]


def forward_dynamics(robot, q, qd, tau):
    """q̈ = H⁻¹(τ − C q̇ − G) by ABA: (..., n) arrays in, (..., n) out. Derivatives:
    ``forward_dynamics_derivatives``. See :meth:`robodyn.Robot.forward_dynamics`."""
    _check_robot(robot)
    return _run(_ForwardDynamics(robot), q, qd, tau)[0]


def mass_matrix(robot, q):
    """H(q) by CRBA: (..., n) in, (..., n, n) out. Derivative: column k of H is RNEA(q, 0, eₖ)
    without gravity, differentiated by ``inverse_dynamics_derivatives``. See
    :meth:`robodyn.Robot.mass_matrix`."""
    _check_robot(robot)
    return _run(_MassMatrix(robot), q)[0]


def gravity_torques(robot, q):
    """G(q): (..., n) in, (..., n) out. Derivative: ∂τ/∂q of RNEA at q̇ = q̈ = 0. See
    :meth:`robodyn.Robot.gravity_torques`."""
    _check_robot(robot)
    return _run(_GravityTorques(robot), q)[0]


def bias_torques(robot, q, qd):
    """C(q, q̇) q̇ + G(q), RNEA at q̈ = 0: (..., n) arrays in, (..., n) out. Derivatives:
    ``inverse_dynamics_derivatives`` at q̈ = 0. See :meth:`robodyn.Robot.bias_torques`."""
    _check_robot(robot)
    return _run(_BiasTorques(robot), q, qd)[0]


def forward_kinematics(robot, q, link: str | None = None):
    """The 4×4 pose of the tool (or of ``link``) in the base frame: (..., n) in, (..., 4, 4)
    out. Derivative: the base-frame Jacobian, dp = Jᵥ δq, dR = [J_ω δq]ₓ R. See
    :meth:`robodyn.Robot.forward_kinematics`."""
    _check_robot(robot)
    _check_link(robot, link)
    return _run(_ForwardKinematics(robot, link=link), q)[0]


def jacobian(robot, q, frame: str = "base", link: str | None = None):
    """The geometric Jacobian (rows [v; ω]) of the tool (or of ``link``'s origin), ``frame``
    "base" or "tool": (..., n) in, (..., 6, n) out. Derivative: ∂J/∂qₖ = J̇(q, eₖ) by
    ``jacobian_dot``. See :meth:`robodyn.Robot.jacobian`."""
    _check_robot(robot)
    if not isinstance(frame, str):
        raise ValueError(f"frame: expected \"base\" or \"tool\", got {type(frame).__name__}")
    _check_link(robot, link, frame)
    return _run(_Jacobian(robot, frame=frame, link=link), q)[0]


def step(robot, q, qd, tau, dt: float, method: str = "rk4"):
    """One step of length ``dt`` of the simulator's integrator from (q, q̇) under the torque
    τ held over the step: ``method`` "euler" (semi-implicit: q̇' = q̇ + dt q̈, q' = q + dt q̇')
    or "rk4" (classic Runge–Kutta on x = [q; q̇]), as :meth:`robodyn.Robot.simulate` steps.
    Returns (q', q̇'), each (..., n). ``dt`` is a Python number (static under ``jit``).
    Derivatives: :meth:`robodyn.Robot.step_derivatives` of the same step."""
    _check_robot(robot)
    if isinstance(dt, _jax.core.Tracer) or not isinstance(dt, (int, float, np.floating, np.integer)) or isinstance(dt, bool):
        raise ValueError(f"dt: expected a Python number (static, not traced), got {type(dt).__name__}")
    dt = float(dt)
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt: expected a finite step > 0, got {dt}")
    if method not in _METHODS:
        raise ValueError(f'method: expected "euler" or "rk4", got {method!r}')
    q1, qd1 = _run(_Step(robot, dt=dt, method=_METHODS[method]), q, qd, tau)
    return q1, qd1
