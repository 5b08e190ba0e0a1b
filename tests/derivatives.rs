//! The derivatives of the dynamics against central finite differences of robodyn's own
//! functions, H⁻¹ against H, the step Jacobians against the simulator's own step, and the
//! batch forms row by row against the one-state ones.

mod common;
use common::*;
use nalgebra::{DMatrix, DVector};
use robodyn::algorithms::linearize::StepMethod;
use robodyn::simulate::{simulate, Integrator, SimulationOptions, TorqueSource};
use robodyn::{batch, models, ForwardDynamicsMethod, Robot, Workspace};

const H: f64 = 1e-6;

/// Central differences of `f` (a vector function of x) along every coordinate.
fn central(x: &[f64], m: usize, f: impl Fn(&[f64]) -> DVector<f64>) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(m, x.len());
    for j in 0..x.len() {
        let e = unit(x.len(), j);
        let d = (f(&shifted(x, &e, H)) - f(&shifted(x, &e, -H))) / (2.0 * H);
        out.set_column(j, &d);
    }
    out
}

fn with_friction(robot: &Robot, qd: &[f64], tau: DVector<f64>) -> DVector<f64> {
    let mut tf = vec![0.0; robot.n()];
    robot.friction_torques_into(qd, &mut tf).unwrap();
    tau - DVector::from_column_slice(&tf)
}

fn robots() -> Vec<Robot> {
    let mut v = test_robots();
    v.push(random_tree(11, 6, true));
    v
}

#[test]
fn inverse_dynamics_derivatives_equal_central_differences() {
    for robot in robots() {
        let n = robot.n();
        let mut r = rng(21);
        for trial in 0..4 {
            let s = random_state(&mut r, n);
            let friction = trial % 2 == 1;
            let wrench = uniform(&mut r, 6, -5.0, 5.0);
            let f_tip = (trial >= 2).then_some(wrench.as_slice());
            let tau = |q: &[f64], qd: &[f64]| {
                let t = robot.inverse_dynamics(q, qd, &s.qdd, f_tip).unwrap();
                if friction {
                    with_friction(&robot, qd, t)
                } else {
                    t
                }
            };
            let (dq, dqd) = robot
                .inverse_dynamics_derivatives(&s.q, &s.qd, &s.qdd, f_tip, friction)
                .unwrap();
            let fq = central(&s.q, n, |q| tau(q, &s.qd));
            let fv = central(&s.qd, n, |qd| tau(&s.q, qd));
            let what = format!("{} trial {trial}", robot.name());
            assert_close(&dq, &fq, 1e-6, &format!("dtau/dq {what}"));
            assert_close(&dqd, &fv, 1e-6, &format!("dtau/dqd {what}"));
        }
    }
}

#[test]
fn viscous_friction_adds_its_coefficients_to_dtau_dqd() {
    let puma = models::puma560();
    let n = puma.n();
    let (q, qd, qdd) = (vec![0.2; n], vec![0.5; n], vec![0.1; n]);
    let (_, plain) = puma
        .inverse_dynamics_derivatives(&q, &qd, &qdd, None, false)
        .unwrap();
    let (_, with) = puma
        .inverse_dynamics_derivatives(&q, &qd, &qdd, None, true)
        .unwrap();
    let b = DMatrix::from_diagonal(&DVector::from_iterator(
        n,
        puma.joints().iter().map(|j| j.friction.viscous),
    ));
    assert!(b.amax() > 0.0);
    assert_close(&(with - plain), &b, 1e-12, "friction");
}

#[test]
fn mass_matrix_inverse_times_mass_matrix_is_the_identity() {
    for robot in robots() {
        let n = robot.n();
        let mut r = rng(5);
        for _ in 0..4 {
            let q = uniform(&mut r, n, -3.0, 3.0);
            let h = robot.mass_matrix(&q).unwrap();
            let minv = robot.mass_matrix_inverse(&q).unwrap();
            assert_eq!(minv, minv.transpose(), "{}: symmetric", robot.name());
            let expected = h.clone().cholesky().unwrap().inverse();
            assert_close(&minv, &expected, 1e-9, &format!("{} H⁻¹", robot.name()));
            assert_close(
                &(&minv * &h),
                &DMatrix::identity(n, n),
                1e-9,
                &format!("{} H⁻¹H", robot.name()),
            );
        }
    }
}

#[test]
fn forward_dynamics_derivatives_equal_central_differences() {
    for robot in robots() {
        let n = robot.n();
        let mut r = rng(33);
        for trial in 0..3 {
            let s = random_state(&mut r, n);
            let friction = trial == 2;
            let tau = uniform(&mut r, n, -3.0, 3.0);
            let fd = |q: &[f64], qd: &[f64], t: &[f64]| {
                let mut ws = Workspace::new(&robot);
                robodyn::algorithms::forward_dynamics::forward_dynamics_with_friction(
                    &robot,
                    &mut ws,
                    q,
                    qd,
                    t,
                    ForwardDynamicsMethod::Aba,
                )
                .cloned()
                .unwrap()
            };
            let fd = |q: &[f64], qd: &[f64], t: &[f64]| {
                if friction {
                    fd(q, qd, t)
                } else {
                    robot
                        .forward_dynamics(q, qd, t, ForwardDynamicsMethod::Aba)
                        .unwrap()
                }
            };
            let (dq, dqd, dtau) = robot
                .forward_dynamics_derivatives(&s.q, &s.qd, &tau, friction)
                .unwrap();
            let what = format!("{} trial {trial}", robot.name());
            assert_close(&dq, &central(&s.q, n, |q| fd(q, &s.qd, &tau)), 1e-6, &what);
            assert_close(
                &dqd,
                &central(&s.qd, n, |qd| fd(&s.q, qd, &tau)),
                1e-6,
                &what,
            );
            assert_close(
                &dtau,
                &central(&tau, n, |t| fd(&s.q, &s.qd, t)),
                1e-6,
                &what,
            );
        }
    }
}

#[test]
fn linearize_stacks_the_forward_dynamics_derivatives() {
    for robot in robots() {
        let n = robot.n();
        let mut r = rng(8);
        let s = random_state(&mut r, n);
        let tau = uniform(&mut r, n, -1.0, 1.0);
        let friction = robot.n() % 2 == 0;
        let (a, b) = robot.linearize(&s.q, &s.qd, &tau, friction).unwrap();
        let (dq, dqd, minv) = robot
            .forward_dynamics_derivatives(&s.q, &s.qd, &tau, friction)
            .unwrap();
        let mut ea = DMatrix::zeros(2 * n, 2 * n);
        ea.view_mut((0, n), (n, n)).fill_with_identity();
        ea.view_mut((n, 0), (n, n)).copy_from(&dq);
        ea.view_mut((n, n), (n, n)).copy_from(&dqd);
        let mut eb = DMatrix::zeros(2 * n, n);
        eb.view_mut((n, 0), (n, n)).copy_from(&minv);
        assert_eq!(a, ea);
        assert_eq!(b, eb);
    }
}

/// One step of the simulator from (q, q̇) under constant τ, as x' = [q'; q̇'].
fn sim_step(robot: &Robot, x: &[f64], tau: &[f64], dt: f64, method: Integrator) -> DVector<f64> {
    sim_step_with(robot, x, tau, dt, method, false)
}

/// [`sim_step`] with joint friction on or off (the exact sign law of Coulomb friction).
fn sim_step_with(
    robot: &Robot,
    x: &[f64],
    tau: &[f64],
    dt: f64,
    method: Integrator,
    friction: bool,
) -> DVector<f64> {
    let n = robot.n();
    let options = SimulationOptions {
        dt,
        integrator: method,
        friction,
        friction_velocity: 0.0,
        ..Default::default()
    };
    let src = TorqueSource::Constant(tau.to_vec());
    let sim = simulate(robot, &x[..n], &x[n..], dt, src, options, None).unwrap();
    let last = sim.len() - 1;
    let mut out = DVector::zeros(2 * n);
    out.rows_mut(0, n).copy_from_slice(sim.q_at(last));
    out.rows_mut(n, n).copy_from_slice(sim.qd_at(last));
    out
}

#[test]
fn step_derivatives_equal_central_differences_of_the_simulator_step() {
    for robot in robots() {
        let n = robot.n();
        let mut r = rng(9);
        let s = random_state(&mut r, n);
        let tau = uniform(&mut r, n, -1.0, 1.0);
        let x: Vec<f64> = s.q.iter().chain(&s.qd).copied().collect();
        for (method, integrator) in [
            (StepMethod::SemiImplicitEuler, Integrator::SemiImplicitEuler),
            (StepMethod::Rk4, Integrator::Rk4),
        ] {
            let dt = 0.01;
            let (ad, bd) = robot
                .step_derivatives(&s.q, &s.qd, &tau, dt, method, false)
                .unwrap();
            let fx = central(&x, 2 * n, |x| sim_step(&robot, x, &tau, dt, integrator));
            let fu = central(&tau, 2 * n, |t| sim_step(&robot, &x, t, dt, integrator));
            let what = format!("{} {method:?}", robot.name());
            assert_close(&ad, &fx, 1e-6, &format!("A_d {what}"));
            assert_close(&bd, &fu, 1e-6, &format!("B_d {what}"));
        }
    }
}

#[test]
fn step_derivatives_with_friction_equal_central_differences_of_the_simulator_step() {
    // The Puma 560 has viscous and Coulomb friction on every joint.
    let robot = models::puma560();
    let n = robot.n();
    assert!(robot
        .joints()
        .iter()
        .all(|j| j.friction.viscous > 0.0 && j.friction.coulomb_positive > 0.0));
    let mut r = rng(31);
    let s = random_state(&mut r, n);
    // Joint speeds well away from zero, so that no Coulomb term switches within a step.
    let qd: Vec<f64> = s.qd.iter().map(|v| v.signum() * (1.0 + v.abs())).collect();
    let tau = uniform(&mut r, n, -1.0, 1.0);
    let x: Vec<f64> = s.q.iter().chain(&qd).copied().collect();
    for (method, integrator) in [
        (StepMethod::SemiImplicitEuler, Integrator::SemiImplicitEuler),
        (StepMethod::Rk4, Integrator::Rk4),
    ] {
        let dt = 0.005;
        let step = |x: &[f64], t: &[f64]| sim_step_with(&robot, x, t, dt, integrator, true);
        let (ad, bd) = robot
            .step_derivatives(&s.q, &qd, &tau, dt, method, true)
            .unwrap();
        let fx = central(&x, 2 * n, |x| step(x, &tau));
        let fu = central(&tau, 2 * n, |t| step(&x, t));
        assert_close(&ad, &fx, 1e-6, &format!("A_d with friction {method:?}"));
        assert_close(&bd, &fu, 1e-6, &format!("B_d with friction {method:?}"));
        // Without friction the Jacobians differ (the viscous term is not small).
        let (plain, _) = robot
            .step_derivatives(&s.q, &qd, &tau, dt, method, false)
            .unwrap();
        assert!((plain - &ad).amax() > 1e-4 * ad.amax());
    }
    // The continuous-time A with friction: ∂q̈/∂q̇ of forward dynamics with friction.
    let (a, _) = robot.linearize(&s.q, &qd, &tau, true).unwrap();
    let fdyn = |q: &[f64], v: &[f64]| {
        let mut ws = Workspace::new(&robot);
        robodyn::algorithms::forward_dynamics::forward_dynamics_with_friction(
            &robot,
            &mut ws,
            q,
            v,
            &tau,
            ForwardDynamicsMethod::Aba,
        )
        .unwrap()
        .clone()
    };
    let fv = central(&qd, n, |v| fdyn(&s.q, v));
    let fq = central(&s.q, n, |q| fdyn(q, &qd));
    assert_close(
        &a.view((n, n), (n, n)).into_owned(),
        &fv,
        1e-6,
        "dqdd/dqd friction",
    );
    assert_close(
        &a.view((n, 0), (n, n)).into_owned(),
        &fq,
        1e-6,
        "dqdd/dq friction",
    );
}

#[test]
fn tool_wrench_batches_equal_one_state_calls_row_by_row() {
    // Every remainder after the groups of four and more than one group, on a chain and a
    // tree with prismatic joints and general axes; a wrench per row and one shared.
    let rm = |m: &DMatrix<f64>| -> Vec<f64> { m.transpose().as_slice().to_vec() };
    for robot in [models::panda(), random_tree(4, 8, true)] {
        let n = robot.n();
        for rows in [1, 2, 3, 4, 5, 6, 7, 11] {
            let mut r = rng(5 + rows as u64);
            let q = uniform(&mut r, rows * n, -2.0, 2.0);
            let qd = uniform(&mut r, rows * n, -2.0, 2.0);
            let qdd = uniform(&mut r, rows * n, -2.0, 2.0);
            let per_row = uniform(&mut r, rows * 6, -5.0, 5.0);
            let shared = uniform(&mut r, 6, -5.0, 5.0);
            for (wrenches, per, friction) in [(&per_row[..], 6, false), (&shared[..], 0, true)] {
                let mut out = vec![0.0; rows * 2 * n * n];
                batch::inverse_dynamics_derivatives_batch(
                    &robot,
                    &q,
                    &qd,
                    &qdd,
                    Some(wrenches),
                    friction,
                    &mut out,
                )
                .unwrap();
                for k in 0..rows {
                    let w = &wrenches[k * per..k * per + 6];
                    let (qk, qdk, ak) = (&q[k * n..][..n], &qd[k * n..][..n], &qdd[k * n..][..n]);
                    let (a, b) = robot
                        .inverse_dynamics_derivatives(qk, qdk, ak, Some(w), friction)
                        .unwrap();
                    let want = [rm(&a), rm(&b)].concat();
                    let got = &out[k * 2 * n * n..][..2 * n * n];
                    assert_rows_close(got, &want, 1e-12, &format!("{rows} rows, row {k}"));
                    // The wrench matters: without it ∂τ/∂q differs.
                    let (plain, _) = robot
                        .inverse_dynamics_derivatives(qk, qdk, ak, None, friction)
                        .unwrap();
                    assert!((plain - a).amax() > 1e-6);
                }
            }
        }
    }
    let robot = models::panda();
    let n = robot.n();
    let rows = 8;
    let mut r = rng(5);
    let q = uniform(&mut r, rows * n, -2.0, 2.0);
    let mut per_row = uniform(&mut r, rows * 6, -5.0, 5.0);
    let mut out = vec![0.0; rows * 2 * n * n];
    let e = batch::inverse_dynamics_derivatives_batch(
        &robot,
        &q,
        &q,
        &q,
        Some(&per_row[..7]),
        false,
        &mut out,
    )
    .unwrap_err();
    assert!(e.to_string().contains("f_tip"), "{e}");
    // A wrench that is not finite in a group of four names its row.
    per_row[5 * 6 + 4] = f64::INFINITY;
    let e = batch::inverse_dynamics_derivatives_batch(
        &robot,
        &q,
        &q,
        &q,
        Some(&per_row),
        false,
        &mut out,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("f_tip") && e.contains("row 5"), "{e}");
}

/// `got` equals `want` to rounding: the largest difference at most `tol` times the largest
/// |entry| of `want` (the four-state kernels sum in the same order as the one-state ones,
/// but their compiled arithmetic may contract differently).
fn assert_rows_close(got: &[f64], want: &[f64], tol: f64, what: &str) {
    assert_eq!(got.len(), want.len(), "{what}");
    let scale = want.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    let err = got
        .iter()
        .zip(want)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(err <= tol * scale, "{what}: {err:e} (scale {scale:e})");
}

#[test]
fn batches_equal_one_state_calls_row_by_row() {
    // A chain, and a tree with prismatic joints and general axes.
    for robot in [models::panda(), random_tree(4, 8, true)] {
        let n = robot.n();
        // Two groups of four states and three more.
        let rows = 11;
        let mut r = rng(2);
        let q = uniform(&mut r, rows * n, -2.0, 2.0);
        let qd = uniform(&mut r, rows * n, -2.0, 2.0);
        let x = uniform(&mut r, rows * n, -2.0, 2.0);
        let mut id = vec![0.0; rows * 2 * n * n];
        batch::inverse_dynamics_derivatives_batch(&robot, &q, &qd, &x, None, true, &mut id)
            .unwrap();
        let mut fd = vec![0.0; rows * 3 * n * n];
        batch::forward_dynamics_derivatives_batch(&robot, &q, &qd, &x, false, &mut fd).unwrap();
        let mut fdf = vec![0.0; rows * 3 * n * n];
        batch::forward_dynamics_derivatives_batch(&robot, &q, &qd, &x, true, &mut fdf).unwrap();
        let mut mi = vec![0.0; rows * n * n];
        batch::mass_matrix_inverse_batch(&robot, &q, &mut mi).unwrap();
        let mut lin = vec![0.0; rows * 6 * n * n];
        batch::linearize_batch(&robot, &q, &qd, &x, None, true, &mut lin).unwrap();
        let mut st = vec![0.0; rows * 6 * n * n];
        let step = Some((0.01, StepMethod::Rk4));
        batch::linearize_batch(&robot, &q, &qd, &x, step, false, &mut st).unwrap();
        let mut stf = vec![0.0; rows * 6 * n * n];
        batch::linearize_batch(&robot, &q, &qd, &x, step, true, &mut stf).unwrap();
        let mut eu = vec![0.0; rows * 6 * n * n];
        let euler = Some((0.01, StepMethod::SemiImplicitEuler));
        batch::linearize_batch(&robot, &q, &qd, &x, euler, true, &mut eu).unwrap();
        let rm = |m: &DMatrix<f64>| -> Vec<f64> { m.transpose().as_slice().to_vec() };
        for k in 0..rows {
            let (qk, qdk, xk) = (&q[k * n..][..n], &qd[k * n..][..n], &x[k * n..][..n]);
            let (a, b) = robot
                .inverse_dynamics_derivatives(qk, qdk, xk, None, true)
                .unwrap();
            // Four states per kernel call for rows 0..8, one at a time for the rest: equal
            // to rounding.
            let want = [rm(&a), rm(&b)].concat();
            let got = &id[k * 2 * n * n..][..2 * n * n];
            assert_rows_close(got, &want, 1e-12, &format!("row {k} dtau"));
            for (out, friction) in [(&fd, false), (&fdf, true)] {
                let (a, b, c) = robot
                    .forward_dynamics_derivatives(qk, qdk, xk, friction)
                    .unwrap();
                let want = [rm(&a), rm(&b), rm(&c)].concat();
                let got = &out[k * 3 * n * n..][..3 * n * n];
                assert_rows_close(got, &want, 1e-11, &format!("row {k} dqdd {friction}"));
            }
            let want = rm(&robot.mass_matrix_inverse(qk).unwrap());
            assert_rows_close(
                &mi[k * n * n..][..n * n],
                &want,
                1e-12,
                &format!("row {k} minv"),
            );
            let (a, b) = robot.linearize(qk, qdk, xk, true).unwrap();
            let want = [rm(&a), rm(&b)].concat();
            let got = &lin[k * 6 * n * n..][..6 * n * n];
            assert_rows_close(got, &want, 1e-11, &format!("row {k} linearize"));
            for (out, friction) in [(&st, false), (&stf, true)] {
                let (a, b) = robot
                    .step_derivatives(qk, qdk, xk, 0.01, StepMethod::Rk4, friction)
                    .unwrap();
                let want = [rm(&a), rm(&b)].concat();
                let got = &out[k * 6 * n * n..][..6 * n * n];
                assert_rows_close(got, &want, 1e-11, &format!("row {k} rk4 {friction}"));
            }
            let (a, b) = robot
                .step_derivatives(qk, qdk, xk, 0.01, StepMethod::SemiImplicitEuler, true)
                .unwrap();
            let want = [rm(&a), rm(&b)].concat();
            let got = &eu[k * 6 * n * n..][..6 * n * n];
            assert_rows_close(got, &want, 1e-11, &format!("row {k} euler"));
        }
    }
}

#[test]
fn four_state_rows_equal_one_state_calls_for_every_batch_size() {
    // Every remainder after the groups of four, and a batch large enough to run on
    // several threads.
    let robot = random_tree(9, 7, true);
    let n = robot.n();
    let rm = |m: &DMatrix<f64>| -> Vec<f64> { m.transpose().as_slice().to_vec() };
    for rows in [1, 2, 3, 4, 5, 6, 7, 70] {
        let mut r = rng(rows as u64);
        let q = uniform(&mut r, rows * n, -3.0, 3.0);
        let qd = uniform(&mut r, rows * n, -2.0, 2.0);
        let tau = uniform(&mut r, rows * n, -5.0, 5.0);
        let mut fd = vec![0.0; rows * 3 * n * n];
        batch::forward_dynamics_derivatives_rows(&robot, &q, &qd, &tau, false, &mut fd).unwrap();
        let mut mi = vec![0.0; rows * n * n];
        batch::mass_matrix_inverse_rows(&robot, &q, &mut mi).unwrap();
        let mut st = vec![0.0; rows * 6 * n * n];
        let step = Some((0.02, StepMethod::Rk4));
        batch::linearize_rows(&robot, &q, &qd, &tau, step, true, &mut st).unwrap();
        for k in 0..rows {
            let (qk, qdk, tk) = (&q[k * n..][..n], &qd[k * n..][..n], &tau[k * n..][..n]);
            let (a, b, c) = robot
                .forward_dynamics_derivatives(qk, qdk, tk, false)
                .unwrap();
            let want = [rm(&a), rm(&b), rm(&c)].concat();
            let got = &fd[k * 3 * n * n..][..3 * n * n];
            assert_rows_close(got, &want, 1e-11, &format!("{rows} rows, row {k}"));
            let want = rm(&robot.mass_matrix_inverse(qk).unwrap());
            let got = &mi[k * n * n..][..n * n];
            assert_rows_close(got, &want, 1e-12, &format!("{rows} rows, row {k} minv"));
            let (a, b) = robot
                .step_derivatives(qk, qdk, tk, 0.02, StepMethod::Rk4, true)
                .unwrap();
            let want = [rm(&a), rm(&b)].concat();
            let got = &st[k * 6 * n * n..][..6 * n * n];
            assert_rows_close(got, &want, 1e-11, &format!("{rows} rows, row {k} rk4"));
        }
    }
}

#[test]
fn a_bad_row_in_a_group_of_four_is_an_error_naming_it() {
    let robot = models::panda();
    let n = robot.n();
    let rows = 8;
    let mut r = rng(3);
    let mut q = uniform(&mut r, rows * n, -2.0, 2.0);
    let qd = uniform(&mut r, rows * n, -2.0, 2.0);
    let tau = uniform(&mut r, rows * n, -2.0, 2.0);
    q[5 * n + 2] = f64::NAN;
    let mut out = vec![0.0; rows * 3 * n * n];
    let e = batch::forward_dynamics_derivatives_batch(&robot, &q, &qd, &tau, false, &mut out)
        .unwrap_err()
        .to_string();
    assert!(e.contains("row 5") && e.contains("q"), "{e}");
    let mut out = vec![0.0; rows * n * n];
    let e = batch::mass_matrix_inverse_batch(&robot, &q, &mut out)
        .unwrap_err()
        .to_string();
    assert!(e.contains("row 5"), "{e}");
    let mut out = vec![0.0; rows * 6 * n * n];
    let e = batch::linearize_batch(&robot, &q, &qd, &tau, None, false, &mut out)
        .unwrap_err()
        .to_string();
    assert!(e.contains("row 5"), "{e}");
    let mut qd = qd;
    q[5 * n + 2] = 0.1;
    qd[6 * n + 3] = f64::NAN;
    let step = Some((0.01, StepMethod::Rk4));
    let e = batch::linearize_batch(&robot, &q, &qd, &tau, step, false, &mut out)
        .unwrap_err()
        .to_string();
    assert!(e.contains("row 6") && e.contains("qd"), "{e}");
}

#[test]
fn a_singular_state_in_a_group_of_four_is_reported_by_row() {
    // A two-joint chain whose second joint moves nothing: H is singular at every q, so
    // every group of four fails in the lanes, is rerun one state at a time, and the first
    // row is named.
    let mut b = robodyn::RobotBuilder::new("massless tip");
    let body = robodyn::Inertia::from_com(
        1.0,
        nalgebra::Vector3::new(0.1, 0.0, 0.0),
        nalgebra::Matrix3::identity() * 0.01,
    );
    let j0 = b
        .add_joint(
            "j0",
            None,
            robodyn::JointKind::Revolute,
            [0.0, 0.0, 1.0],
            robodyn::Pose::IDENTITY,
            body,
        )
        .unwrap();
    b.add_joint(
        "j1",
        Some(j0),
        robodyn::JointKind::Revolute,
        [0.0, 0.0, 1.0],
        robodyn::Pose::IDENTITY,
        robodyn::Inertia::ZERO,
    )
    .unwrap();
    let robot = b.build().unwrap();
    let rows = 5;
    let q = vec![0.3; rows * 2];
    let mut out = vec![0.0; rows * 4];
    let e = batch::mass_matrix_inverse_batch(&robot, &q, &mut out)
        .unwrap_err()
        .to_string();
    assert!(e.contains("row 0") && e.contains("j1"), "{e}");
    let mut out = vec![0.0; rows * 12];
    let e = batch::forward_dynamics_derivatives_batch(&robot, &q, &q, &q, false, &mut out)
        .unwrap_err()
        .to_string();
    assert!(e.contains("row 0") && e.contains("j1"), "{e}");
    let mut out = vec![0.0; rows * 24];
    let step = Some((0.01, StepMethod::Rk4));
    let e = batch::linearize_batch(&robot, &q, &q, &q, step, false, &mut out)
        .unwrap_err()
        .to_string();
    assert!(e.contains("row 0") && e.contains("j1"), "{e}");
}

#[test]
fn bad_inputs_are_errors_naming_the_argument() {
    let arm = models::panda();
    let n = arm.n();
    let z = vec![0.0; n];
    let e = arm
        .inverse_dynamics_derivatives(&z[..3], &z, &z, None, false)
        .unwrap_err();
    assert!(e.to_string().contains("q"), "{e}");
    let mut bad = z.clone();
    bad[2] = f64::NAN;
    let e = arm
        .forward_dynamics_derivatives(&z, &bad, &z, false)
        .unwrap_err();
    assert!(e.to_string().contains("qd"), "{e}");
    let e = arm
        .step_derivatives(&z, &z, &z, -1.0, StepMethod::Rk4, false)
        .unwrap_err();
    assert!(e.to_string().contains("dt"), "{e}");
    let e = arm
        .inverse_dynamics_derivatives(&z, &z, &z, Some(&[1.0; 5]), false)
        .unwrap_err();
    assert!(e.to_string().contains("f_tip"), "{e}");
    // A joint that moves nothing: H is singular, H⁻¹ an error rather than infinities.
    let mut b = robodyn::RobotBuilder::new("massless");
    b.add_joint(
        "j",
        None,
        robodyn::JointKind::Revolute,
        [0.0, 0.0, 1.0],
        robodyn::Pose::IDENTITY,
        robodyn::Inertia::ZERO,
    )
    .unwrap();
    if let Ok(r) = b.build() {
        assert!(r.mass_matrix_inverse(&[0.0]).is_err());
        assert!(r
            .forward_dynamics_derivatives(&[0.0], &[0.0], &[0.0], false)
            .is_err());
    }
    let e = StepMethod::parse("dopri5").unwrap_err();
    assert!(e.to_string().contains("method"), "{e}");
    let mut ws = Workspace::new(&models::puma560());
    assert!(robodyn::algorithms::minverse::mass_matrix_inverse(&arm, &mut ws, &z).is_err());
}
