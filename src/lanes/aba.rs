//! ABA on four states: q̈ = FD(q, q̇, τ) as in [`crate::algorithms::aba`].

use super::simd::F64x4;
use super::spatial::{
    cross_subspace, inertia_mul, subspace_dot, subspace_times, Articulated4, Motion4, V3,
};
use super::{local_poses, LaneWorkspace};
use crate::dispatch::dispatched;
use crate::model::Robot;

dispatched! {
    /// Reads `ws.q`, `ws.qd`, `ws.tau`; fills `ws.qdd`. Returns false, leaving `ws.qdd`
    /// unspecified, if a pivot Dᵢ fails the one-state kernel's test in any lane (the caller
    /// then runs those states one by one to report the error).
    pub(crate) fn aba(robot: &Robot, ws: &mut LaneWorkspace) -> bool {
        let n = robot.n();
        local_poses(robot, ws);
        for (i, joint) in robot.joints.iter().enumerate() {
            let qd = ws.qd[i];
            let vj = subspace_times(joint, qd);
            let v = match joint.parent {
                Some(p) => ws.li_m_i[i].inv_act_motion(&ws.v[p]) + vj,
                None => vj,
            };
            ws.c[i] = cross_subspace(joint, &v, qd);
            ws.ia[i] = Articulated4::from_inertia(&joint.inertia);
            let iv = inertia_mul(&joint.inertia, &v);
            ws.pa[i] = v.cross_force(&iv);
            ws.v[i] = v;
        }
        for i in (0..n).rev() {
            let joint = &robot.joints[i];
            let u = ws.ia[i].mul_subspace(joint);
            let arm = joint.armature();
            let d = subspace_dot(joint, &u) + F64x4::splat(arm);
            let scale = ws.ia[i].scale();
            for k in 0..super::simd::LANES {
                let (dk, sk) = (d.0[k], scale.0[k].max(arm));
                if !(dk > 1e-12 * sk) || !dk.is_finite() || sk == 0.0 {
                    return false;
                }
            }
            let d_inv = F64x4::splat(1.0) / d;
            let uu = ws.tau[i] - subspace_dot(joint, &ws.pa[i]);
            ws.u[i] = u;
            ws.d_inv[i] = d_inv;
            ws.uu[i] = uu;
            if let Some(p) = joint.parent {
                let mut ia = ws.ia[i];
                ia.sub_outer(&u, d_inv);
                let pa = ws.pa[i] + ia.mul_motion(&ws.c[i]) + u * (uu * d_inv);
                let li = &ws.li_m_i[i];
                let ia_p = ia.transformed_by(li);
                let pa_p = li.act_force(&pa);
                ws.ia[p] += ia_p;
                ws.pa[p] += pa_p;
            }
        }
        let a0 = Motion4 {
            ang: V3::ZERO,
            lin: V3::splat(&-robot.gravity),
        };
        for (i, joint) in robot.joints.iter().enumerate() {
            let ap = match joint.parent {
                Some(p) => ws.a[p],
                None => a0,
            };
            let a = ws.li_m_i[i].inv_act_motion(&ap) + ws.c[i];
            let qdd = (ws.uu[i] - a.dot(&ws.u[i])) * ws.d_inv[i];
            ws.qdd[i] = qdd;
            ws.a[i] = a + subspace_times(joint, qdd);
        }
        true
    }
}
