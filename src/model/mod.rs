//! The robot model: a kinematic tree of one-degree-of-freedom joints with rigid bodies.
//!
//! A [`Robot`] holds constants only (topology, joint placements and axes, inertias, drive
//! parameters, gravity); algorithms write into a separate [`crate::Workspace`]. The model
//! is immutable once built, `Send + Sync`, and cheap to share between threads.
//!
//! Frames: every joint i has a *joint frame*, fixed to its child body and placed at
//! `placement` in the parent body's joint frame when qᵢ = 0; the joint moves the child
//! about (revolute) or along (prismatic) the unit `axis`, given in that frame. Body i's
//! inertia is expressed in joint frame i. *Links* are named frames fixed to a body (or to
//! the base): a DH link frame, a URDF link, the tool.

pub(crate) mod builder;
mod joint;
mod lock_joints;
pub(crate) mod mimic;
mod origin;
mod parameters;
mod physical;
mod readback;
mod robot;

pub use builder::{inertia_from_parameters, RobotBuilder};
pub(crate) use joint::Axis;
pub use joint::{Friction, Joint, JointKind, JointLimits};
pub use mimic::MimicJoint;
#[cfg(feature = "serde")]
pub use origin::FORMAT as SERDE_FORMAT;
pub use parameters::{
    inertia_to_parameters, parameters_to_inertia, physical_consistency, ParameterLayout,
    BODY_PARAMETER_NAMES,
};
pub(crate) use physical::inertia_finding;
pub use physical::{Inconsistency, PhysicalFinding};
pub use readback::LinkInfo;
pub use robot::{Link, Robot, STANDARD_GRAVITY};
