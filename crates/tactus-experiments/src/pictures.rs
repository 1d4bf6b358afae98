//! Pictures of the simulation for the report: a seeded run is run again (it is the same
//! whenever it runs) and drawn by MuJoCo's offscreen renderer at its telling moments, beside
//! the tactile frame the hand read then. For readers of the report; nothing learns from them.
//!
//! [`Studio`] is what every experiment's pictures share: one renderer for the scene at hand,
//! framing on the palm and the object, and the reason when nothing can be drawn (a machine
//! without any OpenGL context), so a demo never fails for want of a GPU.
use std::path::{Path, PathBuf};
use std::sync::Arc;

use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use tactus_core::{GraspRecord, TactileFrame, TrialId, Verdict};
use tactus_sim::collect::CollectionParams;
use tactus_sim::render::{Camera, View};
use tactus_sim::trial::{TrialPhase, TrialSpec, exploration_spec, run_trial_observed};
use tactus_sim::{Catalog, HandModel, Scene, SimError, SimHand, TrialConfig};

use crate::error::ExperimentError;

/// Picture size (pixels).
pub const WIDTH: usize = 480;
pub const HEIGHT: usize = 360;

/// Where the camera stands, relative to the middle of the palm and the object: distance (m),
/// azimuth and elevation (degrees, MuJoCo's free camera).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Framing {
    pub distance: f64,
    pub azimuth_deg: f64,
    pub elevation_deg: f64,
}

/// The SDH with an object of the catalog whole in view, slightly from above.
pub const THREE_QUARTER: Framing = Framing {
    distance: 0.75,
    azimuth_deg: 135.0,
    elevation_deg: -25.0,
};

/// One grasp of a dataset, drawn.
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

/// One moment of a run, drawn.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Shot {
    /// The PNG file.
    pub image: PathBuf,
    /// What the moment is (a stage of the script, an attempt and its decision), for a caption.
    pub label: String,
    /// What the hand's pads read at that moment, and their names in order (`None` where the
    /// moment has no reading of its own).
    pub tactile: Option<TactileFrame>,
    pub pads: Vec<String>,
    /// The unit of the frame's cells ("counts", "N").
    pub unit: String,
}

/// Moments of one seeded run (or of runs shown side by side), drawn in order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Series {
    pub title: String,
    /// Whether the rerun drawn ended as the recorded run did (it must: runs are seeded).
    pub reproduced: bool,
    pub shots: Vec<Shot>,
}

/// The pictures, or why there are none (a machine without any OpenGL context).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Pictures<T = GraspPicture> {
    Drawn(Vec<T>),
    Missing { reason: String },
}

impl<T> Pictures<T> {
    /// The pictures drawn (none when rendering was missing).
    pub fn drawn(&self) -> &[T] {
        match self {
            Pictures::Drawn(v) => v,
            Pictures::Missing { .. } => &[],
        }
    }
}

/// A renderer for one scene at a time, and the reason once rendering has failed (after which
/// nothing more is tried: a machine that cannot draw one picture draws none).
///
/// OpenGL contexts belong to a thread: a studio draws on the thread that made it.
#[derive(Default)]
pub struct Studio {
    camera: Option<Camera>,
    missing: Option<String>,
}

impl Studio {
    pub fn new() -> Self {
        Self::default()
    }

    /// Makes the renderer for `scene`'s model (a renderer holds one model's meshes and
    /// textures: a new scene needs a new one; the old one is dropped first, so one context
    /// lives at a time).
    pub fn load(&mut self, scene: &Scene) -> Result<(), ExperimentError> {
        if self.missing.is_some() {
            return Ok(());
        }
        self.camera = None;
        match Camera::new(scene, WIDTH, HEIGHT) {
            Ok(c) => self.camera = Some(c),
            Err(SimError::Render { reason }) => self.missing = Some(reason),
            Err(e) => return Err(e.into()),
        }
        Ok(())
    }

    /// Whether pictures can still be drawn.
    pub fn ready(&self) -> bool {
        self.missing.is_none() && self.camera.is_some()
    }

    /// Draws `sim` as it is now into the PNG `path`, framing the middle of the palm and the
    /// object (the palm alone in a scene without an object). Returns whether it drew; a
    /// failure to draw is kept as the reason, never raised (the rendering is for a reader, the
    /// run goes on).
    pub fn shoot(&mut self, sim: &mut SimHand, framing: Framing, path: &Path) -> bool {
        let Some(camera) = self.camera.as_mut().filter(|_| self.missing.is_none()) else {
            return false;
        };
        let palm = sim.palm_pose().position();
        let at = match sim.object_pose() {
            Ok(o) => (palm + o.position()) / 2.0,
            Err(_) => palm,
        };
        let view = View {
            lookat: [at.x, at.y, at.z],
            distance: framing.distance,
            azimuth_deg: framing.azimuth_deg,
            elevation_deg: framing.elevation_deg,
        };
        match camera.snapshot(sim, view, path) {
            Ok(()) => true,
            Err(e) => {
                self.missing = Some(e.to_string());
                false
            }
        }
    }

    /// `drawn`, or why nothing could be.
    pub fn finish<T>(self, drawn: Vec<T>) -> Pictures<T> {
        match self.missing {
            Some(reason) => Pictures::Missing { reason },
            None => Pictures::Drawn(drawn),
        }
    }
}

/// Runs the grasp trial `spec` (a catalog trial: place, approach, close, lift, hold) in `sim`
/// on the trial's stream `rng` (where the run that is drawn again left it), drawing it at each
/// of `phases` into its file. Returns the trial's record and the phases drawn, in order.
pub fn rerun_drawn(
    studio: &mut Studio,
    sim: &mut SimHand,
    (spec, mut rng): (TrialSpec, ChaCha8Rng),
    config: &TrialConfig,
    phases: &[(TrialPhase, PathBuf)],
) -> Result<(GraspRecord, Vec<TrialPhase>), ExperimentError> {
    let mut drawn = Vec::new();
    let record = run_trial_observed(sim, &spec, config, &mut rng, &mut |p, s| {
        if let Some((_, path)) = phases.iter().find(|(q, _)| *q == p)
            && studio.shoot(s, THREE_QUARTER, path)
        {
            drawn.push(p);
        }
    })?;
    Ok((record, drawn))
}

/// The pads' names of `hand`, in the order of its tactile frames.
pub fn pad_names(hand: &HandModel) -> Vec<String> {
    hand.pads.iter().map(|p| p.name.clone()).collect()
}

/// Draws the first stable and the first failed grasp of each of `objects` in `records` (a
/// dataset collected with `params`, exploration protocol) into `out/grasp_<object>_<n>.png`.
/// Rendering that cannot start is reported as [`Pictures::Missing`], not as an error. A trial
/// that cannot be rerun is an error.
pub fn grasp_pictures(
    catalog: &Catalog,
    params: &CollectionParams,
    records: &[GraspRecord],
    objects: &[&str],
    out: &Path,
) -> Result<Pictures, ExperimentError> {
    let hand = HandModel::resolve(&params.hand)?;
    let mut studio = Studio::new();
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
        studio.load(&scene)?;
        for record in picks.into_iter().flatten() {
            if !studio.ready() {
                break;
            }
            let image = out.join(format!("grasp_{object}_{}.png", record.trial.index));
            let mut sim = SimHand::new(scene.clone());
            let trial = explored_spec(record, &hand, &spec, &params.trial)?;
            let (rerun, shots) = rerun_drawn(
                &mut studio,
                &mut sim,
                trial,
                &params.trial,
                &[(TrialPhase::Closed, image.clone())],
            )?;
            if shots.is_empty() {
                if studio.ready() {
                    return Err(ExperimentError::Params(format!(
                        "{object} trial {}: the rerun never closed the hand",
                        record.trial.index
                    )));
                }
                break;
            }
            drawn.push(GraspPicture {
                object: object.to_string(),
                trial: record.trial,
                verdict: record.outcome.verdict,
                image,
                tactile: record.tactile.clone(),
                pads: pad_names(&hand),
                reproduced: rerun.outcome.verdict == record.outcome.verdict,
            });
        }
    }
    Ok(studio.finish(drawn))
}

/// The trial an exploration dataset's `record` came from (its seeded draws, made again), and
/// its stream as the draws left it (the trial goes on drawing from it, as the collection did).
pub fn explored_spec(
    record: &GraspRecord,
    hand: &HandModel,
    object: &tactus_sim::ObjectSpec,
    config: &TrialConfig,
) -> Result<(TrialSpec, ChaCha8Rng), ExperimentError> {
    let mut rng = record.trial.rng();
    let spec = exploration_spec(&mut rng, record.trial, hand, object, config)?;
    Ok((spec, rng))
}
