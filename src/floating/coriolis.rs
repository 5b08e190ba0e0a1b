//! The Coriolis and centrifugal matrix C(q, v) of a floating robot: C v = b(q, v) − G(q)
//! and Ḣ − 2C skew-symmetric, the factorisation consistent with the Christoffel symbols
//! (the one Pinocchio's `computeCoriolisMatrix` gives).
//!
//! In world coordinates every body k has the spatial velocity vₖ = Jₖv and the inertia Iₖ
//! (which turns with it: İₖ = vₖ×*Iₖ − Iₖvₖ×), so H = Σ JₖᵀIₖJₖ and the Newton–Euler
//! equations give b − G = Σ Jₖᵀ(IₖJ̇ₖv + vₖ×*Iₖvₖ). With
//!
//!   C = Σₖ Jₖᵀ(IₖJ̇ₖ + BₖJₖ),  Bₖ = ½(vₖ×*Iₖ − Iₖvₖ×) + ½F(Iₖvₖ),
//!
//! F(h) the matrix of x ↦ x ×* h (skew), Bₖvₖ = vₖ×*Iₖvₖ gives Cv = b − G, and
//! Ḣ − 2C = Σ(J̇ₖᵀIₖJₖ − JₖᵀIₖJ̇ₖ) − Σ JₖᵀF(Iₖvₖ)Jₖ is skew (Echeandia & Wensing 2021,
//! who show this Bₖ to be the Christoffel-consistent one; Featherstone 2008, §2.14).
//! Column j of Jₖ is the world axis Sⱼ of coordinate j when j supports k, with Ṡⱼ = vⱼ × Sⱼ
//! (the axis is fixed in its body). Summed over the subtree of the deeper of i and j (the
//! bodies both support), with composites I^c_d = Σ Iₖ and B_d = Σ Bₖ:
//!
//!   Cᵢⱼ = Sᵢᵀ(I^c_d Ṡⱼ + B_d Sⱼ),  d the deeper of i, j (zero unless one supports the other),
//!
//! the free joint's six axes supporting every body. O(nv·d) 6 × 6 products.

use super::configuration::check_room;
use super::crba::unit_twist;
use super::free_joint::{self, NQ, NV};
use super::FloatingRobot;
use crate::algorithms::forward_kinematics::joint_poses_unchecked;
use crate::error::{check_output, Result};
use crate::spatial::{skew, Inertia, Motion};
use crate::workspace::{CoriolisScratch, Workspace};
use nalgebra::{Matrix3, Matrix6, Vector6};

/// A spatial inertia as the 6 × 6 matrix on \[ω; v\] (Featherstone's \[\[Ī, \[h\]×\], \[\[h\]×ᵀ, m1\]\]).
fn inertia_matrix(i: &Inertia) -> Matrix6<f64> {
    let hx = skew(&i.h);
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&i.io);
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&hx);
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&hx.transpose());
    m.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(Matrix3::identity() * i.mass));
    m
}

/// v×* as the 6 × 6 matrix on forces \[n; f\]: \[\[ω×, v×\], \[0, ω×\]\].
fn cross_force_matrix(v: &Motion) -> Matrix6<f64> {
    let (wx, vx) = (skew(&v.ang), skew(&v.lin));
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&wx);
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&vx);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&wx);
    m
}

/// The matrix F(h) of x ↦ x ×* h (h = \[n; f\]): \[\[−\[n\]×, −\[f\]×\], \[−\[f\]×, 0\]\].
fn force_cross_matrix(h: &Vector6<f64>) -> Matrix6<f64> {
    let nx = skew(&nalgebra::Vector3::new(h[0], h[1], h[2]));
    let fx = skew(&nalgebra::Vector3::new(h[3], h[4], h[5]));
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&-nx);
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&-fx);
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&-fx);
    m
}

/// Bₖ = ½(vₖ×*Iₖ − Iₖvₖ×) + ½F(Iₖvₖ) (module docs).
fn body_b(v: &Motion, inertia: &Matrix6<f64>) -> Matrix6<f64> {
    let vx = cross_force_matrix(v);
    // Iₖvₖ× with v× = −(v×*)ᵀ on motions.
    let rate = vx * inertia + inertia * vx.transpose();
    (rate + force_cross_matrix(&(inertia * six(v)))) * 0.5
}

fn six(m: &Motion) -> Vector6<f64> {
    Vector6::new(m.ang.x, m.ang.y, m.ang.z, m.lin.x, m.lin.y, m.lin.z)
}

impl FloatingRobot {
    /// C(q, v), nv × nv row-major, into `out` (module docs).
    pub fn coriolis_matrix_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        self.check_state(ws, q, &[("v", v)])?;
        let nv = self.nv();
        check_room(out, nv * nv)?;
        let tree = &self.tree;
        joint_poses_unchecked(tree, ws, &q[NQ..]);
        let base = free_joint::pose(q);
        let vb = base.act_motion(&free_joint::motion(&v[..NV]));
        // World axes, their rates and the bodies' composites, coordinate by coordinate.
        let mut scratch = std::mem::take(&mut ws.floating_coriolis);
        let CoriolisScratch {
            s,
            sdot,
            vel,
            ic,
            bc,
        } = &mut scratch;
        s.clear();
        sdot.clear();
        vel.clear();
        ic.clear();
        ic.resize(nv, Matrix6::zeros());
        bc.clear();
        bc.resize(nv, Matrix6::zeros());
        for k in 0..NV {
            let sk = base.act_motion(&unit_twist(k));
            sdot.push(six(&vb.cross_motion(&sk)));
            s.push(six(&sk));
        }
        for (i, joint) in tree.joints.iter().enumerate() {
            let pose = base * ws.o_m_i[i];
            let si = pose.act_motion(&joint.subspace());
            let parent = joint.parent.map_or(vb, |p| vel[p]);
            let vi = parent + si * v[NV + i];
            sdot.push(six(&vi.cross_motion(&si)));
            s.push(six(&si));
            let inertia = inertia_matrix(&pose.act_inertia(&joint.inertia));
            bc[NV + i] = body_b(&vi, &inertia);
            ic[NV + i] = inertia;
            vel.push(vi);
        }
        for (i, joint) in tree.joints.iter().enumerate().rev() {
            let (to, ici, bci) = (
                joint.parent.map_or(NV - 1, |p| NV + p),
                ic[NV + i],
                bc[NV + i],
            );
            ic[to] += ici;
            bc[to] += bci;
        }
        let i0 = inertia_matrix(&base.act_inertia(&self.base_inertia));
        ic[NV - 1] += i0;
        bc[NV - 1] += body_b(&vb, &i0);
        for k in (0..NV - 1).rev() {
            (ic[k], bc[k]) = (ic[NV - 1], bc[NV - 1]);
        }
        out[..nv * nv].fill(0.0);
        let parents = self.velocity_parents();
        for d in 0..nv {
            let (k, b) = (&ic[d], &bc[d]);
            let fd = k * sdot[d] + b * s[d];
            let mut a = Some(d);
            while let Some(i) = a {
                out[i * nv + d] = s[i].dot(&fd);
                if i != d {
                    out[d * nv + i] = s[d].dot(&(k * sdot[i] + b * s[i]));
                }
                a = (parents[i] != usize::MAX).then_some(parents[i]);
            }
        }
        ws.floating_coriolis = scratch;
        check_output("coriolis_matrix", &out[..nv * nv], &[("q", q), ("v", v)])
    }

    /// C(q, v), nv × nv; see [`FloatingRobot::coriolis_matrix_into`].
    pub fn coriolis_matrix(&self, q: &[f64], v: &[f64]) -> Result<nalgebra::DMatrix<f64>> {
        let nv = self.nv();
        let mut out = vec![0.0; nv * nv];
        self.coriolis_matrix_into(&mut self.workspace(), q, v, &mut out)?;
        Ok(nalgebra::DMatrix::from_row_slice(nv, nv, &out))
    }
}
