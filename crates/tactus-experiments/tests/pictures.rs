//! Pictures of sample grasps: the chosen trials are rerun and end as the dataset recorded them,
//! and each is drawn by MuJoCo's offscreen renderer (or the reason it cannot be is given).
use tactus_experiments::collection::collect_dataset;
use tactus_experiments::pictures::{Pictures, grasp_pictures};
use tactus_experiments::progress::Silent;
use tactus_sim::Catalog;
use tactus_sim::collect::{CollectionParams, Protocol};
use tactus_sim::trial::TrialConfig;

#[test]
fn a_stable_and_a_failed_grasp_are_rerun_and_drawn() {
    let catalog = Catalog::default_catalog().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let params = CollectionParams {
        hand: "sdh".into(),
        seed: 4,
        protocol: Protocol::Explore,
        trial: TrialConfig::default(),
        shard: None,
    };
    let file = dir.path().join("g.parquet");
    let (data, _) =
        collect_dataset(&catalog, &params, &[("mug".into(), 8)], &file, &Silent).unwrap();
    let stable = data
        .records
        .iter()
        .filter(|r| r.outcome.is_stable())
        .count();
    match grasp_pictures(&catalog, &params, &data.records, &["mug"], dir.path()).unwrap() {
        Pictures::Drawn(p) => {
            let expected = usize::from(stable > 0) + usize::from(stable < data.records.len());
            assert_eq!(p.len(), expected);
            for pic in &p {
                assert!(pic.reproduced, "{pic:?}");
                let png = std::fs::read(&pic.image).unwrap();
                assert_eq!(&png[1..4], b"PNG");
                let rec = data.records.iter().find(|r| r.trial == pic.trial).unwrap();
                assert_eq!(pic.tactile, rec.tactile);
            }
        }
        Pictures::Missing { reason } => eprintln!("no offscreen rendering here: {reason}"),
    }
}
