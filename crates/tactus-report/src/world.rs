//! The simulated world's datasets for reading: trials and verdicts per object and
//! configuration, and the demo's section that shows them.
use std::path::Path;

use tactus_experiments::pictures::{GraspPicture, Pictures};
use tactus_experiments::world::{DatasetMix, WorldResults};
use tactus_io::summary::Summary;
use tactus_sim::collect::Protocol;

use crate::error::ReportError;
use crate::html::Report;
use crate::plot::{Chart, HeatmapGrid, render};
use crate::table::{Cell, Table};

/// The table of a dataset's mix: trials and verdicts per object and configuration.
pub fn mix_table(title: &str, s: &Summary) -> Result<Table, ReportError> {
    let mut t = Table::new(title, tactus_io::summary::COLUMNS);
    for ((object, config), c) in &s.groups {
        t.push_row(vec![
            Cell::text(object),
            Cell::text(config.as_str()),
            Cell::int(c.trials as i64),
            Cell::int(c.verdicts[0] as i64),
            Cell::int(c.verdicts[1] as i64),
            Cell::int(c.verdicts[2] as i64),
            Cell::int(c.verdicts[3] as i64),
            Cell::percent(c.stable_share(), 0),
            Cell::int(c.spikes as i64),
        ])?;
    }
    t.push_row(vec![
        Cell::text("all"),
        Cell::text("all"),
        Cell::int(s.total.trials as i64),
        Cell::int(s.total.verdicts[0] as i64),
        Cell::int(s.total.verdicts[1] as i64),
        Cell::int(s.total.verdicts[2] as i64),
        Cell::int(s.total.verdicts[3] as i64),
        Cell::percent(s.total.stable_share(), 0),
        Cell::int(s.total.spikes as i64),
    ])?;
    Ok(t)
}

/// The tactile frame of a picture as heat maps, one panel per pad, on the sensors' counts.
pub fn tactile_grid(p: &GraspPicture) -> HeatmapGrid {
    crate::pictures::tactile_grid(
        format!("{} trial {}: the pads' counts", p.object, p.trial.index),
        &p.tactile,
        &p.pads,
        "counts",
    )
}

/// The world's section of the demo report; pictures and heat maps are written into `out`.
pub fn section(report: &mut Report, r: &WorldResults, out: &Path) -> Result<(), ReportError> {
    let s = report.section("The simulated world (papers 001 and 002)");
    s.paragraph(
        "A Schunk SDH-2-like hand with six DSA tactile pads grasps catalog objects on a table: \
         preshape open, guarded approach, constant closing torque until the fingers stop, record, \
         lift 5 cm, hold. A grasp is stable unless the object slips more than 1 cm, rotates more \
         than 10 degrees in the hand, or falls.",
    );
    for d in &r.datasets {
        s.table(mix_table(&d.title, &d.summary)?);
        s.paragraph(d.collection.to_string());
        s.command(collect_command(d));
    }
    match &r.pictures {
        Pictures::Drawn(pictures) => {
            for p in pictures {
                let grid = Chart::from(tactile_grid(p));
                let chart = render(
                    &grid,
                    &out.join(format!("tactile_{}_{}", p.object, p.trial.index)),
                )?;
                s.picture(
                    &p.image,
                    Some(&chart),
                    format!(
                        "{}, trial {}: the hand closed, before the lift; the grasp was {} ({}). \
                         Right: the frame the dataset holds for it (DSA counts).{}",
                        p.object,
                        p.trial.index,
                        if p.verdict.is_stable() {
                            "stable"
                        } else {
                            "not stable"
                        },
                        p.verdict.as_str(),
                        if p.reproduced {
                            ""
                        } else {
                            " The rerun drawn here ended otherwise than the recorded trial."
                        }
                    ),
                );
            }
        }
        Pictures::Missing { reason } => crate::pictures::missing(s, "the grasps", reason),
    }
    Ok(())
}

/// The `tactus sim collect` command that makes dataset `d` on its own.
pub fn collect_command(d: &DatasetMix) -> String {
    let join = |parts: Vec<String>| parts.join(",");
    let objects = join(d.counts.iter().map(|(o, _)| o.clone()).collect());
    let per_object = join(d.counts.iter().map(|(_, n)| n.to_string()).collect());
    let mut cmd = format!(
        "tactus sim collect --hand {} --objects {objects} --per-object {per_object} --seed {}",
        d.params.hand, d.params.seed
    );
    if let Protocol::Edge { direction, extent } = &d.params.protocol {
        let dir = join(direction.iter().map(|v| v.to_string()).collect());
        cmd.push_str(&format!(
            " --protocol edge --edge-direction {dir} --edge-extent {extent}"
        ));
    }
    cmd.push_str(&format!(" --out {}", d.file));
    cmd
}
