//! What a robot was built from, kept with it so that it can be rebuilt: the builder's
//! input (with the DH table, for DH robots) and the derivations applied since
//! ([`Robot::with_gravity`], [`Robot::with_tool`], [`Robot::with_base`],
//! [`Robot::with_motor`], [`Robot::without_friction`], the tool chosen for a URDF robot).
//!
//! With the `serde` feature, a [`Robot`] serialises as this recipe, never as its derived
//! data (the link inertias merged into the bodies, subtree ranges, unbranched runs): loading
//! runs the same build and the same derivations again, so nothing derived can be stale,
//! and a robot rebuilt from the same recipe computes bitwise the same results.
//!
//! A robot made by a new kind of in-place change must record it as a [`Step`]; a robot
//! made through [`RobotBuilder`] (a reduced model, say) records its builder by itself.

// Read only when serialising (the `serde` feature); recorded always.
#![cfg_attr(not(feature = "serde"), allow(dead_code))]

use std::sync::Arc;

use crate::dh::{DHLink, DhConvention};
use crate::error::Result;
use crate::spatial::Pose;

use super::builder::RobotBuilder;
use super::robot::Robot;

/// The recipe of a robot: where it started and what was done to it since.
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(crate) struct Origin {
    source: Arc<Source>,
    steps: Vec<Step>,
}

/// Where a robot started.
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(crate) enum Source {
    /// The builder as [`RobotBuilder::build`] received it, and the DH table it came from.
    Builder {
        builder: RobotBuilder,
        dh: Option<(DhConvention, Vec<DHLink>)>,
    },
}

/// One derivation, replayed in order on load.
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(crate) enum Step {
    Gravity([f64; 3]),
    Tool {
        pose: Pose,
        link: Option<String>,
    },
    Base(Pose),
    Motor {
        joint: usize,
        motor_inertia: f64,
        gear_ratio: f64,
    },
    WithoutFriction,
    /// [`Robot::with_inertial_parameters`].
    InertialParameters {
        values: Vec<f64>,
        layout: super::parameters::ParameterLayout,
    },
    /// The inertia of the links fixed to the base (a floating base's parameters).
    BaseInertia(crate::spatial::Inertia),
    /// [`Robot::with_mimic`].
    Mimic(Vec<super::mimic::MimicJoint>),
    /// The tool link by index (`missing`: the leaves of a tree that has no tool).
    ToolLink {
        link: usize,
        missing: Option<String>,
    },
}

/// Robots compare by their models: two robots built differently but equal in every
/// constant are equal.
impl PartialEq for Origin {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Origin {
    pub(crate) fn builder(builder: RobotBuilder, dh: Option<(DhConvention, Vec<DHLink>)>) -> Self {
        Origin {
            source: Arc::new(Source::Builder { builder, dh }),
            steps: Vec::new(),
        }
    }

    pub(crate) fn push(&mut self, step: Step) {
        self.steps.push(step);
    }

    /// Builds the robot again and replays its derivations.
    pub(crate) fn rebuild(&self) -> Result<Robot> {
        let mut robot = match self.source.as_ref() {
            Source::Builder { builder, dh } => builder.clone().build_with_dh(dh.clone())?,
        };
        for step in &self.steps {
            robot = match step {
                Step::Gravity(g) => robot.with_gravity(*g)?,
                Step::Tool { pose, link } => robot.with_tool(*pose, link.as_deref())?,
                Step::Base(pose) => robot.with_base(*pose)?,
                Step::Motor {
                    joint,
                    motor_inertia,
                    gear_ratio,
                } => robot.with_motor(*joint, *motor_inertia, *gear_ratio)?,
                Step::WithoutFriction => robot.without_friction(),
                Step::InertialParameters { values, layout } => {
                    robot.with_inertial_parameters(values, *layout)?
                }
                Step::BaseInertia(inertia) => robot.with_base_inertia(*inertia)?,
                Step::Mimic(mimic) => robot.with_mimic(mimic)?,
                Step::ToolLink { link, missing } => {
                    robot.set_tool_link(*link, missing.clone())?;
                    robot
                }
            };
        }
        Ok(robot)
    }
}

#[cfg(feature = "serde")]
mod format {
    //! The serialised form of a robot: `{ format, origin }`, `format` first, so that a
    //! newer, incompatible form is refused by number before anything else is read.
    use super::*;
    use serde::de::{self, MapAccess, SeqAccess, Visitor};
    use serde::ser::SerializeStruct;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// The version of the serialised form of [`Robot`] that this crate writes and the
    /// newest it reads.
    pub const FORMAT: u32 = 1;

    impl Serialize for Robot {
        fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
            let mut st = s.serialize_struct("Robot", 2)?;
            st.serialize_field("format", &FORMAT)?;
            st.serialize_field("origin", &self.origin)?;
            st.end()
        }
    }

    fn check_format<E: de::Error>(format: u32) -> std::result::Result<(), E> {
        if format == 0 || format > FORMAT {
            return Err(E::custom(format!(
                "robot: serialised in format {format}, but robodyn {} reads formats 1 to {FORMAT}; load it with a newer robodyn",
                env!("CARGO_PKG_VERSION")
            )));
        }
        Ok(())
    }

    fn rebuild<E: de::Error>(origin: Origin) -> std::result::Result<Robot, E> {
        origin
            .rebuild()
            .map_err(|e| E::custom(format!("robot: cannot rebuild the serialised robot: {e}")))
    }

    struct RobotVisitor;

    impl<'de> Visitor<'de> for RobotVisitor {
        type Value = Robot;

        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a robodyn robot: { format, origin }")
        }

        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> std::result::Result<Robot, A::Error> {
            let format: u32 = seq
                .next_element()?
                .ok_or_else(|| de::Error::invalid_length(0, &self))?;
            check_format(format)?;
            let origin: Origin = seq
                .next_element()?
                .ok_or_else(|| de::Error::invalid_length(1, &self))?;
            rebuild(origin)
        }

        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> std::result::Result<Robot, A::Error> {
            let mut format: Option<u32> = None;
            let mut origin: Option<Origin> = None;
            while let Some(key) = map.next_key::<String>()? {
                match key.as_str() {
                    "format" => {
                        let f: u32 = map.next_value()?;
                        check_format(f)?;
                        format = Some(f);
                    }
                    "origin" => {
                        // A newer format may change the recipe: its number must come first.
                        if format.is_none() {
                            return Err(de::Error::missing_field("format"));
                        }
                        origin = Some(map.next_value()?);
                    }
                    _ => {
                        map.next_value::<de::IgnoredAny>()?;
                    }
                }
            }
            format.ok_or_else(|| de::Error::missing_field("format"))?;
            rebuild(origin.ok_or_else(|| de::Error::missing_field("origin"))?)
        }
    }

    impl<'de> Deserialize<'de> for Robot {
        fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Robot, D::Error> {
            d.deserialize_struct("Robot", &["format", "origin"], RobotVisitor)
        }
    }
}

#[cfg(feature = "serde")]
pub use format::FORMAT;
