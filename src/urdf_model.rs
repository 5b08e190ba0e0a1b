//! The door to the Rust URDF ecosystem: robots from `urdf_rs::Robot`, the model type that
//! openrr and k share (feature `urdf-rs`).
//!
//! robodyn reads URDF files with a loader of its own ([`Robot::from_urdf`]), because real
//! files are not always what urdf-rs accepts (an empty `<texture/>`, elements with a
//! namespace prefix, vendors' extensions). A program that already holds a urdf-rs model
//! converts it here: the model is written out as URDF by urdf-rs and read by robodyn's
//! loader, so that a model and the file it was read from give the same robot.

use crate::error::{Error, Result};
use crate::model::{PhysicalFinding, Robot};
use crate::urdf::UrdfOptions;

impl Robot {
    /// A robot from a urdf-rs model, with the physical inconsistencies of its links'
    /// inertias; the same robot as [`Robot::from_urdf_with`] gives for the file the model was
    /// read from.
    ///
    /// ```
    /// let xml = r#"<robot name="pendulum"><link name="base"/>
    ///   <link name="bob"><inertial><origin xyz="0 0 -1"/><mass value="2"/>
    ///     <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
    ///   <joint name="hinge" type="continuous"><parent link="base"/><child link="bob"/>
    ///     <axis xyz="0 1 0"/></joint></robot>"#;
    /// let model = urdf_rs::read_from_string(xml).unwrap();
    /// let (robot, findings) = robodyn::Robot::from_urdf_model(&model, &Default::default()).unwrap();
    /// assert!(findings.is_empty());
    /// assert_eq!(robot, robodyn::Robot::from_urdf_string(xml, None).unwrap());
    /// // H = m l² for a point mass on a 1 m rod.
    /// assert!((robot.mass_matrix(&[0.3]).unwrap()[(0, 0)] - 2.0).abs() < 1e-12);
    /// // Or by conversion, with the default options.
    /// let robot: robodyn::Robot = (&model).try_into().unwrap();
    /// assert_eq!(robot.joint_names(), ["hinge"]);
    /// ```
    pub fn from_urdf_model(
        model: &urdf_rs::Robot,
        options: &UrdfOptions,
    ) -> Result<(Robot, Vec<PhysicalFinding>)> {
        let xml = urdf_rs::write_to_string(model).map_err(|e| {
            Error::Urdf(format!(
                "the urdf-rs model of {:?} cannot be written as URDF: {e}",
                model.name
            ))
        })?;
        Robot::from_urdf_string_with(&xml, options)
    }
}

/// [`Robot::from_urdf_model`] with the default options (the findings dropped: see
/// [`Robot::check_physical`]).
impl TryFrom<&urdf_rs::Robot> for Robot {
    type Error = Error;
    fn try_from(model: &urdf_rs::Robot) -> Result<Robot> {
        Robot::from_urdf_model(model, &UrdfOptions::default()).map(|(robot, _)| robot)
    }
}
