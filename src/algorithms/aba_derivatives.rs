//! Partial derivatives of forward dynamics q̈ = FD(q, q̇, τ) (Carpentier & Mansard, RSS
//! 2018, §IV): differentiating RNEA(q, q̇, FD(q, q̇, τ)) = τ gives
//!
//!   ∂q̈/∂q = −H⁻¹ ∂τ/∂q,   ∂q̈/∂q̇ = −H⁻¹ ∂τ/∂q̇,   ∂q̈/∂τ = H⁻¹,
//!
//! with ∂τ/∂q, ∂τ/∂q̇ the inverse-dynamics derivatives ([`super::rnea_derivatives`])
//! evaluated at q̈ = FD(q, q̇, τ) and H⁻¹ from the articulated-body recursion
//! ([`super::minverse`]). Cost: ABA, the RNEA derivatives and H⁻¹ (each O(n²) at most),
//! then two n×n products (O(n³), small for the n of a manipulator).

use super::check_workspace;
use super::forward_dynamics::{forward_dynamics_with_friction, ForwardDynamicsMethod};
use super::minverse::minverse_passes;
use super::rnea_derivatives::{rnea_derivatives_passes, Derivatives};
use crate::error::{check_output, check_vector, Result};
use crate::model::Robot;
use crate::workspace::Workspace;
use nalgebra::DMatrix;

/// The kernel of [`aba_derivatives`] (inputs checked for length and finiteness by the
/// caller): also leaves q̈ in `ws.qdd`.
pub(crate) fn aba_derivatives_unchecked(
    robot: &Robot,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    friction: bool,
) -> Result<()> {
    let n = robot.n();
    if friction {
        forward_dynamics_with_friction(robot, ws, q, qd, tau, ForwardDynamicsMethod::Aba)?;
    } else {
        super::aba::aba(robot, ws, q, qd, tau)?;
    }
    ws.derivatives.ensure(n);
    let mut qdd = std::mem::take(&mut ws.derivatives.state);
    qdd[..n].copy_from_slice(ws.qdd.as_slice());
    rnea_derivatives_passes(robot, ws, q, qd, &qdd[..n], None, friction);
    ws.derivatives.state = qdd;
    minverse_passes(robot, ws, q)?;
    let Derivatives {
        dtau_dq,
        dtau_dqd,
        minv,
        dqdd_dq,
        dqdd_dqd,
        ..
    } = &mut ws.derivatives;
    neg_product(minv, dtau_dq, dqdd_dq);
    neg_product(minv, dtau_dqd, dqdd_dqd);
    Ok(())
}

/// out = −a·b for square column-major matrices of one size, column by column as sums of
/// scaled columns of a (no allocation, unlike a general matrix product).
#[inline]
pub(crate) fn neg_product(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let n = a.nrows();
    let (a, b, out) = (a.as_slice(), b.as_slice(), out.as_mut_slice());
    for j in 0..n {
        let col = &mut out[j * n..(j + 1) * n];
        col.fill(0.0);
        for k in 0..n {
            let x = -b[k + n * j];
            let ak = &a[k * n..(k + 1) * n];
            for (o, y) in col.iter_mut().zip(ak) {
                *o += x * y;
            }
        }
    }
}

/// (∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ = H⁻¹) of q̈ = FD(q, q̇, τ), each n×n with entry (i, j) = ∂q̈ᵢ/∂xⱼ,
/// by the identities of the [module documentation](self). With `friction`, q̈ is
/// FD(q, q̇, τ + τ_f(q̇)) and ∂q̈/∂q̇ includes the viscous term −H⁻¹B (the Coulomb term's
/// derivative is taken as zero). Fills `ws.derivatives.dqdd_dq`, `.dqdd_dqd`, `.minv`
/// (and `.dtau_dq`, `.dtau_dqd` at q̈, and `ws.qdd`).
///
/// ```
/// use robodyn::{models, Workspace, algorithms::aba_derivatives::aba_derivatives};
/// let arm = models::puma560();
/// let mut ws = Workspace::new(&arm);
/// let (q, qd, tau) = ([0.1, 0.4, -0.3, 0.2, 0.5, -0.1], [0.3; 6], [1.0; 6]);
/// let (dq, _, minv) = aba_derivatives(&arm, &mut ws, &q, &qd, &tau, false).unwrap();
/// let (dq, minv) = (dq.clone(), minv.clone());
/// // A central difference of forward dynamics along q₂ agrees with column 2.
/// let h = 1e-6;
/// let fd = |x: f64| {
///     let mut qq = q;
///     qq[1] += x;
///     arm.forward_dynamics(&qq, &qd, &tau, Default::default()).unwrap()
/// };
/// let col = (fd(h) - fd(-h)) / (2.0 * h);
/// assert!((dq.column(1) - col).amax() < 1e-5 * dq.amax());
/// assert!((minv * arm.mass_matrix(&q).unwrap() - nalgebra::DMatrix::identity(6, 6)).amax() < 1e-9);
/// ```
#[allow(clippy::type_complexity)]
pub fn aba_derivatives<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    friction: bool,
) -> Result<(&'w DMatrix<f64>, &'w DMatrix<f64>, &'w DMatrix<f64>)> {
    check_workspace(robot, ws)?;
    let n = robot.n();
    check_vector("q", q, n)?;
    check_vector("qd", qd, n)?;
    check_vector("tau", tau, n)?;
    aba_derivatives_unchecked(robot, ws, q, qd, tau, friction)?;
    let d = &ws.derivatives;
    let inputs = [("q", q), ("qd", qd), ("tau", tau)];
    for m in [&d.dqdd_dq, &d.dqdd_dqd, &d.minv] {
        check_output("forward_dynamics_derivatives", m.as_slice(), &inputs)?;
    }
    Ok((&d.dqdd_dq, &d.dqdd_dqd, &d.minv))
}

impl Robot {
    /// (∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ = H⁻¹) of forward dynamics at (q, q̇, τ); see
    /// [`aba_derivatives`].
    #[allow(clippy::type_complexity)]
    pub fn forward_dynamics_derivatives(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        friction: bool,
    ) -> Result<(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)> {
        let mut ws = Workspace::new(self);
        let (a, b, c) = aba_derivatives(self, &mut ws, q, qd, tau, friction)?;
        let inputs = [("q", q), ("qd", qd), ("tau", tau)];
        for m in [a, b, c] {
            check_output("forward_dynamics_derivatives", m.as_slice(), &inputs)?;
        }
        Ok((a.clone(), b.clone(), c.clone()))
    }
}
