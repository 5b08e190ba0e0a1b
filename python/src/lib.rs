//! Python bindings (pyo3): thin wrappers that convert numpy arrays, call the core and
//! convert back. Errors cross the boundary in one place ([`to_py_err`]); batches release
//! the GIL and run on all cores.

mod arrays;
mod dh;
mod robot;
mod simulation;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A core error as a Python ValueError (its message names argument, expected, received).
pub(crate) fn to_py_err(e: robodyn::Error) -> PyErr {
    PyValueError::new_err(e.to_string())
}

#[pymodule]
fn _robodyn(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<dh::PyDHLink>()?;
    robot::register_models(m)?;
    simulation::register(m)?;
    Ok(())
}
