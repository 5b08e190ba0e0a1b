//! XLA FFI handlers: robodyn's kernels as custom calls that XLA runs itself, for
//! `robodyn.jax` (`jax.ffi.ffi_call`), with XLA's buffers read and written in place, no
//! Python and no GIL on the way.
//!
//! The types below are the stable C ABI of `xla/ffi/api/c_api.h` (the struct layouts of
//! API major version 0), the part a handler needs: the call frame with its argument,
//! result and attribute lists, buffers, scalar attributes, the metadata extension (XLA asks
//! a handler which API version it speaks before it registers it) and error creation.
//!
//! One handler, `robodyn_value`, serves every value: attributes `robot` (a key of the
//! registry below), `op` (which function), `link` (−1 for the tool) and `frame`. The robots
//! it serves are registered from Python (`_ffi_register`) and kept for the life of the
//! process, as XLA keeps what it compiled.

use robodyn::algorithms::{aba, crba, forward_kinematics, jacobian, rnea};
use robodyn::algorithms::{aba_derivatives, mass_matrix_derivatives, minverse, rnea_derivatives};
use robodyn::batch::{
    forward_dynamics_derivatives_rows, forward_dynamics_rows, gravity_torques_rows,
    inverse_dynamics_derivatives_rows, inverse_dynamics_rows, jacobian_rows,
    mass_matrix_derivatives_rows, mass_matrix_inverse_rows, mass_matrix_rows, run_rows,
};
use robodyn::{FloatingRobot, JacobianFrame, Robot, Workspace};
use std::ffi::{c_char, c_void, CString};
use std::sync::{Arc, Mutex};

use super::arrays::{write_matrix, write_pose};

#[repr(C)]
struct ExtensionBase {
    struct_size: usize,
    kind: i32,
    next: *mut ExtensionBase,
}

#[repr(C)]
#[derive(Clone, Copy)]
struct ApiVersion {
    struct_size: usize,
    extension_start: *mut ExtensionBase,
    major: i32,
    minor: i32,
}

#[repr(C)]
struct ErrorCreateArgs {
    struct_size: usize,
    extension_start: *mut ExtensionBase,
    message: *const c_char,
    code: i32,
}

#[repr(C)]
struct Api {
    struct_size: usize,
    extension_start: *mut ExtensionBase,
    api_version: ApiVersion,
    internal_api: *const c_void,
    error_create: unsafe extern "C" fn(*mut ErrorCreateArgs) -> *mut c_void,
}

#[repr(C)]
struct Buffer {
    struct_size: usize,
    extension_start: *mut ExtensionBase,
    dtype: i32,
    data: *mut c_void,
    rank: i64,
    dims: *const i64,
}

#[repr(C)]
struct List {
    struct_size: usize,
    extension_start: *mut ExtensionBase,
    size: i64,
    types: *const i32,
    items: *const *mut c_void,
}

#[repr(C)]
struct ByteSpan {
    ptr: *const c_char,
    len: usize,
}

#[repr(C)]
struct Attrs {
    struct_size: usize,
    extension_start: *mut ExtensionBase,
    size: i64,
    types: *const i32,
    names: *const *const ByteSpan,
    attrs: *const *mut c_void,
}

#[repr(C)]
struct Scalar {
    dtype: i32,
    value: *const c_void,
}

#[repr(C)]
struct CallFrame {
    struct_size: usize,
    extension_start: *mut ExtensionBase,
    api: *const Api,
    ctx: *mut c_void,
    stage: i32,
    args: List,
    rets: List,
    attrs: Attrs,
    future: *mut c_void,
}

#[repr(C)]
struct Metadata {
    struct_size: usize,
    api_version: ApiVersion,
    traits: u32,
}

#[repr(C)]
struct MetadataExtension {
    base: ExtensionBase,
    metadata: *mut Metadata,
}

const EXTENSION_METADATA: i32 = 1;
const STAGE_EXECUTE: i32 = 3;
const DTYPE_S64: i32 = 5;
const DTYPE_F64: i32 = 12;
const ERROR_INVALID_ARGUMENT: i32 = 3;

/// A robot the handler serves, with a workspace for single states.
enum Model {
    Fixed(Arc<Robot>, Mutex<Workspace>),
    Floating(Arc<FloatingRobot>, Mutex<Workspace>),
}

static REGISTRY: Mutex<Vec<Arc<Model>>> = Mutex::new(Vec::new());

/// The registry key of the robot that `is_it` recognises, registered by `make` on first
/// use (the same robot object keeps its key).
fn register(is_it: impl Fn(&Model) -> bool, make: impl FnOnce() -> Model) -> usize {
    let mut all = REGISTRY.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(k) = all.iter().position(|m| is_it(m)) {
        return k;
    }
    all.push(Arc::new(make()));
    all.len() - 1
}

pub(crate) fn register_fixed(robot: &Arc<Robot>) -> usize {
    register(
        |m| matches!(m, Model::Fixed(r, _) if Arc::ptr_eq(r, robot)),
        || Model::Fixed(robot.clone(), Mutex::new(Workspace::new(robot))),
    )
}

pub(crate) fn register_floating(robot: &Arc<FloatingRobot>) -> usize {
    register(
        |m| matches!(m, Model::Floating(r, _) if Arc::ptr_eq(r, robot)),
        || Model::Floating(robot.clone(), Mutex::new(robot.workspace())),
    )
}

/// The registered robot of a call (its `robot` attribute) and the call's input buffers
/// with the first one's batch size.
unsafe fn model_and_inputs(
    frame: &CallFrame,
) -> Result<(Arc<Model>, Vec<&[f64]>, Option<usize>), String> {
    let key = attribute(&frame.attrs, "robot")? as usize;
    let model = REGISTRY
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .get(key)
        .cloned()
        .ok_or_else(|| format!("robot {key} is not registered"))?;
    let mut inputs = Vec::with_capacity(frame.args.size as usize);
    let mut batch = None;
    for i in 0..frame.args.size as usize {
        let v = view(*frame.args.items.add(i), "argument")?;
        if i == 0 {
            batch = v.batch;
        }
        inputs.push(std::slice::from_raw_parts(v.data as *const f64, v.len));
    }
    Ok((model, inputs, batch))
}

/// The address of the value handler, for `jax.ffi.pycapsule`.
pub(crate) fn value_handler_address() -> usize {
    robodyn_value as *const () as usize
}

/// The address of the handler of the values with their partial derivatives.
pub(crate) fn partials_handler_address() -> usize {
    robodyn_partials as *const () as usize
}

/// An input or output buffer as a slice, with its leading (batch) dimensions.
struct View {
    data: *mut f64,
    len: usize,
    batch: Option<usize>,
}

unsafe fn view(item: *mut c_void, what: &str) -> Result<View, String> {
    let b = &*(item as *const Buffer);
    if b.dtype != DTYPE_F64 {
        return Err(format!(
            "{what}: expected float64, got XLA dtype {}",
            b.dtype
        ));
    }
    let dims = std::slice::from_raw_parts(b.dims, b.rank as usize);
    let len = dims.iter().product::<i64>() as usize;
    let batch = (dims.len() > 1).then(|| dims[..dims.len() - 1].iter().product::<i64>() as usize);
    Ok(View {
        data: b.data as *mut f64,
        len,
        batch,
    })
}

/// The scalar integer attribute `name`.
unsafe fn attribute(attrs: &Attrs, name: &str) -> Result<i64, String> {
    for i in 0..attrs.size as usize {
        let span = &**attrs.names.add(i);
        let key = std::slice::from_raw_parts(span.ptr as *const u8, span.len);
        if key == name.as_bytes() {
            let s = &*(*attrs.attrs.add(i) as *const Scalar);
            if s.dtype != DTYPE_S64 {
                return Err(format!("attribute {name}: expected int64"));
            }
            return Ok(*(s.value as *const i64));
        }
    }
    Err(format!("attribute {name} missing"))
}

fn link(l: i64) -> Option<usize> {
    (l >= 0).then_some(l as usize)
}

fn frame(f: i64) -> JacobianFrame {
    if f == 1 {
        JacobianFrame::Tool
    } else {
        JacobianFrame::Base
    }
}

/// Runs a value on the buffers of the call (inputs `x`, output `out`).
fn run(
    model: &Model,
    op: i64,
    l: i64,
    f: i64,
    x: &[&[f64]],
    batch: Option<usize>,
    out: &mut [f64],
) -> robodyn::Result<()> {
    let (l, fr) = (link(l), frame(f));
    let rows_error = |(k, e): robodyn::batch::RowError| {
        robodyn::Error::invalid("batch", format!("row {k} to succeed"), e.to_string())
    };
    match model {
        Model::Fixed(r, cached) => {
            let r: &Robot = r;
            let n = r.n();
            fn row(a: &[f64], n: usize, k: usize) -> &[f64] {
                &a[k * n..(k + 1) * n]
            }
            let one = |ws: &mut Workspace, k: usize, o: &mut [f64]| -> robodyn::Result<()> {
                match op {
                    0 => o.copy_from_slice(
                        rnea::rnea(
                            r,
                            ws,
                            row(x[0], n, k),
                            row(x[1], n, k),
                            row(x[2], n, k),
                            None,
                        )?
                        .as_slice(),
                    ),
                    1 => o.copy_from_slice(
                        aba::aba(r, ws, row(x[0], n, k), row(x[1], n, k), row(x[2], n, k))?
                            .as_slice(),
                    ),
                    2 => o.copy_from_slice(crba::crba(r, ws, row(x[0], n, k))?.as_slice()),
                    3 => {
                        o.copy_from_slice(rnea::gravity_torques(r, ws, row(x[0], n, k))?.as_slice())
                    }
                    4 => o.copy_from_slice(
                        rnea::bias_torques(r, ws, row(x[0], n, k), row(x[1], n, k))?.as_slice(),
                    ),
                    5 => write_pose(
                        &forward_kinematics::frame_pose(r, ws, row(x[0], n, k), l)?,
                        o,
                    ),
                    _ => write_matrix(jacobian::jacobian(r, ws, row(x[0], n, k), l, fr)?, o),
                }
                Ok(())
            };
            let Some(rows) = batch else {
                let mut ws = cached.try_lock();
                return match ws.as_deref_mut() {
                    Ok(ws) => one(ws, 0, out),
                    Err(_) => one(&mut Workspace::new(r), 0, out),
                };
            };
            let per = out.len() / rows.max(1);
            match op {
                0 => inverse_dynamics_rows(r, x[0], x[1], x[2], out),
                1 => forward_dynamics_rows(r, x[0], x[1], x[2], out),
                2 => mass_matrix_rows(r, x[0], out),
                3 => gravity_torques_rows(r, x[0], out),
                6 => jacobian_rows(r, x[0], l, fr, out),
                _ => run_rows(r, rows, per, out, &one),
            }
            .map_err(rows_error)
        }
        Model::Floating(fb, cached) => {
            let fb: &FloatingRobot = fb;
            let (nq, nv) = (fb.nq(), fb.nv());
            let width = |i: usize| if i == 0 { nq } else { nv };
            let one = |ws: &mut Workspace, k: usize, o: &mut [f64]| -> robodyn::Result<()> {
                let row = |i: usize| &x[i][k * width(i)..(k + 1) * width(i)];
                match op {
                    0 => fb.rnea_into(ws, row(0), row(1), row(2), o),
                    1 => fb.forward_dynamics_into(ws, row(0), row(1), row(2), o),
                    2 => fb.crba_into(ws, row(0), o),
                    3 => fb.gravity_into(ws, row(0), o),
                    4 => fb.bias_forces_into(ws, row(0), row(1), o),
                    5 => {
                        write_pose(&fb.frame_pose(ws, row(0), l)?, o);
                        Ok(())
                    }
                    _ => fb.jacobian_into(ws, row(0), l, fr, o),
                }
            };
            let Some(rows) = batch else {
                let mut ws = cached.try_lock();
                return match ws.as_deref_mut() {
                    Ok(ws) => one(ws, 0, out),
                    Err(_) => one(&mut fb.workspace(), 0, out),
                };
            };
            let per = out.len() / rows.max(1);
            run_rows(fb.fixed_base(), rows, per, out, &one).map_err(rows_error)
        }
    }
}

unsafe fn execute(frame: &CallFrame) -> Result<(), String> {
    let op = attribute(&frame.attrs, "op")?;
    let l = attribute(&frame.attrs, "link")?;
    let f = attribute(&frame.attrs, "frame")?;
    let (model, inputs, batch) = model_and_inputs(frame)?;
    if frame.rets.size != 1 {
        return Err("expected one result".into());
    }
    let o = view(*frame.rets.items, "result")?;
    let out = std::slice::from_raw_parts_mut(o.data, o.len);
    run(&model, op, l, f, &inputs, batch, out).map_err(|e| e.to_string())
}

/// The values with their partials for a fixed-base robot: `outs` the value, then the
/// partials of the inputs in `which`, each n×n (∂H/∂q: n×n×n) a row, row-major.
fn run_partials(
    r: &Robot,
    cached: &Mutex<Workspace>,
    op: i64,
    which: [bool; 3],
    x: &[&[f64]],
    batch: Option<usize>,
    outs: &mut [&mut [f64]],
) -> robodyn::Result<()> {
    let n = r.n();
    let nn = n * n;
    let rows_error = |(k, e): robodyn::batch::RowError| {
        robodyn::Error::invalid("batch", format!("row {k} to succeed"), e.to_string())
    };
    let rows = batch.unwrap_or(1);
    let zeros = vec![0.0; rows * n];
    // The inputs of the inverse-dynamics derivatives: (q, q̇, q̈) of ID, bias and gravity.
    let id_inputs: [&[f64]; 3] = match op {
        0 => [x[0], x[1], x[2]],
        3 => [x[0], &zeros, &zeros],
        _ => [x[0], x.get(1).copied().unwrap_or(&zeros), &zeros],
    };
    let mut ws_guard = cached.try_lock();
    let mut fresh;
    let ws: &mut Workspace = match ws_guard.as_deref_mut() {
        Ok(ws) => ws,
        Err(_) => {
            fresh = Workspace::new(r);
            &mut fresh
        }
    };
    let (value, parts) = outs.split_first_mut().expect("a value result");
    // The value, as robodyn.jax's value path computes it.
    match (op, batch) {
        (0, None) => value.copy_from_slice(rnea::rnea(r, ws, x[0], x[1], x[2], None)?.as_slice()),
        (1, None) => value.copy_from_slice(aba::aba(r, ws, x[0], x[1], x[2])?.as_slice()),
        (2, None) => value.copy_from_slice(crba::crba(r, ws, x[0])?.as_slice()),
        (3, None) => value.copy_from_slice(rnea::gravity_torques(r, ws, x[0])?.as_slice()),
        (4, None) => value.copy_from_slice(rnea::bias_torques(r, ws, x[0], x[1])?.as_slice()),
        (0, Some(_)) => inverse_dynamics_rows(r, x[0], x[1], x[2], value).map_err(rows_error)?,
        (1, Some(_)) => forward_dynamics_rows(r, x[0], x[1], x[2], value).map_err(rows_error)?,
        (2, Some(_)) => mass_matrix_rows(r, x[0], value).map_err(rows_error)?,
        (3, Some(_)) => gravity_torques_rows(r, x[0], value).map_err(rows_error)?,
        (_, Some(m)) => run_rows(r, m, n, value, &|ws, k, o| {
            let (q, qd) = (&x[0][k * n..(k + 1) * n], &x[1][k * n..(k + 1) * n]);
            o.copy_from_slice(rnea::bias_torques(r, ws, q, qd)?.as_slice());
            Ok(())
        })
        .map_err(rows_error)?,
        _ => return Err(robodyn::Error::invalid("op", "0 to 4", op)),
    }
    let mut parts = parts.iter_mut();
    let mut next = || parts.next().map(|p| &mut **p);
    // Scatters the rows of a kernel's output (`per` values a row, `width` of them the
    // part at `offset`) into a result.
    let scatter = |src: &[f64], per: usize, offset: usize, width: usize, dst: &mut [f64]| {
        for (d, s) in dst.chunks_mut(width).zip(src.chunks(per)) {
            d.copy_from_slice(&s[offset..offset + width]);
        }
    };
    match op {
        0 | 3 | 4 => {
            let count = if op == 3 { 1 } else { 2 };
            if which[0] || (count == 2 && which[1]) {
                let mut both = vec![0.0; rows * 2 * nn];
                match batch {
                    None => {
                        let (a, b) = rnea_derivatives::rnea_derivatives(
                            r,
                            ws,
                            id_inputs[0],
                            id_inputs[1],
                            id_inputs[2],
                            None,
                            false,
                        )?;
                        write_matrix(a, &mut both[..nn]);
                        write_matrix(b, &mut both[nn..]);
                    }
                    Some(_) => inverse_dynamics_derivatives_rows(
                        r,
                        id_inputs[0],
                        id_inputs[1],
                        id_inputs[2],
                        false,
                        &mut both,
                    )
                    .map_err(rows_error)?,
                }
                for (i, wanted) in which.iter().take(count).enumerate() {
                    if *wanted {
                        scatter(
                            &both,
                            2 * nn,
                            i * nn,
                            nn,
                            next().expect("a result per partial"),
                        );
                    }
                }
            }
            if op == 0 && which[2] {
                let h = next().expect("a result per partial");
                match batch {
                    None => h.copy_from_slice(crba::crba(r, ws, x[0])?.as_slice()),
                    Some(_) => mass_matrix_rows(r, x[0], h).map_err(rows_error)?,
                }
            }
        }
        1 => {
            if which[0] || which[1] {
                let mut all = vec![0.0; rows * 3 * nn];
                match batch {
                    None => {
                        let (a, b, c) =
                            aba_derivatives::aba_derivatives(r, ws, x[0], x[1], x[2], false)?;
                        write_matrix(a, &mut all[..nn]);
                        write_matrix(b, &mut all[nn..2 * nn]);
                        write_matrix(c, &mut all[2 * nn..]);
                    }
                    Some(_) => {
                        forward_dynamics_derivatives_rows(r, x[0], x[1], x[2], false, &mut all)
                            .map_err(rows_error)?
                    }
                }
                for (i, wanted) in which.iter().enumerate() {
                    if *wanted {
                        scatter(
                            &all,
                            3 * nn,
                            i * nn,
                            nn,
                            next().expect("a result per partial"),
                        );
                    }
                }
            } else if which[2] {
                let minv = next().expect("a result per partial");
                match batch {
                    None => {
                        minv.copy_from_slice(minverse::mass_matrix_inverse(r, ws, x[0])?.as_slice())
                    }
                    Some(_) => mass_matrix_inverse_rows(r, x[0], minv).map_err(rows_error)?,
                }
            }
        }
        _ => {
            let dh = next().expect("a result per partial");
            match batch {
                None => mass_matrix_derivatives::mass_matrix_derivatives_into(r, ws, x[0], dh)?,
                Some(_) => mass_matrix_derivatives_rows(r, x[0], dh).map_err(rows_error)?,
            }
        }
    }
    Ok(())
}

unsafe fn execute_partials(frame: &CallFrame) -> Result<(), String> {
    let op = attribute(&frame.attrs, "op")?;
    let mask = attribute(&frame.attrs, "which")?;
    let which = [mask & 1 != 0, mask & 2 != 0, mask & 4 != 0];
    let (model, inputs, batch) = model_and_inputs(frame)?;
    let Model::Fixed(r, cached) = &*model else {
        return Err("the partials custom call serves fixed-base robots".into());
    };
    let mut outs = Vec::with_capacity(frame.rets.size as usize);
    for i in 0..frame.rets.size as usize {
        let o = view(*frame.rets.items.add(i), "result")?;
        outs.push(std::slice::from_raw_parts_mut(o.data, o.len));
    }
    run_partials(r, cached, op, which, &inputs, batch, &mut outs).map_err(|e| e.to_string())
}

/// The value handler (XLA_FFI_Handler): answers the metadata query, and at the execute
/// stage runs the value; an error (or a panic) becomes an XLA error with its message.
unsafe extern "C" fn robodyn_value(frame: *mut CallFrame) -> *mut c_void {
    handle(frame, execute)
}

/// The handler of a value with its partial derivatives (the linearization of
/// `robodyn.jax`'s JVP rules): results the value, then ∂y/∂xᵢ for the inputs i of the
/// attribute `which` (a bit mask), in input order.
unsafe extern "C" fn robodyn_partials(frame: *mut CallFrame) -> *mut c_void {
    handle(frame, execute_partials)
}

unsafe fn handle(
    frame: *mut CallFrame,
    body: unsafe fn(&CallFrame) -> Result<(), String>,
) -> *mut c_void {
    let frame = &*frame;
    let ext = frame.extension_start;
    if !ext.is_null() && (*ext).kind == EXTENSION_METADATA {
        let md = &mut *(*(ext as *mut MetadataExtension)).metadata;
        // The handler uses only layouts of API version 0.1 that later minor versions keep:
        // it speaks the runtime's own version where the query says which (some runtimes
        // ask with no API in the frame), else 0.1.
        let (major, minor) = match frame.api.as_ref() {
            Some(api) => (api.api_version.major, api.api_version.minor),
            None => (0, 1),
        };
        md.api_version = ApiVersion {
            struct_size: std::mem::size_of::<ApiVersion>(),
            extension_start: std::ptr::null_mut(),
            major,
            minor,
        };
        md.traits = 0;
        return std::ptr::null_mut();
    }
    let api = &*frame.api;
    if frame.stage != STAGE_EXECUTE {
        return std::ptr::null_mut();
    }
    let result = std::panic::catch_unwind(|| body(frame))
        .unwrap_or_else(|_| Err("robodyn: a kernel panicked".to_string()));
    match result {
        Ok(()) => std::ptr::null_mut(),
        Err(message) => {
            let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
            let mut args = ErrorCreateArgs {
                struct_size: std::mem::size_of::<ErrorCreateArgs>(),
                extension_start: std::ptr::null_mut(),
                message: message.as_ptr(),
                code: ERROR_INVALID_ARGUMENT,
            };
            (api.error_create)(&mut args)
        }
    }
}
