"""Throughput of robodyn.dask on a dask.distributed LocalCluster against the in-process batch.

Measures inverse dynamics of the Puma 560 on N uniformly random states (states/s):

- in process: ``robot.inverse_dynamics(Q, Q, Q)`` on all threads and on one thread;
- on the cluster (worker processes with one thread each, robodyn on one thread per worker),
  for several row-chunk sizes: with the inputs already on the workers and the results kept
  there (``persist``), and with the results brought back to the client (``compute``).

The overhead per chunk is the cluster's wall time beyond what the workers' one-thread
batches need, divided by the number of chunks:
``(t_cluster − N / (workers · rate_one_thread)) / chunks``.

    python benches/dask_throughput.py                       # N = 2·10⁶, 2 workers
    python benches/dask_throughput.py --states 500000 --workers 2 --chunks 10000,100000

A benchmark, not a test: it prints a table and asserts nothing about time.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

import robodyn
from robodyn import models


def best_of(f, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    import dask.array as da
    from dask.distributed import Client, LocalCluster, wait

    import robodyn.dask as rdask

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--states", type=int, default=2_000_000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--chunks", default="25000,100000,250000,1000000", help="row-chunk sizes, comma separated")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()

    # from_array sends the inputs with the graph once per chunk size, outside the timings.
    warnings.filterwarnings("ignore", message="Sending large graph")
    robot = models.puma560()
    n_states = args.states
    q = np.random.default_rng(0).uniform(-np.pi, np.pi, (n_states, robot.n))

    threads = robodyn.get_num_threads()
    t_all = best_of(lambda: robot.inverse_dynamics(q, q, q), args.repeat)
    robodyn.set_num_threads(1)
    t_one = best_of(lambda: robot.inverse_dynamics(q, q, q), args.repeat)
    robodyn.set_num_threads(threads)
    rate_one = n_states / t_one

    print(f"Puma 560 inverse dynamics, N = {n_states:,} uniformly random states")
    print(f"in process, {threads} threads: {n_states / t_all:14,.0f} states/s")
    print(f"in process, 1 thread:  {rate_one:14,.0f} states/s")

    cluster = LocalCluster(
        n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None
    )
    with Client(cluster) as client:
        client.run(robodyn.set_num_threads, 1)
        print(f"LocalCluster: {args.workers} worker processes × 1 thread\n")
        print(f"{'rows/chunk':>10} {'chunks':>7} {'persist states/s':>17} {'compute states/s':>17} {'overhead/chunk':>15}")
        for rows in (int(c) for c in args.chunks.split(",")):
            dq = client.persist(da.from_array(q, chunks=(rows, robot.n)))
            wait(dq)
            runs = iter(range(10 * args.repeat))

            def fresh():
                # A robot equal in cost but not in value: new task keys, nothing cached.
                g = -9.81 - 1e-9 * next(runs)
                return rdask.inverse_dynamics(robot.with_gravity([0.0, 0.0, g]), dq, dq, dq)

            chunks = fresh().numblocks[0]

            def persisted():
                out = client.persist(fresh())
                wait(out)
                del out

            t_persist = best_of(persisted, args.repeat)
            t_compute = best_of(lambda: fresh().compute(), args.repeat)
            ideal = n_states / (args.workers * rate_one)
            overhead = max(t_persist - ideal, 0.0) / chunks
            print(
                f"{rows:>10,} {chunks:>7} {n_states / t_persist:>17,.0f} {n_states / t_compute:>17,.0f}"
                f" {overhead * 1e3:>12.2f} ms"
            )
            del dq
    cluster.close()


if __name__ == "__main__":
    main()
