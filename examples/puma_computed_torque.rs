//! The Puma 560 under computed-torque control along a quintic trajectory, simulated with
//! RK4, in a loop that never leaves Rust; prints the tracking error and the peak torques.
//!
//!     cargo run --release --example puma_computed_torque

use robodyn::control::ComputedTorque;
use robodyn::models;
use robodyn::simulate::{Integrator, SimulationOptions, TorqueSource};
use robodyn::trajectory::Trajectory;
use std::sync::Arc;

fn main() -> robodyn::Result<()> {
    let puma = Arc::new(models::puma560());
    let traj = Trajectory::quintic(&models::PUMA560_QZ, &models::PUMA560_QN, 2.0)?;
    let ctm = ComputedTorque::new(puma.clone(), traj.clone(), &[100.0], &[20.0])?;
    let options = SimulationOptions {
        dt: 1e-3,
        integrator: Integrator::Rk4,
        ..Default::default()
    };
    let sim = puma.simulate(
        &models::PUMA560_QZ,
        &[0.0; 6],
        2.0,
        TorqueSource::Controller(&ctm),
        options,
    )?;
    let (mut qr, mut qdr, mut qddr) = (vec![0.0; 6], vec![0.0; 6], vec![0.0; 6]);
    let mut error: f64 = 0.0;
    let mut peak = [0.0f64; 6];
    for (k, t) in sim.t().iter().enumerate() {
        traj.sample_into(*t, &mut qr, &mut qdr, &mut qddr)?;
        for j in 0..6 {
            error = error.max((sim.q_at(k)[j] - qr[j]).abs());
            peak[j] = peak[j].max(sim.tau_at(k)[j].abs());
        }
    }
    println!(
        "{} samples, {} RK4 steps; max tracking error {error:.2e} rad",
        sim.len(),
        sim.steps()
    );
    println!("peak joint torques (N·m): {peak:.3?}");
    Ok(())
}
