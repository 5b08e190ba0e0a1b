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

**An XLA custom call for the values, a callback for the derivatives.** The values of
``inverse_dynamics``, ``forward_dynamics``, ``mass_matrix``, ``gravity_torques``,
``bias_torques``, ``forward_kinematics`` and ``jacobian`` (float64) are a ``jax.ffi`` custom
call: an XLA FFI handler compiled into robodyn's extension (``python/src/ffi.rs``) that XLA
calls from its own thread with its buffers, which the kernels read and write in place, with
no Python, no GIL and no copies on the way. The derivative matrices (under ``grad``,
``jvp``, ...), ``step``, and inputs of another dtype still go through ``jax.pure_callback``
(``vmap_method="broadcast_all"``): XLA calls back into Python with the inputs joined into
one array and numpy composes the matrices from the batched kernels. Measured on a 2-core
AMD EPYC host with jax 0.10 (``jax.jit`` of the Panda's inverse dynamics; fastest of 200
calls): one state 14 μs by the custom call against 72 μs by the callback (the numpy method:
1 μs; the rest is JAX's own dispatch), 1,000 states 0.15 ms against 0.26 ms. The callback
costs about 60 μs a call, fixed, not per state; with jax 0.6 about 275 μs.
``ROBODYN_JAX_FFI=0`` selects the callback for the values too.

Errors: a wrong shape, dtype, link name, frame, ``dt`` or method raises ValueError at trace
time naming the argument; a non-finite state is found by the kernel at run time (under
``jit``, as a ``jax.errors.JaxRuntimeError`` (INVALID_ARGUMENT) from the custom call, or a
ValueError from the callback, either carrying the kernel's message). Needs the ``jax`` extra
(``pip install 'robodyn[jax]'``).
"""

from __future__ import annotations

import functools
import math
import numpy as np

from . import _autodiff as _ops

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



# --------------------------------------------------------------------------------------
# the host side: what XLA calls


class _Host:
    """The callable that XLA calls with the inputs joined into one array of shape
    (batch..., Σ widths) (every input of a pure callback costs a transfer of its own): the batch
    dimensions (``vmap``'s among them) fold into one batched call of the kernels; outputs
    cast to `dtype`. Equal for equal arguments."""

    def __init__(self, op: _ops.Op, which: tuple[bool, ...] | None, dtype):
        self.op, self.which, self.dtype = op, which, np.dtype(dtype)
        self._key = (op, which, self.dtype)

    def __eq__(self, other):
        return isinstance(other, _Host) and self._key == other._key

    def __hash__(self):
        return hash(self._key)

    def __call__(self, stacked):
        stacked = np.asarray(stacked, dtype=np.float64)
        xs = np.split(stacked, np.cumsum(self.op.widths)[:-1], axis=-1)
        outs = _ops.evaluate(self.op, xs, values=True, which=self.which)
        return tuple(o.astype(self.dtype, copy=False) for o in outs)


def _callback(op: _ops.Op, which, xs):
    lead, dtype = xs[0].shape[:-1], xs[0].dtype
    tails = list(op.out_tails()) + (op.partial_tails(which) if which is not None else [])
    specs = tuple(_jax.ShapeDtypeStruct(lead + t, dtype) for t in tails)
    stacked = _jnp.concatenate(xs, axis=-1)
    return _jax.pure_callback(_Host(op, which, dtype), specs, stacked, vmap_method="broadcast_all")


# --------------------------------------------------------------------------------------
# the JAX side: a JVP rule, linear in the tangents, over the derivative matrices


# --------------------------------------------------------------------------------------
# the values as an XLA custom call (jax.ffi): robodyn's handler, called by XLA itself

_FFI_TARGET = "robodyn_value"
_FFI_OPS = {
    "inverse_dynamics": 0,
    "forward_dynamics": 1,
    "mass_matrix": 2,
    "gravity_torques": 3,
    "bias_torques": 4,
    "forward_kinematics": 5,
    "jacobian": 6,
}
_FFI_PARTIALS_TARGET = "robodyn_partials"
# the operations whose partials the handler computes (fixed-base robots without mimic joints)
_FFI_PARTIALS = ("inverse_dynamics", "forward_dynamics", "mass_matrix", "gravity_torques", "bias_torques")
_ffi_state: dict = {}


def _ffi_available() -> bool:
    """Registers robodyn's handler with XLA once; False where this JAX has no ``jax.ffi``
    or ``ROBODYN_JAX_FFI=0`` asks for the callback."""
    import os

    if os.environ.get("ROBODYN_JAX_FFI", "1") == "0":
        return False
    if "ready" not in _ffi_state:
        ready = False
        ffi = getattr(_jax, "ffi", None)
        if ffi is not None and hasattr(ffi, "ffi_call") and hasattr(ffi, "pycapsule"):
            import ctypes

            from . import _robodyn

            kind = ctypes.CFUNCTYPE(ctypes.c_void_p, ctypes.c_void_p)
            for name, address in ((_FFI_TARGET, _robodyn._ffi_value_handler()), (_FFI_PARTIALS_TARGET, _robodyn._ffi_partials_handler())):
                handler = ctypes.cast(address, kind)
                _ffi_state[name] = handler  # kept alive with the capsule
                ffi.register_ffi_target(name, ffi.pycapsule(handler), platform="cpu")
            ready = True
        _ffi_state["ready"] = ready
    return _ffi_state["ready"]


def _unit_base(q):
    """A floating robot's q with its base quaternion normalised where it is off unit norm
    by more than rounding (the rule of robodyn._autodiff.evaluate)."""
    norm = _jnp.linalg.norm(q[..., 3:7], axis=-1, keepdims=True)
    scale = _jnp.where(_jnp.abs(norm - 1.0) > 1e-14, norm, 1.0)
    return q.at[..., 3:7].set(q[..., 3:7] / scale)


def _custom_call(op: _ops.Op, xs):
    """The value of `op` by robodyn's XLA handler: the inputs' buffers read in place, the
    batched kernels run by XLA's thread without Python; ``vmap`` folds into the batch."""
    robot = op.robot
    if _ops.is_floating(robot):
        xs = (_unit_base(xs[0]),) + tuple(xs[1:])
    link = op.options.get("link")
    frame = op.options.get("frame") or ""
    lead = xs[0].shape[:-1]
    call = _jax.ffi.ffi_call(
        _FFI_TARGET,
        _jax.ShapeDtypeStruct(lead + op.out_tails()[0], _jnp.float64),
        vmap_method="broadcast_all",
    )
    out = call(
        *xs,
        robot=np.int64(_ops.ffi_key(robot)),
        op=np.int64(_FFI_OPS[op.name]),
        link=np.int64(-1 if link is None else robot.link_names.index(link)),
        frame=np.int64(1 if frame in ("tool", "local") else 0),
    )
    return (out,)


def _custom_call_partials(op: _ops.Op, which, xs):
    """The values and the partials that `which` asks for, by robodyn's XLA handler (in the
    order of ``op.partial_keys``), for a fixed-base robot."""
    lead = xs[0].shape[:-1]
    tails = list(op.out_tails()) + op.partial_tails(which)
    specs = [_jax.ShapeDtypeStruct(lead + t, _jnp.float64) for t in tails]
    call = _jax.ffi.ffi_call(_FFI_PARTIALS_TARGET, specs, vmap_method="broadcast_all")
    mask = sum(1 << i for i, w in enumerate(which) if w)
    out = call(*xs, robot=np.int64(_ops.ffi_key(op.robot)), op=np.int64(_FFI_OPS[op.name]), which=np.int64(mask))
    return tuple(out)


def _partials_by_custom_call(op: _ops.Op, xs) -> bool:
    robot = op.robot
    return (
        op.name in _FFI_PARTIALS
        and not _ops.is_floating(robot)
        and not robot.mimic_joints
        and xs[0].dtype == _jnp.float64
        and _ffi_available()
    )


@functools.partial(_jax.custom_jvp, nondiff_argnums=(0,))
def _apply(op: _ops.Op, *xs):
    if op.name in _FFI_OPS and xs[0].dtype == _jnp.float64 and _ffi_available():
        return _custom_call(op, xs)
    return _callback(op, None, xs)


@functools.partial(_jax.custom_jvp, nondiff_argnums=(0, 1))
def _linearization(op: _ops.Op, which, *xs):
    """The values and the partials at the primal point (differentiable once)."""
    if _partials_by_custom_call(op, xs):
        return _custom_call_partials(op, which, xs)
    return _callback(op, which, xs)


@_linearization.defjvp
def _second_order(op, which, primals, tangents):
    raise NotImplementedError(
        f"robodyn.jax.{op.name}: second derivatives are not implemented (the derivative "
        "matrices are robodyn's analytical first derivatives and have no derivative rule)"
    )


def _apply_jvp(op: _ops.Op, primals, tangents):
    which = tuple(not isinstance(t, _SymbolicZero) for t in tangents)
    tails = op.out_tails()
    res = _linearization(op, which, *primals)
    outs, partials = tuple(res[: len(tails)]), dict(zip(op.partial_keys(which), res[len(tails) :]))
    lead = primals[0].shape[:-1]
    dy = []
    for o, (y, tail) in enumerate(zip(outs, tails)):
        t = _jnp.zeros_like(y)
        for i, dx in enumerate(tangents):
            if which[i]:
                p = partials[o, i].reshape(lead + (math.prod(tail), op.widths[i]))
                t = t + _jnp.matmul(p, dx[..., None])[..., 0].reshape(y.shape)
        dy.append(t)
    return outs, tuple(dy)


_apply.defjvp(_apply_jvp, symbolic_zeros=True)


# --------------------------------------------------------------------------------------
# checking the arguments


def _platform(x) -> str:
    if isinstance(x, _jax.core.Tracer):
        return _jax.default_backend()
    devices = getattr(x, "devices", None)
    if callable(devices):
        platforms = {d.platform for d in devices()}
        return "cpu" if platforms == {"cpu"} else ", ".join(sorted(platforms))
    return "cpu"  # numpy and Python numbers live on the host


def _inputs(op: _ops.Op, arrays) -> list:
    """The arrays as one floating dtype and one shape (batch..., n), on the CPU."""
    xs = []
    for name, a, n in zip(op.args, arrays, op.widths):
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
        raise _ops.broadcast_error(op.args, (x.shape for x in xs)) from None
    return [_jnp.broadcast_to(x.astype(dtype), lead + x.shape[-1:]) for x in xs]


def _run(op: _ops.Op, *arrays):
    return _apply(op, *_inputs(op, arrays))


# --------------------------------------------------------------------------------------
# the functions


def inverse_dynamics(robot, q, qd, qdd):
    """τ = RNEA(q, q̇, q̈) = H(q) q̈ + C(q, q̇) q̇ + G(q): (..., n) arrays in, (..., n) out.
    Derivatives: ``inverse_dynamics_derivatives`` and H. See
    :meth:`robodyn.Robot.inverse_dynamics`."""
    _ops.check_robot(robot)
    return _run(_ops.InverseDynamics(robot), q, qd, qdd)[0]


def forward_dynamics(robot, q, qd, tau):
    """q̈ = H⁻¹(τ − C q̇ − G) by ABA: (..., n) arrays in, (..., n) out. Derivatives:
    ``forward_dynamics_derivatives``. See :meth:`robodyn.Robot.forward_dynamics`."""
    _ops.check_robot(robot)
    return _run(_ops.ForwardDynamics(robot), q, qd, tau)[0]


def mass_matrix(robot, q):
    """H(q) by CRBA: (..., n) in, (..., n, n) out. Derivative: column k of H is RNEA(q, 0, eₖ)
    without gravity, differentiated by ``inverse_dynamics_derivatives``. See
    :meth:`robodyn.Robot.mass_matrix`."""
    _ops.check_robot(robot)
    return _run(_ops.MassMatrix(robot), q)[0]


def gravity_torques(robot, q):
    """G(q): (..., n) in, (..., n) out. Derivative: ∂τ/∂q of RNEA at q̇ = q̈ = 0. See
    :meth:`robodyn.Robot.gravity_torques`."""
    _ops.check_robot(robot)
    return _run(_ops.GravityTorques(robot), q)[0]


def bias_torques(robot, q, qd):
    """C(q, q̇) q̇ + G(q), RNEA at q̈ = 0: (..., n) arrays in, (..., n) out. Derivatives:
    ``inverse_dynamics_derivatives`` at q̈ = 0. See :meth:`robodyn.Robot.bias_torques`."""
    _ops.check_robot(robot)
    return _run(_ops.BiasTorques(robot), q, qd)[0]


def forward_kinematics(robot, q, link: str | None = None):
    """The 4×4 pose of the tool (or of ``link``) in the base frame: (..., n) in, (..., 4, 4)
    out. Derivative: the base-frame Jacobian, dp = Jᵥ δq, dR = [J_ω δq]ₓ R. See
    :meth:`robodyn.Robot.forward_kinematics`."""
    _ops.check_robot(robot)
    _ops.check_link(robot, link)
    return _run(_ops.ForwardKinematics(robot, link=link), q)[0]


def jacobian(robot, q, frame: str | None = None, link: str | None = None):
    """The geometric Jacobian (rows [v; ω]) of the tool (or of ``link``'s origin), ``frame``
    "base" (the default) or "tool" for a ``Robot``, "world" (the default) or "local" for a
    ``FloatingRobot``: (..., nq) in, (..., 6, nv) out. Derivative: ∂J/∂qₖ = J̇(q, eₖ) by
    ``jacobian_dot``; on a floating robot from the world Jacobian's columns as twists
    (``_autodiff.floating_jacobian_partials``). See :meth:`robodyn.Robot.jacobian`."""
    _ops.check_robot(robot)
    frame = _ops.default_frame(robot, frame)
    _ops.check_link(robot, link, frame)
    return _run(_ops.Jacobian(robot, frame=frame, link=link), q)[0]


def step(robot, q, qd, tau, dt: float, method: str = "rk4"):
    """One step of length ``dt`` of the simulator's integrator from (q, q̇) under the torque
    τ held over the step: ``method`` "euler" (semi-implicit: q̇' = q̇ + dt q̈, q' = q + dt q̇')
    or "rk4" (classic Runge–Kutta on x = [q; q̇]), as :meth:`robodyn.Robot.simulate` steps.
    Returns (q', q̇'), each (..., n). ``dt`` is a Python number (static under ``jit``).
    Derivatives: :meth:`robodyn.Robot.step_derivatives` of the same step."""
    _ops.check_robot(robot)
    if isinstance(dt, _jax.core.Tracer):
        raise ValueError("dt: expected a Python number (static, not traced), got a traced value")
    dt, method = _ops.check_step(dt, method)
    q1, qd1 = _run(_ops.Step(robot, dt=dt, method=method), q, qd, tau)
    return q1, qd1
