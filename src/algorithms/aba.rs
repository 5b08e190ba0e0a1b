//! Forward dynamics by the articulated-body algorithm (Featherstone 2008, §7.3), O(n).
//!
//! Pass 1 (out): vᵢ, cᵢ = vᵢ × Sᵢq̇ᵢ, I^Aᵢ = Iᵢ, p^Aᵢ = vᵢ ×* Iᵢvᵢ.
//! Pass 2 (in): Uᵢ = I^AᵢSᵢ, Dᵢ = SᵢᵀUᵢ + G²ᵢJmᵢ, uᵢ = τᵢ − Sᵢᵀp^Aᵢ;
//!   I^a = I^Aᵢ − UᵢUᵢᵀ/Dᵢ, p^a = p^Aᵢ + I^a cᵢ + Uᵢuᵢ/Dᵢ, added to the parent through λXᵢ*.
//! Pass 3 (out): a'ᵢ = ⁱXλ a_λ + cᵢ (a₀ = −g), q̈ᵢ = (uᵢ − Uᵢᵀa'ᵢ)/Dᵢ, aᵢ = a'ᵢ + Sᵢq̈ᵢ.

use super::check_workspace;
use super::rnea::{local_poses_of, local_poses_unchecked};
use crate::dispatch::{dispatched, view};
use crate::error::{check_output, check_vector, Error, Result};
use crate::lanes::LaneWorkspace;
use crate::model::Robot;
use crate::scalar::Real;
use crate::spatial::{lift, ArticulatedInertia, ArticulatedInertiaT, ForceT, MotionT, PoseT};
use crate::workspace::Workspace;
use nalgebra::{DVector, Vector3};

/// The three ABA passes for any scalar, with the local poses ⁱ⁻¹Mᵢ given. Returns the first
/// joint whose pivot Dᵢ fails the test Dᵢ > 10⁻¹²·scale in some lane (a joint that moves no
/// mass and has no motor inertia), with its Dᵢ; `qdd` is then unspecified.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn aba_of<T: Real>(
    robot: &Robot,
    li_m_i: &[PoseT<T>],
    qd: &[T],
    tau: &[T],
    v: &mut [MotionT<T>],
    a: &mut [MotionT<T>],
    c: &mut [MotionT<T>],
    ia: &mut [ArticulatedInertiaT<T>],
    pa: &mut [ForceT<T>],
    u: &mut [ForceT<T>],
    d_inv: &mut [T],
    uu: &mut [T],
    qdd: &mut [T],
) -> std::result::Result<(), (usize, T)> {
    aba_inward(robot, li_m_i, qd, tau, None, v, c, ia, pa, u, d_inv, uu)?;
    let a0 = MotionT::new(Vector3::zeros(), -lift::<T>(&robot.gravity));
    aba_outward(robot, li_m_i, &a0, c, u, d_inv, uu, a, qdd);
    Ok(())
}

/// What the inward passes leave on a moving root body: the sums of the articulated
/// inertias and bias forces its root joints' subtrees put on it (its frame).
pub(crate) struct RootLoad<'a, T> {
    pub v0: &'a MotionT<T>,
    pub ia: ArticulatedInertiaT<T>,
    pub pa: ForceT<T>,
}

/// ABA passes 1 and 2 (out: velocities and bias terms; in: articulated inertias). The
/// root joints are mounted on the fixed base (`root` None) or on a moving body, whose
/// velocity `root.v0` is given and which receives their subtrees' load.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn aba_inward<T: Real>(
    robot: &Robot,
    li_m_i: &[PoseT<T>],
    qd: &[T],
    tau: &[T],
    mut root: Option<&mut RootLoad<'_, T>>,
    v: &mut [MotionT<T>],
    c: &mut [MotionT<T>],
    ia: &mut [ArticulatedInertiaT<T>],
    pa: &mut [ForceT<T>],
    u: &mut [ForceT<T>],
    d_inv: &mut [T],
    uu: &mut [T],
) -> std::result::Result<(), (usize, T)> {
    let n = robot.n();
    let (li_m_i, qd, tau) = (&li_m_i[..n], &qd[..n], &tau[..n]);
    let (v, c, ia, pa, u) = (
        &mut v[..n],
        &mut c[..n],
        &mut ia[..n],
        &mut pa[..n],
        &mut u[..n],
    );
    let (d_inv, uu) = (&mut d_inv[..n], &mut uu[..n]);
    for (i, joint) in robot.joints.iter().enumerate() {
        let vj = joint.subspace_times(qd[i]);
        let vi = match (joint.parent, &root) {
            (Some(p), _) => li_m_i[i].inv_act_motion_shaped(joint.rotation, &v[p]) + vj,
            (None, Some(r)) => li_m_i[i].inv_act_motion_shaped(joint.rotation, r.v0) + vj,
            (None, None) => vj,
        };
        c[i] = joint.cross_s(&vi, qd[i]);
        let inertia = &joint.inertia;
        ia[i] = ArticulatedInertia::lift_from(inertia);
        let iv = inertia.mul_motion_of(&vi);
        pa[i] = vi.cross_force(&iv);
        v[i] = vi;
    }
    for i in (0..n).rev() {
        let joint = &robot.joints[i];
        let ui = ia[i].mul_subspace(joint);
        let arm = joint.armature();
        let d = joint.s_dot(&ui) + T::splat(arm);
        let scale = ia[i].scale();
        for k in 0..T::LANES {
            let (dk, sk) = (d.lane(k), scale.lane(k).max(arm));
            // Written so that a NaN pivot or scale fails the test.
            let pivot_ok = dk > 1e-12 * sk && dk.is_finite() && sk != 0.0;
            if !pivot_ok {
                return Err((i, d));
            }
        }
        let di = T::ONE / d;
        let uui = tau[i] - joint.s_dot(&pa[i]);
        u[i] = ui;
        d_inv[i] = di;
        uu[i] = uui;
        if joint.parent.is_none() && root.is_none() {
            continue;
        }
        let mut iai = ia[i];
        iai.sub_outer(&ui, di);
        let pai = pa[i] + iai.mul_motion(&c[i]) + ui * (uui * di);
        let li = &li_m_i[i];
        let ia_p = iai.transformed_by_shaped(li, joint.rotation);
        let pa_p = li.act_force_shaped(joint.rotation, &pai);
        match (joint.parent, root.as_deref_mut()) {
            (Some(p), _) => {
                ia[p] += ia_p;
                pa[p] += pa_p;
            }
            (None, Some(r)) => {
                r.ia += ia_p;
                r.pa += pa_p;
            }
            (None, None) => {}
        }
    }
    Ok(())
}

/// ABA pass 3 (out): a'ᵢ = ⁱXλ a_λ + cᵢ from the root's acceleration `a0` (−g for the
/// fixed base), q̈ᵢ = (uᵢ − Uᵢᵀa'ᵢ)/Dᵢ, aᵢ = a'ᵢ + Sᵢq̈ᵢ.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn aba_outward<T: Real>(
    robot: &Robot,
    li_m_i: &[PoseT<T>],
    a0: &MotionT<T>,
    c: &[MotionT<T>],
    u: &[ForceT<T>],
    d_inv: &[T],
    uu: &[T],
    a: &mut [MotionT<T>],
    qdd: &mut [T],
) {
    let n = robot.n();
    let (li_m_i, c, u, d_inv, uu) = (&li_m_i[..n], &c[..n], &u[..n], &d_inv[..n], &uu[..n]);
    let (a, qdd) = (&mut a[..n], &mut qdd[..n]);
    for (i, joint) in robot.joints.iter().enumerate() {
        let ap = match joint.parent {
            Some(p) => a[p],
            None => *a0,
        };
        let ai = li_m_i[i].inv_act_motion_shaped(joint.rotation, &ap) + c[i];
        let qddi = (uu[i] - ai.dot(&u[i])) * d_inv[i];
        qdd[i] = qddi;
        a[i] = ai + joint.subspace_times(qddi);
    }
}

dispatched! {
    /// ABA with the local poses already in `ws`; fills `ws.qdd`. Returns an error if a pivot
    /// Dᵢ is not positive (a joint that moves no mass and has no motor inertia).
    pub(crate) fn aba_passes(robot: &Robot, ws: &mut Workspace, qd: &[f64], tau: &[f64]) -> Result<()> {
        let Workspace { li_m_i, v, a, c, ia, pa, u, d_inv, uu, qdd, .. } = ws;
        let qdd = qdd.as_mut_slice();
        view!(li_m_i, qd, tau, v, a, c, ia, pa, u, d_inv, uu, qdd);
        aba_of(robot, li_m_i, qd, tau, v, a, c, ia, pa, u, d_inv, uu, qdd)
            .map_err(|(i, d)| singular(robot, i, d.lane(0)))
    }
}

dispatched! {
    /// ABA on four states at once: reads `lw.q`, `lw.qd`, `lw.tau`, fills `lw.qdd`. Returns
    /// false, leaving `lw.qdd` unspecified, if a pivot fails in any lane (the caller then
    /// runs those states one by one to report the error).
    pub(crate) fn aba_lanes(robot: &Robot, lw: &mut LaneWorkspace) -> bool {
        let LaneWorkspace { q, qd, tau, qdd, sin_q, cos_q, li_m_i, v, a, c, ia, pa, u, d_inv, uu, .. } = lw;
        view!(q, sin_q, cos_q, li_m_i, qd, tau, v, a, c, ia, pa, u, d_inv, uu, qdd);
        local_poses_of(robot, q, sin_q, cos_q, li_m_i);
        aba_of(robot, li_m_i, qd, tau, v, a, c, ia, pa, u, d_inv, uu, qdd).is_ok()
    }
}

#[cold]
#[inline(never)]
fn singular(robot: &Robot, i: usize, d: f64) -> Error {
    Error::SingularMassMatrix {
        detail: format!(
            "joint {:?} has articulated inertia {d:.3e} about its axis",
            robot.joints[i].name
        ),
    }
}

/// q̈ = H(q)⁻¹(τ − C(q,q̇)q̇ − G(q)) by ABA. Fills `ws.qdd`.
///
/// ```
/// use robodyn::{models, Workspace, algorithms::{aba::aba, rnea::rnea}};
/// let panda = models::panda();
/// let mut ws = Workspace::new(&panda);
/// let (q, qd, qdd) = ([0.1; 7], [0.2; 7], [0.3; 7]);
/// let tau = rnea(&panda, &mut ws, &q, &qd, &qdd, None).unwrap().clone();
/// let back = aba(&panda, &mut ws, &q, &qd, tau.as_slice()).unwrap();
/// assert!(back.iter().all(|a| (a - 0.3).abs() < 1e-9));
/// ```
pub fn aba<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<&'w DVector<f64>> {
    if let Some(c) = robot.coupled() {
        return crate::model::mimic::forward_dynamics(robot, c, ws, q, qd, tau);
    }
    check_workspace(robot, ws)?;
    let n = robot.n();
    check_vector("q", q, n)?;
    check_vector("qd", qd, n)?;
    check_vector("tau", tau, n)?;
    local_poses_unchecked(robot, ws, q);
    aba_passes(robot, ws, qd, tau)?;
    let inputs = [("q", q), ("qd", qd), ("tau", tau)];
    check_output("forward_dynamics", ws.qdd.as_slice(), &inputs)?;
    Ok(&ws.qdd)
}
