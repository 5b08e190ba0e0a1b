//! Forward dynamics q̈ = H(q)⁻¹(τ − C(q,q̇)q̇ − G(q)), by ABA or by CRBA + Cholesky.

use super::aba::aba;
use super::check_workspace;
use super::crba::crba;
use super::rnea::bias_torques;
use crate::error::{check_output, overflow_error};
use crate::error::{check_vector, Error, Result};
use crate::model::Robot;
use crate::workspace::Workspace;
use nalgebra::DVector;

/// How to solve for q̈.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum ForwardDynamicsMethod {
    /// The articulated-body algorithm, O(n).
    #[default]
    Aba,
    /// H(q) by CRBA, C·q̇ + G by RNEA, then a Cholesky solve, O(n³).
    Cholesky,
}

impl ForwardDynamicsMethod {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "aba" => Ok(ForwardDynamicsMethod::Aba),
            "cholesky" | "crba" => Ok(ForwardDynamicsMethod::Cholesky),
            other => Err(Error::invalid(
                "method",
                "\"aba\" or \"cholesky\"",
                format!("{other:?}"),
            )),
        }
    }
}

/// q̈ by CRBA, RNEA and a Cholesky factorisation of H. Fills `ws.qdd`.
pub fn forward_dynamics_cholesky<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<&'w DVector<f64>> {
    if let Some(c) = robot.coupled() {
        return crate::model::mimic::forward_dynamics(robot, c, ws, q, qd, tau);
    }
    check_workspace(robot, ws)?;
    check_vector("tau", tau, robot.n())?;
    bias_torques(robot, ws, q, qd)?;
    let mut rhs = std::mem::take(&mut ws.tmp_n[1]);
    rhs.copy_from_slice(tau);
    rhs -= &ws.tau;
    crba(robot, ws, q)?;
    // Factor a copy of H in the workspace's own buffer and solve in place: no allocation.
    let n = robot.n();
    let mut factor = std::mem::take(&mut ws.factor);
    if factor.shape() != (n, n) {
        // At the first use, and after a failed factorisation (which consumes the buffer).
        factor = nalgebra::DMatrix::zeros(n, n);
    }
    factor.copy_from(&ws.mass_matrix);
    let Some(chol) = nalgebra::linalg::Cholesky::new(factor) else {
        ws.tmp_n[1] = rhs;
        return Err(Error::SingularMassMatrix {
            detail: "its Cholesky factorisation failed".to_string(),
        });
    };
    chol.solve_mut(&mut rhs);
    ws.factor = chol.unpack();
    let finite = rhs.iter().all(|v| v.is_finite());
    ws.qdd.copy_from(&rhs);
    ws.tmp_n[1] = rhs;
    if !finite {
        // H factorised, so the inputs are too large for a finite q̈.
        return Err(overflow_error(
            "forward_dynamics",
            &[("q", q), ("qd", qd), ("tau", tau)],
        ));
    }
    Ok(&ws.qdd)
}

/// q̈ by the chosen method. Fills `ws.qdd`.
pub fn forward_dynamics<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    method: ForwardDynamicsMethod,
) -> Result<&'w DVector<f64>> {
    match method {
        ForwardDynamicsMethod::Aba => aba(robot, ws, q, qd, tau),
        ForwardDynamicsMethod::Cholesky => forward_dynamics_cholesky(robot, ws, q, qd, tau),
    }
}

/// q̈ with the joints' friction τ_f(q̇) acting as well: FD(q, q̇, τ + τ_f(q̇)). Fills `ws.qdd`.
pub fn forward_dynamics_with_friction<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    method: ForwardDynamicsMethod,
) -> Result<&'w DVector<f64>> {
    if let Some(c) = robot.coupled() {
        return crate::model::mimic::forward_dynamics_with_friction(robot, c, ws, q, qd, tau);
    }
    check_workspace(robot, ws)?;
    check_vector("qd", qd, robot.n())?;
    check_vector("tau", tau, robot.n())?;
    let mut total = std::mem::take(&mut ws.tmp_n[2]);
    // Checked above: qd and the buffer have n entries.
    let _ = robot.friction_torques_into(qd, total.as_mut_slice());
    for (t, x) in total.iter_mut().zip(tau) {
        *t += x;
    }
    let r = forward_dynamics(robot, ws, q, qd, total.as_slice(), method).map(|_| ());
    ws.tmp_n[2] = total;
    r?;
    Ok(&ws.qdd)
}

impl Robot {
    /// q̈ = H⁻¹(τ − C q̇ − G), by ABA (default) or Cholesky.
    pub fn forward_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        method: ForwardDynamicsMethod,
    ) -> Result<DVector<f64>> {
        let mut ws = Workspace::new(self);
        let qdd = forward_dynamics(self, &mut ws, q, qd, tau, method)?.clone();
        let inputs = [("q", q), ("qd", qd), ("tau", tau)];
        check_output("forward_dynamics", qdd.as_slice(), &inputs)?;
        Ok(qdd)
    }
}
