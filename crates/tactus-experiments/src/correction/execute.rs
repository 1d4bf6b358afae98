//! Executing corrected grasps: the same trial protocol (place, approach, close, lift, hold,
//! judge by the slip and rotation limits) run at the corrected object-relative pose.
use std::collections::BTreeMap;
use std::sync::Arc;

use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use tactus_core::{Configuration, GraspRecord, Pose, TrialId, Verdict};
use tactus_sim::{Catalog, HandModel, Scene, SimError, SimHand, TrialConfig, TrialSpec, run_trial};

use crate::error::ExperimentError;
use crate::progress::Progress;

/// One grasp to execute.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    pub object: String,
    pub configuration: Configuration,
    /// The object's seed grasp the failed grasp was explored around (its hand shape).
    pub seed_grasp: u32,
    /// Where the hand goes (object frame).
    pub pose: Pose,
    /// The trial's stream: jobs of one failed grasp share it, so every method meets the same
    /// placement and the same sensor noise.
    pub id: TrialId,
}

/// What an executed grasp did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Executed {
    /// `None` when the physics diverged (counted as a failure).
    pub verdict: Option<Verdict>,
    /// Held, and not a solver spike.
    pub success: bool,
    pub solver_spike: bool,
    /// The record of the trial (what the hand felt), when it ran.
    #[serde(skip)]
    pub record: Option<GraspRecord>,
}

/// Runs `jobs` on `hand`, in parallel, one scene per object; the result order is the jobs'.
/// Deterministic whatever the thread count: each trial draws only from its own id's stream.
pub fn execute(
    catalog: &Catalog,
    hand: &str,
    trial: &TrialConfig,
    jobs: &[Job],
    progress: &dyn Progress,
) -> Result<Vec<Executed>, ExperimentError> {
    let hand = HandModel::resolve(hand)?;
    let mut by_object: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for (i, j) in jobs.iter().enumerate() {
        by_object.entry(j.object.as_str()).or_default().push(i);
    }
    let mut out: Vec<Option<Executed>> = vec![None; jobs.len()];
    for (name, idx) in by_object {
        let object = catalog.get(name)?.clone();
        let scene = Arc::new(Scene::new(
            hand.clone(),
            Some(object.clone()),
            trial.world(),
        )?);
        let results: Vec<Result<Executed, ExperimentError>> = idx
            .par_iter()
            .map_init(
                || SimHand::new(scene.clone()),
                |sim, &i| {
                    let job = &jobs[i];
                    let r = run_one(sim, &object, job, trial);
                    progress.advance(1);
                    r
                },
            )
            .collect();
        for (&i, r) in idx.iter().zip(results) {
            out[i] = Some(r?);
        }
    }
    Ok(out.into_iter().flatten().collect())
}

impl Job {
    /// The trial that executes the job on `object` (the job's object), its stream fresh.
    pub fn spec(
        &self,
        object: &tactus_sim::ObjectSpec,
    ) -> Result<(TrialSpec, ChaCha8Rng), ExperimentError> {
        let seed_index = self.seed_grasp as usize;
        let seed = object.seeds.get(seed_index).ok_or_else(|| {
            ExperimentError::Params(format!("{} has no seed grasp {seed_index}", object.name))
        })?;
        let spec = TrialSpec {
            id: self.id,
            seed_grasp: self.seed_grasp,
            fingers: seed.fingers,
            seed_index,
            configuration: self.configuration,
            palm_in_object: self.pose,
        };
        Ok((spec, self.id.rng()))
    }
}

fn run_one(
    sim: &mut SimHand,
    object: &tactus_sim::ObjectSpec,
    job: &Job,
    trial: &TrialConfig,
) -> Result<Executed, ExperimentError> {
    let (spec, mut rng) = job.spec(object)?;
    match run_trial(sim, &spec, trial, &mut rng) {
        Ok(rec) => Ok(Executed {
            verdict: Some(rec.outcome.verdict),
            success: rec.outcome.is_stable() && !rec.outcome.solver_spike,
            solver_spike: rec.outcome.solver_spike,
            record: Some(rec),
        }),
        Err(SimError::Unstable { .. }) => Ok(Executed {
            verdict: None,
            success: false,
            solver_spike: false,
            record: None,
        }),
        Err(e) => Err(e.into()),
    }
}
