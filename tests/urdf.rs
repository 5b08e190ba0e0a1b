mod common;
use common::*;
use nalgebra::{DMatrix, Matrix3, Vector3};
use rand::Rng;
use robodyn::{ForwardDynamicsMethod, Inconsistency, JacobianFrame, Robot, UrdfOptions};

fn fixture(name: &str) -> String {
    format!("{}/tests/urdf/{name}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn inertial_rpy_rotates_the_tensor() {
    let robot = Robot::from_urdf(fixture("inertial_rotation.urdf"), None).unwrap();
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
    let robot = Robot::from_urdf(fixture("branched.urdf"), None).unwrap();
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
    let robot = Robot::from_urdf(fixture("branched.urdf"), Some("left_hand")).unwrap();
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
    Robot::from_urdf(fixture(name), None)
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
        ("negative_mass.urdf", vec!["link \"b\"", "mass", "line "]),
        (
            "floating.urdf",
            vec!["joint \"j\"", "floating base", "line 11"],
        ),
        ("malformed.urdf", vec!["malformed"]),
    ] {
        let e = error_of(file);
        for w in words {
            assert!(e.contains(w), "{file}: {e:?} lacks {w:?}");
        }
    }
    // Non-physical inertias load, with a finding; a strict load refuses them.
    let strict = UrdfOptions {
        strict: true,
        ..UrdfOptions::default()
    };
    let e = Robot::from_urdf_with(fixture("indefinite_inertia.urdf"), &strict)
        .unwrap_err()
        .to_string();
    for w in ["link \"b\"", "positive semi-definite", "line 4", "strict"] {
        assert!(e.contains(w), "indefinite_inertia.urdf: {e:?} lacks {w:?}");
    }
    let e = Robot::from_urdf("/no/such/robot.urdf", None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("/no/such/robot.urdf") && e.contains("cannot read"),
        "{e}"
    );
    let e = Robot::from_urdf(fixture("branched.urdf"), Some("nope"))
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

/// A one-joint robot whose second link's body is `inertial` and whose joint carries `extra`,
/// inside a document that carries `around` beside the links.
fn tolerant(inertial: &str, extra: &str, around: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<robot name="r">{around}
  <link name="a"/>
  <link name="b">{inertial}</link>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="2"/>{extra}</joint>
</robot>"#
    )
}

const BOB: &str = r#"<inertial><origin xyz="0.2 0 0"/><mass value="2"/>
    <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.3"/></inertial>"#;

/// The mass matrix of the reference one-joint robot: H = I_yy + m·x² = 0.2 + 2·0.04.
fn h00(robot: &Robot) -> f64 {
    robot.mass_matrix(&[0.4]).unwrap()[(0, 0)]
}

#[test]
fn visual_collision_material_and_texture_never_stop_a_load() {
    let reference = Robot::from_urdf_string(&tolerant(BOB, "", ""), None).unwrap();
    assert!((h00(&reference) - 0.28).abs() < 1e-14);
    // An empty <texture/> (no filename), materials with and without colour, meshes whose
    // files do not exist, geometry that is not understood.
    let visual = r#"<visual><origin xyz="1 2 3"/><geometry><mesh filename="package://x/y.dae" scale="a b c"/></geometry>
        <material name="m"><texture/><color rgba="1 0 0"/></material></visual>
        <collision name="c"><geometry><blob/></geometry></collision>
        <collision><geometry><sphere/></geometry></collision>"#;
    let xml = tolerant(
        &format!("{visual}{BOB}{visual}"),
        "",
        r#"<material name="top"><texture/></material>"#,
    );
    let robot = Robot::from_urdf_string(&xml, None).unwrap();
    assert_eq!(robot, reference);
}

#[test]
fn gazebo_transmission_and_unknown_elements_never_stop_a_load() {
    let reference = Robot::from_urdf_string(&tolerant(BOB, "", ""), None).unwrap();
    let around = r#"<gazebo reference="b"><material>Gazebo/Grey</material><plugin name="p" filename="x.so"><a>1</a></plugin></gazebo>
      <transmission name="t"><type>transmission_interface/SimpleTransmission</type>
        <joint name="j"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
        <actuator name="m"><mechanicalReduction>50</mechanicalReduction></actuator></transmission>
      <ros2_control name="x"/><sensor name="s" update_rate="fast"/>"#;
    let extra = r#"<calibration rising="0.0"/><safety_controller k_velocity="10" soft_lower_limit="-0.9"/>
      <unknown attr="nonsense"/>"#;
    let robot = Robot::from_urdf_string(&tolerant(BOB, extra, around), None).unwrap();
    assert_eq!(robot, reference);
    // Unknown attributes on the elements that are read.
    let bob = BOB.replace("<mass value=\"2\"/>", "<mass value=\"2\" unit=\"kg\"/>");
    let robot = Robot::from_urdf_string(&tolerant(&bob, "", ""), None).unwrap();
    assert_eq!(robot, reference);
}

#[test]
fn namespaced_elements_and_attributes_are_ignored_declared_or_not() {
    let reference = Robot::from_urdf_string(&tolerant(BOB, "", ""), None).unwrap();
    // xacro leftovers: prefixes used without a declaration, on elements and attributes,
    // and a link in another namespace (which is not a URDF link).
    let around = r#"<xacro:property name="pi" value="3.14"/><xacro:include filename="x.xacro"/>
      <sdf:link name="a"/>"#;
    let bob = BOB.replace(
        "<mass value=\"2\"/>",
        "<mass value=\"2\" xacro:unit=\"kg\" gz:x=\"1\"/>",
    );
    let xml = tolerant(&bob, "<xacro:insert_block name=\"x\"/>", around);
    let robot = Robot::from_urdf_string(&xml, None).unwrap();
    assert_eq!(robot, reference);
    // Declared prefixes work the same; line numbers of errors are those of the file.
    let declared = xml.replace(
        "<robot name=\"r\">",
        "<robot name=\"r\" xmlns:xacro=\"http://www.ros.org/wiki/xacro\">",
    );
    assert_eq!(Robot::from_urdf_string(&declared, None).unwrap(), reference);
    let broken = xml.replace("<mass value=\"2\"", "<mass value=\"two\"");
    let e = Robot::from_urdf_string(&broken, None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("line 5") && e.contains("\"two\"") && e.contains("link \"b\""),
        "{e}"
    );
}

#[test]
fn inertial_without_inertia_or_mass_is_zero() {
    // No <inertia>: a point mass, H = m·x² = 0.08.
    let point = r#"<inertial><origin xyz="0.2 0 0"/><mass value="2"/></inertial>"#;
    let robot = Robot::from_urdf_string(&tolerant(point, "", ""), None).unwrap();
    assert!((h00(&robot) - 0.08).abs() < 1e-14, "{}", h00(&robot));
    assert_eq!(robot.links()[1].inertia.inertia_com(), Matrix3::zeros());
    // No <mass>: a massless body with a tensor, H = I_yy.
    let massless =
        r#"<inertial><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.3"/></inertial>"#;
    let robot = Robot::from_urdf_string(&tolerant(massless, "", ""), None).unwrap();
    assert_eq!(robot.links()[1].inertia.mass, 0.0);
    assert!((h00(&robot) - 0.2).abs() < 1e-14);
    // Missing tensor entries are zero; an empty <inertial/> is massless.
    let partial = r#"<inertial><mass value="1"/><inertia iyy="0.5"/></inertial>"#;
    let robot = Robot::from_urdf_string(&tolerant(partial, "", ""), None).unwrap();
    assert!((h00(&robot) - 0.5).abs() < 1e-14);
    let robot = Robot::from_urdf_string(&tolerant("<inertial/>", "", ""), None).unwrap();
    assert_eq!(robot.total_mass(), 0.0);
}

#[test]
fn errors_that_stay_errors_name_the_element_and_line() {
    for (inertial, extra, words) in [
        (
            r#"<inertial><mass value="-1"/></inertial>"#,
            "",
            vec!["line 4", "link \"b\"", "mass", "-1"],
        ),
        (
            r#"<inertial><mass value="inf"/></inertial>"#,
            "",
            vec!["line 4", "link \"b\"", "finite"],
        ),
        (
            r#"<inertial><inertia ixx="nan"/></inertial>"#,
            "",
            vec!["line 4", "ixx", "finite"],
        ),
        (
            r#"<inertial><origin xyz="0 0"/></inertial>"#,
            "",
            vec!["line 4", "xyz", "three finite numbers"],
        ),
        (BOB, r#"<mimic/>"#, vec![]),
    ] {
        let result = Robot::from_urdf_string(&tolerant(inertial, extra, ""), None);
        if words.is_empty() {
            assert!(result.is_ok());
            continue;
        }
        let e = result.unwrap_err().to_string();
        for w in words {
            assert!(e.contains(w), "{inertial}: {e:?} lacks {w:?}");
        }
    }
    let xml = tolerant(BOB, "", "").replace("<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0 0 0\"/>");
    let e = Robot::from_urdf_string(&xml, None).unwrap_err().to_string();
    assert!(
        e.contains("line 7") && e.contains("axis") && e.contains("\"j\""),
        "{e}"
    );
    let xml = tolerant(BOB, "", "").replace("<child link=\"b\"/>", "<child link=\"c\"/>");
    let e = Robot::from_urdf_string(&xml, None).unwrap_err().to_string();
    assert!(
        e.contains("line 6") && e.contains("\"c\"") && e.contains("does not exist"),
        "{e}"
    );
    let e = Robot::from_urdf_string("<model name=\"r\"/>", None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 1") && e.contains("<robot>"), "{e}");
    let e = Robot::from_urdf_string("<robot name=\"r\"/>", None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no <link>"), "{e}");
}

#[test]
fn non_physical_inertias_load_with_findings() {
    let cases = [
        // Not positive semi-definite beyond rounding (a vendor's rounded antenna tensor).
        (
            r#"<inertial><mass value="0.01"/><inertia ixx="1e-8" ixy="2e-8" ixz="0" iyy="1e-8" iyz="0" izz="1e-8"/></inertial>"#,
            "not positive semi-definite",
        ),
        // Principal moments 0.1, 0.1, 0.3: 0.3 > 0.1 + 0.1.
        (
            r#"<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.3"/></inertial>"#,
            "triangle inequality",
        ),
    ];
    for (inertial, what) in cases {
        let xml = tolerant(inertial, "", "");
        let (robot, findings) =
            Robot::from_urdf_string_with(&xml, &UrdfOptions::default()).unwrap();
        assert_eq!(findings.len(), 1, "{findings:?}");
        assert_eq!(findings[0].link, "b");
        assert!(findings[0].to_string().contains(what), "{}", findings[0]);
        assert_eq!(robot.check_physical(), findings);
        let strict = UrdfOptions {
            strict: true,
            ..UrdfOptions::default()
        };
        let e = Robot::from_urdf_string_with(&xml, &strict)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(what) && e.contains("link \"b\"") && e.contains("line 4"),
            "{e}"
        );
    }
    let (_, findings) =
        Robot::from_urdf_string_with(&tolerant(BOB, "", ""), &UrdfOptions::default()).unwrap();
    assert!(findings.is_empty());
    // Rounding in the last digits is not a finding: principal moments 1, 1, 2 + 2e-15.
    let edge = r#"<inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="2.000000000000002"/></inertial>"#;
    let (_, findings) =
        Robot::from_urdf_string_with(&tolerant(edge, "", ""), &UrdfOptions::default()).unwrap();
    assert!(findings.is_empty(), "{findings:?}");
    match &Robot::from_urdf(fixture("indefinite_inertia.urdf"), None)
        .unwrap()
        .check_physical()[..]
    {
        [f] => assert!(
            matches!(f.problem, Inconsistency::NotPositiveSemiDefinite { principal_moments } if principal_moments == [-1.0, 1.0, 1.0]),
            "{f:?}"
        ),
        other => panic!("{other:?}"),
    }
}

#[test]
fn check_physical_on_the_library_models() {
    assert_eq!(robodyn::models::panda().check_physical(), vec![]);
    // The Stanford arm's link 5: moments 0, 0.0004, 0.003.
    let stanford = robodyn::models::stanford().check_physical();
    assert_eq!(stanford.len(), 1);
    assert_eq!(stanford[0].link, "link5");
    // The Puma 560 as the Robotics Toolbox publishes it: link 1 has the single
    // moment I_yy = 0.35, link 3 the moments 0.0125, 0.066, 0.086 (0.086 > 0.0125 + 0.066).
    let puma = robodyn::models::puma560().check_physical();
    let links: Vec<&str> = puma.iter().map(|f| f.link.as_str()).collect();
    assert_eq!(links, ["link1", "link3"], "{puma:?}");
    assert!(puma
        .iter()
        .all(|f| matches!(f.problem, Inconsistency::TriangleInequality { .. })));
}

/// Kinematics and dynamics of two robots with the same joints agree, link frames by name.
fn assert_same_dynamics(a: &Robot, b: &Robot, what: &str) {
    assert_eq!(a.joint_names(), b.joint_names(), "{what}: joint order");
    let n = a.n();
    let mut r = rng(71);
    for _ in 0..3 {
        let s = random_state(&mut r, n);
        for name in a.link_names() {
            let (ta, tb) = (
                a.forward_kinematics(&s.q, Some(&name)).unwrap(),
                b.forward_kinematics(&s.q, Some(&name)).unwrap(),
            );
            assert!((ta - tb).amax() < 1e-12, "{what}: pose of {name}");
        }
        if a.target_link(None).is_ok() {
            let (ta, tb) = (
                a.forward_kinematics(&s.q, None).unwrap(),
                b.forward_kinematics(&s.q, None).unwrap(),
            );
            assert!((ta - tb).amax() < 1e-12, "{what}: tool pose");
        }
        let scale = |m: &DMatrix<f64>| m.amax().max(1.0);
        let (ha, hb) = (a.mass_matrix(&s.q).unwrap(), b.mass_matrix(&s.q).unwrap());
        assert!(
            (&ha - &hb).amax() < 1e-12 * scale(&ha),
            "{what}: H\n{ha}\n{hb}"
        );
        let (ta, tb) = (
            a.inverse_dynamics(&s.q, &s.qd, &s.qdd, None).unwrap(),
            b.inverse_dynamics(&s.q, &s.qd, &s.qdd, None).unwrap(),
        );
        assert!(
            (&ta - &tb).amax() < 1e-11 * ta.amax().max(1.0),
            "{what}: RNEA"
        );
        let (mut fa, mut fb) = (vec![0.0; n], vec![0.0; n]);
        a.friction_torques_into(&s.qd, &mut fa).unwrap();
        b.friction_torques_into(&s.qd, &mut fb).unwrap();
        assert_eq!(fa, fb, "{what}: friction");
    }
    assert_eq!(a.qlim(), b.qlim(), "{what}: qlim");
    assert_eq!(a.qdlim(), b.qdlim(), "{what}: qdlim");
    assert_eq!(
        a.effort_limits(),
        b.effort_limits(),
        "{what}: effort limits"
    );
    assert_eq!(a.gravity(), b.gravity(), "{what}: gravity");
    let arm = |r: &Robot| -> Vec<f64> { r.joints().iter().map(|j| j.armature()).collect() };
    assert_eq!(arm(a), arm(b), "{what}: armature");
}

#[test]
fn to_urdf_round_trips_the_library_models_and_urdf_robots() {
    let mut robots: Vec<Robot> = test_robots();
    robots.push(Robot::from_urdf(fixture("branched.urdf"), Some("left_hand")).unwrap());
    robots.push(Robot::from_urdf(fixture("inertial_rotation.urdf"), None).unwrap());
    robots.push(
        robodyn::models::puma560()
            .with_gravity([0.0, 1.0, -9.0])
            .unwrap()
            .with_base(robodyn::Pose::from_rpy_xyz(
                [0.1, 0.2, 0.3],
                [1.0, 2.0, 3.0],
            ))
            .unwrap()
            .with_tool(robodyn::Pose::translation(0.0, 0.0, 0.1), None)
            .unwrap(),
    );
    for robot in robots {
        let xml = robot.to_urdf();
        let again = Robot::from_urdf_string(&xml, None)
            .unwrap_or_else(|e| panic!("{}: {e}\n{xml}", robot.name()));
        assert_same_dynamics(&robot, &again, robot.name());
        // Written again, the document is the same (a fixed point).
        let twice = Robot::from_urdf_string(&again.to_urdf(), None).unwrap();
        assert_same_dynamics(&again, &twice, robot.name());
    }
}

#[test]
fn rpy_of_to_urdf_covers_gimbal_lock() {
    for rpy in [
        [0.3, std::f64::consts::FRAC_PI_2, 0.0],
        [0.2, -std::f64::consts::FRAC_PI_2, 0.0],
        [3.1, 0.2, -2.9],
    ] {
        let xml = format!(
            r#"<robot name="r"><link name="a"/><link name="b"><inertial><mass value="1"/><inertia ixx="1" iyy="2" izz="2.5"/></inertial></link>
            <joint name="j" type="revolute"><parent link="a"/><child link="b"/><origin xyz="1 2 3" rpy="{} {} {}"/><limit lower="-1" upper="1"/></joint></robot>"#,
            rpy[0], rpy[1], rpy[2]
        );
        let robot = Robot::from_urdf_string(&xml, None).unwrap();
        let again = Robot::from_urdf_string(&robot.to_urdf(), None).unwrap();
        assert_same_dynamics(&robot, &again, "rpy");
    }
}

#[test]
fn read_back_accessors() {
    let robot = Robot::from_urdf(fixture("branched.urdf"), Some("left_hand")).unwrap();
    let [lower, upper] = robot.qlim();
    assert_eq!((lower[1], upper[1]), (-2.0, 2.0));
    assert!(lower[3] == f64::NEG_INFINITY && upper[3] == f64::INFINITY);
    assert_eq!(robot.qdlim()[1], 3.0);
    assert_eq!(robot.effort_limits()[1], 50.0);
    let hand = robot.link("left_hand").unwrap();
    assert_eq!(hand.joint.as_deref(), Some("left_shoulder"));
    let upper_arm = robot.link("left_upper").unwrap();
    assert_eq!(upper_arm.joint.as_deref(), Some("left_shoulder"));
    assert_eq!(upper_arm.placement, robodyn::Pose::IDENTITY);
    assert_eq!(robot.link("base").unwrap().joint, None);
    let e = robot.link("nope").unwrap_err().to_string();
    assert!(e.contains("nope") && e.contains("left_hand"), "{e}");
    let arm = Robot::from_urdf(fixture("inertial_rotation.urdf"), None)
        .unwrap()
        .link("arm")
        .unwrap();
    assert!((arm.inertia - Matrix3::from_diagonal(&Vector3::new(2.0, 1.0, 2.5))).amax() < 1e-12);
    assert!((arm.com - Vector3::new(0.1, 0.2, 0.3)).norm() < 1e-12);
    assert_eq!(arm.mass, 2.0);
    assert_eq!(robot.base(), robodyn::Pose::IDENTITY);
    let b = robodyn::Pose::from_rpy_xyz([0.1, 0.0, 0.0], [0.0, 0.0, 1.0]);
    let moved = robot.clone().with_base(b).unwrap().with_base(b).unwrap();
    assert!((moved.base().to_homogeneous() - (b * b).to_homogeneous()).amax() < 1e-15);
}

#[test]
fn without_friction_clears_the_dh_table_too() {
    let puma = robodyn::models::puma560();
    assert!(puma
        .dh_table()
        .unwrap()
        .1
        .iter()
        .any(|r| r.viscous_friction != 0.0));
    let clean = puma.without_friction();
    let (convention, rows) = clean.dh_table().unwrap();
    assert!(rows
        .iter()
        .all(|r| r.viscous_friction == 0.0 && r.coulomb_friction == [0.0; 2]));
    // The table describes the robot: rebuilt from it, the robot is the same.
    let rebuilt = Robot::from_dh(clean.name(), rows, convention).unwrap();
    assert_eq!(rebuilt, clean);
}

#[test]
fn a_serial_chain_ending_in_fixed_frames_takes_the_last_as_its_tool() {
    // UR5's ending: the last body carries ee_link and tool0 (fixed), and a fixed "base"
    // frame hangs off the root: several leaves, one chain.
    let xml = |ending: &str| {
        format!(
            r#"<robot name="arm"><link name="base_link"/><link name="base"/><link name="l1"/><link name="l2"/>{}
          <joint name="b" type="fixed"><parent link="base_link"/><child link="base"/></joint>
          <joint name="j1" type="revolute"><parent link="base_link"/><child link="l1"/><axis xyz="0 0 1"/>
            <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
          <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.5"/>
            <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
          {ending}</robot>"#,
            r#"<link name="ee_link"/><link name="flange"/><link name="tool0"/>"#
        )
    };
    let frames = r#"<joint name="ee" type="fixed"><parent link="l2"/><child link="ee_link"/><origin xyz="0.1 0 0"/></joint>
          <joint name="f" type="fixed"><parent link="l2"/><child link="flange"/><origin xyz="0 0 0.2"/></joint>
          <joint name="t" type="fixed"><parent link="flange"/><child link="tool0"/><origin xyz="0 0 0.05"/></joint>"#;
    let robot = Robot::from_urdf_string(&xml(frames), None).unwrap();
    assert_eq!(robot.tool().0, "tool0");
    let q = [0.3, -0.4];
    let tool = robot.forward_kinematics(&q, None).unwrap();
    assert_eq!(tool, robot.forward_kinematics(&q, Some("tool0")).unwrap());
    assert_ne!(tool, robot.forward_kinematics(&q, Some("l2")).unwrap());
    // the last of the frames in file order, whatever their depth
    let swapped = r#"<joint name="f" type="fixed"><parent link="l2"/><child link="flange"/><origin xyz="0 0 0.2"/></joint>
          <joint name="t" type="fixed"><parent link="flange"/><child link="tool0"/><origin xyz="0 0 0.05"/></joint>
          <joint name="ee" type="fixed"><parent link="l2"/><child link="ee_link"/><origin xyz="0.1 0 0"/></joint>"#;
    assert_eq!(
        Robot::from_urdf_string(&xml(swapped), None)
            .unwrap()
            .tool()
            .0,
        "ee_link"
    );
    // tip= overrides
    let named = Robot::from_urdf_string(&xml(frames), Some("l2")).unwrap();
    assert_eq!(named.tool().0, "l2");
}

#[test]
fn urdf_mimic_option_couples_and_to_urdf_writes_it_back() {
    let xml = r#"<robot name="gripper"><link name="base"/>
      <link name="left"><inertial><origin xyz="0 0.05 0"/><mass value="0.1"/>
        <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
      <link name="right"><inertial><origin xyz="0 -0.05 0"/><mass value="0.1"/>
        <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
      <joint name="l" type="prismatic"><parent link="base"/><child link="left"/><axis xyz="0 1 0"/>
        <limit lower="0" upper="0.04" effort="10" velocity="0.1"/></joint>
      <joint name="r" type="prismatic"><parent link="base"/><child link="right"/><axis xyz="0 1 0"/>
        <limit lower="-0.04" upper="0" effort="10" velocity="0.1"/><mimic joint="l" multiplier="-1"/></joint>
    </robot>"#;
    let options = UrdfOptions {
        mimic: true,
        tip: Some("left".into()),
        ..UrdfOptions::default()
    };
    let (robot, _) = Robot::from_urdf_string_with(xml, &options).unwrap();
    assert_eq!(robot.joint_names(), ["l"]);
    // both fingers move along y, opposite: H = 0.1 + 0.1
    let h = robot.mass_matrix(&[0.01]).unwrap();
    assert!((h[(0, 0)] - 0.2).abs() < 1e-14);
    let written = robot.to_urdf();
    assert!(
        written.contains(r#"<mimic joint="l" multiplier="-1.0" offset="0.0"/>"#),
        "{written}"
    );
    let (again, _) = Robot::from_urdf_string_with(&written, &options).unwrap();
    assert_eq!(again, robot);
    // without the option, both joints are coordinates, and a <mimic> is never read
    assert_eq!(Robot::from_urdf_string(xml, Some("left")).unwrap().n(), 2);
    let empty = xml.replace(r#"<mimic joint="l" multiplier="-1"/>"#, "<mimic/>");
    assert_eq!(
        Robot::from_urdf_string(&empty, Some("left")).unwrap().n(),
        2
    );
    let e = Robot::from_urdf_string_with(&empty, &options)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("line 9") && e.contains("joint \"r\"") && e.contains("joint attribute"),
        "{e}"
    );
}

/// With mimic joints every joint of the full model rubs at its own velocity v = G·q̇, and its
/// friction torque reaches the coordinates as Gᵀ·τ_f,full: the same in `friction_torques_into`
/// and in forward dynamics with friction.
#[test]
fn a_mimic_joint_s_friction_acts_through_the_coupling() {
    let xml = r#"<robot name="gripper"><link name="base"/>
      <link name="left"><inertial><origin xyz="0 0.05 0"/><mass value="0.1"/>
        <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
      <link name="right"><inertial><origin xyz="0 -0.05 0"/><mass value="0.1"/>
        <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
      <joint name="l" type="prismatic"><parent link="base"/><child link="left"/><axis xyz="0 1 0"/>
        <limit lower="0" upper="0.04" effort="10" velocity="0.1"/><dynamics damping="0.5" friction="0.1"/></joint>
      <joint name="r" type="prismatic"><parent link="base"/><child link="right"/><axis xyz="0 1 0"/>
        <limit lower="-0.08" upper="0" effort="10" velocity="0.1"/><dynamics damping="0.3" friction="0.2"/>
        <mimic joint="l" multiplier="-2"/></joint>
    </robot>"#;
    let options = UrdfOptions {
        mimic: true,
        tip: Some("left".into()),
        ..UrdfOptions::default()
    };
    let (robot, _) = Robot::from_urdf_string_with(xml, &options).unwrap();
    // v_l = 0.1, v_r = −0.2: τ_l = −(0.5·0.1 + 0.1) = −0.15, τ_r = −(0.3·(−0.2) − 0.2) = 0.26;
    // on the coordinate: τ_l − 2·τ_r = −0.67.
    let mut tau_f = [0.0];
    robot.friction_torques_into(&[0.1], &mut tau_f).unwrap();
    assert!((tau_f[0] + 0.67).abs() < 1e-14, "{tau_f:?}");
    let mut ws = robodyn::Workspace::new(&robot);
    let (q, qd, tau) = ([0.01], [0.1], [0.4]);
    let qdd = robodyn::algorithms::forward_dynamics::forward_dynamics_with_friction(
        &robot,
        &mut ws,
        &q,
        &qd,
        &tau,
        robodyn::ForwardDynamicsMethod::Aba,
    )
    .unwrap()[0];
    let free = robot
        .forward_dynamics(
            &q,
            &qd,
            &[tau[0] + tau_f[0]],
            robodyn::ForwardDynamicsMethod::Aba,
        )
        .unwrap()[0];
    assert!(
        (qdd - free).abs() < 1e-12 * free.abs().max(1.0),
        "{qdd} vs {free}"
    );
}
