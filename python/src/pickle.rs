//! Pickling and copying: `__reduce__` of every class gives `(_restore, (kind, format,
//! data))`, `data` being the core value in its serde form (postcard). A robot's form is
//! the recipe it was built from, so that unpickling rebuilds it. `format` is the version
//! of this arrangement; a pickle of a newer one is refused by number.

use super::cartesian::PyOperationalSpace;
use super::dh::PyDHLink;
use super::robot::PyRobot;
use super::simulation::{
    restore_controller, PyComputedTorque, PyPdGravity, PySimulationResult, PyTrajectory,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyTuple};
use serde::de::DeserializeOwned;
use serde::Serialize;

/// The version of the pickled form that this module writes, and the newest it reads.
pub(crate) const PICKLE_FORMAT: u32 = 1;

/// `(robodyn._robodyn._restore, (kind, PICKLE_FORMAT, data))` for `value`.
pub(crate) fn reduce<'py, T: Serialize>(
    py: Python<'py>,
    kind: &'static str,
    value: &T,
) -> PyResult<Bound<'py, PyTuple>> {
    let data = postcard::to_allocvec(value)
        .map_err(|e| PyValueError::new_err(format!("{kind}: cannot serialise: {e}")))?;
    let restore = py.import("robodyn._robodyn")?.getattr("_restore")?;
    let args = (kind, PICKLE_FORMAT, PyBytes::new(py, &data)).into_pyobject(py)?;
    PyTuple::new(py, [restore, args.into_any()])
}

/// A robot's `__reduce__`: as [`reduce`], with a fourth argument `True` for a robot that
/// loads without physical-consistency warnings (a built-in model).
pub(crate) fn reduce_robot<'py>(
    py: Python<'py>,
    robot: &robodyn::Robot,
    quiet: bool,
) -> PyResult<Bound<'py, PyTuple>> {
    let r = reduce(py, "Robot", robot)?;
    if !quiet {
        return Ok(r);
    }
    let args = r.get_item(1)?;
    let args = (
        args.get_item(0)?,
        args.get_item(1)?,
        args.get_item(2)?,
        true,
    );
    PyTuple::new(py, [r.get_item(0)?, args.into_pyobject(py)?.into_any()])
}

pub(crate) fn load<T: DeserializeOwned>(kind: &str, data: &[u8]) -> PyResult<T> {
    postcard::from_bytes(data).map_err(|e| {
        PyValueError::new_err(format!(
            "{kind}: the pickled data is not a valid {kind}: {e}"
        ))
    })
}

/// A robot: its serialised form starts with the number of its format, checked first
/// (postcard does not carry the message of the core's own check).
fn load_robot(data: &[u8]) -> PyResult<robodyn::Robot> {
    if let Ok((format, _)) = postcard::take_from_bytes::<u32>(data) {
        if format == 0 || format > robodyn::SERDE_FORMAT {
            return Err(PyValueError::new_err(format!(
                "robot: serialised in format {format}, but robodyn {} reads formats 1 to {}; \
                 unpickle it with a newer robodyn",
                env!("CARGO_PKG_VERSION"),
                robodyn::SERDE_FORMAT
            )));
        }
    }
    load("Robot", data)
}

/// Rebuilds a pickled robodyn object: `kind` is its class name, `format` the version of
/// the pickled form, `data` its serialised value; `quiet` a robot that loads without
/// physical-consistency warnings (others warn again, as when they were first loaded).
#[pyfunction]
#[pyo3(signature = (kind, format, data, quiet = false))]
pub(crate) fn _restore(
    py: Python<'_>,
    kind: &str,
    format: u32,
    data: &[u8],
    quiet: bool,
) -> PyResult<Py<PyAny>> {
    if format == 0 || format > PICKLE_FORMAT {
        return Err(PyValueError::new_err(format!(
            "{kind}: pickled in format {format}, but robodyn {} reads pickle formats 1 to \
             {PICKLE_FORMAT}; unpickle it with a newer robodyn",
            env!("CARGO_PKG_VERSION")
        )));
    }
    Ok(match kind {
        "Robot" => {
            let robot = load_robot(data)?;
            let robot = if quiet {
                PyRobot::builtin(robot)
            } else {
                // As when it was first built: an inconsistent inertia is said again.
                super::urdf::warn_findings(py, &robot.check_physical())?;
                PyRobot::wrap(robot)
            };
            robot.into_pyobject(py)?.into_any().unbind()
        }
        "DHLink" => PyDHLink {
            inner: load(kind, data)?,
        }
        .into_pyobject(py)?
        .into_any()
        .unbind(),
        "Trajectory" => PyTrajectory {
            inner: load(kind, data)?,
        }
        .into_pyobject(py)?
        .into_any()
        .unbind(),
        "CartesianTrajectory" => super::cartesian::PyCartesianTrajectory {
            inner: load(kind, data)?,
        }
        .into_pyobject(py)?
        .into_any()
        .unbind(),
        "OperationalSpace" => restore_controller::<PyOperationalSpace>(py, data)?,
        "ComputedTorque" => restore_controller::<PyComputedTorque>(py, data)?,
        "PDGravity" => restore_controller::<PyPdGravity>(py, data)?,
        "SimulationResult" => PySimulationResult::from_simulation(load(kind, data)?)
            .into_pyobject(py)?
            .into_any()
            .unbind(),
        other => {
            return Err(PyValueError::new_err(format!(
                "kind: expected one of Robot, DHLink, Trajectory, CartesianTrajectory, \
                 ComputedTorque, PDGravity, OperationalSpace, SimulationResult, got {other:?}"
            )))
        }
    })
}
