//! The joint-torque regressor Y(q, q̇, q̈), with τ = Y·π for the inertial parameters π of
//! [`Robot::inertial_parameters`] (Atkeson, An & Hollerbach 1986; Khalil & Dombre 2002,
//! §12.3; the recursive form of Carpentier & Mansard 2018).
//!
//! The net spatial force on body j, fⱼ = Iⱼaⱼ + vⱼ ×* Iⱼvⱼ (joint frame j, gravity as the
//! base acceleration a₀ = −g), is linear in its ten parameters πⱼ: fⱼ = Aⱼ(vⱼ, aⱼ)·πⱼ with
//! the 6×10 body regressor
//!
//!   col m:   (0, a + ω × v)
//!   col m·cₖ: (eₖ × a + vₖω − ωₖv, −eₖ × α − |ω|²eₖ + ωₖω)
//!   col Iₖₗ: (Eₖₗα + ω × Eₖₗω, 0)          (Eₖₗ the symmetric unit tensor of entry kl)
//!
//! for vⱼ = (ω, v), aⱼ = (α, a). Joint i transmits the forces of all bodies of its subtree,
//! τᵢ = Sᵢᵀ Σⱼ ⁱXⱼ* fⱼ, so the block of row i for body j is (ʲXᵢSᵢ)ᵀAⱼ when i is j or one of
//! its ancestors and zero otherwise. The algorithm is one forward pass for vⱼ, aⱼ and the
//! base-frame poses and axes ⁰Mⱼ, ⁰Sᵢ, then, for every body, Aⱼ once and a 6-vector
//! product per ancestor with Sᵢ expressed in frame j (ʲSᵢ = ⁰Mⱼ⁻¹·⁰Sᵢ): O(n·depth), no
//! RNEA call per column. Aⱼ is kept as its non-zero 3×10 angular and 3×4 linear blocks,
//! so that a row block is 39 multiply-adds, and the body's own row, whose axis is a
//! coordinate axis for most joints, is a row of Aⱼ. In depth-first joint order Y is block
//! upper triangular: row i is zero outside the columns of the bodies of i's subtree
//! (joints i..subtree_end(i)); those zeros are filled, every other block written once.
//!
//! The recursion is written once, generic over the scalar: [`regressor_batch`] runs it
//! on four states at once, SIMD across states, and writes each state's block.
//!
//! Extras ([`ParameterLayout`]): the motor-inertia column of joint i holds q̈ᵢ in row i,
//! the viscous column q̇ᵢ, the Coulomb column sign(q̇ᵢ) (0 at rest), so that Y·π is the
//! torque of [`Robot::inverse_dynamics`] plus B·q̇ + Fc·sign(q̇).

use super::check_workspace;
use super::rnea::{local_poses_of, Root};
use crate::batch::{
    checked_batch, row as row_of, run_in_lanes, split_rows, three_rows, RowArrays, RowError,
};
use crate::dispatch::{dispatched, view};
use crate::error::{all_finite, check_output, check_vector, Error, Result};
use crate::lanes::{self, LaneWorkspace};
use crate::model::Axis;
use crate::model::{Joint, JointKind, ParameterLayout, Robot};
use crate::scalar::{F64x4, Real, LANES};
use crate::spatial::{lift, MotionT, PoseT};
use crate::workspace::Workspace;
use nalgebra::{DMatrix, Vector3};

/// The body regressor Aⱼ(v, a) of the module docs as a dense block of its structurally
/// non-zero entries: the angular rows feed the first-moment and inertia columns (1..10;
/// column 0, the mass, has no moment about the origin), the linear rows the mass and
/// first-moment columns (0..4).
pub(crate) struct BodyRegressor<T> {
    /// ang[r][c]: angular component r of column c (ang[r][0] = 0).
    ang: [[T; 10]; 3],
    /// lin[r][c]: linear component r of column c, c < 4.
    lin: [[T; 4]; 3],
}

impl<T: Real> BodyRegressor<T> {
    #[inline(always)]
    pub(crate) fn new(v: &MotionT<T>, a: &MotionT<T>) -> Self {
        let (wx, wy, wz) = (v.ang.x, v.ang.y, v.ang.z);
        let (vx, vy, vz) = (v.lin.x, v.lin.y, v.lin.z);
        let (ax, ay, az) = (a.ang.x, a.ang.y, a.ang.z);
        let (lx, ly, lz) = (a.lin.x, a.lin.y, a.lin.z);
        let ww = wx * wx + wy * wy + wz * wz;
        // Mass column: a + ω × v (linear part only).
        let m = [
            lx + wy * vz - wz * vy,
            ly + wz * vx - wx * vz,
            lz + wx * vy - wy * vx,
        ];
        // First-moment column k, angular part eₖ × a + vₖω − ωₖv, and linear part
        // ωₖω − eₖ × α − |ω|²eₖ.
        let (wxy, wxz, wyz) = (wx * wy, wx * wz, wy * wz);
        let z = T::ZERO;
        let ang = [
            [
                z,
                z,
                lz + wx * vy - vx * wy,
                -ly + wx * vz - vx * wz,
                ax,
                ay - wxz,
                -wyz,
                az + wxy,
                wy * wy - wz * wz,
                wyz,
            ],
            [
                z,
                -lz + wy * vx - vy * wx,
                z,
                lx + wy * vz - vy * wz,
                wxz,
                ax + wyz,
                ay,
                wz * wz - wx * wx,
                az - wxy,
                -wxz,
            ],
            [
                z,
                ly + wz * vx - vz * wx,
                -lx + wz * vy - vz * wy,
                z,
                -wxy,
                wx * wx - wy * wy,
                wxy,
                ax - wyz,
                ay + wxz,
                az,
            ],
        ];
        let lin = [
            [m[0], wx * wx - ww, wxy - az, wxz + ay],
            [m[1], wxy + az, wy * wy - ww, wyz - ax],
            [m[2], wxz - ay, wyz + ax, wz * wz - ww],
        ];
        BodyRegressor { ang, lin }
    }

    /// sᵀ·Aⱼ, the ten entries of a row block, for a spatial axis s = (sₐ, sₗ) in frame j.
    #[inline(always)]
    pub(crate) fn project(&self, s: &MotionT<T>, out: &mut [T]) {
        let (a, l) = (&self.ang, &self.lin);
        let (sa, sl) = (&s.ang, &s.lin);
        // Written entry by entry (a copy of a finished block would be a memcpy call).
        let out = &mut out[..10];
        for c in 0..4 {
            out[c] = sa.x * a[0][c]
                + sa.y * a[1][c]
                + sa.z * a[2][c]
                + (sl.x * l[0][c] + sl.y * l[1][c] + sl.z * l[2][c]);
        }
        for c in 4..10 {
            out[c] = sa.x * a[0][c] + sa.y * a[1][c] + sa.z * a[2][c];
        }
    }

    /// The block of the body's own joint, whose axis in frame j is the joint's: a row of
    /// the block for an axis-aligned one.
    #[inline(always)]
    fn project_own(&self, joint: &Joint, out: &mut [T]) {
        let out = &mut out[..10];
        let k = match joint.axis_kind {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
            Axis::General(_) => return self.project(&joint.subspace_times(T::ONE), out),
        };
        let row: &mut [T; 10] = out.try_into().expect("ten entries");
        match joint.kind {
            JointKind::Revolute => *row = self.ang[k],
            JointKind::Prismatic => {
                let l = &self.lin[k];
                let z = T::ZERO;
                *row = [l[0], l[1], l[2], l[3], z, z, z, z, z, z];
            }
        }
    }
}

/// The regressor of the module docs for any scalar (f64 for one state,
/// [`crate::scalar::F64x4`] for four): the local poses, the forward pass for vⱼ, aⱼ, ⁰Mⱼ
/// and ⁰Sᵢ, then every entry of `out` (n×p row-major), each once: the structural zeros of a
/// row (bodies outside the joint's subtree) by a fill, the blocks of its subtree from the
/// body regressors, the extra columns. The Coulomb columns, sign(q̇ᵢ), are left at zero for
/// [`write_coulomb_signs`] (a sign has no arithmetic form for a lane of states).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn regressor_of<T: Real>(
    robot: &Robot,
    [q, qd, qdd]: [&[T]; 3],
    sin_q: &mut [T],
    cos_q: &mut [T],
    li_m_i: &mut [PoseT<T>],
    o_m_i: &mut [PoseT<T>],
    [v, a, s_world]: [&mut [MotionT<T>]; 3],
    layout: ParameterLayout,
    out: &mut [T],
) {
    let root = Root::Fixed(&robot.gravity);
    regressor_from(
        robot,
        [q, qd, qdd],
        sin_q,
        cos_q,
        li_m_i,
        o_m_i,
        [v, a, s_world],
        root,
        layout,
        out,
        None,
    );
}

/// [`regressor_of`] with the root joints mounted on `root` (a floating base's moving root
/// body, of velocity v₀ and acceleration a₀ with −g in it, in its frame); ⁰Mⱼ and ⁰Sᵢ are
/// then in the root body's frame. With `root_rows` (6 × p row-major) it also fills the six
/// rows of the wrench the bodies put on the root body, along its unit twists Sₖ (linear
/// first): body j's block is (ʲX₀Sₖ)ᵀAⱼ, from the same body regressor Aⱼ.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn regressor_from<T: Real>(
    robot: &Robot,
    [q, qd, qdd]: [&[T]; 3],
    sin_q: &mut [T],
    cos_q: &mut [T],
    li_m_i: &mut [PoseT<T>],
    o_m_i: &mut [PoseT<T>],
    [v, a, s_world]: [&mut [MotionT<T>]; 3],
    root: Root<'_, T>,
    layout: ParameterLayout,
    out: &mut [T],
    mut root_rows: Option<&mut [T]>,
) {
    let n = robot.n();
    let p = layout.count(n);
    local_poses_of(robot, q, sin_q, cos_q, li_m_i);
    let (qd, qdd) = (&qd[..n], &qdd[..n]);
    let a0 = match root {
        Root::Fixed(gravity) => MotionT::new(Vector3::zeros(), lift(&-gravity)),
        Root::Moving(_, a0) => *a0,
    };
    for (i, joint) in robot.joints.iter().enumerate() {
        let li = li_m_i[i];
        let shape = joint.rotation;
        let (vi, ai, oi) = match joint.parent {
            Some(par) => {
                let vi = li.inv_act_motion_shaped(shape, &v[par]) + joint.subspace_times(qd[i]);
                let ai = li.inv_act_motion_shaped(shape, &a[par])
                    + joint.subspace_times(qdd[i])
                    + joint.cross_s(&vi, qd[i]);
                (vi, ai, o_m_i[par].mul_shaped(&li, shape))
            }
            None => match root {
                Root::Fixed(_) => (
                    joint.subspace_times(qd[i]),
                    li.inv_act_motion_shaped(shape, &a0) + joint.subspace_times(qdd[i]),
                    li,
                ),
                Root::Moving(v0, _) => {
                    let vi = li.inv_act_motion_shaped(shape, v0) + joint.subspace_times(qd[i]);
                    let ai = li.inv_act_motion_shaped(shape, &a0)
                        + joint.subspace_times(qdd[i])
                        + joint.cross_s(&vi, qd[i]);
                    (vi, ai, li)
                }
            },
        };
        v[i] = vi;
        a[i] = ai;
        o_m_i[i] = oi;
        s_world[i] = joint.subspace_in(&oi);
    }
    let out = &mut out[..n * p];
    for i in 0..n {
        let row = &mut out[i * p..(i + 1) * p];
        row[..10 * i].fill(T::ZERO);
        row[10 * robot.subtree_end[i]..].fill(T::ZERO);
        if let Some(k) = layout.motor_index(n, i) {
            row[k] = qdd[i];
        }
        if let Some((kv, _)) = layout.friction_indices(n, i) {
            row[kv] = qd[i];
        }
    }
    for (j, joint) in robot.joints.iter().enumerate() {
        let body = BodyRegressor::new(&v[j], &a[j]);
        let col = 10 * j;
        body.project_own(joint, &mut out[j * p + col..]);
        let oj = &o_m_i[j];
        for run in robot.ancestor_runs(j) {
            for i in run {
                let s = oj.inv_act_motion(&s_world[i]);
                body.project(&s, &mut out[i * p + col..]);
            }
        }
        if let Some(rows) = root_rows.as_deref_mut() {
            for k in 0..6 {
                let mut unit = [T::ZERO; 6];
                unit[k] = T::ONE;
                let twist = MotionT::new(
                    Vector3::new(unit[3], unit[4], unit[5]),
                    Vector3::new(unit[0], unit[1], unit[2]),
                );
                body.project(&oj.inv_act_motion(&twist), &mut rows[k * p + col..]);
            }
        }
    }
}

/// The Coulomb columns of one state's regressor (n×p row-major): sign(q̇ᵢ), 0 at rest.
#[inline]
pub(crate) fn write_coulomb_signs(
    robot: &Robot,
    qd: &[f64],
    layout: ParameterLayout,
    out: &mut [f64],
) {
    let n = robot.n();
    let p = layout.count(n);
    for (i, &x) in qd[..n].iter().enumerate() {
        if let Some((_, kc)) = layout.friction_indices(n, i) {
            out[i * p + kc] = if x > 0.0 {
                1.0
            } else if x < 0.0 {
                -1.0
            } else {
                0.0
            };
        }
    }
}

dispatched! {
    /// [`regressor_of`] on one state, into `out`.
    fn regressor_passes(
        robot: &Robot,
        ws: &mut Workspace,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        layout: ParameterLayout,
        out: &mut [f64],
    ) {
        let Workspace { sin_q, cos_q, li_m_i, o_m_i, v, a, s_world, .. } = ws;
        view!(q, qd, qdd, sin_q, cos_q, li_m_i, o_m_i, v, a, s_world, out);
        regressor_of(robot, [q, qd, qdd], sin_q, cos_q, li_m_i, o_m_i, [v, a, s_world], layout, out);
    }
}

dispatched! {
    /// [`regressor_of`] on four states at once: reads `lw.q`, `lw.qd`, `lw.qdd`, fills
    /// `lw.regressor` (n×p row-major, sized by the caller).
    pub(crate) fn regressor_lanes(robot: &Robot, lw: &mut LaneWorkspace, layout: ParameterLayout) {
        let LaneWorkspace { q, qd, qdd, sin_q, cos_q, li_m_i, o_m_i, v, a, s_world, regressor, .. } = lw;
        view!(q, qd, qdd, sin_q, cos_q, li_m_i, o_m_i, v, a, s_world, regressor);
        regressor_of(robot, [q, qd, qdd], sin_q, cos_q, li_m_i, o_m_i, [v, a, s_world], layout, regressor);
    }
}

/// Fills `out` (n×p row-major, p = `layout.count(n)`) with the regressor Y(q, q̇, q̈) of the
/// module docs, so that τ = Y·π with π = [`Robot::inertial_parameters`]`(layout)`.
/// Allocates nothing.
///
/// ```
/// use robodyn::{models, ParameterLayout, Workspace, algorithms::regressor::regressor_into};
/// let puma = models::puma560();
/// // The Puma's drives have rotor inertia: their G²Jm are parameters too.
/// let layout = ParameterLayout { motor_inertia: true, friction: false };
/// let n = puma.n();
/// let p = layout.count(n);
/// let (q, qd, qdd) = ([0.1, -0.4, 0.3, 0.2, 0.5, -0.1], [0.3; 6], [-0.2; 6]);
/// let mut ws = Workspace::new(&puma);
/// let mut y = vec![0.0; n * p];
/// regressor_into(&puma, &mut ws, &q, &qd, &qdd, layout, &mut y).unwrap();
/// // Y·π is the inverse dynamics.
/// let pi = puma.inertial_parameters(layout).unwrap();
/// let tau = puma.inverse_dynamics(&q, &qd, &qdd, None).unwrap();
/// for i in 0..n {
///     let yi: f64 = (0..p).map(|k| y[i * p + k] * pi[k]).sum();
///     assert!((yi - tau[i]).abs() < 1e-9 * (1.0 + tau[i].abs()));
/// }
/// ```
pub fn regressor_into(
    robot: &Robot,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    layout: ParameterLayout,
    out: &mut [f64],
) -> Result<()> {
    regressor_row(robot, ws, q, qd, qdd, layout, out)?;
    if all_finite(out) {
        return Ok(());
    }
    check_output("regressor", out, &[("q", q), ("qd", qd), ("qdd", qdd)])
}

/// [`regressor_into`] without the check of the output (the batch checks it once).
#[inline]
fn regressor_row(
    robot: &Robot,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    layout: ParameterLayout,
    out: &mut [f64],
) -> Result<()> {
    check_workspace(robot, ws)?;
    let n = robot.n();
    check_vector("q", q, n)?;
    check_vector("qd", qd, n)?;
    check_vector("qdd", qdd, n)?;
    let p = layout.count(n);
    if out.len() != n * p {
        return Err(out_shape_error(n, p, out.len()));
    }
    regressor_passes(robot, ws, q, qd, qdd, layout, out);
    write_coulomb_signs(robot, qd, layout, out);
    Ok(())
}

/// The regressors of the rows of the row-major arrays `q`, `qd`, `qdd` (rows of n) into
/// `out` (as many n×p blocks), four states per kernel call and in parallel; a non-finite
/// output row is an overflow error. An error names the failing row, counted from 0 in these
/// arrays. The batch loop of [`regressor_batch`], and of the Python bindings on stretches
/// of a batch.
pub fn regressor_rows(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    layout: ParameterLayout,
    out: &mut [f64],
) -> std::result::Result<(), RowError> {
    if robot.coupled().is_some() {
        return Err((0, crate::model::mimic::unsupported()));
    }
    let n = robot.n();
    let p = layout.count(n);
    let inputs = [("q", q), ("qd", qd), ("qdd", qdd)];
    let arrays = RowArrays::new("regressor", &inputs, n);
    let rows = arrays.rows(out, n * p)?;
    let clean = all_finite(q) && all_finite(qd) && all_finite(qdd);
    run_in_lanes(
        robot,
        &arrays,
        rows,
        n * p,
        out,
        &|ws, k, o| {
            let (q, qd, qdd) = (row_of(q, n, k), row_of(qd, n, k), row_of(qdd, n, k));
            regressor_row(robot, ws, q, qd, qdd, layout, o)
        },
        &|lw, _, k, o| {
            let inputs = three_rows([("q", q), ("qd", qd), ("qdd", qdd)], n, k, !clean)?;
            regressor4(robot, lw, inputs, layout, o);
            Ok(())
        },
    )
}

/// The regressors of four states (rows of `q`, `qd`, `qdd`, already checked) into `out`
/// (four n×p blocks), SIMD across the states.
fn regressor4(
    robot: &Robot,
    lw: &mut LaneWorkspace,
    [q, qd, qdd]: [[&[f64]; LANES]; 3],
    layout: ParameterLayout,
    out: &mut [f64],
) {
    let n = robot.n();
    let per = n * layout.count(n);
    lanes::load(q, &mut lw.q);
    lanes::load(qd, &mut lw.qd);
    lanes::load(qdd, &mut lw.qdd);
    lw.regressor.resize(per, F64x4::ZERO);
    regressor_lanes(robot, lw, layout);
    for (j, o) in split_rows(out, per).into_iter().enumerate() {
        for (x, v) in o.iter_mut().zip(&lw.regressor) {
            *x = v.0[j];
        }
        write_coulomb_signs(robot, qd[j], layout, o);
    }
}

#[cold]
#[inline(never)]
fn out_shape_error(n: usize, p: usize, got: usize) -> Error {
    Error::shape(
        "out",
        format!("room for the {n}×{p} regressor ({} values)", n * p),
        format!("{got} values"),
    )
}

/// The regressors of the N states in the rows of the row-major N×n arrays `q`, `qd`, `qdd`,
/// into `out` (N×n×p, row-major: state k's regressor is the n×p block k), on the worker
/// threads of [`crate::threads`].
///
/// ```
/// use robodyn::{models, ParameterLayout, algorithms::regressor::regressor_batch};
/// let arm = models::two_link(1.0, 1.0, 1.0, 1.0, [0.0, 0.0]).unwrap();
/// let layout = ParameterLayout { motor_inertia: false, friction: true };
/// let p = layout.count(2);
/// let q = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5];
/// let mut y = vec![0.0; 3 * 2 * p];
/// regressor_batch(&arm, &q, &[0.5; 6], &[0.0; 6], layout, &mut y).unwrap();
/// let one = arm.regressor(&q[4..6], &[0.5; 2], &[0.0; 2], layout).unwrap();
/// assert_eq!(y[2 * 2 * p + p + 3], one[(1, 3)]);
/// ```
pub fn regressor_batch(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    layout: ParameterLayout,
    out: &mut [f64],
) -> Result<()> {
    if robot.coupled().is_some() {
        return Err(crate::model::mimic::unsupported());
    }
    let n = robot.n();
    checked_batch(
        robot,
        &[("q", q), ("qd", qd), ("qdd", qdd)],
        ("out", out, n * layout.count(n)),
        |out| regressor_rows(robot, q, qd, qdd, layout, out),
    )
}

impl Robot {
    /// The joint-torque regressor Y(q, q̇, q̈) (n × p, p = `layout.count(n)`): the torque of
    /// [`Robot::inverse_dynamics`] (plus friction B·q̇ + Fc·sign q̇ with `layout.friction`)
    /// is Y·π for π = [`Robot::inertial_parameters`]`(layout)`. See the module docs.
    pub fn regressor(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        layout: ParameterLayout,
    ) -> Result<DMatrix<f64>> {
        let n = self.n();
        let p = layout.count(n);
        let mut ws = Workspace::new(self);
        let mut rows = vec![0.0; n * p];
        regressor_into(self, &mut ws, q, qd, qdd, layout, &mut rows)?;
        Ok(DMatrix::from_row_slice(n, p, &rows))
    }
}
