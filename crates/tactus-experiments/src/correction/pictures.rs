//! Pictures of a failed grasp beside its correction (paper 002's Fig. 7 and 9): the failed
//! grasp's exploration trial and the MRD correction's executed trial are both run again (each
//! is seeded) and drawn as the hand has closed and after the lift, beside the tactile frames
//! the hand read when it closed.
use std::path::Path;
use std::sync::Arc;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use tactus_core::{GraspRecord, Pose};
use tactus_sim::trial::TrialPhase;
use tactus_sim::{Catalog, HandModel, Scene, SimHand, TrialConfig};

use super::execute::Job;
use super::{Case, CorrectionResults, Method, case_trial};
use crate::error::ExperimentError;
use crate::pictures::{Pictures, Series, Shot, Studio, explored_spec, pad_names, rerun_drawn};

/// The case drawn and its index in the run's trial streams: the first known case (else novel
/// case) whose MRD correction was executed and held.
pub fn choose(r: &CorrectionResults) -> Option<(usize, &Case)> {
    r.cases_known
        .iter()
        .chain(&r.cases_novel)
        .enumerate()
        .find(|(_, c)| {
            c.attempt(Method::Mrd)
                .is_some_and(|a| a.executed && a.success)
        })
}

/// A pose from its `[x, y, z, w, qx, qy, qz]`, bit for bit (the quaternion was a unit one).
fn pose_of(v: &[f64; 7]) -> Pose {
    let q = UnitQuaternion::new_unchecked(Quaternion::new(v[3], v[4], v[5], v[6]));
    Pose::new(Vector3::new(v[0], v[1], v[2]), q)
}

/// Draws case `k` of `r` (a run on `records`, a dataset of `hand` collected under `trial`):
/// its failed grasp and its MRD correction, each closed and lifted, into
/// `out/correction_<object>_<k>_{failed,corrected}_{closed,lifted}.png`.
pub fn case_pictures(
    catalog: &Catalog,
    hand: &str,
    trial: &TrialConfig,
    records: &[GraspRecord],
    r: &CorrectionResults,
    (k, case): (usize, &Case),
    out: &Path,
) -> Result<Pictures<Series>, ExperimentError> {
    let missing = |what: &str| {
        ExperimentError::Params(format!(
            "correction case {k} ({} trial {}): {what}",
            case.object, case.trial.index
        ))
    };
    let failed = records
        .iter()
        .find(|g| g.trial == case.trial)
        .ok_or_else(|| missing("not in the dataset"))?;
    let mrd = case
        .attempt(Method::Mrd)
        .filter(|a| a.executed)
        .ok_or_else(|| missing("no executed MRD correction"))?;
    let hand = HandModel::resolve(hand)?;
    let object = catalog.get(&case.object)?.clone();
    let scene = Arc::new(Scene::new(
        hand.clone(),
        Some(object.clone()),
        trial.world(),
    )?);
    let mut studio = Studio::new();
    studio.load(&scene)?;
    if !studio.ready() {
        return Ok(studio.finish(Vec::new()));
    }
    let job = Job {
        object: case.object.clone(),
        configuration: case.configuration,
        seed_grasp: failed.seed_grasp,
        pose: pose_of(&mrd.pose),
        id: case_trial(r.seed, k),
    };
    let runs = [
        ("failed", explored_spec(failed, &hand, &object, trial)?),
        ("corrected", job.spec(&object)?),
    ];
    let mut shots = Vec::new();
    let mut verdicts = Vec::new();
    for (what, run) in runs {
        let file =
            |phase: &str| out.join(format!("correction_{}_{k}_{what}_{phase}.png", case.object));
        let phases = [
            (TrialPhase::Closed, file("closed")),
            (TrialPhase::Lifted, file("lifted")),
        ];
        let mut sim = SimHand::new(scene.clone());
        let (record, drawn) = rerun_drawn(&mut studio, &mut sim, run, trial, &phases)?;
        for (phase, image) in phases {
            if !drawn.contains(&phase) {
                continue;
            }
            let closed = phase == TrialPhase::Closed;
            shots.push(Shot {
                image,
                label: format!(
                    "{what} grasp, {}: {}",
                    if closed {
                        "closed"
                    } else {
                        "after the lift and hold"
                    },
                    record.outcome.verdict.as_str()
                ),
                tactile: closed.then(|| record.tactile.clone()),
                pads: pad_names(&hand),
                unit: "counts".into(),
            });
        }
        verdicts.push(record.outcome.verdict);
    }
    let series = Series {
        title: format!(
            "{} ({}), trial {}: the failed grasp and its MRD correction ({:.0} mm, {:.0} degrees away)",
            case.object,
            case.configuration.as_str(),
            case.trial.index,
            mrd.shift_mm,
            mrd.turn_deg
        ),
        reproduced: mrd
            .verdict
            .is_some_and(|v| verdicts == [failed.outcome.verdict, v]),
        shots,
    };
    Ok(studio.finish(vec![series]))
}
