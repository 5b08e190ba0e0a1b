//! The joint-space inertia matrix H(q) by the composite-rigid-body algorithm
//! (Featherstone 2008, §6.2; Walker–Orin 1982).
//!
//! Backward pass: I^c_λ += λXᵢ* I^cᵢ ⁱXλ; Hᵢᵢ = Sᵢᵀ I^cᵢ Sᵢ + G²ᵢJmᵢ; with F = I^cᵢ Sᵢ carried up
//! the tree, Hᵢⱼ = Hⱼᵢ = Sⱼᵀ F for every ancestor j of i. H is returned full and symmetric.

use super::check_workspace;
use super::rnea::local_poses_unchecked;
use crate::error::{check_vector, Result};
use crate::model::Robot;
use crate::workspace::Workspace;
use nalgebra::DMatrix;

/// CRBA with the local poses already in `ws`.
pub(crate) fn crba_passes(robot: &Robot, ws: &mut Workspace) {
    let n = robot.n();
    for i in 0..n {
        ws.ic[i] = robot.joints[i].inertia;
    }
    let h = &mut ws.mass_matrix;
    for i in (0..n).rev() {
        let joint = &robot.joints[i];
        let mut f = ws.ic[i].mul_motion(&joint.subspace());
        h[(i, i)] = joint.subspace().dot(&f) + joint.armature();
        let mut j = i;
        while let Some(p) = robot.joints[j].parent {
            f = ws.li_m_i[j].act_force(&f);
            let hij = robot.joints[p].subspace().dot(&f);
            h[(i, p)] = hij;
            h[(p, i)] = hij;
            j = p;
        }
        if let Some(p) = joint.parent {
            let add = ws.li_m_i[i].act_inertia(&ws.ic[i]);
            ws.ic[p] += add;
        }
    }
}

/// H(q), full and symmetric, reflected motor inertia on the diagonal. Fills `ws.mass_matrix`.
/// Entries for joints on different branches are zero.
pub fn crba<'w>(robot: &Robot, ws: &'w mut Workspace, q: &[f64]) -> Result<&'w DMatrix<f64>> {
    check_workspace(robot, ws)?;
    check_vector("q", q, robot.n())?;
    local_poses_unchecked(robot, ws, q);
    if !robot.is_serial() {
        ws.mass_matrix.fill(0.0);
    }
    crba_passes(robot, ws);
    Ok(&ws.mass_matrix)
}

impl Robot {
    /// The joint-space inertia matrix H(q) by CRBA.
    pub fn mass_matrix(&self, q: &[f64]) -> Result<DMatrix<f64>> {
        let mut ws = Workspace::new(self);
        Ok(crba(self, &mut ws, q)?.clone())
    }
}
