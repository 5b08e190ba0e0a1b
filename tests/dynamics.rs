mod common;
use common::*;
use nalgebra::{DMatrix, DVector};
use robodyn::algorithms::{coriolis, crba, rnea};
use robodyn::{models, ForwardDynamicsMethod, JacobianFrame, Robot, Workspace};

fn dv(x: &[f64]) -> DVector<f64> {
    DVector::from_column_slice(x)
}

fn zero_gravity(robot: &Robot) -> Robot {
    robot.clone().with_gravity([0.0; 3]).unwrap()
}

/// The columns τ(q, 0, eⱼ) of inverse dynamics without gravity: H(q) column by column.
fn rnea_columns(free: &Robot, q: &[f64]) -> DMatrix<f64> {
    let n = free.n();
    let mut cols = DMatrix::zeros(n, n);
    for j in 0..n {
        let tau = free
            .inverse_dynamics(q, &vec![0.0; n], &unit(n, j), None)
            .unwrap();
        cols.set_column(j, &tau);
    }
    cols
}

#[test]
fn mass_matrix_columns_equal_rnea_with_unit_accelerations() {
    for robot in test_robots() {
        let n = robot.n();
        let free = zero_gravity(&robot);
        let mut r = rng(7);
        for _ in 0..5 {
            let q = uniform(&mut r, n, -3.0, 3.0);
            let h = robot.mass_matrix(&q).unwrap();
            let cols = rnea_columns(&free, &q);
            assert_close(&h, &cols, 1e-12, &format!("{} H columns", robot.name()));
            assert_close(&h, &h.transpose(), 1e-14, "H symmetric");
            assert!(
                h.clone().cholesky().is_some(),
                "{}: H not positive definite",
                robot.name()
            );
        }
    }
}

#[test]
fn mass_matrix_of_trees_with_siblings_and_chains_equals_rnea_columns() {
    // Each joint's column walks to the root alone or with joint i − 1's: i − 1 the parent
    // (1–2, 3–4, 8–9), a leaf sibling (5–6, 7–8), or neither (5 after 4).
    let a = [
        None,
        Some(0),
        Some(1),
        Some(1),
        Some(3),
        Some(0),
        Some(0),
        Some(6),
        Some(6),
    ];
    let mut b = a.to_vec();
    b.push(Some(8));
    for (seed, parents) in [(5, &a[..]), (6, &b[..])] {
        let robot = tree_with_parents(seed, parents);
        let n = robot.n();
        let free = zero_gravity(&robot);
        let mut r = rng(seed);
        for _ in 0..4 {
            let q = uniform(&mut r, n, -3.0, 3.0);
            let h = robot.mass_matrix(&q).unwrap();
            assert_close(
                &h,
                &rnea_columns(&free, &q),
                1e-12,
                &format!("tree {seed}: H columns"),
            );
            assert_eq!(h, h.transpose(), "tree {seed}: H symmetric");
            // Joints on different branches: zero.
            assert_eq!(
                (h[(2, 3)], h[(4, 5)], h[(5, 7)], h[(7, 8)]),
                (0.0, 0.0, 0.0, 0.0)
            );
            assert!(h[(1, 4)] != 0.0 && h[(6, 8)] != 0.0);
        }
        // Four states at a time walk the same pairs.
        let qs: Vec<f64> = (0..8).flat_map(|_| uniform(&mut r, n, -3.0, 3.0)).collect();
        let mut hb = vec![0.0; 8 * n * n];
        robodyn::batch::mass_matrix_batch(&robot, &qs, &mut hb).unwrap();
        for k in 0..8 {
            let h = robot.mass_matrix(&qs[k * n..(k + 1) * n]).unwrap();
            let row = DMatrix::from_row_slice(n, n, &hb[k * n * n..(k + 1) * n * n]);
            assert_close(&row, &h, 1e-14, &format!("tree {seed}: batch row {k}"));
        }
    }
}

#[test]
fn rnea_equals_h_qdd_plus_c_qd_plus_g() {
    for robot in test_robots() {
        let mut r = rng(11);
        for _ in 0..5 {
            let s = random_state(&mut r, robot.n());
            let tau = robot.inverse_dynamics(&s.q, &s.qd, &s.qdd, None).unwrap();
            let h = robot.mass_matrix(&s.q).unwrap();
            let c = robot.coriolis_matrix(&s.q, &s.qd).unwrap();
            let g = robot.gravity_torques(&s.q).unwrap();
            let sum = &h * dv(&s.qdd) + &c * dv(&s.qd) + &g;
            assert_close_v(
                &tau,
                &sum,
                1e-11,
                &format!("{} τ = Hq̈ + Cq̇ + G", robot.name()),
            );
            let bias = robot.bias_torques(&s.q, &s.qd).unwrap();
            assert_close_v(&bias, &(&c * dv(&s.qd) + &g), 1e-11, "bias");
        }
    }
}

#[test]
fn forward_dynamics_inverts_inverse_dynamics() {
    for robot in test_robots() {
        let mut r = rng(13);
        for _ in 0..5 {
            let s = random_state(&mut r, robot.n());
            let tau = robot.inverse_dynamics(&s.q, &s.qd, &s.qdd, None).unwrap();
            for method in [ForwardDynamicsMethod::Aba, ForwardDynamicsMethod::Cholesky] {
                let qdd = robot
                    .forward_dynamics(&s.q, &s.qd, tau.as_slice(), method)
                    .unwrap();
                assert_close_v(
                    &qdd,
                    &dv(&s.qdd),
                    1e-9,
                    &format!("{} {method:?}", robot.name()),
                );
            }
        }
    }
}

#[test]
fn kinetic_energy_is_half_qd_h_qd() {
    for robot in test_robots() {
        let mut r = rng(17);
        for _ in 0..5 {
            let s = random_state(&mut r, robot.n());
            let h = robot.mass_matrix(&s.q).unwrap();
            let qd = dv(&s.qd);
            let k = 0.5 * qd.dot(&(&h * &qd));
            let ke = robot.kinetic_energy(&s.q, &s.qd).unwrap();
            assert!(
                (k - ke).abs() <= 1e-12 * k.abs().max(1.0),
                "{}: {k} vs {ke}",
                robot.name()
            );
        }
    }
}

#[test]
fn gravity_torques_are_the_gradient_of_potential_energy() {
    for robot in test_robots() {
        let n = robot.n();
        let mut r = rng(19);
        let q = uniform(&mut r, n, -3.0, 3.0);
        let g = robot.gravity_torques(&q).unwrap();
        let h = 1e-6;
        let fd = DVector::from_fn(n, |k, _| {
            (robot
                .potential_energy(&shifted(&q, &unit(n, k), h))
                .unwrap()
                - robot
                    .potential_energy(&shifted(&q, &unit(n, k), -h))
                    .unwrap())
                / (2.0 * h)
        });
        assert_close_v(&g, &fd, 1e-7, &format!("{} G = ∂P/∂q", robot.name()));
    }
}

#[test]
fn hdot_minus_2c_is_skew_symmetric() {
    for robot in test_robots() {
        let n = robot.n();
        let mut r = rng(23);
        for _ in 0..3 {
            let s = random_state(&mut r, n);
            let h = 1e-6;
            let hdot = (robot.mass_matrix(&shifted(&s.q, &s.qd, h)).unwrap()
                - robot.mass_matrix(&shifted(&s.q, &s.qd, -h)).unwrap())
                / (2.0 * h);
            let c = robot.coriolis_matrix(&s.q, &s.qd).unwrap();
            let n_mat = &hdot - 2.0 * &c;
            let scale = hdot.amax().max(1.0);
            assert!(
                (&n_mat + n_mat.transpose()).amax() < 1e-6 * scale,
                "{}: Ḣ − 2C not skew",
                robot.name()
            );
            // Christoffel C also satisfies Ḣ = C + Cᵀ.
            assert!((&hdot - (&c + c.transpose())).amax() < 1e-6 * scale);
        }
    }
}

#[test]
fn tool_wrench_adds_jt_f() {
    for robot in test_robots() {
        let n = robot.n();
        let mut r = rng(29);
        let s = random_state(&mut r, n);
        let w = uniform(&mut r, 6, -5.0, 5.0);
        let with = robot
            .inverse_dynamics(&s.q, &s.qd, &s.qdd, Some(&w))
            .unwrap();
        let without = robot.inverse_dynamics(&s.q, &s.qd, &s.qdd, None).unwrap();
        let j = robot.jacobian(&s.q, JacobianFrame::Base, None).unwrap();
        let jtf = j.tr_mul(&dv(&w));
        assert_close_v(
            &(with - without),
            &jtf,
            1e-11,
            &format!("{} f_tip", robot.name()),
        );
        assert_close_v(
            &robot.static_torques(&s.q, &w, None).unwrap(),
            &jtf,
            1e-14,
            "static_torques",
        );
    }
}

/// The course chapter's closed-form τ for the two-link arm with l₁ = l₂ = l (page 27), with I_act.
#[test]
fn two_link_matches_the_seed_closed_form() {
    let (m1, m2, l, g, ia1, ia2) = (1.7, 0.9, 0.8, 9.81, 0.05, 0.02);
    let robot = models::two_link(m1, m2, l, l, [ia1, ia2]).unwrap();
    let mut r = rng(31);
    for _ in 0..10 {
        let s = random_state(&mut r, 2);
        let (q1, q2) = (s.q[0], s.q[1]);
        let (qd1, qd2) = (s.qd[0], s.qd[1]);
        let (qdd1, qdd2) = (s.qdd[0], s.qdd[1]);
        let (c1, c2, s2, c12) = (q1.cos(), q2.cos(), q2.sin(), (q1 + q2).cos());
        let l2 = l * l;
        let tau1 = (m1 / 3.0 + 4.0 * m2 / 3.0 + m2 * c2) * l2 * qdd1
            + (m2 / 3.0 + m2 * c2 / 2.0) * l2 * qdd2
            - m2 * l2 * s2 * (qd1 * qd2 + 0.5 * qd2 * qd2)
            + (m1 / 2.0 + m2) * g * l * c1
            + 0.5 * m2 * g * l * c12
            + ia1 * qdd1;
        let tau2 = (m2 / 3.0 + m2 * c2 / 2.0) * l2 * qdd1
            + m2 * l2 / 3.0 * qdd2
            + 0.5 * m2 * l2 * s2 * qd1 * qd1
            + 0.5 * m2 * g * l * c12
            + ia2 * qdd2;
        let tau = robot.inverse_dynamics(&s.q, &s.qd, &s.qdd, None).unwrap();
        assert!(
            (tau[0] - tau1).abs() < 1e-12 && (tau[1] - tau2).abs() < 1e-12,
            "{tau} vs ({tau1}, {tau2})"
        );
    }
}

/// Ex. 4.2: (M + m)ẍ + ml cos θ θ̈ − ml sin θ θ̇² = F; ml cos θ ẍ + ml²θ̈ + mgl sin θ = τ.
#[test]
fn cart_pendulum_matches_closed_form() {
    let (cm, m, l, g) = (2.0, 0.5, 0.8, 9.81);
    let robot = models::cart_pendulum(cm, m, l).unwrap();
    let mut r = rng(37);
    for _ in 0..10 {
        let s = random_state(&mut r, 2);
        let (th, thd) = (s.q[1], s.qd[1]);
        let (xdd, thdd) = (s.qdd[0], s.qdd[1]);
        let f = (cm + m) * xdd + m * l * th.cos() * thdd - m * l * th.sin() * thd * thd;
        let t = m * l * th.cos() * xdd + m * l * l * thdd + m * g * l * th.sin();
        let tau = robot.inverse_dynamics(&s.q, &s.qd, &s.qdd, None).unwrap();
        assert!(
            (tau[0] - f).abs() < 1e-12 && (tau[1] - t).abs() < 1e-12,
            "{tau} vs ({f}, {t})"
        );
    }
}

/// Ex. 4.3, point masses at the link ends, θ₁ from the downward vertical, θ₂ relative.
#[test]
fn double_pendulum_matches_closed_form() {
    let (m1, m2, l1, l2, g) = (1.0, 2.0, 0.5, 0.7, 9.81);
    let robot = models::double_pendulum(m1, m2, l1, l2).unwrap();
    let mut r = rng(41);
    for _ in 0..10 {
        let s = random_state(&mut r, 2);
        let (t1, t2) = (s.q[0], s.q[1]);
        let (d1, d2) = (s.qd[0], s.qd[1]);
        let (a1, a2) = (s.qdd[0], s.qdd[1]);
        let (c2, s2) = (t2.cos(), t2.sin());
        let h11 = (m1 + m2) * l1 * l1 + m2 * l2 * l2 + 2.0 * m2 * l1 * l2 * c2;
        let h12 = m2 * l2 * l2 + m2 * l1 * l2 * c2;
        let h22 = m2 * l2 * l2;
        let tau1 = h11 * a1 + h12 * a2 - m2 * l1 * l2 * s2 * (2.0 * d1 * d2 + d2 * d2)
            + (m1 + m2) * g * l1 * t1.sin()
            + m2 * g * l2 * (t1 + t2).sin();
        let tau2 =
            h12 * a1 + h22 * a2 + m2 * l1 * l2 * s2 * d1 * d1 + m2 * g * l2 * (t1 + t2).sin();
        let tau = robot.inverse_dynamics(&s.q, &s.qd, &s.qdd, None).unwrap();
        assert!(
            (tau[0] - tau1).abs() < 1e-12 && (tau[1] - tau2).abs() < 1e-12,
            "{tau} vs ({tau1}, {tau2})"
        );
    }
}

#[test]
fn in_place_algorithms_reuse_one_workspace() {
    let robot = random_tree(4, 8, true);
    let mut ws = Workspace::new(&robot);
    let mut r = rng(43);
    for _ in 0..3 {
        let s = random_state(&mut r, 8);
        let a = rnea::rnea(&robot, &mut ws, &s.q, &s.qd, &s.qdd, None)
            .unwrap()
            .clone();
        assert_close_v(
            &a,
            &robot.inverse_dynamics(&s.q, &s.qd, &s.qdd, None).unwrap(),
            1e-14,
            "rnea in place",
        );
        let h = crba::crba(&robot, &mut ws, &s.q).unwrap().clone();
        assert_close(
            &h,
            &robot.mass_matrix(&s.q).unwrap(),
            1e-14,
            "crba in place",
        );
        let c = coriolis::coriolis_matrix(&robot, &mut ws, &s.q, &s.qd).unwrap();
        assert_close(
            &c,
            &robot.coriolis_matrix(&s.q, &s.qd).unwrap(),
            1e-14,
            "coriolis in place",
        );
    }
    let other = models::puma560();
    assert!(
        rnea::rnea(&other, &mut ws, &[0.0; 6], &[0.0; 6], &[0.0; 6], None)
            .unwrap_err()
            .to_string()
            .contains("workspace")
    );
}

#[test]
fn singular_mass_matrix_is_an_error() {
    use robodyn::{DHLink, DhConvention};
    let massless = [
        DHLink::revolute(1.0, 0.0, 0.0, 0.0),
        DHLink::revolute(1.0, 0.0, 0.0, 0.0),
    ];
    let robot = Robot::from_dh("massless", &massless, DhConvention::Standard).unwrap();
    for method in [ForwardDynamicsMethod::Aba, ForwardDynamicsMethod::Cholesky] {
        let e = robot
            .forward_dynamics(&[0.0, 0.0], &[0.0, 0.0], &[1.0, 1.0], method)
            .unwrap_err()
            .to_string();
        assert!(e.contains("singular"), "{e}");
    }
}

#[test]
fn payload_limit_saturates_a_joint() {
    let robot = models::two_link(1.0, 1.0, 1.0, 1.0, [0.0, 0.0]).unwrap();
    let q = [0.0, 0.0];
    // Horizontal arm: G = (2·g·1 + ... ) ; payload at 2 m loads joint 1 with 2g per kg.
    let limits = [100.0, 100.0];
    let m = robot.max_payload(&q, &limits).unwrap();
    let g = robot.gravity_torques(&q).unwrap();
    let tau = robot
        .static_torques(&q, &[0.0, m * 9.81, 0.0, 0.0, 0.0, 0.0], None)
        .unwrap()
        + g;
    assert!((tau.amax() - 100.0).abs() < 1e-9, "{tau}");
    assert!(robot.max_payload(&q, &[1.0, 1.0]).is_err());
}

#[test]
fn mass_matrix_derivatives_are_the_inverse_dynamics_derivatives_of_its_columns() {
    use robodyn::algorithms::mass_matrix_derivatives::mass_matrix_derivatives_into;
    use robodyn::algorithms::rnea_derivatives::rnea_derivatives;
    // A serial arm and (with URDF support) a tree with a prismatic joint.
    #[allow(unused_mut)]
    let mut robots = vec![robodyn::models::puma560()];
    #[cfg(feature = "urdf")]
    robots.push(robodyn::Robot::from_urdf_string(
        r#"<robot name="t"><link name="b"/>
        <link name="a"><inertial><origin xyz="0.1 0 0.05"/><mass value="2"/><inertia ixx="0.1" ixy="0.01" ixz="0" iyy="0.2" iyz="0" izz="0.15"/></inertial></link>
        <link name="c"><inertial><origin xyz="0 0.1 0"/><mass value="1"/><inertia ixx="0.05" ixy="0" ixz="0.01" iyy="0.04" iyz="0" izz="0.03"/></inertial></link>
        <link name="d"><inertial><origin xyz="0 0 0.1"/><mass value="0.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial></link>
        <link name="e"><inertial><origin xyz="0.05 0 0"/><mass value="0.7"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.02"/></inertial></link>
        <joint name="j1" type="revolute"><parent link="b"/><child link="a"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
        <joint name="j2" type="prismatic"><parent link="a"/><child link="c"/><origin xyz="0.2 0 0" rpy="0.3 0 0"/><axis xyz="0.6 0.8 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        <joint name="j3" type="revolute"><parent link="c"/><child link="d"/><origin xyz="0 0.3 0"/><axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
        <joint name="j4" type="revolute"><parent link="a"/><child link="e"/><origin xyz="0 0 0.2" rpy="0 0.4 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
        </robot>"#,
        None,
    )
    .unwrap());
    for robot in robots {
        let n = robot.n();
        let free = robot.clone().with_gravity([0.0; 3]).unwrap();
        let mut ws = Workspace::new(&robot);
        let mut dh = vec![0.0; n * n * n];
        for seed in 0..3 {
            let q: Vec<f64> = (0..n)
                .map(|i| ((i + 7 * seed) as f64 * 0.77).sin())
                .collect();
            mass_matrix_derivatives_into(&robot, &mut ws, &q, &mut dh).unwrap();
            let mut wf = Workspace::new(&free);
            for k in 0..n {
                let mut e = vec![0.0; n];
                e[k] = 1.0;
                let (dq, _) =
                    rnea_derivatives(&free, &mut wf, &q, &vec![0.0; n], &e, None, false).unwrap();
                for i in 0..n {
                    for j in 0..n {
                        let got = dh[(i * n + k) * n + j];
                        assert!(
                            (got - dq[(i, j)]).abs() < 1e-12,
                            "dH[{i},{k},{j}] {got} vs {}",
                            dq[(i, j)]
                        );
                    }
                }
            }
        }
    }
}
