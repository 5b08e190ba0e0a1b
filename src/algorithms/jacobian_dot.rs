//! The time derivative J̇(q, q̇) of the geometric Jacobian.
//!
//! Column i of J is [zᵢ × (p − oᵢ); zᵢ] for a revolute joint and [zᵢ; 0] for a prismatic
//! one (see [`super::jacobian`]). The axis zᵢ turns with the body that carries it, so
//! żᵢ = ωᵢ × zᵢ, and the points p (the tool point) and oᵢ (joint i's origin) move at
//! ṗ and ȯᵢ, so that (Siciliano et al. 2009, §3.1; Featherstone 2008, §8.1 for the
//! velocity recursion):
//!
//! ```text
//! revolute:   J̇ᵢ = [ żᵢ × (p − oᵢ) + zᵢ × (ṗ − ȯᵢ) ;  żᵢ ]
//! prismatic:  J̇ᵢ = [ żᵢ ; 0 ]
//! ```
//!
//! One forward pass gives every body's angular velocity ωᵢ and the velocity ȯᵢ of its
//! joint origin, in the base frame:
//!
//! ```text
//! ωᵢ = ω_λ + zᵢ q̇ᵢ (revolute),   ȯᵢ = ȯ_λ + ω_λ × (oᵢ − o_λ) + zᵢ q̇ᵢ (prismatic),
//! ```
//!
//! λ the parent of i, and ṗ = ȯ_b + ω_b × (p − o_b) for the body b that carries p. In the
//! tool frame (J_tool = diag(Rᵀ, Rᵀ)·J), J̇_tool = diag(Rᵀ, Rᵀ)·(J̇ − ω_b × J), the cross
//! product taken with both halves of every column. J̇q̇ is the acceleration of the tool
//! point at q̈ = 0 (see [`super::tool_acceleration`]).

use super::check_workspace;
use super::forward_kinematics::{joint_poses_unchecked, target_pose};
use super::jacobian::{point_jacobian_of, JacobianFrame};
use crate::dispatch::dispatched;
use crate::error::{check_output, check_vector, Result};
use crate::model::{JointKind, Robot};
use crate::spatial::{Mat3, Motion, Vec3};
use crate::workspace::Workspace;
use nalgebra::DMatrix;

dispatched! {
    /// Fills `ws.o_vel[i]` = (ωᵢ, ȯᵢ) for every joint, base frame, from the joint poses
    /// in `ws` (no input checks).
    pub(crate) fn base_velocities_unchecked(robot: &Robot, ws: &mut Workspace, qd: &[f64]) {
        let n = robot.n();
        let qd = &qd[..n];
        for (i, joint) in robot.joints.iter().enumerate() {
            let m = &ws.o_m_i[i];
            let z = joint.axis_in(m);
            let (mut w, mut v) = match joint.parent {
                Some(p) => {
                    let vp = &ws.o_vel[p];
                    (vp.ang, vp.lin + vp.ang.cross(&(m.trans - ws.o_m_i[p].trans)))
                }
                None => (Vec3::zeros(), Vec3::zeros()),
            };
            match joint.kind {
                JointKind::Revolute => w += z * qd[i],
                JointKind::Prismatic => v += z * qd[i],
            }
            ws.o_vel[i] = Motion::new(w, v);
        }
    }
}

dispatched! {
    /// Writes the base-frame J̇ (6×n) of the point `p` carried by the body of joint `body`
    /// into `out`, from the poses and base-frame velocities in `ws`: the time derivative of
    /// each column of [`point_jacobian_of`], walking the same ancestors.
    fn jacobian_dot_into(
        robot: &Robot,
        ws: &Workspace,
        body: Option<usize>,
        p: &Vec3,
        out: &mut DMatrix<f64>,
    ) {
        out.as_mut_slice().fill(0.0);
        let Some(b) = body else { return };
        let vb = &ws.o_vel[b];
        let p_dot = vb.lin + vb.ang.cross(&(p - ws.o_m_i[b].trans));
        for i in robot.supporting_joints(body) {
            let joint = &robot.joints[i];
            let m = &ws.o_m_i[i];
            let z = joint.axis_in(m);
            let vi = &ws.o_vel[i];
            let z_dot = vi.ang.cross(&z);
            let (lin, ang) = match joint.kind {
                JointKind::Revolute => {
                    let r = p - m.trans;
                    (z_dot.cross(&r) + z.cross(&(p_dot - vi.lin)), z_dot)
                }
                JointKind::Prismatic => (z_dot, Vec3::zeros()),
            };
            out.fixed_view_mut::<3, 1>(0, i).copy_from(&lin);
            out.fixed_view_mut::<3, 1>(3, i).copy_from(&ang);
        }
    }
}

/// Turns base-frame J̇ into tool-frame rows: J̇_tool = diag(Rᵀ, Rᵀ)·(J̇ − ω_b × J), column
/// by column and half by half, with J the base-frame Jacobian (6×n column-major).
fn to_tool_rows(jd: &mut DMatrix<f64>, jac: &[f64], w_b: &Vec3, rot_t: &Mat3) {
    for (c, col) in jac.chunks_exact(6).enumerate() {
        for h in [0, 3] {
            let x = Vec3::new(col[h], col[h + 1], col[h + 2]);
            let d: Vec3 = jd.fixed_view::<3, 1>(h, c).into();
            jd.fixed_view_mut::<3, 1>(h, c)
                .copy_from(&(rot_t * (d - w_b.cross(&x))));
        }
    }
}

/// J̇(q, q̇), the 6×n time derivative of the geometric Jacobian of the tool (`link = None`)
/// or of link `link`'s origin, rows [v̇; ω̇]-wise as in [`super::jacobian::jacobian`], in the
/// base frame or the target's axes. Fills `ws.jacobian_dot` (and, for tool-frame rows,
/// `ws.jacobian` with the base-frame J).
///
/// Pinocchio computes the same matrix with `getFrameJacobianTimeVariation` in its
/// `LOCAL_WORLD_ALIGNED` frame (Carpentier & Mansard 2018).
///
/// ```
/// use robodyn::{models, JacobianFrame, Workspace, algorithms::jacobian_dot::jacobian_dot};
/// let arm = models::two_link(1.0, 1.0, 1.0, 1.0, [0.0, 0.0]).unwrap();
/// let mut ws = Workspace::new(&arm);
/// // Stretched along x, turning at 1 rad/s about the shoulder: the tip's velocity
/// // (0, 2, 0) turns towards −x at 1 rad/s, so J̇q̇ = (−2, 0, 0), the centripetal term.
/// let jd = jacobian_dot(&arm, &mut ws, &[0.0, 0.0], &[1.0, 0.0], None, JacobianFrame::Base)
///     .unwrap();
/// assert!((jd[(0, 0)] + 2.0).abs() < 1e-12 && (jd[(0, 1)] + 1.0).abs() < 1e-12);
/// ```
pub fn jacobian_dot<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
    link: Option<usize>,
    frame: JacobianFrame,
) -> Result<&'w DMatrix<f64>> {
    check_workspace(robot, ws)?;
    check_vector("q", q, robot.n())?;
    check_vector("qd", qd, robot.n())?;
    let target = robot.target_link(link)?;
    joint_poses_unchecked(robot, ws, q);
    base_velocities_unchecked(robot, ws, qd);
    let pose = target_pose(robot, ws, link);
    let body = robot.links[target].joint;
    let mut out = std::mem::replace(&mut ws.jacobian_dot, DMatrix::zeros(0, 0));
    jacobian_dot_into(robot, ws, body, &pose.trans, &mut out);
    if let (JacobianFrame::Tool, Some(b)) = (frame, body) {
        // The base-frame J (into ws.jacobian) for the rotation of the rows.
        let Workspace {
            o_m_i, jacobian, ..
        } = ws;
        point_jacobian_of(
            robot,
            o_m_i,
            body,
            &pose.trans,
            None,
            jacobian.as_mut_slice(),
        );
        to_tool_rows(
            &mut out,
            jacobian.as_slice(),
            &ws.o_vel[b].ang,
            &pose.rot.transpose(),
        );
    }
    ws.jacobian_dot = out;
    check_output(
        "jacobian_dot",
        ws.jacobian_dot.as_slice(),
        &[("q", q), ("qd", qd)],
    )?;
    Ok(&ws.jacobian_dot)
}

/// J̇ for every row of the row-major N×n arrays `q` and `qd`, into `out` (N×6×n, each
/// matrix row-major), in parallel over rows.
pub fn jacobian_dot_batch(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    link: Option<usize>,
    frame: JacobianFrame,
    out: &mut [f64],
) -> Result<()> {
    if robot.coupled().is_some() {
        return Err(crate::model::mimic::unsupported());
    }
    let n = robot.n();
    let rows = crate::batch::batch_rows("q", q, n, None)?;
    crate::batch::batch_rows("qd", qd, n, Some(rows))?;
    crate::batch::batch_rows("out", out, 6 * n, Some(rows))?;
    robot.target_link(link)?;
    crate::batch::run_rows(robot, rows, 6 * n, out, &|ws, k, o| {
        let row = |x| crate::batch::row(x, n, k);
        let jd = jacobian_dot(robot, ws, row(q), row(qd), link, frame)?;
        write_row_major(jd, o);
        Ok(())
    })
    .map_err(crate::batch::row_error)
}

/// Writes a matrix into `out` row by row.
pub(crate) fn write_row_major(m: &DMatrix<f64>, out: &mut [f64]) {
    let c = m.ncols();
    for i in 0..m.nrows() {
        for j in 0..c {
            out[i * c + j] = m[(i, j)];
        }
    }
}

impl Robot {
    /// J̇(q, q̇) (6×n) of the tool or of the named link's origin; see
    /// [`jacobian_dot`](crate::algorithms::jacobian_dot::jacobian_dot).
    pub fn jacobian_dot(
        &self,
        q: &[f64],
        qd: &[f64],
        frame: JacobianFrame,
        link: Option<&str>,
    ) -> Result<DMatrix<f64>> {
        let l = link.map(|name| self.link_index("link", name)).transpose()?;
        let mut ws = Workspace::new(self);
        Ok(jacobian_dot(self, &mut ws, q, qd, l, frame)?.clone())
    }
}
