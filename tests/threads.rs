//! The worker threads of the batches: the count is settable, one thread runs on the
//! calling thread, and results are bitwise identical for every count (and without the
//! `parallel` feature). One test only: the thread count is per process.

mod common;

use common::{rng, test_robots, uniform};
use robodyn::{batch, threads};

#[test]
fn thread_count_is_settable_and_does_not_change_results() {
    assert!(threads::set_num_threads(0).is_err());
    let mut r = rng(5);
    for robot in test_robots() {
        let n = robot.n();
        let rows = 999;
        let q = uniform(&mut r, rows * n, -2.0, 2.0);
        let qd = uniform(&mut r, rows * n, -2.0, 2.0);
        let x = uniform(&mut r, rows * n, -2.0, 2.0);
        let run = |count: usize| {
            threads::set_num_threads(count).unwrap();
            let expected = if cfg!(feature = "parallel") { count } else { 1 };
            assert_eq!(threads::num_threads().unwrap(), expected);
            let mut tau = vec![0.0; rows * n];
            let mut h = vec![0.0; rows * n * n];
            let mut qdd = vec![0.0; rows * n];
            batch::inverse_dynamics_batch(&robot, &q, &qd, &x, &mut tau).unwrap();
            batch::mass_matrix_batch(&robot, &q, &mut h).unwrap();
            batch::forward_dynamics_batch(&robot, &q, &qd, &x, &mut qdd).unwrap();
            [tau, h, qdd].map(|v| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
        };
        let one = run(1);
        for count in [2, 3, 8] {
            assert!(
                one == run(count),
                "{}: {count} threads differ from one",
                robot.name()
            );
        }
    }
}
