//! Forward dynamics of a floating robot by the articulated-body algorithm, O(n)
//! (Featherstone 2008, §9.3: the floating base as the root of the articulated body).
//!
//! The inward passes of the fixed-base ABA run with the root body moving at v₀, and leave
//! on it the articulated inertia and bias force of the whole robot,
//!   I^A₀ = I₀ + Σ_roots ⁰Xᵢ* I^aᵢ ⁱX₀,  p^A₀ = v₀ ×* I₀v₀ + Σ_roots ⁰Xᵢ* p^aᵢ;
//! the base's free motion is then a'₀ = (I^A₀)⁻¹(τ₀ − p^A₀) (the gravity-shifted
//! acceleration a'₀ = a₀ − ⁰g, a 6 × 6 symmetric positive definite solve), and the
//! outward pass gives the joints' accelerations from it. The base's own acceleration is
//! a₀ = a'₀ + ⁰g, in the free joint's order [v̇; ω̇].

use super::free_joint::{self, NQ, NV};
use super::FloatingRobot;
use crate::algorithms::aba::{aba_inward, aba_outward, RootLoad};
use crate::algorithms::rnea::{local_poses_of, local_poses_unchecked};
use crate::dispatch::{dispatched, view};
use crate::error::{check_output, Error, Result};
use crate::lanes::LaneWorkspace;
use crate::model::Robot;
use crate::scalar::{F64x4, Real};
use crate::spatial::{
    lift, ops, ArticulatedInertia, ArticulatedInertiaT, Force, ForceT, Motion, MotionT, Vec3,
};
use crate::workspace::Workspace;
use nalgebra::Vector3;

/// Factors a symmetric positive definite 6 × 6 M = LDLᵀ in place (its lower triangle
/// read, L's strict lower triangle written there), in any scalar, returning D. A pivot
/// that is not positive (relative to M's largest diagonal entry; NaN included) in any lane
/// is returned as the error.
#[inline(always)]
pub(super) fn factor_spd6<T: Real>(m: &mut [[T; 6]; 6]) -> std::result::Result<[T; 6], T> {
    let mut scale = m[0][0];
    for (k, row) in m.iter().enumerate().skip(1) {
        scale = scale.max(row[k]);
    }
    let mut d = [T::ZERO; 6];
    for j in 0..6 {
        // w = D·(row j of L), so that each entry below takes one product per term.
        let mut w = [T::ZERO; 6];
        let mut dj = m[j][j];
        for k in 0..j {
            w[k] = m[j][k] * d[k];
            dj -= m[j][k] * w[k];
        }
        for l in 0..T::LANES {
            // Written so that a NaN pivot or scale fails the test.
            if !(dj.lane(l) > 1e-12 * scale.lane(l) && dj.lane(l).is_finite()) {
                return Err(dj);
            }
        }
        d[j] = dj;
        let inv = T::ONE / dj;
        for i in j + 1..6 {
            let mut x = m[i][j];
            for k in 0..j {
                x -= m[i][k] * w[k];
            }
            m[i][j] = x * inv;
        }
    }
    Ok(d)
}

/// Solves M x = b in place with M = LDLᵀ from [`factor_spd6`].
#[inline(always)]
pub(super) fn solve_factored6<T: Real>(l: &[[T; 6]; 6], d: &[T; 6], b: &mut [T; 6]) {
    for i in 0..6 {
        for k in 0..i {
            let t = l[i][k] * b[k];
            b[i] -= t;
        }
    }
    for i in 0..6 {
        b[i] /= d[i];
    }
    for i in (0..6).rev() {
        for k in i + 1..6 {
            let t = l[k][i] * b[k];
            b[i] -= t;
        }
    }
}

/// An articulated inertia as a 6 × 6 matrix in [angular; linear] order, column k its
/// product with unit k.
#[inline(always)]
pub(super) fn matrix6_of<T: Real>(ia: &ArticulatedInertiaT<T>) -> [[T; 6]; 6] {
    let mut m = [[T::ZERO; 6]; 6];
    for k in 0..6 {
        let mut e = [T::ZERO; 6];
        e[k] = T::ONE;
        let unit = MotionT::new(
            Vector3::new(e[0], e[1], e[2]),
            Vector3::new(e[3], e[4], e[5]),
        );
        let f = ia.mul_motion(&unit);
        let col = [f.ang.x, f.ang.y, f.ang.z, f.lin.x, f.lin.y, f.lin.z];
        for r in 0..6 {
            m[r][k] = col[r];
        }
    }
    m
}

/// The base's free motion a'₀ = (I^A₀)⁻¹(τ₀ − p^A₀) from the whole robot's articulated
/// inertia and bias force on the base (`root`) and the free joint's τ₀ = `tau0` ([f; n]).
#[inline(always)]
fn base_acceleration_of<T: Real>(
    root: &RootLoad<'_, T>,
    tau0: &[T],
) -> std::result::Result<MotionT<T>, T> {
    let mut m = matrix6_of(&root.ia);
    let pa0 = &root.pa;
    let mut x = [
        tau0[3] - pa0.ang.x,
        tau0[4] - pa0.ang.y,
        tau0[5] - pa0.ang.z,
        tau0[0] - pa0.lin.x,
        tau0[1] - pa0.lin.y,
        tau0[2] - pa0.lin.z,
    ];
    let d = factor_spd6(&mut m)?;
    solve_factored6(&m, &d, &mut x);
    Ok(MotionT::new(
        Vector3::new(x[0], x[1], x[2]),
        Vector3::new(x[3], x[4], x[5]),
    ))
}

/// v̇ into `out`: the base's a₀ = a'₀ + R_bᵀg in the free joint's order [v̇; ω̇], then q̈.
#[inline(always)]
fn write_acceleration<T: Real>(
    gravity: &Vec3,
    bq: &[T],
    a0: &MotionT<T>,
    qdd: &[T],
    out: &mut [T],
) {
    let g = ops::mtv(&free_joint::pose_of(bq).rot, &lift(gravity));
    let lin = ops::add(&a0.lin, &g);
    out[..3].copy_from_slice(lin.as_slice());
    out[3..6].copy_from_slice(a0.ang.as_slice());
    out[NV..NV + qdd.len()].copy_from_slice(qdd);
}

dispatched! {
    /// ABA passes 1 and 2 of the tree on the root body moving at `v0[0]`, adding its
    /// subtrees' load to `load_ia[0]`, `load_pa[0]` (local poses in `ws`); a failing pivot
    /// as (joint, Dᵢ). The one-state path runs [`floating_aba_of`]'s three stages apart
    /// (the tree's passes compiled without the base's solve between them take fewer
    /// instructions than the whole in one body).
    fn inward(
        tree: &Robot,
        ws: &mut Workspace,
        qd: &[f64],
        tau: &[f64],
        v0: &[Motion],
        load_ia: &mut [ArticulatedInertia],
        load_pa: &mut [Force],
    ) -> std::result::Result<(), (usize, f64)> {
        let Workspace { li_m_i, v, c, ia, pa, u, d_inv, uu, .. } = ws;
        view!(li_m_i, qd, tau, v, c, ia, pa, u, d_inv, uu, v0, load_ia, load_pa);
        let mut root = RootLoad { v0: &v0[0], ia: load_ia[0], pa: load_pa[0] };
        let result = aba_inward(tree, li_m_i, qd, tau, Some(&mut root), v, c, ia, pa, u, d_inv, uu);
        load_ia[0] = root.ia;
        load_pa[0] = root.pa;
        result.map_err(|(i, d)| (i, d.lane(0)))
    }
}
dispatched! {
    /// ABA pass 3 of the tree from the root's acceleration `a0[0]` (gravity-shifted); fills
    /// `ws.qdd`.
    fn outward(tree: &Robot, ws: &mut Workspace, a0: &[Motion]) {
        let Workspace { li_m_i, c, u, d_inv, uu, a, qdd, .. } = ws;
        let qdd = qdd.as_mut_slice();
        view!(li_m_i, c, u, d_inv, uu, a, qdd, a0);
        aba_outward(tree, li_m_i, &a0[0], c, u, d_inv, uu, a, qdd);
    }
}

dispatched! {
    /// [`base_acceleration_of`] on one state (compiled for the CPU's widest path).
    fn base_acceleration(v0: &Motion, ia: &ArticulatedInertia, pa: &Force, tau0: &[f64]) -> std::result::Result<Motion, f64> {
        base_acceleration_of(&RootLoad { v0, ia: *ia, pa: *pa }, tau0)
    }
}

dispatched! {
    /// The floating-base ABA on four states: the tree's coordinates in `lw.q`, `lw.qd`
    /// and `lw.qdd` (τ), the free joint's in `base`; v̇ into `out` (nv lanes). False if a
    /// pivot fails in any lane (the caller then runs those states one by one to report
    /// it). The stages and their scalars are those of the one-state path
    /// ([`FloatingRobot::aba_into`]), so that each lane's result is its state's, bitwise.
    pub(crate) fn aba_lanes(robot: &FloatingRobot, lw: &mut LaneWorkspace, base: [&[F64x4]; 3], out: &mut [F64x4]) -> bool {
        let tree = &robot.tree;
        let [bq, bv, bt] = base;
        {
            let LaneWorkspace { q, sin_q, cos_q, li_m_i, .. } = &mut *lw;
            view!(q, sin_q, cos_q, li_m_i);
            local_poses_of(tree, q, sin_q, cos_q, li_m_i);
        }
        let v0 = [free_joint::motion_of(bv)];
        let (mut load_ia, mut load_pa) = base_load(robot, &v0[0]);
        let LaneWorkspace { qd, qdd: tau, tau: qdd, li_m_i, v, a, c, ia, pa, u, d_inv, uu, .. } = lw;
        {
            let (v0, load_ia, load_pa) = (&v0[..], &mut load_ia[..], &mut load_pa[..]);
            let (li_m_i, qd, tau, v) = (&li_m_i[..], &qd[..], &tau[..], &mut v[..]);
            let (c, ia, pa, u) = (&mut c[..], &mut ia[..], &mut pa[..], &mut u[..]);
            let (d_inv, uu) = (&mut d_inv[..], &mut uu[..]);
            view!(li_m_i, qd, tau, v, c, ia, pa, u, d_inv, uu, v0, load_ia, load_pa);
            let mut root = RootLoad { v0: &v0[0], ia: load_ia[0], pa: load_pa[0] };
            if aba_inward(tree, li_m_i, qd, tau, Some(&mut root), v, c, ia, pa, u, d_inv, uu).is_err() {
                return false;
            }
            (load_ia[0], load_pa[0]) = (root.ia, root.pa);
        }
        let root = RootLoad { v0: &v0[0], ia: load_ia[0], pa: load_pa[0] };
        let Ok(a0) = base_acceleration_of(&root, bt) else {
            return false;
        };
        let a0 = [a0];
        {
            let a0 = &a0[..];
            let (li_m_i, c, u, d_inv, uu) = (&li_m_i[..], &c[..], &u[..], &d_inv[..], &uu[..]);
            let (a, qdd) = (&mut a[..], &mut qdd[..]);
            view!(li_m_i, c, u, d_inv, uu, a, qdd, a0);
            aba_outward(tree, li_m_i, &a0[0], c, u, d_inv, uu, a, qdd);
        }
        write_acceleration(&tree.gravity, bq, &a0[0], &qdd[..tree.n()], out);
        true
    }
}

/// The root body's own articulated inertia and bias force, I₀ and v₀ ×* I₀v₀, before the
/// tree's load is added (as one-element slices, for the views of the dispatched passes).
#[inline(always)]
fn base_load<T: Real>(
    robot: &FloatingRobot,
    v0: &MotionT<T>,
) -> ([ArticulatedInertiaT<T>; 1], [ForceT<T>; 1]) {
    let i0 = &robot.base_inertia;
    (
        [ArticulatedInertia::lift_from(i0)],
        [v0.cross_force(&i0.mul_motion_of(v0))],
    )
}

impl FloatingRobot {
    /// v̇ (nv values) by the floating-base ABA into `out`.
    pub fn aba_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        self.check_state(ws, q, &[("v", v), ("tau", tau)])?;
        super::configuration::check_room(out, self.nv())?;
        let tree = &self.tree;
        local_poses_unchecked(tree, ws, &q[NQ..]);
        let v0 = free_joint::motion_of(&v[..NV]);
        let (mut load_ia, mut load_pa) = base_load(self, &v0);
        let singular = |detail: String| Error::SingularMassMatrix { detail };
        inward(
            tree,
            ws,
            &v[NV..],
            &tau[NV..],
            &[v0],
            &mut load_ia,
            &mut load_pa,
        )
        .map_err(|(i, d)| {
            singular(format!(
                "joint {:?} has articulated inertia {d:.3e} about its axis",
                tree.joints[i].name
            ))
        })?;
        let a0 = base_acceleration(&v0, &load_ia[0], &load_pa[0], &tau[..NV]).map_err(|_| {
            singular("the articulated inertia of the whole robot on its base is not positive definite (a base without mass?)".to_string())
        })?;
        outward(tree, ws, &[a0]);
        write_acceleration(&tree.gravity, q, &a0, ws.qdd.as_slice(), out);
        check_output("forward_dynamics", out, &[("q", q), ("v", v), ("tau", tau)])
    }
}
