//! The inertial-parameter vector and the joint-torque regressor: τ = Y(q, q̇, q̈)·π.

mod common;
use common::*;
use nalgebra::{DMatrix, DVector};
use robodyn::algorithms::regressor::{regressor_batch, regressor_into};
use robodyn::{models, physical_consistency, Error, ParameterLayout, Robot, Workspace};

const ALL: ParameterLayout = ParameterLayout {
    motor_inertia: true,
    friction: true,
};

const LAYOUTS: [ParameterLayout; 4] = [
    ParameterLayout::STANDARD,
    ParameterLayout {
        motor_inertia: true,
        friction: false,
    },
    ParameterLayout {
        motor_inertia: false,
        friction: true,
    },
    ALL,
];

/// The robot with some friction and motor inertia on every joint, set through the
/// parameter vector.
fn with_drives(robot: &Robot, seed: u64) -> Robot {
    let n = robot.n();
    let mut pi = robot.inertial_parameters(ALL).unwrap();
    let mut r = rng(seed);
    let extra = uniform(&mut r, 3 * n, 0.05, 0.8);
    pi.as_mut_slice()[10 * n..].copy_from_slice(&extra);
    robot
        .clone()
        .with_inertial_parameters(pi.as_slice(), ALL)
        .unwrap()
}

/// The torque G²Jm·q̈ of the drives' reflected inertia.
fn armature_torque(robot: &Robot, qdd: &[f64]) -> DVector<f64> {
    DVector::from_iterator(
        robot.n(),
        robot
            .joints()
            .iter()
            .zip(qdd)
            .map(|(j, a)| j.armature() * a),
    )
}

/// τ = RNEA (without the drives' inertia unless the layout has it) + B·q̇ + Fc·sign(q̇) when
/// the layout has friction.
fn torque(
    robot: &Robot,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    layout: ParameterLayout,
) -> DVector<f64> {
    let mut tau = robot.inverse_dynamics(q, qd, qdd, None).unwrap();
    if !layout.motor_inertia {
        tau -= armature_torque(robot, qdd);
    }
    if layout.friction {
        let mut tf = vec![0.0; robot.n()];
        robot.friction_torques_into(qd, &mut tf).unwrap();
        tau -= DVector::from_column_slice(&tf);
    }
    tau
}

#[test]
fn regressor_times_parameters_equals_inverse_dynamics() {
    for (k, base) in test_robots().into_iter().enumerate() {
        let robot = with_drives(&base, k as u64);
        let n = robot.n();
        let mut r = rng(11 + k as u64);
        for layout in LAYOUTS {
            let pi = robot.inertial_parameters(layout).unwrap();
            assert_eq!(pi.len(), layout.count(n));
            for _ in 0..4 {
                let s = random_state(&mut r, n);
                let y = robot.regressor(&s.q, &s.qd, &s.qdd, layout).unwrap();
                assert_eq!(y.shape(), (n, layout.count(n)));
                let expected = torque(&robot, &s.q, &s.qd, &s.qdd, layout);
                let got = &y * &pi;
                assert_close_v(
                    &got,
                    &expected,
                    1e-10,
                    &format!("{} Y·π {layout:?}", robot.name()),
                );
            }
        }
    }
}

#[test]
fn regressor_columns_are_the_torques_of_unit_parameter_bodies() {
    // Column c of Y is the torque of a robot whose parameter vector is the unit vector e_c
    // (a body that is not physical, but the recursions are linear in π).
    let robot = random_tree(5, 5, true);
    let n = robot.n();
    let mut r = rng(3);
    let s = random_state(&mut r, n);
    let y = robot
        .regressor(&s.q, &s.qd, &s.qdd, ParameterLayout::STANDARD)
        .unwrap();
    let pi = robot
        .inertial_parameters(ParameterLayout::STANDARD)
        .unwrap();
    // By linearity, τ(π + δ·e_c) − τ(π) = δ·Y[:, c] for the inertia columns (the mass and
    // first moment must stay those of a body with mass, so they are moved together).
    for c in 0..10 * n {
        let mut p2 = pi.clone();
        let delta = if c % 10 == 0 { 0.5 } else { 0.01 };
        p2[c] += delta;
        let moved = robot
            .clone()
            .with_inertial_parameters(p2.as_slice(), ParameterLayout::STANDARD)
            .unwrap();
        let diff = moved.inverse_dynamics(&s.q, &s.qd, &s.qdd, None).unwrap()
            - robot.inverse_dynamics(&s.q, &s.qd, &s.qdd, None).unwrap();
        let col = y.column(c) * delta;
        assert_close_v(&diff, &col.into_owned(), 1e-9, &format!("column {c}"));
    }
}

#[test]
fn a_pendulum_regressor_has_its_closed_form() {
    // One revolute joint about z, gravity g along −y: τ = Izz·q̈ + g(mx·cos q − my·sin q),
    // whatever the velocity (the centrifugal force passes through the axis).
    let mut b = robodyn::RobotBuilder::new("pendulum");
    let body = robodyn::Inertia::from_com(
        2.0,
        nalgebra::Vector3::new(0.4, 0.1, 0.3),
        nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(0.1, 0.2, 0.3)),
    );
    let j = b
        .add_joint(
            "q",
            None,
            robodyn::JointKind::Revolute,
            [0.0, 0.0, 1.0],
            robodyn::Pose::IDENTITY,
            body,
        )
        .unwrap();
    b.add_link(
        "tip",
        Some(j),
        robodyn::Pose::IDENTITY,
        robodyn::Inertia::ZERO,
    )
    .unwrap();
    b.set_gravity([0.0, -9.5, 0.0]).unwrap();
    let pendulum = b.build().unwrap();
    let (q, qd, qdd) = (0.7, 1.3, -0.4);
    let y = pendulum
        .regressor(&[q], &[qd], &[qdd], ParameterLayout::STANDARD)
        .unwrap();
    let g = 9.5;
    let expected = [
        0.0,
        g * q.cos(),
        -g * q.sin(),
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        qdd,
    ];
    for (c, e) in expected.iter().enumerate() {
        assert!(
            (y[(0, c)] - e).abs() < 1e-12,
            "column {c}: {} vs {e}",
            y[(0, c)]
        );
    }
}

#[test]
fn parameters_round_trip_and_scale_the_dynamics() {
    for robot in test_robots() {
        let n = robot.n();
        for layout in LAYOUTS {
            let pi = robot.inertial_parameters(layout).unwrap();
            let same = robot
                .clone()
                .with_inertial_parameters(pi.as_slice(), layout)
                .unwrap();
            assert_eq!(
                same.inertial_parameters(layout).unwrap(),
                pi,
                "{}",
                robot.name()
            );
            assert_eq!(
                same,
                robot,
                "{}: the same parameters give an equal robot",
                robot.name()
            );
        }
        // Doubling every inertial parameter doubles τ (gravity included).
        let pi = robot
            .inertial_parameters(ParameterLayout::STANDARD)
            .unwrap();
        let doubled = robot
            .clone()
            .with_inertial_parameters((&pi * 2.0).as_slice(), ParameterLayout::STANDARD)
            .unwrap();
        let mut r = rng(21);
        let s = random_state(&mut r, n);
        let arm = armature_torque(&robot, &s.qdd);
        let tau = robot.inverse_dynamics(&s.q, &s.qd, &s.qdd, None).unwrap() - &arm;
        let tau2 = doubled.inverse_dynamics(&s.q, &s.qd, &s.qdd, None).unwrap() - &arm;
        assert_close_v(&tau2, &(tau * 2.0), 1e-12, robot.name());
        // The mass changes everywhere it is read.
        assert!(
            (doubled.total_mass() - 2.0 * robot.total_mass()).abs()
                < 1e-9 * robot.total_mass().max(1.0)
        );
        let arm = DMatrix::from_diagonal(&armature_torque(&robot, &vec![1.0; n]));
        let h = robot.mass_matrix(&s.q).unwrap() - &arm;
        assert_close(
            &(doubled.mass_matrix(&s.q).unwrap() - &arm),
            &(h * 2.0),
            1e-12,
            robot.name(),
        );
    }
}

#[test]
fn drives_set_through_parameters_reach_the_model() {
    let robot = with_drives(&models::puma560(), 1);
    let pi = robot.inertial_parameters(ALL).unwrap();
    let n = robot.n();
    for (i, j) in robot.joints().iter().enumerate() {
        assert!((j.armature() - pi[10 * n + i]).abs() < 1e-12);
        assert_eq!(j.friction.viscous, pi[11 * n + i]);
        assert_eq!(j.friction.coulomb_positive, pi[12 * n + i]);
        assert_eq!(j.friction.coulomb_negative, -pi[12 * n + i]);
    }
    // The DH table follows: a robot rebuilt from it has the same dynamics.
    let (conv, rows) = robot.dh_table().unwrap();
    let rebuilt = Robot::from_dh("again", rows, conv).unwrap();
    let (q, qd, qdd) = ([0.1, 0.2, 0.3, 0.4, 0.5, 0.6], [0.5; 6], [0.3; 6]);
    let a = robot.inverse_dynamics(&q, &qd, &qdd, None).unwrap();
    let b = rebuilt.inverse_dynamics(&q, &qd, &qdd, None).unwrap();
    assert_close_v(&a, &b, 1e-12, "DH table");
    assert_close_v(
        &rebuilt.inertial_parameters(ALL).unwrap(),
        &pi,
        1e-12,
        "parameters of the rebuilt robot",
    );
}

#[test]
fn invalid_parameter_vectors_are_refused() {
    let robot = models::two_link(1.0, 1.0, 1.0, 1.0, [0.0, 0.0]).unwrap();
    let pi = robot
        .inertial_parameters(ParameterLayout::STANDARD)
        .unwrap();
    let e = robot
        .clone()
        .with_inertial_parameters(&pi.as_slice()[..19], ParameterLayout::STANDARD)
        .unwrap_err();
    assert!(matches!(e, Error::Shape { .. }), "{e}");
    assert!(e.to_string().contains("20 parameters"), "{e}");
    let mut bad = pi.clone();
    bad[3] = f64::NAN;
    let e = robot
        .clone()
        .with_inertial_parameters(bad.as_slice(), ParameterLayout::STANDARD)
        .unwrap_err();
    assert!(matches!(e, Error::NonFinite { index: 3, .. }), "{e}");
    let mut bad = pi.clone();
    bad[10] = -1.0;
    let e = robot
        .clone()
        .with_inertial_parameters(bad.as_slice(), ParameterLayout::STANDARD)
        .unwrap_err();
    assert!(
        e.to_string().contains("pi[10..20]") && e.to_string().contains("mass"),
        "{e}"
    );
    let mut bad = pi.clone();
    bad[0] = 0.0;
    bad[1] = 0.5;
    let e = robot
        .clone()
        .with_inertial_parameters(bad.as_slice(), ParameterLayout::STANDARD)
        .unwrap_err();
    assert!(e.to_string().contains("first moment"), "{e}");
    let mut bad = robot.inertial_parameters(ALL).unwrap();
    bad[23] = -0.1; // viscous friction of joint 2
    let e = robot
        .clone()
        .with_inertial_parameters(bad.as_slice(), ALL)
        .unwrap_err();
    assert!(
        e.to_string().contains("pi[23]") && e.to_string().contains("viscous"),
        "{e}"
    );
}

#[test]
fn physical_consistency_names_what_is_wrong() {
    let robot = models::panda();
    let pi = robot
        .inertial_parameters(ParameterLayout::STANDARD)
        .unwrap();
    for j in 0..robot.n() {
        assert_eq!(
            physical_consistency(&pi.as_slice()[10 * j..10 * j + 10]),
            Ok(())
        );
    }
    // A thin rod along x: Ixx ≈ 0, Iyy = Izz; making Izz large breaks the triangle
    // inequality, making Iyy negative breaks positivity.
    let mut rod = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.1];
    assert_eq!(physical_consistency(&rod), Ok(()));
    rod[9] = 0.3;
    assert!(physical_consistency(&rod).unwrap_err().contains("triangle"));
    rod[9] = 0.1;
    rod[6] = -0.1;
    assert!(physical_consistency(&rod)
        .unwrap_err()
        .contains("negative principal"));
    assert!(
        physical_consistency(&[-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
            .unwrap_err()
            .contains("negative mass")
    );
}

#[test]
fn batched_regressors_equal_one_state_ones() {
    for robot in [models::panda(), random_tree(2, 9, true)] {
        let n = robot.n();
        let layout = ALL;
        let p = layout.count(n);
        let rows = 37;
        let mut r = rng(5);
        let q = uniform(&mut r, rows * n, -3.0, 3.0);
        let qd = uniform(&mut r, rows * n, -2.0, 2.0);
        let qdd = uniform(&mut r, rows * n, -2.0, 2.0);
        let mut out = vec![f64::NAN; rows * n * p];
        regressor_batch(&robot, &q, &qd, &qdd, layout, &mut out).unwrap();
        for k in 0..rows {
            let s = k * n..(k + 1) * n;
            let one = robot
                .regressor(&q[s.clone()], &qd[s.clone()], &qdd[s], layout)
                .unwrap();
            let block = DMatrix::from_row_slice(n, p, &out[k * n * p..(k + 1) * n * p]);
            assert_eq!(block, one, "row {k}");
        }
    }
}

#[test]
fn regressor_errors_name_the_argument() {
    let robot = models::puma560();
    let mut ws = Workspace::new(&robot);
    let layout = ParameterLayout::STANDARD;
    let mut y = vec![0.0; 6 * 60];
    let e = regressor_into(
        &robot, &mut ws, &[0.0; 5], &[0.0; 6], &[0.0; 6], layout, &mut y,
    )
    .unwrap_err();
    assert!(e.to_string().contains("q"), "{e}");
    let e = regressor_into(
        &robot,
        &mut ws,
        &[0.0; 6],
        &[0.0; 6],
        &[f64::INFINITY; 6],
        layout,
        &mut y,
    )
    .unwrap_err();
    assert!(e.to_string().contains("qdd"), "{e}");
    let e = regressor_into(
        &robot, &mut ws, &[0.0; 6], &[0.0; 6], &[0.0; 6], ALL, &mut y,
    )
    .unwrap_err();
    assert!(e.to_string().contains("out"), "{e}");
    let mut other = Workspace::new(&models::panda());
    let e = regressor_into(
        &robot, &mut other, &[0.0; 6], &[0.0; 6], &[0.0; 6], layout, &mut y,
    )
    .unwrap_err();
    assert!(e.to_string().contains("workspace"), "{e}");
    let mut out = vec![0.0; 2 * 6 * 60];
    let e =
        regressor_batch(&robot, &[0.0; 12], &[0.0; 12], &[0.0; 6], layout, &mut out).unwrap_err();
    assert!(e.to_string().contains("qdd"), "{e}");
    let e = robot
        .regressor(&[1e300; 6], &[1e300; 6], &[0.0; 6], layout)
        .unwrap_err();
    assert!(e.to_string().contains("regressor"), "{e}");
}
