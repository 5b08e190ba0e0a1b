//! Robot.inverse_kinematics and its result.

use super::arrays::{real_array, vector_arg};
use super::floating::PyFloatingRobot;
use super::robot::PyRobot;
use super::to_py_err;
use numpy::{AllowTypeChange, PyArray1, PyArrayLikeDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use robodyn::algorithms::inverse_kinematics::{
    inverse_kinematics, inverse_kinematics_batch, IkOptions, IkStatus, IkWorkspace,
};
use robodyn::floating::inverse_kinematics::{FloatingIkWorkspace, IkBase, IkTarget};
use robodyn::Pose;

/// The answer of `Robot.inverse_kinematics` and `FloatingRobot.inverse_kinematics`: `q`
/// the joint vector or configuration (the best found when the solve failed), `success`
/// whether the weighted residual reached `tol`, `iterations` over all attempts, `restarts`
/// used, `residual` √(eᵀ W e) at `q` (m and rad). For a batch of N targets: `q` (N, n) or
/// (N, nq) and arrays of N for the others.
#[pyclass(frozen, name = "IKResult", module = "robodyn")]
pub struct PyIkResult {
    /// The joint vector (n,) or configuration (nq,), or (N, ·) for a batch (the best found
    /// where a solve failed).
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
fn targets_arg(argument: &str, obj: &Bound<'_, PyAny>) -> PyResult<(Vec<Pose>, bool)> {
    let obj = &real_array(argument, obj)?;
    let array: PyArrayLikeDyn<f64, AllowTypeChange> = obj.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "{argument}: expected a 4×4 homogeneous transform or an (N, 4, 4) array"
        ))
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
        [4, 4] => Ok((vec![read(None, argument)?], false)),
        [n, 4, 4] => {
            let poses = (0..*n)
                .map(|k| read(Some(k), &format!("{argument}[{k}]")))
                .collect::<PyResult<Vec<_>>>()?;
            Ok((poses, true))
        }
        s => Err(PyValueError::new_err(format!(
            "{argument}: expected shape (4, 4) or (N, 4, 4), got {s:?}"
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
        let (targets, batched) = targets_arg("T", T)?;
        let m = targets.len();
        let mut opts = options(tol, max_iter, max_restarts, joint_limits, seed)?;
        if let Some(mk) = mask.filter(|o| !o.is_none()) {
            let w = vector_arg("mask", mk, 6)?;
            opts.mask.copy_from_slice(&w);
        }
        let start = start_arg(q0, n, m, batched)?;
        let mut q = vec![0.0; m * n];
        let mut status = vec![BLANK; m];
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
        ik_result(py, q, n, &status, batched)
    }
}

const BLANK: IkStatus = IkStatus {
    success: false,
    iterations: 0,
    restarts: 0,
    residual: 0.0,
};

/// The solver's settings from the keyword arguments.
fn options(
    tol: f64,
    max_iter: i64,
    max_restarts: i64,
    joint_limits: bool,
    seed: Option<u64>,
) -> PyResult<IkOptions> {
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
    Ok(IkOptions {
        tol,
        joint_limits,
        seed: seed.unwrap_or_else(fresh_seed),
        max_iter: max_iter as usize,
        max_restarts: max_restarts as usize,
        ..IkOptions::default()
    })
}

/// The start `q0`: None, one of `width` values, or one per target set of a batch of `m`.
fn start_arg(
    q0: Option<&Bound<'_, PyAny>>,
    width: usize,
    m: usize,
    batched: bool,
) -> PyResult<Option<Vec<f64>>> {
    let Some(o) = q0.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let i = super::arrays::input("q0", o, width)?;
    match (i.rows, batched) {
        (None, _) => {}
        (Some(k), true) if k == m => {}
        (Some(k), true) => {
            return Err(PyValueError::new_err(format!(
            "q0: expected shape ({width},) or ({m}, {width}) for {m} targets, got ({k}, {width})"
        )))
        }
        (Some(k), false) => {
            return Err(PyValueError::new_err(format!(
                "q0: expected shape ({width},) for one target, got ({k}, {width})"
            )))
        }
    }
    robodyn::check_finite("q0", i.all()).map_err(to_py_err)?;
    Ok(Some(i.all().to_vec()))
}

/// The `IKResult` of solves with answers of `width` values.
fn ik_result(
    py: Python<'_>,
    q: Vec<f64>,
    width: usize,
    status: &[IkStatus],
    batched: bool,
) -> PyResult<PyIkResult> {
    let m = status.len();
    let q_arr = PyArray1::from_vec(py, q);
    if batched {
        let success: Vec<bool> = status.iter().map(|s| s.success).collect();
        let iterations: Vec<i64> = status.iter().map(|s| s.iterations as i64).collect();
        let restarts: Vec<i64> = status.iter().map(|s| s.restarts as i64).collect();
        let residual: Vec<f64> = status.iter().map(|s| s.residual).collect();
        Ok(PyIkResult {
            q: q_arr.reshape([m, width])?.into_any().unbind(),
            success: PyArray1::from_vec(py, success).into_any().unbind(),
            iterations: PyArray1::from_vec(py, iterations).into_any().unbind(),
            restarts: PyArray1::from_vec(py, restarts).into_any().unbind(),
            residual: PyArray1::from_vec(py, residual).into_any().unbind(),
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

#[pymethods]
impl PyFloatingRobot {
    /// Whole-body inverse kinematics: a configuration q (nq values) that puts the tool
    /// (or the named link) at the pose T (4×4, world frame), or several frames at once
    /// with T a dict {link name: 4×4} (the feet where they stand and a hand at its
    /// target), by the Levenberg–Marquardt solver of `Robot.inverse_kinematics` on the
    /// stacked errors e_k = [p_d − p; log(R_d Rᵀ)] in world axes, stepping on the
    /// configuration manifold (the base by the exponential map of SE(3)).
    ///
    /// `base="free"` lets the base move with the joints; `base="fixed"` holds it at q0's
    /// pose (the neutral pose without q0). `mask` six weights ≥ 0 of the rows
    /// [x, y, z, ωx, ωy, ωz] (world axes) for every target, or a dict {link name: six
    /// weights} (links not named there get all ones); [1, 1, 1, 0, 0, 0] makes a point
    /// target. `q0` the start (default: the neutral base and the middle of the joint
    /// limits); the other settings as in `Robot.inverse_kinematics`. T of shape (N, 4, 4)
    /// (or dict values of that shape) solves N target sets in parallel without the GIL
    /// (`q0` (nq,) or (N, nq)); set k uses the seed `seed + k`, so a batch equals the
    /// single solves. Returns an `IKResult` whose `q` has nq values (rows of nq).
    #[pyo3(signature = (T, q0 = None, link = None, mask = None, tol = 1e-10, max_iter = 50, max_restarts = 100, joint_limits = true, seed = None, base = "free"))]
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
        base: &str,
    ) -> PyResult<PyIkResult> {
        let r = &*self.inner;
        let tree = r.fixed_base();
        let base = match base {
            "free" => IkBase::Free,
            "fixed" => IkBase::Fixed,
            other => {
                return Err(PyValueError::new_err(format!(
                    "base: expected 'free' or 'fixed', got {other:?}"
                )))
            }
        };
        let mut opts = options(tol, max_iter, max_restarts, joint_limits, seed)?;
        let index = |argument: &str, name: &str| tree.link_index(argument, name).map_err(to_py_err);
        // The frames and their poses: (link, poses of the N sets) per frame.
        let mut frames: Vec<(Option<usize>, Vec<Pose>)> = Vec::new();
        let mut batched = false;
        if let Ok(dict) = T.cast::<PyDict>() {
            if link.is_some() {
                return Err(PyValueError::new_err(
                    "link: expected None when T is a dict of targets by link name",
                ));
            }
            if dict.is_empty() {
                return Err(PyValueError::new_err(
                    "T: expected at least one target, got an empty dict",
                ));
            }
            for (key, value) in dict.iter() {
                let name: String = key.extract().map_err(|_| {
                    PyValueError::new_err(format!("T: expected link names as keys, got {key}"))
                })?;
                let l = index("T", &name)?;
                let (poses, b) = targets_arg(&format!("T[{name:?}]"), &value)?;
                if let Some((_, first)) = frames.first() {
                    if b != batched || poses.len() != first.len() {
                        return Err(PyValueError::new_err(format!(
                            "T[{name:?}]: expected the shape of the other targets, ({}4, 4)",
                            if batched {
                                format!("{}, ", first.len())
                            } else {
                                String::new()
                            }
                        )));
                    }
                }
                batched = b;
                frames.push((Some(l), poses));
            }
        } else {
            let l = self.link_arg(link)?;
            tree.target_link(l).map_err(to_py_err)?;
            let (poses, b) = targets_arg("T", T)?;
            batched = b;
            frames.push((l, poses));
        }
        let mut masks: Vec<Option<[f64; 6]>> = vec![None; frames.len()];
        match mask.filter(|o| !o.is_none()) {
            None => {}
            Some(mk) => {
                match mk.cast::<PyDict>() {
                    Ok(dict) => {
                        for (key, value) in dict.iter() {
                            let name: String = key.extract().map_err(|_| {
                                PyValueError::new_err(format!(
                                    "mask: expected link names as keys, got {key}"
                                ))
                            })?;
                            let l = index("mask", &name)?;
                            let k = frames.iter().position(|(f, _)| *f == Some(l)).ok_or_else(
                                || {
                                    PyValueError::new_err(format!(
                                        "mask: {name:?} is not one of the links of T"
                                    ))
                                },
                            )?;
                            let w = vector_arg(&format!("mask[{name:?}]"), &value, 6)?;
                            masks[k] = Some(std::array::from_fn(|i| w[i]));
                        }
                    }
                    Err(_) => {
                        let w = vector_arg("mask", mk, 6)?;
                        opts.mask.copy_from_slice(&w);
                    }
                }
            }
        }
        let sets = frames[0].1.len();
        let per = frames.len();
        let targets: Vec<IkTarget> = (0..sets)
            .flat_map(|k| {
                frames
                    .iter()
                    .zip(&masks)
                    .map(move |((l, poses), mask)| IkTarget {
                        link: *l,
                        pose: poses[k],
                        mask: *mask,
                    })
            })
            .collect();
        let nq = r.nq();
        let start = start_arg(q0, nq, sets, batched)?;
        let mut q = vec![0.0; sets * nq];
        let mut status = vec![BLANK; sets];
        if batched {
            py.detach(|| {
                r.inverse_kinematics_batch(
                    &targets,
                    per,
                    start.as_deref(),
                    base,
                    &opts,
                    &mut q,
                    &mut status,
                )
            })
            .map_err(to_py_err)?;
        } else {
            let mut iws = FloatingIkWorkspace::new(r);
            status[0] = r
                .inverse_kinematics_into(&mut iws, &targets, start.as_deref(), base, &opts)
                .map_err(to_py_err)?;
            q.copy_from_slice(iws.q());
        }
        ik_result(py, q, nq, &status, batched)
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyIkResult>()
}
