"""
Identifying the Puma 560's base parameters from a simulated experiment
======================================================================

The arm is driven along an excitation trajectory (a finite Fourier series optimised for the
condition number of the base regressor, Swevers et al. 1997) by computed-torque control in
simulation; the "measured" torques get Gaussian noise; the base parameters (Gautier 1990)
are estimated by weighted least squares and compared with the true ones, and the estimate
predicts the torques along a second, validation trajectory. Run it as::

    python examples/identify_puma.py [--quick] [--seed S] [--noise F] [--picture PATH]

The same as ``robodyn demo identify``, with the validation torques drawn at the end: the
steps are in ``robodyn/identification_demo.py`` (``robodyn.identification_demo.run``
returns every intermediate result). Needs scipy (``pip install robodyn[identification]``);
the picture needs matplotlib. The documentation's gallery runs it with ``--quick``.
"""

from __future__ import annotations

import argparse

from robodyn import identification_demo

if __name__ == "__main__":
    parser = argparse.ArgumentParser(prog="identify_puma.py", description="The Puma 560's base parameters, identified.")
    identification_demo.add_arguments(parser)
    args = parser.parse_args()
    if not args.noise >= 0:
        parser.error(f"--noise: expected a non-negative fraction, got {args.noise}")
    exp = identification_demo.run(quick=args.quick, seed=args.seed, noise=args.noise)
    print(exp.report())

    # The torques of the validation trajectory, from inverse dynamics with the true
    # parameters and predicted by the identified base parameters (matplotlib):
    try:
        import matplotlib.pyplot as plt
    except ImportError:
        print("(no picture: matplotlib is not installed; pip install 'robodyn[plot]')")
    else:
        if args.picture:
            exp.picture(args.picture)
            print(f"picture: {args.picture}")
        else:
            exp.figure()
            plt.show()
