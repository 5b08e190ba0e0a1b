//! Time integration of the forward dynamics q̈ = FD(q, q̇, τ(t, q, q̇)).
//!
//! Integrators: semi-implicit (symplectic) Euler, q̇ₖ₊₁ = q̇ₖ + h q̈ₖ, qₖ₊₁ = qₖ + h q̇ₖ₊₁;
//! classic fourth-order Runge–Kutta; and Dormand–Prince 5(4) with adaptive steps
//! (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.4–5), whose local error per step is kept
//! below atol + rtol·|x| in the RMS norm. Results are reported on the grid t = 0, dt, 2dt, …

use crate::algorithms::aba::aba;
use crate::control::Controller;
use crate::error::{check_finite, check_vector, Error, Result};
use crate::model::Robot;
use crate::workspace::Workspace;

/// The integration scheme.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Integrator {
    SemiImplicitEuler,
    Rk4,
    /// Adaptive Dormand–Prince 5(4) with relative and absolute tolerances.
    DormandPrince {
        rtol: f64,
        atol: f64,
    },
}

impl Integrator {
    pub fn parse(method: &str, rtol: f64, atol: f64) -> Result<Self> {
        match method {
            "euler" | "semi_implicit_euler" => Ok(Integrator::SemiImplicitEuler),
            "rk4" => Ok(Integrator::Rk4),
            "dopri5" | "dormand_prince" => {
                for (name, v) in [("rtol", rtol), ("atol", atol)] {
                    if !(v.is_finite() && v > 0.0) {
                        return Err(Error::invalid(name, "a finite tolerance > 0", v));
                    }
                }
                Ok(Integrator::DormandPrince { rtol, atol })
            }
            other => Err(Error::invalid(
                "method",
                "\"euler\", \"rk4\" or \"dopri5\"",
                format!("{other:?}"),
            )),
        }
    }
}

/// Where the joint torques come from.
#[non_exhaustive]
pub enum TorqueSource<'a> {
    /// τ = 0.
    Zero,
    /// A constant τ.
    Constant(Vec<f64>),
    /// τₖ held over the k-th output interval [k·dt, (k+1)·dt).
    Schedule(Vec<Vec<f64>>),
    /// A controller, evaluated at every integrator stage.
    Controller(&'a dyn Controller),
    /// Any function τ(t, q, q̇), evaluated at every integrator stage.
    Function(Box<dyn FnMut(f64, &[f64], &[f64], &mut [f64]) -> Result<()> + 'a>),
}

/// Options of [`simulate`]. Build them from the defaults, so that options added later
/// keep their default: `SimulationOptions { dt: 1e-2, ..Default::default() }`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationOptions {
    /// The output interval (and the step of the fixed-step integrators), s.
    pub dt: f64,
    pub integrator: Integrator,
    /// Apply the joints' viscous and Coulomb friction.
    pub friction: bool,
}

impl Default for SimulationOptions {
    /// dt = 1 ms, RK4, no friction.
    fn default() -> Self {
        SimulationOptions {
            dt: 1e-3,
            integrator: Integrator::Rk4,
            friction: false,
        }
    }
}

/// The sampled motion: row k of each array is the state at `t[k]`.
#[derive(Debug, Clone, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Simulation {
    pub t: Vec<f64>,
    pub q: Vec<Vec<f64>>,
    pub qd: Vec<Vec<f64>>,
    pub qdd: Vec<Vec<f64>>,
    pub tau: Vec<Vec<f64>>,
    /// Integrator steps taken (accepted and rejected, for Dormand–Prince).
    pub steps: usize,
}

struct Dynamics<'r, 's> {
    robot: &'r Robot,
    ws: Workspace,
    ctrl_ws: Option<Workspace>,
    source: TorqueSource<'s>,
    friction: bool,
    interval: usize,
    tau: Vec<f64>,
    total: Vec<f64>,
    f: Vec<f64>,
}

impl Dynamics<'_, '_> {
    /// τ at (t, q, q̇) into self.tau.
    fn torque(&mut self, t: f64, q: &[f64], qd: &[f64]) -> Result<()> {
        match &mut self.source {
            TorqueSource::Zero => self.tau.fill(0.0),
            TorqueSource::Constant(c) => self.tau.copy_from_slice(c),
            TorqueSource::Schedule(s) => {
                let k = self.interval.min(s.len() - 1);
                self.tau.copy_from_slice(&s[k]);
            }
            TorqueSource::Controller(c) => c.torque(
                self.ctrl_ws.as_mut().expect("controller workspace"),
                t,
                q,
                qd,
                &mut self.tau,
            )?,
            TorqueSource::Function(f) => {
                f(t, q, qd, &mut self.tau)?;
                check_finite("torque", &self.tau)?;
            }
        }
        Ok(())
    }

    /// q̈ = FD(q, q̇, τ(t, q, q̇) + τ_f(q̇)) into `qdd`.
    fn accel(&mut self, t: f64, q: &[f64], qd: &[f64], qdd: &mut [f64]) -> Result<()> {
        self.torque(t, q, qd)?;
        self.total.copy_from_slice(&self.tau);
        if self.friction {
            self.robot.friction_torques_into(qd, &mut self.f);
            for (a, b) in self.total.iter_mut().zip(&self.f) {
                *a += b;
            }
        }
        let a = aba(self.robot, &mut self.ws, q, qd, &self.total)?;
        qdd.copy_from_slice(a.as_slice());
        Ok(())
    }
}

/// Integrates from (q0, q̇0) at t = 0 to `t_final`, reporting on the grid of `options.dt`.
/// `progress` is called with the fraction done after each output interval.
///
/// ```
/// use robodyn::{models, simulate::{simulate, Integrator, SimulationOptions, TorqueSource}};
/// let pendulum = models::double_pendulum(1.0, 1.0, 1.0, 1.0).unwrap();
/// let options = SimulationOptions { dt: 1e-2, integrator: Integrator::Rk4, ..Default::default() };
/// let sim = simulate(&pendulum, &[0.5, 0.0], &[0.0, 0.0], 1.0, TorqueSource::Zero, options, None).unwrap();
/// assert_eq!(sim.t.len(), 101);
/// let e = |k: usize| pendulum.kinetic_energy(&sim.q[k], &sim.qd[k]).unwrap() + pendulum.potential_energy(&sim.q[k]).unwrap();
/// assert!((e(100) - e(0)).abs() < 1e-6);
/// ```
pub fn simulate(
    robot: &Robot,
    q0: &[f64],
    qd0: &[f64],
    t_final: f64,
    source: TorqueSource<'_>,
    options: SimulationOptions,
    mut progress: Option<&mut dyn FnMut(f64)>,
) -> Result<Simulation> {
    let n = robot.n();
    check_vector("q0", q0, n)?;
    check_vector("qd0", qd0, n)?;
    if !(t_final.is_finite() && t_final >= 0.0) {
        return Err(Error::invalid("t_final", "a finite time ≥ 0", t_final));
    }
    let dt = options.dt;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::invalid("dt", "a finite step > 0", dt));
    }
    let steps = (t_final / dt - 1e-9).ceil().max(0.0) as usize;
    if steps > 100_000_000 {
        return Err(Error::invalid(
            "dt",
            "at most 1e8 output steps",
            format!("{steps} steps for t_final = {t_final}, dt = {dt}"),
        ));
    }
    match &source {
        TorqueSource::Constant(c) => check_vector("torque", c, n)?,
        TorqueSource::Schedule(s) => {
            if s.is_empty() {
                return Err(Error::shape("torque", "at least one row", "none"));
            }
            for row in s {
                check_vector("torque", row, n)?;
            }
        }
        TorqueSource::Controller(c) if c.n() != n => {
            return Err(Error::shape(
                "torque",
                format!("a controller for {n} joints"),
                format!("one for {}", c.n()),
            ));
        }
        _ => {}
    }
    let ctrl_ws = match &source {
        TorqueSource::Controller(c) => Some(Workspace::new(c.model())),
        _ => None,
    };
    let mut dynamics = Dynamics {
        robot,
        ws: Workspace::new(robot),
        ctrl_ws,
        source,
        friction: options.friction,
        interval: 0,
        tau: vec![0.0; n],
        total: vec![0.0; n],
        f: vec![0.0; n],
    };
    let mut out = Simulation::default();
    let mut q = q0.to_vec();
    let mut qd = qd0.to_vec();
    let mut qdd = vec![0.0; n];
    let mut h_adaptive = dt.min(1e-3);
    let mut stepper = Stepper::new(n);
    for k in 0..=steps {
        let t = (k as f64 * dt).min(t_final);
        dynamics.interval = k;
        dynamics.accel(t, &q, &qd, &mut qdd)?;
        out.t.push(t);
        out.q.push(q.clone());
        out.qd.push(qd.clone());
        out.qdd.push(qdd.clone());
        out.tau.push(dynamics.tau.clone());
        if k == steps {
            break;
        }
        let t_next = ((k + 1) as f64 * dt).min(t_final);
        let h = t_next - t;
        match options.integrator {
            Integrator::SemiImplicitEuler => {
                for j in 0..n {
                    qd[j] += h * qdd[j];
                    q[j] += h * qd[j];
                }
                out.steps += 1;
            }
            Integrator::Rk4 => {
                stepper.rk4(&mut dynamics, t, h, &mut q, &mut qd, &qdd)?;
                out.steps += 1;
            }
            Integrator::DormandPrince { rtol, atol } => {
                out.steps += stepper.dopri5(
                    &mut dynamics,
                    t,
                    t_next,
                    &mut h_adaptive,
                    rtol,
                    atol,
                    &mut q,
                    &mut qd,
                )?;
            }
        }
        if q.iter().chain(qd.iter()).any(|x| !x.is_finite()) {
            return Err(Error::invalid(
                "simulate",
                "a bounded motion",
                format!("a state that diverged at t = {t_next}"),
            ));
        }
        if let Some(p) = progress.as_mut() {
            p((k + 1) as f64 / steps as f64);
        }
    }
    Ok(out)
}

/// Stage buffers for the Runge–Kutta schemes. The state is x = (q, q̇), ẋ = (q̇, q̈).
struct Stepper {
    kq: Vec<Vec<f64>>,
    kv: Vec<Vec<f64>>,
    q: Vec<f64>,
    v: Vec<f64>,
    q5: Vec<f64>,
    v5: Vec<f64>,
}

// Dormand–Prince 5(4) tableau.
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// Fifth-order weights (the last row of A, FSAL) and the error weights b₅ − b₄.
const B5: [f64; 7] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
    0.0,
];
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

impl Stepper {
    /// Stage s: kq[s] = v, kv[s] = q̈(t, q, v) at the stage state held in self.q, self.v.
    fn stage(&mut self, d: &mut Dynamics, s: usize, t: f64) -> Result<()> {
        self.kq[s].copy_from_slice(&self.v);
        let mut a = std::mem::take(&mut self.kv[s]);
        let r = d.accel(t, &self.q, &self.v, &mut a);
        self.kv[s] = a;
        r
    }

    fn new(n: usize) -> Self {
        Stepper {
            kq: vec![vec![0.0; n]; 7],
            kv: vec![vec![0.0; n]; 7],
            q: vec![0.0; n],
            v: vec![0.0; n],
            q5: vec![0.0; n],
            v5: vec![0.0; n],
        }
    }

    fn rk4(
        &mut self,
        d: &mut Dynamics,
        t: f64,
        h: f64,
        q: &mut [f64],
        qd: &mut [f64],
        qdd0: &[f64],
    ) -> Result<()> {
        let n = q.len();
        self.kq[0].copy_from_slice(qd);
        self.kv[0].copy_from_slice(qdd0);
        for (s, c) in [(1usize, 0.5), (2, 0.5), (3, 1.0)] {
            for j in 0..n {
                self.q[j] = q[j] + c * h * self.kq[s - 1][j];
                self.v[j] = qd[j] + c * h * self.kv[s - 1][j];
            }
            self.stage(d, s, t + c * h)?;
        }
        for j in 0..n {
            q[j] += h / 6.0
                * (self.kq[0][j] + 2.0 * self.kq[1][j] + 2.0 * self.kq[2][j] + self.kq[3][j]);
            qd[j] += h / 6.0
                * (self.kv[0][j] + 2.0 * self.kv[1][j] + 2.0 * self.kv[2][j] + self.kv[3][j]);
        }
        Ok(())
    }

    /// Advances from t0 to t1 with adaptive steps; `h` carries the step size between calls.
    #[allow(clippy::too_many_arguments)]
    fn dopri5(
        &mut self,
        d: &mut Dynamics,
        t0: f64,
        t1: f64,
        h: &mut f64,
        rtol: f64,
        atol: f64,
        q: &mut [f64],
        qd: &mut [f64],
    ) -> Result<usize> {
        let n = q.len();
        let mut t = t0;
        let mut taken = 0usize;
        while t < t1 {
            let step = h.min(t1 - t);
            let last = step >= t1 - t;
            self.q.copy_from_slice(q);
            self.v.copy_from_slice(qd);
            self.stage(d, 0, t)?;
            for s in 1..7 {
                for j in 0..n {
                    let (mut dq, mut dv) = (0.0, 0.0);
                    for (i, aij) in A[s].iter().enumerate().take(s) {
                        dq += aij * self.kq[i][j];
                        dv += aij * self.kv[i][j];
                    }
                    self.q[j] = q[j] + step * dq;
                    self.v[j] = qd[j] + step * dv;
                }
                self.stage(d, s, t + C[s] * step)?;
            }
            // Error estimate, RMS over (q, q̇).
            let mut err = 0.0;
            for j in 0..n {
                let (mut eq, mut ev, mut dq, mut dv) = (0.0, 0.0, 0.0, 0.0);
                for i in 0..7 {
                    eq += E[i] * self.kq[i][j];
                    ev += E[i] * self.kv[i][j];
                    dq += B5[i] * self.kq[i][j];
                    dv += B5[i] * self.kv[i][j];
                }
                self.q5[j] = q[j] + step * dq;
                self.v5[j] = qd[j] + step * dv;
                let sq = atol + rtol * q[j].abs().max(self.q5[j].abs());
                let sv = atol + rtol * qd[j].abs().max(self.v5[j].abs());
                err += (step * eq / sq).powi(2) + (step * ev / sv).powi(2);
            }
            let err = (err / (2 * n).max(1) as f64).sqrt();
            taken += 1;
            if !err.is_finite() {
                *h = step * 0.2;
            } else if err <= 1.0 {
                t = if last { t1 } else { t + step };
                q.copy_from_slice(&self.q5);
                qd.copy_from_slice(&self.v5);
                let factor = if err == 0.0 {
                    5.0
                } else {
                    (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
                };
                if !last || factor < 1.0 {
                    *h = step * factor;
                }
            } else {
                *h = step * (0.9 * err.powf(-0.2)).clamp(0.2, 1.0);
            }
            if *h < 1e-14 * t1.abs().max(1.0) {
                return Err(Error::invalid(
                    "simulate",
                    "a step size the tolerances allow",
                    format!("a step below {:.1e} s at t = {t}", *h),
                ));
            }
            if taken > 10_000_000 {
                return Err(Error::invalid(
                    "simulate",
                    "at most 1e7 steps per output interval",
                    "more (tolerances too tight?)",
                ));
            }
        }
        Ok(taken)
    }
}

impl Robot {
    /// Simulates the robot from (q0, q̇0) for `t_final` seconds; see [`simulate`].
    pub fn simulate(
        &self,
        q0: &[f64],
        qd0: &[f64],
        t_final: f64,
        source: TorqueSource<'_>,
        options: SimulationOptions,
    ) -> Result<Simulation> {
        simulate(self, q0, qd0, t_final, source, options, None)
    }
}
