//! The derivative algorithms for many states: each row of the row-major N×n inputs gives
//! one row of the output, computed in parallel over rows with one [`Workspace`] per worker
//! thread (the one-state kernels, see [`crate::algorithms::rnea_derivatives`] and the
//! modules next to it; the inverse-dynamics derivatives without a tool wrench run four
//! states per kernel call, SIMD across states, as [`crate::batch`]'s kernels do). Matrices
//! are written row-major.

use super::RowError;
use super::{batch_rows, check_outputs, four_rows, row, row_error, run_in_lanes, run_rows};
use crate::algorithms::aba_derivatives::aba_derivatives_unchecked;
use crate::algorithms::linearize::{linearize, step_derivatives, StepMethod};
use crate::algorithms::minverse::mass_matrix_inverse;
use crate::algorithms::rnea::parse_wrench;
use crate::algorithms::rnea_derivatives::rnea_derivatives;
use crate::algorithms::rnea_derivatives::rnea_derivatives_lanes;
use crate::error::{check_vector, Result};
use crate::lanes;
use crate::model::Robot;
use nalgebra::DMatrix;

/// Writes a column-major matrix row-major into `out`.
#[inline]
fn write_row_major(m: &DMatrix<f64>, out: &mut [f64]) {
    let (r, c) = m.shape();
    for i in 0..r {
        for j in 0..c {
            out[i * c + j] = m[(i, j)];
        }
    }
}

fn check_three(
    robot: &Robot,
    names: [&str; 3],
    x: [&[f64]; 3],
    out: &[f64],
    per: usize,
) -> Result<usize> {
    crate::threads::check()?;
    let n = robot.n();
    let rows = batch_rows(names[0], x[0], n, None)?;
    batch_rows(names[1], x[1], n, Some(rows))?;
    batch_rows(names[2], x[2], n, Some(rows))?;
    batch_rows("out", out, per, Some(rows))?;
    Ok(rows)
}

/// ∂τ/∂q and ∂τ/∂q̇ ([`rnea_derivatives`]) for every row of the row-major N×n arrays `q`,
/// `qd`, `qdd`. `f_tip` is the tool wrench [f; m] of [`Robot::inverse_dynamics`]: 6 values
/// for every row, or N rows of 6; `friction` adds the torque that overcomes joint
/// friction. `out` holds N rows of 2n² values: ∂τ/∂q then ∂τ/∂q̇, each n×n row-major.
///
/// ```
/// use robodyn::{batch, models};
/// let arm = models::puma560();
/// let n = arm.n();
/// let q: Vec<f64> = (0..3 * n).map(|k| (k as f64 * 0.37).sin()).collect();
/// let (qd, qdd) = (vec![0.1; 3 * n], vec![0.2; 3 * n]);
/// let mut out = vec![0.0; 3 * 2 * n * n];
/// batch::inverse_dynamics_derivatives_batch(&arm, &q, &qd, &qdd, None, false, &mut out).unwrap();
/// let (dq, _) = arm.inverse_dynamics_derivatives(&q[n..2 * n], &qd[..n], &qdd[..n], None, false).unwrap();
/// assert!((out[2 * n * n + 1] - dq[(0, 1)]).abs() < 1e-12);
/// ```
pub fn inverse_dynamics_derivatives_batch(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    f_tip: Option<&[f64]>,
    friction: bool,
    out: &mut [f64],
) -> Result<()> {
    if robot.coupled().is_some() {
        return Err(crate::model::mimic::unsupported());
    }
    let n = robot.n();
    let per = 2 * n * n;
    let rows = check_three(robot, ["q", "qd", "qdd"], [q, qd, qdd], out, per)?;
    let shared = match f_tip {
        Some(w) if w.len() == 6 => parse_wrench("f_tip", Some(w))?,
        Some(w) => {
            batch_rows("f_tip", w, 6, Some(rows))?;
            None
        }
        None => None,
    };
    if f_tip.is_none() {
        inverse_dynamics_derivatives_rows(robot, q, qd, qdd, friction, out).map_err(row_error)?;
        let inputs = [("q", q), ("qd", qd), ("qdd", qdd)];
        return check_outputs("inverse_dynamics_derivatives_batch", out, per, &inputs, n);
    }
    run_rows(robot, rows, per, out, &|ws, k, o| {
        let wrench = match (shared, f_tip) {
            (Some(w), _) => Some(w),
            (None, Some(all)) => parse_wrench("f_tip", Some(row(all, 6, k)))?,
            (None, None) => None,
        };
        let (a, b) = rnea_derivatives(
            robot,
            ws,
            row(q, n, k),
            row(qd, n, k),
            row(qdd, n, k),
            wrench.as_ref(),
            friction,
        )?;
        let (oa, ob) = o.split_at_mut(n * n);
        write_row_major(a, oa);
        write_row_major(b, ob);
        Ok(())
    })
    .map_err(row_error)?;
    let inputs = [("q", q), ("qd", qd), ("qdd", qdd)];
    check_outputs("inverse_dynamics_derivatives_batch", out, per, &inputs, n)
}

/// ∂τ/∂q and ∂τ/∂q̇ ([`rnea_derivatives`], no tool wrench) for the rows of the row-major
/// arrays `q`, `qd`, `qdd` (rows of n) into `out` (as many rows of 2n²: ∂τ/∂q then ∂τ/∂q̇,
/// each n×n row-major), four states per kernel call (SIMD across states) and in parallel;
/// the outputs are not checked for finiteness. An error names the failing row, counted
/// from 0 in these arrays. The batch loop of [`inverse_dynamics_derivatives_batch`] and of
/// the Python bindings.
///
/// ```
/// use robodyn::{batch, models};
/// let arm = models::panda();
/// let (n, rows) = (arm.n(), 5);
/// let q: Vec<f64> = (0..rows * n).map(|k| (k as f64 * 0.37).sin()).collect();
/// let (qd, qdd) = (vec![0.1; rows * n], vec![0.2; rows * n]);
/// let mut out = vec![0.0; rows * 2 * n * n];
/// batch::inverse_dynamics_derivatives_rows(&arm, &q, &qd, &qdd, false, &mut out).unwrap();
/// // Row 2 (computed with rows 0, 1 and 3, four states at once) is the one-state result.
/// let (dq, dqd) = arm.inverse_dynamics_derivatives(&q[2 * n..3 * n], &qd[..n], &qdd[..n], None, false)
///     .unwrap();
/// let row = &out[2 * 2 * n * n..3 * 2 * n * n];
/// assert!((row[1] - dq[(0, 1)]).abs() < 1e-12 && (row[n * n + n] - dqd[(1, 0)]).abs() < 1e-12);
/// ```
pub fn inverse_dynamics_derivatives_rows(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    friction: bool,
    out: &mut [f64],
) -> std::result::Result<(), RowError> {
    let n = robot.n();
    let per = 2 * n * n;
    let rows = out.len().checked_div(per).unwrap_or(0);
    for (name, x) in [("q", q), ("qd", qd), ("qdd", qdd)] {
        batch_rows(name, x, n, Some(rows)).map_err(|e| (0, e))?;
    }
    run_in_lanes(
        robot,
        rows,
        per,
        out,
        &|ws, k, o| {
            let (a, b) = rnea_derivatives(
                robot,
                ws,
                row(q, n, k),
                row(qd, n, k),
                row(qdd, n, k),
                None,
                friction,
            )?;
            let (oa, ob) = o.split_at_mut(n * n);
            write_row_major(a, oa);
            write_row_major(b, ob);
            Ok(())
        },
        &|lw, ws, k, o| {
            let (q4, qd4, qdd4) = (
                four_rows(|k| row(q, n, k), k),
                four_rows(|k| row(qd, n, k), k),
                four_rows(|k| row(qdd, n, k), k),
            );
            for (name, x) in [("q", &q4), ("qd", &qd4), ("qdd", &qdd4)] {
                for (j, r) in x.iter().enumerate() {
                    check_vector(name, r, n).map_err(|e| (k + j, e))?;
                }
            }
            lanes::load(q4, &mut lw.q);
            lanes::load(qd4, &mut lw.qd);
            lanes::load(qdd4, &mut lw.qdd);
            let dl = &mut ws.derivatives.lanes;
            rnea_derivatives_lanes(robot, lw, dl, friction);
            for (j, o) in o.chunks_mut(per).enumerate() {
                let (oa, ob) = o.split_at_mut(n * n);
                for r in 0..n {
                    for c in 0..n {
                        oa[r * n + c] = dl.dq[r + n * c].0[j];
                        ob[r * n + c] = dl.dqd[r + n * c].0[j];
                    }
                }
            }
            Ok(())
        },
    )
}

/// ∂q̈/∂q, ∂q̈/∂q̇ and ∂q̈/∂τ = H⁻¹ ([`crate::algorithms::aba_derivatives::aba_derivatives`])
/// for every row of the row-major N×n arrays `q`, `qd`, `tau`. `out` holds N rows of 3n²
/// values, the three n×n matrices in that order, row-major.
pub fn forward_dynamics_derivatives_batch(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    friction: bool,
    out: &mut [f64],
) -> Result<()> {
    if robot.coupled().is_some() {
        return Err(crate::model::mimic::unsupported());
    }
    let n = robot.n();
    let per = 3 * n * n;
    let rows = check_three(robot, ["q", "qd", "tau"], [q, qd, tau], out, per)?;
    run_rows(robot, rows, per, out, &|ws, k, o| {
        let (qk, qdk, tk) = (row(q, n, k), row(qd, n, k), row(tau, n, k));
        check_vector("q", qk, n)?;
        check_vector("qd", qdk, n)?;
        check_vector("tau", tk, n)?;
        aba_derivatives_unchecked(robot, ws, qk, qdk, tk, friction)?;
        let d = &ws.derivatives;
        let (oa, rest) = o.split_at_mut(n * n);
        let (ob, oc) = rest.split_at_mut(n * n);
        write_row_major(&d.dqdd_dq, oa);
        write_row_major(&d.dqdd_dqd, ob);
        oc.copy_from_slice(d.minv.as_slice());
        Ok(())
    })
    .map_err(row_error)?;
    let inputs = [("q", q), ("qd", qd), ("tau", tau)];
    check_outputs("forward_dynamics_derivatives_batch", out, per, &inputs, n)
}

/// H(q)⁻¹ ([`mass_matrix_inverse`]) for every row of the row-major N×n array `q`, into
/// `out` (N×n×n).
pub fn mass_matrix_inverse_batch(robot: &Robot, q: &[f64], out: &mut [f64]) -> Result<()> {
    if robot.coupled().is_some() {
        return Err(crate::model::mimic::unsupported());
    }
    crate::threads::check()?;
    let n = robot.n();
    let rows = batch_rows("q", q, n, None)?;
    batch_rows("out", out, n * n, Some(rows))?;
    run_rows(robot, rows, n * n, out, &|ws, k, o| {
        // Symmetric: column-major storage is the row-major layout.
        o.copy_from_slice(mass_matrix_inverse(robot, ws, row(q, n, k))?.as_slice());
        Ok(())
    })
    .map_err(row_error)?;
    check_outputs("mass_matrix_inverse_batch", out, n * n, &[("q", q)], n)
}

/// (A, B) of ẋ = f(x, τ) ([`linearize`]) for every row of the row-major N×n arrays, or
/// with `step = Some((dt, method))` the Jacobians of one integration step
/// ([`step_derivatives`]); `friction` includes the joints' friction. `out` holds N rows of 6n² values: A (2n×2n) then B (2n×n),
/// row-major.
pub fn linearize_batch(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    step: Option<(f64, StepMethod)>,
    friction: bool,
    out: &mut [f64],
) -> Result<()> {
    if robot.coupled().is_some() {
        return Err(crate::model::mimic::unsupported());
    }
    let n = robot.n();
    let per = 6 * n * n;
    let rows = check_three(robot, ["q", "qd", "tau"], [q, qd, tau], out, per)?;
    if let Some((dt, _)) = step {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(crate::Error::invalid("dt", "a positive finite step", dt));
        }
    }
    run_rows(robot, rows, per, out, &|ws, k, o| {
        let (qk, qdk, tk) = (row(q, n, k), row(qd, n, k), row(tau, n, k));
        let (a, b) = match step {
            None => linearize(robot, ws, qk, qdk, tk, friction)?,
            Some((dt, m)) => step_derivatives(robot, ws, qk, qdk, tk, dt, m, friction)?,
        };
        let (oa, ob) = o.split_at_mut(4 * n * n);
        write_row_major(a, oa);
        write_row_major(b, ob);
        Ok(())
    })
    .map_err(row_error)?;
    let inputs = [("q", q), ("qd", qd), ("tau", tau)];
    check_outputs("linearize_batch", out, per, &inputs, n)
}
