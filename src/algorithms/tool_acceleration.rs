//! The acceleration of the tool point, ẍ = J q̈ + J̇ q̇, by one forward pass.
//!
//! In the base frame, with λ the parent of i, rᵢ = oᵢ − o_λ and zᵢ joint i's axis, the
//! angular velocity ωᵢ, angular acceleration αᵢ and the velocity and (classical, not
//! spatial) acceleration of each joint origin oᵢ follow by differentiating the velocity
//! recursion of [`super::jacobian_dot`] (Luh–Walker–Paul 1980; Siciliano et al. 2009, §7.5):
//!
//! ```text
//! revolute:   ωᵢ = ω_λ + zᵢq̇ᵢ,   αᵢ = α_λ + zᵢq̈ᵢ + ω_λ × zᵢq̇ᵢ,
//!             ȯᵢ = ȯ_λ + ω_λ × rᵢ,   öᵢ = ö_λ + α_λ × rᵢ + ω_λ × (ω_λ × rᵢ)
//! prismatic:  ωᵢ = ω_λ,   αᵢ = α_λ,   ȯᵢ = ȯ_λ + ω_λ × rᵢ + zᵢq̇ᵢ,
//!             öᵢ = ö_λ + α_λ × rᵢ + ω_λ × (ω_λ × rᵢ) + 2ω_λ × zᵢq̇ᵢ + zᵢq̈ᵢ
//! ```
//!
//! and the tool point p on body b: p̈ = ö_b + α_b × (p − o_b) + ω_b × (ω_b × (p − o_b)).
//! The result [p̈; α_b] is Pinocchio's `getFrameClassicalAcceleration` in the
//! `LOCAL_WORLD_ALIGNED` frame (Carpentier & Mansard 2018).

use super::check_workspace;
use super::forward_kinematics::{joint_poses_unchecked, target_pose};
use crate::dispatch::dispatched;
use crate::error::{check_output, check_vector, Result};
use crate::model::{JointKind, Robot};
use crate::spatial::{Motion, Vec3};
use crate::workspace::Workspace;
use nalgebra::Vector6;

dispatched! {
    /// Fills `ws.o_vel[i]` = (ωᵢ, ȯᵢ) and `ws.o_acc[i]` = (αᵢ, öᵢ) for every joint, base
    /// frame, from the joint poses in `ws` (no input checks).
    pub(crate) fn base_accelerations_unchecked(
        robot: &Robot,
        ws: &mut Workspace,
        qd: &[f64],
        qdd: &[f64],
    ) {
        let n = robot.n();
        let (qd, qdd) = (&qd[..n], &qdd[..n]);
        for (i, joint) in robot.joints.iter().enumerate() {
            let m = &ws.o_m_i[i];
            let z = joint.axis_in(m);
            let (mut w, mut v, mut al, mut a, wp) = match joint.parent {
                Some(p) => {
                    let (vp, ap) = (&ws.o_vel[p], &ws.o_acc[p]);
                    let r = m.trans - ws.o_m_i[p].trans;
                    let wr = vp.ang.cross(&r);
                    (
                        vp.ang,
                        vp.lin + wr,
                        ap.ang,
                        ap.lin + ap.ang.cross(&r) + vp.ang.cross(&wr),
                        vp.ang,
                    )
                }
                None => (Vec3::zeros(), Vec3::zeros(), Vec3::zeros(), Vec3::zeros(), Vec3::zeros()),
            };
            match joint.kind {
                JointKind::Revolute => {
                    let zq = z * qd[i];
                    w += zq;
                    al += z * qdd[i] + wp.cross(&zq);
                }
                JointKind::Prismatic => {
                    let zq = z * qd[i];
                    v += zq;
                    a += 2.0 * wp.cross(&zq) + z * qdd[i];
                }
            }
            ws.o_vel[i] = Motion::new(w, v);
            ws.o_acc[i] = Motion::new(al, a);
        }
    }
}

/// The acceleration [p̈; α] (6,) of the tool point (`link = None`) or of link `link`'s
/// origin, base frame: J q̈ + J̇ q̇ by one forward pass, without forming J or J̇.
///
/// ```
/// use robodyn::{models, Workspace, algorithms::tool_acceleration::tool_acceleration};
/// let arm = models::two_link(1.0, 1.0, 1.0, 1.0, [0.0, 0.0]).unwrap();
/// let mut ws = Workspace::new(&arm);
/// // Stretched along x and spinning rigidly at 1 rad/s: the tip (2 m out) accelerates
/// // centripetally at ω²r = 2 m/s² towards the shoulder.
/// let a = tool_acceleration(&arm, &mut ws, &[0.0, 0.0], &[1.0, 0.0], &[0.0, 0.0], None).unwrap();
/// assert!((a[0] + 2.0).abs() < 1e-12 && a[1].abs() < 1e-12);
/// ```
pub fn tool_acceleration(
    robot: &Robot,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    link: Option<usize>,
) -> Result<Vector6<f64>> {
    check_workspace(robot, ws)?;
    let n = robot.n();
    check_vector("q", q, n)?;
    check_vector("qd", qd, n)?;
    check_vector("qdd", qdd, n)?;
    let target = robot.target_link(link)?;
    joint_poses_unchecked(robot, ws, q);
    base_accelerations_unchecked(robot, ws, qd, qdd);
    let p = target_pose(robot, ws, link).trans;
    let mut out = Vector6::zeros();
    if let Some(b) = robot.links[target].joint {
        let (v, a) = (&ws.o_vel[b], &ws.o_acc[b]);
        let r = p - ws.o_m_i[b].trans;
        let lin = a.lin + a.ang.cross(&r) + v.ang.cross(&v.ang.cross(&r));
        out.fixed_rows_mut::<3>(0).copy_from(&lin);
        out.fixed_rows_mut::<3>(3).copy_from(&a.ang);
    }
    let inputs = [("q", q), ("qd", qd), ("qdd", qdd)];
    check_output("tool_acceleration", out.as_slice(), &inputs)?;
    Ok(out)
}

/// The tool acceleration for every row of the row-major N×n arrays `q`, `qd`, `qdd`, into
/// `out` (N×6), in parallel over rows.
pub fn tool_acceleration_batch(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    link: Option<usize>,
    out: &mut [f64],
) -> Result<()> {
    if robot.coupled().is_some() {
        return Err(crate::model::mimic::unsupported());
    }
    let n = robot.n();
    let rows = crate::batch::batch_rows("q", q, n, None)?;
    crate::batch::batch_rows("qd", qd, n, Some(rows))?;
    crate::batch::batch_rows("qdd", qdd, n, Some(rows))?;
    crate::batch::batch_rows("out", out, 6, Some(rows))?;
    robot.target_link(link)?;
    crate::batch::run_rows(robot, rows, 6, out, &|ws, k, o| {
        let row = |x| crate::batch::row(x, n, k);
        let a = tool_acceleration(robot, ws, row(q), row(qd), row(qdd), link)?;
        o.copy_from_slice(a.as_slice());
        Ok(())
    })
    .map_err(crate::batch::row_error)
}

impl Robot {
    /// The acceleration [p̈; α] of the tool point (or of the named link's origin), base
    /// frame; see [`tool_acceleration`](crate::algorithms::tool_acceleration::tool_acceleration).
    pub fn tool_acceleration(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        link: Option<&str>,
    ) -> Result<Vector6<f64>> {
        let l = link.map(|name| self.link_index("link", name)).transpose()?;
        let mut ws = Workspace::new(self);
        tool_acceleration(self, &mut ws, q, qd, qdd, l)
    }
}
