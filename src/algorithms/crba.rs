//! The joint-space inertia matrix H(q) by the composite-rigid-body algorithm
//! (Featherstone 2008, §6.2; Walker–Orin 1982), in the form of Carpentier & Mansard 2018.
//!
//! Backward pass, in each joint frame: I^c_λ += λXᵢ* I^cᵢ ⁱXλ (the composite inertia moved
//! to the parent frame, a symmetric 6×6 kept as mass, first moment and rotational inertia);
//! Fᵢ = I^cᵢ Sᵢ, Hᵢᵢ = Sᵢᵀ Fᵢ + G²ᵢJmᵢ; then F is carried up the chain of ancestors,
//! F ← λXⱼ* F, and Hⱼᵢ = Hᵢⱼ = Sⱼᵀ F, so each entry is filled once and no base-frame
//! pose is needed. H is returned full and symmetric.

use super::check_workspace;
use super::rnea::local_poses_of;
use crate::dispatch::{dispatched, view};
use crate::error::check_output;
use crate::error::{check_vector, Result};
use crate::lanes::LaneWorkspace;
use crate::model::Robot;
use crate::scalar::Real;
use crate::spatial::{ForceT, InertiaT, PoseT};
use crate::workspace::Workspace;
use nalgebra::DMatrix;

/// Entries (j, c) and (c, j) of H for the two columns `cols`.
///
/// # Safety
///
/// As [`set_one`], for j and both columns.
#[inline(always)]
unsafe fn set_pair<T: Real>(h: &mut [T], stride: usize, j: usize, cols: [usize; 2], x: [T; 2]) {
    for (c, v) in cols.into_iter().zip(x) {
        // SAFETY: the caller's guarantee, for each column.
        unsafe { set_one(h, stride, j, c, v) };
    }
}

/// Entries (j, c) and (c, j) of H (rows `stride` apart), stored without bounds checks: the
/// walk's stores are most of what the compiler checks otherwise (4 % of the instructions of
/// a call).
///
/// # Safety
///
/// j and c are below n, and `h` holds stride·(n − 1) + n entries, stride ≥ n.
#[inline(always)]
unsafe fn set_one<T: Real>(h: &mut [T], stride: usize, j: usize, c: usize, x: T) {
    debug_assert!(j.max(c) * (stride + 1) < h.len());
    // SAFETY: j + stride·c and c + stride·j are at most (n − 1)(stride + 1), below the length
    // of h (the caller's guarantee).
    unsafe {
        *h.get_unchecked_mut(j + stride * c) = x;
        *h.get_unchecked_mut(c + stride * j) = x;
    }
}

/// CRBA for any scalar, from q: the local poses ⁱ⁻¹Mᵢ, the composite inertias in the
/// joint frames, and each column of H by carrying Fᵢ = I^cᵢSᵢ up to the root. `h` is n×n
/// column-major; entries for joints on different branches are set to zero.
///
/// Two columns share their walk where they can: when joint i − 1 is the parent of i, or a
/// sibling (then a leaf, in depth-first order), F_{i−1} and Fᵢ pass the same ancestors,
/// and each transform's rotation shape and each joint's kind is matched once for both
/// (for one state, 7–10 % fewer instructions on the UR5, the Panda and the Talos arm; for
/// four states at once, where the four lanes already share each match, up to 2 %).
#[inline(always)]
pub(crate) fn crba_of<T: Real>(
    robot: &Robot,
    q: &[T],
    li_m_i: &mut [PoseT<T>],
    sin_q: &mut [T],
    cos_q: &mut [T],
    ic: &mut [InertiaT<T>],
    h: &mut [T],
) {
    crba_with_root(robot, q, li_m_i, sin_q, cos_q, ic, h, robot.n(), None);
}

/// [`crba_of`] into the n × n block of `h` whose rows are `stride` apart (`stride` = n: all of
/// h), also leaving in `root_forces[i]` (when given) each column's force Fᵢ carried past its
/// branch's root joint into the base frame (the base rows of a floating base's H).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn crba_with_root<T: Real>(
    robot: &Robot,
    q: &[T],
    li_m_i: &mut [PoseT<T>],
    sin_q: &mut [T],
    cos_q: &mut [T],
    ic: &mut [InertiaT<T>],
    h: &mut [T],
    stride: usize,
    mut root_forces: Option<&mut [ForceT<T>]>,
) {
    let n = robot.n();
    debug_assert!(stride >= n, "a row stride of at least n");
    local_poses_of(robot, q, sin_q, cos_q, li_m_i);
    let block = if n == 0 { 0 } else { stride * (n - 1) + n };
    let (li_m_i, ic, h) = (&li_m_i[..n], &mut ic[..n], &mut h[..block]);
    for (i, joint) in robot.joints.iter().enumerate() {
        ic[i] = InertiaT::lift(&joint.inertia);
    }
    if !robot.is_serial() {
        if stride == n {
            h.fill(T::ZERO);
        } else {
            for row in h.chunks_mut(stride) {
                row[..n].fill(T::ZERO);
            }
        }
    }
    let joints = &robot.joints;
    let mut i = n;
    while i > 0 {
        i -= 1;
        let joint = &joints[i];
        let mut f = ic[i].mul_subspace(joint);
        h[i + stride * i] = joint.s_dot(&f) + T::splat(joint.armature());
        if let Some(p) = joint.parent {
            let moved = li_m_i[i].act_inertia_shaped(joint.rotation, &ic[i]);
            ic[p] += moved;
        }
        // Joint i − 1 is i's parent, or a sibling (then a leaf): from the parent of i on,
        // the two columns walk the same ancestors, each transform matched once for both.
        let k = i.wrapping_sub(1);
        let pair = match joint.parent {
            Some(p) if i > 0 => p == k || joints[k].parent == Some(p),
            _ => false,
        };
        if !pair {
            let mut j = i;
            while let Some(p) = joints[j].parent {
                f = li_m_i[j].act_force_shaped(joints[j].rotation, &f);
                j = p;
                let hji = joints[j].s_dot(&f);
                // SAFETY: h holds the block (sliced above); i < n, and j indexes `joints`
                // (checked on the line above), whose length is n.
                unsafe { set_one(h, stride, j, i, hji) };
            }
            if let Some(rf) = root_forces.as_deref_mut() {
                rf[i] = li_m_i[j].act_force_shaped(joints[j].rotation, &f);
            }
            continue;
        }
        let other = &joints[k];
        let mut g = ic[k].mul_subspace(other);
        h[k + stride * k] = other.s_dot(&g) + T::splat(other.armature());
        if let Some(p) = other.parent {
            let moved = li_m_i[k].act_inertia_shaped(other.rotation, &ic[k]);
            ic[p] += moved;
        }
        f = li_m_i[i].act_force_shaped(joint.rotation, &f);
        let mut j = joint.parent.unwrap_or(k);
        if j == k {
            let hki = other.s_dot(&f);
            // SAFETY: h holds the block; i < n, and k indexes `joints` (checked above).
            unsafe { set_one(h, stride, k, i, hki) };
        } else {
            g = li_m_i[k].act_force_shaped(other.rotation, &g);
            let x = joints[j].s_dot_pair(&[f, g]);
            // SAFETY: h holds the block; i < n, and j and k index `joints` (checked), of
            // length n.
            unsafe { set_pair(h, stride, j, [i, k], x) };
        }
        let mut fg = [f, g];
        while let Some(p) = joints[j].parent {
            fg = li_m_i[j].act_forces_shaped(joints[j].rotation, &fg);
            j = p;
            let x = joints[j].s_dot_pair(&fg);
            // SAFETY: as above: j and k index `joints` (checked), i < n, h holds the block.
            unsafe { set_pair(h, stride, j, [i, k], x) };
        }
        if let Some(rf) = root_forces.as_deref_mut() {
            let [a, b] = li_m_i[j].act_forces_shaped(joints[j].rotation, &fg);
            rf[i] = a;
            rf[k] = b;
        }
        i = k;
    }
}

dispatched! {
    /// [`crba_of`] on one state: fills `ws.mass_matrix`.
    pub(crate) fn crba_passes(robot: &Robot, ws: &mut Workspace, q: &[f64]) {
        let Workspace {
            li_m_i,
            sin_q,
            cos_q,
            ic,
            mass_matrix,
            ..
        } = ws;
        let h = mass_matrix.as_mut_slice();
        view!(q, li_m_i, sin_q, cos_q, ic, h);
        crba_of(robot, q, li_m_i, sin_q, cos_q, ic, h);
    }
}

dispatched! {
    /// [`crba_of`] on four states at once: reads `lw.q`, fills `lw.h`.
    pub(crate) fn crba_lanes(robot: &Robot, lw: &mut LaneWorkspace) {
        let LaneWorkspace {
            q,
            li_m_i,
            sin_q,
            cos_q,
            ic,
            h,
            ..
        } = lw;
        view!(q, li_m_i, sin_q, cos_q, ic, h);
        crba_of(robot, q, li_m_i, sin_q, cos_q, ic, h);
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
    if let Some(c) = robot.coupled() {
        return crate::model::mimic::crba(robot, c, ws, q);
    }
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
