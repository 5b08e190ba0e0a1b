mod common;
use common::*;
use nalgebra::{DMatrix, Matrix3, Vector3};
use rand::Rng;
use robodyn::{ForwardDynamicsMethod, JacobianFrame, Robot};

fn fixture(name: &str) -> String {
    format!("{}/tests/urdf/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn inertial_rpy_rotates_the_tensor() {
    let robot = Robot::from_urdf(&fixture("inertial_rotation.urdf"), None).unwrap();
    let arm = &robot.links()[1];
    assert_eq!(arm.name, "arm");
    let i = arm.inertia.inertia_com();
    assert!(
        (i - Matrix3::from_diagonal(&Vector3::new(2.0, 1.0, 2.5))).amax() < 1e-12,
        "{i}"
    );
    assert!((arm.inertia.com() - Vector3::new(0.1, 0.2, 0.3)).norm() < 1e-12);
    assert_eq!(arm.inertia.mass, 2.0);
}

#[test]
fn branched_tree_loads_in_depth_first_order() {
    let robot = Robot::from_urdf(&fixture("branched.urdf"), None).unwrap();
    assert_eq!(
        robot.joint_names(),
        ["torso_yaw", "left_shoulder", "right_slide", "right_spin"]
    );
    assert_eq!(
        robot.link_names(),
        [
            "base",
            "torso",
            "left_upper",
            "left_hand",
            "right_slider",
            "right_wheel"
        ]
    );
    assert!(!robot.is_serial());
    let j = &robot.joints()[1];
    assert_eq!(
        (
            j.friction.viscous,
            j.friction.coulomb_positive,
            j.friction.coulomb_negative
        ),
        (0.5, 0.1, -0.1)
    );
    assert_eq!(
        (
            j.limits.lower,
            j.limits.upper,
            j.limits.effort,
            j.limits.velocity
        ),
        (-2.0, 2.0, 50.0, 3.0)
    );
    assert!(
        robot.joints()[3].limits.upper.is_infinite(),
        "continuous joint has no position limit"
    );
    let axis = robot.joints()[2].axis;
    assert!((axis - Vector3::new(1.0, 1.0, 0.0).normalize()).norm() < 1e-15);
    // A tree has no default tool.
    let e = robot
        .forward_kinematics(&[0.0; 4], None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("tree") && e.contains("left_hand") && e.contains("right_wheel"),
        "{e}"
    );
    // The fixed hand keeps its own frame: 0.3 m along the upper arm's x, pitched 0.5 rad.
    let t_upper = robot
        .forward_kinematics(&[0.1, 0.2, 0.3, 0.4], Some("left_upper"))
        .unwrap();
    let t_hand = robot
        .forward_kinematics(&[0.1, 0.2, 0.3, 0.4], Some("left_hand"))
        .unwrap();
    let offset = robodyn::Pose::from_rpy_xyz([0.0, 0.5, 0.0], [0.3, 0.0, 0.0]).to_homogeneous();
    assert!((t_upper * offset - t_hand).amax() < 1e-14);
    // Total mass counts every link, fixed ones included.
    assert!((robot.total_mass() - (5.0 + 3.0 + 1.0 + 0.5 + 0.8 + 0.3)).abs() < 1e-12);
}

#[test]
fn branched_tree_dynamics_identities() {
    let robot = Robot::from_urdf(&fixture("branched.urdf"), Some("left_hand")).unwrap();
    let n = robot.n();
    let free = robot.clone().with_gravity([0.0; 3]).unwrap();
    let mut r = rng(61);
    for _ in 0..5 {
        let s = random_state(&mut r, n);
        let h = robot.mass_matrix(&s.q).unwrap();
        let mut cols = DMatrix::zeros(n, n);
        for j in 0..n {
            cols.set_column(
                j,
                &free
                    .inverse_dynamics(&s.q, &vec![0.0; n], &unit(n, j), None)
                    .unwrap(),
            );
        }
        assert_close(&h, &cols, 1e-12, "H columns");
        // Joints on different branches do not couple.
        assert_eq!(h[(1, 2)], 0.0);
        assert_eq!(h[(1, 3)], 0.0);
        let tau = robot.inverse_dynamics(&s.q, &s.qd, &s.qdd, None).unwrap();
        let qdd = robot
            .forward_dynamics(&s.q, &s.qd, tau.as_slice(), ForwardDynamicsMethod::Aba)
            .unwrap();
        assert_close_v(
            &qdd,
            &nalgebra::DVector::from_column_slice(&s.qdd),
            1e-9,
            "ABA inverts RNEA",
        );
        let j = robot.jacobian(&s.q, JacobianFrame::Base, None).unwrap();
        let jr = robot
            .jacobian(&s.q, JacobianFrame::Base, Some("right_wheel"))
            .unwrap();
        assert!(
            j.column(2).norm() == 0.0 && j.column(3).norm() == 0.0,
            "the hand does not depend on the right branch"
        );
        assert!(jr.column(1).norm() == 0.0 && jr.column(2).norm() > 0.0);
    }
}

fn error_of(name: &str) -> String {
    Robot::from_urdf(&fixture(name), None)
        .unwrap_err()
        .to_string()
}

#[test]
fn each_bad_urdf_is_a_clear_error() {
    for (file, words) in [
        ("missing_child.urdf", vec!["j1", "child", "nowhere"]),
        ("missing_parent.urdf", vec!["j1", "parent", "nowhere"]),
        ("two_parents.urdf", vec!["\"c\"", "two parent", "j1", "j2"]),
        ("cycle.urdf", vec!["cycle"]),
        ("duplicate_link.urdf", vec!["link \"a\"", "twice"]),
        ("duplicate_joint.urdf", vec!["joint \"j\"", "twice"]),
        ("negative_mass.urdf", vec!["link \"b\"", "mass"]),
        (
            "indefinite_inertia.urdf",
            vec!["link \"b\"", "positive semi-definite"],
        ),
        (
            "floating.urdf",
            vec!["joint \"j\"", "Floating", "not supported"],
        ),
        ("malformed.urdf", vec!["malformed"]),
    ] {
        let e = error_of(file);
        for w in words {
            assert!(e.contains(w), "{file}: {e:?} lacks {w:?}");
        }
    }
    let e = Robot::from_urdf("/no/such/robot.urdf", None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("/no/such/robot.urdf") && e.contains("cannot read"),
        "{e}"
    );
    let e = Robot::from_urdf(&fixture("branched.urdf"), Some("nope"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("tip") && e.contains("nope"), "{e}");
}

/// Truncated and mutated URDF text gives errors or robots, never a panic.
#[test]
fn mutated_urdf_never_panics() {
    let text = std::fs::read_to_string(fixture("branched.urdf")).unwrap();
    let bytes = text.as_bytes();
    for cut in (0..bytes.len()).step_by(7) {
        let _ = Robot::from_urdf_string(&String::from_utf8_lossy(&bytes[..cut]), None);
    }
    let mut r = rng(67);
    let alphabet = b"<>/\"= -.0123456789eE+naifNAIFxyz";
    for _ in 0..400 {
        let mut m = bytes.to_vec();
        for _ in 0..r.random_range(1..6) {
            let i = r.random_range(0..m.len());
            match r.random_range(0..3) {
                0 => m[i] = alphabet[r.random_range(0..alphabet.len())],
                1 => {
                    m.remove(i);
                }
                _ => m.insert(i, alphabet[r.random_range(0..alphabet.len())]),
            }
        }
        if let Ok(robot) = Robot::from_urdf_string(&String::from_utf8_lossy(&m), Some("left_hand"))
        {
            // Whatever loads must compute finite results or clean errors.
            let q = vec![0.1; robot.n()];
            let tau = robot.inverse_dynamics(&q, &q, &q, None).unwrap();
            assert!(
                tau.iter().all(|x| x.is_finite()),
                "non-finite torques from a loaded model"
            );
            if let Ok(qdd) = robot.forward_dynamics(&q, &q, &q, ForwardDynamicsMethod::Aba) {
                assert!(
                    qdd.iter().all(|x| x.is_finite()),
                    "non-finite accelerations from a loaded model"
                );
            }
        }
    }
}

fn one_joint(limit: &str, dynamics: &str) -> String {
    format!(
        r#"<robot name="r"><link name="a"/>
        <link name="b"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
        <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>{limit}{dynamics}</joint></robot>"#
    )
}

#[test]
fn nan_limits_and_bad_dynamics_values_are_refused() {
    let ok = r#"<limit lower="-1" upper="1" effort="10" velocity="2"/>"#;
    assert!(Robot::from_urdf_string(&one_joint(ok, ""), None).is_ok());
    for (limit, dynamics, words) in [
        (
            r#"<limit lower="nan" upper="1" effort="10" velocity="2"/>"#,
            "",
            vec!["\"j\"", "lower", "NaN"],
        ),
        (
            r#"<limit lower="-1" upper="NaN" effort="10" velocity="2"/>"#,
            "",
            vec!["upper"],
        ),
        (
            r#"<limit lower="-1" upper="1" effort="nan" velocity="2"/>"#,
            "",
            vec!["effort"],
        ),
        (
            r#"<limit lower="-1" upper="1" effort="1" velocity="nan"/>"#,
            "",
            vec!["velocity"],
        ),
        (
            ok,
            r#"<dynamics damping="nan" friction="0"/>"#,
            vec!["damping", "≥ 0"],
        ),
        (
            ok,
            r#"<dynamics damping="-0.5" friction="0"/>"#,
            vec!["damping", "-0.5"],
        ),
        (
            ok,
            r#"<dynamics damping="0" friction="-1"/>"#,
            vec!["friction", "-1"],
        ),
        (
            ok,
            r#"<dynamics damping="0" friction="inf"/>"#,
            vec!["friction", "inf"],
        ),
    ] {
        let e = Robot::from_urdf_string(&one_joint(limit, dynamics), None)
            .unwrap_err()
            .to_string();
        for w in words {
            assert!(e.contains(w), "{limit} {dynamics}: {e:?} lacks {w:?}");
        }
    }
}
