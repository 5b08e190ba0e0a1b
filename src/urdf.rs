//! Robots from URDF, read with `roxmltree`.
//!
//! The loader takes what a dynamics model needs — links with their `<inertial>`, joints with
//! `<origin>`, `<axis>`, `<limit>`, `<dynamics>` and `<mimic>` — and ignores everything else
//! as urdfdom does: `<visual>`, `<collision>`, `<material>` and `<texture>`, `<gazebo>`,
//! `<transmission>`, `<calibration>`, `<safety_controller>`, unknown elements and
//! attributes, and elements or attributes in another XML namespace (prefixes that a xacro
//! run left undeclared included). An `<inertial>` without `<inertia>` has a zero tensor,
//! without `<mass>` zero mass; a link without `<inertial>` is massless.
//!
//! The root link is fixed to the world (a fixed base). Revolute, continuous (one angle) and
//! prismatic joints become degrees of freedom; fixed joints merge their child's inertia into
//! the parent body, but every link keeps its own frame for poses and Jacobians. Mimic joints
//! load as independent joints (as Pinocchio does by default), or coupled to the joint they
//! mimic with [`UrdfOptions::mimic`]. A `floating` joint from a massless root link (the
//! world) is the free joint of a floating base ([`UrdfOptions::floating_base`]); other
//! floating joints, planar and spherical joints are refused. Joint order is a depth-first walk from the root, children in file
//! order. `<limit>` and `<dynamics damping friction>` are kept on the joints (friction is
//! applied only where the caller asks for it); a movable joint without `<limit>` has none.
//!
//! Inertia tensors that no mass distribution has (not positive semi-definite, or breaking
//! the triangle inequality) load, and are reported ([`Robot::from_urdf_string_with`],
//! [`Robot::check_physical`]); [`UrdfOptions::strict`] refuses them. The errors that remain
//! (malformed XML, no root or several, cycles, unknown links, duplicate names, numbers that
//! are not finite, negative masses) name the element and its line.

use crate::error::{check_nonnegative, Error, Result};
use crate::model::{
    inertia_finding, Friction, JointKind, JointLimits, MimicJoint, PhysicalFinding, Robot,
    RobotBuilder,
};
use crate::spatial::{Inertia, Mat3, Pose, Vec3};
use crate::to_urdf::NAMESPACE;
use roxmltree::{Document, Node};
use std::collections::HashMap;
use std::path::Path;

/// How to load a URDF: the tool link and how strict to be about inertias.
///
/// ```
/// let xml = r#"<robot name="r"><link name="a"/>
///   <link name="b"><inertial><mass value="1"/>
///     <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="3"/></inertial></link>
///   <joint name="j" type="continuous"><parent link="a"/><child link="b"/></joint></robot>"#;
/// use robodyn::{Robot, UrdfOptions};
/// // Principal moments 1, 1, 3 break the triangle inequality: a finding, not an error ...
/// let (robot, findings) = Robot::from_urdf_string_with(xml, &UrdfOptions::default()).unwrap();
/// assert_eq!(robot.n(), 1);
/// assert_eq!(findings[0].link, "b");
/// // ... unless the load is strict.
/// let strict = UrdfOptions { strict: true, ..UrdfOptions::default() };
/// let e = Robot::from_urdf_string_with(xml, &strict).unwrap_err().to_string();
/// assert!(e.contains("link \"b\"") && e.contains("triangle inequality"));
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UrdfOptions {
    /// The link that carries the tool. By default the single leaf of the link tree; for a
    /// serial chain that ends in several fixed frames (UR5's `ee_link` and `tool0`), the last
    /// of them in the depth-first walk (`tool0`). A tree has no default tool: name one to use
    /// the tool-based calls.
    pub tip: Option<String>,
    /// Refuse inertias that are not physically consistent (see [`Robot::check_physical`]).
    pub strict: bool,
    /// Enforce `<mimic>`: a movable joint with `<mimic joint multiplier offset>` follows the
    /// joint it names, q = multiplier·q_named + offset, and is not a coordinate of the robot
    /// (see [`Robot::with_mimic`]). Off by default: mimic joints load as independent joints.
    pub mimic: bool,
    /// Load for a floating base ([`crate::FloatingRobot::from_urdf`]): a `floating` joint
    /// from a massless root link (the world) to the robot's base is the free joint itself,
    /// and the robot is the tree from that base (the world link and the joint left out).
    /// Without it such a joint is an error that says to load the robot on a floating base.
    pub floating_base: bool,
}

/// What a URDF load gives: the robot, the physical inconsistencies of its inertias, and the
/// `floating` joint that [`UrdfOptions::floating_base`] took as the free joint, if any.
#[derive(Debug, Clone)]
pub struct UrdfLoad {
    pub robot: Robot,
    pub findings: Vec<PhysicalFinding>,
    pub floating_joint: Option<String>,
}

/// Loads URDF text as [`Robot::from_urdf_string_with`] does, and says which floating
/// joint, if any, the load took as the free joint (with `options.floating_base`).
pub fn load_urdf_string(xml: &str, options: &UrdfOptions) -> Result<UrdfLoad> {
    let declared;
    let doc = match Document::parse_with_options(xml, parsing_options()) {
        Ok(doc) => doc,
        Err(roxmltree::Error::UnknownNamespace(..)) => {
            declared = declare_prefixes(xml)?;
            Document::parse_with_options(&declared, parsing_options()).map_err(malformed)?
        }
        Err(e) => return Err(malformed(e)),
    };
    build(&doc, options)
}

/// [`load_urdf_string`] of a file.
pub fn load_urdf(path: impl AsRef<Path>, options: &UrdfOptions) -> Result<UrdfLoad> {
    let path = path.as_ref();
    let xml = std::fs::read_to_string(path).map_err(|e| Error::Io {
        path: path.display().to_string(),
        message: format!("cannot read the URDF file: {e}"),
    })?;
    load_urdf_string(&xml, options)
}

/// The line of the byte offset `start` of the document's text (error paths only: O(size)).
#[cold]
fn line_at(doc: &Document<'_>, start: usize) -> u32 {
    doc.text_pos_at(start).row
}

fn urdf_error(node: Node<'_, '_>, what: impl std::fmt::Display) -> Error {
    let pos = node.document().text_pos_at(node.range().start);
    Error::Urdf(format!("line {}: {what}", pos.row))
}

/// Elements of the URDF vocabulary: in the root element's namespace (none, normally).
fn children<'a, 'input: 'a>(
    node: Node<'a, 'input>,
    name: &'a str,
) -> impl Iterator<Item = Node<'a, 'input>> + 'a {
    let ns = node.document().root_element().tag_name().namespace();
    node.children().filter(move |c| {
        c.is_element() && c.tag_name().name() == name && c.tag_name().namespace() == ns
    })
}

fn child<'a, 'input: 'a>(node: Node<'a, 'input>, name: &'a str) -> Option<Node<'a, 'input>> {
    children(node, name).next()
}

/// An element of robodyn's own namespace (what [`Robot::to_urdf`] writes beyond URDF).
fn extension<'a, 'input: 'a>(node: Node<'a, 'input>, name: &str) -> Option<Node<'a, 'input>> {
    node.children().find(|c| {
        c.is_element() && c.tag_name().name() == name && c.tag_name().namespace() == Some(NAMESPACE)
    })
}

/// A number attribute; `None` when absent.
fn number(node: Node<'_, '_>, element: &str, attribute: &str) -> Result<Option<f64>> {
    match node.attribute(attribute) {
        None => Ok(None),
        Some(text) => text.trim().parse::<f64>().map(Some).map_err(|_| {
            urdf_error(
                node,
                format!(
                    "{element}: <{} {attribute}> must be a number, got {text:?}",
                    node.tag_name().name()
                ),
            )
        }),
    }
}

/// A finite number attribute, `default` when absent.
fn finite(node: Node<'_, '_>, element: &str, attribute: &str, default: f64) -> Result<f64> {
    let v = number(node, element, attribute)?.unwrap_or(default);
    if !v.is_finite() {
        return Err(urdf_error(
            node,
            format!(
                "{element}: <{} {attribute}> must be finite, got {v}",
                node.tag_name().name()
            ),
        ));
    }
    Ok(v)
}

/// A three-vector attribute ("x y z"), `default` when absent; finite.
fn triple(
    node: Node<'_, '_>,
    element: &str,
    attribute: &str,
    default: [f64; 3],
) -> Result<[f64; 3]> {
    let Some(text) = node.attribute(attribute) else {
        return Ok(default);
    };
    let tag = node.tag_name().name();
    let parts: Vec<&str> = text.split_whitespace().collect();
    let bad = || {
        urdf_error(
            node,
            format!("{element}: <{tag} {attribute}> must be three finite numbers, got {text:?}"),
        )
    };
    if parts.len() != 3 {
        return Err(bad());
    }
    let mut v = [0.0; 3];
    for (x, p) in v.iter_mut().zip(&parts) {
        *x = p.parse::<f64>().map_err(|_| bad())?;
        if !x.is_finite() {
            return Err(bad());
        }
    }
    Ok(v)
}

/// The pose of an `<origin>` child (identity when absent).
fn origin(node: Node<'_, '_>, element: &str) -> Result<Pose> {
    match child(node, "origin") {
        None => Ok(Pose::IDENTITY),
        Some(o) => {
            let xyz = triple(o, element, "xyz", [0.0; 3])?;
            let rpy = triple(o, element, "rpy", [0.0; 3])?;
            Ok(Pose::from_rpy_xyz(rpy, xyz))
        }
    }
}

fn required<'a>(node: Node<'a, '_>, element: &str, attribute: &str) -> Result<&'a str> {
    node.attribute(attribute).ok_or_else(|| {
        urdf_error(
            node,
            format!(
                "{element}: <{}> has no {attribute} attribute",
                node.tag_name().name()
            ),
        )
    })
}

struct UrdfLink {
    name: String,
    /// Byte offset of the element in the text: its line is counted only for an error
    /// message (counting it for every link made loading quadratic in the file's size).
    start: usize,
    /// The link's inertia in the link frame.
    inertia: Inertia,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum UrdfJointType {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
    Floating,
}

struct UrdfJoint {
    name: String,
    kind: UrdfJointType,
    parent: String,
    child: String,
    origin: Pose,
    axis: [f64; 3],
    limits: JointLimits,
    friction: Option<Friction>,
    /// Rotor inertia and gear ratio (robodyn's `<drive>`).
    drive: Option<(f64, f64)>,
}

/// The link's inertia in its frame: `<inertial>` with `<origin>` (I_link = R·I·Rᵀ about
/// c = xyz), `<mass value>` (0 when absent) and `<inertia>` (entries 0 when absent).
fn parse_link(node: Node<'_, '_>) -> Result<UrdfLink> {
    let name = required(node, "link", "name")?.to_string();
    let element = format!("link {name:?}");
    let start = node.range().start;
    let inertia = match child(node, "inertial") {
        None => Inertia::ZERO,
        Some(inertial) => {
            let element = format!("{element} <inertial>");
            let frame = origin(inertial, &element)?;
            let mass = match child(inertial, "mass") {
                None => 0.0,
                Some(m) => {
                    let v = finite(m, &element, "value", 0.0)?;
                    check_nonnegative(&format!("{element} mass"), v)
                        .map_err(|e| urdf_error(m, e))?;
                    v
                }
            };
            let tensor = match child(inertial, "inertia") {
                None => Mat3::zeros(),
                Some(i) => {
                    let mut e = [0.0; 6];
                    for (v, a) in e.iter_mut().zip(["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]) {
                        *v = finite(i, &element, a, 0.0)?;
                    }
                    Mat3::new(e[0], e[1], e[2], e[1], e[3], e[4], e[2], e[4], e[5])
                }
            };
            frame.act_inertia(&Inertia::from_com(mass, Vec3::zeros(), tensor))
        }
    };
    Ok(UrdfLink {
        name,
        start,
        inertia,
    })
}

fn parse_joint(node: Node<'_, '_>) -> Result<UrdfJoint> {
    let name = required(node, "joint", "name")?.to_string();
    let element = format!("joint {name:?}");
    let kind = match required(node, &element, "type")? {
        "revolute" => UrdfJointType::Revolute,
        "continuous" => UrdfJointType::Continuous,
        "prismatic" => UrdfJointType::Prismatic,
        "fixed" => UrdfJointType::Fixed,
        "floating" => UrdfJointType::Floating,
        other @ ("planar" | "spherical") => {
            return Err(urdf_error(
                node,
                format!("{element}: type {other:?} is not supported (only revolute, continuous, prismatic, fixed, and floating from the root link)"),
            ))
        }
        other => {
            return Err(urdf_error(
                node,
                format!("{element}: unknown joint type {other:?} (expected revolute, continuous, prismatic or fixed)"),
            ))
        }
    };
    let link_of = |role: &str| -> Result<String> {
        let c = child(node, role)
            .ok_or_else(|| urdf_error(node, format!("{element}: no <{role}> element")))?;
        Ok(required(c, &element, "link")?.to_string())
    };
    let parent = link_of("parent")?;
    let child_link = link_of("child")?;
    let pose = origin(node, &element)?;
    let axis = match child(node, "axis") {
        None => [1.0, 0.0, 0.0],
        Some(a) => {
            let v = triple(a, &element, "xyz", [1.0, 0.0, 0.0])?;
            if kind != UrdfJointType::Fixed && v.iter().all(|x| *x == 0.0) {
                return Err(urdf_error(
                    a,
                    format!("{element}: axis {v:?} is not a non-zero finite vector"),
                ));
            }
            v
        }
    };
    // A velocity or effort limit ≤ 0 means none; lower and upper default to 0 (urdfdom).
    let mut limits = JointLimits::default();
    if let Some(l) = child(node, "limit") {
        let get = |attribute: &str, default: f64| -> Result<f64> {
            let v = number(l, &element, attribute)?.unwrap_or(default);
            if v.is_nan() {
                return Err(urdf_error(
                    l,
                    format!("{element}: <limit {attribute}> must be a number, got NaN"),
                ));
            }
            Ok(v)
        };
        let (lower, upper) = (get("lower", 0.0)?, get("upper", 0.0)?);
        let positive = |v: f64| if v > 0.0 { v } else { f64::INFINITY };
        limits.velocity = positive(get("velocity", 0.0)?);
        limits.effort = positive(get("effort", 0.0)?);
        if kind != UrdfJointType::Continuous {
            if lower > upper {
                return Err(urdf_error(
                    l,
                    format!("{element}: limit lower {lower} > upper {upper}"),
                ));
            }
            limits.lower = lower;
            limits.upper = upper;
        }
    }
    let friction = match child(node, "dynamics") {
        None => None,
        Some(d) => {
            let get = |attribute: &str| -> Result<f64> {
                let v = number(d, &element, attribute)?.unwrap_or(0.0);
                if !(v.is_finite() && v >= 0.0) {
                    return Err(urdf_error(
                        d,
                        format!("{element}: <dynamics {attribute}> must be a finite number ≥ 0, got {v}"),
                    ));
                }
                Ok(v)
            };
            let (viscous, coulomb) = (get("damping")?, get("friction")?);
            Some(Friction {
                viscous,
                coulomb_positive: coulomb,
                coulomb_negative: -coulomb,
            })
        }
    };
    let mut friction = friction;
    let drive = match extension(node, "drive") {
        None => None,
        Some(d) => {
            let motor_inertia = finite(d, &element, "motor_inertia", 0.0)?;
            let gear_ratio = finite(d, &element, "gear_ratio", 1.0)?;
            if let Some(negative) = number(d, &element, "coulomb_negative")? {
                let f = friction.get_or_insert_with(Friction::default);
                f.coulomb_negative = negative;
            }
            Some((motor_inertia, gear_ratio))
        }
    };
    Ok(UrdfJoint {
        name,
        kind,
        parent,
        child: child_link,
        origin: pose,
        axis,
        limits,
        friction,
        drive,
    })
}

fn parsing_options<'a>() -> roxmltree::ParsingOptions<'a> {
    roxmltree::ParsingOptions {
        allow_dtd: true,
        ..roxmltree::ParsingOptions::default()
    }
}

fn malformed(e: roxmltree::Error) -> Error {
    Error::Urdf(format!("malformed URDF: {e}"))
}

/// `xml` with `xmlns:prefix` declarations added to the root element's start tag for every
/// prefix that is used undeclared (on the same line, so that line numbers stay).
fn declare_prefixes(xml: &str) -> Result<String> {
    let mut text = xml.to_string();
    let mut declared: Vec<String> = Vec::new();
    loop {
        let parsed = Document::parse_with_options(&text, parsing_options()).map(|_| ());
        match parsed {
            Ok(_) => return Ok(text),
            Err(roxmltree::Error::UnknownNamespace(prefix, pos))
                if !declared.contains(&prefix) && declared.len() < 64 =>
            {
                let at = root_name_end(&text).ok_or_else(|| {
                    Error::Urdf(format!(
                        "malformed URDF: unknown namespace prefix {prefix:?} at {pos}"
                    ))
                })?;
                text.insert_str(at, &format!(" xmlns:{prefix}=\"urn:undeclared:{prefix}\""));
                declared.push(prefix);
            }
            Err(e) => return Err(malformed(e)),
        }
    }
}

/// The byte offset just past the root element's name in its start tag.
fn root_name_end(xml: &str) -> Option<usize> {
    let bytes = xml.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'<' {
            let rest = &xml[i + 1..];
            if rest.starts_with("!--") {
                i += 4 + rest.find("-->")? + 3;
                continue;
            }
            if rest.starts_with('?') || rest.starts_with('!') {
                i += 1 + rest.find('>')? + 1;
                continue;
            }
            let name_len = rest
                .find(|c: char| c.is_whitespace() || c == '>' || c == '/')
                .unwrap_or(rest.len());
            return Some(i + 1 + name_len);
        }
        i += 1;
    }
    None
}

impl Robot {
    /// A robot from URDF text. `tip` names the link that carries the tool; by default the
    /// last frame of a serial chain (its single leaf, or of several fixed frames on the last
    /// body, such as UR5's `ee_link` and `tool0`, the last in file order: `tool0`). A tree
    /// has no default tool: name one to use the tool-based calls. Inertias that are not physically consistent load; see
    /// [`Robot::from_urdf_string_with`] for the findings and a strict load.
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
        let options = UrdfOptions {
            tip: tip.map(str::to_string),
            ..UrdfOptions::default()
        };
        Robot::from_urdf_string_with(xml, &options).map(|(robot, _)| robot)
    }

    /// A robot from a URDF file; see [`Robot::from_urdf_string`].
    pub fn from_urdf(path: impl AsRef<Path>, tip: Option<&str>) -> Result<Robot> {
        let options = UrdfOptions {
            tip: tip.map(str::to_string),
            ..UrdfOptions::default()
        };
        Robot::from_urdf_with(path, &options).map(|(robot, _)| robot)
    }

    /// A robot from URDF text, with the physical inconsistencies of its links' inertias
    /// (empty for a consistent model; an error instead when `options.strict`).
    pub fn from_urdf_string_with(
        xml: &str,
        options: &UrdfOptions,
    ) -> Result<(Robot, Vec<PhysicalFinding>)> {
        load_urdf_string(xml, options).map(|l| (l.robot, l.findings))
    }

    /// A robot from a URDF file, with its findings; see [`Robot::from_urdf_string_with`].
    pub fn from_urdf_with(
        path: impl AsRef<Path>,
        options: &UrdfOptions,
    ) -> Result<(Robot, Vec<PhysicalFinding>)> {
        load_urdf(path, options).map(|l| (l.robot, l.findings))
    }
}

fn build(doc: &Document<'_>, options: &UrdfOptions) -> Result<UrdfLoad> {
    let root_element = doc.root_element();
    if root_element.tag_name().name() != "robot" {
        return Err(urdf_error(
            root_element,
            format!(
                "the root element is <{}>, expected <robot>",
                root_element.tag_name().name()
            ),
        ));
    }
    let name = root_element.attribute("name").unwrap_or("robot");
    let links: Vec<UrdfLink> = children(root_element, "link")
        .map(parse_link)
        .collect::<Result<_>>()?;
    let joint_nodes: Vec<Node<'_, '_>> = children(root_element, "joint").collect();
    let joints: Vec<UrdfJoint> = joint_nodes
        .iter()
        .map(|n| parse_joint(*n))
        .collect::<Result<_>>()?;

    let mut findings = Vec::new();
    for (l, node) in links.iter().zip(children(root_element, "link")) {
        if let Some(f) = inertia_finding(&l.name, &l.inertia) {
            if options.strict {
                return Err(urdf_error(
                    node,
                    format!("{f} (strict load: physically consistent inertias only)"),
                ));
            }
            findings.push(f);
        }
    }

    let mut link_index: HashMap<&str, usize> = HashMap::new();
    for (i, l) in links.iter().enumerate() {
        if link_index.insert(l.name.as_str(), i).is_some() {
            return Err(Error::Urdf(format!(
                "line {}: link {:?} is defined twice",
                line_at(doc, l.start),
                l.name
            )));
        }
    }
    if links.is_empty() {
        return Err(urdf_error(root_element, "the robot has no <link>"));
    }
    let mut joint_names: HashMap<&str, ()> = HashMap::new();
    let mut parent_of: Vec<Option<usize>> = vec![None; links.len()];
    let mut children_of: Vec<Vec<usize>> = vec![Vec::new(); links.len()];
    for (ji, j) in joints.iter().enumerate() {
        let node = joint_nodes[ji];
        if joint_names.insert(j.name.as_str(), ()).is_some() {
            return Err(urdf_error(
                node,
                format!("joint {:?} is defined twice", j.name),
            ));
        }
        let find = |role: &str, name: &str| {
            link_index.get(name).copied().ok_or_else(|| {
                urdf_error(
                    node,
                    format!(
                        "joint {:?}: its {role} link {name:?} does not exist",
                        j.name
                    ),
                )
            })
        };
        let p = find("parent", &j.parent)?;
        let c = find("child", &j.child)?;
        if let Some(other) = parent_of[c] {
            return Err(urdf_error(
                node,
                format!(
                    "link {:?} has two parent joints ({:?} and {:?})",
                    j.child, joints[other].name, j.name
                ),
            ));
        }
        if p == c {
            return Err(urdf_error(
                node,
                format!("joint {:?} connects link {:?} to itself", j.name, j.parent),
            ));
        }
        parent_of[c] = Some(ji);
        children_of[p].push(ji);
    }
    let roots: Vec<usize> = (0..links.len())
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
            let names: Vec<String> = many
                .iter()
                .map(|&l| {
                    format!(
                        "{:?} (line {})",
                        links[l].name,
                        line_at(doc, links[l].start)
                    )
                })
                .collect();
            return Err(Error::Urdf(format!(
                "the links do not form one tree: several root links {}",
                names.join(", ")
            )));
        }
    };

    let world = root;
    let root = floating_root(
        doc,
        &links,
        &joints,
        &joint_nodes,
        &children_of,
        world,
        options,
    )?;
    for ji in (0..joints.len()).filter(|&ji| joints[ji].kind == UrdfJointType::Floating) {
        if parent_of[root] != Some(ji) {
            return Err(urdf_error(
                joint_nodes[ji],
                format!(
                    "joint {:?}: a floating joint is supported only from a massless root link \
                     (the world) to the robot's base",
                    joints[ji].name
                ),
            ));
        }
    }

    let mut b = RobotBuilder::new(name);
    // Depth-first walk. A stack entry is a link to visit, the body it hangs from, the frame of
    // its joint in that body's joint frame, and its joint when that joint is movable; joints
    // are created when their child is visited, so that every subtree is contiguous.
    let mut visited = vec![false; links.len()];
    visited[world] = true;
    let mut stack: Vec<(usize, Option<usize>, Pose, Option<usize>)> =
        vec![(root, None, Pose::IDENTITY, None)];
    while let Some((l, parent_body, placement_in_body, movable)) = stack.pop() {
        visited[l] = true;
        let link = &links[l];
        let (body, placement) = match movable {
            Some(ji) => {
                let j = &joints[ji];
                let kind = if j.kind == UrdfJointType::Prismatic {
                    JointKind::Prismatic
                } else {
                    JointKind::Revolute
                };
                let index = b.add_joint(
                    &j.name,
                    parent_body,
                    kind,
                    j.axis,
                    placement_in_body,
                    Inertia::ZERO,
                )?;
                b.set_limits(index, j.limits)?;
                if let Some(f) = j.friction {
                    b.set_friction(index, f)?;
                }
                if let Some((motor_inertia, gear_ratio)) = j.drive {
                    b.set_motor(index, motor_inertia, gear_ratio)?;
                }
                (Some(index), Pose::IDENTITY)
            }
            None => (parent_body, placement_in_body),
        };
        b.add_link(&link.name, body, placement, link.inertia)
            .map_err(|e| Error::Urdf(format!("line {}: {e}", line_at(doc, link.start))))?;
        for &ji in children_of[l].iter().rev() {
            let j = &joints[ji];
            let c = link_index[j.child.as_str()];
            let origin = placement * j.origin;
            let movable = j.kind != UrdfJointType::Fixed;
            stack.push((c, body, origin, movable.then_some(ji)));
        }
    }
    if let Some(l) = visited.iter().position(|v| !v) {
        return Err(Error::Urdf(format!(
            "line {}: link {:?} is not connected to the root link {:?} (the joints form a cycle)",
            line_at(doc, links[l].start),
            links[l].name,
            links[root].name
        )));
    }
    if let Some(g) = extension(root_element, "gravity") {
        b.set_gravity(triple(g, "robot", "xyz", [0.0, 0.0, -9.81])?)?;
    }
    let mut robot = b.build()?;
    // Links in the robot are in depth-first order, not file order: find leaves by name.
    let leaves: Vec<usize> = (0..links.len())
        .filter(|&l| children_of[l].is_empty())
        .map(|l| robot.link_index("tip", &links[l].name))
        .collect::<Result<_>>()?;
    let written_tool = extension(root_element, "tool");
    match options.tip.as_deref() {
        None if written_tool.is_some() => {
            let t = written_tool.expect("checked");
            let link = robot.link_index("tool", required(t, "robot", "link")?)?;
            robot.set_tool_link(link, None)?;
            let xyz = triple(t, "robot", "xyz", [0.0; 3])?;
            let rpy = triple(t, "robot", "rpy", [0.0; 3])?;
            let pose = Pose::from_rpy_xyz(rpy, xyz);
            if pose != Pose::IDENTITY {
                robot = robot.with_tool(pose, None)?;
            }
        }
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
    if options.mimic {
        // Read only when asked for: without mimic=True a <mimic> is ignored, whatever it holds.
        let mut mimic = Vec::new();
        for (j, node) in joints.iter().zip(&joint_nodes) {
            let Some(m) = child(*node, "mimic").filter(|_| j.kind != UrdfJointType::Fixed) else {
                continue;
            };
            let element = format!("joint {:?}", j.name);
            let mimicked = required(m, &element, "joint")?;
            let movable = joints
                .iter()
                .any(|k| k.name == mimicked && k.kind != UrdfJointType::Fixed);
            if !movable {
                return Err(urdf_error(
                    m,
                    format!("{element}: <mimic joint> names {mimicked:?}, which is not a movable joint of the robot"),
                ));
            }
            mimic.push(MimicJoint {
                joint: j.name.clone(),
                mimicked: mimicked.to_string(),
                multiplier: finite(m, &element, "multiplier", 1.0)?,
                offset: finite(m, &element, "offset", 0.0)?,
            });
        }
        robot = robot.with_mimic(&mimic)?;
    }
    let floating_joint =
        (root != world).then(|| joints[parent_of[root].expect("floating")].name.clone());
    Ok(UrdfLoad {
        robot,
        findings,
        floating_joint,
    })
}

/// The default tool: the single leaf of the link tree; else, for a serial chain (every
/// joint's parent the joint before it), the last frame of the chain — of the leaves that the
/// last joint carries (fixed frames such as UR5's `ee_link` and `tool0`), the last in the
/// depth-first walk, children in file order (`tool0`), as ROS tools expect. `None` for a
/// tree, whose tool must be named.
/// The root of the robot's tree: `root`, or, where `root` is a massless link whose only
/// joint is `floating` (a world link) and `options.floating_base` asks for it, that joint's
/// child. A floating joint without `floating_base` is an error that says so.
#[allow(clippy::too_many_arguments)]
fn floating_root(
    doc: &Document<'_>,
    links: &[UrdfLink],
    joints: &[UrdfJoint],
    joint_nodes: &[Node<'_, '_>],
    children_of: &[Vec<usize>],
    root: usize,
    options: &UrdfOptions,
) -> Result<usize> {
    let [ji] = children_of[root].as_slice() else {
        return Ok(root);
    };
    let joint = &joints[*ji];
    if joint.kind != UrdfJointType::Floating {
        return Ok(root);
    }
    let node = joint_nodes[*ji];
    let name = &joint.name;
    if !options.floating_base {
        return Err(urdf_error(
            node,
            format!(
                "joint {name:?}: a floating joint from the root link: load the robot on a \
                 floating base (FloatingRobot::from_urdf; in Python \
                 Robot.from_urdf(..., floating_base=True))"
            ),
        ));
    }
    if links[root].inertia.mass != 0.0 {
        return Err(urdf_error(
            node,
            format!(
                "joint {name:?}: a floating joint from a root link with mass (line {}): the \
                 root link of a floating joint is the world",
                line_at(doc, links[root].start)
            ),
        ));
    }
    let o = &joint.origin;
    if (o.rot - Mat3::identity()).amax() > 1e-12 || o.trans.amax() > 1e-12 {
        return Err(urdf_error(
            node,
            format!("joint {name:?}: a floating joint with an <origin> other than the identity"),
        ));
    }
    Ok(links
        .iter()
        .position(|l| l.name == joint.child)
        .expect("the joint's child exists"))
}

fn default_tool(robot: &Robot, leaves: &[usize]) -> Option<usize> {
    if leaves.len() == 1 {
        return Some(leaves[0]);
    }
    if !robot.is_serial() || robot.n() == 0 {
        return None;
    }
    let last = Some(robot.n() - 1);
    // Links are in depth-first order: the largest index is the last frame walked.
    leaves
        .iter()
        .copied()
        .filter(|&l| robot.links[l].joint == last)
        .max()
}
