//! The derivative of the joint-space inertia matrix, ∂H/∂q (n × n × n), by one pass of
//! composite inertias and the inverse-dynamics derivative recursion at rest.
//!
//! Column k of H is the RNEA at q̇ = 0, q̈ = eₖ without gravity, H eₖ = τ(q, 0, eₖ), so its
//! derivative is the recursion of [`super::rnea_derivatives`] (Carpentier & Mansard, RSS
//! 2018) at that point. At rest every velocity vanishes, and with it δvⱼ and the inertia
//! rates Ẏ; the accelerations are aᵢ = Sₖ for the bodies of k's subtree and 0 elsewhere. In
//! the base frame, with Sᵢ the joint axes, I^cᵢ the composite inertias and j ⪯ i read "j is
//! i or an ancestor of i":
//!
//!   δaⱼ = Sₖ × Sⱼ if k ≺ j (a strict ancestor), else 0;
//!   Fᵢ = I^cᵢ Sₖ if k ⪯ i,  I^cₖ Sₖ if i ≺ k,  else 0   (the composite force);
//!   ∂Hᵢₖ/∂qⱼ = (I^cᵢSᵢ)ᵀ δaⱼ                     (j ⪯ i),
//!   ∂Hⱼₖ/∂qᵢ = Sⱼᵀ (Sᵢ ×* Fᵢ + I^cᵢ δaᵢ)          (j ≺ i),
//!
//! and the entries of joints on different branches are zero. The poses, axes and
//! composites are computed once for all k: O(n²d) for depth d, against n passes of the
//! derivative recursion (each with its poses, velocities and inertia rates) for the columns
//! one by one. The motor inertias of H are constant and have no derivative.

use super::check_workspace;
use super::forward_kinematics::joint_poses_then;
use super::rnea_derivatives::Derivatives;
use crate::dispatch::{dispatched, view};
use crate::error::{check_output, check_vector, Error, Result};
use crate::model::Robot;
use crate::scalar::Real;
use crate::spatial::{ForceT, InertiaT, MotionT, PoseT};
use crate::workspace::Workspace;

/// ∂H/∂q into `out` (n³ values, entry (i, k, j) = ∂Hᵢₖ/∂qⱼ at (i·n + k)·n + j), by the
/// recursion of the module documentation.
///
/// ```
/// use robodyn::{models, Workspace, algorithms::mass_matrix_derivatives::mass_matrix_derivatives_into};
/// let puma = models::puma560();
/// let (n, q) = (puma.n(), [0.1, -0.4, 0.3, 0.2, -0.1, 0.5]);
/// let mut ws = Workspace::new(&puma);
/// let mut dh = vec![0.0; n * n * n];
/// mass_matrix_derivatives_into(&puma, &mut ws, &q, &mut dh).unwrap();
/// // ∂H₀₀/∂q₁ against a central difference of the CRBA.
/// let h = |x: f64| { let mut p = q; p[1] += x; puma.mass_matrix(&p).unwrap()[(0, 0)] };
/// let fd = (h(1e-6) - h(-1e-6)) / 2e-6;
/// assert!((dh[1] - fd).abs() < 1e-7);
/// ```
pub fn mass_matrix_derivatives_into(
    robot: &Robot,
    ws: &mut Workspace,
    q: &[f64],
    out: &mut [f64],
) -> Result<()> {
    if robot.coupled().is_some() {
        return Err(Error::invalid(
            "robot",
            "a robot without enforced mimic joints",
            "mimic joints",
        ));
    }
    check_workspace(robot, ws)?;
    let n = robot.n();
    check_vector("q", q, n)?;
    if out.len() != n * n * n {
        return Err(Error::shape(
            "out",
            format!("{} values (n³)", n * n * n),
            format!("{} values", out.len()),
        ));
    }
    ws.derivatives.ensure(n);
    mass_matrix_derivatives_passes(robot, ws, q, out);
    check_output("mass_matrix_derivatives", out, &[("q", q)])
}

dispatched! {
    /// The passes of the module documentation into `out` (no checks).
    fn mass_matrix_derivatives_passes(robot: &Robot, ws: &mut Workspace, q: &[f64], out: &mut [f64]) {
        let Workspace { o_m_i, sin_q, cos_q, derivatives: d, .. } = ws;
        let Derivatives { s, ic, h, dv, .. } = d;
        view!(q, o_m_i, sin_q, cos_q, out);
        passes_of(robot, q, o_m_i, sin_q, cos_q, arith::of(&mut s[..]), arith::of(&mut ic[..]), arith::of(&mut h[..]), arith::of(&mut dv[..]), out);
    }
}

/// The passes for any scalar. By the symmetry of H, column k's pass fills only the rows of
/// k's subtree (rows i ≥ k in depth-first order) and mirrors them: ∂Hₖᵢ/∂q = ∂Hᵢₖ/∂q. For
/// i in the subtree of k, Fᵢ = I^cᵢSₖ and δaᵢ = Sₖ × Sᵢ (0 for i = k); the row entries are
/// those of the j strictly between k and i on the path, the column entries those of the j
/// from k to the parent of i.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn passes_of<T: Real>(
    robot: &Robot,
    q: &[T],
    o_m_i: &mut [PoseT<T>],
    sin_q: &mut [T],
    cos_q: &mut [T],
    s: &mut [MotionT<T>],
    ic: &mut [InertiaT<T>],
    p: &mut [ForceT<T>],
    da: &mut [MotionT<T>],
    out: &mut [T],
) {
    let (n, end) = (robot.n(), &robot.subtree_end);
    // After the poses rather than in a visitor closure ([`crate::algorithms::minverse`]'s
    // start says why).
    joint_poses_then(robot, q, o_m_i, sin_q, cos_q, |_, _| {});
    for (i, (joint, oi)) in robot.joints.iter().zip(&o_m_i[..n]).enumerate() {
        s[i] = joint.subspace_in(oi);
        ic[i] = joint.inertia_in(oi);
    }
    for i in (0..n).rev() {
        if let Some(parent) = robot.joints[i].parent {
            let c = ic[i];
            ic[parent] += c;
        }
    }
    for i in 0..n {
        p[i] = ic[i].mul_motion(&s[i]);
    }
    out[..n * n * n].fill(T::ZERO);
    let entry = |r: usize, c: usize, j: usize| (r * n + c) * n + j;
    for k in 0..n {
        let sk = s[k];
        da[k] = MotionT::ZERO;
        for j in k + 1..end[k] {
            da[j] = sk.cross_motion(&s[j]);
        }
        for i in k..end[k] {
            let force = ic[i].mul_motion(&sk);
            let w = s[i].cross_force(&force) + ic[i].mul_motion(&da[i]);
            let mut j = robot.joints[i].parent;
            while let Some(jj) = j.filter(|&jj| jj >= k) {
                // row i over the joints strictly between k and i, column i over k … λ(i)
                let x = da[jj].dot(&p[i]);
                let y = s[jj].dot(&w);
                out[entry(i, k, jj)] = x;
                out[entry(k, i, jj)] = x;
                out[entry(jj, k, i)] = y;
                out[entry(k, jj, i)] = y;
                j = robot.joints[jj].parent;
            }
            let x = da[i].dot(&p[i]);
            out[entry(i, k, i)] = x;
            out[entry(k, i, i)] = x;
        }
    }
}

impl Robot {
    /// ∂H/∂q, n × n × n with entry (i, k, j) = ∂Hᵢₖ/∂qⱼ (row-major); see
    /// [`mass_matrix_derivatives_into`].
    pub fn mass_matrix_derivatives(&self, q: &[f64]) -> Result<Vec<f64>> {
        let n = self.n();
        let mut out = vec![0.0; n * n * n];
        mass_matrix_derivatives_into(self, &mut Workspace::new(self), q, &mut out)?;
        Ok(out)
    }
}
