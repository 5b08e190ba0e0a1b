"""Identifying the Puma 560's base parameters from a simulated experiment.

The arm is driven along an excitation trajectory (a finite Fourier series optimised for the
condition number of the base regressor, Swevers et al. 1997) by computed-torque control in
simulation; the "measured" torques get Gaussian noise; the base parameters (Gautier 1990)
are estimated by weighted least squares and compared with the true ones, and the estimate
predicts the torques along a second, validation trajectory.

    python examples/identify_puma.py [--quick] [--seed S] [--noise F] [--picture PATH]

The same as ``robodyn demo identify``: the steps are in ``robodyn/identification_demo.py``
(``robodyn.identification_demo.run`` returns every intermediate result). Needs scipy
(``pip install robodyn[identification]``); the picture needs matplotlib.
"""

from __future__ import annotations

from robodyn import identification_demo

if __name__ == "__main__":
    raise SystemExit(identification_demo.main(prog="identify_puma.py"))
