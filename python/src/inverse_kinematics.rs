//! Robot.inverse_kinematics and its result.

use super::arrays::{real_array, vector_arg};
use super::robot::PyRobot;
use super::to_py_err;
use numpy::{AllowTypeChange, PyArray1, PyArrayLikeDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use robodyn::algorithms::inverse_kinematics::{
    inverse_kinematics, inverse_kinematics_batch, IkOptions, IkStatus, IkWorkspace,
};
use robodyn::Pose;

/// The answer of `Robot.inverse_kinematics`: `q` the joint vector (the best found when the
/// solve failed), `success` whether the weighted residual reached `tol`, `iterations` over
/// all attempts, `restarts` used, `residual` √(eᵀ W e) at `q` (m and rad). For a batch of
/// N targets: `q` (N, n) and arrays of N for the others.
#[pyclass(frozen, name = "IKResult", module = "robodyn")]
pub struct PyIkResult {
    /// The joint vector, shape (n,) or (N, n) (the best found where a solve failed).
    #[pyo3(get)]
    q: Py<PyAny>,
    /// Whether the weighted residual reached `tol`: a bool, or (N,) bools.
    #[pyo3(get)]
    success: Py<PyAny>,
    /// Iterations over all attempts: an int, or (N,) ints.
    #[pyo3(get)]
    iterations: Py<PyAny>,
    /// Restarts used (0 when the first attempt succeeded): an int, or (N,) ints.
    #[pyo3(get)]
    restarts: Py<PyAny>,
    /// The weighted residual √(eᵀ W e) at `q`, m and rad: a float, or (N,) floats.
    #[pyo3(get)]
    residual: Py<PyAny>,
    batch: Option<usize>,
}

#[pymethods]
impl PyIkResult {
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(match self.batch {
            None => format!(
                "IKResult(success={}, iterations={}, restarts={}, residual={:.3e}, q={})",
                if self.success.bind(py).is_truthy()? {
                    "True"
                } else {
                    "False"
                },
                self.iterations.bind(py),
                self.restarts.bind(py),
                self.residual.bind(py).extract::<f64>()?,
                self.q.bind(py).repr()?
            ),
            Some(n) => {
                let ok: Vec<bool> = self.success.bind(py).extract()?;
                format!(
                    "IKResult({} targets, {} reached)",
                    n,
                    ok.iter().filter(|b| **b).count()
                )
            }
        })
    }
}

/// The target poses: (4, 4) → one, (N, 4, 4) → a batch.
fn targets_arg(obj: &Bound<'_, PyAny>) -> PyResult<(Vec<Pose>, bool)> {
    let obj = &real_array("T", obj)?;
    let array: PyArrayLikeDyn<f64, AllowTypeChange> = obj.extract().map_err(|_| {
        PyValueError::new_err("T: expected a 4×4 homogeneous transform or an (N, 4, 4) array")
    })?;
    let a = array.as_array();
    let read = |k: Option<usize>, name: &str| {
        let m = nalgebra::Matrix4::from_fn(|r, c| match k {
            None => a[[r, c]],
            Some(k) => a[[k, r, c]],
        });
        Pose::from_homogeneous(name, &m).map_err(to_py_err)
    };
    match array.shape() {
        [4, 4] => Ok((vec![read(None, "T")?], false)),
        [n, 4, 4] => {
            let poses = (0..*n)
                .map(|k| read(Some(k), &format!("T[{k}]")))
                .collect::<PyResult<Vec<_>>>()?;
            Ok((poses, true))
        }
        s => Err(PyValueError::new_err(format!(
            "T: expected shape (4, 4) or (N, 4, 4), got {s:?}"
        ))),
    }
}

/// A seed from the operating system's randomness (for seed=None).
fn fresh_seed() -> u64 {
    use std::hash::{BuildHasher, Hasher};
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u64(std::process::id() as u64);
    h.finish()
}

#[pymethods]
impl PyRobot {
    /// Joint vector q that puts the tool (or the named link) at the pose T (4×4, base
    /// frame), by Levenberg–Marquardt with Sugihara's (2011) adaptive damping
    /// λ = ½ eᵀ W e + λ̄ on the error e = [p_d − p; log(R_d Rᵀ)], restarting from random
    /// joint vectors within the limits when an attempt stalls.
    ///
    /// `q0` the start (default: the middle of the limits), `mask` six weights ≥ 0 of the
    /// rows [x, y, z, ωx, ωy, ωz] (e.g. [1, 1, 1, 0, 0, 0] for the position only),
    /// `tol` the weighted residual √(eᵀ W e) to reach, `max_iter` iterations per attempt,
    /// `max_restarts` restarts, `joint_limits` keeps every iterate (and so the answer)
    /// within the limits, `seed` seeds the restarts (None: a fresh seed per call).
    /// T of shape (N, 4, 4) solves N targets in parallel without the GIL (`q0` (n,) or
    /// (N, n)); target k uses the seed `seed + k`, so a batch equals the single solves.
    /// Returns an `IKResult`.
    #[pyo3(signature = (T, q0 = None, link = None, mask = None, tol = 1e-10, max_iter = 50, max_restarts = 100, joint_limits = true, seed = None))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn inverse_kinematics(
        &self,
        py: Python<'_>,
        T: &Bound<'_, PyAny>,
        q0: Option<&Bound<'_, PyAny>>,
        link: Option<&str>,
        mask: Option<&Bound<'_, PyAny>>,
        tol: f64,
        max_iter: i64,
        max_restarts: i64,
        joint_limits: bool,
        seed: Option<u64>,
    ) -> PyResult<PyIkResult> {
        let r = &*self.inner;
        let n = r.n();
        let l = self.link_arg(link)?;
        r.target_link(l).map_err(to_py_err)?;
        let (targets, batched) = targets_arg(T)?;
        let m = targets.len();
        let mut opts = IkOptions {
            tol,
            joint_limits,
            seed: seed.unwrap_or_else(fresh_seed),
            ..IkOptions::default()
        };
        if max_iter < 1 {
            return Err(PyValueError::new_err(format!(
                "max_iter: expected at least 1 iteration, got {max_iter}"
            )));
        }
        if max_restarts < 0 {
            return Err(PyValueError::new_err(format!(
                "max_restarts: expected a number ≥ 0, got {max_restarts}"
            )));
        }
        opts.max_iter = max_iter as usize;
        opts.max_restarts = max_restarts as usize;
        if let Some(mk) = mask.filter(|o| !o.is_none()) {
            let w = vector_arg("mask", mk, 6)?;
            opts.mask.copy_from_slice(&w);
        }
        let start: Option<Vec<f64>> = match q0.filter(|o| !o.is_none()) {
            None => None,
            Some(o) => {
                let i = super::arrays::input("q0", o, n)?;
                match (i.rows, batched) {
                    (None, _) => {}
                    (Some(k), true) if k == m => {}
                    (Some(k), true) => {
                        return Err(PyValueError::new_err(format!(
                        "q0: expected shape ({n},) or ({m}, {n}) for {m} targets, got ({k}, {n})"
                    )))
                    }
                    (Some(k), false) => {
                        return Err(PyValueError::new_err(format!(
                            "q0: expected shape ({n},) for one target, got ({k}, {n})"
                        )))
                    }
                }
                robodyn::check_finite("q0", i.all()).map_err(to_py_err)?;
                Some(i.all().to_vec())
            }
        };
        let mut q = vec![0.0; m * n];
        let blank = IkStatus {
            success: false,
            iterations: 0,
            restarts: 0,
            residual: 0.0,
        };
        let mut status = vec![blank; m];
        if batched {
            py.detach(|| {
                inverse_kinematics_batch(
                    r,
                    &targets,
                    start.as_deref(),
                    l,
                    &opts,
                    &mut q,
                    &mut status,
                )
            })
            .map_err(to_py_err)?;
        } else {
            let mut iws = IkWorkspace::new(r);
            status[0] = inverse_kinematics(r, &mut iws, &targets[0], start.as_deref(), l, &opts)
                .map_err(to_py_err)?;
            q.copy_from_slice(iws.q());
        }
        let q_arr = PyArray1::from_vec(py, q);
        if batched {
            let col = |f: &dyn Fn(&IkStatus) -> f64| status.iter().map(f).collect::<Vec<f64>>();
            let success: Vec<bool> = status.iter().map(|s| s.success).collect();
            let iterations: Vec<i64> = status.iter().map(|s| s.iterations as i64).collect();
            let restarts: Vec<i64> = status.iter().map(|s| s.restarts as i64).collect();
            Ok(PyIkResult {
                q: q_arr.reshape([m, n])?.into_any().unbind(),
                success: PyArray1::from_vec(py, success).into_any().unbind(),
                iterations: PyArray1::from_vec(py, iterations).into_any().unbind(),
                restarts: PyArray1::from_vec(py, restarts).into_any().unbind(),
                residual: PyArray1::from_vec(py, col(&|s| s.residual))
                    .into_any()
                    .unbind(),
                batch: Some(m),
            })
        } else {
            let s = status[0];
            Ok(PyIkResult {
                q: q_arr.into_any().unbind(),
                success: pyo3::types::PyBool::new(py, s.success)
                    .to_owned()
                    .into_any()
                    .unbind(),
                iterations: s.iterations.into_pyobject(py)?.into_any().unbind(),
                restarts: s.restarts.into_pyobject(py)?.into_any().unbind(),
                residual: s.residual.into_pyobject(py)?.into_any().unbind(),
                batch: None,
            })
        }
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyIkResult>()
}
