//! Paper 001's model selection end to end on simulated data: the detergent bottle's 232 grasps
//! (collected here by the MuJoCo world, explore protocol, seed 1, as `tactus demo --full`
//! collects them), tactile moments + tracked pose + approach angle, 10-fold stratified CV over
//! the paper's grid of 10 sigma_t x 6 c (600 Newton fits, standardisation and kernel statistics
//! per fold included), for each of the three variants.
//!
//! `cargo bench -p tactus-experiments --bench stability_grid`
use criterion::{Criterion, criterion_group, criterion_main};
use tactus_experiments::collection::collect_dataset;
use tactus_experiments::progress::Silent;
use tactus_experiments::stability::variant_key;
use tactus_grasp::stability::{Dataset, StabilityParams, Variant, cross_validate_in, folds_for};
use tactus_sim::Catalog;
use tactus_sim::collect::{CollectionParams, Protocol};
use tactus_sim::trial::TrialConfig;

fn bench(c: &mut Criterion) {
    let catalog = Catalog::default_catalog().expect("catalog");
    let dir = tempfile::tempdir().expect("temp dir");
    let params = CollectionParams {
        hand: "sdh".into(),
        seed: 1,
        protocol: Protocol::Explore,
        trial: TrialConfig::default(),
        shard: None,
    };
    let counts = [("detergent_bottle".to_string(), 232)];
    let (data, _) = collect_dataset(
        &catalog,
        &params,
        &counts,
        &dir.path().join("grasps.parquet"),
        &Silent,
    )
    .expect("collection");
    let p = StabilityParams::default();
    let mut group = c.benchmark_group("stability");
    group.sample_size(10);
    for variant in Variant::ALL {
        let d = Dataset::for_variant(&data.records, variant, &p).expect("data set");
        let folds = folds_for(&d, &p).expect("folds");
        let name = format!(
            "cv10_paper_grid_detergent_n{}_{}",
            d.y.len(),
            variant_key(variant)
        );
        group.bench_function(name, |b| {
            b.iter(|| cross_validate_in(&d, &folds, &p).expect("cv"))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
