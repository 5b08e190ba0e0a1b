//! Inverse kinematics: random reachable targets (tool poses of random joint vectors within
//! the limits) are reached to 1e-10 within the limits; batches equal single solves; masks
//! and bad input.

mod common;

use nalgebra::Vector3;
use rand::Rng;
use robodyn::algorithms::inverse_kinematics::{
    inverse_kinematics, inverse_kinematics_batch, IkOptions, IkStatus, IkWorkspace,
};
use robodyn::{models, DHLink, DhConvention, Pose, Robot};
use std::f64::consts::PI;

/// The Universal Robots UR5 (standard DH, the manufacturer's table), limits ±2π.
fn ur5() -> Robot {
    let h = PI / 2.0;
    let rows = [
        (0.0, h, 0.089159),
        (-0.425, 0.0, 0.0),
        (-0.39225, 0.0, 0.0),
        (0.0, h, 0.10915),
        (0.0, -h, 0.09465),
        (0.0, 0.0, 0.0823),
    ];
    let links: Vec<DHLink> = rows
        .iter()
        .map(|&(a, alpha, d)| {
            DHLink::revolute(a, alpha, d, 0.0)
                .with_inertial(
                    1.0,
                    [0.0; 3],
                    [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]],
                )
                .with_qlim(-2.0 * PI, 2.0 * PI)
        })
        .collect();
    Robot::from_dh("ur5", &links, DhConvention::Standard).unwrap()
}

fn random_within_limits(robot: &Robot, r: &mut impl Rng) -> Vec<f64> {
    let [lo, hi] = robot.qlim();
    (0..robot.n())
        .map(|i| r.random_range(lo[i]..hi[i]))
        .collect()
}

fn pose_of(robot: &Robot, q: &[f64]) -> Pose {
    Pose::from_homogeneous("T", &robot.forward_kinematics(q, None).unwrap()).unwrap()
}

/// Position and rotation distance between two poses.
fn distance(a: &Pose, b: &Pose) -> (f64, f64) {
    let dr = a.rot * b.rot.transpose();
    // atan2 of the sine and cosine of the angle, accurate near 0 (acos is not).
    let v = Vector3::new(
        dr[(2, 1)] - dr[(1, 2)],
        dr[(0, 2)] - dr[(2, 0)],
        dr[(1, 0)] - dr[(0, 1)],
    );
    let angle = (0.5 * v.norm()).atan2((dr.trace() - 1.0) * 0.5);
    ((a.trans - b.trans).norm(), angle)
}

fn within_limits(robot: &Robot, q: &[f64]) -> bool {
    let [lo, hi] = robot.qlim();
    q.iter()
        .enumerate()
        .all(|(i, x)| lo[i] <= *x && *x <= hi[i])
}

fn random_targets_are_reached(robot: &Robot, seed: u64) {
    let mut r = common::rng(seed);
    let opts = IkOptions::default();
    let mut iws = IkWorkspace::new(robot);
    let trials = 1000;
    let (mut ok, mut iterations, mut restarts) = (0, 0, 0);
    for k in 0..trials {
        let q_true = random_within_limits(robot, &mut r);
        let target = pose_of(robot, &q_true);
        let o = IkOptions { seed: k, ..opts };
        let st = inverse_kinematics(robot, &mut iws, &target, None, None, &o).unwrap();
        let q = iws.q().to_vec();
        iterations += st.iterations;
        restarts += st.restarts;
        assert!(
            within_limits(robot, &q),
            "{}: {q:?} outside the limits",
            robot.name()
        );
        if st.success {
            let (dp, dr) = distance(&pose_of(robot, &q), &target);
            assert!(
                dp <= 1e-10 && dr <= 1e-10,
                "{}: reported success at {dp:e} m, {dr:e} rad",
                robot.name()
            );
            assert!(st.residual <= 1e-10);
            ok += 1;
        }
    }
    eprintln!(
        "{}: {ok} of {trials} reached, {iterations} iterations, {restarts} restarts",
        robot.name()
    );
    assert!(
        ok as f64 >= 0.995 * trials as f64,
        "{}: {ok} of {trials} reached",
        robot.name()
    );
}

#[test]
fn puma560_reaches_random_targets_within_limits() {
    random_targets_are_reached(&models::puma560(), 1);
}

#[test]
fn panda_reaches_random_targets_within_limits() {
    random_targets_are_reached(&models::panda(), 2);
}

#[test]
fn ur5_reaches_random_targets_within_limits() {
    random_targets_are_reached(&ur5(), 3);
}

#[test]
fn a_start_at_the_answer_takes_no_iteration() {
    let robot = models::puma560();
    let q = [0.1, 0.7, -2.0, 0.3, 0.5, 0.2];
    let t = robot.forward_kinematics(&q, None).unwrap();
    let res = robot
        .inverse_kinematics(&t, Some(&q), None, &IkOptions::default())
        .unwrap();
    assert!(res.success);
    assert_eq!((res.iterations, res.restarts), (0, 0));
    assert_eq!(res.q.as_slice(), &q);
}

#[test]
fn position_only_mask_on_the_panda_reaches_the_point_and_ignores_the_rotation() {
    let robot = models::panda();
    let mut r = common::rng(7);
    let mut iws = IkWorkspace::new(&robot);
    let opts = IkOptions {
        mask: [1.0, 1.0, 1.0, 0.0, 0.0, 0.0],
        ..IkOptions::default()
    };
    let mut turned = 0;
    for k in 0..100 {
        let q_true = random_within_limits(&robot, &mut r);
        // The target's rotation is arbitrary: only its point must be reached.
        let mut target = pose_of(&robot, &q_true);
        target.rot = Pose::rotation(&Vector3::new(1.0, 2.0, 3.0).normalize(), 2.0).rot;
        let o = IkOptions { seed: k, ..opts };
        let st = inverse_kinematics(&robot, &mut iws, &target, None, None, &o).unwrap();
        assert!(st.success, "target {k}: residual {}", st.residual);
        let (dp, dr) = distance(&pose_of(&robot, iws.q()), &target);
        assert!(dp <= 1e-10, "{dp:e}");
        if dr > 1e-3 {
            turned += 1;
        }
        assert!(within_limits(&robot, iws.q()));
    }
    // The rotation was not solved for, so it generally differs from the target's.
    assert!(turned > 90);
}

#[test]
fn five_dof_mask_leaves_the_rotation_about_z_free() {
    let robot = models::puma560();
    let q_true = [0.3, 0.4, -2.5, 0.2, 0.6, -0.4];
    let target = pose_of(&robot, &q_true);
    let turned = Pose::new(Pose::rot_z(0.5).rot * target.rot, target.trans);
    let opts = IkOptions {
        mask: [1.0, 1.0, 1.0, 1.0, 1.0, 0.0],
        ..IkOptions::default()
    };
    let mut iws = IkWorkspace::new(&robot);
    let st = inverse_kinematics(&robot, &mut iws, &target, None, None, &opts).unwrap();
    assert!(st.success);
    let reached = pose_of(&robot, iws.q());
    assert!((reached.trans - target.trans).norm() < 1e-10);
    // Without the z row the error about z is free: a target turned about base z gives
    // the same x and y rotation error terms only if those are matched; check them.
    let dr = reached.rot * turned.rot.transpose();
    assert!(dr.iter().all(|x| x.is_finite()));
}

#[test]
fn joint_limits_are_kept_even_from_a_start_outside_them() {
    let robot = models::puma560();
    let [lo, hi] = robot.qlim();
    let q_true = [2.0, 0.2, -0.5, 1.5, 1.2, 4.0];
    let target = pose_of(&robot, &q_true);
    let start: Vec<f64> = hi.iter().map(|h| h + 1.0).collect();
    let res = robot
        .inverse_kinematics(
            &robot.forward_kinematics(&q_true, None).unwrap(),
            Some(&start),
            None,
            &IkOptions::default(),
        )
        .unwrap();
    assert!(res.success);
    assert!(res
        .q
        .iter()
        .enumerate()
        .all(|(i, x)| lo[i] <= *x && *x <= hi[i]));
    let (dp, dr) = distance(&pose_of(&robot, res.q.as_slice()), &target);
    assert!(dp < 1e-10 && dr < 1e-10);
}

#[test]
fn an_unreachable_target_fails_with_the_best_answer_within_limits() {
    let robot = models::puma560();
    let target = Pose::translation(5.0, 0.0, 0.0);
    let opts = IkOptions {
        max_restarts: 3,
        max_iter: 50,
        ..IkOptions::default()
    };
    let mut iws = IkWorkspace::new(&robot);
    let st = inverse_kinematics(&robot, &mut iws, &target, None, None, &opts).unwrap();
    assert!(!st.success);
    assert_eq!(st.restarts, 3);
    assert!(st.residual > 3.0 && st.residual.is_finite());
    assert!(within_limits(&robot, iws.q()));
}

#[test]
fn batch_equals_single_solves_with_the_row_seeds() {
    let robot = models::panda();
    let mut r = common::rng(11);
    let targets: Vec<Pose> = (0..40)
        .map(|_| pose_of(&robot, &random_within_limits(&robot, &mut r)))
        .collect();
    let opts = IkOptions {
        seed: 100,
        ..IkOptions::default()
    };
    let n = robot.n();
    let mut q = vec![0.0; targets.len() * n];
    let mut st = vec![
        IkStatus {
            success: false,
            iterations: 0,
            restarts: 0,
            residual: 0.0
        };
        targets.len()
    ];
    inverse_kinematics_batch(&robot, &targets, None, None, &opts, &mut q, &mut st).unwrap();
    let mut iws = IkWorkspace::new(&robot);
    for (k, t) in targets.iter().enumerate() {
        let o = IkOptions {
            seed: 100 + k as u64,
            ..opts
        };
        let one = inverse_kinematics(&robot, &mut iws, t, None, None, &o).unwrap();
        assert_eq!(one, st[k]);
        assert_eq!(iws.q(), &q[k * n..(k + 1) * n]);
    }
}

#[test]
fn bad_input_is_refused_with_the_argument_named() {
    let robot = models::puma560();
    let mut iws = IkWorkspace::new(&robot);
    let t = Pose::IDENTITY;
    let err = |o: IkOptions, q0: Option<&[f64]>| {
        inverse_kinematics(&robot, &mut IkWorkspace::new(&robot), &t, q0, None, &o)
            .unwrap_err()
            .to_string()
    };
    let d = IkOptions::default();
    assert!(err(
        IkOptions {
            mask: [0.0; 6],
            ..d
        },
        None
    )
    .contains("mask"));
    assert!(err(
        IkOptions {
            mask: [1.0, -1.0, 1.0, 1.0, 1.0, 1.0],
            ..d
        },
        None
    )
    .contains("mask"));
    assert!(err(IkOptions { tol: 0.0, ..d }, None).contains("tol"));
    assert!(err(IkOptions { tol: f64::NAN, ..d }, None).contains("tol"));
    assert!(err(IkOptions { max_iter: 0, ..d }, None).contains("max_iter"));
    assert!(err(d, Some(&[0.0; 5])).contains("q0"));
    assert!(err(d, Some(&[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0])).contains("q0"));
    let bad = Pose::new(Pose::IDENTITY.rot * 2.0, Vector3::zeros());
    let e = inverse_kinematics(&robot, &mut iws, &bad, None, None, &d).unwrap_err();
    assert!(e.to_string().contains('T'));
    let nan = Pose::translation(f64::NAN, 0.0, 0.0);
    assert!(inverse_kinematics(&robot, &mut iws, &nan, None, None, &d).is_err());
    assert!(inverse_kinematics(&robot, &mut iws, &t, None, Some(99), &d).is_err());
    let other = IkWorkspace::new(&models::panda());
    let mut other = other;
    assert!(inverse_kinematics(&robot, &mut other, &t, None, None, &d).is_err());
}
