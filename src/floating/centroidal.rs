//! The centre of mass and the centroidal momentum of a floating robot (Orin, Goswami & Lee
//! 2013): c, J_c = ∂c/∂q (3 × nv), and the centroidal momentum matrix A_g (6 × nv) with
//! h_g = A_g v = [l; k_G], the linear momentum and the angular momentum about the centre of
//! mass, both in world axes (Pinocchio's `ccrba`).
//!
//! With the composite inertias of the CRBA, the columns of A_g are the momenta of the base
//! block and of the subtree columns Fᵢ of H, moved from the base origin to the centre of
//! mass (k_G = k₀ − c × l) and rotated into the world: A_g = R_b·[l; k₀ − c × l].

use super::crba::unit_twist;
use super::free_joint::{self, pose_of, NQ, NV};
use super::FloatingRobot;
use crate::algorithms::centroidal::{centroidal_column_of, parallel_axis, subtree_sums_of};
use crate::algorithms::forward_kinematics::{joint_poses, joint_poses_then};
use crate::dispatch::{dispatched, view};
use crate::error::{check_output, Error, Result};
use crate::lanes::LaneWorkspace;
use crate::scalar::{F64x4, Real};
use crate::spatial::{lift, lift_mat, ops, skew, Inertia, PoseT, Vec3};
use crate::workspace::Workspace;
use nalgebra::{Matrix3, Vector3};

/// x / d, entry by entry.
#[inline(always)]
fn div<T: Real>(x: &Vector3<T>, d: f64) -> Vector3<T> {
    let d = T::splat(d);
    ops::v3(x.x / d, x.y / d, x.z / d)
}

/// The centre of mass c (world frame) for any scalar (one state, or four in lanes), from
/// the free joint's seven coordinates `base` and the tree's q: the base body's first moment
/// and each joint body's mᵢ⁰Mᵢcᵢ, summed after the joint poses, over the total mass
/// `total`, then placed by the base pose.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn center_of_mass_of<T: Real>(
    robot: &FloatingRobot,
    base: &[T],
    q: &[T],
    o_m_i: &mut [PoseT<T>],
    sin_q: &mut [T],
    cos_q: &mut [T],
    total: f64,
    out: &mut [T],
) {
    let tree = &robot.tree;
    let mut h = lift(&robot.base_inertia.h);
    // After the poses rather than in a visitor closure ([`crate::algorithms::minverse`]'s
    // start says why).
    joint_poses_then(tree, q, o_m_i, sin_q, cos_q, |_, _| {});
    for (joint, pose) in tree.joints.iter().zip(&o_m_i[..tree.n()]) {
        let c = ops::add(&ops::mv_fx(&pose.rot, &joint.com), &pose.trans);
        h = ops::add(&h, &ops::scale(&c, T::splat(joint.inertia.mass)));
    }
    let c = pose_of(base).act_point(&div(&h, total));
    out[..3].copy_from_slice(c.as_slice());
}

/// J_c (3 × nv, world frame, row-major into `out`) for any scalar: the joint columns from
/// the tree's subtree sums, R_b·(zⱼ × (hⱼ − Mⱼpⱼ))/M (revolute) or R_b·zⱼMⱼ/M (prismatic),
/// and the base's [R_b, −R_b\[c\]×] (ċ = R_b(v + ω × c), c in the base frame).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn com_jacobian_of<T: Real>(
    robot: &FloatingRobot,
    base: &[T],
    q: &[T],
    o_m_i: &mut [PoseT<T>],
    sin_q: &mut [T],
    cos_q: &mut [T],
    subtree_mass: &mut [f64],
    subtree_moment: &mut [Vector3<T>],
    total: f64,
    out: &mut [T],
) {
    let (tree, nv) = (&robot.tree, robot.nv());
    joint_poses_then(tree, q, o_m_i, sin_q, cos_q, |_, _| {});
    let (_, h) = subtree_sums_of(tree, o_m_i, subtree_mass, subtree_moment, None);
    let rb = pose_of(base).rot;
    for (j, joint) in tree.joints.iter().enumerate() {
        let m = &o_m_i[j];
        let z = joint.axis_in(m);
        let col = match joint.kind {
            crate::JointKind::Revolute => {
                let arm = ops::sub(
                    &subtree_moment[j],
                    &ops::scale(&m.trans, T::splat(subtree_mass[j])),
                );
                ops::cross(&z, &arm)
            }
            crate::JointKind::Prismatic => ops::scale(&z, T::splat(subtree_mass[j])),
        };
        let col = div(&ops::mv(&rb, &col), total);
        for r in 0..3 {
            out[r * nv + NV + j] = col[r];
        }
    }
    let c = div(&ops::add(&lift(&robot.base_inertia.h), &h), total);
    let lin = ops::mm(&rb, &skew(&c));
    for r in 0..3 {
        for k in 0..3 {
            out[r * nv + k] = rb[(r, k)];
            out[r * nv + 3 + k] = -lin[(r, k)];
        }
    }
}

/// A_g (6 × nv, row-major into `out`) for any scalar, and the centre of mass c (base
/// frame) into `com`: the tree's subtree masses, first moments and rotational inertias about
/// the base origin (one pass) give the joint columns about the whole robot's c; the base
/// columns are the whole robot's inertia (those sums and the base body's) at the base's
/// unit twists moved to c, [m·1, −m\[c\]×; 0, I_c] with I_c = I_o − m\[c\]×ᵀ\[c\]×. Both are
/// rotated into the world by R_b.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn centroidal_map_of<T: Real>(
    robot: &FloatingRobot,
    base: &[T],
    q: &[T],
    o_m_i: &mut [PoseT<T>],
    sin_q: &mut [T],
    cos_q: &mut [T],
    subtree_mass: &mut [f64],
    subtree_moment: &mut [Vector3<T>],
    subtree_inertia: &mut [Matrix3<T>],
    out: &mut [T],
    com: &mut [T],
) {
    let (tree, nv) = (&robot.tree, robot.nv());
    joint_poses_then(tree, q, o_m_i, sin_q, cos_q, |_, _| {});
    let inertia = &mut subtree_inertia[..tree.n()];
    let (tree_mass, h) = subtree_sums_of(tree, o_m_i, subtree_mass, subtree_moment, Some(inertia));
    let b = &robot.base_inertia;
    let m = b.mass + tree_mass;
    let mut io = lift_mat(&b.io);
    for (i, joint) in tree.joints.iter().enumerate() {
        if joint.parent.is_none() {
            io = ops::madd(&io, &subtree_inertia[i]);
        }
    }
    let c = div(&ops::add(&lift(&b.h), &h), m);
    let rb = pose_of(base).rot;
    // The base block: [m R_b, −m R_b[c]ₓ; 0, R_b I_c] (I_o's upper triangle read).
    let ic = ops::madd(&io, &parallel_axis(-m, &c));
    let ic = ops::sym(ic.m11, ic.m12, ic.m13, ic.m22, ic.m23, ic.m33);
    let lin = ops::mm(&rb, &skew(&c));
    let ang = ops::mm(&rb, &ic);
    for r in 0..3 {
        for k in 0..3 {
            out[r * nv + k] = rb[(r, k)] * m;
            out[(3 + r) * nv + k] = T::ZERO;
            out[r * nv + 3 + k] = lin[(r, k)] * -m;
            out[(3 + r) * nv + 3 + k] = ang[(r, k)];
        }
    }
    for j in 0..tree.n() {
        let sums = (subtree_mass[j], &subtree_moment[j], &subtree_inertia[j]);
        let (l, k) = centroidal_column_of(tree, &o_m_i[j], j, sums, &c);
        let (l, k) = (ops::mv(&rb, &l), ops::mv(&rb, &k));
        for r in 0..3 {
            out[r * nv + NV + j] = l[r];
            out[(3 + r) * nv + NV + j] = k[r];
        }
    }
    com[..3].copy_from_slice(c.as_slice());
}

dispatched! {
    /// [`center_of_mass_of`] on one state (q: all nq coordinates).
    fn center_of_mass_passes(robot: &FloatingRobot, ws: &mut Workspace, q: &[f64], total: f64, out: &mut [f64]) {
        let (base, q) = q.split_at(NQ);
        let Workspace { o_m_i, sin_q, cos_q, .. } = ws;
        view!(base, q, o_m_i, sin_q, cos_q, out);
        center_of_mass_of(robot, base, q, o_m_i, sin_q, cos_q, total, out);
    }
}

dispatched! {
    /// [`center_of_mass_of`] on four states (the tree's q in `lw.q`, the free joint's in
    /// `base`).
    pub(crate) fn center_of_mass_lanes(robot: &FloatingRobot, lw: &mut LaneWorkspace, base: &[F64x4], out: &mut [F64x4]) {
        let total = robot.total_mass();
        let LaneWorkspace { q, o_m_i, sin_q, cos_q, .. } = lw;
        view!(base, q, o_m_i, sin_q, cos_q, out);
        center_of_mass_of(robot, base, q, o_m_i, sin_q, cos_q, total, out);
    }
}

dispatched! {
    /// [`com_jacobian_of`] on one state.
    fn com_jacobian_passes(robot: &FloatingRobot, ws: &mut Workspace, q: &[f64], total: f64, out: &mut [f64]) {
        let (base, q) = q.split_at(NQ);
        let Workspace { o_m_i, sin_q, cos_q, subtree_mass, subtree_moment, .. } = ws;
        view!(base, q, o_m_i, sin_q, cos_q, subtree_moment, out);
        com_jacobian_of(robot, base, q, o_m_i, sin_q, cos_q, subtree_mass, subtree_moment, total, out);
    }
}

dispatched! {
    /// [`com_jacobian_of`] on four states.
    pub(crate) fn com_jacobian_lanes(robot: &FloatingRobot, lw: &mut LaneWorkspace, base: &[F64x4], out: &mut [F64x4]) {
        let total = robot.total_mass();
        let LaneWorkspace { q, o_m_i, sin_q, cos_q, subtree_mass, subtree_moment, .. } = lw;
        view!(base, q, o_m_i, sin_q, cos_q, subtree_moment, out);
        com_jacobian_of(robot, base, q, o_m_i, sin_q, cos_q, subtree_mass, subtree_moment, total, out);
    }
}

dispatched! {
    /// [`centroidal_map_of`] on one state; c (base frame) into `com`.
    fn centroidal_map_passes(robot: &FloatingRobot, ws: &mut Workspace, q: &[f64], out: &mut [f64], com: &mut [f64]) {
        let (base, q) = q.split_at(NQ);
        let Workspace { o_m_i, sin_q, cos_q, subtree_mass, subtree_moment, subtree_inertia, .. } = ws;
        view!(base, q, o_m_i, sin_q, cos_q, subtree_moment, subtree_inertia, out, com);
        centroidal_map_of(robot, base, q, o_m_i, sin_q, cos_q, subtree_mass, subtree_moment, subtree_inertia, out, com);
    }
}

dispatched! {
    /// [`centroidal_map_of`] on four states.
    pub(crate) fn centroidal_map_lanes(robot: &FloatingRobot, lw: &mut LaneWorkspace, base: &[F64x4], out: &mut [F64x4]) {
        let mut com = [F64x4::ZERO; 3];
        let com = &mut com[..];
        let LaneWorkspace { q, o_m_i, sin_q, cos_q, subtree_mass, subtree_moment, subtree_inertia, .. } = lw;
        view!(base, q, o_m_i, sin_q, cos_q, subtree_moment, subtree_inertia, out, com);
        centroidal_map_of(robot, base, q, o_m_i, sin_q, cos_q, subtree_mass, subtree_moment, subtree_inertia, out, com);
    }
}

impl FloatingRobot {
    /// The total mass, or an error for a massless robot.
    fn mass_for_com(&self) -> Result<f64> {
        let m = self.total_mass();
        if m > 0.0 {
            Ok(m)
        } else {
            Err(Error::invalid(
                "robot",
                "bodies with mass for a centre of mass",
                format!("a total mass of {m} kg"),
            ))
        }
    }

    /// The centre of mass c (world frame).
    pub fn center_of_mass(&self, ws: &mut Workspace, q: &[f64]) -> Result<Vec3> {
        self.check_state(ws, q, &[])?;
        let total = self.mass_for_com()?;
        let mut c = Vec3::zeros();
        center_of_mass_passes(self, ws, q, total, c.as_mut_slice());
        check_output("center_of_mass", c.as_slice(), &[("q", q)])?;
        Ok(c)
    }

    /// A_g (6 × nv, row-major into `out`); returns the centre of mass (world frame)
    /// (the generic kernel `centroidal_map_of`).
    pub fn centroidal_map_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        out: &mut [f64],
    ) -> Result<Vec3> {
        self.check_state(ws, q, &[])?;
        let nv = self.nv();
        super::configuration::check_room(out, 6 * nv)?;
        self.mass_for_com()?;
        let mut c = Vec3::zeros();
        centroidal_map_passes(self, ws, q, &mut out[..6 * nv], c.as_mut_slice());
        check_output("centroidal_momentum_matrix", out, &[("q", q)])?;
        Ok(free_joint::pose(q).act_point(&c))
    }

    /// Ȧ_g (6 × nv, row-major into `out`), the rate of the centroidal momentum matrix along
    /// v (Pinocchio's `dccrba`): ḣ_g = A_g v̇ + Ȧ_g v.
    ///
    /// In the base's axes the map Ā = R_bᵀA_g depends on the joints' coordinates alone (the
    /// base twist is in the base frame), so Ȧ_g = R_b(\[ω\]× Ā + Ā̇) row block by row block, ω
    /// the base's angular velocity and Ā̇ the rate of Ā along the joint velocities: the
    /// tree's fixed-base Ȧ (its subtree rates of first moment and rotational inertia)
    /// moved to the whole robot's centre of mass as A_g is (k̇ ← k̇ + (ċ_t − ċ) × l +
    /// (c_t − c) × l̇), and for the base columns the rate of the whole robot's inertia
    /// about c (the base body's constant) times the base's unit twists.
    pub fn centroidal_map_dot_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        self.check_state(ws, q, &[("v", v)])?;
        let nv = self.nv();
        super::configuration::check_room(out, 6 * nv)?;
        let total = self.mass_for_com()?;
        let tree = &self.tree;
        let tree_mass: f64 = tree.joints.iter().map(|j| j.inertia.mass).sum();
        let moving = tree_mass > 0.0;
        if moving {
            crate::algorithms::centroidal::centroidal_momentum_matrix_dot(
                tree,
                ws,
                &q[NQ..],
                &v[NV..],
            )?;
        } else {
            joint_poses(tree, ws, &q[NQ..])?;
        }
        // The whole robot's inertia about the base origin and its rate (the base's own is
        // constant in its frame).
        let mut whole = self.base_inertia;
        let mut rate = Inertia::ZERO;
        if moving {
            for (i, joint) in tree.joints.iter().enumerate() {
                if joint.parent.is_none() {
                    whole.mass += ws.subtree_mass[i];
                    whole.h += ws.subtree_moment[i];
                    whole.io += ws.subtree_inertia[i];
                    rate.h += ws.subtree_moment_rate[i];
                    rate.io += ws.subtree_inertia_rate[i];
                }
            }
        }
        let (c, c_dot) = (whole.h / total, rate.h / total);
        let omega = Vec3::new(v[3], v[4], v[5]);
        let rb = free_joint::pose(q).rot;
        // Column `col` of Ȧ_g from Ā's (l, k) and Ā̇'s (l̇, k̇).
        let mut put = |col: usize, l: Vec3, k: Vec3, l_dot: Vec3, k_dot: Vec3| {
            let lin = rb * (omega.cross(&l) + l_dot);
            let ang = rb * (omega.cross(&k) + k_dot);
            for r in 0..3 {
                out[r * nv + col] = lin[r];
                out[(3 + r) * nv + col] = ang[r];
            }
        };
        if moving {
            let (a, a_dot) = (&ws.centroidal, &ws.centroidal_dot);
            let c_tree = (whole.h - self.base_inertia.h) / tree_mass;
            let (shift, shift_dot) = (c_tree - c, rate.h / tree_mass - c_dot);
            for j in 0..self.n() {
                let l = Vec3::new(a[(0, j)], a[(1, j)], a[(2, j)]);
                let k = Vec3::new(a[(3, j)], a[(4, j)], a[(5, j)]) + shift.cross(&l);
                let l_dot = Vec3::new(a_dot[(0, j)], a_dot[(1, j)], a_dot[(2, j)]);
                let k_dot = Vec3::new(a_dot[(3, j)], a_dot[(4, j)], a_dot[(5, j)])
                    + shift_dot.cross(&l)
                    + shift.cross(&l_dot);
                put(NV + j, l, k, l_dot, k_dot);
            }
        } else {
            for j in 0..self.n() {
                put(
                    NV + j,
                    Vec3::zeros(),
                    Vec3::zeros(),
                    Vec3::zeros(),
                    Vec3::zeros(),
                );
            }
        }
        for k in 0..NV {
            let twist = unit_twist(k);
            let (f, f_dot) = (whole.mul_motion(&twist), rate.mul_motion(&twist));
            let kc = f.ang - c.cross(&f.lin);
            let kc_dot = f_dot.ang - c_dot.cross(&f.lin) - c.cross(&f_dot.lin);
            put(k, f.lin, kc, f_dot.lin, kc_dot);
        }
        check_output("centroidal_momentum_matrix_dot", out, &[("q", q), ("v", v)])
    }

    /// J_c = ∂c/∂q (3 × nv, world frame, row-major into `out`): the linear rows of A_g
    /// divided by the total mass (the generic kernel `com_jacobian_of`).
    pub fn com_jacobian_into(&self, ws: &mut Workspace, q: &[f64], out: &mut [f64]) -> Result<()> {
        self.check_state(ws, q, &[])?;
        let nv = self.nv();
        super::configuration::check_room(out, 3 * nv)?;
        let total = self.mass_for_com()?;
        com_jacobian_passes(self, ws, q, total, &mut out[..3 * nv]);
        check_output("com_jacobian", out, &[("q", q)])
    }

    /// h_g = A_g v (6 values, [l; k_G], world axes) into `out`.
    pub fn centroidal_momentum_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        self.check_state(ws, q, &[("v", v)])?;
        super::configuration::check_room(out, 6)?;
        let nv = self.nv();
        let mut a = std::mem::take(&mut ws.floating_scratch);
        a.resize(6 * nv, 0.0);
        let mapped = self.centroidal_map_into(ws, q, &mut a);
        ws.floating_scratch = a;
        mapped?;
        let a = &ws.floating_scratch;
        for (r, o) in out.iter_mut().enumerate() {
            *o = a[r * nv..(r + 1) * nv]
                .iter()
                .zip(v)
                .map(|(x, y)| x * y)
                .sum();
        }
        check_output("centroidal_momentum", out, &[("q", q), ("v", v)])
    }

    /// The kinetic energy ½vᵀH(q)v.
    pub fn kinetic_energy(&self, ws: &mut Workspace, q: &[f64], v: &[f64]) -> Result<f64> {
        self.check_state(ws, q, &[("v", v)])?;
        let nv = self.nv();
        let mut h = std::mem::take(&mut ws.floating_scratch);
        h.resize(nv * nv, 0.0);
        let filled = self.crba_into(ws, q, &mut h);
        ws.floating_scratch = h;
        filled?;
        let h = &ws.floating_scratch;
        let mut k = 0.0;
        for r in 0..nv {
            let hv: f64 = h[r * nv..(r + 1) * nv]
                .iter()
                .zip(v)
                .map(|(x, y)| x * y)
                .sum();
            k += 0.5 * v[r] * hv;
        }
        check_output("kinetic_energy", &[k], &[("q", q), ("v", v)])?;
        Ok(k)
    }

    /// The potential energy −m g·c of gravity (zero at the world origin).
    pub fn potential_energy(&self, ws: &mut Workspace, q: &[f64]) -> Result<f64> {
        self.check_state(ws, q, &[])?;
        let total = self.total_mass();
        if total == 0.0 {
            return Ok(0.0);
        }
        let c = self.center_of_mass(ws, q)?;
        Ok(-total * self.tree.gravity.dot(&c))
    }
}
