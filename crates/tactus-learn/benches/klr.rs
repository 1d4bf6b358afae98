//! KLR model selection at paper 001's scale: the detergent bottle's 232 grasps, 36 tactile
//! moments + 7 pose numbers + 1 approach angle, product kernel K_t K_g K_a, 10-fold stratified
//! CV over 10 sigma_t x 6 c (600 Newton fits), and one fit alone; and one fit of 1000 grasps
//! of the same shape (the size where the Newton matrix's factorisation dominates).
//!
//! `cargo bench -p tactus-learn --bench klr`
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::DMatrix;
use rand::Rng;
use tactus_learn::LearnError;
use tactus_learn::kernels::{BaseKernel, Factor, PoseBandwidths, ProductKernel, gram};
use tactus_learn::klr::{Klr, KlrParams, KlrWorkspace, probabilities_from_cross_gram, sigmoid};
use tactus_learn::rows::RowMatrix;
use tactus_learn::validate::{Fold, binary_classes, grid_search, rng_stream, stratified_k_fold};

const N: usize = 232;
const N_LARGE: usize = 1000;
const DIM: usize = 44;

/// Standardised tactile moments, positions within a few cm, quaternions near two seed
/// orientations, approach angles near 0 or 90 degrees; labels from a noisy nonlinear rule.
fn dataset(n: usize) -> (RowMatrix, Vec<bool>) {
    let mut rng = rng_stream(2024, 0);
    let mut data = Vec::with_capacity(n * DIM);
    let mut y = Vec::with_capacity(n);
    for i in 0..n {
        let t: Vec<f64> = (0..36).map(|_| rng.random_range(-1.7..1.7)).collect();
        let p: Vec<f64> = (0..3).map(|_| rng.random_range(-0.03..0.03)).collect();
        let seed = (i % 2) as f64;
        let half = 0.5 * (seed * 1.2 + rng.random_range(-0.15..0.15));
        let q = [half.cos(), half.sin(), 0.0, 0.0];
        let a = if i % 4 < 2 { 0.1 } else { 1.5 } + rng.random_range(-0.1..0.1);
        let score = t[0] * t[7] + 20.0 * p[0] - 0.8 * (a - 0.8) + 0.3 * t[12];
        y.push(rng.random::<f64>() < sigmoid(3.0 * score));
        data.extend(t);
        data.extend(p);
        data.extend(q);
        data.push(a);
    }
    (RowMatrix::new(n, DIM, data).unwrap(), y)
}

fn kernel(sigma_t: f64) -> ProductKernel {
    let (kp, ko) = PoseBandwidths::default().kernels().unwrap();
    let g = |s| BaseKernel::gaussian(s).unwrap();
    let f = |start, len, kernel| Factor { start, len, kernel };
    ProductKernel::new(
        DIM,
        vec![
            f(0, 36, g(sigma_t)),
            f(36, 3, kp),
            f(39, 4, ko),
            f(43, 1, g(20f64.to_radians())),
        ],
    )
    .unwrap()
}

#[derive(Clone, Copy)]
struct Point {
    sigma_t: f64,
    c: f64,
}

fn fold_fit(
    x: &RowMatrix,
    y: &[bool],
    fold: &Fold,
    points: &[Point],
) -> Result<Vec<Vec<f64>>, LearnError> {
    let train = x.select_rows(&fold.train)?;
    let test = x.select_rows(&fold.test)?;
    let ytr: Vec<bool> = fold.train.iter().map(|&i| y[i]).collect();
    let base = kernel(1.0);
    let s_train = base.pair_stats(&train, &train)?;
    let s_test = base.pair_stats(&test, &train)?;
    let mut ws = KlrWorkspace::new(train.n_rows());
    let (mut g, mut cross) = (DMatrix::zeros(0, 0), DMatrix::zeros(0, 0));
    points
        .iter()
        .map(|p| {
            let k = kernel(p.sigma_t);
            k.gram_from_stats(&s_train, &mut g)?;
            k.gram_from_stats(&s_test, &mut cross)?;
            let sol = Klr::new(KlrParams {
                c: p.c,
                ..KlrParams::default()
            })?
            .fit_gram(&g, &ytr, &mut ws)?;
            let mut out = vec![0.0; test.n_rows()];
            probabilities_from_cross_gram(&cross, &sol.v, &mut out)?;
            Ok(out)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let (x, y) = dataset(N);
    let folds = stratified_k_fold(&binary_classes(&y), 10, 7, 0).unwrap();
    let points: Vec<Point> = (1..=10)
        .flat_map(|s| {
            [1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0].map(|c| Point {
                sigma_t: 0.5 * s as f64,
                c,
            })
        })
        .collect();
    let mut group = c.benchmark_group("klr");
    group.sample_size(10);
    group.bench_function("grid_10fold_10sigma_x_6c_n232", |b| {
        b.iter(|| {
            grid_search(points.clone(), &y, &folds, |fold, pts| {
                fold_fit(&x, &y, fold, pts)
            })
            .unwrap()
        })
    });
    let train = x.select_rows(&folds[0].train).unwrap();
    let ytr: Vec<bool> = folds[0].train.iter().map(|&i| y[i]).collect();
    let mut g = DMatrix::zeros(0, 0);
    gram(&kernel(2.0), &train, &mut g).unwrap();
    let mut ws = KlrWorkspace::new(train.n_rows());
    let klr = Klr::new(KlrParams {
        c: 0.1,
        ..KlrParams::default()
    })
    .unwrap();
    group.bench_function("single_fit_n209", |b| {
        b.iter(|| klr.fit_gram(&g, &ytr, &mut ws).unwrap())
    });
    group.bench_function("gram_n209_dim44", |b| {
        b.iter(|| gram(&kernel(2.0), &train, &mut g).unwrap())
    });
    let (xl, yl) = dataset(N_LARGE);
    let mut gl = DMatrix::zeros(0, 0);
    gram(&kernel(2.0), &xl, &mut gl).unwrap();
    let mut wsl = KlrWorkspace::new(N_LARGE);
    let iterations = klr.fit_gram(&gl, &yl, &mut wsl).unwrap().iterations;
    group.bench_function(
        format!("single_fit_n{N_LARGE}_{iterations}_newton_steps"),
        |b| b.iter(|| klr.fit_gram(&gl, &yl, &mut wsl).unwrap()),
    );
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
