//! Analytical derivatives of a floating robot's inverse and forward dynamics: ∂τ/∂q, ∂τ/∂v
//! of τ = RNEA(q, v, v̇) and ∂v̇/∂q, ∂v̇/∂v, ∂v̇/∂τ of v̇ = ABA(q, v, τ), all nv × nv, the
//! derivative in q taken in the tangent space: column k of ∂τ/∂q is d/dε τ(q ⊕ ε eₖ, v, v̇)
//! at ε = 0, with q ⊕ δ the free joint's M·exp(δ) (Pinocchio's convention, so that the
//! matrices compare with `computeRNEADerivatives` and `computeABADerivatives`).
//!
//! The recursion is the fixed-base one of Carpentier & Mansard (RSS 2018; see
//! [`crate::algorithms::rnea_derivatives`]) run in the base frame with the root body
//! moving at v₀, a₀ = v̇₀ − ⁰g, plus the free joint's six axes Sₖ = eₖ (unit twists of the
//! base frame, parent the world, at rest and accelerating by −⁰g). Moving along any of
//! them turns the whole robot, the other five axes included, so each acts as an ancestor
//! of every joint and of the others:
//!
//!   δaₖ = (−⁰g) × Sₖ,  ∂τᵢ/∂qₖ = (I^cᵢSᵢ)ᵀ δaₖ,
//!
//! with I^c₀ (the whole robot's composite inertia) for a free row i. Its velocity enters
//! the base's acceleration without a bias term (a body-frame twist's rate is the body's
//! spatial acceleration), so the axes do not commute in the velocity-product terms: for
//! every body m, ∂fₘ/∂vₖ = Iₘ(v₀ × Sₖ) + ẎₘSₖ, and
//!
//!   ∂τᵢ/∂vₖ = (I^cᵢSᵢ)ᵀ(v₀ × Sₖ) + (Ẏ^cᵢᵀSᵢ)ᵀSₖ.
//!
//! The rows of the free joint over a joint j of the tree are Sₖᵀ of the fixed-base
//! column terms (Sⱼ ×* Fⱼ + I^cⱼδaⱼ + Ẏ^cⱼδvⱼ and I^cⱼ2δvⱼ + Ẏ^cⱼSⱼ). Forward dynamics
//! follows from ∂v̇/∂x = −H⁻¹ ∂τ/∂x at v̇ = ABA(q, v, τ) and ∂v̇/∂τ = H⁻¹.

use super::configuration::check_room;
use super::crba::{force_values, unit_twist_of};
use super::free_joint::{self, NQ, NV};
use super::FloatingRobot;
use crate::algorithms::rnea_derivatives::rnea_derivatives_lanes as tree_derivatives_lanes;
use crate::algorithms::rnea_derivatives::{rnea_derivatives_passes, DerivativeLanes, InertiaRateT};
use crate::dispatch::{dispatched, view};
use crate::error::{check_output, Result};
use crate::lanes::LaneWorkspace;
use crate::scalar::F64x4;
use crate::scalar::Real;
use crate::spatial::{lift, ops};
use crate::spatial::{ForceT, InertiaT, Motion, MotionT, Vec3};
use crate::workspace::Workspace;
use nalgebra::DMatrix;
use nalgebra::Vector3;

/// What the floating rows read from the tree's derivative pass (module docs): its axes
/// Sᵢ, composite inertias I^cᵢ and their rates Ẏ^cᵢ, forces Fᵢ, the column terms δaᵢ and
/// δvᵢ, and its n × n column-major block [∂τ/∂q, ∂τ/∂q̇].
pub(crate) struct TreeTerms<'a, T> {
    s: &'a [MotionT<T>],
    ic: &'a [InertiaT<T>],
    dy: &'a [InertiaRateT<T>],
    f: &'a [ForceT<T>],
    da: &'a [MotionT<T>],
    dv: &'a [MotionT<T>],
    block: [&'a [T]; 2],
}

/// (∂τ/∂q, ∂τ/∂v) of a floating robot (row-major nv × nv into `dq`, `dv`) for any scalar,
/// from the tree's pass on the root body moving at v₀ (`v0`) in the world accelerating at
/// −⁰g (`world`, the base frame's acceleration of the world's gravity field): the free
/// joint's block, its rows and columns over the tree's joints, and the tree's block.
#[inline(always)]
pub(crate) fn floating_derivatives_of<T: Real>(
    robot: &FloatingRobot,
    v0: &MotionT<T>,
    world: &MotionT<T>,
    t: TreeTerms<'_, T>,
    dq: &mut [T],
    dv: &mut [T],
) {
    let (n, nv) = (robot.n(), robot.nv());
    // The whole robot's composite inertia and inertia rate, the root body's included.
    let i0 = InertiaT::lift(&robot.base_inertia);
    let mut ic0 = i0;
    let mut dy0 = InertiaRateT::of(&i0, v0, &i0.mul_motion(v0));
    for (i, joint) in robot.tree.joints.iter().enumerate() {
        if joint.parent.is_none() {
            ic0 += t.ic[i];
            dy0 += t.dy[i];
        }
    }
    let s: [MotionT<T>; NV] = std::array::from_fn(unit_twist_of);
    let da: [MotionT<T>; NV] = std::array::from_fn(|k| world.cross_motion(&s[k]));
    let w: [MotionT<T>; NV] = std::array::from_fn(|k| v0.cross_motion(&s[k]));
    // The free joint's block.
    for k in 0..NV {
        let p = ic0.mul_motion(&s[k]);
        let qv = dy0.tr_mul(&s[k]);
        for l in 0..NV {
            dq[k * nv + l] = da[l].dot(&p);
            dv[k * nv + l] = w[l].dot(&p) + s[l].dot(&qv);
        }
    }
    let [block_q, block_v] = t.block;
    for i in 0..n {
        let (si, ic, dy) = (t.s[i], t.ic[i], t.dy[i]);
        // Row i over the free joint's columns.
        let p = ic.mul_motion(&si);
        let qv = dy.tr_mul(&si);
        let row = (NV + i) * nv;
        for k in 0..NV {
            dq[row + k] = da[k].dot(&p);
            dv[row + k] = w[k].dot(&p) + s[k].dot(&qv);
        }
        // The free joint's rows over column i.
        let wq = si.cross_force(&t.f[i]) + ic.mul_motion(&t.da[i]) + dy.mul(&t.dv[i]);
        let wv = ic.mul_motion(&t.dv[i]) * T::splat(2.0) + dy.mul(&si);
        let (wq, wv) = (force_values(&wq), force_values(&wv));
        for k in 0..NV {
            dq[k * nv + NV + i] = wq[k];
            dv[k * nv + NV + i] = wv[k];
        }
        // The tree's block.
        for j in 0..n {
            dq[row + NV + j] = block_q[i + n * j];
            dv[row + NV + j] = block_v[i + n * j];
        }
    }
}

dispatched! {
    /// [`floating_derivatives_of`] on one state, from the tree's pass in `ws.derivatives`
    /// (`root` = [v₀, the world's −⁰g]).
    fn floating_rows(robot: &FloatingRobot, ws: &Workspace, root: &[Motion], dq: &mut [f64], dv: &mut [f64]) {
        let d = &ws.derivatives;
        let (s, ic, dy, f, da, dvs) = (&d.s[..], &d.ic[..], &d.dy[..], &d.f[..], &d.da[..], &d.dv[..]);
        let (bq, bv) = (d.dtau_dq.as_slice(), d.dtau_dqd.as_slice());
        view!(s, ic, dy, f, da, dvs, bq, bv, root, dq, dv);
        let t = TreeTerms { s, ic, dy, f, da, dv: dvs, block: [bq, bv] };
        floating_derivatives_of(robot, &root[0], &root[1], t, dq, dv);
    }
}

/// The root body's v₀ = v_b and a₀ = v̇_b + (world), the world's acceleration −R_bᵀg in
/// the base frame (gravity as an acceleration of the world), from the free joint's q, v, v̇.
#[inline(always)]
fn base_terms<T: Real>(
    gravity: &Vec3,
    [q, v, a]: [&[T]; 3],
) -> (MotionT<T>, MotionT<T>, MotionT<T>) {
    let g = ops::mtv(&free_joint::pose_of(q).rot, &lift(gravity));
    let world = MotionT::new(Vector3::zeros(), ops::neg(&g));
    let v0 = free_joint::motion_of(v);
    (v0, free_joint::motion_of(a) + world, world)
}

dispatched! {
    /// (∂τ/∂q, ∂τ/∂v) of four states (the tree's coordinates in `lw.q`, `lw.qd`, `lw.qdd`,
    /// the free joint's in `base`) into `out`: 2·nv² lanes, ∂τ/∂q then ∂τ/∂v, row-major.
    pub(crate) fn rnea_derivatives_lanes(robot: &FloatingRobot, lw: &mut LaneWorkspace, dl: &mut DerivativeLanes, base: [&[F64x4]; 3], out: &mut [F64x4]) {
        let tree = &robot.tree;
        let nv = robot.nv();
        let (v0, a0, world) = base_terms(&tree.gravity, base);
        tree_derivatives_lanes(tree, lw, dl, &[v0, a0], None, false);
        let root = [v0, world];
        let DerivativeLanes { s, ic, dy, f, da, dv, dq, dqd, .. } = dl;
        let (s, ic, dy, f, da, dvs, bq, bv, root) = (&s[..], &ic[..], &dy[..], &f[..], &da[..], &dv[..], &dq[..], &dqd[..], &root[..]);
        let (oq, ov) = out.split_at_mut(nv * nv);
        view!(s, ic, dy, f, da, dvs, bq, bv, root, oq, ov);
        let t = TreeTerms { s, ic, dy, f, da, dv: dvs, block: [bq, bv] };
        floating_derivatives_of(robot, &root[0], &root[1], t, oq, ov);
    }
}

/// X = −H⁻¹·D for the two row-major nv × nv blocks of `d` (∂τ/∂q, ∂τ/∂v) into `xs`, H⁻¹
/// row-major in `minv`, for any scalar: in blocks of 4 × C entries of X held in registers
/// over the sum, so that each load of H⁻¹ or D feeds several multiply-adds (C = 3 for
/// four-state lanes: 12 accumulators and a row of D in the 16 vector registers).
#[inline(always)]
fn minus_minv_products_of<T: Real, const C: usize>(
    nv: usize,
    d: &[T],
    xs: [&mut [T]; 2],
    minv: &[T],
) {
    let minv = &minv[..nv * nv];
    let (rows4, cols) = (nv - nv % 4, nv - nv % C);
    for (db, xb) in d[..2 * nv * nv].chunks_exact(nv * nv).zip(xs) {
        let xb = &mut xb[..nv * nv];
        for i in (0..rows4).step_by(4) {
            for j in (0..cols).step_by(C) {
                product_block::<T, 4, C>(nv, i, j, db, minv, xb);
            }
            for j in cols..nv {
                product_block::<T, 4, 1>(nv, i, j, db, minv, xb);
            }
        }
        for i in rows4..nv {
            for j in (0..cols).step_by(C) {
                product_block::<T, 1, C>(nv, i, j, db, minv, xb);
            }
            for j in cols..nv {
                product_block::<T, 1, 1>(nv, i, j, db, minv, xb);
            }
        }
    }
}

/// Rows i..i + R and columns j..j + C of X = −H⁻¹·D ([`minus_minv_products_of`]).
#[inline(always)]
fn product_block<T: Real, const R: usize, const C: usize>(
    nv: usize,
    i: usize,
    j: usize,
    d: &[T],
    minv: &[T],
    x: &mut [T],
) {
    let mut acc = [[T::ZERO; C]; R];
    let rows: [&[T]; R] = std::array::from_fn(|r| &minv[(i + r) * nv..][..nv]);
    for k in 0..nv {
        let dk: &[T; C] = d[k * nv + j..][..C].try_into().unwrap();
        for r in 0..R {
            let m = rows[r][k];
            for c in 0..C {
                acc[r][c] = m.mul_add(dk[c], acc[r][c]);
            }
        }
    }
    for (r, row) in acc.iter().enumerate() {
        for (c, &v) in row.iter().enumerate() {
            x[(i + r) * nv + j + c] = -v;
        }
    }
}

dispatched! {
    /// [`minus_minv_products_of`] on four states per lane, H⁻¹ the third block of `out`.
    fn minus_minv_products_lanes(nv: usize, d: &[F64x4], out: &mut [F64x4]) {
        let (x, minv) = out.split_at_mut(2 * nv * nv);
        let (xq, xv) = x.split_at_mut(nv * nv);
        view!(d, xq, xv, minv);
        minus_minv_products_of::<_, 3>(nv, d, [xq, xv], minv);
    }
}

/// The forward-dynamics derivatives of four states (the tree's coordinates in `lw.q`,
/// `lw.qd`, `lw.qdd` = τ, the free joint's in `base`) into `out`: 3·nv² lanes, ∂v̇/∂q, ∂v̇/∂v
/// and H⁻¹, row-major, by the stages of [`FloatingRobot::aba_derivatives_into`] (H⁻¹ by the
/// recursion, v̇ = H⁻¹(τ − b), the RNEA derivatives at v̇, −H⁻¹∂τ/∂x). False if a pivot
/// fails in some lane.
pub(crate) fn aba_derivatives_lanes(
    robot: &FloatingRobot,
    lw: &mut LaneWorkspace,
    dl: &mut DerivativeLanes,
    base: [&[F64x4]; 3],
    out: &mut [F64x4],
) -> bool {
    let (n, nv) = (robot.n(), robot.nv());
    if !super::minverse::minverse_lanes(robot, lw, dl, &mut out[2 * nv * nv..3 * nv * nv]) {
        return false;
    }
    let mut t = std::mem::take(&mut dl.floating);
    t.resize(3 * nv + 2 * nv * nv, F64x4::ZERO);
    let (state, d) = t.split_at_mut(3 * nv);
    let (tau, rest) = state.split_at_mut(nv);
    let (b, qdd) = rest.split_at_mut(nv);
    // τ aside, then the bias b = RNEA(q, v, 0) and τ − b
    tau[..NV].copy_from_slice(&base[2][..NV]);
    tau[NV..].copy_from_slice(&lw.qdd[..n]);
    lw.qdd[..n].fill(F64x4::ZERO);
    let zero = [F64x4::ZERO; NV];
    super::rnea::rnea_lanes(robot, lw, [base[0], base[1], &zero], b);
    for (x, &ti) in b.iter_mut().zip(tau.iter()) {
        *x = ti - *x;
    }
    // v̇ = H⁻¹(τ − b), in the one-state path's order of sums
    let minv = &out[2 * nv * nv..3 * nv * nv];
    for (a, row) in qdd.iter_mut().zip(minv.chunks_exact(nv)) {
        *a = row
            .iter()
            .zip(b.iter())
            .fold(F64x4::ZERO, |s, (&m, &x)| s + m * x);
    }
    lw.qdd[..n].copy_from_slice(&qdd[NV..]);
    rnea_derivatives_lanes(robot, lw, dl, [base[0], base[1], &qdd[..NV]], d);
    minus_minv_products_lanes(nv, d, out);
    dl.floating = t;
    true
}

impl FloatingRobot {
    /// (∂τ/∂q, ∂τ/∂v) of τ = RNEA(q, v, a), each nv × nv row-major into `dtau_dq` and
    /// `dtau_dv` (entry (i, j) = ∂τᵢ/∂xⱼ, q in the tangent space; see the module docs).
    /// ∂τ/∂a is H(q) ([`FloatingRobot::crba_into`]).
    pub fn rnea_derivatives_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        dtau_dq: &mut [f64],
        dtau_dv: &mut [f64],
    ) -> Result<()> {
        self.check_state(ws, q, &[("v", v), ("a", a)])?;
        let nv = self.nv();
        check_room(dtau_dq, nv * nv)?;
        check_room(dtau_dv, nv * nv)?;
        self.rnea_derivatives_unchecked(ws, q, v, a, dtau_dq, dtau_dv);
        let inputs = [("q", q), ("v", v), ("a", a)];
        check_output("inverse_dynamics_derivatives", dtau_dq, &inputs)?;
        check_output("inverse_dynamics_derivatives", dtau_dv, &inputs)
    }

    /// The recursion of the module docs, without checks.
    fn rnea_derivatives_unchecked(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        dq: &mut [f64],
        dv: &mut [f64],
    ) {
        let tree = &self.tree;
        // The base's terms as the four-state form computes them (each lane bitwise its state's).
        let (v0, a0, world) = base_terms(&tree.gravity, [&q[..NQ], &v[..NV], &a[..NV]]);
        let root = [v0, a0];
        rnea_derivatives_passes(tree, ws, &q[NQ..], &v[NV..], &a[NV..], &root, None, false);
        floating_rows(self, ws, &[v0, world], dq, dv);
    }

    /// (∂v̇/∂q, ∂v̇/∂v, ∂v̇/∂τ = H⁻¹) of v̇ = ABA(q, v, τ), each nv × nv row-major into
    /// `dqdd_dq`, `dqdd_dv` and `minv`: ∂v̇/∂x = −H⁻¹ ∂τ/∂x at v̇ (module docs).
    #[allow(clippy::too_many_arguments)]
    pub fn aba_derivatives_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        dqdd_dq: &mut [f64],
        dqdd_dv: &mut [f64],
        minv: &mut [f64],
    ) -> Result<()> {
        let nv = self.nv();
        check_room(dqdd_dq, nv * nv)?;
        check_room(dqdd_dv, nv * nv)?;
        check_room(minv, nv * nv)?;
        self.check_state(ws, q, &[("v", v), ("tau", tau)])?;
        // H⁻¹ by the articulated-body recursion (`minverse`); v̇ = H⁻¹(τ − b) with the bias
        // b = RNEA(q, v, 0) (cheaper than a separate articulated-body pass, H⁻¹ being needed
        // anyway), left in floating_b (step_derivatives reads it there).
        let mut acc = std::mem::take(&mut ws.floating_b);
        if acc.len() != nv {
            acc = nalgebra::DVector::zeros(nv);
        }
        if let Err(e) = self.minverse_unchecked(ws, q, minv) {
            ws.floating_b = acc;
            return Err(e);
        }
        let mut rhs = std::mem::take(&mut ws.floating_scratch);
        rhs.resize(3 * nv * nv, 0.0);
        let zeros = std::mem::take(&mut ws.zeros_nv);
        let b = &mut rhs[..nv];
        self.rnea_unchecked(ws, q, v, &zeros, &self.tree.gravity, b);
        ws.zeros_nv = zeros;
        for (x, t) in b.iter_mut().zip(tau) {
            *x = t - *x;
        }
        let a = acc.as_mut_slice();
        for (ai, row) in a.iter_mut().zip(minv[..nv * nv].chunks_exact(nv)) {
            *ai = row.iter().zip(&rhs[..nv]).map(|(m, x)| m * x).sum();
        }
        let inputs = [("q", q), ("v", v), ("tau", tau)];
        if let Err(e) = check_output("forward_dynamics", a, &inputs) {
            (ws.floating_b, ws.floating_scratch) = (acc, rhs);
            return Err(e);
        }
        self.rnea_derivatives_unchecked(ws, q, v, acc.as_slice(), dqdd_dq, dqdd_dv);
        ws.floating_b = acc;
        // The products −H⁻¹ ∂τ/∂x as dense products (row-major X = −H⁻¹D is Xᵀ = −DᵀH⁻¹ in
        // column-major views, H⁻¹ symmetric): for one state, the packed, register-blocked
        // matrix product takes fewer instructions than `minus_minv_products_of`.
        rhs[..nv * nv].copy_from_slice(&dqdd_dq[..nv * nv]);
        rhs[nv * nv..2 * nv * nv].copy_from_slice(&dqdd_dv[..nv * nv]);
        {
            use nalgebra::{DMatrixView, DMatrixViewMut};
            let m = DMatrixView::from_slice(&minv[..nv * nv], nv, nv);
            for (d, out) in [(0, &mut *dqdd_dq), (nv * nv, &mut *dqdd_dv)] {
                let dt = DMatrixView::from_slice(&rhs[d..d + nv * nv], nv, nv);
                let mut x = DMatrixViewMut::from_slice(&mut out[..nv * nv], nv, nv);
                x.gemm(-1.0, &dt, &m, 0.0);
            }
        }
        ws.floating_scratch = rhs;
        for m in [&*dqdd_dq, &*dqdd_dv, &*minv] {
            check_output("forward_dynamics_derivatives", m, &inputs)?;
        }
        Ok(())
    }

    /// The forward-dynamics partials [F_q | F_v | H⁻¹] (row-major nv × nv each) at
    /// (q, v, τ) in the workspace's buffer, taken out of it for the caller, who gives it
    /// back to `ws.floating_partials` when done (the acceleration is left in `floating_b`).
    pub(crate) fn take_aba_partials(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
    ) -> Result<Vec<f64>> {
        let nv = self.nv();
        let mut parts = std::mem::take(&mut ws.floating_partials);
        parts.resize(3 * nv * nv, 0.0);
        let (fq, rest) = parts.split_at_mut(nv * nv);
        let (fv, minv) = rest.split_at_mut(nv * nv);
        match self.aba_derivatives_into(ws, q, v, tau, fq, fv, minv) {
            Ok(()) => Ok(parts),
            Err(e) => {
                ws.floating_partials = parts;
                Err(e)
            }
        }
    }

    /// For each velocity coordinate the one whose body carries it (`usize::MAX` for none):
    /// the free joint's six in a chain, each root joint of the tree on the last of them.
    pub(crate) fn velocity_parents(&self) -> &[usize] {
        &self.velocity_parents
    }

    /// (∂τ/∂q, ∂τ/∂v), nv × nv each; see [`FloatingRobot::rnea_derivatives_into`].
    pub fn inverse_dynamics_derivatives(
        &self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
    ) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        let nv = self.nv();
        let (mut dq, mut dv) = (vec![0.0; nv * nv], vec![0.0; nv * nv]);
        self.rnea_derivatives_into(&mut self.workspace(), q, v, a, &mut dq, &mut dv)?;
        Ok((
            DMatrix::from_row_slice(nv, nv, &dq),
            DMatrix::from_row_slice(nv, nv, &dv),
        ))
    }

    /// (∂v̇/∂q, ∂v̇/∂v, H⁻¹), nv × nv each; see [`FloatingRobot::aba_derivatives_into`].
    pub fn forward_dynamics_derivatives(
        &self,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
    ) -> Result<(DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)> {
        let nv = self.nv();
        let mut m = [vec![0.0; nv * nv], vec![0.0; nv * nv], vec![0.0; nv * nv]];
        let [a, b, c] = &mut m;
        self.aba_derivatives_into(&mut self.workspace(), q, v, tau, a, b, c)?;
        let [a, b, c] = m.map(|x| DMatrix::from_row_slice(nv, nv, &x));
        Ok((a, b, c))
    }
}
