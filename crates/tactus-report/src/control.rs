//! Paper 003's results for reading: the pick-and-place table and where its trials went wrong,
//! the same as CSV, the replays of the recordings as charts (Fig. 3.1 and 3.2's analogues), and
//! the demo's section that gathers them.
use std::path::{Path, PathBuf};
use tactus_experiments::pictures::{Pictures, Series};

use tactus_experiments::control::trial::{ScriptStage, TrialMetrics};
use tactus_experiments::control::{ClassSummary, ControlResults, LOSS_STAGES, Tallies};
use tactus_grasp::replay::{Replay, ReplayRequest};

use crate::error::ReportError;
use crate::html::{Headline, Report};
use crate::plot::{
    EventMarker, Rendered, TimeSeriesChart, TimeSeriesPanel, TimeSeriesTrace, render,
};
use crate::table::{Cell, Table, Value};

/// The title of the pick-and-place table of `trials` trials per object and controller.
pub fn summary_title(hand: &str, rate_hz: f64, trials: usize, seed: u64) -> String {
    format!(
        "Paper 003: pick and place on a simulated {hand} at {rate_hz} Hz, {trials} trials per \
         object and controller (seed {seed})"
    )
}

/// Writes `pick_place_summary.csv` and `pick_place_trials.csv` into `out`; returns their paths.
pub fn write_csvs(
    out: &Path,
    summaries: &[ClassSummary],
    results: &[TrialMetrics],
) -> Result<[PathBuf; 2], ReportError> {
    std::fs::create_dir_all(out).map_err(|e| ReportError::io(out, e))?;
    let summary = out.join("pick_place_summary.csv");
    let trials = out.join("pick_place_trials.csv");
    tactus_io::atomic::write(&summary, summary_csv(summaries)?.as_bytes())?;
    tactus_io::atomic::write(&trials, trials_csv(results)?.as_bytes())?;
    Ok([summary, trials])
}

/// [`write_csvs`] of trials taken one at a time from `trials` (in the table's order), holding
/// one at a time and the classes' tallies: the same bytes. The first error of `trials` stops
/// it, leaves both files as they were and is returned inside; the outer error is a file's.
/// Returns the tallies and the files' paths.
#[allow(clippy::type_complexity)]
pub fn write_csvs_streamed<E>(
    out: &Path,
    trials: impl IntoIterator<Item = Result<TrialMetrics, E>>,
) -> Result<Result<(Tallies, [PathBuf; 2]), E>, ReportError> {
    std::fs::create_dir_all(out).map_err(|e| ReportError::io(out, e))?;
    let summary = out.join("pick_place_summary.csv");
    let trials_path = out.join("pick_place_trials.csv");
    let mut tallies = Tallies::default();
    let rows = trials.into_iter().map(|t| {
        t.map(|t| {
            tallies.add(&t);
            trial_row(&t)
        })
    });
    if let Err(e) = tactus_io::csv::try_write(&trials_path, &trials_header(), rows)? {
        return Ok(Err(e));
    }
    let csv = summary_csv(&tallies.summaries())?;
    tactus_io::atomic::write(&summary, csv.as_bytes())?;
    Ok(Ok((tallies, [summary, trials_path])))
}

/// The file name of the Foxglove layout written beside the recordings.
pub const FOXGLOVE_LAYOUT: &str = "foxglove_layout.json";

/// A Foxglove layout for the controller's recordings (import it in Foxglove's layout menu, then
/// open a recording): the fingers' observed and desired pressure (`F_obs`, `F_des`) and the slip
/// cue against its threshold as plots, the controller's phase as state transitions, the events
/// as raw messages. The paths are the recording's channels
/// (`tactus_grasp::recording::CYCLE_TOPIC`, `EVENT_TOPIC`) and `CycleRecord`'s fields; the
/// layout follows Foxglove's exported-layout JSON (`configById` of panels and a `layout` tree of
/// splits).
pub fn foxglove_layout(fingers: usize) -> serde_json::Value {
    use tactus_grasp::recording::{CYCLE_TOPIC, EVENT_TOPIC};
    let path = |field: &str| serde_json::json!({ "value": format!("{CYCLE_TOPIC}.{field}"), "enabled": true, "timestampMethod": "receiveTime" });
    let mut pressures = Vec::new();
    for f in 0..fingers {
        pressures.push(path(&format!("f_obs[{f}]")));
        pressures.push(path(&format!("f_des[{f}]")));
    }
    serde_json::json!({
        "configById": {
            "Plot!pressures": {
                "title": "F_obs and F_des per finger (counts)",
                "paths": pressures,
                "showLegend": true,
            },
            "Plot!slip": {
                "title": "slip cue and threshold",
                "paths": [path("slip_magnitude"), path("slip_threshold"), path("slip_bandpass")],
                "showLegend": true,
            },
            "StateTransitions!phase": {
                "paths": [{ "value": format!("{CYCLE_TOPIC}.phase"), "timestampMethod": "receiveTime" }],
            },
            "RawMessages!events": { "topicPath": EVENT_TOPIC },
        },
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": { "speed": 1.0 },
        "layout": {
            "direction": "row",
            "splitPercentage": 65,
            "first": {
                "direction": "column",
                "splitPercentage": 60,
                "first": "Plot!pressures",
                "second": "Plot!slip",
            },
            "second": {
                "direction": "column",
                "splitPercentage": 30,
                "first": "StateTransitions!phase",
                "second": "RawMessages!events",
            },
        },
    })
}

/// Paper 003's section of the demo report: the table, where the trials went wrong, the CSV
/// files and the replays' figures, written into `out`.
/// Paper 003's section; `pictures` are one trial's stages
/// (`tactus_experiments::control::demo_pictures`).
pub fn section(
    report: &mut Report,
    r: &ControlResults,
    pictures: &Pictures<Series>,
    out: &Path,
) -> Result<(), ReportError> {
    write_csvs(out, &r.summaries, &r.results)?;
    let fingers = r.recordings.first().map_or(0, |rec| rec.fingers);
    let layout =
        serde_json::to_vec_pretty(&foxglove_layout(fingers)).map_err(|e| ReportError::Report {
            title: FOXGLOVE_LAYOUT.into(),
            reason: e.to_string(),
        })?;
    tactus_io::atomic::write(&out.join(FOXGLOVE_LAYOUT), &layout)?;
    let mut figures = Vec::new();
    for rec in &r.recordings {
        figures.extend(replay_figures(
            &rec.replay,
            &rec.request,
            &out.join(rec.experiment.stem()),
        )?);
    }
    let s = report.section("Paper 003: the tactile pick-and-place controller");
    s.paragraph(
        "A simulated ReFlex TakkTile 2 (tendon-driven fingers with compliant flexures, 14 \
         TakkTile sensors a finger read at 20 Hz, a palm accelerometer) picks each object from \
         the table, carries it through a hold point where it is knocked and pulled, and places \
         it on a platform. The faithful controller uses Table 2.1 as printed; the improved one \
         is tactus_experiments::control::improved() (a grip of three times the contact \
         pressure, a slip threshold that can fire at 20 Hz, a placement detector that waits \
         out the arm's start of descent). Both run the same seeded trials. Run `tactus control \
         table` for the full 50 trials per class.",
    );
    s.command(format!(
        "tactus control table --trials {} --seed {} --out DIR",
        r.trials, r.seed
    ));
    let success = |object: &str, controller: &str| {
        r.summaries
            .iter()
            .find(|c| c.object == object && c.controller == controller)
            .and_then(|c| c.share(c.success))
            .map(|v| Value::percent(v, 0))
    };
    let mut objects: Vec<&str> = Vec::new();
    for c in &r.summaries {
        if !objects.contains(&c.object.as_str()) {
            objects.push(&c.object);
        }
    }
    for object in objects {
        s.headline(Headline {
            figure: format!("pick and place, {object}: placed ({} trials)", r.trials),
            paper: None,
            faithful: success(object, "faithful"),
            improved: success(object, "improved"),
            peer: None,
        });
    }
    s.table(summary_table(
        &summary_title(&r.cfg.hand, r.cfg.sensor_rate_hz, r.trials, r.seed),
        &r.summaries,
    )?);
    s.table(stages_table(
        "Where the pick-and-place trials went wrong",
        &Tallies::of(&r.results),
    )?);
    for (f, caption) in &figures {
        s.figure(f, caption.clone());
    }
    s.paragraph(format!(
        "The recordings (control_a.mcap, control_b.mcap) open in Foxglove; {FOXGLOVE_LAYOUT} \
         beside them is a layout of their pressures, slip cue, phases and events (import it from \
         Foxglove's layout menu)."
    ));
    s.paragraph(
        "One trial drawn again stage by stage (its draws are seeded), each moment beside the \
         TakkTile pressures the controller read then, one strip of cells a finger.",
    );
    crate::pictures::series(s, pictures, "the pick-and-place stages", out)?;
    crate::faults::section(s, &r.faults, out)
}

/// Where the trials went wrong, one row per object and controller: how many picked objects
/// were lost in each stage of the script, and in which stages the crushed ones took their peak
/// finger force.
pub fn stages_table(title: &str, tallies: &Tallies) -> Result<Table, ReportError> {
    let lost = LOSS_STAGES.iter().map(|s| format!("lost: {}", s.name()));
    let columns: Vec<String> = ["object", "controller", "physics failed", "picked"]
        .into_iter()
        .map(String::from)
        .chain(lost)
        .chain(["crushed (peak force in)".to_string()])
        .collect();
    let mut t = Table::new(title, columns).with_note(
        "Counts of trials. Lost: the object left the hand (moved 4 cm in it, or touched the \
         table again) in that stage, picked or not (an object the lift leaves on the table is \
         lost in the lift). Crushed: the stages in which the crushed objects met their peak \
         force from one part of the hand (release: unloading, opening and the retreat).",
    );
    let int = |n: usize| Cell::int(n as i64);
    for g in &tallies.classes {
        let mut row = vec![
            Cell::text(&g.object),
            Cell::text(&g.controller),
            int(g.failures),
            int(g.picked),
        ];
        row.extend(g.lost.iter().map(|&n| int(n)));
        let crushed: Vec<String> = ScriptStage::ALL
            .iter()
            .zip(&g.crushed_in)
            .filter(|(_, n)| **n > 0)
            .map(|(stage, n)| format!("{} {n}", stage.name()))
            .collect();
        row.push(if crushed.is_empty() {
            Cell::missing()
        } else {
            Cell::text(crushed.join(", "))
        });
        t.push_row(row)?;
    }
    Ok(t)
}

/// The pick-and-place table: one row per object and controller, shares of all trials (a trial
/// whose physics failed counts as one that did nothing).
pub fn summary_table(title: &str, rows: &[ClassSummary]) -> Result<Table, ReportError> {
    let mut t = Table::new(
        title,
        [
            "object",
            "controller",
            "trials",
            "physics failed",
            "picked",
            "dropped",
            "early release",
            "crushed",
            "slipped",
            "slip detected",
            "recovered",
            "touch-down",
            "delay ms (p50/p90)",
            "upright",
            "impact N",
            "success",
        ],
    )
    .with_note(
        "Shares of all trials; a trial whose physics failed counts as one that picked, placed \
         and detected nothing. Dropped: the object left the hand before the hand let go. Early release: the \
         hand let go (Unload) before the object touched the platform. Slipped: it moved 5 mm in \
         the hand during the carry and hold (ground truth). Slip detected: trials with a \
         controller slip event; recovered: those picked and not dropped. Touch-down: reported at or after \
         the true object-platform contact, with the delay. Impact: median peak object-platform \
         force. Success: picked, placed after a detected touch-down, not dropped or crushed, \
         left upright.",
    );
    for r in rows {
        let share = |k: usize| {
            r.share(k)
                .map_or_else(Cell::missing, |v| Cell::percent(v, 0))
        };
        let recovered = if r.slip_detected == 0 {
            Cell::missing()
        } else {
            Cell::percent(r.slip_recovered as f64 / r.slip_detected as f64, 0)
        };
        let delay = match (r.touch_down_delay_median, r.touch_down_delay_p90) {
            (Some(a), Some(b)) => Cell::text(format!("{:.0}/{:.0}", a * 1e3, b * 1e3)),
            _ => Cell::missing(),
        };
        t.push_row(vec![
            Cell::text(&r.object),
            Cell::text(&r.controller),
            Cell::int(r.trials as i64),
            Cell::int(r.failures as i64),
            share(r.picked),
            share(r.dropped),
            share(r.released_early),
            share(r.crushed),
            share(r.slipped),
            share(r.slip_detected),
            recovered,
            share(r.touch_down),
            delay,
            share(r.upright),
            r.impact_median
                .map_or_else(Cell::missing, |v| Cell::real(v, 1)),
            share(r.success),
        ])?;
    }
    Ok(t)
}

fn opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, |v| format!("{v}"))
}

/// The summaries as CSV: one line per object and controller, counts of trials (not shares), so
/// a reader can pool runs. Empty fields are undefined (no touch-down, no slip).
pub fn summary_csv(rows: &[ClassSummary]) -> Result<String, ReportError> {
    let header = [
        "object",
        "controller",
        "trials",
        "failures",
        "picked",
        "dropped",
        "released_early",
        "crushed",
        "slipped",
        "slip_detected",
        "slip_recovered",
        "touch_down",
        "touch_down_delay_median_s",
        "touch_down_delay_p90_s",
        "upright",
        "impact_median_n",
        "success",
    ]
    .map(String::from);
    let lines = rows.iter().map(|r| {
        [
            r.object.to_string(),
            r.controller.to_string(),
            r.trials.to_string(),
            r.failures.to_string(),
            r.picked.to_string(),
            r.dropped.to_string(),
            r.released_early.to_string(),
            r.crushed.to_string(),
            r.slipped.to_string(),
            r.slip_detected.to_string(),
            r.slip_recovered.to_string(),
            r.touch_down.to_string(),
            opt(r.touch_down_delay_median),
            opt(r.touch_down_delay_p90),
            r.upright.to_string(),
            opt(r.impact_median),
            r.success.to_string(),
        ]
    });
    Ok(tactus_io::csv::to_string(&header, lines)?)
}

/// Every trial as a CSV line: its draws and what it did.
pub fn trials_csv(results: &[TrialMetrics]) -> Result<String, ReportError> {
    Ok(tactus_io::csv::to_string(
        &trials_header(),
        results.iter().map(trial_row),
    )?)
}

fn trials_header() -> [String; 32] {
    [
        "object",
        "controller",
        "index",
        "peak_accel",
        "picked",
        "dropped",
        "lost_during",
        "released_early",
        "peak_finger_force_n",
        "peak_force_during",
        "peak_force_part",
        "crushed",
        "slips_detected",
        "in_hand_motion_m",
        "slipped",
        "true_contact_s",
        "touch_down_s",
        "touch_down_error_s",
        "peak_impact_n",
        "on_platform",
        "upright",
        "place_timed_out",
        "final_phase",
        "success",
        "failure",
        "fault_class",
        "fault_phase",
        "fault_response",
        "fault_time_s",
        "landing",
        "landing_during",
        "fell_during",
    ]
    .map(String::from)
}

/// Trial `t`'s line of the trials CSV.
fn trial_row(t: &TrialMetrics) -> [String; 32] {
    [
        t.object.clone(),
        t.controller.clone(),
        t.setup.index.to_string(),
        t.setup.peak_accel.to_string(),
        t.picked.to_string(),
        t.dropped.to_string(),
        t.lost_during.map_or("", ScriptStage::name).to_string(),
        t.released_early.to_string(),
        t.peak_finger_force.to_string(),
        t.peak_force_during.name().to_string(),
        t.peak_force_part
            .map_or_else(|| "palm".to_string(), |k| format!("finger{}", k + 1)),
        t.crushed.to_string(),
        t.slips_detected.to_string(),
        t.in_hand_motion.to_string(),
        t.slipped.to_string(),
        opt(t.true_contact),
        opt(t.touch_down),
        opt(t.touch_down_error()),
        opt(t.peak_impact),
        t.on_platform.to_string(),
        t.upright.to_string(),
        t.place_timed_out.to_string(),
        t.final_phase.name().to_string(),
        t.success().to_string(),
        t.failure.clone().unwrap_or_default(),
        t.fault.map_or("", |f| f.class.name()).to_string(),
        t.fault.map_or("", |f| f.phase.name()).to_string(),
        t.fault.map_or(String::new(), |f| {
            format!("{:?}", f.response).to_lowercase()
        }),
        opt(t.fault.map(|f| f.time)),
        t.landing.map_or(String::new(), |l| {
            let on = if l.on_platform { "platform" } else { "table" };
            let how = if l.set_down { "set_down" } else { "drop" };
            format!("{how}_on_{on}")
        }),
        t.landing.map_or("", |l| l.during.name()).to_string(),
        t.fell_during.map_or("", ScriptStage::name).to_string(),
    ]
}
/// At most this many sensors go in one chart (the palette's colours).
const MAX_TRACES: usize = 8;

fn markers(r: &Replay) -> Vec<EventMarker> {
    let mut m: Vec<EventMarker> = Vec::new();
    let e = &r.events;
    for (times, label) in [
        (&e.contact, "contact"),
        (&e.release, "release"),
        (&e.touch_down, "touch-down"),
    ] {
        m.extend(times.iter().map(|&t| EventMarker::new(t, label)));
    }
    let (t0, t1) = (r.time[0], r.time[r.time.len() - 1]);
    m.retain(|e| e.time >= t0 && e.time <= t1);
    m.sort_by(|a, b| a.time.total_cmp(&b.time));
    m
}

/// The experiment A chart (Fig. 3.1's analogue): the finger's raw sensors, then one panel per
/// low-pass cutoff. Sensors that never rise above a few counts are left out when there are more
/// than the palette can tell apart; the caption says how many.
pub fn lowpass_chart(r: &Replay, title: &str) -> Result<(TimeSeriesChart, String), ReportError> {
    let peak = |s: &[f64]| s.iter().copied().fold(0.0, f64::max);
    let mut order: Vec<usize> = (0..r.pressure.len()).collect();
    order.sort_by(|&a, &b| peak(&r.pressure[b]).total_cmp(&peak(&r.pressure[a])));
    let mut shown: Vec<usize> = order.into_iter().take(MAX_TRACES).collect();
    shown.sort_unstable();
    let traces = |series: &[Vec<f64>]| -> Vec<TimeSeriesTrace> {
        shown
            .iter()
            .map(|&j| TimeSeriesTrace {
                name: format!("sensor {}", j + 1),
                values: series[j].clone(),
            })
            .collect()
    };
    let mut panels = vec![TimeSeriesPanel {
        title: "unfiltered".into(),
        y_label: "counts".into(),
        traces: traces(&r.pressure),
    }];
    for lp in &r.lowpass {
        panels.push(TimeSeriesPanel {
            title: format!("low-pass {} Hz", lp.cutoff_hz),
            y_label: "counts".into(),
            traces: traces(&lp.sensors),
        });
    }
    let left = r.pressure.len() - shown.len();
    let note = if left > 0 {
        format!(
            " The {left} least active of the finger's {} sensors are not drawn.",
            r.pressure.len()
        )
    } else {
        String::new()
    };
    Ok((
        TimeSeriesChart {
            title: title.into(),
            time_label: "time [s]".into(),
            time: r.time.clone(),
            panels,
            events: markers(r),
        },
        note,
    ))
}

/// The experiment B chart (Fig. 3.2's analogue): `|a|`, then `|a~|` at each high-pass cutoff.
pub fn highpass_chart(r: &Replay, title: &str) -> Result<TimeSeriesChart, ReportError> {
    let accel = r
        .accel_magnitude
        .as_ref()
        .ok_or_else(|| ReportError::InvalidChart {
            chart: title.into(),
            reason: "the recording has no palm acceleration to high-pass".into(),
        })?;
    let mut panels = vec![TimeSeriesPanel {
        title: "unfiltered".into(),
        y_label: "|a| [m/s^2]".into(),
        traces: vec![TimeSeriesTrace {
            name: "|a|".into(),
            values: accel.clone(),
        }],
    }];
    for hp in &r.highpass {
        panels.push(TimeSeriesPanel {
            title: format!("high-pass {} Hz", hp.cutoff_hz),
            y_label: "|a~| [m/s^2]".into(),
            traces: vec![TimeSeriesTrace {
                name: "|a~|".into(),
                values: hp.magnitude.clone(),
            }],
        });
    }
    Ok(TimeSeriesChart {
        title: title.into(),
        time_label: "time [s]".into(),
        time: r.time.clone(),
        panels,
        events: markers(r),
    })
}

/// Draws the charts of replay `r` (made with `request`) it calls for into `<stem>_lowpass`
/// and `<stem>_highpass` (SVG and PNG). Returns the rendered files with their captions.
pub fn replay_figures(
    r: &Replay,
    request: &ReplayRequest,
    stem: &Path,
) -> Result<Vec<(Rendered, String)>, ReportError> {
    let suffix = |s: &str| {
        let mut p = stem.as_os_str().to_owned();
        p.push(s);
        PathBuf::from(p)
    };
    let notes = r.notes.join(" ");
    let mut out = Vec::new();
    if !r.lowpass.is_empty() {
        let (chart, note) = lowpass_chart(
            r,
            &format!("Finger {} pressures, low-passed", request.finger + 1),
        )?;
        let rendered = render(&chart.into(), &suffix("_lowpass"))?;
        out.push((
            rendered,
            format!(
                "Paper 003 Fig. 3.1 analogue: first-order Butterworth low-pass of finger {}'s \
                 sensors at {:.0} Hz sampling; dotted lines mark contact and release.{note} \
                 {notes}",
                request.finger + 1,
                r.rate_hz
            ),
        ));
    }
    if !r.highpass.is_empty() {
        let chart = highpass_chart(r, "Palm acceleration, high-passed")?;
        let rendered = render(&chart.into(), &suffix("_highpass"))?;
        out.push((
            rendered,
            format!(
                "Paper 003 Fig. 3.2 analogue: |a~| of the palm acceleration through first-order \
                 Butterworth high-passes at {:.0} Hz sampling, against |a|; lines mark the \
                 controller's contact, touch-down and release events. {notes}",
                r.rate_hz
            ),
        ));
    }
    Ok(out)
}
