//! Joint kinematics: the kind and axis of a joint's single degree of freedom, its limits
//! and friction, and the joint-frame transforms and motion subspace the kernels use.
//!
//! Every joint i has a *joint frame*, fixed to its child body and placed at `placement` in
//! the parent body's joint frame when qᵢ = 0; the joint moves the child about (revolute) or
//! along (prismatic) the unit `axis`, given in that frame: Xᵢ(q) = placement · exp(S·q)
//! (Featherstone 2008, §4.4).

use crate::error::{Error, Result};
use crate::scalar::Real;
use crate::spatial::ops;
use crate::spatial::RotationShape;
use crate::spatial::{
    lift_mat, ArticulatedInertiaT, ForceT, Inertia, InertiaT, Mat3, Motion, MotionT, Pose, PoseT,
    Vec3,
};
use nalgebra::{Matrix3, Vector3};

/// The kind of a joint's single degree of freedom.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum JointKind {
    /// Rotation about the joint axis; q in radians.
    Revolute,
    /// Translation along the joint axis; q in metres.
    Prismatic,
}

impl JointKind {
    pub fn as_str(&self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Prismatic => "prismatic",
        }
    }

    /// Parses "revolute" (or "continuous") and "prismatic".
    pub fn parse(argument: &str, s: &str) -> Result<Self> {
        match s {
            "revolute" | "continuous" | "R" => Ok(JointKind::Revolute),
            "prismatic" | "P" => Ok(JointKind::Prismatic),
            other => Err(Error::invalid(
                argument,
                "\"revolute\" or \"prismatic\"",
                format!("{other:?}"),
            )),
        }
    }
}

/// A joint axis, with the coordinate axes singled out so that the kernels can use the
/// cheap closed forms of their rotations.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(crate) enum Axis {
    X,
    Y,
    Z,
    General(Vec3),
}

impl Axis {
    pub(super) fn classify(a: &Vec3) -> Axis {
        const TOL: f64 = 1e-14;
        if (a - Vec3::x()).amax() < TOL {
            Axis::X
        } else if (a - Vec3::y()).amax() < TOL {
            Axis::Y
        } else if (a - Vec3::z()).amax() < TOL {
            Axis::Z
        } else {
            Axis::General(*a)
        }
    }
}

/// Position, velocity and effort limits of a joint (infinite where not given).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct JointLimits {
    pub lower: f64,
    pub upper: f64,
    pub velocity: f64,
    pub effort: f64,
}

impl Default for JointLimits {
    fn default() -> Self {
        JointLimits {
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            velocity: f64::INFINITY,
            effort: f64::INFINITY,
        }
    }
}

/// Joint friction on the joint side: τ_f = −(B·q̇ + Tc(sign q̇)), with Tc = `coulomb_positive`
/// for q̇ > 0 and `coulomb_negative` (usually negative) for q̇ < 0.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Friction {
    pub viscous: f64,
    pub coulomb_positive: f64,
    pub coulomb_negative: f64,
}

impl Friction {
    /// The friction torque (opposing motion) at joint velocity `qd`.
    #[inline]
    pub fn torque(&self, qd: f64) -> f64 {
        let coulomb = if qd > 0.0 {
            self.coulomb_positive
        } else if qd < 0.0 {
            self.coulomb_negative
        } else {
            0.0
        };
        -(self.viscous * qd + coulomb)
    }
}

/// One joint of the tree and the body it carries.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    /// Unit axis in the joint frame.
    pub axis: Vec3,
    pub(crate) axis_kind: Axis,
    /// The shape of the local rotation placement · exp(S q), from `placement` and the axis
    /// (set when the robot is built; `General` is always valid).
    #[cfg_attr(feature = "serde", serde(skip))]
    pub(crate) rotation: RotationShape,
    /// Index of the parent joint (whose body this joint is mounted on); `None` for the base.
    pub parent: Option<usize>,
    /// Joint frame in the parent joint frame (or the base frame) at q = 0.
    pub placement: Pose,
    /// Inertia of the body moved by this joint (fixed-joint children merged), in the joint frame.
    pub inertia: Inertia,
    pub limits: JointLimits,
    /// The body's centre of mass and inertia about it (derived from `inertia` when built).
    pub(crate) com: Vec3,
    pub(crate) inertia_at_com: Mat3,
    /// Rotor inertia Jm on the motor side, kg·m².
    pub motor_inertia: f64,
    /// Gear ratio G (motor speed / joint speed).
    pub gear_ratio: f64,
    pub friction: Friction,
}

impl Joint {
    /// The shape of this joint's local rotation, from its placement and axis.
    pub(crate) fn rotation_shape(&self) -> RotationShape {
        let axis = match self.axis_kind {
            Axis::X => Some(0),
            Axis::Y => Some(1),
            Axis::Z => Some(2),
            Axis::General(_) => None,
        };
        RotationShape::of_joint(&self.placement.rot, self.kind == JointKind::Revolute, axis)
    }

    /// The motion subspace S (the joint's spatial axis) in the joint frame.
    #[inline]
    pub fn subspace(&self) -> Motion {
        match self.kind {
            JointKind::Revolute => Motion::new(self.axis, Vec3::zeros()),
            JointKind::Prismatic => Motion::new(Vec3::zeros(), self.axis),
        }
    }

    /// The joint axis times x, with the zero components of an axis-aligned axis left out
    /// of the arithmetic.
    #[inline(always)]
    fn axis_times<T: Real>(&self, x: T) -> Vector3<T> {
        let z = T::ZERO;
        match self.axis_kind {
            Axis::X => Vector3::new(x, z, z),
            Axis::Y => Vector3::new(z, x, z),
            Axis::Z => Vector3::new(z, z, x),
            Axis::General(a) => ops::scale_f(&a, x),
        }
    }

    /// S·x: the spatial velocity of the joint moving at rate x.
    #[inline(always)]
    pub(crate) fn subspace_times<T: Real>(&self, x: T) -> MotionT<T> {
        match self.kind {
            JointKind::Revolute => MotionT::new(self.axis_times(x), Vector3::zeros()),
            JointKind::Prismatic => MotionT::new(Vector3::zeros(), self.axis_times(x)),
        }
    }

    /// The body's inertia in the frame `pose` (the joint frame's pose in that frame), from
    /// its centre of mass c and tensor I_c: h = m c', I_o = R I_c Rᵀ + m(|c'|²·1 − c'c'ᵀ),
    /// c' = R c + p.
    #[inline(always)]
    pub(crate) fn inertia_in<T: Real>(&self, pose: &PoseT<T>) -> InertiaT<T> {
        let m = self.inertia.mass;
        let r = &pose.rot;
        let c = ops::add(&ops::mv_fx(r, &self.com), &pose.trans);
        // Rows of R·I_c (I_c symmetric, f64), dotted with the rows of R.
        let (r0, r1, r2) = (ops::row(r, 0), ops::row(r, 1), ops::row(r, 2));
        let ic = &self.inertia_at_com;
        let (m0, m1, m2) = (
            ops::sym_mv_f(ic, &r0),
            ops::sym_mv_f(ic, &r1),
            ops::sym_mv_f(ic, &r2),
        );
        let dot = |a: usize, b: usize| {
            let ma = [&m0, &m1, &m2][a];
            let rb = [&r0, &r1, &r2][b];
            ops::dot(ma, rb)
        };
        let cc = ops::dot(&c, &c);
        let mt = T::splat(m);
        let (xx, yy, zz) = (
            dot(0, 0) + mt * (cc - c.x * c.x),
            dot(1, 1) + mt * (cc - c.y * c.y),
            dot(2, 2) + mt * (cc - c.z * c.z),
        );
        let (xy, xz, yz) = (
            dot(0, 1) - mt * c.x * c.y,
            dot(0, 2) - mt * c.x * c.z,
            dot(1, 2) - mt * c.y * c.z,
        );
        InertiaT {
            mass: mt,
            h: ops::scale(&c, mt),
            io: ops::sym(xx, xy, xz, yy, yz, zz),
        }
    }

    /// The joint axis in the frame of `pose` (the joint frame's pose in it): R·a, a column
    /// of R for an axis-aligned joint.
    #[inline(always)]
    pub(crate) fn axis_in<T: Real>(&self, pose: &PoseT<T>) -> Vector3<T> {
        match self.axis_kind {
            Axis::X => ops::col(&pose.rot, 0),
            Axis::Y => ops::col(&pose.rot, 1),
            Axis::Z => ops::col(&pose.rot, 2),
            Axis::General(a) => ops::mv_fx(&pose.rot, &a),
        }
    }

    /// The motion subspace S in the frame of `pose`: (z, p × z) for a revolute joint with
    /// axis z through p, (0, z) for a prismatic one.
    #[inline(always)]
    pub(crate) fn subspace_in<T: Real>(&self, pose: &PoseT<T>) -> MotionT<T> {
        let z = self.axis_in(pose);
        match self.kind {
            JointKind::Revolute => MotionT::new(z, ops::cross(&pose.trans, &z)),
            JointKind::Prismatic => MotionT::new(Vector3::zeros(), z),
        }
    }

    /// Sᵀf: the component of a force along the joint's motion subspace.
    #[inline(always)]
    pub(crate) fn s_dot<T: Real>(&self, f: &ForceT<T>) -> T {
        match (self.kind, self.axis_kind) {
            (JointKind::Revolute, Axis::Z) => f.ang.z,
            (JointKind::Revolute, Axis::X) => f.ang.x,
            (JointKind::Revolute, Axis::Y) => f.ang.y,
            (JointKind::Revolute, Axis::General(a)) => ops::dot_f(&a, &f.ang),
            (JointKind::Prismatic, Axis::Z) => f.lin.z,
            (JointKind::Prismatic, Axis::X) => f.lin.x,
            (JointKind::Prismatic, Axis::Y) => f.lin.y,
            (JointKind::Prismatic, Axis::General(a)) => ops::dot_f(&a, &f.lin),
        }
    }

    /// [`s_dot`](Self::s_dot) of two forces, the joint's kind matched once.
    #[inline(always)]
    pub(crate) fn s_dot_pair<T: Real>(&self, f: &[ForceT<T>; 2]) -> [T; 2] {
        let [a, b] = f;
        match (self.kind, self.axis_kind) {
            (JointKind::Revolute, Axis::Z) => [a.ang.z, b.ang.z],
            (JointKind::Revolute, Axis::X) => [a.ang.x, b.ang.x],
            (JointKind::Revolute, Axis::Y) => [a.ang.y, b.ang.y],
            (JointKind::Revolute, Axis::General(u)) => {
                [ops::dot_f(&u, &a.ang), ops::dot_f(&u, &b.ang)]
            }
            (JointKind::Prismatic, Axis::Z) => [a.lin.z, b.lin.z],
            (JointKind::Prismatic, Axis::X) => [a.lin.x, b.lin.x],
            (JointKind::Prismatic, Axis::Y) => [a.lin.y, b.lin.y],
            (JointKind::Prismatic, Axis::General(u)) => {
                [ops::dot_f(&u, &a.lin), ops::dot_f(&u, &b.lin)]
            }
        }
    }

    /// v × (S·x), the velocity-product term of a joint moving at rate x.
    #[inline(always)]
    pub(crate) fn cross_s<T: Real>(&self, v: &MotionT<T>, x: T) -> MotionT<T> {
        // u × (axis·x), a function rather than a closure: a closure the compiler does not
        // inline loses the dispatched copy's CPU features.
        #[inline(always)]
        fn cross_axis<T: Real>(axis: Axis, u: &Vector3<T>, x: T) -> Vector3<T> {
            match axis {
                Axis::Z => Vector3::new(u.y * x, -u.x * x, T::ZERO),
                Axis::X => Vector3::new(T::ZERO, u.z * x, -u.y * x),
                Axis::Y => Vector3::new(-u.z * x, T::ZERO, u.x * x),
                Axis::General(a) => ops::cross(u, &ops::scale_f(&a, x)),
            }
        }
        let axis = self.axis_kind;
        match self.kind {
            JointKind::Revolute => {
                MotionT::new(cross_axis(axis, &v.ang, x), cross_axis(axis, &v.lin, x))
            }
            JointKind::Prismatic => MotionT::new(Vector3::zeros(), cross_axis(axis, &v.ang, x)),
        }
    }

    /// Reflected motor inertia G²·Jm (I_act in "Robotics, Chapter 4: Dynamic Analysis and Forces"), added to Hᵢᵢ.
    #[inline]
    pub fn armature(&self) -> f64 {
        self.gear_ratio * self.gear_ratio * self.motor_inertia
    }

    /// The joint frame at q in the parent frame: placement · exp(S·q).
    #[inline(always)]
    pub fn local_pose(&self, q: f64) -> Pose {
        let (s, c) = match self.kind {
            JointKind::Revolute => crate::spatial::sin_cos(q),
            JointKind::Prismatic => (0.0, 1.0),
        };
        self.local_pose_sin_cos(q, s, c)
    }

    /// [`Joint::local_pose`] with sin q and cos q already computed (they are unused for a
    /// prismatic joint), for any scalar.
    #[inline(always)]
    pub(crate) fn local_pose_sin_cos<T: Real>(&self, q: T, s: T, c: T) -> PoseT<T> {
        let p = &self.placement;
        let r = &p.rot;
        let col = |j: usize| ops::col(r, j);
        let trans = || {
            ops::v3(
                T::splat(p.trans.x),
                T::splat(p.trans.y),
                T::splat(p.trans.z),
            )
        };
        // placement · exp(S q): the placement's columns combined by cos q and sin q (mixed
        // f64 × state products), or the axis-angle rotation for a general axis.
        let mix = |a: &Vec3, b: &Vec3, ca: T, cb: T| {
            ops::v3(
                ops::mul_add_f(cb, b.x, ca * a.x),
                ops::mul_add_f(cb, b.y, ca * a.y),
                ops::mul_add_f(cb, b.z, ca * a.z),
            )
        };
        let lifted = |v: &Vec3| ops::v3(T::splat(v.x), T::splat(v.y), T::splat(v.z));
        let (o, z) = (T::ONE, T::ZERO);
        match (self.kind, self.rotation) {
            // An unrotated placement: the plane rotation itself, no products.
            (JointKind::Revolute, RotationShape::AboutX) => {
                PoseT::new(Matrix3::new(o, z, z, z, c, -s, z, s, c), trans())
            }
            (JointKind::Revolute, RotationShape::AboutY) => {
                PoseT::new(Matrix3::new(c, z, s, z, o, z, -s, z, c), trans())
            }
            (JointKind::Revolute, RotationShape::AboutZ) => {
                PoseT::new(Matrix3::new(c, -s, z, s, c, z, z, z, o), trans())
            }
            (JointKind::Revolute, _) => {
                let rot = match self.axis_kind {
                    Axis::Z => {
                        let (c0, c1) = (col(0), col(1));
                        ops::from_cols(
                            &mix(&c0, &c1, c, s),
                            &mix(&c1, &c0, c, -s),
                            &lifted(&col(2)),
                        )
                    }
                    Axis::X => {
                        let (c1, c2) = (col(1), col(2));
                        ops::from_cols(
                            &lifted(&col(0)),
                            &mix(&c1, &c2, c, s),
                            &mix(&c2, &c1, c, -s),
                        )
                    }
                    Axis::Y => {
                        let (c0, c2) = (col(0), col(2));
                        ops::from_cols(
                            &mix(&c0, &c2, c, -s),
                            &lifted(&col(1)),
                            &mix(&c0, &c2, s, c),
                        )
                    }
                    Axis::General(a) => ops::mm_f(r, &crate::spatial::axis_angle_sin_cos(&a, s, c)),
                };
                PoseT::new(rot, trans())
            }
            (JointKind::Prismatic, _) => PoseT::new(
                lift_mat(r),
                ops::add(&trans(), &ops::scale_f(&(r * self.axis), q)),
            ),
        }
    }
}

impl<T: Real> InertiaT<T> {
    /// I·S for the motion subspace of `joint`, S = (a, 0) for a revolute joint with axis a
    /// and (0, a) for a prismatic one: (I_o·a, −h × a) or (h × a, m·a), read off the
    /// entries for an axis-aligned joint.
    #[inline(always)]
    pub(crate) fn mul_subspace(&self, joint: &Joint) -> ForceT<T> {
        let (h, z) = (&self.h, T::ZERO);
        let m = self.mass;
        match (joint.kind, joint.axis_kind) {
            (JointKind::Revolute, Axis::X) => {
                ForceT::new(ops::col(&self.io, 0), ops::v3(z, -h.z, h.y))
            }
            (JointKind::Revolute, Axis::Y) => {
                ForceT::new(ops::col(&self.io, 1), ops::v3(h.z, z, -h.x))
            }
            (JointKind::Revolute, Axis::Z) => {
                ForceT::new(ops::col(&self.io, 2), ops::v3(-h.y, h.x, z))
            }
            (JointKind::Prismatic, Axis::X) => ForceT::new(ops::v3(z, h.z, -h.y), ops::v3(m, z, z)),
            (JointKind::Prismatic, Axis::Y) => ForceT::new(ops::v3(-h.z, z, h.x), ops::v3(z, m, z)),
            (JointKind::Prismatic, Axis::Z) => ForceT::new(ops::v3(h.y, -h.x, z), ops::v3(z, z, m)),
            (_, Axis::General(_)) => self.mul_motion(&joint.subspace_times(T::ONE)),
        }
    }
}

impl<T: Real> ArticulatedInertiaT<T> {
    /// I·S for the motion subspace of `joint`: a column (or row) of the blocks for an
    /// axis-aligned joint.
    #[inline(always)]
    pub(crate) fn mul_subspace(&self, joint: &Joint) -> ForceT<T> {
        let k = match joint.axis_kind {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
            Axis::General(_) => return self.mul_motion(&joint.subspace_times(T::ONE)),
        };
        match joint.kind {
            JointKind::Revolute => ForceT::new(ops::col(&self.a, k), ops::row(&self.b, k)),
            JointKind::Prismatic => ForceT::new(ops::col(&self.b, k), ops::col(&self.c, k)),
        }
    }
}
