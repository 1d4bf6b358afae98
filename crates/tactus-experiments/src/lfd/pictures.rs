//! Pictures of the mapped robot postures: as the simulation check drives each scheme's mapped
//! posture of a power grasp on its hand (the first test demonstration's), the hand is drawn
//! where the posture left it, beside the pads' reading and with the fingers on the object.
use std::path::Path;

use tactus_core::{Hand, HandReading};

use super::simulate::{PostureRun, Source, hand_of};
use super::{LfdConfig, LfdResult};
use crate::error::ExperimentError;
use crate::pictures::{Framing, Pictures, Series, Shot, Studio, pad_names};

/// Where the camera stands (see [`Framing`]): the hand and the cylinder on its palm whole, from
/// high enough above that the fingers closing over the cylinder show.
pub const FRAMING: Framing = Framing {
    distance: 0.5,
    azimuth_deg: 315.0,
    elevation_deg: -50.0,
};

/// The experiment of [`super::run`] with `cfg` and `seed`, drawing the first mapped posture of
/// each power grasp on each hand (under the first scheme that drives it) into
/// `out/lfd_<scheme>_<grasp>.png`.
pub fn run_pictured(
    cfg: &LfdConfig,
    seed: u64,
    out: &Path,
) -> Result<(LfdResult, Pictures<Series>), ExperimentError> {
    let mut studio = Studio::new();
    let mut loaded: Option<(&'static str, &'static str)> = None;
    let mut drawn: Vec<(&'static str, &'static str)> = Vec::new();
    let mut shots = Vec::new();
    let mut failure = None;
    let result = super::run_watched(cfg, seed, &mut |run: PostureRun| {
        if run.source != Source::Mapped || run.index != 0 || failure.is_some() {
            return;
        }
        let hand = hand_of(run.teacher.scheme).name();
        // The first scheme of each hand: a handful of pictures, each hand's grasps.
        if drawn.contains(&(hand, run.grasp.name())) {
            return;
        }
        drawn.push((hand, run.grasp.name()));
        if loaded != Some((hand, run.grasp.name())) {
            loaded = Some((hand, run.grasp.name()));
            if let Err(e) = studio.load(run.sim.scene()) {
                failure = Some(e);
                return;
            }
        }
        let scheme = match run.teacher.correspondence {
            Some(c) => format!("{}_{}", run.teacher.scheme.name(), c.name()),
            None => run.teacher.scheme.name().to_string(),
        };
        let image = out.join(format!("lfd_{scheme}_{}.png", run.grasp.name()));
        let mut reading = HandReading::for_spec(run.sim.spec());
        let tactile = run.sim.read(&mut reading).ok().map(|()| reading.tactile);
        if studio.shoot(run.sim, FRAMING, &image) {
            let fingers = run.fingers;
            let on: Vec<&str> = fingers
                .iter()
                .zip(&run.outcome.on_object)
                .filter(|(_, on)| **on)
                .map(|(f, _)| f.as_str())
                .collect();
            shots.push(Shot {
                image,
                label: format!(
                    "{scheme}, {}: on the {} hand ({} stand-in), posture {} degrees; {} of {} \
                     fingers on the object ({}){}",
                    run.grasp.name(),
                    hand,
                    run.grasp.object(),
                    run.posture
                        .iter()
                        .map(|d| format!("{d:.0}"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    run.outcome.fingers_on_object,
                    fingers.len(),
                    if on.is_empty() {
                        "none".to_string()
                    } else {
                        on.join(", ")
                    },
                    if run.outcome.fingers_collided {
                        "; two fingers ran into each other"
                    } else {
                        ""
                    }
                ),
                tactile,
                pads: pad_names(&run.sim.scene().hand),
                unit: "counts".into(),
            });
        }
    });
    if let Some(e) = failure {
        return Err(e);
    }
    let result = result?;
    // Drawn in the run itself, not in a rerun: nothing to differ from.
    let series = Series {
        title: "The mapped postures of the power grasps (the first test demonstration's, as \
                the network maps the glove)"
            .into(),
        reproduced: true,
        shots,
    };
    Ok((result, studio.finish(vec![series])))
}
