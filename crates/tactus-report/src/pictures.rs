//! Pictures of the simulation in a section: each drawn moment beside its tactile frame as heat
//! maps, one panel a pad, under the series' title; or why there are no pictures.
use std::path::Path;

use tactus_core::TactileFrame;
use tactus_experiments::pictures::{Pictures, Series, Shot};

use crate::error::ReportError;
use crate::html::Section;
use crate::plot::{Chart, HeatmapGrid, HeatmapPanel, render};

/// A tactile frame as heat maps, one panel a pad (`pads` names them, in order), on the frame's
/// own scale.
pub fn tactile_grid(
    title: String,
    frame: &TactileFrame,
    pads: &[String],
    unit: &str,
) -> HeatmapGrid {
    HeatmapGrid {
        title,
        value_label: unit.into(),
        value_range: None,
        columns: Some(3),
        panels: frame
            .arrays
            .iter()
            .zip(pads)
            .map(|(a, name)| HeatmapPanel {
                title: name.clone(),
                rows: a.length(),
                cols: a.width(),
                values: a.cells().to_vec(),
            })
            .collect(),
    }
}

/// Why `what` has no pictures: MuJoCo's offscreen renderer could not start.
pub fn missing(s: &mut Section, what: &str, reason: &str) {
    s.paragraph(format!(
        "No pictures of {what}: MuJoCo's offscreen renderer could not start here ({reason}). It \
         needs an OpenGL context through EGL; on a machine without a GPU, Mesa's EGL driver \
         (Debian: libegl-mesa0) provides a software one."
    ));
}

/// Adds `pictures` (of `what`, for the missing case) to `s`: per series its title, then each
/// shot with its tactile frame's heat maps (written into `out` beside the shot's PNG).
pub fn series(
    s: &mut Section,
    pictures: &Pictures<Series>,
    what: &str,
    out: &Path,
) -> Result<(), ReportError> {
    let drawn = match pictures {
        Pictures::Drawn(d) => d,
        Pictures::Missing { reason } => {
            missing(s, what, reason);
            return Ok(());
        }
    };
    for series in drawn {
        s.paragraph(format!(
            "{}.{}",
            series.title,
            if series.reproduced {
                ""
            } else {
                " The rerun drawn here ended otherwise than the recorded run."
            }
        ));
        for shot in &series.shots {
            let chart = match &shot.tactile {
                Some(frame) => Some(render(
                    &Chart::from(tactile_grid(
                        format!("{}: the pads' {}", moment(shot), shot.unit),
                        frame,
                        &shot.pads,
                        &shot.unit,
                    )),
                    &out.join(format!("tactile_{}", shot_stem(shot))),
                )?),
                None => None,
            };
            let beside = if chart.is_some() {
                format!(" Right: what the pads read then ({}).", shot.unit)
            } else {
                String::new()
            };
            s.picture(
                &shot.image,
                chart.as_ref(),
                format!("{}.{beside}", shot.label),
            );
        }
    }
    Ok(())
}

/// What the shot is, short (its label up to the first colon): the heat maps' title, kept
/// short so that the maps fit beside the picture.
fn moment(shot: &Shot) -> &str {
    shot.label.split(':').next().unwrap_or_default()
}

/// The shot's file name without its extension (names its heat maps).
fn shot_stem(shot: &Shot) -> String {
    shot.image
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}
