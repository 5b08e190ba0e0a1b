//! Operational-space (task-space) dynamics of the tool (Khatib 1987).
//!
//! With τ = JᵀF the joint torque of an operational force F at the tool (the wrench
//! convention of [`super::statics`]), the joint-space equation of motion
//! H q̈ + C q̇ + G = JᵀF and ẍ = J q̈ + J̇ q̇ give
//!
//! ```text
//! F = Λ ẍ + μ + p,   Λ = (J H⁻¹ Jᵀ)⁻¹,   μ = Λ (J H⁻¹ C q̇ − J̇ q̇),   p = Λ J H⁻¹ G
//! ```
//!
//! (O. Khatib, "A unified approach for motion and force control of robot manipulators:
//! the operational space formulation", IEEE J. Robotics and Automation, 1987). J is the
//! geometric Jacobian in the base frame, restricted to the task rows that `mask` selects
//! (e.g. the three translational rows for a position task).
//!
//! Near a singularity J H⁻¹ Jᵀ loses rank and its inverse grows without bound. Λ is
//! formed from its eigendecomposition Σ σᵢ vᵢvᵢᵀ as Σ wᵢ vᵢvᵢᵀ with wᵢ = 1/σᵢ for
//! σᵢ ≥ ε and wᵢ = σᵢ/ε² below, ε = `damping`·σ_max: the damped inverse σ/(σ² + λ²) with
//! the variable damping λ² = ε² − σ² of Nakamura & Hanafusa 1986 and Chiaverini 1997,
//! applied direction by direction. It is the exact inverse while the condition number of
//! J H⁻¹ Jᵀ stays below 1/`damping`, continuous, bounded by 1/ε, and zero along the
//! directions that the arm cannot move at all; it is never NaN.

use super::check_workspace;
use super::crba::crba;
use super::jacobian::{jacobian, JacobianFrame};
use super::rnea::{bias_torques, gravity_torques};
use super::tool_acceleration::tool_acceleration;
use crate::error::{check_output, check_vector, Error, Result};
use crate::model::Robot;
use crate::workspace::Workspace;
use nalgebra::{DMatrix, DVector, Matrix6, SymmetricEigen, Vector6};

/// The default relative damping of the operational-space inertia's inverse.
pub const DEFAULT_DAMPING: f64 = 1e-8;

/// Λ, μ and p of the tool, for the task rows selected by the mask: 6×6 and 6-vectors in
/// the order [v; ω] of the Jacobian, with zero rows (and columns) for the rows not
/// selected.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskSpaceDynamics {
    /// Operational-space inertia Λ = (J H⁻¹ Jᵀ)⁻¹ (damped near singularities).
    pub lambda: Matrix6<f64>,
    /// Centrifugal and Coriolis force μ = Λ (J H⁻¹ C q̇ − J̇ q̇).
    pub mu: Vector6<f64>,
    /// Gravity force p = Λ J H⁻¹ G.
    pub p: Vector6<f64>,
    /// The task rows: which of [vx, vy, vz, ωx, ωy, ωz] take part.
    pub mask: [bool; 6],
}

impl TaskSpaceDynamics {
    /// The selected rows only: Λ (m×m), μ and p (m).
    pub fn selected(&self) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
        let rows: Vec<usize> = (0..6).filter(|&r| self.mask[r]).collect();
        let m = rows.len();
        (
            DMatrix::from_fn(m, m, |i, j| self.lambda[(rows[i], rows[j])]),
            DVector::from_fn(m, |i, _| self.mu[rows[i]]),
            DVector::from_fn(m, |i, _| self.p[rows[i]]),
        )
    }
}

/// Checks a damping factor: finite and non-negative.
pub(crate) fn check_damping(damping: f64) -> Result<()> {
    if damping.is_finite() && damping >= 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            "damping",
            "a finite number ≥ 0",
            format!("{damping}"),
        ))
    }
}

/// The damped inverse of a symmetric positive semi-definite matrix `a` described in the
/// module docs: exact for eigenvalues above `damping`·σ_max, σ/ε² below.
pub fn damped_inverse(a: &Matrix6<f64>, damping: f64) -> Matrix6<f64> {
    let sym = (a + a.transpose()) * 0.5;
    let eig = SymmetricEigen::new(sym);
    let smax = eig.eigenvalues.amax();
    let eps = damping * smax;
    let mut out = Matrix6::zeros();
    for k in 0..6 {
        let s = eig.eigenvalues[k];
        let w = if s <= 0.0 || smax <= 0.0 {
            0.0
        } else if s >= eps {
            1.0 / s
        } else {
            s / (eps * eps)
        };
        if w != 0.0 {
            let v = eig.eigenvectors.column(k);
            out += v * v.transpose() * w;
        }
    }
    out
}

/// J H⁻¹ Jᵀ (6×6) of the tool (`link = None`) or of link `link`, for the rows in `mask`
/// (zero rows and columns for the others); leaves X = H⁻¹Jᵀ (n×6) in `ws.jt_scratch`,
/// H's Cholesky factor in `ws.factor` and J in `ws.jacobian`. No input checks.
pub(crate) fn inverse_task_inertia(
    robot: &Robot,
    ws: &mut Workspace,
    q: &[f64],
    link: Option<usize>,
    mask: &[bool; 6],
) -> Result<Matrix6<f64>> {
    let n = robot.n();
    crba(robot, ws, q)?;
    jacobian(robot, ws, q, link, JacobianFrame::Base)?;
    let mut factor = std::mem::take(&mut ws.factor);
    if factor.shape() != (n, n) {
        factor = DMatrix::zeros(n, n);
    }
    factor.copy_from(&ws.mass_matrix);
    let Some(chol) = nalgebra::linalg::Cholesky::new(factor) else {
        return Err(Error::SingularMassMatrix {
            detail: "its Cholesky factorisation failed".to_string(),
        });
    };
    // X = H⁻¹ Jᵀ, column r for task row r.
    let mut x = std::mem::take(&mut ws.jt_scratch);
    if x.shape() != (n, 6) {
        x = DMatrix::zeros(n, 6);
    }
    for r in 0..6 {
        for i in 0..n {
            x[(i, r)] = if mask[r] { ws.jacobian[(r, i)] } else { 0.0 };
        }
    }
    chol.solve_mut(&mut x);
    ws.factor = chol.unpack();
    let mut a = Matrix6::zeros();
    for r in 0..6 {
        for c in 0..6 {
            if mask[r] && mask[c] {
                a[(r, c)] = (0..n).map(|i| ws.jacobian[(r, i)] * x[(i, c)]).sum();
            }
        }
    }
    ws.jt_scratch = x;
    Ok(a)
}

/// Λ, μ, p of the tool (`link = None`) or of link `link`'s origin at (q, q̇), for the task
/// rows in `mask`. See the module docs for the equations and the damping.
///
/// ```
/// use robodyn::{models, Workspace};
/// use robodyn::algorithms::task_space_dynamics::task_space_dynamics;
/// // A planar two-link arm with point masses at the elbow and the tip, folded at a right
/// // angle: Λ of the tip's (x, y) position.
/// let arm = models::two_link(1.0, 1.0, 1.0, 1.0, [0.0, 0.0]).unwrap();
/// let mut ws = Workspace::new(&arm);
/// let mask = [true, true, false, false, false, false];
/// let d = task_space_dynamics(&arm, &mut ws, &[0.0, 1.5], &[0.0, 0.0], None, &mask, 0.0).unwrap();
/// // At rest: no velocity force, and F = Λ ẍ + p reproduces the joint-space dynamics.
/// assert!(d.mu.norm() < 1e-12);
/// assert!(d.lambda[(0, 0)] > 0.0 && (d.lambda[(0, 1)] - d.lambda[(1, 0)]).abs() < 1e-12);
/// ```
pub fn task_space_dynamics(
    robot: &Robot,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    link: Option<usize>,
    mask: &[bool; 6],
    damping: f64,
) -> Result<TaskSpaceDynamics> {
    check_workspace(robot, ws)?;
    let n = robot.n();
    check_vector("q", q, n)?;
    check_vector("qd", qd, n)?;
    check_damping(damping)?;
    robot.target_link(link)?;
    let lambda = damped_inverse(&inverse_task_inertia(robot, ws, q, link, mask)?, damping);
    // J̇ q̇: the tool acceleration at q̈ = 0.
    let mut zero = std::mem::take(&mut ws.tmp_n[2]);
    zero.as_mut_slice().fill(0.0);
    let jdqd = tool_acceleration(robot, ws, q, qd, zero.as_slice(), link);
    ws.tmp_n[2] = zero;
    let jdqd = jdqd?;
    // J H⁻¹ G and J H⁻¹ (C q̇ + G), with X = H⁻¹Jᵀ in ws.jt_scratch: (J H⁻¹ b)_r = X[:, r]·b.
    let dot = |x: &DMatrix<f64>, r: usize, b: &DVector<f64>| -> f64 {
        (0..n).map(|i| x[(i, r)] * b[i]).sum()
    };
    let mut jg = Vector6::zeros();
    gravity_torques(robot, ws, q)?;
    for r in (0..6).filter(|&r| mask[r]) {
        jg[r] = dot(&ws.jt_scratch, r, &ws.tau);
    }
    bias_torques(robot, ws, q, qd)?;
    let mut jc = Vector6::zeros();
    for r in (0..6).filter(|&r| mask[r]) {
        jc[r] = dot(&ws.jt_scratch, r, &ws.tau) - jg[r] - jdqd[r];
    }
    let d = TaskSpaceDynamics {
        lambda,
        mu: lambda * jc,
        p: lambda * jg,
        mask: *mask,
    };
    let inputs = [("q", q), ("qd", qd)];
    check_output("task_space_dynamics", d.lambda.as_slice(), &inputs)?;
    check_output("task_space_dynamics", d.mu.as_slice(), &inputs)?;
    check_output("task_space_dynamics", d.p.as_slice(), &inputs)?;
    Ok(d)
}

impl Robot {
    /// (Λ, μ, p) of the tool or of the named link's origin for the task rows in `mask`
    /// (all six when `None`); see
    /// [`task_space_dynamics`](crate::algorithms::task_space_dynamics::task_space_dynamics).
    pub fn task_space_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        link: Option<&str>,
        mask: Option<[bool; 6]>,
        damping: f64,
    ) -> Result<(DMatrix<f64>, DVector<f64>, DVector<f64>)> {
        let l = link.map(|name| self.link_index("link", name)).transpose()?;
        let mut ws = Workspace::new(self);
        let mask = mask.unwrap_or([true; 6]);
        let d = task_space_dynamics(self, &mut ws, q, qd, l, &mask, damping)?;
        Ok(d.selected())
    }
}
