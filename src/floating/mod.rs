//! Robots on a floating base: legged robots, humanoids, drones and mobile manipulators,
//! whose root body moves freely in the world through a free joint.
//!
//! A [`FloatingRobot`] is a tree of revolute and prismatic joints (a [`Robot`], whose base
//! frame is the root body's frame) mounted on a free joint `root_joint` between the world
//! and that root body. Its configuration has nq = n + 7 coordinates and its velocity
//! nv = n + 6, in Pinocchio's conventions (see [`free_joint`]):
//!
//!   q = [x, y, z, qx, qy, qz, qw, q₁ … qₙ],  v = [v; ω; q̇₁ … q̇ₙ],
//!
//! the base's position and orientation (a unit quaternion, scalar last) in the world, its
//! twist in its own frame (linear first), then the joints. Generalized forces follow v:
//! τ = [f; n; τ₁ … τₙ], the first six the wrench on the base in its own frame. Gravity is
//! given in the world frame.
//!
//! The algorithms are the fixed-base ones with the root body moving (Featherstone 2008,
//! §9.2: the floating base as the root of the tree): RNEA with the root's velocity and
//! acceleration, CRBA with the composite inertia of the whole robot in the base block, and
//! the centroidal quantities from the same composite inertias (Orin, Goswami & Lee 2013).
//!
//! ```
//! use robodyn::{models, FloatingRobot};
//! let puma = FloatingRobot::new(models::puma560()).unwrap();
//! assert_eq!((puma.nq(), puma.nv()), (13, 12));
//! let q = puma.neutral();
//! // Held still, the free joint carries the whole weight: f = −m·g (base axes = world).
//! let g = puma.inverse_dynamics(&q, &[0.0; 12], &[0.0; 12]).unwrap();
//! assert!((g[2] - 9.81 * puma.total_mass()).abs() < 1e-9);
//! assert!(g[0].abs() < 1e-12 && g[1].abs() < 1e-12);
//! ```

pub mod aba;
pub mod batch;
pub mod centroidal;
pub mod configuration;
pub mod coriolis;
pub mod crba;
pub mod derivatives;
pub mod forward_dynamics;
pub mod free_joint;
pub mod inverse_kinematics;
pub mod jacobian_dot;
pub mod kinematics;
pub mod linearize;
pub mod minverse;
pub mod mujoco_step;
pub mod regressor;
pub mod rnea;
pub mod simulate;
pub mod step_derivatives;
pub mod task_space;

use crate::error::{check_vector, Error, Result};
use crate::model::Robot;
use crate::spatial::Inertia;
use crate::workspace::Workspace;

/// A robot whose root body floats: a [`Robot`] mounted on a free joint (see the module
/// docs for the coordinates). Immutable and cheap to clone; the algorithms fill a
/// [`Workspace`] made by [`FloatingRobot::workspace`].
#[derive(Debug, Clone, PartialEq)]
pub struct FloatingRobot {
    pub(crate) tree: Robot,
    /// The root body's inertia (the links fixed to the base frame), in the base frame.
    pub(crate) base_inertia: Inertia,
    /// For each velocity coordinate the one whose body carries it (`usize::MAX` for none):
    /// the sparsity of H ([`FloatingRobot::velocity_parents`]), fixed by the tree.
    velocity_parents: Vec<usize>,
}

/// The name of the free joint, first in [`FloatingRobot::joint_names`] (as Pinocchio names it).
pub const ROOT_JOINT: &str = "root_joint";

impl FloatingRobot {
    /// `tree` on a free joint: its base frame becomes the floating root body, carrying the
    /// links fixed to it. Robots with enforced mimic joints are not supported yet.
    pub fn new(tree: Robot) -> Result<Self> {
        if !tree.mimic_joints().is_empty() {
            return Err(Error::invalid(
                "robot",
                "a robot without enforced mimic joints on a floating base",
                format!(
                    "mimic joints {:?}",
                    tree.mimic_joints()
                        .iter()
                        .map(|m| &m.joint)
                        .collect::<Vec<_>>()
                ),
            ));
        }
        let mut base_inertia = Inertia::ZERO;
        for link in tree.links.iter().filter(|l| l.joint.is_none()) {
            base_inertia += link.placement.act_inertia(&link.inertia);
        }
        let velocity_parents: Vec<usize> = (0..free_joint::NV)
            .map(|k| k.checked_sub(1).unwrap_or(usize::MAX))
            .chain(
                tree.joints
                    .iter()
                    .map(|j| j.parent.map_or(free_joint::NV - 1, |p| free_joint::NV + p)),
            )
            .collect();
        Ok(FloatingRobot {
            tree,
            base_inertia,
            velocity_parents,
        })
    }

    /// A URDF file's robot on a floating base: the free joint `root_joint` carries the
    /// root link (Pinocchio's `buildModelFromUrdf(path, JointModelFreeFlyer())`).
    #[cfg(feature = "urdf")]
    ///
    /// A URDF whose root link is a massless world link joined to the base by a `floating`
    /// joint loads with that joint as the free joint (the world link left out).
    pub fn from_urdf(path: impl AsRef<std::path::Path>) -> Result<Self> {
        let options = crate::UrdfOptions {
            floating_base: true,
            ..crate::UrdfOptions::default()
        };
        Self::new(Robot::from_urdf_with(path, &options)?.0)
    }

    /// The tree bolted to the world at its root body (the base held still).
    pub fn fixed_base(&self) -> &Robot {
        &self.tree
    }
    /// The joints of the tree (n, without the free joint).
    pub fn n(&self) -> usize {
        self.tree.n()
    }
    /// Configuration coordinates: n + 7.
    pub fn nq(&self) -> usize {
        self.tree.n() + free_joint::NQ
    }
    /// Velocity coordinates (degrees of freedom): n + 6.
    pub fn nv(&self) -> usize {
        self.tree.n() + free_joint::NV
    }
    /// `root_joint`, then the tree's joints, in the order of q and v.
    pub fn joint_names(&self) -> Vec<String> {
        std::iter::once(ROOT_JOINT.to_string())
            .chain(self.tree.joint_names())
            .collect()
    }
    pub fn name(&self) -> &str {
        self.tree.name()
    }
    /// The root body's inertia (the links fixed to it), in its frame.
    pub fn base_inertia(&self) -> &Inertia {
        &self.base_inertia
    }
    /// Sum of all link masses, the root body's included.
    pub fn total_mass(&self) -> f64 {
        self.tree.total_mass()
    }
    /// The same robot with another gravity vector (world frame).
    pub fn with_gravity(&self, gravity: [f64; 3]) -> Result<Self> {
        Self::new(self.tree.clone().with_gravity(gravity)?)
    }
    /// A workspace for the algorithms.
    pub fn workspace(&self) -> Workspace {
        Workspace::new(&self.tree)
    }

    /// That `ws` fits, `q` has nq finite values with a unit quaternion, and each of `rest`
    /// has nv finite values.
    pub(crate) fn check_state(
        &self,
        ws: &Workspace,
        q: &[f64],
        rest: &[(&str, &[f64])],
    ) -> Result<()> {
        crate::algorithms::check_workspace(&self.tree, ws)?;
        check_vector("q", q, self.nq())?;
        free_joint::check_unit("q", ROOT_JOINT, q)?;
        for (name, x) in rest {
            check_vector(name, x, self.nv())?;
        }
        Ok(())
    }
}
