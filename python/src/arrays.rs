//! numpy ⇄ slices, with shape checks that name the argument, and the batch driver.

use super::to_py_err;
use numpy::{
    AllowTypeChange, PyArrayDescrMethods, PyArrayDyn, PyArrayLikeDyn, PyArrayMethods,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use robodyn::{Robot, Workspace};
use std::borrow::Cow;

/// A float64 view of an array-like argument: its rows of length `width` (one row when 1-D).
pub(crate) struct Input<'py> {
    _array: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
    data: Cow<'py, [f64]>,
    pub rows: Option<usize>,
    pub width: usize,
}

impl<'py> Input<'py> {
    /// The data as rows of `width` values, shareable across threads.
    pub fn rows_view(&self) -> Rows<'_> {
        Rows {
            data: &self.data,
            width: self.width,
        }
    }
    pub fn all(&self) -> &[f64] {
        &self.data
    }
}

/// Row access to an input's data (Send + Sync, unlike the numpy handle).
#[derive(Clone, Copy)]
pub(crate) struct Rows<'a> {
    data: &'a [f64],
    width: usize,
}

impl<'a> Rows<'a> {
    #[inline]
    pub fn row(&self, k: usize) -> &'a [f64] {
        &self.data[k * self.width..(k + 1) * self.width]
    }

    /// Rows k..k+4, for the four-state kernels.
    pub fn four(&self, k: usize) -> [&'a [f64]; robodyn::batch::LANES] {
        robodyn::batch::four_rows(|j| self.row(j), k)
    }
}

fn shape_str(shape: &[usize]) -> String {
    match shape {
        [a] => format!("({a},)"),
        s => format!(
            "({})",
            s.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Reads `obj` as float64 with shape (width,) or (N, width).
pub(crate) fn input<'py>(
    name: &str,
    obj: &Bound<'py, PyAny>,
    width: usize,
) -> PyResult<Input<'py>> {
    // Complex arrays would lose their imaginary part in the conversion to float64.
    if let Ok(untyped) = obj.cast::<numpy::PyUntypedArray>() {
        if untyped.dtype().kind() == b'c' {
            return Err(PyValueError::new_err(format!(
                "{name}: expected real numbers, got a complex array"
            )));
        }
    }
    let array: PyArrayLikeDyn<'py, f64, AllowTypeChange> = obj.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "{name}: expected an array of floats of shape ({width},) or (N, {width}), got {}",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_else(|_| "an object".into())
        ))
    })?;
    let shape = array.shape();
    let rows = match shape {
        [w] if *w == width => None,
        [n, w] if *w == width => Some(*n),
        _ => {
            return Err(PyValueError::new_err(format!(
                "{name}: expected shape ({width},) or (N, {width}), got {}",
                shape_str(shape)
            )))
        }
    };
    // Borrow contiguous data without copying; copy anything else.
    let c_order = array.is_c_contiguous();
    let data: Cow<'py, [f64]> = match array.as_slice() {
        Ok(s) if c_order => {
            // SAFETY: the slice lives as long as `array`, which `Input` keeps alive.
            let s: &'py [f64] = unsafe { std::mem::transmute::<&[f64], &'py [f64]>(s) };
            Cow::Borrowed(s)
        }
        _ => Cow::Owned(array.as_array().iter().copied().collect()),
    };
    Ok(Input {
        _array: array,
        data,
        rows,
        width,
    })
}

/// The batch size shared by all inputs (None when every input is a single state).
pub(crate) fn common_rows(inputs: &[(&str, &Input)]) -> PyResult<Option<usize>> {
    let first = inputs[0].1.rows;
    for (name, i) in inputs {
        if i.rows != first {
            let show = |r: Option<usize>| match r {
                None => "a single state".to_string(),
                Some(n) => format!("a batch of {n}"),
            };
            return Err(PyValueError::new_err(format!(
                "{name}: expected {} like {}, got {}",
                show(first),
                inputs[0].0,
                show(i.rows)
            )));
        }
    }
    Ok(first)
}

/// Runs `f(ws, k, out_row)` for every row k (or once for a single state) and returns the
/// output array of shape `out_shape` (with a leading N for batches). Batches run without
/// the GIL, in parallel over rows, with one workspace per worker.
pub(crate) fn run_batched<'py, F>(
    py: Python<'py>,
    robot: &Robot,
    cached: &std::sync::Mutex<Workspace>,
    rows: Option<usize>,
    out_shape: &[usize],
    f: F,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>>
where
    F: Fn(&mut Workspace, usize, &mut [f64]) -> robodyn::Result<()> + Sync,
{
    let per: usize = out_shape.iter().product();
    match rows {
        None => {
            let out = unsafe { PyArrayDyn::<f64>::new(py, out_shape, false) };
            let slice = unsafe { out.as_slice_mut() }.expect("new array is contiguous");
            with_workspace(robot, cached, |ws| f(ws, 0, slice)).map_err(to_py_err)?;
            Ok(out)
        }
        Some(n) => batch_output(py, n, out_shape, |out| {
            robodyn::batch::run_rows(robot, n, per, out, &f)
        }),
    }
}

/// A new (n, *out_shape) array filled by `fill` without the GIL; a row's error becomes a
/// ValueError naming the row.
fn batch_output<'py>(
    py: Python<'py>,
    n: usize,
    out_shape: &[usize],
    fill: impl FnOnce(&mut [f64]) -> Result<(), robodyn::batch::RowError> + Send,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let mut shape = vec![n];
    shape.extend_from_slice(out_shape);
    // Every entry is written by `fill` before the array is returned; on an error the array
    // is dropped unseen, so it need not be zeroed first.
    let out = unsafe { PyArrayDyn::<f64>::new(py, shape, false) };
    let slice = unsafe { out.as_slice_mut() }.expect("new array is contiguous");
    robodyn::threads::num_threads().map_err(to_py_err)?;
    py.detach(|| fill(slice))
        .map_err(|(k, e)| PyValueError::new_err(format!("row {k}: {e}")))?;
    Ok(out)
}

/// [`run_batched`] for kernels that also have a four-state form: batches go through
/// `four(lanes, ws, k, out)` for each group of four rows from row k (and `one` for the
/// rows left over), without the GIL and in parallel; a single state runs `one`.
pub(crate) fn run_batched_lanes<'py, F1, F4>(
    py: Python<'py>,
    robot: &Robot,
    cached: &std::sync::Mutex<Workspace>,
    rows: Option<usize>,
    out_shape: &[usize],
    one: F1,
    four: F4,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>>
where
    F1: Fn(&mut Workspace, usize, &mut [f64]) -> robodyn::Result<()> + Sync,
    F4: Fn(
            &mut robodyn::batch::LaneWorkspace,
            &mut Workspace,
            usize,
            &mut [f64],
        ) -> Result<(), robodyn::batch::RowError>
        + Sync,
{
    let Some(n) = rows else {
        return run_batched(py, robot, cached, None, out_shape, one);
    };
    let per: usize = out_shape.iter().product();
    batch_output(py, n, out_shape, |out| {
        robodyn::batch::run_in_lanes(robot, n, per, out, &one, &four)
    })
}

/// Uses the robot's cached workspace when it is free, else a fresh one.
pub(crate) fn with_workspace<T>(
    robot: &Robot,
    cached: &std::sync::Mutex<Workspace>,
    f: impl FnOnce(&mut Workspace) -> T,
) -> T {
    match cached.try_lock() {
        Ok(mut ws) => f(&mut ws),
        Err(_) => f(&mut Workspace::new(robot)),
    }
}

/// Reads an optional 4×4 homogeneous transform.
pub(crate) fn pose_arg(
    name: &str,
    obj: Option<&Bound<'_, PyAny>>,
) -> PyResult<Option<robodyn::Pose>> {
    let Some(obj) = obj else { return Ok(None) };
    if obj.is_none() {
        return Ok(None);
    }
    let array: PyArrayLikeDyn<f64, AllowTypeChange> = obj.extract().map_err(|_| {
        PyValueError::new_err(format!("{name}: expected a 4×4 homogeneous transform"))
    })?;
    if array.shape() != [4, 4] {
        return Err(PyValueError::new_err(format!(
            "{name}: expected shape (4, 4), got {}",
            shape_str(array.shape())
        )));
    }
    let a = array.as_array();
    let m = nalgebra::Matrix4::from_fn(|r, c| a[[r, c]]);
    robodyn::Pose::from_homogeneous(name, &m)
        .map(Some)
        .map_err(to_py_err)
}

/// Reads a vector of exactly `n` floats.
pub(crate) fn vector_arg(name: &str, obj: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<f64>> {
    let i = input(name, obj, n)?;
    if i.rows.is_some() {
        return Err(PyValueError::new_err(format!(
            "{name}: expected shape ({n},), got a batch"
        )));
    }
    robodyn::check_finite(name, i.all()).map_err(to_py_err)?;
    Ok(i.all().to_vec())
}

/// Writes a column-major nalgebra matrix into a row-major output slice.
#[inline]
pub(crate) fn write_matrix(m: &nalgebra::DMatrix<f64>, out: &mut [f64]) {
    let c = m.ncols();
    for i in 0..m.nrows() {
        for j in 0..c {
            out[i * c + j] = m[(i, j)];
        }
    }
}

#[inline]
pub(crate) fn write_pose(p: &robodyn::Pose, out: &mut [f64]) {
    let m = p.to_homogeneous();
    for i in 0..4 {
        for j in 0..4 {
            out[i * 4 + j] = m[(i, j)];
        }
    }
}
