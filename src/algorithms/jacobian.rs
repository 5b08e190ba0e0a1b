//! The geometric Jacobian (the Jacobian formulation of the course chapter "Robotics,
//! Chapter 4: Dynamic Analysis and Forces"; Siciliano et al. 2009, §3.1).
//!
//! Column i of J = [J_P; J_O] for a point p on the tool or a link, in the base frame:
//! revolute [zᵢ × (p − oᵢ); zᵢ], prismatic [zᵢ; 0], for the joints i on the path from the
//! base to the body that carries p, zero for the others (zᵢ, oᵢ: joint i's axis and origin).

use super::check_workspace;
use super::forward_kinematics::{joint_poses_then, joint_poses_unchecked};
use crate::dispatch::{dispatched, view};
use crate::error::check_output;
use crate::error::{check_vector, Error, Result};
use crate::lanes::LaneWorkspace;
use crate::model::{JointKind, Robot};
use crate::scalar::Real;
use crate::spatial::{ops, Mat3, PoseT, Vec3};
use crate::workspace::Workspace;
use nalgebra::{DMatrix, Matrix3, Vector3};

/// Frame in which a Jacobian's rows are expressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum JacobianFrame {
    /// v and ω in the base frame.
    Base,
    /// v and ω in the axes of the target frame (the tool or the link).
    Tool,
}

impl JacobianFrame {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "base" | "world" => Ok(JacobianFrame::Base),
            "tool" | "local" | "link" => Ok(JacobianFrame::Tool),
            other => Err(Error::invalid(
                "frame",
                "\"base\" or \"tool\"",
                format!("{other:?}"),
            )),
        }
    }
}

/// The Jacobian columns of the point `p` (base frame) carried by the body of joint `body`,
/// for any scalar, from the joint poses ⁰Mᵢ: `out` is 6×n column-major (entry (r, c) at
/// r + 6c), its rows rotated by Rᵀ when `rot` is R (tool-frame rows), zero for the joints
/// off the path to the root.
#[inline(always)]
pub(crate) fn point_jacobian_of<T: Real>(
    robot: &Robot,
    o_m_i: &[PoseT<T>],
    body: Option<usize>,
    p: &Vector3<T>,
    rot: Option<&Matrix3<T>>,
    out: &mut [T],
) {
    let n = robot.n();
    let (o_m_i, out) = (&o_m_i[..n], &mut out[..6 * n]);
    out.fill(T::ZERO);
    for i in robot.supporting_joints(body) {
        let joint = &robot.joints[i];
        let m = &o_m_i[i];
        let z = joint.axis_in(m);
        let (mut lin, mut ang) = match joint.kind {
            JointKind::Revolute => (ops::cross(&z, &ops::sub(p, &m.trans)), z),
            JointKind::Prismatic => (z, Vector3::new(T::ZERO, T::ZERO, T::ZERO)),
        };
        if let Some(r) = rot {
            lin = ops::mtv(r, &lin);
            ang = ops::mtv(r, &ang);
        }
        let col = &mut out[6 * i..6 * i + 6];
        col.copy_from_slice(&[lin.x, lin.y, lin.z, ang.x, ang.y, ang.z]);
    }
}

/// The origin of the tool (`link = None`) or of link `link` in the base frame, from the
/// joint poses ⁰Mᵢ: the translation of [`target_pose_of`], with the constant offsets (the
/// link's placement and the tool's) composed in f64 and applied as one point transform.
#[inline(always)]
pub(crate) fn target_point_of<T: Real>(
    robot: &Robot,
    o_m_i: &[PoseT<T>],
    link: Option<usize>,
) -> Vector3<T> {
    let l = &robot.links[link.unwrap_or(robot.tool_link)];
    let local = match link {
        Some(_) => l.placement.trans,
        None => l.placement.act_point(&robot.tool.trans),
    };
    match l.joint {
        Some(j) => {
            let m = &o_m_i[j];
            ops::add(&ops::mv_fx(&m.rot, &local), &m.trans)
        }
        None => crate::spatial::lift(&local),
    }
}

/// The pose of the tool (`link = None`) or of link `link` in the base frame, from the
/// joint poses ⁰Mᵢ, for any scalar (the links' placements are `f64`).
#[inline(always)]
pub(crate) fn target_pose_of<T: Real>(
    robot: &Robot,
    o_m_i: &[PoseT<T>],
    link: Option<usize>,
) -> PoseT<T> {
    let l = &robot.links[link.unwrap_or(robot.tool_link)];
    let pose = match l.joint {
        Some(j) => o_m_i[j].mul_f64(&l.placement),
        None => PoseT::lift(&l.placement),
    };
    match link {
        Some(_) => pose,
        None => pose.mul_f64(&robot.tool),
    }
}

/// The Jacobian of the tool or link `link` for any scalar, from q: fills the joint poses
/// and writes `out` (6×n column-major).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn jacobian_of<T: Real>(
    robot: &Robot,
    q: &[T],
    o_m_i: &mut [PoseT<T>],
    sin_q: &mut [T],
    cos_q: &mut [T],
    link: Option<usize>,
    frame: JacobianFrame,
    out: &mut [T],
) {
    joint_poses_then(robot, q, o_m_i, sin_q, cos_q, |_, _| {});
    let body = robot.links[link.unwrap_or(robot.tool_link)].joint;
    match frame {
        // Base-frame rows need the target's origin only: one point transform.
        JacobianFrame::Base => {
            let p = target_point_of(robot, o_m_i, link);
            point_jacobian_of(robot, o_m_i, body, &p, None, out)
        }
        JacobianFrame::Tool => {
            let pose = target_pose_of(robot, o_m_i, link);
            point_jacobian_of(robot, o_m_i, body, &pose.trans, Some(&pose.rot), out)
        }
    }
}

dispatched! {
    /// Writes into `out` (6×n) the Jacobian of the point `p` (base frame) carried by the body
    /// of joint `body`, with rows rotated by Rᵀ for `rot` = R (`None` for base-frame rows),
    /// from the joint poses in `ws`.
    pub(crate) fn point_jacobian_into(
        robot: &Robot,
        ws: &Workspace,
        body: Option<usize>,
        p: &Vec3,
        rot: Option<&Mat3>,
        out: &mut DMatrix<f64>,
    ) {
        point_jacobian_of(robot, &ws.o_m_i, body, p, rot, out.as_mut_slice());
    }
}

dispatched! {
    /// [`jacobian_of`] on one state, into `ws.jacobian` (no input checks).
    fn jacobian_kernel(robot: &Robot, ws: &mut Workspace, q: &[f64], link: Option<usize>, frame: JacobianFrame) {
        let Workspace { o_m_i, sin_q, cos_q, jacobian, .. } = ws;
        let jacobian = jacobian.as_mut_slice();
        view!(q, o_m_i, sin_q, cos_q, jacobian);
        jacobian_of(robot, q, o_m_i, sin_q, cos_q, link, frame, jacobian);
    }
}

dispatched! {
    /// [`jacobian_of`] on four states at once: reads `lw.q`, fills `lw.jacobian`.
    pub(crate) fn jacobian_lanes(robot: &Robot, lw: &mut LaneWorkspace, link: Option<usize>, frame: JacobianFrame) {
        let LaneWorkspace { q, o_m_i, sin_q, cos_q, jacobian, .. } = lw;
        view!(q, o_m_i, sin_q, cos_q, jacobian);
        jacobian_of(robot, q, o_m_i, sin_q, cos_q, link, frame, jacobian);
    }
}

/// The 6×n geometric Jacobian of the tool (`link = None`) or of link `link`'s origin.
/// Fills `ws.jacobian`.
///
/// ```
/// use robodyn::{models, JacobianFrame, Workspace, algorithms::jacobian::jacobian};
/// let arm = models::two_link(1.0, 1.0, 1.0, 1.0, [0.0, 0.0]).unwrap();
/// let mut ws = Workspace::new(&arm);
/// let j = jacobian(&arm, &mut ws, &[0.0, 0.0], None, JacobianFrame::Base).unwrap();
/// // Stretched along x: the tip moves along y at 2 m/rad and 1 m/rad.
/// assert_eq!((j[(1, 0)], j[(1, 1)]), (2.0, 1.0));
/// ```
pub fn jacobian<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
    link: Option<usize>,
    frame: JacobianFrame,
) -> Result<&'w DMatrix<f64>> {
    if let Some(c) = robot.coupled() {
        return crate::model::mimic::jacobian(robot, c, ws, q, link, frame);
    }
    check_workspace(robot, ws)?;
    check_vector("q", q, robot.n())?;
    robot.target_link(link)?;
    jacobian_kernel(robot, ws, q, link, frame);
    check_output("jacobian", ws.jacobian.as_slice(), &[("q", q)])?;
    Ok(&ws.jacobian)
}

/// The Jacobians J_P⁽ⁱ⁾, J_O⁽ⁱ⁾ (stacked 6×n) of the centre of mass of every body, in the
/// base frame: the quantities of the Lagrangian formulation of Asada & Slotine 1986.
pub fn com_jacobians(robot: &Robot, ws: &mut Workspace, q: &[f64]) -> Result<Vec<DMatrix<f64>>> {
    check_workspace(robot, ws)?;
    check_vector("q", q, robot.n())?;
    joint_poses_unchecked(robot, ws, q);
    let mut all = Vec::with_capacity(robot.n());
    for (i, joint) in robot.joints.iter().enumerate() {
        let p = ws.o_m_i[i].act_point(&joint.inertia.com());
        let mut out = DMatrix::zeros(6, robot.n());
        point_jacobian_into(robot, ws, Some(i), &p, None, &mut out);
        check_output("com_jacobians", out.as_slice(), &[("q", q)])?;
        all.push(out);
    }
    Ok(all)
}

impl Robot {
    /// The geometric Jacobian (6×n, rows [v; ω]) of the tool or of the named link.
    pub fn jacobian(
        &self,
        q: &[f64],
        frame: JacobianFrame,
        link: Option<&str>,
    ) -> Result<DMatrix<f64>> {
        let l = link.map(|name| self.link_index("link", name)).transpose()?;
        Ok(jacobian(self, &mut Workspace::new(self), q, l, frame)?.clone())
    }

    /// The centre-of-mass Jacobians [J_P⁽ⁱ⁾; J_O⁽ⁱ⁾] of every body, in the base frame.
    pub fn com_jacobians(&self, q: &[f64]) -> Result<Vec<DMatrix<f64>>> {
        com_jacobians(self, &mut Workspace::new(self), q)
    }
}
