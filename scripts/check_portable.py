"""Checks that the installed robodyn runs on CPUs older than the one that built it.

    python scripts/check_portable.py save FILE            # on the building machine
    OPENBLAS_CORETYPE=Haswell qemu-x86_64 -cpu Haswell .venv/bin/python scripts/check_portable.py check FILE avx2+fma
    OPENBLAS_CORETYPE=Nehalem qemu-x86_64 -cpu Nehalem .venv/bin/python scripts/check_portable.py check FILE baseline

OPENBLAS_CORETYPE keeps numpy's BLAS on kernels of the emulated CPU: it reads the CPU's
family and model, which qemu-user does not always present as the emulated CPU's.
`save` writes a batch of states and the batched results robodyn computes here; `check`
(run under an emulated CPU) imports robodyn, checks that the kernels chose the expected
instruction set and that one batched call of each of inverse dynamics, the mass matrix and
forward dynamics reproduces the saved results.
"""

from __future__ import annotations

import sys

import numpy as np

import robodyn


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
