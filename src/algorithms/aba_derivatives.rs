//! Partial derivatives of forward dynamics q̈ = FD(q, q̇, τ) (Carpentier & Mansard, RSS
//! 2018, §IV): differentiating RNEA(q, q̇, FD(q, q̇, τ)) = τ gives
//!
//!   ∂q̈/∂q = −H⁻¹ ∂τ/∂q,   ∂q̈/∂q̇ = −H⁻¹ ∂τ/∂q̇,   ∂q̈/∂τ = H⁻¹,
//!
//! with ∂τ/∂q, ∂τ/∂q̇ the inverse-dynamics derivatives ([`super::rnea_derivatives`])
//! evaluated at q̈ = FD(q, q̇, τ) and H⁻¹ from the articulated-body recursion
//! ([`super::minverse`]).
//!
//! The three share one set of base-frame quantities, so the joint poses are computed
//! once: a forward pass gives Sᵢ, Iᵢ, vᵢ, δvᵢ, Ẏᵢ and the accelerations and body forces
//! at q̈ = 0; a backward pass gives the bias torques b = C(q, q̇)q̇ + G(q) as the joints'
//! shares of the composite forces at q̈ = 0, then the recursion of H⁻¹; q̈ = H⁻¹(τ − b)
//! (forward dynamics without a second articulated-body pass); a forward pass gives aᵢ,
//! δaᵢ and fᵢ at that q̈; and the backward pass of the inverse-dynamics derivatives ends.
//! Cost: O(n·d) for the recursions (depth d, O(n²) for a chain), then two n×n products
//! (O(n³), 2n³ multiply-adds, small for the n of a manipulator). The passes are written
//! once for any scalar: the batch forms ([`crate::batch::forward_dynamics_derivatives_rows`],
//! [`crate::batch::linearize_rows`]) run them on four states at once, SIMD across states.

use super::check_workspace;
use super::forward_kinematics::joint_poses_then;
use super::minverse::{minverse_recursion_of, singular};
use super::rnea_derivatives::{backward_of, body_step, DerivativeLanes, Derivatives, InertiaRateT};
use crate::dispatch::{dispatched, view};
use crate::error::{check_output, check_vector, Result};
use crate::lanes::LaneWorkspace;
use crate::model::Robot;
use crate::scalar::Real;
use crate::spatial::{lift, ArticulatedInertiaT, ForceT, InertiaT, MotionT, PoseT};
use crate::workspace::Workspace;
use nalgebra::{DMatrix, Vector3};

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
    ws.derivatives.ensure(n);
    let mut total = std::mem::take(&mut ws.derivatives.tau_total);
    for (i, joint) in robot.joints.iter().enumerate() {
        total[i] = if friction {
            tau[i] + joint.friction.torque(qd[i])
        } else {
            tau[i]
        };
    }
    let r = shared_passes(robot, ws, q, qd, &total[..n], friction);
    ws.derivatives.tau_total = total;
    r
}

dispatched! {
    /// The passes of the module documentation on one set of joint poses: fills H⁻¹, q̈
    /// (`ws.qdd`), ∂τ/∂q and ∂τ/∂q̇ at that q̈ and ∂q̈/∂q, ∂q̈/∂q̇ (`tau` includes friction
    /// when asked for).
    fn shared_passes(
        robot: &Robot,
        ws: &mut Workspace,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        friction: bool,
    ) -> Result<()> {
        let Workspace {
            o_m_i,
            sin_q,
            cos_q,
            derivatives: d,
            qdd,
            ..
        } = ws;
        let Derivatives {
            s,
            v,
            a,
            dv,
            da,
            ic,
            dy,
            f,
            h,
            ia,
            u,
            d_inv,
            pf,
            acc,
            minv,
            state,
            dtau_dq,
            dtau_dqd,
            dqdd_dq,
            dqdd_dqd,
            ..
        } = d;
        let (minv, qdd) = (minv.as_mut_slice(), qdd.as_mut_slice());
        let (dq, dqd) = (dtau_dq.as_mut_slice(), dtau_dqd.as_mut_slice());
        let (dqdd_dq, dqdd_dqd) = (dqdd_dq.as_mut_slice(), dqdd_dqd.as_mut_slice());
        view!(s, v, a, dv, da, ic, dy, f, h, ia, u, d_inv, pf, acc, minv, state, qdd, dq, dqd);
        view!(dqdd_dq, dqdd_dqd, q, qd, tau, o_m_i, sin_q, cos_q);
        let b = Buffers {
            s, v, a, dv, da, ic, dy, f, h, ia, u, d_inv, pf, acc, minv, state, qdd, dq, dqd,
            dqdd_dq, dqdd_dqd,
        };
        passes_of(robot, q, qd, tau, o_m_i, sin_q, cos_q, b, friction)
        .map_err(|(i, dd)| singular(&robot.joints[i], dd))
    }
}

dispatched! {
    /// The forward-dynamics derivatives of the four states in `lw.q`, `lw.qd`, `lw.tau`
    /// (τ including the friction torque when `friction`), into `dl.dqdd_dq`,
    /// `dl.dqdd_dqd`, `dl.minv` (n×n column-major) and q̈ into `lw.qdd`: the passes of the
    /// module documentation with every scalar holding four states. False if a pivot fails
    /// in some lane (the caller then runs those states one by one to report the error).
    pub(crate) fn aba_derivatives_lanes(
        robot: &Robot,
        lw: &mut LaneWorkspace,
        dl: &mut DerivativeLanes,
        friction: bool,
    ) -> bool {
        dl.ensure(robot.n());
        let LaneWorkspace { q, qd, tau, qdd, sin_q, cos_q, o_m_i, .. } = lw;
        let DerivativeLanes {
            s, v, a, dv, da, ic, dy, f, h, ia, u, d_inv, pf, acc, minv, state, dq, dqd,
            dqdd_dq, dqdd_dqd, ..
        } = dl;
        view!(s, v, a, dv, da, ic, dy, f, h, ia, u, d_inv, pf, acc, minv, state, qdd, dq, dqd);
        view!(dqdd_dq, dqdd_dqd, q, qd, tau, o_m_i, sin_q, cos_q);
        let b = Buffers {
            s, v, a, dv, da, ic, dy, f, h, ia, u, d_inv, pf, acc, minv, state, qdd, dq, dqd,
            dqdd_dq, dqdd_dqd,
        };
        passes_of(robot, q, qd, tau, o_m_i, sin_q, cos_q, b, friction)
        .is_ok()
    }
}

/// The per-body and n×n buffers of [`passes_of`], for one scalar.
struct Buffers<'a, T> {
    s: &'a mut [MotionT<T>],
    v: &'a mut [MotionT<T>],
    a: &'a mut [MotionT<T>],
    dv: &'a mut [MotionT<T>],
    da: &'a mut [MotionT<T>],
    ic: &'a mut [InertiaT<T>],
    dy: &'a mut [InertiaRateT<T>],
    f: &'a mut [ForceT<T>],
    h: &'a mut [ForceT<T>],
    ia: &'a mut [ArticulatedInertiaT<T>],
    u: &'a mut [ForceT<T>],
    d_inv: &'a mut [T],
    pf: &'a mut [ForceT<T>],
    acc: &'a mut [MotionT<T>],
    minv: &'a mut [T],
    state: &'a mut [T],
    qdd: &'a mut [T],
    dq: &'a mut [T],
    dqd: &'a mut [T],
    dqdd_dq: &'a mut [T],
    dqdd_dqd: &'a mut [T],
}

/// The passes of the module documentation for any scalar (f64 for one state,
/// [`crate::scalar::F64x4`] for four). On a pivot that is not positive, the joint and its
/// value of Dᵢ ([`minverse_recursion_of`]).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn passes_of<T: Real>(
    robot: &Robot,
    q: &[T],
    qd: &[T],
    tau: &[T],
    o_m_i: &mut [PoseT<T>],
    sin_q: &mut [T],
    cos_q: &mut [T],
    b: Buffers<'_, T>,
    friction: bool,
) -> std::result::Result<(), (usize, f64)> {
    let n = robot.n();
    let Buffers {
        s,
        v,
        a,
        dv,
        da,
        ic,
        dy,
        f,
        h,
        ia,
        u,
        d_inv,
        pf,
        acc,
        minv,
        state,
        qdd,
        dq,
        dqd,
        dqdd_dq,
        dqdd_dqd,
    } = b;
    let (qd, tau) = (&qd[..n], &tau[..n]);
    let a0 = MotionT::new(Vector3::zeros(), -lift::<T>(&robot.gravity));
    // Forward: everything at q̈ = 0 (after the poses rather than in a visitor closure,
    // which is too large to be inlined into the dispatched copies).
    joint_poses_then(robot, q, o_m_i, sin_q, cos_q, |_, _| {});
    for i in 0..n {
        let (vp, ap) = match robot.joints[i].parent {
            Some(p) => (v[p], a[p]),
            None => (MotionT::ZERO, a0),
        };
        let bs = body_step(&robot.joints[i], &o_m_i[i], &vp, &ap, qd[i], T::ZERO);
        s[i] = bs.s;
        v[i] = bs.v;
        a[i] = bs.a;
        dv[i] = bs.dv;
        ic[i] = bs.inertia;
        h[i] = bs.h;
        f[i] = bs.f;
        dy[i] = bs.dy;
        ia[i] = ArticulatedInertiaT::from(&bs.inertia);
    }
    // Backward: the bias torques b = C q̇ + G are the joints' shares of the composite
    // forces at q̈ = 0; then H⁻¹.
    for i in (0..n).rev() {
        let fi = f[i];
        state[i] = tau[i] - s[i].dot(&fi);
        if let Some(p) = robot.joints[i].parent {
            f[p] += fi;
        }
    }
    minverse_recursion_of(robot, s, ia, u, d_inv, pf, acc, minv)?;
    // q̈ = H⁻¹ (τ − b).
    let (minv, x, qdd) = (&minv[..n * n], &state[..n], &mut qdd[..n]);
    qdd.fill(T::ZERO);
    for (column, xc) in minv.chunks_exact(n.max(1)).zip(x) {
        for (out, m) in qdd.iter_mut().zip(column) {
            *out = m.mul_add(*xc, *out);
        }
    }
    // Forward: the accelerations, δa and the body forces at that q̈.
    for i in 0..n {
        let (vp, ap) = match robot.joints[i].parent {
            Some(p) => (v[p], a[p]),
            None => (MotionT::ZERO, a0),
        };
        let (si, vi) = (s[i], v[i]);
        let ai = vi
            .cross_motion(&si)
            .mul_add(qd[i], &si.mul_add(qdd[i], &ap));
        da[i] = ap.cross_motion(&si) + vp.cross_motion(&dv[i]);
        f[i] = ic[i].mul_motion(&ai) + vi.cross_force(&h[i]);
        a[i] = ai;
    }
    backward_of(robot, s, dv, da, ic, dy, f, dq, dqd, friction);
    // ∂q̈/∂x = −H⁻¹ ∂τ/∂x.
    neg_products(minv, [dq, dqd], [dqdd_dq, dqdd_dqd], n);
    Ok(())
}

/// out₁ = −a·b₁ and out₂ = −a·b₂ for square column-major matrices of one size n, column
/// by column as sums of scaled columns of a, four rows at a time (the products are
/// 2n³ multiply-adds, fused in the FMA copies; no allocation, unlike a general matrix
/// product).
#[inline(always)]
fn neg_products<T: Real>(a: &[T], b: [&[T]; 2], out: [&mut [T]; 2], n: usize) {
    if n == 0 {
        return;
    }
    let [b1, b2] = b;
    let [o1, o2] = out;
    let a = &a[..n * n];
    let inputs = b1[..n * n].chunks_exact(n).zip(b2[..n * n].chunks_exact(n));
    let outputs = o1[..n * n]
        .chunks_exact_mut(n)
        .zip(o2[..n * n].chunks_exact_mut(n));
    let full = n / 4 * 4;
    for ((c1, c2), (w1, w2)) in inputs.zip(outputs) {
        for r in (0..full).step_by(4) {
            let (mut x1, mut x2) = ([T::ZERO; 4], [T::ZERO; 4]);
            for (ak, (&y1, &y2)) in a.chunks_exact(n).zip(c1.iter().zip(c2)) {
                let col = &ak[r..r + 4];
                for t in 0..4 {
                    x1[t] = (-col[t]).mul_add(y1, x1[t]);
                    x2[t] = (-col[t]).mul_add(y2, x2[t]);
                }
            }
            w1[r..r + 4].copy_from_slice(&x1);
            w2[r..r + 4].copy_from_slice(&x2);
        }
        for r in full..n {
            let (mut x1, mut x2) = (T::ZERO, T::ZERO);
            for (ak, (&y1, &y2)) in a.chunks_exact(n).zip(c1.iter().zip(c2)) {
                let y = -ak[r];
                x1 = y.mul_add(y1, x1);
                x2 = y.mul_add(y2, x2);
            }
            w1[r] = x1;
            w2[r] = x2;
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
