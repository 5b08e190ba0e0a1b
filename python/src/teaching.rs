//! What the pictures and the symbolic equations of motion read from a robot: its DH table
//! and its kinematic tree posed at one configuration (`robodyn.plot`, `robodyn.symbolic`).

use super::arrays::{vector_arg, with_workspace, write_pose};
use super::robot::PyRobot;
use super::to_py_err;
use numpy::PyArray1;
use pyo3::prelude::*;
use robodyn::algorithms::forward_kinematics;

/// The joints posed at q: ⁰Mᵢ of every joint frame (n·16 values, row-major 4×4), the unit
/// axis of every joint in its frame (n·3), the parent of every joint, the joint kinds and,
/// for every link, the joint whose body carries it (None for the base).
type Skeleton<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Vec<Option<usize>>,
    Vec<&'static str>,
    Vec<Option<usize>>,
);

#[pymethods]
impl PyRobot {
    /// The kinematic tree posed at `q` (one configuration): joint poses in the base frame,
    /// joint axes in the joint frames, parents, kinds and the joint of every link.
    fn _skeleton<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Skeleton<'py>> {
        let r = &*self.inner;
        let q = vector_arg("q", q, r.n())?;
        let mut poses = vec![0.0; 16 * r.n()];
        with_workspace(r, &self.ws, |ws| -> PyResult<()> {
            let m = forward_kinematics::joint_poses(r, ws, &q).map_err(to_py_err)?;
            for (i, p) in m.iter().enumerate() {
                write_pose(p, &mut poses[16 * i..16 * (i + 1)]);
            }
            Ok(())
        })?;
        let joints = r.joints();
        let axes: Vec<f64> = joints.iter().flat_map(|j| j.axis.iter().copied()).collect();
        Ok((
            PyArray1::from_vec(py, poses),
            PyArray1::from_vec(py, axes),
            joints.iter().map(|j| j.parent).collect(),
            joints.iter().map(|j| j.kind.as_str()).collect(),
            r.links().iter().map(|l| l.joint).collect(),
        ))
    }
}
