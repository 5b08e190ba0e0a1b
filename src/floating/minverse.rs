//! H⁻¹(q) of a floating robot from the tree factorisation H = LᵀL (Featherstone 2008,
//! §6.5): H from the CRBA, L with the sparsity of the tree (the free joint's six axes a
//! chain carrying every root joint of the tree), then H⁻¹ = L⁻¹L⁻ᵀ by two sparse
//! triangular solves on the rows of the identity (`dense::ltl_inverse_rows`).

use super::configuration::check_room;
use super::FloatingRobot;
use crate::error::{check_output, Error, Result};
use crate::workspace::Workspace;
use nalgebra::DMatrix;

impl FloatingRobot {
    /// H(q) = LᵀL into `l` (nv × nv, row-major; the lower triangle holds L) with
    /// `parents` = [`FloatingRobot::velocity_parents`]; checks q and the workspace.
    pub(crate) fn factor_mass_matrix(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        l: &mut [f64],
        parents: &[usize],
    ) -> Result<()> {
        self.crba_into(ws, q, l)?;
        if crate::dense::ltl_in_place(l, self.nv(), parents) {
            Ok(())
        } else {
            Err(Error::SingularMassMatrix {
                detail: "its factorisation failed (a body without mass or inertia?)".to_string(),
            })
        }
    }

    /// H⁻¹(q), nv × nv row-major, into `out` (module docs).
    pub fn minverse_into(&self, ws: &mut Workspace, q: &[f64], out: &mut [f64]) -> Result<()> {
        let nv = self.nv();
        check_room(out, nv * nv)?;
        let mut h = std::mem::take(&mut ws.floating_h);
        if h.shape() != (nv, nv) {
            h = DMatrix::zeros(nv, nv);
        }
        let parents = self.velocity_parents();
        let factored = self.factor_mass_matrix(ws, q, h.as_mut_slice(), &parents);
        if factored.is_ok() {
            let l = h.as_slice();
            crate::dense::ltl_inverse_rows(l, nv, &parents, &self.velocity_subtree_ends, out);
        }
        ws.floating_h = h;
        factored?;
        check_output("mass_matrix_inverse", &out[..nv * nv], &[("q", q)])
    }

    /// H⁻¹(q), nv × nv; see [`FloatingRobot::minverse_into`].
    ///
    /// ```
    /// use robodyn::{models, FloatingRobot};
    /// let robot = FloatingRobot::new(models::puma560()).unwrap();
    /// let q = robot.neutral();
    /// let h = robot.mass_matrix(&q).unwrap();
    /// let hinv = robot.mass_matrix_inverse(&q).unwrap();
    /// let eye = nalgebra::DMatrix::<f64>::identity(robot.nv(), robot.nv());
    /// // The residual is relative to the conditioning of H (light wrist links on heavy ones).
    /// let cond = h.amax() * hinv.amax();
    /// assert!((&h * &hinv - eye).amax() < 1e-12 * cond);
    /// ```
    pub fn mass_matrix_inverse(&self, q: &[f64]) -> Result<DMatrix<f64>> {
        let nv = self.nv();
        let mut out = vec![0.0; nv * nv];
        self.minverse_into(&mut self.workspace(), q, &mut out)?;
        Ok(DMatrix::from_row_slice(nv, nv, &out))
    }
}
