//! Model-based controllers. A controller holds its own robot model, which may differ from
//! the simulated plant (to study model error).

use crate::algorithms::check_workspace_fits;
use crate::algorithms::rnea::{gravity_torques, rnea};
use crate::error::{check_finite, check_output, check_vector, Error, Result};
use crate::model::Robot;
use crate::trajectory::{CartesianTrajectory, Trajectory};
use crate::workspace::Workspace;
use std::sync::Arc;

/// A joint-torque law τ(t, q, q̇).
pub trait Controller: Send + Sync {
    /// Number of joints it drives.
    fn n(&self) -> usize;
    /// Writes τ(t, q, q̇) into `tau`, using `ws` (a workspace of the controller's model).
    fn torque(
        &self,
        ws: &mut Workspace,
        t: f64,
        q: &[f64],
        qd: &[f64],
        tau: &mut [f64],
    ) -> Result<()>;
    /// The controller's model (for its workspace).
    fn model(&self) -> &Robot;
}

/// The checks every controller makes of a call before it computes: a workspace made for
/// its model, q and q̇ of n finite values, room for n torques, a finite time.
fn check_call(
    model: &Robot,
    ws: &Workspace,
    t: f64,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<()> {
    let n = model.n();
    check_workspace_fits(model, ws)?;
    check_vector("q", q, n)?;
    check_vector("qd", qd, n)?;
    if tau.len() != n {
        return Err(Error::shape(
            "tau",
            format!("room for {n} values (one per joint)"),
            format!("{} values", tau.len()),
        ));
    }
    if !t.is_finite() {
        return Err(Error::invalid("t", "a finite time", t));
    }
    Ok(())
}

/// The gains of a PD pair (`names` = the arguments of K_p and K_d): each one finite,
/// non-negative value for all `rows` or one per row (a negative gain makes the closed loop
/// unstable).
fn pd_gains(names: [&str; 2], kp: &[f64], kd: &[f64], rows: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    Ok((gains(names[0], kp, rows)?, gains(names[1], kd, rows)?))
}

fn gains(argument: &str, k: &[f64], rows: usize) -> Result<Vec<f64>> {
    check_finite(argument, k)?;
    if let Some(i) = k.iter().position(|&x| x < 0.0) {
        return Err(Error::invalid(
            argument,
            "gains ≥ 0 (a negative gain destabilises the loop)",
            format!("{} at index {i}", k[i]),
        ));
    }
    match k.len() {
        1 => Ok(vec![k[0]; rows]),
        m if m == rows => Ok(k.to_vec()),
        m => Err(Error::shape(
            argument,
            format!("1 or {rows} gains"),
            format!("{m} values"),
        )),
    }
}

/// A reference trajectory for the controller's model: `got` joints where `n` are needed.
fn check_reference(argument: &str, got: usize, n: usize) -> Result<()> {
    if got != n {
        return Err(Error::shape(
            argument,
            format!("a trajectory of {n} joints"),
            format!("{got} joints"),
        ));
    }
    Ok(())
}

/// The computed-torque method (the course chapter's CTM; Siciliano et al. 2009, §8.5.2):
/// τ = H(q)(q̈_d + K_d ė + K_p e) + C(q, q̇)q̇ + G(q), e = q_d − q, evaluated as one RNEA pass
/// with the commanded acceleration q̈_d + K_d ė + K_p e.
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ComputedTorque {
    model: Arc<Robot>,
    trajectory: Trajectory,
    kp: Vec<f64>,
    kd: Vec<f64>,
}

impl ComputedTorque {
    /// `kp`, `kd`: one gain for all joints or one per joint.
    pub fn new(model: Arc<Robot>, trajectory: Trajectory, kp: &[f64], kd: &[f64]) -> Result<Self> {
        let n = model.n();
        check_reference("trajectory", trajectory.n(), n)?;
        let (kp, kd) = pd_gains(["kp", "kd"], kp, kd, n)?;
        Ok(ComputedTorque {
            kp,
            kd,
            model,
            trajectory,
        })
    }

    /// The controller's model.
    pub fn model_arc(&self) -> &Arc<Robot> {
        &self.model
    }
    /// The reference trajectory.
    pub fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }
    /// Position gains K_p, one per joint.
    pub fn kp(&self) -> &[f64] {
        &self.kp
    }
    /// Velocity gains K_d, one per joint.
    pub fn kd(&self) -> &[f64] {
        &self.kd
    }
}

impl Controller for ComputedTorque {
    fn n(&self) -> usize {
        self.model.n()
    }
    fn model(&self) -> &Robot {
        &self.model
    }
    fn torque(
        &self,
        ws: &mut Workspace,
        t: f64,
        q: &[f64],
        qd: &[f64],
        tau: &mut [f64],
    ) -> Result<()> {
        let n = self.n();
        check_call(&self.model, ws, t, q, qd, tau)?;
        let mut buf = std::mem::take(&mut ws.tmp_n);
        let r = (|| {
            let [qr, qdr, a] = &mut buf;
            self.trajectory.sample_into(
                t,
                qr.as_mut_slice(),
                qdr.as_mut_slice(),
                a.as_mut_slice(),
            )?;
            for j in 0..n {
                a[j] += self.kd[j] * (qdr[j] - qd[j]) + self.kp[j] * (qr[j] - q[j]);
            }
            let out = rnea(&self.model, ws, q, qd, a.as_slice(), None)?;
            check_output(
                "torque",
                out.as_slice(),
                &[("q", q), ("qd", qd), ("qdd", a.as_slice())],
            )?;
            tau.copy_from_slice(out.as_slice());
            Ok(())
        })();
        ws.tmp_n = buf;
        r
    }
}

/// PD control with gravity compensation: τ = K_p(q_ref − q) − K_d q̇ + G(q).
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PdGravity {
    model: Arc<Robot>,
    q_ref: Vec<f64>,
    kp: Vec<f64>,
    kd: Vec<f64>,
}

impl PdGravity {
    pub fn new(model: Arc<Robot>, q_ref: &[f64], kp: &[f64], kd: &[f64]) -> Result<Self> {
        let n = model.n();
        check_vector("q_ref", q_ref, n)?;
        let (kp, kd) = pd_gains(["kp", "kd"], kp, kd, n)?;
        Ok(PdGravity {
            kp,
            kd,
            q_ref: q_ref.to_vec(),
            model,
        })
    }

    /// The controller's model.
    pub fn model_arc(&self) -> &Arc<Robot> {
        &self.model
    }
    /// The set point q_ref.
    pub fn q_ref(&self) -> &[f64] {
        &self.q_ref
    }
    /// Position gains K_p, one per joint.
    pub fn kp(&self) -> &[f64] {
        &self.kp
    }
    /// Velocity gains K_d, one per joint.
    pub fn kd(&self) -> &[f64] {
        &self.kd
    }
}

impl Controller for PdGravity {
    fn n(&self) -> usize {
        self.model.n()
    }
    fn model(&self) -> &Robot {
        &self.model
    }
    fn torque(
        &self,
        ws: &mut Workspace,
        t: f64,
        q: &[f64],
        qd: &[f64],
        tau: &mut [f64],
    ) -> Result<()> {
        check_call(&self.model, ws, t, q, qd, tau)?;
        let g = gravity_torques(&self.model, ws, q)?;
        for j in 0..self.n() {
            tau[j] = self.kp[j] * (self.q_ref[j] - q[j]) - self.kd[j] * qd[j] + g[j];
        }
        check_output("torque", tau, &[("q", q), ("qd", qd)])
    }
}

/// Khatib's (1987) operational-space controller, tracking a [`CartesianTrajectory`] with
/// the tool (or a link's origin):
///
/// ```text
/// F = Λ (ẍ_d + K_d ė + K_p e) + μ + p,      e = [p_d − p; log(R_d Rᵀ)],  ė = ẋ_d − J q̇
/// τ = Jᵀ F + N τ₀,   N = 1 − Jᵀ J̄ᵀ,  J̄ = H⁻¹ Jᵀ Λ,   τ₀ = H (K_p,null (q_null − q) − K_d,null q̇) + C q̇ + G
/// ```
///
/// with Λ, μ, p the operational-space dynamics of
/// [`task_space_dynamics`](crate::algorithms::task_space_dynamics) (damped near
/// singularities), base-frame rows [v; ω]. With an exact model the task acceleration is
/// ẍ = ẍ_d + K_d ė + K_p e, so the tracking error obeys ë + K_d ė + K_p e = 0. N is the
/// dynamically consistent null-space projector: the posture torque τ₀ (a computed-torque
/// law towards `q_null`) produces no task acceleration, J H⁻¹ N = 0, and for a redundant arm
/// it holds the self-motion; for a six-joint arm away from singularities N ≈ 0.
///
/// ```
/// use robodyn::{models, Pose, Workspace};
/// use robodyn::control::{Controller, OperationalSpace};
/// use robodyn::trajectory::CartesianTrajectory;
/// use std::sync::Arc;
/// let panda = Arc::new(models::panda());
/// let q = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8];
/// let start = Pose::from_homogeneous("T", &panda.forward_kinematics(&q, None).unwrap()).unwrap();
/// let line = CartesianTrajectory::new(&start, &(Pose::translation(0.1, 0.0, 0.0) * start), 2.0)
///     .unwrap();
/// let osc = OperationalSpace::new(panda.clone(), line, &[400.0], &[40.0], Some(&q), &[10.0], &[5.0], None)
///     .unwrap();
/// // At rest on the line's start, in the posture: no error, so the task force is p and
/// // the torque is Jᵀp + N G = G(q), the gravity torque, whatever the gains.
/// let mut ws = Workspace::new(&panda);
/// let mut tau = [0.0; 7];
/// osc.torque(&mut ws, 0.0, &q, &[0.0; 7], &mut tau).unwrap();
/// let g = panda.gravity_torques(&q).unwrap();
/// assert!(tau.iter().zip(g.iter()).all(|(a, b)| (a - b).abs() < 1e-9));
/// ```
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct OperationalSpace {
    model: Arc<Robot>,
    trajectory: CartesianTrajectory,
    kp: [f64; 6],
    kd: [f64; 6],
    q_null: Vec<f64>,
    kp_null: Vec<f64>,
    kd_null: Vec<f64>,
    link: Option<usize>,
}

impl OperationalSpace {
    /// `kp`, `kd`: one gain for all six task rows or one per row; `q_null` the posture
    /// (default: the middle of the joint limits, 0 where a joint has none), `kp_null`,
    /// `kd_null` its gains (one or one per joint); `link` the controlled link (default the
    /// tool).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        model: Arc<Robot>,
        trajectory: CartesianTrajectory,
        kp: &[f64],
        kd: &[f64],
        q_null: Option<&[f64]>,
        kp_null: &[f64],
        kd_null: &[f64],
        link: Option<usize>,
    ) -> Result<Self> {
        let n = model.n();
        if model.coupled().is_some() {
            // The task-space dynamics have no form for coupled joints.
            return Err(crate::model::mimic::unsupported());
        }
        model.target_link(link)?;
        let (kp, kd) = pd_gains(["kp", "kd"], kp, kd, 6)?;
        let (kp_null, kd_null) = pd_gains(["kp_null", "kd_null"], kp_null, kd_null, n)?;
        let q_null = match q_null {
            Some(q) => {
                check_vector("q_null", q, n)?;
                q.to_vec()
            }
            None => model
                .joints()
                .iter()
                .map(|j| {
                    let (lo, hi) = (j.limits.lower, j.limits.upper);
                    if lo.is_finite() && hi.is_finite() {
                        0.5 * (lo + hi)
                    } else {
                        0.0
                    }
                })
                .collect(),
        };
        Ok(OperationalSpace {
            kp: std::array::from_fn(|i| kp[i]),
            kd: std::array::from_fn(|i| kd[i]),
            kp_null,
            kd_null,
            q_null,
            model,
            trajectory,
            link,
        })
    }

    /// The controller's model.
    pub fn model_arc(&self) -> &Arc<Robot> {
        &self.model
    }
    /// The reference line.
    pub fn trajectory(&self) -> &CartesianTrajectory {
        &self.trajectory
    }
    /// Task gains K_p and K_d, one per row [x, y, z, ωx, ωy, ωz].
    pub fn kp(&self) -> &[f64; 6] {
        &self.kp
    }
    pub fn kd(&self) -> &[f64; 6] {
        &self.kd
    }
    /// The posture and its gains.
    pub fn q_null(&self) -> &[f64] {
        &self.q_null
    }
    pub fn kp_null(&self) -> &[f64] {
        &self.kp_null
    }
    pub fn kd_null(&self) -> &[f64] {
        &self.kd_null
    }
    /// The controlled link (None: the tool).
    pub fn link(&self) -> Option<usize> {
        self.link
    }
}

impl Controller for OperationalSpace {
    fn n(&self) -> usize {
        self.model.n()
    }
    fn model(&self) -> &Robot {
        &self.model
    }
    fn torque(
        &self,
        ws: &mut Workspace,
        t: f64,
        q: &[f64],
        qd: &[f64],
        tau: &mut [f64],
    ) -> Result<()> {
        use crate::algorithms::forward_kinematics::{joint_poses_unchecked, target_pose};
        use crate::algorithms::inverse_kinematics::rotation_log;
        use crate::algorithms::task_space_dynamics::{task_space_dynamics, DEFAULT_DAMPING};
        let n = self.n();
        let robot = &*self.model;
        check_call(robot, ws, t, q, qd, tau)?;
        let (pose_d, v_d, a_d) = self.trajectory.sample(t)?;
        let d = task_space_dynamics(robot, ws, q, qd, self.link, &[true; 6], DEFAULT_DAMPING)?;
        joint_poses_unchecked(robot, ws, q);
        let pose = target_pose(robot, ws, self.link);
        let dp = pose_d.trans - pose.trans;
        let dr = rotation_log(&(pose_d.rot * pose.rot.transpose()));
        let mut a_star = nalgebra::Vector6::zeros();
        for r in 0..6 {
            let v: f64 = (0..n).map(|i| ws.jacobian[(r, i)] * qd[i]).sum();
            let e = if r < 3 { dp[r] } else { dr[r - 3] };
            a_star[r] = a_d[r] + self.kd[r] * (v_d[r] - v) + self.kp[r] * e;
        }
        let f = d.lambda * a_star + d.mu + d.p;
        // τ₀ (into ws.tau): computed torque towards the posture. RNEA leaves J in
        // ws.jacobian and H⁻¹Jᵀ in ws.jt_scratch.
        let mut a_null = std::mem::take(&mut ws.tmp_n[1]);
        for j in 0..n {
            a_null[j] = self.kp_null[j] * (self.q_null[j] - q[j]) - self.kd_null[j] * qd[j];
        }
        let r = rnea(robot, ws, q, qd, a_null.as_slice(), None).map(|_| ());
        ws.tmp_n[1] = a_null;
        r?;
        // N τ₀ = τ₀ − Jᵀ Λ (H⁻¹Jᵀ)ᵀ τ₀.
        let (x, t0, jac) = (&ws.jt_scratch, &ws.tau, &ws.jacobian);
        let xt_t0 = nalgebra::Vector6::from_fn(|r, _| (0..n).map(|i| x[(i, r)] * t0[i]).sum());
        let g = f - d.lambda * xt_t0;
        for (i, out) in tau.iter_mut().enumerate() {
            *out = t0[i] + (0..6).map(|r| jac[(r, i)] * g[r]).sum::<f64>();
        }
        check_output("torque", tau, &[("q", q), ("qd", qd)])
    }
}
