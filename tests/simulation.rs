mod common;
use robodyn::control::{ComputedTorque, PdGravity};
use robodyn::simulate::{Integrator, SimulationOptions, TorqueSource};
use robodyn::trajectory::Trajectory;
use robodyn::{models, Robot};
use std::sync::Arc;

fn energy(robot: &Robot, q: &[f64], qd: &[f64]) -> f64 {
    robot.kinetic_energy(q, qd).unwrap() + robot.potential_energy(q).unwrap()
}

fn opts(dt: f64, integrator: Integrator) -> SimulationOptions {
    SimulationOptions::new(dt, integrator)
}

#[test]
fn free_motion_of_the_puma_conserves_energy() {
    let robot = models::puma560();
    let q0 = [0.1, 0.6, -2.5, 0.3, 0.7, -0.2];
    let qd0 = [0.8, -0.6, 1.0, 1.5, -1.2, 2.0];
    for (integrator, dt) in [
        (Integrator::Rk4, 1e-3),
        (
            Integrator::DormandPrince {
                rtol: 1e-10,
                atol: 1e-10,
            },
            1e-2,
        ),
    ] {
        let sim = robot
            .simulate(&q0, &qd0, 2.0, TorqueSource::Zero, opts(dt, integrator))
            .unwrap();
        let e0 = energy(&robot, &q0, &qd0);
        let peak_k = sim
            .q_rows()
            .zip(sim.qd_rows())
            .map(|(q, qd)| robot.kinetic_energy(q, qd).unwrap())
            .fold(0.0, f64::max);
        let drift = sim
            .q_rows()
            .zip(sim.qd_rows())
            .map(|(q, qd)| (energy(&robot, q, qd) - e0).abs())
            .fold(0.0, f64::max);
        assert!(peak_k > 1.0, "the arm must move: peak K = {peak_k}");
        assert!(
            drift < 1e-6 * peak_k,
            "{integrator:?}: energy drift {drift:.3e} vs peak K {peak_k:.3}"
        );
        assert!((sim.t().last().unwrap() - 2.0).abs() < 1e-12);
    }
}

#[test]
fn computed_torque_with_a_perfect_model_tracks_a_quintic() {
    let robot = Arc::new(models::puma560());
    let q0 = models::PUMA560_QZ.to_vec();
    let q1 = models::PUMA560_QN.to_vec();
    let traj = Trajectory::quintic(&q0, &q1, 2.0).unwrap();
    let ctm = ComputedTorque::new(robot.clone(), traj.clone(), &[100.0], &[20.0]).unwrap();
    let sim = robot
        .simulate(
            &q0,
            &[0.0; 6],
            2.5,
            TorqueSource::Controller(&ctm),
            opts(1e-3, Integrator::Rk4),
        )
        .unwrap();
    let (mut qr, mut qdr, mut qddr) = (vec![0.0; 6], vec![0.0; 6], vec![0.0; 6]);
    let mut worst: f64 = 0.0;
    for (t, q) in sim.t().iter().zip(sim.q_rows()) {
        traj.sample_into(*t, &mut qr, &mut qdr, &mut qddr).unwrap();
        worst = q
            .iter()
            .zip(&qr)
            .map(|(a, b)| (a - b).abs())
            .fold(worst, f64::max);
    }
    assert!(worst < 1e-6, "tracking error {worst:.3e}");
    // The torques are the inverse dynamics of the reference (the feedback is silent).
    let last = sim.len() / 2;
    traj.sample_into(sim.t()[last], &mut qr, &mut qdr, &mut qddr)
        .unwrap();
    let tau_ref = robot.inverse_dynamics(&qr, &qdr, &qddr, None).unwrap();
    assert!((tau_ref - nalgebra::DVector::from_column_slice(sim.tau_at(last))).amax() < 1e-3);
}

#[test]
fn model_error_degrades_tracking() {
    let plant = models::puma560();
    let wrong = Arc::new(plant.clone().with_gravity([0.0, 0.0, -9.0]).unwrap());
    let q0 = models::PUMA560_QZ.to_vec();
    let traj = Trajectory::quintic(&q0, &models::PUMA560_QN, 2.0).unwrap();
    let ctm = ComputedTorque::new(wrong, traj.clone(), &[100.0], &[20.0]).unwrap();
    let sim = plant
        .simulate(
            &q0,
            &[0.0; 6],
            2.0,
            TorqueSource::Controller(&ctm),
            opts(1e-3, Integrator::Rk4),
        )
        .unwrap();
    let (mut qr, mut a, mut b) = (vec![0.0; 6], vec![0.0; 6], vec![0.0; 6]);
    traj.sample_into(2.0, &mut qr, &mut a, &mut b).unwrap();
    let err = sim
        .q_at(sim.len() - 1)
        .iter()
        .zip(&qr)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(
        err > 1e-4 && err < 0.1,
        "a 10% gravity error gives a small but visible error: {err}"
    );
}

#[test]
fn gravity_compensation_holds_a_still_arm_still() {
    let robot = Arc::new(models::puma560());
    let q0 = models::PUMA560_QN.to_vec();
    let pd = PdGravity::new(robot.clone(), &q0, &[50.0], &[10.0]).unwrap();
    let sim = robot
        .simulate(
            &q0,
            &[0.0; 6],
            1.0,
            TorqueSource::Controller(&pd),
            opts(1e-3, Integrator::Rk4),
        )
        .unwrap();
    let drift = sim
        .q_rows()
        .flat_map(|q| q.iter().zip(&q0).map(|(a, b)| (a - b).abs()))
        .fold(0.0, f64::max);
    assert!(drift < 1e-12, "drift {drift:.3e}");
    // Without compensation the arm falls.
    let fall = robot
        .simulate(
            &q0,
            &[0.0; 6],
            0.2,
            TorqueSource::Zero,
            opts(1e-3, Integrator::Rk4),
        )
        .unwrap();
    assert!((fall.q_at(fall.len() - 1)[1] - q0[1]).abs() > 1e-2);
}

#[test]
fn viscous_friction_dissipates_exactly_its_power() {
    let mut robot = models::puma560();
    // Viscous friction only: keep B, drop the Coulomb terms.
    let (_, rows) = robot.dh_table().unwrap();
    let mut rows = rows.to_vec();
    for r in &mut rows {
        r.coulomb_friction = [0.0, 0.0];
    }
    robot = Robot::from_dh("puma_viscous", &rows, robodyn::DhConvention::Standard).unwrap();
    let q0 = [0.1, 0.6, -2.5, 0.3, 0.7, -0.2];
    let qd0 = [0.8, -0.6, 1.0, 1.5, -1.2, 2.0];
    let options = SimulationOptions {
        friction: true,
        ..SimulationOptions::new(
            1e-3,
            Integrator::DormandPrince {
                rtol: 1e-11,
                atol: 1e-11,
            },
        )
    };
    let sim = robot
        .simulate(&q0, &qd0, 1.0, TorqueSource::Zero, options)
        .unwrap();
    let b: Vec<f64> = robot.joints().iter().map(|j| j.friction.viscous).collect();
    let power: Vec<f64> = sim
        .qd_rows()
        .map(|qd| qd.iter().zip(&b).map(|(v, b)| b * v * v).sum())
        .collect();
    // Simpson's rule over the output grid.
    let h = 1e-3;
    let m = power.len() - 1;
    assert_eq!(m % 2, 0);
    let mut dissipated = power[0] + power[m];
    for (k, p) in power.iter().enumerate().take(m).skip(1) {
        dissipated += if k % 2 == 1 { 4.0 * p } else { 2.0 * p };
    }
    dissipated *= h / 3.0;
    let lost = energy(&robot, &q0, &qd0)
        - energy(&robot, sim.q_at(sim.len() - 1), sim.qd_at(sim.len() - 1));
    assert!(dissipated > 1.0, "friction must matter: {dissipated}");
    assert!(
        (lost - dissipated).abs() < 1e-6 * dissipated,
        "lost {lost} vs ∫Bq̇² {dissipated}"
    );
}

/// A manufactured solution: with τ(t) = ID(sin t, cos t, −sin t), the pendulum's motion is
/// exactly q(t) = sin t. The error at t = 2 shrinks as dtᵖ with p the integrator's order.
#[test]
fn integrators_converge_at_their_order() {
    let robot = models::two_link(1.0, 1.0, 1.0, 1.0, [0.0, 0.0]).unwrap();
    let exact = |t: f64| {
        (
            [t.sin(), 0.5 * t.sin()],
            [t.cos(), 0.5 * t.cos()],
            [-t.sin(), -0.5 * t.sin()],
        )
    };
    let error = |integrator: Integrator, dt: f64| {
        let torque = |t: f64, _q: &[f64], _qd: &[f64], out: &mut [f64]| {
            let (q, qd, qdd) = exact(t);
            out.copy_from_slice(robot.inverse_dynamics(&q, &qd, &qdd, None)?.as_slice());
            Ok(())
        };
        let sim = robot
            .simulate(
                &[0.0, 0.0],
                &[1.0, 0.5],
                2.0,
                TorqueSource::Function(Box::new(torque)),
                opts(dt, integrator),
            )
            .unwrap();
        let (q, _, _) = exact(2.0);
        let last = sim.q_at(sim.len() - 1);
        (last[0] - q[0]).abs().max((last[1] - q[1]).abs())
    };
    for (integrator, order, dt) in [
        (Integrator::SemiImplicitEuler, 1.0, 1e-3),
        (Integrator::Rk4, 4.0, 2e-2),
    ] {
        let (e1, e2) = (error(integrator, dt), error(integrator, dt / 2.0));
        let p = (e1 / e2).log2();
        assert!(
            (p - order).abs() < 0.3,
            "{integrator:?}: observed order {p:.2} ({e1:.2e} → {e2:.2e})"
        );
    }
    // Dormand–Prince: the error follows the tolerance.
    let loose = error(
        Integrator::DormandPrince {
            rtol: 1e-6,
            atol: 1e-6,
        },
        0.1,
    );
    let tight = error(
        Integrator::DormandPrince {
            rtol: 1e-10,
            atol: 1e-10,
        },
        0.1,
    );
    assert!(
        loose < 1e-3 && tight < 1e-6 && tight < loose / 100.0,
        "{loose:.2e} {tight:.2e}"
    );
}

#[test]
fn trajectories_are_smooth_and_consistent() {
    let q0 = [0.0, 1.0];
    let q1 = [1.0, -1.0];
    let trajs = [
        Trajectory::quintic(&q0, &q1, 2.0).unwrap(),
        Trajectory::trapezoidal(&q0, &q1, 2.0, 0.5).unwrap(),
        Trajectory::via_points(
            &[q0.to_vec(), vec![0.3, 0.5], q1.to_vec()],
            &[0.0, 0.8, 2.0],
        )
        .unwrap(),
    ];
    for traj in &trajs {
        let (mut q, mut qd, mut qdd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        traj.sample_into(0.0, &mut q, &mut qd, &mut qdd).unwrap();
        assert_eq!((q, qd), (q0, [0.0; 2]));
        traj.sample_into(2.0, &mut q, &mut qd, &mut qdd).unwrap();
        assert!((q[0] - 1.0).abs() < 1e-14 && (q[1] + 1.0).abs() < 1e-14 && qd[0].abs() < 1e-14);
        // Velocity is the derivative of position, acceleration of velocity.
        let h = 1e-6;
        for t in [0.3, 0.9, 1.4, 1.77] {
            let (mut a, mut b, mut c) = ([0.0; 2], [0.0; 2], [0.0; 2]);
            let (mut d, mut e, mut f) = ([0.0; 2], [0.0; 2], [0.0; 2]);
            traj.sample_into(t + h, &mut a, &mut b, &mut c).unwrap();
            traj.sample_into(t - h, &mut d, &mut e, &mut f).unwrap();
            traj.sample_into(t, &mut q, &mut qd, &mut qdd).unwrap();
            for j in 0..2 {
                assert!(
                    ((a[j] - d[j]) / (2.0 * h) - qd[j]).abs() < 1e-6,
                    "{traj:?} qd at {t}"
                );
                assert!(
                    ((b[j] - e[j]) / (2.0 * h) - qdd[j]).abs() < 1e-5,
                    "{traj:?} qdd at {t}"
                );
            }
        }
    }
    assert!(Trajectory::quintic(&q0, &[1.0], 1.0).is_err());
    assert!(Trajectory::trapezoidal(&q0, &q1, 1.0, 0.7).is_err());
    assert!(Trajectory::via_points(&[q0.to_vec(), q1.to_vec()], &[1.0, 0.5]).is_err());
}

fn puma_rest() -> ([f64; 6], [f64; 6]) {
    ([0.0; 6], [0.0; 6])
}

/// Coulomb friction is discontinuous at q̇ = 0; regularised, it no longer makes the
/// adaptive step collapse (exact, it took millions of steps per millisecond).
#[test]
fn coulomb_friction_does_not_stall_the_adaptive_integrator() {
    let robot = models::puma560();
    let (q0, qd0) = puma_rest();
    let options = SimulationOptions {
        friction: true,
        ..SimulationOptions::new(1e-3, Integrator::parse("dopri5", 1e-8, 1e-10).unwrap())
    };
    let sim = robot
        .simulate(&q0, &qd0, 1.0, TorqueSource::Zero, options)
        .unwrap();
    assert_eq!(sim.len(), 1001);
    assert!(sim.steps() < 100_000, "{} steps for 1 s", sim.steps());
    assert!(sim.q().iter().chain(sim.qd()).all(|x| x.is_finite()));
    // The same motion as RK4 at the same output step, to the tolerance of the RK4 run.
    let rk4 = robot
        .simulate(
            &q0,
            &qd0,
            1.0,
            TorqueSource::Zero,
            SimulationOptions {
                friction: true,
                ..SimulationOptions::new(1e-3, Integrator::Rk4)
            },
        )
        .unwrap();
    let last = sim.len() - 1;
    for (a, b) in sim.q_at(last).iter().zip(rk4.q_at(last)) {
        assert!((a - b).abs() < 1e-6, "dopri5 {a} vs rk4 {b}");
    }
}

/// Regularised friction tends to the sign law: far from q̇ = 0 the two agree to < 1 % of Tc.
#[test]
fn regularised_friction_matches_coulomb_away_from_rest() {
    let robot = models::puma560();
    let j = &robot.joints()[0];
    let tc = j.friction.coulomb_positive;
    assert!(tc > 0.0);
    // A joint spinning at 1 rad/s ≫ v_s: the friction torque of the simulation is the
    // discontinuous model's (checked through the acceleration it causes).
    let q0 = [0.0; 6];
    let mut qd0 = [0.0; 6];
    qd0[0] = 1.0;
    let run = |vs: f64| {
        let options = SimulationOptions {
            friction: true,
            friction_velocity: vs,
            ..SimulationOptions::new(1e-3, Integrator::Rk4)
        };
        robot
            .simulate(&q0, &qd0, 1e-3, TorqueSource::Zero, options)
            .unwrap()
            .qdd_at(0)
            .to_vec()
    };
    let (smooth, exact) = (run(1e-2), run(0.0));
    let h00 = robot.mass_matrix(&q0).unwrap().try_inverse().unwrap();
    let bound = 0.01 * tc * h00.amax();
    for (a, b) in smooth.iter().zip(&exact) {
        assert!((a - b).abs() < bound, "{a} vs {b}");
    }
}

#[test]
fn exact_coulomb_friction_stops_the_adaptive_integrator_with_a_clear_error() {
    let robot = models::puma560();
    let (q0, qd0) = puma_rest();
    let options = SimulationOptions {
        friction: true,
        friction_velocity: 0.0,
        ..SimulationOptions::new(1e-3, Integrator::parse("dopri5", 1e-8, 1e-10).unwrap())
    };
    let err = robot
        .simulate(&q0, &qd0, 1.0, TorqueSource::Zero, options)
        .unwrap_err();
    assert!(
        matches!(err, robodyn::Error::StepCollapse { time, .. } if (0.0..1.0).contains(&time)),
        "{err}"
    );
    let msg = err.to_string();
    assert!(
        msg.contains("friction_velocity") && msg.contains("rtol"),
        "{msg}"
    );
}

#[test]
fn a_diverging_simulation_says_so_with_its_time() {
    let robot = models::puma560();
    let (q0, qd0) = ([0.1; 6], [0.0; 6]);
    // An absurdly stiff PD law at a coarse step: explicit Euler blows up.
    let pd = PdGravity::new(Arc::new(robot.clone()), &[0.0; 6], &[1e9], &[0.0]).unwrap();
    let err = robot
        .simulate(
            &q0,
            &qd0,
            10.0,
            TorqueSource::Controller(&pd),
            SimulationOptions::new(1e-2, Integrator::SemiImplicitEuler),
        )
        .unwrap_err();
    match &err {
        robodyn::Error::Diverged { time, .. } => assert!(*time > 0.0 && *time < 10.0),
        other => panic!("expected a divergence, got {other}"),
    }
    let msg = err.to_string();
    assert!(msg.starts_with("the simulation diverged at t = "), "{msg}");
    assert!(!msg.contains("qd:"), "{msg}");
}

#[test]
fn a_tiny_dt_gives_a_short_error() {
    let robot = models::puma560();
    let err = robot
        .simulate(
            &[0.0; 6],
            &[0.0; 6],
            1.0,
            TorqueSource::Zero,
            SimulationOptions::new(1e-300, Integrator::Rk4),
        )
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("dt:") && err.len() < 160, "{err}");
    assert!(!err.contains("18446744073709551615"), "{err}");
}

#[test]
fn a_torque_table_shorter_than_the_intervals_is_an_error() {
    let robot = models::two_link(1.0, 1.0, 1.0, 1.0, [0.0, 0.0]).unwrap();
    let table = vec![vec![0.0, 0.0]; 5];
    let err = robot
        .simulate(
            &[0.0, 0.0],
            &[0.0, 0.0],
            1.0,
            TorqueSource::Schedule(table),
            opts(0.1, Integrator::Rk4),
        )
        .unwrap_err();
    let msg = err.to_string();
    assert!(msg.starts_with("torque:"), "{msg}");
    assert!(
        msg.contains("at least 10 rows") && msg.contains("got 5 rows"),
        "{msg}"
    );
    // Ten rows cover the ten intervals.
    let table = vec![vec![0.0, 0.0]; 10];
    let sim = robot
        .simulate(
            &[0.0, 0.0],
            &[0.0, 0.0],
            1.0,
            TorqueSource::Schedule(table),
            opts(0.1, Integrator::Rk4),
        )
        .unwrap();
    assert_eq!(sim.len(), 11);
}

#[test]
fn store_every_keeps_every_kth_sample_of_the_full_run() {
    let robot = models::puma560();
    let q0 = [0.1, 0.6, -2.5, 0.3, 0.7, -0.2];
    let qd0 = [0.8, -0.6, 1.0, 1.5, -1.2, 2.0];
    for integrator in [
        Integrator::Rk4,
        Integrator::parse("dopri5", 1e-8, 1e-10).unwrap(),
    ] {
        let full = robot
            .simulate(&q0, &qd0, 0.105, TorqueSource::Zero, opts(1e-3, integrator))
            .unwrap();
        let sparse = robot
            .simulate(
                &q0,
                &qd0,
                0.105,
                TorqueSource::Zero,
                SimulationOptions {
                    store_every: 10,
                    ..opts(1e-3, integrator)
                },
            )
            .unwrap();
        assert_eq!(full.len(), 106);
        // Samples 0, 10, …, 100 and the final one, 105.
        assert_eq!(sparse.len(), 12);
        for (k, &t) in sparse.t().iter().enumerate() {
            let f = if k == 11 { 105 } else { 10 * k };
            assert_eq!(t, full.t()[f]);
            assert_eq!(sparse.q_at(k), full.q_at(f));
            assert_eq!(sparse.qd_at(k), full.qd_at(f));
            assert_eq!(sparse.tau_at(k), full.tau_at(f));
        }
    }
}

#[test]
fn a_simulation_beyond_the_memory_limit_is_refused_before_it_starts() {
    let robot = models::puma560();
    let options = SimulationOptions {
        max_memory: Some(1_000_000),
        ..opts(1e-3, Integrator::Rk4)
    };
    // 10,001 samples of (1 + 4·6)·8 = 200 bytes.
    let err = robot
        .simulate(&[0.0; 6], &[0.0; 6], 10.0, TorqueSource::Zero, options)
        .unwrap_err();
    match &err {
        robodyn::Error::OutOfMemory {
            needed, available, ..
        } => {
            assert_eq!(*needed, 10_001 * 200);
            assert_eq!(*available, 1_000_000);
        }
        other => panic!("expected OutOfMemory, got {other}"),
    }
    assert!(err.to_string().contains("store_every ≥ 3"), "{err}");
    let options = SimulationOptions {
        store_every: 3,
        ..options
    };
    let sim = robot
        .simulate(&[0.0; 6], &[0.0; 6], 10.0, TorqueSource::Zero, options)
        .unwrap();
    assert_eq!(sim.len(), 3335);
    // By default the limit is the machine's available memory: 1e9 samples do not fit.
    if let Some(available) = robodyn::simulate::available_memory() {
        assert!(available < 200_000_000_000);
        let err = robot
            .simulate(
                &[0.0; 6],
                &[0.0; 6],
                1e3,
                TorqueSource::Zero,
                opts(1e-6, Integrator::Rk4),
            )
            .unwrap_err();
        assert!(matches!(err, robodyn::Error::OutOfMemory { .. }), "{err}");
    }
}

#[test]
fn the_monitor_sees_the_simulated_time_and_can_stop_the_run() {
    let robot = models::puma560();
    for integrator in [
        Integrator::Rk4,
        Integrator::parse("dopri5", 1e-8, 1e-10).unwrap(),
    ] {
        let mut seen = Vec::new();
        let mut monitor = |t: f64| {
            seen.push(t);
            if t > 0.05 {
                Err(robodyn::Error::Callback {
                    argument: "monitor".into(),
                    message: "stop".into(),
                })
            } else {
                Ok(())
            }
        };
        let err = robodyn::simulate::simulate(
            &robot,
            &[0.1; 6],
            &[0.0; 6],
            10.0,
            TorqueSource::Zero,
            opts(1e-2, integrator),
            Some(&mut monitor),
        )
        .unwrap_err();
        assert_eq!(err.to_string(), "monitor: stop");
        assert!(seen.windows(2).all(|w| w[0] <= w[1]));
        assert!(*seen.last().unwrap() <= 0.07, "{seen:?}");
    }
}

#[test]
fn a_torque_function_error_comes_back_unchanged() {
    let robot = models::two_link(1.0, 1.0, 1.0, 1.0, [0.0, 0.0]).unwrap();
    let f = |t: f64, _: &[f64], _: &[f64], out: &mut [f64]| {
        if t > 0.5 {
            return Err(robodyn::Error::Callback {
                argument: "torque".into(),
                message: "the law failed".into(),
            });
        }
        out.fill(0.0);
        Ok(())
    };
    let err = robot
        .simulate(
            &[0.0, 0.0],
            &[0.0, 0.0],
            1.0,
            TorqueSource::Function(Box::new(f)),
            opts(1e-2, Integrator::Rk4),
        )
        .unwrap_err();
    assert_eq!(err.to_string(), "torque: the law failed");
}
