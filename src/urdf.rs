//! Robots from URDF, parsed with `urdf-rs`.
//!
//! The root link is fixed to the world (a fixed base). Revolute, continuous (one angle) and
//! prismatic joints become degrees of freedom; fixed joints merge their child's inertia into
//! the parent body, but every link keeps its own frame for poses and Jacobians. Mimic joints
//! load as independent joints (as Pinocchio does by default). Floating, planar and spherical
//! joints are refused. Joint order is a depth-first walk from the root, children in file
//! order. `<limit>` and `<dynamics damping friction>` are kept on the joints (friction is
//! applied only where the caller asks for it).

use crate::error::{Error, Result};
use crate::model::{
    inertia_from_parameters, Friction, JointKind, JointLimits, Robot, RobotBuilder,
};
use crate::spatial::{Inertia, Pose};
use std::collections::HashMap;
use std::path::Path;

fn urdf_pose(element: &str, p: &urdf_rs::Pose) -> Result<Pose> {
    if p.rpy.0.iter().chain(p.xyz.0.iter()).any(|x| !x.is_finite()) {
        return Err(Error::Urdf(format!(
            "{element}: <origin> xyz {:?} rpy {:?} must be finite",
            p.xyz.0, p.rpy.0
        )));
    }
    Ok(Pose::from_rpy_xyz(p.rpy.0, p.xyz.0))
}

/// `<limit>` and `<dynamics>` of a movable joint: limits are numbers (not NaN; velocity and
/// effort ≤ 0 mean "no limit"), damping and friction finite and ≥ 0.
fn check_joint_values(j: &urdf_rs::Joint) -> Result<()> {
    let lim = &j.limit;
    for (attribute, v) in [
        ("lower", lim.lower),
        ("upper", lim.upper),
        ("velocity", lim.velocity),
        ("effort", lim.effort),
    ] {
        if v.is_nan() {
            return Err(Error::Urdf(format!(
                "joint {:?}: <limit {attribute}> must be a number, got {v}",
                j.name
            )));
        }
    }
    if let Some(d) = &j.dynamics {
        for (attribute, v) in [("damping", d.damping), ("friction", d.friction)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::Urdf(format!(
                    "joint {:?}: <dynamics {attribute}> must be a finite number ≥ 0, got {v}",
                    j.name
                )));
            }
        }
    }
    Ok(())
}

fn link_inertia(link: &urdf_rs::Link) -> Result<Inertia> {
    let inertial = &link.inertial;
    let i = &inertial.inertia;
    let tensor = [
        [i.ixx, i.ixy, i.ixz],
        [i.ixy, i.iyy, i.iyz],
        [i.ixz, i.iyz, i.izz],
    ];
    // Validate in the inertial frame, then rotate: I_link = R·I·Rᵀ, c = xyz.
    let arg = format!("link {:?} <inertial>", link.name);
    let local = inertia_from_parameters(&arg, inertial.mass.value, [0.0; 3], tensor)?;
    let frame = urdf_pose(&arg, &inertial.origin)?;
    Ok(frame.act_inertia(&local))
}

#[cfg_attr(docsrs, doc(cfg(feature = "urdf")))]
impl Robot {
    /// A robot from URDF text. `tip` names the link that carries the tool; by default the
    /// single leaf of a serial chain (a tree has no default tool: name one to use the
    /// tool-based calls).
    ///
    /// ```
    /// let xml = r#"<robot name="pendulum">
    ///   <link name="base"/>
    ///   <link name="bob"><inertial><origin xyz="0 0 -1"/><mass value="2"/>
    ///     <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
    ///   <joint name="hinge" type="continuous"><parent link="base"/><child link="bob"/>
    ///     <axis xyz="0 1 0"/></joint>
    /// </robot>"#;
    /// let robot = robodyn::Robot::from_urdf_string(xml, None).unwrap();
    /// assert_eq!(robot.joint_names(), ["hinge"]);
    /// // H = m l² for a point mass on a 1 m rod.
    /// assert!((robot.mass_matrix(&[0.3]).unwrap()[(0, 0)] - 2.0).abs() < 1e-12);
    /// ```
    pub fn from_urdf_string(xml: &str, tip: Option<&str>) -> Result<Robot> {
        let parsed = std::panic::catch_unwind(|| urdf_rs::read_from_string(xml))
            .map_err(|_| Error::Urdf("the URDF parser failed on this document".to_string()))?
            .map_err(|e| Error::Urdf(format!("malformed URDF: {e}")))?;
        build(&parsed, tip)
    }

    /// A robot from a URDF file; see [`Robot::from_urdf_string`].
    pub fn from_urdf(path: impl AsRef<Path>, tip: Option<&str>) -> Result<Robot> {
        let path = path.as_ref();
        let xml = std::fs::read_to_string(path).map_err(|e| Error::Io {
            path: path.display().to_string(),
            message: format!("cannot read the URDF file: {e}"),
        })?;
        Robot::from_urdf_string(&xml, tip)
    }
}

fn build(urdf: &urdf_rs::Robot, tip: Option<&str>) -> Result<Robot> {
    let mut link_index: HashMap<&str, usize> = HashMap::new();
    for (i, l) in urdf.links.iter().enumerate() {
        if link_index.insert(l.name.as_str(), i).is_some() {
            return Err(Error::Urdf(format!("link {:?} is defined twice", l.name)));
        }
    }
    if urdf.links.is_empty() {
        return Err(Error::Urdf("the robot has no <link>".to_string()));
    }
    let mut joint_names: HashMap<&str, ()> = HashMap::new();
    let mut parent_of: Vec<Option<usize>> = vec![None; urdf.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); urdf.links.len()];
    for (ji, j) in urdf.joints.iter().enumerate() {
        if joint_names.insert(j.name.as_str(), ()).is_some() {
            return Err(Error::Urdf(format!("joint {:?} is defined twice", j.name)));
        }
        let find = |role: &str, name: &str| {
            link_index.get(name).copied().ok_or_else(|| {
                Error::Urdf(format!(
                    "joint {:?}: its {role} link {name:?} does not exist",
                    j.name
                ))
            })
        };
        let p = find("parent", &j.parent.link)?;
        let c = find("child", &j.child.link)?;
        if let Some(other) = parent_of[c] {
            return Err(Error::Urdf(format!(
                "link {:?} has two parent joints ({:?} and {:?})",
                j.child.link, urdf.joints[other].name, j.name
            )));
        }
        if p == c {
            return Err(Error::Urdf(format!(
                "joint {:?} connects link {:?} to itself",
                j.name, j.parent.link
            )));
        }
        parent_of[c] = Some(ji);
        children[p].push(ji);
        match j.joint_type {
            urdf_rs::JointType::Floating | urdf_rs::JointType::Planar | urdf_rs::JointType::Spherical => {
                return Err(Error::Urdf(format!(
                    "joint {:?}: type {:?} is not supported (only revolute, continuous, prismatic and fixed)",
                    j.name, j.joint_type
                )))
            }
            _ => {}
        }
    }
    let roots: Vec<usize> = (0..urdf.links.len())
        .filter(|&l| parent_of[l].is_none())
        .collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] => {
            return Err(Error::Urdf(
                "the joints form a cycle: every link has a parent, so there is no root link"
                    .to_string(),
            ))
        }
        many => {
            let names: Vec<&str> = many.iter().map(|&l| urdf.links[l].name.as_str()).collect();
            return Err(Error::Urdf(format!(
                "the links do not form one tree: several root links {names:?}"
            )));
        }
    };

    let mut b = RobotBuilder::new(&urdf.name);
    // Depth-first walk. A stack entry is a link to visit, the body it hangs from, the frame of
    // its joint in that body's joint frame, and its joint when that joint is movable; joints
    // are created when their child is visited, so that every subtree is contiguous.
    let mut visited = vec![false; urdf.links.len()];
    let mut stack: Vec<(usize, Option<usize>, Pose, Option<usize>)> =
        vec![(root, None, Pose::IDENTITY, None)];
    while let Some((l, parent_body, origin, movable)) = stack.pop() {
        visited[l] = true;
        let link = &urdf.links[l];
        let (body, placement) = match movable {
            Some(ji) => {
                let j = &urdf.joints[ji];
                let kind = if j.joint_type == urdf_rs::JointType::Prismatic {
                    JointKind::Prismatic
                } else {
                    JointKind::Revolute
                };
                let axis = j.axis.xyz.0;
                if axis.iter().any(|x| !x.is_finite()) || axis.iter().all(|x| *x == 0.0) {
                    return Err(Error::Urdf(format!(
                        "joint {:?}: axis {axis:?} is not a non-zero finite vector",
                        j.name
                    )));
                }
                check_joint_values(j)?;
                let index = b.add_joint(&j.name, parent_body, kind, axis, origin, Inertia::ZERO)?;
                let lim = &j.limit;
                // A velocity or effort limit ≤ 0 means none.
                let positive = |v: f64| if v > 0.0 { v } else { f64::INFINITY };
                let (lower, upper) = if j.joint_type == urdf_rs::JointType::Continuous {
                    (f64::NEG_INFINITY, f64::INFINITY)
                } else {
                    if lim.lower > lim.upper {
                        return Err(Error::Urdf(format!(
                            "joint {:?}: limit lower {} > upper {}",
                            j.name, lim.lower, lim.upper
                        )));
                    }
                    (lim.lower, lim.upper)
                };
                b.set_limits(
                    index,
                    JointLimits {
                        lower,
                        upper,
                        velocity: positive(lim.velocity),
                        effort: positive(lim.effort),
                    },
                )?;
                if let Some(d) = &j.dynamics {
                    b.set_friction(
                        index,
                        Friction {
                            viscous: d.damping,
                            coulomb_positive: d.friction,
                            coulomb_negative: -d.friction,
                        },
                    )?;
                }
                (Some(index), Pose::IDENTITY)
            }
            None => (parent_body, origin),
        };
        b.add_link(&link.name, body, placement, link_inertia(link)?)?;
        for &ji in children[l].iter().rev() {
            let j = &urdf.joints[ji];
            let c = link_index[j.child.link.as_str()];
            let origin = placement * urdf_pose(&format!("joint {:?}", j.name), &j.origin)?;
            let movable = matches!(
                j.joint_type,
                urdf_rs::JointType::Revolute
                    | urdf_rs::JointType::Continuous
                    | urdf_rs::JointType::Prismatic
            );
            stack.push((c, body, origin, movable.then_some(ji)));
        }
    }
    if let Some(l) = visited.iter().position(|v| !v) {
        return Err(Error::Urdf(format!(
            "link {:?} is not connected to the root link {:?} (the joints form a cycle)",
            urdf.links[l].name, urdf.links[root].name
        )));
    }
    let mut robot = b.build()?;
    // Links in the robot are in depth-first order, not file order: find leaves by name.
    let leaves: Vec<usize> = (0..urdf.links.len())
        .filter(|&l| children[l].is_empty())
        .map(|l| robot.link_index("tip", &urdf.links[l].name))
        .collect::<Result<_>>()?;
    match tip {
        Some(name) => {
            let link = robot.link_index("tip", name)?;
            robot.set_tool_link(link, None)?;
        }
        None => match default_tool(&robot, &leaves) {
            Some(l) => robot.set_tool_link(l, None)?,
            None => {
                let names: Vec<&str> = leaves
                    .iter()
                    .map(|&l| robot.links[l].name.as_str())
                    .collect();
                let missing = format!("{names:?}");
                robot.set_tool_link(0, Some(missing))?;
            }
        },
    }
    Ok(robot)
}

/// The default tool of a serial chain: its single leaf, or, when several fixed frames hang
/// off the last body, the link that the last joint moves. `None` for a tree.
fn default_tool(robot: &Robot, leaves: &[usize]) -> Option<usize> {
    if leaves.len() == 1 {
        return Some(leaves[0]);
    }
    if !robot.is_serial() || robot.n() == 0 {
        return None;
    }
    let last = Some(robot.n() - 1);
    let on_last: Vec<usize> = leaves
        .iter()
        .copied()
        .filter(|&l| robot.links[l].joint == last)
        .collect();
    match on_last.as_slice() {
        [one] => Some(*one),
        _ => robot
            .links
            .iter()
            .position(|l| l.joint == last && l.placement == Pose::IDENTITY),
    }
}
