//! The scratch space that algorithms fill: Pinocchio's `Data`, RigidBodyDynamics.jl's
//! `MechanismState` plus results.

use crate::model::Robot;
use crate::spatial::{ArticulatedInertia, Force, Inertia, Mat3, Motion, Pose, Vec3};
use nalgebra::{DMatrix, DVector};

/// Buffers for every algorithm, sized for one robot. Build it once with
/// [`Workspace::new`] and pass it to the in-place algorithms; they allocate nothing, except
/// that the first CRBA and the first Cholesky forward dynamics give the two n×n matrices
/// their size (so that building a workspace costs O(n) memory, not O(n²)).
#[derive(Debug, Clone)]
pub struct Workspace {
    pub(crate) n: usize,
    /// ⁱ⁻¹Mᵢ: joint frame i in its parent's joint frame, filled by the body-frame
    /// recursions (RNEA, CRBA, ABA, the regressor); the base-frame passes compose each local
    /// pose in registers and do not keep it.
    pub(crate) li_m_i: Vec<Pose>,
    /// sin qᵢ and cos qᵢ, computed together for all joints before the forward pass.
    pub(crate) sin_q: Vec<f64>,
    pub(crate) cos_q: Vec<f64>,
    /// ⁰Mᵢ: joint frame i in the base frame.
    pub(crate) o_m_i: Vec<Pose>,
    /// Spatial velocity, acceleration and force of each body, in its joint frame.
    pub(crate) v: Vec<Motion>,
    pub(crate) a: Vec<Motion>,
    pub(crate) f: Vec<Force>,
    /// Composite rigid-body inertias (CRBA).
    pub(crate) ic: Vec<Inertia>,
    /// Articulated-body quantities (ABA).
    pub(crate) ia: Vec<ArticulatedInertia>,
    pub(crate) pa: Vec<Force>,
    pub(crate) u: Vec<Force>,
    pub(crate) d_inv: Vec<f64>,
    pub(crate) uu: Vec<f64>,
    pub(crate) c: Vec<Motion>,
    /// Mass and first moment of mass (Σ m·c, base frame) of each joint's subtree.
    pub(crate) subtree_mass: Vec<f64>,
    pub(crate) subtree_moment: Vec<Vec3>,
    /// Each subtree's rotational inertia about the base origin (base axes), and the rates
    /// of its first moment and of that inertia (the centroidal algorithms).
    pub(crate) subtree_inertia: Vec<Mat3>,
    pub(crate) subtree_moment_rate: Vec<Vec3>,
    pub(crate) subtree_inertia_rate: Vec<Mat3>,
    /// The centre-of-mass Jacobian (3×n), the centroidal momentum matrix A_g and its rate
    /// Ȧ_g (6×n); sized by their first use.
    pub com_jacobian: DMatrix<f64>,
    pub centroidal: DMatrix<f64>,
    pub centroidal_dot: DMatrix<f64>,
    /// ⁰Sᵢ: each joint's motion subspace in the base frame (regressor).
    pub(crate) s_world: Vec<Motion>,
    /// ⁰Mₗ for every link frame.
    pub(crate) o_m_l: Vec<Pose>,
    /// Joint torques (RNEA output).
    pub tau: DVector<f64>,
    /// Joint accelerations (ABA output).
    pub qdd: DVector<f64>,
    /// Joint-space inertia matrix H(q) (CRBA output), full and symmetric; n×n from the
    /// first CRBA on (empty before, so that a workspace of a large tree costs O(n)).
    pub mass_matrix: DMatrix<f64>,
    /// 6×n geometric Jacobian (rows [v; ω]).
    pub jacobian: DMatrix<f64>,
    pub(crate) tmp_n: [DVector<f64>; 3],
    /// Angular velocity and joint-origin velocity (ω, ȯ) of each body, and their rates
    /// (α, ö), in the base frame (J̇ and the tool acceleration).
    pub(crate) o_vel: Vec<Motion>,
    pub(crate) o_acc: Vec<Motion>,
    /// 6×n time derivative of the geometric Jacobian.
    pub jacobian_dot: DMatrix<f64>,
    /// n×6 scratch: H⁻¹Jᵀ (operational-space dynamics).
    pub(crate) jt_scratch: DMatrix<f64>,
    /// Cholesky factor of H (forward dynamics by Cholesky); n×n from its first use.
    pub(crate) factor: DMatrix<f64>,
    /// Scratch and results of the derivative algorithms (sized on first use).
    pub derivatives: crate::algorithms::rnea_derivatives::Derivatives,
    /// n + 6 zeros (the velocity of a floating robot at rest), and its mass matrix and bias
    /// forces for forward dynamics (sized on first use).
    pub(crate) zeros_nv: Vec<f64>,
    pub(crate) floating_h: DMatrix<f64>,
    pub(crate) floating_b: DVector<f64>,
    /// Scratch of the floating robot's energy and centroidal momentum (H or A_g).
    pub(crate) floating_scratch: Vec<f64>,
    /// The partial derivatives of a floating step (3 nv²).
    pub(crate) floating_partials: Vec<f64>,
    /// A floating state converted from other coordinates (nq + 2nv).
    pub(crate) floating_state: Vec<f64>,
    /// The per-coordinate axes, rates and composites of a floating robot's C(q, v).
    pub(crate) floating_coriolis: CoriolisScratch,
    /// The full model's scratch of a robot with mimic joints.
    pub(crate) coupled: Option<Box<crate::model::mimic::CoupledWorkspace>>,
}

impl Workspace {
    pub fn new(robot: &Robot) -> Self {
        let n = robot.n();
        let l = robot.links.len();
        Workspace {
            n,
            li_m_i: vec![Pose::IDENTITY; n],
            sin_q: vec![0.0; n],
            cos_q: vec![1.0; n],
            o_m_i: vec![Pose::IDENTITY; n],
            v: vec![Motion::ZERO; n],
            a: vec![Motion::ZERO; n],
            f: vec![Force::ZERO; n],
            ic: vec![Inertia::ZERO; n],
            ia: vec![ArticulatedInertia::default(); n],
            pa: vec![Force::ZERO; n],
            u: vec![Force::ZERO; n],
            d_inv: vec![0.0; n],
            uu: vec![0.0; n],
            c: vec![Motion::ZERO; n],
            subtree_mass: vec![0.0; n],
            subtree_moment: vec![Vec3::zeros(); n],
            subtree_inertia: vec![Mat3::zeros(); n],
            subtree_moment_rate: vec![Vec3::zeros(); n],
            subtree_inertia_rate: vec![Mat3::zeros(); n],
            com_jacobian: DMatrix::zeros(0, 0),
            centroidal: DMatrix::zeros(0, 0),
            centroidal_dot: DMatrix::zeros(0, 0),
            s_world: vec![Motion::ZERO; n],
            o_m_l: vec![Pose::IDENTITY; l],
            tau: DVector::zeros(n),
            qdd: DVector::zeros(n),
            mass_matrix: DMatrix::zeros(0, 0),
            jacobian: DMatrix::zeros(6, n),
            tmp_n: [DVector::zeros(n), DVector::zeros(n), DVector::zeros(n)],
            o_vel: vec![Motion::ZERO; n],
            o_acc: vec![Motion::ZERO; n],
            jacobian_dot: DMatrix::zeros(6, n),
            jt_scratch: DMatrix::zeros(n, 6),
            factor: DMatrix::zeros(0, 0),
            derivatives: Default::default(),
            zeros_nv: vec![0.0; n + 6],
            floating_h: DMatrix::zeros(0, 0),
            floating_b: DVector::zeros(0),
            floating_scratch: Vec::new(),
            floating_partials: Vec::new(),
            floating_state: Vec::new(),
            floating_coriolis: CoriolisScratch::default(),
            coupled: robot
                .coupled()
                .map(|c| Box::new(crate::model::mimic::CoupledWorkspace::new(&c.full))),
        }
    }

    /// Gives `mass_matrix` its n×n shape at the first CRBA (later calls allocate nothing).
    pub(crate) fn size_mass_matrix(&mut self) {
        if self.mass_matrix.shape() != (self.n, self.n) {
            self.mass_matrix = DMatrix::zeros(self.n, self.n);
        }
    }

    /// Whether this workspace was built for `robot`'s size.
    pub(crate) fn fits(&self, robot: &Robot) -> bool {
        self.n == robot.n() && self.o_m_l.len() == robot.links.len()
    }
}

/// The scratch of a floating robot's Coriolis matrix, per velocity coordinate (sized on
/// first use): its world axis Sᵢ and rate Ṡᵢ, the bodies' velocities, and the subtree sums
/// of the inertias and of the Bₖ matrices.
#[derive(Debug, Clone, Default)]
pub(crate) struct CoriolisScratch {
    pub s: Vec<nalgebra::Vector6<f64>>,
    pub sdot: Vec<nalgebra::Vector6<f64>>,
    pub vel: Vec<Motion>,
    pub ic: Vec<nalgebra::Matrix6<f64>>,
    pub bc: Vec<nalgebra::Matrix6<f64>>,
}
