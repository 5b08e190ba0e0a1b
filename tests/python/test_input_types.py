"""Only real numeric arrays are accepted: no silent conversion of bools, strings, dates,
records or objects, and no silently ignored mask."""

import datetime

import numpy as np
import pytest

from robodyn import DHLink, control, models, trajectory


@pytest.fixture(scope="module")
def puma():
    return models.puma560()


BAD = {
    "bool array": np.ones(6, dtype=bool),
    "bool list": [True] * 6,
    "numeric strings": ["0.1"] * 6,
    "string array": np.array(["1"] * 6),
    "bytes array": np.array([b"1"] * 6),
    "datetime64": np.arange(6).astype("datetime64[s]"),
    "timedelta64": np.arange(6).astype("timedelta64[s]"),
    "structured": np.zeros(6, dtype=[("x", float)]),
    "object array": np.array([0.1] * 6, dtype=object),
    "datetimes": [datetime.datetime(2020, 1, 1)] * 6,
}


@pytest.mark.parametrize("kind", sorted(BAD))
def test_non_numeric_inputs_raise_type_error(puma, kind):
    bad = BAD[kind]
    z = np.zeros(6)
    for call, name in [
        (lambda: puma.gravity_torques(bad), "q"),
        (lambda: puma.inverse_dynamics(z, bad, z), "qd"),
        (lambda: puma.forward_dynamics(z, z, bad), "tau"),
        (lambda: puma.mass_matrix(np.stack([bad, bad]) if isinstance(bad, np.ndarray) else [bad, bad]), "q"),
        (lambda: puma.simulate(bad, z, 0.01), "q0"),
        (lambda: puma.simulate(z, z, 0.01, torque=bad), "torque"),
        (lambda: trajectory.quintic(bad, z, 1.0), "q0"),
        (lambda: control.PDGravity(puma, bad, 1.0, 1.0), "q_ref"),
    ]:
        with pytest.raises(TypeError, match=f"^{name}: expected real numbers"):
            call()


def test_integer_and_float_arrays_of_any_width_are_accepted(puma):
    q = np.arange(6) - 3
    expected = puma.gravity_torques(q.astype(float))
    for a in [q, q.astype(np.int32), q.astype(np.uint8) * 0, q.astype(np.float32), q.tolist(), tuple(q)]:
        got = puma.gravity_torques(a)
        ref = expected if a is not None and np.asarray(a).any() else puma.gravity_torques(np.zeros(6))
        np.testing.assert_allclose(got, ref, rtol=1e-6)


def test_every_memory_layout_of_a_float_array_gives_the_same_results(puma):
    # Exact C-contiguous native float64 arrays are read in place; every other layout is
    # converted first. Both must give the same numbers, bit for bit.
    rng = np.random.default_rng(7)
    q, qd, qdd = (rng.uniform(-1, 1, (5, 6)) for _ in range(3))
    expected = puma.inverse_dynamics(q, qd, qdd)
    wide = np.zeros((5, 12))
    wide[:, ::2] = q
    unaligned = np.frombuffer(b"\0" + q.tobytes(), dtype=np.float64, offset=1).reshape(5, 6)
    readonly = q.copy()
    readonly.flags.writeable = False

    class Sub(np.ndarray):
        pass

    for layout in [
        wide[:, ::2],  # strided
        np.asfortranarray(q),
        q.astype(">f8"),  # big-endian
        unaligned,
        readonly,
        q.view(Sub),
        q.tolist(),
        # native float64 under another descriptor object than numpy's own float64
        q.view(np.dtype(np.float64, metadata={"unit": "rad"})),
        q.astype(np.dtype("=f8")),
    ]:
        np.testing.assert_array_equal(puma.inverse_dynamics(layout, qd, qdd), expected)
    np.testing.assert_array_equal(puma.inverse_dynamics(q[2], qd[2], qdd[2]), expected[2])
    np.testing.assert_array_equal(puma.inverse_dynamics(wide[2, ::2], qd[2], qdd[2]), expected[2])
    assert puma.gravity_torques(np.zeros((0, 6))).shape == (0, 6)


def test_masked_arrays_pass_only_without_masked_entries(puma):
    q = np.linspace(-1, 1, 6)
    clear = np.ma.masked_array(q, mask=np.zeros(6, dtype=bool))
    np.testing.assert_array_equal(puma.gravity_torques(clear), puma.gravity_torques(q))
    np.testing.assert_array_equal(puma.gravity_torques(np.ma.masked_array(q)), puma.gravity_torques(q))
    holey = np.ma.masked_array(q, mask=[False, True, False, False, True, False])
    with pytest.raises(ValueError, match="^q: expected an array without masked entries, got a masked array with 2 masked"):
        puma.gravity_torques(holey)
    with pytest.raises(ValueError, match="masked"):
        puma.inverse_dynamics(np.ma.masked_invalid(np.full((4, 6), np.nan)), np.zeros((4, 6)), np.zeros((4, 6)))


def test_scalar_bools_are_not_gains_or_times(puma):
    traj = trajectory.quintic(np.zeros(6), np.ones(6), 1.0)
    with pytest.raises(TypeError, match="kp"):
        control.ComputedTorque(puma, traj, kp=True, kd=1.0)
    with pytest.raises(TypeError, match="^t:"):
        traj.sample(True)


def test_dh_parameters_refuse_non_numbers():
    with pytest.raises(TypeError, match="com"):
        DHLink(mass=1.0, com=["0", "0", "0"])
    with pytest.raises(TypeError, match="inertia"):
        DHLink(mass=1.0, inertia=np.ones(3, dtype=bool))
