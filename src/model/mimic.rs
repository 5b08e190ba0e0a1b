//! Mimic joints: joints driven by another joint, q_m = multiplier·q_k + offset.
//!
//! A robot with mimic joints keeps its full model (every joint, as a robot without mimic
//! joints has it) and the map from its coordinates — the independent joints only — to the
//! full joint vector, q_full = G·q + c, with one (coordinate, multiplier) pair per joint (G
//! has one non-zero per row). The kernels run once, on the full model and q_full, and the
//! results are reduced to the coordinates by the principle of virtual work (the coupling is
//! a scleronomic linear constraint, so G is constant):
//!
//!   poses(q) = poses_full(Gq + c),  J = J_full·G,  τ = Gᵀ·τ_full(Gq + c, Gq̇, Gq̈),
//!   H = Gᵀ·H_full·G,  C = Gᵀ·C_full(Gq + c, Gq̇)·G,  g = Gᵀ·g_full,  K = K_full,  P = P_full,
//!
//! and forward dynamics solves H·q̈ = τ − Gᵀ·h_full (h = C·q̇ + g) by Cholesky, O(n³) — the
//! articulated-body recursion has no form for coupled joints (Featherstone 2008, §8.1 on
//! constraints of the form q = Gy; Pinocchio's `JointModelMimic` couples joints the same way).
//! Robots without mimic joints never enter this module: their kernels run unchanged.
//!
//! Robot accessors read the independent joints (names, limits, drives): the model they
//! carry is the full one with the mimic joints locked, which the kernels never run on. The
//! algorithms not listed above refuse a robot with mimic joints.

use std::sync::Arc;

use nalgebra::{DMatrix, DVector};

use crate::algorithms::jacobian::JacobianFrame;
use crate::error::{check_finite, check_output, check_vector, Error, Result};
use crate::spatial::Pose;
use crate::workspace::Workspace;

use super::origin::Step;
use super::robot::Robot;

/// One mimic joint: `joint` follows `mimicked` as q_joint = multiplier·q_mimicked + offset
/// (URDF's `<mimic joint multiplier offset>`, defaults 1 and 0).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MimicJoint {
    pub joint: String,
    pub mimicked: String,
    pub multiplier: f64,
    pub offset: f64,
}

/// The full model of a robot with mimic joints, and the map q_full = G·q + c.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Coupling {
    /// Every joint independent: what the kernels run on.
    pub(crate) full: Robot,
    /// The mimic joints as given.
    pub(crate) spec: Vec<MimicJoint>,
    /// For each joint of the full model: (its coordinate, multiplier, offset).
    pub(crate) map: Vec<(usize, f64, f64)>,
    /// For each coordinate: its joint in the full model.
    pub(crate) independent: Vec<usize>,
}

impl Coupling {
    /// q_full = G·q + c.
    #[inline]
    fn expand_q(&self, q: &[f64], out: &mut [f64]) {
        for (o, &(k, m, c)) in out.iter_mut().zip(&self.map) {
            *o = m * q[k] + c;
        }
    }

    /// v_full = G·v.
    #[inline]
    fn expand_v(&self, v: &[f64], out: &mut [f64]) {
        for (o, &(k, m, _)) in out.iter_mut().zip(&self.map) {
            *o = m * v[k];
        }
    }

    /// out = Gᵀ·full.
    #[inline]
    fn reduce(&self, full: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        for (x, &(k, m, _)) in full.iter().zip(&self.map) {
            out[k] += m * x;
        }
    }

    /// out = Gᵀ·full·G (n×n).
    fn reduce_matrix(&self, full: &DMatrix<f64>, out: &mut DMatrix<f64>) {
        out.fill(0.0);
        for (j, &(kj, mj, _)) in self.map.iter().enumerate() {
            for (i, &(ki, mi, _)) in self.map.iter().enumerate() {
                out[(ki, kj)] += mi * mj * full[(i, j)];
            }
        }
    }

    /// out = full·G (rows × n).
    fn reduce_columns(&self, full: &DMatrix<f64>, out: &mut DMatrix<f64>) {
        out.fill(0.0);
        for (i, &(k, m, _)) in self.map.iter().enumerate() {
            for r in 0..full.nrows() {
                out[(r, k)] += m * full[(r, i)];
            }
        }
    }
}

/// The full-model scratch of a robot with mimic joints (part of its [`Workspace`]).
#[derive(Debug, Clone)]
pub(crate) struct CoupledWorkspace {
    full: Workspace,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
}

impl CoupledWorkspace {
    pub(crate) fn new(full: &Robot) -> Self {
        let n = full.n();
        CoupledWorkspace {
            full: Workspace::new(full),
            q: vec![0.0; n],
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
        }
    }
}

impl Robot {
    /// The same robot with the joints of `mimic` driven by the joints they mimic: its
    /// coordinates are the other joints, in their order (see the module docs). A mimicked
    /// joint that itself mimics another is followed to an independent one; the mimicked
    /// joints must be joints of the robot, none mimicked in a cycle.
    ///
    /// ```
    /// use robodyn::MimicJoint;
    /// let panda = robodyn::models::panda();
    /// // joint 7 turns with joint 6, twice as fast and offset by 0.1 rad
    /// let coupled = panda
    ///     .with_mimic(&[MimicJoint { joint: "q7".into(), mimicked: "q6".into(), multiplier: 2.0, offset: 0.1 }])
    ///     .unwrap();
    /// assert_eq!(coupled.n(), 6);
    /// let q = [0.1, -0.3, 0.2, -1.5, 0.1, 1.2];
    /// let full = [0.1, -0.3, 0.2, -1.5, 0.1, 1.2, 2.0 * 1.2 + 0.1];
    /// let (t, t_full) = (coupled.forward_kinematics(&q, None).unwrap(), panda.forward_kinematics(&full, None).unwrap());
    /// assert!((t - t_full).amax() < 1e-12);
    /// // H = Gᵀ H_full G: the coupled joint's inertia adds to joint 6 with 2² and 2
    /// let (h, h_full) = (coupled.mass_matrix(&q).unwrap(), panda.mass_matrix(&full).unwrap());
    /// let expected = h_full[(5, 5)] + 4.0 * h_full[(6, 6)] + 4.0 * h_full[(5, 6)];
    /// assert!((h[(5, 5)] - expected).abs() < 1e-12);
    /// ```
    pub fn with_mimic(&self, mimic: &[MimicJoint]) -> Result<Robot> {
        if self.coupling.is_some() {
            return Err(Error::invalid(
                "robot",
                "a robot without mimic joints",
                "a robot that has mimic joints already",
            ));
        }
        if mimic.is_empty() {
            return Ok(self.clone());
        }
        let n = self.n();
        let index = |argument: &str, name: &str| self.joint_index(argument, name);
        // Each joint's direct source: (mimicked joint, multiplier, offset).
        let mut source: Vec<Option<(usize, f64, f64)>> = vec![None; n];
        for m in mimic {
            let i = index("mimic joint", &m.joint)?;
            let k = index(&format!("joint {:?} mimics", m.joint), &m.mimicked)?;
            check_finite(
                &format!("joint {:?} mimic multiplier and offset", m.joint),
                &[m.multiplier, m.offset],
            )?;
            if source[i].is_some() {
                return Err(Error::invalid(
                    "mimic joint",
                    "each joint mimicking one joint",
                    format!("{:?} twice", m.joint),
                ));
            }
            if i == k {
                return Err(Error::invalid(
                    &format!("joint {:?} mimics", m.joint),
                    "another joint",
                    "itself",
                ));
            }
            source[i] = Some((k, m.multiplier, m.offset));
        }
        // Follow chains of mimics to an independent joint: q_i = m·(m'·q_r + c') + c.
        let mut root: Vec<(usize, f64, f64)> = Vec::with_capacity(n);
        for i in 0..n {
            let (mut at, mut mul, mut off) = (i, 1.0, 0.0);
            let mut steps = 0;
            while let Some((k, m, c)) = source[at] {
                off += mul * c;
                mul *= m;
                at = k;
                steps += 1;
                if steps > n {
                    return Err(Error::invalid(
                        "mimic joints",
                        "chains of mimic joints that end at an independent joint",
                        format!("a cycle through joint {:?}", self.joints[i].name),
                    ));
                }
            }
            root.push((at, mul, off));
        }
        let independent: Vec<usize> = (0..n).filter(|&i| source[i].is_none()).collect();
        let mut coordinate = vec![usize::MAX; n];
        for (k, &i) in independent.iter().enumerate() {
            coordinate[i] = k;
        }
        let map: Vec<(usize, f64, f64)> = root
            .iter()
            .map(|&(r, m, c)| (coordinate[r], m, c))
            .collect();
        let names: Vec<&str> = mimic.iter().map(|m| m.joint.as_str()).collect();
        let mut coupled = self.lock_joints(&names, None)?;
        coupled.coupling = Some(Arc::new(Coupling {
            full: self.clone(),
            spec: mimic.to_vec(),
            map,
            independent,
        }));
        let mut origin = self.origin.clone();
        origin.push(Step::Mimic(mimic.to_vec()));
        coupled.origin = origin;
        Ok(coupled)
    }

    /// The mimic joints of this robot (empty for a robot without them).
    pub fn mimic_joints(&self) -> &[MimicJoint] {
        match &self.coupling {
            Some(c) => &c.spec,
            None => &[],
        }
    }

    /// The model with every joint independent that a robot with mimic joints couples
    /// (`None` for a robot without mimic joints).
    pub fn uncoupled(&self) -> Option<&Robot> {
        self.coupling.as_ref().map(|c| &c.full)
    }

    /// The full joint vector q_full = G·q + c of coordinates `q` (for a robot without
    /// mimic joints, `q` itself).
    pub fn expand_coordinates(&self, q: &[f64]) -> Result<Vec<f64>> {
        check_vector("q", q, self.n())?;
        match &self.coupling {
            None => Ok(q.to_vec()),
            Some(c) => {
                let mut out = vec![0.0; c.full.n()];
                c.expand_q(q, &mut out);
                Ok(out)
            }
        }
    }

    /// [`Robot::lock_joints`] of a robot with mimic joints: `names` are coordinates (joints
    /// of [`Robot::joint_names`]) and `q` one value per coordinate. The named joints are
    /// locked in the full model together with every joint that follows them, at
    /// q_full = G·q + c; the other mimic joints keep their coupling.
    pub(crate) fn lock_coupled_joints(&self, names: &[&str], q: Option<&[f64]>) -> Result<Robot> {
        let c = self.coupling.as_ref().expect("a robot with mimic joints");
        let n = self.n();
        let mut coordinates = vec![0.0; n];
        if let Some(q) = q {
            check_vector("q", q, n)?;
            coordinates.copy_from_slice(q);
        }
        let mut locked = vec![false; n];
        for name in names {
            let i = self.joint_index("names", name)?;
            locked[i] = true;
        }
        let mut full_q = vec![0.0; c.full.n()];
        c.expand_q(&coordinates, &mut full_q);
        let full_names: Vec<&str> = c
            .full
            .joints
            .iter()
            .zip(&c.map)
            .filter(|(_, &(k, _, _))| locked[k])
            .map(|(j, _)| j.name.as_str())
            .collect();
        let spec: Vec<MimicJoint> = c
            .spec
            .iter()
            .filter(|m| !full_names.contains(&m.joint.as_str()))
            .cloned()
            .collect();
        c.full
            .lock_joints(&full_names, Some(&full_q))?
            .with_mimic(&spec)
    }

    /// A derivation of a robot with mimic joints: `f` applied to its full model, coupled again.
    pub(crate) fn recouple(&self, f: impl FnOnce(Robot) -> Result<Robot>) -> Option<Result<Robot>> {
        let c = self.coupling.as_ref()?;
        Some(f(c.full.clone()).and_then(|full| full.with_mimic(&c.spec)))
    }
}

/// The error of an algorithm that has no form for coupled joints.
#[cold]
#[inline(never)]
pub(crate) fn unsupported() -> Error {
    Error::invalid(
        "robot",
        "a robot without mimic joints for this algorithm (robots with mimic joints have poses, Jacobians, inverse and forward dynamics, H, C, gravity, energies and simulation)",
        "a robot loaded with mimic=True (load it with mimic=False, or lock its mimic joints)",
    )
}

/// Runs `f` on a coupled robot's full-model scratch and its own buffers (the scratch is
/// moved out of the workspace for the call and back).
fn with_parts<R>(
    robot: &Robot,
    ws: &mut Workspace,
    f: impl FnOnce(&mut CoupledWorkspace, &mut Workspace) -> Result<R>,
) -> Result<R> {
    let Some(mut cw) = ws.coupled.take().filter(|_| ws.fits(robot)) else {
        return Err(Error::shape(
            "workspace",
            "a workspace for this robot (Workspace::new(&robot))",
            "one for another robot",
        ));
    };
    let r = f(&mut cw, ws);
    ws.coupled = Some(cw);
    r
}

pub(crate) fn link_poses<'w>(
    robot: &Robot,
    c: &Coupling,
    ws: &'w mut Workspace,
    q: &[f64],
) -> Result<&'w [Pose]> {
    check_vector("q", q, robot.n())?;
    with_parts(robot, ws, |cw, ws| {
        c.expand_q(q, &mut cw.q);
        let poses =
            crate::algorithms::forward_kinematics::link_poses(&c.full, &mut cw.full, &cw.q)?;
        ws.o_m_l.copy_from_slice(poses);
        Ok(())
    })?;
    Ok(&ws.o_m_l)
}

pub(crate) fn frame_pose(
    robot: &Robot,
    c: &Coupling,
    ws: &mut Workspace,
    q: &[f64],
    link: Option<usize>,
) -> Result<Pose> {
    check_vector("q", q, robot.n())?;
    robot.target_link(link)?;
    with_parts(robot, ws, |cw, _| {
        c.expand_q(q, &mut cw.q);
        crate::algorithms::forward_kinematics::frame_pose(&c.full, &mut cw.full, &cw.q, link)
    })
}

pub(crate) fn jacobian<'w>(
    robot: &Robot,
    c: &Coupling,
    ws: &'w mut Workspace,
    q: &[f64],
    link: Option<usize>,
    frame: JacobianFrame,
) -> Result<&'w DMatrix<f64>> {
    check_vector("q", q, robot.n())?;
    robot.target_link(link)?;
    with_parts(robot, ws, |cw, ws| {
        c.expand_q(q, &mut cw.q);
        let j = crate::algorithms::jacobian::jacobian(&c.full, &mut cw.full, &cw.q, link, frame)?;
        c.reduce_columns(j, &mut ws.jacobian);
        Ok(())
    })?;
    Ok(&ws.jacobian)
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn rnea<'w>(
    robot: &Robot,
    c: &Coupling,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    f_tip: Option<&[f64; 6]>,
) -> Result<&'w DVector<f64>> {
    let n = robot.n();
    check_vector("q", q, n)?;
    check_vector("qd", qd, n)?;
    check_vector("qdd", qdd, n)?;
    with_parts(robot, ws, |cw, ws| {
        c.expand_q(q, &mut cw.q);
        c.expand_v(qd, &mut cw.qd);
        c.expand_v(qdd, &mut cw.qdd);
        let tau =
            crate::algorithms::rnea::rnea(&c.full, &mut cw.full, &cw.q, &cw.qd, &cw.qdd, f_tip)?;
        c.reduce(tau.as_slice(), ws.tau.as_mut_slice());
        Ok(())
    })?;
    Ok(&ws.tau)
}

pub(crate) fn gravity_torques<'w>(
    robot: &Robot,
    c: &Coupling,
    ws: &'w mut Workspace,
    q: &[f64],
) -> Result<&'w DVector<f64>> {
    check_vector("q", q, robot.n())?;
    with_parts(robot, ws, |cw, ws| {
        c.expand_q(q, &mut cw.q);
        let g = crate::algorithms::rnea::gravity_torques(&c.full, &mut cw.full, &cw.q)?;
        c.reduce(g.as_slice(), ws.tau.as_mut_slice());
        Ok(())
    })?;
    Ok(&ws.tau)
}

pub(crate) fn crba<'w>(
    robot: &Robot,
    c: &Coupling,
    ws: &'w mut Workspace,
    q: &[f64],
) -> Result<&'w DMatrix<f64>> {
    check_vector("q", q, robot.n())?;
    with_parts(robot, ws, |cw, ws| {
        c.expand_q(q, &mut cw.q);
        let h = crate::algorithms::crba::crba(&c.full, &mut cw.full, &cw.q)?;
        ws.size_mass_matrix();
        c.reduce_matrix(h, &mut ws.mass_matrix);
        Ok(())
    })?;
    Ok(&ws.mass_matrix)
}

pub(crate) fn coriolis_matrix(
    robot: &Robot,
    c: &Coupling,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
) -> Result<DMatrix<f64>> {
    let n = robot.n();
    check_vector("q", q, n)?;
    check_vector("qd", qd, n)?;
    with_parts(robot, ws, |cw, _| {
        c.expand_q(q, &mut cw.q);
        c.expand_v(qd, &mut cw.qd);
        let full =
            crate::algorithms::coriolis::coriolis_matrix(&c.full, &mut cw.full, &cw.q, &cw.qd)?;
        let mut out = DMatrix::zeros(n, n);
        c.reduce_matrix(&full, &mut out);
        Ok(out)
    })
}

pub(crate) fn kinetic_energy(
    robot: &Robot,
    c: &Coupling,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
) -> Result<f64> {
    check_vector("q", q, robot.n())?;
    check_vector("qd", qd, robot.n())?;
    with_parts(robot, ws, |cw, _| {
        c.expand_q(q, &mut cw.q);
        c.expand_v(qd, &mut cw.qd);
        crate::algorithms::energy::kinetic_energy(&c.full, &mut cw.full, &cw.q, &cw.qd)
    })
}

pub(crate) fn potential_energy(
    robot: &Robot,
    c: &Coupling,
    ws: &mut Workspace,
    q: &[f64],
) -> Result<f64> {
    check_vector("q", q, robot.n())?;
    with_parts(robot, ws, |cw, _| {
        c.expand_q(q, &mut cw.q);
        crate::algorithms::energy::potential_energy(&c.full, &mut cw.full, &cw.q)
    })
}

/// q̈ = H⁻¹(τ − Gᵀ·h_full) by Cholesky (whichever method is asked for). Fills `ws.qdd`.
pub(crate) fn forward_dynamics<'w>(
    robot: &Robot,
    c: &Coupling,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<&'w DVector<f64>> {
    let n = robot.n();
    check_vector("tau", tau, n)?;
    let zeros = vec![0.0; n];
    let mut rhs = DVector::from_column_slice(tau);
    rhs -= rnea(robot, c, ws, q, qd, &zeros, None)?;
    crba(robot, c, ws, q)?;
    let Some(chol) = nalgebra::linalg::Cholesky::new(ws.mass_matrix.clone()) else {
        return Err(Error::SingularMassMatrix {
            detail: "its Cholesky factorisation failed".to_string(),
        });
    };
    chol.solve_mut(&mut rhs);
    ws.qdd.copy_from(&rhs);
    check_output(
        "forward_dynamics",
        ws.qdd.as_slice(),
        &[("q", q), ("qd", qd), ("tau", tau)],
    )?;
    Ok(&ws.qdd)
}

/// Forward dynamics with the joints' friction, Gᵀ·τ_f,full(G·q̇), acting as well.
pub(crate) fn forward_dynamics_with_friction<'w>(
    robot: &Robot,
    c: &Coupling,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<&'w DVector<f64>> {
    let n = robot.n();
    check_vector("qd", qd, n)?;
    check_vector("tau", tau, n)?;
    let mut qd_full = vec![0.0; c.full.n()];
    c.expand_v(qd, &mut qd_full);
    let mut friction_full = vec![0.0; c.full.n()];
    c.full.friction_torques_into(&qd_full, &mut friction_full)?;
    let mut total = vec![0.0; n];
    c.reduce(&friction_full, &mut total);
    for (t, x) in total.iter_mut().zip(tau) {
        *t += x;
    }
    forward_dynamics(robot, c, ws, q, qd, &total)
}

/// (H, h, g) of the textbook formulations, reduced: Gᵀ·H_full·G, Gᵀ·h_full, Gᵀ·g_full.
pub(crate) fn equations_of_motion(
    c: &Coupling,
    q: &[f64],
    qd: &[f64],
    method: crate::lagrangian::Method,
) -> Result<(DMatrix<f64>, DVector<f64>, DVector<f64>)> {
    let n = c.independent.len();
    let mut qf = vec![0.0; c.full.n()];
    let mut qdf = vec![0.0; c.full.n()];
    c.expand_q(q, &mut qf);
    c.expand_v(qd, &mut qdf);
    let (hf, cf, gf) = crate::lagrangian::equations_of_motion(&c.full, &qf, &qdf, method)?;
    let mut h = DMatrix::zeros(n, n);
    c.reduce_matrix(&hf, &mut h);
    let mut cv = DVector::zeros(n);
    c.reduce(cf.as_slice(), cv.as_mut_slice());
    let mut g = DVector::zeros(n);
    c.reduce(gf.as_slice(), g.as_mut_slice());
    Ok((h, cv, g))
}
