//! Robot's task-space methods: J̇, the tool acceleration, operational-space dynamics,
//! manipulability.

use super::arrays::{split_parts, vector_arg, write_matrix, States};
use super::robot::PyRobot;
use super::to_py_err;
use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use robodyn::algorithms::manipulability::{self, ManipulabilityKind, TaskAxes};
use robodyn::algorithms::task_space_dynamics;
use robodyn::algorithms::{jacobian_dot, tool_acceleration};
use robodyn::JacobianFrame;

/// Reads a task mask: None (all six rows) or six booleans or 0/1 values, 1 (True) for the
/// rows [vx, vy, vz, ωx, ωy, ωz] that take part. A mask selects rows; it does not weigh
/// them, so any other number is refused.
pub(crate) fn mask_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<[bool; 6]> {
    match obj {
        None => Ok([true; 6]),
        Some(o) if o.is_none() => Ok([true; 6]),
        Some(o) => {
            // Booleans are what a mask is: read them as 0/1.
            let array = o.py().import("numpy")?.call_method1("asarray", (o,))?;
            let is_bool = array
                .getattr("dtype")?
                .getattr("kind")?
                .extract::<String>()?
                == "b";
            let o = if is_bool {
                &array.call_method1("astype", ("float64",))?
            } else {
                o
            };
            let v = vector_arg("mask", o, 6)?;
            if let Some(k) = v.iter().position(|&x| x != 0.0 && x != 1.0) {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "mask: expected six booleans or 0/1 values (a mask selects rows, it does \
                     not weigh them), got {} at index {k}",
                    v[k]
                )));
            }
            let mask: [bool; 6] = std::array::from_fn(|k| v[k] != 0.0);
            if !mask.iter().any(|&b| b) {
                return Err(pyo3::exceptions::PyValueError::new_err(
                    "mask: expected at least one nonzero entry of six, got none",
                ));
            }
            Ok(mask)
        }
    }
}

#[pymethods]
impl PyRobot {
    /// J̇(q, q̇), the time derivative of the geometric Jacobian (6×n, rows [v; ω]) of the
    /// tool (or the named link's origin); `frame="base"` or `"tool"` as in `jacobian`.
    #[pyo3(signature = (q, qd, frame = "base", link = None, out = None))]
    fn jacobian_dot<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        frame: &str,
        link: Option<&str>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let r = &*self.inner;
        let n = r.n();
        let fr = JacobianFrame::parse(frame).map_err(to_py_err)?;
        let l = self.link_arg(link)?;
        r.target_link(l).map_err(to_py_err)?;
        let mut states = States::read(n, &[("q", q), ("qd", qd)])?;
        states.output(out)?;
        let [qv, qdv] = states.views();
        states.run_checked_in_core(py, r, &self.ws, "jacobian_dot", &[6, n], |ws, k, out| {
            let jd = jacobian_dot::jacobian_dot(r, ws, qv.row(k), qdv.row(k), l, fr)?;
            write_matrix(jd, out);
            Ok(())
        })
    }

    /// The acceleration [a; α] (6,) of the tool point (or the named link's origin) in the
    /// base frame, J q̈ + J̇ q̇, by one recursive pass.
    #[pyo3(signature = (q, qd, qdd, link = None, out = None))]
    fn tool_acceleration<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        link: Option<&str>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let r = &*self.inner;
        let n = r.n();
        let l = self.link_arg(link)?;
        r.target_link(l).map_err(to_py_err)?;
        let mut states = States::read(n, &[("q", q), ("qd", qd), ("qdd", qdd)])?;
        states.output(out)?;
        let [qv, qdv, qddv] = states.views();
        states.run_checked_in_core(py, r, &self.ws, "tool_acceleration", &[6], |ws, k, out| {
            let (qk, qdk, qddk) = (qv.row(k), qdv.row(k), qddv.row(k));
            let a = tool_acceleration::tool_acceleration(r, ws, qk, qdk, qddk, l)?;
            out.copy_from_slice(a.as_slice());
            Ok(())
        })
    }

    /// The operational-space dynamics (Λ, μ, p) of the tool (or the named link's origin),
    /// Khatib 1987: F = Λ ẍ + μ + p with Λ = (J H⁻¹ Jᵀ)⁻¹, μ = Λ (J H⁻¹ C q̇ − J̇ q̇),
    /// p = Λ J H⁻¹ G, J the base-frame Jacobian's rows selected by `mask` (six booleans or
    /// 0/1 values, true for the rows [vx, vy, vz, ωx, ωy, ωz] of the task; all six by
    /// default; a mask selects rows and does not weigh them, so other numbers are refused).
    /// Near a singularity Λ is a damped inverse: eigenvalues σ of J H⁻¹ Jᵀ below
    /// ε = damping·σ_max are inverted as σ/ε² (exact above, zero for σ = 0), so Λ stays
    /// finite. Shapes (m, m), (m,), (m,) for m task rows; (N, m, m), (N, m), (N, m) for a
    /// batch.
    // damping: the core's task_space_dynamics::DEFAULT_DAMPING, written out for the stubs.
    #[pyo3(signature = (q, qd, link = None, mask = None, damping = 1e-8))]
    fn task_space_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        link: Option<&str>,
        mask: Option<&Bound<'py, PyAny>>,
        damping: f64,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let r = &*self.inner;
        let n = r.n();
        let l = self.link_arg(link)?;
        r.target_link(l).map_err(to_py_err)?;
        let mask = mask_arg(mask)?;
        if !(damping.is_finite() && damping >= 0.0) {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "damping: expected a finite number ≥ 0, got {damping}"
            )));
        }
        let rows_sel: Vec<usize> = (0..6).filter(|&k| mask[k]).collect();
        let m = rows_sel.len();
        let states = States::read(n, &[("q", q), ("qd", qd)])?;
        let [qv, qdv] = states.views();
        let per = m * m + 2 * m;
        let all = states.run(
            py,
            r,
            &self.ws,
            "task_space_dynamics",
            &[per],
            |ws, k, out| {
                let d = task_space_dynamics::task_space_dynamics(
                    r,
                    ws,
                    qv.row(k),
                    qdv.row(k),
                    l,
                    &mask,
                    damping,
                )?;
                for (i, &a) in rows_sel.iter().enumerate() {
                    for (j, &b) in rows_sel.iter().enumerate() {
                        out[i * m + j] = d.lambda[(a, b)];
                    }
                    out[m * m + i] = d.mu[a];
                    out[m * m + m + i] = d.p[a];
                }
                Ok(())
            },
        )?;
        split_parts(py, all, states.rows, &[&[m, m], &[m], &[m]])
    }

    /// The manipulability of the tool (or the named link's origin) at q: `kind="yoshikawa"`
    /// √det(J Jᵀ) (Yoshikawa 1985), `kind="asada"` λ_min/λ_max of the operational-space
    /// inertia Λ (Asada 1983; zero where J has rank below 6), over the base-frame Jacobian's
    /// rows `axes="all"`, `"trans"`, `"rot"` or six booleans (or 0/1), true for the rows
    /// [vx, vy, vz, ωx, ωy, ωz] to use. A float, or shape (N,) for a batch.
    #[pyo3(signature = (q, kind = "yoshikawa", axes = None, link = None))]
    fn manipulability<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        kind: &str,
        axes: Option<&Bound<'py, PyAny>>,
        link: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let r = &*self.inner;
        let kind = ManipulabilityKind::parse(kind).map_err(to_py_err)?;
        let axes = match axes {
            None => TaskAxes::All,
            Some(a) => match a.extract::<String>() {
                Ok(s) => TaskAxes::parse(&s).map_err(to_py_err)?,
                Err(_) => TaskAxes::Rows(mask_arg(Some(a))?),
            },
        };
        let l = self.link_arg(link)?;
        r.target_link(l).map_err(to_py_err)?;
        let states = States::read(r.n(), &[("q", q)])?;
        let [qv] = states.views();
        let out =
            states.run_checked_in_core(py, r, &self.ws, "manipulability", &[], |ws, k, out| {
                out[0] = manipulability::manipulability(r, ws, qv.row(k), l, kind, axes)?;
                Ok(())
            })?;
        Self::scalar_or_array(py, out, states.rows.is_some())
    }
}
