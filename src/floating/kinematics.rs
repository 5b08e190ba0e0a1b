//! Link poses and frame Jacobians of a floating robot: the fixed-base results carried into
//! the world by the base pose M_b = (R_b, p_b), and the free joint's columns.
//!
//! A point at r in the base frame moves with ẋ = R_b(v_b + ω_b × r) + R_b J_v q̇ and turns
//! with R_b(ω_b + J_ω q̇), so the Jacobian in world axes is
//!   J = [R_b  −R_b\[r\]ₓ  R_b J_v;  0  R_b  R_b J_ω]
//! (Pinocchio's `LOCAL_WORLD_ALIGNED`), and in the frame's own axes (`LOCAL`) each half is
//! premultiplied by Rᵀ, R = R_b R_l the frame's orientation in the world.

use super::free_joint::{self, NQ, NV};
use super::FloatingRobot;
use crate::algorithms::{forward_kinematics, jacobian};
use crate::error::Result;
use crate::spatial::{skew, Pose};
use crate::workspace::Workspace;
use crate::JacobianFrame;

impl FloatingRobot {
    /// The pose of the tool (`link = None`) or of link `link` in the world.
    pub fn frame_pose(&self, ws: &mut Workspace, q: &[f64], link: Option<usize>) -> Result<Pose> {
        self.check_state(ws, q, &[])?;
        let local = forward_kinematics::frame_pose(&self.tree, ws, &q[NQ..], link)?;
        Ok(free_joint::pose(q) * local)
    }

    /// The pose of every link frame in the world, in the order of the link names.
    pub fn link_poses<'w>(&self, ws: &'w mut Workspace, q: &[f64]) -> Result<&'w [Pose]> {
        self.check_state(ws, q, &[])?;
        let base = free_joint::pose(q);
        forward_kinematics::link_poses(&self.tree, ws, &q[NQ..])?;
        for p in ws.o_m_l.iter_mut() {
            *p = base * *p;
        }
        Ok(&ws.o_m_l)
    }

    /// τ = JᵀF (nv values) into `out`: the generalized forces with which the tool (or link
    /// `link`) exerts the wrench F = [f; m] (world axes, moment about the frame's origin)
    /// on its environment (the principle of virtual work, as the fixed base's
    /// [`crate::algorithms::statics::static_torques`]); the first six are the wrench the
    /// base must receive, in its own frame.
    pub fn static_torques_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        wrench: &[f64; 6],
        link: Option<usize>,
        out: &mut [f64],
    ) -> Result<()> {
        crate::error::check_finite("wrench", wrench)?;
        let nv = self.nv();
        super::configuration::check_room(out, nv)?;
        let mut j = std::mem::take(&mut ws.floating_scratch);
        j.resize(6 * nv, 0.0);
        let made = self.jacobian_into(ws, q, link, JacobianFrame::Base, &mut j);
        if made.is_ok() {
            out.fill(0.0);
            for (row, &f) in j.chunks_exact(nv).zip(wrench) {
                for (t, x) in out.iter_mut().zip(row) {
                    *t += x * f;
                }
            }
        }
        ws.floating_scratch = j;
        made?;
        crate::error::check_output("static_torques", out, &[("q", q), ("wrench", wrench)])
    }

    /// The 6 × nv Jacobian, rows [v; ω], of the tool (`link = None`) or of link `link` at
    /// its origin: `JacobianFrame::Base` in world axes, `JacobianFrame::Tool` in the frame's
    /// own axes. `out` is row-major.
    pub fn jacobian_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        link: Option<usize>,
        frame: JacobianFrame,
        out: &mut [f64],
    ) -> Result<()> {
        self.check_state(ws, q, &[])?;
        super::configuration::check_room(out, 6 * self.nv())?;
        let (nv, n) = (self.nv(), self.n());
        let tree = &self.tree;
        let body = tree.links[tree.target_link(link)?].joint;
        // One pass of forward kinematics; the tree's columns (only the chain's are not
        // zero) rotated in the kernel, the base's in closed form.
        forward_kinematics::joint_poses(tree, ws, &q[NQ..])?;
        let local = forward_kinematics::target_pose(tree, ws, link);
        let rb = free_joint::pose(q).rot;
        // Rows rotated by `rot`: R_b for world axes, R_lᵀ for the frame's own (R = R_b R_l).
        let rot = match frame {
            JacobianFrame::Base => rb,
            JacobianFrame::Tool => local.rot.transpose(),
        };
        let mut jt = std::mem::take(&mut ws.jacobian);
        jacobian::point_jacobian_into(
            tree,
            ws,
            body,
            &local.trans,
            Some(&rot.transpose()),
            &mut jt,
        );
        let lin = rot * -skew(&local.trans);
        let mut put = |r: usize, c: usize, x: f64| out[r * nv + c] = x;
        for i in 0..3 {
            for k in 0..3 {
                put(i, k, rot[(i, k)]);
                put(i, 3 + k, lin[(i, k)]);
                put(3 + i, k, 0.0);
                put(3 + i, 3 + k, rot[(i, k)]);
            }
        }
        for (row, out_row) in out.chunks_exact_mut(nv).enumerate() {
            for (o, col) in out_row[NV..].iter_mut().zip(jt.as_slice().chunks_exact(6)) {
                *o = col[row];
            }
        }
        debug_assert_eq!(jt.ncols(), n);
        ws.jacobian = jt;
        crate::error::check_output("jacobian", out, &[("q", q)])
    }

    /// The Jacobian of [`FloatingRobot::jacobian_into`], 6 × nv.
    pub fn jacobian(
        &self,
        q: &[f64],
        link: Option<&str>,
        frame: JacobianFrame,
    ) -> Result<nalgebra::DMatrix<f64>> {
        let link = link.map(|l| self.tree.link_index("link", l)).transpose()?;
        let mut ws = self.workspace();
        let mut out = vec![0.0; 6 * self.nv()];
        self.jacobian_into(&mut ws, q, link, frame, &mut out)?;
        Ok(nalgebra::DMatrix::from_row_slice(6, self.nv(), &out))
    }
}
