//! Property tests over the public Rust API: for random robots, states and arguments —
//! hostile ones included (huge, NaN, infinite values, wrong lengths, out-of-range indices)
//! — every call returns an `Err` or a finite result, and never panics.
//!
//! Case counts (bounded for CI; raise them with PROPTEST_CASES for a longer search):
//! robot methods with their states 1024, batches and simulations 1024 (one block),
//! builder programs 1024, URDF mutations 2048.

mod common;
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use robodyn::batch::{forward_dynamics_batch, inverse_dynamics_batch, mass_matrix_batch};
use robodyn::control::{ComputedTorque, Controller, PdGravity};
use robodyn::simulate::{Integrator, SimulationOptions, TorqueSource};
use robodyn::trajectory::Trajectory;
use robodyn::{
    ForwardDynamicsMethod, Friction, Inertia, JacobianFrame, JointKind, JointLimits, Pose, Robot,
    RobotBuilder, Workspace,
};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Arc;

fn cases(default: u32) -> ProptestConfig {
    let n = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default);
    ProptestConfig {
        cases: n,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// A number from the ordinary range or one of the hostile ones.
fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -3.0..3.0f64,
        1 => prop_oneof![
            Just(1e200), Just(-1e200), Just(1e308), Just(-1e308), Just(f64::MAX),
            Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(1e-310), Just(0.0),
        ],
    ]
}

/// A vector of about `n` numbers: usually n, sometimes one more or one fewer.
fn vector(n: usize) -> impl Strategy<Value = Vec<f64>> {
    let lens = prop_oneof![8 => Just(n), 1 => Just(n + 1), 1 => Just(n.saturating_sub(1))];
    lens.prop_flat_map(|len| proptest::collection::vec(number(), len))
}

fn finite(x: &[f64]) -> bool {
    x.iter().all(|v| v.is_finite())
}

fn apply<T>(v: &T, check: impl Fn(&T) -> bool) -> bool {
    check(v)
}

/// Runs the call and asserts "an Err or a finite result, never a panic".
macro_rules! never_panics {
    ($what:expr, $call:expr, $check:expr) => {{
        let result = catch_unwind(AssertUnwindSafe(|| $call));
        match result {
            Err(_) => panic!("{} panicked", $what),
            Ok(Ok(v)) => assert!(apply(&v, $check), "{} returned a non-finite result", $what),
            Ok(Err(_)) => {}
        }
    }};
}

fn robot_strategy() -> impl Strategy<Value = Robot> {
    (any::<u64>(), 0usize..8, any::<bool>())
        .prop_map(|(seed, n, branching)| common::random_tree(seed, n.max(1), branching))
}

fn all_methods(robot: &Robot, q: &[f64], qd: &[f64], qdd: &[f64], link: usize) {
    let m = |x: &nalgebra::DMatrix<f64>| finite(x.as_slice());
    let v = |x: &nalgebra::DVector<f64>| finite(x.as_slice());
    let s = |x: &f64| x.is_finite();
    let wrench = [
        qdd.first().copied().unwrap_or(1.0),
        0.0,
        -9.81,
        0.0,
        0.0,
        0.0,
    ];
    never_panics!(
        "inverse_dynamics",
        robot.inverse_dynamics(q, qd, qdd, None),
        v
    );
    never_panics!(
        "inverse_dynamics f_tip",
        robot.inverse_dynamics(q, qd, qdd, Some(&wrench)),
        v
    );
    never_panics!("mass_matrix", robot.mass_matrix(q), m);
    never_panics!("coriolis_matrix", robot.coriolis_matrix(q, qd), m);
    never_panics!("gravity_torques", robot.gravity_torques(q), v);
    never_panics!("bias_torques", robot.bias_torques(q, qd), v);
    for method in [ForwardDynamicsMethod::Aba, ForwardDynamicsMethod::Cholesky] {
        never_panics!(
            "forward_dynamics",
            robot.forward_dynamics(q, qd, qdd, method),
            v
        );
    }
    never_panics!("kinetic_energy", robot.kinetic_energy(q, qd), s);
    never_panics!("potential_energy", robot.potential_energy(q), s);
    never_panics!(
        "forward_kinematics",
        robot.forward_kinematics(q, None),
        |t| finite(t.as_slice())
    );
    never_panics!("link_poses", robot.link_poses(q), |ts| ts
        .iter()
        .all(|t| finite(t.as_slice())));
    for frame in [JacobianFrame::Base, JacobianFrame::Tool] {
        never_panics!("jacobian", robot.jacobian(q, frame, None), m);
    }
    never_panics!("com_jacobians", robot.com_jacobians(q), |js| js
        .iter()
        .all(|j| finite(j.as_slice())));
    never_panics!("static_torques", robot.static_torques(q, &wrench, None), v);
    never_panics!(
        "max_payload",
        robot.max_payload(q, &vec![1e3; robot.n()]),
        |x| !x.is_nan()
    );
    let mut ws = Workspace::new(robot);
    never_panics!(
        "jacobian(link)",
        robodyn::algorithms::jacobian::jacobian(robot, &mut ws, q, Some(link), JacobianFrame::Base)
            .cloned(),
        m
    );
    never_panics!(
        "frame_pose(link)",
        robodyn::algorithms::forward_kinematics::frame_pose(robot, &mut ws, q, Some(link)),
        |p| finite(p.rot.as_slice()) && finite(p.trans.as_slice())
    );
    let mut f = vec![0.0; robot.n()];
    never_panics!(
        "friction_torques_into",
        robot.friction_torques_into(qd, &mut f),
        |_| finite(&f)
    );
    for method in ["lagrangian_trace", "lagrangian_jacobian"] {
        let m2 = if method.ends_with("trace") {
            "trace"
        } else {
            "jacobian"
        };
        let method = robodyn::lagrangian::Method::parse(m2).unwrap();
        never_panics!(
            "equations_of_motion",
            robodyn::lagrangian::equations_of_motion(robot, q, qd, method),
            |(h, c, g)| finite(h.as_slice()) && finite(c.as_slice()) && finite(g.as_slice())
        );
    }
}

proptest! {
    #![proptest_config(cases(1024))]

    #[test]
    fn robot_methods_return_errors_or_finite_results(
        (robot, q, qd, qdd) in robot_strategy().prop_flat_map(|r| {
            let n = r.n();
            (Just(r), vector(n), vector(n), vector(n))
        }),
        link in 0usize..40,
    ) {
        all_methods(&robot, &q, &qd, &qdd, link);
    }

    #[test]
    fn batches_return_errors_or_finite_results(
        robot in robot_strategy(),
        rows in 0usize..11,
        values in proptest::collection::vec(number(), 0..300),
        extra in 0usize..2,
    ) {
        let n = robot.n();
        let len = rows * n + extra;
        let take = |off: usize| -> Vec<f64> { (0..len).map(|i| values.get((i + off) % values.len().max(1)).copied().unwrap_or(0.1)).collect() };
        let (q, qd, x) = (take(0), take(7), take(13));
        let mut out = vec![0.0; rows * n];
        never_panics!("inverse_dynamics_batch", inverse_dynamics_batch(&robot, &q, &qd, &x, &mut out), |_| true);
        if inverse_dynamics_batch(&robot, &q, &qd, &x, &mut out).is_ok() { prop_assert!(finite(&out)); }
        let mut h = vec![0.0; rows * n * n];
        if mass_matrix_batch(&robot, &q, &mut h).is_ok() { prop_assert!(finite(&h)); }
        if forward_dynamics_batch(&robot, &q, &qd, &x, &mut out).is_ok() { prop_assert!(finite(&out)); }
    }

    #[test]
    fn simulation_control_and_trajectories_return_errors_or_finite_results(
        robot in robot_strategy(),
        a in vector(8), b in vector(8),
        t in number(), dt in prop_oneof![Just(1e-2), Just(0.05), number()],
        kp in number(), every in 0usize..4,
        method in prop_oneof![Just("euler"), Just("rk4"), Just("dopri5")],
        friction in any::<bool>(), vs in prop_oneof![Just(0.0), Just(0.01), number()],
    ) {
        let n = robot.n();
        let q0: Vec<f64> = a.iter().copied().take(n).collect();
        let qd0: Vec<f64> = b.iter().copied().take(n).collect();
        let model = Arc::new(robot.clone());
        if let Ok(traj) = catch_unwind(|| Trajectory::quintic(&q0, &qd0, t.abs())).expect("quintic panicked") {
            let (mut x, mut y, mut z) = (vec![0.0; n], vec![0.0; n], vec![0.0; n.saturating_sub(every % 2)]);
            never_panics!("sample_into", traj.sample_into(t, &mut x, &mut y, &mut z), |_| finite(&x) && finite(&y) && finite(&z));
            if let Ok(ctm) = ComputedTorque::new(model.clone(), traj, &[kp], &[kp.abs()]) {
                let mut ws = Workspace::new(&robot);
                let mut tau = vec![0.0; n];
                never_panics!("ComputedTorque::torque", ctm.torque(&mut ws, t, &q0, &qd0, &mut tau), |_| finite(&tau));
                let options = SimulationOptions { friction, friction_velocity: vs, store_every: every, max_memory: Some(1 << 24), ..SimulationOptions::new(dt, Integrator::parse(method, 1e-6, 1e-8).unwrap()) };
                never_panics!("simulate", robot.simulate(&q0, &qd0, t.abs().min(0.2), TorqueSource::Controller(&ctm), options), |s| finite(s.q()) && finite(s.qd()) && finite(s.tau()) && finite(s.qdd()));
            }
        }
        if let Ok(pd) = PdGravity::new(model, &q0, &[kp], &[1.0]) {
            let mut ws = Workspace::new(&robot);
            let mut tau = vec![0.0; n];
            never_panics!("PdGravity::torque", pd.torque(&mut ws, 0.0, &qd0, &q0, &mut tau), |_| finite(&tau));
        }
    }
}

/// One step of a builder program, with indices that may not exist and values that may be bad.
#[derive(Debug, Clone)]
enum Op {
    Joint {
        parent: Option<usize>,
        prismatic: bool,
        axis: [f64; 3],
        xyz: [f64; 3],
        mass: f64,
        spin: f64,
    },
    Link {
        joint: Option<usize>,
        xyz: [f64; 3],
        mass: f64,
    },
    Tool {
        link: usize,
        xyz: [f64; 3],
    },
    Limits {
        joint: usize,
        lower: f64,
        upper: f64,
        effort: f64,
    },
    Friction {
        joint: usize,
        viscous: f64,
        coulomb: f64,
    },
    Motor {
        joint: usize,
        jm: f64,
        g: f64,
    },
    Gravity([f64; 3]),
}

fn triple() -> impl Strategy<Value = [f64; 3]> {
    [number(), number(), number()]
}

fn op() -> impl Strategy<Value = Op> {
    let idx = 0usize..10;
    prop_oneof![
        4 => (proptest::option::of(idx.clone()), any::<bool>(), triple(), triple(), number(), number())
            .prop_map(|(parent, prismatic, axis, xyz, mass, spin)| Op::Joint { parent, prismatic, axis, xyz, mass, spin }),
        2 => (proptest::option::of(idx.clone()), triple(), number()).prop_map(|(joint, xyz, mass)| Op::Link { joint, xyz, mass }),
        1 => (idx.clone(), triple()).prop_map(|(link, xyz)| Op::Tool { link, xyz }),
        1 => (idx.clone(), number(), number(), number()).prop_map(|(joint, lower, upper, effort)| Op::Limits { joint, lower, upper, effort }),
        1 => (idx.clone(), number(), number()).prop_map(|(joint, viscous, coulomb)| Op::Friction { joint, viscous, coulomb }),
        1 => (idx.clone(), number(), number()).prop_map(|(joint, jm, g)| Op::Motor { joint, jm, g }),
        1 => triple().prop_map(Op::Gravity),
    ]
}

fn run_program(ops: &[Op]) -> robodyn::Result<Robot> {
    let mut b = RobotBuilder::new("fuzz");
    let mut joints = 0;
    for (k, o) in ops.iter().enumerate() {
        // Errors are fine (and expected for bad values); the builder must stay usable.
        let _ = match o {
            Op::Joint {
                parent,
                prismatic,
                axis,
                xyz,
                mass,
                spin,
            } => {
                let kind = if *prismatic {
                    JointKind::Prismatic
                } else {
                    JointKind::Revolute
                };
                let rot = nalgebra::Rotation3::from_euler_angles(*spin, 0.3, -0.2).into_inner();
                let pose = Pose::new(rot, Vector3::from(*xyz));
                let inertia = Inertia {
                    mass: *mass,
                    h: Vector3::from(*xyz) * mass.abs().min(1.0),
                    io: Matrix3::identity() * mass.abs(),
                };
                b.add_joint(&format!("j{k}"), *parent, kind, *axis, pose, inertia)
                    .map(|_| joints += 1)
            }
            Op::Link { joint, xyz, mass } => {
                let inertia = Inertia::from_com(*mass, Vector3::from(*xyz), Matrix3::identity());
                b.add_link(
                    &format!("l{k}"),
                    *joint,
                    Pose::translation(xyz[0], xyz[1], xyz[2]),
                    inertia,
                )
                .map(|_| ())
            }
            Op::Tool { link, xyz } => b.set_tool(*link, Pose::translation(xyz[0], xyz[1], xyz[2])),
            Op::Limits {
                joint,
                lower,
                upper,
                effort,
            } => b.set_limits(
                *joint,
                JointLimits {
                    lower: *lower,
                    upper: *upper,
                    effort: *effort,
                    ..JointLimits::default()
                },
            ),
            Op::Friction {
                joint,
                viscous,
                coulomb,
            } => b.set_friction(
                *joint,
                Friction {
                    viscous: *viscous,
                    coulomb_positive: *coulomb,
                    coulomb_negative: -coulomb,
                },
            ),
            Op::Motor { joint, jm, g } => b.set_motor(*joint, *jm, *g),
            Op::Gravity(g) => b.set_gravity(*g),
        };
    }
    let _ = joints;
    b.build()
}

proptest! {
    #![proptest_config(cases(1024))]

    #[test]
    fn any_builder_program_gives_an_error_or_a_sound_robot(
        ops in proptest::collection::vec(op(), 0..14),
        q in vector(10), link in 0usize..12,
    ) {
        let built = catch_unwind(AssertUnwindSafe(|| run_program(&ops)));
        let Ok(built) = built else { panic!("the builder panicked on {ops:?}") };
        if let Ok(robot) = built {
            let n = robot.n();
            let q: Vec<f64> = q.iter().copied().cycle().take(n).collect();
            all_methods(&robot, &q, &q, &q, link);
        }
    }
}

#[cfg(feature = "urdf")]
proptest! {
    #![proptest_config(cases(2048))]

    /// The URDF loader under mutation: byte edits over a branched robot's file (from the
    /// alphabet of URDF numbers and markup), cuts and splices; whatever loads computes.
    #[test]
    fn mutated_urdf_loads_or_fails_cleanly(
        edits in proptest::collection::vec((any::<prop::sample::Index>(), 0u8..4, any::<prop::sample::Index>()), 1..8),
        tip in proptest::option::of(prop_oneof![Just("left_hand"), Just("right_hand"), Just("nope")]),
    ) {
        let text = std::fs::read_to_string(format!("{}/tests/urdf/branched.urdf", env!("CARGO_MANIFEST_DIR"))).unwrap();
        const ALPHABET: &[u8] = b"<>/\"= -.0123456789eE+naifNAIFxyzlimtjo";
        let mut m = text.into_bytes();
        for (at, kind, what) in &edits {
            if m.is_empty() { break; }
            let i = at.index(m.len());
            let c = ALPHABET[what.index(ALPHABET.len())];
            match kind {
                0 => m[i] = c,
                1 => { m.remove(i); }
                2 => m.insert(i, c),
                _ => { let j = what.index(m.len()); let (a, b) = (i.min(j), i.max(j)); let piece: Vec<u8> = m[a..b].to_vec(); m.splice(b..b, piece); }
            }
        }
        let xml = String::from_utf8_lossy(&m).into_owned();
        let loaded = catch_unwind(|| Robot::from_urdf_string(&xml, tip));
        let Ok(loaded) = loaded else { panic!("the URDF loader panicked") };
        if let Ok(robot) = loaded {
            let q = vec![0.3; robot.n()];
            all_methods(&robot, &q, &q, &q, 3);
        }
    }
}
