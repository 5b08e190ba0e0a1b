"""robodyn.dask on a LocalCluster of two worker processes, against the in-process batches,
and a joblib Parallel call with the loky backend."""

import numpy as np
import pytest

import robodyn
from robodyn import models

da = pytest.importorskip("dask.array")
distributed = pytest.importorskip("dask.distributed")
import robodyn.dask as rdask  # noqa: E402


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, memory_limit="3GiB"
    )
    with distributed.Client(cluster) as c:
        yield c
    cluster.close()


def states(robot, rows, seed):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-2.0, 2.0, (rows, robot.n)) for _ in range(3)]


CASES = [
    ("inverse_dynamics", 3, {}),
    ("mass_matrix", 1, {}),
    ("forward_dynamics", 3, {}),
    ("gravity_torques", 1, {}),
    ("forward_kinematics", 1, {}),
    ("jacobian", 1, {}),
    ("jacobian", 1, {"frame": "tool"}),
]


@pytest.mark.parametrize("method,args,kwargs", CASES)
def test_every_function_on_two_worker_processes_matches_the_batch(client, method, args, kwargs):
    robot = models.panda().with_gravity([0.0, 0.3, -9.7])
    x = states(robot, 4003, seed=len(method))[:args]
    want = getattr(robot, method)(*x, **kwargs)
    # Row chunks that are multiples of four group rows as the whole batch does: bitwise equal.
    lazy = getattr(rdask, method)(robot, *(da.from_array(a, chunks=(1000, robot.n)) for a in x), **kwargs)
    assert isinstance(lazy, da.Array)
    assert lazy.shape == want.shape and lazy.chunks[0] == (1000, 1000, 1000, 1000, 3)
    got = lazy.compute()
    assert got.dtype == np.float64
    assert np.array_equal(got, want)


def test_any_row_chunks_and_split_columns(client):
    robot = models.puma560()
    q, qd, qdd = states(robot, 1001, seed=4)
    want = robot.inverse_dynamics(q, qd, qdd)
    # Uneven row chunks, columns split in two, and each input chunked differently.
    dq = da.from_array(q, chunks=((333, 1, 600, 67), (3, 3)))
    dqd = da.from_array(qd, chunks=(250, 6))
    dqdd = da.from_array(qdd.astype(np.float32).astype(np.float64), chunks=(1001, 2))
    got = rdask.inverse_dynamics(robot, dq, dqd, dqdd)
    assert got.chunks == ((333, 1, 600, 67), (6,))
    np.testing.assert_allclose(got.compute(), robot.inverse_dynamics(q, qd, qdd.astype(np.float32).astype(np.float64)), rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(rdask.inverse_dynamics(robot, q, qd, qdd).compute(), want, rtol=1e-12, atol=1e-9)


def test_numpy_inputs_work_too(client):
    robot = models.stanford()
    q, qd, tau = states(robot, 300, seed=5)
    lazy = rdask.forward_dynamics(robot, q, qd, tau)
    assert isinstance(lazy, da.Array)
    assert np.array_equal(lazy.compute(), robot.forward_dynamics(q, qd, tau))
    h = rdask.mass_matrix(robot, q.tolist())
    assert h.shape == (300, 6, 6)
    assert np.array_equal(h.compute(), robot.mass_matrix(q))


def test_a_random_two_million_state_inverse_dynamics(client):
    """N = 2·10⁶ uniformly random states of the Puma 560, made on the workers chunk by
    chunk from seeded generators, against the in-process batch of the same states."""
    robot = models.puma560()
    rows, n, chunk = 2_000_000, 6, 250_000
    seeds = np.random.SeedSequence(2024).spawn(len(range(0, rows, chunk)))

    def block(seed, count):
        return np.random.default_rng(seed).uniform(-np.pi, np.pi, (3, count, n))

    lazy_blocks = [
        da.from_delayed(__import__("dask").delayed(block)(s, chunk), shape=(3, chunk, n), dtype=np.float64)
        for s in seeds
    ]
    x = da.concatenate(lazy_blocks, axis=1)
    tau = rdask.inverse_dynamics(robot, x[0], x[1], x[2])
    assert tau.shape == (rows, n) and tau.numblocks == (8, 1)
    got = tau.compute()
    local = np.concatenate([block(s, chunk) for s in seeds], axis=1)
    want = robot.inverse_dynamics(local[0], local[1], local[2])
    assert np.array_equal(got, want)
    assert np.isfinite(got).all() and np.abs(got).max() > 1.0


def test_bad_inputs_raise_naming_the_argument(client):
    robot = models.puma560()
    q = np.zeros((10, 6))
    with pytest.raises(ValueError, match=r"qd: expected shape \(N, 6\), got \(10, 5\)"):
        rdask.inverse_dynamics(robot, q, np.zeros((10, 5)), q)
    with pytest.raises(ValueError, match=r"q: expected shape \(N, 6\), got \(6,\)"):
        rdask.gravity_torques(robot, np.zeros(6))
    with pytest.raises(ValueError, match="qdd: expected 10 rows"):
        rdask.inverse_dynamics(robot, q, q, da.zeros((12, 6)))
    with pytest.raises(TypeError, match="robot: expected a robodyn.Robot"):
        rdask.mass_matrix("puma", q)
    with pytest.raises(ValueError, match="link"):
        rdask.forward_kinematics(robot, q, link="no_such_link")
    bad = np.zeros((30, 6))
    bad[17, 2] = np.nan
    with pytest.raises(ValueError, match=r"^row 17: q"):
        rdask.inverse_dynamics(robot, da.from_array(bad, chunks=(10, 6)), bad * 0, bad * 0).compute()


def _ids(robot, q):
    return robot.inverse_dynamics(q, q, q)


def test_joblib_parallel_with_loky():
    joblib = pytest.importorskip("joblib")
    robot = models.puma560().with_base(np.diag([1.0, -1.0, -1.0, 1.0]))
    q = np.random.default_rng(9).uniform(-1, 1, (4 * 500, 6))
    parts = np.split(q, 4)
    got = joblib.Parallel(n_jobs=2, backend="loky")(joblib.delayed(_ids)(robot, p) for p in parts)
    assert np.array_equal(np.concatenate(got), robot.inverse_dynamics(q, q, q))
