//! Spatial algebra on lanes: the types of [`crate::spatial`] with every scalar an
//! [`F64x4`], so that one call moves four states. Robot parameters (placements, axes,
//! inertias) stay plain f64 and are broadcast where they meet a lane quantity.

use super::simd::{each_lane, F64x4};
use crate::model::{Axis, Joint, JointKind};
use crate::spatial::{Inertia, Mat3, Vec3};
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

/// `[f(0), f(1), f(2)]`, written out so that it always inlines.
#[inline(always)]
fn each_column<T>(f: impl Fn(usize) -> T) -> [T; 3] {
    [f(0), f(1), f(2)]
}

/// A 3-vector of lanes.
#[derive(Debug, Clone, Copy, Default)]
pub struct V3 {
    pub x: F64x4,
    pub y: F64x4,
    pub z: F64x4,
}

impl V3 {
    pub const ZERO: V3 = V3 {
        x: F64x4::ZERO,
        y: F64x4::ZERO,
        z: F64x4::ZERO,
    };

    #[inline(always)]
    pub fn new(x: F64x4, y: F64x4, z: F64x4) -> V3 {
        V3 { x, y, z }
    }

    #[inline(always)]
    pub fn splat(v: &Vec3) -> V3 {
        V3::new(F64x4::splat(v.x), F64x4::splat(v.y), F64x4::splat(v.z))
    }

    /// The constant vector `v` scaled lane by lane by `s`.
    #[inline(always)]
    pub fn scaled(v: &Vec3, s: F64x4) -> V3 {
        V3::new(s * v.x, s * v.y, s * v.z)
    }

    #[inline(always)]
    pub fn get(&self, k: usize) -> F64x4 {
        match k {
            0 => self.x,
            1 => self.y,
            _ => self.z,
        }
    }

    #[inline(always)]
    pub fn dot(&self, o: &V3) -> F64x4 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    #[inline(always)]
    pub fn dot_const(&self, o: &Vec3) -> F64x4 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    #[inline(always)]
    pub fn cross(&self, o: &V3) -> V3 {
        V3::new(
            self.y * o.z - self.z * o.y,
            self.z * o.x - self.x * o.z,
            self.x * o.y - self.y * o.x,
        )
    }

    /// c × v for a constant c.
    #[inline(always)]
    pub fn const_cross(c: &Vec3, v: &V3) -> V3 {
        V3::new(
            v.z * c.y - v.y * c.z,
            v.x * c.z - v.z * c.x,
            v.y * c.x - v.x * c.y,
        )
    }

    /// Lane-wise max of |x|, |y|, |z|.
    #[inline(always)]
    pub fn abs_max(&self) -> F64x4 {
        F64x4(each_lane(|k| {
            self.x.0[k]
                .abs()
                .max(self.y.0[k].abs())
                .max(self.z.0[k].abs())
        }))
    }
}

impl Add for V3 {
    type Output = V3;
    #[inline(always)]
    fn add(self, o: V3) -> V3 {
        V3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}
impl Sub for V3 {
    type Output = V3;
    #[inline(always)]
    fn sub(self, o: V3) -> V3 {
        V3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}
impl Neg for V3 {
    type Output = V3;
    #[inline(always)]
    fn neg(self) -> V3 {
        V3::new(-self.x, -self.y, -self.z)
    }
}
impl Mul<F64x4> for V3 {
    type Output = V3;
    #[inline(always)]
    fn mul(self, s: F64x4) -> V3 {
        V3::new(self.x * s, self.y * s, self.z * s)
    }
}
impl Mul<f64> for V3 {
    type Output = V3;
    #[inline(always)]
    fn mul(self, s: f64) -> V3 {
        V3::new(self.x * s, self.y * s, self.z * s)
    }
}
impl AddAssign for V3 {
    #[inline(always)]
    fn add_assign(&mut self, o: V3) {
        *self = *self + o;
    }
}
impl SubAssign for V3 {
    #[inline(always)]
    fn sub_assign(&mut self, o: V3) {
        *self = *self - o;
    }
}

/// m·v for a constant matrix m.
#[inline(always)]
pub fn const_mul(m: &Mat3, v: &V3) -> V3 {
    V3::new(
        v.x * m[(0, 0)] + v.y * m[(0, 1)] + v.z * m[(0, 2)],
        v.x * m[(1, 0)] + v.y * m[(1, 1)] + v.z * m[(1, 2)],
        v.x * m[(2, 0)] + v.y * m[(2, 1)] + v.z * m[(2, 2)],
    )
}

/// A 3×3 matrix of lanes, by columns.
#[derive(Debug, Clone, Copy, Default)]
pub struct M3 {
    pub c: [V3; 3],
}

impl M3 {
    #[inline(always)]
    pub fn splat(m: &Mat3) -> M3 {
        M3 {
            c: each_column(|j| V3::splat(&m.column(j).into_owned())),
        }
    }

    #[inline(always)]
    pub fn mul_v(&self, v: &V3) -> V3 {
        self.c[0] * v.x + self.c[1] * v.y + self.c[2] * v.z
    }

    /// selfᵀ·v.
    #[inline(always)]
    pub fn tr_mul_v(&self, v: &V3) -> V3 {
        V3::new(self.c[0].dot(v), self.c[1].dot(v), self.c[2].dot(v))
    }

    #[inline(always)]
    pub fn mul_m(&self, o: &M3) -> M3 {
        M3 {
            c: [
                self.mul_v(&o.c[0]),
                self.mul_v(&o.c[1]),
                self.mul_v(&o.c[2]),
            ],
        }
    }

    /// self·oᵀ.
    #[inline(always)]
    pub fn mul_tr(&self, o: &M3) -> M3 {
        M3 {
            c: each_column(|j| {
                self.c[0] * o.c[0].get(j) + self.c[1] * o.c[1].get(j) + self.c[2] * o.c[2].get(j)
            }),
        }
    }

    /// self·oᵀ when the product is known to be symmetric (R·S·Rᵀ with S symmetric): the
    /// upper triangle is computed and mirrored.
    #[inline(always)]
    pub fn mul_tr_symmetric(&self, o: &M3) -> M3 {
        let e = |i: usize, j: usize| {
            self.c[0].get(i) * o.c[0].get(j)
                + self.c[1].get(i) * o.c[1].get(j)
                + self.c[2].get(i) * o.c[2].get(j)
        };
        let (xx, xy, xz, yy, yz, zz) = (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2));
        M3 {
            c: [
                V3::new(xx, xy, xz),
                V3::new(xy, yy, yz),
                V3::new(xz, yz, zz),
            ],
        }
    }

    /// m·self for a constant m.
    #[inline(always)]
    pub fn const_mul_m(m: &Mat3, r: &M3) -> M3 {
        M3 {
            c: each_column(|j| const_mul(m, &r.c[j])),
        }
    }

    #[inline(always)]
    pub fn transpose(&self) -> M3 {
        let row = |i: usize| V3::new(self.c[0].get(i), self.c[1].get(i), self.c[2].get(i));
        M3 {
            c: [row(0), row(1), row(2)],
        }
    }

    /// [t]ₓ·self, column by column.
    #[inline(always)]
    pub fn cross_left(&self, t: &V3) -> M3 {
        M3 {
            c: each_column(|j| t.cross(&self.c[j])),
        }
    }

    /// self·[t]ₓ: column j is self·(t × eⱼ).
    #[inline(always)]
    pub fn cross_right(&self, t: &V3) -> M3 {
        let c = &self.c;
        M3 {
            c: [
                c[1] * t.z - c[2] * t.y,
                c[2] * t.x - c[0] * t.z,
                c[0] * t.y - c[1] * t.x,
            ],
        }
    }

    #[inline(always)]
    pub fn abs_max(&self) -> F64x4 {
        let (a, b, c) = (
            self.c[0].abs_max(),
            self.c[1].abs_max(),
            self.c[2].abs_max(),
        );
        F64x4(each_lane(|k| a.0[k].max(b.0[k]).max(c.0[k])))
    }
}

impl Add for M3 {
    type Output = M3;
    #[inline(always)]
    fn add(self, o: M3) -> M3 {
        M3 {
            c: each_column(|j| self.c[j] + o.c[j]),
        }
    }
}
impl Sub for M3 {
    type Output = M3;
    #[inline(always)]
    fn sub(self, o: M3) -> M3 {
        M3 {
            c: each_column(|j| self.c[j] - o.c[j]),
        }
    }
}
impl AddAssign for M3 {
    #[inline(always)]
    fn add_assign(&mut self, o: M3) {
        *self = *self + o;
    }
}

/// A rigid transform per lane: x_p = R·x_c + p.
#[derive(Debug, Clone, Copy, Default)]
pub struct Pose4 {
    pub rot: M3,
    pub trans: V3,
}

impl Pose4 {
    #[inline(always)]
    pub fn mul(&self, o: &Pose4) -> Pose4 {
        Pose4 {
            rot: self.rot.mul_m(&o.rot),
            trans: self.rot.mul_v(&o.trans) + self.trans,
        }
    }

    #[inline(always)]
    pub fn act_point(&self, x: &Vec3) -> V3 {
        self.rot.c[0] * F64x4::splat(x.x)
            + self.rot.c[1] * F64x4::splat(x.y)
            + self.rot.c[2] * F64x4::splat(x.z)
            + self.trans
    }

    /// A motion in the parent frame, expressed in the child frame.
    #[inline(always)]
    pub fn inv_act_motion(&self, m: &Motion4) -> Motion4 {
        Motion4 {
            ang: self.rot.tr_mul_v(&m.ang),
            lin: self.rot.tr_mul_v(&(m.lin - self.trans.cross(&m.ang))),
        }
    }

    /// A force in the child frame, expressed in the parent frame.
    #[inline(always)]
    pub fn act_force(&self, f: &Force4) -> Force4 {
        let lin = self.rot.mul_v(&f.lin);
        Force4 {
            ang: self.rot.mul_v(&f.ang) + self.trans.cross(&lin),
            lin,
        }
    }
}

/// A spatial motion per lane: (ω, v).
#[derive(Debug, Clone, Copy, Default)]
pub struct Motion4 {
    pub ang: V3,
    pub lin: V3,
}

/// A spatial force per lane: (n, f).
#[derive(Debug, Clone, Copy, Default)]
pub struct Force4 {
    pub ang: V3,
    pub lin: V3,
}

macro_rules! spatial_lane_ops {
    ($t:ident) => {
        impl Add for $t {
            type Output = $t;
            #[inline(always)]
            fn add(self, o: $t) -> $t {
                $t {
                    ang: self.ang + o.ang,
                    lin: self.lin + o.lin,
                }
            }
        }
        impl AddAssign for $t {
            #[inline(always)]
            fn add_assign(&mut self, o: $t) {
                *self = *self + o;
            }
        }
        impl Mul<F64x4> for $t {
            type Output = $t;
            #[inline(always)]
            fn mul(self, s: F64x4) -> $t {
                $t {
                    ang: self.ang * s,
                    lin: self.lin * s,
                }
            }
        }
    };
}
spatial_lane_ops!(Motion4);
spatial_lane_ops!(Force4);

impl Motion4 {
    pub const ZERO: Motion4 = Motion4 {
        ang: V3::ZERO,
        lin: V3::ZERO,
    };

    /// m ×* f (Featherstone's crf) applied to a force.
    #[inline(always)]
    pub fn cross_force(&self, f: &Force4) -> Force4 {
        Force4 {
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
            lin: self.ang.cross(&f.lin),
        }
    }

    #[inline(always)]
    pub fn dot(&self, f: &Force4) -> F64x4 {
        self.ang.dot(&f.ang) + self.lin.dot(&f.lin)
    }
}

/// A constant rigid-body inertia (mass, h = m·c, I about the origin) times a lane motion.
#[inline(always)]
pub fn inertia_mul(i: &Inertia, v: &Motion4) -> Force4 {
    Force4 {
        ang: const_mul(&i.io, &v.ang) + V3::const_cross(&i.h, &v.lin),
        lin: v.lin * F64x4::splat(i.mass) - V3::const_cross(&i.h, &v.ang),
    }
}

/// A rigid-body inertia per lane (mass shared: it does not depend on the state), with the
/// symmetric rotational part about the origin as its six distinct entries.
#[derive(Debug, Clone, Copy, Default)]
pub struct Inertia4 {
    pub mass: f64,
    pub h: V3,
    /// xx, xy, xz, yy, yz, zz.
    pub io: [F64x4; 6],
}

impl Inertia4 {
    pub const ZERO: Inertia4 = Inertia4 {
        mass: 0.0,
        h: V3::ZERO,
        io: [F64x4::ZERO; 6],
    };

    #[inline(always)]
    pub fn mul_motion(&self, v: &Motion4) -> Force4 {
        let [xx, xy, xz, yy, yz, zz] = self.io;
        let w = &v.ang;
        Force4 {
            ang: V3::new(
                xx * w.x + xy * w.y + xz * w.z,
                xy * w.x + yy * w.y + yz * w.z,
                xz * w.x + yz * w.y + zz * w.z,
            ) + self.h.cross(&v.lin),
            lin: v.lin * F64x4::splat(self.mass) - self.h.cross(&v.ang),
        }
    }
}

impl AddAssign for Inertia4 {
    #[inline(always)]
    fn add_assign(&mut self, o: Inertia4) {
        self.mass += o.mass;
        self.h += o.h;
        for k in 0..6 {
            self.io[k] += o.io[k];
        }
    }
}

/// An articulated-body inertia per lane, in blocks [[A, B], [Bᵀ, C]].
#[derive(Debug, Clone, Copy, Default)]
pub struct Articulated4 {
    pub a: M3,
    pub b: M3,
    pub c: M3,
}

impl Articulated4 {
    #[inline(always)]
    pub fn from_inertia(i: &Inertia) -> Articulated4 {
        Articulated4 {
            a: M3::splat(&i.io),
            b: M3::splat(&crate::spatial::skew(&i.h)),
            c: M3::splat(&Mat3::from_diagonal_element(i.mass)),
        }
    }

    #[inline(always)]
    pub fn mul_motion(&self, v: &Motion4) -> Force4 {
        Force4 {
            ang: self.a.mul_v(&v.ang) + self.b.mul_v(&v.lin),
            lin: self.b.tr_mul_v(&v.ang) + self.c.mul_v(&v.lin),
        }
    }

    /// self −= u·uᵀ/d, u read as the 6-vector (ang, lin).
    #[inline(always)]
    pub fn sub_outer(&mut self, u: &Force4, inv_d: F64x4) {
        let su = u.ang * inv_d;
        let sl = u.lin * inv_d;
        for j in 0..3 {
            self.a.c[j] -= su * u.ang.get(j);
            self.b.c[j] -= su * u.lin.get(j);
            self.c.c[j] -= sl * u.lin.get(j);
        }
    }

    /// The inertia given in the child frame of `pose`, expressed in the parent frame.
    #[inline(always)]
    pub fn transformed_by(&self, pose: &Pose4) -> Articulated4 {
        let r = &pose.rot;
        let t = &pose.trans;
        let a = r.mul_m(&self.a).mul_tr_symmetric(r);
        let b = r.mul_m(&self.b).mul_tr(r);
        let c = r.mul_m(&self.c).mul_tr_symmetric(r);
        let tc = c.cross_left(t);
        let bt = b.cross_right(t);
        let tct = tc.cross_right(t);
        Articulated4 {
            a: a - bt - bt.transpose() - tct,
            b: b + tc,
            c,
        }
    }

    /// I·S for the joint's motion subspace.
    #[inline(always)]
    pub fn mul_subspace(&self, joint: &Joint) -> Force4 {
        let k = match joint.axis_kind {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
            Axis::General(_) => {
                return self.mul_motion(&subspace_times(joint, F64x4::splat(1.0)));
            }
        };
        match joint.kind {
            JointKind::Revolute => Force4 {
                ang: self.a.c[k],
                lin: V3::new(self.b.c[0].get(k), self.b.c[1].get(k), self.b.c[2].get(k)),
            },
            JointKind::Prismatic => Force4 {
                ang: self.b.c[k],
                lin: self.c.c[k],
            },
        }
    }

    /// Lane-wise max |entry| of A and C (the scale of the pivot test).
    #[inline(always)]
    pub fn scale(&self) -> F64x4 {
        let (a, c) = (self.a.abs_max(), self.c.abs_max());
        F64x4(each_lane(|k| a.0[k].max(c.0[k])))
    }
}

impl AddAssign for Articulated4 {
    #[inline(always)]
    fn add_assign(&mut self, o: Articulated4) {
        self.a += o.a;
        self.b += o.b;
        self.c += o.c;
    }
}

/// The joint axis times x, as a lane vector (axis-aligned axes fill one component).
#[inline(always)]
fn axis_times(joint: &Joint, x: F64x4) -> V3 {
    let z = F64x4::ZERO;
    match joint.axis_kind {
        Axis::X => V3::new(x, z, z),
        Axis::Y => V3::new(z, x, z),
        Axis::Z => V3::new(z, z, x),
        Axis::General(a) => V3::scaled(&a, x),
    }
}

/// S·x.
#[inline(always)]
pub fn subspace_times(joint: &Joint, x: F64x4) -> Motion4 {
    match joint.kind {
        JointKind::Revolute => Motion4 {
            ang: axis_times(joint, x),
            lin: V3::ZERO,
        },
        JointKind::Prismatic => Motion4 {
            ang: V3::ZERO,
            lin: axis_times(joint, x),
        },
    }
}

/// Sᵀ·f.
#[inline(always)]
pub fn subspace_dot(joint: &Joint, f: &Force4) -> F64x4 {
    let part = match joint.kind {
        JointKind::Revolute => &f.ang,
        JointKind::Prismatic => &f.lin,
    };
    match joint.axis_kind {
        Axis::X => part.x,
        Axis::Y => part.y,
        Axis::Z => part.z,
        Axis::General(a) => part.dot_const(&a),
    }
}

/// v × (S·x), the velocity-product term.
#[inline(always)]
pub fn cross_subspace(joint: &Joint, v: &Motion4, x: F64x4) -> Motion4 {
    let s = axis_times(joint, x);
    match joint.kind {
        JointKind::Revolute => Motion4 {
            ang: v.ang.cross(&s),
            lin: v.lin.cross(&s),
        },
        JointKind::Prismatic => Motion4 {
            ang: V3::ZERO,
            lin: v.ang.cross(&s),
        },
    }
}

/// The motion subspace S in the frame of `pose`: (z, p × z) for a revolute joint with axis
/// z through p, (0, z) for a prismatic one.
#[inline(always)]
pub fn subspace_in(joint: &Joint, pose: &Pose4) -> Motion4 {
    let z = match joint.axis_kind {
        Axis::X => pose.rot.c[0],
        Axis::Y => pose.rot.c[1],
        Axis::Z => pose.rot.c[2],
        Axis::General(a) => pose.rot.mul_v(&V3::splat(&a)),
    };
    match joint.kind {
        JointKind::Revolute => Motion4 {
            ang: z,
            lin: pose.trans.cross(&z),
        },
        JointKind::Prismatic => Motion4 {
            ang: V3::ZERO,
            lin: z,
        },
    }
}

/// The joint frame at q in its parent's frame, placement · exp(S·q), from sin q and cos q.
#[inline(always)]
pub fn local_pose(joint: &Joint, q: F64x4, s: F64x4, c: F64x4) -> Pose4 {
    let p = &joint.placement;
    let col = |j: usize| -> Vec3 { p.rot.column(j).into_owned() };
    match joint.kind {
        JointKind::Revolute => {
            let (c0, c1, c2) = (col(0), col(1), col(2));
            let rot = match joint.axis_kind {
                Axis::Z => M3 {
                    c: [
                        V3::scaled(&c0, c) + V3::scaled(&c1, s),
                        V3::scaled(&c1, c) - V3::scaled(&c0, s),
                        V3::splat(&c2),
                    ],
                },
                Axis::X => M3 {
                    c: [
                        V3::splat(&c0),
                        V3::scaled(&c1, c) + V3::scaled(&c2, s),
                        V3::scaled(&c2, c) - V3::scaled(&c1, s),
                    ],
                },
                Axis::Y => M3 {
                    c: [
                        V3::scaled(&c0, c) - V3::scaled(&c2, s),
                        V3::splat(&c1),
                        V3::scaled(&c0, s) + V3::scaled(&c2, c),
                    ],
                },
                Axis::General(a) => {
                    // Rodrigues: column j of R is c·eⱼ + s·(a × eⱼ) + (1 − c)·aⱼ·a.
                    let k = F64x4::splat(1.0) - c;
                    let e = [Vec3::x(), Vec3::y(), Vec3::z()];
                    let r = M3 {
                        c: each_column(|j| {
                            V3::scaled(&e[j], c)
                                + V3::scaled(&a.cross(&e[j]), s)
                                + V3::scaled(&a, k * a[j])
                        }),
                    };
                    M3::const_mul_m(&p.rot, &r)
                }
            };
            Pose4 {
                rot,
                trans: V3::splat(&p.trans),
            }
        }
        JointKind::Prismatic => Pose4 {
            rot: M3::splat(&p.rot),
            trans: V3::splat(&p.trans) + V3::scaled(&(p.rot * joint.axis), q),
        },
    }
}

/// The body's inertia in the frame of `pose` (the joint frame's pose in it), from its
/// centre of mass c and tensor I_c: h = m c', I_o = R I_c Rᵀ + m(|c'|²·1 − c'c'ᵀ).
#[inline(always)]
pub fn inertia_in(joint: &Joint, pose: &Pose4) -> Inertia4 {
    let m = joint.inertia.mass;
    let c = pose.act_point(&joint.com);
    let r = &pose.rot;
    let ri = M3::const_mul_m_right(r, &joint.inertia_at_com);
    let dot = |a: usize, b: usize| {
        ri.c[0].get(a) * r.c[0].get(b)
            + ri.c[1].get(a) * r.c[1].get(b)
            + ri.c[2].get(a) * r.c[2].get(b)
    };
    let cc = c.dot(&c);
    let mm = F64x4::splat(m);
    Inertia4 {
        mass: m,
        h: c * mm,
        io: [
            dot(0, 0) + mm * (cc - c.x * c.x),
            dot(0, 1) - mm * c.x * c.y,
            dot(0, 2) - mm * c.x * c.z,
            dot(1, 1) + mm * (cc - c.y * c.y),
            dot(1, 2) - mm * c.y * c.z,
            dot(2, 2) + mm * (cc - c.z * c.z),
        ],
    }
}

impl M3 {
    /// self·m for a constant m: column j is Σₖ selfₖ·m[k, j].
    #[inline(always)]
    pub fn const_mul_m_right(&self, m: &Mat3) -> M3 {
        M3 {
            c: each_column(|j| {
                self.c[0] * m[(0, j)] + self.c[1] * m[(1, j)] + self.c[2] * m[(2, j)]
            }),
        }
    }
}
