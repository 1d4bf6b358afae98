//! Collections: many trials of one or several objects, in parallel, deterministic regardless of
//! thread count, handed to a sink in chunks as they finish (so a file writer can keep every
//! finished trial if the collection is interrupted).
use std::sync::Arc;

use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use tactus_core::{GraspRecord, TrialId};

use crate::catalog::Catalog;
use crate::error::SimError;
use crate::hands::HandModel;
use crate::scene::Scene;
use crate::sim_hand::SimHand;
use crate::trial::{TrialConfig, edge_specs, exploration_spec, run_trial};

/// Which protocol makes the grasps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "protocol", rename_all = "snake_case")]
pub enum Protocol {
    /// Paper 001 IV-A and paper 002 V: grasps explored around the teacher's seed grasps.
    Explore,
    /// Paper 001 IV-B: grasps spaced evenly from the seed (middle of the top face) to `extent`
    /// metres along `direction` (object frame).
    Edge { direction: [f64; 3], extent: f64 },
}

/// The parameters that define a collection's trials (not how many there are: a collection can
/// be extended with more trials, or more objects, and the earlier trials stay the same).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CollectionParams {
    pub hand: String,
    pub seed: u64,
    pub protocol: Protocol,
    pub trial: TrialConfig,
    /// Run only this shard's trials (a collection split over machines); absent for a whole
    /// collection, so a merged dataset has the metadata of one collected on one machine.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
}

/// One of `count` shards of a collection: the trials whose index modulo `count` is
/// `index - 1`, for every object. Every trial belongs to exactly one shard, each shard holds
/// about the same share of every object, and which trials a shard runs depends only on the
/// index, not on the machine or the thread count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 1-based: shard 1 of 3 is the first.
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Shard `index` of `count` (`1 <= index <= count`).
    pub fn new(index: usize, count: usize) -> Result<Self, SimError> {
        if count == 0 || index == 0 || index > count {
            return Err(SimError::Config {
                what: "shard".into(),
                reason: format!("{index}/{count}: need 1 <= K <= N in K/N"),
            });
        }
        Ok(Self { index, count })
    }

    /// Whether trial `index` (of any object) belongs to this shard.
    pub fn contains(&self, trial_index: u64) -> bool {
        trial_index % self.count as u64 == (self.index - 1) as u64
    }
}

impl std::str::FromStr for Shard {
    type Err = SimError;

    /// `K/N`, e.g. `2/8`.
    fn from_str(text: &str) -> Result<Self, SimError> {
        let bad = || SimError::Config {
            what: "shard".into(),
            reason: format!("{text:?} is not K/N (shard K of N, e.g. 2/8)"),
        };
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let k = k.trim().parse().map_err(|_| bad())?;
        let n = n.trim().parse().map_err(|_| bad())?;
        Shard::new(k, n)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl CollectionParams {
    /// Whether trial `index` is this collection's to run (all are, unless it is a shard).
    pub fn runs(&self, trial_index: u64) -> bool {
        self.shard.is_none_or(|s| s.contains(trial_index))
    }
}

/// Trials that could not be completed (the physics diverged), with the reason.
#[derive(Debug, Clone, PartialEq)]
pub struct Skipped {
    pub object: String,
    pub trial: TrialId,
    pub reason: String,
}

/// How a collection went.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CollectionReport {
    /// Trials run now (not counting those found done).
    pub run: usize,
    pub skipped: Vec<Skipped>,
}

/// An error of the collection: the simulation could not be set up, or the sink refused data.
#[derive(Debug, thiserror::Error)]
pub enum CollectError<E: std::error::Error + 'static> {
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error("writing results failed")]
    Sink(#[source] E),
}

/// Runs `counts[k]` trials of `objects[k]` with `params`, skipping those `done` says exist,
/// handing each finished chunk to `sink` and the number of finished trials to `progress`.
pub fn collect<E: std::error::Error + Send + 'static>(
    catalog: &Catalog,
    params: &CollectionParams,
    objects: &[(String, usize)],
    done: &(dyn Fn(&str, TrialId) -> bool + Sync),
    sink: &mut dyn FnMut(&[GraspRecord]) -> Result<(), E>,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<CollectionReport, CollectError<E>> {
    params.trial.validate()?;
    let hand = HandModel::resolve(&params.hand)?;
    let mut report = CollectionReport::default();
    let chunk = (4 * rayon::current_num_threads()).max(8);
    for (name, count) in objects {
        let object = catalog.get(name)?.clone();
        let seed = tactus_core::seed::sub_seed(params.seed, name);
        // The box-edge grasps are fixed; exploration grasps are drawn from each trial's stream.
        let edge = match &params.protocol {
            Protocol::Explore => None,
            Protocol::Edge { direction, extent } => Some(edge_specs(
                seed,
                &hand,
                &object,
                Vector3::from(*direction),
                *extent,
                *count,
            )?),
        };
        // Drawn a chunk at a time: a list of every trial to run would grow with the trials.
        let mut todo = (0..*count as u64)
            .filter(|&index| params.runs(index))
            .map(|index| TrialId { seed, index })
            .filter(|id| !done(name, *id))
            .peekable();
        if todo.peek().is_none() {
            continue;
        }
        let scene = Arc::new(Scene::new(
            hand.clone(),
            Some(object.clone()),
            params.trial.world(),
        )?);
        loop {
            let part: Vec<TrialId> = todo.by_ref().take(chunk).collect();
            if part.is_empty() {
                break;
            }
            let results: Vec<Result<GraspRecord, SimError>> = part
                .par_iter()
                .map_init(
                    || SimHand::new(scene.clone()),
                    |sim, id| {
                        let mut rng = id.rng();
                        let spec = match &edge {
                            Some(specs) => Ok(specs[id.index as usize].clone()),
                            None => exploration_spec(&mut rng, *id, &hand, &object, &params.trial),
                        };
                        let r = spec.and_then(|s| run_trial(sim, &s, &params.trial, &mut rng));
                        progress(1);
                        r
                    },
                )
                .collect();
            let mut records = Vec::with_capacity(results.len());
            for (id, r) in part.iter().zip(results) {
                match r {
                    Ok(rec) => records.push(rec),
                    Err(SimError::Unstable { reason, .. }) => report.skipped.push(Skipped {
                        object: name.clone(),
                        trial: *id,
                        reason,
                    }),
                    Err(e) => return Err(e.into()),
                }
            }
            report.run += records.len();
            sink(&records).map_err(CollectError::Sink)?;
        }
    }
    Ok(report)
}
