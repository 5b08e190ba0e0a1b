//! J̇(q, v) of a floating robot's frame Jacobian, and the frame's classical acceleration
//! J v̇ + J̇ v.
//!
//! With the Jacobian in world axes of [`super::kinematics`],
//!   J = \[R_b  −R_b\[r\]ₓ  R_b J_v;  0  R_b  R_b J_ω\]
//! (r the frame's origin in the base frame, J_v, J_ω the tree's Jacobian in the base frame),
//! the base turning at Ṙ_b = R_b\[ω_b\]ₓ and the point moving in the base frame at ṙ = J_v q̇:
//!
//!   J̇ = \[R_b\[ω_b\]ₓ  −R_b(\[ω_b\]ₓ\[r\]ₓ + \[ṙ\]ₓ)  R_b(\[ω_b\]ₓJ_v + J̇_v);
//!        0          R_b\[ω_b\]ₓ               R_b(\[ω_b\]ₓJ_ω + J̇_ω)\],
//!
//! J̇_v, J̇_ω the fixed-base J̇ of the tree ([`crate::algorithms::jacobian_dot`]). In the
//! frame's own axes J_l = diag(Rᵀ, Rᵀ)J with R = R_b R_l, so J̇_l = diag(Rᵀ, Rᵀ)(J̇ − \[ω\]ₓJ)
//! with ω the frame's angular velocity in the world, the cross product taken with both
//! halves of every column (Siciliano et al. 2009, §3.1).

use super::configuration::check_room;
use super::free_joint::{self, NQ, NV};
use super::FloatingRobot;
use crate::algorithms::{forward_kinematics, jacobian, jacobian_dot};
use crate::error::{check_output, Result};
use crate::spatial::{skew, Mat3, Vec3};
use crate::workspace::Workspace;
use crate::JacobianFrame;

impl FloatingRobot {
    /// J̇ (6 × nv, row-major, rows \[v; ω\]) of the tool (`link = None`) or of link `link`'s
    /// origin, along the velocity v: `JacobianFrame::Base` in world axes,
    /// `JacobianFrame::Tool` in the frame's own axes (module docs).
    pub fn jacobian_dot_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        link: Option<usize>,
        frame: JacobianFrame,
        out: &mut [f64],
    ) -> Result<()> {
        self.check_state(ws, q, &[("v", v)])?;
        let (nv, n) = (self.nv(), self.n());
        check_room(out, 6 * nv)?;
        let (qj, vj) = (&q[NQ..], &v[NV..]);
        let local = forward_kinematics::frame_pose(&self.tree, ws, qj, link)?;
        // The tree's J (base frame) into scratch, then its J̇.
        let mut jt = std::mem::take(&mut ws.floating_scratch);
        jt.clear();
        let made = jacobian::jacobian(&self.tree, ws, qj, link, JacobianFrame::Base)
            .map(|j| jt.extend_from_slice(j.as_slice()));
        if let Err(e) = made {
            ws.floating_scratch = jt;
            return Err(e);
        }
        let jd = match jacobian_dot::jacobian_dot(&self.tree, ws, qj, vj, link, JacobianFrame::Base)
        {
            Ok(jd) => jd,
            Err(e) => {
                ws.floating_scratch = jt;
                return Err(e);
            }
        };
        let rb = free_joint::pose(q).rot;
        let wb = Vec3::new(v[3], v[4], v[5]);
        let wx = skew(&wb);
        let rw: Mat3 = rb * wx;
        let r = local.trans;
        let col = |m: &[f64], c: usize, k: usize| m[c * 6 + k]; // column-major 6 × n
        let mut rdot = Vec3::zeros();
        for c in 0..n {
            rdot += Vec3::new(col(&jt, c, 0), col(&jt, c, 1), col(&jt, c, 2)) * vj[c];
        }
        let lin: Mat3 = -(rw * skew(&r)) - rb * skew(&rdot);
        let put = |out: &mut [f64], row: usize, c: usize, x: f64| out[row * nv + c] = x;
        for i in 0..3 {
            for k in 0..3 {
                put(out, i, k, rw[(i, k)]);
                put(out, i, 3 + k, lin[(i, k)]);
                put(out, 3 + i, k, 0.0);
                put(out, 3 + i, 3 + k, rw[(i, k)]);
            }
        }
        for c in 0..n {
            let (jv, jw) = (
                Vec3::new(col(&jt, c, 0), col(&jt, c, 1), col(&jt, c, 2)),
                Vec3::new(col(&jt, c, 3), col(&jt, c, 4), col(&jt, c, 5)),
            );
            let (dv, dw) = (
                Vec3::new(jd[(0, c)], jd[(1, c)], jd[(2, c)]),
                Vec3::new(jd[(3, c)], jd[(4, c)], jd[(5, c)]),
            );
            let (a, b) = (rw * jv + rb * dv, rw * jw + rb * dw);
            for i in 0..3 {
                put(out, i, NV + c, a[i]);
                put(out, 3 + i, NV + c, b[i]);
            }
        }
        if frame == JacobianFrame::Tool {
            // J in world axes (the module docs' J) for −[ω]ₓJ, then the rows rotated by Rᵀ.
            let mut jw = std::mem::take(&mut jt);
            jw.resize(6 * nv, 0.0);
            let made = self.jacobian_into(ws, q, link, JacobianFrame::Base, &mut jw);
            if let Err(e) = made {
                ws.floating_scratch = jw;
                return Err(e);
            }
            let mut omega = Vec3::zeros();
            for c in 0..nv {
                omega += Vec3::new(jw[3 * nv + c], jw[4 * nv + c], jw[5 * nv + c]) * v[c];
            }
            let rt = (rb * local.rot).transpose();
            for c in 0..nv {
                for half in [0, 3] {
                    let x = Vec3::new(
                        out[half * nv + c],
                        out[(half + 1) * nv + c],
                        out[(half + 2) * nv + c],
                    );
                    let j = Vec3::new(
                        jw[half * nv + c],
                        jw[(half + 1) * nv + c],
                        jw[(half + 2) * nv + c],
                    );
                    let y = rt * (x - omega.cross(&j));
                    for i in 0..3 {
                        out[(half + i) * nv + c] = y[i];
                    }
                }
            }
            jt = jw;
        }
        ws.floating_scratch = jt;
        check_output("jacobian_dot", &out[..6 * nv], &[("q", q), ("v", v)])
    }

    /// The classical acceleration \[p̈; ω̇\] (world axes) of the tool (`link = None`) or of
    /// link `link`'s origin: J v̇ + J̇ v.
    pub fn tool_acceleration_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        link: Option<usize>,
        out: &mut [f64],
    ) -> Result<()> {
        self.check_state(ws, q, &[("v", v), ("a", a)])?;
        let nv = self.nv();
        check_room(out, 6)?;
        let mut m = std::mem::take(&mut ws.floating_partials);
        m.resize(12 * nv, 0.0);
        let (j, jd) = m.split_at_mut(6 * nv);
        let made = self
            .jacobian_into(ws, q, link, JacobianFrame::Base, j)
            .and_then(|()| self.jacobian_dot_into(ws, q, v, link, JacobianFrame::Base, jd));
        if made.is_ok() {
            for (i, o) in out.iter_mut().enumerate().take(6) {
                let (jr, dr) = (&j[i * nv..(i + 1) * nv], &jd[i * nv..(i + 1) * nv]);
                *o = jr.iter().zip(a).map(|(x, y)| x * y).sum::<f64>()
                    + dr.iter().zip(v).map(|(x, y)| x * y).sum::<f64>();
            }
        }
        ws.floating_partials = m;
        made?;
        check_output(
            "tool_acceleration",
            &out[..6],
            &[("q", q), ("v", v), ("a", a)],
        )
    }
}
