//! Parity with MiniSom 2.3.6 (tests/fixtures/som_minisom.json, written by
//! bench/peers/minisom_fixture.py): from the same initial weights, a 5 x 4 Gaussian map trained
//! in sequential order for 251 steps and for 7 passes ends with the same weights (1e-6), the
//! same winner for every sample, and the same quantisation and topographic errors (1e-6).
use tactus_learn::rows::RowMatrix;

#[path = "support/som_fixture.rs"]
mod som_fixture;

use som_fixture::{Fixture, Run, fixture};

const TOL: f64 = 1e-6;

fn check_run(fx: &Fixture, run: &Run) {
    let what = if run.use_epochs {
        "epochs"
    } else {
        "iterations"
    };
    let data = fx.data();
    let fit = fx.som(run).fit(&data).unwrap();

    let theirs = RowMatrix::from_rows(&run.final_weights).unwrap();
    assert_eq!(
        (fit.weights().n_rows(), fit.weights().n_cols()),
        (theirs.n_rows(), theirs.n_cols())
    );
    let worst = fit
        .weights()
        .as_slice()
        .iter()
        .zip(theirs.as_slice())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < TOL, "{what}: final weights differ by {worst:e}");
    // Training must have moved the map, or the comparison above proves little.
    let initial = RowMatrix::from_rows(&fx.initial_weights).unwrap();
    let moved = initial
        .as_slice()
        .iter()
        .zip(theirs.as_slice())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(moved > 0.5, "{what}: MiniSom barely trained ({moved})");

    assert_eq!(fit.winners(&data).unwrap(), run.winners, "{what}: winners");
    let qe = fit.quantization_error(&data).unwrap();
    assert!(
        (qe - run.quantization_error).abs() < TOL,
        "{what}: quantisation error {qe} vs MiniSom {}",
        run.quantization_error
    );
    let te = fit.topographic_error(&data).unwrap();
    assert!(
        (te - run.topographic_error).abs() < TOL,
        "{what}: topographic error {te} vs MiniSom {}",
        run.topographic_error
    );
    eprintln!(
        "{what} (MiniSom {}): weights within {worst:e}, qe {qe} vs {}, te {te} vs {}",
        fx.minisom_version, run.quantization_error, run.topographic_error
    );
}

#[test]
fn sequential_steps_match_minisom() {
    let fx = fixture();
    assert!(
        fx.iterations.topographic_error > 0.0,
        "a zero error tests less"
    );
    check_run(&fx, &fx.iterations);
}

#[test]
fn sequential_passes_match_minisom() {
    let fx = fixture();
    check_run(&fx, &fx.epochs);
}
