//! The `Robot` class.

use super::arrays::{pose_arg, run_batched, vector_arg, write_matrix, write_pose, States};
use super::dh::PyDHLink;
use super::to_py_err;
use numpy::{PyArrayDyn, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use robodyn::algorithms::{
    aba, coriolis, crba, energy, forward_dynamics, forward_kinematics, jacobian, rnea, statics,
};
use robodyn::batch::{
    forward_dynamics_rows, gravity_torques_rows, inverse_dynamics_rows, jacobian_rows,
    mass_matrix_rows,
};
use robodyn::{models, DhConvention, ForwardDynamicsMethod, JacobianFrame, Robot, Workspace};
use std::sync::{Arc, Mutex};

/// A robot manipulator model: immutable, cheap to share between threads.
///
/// Build one with `Robot.from_dh`, `Robot.from_urdf` or `robodyn.models`. Every method that
/// takes q, qd, qdd or tau also takes a batch: arrays of shape (N, n) give results of shape
/// (N, ...), computed without the GIL on all cores. The methods that return one array
/// (poses, Jacobians, τ, H, C, G, q̈, H⁻¹, J̇, ...) take `out=` as numpy's functions do: a
/// writeable, C-contiguous float64 array of the result's shape, written and returned
/// instead of a new one (it may not share memory with an input).
#[pyclass(frozen, name = "Robot", module = "robodyn")]
pub struct PyRobot {
    pub(crate) inner: Arc<Robot>,
    pub(crate) ws: Mutex<Workspace>,
    /// Whether its inertias load without a PhysicalConsistencyWarning: a built-in model
    /// (Corke's Puma 560 has tensors no body has, as published) and what is derived from
    /// one. Unpickling warns as loading did.
    pub(crate) quiet: bool,
}

impl PyRobot {
    pub(crate) fn wrap(robot: Robot) -> Self {
        let ws = Mutex::new(Workspace::new(&robot));
        PyRobot {
            inner: Arc::new(robot),
            ws,
            quiet: false,
        }
    }

    /// A built-in model, which loads without warnings.
    pub(crate) fn builtin(robot: Robot) -> Self {
        PyRobot {
            quiet: true,
            ..Self::wrap(robot)
        }
    }

    /// A robot derived from this one (warning on unpickling as this one does).
    pub(crate) fn derived(&self, robot: Robot) -> Self {
        PyRobot {
            quiet: self.quiet,
            ..Self::wrap(robot)
        }
    }

    /// This robot as a Python object: itself, or on a free joint (a `FloatingRobot`).
    pub(crate) fn floating_if(self, py: Python<'_>, floating_base: bool) -> PyResult<Py<PyAny>> {
        if floating_base {
            let fb = super::floating::PyFloatingRobot::from_tree(py, &self)?;
            Ok(Py::new(py, fb)?.into_any())
        } else {
            Ok(Py::new(py, self)?.into_any())
        }
    }

    pub(crate) fn link_arg(&self, link: Option<&str>) -> PyResult<Option<usize>> {
        link.map(|name| self.inner.link_index("link", name))
            .transpose()
            .map_err(to_py_err)
    }

    pub(crate) fn scalar_or_array<'py>(
        py: Python<'py>,
        out: Bound<'py, PyArrayDyn<f64>>,
        batched: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        if batched {
            Ok(out.into_any())
        } else {
            let v: f64 =
                unsafe { out.as_slice() }.map_err(|e| PyValueError::new_err(e.to_string()))?[0];
            Ok(v.into_pyobject(py)?.into_any())
        }
    }
}

/// out += sign·τ_f(q̇), the joint friction torques.
fn add_friction(robot: &Robot, qd: &[f64], sign: f64, out: &mut [f64]) {
    // Lengths are the robot's: the rows come from inputs checked against n.
    let _ = robot.add_friction_torques_into(qd, sign, out);
}

#[pymethods]
impl PyRobot {
    /// A serial robot from a DH table: a list of `DHLink`. `convention` is "standard"
    /// (Aᵢ = Rz(θ)Tz(d)Tx(a)Rx(α)) or "modified" (Craig: Rx(α)Tx(a)Rz(θ)Tz(d)); `gravity` in
    /// the base frame (default (0, 0, −9.81)); `base` and `tool` are 4×4 transforms.
    /// Inertias that are not physically consistent load with a `PhysicalConsistencyWarning`
    /// naming the link, as from a URDF file; `strict=True` makes them a ValueError.
    /// `floating_base=True` returns a `FloatingRobot`: the base frame on a free joint.
    #[staticmethod]
    #[pyo3(signature = (links, convention = "standard", gravity = None, base = None, tool = None, name = "robot", strict = false, floating_base = false))]
    #[allow(clippy::too_many_arguments)]
    fn from_dh(
        py: Python<'_>,
        links: Vec<PyRef<'_, PyDHLink>>,
        convention: &str,
        gravity: Option<&Bound<'_, PyAny>>,
        base: Option<&Bound<'_, PyAny>>,
        tool: Option<&Bound<'_, PyAny>>,
        name: &str,
        strict: bool,
        floating_base: bool,
    ) -> PyResult<Py<PyAny>> {
        let conv = DhConvention::parse(convention).map_err(to_py_err)?;
        let rows: Vec<robodyn::DHLink> = links.iter().map(|l| l.inner.clone()).collect();
        let (mut robot, findings) =
            Robot::from_dh_with(name, &rows, conv, strict).map_err(to_py_err)?;
        super::urdf::warn_findings(py, &findings)?;
        if let Some(g) = gravity.filter(|g| !g.is_none()) {
            let g = vector_arg("gravity", g, 3)?;
            robot = robot.with_gravity([g[0], g[1], g[2]]).map_err(to_py_err)?;
        }
        if let Some(b) = pose_arg("base", base)? {
            robot = robot.with_base(b).map_err(to_py_err)?;
        }
        if let Some(t) = pose_arg("tool", tool)? {
            robot = robot.with_tool(t, None).map_err(to_py_err)?;
        }
        PyRobot::wrap(robot).floating_if(py, floating_base)
    }

    /// Number of joints (degrees of freedom).
    #[getter]
    fn n(&self) -> usize {
        self.inner.n()
    }

    /// The robot's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name().to_string()
    }

    /// Joint names, in the order of q.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.joint_names()
    }

    /// Link frame names, in the order of `link_poses`.
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.inner.link_names()
    }

    /// Gravity acceleration in the base frame, m/s².
    #[getter]
    fn gravity<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        numpy::PyArray1::from_slice(py, self.inner.gravity().as_slice())
    }

    /// Sum of the link masses, kg.
    #[getter]
    fn total_mass(&self) -> f64 {
        self.inner.total_mass()
    }

    /// Joint position limits, shape (2, n): the lower bounds, then the upper bounds (±inf
    /// where none), as in the Robotics Toolbox.
    #[getter]
    fn qlim<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        let [lower, upper] = self.inner.qlim();
        numpy::PyArray2::from_vec2(py, &[lower, upper]).expect("two rows of n")
    }

    /// Joint effort (torque or force) limits, shape (n,) (inf where none).
    #[getter]
    fn effort_limits<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        let v: Vec<f64> = self
            .inner
            .joints()
            .iter()
            .map(|j| j.limits.effort)
            .collect();
        numpy::PyArray1::from_vec(py, v)
    }

    /// Reflected motor inertia G²·Jm per joint (the course chapter's I_act), shape (n,).
    #[getter]
    fn armature<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        let v: Vec<f64> = self.inner.joints().iter().map(|j| j.armature()).collect();
        numpy::PyArray1::from_vec(py, v)
    }

    /// Whether every joint's parent is the joint before it.
    #[getter]
    fn is_serial(&self) -> bool {
        self.inner.is_serial()
    }

    /// The same robot with another gravity vector.
    fn with_gravity(&self, gravity: &Bound<'_, PyAny>) -> PyResult<Self> {
        let g = vector_arg("gravity", gravity, 3)?;
        self.inner
            .as_ref()
            .clone()
            .with_gravity([g[0], g[1], g[2]])
            .map(|r| self.derived(r))
            .map_err(to_py_err)
    }

    /// The same robot with another tool frame (4×4, in the frame of `link`, by default the
    /// current tool link).
    #[pyo3(signature = (tool, link = None))]
    fn with_tool(&self, tool: &Bound<'_, PyAny>, link: Option<&str>) -> PyResult<Self> {
        let t = pose_arg("tool", Some(tool))?
            .ok_or_else(|| PyValueError::new_err("tool: expected a 4×4 transform, got None"))?;
        self.inner
            .as_ref()
            .clone()
            .with_tool(t, link)
            .map(|r| self.derived(r))
            .map_err(to_py_err)
    }

    /// The same robot with its base moved by the 4×4 transform `base`.
    fn with_base(&self, base: &Bound<'_, PyAny>) -> PyResult<Self> {
        let b = pose_arg("base", Some(base))?
            .ok_or_else(|| PyValueError::new_err("base: expected a 4×4 transform, got None"))?;
        Ok(self.derived(
            self.inner
                .as_ref()
                .clone()
                .with_base(b)
                .map_err(to_py_err)?,
        ))
    }

    /// The same robot with joint friction removed.
    fn without_friction(&self) -> Self {
        self.derived(self.inner.as_ref().clone().without_friction())
    }

    /// The 4×4 pose T⁰ of the tool, or of the named link, in the base frame.
    #[pyo3(signature = (q, link = None, out = None))]
    fn forward_kinematics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        link: Option<&str>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let r = &*self.inner;
        let l = self.link_arg(link)?;
        r.target_link(l).map_err(to_py_err)?;
        let mut states = States::read(r.n(), &[("q", q)])?;
        states.output(out)?;
        let [qv] = states.views();
        // frame_pose checks the pose for finiteness.
        states.run_checked_in_core(
            py,
            r,
            &self.ws,
            "forward_kinematics",
            &[4, 4],
            |ws, k, out| {
                let p = forward_kinematics::frame_pose(r, ws, qv.row(k), l)?;
                write_pose(&p, out);
                Ok(())
            },
        )
    }

    /// T⁰ₗ of every link frame, shape (links, 4, 4), in the order of `link_names`.
    #[pyo3(signature = (q, out = None))]
    fn link_poses<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let r = &*self.inner;
        let mut states = States::read(r.n(), &[("q", q)])?;
        states.output(out)?;
        let [qv] = states.views();
        let nl = r.links().len();
        // link_poses checks the poses for finiteness.
        states.run_checked_in_core(py, r, &self.ws, "link_poses", &[nl, 4, 4], |ws, k, out| {
            let poses = forward_kinematics::link_poses(r, ws, qv.row(k))?;
            for (i, p) in poses.iter().enumerate() {
                write_pose(p, &mut out[16 * i..16 * (i + 1)]);
            }
            Ok(())
        })
    }

    /// The geometric Jacobian, 6×n, rows [v; ω] of the tool (or the named link's origin);
    /// `frame="base"` or `"tool"` (the axes of the tool or link frame).
    #[pyo3(signature = (q, frame = "base", link = None, out = None))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: &str,
        link: Option<&str>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let r = &*self.inner;
        let fr = JacobianFrame::parse(frame).map_err(to_py_err)?;
        let l = self.link_arg(link)?;
        r.target_link(l).map_err(to_py_err)?;
        let mut states = States::read(r.n(), &[("q", q)])?;
        states.output(out)?;
        let [qv] = states.views();
        states.run_rows(
            py,
            r,
            &self.ws,
            "jacobian",
            &[6, r.n()],
            |ws, k, out| {
                let j = jacobian::jacobian(r, ws, qv.row(k), l, fr)?;
                write_matrix(j, out);
                Ok(())
            },
            |start, m, out| jacobian_rows(r, qv.stretch(start, m), l, fr, out),
        )
    }

    /// The centre-of-mass Jacobians [J_P⁽ⁱ⁾; J_O⁽ⁱ⁾] of every body, shape (n, 6, n), base frame.
    fn com_jacobians<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let r = &*self.inner;
        let n = r.n();
        let states = States::read(n, &[("q", q)])?;
        let [qv] = states.views();
        // com_jacobians checks each Jacobian for finiteness.
        states.run_checked_in_core(
            py,
            r,
            &self.ws,
            "com_jacobians",
            &[n, 6, n],
            |ws, k, out| {
                for (i, j) in jacobian::com_jacobians(r, ws, qv.row(k))?
                    .iter()
                    .enumerate()
                {
                    write_matrix(j, &mut out[6 * n * i..6 * n * (i + 1)]);
                }
                Ok(())
            },
        )
    }

    /// τ = H(q)q̈ + C(q,q̇)q̇ + G(q) by recursive Newton–Euler. `f_tip` = [f; m] is a wrench the
    /// tool exerts on its environment (base frame, moment about the tool point), adding JᵀF.
    /// `friction=True` adds the torque that overcomes joint friction.
    #[pyo3(signature = (q, qd, qdd, f_tip = None, friction = false, out = None))]
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        f_tip: Option<&Bound<'py, PyAny>>,
        friction: bool,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let r = &*self.inner;
        let n = r.n();
        let mut states = States::read(n, &[("q", q), ("qd", qd), ("qdd", qdd)])?;
        states.output(out)?;
        let tip = states.beside("f_tip", f_tip, 6)?;
        let tip = tip.as_ref().map(|f| f.view());
        let [qv, qdv, qddv] = states.views();
        if tip.is_none() {
            return states.run_rows(
                py,
                r,
                &self.ws,
                "inverse_dynamics",
                &[n],
                |ws, k, out| {
                    out.copy_from_slice(
                        rnea::rnea(r, ws, qv.row(k), qdv.row(k), qddv.row(k), None)?.as_slice(),
                    );
                    if friction {
                        add_friction(r, qdv.row(k), -1.0, out);
                    }
                    Ok(())
                },
                |start, m, out| {
                    let (q, qd) = (qv.stretch(start, m), qdv.stretch(start, m));
                    inverse_dynamics_rows(r, q, qd, qddv.stretch(start, m), out)?;
                    if friction && n > 0 {
                        for (j, row) in out.chunks_mut(n).enumerate() {
                            let k = start + j;
                            add_friction(r, qdv.row(k), -1.0, row);
                            let inputs =
                                [("q", qv.row(k)), ("qd", qdv.row(k)), ("qdd", qddv.row(k))];
                            robodyn::check_output("inverse_dynamics", row, &inputs)
                                .map_err(|e| (j, e))?;
                        }
                    }
                    Ok(())
                },
            );
        }
        states.run(py, r, &self.ws, "inverse_dynamics", &[n], |ws, k, out| {
            let w = tip.map(|f| f.wrench(k)).transpose()?;
            let tau = rnea::rnea(r, ws, qv.row(k), qdv.row(k), qddv.row(k), w.as_ref())?;
            out.copy_from_slice(tau.as_slice());
            if friction {
                add_friction(r, qdv.row(k), -1.0, out);
            }
            Ok(())
        })
    }

    /// The joint-space inertia matrix H(q) (n×n, symmetric) by the composite-rigid-body algorithm.
    #[pyo3(signature = (q, out = None))]
    fn mass_matrix<'py>(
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
        states.run_rows(
            py,
            r,
            &self.ws,
            "mass_matrix",
            &[n, n],
            |ws, k, out| {
                // H is symmetric: its column-major storage is its row-major layout.
                out.copy_from_slice(crba::crba(r, ws, qv.row(k))?.as_slice());
                Ok(())
            },
            |start, m, out| mass_matrix_rows(r, qv.stretch(start, m), out),
        )
    }

    /// The Coriolis/centrifugal matrix C(q, q̇) of Christoffel symbols (Ḣ − 2C is skew-symmetric).
    #[pyo3(signature = (q, qd, out = None))]
    fn coriolis_matrix<'py>(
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
        // coriolis_matrix checks C for finiteness.
        states.run_checked_in_core(py, r, &self.ws, "coriolis_matrix", &[n, n], |ws, k, out| {
            write_matrix(
                &coriolis::coriolis_matrix(r, ws, qv.row(k), qdv.row(k))?,
                out,
            );
            Ok(())
        })
    }

    /// G(q): the joint torques that hold the robot still against gravity.
    #[pyo3(signature = (q, out = None))]
    fn gravity_torques<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let r = &*self.inner;
        let mut states = States::read(r.n(), &[("q", q)])?;
        states.output(out)?;
        let [qv] = states.views();
        states.run_rows(
            py,
            r,
            &self.ws,
            "gravity_torques",
            &[r.n()],
            |ws, k, out| {
                out.copy_from_slice(rnea::gravity_torques(r, ws, qv.row(k))?.as_slice());
                Ok(())
            },
            |start, m, out| gravity_torques_rows(r, qv.stretch(start, m), out),
        )
    }

    /// C(q, q̇)q̇ + G(q), by Newton–Euler with q̈ = 0.
    #[pyo3(signature = (q, qd, out = None))]
    fn bias_torques<'py>(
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
        states.run(py, r, &self.ws, "bias_torques", &[n], |ws, k, out| {
            out.copy_from_slice(rnea::bias_torques(r, ws, qv.row(k), qdv.row(k))?.as_slice());
            Ok(())
        })
    }

    /// q̈ = H⁻¹(τ − C q̇ − G): `method="aba"` (articulated-body algorithm, O(n)) or
    /// `"cholesky"` (CRBA + RNEA + Cholesky). `friction=True` applies joint friction.
    /// Raises ValueError when H(q) is singular.
    #[pyo3(signature = (q, qd, tau, method = "aba", friction = false, out = None))]
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        method: &str,
        friction: bool,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let r = &*self.inner;
        let n = r.n();
        let m = ForwardDynamicsMethod::parse(method).map_err(to_py_err)?;
        let mut states = States::read(n, &[("q", q), ("qd", qd), ("tau", tau)])?;
        states.output(out)?;
        let [qv, qdv, tv] = states.views();
        if !friction && m == ForwardDynamicsMethod::Aba {
            return states.run_rows(
                py,
                r,
                &self.ws,
                "forward_dynamics",
                &[n],
                |ws, k, out| {
                    out.copy_from_slice(
                        aba::aba(r, ws, qv.row(k), qdv.row(k), tv.row(k))?.as_slice(),
                    );
                    Ok(())
                },
                |start, m, out| {
                    let (q, qd) = (qv.stretch(start, m), qdv.stretch(start, m));
                    forward_dynamics_rows(r, q, qd, tv.stretch(start, m), out)
                },
            );
        }
        states.run(py, r, &self.ws, "forward_dynamics", &[n], |ws, k, out| {
            let (qk, qdk, tau_k) = (qv.row(k), qdv.row(k), tv.row(k));
            let qdd = if friction {
                forward_dynamics::forward_dynamics_with_friction(r, ws, qk, qdk, tau_k, m)?
            } else {
                forward_dynamics::forward_dynamics(r, ws, qk, qdk, tau_k, m)?
            };
            out.copy_from_slice(qdd.as_slice());
            Ok(())
        })
    }

    /// The joint friction torque τ_f(q̇) = −(B q̇ + Tc sign q̇) acting on each joint.
    fn friction_torques<'py>(
        &self,
        py: Python<'py>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let r = &*self.inner;
        let states = States::read(r.n(), &[("qd", qd)])?;
        let [qv] = states.views();
        states.run(
            py,
            r,
            &self.ws,
            "friction_torques",
            &[r.n()],
            |_, k, out| {
                robodyn::check_finite("qd", qv.row(k))?;
                out.fill(0.0);
                add_friction(r, qv.row(k), 1.0, out);
                Ok(())
            },
        )
    }

    /// τ = JᵀF: the joint torques with which the tool (or the named link) exerts the wrench
    /// F = [f; m] (base frame, moment about the frame origin) on its environment.
    #[pyo3(signature = (q, wrench, link = None, out = None))]
    fn static_torques<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        wrench: &Bound<'py, PyAny>,
        link: Option<&str>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let r = &*self.inner;
        let l = self.link_arg(link)?;
        r.target_link(l).map_err(to_py_err)?;
        let mut states = States::read(r.n(), &[("q", q)])?;
        states.output(out)?;
        let wrench = states.beside("wrench", Some(wrench), 6)?;
        let wv = wrench.as_ref().map(|w| w.view());
        let [qv] = states.views();
        states.run_checked_in_core(py, r, &self.ws, "static_torques", &[r.n()], |ws, k, out| {
            let w = match wv {
                Some(w) => w.wrench(k)?,
                None => [0.0; 6],
            };
            let t = statics::static_torques(r, ws, qv.row(k), &w, l)?;
            out.copy_from_slice(t.as_slice());
            Ok(())
        })
    }

    /// Kinetic energy K = ½ q̇ᵀ H(q) q̇ (rotor energy included), J.
    fn kinetic_energy<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let r = &*self.inner;
        let states = States::read(r.n(), &[("q", q), ("qd", qd)])?;
        let [qv, qdv] = states.views();
        // kinetic_energy and potential_energy check their value for finiteness.
        let out =
            states.run_checked_in_core(py, r, &self.ws, "kinetic_energy", &[], |ws, k, out| {
                out[0] = energy::kinetic_energy(r, ws, qv.row(k), qdv.row(k))?;
                Ok(())
            })?;
        Self::scalar_or_array(py, out, states.rows.is_some())
    }

    /// Potential energy P = −Σ mᵢ gᵀ p_cᵢ (zero at the base origin), J.
    fn potential_energy<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let r = &*self.inner;
        let states = States::read(r.n(), &[("q", q)])?;
        let [qv] = states.views();
        let out = states.run_checked_in_core(
            py,
            r,
            &self.ws,
            "potential_energy",
            &[],
            |ws, k, out| {
                out[0] = energy::potential_energy(r, ws, qv.row(k))?;
                Ok(())
            },
        )?;
        Self::scalar_or_array(py, out, states.rows.is_some())
    }

    /// The largest payload mass (kg) at the tool point that joint torque limits can hold
    /// still at q (default limits: the model's effort limits).
    #[pyo3(signature = (q, torque_limits = None))]
    fn max_payload<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        torque_limits: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let r = &*self.inner;
        let limits = match torque_limits.filter(|t| !t.is_none()) {
            Some(t) => vector_arg("torque_limits", t, r.n())?,
            None => {
                let l: Vec<f64> = r.joints().iter().map(|j| j.limits.effort).collect();
                if l.iter().any(|x| !x.is_finite()) {
                    return Err(PyValueError::new_err("torque_limits: expected limits for every joint; this model has no effort limits, so pass torque_limits"));
                }
                l
            }
        };
        let states = States::read(r.n(), &[("q", q)])?;
        let [qv] = states.views();
        let out = run_batched(py, r, &self.ws, states.rows, &[], None, |ws, k, out| {
            out[0] = statics::max_payload(r, ws, qv.row(k), &limits)?;
            Ok(())
        })?;
        Self::scalar_or_array(py, out, states.rows.is_some())
    }

    /// (H, h, G) by a textbook Lagrangian formulation ("trace" or "jacobian"); use
    /// `robodyn.lagrangian.equations_of_motion`.
    fn _lagrangian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        method: &str,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let r = &*self.inner;
        let n = r.n();
        let m = robodyn::lagrangian::Method::parse(method).map_err(to_py_err)?;
        let states = States::read(n, &[("q", q), ("qd", qd)])?;
        let [qv, qdv] = states.views();
        // One flat row [H (row-major), h, G] per state; the Python side splits it.
        let all = states.run(
            py,
            r,
            &self.ws,
            "lagrangian",
            &[n * n + 2 * n],
            |_, k, out| {
                let (h, hv, g) =
                    robodyn::lagrangian::equations_of_motion(r, qv.row(k), qdv.row(k), m)?;
                write_matrix(&h, &mut out[..n * n]);
                out[n * n..n * n + n].copy_from_slice(hv.as_slice());
                out[n * n + n..].copy_from_slice(g.as_slice());
                Ok(())
            },
        )?;
        PyTuple::new(py, [all.into_any()])
    }

    /// Integrates the forward dynamics from (q0, qd0) for `t_final` seconds and returns the
    /// motion sampled every `dt` (every `store_every`-th sample kept, and the last).
    /// `torque`: None (zero), an array (n,) held constant or (m, n) held over each interval
    /// (at least one row per interval), a callable τ(t, q, qd), or a built-in controller
    /// (`control.ComputedTorque`, `control.PDGravity`, whose loop runs without the GIL).
    /// `method`: "euler" (semi-implicit), "rk4" or "dopri5" (adaptive, `rtol`, `atol`).
    /// `friction=True` applies joint friction, its Coulomb term regularised as
    /// Tc·tanh(q̇/friction_velocity). `progress`: True shows a bar of simulated time, a
    /// callable is called with the fraction done. `contacts` (a list of robodyn.Contact:
    /// held points, welded frames, closed loops) makes the accelerations the constrained
    /// dynamics, with Baumgarte gains `baumgarte` = (kp, kd) and `damping`: then `method`
    /// is "euler", "rk4" or "dopri5" (each step taken on the configuration space),
    /// `torque` None, an array (n,) or a callable, without friction, progress or
    /// store_every.
    #[pyo3(signature = (q0, qd0, t_final, dt = 1e-3, torque = None, method = "rk4", rtol = 1e-8, atol = 1e-10, friction = false, progress = None, friction_velocity = 0.01, store_every = 1, contacts = None, baumgarte = None, damping = 0.0))]
    #[allow(clippy::too_many_arguments)]
    fn simulate(
        &self,
        py: Python<'_>,
        q0: &Bound<'_, PyAny>,
        qd0: &Bound<'_, PyAny>,
        t_final: f64,
        dt: f64,
        torque: Option<&Bound<'_, PyAny>>,
        method: &str,
        rtol: f64,
        atol: f64,
        friction: bool,
        progress: Option<&Bound<'_, PyAny>>,
        friction_velocity: f64,
        store_every: usize,
        contacts: Option<&Bound<'_, PyAny>>,
        baumgarte: Option<(f64, f64)>,
        damping: f64,
    ) -> PyResult<super::simulation::PySimulationResult> {
        if let Some(c) = contacts.filter(|c| !c.is_none()) {
            if friction || store_every != 1 || progress.is_some_and(|p| !p.is_none()) {
                return Err(PyValueError::new_err(
                    "contacts: a simulation with contacts takes no friction, progress or store_every (yet)",
                ));
            }
            return super::contact::simulate_held(
                py,
                self,
                q0,
                qd0,
                t_final,
                dt,
                torque,
                (method, rtol, atol),
                c,
                baumgarte,
                damping,
            );
        }
        let args = super::simulation::SimulateArgs {
            dt,
            torque,
            method,
            rtol,
            atol,
            friction,
            friction_velocity,
            store_every,
            progress,
        };
        super::simulation::simulate_py(py, self, q0, qd0, t_final, args)
    }

    fn __repr__(&self) -> String {
        self.inner.to_string()
    }

    /// Pickling and copying: the robot as what it was built from, rebuilt on load.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        super::pickle::reduce_robot(py, self.inner.as_ref(), self.quiet)
    }

    /// Robots are equal when their models are: the same joints, links, inertias, drives,
    /// tool and gravity, however they were made.
    fn __eq__(&self, other: PyRef<'_, Self>) -> bool {
        Arc::ptr_eq(&self.inner, &other.inner) || *self.inner == *other.inner
    }

    fn __hash__(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        self.inner.name().hash(&mut h);
        self.inner.joint_names().hash(&mut h);
        self.inner.link_names().hash(&mut h);
        h.finish()
    }
}

pub(crate) fn register_models(m: &Bound<'_, PyModule>) -> PyResult<()> {
    /// The course chapter's planar 2-DOF arm; see robodyn.models.two_link.
    #[pyfunction]
    #[pyo3(signature = (m1 = 1.0, m2 = 1.0, l1 = 1.0, l2 = 1.0, motor_inertia = (0.0, 0.0)))]
    fn _two_link(
        m1: f64,
        m2: f64,
        l1: f64,
        l2: f64,
        motor_inertia: (f64, f64),
    ) -> PyResult<PyRobot> {
        models::two_link(m1, m2, l1, l2, [motor_inertia.0, motor_inertia.1])
            .map(PyRobot::builtin)
            .map_err(to_py_err)
    }
    /// Corke's Puma 560; see robodyn.models.puma560.
    #[pyfunction]
    fn _puma560() -> PyRobot {
        PyRobot::builtin(models::puma560())
    }
    /// The Stanford arm; see robodyn.models.stanford.
    #[pyfunction]
    fn _stanford() -> PyRobot {
        PyRobot::builtin(models::stanford())
    }
    /// The Franka Emika Panda; see robodyn.models.panda.
    #[pyfunction]
    fn _panda() -> PyRobot {
        PyRobot::builtin(models::panda())
    }
    /// The course chapter's Ex. 4.2; see robodyn.models.cart_pendulum.
    #[pyfunction]
    #[pyo3(signature = (cart_mass = 1.0, mass = 1.0, length = 1.0))]
    fn _cart_pendulum(cart_mass: f64, mass: f64, length: f64) -> PyResult<PyRobot> {
        models::cart_pendulum(cart_mass, mass, length)
            .map(PyRobot::builtin)
            .map_err(to_py_err)
    }
    /// The course chapter's Ex. 4.3; see robodyn.models.double_pendulum.
    #[pyfunction]
    #[pyo3(signature = (m1 = 1.0, m2 = 1.0, l1 = 1.0, l2 = 1.0))]
    fn _double_pendulum(m1: f64, m2: f64, l1: f64, l2: f64) -> PyResult<PyRobot> {
        models::double_pendulum(m1, m2, l1, l2)
            .map(PyRobot::builtin)
            .map_err(to_py_err)
    }
    m.add_function(wrap_pyfunction!(_two_link, m)?)?;
    m.add_function(wrap_pyfunction!(_puma560, m)?)?;
    m.add_function(wrap_pyfunction!(_stanford, m)?)?;
    m.add_function(wrap_pyfunction!(_panda, m)?)?;
    m.add_function(wrap_pyfunction!(_cart_pendulum, m)?)?;
    m.add_function(wrap_pyfunction!(_double_pendulum, m)?)?;
    Ok(())
}
