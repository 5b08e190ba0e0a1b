//! H⁻¹(q) of a floating robot directly, by the articulated-body recursion of the
//! fixed-base H⁻¹ ([`crate::algorithms::minverse`]; Carpentier 2018, Pinocchio's
//! `computeMinverse` on a free-flyer) with the floating base as the root of the
//! articulated body (Featherstone 2008, §9.3), without forming or factorising H.
//!
//! The tree's backward pass runs as on a fixed base, except that its root joints hand
//! their articulated inertias and their rows pᵢₖ to the root body as to a parent. That
//! leaves on the root body the articulated inertia of the whole robot I^A₀ (its own
//! inertia included) and, for each tree joint k, the force p₀ₖ it needs to carry the unit
//! torque at k. The free joint's motion subspace is the identity in the body frame, so its
//! "pivot" is I^A₀ itself, a 6 × 6 symmetric positive definite solve:
//!
//!   (H⁻¹)₀₀ = (I^A₀)⁻¹,  a₀ₖ = (H⁻¹)₀ₖ = −(I^A₀)⁻¹ p₀ₖ,
//!
//! a₀ₖ being the base's acceleration under the unit torque k. The forward pass then starts
//! the root joints from a₀ₖ instead of rest, which fills the tree's rows of H⁻¹ in full
//! (a floating base couples every pair of joints). Everything is in the root body's frame,
//! so H⁻¹ does not depend on the base's pose. O(nv²), against O(nv·d²) + O(nv²·d) for
//! factorising H = LᵀL and inverting it by the tree's sparsity (depth d). The recursion is
//! written once for any scalar; the batch runs it on four states at once.

use super::aba::{factor_spd6, matrix6_of, solve_factored6};
use super::configuration::check_room;
use super::free_joint::{NQ, NV};
use super::FloatingRobot;
use crate::algorithms::minverse::{
    minverse_backward_of, minverse_forward_of, minverse_start_of, singular,
};
use crate::algorithms::rnea_derivatives::{DerivativeLanes, Derivatives};
use crate::dispatch::{dispatched, view};
use crate::error::{check_output, Error, Result};
use crate::lanes::LaneWorkspace;
use crate::scalar::{F64x4, Real};
use crate::spatial::{ArticulatedInertia, ArticulatedInertiaT, ForceT, MotionT, PoseT};
use crate::workspace::Workspace;
use nalgebra::{DMatrix, Vector3};

/// The velocity coordinate of the free joint's [v; ω] that motion coordinate r of
/// (ω, v) is, and back (the map is its own inverse).
#[inline(always)]
const fn swap_halves(r: usize) -> usize {
    if r < 3 {
        r + 3
    } else {
        r - 3
    }
}

/// H⁻¹ of a floating robot for any scalar (module docs): the tree's joint poses from its
/// coordinates `q` (n values), the recursion, the root body's block, into `out` (nv × nv,
/// row-major). On a failing pivot, the tree joint and its Dᵢ, or (n, ·) for the root body.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn floating_minverse_of<T: Real>(
    robot: &FloatingRobot,
    q: &[T],
    o_m_i: &mut [PoseT<T>],
    sin_q: &mut [T],
    cos_q: &mut [T],
    s: &mut [MotionT<T>],
    ia: &mut [ArticulatedInertiaT<T>],
    u: &mut [ForceT<T>],
    d_inv: &mut [T],
    pf: &mut [ForceT<T>],
    acc: &mut [MotionT<T>],
    minv: &mut [T],
    out: &mut [T],
) -> std::result::Result<(), (usize, f64)> {
    let tree = &robot.tree;
    let n = tree.n();
    let nv = n + NV;
    minverse_start_of(tree, q, o_m_i, sin_q, cos_q, s, ia);
    ia[n] = ArticulatedInertia::lift_from(&robot.base_inertia);
    minverse_backward_of(tree, s, ia, u, d_inv, pf, minv, Some(n))?;
    // The root body's pivot I^A₀ (module docs).
    let mut m = matrix6_of(&ia[n]);
    let d = factor_spd6(&mut m).map_err(|x| (n, x.lane(0)))?;
    let out = &mut out[..nv * nv];
    // Row 0 of pf and acc is the root body's (`minverse_backward_of`).
    for (k, (p, a)) in pf[..n].iter().zip(&mut acc[..n]).enumerate() {
        let mut x = [p.ang.x, p.ang.y, p.ang.z, p.lin.x, p.lin.y, p.lin.z].map(|x| -x);
        solve_factored6(&m, &d, &mut x);
        *a = MotionT::new(
            Vector3::new(x[0], x[1], x[2]),
            Vector3::new(x[3], x[4], x[5]),
        );
        for (r, &xr) in x.iter().enumerate() {
            let row = swap_halves(r);
            out[row * nv + NV + k] = xr;
            out[(NV + k) * nv + row] = xr;
        }
    }
    for c in 0..6 {
        let mut x = [T::ZERO; 6];
        x[c] = T::ONE;
        solve_factored6(&m, &d, &mut x);
        let col = swap_halves(c);
        for (r, &xr) in x.iter().enumerate() {
            out[swap_halves(r) * nv + col] = xr;
        }
    }
    minverse_forward_of(tree, s, u, d_inv, acc, minv, Some(n));
    // The tree's block, symmetric: row i is minv's column i, contiguous.
    for (i, row) in out[NV * nv..].chunks_exact_mut(nv).enumerate() {
        row[NV..].copy_from_slice(&minv[i * n..(i + 1) * n]);
    }
    Ok(())
}

dispatched! {
    /// [`floating_minverse_of`] on one state (the tree's coordinates `q`) into `out`, with
    /// the scratch of `ws.derivatives`.
    fn minverse_passes(robot: &FloatingRobot, ws: &mut Workspace, q: &[f64], out: &mut [f64]) -> std::result::Result<(), (usize, f64)> {
        let n = robot.tree.n();
        let Workspace { o_m_i, sin_q, cos_q, derivatives: d, .. } = ws;
        d.ensure(n);
        let Derivatives { s, ia, u, d_inv, pf, acc, minv, .. } = d;
        let minv = minv.as_mut_slice();
        view!(q, o_m_i, sin_q, cos_q, s, ia, u, d_inv, pf, acc, minv, out);
        floating_minverse_of(robot, q, o_m_i, sin_q, cos_q, s, ia, u, d_inv, pf, acc, minv, out)
    }
}

dispatched! {
    /// H⁻¹ of the four states whose tree coordinates are in `lw.q` into `out` (nv × nv
    /// lanes, row-major). False if a pivot fails in some lane (the caller then runs those
    /// states one by one to report the error).
    pub(crate) fn minverse_lanes(robot: &FloatingRobot, lw: &mut LaneWorkspace, dl: &mut DerivativeLanes, out: &mut [F64x4]) -> bool {
        let n = robot.tree.n();
        dl.ensure(n);
        let LaneWorkspace { q, sin_q, cos_q, o_m_i, .. } = lw;
        let DerivativeLanes { s, ia, u, d_inv, pf, acc, minv, .. } = dl;
        view!(q, o_m_i, sin_q, cos_q, s, ia, u, d_inv, pf, acc, minv, out);
        floating_minverse_of(robot, q, o_m_i, sin_q, cos_q, s, ia, u, d_inv, pf, acc, minv, out)
            .is_ok()
    }
}

impl FloatingRobot {
    /// H⁻¹(q), nv × nv row-major, into `out` (module docs). An error if H(q) is singular
    /// (a joint that moves no mass and has no motor inertia, a base without mass).
    pub fn minverse_into(&self, ws: &mut Workspace, q: &[f64], out: &mut [f64]) -> Result<()> {
        let nv = self.nv();
        check_room(out, nv * nv)?;
        self.check_state(ws, q, &[])?;
        self.minverse_unchecked(ws, q, out)?;
        check_output("mass_matrix_inverse", &out[..nv * nv], &[("q", q)])
    }

    /// [`FloatingRobot::minverse_into`] without the checks of its inputs and output.
    pub(crate) fn minverse_unchecked(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        minverse_passes(self, ws, &q[NQ..], out).map_err(|(i, d)| {
            if i < self.tree.n() {
                singular(&self.tree.joints[i], d)
            } else {
                Error::SingularMassMatrix {
                    detail: "the articulated inertia of the whole robot on its base is not positive definite (a base without mass?)".to_string(),
                }
            }
        })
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
