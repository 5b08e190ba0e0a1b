//! Python bindings (pyo3): thin wrappers that convert numpy arrays, call the core and
//! convert back. Errors cross the boundary in one place ([`to_py_err`]); batches release
//! the GIL and run on all cores.

mod arrays;
mod cartesian;
mod centroidal;
mod contact;
mod derivatives;
mod dh;
mod ffi;
mod floating;
mod identification;
mod inverse_kinematics;
mod lock_joints;
mod pickle;
mod robot;
mod simulation;
mod task_space;
mod teaching;
mod urdf;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A core error as a Python exception: MemoryError for a result too large for the
/// machine, else ValueError (its message names argument, expected, received).
pub(crate) fn to_py_err(e: robodyn::Error) -> PyErr {
    match e {
        robodyn::Error::OutOfMemory { .. } => {
            pyo3::exceptions::PyMemoryError::new_err(e.to_string())
        }
        e => PyValueError::new_err(e.to_string()),
    }
}

/// Sets the number of threads of batched calls in this process (1: on the calling thread).
/// Overrides the environment variable ROBODYN_NUM_THREADS.
#[pyfunction]
fn set_num_threads(n: i64) -> PyResult<()> {
    if n < 1 {
        return Err(PyValueError::new_err(format!(
            "n: expected a positive number of threads, got {n}"
        )));
    }
    robodyn::threads::set_num_threads(n as usize).map_err(to_py_err)
}

/// The number of threads the next batched call will use: set_num_threads, else the
/// environment variable ROBODYN_NUM_THREADS (read at first use), else the number of cores.
#[pyfunction]
fn get_num_threads() -> PyResult<usize> {
    robodyn::threads::num_threads().map_err(to_py_err)
}

/// The instruction set the kernels run with on this CPU, chosen at the first call from
/// what the CPU supports: "avx2+fma" (also on AVX-512 CPUs) or "baseline" (the environment variable
/// ROBODYN_CPU can cap it).
#[pyfunction]
fn cpu_features() -> &'static str {
    robodyn::cpu_path().as_str()
}

/// The registry key of `robot` (a Robot or FloatingRobot) for robodyn.jax's XLA custom
/// calls, which find the robot by it (registered on first use, kept for the process).
#[pyfunction]
fn _ffi_register(robot: &Bound<'_, PyAny>) -> PyResult<usize> {
    if let Ok(r) = robot.cast::<robot::PyRobot>() {
        return Ok(ffi::register_fixed(&r.get().inner));
    }
    if let Ok(r) = robot.cast::<floating::PyFloatingRobot>() {
        return Ok(ffi::register_floating(&r.get().inner));
    }
    Err(pyo3::exceptions::PyTypeError::new_err(
        "robot: expected a robodyn.Robot or robodyn.FloatingRobot",
    ))
}

/// The address of the XLA FFI handler of robodyn.jax's values (for jax.ffi.pycapsule).
#[pyfunction]
fn _ffi_value_handler() -> usize {
    ffi::value_handler_address()
}

/// The address of the XLA FFI handler of robodyn.jax's values with their partials.
#[pyfunction]
fn _ffi_partials_handler() -> usize {
    ffi::partials_handler_address()
}

#[pymodule]
fn _robodyn(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(cpu_features, m)?)?;
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<dh::PyDHLink>()?;
    m.add_function(wrap_pyfunction!(set_num_threads, m)?)?;
    m.add_function(wrap_pyfunction!(pickle::_restore, m)?)?;
    m.add_function(wrap_pyfunction!(get_num_threads, m)?)?;
    m.add_function(wrap_pyfunction!(_ffi_register, m)?)?;
    m.add_function(wrap_pyfunction!(_ffi_value_handler, m)?)?;
    m.add_function(wrap_pyfunction!(_ffi_partials_handler, m)?)?;
    robot::register_models(m)?;
    simulation::register(m)?;
    urdf::register(m)?;
    inverse_kinematics::register(m)?;
    cartesian::register(m)?;
    floating::register(m)?;
    Ok(())
}
