//! The Jacobians of MuJoCo's semi-implicit Euler step in MuJoCo's own state coordinates:
//! what `mjd_transitionFD` approximates by finite differences (Todorov, Erez & Tassa
//! 2012), analytically.
//!
//! MuJoCo's state differs from robodyn's only on the free joint: its qvel holds the base's
//! linear velocity in world axes, u = R v (ω stays in the base frame), its generalized
//! forces f the force in world axes too (τ = Tᵀf with qvel = T v, T = diag(R, 1)), and its step moves
//! the base on R³ × SO(3): with qacc = T v̇ + Ṫ v (Ṫv = \[R(ω × v); 0\]),
//!
//!   u' = u + h·qacc,   p' = p + h·u'_lin,   R' = R·exp(h ω'),   qⱼ' = qⱼ + h·u'ⱼ,
//!
//! its position tangent being (δp in world axes, δθ in the base frame: R exp(δθ)), the
//! coordinates of `mj_differentiatePos`. The chain rule runs from robodyn's forward
//! dynamics derivatives (F_q in robodyn's tangent δ = (Rᵀδp, δθ), F_v, H⁻¹): with
//! v_lin = Rᵀu_lin and τ_lin = Rᵀf_lin, ∂v_lin/∂δθ = \[v_lin\]×, ∂τ_lin/∂δθ = \[τ_lin\]×;
//! the linear rows of qacc are R(s), s = v̇_lin + ω × v_lin, so
//! δqacc_lin = R(δs − \[s\]× δθ), δs = δv̇_lin + ω × δv_lin − v_lin × δω; the rotation's
//! tangent moves as δθ' = exp(−hω')δθ + J_r(hω') h δω'. Every correction touches six rows
//! or columns: O(nv²) beyond the derivatives.

use super::configuration::check_room;
use super::free_joint::{self, NV};
use super::FloatingRobot;
use crate::error::{check_output, Error, Result};
use crate::spatial::{skew, Mat3, Vec3};
use crate::workspace::Workspace;

impl FloatingRobot {
    /// (A, B) of MuJoCo's Euler step of length `dt` from MuJoCo's state (qpos, qvel) under
    /// the generalized forces `qfrc` (MuJoCo's qfrc_applied: the base force in world axes),
    /// the free joint first, its quaternion scalar first (`qpos = \[x y z qw qx qy qz, …\]`);
    /// see [`FloatingRobot::mujoco_euler_step_derivatives_into`] for A and B.
    #[allow(clippy::too_many_arguments)]
    pub fn mujoco_step_derivatives_into(
        &self,
        ws: &mut Workspace,
        qpos: &[f64],
        qvel: &[f64],
        qfrc: &[f64],
        dt: f64,
        a_out: &mut [f64],
        b_out: &mut [f64],
    ) -> Result<()> {
        let (nq, nv) = (self.nq(), self.nv());
        crate::error::check_vector("qpos", qpos, nq)?;
        crate::error::check_vector("qvel", qvel, nv)?;
        crate::error::check_vector("qfrc", qfrc, nv)?;
        let mut state = std::mem::take(&mut ws.floating_state);
        state.clear();
        state.extend_from_slice(&qpos[..3]);
        state.extend_from_slice(&qpos[4..7]);
        state.push(qpos[3]);
        state.extend_from_slice(&qpos[7..]);
        state.extend_from_slice(qvel);
        state.extend_from_slice(qfrc);
        let (q, rest) = state.split_at_mut(nq);
        let (v, tau) = rest.split_at_mut(nv);
        free_joint::check_unit("qpos", super::ROOT_JOINT, q)?;
        let rt = free_joint::pose(q).rot.transpose();
        for x in [&mut *v, &mut *tau] {
            let lin = rt * Vec3::new(x[0], x[1], x[2]);
            x[..3].copy_from_slice(lin.as_slice());
        }
        let r = self.mujoco_euler_step_derivatives_into(ws, q, v, tau, dt, a_out, b_out);
        ws.floating_state = state;
        r
    }

    /// (A, B) of MuJoCo's Euler step of length `dt` from robodyn's state (q, v) under
    /// robodyn's generalized forces τ (τ = Tᵀ qfrc), in MuJoCo's coordinates (module docs):
    /// A (2nv × 2nv) maps \[δqpos; δqvel\] (tangent of qpos as `mj_differentiatePos`, qvel)
    /// to the same at the next step, B (2nv × nv) maps δqfrc; both row-major into `a_out`,
    /// `b_out`, in robodyn's coordinate order (which a robot from MuJoCo shares).
    #[allow(clippy::too_many_arguments)]
    pub fn mujoco_euler_step_derivatives_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        dt: f64,
        a_out: &mut [f64],
        b_out: &mut [f64],
    ) -> Result<()> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::invalid("dt", "a positive finite step", dt));
        }
        let nv = self.nv();
        let (w, h) = (2 * nv, dt);
        check_room(a_out, w * w)?;
        check_room(b_out, w * nv)?;
        let parts = self.take_aba_partials(ws, q, v, tau)?;
        let acc: [f64; NV] = std::array::from_fn(|k| ws.floating_b[k]);
        let rot = free_joint::pose(q).rot;
        let rt = rot.transpose();
        let v_lin = Vec3::new(v[0], v[1], v[2]);
        let omega = Vec3::new(v[3], v[4], v[5]);
        let t_lin = Vec3::new(tau[0], tau[1], tau[2]);
        let (vx, wx, tx) = (skew(&v_lin), skew(&omega), skew(&t_lin));
        let s = Vec3::new(acc[0], acc[1], acc[2]) + omega.cross(&v_lin);
        let sx = skew(&s);
        let (fq, rest) = parts.split_at(nv * nv);
        let (fv, minv) = rest.split_at(nv * nv);
        let (top, bottom) = a_out[..w * w].split_at_mut(nv * w);
        let (b_top, b_bottom) = b_out[..w * nv].split_at_mut(nv * nv);
        // δv̇ over (δz, δu, δf) into the velocity rows: robodyn's partials with the first
        // three columns of each block rotated, and the δθ columns' extra terms.
        for r in 0..nv {
            let (row, b_row) = (
                &mut bottom[r * w..(r + 1) * w],
                &mut b_bottom[r * nv..(r + 1) * nv],
            );
            let (q_r, v_r, m_r) = (
                &fq[r * nv..(r + 1) * nv],
                &fv[r * nv..(r + 1) * nv],
                &minv[r * nv..(r + 1) * nv],
            );
            row[..nv].copy_from_slice(q_r);
            row[nv..].copy_from_slice(v_r);
            b_row.copy_from_slice(m_r);
            for c in 0..3 {
                let (mut zq, mut uv, mut fm, mut th) = (0.0, 0.0, 0.0, 0.0);
                for k in 0..3 {
                    zq += q_r[k] * rt[(k, c)];
                    uv += v_r[k] * rt[(k, c)];
                    fm += m_r[k] * rt[(k, c)];
                    th += v_r[k] * vx[(k, c)] + m_r[k] * tx[(k, c)];
                }
                row[c] = zq;
                row[nv + c] = uv;
                b_row[c] = fm;
                row[3 + c] += th;
            }
        }
        // The linear rows of qacc: R(δv̇_lin + extra), extra on the δθ columns
        // [ω]×[v_lin]× − [s]×, on δu_lin [ω]×Rᵀ, on δω −[v_lin]×.
        let extra_theta: Mat3 = wx * vx - sx;
        let extra_ulin: Mat3 = wx * rt;
        for c in 0..w + nv {
            let read = |k: usize| {
                if c < w {
                    bottom[k * w + c]
                } else {
                    b_bottom[k * nv + c - w]
                }
            };
            let mut col = Vec3::new(read(0), read(1), read(2));
            if (3..6).contains(&c) {
                col += extra_theta.column(c - 3);
            } else if (nv..nv + 3).contains(&c) {
                col += extra_ulin.column(c - nv);
            } else if (nv + 3..nv + 6).contains(&c) {
                col -= vx.column(c - nv - 3);
            }
            let x = rot * col;
            for k in 0..3 {
                if c < w {
                    bottom[k * w + c] = x[k];
                } else {
                    b_bottom[k * nv + c - w] = x[k];
                }
            }
        }
        // δu' = [0 1 0] + h δqacc.
        for r in 0..nv {
            for x in bottom[r * w..(r + 1) * w].iter_mut() {
                *x *= h;
            }
            bottom[r * w + nv + r] += 1.0;
            for x in b_bottom[r * nv..(r + 1) * nv].iter_mut() {
                *x *= h;
            }
        }
        // The position rows: δp' = δp + h δu'_lin, δθ' = exp(−hω')δθ + J_r(hω') h δω',
        // δqⱼ' = δqⱼ + h δu'ⱼ.
        let w1: [f64; NV] =
            std::array::from_fn(|k| if k < 3 { 0.0 } else { h * (v[k] + h * acc[k]) });
        let (jq, ju) = free_joint::integrate_jacobians(&w1);
        for r in 0..nv {
            let row = &mut top[r * w..(r + 1) * w];
            let b_row = &mut b_top[r * nv..(r + 1) * nv];
            if (3..6).contains(&r) {
                row.fill(0.0);
                b_row.fill(0.0);
                for k in 0..3 {
                    row[3 + k] = jq[(r, 3 + k)];
                }
                for k in 0..3 {
                    let jr = h * ju[(r, 3 + k)];
                    for (x, d) in row.iter_mut().zip(&bottom[(3 + k) * w..(4 + k) * w]) {
                        *x += jr * d;
                    }
                    for (x, d) in b_row.iter_mut().zip(&b_bottom[(3 + k) * nv..(4 + k) * nv]) {
                        *x += jr * d;
                    }
                }
            } else {
                for (x, d) in row.iter_mut().zip(&bottom[r * w..(r + 1) * w]) {
                    *x = h * d;
                }
                row[r] += 1.0;
                for (x, d) in b_row.iter_mut().zip(&b_bottom[r * nv..(r + 1) * nv]) {
                    *x = h * d;
                }
            }
        }
        ws.floating_partials = parts;
        let inputs = [("q", q), ("v", v), ("tau", tau)];
        check_output("mujoco_step_derivatives", &a_out[..w * w], &inputs)?;
        check_output("mujoco_step_derivatives", &b_out[..w * nv], &inputs)
    }
}
