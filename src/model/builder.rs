//! Building a robot joint by joint, and the validation of inertial parameters.

use crate::dh::{DHLink, DhConvention};
use crate::error::{check_finite, check_nonnegative, Error, Result};
use crate::spatial::{Inertia, Mat3, Pose, Vec3};

use super::joint::{Axis, Friction, Joint, JointKind, JointLimits};
use super::origin::Origin;
use super::robot::{Link, Robot, STANDARD_GRAVITY};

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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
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
        dh: Option<(DhConvention, Vec<DHLink>)>,
    ) -> Result<Robot> {
        let origin = Origin::builder(self.clone(), dh.clone());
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
            origin,
        })
    }
}
