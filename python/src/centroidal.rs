//! Robot's centre-of-mass and centroidal-momentum methods.

use super::arrays::{write_matrix, States};
use super::robot::PyRobot;
use numpy::PyArrayDyn;
use pyo3::prelude::*;
use robodyn::algorithms::centroidal;

#[pymethods]
impl PyRobot {
    /// The centre of mass c (3,) of the bodies the joints carry, in the base frame (links
    /// fixed to the base never move and are left out, as Pinocchio's `centerOfMass` leaves
    /// out its world's inertia); (N, 3) for a batch. A robot whose joints carry no mass is a
    /// ValueError.
    #[pyo3(signature = (q, out = None))]
    fn center_of_mass<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let r = &*self.inner;
        let mut states = States::read(r.n(), &[("q", q)])?;
        states.output(out)?;
        let [qv] = states.views();
        states.run_checked_in_core(py, r, &self.ws, "center_of_mass", &[3], |ws, k, out| {
            let c = centroidal::center_of_mass(r, ws, qv.row(k))?;
            out.copy_from_slice(c.as_slice());
            Ok(())
        })
    }

    /// J_c = ∂c/∂q, the Jacobian of the centre of mass (3×n, base frame): ċ = J_c q̇
    /// (Pinocchio's `jacobianCenterOfMass`); (N, 3, n) for a batch.
    #[pyo3(signature = (q, out = None))]
    fn com_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let r = &*self.inner;
        let n = r.n();
        let mut states = States::read(n, &[("q", q)])?;
        states.output(out)?;
        let [qv] = states.views();
        states.run_checked_in_core(py, r, &self.ws, "com_jacobian", &[3, n], |ws, k, out| {
            write_matrix(centroidal::com_jacobian(r, ws, qv.row(k))?, out);
            Ok(())
        })
    }

    /// The centroidal momentum matrix A_g (6×n, Orin, Goswami & Lee 2013): h_g = A_g q̇ is
    /// the momentum of the robot, rows [linear; angular about the centre of mass], base axes
    /// (Pinocchio's `ccrba`); (N, 6, n) for a batch.
    #[pyo3(signature = (q, out = None))]
    fn centroidal_momentum_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let r = &*self.inner;
        let n = r.n();
        let mut states = States::read(n, &[("q", q)])?;
        states.output(out)?;
        let [qv] = states.views();
        let name = "centroidal_momentum_matrix";
        states.run_checked_in_core(py, r, &self.ws, name, &[6, n], |ws, k, out| {
            write_matrix(
                centroidal::centroidal_momentum_matrix(r, ws, qv.row(k))?,
                out,
            );
            Ok(())
        })
    }

    /// The centroidal momentum h_g = A_g q̇ (6,): [linear; angular about the centre of
    /// mass], base axes (Pinocchio's `computeCentroidalMomentum`); (N, 6) for a batch.
    #[pyo3(signature = (q, qd, out = None))]
    fn centroidal_momentum<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let r = &*self.inner;
        let n = r.n();
        let mut states = States::read(n, &[("q", q), ("qd", qd)])?;
        states.output(out)?;
        let [qv, qdv] = states.views();
        states.run(
            py,
            r,
            &self.ws,
            "centroidal_momentum",
            &[6],
            |ws, k, out| {
                let a = centroidal::centroidal_momentum_matrix(r, ws, qv.row(k))?;
                let qd = qdv.row(k);
                for (row, o) in out.iter_mut().enumerate() {
                    *o = (0..n).map(|j| a[(row, j)] * qd[j]).sum();
                }
                Ok(())
            },
        )
    }

    /// Ȧ_g (6×n), the time derivative of the centroidal momentum matrix along q̇
    /// (Pinocchio's `dccrba`): ḣ_g = A_g q̈ + Ȧ_g q̇; (N, 6, n) for a batch.
    #[pyo3(signature = (q, qd, out = None))]
    fn centroidal_momentum_matrix_dot<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let r = &*self.inner;
        let n = r.n();
        let mut states = States::read(n, &[("q", q), ("qd", qd)])?;
        states.output(out)?;
        let [qv, qdv] = states.views();
        let name = "centroidal_momentum_matrix_dot";
        states.run_checked_in_core(py, r, &self.ws, name, &[6, n], |ws, k, out| {
            let (q, qd) = (qv.row(k), qdv.row(k));
            write_matrix(
                centroidal::centroidal_momentum_matrix_dot(r, ws, q, qd)?,
                out,
            );
            Ok(())
        })
    }
}
