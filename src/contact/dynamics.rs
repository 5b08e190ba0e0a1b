//! Constrained forward dynamics, impulses and inverse dynamics with contacts, by the
//! operational-space form of the KKT system (see the module docs).
//!
//!   H q̈ + b = τ + J_cᵀ f,   J_c q̈ = −γ − k_p e − k_d J_c v   (Baumgarte 1972)
//!
//! With H = LLᵀ, q̈₀ = H⁻¹(τ − b) (the unconstrained acceleration), Y = L⁻¹J_cᵀ and
//! Λ⁻¹ = YᵀY: (Λ⁻¹ + μ1) f = −γ − k_p e − k_d J_c v − J_c q̈₀ and q̈ = q̈₀ + H⁻¹J_cᵀ f.
//! μ (`damping`) regularises a redundant or singular contact set (four feet and a loop,
//! an arm at a singularity); with μ = 0 a singular Λ⁻¹ gets the least-norm forces of its
//! pseudo-inverse (the contact-space directions the robot cannot move carry no force).

use super::kinematics::{
    carrying_coordinate, contact_drift_after_bias, contact_drift_into, contact_error_into,
    contact_jacobian_into, jacobian_supports,
};
use super::{rows_of, Contact, Multibody};
use crate::dense;
use crate::error::{check_finite, check_output, Error, Result};
use crate::workspace::Workspace;
use nalgebra::{DMatrix, DVector};

/// The solution of the constrained equations of motion: q̈ (nv) and the contact forces
/// (m, in contact order).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactSolve {
    pub qdd: Vec<f64>,
    pub forces: Vec<f64>,
}

impl ContactSolve {
    /// nv and m zeros for `robot` and `contacts`.
    fn zeros<R: Multibody>(robot: &R, contacts: &[Contact]) -> Result<Self> {
        Ok(ContactSolve {
            qdd: vec![0.0; robot.nv()],
            forces: vec![0.0; rows_of(robot.tree(), contacts)?],
        })
    }
}

/// Reusable scratch for the contact algorithms (sized at first use for one robot and one
/// number of constraint rows).
#[derive(Debug, Clone, Default)]
pub struct ConstrainedDynamics {
    h: DMatrix<f64>,
    jc: DMatrix<f64>,
    rows: Vec<f64>,
    gamma: DVector<f64>,
    err: DVector<f64>,
    b: DVector<f64>,
    y: Vec<f64>,
    g: Vec<f64>,
    work: Vec<f64>,
    parents: Vec<usize>,
    /// The columns [lo, hi) outside which each row of Y is zero.
    supports: Vec<(usize, usize)>,
    /// Each contact's first column, width and carrying coordinate.
    blocks: Vec<(usize, usize, usize)>,
    work_nv: Vec<f64>,
    pub(super) derivative_scratch: super::derivatives::DerivativeScratch,
}

/// Solves the symmetric positive semi-definite system (G + μ1) x = r (m × m,
/// column-major) in place of r: by Cholesky where it succeeds and is well conditioned, else
/// by the pseudo-inverse of its eigendecomposition (least-norm x, eigenvalues below
/// 10⁻¹²·max discarded). `work` is scratch.
fn solve_psd_in_place(g: &[f64], m: usize, mu: f64, r: &mut [f64], work: &mut Vec<f64>) {
    solve_psd_rows(g, m, mu, r, 1, work);
}

/// [`solve_psd_in_place`] for `k` right-hand sides at once (`r`: m rows of k, row-major),
/// with one factorisation.
fn solve_psd_rows(g: &[f64], m: usize, mu: f64, r: &mut [f64], k: usize, work: &mut Vec<f64>) {
    if m == 0 {
        return;
    }
    work.clear();
    work.extend_from_slice(&g[..m * m]);
    let mut scale = 0.0f64;
    for i in 0..m {
        work[i * m + i] += mu;
        scale = scale.max(work[i * m + i]);
    }
    if dense::cholesky_in_place(work, m) && dense::pivot_ratio(work, m, scale) > 1e-10 {
        if k == 1 {
            dense::solve_factored(work, m, r);
        } else {
            dense::solve_factored_rows(work, m, r, k);
        }
        return;
    }
    let mut a = DMatrix::from_column_slice(m, m, &g[..m * m]);
    for i in 0..m {
        a[(i, i)] += mu;
    }
    let eig = a.symmetric_eigen();
    let tol = 1e-12 * eig.eigenvalues.amax().max(f64::MIN_POSITIVE);
    for c in 0..k {
        let col = DVector::from_iterator(m, (0..m).map(|a| r[a * k + c]));
        let qt_r = eig.eigenvectors.transpose() * col;
        let scaled = DVector::from_iterator(
            m,
            qt_r.iter()
                .zip(eig.eigenvalues.iter())
                .map(|(x, l)| if *l > tol { x / l } else { 0.0 }),
        );
        for (a, x) in (&eig.eigenvectors * scaled).iter().enumerate() {
            r[a * k + c] = *x;
        }
    }
}

/// [`solve_psd_in_place`] on matrices.
fn solve_psd(g: &DMatrix<f64>, mu: f64, r: &DVector<f64>) -> DVector<f64> {
    let mut x = r.clone();
    solve_psd_in_place(
        g.as_slice(),
        g.nrows(),
        mu,
        x.as_mut_slice(),
        &mut Vec::new(),
    );
    x
}

impl ConstrainedDynamics {
    pub fn new() -> Self {
        Self::default()
    }

    /// H (`self.h`), J_c (`self.rows`, m × nv row-major) and the bias b.
    fn prepare<R: Multibody>(
        &mut self,
        robot: &R,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        contacts: &[Contact],
    ) -> Result<usize> {
        self.prepare_with(robot, ws, q, Some(v), contacts)
    }

    /// [`Self::prepare`], the bias b only when `v` is given.
    fn prepare_with<R: Multibody>(
        &mut self,
        robot: &R,
        ws: &mut Workspace,
        q: &[f64],
        v: Option<&[f64]>,
        contacts: &[Contact],
    ) -> Result<usize> {
        let (nv, m) = (robot.nv(), rows_of(robot.tree(), contacts)?);
        if self.h.shape() != (nv, nv) {
            self.h = DMatrix::zeros(nv, nv);
        }
        self.rows.resize(m * nv, 0.0);
        if self.gamma.len() != m {
            self.gamma = DVector::zeros(m);
            self.err = DVector::zeros(m);
        }
        self.err.fill(0.0);
        if self.b.len() != nv {
            self.b = DVector::zeros(nv);
        }
        robot.mass_matrix_into(ws, q, self.h.as_mut_slice())?;
        contact_jacobian_into(robot, ws, q, contacts, &mut self.rows);
        if let Some(v) = v {
            let zeros = std::mem::take(&mut ws.zeros_nv);
            robot.rnea_into(
                ws,
                q,
                v,
                &zeros[..nv],
                &robot.tree().gravity(),
                self.b.as_mut_slice(),
            );
            ws.zeros_nv = zeros;
        }
        Ok(m)
    }

    /// The tree factorisation H = LᵀL in `self.h`, Y = L⁻ᵀJᵀ (`self.y`, nv rows of m) and
    /// Λ⁻¹ = YᵀY (`self.g`), after [`Self::prepare`]. A contact's column of Y is zero
    /// outside the rows of its link's ancestors, and both products skip those zeros.
    fn schur<R: Multibody>(&mut self, robot: &R, contacts: &[Contact], m: usize) -> Result<()> {
        let nv = robot.nv();
        robot.velocity_parents_into(&mut self.parents);
        let parents = &self.parents;
        let l = self.h.as_mut_slice();
        let scale = (0..nv).map(|i| l[i * nv + i]).fold(0.0, f64::max);
        if !dense::ltl_in_place(l, nv, parents) || dense::ltl_pivot_ratio(l, nv, scale) < 1e-14 {
            return Err(singular_h());
        }
        self.y.resize(nv * m, 0.0);
        for (c, row) in self.rows.chunks_exact(nv).enumerate() {
            for (i, x) in row.iter().enumerate() {
                self.y[i * m + c] = *x;
            }
        }
        self.g.resize(m * m, 0.0);
        if contacts.iter().all(|c| c.other.is_none()) {
            // Each contact's columns live on one chain: solve and multiply block by block.
            self.blocks.clear();
            let mut c0 = 0;
            for c in contacts {
                let w = c.kind.rows();
                self.blocks
                    .push((c0, w, carrying_coordinate(robot, c.link)));
                c0 += w;
            }
            for &(c0, w, top) in &self.blocks {
                dense::ltl_solve_transposed_chain(l, nv, parents, &mut self.y, m, c0, w, top);
            }
            for (a, &c) in self.blocks.iter().enumerate() {
                for &d in &self.blocks[a..] {
                    dense::gram_chain_block(&self.y, m, parents, c, d, &mut self.g);
                }
            }
        } else {
            jacobian_supports(robot, contacts, parents, &mut self.supports);
            dense::ltl_solve_transposed_rows_in(l, nv, parents, &mut self.y, m, &self.supports);
            dense::gram_rows(&self.y, nv, m, &self.supports, &mut self.g);
        }
        Ok(())
    }

    /// Constrained forward dynamics: q̈ and the contact forces at (q, v) under τ, the
    /// contacts' accelerations held to −k_p e − k_d ė (`baumgarte` = (k_p, k_d) ≥ 0).
    /// See [`Self::forward_into`] for the form that writes into the caller's buffers.
    #[allow(clippy::too_many_arguments)]
    pub fn forward<R: Multibody>(
        &mut self,
        robot: &R,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        contacts: &[Contact],
        baumgarte: (f64, f64),
        damping: f64,
    ) -> Result<ContactSolve> {
        let mut out = ContactSolve::zeros(robot, contacts)?;
        self.forward_into(
            robot,
            ws,
            q,
            v,
            tau,
            contacts,
            baumgarte,
            damping,
            &mut out.qdd,
            &mut out.forces,
        )?;
        Ok(out)
    }

    /// [`Self::forward`] into `qdd` (nv values) and `forces` (the contacts' m rows),
    /// allocating nothing once the solver has seen this robot and number of rows.
    ///
    /// ```
    /// use robodyn::contact::{ConstrainedDynamics, Contact, ContactKind};
    /// use robodyn::{FloatingRobot, Pose};
    /// // a Puma 560 on a free base, its last link held at a point
    /// let robot = FloatingRobot::new(robodyn::models::puma560()).unwrap();
    /// let tip = robot.fixed_base().links().len() - 1;
    /// let contacts = [Contact::new(tip, ContactKind::Point, Pose::IDENTITY)];
    /// let (mut solver, mut ws) = (ConstrainedDynamics::new(), robot.workspace());
    /// let (q, v, tau) = (robot.neutral(), vec![0.0; 12], vec![0.5; 12]);
    /// let (mut qdd, mut forces) = (vec![0.0; 12], vec![0.0; 3]);
    /// solver
    ///     .forward_into(&robot, &mut ws, &q, &v, &tau, &contacts, (0.0, 0.0), 0.0, &mut qdd, &mut forces)
    ///     .unwrap();
    /// // at rest the held point does not accelerate: J q̈ = 0
    /// let j = solver.jacobian(&robot, &mut ws, &q, &contacts).unwrap();
    /// let a: Vec<f64> = j.chunks(12).map(|r| r.iter().zip(&qdd).map(|(x, y)| x * y).sum()).collect();
    /// assert!(a.iter().all(|x| x.abs() < 1e-9));
    /// ```
    #[allow(clippy::too_many_arguments)]
    pub fn forward_into<R: Multibody>(
        &mut self,
        robot: &R,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        contacts: &[Contact],
        baumgarte: (f64, f64),
        damping: f64,
        qdd: &mut [f64],
        forces: &mut [f64],
    ) -> Result<()> {
        robot.check(ws, q, &[("v", v), ("tau", tau)])?;
        check_gains(baumgarte, damping)?;
        let m = self.prepare(robot, ws, q, v, contacts)?;
        let nv = robot.nv();
        check_len("qdd", qdd, nv)?;
        check_len("forces", forces, m)?;
        contact_drift_after_bias(robot, ws, q, v, contacts, self.gamma.as_mut_slice());
        let (kp, kd) = baumgarte;
        if kp != 0.0 {
            contact_error_into(robot, ws, q, contacts, self.err.as_mut_slice())?;
        }
        self.schur(robot, contacts, m)?;
        let (l, parents) = (self.h.as_slice(), &self.parents);
        // z = L⁻ᵀ(τ − b): q̈₀ = L⁻¹z, and J q̈₀ = Yᵀz.
        for ((x, t), b) in qdd.iter_mut().zip(tau).zip(self.b.iter()) {
            *x = t - b;
        }
        dense::ltl_solve_transposed(l, nv, parents, qdd);
        if m > 0 {
            let jt = nalgebra::DMatrixView::from_slice(&self.rows, nv, m); // Jᵀ
            let yt = nalgebra::DMatrixView::from_slice(&self.y, m, nv); // Yᵀ
            let mut z = nalgebra::DVectorViewMut::from_slice(qdd, nv);
            let mut f = nalgebra::DVectorViewMut::from_slice(forces, m);
            // r = −γ − k_p e − k_d J v − Yᵀz
            f.copy_from(&self.gamma);
            f.axpy(-kp, &self.err, -1.0);
            if kd != 0.0 {
                f.gemv_tr(-kd, &jt, &nalgebra::DVectorView::from_slice(v, nv), 1.0);
            }
            f.gemv(-1.0, &yt, &z, 1.0);
            solve_psd_in_place(&self.g, m, damping, f.as_mut_slice(), &mut self.work);
            // q̈ = L⁻¹(z + Y f)
            z.gemv_tr(1.0, &yt, &f, 1.0);
        }
        dense::ltl_solve_lower(l, nv, parents, qdd);
        let inputs = [("q", q), ("v", v), ("tau", tau)];
        check_output("constrained_dynamics", qdd, &inputs)?;
        check_output("constrained_dynamics", forces, &inputs)
    }

    /// An impact: the velocity v⁺ just after it and the contact impulses, with
    /// J_c v⁺ = −e·J_c v⁻ (`restitution` e in [0, 1]): H(v⁺ − v⁻) = J_cᵀ λ.
    /// See [`Self::impulse_into`] for the form that writes into the caller's buffers.
    #[allow(clippy::too_many_arguments)]
    pub fn impulse<R: Multibody>(
        &mut self,
        robot: &R,
        ws: &mut Workspace,
        q: &[f64],
        v_minus: &[f64],
        contacts: &[Contact],
        restitution: f64,
        damping: f64,
    ) -> Result<ContactSolve> {
        let mut out = ContactSolve::zeros(robot, contacts)?;
        self.impulse_into(
            robot,
            ws,
            q,
            v_minus,
            contacts,
            restitution,
            damping,
            &mut out.qdd,
            &mut out.forces,
        )?;
        Ok(out)
    }

    /// [`Self::impulse`] into `v_plus` (nv values) and `impulses` (the contacts' m rows),
    /// allocating nothing once the solver has seen this robot and number of rows.
    #[allow(clippy::too_many_arguments)]
    pub fn impulse_into<R: Multibody>(
        &mut self,
        robot: &R,
        ws: &mut Workspace,
        q: &[f64],
        v_minus: &[f64],
        contacts: &[Contact],
        restitution: f64,
        damping: f64,
        v_plus: &mut [f64],
        impulses: &mut [f64],
    ) -> Result<()> {
        robot.check(ws, q, &[("v_minus", v_minus)])?;
        check_finite("restitution", &[restitution])?;
        if !(0.0..=1.0).contains(&restitution) {
            return Err(Error::invalid(
                "restitution",
                "a coefficient in [0, 1]",
                restitution,
            ));
        }
        check_gains((0.0, 0.0), damping)?;
        let m = self.prepare_with(robot, ws, q, None, contacts)?;
        let nv = robot.nv();
        check_len("v_plus", v_plus, nv)?;
        check_len("impulses", impulses, m)?;
        self.schur(robot, contacts, m)?;
        let (l, parents) = (self.h.as_slice(), &self.parents);
        impulses.fill(0.0);
        self.work_nv.clear();
        self.work_nv.resize(nv, 0.0);
        if m > 0 {
            // (Λ⁻¹ + μ1) λ = −(1 + e) J v⁻; v⁺ = v⁻ + L⁻¹(Y λ)
            let jt = nalgebra::DMatrixView::from_slice(&self.rows, nv, m);
            let yt = nalgebra::DMatrixView::from_slice(&self.y, m, nv);
            let mut lambda = nalgebra::DVectorViewMut::from_slice(impulses, m);
            let vm = nalgebra::DVectorView::from_slice(v_minus, nv);
            lambda.gemv_tr(-(1.0 + restitution), &jt, &vm, 0.0);
            solve_psd_in_place(&self.g, m, damping, lambda.as_mut_slice(), &mut self.work);
            let mut dv = nalgebra::DVectorViewMut::from_slice(&mut self.work_nv, nv);
            dv.gemv_tr(1.0, &yt, &lambda, 0.0);
            dense::ltl_solve_lower(l, nv, parents, &mut self.work_nv);
        }
        for ((x, a), d) in v_plus.iter_mut().zip(v_minus).zip(&self.work_nv) {
            *x = a + d;
        }
        check_output(
            "impulse_dynamics",
            v_plus,
            &[("q", q), ("v_minus", v_minus)],
        )
    }

    /// Whole-body inverse dynamics: τ and the contact forces that give q̈ with the joints
    /// `unactuated` (v indices; the floating base's six by default) exerting nothing. The
    /// forces are the least-norm solution of J_{c,U}ᵀ f = τ_id,U (U the unactuated rows),
    /// τ = τ_id − J_cᵀ f. Returns also the residual ‖τ_U‖ + ‖J_c q̈ + γ‖ (zero when q̈ is
    /// consistent with the contacts and the forces can carry the unactuated joints).
    #[allow(clippy::too_many_arguments)]
    pub fn inverse<R: Multibody>(
        &mut self,
        robot: &R,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        qdd: &[f64],
        contacts: &[Contact],
        unactuated: &[usize],
    ) -> Result<(Vec<f64>, Vec<f64>, f64)> {
        robot.check(ws, q, &[("v", v), ("qdd", qdd)])?;
        let nv = robot.nv();
        if let Some(&bad) = unactuated.iter().find(|&&i| i >= nv) {
            return Err(Error::invalid(
                "actuated",
                format!("velocity indices below {nv}"),
                bad,
            ));
        }
        let m = self.prepare(robot, ws, q, v, contacts)?;
        self.jc = DMatrix::from_row_slice(m, nv, &self.rows);
        contact_drift_after_bias(robot, ws, q, v, contacts, self.gamma.as_mut_slice());
        let mut tau = vec![0.0; nv];
        robot.rnea_into(ws, q, v, qdd, &robot.tree().gravity(), &mut tau);
        let mut f = DVector::zeros(m);
        if m > 0 && !unactuated.is_empty() {
            // min ‖f‖ subject to A f = τ_U, A = (J_cᵀ)_U (|U| × m): f = Aᵀ (A Aᵀ)⁺ τ_U.
            let a = DMatrix::from_fn(unactuated.len(), m, |r, c| self.jc[(c, unactuated[r])]);
            let tu = DVector::from_iterator(unactuated.len(), unactuated.iter().map(|&i| tau[i]));
            let w = solve_psd(&(&a * a.transpose()), 0.0, &tu);
            f = a.transpose() * w;
        }
        let jtf = self.jc.transpose() * &f;
        for (t, x) in tau.iter_mut().zip(jtf.iter()) {
            *t -= x;
        }
        let acc = &self.jc * DVector::from_column_slice(qdd) + &self.gamma;
        let carried: f64 = unactuated
            .iter()
            .map(|&i| tau[i] * tau[i])
            .sum::<f64>()
            .sqrt();
        let residual = carried + acc.norm();
        for &i in unactuated {
            tau[i] = 0.0;
        }
        check_output(
            "inverse_dynamics_with_contacts",
            &tau,
            &[("q", q), ("v", v), ("qdd", qdd)],
        )?;
        Ok((tau, f.as_slice().to_vec(), residual))
    }

    /// J_c of the last solve (m × nv, row-major).
    pub(super) fn jacobian_rows(&self) -> &[f64] {
        &self.rows
    }

    /// Solves H a = r₁ + J_cᵀ f, J_c a = r₂ (Λ⁻¹ damped by μ) for `k` right-hand sides
    /// with the factorisation of the last [`Self::forward`]: `r1` (nv rows of k,
    /// row-major) becomes the a's, `r2` (m rows of k) the f's. With z = L⁻ᵀr₁:
    /// (Λ⁻¹ + μ1) f = r₂ − Yᵀz and a = L⁻¹(z + Y f).
    pub(super) fn solve_many<R: Multibody>(
        &mut self,
        robot: &R,
        r1: &mut [f64],
        r2: &mut [f64],
        k: usize,
        damping: f64,
    ) {
        let nv = robot.nv();
        let m = if k == 0 { 0 } else { r2.len() / k };
        let (l, parents) = (self.h.as_slice(), &self.parents);
        dense::ltl_solve_transposed_rows(l, nv, parents, r1, k);
        if m > 0 && k > 0 {
            // Y = L⁻ᵀJ_cᵀ, nv rows of m. With Z the k right-hand sides after the first solve
            // (r1, nv rows of k) and R₂ the contact rows (m rows of k): R₂ ← R₂ − YᵀZ,
            // R₂ ← (G + μ1)⁻¹R₂, Z ← Z + Y R₂, the products one row operation per nonzero
            // entry of Y.
            let y = &self.y[..nv * m];
            dense::product_rows(y, nv, m, r1, r2, k, -1.0, true);
            solve_psd_rows(&self.g, m, damping, r2, k, &mut self.work);
            dense::product_rows(y, nv, m, r1, r2, k, 1.0, false);
        }
        dense::ltl_solve_lower_rows(l, nv, parents, r1, k);
    }

    /// J_c (m × nv, row-major) of `contacts` at q.
    pub fn jacobian<R: Multibody>(
        &mut self,
        robot: &R,
        ws: &mut Workspace,
        q: &[f64],
        contacts: &[Contact],
    ) -> Result<Vec<f64>> {
        robot.check(ws, q, &[])?;
        let (nv, m) = (robot.nv(), rows_of(robot.tree(), contacts)?);
        let mut out = vec![0.0; m * nv];
        contact_jacobian_into(robot, ws, q, contacts, &mut out);
        Ok(out)
    }

    /// γ = J̇_c v (m values): the contacts' classical acceleration at q̈ = 0.
    pub fn drift<R: Multibody>(
        &mut self,
        robot: &R,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        contacts: &[Contact],
    ) -> Result<Vec<f64>> {
        robot.check(ws, q, &[("v", v)])?;
        let m = rows_of(robot.tree(), contacts)?;
        let mut out = vec![0.0; m];
        contact_drift_into(robot, ws, q, v, contacts, &mut out);
        Ok(out)
    }
}

fn singular_h() -> Error {
    Error::SingularMassMatrix {
        detail: "its Cholesky factorisation failed (a body without mass or inertia?)".to_string(),
    }
}

/// An output buffer of the wrong length is an error naming it.
pub(super) fn check_len(output: &str, buffer: &[f64], expected: usize) -> Result<()> {
    if buffer.len() != expected {
        return Err(Error::shape(
            output,
            format!("{expected} values"),
            format!("{} values", buffer.len()),
        ));
    }
    Ok(())
}

fn check_gains((kp, kd): (f64, f64), damping: f64) -> Result<()> {
    check_finite("baumgarte", &[kp, kd])?;
    if kp < 0.0 || kd < 0.0 {
        return Err(Error::invalid(
            "baumgarte",
            "gains (kp, kd) ≥ 0",
            format!("({kp}, {kd})"),
        ));
    }
    check_finite("damping", &[damping])?;
    if damping < 0.0 {
        return Err(Error::invalid("damping", "a damping μ ≥ 0", damping));
    }
    Ok(())
}

/// Runs `f(solver, ws, k, out_row)` over the rows of `inputs` (name, data, width; the first
/// is q), in parallel over rows with one workspace and one solver per thread; `out` holds
/// `per` values a row.
fn contact_batch<R, F>(
    robot: &R,
    inputs: &[(&str, &[f64], usize)],
    per: usize,
    out: &mut [f64],
    f: F,
) -> Result<()>
where
    R: Multibody + Sync,
    F: Fn(&mut ConstrainedDynamics, &mut Workspace, usize, &mut [f64]) -> Result<()> + Sync,
{
    let nq = inputs[0].2;
    let rows = if nq == 0 { 0 } else { inputs[0].1.len() / nq };
    for (name, x, w) in inputs.iter().copied().chain([("out", &*out, per)]) {
        if x.len() != rows * w {
            return Err(Error::shape(
                name,
                format!("{} values ({rows} rows of {w})", rows * w),
                format!("{} values", x.len()),
            ));
        }
    }
    thread_local! {
        static SCRATCH: std::cell::RefCell<ConstrainedDynamics> = std::cell::RefCell::new(ConstrainedDynamics::new());
    }
    let work = |ws: &mut Workspace, k: usize, o: &mut [f64]| {
        SCRATCH.with(|c| f(&mut c.borrow_mut(), ws, k, o))
    };
    crate::batch::run_rows(robot.tree(), rows, per, out, &work)
        .map_err(|(k, e)| Error::invalid("batch", format!("row {k} to succeed"), e.to_string()))
}

/// Constrained forward dynamics for N states (rows of q, v, τ, row-major) into `out`
/// (N rows of q̈ then the m forces), in parallel over rows.
#[allow(clippy::too_many_arguments)]
pub fn constrained_dynamics_batch<R: Multibody + Sync>(
    robot: &R,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    contacts: &[Contact],
    baumgarte: (f64, f64),
    damping: f64,
    out: &mut [f64],
) -> Result<()> {
    let (nq, nv) = (robot.nq(), robot.nv());
    let m = rows_of(robot.tree(), contacts)?;
    let inputs = [("q", q, nq), ("v", v, nv), ("tau", tau, nv)];
    contact_batch(robot, &inputs, nv + m, out, |solver, ws, k, o| {
        let (q, v, t) = (&q[k * nq..][..nq], &v[k * nv..][..nv], &tau[k * nv..][..nv]);
        let (qdd, forces) = o.split_at_mut(nv);
        solver.forward_into(
            robot, ws, q, v, t, contacts, baumgarte, damping, qdd, forces,
        )
    })
}

/// Impacts for N states (rows of q and v⁻) into `out` (N rows of v⁺ then the m impulses),
/// in parallel over rows; see [`ConstrainedDynamics::impulse`].
#[allow(clippy::too_many_arguments)]
pub fn impulse_dynamics_batch<R: Multibody + Sync>(
    robot: &R,
    q: &[f64],
    v_minus: &[f64],
    contacts: &[Contact],
    restitution: f64,
    damping: f64,
    out: &mut [f64],
) -> Result<()> {
    let (nq, nv) = (robot.nq(), robot.nv());
    let m = rows_of(robot.tree(), contacts)?;
    let inputs = [("q", q, nq), ("v_minus", v_minus, nv)];
    contact_batch(robot, &inputs, nv + m, out, |solver, ws, k, o| {
        let (q, v) = (&q[k * nq..][..nq], &v_minus[k * nv..][..nv]);
        let (v_plus, impulses) = o.split_at_mut(nv);
        solver.impulse_into(
            robot,
            ws,
            q,
            v,
            contacts,
            restitution,
            damping,
            v_plus,
            impulses,
        )
    })
}

/// The derivatives of constrained forward dynamics for N states into `out`: per row
/// ∂q̈/∂q, ∂q̈/∂v, ∂q̈/∂τ (nv × nv each), then ∂f/∂q, ∂f/∂v, ∂f/∂τ (m × nv each), all
/// row-major, in parallel over rows; see [`ConstrainedDynamics::derivatives`].
#[allow(clippy::too_many_arguments)]
pub fn constrained_dynamics_derivatives_batch<R: Multibody + Sync>(
    robot: &R,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    contacts: &[Contact],
    baumgarte: (f64, f64),
    damping: f64,
    out: &mut [f64],
) -> Result<()> {
    let (nq, nv) = (robot.nq(), robot.nv());
    let m = rows_of(robot.tree(), contacts)?;
    let inputs = [("q", q, nq), ("v", v, nv), ("tau", tau, nv)];
    contact_batch(
        robot,
        &inputs,
        3 * nv * nv + 3 * m * nv,
        out,
        |solver, ws, k, o| {
            let (q, v, t) = (&q[k * nq..][..nq], &v[k * nv..][..nv], &tau[k * nv..][..nv]);
            solver.derivatives_into(robot, ws, q, v, t, contacts, baumgarte, damping, o)
        },
    )
}
