//! Scratch space of the kernels run on four states at once ([`F64x4`] lanes: every scalar
//! of the recursions holds the same quantity for four states). The kernels themselves are
//! those of [`crate::algorithms`], generic over the scalar; batched entry points
//! ([`crate::batch`]) feed them states four at a time and the one-state kernels take the
//! remainder, so results agree with the one-state kernels to rounding.

use crate::model::Robot;
use crate::scalar::{F64x4, LANES};
use crate::spatial::{ArticulatedInertiaT, ForceT, InertiaT, MotionT, PoseT};
use nalgebra::Vector3;

type Lanes<T> = Vec<T>;

/// Scratch space of the four-state kernels for one robot (the lane counterpart of
/// [`crate::Workspace`]); one per worker thread, reused.
pub(crate) struct LaneWorkspace {
    pub(crate) q: Lanes<F64x4>,
    pub(crate) qd: Lanes<F64x4>,
    pub(crate) qdd: Lanes<F64x4>,
    pub(crate) tau: Lanes<F64x4>,
    pub(crate) sin_q: Lanes<F64x4>,
    pub(crate) cos_q: Lanes<F64x4>,
    pub(crate) li_m_i: Lanes<PoseT<F64x4>>,
    pub(crate) o_m_i: Lanes<PoseT<F64x4>>,
    pub(crate) v: Lanes<MotionT<F64x4>>,
    pub(crate) a: Lanes<MotionT<F64x4>>,
    pub(crate) f: Lanes<ForceT<F64x4>>,
    pub(crate) c: Lanes<MotionT<F64x4>>,
    pub(crate) ic: Lanes<InertiaT<F64x4>>,
    pub(crate) ia: Lanes<ArticulatedInertiaT<F64x4>>,
    pub(crate) pa: Lanes<ForceT<F64x4>>,
    pub(crate) u: Lanes<ForceT<F64x4>>,
    pub(crate) d_inv: Lanes<F64x4>,
    pub(crate) uu: Lanes<F64x4>,
    /// H for the four states, n×n column-major per lane.
    pub(crate) h: Lanes<F64x4>,
    /// Subtree masses (model constants) and first moments (gravity torques).
    pub(crate) subtree_mass: Vec<f64>,
    pub(crate) subtree_moment: Lanes<Vector3<F64x4>>,
    /// The Jacobian of the four states, 6×n column-major per lane.
    pub(crate) jacobian: Lanes<F64x4>,
    /// The joint axes in the base frame (the regressor's).
    pub(crate) s_world: Lanes<MotionT<F64x4>>,
    /// The regressor of the four states, n×p row-major per lane (sized by its driver: p
    /// depends on the parameter layout).
    pub(crate) regressor: Lanes<F64x4>,
}

impl LaneWorkspace {
    /// Scratch space sized for `robot`.
    pub(crate) fn new(robot: &Robot) -> Self {
        let n = robot.n();
        let z = vec![F64x4::ZERO; n];
        LaneWorkspace {
            q: z.clone(),
            qd: z.clone(),
            qdd: z.clone(),
            tau: z.clone(),
            sin_q: z.clone(),
            cos_q: z.clone(),
            li_m_i: vec![PoseT::IDENTITY; n],
            o_m_i: vec![PoseT::IDENTITY; n],
            v: vec![MotionT::ZERO; n],
            a: vec![MotionT::ZERO; n],
            f: vec![ForceT::ZERO; n],
            c: vec![MotionT::ZERO; n],
            ic: vec![InertiaT::ZERO; n],
            ia: vec![ArticulatedInertiaT::default(); n],
            pa: vec![ForceT::ZERO; n],
            u: vec![ForceT::ZERO; n],
            d_inv: z.clone(),
            uu: z,
            h: vec![F64x4::ZERO; n * n],
            subtree_mass: vec![0.0; n],
            subtree_moment: vec![Vector3::from_element(F64x4::ZERO); n],
            jacobian: vec![F64x4::ZERO; 6 * n],
            s_world: vec![MotionT::ZERO; n],
            regressor: Vec::new(),
        }
    }
}

impl LaneWorkspace {
    /// Whether this scratch space was built for `robot`'s size.
    pub(crate) fn fits(&self, robot: &Robot) -> bool {
        self.q.len() == robot.n()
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

/// Writes an r×c matrix held in lanes column-major (entry (i, j) at i + r·j) as four
/// row-major r×c matrices, in one pass over the lanes.
#[inline]
pub(crate) fn store_transposed(m: &[F64x4], r: usize, c: usize, out: [&mut [f64]; LANES]) {
    let [o0, o1, o2, o3] = out;
    let (o0, o1, o2, o3) = (
        &mut o0[..r * c],
        &mut o1[..r * c],
        &mut o2[..r * c],
        &mut o3[..r * c],
    );
    for (j, column) in m[..r * c].chunks_exact(r).enumerate() {
        for (i, v) in column.iter().enumerate() {
            let at = i * c + j;
            (o0[at], o1[at], o2[at], o3[at]) = (v.0[0], v.0[1], v.0[2], v.0[3]);
        }
    }
}
