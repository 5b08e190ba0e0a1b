//! Bad input gives an error, never a panic, a stale model or a silent NaN.

mod common;
use nalgebra::{Matrix3, Vector3};
use robodyn::algorithms::{
    forward_kinematics::frame_pose, jacobian::jacobian, statics::static_torques,
};
use robodyn::control::{ComputedTorque, Controller, PdGravity};
use robodyn::trajectory::Trajectory;
use robodyn::{
    models, Friction, Inertia, JacobianFrame, JointKind, JointLimits, Pose, RobotBuilder, Workspace,
};
use std::sync::Arc;

fn rod() -> Inertia {
    Inertia::from_com(1.0, Vector3::new(0.5, 0.0, 0.0), Matrix3::identity() * 0.01)
}

fn one_joint() -> (RobotBuilder, usize) {
    let mut b = RobotBuilder::new("arm");
    let j = b
        .add_joint(
            "j",
            None,
            JointKind::Revolute,
            [0.0, 0.0, 1.0],
            Pose::IDENTITY,
            rod(),
        )
        .unwrap();
    (b, j)
}

fn nan_pose() -> Pose {
    Pose::new(Matrix3::identity(), Vector3::new(f64::NAN, 0.0, 0.0))
}

fn skewed_pose() -> Pose {
    Pose::new(Matrix3::identity() * 2.0, Vector3::zeros())
}

#[test]
fn the_builder_refuses_indices_it_does_not_have() {
    let (mut b, j) = one_joint();
    let e = b
        .add_link("tip", Some(99), Pose::IDENTITY, Inertia::ZERO)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("\"tip\"") && e.contains("99") && e.contains("below 1"),
        "{e}"
    );
    let tip = b
        .add_link("tip", Some(j), Pose::IDENTITY, Inertia::ZERO)
        .unwrap();
    let e = b.set_tool(99, Pose::IDENTITY).unwrap_err().to_string();
    assert!(e.contains("tool link") && e.contains("99"), "{e}");
    b.set_tool(tip, Pose::IDENTITY).unwrap();
    for e in [
        b.set_limits(99, JointLimits::default()).unwrap_err(),
        b.set_friction(99, Friction::default()).unwrap_err(),
        b.set_motor(99, 0.0, 1.0).unwrap_err(),
    ] {
        assert!(e.to_string().contains("99"), "{e}");
    }
    assert_eq!(b.build().unwrap().n(), 1);
}

#[test]
fn the_builder_validates_masses_inertias_placements_and_axes() {
    let bad_inertias = [
        Inertia {
            mass: f64::NAN,
            ..Inertia::ZERO
        },
        Inertia {
            mass: -1.0,
            ..Inertia::ZERO
        },
        Inertia {
            io: Matrix3::identity() * f64::NAN,
            ..rod()
        },
        Inertia {
            h: Vector3::new(f64::INFINITY, 0.0, 0.0),
            ..rod()
        },
        Inertia {
            io: Matrix3::new(1.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
            ..rod()
        },
        Inertia {
            mass: 0.0,
            h: Vector3::new(1.0, 0.0, 0.0),
            io: Matrix3::zeros(),
        },
    ];
    for inertia in bad_inertias {
        let mut b = RobotBuilder::new("arm");
        let e = b
            .add_joint(
                "j",
                None,
                JointKind::Revolute,
                [0.0, 0.0, 1.0],
                Pose::IDENTITY,
                inertia,
            )
            .unwrap_err()
            .to_string();
        assert!(e.contains("joint \"j\" inertia"), "{e}");
        let e = b
            .add_link("l", None, Pose::IDENTITY, inertia)
            .unwrap_err()
            .to_string();
        assert!(e.contains("link \"l\" inertia"), "{e}");
    }
    // A tensor that is not positive semi-definite still loads (published models have them).
    let indefinite = Inertia::from_com(
        1.0,
        Vector3::zeros(),
        Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -0.1)),
    );
    let mut b = RobotBuilder::new("arm");
    b.add_joint(
        "j",
        None,
        JointKind::Revolute,
        [0.0, 0.0, 1.0],
        Pose::IDENTITY,
        indefinite,
    )
    .unwrap();
    for pose in [nan_pose(), skewed_pose()] {
        let mut b = RobotBuilder::new("arm");
        let e = b
            .add_joint("j", None, JointKind::Revolute, [0.0, 0.0, 1.0], pose, rod())
            .unwrap_err()
            .to_string();
        assert!(e.contains("joint \"j\" placement"), "{e}");
        let (mut b, j) = one_joint();
        let e = b
            .add_link("l", Some(j), pose, Inertia::ZERO)
            .unwrap_err()
            .to_string();
        assert!(e.contains("link \"l\" placement"), "{e}");
        assert!(b.set_tool(0, pose).is_err());
    }
    for axis in [[f64::NAN, 0.0, 0.0], [0.0; 3], [f64::INFINITY, 0.0, 0.0]] {
        let mut b = RobotBuilder::new("arm");
        assert!(b
            .add_joint("j", None, JointKind::Revolute, axis, Pose::IDENTITY, rod())
            .is_err());
    }
    let (mut b, _) = one_joint();
    assert!(b.set_gravity([0.0, f64::NAN, 0.0]).is_err());
    let e = b
        .set_limits(
            0,
            JointLimits {
                lower: f64::NAN,
                ..JointLimits::default()
            },
        )
        .unwrap_err()
        .to_string();
    assert!(e.contains("lower"), "{e}");
    assert!(b
        .set_limits(
            0,
            JointLimits {
                lower: 1.0,
                upper: 0.0,
                ..JointLimits::default()
            }
        )
        .is_err());
    assert!(b
        .set_limits(
            0,
            JointLimits {
                effort: f64::NAN,
                ..JointLimits::default()
            }
        )
        .is_err());
    assert!(b
        .set_friction(
            0,
            Friction {
                viscous: -1.0,
                ..Friction::default()
            }
        )
        .is_err());
    assert!(b
        .set_friction(
            0,
            Friction {
                coulomb_positive: f64::NAN,
                ..Friction::default()
            }
        )
        .is_err());
    assert!(b.set_motor(0, -1.0, 1.0).is_err());
    assert!(b.set_motor(0, 1.0, f64::INFINITY).is_err());
}

/// An axis [1e300, 1e300, 0] used to normalise to zero (its norm overflowed): H = 0, τ = 0.
#[test]
fn huge_and_tiny_axes_normalise_to_unit_vectors() {
    for axis in [[1e300, 1e300, 0.0], [1e-300, 1e-300, 0.0], [3.0, 4.0, 0.0]] {
        let mut b = RobotBuilder::new("arm");
        let j = b
            .add_joint("j", None, JointKind::Revolute, axis, Pose::IDENTITY, rod())
            .unwrap();
        let a = b.clone().build().unwrap().joints()[j].axis;
        assert!((a.norm() - 1.0).abs() < 1e-15, "{axis:?} → {a:?}");
        let robot = b.build().unwrap();
        let h = robot.mass_matrix(&[0.0]).unwrap()[(0, 0)];
        assert!(h > 0.1, "{axis:?}: H = {h}");
    }
}

#[test]
fn tool_and_base_must_be_rigid_transforms() {
    let robot = models::puma560();
    for pose in [nan_pose(), skewed_pose()] {
        assert!(robot.clone().with_tool(pose, None).is_err());
        assert!(robot.clone().with_base(pose).is_err());
    }
    let moved = robot
        .clone()
        .with_base(Pose::translation(1.0, 0.0, 0.0))
        .unwrap();
    let q = [0.1; 6];
    let (a, b) = (
        robot.forward_kinematics(&q, None).unwrap(),
        moved.forward_kinematics(&q, None).unwrap(),
    );
    assert!((b[(0, 3)] - a[(0, 3)] - 1.0).abs() < 1e-12);
}

#[test]
fn link_indices_out_of_range_are_errors() {
    let robot = models::puma560();
    let mut ws = Workspace::new(&robot);
    let q = [0.1; 6];
    let e = jacobian(&robot, &mut ws, &q, Some(99), JacobianFrame::Base)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("link:") && e.contains("99"), "{e}");
    assert!(frame_pose(&robot, &mut ws, &q, Some(99)).is_err());
    assert!(static_torques(&robot, &mut ws, &q, &[0.0; 6], Some(99)).is_err());
}

#[test]
fn wrong_length_slices_are_errors() {
    let robot = Arc::new(models::puma560());
    let traj = Trajectory::quintic(&[0.0; 6], &[1.0; 6], 1.0).unwrap();
    let (mut a, mut b, mut c) = (vec![0.0; 6], vec![0.0; 6], vec![0.0; 3]);
    let e = traj
        .sample_into(0.5, &mut a, &mut b, &mut c)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("qdd:") && e.contains("6 values"), "{e}");
    let mut d = vec![0.0; 6];
    assert!(traj.sample_into(f64::NAN, &mut a, &mut b, &mut d).is_err());
    let ctm = ComputedTorque::new(robot.clone(), traj, &[100.0], &[20.0]).unwrap();
    let pd = PdGravity::new(robot.clone(), &[0.0; 6], &[10.0], &[1.0]).unwrap();
    let mut ws = Workspace::new(&robot);
    let mut short = vec![0.0; 2];
    for c in [&ctm as &dyn Controller, &pd] {
        let e = c
            .torque(&mut ws, 0.1, &[0.0; 6], &[0.0; 6], &mut short)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("tau:"), "{e}");
        assert!(c
            .torque(&mut ws, 0.1, &[0.0; 3], &[0.0; 6], &mut [0.0; 6])
            .is_err());
        assert!(c
            .torque(&mut ws, 0.1, &[0.0; 6], &[0.0; 2], &mut [0.0; 6])
            .is_err());
    }
    // A workspace of another robot.
    let mut other = Workspace::new(&models::two_link(1.0, 1.0, 1.0, 1.0, [0.0; 2]).unwrap());
    assert!(ctm
        .torque(&mut other, 0.1, &[0.0; 6], &[0.0; 6], &mut [0.0; 6])
        .is_err());
    assert!(robot
        .friction_torques_into(&[0.0; 2], &mut [0.0; 6])
        .is_err());
    assert!(robot
        .friction_torques_into(&[0.0; 6], &mut [0.0; 2])
        .is_err());
}

fn chain(n: usize) -> robodyn::Robot {
    let mut b = RobotBuilder::new("chain");
    let mut parent = None;
    for i in 0..n {
        let axis = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0]][i % 2];
        let j = b
            .add_joint(
                &format!("j{i}"),
                parent,
                JointKind::Revolute,
                axis,
                Pose::translation(0.0, 0.0, 0.1),
                rod(),
            )
            .unwrap();
        b.add_link(&format!("l{i}"), Some(j), Pose::IDENTITY, Inertia::ZERO)
            .unwrap();
        parent = Some(j);
    }
    b.build().unwrap()
}

/// Building is O(n): a chain of 20,000 joints (which took hours with the cubic check).
#[test]
fn long_chains_build() {
    let robot = chain(20_000);
    assert_eq!(robot.n(), 20_000);
    assert!(robot.is_serial());
    // (A workspace holds n×n matrices: compute on a shorter chain.)
    let robot = chain(2_000);
    let tau = robot.gravity_torques(&vec![0.0; 2_000]).unwrap();
    assert!(tau.iter().all(|x| x.is_finite()));
}

#[cfg(feature = "urdf")]
#[test]
fn a_5000_joint_urdf_chain_loads() {
    let n = 5000;
    let mut xml = String::from(r#"<robot name="long"><link name="l0"/>"#);
    for i in 1..=n {
        xml += &format!(
            r#"<link name="l{i}"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
            <joint name="j{i}" type="revolute"><parent link="l{}"/><child link="l{i}"/><origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>"#,
            i - 1
        );
    }
    xml += "</robot>";
    let robot = robodyn::Robot::from_urdf_string(&xml, None).unwrap();
    assert_eq!(robot.n(), n);
    assert_eq!(robot.tool().0, format!("l{n}"));
}

/// A tree of revolute joints about z, joint i a child of `parents[i]`, built as given.
fn revolute_tree(parents: &[Option<usize>]) -> robodyn::Result<robodyn::Robot> {
    let mut b = RobotBuilder::new("tree");
    for (i, &parent) in parents.iter().enumerate() {
        let z = [0.0, 0.0, 1.0];
        b.add_joint(
            &format!("j{i}"),
            parent,
            JointKind::Revolute,
            z,
            Pose::IDENTITY,
            rod(),
        )?;
    }
    b.build()
}

#[test]
fn joints_out_of_depth_first_order_are_refused() {
    // j0 → j1, a second root j2, then j3 under j1: j1's subtree is not contiguous.
    let e = revolute_tree(&[None, Some(0), None, Some(1)])
        .unwrap_err()
        .to_string();
    assert!(e.contains("depth-first") && e.contains("joint 3"), "{e}");
    // j0 → j1 → j2, j0 → j3, a second root j4: depth-first, accepted.
    let robot = revolute_tree(&[None, Some(0), Some(1), Some(0), None]).unwrap();
    assert!(!robot.is_serial() && robot.is_ancestor(0, 3) && !robot.is_ancestor(1, 3));
}

/// Finite inputs that overflow (q̇ = 1e200, τ = 1e308) used to give NaN; now the result is
/// refused with an error that names the input.
#[test]
fn overflowing_inputs_are_errors_naming_the_input() {
    let robot = models::puma560();
    let q = [0.1; 6];
    let fast = [1e200; 6];
    let z = [0.0; 6];
    let named = |e: robodyn::Error, input: &str| {
        let msg = e.to_string();
        assert!(matches!(e, robodyn::Error::Overflow { .. }), "{msg}");
        assert!(
            msg.contains(&format!("is {input} (")),
            "{msg} should name {input}"
        );
    };
    named(
        robot.inverse_dynamics(&q, &fast, &z, None).unwrap_err(),
        "qd",
    );
    named(robot.bias_torques(&q, &fast).unwrap_err(), "qd");
    named(robot.kinetic_energy(&q, &fast).unwrap_err(), "qd");
    named(robot.coriolis_matrix(&q, &[1e300; 6]).unwrap_err(), "qd");
    named(
        robot
            .forward_dynamics(
                &q,
                &z,
                &[1e308, -1e308, 1e308, -1e308, 1e308, -1e308],
                robodyn::ForwardDynamicsMethod::Aba,
            )
            .unwrap_err(),
        "tau",
    );
    named(
        robot
            .inverse_dynamics(&q, &z, &[1e308; 6], None)
            .unwrap_err(),
        "qdd",
    );
    // Batches name the row.
    let mut qs = vec![0.1; 12];
    let mut qds = vec![0.0; 12];
    qds[6..].fill(1e200);
    let mut tau = vec![0.0; 12];
    let e = robodyn::batch::inverse_dynamics_batch(&robot, &qs, &qds, &vec![0.0; 12], &mut tau)
        .unwrap_err()
        .to_string();
    assert!(e.contains("row 1") && e.contains("qd (1e200"), "{e}");
    qs[0] = 0.2;
    assert!(robodyn::batch::inverse_dynamics_batch(
        &robot,
        &qs,
        &vec![0.0; 12],
        &vec![0.0; 12],
        &mut tau
    )
    .is_ok());
    // A huge but representable result is still returned.
    assert!(robot
        .inverse_dynamics(&q, &[1e100; 6], &z, None)
        .unwrap()
        .iter()
        .all(|x| x.is_finite()));
}

#[test]
fn trajectories_refuse_moves_that_overflow() {
    assert!(Trajectory::quintic(&[-1e308], &[1e308], 1.0).is_err());
    let e = Trajectory::quintic(&[0.0], &[1.0], 1e-200)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("duration:"), "{e}");
    assert!(Trajectory::trapezoidal(&[0.0], &[1e300], 1.0, 1e-300).is_err());
    assert!(
        Trajectory::via_points(&[vec![0.0], vec![1.0], vec![2.0]], &[0.0, 1e-300, 1.0]).is_err()
    );
}

/// The in-place algorithms, which fill a workspace, refuse an overflowing result as the
/// allocating methods do, so that no entry point returns a non-finite number.
#[test]
fn in_place_algorithms_refuse_overflowing_results() {
    use robodyn::algorithms::{
        aba::aba, coriolis::coriolis_matrix, crba::crba, energy::kinetic_energy,
        forward_dynamics::forward_dynamics_cholesky, forward_kinematics, jacobian::jacobian,
        rnea::rnea, statics::static_torques,
    };
    use robodyn::{JacobianFrame, Workspace};
    let overflow = |e: robodyn::Error, input: &str| {
        let msg = e.to_string();
        assert!(matches!(e, robodyn::Error::Overflow { .. }), "{msg}");
        assert!(
            msg.contains(&format!("is {input} (")),
            "{msg} should name {input}"
        );
    };
    let robot = models::puma560();
    let mut ws = Workspace::new(&robot);
    let (q, z, fast) = ([0.1; 6], [0.0; 6], [1e200; 6]);
    let huge = [1e308, -1e308, 1e308, -1e308, 1e308, -1e308];
    overflow(
        rnea(&robot, &mut ws, &q, &fast, &z, None).unwrap_err(),
        "qd",
    );
    overflow(aba(&robot, &mut ws, &q, &z, &huge).unwrap_err(), "tau");
    overflow(
        forward_dynamics_cholesky(&robot, &mut ws, &q, &z, &huge).unwrap_err(),
        "tau",
    );
    overflow(
        coriolis_matrix(&robot, &mut ws, &q, &[1e300; 6]).unwrap_err(),
        "qd",
    );
    overflow(
        kinetic_energy(&robot, &mut ws, &q, &fast).unwrap_err(),
        "qd",
    );
    // The workspace stays usable: the next finite call gives what a fresh one gives.
    let tau = rnea(&robot, &mut ws, &q, &z, &z, None).unwrap().clone();
    assert_eq!(tau, robot.inverse_dynamics(&q, &z, &z, None).unwrap());

    // Two prismatic joints along one axis, each driven to the largest float: the poses
    // overflow although every input is finite; so does J^T F for a wrench near the largest.
    let rod = [[0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1]];
    let slide = || robodyn::DHLink::prismatic(0.0, 0.0, 0.0, 0.0).with_inertial(1.0, [0.0; 3], rod);
    let slides = robodyn::Robot::from_dh(
        "slides",
        &[slide(), slide()],
        robodyn::DhConvention::Standard,
    )
    .unwrap();
    let mut ws = Workspace::new(&slides);
    let far = [f64::MAX, f64::MAX];
    overflow(
        forward_kinematics::link_poses(&slides, &mut ws, &far).unwrap_err(),
        "q",
    );
    overflow(
        forward_kinematics::joint_poses(&slides, &mut ws, &far).unwrap_err(),
        "q",
    );
    overflow(
        forward_kinematics::frame_pose(&slides, &mut ws, &far, None).unwrap_err(),
        "q",
    );
    // Λ, μ, p: μ holds the squares of q̇.
    let puma_ws = &mut Workspace::new(&robot);
    let e = robodyn::algorithms::task_space_dynamics::task_space_dynamics(
        &robot, puma_ws, &q, &fast, None, &[true; 6], 1e-8,
    )
    .unwrap_err();
    overflow(e, "qd");
    let stanford = models::stanford();
    let mut ws = Workspace::new(&stanford);
    let e = static_torques(&stanford, &mut ws, &[0.1; 6], &[f64::MAX; 6], None).unwrap_err();
    overflow(e, "wrench");
    let h = crba(&stanford, &mut ws, &[0.1; 6]).unwrap();
    assert!(h.iter().all(|x| x.is_finite()));
    assert!(
        jacobian(&stanford, &mut ws, &[0.1; 6], None, JacobianFrame::Base)
            .unwrap()
            .iter()
            .all(|x| x.is_finite())
    );
}
