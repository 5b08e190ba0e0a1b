//! Model-based controllers. A controller holds its own robot model, which may differ from
//! the simulated plant (to study model error).

use crate::algorithms::check_workspace;
use crate::algorithms::rnea::{gravity_torques, rnea};
use crate::error::{check_finite, check_output, check_vector, Error, Result};
use crate::model::Robot;
use crate::trajectory::Trajectory;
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

fn check_len(argument: &str, out: &[f64], n: usize) -> Result<()> {
    if out.len() != n {
        return Err(Error::shape(
            argument,
            format!("room for {n} values (one per joint)"),
            format!("{} values", out.len()),
        ));
    }
    Ok(())
}

fn gains(argument: &str, k: &[f64], n: usize) -> Result<Vec<f64>> {
    check_finite(argument, k)?;
    match k.len() {
        1 => Ok(vec![k[0]; n]),
        m if m == n => Ok(k.to_vec()),
        m => Err(Error::shape(
            argument,
            format!("1 or {n} gains"),
            format!("{m} values"),
        )),
    }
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
        if trajectory.n() != n {
            return Err(Error::shape(
                "trajectory",
                format!("a trajectory of {n} joints"),
                format!("{} joints", trajectory.n()),
            ));
        }
        Ok(ComputedTorque {
            kp: gains("kp", kp, n)?,
            kd: gains("kd", kd, n)?,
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
        check_workspace(&self.model, ws)?;
        check_vector("q", q, n)?;
        check_vector("qd", qd, n)?;
        check_len("tau", tau, n)?;
        if !t.is_finite() {
            return Err(Error::invalid("t", "a finite time", t));
        }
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
        Ok(PdGravity {
            kp: gains("kp", kp, n)?,
            kd: gains("kd", kd, n)?,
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
        _t: f64,
        q: &[f64],
        qd: &[f64],
        tau: &mut [f64],
    ) -> Result<()> {
        check_vector("qd", qd, self.n())?;
        check_len("tau", tau, self.n())?;
        let g = gravity_torques(&self.model, ws, q)?;
        for j in 0..self.n() {
            tau[j] = self.kp[j] * (self.q_ref[j] - q[j]) - self.kd[j] * qd[j] + g[j];
        }
        check_output("torque", tau, &[("q", q), ("qd", qd)])
    }
}
