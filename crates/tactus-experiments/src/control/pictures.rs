//! Pictures of one pick-and-place trial's stages: the trial is run again (its draws are
//! seeded) and drawn as the arm's script enters each stage, beside the TakkTile pressures the
//! controller read at that moment.
use std::path::Path;

use tactus_grasp::controller::ControllerConfig;
use tactus_sim::Catalog;

use super::trial::{ScriptStage, TrialMetrics, run_trial_watched};
use super::{PickPlaceConfig, world};
use crate::error::ExperimentError;
use crate::pictures::{Pictures, Series, Shot, Studio, THREE_QUARTER, pad_names};

/// The stages drawn, and what each first moment shows.
pub const STAGES: [(ScriptStage, &str); 6] = [
    (
        ScriptStage::Grasp,
        "touch-down: the hand at the object after the guarded approach, the controller closing",
    ),
    (
        ScriptStage::Lift,
        "grasp closed and loaded: the arm begins the lift",
    ),
    (
        ScriptStage::Carry,
        "lifted: the carry to the hold point begins",
    ),
    (
        ScriptStage::Lowering,
        "carried above the platform: the replace command sent, the arm lowering",
    ),
    (
        ScriptStage::Release,
        "placed: the controller reported the touch-down and lets go",
    ),
    (
        ScriptStage::Finished,
        "released: the hand open, the arm retreated",
    ),
];

/// The trial drawn: the first trial of `controller` on `object` that placed it (else the first
/// that picked it up, else the first).
pub fn choose<'a>(
    results: &'a [TrialMetrics],
    object: &str,
    controller: &str,
) -> Option<&'a TrialMetrics> {
    let mine: Vec<&TrialMetrics> = results
        .iter()
        .filter(|r| r.object == object && r.controller == controller)
        .collect();
    mine.iter()
        .find(|r| r.success())
        .or_else(|| mine.iter().find(|r| r.picked))
        .or_else(|| mine.first())
        .copied()
}

/// Runs `trial` (one of `results`, made with `controller`) again and draws its [`STAGES`] into
/// `out/pick_place_<object>_<stage>.png`.
pub fn stage_pictures(
    catalog: &Catalog,
    cfg: &PickPlaceConfig,
    trial: &TrialMetrics,
    controller: &ControllerConfig,
    out: &Path,
) -> Result<Pictures<Series>, ExperimentError> {
    let w = world(catalog, cfg, &trial.object)?;
    let pads = pad_names(&w.scene.hand);
    let mut studio = Studio::new();
    studio.load(&w.scene)?;
    if !studio.ready() {
        return Ok(studio.finish(Vec::new()));
    }
    let mut shots = Vec::new();
    let rerun = run_trial_watched(
        &w,
        cfg,
        controller,
        &trial.controller,
        &trial.setup,
        &mut |stage, tactile, sim| {
            let Some((_, label)) = STAGES.iter().find(|(s, _)| *s == stage) else {
                return;
            };
            let image = out.join(format!("pick_place_{}_{}.png", trial.object, stage.name()));
            if studio.shoot(sim, THREE_QUARTER, &image) {
                shots.push(Shot {
                    image,
                    label: format!("{}: {label}", stage.name()),
                    tactile: Some(tactile.clone()),
                    pads: pads.clone(),
                    unit: "counts".into(),
                });
            }
        },
    )?;
    let series = Series {
        title: format!(
            "{}, {} controller, trial {} ({})",
            trial.object,
            trial.controller,
            trial.setup.index,
            if trial.success() {
                "placed"
            } else if trial.picked {
                "picked, not placed"
            } else {
                "not picked up"
            }
        ),
        reproduced: rerun == *trial,
        shots,
    };
    Ok(studio.finish(vec![series]))
}
