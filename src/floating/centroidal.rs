//! The centre of mass and the centroidal momentum of a floating robot (Orin, Goswami & Lee
//! 2013): c, J_c = ∂c/∂q (3 × nv), and the centroidal momentum matrix A_g (6 × nv) with
//! h_g = A_g v = [l; k_G], the linear momentum and the angular momentum about the centre of
//! mass, both in world axes (Pinocchio's `ccrba`).
//!
//! With the composite inertias of the CRBA, the columns of A_g are the momenta of the base
//! block and of the subtree columns Fᵢ of H, moved from the base origin to the centre of
//! mass (k_G = k₀ − c × l) and rotated into the world: A_g = R_b·[l; k₀ − c × l].

use super::crba::unit_twist;
use super::free_joint::{self, NQ, NV};
use super::FloatingRobot;
use crate::algorithms::forward_kinematics::joint_poses;
use crate::error::{check_output, Error, Result};
use crate::spatial::{skew, Force, Inertia, Mat3, Vec3};
use crate::workspace::Workspace;

/// The three rows (of `nv` values) of a 3 × nv row-major block.
fn rows3(block: &mut [f64], nv: usize) -> [&mut [f64]; 3] {
    let (a, rest) = block.split_at_mut(nv);
    let (b, c) = rest.split_at_mut(nv);
    [a, b, c]
}

impl FloatingRobot {
    /// The total mass, or an error for a massless robot.
    fn mass_for_com(&self) -> Result<f64> {
        let m = self.total_mass();
        if m > 0.0 {
            Ok(m)
        } else {
            Err(Error::invalid(
                "robot",
                "bodies with mass for a centre of mass",
                format!("a total mass of {m} kg"),
            ))
        }
    }

    /// The centre of mass in the base frame, from the joint poses already in `ws`.
    fn com_in_base(&self, ws: &Workspace, total: f64) -> Vec3 {
        let mut h = self.base_inertia.h;
        for (joint, pose) in self.tree.joints.iter().zip(&ws.o_m_i) {
            h += pose.act_point(&joint.com) * joint.inertia.mass;
        }
        h / total
    }

    /// The centre of mass c (world frame).
    pub fn center_of_mass(&self, ws: &mut Workspace, q: &[f64]) -> Result<Vec3> {
        self.check_state(ws, q, &[])?;
        let total = self.mass_for_com()?;
        joint_poses(&self.tree, ws, &q[NQ..])?;
        let c = free_joint::pose(q).act_point(&self.com_in_base(ws, total));
        check_output("center_of_mass", c.as_slice(), &[("q", q)])?;
        Ok(c)
    }

    /// A_g (6 × nv, row-major into `out`); returns the centre of mass (world frame).
    ///
    /// The tree's subtree masses, first moments and rotational inertias about the base
    /// origin (summed once, as for the fixed-base centroidal map) give the joint columns
    /// about the whole robot's centre of mass c; the base columns are the whole robot's
    /// inertia (those sums and the base body's) times the base's unit twists. Both are
    /// rotated into the world.
    pub fn centroidal_map_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        out: &mut [f64],
    ) -> Result<Vec3> {
        self.check_state(ws, q, &[])?;
        let nv = self.nv();
        super::configuration::check_room(out, 6 * nv)?;
        let total = self.mass_for_com()?;
        let tree = &self.tree;
        let tree_mass: f64 = tree.joints.iter().map(|j| j.inertia.mass).sum();
        if tree_mass <= 0.0 {
            return self.centroidal_map_by_composites(ws, q, out, total);
        }
        crate::algorithms::centroidal::poses_and_sums(tree, ws, &q[NQ..], true)?;
        let mut whole = self.base_inertia;
        for (i, joint) in tree.joints.iter().enumerate() {
            if joint.parent.is_none() {
                whole.mass += ws.subtree_mass[i];
                whole.h += ws.subtree_moment[i];
                whole.io += ws.subtree_inertia[i];
            }
        }
        let c = whole.h / total;
        let rb = free_joint::pose(q).rot;
        let (top, bottom) = out.split_at_mut(3 * nv);
        let [r0, r1, r2] = rows3(top, nv);
        let [r3, r4, r5] = rows3(bottom, nv);
        // The base block in base axes, the whole robot's inertia at unit twists moved to c:
        // [m·1, −m[c]ₓ; 0, I_c] (h = m c), I_c = I_o − m[c]ₓᵀ[c]ₓ; rotated, [m R_b, −m R_b[c]ₓ; 0, R_b I_c].
        let m = whole.mass;
        let ic = whole.io - (Mat3::identity() * c.dot(&c) - c * c.transpose()) * m;
        let lin = rb * skew(&c) * -m;
        let ang = rb * ic;
        for k in 0..3 {
            let (a, b) = (rb.column(k) * m, lin.column(k));
            let w = ang.column(k);
            (r0[k], r1[k], r2[k]) = (a[0], a[1], a[2]);
            (r3[k], r4[k], r5[k]) = (0.0, 0.0, 0.0);
            (r0[3 + k], r1[3 + k], r2[3 + k]) = (b[0], b[1], b[2]);
            (r3[3 + k], r4[3 + k], r5[3 + k]) = (w[0], w[1], w[2]);
        }
        let columns = r0[NV..]
            .iter_mut()
            .zip(&mut r1[NV..])
            .zip(&mut r2[NV..])
            .zip(r3[NV..].iter_mut().zip(&mut r4[NV..]).zip(&mut r5[NV..]));
        for (j, (((o0, o1), o2), ((o3, o4), o5))) in columns.enumerate() {
            let (l, k) = crate::algorithms::centroidal::centroidal_column(tree, ws, j, &c);
            let (l, k) = (rb * l, rb * k);
            (*o0, *o1, *o2, *o3, *o4, *o5) = (l[0], l[1], l[2], k[0], k[1], k[2]);
        }
        check_output("centroidal_momentum_matrix", out, &[("q", q)])?;
        Ok(free_joint::pose(q).act_point(&c))
    }

    /// Ȧ_g (6 × nv, row-major into `out`), the rate of the centroidal momentum matrix along
    /// v (Pinocchio's `dccrba`): ḣ_g = A_g v̇ + Ȧ_g v.
    ///
    /// In the base's axes the map Ā = R_bᵀA_g depends on the joints' coordinates alone (the
    /// base twist is in the base frame), so Ȧ_g = R_b(\[ω\]× Ā + Ā̇) row block by row block, ω
    /// the base's angular velocity and Ā̇ the rate of Ā along the joint velocities: the
    /// tree's fixed-base Ȧ (its subtree rates of first moment and rotational inertia)
    /// moved to the whole robot's centre of mass as A_g is (k̇ ← k̇ + (ċ_t − ċ) × l +
    /// (c_t − c) × l̇), and for the base columns the rate of the whole robot's inertia
    /// about c (the base body's constant) times the base's unit twists.
    pub fn centroidal_map_dot_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        self.check_state(ws, q, &[("v", v)])?;
        let nv = self.nv();
        super::configuration::check_room(out, 6 * nv)?;
        let total = self.mass_for_com()?;
        let tree = &self.tree;
        let tree_mass: f64 = tree.joints.iter().map(|j| j.inertia.mass).sum();
        let moving = tree_mass > 0.0;
        if moving {
            crate::algorithms::centroidal::centroidal_momentum_matrix_dot(
                tree,
                ws,
                &q[NQ..],
                &v[NV..],
            )?;
        } else {
            joint_poses(tree, ws, &q[NQ..])?;
        }
        // The whole robot's inertia about the base origin and its rate (the base's own is
        // constant in its frame).
        let mut whole = self.base_inertia;
        let mut rate = Inertia::ZERO;
        if moving {
            for (i, joint) in tree.joints.iter().enumerate() {
                if joint.parent.is_none() {
                    whole.mass += ws.subtree_mass[i];
                    whole.h += ws.subtree_moment[i];
                    whole.io += ws.subtree_inertia[i];
                    rate.h += ws.subtree_moment_rate[i];
                    rate.io += ws.subtree_inertia_rate[i];
                }
            }
        }
        let (c, c_dot) = (whole.h / total, rate.h / total);
        let omega = Vec3::new(v[3], v[4], v[5]);
        let rb = free_joint::pose(q).rot;
        // Column `col` of Ȧ_g from Ā's (l, k) and Ā̇'s (l̇, k̇).
        let mut put = |col: usize, l: Vec3, k: Vec3, l_dot: Vec3, k_dot: Vec3| {
            let lin = rb * (omega.cross(&l) + l_dot);
            let ang = rb * (omega.cross(&k) + k_dot);
            for r in 0..3 {
                out[r * nv + col] = lin[r];
                out[(3 + r) * nv + col] = ang[r];
            }
        };
        if moving {
            let (a, a_dot) = (&ws.centroidal, &ws.centroidal_dot);
            let c_tree = (whole.h - self.base_inertia.h) / tree_mass;
            let (shift, shift_dot) = (c_tree - c, rate.h / tree_mass - c_dot);
            for j in 0..self.n() {
                let l = Vec3::new(a[(0, j)], a[(1, j)], a[(2, j)]);
                let k = Vec3::new(a[(3, j)], a[(4, j)], a[(5, j)]) + shift.cross(&l);
                let l_dot = Vec3::new(a_dot[(0, j)], a_dot[(1, j)], a_dot[(2, j)]);
                let k_dot = Vec3::new(a_dot[(3, j)], a_dot[(4, j)], a_dot[(5, j)])
                    + shift_dot.cross(&l)
                    + shift.cross(&l_dot);
                put(NV + j, l, k, l_dot, k_dot);
            }
        } else {
            for j in 0..self.n() {
                put(
                    NV + j,
                    Vec3::zeros(),
                    Vec3::zeros(),
                    Vec3::zeros(),
                    Vec3::zeros(),
                );
            }
        }
        for k in 0..NV {
            let twist = unit_twist(k);
            let (f, f_dot) = (whole.mul_motion(&twist), rate.mul_motion(&twist));
            let kc = f.ang - c.cross(&f.lin);
            let kc_dot = f_dot.ang - c_dot.cross(&f.lin) - c.cross(&f_dot.lin);
            put(k, f.lin, kc, f_dot.lin, kc_dot);
        }
        check_output("centroidal_momentum_matrix_dot", out, &[("q", q), ("v", v)])
    }

    /// [`FloatingRobot::centroidal_map_into`] from the composite inertias (for a tree whose
    /// joints move no mass).
    fn centroidal_map_by_composites(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        out: &mut [f64],
        total: f64,
    ) -> Result<Vec3> {
        let nv = self.nv();
        let ic0 = self.composite_passes(ws, &q[NQ..], false);
        let c = ic0.h / total;
        let rb = free_joint::pose(q).rot;
        let mut put = |col: usize, f: &Force| {
            let l = rb * f.lin;
            let k = rb * (f.ang - c.cross(&f.lin));
            for r in 0..3 {
                out[r * nv + col] = l[r];
                out[(3 + r) * nv + col] = k[r];
            }
        };
        for k in 0..NV {
            put(k, &ic0.mul_motion(&unit_twist(k)));
        }
        for i in 0..self.n() {
            put(NV + i, &self.subtree_momentum(ws, i));
        }
        check_output("centroidal_momentum_matrix", out, &[("q", q)])?;
        Ok(free_joint::pose(q).act_point(&c))
    }

    /// J_c = ∂c/∂q (3 × nv, world frame, row-major into `out`): the linear rows of A_g
    /// divided by the total mass.
    pub fn com_jacobian_into(&self, ws: &mut Workspace, q: &[f64], out: &mut [f64]) -> Result<()> {
        self.check_state(ws, q, &[])?;
        let nv = self.nv();
        super::configuration::check_room(out, 3 * nv)?;
        let total = self.mass_for_com()?;
        let tree_mass: f64 = self.tree.joints.iter().map(|j| j.inertia.mass).sum();
        let rb = free_joint::pose(q).rot;
        // The joints: the tree's centre-of-mass Jacobian of its moving bodies (which places
        // the joints, ws.o_m_i), weighed by their share of the mass.
        if tree_mass > 0.0 {
            let jc = crate::algorithms::centroidal::com_jacobian(&self.tree, ws, &q[NQ..])?;
            let share = tree_mass / total;
            for i in 0..self.n() {
                let col = rb * jc.fixed_view::<3, 1>(0, i) * share;
                for r in 0..3 {
                    out[r * nv + NV + i] = col[r];
                }
            }
        } else {
            joint_poses(&self.tree, ws, &q[NQ..])?;
            for r in 0..3 {
                out[r * nv + NV..(r + 1) * nv].fill(0.0);
            }
        }
        let c = self.com_in_base(ws, total);
        // The base: ċ = R_b(v + ω × c).
        let lin = rb * -skew(&c);
        for r in 0..3 {
            for k in 0..3 {
                out[r * nv + k] = rb[(r, k)];
                out[r * nv + 3 + k] = lin[(r, k)];
            }
        }
        check_output("com_jacobian", out, &[("q", q)])
    }

    /// h_g = A_g v (6 values, [l; k_G], world axes) into `out`.
    pub fn centroidal_momentum_into(
        &self,
        ws: &mut Workspace,
        q: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        self.check_state(ws, q, &[("v", v)])?;
        super::configuration::check_room(out, 6)?;
        let nv = self.nv();
        let mut a = std::mem::take(&mut ws.floating_scratch);
        a.resize(6 * nv, 0.0);
        let mapped = self.centroidal_map_into(ws, q, &mut a);
        ws.floating_scratch = a;
        mapped?;
        let a = &ws.floating_scratch;
        for (r, o) in out.iter_mut().enumerate() {
            *o = a[r * nv..(r + 1) * nv]
                .iter()
                .zip(v)
                .map(|(x, y)| x * y)
                .sum();
        }
        check_output("centroidal_momentum", out, &[("q", q), ("v", v)])
    }

    /// The kinetic energy ½vᵀH(q)v.
    pub fn kinetic_energy(&self, ws: &mut Workspace, q: &[f64], v: &[f64]) -> Result<f64> {
        self.check_state(ws, q, &[("v", v)])?;
        let nv = self.nv();
        let mut h = std::mem::take(&mut ws.floating_scratch);
        h.resize(nv * nv, 0.0);
        let filled = self.crba_into(ws, q, &mut h);
        ws.floating_scratch = h;
        filled?;
        let h = &ws.floating_scratch;
        let mut k = 0.0;
        for r in 0..nv {
            let hv: f64 = h[r * nv..(r + 1) * nv]
                .iter()
                .zip(v)
                .map(|(x, y)| x * y)
                .sum();
            k += 0.5 * v[r] * hv;
        }
        check_output("kinetic_energy", &[k], &[("q", q), ("v", v)])?;
        Ok(k)
    }

    /// The potential energy −m g·c of gravity (zero at the world origin).
    pub fn potential_energy(&self, ws: &mut Workspace, q: &[f64]) -> Result<f64> {
        self.check_state(ws, q, &[])?;
        let total = self.total_mass();
        if total == 0.0 {
            return Ok(0.0);
        }
        let c = self.center_of_mass(ws, q)?;
        Ok(-total * self.tree.gravity.dot(&c))
    }
}
