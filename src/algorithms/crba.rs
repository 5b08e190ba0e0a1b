//! The joint-space inertia matrix H(q) by the composite-rigid-body algorithm
//! (Featherstone 2008, §6.2; Walker–Orin 1982).
//!
//! Backward pass: I^c_λ += I^cᵢ (all in the base frame); then Hᵢᵢ = Sᵢᵀ I^cᵢ Sᵢ + G²ᵢJmᵢ and,
//! with F = I^cᵢ Sᵢ, Hᵢⱼ = Hⱼᵢ = Sⱼᵀ F for every ancestor j of i (Sⱼ the base-frame joint
//! axes). H is returned full and symmetric.

use super::check_workspace;
use super::forward_kinematics::joint_poses_then;
use crate::dispatch::dispatched;
use crate::error::check_output;
use crate::error::{check_vector, Result};
use crate::model::Robot;
use crate::workspace::Workspace;
use nalgebra::DMatrix;

dispatched! {
    /// CRBA in the base frame (the forward pass fills the joint poses ⁰Mᵢ in `ws`): the composite
    /// inertias are sums of base-frame inertias, and Hᵢⱼ = Sⱼᵀ(I^cᵢ Sᵢ) is a dot product with
    /// the base-frame joint axes Sⱼ, so no force is carried up the tree.
    pub(crate) fn crba_passes(robot: &Robot, ws: &mut Workspace, q: &[f64]) {
        let n = robot.n();
        let Workspace {
            li_m_i,
            o_m_i,
            sin_q,
            cos_q,
            ic,
            c,
            ..
        } = ws;
        joint_poses_then(robot, q, li_m_i, o_m_i, sin_q, cos_q, |i, oi| {
            let joint = &robot.joints[i];
            ic[i] = joint.inertia_in(oi);
            c[i] = joint.subspace_in(oi);
        });
        for i in (0..n).rev() {
            if let Some(p) = robot.joints[i].parent {
                let add = ws.ic[i];
                ws.ic[p] += add;
            }
        }
        // H is column-major n×n: entry (r, c) at r + n·c.
        let h = ws.mass_matrix.as_mut_slice();
        for i in 0..n {
            let joint = &robot.joints[i];
            let f = ws.ic[i].mul_motion(&ws.c[i]);
            h[i + n * i] = ws.c[i].dot(&f) + joint.armature();
            for run in robot.ancestor_runs(i) {
                for p in run {
                    let hij = ws.c[p].dot(&f);
                    h[i + n * p] = hij;
                    h[p + n * i] = hij;
                }
            }
        }
    }
}

/// H(q), full and symmetric, reflected motor inertia on the diagonal. Fills `ws.mass_matrix`.
/// Entries for joints on different branches are zero.
///
/// ```
/// use robodyn::{models, Workspace, algorithms::crba::crba};
/// let puma = models::puma560();
/// let mut ws = Workspace::new(&puma);
/// let h = crba(&puma, &mut ws, &models::PUMA560_QN).unwrap();
/// assert!((h - h.transpose()).amax() == 0.0 && h.clone().cholesky().is_some());
/// ```
pub fn crba<'w>(robot: &Robot, ws: &'w mut Workspace, q: &[f64]) -> Result<&'w DMatrix<f64>> {
    check_workspace(robot, ws)?;
    check_vector("q", q, robot.n())?;
    if !robot.is_serial() {
        ws.mass_matrix.as_mut_slice().fill(0.0);
    }
    crba_passes(robot, ws, q);
    Ok(&ws.mass_matrix)
}

impl Robot {
    /// The joint-space inertia matrix H(q) by CRBA.
    pub fn mass_matrix(&self, q: &[f64]) -> Result<DMatrix<f64>> {
        let mut ws = Workspace::new(self);
        let h = crba(self, &mut ws, q)?.clone();
        check_output("mass_matrix", h.as_slice(), &[("q", q)])?;
        Ok(h)
    }
}
