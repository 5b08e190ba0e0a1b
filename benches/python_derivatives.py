#!/usr/bin/env python3
"""The derivatives of the dynamics from Python: robodyn against Pinocchio's bindings.

    python benches/python_derivatives.py [--robots ur5 panda talos_left_arm] [--batch 10000] [--quick]

For each robot of example-robot-data (the same URDF loaded by both libraries, joints mapped
by name, continuous joints as (cos, sin) on Pinocchio's side):

1. one call, μs: `inverse_dynamics_derivatives` vs `pin.computeRNEADerivatives`,
   `forward_dynamics_derivatives` vs `pin.computeABADerivatives`, `mass_matrix_inverse` vs
   `pin.computeMinverse`: the minimum over rounds of the median of repeats, the two
   libraries interleaved (goal: robodyn / pin ≤ 0.8);
2. a batch of states (10,000 by default): robodyn's batched call against a Python loop
   over pin that copies each result out (goal: throughput ≥ 10× the loop's).

It also prints the largest relative difference of the two libraries' results at the first
state (a sanity check; the tests assert agreement). It measures and asserts nothing; run it
on an idle machine with a release build installed (`maturin develop --release`).
"""

from __future__ import annotations

import argparse
import os
import sys
import timeit

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import compare  # noqa: E402  (robots_dir, PinStates, min_of_medians, URDFS)

GOAL_CALL = compare.GOAL_PY_CALL
GOAL_BATCH = compare.GOAL_PY_BATCH


def rel(a, b) -> float:
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1e-300))


def run(robot: str, urdf_dir: str, batch: int, quick: bool, pin, robodyn) -> list[str]:
    urdf = os.path.join(urdf_dir, compare.URDFS[robot])
    rb = robodyn.Robot.from_urdf(urdf)
    st = compare.PinStates(pin, np, urdf, rb.joint_names, batch, seed=11)
    model, data, iv = st.model, st.data, st.iv
    ix = np.ix_(iv, iv)
    q, qd, qdd, tau = st.Q[0].copy(), st.QD[0].copy(), st.QDD[0].copy(), st.TAU[0].copy()
    qp, vp, ap, tp = st.Qp[0].copy(), st.Vp[0].copy(), st.Ap[0].copy(), st.Tp[0].copy()

    # Agreement at the first state (Pinocchio's columns mapped to robodyn's joint order).
    pin.computeRNEADerivatives(model, data, qp, vp, ap)
    dq, dqd = rb.inverse_dynamics_derivatives(q, qd, qdd)
    diff_rnea = max(rel(dq, np.array(data.dtau_dq)[ix]), rel(dqd, np.array(data.dtau_dv)[ix]))
    pin.computeABADerivatives(model, data, qp, vp, tp)
    fq, fqd, fminv = rb.forward_dynamics_derivatives(q, qd, tau)
    minv_pin = np.array(data.Minv)
    minv_pin = np.triu(minv_pin) + np.triu(minv_pin, 1).T
    diff_aba = max(rel(fq, np.array(data.ddq_dq)[ix]), rel(fqd, np.array(data.ddq_dv)[ix]), rel(fminv, minv_pin[ix]))
    pin.computeMinverse(model, data, qp)
    m = np.array(data.Minv)
    diff_minv = rel(rb.mass_matrix_inverse(q), (np.triu(m) + np.triu(m, 1).T)[ix])

    g = {"pin": pin, "model": model, "data": data, "qp": qp, "vp": vp, "ap": ap, "tp": tp,
         "rb": rb, "q": q, "qd": qd, "qdd": qdd, "tau": tau}
    stmts = {
        "rnea_derivatives": ("rb.inverse_dynamics_derivatives(q, qd, qdd)",
                             "pin.computeRNEADerivatives(model, data, qp, vp, ap)", diff_rnea),
        "aba_derivatives": ("rb.forward_dynamics_derivatives(q, qd, tau)",
                            "pin.computeABADerivatives(model, data, qp, vp, tp)", diff_aba),
        "minverse": ("rb.mass_matrix_inverse(q)", "pin.computeMinverse(model, data, qp)", diff_minv),
    }
    rounds, repeat = (2, 3) if quick else (5, 7)
    lines = []
    for alg, (s_rb, s_pin, diff) in stmts.items():
        best = compare.min_of_medians(
            {"robodyn": timeit.Timer(s_rb, globals=g), "pin": timeit.Timer(s_pin, globals=g)}, rounds, repeat
        )
        ratio = best["robodyn"] / best["pin"]
        lines.append(
            f"| {robot} | {alg} | one call | {best['robodyn'] * 1e6:.2f} μs | {best['pin'] * 1e6:.2f} μs | "
            f"{ratio:.2f} | {'yes' if ratio <= GOAL_CALL else 'no'} | {diff:.1e} |"
        )

    N = batch
    Q, QD, QDD, TAU = st.Q, st.QD, st.QDD, st.TAU
    loops = compare.pin_loops(pin, np, model, data, st, N)

    cases = {
        "rnea_derivatives": (lambda: rb.inverse_dynamics_derivatives(Q, QD, QDD), loops["rnea_derivatives"]),
        "aba_derivatives": (lambda: rb.forward_dynamics_derivatives(Q, QD, TAU), loops["aba_derivatives"]),
        "minverse": (lambda: rb.mass_matrix_inverse(Q), loops["minverse"]),
    }
    brep = 2 if quick else 5
    for alg, (f_rb, f_pin) in cases.items():
        f_rb()  # warm up (thread pool, caches)
        t_rb = min(timeit.repeat(f_rb, repeat=brep, number=1))
        t_pin = min(timeit.repeat(f_pin, repeat=max(2, brep - 2), number=1))
        speedup = t_pin / t_rb
        lines.append(
            f"| {robot} | {alg} | batch of {N} | {t_rb * 1e3:.1f} ms | {t_pin * 1e3:.1f} ms (loop) | "
            f"{speedup:.1f}× | {'yes' if speedup >= GOAL_BATCH else 'no'} | |"
        )
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", nargs="+", default=["ur5", "panda", "talos_left_arm"], choices=sorted(compare.URDFS))
    ap.add_argument("--batch", type=int, default=10_000)
    ap.add_argument("--quick", action="store_true", help="fewer rounds and repeats")
    args = ap.parse_args(argv)
    try:
        import pinocchio as pin
        import robodyn
    except ImportError as exc:
        print(f"needs robodyn and pin (pip install pin example-robot-data): {exc}", file=sys.stderr)
        return 1
    urdf_dir = compare.robots_dir()
    if urdf_dir is None:
        print("example-robot-data's URDFs not found: pip install example-robot-data", file=sys.stderr)
        return 1
    print(f"robodyn {robodyn.__version__}, pin {pin.__version__}, {robodyn.get_num_threads()} threads\n")
    print(f"One call: goal ratio robodyn / pin ≤ {GOAL_CALL}. Batch: goal speed-up over the loop ≥ {GOAL_BATCH}×.\n")
    print("| robot | algorithm | what | robodyn | pin | ratio or speed-up | goal met | rel. difference |")
    print("|---|---|---|---|---|---|---|---|")
    for robot in args.robots:
        for line in run(robot, urdf_dir, args.batch, args.quick, pin, robodyn):
            print(line, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
