//! The RNEA, CRBA and ABA evaluated on four states at once (SIMD across states).
//!
//! Every scalar of the one-state kernels becomes an [`F64x4`](simd::F64x4) holding the
//! same quantity for four states; the robot's structure and parameters are shared, so
//! the recursions are the same code with no lane-dependent branches. Batched entry points
//! ([`crate::batch`]) feed states to these kernels four at a time and the one-state
//! kernels take the remainder; results agree with the one-state kernels to rounding.

pub(crate) mod aba;
pub(crate) mod crba;
pub(crate) mod rnea;
pub(crate) mod simd;
pub(crate) mod spatial;

use crate::model::Robot;
use simd::{F64x4, LANES};
use spatial::{Articulated4, Force4, Inertia4, Motion4, Pose4};

/// Scratch space of the four-state kernels for one robot (the lane counterpart of
/// [`crate::Workspace`]); build one per thread with [`LaneWorkspace::new`] and reuse it.
pub struct LaneWorkspace {
    pub(crate) q: Vec<F64x4>,
    pub(crate) qd: Vec<F64x4>,
    pub(crate) qdd: Vec<F64x4>,
    pub(crate) tau: Vec<F64x4>,
    pub(crate) li_m_i: Vec<Pose4>,
    pub(crate) o_m_i: Vec<Pose4>,
    pub(crate) v: Vec<Motion4>,
    pub(crate) a: Vec<Motion4>,
    pub(crate) f: Vec<Force4>,
    pub(crate) c: Vec<Motion4>,
    pub(crate) ic: Vec<Inertia4>,
    pub(crate) ia: Vec<Articulated4>,
    pub(crate) pa: Vec<Force4>,
    pub(crate) u: Vec<Force4>,
    pub(crate) d_inv: Vec<F64x4>,
    pub(crate) uu: Vec<F64x4>,
    /// H for the four states, n×n column-major per lane.
    pub(crate) h: Vec<F64x4>,
}

impl LaneWorkspace {
    /// Scratch space sized for `robot`.
    pub fn new(robot: &Robot) -> Self {
        let n = robot.n();
        let z = vec![F64x4::ZERO; n];
        LaneWorkspace {
            q: z.clone(),
            qd: z.clone(),
            qdd: z.clone(),
            tau: z.clone(),
            li_m_i: vec![Pose4::default(); n],
            o_m_i: vec![Pose4::default(); n],
            v: vec![Motion4::ZERO; n],
            a: vec![Motion4::ZERO; n],
            f: vec![Force4::default(); n],
            c: vec![Motion4::ZERO; n],
            ic: vec![Inertia4::ZERO; n],
            ia: vec![Articulated4::default(); n],
            pa: vec![Force4::default(); n],
            u: vec![Force4::default(); n],
            d_inv: z.clone(),
            uu: z,
            h: vec![F64x4::ZERO; n * n],
        }
    }
}

/// Loads joint values of four states (rows of n values) into lanes.
#[inline]
pub(crate) fn load(rows: [&[f64]; LANES], out: &mut [F64x4]) {
    let n = out.len();
    let [r0, r1, r2, r3] = rows;
    let (r0, r1, r2, r3) = (&r0[..n], &r1[..n], &r2[..n], &r3[..n]);
    for (i, o) in out.iter_mut().enumerate() {
        *o = F64x4([r0[i], r1[i], r2[i], r3[i]]);
    }
}

/// Writes lanes back as four rows.
#[inline]
pub(crate) fn store(values: &[F64x4], rows: [&mut [f64]; LANES]) {
    for (k, row) in rows.into_iter().enumerate() {
        for (x, v) in row.iter_mut().zip(values) {
            *x = v.0[k];
        }
    }
}

/// sin and cos of each lane.
#[inline(always)]
pub(crate) fn sin_cos(q: F64x4) -> (F64x4, F64x4) {
    use crate::spatial::{sin_cos_reduced, SIN_COS_REDUCED_MAX};
    let (mut s, mut c) = (F64x4::ZERO, F64x4::ZERO);
    let mut out_of_range = false;
    for k in 0..LANES {
        (s.0[k], c.0[k]) = sin_cos_reduced(q.0[k]);
        out_of_range |= !(q.0[k].abs() <= SIN_COS_REDUCED_MAX);
    }
    if out_of_range {
        for k in 0..LANES {
            (s.0[k], c.0[k]) = crate::spatial::sin_cos(q.0[k]);
        }
    }
    (s, c)
}

/// Fills the joint poses ⁱ⁻¹Mᵢ from `ws.q`.
#[inline(always)]
pub(crate) fn local_poses(robot: &Robot, ws: &mut LaneWorkspace) {
    for (i, joint) in robot.joints.iter().enumerate() {
        let (s, c) = sin_cos(ws.q[i]);
        ws.li_m_i[i] = spatial::local_pose(joint, ws.q[i], s, c);
    }
}
