//! `Robot` methods for the derivatives of the dynamics: inverse- and forward-dynamics
//! derivatives, H⁻¹, the linearisation and the Jacobians of one integration step.

use super::arrays::{checked, common_rows, input, run_batched, Input};
use super::robot::PyRobot;
use super::to_py_err;
use numpy::PyArrayDyn;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PySlice, PyTuple};
use robodyn::algorithms::linearize::{linearize, step_derivatives, StepMethod};
use robodyn::algorithms::{aba_derivatives, minverse, rnea_derivatives};
use robodyn::Robot;

/// Writes a column-major matrix row-major into `out`.
#[inline]
fn write_row_major(m: &nalgebra::DMatrix<f64>, out: &mut [f64]) {
    let (r, c) = m.shape();
    for i in 0..r {
        for j in 0..c {
            out[i * c + j] = m[(i, j)];
        }
    }
}

/// Splits an output of shape ([N,] parts, ...) into `parts` arrays along its part axis.
fn split<'py>(
    py: Python<'py>,
    out: Bound<'py, PyArrayDyn<f64>>,
    batched: bool,
    parts: usize,
) -> PyResult<Bound<'py, PyTuple>> {
    let items: Vec<Bound<'py, PyAny>> = (0..parts)
        .map(|p| {
            if batched {
                out.get_item((PySlice::full(py), p))
            } else {
                out.get_item(p)
            }
        })
        .collect::<PyResult<_>>()?;
    PyTuple::new(py, items)
}

/// Reads the tool wrench: None, (6,), or (N, 6) matching the batch of the states.
fn wrench_input<'py>(
    f_tip: Option<&Bound<'py, PyAny>>,
    rows: Option<usize>,
) -> PyResult<Option<Input<'py>>> {
    let Some(f) = f_tip.filter(|f| !f.is_none()) else {
        return Ok(None);
    };
    let fi = input("f_tip", f, 6)?;
    if fi.rows.is_some() && fi.rows != rows {
        return Err(PyValueError::new_err(format!(
            "f_tip: expected shape (6,) or ({}, 6), got a batch of {}",
            rows.unwrap_or(1),
            fi.rows.unwrap_or(0)
        )));
    }
    Ok(Some(fi))
}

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
        let (qi, qdi, qddi) = (
            input("q", q, n)?,
            input("qd", qd, n)?,
            input("qdd", qdd, n)?,
        );
        let rows = common_rows(&[("q", &qi), ("qd", &qdi), ("qdd", &qddi)])?;
        let fi = wrench_input(f_tip, rows)?;
        let f_batched = fi.as_ref().map(|f| f.rows.is_some()).unwrap_or(false);
        let fv = fi.as_ref().map(|f| f.rows_view());
        let (qv, qdv, qddv) = (qi.rows_view(), qdi.rows_view(), qddi.rows_view());
        let out = checked(
            "inverse_dynamics_derivatives",
            &[("q", &qi), ("qd", &qdi), ("qdd", &qddi)],
            run_batched(py, r, &self.ws, rows, &[2, n, n], |ws, k, out| {
                let w = match fv {
                    Some(f) => {
                        let row = f.row(if f_batched { k } else { 0 });
                        robodyn::check_finite("f_tip", row)?;
                        Some([row[0], row[1], row[2], row[3], row[4], row[5]])
                    }
                    None => None,
                };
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
                write_row_major(a, oa);
                write_row_major(b, ob);
                Ok(())
            }),
        )?;
        split(py, out, rows.is_some(), 2)
    }

    /// H(q)⁻¹ (n×n, symmetric, or (N, n, n) for a batch), computed directly by the
    /// articulated-body recursion (Carpentier 2018), not by inverting H. Raises ValueError
    /// when H(q) is singular.
    fn mass_matrix_inverse<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let r: &Robot = &self.inner;
        let n = r.n();
        let qi = input("q", q, n)?;
        let qv = qi.rows_view();
        checked(
            "mass_matrix_inverse",
            &[("q", &qi)],
            run_batched(py, r, &self.ws, qi.rows, &[n, n], |ws, k, out| {
                // Symmetric: column-major storage is the row-major layout.
                out.copy_from_slice(minverse::mass_matrix_inverse(r, ws, qv.row(k))?.as_slice());
                Ok(())
            }),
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
        let (qi, qdi, ti) = (
            input("q", q, n)?,
            input("qd", qd, n)?,
            input("tau", tau, n)?,
        );
        let rows = common_rows(&[("q", &qi), ("qd", &qdi), ("tau", &ti)])?;
        let (qv, qdv, tv) = (qi.rows_view(), qdi.rows_view(), ti.rows_view());
        let out = checked(
            "forward_dynamics_derivatives",
            &[("q", &qi), ("qd", &qdi), ("tau", &ti)],
            run_batched(py, r, &self.ws, rows, &[3, n, n], |ws, k, out| {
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
                write_row_major(a, oa);
                write_row_major(b, ob);
                oc.copy_from_slice(c.as_slice());
                Ok(())
            }),
        )?;
        split(py, out, rows.is_some(), 3)
    }

    /// (A, B) of ẋ = f(x, τ) with x = [q; q̇]: A = [[0, 1], [∂q̈/∂q, ∂q̈/∂q̇]] (2n×2n),
    /// B = [[0], [H⁻¹]] (2n×n); (N, 2n, 2n) and (N, 2n, n) for a batch.
    fn linearize<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        self.state_jacobians(py, "linearize", q, qd, tau, None)
    }

    /// (A_d, B_d) = (∂x'/∂x, ∂x'/∂τ) of one step x' of length `dt` of the simulator's
    /// integrator `method` ("euler": semi-implicit Euler, or "rk4"), τ constant over the
    /// step, x = [q; q̇]: (2n, 2n) and (2n, n), or (N, 2n, 2n) and (N, 2n, n) for a batch.
    #[pyo3(signature = (q, qd, tau, dt, method = "rk4"))]
    fn step_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        dt: f64,
        method: &str,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let m = StepMethod::parse(method).map_err(to_py_err)?;
        check_dt(dt)?;
        self.state_jacobians(py, "step_derivatives", q, qd, tau, Some((dt, m)))
    }
}

impl PyRobot {
    /// The (A, B) pair of `linearize` (step = None) or `step_derivatives`.
    fn state_jacobians<'py>(
        &self,
        py: Python<'py>,
        name: &str,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        step: Option<(f64, StepMethod)>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let r: &Robot = &self.inner;
        let n = r.n();
        let (qi, qdi, ti) = (
            input("q", q, n)?,
            input("qd", qd, n)?,
            input("tau", tau, n)?,
        );
        let rows = common_rows(&[("q", &qi), ("qd", &qdi), ("tau", &ti)])?;
        let (qv, qdv, tv) = (qi.rows_view(), qdi.rows_view(), ti.rows_view());
        let out = checked(
            name,
            &[("q", &qi), ("qd", &qdi), ("tau", &ti)],
            run_batched(py, r, &self.ws, rows, &[6 * n * n], |ws, k, out| {
                let (qk, qdk, tk) = (qv.row(k), qdv.row(k), tv.row(k));
                let (a, b) = match step {
                    None => linearize(r, ws, qk, qdk, tk)?,
                    Some((dt, m)) => step_derivatives(r, ws, qk, qdk, tk, dt, m)?,
                };
                let (oa, ob) = out.split_at_mut(4 * n * n);
                write_row_major(a, oa);
                write_row_major(b, ob);
                Ok(())
            }),
        )?;
        let split_at = 4 * n * n;
        let (a, b) = if let Some(m) = rows {
            let all = PySlice::full(py);
            let a = out.get_item((all.clone(), PySlice::new(py, 0, split_at as isize, 1)))?;
            let b = out.get_item((
                all,
                PySlice::new(py, split_at as isize, (6 * n * n) as isize, 1),
            ))?;
            (
                a.call_method1("reshape", ((m, 2 * n, 2 * n),))?,
                b.call_method1("reshape", ((m, 2 * n, n),))?,
            )
        } else {
            let a = out.get_item(PySlice::new(py, 0, split_at as isize, 1))?;
            let b = out.get_item(PySlice::new(py, split_at as isize, (6 * n * n) as isize, 1))?;
            (
                a.call_method1("reshape", ((2 * n, 2 * n),))?,
                b.call_method1("reshape", ((2 * n, n),))?,
            )
        };
        PyTuple::new(py, [a, b])
    }
}
