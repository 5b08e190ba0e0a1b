//! The Cartesian straight-line trajectory and the operational-space controller.

use super::arrays::{pose_arg, vector_arg, write_pose};
use super::robot::PyRobot;
use super::simulation::{gains_arg, py_controller, real_scalar, row_vector};
use super::to_py_err;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use robodyn::control::OperationalSpace;
use robodyn::trajectory::CartesianTrajectory;

/// A straight line of the tool between two poses: the position along the segment, the
/// orientation along the shortest arc (slerp), both with quintic time scaling
/// s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, τ = t/duration (at rest at both ends, holding its end poses
/// outside [0, duration]). `sample(t)` gives the pose (4×4), the twist [v; ω] and the
/// acceleration [a; α] (6,), base frame, rows as in `Robot.jacobian`.
#[pyclass(frozen, name = "CartesianTrajectory", module = "robodyn.trajectory")]
pub struct PyCartesianTrajectory {
    pub(crate) inner: CartesianTrajectory,
}

fn required_pose(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<robodyn::Pose> {
    pose_arg(name, Some(obj))?.ok_or_else(|| {
        PyValueError::new_err(format!(
            "{name}: expected a 4×4 homogeneous transform, got None"
        ))
    })
}

fn pose_array<'py>(py: Python<'py>, p: &robodyn::Pose) -> PyResult<Bound<'py, PyAny>> {
    let mut out = vec![0.0; 16];
    write_pose(p, &mut out);
    Ok(PyArray1::from_vec(py, out).reshape([4, 4])?.into_any())
}

#[pymethods]
impl PyCartesianTrajectory {
    #[new]
    fn new(start: &Bound<'_, PyAny>, end: &Bound<'_, PyAny>, duration: f64) -> PyResult<Self> {
        let (a, b) = (required_pose("start", start)?, required_pose("end", end)?);
        CartesianTrajectory::new(&a, &b, duration)
            .map(|inner| PyCartesianTrajectory { inner })
            .map_err(to_py_err)
    }

    /// The start pose (4×4).
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pose_array(py, self.inner.start())
    }

    /// The end pose (4×4).
    #[getter]
    fn end<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pose_array(py, self.inner.end())
    }

    /// The time at which the line ends.
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// (T, twist, acceleration) at `t`: shapes (4, 4), (6,), (6,) for a scalar t and
    /// (m, 4, 4), (m, 6), (m, 6) for an array of m times.
    fn sample<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyTuple>> {
        let (times, scalar) = match real_scalar("t", t)? {
            Some(x) => (vec![x], true),
            None => (row_vector("t", t)?, false),
        };
        robodyn::check_finite("t", &times).map_err(to_py_err)?;
        let m = times.len();
        let (mut poses, mut twists, mut accs) =
            (vec![0.0; 16 * m], vec![0.0; 6 * m], vec![0.0; 6 * m]);
        for (k, &tk) in times.iter().enumerate() {
            let (p, v, a) = self.inner.sample(tk).map_err(to_py_err)?;
            write_pose(&p, &mut poses[16 * k..16 * (k + 1)]);
            twists[6 * k..6 * (k + 1)].copy_from_slice(v.as_slice());
            accs[6 * k..6 * (k + 1)].copy_from_slice(a.as_slice());
        }
        let (poses, twists, accs) = (
            PyArray1::from_vec(py, poses),
            PyArray1::from_vec(py, twists),
            PyArray1::from_vec(py, accs),
        );
        if scalar {
            PyTuple::new(
                py,
                [
                    poses.reshape([4, 4])?.into_any(),
                    twists.into_any(),
                    accs.into_any(),
                ],
            )
        } else {
            PyTuple::new(
                py,
                [
                    poses.reshape([m, 4, 4])?.into_any(),
                    twists.reshape([m, 6])?.into_any(),
                    accs.reshape([m, 6])?.into_any(),
                ],
            )
        }
    }

    /// Pickling and copying.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        super::pickle::reduce(py, "CartesianTrajectory", &self.inner)
    }

    fn __repr__(&self) -> String {
        let (a, b) = (self.inner.start().trans, self.inner.end().trans);
        format!(
            "CartesianTrajectory(from ({:.4}, {:.4}, {:.4}) to ({:.4}, {:.4}, {:.4}) in {} s)",
            a.x,
            a.y,
            a.z,
            b.x,
            b.y,
            b.z,
            self.inner.duration()
        )
    }
}

/// Khatib's (1987) operational-space controller tracking a `CartesianTrajectory` with the
/// tool (or the named link's origin): F = Λ(ẍ_d + K_d ė + K_p e) + μ + p,
/// e = [p_d − p; log(R_d Rᵀ)], τ = Jᵀ F + N τ₀ with the dynamically consistent null-space
/// projector N = 1 − Jᵀ J̄ᵀ, J̄ = H⁻¹ Jᵀ Λ, and the posture torque
/// τ₀ = H (K_p,null (q_null − q) − K_d,null q̇) + C q̇ + G (which moves a redundant arm in
/// its null space only). `kp`, `kd`: one gain or six (rows [x, y, z, ωx, ωy, ωz]);
/// `q_null` default: the middle of the joint limits; `kp_null`, `kd_null`: one gain or
/// one per joint. `robot` is the controller's model of the plant.
#[pyclass(frozen, name = "OperationalSpace", module = "robodyn.control")]
pub struct PyOperationalSpace {
    pub(crate) inner: OperationalSpace,
}

#[pymethods]
impl PyOperationalSpace {
    #[new]
    #[pyo3(signature = (robot, trajectory, kp, kd, q_null = None, kp_null = None, kd_null = None, link = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        robot: PyRef<'_, PyRobot>,
        trajectory: PyRef<'_, PyCartesianTrajectory>,
        kp: &Bound<'_, PyAny>,
        kd: &Bound<'_, PyAny>,
        q_null: Option<&Bound<'_, PyAny>>,
        kp_null: Option<&Bound<'_, PyAny>>,
        kd_null: Option<&Bound<'_, PyAny>>,
        link: Option<&str>,
    ) -> PyResult<Self> {
        let n = robot.inner.n();
        let l = robot.link_arg(link)?;
        let q = q_null
            .filter(|o| !o.is_none())
            .map(|o| vector_arg("q_null", o, n))
            .transpose()?;
        let gain = |name: &str, o: Option<&Bound<'_, PyAny>>, default: f64| match o {
            Some(o) if !o.is_none() => gains_arg(name, o),
            _ => Ok(vec![default]),
        };
        let inner = OperationalSpace::new(
            robot.inner.clone(),
            trajectory.inner.clone(),
            &gains_arg("kp", kp)?,
            &gains_arg("kd", kd)?,
            q.as_deref(),
            &gain("kp_null", kp_null, DEFAULT_KP_NULL)?,
            &gain("kd_null", kd_null, DEFAULT_KD_NULL)?,
            l,
        )
        .map_err(to_py_err)?;
        Ok(PyOperationalSpace { inner })
    }
}

py_controller!(PyOperationalSpace, OperationalSpace, "OperationalSpace");

/// The posture gains when none are given (1/s² and 1/s: a slow, well-damped self-motion).
const DEFAULT_KP_NULL: f64 = 10.0;
const DEFAULT_KD_NULL: f64 = 5.0;

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCartesianTrajectory>()?;
    m.add_class::<PyOperationalSpace>()
}
