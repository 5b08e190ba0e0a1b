//! Fixed-size spatial algebra (Featherstone 2008, ch. 2), generic over the scalar.
//!
//! Spatial vectors are stored as pairs of 3-vectors: a [`Motion`] is (ω, v) with v the
//! velocity of the point at the frame origin, a [`Force`] is (n, f) with n the moment about
//! the frame origin. A [`Pose`] `ᵖMᶜ` (rotation R, translation p) maps child coordinates to
//! parent coordinates, x_p = R·x_c + p; its spatial actions move motions and forces between
//! the two frames without forming 6×6 matrices.
//!
//! Every type is generic over a [`Real`] scalar ([`MotionT<T>`], [`PoseT<T>`], …): `f64` for
//! one state, [`F64x4`](crate::scalar::F64x4) for four states at once. The names without
//! the `T` ([`Motion`], [`Pose`], …) are the `f64` types; [`lift`] and the `lift` methods
//! broadcast `f64` values (the robot's parameters) to another scalar.

use crate::scalar::Real;
use nalgebra::{Matrix3, Matrix4, Vector3};
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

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
    m.map(T::splat)
}

/// The cross-product matrix \[a\]ₓ, with \[a\]ₓ·b = a × b.
#[inline]
pub fn skew<T: Real>(a: &Vector3<T>) -> Matrix3<T> {
    let z = T::ZERO;
    Matrix3::new(z, -a.z, a.y, a.z, z, -a.x, -a.y, a.x, z)
}

/// A rigid transform (an element of SE(3)): rotation `rot` and translation `trans`.
#[derive(Debug, Clone, Copy, PartialEq)]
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

    pub fn rot_x(angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        Pose::new(
            Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
            Vec3::zeros(),
        )
    }

    pub fn rot_y(angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        Pose::new(
            Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
            Vec3::zeros(),
        )
    }

    pub fn rot_z(angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        Pose::new(
            Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
            Vec3::zeros(),
        )
    }

    /// The URDF convention: R = Rz(yaw)·Ry(pitch)·Rx(roll).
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

    #[inline]
    pub fn inverse(&self) -> PoseT<T> {
        let rt = self.rot.transpose();
        PoseT::new(rt, -(rt * self.trans))
    }

    /// x_p = R·x_c + p.
    #[inline]
    pub fn act_point(&self, x: &Vector3<T>) -> Vector3<T> {
        self.rot * x + self.trans
    }

    /// A motion given in the child frame, expressed in the parent frame.
    #[inline]
    pub fn act_motion(&self, m: &MotionT<T>) -> MotionT<T> {
        let ang = self.rot * m.ang;
        MotionT {
            ang,
            lin: self.rot * m.lin + self.trans.cross(&ang),
        }
    }

    /// A motion given in the parent frame, expressed in the child frame.
    #[inline]
    pub fn inv_act_motion(&self, m: &MotionT<T>) -> MotionT<T> {
        MotionT {
            ang: self.rot.tr_mul(&m.ang),
            lin: self.rot.tr_mul(&(m.lin - self.trans.cross(&m.ang))),
        }
    }

    /// A force given in the child frame, expressed in the parent frame.
    #[inline]
    pub fn act_force(&self, f: &ForceT<T>) -> ForceT<T> {
        let lin = self.rot * f.lin;
        ForceT {
            ang: self.rot * f.ang + self.trans.cross(&lin),
            lin,
        }
    }

    /// A force given in the parent frame, expressed in the child frame.
    #[inline]
    pub fn inv_act_force(&self, f: &ForceT<T>) -> ForceT<T> {
        ForceT {
            ang: self.rot.tr_mul(&(f.ang - self.trans.cross(&f.lin))),
            lin: self.rot.tr_mul(&f.lin),
        }
    }

    /// A rigid-body inertia given in the child frame, expressed in the parent frame:
    /// h' = R h + m p, I'_o = R I_o Rᵀ − m\[p\]ₓ² − (\[Rh\]ₓ\[p\]ₓ + \[p\]ₓ\[Rh\]ₓ), with
    /// \[a\]ₓ\[b\]ₓ = b aᵀ − (a·b)·1 so that only symmetric outer products are formed.
    #[inline]
    pub fn act_inertia(&self, i: &InertiaT<T>) -> InertiaT<T> {
        let r = &self.rot;
        let p = &self.trans;
        let m = i.mass;
        let a = r * i.h;
        let ri = r * i.io;
        // R I Rᵀ, upper triangle (it is symmetric).
        let row = |k: usize| Vector3::new(r[(k, 0)], r[(k, 1)], r[(k, 2)]);
        let (r0, r1, r2) = (row(0), row(1), row(2));
        let mi = |k: usize| Vector3::new(ri[(k, 0)], ri[(k, 1)], ri[(k, 2)]);
        let (m0, m1, m2) = (mi(0), mi(1), mi(2));
        let (xx, xy, xz) = (m0.dot(&r0), m0.dot(&r1), m0.dot(&r2));
        let (yy, yz, zz) = (m1.dot(&r1), m1.dot(&r2), m2.dot(&r2));
        // −m[p]² − ([a][p] + [p][a]) = −m(p pᵀ − |p|²1) − (p aᵀ + a pᵀ − 2(a·p)1)
        let diag = m * p.dot(p) + a.dot(p) * 2.0;
        let w = p * m + a * T::splat(2.0); // so that m p pᵀ + p aᵀ + a pᵀ = sym(p wᵀ) with w = m p + 2a (symmetrised)
        let s = |u: usize, v: usize| (p[u] * w[v] + p[v] * w[u]) * 0.5;
        let xx = xx - s(0, 0) + diag;
        let yy = yy - s(1, 1) + diag;
        let zz = zz - s(2, 2) + diag;
        let xy = xy - s(0, 1);
        let xz = xz - s(0, 2);
        let yz = yz - s(1, 2);
        InertiaT {
            mass: m,
            h: a + p * m,
            io: Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz),
        }
    }
}

impl<T: Real> Mul for PoseT<T> {
    type Output = PoseT<T>;
    #[inline]
    fn mul(self, rhs: PoseT<T>) -> PoseT<T> {
        &self * &rhs
    }
}

impl<T: Real> Mul<&PoseT<T>> for &PoseT<T> {
    type Output = PoseT<T>;
    /// (R₁, p₁)(R₂, p₂) = (R₁R₂, R₁p₂ + p₁), written column by column so that each column
    /// is three independent multiply-adds of R₁'s columns.
    #[inline]
    fn mul(self, rhs: &PoseT<T>) -> PoseT<T> {
        let a = &self.rot;
        let (a0, a1, a2) = (
            a.column(0).into_owned(),
            a.column(1).into_owned(),
            a.column(2).into_owned(),
        );
        let col = |v: &Vector3<T>| a0 * v.x + a1 * v.y + a2 * v.z;
        let b = &rhs.rot;
        let c0 = col(&b.column(0).into_owned());
        let c1 = col(&b.column(1).into_owned());
        let c2 = col(&b.column(2).into_owned());
        PoseT::new(
            Matrix3::from_columns(&[c0, c1, c2]),
            col(&rhs.trans) + self.trans,
        )
    }
}

/// R = cos θ·1 + sin θ·\[a\]ₓ + (1 − cos θ)·a·aᵀ, for a unit vector a.
pub fn axis_angle(axis: &Vec3, angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    axis_angle_sin_cos(axis, s, c)
}

/// [`axis_angle`] from the sine and cosine of the angle.
#[inline]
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
pub struct MotionT<T> {
    pub ang: Vector3<T>,
    pub lin: Vector3<T>,
}

/// A spatial force vector (wrench): moment `ang` about the origin, force `lin`.
#[derive(Debug, Clone, Copy, PartialEq)]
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
        }
        impl<T: Real> Default for $t<T> {
            fn default() -> Self {
                $t::ZERO
            }
        }
        impl<T: Real> Add for $t<T> {
            type Output = $t<T>;
            #[inline]
            fn add(self, o: $t<T>) -> $t<T> {
                $t::new(self.ang + o.ang, self.lin + o.lin)
            }
        }
        impl<T: Real> Sub for $t<T> {
            type Output = $t<T>;
            #[inline]
            fn sub(self, o: $t<T>) -> $t<T> {
                $t::new(self.ang - o.ang, self.lin - o.lin)
            }
        }
        impl<T: Real> AddAssign for $t<T> {
            #[inline]
            fn add_assign(&mut self, o: $t<T>) {
                self.ang += o.ang;
                self.lin += o.lin;
            }
        }
        impl<T: Real> SubAssign for $t<T> {
            #[inline]
            fn sub_assign(&mut self, o: $t<T>) {
                self.ang -= o.ang;
                self.lin -= o.lin;
            }
        }
        impl<T: Real> Neg for $t<T> {
            type Output = $t<T>;
            #[inline]
            fn neg(self) -> $t<T> {
                $t::new(-self.ang, -self.lin)
            }
        }
        impl<T: Real> Mul<T> for $t<T> {
            type Output = $t<T>;
            #[inline]
            fn mul(self, s: T) -> $t<T> {
                $t::new(self.ang * s, self.lin * s)
            }
        }
    };
}
spatial_vector_ops!(MotionT);
spatial_vector_ops!(ForceT);

impl<T: Real> MotionT<T> {
    /// The motion cross product m × m' (Featherstone's crm).
    #[inline]
    pub fn cross_motion(&self, m: &MotionT<T>) -> MotionT<T> {
        MotionT {
            ang: self.ang.cross(&m.ang),
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
        }
    }

    /// The force cross product m ×* f (Featherstone's crf).
    #[inline]
    pub fn cross_force(&self, f: &ForceT<T>) -> ForceT<T> {
        ForceT {
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
            lin: self.ang.cross(&f.lin),
        }
    }

    /// The power pairing m·f.
    #[inline]
    pub fn dot(&self, f: &ForceT<T>) -> T {
        self.ang.dot(&f.ang) + self.lin.dot(&f.lin)
    }
}

/// A rigid-body spatial inertia about the frame origin: mass m, first moment h = m·c
/// (c the centre of mass) and rotational inertia I_o = I_c − m·\[c\]ₓ² about the origin.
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

    /// The momentum I·v: (I_o·ω + h × v, m·v − h × ω).
    #[inline]
    pub fn mul_motion(&self, v: &MotionT<T>) -> ForceT<T> {
        ForceT {
            ang: self.io * v.ang + self.h.cross(&v.lin),
            lin: v.lin * self.mass - self.h.cross(&v.ang),
        }
    }

    /// Kinetic energy ½·vᵀ·I·v.
    #[inline]
    pub fn kinetic_energy(&self, v: &MotionT<T>) -> T {
        v.dot(&self.mul_motion(v)) * 0.5
    }
}

impl<T: Real> Add for InertiaT<T> {
    type Output = InertiaT<T>;
    fn add(self, o: InertiaT<T>) -> InertiaT<T> {
        InertiaT {
            mass: self.mass + o.mass,
            h: self.h + o.h,
            io: self.io + o.io,
        }
    }
}

impl<T: Real> AddAssign for InertiaT<T> {
    #[inline]
    fn add_assign(&mut self, o: InertiaT<T>) {
        self.mass += o.mass;
        self.h += o.h;
        self.io += o.io;
    }
}

/// A general symmetric 6×6 spatial inertia (an articulated-body inertia), in blocks
/// [[A, B], [Bᵀ, C]] acting on (ω, v): n = A·ω + B·v, f = Bᵀ·ω + C·v.
#[derive(Debug, Clone, Copy, PartialEq)]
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
        ArticulatedInertiaT {
            a: i.io,
            b: skew(&i.h),
            c: Matrix3::from_diagonal_element(i.mass),
        }
    }
}

impl<T: Real> ArticulatedInertiaT<T> {
    #[inline]
    pub fn mul_motion(&self, v: &MotionT<T>) -> ForceT<T> {
        ForceT {
            ang: self.a * v.ang + self.b * v.lin,
            lin: self.b.tr_mul(&v.ang) + self.c * v.lin,
        }
    }

    /// self −= u·uᵀ / d, with u read as a 6-vector (ang, lin).
    #[inline]
    pub fn sub_outer(&mut self, u: &ForceT<T>, inv_d: T) {
        let su = u.ang * inv_d;
        let sl = u.lin * inv_d;
        self.a -= su * u.ang.transpose();
        self.b -= su * u.lin.transpose();
        self.c -= sl * u.lin.transpose();
    }

    /// The largest |entry| of the blocks A and C (the scale of a pivot test), lane by lane.
    #[inline(always)]
    pub fn scale(&self) -> T {
        let mut m = T::ZERO;
        for x in self.a.iter().chain(self.c.iter()) {
            m = m.max(x.abs());
        }
        m
    }

    /// The inertia given in the child frame of `pose`, expressed in the parent frame
    /// (Xᵀ·I·X with X the parent-to-child motion transform).
    #[inline(always)]
    pub fn transformed_by(&self, pose: &PoseT<T>) -> ArticulatedInertiaT<T> {
        let r = &pose.rot;
        let t = &pose.trans;
        let a = sym_sandwich(r, &self.a);
        let b = r * self.b * r.transpose();
        let c = sym_sandwich(r, &self.c);
        // [t]ₓM column by column (t × mⱼ), and M[t]ₓ row by row (mᵢ × t).
        let tc = Matrix3::from_columns(&[
            t.cross(&c.column(0).into_owned()),
            t.cross(&c.column(1).into_owned()),
            t.cross(&c.column(2).into_owned()),
        ]);
        let right = |m: &Matrix3<T>| {
            let row = |i: usize| Vector3::new(m[(i, 0)], m[(i, 1)], m[(i, 2)]).cross(t);
            let (r0, r1, r2) = (row(0), row(1), row(2));
            Matrix3::new(r0.x, r0.y, r0.z, r1.x, r1.y, r1.z, r2.x, r2.y, r2.z)
        };
        let bt = right(&b);
        let tct = right(&tc);
        ArticulatedInertiaT {
            a: a - bt - bt.transpose() - tct,
            b: b + tc,
            c,
        }
    }
}

/// R·S·Rᵀ for a symmetric S, forming only one triangle.
#[inline]
fn sym_sandwich<T: Real>(r: &Matrix3<T>, s: &Matrix3<T>) -> Matrix3<T> {
    let m = r * s;
    let e =
        |i: usize, j: usize| m[(i, 0)] * r[(j, 0)] + m[(i, 1)] * r[(j, 1)] + m[(i, 2)] * r[(j, 2)];
    let (xx, xy, xz, yy, yz, zz) = (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2));
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}

impl<T: Real> AddAssign for ArticulatedInertiaT<T> {
    #[inline]
    fn add_assign(&mut self, o: ArticulatedInertiaT<T>) {
        self.a += o.a;
        self.b += o.b;
        self.c += o.c;
    }
}

/// sin x and cos x together, to within a couple of ulps of the correctly rounded values:
/// Cody–Waite reduction by π/2 (k = round(2x/π), r = x − kπ/2 in two parts) and the
/// minimax kernels on [−π/4, π/4] whose coefficients fdlibm publishes. Inlined in the
/// kinematics kernels, it is several times cheaper than a libm call; arguments beyond
/// |x| = 1e5 (where the two-part reduction loses accuracy) fall back to the standard library.
#[inline(always)]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if !(x.abs() <= SIN_COS_REDUCED_MAX) {
        return x.sin_cos();
    }
    sin_cos_reduced(x)
}

/// Largest |x| for which [`sin_cos_reduced`] keeps its accuracy.
pub(crate) const SIN_COS_REDUCED_MAX: f64 = 1e5;

/// The kernel of [`sin_cos`] for |x| ≤ 1e5, without branches: the quadrant is read from
/// the bits of the rounded k and applied by swapping and sign flips, so that a loop over
/// many angles vectorises.
#[inline(always)]
#[allow(clippy::excessive_precision)]
pub(crate) fn sin_cos_reduced(x: f64) -> (f64, f64) {
    const PIO2_1: f64 = 1.570_796_326_734_125_614_17e0;
    const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
    const PIO2_2T: f64 = 2.022_266_248_795_950_631_54e-21;
    // Round to nearest by the 1.5·2⁵² trick: the low mantissa bits of `shifted` hold k.
    const SHIFTER: f64 = 6_755_399_441_055_744.0;
    let shifted = x * std::f64::consts::FRAC_2_PI + SHIFTER;
    let k = shifted - SHIFTER;
    // r = x − k·π/2 with π/2 split so that k·PIO2_1 and k·PIO2_2 are exact.
    let r0 = x - k * PIO2_1;
    let w = k * PIO2_2;
    let r = (r0 - w) - (k * PIO2_2T - ((r0 - (r0 - w)) - w));
    let r = if k == 0.0 { x } else { r };
    let z = r * r;
    let s = r + r
        * z
        * (-1.666_666_666_666_663_243_48e-1
            + z * (8.333_333_333_322_489_461_24e-3
                + z * (-1.984_126_982_985_794_931_34e-4
                    + z * (2.755_731_370_707_006_767_89e-6
                        + z * (-2.505_076_025_340_686_341_95e-8
                            + z * 1.589_690_995_211_550_102_21e-10)))));
    let hz = 0.5 * z;
    let p = z
        * z
        * (4.166_666_666_666_660_190_37e-2
            + z * (-1.388_888_888_887_410_957_49e-3
                + z * (2.480_158_728_947_672_941_78e-5
                    + z * (-2.755_731_435_139_066_330_35e-7
                        + z * (2.087_572_321_298_174_827_90e-9
                            + z * -1.135_964_755_778_819_482_65e-11)))));
    let one_minus = 1.0 - hz;
    let c = one_minus + (((1.0 - one_minus) - hz) + p);
    // Quadrant k mod 4: odd quadrants swap sin and cos; sin changes sign in quadrants 2
    // and 3, cos in quadrants 1 and 2.
    let bits = shifted.to_bits();
    let (s1, c1) = if bits & 1 == 1 { (c, s) } else { (s, c) };
    let sin_sign = (bits & 2) << 62;
    let cos_sign = ((bits ^ (bits >> 1)) & 1) << 63;
    (
        f64::from_bits(s1.to_bits() ^ sin_sign),
        f64::from_bits(c1.to_bits() ^ cos_sign),
    )
}

/// sin and cos of every angle in `x`, written to `sin` and `cos` (all the same length):
/// the branch-free kernel over the whole slice (it vectorises), then the standard library
/// for any angle beyond its range (and for NaN).
#[inline(always)]
pub(crate) fn sin_cos_slice(x: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    let n = x.len();
    let (sin, cos) = (&mut sin[..n], &mut cos[..n]);
    let mut out_of_range = false;
    for i in 0..n {
        let (s, c) = sin_cos_reduced(x[i]);
        sin[i] = s;
        cos[i] = c;
        out_of_range |= !(x[i].abs() <= SIN_COS_REDUCED_MAX);
    }
    if out_of_range {
        for i in 0..n {
            if !(x[i].abs() <= SIN_COS_REDUCED_MAX) {
                (sin[i], cos[i]) = x[i].sin_cos();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::sin_cos;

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
        let (s, c) = sin_cos(1e300);
        assert_eq!((s, c), 1e300f64.sin_cos());
    }
}
