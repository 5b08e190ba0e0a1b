//! Linearisation of the dynamics and the Jacobians of one integration step, for linear
//! control (LQR) and for iLQR/DDP.
//!
//! With x = [q; q̇] and ẋ = f(x, τ) = [q̇; FD(q, q̇, τ)], the continuous-time Jacobians are
//!
//! ```text
//! A = ∂f/∂x = ⎡  0      1    ⎤    B = ∂f/∂τ = ⎡ 0  ⎤
//!             ⎣ ∂q̈/∂q  ∂q̈/∂q̇ ⎦                ⎣ H⁻¹ ⎦
//! ```
//!
//! from the forward-dynamics derivatives ([`super::aba_derivatives`]). One step of length
//! h of the simulator's integrators ([`crate::simulate`]), τ held constant over the step:
//!
//! - semi-implicit Euler, q̇' = q̇ + h q̈, q' = q + h q̇': with F_q = ∂q̈/∂q, F_v = ∂q̈/∂q̇,
//!   ∂q̇'/∂q = hF_q, ∂q̇'/∂q̇ = 1 + hF_v, ∂q'/∂q = 1 + h²F_q, ∂q'/∂q̇ = h(1 + hF_v),
//!   ∂q̇'/∂τ = hH⁻¹, ∂q'/∂τ = h²H⁻¹;
//! - classic Runge–Kutta, x' = x + h/6 (k₁ + 2k₂ + 2k₃ + k₄), kₛ = f(xₛ, τ) at
//!   xₛ = x + cₛh kₛ₋₁ (c = ½, ½, 1): by the chain rule ∂kₛ/∂x = Aₛ(1 + cₛh ∂kₛ₋₁/∂x) and
//!   ∂kₛ/∂τ = cₛh Aₛ ∂kₛ₋₁/∂τ + Bₛ, with Aₛ, Bₛ the Jacobians at xₛ (four evaluations of
//!   the forward-dynamics derivatives). The chain rule through the stages is written once
//!   for any scalar: [`crate::batch::linearize_rows`] runs the four stages on four states
//!   at once, SIMD across states.
//!
//! With `friction`, q̈ = FD(q, q̇, τ + τ_f(q̇)) with the joints' friction τ_f = −(Bq̇ +
//! Tc·sign q̇) (as [`crate::algorithms::forward_dynamics::forward_dynamics_with_friction`]):
//! the viscous term adds −H⁻¹B to ∂q̈/∂q̇; the Coulomb term is constant on either side of
//! q̇ᵢ = 0 and its derivative is taken as zero (at q̇ᵢ = 0 too). The step Jacobians are then
//! those of the simulator run with friction and `friction_velocity = 0` (the exact sign
//! law) wherever no q̇ᵢ changes sign within the step; the simulator's regularised Coulomb
//! term Tc·tanh(q̇/v_s) has the further slope Tc/v_s near q̇ᵢ = 0, which is left out.

use super::aba_derivatives::aba_derivatives_unchecked;
use super::check_workspace;
use super::rnea_derivatives::Derivatives;
use crate::dispatch::dispatched;
use crate::error::{check_output, check_vector, Error, Result};
use crate::model::Robot;
use crate::scalar::{F64x4, Real};
use crate::workspace::Workspace;
use nalgebra::DMatrix;

/// The integration scheme of one step in [`step_derivatives`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum StepMethod {
    /// Semi-implicit (symplectic) Euler, as [`crate::simulate::Integrator::SemiImplicitEuler`].
    SemiImplicitEuler,
    /// Classic fourth-order Runge–Kutta, as [`crate::simulate::Integrator::Rk4`].
    #[default]
    Rk4,
}

impl StepMethod {
    /// Parses "euler" (or "semi_implicit_euler") and "rk4".
    pub fn parse(method: &str) -> Result<Self> {
        match method {
            "euler" | "semi_implicit_euler" => Ok(StepMethod::SemiImplicitEuler),
            "rk4" => Ok(StepMethod::Rk4),
            other => Err(Error::invalid(
                "method",
                "\"euler\" or \"rk4\"",
                format!("{other:?}"),
            )),
        }
    }
}

fn check_inputs(robot: &Robot, ws: &Workspace, q: &[f64], qd: &[f64], tau: &[f64]) -> Result<()> {
    check_workspace(robot, ws)?;
    let n = robot.n();
    check_vector("q", q, n)?;
    check_vector("qd", qd, n)?;
    check_vector("tau", tau, n)
}

/// Writes A = [[0, 1], [F_q, F_v]] and B = [[0], [H⁻¹]] from the forward-dynamics
/// derivatives already in `d`.
fn write_continuous(d: &mut Derivatives, n: usize) {
    let Derivatives {
        dqdd_dq,
        dqdd_dqd,
        minv,
        state_jacobian: a,
        input_jacobian: b,
        ..
    } = d;
    a.fill(0.0);
    b.fill(0.0);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
    }
    a.view_mut((n, 0), (n, n)).copy_from(dqdd_dq);
    a.view_mut((n, n), (n, n)).copy_from(dqdd_dqd);
    b.view_mut((n, 0), (n, n)).copy_from(minv);
}

/// (A, B) of ẋ = f(x, τ) at (q, q̇, τ), x = [q; q̇] (2n×2n and 2n×n), as in the [module
/// documentation](self); `friction` includes the joints' friction. Fills
/// `ws.derivatives.state_jacobian` and `.input_jacobian`.
///
/// ```
/// use robodyn::{models, Workspace, algorithms::linearize::linearize};
/// // A cart-pendulum at rest upright is an unstable equilibrium: A has a positive eigenvalue.
/// let cp = models::cart_pendulum(1.0, 0.2, 0.5).unwrap();
/// let mut ws = Workspace::new(&cp);
/// let (a, b) = linearize(&cp, &mut ws, &[0.0, std::f64::consts::PI], &[0.0; 2], &[0.0; 2], false)
///     .unwrap();
/// let eig = a.clone().complex_eigenvalues();
/// // λ = ±√((M + m)g/(Ml)) ≈ ±4.85 s⁻¹ for the pendulum's falling mode.
/// assert!(eig.iter().any(|l| (l.re - 4.852).abs() < 1e-3));
/// assert_eq!(b.shape(), (4, 2));
/// ```
pub fn linearize<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    friction: bool,
) -> Result<(&'w DMatrix<f64>, &'w DMatrix<f64>)> {
    check_inputs(robot, ws, q, qd, tau)?;
    aba_derivatives_unchecked(robot, ws, q, qd, tau, friction)?;
    write_continuous(&mut ws.derivatives, robot.n());
    let d = &ws.derivatives;
    let inputs = [("q", q), ("qd", qd), ("tau", tau)];
    check_output("linearize", d.state_jacobian.as_slice(), &inputs)?;
    check_output("linearize", d.input_jacobian.as_slice(), &inputs)?;
    Ok((&d.state_jacobian, &d.input_jacobian))
}

/// out = A·m for A = [[0, 1], [F_q, F_v]] (2n×2n) and m (2n × `cols`, column-major, as
/// `out`): out = [m_v; F_q m_q + F_v m_v], with F_q, F_v n×n column-major.
#[inline(always)]
fn apply_a<T: Real>(fq: &[T], fv: &[T], m: &[T], out: &mut [T], n: usize, cols: usize) {
    let w = 2 * n;
    let (fq, fv) = (&fq[..n * n], &fv[..n * n]);
    for (mc, oc) in m[..w * cols].chunks_exact(w).zip(out.chunks_exact_mut(w)) {
        let (top, bottom) = oc.split_at_mut(n);
        top.copy_from_slice(&mc[n..]);
        bottom.fill(T::ZERO);
        for k in 0..n {
            let (x, y) = (mc[k], mc[n + k]);
            let (fqk, fvk) = (&fq[k * n..(k + 1) * n], &fv[k * n..(k + 1) * n]);
            for r in 0..n {
                bottom[r] += fqk[r] * x + fvk[r] * y;
            }
        }
    }
}

/// The classic Runge–Kutta stages: (cₛ, weight).
const RK4: [(f64, f64); 4] = [(0.0, 1.0), (0.5, 2.0), (0.5, 2.0), (1.0, 1.0)];

/// Scratch of the Runge–Kutta step Jacobians for any scalar (one state, or four in
/// lanes): the stage state and the previous stage's k, the stages' Jacobians, their
/// weighted sums (column-major), and for the four-state form the step's start and τ.
#[derive(Debug, Clone, Default)]
pub(crate) struct Rk4Scratch<T> {
    n: usize,
    /// x[0..n], x[n..2n]: the stage state; x[2n..4n]: the previous stage's k.
    pub(crate) x: Vec<T>,
    m_x: Vec<T>,
    m_u: Vec<T>,
    k_x: Vec<T>,
    k_u: Vec<T>,
    pub(crate) sum_x: Vec<T>,
    pub(crate) sum_u: Vec<T>,
    pub(crate) q: Vec<T>,
    pub(crate) qd: Vec<T>,
    pub(crate) tau: Vec<T>,
}

impl<T: Real> Rk4Scratch<T> {
    /// Sizes the buffers for `n` joints (a no-op once sized).
    #[inline]
    pub(crate) fn ensure(&mut self, n: usize) {
        if self.n == n && self.x.len() == 4 * n {
            return;
        }
        self.resize(n);
    }

    #[cold]
    fn resize(&mut self, n: usize) {
        let z = |len: usize| vec![T::ZERO; len];
        *self = Rk4Scratch {
            n,
            x: z(4 * n),
            m_x: z(4 * n * n),
            m_u: z(2 * n * n),
            k_x: z(4 * n * n),
            k_u: z(2 * n * n),
            sum_x: z(4 * n * n),
            sum_u: z(2 * n * n),
            q: z(n),
            qd: z(n),
            tau: z(n),
        };
    }

    /// Stage s's state xₛ = x + cₛh kₛ₋₁ (x itself for s = 0) into `self.x[..2n]`, x =
    /// [q; q̇].
    #[inline(always)]
    pub(crate) fn stage_state(&mut self, s: usize, q: &[T], qd: &[T], h: f64) {
        stage_state_of(&mut self.x, s, q, qd, h, self.n);
    }

    /// [`Rk4Scratch::stage_state`] from the start x = [`self.q`; `self.qd`].
    #[inline(always)]
    pub(crate) fn stage_state_from_start(&mut self, s: usize, h: f64) {
        stage_state_of(&mut self.x, s, &self.q, &self.qd, h, self.n);
    }

    /// After stage s's forward-dynamics derivatives F_q, F_v, H⁻¹ and q̈ at xₛ: kₛ, its
    /// Jacobians ∂kₛ/∂x = Aₛ(1 + cₛh ∂kₛ₋₁/∂x), ∂kₛ/∂τ = cₛh Aₛ ∂kₛ₋₁/∂τ + Bₛ, and their
    /// weighted sums.
    #[inline(always)]
    pub(crate) fn stage_update(
        &mut self,
        s: usize,
        h: f64,
        fq: &[T],
        fv: &[T],
        minv: &[T],
        qdd: &[T],
    ) {
        let n = self.n;
        let w = 2 * n;
        let (c, weight) = RK4[s];
        let Rk4Scratch {
            x,
            m_x,
            m_u,
            k_x,
            k_u,
            sum_x,
            sum_u,
            ..
        } = self;
        for j in 0..n {
            x[2 * n + j] = x[n + j];
            x[3 * n + j] = qdd[j];
        }
        let minv = &minv[..n * n];
        if s == 0 {
            // k₁: ∂k/∂x = A₁, ∂k/∂τ = B₁.
            for c in 0..n {
                let (lo, hi) = k_x[w * c..w * (c + 1)].split_at_mut(n);
                lo.fill(T::ZERO);
                hi.copy_from_slice(&fq[n * c..n * c + n]);
                let col = &mut k_x[w * (n + c)..w * (n + c + 1)];
                let (lo, hi) = col.split_at_mut(n);
                lo.fill(T::ZERO);
                lo[c] = T::ONE;
                hi.copy_from_slice(&fv[n * c..n * c + n]);
                let (lo, hi) = k_u[w * c..w * (c + 1)].split_at_mut(n);
                lo.fill(T::ZERO);
                hi.copy_from_slice(&minv[n * c..n * c + n]);
            }
            sum_x.copy_from_slice(k_x);
            sum_u.copy_from_slice(k_u);
            return;
        }
        // M = 1 + c h ∂kₛ₋₁/∂x, then ∂kₛ/∂x = Aₛ M; likewise for τ with Bₛ added.
        let ch = T::splat(c * h);
        for (m, k) in m_x.iter_mut().zip(k_x.iter()) {
            *m = *k * ch;
        }
        for j in 0..w {
            m_x[j + w * j] += T::ONE;
        }
        apply_a(fq, fv, m_x, k_x, n, w);
        for (m, k) in m_u.iter_mut().zip(k_u.iter()) {
            *m = *k * ch;
        }
        apply_a(fq, fv, m_u, k_u, n, n);
        for c in 0..n {
            for (o, m) in k_u[w * c + n..w * (c + 1)]
                .iter_mut()
                .zip(&minv[n * c..n * c + n])
            {
                *o += *m;
            }
        }
        let weight = T::splat(weight);
        for (acc, k) in sum_x.iter_mut().zip(k_x.iter()) {
            *acc += weight * *k;
        }
        for (acc, k) in sum_u.iter_mut().zip(k_u.iter()) {
            *acc += weight * *k;
        }
    }
}

/// The stage state of [`Rk4Scratch::stage_state`] into `x`.
#[inline(always)]
fn stage_state_of<T: Real>(x: &mut [T], s: usize, q: &[T], qd: &[T], h: f64, n: usize) {
    let (c, _) = RK4[s];
    let (state, k) = x.split_at_mut(2 * n);
    let ch = T::splat(c * h);
    for j in 0..n {
        if s == 0 {
            state[j] = q[j];
            state[n + j] = qd[j];
        } else {
            state[j] = q[j] + ch * k[j];
            state[n + j] = qd[j] + ch * k[n + j];
        }
    }
}

dispatched! {
    /// [`Rk4Scratch::stage_update`] for four states.
    pub(crate) fn rk4_stage_update_lanes(
        sc: &mut Rk4Scratch<F64x4>,
        s: usize,
        h: f64,
        fq: &[F64x4],
        fv: &[F64x4],
        minv: &[F64x4],
        qdd: &[F64x4],
    ) {
        sc.stage_update(s, h, fq, fv, minv, qdd)
    }
}

/// (∂x'/∂x, ∂x'/∂τ) of one step x' = step(x, τ, dt) of the simulator's semi-implicit
/// Euler or RK4 (τ constant over the step), x = [q; q̇], as in the [module
/// documentation](self); `friction` includes the joints' friction. Fills `ws.derivatives.state_jacobian` (2n×2n) and
/// `.input_jacobian` (2n×n).
///
/// ```
/// use robodyn::{models, Workspace, algorithms::linearize::{step_derivatives, StepMethod}};
/// let arm = models::double_pendulum(1.0, 1.0, 1.0, 1.0).unwrap();
/// let mut ws = Workspace::new(&arm);
/// let (ad, bd) = step_derivatives(&arm, &mut ws, &[0.3, 0.2], &[0.0; 2], &[0.0; 2], 1e-3,
///     StepMethod::Rk4, false).unwrap();
/// // For a small step, A_d ≈ 1 + h A.
/// assert!((ad[(0, 2)] - 1e-3).abs() < 1e-6 && bd.shape() == (4, 2));
/// ```
#[allow(clippy::too_many_arguments)]
pub fn step_derivatives<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    dt: f64,
    method: StepMethod,
    friction: bool,
) -> Result<(&'w DMatrix<f64>, &'w DMatrix<f64>)> {
    check_inputs(robot, ws, q, qd, tau)?;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::invalid("dt", "a positive finite step", dt));
    }
    let n = robot.n();
    let h = dt;
    match method {
        StepMethod::SemiImplicitEuler => {
            aba_derivatives_unchecked(robot, ws, q, qd, tau, friction)?;
            let d = &mut ws.derivatives;
            let Derivatives {
                dqdd_dq: fq,
                dqdd_dqd: fv,
                minv,
                state_jacobian: a,
                input_jacobian: b,
                ..
            } = d;
            for c in 0..n {
                for r in 0..n {
                    let id = if r == c { 1.0 } else { 0.0 };
                    let vq = h * fq[(r, c)];
                    let vv = id + h * fv[(r, c)];
                    a[(n + r, c)] = vq;
                    a[(n + r, n + c)] = vv;
                    a[(r, c)] = id + h * vq;
                    a[(r, n + c)] = h * vv;
                    b[(n + r, c)] = h * minv[(r, c)];
                    b[(r, c)] = h * h * minv[(r, c)];
                }
            }
        }
        StepMethod::Rk4 => {
            ws.derivatives.ensure(n);
            let mut sc = std::mem::take(&mut ws.derivatives.rk4);
            sc.ensure(n);
            let r = (|| -> Result<()> {
                for s in 0..RK4.len() {
                    sc.stage_state(s, q, qd, h);
                    let (qs, vs) = sc.x[..2 * n].split_at(n);
                    aba_derivatives_unchecked(robot, ws, qs, vs, tau, friction)?;
                    let d = &ws.derivatives;
                    sc.stage_update(
                        s,
                        h,
                        d.dqdd_dq.as_slice(),
                        d.dqdd_dqd.as_slice(),
                        d.minv.as_slice(),
                        ws.qdd.as_slice(),
                    );
                }
                Ok(())
            })();
            let d = &mut ws.derivatives;
            if r.is_ok() {
                // x' = x + h/6 Σ wₛkₛ.
                let step = h / 6.0;
                for (o, x) in d.state_jacobian.as_mut_slice().iter_mut().zip(&sc.sum_x) {
                    *o = x * step;
                }
                for j in 0..2 * n {
                    d.state_jacobian[(j, j)] += 1.0;
                }
                for (o, x) in d.input_jacobian.as_mut_slice().iter_mut().zip(&sc.sum_u) {
                    *o = x * step;
                }
            }
            d.rk4 = sc;
            r?;
        }
    }
    let d = &ws.derivatives;
    let inputs = [("q", q), ("qd", qd), ("tau", tau)];
    check_output("step_derivatives", d.state_jacobian.as_slice(), &inputs)?;
    check_output("step_derivatives", d.input_jacobian.as_slice(), &inputs)?;
    Ok((&d.state_jacobian, &d.input_jacobian))
}

impl Robot {
    /// (A, B) of ẋ = f(x, τ), x = [q; q̇]; see [`linearize`].
    pub fn linearize(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        friction: bool,
    ) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        let mut ws = Workspace::new(self);
        let (a, b) = linearize(self, &mut ws, q, qd, tau, friction)?;
        let inputs = [("q", q), ("qd", qd), ("tau", tau)];
        check_output("linearize", a.as_slice(), &inputs)?;
        check_output("linearize", b.as_slice(), &inputs)?;
        Ok((a.clone(), b.clone()))
    }

    /// (∂x'/∂x, ∂x'/∂τ) of one integration step; see [`step_derivatives`].
    pub fn step_derivatives(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        dt: f64,
        method: StepMethod,
        friction: bool,
    ) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        let mut ws = Workspace::new(self);
        let (a, b) = step_derivatives(self, &mut ws, q, qd, tau, dt, method, friction)?;
        let inputs = [("q", q), ("qd", qd), ("tau", tau)];
        check_output("step_derivatives", a.as_slice(), &inputs)?;
        check_output("step_derivatives", b.as_slice(), &inputs)?;
        Ok((a.clone(), b.clone()))
    }
}
