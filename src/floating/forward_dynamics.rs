//! Forward dynamics of a floating robot: v̇ = H(q)⁻¹(τ − C(q, v)v − G(q)), by the
//! floating ABA, or from the floating CRBA and RNEA and a Cholesky factorisation of H
//! (Featherstone 2008, §6.1).
//! With τ₀ = 0 (an unactuated base) the base accelerates freely under the joint torques
//! and gravity.

use super::FloatingRobot;
use crate::error::{check_output, Error, Result};
use crate::workspace::Workspace;
use nalgebra::{DMatrix, DVector};

impl FloatingRobot {
    /// v̇ (nv values) into `out`, by CRBA, RNEA and Cholesky (O(n³); the floating ABA of
    /// [`FloatingRobot::aba_into`] is O(n)).
    pub fn forward_dynamics_cholesky_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        self.check_state(ws, q, &[("v", v), ("tau", tau)])?;
        let nv = self.nv();
        super::configuration::check_room(out, nv)?;
        let mut h = std::mem::take(&mut ws.floating_h);
        if h.shape() != (nv, nv) {
            h = DMatrix::zeros(nv, nv);
        }
        let mut b = std::mem::take(&mut ws.floating_b);
        if b.len() != nv {
            b = DVector::zeros(nv);
        }
        // H is symmetric: its row-major fill is its column-major one.
        self.crba_into(ws, q, h.as_mut_slice())?;
        let zeros = std::mem::take(&mut ws.zeros_nv);
        self.rnea_unchecked(ws, q, v, &zeros, &self.tree.gravity, b.as_mut_slice());
        ws.zeros_nv = zeros;
        for (x, t) in b.iter_mut().zip(tau) {
            *x = t - *x;
        }
        let Some(chol) = nalgebra::linalg::Cholesky::new(h) else {
            ws.floating_b = b;
            return Err(Error::SingularMassMatrix {
                detail: "its Cholesky factorisation failed (a body without mass or inertia?)"
                    .to_string(),
            });
        };
        chol.solve_mut(&mut b);
        out.copy_from_slice(b.as_slice());
        ws.floating_h = chol.unpack();
        ws.floating_b = b;
        check_output("forward_dynamics", out, &[("q", q), ("v", v), ("tau", tau)])
    }

    /// v̇ = FD(q, v, τ) (nv values) by the floating-base ABA, into `out`.
    pub fn forward_dynamics_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        self.aba_into(ws, q, v, tau, out)
    }

    /// v̇ = FD(q, v, τ), nv values, by the floating-base ABA.
    pub fn forward_dynamics(&self, q: &[f64], v: &[f64], tau: &[f64]) -> Result<Vec<f64>> {
        let mut ws = self.workspace();
        let mut out = vec![0.0; self.nv()];
        self.forward_dynamics_into(&mut ws, q, v, tau, &mut out)?;
        Ok(out)
    }
}
