//! The robot model: a kinematic tree of one-degree-of-freedom joints with rigid bodies.
//!
//! A [`Robot`] holds constants only (topology, joint placements and axes, inertias, drive
//! parameters, gravity); algorithms write into a separate [`crate::Workspace`]. The model
//! is immutable once built, `Send + Sync`, and cheap to share between threads.
//!
//! Frames: every joint i has a *joint frame*, fixed to its child body and placed at
//! `placement` in the parent body's joint frame when qᵢ = 0; the joint moves the child
//! about (revolute) or along (prismatic) the unit `axis`, given in that frame. Body i's
//! inertia is expressed in joint frame i. *Links* are named frames fixed to a body (or to
//! the base): a DH link frame, a URDF link, the tool.

use crate::error::{check_finite, Error, Result};
use crate::spatial::{Force, Inertia, Mat3, Motion, Pose, Vec3};

/// The kind of a joint's single degree of freedom.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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
pub(crate) enum Axis {
    X,
    Y,
    Z,
    General(Vec3),
}

impl Axis {
    fn classify(a: &Vec3) -> Axis {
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

    /// The body's inertia in the frame `pose` (the joint frame's pose in that frame), from
    /// its centre of mass c and tensor I_c: h = m c', I_o = R I_c Rᵀ + m(|c'|²·1 − c'c'ᵀ),
    /// c' = R c + p.
    #[inline]
    pub(crate) fn inertia_in(&self, pose: &Pose) -> Inertia {
        let m = self.inertia.mass;
        let c = pose.act_point(&self.com);
        let r = &pose.rot;
        let ri = r * self.inertia_at_com;
        let dot = |a: usize, b: usize| {
            ri[(a, 0)] * r[(b, 0)] + ri[(a, 1)] * r[(b, 1)] + ri[(a, 2)] * r[(b, 2)]
        };
        let cc = c.dot(&c);
        let (xx, yy, zz) = (
            dot(0, 0) + m * (cc - c.x * c.x),
            dot(1, 1) + m * (cc - c.y * c.y),
            dot(2, 2) + m * (cc - c.z * c.z),
        );
        let (xy, xz, yz) = (
            dot(0, 1) - m * c.x * c.y,
            dot(0, 2) - m * c.x * c.z,
            dot(1, 2) - m * c.y * c.z,
        );
        Inertia {
            mass: m,
            h: m * c,
            io: Mat3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz),
        }
    }

    /// The joint axis in the frame of `pose` (the joint frame's pose in it): R·a, a column
    /// of R for an axis-aligned joint.
    #[inline(always)]
    pub(crate) fn axis_in(&self, pose: &Pose) -> Vec3 {
        match self.axis_kind {
            Axis::X => pose.rot.column(0).into_owned(),
            Axis::Y => pose.rot.column(1).into_owned(),
            Axis::Z => pose.rot.column(2).into_owned(),
            Axis::General(a) => pose.rot * a,
        }
    }

    /// The motion subspace S in the frame of `pose`: (z, p × z) for a revolute joint with
    /// axis z through p, (0, z) for a prismatic one.
    #[inline(always)]
    pub(crate) fn subspace_in(&self, pose: &Pose) -> Motion {
        let z = self.axis_in(pose);
        match self.kind {
            JointKind::Revolute => Motion::new(z, pose.trans.cross(&z)),
            JointKind::Prismatic => Motion::new(Vec3::zeros(), z),
        }
    }

    /// Sᵀf: the component of a force along the joint's motion subspace.
    #[inline]
    pub(crate) fn s_dot(&self, f: &Force) -> f64 {
        match (self.kind, self.axis_kind) {
            (JointKind::Revolute, Axis::Z) => f.ang.z,
            (JointKind::Revolute, Axis::X) => f.ang.x,
            (JointKind::Revolute, Axis::Y) => f.ang.y,
            (JointKind::Revolute, Axis::General(a)) => a.dot(&f.ang),
            (JointKind::Prismatic, Axis::Z) => f.lin.z,
            (JointKind::Prismatic, Axis::X) => f.lin.x,
            (JointKind::Prismatic, Axis::Y) => f.lin.y,
            (JointKind::Prismatic, Axis::General(a)) => a.dot(&f.lin),
        }
    }

    /// v × (S·x), the velocity-product term of a joint moving at rate x.
    #[inline]
    pub(crate) fn cross_s(&self, v: &Motion, x: f64) -> Motion {
        let cross_axis = |u: &Vec3| -> Vec3 {
            match self.axis_kind {
                Axis::Z => Vec3::new(u.y * x, -u.x * x, 0.0),
                Axis::X => Vec3::new(0.0, u.z * x, -u.y * x),
                Axis::Y => Vec3::new(-u.z * x, 0.0, u.x * x),
                Axis::General(a) => u.cross(&(a * x)),
            }
        };
        match self.kind {
            JointKind::Revolute => Motion::new(cross_axis(&v.ang), cross_axis(&v.lin)),
            JointKind::Prismatic => Motion::new(Vec3::zeros(), cross_axis(&v.ang)),
        }
    }

    /// Reflected motor inertia G²·Jm (the seed's I_act), added to Hᵢᵢ.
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
    /// prismatic joint).
    #[inline(always)]
    pub(crate) fn local_pose_sin_cos(&self, q: f64, s: f64, c: f64) -> Pose {
        let p = &self.placement;
        match self.kind {
            JointKind::Revolute => {
                let r = &p.rot;
                let rot = match self.axis_kind {
                    Axis::Z => {
                        let (c0, c1) = (r.column(0), r.column(1));
                        Mat3::from_columns(&[
                            c0 * c + c1 * s,
                            c1 * c - c0 * s,
                            r.column(2).into_owned(),
                        ])
                    }
                    Axis::X => {
                        let (c1, c2) = (r.column(1), r.column(2));
                        Mat3::from_columns(&[
                            r.column(0).into_owned(),
                            c1 * c + c2 * s,
                            c2 * c - c1 * s,
                        ])
                    }
                    Axis::Y => {
                        let (c0, c2) = (r.column(0), r.column(2));
                        Mat3::from_columns(&[
                            c0 * c - c2 * s,
                            r.column(1).into_owned(),
                            c0 * s + c2 * c,
                        ])
                    }
                    Axis::General(a) => r * crate::spatial::axis_angle_sin_cos(&a, s, c),
                };
                Pose::new(rot, p.trans)
            }
            JointKind::Prismatic => Pose::new(p.rot, p.trans + p.rot * (self.axis * q)),
        }
    }
}

/// A named frame fixed to a body (or to the base): a link of the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    pub name: String,
    /// The joint whose body carries this frame; `None` for the base.
    pub joint: Option<usize>,
    /// The frame in that joint frame.
    pub placement: Pose,
    /// The link's own inertia, in the link frame (already merged into its body).
    pub inertia: Inertia,
}

/// DH convention of a table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DhConvention {
    /// Aᵢ = Rot_z(θᵢ)·Trans_z(dᵢ)·Trans_x(aᵢ)·Rot_x(αᵢ).
    Standard,
    /// Craig's: Aᵢ = Rot_x(αᵢ₋₁)·Trans_x(aᵢ₋₁)·Rot_z(θᵢ)·Trans_z(dᵢ).
    Modified,
}

impl DhConvention {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "standard" | "std" | "sdh" => Ok(DhConvention::Standard),
            "modified" | "mdh" | "craig" => Ok(DhConvention::Modified),
            other => Err(Error::invalid(
                "convention",
                "\"standard\" or \"modified\"",
                format!("{other:?}"),
            )),
        }
    }
    pub fn as_str(&self) -> &'static str {
        match self {
            DhConvention::Standard => "standard",
            DhConvention::Modified => "modified",
        }
    }
}

/// The kinematic and dynamic model of a robot manipulator. See the module docs for frames.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    pub(crate) name: String,
    pub(crate) joints: Vec<Joint>,
    pub(crate) links: Vec<Link>,
    pub(crate) tool_link: usize,
    pub(crate) tool: Pose,
    pub(crate) gravity: Vec3,
    pub(crate) dh: Option<(DhConvention, Vec<crate::dh::DHLink>)>,
    /// Set when the robot is a tree with no tool named: the list of its leaves.
    pub(crate) tool_missing: Option<String>,
    /// For each joint, one past the last joint of its subtree (joints are in depth-first order).
    pub(crate) subtree_end: Vec<usize>,
    /// Whether every joint's parent is the joint before it (derived when built).
    pub(crate) serial: bool,
    /// For each joint i, the first joint s of the unbranched run ending at i: every joint
    /// k in s+1..=i has parent k − 1, so joints s..i are all ancestors of i.
    pub(crate) run_start: Vec<usize>,
}

/// Default gravity, (0, 0, −9.81) m/s² in the base frame.
pub const STANDARD_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

impl Robot {
    /// Number of joints (degrees of freedom).
    #[inline]
    pub fn n(&self) -> usize {
        self.joints.len()
    }
    pub fn name(&self) -> &str {
        &self.name
    }
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }
    pub fn links(&self) -> &[Link] {
        &self.links
    }
    pub fn joint_names(&self) -> Vec<String> {
        self.joints.iter().map(|j| j.name.clone()).collect()
    }
    pub fn link_names(&self) -> Vec<String> {
        self.links.iter().map(|l| l.name.clone()).collect()
    }
    /// Gravity acceleration in the base frame.
    pub fn gravity(&self) -> Vec3 {
        self.gravity
    }
    /// The tool frame in the frame of its link.
    pub fn tool(&self) -> (&str, Pose) {
        (&self.links[self.tool_link].name, self.tool)
    }
    /// The DH table the robot was built from, if any.
    pub fn dh_table(&self) -> Option<(DhConvention, &[crate::dh::DHLink])> {
        self.dh.as_ref().map(|(c, l)| (*c, l.as_slice()))
    }
    /// Sum of all link masses.
    pub fn total_mass(&self) -> f64 {
        let base: f64 = self
            .links
            .iter()
            .filter(|l| l.joint.is_none())
            .map(|l| l.inertia.mass)
            .sum();
        base + self.joints.iter().map(|j| j.inertia.mass).sum::<f64>()
    }

    /// Whether every joint's parent is the joint before it.
    #[inline]
    pub fn is_serial(&self) -> bool {
        self.serial
    }

    /// The ancestors of joint i (i excluded) as ranges of consecutive joint indices, nearest
    /// first: one range for a serial chain, one per unbranched run for a tree.
    #[inline]
    pub(crate) fn ancestor_runs(
        &self,
        i: usize,
    ) -> impl Iterator<Item = std::ops::Range<usize>> + '_ {
        let mut next = Some((self.run_start[i], i));
        std::iter::from_fn(move || {
            let (lo, hi) = next?;
            next = self.joints[lo].parent.map(|p| (self.run_start[p], p + 1));
            Some(lo..hi)
        })
    }

    /// The index of a link by name.
    pub fn link_index(&self, argument: &str, name: &str) -> Result<usize> {
        self.links
            .iter()
            .position(|l| l.name == name)
            .ok_or_else(|| Error::UnknownLink {
                argument: argument.to_string(),
                name: name.to_string(),
                known: format!("{:?}", self.link_names()),
            })
    }

    /// The link index of the tool (`link = None`) or of `link`; an error for a tree with no
    /// tool named.
    pub(crate) fn target_link(&self, link: Option<usize>) -> Result<usize> {
        match (link, &self.tool_missing) {
            (Some(l), _) => Ok(l),
            (None, None) => Ok(self.tool_link),
            (None, Some(leaves)) => Err(Error::invalid(
                "link",
                format!("a link name: this robot is a tree with leaves {leaves} and no tool (pass tip= when loading it)"),
                "no link",
            )),
        }
    }

    /// The same robot with another gravity vector.
    pub fn with_gravity(mut self, gravity: [f64; 3]) -> Result<Self> {
        check_finite("gravity", &gravity)?;
        self.gravity = Vec3::from(gravity);
        Ok(self)
    }

    /// The same robot with another tool frame, given in the frame of link `link` (the
    /// current tool link when `None`).
    pub fn with_tool(mut self, tool: Pose, link: Option<&str>) -> Result<Self> {
        if let Some(name) = link {
            self.tool_link = self.link_index("link", name)?;
            self.tool_missing = None;
        }
        self.target_link(None)?;
        self.tool = tool;
        Ok(self)
    }

    /// The same robot with the base frame moved: the root joints' placements and the
    /// base-fixed links are premultiplied by `base`.
    pub fn with_base(mut self, base: Pose) -> Self {
        for j in self.joints.iter_mut().filter(|j| j.parent.is_none()) {
            j.placement = base * j.placement;
        }
        for l in self.links.iter_mut().filter(|l| l.joint.is_none()) {
            l.placement = base * l.placement;
        }
        self
    }

    /// The same robot with the drive parameters (Jm, G) of joint `joint` replaced.
    pub fn with_motor(mut self, joint: usize, motor_inertia: f64, gear_ratio: f64) -> Result<Self> {
        if joint >= self.n() {
            return Err(Error::invalid(
                "joint",
                format!("a joint index below {}", self.n()),
                joint,
            ));
        }
        check_nonnegative("motor_inertia", motor_inertia)?;
        check_finite("gear_ratio", &[gear_ratio])?;
        self.joints[joint].motor_inertia = motor_inertia;
        self.joints[joint].gear_ratio = gear_ratio;
        Ok(self)
    }

    /// The same robot with the friction of every joint set to zero.
    pub fn without_friction(mut self) -> Self {
        for j in &mut self.joints {
            j.friction = Friction::default();
        }
        self
    }

    /// Whether joint `ancestor` lies on the path from the root to `joint` (inclusive).
    #[inline]
    pub fn is_ancestor(&self, ancestor: usize, joint: usize) -> bool {
        ancestor <= joint && joint < self.subtree_end[ancestor]
    }
}

pub(crate) fn check_nonnegative(argument: &str, x: f64) -> Result<()> {
    if !(x.is_finite() && x >= 0.0) {
        return Err(Error::invalid(argument, "a finite number ≥ 0", x));
    }
    Ok(())
}

/// Validates mass, centre of mass and the inertia tensor about it, and returns the
/// spatial inertia. The tensor must be symmetric (to 1e-9 relative) and positive
/// semi-definite (eigenvalues ≥ −1e-12·trace); the triangle inequality is not enforced.
pub fn inertia_from_parameters(
    argument: &str,
    mass: f64,
    com: [f64; 3],
    inertia: [[f64; 3]; 3],
) -> Result<Inertia> {
    check_nonnegative(&format!("{argument} mass"), mass)?;
    check_finite(&format!("{argument} com"), &com)?;
    let flat: Vec<f64> = inertia.iter().flatten().copied().collect();
    check_finite(&format!("{argument} inertia"), &flat)?;
    let i = Mat3::from_fn(|r, c| inertia[r][c]);
    let scale = i.amax().max(1e-300);
    if (i - i.transpose()).amax() > 1e-9 * scale {
        return Err(Error::invalid(
            &format!("{argument} inertia"),
            "a symmetric 3×3 tensor",
            format!("{:?}", inertia),
        ));
    }
    let eig = nalgebra::SymmetricEigen::new(i).eigenvalues;
    let min = eig.min();
    if min < -1e-12 * scale.max(i.trace().abs()) {
        return Err(Error::invalid(
            &format!("{argument} inertia"),
            "a positive semi-definite tensor",
            format!("{:?} (smallest eigenvalue {min:.3e})", inertia),
        ));
    }
    Ok(Inertia::from_com(mass, Vec3::from(com), i))
}

/// Builds a [`Robot`] joint by joint: the general kinematic tree.
///
/// ```
/// use robodyn::{RobotBuilder, JointKind, Pose, Inertia};
/// use nalgebra::{Matrix3, Vector3};
/// let mut b = RobotBuilder::new("pendulum");
/// let rod = Inertia::from_com(1.0, Vector3::new(0.5, 0.0, 0.0), Matrix3::zeros());
/// let j = b.add_joint("shoulder", None, JointKind::Revolute, [0.0, 0.0, 1.0], Pose::IDENTITY, rod).unwrap();
/// b.add_link("tip", Some(j), Pose::translation(1.0, 0.0, 0.0), Inertia::ZERO);
/// let robot = b.build().unwrap();
/// assert_eq!(robot.n(), 1);
/// ```
#[derive(Debug, Clone)]
pub struct RobotBuilder {
    name: String,
    joints: Vec<Joint>,
    links: Vec<Link>,
    tool: Option<(usize, Pose)>,
    gravity: Vec3,
}

impl RobotBuilder {
    pub fn new(name: &str) -> Self {
        RobotBuilder {
            name: name.to_string(),
            joints: Vec::new(),
            links: Vec::new(),
            tool: None,
            gravity: Vec3::from(STANDARD_GRAVITY),
        }
    }

    /// Adds a joint mounted on the body of joint `parent` (or on the base) and returns its index.
    /// `inertia` is the body's inertia in the new joint frame.
    pub fn add_joint(
        &mut self,
        name: &str,
        parent: Option<usize>,
        kind: JointKind,
        axis: [f64; 3],
        placement: Pose,
        inertia: Inertia,
    ) -> Result<usize> {
        let arg = format!("joint {name:?} axis");
        check_finite(&arg, &axis)?;
        let a = Vec3::from(axis);
        let norm = a.norm();
        if norm < 1e-12 {
            return Err(Error::invalid(
                &arg,
                "a non-zero vector",
                format!("{axis:?}"),
            ));
        }
        if let Some(p) = parent {
            if p >= self.joints.len() {
                return Err(Error::invalid(
                    &format!("joint {name:?} parent"),
                    format!("an existing joint index below {}", self.joints.len()),
                    p,
                ));
            }
        }
        let a = a / norm;
        self.joints.push(Joint {
            name: name.to_string(),
            kind,
            axis: a,
            axis_kind: Axis::classify(&a),
            parent,
            placement,
            inertia,
            limits: JointLimits::default(),
            com: Vec3::zeros(),
            inertia_at_com: Mat3::zeros(),
            motor_inertia: 0.0,
            gear_ratio: 1.0,
            friction: Friction::default(),
        });
        Ok(self.joints.len() - 1)
    }

    /// Adds a named link frame fixed to the body of `joint` (or to the base) at `placement`,
    /// with its own inertia (given in the link frame), which is merged into that body.
    pub fn add_link(
        &mut self,
        name: &str,
        joint: Option<usize>,
        placement: Pose,
        inertia: Inertia,
    ) -> usize {
        self.links.push(Link {
            name: name.to_string(),
            joint,
            placement,
            inertia,
        });
        self.links.len() - 1
    }

    pub fn joint_mut(&mut self, joint: usize) -> &mut Joint {
        &mut self.joints[joint]
    }

    pub fn set_gravity(&mut self, g: [f64; 3]) {
        self.gravity = Vec3::from(g);
    }

    /// The tool frame: `pose` in link `link`. By default, the last link added.
    pub fn set_tool(&mut self, link: usize, pose: Pose) {
        self.tool = Some((link, pose));
    }

    pub fn build(self) -> Result<Robot> {
        self.build_with_dh(None)
    }

    pub(crate) fn build_with_dh(
        mut self,
        dh: Option<(DhConvention, Vec<crate::dh::DHLink>)>,
    ) -> Result<Robot> {
        if self.links.is_empty() {
            let last = self.joints.len().checked_sub(1);
            self.add_link("tool", last, Pose::IDENTITY, Inertia::ZERO);
        }
        check_finite("gravity", self.gravity.as_slice())?;
        // Depth-first order: every parent precedes its children and subtrees are contiguous.
        let n = self.joints.len();
        for (i, j) in self.joints.iter().enumerate() {
            if let Some(p) = j.parent {
                if p >= i {
                    return Err(Error::invalid(
                        "joints",
                        "every parent joint listed before its children",
                        format!("joint {i} with parent {p}"),
                    ));
                }
            }
        }
        let mut subtree_end: Vec<usize> = (1..=n).collect();
        for i in (0..n).rev() {
            if let Some(p) = self.joints[i].parent {
                subtree_end[p] = subtree_end[p].max(subtree_end[i]);
            }
        }
        for i in 0..n {
            for k in i + 1..subtree_end[i] {
                let mut a = self.joints[k].parent;
                while let Some(x) = a {
                    if x == i {
                        break;
                    }
                    a = self.joints[x].parent;
                }
                if a.is_none() {
                    return Err(Error::invalid(
                        "joints",
                        "joints in depth-first order (each subtree contiguous)",
                        format!(
                            "joint {k} inside the range of joint {i}'s subtree but not below it"
                        ),
                    ));
                }
            }
        }
        // Merge link inertias into their bodies.
        for l in &self.links {
            if let Some(b) = l.joint {
                let add = l.placement.act_inertia(&l.inertia);
                self.joints[b].inertia += add;
            }
        }
        for j in &mut self.joints {
            j.com = j.inertia.com();
            j.inertia_at_com = j.inertia.inertia_com();
        }
        let mut run_start: Vec<usize> = Vec::with_capacity(self.joints.len());
        for (i, j) in self.joints.iter().enumerate() {
            let start = match j.parent {
                Some(p) if p + 1 == i => run_start[p],
                _ => i,
            };
            run_start.push(start);
        }
        // Serial: the run that ends at the last joint starts at the first.
        let serial = run_start.last().is_none_or(|&s| s == 0);
        let (tool_link, tool) = self.tool.unwrap_or((self.links.len() - 1, Pose::IDENTITY));
        Ok(Robot {
            name: self.name,
            joints: self.joints,
            links: self.links,
            tool_link,
            tool,
            gravity: self.gravity,
            dh,
            tool_missing: None,
            serial,
            run_start,
            subtree_end,
        })
    }
}

impl Robot {
    /// The friction torque τ_f(q̇) on every joint (opposing motion): −(B·q̇ + Tc·sign q̇).
    pub fn friction_torques_into(&self, qd: &[f64], out: &mut [f64]) {
        for (i, j) in self.joints.iter().enumerate() {
            out[i] = j.friction.torque(qd[i]);
        }
    }
}
