//! URDF loading, physical-consistency findings and the model's read-back accessors.

use super::arrays::write_pose;
use super::dh::PyDHLink;
use super::robot::PyRobot;
use super::to_py_err;
use pyo3::exceptions::PyUserWarning;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use robodyn::{PhysicalFinding, UrdfOptions};
use std::ffi::CString;

pyo3::create_exception!(
    robodyn,
    PhysicalConsistencyWarning,
    PyUserWarning,
    "A link's inertia tensor that no mass distribution has (not positive semi-definite, or \
     breaking the triangle inequality). The model loads; `strict=True` refuses it."
);

/// Warns once per finding, as a PhysicalConsistencyWarning.
pub(crate) fn warn_findings(py: Python<'_>, findings: &[PhysicalFinding]) -> PyResult<()> {
    let category = py.get_type::<PhysicalConsistencyWarning>();
    for f in findings {
        let message = CString::new(f.to_string()).unwrap_or_default();
        PyErr::warn(py, category.as_any(), &message, 2)?;
    }
    Ok(())
}

fn options(
    tip: Option<&str>,
    mimic: bool,
    strict: bool,
    floating_base: bool,
) -> PyResult<UrdfOptions> {
    Ok(UrdfOptions {
        tip: tip.map(str::to_string),
        strict,
        mimic,
        floating_base,
    })
}

/// The loaded robot as Python sees it: a `FloatingRobot` when asked for.
fn loaded(py: Python<'_>, load: robodyn::UrdfLoad, floating_base: bool) -> PyResult<Py<PyAny>> {
    warn_findings(py, &load.findings)?;
    PyRobot::wrap(load.robot).floating_if(py, floating_base)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add(
        "PhysicalConsistencyWarning",
        m.py().get_type::<PhysicalConsistencyWarning>(),
    )
}

#[pymethods]
impl PyRobot {
    /// A robot from a URDF file (fixed base). `tip` names the tool link. By default:
    /// the single leaf of the link tree; for a serial chain that ends in several fixed frames
    /// on its last body (UR5's `ee_link` and `tool0`), the last of them in file order
    /// (`tool0`); a tree has no default tool. Visual, collision, material, gazebo,
    /// transmission and unknown or namespaced elements are ignored. Inertias that are not physically consistent load
    /// with a `PhysicalConsistencyWarning` naming the link; `strict=True` makes them a
    /// ValueError. `mimic=True` enforces `<mimic>`: a mimic joint follows the joint it names,
    /// q_m = multiplier·q + offset, and the robot's coordinates (q, `n`, `joint_names`, the
    /// limits) are the other joints only; poses, Jacobians, inverse and forward dynamics, H,
    /// C, gravity, energies and simulation work in them (forward dynamics by CRBA and
    /// Cholesky), other algorithms refuse such a robot. `mimic=False` (the default) loads
    /// mimic joints as independent joints. `floating_base=True` returns a `FloatingRobot`:
    /// the root link on a free joint `root_joint` (Pinocchio's `JointModelFreeFlyer`); a
    /// URDF whose massless root link (the world) is joined to the base by a `floating` joint
    /// needs it, that joint becoming `root_joint` (without it such a joint is a ValueError).
    #[staticmethod]
    #[pyo3(signature = (path, tip = None, mimic = false, strict = false, floating_base = false))]
    fn from_urdf(
        py: Python<'_>,
        path: std::path::PathBuf,
        tip: Option<&str>,
        mimic: bool,
        strict: bool,
        floating_base: bool,
    ) -> PyResult<Py<PyAny>> {
        let options = options(tip, mimic, strict, floating_base)?;
        let load = py
            .detach(|| robodyn::load_urdf(&path, &options))
            .map_err(to_py_err)?;
        loaded(py, load, floating_base)
    }

    /// A robot from URDF text; see `from_urdf`.
    #[staticmethod]
    #[pyo3(signature = (xml, tip = None, mimic = false, strict = false, floating_base = false))]
    fn from_urdf_string(
        py: Python<'_>,
        xml: &str,
        tip: Option<&str>,
        mimic: bool,
        strict: bool,
        floating_base: bool,
    ) -> PyResult<Py<PyAny>> {
        let options = options(tip, mimic, strict, floating_base)?;
        let load = robodyn::load_urdf_string(xml, &options).map_err(to_py_err)?;
        loaded(py, load, floating_base)
    }

    /// The mimic joints of a robot loaded with `mimic=True`, one tuple (joint, mimicked,
    /// multiplier, offset) each: `joint` follows `mimicked` as
    /// q_joint = multiplier·q_mimicked + offset. Empty for a robot without mimic joints
    /// (also one loaded with `mimic=False`, whose mimic joints are independent joints).
    #[getter]
    fn mimic_joints(&self) -> Vec<(String, String, f64, f64)> {
        self.inner
            .mimic_joints()
            .iter()
            .map(|m| (m.joint.clone(), m.mimicked.clone(), m.multiplier, m.offset))
            .collect()
    }

    /// The physical inconsistencies of the links' inertias, one message per finding naming
    /// the link (empty for a consistent model): tensors about the centre of mass that are not
    /// positive semi-definite or break the triangle inequality of the principal moments.
    fn check_physical(&self) -> Vec<String> {
        self.inner
            .check_physical()
            .iter()
            .map(ToString::to_string)
            .collect()
    }
}

fn pose_array<'py>(py: Python<'py>, pose: &robodyn::Pose) -> Bound<'py, numpy::PyArray2<f64>> {
    let mut v = [0.0; 16];
    write_pose(pose, &mut v);
    let rows: Vec<Vec<f64>> = v.chunks(4).map(<[f64]>::to_vec).collect();
    numpy::PyArray2::from_vec2(py, &rows).expect("4×4")
}

#[pymethods]
impl PyRobot {
    /// Joint velocity limits, shape (n,) (inf where none).
    #[getter]
    fn qdlim<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        numpy::PyArray1::from_vec(py, self.inner.qdlim())
    }

    /// The link named `name` as a dict: "name", "mass" (kg), "com" (centre of mass in the
    /// link frame, (3,)), "inertia" (about the centre of mass, link axes, (3, 3)), "joint" (the
    /// joint that moves it, None for a link fixed to the base) and "placement" (the link frame
    /// in that joint's frame, or in the base frame, (4, 4)).
    fn link<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyDict>> {
        let info = self.inner.link(name).map_err(to_py_err)?;
        let d = PyDict::new(py);
        d.set_item("name", &info.name)?;
        d.set_item("mass", info.mass)?;
        d.set_item(
            "com",
            numpy::PyArray1::from_vec(py, info.com.as_slice().to_vec()),
        )?;
        let rows: Vec<Vec<f64>> = (0..3)
            .map(|r| (0..3).map(|c| info.inertia[(r, c)]).collect())
            .collect();
        d.set_item(
            "inertia",
            numpy::PyArray2::from_vec2(py, &rows).expect("3×3"),
        )?;
        d.set_item("joint", info.joint)?;
        d.set_item("placement", pose_array(py, &info.placement))?;
        Ok(d)
    }

    /// The DH table the robot was built from, as a list of `DHLink` (None for a robot not
    /// built from DH parameters); its convention is `dh_convention`.
    fn dh_table(&self) -> Option<Vec<PyDHLink>> {
        self.inner
            .dh_table()
            .map(|(_, rows)| rows.iter().map(|r| PyDHLink { inner: r.clone() }).collect())
    }

    /// "standard" or "modified" for a robot built from a DH table, else None.
    #[getter]
    fn dh_convention(&self) -> Option<&'static str> {
        self.inner.dh_table().map(|(c, _)| c.as_str())
    }

    /// The base frame in the world frame, (4, 4): the product of the poses given to
    /// `with_base` (the identity unless moved).
    #[getter]
    fn base<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        pose_array(py, &self.inner.base())
    }

    /// The tool frame in the frame of its link `tool_link`, (4, 4).
    #[getter]
    fn tool<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        pose_array(py, &self.inner.tool().1)
    }

    /// The link that carries the tool frame.
    #[getter]
    fn tool_link(&self) -> String {
        self.inner.tool().0.to_string()
    }

    /// The robot as a URDF document that `Robot.from_urdf_string` loads back to the same
    /// kinematics and dynamics (joint order, link frames, inertias, limits, friction; rotor
    /// inertias, gear ratios, gravity and the tool in elements of robodyn's namespace, which
    /// other readers ignore).
    fn to_urdf(&self) -> String {
        self.inner.to_urdf()
    }
}
