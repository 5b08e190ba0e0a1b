//! Robots from Denavit–Hartenberg tables, standard or modified (Craig).
//!
//! Standard: Aᵢ = Rot_z(θᵢ)·Trans_z(dᵢ)·Trans_x(aᵢ)·Rot_x(αᵢ) (Paul 1981, and the course
//! chapter "Robotics, Chapter 4: Dynamic Analysis and Forces"; link frame i at the distal
//! end of link i, joint i acting about zᵢ₋₁).
//! Modified: Aᵢ = Rot_x(αᵢ₋₁)·Trans_x(aᵢ₋₁)·Rot_z(θᵢ)·Trans_z(dᵢ) (link frame i on joint i);
//! row i then holds αᵢ₋₁ and aᵢ₋₁ in its `alpha` and `a`.
//! A revolute joint's variable replaces θ (θ = q + offset), a prismatic joint's replaces d
//! (d = q + offset). Inertial parameters are given in link frame i.

use crate::error::{check_finite, check_nonnegative, Error, Result};
use crate::model::{
    inertia_finding, inertia_from_parameters, Friction, JointKind, JointLimits, PhysicalFinding,
    Robot, RobotBuilder,
};
use crate::spatial::{Inertia, Pose};

/// DH convention of a table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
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

/// One row of a DH table with the link's inertial and drive parameters (SI units).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DHLink {
    pub a: f64,
    pub alpha: f64,
    /// Link offset; ignored (replaced by q + offset) for a prismatic joint.
    pub d: f64,
    /// Joint angle; ignored (replaced by q + offset) for a revolute joint.
    pub theta: f64,
    pub offset: f64,
    pub joint: JointKind,
    pub mass: f64,
    /// Centre of mass in the link frame.
    pub com: [f64; 3],
    /// Inertia tensor about the centre of mass, link-frame axes.
    pub inertia: [[f64; 3]; 3],
    /// Rotor inertia Jm (motor side).
    pub motor_inertia: f64,
    /// Gear ratio G; the reflected inertia G²·Jm adds to Hᵢᵢ.
    pub gear_ratio: f64,
    /// Viscous friction B on the motor side (the Toolbox's convention); B·G² on the joint.
    pub viscous_friction: f64,
    /// Coulomb friction [Tc⁺, Tc⁻] on the motor side; Tc·|G| on the joint.
    pub coulomb_friction: [f64; 2],
    pub qlim: Option<[f64; 2]>,
    pub name: Option<String>,
}

impl Default for DHLink {
    fn default() -> Self {
        DHLink {
            a: 0.0,
            alpha: 0.0,
            d: 0.0,
            theta: 0.0,
            offset: 0.0,
            joint: JointKind::Revolute,
            mass: 0.0,
            com: [0.0; 3],
            inertia: [[0.0; 3]; 3],
            motor_inertia: 0.0,
            gear_ratio: 1.0,
            viscous_friction: 0.0,
            coulomb_friction: [0.0; 2],
            qlim: None,
            name: None,
        }
    }
}

impl DHLink {
    /// A revolute row (θ = q + offset).
    pub fn revolute(a: f64, alpha: f64, d: f64, offset: f64) -> Self {
        DHLink {
            a,
            alpha,
            d,
            offset,
            ..Default::default()
        }
    }

    /// A prismatic row (d = q + offset, θ fixed).
    pub fn prismatic(a: f64, alpha: f64, theta: f64, offset: f64) -> Self {
        DHLink {
            a,
            alpha,
            theta,
            offset,
            joint: JointKind::Prismatic,
            ..Default::default()
        }
    }

    /// With mass, centre of mass (link frame) and inertia about the centre of mass.
    pub fn with_inertial(mut self, mass: f64, com: [f64; 3], inertia: [[f64; 3]; 3]) -> Self {
        self.mass = mass;
        self.com = com;
        self.inertia = inertia;
        self
    }

    pub fn with_motor(mut self, motor_inertia: f64, gear_ratio: f64) -> Self {
        self.motor_inertia = motor_inertia;
        self.gear_ratio = gear_ratio;
        self
    }

    pub fn with_qlim(mut self, lower: f64, upper: f64) -> Self {
        self.qlim = Some([lower, upper]);
        self
    }

    pub fn with_name(mut self, name: &str) -> Self {
        self.name = Some(name.to_string());
        self
    }

    /// Reflected motor inertia G²·Jm.
    pub fn reflected_inertia(&self) -> f64 {
        self.gear_ratio * self.gear_ratio * self.motor_inertia
    }

    /// Joint-side friction: B·G² viscous, Tc·|G| Coulomb.
    pub fn joint_friction(&self) -> Friction {
        let g = self.gear_ratio;
        Friction {
            viscous: self.viscous_friction * g * g,
            coulomb_positive: self.coulomb_friction[0] * g.abs(),
            coulomb_negative: self.coulomb_friction[1] * g.abs(),
        }
    }

    /// Checks the parameters of the link at index `i` of a DH table (finite numbers, a
    /// non-negative mass and motor inertia, a symmetric inertia tensor, as
    /// [`inertia_from_parameters`] checks it; errors name `links[i]`) and returns its
    /// spatial inertia.
    pub fn validate(&self, i: usize) -> Result<Inertia> {
        let arg = format!("links[{i}]");
        check_finite(
            &format!("{arg} (a, alpha, d, theta, offset)"),
            &[self.a, self.alpha, self.d, self.theta, self.offset],
        )?;
        check_nonnegative(&format!("{arg} motor_inertia"), self.motor_inertia)?;
        check_finite(&format!("{arg} gear_ratio"), &[self.gear_ratio])?;
        check_finite(
            &format!("{arg} friction"),
            &[
                self.viscous_friction,
                self.coulomb_friction[0],
                self.coulomb_friction[1],
            ],
        )?;
        if let Some([lo, hi]) = self.qlim {
            if lo.is_nan() || hi.is_nan() || lo > hi {
                return Err(Error::invalid(
                    &format!("{arg} qlim"),
                    "[lower, upper] with lower ≤ upper",
                    format!("[{lo}, {hi}]"),
                ));
            }
        }
        inertia_from_parameters(&arg, self.mass, self.com, self.inertia)
    }

    /// The transforms around the joint motion: Aᵢ = pre · joint(q) · post.
    fn split(&self, convention: DhConvention) -> (Pose, Pose) {
        match (convention, self.joint) {
            (DhConvention::Standard, JointKind::Revolute) => (
                Pose::rot_z(self.offset),
                Pose::translation(0.0, 0.0, self.d)
                    * Pose::translation(self.a, 0.0, 0.0)
                    * Pose::rot_x(self.alpha),
            ),
            (DhConvention::Standard, JointKind::Prismatic) => (
                Pose::rot_z(self.theta) * Pose::translation(0.0, 0.0, self.offset),
                Pose::translation(self.a, 0.0, 0.0) * Pose::rot_x(self.alpha),
            ),
            (DhConvention::Modified, JointKind::Revolute) => (
                Pose::rot_x(self.alpha)
                    * Pose::translation(self.a, 0.0, 0.0)
                    * Pose::rot_z(self.offset)
                    * Pose::translation(0.0, 0.0, self.d),
                Pose::IDENTITY,
            ),
            (DhConvention::Modified, JointKind::Prismatic) => (
                Pose::rot_x(self.alpha)
                    * Pose::translation(self.a, 0.0, 0.0)
                    * Pose::rot_z(self.theta)
                    * Pose::translation(0.0, 0.0, self.offset),
                Pose::IDENTITY,
            ),
        }
    }
}

impl Robot {
    /// A serial robot from a DH table. Joint i is named `q{i+1}`, link i `link{i+1}` unless
    /// the row is named; the tool is link n (change it with [`Robot::with_tool`]).
    ///
    /// ```
    /// use robodyn::{DHLink, DhConvention, Robot};
    /// let arm = Robot::from_dh("planar", &[DHLink::revolute(1.0, 0.0, 0.0, 0.0), DHLink::revolute(1.0, 0.0, 0.0, 0.0)], DhConvention::Standard).unwrap();
    /// let t = arm.forward_kinematics(&[0.0, std::f64::consts::FRAC_PI_2], None).unwrap();
    /// assert!((t[(0, 3)] - 1.0).abs() < 1e-12 && (t[(1, 3)] - 1.0).abs() < 1e-12);
    /// ```
    ///
    /// Inertias that are not physically consistent load; see [`Robot::from_dh_with`] for
    /// the findings and a strict load.
    pub fn from_dh(name: &str, links: &[DHLink], convention: DhConvention) -> Result<Robot> {
        Robot::from_dh_with(name, links, convention, false).map(|(robot, _)| robot)
    }

    /// A serial robot from a DH table (see [`Robot::from_dh`]), with the physical
    /// inconsistencies of its links' inertias, as the URDF loader reports them
    /// ([`Robot::from_urdf_string_with`]): one finding per link whose tensor about its centre
    /// of mass is not positive semi-definite or breaks the triangle inequality, the same
    /// findings as [`Robot::check_physical`]. `strict` refuses such a link instead, with an
    /// error naming its row.
    ///
    /// ```
    /// use robodyn::{DHLink, DhConvention, Robot};
    /// // Principal moments 1, 1, 3 break the triangle inequality: a finding, not an error ...
    /// let flat = DHLink::revolute(1.0, 0.0, 0.0, 0.0)
    ///     .with_inertial(1.0, [0.5, 0.0, 0.0], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 3.0]]);
    /// let (robot, findings) = Robot::from_dh_with("arm", &[flat.clone()], DhConvention::Standard, false).unwrap();
    /// assert_eq!(robot.n(), 1);
    /// assert_eq!(findings, robot.check_physical());
    /// assert_eq!(findings[0].link, "link1");
    /// // ... unless the load is strict.
    /// let e = Robot::from_dh_with("arm", &[flat], DhConvention::Standard, true).unwrap_err().to_string();
    /// assert!(e.starts_with("links[0] inertia") && e.contains("triangle inequality"));
    /// ```
    pub fn from_dh_with(
        name: &str,
        links: &[DHLink],
        convention: DhConvention,
        strict: bool,
    ) -> Result<(Robot, Vec<PhysicalFinding>)> {
        if links.is_empty() {
            return Err(Error::shape("links", "at least one DH row", "none"));
        }
        let mut b = RobotBuilder::new(name);
        let mut post_prev = Pose::IDENTITY;
        let mut prev: Option<usize> = None;
        let mut findings = Vec::new();
        for (i, row) in links.iter().enumerate() {
            let inertia = row.validate(i)?;
            let link_name = row.name.clone().unwrap_or_else(|| format!("link{}", i + 1));
            if let Some(f) = inertia_finding(&link_name, &inertia) {
                if strict {
                    return Err(Error::invalid(
                        &format!("links[{i}] inertia"),
                        "a physically consistent inertia (strict load)",
                        f,
                    ));
                }
                findings.push(f);
            }
            let (pre, post) = row.split(convention);
            let j = b.add_joint(
                &format!("q{}", i + 1),
                prev,
                row.joint,
                [0.0, 0.0, 1.0],
                post_prev * pre,
                Inertia::ZERO,
            )?;
            b.set_motor(j, row.motor_inertia, row.gear_ratio)?;
            b.set_friction(j, row.joint_friction())?;
            if let Some([lo, hi]) = row.qlim {
                b.set_limits(
                    j,
                    JointLimits {
                        lower: lo,
                        upper: hi,
                        ..JointLimits::default()
                    },
                )?;
            }
            b.add_link(&link_name, Some(j), post, inertia)?;
            post_prev = post;
            prev = Some(j);
        }
        let robot = b.build_with_dh(Some((convention, links.to_vec())))?;
        Ok((robot, findings))
    }
}
