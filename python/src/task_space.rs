//! Robot's task-space methods: J̇, the tool acceleration.

use super::arrays::{checked, common_rows, input, run_batched, write_matrix};
use super::robot::PyRobot;
use super::to_py_err;
use numpy::PyArrayDyn;
use pyo3::prelude::*;
use robodyn::algorithms::{jacobian_dot, tool_acceleration};
use robodyn::JacobianFrame;

#[pymethods]
impl PyRobot {
    /// J̇(q, q̇), the time derivative of the geometric Jacobian (6×n, rows [v; ω]) of the
    /// tool (or the named link's origin); `frame="base"` or `"tool"` as in `jacobian`.
    #[pyo3(signature = (q, qd, frame = "base", link = None))]
    fn jacobian_dot<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        frame: &str,
        link: Option<&str>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let r = &*self.inner;
        let n = r.n();
        let fr = JacobianFrame::parse(frame).map_err(to_py_err)?;
        let l = self.link_arg(link)?;
        r.target_link(l).map_err(to_py_err)?;
        let (qi, qdi) = (input("q", q, n)?, input("qd", qd, n)?);
        let rows = common_rows(&[("q", &qi), ("qd", &qdi)])?;
        let (qv, qdv) = (qi.rows_view(), qdi.rows_view());
        checked(
            "jacobian_dot",
            &[("q", &qi), ("qd", &qdi)],
            run_batched(py, r, &self.ws, rows, &[6, n], |ws, k, out| {
                let jd = jacobian_dot::jacobian_dot(r, ws, qv.row(k), qdv.row(k), l, fr)?;
                write_matrix(jd, out);
                Ok(())
            }),
        )
    }

    /// The acceleration [a; α] (6,) of the tool point (or the named link's origin) in the
    /// base frame, J q̈ + J̇ q̇, by one recursive pass.
    #[pyo3(signature = (q, qd, qdd, link = None))]
    fn tool_acceleration<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        link: Option<&str>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let r = &*self.inner;
        let n = r.n();
        let l = self.link_arg(link)?;
        r.target_link(l).map_err(to_py_err)?;
        let (qi, qdi, qddi) = (
            input("q", q, n)?,
            input("qd", qd, n)?,
            input("qdd", qdd, n)?,
        );
        let inputs = [("q", &qi), ("qd", &qdi), ("qdd", &qddi)];
        let rows = common_rows(&inputs)?;
        let (qv, qdv, qddv) = (qi.rows_view(), qdi.rows_view(), qddi.rows_view());
        checked(
            "tool_acceleration",
            &inputs,
            run_batched(py, r, &self.ws, rows, &[6], |ws, k, out| {
                let a = tool_acceleration::tool_acceleration(
                    r,
                    ws,
                    qv.row(k),
                    qdv.row(k),
                    qddv.row(k),
                    l,
                )?;
                out.copy_from_slice(a.as_slice());
                Ok(())
            }),
        )
    }
}
