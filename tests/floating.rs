//! Floating-base dynamics: identities between the algorithms on a branched tree with a
//! massive root body (Pinocchio's free-flyer models are compared in the Python tests).

use robodyn::{FloatingRobot, JacobianFrame, Robot};

/// A trunk with two legs (hip revolute about x, knee about y, a prismatic foot), one leg
/// rotated, and a fixed sensor on the trunk.
const URDF: &str = r#"<robot name="biped">
  <link name="trunk"><inertial><origin xyz="0.01 -0.02 0.03" rpy="0.1 0.2 0.3"/><mass value="6"/>
    <inertia ixx="0.3" ixy="0.01" ixz="0.02" iyy="0.4" iyz="-0.01" izz="0.2"/></inertial></link>
  <link name="imu"><inertial><mass value="0.2"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <joint name="imu_joint" type="fixed"><parent link="trunk"/><child link="imu"/><origin xyz="0 0 0.1"/></joint>
  <link name="l_thigh"><inertial><origin xyz="0 0 -0.15"/><mass value="1.5"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.003"/></inertial></link>
  <link name="l_shank"><inertial><origin xyz="0 0.01 -0.12"/><mass value="0.8"/><inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.011" iyz="0" izz="0.002"/></inertial></link>
  <link name="l_foot"><inertial><mass value="0.3"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link>
  <joint name="l_hip" type="revolute"><parent link="trunk"/><child link="l_thigh"/><origin xyz="0 0.1 -0.05"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="50" velocity="10"/></joint>
  <joint name="l_knee" type="revolute"><parent link="l_thigh"/><child link="l_shank"/><origin xyz="0 0 -0.3"/><axis xyz="0 1 0"/><limit lower="-2" upper="0" effort="50" velocity="10"/></joint>
  <joint name="l_ankle" type="prismatic"><parent link="l_shank"/><child link="l_foot"/><origin xyz="0 0 -0.25"/><axis xyz="0 0 1"/><limit lower="-0.05" upper="0.05" effort="50" velocity="1"/></joint>
  <link name="r_thigh"><inertial><origin xyz="0 0 -0.15"/><mass value="1.5"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.003"/></inertial></link>
  <link name="r_shank"><inertial><origin xyz="0 -0.01 -0.12"/><mass value="0.8"/><inertia ixx="0.01" ixy="0" ixz="0.001" iyy="0.011" iyz="0" izz="0.002"/></inertial></link>
  <joint name="r_hip" type="revolute"><parent link="trunk"/><child link="r_thigh"/><origin xyz="0 -0.1 -0.05" rpy="0.2 0 0.3"/><axis xyz="0.6 0 0.8"/><limit lower="-1" upper="1" effort="50" velocity="10"/></joint>
  <joint name="r_knee" type="continuous"><parent link="r_thigh"/><child link="r_shank"/><origin xyz="0 0 -0.3"/><axis xyz="0 1 0"/></joint>
</robot>"#;

fn biped() -> FloatingRobot {
    FloatingRobot::new(Robot::from_urdf_string(URDF, None).unwrap()).unwrap()
}

/// Deterministic states: a random base pose and joint angles, velocities and accelerations.
fn states(robot: &FloatingRobot, count: u64) -> Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let nv = robot.nv();
    (0..count)
        .map(|k| {
            let q = robot.random_configuration(Some(k + 11));
            let wave = |s: f64| {
                (0..nv)
                    .map(|i| (s * (i as f64 + 1.3)).sin() * 1.7)
                    .collect::<Vec<_>>()
            };
            (q, wave(0.7 + k as f64), wave(1.9 + k as f64))
        })
        .collect()
}

fn close(a: &[f64], b: &[f64], tol: f64, what: &str) {
    let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!((x - y).abs() <= tol * scale, "{what}[{i}]: {x} vs {y}");
    }
}

#[test]
fn aba_agrees_with_cholesky_and_inverts_rnea() {
    let robot = biped();
    let mut ws = robot.workspace();
    let nv = robot.nv();
    for (q, v, a) in states(&robot, 6) {
        let tau = robot.inverse_dynamics(&q, &v, &a).unwrap();
        let (mut aba, mut chol) = (vec![0.0; nv], vec![0.0; nv]);
        robot.aba_into(&mut ws, &q, &v, &tau, &mut aba).unwrap();
        robot
            .forward_dynamics_cholesky_into(&mut ws, &q, &v, &tau, &mut chol)
            .unwrap();
        close(&aba, &a, 1e-10, "ABA(RNEA)");
        close(&chol, &a, 1e-10, "Cholesky(RNEA)");
    }
}

#[test]
fn mass_matrix_columns_are_rnea_at_unit_accelerations() {
    let robot = biped();
    let nv = robot.nv();
    let zero = vec![0.0; nv];
    for (q, _, _) in states(&robot, 4) {
        let h = robot.mass_matrix(&q).unwrap();
        let g = robot.inverse_dynamics(&q, &zero, &zero).unwrap();
        for k in 0..nv {
            let mut e = zero.clone();
            e[k] = 1.0;
            let tau = robot.inverse_dynamics(&q, &zero, &e).unwrap();
            let col: Vec<f64> = tau.iter().zip(&g).map(|(t, g)| t - g).collect();
            close(h.column(k).as_slice(), &col, 1e-12, "H column");
        }
        assert!(h.clone().cholesky().is_some());
    }
}

#[test]
fn kinetic_energy_is_the_sum_over_bodies_and_gravity_balances_the_weight() {
    let robot = biped();
    let mut ws = robot.workspace();
    let nv = robot.nv();
    for (q, v, _) in states(&robot, 3) {
        let h = robot.mass_matrix(&q).unwrap();
        let vv = nalgebra::DVector::from_column_slice(&v);
        let k = robot.kinetic_energy(&mut ws, &q, &v).unwrap();
        assert!((k - 0.5 * vv.dot(&(&h * &vv))).abs() < 1e-12 * k.abs().max(1.0));
        // At rest the base carries the whole weight: f₀ = −m·(R_bᵀg), in the base frame.
        let mut g = vec![0.0; nv];
        robot.gravity_into(&mut ws, &q, &mut g).unwrap();
        let frame = robot.frame_pose(&mut ws, &q, Some(0)).unwrap();
        let weight = frame.rot.transpose() * robot.fixed_base().gravity() * -robot.total_mass();
        close(&g[..3], weight.as_slice(), 1e-12, "base force");
    }
}

#[test]
fn the_jacobian_maps_the_velocity_to_the_frames_twist() {
    let robot = biped();
    let mut ws = robot.workspace();
    let (nv, dt) = (robot.nv(), 1e-6);
    let foot = robot.fixed_base().link_index("link", "l_foot").unwrap();
    for (q, v, _) in states(&robot, 3) {
        let mut j = vec![0.0; 6 * nv];
        robot
            .jacobian_into(&mut ws, &q, Some(foot), JacobianFrame::Base, &mut j)
            .unwrap();
        let p0 = robot.frame_pose(&mut ws, &q, Some(foot)).unwrap();
        let (qp, qm) = (
            robot.integrate(&q, &v, dt).unwrap(),
            robot.integrate(&q, &v, -dt).unwrap(),
        );
        let (pp, pm) = (
            robot.frame_pose(&mut ws, &qp, Some(foot)).unwrap(),
            robot.frame_pose(&mut ws, &qm, Some(foot)).unwrap(),
        );
        let lin = (pp.trans - pm.trans) / (2.0 * dt);
        let rdot = (pp.rot - pm.rot) / (2.0 * dt);
        let w = rdot * p0.rot.transpose();
        let ang = [w[(2, 1)], w[(0, 2)], w[(1, 0)]];
        let jv: Vec<f64> = (0..6)
            .map(|r| (0..nv).map(|c| j[r * nv + c] * v[c]).sum())
            .collect();
        close(&jv[..3], lin.as_slice(), 1e-7, "linear velocity");
        close(&jv[3..], &ang, 1e-7, "angular velocity");
    }
}

#[test]
fn configurations_and_bad_input() {
    let robot = biped();
    let q = robot.random_configuration(Some(3));
    let q1 = robot.random_configuration(Some(4));
    let d = robot.difference(&q, &q1).unwrap();
    let back = robot.integrate(&q, &d, 1.0).unwrap();
    close(
        &robot.difference(&q1, &back).unwrap(),
        &vec![0.0; robot.nv()],
        1e-12,
        "q ⊕ (q1 ⊖ q)",
    );
    let mut bad = q.clone();
    bad[6] += 0.01;
    let e = robot.mass_matrix(&bad).unwrap_err().to_string();
    assert!(
        e.contains("root_joint") && e.contains("unit quaternion"),
        "{e}"
    );
    let e = robot
        .inverse_dynamics(&q, &[0.0; 3], &[0.0; 3])
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("v:"), "{e}");
}

#[test]
fn constrained_dynamics_satisfies_the_equations_of_motion_and_the_contacts() {
    use robodyn::contact::{ConstrainedDynamics, Contact, ContactKind};
    use robodyn::Pose;
    let robot = biped();
    let tree = robot.fixed_base();
    let contacts = vec![
        Contact::new(
            tree.link_index("link", "l_foot").unwrap(),
            ContactKind::Point,
            Pose::translation(0.0, 0.0, -0.02),
        ),
        Contact::new(
            tree.link_index("link", "r_shank").unwrap(),
            ContactKind::Frame,
            Pose::translation(0.0, 0.0, -0.25),
        ),
    ];
    let (nv, m) = (robot.nv(), 9);
    let mut ws = robot.workspace();
    let mut cd = ConstrainedDynamics::new();
    for (q, v, tau) in states(&robot, 3) {
        let s = cd
            .forward(&robot, &mut ws, &q, &v, &tau, &contacts, (0.0, 0.0), 0.0)
            .unwrap();
        let j = nalgebra::DMatrix::from_row_slice(
            m,
            nv,
            &cd.jacobian(&robot, &mut ws, &q, &contacts).unwrap(),
        );
        let gamma =
            nalgebra::DVector::from_vec(cd.drift(&robot, &mut ws, &q, &v, &contacts).unwrap());
        let h = robot.mass_matrix(&q).unwrap();
        let zero = vec![0.0; nv];
        let b = nalgebra::DVector::from_vec(robot.inverse_dynamics(&q, &v, &zero).unwrap());
        let (qdd, f) = (
            nalgebra::DVector::from_vec(s.qdd),
            nalgebra::DVector::from_vec(s.forces),
        );
        let residual =
            &h * &qdd + &b - nalgebra::DVector::from_column_slice(&tau) - j.transpose() * &f;
        assert!(
            residual.amax() < 1e-9 * (1.0 + tau.iter().fold(0.0f64, |a, x| a.max(x.abs()))),
            "{residual}"
        );
        assert!((&j * &qdd + &gamma).amax() < 1e-9 * (1.0 + qdd.amax()));
        // an impact stops the contacts
        let hit = cd
            .impulse(&robot, &mut ws, &q, &v, &contacts, 0.0, 0.0)
            .unwrap();
        assert!(
            (&j * nalgebra::DVector::from_vec(hit.qdd)).amax()
                < 1e-10 * (1.0 + v.iter().fold(0.0f64, |a, x| a.max(x.abs())))
        );
    }
    // a contact on a link that does not exist is refused, naming it
    let bad = vec![Contact::new(99, ContactKind::Point, Pose::IDENTITY)];
    let (q, v, tau) = states(&robot, 1).remove(0);
    let e = cd
        .forward(&robot, &mut ws, &q, &v, &tau, &bad, (0.0, 0.0), 0.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("contacts[0]"), "{e}");
}

/// Central differences of `f` along q ⊕ ε eₖ (tangent) or x + ε eₖ, column by column.
fn central_columns(
    nv: usize,
    step: impl Fn(usize, f64) -> Vec<f64>,
    h: f64,
) -> nalgebra::DMatrix<f64> {
    let mut m = nalgebra::DMatrix::zeros(nv, nv);
    for k in 0..nv {
        let (p, n) = (step(k, h), step(k, -h));
        for i in 0..nv {
            m[(i, k)] = (p[i] - n[i]) / (2.0 * h);
        }
    }
    m
}

fn unit(nv: usize, k: usize, e: f64) -> Vec<f64> {
    let mut x = vec![0.0; nv];
    x[k] = e;
    x
}

fn plus(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x + y).collect()
}

#[test]
fn the_dynamics_derivatives_agree_with_differences_in_the_tangent_space() {
    let robot = biped();
    let nv = robot.nv();
    for (q, v, a) in states(&robot, 4) {
        let (dq, dv) = robot.inverse_dynamics_derivatives(&q, &v, &a).unwrap();
        let id = |q: &[f64], v: &[f64]| robot.inverse_dynamics(q, v, &a).unwrap();
        let fq = central_columns(
            nv,
            |k, e| id(&robot.integrate(&q, &unit(nv, k, e), 1.0).unwrap(), &v),
            1e-6,
        );
        let fv = central_columns(nv, |k, e| id(&q, &plus(&v, &unit(nv, k, e))), 1e-6);
        close(dq.as_slice(), fq.as_slice(), 1e-7, "dtau_dq");
        close(dv.as_slice(), fv.as_slice(), 1e-7, "dtau_dv");

        let tau = robot.inverse_dynamics(&q, &v, &a).unwrap();
        let (aq, av, minv) = robot.forward_dynamics_derivatives(&q, &v, &tau).unwrap();
        let fd = |q: &[f64], v: &[f64], t: &[f64]| robot.forward_dynamics(q, v, t).unwrap();
        let fq = central_columns(
            nv,
            |k, e| {
                fd(
                    &robot.integrate(&q, &unit(nv, k, e), 1.0).unwrap(),
                    &v,
                    &tau,
                )
            },
            1e-6,
        );
        let fv = central_columns(nv, |k, e| fd(&q, &plus(&v, &unit(nv, k, e)), &tau), 1e-6);
        let ft = central_columns(nv, |k, e| fd(&q, &v, &plus(&tau, &unit(nv, k, e))), 1e-6);
        close(aq.as_slice(), fq.as_slice(), 1e-6, "dqdd_dq");
        close(av.as_slice(), fv.as_slice(), 1e-6, "dqdd_dv");
        close(minv.as_slice(), ft.as_slice(), 1e-6, "minv");
        // H⁻¹ H = 1.
        let h = robot.mass_matrix(&q).unwrap();
        close(
            (minv * h).as_slice(),
            nalgebra::DMatrix::<f64>::identity(nv, nv).as_slice(),
            1e-10,
            "minv h",
        );
    }
}

/// One step of the simulator's integrators (src/contact/simulate.rs), by hand.
fn step(
    robot: &FloatingRobot,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    dt: f64,
    rk4: bool,
) -> (Vec<f64>, Vec<f64>) {
    let fd = |q: &[f64], v: &[f64]| robot.forward_dynamics(q, v, tau).unwrap();
    let a = fd(q, v);
    if !rk4 {
        let v1: Vec<f64> = v.iter().zip(&a).map(|(x, y)| x + dt * y).collect();
        return (robot.integrate(q, &v1, dt).unwrap(), v1);
    }
    let (mut kv, mut acc, mut last_v, mut last_a) = (v.to_vec(), a.clone(), v.to_vec(), a);
    for (w, h) in [(2.0, 0.5 * dt), (2.0, 0.5 * dt), (1.0, dt)] {
        let qs = robot.integrate(q, &last_v, h).unwrap();
        let vs: Vec<f64> = v.iter().zip(&last_a).map(|(x, y)| x + h * y).collect();
        let a = fd(&qs, &vs);
        for i in 0..v.len() {
            kv[i] += w * vs[i];
            acc[i] += w * a[i];
        }
        (last_v, last_a) = (vs, a);
    }
    let kv: Vec<f64> = kv.iter().map(|x| x / 6.0).collect();
    let v1: Vec<f64> = v.iter().zip(&acc).map(|(x, y)| x + dt / 6.0 * y).collect();
    (robot.integrate(q, &kv, dt).unwrap(), v1)
}

#[test]
fn step_derivatives_agree_with_differences_on_the_manifold() {
    use robodyn::algorithms::linearize::StepMethod;
    let robot = biped();
    let nv = robot.nv();
    let dt = 0.02;
    for (q, v, tau) in states(&robot, 2) {
        for (method, rk4) in [
            (StepMethod::SemiImplicitEuler, false),
            (StepMethod::Rk4, true),
        ] {
            let (a, b) = robot.step_derivatives(&q, &v, &tau, dt, method).unwrap();
            let (q1, _) = step(&robot, &q, &v, &tau, dt, rk4);
            // [δq'; v'] for a perturbed input, δq' in the tangent at q'.
            let read = |(qe, ve): (Vec<f64>, Vec<f64>)| {
                let mut out = robot.difference(&q1, &qe).unwrap();
                out.extend(ve);
                out
            };
            let h = 1e-6;
            for k in 0..nv {
                let col = |sign: f64, which: usize| {
                    let e = unit(nv, k, sign * h);
                    match which {
                        0 => read(step(
                            &robot,
                            &robot.integrate(&q, &e, 1.0).unwrap(),
                            &v,
                            &tau,
                            dt,
                            rk4,
                        )),
                        1 => read(step(&robot, &q, &plus(&v, &e), &tau, dt, rk4)),
                        _ => read(step(&robot, &q, &v, &plus(&tau, &e), dt, rk4)),
                    }
                };
                for which in 0..3 {
                    let (p, m) = (col(1.0, which), col(-1.0, which));
                    for i in 0..2 * nv {
                        let fd = (p[i] - m[i]) / (2.0 * h);
                        let got = match which {
                            0 => a[(i, k)],
                            1 => a[(i, nv + k)],
                            _ => b[(i, k)],
                        };
                        assert!(
                            (got - fd).abs() < 2e-6 * (1.0 + fd.abs()),
                            "{rk4} input {which} col {k} row {i}: {got} vs {fd}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn constrained_dynamics_derivatives_agree_with_differences() {
    use robodyn::contact::{ConstrainedDynamics, Contact, ContactKind};
    use robodyn::Pose;
    let robot = biped();
    let tree = robot.fixed_base();
    let foot = tree.link_index("link", "l_foot").unwrap();
    let shank = tree.link_index("link", "r_shank").unwrap();
    let imu = tree.link_index("link", "imu").unwrap();
    let sets = vec![
        // a point foot and a welded shank, held where they are
        vec![
            Contact::new(foot, ContactKind::Point, Pose::translation(0.0, 0.0, -0.02)),
            Contact::new(
                shank,
                ContactKind::Frame,
                Pose::translation(0.0, 0.0, -0.25),
            ),
        ],
        // a loop closing the two legs, and a point on the trunk's fixed sensor
        vec![
            Contact {
                link: foot,
                kind: ContactKind::Frame,
                placement: Pose::translation(0.01, 0.0, 0.0),
                other: Some(shank),
                other_placement: Some(Pose::translation(0.0, 0.2, -0.1)),
            },
            Contact::new(imu, ContactKind::Point, Pose::translation(0.0, 0.05, 0.0)),
        ],
    ];
    let nv = robot.nv();
    let mut ws = robot.workspace();
    let mut cd = ConstrainedDynamics::new();
    for contacts in &sets {
        for gains in [(0.0, 0.0), (30.0, 7.0)] {
            for (q, v, tau) in states(&robot, 2) {
                let (_, d) = cd
                    .derivatives(&robot, &mut ws, &q, &v, &tau, contacts, gains, 0.0)
                    .unwrap();
                let mut solve = |q: &[f64], v: &[f64], t: &[f64]| {
                    let s = cd
                        .forward(&robot, &mut ws, q, v, t, contacts, gains, 0.0)
                        .unwrap();
                    let mut x = s.qdd;
                    x.extend(s.forces);
                    x
                };
                let h = 1e-6;
                for k in 0..nv {
                    let e = |s: f64| unit(nv, k, s * h);
                    let cols = [
                        (
                            solve(&robot.integrate(&q, &e(1.0), 1.0).unwrap(), &v, &tau),
                            solve(&robot.integrate(&q, &e(-1.0), 1.0).unwrap(), &v, &tau),
                        ),
                        (
                            solve(&q, &plus(&v, &e(1.0)), &tau),
                            solve(&q, &plus(&v, &e(-1.0)), &tau),
                        ),
                        (
                            solve(&q, &v, &plus(&tau, &e(1.0))),
                            solve(&q, &v, &plus(&tau, &e(-1.0))),
                        ),
                    ];
                    let mats = [
                        (&d.dqdd_dq, &d.df_dq),
                        (&d.dqdd_dv, &d.df_dv),
                        (&d.dqdd_dtau, &d.df_dtau),
                    ];
                    for (which, ((p, m), (da, df))) in cols.iter().zip(mats).enumerate() {
                        for i in 0..p.len() {
                            let fd = (p[i] - m[i]) / (2.0 * h);
                            let got = if i < nv { da[(i, k)] } else { df[(i - nv, k)] };
                            assert!(
                                (got - fd).abs() < 1e-5 * (1.0 + fd.abs()),
                                "gains {gains:?} input {which} column {k} entry {i}: {got} vs {fd}"
                            );
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn contact_batches_give_each_rows_answer() {
    use robodyn::contact::{
        constrained_dynamics_derivatives_batch, impulse_dynamics_batch, ConstrainedDynamics,
        Contact, ContactKind,
    };
    use robodyn::Pose;
    let robot = biped();
    let tree = robot.fixed_base();
    let contacts = vec![
        Contact::new(
            tree.link_index("link", "l_foot").unwrap(),
            ContactKind::Point,
            Pose::IDENTITY,
        ),
        Contact::new(
            tree.link_index("link", "r_shank").unwrap(),
            ContactKind::Frame,
            Pose::IDENTITY,
        ),
    ];
    let (nq, nv, m) = (robot.nq(), robot.nv(), 9);
    let all = states(&robot, 5);
    let join = |f: &dyn Fn(&(Vec<f64>, Vec<f64>, Vec<f64>)) -> &Vec<f64>| -> Vec<f64> {
        all.iter().flat_map(|s| f(s).clone()).collect()
    };
    let (q, v, t) = (join(&|s| &s.0), join(&|s| &s.1), join(&|s| &s.2));
    let per = 3 * nv * nv + 3 * m * nv;
    let mut d = vec![0.0; all.len() * per];
    constrained_dynamics_derivatives_batch(&robot, &q, &v, &t, &contacts, (10.0, 2.0), 0.0, &mut d)
        .unwrap();
    let mut imp = vec![0.0; all.len() * (nv + m)];
    impulse_dynamics_batch(&robot, &q, &v, &contacts, 0.2, 0.0, &mut imp).unwrap();
    let mut ws = robot.workspace();
    let mut cd = ConstrainedDynamics::new();
    for (k, (qk, vk, tk)) in all.iter().enumerate() {
        let (_, x) = cd
            .derivatives(&robot, &mut ws, qk, vk, tk, &contacts, (10.0, 2.0), 0.0)
            .unwrap();
        let row = &d[k * per..(k + 1) * per];
        assert_eq!(row[0], x.dqdd_dq[(0, 0)]);
        assert_eq!(row[1], x.dqdd_dq[(0, 1)]);
        assert_eq!(row[per - 1], x.df_dtau[(m - 1, nv - 1)]);
        assert_eq!(row[3 * nv * nv + nv], x.df_dq[(1, 0)]);
        let s = cd
            .impulse(&robot, &mut ws, qk, vk, &contacts, 0.2, 0.0)
            .unwrap();
        assert_eq!(&imp[k * (nv + m)..k * (nv + m) + nv], &s.qdd[..]);
        assert_eq!(&imp[k * (nv + m) + nv..(k + 1) * (nv + m)], &s.forces[..]);
    }
    // a wrong shape is an error naming the argument
    let e = impulse_dynamics_batch(&robot, &q[..nq + 1], &v, &contacts, 0.0, 0.0, &mut imp)
        .unwrap_err();
    assert!(
        e.to_string().contains("v_minus") || e.to_string().contains('q'),
        "{e}"
    );
}

#[test]
fn mass_matrix_inverse_inverts_the_crba() {
    let robot = biped();
    let nv = robot.nv();
    for (q, _, _) in states(&robot, 3) {
        let h = robot.mass_matrix(&q).unwrap();
        let hinv = robot.mass_matrix_inverse(&q).unwrap();
        let eye = nalgebra::DMatrix::<f64>::identity(nv, nv);
        assert!((&h * &hinv - &eye).amax() < 1e-10);
        assert!((&hinv - hinv.transpose()).amax() < 1e-10 * hinv.amax());
    }
}

#[test]
fn linearize_is_the_euler_steps_limit() {
    // A_d(h) = 1 + hA + O(h²) for semi-implicit Euler: D(h) = (A_d(h) − 1)/h, and the
    // extrapolation 2D(h/2) − D(h) = A + O(h²); B likewise (B_d(h)/h → [0; H⁻¹], the
    // position rows of order h).
    use robodyn::algorithms::linearize::StepMethod;
    let robot = biped();
    let nv = robot.nv();
    let eye = nalgebra::DMatrix::<f64>::identity(2 * nv, 2 * nv);
    for (q, v, tau) in states(&robot, 2) {
        let (a, b) = robot.linearize(&q, &v, &tau).unwrap();
        let h = 1e-4;
        let d = |h: f64| {
            let (ad, bd) = robot
                .step_derivatives(&q, &v, &tau, h, StepMethod::SemiImplicitEuler)
                .unwrap();
            ((ad - &eye) / h, bd / h)
        };
        let ((a1, b1), (a2, b2)) = (d(h), d(h / 2.0));
        let (ax, bx) = (&a2 * 2.0 - a1, &b2 * 2.0 - b1);
        let scale = a.amax();
        assert!(
            (&ax - &a).amax() < 1e-6 * scale,
            "A off by {}",
            (&ax - &a).amax()
        );
        assert!(
            (&bx - &b).amax() < 1e-6 * b.amax(),
            "B off by {}",
            (&bx - &b).amax()
        );
        // The base's own twist moves the tangent: the block −ad_v is not zero.
        assert!(a.view((0, 0), (6, 6)).amax() > 1e-3);
        assert_eq!(b.view((0, 0), (nv, nv)).amax(), 0.0);
    }
}

#[test]
fn jacobian_dot_is_the_derivative_of_the_jacobian_along_the_motion() {
    let robot = biped();
    let mut ws = robot.workspace();
    let (nv, h) = (robot.nv(), 1e-6);
    let foot = robot.fixed_base().link_index("link", "r_shank").unwrap();
    for (q, v, a) in states(&robot, 3) {
        let (qp, qm) = (
            robot.integrate(&q, &v, h).unwrap(),
            robot.integrate(&q, &v, -h).unwrap(),
        );
        for frame in [JacobianFrame::Base, JacobianFrame::Tool] {
            let mut jd = vec![0.0; 6 * nv];
            robot
                .jacobian_dot_into(&mut ws, &q, &v, Some(foot), frame, &mut jd)
                .unwrap();
            let jac = |ws: &mut robodyn::Workspace, x: &[f64]| {
                let mut j = vec![0.0; 6 * nv];
                robot
                    .jacobian_into(ws, x, Some(foot), frame, &mut j)
                    .unwrap();
                j
            };
            let (jp, jm) = (jac(&mut ws, &qp), jac(&mut ws, &qm));
            let fd: Vec<f64> = jp
                .iter()
                .zip(&jm)
                .map(|(p, m)| (p - m) / (2.0 * h))
                .collect();
            close(&jd, &fd, 1e-7, &format!("J̇ ({frame:?})"));
        }
        // the frame's classical acceleration J a + J̇ v: d/dt (J v) along q ⊕ tv, v + ta
        let mut acc = [0.0; 6];
        robot
            .tool_acceleration_into(&mut ws, &q, &v, &a, Some(foot), &mut acc)
            .unwrap();
        let twist = |ws: &mut robodyn::Workspace, x: &[f64], s: f64| {
            let mut j = vec![0.0; 6 * nv];
            robot
                .jacobian_into(ws, x, Some(foot), JacobianFrame::Base, &mut j)
                .unwrap();
            (0..6)
                .map(|r| {
                    (0..nv)
                        .map(|c| j[r * nv + c] * (v[c] + s * a[c]))
                        .sum::<f64>()
                })
                .collect::<Vec<_>>()
        };
        let (tp, tm) = (twist(&mut ws, &qp, h), twist(&mut ws, &qm, -h));
        let fd: Vec<f64> = tp
            .iter()
            .zip(&tm)
            .map(|(p, m)| (p - m) / (2.0 * h))
            .collect();
        close(&acc, &fd, 1e-7, "tool acceleration");
    }
}

#[test]
fn coriolis_matrix_gives_the_bias_and_makes_hdot_minus_2c_skew() {
    let robot = biped();
    let nv = robot.nv();
    for (q, v, _) in states(&robot, 3) {
        let c = robot.coriolis_matrix(&q, &v).unwrap();
        let mut ws = robot.workspace();
        let (mut b, mut g) = (vec![0.0; nv], vec![0.0; nv]);
        robot.bias_forces_into(&mut ws, &q, &v, &mut b).unwrap();
        robot.gravity_into(&mut ws, &q, &mut g).unwrap();
        let cv = &c * nalgebra::DVector::from_column_slice(&v);
        let expect: Vec<f64> = b.iter().zip(&g).map(|(b, g)| b - g).collect();
        close(cv.as_slice(), &expect, 1e-12, "C v = b − G");
        // Ḣ along q ⊕ tv by central differences
        let h = 1e-6;
        let hp = robot
            .mass_matrix(&robot.integrate(&q, &v, h).unwrap())
            .unwrap();
        let hm = robot
            .mass_matrix(&robot.integrate(&q, &v, -h).unwrap())
            .unwrap();
        let hdot = (hp - hm) / (2.0 * h);
        let n = &hdot - &c * 2.0;
        let skew = (&n + n.transpose()).amax();
        assert!(
            skew < 1e-7 * hdot.amax().max(1.0),
            "Ḣ − 2C not skew: {skew}"
        );
        assert!(c.amax() > 1e-3);
    }
}

#[test]
fn centroidal_momentum_rate_is_the_external_wrench() {
    let robot = biped();
    let mut ws = robot.workspace();
    let (nv, h) = (robot.nv(), 1e-6);
    let map = |ws: &mut robodyn::Workspace, x: &[f64]| {
        let mut a = vec![0.0; 6 * nv];
        robot.centroidal_map_into(ws, x, &mut a).unwrap();
        a
    };
    let times = |m: &[f64], x: &[f64]| -> Vec<f64> {
        (0..6)
            .map(|r| (0..nv).map(|c| m[r * nv + c] * x[c]).sum())
            .collect()
    };
    for (q, v, a) in states(&robot, 3) {
        let mut ag_dot = vec![0.0; 6 * nv];
        robot
            .centroidal_map_dot_into(&mut ws, &q, &v, &mut ag_dot)
            .unwrap();
        // Ȧ_g is the derivative of A_g along q ⊕ tv.
        let (qp, qm) = (
            robot.integrate(&q, &v, h).unwrap(),
            robot.integrate(&q, &v, -h).unwrap(),
        );
        let (ap, am) = (map(&mut ws, &qp), map(&mut ws, &qm));
        let fd: Vec<f64> = ap
            .iter()
            .zip(&am)
            .map(|(p, m)| (p - m) / (2.0 * h))
            .collect();
        close(&ag_dot, &fd, 1e-7, "Ȧ_g");
        // Newton and Euler for the whole robot: ḣ_g = A_g a + Ȧ_g v is the weight plus the
        // wrench the base rows of τ = ID(q, v, a) apply at the base origin (base axes).
        let ag = map(&mut ws, &q);
        let rate: Vec<f64> = times(&ag, &a)
            .iter()
            .zip(times(&ag_dot, &v))
            .map(|(x, y)| x + y)
            .collect();
        let tau = robot.inverse_dynamics(&q, &v, &a).unwrap();
        let rot = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            q[6], q[3], q[4], q[5],
        ));
        let f = rot * nalgebra::Vector3::new(tau[0], tau[1], tau[2]);
        let m = rot * nalgebra::Vector3::new(tau[3], tau[4], tau[5]);
        let base = nalgebra::Vector3::new(q[0], q[1], q[2]);
        let c = robot.center_of_mass(&mut ws, &q).unwrap();
        let weight = robot.fixed_base().gravity() * robot.total_mass();
        let lin = f + weight;
        let ang = m + (base - c).cross(&f);
        let expected = [lin.x, lin.y, lin.z, ang.x, ang.y, ang.z];
        close(&rate, &expected, 1e-10, "ḣ_g");
    }
}

#[test]
fn the_regressor_times_the_parameters_is_the_inverse_dynamics() {
    use robodyn::ParameterLayout;
    let robot = biped();
    let mut ws = robot.workspace();
    let nv = robot.nv();
    for layout in [
        ParameterLayout::STANDARD,
        ParameterLayout {
            motor_inertia: true,
            friction: true,
        },
    ] {
        let p = robot.parameter_count(layout);
        let pi = robot.inertial_parameters(layout).unwrap();
        assert_eq!(pi.len(), p);
        for (q, v, a) in states(&robot, 3) {
            let mut y = vec![0.0; nv * p];
            robot
                .regressor_into(&mut ws, &q, &v, &a, layout, &mut y)
                .unwrap();
            let y_pi: Vec<f64> = (0..nv)
                .map(|r| (0..p).map(|k| y[r * p + k] * pi[k]).sum())
                .collect();
            let tau = robot.inverse_dynamics(&q, &v, &a).unwrap();
            // The biped has no friction: the extra columns add nothing to τ.
            close(&y_pi, &tau, 1e-12, "Y π");
            // Y is linear in π: another robot's parameters give its dynamics.
            let mut other = pi.clone();
            for (k, x) in other.iter_mut().enumerate() {
                if k % 10 == 0 && k < 10 * (robot.n() + 1) {
                    *x *= 1.5; // heavier bodies, the same first moments and inertias
                }
            }
            let heavier = robot
                .with_inertial_parameters(other.as_slice(), layout)
                .unwrap();
            let y_other: Vec<f64> = (0..nv)
                .map(|r| (0..p).map(|k| y[r * p + k] * other[k]).sum())
                .collect();
            close(
                &y_other,
                &heavier.inverse_dynamics(&q, &v, &a).unwrap(),
                1e-12,
                "Y π'",
            );
            assert_eq!(heavier.inertial_parameters(layout).unwrap(), other);
        }
    }
    // The same parameters give back an equal robot; a wrong count is refused.
    let pi = robot
        .inertial_parameters(ParameterLayout::STANDARD)
        .unwrap();
    let same = robot
        .with_inertial_parameters(pi.as_slice(), ParameterLayout::STANDARD)
        .unwrap();
    assert_eq!(same, robot);
    let e = robot
        .with_inertial_parameters(&pi.as_slice()[1..], ParameterLayout::STANDARD)
        .unwrap_err();
    assert!(e.to_string().contains("pi"), "{e}");
}

#[test]
fn task_space_dynamics_give_the_force_of_the_frames_acceleration() {
    let robot = biped();
    let mut ws = robot.workspace();
    let nv = robot.nv();
    let foot = robot.fixed_base().link_index("link", "l_foot").unwrap();
    for (q, v, _) in states(&robot, 3) {
        // A wrench F at the foot (world axes) is τ = JᵀF; the foot then accelerates at
        // ẍ = J v̇ + J̇v with v̇ = FD(q, v, JᵀF), and F = Λẍ + μ + p.
        let f = [3.0, -2.0, 5.0, 0.4, -0.3, 0.2];
        let mut j = vec![0.0; 6 * nv];
        robot
            .jacobian_into(
                &mut ws,
                &q,
                Some(foot),
                robodyn::JacobianFrame::Base,
                &mut j,
            )
            .unwrap();
        let tau: Vec<f64> = (0..nv)
            .map(|c| (0..6).map(|r| j[r * nv + c] * f[r]).sum())
            .collect();
        let vd = robot.forward_dynamics(&q, &v, &tau).unwrap();
        let mut xdd = [0.0; 6];
        robot
            .tool_acceleration_into(&mut ws, &q, &v, &vd, Some(foot), &mut xdd)
            .unwrap();
        let d = robot
            .task_space_dynamics_into(&mut ws, &q, &v, Some(foot), &[true; 6], 0.0)
            .unwrap();
        let back = d.lambda * nalgebra::Vector6::from_column_slice(&xdd) + d.mu + d.p;
        close(back.as_slice(), &f, 1e-9, "F = Λẍ + μ + p");
        assert!((d.lambda - d.lambda.transpose()).amax() < 1e-9 * d.lambda.amax());
        // A position task: the three linear rows, the others zero.
        let mask = [true, true, true, false, false, false];
        let p = robot
            .task_space_dynamics_into(&mut ws, &q, &v, Some(foot), &mask, 0.0)
            .unwrap();
        assert!(p.lambda.fixed_view::<3, 3>(3, 3).amax() == 0.0 && p.mu[4] == 0.0);
        assert!(p.lambda[(0, 0)] > 0.0);
    }
    // Bad input is named.
    let q = robot.neutral();
    let e = robot
        .task_space_dynamics_into(&mut ws, &q, &[0.0; 3], None, &[true; 6], 0.0)
        .unwrap_err();
    assert!(e.to_string().contains('v'), "{e}");
    let e = robot
        .task_space_dynamics_into(&mut ws, &q, &vec![0.0; nv], None, &[true; 6], -1.0)
        .unwrap_err();
    assert!(e.to_string().contains("damping"), "{e}");
}

#[test]
fn a_urdf_floating_joint_from_the_world_is_the_free_joint() {
    use robodyn::{load_urdf_string, UrdfOptions};
    let floating = UrdfOptions {
        floating_base: true,
        ..UrdfOptions::default()
    };
    let with_world = |joint: &str| {
        URDF.replacen(
            "<link name=\"trunk\">",
            &format!("<link name=\"world\"/>{joint}<link name=\"trunk\">"),
            1,
        )
    };
    let xml = with_world(
        r#"<joint name="base_free" type="floating"><parent link="world"/><child link="trunk"/></joint>"#,
    );
    let load = load_urdf_string(&xml, &floating).unwrap();
    assert_eq!(load.floating_joint.as_deref(), Some("base_free"));
    assert!(!load.robot.link_names().iter().any(|l| l == "world"));
    // The same robot as the file without the world link on a free joint.
    let robot = FloatingRobot::new(load.robot).unwrap();
    assert_eq!(robot, biped());
    // Without a floating base, and where a floating joint cannot be the free joint: errors.
    let e = load_urdf_string(&xml, &UrdfOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("\"base_free\"") && e.contains("floating base"),
        "{e}"
    );
    let offset = xml.replace(
        r#"<child link="trunk"/></joint>"#,
        r#"<child link="trunk"/><origin xyz="0 0 1"/></joint>"#,
    );
    let e = load_urdf_string(&offset, &floating)
        .unwrap_err()
        .to_string();
    assert!(e.contains("origin"), "{e}");
    let inner = URDF.replacen(
        r#"type="revolute"><parent link="trunk"/><child link="l_thigh"/>"#,
        r#"type="floating"><parent link="trunk"/><child link="l_thigh"/>"#,
        1,
    );
    let e = load_urdf_string(&inner, &floating).unwrap_err().to_string();
    assert!(e.contains("\"l_hip\"") && e.contains("root link"), "{e}");
    // A file without a floating joint loads as before.
    let plain = load_urdf_string(URDF, &floating).unwrap();
    assert_eq!(plain.floating_joint, None);
    assert_eq!(FloatingRobot::new(plain.robot).unwrap(), biped());
}

/// The batches run four states per kernel call (and the remainder one by one): each row is
/// the one-state answer bitwise (the same stages in the same scalars), for row counts on and
/// off a multiple of four, and a bad row is an error that names it.
#[test]
fn batches_in_lanes_give_each_rows_answer() {
    let robot = biped();
    let (nq, nv) = (robot.nq(), robot.nv());
    for count in [1u64, 4, 7, 70] {
        let all = states(&robot, count);
        let rows = all.len();
        let join = |f: &dyn Fn(&(Vec<f64>, Vec<f64>, Vec<f64>)) -> &Vec<f64>| -> Vec<f64> {
            all.iter().flat_map(|s| f(s).clone()).collect()
        };
        let (q, v, a) = (join(&|s| &s.0), join(&|s| &s.1), join(&|s| &s.2));
        let mut tau = vec![0.0; rows * nv];
        let mut h = vec![0.0; rows * nv * nv];
        let mut acc = vec![0.0; rows * nv];
        robot.inverse_dynamics_batch(&q, &v, &a, &mut tau).unwrap();
        robot.mass_matrix_batch(&q, &mut h).unwrap();
        robot
            .forward_dynamics_batch(&q, &v, &tau, &mut acc)
            .unwrap();
        let mut d = vec![0.0; rows * 2 * nv * nv];
        robot
            .inverse_dynamics_derivatives_batch(&q, &v, &a, &mut d)
            .unwrap();
        // the forward-dynamics derivatives in lanes: the same stages, their last product
        // summed in another order than the one-state path's
        let mut fd = vec![0.0; rows * 3 * nv * nv];
        robot
            .forward_dynamics_derivatives_batch(&q, &v, &a, &mut fd)
            .unwrap();
        for (k, (qk, vk, tk)) in all.iter().enumerate() {
            let (fq, fv, mi) = robot.forward_dynamics_derivatives(qk, vk, tk).unwrap();
            let what = format!("forward-dynamics derivatives, {count} rows, row {k}");
            let row = &fd[k * 3 * nv * nv..][..3 * nv * nv];
            close(&row[..nv * nv], fq.transpose().as_slice(), 1e-11, &what);
            close(
                &row[nv * nv..2 * nv * nv],
                fv.transpose().as_slice(),
                1e-11,
                &what,
            );
            assert_eq!(&row[2 * nv * nv..], mi.transpose().as_slice(), "{what}");
        }
        let mut minv = vec![0.0; rows * nv * nv];
        robot.mass_matrix_inverse_batch(&q, &mut minv).unwrap();
        for (k, (qk, _, _)) in all.iter().enumerate() {
            let one = robot.mass_matrix_inverse(qk).unwrap().transpose();
            let what = format!("H⁻¹, {count} rows, row {k}");
            assert_eq!(&minv[k * nv * nv..][..nv * nv], one.as_slice(), "{what}");
        }
        for (k, (qk, vk, ak)) in all.iter().enumerate() {
            let (dq, dv) = robot.inverse_dynamics_derivatives(qk, vk, ak).unwrap();
            let what = format!("derivatives, {count} rows, row {k}");
            let row = &d[k * 2 * nv * nv..][..2 * nv * nv];
            assert_eq!(&row[..nv * nv], dq.transpose().as_slice(), "{what}");
            assert_eq!(&row[nv * nv..], dv.transpose().as_slice(), "{what}");
        }
        // the functions of q alone: gravity, the centre of mass, its Jacobian and A_g
        let mut g = vec![0.0; rows * nv];
        let mut com = vec![0.0; rows * 3];
        let mut jc = vec![0.0; rows * 3 * nv];
        let mut ag = vec![0.0; rows * 6 * nv];
        robot.gravity_batch(&q, &mut g).unwrap();
        robot.center_of_mass_batch(&q, &mut com).unwrap();
        robot.com_jacobian_batch(&q, &mut jc).unwrap();
        robot.centroidal_map_batch(&q, &mut ag).unwrap();
        let mut ws = robot.workspace();
        for (k, (qk, _, _)) in all.iter().enumerate() {
            let what = format!("functions of q, {count} rows, row {k}");
            let mut one = vec![0.0; 6 * nv];
            robot.gravity_into(&mut ws, qk, &mut one[..nv]).unwrap();
            assert_eq!(&g[k * nv..][..nv], &one[..nv], "G, {what}");
            let c = robot.center_of_mass(&mut ws, qk).unwrap();
            assert_eq!(&com[k * 3..][..3], c.as_slice(), "c, {what}");
            robot
                .com_jacobian_into(&mut ws, qk, &mut one[..3 * nv])
                .unwrap();
            assert_eq!(&jc[k * 3 * nv..][..3 * nv], &one[..3 * nv], "J_c, {what}");
            robot.centroidal_map_into(&mut ws, qk, &mut one).unwrap();
            assert_eq!(&ag[k * 6 * nv..][..6 * nv], &one[..], "A_g, {what}");
        }
        for (k, (qk, vk, ak)) in all.iter().enumerate() {
            let what = format!("{count} rows, row {k}");
            // each row is its state's one-state result, bitwise
            let tk = robot.inverse_dynamics(qk, vk, ak).unwrap();
            assert_eq!(&tau[k * nv..][..nv], &tk[..], "{what}");
            let hk = robot.mass_matrix(qk).unwrap().transpose();
            assert_eq!(&h[k * nv * nv..][..nv * nv], hk.as_slice(), "{what}");
            // the batch's forward dynamics inverts its inverse dynamics
            close(&acc[k * nv..][..nv], ak, 1e-9, &what);
            let mut one = vec![0.0; nv];
            robot
                .aba_into(
                    &mut robot.workspace(),
                    qk,
                    vk,
                    &tau[k * nv..][..nv],
                    &mut one,
                )
                .unwrap();
            assert_eq!(&acc[k * nv..][..nv], &one[..], "{what}");
        }
    }
    // a bad row among good ones is an error naming that row and the argument
    let all = states(&robot, 9);
    let mut q: Vec<f64> = all.iter().flat_map(|s| s.0.clone()).collect();
    let v: Vec<f64> = all.iter().flat_map(|s| s.1.clone()).collect();
    let mut out = vec![0.0; all.len() * nv];
    q[6 * nq + 3] = 0.9; // row 6's quaternion is no longer unit
    let e = robot
        .inverse_dynamics_batch(&q, &v, &v, &mut out)
        .unwrap_err()
        .to_string();
    assert!(e.contains("row 6") && e.contains("quaternion"), "{e}");
    q[6 * nq + 3] = all[6].0[3];
    q[5 * nq + 8] = f64::NAN;
    let e = robot
        .forward_dynamics_batch(&q, &v, &v, &mut out)
        .unwrap_err()
        .to_string();
    assert!(e.contains("row 5") && e.contains('q'), "{e}");
    let mut minv = vec![0.0; all.len() * nv * nv];
    let e = robot
        .mass_matrix_inverse_batch(&q, &mut minv)
        .unwrap_err()
        .to_string();
    assert!(e.contains("row 5") && e.contains('q'), "{e}");
    let e = robot
        .mass_matrix_batch(&q[..nq * 3 + 1], &mut out)
        .unwrap_err()
        .to_string();
    assert!(e.contains('q'), "{e}");
}

mod whole_body_ik {
    use super::biped;
    use robodyn::algorithms::inverse_kinematics::{IkOptions, IkStatus};
    use robodyn::floating::inverse_kinematics::{FloatingIkWorkspace, IkBase, IkTarget};
    use robodyn::{FloatingRobot, Pose};

    fn link(robot: &FloatingRobot, name: &str) -> Option<usize> {
        Some(robot.fixed_base().link_index("link", name).unwrap())
    }

    fn pose_at(robot: &FloatingRobot, q: &[f64], l: Option<usize>) -> Pose {
        robot.frame_pose(&mut robot.workspace(), q, l).unwrap()
    }

    /// The distances of `reached` from `target`: position (m) and rotation angle (rad).
    fn distance(reached: &Pose, target: &Pose) -> (f64, f64) {
        let r = target.rot * reached.rot.transpose();
        let angle = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0).acos();
        ((reached.trans - target.trans).norm(), angle)
    }

    fn within_limits(robot: &FloatingRobot, q: &[f64]) -> bool {
        let tree = robot.fixed_base();
        (0..robot.n()).all(|i| {
            let lim = &tree.joints()[i].limits;
            q[7 + i] >= lim.lower && q[7 + i] <= lim.upper
        })
    }

    /// Both feet at their poses of a random configuration and the trunk at a point: the base
    /// and the legs together reach them; the answer's frames are at their targets.
    #[test]
    fn feet_and_trunk_reach_their_targets_with_the_base_free() {
        let robot = biped();
        let opts = IkOptions {
            seed: 3,
            ..IkOptions::default()
        };
        let (foot_l, shank_r, trunk) = (
            link(&robot, "l_foot"),
            link(&robot, "r_shank"),
            link(&robot, "trunk"),
        );
        let mut iws = FloatingIkWorkspace::new(&robot);
        for seed in 0..5 {
            let goal = robot.random_configuration(Some(100 + seed));
            let point = Some([1.0, 1.0, 1.0, 0.0, 0.0, 0.0]);
            let targets = [
                IkTarget {
                    link: foot_l,
                    pose: pose_at(&robot, &goal, foot_l),
                    mask: None,
                },
                IkTarget {
                    link: shank_r,
                    pose: pose_at(&robot, &goal, shank_r),
                    mask: point,
                },
                IkTarget {
                    link: trunk,
                    pose: pose_at(&robot, &goal, trunk),
                    mask: point,
                },
            ];
            let st = robot
                .inverse_kinematics_into(&mut iws, &targets, None, IkBase::Free, &opts)
                .unwrap();
            assert!(st.success && st.residual <= 1e-10, "seed {seed}: {st:?}");
            let q = iws.q().to_vec();
            let quat_norm = q[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
            assert!(
                (quat_norm - 1.0).abs() < 1e-12,
                "unit quaternion, got {quat_norm}"
            );
            assert!(within_limits(&robot, &q));
            let (dp, dr) = distance(&pose_at(&robot, &q, foot_l), &targets[0].pose);
            assert!(
                dp < 1e-10 && dr < 1e-10,
                "left foot off by {dp} m, {dr} rad"
            );
            for t in &targets[1..] {
                let (dp, _) = distance(&pose_at(&robot, &q, t.link), &t.pose);
                assert!(dp < 1e-10, "point target off by {dp} m");
            }
        }
    }

    /// With the base held, the base stays at the start's pose bit for bit and the legs
    /// alone reach a target their joints can reach; one the legs cannot reach fails.
    #[test]
    fn a_held_base_stays_where_it_starts() {
        let robot = biped();
        let opts = IkOptions {
            seed: 5,
            max_restarts: 20,
            ..IkOptions::default()
        };
        let foot = link(&robot, "l_foot");
        let mut q0 = robot.random_configuration(Some(7));
        let mut goal = q0.clone();
        goal[7..10].copy_from_slice(&[0.4, -1.1, 0.02]);
        let target = [IkTarget {
            link: foot,
            pose: pose_at(&robot, &goal, foot),
            mask: None,
        }];
        q0[7..].iter_mut().for_each(|x| *x = 0.0);
        let mut iws = FloatingIkWorkspace::new(&robot);
        let st = robot
            .inverse_kinematics_into(&mut iws, &target, Some(&q0), IkBase::Fixed, &opts)
            .unwrap();
        assert!(st.success, "{st:?}");
        assert_eq!(&iws.q()[..7], &q0[..7]);
        let (dp, dr) = distance(&pose_at(&robot, iws.q(), foot), &target[0].pose);
        assert!(dp < 1e-10 && dr < 1e-10);
        // Two metres away: out of the leg's reach with the base held, within it when free.
        let mut far = target;
        far[0].pose.trans.x += 2.0;
        let held = robot
            .inverse_kinematics_into(&mut iws, &far, Some(&q0), IkBase::Fixed, &opts)
            .unwrap();
        assert!(!held.success && held.residual > 1.0, "{held:?}");
        assert_eq!(&iws.q()[..7], &q0[..7]);
        let free = robot
            .inverse_kinematics_into(&mut iws, &far, Some(&q0), IkBase::Free, &opts)
            .unwrap();
        assert!(free.success, "{free:?}");
    }

    #[test]
    fn batches_equal_the_single_solves_and_bad_input_is_named() {
        let robot = biped();
        let opts = IkOptions {
            seed: 9,
            ..IkOptions::default()
        };
        let (foot_l, shank_r) = (link(&robot, "l_foot"), link(&robot, "r_shank"));
        let rows = 5;
        let targets: Vec<IkTarget> = (0..rows)
            .flat_map(|k| {
                let goal = robot.random_configuration(Some(40 + k));
                [
                    IkTarget {
                        link: foot_l,
                        pose: pose_at(&robot, &goal, foot_l),
                        mask: None,
                    },
                    IkTarget {
                        link: shank_r,
                        pose: pose_at(&robot, &goal, shank_r),
                        mask: Some([1.0, 1.0, 1.0, 0.0, 0.0, 0.0]),
                    },
                ]
            })
            .collect();
        let nq = robot.nq();
        let mut q = vec![0.0; rows as usize * nq];
        let blank = IkStatus {
            success: false,
            iterations: 0,
            restarts: 0,
            residual: 0.0,
        };
        let mut status = vec![blank; rows as usize];
        robot
            .inverse_kinematics_batch(&targets, 2, None, IkBase::Free, &opts, &mut q, &mut status)
            .unwrap();
        let mut iws = FloatingIkWorkspace::new(&robot);
        for k in 0..rows as usize {
            let o = IkOptions {
                seed: opts.seed + k as u64,
                ..opts
            };
            let st = robot
                .inverse_kinematics_into(
                    &mut iws,
                    &targets[2 * k..2 * k + 2],
                    None,
                    IkBase::Free,
                    &o,
                )
                .unwrap();
            assert!(st.success);
            assert_eq!(st, status[k]);
            assert_eq!(iws.q(), &q[k * nq..(k + 1) * nq]);
        }
        // Bad input: no target, a negative weight, a start off the unit quaternion, rows
        // that do not divide the targets.
        let err = |r: robodyn::Result<IkStatus>| r.unwrap_err().to_string();
        let one = &targets[..1];
        let e = err(robot.inverse_kinematics_into(&mut iws, &[], None, IkBase::Free, &opts));
        assert!(e.contains("targets"), "{e}");
        let mut bad = one.to_vec();
        bad[0].mask = Some([1.0, -1.0, 1.0, 1.0, 1.0, 1.0]);
        let e = err(robot.inverse_kinematics_into(&mut iws, &bad, None, IkBase::Free, &opts));
        assert!(e.contains("targets[0].mask"), "{e}");
        let mut q0 = robot.neutral();
        q0[6] = 2.0;
        let e = err(robot.inverse_kinematics_into(&mut iws, one, Some(&q0), IkBase::Free, &opts));
        assert!(e.contains("q0") && e.contains("root_joint"), "{e}");
        let e = robot
            .inverse_kinematics_batch(
                &targets[..3],
                2,
                None,
                IkBase::Free,
                &opts,
                &mut q,
                &mut status,
            )
            .unwrap_err()
            .to_string();
        assert!(e.contains("targets"), "{e}");
    }
}

/// A lone floating body (a quadrotor's frame, no joints): H is its spatial inertia in the
/// free joint's order, [m·1, −[h]ₓ; [h]ₓ, I_o], in one call and in batches.
#[test]
fn a_lone_body_has_its_spatial_inertia_as_mass_matrix() {
    let urdf = r#"<robot name="body"><link name="frame"><inertial><origin xyz="0.1 -0.2 0.05"/>
      <mass value="2"/><inertia ixx="0.3" ixy="0.01" ixz="0" iyy="0.4" iyz="0" izz="0.5"/></inertial></link></robot>"#;
    let robot = FloatingRobot::new(Robot::from_urdf_string(urdf, None).unwrap()).unwrap();
    assert_eq!((robot.n(), robot.nv()), (0, 6));
    let q = robot.random_configuration(Some(1));
    let h = robot.mass_matrix(&q).unwrap();
    let (c, m) = ([0.1, -0.2, 0.05], 2.0);
    for i in 0..3 {
        assert_eq!(h[(i, i)], m);
    }
    // −[h]ₓ with h = m·c: entry (0, 4) is −(−h_z) = m·c_z, entry (1, 3) = −h_z.
    assert!((h[(0, 4)] - m * c[2]).abs() < 1e-15 && (h[(1, 3)] + m * c[2]).abs() < 1e-15);
    assert!((h[(3, 3)] - (0.3 + m * (c[1] * c[1] + c[2] * c[2]))).abs() < 1e-12);
    let mut batch = vec![0.0; 5 * 36];
    robot.mass_matrix_rows(&q.repeat(5), &mut batch).unwrap();
    for row in batch.chunks_exact(36) {
        assert_eq!(row, h.transpose().as_slice());
    }
}
