//! Forward dynamics of a floating robot by the articulated-body algorithm, O(n)
//! (Featherstone 2008, §9.3: the floating base as the root of the articulated body).
//!
//! The inward passes of the fixed-base ABA run with the root body moving at v₀, and leave
//! on it the articulated inertia and bias force of the whole robot,
//!   I^A₀ = I₀ + Σ_roots ⁰Xᵢ* I^aᵢ ⁱX₀,  p^A₀ = v₀ ×* I₀v₀ + Σ_roots ⁰Xᵢ* p^aᵢ;
//! the base's free motion is then a'₀ = (I^A₀)⁻¹(τ₀ − p^A₀) (the gravity-shifted
//! acceleration a'₀ = a₀ − ⁰g, a 6 × 6 symmetric positive definite solve), and the
//! outward pass gives the joints' accelerations from it. The base's own acceleration is
//! a₀ = a'₀ + ⁰g, in the free joint's order [v̇; ω̇].

use super::free_joint::{self, NQ, NV};
use super::FloatingRobot;
use crate::algorithms::aba::{aba_inward, aba_outward, RootLoad};
use crate::algorithms::rnea::local_poses_unchecked;
use crate::dispatch::{dispatched, view};
use crate::error::{check_output, Error, Result};
use crate::model::Robot;
use crate::scalar::Real;
use crate::spatial::{ArticulatedInertia, Force, Motion, Vec3};
use crate::workspace::Workspace;
use nalgebra::{Matrix6, Vector6};

/// A motion or force as six values [angular; linear] (the spatial algebra's order).
#[inline]
fn six(ang: &Vec3, lin: &Vec3) -> Vector6<f64> {
    Vector6::new(ang.x, ang.y, ang.z, lin.x, lin.y, lin.z)
}

dispatched! {
    /// ABA passes 1 and 2 of the tree on the root body moving at `v0[0]`, adding its
    /// subtrees' load to `load_ia[0]`, `load_pa[0]` (local poses in `ws`); a failing pivot
    /// as (joint, Dᵢ).
    fn inward(
        tree: &Robot,
        ws: &mut Workspace,
        qd: &[f64],
        tau: &[f64],
        v0: &[Motion],
        load_ia: &mut [ArticulatedInertia],
        load_pa: &mut [Force],
    ) -> std::result::Result<(), (usize, f64)> {
        let Workspace { li_m_i, v, c, ia, pa, u, d_inv, uu, .. } = ws;
        view!(li_m_i, qd, tau, v, c, ia, pa, u, d_inv, uu, v0, load_ia, load_pa);
        let mut root = RootLoad { v0: &v0[0], ia: load_ia[0], pa: load_pa[0] };
        let result = aba_inward(tree, li_m_i, qd, tau, Some(&mut root), v, c, ia, pa, u, d_inv, uu);
        load_ia[0] = root.ia;
        load_pa[0] = root.pa;
        result.map_err(|(i, d)| (i, d.lane(0)))
    }
}

dispatched! {
    /// ABA pass 3 of the tree from the root's acceleration `a0[0]` (gravity-shifted); fills
    /// `ws.qdd`.
    fn outward(tree: &Robot, ws: &mut Workspace, a0: &[Motion]) {
        let Workspace { li_m_i, c, u, d_inv, uu, a, qdd, .. } = ws;
        let qdd = qdd.as_mut_slice();
        view!(li_m_i, c, u, d_inv, uu, a, qdd, a0);
        aba_outward(tree, li_m_i, &a0[0], c, u, d_inv, uu, a, qdd);
    }
}

impl FloatingRobot {
    /// v̇ (nv values) by the floating-base ABA into `out`.
    pub fn aba_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        self.check_state(ws, q, &[("v", v), ("tau", tau)])?;
        super::configuration::check_room(out, self.nv())?;
        let tree = &self.tree;
        let base = free_joint::pose(q);
        local_poses_unchecked(tree, ws, &q[NQ..]);
        let v0 = free_joint::motion(&v[..NV]);
        let i0 = &self.base_inertia;
        let mut load_ia = [ArticulatedInertia::from(i0)];
        let mut load_pa = [v0.cross_force(&i0.mul_motion(&v0))];
        inward(
            tree,
            ws,
            &v[NV..],
            &tau[NV..],
            &[v0],
            &mut load_ia,
            &mut load_pa,
        )
        .map_err(|(i, d)| Error::SingularMassMatrix {
            detail: format!(
                "joint {:?} has articulated inertia {d:.3e} about its axis",
                tree.joints[i].name
            ),
        })?;
        let root = RootLoad {
            v0: &v0,
            ia: load_ia[0],
            pa: load_pa[0],
        };
        // I^A₀ as a 6 × 6 matrix in [angular; linear] order, column k its product with unit k.
        let mut m = Matrix6::zeros();
        for k in 0..6 {
            let mut e = [0.0; 6];
            e[k] = 1.0;
            let unit = Motion::new(Vec3::new(e[0], e[1], e[2]), Vec3::new(e[3], e[4], e[5]));
            let f = root.ia.mul_motion(&unit);
            m.set_column(k, &six(&f.ang, &f.lin));
        }
        let tau0 = Force::new(
            Vec3::new(tau[3], tau[4], tau[5]),
            Vec3::new(tau[0], tau[1], tau[2]),
        );
        let rhs = six(&(tau0.ang - root.pa.ang), &(tau0.lin - root.pa.lin));
        let Some(chol) = nalgebra::linalg::Cholesky::new(m) else {
            return Err(Error::SingularMassMatrix {
                detail: "the articulated inertia of the whole robot on its base is not positive definite (a base without mass?)".to_string(),
            });
        };
        let x = chol.solve(&rhs);
        let a0 = Motion::new(Vec3::new(x[0], x[1], x[2]), Vec3::new(x[3], x[4], x[5]));
        outward(tree, ws, &[a0]);
        let g = base.rot.transpose() * tree.gravity;
        let lin = a0.lin + g;
        out[..3].copy_from_slice(lin.as_slice());
        out[3..6].copy_from_slice(a0.ang.as_slice());
        out[NV..].copy_from_slice(ws.qdd.as_slice());
        check_output("forward_dynamics", out, &[("q", q), ("v", v), ("tau", tau)])
    }
}
