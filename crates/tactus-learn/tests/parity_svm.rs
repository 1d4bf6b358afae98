//! Parity with scikit-learn 1.9.1's `SVC` (LIBSVM's C-SVC; tests/fixtures/svc_rbf.json, written
//! by bench/peers/sklearn_svc_fixture.py): on 80 standardised training rows with noisy labels and
//! three (C, gamma) settings, [`RbfSvm`] has the same number of support vectors, the same
//! predicted classes on the training and test rows, and decision values within 2e-3 of
//! scikit-learn's at the default stopping tolerance 1e-3 (both solvers stop somewhere inside that
//! gap; 5e-4 to 7e-4 apart in fact), within 1e-6 at tolerance 1e-10 (the same optimum; 8e-11
//! apart).
use serde::Deserialize;
use tactus_learn::rows::RowMatrix;
use tactus_learn::svm::{RbfSvm, RbfSvmParams};

#[derive(Deserialize)]
struct Fixture {
    sklearn_version: String,
    x_train: Vec<Vec<f64>>,
    y_train: Vec<u8>,
    x_test: Vec<Vec<f64>>,
    runs: Vec<Run>,
}

#[derive(Deserialize)]
struct Run {
    c: f64,
    gamma: f64,
    tol: f64,
    n_support: usize,
    train_decision: Vec<f64>,
    train_predicted: Vec<u8>,
    test_decision: Vec<f64>,
    test_predicted: Vec<u8>,
}

fn matrix(rows: &[Vec<f64>]) -> RowMatrix {
    RowMatrix::new(rows.len(), rows[0].len(), rows.concat()).unwrap()
}

fn check(what: &str, ours: &[f64], theirs: &[f64], predicted: &[u8], tol: f64) -> f64 {
    assert_eq!(ours.len(), theirs.len(), "{what}");
    let mut worst: f64 = 0.0;
    for (i, ((a, b), &p)) in ours.iter().zip(theirs).zip(predicted).enumerate() {
        worst = worst.max((a - b).abs());

        assert_eq!(u8::from(*a > 0.0), p, "{what} row {i}: predicted class");
    }
    assert!(worst <= tol, "{what}: largest difference {worst}");
    worst
}

#[test]
fn rbf_svc_matches_scikit_learn() {
    let fx: Fixture =
        serde_json::from_str(include_str!("fixtures/svc_rbf.json")).expect("fixture parses");
    assert_eq!(fx.sklearn_version, "1.9.1");
    let (train, test) = (matrix(&fx.x_train), matrix(&fx.x_test));
    let y: Vec<bool> = fx.y_train.iter().map(|&v| v == 1).collect();
    assert_eq!(fx.runs.len(), 4);
    for run in &fx.runs {
        let params = RbfSvmParams {
            c: run.c,
            gamma: run.gamma,
            seed: 0,
            tolerance: run.tol,
        };
        let tol = if run.tol < 1e-6 { 1e-6 } else { 2e-3 };
        let m = RbfSvm::fit_binary(&params, &train, &y).unwrap();
        let what = format!("C = {}, gamma = {}, tol = {}", run.c, run.gamma, run.tol);
        assert_eq!(m.n_support(), run.n_support, "{what}: support vectors");
        let a = check(
            &format!("{what}, training rows"),
            &m.decision_values(&train).unwrap(),
            &run.train_decision,
            &run.train_predicted,
            tol,
        );
        let b = check(
            &format!("{what}, test rows"),
            &m.decision_values(&test).unwrap(),
            &run.test_decision,
            &run.test_predicted,
            tol,
        );
        eprintln!("{what}: largest decision-value difference {:.1e}", a.max(b));
    }
}
