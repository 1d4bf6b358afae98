//! SOM training at the size of the MiniSom parity fixture (tests/fixtures/som_minisom.json:
//! 60 samples of 7 values, a 5 x 4 Gaussian map, sigma 1.5, learning rate 0.5): 251 sequential
//! steps and 7 sequential passes from the fixture's initial weights, the trainings that
//! `bench/peers/minisom_timing.py` times in MiniSom. A fit includes copying the initial weights
//! and building the returned map, as MiniSom's timed call includes nothing of the kind; both
//! are negligible next to the steps.
//!
//! `cargo bench -p tactus-learn --bench som`
//!
//! Measured 2026-12-16 on the project machine (2 vCPUs shared with other builds, load about
//! 4), per training, against MiniSom 2.3.6 on numpy 2.4 timed by the peer script on the same
//! machine minutes apart (median of 200, wall equal to CPU time there):
//!
//! | training | Tactus | MiniSom | ratio |
//! | --- | --- | --- | --- |
//! | 251 steps | 81 us | 4.08 ms | 50 |
//! | 7 passes (420 steps) | 160 us | 7.10 ms | 44 |
use criterion::{Criterion, criterion_group, criterion_main};

#[path = "../tests/support/som_fixture.rs"]
mod som_fixture;

fn bench(c: &mut Criterion) {
    let fx = som_fixture::fixture();
    let data = fx.data();
    let steps = fx.som(&fx.iterations);
    let passes = fx.som(&fx.epochs);
    let mut group = c.benchmark_group("som");
    group.bench_function("train_5x4_n60_dim7_251_steps", |b| {
        b.iter(|| steps.fit(&data).unwrap())
    });
    group.bench_function("train_5x4_n60_dim7_7_passes", |b| {
        b.iter(|| passes.fit(&data).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
