//! The mass matrix of a floating robot by the composite-rigid-body algorithm (Featherstone
//! 2008, §9.2; Carpentier & Mansard 2018).
//!
//!   H = [I^c₀  F ᵀ;  F  H_tree],  Fᵢ = ⁰Xᵢ* I^cᵢ Sᵢ,
//!
//! I^c₀ the composite inertia of the whole robot in the base frame (the root body and every
//! subtree moved to it), the column Fᵢ the momentum that joint i at unit rate gives its
//! subtree, in the base frame ([linear; angular] rows in the free joint's order), and
//! H_tree the fixed-base CRBA of the tree.

use super::free_joint::{NQ, NV};
use super::FloatingRobot;
use crate::algorithms::crba::crba_with_root;
use crate::dispatch::{dispatched, view};
use crate::error::Result;
use crate::lanes::LaneWorkspace;
use crate::scalar::{F64x4, Real};
use crate::spatial::{skew, ForceT, InertiaT, Motion, MotionT, PoseT};
use crate::workspace::Workspace;

/// The twist of unit k of the free joint's velocity ([v; ω] order).
#[inline]
pub(crate) fn unit_twist(k: usize) -> Motion {
    unit_twist_of(k)
}

/// [`unit_twist`] in any scalar.
#[inline(always)]
pub(crate) fn unit_twist_of<T: Real>(k: usize) -> MotionT<T> {
    let mut e = [T::ZERO; NV];
    e[k] = T::ONE;
    super::free_joint::motion_of(&e)
}

/// A force's six values in the free joint's order [f; n], in any scalar.
#[inline(always)]
pub(crate) fn force_values<T: Real>(f: &ForceT<T>) -> [T; 6] {
    [f.lin.x, f.lin.y, f.lin.z, f.ang.x, f.ang.y, f.ang.z]
}

/// The floating CRBA for any scalar (one state, or four in lanes): the tree's CRBA with
/// its columns' base rows Fᵢ (`f`), I^c₀ from the composite inertias, and H (nv × nv,
/// row-major) into `out` (module docs).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn floating_crba_of<T: Real>(
    robot: &FloatingRobot,
    q: &[T],
    li_m_i: &mut [PoseT<T>],
    sin_q: &mut [T],
    cos_q: &mut [T],
    ic: &mut [InertiaT<T>],
    f: &mut [ForceT<T>],
    out: &mut [T],
) {
    let tree = &robot.tree;
    let (n, nv) = (tree.n(), robot.nv());
    let out = &mut out[..nv * nv];
    // The tree's block in place, rows nv apart (none for a lone body).
    let block = if n == 0 { nv * nv } else { NV * nv + NV };
    crba_with_root(
        tree,
        q,
        li_m_i,
        sin_q,
        cos_q,
        ic,
        &mut out[block..],
        nv,
        Some(f),
    );
    let mut ic0 = InertiaT::lift(&robot.base_inertia);
    for (i, joint) in tree.joints.iter().enumerate() {
        if joint.parent.is_none() {
            ic0 += li_m_i[i].act_inertia_shaped(joint.rotation, &ic[i]);
        }
    }
    // The base block, I^c₀ in the free joint's order: [m·1  −[h]ₓ; [h]ₓ  I_o].
    let (m, io) = (ic0.mass, ic0.io);
    let hx = skew(&ic0.h);
    for r in 0..3 {
        for k in 0..3 {
            out[r * nv + k] = if r == k { m } else { T::ZERO };
            out[r * nv + 3 + k] = -hx[(r, k)];
            out[(3 + r) * nv + k] = hx[(r, k)];
            // I_o's upper triangle is authoritative (it is read that way elsewhere).
            out[(3 + r) * nv + 3 + k] = if r <= k { io[(r, k)] } else { io[(k, r)] };
        }
    }
    // The base rows Fᵢ, row by row (contiguous stores), and their transposes.
    let f = &f[..n];
    for (r, row) in out[..NV * nv].chunks_exact_mut(nv).enumerate() {
        let row = row[NV..].iter_mut().zip(f);
        match r {
            0 => row.for_each(|(o, fi)| *o = fi.lin.x),
            1 => row.for_each(|(o, fi)| *o = fi.lin.y),
            2 => row.for_each(|(o, fi)| *o = fi.lin.z),
            3 => row.for_each(|(o, fi)| *o = fi.ang.x),
            4 => row.for_each(|(o, fi)| *o = fi.ang.y),
            _ => row.for_each(|(o, fi)| *o = fi.ang.z),
        }
    }
    for (row, fi) in out[NV * nv..].chunks_exact_mut(nv).zip(f) {
        row[..NV].copy_from_slice(&force_values(fi));
    }
}

dispatched! {
    /// [`floating_crba_of`] on one state (the tree's q), H into `out`.
    fn crba_passes(robot: &FloatingRobot, ws: &mut Workspace, q: &[f64], out: &mut [f64]) {
        let Workspace { li_m_i, sin_q, cos_q, ic, f, .. } = ws;
        view!(q, li_m_i, sin_q, cos_q, ic, f, out);
        floating_crba_of(robot, q, li_m_i, sin_q, cos_q, ic, f, out);
    }
}

dispatched! {
    /// [`floating_crba_of`] on four states (the tree's q in `lw.q`), H into `out`.
    pub(crate) fn crba_lanes(robot: &FloatingRobot, lw: &mut LaneWorkspace, out: &mut [F64x4]) {
        let LaneWorkspace { q, li_m_i, sin_q, cos_q, ic, f, .. } = lw;
        view!(q, li_m_i, sin_q, cos_q, ic, f, out);
        floating_crba_of(robot, q, li_m_i, sin_q, cos_q, ic, f, out);
    }
}

impl FloatingRobot {
    /// H(q) (nv × nv, symmetric) into `out`.
    pub fn crba_into(&self, ws: &mut Workspace, q: &[f64], out: &mut [f64]) -> Result<()> {
        self.check_state(ws, q, &[])?;
        let nv = self.nv();
        super::configuration::check_room(out, nv * nv)?;
        crba_passes(self, ws, &q[NQ..], &mut out[..nv * nv]);
        crate::error::check_output("mass_matrix", out, &[("q", q)])
    }

    /// H(q), nv × nv.
    pub fn mass_matrix(&self, q: &[f64]) -> Result<nalgebra::DMatrix<f64>> {
        let mut ws = self.workspace();
        let nv = self.nv();
        let mut out = vec![0.0; nv * nv];
        self.crba_into(&mut ws, q, &mut out)?;
        Ok(nalgebra::DMatrix::from_row_slice(nv, nv, &out))
    }
}
