//! Task-space kinematics: J̇ and the tool acceleration against finite differences and
//! against each other, batches against one-state calls.
mod common;
use common::*;
use nalgebra::{DMatrix, DVector};
use robodyn::algorithms::{jacobian_dot, tool_acceleration};
use robodyn::{models, JacobianFrame, Robot};

fn targets(robot: &Robot) -> Vec<Option<String>> {
    let names = robot.link_names();
    vec![
        None,
        Some(names[names.len() / 2].clone()),
        Some(names[0].clone()),
    ]
}

#[test]
fn jacobian_dot_is_the_derivative_of_the_jacobian_along_qd() {
    for (i, robot) in test_robots().iter().enumerate() {
        let mut r = rng(100 + i as u64);
        let n = robot.n();
        for link in targets(robot) {
            let link = link.as_deref();
            for frame in [JacobianFrame::Base, JacobianFrame::Tool] {
                let s = random_state(&mut r, n);
                let h = 1e-6;
                let jp = robot
                    .jacobian(&shifted(&s.q, &s.qd, h), frame, link)
                    .unwrap();
                let jm = robot
                    .jacobian(&shifted(&s.q, &s.qd, -h), frame, link)
                    .unwrap();
                let fd = (jp - jm) / (2.0 * h);
                let jd = robot.jacobian_dot(&s.q, &s.qd, frame, link).unwrap();
                assert_close(
                    &jd,
                    &fd,
                    1e-7,
                    &format!("{} J̇ {link:?} {frame:?}", robot.name()),
                );
            }
        }
    }
}

#[test]
fn tool_acceleration_is_j_qdd_plus_jdot_qd() {
    for (i, robot) in test_robots().iter().enumerate() {
        let mut r = rng(200 + i as u64);
        let n = robot.n();
        for link in targets(robot) {
            let link = link.as_deref();
            let s = random_state(&mut r, n);
            let j = robot.jacobian(&s.q, JacobianFrame::Base, link).unwrap();
            let jd = robot
                .jacobian_dot(&s.q, &s.qd, JacobianFrame::Base, link)
                .unwrap();
            let expected =
                &j * DVector::from_column_slice(&s.qdd) + &jd * DVector::from_column_slice(&s.qd);
            let a = robot.tool_acceleration(&s.q, &s.qd, &s.qdd, link).unwrap();
            let a = DVector::from_column_slice(a.as_slice());
            assert_close_v(
                &a,
                &expected,
                1e-12,
                &format!("{} ẍ {link:?}", robot.name()),
            );
        }
    }
}

#[test]
fn tool_acceleration_is_the_derivative_of_the_tool_velocity() {
    // Along the path q(t) = q + q̇t + ½q̈t², d/dt (J(q)q̇(t)) at t = 0 by central differences.
    for (i, robot) in test_robots().iter().enumerate() {
        let mut r = rng(300 + i as u64);
        let n = robot.n();
        let s = random_state(&mut r, n);
        let h = 1e-5;
        let vel = |t: f64| {
            let q: Vec<f64> = (0..n)
                .map(|k| s.q[k] + s.qd[k] * t + 0.5 * s.qdd[k] * t * t)
                .collect();
            let qd: Vec<f64> = (0..n).map(|k| s.qd[k] + s.qdd[k] * t).collect();
            robot.jacobian(&q, JacobianFrame::Base, None).unwrap() * DVector::from_vec(qd)
        };
        let fd = (vel(h) - vel(-h)) / (2.0 * h);
        let a = robot.tool_acceleration(&s.q, &s.qd, &s.qdd, None).unwrap();
        let a = DVector::from_column_slice(a.as_slice());
        assert_close_v(&a, &fd, 1e-7, &format!("{} ẍ by differences", robot.name()));
    }
}

#[test]
fn two_link_tool_acceleration_matches_closed_form() {
    // ẍ = d/dt [−l1 s1 q̇1 − l2 s12 (q̇1 + q̇2), l1 c1 q̇1 + l2 c12 (q̇1 + q̇2)].
    let (l1, l2) = (0.9, 0.6);
    let robot = models::two_link(1.0, 1.0, l1, l2, [0.0, 0.0]).unwrap();
    let (q1, q2, w1, w2, a1, a2) = (0.4_f64, -1.2_f64, 0.7, -0.3, 1.1, 0.5);
    let (s1, c1, s12, c12) = (q1.sin(), q1.cos(), (q1 + q2).sin(), (q1 + q2).cos());
    let (w12, a12) = (w1 + w2, a1 + a2);
    let ax = -l1 * (c1 * w1 * w1 + s1 * a1) - l2 * (c12 * w12 * w12 + s12 * a12);
    let ay = l1 * (-s1 * w1 * w1 + c1 * a1) + l2 * (-s12 * w12 * w12 + c12 * a12);
    let a = robot
        .tool_acceleration(&[q1, q2], &[w1, w2], &[a1, a2], None)
        .unwrap();
    let expected = [ax, ay, 0.0, 0.0, 0.0, a12];
    for k in 0..6 {
        assert!(
            (a[k] - expected[k]).abs() < 1e-13,
            "{k}: {} vs {}",
            a[k],
            expected[k]
        );
    }
}

#[test]
fn batches_match_one_state_calls() {
    let robot = models::panda();
    let n = robot.n();
    let rows = 37;
    let mut r = rng(7);
    let q = uniform(&mut r, rows * n, -2.0, 2.0);
    let qd = uniform(&mut r, rows * n, -2.0, 2.0);
    let qdd = uniform(&mut r, rows * n, -2.0, 2.0);
    let mut jd = vec![0.0; rows * 6 * n];
    jacobian_dot::jacobian_dot_batch(&robot, &q, &qd, None, JacobianFrame::Tool, &mut jd).unwrap();
    let mut acc = vec![0.0; rows * 6];
    tool_acceleration::tool_acceleration_batch(&robot, &q, &qd, &qdd, None, &mut acc).unwrap();
    for k in 0..rows {
        let row = |x: &[f64]| x[k * n..(k + 1) * n].to_vec();
        let one = robot
            .jacobian_dot(&row(&q), &row(&qd), JacobianFrame::Tool, None)
            .unwrap();
        let got = DMatrix::from_row_slice(6, n, &jd[k * 6 * n..(k + 1) * 6 * n]);
        assert_eq!(got, one, "row {k}");
        let a = robot
            .tool_acceleration(&row(&q), &row(&qd), &row(&qdd), None)
            .unwrap();
        assert_eq!(&acc[k * 6..(k + 1) * 6], a.as_slice(), "row {k}");
    }
}

#[test]
fn bad_inputs_are_errors() {
    let robot = models::puma560();
    let z = [0.0; 6];
    assert!(robot
        .jacobian_dot(&z[..5], &z, JacobianFrame::Base, None)
        .is_err());
    assert!(robot
        .jacobian_dot(&z, &[f64::NAN; 6], JacobianFrame::Base, None)
        .is_err());
    assert!(robot
        .jacobian_dot(&z, &z, JacobianFrame::Base, Some("nope"))
        .is_err());
    assert!(robot.tool_acceleration(&z, &z, &z[..2], None).is_err());
    let mut out = vec![0.0; 5];
    assert!(
        tool_acceleration::tool_acceleration_batch(&robot, &z, &z, &z, None, &mut out).is_err()
    );
    let e = robot
        .tool_acceleration(&z, &z, &[1e308; 6], None)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(e.contains("tool_acceleration"), "{e}");
}
