//! Building a robot joint by joint, and the validation of inertial parameters and poses.

use crate::dh::{DHLink, DhConvention};
use crate::error::{check_finite, check_nonnegative, Error, Result};
use crate::spatial::{Inertia, Mat3, Pose, RotationShape, Vec3};

use super::joint::{Axis, Friction, Joint, JointKind, JointLimits};
use super::origin::Origin;
use super::robot::{Link, Robot, STANDARD_GRAVITY};

/// Validates mass, centre of mass and the inertia tensor about it, and returns the
/// spatial inertia: the mass finite and ≥ 0, the numbers finite, the tensor symmetric (to
/// 1e-9 relative). A tensor that no mass distribution has (not positive semi-definite, or
/// breaking the triangle inequality) is accepted, as every loader of the crate accepts it
/// (published models have such tensors): [`physical_consistency`](crate::physical_consistency)
/// and [`Robot::check_physical`] tell what is wrong with it, and
/// [`Robot::from_dh_with`] reports it or, strict, refuses it.
///
/// ```
/// // Principal moments 1, −1, 1: not positive semi-definite, yet a spatial inertia.
/// let i = robodyn::inertia_from_parameters("link", 1.0, [0.0; 3], [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]).unwrap();
/// assert_eq!(i.mass, 1.0);
/// let asymmetric = [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
/// let e = robodyn::inertia_from_parameters("link", 1.0, [0.0; 3], asymmetric).unwrap_err();
/// assert!(e.to_string().contains("symmetric"));
/// ```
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
    Ok(Inertia::from_com(mass, Vec3::from(com), i))
}

/// Checks a rigid transform: finite, with an orthonormal rotation (RᵀR = 1 to 1e-6) of
/// determinant +1.
pub(crate) fn check_pose(argument: &str, pose: &Pose) -> Result<()> {
    check_finite(&format!("{argument} rotation"), pose.rot.as_slice())?;
    check_finite(&format!("{argument} translation"), pose.trans.as_slice())?;
    let orth = (pose.rot.transpose() * pose.rot - Mat3::identity()).amax();
    if orth > 1e-6 || pose.rot.determinant() < 0.0 {
        return Err(Error::invalid(
            argument,
            "a rotation matrix (orthonormal, determinant +1)",
            format!("{:?} (|RᵀR − 1| = {orth:.1e})", pose.rot),
        ));
    }
    Ok(())
}

/// Checks a spatial inertia given directly: mass finite and ≥ 0, first moment and tensor
/// finite, the tensor symmetric, and no first moment without mass. (A tensor that is not
/// positive semi-definite is accepted here: published models have such tensors.)
pub(crate) fn check_inertia(argument: &str, inertia: &Inertia) -> Result<()> {
    check_nonnegative(&format!("{argument} mass"), inertia.mass)?;
    check_finite(&format!("{argument} first moment h"), inertia.h.as_slice())?;
    check_finite(&format!("{argument} tensor"), inertia.io.as_slice())?;
    let io = &inertia.io;
    if (io - io.transpose()).amax() > 1e-9 * io.amax() {
        return Err(Error::invalid(
            &format!("{argument} tensor"),
            "a symmetric 3×3 tensor",
            format!("{io:?}"),
        ));
    }
    if inertia.mass == 0.0 && inertia.h != Vec3::zeros() {
        return Err(Error::invalid(
            &format!("{argument} first moment h"),
            "zero for a massless body (h = m·c)",
            format!("{:?}", inertia.h),
        ));
    }
    Ok(())
}

/// Builds a [`Robot`] joint by joint: the general kinematic tree.
///
/// ```
/// use robodyn::{RobotBuilder, JointKind, Pose, Inertia};
/// use nalgebra::{Matrix3, Vector3};
/// let mut b = RobotBuilder::new("pendulum");
/// let rod = Inertia::from_com(1.0, Vector3::new(0.5, 0.0, 0.0), Matrix3::zeros());
/// let j = b.add_joint("shoulder", None, JointKind::Revolute, [0.0, 0.0, 1.0], Pose::IDENTITY, rod).unwrap();
/// b.add_link("tip", Some(j), Pose::translation(1.0, 0.0, 0.0), Inertia::ZERO).unwrap();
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
        // Scaled by its largest entry first, so that huge or tiny axes normalise exactly.
        let a = Vec3::from(axis);
        let scale = a.amax();
        if scale == 0.0 {
            return Err(Error::invalid(
                &arg,
                "a non-zero vector",
                format!("{axis:?}"),
            ));
        }
        let a = a / scale;
        let a = a / a.norm();
        if let Some(p) = parent {
            if p >= self.joints.len() {
                return Err(Error::invalid(
                    &format!("joint {name:?} parent"),
                    format!("an existing joint index below {}", self.joints.len()),
                    p,
                ));
            }
        }
        check_pose(&format!("joint {name:?} placement"), &placement)?;
        check_inertia(&format!("joint {name:?} inertia"), &inertia)?;
        self.joints.push(Joint {
            name: name.to_string(),
            kind,
            axis: a,
            axis_kind: Axis::classify(&a),
            rotation: RotationShape::General,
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
    ) -> Result<usize> {
        if let Some(j) = joint {
            self.check_joint_index(&format!("link {name:?} joint"), j)?;
        }
        check_pose(&format!("link {name:?} placement"), &placement)?;
        check_inertia(&format!("link {name:?} inertia"), &inertia)?;
        self.links.push(Link {
            name: name.to_string(),
            joint,
            placement,
            inertia,
        });
        Ok(self.links.len() - 1)
    }

    fn check_joint_index(&self, argument: &str, joint: usize) -> Result<()> {
        if joint >= self.joints.len() {
            return Err(Error::invalid(
                argument,
                format!("an existing joint index below {}", self.joints.len()),
                joint,
            ));
        }
        Ok(())
    }

    /// The position, velocity and effort limits of joint `joint`: lower ≤ upper (either may
    /// be infinite), velocity and effort > 0 (infinite for none).
    pub fn set_limits(&mut self, joint: usize, limits: JointLimits) -> Result<()> {
        self.check_joint_index("joint", joint)?;
        let name = &self.joints[joint].name;
        let JointLimits {
            lower,
            upper,
            velocity,
            effort,
        } = limits;
        if lower.is_nan() || upper.is_nan() || lower > upper {
            return Err(Error::invalid(
                &format!("joint {name:?} limits"),
                "lower ≤ upper (numbers, not NaN)",
                format!("lower = {lower}, upper = {upper}"),
            ));
        }
        for (what, v) in [("velocity", velocity), ("effort", effort)] {
            if !(v > 0.0) {
                return Err(Error::invalid(
                    &format!("joint {name:?} {what} limit"),
                    "a number > 0 (infinity for none)",
                    v,
                ));
            }
        }
        self.joints[joint].limits = limits;
        Ok(())
    }

    /// The friction of joint `joint`: viscous B ≥ 0, Coulomb Tc⁺ ≥ 0 and Tc⁻ ≤ 0, all finite.
    pub fn set_friction(&mut self, joint: usize, friction: Friction) -> Result<()> {
        self.check_joint_index("joint", joint)?;
        let name = &self.joints[joint].name;
        let Friction {
            viscous,
            coulomb_positive,
            coulomb_negative,
        } = friction;
        for (what, v, ok) in [
            ("viscous", viscous, viscous >= 0.0),
            (
                "coulomb_positive",
                coulomb_positive,
                coulomb_positive >= 0.0,
            ),
            (
                "coulomb_negative",
                coulomb_negative,
                coulomb_negative <= 0.0,
            ),
        ] {
            if !(v.is_finite() && ok) {
                let expected = if what == "coulomb_negative" {
                    "a finite number ≤ 0"
                } else {
                    "a finite number ≥ 0"
                };
                return Err(Error::invalid(
                    &format!("joint {name:?} friction {what}"),
                    expected,
                    v,
                ));
            }
        }
        self.joints[joint].friction = friction;
        Ok(())
    }

    /// The drive of joint `joint`: rotor inertia Jm ≥ 0 and gear ratio G, finite.
    pub fn set_motor(&mut self, joint: usize, motor_inertia: f64, gear_ratio: f64) -> Result<()> {
        self.check_joint_index("joint", joint)?;
        let name = self.joints[joint].name.clone();
        check_nonnegative(&format!("joint {name:?} motor_inertia"), motor_inertia)?;
        check_finite(&format!("joint {name:?} gear_ratio"), &[gear_ratio])?;
        self.joints[joint].motor_inertia = motor_inertia;
        self.joints[joint].gear_ratio = gear_ratio;
        Ok(())
    }

    /// Gravity acceleration in the base frame (finite).
    pub fn set_gravity(&mut self, g: [f64; 3]) -> Result<()> {
        check_finite("gravity", &g)?;
        self.gravity = Vec3::from(g);
        Ok(())
    }

    /// The tool frame: `pose` in link `link` (an index returned by [`RobotBuilder::add_link`]).
    /// By default, the last link added.
    pub fn set_tool(&mut self, link: usize, pose: Pose) -> Result<()> {
        if link >= self.links.len() {
            return Err(Error::invalid(
                "tool link",
                format!("an existing link index below {}", self.links.len()),
                link,
            ));
        }
        check_pose("tool", &pose)?;
        self.tool = Some((link, pose));
        Ok(())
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
            self.add_link("tool", last, Pose::IDENTITY, Inertia::ZERO)?;
        }
        check_finite("gravity", self.gravity.as_slice())?;
        // Depth-first order: every parent precedes its children and subtrees are contiguous,
        // i.e. the parent of joint i is on the path from the root to joint i − 1. `path`
        // holds that path, so the check is O(n) in all.
        let n = self.joints.len();
        let mut path: Vec<usize> = Vec::new();
        let mut on_path = vec![false; n];
        for (i, j) in self.joints.iter().enumerate() {
            match j.parent {
                Some(p) if p >= i => {
                    return Err(Error::invalid(
                        "joints",
                        "every parent joint listed before its children",
                        format!("joint {i} with parent {p}"),
                    ));
                }
                Some(p) if !on_path[p] => {
                    return Err(Error::invalid(
                        "joints",
                        "joints in depth-first order (each subtree contiguous)",
                        format!(
                            "joint {i} below joint {p}, whose subtree ended before joint {}",
                            i - 1
                        ),
                    ));
                }
                _ => {}
            }
            while let Some(&top) = path.last() {
                if Some(top) == j.parent {
                    break;
                }
                on_path[top] = false;
                path.pop();
            }
            path.push(i);
            on_path[i] = true;
        }
        let mut subtree_end: Vec<usize> = (1..=n).collect();
        let mut depth = vec![0; n];
        for i in 0..n {
            if let Some(p) = self.joints[i].parent {
                depth[i] = depth[p] + 1;
            }
        }
        for i in (0..n).rev() {
            if let Some(p) = self.joints[i].parent {
                subtree_end[p] = subtree_end[p].max(subtree_end[i]);
            }
        }
        if let Some((link, _)) = self.tool {
            if link >= self.links.len() {
                return Err(Error::invalid(
                    "tool link",
                    format!("an existing link index below {}", self.links.len()),
                    link,
                ));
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
            j.rotation = j.rotation_shape();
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
            base: Pose::IDENTITY,
            gravity: self.gravity,
            dh,
            tool_missing: None,
            serial,
            run_start,
            subtree_end,
            depth,
            coupling: None,
            origin,
        })
    }
}
