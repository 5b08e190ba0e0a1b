//! Static forces: τ = JᵀF (by the principle of virtual work, as in "Robotics, Chapter 4:
//! Dynamic Analysis and Forces", §4.5), and the payload a configuration can hold.

use super::jacobian::{jacobian, JacobianFrame};
use super::rnea::{gravity_torques, parse_wrench};
use crate::error::check_output;
use crate::error::{Error, Result};
use crate::model::Robot;
use crate::workspace::Workspace;
use nalgebra::DVector;

/// τ = JᵀF: the joint torques with which the tool (or link `link`) exerts the wrench
/// F = [f; m] (base frame, moment about the frame's origin) on its environment.
pub fn static_torques(
    robot: &Robot,
    ws: &mut Workspace,
    q: &[f64],
    wrench: &[f64; 6],
    link: Option<usize>,
) -> Result<DVector<f64>> {
    let j = jacobian(robot, ws, q, link, JacobianFrame::Base)?;
    let tau = j.tr_mul(&DVector::from_row_slice(wrench));
    check_output(
        "static_torques",
        tau.as_slice(),
        &[("q", q), ("wrench", wrench)],
    )?;
    Ok(tau)
}

/// The largest point mass m ≥ 0 at the tool point that the robot can hold still at `q`
/// with |Gᵢ(q) + m·bᵢ| ≤ `torque_limits`ᵢ for every joint, where b = −J_Pᵀ g is the torque
/// per kilogram of payload. `f64::INFINITY` when no joint is loaded by the payload;
/// an error when the arm alone already exceeds a limit.
pub fn max_payload(
    robot: &Robot,
    ws: &mut Workspace,
    q: &[f64],
    torque_limits: &[f64],
) -> Result<f64> {
    crate::error::check_vector("torque_limits", torque_limits, robot.n())?;
    if let Some(i) = torque_limits.iter().position(|t| *t <= 0.0) {
        return Err(Error::invalid(
            "torque_limits",
            "positive limits",
            format!("{} at joint {i}", torque_limits[i]),
        ));
    }
    let g = gravity_torques(robot, ws, q)?.clone();
    let gv = robot.gravity;
    let wrench = [-gv.x, -gv.y, -gv.z, 0.0, 0.0, 0.0];
    let b = static_torques(robot, ws, q, &wrench, None)?;
    let mut m = f64::INFINITY;
    for i in 0..robot.n() {
        let limit = torque_limits[i];
        if g[i].abs() > limit {
            return Err(Error::invalid(
                "torque_limits",
                format!(
                    "limits that hold the arm's own weight (|G_{i}| = {:.4} N·m)",
                    g[i].abs()
                ),
                format!("{limit} at joint {i}"),
            ));
        }
        if b[i] > 0.0 {
            m = m.min((limit - g[i]) / b[i]);
        } else if b[i] < 0.0 {
            m = m.min((limit + g[i]) / -b[i]);
        }
    }
    Ok(m)
}

impl Robot {
    /// τ = JᵀF for a wrench F = [f; m] exerted by the tool (or the named link).
    pub fn static_torques(
        &self,
        q: &[f64],
        wrench: &[f64],
        link: Option<&str>,
    ) -> Result<DVector<f64>> {
        let w = parse_wrench("wrench", Some(wrench))?.expect("wrench given");
        let l = link.map(|name| self.link_index("link", name)).transpose()?;
        static_torques(self, &mut Workspace::new(self), q, &w, l)
    }

    /// The largest payload mass (kg) at the tool that `torque_limits` can hold at `q`.
    pub fn max_payload(&self, q: &[f64], torque_limits: &[f64]) -> Result<f64> {
        max_payload(self, &mut Workspace::new(self), q, torque_limits)
    }
}
