//! Analytical derivatives of the constrained dynamics (Carpentier & Mansard, "Analytical
//! Derivatives of Rigid Body Dynamics Algorithms", RSS 2018, and Pinocchio's
//! `computeConstraintDynamicsDerivatives`): ∂q̈/∂x and ∂f/∂x for x = q (the tangent), v, τ.
//!
//! Differentiating H q̈ + b = τ + J_cᵀ f and J_c q̈ + γ = −k_p e − k_d J_c v at the solution
//! (q̈, f) gives the same saddle-point system for (∂q̈, ∂f), column by column:
//!
//!   H ∂q̈ − J_cᵀ ∂f = ∂τ − ∂ID_f,          ID_f(q, v) = RNEA(q, v, q̈) − J_cᵀ(q) f,
//!   J_c ∂q̈ = −∂α − k_p ∂e − k_d ∂(J_c v),  α(q, v) = J_c(q) q̈ + γ(q, v),
//!
//! with q̈ and f held: ∂ID_f is the RNEA derivative (the floating base's too) less the
//! derivative of the contacts' generalized forces, and ∂α that of the contacts' classical
//! accelerations. Both come from the RNEA-derivative pass at (q, v, q̈): the bodies' twists
//! V and accelerations A in the base frame and their derivatives (module docs of
//! [`crate::algorithms::rnea_derivatives`]), for every coordinate c supporting the
//! contact's body
//!
//!   ∂V = S_c × V + δv_c,  ∂A = S_c × A + δa_c − V × δv_c,  ∂p = ω_c × p + u_c   (q_c),
//!   ∂V = S_c,  ∂A = 2δv_c − V × S_c                                              (v_c),
//!
//! (the free joint's six axes with δv = 0, δa = (−⁰g) × S, and for their velocities
//! ∂A = S × V + V₀ × S), and the point's classical acceleration α = A_lin + A_ang × p + ω × v_p.
//! A contact force f (and torque m), fixed in the world, acts on the coordinates as the
//! wrench E = (m + p × f, f) about the base origin: ∂(Sₗᵀ E)/∂q_c = (S_c × Sₗ)ᵀ E + SₗᵀD_c
//! when c turns axis l (c an ancestor of l, or any of the free joint's axes), else SₗᵀD_c,
//! D_c = (∂p × f, 0). The system is then solved with the forward solution's
//! factorisation (H = LᵀL, Λ⁻¹ + μ1), as its right-hand sides.

use super::{ConstrainedDynamics, Contact, ContactSolve, Multibody};
use crate::error::{check_output, Error, Result};
use crate::spatial::{skew, Force, Mat3, Motion, Pose, Vec3};
use crate::workspace::Workspace;
use nalgebra::DMatrix;

/// The derivatives of constrained forward dynamics: nv × nv for q̈ and m × nv for the
/// forces (row-major), columns δq (tangent), δv, δτ.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstrainedDerivatives {
    pub dqdd_dq: DMatrix<f64>,
    pub dqdd_dv: DMatrix<f64>,
    pub dqdd_dtau: DMatrix<f64>,
    pub df_dq: DMatrix<f64>,
    pub df_dv: DMatrix<f64>,
    pub df_dtau: DMatrix<f64>,
}

/// A coordinate supporting a body: its velocity index and, for a joint of the tree, its
/// index there (None: one of the free joint's six axes, whose index it is).
#[derive(Debug, Clone, Copy)]
struct Coordinate {
    index: usize,
    joint: Option<usize>,
}

impl Coordinate {
    /// Whether moving this coordinate turns the axis of `other`.
    fn turns(&self, other: &Coordinate) -> bool {
        match (self.joint, other.joint) {
            (None, _) => true,
            (Some(a), Some(b)) => a < b,
            (Some(_), None) => false,
        }
    }
}

/// What the RNEA-derivative pass left, read for one body.
struct Pass<'a> {
    ws: &'a Workspace,
    /// The root's twist (floating) and the world's acceleration −⁰g as a motion.
    v0: Option<Motion>,
    world: Motion,
    a0: Motion,
}

impl Pass<'_> {
    fn axis(&self, c: &Coordinate) -> Motion {
        match c.joint {
            Some(j) => self.ws.derivatives.s[j],
            None => crate::floating::crba::unit_twist(c.index),
        }
    }
    /// The body's twist and acceleration (base frame, about its origin).
    fn motion(&self, body: Option<usize>) -> (Motion, Motion) {
        match body {
            Some(i) => (self.ws.derivatives.v[i], self.ws.derivatives.a[i]),
            None => (self.v0.unwrap_or(Motion::ZERO), self.a0),
        }
    }
    /// (∂V, ∂A, ∂p) along coordinate c's position.
    fn by_position(
        &self,
        c: &Coordinate,
        v: &Motion,
        a: &Motion,
        p: &Vec3,
    ) -> (Motion, Motion, Vec3) {
        let s = self.axis(c);
        let dp = s.ang.cross(p) + s.lin;
        match c.joint {
            Some(j) => {
                let d = &self.ws.derivatives;
                let (dv, da) = (d.dv[j], d.da[j]);
                (
                    s.cross_motion(v) + dv,
                    s.cross_motion(a) + da - v.cross_motion(&dv),
                    dp,
                )
            }
            None => (
                s.cross_motion(v),
                s.cross_motion(a) + self.world.cross_motion(&s),
                dp,
            ),
        }
    }
    /// (∂V, ∂A) along coordinate c's velocity.
    fn by_velocity(&self, c: &Coordinate, v: &Motion) -> (Motion, Motion) {
        let s = self.axis(c);
        match c.joint {
            Some(j) => {
                let dv = self.ws.derivatives.dv[j];
                (s, dv + dv - v.cross_motion(&s))
            }
            None => {
                let v0 = self.v0.unwrap_or(Motion::ZERO);
                (s, s.cross_motion(v) + v0.cross_motion(&s))
            }
        }
    }
}

/// The coordinates supporting `body` (the tree joints, then the free joint's axes).
fn supporting<R: Multibody>(robot: &R, body: Option<usize>, out: &mut Vec<Coordinate>) {
    let offset = robot.nv() - robot.tree().n();
    out.clear();
    out.extend(robot.tree().supporting_joints(body).map(|j| Coordinate {
        index: offset + j,
        joint: Some(j),
    }));
    out.extend((0..offset).map(|k| Coordinate {
        index: k,
        joint: None,
    }));
}

/// J_l(φ)⁻¹ of SO(3): d log(exp([ε]) X) = J_l⁻¹(log X) ε.
fn left_jacobian_inverse(phi: &Vec3) -> Mat3 {
    let theta = phi.norm();
    let c = if theta < 1e-4 {
        1.0 / 12.0 + theta * theta / 720.0
    } else {
        let (s, co) = theta.sin_cos();
        1.0 / (theta * theta) - (1.0 + co) / (2.0 * theta * s)
    };
    let x = skew(phi);
    Mat3::identity() - 0.5 * x + c * x * x
}

/// Reusable buffers of [`ConstrainedDynamics::derivatives_into`].
#[derive(Debug, Clone, Default)]
pub(super) struct DerivativeScratch {
    qdd: Vec<f64>,
    forces: Vec<f64>,
    dq: Vec<f64>,
    dv: Vec<f64>,
    rq: Vec<f64>,
    rv: Vec<f64>,
    jtf: Vec<f64>,
    r1: Vec<f64>,
    r2: Vec<f64>,
    turns: Vec<Option<Mat3>>,
    coords: Vec<Coordinate>,
}

/// `buffer` holding `len` zeros.
fn zeroed(buffer: &mut Vec<f64>, len: usize) -> &mut [f64] {
    buffer.clear();
    buffer.resize(len, 0.0);
    buffer
}

/// `buffer` holding `len` values, to be overwritten.
fn sized(buffer: &mut Vec<f64>, len: usize) -> &mut [f64] {
    buffer.resize(len, 0.0);
    &mut buffer[..len]
}

impl ConstrainedDynamics {
    /// Constrained forward dynamics at (q, v, τ) (as [`ConstrainedDynamics::forward`]) and
    /// its derivatives (module docs). Robots with enforced mimic joints are refused. Where
    /// Λ⁻¹ + μ1 is singular the forward solution is a least-norm one and these are the
    /// derivatives of the system solved with the same pseudo-inverse. See
    /// [`Self::derivatives_into`] for the form that writes into the caller's buffer.
    #[allow(clippy::too_many_arguments)]
    pub fn derivatives<R: Multibody>(
        &mut self,
        robot: &R,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        contacts: &[Contact],
        baumgarte: (f64, f64),
        damping: f64,
    ) -> Result<(ContactSolve, ConstrainedDerivatives)> {
        let (nv, m) = (robot.nv(), super::rows_of(robot.tree(), contacts)?);
        let mut out = vec![0.0; 3 * nv * nv + 3 * m * nv];
        self.derivatives_into(robot, ws, q, v, tau, contacts, baumgarte, damping, &mut out)?;
        let block = |k: usize, rows: usize| {
            let at = if k < 3 {
                k * nv * nv
            } else {
                3 * nv * nv + (k - 3) * m * nv
            };
            DMatrix::from_row_slice(rows, nv, &out[at..at + rows * nv])
        };
        let solved = ContactSolve {
            qdd: self.derivative_scratch.qdd.clone(),
            forces: self.derivative_scratch.forces.clone(),
        };
        Ok((
            solved,
            ConstrainedDerivatives {
                dqdd_dq: block(0, nv),
                dqdd_dv: block(1, nv),
                dqdd_dtau: block(2, nv),
                df_dq: block(3, m),
                df_dv: block(4, m),
                df_dtau: block(5, m),
            },
        ))
    }

    /// [`Self::derivatives`] into `out` (3·nv² + 3·m·nv values): ∂q̈/∂q, ∂q̈/∂v, ∂q̈/∂τ
    /// (nv × nv each), then ∂f/∂q, ∂f/∂v, ∂f/∂τ (m × nv each), all row-major; allocating
    /// nothing once the solver has seen this robot and number of rows. The forward
    /// solution is left in the solver's buffers.
    #[allow(clippy::too_many_arguments)]
    pub fn derivatives_into<R: Multibody>(
        &mut self,
        robot: &R,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        contacts: &[Contact],
        baumgarte: (f64, f64),
        damping: f64,
        out: &mut [f64],
    ) -> Result<()> {
        if robot.tree().coupled().is_some() {
            return Err(Error::invalid(
                "robot",
                "a robot without enforced mimic joints",
                "mimic joints",
            ));
        }
        let (nv, m) = (robot.nv(), super::rows_of(robot.tree(), contacts)?);
        super::dynamics::check_len("out", out, 3 * nv * nv + 3 * m * nv)?;
        let mut scratch = std::mem::take(&mut self.derivative_scratch);
        let result = self.derivatives_with(
            robot,
            ws,
            (q, v, tau),
            (contacts, m),
            baumgarte,
            damping,
            &mut scratch,
            out,
        );
        self.derivative_scratch = scratch;
        result
    }

    #[allow(clippy::too_many_arguments)]
    fn derivatives_with<R: Multibody>(
        &mut self,
        robot: &R,
        ws: &mut Workspace,
        (q, v, tau): (&[f64], &[f64], &[f64]),
        (contacts, m): (&[Contact], usize),
        baumgarte: (f64, f64),
        damping: f64,
        scratch: &mut DerivativeScratch,
        out: &mut [f64],
    ) -> Result<()> {
        let nv = robot.nv();
        let DerivativeScratch {
            qdd,
            forces,
            dq,
            dv,
            rq,
            rv,
            jtf,
            r1,
            r2,
            turns,
            coords,
        } = scratch;
        let (qdd, forces) = (sized(qdd, nv), sized(forces, m));
        self.forward_into(
            robot, ws, q, v, tau, contacts, baumgarte, damping, qdd, forces,
        )?;
        let (qdd, forces) = (&*qdd, &*forces);
        // Each contact's Baumgarte target rotation X = R R*ᵀ, where it has a target.
        turns.clear();
        for c in contacts {
            let target = match (c.other, c.other_placement) {
                (Some(o), p) => Some(robot.link_pose(ws, q, o)? * p.unwrap_or(Pose::IDENTITY)),
                (None, p) => p,
            };
            let pose = robot.link_pose(ws, q, c.link)? * c.placement;
            turns.push(target.map(|t| pose.rot * t.rot.transpose()));
        }
        // ∂RNEA/∂q and ∂RNEA/∂v at (q, v, q̈), row-major; the pass stays in ws.derivatives.
        let (dq, dv) = (sized(dq, nv * nv), sized(dv, nv * nv));
        robot.rnea_derivatives_into(ws, q, v, qdd, dq, dv)?;
        let base = robot.base_pose(q);
        let rot = base.rot;
        let g = rot.transpose() * robot.tree().gravity();
        let world = Motion::new(Vec3::zeros(), -g);
        let v0 = robot.base_twist(v);
        let a0 = match v0 {
            Some(_) => crate::floating::free_joint::motion(&qdd[..6]) + world,
            None => world,
        };
        let pass = Pass { ws, v0, world, a0 };
        let (kp, kd) = baumgarte;
        // ∂α/∂q + k_p ∂e/∂q + k_d ∂(J v)/∂q and ∂α/∂v (m × nv), and ∂(J_cᵀ f)/∂q (nv × nv).
        let (rq, rv) = (zeroed(rq, m * nv), zeroed(rv, m * nv));
        let jtf = zeroed(jtf, nv * nv);
        let tree = robot.tree();
        let mut row = 0;
        for (c, &x_rot) in contacts.iter().zip(turns.iter()) {
            let rows = c.kind.rows();
            let frames = [
                Some((c.link, c.placement, 1.0)),
                c.other
                    .map(|o| (o, c.other_placement.unwrap_or(Pose::IDENTITY), -1.0)),
            ];
            let jl_inv = x_rot.map(|x| {
                left_jacobian_inverse(&crate::algorithms::inverse_kinematics::rotation_log(&x))
            });
            let f_world = Vec3::new(forces[row], forces[row + 1], forces[row + 2]);
            let m_world = if rows == 6 {
                Vec3::new(forces[row + 3], forces[row + 4], forces[row + 5])
            } else {
                Vec3::zeros()
            };
            for (link, placement, sign) in frames.into_iter().flatten() {
                let l = &tree.links()[link];
                let body = l.joint;
                let local = l.placement * placement;
                let p = match body {
                    Some(i) => (pass.ws.o_m_i[i] * local).trans,
                    None => local.trans,
                };
                let (vb, ab) = pass.motion(body);
                let w = vb.ang;
                let vp = vb.lin + w.cross(&p);
                supporting(robot, body, coords);
                let put = |buf: &mut [f64], r: usize, col: usize, x: &Vec3| {
                    let x = rot * x;
                    for k in 0..3 {
                        buf[(row + r + k) * nv + col] += sign * x[k];
                    }
                };
                for cq in coords.iter() {
                    let (dvb, dab, dp) = pass.by_position(cq, &vb, &ab, &p);
                    let dvp = dvb.lin + dvb.ang.cross(&p) + w.cross(&dp);
                    let dalpha = dab.lin
                        + dab.ang.cross(&p)
                        + ab.ang.cross(&dp)
                        + dvb.ang.cross(&vp)
                        + w.cross(&dvp);
                    let s = pass.axis(cq);
                    let mut lin = dalpha + kd * dvp;
                    let mut ang = dab.ang + kd * dvb.ang;
                    if kp != 0.0 && x_rot.is_some() {
                        lin += kp * dp;
                        // d log(R R*ᵀ) = J_l⁻¹(e)(δθ − X δθ*): the frame's turn, the target's turned.
                        let turn = match (sign > 0.0, x_rot) {
                            (true, _) => s.ang,
                            (false, Some(x)) => rot.transpose() * (x * (rot * s.ang)),
                            (false, None) => Vec3::zeros(),
                        };
                        let jl = jl_inv.expect("a target");
                        ang += kp * (rot.transpose() * (jl * (rot * turn)));
                    }
                    put(rq, 0, cq.index, &lin);
                    if rows == 6 {
                        put(rq, 3, cq.index, &ang);
                    }
                    let (dvb, dab) = pass.by_velocity(cq, &vb);
                    let dvp = dvb.lin + dvb.ang.cross(&p);
                    let dalpha = dab.lin + dab.ang.cross(&p) + dvb.ang.cross(&vp) + w.cross(&dvp);
                    put(rv, 0, cq.index, &dalpha);
                    if rows == 6 {
                        put(rv, 3, cq.index, &dab.ang);
                    }
                }
                // The force's generalized forces, differentiated.
                let (fb, mb) = (
                    rot.transpose() * f_world * sign,
                    rot.transpose() * m_world * sign,
                );
                let e = Force::new(mb + p.cross(&fb), fb);
                for cj in coords.iter() {
                    let sj = pass.axis(cj);
                    let dpj = sj.ang.cross(&p) + sj.lin;
                    let d = Force::new(dpj.cross(&fb), Vec3::zeros());
                    for cl in coords.iter() {
                        let sl = pass.axis(cl);
                        let mut x = sl.dot(&d);
                        if cj.turns(cl) {
                            x += sj.cross_motion(&sl).dot(&e);
                        }
                        jtf[cl.index * nv + cj.index] += x;
                    }
                }
            }
            row += rows;
        }
        // Right-hand sides, the columns δq, δv, δτ side by side (k = 3nv): r₁ = −(∂RNEA −
        // ∂(Jᵀf)), −∂RNEA/∂v, 1 (nv rows of k); r₂ = −∂α…, −∂α/∂v − k_d J, 0 (m rows of k).
        let k = 3 * nv;
        let (r1, r2) = (sized(r1, nv * k), sized(r2, m * k));
        let jc = self.jacobian_rows();
        for i in 0..nv {
            let row = &mut r1[i * k..(i + 1) * k];
            for c in 0..nv {
                row[c] = -(dq[i * nv + c] - jtf[i * nv + c]);
                row[nv + c] = -dv[i * nv + c];
            }
            row[2 * nv..].fill(0.0);
            row[2 * nv + i] = 1.0;
        }

        for (r, row) in r2.chunks_exact_mut(k).enumerate() {
            for c in 0..nv {
                row[c] = -rq[r * nv + c];
                row[nv + c] = -rv[r * nv + c] - kd * jc[r * nv + c];
            }
            row[2 * nv..].fill(0.0);
        }
        self.solve_many(robot, r1, r2, k, damping);
        let (dqdd, df) = out.split_at_mut(3 * nv * nv);
        for (b, block) in dqdd.chunks_exact_mut(nv * nv).enumerate() {
            for (i, row) in block.chunks_exact_mut(nv).enumerate() {
                row.copy_from_slice(&r1[i * k + b * nv..i * k + (b + 1) * nv]);
            }
        }
        for (b, block) in df.chunks_exact_mut(m * nv).enumerate() {
            for (r, row) in block.chunks_exact_mut(nv).enumerate() {
                row.copy_from_slice(&r2[r * k + b * nv..r * k + (b + 1) * nv]);
            }
        }
        check_output(
            "constrained_dynamics_derivatives",
            out,
            &[("q", q), ("v", v), ("tau", tau)],
        )
    }
}
