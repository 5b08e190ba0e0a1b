//! The derivative algorithms for many states: each row of the row-major N×n inputs gives
//! one row of the output, computed in parallel over groups of rows with one scratch space
//! per worker thread. The kernels run four states per call, SIMD across states, as
//! [`crate::batch`]'s kernels do (the recursions of [`crate::algorithms::rnea_derivatives`]
//! and the modules next to it, written once for any scalar), a tool wrench per lane and the
//! Runge–Kutta stages included; the rows left over after the last group of four run one
//! state per call. Matrices are written row-major.

use super::RowError;
use super::{batch_rows, check_rows, checked_batch, four_rows, row, three_rows};
use super::{run_in_lanes, RowArrays};
use crate::algorithms::aba_derivatives::{aba_derivatives_lanes, aba_derivatives_unchecked};
use crate::algorithms::linearize::rk4_stage_update_lanes;
use crate::algorithms::linearize::{linearize, step_derivatives, StepMethod};
use crate::algorithms::minverse::{mass_matrix_inverse, minverse_lanes};
use crate::algorithms::rnea::parse_wrench;
use crate::algorithms::rnea_derivatives::rnea_derivatives;
use crate::algorithms::rnea_derivatives::{rnea_derivatives_lanes, DerivativeLanes};
use crate::error::{all_finite, check_vector, Result};
use crate::lanes::{self, LaneWorkspace};
use crate::model::Robot;
use crate::scalar::{F64x4, LANES};
use crate::workspace::Workspace;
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
    let inputs = [("q", q), ("qd", qd), ("qdd", qdd)];
    checked_batch(robot, &inputs, ("out", out, per), |out| match f_tip {
        None => inverse_dynamics_derivatives_rows(robot, q, qd, qdd, friction, out),
        Some(w) => inverse_dynamics_derivatives_wrench_rows(robot, q, qd, qdd, w, friction, out),
    })
}

/// ∂τ/∂q and ∂τ/∂q̇ ([`rnea_derivatives`], no tool wrench) for the rows of the row-major
/// arrays `q`, `qd`, `qdd` (rows of n) into `out` (as many rows of 2n²: ∂τ/∂q then ∂τ/∂q̇,
/// each n×n row-major), four states per kernel call (SIMD across states) and in parallel; a
/// non-finite output row is an overflow error. An error names the failing row, counted from
/// 0 in these arrays. The batch loop of [`inverse_dynamics_derivatives_batch`] and of the
/// Python bindings.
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
    derivative_rows(robot, [q, qd, qdd], None, friction, out)
}

/// [`inverse_dynamics_derivatives_rows`] with a tool wrench [f; m] (the `f_tip` of
/// [`Robot::inverse_dynamics`], base frame): `f_tip` holds 6 values for every row, or one
/// row of 6 for each row of `q`. Four states per kernel call (SIMD across states, a wrench
/// per lane) and in parallel; a non-finite output row is an overflow error. An error names
/// the failing row.
///
/// ```
/// use robodyn::{batch, models};
/// let arm = models::stanford();
/// let (n, rows) = (arm.n(), 5);
/// let q: Vec<f64> = (0..rows * n).map(|k| (k as f64 * 0.37).sin()).collect();
/// let (qd, qdd) = (vec![0.1; rows * n], vec![0.2; rows * n]);
/// let f_tip: Vec<f64> = (0..rows * 6).map(|k| (k as f64 * 0.7).cos()).collect();
/// let mut out = vec![0.0; rows * 2 * n * n];
/// batch::inverse_dynamics_derivatives_wrench_rows(&arm, &q, &qd, &qdd, &f_tip, false, &mut out)
///     .unwrap();
/// let (dq, _) = arm
///     .inverse_dynamics_derivatives(&q[2 * n..3 * n], &qd[..n], &qdd[..n], Some(&f_tip[12..18]), false)
///     .unwrap();
/// let row = &out[2 * 2 * n * n..3 * 2 * n * n];
/// assert!((row[1] - dq[(0, 1)]).abs() < 1e-12 * dq.amax());
/// ```
pub fn inverse_dynamics_derivatives_wrench_rows(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    f_tip: &[f64],
    friction: bool,
    out: &mut [f64],
) -> std::result::Result<(), RowError> {
    derivative_rows(robot, [q, qd, qdd], Some(f_tip), friction, out)
}

/// The rows of [`inverse_dynamics_derivatives_rows`], with the tool wrenches `f_tip` (6
/// values shared by every row, or a row of 6 per row) when given.
fn derivative_rows(
    robot: &Robot,
    x: [&[f64]; 3],
    f_tip: Option<&[f64]>,
    friction: bool,
    out: &mut [f64],
) -> std::result::Result<(), RowError> {
    let [q, qd, qdd] = x;
    let n = robot.n();
    let per = 2 * n * n;
    let inputs = [("q", q), ("qd", qd), ("qdd", qdd)];
    let arrays = RowArrays::new("inverse_dynamics_derivatives", &inputs, n);
    let rows = arrays.rows(out, per)?;
    // The wrench of row k: the shared one, or row k of `f_tip`, checked.
    let shared = match f_tip {
        Some(w) if w.len() == 6 => {
            robot.target_link(None).map_err(|e| (0, e))?;
            parse_wrench("f_tip", Some(w)).map_err(|e| (0, e))?
        }
        Some(w) => {
            robot.target_link(None).map_err(|e| (0, e))?;
            batch_rows("f_tip", w, 6, Some(rows)).map_err(|e| (0, e))?;
            None
        }
        None => None,
    };
    let wrench = |k: usize| -> Result<Option<[f64; 6]>> {
        match (shared, f_tip) {
            (Some(w), _) => Ok(Some(w)),
            (None, Some(w)) => parse_wrench("f_tip", Some(row(w, 6, k))),
            (None, None) => Ok(None),
        }
    };
    let clean = all_finite(q) && all_finite(qd) && all_finite(qdd);
    run_in_lanes(
        robot,
        &arrays,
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
                wrench(k)?.as_ref(),
                friction,
            )?;
            let (oa, ob) = o.split_at_mut(n * n);
            write_row_major(a, oa);
            write_row_major(b, ob);
            Ok(())
        },
        &|lw, ws, k, o| {
            let [q4, qd4, qdd4] = three_rows([("q", q), ("qd", qd), ("qdd", qdd)], n, k, !clean)?;
            let mut w4 = None;
            if f_tip.is_some() {
                let mut w = [F64x4::ZERO; 6];
                for j in 0..LANES {
                    let wj = wrench(k + j).map_err(|e| (k + j, e))?.expect("a wrench");
                    for (x, v) in w.iter_mut().zip(wj) {
                        x.0[j] = v;
                    }
                }
                w4 = Some(w);
            }
            lanes::load(q4, &mut lw.q);
            lanes::load(qd4, &mut lw.qd);
            lanes::load(qdd4, &mut lw.qdd);
            let dl = &mut ws.derivatives.lanes;
            rnea_derivatives_lanes(robot, lw, dl, &[], w4.as_ref(), friction);
            lanes::store_transposed(&dl.dq, n, n, parts(o, per, 0, n));
            lanes::store_transposed(&dl.dqd, n, n, parts(o, per, 1, n));
            Ok(())
        },
    )
}

/// Loads rows k..k+4 of `q`, `qd`, `tau` into lanes (checking them first when `check`),
/// adds the friction torque when `friction`, and runs the four-state forward-dynamics
/// derivatives ([`aba_derivatives_lanes`]). Then `write(dl, out)` writes the four output
/// rows; if a pivot failed in some lane, `one` computes the four rows one by one instead
/// (and reports the failing row).
#[allow(clippy::too_many_arguments)]
fn forward_derivatives4<F1>(
    robot: &Robot,
    lw: &mut LaneWorkspace,
    ws: &mut Workspace,
    k: usize,
    check: bool,
    x: [&[f64]; 3],
    friction: bool,
    out: &mut [f64],
    one: &F1,
    write: impl Fn(&DerivativeLanes, &mut [f64]),
) -> std::result::Result<(), RowError>
where
    F1: Fn(&mut Workspace, usize, &mut [f64]) -> Result<()>,
{
    let n = robot.n();
    let per = out.len() / LANES;
    let [q, qd, tau] = x;
    let [q4, qd4, t4] = three_rows([("q", q), ("qd", qd), ("tau", tau)], n, k, check)?;
    lanes::load(q4, &mut lw.q);
    lanes::load(qd4, &mut lw.qd);
    lanes::load(t4, &mut lw.tau);
    if friction {
        for (joint, (t, v)) in robot.joints.iter().zip(lw.tau.iter_mut().zip(&lw.qd)) {
            for j in 0..LANES {
                t.0[j] += joint.friction.torque(v.0[j]);
            }
        }
    }
    let dl = &mut ws.derivatives.lanes;
    if aba_derivatives_lanes(robot, lw, dl, friction) {
        write(dl, out);
        return Ok(());
    }
    for (j, o) in out.chunks_mut(per).enumerate() {
        one(ws, k + j, o).map_err(|e| (k + j, e))?;
    }
    Ok(())
}

/// Part `part` (of n² values) of each of the four rows of `out` (rows of `per`).
#[inline]
fn parts(out: &mut [f64], per: usize, part: usize, n: usize) -> [&mut [f64]; LANES] {
    let mut it = out.chunks_mut(per);
    std::array::from_fn(|_| &mut it.next().expect("LANES rows")[part * n * n..(part + 1) * n * n])
}

/// ∂q̈/∂q, ∂q̈/∂q̇ and ∂q̈/∂τ = H⁻¹
/// ([`crate::algorithms::aba_derivatives::aba_derivatives`]) for the rows of the row-major
/// arrays `q`, `qd`, `tau` (rows of n) into `out` (as many rows of 3n²: the three n×n
/// matrices in that order, row-major), four states per kernel call (SIMD across states) and
/// in parallel; `friction` applies the joints' friction. A non-finite output row is an
/// overflow error. An error names the failing row, counted from 0 in these arrays. The
/// batch loop of [`forward_dynamics_derivatives_batch`] and of the Python bindings.
///
/// ```
/// use robodyn::{batch, models};
/// let arm = models::panda();
/// let (n, rows) = (arm.n(), 5);
/// let q: Vec<f64> = (0..rows * n).map(|k| (k as f64 * 0.37).sin()).collect();
/// let (qd, tau) = (vec![0.1; rows * n], vec![0.2; rows * n]);
/// let mut out = vec![0.0; rows * 3 * n * n];
/// batch::forward_dynamics_derivatives_rows(&arm, &q, &qd, &tau, false, &mut out).unwrap();
/// // Row 2 (computed with rows 0, 1 and 3, four states at once) is the one-state result.
/// let (dq, _, minv) = arm
///     .forward_dynamics_derivatives(&q[2 * n..3 * n], &qd[..n], &tau[..n], false)
///     .unwrap();
/// let row = &out[2 * 3 * n * n..3 * 3 * n * n];
/// assert!((row[1] - dq[(0, 1)]).abs() < 1e-9 * dq.amax());
/// assert!((row[2 * n * n + n] - minv[(1, 0)]).abs() < 1e-9 * minv.amax());
/// ```
pub fn forward_dynamics_derivatives_rows(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    friction: bool,
    out: &mut [f64],
) -> std::result::Result<(), RowError> {
    let n = robot.n();
    let per = 3 * n * n;
    let inputs = [("q", q), ("qd", qd), ("tau", tau)];
    let arrays = RowArrays::new("forward_dynamics_derivatives", &inputs, n);
    let rows = arrays.rows(out, per)?;
    let clean = all_finite(q) && all_finite(qd) && all_finite(tau);
    let one = |ws: &mut Workspace, k: usize, o: &mut [f64]| -> Result<()> {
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
    };
    run_in_lanes(robot, &arrays, rows, per, out, &one, &|lw, ws, k, o| {
        forward_derivatives4(
            robot,
            lw,
            ws,
            k,
            !clean,
            [q, qd, tau],
            friction,
            o,
            &one,
            |dl, o| {
                lanes::store_transposed(&dl.dqdd_dq, n, n, parts(o, per, 0, n));
                lanes::store_transposed(&dl.dqdd_dqd, n, n, parts(o, per, 1, n));
                lanes::store_transposed(&dl.minv, n, n, parts(o, per, 2, n));
            },
        )
    })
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
    checked_batch(
        robot,
        &[("q", q), ("qd", qd), ("tau", tau)],
        ("out", out, 3 * n * n),
        |out| forward_dynamics_derivatives_rows(robot, q, qd, tau, friction, out),
    )
}

/// H(q)⁻¹ ([`mass_matrix_inverse`]) for the rows of the row-major array `q` (rows of n)
/// into `out` (as many n×n matrices), four states per kernel call (SIMD across states) and
/// in parallel; a non-finite output row is an overflow error. An error names the failing
/// row. The batch loop of [`mass_matrix_inverse_batch`] and of the Python bindings.
///
/// ```
/// use robodyn::{batch, models};
/// let arm = models::stanford();
/// let (n, rows) = (arm.n(), 6);
/// let q: Vec<f64> = (0..rows * n).map(|k| (k as f64 * 0.37).sin()).collect();
/// let mut out = vec![0.0; rows * n * n];
/// batch::mass_matrix_inverse_rows(&arm, &q, &mut out).unwrap();
/// let h = arm.mass_matrix(&q[n..2 * n]).unwrap();
/// let minv = nalgebra::DMatrix::from_row_slice(n, n, &out[n * n..2 * n * n]);
/// assert!((minv * h - nalgebra::DMatrix::identity(n, n)).amax() < 1e-9);
/// ```
pub fn mass_matrix_inverse_rows(
    robot: &Robot,
    q: &[f64],
    out: &mut [f64],
) -> std::result::Result<(), RowError> {
    let n = robot.n();
    let inputs = [("q", q)];
    let arrays = RowArrays::new("mass_matrix_inverse", &inputs, n);
    let rows = arrays.rows(out, n * n)?;
    let clean = all_finite(q);
    let one = |ws: &mut Workspace, k: usize, o: &mut [f64]| -> Result<()> {
        // Symmetric: column-major storage is the row-major layout.
        o.copy_from_slice(mass_matrix_inverse(robot, ws, row(q, n, k))?.as_slice());
        Ok(())
    };
    run_in_lanes(robot, &arrays, rows, n * n, out, &one, &|lw, ws, k, o| {
        let q4 = four_rows(|k| row(q, n, k), k);
        if !clean {
            check_rows("q", &q4, n, k)?;
        }
        lanes::load(q4, &mut lw.q);
        let dl = &mut ws.derivatives.lanes;
        if minverse_lanes(robot, lw, dl) {
            lanes::store(&dl.minv[..n * n], super::split_rows(o, n * n));
            return Ok(());
        }
        for (j, o) in o.chunks_mut(n * n).enumerate() {
            one(ws, k + j, o).map_err(|e| (k + j, e))?;
        }
        Ok(())
    })
}

/// H(q)⁻¹ ([`mass_matrix_inverse`]) for every row of the row-major N×n array `q`, into
/// `out` (N×n×n).
pub fn mass_matrix_inverse_batch(robot: &Robot, q: &[f64], out: &mut [f64]) -> Result<()> {
    if robot.coupled().is_some() {
        return Err(crate::model::mimic::unsupported());
    }
    let n = robot.n();
    checked_batch(robot, &[("q", q)], ("out", out, n * n), |out| {
        mass_matrix_inverse_rows(robot, q, out)
    })
}

/// (A, B) of ẋ = f(x, τ) ([`linearize`]) for the rows of the row-major arrays `q`, `qd`,
/// `tau` (rows of n), or with `step = Some((dt, method))` the Jacobians of one integration
/// step ([`step_derivatives`]); `friction` includes the joints' friction. `out` holds as
/// many rows of 6n² values: A (2n×2n) then B (2n×n), row-major. All run four states per
/// kernel call (SIMD across states; for the Runge–Kutta step, each stage's derivatives and
/// the chain rule through the stages) and in parallel. A non-finite output row is an
/// overflow error; `dt` must be positive and finite. An error names the failing row. The
/// batch loop of [`linearize_batch`] and of the Python bindings.
///
/// ```
/// use robodyn::{batch, models};
/// use robodyn::algorithms::linearize::StepMethod;
/// let arm = models::puma560();
/// let (n, rows) = (arm.n(), 5);
/// let q: Vec<f64> = (0..rows * n).map(|k| (k as f64 * 0.37).sin()).collect();
/// let (qd, tau) = (vec![0.1; rows * n], vec![0.2; rows * n]);
/// let mut out = vec![0.0; rows * 6 * n * n];
/// let step = Some((0.01, StepMethod::SemiImplicitEuler));
/// batch::linearize_rows(&arm, &q, &qd, &tau, step, false, &mut out).unwrap();
/// let (a, _) = arm.step_derivatives(&q[n..2 * n], &qd[..n], &tau[..n], 0.01, StepMethod::SemiImplicitEuler, false)
///     .unwrap();
/// let row = &out[6 * n * n..12 * n * n];
/// assert!((row[2 * n + 1] - a[(1, 1)]).abs() < 1e-12);
/// ```
pub fn linearize_rows(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    step: Option<(f64, StepMethod)>,
    friction: bool,
    out: &mut [f64],
) -> std::result::Result<(), RowError> {
    let n = robot.n();
    let per = 6 * n * n;
    let name = match step {
        None => "linearize",
        Some(_) => "step_derivatives",
    };
    let inputs = [("q", q), ("qd", qd), ("tau", tau)];
    let arrays = RowArrays::new(name, &inputs, n);
    let rows = arrays.rows(out, per)?;
    if let Some((dt, _)) = step {
        if !(dt.is_finite() && dt > 0.0) {
            return Err((0, crate::Error::invalid("dt", "a positive finite step", dt)));
        }
    }
    let clean = all_finite(q) && all_finite(qd) && all_finite(tau);
    let one = |ws: &mut Workspace, k: usize, o: &mut [f64]| -> Result<()> {
        let (qk, qdk, tk) = (row(q, n, k), row(qd, n, k), row(tau, n, k));
        let (a, b) = match step {
            None => linearize(robot, ws, qk, qdk, tk, friction)?,
            Some((dt, m)) => step_derivatives(robot, ws, qk, qdk, tk, dt, m, friction)?,
        };
        let (oa, ob) = o.split_at_mut(4 * n * n);
        write_row_major(a, oa);
        write_row_major(b, ob);
        Ok(())
    };
    let h = match step {
        None => None,
        Some((dt, StepMethod::SemiImplicitEuler)) => Some(dt),
        Some((dt, _)) => {
            return run_in_lanes(robot, &arrays, rows, per, out, &one, &|lw, ws, k, o| {
                rk4_four(
                    robot,
                    lw,
                    ws,
                    k,
                    !clean,
                    [q, qd, tau],
                    dt,
                    friction,
                    o,
                    &one,
                )
            })
        }
    };
    run_in_lanes(robot, &arrays, rows, per, out, &one, &|lw, ws, k, o| {
        forward_derivatives4(
            robot,
            lw,
            ws,
            k,
            !clean,
            [q, qd, tau],
            friction,
            o,
            &one,
            |dl, o| {
                for (j, o) in o.chunks_mut(per).enumerate() {
                    write_state_jacobians(dl, n, j, h, o);
                }
            },
        )
    })
}

/// The Runge–Kutta step Jacobians ([`step_derivatives`]) of rows k..k+4 of `q`, `qd`,
/// `tau` (checked first when `check`) into `out` (four rows of 6n²: A then B,
/// row-major): each stage's forward-dynamics derivatives run on the four states at once
/// ([`aba_derivatives_lanes`]), and so does the chain rule through the stages. If a pivot
/// fails in some lane, `one` computes the four rows one by one instead (and reports the
/// failing row).
#[allow(clippy::too_many_arguments)]
fn rk4_four<F1>(
    robot: &Robot,
    lw: &mut LaneWorkspace,
    ws: &mut Workspace,
    k: usize,
    check: bool,
    x: [&[f64]; 3],
    h: f64,
    friction: bool,
    out: &mut [f64],
    one: &F1,
) -> std::result::Result<(), RowError>
where
    F1: Fn(&mut Workspace, usize, &mut [f64]) -> Result<()>,
{
    let n = robot.n();
    let per = out.len() / LANES;
    let [q, qd, tau] = x;
    let [q4, qd4, t4] = three_rows([("q", q), ("qd", qd), ("tau", tau)], n, k, check)?;
    let dl = &mut ws.derivatives.lanes;
    dl.ensure(n);
    let mut sc = std::mem::take(&mut dl.rk4);
    sc.ensure(n);
    lanes::load(q4, &mut sc.q);
    lanes::load(qd4, &mut sc.qd);
    lanes::load(t4, &mut sc.tau);
    let mut ok = true;
    for s in 0..4 {
        sc.stage_state_from_start(s, h);
        lw.q[..n].copy_from_slice(&sc.x[..n]);
        lw.qd[..n].copy_from_slice(&sc.x[n..2 * n]);
        lw.tau[..n].copy_from_slice(&sc.tau[..n]);
        if friction {
            for (joint, (t, v)) in robot.joints.iter().zip(lw.tau.iter_mut().zip(&lw.qd)) {
                for j in 0..LANES {
                    t.0[j] += joint.friction.torque(v.0[j]);
                }
            }
        }
        if !aba_derivatives_lanes(robot, lw, dl, friction) {
            ok = false;
            break;
        }
        let (fq, fv, minv) = (&dl.dqdd_dq, &dl.dqdd_dqd, &dl.minv);
        rk4_stage_update_lanes(&mut sc, s, h, fq, fv, minv, &lw.qdd);
    }
    if ok {
        // x' = x + h/6 Σ wₛkₛ, as the one-state form rounds it.
        let (step, w) = (h / 6.0, 2 * n);
        for (j, o) in out.chunks_mut(per).enumerate() {
            let (a, b) = o.split_at_mut(4 * n * n);
            for c in 0..w {
                for r in 0..w {
                    let id = if r == c { 1.0 } else { 0.0 };
                    a[r * w + c] = sc.sum_x[r + w * c].0[j] * step + id;
                }
            }
            for c in 0..n {
                for r in 0..w {
                    b[r * n + c] = sc.sum_u[r + w * c].0[j] * step;
                }
            }
        }
    }
    ws.derivatives.lanes.rk4 = sc;
    if ok {
        return Ok(());
    }
    for (j, o) in out.chunks_mut(per).enumerate() {
        one(ws, k + j, o).map_err(|e| (k + j, e))?;
    }
    Ok(())
}

/// Lane `j`'s (A, B), row-major into `out` (2n×2n then 2n×n), from its forward-dynamics
/// derivatives F_q, F_v and H⁻¹: the continuous-time Jacobians (`h = None`) or those of
/// one semi-implicit Euler step of length h ([`crate::algorithms::linearize`]).
fn write_state_jacobians(
    dl: &DerivativeLanes,
    n: usize,
    j: usize,
    h: Option<f64>,
    out: &mut [f64],
) {
    let (a, b) = out.split_at_mut(4 * n * n);
    let w = 2 * n;
    for r in 0..n {
        for c in 0..n {
            let at = r + n * c;
            let (fq, fv, m) = (dl.dqdd_dq[at].0[j], dl.dqdd_dqd[at].0[j], dl.minv[at].0[j]);
            let id = if r == c { 1.0 } else { 0.0 };
            match h {
                None => {
                    a[r * w + c] = 0.0;
                    a[r * w + n + c] = id;
                    a[(n + r) * w + c] = fq;
                    a[(n + r) * w + n + c] = fv;
                    b[r * n + c] = 0.0;
                    b[(n + r) * n + c] = m;
                }
                Some(h) => {
                    let (vq, vv) = (h * fq, id + h * fv);
                    a[(n + r) * w + c] = vq;
                    a[(n + r) * w + n + c] = vv;
                    a[r * w + c] = id + h * vq;
                    a[r * w + n + c] = h * vv;
                    b[(n + r) * n + c] = h * m;
                    b[r * n + c] = h * h * m;
                }
            }
        }
    }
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
    if let Some((dt, _)) = step {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(crate::Error::invalid("dt", "a positive finite step", dt));
        }
    }
    checked_batch(
        robot,
        &[("q", q), ("qd", qd), ("tau", tau)],
        ("out", out, 6 * robot.n() * robot.n()),
        |out| linearize_rows(robot, q, qd, tau, step, friction, out),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models;

    #[test]
    fn the_four_state_kernels_run_on_lanes_and_match_one_state() {
        let robot = models::panda();
        let n = robot.n();
        let rows: Vec<Vec<f64>> = (0..LANES)
            .map(|j| {
                (0..n)
                    .map(|i| ((i * 7 + j * 3) as f64 * 0.41).sin())
                    .collect()
            })
            .collect();
        let four = [&rows[0][..], &rows[1][..], &rows[2][..], &rows[3][..]];
        let mut lw = LaneWorkspace::new(&robot);
        let mut dl = DerivativeLanes::default();
        lanes::load(four, &mut lw.q);
        lanes::load(four, &mut lw.qd);
        lanes::load(four, &mut lw.tau);
        assert!(aba_derivatives_lanes(&robot, &mut lw, &mut dl, false));
        let fq: Vec<_> = dl.dqdd_dq.clone();
        assert!(minverse_lanes(&robot, &mut lw, &mut dl));
        for (j, x) in four.iter().enumerate() {
            let (a, _, c) = robot.forward_dynamics_derivatives(x, x, x, false).unwrap();
            for r in 0..n {
                for k in 0..n {
                    assert!((fq[r + n * k].0[j] - a[(r, k)]).abs() < 1e-10 * a.amax());
                    assert!((dl.minv[r + n * k].0[j] - c[(r, k)]).abs() < 1e-12 * c.amax());
                }
            }
        }
    }
}

/// ∂H/∂q ([`crate::algorithms::mass_matrix_derivatives`]) for the rows of the row-major
/// array `q` (rows of n) into `out` (n³ values a row, entry (i, k, j) = ∂Hᵢₖ/∂qⱼ), in
/// parallel over rows.
///
/// ```
/// use robodyn::{batch, models};
/// let arm = models::puma560();
/// let n = arm.n();
/// let q: Vec<f64> = (0..3 * n).map(|i| (i as f64 * 0.3).sin()).collect();
/// let mut out = vec![0.0; 3 * n * n * n];
/// batch::mass_matrix_derivatives_rows(&arm, &q, &mut out).unwrap();
/// assert_eq!(&out[n * n * n..2 * n * n * n], &arm.mass_matrix_derivatives(&q[n..2 * n]).unwrap()[..]);
/// ```
pub fn mass_matrix_derivatives_rows(
    robot: &Robot,
    q: &[f64],
    out: &mut [f64],
) -> std::result::Result<(), RowError> {
    let n = robot.n();
    let inputs = [("q", q)];
    let arrays = RowArrays::new("mass_matrix_derivatives", &inputs, n);
    let rows = arrays.rows(out, n * n * n)?;
    super::run_rows(robot, rows, n * n * n, out, &|ws, k, o| {
        crate::algorithms::mass_matrix_derivatives::mass_matrix_derivatives_into(
            robot,
            ws,
            row(q, n, k),
            o,
        )
    })
}
