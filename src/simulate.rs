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
    /// τₖ held over the k-th output interval [k·dt, (k+1)·dt): one row per interval (the
    /// last row is also reported at the final sample); a table with fewer rows than
    /// intervals is an error.
    Schedule(Vec<Vec<f64>>),
    /// A controller, evaluated at every integrator stage.
    Controller(&'a dyn Controller),
    /// Any function τ(t, q, q̇), evaluated at every integrator stage. Its errors stop the
    /// simulation and are returned unchanged.
    Function(Box<dyn FnMut(f64, &[f64], &[f64], &mut [f64]) -> Result<()> + 'a>),
}

/// The default velocity scale v_s of the regularised Coulomb friction, rad/s (m/s for a
/// prismatic joint); see [`SimulationOptions::friction_velocity`].
pub const DEFAULT_FRICTION_VELOCITY: f64 = 1e-2;

/// The smallest step Dormand–Prince may take, as a fraction of the output step `dt`.
pub const MIN_STEP_FRACTION: f64 = 1e-6;

/// The most steps Dormand–Prince may take within one output interval.
pub const MAX_STEPS_PER_INTERVAL: usize = 100_000;

/// The most output intervals one simulation may have.
const MAX_INTERVALS: f64 = 1e12;

/// Options of [`simulate`]. Build them from the defaults, so that options added later
/// keep their default: `SimulationOptions { dt: 1e-2, ..Default::default() }`, or
/// [`SimulationOptions::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationOptions {
    /// The output step: samples are reported at t = 0, dt, 2dt, …
    pub dt: f64,
    pub integrator: Integrator,
    /// Apply the joints' viscous and Coulomb friction.
    pub friction: bool,
    /// Velocity scale v_s of the Coulomb term (≥ 0). The integrators use the regularised
    /// friction τ_f = −(B·q̇ + Tc·tanh(q̇/v_s)) (Tc = Tc⁺ for q̇ > 0, |Tc⁻| for q̇ < 0), which
    /// tends to the discontinuous −(B·q̇ + Tc·sign q̇) as v_s → 0 and differs from it by
    /// less than 1 % of Tc for |q̇| > 2.7·v_s. Near q̇ = 0 it acts as a stiff viscous term of
    /// gain Tc/v_s, so the time constant of a sticking joint is about Hᵢᵢ·v_s/Tc: a
    /// fixed-step integrator needs dt below about 2·Hᵢᵢ·v_s/Tc, and v_s = 0 (the exact
    /// discontinuity) makes the adaptive scheme collapse its step.
    pub friction_velocity: f64,
    /// Keep every k-th sample (k ≥ 1; the final sample is always kept).
    pub store_every: usize,
    /// Refuse a simulation whose samples need more bytes than this; `None`: the memory the
    /// machine has available (`MemAvailable` of /proc/meminfo, where there is one).
    pub max_memory: Option<u64>,
}

impl SimulationOptions {
    /// Output step `dt` and `integrator`, no friction, every sample kept.
    pub fn new(dt: f64, integrator: Integrator) -> Self {
        SimulationOptions {
            dt,
            integrator,
            friction: false,
            friction_velocity: DEFAULT_FRICTION_VELOCITY,
            store_every: 1,
            max_memory: None,
        }
    }
}

impl Default for SimulationOptions {
    /// dt = 1 ms, RK4, no friction, every sample kept.
    fn default() -> Self {
        SimulationOptions::new(1e-3, Integrator::Rk4)
    }
}

/// The sampled motion: sample k is the state at `t[k]`; `q`, `qd`, `qdd` and `tau` hold
/// one row of n values per sample, row after row. Built only by [`simulate`] (and by
/// deserialisation, which checks that every table has one row of n values per sample), so
/// its tables always agree in length.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "SimulationTables"))]
pub struct Simulation {
    n: usize,
    t: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    tau: Vec<f64>,
    steps: usize,
}

/// The serialised form of a [`Simulation`], checked on the way in.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
struct SimulationTables {
    n: usize,
    t: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    tau: Vec<f64>,
    steps: usize,
}

#[cfg(feature = "serde")]
impl TryFrom<SimulationTables> for Simulation {
    type Error = Error;
    fn try_from(s: SimulationTables) -> Result<Self> {
        let rows = s.t.len().checked_mul(s.n);
        for (name, table) in [("q", &s.q), ("qd", &s.qd), ("qdd", &s.qdd), ("tau", &s.tau)] {
            if rows != Some(table.len()) {
                return Err(Error::invalid(
                    name,
                    format!("{} × {} values (one row per sample)", s.t.len(), s.n),
                    format!("{} values", table.len()),
                ));
            }
        }
        Ok(Simulation {
            n: s.n,
            t: s.t,
            q: s.q,
            qd: s.qd,
            qdd: s.qdd,
            tau: s.tau,
            steps: s.steps,
        })
    }
}

impl Simulation {
    /// A record from its tables (n values per sample in each; `steps` integrator steps), as
    /// a simulation other than [`simulate`] makes it (with contacts:
    /// [`crate::contact::simulate`]). Tables of another length are an error.
    pub fn from_samples(
        n: usize,
        t: Vec<f64>,
        q: Vec<f64>,
        qd: Vec<f64>,
        qdd: Vec<f64>,
        tau: Vec<f64>,
        steps: usize,
    ) -> Result<Self> {
        let rows = t.len().checked_mul(n);
        for (name, table) in [("q", &q), ("qd", &qd), ("qdd", &qdd), ("tau", &tau)] {
            if rows != Some(table.len()) {
                return Err(Error::invalid(
                    name,
                    format!("{} × {} values (one row per sample)", t.len(), n),
                    format!("{} values", table.len()),
                ));
            }
        }
        Ok(Simulation {
            n,
            t,
            q,
            qd,
            qdd,
            tau,
            steps,
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// Number of joints (the width of a row).
    pub fn n(&self) -> usize {
        self.n
    }
    /// The sample times, s.
    pub fn t(&self) -> &[f64] {
        &self.t
    }
    /// q of every sample, row after row (`len() × n` values).
    pub fn q(&self) -> &[f64] {
        &self.q
    }
    /// q̇ of every sample, row after row.
    pub fn qd(&self) -> &[f64] {
        &self.qd
    }
    /// q̈ of every sample, row after row.
    pub fn qdd(&self) -> &[f64] {
        &self.qdd
    }
    /// τ of every sample, row after row.
    pub fn tau(&self) -> &[f64] {
        &self.tau
    }
    /// Integrator steps taken (accepted and rejected, for Dormand–Prince).
    pub fn steps(&self) -> usize {
        self.steps
    }
    fn row<'a>(&self, data: &'a [f64], k: usize) -> &'a [f64] {
        assert!(
            k < self.len(),
            "sample {k} of a simulation of {} samples",
            self.len()
        );
        &data[k * self.n..(k + 1) * self.n]
    }
    /// q at sample k.
    ///
    /// # Panics
    /// If `k >= len()`, as slice indexing does.
    pub fn q_at(&self, k: usize) -> &[f64] {
        self.row(&self.q, k)
    }
    /// q̇ at sample k (panics if `k >= len()`).
    pub fn qd_at(&self, k: usize) -> &[f64] {
        self.row(&self.qd, k)
    }
    /// q̈ at sample k (panics if `k >= len()`).
    pub fn qdd_at(&self, k: usize) -> &[f64] {
        self.row(&self.qdd, k)
    }
    /// τ at sample k (panics if `k >= len()`).
    pub fn tau_at(&self, k: usize) -> &[f64] {
        self.row(&self.tau, k)
    }
    /// The rows of q, one per sample.
    pub fn q_rows(&self) -> std::slice::ChunksExact<'_, f64> {
        self.q.chunks_exact(self.n.max(1))
    }
    /// The rows of q̇, one per sample.
    pub fn qd_rows(&self) -> std::slice::ChunksExact<'_, f64> {
        self.qd.chunks_exact(self.n.max(1))
    }
    /// The rows of τ, one per sample.
    pub fn tau_rows(&self) -> std::slice::ChunksExact<'_, f64> {
        self.tau.chunks_exact(self.n.max(1))
    }
    /// The bytes that `samples` samples of an n-joint simulation occupy: (1 + 4n)·8 each.
    pub fn bytes_needed(n: usize, samples: u64) -> u64 {
        samples.saturating_mul((1 + 4 * n as u64) * 8)
    }
    /// The number of samples a simulation over `t_final` with `options` reports.
    pub fn samples(t_final: f64, options: &SimulationOptions) -> Result<u64> {
        let intervals = output_intervals(t_final, options.dt)?;
        Ok(stored_samples(intervals, options.store_every.max(1) as u64))
    }
}

fn output_intervals(t_final: f64, dt: f64) -> Result<u64> {
    if !(t_final.is_finite() && t_final >= 0.0) {
        return Err(Error::invalid("t_final", "a finite time ≥ 0", t_final));
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::invalid("dt", "a finite step > 0", dt));
    }
    let intervals = (t_final / dt - 1e-9).ceil().max(0.0);
    if intervals > MAX_INTERVALS {
        return Err(Error::invalid(
            "dt",
            format!("a step giving at most 1e12 output intervals over t_final = {t_final} s"),
            format!("{dt:e} ({intervals:.1e} intervals)"),
        ));
    }
    Ok(intervals as u64)
}

fn stored_samples(intervals: u64, every: u64) -> u64 {
    intervals / every + 1 + u64::from(intervals % every != 0)
}

/// The memory the machine has available for new allocations, from /proc/meminfo
/// (`None` where it cannot be read).
pub fn available_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib.saturating_mul(1024))
}

struct Dynamics<'r, 's> {
    robot: &'r Robot,
    ws: Workspace,
    ctrl_ws: Option<Workspace>,
    source: TorqueSource<'s>,
    friction: bool,
    friction_velocity: f64,
    interval: usize,
    tau: Vec<f64>,
    total: Vec<f64>,
}

/// Joint friction with the Coulomb term regularised over the velocity scale `vs`
/// (see [`SimulationOptions::friction_velocity`]); the exact sign law when `vs` = 0.
#[inline]
fn friction_torque(f: &crate::model::Friction, qd: f64, vs: f64) -> f64 {
    if vs == 0.0 {
        return f.torque(qd);
    }
    let s = (qd / vs).tanh();
    let coulomb = if qd >= 0.0 {
        f.coulomb_positive * s
    } else {
        -f.coulomb_negative * s
    };
    -(f.viscous * qd + coulomb)
}

#[cold]
fn diverged(t: f64, q: &[f64], qd: &[f64]) -> Error {
    let quantity = if q.iter().any(|x| !x.is_finite()) {
        "q"
    } else if qd.iter().any(|x| !x.is_finite()) {
        "q̇"
    } else {
        "q̈"
    };
    Error::Diverged {
        time: t,
        quantity: quantity.to_string(),
    }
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
            TorqueSource::Controller(c) => {
                let ws = match self.ctrl_ws.as_mut() {
                    Some(ws) => ws,
                    None => self.ctrl_ws.insert(Workspace::new(c.model())),
                };
                let torque = c.torque(ws, t, q, qd, &mut self.tau);
                if matches!(torque, Err(Error::Overflow { .. }))
                    || self.tau.iter().any(|x| !x.is_finite())
                {
                    return Err(Error::Diverged {
                        time: t,
                        quantity: "the controller's torque".to_string(),
                    });
                }
                torque?;
            }
            TorqueSource::Function(f) => {
                f(t, q, qd, &mut self.tau)?;
                check_finite("torque", &self.tau)?;
            }
        }
        Ok(())
    }

    /// q̈ = FD(q, q̇, τ(t, q, q̇) + τ_f(q̇)) into `qdd`; a state that is no longer finite
    /// is reported as the divergence it is.
    fn accel(&mut self, t: f64, q: &[f64], qd: &[f64], qdd: &mut [f64]) -> Result<()> {
        if q.iter().chain(qd).any(|x| !x.is_finite()) {
            return Err(diverged(t, q, qd));
        }
        self.torque(t, q, qd)?;
        self.total.copy_from_slice(&self.tau);
        if self.friction {
            let vs = self.friction_velocity;
            self.robot.add_friction_torques(
                qd,
                1.0,
                |f, v| friction_torque(f, v, vs),
                &mut self.total,
            );
        }
        let a = match aba(self.robot, &mut self.ws, q, qd, &self.total) {
            Err(Error::Overflow { .. }) => return Err(diverged(t, q, qd)),
            a => a?,
        };
        qdd.copy_from_slice(a.as_slice());
        Ok(())
    }
}

/// A hook called with the simulated time after every output interval (and every 64
/// adaptive steps within one): progress reports, and cancellation — an `Err` it returns
/// stops the simulation and is returned unchanged.
pub type Monitor<'a> = &'a mut dyn FnMut(f64) -> Result<()>;

/// Integrates from (q0, q̇0) at t = 0 to `t_final`, reporting on the grid of `options.dt`
/// (every `options.store_every`-th sample, and the last). `monitor`, when given, is called
/// with the simulated time as the integration goes (see [`Monitor`]).
///
/// Errors name the argument at fault; a state that stops being finite is
/// [`Error::Diverged`] with its time, an adaptive step below `dt`·[`MIN_STEP_FRACTION`] or
/// more than [`MAX_STEPS_PER_INTERVAL`] steps in one output interval is
/// [`Error::StepCollapse`], and samples that would need more memory than
/// `options.max_memory` (by default, the machine's available memory) are
/// [`Error::OutOfMemory`], before anything is integrated.
///
/// ```
/// use robodyn::{models, simulate::{simulate, Integrator, SimulationOptions, TorqueSource}};
/// let pendulum = models::double_pendulum(1.0, 1.0, 1.0, 1.0).unwrap();
/// let options = SimulationOptions { dt: 1e-2, integrator: Integrator::Rk4, ..Default::default() };
/// let sim = simulate(&pendulum, &[0.5, 0.0], &[0.0, 0.0], 1.0, TorqueSource::Zero, options, None).unwrap();
/// assert_eq!(sim.len(), 101);
/// let e = |k: usize| pendulum.kinetic_energy(sim.q_at(k), sim.qd_at(k)).unwrap() + pendulum.potential_energy(sim.q_at(k)).unwrap();
/// assert!((e(100) - e(0)).abs() < 1e-6);
/// ```
pub fn simulate(
    robot: &Robot,
    q0: &[f64],
    qd0: &[f64],
    t_final: f64,
    source: TorqueSource<'_>,
    options: SimulationOptions,
    mut monitor: Option<Monitor<'_>>,
) -> Result<Simulation> {
    let n = robot.n();
    check_vector("q0", q0, n)?;
    check_vector("qd0", qd0, n)?;
    let dt = options.dt;
    let intervals = output_intervals(t_final, dt)?;
    if options.store_every == 0 {
        return Err(Error::invalid("store_every", "an integer ≥ 1", 0));
    }
    let vs = options.friction_velocity;
    if !(vs.is_finite() && vs >= 0.0) {
        return Err(Error::invalid(
            "friction_velocity",
            "a finite velocity ≥ 0",
            vs,
        ));
    }
    let every = options.store_every as u64;
    let samples = stored_samples(intervals, every);
    let needed = Simulation::bytes_needed(n, samples);
    if let Some(available) = options.max_memory.or_else(available_memory) {
        if needed > available {
            let k = needed.div_ceil(available.max(1)).saturating_mul(every);
            return Err(Error::OutOfMemory {
                argument: "simulate".to_string(),
                needed,
                available,
                hint: format!(
                    "{samples} samples of {} bytes; keep every k-th sample (store_every ≥ {k}), or shorten t_final or enlarge dt",
                    Simulation::bytes_needed(n, 1)
                ),
            });
        }
    }
    match &source {
        TorqueSource::Constant(c) => check_vector("torque", c, n)?,
        TorqueSource::Schedule(s) => {
            let rows = s.len() as u64;
            if rows < intervals.max(1) {
                return Err(Error::shape(
                    "torque",
                    format!(
                        "a table of at least {} rows (one per output interval of dt = {dt} s over t_final = {t_final} s)",
                        intervals.max(1)
                    ),
                    format!("{rows} rows"),
                ));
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
        friction_velocity: vs,
        interval: 0,
        tau: vec![0.0; n],
        total: vec![0.0; n],
    };
    let capacity = usize::try_from(samples).unwrap_or(usize::MAX);
    let rows = capacity.saturating_mul(n);
    let mut out = Simulation {
        n,
        t: Vec::with_capacity(capacity),
        q: Vec::with_capacity(rows),
        qd: Vec::with_capacity(rows),
        qdd: Vec::with_capacity(rows),
        tau: Vec::with_capacity(rows),
        steps: 0,
    };
    let mut q = q0.to_vec();
    let mut qd = qd0.to_vec();
    let mut qdd = vec![0.0; n];
    let mut h_adaptive = dt.min(1e-3);
    let mut stepper = Stepper::new(n);
    let adaptive = matches!(options.integrator, Integrator::DormandPrince { .. });
    for k in 0..=intervals {
        let t = (k as f64 * dt).min(t_final);
        dynamics.interval = usize::try_from(k).unwrap_or(usize::MAX);
        let store = k % every == 0 || k == intervals;
        // The fixed-step schemes need q̈ at every output point; the adaptive one only where
        // a sample is stored.
        if store || !adaptive {
            dynamics.accel(t, &q, &qd, &mut qdd)?;
        }
        if store {
            out.t.push(t);
            out.q.extend_from_slice(&q);
            out.qd.extend_from_slice(&qd);
            out.qdd.extend_from_slice(&qdd);
            out.tau.extend_from_slice(&dynamics.tau);
        }
        if k == intervals {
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
                let limits = StepLimits {
                    h_min: dt * MIN_STEP_FRACTION,
                    rtol,
                    atol,
                    friction: options.friction.then_some(vs),
                };
                out.steps += stepper.dopri5(
                    &mut dynamics,
                    t,
                    t_next,
                    &mut h_adaptive,
                    &limits,
                    &mut q,
                    &mut qd,
                    &mut monitor,
                )?;
            }
        }
        if q.iter().chain(qd.iter()).any(|x| !x.is_finite()) {
            return Err(diverged(t_next, &q, &qd));
        }
        if let Some(m) = monitor.as_mut() {
            m(t_next)?;
        }
    }
    Ok(out)
}

/// The bounds of the adaptive scheme, and what the error message needs.
struct StepLimits {
    h_min: f64,
    rtol: f64,
    atol: f64,
    /// The friction velocity scale when friction is on.
    friction: Option<f64>,
}

impl StepLimits {
    #[cold]
    fn collapse(&self, t: f64, why: String) -> Error {
        let hint = match self.friction {
            Some(vs) => format!(
                "the dynamics are stiff or discontinuous here (friction is on: a larger friction_velocity than {vs} smooths the Coulomb term); loosen rtol/atol or use a fixed-step method"
            ),
            None => "the dynamics are stiff or discontinuous here; loosen rtol/atol or use a fixed-step method".to_string(),
        };
        Error::StepCollapse {
            time: t,
            detail: format!(
                "{why} to meet rtol = {:e}, atol = {:e}; {hint}",
                self.rtol, self.atol
            ),
        }
    }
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

// Dormand–Prince 5(4) tableau (Dormand & Prince 1980), shared with the simulations on the
// configuration space (`contact::simulate`).
pub(crate) const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
pub(crate) const A: [[f64; 6]; 7] = [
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
pub(crate) const E: [f64; 7] = [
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
        limits: &StepLimits,
        q: &mut [f64],
        qd: &mut [f64],
        monitor: &mut Option<Monitor<'_>>,
    ) -> Result<usize> {
        let (rtol, atol) = (limits.rtol, limits.atol);
        let n = q.len();
        let mut t = t0;
        let mut taken = 0usize;
        // A step shortened to end an interval exactly does not carry its size over.
        *h = h.max(limits.h_min);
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
            let rejected = !(err <= 1.0);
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
            if rejected && *h < limits.h_min {
                return Err(limits.collapse(
                    t,
                    format!(
                        "dopri5 needs a step below its floor of {:.1e} s (dt·{MIN_STEP_FRACTION:e})",
                        limits.h_min
                    ),
                ));
            }
            if taken >= MAX_STEPS_PER_INTERVAL && t < t1 {
                return Err(limits.collapse(
                    t,
                    format!(
                        "dopri5 took {taken} steps within the output interval [{t0}, {t1}] s (at most {MAX_STEPS_PER_INTERVAL})"
                    ),
                ));
            }
            if taken % 64 == 0 {
                if let Some(m) = monitor.as_mut() {
                    m(t)?;
                }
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
