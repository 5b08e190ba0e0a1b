//! The configuration space of a floating robot, SE(3) × ℝⁿ, and its operations: q ⊕ v
//! (the exponential map per joint), q₁ ⊖ q₀, interpolation, the neutral and random
//! configurations (Pinocchio's `integrate`, `difference`, `interpolate`, `neutral`,
//! `randomConfiguration`, `normalize`).

use super::free_joint::{self, NQ, NV};
use super::{FloatingRobot, ROOT_JOINT};
use crate::error::{check_finite, check_vector, Error, Result};
use crate::model::JointKind;

/// A small, fast, seedable generator (SplitMix64, Steele, Lea & Flood 2014): uniform
/// samples in [0, 1) for the random configurations.
pub(crate) struct SplitMix64(u64);

impl SplitMix64 {
    pub(crate) fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }
    /// A seed from the clock and a counter (different on every call).
    pub(crate) fn from_entropy() -> Self {
        use std::sync::atomic::{AtomicU64, Ordering};
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let t = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos() as u64)
            .unwrap_or(0);
        SplitMix64(t ^ COUNTER.fetch_add(0x9E37_79B9_7F4A_7C15, Ordering::Relaxed))
    }
    pub(crate) fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// That `out` has room for `len` values.
pub(crate) fn check_room(out: &[f64], len: usize) -> Result<()> {
    if out.len() == len {
        Ok(())
    } else {
        Err(Error::shape(
            "out",
            format!("room for {len} values"),
            format!("{} values", out.len()),
        ))
    }
}

impl FloatingRobot {
    fn check_q(&self, argument: &str, q: &[f64]) -> Result<()> {
        check_vector(argument, q, self.nq())?;
        free_joint::check_unit(argument, ROOT_JOINT, q)
    }

    /// q ⊕ v·dt into `out` (nq values): the base moved by its twist v held for dt,
    /// M·exp(dt·v̂), the joints by q̇·dt. The quaternion stays of unit norm.
    pub fn integrate_into(&self, q: &[f64], v: &[f64], dt: f64, out: &mut [f64]) -> Result<()> {
        self.check_q("q", q)?;
        check_vector("v", v, self.nv())?;
        check_finite("dt", &[dt])?;
        check_room(out, self.nq())?;
        free_joint::integrate(q, v, dt, out);
        for ((o, &x), &dx) in out[NQ..].iter_mut().zip(&q[NQ..]).zip(&v[NV..]) {
            *o = x + dx * dt;
        }
        crate::error::check_output("integrate", out, &[("q", q), ("v", v)])
    }

    /// q ⊕ v·dt (see [`FloatingRobot::integrate_into`]).
    pub fn integrate(&self, q: &[f64], v: &[f64], dt: f64) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.nq()];
        self.integrate_into(q, v, dt, &mut out)?;
        Ok(out)
    }

    /// The velocity v (nv values) with q0 ⊕ v = q1: log(M₀⁻¹M₁) for the base (the
    /// shortest rotation), q1 − q0 for the joints.
    pub fn difference_into(&self, q0: &[f64], q1: &[f64], out: &mut [f64]) -> Result<()> {
        self.check_q("q0", q0)?;
        self.check_q("q1", q1)?;
        check_room(out, self.nv())?;
        free_joint::difference(q0, q1, out);
        for ((o, &a), &b) in out[NV..].iter_mut().zip(&q0[NQ..]).zip(&q1[NQ..]) {
            *o = b - a;
        }
        Ok(())
    }

    /// q1 ⊖ q0 (see [`FloatingRobot::difference_into`]).
    pub fn difference(&self, q0: &[f64], q1: &[f64]) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.nv()];
        self.difference_into(q0, q1, &mut out)?;
        Ok(out)
    }

    /// q0 ⊕ t·(q1 ⊖ q0): the geodesic from q0 (t = 0) to q1 (t = 1).
    pub fn interpolate(&self, q0: &[f64], q1: &[f64], t: f64) -> Result<Vec<f64>> {
        check_finite("t", &[t])?;
        let d = self.difference(q0, q1)?;
        self.integrate(q0, &d, t)
    }

    /// The neutral configuration: the base at the world origin, unrotated; joints at 0.
    pub fn neutral(&self) -> Vec<f64> {
        let mut q = vec![0.0; self.nq()];
        q[..NQ].copy_from_slice(&free_joint::NEUTRAL);
        q
    }

    /// `q` with its quaternion scaled to unit norm (an error for a zero or non-finite one).
    pub fn normalize(&self, q: &[f64]) -> Result<Vec<f64>> {
        check_vector("q", q, self.nq())?;
        let norm = q[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
        if !(norm > 1e-12) {
            return Err(Error::invalid(
                "q",
                format!("a nonzero quaternion for joint {ROOT_JOINT:?}"),
                format!("norm {norm}"),
            ));
        }
        let mut out = q.to_vec();
        free_joint::normalize(&mut out);
        Ok(out)
    }

    /// A random configuration: the base uniform in the box [−1, 1]³ m with a uniformly
    /// random orientation, each joint uniform within its limits (a revolute joint without
    /// finite limits (or with limits of 10¹⁰ and more) in [−π, π], a prismatic one in [−1, 1] m). `seed` makes it repeatable.
    pub fn random_configuration(&self, seed: Option<u64>) -> Vec<f64> {
        let mut rng = seed.map_or_else(SplitMix64::from_entropy, SplitMix64::new);
        let mut q = vec![0.0; self.nq()];
        let mut u = [0.0; 7];
        u.iter_mut().for_each(|x| *x = rng.next_f64());
        free_joint::from_uniform(&u, -1.0, 1.0, &mut q[..NQ]);
        for (x, j) in q[NQ..].iter_mut().zip(self.tree.joints()) {
            let (lo, hi) = (j.limits.lower, j.limits.upper);
            // Limits of 1e10 and beyond stand for none (some files write ±1e16).
            let (lo, hi) = if lo.abs() < 1e10 && hi.abs() < 1e10 && lo <= hi {
                (lo, hi)
            } else {
                match j.kind {
                    JointKind::Revolute => (-std::f64::consts::PI, std::f64::consts::PI),
                    _ => (-1.0, 1.0),
                }
            };
            *x = lo + (hi - lo) * rng.next_f64();
        }
        q
    }
}
