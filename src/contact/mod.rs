//! Contacts and loop closures: bilateral constraints on the motion of frames of a robot,
//! fixed-base ([`Robot`]) or floating ([`FloatingRobot`]).
//!
//! A point contact holds a point of a link still (3 rows), a frame contact (a weld) a whole
//! frame (6 rows); with `other` set the point or frame is held to a frame of another link
//! (a loop closure). Each contact's rows are in world axes at the contact point, linear
//! before angular (Pinocchio's `LOCAL_WORLD_ALIGNED`):
//!
//!   J_c(q) v = the contact's velocity (relative to `other`),
//!   J_c q̈ + γ(q, v) = its acceleration, γ = J̇_c v the classical acceleration at q̈ = 0.
//!
//! Forces f are what the environment (or the other link) exerts on the robot, in the same
//! rows: H q̈ + b = τ + J_cᵀ f. The algorithms solve the constrained equations of motion by
//! the operational-space (Schur-complement) form of the KKT system (Featherstone 2008,
//! §8.3; Carpentier & Mansard 2018): with H = LLᵀ, Y = L⁻¹J_cᵀ and the contact-space
//! inverse inertia Λ⁻¹ = J_c H⁻¹ J_cᵀ = YᵀY (m × m), never the (nv + m)² KKT matrix.

mod derivatives;
mod dynamics;
mod kinematics;
pub mod simulate;

pub use derivatives::ConstrainedDerivatives;
pub use dynamics::{
    constrained_dynamics_batch, constrained_dynamics_derivatives_batch, impulse_dynamics_batch,
    ConstrainedDynamics, ContactSolve,
};

use crate::error::{Error, Result};
use crate::floating::FloatingRobot;
use crate::model::Robot;
use crate::spatial::{Pose, Vec3};
use crate::workspace::Workspace;

/// What a contact holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactKind {
    /// A point held still: 3 rows (linear).
    Point,
    /// A frame held still (a weld): 6 rows, linear then angular.
    Frame,
}

impl ContactKind {
    pub fn parse(argument: &str, s: &str) -> Result<Self> {
        match s {
            "point" | "3d" => Ok(ContactKind::Point),
            "frame" | "6d" | "weld" => Ok(ContactKind::Frame),
            other => Err(Error::invalid(
                argument,
                "\"point\" or \"frame\"",
                format!("{other:?}"),
            )),
        }
    }
    /// Its number of constraint rows.
    pub fn rows(&self) -> usize {
        match self {
            ContactKind::Point => 3,
            ContactKind::Frame => 6,
        }
    }
}

/// A contact or loop closure: the frame `placement` of link `link`, held to the world
/// (`other` None: to its pose `other_placement` in the world, or to wherever it is when
/// that is None, for the Baumgarte error) or to the frame `other_placement` of link `other`.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    pub link: usize,
    pub kind: ContactKind,
    pub placement: Pose,
    pub other: Option<usize>,
    pub other_placement: Option<Pose>,
}

impl Contact {
    /// A point or frame contact of `link` at `placement` (its frame in the link frame).
    pub fn new(link: usize, kind: ContactKind, placement: Pose) -> Self {
        Contact {
            link,
            kind,
            placement,
            other: None,
            other_placement: None,
        }
    }
}

/// The robots contacts act on: the fixed-base and the floating ones, seen through the
/// quantities the contact algorithms need.
pub trait Multibody {
    /// Configuration and velocity coordinates.
    fn nq(&self) -> usize;
    fn nv(&self) -> usize;
    /// The tree of joints (links are named and indexed as its links).
    fn tree(&self) -> &Robot;
    /// That `ws` fits and the state's arguments have their sizes and are finite.
    fn check(&self, ws: &Workspace, q: &[f64], rest: &[(&str, &[f64])]) -> Result<()>;
    /// H(q), nv × nv (row-major), into `out`.
    fn mass_matrix_into(&self, ws: &mut Workspace, q: &[f64], out: &mut [f64]) -> Result<()>;
    /// τ = RNEA(q, v, a) with `gravity` in place of the robot's, without checks.
    fn rnea_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        gravity: &Vec3,
        out: &mut [f64],
    );
    /// The world pose of the base frame of the tree (the floating body, or the fixed base).
    fn base_pose(&self, q: &[f64]) -> Pose;
    /// The joint coordinates of the tree within q and v.
    fn joint_part<'a>(&self, q: &'a [f64]) -> &'a [f64];
    fn joint_velocity<'a>(&self, v: &'a [f64]) -> &'a [f64];
    /// For each velocity coordinate, the coordinate whose body carries it (`usize::MAX` for
    /// none): the sparsity of H, for its tree factorisation.
    fn velocity_parents_into(&self, out: &mut Vec<usize>) {
        let tree = self.tree();
        let offset = self.nv() - tree.n();
        out.clear();
        out.extend((0..offset).map(|k| k.checked_sub(1).unwrap_or(usize::MAX)));
        out.extend(tree.joints().iter().map(|j| match j.parent {
            Some(p) => offset + p,
            None => offset.checked_sub(1).unwrap_or(usize::MAX),
        }));
    }
    /// q ⊕ v·dt into `out` (nq values): the free joint's exponential map and q + q̇·dt.
    fn integrate_into(&self, q: &[f64], v: &[f64], dt: f64, out: &mut [f64]) -> Result<()>;
    /// The unconstrained forward dynamics (ABA) into `out`.
    fn free_acceleration_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        out: &mut [f64],
    ) -> Result<()>;
    /// The floating base's twist in its frame (None for a fixed base).
    fn base_twist(&self, v: &[f64]) -> Option<crate::spatial::Motion>;
    /// The world pose of link `link` (checked state).
    fn link_pose(&self, ws: &mut Workspace, q: &[f64], link: usize) -> Result<Pose>;
    /// ∂τ/∂q (tangent) and ∂τ/∂v of the RNEA at (q, v, a), nv × nv row-major each, leaving
    /// the pass (twists, accelerations, axes in the tree's base frame) in `ws.derivatives`
    /// and the joint poses in `ws.o_m_i`.
    fn rnea_derivatives_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        dq: &mut [f64],
        dv: &mut [f64],
    ) -> Result<()>;
}

impl Multibody for Robot {
    fn nq(&self) -> usize {
        self.n()
    }
    fn nv(&self) -> usize {
        self.n()
    }
    fn tree(&self) -> &Robot {
        self
    }
    fn check(&self, ws: &Workspace, q: &[f64], rest: &[(&str, &[f64])]) -> Result<()> {
        crate::algorithms::check_workspace(self, ws)?;
        crate::error::check_vector("q", q, self.n())?;
        for (name, x) in rest {
            crate::error::check_vector(name, x, self.n())?;
        }
        Ok(())
    }
    fn mass_matrix_into(&self, ws: &mut Workspace, q: &[f64], out: &mut [f64]) -> Result<()> {
        let h = crate::algorithms::crba::crba(self, ws, q)?;
        out.copy_from_slice(h.as_slice());
        Ok(())
    }
    fn rnea_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        gravity: &Vec3,
        out: &mut [f64],
    ) {
        crate::algorithms::rnea::local_poses_unchecked(self, ws, q);
        crate::algorithms::rnea::rnea_passes(self, ws, v, a, gravity, None);
        out.copy_from_slice(ws.tau.as_slice());
    }
    fn base_pose(&self, _q: &[f64]) -> Pose {
        Pose::IDENTITY
    }
    fn joint_part<'a>(&self, q: &'a [f64]) -> &'a [f64] {
        q
    }
    fn joint_velocity<'a>(&self, v: &'a [f64]) -> &'a [f64] {
        v
    }
    fn base_twist(&self, _v: &[f64]) -> Option<crate::spatial::Motion> {
        None
    }
    fn integrate_into(&self, q: &[f64], v: &[f64], dt: f64, out: &mut [f64]) -> Result<()> {
        for ((o, x), dx) in out.iter_mut().zip(q).zip(v) {
            *o = x + dx * dt;
        }
        crate::error::check_output("integrate", out, &[("q", q), ("v", v)])
    }
    fn free_acceleration_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        out.copy_from_slice(crate::algorithms::aba::aba(self, ws, q, v, tau)?.as_slice());
        Ok(())
    }
    fn link_pose(&self, ws: &mut Workspace, q: &[f64], link: usize) -> Result<Pose> {
        crate::algorithms::forward_kinematics::frame_pose(self, ws, q, Some(link))
    }
    fn rnea_derivatives_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        dq: &mut [f64],
        dv: &mut [f64],
    ) -> Result<()> {
        let n = self.n();
        let (x, y) =
            crate::algorithms::rnea_derivatives::rnea_derivatives(self, ws, q, v, a, None, false)?;
        for r in 0..n {
            for c in 0..n {
                dq[r * n + c] = x[(r, c)];
                dv[r * n + c] = y[(r, c)];
            }
        }
        Ok(())
    }
}

impl Multibody for FloatingRobot {
    fn nq(&self) -> usize {
        FloatingRobot::nq(self)
    }
    fn nv(&self) -> usize {
        FloatingRobot::nv(self)
    }
    fn tree(&self) -> &Robot {
        self.fixed_base()
    }
    fn check(&self, ws: &Workspace, q: &[f64], rest: &[(&str, &[f64])]) -> Result<()> {
        self.check_state(ws, q, rest)
    }
    fn mass_matrix_into(&self, ws: &mut Workspace, q: &[f64], out: &mut [f64]) -> Result<()> {
        self.crba_into(ws, q, out)
    }
    fn rnea_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        gravity: &Vec3,
        out: &mut [f64],
    ) {
        self.rnea_unchecked(ws, q, v, a, gravity, out);
    }
    fn base_pose(&self, q: &[f64]) -> Pose {
        crate::floating::free_joint::pose(q)
    }
    fn joint_part<'a>(&self, q: &'a [f64]) -> &'a [f64] {
        &q[crate::floating::free_joint::NQ..]
    }
    fn joint_velocity<'a>(&self, v: &'a [f64]) -> &'a [f64] {
        &v[crate::floating::free_joint::NV..]
    }
    fn base_twist(&self, v: &[f64]) -> Option<crate::spatial::Motion> {
        Some(crate::floating::free_joint::motion(&v[..6]))
    }
    fn integrate_into(&self, q: &[f64], v: &[f64], dt: f64, out: &mut [f64]) -> Result<()> {
        FloatingRobot::integrate_into(self, q, v, dt, out)
    }
    fn free_acceleration_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        self.aba_into(ws, q, v, tau, out)
    }
    fn link_pose(&self, ws: &mut Workspace, q: &[f64], link: usize) -> Result<Pose> {
        self.frame_pose(ws, q, Some(link))
    }
    fn rnea_derivatives_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        dq: &mut [f64],
        dv: &mut [f64],
    ) -> Result<()> {
        FloatingRobot::rnea_derivatives_into(self, ws, q, v, a, dq, dv)
    }
}

/// The number of constraint rows of `contacts`, each checked against the robot (links
/// known, placements rigid transforms); errors name the contact.
pub fn rows_of(robot: &Robot, contacts: &[Contact]) -> Result<usize> {
    let links = robot.links().len();
    let rigid = |p: &Pose| {
        p.rot.iter().chain(p.trans.iter()).all(|x| x.is_finite())
            && (p.rot.transpose() * p.rot - crate::spatial::Mat3::identity()).amax() < 1e-9
            && p.rot.determinant() > 0.0
    };
    let mut m = 0;
    for (k, c) in contacts.iter().enumerate() {
        let fine = c.link < links
            && c.other.map_or(true, |o| o < links)
            && rigid(&c.placement)
            && c.other_placement.as_ref().map_or(true, rigid)
            && !(c.other == Some(c.link) && c.other_placement.map_or(true, |p| p == c.placement));
        if !fine {
            return Err(contact_error(robot, k, c));
        }
        m += c.kind.rows();
    }
    Ok(m)
}

/// What is wrong with contact k (the slow path of [`rows_of`]).
#[cold]
fn contact_error(robot: &Robot, k: usize, c: &Contact) -> Error {
    let links = robot.links().len();
    let name = format!("contacts[{k}]");
    for l in std::iter::once(c.link).chain(c.other) {
        if l >= links {
            return Error::invalid(&name, format!("a link index below {links}"), l);
        }
    }
    if let Err(e) = crate::model::builder::check_pose(&format!("{name} placement"), &c.placement) {
        return e;
    }
    if let Some(p) = &c.other_placement {
        if let Err(e) = crate::model::builder::check_pose(&format!("{name} other_placement"), p) {
            return e;
        }
    }
    Error::invalid(
        &name,
        "two different frames for a loop closure",
        "the same frame twice",
    )
}
