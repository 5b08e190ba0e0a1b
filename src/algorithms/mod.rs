//! The algorithms, one per file. Each is a free function that takes the model, a
//! [`Workspace`] and the state, fills fields of the workspace and
//! returns a reference to its result; the allocating `Robot` methods of the same name wrap
//! them.

pub mod aba;
pub mod aba_derivatives;
pub mod centroidal;
pub mod coriolis;
pub mod crba;
pub mod energy;
#[cfg(test)]
mod flops;
pub mod forward_dynamics;
pub mod forward_kinematics;
pub mod inverse_kinematics;
pub mod jacobian;
pub mod jacobian_dot;
pub mod linearize;
pub mod manipulability;
pub mod mass_matrix_derivatives;
pub mod minverse;
pub mod regressor;
pub mod rnea;
pub mod rnea_derivatives;
pub mod statics;
pub mod task_space_dynamics;
pub mod tool_acceleration;

use crate::error::{Error, Result};
use crate::model::Robot;
use crate::workspace::Workspace;

#[inline]
pub(crate) fn check_workspace(robot: &Robot, ws: &Workspace) -> Result<()> {
    if robot.coupling.is_some() {
        Err(crate::model::mimic::unsupported())
    } else {
        check_workspace_fits(robot, ws)
    }
}

/// That `ws` was made for `robot` (which may have mimic joints).
#[inline]
pub(crate) fn check_workspace_fits(robot: &Robot, ws: &Workspace) -> Result<()> {
    if ws.fits(robot) {
        Ok(())
    } else {
        Err(workspace_mismatch(robot, ws))
    }
}

#[cold]
#[inline(never)]
fn workspace_mismatch(robot: &Robot, ws: &Workspace) -> Error {
    Error::shape(
        "workspace",
        format!(
            "a workspace for {} joints and {} links (Workspace::new(&robot))",
            robot.n(),
            robot.links.len()
        ),
        format!("one for {} joints and {} links", ws.n, ws.o_m_l.len()),
    )
}
