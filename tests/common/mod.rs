//! Shared helpers for the integration tests: random robots and states, finite differences.
#![allow(dead_code)]

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use robodyn::{Inertia, JointKind, Pose, Robot, RobotBuilder};

pub fn rng(seed: u64) -> StdRng {
    StdRng::seed_from_u64(seed)
}

pub fn uniform(r: &mut StdRng, n: usize, lo: f64, hi: f64) -> Vec<f64> {
    (0..n).map(|_| r.random_range(lo..hi)).collect()
}

fn random_unit(r: &mut StdRng) -> [f64; 3] {
    loop {
        let v = Vector3::new(
            r.random_range(-1.0..1.0),
            r.random_range(-1.0..1.0),
            r.random_range(-1.0..1.0),
        );
        if v.norm() > 0.2 {
            let v = v.normalize();
            return [v.x, v.y, v.z];
        }
    }
}

fn random_pose(r: &mut StdRng) -> Pose {
    let axis = Vector3::from(random_unit(r));
    let rot = Pose::rotation(&axis, r.random_range(-3.0..3.0));
    rot * Pose::translation(
        r.random_range(-0.5..0.5),
        r.random_range(-0.5..0.5),
        r.random_range(-0.5..0.5),
    )
}

fn random_inertia(r: &mut StdRng) -> Inertia {
    let m = r.random_range(0.5..3.0);
    let a = Matrix3::from_fn(|_, _| r.random_range(-0.3..0.3));
    let i = a * a.transpose() + Matrix3::identity() * 0.05;
    Inertia::from_com(
        m,
        Vector3::new(
            r.random_range(-0.3..0.3),
            r.random_range(-0.3..0.3),
            r.random_range(-0.3..0.3),
        ),
        i,
    )
}

/// A random tree of `n` joints in depth-first order, mixing revolute and prismatic joints
/// with general and axis-aligned axes, motor inertia on some joints, and a tool link.
pub fn random_tree(seed: u64, n: usize, branching: bool) -> Robot {
    let mut r = rng(seed);
    let mut b = RobotBuilder::new("random");
    let mut path: Vec<usize> = Vec::new();
    for i in 0..n {
        let parent = if i == 0 {
            None
        } else if branching && r.random_bool(0.4) {
            let k = r.random_range(0..path.len());
            path.truncate(k + 1);
            Some(path[k])
        } else {
            path.last().copied()
        };
        path.push(add_random_joint(&mut b, &mut r, i, parent));
    }
    b.set_gravity([0.3, -1.0, -9.81]).unwrap();
    b.build().unwrap()
}

/// A tree of random joints (as in [`random_tree`]) with the given parents, joint i's
/// parent before it.
pub fn tree_with_parents(seed: u64, parents: &[Option<usize>]) -> Robot {
    let mut r = rng(seed);
    let mut b = RobotBuilder::new("tree");
    let mut ids = Vec::new();
    for (i, p) in parents.iter().enumerate() {
        let parent = p.map(|p| ids[p]);
        ids.push(add_random_joint(&mut b, &mut r, i, parent));
    }
    b.set_gravity([0.3, -1.0, -9.81]).unwrap();
    b.build().unwrap()
}

/// Joint `j{i}` of random kind, axis, placement and inertia (motor inertia on some), with
/// a massless link `l{i}` after it; returns the joint's id.
fn add_random_joint(
    b: &mut RobotBuilder,
    r: &mut StdRng,
    i: usize,
    parent: Option<usize>,
) -> usize {
    let kind = if r.random_bool(0.25) {
        JointKind::Prismatic
    } else {
        JointKind::Revolute
    };
    let axis = match r.random_range(0..4) {
        0 => [1.0, 0.0, 0.0],
        1 => [0.0, 1.0, 0.0],
        2 => [0.0, 0.0, 1.0],
        _ => random_unit(r),
    };
    let j = b
        .add_joint(
            &format!("j{i}"),
            parent,
            kind,
            axis,
            random_pose(r),
            random_inertia(r),
        )
        .unwrap();
    if r.random_bool(0.5) {
        let jm = r.random_range(0.0..0.01);
        let g = r.random_range(-50.0..50.0);
        b.set_motor(j, jm, g).unwrap();
    }
    b.add_link(&format!("l{i}"), Some(j), random_pose(r), Inertia::ZERO)
        .unwrap();
    j
}

pub struct State {
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
}

pub fn random_state(r: &mut StdRng, n: usize) -> State {
    State {
        q: uniform(r, n, -3.0, 3.0),
        qd: uniform(r, n, -2.0, 2.0),
        qdd: uniform(r, n, -2.0, 2.0),
    }
}

/// |a − b| ≤ rtol·max(1, |b|) elementwise, with a message naming `what`.
pub fn assert_close(a: &DMatrix<f64>, b: &DMatrix<f64>, rtol: f64, what: &str) {
    assert_eq!(a.shape(), b.shape(), "{what}: shapes differ");
    let scale = b.amax().max(1.0);
    let err = (a - b).amax();
    assert!(
        err <= rtol * scale,
        "{what}: max error {err:.3e} > {rtol:.1e}·{scale:.3e}\n a = {a:.6}\n b = {b:.6}"
    );
}

pub fn assert_close_v(a: &DVector<f64>, b: &DVector<f64>, rtol: f64, what: &str) {
    let am = DMatrix::from_column_slice(a.len(), 1, a.as_slice());
    let bm = DMatrix::from_column_slice(b.len(), 1, b.as_slice());
    assert_close(&am, &bm, rtol, what);
}

pub fn shifted(q: &[f64], dir: &[f64], h: f64) -> Vec<f64> {
    q.iter().zip(dir).map(|(a, b)| a + h * b).collect()
}

pub fn unit(n: usize, j: usize) -> Vec<f64> {
    let mut e = vec![0.0; n];
    e[j] = 1.0;
    e
}

/// The robots every dynamics identity is checked on.
pub fn test_robots() -> Vec<Robot> {
    vec![
        robodyn::models::two_link(1.3, 0.7, 0.9, 0.6, [0.01, 0.02]).unwrap(),
        robodyn::models::puma560(),
        robodyn::models::stanford(),
        robodyn::models::panda(),
        robodyn::models::cart_pendulum(2.0, 0.5, 0.8).unwrap(),
        robodyn::models::double_pendulum(1.0, 2.0, 0.5, 0.7).unwrap(),
        random_tree(1, 7, false),
        random_tree(2, 9, true),
        random_tree(3, 12, true),
    ]
}
