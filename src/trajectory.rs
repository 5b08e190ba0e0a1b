//! Joint-space trajectories: quintic polynomials, trapezoidal velocity profiles and
//! via-point sequences. Every trajectory holds its end points outside [0, duration].

use crate::error::{check_finite, Error, Result};

/// A joint-space reference q_d(t) with its first two derivatives. Built by
/// [`Trajectory::quintic`], [`Trajectory::trapezoidal`] and [`Trajectory::via_points`],
/// which validate their arguments (the variants cannot be built directly).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Trajectory {
    /// q(t) = q₀ + (q₁ − q₀)·s(t/T) with s(τ) = 10τ³ − 15τ⁴ + 6τ⁵: zero velocity and
    /// acceleration at both ends.
    #[non_exhaustive]
    Quintic {
        q0: Vec<f64>,
        q1: Vec<f64>,
        duration: f64,
    },
    /// Constant acceleration for `blend`, constant velocity, constant deceleration for
    /// `blend` (a linear segment with parabolic blends); 0 < blend ≤ duration/2.
    #[non_exhaustive]
    Trapezoidal {
        q0: Vec<f64>,
        q1: Vec<f64>,
        duration: f64,
        blend: f64,
    },
    /// Quintic segments through `points` at `times`, with velocities at interior points
    /// from the average of the neighbouring slopes (zero at the ends) and zero accelerations.
    #[non_exhaustive]
    ViaPoints {
        points: Vec<Vec<f64>>,
        times: Vec<f64>,
        velocities: Vec<Vec<f64>>,
    },
}

fn check_pair(q0: &[f64], q1: &[f64], duration: f64) -> Result<()> {
    check_finite("q0", q0)?;
    check_finite("q1", q1)?;
    if q0.len() != q1.len() {
        return Err(Error::shape(
            "q1",
            format!("{} values like q0", q0.len()),
            format!("{} values", q1.len()),
        ));
    }
    if !(duration.is_finite() && duration > 0.0) {
        return Err(Error::invalid("duration", "a finite number > 0", duration));
    }
    for (a, b) in q0.iter().zip(q1) {
        check_span(b - a, duration, 0.0, 0.0)?;
    }
    Ok(())
}

/// Checks that a move of `distance` over `h` (with end velocities v0, v1) has finite
/// velocities and accelerations: |q̈| ≤ 10(|Δq|/h² + (|v0| + |v1|)/h) for the quintic
/// and trapezoidal profiles.
fn check_span(distance: f64, h: f64, v0: f64, v1: f64) -> Result<()> {
    if !distance.is_finite() {
        return Err(Error::invalid(
            "q1",
            "end points whose difference is a finite number",
            distance,
        ));
    }
    let bound = 10.0 * (distance.abs() / (h * h) + (v0.abs() + v1.abs()) / h);
    if !bound.is_finite() {
        return Err(Error::invalid(
            "duration",
            "a time long enough for finite velocities and accelerations",
            format!("{h:e} s for a move of {distance:e}"),
        ));
    }
    Ok(())
}

/// Quintic Hermite segment from (p0, v0, a0 = 0) to (p1, v1, a1 = 0) over `h`, at local time `s`.
fn hermite5(p0: f64, v0: f64, p1: f64, v1: f64, h: f64, s: f64) -> (f64, f64, f64) {
    let u = (s / h).clamp(0.0, 1.0);
    let (u2, u3, u4, u5) = (u * u, u * u * u, u * u * u * u, u * u * u * u * u);
    let h00 = 1.0 - 10.0 * u3 + 15.0 * u4 - 6.0 * u5;
    let h10 = u - 6.0 * u3 + 8.0 * u4 - 3.0 * u5;
    let h01 = 10.0 * u3 - 15.0 * u4 + 6.0 * u5;
    let h11 = -4.0 * u3 + 7.0 * u4 - 3.0 * u5;
    let d00 = -30.0 * u2 + 60.0 * u3 - 30.0 * u4;
    let d10 = 1.0 - 18.0 * u2 + 32.0 * u3 - 15.0 * u4;
    let d11 = -12.0 * u2 + 28.0 * u3 - 15.0 * u4;
    let dd00 = -60.0 * u + 180.0 * u2 - 120.0 * u3;
    let dd10 = -36.0 * u + 96.0 * u2 - 60.0 * u3;
    let dd11 = -24.0 * u + 84.0 * u2 - 60.0 * u3;
    let q = h00 * p0 + h10 * h * v0 + h01 * p1 + h11 * h * v1;
    let qd = (d00 * p0 + d10 * h * v0 - d00 * p1 + d11 * h * v1) / h;
    let qdd = (dd00 * p0 + dd10 * h * v0 - dd00 * p1 + dd11 * h * v1) / (h * h);
    (q, qd, qdd)
}

impl Trajectory {
    pub fn quintic(q0: &[f64], q1: &[f64], duration: f64) -> Result<Self> {
        check_pair(q0, q1, duration)?;
        Ok(Trajectory::Quintic {
            q0: q0.to_vec(),
            q1: q1.to_vec(),
            duration,
        })
    }

    pub fn trapezoidal(q0: &[f64], q1: &[f64], duration: f64, blend: f64) -> Result<Self> {
        check_pair(q0, q1, duration)?;
        if !(blend > 0.0 && blend <= duration / 2.0) {
            return Err(Error::invalid(
                "blend",
                format!("a blend time in (0, duration/2] = (0, {}]", duration / 2.0),
                blend,
            ));
        }
        for (a, b) in q0.iter().zip(q1) {
            // v = Δq/(T − t_b), a = v/t_b.
            let v = (b - a) / (duration - blend);
            if !(v / blend).is_finite() {
                return Err(Error::invalid(
                    "blend",
                    "a blend long enough for a finite acceleration",
                    blend,
                ));
            }
        }
        Ok(Trajectory::Trapezoidal {
            q0: q0.to_vec(),
            q1: q1.to_vec(),
            duration,
            blend,
        })
    }

    pub fn via_points(points: &[Vec<f64>], times: &[f64]) -> Result<Self> {
        if points.len() < 2 || points.len() != times.len() {
            return Err(Error::shape(
                "times",
                format!("one time per point, at least two ({} points)", points.len()),
                format!("{} times", times.len()),
            ));
        }
        let n = points[0].len();
        for (k, p) in points.iter().enumerate() {
            if p.len() != n {
                return Err(Error::shape(
                    "points",
                    format!("{n} values per point"),
                    format!("{} at point {k}", p.len()),
                ));
            }
            check_finite("points", p)?;
        }
        check_finite("times", times)?;
        if times.windows(2).any(|w| w[1] <= w[0]) {
            return Err(Error::invalid(
                "times",
                "strictly increasing times",
                format!("{times:?}"),
            ));
        }
        let m = points.len();
        let velocities: Vec<Vec<f64>> = (0..m)
            .map(|k| {
                if k == 0 || k == m - 1 {
                    vec![0.0; n]
                } else {
                    (0..n)
                        .map(|j| {
                            let s0 = (points[k][j] - points[k - 1][j]) / (times[k] - times[k - 1]);
                            let s1 = (points[k + 1][j] - points[k][j]) / (times[k + 1] - times[k]);
                            if s0 * s1 <= 0.0 {
                                0.0
                            } else {
                                0.5 * (s0 + s1)
                            }
                        })
                        .collect()
                }
            })
            .collect();
        for k in 0..m - 1 {
            let h = times[k + 1] - times[k];
            for j in 0..n {
                let d = points[k + 1][j] - points[k][j];
                check_span(d, h, velocities[k][j], velocities[k + 1][j]).map_err(|e| match e {
                    Error::InvalidParameter { expected, got, .. } => Error::InvalidParameter {
                        argument: format!("points/times (segment {k})"),
                        expected,
                        got,
                    },
                    e => e,
                })?;
            }
        }
        Ok(Trajectory::ViaPoints {
            points: points.to_vec(),
            times: times.to_vec(),
            velocities,
        })
    }

    /// Number of joints.
    pub fn n(&self) -> usize {
        match self {
            Trajectory::Quintic { q0, .. } | Trajectory::Trapezoidal { q0, .. } => q0.len(),
            Trajectory::ViaPoints { points, .. } => points[0].len(),
        }
    }

    /// Time at which the trajectory reaches its end.
    pub fn duration(&self) -> f64 {
        match self {
            Trajectory::Quintic { duration, .. } | Trajectory::Trapezoidal { duration, .. } => {
                *duration
            }
            Trajectory::ViaPoints { times, .. } => times[times.len() - 1],
        }
    }

    /// Writes q_d(t), q̇_d(t), q̈_d(t) into slices of n values each.
    pub fn sample_into(
        &self,
        t: f64,
        q: &mut [f64],
        qd: &mut [f64],
        qdd: &mut [f64],
    ) -> Result<()> {
        let n = self.n();
        for (name, len) in [("q", q.len()), ("qd", qd.len()), ("qdd", qdd.len())] {
            if len != n {
                return Err(Error::shape(
                    name,
                    format!("{n} values (one per joint)"),
                    format!("{len} values"),
                ));
            }
        }
        if t.is_nan() {
            return Err(Error::invalid("t", "a time (not NaN)", t));
        }
        match self {
            Trajectory::Quintic { q0, q1, duration } => {
                let tau = (t / duration).clamp(0.0, 1.0);
                let inside = t > 0.0 && t < *duration;
                let s = tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
                let ds = if inside {
                    30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / duration
                } else {
                    0.0
                };
                let dds = if inside {
                    60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (duration * duration)
                } else {
                    0.0
                };
                for j in 0..q0.len() {
                    let d = q1[j] - q0[j];
                    q[j] = q0[j] + d * s;
                    qd[j] = d * ds;
                    qdd[j] = d * dds;
                }
            }
            Trajectory::Trapezoidal {
                q0,
                q1,
                duration,
                blend,
            } => {
                let (tf, tb) = (*duration, *blend);
                for j in 0..q0.len() {
                    let d = q1[j] - q0[j];
                    let v = d / (tf - tb);
                    let a = v / tb;
                    let (p, pv, pa) = if t <= 0.0 {
                        (0.0, 0.0, 0.0)
                    } else if t < tb {
                        (0.5 * a * t * t, a * t, a)
                    } else if t <= tf - tb {
                        (0.5 * a * tb * tb + v * (t - tb), v, 0.0)
                    } else if t < tf {
                        let r = tf - t;
                        (d - 0.5 * a * r * r, a * r, -a)
                    } else {
                        (d, 0.0, 0.0)
                    };
                    q[j] = q0[j] + p;
                    qd[j] = pv;
                    qdd[j] = pa;
                }
            }
            Trajectory::ViaPoints {
                points,
                times,
                velocities,
            } => {
                let m = times.len();
                let k = if t <= times[0] {
                    0
                } else if t >= times[m - 1] {
                    m - 2
                } else {
                    times.partition_point(|x| *x <= t) - 1
                };
                let h = times[k + 1] - times[k];
                let inside = t > times[0] && t < times[m - 1];
                for j in 0..points[0].len() {
                    let (p, v, a) = hermite5(
                        points[k][j],
                        velocities[k][j],
                        points[k + 1][j],
                        velocities[k + 1][j],
                        h,
                        t - times[k],
                    );
                    q[j] = p;
                    qd[j] = if inside { v } else { 0.0 };
                    qdd[j] = if inside { a } else { 0.0 };
                }
            }
        }
        Ok(())
    }
}

/// A straight line in task space between two poses of the tool, with quintic time
/// scaling s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, τ = t/T (zero velocity and acceleration at both
/// ends): the position moves along the segment, p(t) = p₀ + s (p₁ − p₀), and the
/// orientation along the shortest great arc of the unit quaternions (slerp, Shoemake 1985),
/// R(t) = R₀ exp(s ω̂), ω = log(R₀ᵀ R₁), |ω| ≤ π. In the base frame, with rows [v; ω] as in
/// the geometric Jacobian:
///
/// ```text
/// v = ṡ (p₁ − p₀),  ω = ṡ R₀ ω,  a = s̈ (p₁ − p₀),  α = s̈ R₀ ω
/// ```
///
/// (the rotation axis R₀ω is fixed in the base frame, so α = ω̇ and a = p̈).
///
/// ```
/// use robodyn::{Pose, trajectory::CartesianTrajectory};
/// let a = Pose::translation(0.5, 0.0, 0.3);
/// let b = Pose::translation(0.5, 0.2, 0.3) * Pose::rot_z(1.0);
/// let line = CartesianTrajectory::new(&a, &b, 2.0).unwrap();
/// let (pose, twist, _) = line.sample(1.0).unwrap();
/// // Halfway in time and, by symmetry of the quintic, halfway along the line and the arc.
/// assert!((pose.trans.y - 0.1).abs() < 1e-15);
/// assert!((twist[5] - 1.0 * 30.0 / 16.0 / 2.0).abs() < 1e-12); // ṡ(½) = 30/16 / T
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CartesianTrajectory {
    start: crate::spatial::Pose,
    end: crate::spatial::Pose,
    duration: f64,
    /// log(R₀ᵀ R₁), in the start frame's axes.
    omega: crate::spatial::Vec3,
}

impl CartesianTrajectory {
    /// The line from `start` to `end` (poses in the base frame) in `duration` seconds.
    pub fn new(
        start: &crate::spatial::Pose,
        end: &crate::spatial::Pose,
        duration: f64,
    ) -> Result<Self> {
        for (name, p) in [("start", start), ("end", end)] {
            crate::model::builder::check_pose(name, p)?;
        }
        if !(duration.is_finite() && duration > 0.0) {
            return Err(Error::invalid("duration", "a finite number > 0", duration));
        }
        let d = end.trans - start.trans;
        for k in 0..3 {
            check_span(d[k], duration, 0.0, 0.0)?;
        }
        let omega =
            crate::algorithms::inverse_kinematics::rotation_log(&(start.rot.transpose() * end.rot));
        Ok(CartesianTrajectory {
            start: *start,
            end: *end,
            duration,
            omega,
        })
    }

    /// The start pose.
    pub fn start(&self) -> &crate::spatial::Pose {
        &self.start
    }
    /// The end pose.
    pub fn end(&self) -> &crate::spatial::Pose {
        &self.end
    }
    /// Time at which the line reaches its end (it holds the end pose after, and the start
    /// pose before 0).
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// The pose, the twist [v; ω] and the acceleration [a; α] at time `t` (base frame).
    pub fn sample(
        &self,
        t: f64,
    ) -> Result<(
        crate::spatial::Pose,
        nalgebra::Vector6<f64>,
        nalgebra::Vector6<f64>,
    )> {
        if t.is_nan() {
            return Err(Error::invalid("t", "a time (not NaN)", t));
        }
        let h = self.duration;
        let tau = (t / h).clamp(0.0, 1.0);
        let inside = t > 0.0 && t < h;
        let s = tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
        let (ds, dds) = if inside {
            (
                30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / h,
                60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (h * h),
            )
        } else {
            (0.0, 0.0)
        };
        let d = self.end.trans - self.start.trans;
        let angle = self.omega.norm();
        let rot = if tau >= 1.0 {
            self.end.rot
        } else if angle > 0.0 {
            self.start.rot * crate::spatial::axis_angle(&(self.omega / angle), s * angle)
        } else {
            self.start.rot
        };
        let trans = if tau >= 1.0 {
            self.end.trans
        } else {
            self.start.trans + d * s
        };
        let w = self.start.rot * self.omega;
        let mut twist = nalgebra::Vector6::zeros();
        let mut acc = nalgebra::Vector6::zeros();
        twist.fixed_rows_mut::<3>(0).copy_from(&(d * ds));
        twist.fixed_rows_mut::<3>(3).copy_from(&(w * ds));
        acc.fixed_rows_mut::<3>(0).copy_from(&(d * dds));
        acc.fixed_rows_mut::<3>(3).copy_from(&(w * dds));
        Ok((crate::spatial::Pose::new(rot, trans), twist, acc))
    }
}
