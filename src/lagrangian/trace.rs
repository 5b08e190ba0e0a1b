//! Uicker–Paul's trace formulation (the course chapter's general Lagrangian formulation; Fu,
//! Gonzalez & Lee 1987, §3.2).
//!
//! With T⁰ᵢ the pose of joint frame i, Qⱼ the generator of joint j (revolute
//! [[a]ₓ 0; 0 0], prismatic [0 a; 0 0] for the axis a) and Ωⱼ = T⁰ⱼ Qⱼ (T⁰ⱼ)⁻¹:
//! Uᵢⱼ = ∂T⁰ᵢ/∂qⱼ = Ωⱼ T⁰ᵢ and Uᵢⱼₖ = ∂Uᵢⱼ/∂qₖ = Ω_min(j,k) Ω_max(j,k) T⁰ᵢ when j and k lie
//! on the path to i (zero otherwise). The pseudo-inertia of body i in its frame is
//! Jᵢ = ∫ r̄ r̄ᵀ dm = [½tr(I_o)·1 − I_o, m r; m rᵀ, m].

use crate::model::{JointKind, Robot};
use crate::spatial::{skew, Mat4};
use crate::workspace::Workspace;
use nalgebra::{DMatrix, DVector, Vector4};

pub(super) fn equations_of_motion(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
    let n = robot.n();
    let mut ws = Workspace::new(robot);
    crate::algorithms::forward_kinematics::joint_poses_unchecked(robot, &mut ws, q);
    let t: Vec<Mat4> = ws.o_m_i.iter().map(|p| p.to_homogeneous()).collect();
    // Ωⱼ = T⁰ⱼ Qⱼ (T⁰ⱼ)⁻¹
    let omega: Vec<Mat4> = (0..n)
        .map(|j| {
            let joint = &robot.joints[j];
            let mut qj = Mat4::zeros();
            match joint.kind {
                JointKind::Revolute => qj
                    .fixed_view_mut::<3, 3>(0, 0)
                    .copy_from(&skew(&joint.axis)),
                JointKind::Prismatic => qj.fixed_view_mut::<3, 1>(0, 3).copy_from(&joint.axis),
            }
            t[j] * qj * ws.o_m_i[j].inverse().to_homogeneous()
        })
        .collect();
    // Pseudo-inertia matrices Jₚ.
    let pseudo: Vec<Mat4> = robot
        .joints
        .iter()
        .map(|joint| {
            let i = &joint.inertia;
            let mut j = Mat4::zeros();
            let sigma = nalgebra::Matrix3::identity() * (0.5 * i.io.trace()) - i.io;
            j.fixed_view_mut::<3, 3>(0, 0).copy_from(&sigma);
            j.fixed_view_mut::<3, 1>(0, 3).copy_from(&i.h);
            j.fixed_view_mut::<1, 3>(3, 0).copy_from(&i.h.transpose());
            j[(3, 3)] = i.mass;
            j
        })
        .collect();
    let on_path = |j: usize, p: usize| robot.is_ancestor(j, p);
    let u = |p: usize, j: usize| -> Mat4 {
        if on_path(j, p) {
            omega[j] * t[p]
        } else {
            Mat4::zeros()
        }
    };
    let u3 = |p: usize, j: usize, k: usize| -> Mat4 {
        if on_path(j, p) && on_path(k, p) {
            omega[j.min(k)] * omega[j.max(k)] * t[p]
        } else {
            Mat4::zeros()
        }
    };
    let g = robot.gravity;
    let g4 = Vector4::new(g.x, g.y, g.z, 0.0);
    let mut d = DMatrix::zeros(n, n);
    let mut h = DVector::zeros(n);
    let mut gv = DVector::zeros(n);
    for i in 0..n {
        for j in 0..n {
            // Dᵢⱼ = Σₚ Tr(Uₚⱼ Jₚ Uₚᵢᵀ) + I_act δᵢⱼ
            let mut dij = 0.0;
            for p in i.max(j)..n {
                dij += (u(p, j) * pseudo[p] * u(p, i).transpose()).trace();
            }
            d[(i, j)] = dij
                + if i == j {
                    robot.joints[i].armature()
                } else {
                    0.0
                };
            // hᵢ = Σⱼₖ Dᵢⱼₖ q̇ⱼ q̇ₖ, Dᵢⱼₖ = Σₚ Tr(Uₚⱼₖ Jₚ Uₚᵢᵀ)
            for k in 0..n {
                let mut dijk = 0.0;
                for p in i.max(j).max(k)..n {
                    dijk += (u3(p, j, k) * pseudo[p] * u(p, i).transpose()).trace();
                }
                h[i] += dijk * qd[j] * qd[k];
            }
        }
        // Dᵢ = −Σₚ mₚ gᵀ Uₚᵢ r̄ₚ (mₚ r̄ₚ = (hₚ, mₚ))
        for p in i..n {
            let inertia = &robot.joints[p].inertia;
            let mr = Vector4::new(inertia.h.x, inertia.h.y, inertia.h.z, inertia.mass);
            gv[i] -= g4.dot(&(u(p, i) * mr));
        }
    }
    (d, h, gv)
}
