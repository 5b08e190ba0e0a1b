mod common;
use common::*;
use nalgebra::DVector;
use robodyn::lagrangian::{
    christoffel_symbols, equations_of_motion, mass_matrix_derivatives, Method,
};

#[test]
fn both_lagrangian_formulations_agree_with_newton_euler() {
    for robot in test_robots() {
        let n = robot.n();
        let mut r = rng(53);
        for _ in 0..3 {
            let s = random_state(&mut r, n);
            let h = robot.mass_matrix(&s.q).unwrap();
            let g = robot.gravity_torques(&s.q).unwrap();
            let c = robot.bias_torques(&s.q, &s.qd).unwrap() - &g;
            for method in [Method::Trace, Method::Jacobian] {
                let (hl, hv, gl) = equations_of_motion(&robot, &s.q, &s.qd, method).unwrap();
                let what = format!("{} {method:?}", robot.name());
                assert_close(&hl, &h, 1e-9, &format!("{what} H"));
                assert_close_v(&hv, &c, 1e-9, &format!("{what} h"));
                assert_close_v(&gl, &g, 1e-9, &format!("{what} G"));
            }
        }
    }
}

#[test]
fn christoffel_symbols_give_the_coriolis_matrix_and_dh_matches_finite_differences() {
    for robot in test_robots() {
        let n = robot.n();
        let mut r = rng(59);
        let s = random_state(&mut r, n);
        let gamma = christoffel_symbols(&robot, &s.q).unwrap();
        let c = robot.coriolis_matrix(&s.q, &s.qd).unwrap();
        let qd = DVector::from_column_slice(&s.qd);
        for i in 0..n {
            let row = gamma[i].transpose() * &qd; // Σₖ Γᵢⱼₖ q̇ₖ, j = 0..n
            for j in 0..n {
                assert!(
                    (row[j] - c[(i, j)]).abs() < 1e-9 * c.amax().max(1.0),
                    "{}: C[{i},{j}]",
                    robot.name()
                );
            }
        }
        let dh = mass_matrix_derivatives(&robot, &s.q).unwrap();
        for k in 0..n {
            let h = 1e-6;
            let fd = (robot.mass_matrix(&shifted(&s.q, &unit(n, k), h)).unwrap()
                - robot.mass_matrix(&shifted(&s.q, &unit(n, k), -h)).unwrap())
                / (2.0 * h);
            assert_close(&dh[k], &fd, 1e-7, &format!("{} ∂H/∂q{k}", robot.name()));
        }
    }
}
