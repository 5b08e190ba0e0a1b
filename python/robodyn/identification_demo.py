"""Identifying the Puma 560's base parameters from a simulated experiment.

The steps of a real identification, on a simulated arm:

1. the base parameters of the model, the combinations of inertial parameters that the
   joint torques determine (Gautier 1990): :func:`robodyn.identification.base_parameters`;
2. an excitation trajectory, a finite Fourier series per joint optimised for the condition
   number of the base regressor within velocity and acceleration limits (Swevers et al.
   1997): :func:`robodyn.identification.excitation_trajectory`;
3. the experiment: the arm tracks it under computed-torque control (``Robot.simulate``,
   RK4); the "measured" torques get Gaussian noise of a given fraction of each joint's
   largest torque;
4. the estimate, by weighted least squares with standard deviations:
   :func:`robodyn.identification.identify`;
5. validation: the estimate predicts the torques along a second trajectory, compared with
   the model's inverse dynamics.

Run it as ``robodyn demo identify [--quick] [--seed S] [--picture PATH]`` or
``python examples/identify_puma.py``. Needs scipy (``pip install robodyn[identification]``);
the picture needs matplotlib.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import numpy as np

from . import identification as ident
from . import models

if TYPE_CHECKING:
    from ._robodyn import Robot

__all__ = ["Experiment", "run", "main"]


@dataclass(frozen=True)
class Experiment:
    """What :func:`run` found.

    Attributes:
        robot: the simulated arm (its parameters are the truth).
        base: its base parameters.
        excitation: the excitation trajectory.
        truth: the true base parameters (b,).
        estimate: the :class:`robodyn.identification.Identification` from the noisy data.
        noise: the standard deviation of the torque noise per joint (n,), N·m.
        t, tau, predicted: the validation trajectory's instants (T,), true torques and the
            estimate's predicted torques (T, n).
        validation_rms: the rms torque prediction error per joint (n,), N·m.
        validation_relative: that error over the rms of the true torque, per joint (n,).
    """

    robot: Robot
    base: ident.BaseParameters
    excitation: ident.ExcitationTrajectory
    truth: np.ndarray
    estimate: ident.Identification
    noise: np.ndarray
    t: np.ndarray
    tau: np.ndarray
    predicted: np.ndarray
    validation_rms: np.ndarray
    validation_relative: np.ndarray

    @property
    def z_scores(self) -> np.ndarray:
        """(estimate − truth)/σ per base parameter."""
        return (self.estimate.parameters - self.truth) / self.estimate.std

    def report(self) -> str:
        """The table of true versus estimated base parameters with σ, and the validation."""
        n = self.robot.n
        est = self.estimate
        lines = [
            f"Puma 560: {self.base.count} base parameters of {len(self.base.standard_names)} standard ones; "
            f"excitation: {self.excitation.harmonics} harmonics, period {self.excitation.period:g} s, "
            f"condition number {self.excitation.condition:.1f}",
            f"torque noise σ per joint (N·m): {_vector(self.noise)}",
            f"{len(est.residual)} samples; weighted least squares, condition number {est.condition:.1f}",
            "",
            f"{'base parameter':44s} {'true':>11s} {'estimate':>11s} {'σ':>10s} {'(est−true)/σ':>13s}",
        ]
        for name, t, e, s, z in zip(self.base.names, self.truth, est.parameters, est.std, self.z_scores):
            label = name if len(name) <= 44 else name[:41] + "..."
            lines.append(f"{label:44s} {t:11.5f} {e:11.5f} {s:10.5f} {z:13.2f}")
        lines += [
            "",
            f"largest |estimate − true|/σ: {np.abs(self.z_scores).max():.2f}",
            f"validation ({len(self.t)} samples of another trajectory, joints 1–{n}):",
            f"  rms torque prediction error (N·m): {_vector(self.validation_rms)}",
            f"  relative to the rms torque (%): {_vector(100.0 * self.validation_relative, 3)}",
            f"largest relative validation error: {100.0 * self.validation_relative.max():.3f}%",
        ]
        return "\n".join(lines)

    def picture(self, path: str) -> None:
        """The true and predicted torques along the validation trajectory (`figure`), saved
        to `path` (matplotlib's Agg backend: no display needed)."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig = self.figure()
        fig.savefig(path)
        plt.close(fig)

    def figure(self):
        """The true and predicted torques along the validation trajectory, one axes per
        joint: a new matplotlib figure."""
        import matplotlib.pyplot as plt

        n = self.robot.n
        fig, axes = plt.subplots(n, 1, sharex=True, figsize=(7, 1.6 * n))
        for i, ax in enumerate(axes):
            ax.plot(self.t, self.tau[:, i], label="inverse dynamics")
            ax.plot(self.t, self.predicted[:, i], "--", label="identified model")
            ax.set_ylabel(f"τ{i + 1} (N·m)")
        axes[0].legend(fontsize=7)
        axes[-1].set_xlabel("t (s)")
        fig.suptitle("Puma 560: torques of the validation trajectory")
        fig.tight_layout()
        return fig


def _vector(x: np.ndarray, digits: int = 4) -> str:
    return " ".join(f"{v:.{digits}f}" for v in x)


def run(quick: bool = False, seed: int = 0, noise: float = 0.01, robot: Robot | None = None) -> Experiment:
    """The experiment of the module docs, seeded by `seed`: the torque noise has standard
    deviation `noise` times each joint's largest torque (plus 1 mN·m). `quick` designs a
    shorter, coarser excitation (4 s, 2 harmonics) for a fast run; the default is 10 s and
    4 harmonics."""
    puma = models.puma560() if robot is None else robot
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
    # The experiment: computed-torque tracking of the excitation, torques measured with noise.
    q0, qd0, _ = excite.sample(0.0)
    dt = 0.005
    res = puma.simulate(q0, qd0, period, dt=dt, torque=excite.computed_torque(puma, 400.0, 40.0), method="rk4")
    rng = np.random.default_rng(seed)
    sigma = noise * np.abs(res.tau).max(axis=0) + 1e-3
    measured = res.tau + rng.standard_normal(res.tau.shape) * sigma
    est = ident.identify(puma, res.q, res.qd, res.qdd, measured, base=base, weights="joint")
    truth = base.from_standard(puma.inertial_parameters(motor_inertia=True))
    # Validation: the same harmonics in another order and sign, a different motion.
    check = ident.ExcitationTrajectory(period, excite.q0, excite.a[:, ::-1].copy(), -excite.b.copy())
    tv = np.arange(0.0, period, dt)
    qv, qdv, qddv = check.sample(tv)
    tau_v = puma.inverse_dynamics(qv, qdv, qddv)
    pred = est.predict(puma, qv, qdv, qddv)
    err = np.sqrt(np.mean((pred - tau_v) ** 2, axis=0))
    scale = np.sqrt(np.mean(tau_v**2, axis=0))
    return Experiment(
        robot=puma,
        base=base,
        excitation=excite,
        truth=truth,
        estimate=est,
        noise=sigma,
        t=tv,
        tau=tau_v,
        predicted=pred,
        validation_rms=err,
        validation_relative=err / np.where(scale > 0, scale, 1.0),
    )


def main(argv: list[str] | None = None, prog: str | None = None, out: Callable[[str], None] = print) -> int:
    """The command line of the demo (``robodyn demo identify``)."""
    p = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0] if __doc__ else None)
    add_arguments(p)
    return run_command(p.parse_args(argv), out)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The demo's options, for a parser of its own or a subcommand's."""
    p.add_argument("--quick", action="store_true", help="a shorter, coarser excitation (a few seconds to run)")
    p.add_argument("--seed", type=int, default=0, help="seed of the excitation design and the noise (default 0)")
    p.add_argument(
        "--noise", type=float, default=0.01, help="torque noise σ as a fraction of each joint's largest torque"
    )
    p.add_argument(
        "--picture", default=None, metavar="PATH", help="save the validation torques to this picture (matplotlib)"
    )


def run_command(args: argparse.Namespace, out: Callable[[str], None] = print) -> int:
    if not (np.isfinite(args.noise) and args.noise >= 0):
        raise ValueError(f"--noise: expected a non-negative fraction, got {args.noise}")
    np.set_printoptions(suppress=True)
    exp = run(quick=args.quick, seed=args.seed, noise=args.noise)
    out(exp.report())
    if args.picture and args.picture != "none":
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            out("(no picture: matplotlib is not installed; pip install 'robodyn[plot]')")
        else:
            exp.picture(args.picture)
            out(f"picture: {args.picture}")
    return 0
