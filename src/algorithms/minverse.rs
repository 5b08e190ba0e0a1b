//! H(q)⁻¹ directly, by the articulated-body recursion (Featherstone 2008, §7.3, with
//! q̇ = 0 and g = 0 for all n unit torques at once; Carpentier, "Analytical inverse of the
//! joint space inertia matrix", 2018; Pinocchio's `computeMinverse`), without forming or
//! factorising H.
//!
//! ABA at rest is linear in τ: q̈ = H⁻¹τ. Running it on the n unit torques eₖ together,
//! every quantity becomes a row over k. In the base frame (so that nothing is transformed
//! between frames), with I^Aᵢ the articulated inertia, Uᵢ = I^AᵢSᵢ, Dᵢ = SᵢᵀUᵢ + G²ᵢJmᵢ:
//!
//! backward pass (i = n … 1), for k in the subtree of i (the other entries are zero):
//!   uᵢₖ = δᵢₖ − Sᵢᵀ pᵢₖ,  Rᵢₖ = uᵢₖ / Dᵢ,
//!   I^A_λ += I^Aᵢ − UᵢUᵢᵀ/Dᵢ,  p_λₖ += pᵢₖ + Uᵢ Rᵢₖ;
//! forward pass (i = 1 … n), for k ≥ i (H⁻¹ is symmetric, so the upper triangle suffices):
//!   (H⁻¹)ᵢₖ = Rᵢₖ − (Uᵢ/Dᵢ)ᵀ a_λₖ,  aᵢₖ = a_λₖ + Sᵢ (H⁻¹)ᵢₖ   (a₀ = 0).
//!
//! Each p_λₖ has one contribution: siblings' subtrees are disjoint, so the one child whose
//! subtree holds k writes it, and nothing needs clearing first.
//!
//! Cost O(n²) (O(n·d) in the backward pass for depth d: per joint one 6×6 articulated
//! inertia times Sᵢ and its rank-one reduction, then one 6-vector dot product and update
//! per (i, k) pair; the forward pass one per entry of the upper triangle), against O(n³)
//! for inverting H. The recursion is written once for any scalar: the batch forms
//! ([`crate::batch::mass_matrix_inverse_rows`]) run it on four states at once, SIMD across
//! states.

use super::check_workspace;
use super::forward_kinematics::joint_poses_then;
use super::rnea_derivatives::{DerivativeLanes, Derivatives};
use crate::dispatch::{dispatched, view};
use crate::error::{check_output, check_vector, Error, Result};
use crate::lanes::LaneWorkspace;
use crate::model::Robot;
use crate::scalar::Real;
use crate::spatial::{ArticulatedInertiaT, ForceT, MotionT, PoseT};
use crate::workspace::Workspace;
use nalgebra::DMatrix;

/// The two passes of the module documentation for any scalar (f64 for one state,
/// [`crate::scalar::F64x4`] for four): from the base-frame axes `sv` and the body inertias
/// in `iav` (the start of the articulated inertias) into `minv` (n×n column-major), leaving
/// Uᵢ and 1/Dᵢ in `uv`, `dv`; each joint's subtree ends and depth are the model's.
/// `pf` and `acc` hold n×n forces and motions, used one row of n per depth of the tree
/// (see [`minverse_backward_of`]). On a pivot Dᵢ that is not positive in some lane, the
/// joint and that lane's value of Dᵢ.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn minverse_recursion_of<T: Real>(
    robot: &Robot,
    sv: &[MotionT<T>],
    iav: &mut [ArticulatedInertiaT<T>],
    uv: &mut [ForceT<T>],
    dv: &mut [T],
    pf: &mut [ForceT<T>],
    acc: &mut [MotionT<T>],
    minv: &mut [T],
) -> std::result::Result<(), (usize, f64)> {
    minverse_backward_of(robot, sv, iav, uv, dv, pf, minv, None)?;
    minverse_forward_of(robot, sv, uv, dv, acc, minv, None);
    Ok(())
}

/// The backward pass of the module documentation (see [`minverse_recursion_of`] for the
/// arguments).
///
/// The rows pᵢ· and aᵢ· of joint i live in row slotᵢ = depth of i of `pf` and `acc`
/// (one more with a moving root), not row i: in the backward pass a joint reads its own row on
/// its subtree's columns and writes its parent's on the same columns, and joints of one
/// depth have disjoint subtrees; in the forward pass (depth-first order) the joints run
/// between a parent and its child all lie deeper than the parent. So the recursion touches
/// (depth + 1)·n entries rather than n², which keeps a humanoid's rows in the L1 cache.
///
/// With `root` = Some(r), the tree hangs from a moving root body (r = n; `iav` then has
/// n + 1 entries, `pf` and `acc` a row more): its root joints pass their articulated
/// inertias to `iav[r]` and their pᵢₖ to row 0, as to a parent, leaving there the root
/// body's I^A and the p_rₖ of every joint k (a floating base's,
/// [`crate::floating::minverse`]). With None the tree is fixed at its base.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn minverse_backward_of<T: Real>(
    robot: &Robot,
    sv: &[MotionT<T>],
    iav: &mut [ArticulatedInertiaT<T>],
    uv: &mut [ForceT<T>],
    dv: &mut [T],
    pf: &mut [ForceT<T>],
    minv: &mut [T],
    root: Option<usize>,
) -> std::result::Result<(), (usize, f64)> {
    let n = robot.n();
    let top = usize::from(root.is_some());
    let (endv, depthv) = (&robot.subtree_end[..n], &robot.depth[..n]);
    let slots = n + top;
    let sv = &sv[..n];
    let (iav, uv, dv) = (&mut iav[..slots], &mut uv[..n], &mut dv[..n]);
    let pf = &mut pf[..slots * n];
    // Column-major: entry (r, c) at r + n·c.
    let minv = &mut minv[..n * n];
    for i in (0..n).rev() {
        let joint = &robot.joints[i];
        let s = sv[i];
        let ia = iav[i];
        let u = ia.mul_motion(&s);
        let armature = T::splat(joint.armature());
        let dd = s.dot(&u) + armature;
        let scale = diagonal_scale(&ia).max(armature);
        for k in 0..T::LANES {
            let (x, sc) = (dd.lane(k), scale.lane(k));
            if !(x.is_finite() && x > 1e-12 * sc && sc != 0.0) {
                return Err((i, x));
            }
        }
        let d_inv = T::ONE / dd;
        uv[i] = u;
        dv[i] = d_inv;
        let end = endv[i];
        minv[i + n * i] = d_inv;
        let own = (depthv[i] + top) * n;
        // pᵢₖ for k in the subtree of i below i was written by the one child whose
        // subtree holds k (siblings' subtrees are disjoint), and pᵢᵢ = 0: so nothing
        // needs clearing, and each parent entry is written once.
        match joint.parent.or(root) {
            Some(p) => {
                add_reduced(&mut iav[p], &ia, &u, d_inv);
                let up = own - n;
                pf[up + i] = u * d_inv;
                for k in i + 1..end {
                    let pk = pf[own + k];
                    let x = -s.dot(&pk) * d_inv;
                    minv[i + n * k] = x;
                    pf[up + k] = u.mul_add(x, &pk);
                }
            }
            None => {
                for k in i + 1..end {
                    minv[i + n * k] = -s.dot(&pf[own + k]) * d_inv;
                }
            }
        }
    }
    Ok(())
}

/// The forward pass of the module documentation, after [`minverse_backward_of`] with the
/// same `root`: with Some(r), row 0 of `acc` holds the root body's
/// acceleration a_rₖ under each unit torque k, from which the root joints start.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn minverse_forward_of<T: Real>(
    robot: &Robot,
    sv: &[MotionT<T>],
    uv: &[ForceT<T>],
    dv: &[T],
    acc: &mut [MotionT<T>],
    minv: &mut [T],
    root: Option<usize>,
) {
    let n = robot.n();
    let top = usize::from(root.is_some());
    let slots = n + top;
    let (endv, depthv) = (&robot.subtree_end[..n], &robot.depth[..n]);
    let (sv, uv, dv) = (&sv[..n], &uv[..n], &dv[..n]);
    let acc = &mut acc[..slots * n];
    let minv = &mut minv[..n * n];
    for i in 0..n {
        let joint = &robot.joints[i];
        let s = sv[i];
        let ud = uv[i] * dv[i];
        let end = endv[i];
        let own = (depthv[i] + top) * n;
        // Row i from column i on, mirrored into column i as it is written.
        match joint.parent.or(root) {
            Some(_) => {
                let up = own - n;
                for k in i..end {
                    let ap = acc[up + k];
                    let x = minv[i + n * k] - ap.dot(&ud);
                    minv[i + n * k] = x;
                    minv[k + n * i] = x;
                    acc[own + k] = s.mul_add(x, &ap);
                }
                for k in end..n {
                    let ap = acc[up + k];
                    let x = -ap.dot(&ud);
                    minv[i + n * k] = x;
                    minv[k + n * i] = x;
                    acc[own + k] = s.mul_add(x, &ap);
                }
            }
            None => {
                for k in i..end {
                    let x = minv[i + n * k];
                    minv[k + n * i] = x;
                    acc[own + k] = s * x;
                }
                for k in end..n {
                    minv[i + n * k] = T::ZERO;
                    minv[k + n * i] = T::ZERO;
                    acc[own + k] = MotionT::ZERO;
                }
            }
        }
    }
}

/// The largest |diagonal entry| of the blocks A and C: for a positive semi-definite
/// inertia, the largest |entry| of those blocks (|aᵢⱼ| ≤ √(aᵢᵢaⱼⱼ)), the scale of the pivot
/// test at half the cost.
#[inline(always)]
fn diagonal_scale<T: Real>(ia: &ArticulatedInertiaT<T>) -> T {
    let (a, c) = (&ia.a, &ia.c);
    let m = |x: T, y: T| x.abs().max(y.abs());
    m(a.m11, a.m22).max(m(a.m33, c.m11)).max(m(c.m22, c.m33))
}

/// parent += child − u·uᵀ/D (u read as a 6-vector (ang, lin)) in one pass, on the upper
/// triangles of the symmetric blocks A and C (all that [`ArticulatedInertiaT::mul_motion`]
/// reads) and all of B: the articulated inertia a child passes to its parent.
#[inline(always)]
fn add_reduced<T: Real>(
    parent: &mut ArticulatedInertiaT<T>,
    child: &ArticulatedInertiaT<T>,
    u: &ForceT<T>,
    d_inv: T,
) {
    let (ua, ul) = (&u.ang, &u.lin);
    let (sa, sl) = (ua * d_inv, ul * d_inv);
    let (pa, ca) = (&mut parent.a, &child.a);
    pa.m11 += ca.m11 - sa.x * ua.x;
    pa.m12 += ca.m12 - sa.x * ua.y;
    pa.m13 += ca.m13 - sa.x * ua.z;
    pa.m22 += ca.m22 - sa.y * ua.y;
    pa.m23 += ca.m23 - sa.y * ua.z;
    pa.m33 += ca.m33 - sa.z * ua.z;
    let (pb, cb) = (&mut parent.b, &child.b);
    for r in 0..3 {
        for c in 0..3 {
            pb[(r, c)] += cb[(r, c)] - sa[r] * ul[c];
        }
    }
    let (pc, cc) = (&mut parent.c, &child.c);
    pc.m11 += cc.m11 - sl.x * ul.x;
    pc.m12 += cc.m12 - sl.x * ul.y;
    pc.m13 += cc.m13 - sl.x * ul.z;
    pc.m22 += cc.m22 - sl.y * ul.y;
    pc.m23 += cc.m23 - sl.y * ul.z;
    pc.m33 += cc.m33 - sl.z * ul.z;
}

#[cold]
#[inline(never)]
pub(crate) fn singular(joint: &crate::model::Joint, dd: f64) -> Error {
    Error::SingularMassMatrix {
        detail: format!(
            "joint {:?} has articulated inertia {dd:.3e} about its axis",
            joint.name
        ),
    }
}

/// The recursion's start from q for any scalar: the joint poses, and each body's
/// base-frame axis and inertia (the start of its articulated inertia).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn minverse_start_of<T: Real>(
    robot: &Robot,
    q: &[T],
    o_m_i: &mut [PoseT<T>],
    sin_q: &mut [T],
    cos_q: &mut [T],
    s: &mut [MotionT<T>],
    ia: &mut [ArticulatedInertiaT<T>],
) {
    // After the poses rather than in a visitor closure: a closure the compiler does not
    // inline is compiled without the dispatched copy's CPU features (its fused
    // multiply-adds become calls).
    joint_poses_then(robot, q, o_m_i, sin_q, cos_q, |_, _| {});
    for (i, (joint, oi)) in robot.joints.iter().zip(&o_m_i[..robot.n()]).enumerate() {
        s[i] = joint.subspace_in(oi);
        ia[i] = ArticulatedInertiaT::from(&joint.inertia_in(oi));
    }
}

/// H⁻¹ from q for any scalar: [`minverse_start_of`], then [`minverse_recursion_of`].
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn minverse_passes_of<T: Real>(
    robot: &Robot,
    q: &[T],
    o_m_i: &mut [PoseT<T>],
    sin_q: &mut [T],
    cos_q: &mut [T],
    s: &mut [MotionT<T>],
    ia: &mut [ArticulatedInertiaT<T>],
    u: &mut [ForceT<T>],
    d_inv: &mut [T],
    pf: &mut [ForceT<T>],
    acc: &mut [MotionT<T>],
    minv: &mut [T],
) -> std::result::Result<(), (usize, f64)> {
    minverse_start_of(robot, q, o_m_i, sin_q, cos_q, s, ia);
    minverse_recursion_of(robot, s, ia, u, d_inv, pf, acc, minv)
}

dispatched! {
    /// The two passes of the module documentation into `ws.derivatives.minv` (no input
    /// checks); an error if a pivot Dᵢ is not positive.
    pub(crate) fn minverse_passes(robot: &Robot, ws: &mut Workspace, q: &[f64]) -> Result<()> {
        let n = robot.n();
        let Workspace {
            o_m_i,
            sin_q,
            cos_q,
            derivatives: d,
            ..
        } = ws;
        d.ensure(n);
        let Derivatives { s, ia, u, d_inv, pf, acc, minv, .. } = d;
        let minv = minv.as_mut_slice();
        view!(q, o_m_i, sin_q, cos_q, s, ia, u, d_inv, pf, acc, minv);
        minverse_passes_of(robot, q, o_m_i, sin_q, cos_q, s, ia, u, d_inv, pf, acc, minv)
            .map_err(|(i, dd)| singular(&robot.joints[i], dd))
    }
}

dispatched! {
    /// H⁻¹ of the four states in `lw.q` into `dl.minv` (n×n column-major): the recursion
    /// of the module documentation with every scalar holding four states. False if a
    /// pivot fails in some lane (the caller then runs those states one by one to report
    /// the error).
    pub(crate) fn minverse_lanes(robot: &Robot, lw: &mut LaneWorkspace, dl: &mut DerivativeLanes) -> bool {
        let n = robot.n();
        dl.ensure(n);
        let LaneWorkspace { q, sin_q, cos_q, o_m_i, .. } = lw;
        let DerivativeLanes { s, ia, u, d_inv, pf, acc, minv, .. } = dl;
        view!(q, o_m_i, sin_q, cos_q, s, ia, u, d_inv, pf, acc, minv);
        minverse_passes_of(robot, q, o_m_i, sin_q, cos_q, s, ia, u, d_inv, pf, acc, minv)
        .is_ok()
    }
}

/// H(q)⁻¹ (n×n, symmetric, reflected motor inertia included as in H) by the recursion of
/// the [module documentation](self). Fills `ws.derivatives.minv`. An error if H(q) is
/// singular (a joint that moves no mass and has no motor inertia).
///
/// ```
/// use robodyn::{models, Workspace, algorithms::minverse::mass_matrix_inverse};
/// let panda = models::panda();
/// let mut ws = Workspace::new(&panda);
/// let q = [0.1, -0.4, 0.2, -2.0, 0.3, 1.6, 0.5];
/// let h = panda.mass_matrix(&q).unwrap();
/// let hinv = mass_matrix_inverse(&panda, &mut ws, &q).unwrap();
/// let eye = nalgebra::DMatrix::<f64>::identity(7, 7);
/// assert!((hinv * h - eye).amax() < 1e-9);
/// ```
pub fn mass_matrix_inverse<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
) -> Result<&'w DMatrix<f64>> {
    check_workspace(robot, ws)?;
    check_vector("q", q, robot.n())?;
    minverse_passes(robot, ws, q)?;
    check_output(
        "mass_matrix_inverse",
        ws.derivatives.minv.as_slice(),
        &[("q", q)],
    )?;
    Ok(&ws.derivatives.minv)
}

impl Robot {
    /// H(q)⁻¹ by the articulated-body recursion; see [`mass_matrix_inverse`].
    pub fn mass_matrix_inverse(&self, q: &[f64]) -> Result<DMatrix<f64>> {
        let mut ws = Workspace::new(self);
        let m = mass_matrix_inverse(self, &mut ws, q)?;
        check_output("mass_matrix_inverse", m.as_slice(), &[("q", q)])?;
        Ok(m.clone())
    }
}
