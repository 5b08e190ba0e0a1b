//! Many states at once: inverse dynamics, the mass matrix, forward dynamics, the gravity
//! torques and the geometric Jacobian for the rows of row-major N×n arrays, four states per kernel call (SIMD across states: every
//! scalar of the recursions holds the same quantity for four states) and the worker
//! threads of [`crate::threads`]. Memory is the output plus one small workspace per worker
//! thread, whatever N.
//!
//! ```
//! use robodyn::{batch, models};
//! let puma = models::puma560();
//! let n = puma.n();
//! let states = 10;
//! let q: Vec<f64> = (0..states * n).map(|k| (k as f64 * 0.37).sin()).collect();
//! let (qd, qdd) = (vec![0.1; states * n], vec![0.2; states * n]);
//! let mut tau = vec![0.0; states * n];
//! batch::inverse_dynamics_batch(&puma, &q, &qd, &qdd, &mut tau).unwrap();
//! // Row k is what the one-state call gives for state k.
//! let one = puma.inverse_dynamics(&q[3 * n..4 * n], &qd[..n], &qdd[..n], None).unwrap();
//! assert!((0..n).all(|i| (tau[3 * n + i] - one[i]).abs() < 1e-12));
//! ```
//!
//! ## Row drivers
//!
//! For batch loops of one's own (other input layouts, extra terms per row, stretches of a
//! larger array), [`inverse_dynamics_rows`], [`mass_matrix_rows`],
//! [`forward_dynamics_rows`], [`gravity_torques_rows`] and [`jacobian_rows`] run the
//! four-state kernels over row-major arrays, each group of rows checked for finiteness as
//! soon as it is written (while it is still in the cache, on the thread that wrote it,
//! rather than in a pass over the whole output afterwards), and [`run_rows`] runs any
//! one-state function on every row in parallel. Errors carry the failing row
//! ([`RowError`]).

use crate::algorithms::jacobian::{jacobian, jacobian_lanes, JacobianFrame};
use crate::algorithms::rnea::{gravity_lanes, gravity_torques};
use crate::algorithms::{aba::aba, crba::crba, rnea::rnea};
use crate::algorithms::{aba::aba_lanes, crba::crba_lanes, rnea::rnea_lanes};
use crate::error::{all_finite, check_vector, overflow_error, Error, Result};
use crate::lanes;
use crate::lanes::LaneWorkspace;
use crate::model::Robot;
pub use crate::scalar::LANES;
use crate::workspace::Workspace;

mod derivatives;
pub use derivatives::{
    forward_dynamics_derivatives_batch, forward_dynamics_derivatives_rows,
    inverse_dynamics_derivatives_batch, inverse_dynamics_derivatives_rows,
    inverse_dynamics_derivatives_wrench_rows, linearize_batch, linearize_rows,
    mass_matrix_derivatives_rows, mass_matrix_inverse_batch, mass_matrix_inverse_rows,
};

/// A row's error, with the row it came from.
pub type RowError = (usize, Error);

/// Rows `k..k + LANES` of an input, `rows(i)` giving row i: the argument form of the
/// four-state kernels.
#[inline]
pub(crate) fn four_rows<'a>(rows: impl Fn(usize) -> &'a [f64], k: usize) -> [&'a [f64]; LANES] {
    std::array::from_fn(|j| rows(k + j))
}

/// Rows k..k + 4 of three row-major inputs of n values a row, each checked (finite, of
/// length n) when `check`; an error names the input and the row.
#[inline]
pub(crate) fn three_rows<'a>(
    x: [(&str, &'a [f64]); 3],
    n: usize,
    k: usize,
    check: bool,
) -> std::result::Result<[[&'a [f64]; LANES]; 3], RowError> {
    let rows = x.map(|(_, v)| four_rows(|k| row(v, n, k), k));
    if check {
        for ((name, _), r) in x.iter().zip(&rows) {
            check_rows(name, r, n, k)?;
        }
    }
    Ok(rows)
}

/// Splits `out` (LANES rows of `per` values) into its rows.
#[inline]
pub(crate) fn split_rows(out: &mut [f64], per: usize) -> [&mut [f64]; LANES] {
    let mut it = out.chunks_mut(per);
    std::array::from_fn(|_| it.next().expect("LANES rows"))
}

/// Checks one input's four rows; the error names the failing row `k + j`. The row
/// drivers check whole inputs at once first and check rows only where some value is not
/// finite (the lengths are whole rows by then).
pub(crate) fn check_rows(
    argument: &str,
    rows: &[&[f64]; LANES],
    n: usize,
    k: usize,
) -> std::result::Result<(), RowError> {
    for (j, row) in rows.iter().enumerate() {
        check_vector(argument, row, n).map_err(|e| (k + j, e))?;
    }
    Ok(())
}

/// τ = RNEA(q, q̇, q̈) (Featherstone 2008, §5.3) for rows k..k+4 into `out` (four rows of
/// n); the rows are checked (length n, finite) and an error names the failing row.
#[allow(clippy::too_many_arguments)]
pub(crate) fn inverse_dynamics4(
    robot: &Robot,
    lw: &mut LaneWorkspace,
    k: usize,
    check: bool,
    q: [&[f64]; LANES],
    qd: [&[f64]; LANES],
    qdd: [&[f64]; LANES],
    out: &mut [f64],
) -> std::result::Result<(), RowError> {
    let n = robot.n();
    if check {
        check_rows("q", &q, n, k)?;
        check_rows("qd", &qd, n, k)?;
        check_rows("qdd", &qdd, n, k)?;
    }
    lanes::load(q, &mut lw.q);
    lanes::load(qd, &mut lw.qd);
    lanes::load(qdd, &mut lw.qdd);
    rnea_lanes(robot, lw);
    lanes::store(&lw.tau, split_rows(out, n));
    Ok(())
}

/// H(q) by CRBA (Featherstone 2008, §6.2) for rows k..k+4 into `out` (four n×n
/// matrices; H is symmetric, so row- and column-major agree).
pub(crate) fn mass_matrix4(
    robot: &Robot,
    lw: &mut LaneWorkspace,
    k: usize,
    check: bool,
    q: [&[f64]; LANES],
    out: &mut [f64],
) -> std::result::Result<(), RowError> {
    let n = robot.n();
    if check {
        check_rows("q", &q, n, k)?;
    }
    lanes::load(q, &mut lw.q);
    crba_lanes(robot, lw);
    lanes::store(&lw.h, split_rows(out, n * n));
    Ok(())
}

/// q̈ = FD(q, q̇, τ) by ABA (Featherstone 2008, §7.3) for rows k..k+4 into `out`; states
/// whose mass matrix is singular are rerun one by one in `ws`, which reports the error.
#[allow(clippy::too_many_arguments)]
pub(crate) fn forward_dynamics4(
    robot: &Robot,
    lw: &mut LaneWorkspace,
    ws: &mut Workspace,
    k: usize,
    check: bool,
    q: [&[f64]; LANES],
    qd: [&[f64]; LANES],
    tau: [&[f64]; LANES],
    out: &mut [f64],
) -> std::result::Result<(), RowError> {
    let n = robot.n();
    if check {
        check_rows("q", &q, n, k)?;
        check_rows("qd", &qd, n, k)?;
        check_rows("tau", &tau, n, k)?;
    }
    lanes::load(q, &mut lw.q);
    lanes::load(qd, &mut lw.qd);
    lanes::load(tau, &mut lw.tau);
    if aba_lanes(robot, lw) {
        lanes::store(&lw.qdd, split_rows(out, n));
        return Ok(());
    }
    for (j, row) in split_rows(out, n).into_iter().enumerate() {
        let qdd = aba(robot, ws, q[j], qd[j], tau[j]).map_err(|e| (k + j, e))?;
        row.copy_from_slice(qdd.as_slice());
    }
    Ok(())
}

/// G(q) (RNEA at q̇ = q̈ = 0, reduced to statics) for rows k..k+4 into `out` (four rows
/// of n).
pub(crate) fn gravity_torques4(
    robot: &Robot,
    lw: &mut LaneWorkspace,
    k: usize,
    check: bool,
    q: [&[f64]; LANES],
    out: &mut [f64],
) -> std::result::Result<(), RowError> {
    let n = robot.n();
    if check {
        check_rows("q", &q, n, k)?;
    }
    lanes::load(q, &mut lw.q);
    gravity_lanes(robot, lw);
    lanes::store(&lw.tau, split_rows(out, n));
    Ok(())
}

/// The geometric Jacobian of the tool or of link `link` for rows k..k+4 into `out` (four
/// row-major 6×n matrices).
#[allow(clippy::too_many_arguments)]
pub(crate) fn jacobian4(
    robot: &Robot,
    lw: &mut LaneWorkspace,
    k: usize,
    check: bool,
    q: [&[f64]; LANES],
    link: Option<usize>,
    frame: JacobianFrame,
    out: &mut [f64],
) -> std::result::Result<(), RowError> {
    let n = robot.n();
    if check {
        check_rows("q", &q, n, k)?;
    }
    lanes::load(q, &mut lw.q);
    jacobian_lanes(robot, lw, link, frame);
    // Lanes hold 6×n column-major; each state's output is row-major.
    lanes::store_transposed(&lw.jacobian, 6, n, split_rows(out, 6 * n));
    Ok(())
}

/// Runs `four(lanes, ws, k, out)` on each group of four rows starting at row k, and
/// `one(ws, k, out)` on the rows left over, in parallel over groups. `out` holds `rows`
/// rows of `per` values. Each group is checked for finiteness as soon as it is written
/// (a non-finite row is the overflow error of `arrays`). Returns the first failing row's
/// error.
pub(crate) fn run_in_lanes<F1, F4>(
    robot: &Robot,
    arrays: &RowArrays<'_>,
    rows: usize,
    per: usize,
    out: &mut [f64],
    one: &F1,
    four: &F4,
) -> std::result::Result<(), RowError>
where
    F1: Fn(&mut Workspace, usize, &mut [f64]) -> Result<()> + Sync,
    F4: Fn(
            &mut LaneWorkspace,
            &mut Workspace,
            usize,
            &mut [f64],
        ) -> std::result::Result<(), RowError>
        + Sync,
{
    threads_configured()?;
    // Nothing to compute (also for a robot without joints, whose rows are empty).
    if rows == 0 || per == 0 {
        return Ok(());
    }
    // Coupled joints have no four-lane form: one state at a time.
    if robot.coupled().is_some() {
        return run_rows(robot, rows, per, out, &|ws, k, o| {
            one(ws, k, o)?;
            arrays.check_written(k, o, per).map_err(|(_, e)| e)
        });
    }
    let per = per.max(1);
    let group = LANES * per;
    let work = |(lw, ws): &mut (LaneWorkspace, Workspace), (g, chunk): (usize, &mut [f64])| {
        let k = g * LANES;
        if chunk.len() == group {
            four(lw, ws, k, chunk)?;
        } else {
            chunk
                .chunks_mut(per)
                .enumerate()
                .try_for_each(|(j, row)| one(ws, k + j, row).map_err(|e| (k + j, e)))?;
        }
        arrays.check_written(k, chunk, per)
    };
    let out = &mut out[..rows * per];
    if rows < 16 * LANES {
        // A small batch runs on the calling thread, with the scratch space it kept from
        // its last small batch (building it costs as much as several kernel calls).
        return with_spare_workspaces(robot, |s| {
            out.chunks_mut(group)
                .enumerate()
                .try_for_each(|x| work(s, x))
        });
    }
    crate::threads::try_for_each_chunk(
        out,
        group,
        false,
        4,
        || (LaneWorkspace::new(robot), Workspace::new(robot)),
        work,
    )
}

thread_local! {
    /// The workspaces of this thread's last small batch, reused by the next one that fits.
    static SPARE: std::cell::Cell<Option<Box<(LaneWorkspace, Workspace)>>> =
        const { std::cell::Cell::new(None) };
}

/// Runs `f` with this thread's spare workspaces if they fit `robot` (new ones otherwise),
/// and keeps them for the next call. They hold scratch values only: every kernel writes
/// what it reads.
fn with_spare_workspaces<R>(
    robot: &Robot,
    f: impl FnOnce(&mut (LaneWorkspace, Workspace)) -> R,
) -> R {
    let mut s = SPARE
        .with(|c| c.take())
        .filter(|s| s.0.fits(robot) && s.1.fits(robot))
        .unwrap_or_else(|| Box::new((LaneWorkspace::new(robot), Workspace::new(robot))));
    let r = f(&mut s);
    SPARE.with(|c| c.set(Some(s)));
    r
}

/// The thread pool's configuration, checked before a row driver starts (an invalid
/// `ROBODYN_NUM_THREADS` is reported as an error of row 0: no row has run).
fn threads_configured() -> std::result::Result<(), RowError> {
    crate::threads::check().map_err(|e| (0, e))
}

/// Runs `f(ws, k, out_row)` for every row k of `out` (`rows` rows of `per` values), in
/// parallel over rows with one [`Workspace`] per worker thread. Returns the first failing
/// row's error; an invalid `ROBODYN_NUM_THREADS` is an error of row 0.
pub fn run_rows<F>(
    robot: &Robot,
    rows: usize,
    per: usize,
    out: &mut [f64],
    f: &F,
) -> std::result::Result<(), RowError>
where
    F: Fn(&mut Workspace, usize, &mut [f64]) -> Result<()> + Sync,
{
    threads_configured()?;
    if rows == 0 || per == 0 {
        return Ok(());
    }
    let per = per.max(1);
    let work =
        |ws: &mut Workspace, (k, row): (usize, &mut [f64])| f(ws, k, row).map_err(|e| (k, e));
    let out = &mut out[..rows * per];
    crate::threads::try_for_each_chunk(out, per, rows < 64, 16, || Workspace::new(robot), work)
}

/// A hook called between stretches of a batch with the rows done and the rows in all:
/// progress reports, and cancellation — an `Err` it returns stops the batch before the next
/// stretch and is returned unchanged (as [`crate::simulate::Monitor`] does for a
/// simulation).
pub type BatchMonitor<'a> = &'a mut dyn FnMut(usize, usize) -> Result<()>;

/// Runs a batch of `rows` rows of `per` output values in stretches of `stretch` rows (at
/// least one): `fill(start, m, out)` computes rows start..start + m into `out` (those rows
/// of the whole output; a row driver of this module, say, on the same rows of the inputs).
/// `monitor` is called after every stretch but the last. A row's error names its row
/// counted from 0 in the whole batch.
///
/// ```
/// use robodyn::{batch, models};
/// let puma = models::puma560();
/// let (n, rows) = (puma.n(), 1000);
/// let q = vec![0.2; rows * n];
/// let mut tau = vec![0.0; rows * n];
/// let mut seen = Vec::new();
/// let mut report = |done: usize, all: usize| {
///     seen.push(done * 100 / all);
///     Ok(())
/// };
/// batch::in_stretches(rows, n, &mut tau, 256, Some(&mut report), |start, m, out| {
///     let part = &q[start * n..(start + m) * n];
///     batch::inverse_dynamics_rows(&puma, part, part, part, out)
/// })
/// .unwrap();
/// assert_eq!(seen, [25, 51, 76]);
/// // Cancelled: the monitor's error comes back, the rows after it are not computed.
/// let mut cancel = |_: usize, _: usize| Err(robodyn::Error::invalid("batch", "to run", "cancelled"));
/// let e = batch::in_stretches(rows, n, &mut tau, 256, Some(&mut cancel), |start, m, out| {
///     let part = &q[start * n..(start + m) * n];
///     batch::inverse_dynamics_rows(&puma, part, part, part, out)
/// });
/// assert!(e.unwrap_err().to_string().contains("cancelled"));
/// ```
pub fn in_stretches(
    rows: usize,
    per: usize,
    out: &mut [f64],
    stretch: usize,
    mut monitor: Option<BatchMonitor<'_>>,
    mut fill: impl FnMut(usize, usize, &mut [f64]) -> std::result::Result<(), RowError>,
) -> Result<()> {
    batch_rows("out", out, per, Some(rows))?;
    let stretch = stretch.max(1);
    let mut start = 0;
    while start < rows {
        let m = stretch.min(rows - start);
        let part = &mut out[start * per..(start + m) * per];
        fill(start, m, part).map_err(|(k, e)| row_error((start + k, e)))?;
        start += m;
        if start < rows {
            if let Some(monitor) = monitor.as_mut() {
                monitor(start, rows)?;
            }
        }
    }
    Ok(())
}

/// The sequence of every public batch function: checks the thread pool's configuration,
/// that the inputs hold one number N of rows of n values each and `out` = (name, values,
/// per) N rows of `per`; and runs `rows` (a row driver, which fills `out` and checks it
/// for finiteness as it goes: an overflow names the row and the input of largest magnitude
/// in it). A failing row's error names the row.
pub(crate) fn checked_batch(
    robot: &Robot,
    inputs: &[(&str, &[f64])],
    out: (&str, &mut [f64], usize),
    rows: impl FnOnce(&mut [f64]) -> std::result::Result<(), RowError>,
) -> Result<()> {
    crate::threads::check()?;
    let n = robot.n();
    let (out_name, out, per) = out;
    let mut count = None;
    for (name, x) in inputs {
        count = Some(batch_rows(name, x, n, count)?);
    }
    batch_rows(out_name, out, per, count)?;
    rows(out).map_err(row_error)
}

/// Checks that a row-major batch has a whole number of rows of `n` and returns the rows.
pub(crate) fn batch_rows(
    argument: &str,
    values: &[f64],
    n: usize,
    rows: Option<usize>,
) -> Result<usize> {
    let expected = |what: String| Error::shape(argument, what, format!("{} values", values.len()));
    match rows {
        Some(r) if values.len() != r * n => Err(expected(format!("{r} rows of {n} values"))),
        Some(r) => Ok(r),
        None if n > 0 && !values.len().is_multiple_of(n) => {
            Err(expected(format!("a multiple of {n} values")))
        }
        None => Ok(values.len().checked_div(n).unwrap_or(0)),
    }
}

/// Row k of a row-major array of rows of n.
#[inline]
pub(crate) fn row(x: &[f64], n: usize, k: usize) -> &[f64] {
    &x[k * n..(k + 1) * n]
}

/// What a row driver reads and what it is called: its output's name and its inputs, each
/// row-major with rows of n values (or of a width of its own). An overflow in row k names
/// the output, the row and the input of largest magnitude in that row.
#[derive(Clone, Copy)]
pub(crate) struct RowArrays<'a> {
    output: &'a str,
    inputs: &'a [(&'a str, &'a [f64])],
    n: usize,
    widths: Option<&'a [usize]>,
}

impl<'a> RowArrays<'a> {
    pub(crate) fn new(output: &'a str, inputs: &'a [(&'a str, &'a [f64])], n: usize) -> Self {
        RowArrays {
            output,
            inputs,
            n,
            widths: None,
        }
    }

    /// Inputs of rows of `widths[i]` values each (a floating robot's q of nq, v of nv).
    pub(crate) fn with_widths(
        output: &'a str,
        inputs: &'a [(&'a str, &'a [f64])],
        widths: &'a [usize],
    ) -> Self {
        RowArrays {
            output,
            inputs,
            n: 0,
            widths: Some(widths),
        }
    }

    fn width(&self, i: usize) -> usize {
        self.widths.map_or(self.n, |w| w[i])
    }

    /// The rows of a stretch: `out.len() / per`, every input holding that many rows.
    pub(crate) fn rows(&self, out: &[f64], per: usize) -> std::result::Result<usize, RowError> {
        let rows = out.len().checked_div(per).unwrap_or(0);
        for (i, (name, x)) in self.inputs.iter().enumerate() {
            batch_rows(name, x, self.width(i), Some(rows)).map_err(|e| (0, e))?;
        }
        Ok(rows)
    }

    /// The overflow error of row k.
    #[cold]
    #[inline(never)]
    pub(crate) fn overflow(&self, k: usize) -> Error {
        // Row k of each input (a row driver has at most four), without allocating.
        let mut rows: [(&str, &[f64]); 4] = [("", &[]); 4];
        for (i, (slot, (name, x))) in rows.iter_mut().zip(self.inputs).enumerate() {
            *slot = (name, row(x, self.width(i), k));
        }
        overflow_error(self.output, &rows[..self.inputs.len().min(4)])
    }

    /// Checks rows k.. of `out` (rows of `per` values), just written: the first row that
    /// is not finite is an overflow error of that row.
    #[inline]
    pub(crate) fn check_written(
        &self,
        k: usize,
        out: &[f64],
        per: usize,
    ) -> std::result::Result<(), RowError> {
        if all_finite(out) {
            return Ok(());
        }
        let j = out
            .chunks(per.max(1))
            .position(|r| !all_finite(r))
            .unwrap_or(0);
        Err((k + j, self.overflow(k + j)))
    }
}

pub(crate) fn row_error((row, e): RowError) -> Error {
    Error::invalid(
        "batch",
        "valid inputs in every row",
        format!("in row {row}: {e}"),
    )
}

/// τ = RNEA(q, q̇, q̈) (Featherstone 2008, §5.3) for the rows of the row-major arrays `q`,
/// `qd`, `qdd` (rows of n) into `out` (as many rows of n), four states per kernel call and
/// in parallel; a non-finite output row is an overflow error. An error names the failing
/// row, counted from 0 in these arrays. The batch loop of [`inverse_dynamics_batch`] and of
/// the Python bindings.
pub fn inverse_dynamics_rows(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    out: &mut [f64],
) -> std::result::Result<(), RowError> {
    let n = robot.n();
    let inputs = [("q", q), ("qd", qd), ("qdd", qdd)];
    let arrays = RowArrays::new("inverse_dynamics", &inputs, n);
    let rows = arrays.rows(out, n)?;
    let clean = all_finite(q) && all_finite(qd) && all_finite(qdd);
    run_in_lanes(
        robot,
        &arrays,
        rows,
        n,
        out,
        &|ws, k, out| {
            let t = rnea(robot, ws, row(q, n, k), row(qd, n, k), row(qdd, n, k), None)?;
            out.copy_from_slice(t.as_slice());
            Ok(())
        },
        &|lw, _, k, out| {
            inverse_dynamics4(
                robot,
                lw,
                k,
                !clean,
                four_rows(|k| row(q, n, k), k),
                four_rows(|k| row(qd, n, k), k),
                four_rows(|k| row(qdd, n, k), k),
                out,
            )
        },
    )
}

/// H(q) by CRBA (Featherstone 2008, §6.2) for the rows of the row-major array `q` (rows of
/// n) into `out` (as many n×n matrices; H is symmetric, so row- and column-major agree),
/// as [`inverse_dynamics_rows`] does.
pub fn mass_matrix_rows(
    robot: &Robot,
    q: &[f64],
    out: &mut [f64],
) -> std::result::Result<(), RowError> {
    let n = robot.n();
    let inputs = [("q", q)];
    let arrays = RowArrays::new("mass_matrix", &inputs, n);
    let rows = arrays.rows(out, n * n)?;
    let clean = all_finite(q);
    run_in_lanes(
        robot,
        &arrays,
        rows,
        n * n,
        out,
        &|ws, k, out| {
            out.copy_from_slice(crba(robot, ws, row(q, n, k))?.as_slice());
            Ok(())
        },
        &|lw, _, k, out| mass_matrix4(robot, lw, k, !clean, four_rows(|k| row(q, n, k), k), out),
    )
}

/// q̈ = FD(q, q̇, τ) by ABA (Featherstone 2008, §7.3) for the rows of the row-major arrays
/// `q`, `qd`, `tau` (rows of n) into `out`, as [`inverse_dynamics_rows`] does.
pub fn forward_dynamics_rows(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    out: &mut [f64],
) -> std::result::Result<(), RowError> {
    let n = robot.n();
    let inputs = [("q", q), ("qd", qd), ("tau", tau)];
    let arrays = RowArrays::new("forward_dynamics", &inputs, n);
    let rows = arrays.rows(out, n)?;
    let clean = all_finite(q) && all_finite(qd) && all_finite(tau);
    run_in_lanes(
        robot,
        &arrays,
        rows,
        n,
        out,
        &|ws, k, out| {
            out.copy_from_slice(
                aba(robot, ws, row(q, n, k), row(qd, n, k), row(tau, n, k))?.as_slice(),
            );
            Ok(())
        },
        &|lw, ws, k, out| {
            forward_dynamics4(
                robot,
                lw,
                ws,
                k,
                !clean,
                four_rows(|k| row(q, n, k), k),
                four_rows(|k| row(qd, n, k), k),
                four_rows(|k| row(tau, n, k), k),
                out,
            )
        },
    )
}

/// G(q), the gravity torques, for the rows of the row-major array `q` (rows of n) into
/// `out` (as many rows of n), as [`inverse_dynamics_rows`] does.
pub fn gravity_torques_rows(
    robot: &Robot,
    q: &[f64],
    out: &mut [f64],
) -> std::result::Result<(), RowError> {
    let n = robot.n();
    let inputs = [("q", q)];
    let arrays = RowArrays::new("gravity_torques", &inputs, n);
    let rows = arrays.rows(out, n)?;
    let clean = all_finite(q);
    run_in_lanes(
        robot,
        &arrays,
        rows,
        n,
        out,
        &|ws, k, out| {
            out.copy_from_slice(gravity_torques(robot, ws, row(q, n, k))?.as_slice());
            Ok(())
        },
        &|lw, _, k, out| {
            gravity_torques4(robot, lw, k, !clean, four_rows(|k| row(q, n, k), k), out)
        },
    )
}

/// The 6×n geometric Jacobian (rows [v; ω]) of the tool (`link = None`) or of link `link`
/// for the rows of the row-major array `q` (rows of n) into `out` (as many row-major 6×n
/// matrices), as [`inverse_dynamics_rows`] does. An unknown link is an error of row 0.
pub fn jacobian_rows(
    robot: &Robot,
    q: &[f64],
    link: Option<usize>,
    frame: JacobianFrame,
    out: &mut [f64],
) -> std::result::Result<(), RowError> {
    let n = robot.n();
    let inputs = [("q", q)];
    let arrays = RowArrays::new("jacobian", &inputs, n);
    let rows = arrays.rows(out, 6 * n)?;
    let clean = all_finite(q);
    robot.target_link(link).map_err(|e| (0, e))?;
    run_in_lanes(
        robot,
        &arrays,
        rows,
        6 * n,
        out,
        &|ws, k, out| {
            let j = jacobian(robot, ws, row(q, n, k), link, frame)?;
            for r in 0..6 {
                for c in 0..n {
                    out[r * n + c] = j[(r, c)];
                }
            }
            Ok(())
        },
        &|lw, _, k, out| {
            jacobian4(
                robot,
                lw,
                k,
                !clean,
                four_rows(|k| row(q, n, k), k),
                link,
                frame,
                out,
            )
        },
    )
}

/// τ = RNEA(q, q̇, q̈) for every row of the row-major N×n arrays `q`, `qd`, `qdd`, into
/// `tau` (N×n).
pub fn inverse_dynamics_batch(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &mut [f64],
) -> Result<()> {
    let n = robot.n();
    checked_batch(
        robot,
        &[("q", q), ("qd", qd), ("qdd", qdd)],
        ("tau", tau, n),
        |out| inverse_dynamics_rows(robot, q, qd, qdd, out),
    )
}

/// H(q) for every row of the row-major N×n array `q`, into `h` (N×n×n).
pub fn mass_matrix_batch(robot: &Robot, q: &[f64], h: &mut [f64]) -> Result<()> {
    let n = robot.n();
    checked_batch(robot, &[("q", q)], ("h", h, n * n), |out| {
        mass_matrix_rows(robot, q, out)
    })
}

/// q̈ = FD(q, q̇, τ) by ABA for every row of the row-major N×n arrays, into `qdd` (N×n).
pub fn forward_dynamics_batch(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    qdd: &mut [f64],
) -> Result<()> {
    let n = robot.n();
    checked_batch(
        robot,
        &[("q", q), ("qd", qd), ("tau", tau)],
        ("qdd", qdd, n),
        |out| forward_dynamics_rows(robot, q, qd, tau, out),
    )
}

/// G(q) for every row of the row-major N×n array `q`, into `g` (N×n).
pub fn gravity_torques_batch(robot: &Robot, q: &[f64], g: &mut [f64]) -> Result<()> {
    let n = robot.n();
    checked_batch(robot, &[("q", q)], ("g", g, n), |out| {
        gravity_torques_rows(robot, q, out)
    })
}

/// The geometric Jacobian of the tool (`link = None`) or of link `link` for every row of
/// the row-major N×n array `q`, into `jac` (N row-major 6×n matrices).
///
/// ```
/// use robodyn::{batch, models, JacobianFrame};
/// let arm = models::two_link(1.0, 1.0, 1.0, 1.0, [0.0, 0.0]).unwrap();
/// let q = [0.0, 0.0, 0.3, -0.2];
/// let mut jac = vec![0.0; 2 * 6 * 2];
/// batch::jacobian_batch(&arm, &q, None, JacobianFrame::Base, &mut jac).unwrap();
/// let one = arm.jacobian(&q[2..], JacobianFrame::Base, None).unwrap();
/// // Row r, column c of state 1 at 12 + 2r + c.
/// assert!((0..6).all(|r| (0..2).all(|c| (jac[12 + 2 * r + c] - one[(r, c)]).abs() < 1e-12)));
/// // Stretched along x, the tip of state 0 moves along y at 2 m/rad and 1 m/rad.
/// assert_eq!((jac[2], jac[3]), (2.0, 1.0));
/// ```
pub fn jacobian_batch(
    robot: &Robot,
    q: &[f64],
    link: Option<usize>,
    frame: JacobianFrame,
    jac: &mut [f64],
) -> Result<()> {
    robot.target_link(link)?;
    checked_batch(
        robot,
        &[("q", q)],
        ("jacobian", jac, 6 * robot.n()),
        |out| jacobian_rows(robot, q, link, frame, out),
    )
}
