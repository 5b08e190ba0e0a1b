//! The joint-torque regressor of a floating robot, τ = Y(q, v, v̇)·π (Atkeson, An &
//! Hollerbach 1986; the recursive form of Carpentier & Mansard 2018), π = the root body's
//! ten parameters, then the tree's ([`FloatingRobot::inertial_parameters`]).
//!
//! The tree's rows and columns are the fixed-base regressor of
//! [`crate::algorithms::regressor`] with the root joints mounted on the moving root body
//! (v₀ = v_b, a₀ = v̇_b − ᵇg in the base frame). The base's six rows are the wrench all bodies
//! put on the free joint, f₀ = Σⱼ ᵇXⱼ* Aⱼπⱼ: the block of body j in base row k is
//! (ʲX_b Sₖ)ᵀAⱼ, Sₖ the base's unit twist k, and the root body's own block is SₖᵀA₀; the
//! tree's rows have no root-body columns (the joints carry none of its weight).

use super::crba::unit_twist;
use super::free_joint::{self, NQ, NV};
use super::FloatingRobot;
use crate::algorithms::regressor::{regressor_from, write_coulomb_signs, BodyRegressor};
use crate::algorithms::rnea::Root;
use crate::dispatch::dispatched;
use crate::error::{check_output, Error, Result};
use crate::model::{inertia_to_parameters, parameters_to_inertia, ParameterLayout, Robot};
use crate::spatial::{Motion, Vec3};
use crate::workspace::Workspace;
use nalgebra::DVector;

dispatched! {
    /// The tree's regressor on the moving root body (n × p_tree row-major into `out`) and
    /// the six base rows of the tree's columns (6 × p_tree into `root_rows`).
    fn tree_regressor(
        tree: &Robot,
        ws: &mut Workspace,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        v0: &Motion,
        a0: &Motion,
        layout: ParameterLayout,
        out: &mut [f64],
        root_rows: &mut [f64],
    ) {
        let Workspace { sin_q, cos_q, li_m_i, o_m_i, v, a, s_world, .. } = ws;
        let root = Root::Moving(v0, a0);
        regressor_from(tree, [q, qd, qdd], sin_q, cos_q, li_m_i, o_m_i, [v, a, s_world], root, layout, out, Some(root_rows));
    }
}

impl FloatingRobot {
    /// Parameters in π: 10 for the root body, then the tree's `layout.count(n)`.
    pub fn parameter_count(&self, layout: ParameterLayout) -> usize {
        10 + layout.count(self.n())
    }

    /// π: the root body's ten standard parameters (the links fixed to the base, lumped, in
    /// the base frame: m, m·c, the rotational inertia about the base origin; as Pinocchio's
    /// `root_joint` body), then the tree's [`Robot::inertial_parameters`] with `layout`.
    ///
    /// ```
    /// use robodyn::{models, FloatingRobot, ParameterLayout};
    /// let puma = FloatingRobot::new(models::puma560()).unwrap();
    /// let pi = puma.inertial_parameters(ParameterLayout::STANDARD).unwrap();
    /// assert_eq!(pi.len(), 10 + 60);
    /// let total: f64 = (0..7).map(|b| pi[10 * b]).sum();
    /// assert!((total - puma.total_mass()).abs() < 1e-12);
    /// ```
    pub fn inertial_parameters(&self, layout: ParameterLayout) -> Result<DVector<f64>> {
        let tree = self.tree.inertial_parameters(layout)?;
        let base = inertia_to_parameters(&self.base_inertia);
        Ok(DVector::from_iterator(
            10 + tree.len(),
            base.iter().copied().chain(tree.iter().copied()),
        ))
    }

    /// The same robot with the parameters `pi` (laid out as
    /// [`FloatingRobot::inertial_parameters`]): the root body's go to the root link (the
    /// other links fixed to the base then carry none), the tree's as
    /// [`Robot::with_inertial_parameters`] takes them.
    pub fn with_inertial_parameters(&self, pi: &[f64], layout: ParameterLayout) -> Result<Self> {
        let p = self.parameter_count(layout);
        if pi.len() != p {
            return Err(Error::shape(
                "pi",
                format!("{p} parameters (10 for the root body, then the tree's)"),
                format!("{} values", pi.len()),
            ));
        }
        if let Some(k) = pi.iter().position(|x| !x.is_finite()) {
            return Err(Error::NonFinite {
                argument: "pi".into(),
                index: k,
                value: pi[k],
            });
        }
        let base = parameters_to_inertia(&pi[..10]);
        let mut tree = self.tree.clone();
        if pi[..10] != inertia_to_parameters(&self.base_inertia) {
            tree = tree.with_base_inertia(base)?;
        }
        Self::new(tree.with_inertial_parameters(&pi[10..], layout)?)
    }

    /// Fills `out` ((n + 6) × p row-major, p = [`FloatingRobot::parameter_count`]) with the
    /// regressor Y(q, v, v̇) of the module docs: τ = Y·π is [`FloatingRobot::inverse_dynamics`]
    /// (plus the friction torques of the layout's extra columns). Allocates nothing once
    /// `ws` has served a call.
    ///
    /// ```
    /// use robodyn::{models, FloatingRobot, ParameterLayout};
    /// let panda = FloatingRobot::new(models::panda()).unwrap();
    /// let (nv, layout) = (panda.nv(), ParameterLayout::STANDARD);
    /// let p = panda.parameter_count(layout);
    /// let q = panda.random_configuration(Some(3));
    /// let (v, a) = (vec![0.3; nv], vec![-0.2; nv]);
    /// let mut ws = panda.workspace();
    /// let mut y = vec![0.0; nv * p];
    /// panda.regressor_into(&mut ws, &q, &v, &a, layout, &mut y).unwrap();
    /// let pi = panda.inertial_parameters(layout).unwrap();
    /// let tau = panda.inverse_dynamics(&q, &v, &a).unwrap();
    /// for r in 0..nv {
    ///     let yr: f64 = (0..p).map(|k| y[r * p + k] * pi[k]).sum();
    ///     assert!((yr - tau[r]).abs() < 1e-9 * (1.0 + tau[r].abs()));
    /// }
    /// ```
    #[allow(clippy::too_many_arguments)]
    pub fn regressor_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        layout: ParameterLayout,
        out: &mut [f64],
    ) -> Result<()> {
        self.check_state(ws, q, &[("v", v), ("a", a)])?;
        let (n, nv) = (self.n(), self.nv());
        let pt = layout.count(n);
        let p = 10 + pt;
        super::configuration::check_room(out, nv * p)?;
        let tree = &self.tree;
        let base = free_joint::pose(q);
        let v0 = free_joint::motion(&v[..NV]);
        let g = base.rot.transpose() * tree.gravity;
        let a0 = free_joint::motion(&a[..NV]) + Motion::new(Vec3::zeros(), -g);
        // The tree's n rows, then its six base rows, in one scratch (rows of p_tree).
        let mut block = std::mem::take(&mut ws.floating_scratch);
        block.clear();
        block.resize((n + NV) * pt, 0.0);
        let (qt, vt, at) = (&q[NQ..], &v[NV..], &a[NV..]);
        {
            let (rows, root_rows) = block.split_at_mut(n * pt);
            tree_regressor(tree, ws, qt, vt, at, &v0, &a0, layout, rows, root_rows);
            write_coulomb_signs(tree, vt, layout, rows);
        }
        // Row r of Y: the root body's ten columns (its own block in the base rows, zero in
        // the joints'), then the tree's; the layout's extra columns are zero in the base rows.
        let root_body = BodyRegressor::new(&v0, &a0);
        let out = &mut out[..nv * p];
        for r in 0..nv {
            let tree_row = if r < NV { n + r } else { r - NV };
            let row = &mut out[r * p..(r + 1) * p];
            row[..10].fill(0.0);
            row[10..].copy_from_slice(&block[tree_row * pt..(tree_row + 1) * pt]);
            if r < NV {
                root_body.project(&unit_twist(r), row);
            }
        }
        ws.floating_scratch = block;
        check_output("regressor", out, &[("q", q), ("v", v), ("a", a)])
    }
}
