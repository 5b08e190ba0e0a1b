//! `Robot` methods for parameter identification: the inertial-parameter vector and the
//! joint-torque regressor.

use super::arrays::{input, States};
use super::robot::PyRobot;
use super::to_py_err;
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods};
use pyo3::prelude::*;
use robodyn::algorithms::regressor::{regressor_into, regressor_rows};
use robodyn::{physical_consistency, ParameterLayout};

fn layout(friction: bool, motor_inertia: bool) -> ParameterLayout {
    ParameterLayout {
        motor_inertia,
        friction,
    }
}

/// A PhysicalConsistencyWarning for every body of `values` (ten parameters each, body j
/// named by `names[j]`) that changed from `old` and is not physically consistent (bodies
/// given as they were, such as a model loaded with such a tensor, pass quietly).
pub(crate) fn warn_unphysical_bodies(
    py: Python<'_>,
    values: &[f64],
    old: &[f64],
    names: &[String],
) -> PyResult<()> {
    for (j, name) in names.iter().enumerate() {
        let range = 10 * j..10 * j + 10;
        if values[range.clone()] == old[range.clone()] {
            continue;
        }
        if let Err(why) = physical_consistency(&values[range]) {
            let module = py.import("robodyn")?;
            let category = module
                .getattr("PhysicalConsistencyWarning")
                .unwrap_or_else(|_| py.get_type::<pyo3::exceptions::PyUserWarning>().into_any());
            let message = std::ffi::CString::new(format!(
                "pi[{}:{}] (body of joint {name:?}): not a physical body: {why}",
                10 * j,
                10 * j + 10
            ))
            .unwrap_or_default();
            PyErr::warn(py, &category, &message, 1)?;
        }
    }
    Ok(())
}

/// The values of a parameter vector `pi` of p entries (one vector, not a batch).
pub(crate) fn parameter_vector(pi: &Bound<'_, PyAny>, p: usize) -> PyResult<Vec<f64>> {
    let pi_in = input("pi", pi, p)?;
    if let Some(rows) = pi_in.rows {
        return Err(pyo3::exceptions::PyValueError::new_err(format!(
            "pi: expected shape ({p},), got a batch of {rows}"
        )));
    }
    Ok(pi_in.all().to_vec())
}

pub(crate) fn layout_of(friction: bool, motor_inertia: bool) -> ParameterLayout {
    layout(friction, motor_inertia)
}

impl PyRobot {
    /// Y for one state (n, p) or a batch (N, n, p).
    fn regressor_array<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        layout: ParameterLayout,
    ) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, Option<usize>)> {
        let r = &*self.inner;
        let n = r.n();
        let p = layout.count(n);
        let states = States::read(n, &[("q", q), ("qd", qd), ("qdd", qdd)])?;
        let [qv, qdv, qddv] = states.views();
        // One state: regressor_into checks Y for finiteness (and refuses robots with mimic
        // joints). A batch: four states per kernel call, each group of rows of Y checked as it
        // is written.
        let out = states.run_rows(
            py,
            r,
            &self.ws,
            "regressor",
            &[n, p],
            |ws, k, out| regressor_into(r, ws, qv.row(k), qdv.row(k), qddv.row(k), layout, out),
            |start, m, out| {
                let (q, qd, qdd) = (
                    qv.stretch(start, m),
                    qdv.stretch(start, m),
                    qddv.stretch(start, m),
                );
                regressor_rows(r, q, qd, qdd, layout, out)
            },
        )?;
        Ok((out, states.rows))
    }
}

#[pymethods]
impl PyRobot {
    /// The joint limits as rows [lower, upper, velocity, effort], shape (4, n) (±inf where
    /// none), for the pure-Python helpers.
    fn _joint_limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let joints = self.inner.joints();
        let n = joints.len();
        let mut v = vec![0.0; 4 * n];
        for (i, j) in joints.iter().enumerate() {
            let l = &j.limits;
            v[i] = l.lower;
            v[n + i] = l.upper;
            v[2 * n + i] = l.velocity;
            v[3 * n + i] = l.effort;
        }
        PyArray1::from_vec(py, v).reshape(vec![4, n])
    }

    /// The inertial parameters π, shape (10·n [+ n] [+ 2n],): for every body in joint order
    /// [m, m·cx, m·cy, m·cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz] (inertia about the joint frame's
    /// origin, in its axes), then with `motor_inertia=True` the reflected motor inertia G²·Jm
    /// of every joint, then with `friction=True` the viscous coefficients B and the Coulomb
    /// levels Fc of every joint; τ = regressor(q, qd, qdd, friction, motor_inertia) @ π.
    /// A robot with mimic joints is a ValueError naming them: identify the robot loaded with
    /// `mimic=False`, whose bodies these are.
    #[pyo3(signature = (friction = false, motor_inertia = false))]
    fn inertial_parameters<'py>(
        &self,
        py: Python<'py>,
        friction: bool,
        motor_inertia: bool,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let pi = self
            .inner
            .inertial_parameters(layout(friction, motor_inertia))
            .map_err(to_py_err)?;
        Ok(PyArray1::from_slice(py, pi.as_slice()))
    }

    /// A new robot with the inertial parameters `pi`, laid out as `inertial_parameters`
    /// gives them. A negative mass, a first moment without mass, a non-finite value or a
    /// negative motor inertia or friction coefficient is a ValueError; a body whose inertia is
    /// not physically consistent (not positive semi-definite about its centre of mass, or
    /// breaking the triangle inequality) is accepted with a PhysicalConsistencyWarning.
    #[pyo3(signature = (pi, friction = false, motor_inertia = false))]
    fn with_inertial_parameters(
        &self,
        py: Python<'_>,
        pi: &Bound<'_, PyAny>,
        friction: bool,
        motor_inertia: bool,
    ) -> PyResult<PyRobot> {
        let l = layout(friction, motor_inertia);
        let n = self.inner.n();
        let p = l.count(n);
        let values = parameter_vector(pi, p)?;
        let old = self.inner.inertial_parameters(l).map_err(to_py_err)?;
        let robot = (*self.inner)
            .clone()
            .with_inertial_parameters(&values, l)
            .map_err(to_py_err)?;
        warn_unphysical_bodies(py, &values, old.as_slice(), &robot.joint_names())?;
        Ok(self.derived(robot))
    }

    /// The joint-torque regressor Y(q, q̇, q̈): τ = Y @ π with π = inertial_parameters(friction,
    /// motor_inertia) (τ of inverse_dynamics(q, qd, qdd, friction=friction), the Coulomb term
    /// taken symmetric). Shape (n, p), or (N, n, p) for a batch; computed by a recursion over
    /// the tree (one forward pass, then each body's regressor projected on its ancestors' axes).
    #[pyo3(signature = (q, qd, qdd, friction = false, motor_inertia = false))]
    fn regressor<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        friction: bool,
        motor_inertia: bool,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        Ok(self
            .regressor_array(py, q, qd, qdd, layout(friction, motor_inertia))?
            .0)
    }

    /// The regressors of a batch stacked for least squares: shape (N·n, p), rows k·n .. k·n + n
    /// being Y of state k (a single state gives (n, p)); τ stacked the same way is
    /// `tau.reshape(-1)`.
    #[pyo3(signature = (q, qd, qdd, friction = false, motor_inertia = false))]
    fn regressor_stack<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        friction: bool,
        motor_inertia: bool,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let l = layout(friction, motor_inertia);
        let n = self.inner.n();
        let p = l.count(n);
        let (y, rows) = self.regressor_array(py, q, qd, qdd, l)?;
        match rows {
            None => Ok(y),
            Some(m) => y.reshape(vec![m * n, p]),
        }
    }
}
