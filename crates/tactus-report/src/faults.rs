//! The fault table of `tactus control faults`: per fault class and phase, how often the
//! monitor detected it, how fast, and what became of the object; the fault-free trials' false
//! alarms beside it.
use std::path::{Path, PathBuf};

use serde::Serialize;
use tactus_experiments::control::faults::{FalseAlarms, FaultResults, FaultRow, FaultsConfig};

use crate::error::ReportError;
use crate::html::{Headline, Section};
use crate::table::{Cell, Table, Value};

/// The table's title.
pub fn title(r: &FaultResults) -> String {
    format!(
        "Faults injected into the improved controller's hand: {} trials per object, fault and \
         phase, objects {} (seed {})",
        r.trials,
        r.config.objects.join(", "),
        r.seed
    )
}

/// One row per fault class and phase.
pub fn faults_table(title: &str, rows: &[FaultRow]) -> Result<Table, ReportError> {
    let mut t = Table::new(
        title,
        [
            "fault",
            "phase",
            "twin held",
            "reached",
            "detected",
            "right class",
            "delay cycles (p50)",
            "dropped",
            "crushed",
            "safe state",
            "unexplained drops",
            "responses",
        ],
    )
    .with_note(
        "Twin held: trials whose fault-free twin (same object and draws) picked the object and \
         kept it; reached: those whose script reached the phase, so that the fault began; the \
         shares are of these. Detected: the monitor reported a fault at or after the fault's start \
         (right class: the injected one). Delay: sensor cycles (20 Hz) from the fault's start \
         to the report. Dropped: the object left the hand before the hand let go. Safe state: a \
         critical fault detected and nothing dropped or crushed; a masked one (dropped \
         samples, spikes) survived without a drop or a crush. Unexplained drops: drops with no \
         fault report.",
    );
    for r in rows {
        let responses: Vec<String> = r
            .responses
            .iter()
            .map(|(k, n)| format!("{k} {n}"))
            .collect();
        t.push_row(vec![
            Cell::text(&r.fault),
            Cell::text(&r.phase),
            Cell::int(r.twin_held as i64),
            Cell::int(r.reached as i64),
            Cell::percent(r.detected, 0),
            Cell::percent(r.right_class, 0),
            r.median_delay_cycles
                .map_or_else(Cell::missing, |d| Cell::real(d, 1)),
            Cell::percent(r.dropped, 0),
            Cell::percent(r.crushed, 0),
            Cell::percent(r.safe_state, 0),
            Cell::int(r.unexplained_drops as i64),
            if responses.is_empty() {
                Cell::missing()
            } else {
                Cell::text(responses.join(", "))
            },
        ])?;
    }
    Ok(t)
}

/// The fault-free trials: how many reported a fault.
pub fn false_alarm_table(title: &str, rows: &[FalseAlarms]) -> Result<Table, ReportError> {
    let mut t = Table::new(title, ["object", "trials", "false alarms", "classes"]).with_note(
        "Fault-free trials of the same controller on the same draws: any fault report is a \
         false alarm.",
    );
    for r in rows {
        let classes: Vec<String> = r.classes.iter().map(|(k, n)| format!("{k} {n}")).collect();
        t.push_row(vec![
            Cell::text(&r.object),
            Cell::int(r.trials as i64),
            Cell::int(r.false_alarms as i64),
            if classes.is_empty() {
                Cell::missing()
            } else {
                Cell::text(classes.join(", "))
            },
        ])?;
    }
    Ok(t)
}

/// The rows as CSV.
pub fn faults_csv(rows: &[FaultRow]) -> Result<String, ReportError> {
    let header = [
        "fault",
        "phase",
        "trials",
        "twin_held",
        "reached",
        "detected",
        "right_class",
        "median_delay_cycles",
        "dropped",
        "crushed",
        "safe_state",
        "unexplained_drops",
    ]
    .map(String::from);
    let lines = rows.iter().map(|r| {
        [
            r.fault.clone(),
            r.phase.clone(),
            r.trials.to_string(),
            r.twin_held.to_string(),
            r.reached.to_string(),
            r.detected.to_string(),
            r.right_class.to_string(),
            r.median_delay_cycles
                .map_or_else(String::new, |d| d.to_string()),
            r.dropped.to_string(),
            r.crushed.to_string(),
            r.safe_state.to_string(),
            r.unexplained_drops.to_string(),
        ]
    });
    Ok(tactus_io::csv::to_string(&header, lines)?)
}

/// What `faults.json` holds: the table's figures, without the trials behind them.
#[derive(Serialize)]
struct FaultsJson<'a> {
    seed: u64,
    trials: usize,
    sensor_rate_hz: f64,
    config: &'a FaultsConfig,
    rows: &'a [FaultRow],
    false_alarms: &'a [FalseAlarms],
}

/// Writes `faults.csv` and `faults.json` into `out`; returns their paths.
pub fn write(out: &Path, r: &FaultResults) -> Result<[PathBuf; 2], ReportError> {
    std::fs::create_dir_all(out).map_err(|e| ReportError::io(out, e))?;
    let csv = out.join("faults.csv");
    let json = out.join("faults.json");
    tactus_io::atomic::write(&csv, faults_csv(&r.rows)?.as_bytes())?;
    let body = FaultsJson {
        seed: r.seed,
        trials: r.trials,
        sensor_rate_hz: r.sensor_rate_hz,
        config: &r.config,
        rows: &r.rows,
        false_alarms: &r.false_alarms,
    };
    let text = serde_json::to_string_pretty(&body)
        .map_err(|e| ReportError::io(&json, std::io::Error::other(e)))?;
    tactus_io::atomic::write(&json, text.as_bytes())?;
    Ok([csv, json])
}

/// The fault table's part of the pick-and-place section: writes `faults.csv` and
/// `faults.json` into `out`, two headlines and the two tables.
pub fn section(s: &mut Section, f: &FaultResults, out: &Path) -> Result<(), ReportError> {
    write(out, f)?;
    s.paragraph(
        "Faults, injected through tactus_sim::faults::Faulty while the hand closes, lifts and \
         holds, and places: the improved controller's monitor \
         (tactus_grasp::controller::monitor) names each and goes to the safe state of its \
         phase (closing: open; holding: keep the grip and stop the arm; placing: keep the grip \
         and set down; lost samples and spikes: masked). Run `tactus control faults` for every \
         object.",
    );
    s.command(format!(
        "tactus control faults --trials {} --seed {} --out DIR",
        f.trials, f.seed
    ));
    let reached: usize = f.rows.iter().map(|r| r.reached).sum();
    let detected = (reached > 0).then(|| {
        f.rows
            .iter()
            .map(|r| r.detected * r.reached as f64)
            .sum::<f64>()
            / reached as f64
    });
    s.headline(Headline {
        figure: format!(
            "faults: detected ({reached} faulty trials, {} classes)",
            f.config.faults.len()
        ),
        paper: None,
        faithful: None,
        improved: detected.map(|v| Value::percent(v, 0)),
        peer: None,
    });
    let alarms: usize = f.false_alarms.iter().map(|a| a.false_alarms).sum();
    let clean: usize = f.false_alarms.iter().map(|a| a.trials).sum();
    s.headline(Headline {
        figure: format!("faults: false alarms in {clean} fault-free trials"),
        paper: None,
        faithful: None,
        improved: Some(Value::Int(alarms as i64)),
        peer: None,
    });
    s.table(faults_table(&title(f), &f.rows)?);
    s.table(false_alarm_table(
        "False alarms on fault-free trials",
        &f.false_alarms,
    )?);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn results() -> FaultResults {
        let row = |fault: &str, phase: &str, reached: usize, detected: f64| FaultRow {
            fault: fault.into(),
            phase: phase.into(),
            trials: 10,
            twin_held: 6,
            reached,
            detected,
            right_class: detected,
            median_delay_cycles: (detected > 0.0).then_some(3.0),
            dropped: 0.5,
            crushed: 0.0,
            safe_state: 0.5,
            unexplained_drops: 0,
            responses: BTreeMap::from([("open".to_string(), reached)]),
        };
        FaultResults {
            seed: 4,
            trials: 10,
            sensor_rate_hz: 20.0,
            config: FaultsConfig::default(),
            rows: vec![
                row("nan", "close", 6, 1.0),
                row("accel_noise", "replace", 2, 0.0),
            ],
            false_alarms: vec![FalseAlarms {
                object: "pringles_can".into(),
                trials: 10,
                false_alarms: 1,
                classes: BTreeMap::from([("dead".to_string(), 1)]),
            }],
            results: vec![],
        }
    }

    /// The files and the headlines carry the figures: the detected share weighted by the
    /// trials each row reached (6 of 8 here), the false alarms summed.
    #[test]
    fn the_section_writes_the_rows_and_weights_the_headline_by_reached_trials() {
        let dir = tempfile::tempdir().unwrap();
        let mut report = crate::Report::new("test");
        let s = report.section("faults");
        section(s, &results(), dir.path()).unwrap();
        let json: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.path().join("faults.json")).unwrap())
                .unwrap();
        assert_eq!(json["rows"][0]["fault"], "nan");
        assert_eq!(json["rows"][1]["reached"], 2);
        assert_eq!(json["false_alarms"][0]["false_alarms"], 1);
        let csv = std::fs::read_to_string(dir.path().join("faults.csv")).unwrap();
        assert_eq!(csv.lines().count(), 3, "{csv}");
        assert!(
            csv.lines()
                .nth(1)
                .unwrap()
                .starts_with("nan,close,10,6,6,1,"),
            "{csv}"
        );
        let text = serde_json::to_string(&report).unwrap();
        assert!(text.contains("faults: detected (8 faulty trials"), "{text}");
        assert!(text.contains("0.75"), "weighted detected share: {text}");
        assert!(
            text.contains("false alarms in 10 fault-free trials"),
            "{text}"
        );
    }
}
