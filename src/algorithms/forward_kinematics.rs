//! Forward kinematics: the pose of every joint frame and link frame.
//!
//! ⁰Mᵢ = ⁰M_λ(i) · ᵖMᵢ(qᵢ), with ᵖMᵢ(qᵢ) = placementᵢ · exp(Sᵢ qᵢ) and λ(i) the parent of
//! i; for a DH chain this is T⁰ᵢ = A₁A₂⋯Aᵢ (Paul 1981; "Robotics, Chapter 4: Dynamic Analysis and Forces").

use super::check_workspace;
use crate::dispatch::{dispatched, view};
use crate::error::{check_output, overflow_error};
use crate::error::{check_vector, Result};
use crate::model::Robot;
use crate::scalar::Real;
use crate::spatial::{Mat4, Pose, PoseT};
use crate::workspace::Workspace;

dispatched! {
    /// Fills ⁰Mᵢ of every joint frame (no input checks).
    pub(crate) fn joint_poses_unchecked(robot: &Robot, ws: &mut Workspace, q: &[f64]) {
        let Workspace {
            o_m_i,
            sin_q,
            cos_q,
            ..
        } = ws;
        view!(q, o_m_i, sin_q, cos_q);
        joint_poses_then(robot, q, o_m_i, sin_q, cos_q, |_, _| {});
    }
}

/// The forward pass of [`joint_poses_unchecked`], calling `visit(i, ⁰Mᵢ)` as each joint
/// pose is produced, so that algorithms needing per-joint base-frame quantities compute
/// them while the pose is still in registers.
///
/// Generic over the scalar (one state or a lane of several). sin qᵢ and cos qᵢ are computed for all joints first (four angles at a time); the pose
/// of the previous joint is carried in registers, so a serial chain never reloads the pose
/// it has just stored. The local poses ⁱ⁻¹Mᵢ are composed in registers and not stored (the
/// body-frame recursions that need them compute them).
#[inline(always)]
pub(crate) fn joint_poses_then<T: Real>(
    robot: &Robot,
    q: &[T],
    o_m_i: &mut [PoseT<T>],
    sin_q: &mut [T],
    cos_q: &mut [T],
    mut visit: impl FnMut(usize, &PoseT<T>),
) {
    let n = robot.n();
    let q = &q[..n];
    T::sin_cos_slice(q, sin_q, cos_q);
    let o_m_i = &mut o_m_i[..n];
    let (sin_q, cos_q) = (&sin_q[..n], &cos_q[..n]);
    let mut previous = PoseT::IDENTITY;
    for (i, joint) in robot.joints.iter().enumerate() {
        let li = joint.local_pose_sin_cos(q[i], sin_q[i], cos_q[i]);
        let oi = match joint.parent {
            // Parents precede their children, so p < i.
            Some(p) if p + 1 == i => previous.mul_shaped(&li, joint.rotation),
            Some(p) => o_m_i[p].mul_shaped(&li, joint.rotation),
            None => li,
        };
        visit(i, &oi);
        o_m_i[i] = oi;
        previous = oi;
    }
}

/// Pose of link `l` in the base frame, from the joint poses already in `ws`.
#[inline]
pub(crate) fn link_pose_from_joints(robot: &Robot, ws: &Workspace, l: usize) -> Pose {
    let link = &robot.links[l];
    match link.joint {
        Some(j) => ws.o_m_i[j] * link.placement,
        None => link.placement,
    }
}

/// ⁰Mᵢ of every joint frame (Pinocchio's `forwardKinematics`). Fills `ws.o_m_i`.
pub fn joint_poses<'w>(robot: &Robot, ws: &'w mut Workspace, q: &[f64]) -> Result<&'w [Pose]> {
    check_workspace(robot, ws)?;
    check_vector("q", q, robot.n())?;
    joint_poses_unchecked(robot, ws, q);
    check_poses("joint_poses", &ws.o_m_i, q)?;
    Ok(&ws.o_m_i)
}

/// ⁰Mₗ of every link frame, in the order of [`Robot::link_names`]. Fills `ws.o_m_l`.
pub fn link_poses<'w>(robot: &Robot, ws: &'w mut Workspace, q: &[f64]) -> Result<&'w [Pose]> {
    if let Some(c) = robot.coupled() {
        return crate::model::mimic::link_poses(robot, c, ws, q);
    }
    check_workspace(robot, ws)?;
    check_vector("q", q, robot.n())?;
    joint_poses_unchecked(robot, ws, q);
    for l in 0..robot.links.len() {
        ws.o_m_l[l] = link_pose_from_joints(robot, ws, l);
    }
    check_poses("link_poses", &ws.o_m_l, q)?;
    Ok(&ws.o_m_l)
}

/// The pose of the tool (`link = None`) or of link `link` in the base frame.
pub fn frame_pose(
    robot: &Robot,
    ws: &mut Workspace,
    q: &[f64],
    link: Option<usize>,
) -> Result<Pose> {
    if let Some(c) = robot.coupled() {
        return crate::model::mimic::frame_pose(robot, c, ws, q, link);
    }
    check_workspace(robot, ws)?;
    check_vector("q", q, robot.n())?;
    robot.target_link(link)?;
    joint_poses_unchecked(robot, ws, q);
    let pose = target_pose(robot, ws, link);
    check_poses("forward_kinematics", std::slice::from_ref(&pose), q)?;
    Ok(pose)
}

/// The poses' finiteness (a prismatic joint far out can overflow), naming the input. Only
/// the translations are read: the rotations are products of the model's orthonormal
/// placements (checked when the model is built) and rotations by finite angles, so their
/// entries stay within ±1 (to rounding) and cannot overflow; a translation can.
fn check_poses(output: &str, poses: &[Pose], q: &[f64]) -> Result<()> {
    #[allow(clippy::eq_op)] // x − x is 0 for a finite x, NaN otherwise
    let spread: f64 = poses
        .iter()
        .map(|p| (p.trans.x - p.trans.x) + (p.trans.y - p.trans.y) + (p.trans.z - p.trans.z))
        .sum();
    if spread == 0.0 {
        Ok(())
    } else {
        Err(overflow_error(output, &[("q", q)]))
    }
}

/// The pose of the tool or a link from the joint poses already in `ws`.
#[inline]
pub(crate) fn target_pose(robot: &Robot, ws: &Workspace, link: Option<usize>) -> Pose {
    match link {
        Some(l) => link_pose_from_joints(robot, ws, l),
        None => link_pose_from_joints(robot, ws, robot.tool_link) * robot.tool,
    }
}

impl Robot {
    /// The 4×4 pose of the tool (or of the named link) in the base frame, T⁰ₙ·T_tool.
    pub fn forward_kinematics(&self, q: &[f64], link: Option<&str>) -> Result<Mat4> {
        let l = link.map(|name| self.link_index("link", name)).transpose()?;
        let mut ws = Workspace::new(self);
        let t = frame_pose(self, &mut ws, q, l)?.to_homogeneous();
        check_output("forward_kinematics", t.as_slice(), &[("q", q)])?;
        Ok(t)
    }

    /// T⁰ₗ of every link frame, in the order of [`Robot::link_names`].
    pub fn link_poses(&self, q: &[f64]) -> Result<Vec<Mat4>> {
        let mut ws = Workspace::new(self);
        let poses: Vec<Mat4> = link_poses(self, &mut ws, q)?
            .iter()
            .map(Pose::to_homogeneous)
            .collect();
        for t in &poses {
            check_output("link_poses", t.as_slice(), &[("q", q)])?;
        }
        Ok(poses)
    }
}
