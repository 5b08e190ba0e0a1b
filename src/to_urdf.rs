//! Writing a robot as URDF.
//!
//! Every joint becomes a URDF joint (revolute, or continuous when unbounded; prismatic)
//! between the links of its parent body and of its own body; every other named frame becomes
//! a link on a fixed joint. A body's link is its link frame that coincides with the joint
//! frame; a body without one (a standard-DH link frame sits at the far end of its body) gets
//! a massless link named `<joint>_frame`. Each link carries its own inertial parameters
//! (centre of mass and tensor about it, link axes), so the bodies' inertias are the same sums.
//! What URDF cannot say — rotor inertia and gear ratio, asymmetric Coulomb friction, gravity,
//! the tool frame — is written in elements of the `robodyn` XML namespace, which other
//! readers ignore and [`Robot::from_urdf_string`] reads back.

use crate::model::{JointKind, Robot, STANDARD_GRAVITY};
use crate::spatial::{Inertia, Mat3, Pose};
use std::collections::HashSet;
use std::fmt::Write;

/// The XML namespace of robodyn's URDF extensions (drives, gravity, tool).
pub(crate) const NAMESPACE: &str = "https://docs.rs/robodyn/urdf";

/// Roll, pitch, yaw of a rotation R = Rz(yaw)·Ry(pitch)·Rx(roll) (URDF's `rpy`); at
/// pitch = ±π/2 the yaw is taken as 0.
pub(crate) fn rpy(r: &Mat3) -> [f64; 3] {
    let cp = (r[(0, 0)] * r[(0, 0)] + r[(1, 0)] * r[(1, 0)]).sqrt();
    let pitch = (-r[(2, 0)]).atan2(cp);
    if cp > 1e-12 {
        [
            r[(2, 1)].atan2(r[(2, 2)]),
            pitch,
            r[(1, 0)].atan2(r[(0, 0)]),
        ]
    } else {
        [(-r[(1, 2)]).atan2(r[(1, 1)]), pitch, 0.0]
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

fn triple(v: &[f64]) -> String {
    format!("{:?} {:?} {:?}", v[0], v[1], v[2])
}

fn origin(pose: &Pose) -> String {
    if *pose == Pose::IDENTITY {
        return String::new();
    }
    format!(
        "<origin xyz=\"{}\" rpy=\"{}\"/>",
        triple(pose.trans.as_slice()),
        triple(&rpy(&pose.rot))
    )
}

/// A name not yet in `used`: `base`, else `base_2`, `base_3`, ...
fn unique(base: &str, used: &mut HashSet<String>) -> String {
    let mut name = base.to_string();
    let mut k = 1;
    while used.contains(&name) {
        k += 1;
        name = format!("{base}_{k}");
    }
    used.insert(name.clone());
    name
}

fn link_element(out: &mut String, name: &str, inertia: &Inertia) {
    let name = escape(name);
    if *inertia == Inertia::ZERO {
        let _ = writeln!(out, "  <link name=\"{name}\"/>");
        return;
    }
    let c = inertia.com();
    let i = inertia.inertia_com();
    let _ = writeln!(
        out,
        "  <link name=\"{name}\">\n    <inertial><origin xyz=\"{}\"/><mass value=\"{:?}\"/>\n      <inertia ixx=\"{:?}\" ixy=\"{:?}\" ixz=\"{:?}\" iyy=\"{:?}\" iyz=\"{:?}\" izz=\"{:?}\"/></inertial>\n  </link>",
        triple(c.as_slice()),
        inertia.mass,
        i[(0, 0)],
        i[(0, 1)],
        i[(0, 2)],
        i[(1, 1)],
        i[(1, 2)],
        i[(2, 2)]
    );
}

impl Robot {
    /// The robot as a URDF document, which [`Robot::from_urdf_string`] loads back to the same
    /// kinematics and dynamics (joint order, link frames, inertias, limits, friction, drives,
    /// gravity and tool).
    ///
    /// ```
    /// use robodyn::Robot;
    /// let puma = robodyn::models::puma560();
    /// let again = Robot::from_urdf_string(&puma.to_urdf(), None).unwrap();
    /// assert_eq!(again.joint_names(), puma.joint_names());
    /// let q = [0.1, -0.4, 0.3, 0.2, -0.5, 0.6];
    /// let (h1, h2) = (puma.mass_matrix(&q).unwrap(), again.mass_matrix(&q).unwrap());
    /// assert!((h1 - h2).amax() < 1e-12);
    /// let (t1, t2) = (puma.forward_kinematics(&q, None).unwrap(), again.forward_kinematics(&q, None).unwrap());
    /// assert!((t1 - t2).amax() < 1e-12);
    /// ```
    pub fn to_urdf(&self) -> String {
        match &self.coupling {
            // The full model, with a <mimic> on each mimic joint.
            Some(c) => c.full.write_urdf(&c.spec),
            None => self.write_urdf(&[]),
        }
    }

    fn write_urdf(&self, mimic: &[crate::model::MimicJoint]) -> String {
        let mut used: HashSet<String> = self.links.iter().map(|l| l.name.clone()).collect();
        let mut joint_names: HashSet<String> = self.joints.iter().map(|j| j.name.clone()).collect();
        // The root link: a base link at the base frame's origin, else a new one.
        let root = self
            .links
            .iter()
            .position(|l| l.joint.is_none() && l.placement == Pose::IDENTITY);
        let root_name = match root {
            Some(l) => self.links[l].name.clone(),
            None => unique("world", &mut used),
        };
        // Each body's link: a link frame at the joint frame, else a new massless one.
        let body_link: Vec<Option<usize>> = (0..self.n())
            .map(|i| {
                self.links
                    .iter()
                    .position(|l| l.joint == Some(i) && l.placement == Pose::IDENTITY)
            })
            .collect();
        let body_name: Vec<String> = (0..self.n())
            .map(|i| match body_link[i] {
                Some(l) => self.links[l].name.clone(),
                None => unique(&format!("{}_frame", self.joints[i].name), &mut used),
            })
            .collect();
        // Inertia given to a body directly rather than through its links goes on its link.
        let mut direct: Vec<Inertia> = self.joints.iter().map(|j| j.inertia).collect();
        for l in &self.links {
            if let Some(b) = l.joint {
                let add = l.placement.act_inertia(&l.inertia);
                let d = &mut direct[b];
                d.mass -= add.mass;
                d.h -= add.h;
                d.io -= add.io;
            }
        }
        for (b, d) in direct.iter_mut().enumerate() {
            let body = &self.joints[b].inertia;
            let scale = body.mass.abs() + body.h.amax() + body.io.amax();
            if d.mass.abs() + d.h.amax() + d.io.amax() <= 1e-12 * scale {
                *d = Inertia::ZERO;
            }
        }

        let mut out = String::new();
        let _ = writeln!(
            out,
            "<?xml version=\"1.0\"?>\n<robot name=\"{}\" xmlns:robodyn=\"{NAMESPACE}\">",
            escape(&self.name)
        );
        if root.is_none() {
            link_element(&mut out, &root_name, &Inertia::ZERO);
        }
        for (k, l) in self.links.iter().enumerate() {
            let mut inertia = l.inertia;
            if let Some(b) = l.joint {
                if body_link[b] == Some(k) {
                    inertia += direct[b];
                }
            }
            link_element(&mut out, &l.name, &inertia);
        }
        for i in 0..self.n() {
            if body_link[i].is_none() {
                link_element(&mut out, &body_name[i], &direct[i]);
            }
        }
        let parent_link = |b: Option<usize>| match b {
            Some(b) => body_name[b].as_str(),
            None => root_name.as_str(),
        };

        // Joints in an order whose depth-first walk gives back the joint and link order:
        // each joint when the first link of its body comes (its link-less predecessors first).
        let mut written = vec![false; self.n()];
        let write_joint = |out: &mut String, i: usize| {
            let j = &self.joints[i];
            let lim = &j.limits;
            let bounded = lim.lower.is_finite() || lim.upper.is_finite();
            let kind = match j.kind {
                JointKind::Revolute if !bounded => "continuous",
                JointKind::Revolute => "revolute",
                JointKind::Prismatic => "prismatic",
            };
            let _ = write!(
                out,
                "  <joint name=\"{}\" type=\"{kind}\"><parent link=\"{}\"/><child link=\"{}\"/>\n    {}<axis xyz=\"{}\"/>",
                escape(&j.name),
                escape(parent_link(j.parent)),
                escape(&body_name[i]),
                origin(&j.placement),
                triple(j.axis.as_slice())
            );
            // urdfdom wants effort and velocity on every <limit> (0: none, as robodyn reads
            // it), and a <limit> on every revolute and prismatic joint.
            let none_is_zero = |v: f64| if v.is_finite() { v } else { 0.0 };
            let rates = lim.velocity.is_finite() || lim.effort.is_finite();
            if kind != "continuous" || rates {
                let _ = write!(out, "<limit");
                if kind != "continuous" {
                    let _ = write!(out, " lower=\"{:?}\" upper=\"{:?}\"", lim.lower, lim.upper);
                }
                let _ = write!(
                    out,
                    " effort=\"{:?}\" velocity=\"{:?}\"/>",
                    none_is_zero(lim.effort),
                    none_is_zero(lim.velocity)
                );
            }
            let f = &j.friction;
            if f.viscous != 0.0 || f.coulomb_positive != 0.0 || f.coulomb_negative != 0.0 {
                let _ = write!(
                    out,
                    "<dynamics damping=\"{:?}\" friction=\"{:?}\"/>",
                    f.viscous, f.coulomb_positive
                );
            }
            if j.motor_inertia != 0.0
                || j.gear_ratio != 1.0
                || f.coulomb_negative != -f.coulomb_positive
            {
                let _ = write!(
                    out,
                    "\n    <robodyn:drive motor_inertia=\"{:?}\" gear_ratio=\"{:?}\" coulomb_negative=\"{:?}\"/>",
                    j.motor_inertia, j.gear_ratio, f.coulomb_negative
                );
            }
            if let Some(m) = mimic.iter().find(|m| m.joint == j.name) {
                let _ = write!(
                    out,
                    "\n    <mimic joint=\"{}\" multiplier=\"{:?}\" offset=\"{:?}\"/>",
                    escape(&m.mimicked),
                    m.multiplier,
                    m.offset
                );
            }
            let _ = writeln!(out, "</joint>");
        };
        let mut fixed = |out: &mut String, parent: &str, child: &str, pose: &Pose| {
            let name = unique(&format!("{child}_fixed"), &mut joint_names);
            let _ = writeln!(
                out,
                "  <joint name=\"{}\" type=\"fixed\"><parent link=\"{}\"/><child link=\"{}\"/>{}</joint>",
                escape(&name),
                escape(parent),
                escape(child),
                origin(pose)
            );
        };
        let linkless: Vec<bool> = (0..self.n())
            .map(|i| !self.links.iter().any(|l| l.joint == Some(i)))
            .collect();
        for (k, l) in self.links.iter().enumerate() {
            if Some(k) == root {
                continue;
            }
            if let Some(b) = l.joint {
                for i in 0..=b {
                    if !written[i] && (i == b || linkless[i]) {
                        write_joint(&mut out, i);
                        written[i] = true;
                    }
                }
                if body_link[b] == Some(k) {
                    continue;
                }
            }
            fixed(&mut out, parent_link(l.joint), &l.name, &l.placement);
        }
        for (i, done) in written.iter().enumerate() {
            if !done {
                write_joint(&mut out, i);
            }
        }
        if self.gravity.as_slice() != STANDARD_GRAVITY {
            let _ = writeln!(
                out,
                "  <robodyn:gravity xyz=\"{}\"/>",
                triple(self.gravity.as_slice())
            );
        }
        if self.tool_missing.is_none() {
            let _ = writeln!(
                out,
                "  <robodyn:tool link=\"{}\" xyz=\"{}\" rpy=\"{}\"/>",
                escape(&self.links[self.tool_link].name),
                triple(self.tool.trans.as_slice()),
                triple(&rpy(&self.tool.rot))
            );
        }
        out.push_str("</robot>\n");
        out
    }
}
