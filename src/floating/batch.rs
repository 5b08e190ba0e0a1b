//! Batches of states for a floating robot: N rows of q (nq each) and of v, v̇ or τ (nv
//! each), row-major, four states per kernel call (SIMD across states) in parallel over
//! groups of rows with one workspace per worker (`run_in_lanes`; small
//! batches on the calling thread).

use super::free_joint::{self, NQ, NV};
use super::{FloatingRobot, ROOT_JOINT};
use crate::batch::{check_rows, four_rows, row, run_in_lanes, split_rows};
use crate::batch::{RowArrays, RowError};
use crate::error::{all_finite, Error, Result};
use crate::lanes::{self, LaneWorkspace};
use crate::scalar::F64x4;

/// The number of rows of `x` (`width` values each) and a check that it is `rows`.
fn rows_of(argument: &str, x: &[f64], width: usize, rows: Option<usize>) -> Result<usize> {
    let got = if width == 0 { 0 } else { x.len() / width };
    if x.len() != got * width || rows.is_some_and(|r| r != got) {
        let expected = match rows {
            Some(r) => format!("{} values ({r} rows of {width})", r * width),
            None => format!("rows of {width} values"),
        };
        return Err(Error::shape(
            argument,
            expected,
            format!("{} values", x.len()),
        ));
    }
    Ok(got)
}

fn row_error((k, e): RowError) -> Error {
    Error::invalid("batch", format!("row {k} to succeed"), e.to_string())
}

impl FloatingRobot {
    /// Runs a batch four states at a time: `one(ws, k, out_row)` on single rows, `four(lw, ws,
    /// base, out)` on rows k..k + 4 of the inputs (q, then those of nv values), read into
    /// `lw` (the tree's coordinates) and `base` (the free joint's, lanes of q's seven, then
    /// six per further input), with their outputs into `out` (`per` lanes; false: a state the
    /// lanes could not take).
    /// An error names its row, counted from 0 in these arrays.
    fn lanes_rows<F1, F4>(
        &self,
        output: &str,
        inputs: &[(&str, &[f64])],
        per: usize,
        out: &mut [f64],
        one: &F1,
        four: &F4,
    ) -> std::result::Result<(), RowError>
    where
        F1: Fn(&mut crate::Workspace, usize, &mut [f64]) -> Result<()> + Sync,
        F4: Fn(&mut LaneWorkspace, &mut crate::Workspace, [&[F64x4]; 3], &mut [F64x4]) -> bool
            + Sync,
    {
        let (nq, nv) = (self.nq(), self.nv());
        let widths = [nq, nv, nv];
        let widths = &widths[..inputs.len()];
        let arrays = RowArrays::with_widths(output, inputs, widths);
        let rows = arrays.rows(out, per)?;
        let clean = inputs.iter().all(|(_, x)| all_finite(x));
        let n = self.n();
        let four_states = |lw: &mut LaneWorkspace,
                           ws: &mut crate::Workspace,
                           k: usize,
                           o: &mut [f64]|
         -> std::result::Result<(), RowError> {
            let mut base = [[F64x4::ZERO; NQ]; 3];
            let tree: [&mut [F64x4]; 3] = [&mut lw.q, &mut lw.qd, &mut lw.qdd];
            for (i, (name, x)) in inputs.iter().enumerate() {
                let w = widths[i];
                let r = four_rows(|j| row(x, w, j), k);
                if !clean {
                    check_rows(name, &r, w, k)?;
                }
                if i == 0 {
                    for (j, q) in r.iter().enumerate() {
                        free_joint::check_unit(name, ROOT_JOINT, q).map_err(|e| (k + j, e))?;
                    }
                }
                let head = w - n;
                lanes::load(r.map(|x| &x[..head]), &mut base[i][..head]);
                lanes::load(r.map(|x| &x[head..]), &mut tree[i][..n]);
            }
            let mut lanes_out = std::mem::take(&mut lw.floating);
            lanes_out.resize(per, F64x4::ZERO);
            let base = [&base[0][..NQ], &base[1][..NV], &base[2][..NV]];
            let done = four(lw, ws, base, &mut lanes_out);
            if done {
                lanes::store(&lanes_out[..per], split_rows(o, per));
            }
            lw.floating = lanes_out;
            if done {
                return Ok(());
            }
            // A state the lanes could not take (a failing pivot): one by one, which
            // reports the error.
            for (j, row) in o.chunks_mut(per).enumerate() {
                one(ws, k + j, row).map_err(|e| (k + j, e))?;
            }
            Ok(())
        };
        run_in_lanes(&self.tree, &arrays, rows, per, out, one, &four_states)
    }

    /// The shape checks of [`FloatingRobot::batch`]: q first, then inputs of nv values.
    fn check_batch(&self, inputs: &[(&str, &[f64])], per: usize, out: &[f64]) -> Result<()> {
        let rows = rows_of(inputs[0].0, inputs[0].1, self.nq(), None)?;
        for (name, x) in &inputs[1..] {
            rows_of(name, x, self.nv(), Some(rows))?;
        }
        rows_of("out", out, per, Some(rows)).map(|_| ())
    }

    /// τ for N states (`out`: N × nv), four at a time.
    pub fn inverse_dynamics_batch(
        &self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        self.check_batch(&[("q", q), ("v", v), ("a", a)], self.nv(), out)?;
        self.inverse_dynamics_rows(q, v, a, out).map_err(row_error)
    }

    /// [`FloatingRobot::inverse_dynamics_batch`] with an error that names its row (the row
    /// driver of the Python bindings).
    pub fn inverse_dynamics_rows(
        &self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        out: &mut [f64],
    ) -> std::result::Result<(), RowError> {
        let (nq, nv) = (self.nq(), self.nv());
        self.lanes_rows(
            "inverse_dynamics",
            &[("q", q), ("v", v), ("a", a)],
            nv,
            out,
            &|ws, k, o| self.rnea_into(ws, row(q, nq, k), row(v, nv, k), row(a, nv, k), o),
            &|lw, _, base, out| {
                super::rnea::rnea_lanes(self, lw, base, out);
                true
            },
        )
    }

    /// H for N states (`out`: N × nv × nv), four at a time.
    pub fn mass_matrix_batch(&self, q: &[f64], out: &mut [f64]) -> Result<()> {
        let nv = self.nv();
        self.check_batch(&[("q", q)], nv * nv, out)?;
        self.mass_matrix_rows(q, out).map_err(row_error)
    }

    /// [`FloatingRobot::mass_matrix_batch`] with an error that names its row.
    pub fn mass_matrix_rows(
        &self,
        q: &[f64],
        out: &mut [f64],
    ) -> std::result::Result<(), RowError> {
        let (nq, nv) = (self.nq(), self.nv());
        self.lanes_rows(
            "mass_matrix",
            &[("q", q)],
            nv * nv,
            out,
            &|ws, k, o| self.crba_into(ws, row(q, nq, k), o),
            &|lw, _, _, out| {
                super::crba::crba_lanes(self, lw, out);
                true
            },
        )
    }

    /// v̇ by ABA for N states (`out`: N × nv), four at a time.
    pub fn forward_dynamics_batch(
        &self,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        self.check_batch(&[("q", q), ("v", v), ("tau", tau)], self.nv(), out)?;
        self.forward_dynamics_rows(q, v, tau, out)
            .map_err(row_error)
    }

    /// [`FloatingRobot::forward_dynamics_batch`] with an error that names its row.
    pub fn forward_dynamics_rows(
        &self,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        out: &mut [f64],
    ) -> std::result::Result<(), RowError> {
        let (nq, nv) = (self.nq(), self.nv());
        self.lanes_rows(
            "forward_dynamics",
            &[("q", q), ("v", v), ("tau", tau)],
            nv,
            out,
            &|ws, k, o| self.aba_into(ws, row(q, nq, k), row(v, nv, k), row(tau, nv, k), o),
            &|lw, _, base, out| super::aba::aba_lanes(self, lw, base, out),
        )
    }

    /// H⁻¹ for N states (`out`: N × nv × nv, each row-major), four at a time by the
    /// articulated-body recursion ([`super::minverse`]).
    pub fn mass_matrix_inverse_batch(&self, q: &[f64], out: &mut [f64]) -> Result<()> {
        let nv = self.nv();
        self.check_batch(&[("q", q)], nv * nv, out)?;
        self.mass_matrix_inverse_rows(q, out).map_err(row_error)
    }

    /// [`FloatingRobot::mass_matrix_inverse_batch`] with an error that names its row.
    pub fn mass_matrix_inverse_rows(
        &self,
        q: &[f64],
        out: &mut [f64],
    ) -> std::result::Result<(), RowError> {
        let (nq, nv) = (self.nq(), self.nv());
        self.lanes_rows(
            "mass_matrix_inverse",
            &[("q", q)],
            nv * nv,
            out,
            &|ws, k, o| self.minverse_into(ws, row(q, nq, k), o),
            &|lw, ws, _, out| {
                super::minverse::minverse_lanes(self, lw, &mut ws.derivatives.lanes, out)
            },
        )
    }

    /// A batch of a function of q alone (`per` values a state), four states at a time:
    /// `one(robot, ws, q, out)` on single rows, `four(robot, lw, base, out)` on the lanes
    /// (the tree's q in `lw.q`, the free joint's seven coordinates in `base`). With
    /// `of_mass` (the centre of mass and what follows from it) a massless robot runs row by
    /// row, which reports it.
    #[allow(clippy::too_many_arguments)]
    fn q_rows<F1, F4>(
        &self,
        output: &str,
        q: &[f64],
        per: usize,
        out: &mut [f64],
        one: F1,
        four: F4,
        of_mass: bool,
    ) -> std::result::Result<(), RowError>
    where
        F1: Fn(&Self, &mut crate::Workspace, &[f64], &mut [f64]) -> Result<()> + Sync,
        F4: Fn(&Self, &mut LaneWorkspace, &[F64x4], &mut [F64x4]) + Sync,
    {
        let nq = self.nq();
        let lanes = !of_mass || self.total_mass() > 0.0;
        self.lanes_rows(
            output,
            &[("q", q)],
            per,
            out,
            &|ws, k, o| one(self, ws, row(q, nq, k), o),
            &|lw, _, base, o| {
                if lanes {
                    four(self, lw, base[0], o);
                }
                lanes
            },
        )
    }

    /// G for N states (`out`: N × nv), four at a time.
    pub fn gravity_batch(&self, q: &[f64], out: &mut [f64]) -> Result<()> {
        self.check_batch(&[("q", q)], self.nv(), out)?;
        self.gravity_rows(q, out).map_err(row_error)
    }

    /// [`FloatingRobot::gravity_batch`] with an error that names its row.
    pub fn gravity_rows(&self, q: &[f64], out: &mut [f64]) -> std::result::Result<(), RowError> {
        self.q_rows(
            "gravity_torques",
            q,
            self.nv(),
            out,
            |fb, ws, q, o| fb.gravity_into(ws, q, o),
            super::rnea::gravity_lanes,
            false,
        )
    }

    /// The centre of mass for N states (`out`: N × 3), four at a time.
    pub fn center_of_mass_batch(&self, q: &[f64], out: &mut [f64]) -> Result<()> {
        self.check_batch(&[("q", q)], 3, out)?;
        self.center_of_mass_rows(q, out).map_err(row_error)
    }

    /// [`FloatingRobot::center_of_mass_batch`] with an error that names its row.
    pub fn center_of_mass_rows(
        &self,
        q: &[f64],
        out: &mut [f64],
    ) -> std::result::Result<(), RowError> {
        self.q_rows(
            "center_of_mass",
            q,
            3,
            out,
            |fb, ws, q, o| {
                o.copy_from_slice(fb.center_of_mass(ws, q)?.as_slice());
                Ok(())
            },
            super::centroidal::center_of_mass_lanes,
            true,
        )
    }

    /// J_c for N states (`out`: N × 3 × nv), four at a time.
    pub fn com_jacobian_batch(&self, q: &[f64], out: &mut [f64]) -> Result<()> {
        self.check_batch(&[("q", q)], 3 * self.nv(), out)?;
        self.com_jacobian_rows(q, out).map_err(row_error)
    }

    /// [`FloatingRobot::com_jacobian_batch`] with an error that names its row.
    pub fn com_jacobian_rows(
        &self,
        q: &[f64],
        out: &mut [f64],
    ) -> std::result::Result<(), RowError> {
        self.q_rows(
            "com_jacobian",
            q,
            3 * self.nv(),
            out,
            |fb, ws, q, o| fb.com_jacobian_into(ws, q, o),
            super::centroidal::com_jacobian_lanes,
            true,
        )
    }

    /// A_g for N states (`out`: N × 6 × nv), four at a time.
    pub fn centroidal_map_batch(&self, q: &[f64], out: &mut [f64]) -> Result<()> {
        self.check_batch(&[("q", q)], 6 * self.nv(), out)?;
        self.centroidal_map_rows(q, out).map_err(row_error)
    }

    /// [`FloatingRobot::centroidal_map_batch`] with an error that names its row.
    pub fn centroidal_map_rows(
        &self,
        q: &[f64],
        out: &mut [f64],
    ) -> std::result::Result<(), RowError> {
        self.q_rows(
            "centroidal_momentum_matrix",
            q,
            6 * self.nv(),
            out,
            |fb, ws, q, o| fb.centroidal_map_into(ws, q, o).map(|_| ()),
            super::centroidal::centroidal_map_lanes,
            true,
        )
    }

    /// (∂τ/∂q, ∂τ/∂v) for N states (`out`: N × 2 × nv × nv, each matrix row-major), four
    /// at a time.
    pub fn inverse_dynamics_derivatives_batch(
        &self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        let nv = self.nv();
        self.check_batch(&[("q", q), ("v", v), ("a", a)], 2 * nv * nv, out)?;
        self.inverse_dynamics_derivatives_rows(q, v, a, out)
            .map_err(row_error)
    }

    /// [`FloatingRobot::inverse_dynamics_derivatives_batch`] with an error that names its
    /// row.
    pub fn inverse_dynamics_derivatives_rows(
        &self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        out: &mut [f64],
    ) -> std::result::Result<(), RowError> {
        let (nq, nv) = (self.nq(), self.nv());
        self.lanes_rows(
            "inverse_dynamics_derivatives",
            &[("q", q), ("v", v), ("a", a)],
            2 * nv * nv,
            out,
            &|ws, k, o| {
                let (dq, dv) = o.split_at_mut(nv * nv);
                let (q, v, a) = (row(q, nq, k), row(v, nv, k), row(a, nv, k));
                self.rnea_derivatives_into(ws, q, v, a, dq, dv)
            },
            &|lw, ws, base, out| {
                let dl = &mut ws.derivatives.lanes;
                super::derivatives::rnea_derivatives_lanes(self, lw, dl, base, out);
                true
            },
        )
    }

    /// (∂v̇/∂q, ∂v̇/∂v, H⁻¹) for N states (`out`: N × 3 × nv × nv, each row-major), four
    /// at a time.
    pub fn forward_dynamics_derivatives_batch(
        &self,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        let nv = self.nv();
        self.check_batch(&[("q", q), ("v", v), ("tau", tau)], 3 * nv * nv, out)?;
        self.forward_dynamics_derivatives_rows(q, v, tau, out)
            .map_err(row_error)
    }

    /// [`FloatingRobot::forward_dynamics_derivatives_batch`] with an error that names its
    /// row.
    pub fn forward_dynamics_derivatives_rows(
        &self,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        out: &mut [f64],
    ) -> std::result::Result<(), RowError> {
        let (nq, nv) = (self.nq(), self.nv());
        self.lanes_rows(
            "forward_dynamics_derivatives",
            &[("q", q), ("v", v), ("tau", tau)],
            3 * nv * nv,
            out,
            &|ws, k, o| {
                let (dq, rest) = o.split_at_mut(nv * nv);
                let (dv, minv) = rest.split_at_mut(nv * nv);
                let (q, v, t) = (row(q, nq, k), row(v, nv, k), row(tau, nv, k));
                self.aba_derivatives_into(ws, q, v, t, dq, dv, minv)
            },
            &|lw, ws, base, out| {
                let dl = &mut ws.derivatives.lanes;
                super::derivatives::aba_derivatives_lanes(self, lw, dl, base, out)
            },
        )
    }
}
