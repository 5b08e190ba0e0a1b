//! The controllers' common contract: the same checks of a call (workspace, sizes, time)
//! with the same errors, and the robots each one can drive (the computed-torque law is one
//! RNEA pass, which robots with mimic joints have; the operational-space law needs the
//! task-space dynamics, which they do not).

use robodyn::control::{ComputedTorque, Controller, OperationalSpace, PdGravity};
use robodyn::trajectory::{CartesianTrajectory, Trajectory};
use robodyn::{models, MimicJoint, Pose, Robot, Workspace};
use std::sync::Arc;

const Q: [f64; 7] = [0.1, -0.3, 0.2, -2.0, 0.1, 1.8, 0.7];

fn line(robot: &Robot) -> CartesianTrajectory {
    let start = Pose::from_homogeneous("T", &robot.forward_kinematics(&Q, None).unwrap()).unwrap();
    CartesianTrajectory::new(&start, &(Pose::translation(0.1, 0.0, 0.0) * start), 2.0).unwrap()
}

/// The Panda with its last joint turning with the sixth: q7 = 2·q6 + 0.1.
fn coupled_panda() -> Robot {
    models::panda()
        .with_mimic(&[MimicJoint {
            joint: "q7".into(),
            mimicked: "q6".into(),
            multiplier: 2.0,
            offset: 0.1,
        }])
        .unwrap()
}

#[test]
fn every_controller_refuses_a_bad_call_with_the_same_error() {
    let panda = Arc::new(models::panda());
    let traj = Trajectory::quintic(&[0.0; 7], &Q, 1.0).unwrap();
    let ctm = ComputedTorque::new(panda.clone(), traj, &[100.0], &[20.0]).unwrap();
    let pd = PdGravity::new(panda.clone(), &Q, &[50.0], &[10.0]).unwrap();
    let osc = OperationalSpace::new(
        panda.clone(),
        line(&panda),
        &[400.0],
        &[40.0],
        None,
        &[10.0],
        &[5.0],
        None,
    )
    .unwrap();
    let controllers: [&dyn Controller; 3] = [&ctm, &pd, &osc];
    let mut ws = Workspace::new(&panda);
    let mut tau = [0.0; 7];
    let errors: Vec<[String; 5]> = controllers
        .iter()
        .map(|c| {
            let e = |ws: &mut Workspace, t: f64, q: &[f64], qd: &[f64], tau: &mut [f64]| {
                c.torque(ws, t, q, qd, tau).unwrap_err().to_string()
            };
            let mut other = Workspace::new(&models::puma560());
            [
                e(&mut other, 0.1, &Q, &[0.0; 7], &mut tau),
                e(&mut ws, 0.1, &Q[..6], &[0.0; 7], &mut tau),
                e(&mut ws, 0.1, &Q, &[f64::NAN; 7], &mut tau),
                e(&mut ws, 0.1, &Q, &[0.0; 7], &mut [0.0; 3]),
                e(&mut ws, f64::NAN, &Q, &[0.0; 7], &mut tau),
            ]
        })
        .collect();
    for (e, start) in errors[0]
        .iter()
        .zip(["workspace:", "q:", "qd:", "tau:", "t:"])
    {
        assert!(e.starts_with(start), "{e}");
    }
    assert_eq!(errors[1], errors[0], "PD with gravity compensation");
    assert_eq!(errors[2], errors[0], "operational space");
    // Good calls still work after the refused ones.
    for c in controllers {
        c.torque(&mut ws, 0.1, &Q, &[0.0; 7], &mut tau).unwrap();
        assert!(tau.iter().all(|x| x.is_finite()));
    }
}

#[test]
fn computed_torque_drives_a_robot_with_mimic_joints() {
    // τ = RNEA(q, q̇, q̈_d + K_d ė + K_p e) of the coupled robot, i.e. Gᵀτ_full.
    let robot = Arc::new(coupled_panda());
    let q_goal = [0.3, -0.5, 0.4, -1.8, 0.3, 1.5];
    let traj = Trajectory::quintic(&Q[..6], &q_goal, 1.0).unwrap();
    let (kp, kd) = ([100.0, 90.0, 80.0, 70.0, 60.0, 50.0], [20.0; 6]);
    let ctm = ComputedTorque::new(robot.clone(), traj.clone(), &kp, &kd).unwrap();
    let (q, qd) = (
        [0.2, -0.4, 0.3, -1.9, 0.2, 1.6],
        [0.3, -0.2, 0.1, 0.4, -0.5, 0.6],
    );
    let t = 0.4;
    let mut ws = Workspace::new(&robot);
    let mut tau = [0.0; 6];
    ctm.torque(&mut ws, t, &q, &qd, &mut tau).unwrap();
    let (mut qr, mut qdr, mut a) = ([0.0; 6], [0.0; 6], [0.0; 6]);
    traj.sample_into(t, &mut qr, &mut qdr, &mut a).unwrap();
    for j in 0..6 {
        a[j] += kd[j] * (qdr[j] - qd[j]) + kp[j] * (qr[j] - q[j]);
    }
    let expected = robot.inverse_dynamics(&q, &qd, &a, None).unwrap();
    for j in 0..6 {
        assert!((tau[j] - expected[j]).abs() < 1e-10 * (1.0 + expected[j].abs()));
    }
    // PD with gravity compensation too: at q_ref, at rest, τ = G(q).
    let pd = PdGravity::new(robot.clone(), &q, &[50.0], &[10.0]).unwrap();
    pd.torque(&mut ws, 0.0, &q, &[0.0; 6], &mut tau).unwrap();
    let g = robot.gravity_torques(&q).unwrap();
    assert!(tau.iter().zip(g.iter()).all(|(a, b)| (a - b).abs() < 1e-12));
}

#[test]
fn operational_space_refuses_a_robot_with_mimic_joints_when_built() {
    let robot = Arc::new(coupled_panda());
    let full = models::panda();
    let e = OperationalSpace::new(
        robot,
        line(&full),
        &[400.0],
        &[40.0],
        None,
        &[10.0],
        &[5.0],
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("robot:") && e.contains("mimic"), "{e}");
}
