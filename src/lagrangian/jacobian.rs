//! Asada & Slotine's Jacobian formulation (the course chapter's Lagrangian formulation with
//! centre-of-mass Jacobians; Asada & Slotine 1986, ch. 6).
//!
//! H(q) = Σᵢ mᵢ J_P⁽ⁱ⁾ᵀJ_P⁽ⁱ⁾ + J_O⁽ⁱ⁾ᵀ Iᵢ J_O⁽ⁱ⁾ + diag(I_act), with Iᵢ = Rᵢ I_c,ᵢ Rᵢᵀ the
//! inertia about the centre of mass in base axes; hᵢ = Σⱼₖ hᵢⱼₖ q̇ⱼq̇ₖ with
//! hᵢⱼₖ = ∂Hᵢⱼ/∂qₖ − ½ ∂Hⱼₖ/∂qᵢ; Gᵢ = −Σⱼ mⱼ gᵀ J_P,ᵢ⁽ʲ⁾.
//!
//! The derivatives are exact: with ξⱼ = (ωⱼ, vⱼ) the spatial axis of joint j in the base
//! frame, ∂ξⱼ/∂qₖ = ξₖ × ξⱼ for k on the path to j, ∂p_c/∂qₖ = vₖ + ωₖ × p_c, and
//! ∂Iᵢ/∂qₖ = [ωₖ]ₓIᵢ − Iᵢ[ωₖ]ₓ for k on the path to body i.

use crate::model::Robot;
use crate::spatial::{skew, Mat3, Motion, Vec3};
use crate::workspace::Workspace;
use nalgebra::{DMatrix, DVector, Matrix3xX};

struct Kinematics {
    /// ξⱼ in the base frame.
    xi: Vec<Motion>,
    /// Centre of mass of each body in the base frame.
    com: Vec<Vec3>,
    /// Inertia about each centre of mass, base axes.
    inertia: Vec<Mat3>,
}

fn kinematics(robot: &Robot, q: &[f64]) -> Kinematics {
    let mut ws = Workspace::new(robot);
    crate::algorithms::forward_kinematics::joint_poses_unchecked(robot, &mut ws, q);
    let xi = (0..robot.n())
        .map(|j| robot.joints[j].subspace_in(&ws.o_m_i[j]))
        .collect();
    let com = (0..robot.n())
        .map(|i| ws.o_m_i[i].act_point(&robot.joints[i].inertia.com()))
        .collect();
    let inertia = (0..robot.n())
        .map(|i| {
            let r = ws.o_m_i[i].rot;
            r * robot.joints[i].inertia.inertia_com() * r.transpose()
        })
        .collect();
    Kinematics { xi, com, inertia }
}

/// J_P⁽ⁱ⁾ and J_O⁽ⁱ⁾ of body i, and their derivatives with respect to q_k when `k` is given.
fn com_jacobian(
    robot: &Robot,
    kin: &Kinematics,
    i: usize,
    k: Option<usize>,
) -> (Matrix3xX<f64>, Matrix3xX<f64>) {
    let n = robot.n();
    let mut jp = Matrix3xX::zeros(n);
    let mut jo = Matrix3xX::zeros(n);
    let p = kin.com[i];
    let dp = match k {
        Some(k) if robot.is_ancestor(k, i) => kin.xi[k].lin + kin.xi[k].ang.cross(&p),
        _ => Vec3::zeros(),
    };
    for j in (0..n).filter(|&j| robot.is_ancestor(j, i)) {
        let xi = kin.xi[j];
        let (col_p, col_o) = match k {
            None => (xi.lin + xi.ang.cross(&p), xi.ang),
            Some(k) => {
                let dxi = if robot.is_ancestor(k, j) {
                    kin.xi[k].cross_motion(&xi)
                } else {
                    Motion::ZERO
                };
                (dxi.lin + dxi.ang.cross(&p) + xi.ang.cross(&dp), dxi.ang)
            }
        };
        jp.set_column(j, &col_p);
        jo.set_column(j, &col_o);
    }
    (jp, jo)
}

fn mass_matrix(robot: &Robot, kin: &Kinematics) -> DMatrix<f64> {
    let n = robot.n();
    let mut h = DMatrix::from_diagonal(&DVector::from_iterator(
        n,
        robot.joints.iter().map(|j| j.armature()),
    ));
    for i in 0..n {
        let (jp, jo) = com_jacobian(robot, kin, i, None);
        let m = robot.joints[i].inertia.mass;
        h += m * jp.transpose() * &jp + jo.transpose() * kin.inertia[i] * &jo;
    }
    h
}

/// ∂H/∂qₖ for every k, exactly.
pub fn mass_matrix_derivatives(robot: &Robot, q: &[f64]) -> crate::Result<Vec<DMatrix<f64>>> {
    crate::error::check_vector("q", q, robot.n())?;
    Ok(derivatives(robot, &kinematics(robot, q)))
}

fn derivatives(robot: &Robot, kin: &Kinematics) -> Vec<DMatrix<f64>> {
    let n = robot.n();
    let body: Vec<_> = (0..n).map(|i| com_jacobian(robot, kin, i, None)).collect();
    (0..n)
        .map(|k| {
            let mut dh = DMatrix::zeros(n, n);
            for (i, (jp, jo)) in body.iter().enumerate() {
                let (djp, djo) = com_jacobian(robot, kin, i, Some(k));
                let m = robot.joints[i].inertia.mass;
                let ii = &kin.inertia[i];
                let di = if robot.is_ancestor(k, i) {
                    let w = skew(&kin.xi[k].ang);
                    w * ii - ii * w
                } else {
                    Mat3::zeros()
                };
                let a = m * djp.transpose() * jp + djo.transpose() * ii * jo;
                dh += &a + a.transpose() + jo.transpose() * di * jo;
            }
            dh
        })
        .collect()
}

/// The Christoffel symbols Γᵢⱼₖ = ½(∂Hᵢⱼ/∂qₖ + ∂Hᵢₖ/∂qⱼ − ∂Hⱼₖ/∂qᵢ), as `gamma[i][(j, k)]`.
pub fn christoffel_symbols(robot: &Robot, q: &[f64]) -> crate::Result<Vec<DMatrix<f64>>> {
    let dh = mass_matrix_derivatives(robot, q)?;
    let n = robot.n();
    Ok((0..n)
        .map(|i| {
            DMatrix::from_fn(n, n, |j, k| {
                0.5 * (dh[k][(i, j)] + dh[j][(i, k)] - dh[i][(j, k)])
            })
        })
        .collect())
}

pub(super) fn equations_of_motion(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
    let n = robot.n();
    let kin = kinematics(robot, q);
    let h_mat = mass_matrix(robot, &kin);
    let dh = derivatives(robot, &kin);
    // hᵢ = Σⱼₖ (∂Hᵢⱼ/∂qₖ − ½ ∂Hⱼₖ/∂qᵢ) q̇ⱼ q̇ₖ
    let mut h = DVector::zeros(n);
    for i in 0..n {
        let mut hi = 0.0;
        for j in 0..n {
            for k in 0..n {
                hi += (dh[k][(i, j)] - 0.5 * dh[i][(j, k)]) * qd[j] * qd[k];
            }
        }
        h[i] = hi;
    }
    // Gᵢ = −Σⱼ mⱼ gᵀ J_P,ᵢ⁽ʲ⁾
    let g = robot.gravity;
    let mut gv = DVector::zeros(n);
    for j in 0..n {
        let (jp, _) = com_jacobian(robot, &kin, j, None);
        let m = robot.joints[j].inertia.mass;
        gv -= m * jp.transpose() * g;
    }
    (h_mat, h, gv)
}
