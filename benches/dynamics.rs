//! Criterion benchmarks of the core algorithms, one call, one thread.
//!
//! IDs are `<algorithm>/<robot>`: algorithms rnea, crba, aba, forward_kinematics (every
//! joint frame's pose, as Pinocchio's forwardKinematics), link_poses (every link frame,
//! fixed ones included), jacobian (the tool Jacobian), jacobian_dot (its time derivative), tool_acceleration, inverse_kinematics (one solve), gravity; robots ur5, panda and talos_left_arm
//! from example-robot-data's URDFs (directory in `ROBODYN_URDF_DIR`, as `benches/compare.py`
//! sets it), the built-in DH models, and serial chains of 6 to 48 joints (`chain_N`).
//! `<algorithm>_batch/<robot>` (rnea, crba, aba, gravity, jacobian) time 60 states on one thread through
//! `robodyn::batch`. `regressor/<robot>` and `regressor_batch/<robot>` time
//! the joint-torque regressor. Inputs are seeded random states, prepared outside the timed closures.
//! The floating-base robots solo12, anymal_c and talos (talos_reduced on a free joint) have
//! rnea, crba, aba, gravity, center_of_mass, com_jacobian and centroidal_map, one call and
//! batched, centroidal_map_dot (Ȧ_g), regressor, rnea_derivatives, aba_derivatives and minverse (one call), and `constrained_dynamics`, `impulse_dynamics` (one call) and
//! `constrained_dynamics_batch` on solo12's four feet (points) and talos's soles (frames).
//! `machine/fma_peak` measures one core's AVX2 + FMA peak (throughput in floating-point
//! operations per second), the yardstick for the kernels' flop counts.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use robodyn::algorithms::{
    aba::aba,
    crba::crba,
    forward_kinematics::{joint_poses, link_poses},
    jacobian::jacobian,
    jacobian_dot::jacobian_dot,
    rnea,
};
use robodyn::{
    batch, models, Inertia, JacobianFrame, JointKind, Pose, Robot, RobotBuilder, Workspace,
};
use std::hint::black_box;

/// example-robot-data URDFs: name, path, and the tool link for trees.
const URDFS: [(&str, &str, Option<&str>); 3] = [
    ("ur5", "ur_description/urdf/ur5_robot.urdf", None),
    (
        "panda",
        "panda_description/urdf/panda.urdf",
        Some("panda_hand_tcp"),
    ),
    (
        "talos_left_arm",
        "talos_data/robots/talos_left_arm.urdf",
        None,
    ),
];

fn chain(n: usize) -> Robot {
    let mut r = StdRng::seed_from_u64(n as u64);
    let mut b = RobotBuilder::new(&format!("chain_{n}"));
    let mut parent = None;
    for i in 0..n {
        let axis = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]][i % 3];
        let placement = Pose::rot_x(r.random_range(-1.0..1.0)) * Pose::translation(0.0, 0.1, 0.2);
        let inertia = Inertia::from_com(
            1.0,
            nalgebra::Vector3::new(0.0, 0.05, 0.1),
            nalgebra::Matrix3::identity() * 0.01,
        );
        parent = Some(
            b.add_joint(
                &format!("j{i}"),
                parent,
                JointKind::Revolute,
                axis,
                placement,
                inertia,
            )
            .unwrap(),
        );
    }
    b.add_link(
        "tool",
        parent,
        Pose::translation(0.0, 0.0, 0.1),
        Inertia::ZERO,
    )
    .unwrap();
    b.build().unwrap()
}

fn robots() -> Vec<(String, Robot)> {
    let mut out = Vec::new();
    match std::env::var("ROBODYN_URDF_DIR") {
        Ok(dir) => {
            for (name, path, tip) in URDFS {
                match Robot::from_urdf(&format!("{dir}/{path}"), tip) {
                    Ok(r) => out.push((name.to_string(), r)),
                    Err(e) => eprintln!("skipping {name}: {e}"),
                }
            }
        }
        Err(_) => eprintln!(
            "ROBODYN_URDF_DIR is not set: benchmarking the built-in models and chains only"
        ),
    }
    out.push(("puma560".into(), models::puma560()));
    out.push(("panda_dh".into(), models::panda()));
    for n in [6, 12, 24, 48] {
        out.push((format!("chain_{n}"), chain(n)));
    }
    out
}

struct States {
    q: Vec<Vec<f64>>,
    qd: Vec<Vec<f64>>,
    qdd: Vec<Vec<f64>>,
}

fn states(n: usize) -> States {
    let mut r = StdRng::seed_from_u64(42);
    let mut draw = |s: f64| {
        (0..64)
            .map(|_| (0..n).map(|_| r.random_range(-s..s)).collect())
            .collect::<Vec<Vec<f64>>>()
    };
    States {
        q: draw(3.0),
        qd: draw(2.0),
        qdd: draw(2.0),
    }
}

fn benches(c: &mut Criterion) {
    for (name, robot) in robots() {
        let s = states(robot.n());
        let mut ws = Workspace::new(&robot);
        let mut k = 0usize;
        let mut next = || {
            k = (k + 1) % 64;
            k
        };
        c.bench_function(&format!("rnea/{name}"), |b| {
            b.iter(|| {
                let i = next();
                black_box(
                    rnea::rnea(&robot, &mut ws, &s.q[i], &s.qd[i], &s.qdd[i], None).unwrap()[0],
                )
            })
        });
        c.bench_function(&format!("crba/{name}"), |b| {
            b.iter(|| black_box(crba(&robot, &mut ws, &s.q[next()]).unwrap()[(0, 0)]))
        });
        c.bench_function(&format!("aba/{name}"), |b| {
            b.iter(|| {
                let i = next();
                black_box(aba(&robot, &mut ws, &s.q[i], &s.qd[i], &s.qdd[i]).unwrap()[0])
            })
        });
        c.bench_function(&format!("forward_kinematics/{name}"), |b| {
            b.iter(|| {
                black_box(
                    joint_poses(&robot, &mut ws, &s.q[next()]).unwrap()[0]
                        .trans
                        .x,
                )
            })
        });
        c.bench_function(&format!("link_poses/{name}"), |b| {
            b.iter(|| {
                black_box(
                    link_poses(&robot, &mut ws, &s.q[next()]).unwrap()[0]
                        .trans
                        .x,
                )
            })
        });
        c.bench_function(&format!("jacobian/{name}"), |b| {
            b.iter(|| {
                black_box(
                    jacobian(&robot, &mut ws, &s.q[next()], None, JacobianFrame::Base).unwrap()
                        [(0, 0)],
                )
            })
        });
        c.bench_function(&format!("jacobian_dot/{name}"), |b| {
            b.iter(|| {
                let i = next();
                black_box(
                    jacobian_dot(
                        &robot,
                        &mut ws,
                        &s.q[i],
                        &s.qd[i],
                        None,
                        JacobianFrame::Base,
                    )
                    .unwrap()[(0, 0)],
                )
            })
        });
        c.bench_function(&format!("gravity/{name}"), |b| {
            b.iter(|| black_box(rnea::gravity_torques(&robot, &mut ws, &s.q[next()]).unwrap()[0]))
        });
        centroidal_benches(c, &name, &robot, &s);
        batch_benches(c, &name, &robot, &s);
        regressor_benches(c, &name, &robot, &s);
        derivative_benches(c, &name, &robot, &s);
        task_space_benches(c, &name, &robot, &s);
    }
}

/// `center_of_mass/<robot>`, `com_jacobian/<robot>`, `centroidal_map/<robot>` (A_g, as
/// Pinocchio's `ccrba`) and `centroidal_map_dot/<robot>` (Ȧ_g, as `dccrba`).
fn centroidal_benches(c: &mut Criterion, name: &str, robot: &Robot, s: &States) {
    use robodyn::algorithms::centroidal;
    let mut ws = Workspace::new(robot);
    let mut k = 0usize;
    let mut next = || {
        k = (k + 1) % 64;
        k
    };
    c.bench_function(&format!("center_of_mass/{name}"), |b| {
        b.iter(|| {
            black_box(
                centroidal::center_of_mass(robot, &mut ws, &s.q[next()])
                    .unwrap()
                    .x,
            )
        })
    });
    c.bench_function(&format!("com_jacobian/{name}"), |b| {
        b.iter(|| {
            black_box(centroidal::com_jacobian(robot, &mut ws, &s.q[next()]).unwrap()[(0, 0)])
        })
    });
    c.bench_function(&format!("centroidal_map/{name}"), |b| {
        b.iter(|| {
            let a = centroidal::centroidal_momentum_matrix(robot, &mut ws, &s.q[next()]).unwrap();
            black_box(a[(0, 0)])
        })
    });
    c.bench_function(&format!("centroidal_map_dot/{name}"), |b| {
        b.iter(|| {
            let i = next();
            let a = centroidal::centroidal_momentum_matrix_dot(robot, &mut ws, &s.q[i], &s.qd[i]);
            black_box(a.unwrap()[(0, 0)])
        })
    });
}

/// `tool_acceleration/<robot>`: [a; α] of the tool point by one recursive pass;
/// `inverse_kinematics/<robot>`: one solve (default options, q0 = None) of a tool pose of
/// a random joint vector within the limits, 64 such targets in turn.
fn task_space_benches(c: &mut Criterion, name: &str, robot: &Robot, s: &States) {
    use robodyn::algorithms::inverse_kinematics::{inverse_kinematics, IkOptions, IkWorkspace};
    use robodyn::algorithms::tool_acceleration::tool_acceleration;
    let mut ws = Workspace::new(robot);
    let mut k = 0usize;
    let mut next = || {
        k = (k + 1) % 64;
        k
    };
    c.bench_function(&format!("tool_acceleration/{name}"), |b| {
        b.iter(|| {
            let i = next();
            black_box(
                tool_acceleration(robot, &mut ws, &s.q[i], &s.qd[i], &s.qdd[i], None).unwrap()[0],
            )
        })
    });
    let mut r = StdRng::seed_from_u64(7);
    let [lo, hi] = robot.qlim();
    let targets: Vec<Pose> = (0..64)
        .map(|_| {
            let q: Vec<f64> = (0..robot.n())
                .map(|i| {
                    let (a, b) = (lo[i].max(-3.0), hi[i].min(3.0));
                    r.random_range(a..b)
                })
                .collect();
            Pose::from_homogeneous("T", &robot.forward_kinematics(&q, None).unwrap()).unwrap()
        })
        .collect();
    let mut iws = IkWorkspace::new(robot);
    let opts = IkOptions::default();
    c.bench_function(&format!("inverse_kinematics/{name}"), |b| {
        b.iter(|| {
            let t = &targets[next()];
            black_box(
                inverse_kinematics(robot, &mut iws, t, None, None, &opts)
                    .unwrap()
                    .residual,
            )
        })
    });
}

/// `regressor/<robot>`: the joint-torque regressor Y(q, q̇, q̈) (n × 10n) of one
/// state; `regressor_batch/<robot>`: 60 states on one thread, time per state.
fn regressor_benches(c: &mut Criterion, name: &str, robot: &Robot, s: &States) {
    use robodyn::algorithms::regressor::{regressor_batch, regressor_into};
    use robodyn::ParameterLayout;
    const BATCH: usize = 60;
    let n = robot.n();
    let layout = ParameterLayout::STANDARD;
    let p = layout.count(n);
    let mut ws = Workspace::new(robot);
    let mut y = vec![0.0; n * p];
    let mut k = 0usize;
    c.bench_function(&format!("regressor/{name}"), |b| {
        b.iter(|| {
            k = (k + 1) % 64;
            regressor_into(robot, &mut ws, &s.q[k], &s.qd[k], &s.qdd[k], layout, &mut y).unwrap();
            black_box(y[n * p - 1])
        })
    });
    let flat =
        |x: &Vec<Vec<f64>>| -> Vec<f64> { (0..BATCH).flat_map(|k| x[k % 64].clone()).collect() };
    let (q, qd, qdd) = (flat(&s.q), flat(&s.qd), flat(&s.qdd));
    let mut out = vec![0.0; BATCH * n * p];
    let mut g = c.benchmark_group("regressor_batch");
    g.throughput(Throughput::Elements(BATCH as u64));
    g.bench_function(name, |b| {
        b.iter(|| regressor_batch(robot, &q, &qd, &qdd, layout, &mut out).unwrap())
    });
    g.finish();
}

/// Batches of `BATCH` states on one thread (robodyn::batch: four states per kernel call),
/// IDs `<algorithm>_batch/<robot>`; criterion's throughput is states per second.
fn batch_benches(c: &mut Criterion, name: &str, robot: &Robot, s: &States) {
    // Below the size at which robodyn::batch splits work across threads.
    const BATCH: usize = 60;
    let n = robot.n();
    let flat =
        |x: &Vec<Vec<f64>>| -> Vec<f64> { (0..BATCH).flat_map(|k| x[k % 64].clone()).collect() };
    let (q, qd, qdd) = (flat(&s.q), flat(&s.qd), flat(&s.qdd));
    let mut tau = vec![0.0; BATCH * n];
    let mut h = vec![0.0; BATCH * n * n];
    batch::inverse_dynamics_batch(robot, &q, &qd, &qdd, &mut tau).unwrap();
    let mut out = vec![0.0; BATCH * n];
    {
        let mut bench = |algorithm: &str, f: &mut dyn FnMut()| {
            let mut g = c.benchmark_group(format!("{algorithm}_batch"));
            g.throughput(Throughput::Elements(BATCH as u64));
            g.bench_function(name, |b| b.iter(&mut *f));
            g.finish();
        };
        bench("rnea", &mut || {
            batch::inverse_dynamics_batch(robot, &q, &qd, &qdd, &mut out).unwrap()
        });
        bench("crba", &mut || {
            batch::mass_matrix_batch(robot, &q, &mut h).unwrap()
        });
        bench("aba", &mut || {
            batch::forward_dynamics_batch(robot, &q, &qd, &tau, &mut out).unwrap()
        });
        bench("gravity", &mut || {
            batch::gravity_torques_batch(robot, &q, &mut out).unwrap()
        });
        let mut jac = vec![0.0; BATCH * 6 * n];
        if robot.target_link(None).is_ok() {
            bench("jacobian", &mut || {
                batch::jacobian_batch(robot, &q, None, JacobianFrame::Base, &mut jac).unwrap()
            });
        }
    }
}

/// The derivatives of the dynamics and H⁻¹: one state (`rnea_derivatives/<robot>`,
/// `aba_derivatives/<robot>`, `minverse/<robot>`) and batches of 60 on one thread
/// (`<algorithm>_batch/<robot>`, throughput in states per second).
fn derivative_benches(c: &mut Criterion, name: &str, robot: &Robot, s: &States) {
    use robodyn::algorithms::{aba_derivatives, minverse, rnea_derivatives};
    let mut ws = Workspace::new(robot);
    let mut k = 0usize;
    let mut next = || {
        k = (k + 1) % 64;
        k
    };
    c.bench_function(&format!("rnea_derivatives/{name}"), |b| {
        b.iter(|| {
            let i = next();
            let (dq, _) = rnea_derivatives::rnea_derivatives(
                robot, &mut ws, &s.q[i], &s.qd[i], &s.qdd[i], None, false,
            )
            .unwrap();
            black_box(dq[(0, 0)])
        })
    });
    c.bench_function(&format!("aba_derivatives/{name}"), |b| {
        b.iter(|| {
            let i = next();
            let (dq, _, _) = aba_derivatives::aba_derivatives(
                robot, &mut ws, &s.q[i], &s.qd[i], &s.qdd[i], false,
            )
            .unwrap();
            black_box(dq[(0, 0)])
        })
    });
    c.bench_function(&format!("minverse/{name}"), |b| {
        b.iter(|| {
            black_box(minverse::mass_matrix_inverse(robot, &mut ws, &s.q[next()]).unwrap()[(0, 0)])
        })
    });
    const BATCH: usize = 60;
    let n = robot.n();
    let flat =
        |x: &Vec<Vec<f64>>| -> Vec<f64> { (0..BATCH).flat_map(|k| x[k % 64].clone()).collect() };
    let (q, qd, qdd) = (flat(&s.q), flat(&s.qd), flat(&s.qdd));
    let mut two = vec![0.0; BATCH * 2 * n * n];
    let mut three = vec![0.0; BATCH * 3 * n * n];
    let mut one = vec![0.0; BATCH * n * n];
    let mut bench = |algorithm: &str, f: &mut dyn FnMut()| {
        let mut g = c.benchmark_group(format!("{algorithm}_batch"));
        g.throughput(Throughput::Elements(BATCH as u64));
        g.bench_function(name, |b| b.iter(&mut *f));
        g.finish();
    };
    bench("rnea_derivatives", &mut || {
        batch::inverse_dynamics_derivatives_batch(robot, &q, &qd, &qdd, None, false, &mut two)
            .unwrap()
    });
    bench("aba_derivatives", &mut || {
        batch::forward_dynamics_derivatives_batch(robot, &q, &qd, &qdd, false, &mut three).unwrap()
    });
    bench("minverse", &mut || {
        batch::mass_matrix_inverse_batch(robot, &q, &mut one).unwrap()
    });
}

/// Floating-base robots of example-robot-data (the root link on a free joint): solo12,
/// anymal_c and talos (talos_reduced). One call (`<algorithm>/<robot>`) and batches of 60
/// on one thread (`<algorithm>_batch/<robot>`) of rnea, crba, aba, gravity, center_of_mass,
/// com_jacobian and centroidal_map; random base poses and joint states.
fn floating_benches(c: &mut Criterion) {
    use robodyn::FloatingRobot;
    let Ok(dir) = std::env::var("ROBODYN_URDF_DIR") else {
        return;
    };
    const FLOATING: [(&str, &str); 3] = [
        ("solo12", "solo_description/robots/solo12.urdf"),
        ("anymal_c", "anymal_c_simple_description/urdf/anymal.urdf"),
        ("talos", "talos_data/robots/talos_reduced.urdf"),
    ];
    const BATCH: usize = 60;
    for (name, path) in FLOATING {
        let robot = match FloatingRobot::from_urdf(format!("{dir}/{path}")) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("skipping {name}: {e}");
                continue;
            }
        };
        let (nq, nv) = (robot.nq(), robot.nv());
        let mut r = StdRng::seed_from_u64(7);
        let q: Vec<f64> = (0..BATCH)
            .flat_map(|k| robot.random_configuration(Some(k as u64)))
            .collect();
        let mut draw =
            || -> Vec<f64> { (0..BATCH * nv).map(|_| r.random_range(-2.0..2.0)).collect() };
        let (v, a) = (draw(), draw());
        let mut tau = vec![0.0; BATCH * nv];
        robot.inverse_dynamics_batch(&q, &v, &a, &mut tau).unwrap();
        let mut ws = robot.workspace();
        let mut out = vec![0.0; 6 * nv.max(6) * nv];
        let mut k = 0usize;
        let mut next = || {
            k = (k + 1) % BATCH;
            k
        };
        let row = |x: &[f64], w: usize, k: usize| x[k * w..(k + 1) * w].to_vec();
        let (qs, vs, as_, ts): (Vec<_>, Vec<_>, Vec<_>, Vec<_>) = (
            (0..BATCH).map(|k| row(&q, nq, k)).collect(),
            (0..BATCH).map(|k| row(&v, nv, k)).collect(),
            (0..BATCH).map(|k| row(&a, nv, k)).collect(),
            (0..BATCH).map(|k| row(&tau, nv, k)).collect(),
        );
        c.bench_function(&format!("rnea/{name}"), |b| {
            b.iter(|| {
                let i = next();
                robot
                    .rnea_into(&mut ws, &qs[i], &vs[i], &as_[i], &mut out[..nv])
                    .unwrap();
                black_box(out[0])
            })
        });
        c.bench_function(&format!("crba/{name}"), |b| {
            b.iter(|| {
                robot
                    .crba_into(&mut ws, &qs[next()], &mut out[..nv * nv])
                    .unwrap();
                black_box(out[0])
            })
        });
        c.bench_function(&format!("aba/{name}"), |b| {
            b.iter(|| {
                let i = next();
                robot
                    .aba_into(&mut ws, &qs[i], &vs[i], &ts[i], &mut out[..nv])
                    .unwrap();
                black_box(out[0])
            })
        });
        c.bench_function(&format!("gravity/{name}"), |b| {
            b.iter(|| {
                robot
                    .gravity_into(&mut ws, &qs[next()], &mut out[..nv])
                    .unwrap();
                black_box(out[0])
            })
        });
        c.bench_function(&format!("center_of_mass/{name}"), |b| {
            b.iter(|| black_box(robot.center_of_mass(&mut ws, &qs[next()]).unwrap()))
        });
        c.bench_function(&format!("com_jacobian/{name}"), |b| {
            b.iter(|| {
                robot
                    .com_jacobian_into(&mut ws, &qs[next()], &mut out[..3 * nv])
                    .unwrap();
                black_box(out[0])
            })
        });
        c.bench_function(&format!("centroidal_map/{name}"), |b| {
            b.iter(|| {
                black_box(
                    robot
                        .centroidal_map_into(&mut ws, &qs[next()], &mut out[..6 * nv])
                        .unwrap(),
                )
            })
        });
        let layout = robodyn::ParameterLayout::STANDARD;
        let mut y = vec![0.0; nv * robot.parameter_count(layout)];
        c.bench_function(&format!("regressor/{name}"), |b| {
            b.iter(|| {
                let i = next();
                robot
                    .regressor_into(&mut ws, &qs[i], &vs[i], &vs[i], layout, &mut y)
                    .unwrap();
                black_box(y[0])
            })
        });
        c.bench_function(&format!("centroidal_map_dot/{name}"), |b| {
            b.iter(|| {
                let i = next();
                robot
                    .centroidal_map_dot_into(&mut ws, &qs[i], &vs[i], &mut out[..6 * nv])
                    .unwrap();
                black_box(out[0])
            })
        });
        let mut mats = vec![0.0; 3 * nv * nv];
        c.bench_function(&format!("rnea_derivatives/{name}"), |b| {
            b.iter(|| {
                let i = next();
                let (dq, rest) = mats.split_at_mut(nv * nv);
                robot
                    .rnea_derivatives_into(
                        &mut ws,
                        &qs[i],
                        &vs[i],
                        &as_[i],
                        dq,
                        &mut rest[..nv * nv],
                    )
                    .unwrap();
                black_box(dq[0])
            })
        });
        c.bench_function(&format!("aba_derivatives/{name}"), |b| {
            b.iter(|| {
                let i = next();
                let (dq, rest) = mats.split_at_mut(nv * nv);
                let (dv, minv) = rest.split_at_mut(nv * nv);
                robot
                    .aba_derivatives_into(&mut ws, &qs[i], &vs[i], &ts[i], dq, dv, minv)
                    .unwrap();
                black_box(dq[0])
            })
        });
        c.bench_function(&format!("minverse/{name}"), |b| {
            b.iter(|| {
                let i = next();
                robot
                    .minverse_into(&mut ws, &qs[i], &mut mats[..nv * nv])
                    .unwrap();
                black_box(mats[0])
            })
        });
        let mut big = vec![0.0; BATCH * 3 * nv * nv];
        let mut bench = |algorithm: &str, f: &mut dyn FnMut()| {
            let mut g = c.benchmark_group(format!("{algorithm}_batch"));
            g.throughput(Throughput::Elements(BATCH as u64));
            g.bench_function(name, |b| b.iter(&mut *f));
            g.finish();
        };
        bench("rnea", &mut || {
            robot
                .inverse_dynamics_batch(&q, &v, &a, &mut big[..BATCH * nv])
                .unwrap()
        });
        bench("crba", &mut || {
            robot
                .mass_matrix_batch(&q, &mut big[..BATCH * nv * nv])
                .unwrap()
        });
        bench("aba", &mut || {
            robot
                .forward_dynamics_batch(&q, &v, &tau, &mut big[..BATCH * nv])
                .unwrap()
        });
        bench("gravity", &mut || {
            robot.gravity_batch(&q, &mut big[..BATCH * nv]).unwrap()
        });
        bench("rnea_derivatives", &mut || {
            robot
                .inverse_dynamics_derivatives_batch(&q, &v, &a, &mut big[..BATCH * 2 * nv * nv])
                .unwrap()
        });
        bench("aba_derivatives", &mut || {
            robot
                .forward_dynamics_derivatives_batch(&q, &v, &tau, &mut big[..BATCH * 3 * nv * nv])
                .unwrap()
        });
        bench("minverse", &mut || {
            robot
                .mass_matrix_inverse_batch(&q, &mut big[..BATCH * nv * nv])
                .unwrap()
        });
        bench("center_of_mass", &mut || {
            robot
                .center_of_mass_batch(&q, &mut big[..BATCH * 3])
                .unwrap()
        });
        bench("com_jacobian", &mut || {
            robot
                .com_jacobian_batch(&q, &mut big[..BATCH * 3 * nv])
                .unwrap()
        });
        bench("centroidal_map", &mut || {
            robot
                .centroidal_map_batch(&q, &mut big[..BATCH * 6 * nv])
                .unwrap()
        });
        // Contacts: Solo-12 on its four feet (points), Talos on its soles (frames).
        use robodyn::contact::{
            constrained_dynamics_batch, ConstrainedDynamics, Contact, ContactKind,
        };
        let (feet, kind): (&[&str], ContactKind) = match name {
            "solo12" => (
                &["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"],
                ContactKind::Point,
            ),
            "talos" => (&["leg_left_6_link", "leg_right_6_link"], ContactKind::Frame),
            _ => continue,
        };
        let contacts: Vec<Contact> = feet
            .iter()
            .map(|f| {
                Contact::new(
                    robot.fixed_base().link_index("link", f).unwrap(),
                    kind,
                    Pose::IDENTITY,
                )
            })
            .collect();
        let m = contacts.len() * if kind == ContactKind::Point { 3 } else { 6 };
        let mut solver = ConstrainedDynamics::new();
        c.bench_function(&format!("constrained_dynamics/{name}"), |b| {
            b.iter(|| {
                let i = next();
                let (qdd, forces) = out.split_at_mut(nv);
                solver
                    .forward_into(
                        &robot,
                        &mut ws,
                        &qs[i],
                        &vs[i],
                        &ts[i],
                        &contacts,
                        (0.0, 0.0),
                        0.0,
                        qdd,
                        &mut forces[..m],
                    )
                    .unwrap();
                black_box(out[0])
            })
        });
        c.bench_function(&format!("impulse_dynamics/{name}"), |b| {
            b.iter(|| {
                let i = next();
                let (v_plus, impulses) = out.split_at_mut(nv);
                solver
                    .impulse_into(
                        &robot,
                        &mut ws,
                        &qs[i],
                        &vs[i],
                        &contacts,
                        0.0,
                        0.0,
                        v_plus,
                        &mut impulses[..m],
                    )
                    .unwrap();
                black_box(out[0])
            })
        });
        let mut partials = vec![0.0; 3 * nv * nv + 3 * m * nv];
        c.bench_function(&format!("constrained_dynamics_derivatives/{name}"), |b| {
            b.iter(|| {
                let i = next();
                solver
                    .derivatives_into(
                        &robot,
                        &mut ws,
                        &qs[i],
                        &vs[i],
                        &ts[i],
                        &contacts,
                        (0.0, 0.0),
                        0.0,
                        &mut partials,
                    )
                    .unwrap();
                black_box(partials[0])
            })
        });
        let mut joined = vec![0.0; BATCH * (nv + m)];
        let mut g = c.benchmark_group("constrained_dynamics_batch");
        g.throughput(Throughput::Elements(BATCH as u64));
        g.bench_function(name, |b| {
            b.iter(|| {
                constrained_dynamics_batch(
                    &robot,
                    &q,
                    &v,
                    &tau,
                    &contacts,
                    (0.0, 0.0),
                    0.0,
                    &mut joined,
                )
                .unwrap()
            })
        });
        g.finish();
    }
}

/// Twelve independent chains of four-lane fused multiply-adds (two flops per lane each):
/// enough chains to cover the FMA latency on both pipes, so the loop runs at the core's
/// peak. Throughput: floating-point operations.
fn machine_peak(c: &mut Criterion) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::*;
        const CHAINS: usize = 12;
        const STEPS: usize = 4096;
        #[target_feature(enable = "avx2,fma")]
        unsafe fn chains(x: f64) -> f64 {
            let m = _mm256_set1_pd(0.999_999);
            let b = _mm256_set1_pd(1e-6);
            let mut acc = [_mm256_set1_pd(x); CHAINS];
            for _ in 0..STEPS {
                for a in acc.iter_mut() {
                    *a = _mm256_fmadd_pd(*a, m, b);
                }
            }
            let mut sum = _mm256_setzero_pd();
            for a in acc {
                sum = _mm256_add_pd(sum, a);
            }
            let mut out = [0.0; 4];
            _mm256_storeu_pd(out.as_mut_ptr(), sum);
            out.iter().sum()
        }
        if !(is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")) {
            return;
        }
        let mut g = c.benchmark_group("machine");
        g.throughput(Throughput::Elements((CHAINS * STEPS * 4 * 2) as u64));
        // SAFETY: the CPU has AVX2 and FMA (checked above).
        g.bench_function("fma_peak", |b| b.iter(|| unsafe { chains(black_box(1.0)) }));
        g.finish();
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = c;
}

criterion_group! {
    name = dynamics;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(300)).measurement_time(std::time::Duration::from_secs(1)).sample_size(30);
    targets = benches, floating_benches, machine_peak
}
criterion_main!(dynamics);
