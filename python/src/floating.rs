//! The `FloatingRobot` class: a robot on a free joint.

use super::arrays::{split_parts, write_pose, States};
use super::identification::{layout_of, parameter_vector, warn_unphysical_bodies};
use super::robot::PyRobot;
use super::task_space::mask_arg;
use super::to_py_err;
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use robodyn::{FloatingRobot, JacobianFrame, Robot, Workspace};
use std::sync::{Arc, Mutex};

/// A robot on a floating base: a tree of joints mounted on a free joint `root_joint`
/// between the world and its root link (legged robots, humanoids, drones).
///
/// q has nq = n + 7 values [x, y, z, qx, qy, qz, qw, q₁…qₙ]: the base position and unit
/// quaternion (scalar last) in the world, then the joints; velocities, accelerations and
/// forces have nv = n + 6 values [v; ω; q̇₁…q̇ₙ], the base twist in the base frame (linear
/// first): Pinocchio's `JointModelFreeFlyer` conventions. Build one with
/// `Robot.from_urdf(path, floating_base=True)` or `FloatingRobot(robot)`. Every method
/// takes one state or a batch ((N, nq) and (N, nv) arrays).
#[pyclass(frozen, name = "FloatingRobot", module = "robodyn")]
pub struct PyFloatingRobot {
    pub(crate) inner: Arc<FloatingRobot>,
    pub(crate) tree: Py<PyRobot>,
    pub(crate) ws: Mutex<Workspace>,
}

impl PyFloatingRobot {
    pub(crate) fn wrap(py: Python<'_>, tree: &PyRobot, robot: FloatingRobot) -> PyResult<Self> {
        let ws = Mutex::new(robot.workspace());
        let tree = Py::new(py, tree.derived(robot.fixed_base().clone()))?;
        Ok(PyFloatingRobot {
            inner: Arc::new(robot),
            tree,
            ws,
        })
    }

    pub(crate) fn from_tree(py: Python<'_>, tree: &PyRobot) -> PyResult<Self> {
        let robot = FloatingRobot::new(tree.inner.as_ref().clone()).map_err(to_py_err)?;
        Self::wrap(py, tree, robot)
    }

    fn fixed(&self) -> &Robot {
        self.inner.fixed_base()
    }

    pub(crate) fn link_arg(&self, link: Option<&str>) -> PyResult<Option<usize>> {
        link.map(|name| self.fixed().link_index("link", name))
            .transpose()
            .map_err(to_py_err)
    }

    /// Runs `f(ws, rows, out)` for each state of the arguments (name, value, width).
    fn run<'py, F>(
        &self,
        py: Python<'py>,
        args: &[(&'static str, &Bound<'py, PyAny>, usize)],
        output: &str,
        shape: &[usize],
        f: F,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>>
    where
        F: Fn(&FloatingRobot, &mut Workspace, &[&[f64]], &mut [f64]) -> robodyn::Result<()> + Sync,
    {
        let states = States::read_widths(args)?;
        let views = states.all_views();
        let fb = &*self.inner;
        let n = views.len();
        states.run(py, self.fixed(), &self.ws, output, shape, |ws, k, out| {
            f(fb, ws, &gather(n, |i| views[i].row(k))[..n], out)
        })
    }

    /// [`Self::run`] for a kernel with a four-state batch form: a batch goes through
    /// `rows(robot, stretches of the inputs, out)` stretch by stretch (an error's row counted
    /// in the stretch), a single state through `f`.
    fn run_rows<'py, F, R>(
        &self,
        py: Python<'py>,
        args: &[(&'static str, &Bound<'py, PyAny>, usize)],
        output: &str,
        shape: &[usize],
        f: F,
        rows: R,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>>
    where
        F: Fn(&FloatingRobot, &mut Workspace, &[&[f64]], &mut [f64]) -> robodyn::Result<()> + Sync,
        R: Fn(&FloatingRobot, &[&[f64]], &mut [f64]) -> Result<(), robodyn::batch::RowError> + Sync,
    {
        let states = States::read_widths(args)?;
        let views = states.all_views();
        let fb = &*self.inner;
        let n = views.len();
        states.run_rows(
            py,
            self.fixed(),
            &self.ws,
            output,
            shape,
            |ws, k, out| f(fb, ws, &gather(n, |i| views[i].row(k))[..n], out),
            |start, m, out| rows(fb, &gather(n, |i| views[i].stretch(start, m))[..n], out),
        )
    }

    /// [`Self::run`] for results of several matrices: each state's output is the parts
    /// (shapes) one after the other, returned as a tuple of arrays (with the batch's N).
    fn run_parts<'py, F>(
        &self,
        py: Python<'py>,
        args: &[(&'static str, &Bound<'py, PyAny>, usize)],
        output: &str,
        parts: &[&[usize]],
        f: F,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>>
    where
        F: Fn(&FloatingRobot, &mut Workspace, &[&[f64]], &mut [f64]) -> robodyn::Result<()> + Sync,
    {
        let out = self.run(py, args, output, &[per_state(parts)], f)?;
        let rows = (out.ndim() == 2).then(|| out.shape()[0]);
        split_parts(py, out, rows, parts)
    }

    /// [`Self::run_parts`] for a kernel with a four-state batch form (as [`Self::run_rows`]),
    /// whose core function checks its outputs (a single state is written straight into
    /// its parts, see `States::run_rows_split`).
    fn run_parts_rows<'py, F, R>(
        &self,
        py: Python<'py>,
        args: &[(&'static str, &Bound<'py, PyAny>, usize)],
        output: &str,
        parts: &[&[usize]],
        f: F,
        rows: R,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>>
    where
        F: Fn(&FloatingRobot, &mut Workspace, &[&[f64]], &mut [f64]) -> robodyn::Result<()> + Sync,
        R: Fn(&FloatingRobot, &[&[f64]], &mut [f64]) -> Result<(), robodyn::batch::RowError> + Sync,
    {
        let states = States::read_widths(args)?;
        let views = states.all_views();
        let fb = &*self.inner;
        let n = views.len();
        states.run_rows_split(
            py,
            self.fixed(),
            &self.ws,
            output,
            parts,
            |ws, k, out| f(fb, ws, &gather(n, |i| views[i].row(k))[..n], out),
            |start, m, out| rows(fb, &gather(n, |i| views[i].stretch(start, m))[..n], out),
        )
    }
}

/// The values of one state's parts (shapes), one after the other.
fn per_state(parts: &[&[usize]]) -> usize {
    parts.iter().map(|p| p.iter().product::<usize>()).sum()
}

#[pymethods]
impl PyFloatingRobot {
    /// `robot` (a fixed-base `Robot`) on a free joint: its base frame becomes the floating
    /// root body.
    #[new]
    fn new(py: Python<'_>, robot: PyRef<'_, PyRobot>) -> PyResult<Self> {
        Self::from_tree(py, &robot)
    }

    /// The tree bolted to the world at its root body, as a `Robot`.
    #[getter]
    fn fixed_base(&self, py: Python<'_>) -> Py<PyRobot> {
        self.tree.clone_ref(py)
    }
    /// Joints of the tree (without the free joint).
    #[getter]
    fn n(&self) -> usize {
        self.inner.n()
    }
    /// Configuration coordinates: n + 7.
    #[getter]
    fn nq(&self) -> usize {
        self.inner.nq()
    }
    /// Velocity coordinates (degrees of freedom): n + 6.
    #[getter]
    fn nv(&self) -> usize {
        self.inner.nv()
    }
    /// The robot's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name().to_string()
    }
    /// "root_joint", then the tree's joints, in the order of q and v.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.joint_names()
    }
    /// Link frame names, in the order of `link_poses`.
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.fixed().link_names()
    }
    /// Gravity in the world frame, m/s².
    #[getter]
    fn gravity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.fixed().gravity().as_slice())
    }
    /// Sum of all link masses, the base's included, kg.
    #[getter]
    fn total_mass(&self) -> f64 {
        self.inner.total_mass()
    }

    fn __repr__(&self) -> String {
        format!(
            "FloatingRobot({:?}, nq={}, nv={}, links={})",
            self.inner.name(),
            self.inner.nq(),
            self.inner.nv(),
            self.fixed().links().len()
        )
    }

    /// Floating robots are equal when their trees are.
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyFloatingRobot>()
            .map(|o| *o.get().inner == *self.inner)
            .unwrap_or(false)
    }

    /// A hash consistent with ==.
    fn __hash__(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        "floating".hash(&mut h);
        self.inner.name().hash(&mut h);
        self.inner.joint_names().hash(&mut h);
        self.fixed().link_names().hash(&mut h);
        h.finish()
    }

    /// Pickles as its tree (`fixed_base`).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (Py<PyRobot>,))> {
        let cls = py.get_type::<PyFloatingRobot>().into_any();
        Ok((cls, (self.tree.clone_ref(py),)))
    }

    /// The same robot with another gravity vector (world frame).
    fn with_gravity(&self, py: Python<'_>, gravity: &Bound<'_, PyAny>) -> PyResult<Self> {
        let tree = self
            .tree
            .bind(py)
            .call_method1("with_gravity", (gravity,))?;
        let tree: PyRef<'_, PyRobot> = tree.extract()?;
        Self::from_tree(py, &tree)
    }

    /// q ⊕ v·dt: the base moved by its twist held for dt (M·exp(dt·v̂)), the joints by
    /// q̇·dt; the quaternion stays of unit norm. Shape (nq,) or (N, nq).
    #[pyo3(signature = (q, v, dt = 1.0))]
    fn integrate<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        dt: f64,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (nq, nv) = (self.inner.nq(), self.inner.nv());
        self.run(
            py,
            &[("q", q, nq), ("v", v, nv)],
            "integrate",
            &[nq],
            |fb, _, x, out| fb.integrate_into(x[0], x[1], dt, out),
        )
    }

    /// The velocity v (nv) with q0 ⊕ v = q1: log(M₀⁻¹M₁) for the base, q1 − q0 for the joints.
    fn difference<'py>(
        &self,
        py: Python<'py>,
        q0: &Bound<'py, PyAny>,
        q1: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (nq, nv) = (self.inner.nq(), self.inner.nv());
        self.run(
            py,
            &[("q0", q0, nq), ("q1", q1, nq)],
            "difference",
            &[nv],
            |fb, _, x, out| fb.difference_into(x[0], x[1], out),
        )
    }

    /// q0 ⊕ t·(q1 ⊖ q0): the geodesic from q0 (t = 0) to q1 (t = 1).
    fn interpolate<'py>(
        &self,
        py: Python<'py>,
        q0: &Bound<'py, PyAny>,
        q1: &Bound<'py, PyAny>,
        t: f64,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nq = self.inner.nq();
        self.run(
            py,
            &[("q0", q0, nq), ("q1", q1, nq)],
            "interpolate",
            &[nq],
            |fb, _, x, out| {
                out.copy_from_slice(&fb.interpolate(x[0], x[1], t)?);
                Ok(())
            },
        )
    }

    /// The neutral configuration: the base at the world origin, unrotated, joints at 0.
    fn neutral<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.neutral())
    }

    /// A random configuration: the base uniform in [−1, 1]³ m with a uniformly random
    /// orientation, each joint uniform within its limits ([−π, π] or [−1, 1] m where it has
    /// none). `seed` (an int) makes it repeatable.
    #[pyo3(signature = (seed = None))]
    fn random_configuration<'py>(
        &self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.random_configuration(seed))
    }

    /// q with its quaternion scaled to unit norm.
    fn normalize<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nq = self.inner.nq();
        let states = States::read_widths(&[("q", q, nq)])?;
        let views = states.all_views();
        let fb = &*self.inner;
        states.run(
            py,
            self.fixed(),
            &self.ws,
            "normalize",
            &[nq],
            |_, k, out| {
                out.copy_from_slice(&fb.normalize(views[0].row(k))?);
                Ok(())
            },
        )
    }

    /// The 4×4 pose of the tool (or of the named link) in the world.
    #[pyo3(signature = (q, link = None))]
    fn forward_kinematics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        link: Option<&str>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let l = self.link_arg(link)?;
        self.fixed().target_link(l).map_err(to_py_err)?;
        self.run(
            py,
            &[("q", q, self.inner.nq())],
            "forward_kinematics",
            &[4, 4],
            |fb, ws, x, out| {
                write_pose(&fb.frame_pose(ws, x[0], l)?, out);
                Ok(())
            },
        )
    }

    /// The world pose of every link frame, shape (links, 4, 4).
    fn link_poses<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nl = self.fixed().links().len();
        self.run(
            py,
            &[("q", q, self.inner.nq())],
            "link_poses",
            &[nl, 4, 4],
            |fb, ws, x, out| {
                for (i, p) in fb.link_poses(ws, x[0])?.iter().enumerate() {
                    write_pose(p, &mut out[16 * i..16 * (i + 1)]);
                }
                Ok(())
            },
        )
    }

    /// The 6 × nv Jacobian, rows [v; ω], of the tool (or the named link's origin):
    /// `frame="world"` in world axes (Pinocchio's LOCAL_WORLD_ALIGNED), `"local"` in the
    /// frame's own axes (LOCAL).
    #[pyo3(signature = (q, frame = "world", link = None))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: &str,
        link: Option<&str>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let fr = JacobianFrame::parse(frame).map_err(to_py_err)?;
        let l = self.link_arg(link)?;
        self.fixed().target_link(l).map_err(to_py_err)?;
        let nv = self.inner.nv();
        self.run(
            py,
            &[("q", q, self.inner.nq())],
            "jacobian",
            &[6, nv],
            |fb, ws, x, out| fb.jacobian_into(ws, x[0], l, fr, out),
        )
    }

    /// J̇(q, v), 6 × nv, of the tool (or the named link's origin) along the velocity v:
    /// `frame="world"` in world axes (Pinocchio's `getFrameJacobianTimeVariation` with
    /// LOCAL_WORLD_ALIGNED), `"local"` in the frame's own axes (LOCAL). J̇v is the classical
    /// acceleration of the point at v̇ = 0.
    #[pyo3(signature = (q, v, frame = "world", link = None))]
    fn jacobian_dot<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        frame: &str,
        link: Option<&str>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let fr = JacobianFrame::parse(frame).map_err(to_py_err)?;
        let l = self.link_arg(link)?;
        self.fixed().target_link(l).map_err(to_py_err)?;
        let (nq, nv) = (self.inner.nq(), self.inner.nv());
        self.run(
            py,
            &[("q", q, nq), ("v", v, nv)],
            "jacobian_dot",
            &[6, nv],
            |fb, ws, x, out| fb.jacobian_dot_into(ws, x[0], x[1], l, fr, out),
        )
    }

    /// The classical acceleration [p̈; ω̇] (6, world axes) of the tool (or the named link's
    /// origin): J a + J̇ v (Pinocchio's `getFrameClassicalAcceleration`, LOCAL_WORLD_ALIGNED).
    #[pyo3(signature = (q, v, a, link = None))]
    fn tool_acceleration<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        a: &Bound<'py, PyAny>,
        link: Option<&str>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let l = self.link_arg(link)?;
        self.fixed().target_link(l).map_err(to_py_err)?;
        let (nq, nv) = (self.inner.nq(), self.inner.nv());
        self.run(
            py,
            &[("q", q, nq), ("v", v, nv), ("a", a, nv)],
            "tool_acceleration",
            &[6],
            |fb, ws, x, out| fb.tool_acceleration_into(ws, x[0], x[1], x[2], l, out),
        )
    }

    /// τ (nv) by Newton–Euler: the base wrench [f; n] (base frame), then the joint torques,
    /// that give the acceleration `a` (nv) at (q, v).
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        a: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (nq, nv) = (self.inner.nq(), self.inner.nv());
        self.run_rows(
            py,
            &[("q", q, nq), ("v", v, nv), ("a", a, nv)],
            "inverse_dynamics",
            &[nv],
            |fb, ws, x, out| fb.rnea_into(ws, x[0], x[1], x[2], out),
            |fb, x, out| fb.inverse_dynamics_rows(x[0], x[1], x[2], out),
        )
    }

    /// C(q, v)v + G(q), nv values.
    fn bias_torques<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (nq, nv) = (self.inner.nq(), self.inner.nv());
        self.run(
            py,
            &[("q", q, nq), ("v", v, nv)],
            "bias_torques",
            &[nv],
            |fb, ws, x, out| fb.bias_forces_into(ws, x[0], x[1], out),
        )
    }

    /// G(q), nv values: the first six the base wrench that holds the robot up.
    fn gravity_torques<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.inner.nv();
        self.run_rows(
            py,
            &[("q", q, self.inner.nq())],
            "gravity_torques",
            &[nv],
            |fb, ws, x, out| fb.gravity_into(ws, x[0], out),
            |fb, x, out| fb.gravity_rows(x[0], out),
        )
    }

    /// H(q), nv × nv, by CRBA.
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.inner.nv();
        self.run_rows(
            py,
            &[("q", q, self.inner.nq())],
            "mass_matrix",
            &[nv, nv],
            |fb, ws, x, out| fb.crba_into(ws, x[0], out),
            |fb, x, out| fb.mass_matrix_rows(x[0], out),
        )
    }

    /// (∂τ/∂q, ∂τ/∂v) of inverse dynamics, each (nv, nv) ((N, nv, nv) for a batch), the
    /// derivative in q taken in the tangent space: column k is d/dε τ(q ⊕ ε eₖ, v, a), with
    /// ⊕ `integrate` (Pinocchio's `computeRNEADerivatives`). ∂τ/∂a is `mass_matrix(q)`.
    fn inverse_dynamics_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        a: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let (nq, nv) = (self.inner.nq(), self.inner.nv());
        self.run_parts_rows(
            py,
            &[("q", q, nq), ("v", v, nv), ("a", a, nv)],
            "inverse_dynamics_derivatives",
            &[&[nv, nv], &[nv, nv]],
            |fb, ws, x, out| {
                let (dq, dv) = out.split_at_mut(nv * nv);
                fb.rnea_derivatives_into(ws, x[0], x[1], x[2], dq, dv)
            },
            |fb, x, out| fb.inverse_dynamics_derivatives_rows(x[0], x[1], x[2], out),
        )
    }

    /// (∂v̇/∂q, ∂v̇/∂v, ∂v̇/∂τ = H⁻¹) of forward dynamics, each (nv, nv) ((N, nv, nv) for a
    /// batch), q in the tangent space as in `inverse_dynamics_derivatives`:
    /// ∂v̇/∂x = −H⁻¹ ∂τ/∂x at v̇ = FD(q, v, τ) (Pinocchio's `computeABADerivatives`).
    fn forward_dynamics_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let (nq, nv) = (self.inner.nq(), self.inner.nv());
        self.run_parts_rows(
            py,
            &[("q", q, nq), ("v", v, nv), ("tau", tau, nv)],
            "forward_dynamics_derivatives",
            &[&[nv, nv], &[nv, nv], &[nv, nv]],
            |fb, ws, x, out| {
                let (dq, rest) = out.split_at_mut(nv * nv);
                let (dv, minv) = rest.split_at_mut(nv * nv);
                fb.aba_derivatives_into(ws, x[0], x[1], x[2], dq, dv, minv)
            },
            |fb, x, out| fb.forward_dynamics_derivatives_rows(x[0], x[1], x[2], out),
        )
    }

    /// (A, B) of one step of length `dt` of `simulate`'s integrator ("euler": semi-implicit,
    /// or "rk4") from (q, v) under `tau` held over the step: δx' = A δx + B δτ, A (2nv, 2nv)
    /// and B (2nv, nv) ((N, ...) for a batch), x = (q, v) with δq in the tangent spaces
    /// (at q for the columns, at q' for the rows; Pinocchio's `dIntegrate` convention).
    #[pyo3(signature = (q, v, tau, dt, method = "rk4"))]
    fn step_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        dt: f64,
        method: &str,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let m = robodyn::algorithms::linearize::StepMethod::parse(method).map_err(to_py_err)?;
        let (nq, nv) = (self.inner.nq(), self.inner.nv());
        self.run_parts(
            py,
            &[("q", q, nq), ("v", v, nv), ("tau", tau, nv)],
            "step_derivatives",
            &[&[2 * nv, 2 * nv], &[2 * nv, nv]],
            |fb, ws, x, out| {
                let (a, b) = out.split_at_mut(4 * nv * nv);
                fb.step_derivatives_into(ws, x[0], x[1], x[2], dt, m, a, b)
            },
        )
    }

    /// (A, B) of MuJoCo's semi-implicit Euler step of length `dt` (`mj_step` with
    /// `opt.integrator` Euler, passive forces and constraints off) in MuJoCo's coordinates:
    /// the analytical counterpart of `mujoco.mjd_transitionFD`. (qpos, qvel) is MuJoCo's
    /// state (free joint first: [x y z qw qx qy qz, …], [ṗ world, ω body, …]) and `qfrc`
    /// MuJoCo's generalized force (`qfrc_applied`) held over the step; A (2nv, 2nv) maps
    /// [δqpos (as `mj_differentiatePos`); δqvel] to the next step's, B (2nv, nv) maps δqfrc.
    fn mujoco_step_derivatives<'py>(
        &self,
        py: Python<'py>,
        qpos: &Bound<'py, PyAny>,
        qvel: &Bound<'py, PyAny>,
        qfrc: &Bound<'py, PyAny>,
        dt: f64,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let (nq, nv) = (self.inner.nq(), self.inner.nv());
        self.run_parts(
            py,
            &[("qpos", qpos, nq), ("qvel", qvel, nv), ("qfrc", qfrc, nv)],
            "mujoco_step_derivatives",
            &[&[2 * nv, 2 * nv], &[2 * nv, nv]],
            |fb, ws, x, out| {
                let (a, b) = out.split_at_mut(4 * nv * nv);
                fb.mujoco_step_derivatives_into(ws, x[0], x[1], x[2], dt, a, b)
            },
        )
    }

    /// C(q, v), nv × nv: C v = b − G and Ḣ − 2C skew-symmetric (C = Σ Jₖᵀ(IₖJ̇ₖ +
    /// vₖ×*IₖJₖ) over the bodies, in world coordinates).
    fn coriolis_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (nq, nv) = (self.inner.nq(), self.inner.nv());
        self.run(
            py,
            &[("q", q, nq), ("v", v, nv)],
            "coriolis_matrix",
            &[nv, nv],
            |fb, ws, x, out| fb.coriolis_matrix_into(ws, x[0], x[1], out),
        )
    }

    /// H(q)⁻¹, nv × nv, by the articulated-body recursion with the base as its root (no
    /// H formed, factorised or inverted).
    fn mass_matrix_inverse<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.inner.nv();
        self.run_rows(
            py,
            &[("q", q, self.inner.nq())],
            "mass_matrix_inverse",
            &[nv, nv],
            |fb, ws, x, out| fb.minverse_into(ws, x[0], out),
            |fb, x, out| fb.mass_matrix_inverse_rows(x[0], out),
        )
    }

    /// (A, B) of the continuous-time linearization δẋ = A δx + B δτ at (q, v, tau), x = (q,
    /// v) with δq in the tangent space at q: A = [[−ad_v, 1], [∂v̇/∂q, ∂v̇/∂v]] (2nv, 2nv),
    /// B = [[0], [H⁻¹]] (2nv, nv); −ad_v (the free joint's block, v its twist) is the
    /// tangent carried by the base's own motion, so that one Euler step of length h has
    /// A_d = 1 + hA + O(h²).
    fn linearize<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let (nq, nv) = (self.inner.nq(), self.inner.nv());
        self.run_parts(
            py,
            &[("q", q, nq), ("v", v, nv), ("tau", tau, nv)],
            "linearize",
            &[&[2 * nv, 2 * nv], &[2 * nv, nv]],
            |fb, ws, x, out| {
                let (a, b) = out.split_at_mut(4 * nv * nv);
                fb.linearize_into(ws, x[0], x[1], x[2], a, b)
            },
        )
    }

    /// τ = JᵀF (nv): the generalized forces with which the tool (or the named link) exerts
    /// the wrench F = [f; m] (world axes, moment about the frame's origin; (6,) or (N, 6)
    /// beside a batch) on its environment. The first six are the base wrench (base frame).
    #[pyo3(signature = (q, wrench, link = None))]
    fn static_torques<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        wrench: &Bound<'py, PyAny>,
        link: Option<&str>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let l = self.link_arg(link)?;
        self.fixed().target_link(l).map_err(to_py_err)?;
        let (nq, nv) = (self.inner.nq(), self.inner.nv());
        self.run(
            py,
            &[("q", q, nq), ("wrench", wrench, 6)],
            "static_torques",
            &[nv],
            |fb, ws, x, out| {
                let w: [f64; 6] = x[1].try_into().expect("six values");
                fb.static_torques_into(ws, x[0], &w, l, out)
            },
        )
    }

    /// The same floating robot with joints of the tree locked (see `Robot.lock_joints`): `q`
    /// None (zeros), a dict by joint name, or the locked joints' values in the order of
    /// `names`. The free joint itself cannot be locked (`fixed_base` is the robot with the
    /// base held).
    #[pyo3(signature = (names, q = None))]
    fn lock_joints(
        &self,
        py: Python<'_>,
        names: &Bound<'_, PyAny>,
        q: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let root = robodyn::floating::ROOT_JOINT;
        let given: Vec<String> = if let Ok(s) = names.extract::<String>() {
            vec![s]
        } else {
            names.extract().unwrap_or_default()
        };
        if given.iter().any(|n| n == root) {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "names: expected joints of the tree, got {root:?} (the free joint; `fixed_base` is the robot with its base held)"
            )));
        }
        let tree = self.tree.bind(py).borrow();
        let locked = tree.lock_joints(names, q)?;
        Self::from_tree(py, &locked)
    }

    /// The tree as a URDF document (see `Robot.to_urdf`); `Robot.from_urdf_string(xml,
    /// floating_base=True)` loads this robot back.
    fn to_urdf(&self) -> String {
        self.fixed().to_urdf()
    }

    /// The acceleration (nv) under the generalized forces `tau` (nv; zeros in the first six
    /// for an unactuated base).
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (nq, nv) = (self.inner.nq(), self.inner.nv());
        self.run_rows(
            py,
            &[("q", q, nq), ("v", v, nv), ("tau", tau, nv)],
            "forward_dynamics",
            &[nv],
            |fb, ws, x, out| fb.forward_dynamics_into(ws, x[0], x[1], x[2], out),
            |fb, x, out| fb.forward_dynamics_rows(x[0], x[1], x[2], out),
        )
    }

    /// The kinetic energy ½vᵀH(q)v, J.
    fn kinetic_energy<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (nq, nv) = (self.inner.nq(), self.inner.nv());
        let batched = States::read_widths(&[("q", q, nq)])?.rows.is_some();
        let out = self.run(
            py,
            &[("q", q, nq), ("v", v, nv)],
            "kinetic_energy",
            &[],
            |fb, ws, x, out| {
                out[0] = fb.kinetic_energy(ws, x[0], x[1])?;
                Ok(())
            },
        )?;
        PyRobot::scalar_or_array(py, out, batched)
    }

    /// The potential energy −m g·c of gravity, J.
    fn potential_energy<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let nq = self.inner.nq();
        let batched = States::read_widths(&[("q", q, nq)])?.rows.is_some();
        let out = self.run(
            py,
            &[("q", q, nq)],
            "potential_energy",
            &[],
            |fb, ws, x, out| {
                out[0] = fb.potential_energy(ws, x[0])?;
                Ok(())
            },
        )?;
        PyRobot::scalar_or_array(py, out, batched)
    }

    /// The centre of mass (3,), world frame.
    fn center_of_mass<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.run_rows(
            py,
            &[("q", q, self.inner.nq())],
            "center_of_mass",
            &[3],
            |fb, ws, x, out| {
                out.copy_from_slice(fb.center_of_mass(ws, x[0])?.as_slice());
                Ok(())
            },
            |fb, x, out| fb.center_of_mass_rows(x[0], out),
        )
    }

    /// J_c = ∂c/∂q, 3 × nv, world frame.
    fn com_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.inner.nv();
        self.run_rows(
            py,
            &[("q", q, self.inner.nq())],
            "com_jacobian",
            &[3, nv],
            |fb, ws, x, out| fb.com_jacobian_into(ws, x[0], out),
            |fb, x, out| fb.com_jacobian_rows(x[0], out),
        )
    }

    /// A_g (6 × nv): h_g = A_g v, rows [linear; angular about the centre of mass], world
    /// axes (Pinocchio's `ccrba`).
    fn centroidal_momentum_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let nv = self.inner.nv();
        self.run_rows(
            py,
            &[("q", q, self.inner.nq())],
            "centroidal_momentum_matrix",
            &[6, nv],
            |fb, ws, x, out| fb.centroidal_map_into(ws, x[0], out).map(|_| ()),
            |fb, x, out| fb.centroidal_map_rows(x[0], out),
        )
    }

    /// Ȧ_g (6 × nv), the rate of A_g along v (Pinocchio's `dccrba`): ḣ_g = A_g v̇ + Ȧ_g v,
    /// world axes.
    fn centroidal_momentum_matrix_dot<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (nq, nv) = (self.inner.nq(), self.inner.nv());
        self.run(
            py,
            &[("q", q, nq), ("v", v, nv)],
            "centroidal_momentum_matrix_dot",
            &[6, nv],
            |fb, ws, x, out| fb.centroidal_map_dot_into(ws, x[0], x[1], out),
        )
    }

    /// h_g = A_g v (6,): [linear momentum; angular momentum about the centre of mass].
    fn centroidal_momentum<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (nq, nv) = (self.inner.nq(), self.inner.nv());
        self.run(
            py,
            &[("q", q, nq), ("v", v, nv)],
            "centroidal_momentum",
            &[6],
            |fb, ws, x, out| fb.centroidal_momentum_into(ws, x[0], x[1], out),
        )
    }
}

#[pymethods]
impl PyFloatingRobot {
    /// The inertial parameters π, shape (10 + 10·n [+ n] [+ 2n],): the root body's ten
    /// [m, m·cx, m·cy, m·cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz] (the links fixed to the base,
    /// lumped, about the base origin in base axes: Pinocchio's `root_joint` body), then the
    /// tree's as `Robot.inertial_parameters(friction, motor_inertia)` gives them;
    /// τ = regressor(q, v, a, friction, motor_inertia) @ π.
    #[pyo3(signature = (friction = false, motor_inertia = false))]
    fn inertial_parameters<'py>(
        &self,
        py: Python<'py>,
        friction: bool,
        motor_inertia: bool,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let l = layout_of(friction, motor_inertia);
        let pi = self.inner.inertial_parameters(l).map_err(to_py_err)?;
        Ok(PyArray1::from_slice(py, pi.as_slice()))
    }

    /// A new robot with the inertial parameters `pi`, laid out as `inertial_parameters`
    /// gives them: the root body's go to the root link (the other links fixed to the base
    /// then carry none). Bad values are ValueErrors and bodies that are not physically
    /// consistent PhysicalConsistencyWarnings, as for `Robot.with_inertial_parameters`.
    #[pyo3(signature = (pi, friction = false, motor_inertia = false))]
    fn with_inertial_parameters(
        &self,
        py: Python<'_>,
        pi: &Bound<'_, PyAny>,
        friction: bool,
        motor_inertia: bool,
    ) -> PyResult<Self> {
        let l = layout_of(friction, motor_inertia);
        let p = self.inner.parameter_count(l);
        let values = parameter_vector(pi, p)?;
        let old = self.inner.inertial_parameters(l).map_err(to_py_err)?;
        let robot = self
            .inner
            .with_inertial_parameters(&values, l)
            .map_err(to_py_err)?;
        warn_unphysical_bodies(py, &values, old.as_slice(), &robot.joint_names())?;
        let tree = self.tree.borrow(py);
        Self::wrap(py, &tree, robot)
    }

    /// The joint-torque regressor Y(q, v, a), shape (nv, p) ((N, nv, p) for a batch):
    /// τ = Y @ π with π = inertial_parameters(friction, motor_inertia) is
    /// inverse_dynamics(q, v, a) (plus B·q̇ + Fc·sign(q̇) on the joints with `friction`).
    /// The first six rows are the base wrench, the first ten columns the root body's.
    #[pyo3(signature = (q, v, a, friction = false, motor_inertia = false))]
    fn regressor<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        a: &Bound<'py, PyAny>,
        friction: bool,
        motor_inertia: bool,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let l = layout_of(friction, motor_inertia);
        let (nq, nv) = (self.inner.nq(), self.inner.nv());
        let p = self.inner.parameter_count(l);
        self.run(
            py,
            &[("q", q, nq), ("v", v, nv), ("a", a, nv)],
            "regressor",
            &[nv, p],
            |fb, ws, x, out| fb.regressor_into(ws, x[0], x[1], x[2], l, out),
        )
    }

    /// The operational-space dynamics (Λ, μ, p) of the tool or of the named link's origin
    /// (Khatib 1987) with the base floating: F = Λ ẍ + μ + p is the wrench at that frame
    /// (world axes, [f; m], τ = JᵀF with J = jacobian(q, "world", link)) that gives it the
    /// classical acceleration ẍ, Λ = (J H⁻¹ Jᵀ)⁻¹, μ = Λ(J H⁻¹(b − G) − J̇v), p = Λ J H⁻¹ G.
    /// `mask` (six booleans for [vx, vy, vz, ωx, ωy, ωz]) selects the task rows and
    /// `damping` the damped inverse near singular rows, as for `Robot.task_space_dynamics`.
    /// Shapes (m, m), (m,), (m,); (N, m, m), (N, m), (N, m) for a batch.
    #[pyo3(signature = (q, v, link = None, mask = None, damping = 1e-8))]
    fn task_space_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        link: Option<&str>,
        mask: Option<&Bound<'py, PyAny>>,
        damping: f64,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let l = self.link_arg(link)?;
        self.fixed().target_link(l).map_err(to_py_err)?;
        let mask = mask_arg(mask)?;
        if !(damping.is_finite() && damping >= 0.0) {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "damping: expected a finite number ≥ 0, got {damping}"
            )));
        }
        let rows: Vec<usize> = (0..6).filter(|&k| mask[k]).collect();
        let m = rows.len();
        let (nq, nv) = (self.inner.nq(), self.inner.nv());
        self.run_parts(
            py,
            &[("q", q, nq), ("v", v, nv)],
            "task_space_dynamics",
            &[&[m, m], &[m], &[m]],
            |fb, ws, x, out| {
                let d = fb.task_space_dynamics_into(ws, x[0], x[1], l, &mask, damping)?;
                for (i, &a) in rows.iter().enumerate() {
                    for (j, &b) in rows.iter().enumerate() {
                        out[i * m + j] = d.lambda[(a, b)];
                    }
                    out[m * m + i] = d.mu[a];
                    out[m * m + m + i] = d.p[a];
                }
                Ok(())
            },
        )
    }

    /// The regressors of a batch stacked for least squares: shape (N·nv, p), rows
    /// k·nv .. k·nv + nv being Y of state k (a single state gives (nv, p)).
    #[pyo3(signature = (q, v, a, friction = false, motor_inertia = false))]
    fn regressor_stack<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        a: &Bound<'py, PyAny>,
        friction: bool,
        motor_inertia: bool,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let y = self.regressor(py, q, v, a, friction, motor_inertia)?;
        let shape = y.shape().to_vec();
        if shape.len() == 3 {
            y.reshape(vec![shape[0] * shape[1], shape[2]])
        } else {
            Ok(y)
        }
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyFloatingRobot>()?;
    m.add_class::<PyFloatingSimulationResult>()
}

/// The record of `FloatingRobot.simulate`: one row per step, t = 0 included.
#[pyclass(frozen, name = "FloatingSimulationResult", module = "robodyn")]
pub struct PyFloatingSimulationResult {
    /// Times, s, shape (steps + 1,).
    #[pyo3(get)]
    t: Py<PyAny>,
    /// Configurations, shape (steps + 1, nq).
    #[pyo3(get)]
    q: Py<PyAny>,
    /// Velocities, shape (steps + 1, nv).
    #[pyo3(get)]
    v: Py<PyAny>,
    /// Generalized forces applied, shape (steps + 1, nv).
    #[pyo3(get)]
    tau: Py<PyAny>,
    /// Contact forces, shape (steps + 1, m) (m = 0 without contacts).
    #[pyo3(get)]
    forces: Py<PyAny>,
}

#[pymethods]
impl PyFloatingRobot {
    /// Simulates from (q0, v0) for `t_final` s in steps of `dt` on the configuration space
    /// (q ⊕ v·dt: the quaternion stays of unit norm). `torque`: None (zero), an array (nv,)
    /// held constant, or a callable (t, q, v) -> (nv,) (the first six act on the base).
    /// `method`: "rk4" (default), "euler" (semi-implicit) or "dopri5" (Dormand–Prince 5(4),
    /// its steps adapted to `rtol`, `atol` within each dt, each stage taken in the tangent
    /// space at the step's start). With `contacts` (a list of
    /// robodyn.Contact) the accelerations are the constrained dynamics with Baumgarte
    /// gains `baumgarte` = (kp, kd) and `damping`; their forces are recorded. Bad gains, a
    /// singular contact set or a massless body are a ValueError before the first step.
    #[pyo3(signature = (q0, v0, t_final, dt = 1e-3, torque = None, method = "rk4", contacts = None, baumgarte = None, damping = 0.0, rtol = 1e-8, atol = 1e-10))]
    #[allow(clippy::too_many_arguments)]
    fn simulate(
        &self,
        py: Python<'_>,
        q0: &Bound<'_, PyAny>,
        v0: &Bound<'_, PyAny>,
        t_final: f64,
        dt: f64,
        torque: Option<&Bound<'_, PyAny>>,
        method: &str,
        contacts: Option<&Bound<'_, PyAny>>,
        baumgarte: Option<(f64, f64)>,
        damping: f64,
        rtol: f64,
        atol: f64,
    ) -> PyResult<PyFloatingSimulationResult> {
        let fb = &*self.inner;
        let (nq, nv) = (fb.nq(), fb.nv());
        let q0 = super::arrays::vector_arg("q0", q0, nq)?;
        let v0 = super::arrays::vector_arg("v0", v0, nv)?;
        let contacts = match contacts.filter(|c| !c.is_none()) {
            Some(c) => super::contact::contacts_arg(self.fixed(), c)?,
            None => Vec::new(),
        };
        let r = super::contact::simulate_multibody(
            py,
            fb,
            &q0,
            &v0,
            t_final,
            dt,
            torque,
            (method, rtol, atol),
            &contacts,
            baumgarte,
            damping,
        )?;
        let rows = r.t.len();
        let m = if rows == 0 { 0 } else { r.forces.len() / rows };
        let shaped = |data: Vec<f64>, width: usize| -> PyResult<Py<PyAny>> {
            Ok(PyArray1::from_vec(py, data)
                .reshape([rows, width])?
                .into_any()
                .unbind())
        };
        Ok(PyFloatingSimulationResult {
            t: PyArray1::from_vec(py, r.t).into_any().unbind(),
            q: shaped(r.q, nq)?,
            v: shaped(r.v, nv)?,
            tau: shaped(r.tau, nv)?,
            forces: shaped(r.forces, m)?,
        })
    }
}

/// The first `n` (at most three) of the slices `g(0)`, `g(1)`, … in an array.
fn gather<'a>(n: usize, g: impl Fn(usize) -> &'a [f64]) -> [&'a [f64]; 3] {
    let mut x: [&[f64]; 3] = [&[]; 3];
    for (k, r) in x.iter_mut().enumerate().take(n) {
        *r = g(k);
    }
    x
}
