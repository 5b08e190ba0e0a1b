//! Operational-space dynamics of a frame of a floating robot (Khatib 1987), the base free:
//! with J the frame's Jacobian (6 × nv, world axes at the frame's origin) and J̇v the
//! classical acceleration of the frame at v̇ = 0,
//!
//!   F = Λ ẍ + μ + p,   Λ = (J H⁻¹ Jᵀ)⁻¹,   μ = Λ (J H⁻¹ (b − G) − J̇v),   p = Λ J H⁻¹ G,
//!
//! b = C v + G the bias forces: the wrench F on the frame (τ = JᵀF) that gives it the
//! acceleration ẍ while the base floats. Λ is the damped inverse of
//! [`crate::algorithms::task_space_dynamics`] near singular rows.

use super::FloatingRobot;
use crate::algorithms::jacobian::JacobianFrame;
use crate::algorithms::task_space_dynamics::{check_damping, damped_inverse, TaskSpaceDynamics};
use crate::error::{check_output, Error, Result};
use crate::workspace::Workspace;
use nalgebra::{DMatrix, DVector, Matrix6, Vector6};

impl FloatingRobot {
    /// Λ, μ, p of the tool (`link = None`) or of link `link`'s origin at (q, v), for the
    /// task rows in `mask` (zero rows and columns for the others), world axes: see the
    /// module docs.
    ///
    /// ```
    /// use robodyn::{models, FloatingRobot};
    /// let puma = FloatingRobot::new(models::puma560()).unwrap();
    /// let mut ws = puma.workspace();
    /// let q = puma.random_configuration(Some(1));
    /// let v = vec![0.0; puma.nv()];
    /// let d = puma.task_space_dynamics_into(&mut ws, &q, &v, None, &[true; 6], 0.0).unwrap();
    /// // At rest and let go, the tool falls at g (F = 0 gives ẍ = g): p = −Λg, μ = 0.
    /// let g = nalgebra::Vector6::new(0.0, 0.0, -9.81, 0.0, 0.0, 0.0);
    /// assert!(d.mu.norm() < 1e-9 && (d.p + d.lambda * g).norm() < 1e-9 * d.p.norm());
    /// ```
    #[allow(clippy::too_many_arguments)]
    pub fn task_space_dynamics_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        link: Option<usize>,
        mask: &[bool; 6],
        damping: f64,
    ) -> Result<TaskSpaceDynamics> {
        self.check_state(ws, q, &[("v", v)])?;
        check_damping(damping)?;
        self.tree.target_link(link)?;
        let nv = self.nv();
        let mut h = std::mem::take(&mut ws.floating_h);
        if h.shape() != (nv, nv) {
            h = DMatrix::zeros(nv, nv);
        }
        self.crba_into(ws, q, h.as_mut_slice())?;
        let mut j = std::mem::take(&mut ws.floating_scratch);
        j.resize(6 * nv, 0.0);
        let filled = self.jacobian_into(ws, q, link, JacobianFrame::Base, &mut j);
        // X = H⁻¹Jᵀ (nv × 6), the rows outside the mask left at zero.
        let mut x = std::mem::take(&mut ws.jt_scratch);
        if x.shape() != (nv, 6) {
            x = DMatrix::zeros(nv, 6);
        }
        for r in 0..6 {
            for i in 0..nv {
                x[(i, r)] = if mask[r] { j[r * nv + i] } else { 0.0 };
            }
        }
        let chol = match filled {
            Ok(()) => nalgebra::linalg::Cholesky::new(h),
            Err(e) => {
                ws.floating_h = h;
                (ws.floating_scratch, ws.jt_scratch) = (j, x);
                return Err(e);
            }
        };
        let Some(chol) = chol else {
            (ws.floating_scratch, ws.jt_scratch) = (j, x);
            return Err(Error::SingularMassMatrix {
                detail: "its Cholesky factorisation failed (a body without mass or inertia?)"
                    .to_string(),
            });
        };
        chol.solve_mut(&mut x);
        ws.floating_h = chol.unpack();
        let mut a = Matrix6::zeros();
        for r in (0..6).filter(|&r| mask[r]) {
            for c in (0..6).filter(|&c| mask[c]) {
                a[(r, c)] = (0..nv).map(|i| j[r * nv + i] * x[(i, c)]).sum();
            }
        }
        ws.floating_scratch = j;
        let lambda = damped_inverse(&a, damping);
        // b − G and G, and J̇v (the frame's acceleration at v̇ = 0).
        let mut b = std::mem::take(&mut ws.floating_b);
        if b.len() != nv {
            b = DVector::zeros(nv);
        }
        let zeros = std::mem::take(&mut ws.zeros_nv);
        self.rnea_unchecked(ws, q, &zeros, &zeros, &self.tree.gravity, b.as_mut_slice());
        let mut jg = Vector6::zeros();
        for r in (0..6).filter(|&r| mask[r]) {
            jg[r] = x.column(r).dot(&b);
        }
        self.rnea_unchecked(ws, q, v, &zeros, &self.tree.gravity, b.as_mut_slice());
        let mut jdv = [0.0; 6];
        let accelerated = self.tool_acceleration_into(ws, q, v, &zeros, link, &mut jdv);
        ws.zeros_nv = zeros;
        let mut jc = Vector6::zeros();
        for r in (0..6).filter(|&r| mask[r]) {
            jc[r] = x.column(r).dot(&b) - jg[r] - jdv[r];
        }
        ws.jt_scratch = x;
        ws.floating_b = b;
        accelerated?;
        let d = TaskSpaceDynamics {
            lambda,
            mu: lambda * jc,
            p: lambda * jg,
            mask: *mask,
        };
        let inputs = [("q", q), ("v", v)];
        check_output("task_space_dynamics", d.lambda.as_slice(), &inputs)?;
        check_output("task_space_dynamics", d.mu.as_slice(), &inputs)?;
        check_output("task_space_dynamics", d.p.as_slice(), &inputs)?;
        Ok(d)
    }
}
