"""Identifying the Puma 560's base parameters from a simulated experiment.

The arm is driven along an excitation trajectory (a finite Fourier series optimised for the
condition number of the base regressor, Swevers et al. 1997) by computed-torque control in
simulation; the "measured" torques get Gaussian noise; the base parameters (Gautier 1990)
are estimated by weighted least squares and compared with the true ones, and the estimate
predicts the torques along a second, validation trajectory.

    python examples/identify_puma.py [--quick] [--plot PATH]

Needs scipy (``pip install robodyn[identification]``); the plot needs matplotlib.
"""

from __future__ import annotations

import argparse

import numpy as np

from robodyn import identification as ident
from robodyn import models


def run(quick: bool = False, plot: str | None = None, seed: int = 0) -> dict:
    puma = models.puma560()
    n = puma.n
    base = ident.base_parameters(puma, motor_inertia=True)
    period, harmonics = (4.0, 2) if quick else (10.0, 4)
    excite = ident.excitation_trajectory(
        puma,
        period,
        harmonics,
        qdlim=1.5,
        qddlim=5.0,
        samples=40 if quick else 100,
        motor_inertia=True,
        base=base,
        seed=seed,
        maxiter=30 if quick else 150,
    )
    q0, qd0, _ = excite.sample(0.0)
    dt = 0.005
    res = puma.simulate(q0, qd0, period, dt=dt, torque=excite.computed_torque(puma, 400.0, 40.0), method="rk4")
    q, qd, qdd, tau = res.q, res.qd, res.qdd, res.tau
    rng = np.random.default_rng(seed)
    noise = 0.01 * np.abs(tau).max(axis=0) + 1e-3
    measured = tau + rng.standard_normal(tau.shape) * noise
    est = ident.identify(puma, q, qd, qdd, measured, base=base, weights="joint")
    truth = base.from_standard(puma.inertial_parameters(motor_inertia=True))

    print(f"Puma 560: {len(truth)} base parameters of {10 * n + n}; excitation condition number {excite.condition:.1f}")
    print(f"{'base parameter':60s} {'true':>10s} {'estimate':>10s} {'σ':>9s}")
    for name, t, e, s in zip(base.names, truth, est.parameters, est.std):
        print(f"{name[:60]:60s} {t:10.4f} {e:10.4f} {s:9.4f}")

    # validation: another trajectory, torques predicted by the estimate
    check = ident.ExcitationTrajectory(period, excite.q0, excite.a[:, ::-1].copy(), -excite.b.copy())
    tv = np.arange(0.0, period, dt)
    qv, qdv, qddv = check.sample(tv)
    tau_v = puma.inverse_dynamics(qv, qdv, qddv)
    pred = est.predict(puma, qv, qdv, qddv)
    err = np.sqrt(np.mean((pred - tau_v) ** 2, axis=0))
    print("validation: rms torque prediction error per joint (N·m):", np.array2string(err, precision=4))
    if plot:
        try:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            print("matplotlib is not installed: no plot")
        else:
            fig, axes = plt.subplots(n, 1, sharex=True, figsize=(7, 2 * n))
            for i, ax in enumerate(axes):
                ax.plot(tv, tau_v[:, i], label="true")
                ax.plot(tv, pred[:, i], "--", label="predicted")
                ax.set_ylabel(f"τ{i + 1} (N·m)")
            axes[0].legend()
            axes[-1].set_xlabel("t (s)")
            fig.tight_layout()
            fig.savefig(plot)
            print(f"plot: {plot}")
    return {"truth": truth, "estimate": est, "validation_rms": err, "excitation": excite}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="a shorter experiment")
    p.add_argument("--plot", default=None, help="save the validation torques to this picture (matplotlib)")
    args = p.parse_args(argv)
    run(args.quick, args.plot)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
