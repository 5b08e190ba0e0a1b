//! numpy ⇄ slices, with shape checks that name the argument, and the batch driver.

use super::to_py_err;
use numpy::{
    AllowTypeChange, PyArrayDescr, PyArrayDescrMethods, PyArrayDyn, PyArrayLikeDyn, PyArrayMethods,
    PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use robodyn::{Robot, Workspace};
use smallvec::SmallVec;
use std::borrow::Cow;

/// A float64 view of an array-like argument: its rows of length `width` (one row when 1-D).
pub(crate) struct Input<'py> {
    _array: Held<'py>,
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

/// What keeps an input's data alive: the float64 array itself, or numpy's conversion of
/// anything else. Held, never read.
#[allow(dead_code)]
enum Held<'py> {
    Array(Bound<'py, PyArrayDyn<f64>>),
    Converted(PyArrayLikeDyn<'py, f64, AllowTypeChange>),
}

/// numpy's float64 descriptor, looked up once: the one nearly every float64 array carries.
static FLOAT64: PyOnceLock<Py<PyArrayDescr>> = PyOnceLock::new();

fn float64(py: Python<'_>) -> *mut numpy::npyffi::PyArray_Descr {
    FLOAT64
        .get_or_init(py, || numpy::dtype::<f64>(py).unbind())
        .bind(py)
        .as_dtype_ptr()
}

/// An exact `numpy.ndarray` of native float64, C-contiguous and aligned: what nearly every
/// call passes, read in place without rust-numpy's borrow bookkeeping (which costs more
/// than the dynamics of a small robot). The data are only read, and the array is held for
/// as long as they are.
#[inline(always)]
fn plain_float_array<'py>(
    obj: &Bound<'py, PyAny>,
) -> Option<(Bound<'py, PyArrayDyn<f64>>, &'py [f64])> {
    if !obj.is_exact_instance_of::<PyUntypedArray>() {
        return None;
    }
    // SAFETY: `obj` is exactly a numpy.ndarray, whose object starts with these fields.
    let descr = unsafe {
        (*(obj.as_ptr() as *mut numpy::npyffi::PyArrayObject))
            .fields
            .descr
    };
    let array = if descr == float64(obj.py()) {
        // SAFETY: an ndarray whose descriptor is numpy's float64 one.
        unsafe { obj.cast_unchecked::<PyArrayDyn<f64>>() }
    } else {
        // Another descriptor object may still be native float64 (numpy compares them).
        obj.cast::<PyArrayDyn<f64>>().ok()?
    };
    let ptr = array.data();
    if !array.is_c_contiguous() || ptr.align_offset(std::mem::align_of::<f64>()) != 0 {
        return None;
    }
    let len = array.len();
    let data: &'py [f64] = if len == 0 {
        &[]
    } else {
        // SAFETY: a C-contiguous, aligned float64 array holds `len` values at `ptr`; they
        // stay valid while the array is held (it is returned with them and kept in the
        // Input), and robodyn never writes an input.
        unsafe { std::slice::from_raw_parts(ptr, len) }
    };
    Some((array.clone(), data))
}

/// A new, uninitialised C-contiguous float64 array of shape `lead + shape`, made by numpy's
/// C API directly (the dimensions on the stack, the descriptor looked up once).
pub(crate) fn new_array<'py>(
    py: Python<'py>,
    lead: &[usize],
    shape: &[usize],
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    use numpy::npyffi::{npy_intp, NpyTypes, PY_ARRAY_API};
    const MAX: usize = 8;
    let nd = lead.len() + shape.len();
    if nd > MAX {
        let full: Vec<usize> = lead.iter().chain(shape).copied().collect();
        return Ok(unsafe { PyArrayDyn::<f64>::new(py, full, false) });
    }
    let mut dims = [0 as npy_intp; MAX];
    for (d, &x) in dims.iter_mut().zip(lead.iter().chain(shape)) {
        *d = x as npy_intp;
    }
    let descr = float64(py);
    // SAFETY: NewFromDescr steals a reference to the descriptor, which is taken here; the
    // dimensions are `nd` valid sizes, numpy allocates the data (C order, no strides
    // given); the result is a new float64 ndarray, or NULL with a Python error set
    // (MemoryError).
    unsafe {
        pyo3::ffi::Py_INCREF(descr as *mut pyo3::ffi::PyObject);
        let ptr = PY_ARRAY_API.PyArray_NewFromDescr(
            py,
            numpy::npyffi::get_type_object(py, NpyTypes::PyArray_Type),
            descr,
            nd as std::ffi::c_int,
            dims.as_mut_ptr(),
            std::ptr::null_mut(),
            std::ptr::null_mut(),
            0,
            std::ptr::null_mut(),
        );
        Ok(Bound::from_owned_ptr_or_err(py, ptr)?.cast_into_unchecked())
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

    /// Rows start..start + rows, as one row-major slice (a single state repeats for a batch
    /// only through `row`, so this is for inputs with one row per state).
    #[inline]
    pub fn stretch(&self, start: usize, rows: usize) -> &'a [f64] {
        &self.data[start * self.width..(start + rows) * self.width]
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

static ASARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
static MASKED: PyOnceLock<(Py<PyAny>, Py<PyAny>)> = PyOnceLock::new();

fn dtype_name(a: &Bound<'_, PyUntypedArray>) -> String {
    a.dtype()
        .str()
        .map(|s| s.to_string())
        .unwrap_or_else(|_| "?".into())
}

/// `obj` as a numpy array of real numbers (integers or floats), without converting
/// anything else: bool, string, bytes, datetime, timedelta, structured and object arrays
/// (and sequences that become them) raise TypeError, complex ones ValueError; a masked
/// array passes (as its data) only when no entry is masked. Plain arrays pass through.
pub(crate) fn real_array<'py>(name: &str, obj: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let py = obj.py();
    let array: Bound<'py, PyAny> = match obj.cast::<PyUntypedArray>() {
        Ok(a) if a.is_exact_instance_of::<PyUntypedArray>() => obj.clone(),
        Ok(_) => {
            let (masked_type, getmaskarray) = MASKED.get_or_try_init(py, || -> PyResult<_> {
                let ma = py.import("numpy.ma")?;
                Ok((
                    ma.getattr("MaskedArray")?.unbind(),
                    ma.getattr("getmaskarray")?.unbind(),
                ))
            })?;
            if obj.is_instance(masked_type.bind(py))? {
                let mask = getmaskarray.bind(py).call1((obj,))?;
                let masked: usize = mask.call_method0("sum")?.extract()?;
                if masked > 0 {
                    return Err(PyValueError::new_err(format!(
                        "{name}: expected an array without masked entries, got a masked array with {masked} masked"
                    )));
                }
                obj.getattr("data")?
            } else {
                obj.clone()
            }
        }
        Err(_) => {
            let asarray = ASARRAY.get_or_try_init(py, || -> PyResult<_> {
                Ok(py.import("numpy")?.getattr("asarray")?.unbind())
            })?;
            asarray.bind(py).call1((obj,)).map_err(|e| {
                PyValueError::new_err(format!(
                    "{name}: expected an array of real numbers, got {} ({e})",
                    obj.get_type()
                        .name()
                        .map(|n| n.to_string())
                        .unwrap_or_else(|_| "an object".into())
                ))
            })?
        }
    };
    let untyped = array.cast::<PyUntypedArray>()?;
    let what = match untyped.dtype().kind() {
        b'f' | b'i' | b'u' => return Ok(array),
        b'c' => {
            return Err(PyValueError::new_err(format!(
                "{name}: expected real numbers, got a complex array"
            )))
        }
        b'b' => "booleans",
        b'U' | b'S' => "strings",
        b'M' => "datetimes",
        b'm' => "timedeltas",
        b'V' => "structured records",
        b'O' => "Python objects",
        _ => "values of another kind",
    };
    Err(PyTypeError::new_err(format!(
        "{name}: expected real numbers (an integer or floating-point array), got {what} (dtype {})",
        dtype_name(untyped)
    )))
}

/// Reads `obj` as float64 with shape (width,) or (N, width).
#[inline(always)]
pub(crate) fn input<'py>(
    name: &str,
    obj: &Bound<'py, PyAny>,
    width: usize,
) -> PyResult<Input<'py>> {
    if let Some((array, data)) = plain_float_array(obj) {
        let rows = rows_of(name, array.shape(), width)?;
        return Ok(Input {
            _array: Held::Array(array),
            data: Cow::Borrowed(data),
            rows,
            width,
        });
    }
    let obj = &real_array(name, obj)?;
    let array: PyArrayLikeDyn<'py, f64, AllowTypeChange> = obj.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "{name}: expected an array of floats of shape ({width},) or (N, {width}), got {}",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_else(|_| "an object".into())
        ))
    })?;
    let rows = rows_of(name, array.shape(), width)?;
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
        _array: Held::Converted(array),
        data,
        rows,
        width,
    })
}

/// None for shape (width,), Some(N) for (N, width); else an error naming the argument.
fn rows_of(name: &str, shape: &[usize], width: usize) -> PyResult<Option<usize>> {
    match shape {
        [w] if *w == width => Ok(None),
        [n, w] if *w == width => Ok(Some(*n)),
        _ => Err(PyValueError::new_err(format!(
            "{name}: expected shape ({width},) or (N, {width}), got {}",
            shape_str(shape)
        ))),
    }
}

/// Checks a fresh output for finiteness on its way out (one pass over it): a NaN or an
/// infinity, which finite inputs can only produce by overflow, becomes a ValueError naming
/// the output, the row of a batch and the input of largest magnitude in that row.
pub(crate) fn checked<'py>(
    output: &str,
    inputs: &[(&str, Input)],
    result: PyResult<Bound<'py, PyArrayDyn<f64>>>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let out = result?;
    {
        // SAFETY: `out` is the fresh, C-contiguous array the call just filled; nothing else
        // holds it yet.
        let data = unsafe { out.as_slice() }.map_err(|e| PyValueError::new_err(e.to_string()))?;
        check_values(output, inputs, data)?;
    }
    Ok(out)
}

/// [`checked`] on the values of an output (all rows of a batch, or one state's).
fn check_values(output: &str, inputs: &[(&str, Input)], data: &[f64]) -> PyResult<()> {
    // The core's vectorised test first; the offending index only when it fails.
    if robodyn::check_output(output, data, &[]).is_ok() {
        return Ok(());
    }
    let Some(i) = data.iter().position(|x| !x.is_finite()) else {
        return Ok(());
    };
    let len = data.len();
    let rows = inputs.iter().find_map(|(_, x)| x.rows);
    let (k, prefix) = match rows {
        Some(m) if m > 0 => {
            let k = i / (len / m).max(1);
            (k, format!("row {k}: "))
        }
        _ => (0, String::new()),
    };
    let row_inputs: Vec<(&str, &[f64])> = inputs
        .iter()
        .map(|(name, x)| {
            let v = match x.rows {
                Some(_) => x.rows_view().row(k),
                None => x.all(),
            };
            (*name, v)
        })
        .collect();
    let e = robodyn::overflow_error(output, &row_inputs);
    Err(PyValueError::new_err(format!("{prefix}{e}")))
}

/// The batch size shared by all inputs (None when every input is a single state).
pub(crate) fn common_rows(inputs: &[(&'static str, Input)]) -> PyResult<Option<usize>> {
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
    dest: Option<&Bound<'py, PyArrayDyn<f64>>>,
    f: F,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>>
where
    F: Fn(&mut Workspace, usize, &mut [f64]) -> robodyn::Result<()> + Sync,
{
    let per: usize = out_shape.iter().product();
    match rows {
        None => {
            let out = output_array(py, dest, &[], out_shape)?;
            // SAFETY: a fresh array, or the caller's `out`, checked C-contiguous, aligned,
            // writeable and apart from every input; no other reference to its data is made
            // while it is filled.
            let slice = unsafe { out.as_slice_mut() }.expect("checked contiguous");
            with_workspace(robot, cached, |ws| f(ws, 0, slice)).map_err(to_py_err)?;
            Ok(out)
        }
        Some(n) => batch_output(py, n, out_shape, dest, |start, m, out| {
            robodyn::batch::run_rows(robot, m, per, out, &|ws, k, o| f(ws, start + k, o))
        }),
    }
}

/// The array a call writes its result into: the caller's `out` (already checked by
/// [`States::output`]), of shape `lead + shape`, or a fresh one of that shape.
fn output_array<'py>(
    py: Python<'py>,
    dest: Option<&Bound<'py, PyArrayDyn<f64>>>,
    lead: &[usize],
    shape: &[usize],
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    match dest {
        None => new_array(py, lead, shape),
        Some(out)
            if out.ndim() == lead.len() + shape.len()
                && out.shape().iter().eq(lead.iter().chain(shape)) =>
        {
            Ok(out.clone())
        }
        Some(out) => {
            let full: Vec<usize> = lead.iter().chain(shape).copied().collect();
            Err(PyValueError::new_err(format!(
                "out: expected shape {}, got {}",
                shape_str(&full),
                shape_str(out.shape())
            )))
        }
    }
}

/// Reads an `out=` argument: None, or a numpy float64 array that is C-contiguous, aligned
/// and writeable (numpy's convention: the result is written into it and it is returned).
pub(crate) fn out_arg<'py>(
    obj: Option<&Bound<'py, PyAny>>,
) -> PyResult<Option<Bound<'py, PyArrayDyn<f64>>>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let what = || {
        let dtype = obj
            .getattr("dtype")
            .map(|d| d.to_string())
            .unwrap_or_else(|_| {
                obj.get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_default()
            });
        PyValueError::new_err(format!(
            "out: expected a writeable, C-contiguous numpy array of float64, got {dtype}"
        ))
    };
    let array = obj.cast::<PyArrayDyn<f64>>().map_err(|_| what())?;
    let ptr = array.data();
    // SAFETY: the array object is alive (held by `array`); its flags are a plain field.
    let flags = unsafe { (*array.as_array_ptr()).fields.flags };
    let writeable = flags & numpy::npyffi::NPY_ARRAY_WRITEABLE != 0;
    if !array.is_c_contiguous() || ptr.align_offset(std::mem::align_of::<f64>()) != 0 {
        return Err(PyValueError::new_err(
            "out: expected a C-contiguous, aligned float64 array, got a strided or unaligned one",
        ));
    }
    if !writeable {
        return Err(PyValueError::new_err(
            "out: expected a writeable array, got a read-only one",
        ));
    }
    Ok(Some(array.clone()))
}

thread_local! {
    /// A single state's output of several parts on its way into their arrays, kept between
    /// calls (its fillers write every value): no allocation or zeroing per call.
    static PARTS: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Rows per stretch of a batch: between stretches the loop looks at Python's signals, so
/// that Ctrl-C stops a large batch within a few milliseconds (a multiple of the four-state
/// kernels' width).
const STRETCH: usize = 1 << 16;

/// A new (n, *out_shape) array filled by `fill(start, rows, out)` stretch by stretch
/// without the GIL (rows start.. of `out`); a row's error becomes a ValueError naming the
/// row, a signal's handler (KeyboardInterrupt) stops the batch between stretches.
fn batch_output<'py>(
    py: Python<'py>,
    n: usize,
    out_shape: &[usize],
    dest: Option<&Bound<'py, PyArrayDyn<f64>>>,
    fill: impl Fn(usize, usize, &mut [f64]) -> Result<(), robodyn::batch::RowError> + Sync,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let per: usize = out_shape.iter().product();
    // Every entry is written by `fill` before the array is returned; on an error a fresh
    // array is dropped unseen, so it need not be zeroed first (a caller's `out` holds
    // what was written up to the error, as numpy's do).
    let out = output_array(py, dest, &[n], out_shape)?;
    // SAFETY: as in `run_batched`.
    let slice = unsafe { out.as_slice_mut() }.expect("checked contiguous");
    robodyn::threads::num_threads().map_err(to_py_err)?;
    enum Stop {
        Row(robodyn::batch::RowError),
        Signal(PyErr),
    }
    let result = py.detach(|| {
        let mut start = 0;
        while start < n {
            let m = STRETCH.min(n - start);
            let part = &mut slice[start * per..(start + m) * per];
            fill(start, m, part).map_err(|(k, e)| Stop::Row((start + k, e)))?;
            start += m;
            if start < n {
                Python::attach(|py| py.check_signals()).map_err(Stop::Signal)?;
            }
        }
        Ok(())
    });
    match result {
        Ok(()) => Ok(out),
        Err(Stop::Row((k, e))) => Err(PyValueError::new_err(format!("row {k}: {e}"))),
        Err(Stop::Signal(e)) => Err(e),
    }
}

/// [`run_batched`] for kernels with a batched form in `robodyn::batch` (four states per
/// kernel call): a batch goes through `many(start, rows, out)` stretch by stretch (rows
/// start..start + rows into `out`, without the GIL; an error's row counts from `start`);
/// a single state runs `one`.
pub(crate) fn run_batched_rows<'py, F1, FN>(
    py: Python<'py>,
    robot: &Robot,
    cached: &std::sync::Mutex<Workspace>,
    rows: Option<usize>,
    out_shape: &[usize],
    dest: Option<&Bound<'py, PyArrayDyn<f64>>>,
    one: F1,
    many: FN,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>>
where
    F1: Fn(&mut Workspace, usize, &mut [f64]) -> robodyn::Result<()> + Sync,
    FN: Fn(usize, usize, &mut [f64]) -> Result<(), robodyn::batch::RowError> + Sync,
{
    match rows {
        None => run_batched(py, robot, cached, None, out_shape, dest, one),
        Some(n) => batch_output(py, n, out_shape, dest, many),
    }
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
    let obj = &real_array(name, obj)?;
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
    let (r, c) = m.shape();
    let column_major = m.as_slice();
    // Row i of the output is every r-th value of the column-major data from i on.
    for (i, row) in out[..r * c].chunks_exact_mut(c.max(1)).enumerate() {
        for (x, &v) in row.iter_mut().zip(column_major[i..].iter().step_by(r)) {
            *x = v;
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

/// The per-state arguments of a method (q, qd, qdd, tau, … each (width,) or (N, width)),
/// read together: one batch size for all of them, their rows, and outputs checked against
/// them by name.
pub(crate) struct States<'py> {
    /// Held inline: a call reads a few arguments, and a heap allocation for them would
    /// cost more than the dynamics of a small robot.
    inputs: SmallVec<[(&'static str, Input<'py>); 4]>,
    /// The batch size (None for a single state).
    pub rows: Option<usize>,
    /// The caller's `out=` array, if any.
    out: Option<Bound<'py, PyArrayDyn<f64>>>,
}

impl<'py> States<'py> {
    /// Reads every `(name, value)` as rows of `width` floats; they must agree on the batch
    /// size (all single states, or all N rows).
    #[inline(always)]
    pub fn read(width: usize, args: &[(&'static str, &Bound<'py, PyAny>)]) -> PyResult<Self> {
        let mut inputs = SmallVec::new();
        for &(name, obj) in args {
            inputs.push((name, input(name, obj, width)?));
        }
        let rows = common_rows(&inputs)?;
        Ok(Self {
            inputs,
            rows,
            out: None,
        })
    }

    /// Reads every `(name, value, width)` as rows of its own width (q of nq values beside v
    /// of nv, for a floating robot); they must agree on the batch size.
    #[inline(always)]
    pub fn read_widths(args: &[(&'static str, &Bound<'py, PyAny>, usize)]) -> PyResult<Self> {
        let mut inputs = SmallVec::new();
        for &(name, obj, width) in args {
            inputs.push((name, input(name, obj, width)?));
        }
        let rows = common_rows(&inputs)?;
        Ok(Self {
            inputs,
            rows,
            out: None,
        })
    }

    /// The `out=` argument of the call (see [`out_arg`]): the result is written into it
    /// (its shape is checked when the call knows the result's) and it is returned. It may
    /// not share memory with an input, which the kernels read while they write it.
    #[inline(always)]
    pub fn output(&mut self, out: Option<&Bound<'py, PyAny>>) -> PyResult<()> {
        let Some(out) = out_arg(out)? else {
            return Ok(());
        };
        let start = out.data() as usize;
        let end = start + out.len() * std::mem::size_of::<f64>();
        for (name, input) in &self.inputs {
            let data = input.all();
            let (a, b) = (
                data.as_ptr() as usize,
                data.as_ptr() as usize + std::mem::size_of_val(data),
            );
            if a < end && start < b {
                return Err(PyValueError::new_err(format!(
                    "out: expected an array apart from the inputs, got one that shares memory with {name}"
                )));
            }
        }
        self.out = Some(out);
        Ok(())
    }

    /// The rows of every argument, in the order they were read.
    pub fn all_views(&self) -> SmallVec<[Rows<'_>; 4]> {
        self.inputs.iter().map(|(_, i)| i.rows_view()).collect()
    }

    /// The rows of the first `K` arguments, in the order they were read.
    pub fn views<const K: usize>(&self) -> [Rows<'_>; K] {
        std::array::from_fn(|k| self.inputs[k].1.rows_view())
    }

    /// An optional argument of `width` values per state beside these states (None or
    /// Python's None: absent; (width,): the same for every state; (N, width): one per state).
    pub fn beside(
        &self,
        name: &'static str,
        obj: Option<&Bound<'py, PyAny>>,
        width: usize,
    ) -> PyResult<Option<Beside<'py>>> {
        let Some(obj) = obj.filter(|o| !o.is_none()) else {
            return Ok(None);
        };
        let input = input(name, obj, width)?;
        match (input.rows, self.rows) {
            (Some(got), None) => {
                return Err(PyValueError::new_err(format!(
                    "{name}: expected shape ({width},) for a single state, got a batch of {got}"
                )))
            }
            (Some(got), Some(n)) if got != n => {
                return Err(PyValueError::new_err(format!(
                    "{name}: expected shape ({width},) or ({n}, {width}) for a batch of {n}, got a batch of {got}"
                )))
            }
            _ => {}
        }
        Ok(Some(Beside { name, input }))
    }

    /// [`run_batched`] over these states' rows, the output (named `output` in errors) checked
    /// for finiteness against them.
    pub fn run<F>(
        &self,
        py: Python<'py>,
        robot: &Robot,
        cached: &std::sync::Mutex<Workspace>,
        output: &str,
        out_shape: &[usize],
        f: F,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>>
    where
        F: Fn(&mut Workspace, usize, &mut [f64]) -> robodyn::Result<()> + Sync,
    {
        let out = self.fill(py, robot, cached, out_shape, f);
        self.check(output, out)
    }

    /// [`run_batched`] over these states' rows, into `out=` when given; unchecked.
    fn fill<F>(
        &self,
        py: Python<'py>,
        robot: &Robot,
        cached: &std::sync::Mutex<Workspace>,
        out_shape: &[usize],
        f: F,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>>
    where
        F: Fn(&mut Workspace, usize, &mut [f64]) -> robodyn::Result<()> + Sync,
    {
        let dest = self.out.as_ref();
        run_batched(py, robot, cached, self.rows, out_shape, dest, f)
    }

    /// [`States::run`] for a filler whose every output value comes from a core function that
    /// has checked it for finiteness already, with an overflow error that names the same
    /// output and inputs: the second pass over the output is left out. A robot with mimic
    /// joints is still checked here (the core checks its full model's results, which the
    /// coupling then reduces).
    pub fn run_checked_in_core<F>(
        &self,
        py: Python<'py>,
        robot: &Robot,
        cached: &std::sync::Mutex<Workspace>,
        output: &str,
        out_shape: &[usize],
        f: F,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>>
    where
        F: Fn(&mut Workspace, usize, &mut [f64]) -> robodyn::Result<()> + Sync,
    {
        let out = self.fill(py, robot, cached, out_shape, f);
        if robot.mimic_joints().is_empty() {
            out
        } else {
            self.check(output, out)
        }
    }

    /// [`run_batched_rows`] over these states' rows (`one` for a single state, `many` for
    /// stretches of a batch). A single state's output is checked as in [`States::run`]; a
    /// batch's rows are checked by `many` (the core's row drivers check each group of rows
    /// as they write it, so no pass over the whole output is made here).
    pub fn run_rows<F1, FN>(
        &self,
        py: Python<'py>,
        robot: &Robot,
        cached: &std::sync::Mutex<Workspace>,
        output: &str,
        out_shape: &[usize],
        one: F1,
        many: FN,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>>
    where
        F1: Fn(&mut Workspace, usize, &mut [f64]) -> robodyn::Result<()> + Sync,
        FN: Fn(usize, usize, &mut [f64]) -> Result<(), robodyn::batch::RowError> + Sync,
    {
        let result = run_batched_rows(
            py,
            robot,
            cached,
            self.rows,
            out_shape,
            self.out.as_ref(),
            one,
            many,
        );
        match self.rows {
            Some(_) => result,
            None => self.check(output, result),
        }
    }

    /// [`States::run_rows`] for an output of several parts (the derivatives' matrices),
    /// returned as a tuple of arrays of the given shapes (each with the leading N of a
    /// batch). A single state is written into a buffer kept on the thread and copied into
    /// the parts: no joined array is made for it. Every value comes from a core function
    /// that checks its output for finiteness, so a single state's is not checked again here
    /// (a robot with mimic joints still is, as in [`States::run_checked_in_core`]).
    #[allow(clippy::too_many_arguments)]
    pub fn run_rows_split<F1, FN>(
        &self,
        py: Python<'py>,
        robot: &Robot,
        cached: &std::sync::Mutex<Workspace>,
        output: &str,
        parts: &[&[usize]],
        one: F1,
        many: FN,
    ) -> PyResult<Bound<'py, pyo3::types::PyTuple>>
    where
        F1: Fn(&mut Workspace, usize, &mut [f64]) -> robodyn::Result<()> + Sync,
        FN: Fn(usize, usize, &mut [f64]) -> Result<(), robodyn::batch::RowError> + Sync,
    {
        let total: usize = parts.iter().map(|s| s.iter().product::<usize>()).sum();
        if self.rows.is_some() || self.out.is_some() {
            let out = self.run_rows(py, robot, cached, output, &[total], one, many)?;
            return split_parts(py, out, self.rows, parts);
        }
        PARTS.with(|cell| {
            // The buffer kept on this thread, or a fresh one should it be in use already.
            let (mut kept, mut fresh) = (cell.try_borrow_mut().ok(), Vec::new());
            let buf = kept.as_deref_mut().unwrap_or(&mut fresh);
            if buf.len() < total {
                buf.resize(total, 0.0);
            }
            let scratch = &mut buf[..total];
            with_workspace(robot, cached, |ws| one(ws, 0, scratch)).map_err(to_py_err)?;
            if !robot.mimic_joints().is_empty() {
                check_values(output, &self.inputs, scratch)?;
            }
            parts_of(py, scratch, parts)
        })
    }

    fn check(
        &self,
        output: &str,
        result: PyResult<Bound<'py, PyArrayDyn<f64>>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        checked(output, &self.inputs, result)
    }
}

/// An optional per-state argument read by [`States::beside`] (such as the tool wrench).
pub(crate) struct Beside<'py> {
    name: &'static str,
    input: Input<'py>,
}

impl<'py> Beside<'py> {
    /// Row access, shareable across threads.
    pub fn view(&self) -> BesideRows<'_> {
        BesideRows {
            name: self.name,
            rows: self.input.rows_view(),
            batched: self.input.rows.is_some(),
        }
    }
}

/// The rows of a [`Beside`] argument (one row repeated for every state when not batched).
#[derive(Clone, Copy)]
pub(crate) struct BesideRows<'a> {
    name: &'static str,
    rows: Rows<'a>,
    batched: bool,
}

impl<'a> BesideRows<'a> {
    /// The values for state `k`, checked to be finite.
    pub fn row(&self, k: usize) -> robodyn::Result<&'a [f64]> {
        let row = self.rows.row(if self.batched { k } else { 0 });
        robodyn::check_finite(self.name, row)?;
        Ok(row)
    }

    /// The values of states start..start + rows as one row-major slice, or the one row
    /// shared by every state (not checked).
    pub fn stretch(&self, start: usize, rows: usize) -> &'a [f64] {
        if self.batched {
            self.rows.stretch(start, rows)
        } else {
            self.rows.row(0)
        }
    }

    /// The six values of a wrench for state `k`, checked to be finite.
    pub fn wrench(&self, k: usize) -> robodyn::Result<[f64; 6]> {
        let r = self.row(k)?;
        Ok([r[0], r[1], r[2], r[3], r[4], r[5]])
    }
}

/// Splits an output of shape ([N,] total) along its last axis into parts of the given
/// shapes (each with the leading N of a batch): views of it for a batch, new arrays (a
/// copy of a few values, cheaper than slicing through Python) for one state.
pub(crate) fn split_parts<'py>(
    py: Python<'py>,
    out: Bound<'py, PyArrayDyn<f64>>,
    rows: Option<usize>,
    parts: &[&[usize]],
) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
    use pyo3::types::PySlice;
    if rows.is_none() {
        // SAFETY: `out` is a new contiguous array that nothing else holds yet.
        let src = unsafe { out.as_slice() }.expect("new array is contiguous");
        return parts_of(py, src, parts);
    }
    let mut start = 0usize;
    let mut items = Vec::with_capacity(parts.len());
    for shape in parts {
        let len: usize = shape.iter().product();
        let cut = PySlice::new(py, start as isize, (start + len) as isize, 1);
        let full: Vec<usize> = rows.into_iter().chain(shape.iter().copied()).collect();
        let part = match rows {
            Some(_) => out.get_item((PySlice::full(py), cut))?,
            None => out.get_item(cut)?,
        };
        items.push(part.call_method1("reshape", (full,))?);
        start += len;
    }
    pyo3::types::PyTuple::new(py, items)
}

/// New arrays of the given shapes, filled in order from `src` (one state's parts).
fn parts_of<'py>(
    py: Python<'py>,
    src: &[f64],
    parts: &[&[usize]],
) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
    let mut start = 0usize;
    let mut items: SmallVec<[Bound<'py, PyArrayDyn<f64>>; 4]> = SmallVec::new();
    for shape in parts {
        let len: usize = shape.iter().product();
        let part = new_array(py, &[], shape)?;
        // SAFETY: a new contiguous array, fully written here.
        let dst = unsafe { part.as_slice_mut() }.expect("new array is contiguous");
        dst.copy_from_slice(&src[start..start + len]);
        items.push(part);
        start += len;
    }
    pyo3::types::PyTuple::new(py, items)
}
