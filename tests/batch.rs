//! The batched entry points (four states per kernel call, all cores) against the
//! one-state algorithms, row by row, and their errors.

mod common;

use common::{rng, test_robots, uniform};
use robodyn::{batch, Error, JacobianFrame, JointKind, Robot, Workspace};

/// Relative agreement of two results.
fn assert_rows_close(batch: &[f64], one: &[f64], what: &str, row: usize) {
    let scale = one.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    for (i, (a, b)) in batch.iter().zip(one).enumerate() {
        assert!(
            (a - b).abs() <= 1e-12 * scale,
            "{what}, row {row}, entry {i}: batch {a} vs one-state {b}"
        );
    }
}

fn robots() -> Vec<Robot> {
    #[allow(unused_mut)]
    let mut v = test_robots();
    #[cfg(feature = "urdf")]
    v.push(Robot::from_urdf("tests/urdf/branched.urdf", None).unwrap());
    v
}

#[test]
fn batches_equal_the_one_state_algorithms_row_by_row() {
    let mut r = rng(11);
    for robot in robots() {
        let n = robot.n();
        let mut ws = Workspace::new(&robot);
        // Enough rows for the parallel path, and a remainder that is not a multiple of four.
        for rows in [1, 3, 4, 7, 258] {
            let mut q = uniform(&mut r, rows * n, -3.0, 3.0);
            // An angle beyond the fast sin/cos range (on a revolute joint of the middle row)
            // takes the library's sin/cos in every kernel.
            if let Some(j) = robot
                .joints()
                .iter()
                .position(|j| j.kind == JointKind::Revolute)
            {
                q[(rows / 2) * n + j] = 3.0e11;
            }
            let qd = uniform(&mut r, rows * n, -2.0, 2.0);
            let qdd = uniform(&mut r, rows * n, -2.0, 2.0);
            let mut tau = vec![f64::NAN; rows * n];
            let mut h = vec![f64::NAN; rows * n * n];
            let mut acc = vec![f64::NAN; rows * n];
            batch::inverse_dynamics_batch(&robot, &q, &qd, &qdd, &mut tau).unwrap();
            batch::mass_matrix_batch(&robot, &q, &mut h).unwrap();
            batch::forward_dynamics_batch(&robot, &q, &qd, &tau, &mut acc).unwrap();
            for k in 0..rows {
                let s = k * n..(k + 1) * n;
                let (qk, qdk, qddk) = (&q[s.clone()], &qd[s.clone()], &qdd[s.clone()]);
                let t =
                    robodyn::algorithms::rnea::rnea(&robot, &mut ws, qk, qdk, qddk, None).unwrap();
                assert_rows_close(
                    &tau[s.clone()],
                    t.as_slice(),
                    &format!("{} τ", robot.name()),
                    k,
                );
                let m = robodyn::algorithms::crba::crba(&robot, &mut ws, qk).unwrap();
                assert_rows_close(
                    &h[k * n * n..(k + 1) * n * n],
                    m.as_slice(),
                    &format!("{} H", robot.name()),
                    k,
                );
                // ABA of the RNEA torques gives back q̈.
                let a = robodyn::algorithms::aba::aba(&robot, &mut ws, qk, qdk, &tau[s.clone()])
                    .unwrap();
                assert_rows_close(
                    &acc[s.clone()],
                    a.as_slice(),
                    &format!("{} q̈", robot.name()),
                    k,
                );
                for i in 0..n {
                    assert!((acc[k * n + i] - qddk[i]).abs() < 1e-7 * (1.0 + qddk[i].abs()));
                }
            }
        }
    }
}

#[test]
fn gravity_and_jacobian_batches_equal_the_one_state_algorithms_row_by_row() {
    let mut r = rng(12);
    for robot in robots() {
        let n = robot.n();
        let mut ws = Workspace::new(&robot);
        // The tool, and a link part-way along the tree (the Jacobian of its origin).
        let mid = robot
            .link_names()
            .get(robot.link_names().len() / 2)
            .map(|l| l.to_string());
        // (A tree without a tool has no Jacobian for link = None.)
        let links: Vec<Option<usize>> = [None, mid.map(|l| robot.link_index("link", &l).unwrap())]
            .into_iter()
            .filter(|l| robot.target_link(*l).is_ok())
            .collect();
        for rows in [1, 3, 4, 7, 258] {
            let mut q = uniform(&mut r, rows * n, -3.0, 3.0);
            if let Some(j) = robot
                .joints()
                .iter()
                .position(|j| j.kind == JointKind::Revolute)
            {
                q[(rows / 2) * n + j] = 3.0e11;
            }
            let mut g = vec![f64::NAN; rows * n];
            batch::gravity_torques_batch(&robot, &q, &mut g).unwrap();
            let mut rows_out = vec![f64::NAN; rows * n];
            batch::gravity_torques_rows(&robot, &q, &mut rows_out).unwrap();
            assert_eq!(g, rows_out, "{}: the row driver is the batch", robot.name());
            for k in 0..rows {
                let qk = &q[k * n..(k + 1) * n];
                let one = robodyn::algorithms::rnea::gravity_torques(&robot, &mut ws, qk).unwrap();
                let what = format!("{} G", robot.name());
                assert_rows_close(&g[k * n..(k + 1) * n], one.as_slice(), &what, k);
                // G is the RNEA at rest.
                let zero = vec![0.0; n];
                let t = robodyn::algorithms::rnea::rnea(&robot, &mut ws, qk, &zero, &zero, None)
                    .unwrap();
                for i in 0..n {
                    assert!((g[k * n + i] - t[i]).abs() < 1e-9 * (1.0 + t[i].abs()));
                }
            }
            for &link in &links {
                for frame in [JacobianFrame::Base, JacobianFrame::Tool] {
                    let mut jac = vec![f64::NAN; rows * 6 * n];
                    batch::jacobian_batch(&robot, &q, link, frame, &mut jac).unwrap();
                    for k in 0..rows {
                        let qk = &q[k * n..(k + 1) * n];
                        let one = robodyn::algorithms::jacobian::jacobian(
                            &robot, &mut ws, qk, link, frame,
                        )
                        .unwrap()
                        .clone();
                        // The batch is row-major 6×n.
                        let row_major: Vec<f64> = (0..6)
                            .flat_map(|i| (0..n).map(move |c| (i, c)))
                            .map(|ij| one[ij])
                            .collect();
                        let what = format!("{} J {link:?} {frame:?}", robot.name());
                        assert_rows_close(&jac[k * 6 * n..(k + 1) * 6 * n], &row_major, &what, k);
                    }
                }
            }
        }
    }
}

#[test]
fn gravity_and_jacobian_batch_errors_name_the_argument_and_the_row() {
    let robot = robodyn::models::puma560();
    let n = robot.n();
    let rows = 50;
    let mut q = vec![0.1; rows * n];
    q[21 * n + 1] = f64::INFINITY;
    let mut g = vec![0.0; rows * n];
    let e = batch::gravity_torques_batch(&robot, &q, &mut g).unwrap_err();
    assert!(e.to_string().contains("row 21"), "{e}");
    let mut jac = vec![0.0; rows * 6 * n];
    let e = batch::jacobian_batch(&robot, &q, None, JacobianFrame::Base, &mut jac).unwrap_err();
    assert!(e.to_string().contains("row 21"), "{e}");
    let e =
        batch::jacobian_batch(&robot, &q, None, JacobianFrame::Base, &mut jac[1..]).unwrap_err();
    assert!(
        matches!(e, Error::Shape { ref argument, .. } if argument == "jacobian"),
        "{e}"
    );
    let e =
        batch::jacobian_batch(&robot, &q, Some(999), JacobianFrame::Base, &mut jac).unwrap_err();
    assert!(!e.to_string().is_empty());
}

#[test]
fn batch_errors_name_the_argument_and_the_row() {
    let robot = robodyn::models::puma560();
    let n = robot.n();
    let rows = 100;
    let mut q = vec![0.1; rows * n];
    let qd = vec![0.0; rows * n];
    let mut out = vec![0.0; rows * n];
    q[37 * n + 2] = f64::NAN;
    let e = batch::inverse_dynamics_batch(&robot, &q, &qd, &qd, &mut out).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("row 37") && msg.contains("q:") && msg.contains("NaN"),
        "{msg}"
    );
    let e = batch::forward_dynamics_batch(&robot, &q, &qd, &qd, &mut out).unwrap_err();
    assert!(e.to_string().contains("row 37"), "{e}");
    // Lengths that are not whole rows, or rows that disagree.
    let e = batch::mass_matrix_batch(&robot, &q[..n * 3 + 1], &mut out).unwrap_err();
    assert!(
        matches!(e, Error::Shape { ref argument, .. } if argument == "q"),
        "{e}"
    );
    let e = batch::inverse_dynamics_batch(&robot, &q, &qd[..n], &qd, &mut out).unwrap_err();
    assert!(
        matches!(e, Error::Shape { ref argument, .. } if argument == "qd"),
        "{e}"
    );
    let mut h = vec![0.0; rows * n];
    let e = batch::mass_matrix_batch(&robot, &vec![0.1; rows * n], &mut h).unwrap_err();
    assert!(
        matches!(e, Error::Shape { ref argument, .. } if argument == "h"),
        "{e}"
    );
}

#[test]
fn singular_states_in_a_batch_are_reported_by_row() {
    // A massless link without motor inertia: H is singular at every state.
    use robodyn::{Inertia, JointKind, Pose, RobotBuilder};
    let mut b = RobotBuilder::new("massless");
    let j0 = b
        .add_joint(
            "j0",
            None,
            JointKind::Revolute,
            [0.0, 0.0, 1.0],
            Pose::IDENTITY,
            Inertia::ZERO,
        )
        .unwrap();
    b.add_link(
        "tool",
        Some(j0),
        Pose::translation(0.1, 0.0, 0.0),
        Inertia::ZERO,
    )
    .unwrap();
    let robot = b.build().unwrap();
    let rows = 80;
    let z = vec![0.3; rows];
    let mut out = vec![0.0; rows];
    let e = batch::forward_dynamics_batch(&robot, &z, &z, &z, &mut out).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("row 0") && msg.contains("singular"), "{msg}");
}
