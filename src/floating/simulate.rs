//! Time integration of a floating robot (see [`crate::contact::simulate`]).

pub use crate::contact::simulate::{FloatingIntegrator, FloatingSimulation, Held};

use super::FloatingRobot;
use crate::error::Result;

impl FloatingRobot {
    /// Simulates from (q0, v0) for `t_final` seconds in steps of `dt` on the configuration
    /// space, free or held by contacts: [`crate::contact::simulate::simulate`].
    #[allow(clippy::too_many_arguments)]
    pub fn simulate(
        &self,
        q0: &[f64],
        v0: &[f64],
        t_final: f64,
        dt: f64,
        method: FloatingIntegrator,
        held: &Held<'_>,
        torque: &mut dyn FnMut(f64, &[f64], &[f64], &mut [f64]) -> Result<()>,
    ) -> Result<FloatingSimulation> {
        crate::contact::simulate::simulate(self, q0, v0, t_final, dt, method, held, torque)
    }
}
