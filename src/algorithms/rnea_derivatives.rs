//! Partial derivatives of inverse dynamics, ∂τ/∂q and ∂τ/∂q̇ (∂τ/∂q̈ = H(q)), by the
//! analytical recursion of Carpentier & Mansard, "Analytical Derivatives of Rigid Body
//! Dynamics Algorithms" (RSS 2018), in the base frame.
//!
//! Everything is expressed in the base frame: Sᵢ the joint's spatial axis, vᵢ and aᵢ the
//! body's spatial velocity and acceleration (a₀ = −g), Iᵢ its spatial inertia, hᵢ = Iᵢvᵢ,
//! fᵢ = Iᵢaᵢ + vᵢ ×* hᵢ. Moving qⱼ turns the whole subtree of j rigidly about Sⱼ, which
//! changes every body-fixed quantity x of that subtree by Sⱼ × x; what is left over is
//! carried by the parent p = λ(j) of j:
//!
//!   ∂vᵢ/∂qⱼ = Sⱼ × vᵢ + δvⱼ,               δvⱼ = v_p × Sⱼ,
//!   ∂aᵢ/∂qⱼ = Sⱼ × aᵢ + δaⱼ − vᵢ × δvⱼ,     δaⱼ = a_p × Sⱼ + v_p × δvⱼ,
//!   ∂vᵢ/∂q̇ⱼ = Sⱼ,  ∂aᵢ/∂q̇ⱼ = 2δvⱼ − vᵢ × Sⱼ        (i in the subtree of j).
//!
//! Substituted into fᵢ, the rotation terms sum to Sⱼ ×* fᵢ and the rest is linear in δvⱼ,
//! δaⱼ through the composite inertia I^cᵢ = Σ Iₖ and the composite "inertia rate"
//! Ẏ^cᵢ = Σ Ẏₖ over the subtree of i, Ẏₖx = vₖ ×* (Iₖx) − Iₖ(vₖ × x) + x ×* hₖ.
//! With F the composite force and τᵢ = Sᵢᵀ Fᵢ, for j = i or an ancestor of i
//!
//!   ∂τᵢ/∂qⱼ = (I^cᵢSᵢ)ᵀ δaⱼ + (Ẏ^cᵢᵀSᵢ)ᵀ δvⱼ,   ∂τᵢ/∂q̇ⱼ = (I^cᵢSᵢ)ᵀ 2δvⱼ + (Ẏ^cᵢᵀSᵢ)ᵀ Sⱼ,
//!
//! and for j an ancestor of i (the column of a joint below)
//!
//!   ∂τⱼ/∂qᵢ = Sⱼᵀ(Sᵢ ×* Fᵢ + I^cᵢ δaᵢ + Ẏ^cᵢ δvᵢ),   ∂τⱼ/∂q̇ᵢ = Sⱼᵀ(I^cᵢ 2δvᵢ + Ẏ^cᵢ Sᵢ).
//!
//! Entries for joints on different branches are zero. One forward pass (poses, velocities,
//! accelerations, δv, δa) and one backward pass (composites, then one 6-vector dot product
//! per pair of related joints) give both matrices: O(n·d) for depth d, O(n²) for a chain.
//!
//! A tool wrench F = [f; m] (the wrench the tool exerts on its environment, base frame,
//! about the tool point p) adds E = (m + p × f, f) to the forces of the tool body's
//! ancestors; f and m stay fixed in the base frame while p moves, ∂p/∂qⱼ = ωⱼ × p + uⱼ for
//! Sⱼ = (ωⱼ, uⱼ), so it contributes Sᵢᵀ(Dⱼ − Sⱼ ×* E) (j = i or an ancestor of i) or Sᵢᵀ Dⱼ
//! (i an ancestor of j), Dⱼ = ((ωⱼ × p + uⱼ) × f, 0), for i, j on the tool's chain.
//!
//! The reflected motor inertia G²Jm q̈ depends on neither q nor q̇. Friction, when asked
//! for, is the torque that overcomes it, −τ_f(q̇) = Bq̇ + Tc·sign q̇: it adds the viscous
//! coefficients B to the diagonal of ∂τ/∂q̇. The Coulomb term is constant on either side of
//! q̇ᵢ = 0 and jumps there; its derivative is taken as zero everywhere, at q̇ᵢ = 0 too.
//!
//! The passes, the tool wrench's terms included, are written once for any scalar: the
//! batch forms ([`crate::batch::inverse_dynamics_derivatives_rows`],
//! [`crate::batch::inverse_dynamics_derivatives_wrench_rows`]) run them on four states at
//! once, SIMD across states, with a wrench per lane.

use super::check_workspace;
use super::forward_kinematics::joint_poses_then;
use super::linearize::Rk4Scratch;
use super::rnea::parse_wrench;
use crate::dispatch::dispatched;
use crate::error::{check_finite, check_output, check_vector, Result};
use crate::lanes::LaneWorkspace;
use crate::model::Joint;
use crate::model::Robot;
use crate::scalar::{F64x4, Real};
use crate::spatial::PoseT;
use crate::spatial::{lift, ArticulatedInertia, ArticulatedInertiaT, Force, ForceT, Inertia};
use crate::spatial::{InertiaT, Motion, MotionT};
use crate::workspace::Workspace;
use nalgebra::{DMatrix, Matrix3, Vector3};

/// Scratch and results of the derivative algorithms ([`rnea_derivatives`],
/// [`super::minverse::mass_matrix_inverse`], [`super::aba_derivatives::aba_derivatives`],
/// [`super::linearize`]), kept in [`Workspace::derivatives`]. It is sized on first use
/// (the only allocation); later calls on the same workspace allocate nothing.
#[derive(Debug, Clone, Default)]
pub struct Derivatives {
    pub(crate) n: usize,
    /// Base-frame joint axes Sᵢ, velocities, accelerations.
    pub(crate) s: Vec<Motion>,
    pub(crate) v: Vec<Motion>,
    pub(crate) a: Vec<Motion>,
    /// δvᵢ = v_λ × Sᵢ and δaᵢ = a_λ × Sᵢ + v_λ × δvᵢ.
    pub(crate) dv: Vec<Motion>,
    pub(crate) da: Vec<Motion>,
    /// Composite inertia, inertia rate and force of each subtree (base frame).
    pub(crate) ic: Vec<Inertia>,
    pub(crate) dy: Vec<InertiaRate>,
    pub(crate) f: Vec<Force>,
    /// The momenta hᵢ = Iᵢvᵢ.
    pub(crate) h: Vec<Force>,
    /// Articulated inertias, U = I^A S and 1/D of the H⁻¹ recursion (base frame); `ia`
    /// has one more slot, for a floating robot's root body.
    pub(crate) ia: Vec<ArticulatedInertia>,
    pub(crate) u: Vec<Force>,
    pub(crate) d_inv: Vec<f64>,
    /// Forces and motions of the H⁻¹ recursion, one row of n per depth of the tree (and
    /// one for a floating robot's root body): the row of joint i, column k at slotᵢ·n + k
    /// (slotᵢ its depth; [`crate::algorithms::minverse`]).
    pub(crate) pf: Vec<Force>,
    pub(crate) acc: Vec<Motion>,
    /// ∂τ/∂q and ∂τ/∂q̇ (n×n), filled by [`rnea_derivatives`].
    pub dtau_dq: DMatrix<f64>,
    pub dtau_dqd: DMatrix<f64>,
    /// H(q)⁻¹ (n×n, symmetric), filled by [`super::minverse::mass_matrix_inverse`].
    pub minv: DMatrix<f64>,
    /// ∂q̈/∂q and ∂q̈/∂q̇ (n×n), filled by [`super::aba_derivatives::aba_derivatives`].
    pub dqdd_dq: DMatrix<f64>,
    pub dqdd_dqd: DMatrix<f64>,
    /// The Jacobians of a linearisation or a step, ∂x'/∂x (2n×2n) and ∂x'/∂τ (2n×n),
    /// filled by [`super::linearize`].
    pub state_jacobian: DMatrix<f64>,
    pub input_jacobian: DMatrix<f64>,
    /// Scratch of the Runge–Kutta step Jacobians.
    pub(crate) rk4: Rk4Scratch<f64>,
    /// τ − b (b = C q̇ + G) of the forward-dynamics derivatives.
    pub(crate) state: Vec<f64>,
    /// τ plus the friction torque, the input of the forward-dynamics derivatives.
    pub(crate) tau_total: Vec<f64>,
    /// Scratch of the four-state form.
    pub(crate) lanes: DerivativeLanes,
}

impl Derivatives {
    /// Sizes the buffers for `n` joints (a no-op once sized).
    #[inline]
    pub(crate) fn ensure(&mut self, n: usize) {
        if self.n == n && self.ia.len() == n + 1 && self.dtau_dq.nrows() == n {
            return;
        }
        self.resize(n);
    }

    #[cold]
    fn resize(&mut self, n: usize) {
        let m = |r, c| DMatrix::zeros(r, c);
        *self = Derivatives {
            n,
            s: vec![Motion::ZERO; n],
            v: vec![Motion::ZERO; n],
            a: vec![Motion::ZERO; n],
            dv: vec![Motion::ZERO; n],
            da: vec![Motion::ZERO; n],
            ic: vec![Inertia::ZERO; n],
            dy: vec![InertiaRate::default(); n],
            f: vec![Force::ZERO; n],
            h: vec![Force::ZERO; n],
            ia: vec![ArticulatedInertia::default(); n + 1],
            u: vec![Force::ZERO; n],
            d_inv: vec![0.0; n],
            pf: vec![Force::ZERO; (n + 1) * n],
            acc: vec![Motion::ZERO; (n + 1) * n],
            dtau_dq: m(n, n),
            dtau_dqd: m(n, n),
            minv: m(n, n),
            dqdd_dq: m(n, n),
            dqdd_dqd: m(n, n),
            state_jacobian: m(2 * n, 2 * n),
            input_jacobian: m(2 * n, n),
            rk4: Rk4Scratch::default(),
            state: vec![0.0; n],
            tau_total: vec![0.0; n],
            lanes: DerivativeLanes::default(),
        };
    }
}

/// Ẏ = X + Xᵀ + [· ×* h] with X = (v ×*)·I: the rate of change of a body's spatial
/// inertia along its motion plus the gyroscopic term, Ẏx = v ×* (Ix) − I(v × x) + x ×* h,
/// or the sum of these over a subtree.
///
/// With v = (ω, u), I = (m, c = h_I/m, I_o) and h = Iv = (h_ω, h_u), writing out the blocks
/// (the Jacobi identity and h_u = mu + ω × h_I) leaves only the columns acting on ω:
///
///   Ẏ = [[A, 0], [−2[h_u]ₓ, 0]],  A = [ω]ₓI_o − I_o[ω]ₓ − ([u]ₓ[h_I]ₓ + [h_I]ₓ[u]ₓ) − [h_ω]ₓ,
///
/// so Ẏ is kept as A and h_u (12 numbers instead of 36).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub(crate) struct InertiaRateT<T> {
    a: Matrix3<T>,
    hu: Vector3<T>,
}

// SAFETY: repr(C) over a 3×3 matrix and a 3-vector, each Fusable.
unsafe impl<T: crate::scalar::Fusable> crate::scalar::Fusable for InertiaRateT<T> {
    type Fused = InertiaRateT<T::Fused>;
}

/// [`InertiaRateT`] for one state.
pub(crate) type InertiaRate = InertiaRateT<f64>;

impl<T: Real> Default for InertiaRateT<T> {
    fn default() -> Self {
        InertiaRateT {
            a: Matrix3::zeros(),
            hu: Vector3::zeros(),
        }
    }
}

impl<T: Real> InertiaRateT<T> {
    /// Ẏ of one body of inertia `i` moving with `v`, with h = Iv.
    #[inline(always)]
    pub(crate) fn of(i: &InertiaT<T>, v: &MotionT<T>, h: &ForceT<T>) -> Self {
        let (w, u, c) = (&v.ang, &v.lin, &i.h);
        // M = [ω]ₓI_o column by column; [ω]ₓI_o − I_o[ω]ₓ = M + Mᵀ (I_o is symmetric).
        let m0 = w.cross(&i.io.column(0).into_owned());
        let m1 = w.cross(&i.io.column(1).into_owned());
        let m2 = w.cross(&i.io.column(2).into_owned());
        // [u]ₓ[c]ₓ + [c]ₓ[u]ₓ = c uᵀ + u cᵀ − 2(u·c)·1.
        let uc = u.dot(c) * 2.0;
        let off = |r: usize, k: usize, mr: &Vector3<T>, mk: &Vector3<T>| {
            mr[k] + mk[r] - (c[r] * u[k] + u[r] * c[k])
        };
        let (xx, yy, zz) = (
            off(0, 0, &m0, &m0) + uc,
            off(1, 1, &m1, &m1) + uc,
            off(2, 2, &m2, &m2) + uc,
        );
        let (xy, xz, yz) = (
            off(0, 1, &m0, &m1),
            off(0, 2, &m0, &m2),
            off(1, 2, &m1, &m2),
        );
        let g = &h.ang;
        InertiaRateT {
            a: Matrix3::new(
                xx,
                xy + g.z,
                xz - g.y,
                xy - g.z,
                yy,
                yz + g.x,
                xz + g.y,
                yz - g.x,
                zz,
            ),
            hu: h.lin,
        }
    }

    /// Ẏx.
    #[inline(always)]
    pub(crate) fn mul(&self, x: &MotionT<T>) -> ForceT<T> {
        ForceT::new(self.a * x.ang, x.ang.cross(&self.hu) * T::splat(2.0))
    }

    /// Ẏᵀx (read as a force: its linear part is zero).
    #[inline(always)]
    pub(crate) fn tr_mul(&self, x: &MotionT<T>) -> ForceT<T> {
        ForceT::new(
            self.a.tr_mul(&x.ang) + self.hu.cross(&x.lin) * T::splat(2.0),
            Vector3::zeros(),
        )
    }
}

impl<T: Real> std::ops::AddAssign for InertiaRateT<T> {
    #[inline(always)]
    fn add_assign(&mut self, o: InertiaRateT<T>) {
        self.a += o.a;
        self.hu += o.hu;
    }
}

/// What the forward pass computes for one body (see [`body_step`]).
pub(crate) struct BodyStep<T> {
    pub s: MotionT<T>,
    pub v: MotionT<T>,
    pub a: MotionT<T>,
    pub dv: MotionT<T>,
    pub inertia: InertiaT<T>,
    pub h: ForceT<T>,
    pub f: ForceT<T>,
    pub dy: InertiaRateT<T>,
}

/// The forward step of a body in the base frame, from its joint's pose ⁰Mᵢ and its
/// parent's velocity v_p and acceleration a_p: Sᵢ, vᵢ, aᵢ, δvᵢ, the inertia Iᵢ (also the
/// start of the composite), hᵢ = Iᵢvᵢ, fᵢ = Iᵢaᵢ + vᵢ ×* hᵢ and Ẏᵢ. δaᵢ is left to the
/// caller. For any scalar.
#[inline(always)]
pub(crate) fn body_step<T: Real>(
    joint: &Joint,
    oi: &PoseT<T>,
    vp: &MotionT<T>,
    ap: &MotionT<T>,
    qd: T,
    qdd: T,
) -> BodyStep<T> {
    let s = joint.subspace_in(oi);
    let v = s.mul_add(qd, vp);
    let a = v.cross_motion(&s).mul_add(qd, &s.mul_add(qdd, ap));
    let inertia = joint.inertia_in(oi);
    let h = inertia.mul_motion(&v);
    BodyStep {
        s,
        v,
        a,
        dv: vp.cross_motion(&s),
        inertia,
        h,
        f: inertia.mul_motion(&a) + v.cross_force(&h),
        dy: InertiaRateT::of(&inertia, &v, &h),
    }
}

/// Entry (i, j) of both matrices from P = I^cᵢSᵢ, Q = Ẏ^cᵢᵀSᵢ and joint j's δvⱼ, δaⱼ, Sⱼ.
#[inline(always)]
fn pair<T: Real>(
    dv: &MotionT<T>,
    da: &MotionT<T>,
    s: &MotionT<T>,
    p: &ForceT<T>,
    qv: &ForceT<T>,
) -> (T, T) {
    (da.dot(p) + dv.dot(qv), dv.dot(p) * 2.0 + s.dot(qv))
}

/// The backward pass of the module documentation for any scalar, from the per-body
/// quantities of [`body_step`] and δa: accumulates the composites (in `ic`, `dy`, `f`)
/// and fills ∂τ/∂q and ∂τ/∂q̇ (n×n column-major, `dq` and `dqd`).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn backward_of<T: Real>(
    robot: &Robot,
    sv: &[MotionT<T>],
    dvv: &[MotionT<T>],
    dav: &[MotionT<T>],
    icv: &mut [InertiaT<T>],
    dyv: &mut [InertiaRateT<T>],
    fv: &mut [ForceT<T>],
    dq: &mut [T],
    dqd: &mut [T],
    friction: bool,
) {
    let n = robot.n();
    let (sv, dvv, dav) = (&sv[..n], &dvv[..n], &dav[..n]);
    let (icv, dyv, fv) = (&mut icv[..n], &mut dyv[..n], &mut fv[..n]);
    let (dq, dqd) = (&mut dq[..n * n], &mut dqd[..n * n]);
    if !robot.is_serial() {
        dq.fill(T::ZERO);
        dqd.fill(T::ZERO);
    }
    for i in (0..n).rev() {
        let joint = &robot.joints[i];
        let s = sv[i];
        let ic = icv[i];
        let dy = dyv[i];
        // P = I^c S, Q = Ẏ^cᵀ S.
        let p = ic.mul_motion(&s);
        let qv = dy.tr_mul(&s);
        // Row i, columns j = i and its ancestors.
        let (x, y) = pair(&dvv[i], &dav[i], &s, &p, &qv);
        dq[i + n * i] = x;
        dqd[i + n * i] = y;
        let dvi = dvv[i];
        // Column i, rows of the ancestors: Sⱼᵀ W.
        let wq = s.cross_force(&fv[i]) + ic.mul_motion(&dav[i]) + dy.mul(&dvi);
        let wv = ic.mul_motion(&dvi) * T::splat(2.0) + dy.mul(&s);
        for run in robot.ancestor_runs(i) {
            for j in run {
                let sj = &sv[j];
                let (x, y) = pair(&dvv[j], &dav[j], sj, &p, &qv);
                dq[i + n * j] = x;
                dqd[i + n * j] = y;
                dq[j + n * i] = sj.dot(&wq);
                dqd[j + n * i] = sj.dot(&wv);
            }
        }
        if friction {
            dqd[i + n * i] += T::splat(joint.friction.viscous);
        }
        if let Some(pj) = joint.parent {
            let fi = fv[i];
            icv[pj] += ic;
            dyv[pj] += dy;
            fv[pj] += fi;
        }
    }
}

/// The forward pass (joint poses ⁰Mᵢ, Sᵢ, vᵢ, aᵢ, δvᵢ, δaᵢ, Iᵢ, Ẏᵢ, fᵢ) and the backward pass
/// ([`backward_of`]) of the module documentation for any scalar (f64 for one state,
/// [`F64x4`] for four, and their [`Fused`](crate::scalar::Fused) views in the FMA copies).
/// `root` is empty for a fixed base (v₀ = 0, a₀ = −g) or holds the root body's velocity
/// and gravity-shifted acceleration [v₀, a₀] (a floating base, base frame).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn passes_of<T: Real>(
    robot: &Robot,
    [q, qd, qdd]: [&[T]; 3],
    root: &[MotionT<T>],
    o_m_i: &mut [PoseT<T>],
    sin_q: &mut [T],
    cos_q: &mut [T],
    [s, v, a, dv, da]: [&mut [MotionT<T>]; 5],
    ic: &mut [InertiaT<T>],
    dy: &mut [InertiaRateT<T>],
    f: &mut [ForceT<T>],
    [dq, dqd]: [&mut [T]; 2],
    friction: bool,
) {
    let (v0, a0) = match root {
        [v0, a0] => (*v0, *a0),
        _ => (
            MotionT::ZERO,
            MotionT::new(Vector3::zeros(), -lift::<T>(&robot.gravity)),
        ),
    };
    joint_poses_then(robot, q, o_m_i, sin_q, cos_q, |i, oi| {
        let (vp, ap) = match robot.joints[i].parent {
            Some(p) => (v[p], a[p]),
            None => (v0, a0),
        };
        let b = body_step(&robot.joints[i], oi, &vp, &ap, qd[i], qdd[i]);
        da[i] = ap.cross_motion(&b.s) + vp.cross_motion(&b.dv);
        f[i] = b.f;
        dy[i] = b.dy;
        ic[i] = b.inertia;
        s[i] = b.s;
        v[i] = b.v;
        a[i] = b.a;
        dv[i] = b.dv;
    });
    backward_of(robot, s, dv, da, ic, dy, f, dq, dqd, friction);
}

/// Scratch of the four-state form of the inverse-dynamics derivatives (every value holds
/// four states), sized on first use.
#[derive(Debug, Clone, Default)]
pub(crate) struct DerivativeLanes {
    n: usize,
    pub(crate) s: Vec<MotionT<F64x4>>,
    pub(crate) v: Vec<MotionT<F64x4>>,
    pub(crate) a: Vec<MotionT<F64x4>>,
    pub(crate) dv: Vec<MotionT<F64x4>>,
    pub(crate) da: Vec<MotionT<F64x4>>,
    pub(crate) ic: Vec<InertiaT<F64x4>>,
    pub(crate) dy: Vec<InertiaRateT<F64x4>>,
    pub(crate) f: Vec<ForceT<F64x4>>,
    pub(crate) h: Vec<ForceT<F64x4>>,
    /// ∂τ/∂q and ∂τ/∂q̇ of the four states, n×n column-major.
    pub(crate) dq: Vec<F64x4>,
    pub(crate) dqd: Vec<F64x4>,
    /// The H⁻¹ recursion's scratch (as in [`Derivatives`]) and H⁻¹, n×n column-major.
    pub(crate) ia: Vec<ArticulatedInertiaT<F64x4>>,
    pub(crate) u: Vec<ForceT<F64x4>>,
    pub(crate) d_inv: Vec<F64x4>,
    pub(crate) pf: Vec<ForceT<F64x4>>,
    pub(crate) acc: Vec<MotionT<F64x4>>,
    pub(crate) minv: Vec<F64x4>,
    /// τ − b, then ∂q̈/∂q and ∂q̈/∂q̇ (n×n column-major) of the forward-dynamics derivatives.
    pub(crate) state: Vec<F64x4>,
    pub(crate) dqdd_dq: Vec<F64x4>,
    pub(crate) dqdd_dqd: Vec<F64x4>,
    /// Scratch of the Runge–Kutta step Jacobians.
    pub(crate) rk4: Rk4Scratch<F64x4>,
    /// Scratch of a floating robot's forward-dynamics derivatives (τ, τ − b, q̈ and the
    /// two nv × nv blocks of ∂τ), sized by them.
    pub(crate) floating: Vec<F64x4>,
}

impl DerivativeLanes {
    #[inline]
    pub(crate) fn ensure(&mut self, n: usize) {
        if self.n == n && self.ia.len() == n + 1 {
            return;
        }
        self.resize(n);
    }

    #[cold]
    fn resize(&mut self, n: usize) {
        let m = vec![MotionT::ZERO; n];
        let z = vec![F64x4::ZERO; n * n];
        *self = DerivativeLanes {
            n,
            s: m.clone(),
            v: m.clone(),
            a: m.clone(),
            dv: m.clone(),
            da: m,
            ic: vec![InertiaT::ZERO; n],
            dy: vec![InertiaRateT::default(); n],
            f: vec![ForceT::ZERO; n],
            h: vec![ForceT::ZERO; n],
            dq: z.clone(),
            dqd: z.clone(),
            ia: vec![ArticulatedInertiaT::default(); n + 1],
            u: vec![ForceT::ZERO; n],
            d_inv: vec![F64x4::ZERO; n],
            pf: vec![ForceT::ZERO; (n + 1) * n],
            acc: vec![MotionT::ZERO; (n + 1) * n],
            minv: z.clone(),
            state: vec![F64x4::ZERO; n],
            dqdd_dq: z.clone(),
            dqdd_dqd: z,
            rk4: Rk4Scratch::default(),
            floating: Vec::new(),
        };
    }
}

dispatched! {
    /// The inverse-dynamics derivatives of the four states in `lw.q`, `lw.qd`, `lw.qdd`
    /// (with the tool wrenches `f_tip`, one per lane, when given), into `dl.dq` and
    /// `dl.dqd`: the recursion of the module documentation with every scalar holding four
    /// states. `root` as in `passes_of` (empty for a fixed base).
    pub(crate) fn rnea_derivatives_lanes(
        robot: &Robot,
        lw: &mut LaneWorkspace,
        dl: &mut DerivativeLanes,
        root: &[MotionT<F64x4>],
        f_tip: Option<&[F64x4; 6]>,
        friction: bool,
    ) {
        dl.ensure(robot.n());
        let LaneWorkspace { q, qd, qdd, sin_q, cos_q, o_m_i, .. } = lw;
        let DerivativeLanes { s, v, a, dv, da, ic, dy, f, dq, dqd, .. } = dl;
        passes_of(
            robot,
            [arith::of(&q[..]), arith::of(&qd[..]), arith::of(&qdd[..])],
            arith::of(root),
            arith::of(&mut o_m_i[..]),
            arith::of(&mut sin_q[..]),
            arith::of(&mut cos_q[..]),
            [&mut s[..], &mut v[..], &mut a[..], &mut dv[..], &mut da[..]].map(arith::of),
            arith::of(&mut ic[..]),
            arith::of(&mut dy[..]),
            arith::of(&mut f[..]),
            [arith::of(&mut dq[..]), arith::of(&mut dqd[..])],
            friction,
        );
        if let Some(w) = f_tip {
            tool_wrench_terms_of(robot, o_m_i, s, dq, w);
        }
    }
}

dispatched! {
    /// The recursion of the module documentation into `ws.derivatives` (no input checks):
    /// fills ⁰Mᵢ, ∂τ/∂q and ∂τ/∂q̇ and returns nothing. `root` as in `passes_of` (empty
    /// for a fixed base).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn rnea_derivatives_passes(
        robot: &Robot,
        ws: &mut Workspace,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        root: &[Motion],
        f_tip: Option<&[f64; 6]>,
        friction: bool,
    ) {
        let Workspace {
            o_m_i,
            sin_q,
            cos_q,
            derivatives: d,
            ..
        } = ws;
        d.ensure(robot.n());
        let Derivatives { s, v, a, dv, da, ic, dy, f, dtau_dq, dtau_dqd, .. } = d;
        passes_of(
            robot,
            [arith::of(q), arith::of(qd), arith::of(qdd)],
            arith::of(root),
            arith::of(&mut o_m_i[..]),
            arith::of(&mut sin_q[..]),
            arith::of(&mut cos_q[..]),
            [&mut s[..], &mut v[..], &mut a[..], &mut dv[..], &mut da[..]].map(arith::of),
            arith::of(&mut ic[..]),
            arith::of(&mut dy[..]),
            arith::of(&mut f[..]),
            [arith::of(dtau_dq.as_mut_slice()), arith::of(dtau_dqd.as_mut_slice())],
            friction,
        );
        if let Some(w) = f_tip {
            tool_wrench_terms_of(robot, o_m_i, s, dtau_dq.as_mut_slice(), w);
        }
    }
}

/// Adds the tool wrench's terms (module documentation) to ∂τ/∂q (`dq`, n×n column-major)
/// from the joint poses ⁰Mᵢ, the base-frame axes Sᵢ and the wrench `w` = [f; m], for any
/// scalar (one state, or four with a wrench per lane).
#[inline(always)]
pub(crate) fn tool_wrench_terms_of<T: Real>(
    robot: &Robot,
    o_m_i: &[PoseT<T>],
    s: &[MotionT<T>],
    dq: &mut [T],
    w: &[T; 6],
) {
    let Some(body) = robot.links[robot.tool_link].joint else {
        return;
    };
    let n = robot.n();
    let tool = o_m_i[body].mul_f64(&(robot.links[robot.tool_link].placement * robot.tool));
    let p = tool.trans;
    let f = Vector3::new(w[0], w[1], w[2]);
    let m = Vector3::new(w[3], w[4], w[5]);
    let e = ForceT::new(m + p.cross(&f), f);
    let mut j = Some(body);
    while let Some(jj) = j {
        let sj = s[jj];
        let dp = sj.ang.cross(&p) + sj.lin;
        let dj = ForceT::new(dp.cross(&f), Vector3::zeros());
        let gj = dj - sj.cross_force(&e);
        let mut i = Some(body);
        while let Some(ii) = i {
            let t = if ii >= jj { gj } else { dj };
            dq[ii + n * jj] += s[ii].dot(&t);
            i = robot.joints[ii].parent;
        }
        j = robot.joints[jj].parent;
    }
}

/// ∂τ/∂q and ∂τ/∂q̇ of τ = RNEA(q, q̇, q̈) (+ JᵀF for a tool wrench `f_tip` = [f; m], base
/// frame, the wrench the tool exerts on its environment; + the torque that overcomes
/// friction when `friction`), by the recursion of Carpentier & Mansard (RSS 2018) set out
/// in the [module documentation](self). ∂τ/∂q̈ is H(q) ([`super::crba::crba`]). Fills
/// `ws.derivatives.dtau_dq` and `ws.derivatives.dtau_dqd` (n×n; entry (i, j) is ∂τᵢ/∂xⱼ).
///
/// ```
/// use robodyn::{models, Workspace, algorithms::rnea_derivatives::rnea_derivatives};
/// // A pendulum of mass m and length l at angle q from hanging: τ = ml²q̈ + mgl sin q,
/// // so ∂τ/∂q = mgl cos q and ∂τ/∂q̇ = 0.
/// let arm = models::double_pendulum(2.0, 1.0, 1.5, 1.0).unwrap();
/// let mut ws = Workspace::new(&arm);
/// let (dq, dqd) = rnea_derivatives(&arm, &mut ws, &[0.3, 0.0], &[0.0; 2], &[0.0; 2], None, false)
///     .unwrap();
/// let (q, qd) = ([0.3, 0.0], [0.0, 0.0]);
/// let h = 1e-6;
/// let tau = |q0: f64| arm.inverse_dynamics(&[q0, 0.0], &qd, &[0.0; 2], None).unwrap();
/// let fd = (tau(q[0] + h) - tau(q[0] - h)) / (2.0 * h);
/// assert!((dq[(0, 0)] - fd[0]).abs() < 1e-6 && (dq[(1, 0)] - fd[1]).abs() < 1e-6);
/// assert!(dqd.amax() < 1e-12);
/// ```
#[allow(clippy::type_complexity)]
pub fn rnea_derivatives<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    f_tip: Option<&[f64; 6]>,
    friction: bool,
) -> Result<(&'w DMatrix<f64>, &'w DMatrix<f64>)> {
    check_workspace(robot, ws)?;
    let n = robot.n();
    check_vector("q", q, n)?;
    check_vector("qd", qd, n)?;
    check_vector("qdd", qdd, n)?;
    if let Some(w) = f_tip {
        check_finite("f_tip", w)?;
        robot.target_link(None)?;
    }
    rnea_derivatives_passes(robot, ws, q, qd, qdd, &[], f_tip, friction);
    let d = &ws.derivatives;
    let f = f_tip.map_or(&[][..], |w| &w[..]);
    let inputs = [("q", q), ("qd", qd), ("qdd", qdd), ("f_tip", f)];
    check_output(
        "inverse_dynamics_derivatives",
        d.dtau_dq.as_slice(),
        &inputs,
    )?;
    check_output(
        "inverse_dynamics_derivatives",
        d.dtau_dqd.as_slice(),
        &inputs,
    )?;
    Ok((&d.dtau_dq, &d.dtau_dqd))
}

impl Robot {
    /// (∂τ/∂q, ∂τ/∂q̇) of inverse dynamics at (q, q̇, q̈), each n×n with entry (i, j) =
    /// ∂τᵢ/∂xⱼ; see [`rnea_derivatives`]. `f_tip` is the tool wrench of
    /// [`Robot::inverse_dynamics`]; `friction` adds the torque that overcomes joint friction.
    pub fn inverse_dynamics_derivatives(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        f_tip: Option<&[f64]>,
        friction: bool,
    ) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        let w = parse_wrench("f_tip", f_tip)?;
        let mut ws = Workspace::new(self);
        let (a, b) = rnea_derivatives(self, &mut ws, q, qd, qdd, w.as_ref(), friction)?;
        let f = f_tip.unwrap_or(&[]);
        let inputs = [("q", q), ("qd", qd), ("qdd", qdd), ("f_tip", f)];
        check_output("inverse_dynamics_derivatives", a.as_slice(), &inputs)?;
        check_output("inverse_dynamics_derivatives", b.as_slice(), &inputs)?;
        Ok((a.clone(), b.clone()))
    }
}
