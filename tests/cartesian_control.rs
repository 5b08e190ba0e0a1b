//! The Cartesian straight line (endpoints, slerp path, twists and accelerations against
//! finite differences) and the operational-space controller tracking it in simulation.

use nalgebra::{Matrix3, Vector3, Vector6};
use robodyn::control::{Controller, OperationalSpace};
use robodyn::simulate::{Integrator, SimulationOptions, TorqueSource};
use robodyn::trajectory::CartesianTrajectory;
use robodyn::{models, Pose, Robot, Workspace};
use std::sync::Arc;

fn line() -> CartesianTrajectory {
    let a = Pose::translation(0.4, -0.1, 0.5) * Pose::rotation(&Vector3::new(1.0, 0.0, 0.0), 2.5);
    let b = Pose::translation(0.3, 0.2, 0.6)
        * Pose::rotation(&Vector3::new(0.2, 1.0, -0.4).normalize(), 1.3)
        * Pose::rotation(&Vector3::new(1.0, 0.0, 0.0), 2.5);
    CartesianTrajectory::new(&a, &b, 1.5).unwrap()
}

fn angle(r: &Matrix3<f64>) -> f64 {
    let v = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    (0.5 * v.norm()).atan2(0.5 * (r.trace() - 1.0))
}

/// ω with Ṙ Rᵀ = [ω]×, from the skew part.
fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    ) * 0.5
}

#[test]
fn the_line_starts_and_ends_at_its_poses_at_rest() {
    let l = line();
    for (t, p) in [
        (-1.0, l.start()),
        (0.0, l.start()),
        (1.5, l.end()),
        (3.0, l.end()),
    ] {
        let (pose, v, a) = l.sample(t).unwrap();
        assert!((pose.trans - p.trans).norm() < 1e-15);
        assert!((pose.rot - p.rot).amax() < 1e-15);
        assert_eq!(v, Vector6::zeros());
        assert_eq!(a, Vector6::zeros());
    }
}

#[test]
fn positions_stay_on_the_segment_and_rotations_on_the_shortest_arc() {
    let l = line();
    let (p0, p1) = (l.start().trans, l.end().trans);
    let total = angle(&(l.start().rot.transpose() * l.end().rot));
    for k in 1..30 {
        let (pose, _, _) = l.sample(1.5 * k as f64 / 30.0).unwrap();
        // On the segment: p − p0 parallel to p1 − p0, the same fraction as the rotation.
        let s = (pose.trans - p0).norm() / (p1 - p0).norm();
        assert!((pose.trans - p0).cross(&(p1 - p0)).norm() < 1e-14);
        // A rotation matrix (its quaternion is a unit one) …
        assert!((pose.rot.transpose() * pose.rot - Matrix3::identity()).amax() < 1e-14);
        assert!((pose.rot.determinant() - 1.0).abs() < 1e-14);
        // … on the great arc: s·θ from the start and (1 − s)·θ from the end.
        let from_start = angle(&(l.start().rot.transpose() * pose.rot));
        let to_end = angle(&(pose.rot.transpose() * l.end().rot));
        assert!(
            (from_start - s * total).abs() < 1e-12,
            "{from_start} vs {}",
            s * total
        );
        assert!((to_end - (1.0 - s) * total).abs() < 1e-12);
    }
}

#[test]
fn twists_and_accelerations_are_the_derivatives_of_the_path() {
    let l = line();
    let h = 1e-6;
    for k in 1..20 {
        let t = 1.5 * k as f64 / 20.0;
        let (p, v, a) = l.sample(t).unwrap();
        let (pp, vp, _) = l.sample(t + h).unwrap();
        let (pm, vm, _) = l.sample(t - h).unwrap();
        let lin = (pp.trans - pm.trans) / (2.0 * h);
        let w = vee(&((pp.rot - pm.rot) / (2.0 * h) * p.rot.transpose()));
        let fd = Vector6::new(lin.x, lin.y, lin.z, w.x, w.y, w.z);
        assert!((fd - v).amax() < 1e-8, "twist at t = {t}: {fd} vs {v}");
        let fd_a = (vp - vm) / (2.0 * h);
        assert!((fd_a - a).amax() < 1e-6, "acceleration at t = {t}");
    }
}

#[test]
fn bad_lines_are_refused() {
    let a = Pose::IDENTITY;
    assert!(CartesianTrajectory::new(&a, &a, 0.0)
        .unwrap_err()
        .to_string()
        .contains("duration"));
    assert!(CartesianTrajectory::new(&a, &a, f64::NAN).is_err());
    let bad = Pose::new(Matrix3::identity() * 2.0, Vector3::zeros());
    assert!(CartesianTrajectory::new(&a, &bad, 1.0)
        .unwrap_err()
        .to_string()
        .contains("end"));
    let far = Pose::translation(f64::NAN, 0.0, 0.0);
    assert!(CartesianTrajectory::new(&far, &a, 1.0)
        .unwrap_err()
        .to_string()
        .contains("start"));
    assert!(line().sample(f64::NAN).is_err());
}

fn panda_line(robot: &Robot, q0: &[f64]) -> CartesianTrajectory {
    let start = Pose::from_homogeneous("T", &robot.forward_kinematics(q0, None).unwrap()).unwrap();
    let end = Pose::translation(0.1, -0.15, -0.1) * start * Pose::rot_x(0.4);
    let end = Pose::new(end.rot, start.trans + Vector3::new(0.1, -0.15, -0.1));
    CartesianTrajectory::new(&start, &end, 2.0).unwrap()
}

#[test]
fn operational_space_control_tracks_a_cartesian_line_on_the_panda() {
    let robot = Arc::new(models::panda());
    let q0 = [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8];
    let line = panda_line(&robot, &q0);
    let osc = OperationalSpace::new(
        robot.clone(),
        line.clone(),
        &[400.0],
        &[40.0],
        Some(&q0),
        &[25.0],
        &[10.0],
        None,
    )
    .unwrap();
    let sim = robot
        .simulate(
            &q0,
            &[0.0; 7],
            2.5,
            TorqueSource::Controller(&osc),
            SimulationOptions::new(1e-3, Integrator::Rk4),
        )
        .unwrap();
    let mut worst_p: f64 = 0.0;
    let mut worst_r: f64 = 0.0;
    for (t, q) in sim.t().iter().zip(sim.q_rows()) {
        let (pd, _, _) = line.sample(*t).unwrap();
        let p = Pose::from_homogeneous("T", &robot.forward_kinematics(q, None).unwrap()).unwrap();
        worst_p = worst_p.max((p.trans - pd.trans).norm());
        worst_r = worst_r.max(angle(&(pd.rot * p.rot.transpose())));
    }
    assert!(worst_p < 1e-6, "position error {worst_p:.3e} m");
    assert!(worst_r < 1e-6, "rotation error {worst_r:.3e} rad");
    // The tool moved: the line is 0.2 m long and turns by 0.4 rad.
    let last = sim.q_rows().last().unwrap().to_vec();
    let p = Pose::from_homogeneous("T", &robot.forward_kinematics(&last, None).unwrap()).unwrap();
    assert!((p.trans - line.end().trans).norm() < 1e-6);
}

#[test]
fn the_posture_torque_does_not_disturb_the_task() {
    // Two controllers differing only in their posture give the same task acceleration.
    let robot = Arc::new(models::panda());
    let q = [0.2, -0.4, 0.1, -2.0, 0.3, 1.8, 0.5];
    let qd = [0.1, -0.2, 0.3, 0.1, -0.1, 0.2, 0.05];
    let line = panda_line(&robot, &q);
    let make = |q_null: &[f64]| {
        OperationalSpace::new(
            robot.clone(),
            line.clone(),
            &[100.0],
            &[20.0],
            Some(q_null),
            &[50.0],
            &[5.0],
            None,
        )
        .unwrap()
    };
    let mut ws = Workspace::new(&robot);
    let mut acc = |c: &OperationalSpace| {
        let mut tau = vec![0.0; 7];
        c.torque(&mut ws, 0.7, &q, &qd, &mut tau).unwrap();
        let qdd = robot
            .forward_dynamics(&q, &qd, &tau, robodyn::ForwardDynamicsMethod::Aba)
            .unwrap();
        (
            robot
                .tool_acceleration(&q, &qd, qdd.as_slice(), None)
                .unwrap(),
            qdd,
        )
    };
    let (x1, qdd1) = acc(&make(&q));
    let (x2, qdd2) = acc(&make(&[1.0, 0.5, -0.5, -1.0, 0.5, 1.0, 0.0]));
    assert!((x1 - x2).amax() < 1e-9, "{}", (x1 - x2).amax());
    // … while the posture did change the joint motion (the self-motion of the arm).
    let dq = (qdd1 - qdd2).amax();
    assert!(dq > 1e-3, "{dq}");
}

#[test]
fn bad_controller_arguments_are_refused() {
    let robot = Arc::new(models::panda());
    let l = line();
    let e = |kp: &[f64], q_null: Option<&[f64]>, link: Option<usize>| {
        OperationalSpace::new(
            robot.clone(),
            l.clone(),
            kp,
            &[1.0],
            q_null,
            &[1.0],
            &[1.0],
            link,
        )
        .unwrap_err()
        .to_string()
    };
    assert!(e(&[1.0, 2.0], None, None).contains("kp"));
    assert!(e(&[f64::NAN], None, None).contains("kp"));
    assert!(e(&[1.0], Some(&[0.0; 3]), None).contains("q_null"));
    assert!(!e(&[1.0], None, Some(99)).is_empty());
}
