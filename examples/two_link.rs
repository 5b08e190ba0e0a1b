//! The course chapter's two-link arm: tool pose, Jacobian and the equation of motion, computed by
//! Newton–Euler, by CRBA + Christoffel C + G, and by both Lagrangian formulations.
//!
//!     cargo run --release --example two_link

use nalgebra::DVector;
use robodyn::lagrangian::{equations_of_motion, Method};
use robodyn::{models, JacobianFrame};

fn main() -> robodyn::Result<()> {
    let arm = models::two_link(1.0, 1.0, 1.0, 1.0, [0.01, 0.01])?;
    println!("{arm}\n");
    let (q, qd, qdd) = ([0.3, 0.6], [1.0, -0.5], [0.2, 0.4]);
    let t = arm.forward_kinematics(&q, None)?;
    println!("tool at x = {:.4}, y = {:.4}", t[(0, 3)], t[(1, 3)]);
    println!("J = {:.4}", arm.jacobian(&q, JacobianFrame::Base, None)?);
    let tau = arm.inverse_dynamics(&q, &qd, &qdd, None)?;
    let h = arm.mass_matrix(&q)?;
    let c = arm.coriolis_matrix(&q, &qd)?;
    let g = arm.gravity_torques(&q)?;
    let (qd_v, qdd_v) = (
        DVector::from_column_slice(&qd),
        DVector::from_column_slice(&qdd),
    );
    println!("τ (Newton–Euler)        = {:.9}", tau.transpose());
    println!(
        "τ (H q̈ + C q̇ + G)       = {:.9}",
        (&h * &qdd_v + &c * &qd_v + &g).transpose()
    );
    for method in [Method::Trace, Method::Jacobian] {
        let (hl, hv, gl) = equations_of_motion(&arm, &q, &qd, method)?;
        println!(
            "τ (Lagrange, {method:?}) = {:.9}",
            (hl * &qdd_v + hv + gl).transpose()
        );
    }
    Ok(())
}
