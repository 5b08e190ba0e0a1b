"""Checks that the installed robodyn runs on CPUs older than the one that built it.

    python scripts/check_portable.py save FILE            # on the building machine
    qemu-x86_64 -cpu Haswell .venv/bin/python scripts/check_portable.py check FILE avx2+fma
    qemu-x86_64 -cpu Nehalem .venv/bin/python scripts/check_portable.py check FILE baseline

`save` writes a batch of states and the batched results robodyn computes here; `check`
(run under an emulated CPU) imports robodyn, checks that the kernels chose the expected
instruction set and that one batched call of each of inverse dynamics, the mass matrix and
forward dynamics reproduces the saved results.
"""

from __future__ import annotations

import os
import sys

# An OPENBLAS_CORETYPE set for the host (some machines set Haswell) would make numpy's
# OpenBLAS run AVX2 kernels on the emulated CPU, and numpy's import die there: under `check`,
# name the core that the expected kernels imply, before numpy loads.
if len(sys.argv) > 3 and sys.argv[1] == "check":
    core = {"avx2+fma": "Haswell", "baseline": "Nehalem"}.get(sys.argv[3])
    if core is not None:
        os.environ["OPENBLAS_CORETYPE"] = core

import numpy as np  # noqa: E402

import robodyn  # noqa: E402


def compute(q, qd, qdd):
    robot = robodyn.models.panda()
    tau = robot.inverse_dynamics(q, qd, qdd)
    return {
        "tau": tau,
        "h": robot.mass_matrix(q),
        "qdd_fd": robot.forward_dynamics(q, qd, tau),
        "poses": robot.forward_kinematics(q),
    }


def main(argv: list[str]) -> int:
    mode, path = argv[0], argv[1]
    if mode == "save":
        rng = np.random.default_rng(7)
        q, qd, qdd = (rng.uniform(-1.5, 1.5, size=(37, 7)) for _ in range(3))
        np.savez(path, q=q, qd=qd, qdd=qdd, **compute(q, qd, qdd))
        print(f"saved on a CPU running the {robodyn.cpu_features()} kernels")
        return 0
    expected_path = argv[2]
    got_path = robodyn.cpu_features()
    if got_path != expected_path:
        print(f"expected the {expected_path} kernels, got {got_path}", file=sys.stderr)
        return 1
    ref = np.load(path)
    out = compute(ref["q"], ref["qd"], ref["qdd"])
    for name, value in out.items():
        err = np.abs(value - ref[name]).max() / max(1.0, np.abs(ref[name]).max())
        if not err < 1e-12:
            print(f"{name}: relative difference {err:.3e} from the saved result", file=sys.stderr)
            return 1
    print(f"{got_path} kernels: batched results agree with the saved ones")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
