//! `Robot` methods for the derivatives of the dynamics: inverse- and forward-dynamics
//! derivatives, H⁻¹, the linearisation and the Jacobians of one integration step.

use super::arrays::{write_matrix, States};
use super::robot::PyRobot;
use super::to_py_err;
use numpy::PyArrayDyn;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use robodyn::algorithms::linearize::{linearize, step_derivatives, StepMethod};
use robodyn::algorithms::mass_matrix_derivatives::mass_matrix_derivatives_into;
use robodyn::algorithms::{aba_derivatives, minverse, rnea_derivatives};
use robodyn::batch::{
    forward_dynamics_derivatives_rows, inverse_dynamics_derivatives_rows,
    inverse_dynamics_derivatives_wrench_rows, linearize_rows, mass_matrix_derivatives_rows,
    mass_matrix_inverse_rows,
};
use robodyn::Robot;

fn check_dt(dt: f64) -> PyResult<()> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(PyValueError::new_err(format!(
            "dt: expected a positive finite step, got {dt}"
        )))
    }
}

#[pymethods]
impl PyRobot {
    /// (∂τ/∂q, ∂τ/∂q̇) of inverse dynamics τ = RNEA(q, q̇, q̈) (+ JᵀF for `f_tip`, + the
    /// torque that overcomes friction when `friction=True`), each (n, n) with entry (i, j) =
    /// ∂τᵢ/∂xⱼ, or (N, n, n) for a batch; ∂τ/∂q̈ is `mass_matrix(q)`. Analytical
    /// (Carpentier & Mansard 2018). Coulomb friction's derivative is taken as zero, also
    /// at q̇ = 0; viscous friction adds B to the diagonal of ∂τ/∂q̇.
    #[pyo3(signature = (q, qd, qdd, f_tip = None, friction = false))]
    fn inverse_dynamics_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        f_tip: Option<&Bound<'py, PyAny>>,
        friction: bool,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let r: &Robot = &self.inner;
        let n = r.n();
        let states = States::read(n, &[("q", q), ("qd", qd), ("qdd", qdd)])?;
        let tip = states.beside("f_tip", f_tip, 6)?;
        let tip = tip.as_ref().map(|f| f.view());
        let [qv, qdv, qddv] = states.views();
        if tip.is_none() {
            return states.run_rows_split(
                py,
                r,
                &self.ws,
                "inverse_dynamics_derivatives",
                &[&[n, n], &[n, n]],
                |ws, k, out| {
                    let (a, b) = rnea_derivatives::rnea_derivatives(
                        r,
                        ws,
                        qv.row(k),
                        qdv.row(k),
                        qddv.row(k),
                        None,
                        friction,
                    )?;
                    let (oa, ob) = out.split_at_mut(n * n);
                    write_matrix(a, oa);
                    write_matrix(b, ob);
                    Ok(())
                },
                |start, m, out| {
                    let (q, qd) = (qv.stretch(start, m), qdv.stretch(start, m));
                    let qdd = qddv.stretch(start, m);
                    inverse_dynamics_derivatives_rows(r, q, qd, qdd, friction, out)
                },
            );
        }
        states.run_rows_split(
            py,
            r,
            &self.ws,
            "inverse_dynamics_derivatives",
            &[&[n, n], &[n, n]],
            |ws, k, out| {
                let w = tip.map(|f| f.wrench(k)).transpose()?;
                let (a, b) = rnea_derivatives::rnea_derivatives(
                    r,
                    ws,
                    qv.row(k),
                    qdv.row(k),
                    qddv.row(k),
                    w.as_ref(),
                    friction,
                )?;
                let (oa, ob) = out.split_at_mut(n * n);
                write_matrix(a, oa);
                write_matrix(b, ob);
                Ok(())
            },
            |start, m, out| {
                let (q, qd) = (qv.stretch(start, m), qdv.stretch(start, m));
                let (qdd, w) = (
                    qddv.stretch(start, m),
                    tip.expect("a wrench").stretch(start, m),
                );
                inverse_dynamics_derivatives_wrench_rows(r, q, qd, qdd, w, friction, out)
            },
        )
    }

    /// H(q)⁻¹ (n×n, symmetric, or (N, n, n) for a batch), computed directly by the
    /// articulated-body recursion (Carpentier 2018), not by inverting H. Raises ValueError
    /// when H(q) is singular.
    #[pyo3(signature = (q, out = None))]
    fn mass_matrix_inverse<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let r: &Robot = &self.inner;
        let n = r.n();
        let mut states = States::read(n, &[("q", q)])?;
        states.output(out)?;
        let [qv] = states.views();
        states.run_rows(
            py,
            r,
            &self.ws,
            "mass_matrix_inverse",
            &[n, n],
            |ws, k, out| {
                // Symmetric: column-major storage is the row-major layout.
                out.copy_from_slice(minverse::mass_matrix_inverse(r, ws, qv.row(k))?.as_slice());
                Ok(())
            },
            |start, m, out| mass_matrix_inverse_rows(r, qv.stretch(start, m), out),
        )
    }

    /// ∂H/∂q, (n, n, n) ((N, n, n, n) for a batch) with entry (i, k, j) = ∂Hᵢₖ/∂qⱼ: the
    /// inverse-dynamics derivative recursion at rest, all columns of H from one set of
    /// composite inertias. Not for robots with enforced mimic joints.
    fn mass_matrix_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let r: &Robot = &self.inner;
        let n = r.n();
        let states = States::read(n, &[("q", q)])?;
        let [qv] = states.views();
        states.run_rows(
            py,
            r,
            &self.ws,
            "mass_matrix_derivatives",
            &[n, n, n],
            |ws, k, out| mass_matrix_derivatives_into(r, ws, qv.row(k), out),
            |start, m, out| mass_matrix_derivatives_rows(r, qv.stretch(start, m), out),
        )
    }

    /// (∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ = H⁻¹) of forward dynamics q̈ = FD(q, q̇, τ), each (n, n)
    /// ((N, n, n) for a batch): ∂q̈/∂x = −H⁻¹ ∂τ/∂x at q̈ = FD(q, q̇, τ). `friction=True`
    /// applies joint friction as `forward_dynamics` does (Coulomb's derivative taken as zero).
    #[pyo3(signature = (q, qd, tau, friction = false))]
    fn forward_dynamics_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        friction: bool,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let r: &Robot = &self.inner;
        let n = r.n();
        let states = States::read(n, &[("q", q), ("qd", qd), ("tau", tau)])?;
        let [qv, qdv, tv] = states.views();
        states.run_rows_split(
            py,
            r,
            &self.ws,
            "forward_dynamics_derivatives",
            &[&[n, n], &[n, n], &[n, n]],
            |ws, k, out| {
                let (a, b, c) = aba_derivatives::aba_derivatives(
                    r,
                    ws,
                    qv.row(k),
                    qdv.row(k),
                    tv.row(k),
                    friction,
                )?;
                let (oa, rest) = out.split_at_mut(n * n);
                let (ob, oc) = rest.split_at_mut(n * n);
                write_matrix(a, oa);
                write_matrix(b, ob);
                oc.copy_from_slice(c.as_slice());
                Ok(())
            },
            |start, m, out| {
                let (q, qd) = (qv.stretch(start, m), qdv.stretch(start, m));
                forward_dynamics_derivatives_rows(r, q, qd, tv.stretch(start, m), friction, out)
            },
        )
    }

    /// (A, B) of ẋ = f(x, τ) with x = [q; q̇]: A = [[0, 1], [∂q̈/∂q, ∂q̈/∂q̇]] (2n×2n),
    /// B = [[0], [H⁻¹]] (2n×n); (N, 2n, 2n) and (N, 2n, n) for a batch. `friction=True`
    /// applies joint friction as `forward_dynamics` does: the viscous term enters ∂q̈/∂q̇,
    /// Coulomb's derivative is taken as zero.
    #[pyo3(signature = (q, qd, tau, friction = false))]
    fn linearize<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        friction: bool,
    ) -> PyResult<Bound<'py, PyTuple>> {
        self.state_jacobians(py, "linearize", q, qd, tau, None, friction)
    }

    /// (A_d, B_d) = (∂x'/∂x, ∂x'/∂τ) of one step x' of length `dt` of the simulator's
    /// integrator `method` ("euler": semi-implicit Euler, or "rk4"), τ constant over the
    /// step, x = [q; q̇]: (2n, 2n) and (2n, n), or (N, 2n, 2n) and (N, 2n, n) for a batch.
    /// `friction=True` includes joint friction as `linearize` does: the Jacobians of
    /// `simulate(..., friction=True, friction_velocity=0)` while no q̇ᵢ changes sign.
    #[pyo3(signature = (q, qd, tau, dt, method = "rk4", friction = false))]
    #[allow(clippy::too_many_arguments)]
    fn step_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        dt: f64,
        method: &str,
        friction: bool,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let m = StepMethod::parse(method).map_err(to_py_err)?;
        check_dt(dt)?;
        self.state_jacobians(py, "step_derivatives", q, qd, tau, Some((dt, m)), friction)
    }
}

impl PyRobot {
    /// The (A, B) pair of `linearize` (step = None) or `step_derivatives`.
    #[allow(clippy::too_many_arguments)]
    fn state_jacobians<'py>(
        &self,
        py: Python<'py>,
        name: &str,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        step: Option<(f64, StepMethod)>,
        friction: bool,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let r: &Robot = &self.inner;
        let n = r.n();
        let states = States::read(n, &[("q", q), ("qd", qd), ("tau", tau)])?;
        let [qv, qdv, tv] = states.views();
        states.run_rows_split(
            py,
            r,
            &self.ws,
            name,
            &[&[2 * n, 2 * n], &[2 * n, n]],
            |ws, k, out| {
                let (qk, qdk, tk) = (qv.row(k), qdv.row(k), tv.row(k));
                let (a, b) = match step {
                    None => linearize(r, ws, qk, qdk, tk, friction)?,
                    Some((dt, m)) => step_derivatives(r, ws, qk, qdk, tk, dt, m, friction)?,
                };
                let (oa, ob) = out.split_at_mut(4 * n * n);
                write_matrix(a, oa);
                write_matrix(b, ob);
                Ok(())
            },
            |start, m, out| {
                let (q, qd) = (qv.stretch(start, m), qdv.stretch(start, m));
                linearize_rows(r, q, qd, tv.stretch(start, m), step, friction, out)
            },
        )
    }
}
