//! Manipulability measures of the tool.
//!
//! - Yoshikawa's kinematic manipulability (T. Yoshikawa, "Manipulability of robotic
//!   mechanisms", Int. J. Robotics Research, 1985): w = √det(J Jᵀ), J the rows of the
//!   base-frame geometric Jacobian that `axes` selects; the volume of the velocity
//!   ellipsoid, |det J| for a square J, zero at a singularity and wherever fewer joints
//!   than selected rows can move the tool (a planar arm's z row is zero: select x and y).
//! - Asada's dynamic measure (H. Asada, "A geometrical representation of manipulator
//!   dynamics and its application to arm design", J. Dyn. Sys., Meas., Control, 1983): the
//!   ratio λ_min/λ_max of the eigenvalues of the operational-space inertia Λ =
//!   (J H⁻¹ Jᵀ)⁻¹ (Khatib 1987), restricted to the `axes` block; 1 for an isotropic
//!   inertia ellipsoid, zero where J has rank below 6. For a non-redundant arm Λ =
//!   J⁻ᵀ H J⁻¹, the form the Robotics Toolbox evaluates.

use super::check_workspace;
use super::jacobian::{jacobian, JacobianFrame};
use super::task_space_dynamics::{damped_inverse, inverse_task_inertia};
use crate::error::{check_vector, Error, Result};
use crate::model::Robot;
use crate::workspace::Workspace;
use nalgebra::{DMatrix, Matrix6, SymmetricEigen};

/// Which manipulability measure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ManipulabilityKind {
    /// √det(J Jᵀ) (Yoshikawa 1985).
    Yoshikawa,
    /// λ_min/λ_max of the operational-space inertia (Asada 1983).
    Asada,
}

impl ManipulabilityKind {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "yoshikawa" => Ok(Self::Yoshikawa),
            "asada" => Ok(Self::Asada),
            other => Err(Error::invalid(
                "kind",
                "\"yoshikawa\" or \"asada\"",
                format!("{other:?}"),
            )),
        }
    }
}

/// Which task directions a measure looks at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum TaskAxes {
    /// All six rows [v; ω] (mixing units: m/s and rad/s).
    All,
    /// The translational rows v.
    Trans,
    /// The rotational rows ω.
    Rot,
    /// The rows [vx, vy, vz, ωx, ωy, ωz] marked true (e.g. x and y for a planar arm).
    Rows([bool; 6]),
}

impl TaskAxes {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "all" => Ok(Self::All),
            "trans" => Ok(Self::Trans),
            "rot" => Ok(Self::Rot),
            other => Err(Error::invalid(
                "axes",
                "\"all\", \"trans\" or \"rot\"",
                format!("{other:?}"),
            )),
        }
    }

    /// The rows taken part, as a mask.
    pub fn mask(self) -> [bool; 6] {
        match self {
            TaskAxes::All => [true; 6],
            TaskAxes::Trans => [true, true, true, false, false, false],
            TaskAxes::Rot => [false, false, false, true, true, true],
            TaskAxes::Rows(m) => m,
        }
    }
}

/// The manipulability of the tool (`link = None`) or of link `link`'s origin at q.
///
/// ```
/// use robodyn::{models, Workspace};
/// use robodyn::algorithms::manipulability::{manipulability, ManipulabilityKind, TaskAxes};
/// // A planar two-link arm: the (x, y) rows of J have determinant l₁l₂ sin q₂.
/// let arm = models::two_link(1.0, 1.0, 0.8, 0.5, [0.0, 0.0]).unwrap();
/// let mut ws = Workspace::new(&arm);
/// let xy = TaskAxes::Rows([true, true, false, false, false, false]);
/// let w = manipulability(&arm, &mut ws, &[0.3, 1.0], None, ManipulabilityKind::Yoshikawa, xy)
///     .unwrap();
/// assert!((w - 0.8 * 0.5 * 1.0_f64.sin()).abs() < 1e-12);
/// ```
pub fn manipulability(
    robot: &Robot,
    ws: &mut Workspace,
    q: &[f64],
    link: Option<usize>,
    kind: ManipulabilityKind,
    axes: TaskAxes,
) -> Result<f64> {
    check_workspace(robot, ws)?;
    check_vector("q", q, robot.n())?;
    let mask = axes.mask();
    if !mask.iter().any(|&b| b) {
        return Err(Error::invalid("axes", "at least one task row", "none"));
    }
    let w = manipulability_of(robot, ws, q, link, kind, &mask)?;
    crate::error::check_output("manipulability", &[w], &[("q", q)])?;
    Ok(w)
}

/// The measure `kind` on the rows of `mask`, unchecked.
fn manipulability_of(
    robot: &Robot,
    ws: &mut Workspace,
    q: &[f64],
    link: Option<usize>,
    kind: ManipulabilityKind,
    mask: &[bool; 6],
) -> Result<f64> {
    match kind {
        ManipulabilityKind::Yoshikawa => {
            let j = jacobian(robot, ws, q, link, JacobianFrame::Base)?;
            let n = robot.n();
            // J Jᵀ on the selected rows, the identity on the others: the same determinant.
            let jjt = Matrix6::from_fn(|a, b| match (mask[a], mask[b]) {
                (true, true) => (0..n).map(|i| j[(a, i)] * j[(b, i)]).sum(),
                _ if a == b => 1.0,
                _ => 0.0,
            });
            Ok(jjt.determinant().abs().sqrt())
        }
        ManipulabilityKind::Asada => {
            if robot.n() < 6 {
                return Ok(0.0);
            }
            let a = inverse_task_inertia(robot, ws, q, link, &[true; 6])?;
            // Rank below 6: J H⁻¹ Jᵀ has a (numerically) zero eigenvalue.
            let e = SymmetricEigen::new(a).eigenvalues;
            if e.min() <= e.amax() * 6.0 * f64::EPSILON {
                return Ok(0.0);
            }
            let lambda = damped_inverse(&a, 0.0);
            let rows: Vec<usize> = (0..6).filter(|&r| mask[r]).collect();
            let block = DMatrix::from_fn(rows.len(), rows.len(), |a, b| lambda[(rows[a], rows[b])]);
            let e = SymmetricEigen::new(block).eigenvalues;
            Ok(e.min() / e.max())
        }
    }
}

impl Robot {
    /// The manipulability of the tool or of the named link's origin; see
    /// [`manipulability`](crate::algorithms::manipulability::manipulability).
    pub fn manipulability(
        &self,
        q: &[f64],
        kind: ManipulabilityKind,
        axes: TaskAxes,
        link: Option<&str>,
    ) -> Result<f64> {
        let l = link.map(|name| self.link_index("link", name)).transpose()?;
        let mut ws = Workspace::new(self);
        manipulability(self, &mut ws, q, l, kind, axes)
    }
}
