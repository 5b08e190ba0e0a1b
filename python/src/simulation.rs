//! Trajectories, controllers and simulation.

use super::arrays::{input, real_array, vector_arg};
use super::robot::PyRobot;
use super::to_py_err;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use robodyn::control::{ComputedTorque, Controller, PdGravity};
use robodyn::simulate::{simulate, Integrator, Simulation, SimulationOptions, TorqueSource};
use robodyn::trajectory::Trajectory;

/// A joint-space trajectory; `sample(t)` gives (q, qd, qdd) for a time or an array of times.
#[pyclass(frozen, name = "Trajectory", module = "robodyn.trajectory")]
pub struct PyTrajectory {
    pub(crate) inner: Trajectory,
}

#[pymethods]
impl PyTrajectory {
    /// Number of joints.
    #[getter]
    fn n(&self) -> usize {
        self.inner.n()
    }

    /// The time at which the trajectory ends (it holds its end point after).
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// (q, qd, qdd) at `t`: arrays (n,) for a scalar t, (len(t), n) for an array.
    fn sample<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyTuple>> {
        let n = self.inner.n();
        if let Some(x) = real_scalar("t", t)? {
            if !x.is_finite() {
                return Err(PyValueError::new_err(format!(
                    "t: expected a finite time, got {x}"
                )));
            }
            let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            self.inner
                .sample_into(x, &mut q, &mut qd, &mut qdd)
                .map_err(to_py_err)?;
            return PyTuple::new(
                py,
                [
                    PyArray1::from_vec(py, q),
                    PyArray1::from_vec(py, qd),
                    PyArray1::from_vec(py, qdd),
                ],
            );
        }
        let times: Vec<f64> = row_vector("t", t)?;
        robodyn::check_finite("t", &times).map_err(to_py_err)?;
        let m = times.len();
        let (mut q, mut qd, mut qdd) = (vec![0.0; m * n], vec![0.0; m * n], vec![0.0; m * n]);
        for (k, &tk) in times.iter().enumerate() {
            let r = k * n..(k + 1) * n;
            let (a, b, c) = (&mut q[r.clone()], &mut qd[r.clone()], &mut qdd[r]);
            self.inner.sample_into(tk, a, b, c).map_err(to_py_err)?;
        }
        let shape = [m, n];
        let to = |v: Vec<f64>| PyArray1::from_vec(py, v).reshape(shape);
        PyTuple::new(py, [to(q)?, to(qd)?, to(qdd)?])
    }

    /// Pickling and copying.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        super::pickle::reduce(py, "Trajectory", &self.inner)
    }

    fn __repr__(&self) -> String {
        let kind = match &self.inner {
            Trajectory::Quintic { .. } => "quintic",
            Trajectory::Trapezoidal { .. } => "trapezoidal",
            Trajectory::ViaPoints { .. } => "via points",
            _ => "trajectory",
        };
        format!(
            "Trajectory({kind}, n={}, duration={})",
            self.inner.n(),
            self.inner.duration()
        )
    }
}

pub(crate) fn row_vector(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let v: Vec<f64> = real_array(name, obj)?
        .call_method1("astype", ("float64",))
        .and_then(|a| a.call_method0("tolist"))
        .and_then(|l| l.extract())
        .map_err(|_| PyValueError::new_err(format!("{name}: expected a 1-D sequence of floats")))?;
    robodyn::check_finite(name, &v).map_err(to_py_err)?;
    Ok(v)
}

/// A quintic rest-to-rest trajectory; see robodyn.trajectory.quintic.
#[pyfunction]
fn _quintic(q0: &Bound<'_, PyAny>, q1: &Bound<'_, PyAny>, duration: f64) -> PyResult<PyTrajectory> {
    let (a, b) = (row_vector("q0", q0)?, row_vector("q1", q1)?);
    Trajectory::quintic(&a, &b, duration)
        .map(|inner| PyTrajectory { inner })
        .map_err(to_py_err)
}

/// A trapezoidal velocity profile; see robodyn.trajectory.trapezoidal.
#[pyfunction]
fn _trapezoidal(
    q0: &Bound<'_, PyAny>,
    q1: &Bound<'_, PyAny>,
    duration: f64,
    blend: f64,
) -> PyResult<PyTrajectory> {
    let (a, b) = (row_vector("q0", q0)?, row_vector("q1", q1)?);
    Trajectory::trapezoidal(&a, &b, duration, blend)
        .map(|inner| PyTrajectory { inner })
        .map_err(to_py_err)
}

/// Quintic segments through via points; see robodyn.trajectory.via_points.
#[pyfunction]
fn _via_points(points: Vec<Vec<f64>>, times: Vec<f64>) -> PyResult<PyTrajectory> {
    Trajectory::via_points(&points, &times)
        .map(|inner| PyTrajectory { inner })
        .map_err(to_py_err)
}

/// A float that is not a bool (True would otherwise read as 1.0).
pub(crate) fn real_scalar(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(pyo3::exceptions::PyTypeError::new_err(format!(
            "{name}: expected a real number, got a bool"
        )));
    }
    Ok(obj.extract::<f64>().ok())
}

pub(crate) fn gains_arg(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    if let Some(x) = real_scalar(name, obj)? {
        return Ok(vec![x]);
    }
    row_vector(name, obj)
}

/// Computed-torque control: τ = H(q)(q̈_d + K_d ė + K_p e) + C(q,q̇)q̇ + G(q), e = q_d − q,
/// with `robot` as the controller's model (which may differ from the simulated plant).
#[pyclass(frozen, name = "ComputedTorque", module = "robodyn.control")]
pub struct PyComputedTorque {
    pub(crate) inner: ComputedTorque,
}

#[pymethods]
impl PyComputedTorque {
    #[new]
    fn new(
        robot: PyRef<'_, PyRobot>,
        trajectory: PyRef<'_, PyTrajectory>,
        kp: &Bound<'_, PyAny>,
        kd: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let inner = ComputedTorque::new(
            robot.inner.clone(),
            trajectory.inner.clone(),
            &gains_arg("kp", kp)?,
            &gains_arg("kd", kd)?,
        )
        .map_err(to_py_err)?;
        Ok(PyComputedTorque { inner })
    }
}

py_controller!(PyComputedTorque, ComputedTorque, "ComputedTorque");

/// PD control with gravity compensation: τ = K_p(q_ref − q) − K_d q̇ + G(q).
#[pyclass(frozen, name = "PDGravity", module = "robodyn.control")]
pub struct PyPdGravity {
    pub(crate) inner: PdGravity,
}

#[pymethods]
impl PyPdGravity {
    #[new]
    fn new(
        robot: PyRef<'_, PyRobot>,
        q_ref: &Bound<'_, PyAny>,
        kp: &Bound<'_, PyAny>,
        kd: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let n = robot.inner.n();
        let q = vector_arg("q_ref", q_ref, n)?;
        let inner = PdGravity::new(
            robot.inner.clone(),
            &q,
            &gains_arg("kp", kp)?,
            &gains_arg("kd", kd)?,
        )
        .map_err(to_py_err)?;
        Ok(PyPdGravity { inner })
    }
}

py_controller!(PyPdGravity, PdGravity, "PDGravity");

/// A Python controller class: a frozen wrapper of a core [`Controller`], pickled under
/// `KIND` (its class name). [`py_controller!`] implements it and the methods every
/// controller has; a controller class states only its constructor and its docs.
pub(crate) trait PyController:
    pyo3::PyClass<Frozen = pyo3::pyclass::boolean_struct::True>
    + Into<pyo3::PyClassInitializer<Self>>
    + Sync
{
    type Inner: Controller + serde::Serialize + serde::de::DeserializeOwned;
    /// The class name, also the kind of its pickled form.
    const KIND: &'static str;
    fn inner(&self) -> &Self::Inner;
    fn wrap(inner: Self::Inner) -> Self;
}

/// Implements [`PyController`] for `$class` (a `#[pyclass(frozen)]` with a field `inner` of
/// the core controller `$inner`) and its Python methods `__reduce__` (pickling and copying,
/// with the controller's robot and reference) and `torque(t, q, qd)`.
macro_rules! py_controller {
    ($class:ident, $inner:ty, $kind:literal) => {
        impl $crate::simulation::PyController for $class {
            type Inner = $inner;
            const KIND: &'static str = $kind;
            fn inner(&self) -> &$inner {
                &self.inner
            }
            fn wrap(inner: $inner) -> Self {
                $class { inner }
            }
        }

        #[pyo3::pymethods]
        impl $class {
            /// Pickling and copying (with the controller's robot and reference).
            fn __reduce__<'py>(
                &self,
                py: pyo3::Python<'py>,
            ) -> pyo3::PyResult<pyo3::Bound<'py, pyo3::types::PyTuple>> {
                $crate::pickle::reduce(py, $kind, &self.inner)
            }

            /// τ(t, q, q̇).
            fn torque<'py>(
                &self,
                py: pyo3::Python<'py>,
                t: f64,
                q: &pyo3::Bound<'py, pyo3::PyAny>,
                qd: &pyo3::Bound<'py, pyo3::PyAny>,
            ) -> pyo3::PyResult<pyo3::Bound<'py, numpy::PyArray1<f64>>> {
                $crate::simulation::controller_torque(py, &self.inner, t, q, qd)
            }
        }
    };
}
pub(crate) use py_controller;

/// τ(t, q, q̇) of a controller, for its `torque` method.
pub(crate) fn controller_torque<'py>(
    py: Python<'py>,
    c: &dyn Controller,
    t: f64,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let n = c.n();
    let (q, qd) = (vector_arg("q", q, n)?, vector_arg("qd", qd, n)?);
    let mut ws = robodyn::Workspace::new(c.model());
    let mut tau = vec![0.0; n];
    c.torque(&mut ws, t, &q, &qd, &mut tau).map_err(to_py_err)?;
    Ok(PyArray1::from_vec(py, tau))
}

/// The core controller of `obj` if it is one of the controller classes.
fn controller_of<'a>(obj: &'a Bound<'_, PyAny>) -> Option<&'a dyn Controller> {
    fn of<'a, T: PyController>(obj: &'a Bound<'_, PyAny>) -> Option<&'a dyn Controller> {
        obj.cast::<T>()
            .ok()
            .map(|c| c.get().inner() as &dyn Controller)
    }
    of::<PyComputedTorque>(obj)
        .or_else(|| of::<PyPdGravity>(obj))
        .or_else(|| of::<super::cartesian::PyOperationalSpace>(obj))
}

/// A pickled controller of class `T`, rebuilt.
pub(crate) fn restore_controller<T: PyController>(
    py: Python<'_>,
    data: &[u8],
) -> PyResult<Py<PyAny>> {
    let inner = super::pickle::load(T::KIND, data)?;
    Ok(Bound::new(py, T::wrap(inner))?.into_any().unbind())
}

/// The sampled motion of `Robot.simulate`: arrays t (m,), q, qd, qdd, tau (m, n).
#[pyclass(frozen, name = "SimulationResult", module = "robodyn")]
pub struct PySimulationResult {
    sim: Simulation,
}

/// Rows of n values as an (m, n) array; data that does not hold m rows of n (a corrupted
/// result, e.g. from a doctored pickle) is a ValueError.
fn rows_to_array<'py>(
    py: Python<'py>,
    data: &[f64],
    n: usize,
    m: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    if data.len() != m * n {
        return Err(PyValueError::new_err(format!(
            "SimulationResult: expected {m} rows of {n} values, got {} values",
            data.len()
        )));
    }
    PyArray1::from_slice(py, data).reshape([m, n])
}

#[pymethods]
impl PySimulationResult {
    /// Sample times, shape (m,).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.sim.t())
    }
    /// Joint positions, shape (m, n).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows_to_array(py, self.sim.q(), self.sim.n(), self.sim.len())
    }
    /// Joint velocities, shape (m, n).
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows_to_array(py, self.sim.qd(), self.sim.n(), self.sim.len())
    }
    /// Joint accelerations, shape (m, n).
    #[getter]
    fn qdd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows_to_array(py, self.sim.qdd(), self.sim.n(), self.sim.len())
    }
    /// Applied joint torques, shape (m, n).
    #[getter]
    fn tau<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows_to_array(py, self.sim.tau(), self.sim.n(), self.sim.len())
    }
    /// Integrator steps taken.
    #[getter]
    fn steps(&self) -> usize {
        self.sim.steps()
    }
    /// Pickling and copying.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        super::pickle::reduce(py, "SimulationResult", &self.sim)
    }

    fn __repr__(&self) -> String {
        format!(
            "SimulationResult({} samples, t = 0 … {}, {} steps)",
            self.sim.len(),
            self.sim.t().last().copied().unwrap_or(0.0),
            self.sim.steps()
        )
    }
}

impl PySimulationResult {
    pub(crate) fn from_simulation(sim: Simulation) -> Self {
        PySimulationResult { sim }
    }
}

/// A torque source without Python objects, to move into a GIL-free section.
struct SendSource<'a>(TorqueSource<'a>);
// SAFETY: only built from the Zero, Constant, Schedule and Controller variants (plain data
// and `Send + Sync` controllers); the Python-calling Function variant never goes here.
unsafe impl Send for SendSource<'_> {}

/// The keyword arguments of `Robot.simulate` beyond the state and the horizon.
pub(crate) struct SimulateArgs<'a, 'py> {
    pub dt: f64,
    pub torque: Option<&'a Bound<'py, PyAny>>,
    pub method: &'a str,
    pub rtol: f64,
    pub atol: f64,
    pub friction: bool,
    pub friction_velocity: f64,
    pub store_every: usize,
    pub progress: Option<&'a Bound<'py, PyAny>>,
}

/// The first Python exception raised by a callable during a simulation, kept so that it
/// reaches the caller unchanged (KeyboardInterrupt stays KeyboardInterrupt).
#[derive(Default)]
struct Raised(std::sync::Mutex<Option<PyErr>>);

impl Raised {
    fn keep(&self, argument: &str, e: PyErr) -> robodyn::Error {
        let message = e.to_string();
        let mut slot = self.0.lock().unwrap_or_else(|p| p.into_inner());
        slot.get_or_insert(e);
        robodyn::Error::Callback {
            argument: argument.to_string(),
            message,
        }
    }
    fn take(&self) -> Option<PyErr> {
        self.0.lock().unwrap_or_else(|p| p.into_inner()).take()
    }
}

/// How often the loop looks at Python (signals, progress) while it runs.
const POLL: std::time::Duration = std::time::Duration::from_millis(50);

/// `Robot.simulate`, called from the Robot class.
pub(crate) fn simulate_py(
    py: Python<'_>,
    robot: &PyRobot,
    q0: &Bound<'_, PyAny>,
    qd0: &Bound<'_, PyAny>,
    t_final: f64,
    args: SimulateArgs<'_, '_>,
) -> PyResult<PySimulationResult> {
    let r = &*robot.inner;
    let n = r.n();
    let q0 = vector_arg("q0", q0, n)?;
    let qd0 = vector_arg("qd0", qd0, n)?;
    let options = SimulationOptions {
        friction: args.friction,
        friction_velocity: args.friction_velocity,
        store_every: args.store_every,
        ..SimulationOptions::new(
            args.dt,
            Integrator::parse(args.method, args.rtol, args.atol).map_err(to_py_err)?,
        )
    };
    // progress: None/False (off), True (a bar of simulated time) or a callable taking the
    // fraction of t_final done.
    let (progress, as_fraction): (Option<Py<PyAny>>, bool) =
        match args.progress.filter(|p| !p.is_none()) {
            Some(p) => match p.extract::<bool>() {
                Ok(false) => (None, false),
                Ok(true) => {
                    let bar = py
                        .import("robodyn._progress")?
                        .getattr("ProgressBar")?
                        .call1((t_final,))?;
                    (Some(bar.unbind()), false)
                }
                Err(_) if p.is_callable() => (Some(p.clone().unbind()), true),
                Err(_) => {
                    return Err(PyValueError::new_err(format!(
                        "progress: expected a bool or a callable taking the fraction done, got {}",
                        p.get_type().name()?
                    )))
                }
            },
            None => (None, false),
        };
    let raised = Raised::default();
    let report = |py: Python<'_>, t: f64| -> PyResult<()> {
        if let Some(p) = &progress {
            let value = if as_fraction {
                if t_final > 0.0 {
                    t / t_final
                } else {
                    1.0
                }
            } else {
                t
            };
            p.call1(py, (value,))?;
        }
        Ok(())
    };
    // Signals and progress, at most every POLL of wall time.
    let mut next_poll = std::time::Instant::now() + POLL;
    let mut monitor = |t: f64| -> robodyn::Result<()> {
        let now = std::time::Instant::now();
        if now < next_poll {
            return Ok(());
        }
        next_poll = now + POLL;
        Python::attach(|py| py.check_signals().and_then(|_| report(py, t)))
            .map_err(|e| raised.keep("progress", e))
    };
    let torque = args.torque.filter(|t| !t.is_none());
    let mut python_callable = false;
    let source: TorqueSource<'_> = match torque {
        None => TorqueSource::Zero,
        Some(t) => {
            if let Some(c) = controller_of(t) {
                TorqueSource::Controller(c)
            } else if t.is_callable() {
                python_callable = true;
                let raised = &raised;
                let f = move |time: f64,
                              q: &[f64],
                              qd: &[f64],
                              out: &mut [f64]|
                      -> robodyn::Result<()> {
                    let py = t.py();
                    let v = t
                        .call1((
                            time,
                            PyArray1::from_slice(py, q),
                            PyArray1::from_slice(py, qd),
                        ))
                        .and_then(|v| vector_arg("torque", &v, out.len()))
                        .map_err(|e| raised.keep("torque", e))?;
                    out.copy_from_slice(&v);
                    Ok(())
                };
                TorqueSource::Function(Box::new(f))
            } else {
                let ti = input("torque", t, n)?;
                match ti.rows {
                    None => TorqueSource::Constant(ti.all().to_vec()),
                    Some(m) => TorqueSource::Schedule(
                        (0..m).map(|k| ti.rows_view().row(k).to_vec()).collect(),
                    ),
                }
            }
        }
    };
    // A Python torque function needs the GIL throughout; anything else runs without it,
    // taking the GIL only to look at signals and show progress.
    let sim = if python_callable {
        simulate(r, &q0, &qd0, t_final, source, options, Some(&mut monitor))
    } else {
        let source = SendSource(source);
        let monitor = SendMonitor(&mut monitor);
        py.detach(move || {
            let (source, monitor) = (source, monitor);
            simulate(r, &q0, &qd0, t_final, source.0, options, Some(monitor.0))
        })
    };
    if let Some(e) = raised.take() {
        return Err(e);
    }
    let sim = sim.map_err(to_py_err)?;
    report(py, t_final)?;
    Ok(PySimulationResult { sim })
}

/// The monitor closure, to move into a GIL-free section.
struct SendMonitor<'a>(&'a mut dyn FnMut(f64) -> robodyn::Result<()>);
// SAFETY: the closure holds `Py` handles (Send), an Instant and a reference to a Mutex; it
// touches Python only inside `Python::attach`.
unsafe impl Send for SendMonitor<'_> {}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTrajectory>()?;
    m.add_class::<PyComputedTorque>()?;
    m.add_class::<PyPdGravity>()?;
    m.add_class::<PySimulationResult>()?;
    m.add_function(wrap_pyfunction!(_quintic, m)?)?;
    m.add_function(wrap_pyfunction!(_trapezoidal, m)?)?;
    m.add_function(wrap_pyfunction!(_via_points, m)?)?;
    Ok(())
}
