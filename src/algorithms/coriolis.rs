//! The Coriolis and centrifugal matrix C(q, q̇) of Christoffel symbols.
//!
//! Cᵢⱼ = Σₖ Γᵢⱼₖ q̇ₖ with Γᵢⱼₖ = ½(∂Hᵢⱼ/∂qₖ + ∂Hᵢₖ/∂qⱼ − ∂Hⱼₖ/∂qᵢ) (Siciliano et al. 2009,
//! §7.1.3), the choice for which Ḣ − 2C is skew-symmetric. Since Γ is symmetric in (j, k),
//! C(q, a)·b is the symmetric bilinear form B(a, b) whose quadratic form is the velocity
//! term c(q̇) = C(q, q̇)q̇ of Newton–Euler; polarisation gives it exactly from two RNEA passes
//! per column: C eⱼ = [c(q̇ + s eⱼ) − c(q̇ − s eⱼ)] / 4s (the gravity terms cancel).

use super::check_workspace;
use super::rnea::{local_poses_unchecked, rnea_passes};
use crate::error::check_output;
use crate::error::{check_vector, Result};
use crate::model::Robot;
use crate::spatial::Vec3;
use crate::workspace::Workspace;
use nalgebra::DMatrix;

/// C(q, q̇), n×n. Uses `ws` for scratch; O(n²).
pub fn coriolis_matrix(
    robot: &Robot,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
) -> Result<DMatrix<f64>> {
    if let Some(c) = robot.coupled() {
        return crate::model::mimic::coriolis_matrix(robot, c, ws, q, qd);
    }
    check_workspace(robot, ws)?;
    let n = robot.n();
    check_vector("q", q, n)?;
    check_vector("qd", qd, n)?;
    local_poses_unchecked(robot, ws, q);
    let s = qd.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
    let mut x = std::mem::take(&mut ws.tmp_n[1]);
    let mut zero = std::mem::take(&mut ws.tmp_n[2]);
    zero.as_mut_slice().fill(0.0);
    let no_gravity = Vec3::zeros();
    let mut c = DMatrix::zeros(n, n);
    for j in 0..n {
        x.copy_from_slice(qd);
        x[j] += s;
        rnea_passes(robot, ws, x.as_slice(), zero.as_slice(), &no_gravity, None);
        c.column_mut(j).copy_from(&ws.tau);
        x[j] -= 2.0 * s;
        rnea_passes(robot, ws, x.as_slice(), zero.as_slice(), &no_gravity, None);
        let scale = 0.25 / s;
        for i in 0..n {
            c[(i, j)] = (c[(i, j)] - ws.tau[i]) * scale;
        }
    }
    ws.tmp_n[1] = x;
    ws.tmp_n[2] = zero;
    check_output("coriolis_matrix", c.as_slice(), &[("q", q), ("qd", qd)])?;
    Ok(c)
}

impl Robot {
    /// C(q, q̇) of Christoffel symbols: C(q,q̇)q̇ is the Coriolis and centrifugal torque.
    pub fn coriolis_matrix(&self, q: &[f64], qd: &[f64]) -> Result<DMatrix<f64>> {
        let mut ws = Workspace::new(self);
        coriolis_matrix(self, &mut ws, q, qd)
    }
}
