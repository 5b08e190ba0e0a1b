//! The in-place kernels allocate nothing once the workspace exists.

use robodyn::algorithms::{
    aba::aba, crba::crba, forward_dynamics::forward_dynamics_cholesky, forward_kinematics,
    jacobian, rnea,
};
use robodyn::algorithms::{aba_derivatives, linearize, minverse, rnea_derivatives};
use robodyn::{models, JacobianFrame, Workspace};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// Counts the allocations of each thread, so that tests running side by side (and the test
/// harness itself) do not count each other's.
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
    static BYTES: Cell<usize> = const { Cell::new(0) };
}

fn count(bytes: usize) {
    // After a thread's locals are gone (at its exit) there is nothing left to count.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
    let _ = BYTES.try_with(|c| c.set(c.get() + bytes));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count(layout.size());
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count(new_size);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// The bytes this thread allocates in `f`.
fn bytes_in<R>(f: impl FnOnce() -> R) -> (R, usize) {
    let before = BYTES.with(Cell::get);
    let r = f();
    (r, BYTES.with(Cell::get) - before)
}

/// A workspace costs O(n) memory: the n×n matrices (H, its Cholesky factor, the
/// derivatives' buffers) are sized by the first call that needs them. A 2,000-joint chain's
/// workspace takes less than 4 kB a joint (one n×n matrix would be 32 MB), and a repeated
/// call allocates nothing.
#[test]
fn a_workspace_costs_memory_linear_in_the_joints() {
    let n = 2000;
    let links: Vec<_> = (0..n)
        .map(|_| {
            robodyn::DHLink::revolute(0.01, 0.3, 0.0, 0.0).with_inertial(
                0.1,
                [0.005, 0.0, 0.0],
                [[1e-4, 0.0, 0.0], [0.0, 1e-4, 0.0], [0.0, 0.0, 1e-4]],
            )
        })
        .collect();
    let chain = robodyn::Robot::from_dh("chain", &links, robodyn::DhConvention::Standard).unwrap();
    let (mut ws, bytes) = bytes_in(|| Workspace::new(&chain));
    assert!(
        bytes < 4096 * n,
        "Workspace::new took {bytes} bytes for {n} joints"
    );
    let q = vec![0.01; n];
    // The gravity torques and inverse dynamics need no n×n buffer at all.
    let (_, bytes) = bytes_in(|| {
        rnea::gravity_torques(&chain, &mut ws, &q)
            .map(|_| ())
            .unwrap()
    });
    assert_eq!(bytes, 0);
    // The first CRBA gives H its n×n shape; the next allocates nothing.
    let (_, first) = bytes_in(|| crba(&chain, &mut ws, &q).map(|_| ()).unwrap());
    assert!(first >= 8 * n * n, "{first}");
    assert_eq!(
        allocations_in(|| crba(&chain, &mut ws, &q).map(|_| ()).unwrap()),
        0
    );
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The allocations this thread makes in `f`.
fn allocations_in(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

#[test]
fn kernels_do_not_allocate() {
    #[allow(unused_mut)]
    let mut robots = vec![
        models::puma560(),
        models::panda(),
        models::cart_pendulum(1.0, 1.0, 1.0).unwrap(),
    ];
    #[cfg(feature = "urdf")]
    {
        let urdf = format!("{}/tests/urdf/branched.urdf", env!("CARGO_MANIFEST_DIR"));
        robots.push(robodyn::Robot::from_urdf(&urdf, Some("left_hand")).unwrap());
    }
    for robot in robots {
        let n = robot.n();
        let mut ws = Workspace::new(&robot);
        let q: Vec<f64> = (0..n).map(|i| 0.1 * i as f64 - 0.2).collect();
        let qd: Vec<f64> = (0..n).map(|i| 0.3 - 0.05 * i as f64).collect();
        let qdd = vec![0.5; n];
        let wrench = [1.0, 2.0, 3.0, 0.1, 0.2, 0.3];
        let layout = robodyn::ParameterLayout {
            motor_inertia: true,
            friction: true,
        };
        let mut y = vec![0.0; n * layout.count(n)];
        // A warm-up round (the first CRBA and Cholesky give the n×n buffers their size, the
        // derivatives' scratch is sized on first use), then count.
        let mut kernels = || {
            rnea::rnea(&robot, &mut ws, &q, &qd, &qdd, None).unwrap();
            rnea::rnea(&robot, &mut ws, &q, &qd, &qdd, Some(&wrench)).unwrap();
            rnea::gravity_torques(&robot, &mut ws, &q).unwrap();
            rnea::bias_torques(&robot, &mut ws, &q, &qd).unwrap();
            crba(&robot, &mut ws, &q).unwrap();
            aba(&robot, &mut ws, &q, &qd, &qdd).unwrap();
            forward_dynamics_cholesky(&robot, &mut ws, &q, &qd, &qdd).unwrap();
            forward_kinematics::joint_poses(&robot, &mut ws, &q).unwrap();
            forward_kinematics::link_poses(&robot, &mut ws, &q).unwrap();
            forward_kinematics::frame_pose(&robot, &mut ws, &q, None).unwrap();
            jacobian::jacobian(&robot, &mut ws, &q, None, JacobianFrame::Base).unwrap();
            jacobian::jacobian(&robot, &mut ws, &q, Some(0), JacobianFrame::Tool).unwrap();
            robodyn::algorithms::regressor::regressor_into(
                &robot, &mut ws, &q, &qd, &qdd, layout, &mut y,
            )
            .unwrap();
            let w = Some(&wrench);
            rnea_derivatives::rnea_derivatives(&robot, &mut ws, &q, &qd, &qdd, w, true).unwrap();
            minverse::mass_matrix_inverse(&robot, &mut ws, &q).unwrap();
            aba_derivatives::aba_derivatives(&robot, &mut ws, &q, &qd, &qdd, false).unwrap();
            linearize::linearize(&robot, &mut ws, &q, &qd, &qdd, true).unwrap();
            let euler = linearize::StepMethod::SemiImplicitEuler;
            linearize::step_derivatives(&robot, &mut ws, &q, &qd, &qdd, 1e-3, euler, false)
                .unwrap();
            let rk4 = linearize::StepMethod::Rk4;
            linearize::step_derivatives(&robot, &mut ws, &q, &qd, &qdd, 1e-3, rk4, true).unwrap();
        };
        kernels();
        let count = allocations_in(kernels);
        assert_eq!(
            count,
            0,
            "{}: {count} heap allocations in the kernels",
            robot.name()
        );
        // The counter does see allocations.
        assert!(allocations_in(|| drop(robot.mass_matrix(&q).unwrap())) > 0);
    }
}

#[test]
fn inverse_kinematics_and_operational_space_control_do_not_allocate() {
    use robodyn::algorithms::inverse_kinematics::{inverse_kinematics, IkOptions, IkWorkspace};
    use robodyn::control::{Controller, OperationalSpace};
    use robodyn::trajectory::CartesianTrajectory;
    use robodyn::Pose;
    for robot in [models::puma560(), models::panda()] {
        let n = robot.n();
        let q: Vec<f64> = (0..n).map(|i| 0.2 * i as f64 - 0.5).collect();
        let target =
            Pose::from_homogeneous("T", &robot.forward_kinematics(&q, None).unwrap()).unwrap();
        let mut iws = IkWorkspace::new(&robot);
        let opts = IkOptions::default();
        let mut st = None;
        let count = allocations_in(|| {
            st = Some(inverse_kinematics(&robot, &mut iws, &target, None, None, &opts).unwrap());
        });
        assert!(st.unwrap().success);
        assert_eq!(count, 0, "{}: inverse_kinematics allocated", robot.name());

        let end = Pose::translation(0.05, 0.0, -0.05) * target;
        let line = CartesianTrajectory::new(&target, &end, 1.0).unwrap();
        let robot = std::sync::Arc::new(robot);
        let osc = OperationalSpace::new(
            robot.clone(),
            line,
            &[100.0],
            &[20.0],
            None,
            &[10.0],
            &[5.0],
            None,
        )
        .unwrap();
        let mut ws = Workspace::new(&robot);
        let mut tau = vec![0.0; n];
        let qd = vec![0.1; n];
        osc.torque(&mut ws, 0.3, &q, &qd, &mut tau).unwrap(); // sizes the n×n matrices
        let count = allocations_in(|| osc.torque(&mut ws, 0.4, &q, &qd, &mut tau).unwrap());
        assert_eq!(
            count,
            0,
            "{}: OperationalSpace::torque allocated",
            robot.name()
        );
    }
}

/// A floating robot's kernels allocate nothing after a warm-up call, the Coriolis matrix,
/// H⁻¹, Ȧ_g, the regressor, the task-space dynamics and the contact solves included. (Not the ABA
/// derivatives: their two dense products go through matrixmultiply, whose packing buffers
/// are allocated per call.)
#[cfg(feature = "urdf")]
#[test]
fn floating_kernels_do_not_allocate() {
    let urdf = format!("{}/tests/urdf/branched.urdf", env!("CARGO_MANIFEST_DIR"));
    let tree = robodyn::Robot::from_urdf(&urdf, Some("left_hand")).unwrap();
    let robot = robodyn::FloatingRobot::new(tree).unwrap();
    let (nq, nv) = (robot.nq(), robot.nv());
    let mut ws = robot.workspace();
    let q = robot.random_configuration(Some(4));
    assert_eq!(q.len(), nq);
    let v: Vec<f64> = (0..nv).map(|i| 0.3 - 0.05 * i as f64).collect();
    let layout = robodyn::ParameterLayout {
        motor_inertia: true,
        friction: true,
    };
    let mut y = vec![0.0; nv * robot.parameter_count(layout)];
    let mut a = vec![0.0; nv * nv];
    let mut ag = vec![0.0; 6 * nv];
    let mut tau = vec![0.0; nv];
    let mut kernels = || {
        robot.rnea_into(&mut ws, &q, &v, &v, &mut tau).unwrap();
        robot.crba_into(&mut ws, &q, &mut a).unwrap();
        robot.coriolis_matrix_into(&mut ws, &q, &v, &mut a).unwrap();
        robot.minverse_into(&mut ws, &q, &mut a).unwrap();
        robot.centroidal_map_into(&mut ws, &q, &mut ag).unwrap();
        robot
            .centroidal_map_dot_into(&mut ws, &q, &v, &mut ag)
            .unwrap();
        robot
            .regressor_into(&mut ws, &q, &v, &v, layout, &mut y)
            .unwrap();
        robot
            .task_space_dynamics_into(&mut ws, &q, &v, None, &[true; 6], 1e-8)
            .unwrap();
    };
    kernels();
    assert_eq!(allocations_in(&mut kernels), 0);

    // Constrained dynamics and impacts, a point and a frame contact (the constrained
    // derivatives' dense products go through matrixmultiply, which allocates).
    use robodyn::contact::{ConstrainedDynamics, Contact, ContactKind};
    let tree = robot.fixed_base();
    let contacts = [
        Contact::new(
            tree.link_index("link", "left_hand").unwrap(),
            ContactKind::Point,
            robodyn::Pose::IDENTITY,
        ),
        Contact::new(
            tree.link_index("link", "right_wheel").unwrap(),
            ContactKind::Frame,
            robodyn::Pose::IDENTITY,
        ),
    ];
    let mut solver = ConstrainedDynamics::new();
    let (mut qdd, mut forces) = (vec![0.0; nv], vec![0.0; 9]);
    let mut partials = vec![0.0; 3 * nv * nv + 3 * 9 * nv];
    let mut contact = || {
        solver
            .forward_into(
                &robot,
                &mut ws,
                &q,
                &v,
                &v,
                &contacts,
                (10.0, 2.0),
                0.0,
                &mut qdd,
                &mut forces,
            )
            .unwrap();
        solver
            .impulse_into(
                &robot,
                &mut ws,
                &q,
                &v,
                &contacts,
                0.5,
                0.0,
                &mut qdd,
                &mut forces,
            )
            .unwrap();
        solver
            .derivatives_into(
                &robot,
                &mut ws,
                &q,
                &v,
                &v,
                &contacts,
                (10.0, 2.0),
                0.0,
                &mut partials,
            )
            .unwrap();
    };
    contact();
    assert_eq!(allocations_in(&mut contact), 0, "contact solves allocated");

    // Whole-body inverse kinematics, two targets, after a warm-up solve.
    use robodyn::algorithms::inverse_kinematics::IkOptions;
    use robodyn::floating::inverse_kinematics::{FloatingIkWorkspace, IkBase, IkTarget};
    let tree = robot.fixed_base();
    let hands = ["left_hand", "right_wheel"].map(|l| tree.link_index("link", l).unwrap());
    let targets = hands.map(|l| IkTarget {
        link: Some(l),
        pose: robot.frame_pose(&mut ws, &q, Some(l)).unwrap(),
        mask: Some([1.0, 1.0, 1.0, 0.0, 0.0, 0.0]),
    });
    let mut iws = FloatingIkWorkspace::new(&robot);
    let opts = IkOptions::default();
    let mut solve = || {
        let st = robot
            .inverse_kinematics_into(&mut iws, &targets, None, IkBase::Free, &opts)
            .unwrap();
        assert!(st.success, "{st:?}");
    };
    solve();
    assert_eq!(
        allocations_in(&mut solve),
        0,
        "inverse_kinematics allocated"
    );
}
