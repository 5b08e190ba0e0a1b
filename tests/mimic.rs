//! Mimic joints: a robot whose joints follow others, q_full = G·q + c, has the dynamics of
//! the full model reduced by the virtual work of the coupling: τ = Gᵀτ_full, H = GᵀH_fullG,
//! J = J_fullG, and forward dynamics that inverts inverse dynamics.
mod common;
use common::*;
use nalgebra::{DMatrix, DVector};
use robodyn::algorithms::{crba::crba, rnea::rnea};
use robodyn::{batch, ForwardDynamicsMethod, JacobianFrame, MimicJoint, Robot, Workspace};

/// A random tree with joints 2 and the last coupled: joint 2 to joint 0, the last to joint 2
/// (a chain of mimics). Returns the full robot, the coupled one and G, c.
fn coupled(seed: u64) -> (Robot, Robot, DMatrix<f64>, DVector<f64>) {
    let full = random_tree(seed, 6, seed.is_multiple_of(2));
    let names = full.joint_names();
    let mimic = vec![
        MimicJoint {
            joint: names[2].clone(),
            mimicked: names[0].clone(),
            multiplier: -1.5,
            offset: 0.2,
        },
        MimicJoint {
            joint: names[5].clone(),
            mimicked: names[2].clone(),
            multiplier: 0.5,
            offset: -0.3,
        },
    ];
    let robot = full.with_mimic(&mimic).unwrap();
    // coordinates: joints 0, 1, 3, 4
    let mut g = DMatrix::zeros(6, 4);
    let mut c = DVector::zeros(6);
    for (k, i) in [0, 1, 3, 4].into_iter().enumerate() {
        g[(i, k)] = 1.0;
    }
    g[(2, 0)] = -1.5;
    c[2] = 0.2;
    g[(5, 0)] = 0.5 * -1.5;
    c[5] = 0.5 * 0.2 - 0.3;
    (full, robot, g, c)
}

#[test]
fn coupled_dynamics_are_the_full_dynamics_reduced_by_g() {
    for seed in 0..4 {
        let (full, robot, g, c) = coupled(seed);
        assert_eq!(robot.n(), 4);
        assert_eq!(robot.mimic_joints().len(), 2);
        let mut r = rng(seed + 10);
        for _ in 0..3 {
            let s = random_state(&mut r, 4);
            let q = DVector::from_column_slice(&s.q);
            let qf = &g * &q + &c;
            let qdf = &g * DVector::from_column_slice(&s.qd);
            let qddf = &g * DVector::from_column_slice(&s.qdd);
            assert_eq!(robot.expand_coordinates(&s.q).unwrap(), qf.as_slice());
            let what = format!("seed {seed}");
            let h = robot.mass_matrix(&s.q).unwrap();
            let h_full = full.mass_matrix(qf.as_slice()).unwrap();
            assert_close(&h, &(g.transpose() * &h_full * &g), 1e-12, &what);
            let tau = robot.inverse_dynamics(&s.q, &s.qd, &s.qdd, None).unwrap();
            let tau_full = full
                .inverse_dynamics(qf.as_slice(), qdf.as_slice(), qddf.as_slice(), None)
                .unwrap();
            assert_close_v(&tau, &(g.transpose() * tau_full), 1e-12, &what);
            let gv = robot.gravity_torques(&s.q).unwrap();
            let g_full = full.gravity_torques(qf.as_slice()).unwrap();
            assert_close_v(&gv, &(g.transpose() * g_full), 1e-12, &what);
            for link in robot.link_names() {
                let j = robot
                    .jacobian(&s.q, JacobianFrame::Base, Some(&link))
                    .unwrap();
                let j_full = full
                    .jacobian(qf.as_slice(), JacobianFrame::Base, Some(&link))
                    .unwrap();
                assert_close(&j, &(j_full * &g), 1e-12, &what);
                let t = robot.forward_kinematics(&s.q, Some(&link)).unwrap();
                let t_full = full.forward_kinematics(qf.as_slice(), Some(&link)).unwrap();
                assert!((t - t_full).amax() < 1e-13, "{what}: pose of {link}");
            }
            // forward dynamics inverts inverse dynamics; ½q̇ᵀHq̇ = K
            let qdd = robot
                .forward_dynamics(&s.q, &s.qd, tau.as_slice(), ForwardDynamicsMethod::Aba)
                .unwrap();
            assert_close_v(&qdd, &DVector::from_column_slice(&s.qdd), 1e-8, &what);
            let qd = DVector::from_column_slice(&s.qd);
            let k = robot.kinetic_energy(&s.q, &s.qd).unwrap();
            assert!((0.5 * qd.dot(&(&h * &qd)) - k).abs() <= 1e-12 * k.abs().max(1.0));
        }
    }
}

#[test]
fn coupled_batches_agree_with_single_states() {
    let (_, robot, _, _) = coupled(3);
    let mut r = rng(5);
    let rows = 9;
    let q = uniform(&mut r, rows * 4, -1.0, 1.0);
    let qd = uniform(&mut r, rows * 4, -1.0, 1.0);
    let qdd = uniform(&mut r, rows * 4, -1.0, 1.0);
    let mut tau = vec![0.0; rows * 4];
    batch::inverse_dynamics_rows(&robot, &q, &qd, &qdd, &mut tau).unwrap();
    let mut h = vec![0.0; rows * 16];
    batch::mass_matrix_rows(&robot, &q, &mut h).unwrap();
    let mut ws = Workspace::new(&robot);
    for k in 0..rows {
        let s = k * 4..(k + 1) * 4;
        let one = rnea(
            &robot,
            &mut ws,
            &q[s.clone()],
            &qd[s.clone()],
            &qdd[s.clone()],
            None,
        )
        .unwrap()
        .clone();
        assert_eq!(&tau[s.clone()], one.as_slice());
        let hk = crba(&robot, &mut ws, &q[s]).unwrap();
        assert_eq!(&h[k * 16..(k + 1) * 16], hk.as_slice());
    }
}

#[test]
fn coupled_robots_keep_their_coupling_through_derivations_and_refuse_the_rest() {
    let (full, robot, g, c) = coupled(1);
    let moved = robot.clone().with_gravity([0.0, 1.0, -3.0]).unwrap();
    assert_eq!(moved.mimic_joints(), robot.mimic_joints());
    let q = [0.1, 0.2, -0.3, 0.4];
    let qf = &g * DVector::from_column_slice(&q) + &c;
    let expected = g.transpose()
        * full
            .clone()
            .with_gravity([0.0, 1.0, -3.0])
            .unwrap()
            .gravity_torques(qf.as_slice())
            .unwrap();
    assert_close_v(
        &moved.gravity_torques(&q).unwrap(),
        &expected,
        1e-12,
        "with_gravity",
    );
    assert_eq!(robot.uncoupled(), Some(&full));
    // Locking nothing keeps the robot; locking the first coordinate locks its followers.
    let same = robot.lock_joints(&[], None).unwrap();
    assert_eq!(same.joint_names(), robot.joint_names());
    assert_eq!(same.mimic_joints(), robot.mimic_joints());
    let (h, h_same) = (
        robot.mass_matrix(&q).unwrap(),
        same.mass_matrix(&q).unwrap(),
    );
    assert!((h - h_same).amax() < 1e-12);
    let first = robot.joint_names()[0].clone();
    let held = robot.lock_joints(&[first.as_str()], Some(&q)).unwrap();
    assert_eq!(held.n(), robot.n() - 1);
    let e = robot.lock_joints(&["j2"], None).unwrap_err().to_string();
    assert!(e.contains("names") && e.contains("\"j2\""), "{e}");
    let e = robot
        .inverse_dynamics_derivatives(&q, &q, &q, None, false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("mimic"), "{e}");
    let mut out = vec![0.0; 16];
    let e = batch::mass_matrix_inverse_batch(&robot, &q, &mut out)
        .unwrap_err()
        .to_string();
    assert!(e.contains("mimic"), "{e}");
    let bad = [MimicJoint {
        joint: "nope".into(),
        mimicked: full.joint_names()[0].clone(),
        multiplier: 1.0,
        offset: 0.0,
    }];
    assert!(full
        .with_mimic(&bad)
        .unwrap_err()
        .to_string()
        .contains("nope"));
    let names = full.joint_names();
    let cycle = [
        MimicJoint {
            joint: names[1].clone(),
            mimicked: names[2].clone(),
            multiplier: 1.0,
            offset: 0.0,
        },
        MimicJoint {
            joint: names[2].clone(),
            mimicked: names[1].clone(),
            multiplier: 1.0,
            offset: 0.0,
        },
    ];
    assert!(full
        .with_mimic(&cycle)
        .unwrap_err()
        .to_string()
        .contains("cycle"));
}
