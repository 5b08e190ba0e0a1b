//! The public row drivers of `robodyn::batch` (what the Python bindings build their batch
//! loops from): results per row against the one-state kernels and the failing row's index.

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

#[test]
fn the_rows_drivers_equal_the_one_state_kernels_row_by_row() {
    let puma = models::puma560();
    let n = puma.n();
    let rows = 4 * 5 + 3; // five groups of four and three rows left over
    let q = q_rows(rows, n);
    let qd: Vec<f64> = q.iter().map(|x| 0.5 * x).collect();
    let qdd: Vec<f64> = q.iter().map(|x| 0.2 - x).collect();
    let row = |x: &[f64], k: usize| x[k * n..(k + 1) * n].to_vec();
    let mut tau = vec![f64::NAN; rows * n];
    batch::inverse_dynamics_rows(&puma, &q, &qd, &qdd, &mut tau).unwrap();
    let mut h = vec![f64::NAN; rows * n * n];
    batch::mass_matrix_rows(&puma, &q, &mut h).unwrap();
    let mut qdd_back = vec![f64::NAN; rows * n];
    batch::forward_dynamics_rows(&puma, &q, &qd, &tau, &mut qdd_back).unwrap();
    let mut ws = robodyn::Workspace::new(&puma);
    for k in 0..rows {
        let t = rnea(
            &puma,
            &mut ws,
            &row(&q, k),
            &row(&qd, k),
            &row(&qdd, k),
            None,
        )
        .unwrap();
        for i in 0..n {
            let a = tau[k * n + i];
            assert!(
                (a - t[i]).abs() < 1e-12,
                "tau row {k} entry {i}: {a} vs {}",
                t[i]
            );
            let b = qdd_back[k * n + i];
            assert!(
                (b - qdd[k * n + i]).abs() < 1e-9,
                "qdd row {k} entry {i}: {b}"
            );
        }
        let hk = robodyn::algorithms::crba::crba(&puma, &mut ws, &row(&q, k)).unwrap();
        for (i, x) in hk.iter().enumerate() {
            let a = h[k * n * n + i];
            assert!((a - x).abs() < 1e-12, "H row {k} entry {i}: {a} vs {x}");
        }
    }
}

#[test]
fn the_rows_drivers_report_the_failing_row_of_their_arrays() {
    let puma = models::puma560();
    let n = puma.n();
    let rows = 11;
    let mut q = q_rows(rows, n);
    q[6 * n + 2] = f64::NAN; // in the second group of four
    let zeros = vec![0.0; rows * n];
    let mut out = vec![0.0; rows * n];
    let (k, e) = batch::inverse_dynamics_rows(&puma, &q, &zeros, &zeros, &mut out).unwrap_err();
    assert_eq!(k, 6);
    assert!(matches!(e, Error::NonFinite { index: 2, .. }), "{e}");
    let mut h = vec![0.0; rows * n * n];
    let (k, _) = batch::mass_matrix_rows(&puma, &q, &mut h).unwrap_err();
    assert_eq!(k, 6);
    // A q of the wrong length is refused rather than read past its end.
    let (k, e) =
        batch::forward_dynamics_rows(&puma, &q[..n], &zeros, &zeros, &mut out).unwrap_err();
    assert_eq!(k, 0);
    assert!(matches!(e, Error::Shape { .. }), "{e}");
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

/// A row whose result overflows (finite inputs, non-finite output) is reported by its
/// number, with the driver's output and the input of largest magnitude in that row, on the
/// parallel path (70 rows) and on the calling thread (11 rows).
#[test]
fn the_rows_drivers_report_an_overflowing_row_by_its_number_and_input() {
    use robodyn::algorithms::linearize::StepMethod;
    use robodyn::algorithms::regressor::regressor_rows;
    use robodyn::ParameterLayout;
    let puma = models::puma560();
    let n = puma.n();
    let expect = |r: Result<(), batch::RowError>, row: usize, output: &str, input: &str| {
        let (k, e) = r.expect_err(output);
        let msg = e.to_string();
        assert_eq!(k, row, "{msg}");
        assert!(matches!(e, Error::Overflow { .. }), "{msg}");
        assert!(
            msg.starts_with(&format!("{output}: the result overflowed")),
            "{msg}"
        );
        assert!(
            msg.contains(&format!("is {input} (")),
            "{msg} should name {input}"
        );
    };
    for (rows, bad) in [(70, 37), (11, 6)] {
        let q = q_rows(rows, n);
        let z = vec![0.0; rows * n];
        let mut fast = z.clone();
        fast[bad * n..(bad + 1) * n].fill(1e200);
        let mut tau = z.clone();
        for (i, t) in tau[bad * n..(bad + 1) * n].iter_mut().enumerate() {
            *t = if i % 2 == 0 { 1e308 } else { -1e308 };
        }
        let mut out = vec![0.0; rows * 6 * n * n.max(10) * 2];
        let o = |per: usize| rows * per;
        expect(
            batch::inverse_dynamics_rows(&puma, &q, &fast, &z, &mut out[..o(n)]),
            bad,
            "inverse_dynamics",
            "qd",
        );
        expect(
            batch::forward_dynamics_rows(&puma, &q, &z, &tau, &mut out[..o(n)]),
            bad,
            "forward_dynamics",
            "tau",
        );
        expect(
            batch::inverse_dynamics_derivatives_rows(
                &puma,
                &q,
                &fast,
                &z,
                false,
                &mut out[..o(2 * n * n)],
            ),
            bad,
            "inverse_dynamics_derivatives",
            "qd",
        );
        expect(
            batch::forward_dynamics_derivatives_rows(
                &puma,
                &q,
                &fast,
                &z,
                false,
                &mut out[..o(3 * n * n)],
            ),
            bad,
            "forward_dynamics_derivatives",
            "qd",
        );
        expect(
            batch::linearize_rows(&puma, &q, &fast, &z, None, false, &mut out[..o(6 * n * n)]),
            bad,
            "linearize",
            "qd",
        );
        let step = Some((0.01, StepMethod::SemiImplicitEuler));
        expect(
            batch::linearize_rows(&puma, &q, &fast, &z, step, false, &mut out[..o(6 * n * n)]),
            bad,
            "step_derivatives",
            "qd",
        );
        let p = ParameterLayout::STANDARD.count(n);
        expect(
            regressor_rows(
                &puma,
                &q,
                &fast,
                &z,
                ParameterLayout::STANDARD,
                &mut out[..o(n * p)],
            ),
            bad,
            "regressor",
            "qd",
        );
        // The Stanford arm's third joint slides: 1.7e308 m out, m·d² overflows H and the
        // weight's moment about the shoulder overflows G.
        let stanford = models::stanford();
        let mut far = q_rows(rows, n);
        far[bad * n + 2] = 1.7e308;
        expect(
            batch::mass_matrix_rows(&stanford, &far, &mut out[..o(n * n)]),
            bad,
            "mass_matrix",
            "q",
        );
        expect(
            batch::gravity_torques_rows(&stanford, &far, &mut out[..o(n)]),
            bad,
            "gravity_torques",
            "q",
        );
        // The rows before and after the bad one are unaffected.
        far[bad * n + 2] = 0.3;
        batch::mass_matrix_rows(&stanford, &far, &mut out[..o(n * n)]).unwrap();
    }
}

#[test]
fn in_stretches_reports_progress_and_the_row_of_an_error_in_the_whole_batch() {
    let puma = models::puma560();
    let n = puma.n();
    let rows = 700;
    let mut q = q_rows(rows, n);
    let mut out = vec![f64::NAN; rows * n];
    let mut done = Vec::new();
    let mut monitor = |k: usize, all: usize| {
        done.push((k, all));
        Ok(())
    };
    batch::in_stretches(rows, n, &mut out, 300, Some(&mut monitor), |start, m, o| {
        batch::gravity_torques_rows(&puma, &q[start * n..(start + m) * n], o)
    })
    .unwrap();
    assert_eq!(done, [(300, 700), (600, 700)]);
    let mut whole = vec![0.0; rows * n];
    batch::gravity_torques_batch(&puma, &q, &mut whole).unwrap();
    assert_eq!(out, whole);
    // A non-finite q in row 645 (the third stretch, its row 45) is reported as row 645.
    q[645 * n + 2] = f64::NAN;
    let e = batch::in_stretches(rows, n, &mut out, 300, None, |start, m, o| {
        batch::gravity_torques_rows(&puma, &q[start * n..(start + m) * n], o)
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("in row 645: q"), "{e}");
    // A wrong output length is refused before any row runs.
    let e = batch::in_stretches(rows, n, &mut out[..10], 300, None, |_, _, _| Ok(())).unwrap_err();
    assert!(e.to_string().contains("700 rows of 6 values"), "{e}");
}
