//! # robodyn
//!
//! Kinematics and dynamics of robot manipulators in the language of the robotics textbook:
//! DH (standard and modified) and URDF models, link poses and geometric Jacobians, inverse
//! dynamics by Newton–Euler (RNEA), the mass matrix H(q) by CRBA, the Christoffel
//! Coriolis matrix C(q, q̇) and gravity G(q), forward dynamics by ABA or Cholesky, static
//! forces τ = JᵀF, the textbook Lagrangian formulations, simulation and control.
//!
//! ## Conventions
//!
//! - SI units and radians. Base frame z up; default gravity (0, 0, −9.81) m/s².
//! - Equation of motion: H(q)q̈ + C(q, q̇)q̇ + G(q) = τ (+ JᵀF for a tool wrench F).
//!   H includes the reflected motor inertia G²·Jm on its diagonal.
//! - Geometric Jacobians are 6×n with rows [v; ω] (linear velocity of the point, angular
//!   velocity), in the base frame unless asked for in the tool frame.
//! - Wrenches are [f; m]: the wrench the tool exerts on its environment, base frame,
//!   moment about the tool point.
//! - Joint order: DH order for DH robots; a depth-first walk from the root (children in
//!   file order) for URDF robots.
//!
//! ## Model and workspace
//!
//! A [`Robot`] is immutable; the algorithms in [`algorithms`] fill a [`Workspace`] built
//! once per robot and allocate nothing. The `Robot` methods of the same names allocate a
//! workspace per call, for convenience.
//!
//! ```
//! use robodyn::{models, algorithms::rnea::rnea, Workspace};
//! let robot = models::puma560();
//! let mut ws = Workspace::new(&robot);
//! let q = [0.0, 0.5, -0.5, 0.0, 0.3, 0.0];
//! let tau = rnea(&robot, &mut ws, &q, &[0.0; 6], &[0.0; 6], None).unwrap();
//! let g = robot.gravity_torques(&q).unwrap();
//! assert!((tau - g).norm() < 1e-12);
//! ```
//!
//! ## Cargo features
//!
//! - `parallel` (default): batches run on a pool of worker threads (rayon; see
//!   [`threads`]); without it they run on the calling thread.
//! - `urdf` (default): `Robot::from_urdf`, `Robot::from_urdf_string` and `Robot::to_urdf`
//!   (the XML is read by the `roxmltree` crate).
//! - `serde` (off): `Serialize` and `Deserialize` for the model, DH links, trajectories,
//!   controllers and simulation results. A [`Robot`] serialises as what it was built from
//!   (builder input or DH table, then its `with_*` changes), tagged with `SERDE_FORMAT`,
//!   and is rebuilt on load, so that nothing derived can be stale.
//!
//! The models, algorithms, batches, simulation and control need no feature:
//! `default-features = false` builds them all.

#![cfg_attr(docsrs, feature(doc_cfg))]

pub mod algorithms;
pub mod batch;
pub mod contact;
pub mod control;
mod dense;
mod dh;
mod dispatch;
mod display;
mod error;
pub mod floating;
pub mod lagrangian;
mod lanes;
mod model;
pub mod models;
pub mod scalar;
pub mod simulate;
pub mod spatial;
pub mod threads;
#[cfg(feature = "urdf")]
mod to_urdf;
pub mod trajectory;
#[cfg(feature = "urdf")]
mod urdf;
#[cfg(feature = "urdf-rs")]
mod urdf_model;
mod workspace;

pub use algorithms::forward_dynamics::ForwardDynamicsMethod;
pub use algorithms::jacobian::JacobianFrame;
pub use dh::{DHLink, DhConvention};
pub use dispatch::{cpu_path, CpuPath};
pub use error::{check_finite, check_output, overflow_error, Error, Result};
pub use floating::FloatingRobot;
#[cfg(feature = "serde")]
pub use model::SERDE_FORMAT;
pub use model::{
    inertia_from_parameters, Friction, Inconsistency, Joint, JointKind, JointLimits, Link,
    LinkInfo, MimicJoint, PhysicalFinding, Robot, RobotBuilder, STANDARD_GRAVITY,
};
pub use model::{
    inertia_to_parameters, parameters_to_inertia, physical_consistency, ParameterLayout,
    BODY_PARAMETER_NAMES,
};
pub use spatial::{Force, Inertia, Motion, Pose};
#[cfg(feature = "urdf")]
pub use urdf::{load_urdf, load_urdf_string, UrdfLoad, UrdfOptions};
pub use workspace::Workspace;
