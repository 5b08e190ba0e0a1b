//! The `DHLink` class.

use super::to_py_err;
use numpy::{AllowTypeChange, PyArrayLikeDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use robodyn::{DHLink, JointKind};

/// One row of a DH table with its link's inertial and drive parameters (SI units).
///
/// A revolute joint's variable replaces θ (θ = q + offset), a prismatic joint's replaces d.
/// `com` is the centre of mass in the link frame; `inertia` the tensor about the centre of
/// mass in link axes: a 3×3 matrix, the diagonal (3,), or (Ixx, Iyy, Izz, Ixy, Iyz, Ixz).
/// `motor_inertia` Jm and `gear_ratio` G add G²·Jm to Hᵢᵢ; `B` (viscous) and `Tc` =
/// (Tc⁺, Tc⁻) (Coulomb) are motor-side friction as in the Robotics Toolbox.
#[pyclass(name = "DHLink", module = "robodyn")]
#[derive(Clone)]
pub struct PyDHLink {
    pub(crate) inner: DHLink,
}

fn inertia_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<[[f64; 3]; 3]> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok([[0.0; 3]; 3]);
    };
    let obj = &super::arrays::real_array("inertia", obj)?;
    let a: PyArrayLikeDyn<f64, AllowTypeChange> = obj
        .extract()
        .map_err(|_| PyValueError::new_err("inertia: expected a 3×3 matrix, 3 diagonal values or 6 values (Ixx, Iyy, Izz, Ixy, Iyz, Ixz)"))?;
    let v = a.as_array();
    let s = a.shape().to_vec();
    let flat: Vec<f64> = v.iter().copied().collect();
    Ok(match s.as_slice() {
        [3, 3] => [
            [flat[0], flat[1], flat[2]],
            [flat[3], flat[4], flat[5]],
            [flat[6], flat[7], flat[8]],
        ],
        [3] => [
            [flat[0], 0.0, 0.0],
            [0.0, flat[1], 0.0],
            [0.0, 0.0, flat[2]],
        ],
        [6] => [
            [flat[0], flat[3], flat[5]],
            [flat[3], flat[1], flat[4]],
            [flat[5], flat[4], flat[2]],
        ],
        other => {
            return Err(PyValueError::new_err(format!(
                "inertia: expected shape (3, 3), (3,) or (6,), got {other:?}"
            )))
        }
    })
}

/// An optional sequence of exactly `len` floats (any sequence or array).
fn floats(name: &str, obj: Option<&Bound<'_, PyAny>>, len: usize) -> PyResult<Option<Vec<f64>>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let v: Vec<f64> = super::arrays::real_array(name, obj)?
        .call_method1("astype", ("float64",))
        .and_then(|a| a.call_method0("tolist"))
        .and_then(|l| l.extract())
        .map_err(|_| {
            PyValueError::new_err(format!(
                "{name}: expected {len} numbers, got {}",
                obj.repr().map(|r| r.to_string()).unwrap_or_default()
            ))
        })?;
    if v.len() != len {
        return Err(PyValueError::new_err(format!(
            "{name}: expected {len} numbers, got {}",
            v.len()
        )));
    }
    Ok(Some(v))
}

#[pymethods]
impl PyDHLink {
    #[new]
    #[pyo3(signature = (a = 0.0, alpha = 0.0, d = 0.0, theta = 0.0, offset = 0.0, joint = "revolute", mass = 0.0, com = None, inertia = None, motor_inertia = 0.0, gear_ratio = 1.0, qlim = None, name = None, B = 0.0, Tc = None))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn new(
        a: f64,
        alpha: f64,
        d: f64,
        theta: f64,
        offset: f64,
        joint: &str,
        mass: f64,
        com: Option<&Bound<'_, PyAny>>,
        inertia: Option<&Bound<'_, PyAny>>,
        motor_inertia: f64,
        gear_ratio: f64,
        qlim: Option<&Bound<'_, PyAny>>,
        name: Option<String>,
        B: f64,
        Tc: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let kind = JointKind::parse("joint", joint).map_err(to_py_err)?;
        let com = floats("com", com, 3)?.unwrap_or_else(|| vec![0.0; 3]);
        let tc = floats("Tc", Tc, 2)?.unwrap_or_else(|| vec![0.0; 2]);
        let qlim = floats("qlim", qlim, 2)?;
        let inner = DHLink {
            a,
            alpha,
            d,
            theta,
            offset,
            joint: kind,
            mass,
            com: [com[0], com[1], com[2]],
            inertia: inertia_arg(inertia)?,
            motor_inertia,
            gear_ratio,
            viscous_friction: B,
            coulomb_friction: [tc[0], tc[1]],
            qlim: qlim.map(|v| [v[0], v[1]]),
            name,
        };
        inner
            .validate(0)
            .map_err(|e| PyValueError::new_err(e.to_string().replacen("links[0] ", "", 1)))?;
        Ok(PyDHLink { inner })
    }

    /// Link length a (m).
    #[getter]
    fn a(&self) -> f64 {
        self.inner.a
    }
    /// Link twist α (rad).
    #[getter]
    fn alpha(&self) -> f64 {
        self.inner.alpha
    }
    /// Link offset d (m); the joint variable's entry for a prismatic joint.
    #[getter]
    fn d(&self) -> f64 {
        self.inner.d
    }
    /// Joint angle θ (rad); the joint variable's entry for a revolute joint.
    #[getter]
    fn theta(&self) -> f64 {
        self.inner.theta
    }
    /// Offset added to the joint variable.
    #[getter]
    fn offset(&self) -> f64 {
        self.inner.offset
    }
    /// "revolute" or "prismatic".
    #[getter]
    fn joint(&self) -> &'static str {
        self.inner.joint.as_str()
    }
    /// Link mass (kg).
    #[getter]
    fn mass(&self) -> f64 {
        self.inner.mass
    }
    /// Centre of mass in the link frame (m).
    #[getter]
    fn com(&self) -> (f64, f64, f64) {
        (self.inner.com[0], self.inner.com[1], self.inner.com[2])
    }
    /// Inertia tensor about the centre of mass, link axes (kg·m²), 3×3.
    #[getter]
    fn inertia<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        let rows: Vec<Vec<f64>> = self.inner.inertia.iter().map(|r| r.to_vec()).collect();
        numpy::PyArray2::from_vec2(py, &rows).expect("3×3")
    }
    /// Rotor inertia Jm, motor side (kg·m²).
    #[getter]
    fn motor_inertia(&self) -> f64 {
        self.inner.motor_inertia
    }
    /// Gear ratio G; G²·Jm adds to Hᵢᵢ.
    #[getter]
    fn gear_ratio(&self) -> f64 {
        self.inner.gear_ratio
    }
    /// Joint limits (lower, upper), or None.
    #[getter]
    fn qlim(&self) -> Option<(f64, f64)> {
        self.inner.qlim.map(|[a, b]| (a, b))
    }
    /// The link's name, or None.
    #[getter]
    fn name(&self) -> Option<String> {
        self.inner.name.clone()
    }
    /// Viscous friction B, motor side.
    #[getter(B)]
    fn viscous(&self) -> f64 {
        self.inner.viscous_friction
    }
    /// Coulomb friction (Tc⁺, Tc⁻), motor side.
    #[getter(Tc)]
    fn coulomb(&self) -> (f64, f64) {
        (
            self.inner.coulomb_friction[0],
            self.inner.coulomb_friction[1],
        )
    }

    /// Pickling and copying.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        super::pickle::reduce(py, "DHLink", &self.inner)
    }

    /// Links are equal when every parameter is (the name included).
    fn __eq__(&self, other: PyRef<'_, Self>) -> bool {
        self.inner == other.inner
    }

    /// Consistent with `==`: equal links hash alike (−0.0 and 0.0 included).
    fn __hash__(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let l = &self.inner;
        let mut h = std::collections::hash_map::DefaultHasher::new();
        let inertia = l.inertia.iter().flatten().copied();
        let qlim = l.qlim.into_iter().flatten();
        [l.a, l.alpha, l.d, l.theta, l.offset, l.mass]
            .into_iter()
            .chain(l.com)
            .chain(inertia)
            .chain([l.motor_inertia, l.gear_ratio, l.viscous_friction])
            .chain(l.coulomb_friction)
            .chain(qlim)
            // x + 0.0 maps −0.0 to 0.0, which compare equal.
            .for_each(|x| (x + 0.0).to_bits().hash(&mut h));
        l.joint.as_str().hash(&mut h);
        l.qlim.is_some().hash(&mut h);
        l.name.hash(&mut h);
        h.finish()
    }

    fn __repr__(&self) -> String {
        let l = &self.inner;
        format!(
            "DHLink(a={}, alpha={}, d={}, theta={}, offset={}, joint={:?}, mass={})",
            l.a,
            l.alpha,
            l.d,
            l.theta,
            l.offset,
            l.joint.as_str(),
            l.mass
        )
    }
}
