//! Inverse dynamics by the recursive Newton–Euler algorithm (Featherstone 2008, §5.3; the
//! Newton–Euler formulation of "Robotics, Chapter 4: Dynamic Analysis and Forces";
//! Luh–Walker–Paul 1980).
//!
//! Forward pass, in each joint frame (λ(i) the parent, ⁱXλ the motion transform):
//!   vᵢ = ⁱXλ v_λ + Sᵢ q̇ᵢ,  aᵢ = ⁱXλ a_λ + Sᵢ q̈ᵢ + vᵢ × Sᵢ q̇ᵢ,  a₀ = −g (gravity as a base
//!   acceleration),  fᵢ = Iᵢ aᵢ + vᵢ ×* Iᵢ vᵢ;
//! backward pass: τᵢ = Sᵢᵀ fᵢ + G²ᵢJmᵢ q̈ᵢ,  f_λ += λXᵢ* fᵢ.
//! The result is τ = H(q) q̈ + C(q, q̇) q̇ + G(q) (+ Jᵀ F for a tool wrench F).

use super::check_workspace;
use super::forward_kinematics::{joint_poses_then, target_pose};
use crate::dispatch::{dispatched, view};
use crate::error::{all_finite, check_output, overflow_error};
use crate::error::{check_finite, check_vector, Error, Result};
use crate::lanes::LaneWorkspace;
use crate::model::{JointKind, Robot};
use crate::scalar::Real;
use crate::spatial::{lift, ops, Force, ForceT, MotionT, PoseT, Vec3};
use crate::workspace::Workspace;
use nalgebra::{DVector, Vector3};

/// Fills ⁱ⁻¹Mᵢ from q for any scalar (sin and cos of every q first, four angles at a time).
#[inline(always)]
pub(crate) fn local_poses_of<T: Real>(
    robot: &Robot,
    q: &[T],
    sin_q: &mut [T],
    cos_q: &mut [T],
    li_m_i: &mut [PoseT<T>],
) {
    let n = robot.n();
    let q = &q[..n];
    T::sin_cos_slice(q, sin_q, cos_q);
    let (sin_q, cos_q, li_m_i) = (&sin_q[..n], &cos_q[..n], &mut li_m_i[..n]);
    for (i, joint) in robot.joints.iter().enumerate() {
        li_m_i[i] = joint.local_pose_sin_cos(q[i], sin_q[i], cos_q[i]);
    }
}

dispatched! {
    /// Fills ⁱ⁻¹Mᵢ only (what the body-frame recursions need).
    pub(crate) fn local_poses_unchecked(robot: &Robot, ws: &mut Workspace, q: &[f64]) {
        let Workspace { sin_q, cos_q, li_m_i, .. } = ws;
        view!(q, sin_q, cos_q, li_m_i);
        local_poses_of(robot, q, sin_q, cos_q, li_m_i);
    }
}

dispatched! {
    /// Fills ⁰Mᵢ from the ⁱ⁻¹Mᵢ already in `ws`.
    pub(crate) fn world_poses_from_local(robot: &Robot, ws: &mut Workspace) {
        for (i, joint) in robot.joints.iter().enumerate() {
            ws.o_m_i[i] = match joint.parent {
                Some(p) => ws.o_m_i[p].mul_shaped(&ws.li_m_i[i], joint.rotation),
                None => ws.li_m_i[i],
            };
        }
    }
}

/// The forward pass of the RNEA for any scalar: vᵢ, aᵢ and fᵢ = Iᵢaᵢ + vᵢ ×* Iᵢvᵢ of every
/// body in its joint frame, from the local poses ⁱ⁻¹Mᵢ; the base accelerates at −`gravity`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn rnea_forward<T: Real>(
    robot: &Robot,
    li_m_i: &[PoseT<T>],
    qd: &[T],
    qdd: &[T],
    gravity: &Vec3,
    v: &mut [MotionT<T>],
    a: &mut [MotionT<T>],
    f: &mut [ForceT<T>],
) {
    rnea_forward_from(robot, li_m_i, qd, qdd, Root::Fixed(gravity), v, a, f);
}

/// What the root joints are mounted on: the fixed base (accelerating at −g, the gravity
/// field as a base acceleration), or a moving body of velocity v₀ and acceleration a₀ (its
/// own frame, a₀ with −g already in it): a floating base.
#[derive(Clone, Copy)]
pub(crate) enum Root<'a, T> {
    Fixed(&'a Vec3),
    Moving(&'a MotionT<T>, &'a MotionT<T>),
}

/// [`rnea_forward`] with the root joints mounted on `root`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn rnea_forward_from<T: Real>(
    robot: &Robot,
    li_m_i: &[PoseT<T>],
    qd: &[T],
    qdd: &[T],
    root: Root<'_, T>,
    v: &mut [MotionT<T>],
    a: &mut [MotionT<T>],
    f: &mut [ForceT<T>],
) {
    let n = robot.n();
    let (li_m_i, qd, qdd) = (&li_m_i[..n], &qd[..n], &qdd[..n]);
    let (v, a, f) = (&mut v[..n], &mut a[..n], &mut f[..n]);
    let a0 = match root {
        Root::Fixed(gravity) => MotionT::new(Vector3::zeros(), -lift::<T>(gravity)),
        Root::Moving(_, a0) => *a0,
    };
    for (i, joint) in robot.joints.iter().enumerate() {
        let li = &li_m_i[i];
        let vj = joint.subspace_times(qd[i]);
        let aj = joint.subspace_times(qdd[i]);
        let (vi, ai) = match joint.parent {
            Some(p) => {
                let vi = li.inv_act_motion_shaped(joint.rotation, &v[p]) + vj;
                let ai = li.inv_act_motion_shaped(joint.rotation, &a[p])
                    + aj
                    + joint.cross_s(&vi, qd[i]);
                (vi, ai)
            }
            None => match root {
                Root::Fixed(_) => (vj, li.inv_act_motion_shaped(joint.rotation, &a0) + aj),
                // A root joint on a moving body: as on a parent, from its v₀ and a₀.
                Root::Moving(v0, _) => {
                    let vi = li.inv_act_motion_shaped(joint.rotation, v0) + vj;
                    let ai = li.inv_act_motion_shaped(joint.rotation, &a0)
                        + aj
                        + joint.cross_s(&vi, qd[i]);
                    (vi, ai)
                }
            },
        };
        let inertia = &joint.inertia;
        let iv = inertia.mul_motion_of(&vi);
        f[i] = inertia.mul_motion_of(&ai) + vi.cross_force(&iv);
        v[i] = vi;
        a[i] = ai;
    }
}

/// The backward pass of the RNEA for any scalar: τᵢ = Sᵢᵀfᵢ + G²ᵢJmᵢ q̈ᵢ and
/// f_λ += λXᵢ* fᵢ.
#[inline(always)]
pub(crate) fn rnea_backward<T: Real>(
    robot: &Robot,
    li_m_i: &[PoseT<T>],
    qdd: &[T],
    f: &mut [ForceT<T>],
    tau: &mut [T],
) {
    let n = robot.n();
    let (li_m_i, qdd, f, tau) = (&li_m_i[..n], &qdd[..n], &mut f[..n], &mut tau[..n]);
    for i in (0..n).rev() {
        let joint = &robot.joints[i];
        tau[i] = joint.s_dot(&f[i]) + qdd[i] * joint.armature();
        if let Some(p) = joint.parent {
            let fp = li_m_i[i].act_force_shaped(joint.rotation, &f[i]);
            f[p] += fp;
        }
    }
}

dispatched! {
    /// The RNEA recursions with the local poses already in `ws`; `gravity` replaces the
    /// robot's (zero for the velocity-product terms alone). `f_tip` needs ⁰Mᵢ in `ws`.
    pub(crate) fn rnea_passes(
        robot: &Robot,
        ws: &mut Workspace,
        qd: &[f64],
        qdd: &[f64],
        gravity: &Vec3,
        f_tip: Option<&[f64; 6]>,
    ) {
        // Computed with f64 in both copies. These passes are short products chained from
        // body to body, so their time is the chain's latency, and a fused multiply-add
        // lengthens a chain wherever the CPU's separate add is faster than its FMA (as on
        // the Sapphire Rapids Xeon it was measured on: one call 2–12 % slower fused, where
        // the other kernels, with more independent work per body, ran 5–20 % faster).
        rnea_forward(robot, &ws.li_m_i, qd, qdd, gravity, &mut ws.v, &mut ws.a, &mut ws.f);
        if let Some(w) = f_tip {
            apply_tool_wrench(robot, ws, w);
        }
        rnea_backward(robot, &ws.li_m_i, qdd, &mut ws.f, ws.tau.as_mut_slice());
    }
}

dispatched! {
    /// The RNEA on four states at once: reads `lw.q`, `lw.qd`, `lw.qdd`, fills `lw.tau`.
    pub(crate) fn rnea_lanes(robot: &Robot, lw: &mut LaneWorkspace) {
        {
            let LaneWorkspace { q, sin_q, cos_q, li_m_i, .. } = &mut *lw;
            view!(q, sin_q, cos_q, li_m_i);
            local_poses_of(robot, q, sin_q, cos_q, li_m_i);
        }
        // Unfused, as in rnea_passes (and so with its results, state by state).
        rnea_forward(robot, &lw.li_m_i, &lw.qd, &lw.qdd, &robot.gravity, &mut lw.v, &mut lw.a, &mut lw.f);
        rnea_backward(robot, &lw.li_m_i, &lw.qdd, &mut lw.f, &mut lw.tau);
    }
}

/// The tool exerts the wrench F = [f; m] (base frame, moment about the tool point) on its
/// environment, so the environment pushes back with −F: the body carrying the tool must
/// transmit F in addition, which adds JᵀF to τ.
fn apply_tool_wrench(robot: &Robot, ws: &mut Workspace, w: &[f64; 6]) {
    let Some(body) = robot.links[robot.tool_link].joint else {
        return;
    };
    let p = target_pose(robot, ws, None).trans;
    let f = Vec3::new(w[0], w[1], w[2]);
    let m = Vec3::new(w[3], w[4], w[5]);
    let world = Force::new(m + p.cross(&f), f);
    let local = ws.o_m_i[body].inv_act_force(&world);
    ws.f[body] += local;
}

/// τ = RNEA(q, q̇, q̈) with an optional tool wrench `f_tip` = [f; m] in the base frame
/// (the wrench the tool exerts on its environment). Fills `ws.tau`.
///
/// ```
/// use robodyn::{models, Workspace, algorithms::rnea::rnea};
/// let arm = models::two_link(1.0, 1.0, 1.0, 1.0, [0.0, 0.0]).unwrap();
/// let mut ws = Workspace::new(&arm);
/// // Holding the arm straight out against gravity (0, −9.81, 0): τ₁ = (½m₁ + m₂)gl + ½m₂gl.
/// let tau = rnea(&arm, &mut ws, &[0.0, 0.0], &[0.0; 2], &[0.0; 2], None).unwrap();
/// assert!((tau[0] - 2.0 * 9.81).abs() < 1e-12 && (tau[1] - 0.5 * 9.81).abs() < 1e-12);
/// ```
pub fn rnea<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    f_tip: Option<&[f64; 6]>,
) -> Result<&'w DVector<f64>> {
    if let Some(c) = robot.coupled() {
        return crate::model::mimic::rnea(robot, c, ws, q, qd, qdd, f_tip);
    }
    check_workspace(robot, ws)?;
    let n = robot.n();
    check_vector("q", q, n)?;
    check_vector("qd", qd, n)?;
    check_vector("qdd", qdd, n)?;
    if let Some(w) = f_tip {
        check_finite("f_tip", w)?;
        robot.target_link(None)?;
    }
    local_poses_unchecked(robot, ws, q);
    if f_tip.is_some() {
        world_poses_from_local(robot, ws);
    }
    rnea_passes(robot, ws, qd, qdd, &robot.gravity, f_tip);
    if !all_finite(ws.tau.as_slice()) {
        let f = f_tip.map_or(&[][..], |w| &w[..]);
        let inputs = [("q", q), ("qd", qd), ("qdd", qdd), ("f_tip", f)];
        return Err(overflow_error("inverse_dynamics", &inputs));
    }
    Ok(&ws.tau)
}

/// The bias torques C(q, q̇) q̇ + G(q): RNEA at q̈ = 0.
pub fn bias_torques<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
) -> Result<&'w DVector<f64>> {
    let zeros = std::mem::take(&mut ws.tmp_n[0]);
    let mut z = zeros;
    z.as_mut_slice().fill(0.0);
    let r = rnea(robot, ws, q, qd, z.as_slice(), None).map(|_| ());
    ws.tmp_n[0] = z;
    r?;
    Ok(&ws.tau)
}

/// G(q), the torques that hold the robot still against gravity, from the joint poses alone
/// (RNEA at q̇ = q̈ = 0 reduced to statics). With Mⱼ the mass of the subtree of joint j and
/// cⱼ its centre of mass (base frame), gravity exerts the wrench (Mⱼcⱼ × g, Mⱼg) about the
/// base origin; the joint balances it: a revolute joint with axis aⱼ through pⱼ carries
/// Gⱼ = −aⱼ·(Mⱼ(cⱼ − pⱼ) × g), a prismatic one Gⱼ = −Mⱼ aⱼ·g.
pub fn gravity_torques<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
) -> Result<&'w DVector<f64>> {
    if let Some(c) = robot.coupled() {
        return crate::model::mimic::gravity_torques(robot, c, ws, q);
    }
    check_workspace(robot, ws)?;
    check_vector("q", q, robot.n())?;
    gravity_kernel(robot, ws, q);
    check_output("gravity_torques", ws.tau.as_slice(), &[("q", q)])?;
    Ok(&ws.tau)
}

/// The passes of [`gravity_torques`] for any scalar: the joint poses ⁰Mᵢ, then the
/// subtrees' masses Mⱼ (model constants, `f64`) and first moments Mⱼcⱼ summed towards the
/// root while each joint balances its subtree's weight. Fills `tau`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn gravity_of<T: Real>(
    robot: &Robot,
    q: &[T],
    o_m_i: &mut [PoseT<T>],
    sin_q: &mut [T],
    cos_q: &mut [T],
    subtree_mass: &mut [f64],
    subtree_moment: &mut [Vector3<T>],
    tau: &mut [T],
) {
    gravity_in(
        robot,
        &lift(&robot.gravity),
        q,
        o_m_i,
        sin_q,
        cos_q,
        subtree_mass,
        subtree_moment,
        tau,
    );
}

/// [`gravity_of`] with the gravity vector `g` (base frame, one per state) in place of the
/// robot's.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn gravity_in<T: Real>(
    robot: &Robot,
    g: &Vector3<T>,
    q: &[T],
    o_m_i: &mut [PoseT<T>],
    sin_q: &mut [T],
    cos_q: &mut [T],
    subtree_mass: &mut [f64],
    subtree_moment: &mut [Vector3<T>],
    tau: &mut [T],
) {
    let n = robot.n();
    joint_poses_then(robot, q, o_m_i, sin_q, cos_q, |_, _| {});
    let (o_m_i, tau) = (&o_m_i[..n], &mut tau[..n]);
    let (subtree_mass, subtree_moment) = (&mut subtree_mass[..n], &mut subtree_moment[..n]);
    for (i, joint) in robot.joints.iter().enumerate() {
        let m = joint.inertia.mass;
        let oi = &o_m_i[i];
        let c = ops::add(&ops::mv_fx(&oi.rot, &joint.com), &oi.trans);
        subtree_mass[i] = m;
        subtree_moment[i] = ops::scale(&c, T::splat(m));
    }
    for i in (0..n).rev() {
        let joint = &robot.joints[i];
        let (m, mc) = (subtree_mass[i], subtree_moment[i]);
        let oi = &o_m_i[i];
        let axis = joint.axis_in(oi);
        // −a·(x × g) = a·(g × x), with x = Mⱼ(cⱼ − pⱼ).
        tau[i] = match joint.kind {
            JointKind::Revolute => {
                let x = ops::sub(&mc, &ops::scale(&oi.trans, T::splat(m)));
                ops::dot(&axis, &ops::cross(g, &x))
            }
            JointKind::Prismatic => ops::dot(g, &axis) * -m,
        };
        if let Some(p) = joint.parent {
            subtree_mass[p] += m;
            subtree_moment[p] = ops::add(&subtree_moment[p], &mc);
        }
    }
}

dispatched! {
    /// The passes of [`gravity_torques`], without checks; fills `ws.tau`.
    fn gravity_kernel(robot: &Robot, ws: &mut Workspace, q: &[f64]) {
        let Workspace {
            o_m_i,
            sin_q,
            cos_q,
            subtree_mass,
            subtree_moment,
            tau,
            ..
        } = ws;
        let tau = tau.as_mut_slice();
        view!(q, o_m_i, sin_q, cos_q, subtree_moment, tau);
        gravity_of(robot, q, o_m_i, sin_q, cos_q, subtree_mass, subtree_moment, tau);
    }
}

dispatched! {
    /// G(q) on four states at once: reads `lw.q`, fills `lw.tau`.
    pub(crate) fn gravity_lanes(robot: &Robot, lw: &mut LaneWorkspace) {
        let LaneWorkspace {
            q,
            o_m_i,
            sin_q,
            cos_q,
            subtree_mass,
            subtree_moment,
            tau,
            ..
        } = lw;
        view!(q, o_m_i, sin_q, cos_q, subtree_moment, tau);
        gravity_of(robot, q, o_m_i, sin_q, cos_q, subtree_mass, subtree_moment, tau);
    }
}

pub(crate) fn parse_wrench(argument: &str, w: Option<&[f64]>) -> Result<Option<[f64; 6]>> {
    match w {
        None => Ok(None),
        Some(w) if w.len() == 6 => {
            check_finite(argument, w)?;
            Ok(Some([w[0], w[1], w[2], w[3], w[4], w[5]]))
        }
        Some(w) => Err(Error::shape(
            argument,
            "a wrench of 6 values [fx, fy, fz, mx, my, mz]",
            format!("{} values", w.len()),
        )),
    }
}

impl Robot {
    /// τ = H(q)q̈ + C(q,q̇)q̇ + G(q) + JᵀF by Newton–Euler; `f_tip` is the wrench F = [f; m]
    /// (base frame, about the tool point) that the tool exerts on its environment.
    pub fn inverse_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        f_tip: Option<&[f64]>,
    ) -> Result<DVector<f64>> {
        let w = parse_wrench("f_tip", f_tip)?;
        let mut ws = Workspace::new(self);
        Ok(rnea(self, &mut ws, q, qd, qdd, w.as_ref())?.clone())
    }

    /// G(q), the joint torques that hold the robot still against gravity.
    pub fn gravity_torques(&self, q: &[f64]) -> Result<DVector<f64>> {
        let mut ws = Workspace::new(self);
        let g = gravity_torques(self, &mut ws, q)?.clone();
        check_output("gravity_torques", g.as_slice(), &[("q", q)])?;
        Ok(g)
    }

    /// C(q,q̇)q̇ + G(q).
    pub fn bias_torques(&self, q: &[f64], qd: &[f64]) -> Result<DVector<f64>> {
        let mut ws = Workspace::new(self);
        let b = bias_torques(self, &mut ws, q, qd)?.clone();
        check_output("bias_torques", b.as_slice(), &[("q", q), ("qd", qd)])?;
        Ok(b)
    }
}
