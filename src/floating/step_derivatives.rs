//! The Jacobians of one integrator step of a floating robot, in the tangent spaces:
//! δx' = A δx + B δτ for x = (q, v), δq the tangent at q (q ⊕ δq) and δq' at q', with the
//! steps of `FloatingRobot` simulation (semi-implicit Euler, or RK4 with each stage taken
//! in the tangent space at q; see [`crate::contact::simulate`]).
//!
//! Each stage's acceleration is differentiated by [`FloatingRobot::aba_derivatives_into`]
//! and each move q ⊕ u by the Jacobians of the exponential map
//! ([`free_joint::integrate_jacobians`]): δ(q ⊕ u) = J_q(u) δq + J_u(u) δu, the identity on
//! the joints. The chain rule through the stages is carried as dense nv × 3nv matrices
//! (the columns δq, δv, δτ).

use super::configuration::check_room;
use super::free_joint::{self, NV};
use super::FloatingRobot;
use crate::algorithms::linearize::StepMethod;
use crate::error::{check_output, Error, Result};
use crate::workspace::Workspace;
use nalgebra::DMatrix;

/// One stage's acceleration and its derivatives (nv × nv each).
struct Stage {
    a: Vec<f64>,
    fq: DMatrix<f64>,
    fv: DMatrix<f64>,
    minv: DMatrix<f64>,
}

impl FloatingRobot {
    fn stage(&self, ws: &mut Workspace, q: &[f64], v: &[f64], tau: &[f64]) -> Result<Stage> {
        let nv = self.nv();
        let mut m = [vec![0.0; nv * nv], vec![0.0; nv * nv], vec![0.0; nv * nv]];
        let [dq, dv, minv] = &mut m;
        self.aba_derivatives_into(ws, q, v, tau, dq, dv, minv)?;
        // aba_derivatives_into leaves the acceleration in floating_b.
        let a = ws.floating_b.as_slice().to_vec();
        let [fq, fv, minv] = m.map(|x| DMatrix::from_row_slice(nv, nv, &x));
        Ok(Stage { a, fq, fv, minv })
    }

    /// D_a = F_q D_q + F_v D_v + H⁻¹ [0 0 1] (nv × 3nv).
    fn stage_jacobian(&self, s: &Stage, dq: &DMatrix<f64>, dv: &DMatrix<f64>) -> DMatrix<f64> {
        let nv = self.nv();
        let mut d = &s.fq * dq + &s.fv * dv;
        let mut tail = d.columns_mut(2 * nv, nv);
        tail += &s.minv;
        d
    }

    /// The tangent at q ⊕ u: J_q [1 0 0] + J_u D_u (nv × 3nv) for D_u the Jacobian of u.
    fn moved(&self, u: &[f64], du: &DMatrix<f64>) -> DMatrix<f64> {
        let nv = self.nv();
        let (jq, ju) = free_joint::integrate_jacobians(&u[..NV]);
        let mut d = du.clone();
        let top = ju * du.rows(0, NV);
        d.rows_mut(0, NV).copy_from(&top);
        for r in 0..NV {
            for c in 0..NV {
                d[(r, c)] += jq[(r, c)];
            }
        }
        for k in NV..nv {
            d[(k, k)] += 1.0;
        }
        d
    }

    /// (A, B) of one step of length `dt` from (q, v) under τ held over the step: A is
    /// 2nv × 2nv, B 2nv × nv, both row-major into `a_out`, `b_out`, rows and columns
    /// [δq; δv] in the tangent spaces at q' and q (module docs).
    #[allow(clippy::too_many_arguments)]
    pub fn step_derivatives_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        dt: f64,
        method: StepMethod,
        a_out: &mut [f64],
        b_out: &mut [f64],
    ) -> Result<()> {
        self.check_state(ws, q, &[("v", v), ("tau", tau)])?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::invalid("dt", "a positive finite step", dt));
        }
        let nv = self.nv();
        check_room(a_out, 4 * nv * nv)?;
        check_room(b_out, 2 * nv * nv)?;
        if method == StepMethod::SemiImplicitEuler {
            return self.euler_step_derivatives(ws, q, v, tau, dt, a_out, b_out);
        }
        let cols = 3 * nv;
        let mut unit_q = DMatrix::zeros(nv, cols);
        let mut unit_v = DMatrix::zeros(nv, cols);
        for k in 0..nv {
            unit_q[(k, k)] = 1.0;
            unit_v[(k, nv + k)] = 1.0;
        }
        let s1 = self.stage(ws, q, v, tau)?;
        let da1 = self.stage_jacobian(&s1, &unit_q, &unit_v);
        let (dq1, dv1) = match method {
            StepMethod::SemiImplicitEuler => unreachable!("taken above"),
            StepMethod::Rk4 => {
                let (mut kv, mut dkv) = (v.to_vec(), unit_v.clone());
                let (mut acc, mut dacc) = (s1.a.clone(), da1.clone());
                let (mut last_v, mut last_dv) = (v.to_vec(), unit_v.clone());
                let (mut last_a, mut last_da) = (s1.a, da1);
                let mut qs = vec![0.0; self.nq()];
                for (weight, h) in [(2.0, 0.5 * dt), (2.0, 0.5 * dt), (1.0, dt)] {
                    let u: Vec<f64> = last_v.iter().map(|x| h * x).collect();
                    self.integrate_into(q, &last_v, h, &mut qs)?;
                    let dqs = self.moved(&u, &(&last_dv * h));
                    let vs: Vec<f64> = v.iter().zip(&last_a).map(|(x, a)| x + h * a).collect();
                    let dvs = &unit_v + &last_da * h;
                    let s = self.stage(ws, &qs, &vs, tau)?;
                    let da = self.stage_jacobian(&s, &dqs, &dvs);
                    for i in 0..nv {
                        kv[i] += weight * vs[i];
                        acc[i] += weight * s.a[i];
                    }
                    dkv += &dvs * weight;
                    dacc += &da * weight;
                    (last_v, last_dv, last_a, last_da) = (vs, dvs, s.a, da);
                }
                let u: Vec<f64> = kv.iter().map(|x| dt * x / 6.0).collect();
                let dq1 = self.moved(&u, &(&dkv * (dt / 6.0)));
                (dq1, &unit_v + &dacc * (dt / 6.0))
            }
        };
        let w = 2 * nv;
        for (block, d) in [(0, &dq1), (nv, &dv1)] {
            for r in 0..nv {
                for c in 0..w {
                    a_out[(block + r) * w + c] = d[(r, c)];
                }
                for c in 0..nv {
                    b_out[(block + r) * nv + c] = d[(r, w + c)];
                }
            }
        }
        let inputs = [("q", q), ("v", v), ("tau", tau)];
        check_output("step_derivatives", a_out, &inputs)?;
        check_output("step_derivatives", b_out, &inputs)
    }

    /// The semi-implicit Euler step v' = v + h a, q' = q ⊕ h v' written straight into the
    /// row-major blocks: δv' = [h F_q, 1 + h F_v, h H⁻¹] and δq' = J_q [1 0 0] + J_u h δv',
    /// with J_q, J_u the identity but for the free joint's 6 × 6 blocks (no dense products).
    #[allow(clippy::too_many_arguments)]
    fn euler_step_derivatives(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        h: f64,
        a_out: &mut [f64],
        b_out: &mut [f64],
    ) -> Result<()> {
        let nv = self.nv();
        let w = 2 * nv;
        let parts = self.take_aba_partials(ws, q, v, tau)?;
        let (fq, rest) = parts.split_at(nv * nv);
        let (fv, minv) = rest.split_at(nv * nv);
        // The velocity rows.
        for r in 0..nv {
            let row = &mut a_out[(nv + r) * w..(nv + r + 1) * w];
            for c in 0..nv {
                row[c] = h * fq[r * nv + c];
                row[nv + c] = h * fv[r * nv + c];
            }
            row[nv + r] += 1.0;
            for (x, m) in b_out[(nv + r) * nv..(nv + r + 1) * nv]
                .iter_mut()
                .zip(&minv[r * nv..(r + 1) * nv])
            {
                *x = h * m;
            }
        }
        // u = h v' (floating_b holds the acceleration).
        let acc = ws.floating_b.as_slice();
        let u: [f64; NV] = std::array::from_fn(|k| h * (v[k] + h * acc[k]));
        let (jq, ju) = free_joint::integrate_jacobians(&u);
        let (top, bottom) = a_out.split_at_mut(nv * w);
        let (b_top, b_bottom) = b_out.split_at_mut(nv * nv);
        // The free joint's position rows: J_q on the δq columns, J_u h δv'.
        for r in 0..NV {
            let row = &mut top[r * w..(r + 1) * w];
            let b_row = &mut b_top[r * nv..(r + 1) * nv];
            row.fill(0.0);
            b_row.fill(0.0);
            for c in 0..NV {
                row[c] = jq[(r, c)];
            }
            for s in 0..NV {
                let k = h * ju[(r, s)];
                for (x, d) in row.iter_mut().zip(&bottom[s * w..(s + 1) * w]) {
                    *x += k * d;
                }
                for (x, d) in b_row.iter_mut().zip(&b_bottom[s * nv..(s + 1) * nv]) {
                    *x += k * d;
                }
            }
        }
        // The joints' position rows: δq' = δq + h δv'.
        for r in NV..nv {
            let row = &mut top[r * w..(r + 1) * w];
            for (x, d) in row.iter_mut().zip(&bottom[r * w..(r + 1) * w]) {
                *x = h * d;
            }
            row[r] += 1.0;
            for (x, d) in b_top[r * nv..(r + 1) * nv]
                .iter_mut()
                .zip(&b_bottom[r * nv..(r + 1) * nv])
            {
                *x = h * d;
            }
        }
        ws.floating_partials = parts;
        let inputs = [("q", q), ("v", v), ("tau", tau)];
        check_output("step_derivatives", &a_out[..4 * nv * nv], &inputs)?;
        check_output("step_derivatives", &b_out[..2 * nv * nv], &inputs)
    }

    /// (A, B) of one step; see [`FloatingRobot::step_derivatives_into`].
    pub fn step_derivatives(
        &self,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        dt: f64,
        method: StepMethod,
    ) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        let nv = self.nv();
        let (mut a, mut b) = (vec![0.0; 4 * nv * nv], vec![0.0; 2 * nv * nv]);
        self.step_derivatives_into(&mut self.workspace(), q, v, tau, dt, method, &mut a, &mut b)?;
        Ok((
            DMatrix::from_row_slice(2 * nv, 2 * nv, &a),
            DMatrix::from_row_slice(2 * nv, nv, &b),
        ))
    }
}
