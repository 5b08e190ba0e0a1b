//! Forward dynamics by the articulated-body algorithm (Featherstone 2008, §7.3), O(n).
//!
//! Pass 1 (out): vᵢ, cᵢ = vᵢ × Sᵢq̇ᵢ, I^Aᵢ = Iᵢ, p^Aᵢ = vᵢ ×* Iᵢvᵢ.
//! Pass 2 (in): Uᵢ = I^AᵢSᵢ, Dᵢ = SᵢᵀUᵢ + G²ᵢJmᵢ, uᵢ = τᵢ − Sᵢᵀp^Aᵢ;
//!   I^a = I^Aᵢ − UᵢUᵢᵀ/Dᵢ, p^a = p^Aᵢ + I^a cᵢ + Uᵢuᵢ/Dᵢ, added to the parent through λXᵢ*.
//! Pass 3 (out): a'ᵢ = ⁱXλ a_λ + cᵢ (a₀ = −g), q̈ᵢ = (uᵢ − Uᵢᵀa'ᵢ)/Dᵢ, aᵢ = a'ᵢ + Sᵢq̈ᵢ.

use super::check_workspace;
use super::rnea::local_poses_unchecked;
use crate::dispatch::dispatched;
use crate::error::{check_vector, Error, Result};
use crate::model::Robot;
use crate::spatial::{ArticulatedInertia, Motion, Vec3};
use crate::workspace::Workspace;
use nalgebra::DVector;

dispatched! {
    /// ABA with the local poses already in `ws`. Returns an error if a pivot Dᵢ is not
    /// positive (a joint that moves no mass and has no motor inertia).
    pub(crate) fn aba_passes(robot: &Robot, ws: &mut Workspace, qd: &[f64], tau: &[f64]) -> Result<()> {
        let n = robot.n();
        for (i, joint) in robot.joints.iter().enumerate() {
            let s = joint.subspace();
            let vj = s * qd[i];
            let v = match joint.parent {
                Some(p) => ws.li_m_i[i].inv_act_motion(&ws.v[p]) + vj,
                None => vj,
            };
            ws.c[i] = joint.cross_s(&v, qd[i]);
            ws.ia[i] = ArticulatedInertia::from(&joint.inertia);
            let iv = joint.inertia.mul_motion(&v);
            ws.pa[i] = v.cross_force(&iv);
            ws.v[i] = v;
        }
        for i in (0..n).rev() {
            let joint = &robot.joints[i];
            let u = ws.ia[i].mul_subspace(joint);
            let d = joint.s_dot(&u) + joint.armature();
            let scale = ws.ia[i]
                .a
                .amax()
                .max(ws.ia[i].c.amax())
                .max(joint.armature());
            if !(d > 1e-12 * scale) || !d.is_finite() || scale == 0.0 {
                return Err(Error::SingularMassMatrix {
                    detail: format!(
                        "joint {:?} has articulated inertia {d:.3e} about its axis",
                        joint.name
                    ),
                });
            }
            let d_inv = 1.0 / d;
            let uu = tau[i] - joint.s_dot(&ws.pa[i]);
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
        let a0 = Motion::new(Vec3::zeros(), -robot.gravity);
        for (i, joint) in robot.joints.iter().enumerate() {
            let ap = match joint.parent {
                Some(p) => ws.a[p],
                None => a0,
            };
            let a = ws.li_m_i[i].inv_act_motion(&ap) + ws.c[i];
            let qdd = (ws.uu[i] - a.dot(&ws.u[i])) * ws.d_inv[i];
            ws.qdd[i] = qdd;
            ws.a[i] = a + joint.subspace() * qdd;
        }
        Ok(())
    }
}

/// q̈ = H(q)⁻¹(τ − C(q,q̇)q̇ − G(q)) by ABA. Fills `ws.qdd`.
///
/// ```
/// use robodyn::{models, Workspace, algorithms::{aba::aba, rnea::rnea}};
/// let panda = models::panda();
/// let mut ws = Workspace::new(&panda);
/// let (q, qd, qdd) = ([0.1; 7], [0.2; 7], [0.3; 7]);
/// let tau = rnea(&panda, &mut ws, &q, &qd, &qdd, None).unwrap().clone();
/// let back = aba(&panda, &mut ws, &q, &qd, tau.as_slice()).unwrap();
/// assert!(back.iter().all(|a| (a - 0.3).abs() < 1e-9));
/// ```
pub fn aba<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<&'w DVector<f64>> {
    check_workspace(robot, ws)?;
    let n = robot.n();
    check_vector("q", q, n)?;
    check_vector("qd", qd, n)?;
    check_vector("tau", tau, n)?;
    local_poses_unchecked(robot, ws, q);
    aba_passes(robot, ws, qd, tau)?;
    Ok(&ws.qdd)
}
