//! The textbook Lagrangian formulations of the equation of motion, for teaching and for
//! verifying the recursive algorithms: τ = H(q)q̈ + h(q, q̇) + G(q), h = C(q, q̇)q̇.
//!
//! - [`Method::Trace`]: Uicker–Paul, with 4×4 homogeneous transforms and pseudo-inertia
//!   matrices (the course chapter's Dᵢⱼ, Dᵢⱼₖ, Dᵢ), O(n⁴).
//! - [`Method::Jacobian`]: Asada–Slotine, from the centre-of-mass Jacobians J_P⁽ⁱ⁾, J_O⁽ⁱ⁾
//!   (H = Σ mᵢJ_P⁽ⁱ⁾ᵀJ_P⁽ⁱ⁾ + J_O⁽ⁱ⁾ᵀIᵢJ_O⁽ⁱ⁾, Christoffel hᵢⱼₖ), O(n⁴).
//!
//! Both work on any model of the crate (trees included), with the reflected motor inertia
//! I_act = G²Jm on the diagonal of H.

mod jacobian;
mod trace;

use crate::error::{check_vector, Error, Result};
use crate::model::Robot;
use nalgebra::{DMatrix, DVector};

pub use jacobian::{christoffel_symbols, mass_matrix_derivatives};

/// Which textbook formulation to evaluate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Method {
    /// Uicker–Paul: Dᵢⱼ = Σₚ Tr(Uₚⱼ Jₚ Uₚᵢᵀ) + I_act δᵢⱼ, Dᵢⱼₖ = Σₚ Tr(Uₚⱼₖ Jₚ Uₚᵢᵀ),
    /// Dᵢ = −Σₚ mₚ gᵀ Uₚᵢ r̄ₚ.
    Trace,
    /// Asada–Slotine: H from the centre-of-mass Jacobians, hᵢⱼₖ = ∂Hᵢⱼ/∂qₖ − ½∂Hⱼₖ/∂qᵢ,
    /// Gᵢ = −Σⱼ mⱼ gᵀ J_P,ᵢ⁽ʲ⁾.
    Jacobian,
}

impl Method {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "trace" | "uicker" | "paul" => Ok(Method::Trace),
            "jacobian" | "asada" => Ok(Method::Jacobian),
            other => Err(Error::invalid(
                "method",
                "\"trace\" or \"jacobian\"",
                format!("{other:?}"),
            )),
        }
    }
}

/// The equation of motion's terms at (q, q̇): (H(q), h(q, q̇) = C(q, q̇)q̇, G(q)).
pub fn equations_of_motion(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    method: Method,
) -> Result<(DMatrix<f64>, DVector<f64>, DVector<f64>)> {
    check_vector("q", q, robot.n())?;
    check_vector("qd", qd, robot.n())?;
    if let Some(c) = robot.coupled() {
        return crate::model::mimic::equations_of_motion(c, q, qd, method);
    }
    let (h, c, g) = match method {
        Method::Trace => trace::equations_of_motion(robot, q, qd),
        Method::Jacobian => jacobian::equations_of_motion(robot, q, qd),
    };
    let inputs = [("q", q), ("qd", qd)];
    crate::error::check_output("H", h.as_slice(), &inputs)?;
    crate::error::check_output("h", c.as_slice(), &inputs)?;
    crate::error::check_output("G", g.as_slice(), &inputs)?;
    Ok((h, c, g))
}
