//! RNEA on four states: τ = ID(q, q̇, q̈) as in [`crate::algorithms::rnea`].

use super::simd::F64x4;
use super::spatial::{cross_subspace, inertia_mul, subspace_dot, subspace_times, Motion4, V3};
use super::{local_poses, LaneWorkspace};
use crate::dispatch::dispatched;
use crate::model::Robot;

dispatched! {
    /// Reads `ws.q`, `ws.qd`, `ws.qdd`; fills `ws.tau`.
    pub(crate) fn rnea(robot: &Robot, ws: &mut LaneWorkspace) {
        local_poses(robot, ws);
        let a0 = Motion4 {
            ang: V3::ZERO,
            lin: V3::splat(&-robot.gravity),
        };
        for (i, joint) in robot.joints.iter().enumerate() {
            let li = &ws.li_m_i[i];
            let (qd, qdd) = (ws.qd[i], ws.qdd[i]);
            let vj = subspace_times(joint, qd);
            let (v, a) = match joint.parent {
                Some(p) => {
                    let v = li.inv_act_motion(&ws.v[p]) + vj;
                    let a = li.inv_act_motion(&ws.a[p])
                        + subspace_times(joint, qdd)
                        + cross_subspace(joint, &v, qd);
                    (v, a)
                }
                None => (vj, li.inv_act_motion(&a0) + subspace_times(joint, qdd)),
            };
            let iv = inertia_mul(&joint.inertia, &v);
            ws.f[i] = inertia_mul(&joint.inertia, &a) + v.cross_force(&iv);
            ws.v[i] = v;
            ws.a[i] = a;
        }
        for i in (0..robot.n()).rev() {
            let joint = &robot.joints[i];
            ws.tau[i] = subspace_dot(joint, &ws.f[i]) + ws.qdd[i] * F64x4::splat(joint.armature());
            if let Some(p) = joint.parent {
                let fp = ws.li_m_i[i].act_force(&ws.f[i]);
                ws.f[p] += fp;
            }
        }
    }
}
