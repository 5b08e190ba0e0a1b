//! Reading the model back: limits, links' inertial parameters, base and tool frames.

use crate::error::Result;
use crate::spatial::{Mat3, Pose, Vec3};

use super::robot::Robot;

/// A link as the model holds it: its own inertial parameters (those of a URDF `<link>`'s
/// `<inertial>`, or of a DH row), the joint whose body carries it and where.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkInfo {
    pub name: String,
    /// Mass m, kg.
    pub mass: f64,
    /// Centre of mass in the link frame, m.
    pub com: Vec3,
    /// Inertia tensor about the centre of mass, in link-frame axes, kg·m².
    pub inertia: Mat3,
    /// The joint that moves the link (`None` for a link fixed to the base).
    pub joint: Option<String>,
    /// The link frame in that joint's frame (in the base frame for a base link).
    pub placement: Pose,
}

impl Robot {
    /// Position limits: lower and upper bounds per joint (±∞ where there are none).
    ///
    /// ```
    /// let robot = robodyn::models::puma560();
    /// let [lower, upper] = robot.qlim();
    /// assert_eq!(lower.len(), 6);
    /// assert!(lower.iter().zip(&upper).all(|(lo, hi)| lo < hi));
    /// ```
    pub fn qlim(&self) -> [Vec<f64>; 2] {
        [
            self.joints.iter().map(|j| j.limits.lower).collect(),
            self.joints.iter().map(|j| j.limits.upper).collect(),
        ]
    }

    /// Velocity limits per joint, rad/s or m/s (∞ where there are none).
    pub fn qdlim(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.limits.velocity).collect()
    }

    /// Effort (torque or force) limits per joint, N·m or N (∞ where there are none).
    pub fn effort_limits(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.limits.effort).collect()
    }

    /// The link named `name`: its mass, centre of mass and inertia about it (link axes), and
    /// the joint that carries it.
    ///
    /// ```
    /// let robot = robodyn::models::puma560();
    /// let link = robot.link("link2").unwrap();
    /// assert_eq!(link.joint.as_deref(), Some("q2"));
    /// assert!((link.mass - 17.4).abs() < 1e-12);
    /// assert!(robot.link("nope").is_err());
    /// ```
    pub fn link(&self, name: &str) -> Result<LinkInfo> {
        if let Some(c) = self.coupled() {
            return c.full.link(name);
        }
        let link = &self.links[self.link_index("name", name)?];
        Ok(LinkInfo {
            name: link.name.clone(),
            mass: link.inertia.mass,
            com: link.inertia.com(),
            inertia: link.inertia.inertia_com(),
            joint: link.joint.map(|j| self.joints[j].name.clone()),
            placement: link.placement,
        })
    }

    /// The base frame in the world frame: the product of the poses given to
    /// [`Robot::with_base`] (the identity unless moved).
    ///
    /// ```
    /// let moved = robodyn::models::puma560().with_base(robodyn::Pose::translation(0.0, 0.0, 1.0)).unwrap();
    /// assert_eq!(moved.base().trans.z, 1.0);
    /// ```
    pub fn base(&self) -> Pose {
        self.base
    }
}
