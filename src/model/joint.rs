//! Joint kinematics: the kind and axis of a joint's single degree of freedom, its limits
//! and friction, and the joint-frame transforms and motion subspace the kernels use.
//!
//! Every joint i has a *joint frame*, fixed to its child body and placed at `placement` in
//! the parent body's joint frame when qᵢ = 0; the joint moves the child about (revolute) or
//! along (prismatic) the unit `axis`, given in that frame: Xᵢ(q) = placement · exp(S·q)
//! (Featherstone 2008, §4.4).

use crate::error::{Error, Result};
use crate::scalar::Real;
use crate::spatial::{
    lift, lift_mat, ArticulatedInertiaT, ForceT, Inertia, InertiaT, Mat3, Motion, MotionT, Pose,
    PoseT, Vec3,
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
            Axis::General(a) => lift::<T>(&a) * x,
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
        let c = pose.act_point(&lift(&self.com));
        let r = &pose.rot;
        let ri = r * lift_mat::<T>(&self.inertia_at_com);
        let dot = |a: usize, b: usize| {
            ri[(a, 0)] * r[(b, 0)] + ri[(a, 1)] * r[(b, 1)] + ri[(a, 2)] * r[(b, 2)]
        };
        let cc = c.dot(&c);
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
            h: c * mt,
            io: Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz),
        }
    }

    /// The joint axis in the frame of `pose` (the joint frame's pose in it): R·a, a column
    /// of R for an axis-aligned joint.
    #[inline(always)]
    pub(crate) fn axis_in<T: Real>(&self, pose: &PoseT<T>) -> Vector3<T> {
        match self.axis_kind {
            Axis::X => pose.rot.column(0).into_owned(),
            Axis::Y => pose.rot.column(1).into_owned(),
            Axis::Z => pose.rot.column(2).into_owned(),
            Axis::General(a) => pose.rot * lift::<T>(&a),
        }
    }

    /// The motion subspace S in the frame of `pose`: (z, p × z) for a revolute joint with
    /// axis z through p, (0, z) for a prismatic one.
    #[inline(always)]
    pub(crate) fn subspace_in<T: Real>(&self, pose: &PoseT<T>) -> MotionT<T> {
        let z = self.axis_in(pose);
        match self.kind {
            JointKind::Revolute => MotionT::new(z, pose.trans.cross(&z)),
            JointKind::Prismatic => MotionT::new(Vector3::zeros(), z),
        }
    }

    /// Sᵀf: the component of a force along the joint's motion subspace.
    #[inline]
    pub(crate) fn s_dot<T: Real>(&self, f: &ForceT<T>) -> T {
        match (self.kind, self.axis_kind) {
            (JointKind::Revolute, Axis::Z) => f.ang.z,
            (JointKind::Revolute, Axis::X) => f.ang.x,
            (JointKind::Revolute, Axis::Y) => f.ang.y,
            (JointKind::Revolute, Axis::General(a)) => lift::<T>(&a).dot(&f.ang),
            (JointKind::Prismatic, Axis::Z) => f.lin.z,
            (JointKind::Prismatic, Axis::X) => f.lin.x,
            (JointKind::Prismatic, Axis::Y) => f.lin.y,
            (JointKind::Prismatic, Axis::General(a)) => lift::<T>(&a).dot(&f.lin),
        }
    }

    /// v × (S·x), the velocity-product term of a joint moving at rate x.
    #[inline(always)]
    pub(crate) fn cross_s<T: Real>(&self, v: &MotionT<T>, x: T) -> MotionT<T> {
        let cross_axis = |u: &Vector3<T>| -> Vector3<T> {
            match self.axis_kind {
                Axis::Z => Vector3::new(u.y * x, -u.x * x, T::ZERO),
                Axis::X => Vector3::new(T::ZERO, u.z * x, -u.y * x),
                Axis::Y => Vector3::new(-u.z * x, T::ZERO, u.x * x),
                Axis::General(a) => u.cross(&(lift::<T>(&a) * x)),
            }
        };
        match self.kind {
            JointKind::Revolute => MotionT::new(cross_axis(&v.ang), cross_axis(&v.lin)),
            JointKind::Prismatic => MotionT::new(Vector3::zeros(), cross_axis(&v.ang)),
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
        let col = |j: usize| lift::<T>(&r.column(j).into_owned());
        match self.kind {
            JointKind::Revolute => {
                let rot = match self.axis_kind {
                    Axis::Z => {
                        let (c0, c1) = (col(0), col(1));
                        Matrix3::from_columns(&[c0 * c + c1 * s, c1 * c - c0 * s, col(2)])
                    }
                    Axis::X => {
                        let (c1, c2) = (col(1), col(2));
                        Matrix3::from_columns(&[col(0), c1 * c + c2 * s, c2 * c - c1 * s])
                    }
                    Axis::Y => {
                        let (c0, c2) = (col(0), col(2));
                        Matrix3::from_columns(&[c0 * c - c2 * s, col(1), c0 * s + c2 * c])
                    }
                    Axis::General(a) => {
                        lift_mat::<T>(r) * crate::spatial::axis_angle_sin_cos(&a, s, c)
                    }
                };
                PoseT::new(rot, lift(&p.trans))
            }
            JointKind::Prismatic => PoseT::new(
                lift_mat(r),
                lift::<T>(&p.trans) + lift_mat::<T>(r) * (lift::<T>(&self.axis) * q),
            ),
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
            JointKind::Revolute => ForceT::new(
                self.a.column(k).into_owned(),
                Vector3::new(self.b[(k, 0)], self.b[(k, 1)], self.b[(k, 2)]),
            ),
            JointKind::Prismatic => {
                ForceT::new(self.b.column(k).into_owned(), self.c.column(k).into_owned())
            }
        }
    }
}
