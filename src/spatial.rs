//! Fixed-size spatial algebra (Featherstone 2008, ch. 2), generic over the scalar.
//!
//! Spatial vectors are stored as pairs of 3-vectors: a [`Motion`] is (ω, v) with v the
//! velocity of the point at the frame origin, a [`Force`] is (n, f) with n the moment about
//! the frame origin. A [`Pose`] `ᵖMᶜ` (rotation R, translation p) maps child coordinates to
//! parent coordinates, x_p = R·x_c + p; its spatial actions move motions and forces between
//! the two frames without forming 6×6 matrices.
//!
//! Every type is generic over a [`Real`] scalar ([`MotionT<T>`], [`PoseT<T>`], …): `f64` for
//! one state, [`F64x4`] for four states at once. The names without
//! the `T` ([`Motion`], [`Pose`], …) are the `f64` types; [`lift`] and the `lift` methods
//! broadcast `f64` values (the robot's parameters) to another scalar.

use crate::scalar::{F64x4, Real};
use nalgebra::{Matrix3, Matrix4, Vector3};
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

pub(crate) mod rotation;
pub(crate) use rotation::by_shape;
pub(crate) use rotation::RotationShape;
use rotation::{Full, Rotation};

pub type Vec3 = Vector3<f64>;
pub type Mat3 = Matrix3<f64>;
pub type Mat4 = Matrix4<f64>;

/// A rigid transform with scalar `T`; [`Pose`] for `f64`.
pub type Pose = PoseT<f64>;
/// A spatial motion vector with scalar `T`; [`Motion`] for `f64`.
pub type Motion = MotionT<f64>;
/// A spatial force vector with scalar `T`; [`Force`] for `f64`.
pub type Force = ForceT<f64>;
/// A rigid-body inertia with scalar `T`; [`Inertia`] for `f64`.
pub type Inertia = InertiaT<f64>;
/// An articulated-body inertia with scalar `T`; [`ArticulatedInertia`] for `f64`.
pub type ArticulatedInertia = ArticulatedInertiaT<f64>;

/// An `f64` vector broadcast to the scalar `T` (the identity for `f64`).
#[inline(always)]
pub fn lift<T: Real>(v: &Vec3) -> Vector3<T> {
    Vector3::new(T::splat(v.x), T::splat(v.y), T::splat(v.z))
}

/// An `f64` matrix broadcast to the scalar `T` (the identity for `f64`).
#[inline(always)]
pub fn lift_mat<T: Real>(m: &Mat3) -> Matrix3<T> {
    ops::lift_m(m)
}

/// The cross-product matrix \[a\]ₓ, with \[a\]ₓ·b = a × b.
#[inline(always)]
pub fn skew<T: Real>(a: &Vector3<T>) -> Matrix3<T> {
    let z = T::ZERO;
    Matrix3::new(z, -a.z, a.y, a.z, z, -a.x, -a.y, a.x, z)
}

/// Component formulas of the 3-vector and 3×3 products the spatial algebra is made of,
/// written out so that every product is straight-line code for any scalar (one state or a
/// lane of several), with `f64` model parameters multiplying the state's values directly.
pub(crate) mod ops {
    use crate::scalar::Real;
    use nalgebra::{Matrix3, Vector3};

    #[inline(always)]
    pub fn v3<T: Real>(x: T, y: T, z: T) -> Vector3<T> {
        Vector3::new(x, y, z)
    }

    #[inline(always)]
    pub fn add<T: Real>(a: &Vector3<T>, b: &Vector3<T>) -> Vector3<T> {
        v3(a.x + b.x, a.y + b.y, a.z + b.z)
    }

    #[inline(always)]
    pub fn sub<T: Real>(a: &Vector3<T>, b: &Vector3<T>) -> Vector3<T> {
        v3(a.x - b.x, a.y - b.y, a.z - b.z)
    }

    #[inline(always)]
    pub fn neg<T: Real>(a: &Vector3<T>) -> Vector3<T> {
        v3(-a.x, -a.y, -a.z)
    }

    #[inline(always)]
    pub fn scale<T: Real>(a: &Vector3<T>, s: T) -> Vector3<T> {
        v3(a.x * s, a.y * s, a.z * s)
    }

    /// a·s with an `f64` vector a and a scalar s of the state.
    #[inline(always)]
    pub fn scale_f<T: Real>(a: &Vector3<f64>, s: T) -> Vector3<T> {
        v3(s * a.x, s * a.y, s * a.z)
    }

    /// a·b + c, fused where the scalar is [`Fused`](crate::scalar::Fused).
    #[inline(always)]
    pub fn mul_add<T: Real>(a: T, b: T, c: T) -> T {
        Real::mul_add(a, b, c)
    }

    /// a·b + c with an `f64` factor b.
    #[inline(always)]
    pub fn mul_add_f<T: Real>(a: T, b: f64, c: T) -> T {
        Real::mul_add(a, T::splat(b), c)
    }

    /// x₀y₀ + x₁y₁ + x₂y₂, summed in that order.
    #[inline(always)]
    pub fn dot3<T: Real>(x0: T, y0: T, x1: T, y1: T, x2: T, y2: T) -> T {
        mul_add(x2, y2, mul_add(x1, y1, x0 * y0))
    }

    /// x₀y₀ + x₁y₁ + x₂y₂ with `f64` factors yᵢ.
    #[inline(always)]
    pub fn dot3_f<T: Real>(x0: T, y0: f64, x1: T, y1: f64, x2: T, y2: f64) -> T {
        mul_add_f(x2, y2, mul_add_f(x1, y1, x0 * y0))
    }

    /// x₀y₀ − x₁y₁.
    #[inline(always)]
    pub fn det2<T: Real>(x0: T, y0: T, x1: T, y1: T) -> T {
        mul_add(x0, y0, -(x1 * y1))
    }

    #[inline(always)]
    pub fn dot<T: Real>(a: &Vector3<T>, b: &Vector3<T>) -> T {
        dot3(a.x, b.x, a.y, b.y, a.z, b.z)
    }

    /// a·b with an `f64` vector a.
    #[inline(always)]
    pub fn dot_f<T: Real>(a: &Vector3<f64>, b: &Vector3<T>) -> T {
        dot3_f(b.x, a.x, b.y, a.y, b.z, a.z)
    }

    #[inline(always)]
    pub fn cross<T: Real>(a: &Vector3<T>, b: &Vector3<T>) -> Vector3<T> {
        v3(
            det2(a.y, b.z, a.z, b.y),
            det2(a.z, b.x, a.x, b.z),
            det2(a.x, b.y, a.y, b.x),
        )
    }

    /// a × b with an `f64` vector a.
    #[inline(always)]
    pub fn cross_f<T: Real>(a: &Vector3<f64>, b: &Vector3<T>) -> Vector3<T> {
        v3(
            mul_add_f(b.z, a.y, -(b.y * a.z)),
            mul_add_f(b.x, a.z, -(b.z * a.x)),
            mul_add_f(b.y, a.x, -(b.x * a.y)),
        )
    }

    /// M·x.
    #[inline(always)]
    pub fn mv<T: Real>(m: &Matrix3<T>, x: &Vector3<T>) -> Vector3<T> {
        v3(
            dot3(m.m11, x.x, m.m12, x.y, m.m13, x.z),
            dot3(m.m21, x.x, m.m22, x.y, m.m23, x.z),
            dot3(m.m31, x.x, m.m32, x.y, m.m33, x.z),
        )
    }

    /// Mᵀ·x.
    #[inline(always)]
    pub fn mtv<T: Real>(m: &Matrix3<T>, x: &Vector3<T>) -> Vector3<T> {
        v3(
            dot3(m.m11, x.x, m.m21, x.y, m.m31, x.z),
            dot3(m.m12, x.x, m.m22, x.y, m.m32, x.z),
            dot3(m.m13, x.x, m.m23, x.y, m.m33, x.z),
        )
    }

    /// M·x with a state's matrix M and an `f64` vector x.
    #[inline(always)]
    pub fn mv_fx<T: Real>(m: &Matrix3<T>, x: &Vector3<f64>) -> Vector3<T> {
        v3(
            dot3_f(m.m11, x.x, m.m12, x.y, m.m13, x.z),
            dot3_f(m.m21, x.x, m.m22, x.y, m.m23, x.z),
            dot3_f(m.m31, x.x, m.m32, x.y, m.m33, x.z),
        )
    }

    /// M·x with an `f64` matrix M.
    #[inline(always)]
    pub fn mv_f<T: Real>(m: &Matrix3<f64>, x: &Vector3<T>) -> Vector3<T> {
        v3(
            dot3_f(x.x, m.m11, x.y, m.m12, x.z, m.m13),
            dot3_f(x.x, m.m21, x.y, m.m22, x.z, m.m23),
            dot3_f(x.x, m.m31, x.y, m.m32, x.z, m.m33),
        )
    }

    /// S·x for a symmetric S (only its upper triangle is read).
    #[inline(always)]
    pub fn sym_mv<T: Real>(m: &Matrix3<T>, x: &Vector3<T>) -> Vector3<T> {
        v3(
            dot3(m.m11, x.x, m.m12, x.y, m.m13, x.z),
            dot3(m.m12, x.x, m.m22, x.y, m.m23, x.z),
            dot3(m.m13, x.x, m.m23, x.y, m.m33, x.z),
        )
    }

    /// S·x for a symmetric `f64` matrix S (only its upper triangle is read).
    #[inline(always)]
    pub fn sym_mv_f<T: Real>(m: &Matrix3<f64>, x: &Vector3<T>) -> Vector3<T> {
        v3(
            dot3_f(x.x, m.m11, x.y, m.m12, x.z, m.m13),
            dot3_f(x.x, m.m12, x.y, m.m22, x.z, m.m23),
            dot3_f(x.x, m.m13, x.y, m.m23, x.z, m.m33),
        )
    }

    /// The matrix with columns c0, c1, c2.
    #[inline(always)]
    pub fn from_cols<T: Real>(c0: &Vector3<T>, c1: &Vector3<T>, c2: &Vector3<T>) -> Matrix3<T> {
        Matrix3::new(c0.x, c1.x, c2.x, c0.y, c1.y, c2.y, c0.z, c1.z, c2.z)
    }

    #[inline(always)]
    pub fn col<T: Real>(m: &Matrix3<T>, j: usize) -> Vector3<T> {
        match j {
            0 => v3(m.m11, m.m21, m.m31),
            1 => v3(m.m12, m.m22, m.m32),
            _ => v3(m.m13, m.m23, m.m33),
        }
    }

    #[inline(always)]
    pub fn row<T: Real>(m: &Matrix3<T>, i: usize) -> Vector3<T> {
        match i {
            0 => v3(m.m11, m.m12, m.m13),
            1 => v3(m.m21, m.m22, m.m23),
            _ => v3(m.m31, m.m32, m.m33),
        }
    }

    /// A·B, column by column.
    #[inline(always)]
    pub fn mm<T: Real>(a: &Matrix3<T>, b: &Matrix3<T>) -> Matrix3<T> {
        from_cols(&mv(a, &col(b, 0)), &mv(a, &col(b, 1)), &mv(a, &col(b, 2)))
    }

    /// A·B with an `f64` matrix A.
    #[inline(always)]
    pub fn mm_f<T: Real>(a: &Matrix3<f64>, b: &Matrix3<T>) -> Matrix3<T> {
        from_cols(
            &mv_f(a, &col(b, 0)),
            &mv_f(a, &col(b, 1)),
            &mv_f(a, &col(b, 2)),
        )
    }

    /// A + B.
    #[inline(always)]
    pub fn madd<T: Real>(a: &Matrix3<T>, b: &Matrix3<T>) -> Matrix3<T> {
        Matrix3::new(
            a.m11 + b.m11,
            a.m12 + b.m12,
            a.m13 + b.m13,
            a.m21 + b.m21,
            a.m22 + b.m22,
            a.m23 + b.m23,
            a.m31 + b.m31,
            a.m32 + b.m32,
            a.m33 + b.m33,
        )
    }

    /// The symmetric matrix with upper triangle (xx, xy, xz, yy, yz, zz).
    #[inline(always)]
    pub fn sym<T: Real>(xx: T, xy: T, xz: T, yy: T, yz: T, zz: T) -> Matrix3<T> {
        Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
    }

    /// An `f64` matrix broadcast to the scalar `T`, entry by entry.
    #[inline(always)]
    pub fn lift_m<T: Real>(m: &Matrix3<f64>) -> Matrix3<T> {
        let s = T::splat;
        Matrix3::new(
            s(m.m11),
            s(m.m12),
            s(m.m13),
            s(m.m21),
            s(m.m22),
            s(m.m23),
            s(m.m31),
            s(m.m32),
            s(m.m33),
        )
    }
}

use ops::{add, cross, dot, mm, mtv, mul_add, mv, neg, scale, sub, sym, v3};

/// A rigid transform (an element of SE(3)): rotation `rot` and translation `trans`, laid out
/// as twelve consecutive scalars (the rotation column by column, then the translation).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(bound(
        serialize = "T: Real + serde::Serialize",
        deserialize = "T: Real + serde::Deserialize<'de>"
    ))
)]
pub struct PoseT<T> {
    pub rot: Matrix3<T>,
    pub trans: Vector3<T>,
}

impl Pose {
    /// The entries of `poses` as one slice of 12·len scalars (each pose's rotation column by
    /// column, then its translation).
    #[cfg(test)]
    pub(crate) fn flat(poses: &[Pose]) -> &[f64] {
        const _: () = assert!(std::mem::size_of::<Pose>() == 12 * std::mem::size_of::<f64>());
        // SAFETY: Pose is repr(C) over a Matrix3<f64> (repr(C) over a repr(transparent)
        // [[f64; 3]; 3]) and a Vector3<f64> ([f64; 3]): twelve f64 without padding, as the
        // size assertion above checks, and f64's alignment.
        unsafe { std::slice::from_raw_parts(poses.as_ptr().cast::<f64>(), 12 * poses.len()) }
    }
}

impl<T: Real> Default for PoseT<T> {
    fn default() -> Self {
        PoseT::IDENTITY
    }
}

impl Pose {
    pub fn translation(x: f64, y: f64, z: f64) -> Self {
        Pose::new(Mat3::identity(), Vec3::new(x, y, z))
    }

    /// Rotation by `angle` about the unit vector `axis` (Rodrigues' formula).
    pub fn rotation(axis: &Vec3, angle: f64) -> Self {
        Pose::new(axis_angle(axis, angle), Vec3::zeros())
    }

    /// Rotation by `angle` about x. An angle within a few ulps of a multiple of π/2 is taken
    /// as that quarter turn, with sine and cosine exactly 0 and ±1 (so that `rot_x(FRAC_PI_2)`
    /// is a signed permutation, which the dynamics kernels transform cheaply); the same
    /// holds for [`Pose::rot_y`], [`Pose::rot_z`], [`Pose::from_rpy_xyz`] and the DH
    /// constructors.
    ///
    /// ```
    /// use robodyn::Pose;
    /// let r = Pose::rot_x(std::f64::consts::FRAC_PI_2).rot;
    /// assert_eq!((r[(1, 1)], r[(2, 1)]), (0.0, 1.0));
    /// ```
    pub fn rot_x(angle: f64) -> Self {
        let (s, c) = quarter_turn_sin_cos(angle);
        Pose::new(
            Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
            Vec3::zeros(),
        )
    }

    /// Rotation by `angle` about y (quarter turns exact, as for [`Pose::rot_x`]).
    pub fn rot_y(angle: f64) -> Self {
        let (s, c) = quarter_turn_sin_cos(angle);
        Pose::new(
            Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
            Vec3::zeros(),
        )
    }

    /// Rotation by `angle` about z (quarter turns exact, as for [`Pose::rot_x`]).
    pub fn rot_z(angle: f64) -> Self {
        let (s, c) = quarter_turn_sin_cos(angle);
        Pose::new(
            Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
            Vec3::zeros(),
        )
    }

    /// The URDF convention: R = Rz(yaw)·Ry(pitch)·Rx(roll) (quarter turns exact, as for
    /// [`Pose::rot_x`]).
    pub fn from_rpy_xyz(rpy: [f64; 3], xyz: [f64; 3]) -> Self {
        let r = Pose::rot_z(rpy[2]).rot * Pose::rot_y(rpy[1]).rot * Pose::rot_x(rpy[0]).rot;
        Pose::new(r, Vec3::new(xyz[0], xyz[1], xyz[2]))
    }

    /// The homogeneous 4×4 matrix [R p; 0 1].
    pub fn to_homogeneous(&self) -> Mat4 {
        let mut m = Mat4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rot);
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.trans);
        m
    }

    /// Reads a homogeneous matrix, checking that its rotation block is orthonormal with
    /// determinant +1 (to 1e-6) and its last row is (0, 0, 0, 1).
    pub fn from_homogeneous(argument: &str, m: &Mat4) -> crate::Result<Self> {
        if let Some(i) = m.iter().position(|x| !x.is_finite()) {
            return Err(crate::Error::NonFinite {
                argument: argument.into(),
                index: i,
                value: m[i],
            });
        }
        let rot: Mat3 = m.fixed_view::<3, 3>(0, 0).into();
        let orth = (rot.transpose() * rot - Mat3::identity()).amax();
        let bottom =
            (m[(3, 0)].abs() + m[(3, 1)].abs() + m[(3, 2)].abs() + (m[(3, 3)] - 1.0).abs()) > 1e-9;
        if orth > 1e-6 || rot.determinant() < 0.0 || bottom {
            return Err(crate::Error::invalid(
                argument,
                "a homogeneous transform [R p; 0 0 0 1] with R a rotation matrix",
                format!(
                    "a matrix with |RᵀR − 1| = {orth:.3e}, det R = {:.3}",
                    rot.determinant()
                ),
            ));
        }
        Ok(Pose::new(rot, m.fixed_view::<3, 1>(0, 3).into()))
    }
}

impl<T: Real> PoseT<T> {
    pub const IDENTITY: PoseT<T> = PoseT {
        rot: Matrix3::new(
            T::ONE,
            T::ZERO,
            T::ZERO,
            T::ZERO,
            T::ONE,
            T::ZERO,
            T::ZERO,
            T::ZERO,
            T::ONE,
        ),
        trans: Vector3::new(T::ZERO, T::ZERO, T::ZERO),
    };

    #[inline(always)]
    pub fn new(rot: Matrix3<T>, trans: Vector3<T>) -> Self {
        PoseT { rot, trans }
    }

    /// An `f64` pose broadcast to the scalar `T`.
    #[inline(always)]
    pub fn lift(p: &Pose) -> Self {
        PoseT::new(lift_mat(&p.rot), lift(&p.trans))
    }

    #[inline(always)]
    pub fn inverse(&self) -> PoseT<T> {
        let rt = self.rot.transpose();
        PoseT::new(rt, neg(&mtv(&self.rot, &self.trans)))
    }

    /// x_p = R·x_c + p.
    #[inline(always)]
    pub fn act_point(&self, x: &Vector3<T>) -> Vector3<T> {
        add(&mv(&self.rot, x), &self.trans)
    }

    /// A motion given in the child frame, expressed in the parent frame.
    #[inline(always)]
    pub fn act_motion(&self, m: &MotionT<T>) -> MotionT<T> {
        let ang = mv(&self.rot, &m.ang);
        MotionT {
            ang,
            lin: add(&mv(&self.rot, &m.lin), &cross(&self.trans, &ang)),
        }
    }

    /// A motion given in the parent frame, expressed in the child frame.
    #[inline(always)]
    pub fn inv_act_motion(&self, m: &MotionT<T>) -> MotionT<T> {
        self.inv_act_motion_by(Full(&self.rot), m)
    }

    /// A force given in the child frame, expressed in the parent frame.
    #[inline(always)]
    pub fn act_force(&self, f: &ForceT<T>) -> ForceT<T> {
        self.act_force_by(Full(&self.rot), f)
    }

    /// A force given in the parent frame, expressed in the child frame.
    #[inline(always)]
    pub fn inv_act_force(&self, f: &ForceT<T>) -> ForceT<T> {
        ForceT {
            ang: mtv(&self.rot, &sub(&f.ang, &cross(&self.trans, &f.lin))),
            lin: mtv(&self.rot, &f.lin),
        }
    }

    /// A rigid-body inertia given in the child frame, expressed in the parent frame:
    /// h' = R h + m p, I'_o = R I_o Rᵀ − m\[p\]ₓ² − (\[Rh\]ₓ\[p\]ₓ + \[p\]ₓ\[Rh\]ₓ), with
    /// \[a\]ₓ\[b\]ₓ = b aᵀ − (a·b)·1 so that only symmetric outer products are formed.
    #[inline(always)]
    pub fn act_inertia(&self, i: &InertiaT<T>) -> InertiaT<T> {
        self.act_inertia_by(Full(&self.rot), i)
    }

    /// [`inv_act_motion`](Self::inv_act_motion) for a pose whose rotation has `shape`.
    #[inline(always)]
    pub(crate) fn inv_act_motion_shaped(&self, shape: RotationShape, m: &MotionT<T>) -> MotionT<T> {
        by_shape!(shape, &self.rot, |r| self.inv_act_motion_by(r, m))
    }

    /// [`act_force`](Self::act_force) for a pose whose rotation has `shape`.
    #[inline(always)]
    pub(crate) fn act_force_shaped(&self, shape: RotationShape, f: &ForceT<T>) -> ForceT<T> {
        by_shape!(shape, &self.rot, |r| self.act_force_by(r, f))
    }

    /// [`act_force_shaped`](Self::act_force_shaped) of two forces, the shape matched once.
    #[inline(always)]
    pub(crate) fn act_forces_shaped(
        &self,
        shape: RotationShape,
        f: &[ForceT<T>; 2],
    ) -> [ForceT<T>; 2] {
        by_shape!(shape, &self.rot, |r| [
            self.act_force_by(r, &f[0]),
            self.act_force_by(r, &f[1])
        ])
    }

    /// [`act_inertia`](Self::act_inertia) for a pose whose rotation has `shape`.
    #[inline(always)]
    pub(crate) fn act_inertia_shaped(&self, shape: RotationShape, i: &InertiaT<T>) -> InertiaT<T> {
        by_shape!(shape, &self.rot, |r| self.act_inertia_by(r, i))
    }

    /// self · rhs for a pose rhs whose rotation has `shape`.
    #[inline(always)]
    pub(crate) fn mul_shaped(&self, rhs: &PoseT<T>, shape: RotationShape) -> PoseT<T> {
        let rot = by_shape!(shape, &rhs.rot, |r| r.right_of(&self.rot));
        PoseT::new(rot, self.act_point(&rhs.trans))
    }

    #[inline(always)]
    fn inv_act_motion_by<R: Rotation<T>>(&self, r: R, m: &MotionT<T>) -> MotionT<T> {
        MotionT {
            ang: r.mtv(&m.ang),
            lin: r.mtv(&sub(&m.lin, &cross(&self.trans, &m.ang))),
        }
    }

    #[inline(always)]
    fn act_force_by<R: Rotation<T>>(&self, r: R, f: &ForceT<T>) -> ForceT<T> {
        let lin = r.mv(&f.lin);
        ForceT {
            ang: add(&r.mv(&f.ang), &cross(&self.trans, &lin)),
            lin,
        }
    }

    #[inline(always)]
    fn act_inertia_by<R: Rotation<T>>(&self, r: R, i: &InertiaT<T>) -> InertiaT<T> {
        let p = &self.trans;
        let m = i.mass;
        let a = r.mv(&i.h);
        let io = r.sym_sandwich(&i.io);
        // −m[p]² − ([a][p] + [p][a]) = −m(p pᵀ − |p|²1) − (p aᵀ + a pᵀ − 2(a·p)1)
        //   = (m|p|² + 2a·p)·1 − sym(p wᵀ), w = m p + 2a.
        let two = T::splat(2.0);
        let diag = mul_add(m, dot(p, p), dot(&a, p) * two);
        let w = v3(
            mul_add(p.x, m, a.x * two),
            mul_add(p.y, m, a.y * two),
            mul_add(p.z, m, a.z * two),
        );
        let half = |u: T, wv: T, v: T, wu: T| mul_add(u, wv, v * wu) * 0.5;
        InertiaT {
            mass: m,
            h: v3(
                mul_add(p.x, m, a.x),
                mul_add(p.y, m, a.y),
                mul_add(p.z, m, a.z),
            ),
            io: sym(
                mul_add(-p.x, w.x, io.m11) + diag,
                io.m12 - half(p.x, w.y, p.y, w.x),
                io.m13 - half(p.x, w.z, p.z, w.x),
                mul_add(-p.y, w.y, io.m22) + diag,
                io.m23 - half(p.y, w.z, p.z, w.y),
                mul_add(-p.z, w.z, io.m33) + diag,
            ),
        }
    }
}

impl<T: Real> PoseT<T> {
    /// self · rhs with an `f64` pose rhs (a model constant such as a link placement):
    /// (R₁R₂, R₁p₂ + p₁), the state's values multiplied by the model's directly.
    #[inline(always)]
    pub fn mul_f64(&self, rhs: &Pose) -> PoseT<T> {
        let r = &self.rot;
        let b = &rhs.rot;
        let c = |j: usize| ops::mv_fx(r, &ops::col(b, j));
        PoseT::new(
            ops::from_cols(&c(0), &c(1), &c(2)),
            add(&ops::mv_fx(r, &rhs.trans), &self.trans),
        )
    }
}

impl<T: Real> Mul for PoseT<T> {
    type Output = PoseT<T>;
    #[inline(always)]
    fn mul(self, rhs: PoseT<T>) -> PoseT<T> {
        PoseT::new(mm(&self.rot, &rhs.rot), self.act_point(&rhs.trans))
    }
}

impl<T: Real> Mul<&PoseT<T>> for &PoseT<T> {
    type Output = PoseT<T>;
    /// (R₁, p₁)(R₂, p₂) = (R₁R₂, R₁p₂ + p₁), written column by column so that each column
    /// is three independent multiply-adds of R₁'s columns.
    #[inline(always)]
    fn mul(self, rhs: &PoseT<T>) -> PoseT<T> {
        PoseT::new(mm(&self.rot, &rhs.rot), self.act_point(&rhs.trans))
    }
}

/// R = cos θ·1 + sin θ·\[a\]ₓ + (1 − cos θ)·a·aᵀ, for a unit vector a.
pub fn axis_angle(axis: &Vec3, angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    axis_angle_sin_cos(axis, s, c)
}

/// [`axis_angle`] from the sine and cosine of the angle.
#[inline(always)]
pub fn axis_angle_sin_cos<T: Real>(axis: &Vec3, s: T, c: T) -> Matrix3<T> {
    let k = T::ONE - c;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    Matrix3::new(
        c + k * x * x,
        k * x * y - s * z,
        k * x * z + s * y,
        k * x * y + s * z,
        c + k * y * y,
        k * y * z - s * x,
        k * x * z - s * y,
        k * y * z + s * x,
        c + k * z * z,
    )
}

/// A spatial motion vector (twist): angular part `ang`, linear part `lin` at the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct MotionT<T> {
    pub ang: Vector3<T>,
    pub lin: Vector3<T>,
}

/// A spatial force vector (wrench): moment `ang` about the origin, force `lin`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct ForceT<T> {
    pub ang: Vector3<T>,
    pub lin: Vector3<T>,
}

macro_rules! spatial_vector_ops {
    ($t:ident) => {
        impl<T: Real> $t<T> {
            pub const ZERO: $t<T> = $t {
                ang: Vector3::new(T::ZERO, T::ZERO, T::ZERO),
                lin: Vector3::new(T::ZERO, T::ZERO, T::ZERO),
            };
            #[inline(always)]
            pub fn new(ang: Vector3<T>, lin: Vector3<T>) -> Self {
                $t { ang, lin }
            }

            /// self·s + o, each entry one multiply-add (fused, one rounding, in the kernels'
            /// AVX2 + FMA copies).
            #[inline(always)]
            pub fn mul_add(&self, s: T, o: &$t<T>) -> Self {
                let f = |a: &Vector3<T>, b: &Vector3<T>| {
                    v3(
                        mul_add(a.x, s, b.x),
                        mul_add(a.y, s, b.y),
                        mul_add(a.z, s, b.z),
                    )
                };
                $t::new(f(&self.ang, &o.ang), f(&self.lin, &o.lin))
            }
        }
        impl<T: Real> Default for $t<T> {
            fn default() -> Self {
                $t::ZERO
            }
        }
        impl<T: Real> Add for $t<T> {
            type Output = $t<T>;
            #[inline(always)]
            fn add(self, o: $t<T>) -> $t<T> {
                $t::new(add(&self.ang, &o.ang), add(&self.lin, &o.lin))
            }
        }
        impl<T: Real> Sub for $t<T> {
            type Output = $t<T>;
            #[inline(always)]
            fn sub(self, o: $t<T>) -> $t<T> {
                $t::new(sub(&self.ang, &o.ang), sub(&self.lin, &o.lin))
            }
        }
        impl<T: Real> AddAssign for $t<T> {
            #[inline(always)]
            fn add_assign(&mut self, o: $t<T>) {
                self.ang = add(&self.ang, &o.ang);
                self.lin = add(&self.lin, &o.lin);
            }
        }
        impl<T: Real> SubAssign for $t<T> {
            #[inline(always)]
            fn sub_assign(&mut self, o: $t<T>) {
                self.ang = sub(&self.ang, &o.ang);
                self.lin = sub(&self.lin, &o.lin);
            }
        }
        impl<T: Real> Neg for $t<T> {
            type Output = $t<T>;
            #[inline(always)]
            fn neg(self) -> $t<T> {
                $t::new(neg(&self.ang), neg(&self.lin))
            }
        }
        impl<T: Real> Mul<T> for $t<T> {
            type Output = $t<T>;
            #[inline(always)]
            fn mul(self, s: T) -> $t<T> {
                $t::new(scale(&self.ang, s), scale(&self.lin, s))
            }
        }
    };
}
spatial_vector_ops!(MotionT);
spatial_vector_ops!(ForceT);

impl<T: Real> MotionT<T> {
    /// The motion cross product m × m' (Featherstone's crm).
    #[inline(always)]
    pub fn cross_motion(&self, m: &MotionT<T>) -> MotionT<T> {
        MotionT {
            ang: cross(&self.ang, &m.ang),
            lin: add(&cross(&self.ang, &m.lin), &cross(&self.lin, &m.ang)),
        }
    }

    /// The force cross product m ×* f (Featherstone's crf).
    #[inline(always)]
    pub fn cross_force(&self, f: &ForceT<T>) -> ForceT<T> {
        ForceT {
            ang: add(&cross(&self.ang, &f.ang), &cross(&self.lin, &f.lin)),
            lin: cross(&self.ang, &f.lin),
        }
    }

    /// The power pairing m·f.
    #[inline(always)]
    pub fn dot(&self, f: &ForceT<T>) -> T {
        dot(&self.ang, &f.ang) + dot(&self.lin, &f.lin)
    }
}

/// A rigid-body spatial inertia about the frame origin: mass m, first moment h = m·c
/// (c the centre of mass) and rotational inertia I_o = I_c − m·\[c\]ₓ² about the origin.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(bound(
        serialize = "T: Real + serde::Serialize",
        deserialize = "T: Real + serde::Deserialize<'de>"
    ))
)]
pub struct InertiaT<T> {
    pub mass: T,
    pub h: Vector3<T>,
    pub io: Matrix3<T>,
}

impl<T: Real> Default for InertiaT<T> {
    fn default() -> Self {
        InertiaT::ZERO
    }
}

impl Inertia {
    /// From mass, centre of mass and the inertia tensor about the centre of mass.
    pub fn from_com(mass: f64, com: Vec3, inertia_com: Mat3) -> Self {
        let c = skew(&com);
        Inertia {
            mass,
            h: mass * com,
            io: inertia_com - mass * c * c,
        }
    }

    /// Centre of mass (the origin for a massless body).
    pub fn com(&self) -> Vec3 {
        if self.mass > 0.0 {
            self.h / self.mass
        } else {
            Vec3::zeros()
        }
    }

    /// Inertia tensor about the centre of mass.
    pub fn inertia_com(&self) -> Mat3 {
        let c = skew(&self.com());
        self.io + self.mass * c * c
    }
}

impl<T: Real> InertiaT<T> {
    pub const ZERO: InertiaT<T> = InertiaT {
        mass: T::ZERO,
        h: Vector3::new(T::ZERO, T::ZERO, T::ZERO),
        io: Matrix3::new(
            T::ZERO,
            T::ZERO,
            T::ZERO,
            T::ZERO,
            T::ZERO,
            T::ZERO,
            T::ZERO,
            T::ZERO,
            T::ZERO,
        ),
    };

    /// An `f64` inertia broadcast to the scalar `T`.
    #[inline(always)]
    pub fn lift(i: &Inertia) -> Self {
        InertiaT {
            mass: T::splat(i.mass),
            h: lift(&i.h),
            io: lift_mat(&i.io),
        }
    }

    /// The momentum I·v: (I_o·ω + h × v, m·v − h × ω). I_o is symmetric: only its upper
    /// triangle is read.
    #[inline(always)]
    pub fn mul_motion(&self, v: &MotionT<T>) -> ForceT<T> {
        ForceT {
            ang: add(&ops::sym_mv(&self.io, &v.ang), &cross(&self.h, &v.lin)),
            lin: sub(&scale(&v.lin, self.mass), &cross(&self.h, &v.ang)),
        }
    }

    /// Kinetic energy ½·vᵀ·I·v.
    #[inline(always)]
    pub fn kinetic_energy(&self, v: &MotionT<T>) -> T {
        v.dot(&self.mul_motion(v)) * 0.5
    }
}

impl Inertia {
    /// The momentum I·v of a state's motion v (any scalar) with this `f64` inertia: the
    /// model's parameters multiply the state's values directly. I_o is symmetric: only its
    /// upper triangle is read.
    #[inline(always)]
    pub fn mul_motion_of<T: Real>(&self, v: &MotionT<T>) -> ForceT<T> {
        ForceT {
            ang: add(
                &ops::sym_mv_f(&self.io, &v.ang),
                &ops::cross_f(&self.h, &v.lin),
            ),
            lin: sub(
                &scale(&v.lin, T::splat(self.mass)),
                &ops::cross_f(&self.h, &v.ang),
            ),
        }
    }
}

impl<T: Real> Add for InertiaT<T> {
    type Output = InertiaT<T>;
    #[inline(always)]
    fn add(mut self, o: InertiaT<T>) -> InertiaT<T> {
        self += o;
        self
    }
}

impl<T: Real> AddAssign for InertiaT<T> {
    #[inline(always)]
    fn add_assign(&mut self, o: InertiaT<T>) {
        self.mass += o.mass;
        self.h = add(&self.h, &o.h);
        self.io = ops::madd(&self.io, &o.io);
    }
}

/// A general symmetric 6×6 spatial inertia (an articulated-body inertia), in blocks
/// [[A, B], [Bᵀ, C]] acting on (ω, v): n = A·ω + B·v, f = Bᵀ·ω + C·v.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct ArticulatedInertiaT<T> {
    pub a: Matrix3<T>,
    pub b: Matrix3<T>,
    pub c: Matrix3<T>,
}

impl<T: Real> Default for ArticulatedInertiaT<T> {
    fn default() -> Self {
        let z = Matrix3::zeros();
        ArticulatedInertiaT { a: z, b: z, c: z }
    }
}

impl<T: Real> From<&InertiaT<T>> for ArticulatedInertiaT<T> {
    #[inline(always)]
    fn from(i: &InertiaT<T>) -> Self {
        let z = T::ZERO;
        let m = i.mass;
        ArticulatedInertiaT {
            a: i.io,
            b: skew(&i.h),
            c: sym(m, z, z, m, z, m),
        }
    }
}

impl ArticulatedInertiaT<f64> {
    /// An `f64` rigid-body inertia broadcast to the scalar `T`, as an articulated inertia.
    #[inline(always)]
    pub fn lift_from<T: Real>(i: &Inertia) -> ArticulatedInertiaT<T> {
        let s = T::splat;
        let (z, m, h, io) = (T::ZERO, s(i.mass), &i.h, &i.io);
        ArticulatedInertiaT {
            a: sym(
                s(io.m11),
                s(io.m12),
                s(io.m13),
                s(io.m22),
                s(io.m23),
                s(io.m33),
            ),
            b: Matrix3::new(z, s(-h.z), s(h.y), s(h.z), z, s(-h.x), s(-h.y), s(h.x), z),
            c: sym(m, z, z, m, z, m),
        }
    }
}

impl<T: Real> ArticulatedInertiaT<T> {
    /// (A·ω + B·v, Bᵀ·ω + C·v); A and C are symmetric (their upper triangles are read).
    #[inline(always)]
    pub fn mul_motion(&self, v: &MotionT<T>) -> ForceT<T> {
        ForceT {
            ang: add(&ops::sym_mv(&self.a, &v.ang), &mv(&self.b, &v.lin)),
            lin: add(&mtv(&self.b, &v.ang), &ops::sym_mv(&self.c, &v.lin)),
        }
    }

    /// self −= u·uᵀ / d, with u read as a 6-vector (ang, lin).
    #[inline(always)]
    pub fn sub_outer(&mut self, u: &ForceT<T>, inv_d: T) {
        let su = scale(&u.ang, inv_d);
        let sl = scale(&u.lin, inv_d);
        let (ua, ul) = (&u.ang, &u.lin);
        let (a, b, c) = (&self.a, &self.b, &self.c);
        let ms = |x: T, y: T, z: T| mul_add(-x, y, z);
        self.a = sym(
            ms(su.x, ua.x, a.m11),
            ms(su.x, ua.y, a.m12),
            ms(su.x, ua.z, a.m13),
            ms(su.y, ua.y, a.m22),
            ms(su.y, ua.z, a.m23),
            ms(su.z, ua.z, a.m33),
        );
        self.b = Matrix3::new(
            ms(su.x, ul.x, b.m11),
            ms(su.x, ul.y, b.m12),
            ms(su.x, ul.z, b.m13),
            ms(su.y, ul.x, b.m21),
            ms(su.y, ul.y, b.m22),
            ms(su.y, ul.z, b.m23),
            ms(su.z, ul.x, b.m31),
            ms(su.z, ul.y, b.m32),
            ms(su.z, ul.z, b.m33),
        );
        self.c = sym(
            ms(sl.x, ul.x, c.m11),
            ms(sl.x, ul.y, c.m12),
            ms(sl.x, ul.z, c.m13),
            ms(sl.y, ul.y, c.m22),
            ms(sl.y, ul.z, c.m23),
            ms(sl.z, ul.z, c.m33),
        );
    }

    /// The largest |entry| of the blocks A and C (the scale of a pivot test), lane by lane.
    #[inline(always)]
    pub fn scale(&self) -> T {
        let (a, c) = (&self.a, &self.c);
        let m = |x: T, y: T| x.abs().max(y.abs());
        let ma = m(a.m11, a.m12).max(m(a.m13, a.m22)).max(m(a.m23, a.m33));
        let mc = m(c.m11, c.m12).max(m(c.m13, c.m22)).max(m(c.m23, c.m33));
        ma.max(mc)
    }

    /// The inertia given in the child frame of `pose`, expressed in the parent frame
    /// (Xᵀ·I·X with X the parent-to-child motion transform).
    #[inline(always)]
    pub fn transformed_by(&self, pose: &PoseT<T>) -> ArticulatedInertiaT<T> {
        self.transformed_by_rotation(Full(&pose.rot), &pose.trans)
    }

    /// [`transformed_by`](Self::transformed_by) for a pose whose rotation has `shape`.
    #[inline(always)]
    pub(crate) fn transformed_by_shaped(
        &self,
        pose: &PoseT<T>,
        shape: RotationShape,
    ) -> ArticulatedInertiaT<T> {
        by_shape!(shape, &pose.rot, |r| self
            .transformed_by_rotation(r, &pose.trans))
    }

    #[inline(always)]
    fn transformed_by_rotation<R: Rotation<T>>(
        &self,
        r: R,
        t: &Vector3<T>,
    ) -> ArticulatedInertiaT<T> {
        let a = r.sym_sandwich(&self.a);
        let b = r.sandwich(&self.b);
        let c = r.sym_sandwich(&self.c);
        // [t]ₓC column by column (t × cⱼ), and M[t]ₓ row by row (mᵢ × t).
        let tc = ops::from_cols(
            &cross(t, &ops::col(&c, 0)),
            &cross(t, &ops::col(&c, 1)),
            &cross(t, &ops::col(&c, 2)),
        );
        let bt = times_cross(&b, t);
        let tct = times_cross(&tc, t);
        // A' = A − B[t]ₓ − (B[t]ₓ)ᵀ − [t]ₓC[t]ₓ, symmetric.
        ArticulatedInertiaT {
            a: sym(
                a.m11 - bt.m11 - bt.m11 - tct.m11,
                a.m12 - bt.m12 - bt.m21 - tct.m12,
                a.m13 - bt.m13 - bt.m31 - tct.m13,
                a.m22 - bt.m22 - bt.m22 - tct.m22,
                a.m23 - bt.m23 - bt.m32 - tct.m23,
                a.m33 - bt.m33 - bt.m33 - tct.m33,
            ),
            b: ops::madd(&b, &tc),
            c,
        }
    }
}

/// M[t]ₓ, row by row (mᵢ × t). A function rather than a closure: a closure the compiler
/// keeps out of line loses the dispatched copy's AVX2 and FMA (it is compiled for the
/// baseline), and this one ran as SSE pairs inside the four-state kernels.
#[inline(always)]
fn times_cross<T: Real>(m: &Matrix3<T>, t: &Vector3<T>) -> Matrix3<T> {
    let (r0, r1, r2) = (
        cross(&ops::row(m, 0), t),
        cross(&ops::row(m, 1), t),
        cross(&ops::row(m, 2), t),
    );
    Matrix3::new(r0.x, r0.y, r0.z, r1.x, r1.y, r1.z, r2.x, r2.y, r2.z)
}

/// A·Bᵀ (entry (i, j) the dot product of row i of A and row j of B).
#[inline(always)]
pub(crate) fn mmt<T: Real>(a: &Matrix3<T>, b: &Matrix3<T>) -> Matrix3<T> {
    let (a0, a1, a2) = (ops::row(a, 0), ops::row(a, 1), ops::row(a, 2));
    let (b0, b1, b2) = (ops::row(b, 0), ops::row(b, 1), ops::row(b, 2));
    Matrix3::new(
        dot(&a0, &b0),
        dot(&a0, &b1),
        dot(&a0, &b2),
        dot(&a1, &b0),
        dot(&a1, &b1),
        dot(&a1, &b2),
        dot(&a2, &b0),
        dot(&a2, &b1),
        dot(&a2, &b2),
    )
}

/// R·S·Rᵀ for a symmetric S (its upper triangle is read), forming only one triangle.
#[inline(always)]
pub(crate) fn sym_sandwich<T: Real>(r: &Matrix3<T>, s: &Matrix3<T>) -> Matrix3<T> {
    // Rows of R·S: row i of R times S.
    let (r0, r1, r2) = (ops::row(r, 0), ops::row(r, 1), ops::row(r, 2));
    let m0 = ops::sym_mv(s, &r0);
    let m1 = ops::sym_mv(s, &r1);
    let m2 = ops::sym_mv(s, &r2);
    sym(
        dot(&m0, &r0),
        dot(&m0, &r1),
        dot(&m0, &r2),
        dot(&m1, &r1),
        dot(&m1, &r2),
        dot(&m2, &r2),
    )
}

impl<T: Real> AddAssign for ArticulatedInertiaT<T> {
    #[inline(always)]
    fn add_assign(&mut self, o: ArticulatedInertiaT<T>) {
        self.a = ops::madd(&self.a, &o.a);
        self.b = ops::madd(&self.b, &o.b);
        self.c = ops::madd(&self.c, &o.c);
    }
}

/// sin and cos of a constant angle of a model (a placement's roll, pitch or yaw, a DH twist
/// or offset), with the quarter turns exact: within a few ulps of k·π/2 (8ε·max(1, |angle|))
/// they are 0 and ±1.
///
/// A quarter turn written as `1.5707963267948966` (π/2 to the last digit, as the Panda's
/// URDF has it) has a cosine of 6e-17, not 0; read as exact, the rotation is a signed
/// permutation, which the kernels transform with a quarter of the products (see
/// [`RotationShape`]). The rotation moves by no more than its rounding. A shorter π/2
/// (`1.57079632679`, 5e-12 rad off) is taken as written, so that a model written out and
/// read back stays the same to 1e-15.
pub(crate) fn quarter_turn_sin_cos(angle: f64) -> (f64, f64) {
    let k = (angle / std::f64::consts::FRAC_PI_2).round();
    let tolerance = 8.0 * f64::EPSILON * angle.abs().max(1.0);
    if k.abs() < 1e6 && (angle - k * std::f64::consts::FRAC_PI_2).abs() <= tolerance {
        match (k as i64).rem_euclid(4) {
            0 => (0.0, 1.0),
            1 => (1.0, 0.0),
            2 => (0.0, -1.0),
            _ => (-1.0, 0.0),
        }
    } else {
        angle.sin_cos()
    }
}

/// sin x and cos x together, to within a couple of ulps of the correctly rounded values:
/// Cody–Waite reduction by π/2 (k = round(2x/π), r = x − kπ/2 in two parts) and the
/// minimax kernels on [−π/4, π/4] whose coefficients fdlibm publishes. Inlined in the
/// kinematics kernels, it is several times cheaper than a libm call; arguments beyond
/// |x| = 1e5 (where the two-part reduction loses accuracy) fall back to the standard library.
#[inline(always)]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if !in_reduced_range(x) {
        return x.sin_cos();
    }
    sin_cos_reduced(x)
}

/// Largest |x| for which [`sin_cos_reduced`] keeps its accuracy.
pub(crate) const SIN_COS_REDUCED_MAX: f64 = 1e5;

/// |x| ≤ [`SIN_COS_REDUCED_MAX`]; false for NaN.
#[inline(always)]
fn in_reduced_range(x: f64) -> bool {
    x.abs() <= SIN_COS_REDUCED_MAX
}

/// The kernel of [`sin_cos`] for |x| ≤ 1e5, without branches, on one angle (`f64`) or four
/// ([`F64x4`], one block of vector instructions): the quadrant is read from the bits of the
/// rounded k and applied by swapping and sign flips.
#[inline(always)]
#[allow(clippy::excessive_precision)]
pub(crate) fn sin_cos_reduced<T: SinCosLanes>(x: T) -> (T, T) {
    const PIO2_1: f64 = 1.570_796_326_734_125_614_17e0;
    const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
    const PIO2_2T: f64 = 2.022_266_248_795_950_631_54e-21;
    // Round to nearest by the 1.5·2⁵² trick: the low mantissa bits of `shifted` hold k.
    let shifted = x * std::f64::consts::FRAC_2_PI + T::splat(SIN_COS_SHIFTER);
    let k = shifted - T::splat(SIN_COS_SHIFTER);
    // r = x − k·π/2 with π/2 split so that k·PIO2_1 and k·PIO2_2 are exact.
    let r0 = x - k * PIO2_1;
    let w = k * PIO2_2;
    let r = (r0 - w) - (k * PIO2_2T - ((r0 - (r0 - w)) - w));
    let r = T::where_zero(k, x, r);
    let z = r * r;
    // Horner: c₀ + z(c₁ + z(c₂ + …)).
    let horner = |c: &[f64]| {
        let (last, rest) = c.split_last().expect("coefficients");
        rest.iter()
            .rev()
            .fold(T::splat(*last), |acc, c| T::splat(*c) + z * acc)
    };
    let s = r + r
        * z
        * horner(&[
            -1.666_666_666_666_663_243_48e-1,
            8.333_333_333_322_489_461_24e-3,
            -1.984_126_982_985_794_931_34e-4,
            2.755_731_370_707_006_767_89e-6,
            -2.505_076_025_340_686_341_95e-8,
            1.589_690_995_211_550_102_21e-10,
        ]);
    let hz = z * 0.5;
    let p = z
        * z
        * horner(&[
            4.166_666_666_666_660_190_37e-2,
            -1.388_888_888_887_410_957_49e-3,
            2.480_158_728_947_672_941_78e-5,
            -2.755_731_435_139_066_330_35e-7,
            2.087_572_321_298_174_827_90e-9,
            -1.135_964_755_778_819_482_65e-11,
        ]);
    let one = T::ONE;
    let one_minus = one - hz;
    let c = one_minus + (((one - one_minus) - hz) + p);
    T::by_quadrant(shifted, s, c)
}

/// 1.5·2⁵²: added to a value below 2⁵¹ in magnitude, it rounds it to an integer kept in
/// the low mantissa bits.
const SIN_COS_SHIFTER: f64 = 6_755_399_441_055_744.0;

/// The steps of [`sin_cos_reduced`] that read a value's bits, for one angle or four.
pub(crate) trait SinCosLanes: Real {
    /// `x` where `k` is zero, `r` elsewhere.
    fn where_zero(k: Self, x: Self, r: Self) -> Self;
    /// (sin, cos) from the kernels' values on the reduced angle and the quadrant k mod 4
    /// held in the low bits of `shifted`: odd quadrants swap sin and cos; sin changes sign
    /// in quadrants 2 and 3, cos in quadrants 1 and 2.
    fn by_quadrant(shifted: Self, s: Self, c: Self) -> (Self, Self);
}

impl SinCosLanes for f64 {
    #[inline(always)]
    fn where_zero(k: f64, x: f64, r: f64) -> f64 {
        if k == 0.0 {
            x
        } else {
            r
        }
    }

    #[inline(always)]
    fn by_quadrant(shifted: f64, s: f64, c: f64) -> (f64, f64) {
        let bits = shifted.to_bits();
        let (s1, c1) = if bits & 1 == 1 { (c, s) } else { (s, c) };
        let sin_sign = (bits & 2) << 62;
        let cos_sign = ((bits ^ (bits >> 1)) & 1) << 63;
        (
            f64::from_bits(s1.to_bits() ^ sin_sign),
            f64::from_bits(c1.to_bits() ^ cos_sign),
        )
    }
}

impl SinCosLanes for F64x4 {
    #[inline(always)]
    fn where_zero(k: F64x4, x: F64x4, r: F64x4) -> F64x4 {
        F64x4(std::array::from_fn(|l| {
            f64::where_zero(k.0[l], x.0[l], r.0[l])
        }))
    }

    #[inline(always)]
    fn by_quadrant(shifted: F64x4, s: F64x4, c: F64x4) -> (F64x4, F64x4) {
        let each = |l: usize| f64::by_quadrant(shifted.0[l], s.0[l], c.0[l]);
        (
            F64x4(std::array::from_fn(|l| each(l).0)),
            F64x4(std::array::from_fn(|l| each(l).1)),
        )
    }
}

/// sin and cos of every angle in `x`, written to `sin` and `cos` (all the same length):
/// the branch-free kernel on blocks of four angles (the last block overlaps the one before
/// it, or is padded when there are fewer than four angles), then the standard library for
/// any angle beyond its range (and for NaN).
#[inline(always)]
pub(crate) fn sin_cos_slice(x: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    let n = x.len();
    let (sin, cos) = (&mut sin[..n], &mut cos[..n]);
    let mut within = true;
    if n >= 4 {
        let mut start = 0;
        while start < n {
            let at = start.min(n - 4);
            let block = F64x4(x[at..at + 4].try_into().expect("four angles"));
            let (s, c) = sin_cos_reduced(block);
            sin[at..at + 4].copy_from_slice(&s.0);
            cos[at..at + 4].copy_from_slice(&c.0);
            within &= within_reduced_range(block);
            start += 4;
        }
    } else {
        let mut block = F64x4::ZERO;
        block.0[..n].copy_from_slice(x);
        let (s, c) = sin_cos_reduced(block);
        sin.copy_from_slice(&s.0[..n]);
        cos.copy_from_slice(&c.0[..n]);
        within &= within_reduced_range(block);
    }
    if !within {
        for i in 0..n {
            if !in_reduced_range(x[i]) {
                (sin[i], cos[i]) = x[i].sin_cos();
            }
        }
    }
}

/// Whether every lane of `x` is within [`SIN_COS_REDUCED_MAX`] (false for NaN).
#[inline(always)]
pub(crate) fn within_reduced_range(x: F64x4) -> bool {
    x.0.iter().fold(true, |all, v| all & in_reduced_range(*v))
}

#[cfg(test)]
mod tests {

    #[test]
    fn spatial_vectors_mul_add_rounds_once_with_the_fused_scalar_and_twice_without() {
        use super::{ForceT, MotionT};
        use crate::scalar::Fused;
        use nalgebra::Vector3;
        // (1 + 2⁻³⁰)(1 − 2⁻³⁰) − 1 = −2⁻⁶⁰ exactly; the product alone rounds to 1.
        let (a, s) = (1.0 + 2f64.powi(-30), 1.0 - 2f64.powi(-30));
        let v = |x: f64, y: f64, z: f64| Vector3::new(x, y, z);
        let m = MotionT::new(v(a, 2.0, -a), v(0.5, a, 3.0));
        let o = MotionT::new(v(-1.0, 1.0, 1.0), v(0.25, -1.0, -3.0));
        let plain = m.mul_add(s, &o);
        assert_eq!(plain, m * s + o);
        assert_eq!(plain.ang.x, 0.0);
        let f = |x: &Vector3<f64>| x.map(Fused);
        let fused = MotionT::new(f(&m.ang), f(&m.lin))
            .mul_add(Fused(s), &MotionT::new(f(&o.ang), f(&o.lin)));
        let expect = |x: &Vector3<f64>, y: &Vector3<f64>| {
            Vector3::new(
                x.x.mul_add(s, y.x),
                x.y.mul_add(s, y.y),
                x.z.mul_add(s, y.z),
            )
        };
        assert_eq!(fused.ang.map(|x| x.0), expect(&m.ang, &o.ang));
        assert_eq!(fused.lin.map(|x| x.0), expect(&m.lin, &o.lin));
        assert_eq!(fused.ang.x.0, -(2f64.powi(-60)));
        assert_eq!(fused.ang.z.0, 2f64.powi(-60));
        let w = ForceT::new(v(a, 0.0, 1.0), v(-a, 2.0, 0.0));
        let g = ForceT::new(v(-1.0, 0.0, 0.0), v(1.0, 0.0, 0.0));
        assert_eq!(w.mul_add(s, &g), w * s + g);
    }

    #[test]
    #[allow(clippy::approx_constant)] // the angles as URDFs write them
    fn quarter_turns_have_exact_sines_and_cosines_and_other_angles_the_usual_ones() {
        use std::f64::consts::{FRAC_PI_2, PI};
        let exact = [
            (0.0, (0.0, 1.0)),
            (FRAC_PI_2, (1.0, 0.0)),
            (-FRAC_PI_2, (-1.0, 0.0)),
            (PI, (0.0, -1.0)),
            (-PI, (0.0, -1.0)),
            (3.0 * FRAC_PI_2, (-1.0, 0.0)),
            (FRAC_PI_2 + 2e-16, (1.0, 0.0)),
            (4.0 * PI + 8e-16, (0.0, 1.0)),
        ];
        for (angle, want) in exact {
            assert_eq!(quarter_turn_sin_cos(angle), want, "{angle}");
        }
        for angle in [
            1.5708,
            1.57079632679,
            -3.14159265359,
            FRAC_PI_2 + 1e-14,
            0.3,
            -2.0,
            1e7 * FRAC_PI_2,
        ] {
            assert_eq!(quarter_turn_sin_cos(angle), angle.sin_cos(), "{angle}");
        }
        assert!(quarter_turn_sin_cos(f64::NAN).0.is_nan());
        let r = Pose::from_rpy_xyz([-FRAC_PI_2, 0.0, PI], [0.0; 3]).rot;
        assert!(r.iter().all(|x| [-1.0, 0.0, 1.0].contains(x)), "{r}");
    }

    #[test]
    fn a_pose_is_twelve_scalars_rotation_column_by_column_then_translation() {
        let p = Pose::from_rpy_xyz([0.1, -0.7, 1.3], [0.4, 0.5, -0.6]);
        let q = Pose::translation(1.0, 2.0, 3.0);
        let poses = [p, q];
        let flat = Pose::flat(&poses);
        assert_eq!(&flat[..9], p.rot.as_slice());
        assert_eq!(&flat[9..12], p.trans.as_slice());
        assert_eq!(&flat[21..], &[1.0, 2.0, 3.0]);
    }
    use super::{quarter_turn_sin_cos, sin_cos, Pose};

    #[test]
    fn sin_cos_matches_the_standard_library_to_a_few_ulps() {
        let mut x = -1e5;
        let mut worst: f64 = 0.0;
        let mut state = 0x9E37_79B9_7F4A_7C15_u64;
        for i in 0..2_000_000 {
            // Mix a sweep with pseudo-random points, dense near zero and near multiples of π/2.
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            let t = match i % 3 {
                0 => (u - 0.5) * 20.0,
                1 => (u - 0.5) * 2e5,
                _ => ((u * 64.0).round() - 32.0) * std::f64::consts::FRAC_PI_2 + (u - 0.5) * 1e-6,
            };
            x += 0.1;
            for v in [t, x, 0.0, -0.0, 1e-300, f64::MIN_POSITIVE] {
                let (s, c) = sin_cos(v);
                let (s0, c0) = v.sin_cos();
                worst = worst.max((s - s0).abs()).max((c - c0).abs());
            }
        }
        assert!(
            worst <= 4.0 * f64::EPSILON,
            "worst absolute error {worst:e}"
        );
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
        // The slice version agrees with the scalar one, also beyond the kernel's range.
        let x: Vec<f64> = (0..37)
            .map(|i| (i as f64 - 18.0) * 0.77 + if i == 5 { 3e7 } else { 0.0 })
            .collect();
        let (mut s, mut c) = (vec![0.0; 37], vec![0.0; 37]);
        super::sin_cos_slice(&x, &mut s, &mut c);
        for i in 0..37 {
            assert_eq!((s[i], c[i]), sin_cos(x[i]), "x = {}", x[i]);
        }
        for len in 0..10 {
            let (mut s, mut c) = (vec![0.0; len], vec![0.0; len]);
            let x = &x[3..3 + len]; // index 5, beyond the kernel's range, from length 3 on
            super::sin_cos_slice(x, &mut s, &mut c);
            for i in 0..len {
                assert_eq!((s[i], c[i]), sin_cos(x[i]), "length {len}, x = {}", x[i]);
            }
        }
        // Four states at once (the batched kernels' path): with a lane beyond the kernel's
        // range (the second value holds x[5]) and without.
        use crate::scalar::{F64x4, Real};
        let lanes: Vec<F64x4> = x
            .chunks_exact(4)
            .map(|c| F64x4(c.try_into().unwrap()))
            .collect();
        for values in [&lanes[..], &lanes[2..]] {
            let (mut s, mut c) = (
                vec![F64x4::ZERO; values.len()],
                vec![F64x4::ZERO; values.len()],
            );
            F64x4::sin_cos_slice(values, &mut s, &mut c);
            for (i, v) in values.iter().enumerate() {
                for l in 0..4 {
                    assert_eq!((s[i].0[l], c[i].0[l]), sin_cos(v.0[l]), "x = {}", v.0[l]);
                }
            }
        }
        let (s, c) = sin_cos(1e300);
        assert_eq!((s, c), 1e300f64.sin_cos());
    }
}

// SAFETY: each of these is repr(C) over fields that are Fusable (3-vectors, 3×3 matrices, T),
// so replacing T by Fused<T> keeps every field's offset and the size.
unsafe impl<T: crate::scalar::Fusable> crate::scalar::Fusable for PoseT<T> {
    type Fused = PoseT<T::Fused>;
}
// SAFETY: as above.
unsafe impl<T: crate::scalar::Fusable> crate::scalar::Fusable for MotionT<T> {
    type Fused = MotionT<T::Fused>;
}
// SAFETY: as above.
unsafe impl<T: crate::scalar::Fusable> crate::scalar::Fusable for ForceT<T> {
    type Fused = ForceT<T::Fused>;
}
// SAFETY: as above.
unsafe impl<T: crate::scalar::Fusable> crate::scalar::Fusable for InertiaT<T> {
    type Fused = InertiaT<T::Fused>;
}
// SAFETY: as above.
unsafe impl<T: crate::scalar::Fusable> crate::scalar::Fusable for ArticulatedInertiaT<T> {
    type Fused = ArticulatedInertiaT<T::Fused>;
}
