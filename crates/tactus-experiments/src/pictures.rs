//! Pictures of sample grasps from the world's datasets: each chosen trial is run again (a
//! seeded trial is the same whenever it runs) and drawn by MuJoCo's offscreen renderer at the
//! moment the hand closed, beside the tactile frame the dataset recorded. For readers of the
//! report; nothing learns from them.
use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::Serialize;
use tactus_core::{GraspRecord, TactileFrame, TrialId, Verdict};
use tactus_sim::collect::CollectionParams;
use tactus_sim::render::{Camera, View};
use tactus_sim::trial::{TrialPhase, exploration_spec, run_trial_observed};
use tactus_sim::{Catalog, HandModel, Scene, SimError, SimHand};

use crate::error::ExperimentError;

/// Picture size (pixels).
const WIDTH: usize = 480;
const HEIGHT: usize = 360;

/// One grasp, drawn.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GraspPicture {
    pub object: String,
    pub trial: TrialId,
    pub verdict: Verdict,
    /// The PNG file.
    pub image: PathBuf,
    /// The tactile frame the dataset holds for the grasp (the sensors' counts) and the pads'
    /// names, in order.
    pub tactile: TactileFrame,
    pub pads: Vec<String>,
    /// Whether the rerun ended with the recorded verdict (it must: trials are seeded).
    pub reproduced: bool,
}

/// The pictures, or why there are none (a machine without any OpenGL context).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Pictures {
    Drawn(Vec<GraspPicture>),
    Missing { reason: String },
}

/// Draws the first stable and the first failed grasp of each of `objects` in `records` (a
/// dataset collected with `params`, exploration protocol) into `out/grasp_<object>_<n>.png`.
/// Rendering that cannot start is reported as [`Pictures::Missing`], not as an error: a demo
/// never fails for want of a GPU. A trial that cannot be rerun is an error.
pub fn grasp_pictures(
    catalog: &Catalog,
    params: &CollectionParams,
    records: &[GraspRecord],
    objects: &[&str],
    out: &Path,
) -> Result<Pictures, ExperimentError> {
    let hand = HandModel::resolve(&params.hand)?;
    let mut drawn = Vec::new();
    for object in objects {
        let mine: Vec<&GraspRecord> = records.iter().filter(|r| r.object == *object).collect();
        let picks = [
            mine.iter().find(|r| r.outcome.is_stable()),
            mine.iter().find(|r| !r.outcome.is_stable()),
        ];
        let spec = catalog.get(object)?.clone();
        let scene = Arc::new(Scene::new(
            hand.clone(),
            Some(spec.clone()),
            params.trial.world(),
        )?);
        let mut camera = match Camera::new(&scene, WIDTH, HEIGHT) {
            Ok(c) => c,
            Err(SimError::Render { reason }) => return Ok(Pictures::Missing { reason }),
            Err(e) => return Err(e.into()),
        };
        for record in picks.into_iter().flatten() {
            let image = out.join(format!("grasp_{object}_{}.png", record.trial.index));
            let mut sim = SimHand::new(scene.clone());
            let mut rng = record.trial.rng();
            let trial = exploration_spec(&mut rng, record.trial, &hand, &spec, &params.trial)?;
            let mut shot = None;
            let rerun =
                run_trial_observed(&mut sim, &trial, &params.trial, &mut rng, &mut |p, s| {
                    if p == TrialPhase::Closed {
                        // Between the palm and the object, far enough to show both whole.
                        let palm = s.palm_pose().position();
                        let o = s.object_pose().map(|o| o.position());
                        shot = Some(o.and_then(|o| {
                            let m = (palm + o) / 2.0;
                            let view = View::three_quarter([m.x, m.y, m.z], 0.75);
                            camera.snapshot(s, view, &image)
                        }));
                    }
                })?;
            match shot {
                Some(Ok(())) => {}
                Some(Err(SimError::Render { reason })) => {
                    return Ok(Pictures::Missing { reason });
                }
                Some(Err(e)) => return Err(e.into()),
                None => {
                    return Err(ExperimentError::Params(format!(
                        "{object} trial {}: the rerun never closed the hand",
                        record.trial.index
                    )));
                }
            }
            drawn.push(GraspPicture {
                object: object.to_string(),
                trial: record.trial,
                verdict: record.outcome.verdict,
                image,
                tactile: record.tactile.clone(),
                pads: hand.pads.iter().map(|p| p.name.clone()).collect(),
                reproduced: rerun.outcome.verdict == record.outcome.verdict,
            });
        }
    }
    Ok(Pictures::Drawn(drawn))
}
