mod common;
use common::*;
use nalgebra::{DMatrix, Matrix3, Vector3};
use robodyn::{models, DHLink, DhConvention, JacobianFrame, Pose, Robot};
use std::f64::consts::PI;

#[test]
fn two_link_tip_matches_closed_form() {
    let (l1, l2) = (0.9, 0.6);
    let robot = models::two_link(1.0, 1.0, l1, l2, [0.0, 0.0]).unwrap();
    for (q1, q2) in [(0.0, 0.0), (0.3, -1.1), (PI / 2.0, PI / 2.0), (-2.0, 2.5)] {
        let t = robot.forward_kinematics(&[q1, q2], None).unwrap();
        let x = l1 * f64::cos(q1) + l2 * f64::cos(q1 + q2);
        let y = l1 * f64::sin(q1) + l2 * f64::sin(q1 + q2);
        assert!(
            (t[(0, 3)] - x).abs() < 1e-14
                && (t[(1, 3)] - y).abs() < 1e-14
                && t[(2, 3)].abs() < 1e-14
        );
        let phi = q1 + q2;
        assert!((t[(0, 0)] - phi.cos()).abs() < 1e-14 && (t[(1, 0)] - phi.sin()).abs() < 1e-14);
        // Jacobian in closed form: J_v = [[-l1 s1 - l2 s12, -l2 s12], [l1 c1 + l2 c12, l2 c12]].
        let j = robot
            .jacobian(&[q1, q2], JacobianFrame::Base, None)
            .unwrap();
        let s12 = phi.sin();
        let c12 = phi.cos();
        assert!((j[(0, 0)] - (-l1 * q1.sin() - l2 * s12)).abs() < 1e-14);
        assert!((j[(1, 1)] - l2 * c12).abs() < 1e-14);
        assert_eq!((j[(5, 0)], j[(5, 1)]), (1.0, 1.0));
    }
}

/// Puma 560 (Corke's standard-DH model): at q = 0 the arm is straight, the wrist centre at
/// (a2, −d3... ) — hand-derived from the DH table: A₁…A₆ with θ = 0.
#[test]
fn puma560_pose_matches_hand_derivation() {
    let robot = models::puma560();
    let (d1, a2, a3, d3, d4) = (0.67183, 0.4318, 0.0203, 0.15005, 0.4318);
    // q = 0: x = a2 + a3, y = -d3, z = d4 (z up from the shoulder), tool axes: x0, -y0... derived:
    let t = robot.forward_kinematics(&[0.0; 6], None).unwrap();
    let p = Vector3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]);
    assert!(
        (p - Vector3::new(a2 + a3, -d3, d1 + d4)).norm() < 1e-12,
        "{p}"
    );
    // q2 = π/2 (upper arm along −z? no: along the rotated x1 axis); hand derivation:
    // with θ₂ = π/2, link 2 points along z0 (up): position (−d4... ) computed step by step.
    let q = [0.0, PI / 2.0, 0.0, 0.0, 0.0, 0.0];
    let t = robot.forward_kinematics(&q, None).unwrap();
    // Frame 1: Rz(0)Rx(π/2): y1 = z0, z1 = −y0. Joint 2 rotates about z1 = −y0 by π/2: x2 = Rz1(π/2) x1 = y1 = z0.
    // Then a2 along x2 = +z0, d3 along z1... d3 is in row 3 (along z2 = z1 = −y0): −d3 in y0.
    // Row 3: a3 along x3 (x3 = x2 = z0), α3 = −π/2: z3 = y2; y2 = z2 × x2 = (−y0) × z0 = −x0, so z3 = −x0.
    // d4 along z3: −d4 in x0. Position: (−d4, −d3, a2 + a3).
    let p = Vector3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]);
    assert!(
        (p - Vector3::new(-d4, -d3, d1 + a2 + a3)).norm() < 1e-12,
        "{p}"
    );
    // Joint 1 rotates everything about z0.
    let t1 = robot
        .forward_kinematics(&[PI / 2.0, 0.0, 0.0, 0.0, 0.0, 0.0], None)
        .unwrap();
    let p = Vector3::new(t1[(0, 3)], t1[(1, 3)], t1[(2, 3)]);
    assert!(
        (p - Vector3::new(d3, a2 + a3, d1 + d4)).norm() < 1e-12,
        "{p}"
    );
}

fn rotation_of(t: &nalgebra::Matrix4<f64>) -> Matrix3<f64> {
    t.fixed_view::<3, 3>(0, 0).into()
}

/// Every column of J against central differences of forward kinematics.
fn check_jacobian_fd(robot: &Robot, link: Option<&str>, seed: u64) {
    let mut r = rng(seed);
    let n = robot.n();
    for _ in 0..5 {
        let q = uniform(&mut r, n, -3.0, 3.0);
        let j = robot.jacobian(&q, JacobianFrame::Base, link).unwrap();
        let h = 1e-6;
        let mut fd = DMatrix::zeros(6, n);
        for k in 0..n {
            let tp = robot
                .forward_kinematics(&shifted(&q, &unit(n, k), h), link)
                .unwrap();
            let tm = robot
                .forward_kinematics(&shifted(&q, &unit(n, k), -h), link)
                .unwrap();
            let dt = (tp - tm) / (2.0 * h);
            let t = robot.forward_kinematics(&q, link).unwrap();
            let w = rotation_of(&dt) * rotation_of(&t).transpose();
            fd.fixed_view_mut::<3, 1>(0, k)
                .copy_from(&dt.fixed_view::<3, 1>(0, 3));
            fd[(3, k)] = w[(2, 1)];
            fd[(4, k)] = w[(0, 2)];
            fd[(5, k)] = w[(1, 0)];
        }
        assert_close(
            &j,
            &fd,
            1e-7,
            &format!("{} jacobian {link:?}", robot.name()),
        );
        // The tool-frame Jacobian is the base one with rows rotated into the tool axes.
        let jt = robot.jacobian(&q, JacobianFrame::Tool, link).unwrap();
        let rt = rotation_of(&robot.forward_kinematics(&q, link).unwrap()).transpose();
        let mut rotated = j.clone();
        for k in 0..n {
            let v: Vector3<f64> = rt * j.fixed_view::<3, 1>(0, k);
            let w: Vector3<f64> = rt * j.fixed_view::<3, 1>(3, k);
            rotated.fixed_view_mut::<3, 1>(0, k).copy_from(&v);
            rotated.fixed_view_mut::<3, 1>(3, k).copy_from(&w);
        }
        assert_close(&jt, &rotated, 1e-12, "tool-frame jacobian");
    }
}

#[test]
fn jacobians_match_finite_differences() {
    for (i, robot) in test_robots().iter().enumerate() {
        check_jacobian_fd(robot, None, 10 + i as u64);
        let names = robot.link_names();
        check_jacobian_fd(robot, Some(&names[names.len() / 2]), 20 + i as u64);
    }
}

#[test]
fn standard_and_modified_dh_describe_the_same_arm() {
    // Rewrite the Puma 560's standard table in modified form: row i of the modified table
    // takes αᵢ₋₁, aᵢ₋₁ from the standard row i − 1 and θᵢ, dᵢ from row i; the last
    // standard (aₙ, αₙ) moves into the tool.
    let std_robot = models::puma560();
    let (_, rows) = std_robot.dh_table().unwrap();
    let mut mdh = Vec::new();
    for i in 0..rows.len() {
        let (a, alpha) = if i == 0 {
            (0.0, 0.0)
        } else {
            (rows[i - 1].a, rows[i - 1].alpha)
        };
        let mut row = rows[i].clone();
        row.a = a;
        row.alpha = alpha;
        mdh.push(row);
    }
    let last = rows.last().unwrap();
    let tool = Pose::translation(last.a, 0.0, 0.0) * Pose::rot_x(last.alpha);
    let mdh_robot = Robot::from_dh("puma_mdh", &mdh, DhConvention::Modified)
        .unwrap()
        .with_tool(tool, None)
        .unwrap();
    let mut r = rng(5);
    for _ in 0..10 {
        let q = uniform(&mut r, 6, -3.0, 3.0);
        let a = std_robot.forward_kinematics(&q, None).unwrap();
        let b = mdh_robot.forward_kinematics(&q, None).unwrap();
        assert!((a - b).amax() < 1e-12, "{a} vs {b}");
        // Modified frame i = standard frame i−1 · Rz(θᵢ)·Tz(dᵢ).
        let ps = std_robot.link_poses(&q).unwrap();
        let pm = mdh_robot.link_poses(&q).unwrap();
        for i in 1..6 {
            let screw = (Pose::rot_z(q[i] + rows[i].offset)
                * Pose::translation(0.0, 0.0, rows[i].d))
            .to_homogeneous();
            assert!((ps[i - 1] * screw - pm[i]).amax() < 1e-12);
        }
    }
}

#[test]
fn prismatic_dh_joint_moves_along_z() {
    let links = [DHLink::prismatic(0.1, 0.0, 0.3, 0.2)];
    let robot = Robot::from_dh("slider", &links, DhConvention::Standard).unwrap();
    let t = robot.forward_kinematics(&[0.5], None).unwrap();
    // Rz(0.3)·Tz(0.7)·Tx(0.1)
    assert!((t[(2, 3)] - 0.7).abs() < 1e-14);
    assert!(
        (t[(0, 3)] - 0.1 * 0.3f64.cos()).abs() < 1e-14
            && (t[(1, 3)] - 0.1 * 0.3f64.sin()).abs() < 1e-14
    );
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let robot = models::puma560();
    let e = robot
        .forward_kinematics(&[0.0; 5], None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("q") && e.contains("6") && e.contains("5"), "{e}");
    let e = robot
        .jacobian(
            &[0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0],
            JacobianFrame::Base,
            None,
        )
        .unwrap_err()
        .to_string();
    assert!(e.contains("finite") && e.contains("index 1"), "{e}");
    let e = robot
        .forward_kinematics(&[0.0; 6], Some("elbow"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("elbow") && e.contains("link1"), "{e}");
    let bad = DHLink::revolute(1.0, 0.0, 0.0, 0.0).with_inertial(-1.0, [0.0; 3], [[0.0; 3]; 3]);
    let e = Robot::from_dh("x", &[bad], DhConvention::Standard)
        .unwrap_err()
        .to_string();
    assert!(e.contains("mass"), "{e}");
    let asym = DHLink::revolute(1.0, 0.0, 0.0, 0.0).with_inertial(
        1.0,
        [0.0; 3],
        [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    );
    let e = Robot::from_dh("x", &[asym], DhConvention::Standard)
        .unwrap_err()
        .to_string();
    assert!(e.contains("symmetric"), "{e}");
    let indefinite = DHLink::revolute(1.0, 0.0, 0.0, 0.0).with_inertial(
        1.0,
        [0.0; 3],
        [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]],
    );
    // A tensor that no body has loads, as it does from a URDF file, with a finding naming
    // the link; a strict load refuses it, naming the row.
    let rows = [DHLink::revolute(1.0, 0.0, 0.0, 0.0), indefinite];
    let (robot, findings) = Robot::from_dh_with("x", &rows, DhConvention::Standard, false).unwrap();
    assert_eq!(robot.n(), 2);
    assert_eq!(findings, robot.check_physical());
    assert_eq!(findings.len(), 1);
    assert_eq!(findings[0].link, "link2");
    assert!(findings[0].to_string().contains("positive semi-definite"));
    assert_eq!(
        Robot::from_dh("x", &rows, DhConvention::Standard).unwrap(),
        robot
    );
    let e = Robot::from_dh_with("x", &rows, DhConvention::Standard, true)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("links[1] inertia") && e.contains("positive semi-definite"),
        "{e}"
    );
    let consistent = Robot::from_dh_with("x", &rows[..1], DhConvention::Standard, true).unwrap();
    assert!(consistent.1.is_empty());
    assert!(Robot::from_dh("x", &[], DhConvention::Standard).is_err());
    assert!(DhConvention::parse("weird")
        .unwrap_err()
        .to_string()
        .contains("modified"));
}
