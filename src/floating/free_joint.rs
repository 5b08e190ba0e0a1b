//! The free joint: six degrees of freedom between the world and a floating base.
//!
//! Its configuration is a rigid transform M ∈ SE(3), stored as q = [x, y, z, qx, qy, qz, qw]
//! (the base frame's origin in the world, then the unit quaternion of its orientation, scalar
//! last), and its velocity is the base's twist in its own frame, v = [v; ω] (linear first),
//! the conventions of Pinocchio's `JointModelFreeFlyer`. Its motion subspace is the identity
//! in the base frame (S = 1₆, so Ṡ = 0), and the configuration moves on the group:
//! q ⊕ v = M·exp(v̂) (Murray, Li & Sastry 1994, §2.4; Solà, Deray & Atchuthan 2018).

use crate::error::{Error, Result};
use crate::scalar::Real;
use crate::spatial::{skew, Force, ForceT, Mat3, Motion, MotionT, Pose, PoseT, Vec3};
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

/// Configuration coordinates of the free joint.
pub const NQ: usize = 7;
/// Velocity coordinates of the free joint.
pub const NV: usize = 6;

/// How far from unit norm a quaternion may be before it is refused.
pub const UNIT_TOLERANCE: f64 = 1e-6;

/// The quaternion of q[3..7] (x, y, z, w), as given.
#[inline]
fn quaternion(q: &[f64]) -> Quaternion<f64> {
    Quaternion::new(q[6], q[3], q[4], q[5])
}

/// That q[3..7] is a unit quaternion (within [`UNIT_TOLERANCE`]); the error names the
/// argument and the joint.
pub fn check_unit(argument: &str, joint: &str, q: &[f64]) -> Result<()> {
    let norm = quaternion(q).norm();
    if (norm - 1.0).abs() <= UNIT_TOLERANCE {
        Ok(())
    } else {
        Err(Error::invalid(
            argument,
            format!("a unit quaternion [qx, qy, qz, qw] for joint {joint:?} (norm 1 within {UNIT_TOLERANCE:e})"),
            format!("norm {norm}"),
        ))
    }
}

/// M(q): the base frame in the world.
#[inline]
pub fn pose(q: &[f64]) -> Pose {
    let r = UnitQuaternion::new_unchecked(quaternion(q)).to_rotation_matrix();
    Pose::new(*r.matrix(), Vec3::new(q[0], q[1], q[2]))
}

/// M(q) in any scalar (one state, or four in lanes): the rotation of the quaternion
/// (x, y, z, w) = q[3..7] formed as [`pose`] forms it, R = (w² + x² − y² − z², 2(xy − wz), …).
#[inline(always)]
pub(crate) fn pose_of<T: Real>(q: &[T]) -> PoseT<T> {
    let (x, y, z, w) = (q[3], q[4], q[5], q[6]);
    let (ww, xx, yy, zz) = (w * w, x * x, y * y, z * z);
    let two = |a: T, b: T| a * b * 2.0;
    let (xy, wz, wy, xz, yz, wx) = (
        two(x, y),
        two(w, z),
        two(w, y),
        two(x, z),
        two(y, z),
        two(w, x),
    );
    let rot = Matrix3::new(
        ww + xx - yy - zz,
        xy - wz,
        wy + xz,
        wz + xy,
        ww - xx + yy - zz,
        yz - wx,
        xz - wy,
        wx + yz,
        ww - xx - yy + zz,
    );
    PoseT::new(rot, Vector3::new(q[0], q[1], q[2]))
}

/// [`motion`] in any scalar.
#[inline(always)]
pub(crate) fn motion_of<T: Real>(v: &[T]) -> MotionT<T> {
    MotionT::new(
        Vector3::new(v[3], v[4], v[5]),
        Vector3::new(v[0], v[1], v[2]),
    )
}

/// [`write_force`] in any scalar.
#[inline(always)]
pub(crate) fn write_force_of<T: Real>(f: &ForceT<T>, out: &mut [T]) {
    let out = &mut out[..NV];
    out[..3].copy_from_slice(f.lin.as_slice());
    out[3..].copy_from_slice(f.ang.as_slice());
}

/// The twist v = [v; ω] (linear first) as a spatial motion.
#[inline]
pub fn motion(v: &[f64]) -> Motion {
    motion_of(v)
}

/// Writes a wrench as [f; n] (linear first), the free joint's generalized force.
#[inline]
pub fn write_force(f: &Force, out: &mut [f64]) {
    write_force_of(f, out)
}

/// The left Jacobian of SO(3) and the coefficients (a, b) with V = 1 + a·[ω]ₓ + b·[ω]ₓ²,
/// a = (1 − cos θ)/θ², b = (θ − sin θ)/θ³ (series near θ = 0).
fn v_coefficients(theta: f64) -> (f64, f64) {
    let t2 = theta * theta;
    if theta < 1e-4 {
        (0.5 - t2 / 24.0, 1.0 / 6.0 - t2 / 120.0)
    } else {
        let (s, c) = theta.sin_cos();
        ((1.0 - c) / t2, (theta - s) / (t2 * theta))
    }
}

/// exp(ω̂) as a unit quaternion: (cos θ/2, sin(θ/2)·ω/θ).
fn exp_quaternion(w: &Vec3) -> UnitQuaternion<f64> {
    let theta = w.norm();
    let half = 0.5 * theta;
    // sin(θ/2)/θ, with its series near 0.
    let k = if theta < 1e-4 {
        0.5 - theta * theta / 48.0
    } else {
        half.sin() / theta
    };
    UnitQuaternion::new_unchecked(Quaternion::new(half.cos(), k * w.x, k * w.y, k * w.z))
}

/// out = q ⊕ v·dt: the base moved by the twist v, held for dt in its own frame,
/// M' = M·exp(dt·v̂); the quaternion is renormalised and kept on q's hemisphere.
pub fn integrate(q: &[f64], v: &[f64], dt: f64, out: &mut [f64]) {
    let m = pose(q);
    let lin = Vec3::new(v[0], v[1], v[2]) * dt;
    let w = Vec3::new(v[3], v[4], v[5]) * dt;
    let (a, b) = v_coefficients(w.norm());
    let wx = skew(&w);
    let step = lin + a * wx * lin + b * wx * (wx * lin);
    let p = m.trans + m.rot * step;
    let q0 = quaternion(q);
    let mut q1 = q0 * exp_quaternion(&w).into_inner();
    if q1.coords.dot(&q0.coords) < 0.0 {
        q1 = -q1;
    }
    let q1 = q1 / q1.norm();
    out[..3].copy_from_slice(p.as_slice());
    out[3..7].copy_from_slice(&[q1.i, q1.j, q1.k, q1.w]);
}

/// The twist v with q0 ⊕ v = q1: v = log(M₀⁻¹M₁), the shortest rotation (θ ≤ π).
pub fn difference(q0: &[f64], q1: &[f64], out: &mut [f64]) {
    let (m0, m1) = (pose(q0), pose(q1));
    let rel = quaternion(q0).conjugate() * quaternion(q1);
    let rel = rel / rel.norm();
    let (s, w) = (rel.imag(), rel.w);
    let sn = s.norm();
    // θ = 2·atan2(|s|, |w|) ∈ [0, π], the axis along s (flipped with the hemisphere).
    let sign = if w < 0.0 { -1.0 } else { 1.0 };
    let theta = 2.0 * sn.atan2(w.abs());
    let omega = if sn < 1e-12 {
        // θ ≈ 2|s|: ω ≈ 2 s (sign of w).
        2.0 * sign * s
    } else {
        (sign * theta / sn) * s
    };
    let p = m0.rot.transpose() * (m1.trans - m0.trans);
    out[..3].copy_from_slice((v_inverse(&omega) * p).as_slice());
    out[3..6].copy_from_slice(omega.as_slice());
}

/// V(ω)⁻¹ = 1 − ½[ω]ₓ + c·[ω]ₓ², c = (1 − θ sin θ / (2(1 − cos θ)))/θ² (series near 0).
fn v_inverse(w: &Vec3) -> Mat3 {
    let theta = w.norm();
    let t2 = theta * theta;
    let c = if theta < 1e-3 {
        1.0 / 12.0 + t2 / 720.0
    } else {
        let (s, co) = theta.sin_cos();
        (1.0 - theta * s / (2.0 * (1.0 - co))) / t2
    };
    let wx = skew(w);
    Mat3::identity() - 0.5 * wx + c * wx * wx
}

/// The neutral configuration: the base at the world origin, unrotated.
pub const NEUTRAL: [f64; NQ] = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];

/// q with its quaternion scaled to unit norm.
pub fn normalize(q: &mut [f64]) {
    let n = quaternion(q).norm();
    for x in &mut q[3..7] {
        *x /= n;
    }
}

/// A configuration from uniform samples u (seven values in [0, 1)): the position uniform in
/// the box [lower, upper]³, the orientation uniform on SO(3) (Shoemake 1992).
pub fn from_uniform(u: &[f64; 7], lower: f64, upper: f64, out: &mut [f64]) {
    for k in 0..3 {
        out[k] = lower + (upper - lower) * u[k];
    }
    let (a, b, c) = (u[3], u[4], u[5]);
    let tau = std::f64::consts::TAU;
    let (r1, r2) = ((1.0 - a).sqrt(), a.sqrt());
    let (s1, c1) = (tau * b).sin_cos();
    let (s2, c2) = (tau * c).sin_cos();
    out[3..7].copy_from_slice(&[r1 * s1, r1 * c1, r2 * s2, r2 * c2]);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> [f64; 7] {
        let mut q = [0.3, -0.2, 0.5, 0.1, -0.7, 0.2, 0.6];
        normalize(&mut q);
        q
    }

    #[test]
    fn difference_inverts_integrate() {
        let q0 = sample();
        for v in [
            [0.1, 0.2, -0.3, 0.4, -0.5, 0.6],
            [1.0, 0.0, 0.0, 0.0, 0.0, 1e-9],
            [0.0, 2.0, 0.0, 3.0, 0.0, 0.0],
        ] {
            let mut q1 = [0.0; 7];
            integrate(&q0, &v, 1.0, &mut q1);
            let mut back = [0.0; 6];
            difference(&q0, &q1, &mut back);
            for k in 0..6 {
                assert!((back[k] - v[k]).abs() < 1e-12, "{back:?} vs {v:?}");
            }
        }
    }

    #[test]
    fn a_pure_translation_moves_along_the_rotated_axes() {
        let q0 = sample();
        let mut q1 = [0.0; 7];
        integrate(&q0, &[1.0, 2.0, 3.0, 0.0, 0.0, 0.0], 0.5, &mut q1);
        let m0 = pose(&q0);
        let expect = m0.trans + m0.rot * Vec3::new(0.5, 1.0, 1.5);
        assert!((Vec3::new(q1[0], q1[1], q1[2]) - expect).norm() < 1e-14);
        assert!((pose(&q1).rot - m0.rot).amax() < 1e-14);
    }

    #[test]
    fn a_quaternion_off_unit_norm_is_refused_naming_the_joint() {
        let mut q = sample();
        q[6] *= 1.01;
        let e = check_unit("q", "root_joint", &q).unwrap_err().to_string();
        assert!(e.contains("root_joint") && e.contains("q"), "{e}");
    }
}

/// The Jacobians of q' = q ⊕ u (u = [ρ; φ], a twist held for unit time) in the tangent
/// spaces, δq' = J_q δq + J_u δu (Pinocchio's `dIntegrate`): J_q = Ad(exp û)⁻¹ and J_u the
/// right Jacobian of SE(3), J_r(u) = J_l(−u), with J_l = [[J, Q(ρ, φ)], [0, J]] in
/// [linear; angular] order, J the left Jacobian of SO(3) and Q the coupling of Barfoot &
/// Furgale (2014), eq. 102.
pub fn integrate_jacobians(u: &[f64]) -> (nalgebra::Matrix6<f64>, nalgebra::Matrix6<f64>) {
    let rho = Vec3::new(u[0], u[1], u[2]);
    let phi = Vec3::new(u[3], u[4], u[5]);
    let theta = phi.norm();
    let (a, b) = v_coefficients(theta);
    let px = skew(&phi);
    // exp(û) = (R, t), R = exp([φ]ₓ), t = J_l(φ) ρ.
    let jl = Mat3::identity() + a * px + b * px * px;
    let r = *exp_quaternion(&phi).to_rotation_matrix().matrix();
    let t = jl * rho;
    let mut jq = nalgebra::Matrix6::zeros();
    let rt = r.transpose();
    jq.fixed_view_mut::<3, 3>(0, 0).copy_from(&rt);
    jq.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-rt * skew(&t)));
    jq.fixed_view_mut::<3, 3>(3, 3).copy_from(&rt);
    // J_r(u) = J_l(−u): the SO(3) block J_l(−φ) and Q(−ρ, −φ).
    let jr = Mat3::identity() - a * px + b * px * px;
    let (c1, c2, c3) = if theta < 0.05 {
        let t2 = theta * theta;
        (
            1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0,
            1.0 / 24.0 - t2 / 720.0 + t2 * t2 / 40320.0,
            1.0 / 120.0 - t2 / 2520.0 + t2 * t2 / 120960.0,
        )
    } else {
        let (s, c) = theta.sin_cos();
        let t2 = theta * theta;
        (
            (theta - s) / (t2 * theta),
            (t2 + 2.0 * c - 2.0) / (2.0 * t2 * t2),
            (2.0 * theta - 3.0 * s + theta * c) / (2.0 * t2 * t2 * theta),
        )
    };
    let (p, r_) = (-px, -skew(&rho));
    let q = 0.5 * r_
        + c1 * (p * r_ + r_ * p + p * r_ * p)
        + c2 * (p * p * r_ + r_ * p * p - 3.0 * p * r_ * p)
        + c3 * (p * r_ * p * p + p * p * r_ * p);
    let mut ju = nalgebra::Matrix6::zeros();
    ju.fixed_view_mut::<3, 3>(0, 0).copy_from(&jr);
    ju.fixed_view_mut::<3, 3>(0, 3).copy_from(&q);
    ju.fixed_view_mut::<3, 3>(3, 3).copy_from(&jr);
    (jq, ju)
}

#[cfg(test)]
mod integrate_jacobian_tests {
    use super::*;

    /// δ of q ⊕ u against central differences: difference(q', q ⊕ ε eₖ ⊕ u) and
    /// difference(q', q ⊕ (u + ε eₖ)), for small, moderate and large rotations.
    #[test]
    fn integrate_jacobians_agree_with_differences() {
        let q = {
            let mut q = [0.3, -0.2, 0.5, 0.1, -0.4, 0.3, 0.8];
            normalize(&mut q);
            q
        };
        for scale in [1e-4, 0.03, 0.7, 2.5] {
            let u: Vec<f64> = [0.4, -0.3, 0.2, 0.5, 0.9, -0.6]
                .iter()
                .map(|x| x * scale)
                .collect();
            let (jq, ju) = integrate_jacobians(&u);
            let mut q1 = [0.0; NQ];
            integrate(&q, &u, 1.0, &mut q1);
            let h = 1e-6;
            for k in 0..NV {
                let mut e = [0.0; NV];
                let (mut dq, mut du) = ([0.0; NV], [0.0; NV]);
                for sign in [1.0, -1.0] {
                    e[k] = sign * h;
                    let (mut qe, mut a, mut d) = ([0.0; NQ], [0.0; NQ], [0.0; NV]);
                    integrate(&q, &e, 1.0, &mut qe);
                    integrate(&qe, &u, 1.0, &mut a);
                    difference(&q1, &a, &mut d);
                    for i in 0..NV {
                        dq[i] += sign * d[i] / (2.0 * h);
                    }
                    let ue: Vec<f64> = u.iter().zip(&e).map(|(x, y)| x + y).collect();
                    integrate(&q, &ue, 1.0, &mut a);
                    difference(&q1, &a, &mut d);
                    for i in 0..NV {
                        du[i] += sign * d[i] / (2.0 * h);
                    }
                }
                for i in 0..NV {
                    assert!((jq[(i, k)] - dq[i]).abs() < 1e-8, "J_q {scale} ({i}, {k})");
                    assert!((ju[(i, k)] - du[i]).abs() < 1e-8, "J_u {scale} ({i}, {k})");
                }
            }
        }
    }
}
