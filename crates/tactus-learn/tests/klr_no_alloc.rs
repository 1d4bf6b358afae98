//! KLR's Newton loop allocates nothing: a fit's allocations do not grow with its iterations.
use nalgebra::DMatrix;
use tactus_learn::kernels::{ProductKernel, gram};
use tactus_learn::klr::{Klr, KlrParams, KlrWorkspace};
use tactus_learn::rows::RowMatrix;

#[path = "support/counting.rs"]
mod counting;

#[test]
fn newton_iterations_do_not_allocate() {
    let rows: Vec<Vec<f64>> = (0..60)
        .map(|i| {
            let t = i as f64 * 0.31;
            vec![t.sin(), (0.7 * t).cos(), (1.9 * t).sin()]
        })
        .collect();
    let y: Vec<bool> = rows
        .iter()
        .map(|r| r[0] + 0.5 * r[1] * r[2] > 0.0)
        .collect();
    let x = RowMatrix::from_rows(&rows).unwrap();
    let mut g = DMatrix::zeros(0, 0);
    gram(&ProductKernel::gaussian(3, 0.8).unwrap(), &x, &mut g).unwrap();
    let mut ws = KlrWorkspace::new(60);
    let mut measure = |c: f64| {
        let klr = Klr::new(KlrParams {
            c,
            ..KlrParams::default()
        })
        .unwrap();
        let before = counting::thread_allocations();
        let sol = klr.fit_gram(&g, &y, &mut ws).unwrap();
        (counting::thread_allocations() - before, sol.iterations)
    };
    let (few_allocs, few_iters) = measure(10.0);
    let (many_allocs, many_iters) = measure(1e-4);
    assert!(
        many_iters > few_iters + 2,
        "{few_iters} vs {many_iters} iterations"
    );
    assert_eq!(few_allocs, many_allocs, "allocations grow with iterations");
}
