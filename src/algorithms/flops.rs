//! Floating-point operation counts of the kernels, taken with a counting scalar.
//!
//! [`Counted`] is an `f64` that adds one to a per-thread counter for every addition,
//! subtraction, multiplication and division it takes part in (two for a multiply-add;
//! negation is a sign flip and not counted). Running a kernel, generic over [`Real`], with
//! it counts the operations its source performs for one state, the sines and cosines of
//! the joint angles (the polynomial of [`crate::spatial::sin_cos_reduced`]) included; a
//! four-state call performs the same operations on four lanes.
//!
//! `cargo test --release --lib flop_counts -- --nocapture` prints the counts for the
//! built-in Panda and, with `ROBODYN_URDF_DIR` set, for the benchmarks' URDF robots.

use super::aba::aba_of;
use super::crba::crba_of;
use super::rnea::{local_poses_of, rnea_backward, rnea_forward};
use crate::model::{JointKind, Robot, RobotBuilder};
use crate::scalar::Real;
use crate::spatial::{ArticulatedInertiaT, ForceT, InertiaT, MotionT, PoseT, SinCosLanes};
use crate::spatial::{Inertia, Pose};
use crate::workspace::Workspace;
use std::cell::Cell;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

thread_local! {
    static FLOPS: Cell<u64> = const { Cell::new(0) };
}

fn tally(k: u64) {
    FLOPS.with(|c| c.set(c.get() + k));
}

/// The operations counted on this thread since the last call (and the counter reset).
fn take() -> u64 {
    FLOPS.with(|c| c.replace(0))
}

/// An `f64` that counts the operations it takes part in.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Counted(f64);

macro_rules! counted_op {
    ($tr:ident, $f:ident, $op:tt, $atr:ident, $af:ident) => {
        impl $tr for Counted {
            type Output = Counted;
            fn $f(self, o: Counted) -> Counted {
                tally(1);
                Counted(self.0 $op o.0)
            }
        }
        impl $tr<f64> for Counted {
            type Output = Counted;
            fn $f(self, o: f64) -> Counted {
                tally(1);
                Counted(self.0 $op o)
            }
        }
        impl $atr for Counted {
            fn $af(&mut self, o: Counted) {
                *self = *self $op o;
            }
        }
    };
}
counted_op!(Add, add, +, AddAssign, add_assign);
counted_op!(Sub, sub, -, SubAssign, sub_assign);
counted_op!(Mul, mul, *, MulAssign, mul_assign);
counted_op!(Div, div, /, DivAssign, div_assign);

impl Neg for Counted {
    type Output = Counted;
    fn neg(self) -> Counted {
        Counted(-self.0)
    }
}

impl num_traits::Zero for Counted {
    fn zero() -> Counted {
        Counted(0.0)
    }
    fn is_zero(&self) -> bool {
        self.0 == 0.0
    }
}

impl num_traits::One for Counted {
    fn one() -> Counted {
        Counted(1.0)
    }
}

impl Real for Counted {
    const LANES: usize = 1;
    const ZERO: Counted = Counted(0.0);
    const ONE: Counted = Counted(1.0);

    fn splat(x: f64) -> Counted {
        Counted(x)
    }

    fn lane(&self, _k: usize) -> f64 {
        self.0
    }

    fn abs(self) -> Counted {
        Counted(self.0.abs())
    }

    fn max(self, other: Counted) -> Counted {
        Counted(self.0.max(other.0))
    }

    fn sin_cos_slice(x: &[Counted], sin: &mut [Counted], cos: &mut [Counted]) {
        for i in 0..x.len() {
            (sin[i], cos[i]) = crate::spatial::sin_cos_reduced(x[i]);
        }
    }
}

impl SinCosLanes for Counted {
    fn where_zero(k: Counted, x: Counted, r: Counted) -> Counted {
        Counted(f64::where_zero(k.0, x.0, r.0))
    }

    fn by_quadrant(shifted: Counted, s: Counted, c: Counted) -> (Counted, Counted) {
        let (s, c) = f64::by_quadrant(shifted.0, s.0, c.0);
        (Counted(s), Counted(c))
    }
}

/// The operations of one RNEA, CRBA and ABA on `robot` at `q`, q̇ = q̈ = τ = `q`, and
/// their results (τ, H row-major, q̈) as `f64`.
fn count(robot: &Robot, q: &[f64]) -> ([u64; 3], [Vec<f64>; 3]) {
    let n = robot.n();
    let x: Vec<Counted> = q.iter().map(|&v| Counted(v)).collect();
    let (mut sin_q, mut cos_q) = (vec![Counted(0.0); n], vec![Counted(0.0); n]);
    let mut li_m_i = vec![PoseT::<Counted>::default(); n];
    let (mut v, mut a) = (
        vec![MotionT::<Counted>::default(); n],
        vec![MotionT::default(); n],
    );
    let mut f = vec![ForceT::<Counted>::default(); n];
    let mut tau = vec![Counted(0.0); n];
    let plain = |x: &[Counted]| x.iter().map(|c| c.0).collect::<Vec<f64>>();

    take();
    local_poses_of(robot, &x, &mut sin_q, &mut cos_q, &mut li_m_i);
    rnea_forward(
        robot,
        &li_m_i,
        &x,
        &x,
        &robot.gravity,
        &mut v,
        &mut a,
        &mut f,
    );
    rnea_backward(robot, &li_m_i, &x, &mut f, &mut tau);
    let rnea = take();

    let mut ic = vec![InertiaT::<Counted>::default(); n];
    let mut h = vec![Counted(0.0); n * n];
    crba_of(
        robot,
        &x,
        &mut li_m_i,
        &mut sin_q,
        &mut cos_q,
        &mut ic,
        &mut h,
    );
    let crba = take();

    let mut c = vec![MotionT::<Counted>::default(); n];
    let mut ia = vec![ArticulatedInertiaT::<Counted>::default(); n];
    let (mut pa, mut u) = (
        vec![ForceT::<Counted>::default(); n],
        vec![ForceT::default(); n],
    );
    let (mut d_inv, mut uu, mut qdd) = (
        vec![Counted(0.0); n],
        vec![Counted(0.0); n],
        vec![Counted(0.0); n],
    );
    local_poses_of(robot, &x, &mut sin_q, &mut cos_q, &mut li_m_i);
    let pivots = aba_of(
        robot, &li_m_i, &x, &x, &mut v, &mut a, &mut c, &mut ia, &mut pa, &mut u, &mut d_inv,
        &mut uu, &mut qdd,
    );
    assert!(pivots.is_ok(), "ABA pivots on {}", robot.name());
    let aba = take();
    ([rnea, crba, aba], [plain(&tau), plain(&h), plain(&qdd)])
}

/// A serial chain of `n` revolute joints, each placement turned about x by 0.3 rad.
fn chain(n: usize) -> Robot {
    let mut b = RobotBuilder::new(&format!("chain_{n}"));
    let mut parent = None;
    for i in 0..n {
        let axis = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]][i % 3];
        let placement = Pose::rot_x(0.3) * Pose::translation(0.0, 0.1, 0.2);
        let inertia = Inertia::from_com(
            1.0,
            nalgebra::Vector3::new(0.0, 0.05, 0.1),
            nalgebra::Matrix3::identity() * 0.01,
        );
        let joint = b.add_joint(
            &format!("j{i}"),
            parent,
            JointKind::Revolute,
            axis,
            placement,
            inertia,
        );
        parent = Some(joint.expect("joint"));
    }
    b.add_link(
        "tool",
        parent,
        Pose::translation(0.0, 0.0, 0.1),
        Inertia::ZERO,
    )
    .expect("tool");
    b.build().expect("chain")
}

fn state(n: usize) -> Vec<f64> {
    (0..n).map(|i| 0.3 + 0.1 * i as f64).collect()
}

#[test]
fn counting_computes_what_the_f64_kernels_compute() {
    let panda = crate::models::panda();
    let q = state(panda.n());
    let (_, [tau, h, qdd]) = count(&panda, &q);
    let mut ws = Workspace::new(&panda);
    assert_eq!(
        tau,
        super::rnea::rnea(&panda, &mut ws, &q, &q, &q, None)
            .unwrap()
            .as_slice()
    );
    let h_f64 = super::crba::crba(&panda, &mut ws, &q).unwrap().transpose();
    for (x, y) in h.iter().zip(h_f64.as_slice()) {
        // The dispatched copy may fuse multiply-adds; the counting scalar rounds twice.
        assert!(
            (x - y).abs() <= 1e-12 * (1.0 + y.abs()),
            "H {x} against {y}"
        );
    }
    let qdd_f64 = super::aba::aba(&panda, &mut ws, &q, &q, &q).unwrap();
    for (x, y) in qdd.iter().zip(qdd_f64.iter()) {
        assert!((x - y).abs() <= 1e-9 * (1.0 + y.abs()), "q̈ {x} against {y}");
    }
}

/// RNEA and ABA do the same work per joint along a chain of alike joints (their counts
/// grow linearly with n); CRBA's walk up the ancestors makes its count quadratic.
#[test]
fn flop_counts_grow_as_the_recursions_say() {
    let counts: Vec<[u64; 3]> = [6, 12, 18, 24]
        .iter()
        .map(|&n| count(&chain(n), &state(n)).0)
        .collect();
    for k in 0..3 {
        let d1: Vec<i64> = counts
            .windows(2)
            .map(|w| w[1][k] as i64 - w[0][k] as i64)
            .collect();
        let d2: Vec<i64> = d1.windows(2).map(|w| w[1] - w[0]).collect();
        if k == 1 {
            // Six more joints add 6·n ancestor pairs: constant second differences.
            assert!(d2[0] > 0 && d2[0] == d2[1], "CRBA counts {counts:?}");
        } else {
            assert!(
                d2.iter().all(|&d| d == 0),
                "counts {counts:?} (algorithm {k})"
            );
        }
    }
}

#[test]
fn flop_counts() {
    #[allow(unused_mut)]
    let mut robots = vec![("panda_dh", crate::models::panda())];
    #[cfg(feature = "urdf")]
    if let Ok(dir) = std::env::var("ROBODYN_URDF_DIR") {
        for (name, path, tip) in [
            ("ur5", "ur_description/urdf/ur5_robot.urdf", None),
            (
                "panda",
                "panda_description/urdf/panda.urdf",
                Some("panda_hand_tcp"),
            ),
            (
                "talos_left_arm",
                "talos_data/robots/talos_left_arm.urdf",
                None,
            ),
        ] {
            if let Ok(r) = Robot::from_urdf(format!("{dir}/{path}"), tip) {
                robots.push((name, r));
            }
        }
    }
    println!("robot              n   RNEA   CRBA    ABA  (floating-point operations, one state)");
    for (name, robot) in &robots {
        let ([rnea, crba, aba], _) = count(robot, &state(robot.n()));
        assert!(rnea > 0 && crba > 0 && aba > rnea);
        println!("{name:<16} {:>3} {rnea:>6} {crba:>6} {aba:>6}", robot.n());
    }
}
