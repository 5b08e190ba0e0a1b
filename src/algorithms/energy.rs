//! Kinetic and potential energy (K and P of "Robotics, Chapter 4: Dynamic Analysis and Forces").
//!
//! K = Σᵢ ½ vᵢᵀ Iᵢ vᵢ + Σᵢ ½ G²ᵢJmᵢ q̇ᵢ² (= ½ q̇ᵀH(q)q̇), P = −Σᵢ mᵢ gᵀ p_cᵢ with p_cᵢ the
//! centre of mass of body i in the base frame (zero at the base origin).

use super::check_workspace;
use super::rnea::{local_poses_unchecked, world_poses_from_local};
use crate::error::check_output;
use crate::error::{check_vector, Result};
use crate::model::Robot;
use crate::workspace::Workspace;

/// K(q, q̇), including the rotor energy ½ G²Jm q̇².
pub fn kinetic_energy(robot: &Robot, ws: &mut Workspace, q: &[f64], qd: &[f64]) -> Result<f64> {
    if let Some(c) = robot.coupled() {
        return crate::model::mimic::kinetic_energy(robot, c, ws, q, qd);
    }
    check_workspace(robot, ws)?;
    check_vector("q", q, robot.n())?;
    check_vector("qd", qd, robot.n())?;
    local_poses_unchecked(robot, ws, q);
    let mut k = 0.0;
    for (i, joint) in robot.joints.iter().enumerate() {
        let vj = joint.subspace() * qd[i];
        let v = match joint.parent {
            Some(p) => ws.li_m_i[i].inv_act_motion_shaped(joint.rotation, &ws.v[p]) + vj,
            None => vj,
        };
        ws.v[i] = v;
        k += joint.inertia.kinetic_energy(&v) + 0.5 * joint.armature() * qd[i] * qd[i];
    }
    check_output("kinetic_energy", &[k], &[("q", q), ("qd", qd)])?;
    Ok(k)
}

/// P(q) = −Σ mᵢ gᵀ p_cᵢ.
pub fn potential_energy(robot: &Robot, ws: &mut Workspace, q: &[f64]) -> Result<f64> {
    if let Some(c) = robot.coupled() {
        return crate::model::mimic::potential_energy(robot, c, ws, q);
    }
    check_workspace(robot, ws)?;
    check_vector("q", q, robot.n())?;
    local_poses_unchecked(robot, ws, q);
    world_poses_from_local(robot, ws);
    let g = robot.gravity;
    let p = robot
        .joints
        .iter()
        .enumerate()
        .map(|(i, joint)| {
            let i_w = ws.o_m_i[i].act_inertia(&joint.inertia);
            -g.dot(&i_w.h)
        })
        .sum();
    check_output("potential_energy", &[p], &[("q", q)])?;
    Ok(p)
}

impl Robot {
    /// K = ½ q̇ᵀ H(q) q̇.
    pub fn kinetic_energy(&self, q: &[f64], qd: &[f64]) -> Result<f64> {
        let k = kinetic_energy(self, &mut Workspace::new(self), q, qd)?;
        check_output("kinetic_energy", &[k], &[("q", q), ("qd", qd)])?;
        Ok(k)
    }

    /// P = −Σ mᵢ gᵀ p_cᵢ.
    pub fn potential_energy(&self, q: &[f64]) -> Result<f64> {
        let p = potential_energy(self, &mut Workspace::new(self), q)?;
        check_output("potential_energy", &[p], &[("q", q)])?;
        Ok(p)
    }
}
