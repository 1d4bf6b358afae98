//! A pick-and-place table run on several machines: each runs one shard of the trials
//! ([`Shard`]: the trials whose index modulo N is K-1, for every object and controller) and
//! writes a [`TableShard`] file; [`merge`] joins the N files into the trials one machine would
//! have run, in the same order, so the tables and CSV files written from them are the same,
//! byte for byte.
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use tactus_grasp::controller::ControllerConfig;
use tactus_sim::collect::Shard;

use super::{PickPlaceConfig, TrialMetrics};
use crate::error::ExperimentError;

/// The `format` of a shard file.
pub const SHARD_FORMAT: &str = "tactus.pick_place.shard";
/// The layout version of a shard file.
pub const SHARD_VERSION: u32 = 1;

/// What makes two shards parts of one table: everything that decides its trials.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TableRun {
    /// The scenario.
    pub cfg: PickPlaceConfig,
    /// The objects, in the table's order.
    pub objects: Vec<String>,
    /// The controllers, labelled, in the table's order.
    pub controllers: Vec<(String, ControllerConfig)>,
    /// Trials per object and controller.
    pub trials: usize,
    pub seed: u64,
}

/// One shard's trials and the table they belong to: the file `control table --shard K/N`
/// writes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TableShard {
    pub format: String,
    pub version: u32,
    pub shard: Shard,
    pub run: TableRun,
    /// The shard's trials, in (object, controller, index) order.
    pub results: Vec<TrialMetrics>,
}

impl TableShard {
    /// Shard `shard` of `run`, holding `results`.
    pub fn new(shard: Shard, run: TableRun, results: Vec<TrialMetrics>) -> Self {
        Self {
            format: SHARD_FORMAT.into(),
            version: SHARD_VERSION,
            shard,
            run,
            results,
        }
    }

    /// Writes the shard as JSON to `path`, atomically.
    pub fn write(&self, path: &Path) -> Result<(), ExperimentError> {
        let json = serde_json::to_vec(self)
            .map_err(|e| ExperimentError::Params(format!("{}: {e}", path.display())))?;
        Ok(tactus_io::atomic::write(path, &json)?)
    }

    /// Reads a shard file, refusing another format or version with the file's name.
    pub fn read(path: &Path) -> Result<Self, ExperimentError> {
        let text = std::fs::read(path).map_err(|e| ExperimentError::io(path, e))?;
        let bad = |why: String| ExperimentError::Params(format!("{}: {why}", path.display()));
        let value: serde_json::Value = serde_json::from_slice(&text)
            .map_err(|e| bad(format!("not a shard file (JSON: {e})")))?;
        match (value.get("format"), value.get("version")) {
            (Some(f), Some(v)) if f == SHARD_FORMAT && *v == SHARD_VERSION => {}
            (Some(f), v) => {
                return Err(bad(format!(
                    "format {f} version {}, not {SHARD_FORMAT:?} version {SHARD_VERSION}",
                    v.map_or("none".into(), ToString::to_string)
                )));
            }
            (None, _) => return Err(bad(format!("no \"format\": not a {SHARD_FORMAT} file"))),
        }
        serde_json::from_value(value).map_err(|e| bad(format!("field {e}")))
    }
}

/// Joins the `N` shards of one table (each made by `--shard K/N`, every K once): the trials in
/// the order one machine runs them. Refuses, naming the file, a shard of another table (other
/// scenario, objects, controllers, trials or seed), of another shard count, a repeated or
/// missing shard, a trial that is not its shard's, and a trial found twice or missing.
pub fn merge(
    shards: &[(PathBuf, TableShard)],
) -> Result<(TableRun, Vec<TrialMetrics>), ExperimentError> {
    let err =
        |path: &Path, why: String| ExperimentError::Params(format!("{}: {why}", path.display()));
    let Some((first_path, first)) = shards.first() else {
        return Err(ExperimentError::Params("no shards to merge".into()));
    };
    let count = first.shard.count;
    let mut seen: BTreeMap<usize, &Path> = BTreeMap::new();
    let mut trials = BTreeMap::new();
    for (path, s) in shards {
        if s.run != first.run {
            return Err(err(
                path,
                format!(
                    "a shard of another table than {}'s (its scenario, objects, controllers, \
                     trials or seed differ)",
                    first_path.display()
                ),
            ));
        }
        if s.shard.count != count {
            return Err(err(
                path,
                format!("shard {} of a {count}-shard table", s.shard),
            ));
        }
        if let Some(other) = seen.insert(s.shard.index, path) {
            return Err(err(
                path,
                format!("shard {} is also {}", s.shard, other.display()),
            ));
        }
        for m in &s.results {
            let index = m.setup.index;
            if !s.shard.contains(index) {
                return Err(err(
                    path,
                    format!(
                        "trial {index} of {} ({}) is not shard {}'s",
                        m.object, m.controller, s.shard
                    ),
                ));
            }
            let key = (m.object.clone(), m.controller.clone(), index);
            if trials.insert(key, m.clone()).is_some() {
                return Err(err(
                    path,
                    format!("trial {index} of {} ({}) twice", m.object, m.controller),
                ));
            }
        }
    }
    let missing: Vec<String> = (1..=count)
        .filter(|k| !seen.contains_key(k))
        .map(|k| format!("{k}/{count}"))
        .collect();
    if !missing.is_empty() {
        return Err(ExperimentError::Params(format!(
            "shards missing: {}",
            missing.join(", ")
        )));
    }
    let run = &first.run;
    let mut results = Vec::with_capacity(trials.len());
    for object in &run.objects {
        for (label, _) in &run.controllers {
            for i in 0..run.trials as u64 {
                let m = trials
                    .remove(&(object.clone(), label.clone(), i))
                    .ok_or_else(|| {
                        ExperimentError::Params(format!(
                            "trial {i} of {object} ({label}) is in no shard"
                        ))
                    })?;
                results.push(m);
            }
        }
    }
    if let Some(((object, label, i), _)) = trials.into_iter().next() {
        return Err(ExperimentError::Params(format!(
            "trial {i} of {object} ({label}) is not one of the table's"
        )));
    }
    Ok((run.clone(), results))
}
