//! Batches of states for a floating robot: N rows of q (nq each) and of v, v̇ or τ (nv
//! each), row-major, in parallel over rows with one workspace per worker
//! ([`crate::batch::run_rows`]; below 64 rows on the calling thread).

use super::FloatingRobot;
use crate::batch::{run_rows, RowError};
use crate::error::{Error, Result};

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
    /// Runs `f(ws, k, out_row)` over the rows of the inputs `(name, data, width)`, the
    /// first being q; `out` holds `per` values per row.
    fn batch<F>(
        &self,
        inputs: &[(&str, &[f64], usize)],
        per: usize,
        out: &mut [f64],
        f: &F,
    ) -> Result<()>
    where
        F: Fn(&mut crate::Workspace, usize, &mut [f64]) -> Result<()> + Sync,
    {
        let rows = rows_of(inputs[0].0, inputs[0].1, inputs[0].2, None)?;
        for (name, x, w) in &inputs[1..] {
            rows_of(name, x, *w, Some(rows))?;
        }
        rows_of("out", out, per, Some(rows))?;
        run_rows(&self.tree, rows, per, out, f).map_err(row_error)
    }

    /// τ for N states (`out`: N × nv).
    pub fn inverse_dynamics_batch(
        &self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        let (nq, nv) = (self.nq(), self.nv());
        self.batch(
            &[("q", q, nq), ("v", v, nv), ("a", a, nv)],
            nv,
            out,
            &|ws, k, o| {
                self.rnea_into(
                    ws,
                    &q[k * nq..][..nq],
                    &v[k * nv..][..nv],
                    &a[k * nv..][..nv],
                    o,
                )
            },
        )
    }

    /// H for N states (`out`: N × nv × nv).
    pub fn mass_matrix_batch(&self, q: &[f64], out: &mut [f64]) -> Result<()> {
        let (nq, nv) = (self.nq(), self.nv());
        self.batch(&[("q", q, nq)], nv * nv, out, &|ws, k, o| {
            self.crba_into(ws, &q[k * nq..][..nq], o)
        })
    }

    /// v̇ by ABA for N states (`out`: N × nv).
    pub fn forward_dynamics_batch(
        &self,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        let (nq, nv) = (self.nq(), self.nv());
        self.batch(
            &[("q", q, nq), ("v", v, nv), ("tau", tau, nv)],
            nv,
            out,
            &|ws, k, o| {
                self.aba_into(
                    ws,
                    &q[k * nq..][..nq],
                    &v[k * nv..][..nv],
                    &tau[k * nv..][..nv],
                    o,
                )
            },
        )
    }

    /// G for N states (`out`: N × nv).
    pub fn gravity_batch(&self, q: &[f64], out: &mut [f64]) -> Result<()> {
        let (nq, nv) = (self.nq(), self.nv());
        self.batch(&[("q", q, nq)], nv, out, &|ws, k, o| {
            self.gravity_into(ws, &q[k * nq..][..nq], o)
        })
    }

    /// The centre of mass for N states (`out`: N × 3).
    pub fn center_of_mass_batch(&self, q: &[f64], out: &mut [f64]) -> Result<()> {
        let nq = self.nq();
        self.batch(&[("q", q, nq)], 3, out, &|ws, k, o| {
            o.copy_from_slice(self.center_of_mass(ws, &q[k * nq..][..nq])?.as_slice());
            Ok(())
        })
    }

    /// J_c for N states (`out`: N × 3 × nv).
    pub fn com_jacobian_batch(&self, q: &[f64], out: &mut [f64]) -> Result<()> {
        let (nq, nv) = (self.nq(), self.nv());
        self.batch(&[("q", q, nq)], 3 * nv, out, &|ws, k, o| {
            self.com_jacobian_into(ws, &q[k * nq..][..nq], o)
        })
    }

    /// A_g for N states (`out`: N × 6 × nv).
    pub fn centroidal_map_batch(&self, q: &[f64], out: &mut [f64]) -> Result<()> {
        let (nq, nv) = (self.nq(), self.nv());
        self.batch(&[("q", q, nq)], 6 * nv, out, &|ws, k, o| {
            self.centroidal_map_into(ws, &q[k * nq..][..nq], o)
                .map(|_| ())
        })
    }

    /// (∂τ/∂q, ∂τ/∂v) for N states (`out`: N × 2 × nv × nv, each matrix row-major).
    pub fn inverse_dynamics_derivatives_batch(
        &self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        let (nq, nv) = (self.nq(), self.nv());
        self.batch(
            &[("q", q, nq), ("v", v, nv), ("a", a, nv)],
            2 * nv * nv,
            out,
            &|ws, k, o| {
                let (dq, dv) = o.split_at_mut(nv * nv);
                let (q, v, a) = (&q[k * nq..][..nq], &v[k * nv..][..nv], &a[k * nv..][..nv]);
                self.rnea_derivatives_into(ws, q, v, a, dq, dv)
            },
        )
    }

    /// (∂v̇/∂q, ∂v̇/∂v, H⁻¹) for N states (`out`: N × 3 × nv × nv, each row-major).
    pub fn forward_dynamics_derivatives_batch(
        &self,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        let (nq, nv) = (self.nq(), self.nv());
        self.batch(
            &[("q", q, nq), ("v", v, nv), ("tau", tau, nv)],
            3 * nv * nv,
            out,
            &|ws, k, o| {
                let (dq, rest) = o.split_at_mut(nv * nv);
                let (dv, minv) = rest.split_at_mut(nv * nv);
                let (q, v, t) = (&q[k * nq..][..nq], &v[k * nv..][..nv], &tau[k * nv..][..nv]);
                self.aba_derivatives_into(ws, q, v, t, dq, dv, minv)
            },
        )
    }
}
