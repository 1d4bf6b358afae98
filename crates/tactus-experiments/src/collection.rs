//! Grasp datasets on disk: run (or resume) a collection into a Parquet file, or reuse the file
//! when it already holds the trials asked for.
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use tactus_core::TrialId;
use tactus_io::dataset::{self, Dataset, DatasetMeta, IncrementalWriter};
use tactus_sim::collect::{CollectionParams, collect};
use tactus_sim::{Catalog, HandModel, Scene};

use crate::error::ExperimentError;
use crate::progress::Progress;

/// What a collection did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CollectionReport {
    pub out: PathBuf,
    /// Trials run now (the others were found in the file).
    pub run: usize,
    /// Trials in the dataset.
    pub total: usize,
    /// Trials the physics could not complete, with the reason.
    pub skipped: Vec<String>,
}

impl std::fmt::Display for CollectionReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: {} trials ({} run now)",
            self.out.display(),
            self.total,
            self.run
        )?;
        for s in &self.skipped {
            write!(f, "\n  skipped {s}")?;
        }
        Ok(())
    }
}

/// Runs `counts` trials per object with `params` into `out`, resuming what is already there.
/// Returns the dataset (all its trials, including older ones of other objects).
pub fn collect_dataset(
    catalog: &Catalog,
    params: &CollectionParams,
    counts: &[(String, usize)],
    out: &Path,
    progress: &dyn Progress,
) -> Result<(Dataset, CollectionReport), ExperimentError> {
    let report = collect_file(catalog, params, counts, out, progress)?;
    Ok((dataset::read(out)?, report))
}

/// [`collect_dataset`] without reading the dataset back: the trials go to the file a chunk at
/// a time and are merged as streams, so memory stays the same however many trials are
/// collected.
pub fn collect_file(
    catalog: &Catalog,
    params: &CollectionParams,
    counts: &[(String, usize)],
    out: &Path,
    progress: &dyn Progress,
) -> Result<CollectionReport, ExperimentError> {
    let first = counts
        .first()
        .ok_or_else(|| ExperimentError::Params("no objects to collect".into()))?;
    let hand = HandModel::resolve(&params.hand)?;
    let hand_files = [(format!("hand:{}", hand.name), hand.description.clone())];
    // The hand's MJCF as MuJoCo compiles it, so that a file it includes counts too.
    let hand_model = Scene::new(hand.clone(), None, params.trial.world())?;
    let hand_model = (
        format!("hand_model:{}", hand.name),
        format!(
            "{:016x}",
            tactus_core::seed::fnv1a(hand_model.xml().as_bytes())
        ),
    );
    // A scene tells the joints and pads every record will have.
    let scene = Scene::new(
        hand,
        Some(catalog.get(&first.0)?.clone()),
        params.trial.world(),
    )?;
    let collection = serde_json::to_value(params)
        .map_err(|e| ExperimentError::Params(format!("collection parameters: {e}")))?;
    let meta = DatasetMeta::new(
        &scene.hand.name,
        scene.spec.joints.iter().map(|j| j.name.clone()).collect(),
        scene.spec.tactile.clone(),
        collection,
    )
    .with_world({
        let mut world = world_fingerprints(catalog, &hand_files, counts)?;
        world.insert(hand_model.0, hand_model.1);
        world
    });
    let mut writer = IncrementalWriter::open(out, meta)?;
    let done_before = writer.done();
    let done = |o: &str, id: TrialId| done_before.contains(o, id);
    let mine = |n: usize| (0..n as u64).filter(|&i| params.runs(i));
    let total: usize = counts.iter().map(|(_, n)| mine(*n).count()).sum();
    let already = counts
        .iter()
        .map(|(o, n)| {
            let seed = tactus_core::seed::sub_seed(params.seed, o);
            mine(*n)
                .filter(|&index| done(o, TrialId { seed, index }))
                .count()
        })
        .sum::<usize>();
    progress.start("collecting grasps", total as u64);
    progress.advance(already as u64);
    let result = collect(
        catalog,
        params,
        counts,
        &done,
        &mut |records| writer.append(records),
        &|n| progress.advance(n as u64),
    );
    progress.finish();
    let report = result.map_err(|e| match e {
        tactus_sim::collect::CollectError::Sim(e) => ExperimentError::Sim(e),
        tactus_sim::collect::CollectError::Sink(e) => ExperimentError::File(e),
    })?;
    let total = writer.finish()?.trials;
    Ok(CollectionReport {
        out: out.to_path_buf(),
        run: report.run,
        total,
        skipped: report
            .skipped
            .iter()
            .map(|s| format!("{} trial {}: {}", s.object, s.trial.index, s.reason))
            .collect(),
    })
}

/// The world a collection runs in, as fingerprints: the trial code's protocol version and a
/// hash of the hand's description file and of each collected object's catalog file (the caller
/// adds the hand's compiled model). A dataset resumed or extended after one of them changed is
/// refused, naming what changed.
fn world_fingerprints(
    catalog: &Catalog,
    hand: &[(String, PathBuf)],
    counts: &[(String, usize)],
) -> Result<BTreeMap<String, String>, ExperimentError> {
    let hash_file = |path: &Path| -> Result<String, ExperimentError> {
        let bytes = std::fs::read(path).map_err(|e| tactus_io::IoError::io(path, e))?;
        Ok(format!("{:016x}", tactus_core::seed::fnv1a(&bytes)))
    };
    let mut world = BTreeMap::new();
    world.insert(
        "protocol".to_string(),
        tactus_sim::trial::PROTOCOL_VERSION.to_string(),
    );
    for (key, path) in hand {
        world.insert(key.clone(), hash_file(path)?);
    }
    for (object, _) in counts {
        world.insert(
            format!("object:{object}"),
            hash_file(&catalog.get(object)?.path)?,
        );
    }
    Ok(world)
}

/// Reads a dataset written by [`collect_dataset`].
pub fn read_dataset(path: &Path) -> Result<Dataset, ExperimentError> {
    Ok(dataset::read(path)?)
}
