//! Reduced models: the dynamics of a robot with joints locked are those of the full robot
//! with the locked joints held still at their positions.
mod common;
use common::*;
use nalgebra::DMatrix;
use rand::Rng;
use robodyn::{JacobianFrame, Robot};

fn check_locked(robot: &Robot, locked: &[usize], seed: u64) {
    let n = robot.n();
    let names = robot.joint_names();
    let locked_names: Vec<&str> = locked.iter().map(|&i| names[i].as_str()).collect();
    let free: Vec<usize> = (0..n).filter(|i| !locked.contains(i)).collect();
    let mut r = rng(seed);
    for _ in 0..3 {
        let s = random_state(&mut r, n);
        let reduced = robot.lock_joints(&locked_names, Some(&s.q)).unwrap();
        assert_eq!(reduced.n(), free.len());
        let pick = |v: &[f64]| -> Vec<f64> { free.iter().map(|&i| v[i]).collect() };
        let hold = |v: &[f64]| -> Vec<f64> {
            (0..n)
                .map(|i| if locked.contains(&i) { 0.0 } else { v[i] })
                .collect()
        };
        let what = format!("{} locking {locked_names:?}", robot.name());
        assert_eq!(reduced.link_names(), robot.link_names(), "{what}");
        let (q, qd, qdd) = (pick(&s.q), pick(&s.qd), pick(&s.qdd));
        for (k, name) in robot.link_names().iter().enumerate() {
            let full = robot.forward_kinematics(&s.q, Some(name)).unwrap();
            let red = reduced.forward_kinematics(&q, Some(name)).unwrap();
            assert!(
                (full - red).amax() < 1e-12,
                "{what}: pose of link {k} {name}"
            );
            let jf = robot
                .jacobian(&s.q, JacobianFrame::Base, Some(name))
                .unwrap();
            let jr = reduced
                .jacobian(&q, JacobianFrame::Base, Some(name))
                .unwrap();
            let jf_free = DMatrix::from_fn(6, free.len(), |r, c| jf[(r, free[c])]);
            assert!((jf_free - jr).amax() < 1e-12, "{what}: Jacobian of {name}");
        }
        let h = robot.mass_matrix(&s.q).unwrap();
        let h_free = DMatrix::from_fn(free.len(), free.len(), |r, c| h[(free[r], free[c])]);
        assert_close(&reduced.mass_matrix(&q).unwrap(), &h_free, 1e-12, &what);
        let tau = robot
            .inverse_dynamics(&s.q, &hold(&s.qd), &hold(&s.qdd), None)
            .unwrap();
        let tau_red = reduced.inverse_dynamics(&q, &qd, &qdd, None).unwrap();
        assert_close_v(
            &tau_red,
            &nalgebra::DVector::from_vec(pick(tau.as_slice())),
            1e-11,
            &what,
        );
        // Mass is kept, except inertia given directly to a root body that is locked: it no
        // longer moves, and the base carries no body of its own.
        if locked.iter().all(|&i| robot.joints()[i].parent.is_some()) {
            assert!(
                (reduced.total_mass() - robot.total_mass()).abs() < 1e-12 * robot.total_mass(),
                "{what}: mass"
            );
        }
    }
}

#[test]
fn reduced_dynamics_equal_the_full_dynamics_with_locked_joints_held() {
    let mut r = rng(91);
    for (k, robot) in test_robots().into_iter().enumerate() {
        let n = robot.n();
        // The first joint, the last, and a random subset.
        let mut sets = vec![vec![0], vec![n - 1]];
        let subset: Vec<usize> = (0..n).filter(|_| r.random_bool(0.4)).collect();
        if subset.len() < n {
            sets.push(subset);
        }
        for set in sets {
            if set.len() < n {
                check_locked(&robot, &set, 100 + k as u64);
            }
        }
    }
}

#[test]
fn lock_joints_defaults_to_zero_and_checks_its_arguments() {
    let panda = robodyn::models::panda();
    let zero = panda.lock_joints(&["q2"], None).unwrap();
    let explicit = panda
        .lock_joints(&["q2"], Some(&[0.3, 0.0, 0.1, -1.0, 0.0, 1.0, 0.0]))
        .unwrap();
    let q = [0.3, 0.1, -1.0, 0.0, 1.0, 0.0];
    assert!((zero.mass_matrix(&q).unwrap() - explicit.mass_matrix(&q).unwrap()).amax() < 1e-12);
    assert_eq!(zero.joint_names(), ["q1", "q3", "q4", "q5", "q6", "q7"]);
    let e = panda.lock_joints(&["nope"], None).unwrap_err().to_string();
    assert!(
        e.contains("names") && e.contains("nope") && e.contains("q7"),
        "{e}"
    );
    let e = panda
        .lock_joints(&["q1"], Some(&[0.0; 3]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("q") && e.contains("7 values"), "{e}");
    let e = panda
        .lock_joints(&["q1"], Some(&[f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("finite"), "{e}");
    // Locking nothing changes nothing; locking everything leaves a robot without joints.
    assert_eq!(
        panda
            .lock_joints(&[], None)
            .unwrap()
            .mass_matrix(&[0.0; 7])
            .unwrap(),
        panda.mass_matrix(&[0.0; 7]).unwrap()
    );
    let all = panda
        .lock_joints(&["q1", "q2", "q3", "q4", "q5", "q6", "q7"], None)
        .unwrap();
    assert_eq!(all.n(), 0);
}
