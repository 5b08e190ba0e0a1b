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

/// The integrators of [`simulate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FloatingIntegrator {
    Euler,
    Rk4,
    /// Dormand–Prince 5(4) with error control (relative and absolute tolerances), its
    /// steps adapted within each interval dt and ending on the samples.
    Dopri5 {
        rtol: f64,
        atol: f64,
    },
}

impl FloatingIntegrator {
    /// "euler", "rk4" or "dopri5" (with the tolerances 1e-8 and 1e-10).
    pub fn parse(method: &str) -> Result<Self> {
        Self::parse_with(method, 1e-8, 1e-10)
    }

    /// As [`Self::parse`], "dopri5" with the tolerances `rtol`, `atol` (positive).
    pub fn parse_with(method: &str, rtol: f64, atol: f64) -> Result<Self> {
        match method {
            "euler" | "semi_implicit_euler" => Ok(FloatingIntegrator::Euler),
            "rk4" => Ok(FloatingIntegrator::Rk4),
            "dopri5" => {
                if !(rtol > 0.0 && atol > 0.0 && rtol.is_finite() && atol.is_finite()) {
                    return Err(Error::invalid(
                        "rtol",
                        "positive finite tolerances rtol and atol",
                        format!("rtol = {rtol}, atol = {atol}"),
                    ));
                }
                Ok(FloatingIntegrator::Dopri5 { rtol, atol })
            }
            other => Err(Error::invalid(
                "method",
                "\"euler\", \"rk4\" or \"dopri5\"",
                format!("{other:?}"),
            )),
        }
    }
}

// The Dormand–Prince 5(4) tableau of `crate::simulate`: nodes, stage coefficients (the
// last row the fifth-order weights, FSAL) and the error weights b₅ − b₄.
use crate::simulate::{A as DP_A, C as DP_C, E as DP_E};

/// At most this many Dormand–Prince steps in one simulation.
const DP_MAX_STEPS: usize = 10_000_000;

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
    let mut dp = Dopri5Scratch::new(nq, nv, dt);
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
            FloatingIntegrator::Dopri5 { rtol, atol } => {
                let mut stage = |t: f64, q: &[f64], v: &[f64], a: &mut [f64]| -> Result<()> {
                    torque(t, q, v, &mut tau)?;
                    acceleration(
                        robot,
                        &mut ws,
                        &mut solver,
                        held,
                        q,
                        v,
                        &tau,
                        a,
                        &mut scratch_f,
                    )
                };
                let steps_taken = dopri5_interval(
                    robot,
                    &mut stage,
                    t,
                    dt,
                    &mut q,
                    &mut v,
                    &a,
                    &mut dp,
                    (rtol, atol),
                )?;
                dp.taken += steps_taken;
                if dp.taken > DP_MAX_STEPS {
                    return Err(Error::invalid(
                        "rtol",
                        format!("a motion that {DP_MAX_STEPS} adaptive steps integrate"),
                        format!("step {} at t = {t}", dp.taken),
                    ));
                }
            }
        }
    }
    Ok(out)
}

/// The stages and the adapted step of the Dormand–Prince integrator.
struct Dopri5Scratch {
    kq: [Vec<f64>; 7],
    kv: [Vec<f64>; 7],
    dq: Vec<f64>,
    qs: Vec<f64>,
    vs: Vec<f64>,
    q1: Vec<f64>,
    v1: Vec<f64>,
    h: f64,
    taken: usize,
}

impl Dopri5Scratch {
    fn new(nq: usize, nv: usize, dt: f64) -> Self {
        let z = || vec![0.0; nv];
        Dopri5Scratch {
            kq: std::array::from_fn(|_| z()),
            kv: std::array::from_fn(|_| z()),
            dq: z(),
            qs: vec![0.0; nq],
            vs: z(),
            q1: vec![0.0; nq],
            v1: z(),
            h: dt,
            taken: 0,
        }
    }
}

/// Advances (q, v) from t to t + dt by Dormand–Prince steps, each in the tangent space at
/// its start (q ⊕ h Σ aᵢⱼ kⱼ, with the free joint's tangent rate J_r(δ)⁻¹v: the
/// Runge–Kutta–Munthe-Kaas form, Munthe-Kaas 1998), the step size adapted to keep the
/// estimated error within `rtol`·|x| + `atol` per coordinate (RMS norm; the position part
/// measured on the tangent) and cut to end on t + dt. `a0` is v̇ at (t, q, v); `stage`
/// evaluates v̇. Returns the number of steps taken.
#[allow(clippy::too_many_arguments)]
fn dopri5_interval<R: Multibody>(
    robot: &R,
    stage: &mut dyn FnMut(f64, &[f64], &[f64], &mut [f64]) -> Result<()>,
    t: f64,
    dt: f64,
    q: &mut Vec<f64>,
    v: &mut Vec<f64>,
    a0: &[f64],
    s: &mut Dopri5Scratch,
    (rtol, atol): (f64, f64),
) -> Result<usize> {
    let nv = v.len();
    let end = t + dt;
    let mut now = t;
    let mut taken = 0;
    let mut first = a0.to_vec();
    let offset = nv - robot.joint_part(q).len();
    while end - now > 1e-12 * dt {
        let h = s.h.min(end - now);
        s.kq[0].copy_from_slice(v);
        s.kv[0].copy_from_slice(&first);
        for i in 1..7 {
            for j in 0..nv {
                let (mut dq, mut dv) = (0.0, 0.0);
                for k in 0..i {
                    dq += DP_A[i][k] * s.kq[k][j];
                    dv += DP_A[i][k] * s.kv[k][j];
                }
                s.dq[j] = dq;
                s.vs[j] = v[j] + h * dv;
            }
            robot.integrate_into(q, &s.dq, h, &mut s.qs)?;
            stage(now + DP_C[i] * h, &s.qs, &s.vs, &mut s.kv[i])?;
            s.kq[i].copy_from_slice(&s.vs);
            if offset > 0 {
                // Munthe-Kaas: on q ⊕ δ the tangent moves at δ̇ = J_r(δ)⁻¹ v (the free
                // joint's right Jacobian), so that the stages are of the method's order.
                let delta: [f64; 6] = std::array::from_fn(|j| h * s.dq[j]);
                let (_, jr) = crate::floating::free_joint::integrate_jacobians(&delta);
                let rhs = nalgebra::Vector6::from_column_slice(&s.vs[..offset]);
                if let Some(x) = jr.lu().solve(&rhs) {
                    s.kq[i][..offset].copy_from_slice(x.as_slice());
                }
            }
        }
        // The fifth-order step is the last stage's point (FSAL); the error from b − b*.
        s.q1.copy_from_slice(&s.qs);
        s.v1.copy_from_slice(&s.vs);
        let (mut sum, mut count) = (0.0, 0usize);
        let joints = robot.joint_part(q);
        for j in 0..nv {
            let (mut eq, mut ev) = (0.0, 0.0);
            for k in 0..7 {
                eq += DP_E[k] * s.kq[k][j];
                ev += DP_E[k] * s.kv[k][j];
            }
            let size_q = if j >= offset {
                joints[j - offset].abs()
            } else {
                1.0
            };
            let sq = atol + rtol * size_q;
            let sv = atol + rtol * v[j].abs().max(s.v1[j].abs());
            sum += (h * eq / sq).powi(2) + (h * ev / sv).powi(2);
            count += 2;
        }
        let err = (sum / count.max(1) as f64).sqrt();
        if !err.is_finite() {
            return Err(Error::invalid(
                "dt",
                "a motion the adaptive steps can follow",
                format!("a non-finite error estimate at t = {now}"),
            ));
        }
        let factor = if err == 0.0 {
            5.0
        } else {
            (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
        };
        taken += 1;
        if err <= 1.0 {
            now += h;
            std::mem::swap(q, &mut s.q1);
            std::mem::swap(v, &mut s.v1);
            first.copy_from_slice(&s.kv[6]);
            // A step cut short to end on the sample keeps the size it was allowed.
            if h == s.h || factor < 1.0 {
                s.h = h * factor;
            }
        } else {
            s.h = h * factor.min(1.0);
        }
        if s.h < 1e-14 * dt.max(1.0) {
            return Err(Error::invalid(
                "rtol",
                "tolerances the adaptive steps can meet",
                format!("a step below {:.1e} s at t = {now}", s.h),
            ));
        }
    }
    Ok(taken)
}
