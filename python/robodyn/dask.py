"""Batched dynamics on Dask arrays: the same batches, spread over processes and machines.

Each function takes a robot and arrays of shape (N, n) — ``dask.array`` arrays chunked
along rows (any row chunks; the columns are rechunked into one chunk when they are not), or
plain numpy arrays, which are split into row chunks — and returns a lazy ``dask.array`` of
the batched shape, computed chunk by chunk with the batched kernels wherever the chunks
live (each Dask worker runs one in-process batch per chunk)::

    import dask.array as da
    from dask.distributed import Client
    import robodyn, robodyn.dask

    client = Client("scheduler:8786")            # or Client() for a local cluster
    robot = robodyn.models.puma560()
    q = da.random.uniform(-1, 1, (100_000_000, 6), chunks=(1_000_000, 6))
    tau = robodyn.dask.inverse_dynamics(robot, q, q, q)    # lazy, shape (N, 6)
    tau_max = abs(tau).max(axis=0).compute()

The robot travels to the workers by pickle. Rows are independent, so a chunk's result is
the in-process batch's result for those rows; with row chunks that are multiples of four
it is bitwise the same. An invalid row raises ``ValueError`` at compute time, naming the row
(of the whole array). Needs the ``dask`` extra (``pip install robodyn[dask]``); a Dask worker
that runs several tasks at once (``threads_per_worker > 1``) is best paired with
``robodyn.set_num_threads(1)`` in the workers, to keep one thread per core.
"""

from __future__ import annotations

import re

import numpy as np

try:
    import dask.array as da
except ImportError as e:  # pragma: no cover - depends on the environment
    raise ImportError("robodyn.dask needs Dask: pip install 'robodyn[dask]'") from e

__all__ = [
    "inverse_dynamics",
    "mass_matrix",
    "forward_dynamics",
    "gravity_torques",
    "forward_kinematics",
    "jacobian",
]

# Rows per chunk when a numpy array is given: large enough that a chunk's batch dwarfs the
# per-task cost of the scheduler (about a millisecond), a multiple of four.
_DEFAULT_ROWS = 262_144


def _rows(name: str, x, n: int, like: da.Array | None) -> da.Array:
    """`x` as a float64 dask array of shape (N, n) with one column chunk; the row chunks
    of `like` when given."""
    if not isinstance(x, da.Array):
        x = np.asarray(x, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != n:
            raise ValueError(f"{name}: expected shape (N, {n}), got {x.shape}")
        x = da.from_array(x, chunks=(like.chunks[0] if like is not None else min(_DEFAULT_ROWS, max(len(x), 1)), n))
    if x.ndim != 2 or (not np.isnan(x.shape[1]) and x.shape[1] != n):
        raise ValueError(f"{name}: expected shape (N, {n}), got {x.shape}")
    if x.dtype != np.float64:
        if not (np.issubdtype(x.dtype, np.floating) or np.issubdtype(x.dtype, np.integer)):
            raise TypeError(f"{name}: expected an array of real numbers, got dtype {x.dtype}")
        x = x.astype(np.float64)
    if like is not None:
        if not (np.isnan(x.shape[0]) or np.isnan(like.shape[0])) and x.shape[0] != like.shape[0]:
            raise ValueError(f"{name}: expected {like.shape[0]} rows (as q), got {x.shape[0]}")
        if x.chunks[0] != like.chunks[0] or x.numblocks[1] != 1:
            x = x.rechunk((like.chunks[0], (n,)))
    elif x.numblocks[1] != 1:
        x = x.rechunk({1: -1})
    return x


def _check_robot(robot) -> None:
    from . import Robot

    if not isinstance(robot, Robot):
        raise TypeError(f"robot: expected a robodyn.Robot, got {type(robot).__name__}")


def _chunk(robot, *blocks, method: str, options: dict, block_info=None):
    """One chunk: the in-process batch. An invalid row's error names its row in the whole
    array, not in the chunk."""
    try:
        return getattr(robot, method)(*blocks, **options)
    except ValueError as e:
        start = block_info[None]["array-location"][0][0] if block_info else 0
        match = re.match(r"row (\d+): ", str(e))
        if not match or not start:
            raise
        raise ValueError(f"row {start + int(match.group(1))}: {str(e)[match.end():]}") from None


def _batched(method: str, robot, names, arrays, tail: tuple[int, ...], **kwargs) -> da.Array:
    n = robot.n
    first = _rows(names[0], arrays[0], n, None)
    rest = [_rows(name, x, n, first) for name, x in zip(names[1:], arrays[1:])]
    row_chunks = first.chunks[0]
    chunks = (row_chunks, *((t,) for t in tail))
    out_ndim = 1 + len(tail)
    kw = {}
    if out_ndim == 3:
        kw["new_axis"] = 2
    return da.map_blocks(
        _chunk,
        robot,
        first,
        *rest,
        method=method,
        options=kwargs,
        dtype=np.float64,
        chunks=chunks,
        meta=np.empty((0,) * out_ndim, dtype=np.float64),
        token=f"robodyn-{method.replace('_', '-')}",
        **kw,
    )


def inverse_dynamics(robot, q, qd, qdd) -> da.Array:
    """τ = RNEA(q, q̇, q̈) for every row: (N, n) arrays in, (N, n) out. See
    :meth:`robodyn.Robot.inverse_dynamics`."""
    _check_robot(robot)
    return _batched("inverse_dynamics", robot, ("q", "qd", "qdd"), (q, qd, qdd), (robot.n,))


def mass_matrix(robot, q) -> da.Array:
    """H(q) by CRBA for every row: (N, n) in, (N, n, n) out. See :meth:`robodyn.Robot.mass_matrix`."""
    _check_robot(robot)
    return _batched("mass_matrix", robot, ("q",), (q,), (robot.n, robot.n))


def forward_dynamics(robot, q, qd, tau) -> da.Array:
    """q̈ by ABA for every row: (N, n) arrays in, (N, n) out. See
    :meth:`robodyn.Robot.forward_dynamics`."""
    _check_robot(robot)
    return _batched("forward_dynamics", robot, ("q", "qd", "tau"), (q, qd, tau), (robot.n,))


def gravity_torques(robot, q) -> da.Array:
    """G(q) for every row: (N, n) in, (N, n) out. See :meth:`robodyn.Robot.gravity_torques`."""
    _check_robot(robot)
    return _batched("gravity_torques", robot, ("q",), (q,), (robot.n,))


def forward_kinematics(robot, q, link: str | None = None) -> da.Array:
    """The 4×4 pose of the tool (or of ``link``) for every row: (N, n) in, (N, 4, 4) out.
    See :meth:`robodyn.Robot.forward_kinematics`."""
    _check_robot(robot)
    robot.forward_kinematics(np.zeros(robot.n), link=link)  # an unknown link fails now
    return _batched("forward_kinematics", robot, ("q",), (q,), (4, 4), link=link)


def jacobian(robot, q, frame: str = "base", link: str | None = None) -> da.Array:
    """The 6×n geometric Jacobian (rows [v; ω]) for every row: (N, n) in, (N, 6, n) out.
    See :meth:`robodyn.Robot.jacobian`."""
    _check_robot(robot)
    robot.jacobian(np.zeros(robot.n), frame=frame, link=link)  # a bad frame or link fails now
    return _batched("jacobian", robot, ("q",), (q,), (6, robot.n), frame=frame, link=link)
