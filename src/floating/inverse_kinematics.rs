//! Whole-body inverse kinematics of a floating robot: a configuration q that puts several
//! frames (the feet, the hands, the head) at their target poses in the world at once, the
//! base moving freely or held where it is.
//!
//! The fixed-base solver's Levenberg–Marquardt with Sugihara's (2011) adaptive damping
//! ([`crate::algorithms::inverse_kinematics`]), on the stacked error of the m targets in
//! world axes and on the tangent space of q:
//!
//! ```text
//! e = [e₁; …; e_m],   e_k = [p_k,d − p_k ;  log(R_k,d R_kᵀ)],   E = ½ Σ_k e_kᵀ W_k e_k
//! (Σ_k J_kᵀ W_k J_k + λ 1) Δv = Σ_k J_kᵀ W_k e_k,   λ = E + λ̄
//! q ← q ⊕ Δv                      (the base by the exponential map of SE(3), the joints added)
//! ```
//!
//! with J_k the frame Jacobian of target k in world axes at its origin (Pinocchio's
//! `LOCAL_WORLD_ALIGNED`, [`FloatingRobot::jacobian_into`]). With the base held
//! ([`IkBase::Fixed`]) the step has the n joint coordinates only and the base stays at
//! q0's pose. Joint limits are kept by clamping every iterate; restarts draw the joints
//! within their limits and keep the start's base. A target whose weights are all zero but
//! for the position ([1, 1, 1, 0, 0, 0]) is a point target (a foot on the ground, a hand
//! to reach).

use super::free_joint::{self, NQ, NV};
use super::FloatingRobot;
use crate::algorithms::forward_kinematics::{joint_poses_unchecked, target_pose};
use crate::algorithms::inverse_kinematics::{
    check_mask, check_options, check_target, levenberg_marquardt, pose_error, solve_rows,
    start_joints, IkOptions, IkProblem, IkResult, IkStatus, LmBuffers, Rng,
};
use crate::algorithms::jacobian::point_jacobian_into;
use crate::error::{check_vector, Error, Result};
use crate::spatial::{skew, Mat3, Pose, Vec3};
use crate::workspace::Workspace;
use nalgebra::{DMatrix, DVector};

/// Whether the whole-body solve may move the base.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum IkBase {
    /// The base moves freely with the joints (nv unknowns).
    #[default]
    Free,
    /// The base stays at the start's pose; only the joints move (n unknowns).
    Fixed,
}

/// One frame and the pose it should reach: the tool (`link = None`) or a link, its target
/// pose in the world, and the weights of its rows [x, y, z, ωx, ωy, ωz] (world axes;
/// `None`: the options' `mask`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkTarget {
    pub link: Option<usize>,
    pub pose: Pose,
    pub mask: Option<[f64; 6]>,
}

/// Scratch space of [`FloatingRobot::inverse_kinematics_into`], built once per robot so
/// that solves allocate nothing (but for a first solve with more targets than before).
#[derive(Debug, Clone)]
pub struct FloatingIkWorkspace {
    ws: Workspace,
    n: usize,
    /// The iterates and the system, for the free base (nv) and for the held one (n).
    free: LmBuffers,
    held: LmBuffers,
    /// The tree's point Jacobian of one target (6 × n, base axes).
    jac: DMatrix<f64>,
    /// Target k's error (6 values) and origin in the base frame, at the q last evaluated.
    errors: Vec<[f64; 6]>,
    points: Vec<Vec3>,
    /// The base's rotation at that q.
    base_rot: Mat3,
    /// The base part of the start (q0's, or the neutral pose).
    base_start: [f64; NQ],
    /// Which of `free` and `held` the last solve used.
    last: IkBase,
}

impl FloatingIkWorkspace {
    pub fn new(robot: &FloatingRobot) -> Self {
        let (n, nq, nv) = (robot.n(), robot.nq(), robot.nv());
        FloatingIkWorkspace {
            ws: robot.workspace(),
            n,
            free: LmBuffers::new(nq, nv),
            held: LmBuffers::new(nq, n),
            jac: DMatrix::zeros(6, n),
            errors: Vec::new(),
            points: Vec::new(),
            base_rot: Mat3::identity(),
            base_start: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
            last: IkBase::Free,
        }
    }

    /// The configuration of the last solve (nq values).
    pub fn q(&self) -> &[f64] {
        match self.last {
            IkBase::Free => &self.free.q,
            IkBase::Fixed => &self.held.q,
        }
    }
}

/// The frames of a floating robot at their targets, in the world.
struct FramesAtTargets<'a> {
    robot: &'a FloatingRobot,
    ws: &'a mut Workspace,
    jac: &'a mut DMatrix<f64>,
    errors: &'a mut [[f64; 6]],
    points: &'a mut [Vec3],
    base_rot: &'a mut Mat3,
    base_start: &'a [f64; NQ],
    targets: &'a [IkTarget],
    /// The bodies that carry the targets.
    bodies: &'a [Option<usize>],
    mask: &'a [f64; 6],
    base: IkBase,
    joint_limits: bool,
}

impl FramesAtTargets<'_> {
    /// The columns of the step: the base's six first when it moves.
    fn base_columns(&self) -> usize {
        match self.base {
            IkBase::Free => NV,
            IkBase::Fixed => 0,
        }
    }
}

impl IkProblem for FramesAtTargets<'_> {
    fn start(&self, attempt: usize, q0: Option<&[f64]>, rng: &mut Rng, q: &mut [f64]) {
        q[..NQ].copy_from_slice(self.base_start);
        let joints = q0.map(|q0| &q0[NQ..]);
        start_joints(
            &self.robot.tree,
            attempt,
            joints,
            rng,
            self.joint_limits,
            &mut q[NQ..],
        );
    }

    fn evaluate(&mut self, q: &[f64]) -> f64 {
        let tree = &self.robot.tree;
        joint_poses_unchecked(tree, self.ws, &q[NQ..]);
        let base = free_joint::pose(q);
        *self.base_rot = base.rot;
        let mut energy = 0.0;
        for (k, t) in self.targets.iter().enumerate() {
            let local = target_pose(tree, self.ws, t.link);
            let (e, part) = pose_error(
                &(base * local),
                &t.pose,
                t.mask.as_ref().unwrap_or(self.mask),
            );
            self.errors[k] = e;
            self.points[k] = local.trans;
            energy += part;
        }
        energy
    }

    fn normal_equations(&mut self, a: &mut [f64], g: &mut [f64]) {
        let (n, b) = (self.robot.n(), self.base_columns());
        let d = b + n;
        a[..d * d].fill(0.0);
        g[..d].fill(0.0);
        let rb = *self.base_rot;
        let mut column = [0.0; 6];
        for (k, t) in self.targets.iter().enumerate() {
            let mask = t.mask.as_ref().unwrap_or(self.mask);
            let (e, r) = (&self.errors[k], self.points[k]);
            point_jacobian_into(
                &self.robot.tree,
                self.ws,
                self.bodies[k],
                &r,
                None,
                self.jac,
            );
            // Column c of J_k in world axes: the base's [R_b, −R_b[r]ₓ; 0, R_b], then R_b·J_tree.
            let lin = rb * -skew(&r);
            let col = |c: usize, out: &mut [f64; 6]| {
                if c < b {
                    let (top, bottom) = if c < 3 {
                        (rb.column(c).into_owned(), Vec3::zeros())
                    } else {
                        (
                            lin.column(c - 3).into_owned(),
                            rb.column(c - 3).into_owned(),
                        )
                    };
                    *out = [top.x, top.y, top.z, bottom.x, bottom.y, bottom.z];
                } else {
                    let j = &*self.jac;
                    let v = rb * Vec3::new(j[(0, c - b)], j[(1, c - b)], j[(2, c - b)]);
                    let w = rb * Vec3::new(j[(3, c - b)], j[(4, c - b)], j[(5, c - b)]);
                    *out = [v.x, v.y, v.z, w.x, w.y, w.z];
                }
            };
            // The world-axes block of target k, column by column, into the scratch rows.
            let scratch = &mut self.ws.floating_scratch;
            scratch.resize(6 * d, 0.0);
            for c in 0..d {
                col(c, &mut column);
                scratch[6 * c..6 * c + 6].copy_from_slice(&column);
            }
            for r in 0..d {
                let jr = &scratch[6 * r..6 * r + 6];
                let mut s = 0.0;
                for i in 0..6 {
                    s += jr[i] * mask[i] * e[i];
                }
                g[r] += s;
                for c in 0..=r {
                    let jc = &scratch[6 * c..6 * c + 6];
                    let mut s = 0.0;
                    for i in 0..6 {
                        s += jr[i] * mask[i] * jc[i];
                    }
                    a[r * d + c] += s;
                }
            }
        }
    }

    fn retract(&self, q: &[f64], step: &[f64], trial: &mut [f64]) {
        let b = self.base_columns();
        if b == NV {
            free_joint::integrate(q, &step[..NV], 1.0, &mut trial[..NQ]);
        } else {
            trial[..NQ].copy_from_slice(&q[..NQ]);
        }
        for ((t, x), dx) in trial[NQ..].iter_mut().zip(&q[NQ..]).zip(&step[b..]) {
            *t = x + dx;
        }
        if self.joint_limits {
            crate::algorithms::inverse_kinematics::clamp_into(&self.robot.tree, &mut trial[NQ..]);
        }
    }
}

impl FloatingRobot {
    /// A configuration q (nq values, [`FloatingIkWorkspace::q`]) with every frame of
    /// `targets` at its pose in the world, from `q0` (the joints clamped into the limits
    /// when they are kept) or, without it, from the neutral base and the middle of the
    /// joint limits; `base` says whether the base may move. See the module documentation
    /// for the method. Allocates nothing once the workspace has seen as many targets.
    ///
    /// ```
    /// use robodyn::{models, FloatingRobot};
    /// use robodyn::floating::inverse_kinematics::*;
    /// use robodyn::algorithms::inverse_kinematics::IkOptions;
    /// let robot = FloatingRobot::new(models::puma560()).unwrap();
    /// let mut q = robot.neutral();
    /// q[..3].copy_from_slice(&[0.3, -0.2, 0.1]);
    /// q[7..].copy_from_slice(&[0.1, 0.7, -2.0, 0.3, 0.5, 0.2]);
    /// let tool = robot.frame_pose(&mut robot.workspace(), &q, None).unwrap();
    /// // The tool at that pose, the base held at the origin: the joints must do it all.
    /// let target = [IkTarget { link: None, pose: tool, mask: Some([1.0, 1.0, 1.0, 0.0, 0.0, 0.0]) }];
    /// let mut iws = FloatingIkWorkspace::new(&robot);
    /// let st = robot
    ///     .inverse_kinematics_into(&mut iws, &target, None, IkBase::Free, &IkOptions::default())
    ///     .unwrap();
    /// assert!(st.success);
    /// let reached = robot.frame_pose(&mut robot.workspace(), iws.q(), None).unwrap();
    /// assert!((reached.trans - tool.trans).norm() < 1e-9);
    /// ```
    pub fn inverse_kinematics_into(
        &self,
        iws: &mut FloatingIkWorkspace,
        targets: &[IkTarget],
        q0: Option<&[f64]>,
        base: IkBase,
        opts: &IkOptions,
    ) -> Result<IkStatus> {
        crate::algorithms::check_workspace(&self.tree, &iws.ws)?;
        if iws.n != self.n() {
            return Err(Error::shape(
                "workspace",
                format!("a FloatingIkWorkspace for {} joints", self.n()),
                format!("one for {}", iws.n),
            ));
        }
        check_options(opts)?;
        if targets.is_empty() {
            return Err(Error::invalid("targets", "at least one target", "none"));
        }
        for (k, t) in targets.iter().enumerate() {
            self.tree.target_link(t.link)?;
            // The names are formatted only for an error.
            if check_target(&t.pose).is_err() {
                crate::model::builder::check_pose(&format!("targets[{k}]"), &t.pose)?;
            }
            if let Some(m) = &t.mask {
                if check_mask("mask", m).is_err() {
                    check_mask(&format!("targets[{k}].mask"), m)?;
                }
            }
        }
        match q0 {
            Some(q0) => {
                check_vector("q0", q0, self.nq())?;
                free_joint::check_unit("q0", super::ROOT_JOINT, q0)?;
                iws.base_start.copy_from_slice(&q0[..NQ]);
            }
            None => iws.base_start = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        }
        let m = targets.len();
        iws.errors.resize(m, [0.0; 6]);
        iws.points.resize(m, Vec3::zeros());
        // The bodies of the targets: at most a few, on the stack.
        let mut bodies = [None; 16];
        let mut heap = Vec::new();
        let bodies: &mut [Option<usize>] = if m <= bodies.len() {
            &mut bodies[..m]
        } else {
            heap.resize(m, None);
            &mut heap
        };
        for (b, t) in bodies.iter_mut().zip(targets) {
            *b = self.tree.links[self.tree.target_link(t.link)?].joint;
        }
        let FloatingIkWorkspace {
            ws,
            free,
            held,
            jac,
            errors,
            points,
            base_rot,
            base_start,
            last,
            ..
        } = iws;
        let mut problem = FramesAtTargets {
            robot: self,
            ws,
            jac,
            errors,
            points,
            base_rot,
            base_start,
            targets,
            bodies,
            mask: &opts.mask,
            base,
            joint_limits: opts.joint_limits,
        };
        *last = base;
        let lm = match base {
            IkBase::Free => free,
            IkBase::Fixed => held,
        };
        Ok(levenberg_marquardt(&mut problem, lm, q0, opts))
    }

    /// [`FloatingRobot::inverse_kinematics_into`] with link names and 4×4 targets.
    pub fn inverse_kinematics(
        &self,
        targets: &[(Option<&str>, crate::spatial::Mat4)],
        q0: Option<&[f64]>,
        base: IkBase,
        opts: &IkOptions,
    ) -> Result<IkResult> {
        let targets = targets
            .iter()
            .enumerate()
            .map(|(k, (link, t))| {
                Ok(IkTarget {
                    link: link.map(|l| self.tree.link_index("link", l)).transpose()?,
                    pose: Pose::from_homogeneous(&format!("targets[{k}]"), t)?,
                    mask: None,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let mut iws = FloatingIkWorkspace::new(self);
        let st = self.inverse_kinematics_into(&mut iws, &targets, q0, base, opts)?;
        Ok(IkResult {
            q: DVector::from_column_slice(iws.q()),
            success: st.success,
            iterations: st.iterations,
            restarts: st.restarts,
            residual: st.residual,
        })
    }

    /// [`FloatingRobot::inverse_kinematics_into`] for many target sets in parallel:
    /// `targets` holds rows of `per_row` targets (row k the k-th solve), `q0` one start
    /// (nq values) for all or one per row; row k uses the seed `opts.seed + k`, so it
    /// equals a single solve with that seed. Writes the configurations into `q_out` (rows
    /// of nq) and the statuses into `status`.
    #[allow(clippy::too_many_arguments)]
    pub fn inverse_kinematics_batch(
        &self,
        targets: &[IkTarget],
        per_row: usize,
        q0: Option<&[f64]>,
        base: IkBase,
        opts: &IkOptions,
        q_out: &mut [f64],
        status: &mut [IkStatus],
    ) -> Result<()> {
        crate::threads::check()?;
        check_options(opts)?;
        if per_row == 0 || !targets.len().is_multiple_of(per_row) {
            return Err(Error::shape(
                "targets",
                format!("rows of {per_row} targets (at least one)"),
                format!("{} targets", targets.len()),
            ));
        }
        let rows = targets.len() / per_row;
        let nq = self.nq();
        if let Some(q0) = q0 {
            // A start's quaternion is checked where the row is solved; its shape here.
            if q0.len() != nq {
                crate::batch::batch_rows("q0", q0, nq, Some(rows))?;
            }
        }
        solve_rows(
            rows,
            nq,
            q0,
            opts,
            q_out,
            status,
            || FloatingIkWorkspace::new(self),
            |iws, k, start, o_k| {
                let set = &targets[k * per_row..(k + 1) * per_row];
                let st = self.inverse_kinematics_into(iws, set, start, base, o_k)?;
                Ok((st, iws.q()))
            },
        )
    }
}
