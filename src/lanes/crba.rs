//! CRBA on four states: H(q) as in [`crate::algorithms::crba`] (base frame).

use super::simd::F64x4;
use super::spatial::{inertia_in, local_pose, subspace_in, Inertia4, Pose4};
use super::{sin_cos, LaneWorkspace};
use crate::dispatch::dispatched;
use crate::model::Robot;

dispatched! {
    /// Reads `ws.q`; fills `ws.h` (n×n column-major per lane, full and symmetric; entries for
    /// joints on different branches are zero).
    pub(crate) fn crba(robot: &Robot, ws: &mut LaneWorkspace) {
        let n = robot.n();
        let mut previous = Pose4::default();
        for (i, joint) in robot.joints.iter().enumerate() {
            let (s, c) = sin_cos(ws.q[i]);
            let li = local_pose(joint, ws.q[i], s, c);
            let oi = match joint.parent {
                Some(p) if p + 1 == i => previous.mul(&li),
                Some(p) => ws.o_m_i[p].mul(&li),
                None => li,
            };
            ws.ic[i] = inertia_in(joint, &oi);
            ws.c[i] = subspace_in(joint, &oi);
            ws.o_m_i[i] = oi;
            previous = oi;
        }
        for i in (0..n).rev() {
            if let Some(p) = robot.joints[i].parent {
                let add: Inertia4 = ws.ic[i];
                ws.ic[p] += add;
            }
        }
        if !robot.is_serial() {
            ws.h.fill(F64x4::ZERO);
        }
        for i in 0..n {
            let joint = &robot.joints[i];
            let f = ws.ic[i].mul_motion(&ws.c[i]);
            ws.h[i + n * i] = ws.c[i].dot(&f) + F64x4::splat(joint.armature());
            for run in robot.ancestor_runs(i) {
                for p in run {
                    let hij = ws.c[p].dot(&f);
                    ws.h[i + n * p] = hij;
                    ws.h[p + n * i] = hij;
                }
            }
        }
    }
}
