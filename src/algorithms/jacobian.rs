//! The geometric Jacobian (the Jacobian formulation of the course chapter "Robotics,
//! Chapter 4: Dynamic Analysis and Forces"; Siciliano et al. 2009, §3.1).
//!
//! Column i of J = [J_P; J_O] for a point p on the tool or a link, in the base frame:
//! revolute [zᵢ × (p − oᵢ); zᵢ], prismatic [zᵢ; 0], for the joints i on the path from the
//! base to the body that carries p, zero for the others (zᵢ, oᵢ: joint i's axis and origin).

use super::check_workspace;
use super::forward_kinematics::{joint_poses_unchecked, target_pose};
use crate::dispatch::dispatched;
use crate::error::check_output;
use crate::error::{check_vector, Error, Result};
use crate::model::{JointKind, Robot};
use crate::spatial::{Mat3, Vec3};
use crate::workspace::Workspace;
use nalgebra::DMatrix;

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

dispatched! {
    /// Writes into `out` (6×n) the Jacobian of the point `p` (base frame) carried by the body
    /// of joint `body`, with rows rotated by `rot_t` (the identity for base-frame rows), from
    /// the joint poses in `ws`.
    pub(crate) fn point_jacobian_into(
        robot: &Robot,
        ws: &Workspace,
        body: Option<usize>,
        p: &Vec3,
        rot_t: Option<&Mat3>,
        out: &mut DMatrix<f64>,
    ) {
        out.as_mut_slice().fill(0.0);
        let mut j = body;
        while let Some(i) = j {
            let joint = &robot.joints[i];
            let m = &ws.o_m_i[i];
            let z = joint.axis_in(m);
            let (mut lin, mut ang) = match joint.kind {
                JointKind::Revolute => (z.cross(&(p - m.trans)), z),
                JointKind::Prismatic => (z, Vec3::zeros()),
            };
            if let Some(r) = rot_t {
                lin = r * lin;
                ang = r * ang;
            }
            out.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
            out.fixed_view_mut::<3, 1>(3, i).copy_from(&ang);
            j = joint.parent;
        }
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
    check_workspace(robot, ws)?;
    check_vector("q", q, robot.n())?;
    let target = robot.target_link(link)?;
    joint_poses_unchecked(robot, ws, q);
    let pose = target_pose(robot, ws, link);
    let body = robot.links[target].joint;
    let rot_t = pose.rot.transpose();
    let rot = match frame {
        JacobianFrame::Base => None,
        JacobianFrame::Tool => Some(&rot_t),
    };
    let mut out = std::mem::replace(&mut ws.jacobian, DMatrix::zeros(0, 0));
    point_jacobian_into(robot, ws, body, &pose.trans, rot, &mut out);
    ws.jacobian = out;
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
        let mut ws = Workspace::new(self);
        let j = jacobian(self, &mut ws, q, l, frame)?.clone();
        check_output("jacobian", j.as_slice(), &[("q", q)])?;
        Ok(j)
    }

    /// The centre-of-mass Jacobians [J_P⁽ⁱ⁾; J_O⁽ⁱ⁾] of every body, in the base frame.
    pub fn com_jacobians(&self, q: &[f64]) -> Result<Vec<DMatrix<f64>>> {
        let mut ws = Workspace::new(self);
        let all = com_jacobians(self, &mut ws, q)?;
        for j in &all {
            check_output("com_jacobians", j.as_slice(), &[("q", q)])?;
        }
        Ok(all)
    }
}
