"""robodyn's dynamics as differentiable PyTorch functions: autograd, batches, ``torch.func``.

Each function takes a robot and tensors (or array-likes) whose last axis is the joint axis,
with any leading batch dimensions (broadcast against each other), and returns tensors::

    import torch
    import robodyn, robodyn.torch as rt

    robot = robodyn.models.puma560()
    q = torch.zeros(1000, 6, dtype=torch.float64, requires_grad=True)
    tau = rt.inverse_dynamics(robot, q, torch.zeros_like(q), torch.ones_like(q))
    tau.square().sum().backward()            # q.grad: (1000, 6), from ∂τ/∂q

The functions and their derivatives are those of :mod:`robodyn.jax`:
``inverse_dynamics(robot, q, qd, qdd)``, ``forward_dynamics(robot, q, qd, tau)``,
``mass_matrix(robot, q)``, ``gravity_torques(robot, q)``, ``bias_torques(robot, q, qd)``,
``forward_kinematics(robot, q, link=None)``, ``jacobian(robot, q, frame="base", link=None)``
and ``step(robot, q, qd, tau, dt, method="rk4")`` → (q', q̇').

- Each is a ``torch.autograd.Function`` (with ``setup_context``): the forward pass is one
  batched call of robodyn's kernels on all the rows (leading dimensions folded into one
  batch, without the GIL on all cores); the backward pass computes the analytical
  derivative matrices of the inputs that need a gradient in one more batched call and
  contracts them with the output gradients; forward mode (``torch.func.jvp``,
  ``jacfwd``, ``torch.autograd.forward_ad``) contracts the same matrices with the
  tangents. Second derivatives (``create_graph=True``
  through these, ``torch.func.hessian``) raise NotImplementedError.
- ``torch.func``: a ``vmap`` rule folds the mapped dimension into the batch (one call for
  the whole ``vmap``), so ``torch.func.vmap``, ``grad`` and ``vjp`` compose.
- ``torch.compile``: the functions are opaque to the compiler (``torch.compiler.disable``):
  a compiled model breaks its graph around them and runs them eagerly, with the same result.
- Threads: the backward pass contracts the derivative matrices in numpy, not in torch's
  thread pool. PyTorch's OpenMP threads spin for a while after any parallel operation of
  torch's own (a ``sum`` of a large tensor, a matrix product) and then compete with
  robodyn's kernels for the same cores (measured: a 3× slower backward of the mass matrix
  on 2 cores); ``OMP_WAIT_POLICY=PASSIVE`` in the environment (or
  ``torch.set_num_threads(1)``) avoids that in programs that alternate the two.
- Memory: a contiguous float64 CPU tensor is read in place (``tensor.numpy()`` shares its
  memory) and the results are wrapped without a copy (``torch.from_numpy``).
- dtypes and devices: the kernels compute in float64; a tensor of another floating dtype
  (float32) is computed in float64 from its values and the results cast back to it (the
  promoted dtype of the inputs); integer inputs are taken as the default dtype. A tensor on
  a device other than the CPU (CUDA, MPS, meta) is a ValueError naming the argument.

Errors: a wrong shape, dtype, link name, frame, ``dt`` or method raises ValueError naming
the argument; a non-finite state raises the kernel's ValueError. Needs the ``torch`` extra
(``pip install 'robodyn[torch]'``).
"""

from __future__ import annotations

import math

import numpy as np

from . import _autodiff as _ops

try:
    import torch as _torch
except ImportError as e:  # pragma: no cover - depends on the environment
    raise ImportError("robodyn.torch needs PyTorch: pip install 'robodyn[torch]'") from e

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


def _numpy(x: _torch.Tensor) -> np.ndarray:
    """A float64 numpy view of the tensor (a copy only where it is not contiguous float64)."""
    x = x.detach()
    if x.dtype != _torch.float64:
        x = x.to(_torch.float64)
    return np.ascontiguousarray(x.resolve_conj().resolve_neg().numpy())


def _tensors(arrays, dtype) -> tuple[_torch.Tensor, ...]:
    return tuple(_torch.from_numpy(a).to(dtype) if dtype != _torch.float64 else _torch.from_numpy(a) for a in arrays)


def _to_front(info, in_dims, xs):
    """The inputs with the mapped dimension first (unmapped ones expanded to it)."""
    out = []
    for x, d in zip(xs, in_dims):
        out.append(x.movedim(d, 0) if d is not None else x.expand(info.batch_size, *x.shape))
    return out


class _Apply(_torch.autograd.Function):
    """The outputs of an operation; the backward pass through `_Partials`."""

    @staticmethod
    def forward(op, *xs):
        return _tensors(_ops.evaluate(op, [_numpy(x) for x in xs]), xs[0].dtype)

    @staticmethod
    def setup_context(ctx, inputs, output):
        ctx.op = inputs[0]
        ctx.save_for_backward(*inputs[1:])
        ctx.save_for_forward(*inputs[1:])

    @staticmethod
    def jvp(ctx, *tangents):
        op, xs = ctx.op, ctx.saved_tensors
        dxs = tangents[1:]
        which = tuple(t is not None for t in dxs)
        partials = dict(zip(op.partial_keys(which), _Partials.apply(op, which, *xs)))
        lead = xs[0].shape[:-1]
        out = []
        for o, tail in enumerate(op.out_tails()):
            t = xs[0].new_zeros(*lead, *tail)
            for i, dx in enumerate(dxs):
                if dx is not None:
                    p = partials[o, i].reshape(*lead, math.prod(tail), op.widths[i])
                    t = t + _torch.matmul(p, dx[..., None])[..., 0].reshape(t.shape)
            out.append(t)
        return tuple(out)

    @staticmethod
    def backward(ctx, *grads):
        op, xs = ctx.op, ctx.saved_tensors
        which = tuple(bool(w) for w in ctx.needs_input_grad[1:])
        if not any(which):
            return (None,) * (1 + len(xs))
        cot = iter(_Cotangents.apply(op, which, len(xs), *xs, *grads))
        return (None,) + tuple(next(cot) if w else None for w in which)

    @staticmethod
    def vmap(info, in_dims, op, *xs):
        out = _Apply.apply(op, *_to_front(info, in_dims[1:], xs))
        return out, (0,) * len(out)


class _Cotangents(_torch.autograd.Function):
    """The vector-Jacobian products Σₒ ∂yₒ/∂xᵢᵀ ȳₒ of an operation at the inputs, computed
    in numpy (differentiable once). Torch's own batched matrix products would wake its
    thread pool, whose spinning threads slow the kernels' threads on the same cores."""

    @staticmethod
    def forward(op, which, k, *args):
        xs, grads = args[:k], args[k:]
        out = _ops.cotangents(op, which, [_numpy(x) for x in xs], [_numpy(g) for g in grads])
        return _tensors(out, xs[0].dtype)

    @staticmethod
    def setup_context(ctx, inputs, output):
        ctx.op = inputs[0]

    @staticmethod
    def backward(ctx, *grads):
        _second_order(ctx.op)

    @staticmethod
    def jvp(ctx, *tangents):
        _second_order(ctx.op)

    @staticmethod
    def vmap(info, in_dims, op, which, k, *args):
        out = _Cotangents.apply(op, which, k, *_to_front(info, in_dims[3:], args))
        return out, (0,) * len(out)


def _second_order(op):
    raise NotImplementedError(
        f"robodyn.torch.{op.name}: second derivatives are not implemented (the derivative "
        "matrices are robodyn's analytical first derivatives and have no derivative rule)"
    )


class _Partials(_torch.autograd.Function):
    """The partial derivatives at the inputs (differentiable once)."""

    @staticmethod
    def forward(op, which, *xs):
        return _tensors(_ops.evaluate(op, [_numpy(x) for x in xs], values=False, which=which), xs[0].dtype)

    @staticmethod
    def setup_context(ctx, inputs, output):
        ctx.op = inputs[0]

    @staticmethod
    def backward(ctx, *grads):
        _second_order(ctx.op)

    @staticmethod
    def jvp(ctx, *tangents):
        _second_order(ctx.op)

    @staticmethod
    def vmap(info, in_dims, op, which, *xs):
        out = _Partials.apply(op, which, *_to_front(info, in_dims[2:], xs))
        return out, (0,) * len(out)


def _inputs(op: _ops.Op, arrays) -> list[_torch.Tensor]:
    """The arrays as tensors of one floating dtype and one shape (batch..., n) on the CPU
    (broadcasting by ``expand``, which autograd differentiates)."""
    xs = []
    for name, a, n in zip(op.args, arrays, op.widths):
        if isinstance(a, _torch.Tensor):
            if a.device.type != "cpu":
                raise ValueError(
                    f"{name}: expected a CPU tensor (robodyn's kernels run on the host), got a "
                    f"tensor on {a.device}; move it with .cpu()"
                )
            x = a
        else:
            x = _torch.as_tensor(np.asarray(a))
        if x.is_complex() or not (x.is_floating_point() or x.dtype in (_torch.bool, _torch.uint8, _torch.int8, _torch.int16, _torch.int32, _torch.int64)):
            raise ValueError(f"{name}: expected a tensor of real numbers, got dtype {x.dtype}")
        if x.dim() == 0 or x.shape[-1] != n:
            raise ValueError(f"{name}: expected shape (..., {n}), got {tuple(x.shape)}")
        xs.append(x)
    floats = [x.dtype for x in xs if x.is_floating_point()]
    dtype = floats[0] if floats else _torch.get_default_dtype()
    for d in floats[1:]:
        dtype = _torch.promote_types(dtype, d)
    try:
        lead = _torch.broadcast_shapes(*(x.shape[:-1] for x in xs))
    except RuntimeError:
        raise _ops.broadcast_error(op.args, (x.shape for x in xs)) from None
    return [x.to(dtype).expand(*lead, x.shape[-1]) for x in xs]


@_torch.compiler.disable
def _run(op: _ops.Op, *arrays):
    return _Apply.apply(op, *_inputs(op, arrays))


def inverse_dynamics(robot, q, qd, qdd) -> _torch.Tensor:
    """τ = RNEA(q, q̇, q̈) = H(q) q̈ + C(q, q̇) q̇ + G(q): (..., n) tensors in, (..., n) out.
    Gradients: ``inverse_dynamics_derivatives`` and H. See
    :meth:`robodyn.Robot.inverse_dynamics`."""
    _ops.check_robot(robot)
    return _run(_ops.InverseDynamics(robot), q, qd, qdd)[0]


def forward_dynamics(robot, q, qd, tau) -> _torch.Tensor:
    """q̈ = H⁻¹(τ − C q̇ − G) by ABA: (..., n) tensors in, (..., n) out. Gradients:
    ``forward_dynamics_derivatives``. See :meth:`robodyn.Robot.forward_dynamics`."""
    _ops.check_robot(robot)
    return _run(_ops.ForwardDynamics(robot), q, qd, tau)[0]


def mass_matrix(robot, q) -> _torch.Tensor:
    """H(q) by CRBA: (..., n) in, (..., n, n) out. Gradient: column k of H is RNEA(q, 0, eₖ)
    without gravity, differentiated by ``inverse_dynamics_derivatives``. See
    :meth:`robodyn.Robot.mass_matrix`."""
    _ops.check_robot(robot)
    return _run(_ops.MassMatrix(robot), q)[0]


def gravity_torques(robot, q) -> _torch.Tensor:
    """G(q): (..., n) in, (..., n) out. Gradient: ∂τ/∂q of RNEA at q̇ = q̈ = 0. See
    :meth:`robodyn.Robot.gravity_torques`."""
    _ops.check_robot(robot)
    return _run(_ops.GravityTorques(robot), q)[0]


def bias_torques(robot, q, qd) -> _torch.Tensor:
    """C(q, q̇) q̇ + G(q), RNEA at q̈ = 0: (..., n) tensors in, (..., n) out. Gradients:
    ``inverse_dynamics_derivatives`` at q̈ = 0. See :meth:`robodyn.Robot.bias_torques`."""
    _ops.check_robot(robot)
    return _run(_ops.BiasTorques(robot), q, qd)[0]


def forward_kinematics(robot, q, link: str | None = None) -> _torch.Tensor:
    """The 4×4 pose of the tool (or of ``link``) in the base frame: (..., n) in, (..., 4, 4)
    out. Gradient: the base-frame Jacobian, ∂p/∂qₖ = Jᵥ eₖ, ∂R/∂qₖ = [J_ω eₖ]ₓ R. See
    :meth:`robodyn.Robot.forward_kinematics`."""
    _ops.check_robot(robot)
    _ops.check_link(robot, link)
    return _run(_ops.ForwardKinematics(robot, link=link), q)[0]


def jacobian(robot, q, frame: str | None = None, link: str | None = None) -> _torch.Tensor:
    """The geometric Jacobian (rows [v; ω]) of the tool (or of ``link``'s origin), ``frame``
    "base" (the default) or "tool" for a ``Robot``, "world" (the default) or "local" for a
    ``FloatingRobot``: (..., nq) in, (..., 6, nv) out. Gradient: ∂J/∂qₖ = J̇(q, eₖ) by
    ``jacobian_dot``; on a floating robot from the world Jacobian's columns as twists. See
    :meth:`robodyn.Robot.jacobian`."""
    _ops.check_robot(robot)
    frame = _ops.default_frame(robot, frame)
    _ops.check_link(robot, link, frame)
    return _run(_ops.Jacobian(robot, frame=frame, link=link), q)[0]


def step(robot, q, qd, tau, dt: float, method: str = "rk4") -> tuple[_torch.Tensor, _torch.Tensor]:
    """One step of length ``dt`` of the simulator's integrator from (q, q̇) under the torque
    τ held over the step: ``method`` "euler" (semi-implicit: q̇' = q̇ + dt q̈, q' = q + dt q̇')
    or "rk4" (classic Runge–Kutta on x = [q; q̇]), as :meth:`robodyn.Robot.simulate` steps.
    Returns (q', q̇'), each (..., n); ``dt`` is a number. Gradients:
    :meth:`robodyn.Robot.step_derivatives` of the same step."""
    _ops.check_robot(robot)
    if isinstance(dt, _torch.Tensor):
        if dt.numel() != 1 or dt.requires_grad:
            raise ValueError(f"dt: expected a number (not differentiated), got a tensor of shape {tuple(dt.shape)}")
        dt = float(dt)
    dt, method = _ops.check_step(dt, method)
    q1, qd1 = _run(_ops.Step(robot, dt=dt, method=method), q, qd, tau)
    return q1, qd1
