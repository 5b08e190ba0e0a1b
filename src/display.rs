//! A readable summary of a robot: its joints, DH table and masses.

use crate::model::{JointKind, Robot};
use std::fmt;

fn limit(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.4}")
    } else if x > 0.0 {
        "inf".into()
    } else {
        "-inf".into()
    }
}

impl fmt::Display for Robot {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let g = self.gravity;
        let kind = match &self.dh {
            Some((c, _)) => format!("{} DH", c.as_str()),
            None if self.is_serial() => "serial chain".to_string(),
            None => "kinematic tree".to_string(),
        };
        writeln!(
            f,
            "Robot {:?}: {} joints ({kind}), {} links, total mass {:.4} kg, gravity [{}, {}, {}]",
            self.name,
            self.n(),
            self.links.len(),
            self.total_mass(),
            g.x,
            g.y,
            g.z
        )?;
        if let Some((_, rows)) = &self.dh {
            writeln!(
                f,
                "  {:>2} {:<6} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}  qlim",
                "j", "joint", "theta", "d", "a", "alpha", "offset", "mass", "G²Jm"
            )?;
            for (i, r) in rows.iter().enumerate() {
                let (theta, d) = match r.joint {
                    JointKind::Revolute => (format!("q{}", i + 1), format!("{:.4}", r.d)),
                    JointKind::Prismatic => (format!("{:.4}", r.theta), format!("q{}", i + 1)),
                };
                let lim = &self.joints[i].limits;
                writeln!(
                    f,
                    "  {:>2} {:<6} {:>9} {:>9} {:>9.4} {:>9.4} {:>9.4} {:>9.4} {:>9.4}  [{}, {}]",
                    i + 1,
                    r.joint.as_str(),
                    theta,
                    d,
                    r.a,
                    r.alpha,
                    r.offset,
                    r.mass,
                    r.reflected_inertia(),
                    limit(lim.lower),
                    limit(lim.upper)
                )?;
            }
        } else {
            writeln!(
                f,
                "  {:>2} {:<24} {:<9} {:<24} {:>9}  qlim",
                "j", "joint", "kind", "parent", "mass"
            )?;
            for (i, j) in self.joints.iter().enumerate() {
                let parent = j
                    .parent
                    .map(|p| self.joints[p].name.clone())
                    .unwrap_or_else(|| "(base)".into());
                writeln!(
                    f,
                    "  {:>2} {:<24} {:<9} {:<24} {:>9.4}  [{}, {}]",
                    i + 1,
                    j.name,
                    j.kind.as_str(),
                    parent,
                    j.inertia.mass,
                    limit(j.limits.lower),
                    limit(j.limits.upper)
                )?;
            }
        }
        match &self.tool_missing {
            Some(leaves) => write!(f, "  tool: none (a tree with leaves {leaves}; name a link)"),
            None => {
                let t = self.tool.trans;
                write!(
                    f,
                    "  tool: on link {:?}, offset [{:.4}, {:.4}, {:.4}]",
                    self.links[self.tool_link].name, t.x, t.y, t.z
                )
            }
        }
    }
}
