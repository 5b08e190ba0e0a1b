//! Fixed-step time integration on the configuration space of a robot (fixed-base or
//! floating), free or held by contacts: q ⊕ v·dt (a floating base moves on SE(3), its
//! quaternion staying of unit norm), the accelerations from ABA, or from the constrained
//! dynamics with Baumgarte stabilisation when there are contacts.
//!
//! - `Euler`: semi-implicit (symplectic) Euler, v' = v + dt·v̇(q, v), q' = q ⊕ dt·v'.
//! - `Rk4`: the classical four stages, each taken in the tangent space at q (the
//!   "RK4 in local coordinates" of Crouch & Grossman 1993, without their corrections):
//!   q' = q ⊕ dt·(k₁ + 2k₂ + 2k₃ + k₄)/6 for the velocities kᵢ of the stages.

use super::{rows_of, ConstrainedDynamics, Contact, Multibody};
use crate::error::{check_finite, Error, Result};
use crate::workspace::Workspace;

/// The fixed-step integrators of [`simulate`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FloatingIntegrator {
    Euler,
    Rk4,
}

impl FloatingIntegrator {
    pub fn parse(method: &str) -> Result<Self> {
        match method {
            "euler" | "semi_implicit_euler" => Ok(FloatingIntegrator::Euler),
            "rk4" => Ok(FloatingIntegrator::Rk4),
            other => Err(Error::invalid(
                "method",
                "\"euler\" or \"rk4\"",
                format!("{other:?}"),
            )),
        }
    }
}

/// What a simulation records at every step (rows of nq, nv, nv, nv and m).
#[derive(Debug, Clone, Default)]
pub struct FloatingSimulation {
    pub t: Vec<f64>,
    pub q: Vec<f64>,
    pub v: Vec<f64>,
    pub a: Vec<f64>,
    pub tau: Vec<f64>,
    pub forces: Vec<f64>,
}

/// The contacts of a simulation and their stabilisation.
pub struct Held<'a> {
    pub contacts: &'a [Contact],
    pub baumgarte: (f64, f64),
    pub damping: f64,
}

/// v̇ at (q, v) under τ (ABA, or the constrained dynamics), its forces into `forces`.
#[allow(clippy::too_many_arguments)]
fn acceleration<R: Multibody>(
    robot: &R,
    ws: &mut Workspace,
    solver: &mut ConstrainedDynamics,
    held: &Held<'_>,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    out: &mut [f64],
    forces: &mut [f64],
) -> Result<()> {
    if held.contacts.is_empty() {
        return robot.free_acceleration_into(ws, q, v, tau, out);
    }
    let s = solver.forward(
        robot,
        ws,
        q,
        v,
        tau,
        held.contacts,
        held.baumgarte,
        held.damping,
    )?;
    out.copy_from_slice(&s.qdd);
    forces.copy_from_slice(&s.forces);
    Ok(())
}

/// Simulates `robot` from (q0, v0) for `t_final` seconds in steps of `dt`, the generalized
/// forces from `torque(t, q, v, τ)` (which fills τ, nv values; a floating base's first six
/// act on the base), recording every step (t = 0 included). An error at the first
/// evaluation (bad gains, a massless body) stops it before any step.
#[allow(clippy::too_many_arguments)]
pub fn simulate<R: Multibody>(
    robot: &R,
    q0: &[f64],
    v0: &[f64],
    t_final: f64,
    dt: f64,
    method: FloatingIntegrator,
    held: &Held<'_>,
    torque: &mut dyn FnMut(f64, &[f64], &[f64], &mut [f64]) -> Result<()>,
) -> Result<FloatingSimulation> {
    let (nq, nv) = (robot.nq(), robot.nv());
    let mut ws = Workspace::new(robot.tree());
    robot.check(&ws, q0, &[("v0", v0)])?;
    check_finite("t_final", &[t_final])?;
    check_finite("dt", &[dt])?;
    if !(dt > 0.0) || t_final < 0.0 {
        return Err(Error::invalid(
            "dt",
            "a positive step and t_final ≥ 0",
            format!("dt = {dt}, t_final = {t_final}"),
        ));
    }
    let steps = (t_final / dt).round() as usize;
    if steps > 100_000_000 {
        return Err(Error::invalid("dt", "at most 10⁸ steps", steps));
    }
    let m = rows_of(robot.tree(), held.contacts)?;
    let mut solver = ConstrainedDynamics::new();
    let mut out = FloatingSimulation::default();
    out.t.reserve(steps + 1);
    out.q.reserve((steps + 1) * nq);
    out.v.reserve((steps + 1) * nv);
    let (mut q, mut v) = (q0.to_vec(), v0.to_vec());
    let mut tau = vec![0.0; nv];
    let mut forces = vec![0.0; m];
    let mut a = vec![0.0; nv];
    let (mut qs, mut vs, mut acc) = (vec![0.0; nq], vec![0.0; nv], vec![0.0; nv]);
    let mut kv = vec![0.0; nv];
    let mut scratch_f = vec![0.0; m];
    let (mut last_v, mut last_a) = (vec![0.0; nv], vec![0.0; nv]);
    for k in 0..=steps {
        let t = k as f64 * dt;
        torque(t, &q, &v, &mut tau)?;
        crate::error::check_vector("torque", &tau, nv)?;
        acceleration(
            robot,
            &mut ws,
            &mut solver,
            held,
            &q,
            &v,
            &tau,
            &mut a,
            &mut forces,
        )?;
        out.t.push(t);
        out.q.extend_from_slice(&q);
        out.v.extend_from_slice(&v);
        out.a.extend_from_slice(&a);
        out.tau.extend_from_slice(&tau);
        out.forces.extend_from_slice(&forces);
        if k == steps {
            break;
        }
        match method {
            FloatingIntegrator::Euler => {
                for (x, y) in v.iter_mut().zip(&a) {
                    *x += dt * y;
                }
                robot.integrate_into(&q, &v, dt, &mut qs)?;
                std::mem::swap(&mut q, &mut qs);
            }
            FloatingIntegrator::Rk4 => {
                // stage velocities k_q = v_s, accelerations a_s; sums in kv (velocity) and acc
                kv.copy_from_slice(&v);
                acc.copy_from_slice(&a);
                last_v.copy_from_slice(&v);
                last_a.copy_from_slice(&a);
                for (stage, h) in [(2.0, 0.5 * dt), (2.0, 0.5 * dt), (1.0, dt)] {
                    robot.integrate_into(&q, &last_v, h, &mut qs)?;
                    for ((x, v0), a0) in vs.iter_mut().zip(&v).zip(&last_a) {
                        *x = v0 + h * a0;
                    }
                    torque(t + h, &qs, &vs, &mut tau)?;
                    acceleration(
                        robot,
                        &mut ws,
                        &mut solver,
                        held,
                        &qs,
                        &vs,
                        &tau,
                        &mut last_a,
                        &mut scratch_f,
                    )?;
                    last_v.copy_from_slice(&vs);
                    for i in 0..nv {
                        kv[i] += stage * vs[i];
                        acc[i] += stage * last_a[i];
                    }
                }
                for x in kv.iter_mut() {
                    *x /= 6.0;
                }
                robot.integrate_into(&q, &kv, dt, &mut qs)?;
                std::mem::swap(&mut q, &mut qs);
                for (x, y) in v.iter_mut().zip(&acc) {
                    *x += dt / 6.0 * y;
                }
            }
        }
    }
    Ok(out)
}
