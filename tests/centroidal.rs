//! Centre of mass and centroidal momentum: against finite differences, against the momentum
//! summed body by body from the Lagrangian formulation's centre-of-mass Jacobians (Asada &
//! Slotine 1986), and against each other (the linear rows of A_g are M·J_c).

mod common;

use common::{random_state, rng, shifted, test_robots};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use robodyn::algorithms::forward_kinematics::joint_poses;
use robodyn::{Robot, Workspace};

fn close(a: &DMatrix<f64>, b: &DMatrix<f64>, tol: f64, what: &str) {
    let scale = b.amax().max(1.0);
    let err = (a - b).amax();
    assert!(
        err <= tol * scale,
        "{what}: error {err:.3e}\n{a:.6}\n{b:.6}"
    );
}

fn mass(robot: &Robot) -> f64 {
    robot.joints().iter().map(|j| j.inertia.mass).sum()
}

/// [p; L about c] summed over the bodies: p = Σ mᵢċᵢ, L = Σ Īᵢωᵢ + mᵢ(cᵢ − c) × ċᵢ.
fn momentum_by_bodies(robot: &Robot, q: &[f64], qd: &[f64]) -> DVector<f64> {
    let mut ws = Workspace::new(robot);
    let poses = joint_poses(robot, &mut ws, q).unwrap().to_vec();
    let jacobians = robot.com_jacobians(q).unwrap();
    let qd = DVector::from_column_slice(qd);
    let c = robot.center_of_mass(q).unwrap();
    let (mut p, mut l) = (Vector3::zeros(), Vector3::zeros());
    for (i, joint) in robot.joints().iter().enumerate() {
        // A massless body may still have rotational inertia (Corke's Puma 560 link 1).
        let m = joint.inertia.mass;
        let local = joint.inertia.com();
        let skew = |v: &Vector3<f64>| v.cross_matrix();
        // The inertia about the centre of mass, in the joint's axes, then in the base's.
        let about_com = joint.inertia.io - m * skew(&local).transpose() * skew(&local);
        let rot: Matrix3<f64> = poses[i].rot.into();
        let about_com = rot * about_com * rot.transpose();
        let ci = rot * local + poses[i].trans;
        let twist = &jacobians[i] * &qd;
        let (c_dot, w) = (
            twist.fixed_rows::<3>(0).into_owned(),
            twist.fixed_rows::<3>(3).into_owned(),
        );
        p += c_dot * m;
        l += about_com * w + (ci - c).cross(&c_dot) * m;
    }
    DVector::from_iterator(6, p.iter().chain(l.iter()).copied())
}

#[test]
fn centroidal_quantities_agree_with_differences_and_the_bodies_momenta() {
    for (k, robot) in test_robots().iter().enumerate() {
        let n = robot.n();
        let what = format!("robot {k} ({})", robot.name());
        let mut r = rng(40 + k as u64);
        let s = random_state(&mut r, n);
        let total = mass(robot);
        // J_c = ∂c/∂q by central differences.
        let jc = robot.com_jacobian(&s.q).unwrap();
        let eps = 1e-6;
        let fd = DMatrix::from_fn(3, n, |row, j| {
            let e = common::unit(n, j);
            let plus = robot.center_of_mass(&shifted(&s.q, &e, eps)).unwrap();
            let minus = robot.center_of_mass(&shifted(&s.q, &e, -eps)).unwrap();
            (plus[row] - minus[row]) / (2.0 * eps)
        });
        close(&jc, &fd, 1e-7, &format!("{what}: J_c"));
        // A_g: linear rows M·J_c; A_g q̇ the bodies' momentum about c.
        let ag = robot.centroidal_momentum_matrix(&s.q).unwrap();
        close(
            &ag.rows(0, 3).into_owned(),
            &(&jc * total),
            1e-12,
            &format!("{what}: A_g linear"),
        );
        let hg = robot.centroidal_momentum(&s.q, &s.qd).unwrap();
        let by_bodies = momentum_by_bodies(robot, &s.q, &s.qd);
        let hg = DMatrix::from_column_slice(6, 1, hg.as_slice());
        close(
            &hg,
            &DMatrix::from_column_slice(6, 1, by_bodies.as_slice()),
            1e-12,
            &format!("{what}: h_g"),
        );
        // Ȧ_g = d/dt A_g(q + t q̇) at t = 0, by central differences.
        let ag_dot = robot.centroidal_momentum_matrix_dot(&s.q, &s.qd).unwrap();
        let plus = robot
            .centroidal_momentum_matrix(&shifted(&s.q, &s.qd, eps))
            .unwrap();
        let minus = robot
            .centroidal_momentum_matrix(&shifted(&s.q, &s.qd, -eps))
            .unwrap();
        close(
            &ag_dot,
            &((plus - minus) / (2.0 * eps)),
            1e-6,
            &format!("{what}: Ȧ_g"),
        );
    }
}

#[test]
fn a_robot_without_mass_on_its_joints_has_no_centre_of_mass() {
    let link = robodyn::DHLink::revolute(1.0, 0.0, 0.0, 0.0);
    let robot = Robot::from_dh("massless", &[link], robodyn::DhConvention::Standard).unwrap();
    let e = robot.center_of_mass(&[0.3]).unwrap_err().to_string();
    assert!(
        e.contains("robot: expected bodies with mass") && e.contains("0 kg"),
        "{e}"
    );
    assert!(robot.centroidal_momentum_matrix(&[0.3]).is_err());
    let e = robot.com_jacobian(&[0.3, 0.1]).unwrap_err().to_string();
    assert!(e.contains("q"), "{e}");
}

#[test]
fn the_two_link_arms_centre_of_mass_is_its_closed_form() {
    // Links of 1.3 and 0.7 kg, 0.9 and 0.6 m, each centre of mass at its link's middle.
    let (m1, m2, l1, l2) = (1.3, 0.7, 0.9, 0.6);
    let arm = robodyn::models::two_link(m1, m2, l1, l2, [0.0, 0.0]).unwrap();
    let q = [0.4, -0.9];
    let c = arm.center_of_mass(&q).unwrap();
    let p1 = Vector3::new(q[0].cos(), q[0].sin(), 0.0);
    let p12 = Vector3::new((q[0] + q[1]).cos(), (q[0] + q[1]).sin(), 0.0);
    let (c1, c2) = (p1 * (l1 / 2.0), p1 * l1 + p12 * (l2 / 2.0));
    let expected = (c1 * m1 + c2 * m2) / (m1 + m2);
    assert!((c - expected).amax() < 1e-14, "{c} vs {expected}");
}
