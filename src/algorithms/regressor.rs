//! The joint-torque regressor Y(q, q̇, q̈), with τ = Y·π for the inertial parameters π of
//! [`Robot::inertial_parameters`] (Atkeson, An & Hollerbach 1986; Khalil & Dombre 2002,
//! §12.3; the recursive form of Carpentier & Mansard 2018).
//!
//! The net spatial force on body j, fⱼ = Iⱼaⱼ + vⱼ ×* Iⱼvⱼ (joint frame j, gravity as the
//! base acceleration a₀ = −g), is linear in its ten parameters πⱼ: fⱼ = Aⱼ(vⱼ, aⱼ)·πⱼ with
//! the 6×10 body regressor
//!
//!   col m:   (0, a + ω × v)
//!   col m·cₖ: (eₖ × a + vₖω − ωₖv, −eₖ × α − |ω|²eₖ + ωₖω)
//!   col Iₖₗ: (Eₖₗα + ω × Eₖₗω, 0)          (Eₖₗ the symmetric unit tensor of entry kl)
//!
//! for vⱼ = (ω, v), aⱼ = (α, a). Joint i transmits the forces of all bodies of its subtree,
//! τᵢ = Sᵢᵀ Σⱼ ⁱXⱼ* fⱼ, so the block of row i for body j is (ʲXᵢSᵢ)ᵀAⱼ when i is j or one of
//! its ancestors and zero otherwise. The algorithm is one forward pass for vⱼ, aⱼ and the
//! base-frame poses and axes ⁰Mⱼ, ⁰Sᵢ, then, for every body, Aⱼ once and a 6-vector
//! product per ancestor with Sᵢ expressed in frame j (ʲSᵢ = ⁰Mⱼ⁻¹·⁰Sᵢ): O(n·depth), no
//! RNEA call per column.
//!
//! Extras ([`ParameterLayout`]): the motor-inertia column of joint i holds q̈ᵢ in row i,
//! the viscous column q̇ᵢ, the Coulomb column sign(q̇ᵢ) (0 at rest), so that Y·π is the
//! torque of [`Robot::inverse_dynamics`] plus B·q̇ + Fc·sign(q̇).

use super::check_workspace;
use super::rnea::local_poses_unchecked;
use crate::dispatch::dispatched;
use crate::error::{check_output, check_vector, Error, Result};
use crate::model::{ParameterLayout, Robot};
use crate::spatial::{Motion, Vec3};
use crate::workspace::Workspace;
use nalgebra::DMatrix;

/// The body regressor Aⱼ(v, a) of the module docs, stored by its non-zero blocks.
struct BodyRegressor {
    /// Linear part of the mass column.
    m: Vec3,
    /// Angular and linear parts of the first-moment columns.
    h_ang: [Vec3; 3],
    h_lin: [Vec3; 3],
    /// Angular parts of the inertia columns Ixx, Ixy, Iyy, Ixz, Iyz, Izz.
    i_ang: [Vec3; 6],
}

impl BodyRegressor {
    #[inline(always)]
    fn new(v: &Motion, a: &Motion) -> Self {
        let (w, vl) = (&v.ang, &v.lin);
        let (al, ll) = (&a.ang, &a.lin);
        let m = ll + w.cross(vl);
        let ww = w.dot(w);
        let e = [Vec3::x(), Vec3::y(), Vec3::z()];
        let h_ang = [0, 1, 2].map(|k| e[k].cross(ll) + w * vl[k] - vl * w[k]);
        let h_lin = [0, 1, 2].map(|k| w * w[k] - e[k].cross(al) - e[k] * ww);
        let (wx, wy, wz) = (w.x, w.y, w.z);
        let (ax, ay, az) = (al.x, al.y, al.z);
        let i_ang = [
            Vec3::new(ax, wx * wz, -wx * wy),
            Vec3::new(ay - wx * wz, ax + wy * wz, wx * wx - wy * wy),
            Vec3::new(-wy * wz, ay, wx * wy),
            Vec3::new(az + wx * wy, wz * wz - wx * wx, ax - wy * wz),
            Vec3::new(wy * wy - wz * wz, az - wx * wy, ay + wx * wz),
            Vec3::new(wy * wz, -wx * wz, az),
        ];
        BodyRegressor {
            m,
            h_ang,
            h_lin,
            i_ang,
        }
    }

    /// sᵀ·Aⱼ, the ten entries of a row block, for a joint axis s given in frame j.
    #[inline(always)]
    fn project(&self, s: &Motion, out: &mut [f64]) {
        let out = &mut out[..10];
        out[0] = s.lin.dot(&self.m);
        for k in 0..3 {
            out[1 + k] = s.ang.dot(&self.h_ang[k]) + s.lin.dot(&self.h_lin[k]);
        }
        for k in 0..6 {
            out[4 + k] = s.ang.dot(&self.i_ang[k]);
        }
    }
}

dispatched! {
    /// The passes of [`regressor_into`] with the local poses in `ws`; `out` is n×p,
    /// row-major.
    fn regressor_passes(
        robot: &Robot,
        ws: &mut Workspace,
        qd: &[f64],
        qdd: &[f64],
        layout: ParameterLayout,
        out: &mut [f64],
    ) {
        let n = robot.n();
        let p = layout.count(n);
        let a0 = Motion::new(Vec3::zeros(), -robot.gravity);
        for (i, joint) in robot.joints.iter().enumerate() {
            let li = ws.li_m_i[i];
            let s = joint.subspace();
            let vj = s * qd[i];
            let (v, a, o) = match joint.parent {
                Some(par) => {
                    let v = li.inv_act_motion(&ws.v[par]) + vj;
                    let a = li.inv_act_motion(&ws.a[par]) + s * qdd[i] + joint.cross_s(&v, qd[i]);
                    (v, a, ws.o_m_i[par] * li)
                }
                None => (vj, li.inv_act_motion(&a0) + s * qdd[i], li),
            };
            ws.v[i] = v;
            ws.a[i] = a;
            ws.o_m_i[i] = o;
            ws.s_world[i] = joint.subspace_in(&o);
        }
        let out = &mut out[..n * p];
        out.fill(0.0);
        for (j, joint) in robot.joints.iter().enumerate() {
            let body = BodyRegressor::new(&ws.v[j], &ws.a[j]);
            let col = 10 * j;
            body.project(&joint.subspace(), &mut out[j * p + col..]);
            let oj = &ws.o_m_i[j];
            for run in robot.ancestor_runs(j) {
                for i in run {
                    let s = oj.inv_act_motion(&ws.s_world[i]);
                    body.project(&s, &mut out[i * p + col..]);
                }
            }
        }
        for i in 0..n {
            if let Some(k) = layout.motor_index(n, i) {
                out[i * p + k] = qdd[i];
            }
            if let Some((kv, kc)) = layout.friction_indices(n, i) {
                out[i * p + kv] = qd[i];
                out[i * p + kc] = if qd[i] > 0.0 {
                    1.0
                } else if qd[i] < 0.0 {
                    -1.0
                } else {
                    0.0
                };
            }
        }
    }
}

/// Fills `out` (n×p row-major, p = `layout.count(n)`) with the regressor Y(q, q̇, q̈) of the
/// module docs, so that τ = Y·π with π = [`Robot::inertial_parameters`]`(layout)`.
/// Allocates nothing.
///
/// ```
/// use robodyn::{models, ParameterLayout, Workspace, algorithms::regressor::regressor_into};
/// let puma = models::puma560();
/// // The Puma's drives have rotor inertia: their G²Jm are parameters too.
/// let layout = ParameterLayout { motor_inertia: true, friction: false };
/// let n = puma.n();
/// let p = layout.count(n);
/// let (q, qd, qdd) = ([0.1, -0.4, 0.3, 0.2, 0.5, -0.1], [0.3; 6], [-0.2; 6]);
/// let mut ws = Workspace::new(&puma);
/// let mut y = vec![0.0; n * p];
/// regressor_into(&puma, &mut ws, &q, &qd, &qdd, layout, &mut y).unwrap();
/// // Y·π is the inverse dynamics.
/// let pi = puma.inertial_parameters(layout);
/// let tau = puma.inverse_dynamics(&q, &qd, &qdd, None).unwrap();
/// for i in 0..n {
///     let yi: f64 = (0..p).map(|k| y[i * p + k] * pi[k]).sum();
///     assert!((yi - tau[i]).abs() < 1e-9 * (1.0 + tau[i].abs()));
/// }
/// ```
pub fn regressor_into(
    robot: &Robot,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    layout: ParameterLayout,
    out: &mut [f64],
) -> Result<()> {
    check_workspace(robot, ws)?;
    let n = robot.n();
    check_vector("q", q, n)?;
    check_vector("qd", qd, n)?;
    check_vector("qdd", qdd, n)?;
    let p = layout.count(n);
    if out.len() != n * p {
        return Err(out_shape_error(n, p, out.len()));
    }
    local_poses_unchecked(robot, ws, q);
    regressor_passes(robot, ws, qd, qdd, layout, out);
    check_output("regressor", out, &[("q", q), ("qd", qd), ("qdd", qdd)])
}

#[cold]
#[inline(never)]
fn out_shape_error(n: usize, p: usize, got: usize) -> Error {
    Error::shape(
        "out",
        format!("room for the {n}×{p} regressor ({} values)", n * p),
        format!("{got} values"),
    )
}

/// The regressors of the N states in the rows of the row-major N×n arrays `q`, `qd`, `qdd`,
/// into `out` (N×n×p, row-major: state k's regressor is the n×p block k), on the worker
/// threads of [`crate::threads`].
///
/// ```
/// use robodyn::{models, ParameterLayout, algorithms::regressor::regressor_batch};
/// let arm = models::two_link(1.0, 1.0, 1.0, 1.0, [0.0, 0.0]).unwrap();
/// let layout = ParameterLayout { motor_inertia: false, friction: true };
/// let p = layout.count(2);
/// let q = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5];
/// let mut y = vec![0.0; 3 * 2 * p];
/// regressor_batch(&arm, &q, &[0.5; 6], &[0.0; 6], layout, &mut y).unwrap();
/// let one = arm.regressor(&q[4..6], &[0.5; 2], &[0.0; 2], layout).unwrap();
/// assert_eq!(y[2 * 2 * p + p + 3], one[(1, 3)]);
/// ```
pub fn regressor_batch(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    layout: ParameterLayout,
    out: &mut [f64],
) -> Result<()> {
    if robot.coupled().is_some() {
        return Err(crate::model::mimic::unsupported());
    }
    let n = robot.n();
    let p = layout.count(n);
    let rows = q.len().checked_div(n).unwrap_or(0);
    for (name, x) in [("q", q), ("qd", qd), ("qdd", qdd)] {
        if x.len() != rows * n || (n > 0 && !q.len().is_multiple_of(n)) {
            return Err(Error::shape(
                name,
                format!("{rows} rows of {n} values (like q)"),
                format!("{} values", x.len()),
            ));
        }
    }
    if out.len() != rows * n * p {
        return Err(Error::shape(
            "out",
            format!(
                "room for {rows} regressors of {n}×{p} ({} values)",
                rows * n * p
            ),
            format!("{} values", out.len()),
        ));
    }
    let row = |k: usize| k * n..(k + 1) * n;
    crate::batch::run_rows(robot, rows, n * p, out, &|ws, k, o| {
        let r = row(k);
        regressor_into(robot, ws, &q[r.clone()], &qd[r.clone()], &qdd[r], layout, o)
    })
    .map_err(|(k, e)| {
        Error::invalid(
            "batch",
            "valid inputs in every row",
            format!("in row {k}: {e}"),
        )
    })?;
    if let Some(i) = out.iter().position(|x| !x.is_finite()) {
        let k = i / (n * p).max(1);
        let r = row(k);
        let inputs = [
            ("q", &q[r.clone()]),
            ("qd", &qd[r.clone()]),
            ("qdd", &qdd[r]),
        ];
        return Err(Error::invalid(
            "batch",
            "valid inputs in every row",
            format!(
                "in row {k}: {}",
                crate::error::overflow_error("regressor", &inputs)
            ),
        ));
    }
    Ok(())
}

impl Robot {
    /// The joint-torque regressor Y(q, q̇, q̈) (n × p, p = `layout.count(n)`): the torque of
    /// [`Robot::inverse_dynamics`] (plus friction B·q̇ + Fc·sign q̇ with `layout.friction`)
    /// is Y·π for π = [`Robot::inertial_parameters`]`(layout)`. See the module docs.
    pub fn regressor(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        layout: ParameterLayout,
    ) -> Result<DMatrix<f64>> {
        let n = self.n();
        let p = layout.count(n);
        let mut ws = Workspace::new(self);
        let mut rows = vec![0.0; n * p];
        regressor_into(self, &mut ws, q, qd, qdd, layout, &mut rows)?;
        check_output("regressor", &rows, &[("q", q), ("qd", qd), ("qdd", qdd)])?;
        Ok(DMatrix::from_row_slice(n, p, &rows))
    }
}
