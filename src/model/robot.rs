//! The robot: the kinematic tree of joints, its named links, tool and gravity.

use crate::dh::{DHLink, DhConvention};
use crate::error::{check_finite, check_nonnegative, Error, Result};
use crate::spatial::{Inertia, Pose, Vec3};

use super::joint::{Friction, Joint};
use super::origin::{Origin, Step};

/// A named frame fixed to a body (or to the base): a link of the robot.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Link {
    pub name: String,
    /// The joint whose body carries this frame; `None` for the base.
    pub joint: Option<usize>,
    /// The frame in that joint frame.
    pub placement: Pose,
    /// The link's own inertia, in the link frame (already merged into its body).
    pub inertia: Inertia,
}
/// The kinematic and dynamic model of a robot manipulator. See the module docs for frames.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    pub(crate) name: String,
    pub(crate) joints: Vec<Joint>,
    pub(crate) links: Vec<Link>,
    pub(crate) tool_link: usize,
    pub(crate) tool: Pose,
    /// The base frame in the world frame (what [`Robot::with_base`] composed).
    pub(crate) base: Pose,
    pub(crate) gravity: Vec3,
    pub(crate) dh: Option<(DhConvention, Vec<DHLink>)>,
    /// Set when the robot is a tree with no tool named: the list of its leaves.
    pub(crate) tool_missing: Option<String>,
    /// For each joint, one past the last joint of its subtree (joints are in depth-first order).
    pub(crate) subtree_end: Vec<usize>,
    /// For each joint, its depth in the tree (0 for a joint on the base).
    pub(crate) depth: Vec<usize>,
    /// Whether every joint's parent is the joint before it (derived when built).
    pub(crate) serial: bool,
    /// For each joint i, the first joint s of the unbranched run ending at i: every joint
    /// k in s+1..=i has parent k − 1, so joints s..i are all ancestors of i.
    pub(crate) run_start: Vec<usize>,
    /// For a robot with mimic joints: its full model and the map from its coordinates.
    pub(crate) coupling: Option<std::sync::Arc<super::mimic::Coupling>>,
    /// What the robot was built from: with the `serde` feature, what it serialises as.
    /// Not part of the model (robots compare equal whatever their origin).
    pub(crate) origin: Origin,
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
    pub fn dh_table(&self) -> Option<(DhConvention, &[DHLink])> {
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

    /// The full model and coordinate map of a robot with mimic joints.
    #[inline(always)]
    pub(crate) fn coupled(&self) -> Option<&super::mimic::Coupling> {
        self.coupling.as_deref()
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

    /// The joints that support `body` (Pinocchio's `supports`): joint `body` and its
    /// ancestors, nearest first; none for `None` (a link fixed to the base).
    #[inline]
    pub(crate) fn supporting_joints(
        &self,
        body: Option<usize>,
    ) -> impl Iterator<Item = usize> + '_ {
        std::iter::successors(body, |&i| self.joints[i].parent)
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
    pub fn target_link(&self, link: Option<usize>) -> Result<usize> {
        match (link, &self.tool_missing) {
            (Some(l), _) if l < self.links.len() => Ok(l),
            (Some(l), _) => Err(Error::invalid(
                "link",
                format!("a link index below {}", self.links.len()),
                l,
            )),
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
        if let Some(r) = self.recouple(|full| full.with_gravity(gravity)) {
            return r;
        }
        check_finite("gravity", &gravity)?;
        self.gravity = Vec3::from(gravity);
        self.origin.push(Step::Gravity(gravity));
        Ok(self)
    }

    /// The same robot with another tool frame, given in the frame of link `link` (the
    /// current tool link when `None`).
    pub fn with_tool(mut self, tool: Pose, link: Option<&str>) -> Result<Self> {
        if let Some(r) = self.recouple(|full| full.with_tool(tool, link)) {
            return r;
        }
        if let Some(name) = link {
            self.tool_link = self.link_index("link", name)?;
            self.tool_missing = None;
        }
        self.target_link(None)?;
        crate::model::builder::check_pose("tool", &tool)?;
        self.tool = tool;
        self.origin.push(Step::Tool {
            pose: tool,
            link: link.map(str::to_string),
        });
        Ok(self)
    }

    /// The same robot with the base frame moved: the root joints' placements and the
    /// base-fixed links are premultiplied by `base` (a rigid transform: finite, with a
    /// proper rotation).
    pub fn with_base(mut self, base: Pose) -> Result<Self> {
        if let Some(r) = self.recouple(|full| full.with_base(base)) {
            return r;
        }
        crate::model::builder::check_pose("base", &base)?;
        for j in self.joints.iter_mut().filter(|j| j.parent.is_none()) {
            j.placement = base * j.placement;
            j.rotation = j.rotation_shape();
        }
        for l in self.links.iter_mut().filter(|l| l.joint.is_none()) {
            l.placement = base * l.placement;
        }
        self.base = base * self.base;
        self.origin.push(Step::Base(base));
        Ok(self)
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
        if let Some(c) = self.coupled() {
            let full_joint = c.independent[joint];
            if let Some(r) =
                self.recouple(|full| full.with_motor(full_joint, motor_inertia, gear_ratio))
            {
                return r;
            }
        }
        check_nonnegative("motor_inertia", motor_inertia)?;
        check_finite("gear_ratio", &[gear_ratio])?;
        self.joints[joint].motor_inertia = motor_inertia;
        self.joints[joint].gear_ratio = gear_ratio;
        self.origin.push(Step::Motor {
            joint,
            motor_inertia,
            gear_ratio,
        });
        Ok(self)
    }

    /// The same robot with the friction of every joint set to zero (in its DH table too).
    pub fn without_friction(mut self) -> Self {
        if let Some(Ok(r)) = self.recouple(|full| Ok(full.without_friction())) {
            return r;
        }
        for j in &mut self.joints {
            j.friction = Friction::default();
        }
        if let Some((_, rows)) = &mut self.dh {
            for row in rows {
                row.viscous_friction = 0.0;
                row.coulomb_friction = [0.0; 2];
            }
        }
        self.origin.push(Step::WithoutFriction);
        self
    }

    /// Puts the tool at link `link` with the identity pose; `missing` lists the leaves of a
    /// tree that has no tool (the tool-based calls then fail naming them).
    pub(crate) fn set_tool_link(&mut self, link: usize, missing: Option<String>) -> Result<()> {
        if link >= self.links.len() {
            return Err(Error::invalid(
                "tool link",
                format!("a link index below {}", self.links.len()),
                link,
            ));
        }
        self.tool_link = link;
        self.tool = Pose::IDENTITY;
        self.origin.push(Step::ToolLink {
            link,
            missing: missing.clone(),
        });
        self.tool_missing = missing;
        Ok(())
    }

    /// Whether joint `ancestor` lies on the path from the root to `joint` (inclusive).
    #[inline]
    pub fn is_ancestor(&self, ancestor: usize, joint: usize) -> bool {
        ancestor <= joint && joint < self.subtree_end[ancestor]
    }
}

impl Robot {
    /// The friction torque τ_f(q̇) on every joint (opposing motion): −(B·q̇ + Tc·sign q̇),
    /// into `out` (n values).
    pub fn friction_torques_into(&self, qd: &[f64], out: &mut [f64]) -> Result<()> {
        crate::error::check_vector("qd", qd, self.n())?;
        if out.len() != self.n() {
            return Err(Error::shape(
                "out",
                format!("room for {} values (one per joint)", self.n()),
                format!("{} values", out.len()),
            ));
        }
        out.fill(0.0);
        self.add_friction_torques(qd, 1.0, |f, v| f.torque(v), out);
        crate::error::check_output("friction_torques", out, &[("qd", qd)])
    }

    /// Adds `scale`·τ_f(q̇) to `out`, the friction torque of each joint being
    /// `torque(friction, velocity)`. With mimic joints every joint of the full model rubs at
    /// its own velocity v = G·q̇ and its torque reaches the coordinates as Gᵀ·τ_f,full (virtual
    /// work). `qd` and `out` hold n values (checked by the callers).
    pub(crate) fn add_friction_torques(
        &self,
        qd: &[f64],
        scale: f64,
        torque: impl Fn(&super::joint::Friction, f64) -> f64,
        out: &mut [f64],
    ) {
        match self.coupled() {
            None => {
                for ((o, j), &v) in out.iter_mut().zip(&self.joints).zip(qd) {
                    *o += scale * torque(&j.friction, v);
                }
            }
            Some(c) => {
                for (j, &(k, m, _)) in c.full.joints().iter().zip(&c.map) {
                    out[k] += scale * m * torque(&j.friction, m * qd[k]);
                }
            }
        }
    }

    /// Adds `scale`·τ_f(q̇) (the friction torques of [`Robot::friction_torques_into`]) to
    /// `out`: `scale` = −1 gives the torque that overcomes friction, as inverse dynamics with
    /// friction adds it.
    pub fn add_friction_torques_into(&self, qd: &[f64], scale: f64, out: &mut [f64]) -> Result<()> {
        crate::error::check_vector("qd", qd, self.n())?;
        if out.len() != self.n() {
            return Err(Error::shape(
                "out",
                format!("room for {} values (one per joint)", self.n()),
                format!("{} values", out.len()),
            ));
        }
        self.add_friction_torques(qd, scale, |f, v| f.torque(v), out);
        Ok(())
    }
}
