//! Scratch space of the kernels run on four states at once ([`F64x4`] lanes: every scalar
//! of the recursions holds the same quantity for four states). The kernels themselves are
//! those of [`crate::algorithms`], generic over the scalar; batched entry points
//! ([`crate::batch`]) feed them states four at a time and the one-state kernels take the
//! remainder, so results agree with the one-state kernels to rounding.

use crate::model::Robot;
use crate::scalar::{F64x4, LANES};
use crate::spatial::{ArticulatedInertiaT, ForceT, InertiaT, MotionT, PoseT};
use nalgebra::{Matrix3, Vector3};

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
    /// Subtree masses (model constants), first moments (gravity torques, the centre of
    /// mass) and rotational inertias about the base origin (the centroidal map).
    pub(crate) subtree_mass: Vec<f64>,
    pub(crate) subtree_moment: Lanes<Vector3<F64x4>>,
    pub(crate) subtree_inertia: Lanes<Matrix3<F64x4>>,
    /// The Jacobian of the four states, 6×n column-major per lane.
    pub(crate) jacobian: Lanes<F64x4>,
    /// The joint axes in the base frame (the regressor's).
    pub(crate) s_world: Lanes<MotionT<F64x4>>,
    /// The regressor of the four states, n×p row-major per lane (sized by its driver: p
    /// depends on the parameter layout).
    pub(crate) regressor: Lanes<F64x4>,
    /// A floating robot's outputs of the four states (nv or nv × nv per lane, sized by
    /// its driver).
    pub(crate) floating: Lanes<F64x4>,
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
            subtree_inertia: vec![Matrix3::from_element(F64x4::ZERO); n],
            jacobian: vec![F64x4::ZERO; 6 * n],
            s_world: vec![MotionT::ZERO; n],
            regressor: Vec::new(),
            floating: Vec::new(),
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
    #[cfg(target_arch = "x86_64")]
    if crate::dispatch::cpu_path() >= crate::dispatch::CpuPath::Avx2Fma {
        // SAFETY: the CPU has AVX (cpu_path reports only supported paths).
        return unsafe { x86::load(rows, out) };
    }
    load_with(rows, out, transpose4);
}

/// Writes lanes back as four rows.
#[inline]
pub(crate) fn store(values: &[F64x4], rows: [&mut [f64]; LANES]) {
    #[cfg(target_arch = "x86_64")]
    if crate::dispatch::cpu_path() >= crate::dispatch::CpuPath::Avx2Fma {
        // SAFETY: as in `load`.
        return unsafe { x86::store(values, rows) };
    }
    store_with(values, rows, transpose4);
}

/// Writes an r×c matrix held in lanes column-major (entry (i, j) at i + r·j) as four
/// row-major r×c matrices.
#[inline]
pub(crate) fn store_transposed(m: &[F64x4], r: usize, c: usize, out: [&mut [f64]; LANES]) {
    #[cfg(target_arch = "x86_64")]
    if crate::dispatch::cpu_path() >= crate::dispatch::CpuPath::Avx2Fma {
        // SAFETY: as in `load`.
        return unsafe { x86::store_transposed(m, r, c, out) };
    }
    store_transposed_with(m, r, c, out, transpose4);
}

/// A 4×4 transpose: `t[s]` holds (a[s], b[s], c[s], d[s]). Four consecutive quantities of
/// four states become each state's four values (a store), or four states' rows of four
/// values become four lanes (a load).
#[inline(always)]
fn transpose4(a: [f64; 4], b: [f64; 4], c: [f64; 4], d: [f64; 4]) -> [F64x4; LANES] {
    [
        F64x4([a[0], b[0], c[0], d[0]]),
        F64x4([a[1], b[1], c[1], d[1]]),
        F64x4([a[2], b[2], c[2], d[2]]),
        F64x4([a[3], b[3], c[3], d[3]]),
    ]
}

/// Four consecutive values, as an array.
#[inline(always)]
fn four(x: &[f64]) -> [f64; LANES] {
    [x[0], x[1], x[2], x[3]]
}

/// The signature of [`transpose4`] and its AVX form.
trait Transpose: Fn([f64; LANES], [f64; LANES], [f64; LANES], [f64; LANES]) -> [F64x4; LANES] {}
impl<F: Fn([f64; LANES], [f64; LANES], [f64; LANES], [f64; LANES]) -> [F64x4; LANES]> Transpose
    for F
{
}

#[inline(always)]
fn load_with(rows: [&[f64]; LANES], out: &mut [F64x4], t: impl Transpose) {
    let n = out.len();
    let [r0, r1, r2, r3] = rows;
    let (r0, r1, r2, r3) = (&r0[..n], &r1[..n], &r2[..n], &r3[..n]);
    let whole = n - n % LANES;
    let blocks = out[..whole].chunks_exact_mut(LANES);
    let inputs = r0.chunks_exact(LANES).zip(r1.chunks_exact(LANES));
    let inputs = inputs.zip(r2.chunks_exact(LANES).zip(r3.chunks_exact(LANES)));
    for (o, ((a, b), (c, d))) in blocks.zip(inputs) {
        o.copy_from_slice(&t(four(a), four(b), four(c), four(d)));
    }
    for i in whole..n {
        out[i] = F64x4([r0[i], r1[i], r2[i], r3[i]]);
    }
}

#[inline(always)]
fn store_with(values: &[F64x4], rows: [&mut [f64]; LANES], t: impl Transpose) {
    let n = values.len();
    let [o0, o1, o2, o3] = rows;
    let (o0, o1, o2, o3) = (&mut o0[..n], &mut o1[..n], &mut o2[..n], &mut o3[..n]);
    let whole = n - n % LANES;
    let outs = o0.chunks_exact_mut(LANES).zip(o1.chunks_exact_mut(LANES));
    let outs = outs.zip(o2.chunks_exact_mut(LANES).zip(o3.chunks_exact_mut(LANES)));
    for (v, ((a, b), (c, d))) in values[..whole].chunks_exact(LANES).zip(outs) {
        let [b0, b1, b2, b3] = t(v[0].0, v[1].0, v[2].0, v[3].0);
        a.copy_from_slice(&b0.0);
        b.copy_from_slice(&b1.0);
        c.copy_from_slice(&b2.0);
        d.copy_from_slice(&b3.0);
    }
    for i in whole..n {
        let v = values[i].0;
        (o0[i], o1[i], o2[i], o3[i]) = (v[0], v[1], v[2], v[3]);
    }
}

#[inline(always)]
fn store_transposed_with(
    m: &[F64x4],
    r: usize,
    c: usize,
    out: [&mut [f64]; LANES],
    t: impl Transpose,
) {
    if r == 0 || c == 0 {
        return;
    }
    let [o0, o1, o2, o3] = out;
    let (o0, o1, o2, o3) = (
        &mut o0[..r * c],
        &mut o1[..r * c],
        &mut o2[..r * c],
        &mut o3[..r * c],
    );
    let m = &m[..r * c];
    let whole = c - c % LANES;
    // Columns j..j + 4 at a time: entries (i, j..j + 4) of the four columns become four
    // values of row i of each state's matrix.
    for j in (0..whole).step_by(LANES) {
        let cols = &m[r * j..r * (j + LANES)];
        let (c0, rest) = cols.split_at(r);
        let (c1, rest) = rest.split_at(r);
        let (c2, c3) = rest.split_at(r);
        let rows = o0.chunks_exact_mut(c).zip(o1.chunks_exact_mut(c));
        let rows = rows.zip(o2.chunks_exact_mut(c).zip(o3.chunks_exact_mut(c)));
        let entries = c0.iter().zip(c1).zip(c2.iter().zip(c3));
        for (((a, b), (x, y)), ((w0, w1), (w2, w3))) in entries.zip(rows) {
            let [b0, b1, b2, b3] = t(a.0, b.0, x.0, y.0);
            w0[j..j + LANES].copy_from_slice(&b0.0);
            w1[j..j + LANES].copy_from_slice(&b1.0);
            w2[j..j + LANES].copy_from_slice(&b2.0);
            w3[j..j + LANES].copy_from_slice(&b3.0);
        }
    }
    for j in whole..c {
        for (i, v) in m[r * j..r * (j + 1)].iter().enumerate() {
            let at = i * c + j;
            (o0[at], o1[at], o2[at], o3[at]) = (v.0[0], v.0[1], v.0[2], v.0[3]);
        }
    }
}

/// The loads and stores with the 4×4 transposes in AVX shuffles (two unpacks and two
/// lane permutes per pair of outputs), where the CPU has AVX2.
#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{load_with, store_transposed_with, store_with, F64x4, LANES};
    use std::arch::x86_64::*;

    #[inline]
    #[target_feature(enable = "avx")]
    fn transpose4(a: [f64; 4], b: [f64; 4], c: [f64; 4], d: [f64; 4]) -> [F64x4; LANES] {
        // SAFETY: the arrays are four f64 each, read and written unaligned.
        unsafe {
            let (a, b) = (_mm256_loadu_pd(a.as_ptr()), _mm256_loadu_pd(b.as_ptr()));
            let (c, d) = (_mm256_loadu_pd(c.as_ptr()), _mm256_loadu_pd(d.as_ptr()));
            // (a0 b0 a2 b2), (a1 b1 a3 b3), (c0 d0 c2 d2), (c1 d1 c3 d3)
            let (ab0, ab1) = (_mm256_unpacklo_pd(a, b), _mm256_unpackhi_pd(a, b));
            let (cd0, cd1) = (_mm256_unpacklo_pd(c, d), _mm256_unpackhi_pd(c, d));
            let mut t = [F64x4::ZERO; LANES];
            _mm256_store_pd(t[0].0.as_mut_ptr(), _mm256_permute2f128_pd(ab0, cd0, 0x20));
            _mm256_store_pd(t[1].0.as_mut_ptr(), _mm256_permute2f128_pd(ab1, cd1, 0x20));
            _mm256_store_pd(t[2].0.as_mut_ptr(), _mm256_permute2f128_pd(ab0, cd0, 0x31));
            _mm256_store_pd(t[3].0.as_mut_ptr(), _mm256_permute2f128_pd(ab1, cd1, 0x31));
            t
        }
    }

    #[target_feature(enable = "avx")]
    pub(super) fn load(rows: [&[f64]; LANES], out: &mut [F64x4]) {
        load_with(rows, out, |a, b, c, d| transpose4(a, b, c, d));
    }

    #[target_feature(enable = "avx")]
    pub(super) fn store(values: &[F64x4], rows: [&mut [f64]; LANES]) {
        store_with(values, rows, |a, b, c, d| transpose4(a, b, c, d));
    }

    #[target_feature(enable = "avx")]
    pub(super) fn store_transposed(m: &[F64x4], r: usize, c: usize, out: [&mut [f64]; LANES]) {
        store_transposed_with(m, r, c, out, |a, b, c, d| transpose4(a, b, c, d));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Four rows of `len` distinct values (state s, entry i: 1000·s + i).
    fn rows(len: usize) -> [Vec<f64>; LANES] {
        std::array::from_fn(|s| (0..len).map(|i| (1000 * s + i) as f64).collect())
    }

    /// The lanes of `rows(len)`: lane s of entry i is state s's entry i.
    fn lanes(len: usize) -> Vec<F64x4> {
        (0..len)
            .map(|i| F64x4(std::array::from_fn(|s| (1000 * s + i) as f64)))
            .collect()
    }

    #[test]
    fn loads_and_stores_move_each_states_values_between_rows_and_lanes() {
        for len in 0..=13 {
            let input = rows(len);
            let mut got = vec![F64x4::splat(-1.0); len];
            load([&input[0], &input[1], &input[2], &input[3]], &mut got);
            assert_eq!(got, lanes(len), "load, {len} values");
            let mut general = vec![F64x4::splat(-1.0); len];
            load_with(
                [&input[0], &input[1], &input[2], &input[3]],
                &mut general,
                transpose4,
            );
            assert_eq!(general, lanes(len), "load without AVX, {len} values");

            for with_avx in [true, false] {
                let mut out: [Vec<f64>; LANES] = std::array::from_fn(|_| vec![-1.0; len]);
                let [a, b, c, d] = &mut out;
                if with_avx {
                    store(&lanes(len), [a, b, c, d]);
                } else {
                    store_with(&lanes(len), [a, b, c, d], transpose4);
                }
                assert_eq!(out, rows(len), "store (AVX path: {with_avx}), {len} values");
            }
        }
    }

    #[test]
    fn a_column_major_matrix_in_lanes_is_stored_as_each_states_row_major_matrix() {
        for (r, c) in [
            (1, 1),
            (3, 4),
            (4, 3),
            (6, 9),
            (9, 9),
            (7, 13),
            (13, 7),
            (0, 5),
        ] {
            // Entry (i, j) of state s is 1000·s + 10·i + j, held at i + r·j.
            let m: Vec<F64x4> = (0..r * c)
                .map(|at| {
                    let (i, j) = (at % r, at / r);
                    F64x4(std::array::from_fn(|s| (1000 * s + 10 * i + j) as f64))
                })
                .collect();
            let want: [Vec<f64>; LANES] = std::array::from_fn(|s| {
                (0..r * c)
                    .map(|at| (1000 * s + 10 * (at / c) + at % c) as f64)
                    .collect()
            });
            for with_avx in [true, false] {
                let mut out: [Vec<f64>; LANES] = std::array::from_fn(|_| vec![-1.0; r * c]);
                let [a, b, cc, d] = &mut out;
                if with_avx {
                    store_transposed(&m, r, c, [a, b, cc, d]);
                } else {
                    store_transposed_with(&m, r, c, [a, b, cc, d], transpose4);
                }
                assert_eq!(out, want, "{r}×{c} (AVX path: {with_avx})");
            }
        }
    }
}
