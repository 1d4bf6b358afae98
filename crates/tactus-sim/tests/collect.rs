//! Collections are deterministic regardless of thread count, and bad configurations are
//! refused before anything runs.
use tactus_core::{GraspRecord, TrialId};
use tactus_sim::Catalog;
use tactus_sim::collect::{CollectError, CollectionParams, CollectionReport, Protocol, collect};
use tactus_sim::trial::TrialConfig;

/// Collects `objects` of the default catalog into memory, leaving out the trials `done` names.
fn collect_records(
    params: &CollectionParams,
    objects: &[(String, usize)],
    done: &(dyn Fn(&str, TrialId) -> bool + Sync),
) -> Result<(Vec<GraspRecord>, CollectionReport), CollectError<std::io::Error>> {
    let catalog = Catalog::default_catalog().unwrap();
    let mut out = Vec::new();
    let report = collect(
        &catalog,
        params,
        objects,
        done,
        &mut |r: &[GraspRecord]| {
            out.extend_from_slice(r);
            Ok::<(), std::io::Error>(())
        },
        &|_| {},
    )?;
    Ok((out, report))
}

fn run(threads: usize, params: &CollectionParams) -> Vec<GraspRecord> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let objects = [("detergent_bottle".into(), 6), ("mug".into(), 4)];
    pool.install(|| collect_records(params, &objects, &|_, _| false).unwrap().0)
}

fn params() -> CollectionParams {
    CollectionParams {
        hand: "sdh".into(),
        seed: 9,
        protocol: Protocol::Explore,
        trial: TrialConfig::default(),
        shard: None,
    }
}

#[test]
fn the_same_seed_gives_the_same_records_on_one_or_two_threads() {
    let one = run(1, &params());
    let two = run(2, &params());
    assert_eq!(one.len(), 10);
    assert_eq!(one, two);
    // And a different seed gives different grasps.
    let mut other = params();
    other.seed = 10;
    assert_ne!(run(2, &other)[0].planned_pose, one[0].planned_pose);
}

#[test]
fn done_trials_are_skipped() {
    let skip_first = |_: &str, id: TrialId| id.index == 0;
    let (records, report) = collect_records(&params(), &[("mug".into(), 3)], &skip_first).unwrap();
    let seen: Vec<u64> = records.iter().map(|r| r.trial.index).collect();
    assert_eq!(seen, vec![1, 2]);
    assert_eq!(report.run, 2);
}

#[test]
fn bad_input_is_refused_with_a_clear_error() {
    let refusal = |params: &CollectionParams, object: &str| {
        collect_records(params, &[(object.into(), 1)], &|_, _| false)
            .unwrap_err()
            .to_string()
    };
    let mut bad = params();
    bad.trial.slip_threshold = f64::NAN;
    let err = refusal(&bad, "mug");
    assert!(err.contains("slip_threshold"), "{err}");
    let err = refusal(&params(), "teapot");
    assert!(err.contains("teapot") && err.contains("mug"), "{err}");
    let mut hand = params();
    hand.hand = "shadow".into();
    let err = refusal(&hand, "mug");
    assert!(err.contains("shadow") && err.contains("sdh"), "{err}");
    // A malformed configuration file names the problem.
    let err = toml::from_str::<TrialConfig>("slip_threshhold = 0.01")
        .unwrap_err()
        .to_string();
    assert!(err.contains("slip_threshhold"), "{err}");
}
