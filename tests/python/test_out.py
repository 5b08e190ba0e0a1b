"""``out=`` on the methods that return one array (numpy's convention): the result is written
into the caller's array, which is returned; the values are those of the call without it,
bitwise, for one state and for a batch; a wrong array is a ValueError naming ``out``."""

from __future__ import annotations

import numpy as np
import pytest

from robodyn import models

RNG = np.random.default_rng(7)


def _calls(robot, rows):
    n = robot.n
    shape = (rows, n) if rows else (n,)
    q, qd, x = (RNG.uniform(-1, 1, shape) for _ in range(3))
    wrench = RNG.uniform(-1, 1, 6)
    return {
        "forward_kinematics": ((q,), {}),
        "link_poses": ((q,), {}),
        "jacobian": ((q,), {"frame": "tool"}),
        "inverse_dynamics": ((q, qd, x), {"friction": True}),
        "mass_matrix": ((q,), {}),
        "coriolis_matrix": ((q, qd), {}),
        "gravity_torques": ((q,), {}),
        "bias_torques": ((q, qd), {}),
        "forward_dynamics": ((q, qd, x), {}),
        "static_torques": ((q, wrench), {}),
        "jacobian_dot": ((q, qd), {}),
        "tool_acceleration": ((q, qd, x), {}),
        "mass_matrix_inverse": ((q,), {}),
    }


@pytest.mark.parametrize("rows", [0, 9])
@pytest.mark.parametrize("make", [models.puma560, models.panda])
def test_out_receives_the_result_bitwise(make, rows):
    robot = make()
    for name, (args, kw) in _calls(robot, rows).items():
        method = getattr(robot, name)
        want = method(*args, **kw)
        out = np.full(want.shape, np.nan)
        got = method(*args, **kw, out=out)
        assert got is out, name
        assert np.array_equal(out, want), name
        # Reused: written again, no allocation of a result.
        out[...] = 0.0
        assert method(*args, **kw, out=out) is out and np.array_equal(out, want), name


def test_a_wrong_out_is_refused_naming_it():
    puma = models.puma560()
    q = np.zeros(6)
    bad = [
        (np.zeros(5), r"out: expected shape \(6,\), got \(5,\)"),
        (np.zeros((1, 6)), r"out: expected shape \(6,\), got \(1, 6\)"),
        (np.zeros(6, dtype=np.float32), r"out: expected a writeable, C-contiguous numpy array of float64, got float32"),
        ([0.0] * 6, r"out: expected a writeable, C-contiguous numpy array of float64, got list"),
        (np.zeros(12)[::2], r"out: expected a C-contiguous"),
    ]
    for out, message in bad:
        with pytest.raises(ValueError, match=message):
            puma.gravity_torques(q, out=out)
    frozen = np.zeros(6)
    frozen.flags.writeable = False
    with pytest.raises(ValueError, match="out: expected a writeable array, got a read-only one"):
        puma.gravity_torques(q, out=frozen)
    # Sharing memory with an input: refused (the kernel reads q while it writes out).
    Q = np.zeros((4, 6))
    with pytest.raises(ValueError, match="out: expected an array apart from the inputs, got one that shares memory with q"):
        puma.gravity_torques(Q, out=Q)
    both = np.zeros((2, 6))
    with pytest.raises(ValueError, match="shares memory with qd"):
        puma.inverse_dynamics(np.zeros(6), both[0], np.zeros(6), out=both[0])
    # A batch needs the batch's shape.
    with pytest.raises(ValueError, match=r"out: expected shape \(4, 6, 6\), got \(6, 6\)"):
        puma.mass_matrix(Q, out=np.zeros((6, 6)))
    # None is no out.
    assert puma.gravity_torques(q, out=None).shape == (6,)
