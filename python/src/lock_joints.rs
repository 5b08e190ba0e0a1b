//! Reduced models: `Robot.lock_joints`.

use super::robot::PyRobot;
use super::to_py_err;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

/// The names argument: one joint name or a sequence of them, each a joint of the robot,
/// none repeated.
fn names_arg(names: &Bound<'_, PyAny>, known: &[String]) -> PyResult<Vec<String>> {
    let list: Vec<String> = if let Ok(s) = names.cast::<PyString>() {
        vec![s.extract::<String>()?]
    } else {
        names.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "names: expected a joint name or a sequence of joint names, got {}",
                names
                    .get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_default()
            ))
        })?
    };
    for (k, name) in list.iter().enumerate() {
        if !known.contains(name) {
            return Err(PyValueError::new_err(format!(
                "names: expected joint names of the robot, {known:?}; got {name:?}"
            )));
        }
        if list[..k].contains(name) {
            return Err(PyValueError::new_err(format!(
                "names: expected each joint once, got {name:?} twice"
            )));
        }
    }
    Ok(list)
}

/// The full-length joint vector with the locked joints' values from `q`: None (zeros), a
/// dict by joint name (the names locked, each once), or a sequence in the order of `names`.
fn locked_values(
    q: Option<&Bound<'_, PyAny>>,
    names: &[String],
    known: &[String],
) -> PyResult<Vec<f64>> {
    let mut full = vec![0.0; known.len()];
    let index = |name: &str| known.iter().position(|k| k == name).expect("checked");
    let Some(q) = q.filter(|q| !q.is_none()) else {
        return Ok(full);
    };
    let finite = |name: &str, v: f64| -> PyResult<f64> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(PyValueError::new_err(format!(
                "q: expected a finite value for joint {name:?}, got {v}"
            )))
        }
    };
    if let Ok(d) = q.cast::<PyDict>() {
        for (key, value) in d.iter() {
            let key: String = key.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "q: expected joint names as keys, got {}",
                    key.repr().map(|r| r.to_string()).unwrap_or_default()
                ))
            })?;
            if !names.contains(&key) {
                return Err(PyValueError::new_err(format!(
                    "q: expected values for the locked joints {names:?} only, got one for {key:?}"
                )));
            }
            let v: f64 = value.extract().map_err(|_| {
                PyTypeError::new_err(format!("q: expected a number for joint {key:?}"))
            })?;
            full[index(&key)] = finite(&key, v)?;
        }
        return Ok(full);
    }
    let values = super::arrays::vector_arg("q", q, names.len())?;
    for (name, v) in names.iter().zip(values) {
        full[index(name)] = v;
    }
    Ok(full)
}

#[pymethods]
impl PyRobot {
    /// A reduced robot with the joints `names` locked: each becomes a fixed joint at its
    /// value in `q` — a dict by joint name, or a sequence in the order of `names`; zero for
    /// a joint not given (and for all when `q` is None). The locked bodies merge into their
    /// parents' (Pinocchio's `buildReducedModel` does the same); the other joints keep their
    /// order, limits, friction and drives; every link keeps its name and frame, and the tool
    /// stays where it was. The reduced model's kinematics and dynamics are the full model's
    /// with the locked joints held at q (and at rest): H_red = H[f, f], τ_red = τ[f] for the
    /// free joints f. The base pose is folded into the root joints' placements. On a robot
    /// with mimic joints, `names` are its coordinates, and the joints that follow a locked
    /// joint are locked with it at their coupled positions; the other couplings stay.
    #[pyo3(signature = (names, q = None))]
    pub(crate) fn lock_joints(
        &self,
        names: &Bound<'_, PyAny>,
        q: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let known = self.inner.joint_names();
        let names = names_arg(names, &known)?;
        let full = locked_values(q, &names, &known)?;
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        let robot = self
            .inner
            .lock_joints(&refs, Some(&full))
            .map_err(to_py_err)?;
        Ok(self.derived(robot))
    }
}
