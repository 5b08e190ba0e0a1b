//! Inverse kinematics: a joint vector q that puts the tool (or a link) at a given pose.
//!
//! Levenberg–Marquardt on the pose error with the adaptive damping of Sugihara (2011,
//! "Solvability-unconcerned inverse kinematics by the Levenberg–Marquardt method", IEEE
//! T-RO 27(5)). The error of the current pose (R, p) from the target (R_d, p_d) is, in the
//! base frame and in the rows [v; ω] of the geometric Jacobian,
//!
//! ```text
//! e(q) = [ p_d − p ;  log(R_d Rᵀ) ]           (log: the rotation vector θ·a of a rotation)
//! E(q) = ½ eᵀ W e,                            W = diag(mask), six weights ≥ 0
//! (Jᵀ W J + λ 1) Δq = Jᵀ W e,                 λ = E(q) + λ̄
//! q ← clamp(q + Δq, q_min, q_max)
//! ```
//!
//! The damping grows with the error (far from the target the step is a short gradient
//! step, close to it a Gauss–Newton step) and λ̄ keeps the system regular at
//! singularities and for redundant arms. A step that does not lower E is retried with
//! the damping multiplied by ten (Marquardt's safeguard). Joint limits are kept by
//! clamping every iterate, so the answer lies within the limits. An attempt that stalls (E
//! not halved over 8 iterations) or runs out of iterations restarts from a joint vector drawn uniformly within the limits
//! (±π for a revolute joint without limits, ±1 m for a prismatic one) by a seeded
//! generator, so that results are reproducible. The solve succeeds when the weighted
//! residual √(eᵀ W e) is at most `tol`.
//!
//! A weight of zero drops a task row: `[1, 1, 1, 0, 0, 0]` asks for the position only,
//! `[1, 1, 1, 1, 1, 0]` leaves the rotation about the base z axis free.

use super::check_workspace;
use super::forward_kinematics::{joint_poses_unchecked, target_pose};
use super::jacobian::point_jacobian_into;
use crate::error::{check_vector, Error, Result};
use crate::model::{JointKind, Robot};
use crate::spatial::{Mat3, Pose, Vec3};
use crate::workspace::Workspace;
use nalgebra::{DMatrix, DVector};

/// Settings of [`inverse_kinematics`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Weights of the task rows [x, y, z, ωx, ωy, ωz] (base frame), ≥ 0, one at least > 0.
    pub mask: [f64; 6],
    /// Success when the weighted residual √(eᵀ W e) is at most `tol` (m and rad).
    pub tol: f64,
    /// Iterations per attempt.
    pub max_iter: usize,
    /// Restarts from random joint vectors after the first attempt.
    pub max_restarts: usize,
    /// Keep every iterate, and so the answer, within the joint limits.
    pub joint_limits: bool,
    /// Seed of the restarts' random joint vectors.
    pub seed: u64,
    /// λ̄, the constant part of the damping λ = E + λ̄.
    pub damping: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            mask: [1.0; 6],
            tol: 1e-10,
            max_iter: 50,
            max_restarts: 100,
            joint_limits: true,
            seed: 0,
            damping: DEFAULT_DAMPING,
        }
    }
}

/// Iterations over which an attempt must at least halve E, or restart.
const STALL: usize = 8;

/// The default λ̄ of [`IkOptions::damping`].
pub const DEFAULT_DAMPING: f64 = 1e-12;

/// How a solve ended; the joint vector is [`IkWorkspace::q`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkStatus {
    /// Whether the residual reached `tol`.
    pub success: bool,
    /// Iterations over all attempts.
    pub iterations: usize,
    /// Restarts used (0 when the first attempt succeeded).
    pub restarts: usize,
    /// The weighted residual √(eᵀ W e) at the answer.
    pub residual: f64,
}

/// The answer of [`Robot::inverse_kinematics`].
#[derive(Debug, Clone, PartialEq)]
pub struct IkResult {
    /// The joint vector (the best found when the solve failed).
    pub q: DVector<f64>,
    pub success: bool,
    pub iterations: usize,
    pub restarts: usize,
    pub residual: f64,
}

/// The iterates and the normal equations of the Levenberg–Marquardt driver: q and its
/// trial (nq values), the best q found, and the d × d system of the step (d the dimension
/// of the tangent space the step lives in).
#[derive(Debug, Clone)]
pub(crate) struct LmBuffers {
    pub(crate) q: Vec<f64>,
    trial: Vec<f64>,
    best: Vec<f64>,
    dq: Vec<f64>,
    g: Vec<f64>,
    a: Vec<f64>,
}

impl LmBuffers {
    pub(crate) fn new(nq: usize, d: usize) -> Self {
        LmBuffers {
            q: vec![0.0; nq],
            trial: vec![0.0; nq],
            best: vec![0.0; nq],
            dq: vec![0.0; d],
            g: vec![0.0; d],
            a: vec![0.0; d * d],
        }
    }
}

/// A pose-matching least-squares problem for [`levenberg_marquardt`]: the weighted error
/// e(q) of one or more frames from their targets, its Jacobian with respect to a step in
/// the tangent space of q, and the step q ⊕ Δ.
pub(crate) trait IkProblem {
    /// The start of attempt `attempt` into `q`: `q0` (or a default) first, then random
    /// restarts drawn by `rng`; within the limits when they are kept.
    fn start(&self, attempt: usize, q0: Option<&[f64]>, rng: &mut Rng, q: &mut [f64]);
    /// Places the frames at `q` and returns E(q) = ½ eᵀ W e, keeping e for
    /// [`IkProblem::normal_equations`].
    fn evaluate(&mut self, q: &[f64]) -> f64;
    /// JᵀWJ (its lower triangle, row-major d × d) into `a` and JᵀWe into `g`, at the q
    /// last evaluated.
    fn normal_equations(&mut self, a: &mut [f64], g: &mut [f64]);
    /// `trial` = q ⊕ Δ, within the limits when they are kept.
    fn retract(&self, q: &[f64], step: &[f64], trial: &mut [f64]);
}

/// Scratch space of [`inverse_kinematics`]: a kinematics [`Workspace`] and the
/// Levenberg–Marquardt system, built once per robot so that solves allocate nothing.
#[derive(Debug, Clone)]
pub struct IkWorkspace {
    ws: Workspace,
    n: usize,
    lm: LmBuffers,
    jac: DMatrix<f64>,
    e: [f64; 6],
    p: Vec3,
}

impl IkWorkspace {
    pub fn new(robot: &Robot) -> Self {
        let n = robot.n();
        IkWorkspace {
            ws: Workspace::new(robot),
            n,
            lm: LmBuffers::new(n, n),
            jac: DMatrix::zeros(6, n),
            e: [0.0; 6],
            p: Vec3::zeros(),
        }
    }

    /// The joint vector of the last solve.
    pub fn q(&self) -> &[f64] {
        &self.lm.q
    }
}

/// A small, fast, seedable generator (xoshiro256**, Blackman & Vigna 2018), seeded
/// through SplitMix64.
pub(crate) struct Rng([u64; 4]);

impl Rng {
    pub(crate) fn new(seed: u64) -> Self {
        let mut x = seed;
        let mut next = || {
            x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        Rng([next(), next(), next(), next()])
    }

    fn next_u64(&mut self) -> u64 {
        let s = &mut self.0;
        let out = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        out
    }

    /// Uniform in [0, 1).
    pub(crate) fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// The interval restarts draw joint i from: its limits, or ±π (revolute) / ±1 m
/// (prismatic) where a limit is missing.
pub(crate) fn sample_range(robot: &Robot, i: usize) -> (f64, f64) {
    let j = &robot.joints[i];
    let span = match j.kind {
        JointKind::Revolute => std::f64::consts::PI,
        JointKind::Prismatic => 1.0,
    };
    let (lo, hi) = (j.limits.lower, j.limits.upper);
    match (lo.is_finite(), hi.is_finite()) {
        (true, true) => (lo, hi),
        (true, false) => (lo, lo + 2.0 * span),
        (false, true) => (hi - 2.0 * span, hi),
        (false, false) => (-span, span),
    }
}

/// The rotation vector θ·a of a rotation matrix (the logarithm of SO(3)), robust near
/// θ = 0 and θ = π.
pub(crate) fn rotation_log(r: &Mat3) -> Vec3 {
    let v = Vec3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    let c = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let s = 0.5 * v.norm();
    let theta = s.atan2(c);
    if theta < 1e-5 {
        // θ / sin θ = 1 + θ²/6 + …
        return v * (0.5 * (1.0 + theta * theta / 6.0));
    }
    if theta < std::f64::consts::PI - 1e-4 {
        return v * (0.5 * theta / s);
    }
    // Near π: R + Rᵀ ≈ 2 a aᵀ − 2·1 + … ; take the axis from the largest diagonal entry of
    // (R + 1)/2 = (1 − cos θ) a aᵀ + cos θ 1, its sign from the skew part.
    let b = (r + r.transpose()) * 0.5 - Mat3::identity() * c;
    let k = (0..3)
        .max_by(|&i, &j| b[(i, i)].total_cmp(&b[(j, j)]))
        .unwrap_or(0);
    let mut a: Vec3 = b.column(k).into();
    let norm = a.norm();
    if norm > 0.0 {
        a /= norm;
    }
    if a.dot(&v) < 0.0 {
        a = -a;
    }
    a * theta
}

/// e = [p_d − p; log(R_d Rᵀ)] of a frame at `pose` from its `target`, and its share
/// ½ eᵀ W e of E.
pub(crate) fn pose_error(pose: &Pose, target: &Pose, mask: &[f64; 6]) -> ([f64; 6], f64) {
    let dp = target.trans - pose.trans;
    let dr = rotation_log(&(target.rot * pose.rot.transpose()));
    let e = [dp.x, dp.y, dp.z, dr.x, dr.y, dr.z];
    let energy = 0.5 * (0..6).map(|k| mask[k] * e[k] * e[k]).sum::<f64>();
    (e, energy)
}

/// Solves A x = b in place for a symmetric positive definite n×n A (row-major, lower
/// triangle read and overwritten by its Cholesky factor); false if A is not positive
/// definite.
pub(crate) fn cholesky_solve(a: &mut [f64], b: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= a[i * n + k] * b[k];
        }
        b[i] = s / a[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= a[k * n + i] * b[k];
        }
        b[i] = s / a[i * n + i];
    }
    true
}

/// That `mask` holds six finite weights ≥ 0, one at least positive.
pub(crate) fn check_mask(argument: &str, mask: &[f64; 6]) -> Result<()> {
    if let Some(k) = mask.iter().position(|w| !w.is_finite() || *w < 0.0) {
        return Err(Error::invalid(
            argument,
            "six finite weights ≥ 0",
            format!("{} at index {k}", mask[k]),
        ));
    }
    if mask.iter().all(|w| *w == 0.0) {
        return Err(Error::invalid(
            argument,
            "at least one positive weight of six",
            "all zero",
        ));
    }
    Ok(())
}

pub(crate) fn check_options(opts: &IkOptions) -> Result<()> {
    check_mask("mask", &opts.mask)?;
    if !(opts.tol.is_finite() && opts.tol > 0.0) {
        return Err(Error::invalid("tol", "a finite number > 0", opts.tol));
    }
    if opts.max_iter == 0 {
        return Err(Error::invalid("max_iter", "at least 1 iteration", 0));
    }
    if !(opts.damping.is_finite() && opts.damping > 0.0) {
        return Err(Error::invalid(
            "damping",
            "a finite number > 0",
            opts.damping,
        ));
    }
    Ok(())
}

/// The target's finiteness and rotation (as the model builder checks poses, without
/// formatting argument names on the hot path).
pub(crate) fn check_target(target: &Pose) -> Result<()> {
    let finite = crate::error::all_finite(target.rot.as_slice())
        && crate::error::all_finite(target.trans.as_slice());
    let orth = (target.rot.transpose() * target.rot - Mat3::identity()).amax();
    if finite && orth <= 1e-6 && target.rot.determinant() > 0.0 {
        Ok(())
    } else {
        crate::model::builder::check_pose("T", target)
    }
}

/// Joint vector q with the tool (`link = None`) or link `link` at `target` (base frame),
/// starting from `q0` (clamped into the limits when they are kept) or, without it, from the
/// middle of the limits; the answer is [`IkWorkspace::q`] (the best found if the solve
/// fails). Allocates nothing. See the module documentation for the method (Sugihara 2011).
///
/// ```
/// use robodyn::{models, algorithms::inverse_kinematics::*};
/// let puma = models::puma560();
/// let target = puma.forward_kinematics(&[0.1, 0.7, -2.0, 0.3, 0.5, 0.2], None).unwrap();
/// let target = robodyn::Pose::from_homogeneous("T", &target).unwrap();
/// let mut iws = IkWorkspace::new(&puma);
/// let st = inverse_kinematics(&puma, &mut iws, &target, None, None, &IkOptions::default())
///     .unwrap();
/// assert!(st.success && st.residual <= 1e-10);
/// let t = puma.forward_kinematics(iws.q(), None).unwrap();
/// assert!((t.fixed_view::<3, 1>(0, 3) - target.trans).norm() < 1e-10);
/// ```
pub fn inverse_kinematics(
    robot: &Robot,
    iws: &mut IkWorkspace,
    target: &Pose,
    q0: Option<&[f64]>,
    link: Option<usize>,
    opts: &IkOptions,
) -> Result<IkStatus> {
    check_workspace(robot, &iws.ws)?;
    if iws.n != robot.n() {
        return Err(Error::shape(
            "workspace",
            format!("an IkWorkspace for {} joints", robot.n()),
            format!("one for {}", iws.n),
        ));
    }
    check_options(opts)?;
    check_target(target)?;
    if let Some(q0) = q0 {
        check_vector("q0", q0, robot.n())?;
    }
    let target_link = robot.target_link(link)?;
    Ok(solve(robot, iws, target, q0, link, target_link, opts))
}

pub(crate) fn clamp_into(robot: &Robot, q: &mut [f64]) {
    for (x, j) in q.iter_mut().zip(&robot.joints) {
        *x = x.clamp(j.limits.lower, j.limits.upper);
    }
}

/// The start of attempt `attempt` of a robot's joints: `q0`, else the middle of the
/// sampling ranges; restarts drawn uniformly within them.
pub(crate) fn start_joints(
    robot: &Robot,
    attempt: usize,
    q0: Option<&[f64]>,
    rng: &mut Rng,
    joint_limits: bool,
    q: &mut [f64],
) {
    match (attempt, q0) {
        (0, Some(q0)) => q.copy_from_slice(q0),
        (0, None) => {
            for (i, x) in q.iter_mut().enumerate() {
                let (lo, hi) = sample_range(robot, i);
                *x = 0.5 * (lo + hi);
            }
        }
        _ => {
            for (i, x) in q.iter_mut().enumerate() {
                let (lo, hi) = sample_range(robot, i);
                *x = lo + (hi - lo) * rng.uniform();
            }
        }
    }
    if joint_limits {
        clamp_into(robot, q);
    }
}

/// The tool (or one link) of a fixed-base robot at one target, in the base frame.
struct ToolAtTarget<'a> {
    robot: &'a Robot,
    ws: &'a mut Workspace,
    jac: &'a mut DMatrix<f64>,
    e: &'a mut [f64; 6],
    p: &'a mut Vec3,
    link: Option<usize>,
    body: Option<usize>,
    target: &'a Pose,
    mask: &'a [f64; 6],
    joint_limits: bool,
}

impl IkProblem for ToolAtTarget<'_> {
    fn start(&self, attempt: usize, q0: Option<&[f64]>, rng: &mut Rng, q: &mut [f64]) {
        start_joints(self.robot, attempt, q0, rng, self.joint_limits, q);
    }

    fn evaluate(&mut self, q: &[f64]) -> f64 {
        joint_poses_unchecked(self.robot, self.ws, q);
        let pose = target_pose(self.robot, self.ws, self.link);
        let (e, energy) = pose_error(&pose, self.target, self.mask);
        (*self.e, *self.p) = (e, pose.trans);
        energy
    }

    fn normal_equations(&mut self, a: &mut [f64], g: &mut [f64]) {
        // J at q (the joint poses in ws are those of q).
        point_jacobian_into(self.robot, self.ws, self.body, self.p, None, self.jac);
        let (jac, mask, e, n) = (&*self.jac, self.mask, &*self.e, self.robot.n());
        for r in 0..n {
            let mut s = 0.0;
            for k in 0..6 {
                s += jac[(k, r)] * mask[k] * e[k];
            }
            g[r] = s;
            for c in 0..=r {
                let mut s = 0.0;
                for k in 0..6 {
                    s += jac[(k, r)] * mask[k] * jac[(k, c)];
                }
                a[r * n + c] = s;
            }
        }
    }

    fn retract(&self, q: &[f64], step: &[f64], trial: &mut [f64]) {
        for ((t, x), d) in trial.iter_mut().zip(q).zip(step) {
            *t = x + d;
        }
        if self.joint_limits {
            clamp_into(self.robot, trial);
        }
    }
}

fn solve(
    robot: &Robot,
    iws: &mut IkWorkspace,
    target: &Pose,
    q0: Option<&[f64]>,
    link: Option<usize>,
    target_link: usize,
    opts: &IkOptions,
) -> IkStatus {
    let IkWorkspace {
        ws, lm, jac, e, p, ..
    } = iws;
    let mut problem = ToolAtTarget {
        robot,
        ws,
        jac,
        e,
        p,
        link,
        body: robot.links[target_link].joint,
        target,
        mask: &opts.mask,
        joint_limits: opts.joint_limits,
    };
    levenberg_marquardt(&mut problem, lm, q0, opts)
}

/// Levenberg–Marquardt with Sugihara's adaptive damping and restarts (see the module
/// documentation) on `problem`; the answer (the best found if the solve fails) is left in
/// `lm.q`.
pub(crate) fn levenberg_marquardt(
    problem: &mut impl IkProblem,
    lm: &mut LmBuffers,
    q0: Option<&[f64]>,
    opts: &IkOptions,
) -> IkStatus {
    let d = lm.dq.len();
    let mut rng = Rng::new(opts.seed);
    let mut iterations = 0;
    let mut best_energy = f64::INFINITY;
    let LmBuffers {
        q,
        trial,
        best,
        dq,
        g,
        a,
    } = lm;
    // The weighted residual √(2E) reaches tol when E ≤ tol²/2.
    let goal = 0.5 * opts.tol * opts.tol;
    for attempt in 0..=opts.max_restarts {
        problem.start(attempt, q0, &mut rng, q);
        let mut energy = problem.evaluate(q);
        let mut boost = 1.0;
        let mut checkpoint = energy;
        for it in 0..opts.max_iter {
            if energy <= goal || !energy.is_finite() {
                break;
            }
            // A stalled attempt (E not even halved over STALL iterations) restarts early.
            if it > 0 && it % STALL == 0 {
                if energy > 0.5 * checkpoint {
                    break;
                }
                checkpoint = energy;
            }
            iterations += 1;
            problem.normal_equations(a, g);
            let lambda = (energy + opts.damping) * boost;
            for r in 0..d {
                a[r * d + r] += lambda;
            }
            dq.copy_from_slice(g);
            if !cholesky_solve(a, dq, d) {
                break;
            }
            problem.retract(q, dq, trial);
            let energy2 = problem.evaluate(trial);
            if energy2 < energy {
                q.copy_from_slice(trial);
                energy = energy2;
                boost = (boost * 0.1).max(1.0);
            } else {
                // Rejected: back to the frames of q, more damping; give up when the step
                // no longer moves q.
                problem.evaluate(q);
                boost *= 10.0;
                let step = dq.iter().map(|x| x * x).sum::<f64>().sqrt();
                if boost > 1e12 || step < 1e-15 * (1.0 + q.iter().map(|x| x.abs()).sum::<f64>()) {
                    break;
                }
            }
        }
        if energy < best_energy {
            best_energy = energy;
            best.copy_from_slice(q);
        }
        if energy <= goal {
            return IkStatus {
                success: true,
                iterations,
                restarts: attempt,
                residual: (2.0 * energy).sqrt(),
            };
        }
    }
    q.copy_from_slice(best);
    IkStatus {
        success: false,
        iterations,
        restarts: opts.max_restarts,
        residual: (2.0 * best_energy).sqrt(),
    }
}

/// [`inverse_kinematics`] for every target of `targets`, in parallel, one workspace per
/// thread. `q0` holds one start (n values) for all or one per target (rows of n); target k
/// uses the seed `opts.seed + k`, so the result does not depend on the number of threads
/// and row k equals a single solve with that seed. Writes the joint vectors into `q_out`
/// (rows of n) and the statuses into `status`.
pub fn inverse_kinematics_batch(
    robot: &Robot,
    targets: &[Pose],
    q0: Option<&[f64]>,
    link: Option<usize>,
    opts: &IkOptions,
    q_out: &mut [f64],
    status: &mut [IkStatus],
) -> Result<()> {
    if robot.coupled().is_some() {
        return Err(crate::model::mimic::unsupported());
    }
    crate::threads::check()?;
    let n = robot.n();
    let rows = targets.len();
    check_options(opts)?;
    robot.target_link(link)?;
    for (k, t) in targets.iter().enumerate() {
        check_target(t).map_err(|e| crate::batch::row_error((k, e)))?;
    }
    solve_rows(
        rows,
        n,
        q0,
        opts,
        q_out,
        status,
        || IkWorkspace::new(robot),
        |iws, k, start, o_k| {
            let st = inverse_kinematics(robot, iws, &targets[k], start, link, o_k)?;
            Ok((st, iws.q()))
        },
    )
}

/// Runs `solve(workspace, k, start, options)` for rows k = 0..rows in parallel, one
/// workspace per thread: `q0` holds one start (nq values) for all or one per row; row k
/// uses the seed `opts.seed + k`. Writes each row's answer into `q_out` (rows of nq) and
/// its status into `status`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn solve_rows<W>(
    rows: usize,
    nq: usize,
    q0: Option<&[f64]>,
    opts: &IkOptions,
    q_out: &mut [f64],
    status: &mut [IkStatus],
    workspace: impl Fn() -> W + Sync + Send,
    solve: impl for<'w> Fn(&'w mut W, usize, Option<&[f64]>, &IkOptions) -> Result<(IkStatus, &'w [f64])>
        + Sync
        + Send,
) -> Result<()> {
    crate::batch::batch_rows("q_out", q_out, nq, Some(rows))?;
    if status.len() != rows {
        return Err(Error::shape(
            "status",
            format!("{rows} entries"),
            status.len(),
        ));
    }
    let per_row_start = match q0 {
        None => None,
        Some(q0) if q0.len() == nq => Some(false),
        Some(q0) => {
            crate::batch::batch_rows("q0", q0, nq, Some(rows))?;
            Some(true)
        }
    };
    if let Some(q0) = q0 {
        crate::error::check_finite("q0", q0)?;
    }
    // Each row writes nq coordinates and its four status numbers into one buffer row.
    let per = nq + 4;
    let mut buf = vec![0.0; rows * per];
    let work = |iws: &mut W, (k, o): (usize, &mut [f64])| {
        let start = match per_row_start {
            None => None,
            Some(false) => q0,
            Some(true) => q0.map(|x| crate::batch::row(x, nq, k)),
        };
        let o_k = IkOptions {
            seed: opts.seed.wrapping_add(k as u64),
            ..*opts
        };
        let (st, q) = solve(iws, k, start, &o_k).map_err(|e| (k, e))?;
        o[..nq].copy_from_slice(q);
        o[nq] = if st.success { 1.0 } else { 0.0 };
        o[nq + 1] = st.iterations as f64;
        o[nq + 2] = st.restarts as f64;
        o[nq + 3] = st.residual;
        Ok::<(), crate::batch::RowError>(())
    };
    crate::threads::try_for_each_chunk(&mut buf, per.max(1), rows < 4, 1, workspace, work)
        .map_err(crate::batch::row_error)?;
    for k in 0..rows {
        let o = &buf[k * per..(k + 1) * per];
        q_out[k * nq..(k + 1) * nq].copy_from_slice(&o[..nq]);
        status[k] = IkStatus {
            success: o[nq] != 0.0,
            iterations: o[nq + 1] as usize,
            restarts: o[nq + 2] as usize,
            residual: o[nq + 3],
        };
    }
    Ok(())
}

impl Robot {
    /// Joint vector that puts the tool (or the named link) at the 4×4 pose `target`; see
    /// [`inverse_kinematics`](crate::algorithms::inverse_kinematics::inverse_kinematics).
    pub fn inverse_kinematics(
        &self,
        target: &crate::spatial::Mat4,
        q0: Option<&[f64]>,
        link: Option<&str>,
        opts: &IkOptions,
    ) -> Result<IkResult> {
        let l = link.map(|name| self.link_index("link", name)).transpose()?;
        let pose = Pose::from_homogeneous("T", target)?;
        let mut iws = IkWorkspace::new(self);
        let st = inverse_kinematics(self, &mut iws, &pose, q0, l, opts)?;
        Ok(IkResult {
            q: DVector::from_column_slice(iws.q()),
            success: st.success,
            iterations: st.iterations,
            restarts: st.restarts,
            residual: st.residual,
        })
    }
}
