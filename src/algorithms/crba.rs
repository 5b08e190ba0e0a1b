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
use crate::lanes::LaneWorkspace;
use crate::model::Robot;
use crate::scalar::Real;
use crate::spatial::{InertiaT, MotionT, PoseT};
use crate::workspace::Workspace;
use nalgebra::DMatrix;

/// CRBA in the base frame for any scalar: the forward pass fills the joint poses ⁰Mᵢ, the
/// composite inertias are sums of base-frame inertias, and Hᵢⱼ = Sⱼᵀ(I^cᵢ Sᵢ) is a dot
/// product with the base-frame joint axes Sⱼ, so no force is carried up the tree. `h` is
/// n×n column-major; entries for joints on different branches are set to zero.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn crba_of<T: Real>(
    robot: &Robot,
    q: &[T],
    li_m_i: &mut [PoseT<T>],
    o_m_i: &mut [PoseT<T>],
    sin_q: &mut [T],
    cos_q: &mut [T],
    ic: &mut [InertiaT<T>],
    c: &mut [MotionT<T>],
    h: &mut [T],
) {
    let n = robot.n();
    let (ic, c, h) = (&mut ic[..n], &mut c[..n], &mut h[..n * n]);
    joint_poses_then(robot, q, li_m_i, o_m_i, sin_q, cos_q, |i, oi| {
        let joint = &robot.joints[i];
        ic[i] = joint.inertia_in(oi);
        c[i] = joint.subspace_in(oi);
    });
    for i in (0..n).rev() {
        if let Some(p) = robot.joints[i].parent {
            let add = ic[i];
            ic[p] += add;
        }
    }
    if !robot.is_serial() {
        h.fill(T::ZERO);
    }
    // H is column-major n×n: entry (r, c) at r + n·c.
    for i in 0..n {
        let joint = &robot.joints[i];
        let f = ic[i].mul_motion(&c[i]);
        h[i + n * i] = c[i].dot(&f) + T::splat(joint.armature());
        for run in robot.ancestor_runs(i) {
            for p in run {
                let hij = c[p].dot(&f);
                h[i + n * p] = hij;
                h[p + n * i] = hij;
            }
        }
    }
}

dispatched! {
    /// [`crba_of`] on one state: fills `ws.mass_matrix`.
    pub(crate) fn crba_passes(robot: &Robot, ws: &mut Workspace, q: &[f64]) {
        let Workspace {
            li_m_i,
            o_m_i,
            sin_q,
            cos_q,
            ic,
            c,
            mass_matrix,
            ..
        } = ws;
        crba_of(robot, q, li_m_i, o_m_i, sin_q, cos_q, ic, c, mass_matrix.as_mut_slice());
    }
}

dispatched! {
    /// [`crba_of`] on four states at once: reads `lw.q`, fills `lw.h`.
    pub(crate) fn crba_lanes(robot: &Robot, lw: &mut LaneWorkspace) {
        let LaneWorkspace {
            q,
            li_m_i,
            o_m_i,
            sin_q,
            cos_q,
            ic,
            c,
            h,
            ..
        } = lw;
        crba_of(robot, q, li_m_i, o_m_i, sin_q, cos_q, ic, c, h);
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
    ws.size_mass_matrix();
    crba_passes(robot, ws, q);
    check_output("mass_matrix", ws.mass_matrix.as_slice(), &[("q", q)])?;
    Ok(&ws.mass_matrix)
}

impl Robot {
    /// The joint-space inertia matrix H(q) by CRBA.
    pub fn mass_matrix(&self, q: &[f64]) -> Result<DMatrix<f64>> {
        let mut ws = Workspace::new(self);
        Ok(crba(self, &mut ws, q)?.clone())
    }
}
