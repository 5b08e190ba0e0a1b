"""Thread control and fork safety: set_num_threads / get_num_threads, ROBODYN_NUM_THREADS,
bitwise-identical batches for every thread count, and batched calls in multiprocessing
children whatever the start method and whatever the parent did before."""

import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import robodyn
from robodyn import models

ROOT = Path(__file__).resolve().parents[2]


def run_python(code, env=None, timeout=120):
    """Runs `code` in a fresh interpreter; fails (rather than hangs) on a timeout."""
    full_env = {k: v for k, v in os.environ.items() if k != "ROBODYN_NUM_THREADS"}
    full_env.update(env or {})
    proc = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        cwd=ROOT,
        env=full_env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert proc.returncode == 0, f"exit {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    return proc.stdout


def robodyn_threads():
    """Names of this process's robodyn worker threads (Linux)."""
    names = []
    for task in Path("/proc/self/task").iterdir():
        try:
            names.append((task / "comm").read_text().strip())
        except OSError:
            pass
    return [n for n in names if n.startswith("robodyn-")]


@pytest.fixture
def restore_threads():
    before = robodyn.get_num_threads()
    yield
    robodyn.set_num_threads(before)


def batch(robot, rows, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-2.0, 2.0, (rows, robot.n)) for _ in range(3)]


def all_batched(robot, q, qd, x):
    return [
        robot.inverse_dynamics(q, qd, x),
        robot.mass_matrix(q),
        robot.forward_dynamics(q, qd, x),
        robot.gravity_torques(q),
        robot.forward_kinematics(q),
        robot.jacobian(q),
        robot.coriolis_matrix(q, qd),
    ]


def test_set_and_get_num_threads(restore_threads):
    robodyn.set_num_threads(3)
    assert robodyn.get_num_threads() == 3
    robodyn.set_num_threads(1)
    assert robodyn.get_num_threads() == 1
    for bad in (0, -2):
        with pytest.raises(ValueError, match="n: expected a positive number of threads, got"):
            robodyn.set_num_threads(bad)
    with pytest.raises(TypeError):
        robodyn.set_num_threads(2.5)
    assert robodyn.get_num_threads() == 1


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs /proc (Linux)")
def test_one_thread_runs_on_the_calling_thread(restore_threads):
    robot = models.puma560()
    q, qd, qdd = batch(robot, 2000)
    robodyn.set_num_threads(2)
    robot.inverse_dynamics(q, qd, qdd)
    # A new thread names itself once it runs: wait for that.
    for _ in range(200):
        if len(robodyn_threads()) == 2:
            break
        time.sleep(0.01)
    assert len(robodyn_threads()) == 2
    robodyn.set_num_threads(1)
    tau = robot.inverse_dynamics(q, qd, qdd)
    # The pool of two was stopped and none was started: the batch ran on this thread.
    for _ in range(200):
        if not robodyn_threads():
            break
        time.sleep(0.01)
    assert robodyn_threads() == []
    assert np.array_equal(tau, robot.inverse_dynamics(q, qd, qdd))


@pytest.mark.parametrize("name", ["puma560", "panda", "stanford"])
def test_results_are_bitwise_identical_for_every_thread_count(name, restore_threads):
    robot = getattr(models, name)()
    q, qd, x = batch(robot, 1001, seed=3)
    results = {}
    for n in (1, 2, 3, 4, 7):
        robodyn.set_num_threads(n)
        results[n] = all_batched(robot, q, qd, x)
    for n, got in results.items():
        for a, b in zip(results[1], got):
            assert a.tobytes() == b.tobytes(), f"{n} threads differ from one"


def test_environment_variable_is_read_at_first_use():
    out = run_python(
        """
        import numpy as np, robodyn
        print(robodyn.get_num_threads())
        r = robodyn.models.puma560()
        q = np.zeros((500, 6))
        r.inverse_dynamics(q, q, q)
        robodyn.set_num_threads(2)
        print(robodyn.get_num_threads())
        """,
        env={"ROBODYN_NUM_THREADS": "3"},
    )
    assert out.split() == ["3", "2"]


def test_invalid_environment_variable_is_a_clear_error():
    out = run_python(
        """
        import numpy as np, robodyn
        r = robodyn.models.puma560()
        q = np.zeros((500, 6))
        for call in (robodyn.get_num_threads, lambda: r.inverse_dynamics(q, q, q)):
            try:
                call()
            except ValueError as e:
                print("ValueError:", e)
        robodyn.set_num_threads(2)
        print(r.inverse_dynamics(q, q, q).shape)
        """,
        env={"ROBODYN_NUM_THREADS": "lots"},
    )
    lines = out.strip().splitlines()
    assert len(lines) == 3
    for line in lines[:2]:
        assert line.startswith("ValueError: ROBODYN_NUM_THREADS")
        assert "positive integer" in line and "lots" in line
    assert lines[2] == "(500, 6)"


POOL_SCRIPT = """
import multiprocessing as mp
import numpy as np
import robodyn

robot = robodyn.models.puma560()
rng = np.random.default_rng(7)
Q = rng.uniform(-2, 2, (1000, 6))

def work(k):
    q = Q + k
    return robot.inverse_dynamics(q, q, q), robot.mass_matrix(q), robot.forward_kinematics(q)

if __name__ == "__main__":
    robodyn.set_num_threads({parent_threads})
    if {parent_batch}:
        robot.inverse_dynamics(Q, Q, Q)   # the parent's pool is started before the children
    ctx = mp.get_context("{method}")
    with ctx.Pool(2) as pool:
        got = pool.map_async(work, range(4)).get(timeout=60)
    for k, (tau, h, fk) in enumerate(got):
        want = work(k)
        assert np.array_equal(tau, want[0]) and np.array_equal(h, want[1])
        assert np.array_equal(fk, want[2])
    print("ok", len(got))
"""


@pytest.mark.parametrize(
    "method,parent_threads,parent_batch",
    [
        ("fork", 2, True),
        ("fork", 1, True),
        ("fork", 2, False),
        ("spawn", 2, True),
        ("forkserver", 2, True),
    ],
)
def test_batched_calls_in_multiprocessing_children(method, parent_threads, parent_batch, tmp_path):
    if method not in __import__("multiprocessing").get_all_start_methods():
        pytest.skip(f"no {method} start method here")
    script = tmp_path / "pool_script.py"
    script.write_text(POOL_SCRIPT.format(method=method, parent_threads=parent_threads, parent_batch=parent_batch))
    env = {k: v for k, v in os.environ.items() if k != "ROBODYN_NUM_THREADS"}
    proc = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["ok", "4"]


def test_fork_child_after_parent_batch_in_plain_os_fork():
    """A bare os.fork (as used by servers and task runners) after a parallel batch."""
    out = run_python(
        """
        import os, sys, numpy as np, robodyn
        robodyn.set_num_threads(2)
        r = robodyn.models.panda()
        q = np.linspace(-1, 1, 7 * 4000).reshape(4000, 7)
        want = r.inverse_dynamics(q, q, q)
        pid = os.fork()
        if pid == 0:
            ok = np.array_equal(r.inverse_dynamics(q, q, q), want) and robodyn.get_num_threads() == 2
            os._exit(0 if ok else 3)
        _, status = os.waitpid(pid, 0)
        print(os.waitstatus_to_exitcode(status))
        """,
        timeout=60,
    )
    assert out.strip() == "0"
