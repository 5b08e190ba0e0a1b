//! The public row drivers of `robodyn::batch` (what the Python bindings build their batch
//! loops from): results per row and the failing row's index.

use robodyn::algorithms::rnea::rnea;
use robodyn::{batch, models, Error};

/// Row k of the test input: distinct, moderate angles.
fn q_rows(rows: usize, n: usize) -> Vec<f64> {
    (0..rows * n).map(|i| (i as f64 * 0.37).sin()).collect()
}

#[test]
fn run_rows_fills_every_row_with_its_own_result_serial_and_parallel() {
    let puma = models::puma560();
    let n = puma.n();
    // 10 rows run on one thread, 300 rows in parallel.
    for rows in [10, 300] {
        let q = q_rows(rows, n);
        let mut out = vec![f64::NAN; rows * n];
        batch::run_rows(&puma, rows, n, &mut out, &|ws, k, row| {
            let zero = [0.0; 6];
            let tau = rnea(&puma, ws, &q[k * n..(k + 1) * n], &zero, &zero, None)?;
            row.copy_from_slice(tau.as_slice());
            Ok(())
        })
        .unwrap();
        for k in [0, rows / 2, rows - 1] {
            let g = puma.gravity_torques(&q[k * n..(k + 1) * n]).unwrap();
            for i in 0..n {
                assert!((out[k * n + i] - g[i]).abs() < 1e-12, "row {k}, joint {i}");
            }
        }
    }
}

#[test]
fn run_rows_reports_the_failing_row() {
    let puma = models::puma560();
    let n = puma.n();
    for rows in [10, 300] {
        let bad = rows - 3;
        let mut out = vec![0.0; rows * n];
        let err = batch::run_rows(&puma, rows, n, &mut out, &|_, k, row| {
            if k == bad {
                return Err(Error::invalid("q", "a good row", format!("row {k}")));
            }
            row.fill(k as f64);
            Ok(())
        })
        .unwrap_err();
        assert_eq!(err.0, bad);
        assert!(
            err.1.to_string().contains("q: expected a good row"),
            "{}",
            err.1
        );
    }
}

/// Rows k..k+4 of a row-major array of rows of n.
fn four_rows_of(x: &[f64], n: usize, k: usize) -> [&[f64]; batch::LANES] {
    batch::four_rows(|j| &x[j * n..(j + 1) * n], k)
}

#[test]
fn run_in_lanes_with_the_four_state_kernel_equals_the_batch_function() {
    let puma = models::puma560();
    let n = puma.n();
    let rows = 4 * 5 + 3; // five groups of four and three rows left over
    let q = q_rows(rows, n);
    let qd: Vec<f64> = q.iter().map(|x| 0.5 * x).collect();
    let qdd = vec![0.2; rows * n];
    let row = |x: &[f64], k: usize| x[k * n..(k + 1) * n].to_vec();
    let mut expected = vec![0.0; rows * n];
    batch::inverse_dynamics_batch(&puma, &q, &qd, &qdd, &mut expected).unwrap();
    let mut out = vec![f64::NAN; rows * n];
    batch::run_in_lanes(
        &puma,
        rows,
        n,
        &mut out,
        &|ws, k, o| {
            let t = rnea(&puma, ws, &row(&q, k), &row(&qd, k), &row(&qdd, k), None)?;
            o.copy_from_slice(t.as_slice());
            Ok(())
        },
        &|lw, _, k, o| {
            batch::inverse_dynamics4(
                &puma,
                lw,
                k,
                four_rows_of(&q, n, k),
                four_rows_of(&qd, n, k),
                four_rows_of(&qdd, n, k),
                o,
            )
        },
    )
    .unwrap();
    for (i, (a, b)) in out.iter().zip(&expected).enumerate() {
        assert!((a - b).abs() < 1e-12, "entry {i}: {a} vs {b}");
    }
}

#[test]
fn check_finite_names_the_argument_and_the_first_bad_entry() {
    let e = robodyn::check_finite("qd", &[0.0, 1.0, f64::INFINITY, f64::NAN]).unwrap_err();
    assert_eq!(
        e,
        Error::NonFinite {
            argument: "qd".into(),
            index: 2,
            value: f64::INFINITY
        }
    );
}
