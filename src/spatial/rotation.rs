//! Rotations whose shape the model knows, so that the spatial transforms of a joint's local
//! pose read only the entries that are not structurally 0 or 1.
//!
//! A joint's local pose is ⁱ⁻¹Mᵢ(q) = placement · exp(Sᵢqᵢ). When the placement has no
//! rotation (URDF `rpy="0 0 0"`, the common case: every joint of the Talos arm, four of the
//! UR5's six) and the joint turns about a coordinate axis, ⁱ⁻¹Rᵢ is a plane rotation: its
//! axis row and column are those of the identity. Moving a force, a motion or an inertia
//! across such a joint then costs a 2×2 rotation where a general rotation costs a 3×3
//! product: R·f is 4 multiplies instead of 9, R·I·Rᵀ about 20 instead of 75. A prismatic
//! joint with such a placement has no rotation at all.
//!
//! The other common placement is a quarter turn: URDF `rpy="±π/2 0 0"` on every joint of
//! the Franka Panda but the first, a DH twist α = ±π/2. Such a placement is a signed
//! permutation P that exchanges the joint axis K with another axis L, and ⁱ⁻¹Rᵢ = P·Rot_K(q)
//! has five nonzero entries: the 2×2 plane block, moved to other rows, and ±1 at (L, K).
//! Its products cost what a plane rotation's do, the moved rows and the sign included. Only
//! joints about z have these shapes (the URDF and DH habit): each shape is one more arm in
//! every transform's dispatch, and more arms slowed the four-state kernels.
//!
//! [`RotationShape`] records which case a joint is in (decided once, when the robot is
//! built, from exact zeros and ones of the placement, so that the shaped transforms give the
//! same numbers as the general ones); [`Rotation`] is the set of products the spatial
//! transforms need, implemented by [`Full`] (any rotation), [`Plane`] (about one coordinate
//! axis), [`Swapped`] (about one axis after a quarter turn) and [`Unit`] (none). The
//! quarter turns are exact because a placement's angles within a few ulps of a multiple of
//! π/2 are read as that multiple ([`crate::spatial::quarter_turn_sin_cos`]).

use super::ops::{mm, mtv, mul_add, mv, sym};
use super::{mmt, sym_sandwich};
use crate::scalar::Real;
use nalgebra::{Matrix3, Vector3};

/// What is known of a local rotation ⁱ⁻¹Rᵢ before q is: any rotation, none, or a rotation
/// about the x, y or z axis of the joint frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum RotationShape {
    /// Any rotation (a rotated placement, or a joint axis off the coordinate axes).
    #[default]
    General,
    /// No rotation (a prismatic joint with an unrotated placement).
    Identity,
    /// A rotation about x: rows and columns y, z only.
    AboutX,
    /// A rotation about y: rows and columns z, x only.
    AboutY,
    /// A rotation about z: rows and columns x, y only.
    AboutZ,
    /// A rotation about x after a placement rotated about x (by any angle): the products
    /// of [`RotationShape::AboutX`], the local pose built from the placement.
    AboutXRotated,
    /// A rotation about y after a placement rotated about y (the UR5's shoulder-lift and
    /// first wrist joints, URDF `rpy="0 π/2 0"` with axis y).
    AboutYRotated,
    /// A rotation about z after a placement rotated about z.
    AboutZRotated,
    /// A rotation about z after a quarter turn taking z to ±x.
    ZAlongX,
    /// A rotation about z after a quarter turn taking z to ±y (URDF `rpy="±π/2 0 0"`, the
    /// Franka Panda's joints 2 to 7; a modified-DH twist α = ±π/2).
    ZAlongY,
}

/// The products of a rotation R that the spatial transforms are made of.
pub trait Rotation<T: Real>: Copy {
    /// R·v.
    fn mv(self, v: &Vector3<T>) -> Vector3<T>;
    /// Rᵀ·v.
    fn mtv(self, v: &Vector3<T>) -> Vector3<T>;
    /// R·M·Rᵀ for any M.
    fn sandwich(self, m: &Matrix3<T>) -> Matrix3<T>;
    /// R·S·Rᵀ for a symmetric S (its upper triangle is read; the result is symmetric). By
    /// default the full sandwich of S mirrored, its upper triangle kept.
    #[inline(always)]
    fn sym_sandwich(self, s: &Matrix3<T>) -> Matrix3<T> {
        let y = self.sandwich(&sym(s.m11, s.m12, s.m13, s.m22, s.m23, s.m33));
        sym(y.m11, y.m12, y.m13, y.m22, y.m23, y.m33)
    }
    /// P·R.
    fn right_of(self, p: &Matrix3<T>) -> Matrix3<T>;
}

/// Any rotation: every entry is read.
#[derive(Clone, Copy)]
pub struct Full<'a, T>(pub &'a Matrix3<T>);

/// The identity: nothing is read.
#[derive(Clone, Copy)]
pub struct Unit;

/// A rotation in the plane of the axes `I` and `J` (the third axis fixed): only the entries
/// (I, I), (I, J), (J, I), (J, J) are read.
#[derive(Clone, Copy)]
pub struct Plane<'a, T, const I: usize, const J: usize>(pub &'a Matrix3<T>);

impl<T: Real> Rotation<T> for Full<'_, T> {
    #[inline(always)]
    fn mv(self, v: &Vector3<T>) -> Vector3<T> {
        mv(self.0, v)
    }
    #[inline(always)]
    fn mtv(self, v: &Vector3<T>) -> Vector3<T> {
        mtv(self.0, v)
    }
    #[inline(always)]
    fn sandwich(self, m: &Matrix3<T>) -> Matrix3<T> {
        mmt(&mm(self.0, m), self.0)
    }
    #[inline(always)]
    fn sym_sandwich(self, s: &Matrix3<T>) -> Matrix3<T> {
        sym_sandwich(self.0, s)
    }
    #[inline(always)]
    fn right_of(self, p: &Matrix3<T>) -> Matrix3<T> {
        mm(p, self.0)
    }
}

impl<T: Real> Rotation<T> for Unit {
    #[inline(always)]
    fn mv(self, v: &Vector3<T>) -> Vector3<T> {
        *v
    }
    #[inline(always)]
    fn mtv(self, v: &Vector3<T>) -> Vector3<T> {
        *v
    }
    #[inline(always)]
    fn sandwich(self, m: &Matrix3<T>) -> Matrix3<T> {
        *m
    }
    #[inline(always)]
    fn sym_sandwich(self, s: &Matrix3<T>) -> Matrix3<T> {
        sym(s.m11, s.m12, s.m13, s.m22, s.m23, s.m33)
    }
    #[inline(always)]
    fn right_of(self, p: &Matrix3<T>) -> Matrix3<T> {
        *p
    }
}

impl<T: Real, const I: usize, const J: usize> Plane<'_, T, I, J> {
    /// The 2×2 block (R_II, R_IJ, R_JI, R_JJ).
    #[inline(always)]
    fn block(&self) -> Block<T> {
        let r = self.0;
        Block(r[(I, I)], r[(I, J)], r[(J, I)], r[(J, J)])
    }
}

/// A 2×2 matrix (a, b; c, d).
#[derive(Clone, Copy)]
struct Block<T>(T, T, T, T);

impl<T: Real> Block<T> {
    /// The block times (x, y): (a·x + b·y, c·x + d·y).
    #[inline(always)]
    fn times(self, x: T, y: T) -> (T, T) {
        (
            mul_add(self.1, y, self.0 * x),
            mul_add(self.3, y, self.2 * x),
        )
    }

    #[inline(always)]
    fn transpose(self) -> Block<T> {
        Block(self.0, self.2, self.1, self.3)
    }
}

impl<T: Real, const I: usize, const J: usize> Rotation<T> for Plane<'_, T, I, J> {
    #[inline(always)]
    fn mv(self, v: &Vector3<T>) -> Vector3<T> {
        let mut o = *v;
        (o[I], o[J]) = self.block().times(v[I], v[J]);
        o
    }
    #[inline(always)]
    fn mtv(self, v: &Vector3<T>) -> Vector3<T> {
        let mut o = *v;
        (o[I], o[J]) = self.block().transpose().times(v[I], v[J]);
        o
    }
    #[inline(always)]
    fn sandwich(self, m: &Matrix3<T>) -> Matrix3<T> {
        let b = self.block();
        // X = R·M: rows I and J mixed; then X·Rᵀ: columns I and J mixed by the same block.
        let mut x = *m;
        for c in 0..3 {
            (x[(I, c)], x[(J, c)]) = b.times(m[(I, c)], m[(J, c)]);
        }
        let mut y = x;
        for r in 0..3 {
            (y[(r, I)], y[(r, J)]) = b.times(x[(r, I)], x[(r, J)]);
        }
        y
    }
    #[inline(always)]
    fn right_of(self, p: &Matrix3<T>) -> Matrix3<T> {
        // P·R: columns I and J mixed by Rᵀ's block.
        let bt = self.block().transpose();
        let mut o = *p;
        for r in 0..3 {
            (o[(r, I)], o[(r, J)]) = bt.times(p[(r, I)], p[(r, J)]);
        }
        o
    }
}

/// P·Rot_K(q) for a signed permutation P that exchanges rows K and L (L ≠ K) and keeps the
/// third: the plane block of Rot_K, in columns `I` and `J` (the axes after K, cyclically)
/// and rows `moved(I)`, `moved(J)`, and the entry ±1 at (L, K). Only those five entries are
/// read.
#[derive(Clone, Copy)]
pub struct Swapped<'a, T, const I: usize, const J: usize, const K: usize, const L: usize>(
    pub &'a Matrix3<T>,
);

impl<T: Real, const I: usize, const J: usize, const K: usize, const L: usize>
    Swapped<'_, T, I, J, K, L>
{
    /// The row that P moves row x of Rot_K to (a constant once the shape is known).
    #[inline(always)]
    const fn moved(x: usize) -> usize {
        if x == K {
            L
        } else if x == L {
            K
        } else {
            x
        }
    }

    /// The plane block as it stands in R: rows moved(I), moved(J) of columns I, J.
    #[inline(always)]
    fn block(&self) -> Block<T> {
        let (r, a, b) = (self.0, Self::moved(I), Self::moved(J));
        Block(r[(a, I)], r[(a, J)], r[(b, I)], r[(b, J)])
    }

    /// R_LK = ±1: the joint axis, as the parent's axis L.
    #[inline(always)]
    fn axis(&self) -> T {
        self.0[(L, K)]
    }
}

impl<T: Real, const I: usize, const J: usize, const K: usize, const L: usize> Rotation<T>
    for Swapped<'_, T, I, J, K, L>
{
    #[inline(always)]
    fn mv(self, v: &Vector3<T>) -> Vector3<T> {
        let mut o = *v;
        (o[Self::moved(I)], o[Self::moved(J)]) = self.block().times(v[I], v[J]);
        o[L] = self.axis() * v[K];
        o
    }
    #[inline(always)]
    fn mtv(self, v: &Vector3<T>) -> Vector3<T> {
        let mut o = *v;
        (o[I], o[J]) = self
            .block()
            .transpose()
            .times(v[Self::moved(I)], v[Self::moved(J)]);
        o[K] = self.axis() * v[L];
        o
    }
    #[inline(always)]
    fn sandwich(self, m: &Matrix3<T>) -> Matrix3<T> {
        let (b, e) = (self.block(), self.axis());
        let (a, bb) = (Self::moved(I), Self::moved(J));
        // X = R·M: rows I and J mixed into rows moved(I), moved(J), row K to row L; then
        // X·Rᵀ: the same for the columns.
        let mut x = *m;
        for c in 0..3 {
            (x[(a, c)], x[(bb, c)]) = b.times(m[(I, c)], m[(J, c)]);
            x[(L, c)] = e * m[(K, c)];
        }
        let mut y = x;
        for r in 0..3 {
            (y[(r, a)], y[(r, bb)]) = b.times(x[(r, I)], x[(r, J)]);
            y[(r, L)] = e * x[(r, K)];
        }
        y
    }
    #[inline(always)]
    fn right_of(self, p: &Matrix3<T>) -> Matrix3<T> {
        // (P·R) column I = P_{:,moved(I)} R_{moved(I),I} + P_{:,moved(J)} R_{moved(J),I}, and
        // likewise column J; column K = P_{:,L} R_{L,K}.
        let (bt, e) = (self.block().transpose(), self.axis());
        let mut o = *p;
        for r in 0..3 {
            (o[(r, I)], o[(r, J)]) = bt.times(p[(r, Self::moved(I))], p[(r, Self::moved(J))]);
            o[(r, K)] = e * p[(r, L)];
        }
        o
    }
}

/// Runs `$body` with `$r` bound to the [`Rotation`] of `$rot` that `$shape` allows.
macro_rules! by_shape {
    ($shape:expr, $rot:expr, |$r:ident| $body:expr) => {
        match $shape {
            $crate::spatial::RotationShape::General => {
                let $r = $crate::spatial::rotation::Full($rot);
                $body
            }
            $crate::spatial::RotationShape::Identity => {
                let $r = $crate::spatial::rotation::Unit;
                $body
            }
            $crate::spatial::RotationShape::AboutX
            | $crate::spatial::RotationShape::AboutXRotated => {
                let $r = $crate::spatial::rotation::Plane::<_, 1, 2>($rot);
                $body
            }
            $crate::spatial::RotationShape::AboutY
            | $crate::spatial::RotationShape::AboutYRotated => {
                let $r = $crate::spatial::rotation::Plane::<_, 2, 0>($rot);
                $body
            }
            $crate::spatial::RotationShape::AboutZ
            | $crate::spatial::RotationShape::AboutZRotated => {
                let $r = $crate::spatial::rotation::Plane::<_, 0, 1>($rot);
                $body
            }
            $crate::spatial::RotationShape::ZAlongX => {
                let $r = $crate::spatial::rotation::Swapped::<_, 0, 1, 2, 0>($rot);
                $body
            }
            $crate::spatial::RotationShape::ZAlongY => {
                let $r = $crate::spatial::rotation::Swapped::<_, 0, 1, 2, 1>($rot);
                $body
            }
        }
    };
}
pub(crate) use by_shape;

impl RotationShape {
    /// The shape of placement · exp(S q) for a joint of `kind` turning about the coordinate
    /// axis `axis` (0, 1, 2 for x, y, z; `None` for another axis): a plane rotation or none
    /// when the placement's rotation is exactly the identity, a plane rotation built from the
    /// placement when that is exactly a rotation about the joint axis, a swapped plane rotation when
    /// it is exactly a signed permutation exchanging the joint axis with another, else
    /// general.
    pub(crate) fn of_joint(placement: &Matrix3<f64>, revolute: bool, axis: Option<usize>) -> Self {
        use RotationShape::*;
        if *placement == Matrix3::identity() {
            return match (revolute, axis) {
                (false, _) => Identity,
                (true, Some(0)) => AboutX,
                (true, Some(1)) => AboutY,
                (true, Some(2)) => AboutZ,
                (true, _) => General,
            };
        }
        let Some(k) = axis.filter(|_| revolute) else {
            return General;
        };
        // A placement rotated about the joint axis: row and column k are those of 1.
        let e = Matrix3::<f64>::identity();
        if placement.row(k) == e.row(k) && placement.column(k) == e.column(k) {
            return [AboutXRotated, AboutYRotated, AboutZRotated][k];
        }
        // Column c of the placement must be ±e of row c with K and L exchanged.
        let exchanges = |l: usize| {
            let moved = |c: usize| {
                if c == k {
                    l
                } else if c == l {
                    k
                } else {
                    c
                }
            };
            (0..3).all(|c| {
                (0..3).all(|r| match r == moved(c) {
                    true => placement[(r, c)].abs() == 1.0,
                    false => placement[(r, c)] == 0.0,
                })
            })
        };
        match (k, (0..3).find(|&l| l != k && exchanges(l))) {
            (2, Some(0)) => ZAlongX,
            (2, Some(1)) => ZAlongY,
            _ => General,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::axis_angle;
    use crate::spatial::Vec3;

    fn check<R: Rotation<f64>>(r: R, full: &Matrix3<f64>) {
        let v = Vec3::new(0.3, -1.2, 0.7);
        let m = Matrix3::new(0.1, 0.2, -0.3, 0.4, -0.5, 0.6, 0.7, 0.8, -0.9);
        let s = m + m.transpose();
        let close =
            |a: &Matrix3<f64>, b: &Matrix3<f64>| assert!((a - b).amax() < 1e-14, "{a} vs {b}");
        assert!((r.mv(&v) - full * v).amax() < 1e-14);
        assert!((r.mtv(&v) - full.transpose() * v).amax() < 1e-14);
        close(&r.sandwich(&m), &(full * m * full.transpose()));
        close(&r.sym_sandwich(&s), &(full * s * full.transpose()));
        close(&r.right_of(&m), &(m * full));
    }

    #[test]
    #[allow(clippy::approx_constant)] // 1.5708: a quarter turn as some URDFs write it
    fn the_shaped_products_equal_the_full_ones() {
        for (axis, k) in [(Vec3::x(), 0), (Vec3::y(), 1), (Vec3::z(), 2)] {
            let rot = axis_angle(&axis, 0.83);
            let shape = RotationShape::of_joint(&Matrix3::identity(), true, Some(k));
            by_shape!(shape, &rot, |r| check(r, &rot));
            check(Full(&rot), &rot);
        }
        check(Unit, &Matrix3::identity());
        // Quarter turns about the third axis m exchange the joint axis k with l, either way
        // round, and give the swapped shapes (for k = z); a turn by a non-quarter angle does
        // not.
        use crate::Pose;
        use RotationShape::{AboutXRotated, AboutYRotated, AboutZRotated};
        let turn = |m: usize, angle: f64| match m {
            0 => Pose::rot_x(angle).rot,
            1 => Pose::rot_y(angle).rot,
            _ => Pose::rot_z(angle).rot,
        };
        let mut seen = std::collections::HashSet::new();
        for k in 0..3 {
            let axis = Vec3::ith(k, 1.0);
            for m in (0..3).filter(|&m| m != k) {
                for quarters in [1.0, -1.0, 3.0] {
                    let placement = turn(m, quarters * std::f64::consts::FRAC_PI_2);
                    let shape = RotationShape::of_joint(&placement, true, Some(k));
                    // Only joints about z (the URDF and DH habit) have swapped shapes.
                    assert_eq!(matches!(shape, RotationShape::General), k != 2, "{k} {m}");
                    seen.insert(shape);
                    let rot = placement * axis_angle(&axis, 0.83);
                    by_shape!(shape, &rot, |r| check(r, &rot));
                }
                let off = turn(m, 1.5708);
                assert_eq!(
                    RotationShape::of_joint(&off, true, Some(k)),
                    RotationShape::General
                );
                assert_eq!(
                    RotationShape::of_joint(&turn(m, std::f64::consts::FRAC_PI_2), false, Some(k)),
                    RotationShape::General
                );
            }
            // A placement turned about the joint axis itself, by any angle, keeps the plane.
            for angle in [std::f64::consts::FRAC_PI_2, 0.37] {
                let placement = turn(k, angle);
                let shape = RotationShape::of_joint(&placement, true, Some(k));
                assert_eq!(shape, [AboutXRotated, AboutYRotated, AboutZRotated][k]);
                let rot = placement * axis_angle(&axis, 0.83);
                by_shape!(shape, &rot, |r| check(r, &rot));
            }
        }
        assert_eq!(seen.len(), 3);
        assert_eq!(
            RotationShape::of_joint(&Matrix3::identity(), false, Some(2)),
            RotationShape::Identity
        );
        let tilted = axis_angle(&Vec3::x(), 1e-300);
        assert_eq!(
            RotationShape::of_joint(&tilted, true, Some(2)),
            RotationShape::General
        );
    }
}

/// The kernels give the same numbers on a robot whose unrotated placements are read as
/// plane rotations and on the same robot read as general rotations.
#[cfg(test)]
mod kernels_tests {
    use super::RotationShape;
    use crate::algorithms::{aba::aba, crba::crba, forward_kinematics::joint_poses, rnea::rnea};
    use crate::batch;
    use crate::{Inertia, JointKind, Pose, Robot, RobotBuilder, Workspace};
    use nalgebra::{Matrix3, Vector3};

    /// A tree of every kind of joint: revolute about x, y, z and a general axis, and
    /// prismatic, each with an unrotated or a rotated placement.
    fn tree() -> Robot {
        let mut b = RobotBuilder::new("shapes");
        let axes = [
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.3, -0.5, 0.8],
        ];
        let mut parent = None;
        for i in 0..11 {
            let kind = if i % 4 == 3 {
                JointKind::Prismatic
            } else {
                JointKind::Revolute
            };
            let t = Pose::translation(0.05 * i as f64, -0.1, 0.2 + 0.01 * i as f64);
            // Quarter turns exchanging the joint axis with another: joint 2 (about z, z to
            // y), 6 (about z, z to x), 5 (about y, y to x), 8 (about x, x to z).
            let quarter = std::f64::consts::FRAC_PI_2;
            let placement = match i % 3 {
                _ if i == 6 => Pose::rot_y(-quarter) * t,
                1 if i != 10 => Pose::rot_x(0.4 + 0.1 * i as f64) * t,
                2 => match i {
                    2 => Pose::rot_x(quarter) * t,
                    5 => Pose::rot_z(-quarter) * t,
                    _ => Pose::rot_y(3.0 * quarter) * t,
                },
                _ => t,
            };
            let inertia = Inertia::from_com(
                1.0 + 0.1 * i as f64,
                Vector3::new(0.02, -0.03 * i as f64, 0.1),
                Matrix3::new(0.02, 0.001, 0.0, 0.001, 0.03, -0.002, 0.0, -0.002, 0.025),
            );
            // Joints 6 and 9 start branches off joint 2.
            let p = if i == 6 || i == 9 { Some(2) } else { parent };
            let name = format!("j{i}");
            parent = Some(
                b.add_joint(&name, p, kind, axes[i % 4], placement, inertia)
                    .unwrap(),
            );
        }
        b.build().unwrap()
    }

    /// q, q̇ and q̈ (or τ) of a state of `n` joints.
    fn state(n: usize) -> [Vec<f64>; 3] {
        [(0.7, -0.23), (-0.4, 0.17), (0.9, -0.11)]
            .map(|(a, b)| (0..n).map(|i| a + b * i as f64).collect())
    }

    /// `a` equals `b` to 1e-13 of b's largest entry (at least 1).
    fn close(a: &[f64], b: &[f64], what: &str) {
        let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= 1e-13 * scale, "{what}: {x} vs {y}");
        }
    }

    #[test]
    fn shaped_and_general_rotations_give_the_same_dynamics() {
        let shaped = tree();
        let shapes: Vec<RotationShape> = shaped.joints.iter().map(|j| j.rotation).collect();
        for s in [
            RotationShape::AboutX,
            RotationShape::AboutY,
            RotationShape::AboutZ,
            RotationShape::Identity,
            RotationShape::General,
            RotationShape::ZAlongY,
            RotationShape::ZAlongX,
            RotationShape::AboutXRotated,
        ] {
            assert!(shapes.contains(&s), "{s:?} not exercised: {shapes:?}");
        }
        let mut general = shaped.clone();
        for j in &mut general.joints {
            j.rotation = RotationShape::General;
        }
        let n = shaped.n();
        let [q, qd, qdd] = state(n);
        let (mut w1, mut w2) = (Workspace::new(&shaped), Workspace::new(&general));
        let t1 = rnea(&shaped, &mut w1, &q, &qd, &qdd, None).unwrap().clone();
        let t2 = rnea(&general, &mut w2, &q, &qd, &qdd, None)
            .unwrap()
            .clone();
        close(t1.as_slice(), t2.as_slice(), "rnea");
        let h1 = crba(&shaped, &mut w1, &q).unwrap().clone();
        let h2 = crba(&general, &mut w2, &q).unwrap().clone();
        close(h1.as_slice(), h2.as_slice(), "crba");
        let a1 = aba(&shaped, &mut w1, &q, &qd, &qdd).unwrap().clone();
        let a2 = aba(&general, &mut w2, &q, &qd, &qdd).unwrap().clone();
        close(a1.as_slice(), a2.as_slice(), "aba");
        let p1: Vec<f64> = joint_poses(&shaped, &mut w1, &q)
            .unwrap()
            .iter()
            .flat_map(|p| p.to_homogeneous().as_slice().to_vec())
            .collect();
        let p2: Vec<f64> = joint_poses(&general, &mut w2, &q)
            .unwrap()
            .iter()
            .flat_map(|p| p.to_homogeneous().as_slice().to_vec())
            .collect();
        close(&p1, &p2, "joint poses");
        // The four-state lanes: five states, so that one lane group is partial.
        let rows = |x: &[f64]| -> Vec<f64> {
            (0..5)
                .flat_map(|k| x.iter().map(move |v| v + 0.1 * k as f64))
                .collect()
        };
        let (qb, qdb, qddb) = (rows(&q), rows(&qd), rows(&qdd));
        let (mut b1, mut b2) = (vec![0.0; 5 * n], vec![0.0; 5 * n]);
        batch::inverse_dynamics_batch(&shaped, &qb, &qdb, &qddb, &mut b1).unwrap();
        batch::inverse_dynamics_batch(&general, &qb, &qdb, &qddb, &mut b2).unwrap();
        close(&b1, &b2, "rnea batch");
        let (mut m1, mut m2) = (vec![0.0; 5 * n * n], vec![0.0; 5 * n * n]);
        batch::mass_matrix_batch(&shaped, &qb, &mut m1).unwrap();
        batch::mass_matrix_batch(&general, &qb, &mut m2).unwrap();
        close(&m1, &m2, "crba batch");
        batch::forward_dynamics_batch(&shaped, &qb, &qdb, &qddb, &mut b1).unwrap();
        batch::forward_dynamics_batch(&general, &qb, &qdb, &qddb, &mut b2).unwrap();
        close(&b1, &b2, "aba batch");
    }

    #[test]
    fn the_fused_scalar_computes_what_f64_computes_to_rounding() {
        // The kernels generic over Real, once with f64 and once with Fused<f64> over the same
        // workspace buffers viewed in place (outside an FMA copy the fused multiply-add is the
        // library's, correctly rounded: the same numbers the FMA instruction gives).
        use crate::algorithms::{aba::aba_of, crba::crba_of, jacobian::jacobian_of, rnea};
        use crate::scalar::fused;
        use crate::JacobianFrame;
        let robot = tree();
        let n = robot.n();
        let [q, qd, tau] = state(n);
        let (mut plain, mut fused_ws) = (Workspace::new(&robot), Workspace::new(&robot));
        let close = |a: &[f64], b: &[f64], what: &str| {
            close(a, b, what);
            assert!(
                a.iter().zip(b).any(|(x, y)| x != y),
                "{what}: bit for bit the same, not fused"
            );
        };
        // CRBA.
        let (w, v) = (&mut plain, &mut fused_ws);
        let mut h = vec![0.0; n * n];
        crba_of(
            &robot,
            &q,
            &mut w.li_m_i,
            &mut w.sin_q,
            &mut w.cos_q,
            &mut w.ic,
            &mut h,
        );
        let mut hf = vec![0.0; n * n];
        crba_of(
            &robot,
            fused::of(&q[..]),
            fused::of(&mut v.li_m_i),
            fused::of(&mut v.sin_q),
            fused::of(&mut v.cos_q),
            fused::of(&mut v.ic),
            fused::of(&mut hf[..]),
        );
        close(&hf, &h, "crba");
        // ABA on the local poses just computed.
        let mut qdd = vec![0.0; n];
        let ok = aba_of(
            &robot,
            &w.li_m_i,
            &qd,
            &tau,
            &mut w.v,
            &mut w.a,
            &mut w.c,
            &mut w.ia,
            &mut w.pa,
            &mut w.u,
            &mut w.d_inv,
            &mut w.uu,
            &mut qdd,
        );
        assert!(ok.is_ok());
        let mut qddf = vec![0.0; n];
        let ok = aba_of(
            &robot,
            fused::of(&v.li_m_i),
            fused::of(&qd[..]),
            fused::of(&tau[..]),
            fused::of(&mut v.v),
            fused::of(&mut v.a),
            fused::of(&mut v.c),
            fused::of(&mut v.ia),
            fused::of(&mut v.pa),
            fused::of(&mut v.u),
            fused::of(&mut v.d_inv),
            fused::of(&mut v.uu),
            fused::of(&mut qddf[..]),
        );
        assert!(ok.is_ok());
        close(&qddf, &qdd, "aba");
        // Gravity and the Jacobian (and with them the joint poses).
        let mut g = vec![0.0; n];
        rnea::gravity_of(
            &robot,
            &q,
            &mut w.o_m_i,
            &mut w.sin_q,
            &mut w.cos_q,
            &mut w.subtree_mass,
            &mut w.subtree_moment,
            &mut g,
        );
        let mut gf = vec![0.0; n];
        rnea::gravity_of(
            &robot,
            fused::of(&q[..]),
            fused::of(&mut v.o_m_i),
            fused::of(&mut v.sin_q),
            fused::of(&mut v.cos_q),
            &mut v.subtree_mass,
            fused::of(&mut v.subtree_moment),
            fused::of(&mut gf[..]),
        );
        close(&gf, &g, "gravity");
        let poses = |ws: &Workspace| -> Vec<f64> { crate::Pose::flat(&ws.o_m_i).to_vec() };
        close(&poses(v), &poses(w), "joint poses");
        let mut j = vec![0.0; 6 * n];
        jacobian_of(
            &robot,
            &q,
            &mut w.o_m_i,
            &mut w.sin_q,
            &mut w.cos_q,
            None,
            JacobianFrame::Base,
            &mut j,
        );
        let mut jf = vec![0.0; 6 * n];
        jacobian_of(
            &robot,
            fused::of(&q[..]),
            fused::of(&mut v.o_m_i),
            fused::of(&mut v.sin_q),
            fused::of(&mut v.cos_q),
            None,
            JacobianFrame::Base,
            fused::of(&mut jf[..]),
        );
        close(&jf, &j, "jacobian");
    }
}
