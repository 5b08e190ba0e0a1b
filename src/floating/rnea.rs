//! Inverse dynamics of a floating robot by Newton–Euler (Featherstone 2008, §9.2 and
//! §5.3): the RNEA with the root body moving.
//!
//! The root body has velocity v₀ = v_b and acceleration a₀ = a_b − ⁰g (its twist rate, with
//! gravity as an acceleration of the world, expressed in the base frame). The forward pass
//! runs from it through the tree; the backward pass leaves on the root body
//!   f₀ = I₀a₀ + v₀ ×* I₀v₀ + Σ_roots ⁰Xᵢ* fᵢ,
//! the wrench the free joint must transmit: τ = [f₀; τ_tree]. An unactuated base holds
//! the motion only if f₀ = 0 (the Newton–Euler equations of the whole robot).

use super::free_joint::{self, NQ, NV};
use super::FloatingRobot;
use crate::algorithms::rnea::{
    gravity_in, local_poses_of, local_poses_unchecked, rnea_backward, rnea_forward_from, Root,
};
use crate::dispatch::{dispatched, view};
use crate::error::{all_finite, overflow_error, Result};
use crate::lanes::LaneWorkspace;
use crate::scalar::{F64x4, Real};
use crate::spatial::{lift, ops, ForceT, MotionT, PoseT, Vec3};
use crate::workspace::Workspace;
use nalgebra::Vector3;

/// G(q) (nv values into `out`) for any scalar (one state, or four in lanes), from the free
/// joint's seven coordinates `base` and the tree's q. At rest the base is a fixed base: the
/// joints carry the fixed-base G of the tree under gravity in the base frame, g_b = R_bᵀg
/// (subtree masses and first moments, as the fixed-base G), and the base the whole weight,
/// f = −m g_b, n = −(m c) × g_b about its origin.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn floating_gravity_of<T: Real>(
    robot: &FloatingRobot,
    base: &[T],
    q: &[T],
    o_m_i: &mut [PoseT<T>],
    sin_q: &mut [T],
    cos_q: &mut [T],
    subtree_mass: &mut [f64],
    subtree_moment: &mut [Vector3<T>],
    out: &mut [T],
) {
    let tree = &robot.tree;
    let rot = free_joint::pose_of(base).rot;
    let g = ops::mtv(&rot, &lift(&tree.gravity));
    let (head, tau) = out[..robot.nv()].split_at_mut(NV);
    gravity_in(
        tree,
        &g,
        q,
        o_m_i,
        sin_q,
        cos_q,
        subtree_mass,
        subtree_moment,
        tau,
    );
    let (mut mass, mut moment) = (robot.base_inertia.mass, lift(&robot.base_inertia.h));
    for (i, joint) in tree.joints.iter().enumerate() {
        if joint.parent.is_none() {
            mass += subtree_mass[i];
            moment = ops::add(&moment, &subtree_moment[i]);
        }
    }
    let f = ForceT::new(
        ops::neg(&ops::cross(&moment, &g)),
        ops::scale(&g, T::splat(-mass)),
    );
    free_joint::write_force_of(&f, head);
}

dispatched! {
    /// [`floating_gravity_of`] on one state (q: all nq coordinates).
    fn gravity_passes(robot: &FloatingRobot, ws: &mut Workspace, q: &[f64], out: &mut [f64]) {
        let (base, q) = q.split_at(NQ);
        let Workspace { o_m_i, sin_q, cos_q, subtree_mass, subtree_moment, .. } = ws;
        view!(base, q, o_m_i, sin_q, cos_q, subtree_moment, out);
        floating_gravity_of(robot, base, q, o_m_i, sin_q, cos_q, subtree_mass, subtree_moment, out);
    }
}

dispatched! {
    /// [`floating_gravity_of`] on four states (the tree's q in `lw.q`, the free joint's in
    /// `base`).
    pub(crate) fn gravity_lanes(robot: &FloatingRobot, lw: &mut LaneWorkspace, base: &[F64x4], out: &mut [F64x4]) {
        let LaneWorkspace { q, o_m_i, sin_q, cos_q, subtree_mass, subtree_moment, .. } = lw;
        view!(base, q, o_m_i, sin_q, cos_q, subtree_moment, out);
        floating_gravity_of(robot, base, q, o_m_i, sin_q, cos_q, subtree_mass, subtree_moment, out);
    }
}

/// The floating RNEA for any scalar (one state, or four in lanes), the tree's local poses
/// given: the root body at v₀ = v_b and a₀ = v̇_b − R_bᵀg (module docs) from the free
/// joint's coordinates `base_q`, `base_v`, `base_a`; the joints' τ into `tau` and the base
/// wrench f₀ returned. Unfused, as the fixed-base RNEA (its passes are latency-bound chains).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn floating_rnea_of<T: Real>(
    robot: &FloatingRobot,
    gravity: &Vec3,
    base: [&[T]; 3],
    li_m_i: &[PoseT<T>],
    qd: &[T],
    qdd: &[T],
    v: &mut [MotionT<T>],
    a: &mut [MotionT<T>],
    f: &mut [ForceT<T>],
    tau: &mut [T],
) -> ForceT<T> {
    let tree = &robot.tree;
    let [base_q, base_v, base_a] = base;
    let rot = free_joint::pose_of(base_q).rot;
    let g = ops::mtv(&rot, &lift(gravity));
    let v0 = free_joint::motion_of(base_v);
    let a0 = free_joint::motion_of(base_a) + MotionT::new(Vector3::zeros(), ops::neg(&g));
    rnea_forward_from(tree, li_m_i, qd, qdd, Root::Moving(&v0, &a0), v, a, f);
    rnea_backward(tree, li_m_i, qdd, f, tau);
    let i0 = &robot.base_inertia;
    let mut f0 = i0.mul_motion_of(&a0) + v0.cross_force(&i0.mul_motion_of(&v0));
    for (i, joint) in tree.joints.iter().enumerate() {
        if joint.parent.is_none() {
            f0 += li_m_i[i].act_force(&f[i]);
        }
    }
    f0
}

dispatched! {
    /// [`floating_rnea_of`] on one state (local poses in `ws`): τ into `out`.
    fn rnea_passes(robot: &FloatingRobot, ws: &mut Workspace, q: &[f64], v: &[f64], a: &[f64], gravity: &Vec3, out: &mut [f64]) {
        let base = [&q[..NQ], &v[..NV], &a[..NV]];
        let Workspace { li_m_i, v: vel, a: acc, f, tau, .. } = ws;
        let tau = tau.as_mut_slice();
        let f0 = floating_rnea_of(robot, gravity, base, li_m_i, &v[NV..], &a[NV..], vel, acc, f, tau);
        free_joint::write_force_of(&f0, &mut out[..NV]);
        out[NV..].copy_from_slice(tau);
    }
}

dispatched! {
    /// [`floating_rnea_of`] on four states: the tree's coordinates in `lw.q`, `lw.qd`,
    /// `lw.qdd`, the free joint's in `base`; τ into `out` (nv lanes).
    pub(crate) fn rnea_lanes(robot: &FloatingRobot, lw: &mut LaneWorkspace, base: [&[F64x4]; 3], out: &mut [F64x4]) {
        let tree = &robot.tree;
        {
            let LaneWorkspace { q, sin_q, cos_q, li_m_i, .. } = &mut *lw;
            view!(q, sin_q, cos_q, li_m_i);
            local_poses_of(tree, q, sin_q, cos_q, li_m_i);
        }
        let LaneWorkspace { li_m_i, qd, qdd, v, a, f, tau, .. } = lw;
        let f0 = floating_rnea_of(robot, &tree.gravity, base, li_m_i, qd, qdd, v, a, f, tau);
        free_joint::write_force_of(&f0, &mut out[..NV]);
        out[NV..].copy_from_slice(&tau[..tree.n()]);
    }
}

impl FloatingRobot {
    /// τ (nv values) = RNEA(q, v, v̇) into `out`: the base wrench [f; n] in the base frame,
    /// then the joint torques.
    pub fn rnea_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        self.check_state(ws, q, &[("v", v), ("a", a)])?;
        super::configuration::check_room(out, self.nv())?;
        self.rnea_unchecked(ws, q, v, a, &self.tree.gravity, out);
        if !all_finite(out) {
            return Err(overflow_error(
                "inverse_dynamics",
                &[("q", q), ("v", v), ("a", a)],
            ));
        }
        Ok(())
    }

    /// The RNEA without checks, with `gravity` (world frame) in place of the robot's.
    pub(crate) fn rnea_unchecked(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        gravity: &Vec3,
        out: &mut [f64],
    ) {
        local_poses_unchecked(&self.tree, ws, &q[NQ..]);
        rnea_passes(self, ws, q, v, a, gravity, out);
    }

    /// τ = RNEA(q, v, v̇): the generalized forces (nv) that give the acceleration v̇.
    pub fn inverse_dynamics(&self, q: &[f64], v: &[f64], a: &[f64]) -> Result<Vec<f64>> {
        let mut ws = self.workspace();
        let mut out = vec![0.0; self.nv()];
        self.rnea_into(&mut ws, q, v, a, &mut out)?;
        Ok(out)
    }

    /// The bias forces C(q, v)v + G(q) (nv): the RNEA at v̇ = 0.
    pub fn bias_forces_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        self.check_state(ws, q, &[("v", v)])?;
        super::configuration::check_room(out, self.nv())?;
        let zeros = std::mem::take(&mut ws.zeros_nv);
        self.rnea_unchecked(ws, q, v, &zeros, &self.tree.gravity, out);
        ws.zeros_nv = zeros;
        crate::error::check_output("bias_forces", out, &[("q", q), ("v", v)])
    }

    /// G(q) (nv): the generalized gravity forces, the RNEA at rest; the first six are the
    /// base wrench that holds the whole robot up (the generic kernel `floating_gravity_of`).
    pub fn gravity_into(&self, ws: &mut Workspace, q: &[f64], out: &mut [f64]) -> Result<()> {
        self.check_state(ws, q, &[])?;
        super::configuration::check_room(out, self.nv())?;
        gravity_passes(self, ws, q, out);
        crate::error::check_output("gravity_torques", out, &[("q", q)])
    }
}
