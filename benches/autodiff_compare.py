"""robodyn.jax and robodyn.torch against ADAM (adam-robotics: JAX and PyTorch backends).

The same URDFs for both: the Panda (example-robot-data; the arm's 7 joints, the fingers held
at 0) and the
Puma 560 (robodyn's model written out by ``Robot.to_urdf``; ADAM ignores its rotor
inertias, which the agreement check adds back). For the mass matrix H(q) and inverse
dynamics τ(q, q̇, q̈), the value and the value with the gradient of the sum of the outputs
with respect to every input, on N = 1, 1,000 and 100,000 random states:

- robodyn-JAX: ``jax.jit`` of ``robodyn.jax`` on the (N, n) batch (one state: (n,));
- ADAM-JAX: ``jax.jit(jax.vmap(...))`` of ADAM's ``KinDynComputations`` (floating-base
  model with the base fixed at the identity and at rest: the joint rows of its
  ``mass_matrix`` and ``mass_matrix @ q̈ + bias_force``, which equal the fixed-base ones);
- robodyn-torch: ``robodyn.torch`` on tensors, ``backward()`` for the gradient;
- ADAM-torch: ADAM's ``KinDynComputationsBatch`` on (N, ...) tensors, float64, CPU.

Each cell is the fastest of ``--repeat`` calls after the first (the host is noisy); the
first call of a new ``jax.jit`` (tracing and compilation included) is reported apart.
ADAM pins ``jax<=0.6.0``; run this in a venv of its own with ADAM, JAX and PyTorch, and
robodyn importable (for a development tree, a ``.pth`` file naming ``python/``)::

    OMP_WAIT_POLICY=PASSIVE python benches/autodiff_compare.py   # everything, markdown table
    python benches/autodiff_compare.py --states 1,1000 --robots panda --libs robodyn-jax,adam-jax

jaxsim (0.9, which installs beside ADAM with jax 0.6) is not compared: it reads a URDF
through rod, which converts it to SDF with Gazebo's ``gz sdf`` executable, not on PyPI.

``OMP_WAIT_POLICY=PASSIVE`` keeps PyTorch's OpenMP threads from spinning on the cores that
robodyn's kernels use after each of torch's parallel operations (see robodyn.torch).

A benchmark, not a test: it prints a table and asserts nothing about time.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

import numpy as np

import robodyn

LIBS = ("robodyn-jax", "robodyn-torch", "adam-jax", "adam-torch")


def panda_urdf() -> str:
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "python"))
    from autodiff_robots import PANDA_URDF, _robots_dir

    root = _robots_dir()
    if root is None:
        raise SystemExit("example-robot-data's URDFs not found (pip install example-robot-data, or set ROBODYN_URDF_DIR)")
    return os.path.join(root, PANDA_URDF)


def plain_urdf(xml: str, fixed=()) -> str:
    """The URDF without robodyn's namespaced elements, with explicit identity origins
    (ADAM's parser needs every joint's <origin>) and the joints `fixed` made fixed."""
    root = ET.fromstring(xml)
    for joint in root.iter("joint"):
        if joint.get("name") in fixed:
            joint.set("type", "fixed")
    for el in list(root.iter()):
        for child in list(el):
            if isinstance(child.tag, str) and child.tag.startswith("{"):
                el.remove(child)
    for joint in root.iter("joint"):
        if joint.find("origin") is None:
            ET.SubElement(joint, "origin", xyz="0 0 0", rpy="0 0 0")
    for inertial in root.iter("inertial"):
        if inertial.find("origin") is None:
            ET.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
    return ET.tostring(root, encoding="unicode")


def robots(names, tmp) -> dict:
    out = {}
    if "panda" in names:
        # The arm's 7 joints, the fingers' prismatic joints made fixed (ADAM 0.5's JAX
        # backend fails to build their motion subspaces).
        with open(panda_urdf()) as f:
            xml = plain_urdf(f.read(), fixed=("panda_finger_joint1", "panda_finger_joint2"))
        path = os.path.join(tmp, "panda_arm.urdf")
        with open(path, "w") as f:
            f.write(xml)
        out["panda"] = (robodyn.Robot.from_urdf(path, tip="panda_hand_tcp"), path)
    if "puma" in names:
        puma = robodyn.models.puma560()
        path = os.path.join(tmp, "puma560.urdf")
        with open(path, "w") as f:
            f.write(plain_urdf(puma.to_urdf()))
        out["puma"] = (puma, path)
    return out


def block(x):
    import jax

    return jax.block_until_ready(x)


# --------------------------------------------------------------------------------------
# the four libraries: make(robot, urdf, function, grad) -> f(*inputs) with the inputs
# prepared by convert(numpy arrays)


def robodyn_jax(robot, urdf, function, grad):
    import jax
    import jax.numpy as jnp

    import robodyn.jax as rj

    if function == "mass_matrix":
        f = lambda q: rj.mass_matrix(robot, q)  # noqa: E731
        argnums = (0,)
    else:
        f = lambda q, qd, qdd: rj.inverse_dynamics(robot, q, qd, qdd)  # noqa: E731
        argnums = (0, 1, 2)
    if grad:
        return jax.jit(jax.value_and_grad(lambda *x: jnp.sum(f(*x)), argnums=argnums)), jnp.asarray
    return jax.jit(f), jnp.asarray


def adam_jax(robot, urdf, function, grad, batched):
    import adam.jax
    import jax
    import jax.numpy as jnp

    n = robot.n
    kd = adam.jax.KinDynComputations(urdf, robot.joint_names, gravity=jnp.array([0.0, 0.0, -9.81, 0.0, 0.0, 0.0]))
    eye, zero6 = jnp.eye(4), jnp.zeros(6)

    def mass(q):
        return kd.mass_matrix(eye, q)[6:, 6:]

    def rnea(q, qd, qdd):
        return mass(q) @ qdd + kd.bias_force(eye, q, zero6, qd)[6:]

    f, argnums = (mass, (0,)) if function == "mass_matrix" else (rnea, (0, 1, 2))
    if batched:
        f = jax.vmap(f)
    del n
    if grad:
        return jax.jit(jax.value_and_grad(lambda *x: jnp.sum(f(*x)), argnums=argnums)), jnp.asarray
    return jax.jit(f), jnp.asarray


def robodyn_torch(robot, urdf, function, grad):
    import torch

    import robodyn.torch as rt

    def convert(a):
        return torch.tensor(a, dtype=torch.float64, requires_grad=grad)

    def f(*x):
        out = rt.mass_matrix(robot, x[0]) if function == "mass_matrix" else rt.inverse_dynamics(robot, *x)
        if grad:
            out.sum().backward()
            return out, [t.grad for t in x]
        return out

    return f, convert


def adam_torch(robot, urdf, function, grad):
    import adam.pytorch
    import torch

    kd = adam.pytorch.KinDynComputationsBatch(
        urdf, robot.joint_names, device=torch.device("cpu"), dtype=torch.float64,
        gravity=torch.tensor([0.0, 0.0, -9.81, 0.0, 0.0, 0.0], dtype=torch.float64),
    )

    def convert(a):
        a = np.atleast_2d(a)
        return torch.tensor(a, dtype=torch.float64, requires_grad=grad)

    def f(*x):
        rows = x[0].shape[0]
        eye = torch.eye(4, dtype=torch.float64).expand(rows, 4, 4)
        # (ADAM squeezes a batch of one: the batch dimension put back.)
        M = kd.mass_matrix(eye, x[0]).reshape(rows, 6 + robot.n, 6 + robot.n)[:, 6:, 6:]
        if function == "mass_matrix":
            out = M
        else:
            q, qd, qdd = x
            h = kd.bias_force(eye, q, torch.zeros(rows, 6, dtype=torch.float64), qd).reshape(rows, -1)[:, 6:]
            out = (M @ qdd[..., None])[..., 0] + h
        if grad:
            out.sum().backward()
            return out, [t.grad for t in x]
        return out

    return f, convert


def make(lib, robot, urdf, function, grad, batched):
    if lib == "robodyn-jax":
        return robodyn_jax(robot, urdf, function, grad)
    if lib == "adam-jax":
        return adam_jax(robot, urdf, function, grad, batched)
    if lib == "robodyn-torch":
        return robodyn_torch(robot, urdf, function, grad)
    return adam_torch(robot, urdf, function, grad)


def measure(lib, robot, urdf, function, grad, states, repeat, budget):
    """(first call s, fastest call s) on `states` random states (one state: shape (n,))."""
    rng = np.random.default_rng(states)
    shape = (robot.n,) if states == 1 else (states, robot.n)
    raw = [rng.uniform(-1.0, 1.0, shape) for _ in range(1 if function == "mass_matrix" else 3)]
    f, convert = make(lib, robot, urdf, function, grad, batched=states > 1)
    fresh = lambda: [convert(a) for a in raw]  # noqa: E731 - torch: new leaves, no stale .grad
    x = fresh()
    t0 = time.perf_counter()
    block(f(*x))
    first = time.perf_counter() - t0
    best, spent = float("inf"), 0.0
    for _ in range(repeat):
        x = fresh()
        t0 = time.perf_counter()
        block(f(*x))
        dt = time.perf_counter() - t0
        best, spent = min(best, dt), spent + dt
        if spent > budget:
            break
    return first, best


def check_agreement(robot, urdf) -> float:
    """The largest difference between robodyn-JAX and ADAM-JAX (rotor inertias added to
    ADAM's) over 16 states, relative to the largest entry."""
    import jax.numpy as jnp

    rng = np.random.default_rng(1)
    q, qd, qdd = rng.uniform(-1, 1, (3, 16, robot.n))
    mine_h = np.asarray(robodyn_jax(robot, urdf, "mass_matrix", False)[0](jnp.asarray(q)))
    theirs_h = np.asarray(adam_jax(robot, urdf, "mass_matrix", False, True)[0](jnp.asarray(q))) + np.diag(robot.armature)
    mine_t = np.asarray(robodyn_jax(robot, urdf, "inverse_dynamics", False)[0](q, qd, qdd))
    theirs_t = np.asarray(adam_jax(robot, urdf, "inverse_dynamics", False, True)[0](q, qd, qdd)) + robot.armature * qdd
    return max(
        float(np.abs(mine_h - theirs_h).max() / np.abs(mine_h).max()),
        float(np.abs(mine_t - theirs_t).max() / np.abs(mine_t).max()),
    )


def fmt_time(t: float) -> str:
    if t != t:
        return "—"
    if t < 1e-3:
        return f"{t * 1e6:.0f} µs"
    if t < 1.0:
        return f"{t * 1e3:.2f} ms"
    return f"{t:.2f} s"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--states", default="1,1000,100000", help="batch sizes, comma separated")
    ap.add_argument("--robots", default="panda,puma")
    ap.add_argument("--libs", default=",".join(LIBS))
    ap.add_argument("--functions", default="mass_matrix,inverse_dynamics")
    ap.add_argument("--repeat", type=int, default=7, help="calls after the first; the fastest is kept")
    ap.add_argument("--budget", type=float, default=20.0, help="seconds of repeats per cell at most")
    args = ap.parse_args()

    import jax

    jax.config.update("jax_enable_x64", True)
    import torch

    libs = [lib for lib in args.libs.split(",") if lib]
    sizes = [int(s) for s in args.states.split(",")]
    with tempfile.TemporaryDirectory() as tmp:
        cases = robots(args.robots.split(","), tmp)
        print(f"robodyn {robodyn.__version__} ({robodyn.cpu_features()}, {robodyn.get_num_threads()} threads), "
              f"jax {jax.__version__}, torch {torch.__version__}, Python {platform.python_version()}, "
              f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores")
        if "adam-jax" in libs:
            import importlib.metadata

            print(f"adam-robotics {importlib.metadata.version('adam-robotics')}")
            for name, (robot, urdf) in cases.items():
                print(f"agreement robodyn vs ADAM, {name}: {check_agreement(robot, urdf):.1e} (relative)")
        print()
        head = ["robot", "function", "N", "mode"] + libs + ["robodyn-JAX first call", "ADAM-JAX first call", "ADAM-JAX / robodyn-JAX"]
        print("| " + " | ".join(head) + " |")
        print("|" + "|".join("---" for _ in head) + "|")
        for name, (robot, urdf) in cases.items():
            for function in args.functions.split(","):
                for states in sizes:
                    for grad in (False, True):
                        row, firsts = [], {}
                        for lib in libs:
                            try:
                                first, best = measure(lib, robot, urdf, function, grad, states, args.repeat, args.budget)
                            except Exception as e:  # noqa: BLE001 - a benchmark reports and goes on
                                print(f"<!-- {lib} {name} {function} N={states}: {type(e).__name__}: {e} -->", file=sys.stderr)
                                first = best = float("nan")
                            firsts[lib] = (first, best)
                            row.append(f"{fmt_time(best)} ({states / best:,.0f}/s)" if best == best else "—")
                        mine = firsts.get("robodyn-jax", (float("nan"),) * 2)
                        theirs = firsts.get("adam-jax", (float("nan"),) * 2)
                        ratio = theirs[1] / mine[1] if mine[1] == mine[1] and theirs[1] == theirs[1] else float("nan")
                        cells = [name, function, f"{states:,}", "value + grad" if grad else "value"] + row
                        cells += [fmt_time(mine[0]), fmt_time(theirs[0]), f"{ratio:.1f}×" if ratio == ratio else "—"]
                        print("| " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
