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

// ----------------------------------------------------------------------------------------
// operational-space dynamics and manipulability

use nalgebra::{Matrix2, Vector2};
use robodyn::algorithms::manipulability::{ManipulabilityKind, TaskAxes};

const XY: [bool; 6] = [true, true, false, false, false, false];

#[test]
fn two_link_operational_space_dynamics_match_closed_form() {
    // The course chapter's arm (equal lengths l, rods): H, h = C q̇ and G in closed form;
    // for the square 2×2 position Jacobian Λ = J⁻ᵀ H J⁻¹, μ = J⁻ᵀ h − Λ J̇ q̇, p = J⁻ᵀ G.
    let (m1, m2, l, g) = (1.3, 0.7, 0.8, 9.81);
    let robot = models::two_link(m1, m2, l, l, [0.0, 0.0]).unwrap();
    for (q1, q2, w1, w2) in [
        (0.3, 1.1, 0.5, -0.8),
        (-1.0, -2.0, 1.5, 0.2),
        (2.0, 0.4, 0.0, 0.0),
    ] {
        let (s1, c1, s2, c2) = (f64::sin(q1), f64::cos(q1), f64::sin(q2), f64::cos(q2));
        let (s12, c12) = (f64::sin(q1 + q2), f64::cos(q1 + q2));
        let l2 = l * l;
        let h = Matrix2::new(
            (m1 / 3.0 + 4.0 * m2 / 3.0 + m2 * c2) * l2,
            (m2 / 3.0 + m2 * c2 / 2.0) * l2,
            (m2 / 3.0 + m2 * c2 / 2.0) * l2,
            m2 * l2 / 3.0,
        );
        let cqd = Vector2::new(
            -m2 * l2 * s2 * (w1 * w2 + 0.5 * w2 * w2),
            0.5 * m2 * l2 * s2 * w1 * w1,
        );
        let grav = Vector2::new(
            (0.5 * m1 + m2) * g * l * c1 + 0.5 * m2 * g * l * c12,
            0.5 * m2 * g * l * c12,
        );
        let j = Matrix2::new(-l * s1 - l * s12, -l * s12, l * c1 + l * c12, l * c12);
        let w12 = w1 + w2;
        let jdqd = Vector2::new(
            -l * c1 * w1 * w1 - l * c12 * w12 * w12,
            -l * s1 * w1 * w1 - l * s12 * w12 * w12,
        );
        let jit = j.transpose().try_inverse().unwrap();
        let lambda = jit * h * jit.transpose();
        let mu = jit * cqd - lambda * jdqd;
        let p = jit * grav;
        let (lam, m, pp) = robot
            .task_space_dynamics(&[q1, q2], &[w1, w2], None, Some(XY), 0.0)
            .unwrap();
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-10 * (1.0 + b.abs());
        for r in 0..2 {
            assert!(close(m[r], mu[r]), "μ[{r}] {} vs {}", m[r], mu[r]);
            assert!(close(pp[r], p[r]), "p[{r}] {} vs {}", pp[r], p[r]);
            for c in 0..2 {
                assert!(close(lam[(r, c)], lambda[(r, c)]), "Λ {lam} vs {lambda}");
            }
        }
        // The default damping changes nothing away from singularities.
        let (lam_d, ..) = robot
            .task_space_dynamics(
                &[q1, q2],
                &[w1, w2],
                None,
                Some(XY),
                robodyn::algorithms::task_space_dynamics::DEFAULT_DAMPING,
            )
            .unwrap();
        assert!((lam_d - &lam).amax() < 1e-10 * lam.amax());
    }
}

#[test]
fn operational_force_reproduces_the_forward_dynamics() {
    // For any wrench F: q̈ = FD(q, q̇, JᵀF) and ẍ = J q̈ + J̇ q̇ satisfy F = Λ ẍ + μ + p,
    // for a square (Puma 560, Stanford) and a redundant (Panda) arm.
    for robot in [models::puma560(), models::stanford(), models::panda()] {
        let mut r = rng(400);
        let n = robot.n();
        for _ in 0..5 {
            let q = uniform(&mut r, n, -2.0, 2.0);
            let qd = uniform(&mut r, n, -1.5, 1.5);
            let f = DVector::from_vec(uniform(&mut r, 6, -20.0, 20.0));
            let j = robot.jacobian(&q, JacobianFrame::Base, None).unwrap();
            let tau = j.transpose() * &f;
            let qdd = robot
                .forward_dynamics(&q, &qd, tau.as_slice(), robodyn::ForwardDynamicsMethod::Aba)
                .unwrap();
            let xdd = robot
                .tool_acceleration(&q, &qd, qdd.as_slice(), None)
                .unwrap();
            let (lam, mu, p) = robot.task_space_dynamics(&q, &qd, None, None, 0.0).unwrap();
            let xdd = DVector::from_column_slice(xdd.as_slice());
            let back = &lam * xdd + mu + p;
            assert_close_v(
                &back,
                &f,
                1e-7,
                &format!("{}: F = Λẍ + μ + p", robot.name()),
            );
            // Λ⁻¹ = J H⁻¹ Jᵀ.
            let h = robot.mass_matrix(&q).unwrap();
            let inv = &j * h.try_inverse().unwrap() * j.transpose();
            assert_close(&(lam * inv), &DMatrix::identity(6, 6), 1e-7, "Λ Λ⁻¹");
        }
    }
}

#[test]
fn damped_inverse_is_finite_at_singularities() {
    // Puma 560 with the wrist straight (q5 = 0) is singular: J H⁻¹ Jᵀ loses rank.
    let robot = models::puma560();
    let q = [0.2, -0.5, 0.4, 0.3, 0.0, 0.1];
    let qd = [0.1; 6];
    for damping in [0.0, 1e-8, 1e-3] {
        let (lam, mu, p) = robot
            .task_space_dynamics(&q, &qd, None, None, damping)
            .unwrap();
        assert!(lam
            .iter()
            .chain(mu.iter())
            .chain(p.iter())
            .all(|x| x.is_finite()));
        assert!((&lam - lam.transpose()).amax() <= 1e-9 * lam.amax());
    }
    // The two-link arm has six task rows but two joints: Λ is the pseudo-inverse, finite.
    let arm = models::two_link(1.0, 1.0, 1.0, 1.0, [0.0, 0.0]).unwrap();
    let (lam, ..) = arm
        .task_space_dynamics(&[0.3, 0.0], &[0.0; 2], None, None, 1e-8)
        .unwrap();
    assert!(lam.iter().all(|x| x.is_finite()));
    // Bounded by 1/ε as it approaches the stretched-out singularity.
    let (lam_near, ..) = arm
        .task_space_dynamics(&[0.3, 1e-9], &[0.0; 2], None, Some(XY), 1e-3)
        .unwrap();
    assert!(lam_near.amax() < 1e4, "{lam_near}");
    assert!(arm
        .task_space_dynamics(&[0.3, 0.0], &[0.0; 2], None, None, -1.0)
        .is_err());
    assert!(arm
        .task_space_dynamics(&[0.3, 0.0], &[0.0; 2], None, None, f64::NAN)
        .is_err());
}

#[test]
fn manipulability_matches_closed_forms() {
    let (l1, l2) = (0.9, 0.6);
    let arm = models::two_link(1.0, 1.0, l1, l2, [0.0, 0.0]).unwrap();
    for q2 in [0.3, 1.2, -2.0, 0.0] {
        let w = arm
            .manipulability(
                &[0.4, q2],
                ManipulabilityKind::Yoshikawa,
                TaskAxes::Rows([true, true, false, false, false, false]),
                None,
            )
            .unwrap();
        // (compared squared: at q₂ = 0 the square root turns rounding into ~1e-8)
        assert!(
            (w * w - (l1 * l2 * f64::sin(q2)).powi(2)).abs() < 1e-14,
            "{w}"
        );
        let trans = arm
            .manipulability(
                &[0.4, q2],
                ManipulabilityKind::Yoshikawa,
                TaskAxes::Trans,
                None,
            )
            .unwrap();
        assert!(trans * trans < 1e-14, "the z row is zero: {trans}");
        // Six rows, two joints: rank 2 < 6.
        let all = arm
            .manipulability(
                &[0.4, q2],
                ManipulabilityKind::Yoshikawa,
                TaskAxes::All,
                None,
            )
            .unwrap();
        assert!(all * all < 1e-14);
        let asada = arm
            .manipulability(&[0.4, q2], ManipulabilityKind::Asada, TaskAxes::All, None)
            .unwrap();
        assert_eq!(asada, 0.0);
    }
    // A square arm: √det(JJᵀ) = |det J|; Asada's ratio lies in (0, 1].
    let puma = models::puma560();
    let q = [0.1, -0.6, 0.5, 0.4, 0.7, -0.2];
    let j = puma.jacobian(&q, JacobianFrame::Base, None).unwrap();
    let w = puma
        .manipulability(&q, ManipulabilityKind::Yoshikawa, TaskAxes::All, None)
        .unwrap();
    assert!((w - j.determinant().abs()).abs() < 1e-12 * (1.0 + w));
    let a = puma
        .manipulability(&q, ManipulabilityKind::Asada, TaskAxes::Trans, None)
        .unwrap();
    assert!(a > 0.0 && a <= 1.0);
}
