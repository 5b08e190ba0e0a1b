//! The centre of mass and the centroidal momentum (Orin, Goswami & Lee 2013).
//!
//! The bodies counted are those the joints carry (a link fixed to the base never moves and
//! is left out, as Pinocchio leaves out the inertia attached to its world). With body i of
//! mass mᵢ, centre of mass cᵢ and rotational inertia Īᵢ about cᵢ (base axes), the subtree of
//! joint j has mass Mⱼ = Σ mᵢ, first moment hⱼ = Σ mᵢcᵢ and rotational inertia about the base
//! origin Kⱼ = Σ (Īᵢ + mᵢ\[cᵢ\]×ᵀ\[cᵢ\]×), each summed from the leaves to the root in one pass.
//!
//! - Centre of mass c = h/M over every body; its Jacobian J_c (3×n) has column j
//!   zⱼ × (hⱼ − Mⱼpⱼ)/M for a revolute joint (axis zⱼ through pⱼ), Mⱼzⱼ/M for a prismatic one.
//! - Centroidal momentum matrix A_g (6×n, rows [linear; angular], the angular momentum about
//!   c, base axes): joint j moving at unit rate gives its subtree the spatial velocity
//!   (ω, v_O) = (zⱼ, pⱼ × zⱼ) (revolute) or (0, zⱼ) (prismatic), v_O the velocity of the
//!   point at the base origin, and so the momentum p = Mⱼv_O − hⱼ × ω, L_O = Kⱼω + hⱼ × v_O;
//!   column j is [p; L_O − c × p]. h_g = A_g q̇ (Orin, Goswami & Lee 2013, eq. 8; the
//!   composite-inertia form of Pinocchio's `ccrba`).
//! - Ȧ_g (Pinocchio's `dccrba`) differentiates each column along the motion: with each body's
//!   angular velocity ωᵢ and ċᵢ = ȯᵢ + ωᵢ × (cᵢ − oᵢ), ḣⱼ = Σ mᵢċᵢ, K̇ⱼ = Σ (\[ωᵢ\]×Īᵢ − Īᵢ\[ωᵢ\]× +
//!   mᵢ(2cᵢ·ċᵢ 1 − ċᵢcᵢᵀ − cᵢċᵢᵀ)), żⱼ = ωⱼ × zⱼ and ṗⱼ = ȯⱼ, so that
//!   ḣ_g = A_g q̈ + Ȧ_g q̇.

use super::check_workspace;
use super::forward_kinematics::joint_poses_unchecked;
use super::jacobian_dot::base_velocities_unchecked;
use crate::error::{check_output, check_vector, Error, Result};
use crate::model::{JointKind, Robot};
use crate::scalar::Real;
use crate::spatial::{ops, sym_sandwich, Mat3, PoseT, Vec3};
use crate::workspace::Workspace;
use nalgebra::{DMatrix, Matrix3, Vector3};

/// The subtree sums (Mⱼ, hⱼ, and with `rotational` Kⱼ) of every joint from the joint poses
/// in `ws`, and the total (M, h) of the robot.
fn subtree_sums(robot: &Robot, ws: &mut Workspace, rotational: bool) -> (f64, Vec3) {
    let Workspace {
        o_m_i,
        subtree_mass,
        subtree_moment,
        subtree_inertia,
        ..
    } = ws;
    let inertia = rotational.then_some(&mut subtree_inertia[..]);
    subtree_sums_of(robot, o_m_i, subtree_mass, subtree_moment, inertia)
}

/// The subtree sums for any scalar (one state, or four in lanes) from the joint poses ⁰Mᵢ:
/// the masses Mⱼ (model constants), the first moments hⱼ and, when `subtree_inertia` is
/// given, the rotational inertias Kⱼ about the base origin; returns the whole tree's (M, h).
#[inline(always)]
pub(crate) fn subtree_sums_of<T: Real>(
    robot: &Robot,
    o_m_i: &[PoseT<T>],
    subtree_mass: &mut [f64],
    subtree_moment: &mut [Vector3<T>],
    mut subtree_inertia: Option<&mut [Matrix3<T>]>,
) -> (f64, Vector3<T>) {
    let n = robot.n();
    let (o_m_i, subtree_mass, subtree_moment) = (
        &o_m_i[..n],
        &mut subtree_mass[..n],
        &mut subtree_moment[..n],
    );
    for (i, joint) in robot.joints.iter().enumerate() {
        let m = &o_m_i[i];
        let mass = joint.inertia.mass;
        let c = ops::add(&ops::mv_fx(&m.rot, &joint.com), &m.trans);
        subtree_mass[i] = mass;
        subtree_moment[i] = ops::scale(&c, T::splat(mass));
        if let Some(k) = subtree_inertia.as_deref_mut() {
            let about_com = sym_sandwich(&m.rot, &ops::lift_m(&joint.inertia_at_com));
            k[i] = ops::madd(&about_com, &parallel_axis(mass, &c));
        }
    }
    let (mut total, mut moment) = (0.0, Vector3::from_element(T::ZERO));
    for i in (0..n).rev() {
        let (mass, h) = (subtree_mass[i], subtree_moment[i]);
        match robot.joints[i].parent {
            Some(p) => {
                subtree_mass[p] += mass;
                subtree_moment[p] = ops::add(&subtree_moment[p], &h);
                if let Some(k) = subtree_inertia.as_deref_mut() {
                    k[p] = ops::madd(&k[p], &k[i]);
                }
            }
            None => {
                total += mass;
                moment = ops::add(&moment, &h);
            }
        }
    }
    (total, moment)
}

/// m\[c\]×ᵀ\[c\]× = m((c·c)1 − ccᵀ): the inertia about the origin of a point mass m at c.
#[inline(always)]
pub(crate) fn parallel_axis<T: Real>(m: f64, c: &Vector3<T>) -> Matrix3<T> {
    let (x, y, z) = (c.x, c.y, c.z);
    ops::sym(
        (y * y + z * z) * m,
        -(x * y) * m,
        -(x * z) * m,
        (x * x + z * z) * m,
        -(y * z) * m,
        (x * x + y * y) * m,
    )
}

/// The total mass, or an error for a robot whose joints carry none.
fn massive(total: f64) -> Result<f64> {
    if total > 0.0 {
        Ok(total)
    } else {
        Err(Error::invalid(
            "robot",
            "bodies with mass for a centre of mass",
            format!("a total mass of {total} kg on the joints"),
        ))
    }
}

/// The spatial velocity (ω, v_O) that joint j at unit rate gives its subtree (v_O: the
/// velocity of the point at the base origin), from its axis z through p.
#[inline(always)]
fn unit_motion<T: Real>(
    kind: JointKind,
    z: &Vector3<T>,
    p: &Vector3<T>,
) -> (Vector3<T>, Vector3<T>) {
    match kind {
        JointKind::Revolute => (*z, ops::cross(p, z)),
        JointKind::Prismatic => (Vector3::from_element(T::ZERO), *z),
    }
}

/// The checks and the passes every algorithm here starts with: the joint poses at `q` and
/// the subtree sums (with the rotational inertias when `rotational`); returns the total mass
/// (an error for none) and the first moment h.
pub(crate) fn poses_and_sums(
    robot: &Robot,
    ws: &mut Workspace,
    q: &[f64],
    rotational: bool,
) -> Result<(f64, Vec3)> {
    check_workspace(robot, ws)?;
    check_vector("q", q, robot.n())?;
    joint_poses_unchecked(robot, ws, q);
    let (total, h) = subtree_sums(robot, ws, rotational);
    Ok((massive(total)?, h))
}

/// The centre of mass c (base frame) of the bodies the joints carry at `q`.
pub fn center_of_mass(robot: &Robot, ws: &mut Workspace, q: &[f64]) -> Result<Vec3> {
    let (total, h) = poses_and_sums(robot, ws, q, false)?;
    let c = h / total;
    check_output("center_of_mass", c.as_slice(), &[("q", q)])?;
    Ok(c)
}

/// J_c = ∂c/∂q (3×n, base frame) of the centre of mass at `q`; fills `ws.com_jacobian`.
pub fn com_jacobian<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
) -> Result<&'w DMatrix<f64>> {
    let n = robot.n();
    let (total, _) = poses_and_sums(robot, ws, q, false)?;
    sized(&mut ws.com_jacobian, 3, n);
    for (j, joint) in robot.joints.iter().enumerate() {
        let m = &ws.o_m_i[j];
        let z = joint.axis_in(m);
        let col = match joint.kind {
            JointKind::Revolute => z.cross(&(ws.subtree_moment[j] - m.trans * ws.subtree_mass[j])),
            JointKind::Prismatic => z * ws.subtree_mass[j],
        } / total;
        ws.com_jacobian.fixed_view_mut::<3, 1>(0, j).copy_from(&col);
    }
    check_output("com_jacobian", ws.com_jacobian.as_slice(), &[("q", q)])?;
    Ok(&ws.com_jacobian)
}

/// A_g (6×n, rows [linear; angular about the centre of mass], base axes), the centroidal
/// momentum matrix at `q`: h_g = A_g q̇. Fills `ws.centroidal`.
pub fn centroidal_momentum_matrix<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
) -> Result<&'w DMatrix<f64>> {
    let n = robot.n();
    let (total, h) = poses_and_sums(robot, ws, q, true)?;
    let c = h / total;
    sized(&mut ws.centroidal, 6, n);
    for j in 0..n {
        let (p, l) = centroidal_column(robot, ws, j, &c);
        write_column(&mut ws.centroidal, j, &p, &l);
    }
    check_output(
        "centroidal_momentum_matrix",
        ws.centroidal.as_slice(),
        &[("q", q)],
    )?;
    Ok(&ws.centroidal)
}

/// Column j of A_g about the point `c` (base axes), [p; L_O − c × p], from the joint poses
/// and the subtree sums in `ws`.
#[inline]
pub(crate) fn centroidal_column(robot: &Robot, ws: &Workspace, j: usize, c: &Vec3) -> (Vec3, Vec3) {
    let sums = (
        ws.subtree_mass[j],
        &ws.subtree_moment[j],
        &ws.subtree_inertia[j],
    );
    centroidal_column_of(robot, &ws.o_m_i[j], j, sums, c)
}

/// [`centroidal_column`] for any scalar, from joint j's pose ⁰Mⱼ and its subtree's sums
/// (Mⱼ, hⱼ, Kⱼ).
#[inline(always)]
pub(crate) fn centroidal_column_of<T: Real>(
    robot: &Robot,
    pose: &PoseT<T>,
    j: usize,
    (mass, hj, k): (f64, &Vector3<T>, &Matrix3<T>),
    c: &Vector3<T>,
) -> (Vector3<T>, Vector3<T>) {
    let joint = &robot.joints[j];
    let (w, v) = unit_motion(joint.kind, &joint.axis_in(pose), &pose.trans);
    let p = ops::sub(&ops::scale(&v, T::splat(mass)), &ops::cross(hj, &w));
    let l_o = ops::add(&ops::sym_mv(k, &w), &ops::cross(hj, &v));
    (p, ops::sub(&l_o, &ops::cross(c, &p)))
}

/// Ȧ_g (6×n), the time derivative of the centroidal momentum matrix along q̇ (Pinocchio's
/// `dccrba`): ḣ_g = A_g q̈ + Ȧ_g q̇. Fills `ws.centroidal` with A_g and `ws.centroidal_dot`
/// with Ȧ_g.
pub fn centroidal_momentum_matrix_dot<'w>(
    robot: &Robot,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
) -> Result<&'w DMatrix<f64>> {
    let n = robot.n();
    let (total, h) = poses_and_sums(robot, ws, q, true)?;
    check_vector("qd", qd, n)?;
    base_velocities_unchecked(robot, ws, qd);
    // The rates ḣⱼ and K̇ⱼ, summed as hⱼ and Kⱼ are.
    for (i, joint) in robot.joints.iter().enumerate() {
        let m = &ws.o_m_i[i];
        let (w, o_dot) = (ws.o_vel[i].ang, ws.o_vel[i].lin);
        let mass = joint.inertia.mass;
        let c = m.act_point(&joint.com);
        let c_dot = o_dot + w.cross(&(c - m.trans));
        let about_com = m.rot * joint.inertia_at_com * m.rot.transpose();
        let wx = crate::spatial::skew(&w);
        let shift = Mat3::identity() * (2.0 * c.dot(&c_dot))
            - c_dot * c.transpose()
            - c * c_dot.transpose();
        ws.subtree_moment_rate[i] = c_dot * mass;
        ws.subtree_inertia_rate[i] = wx * about_com - about_com * wx + shift * mass;
    }
    let mut h_dot = Vec3::zeros();
    for i in (0..n).rev() {
        match robot.joints[i].parent {
            Some(p) => {
                let (hd, kd) = (ws.subtree_moment_rate[i], ws.subtree_inertia_rate[i]);
                ws.subtree_moment_rate[p] += hd;
                ws.subtree_inertia_rate[p] += kd;
            }
            None => h_dot += ws.subtree_moment_rate[i],
        }
    }
    let (c, c_dot) = (h / total, h_dot / total);
    sized(&mut ws.centroidal, 6, n);
    sized(&mut ws.centroidal_dot, 6, n);
    for (j, joint) in robot.joints.iter().enumerate() {
        let m = &ws.o_m_i[j];
        let (z, p_j) = (joint.axis_in(m), m.trans);
        let (z_dot, p_j_dot) = (ws.o_vel[j].ang.cross(&z), ws.o_vel[j].lin);
        let (w, v) = unit_motion(joint.kind, &z, &p_j);
        let (w_dot, v_dot) = match joint.kind {
            JointKind::Revolute => (z_dot, p_j_dot.cross(&z) + p_j.cross(&z_dot)),
            JointKind::Prismatic => (Vec3::zeros(), z_dot),
        };
        let (mass, hj, k) = (
            ws.subtree_mass[j],
            ws.subtree_moment[j],
            &ws.subtree_inertia[j],
        );
        let (hj_dot, k_dot) = (ws.subtree_moment_rate[j], &ws.subtree_inertia_rate[j]);
        let p = v * mass - hj.cross(&w);
        let p_dot = v_dot * mass - hj_dot.cross(&w) - hj.cross(&w_dot);
        let l_o = k * w + hj.cross(&v);
        let l_o_dot = k_dot * w + k * w_dot + hj_dot.cross(&v) + hj.cross(&v_dot);
        write_column(&mut ws.centroidal, j, &p, &(l_o - c.cross(&p)));
        let l_dot = l_o_dot - c_dot.cross(&p) - c.cross(&p_dot);
        write_column(&mut ws.centroidal_dot, j, &p_dot, &l_dot);
    }
    check_output(
        "centroidal_momentum_matrix_dot",
        ws.centroidal_dot.as_slice(),
        &[("q", q), ("qd", qd)],
    )?;
    Ok(&ws.centroidal_dot)
}

/// Gives `m` the shape rows × cols at its first use (later calls allocate nothing).
fn sized(m: &mut DMatrix<f64>, rows: usize, cols: usize) {
    if m.shape() != (rows, cols) {
        *m = DMatrix::zeros(rows, cols);
    }
}

#[inline]
fn write_column(out: &mut DMatrix<f64>, j: usize, lin: &Vector3<f64>, ang: &Vector3<f64>) {
    out.fixed_view_mut::<3, 1>(0, j).copy_from(lin);
    out.fixed_view_mut::<3, 1>(3, j).copy_from(ang);
}

impl Robot {
    /// The centre of mass (base frame) of the bodies the joints carry; see
    /// [`center_of_mass`](crate::algorithms::centroidal::center_of_mass).
    ///
    /// ```
    /// // The two-link arm of the course chapter: 1 kg at the middle of each 1 m link.
    /// let arm = robodyn::models::two_link(1.0, 1.0, 1.0, 1.0, [0.0, 0.0]).unwrap();
    /// let c = arm.center_of_mass(&[0.0, 0.0]).unwrap();
    /// assert!((c.x - 1.0).abs() < 1e-12 && c.y.abs() < 1e-12);
    /// ```
    pub fn center_of_mass(&self, q: &[f64]) -> Result<Vec3> {
        center_of_mass(self, &mut Workspace::new(self), q)
    }

    /// J_c = ∂c/∂q (3×n, base frame); see
    /// [`com_jacobian`](crate::algorithms::centroidal::com_jacobian).
    pub fn com_jacobian(&self, q: &[f64]) -> Result<DMatrix<f64>> {
        Ok(com_jacobian(self, &mut Workspace::new(self), q)?.clone())
    }

    /// The centroidal momentum matrix A_g (6×n); see
    /// [`centroidal_momentum_matrix`](crate::algorithms::centroidal::centroidal_momentum_matrix).
    pub fn centroidal_momentum_matrix(&self, q: &[f64]) -> Result<DMatrix<f64>> {
        Ok(centroidal_momentum_matrix(self, &mut Workspace::new(self), q)?.clone())
    }

    /// The centroidal momentum h_g = A_g q̇ = [linear; angular about the centre of mass].
    pub fn centroidal_momentum(&self, q: &[f64], qd: &[f64]) -> Result<nalgebra::Vector6<f64>> {
        check_vector("qd", qd, self.n())?;
        let a = self.centroidal_momentum_matrix(q)?;
        let h = a * nalgebra::DVector::from_column_slice(qd);
        check_output("centroidal_momentum", h.as_slice(), &[("q", q), ("qd", qd)])?;
        Ok(nalgebra::Vector6::from_column_slice(h.as_slice()))
    }

    /// Ȧ_g (6×n) along q̇; see
    /// [`centroidal_momentum_matrix_dot`](crate::algorithms::centroidal::centroidal_momentum_matrix_dot).
    pub fn centroidal_momentum_matrix_dot(&self, q: &[f64], qd: &[f64]) -> Result<DMatrix<f64>> {
        Ok(centroidal_momentum_matrix_dot(self, &mut Workspace::new(self), q, qd)?.clone())
    }
}
