//! An invalid `ROBODYN_NUM_THREADS` is an error of every batch entry point, the public row
//! drivers included (a test binary of its own: the variable is read once per process).

use robodyn::{batch, models, threads};

#[test]
fn an_invalid_thread_count_is_an_error_of_the_row_drivers_too() {
    std::env::set_var(threads::ENV_VAR, "lots");
    let puma = models::puma560();
    let n = puma.n();
    let q = vec![0.1; 100 * n];
    let mut out = vec![0.0; 100 * n];
    let named = |e: &robodyn::Error| {
        let m = e.to_string();
        assert!(
            m.contains("ROBODYN_NUM_THREADS") && m.contains("\"lots\""),
            "{m}"
        );
    };
    // The row drivers: a small batch (on the calling thread) and a large one.
    for rows in [3, 100] {
        let (q, out) = (&q[..rows * n], &mut out[..rows * n]);
        let (row, e) = batch::inverse_dynamics_rows(&puma, q, q, q, out).unwrap_err();
        assert_eq!(row, 0);
        named(&e);
        let (_, e) = batch::run_rows(&puma, rows, n, out, &|_, _, _| Ok(())).unwrap_err();
        named(&e);
    }
    let (_, e) = batch::mass_matrix_rows(&puma, &q[..n], &mut vec![0.0; n * n]).unwrap_err();
    named(&e);
    // The batch functions, as before.
    named(&batch::gravity_torques_batch(&puma, &q, &mut out).unwrap_err());
    // set_num_threads overrides the variable.
    threads::set_num_threads(1).unwrap();
    batch::inverse_dynamics_rows(&puma, &q, &q, &q, &mut out).unwrap();
}
