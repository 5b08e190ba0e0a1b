//! Reduced models: joints locked at given positions.
//!
//! Locking joint i at qᵢ turns it into a fixed joint: its body is rigidly attached to its
//! parent's at the pose placementᵢ·exp(Sᵢqᵢ), its inertia merges into the parent body, and
//! its child joints hang from the parent body at the composed placement (Pinocchio's
//! `buildReducedModel` does the same). The remaining joints keep their order, and every
//! link keeps its frame, so that the reduced model's poses, Jacobian columns and dynamics
//! are those of the full model with the locked joints held: H_red = H[f, f],
//! τ_red = τ(q, q̇, q̈)[f] with q̇ᵢ = q̈ᵢ = 0 on the locked joints (f the free joints).

use crate::error::{Error, Result};
use crate::spatial::{Inertia, Pose};

use super::builder::RobotBuilder;
use super::robot::Robot;

impl Robot {
    /// A reduced robot with the joints named in `names` locked at `q` (full-length, one
    /// value per joint of this robot; zero when `None`). On a robot with mimic joints the
    /// joints that follow a locked joint are locked with it, at their coupled positions. The other joints keep their order,
    /// limits, friction and drives; every link keeps its name, frame and inertia. The base
    /// pose is folded into the root joints' placements (the reduced robot's `base()` is the
    /// identity). Inertia given to a locked root body directly (through
    /// [`RobotBuilder::add_joint`] rather than its links) no longer moves and is dropped.
    ///
    /// ```
    /// let panda = robodyn::models::panda();
    /// let q = [0.1, -0.3, 0.2, -1.5, 0.1, 1.2, 0.4];
    /// let wrist_fixed = panda.lock_joints(&["q7"], Some(&q)).unwrap();
    /// assert_eq!(wrist_fixed.n(), 6);
    /// let h = panda.mass_matrix(&q).unwrap();
    /// let h_red = wrist_fixed.mass_matrix(&q[..6]).unwrap();
    /// assert!((h.view((0, 0), (6, 6)) - h_red).amax() < 1e-12);
    /// ```
    pub fn lock_joints(&self, names: &[&str], q: Option<&[f64]>) -> Result<Robot> {
        if self.coupling.is_some() {
            return self.lock_coupled_joints(names, q);
        }
        let n = self.n();
        let zeros = vec![0.0; n];
        let q = match q {
            Some(q) => {
                crate::error::check_vector("q", q, n)?;
                q
            }
            None => &zeros,
        };
        let mut locked = vec![false; n];
        for name in names {
            locked[self.joint_index("names", name)?] = true;
        }
        // For each old joint: the new body that carries its joint frame and the pose of that
        // frame in the new body's joint frame; the new bodies' inertias given directly.
        let mut body_of: Vec<Option<usize>> = vec![None; n];
        let mut frame: Vec<Pose> = vec![Pose::IDENTITY; n];
        let mut direct: Vec<Inertia> = Vec::new();
        let mut from_links = vec![Inertia::ZERO; n];
        for l in &self.links {
            if let Some(b) = l.joint {
                from_links[b] += l.placement.act_inertia(&l.inertia);
            }
        }
        for (i, j) in self.joints.iter().enumerate() {
            let (parent_body, parent_frame) = match j.parent {
                Some(p) => (body_of[p], frame[p]),
                None => (None, Pose::IDENTITY),
            };
            let own = Inertia {
                mass: j.inertia.mass - from_links[i].mass,
                h: j.inertia.h - from_links[i].h,
                io: j.inertia.io - from_links[i].io,
            };
            if locked[i] {
                body_of[i] = parent_body;
                frame[i] = parent_frame * j.local_pose(q[i]);
                if let Some(b) = parent_body {
                    direct[b] += frame[i].act_inertia(&own);
                }
            } else {
                body_of[i] = Some(direct.len());
                direct.push(own);
            }
        }
        let mut b = RobotBuilder::new(&self.name);
        b.set_gravity(self.gravity.into())?;
        for (i, j) in self.joints.iter().enumerate() {
            if locked[i] {
                continue;
            }
            let (parent_body, parent_frame) = match j.parent {
                Some(p) => (body_of[p], frame[p]),
                None => (None, Pose::IDENTITY),
            };
            let k = body_of[i].expect("a free joint has a body");
            let index = b.add_joint(
                &j.name,
                parent_body,
                j.kind,
                j.axis.into(),
                parent_frame * j.placement,
                direct[k],
            )?;
            b.set_limits(index, j.limits)?;
            b.set_friction(index, j.friction)?;
            b.set_motor(index, j.motor_inertia, j.gear_ratio)?;
        }
        for l in &self.links {
            let (body, placement) = match l.joint {
                Some(j) => (body_of[j], frame[j] * l.placement),
                None => (None, l.placement),
            };
            b.add_link(&l.name, body, placement, l.inertia)?;
        }
        let mut robot = b.build()?;
        robot.set_tool_link(self.tool_link, self.tool_missing.clone())?;
        if self.tool != Pose::IDENTITY && self.tool_missing.is_none() {
            robot = robot.with_tool(self.tool, None)?;
        }
        Ok(robot)
    }
}

impl Robot {
    /// The index of the joint named `name`; an unknown name is an error of `argument`
    /// listing the joints.
    pub(crate) fn joint_index(&self, argument: &str, name: &str) -> Result<usize> {
        self.joints
            .iter()
            .position(|j| j.name == name)
            .ok_or_else(|| {
                Error::invalid(
                    argument,
                    format!("a joint of the robot, {:?}", self.joint_names()),
                    format!("{name:?}"),
                )
            })
    }
}
