//! The fault table: every fault class of `configs/faults.toml` injected during every phase of
//! the pick-and-place (the grasp closing, the lift and hold, the placing), on the
//! pick-and-place objects, with the improved controller and its fault monitor
//! ([`tactus_grasp::controller::monitor`]); and the same controller's fault-free trials, whose
//! fault reports are false alarms.
//!
//! A fault begins `after` seconds into its stage of the arm's script and lasts to the end of
//! the trial. Only trials whose fault-free twin (the same object and draws) picked the object
//! and kept it, neither dropped nor crushed, and set it down upright (its landing no fall),
//! count: elsewhere the controller fails without any
//! fault, and a drop would say nothing about the fault. Judged on the simulation's ground truth: whether the monitor named a fault (any
//! class, and the right one), how many sensor cycles after the fault began, whether the object
//! was dropped (it fell from the hand before the hand let go; set down on the table on purpose
//! it was not, see [`tactus_sim::Landing`]) or crushed, and whether the trial
//! ended in a safe state (a critical fault detected, nothing dropped or crushed; a masked fault
//! survived without a drop or a crush).
use std::collections::BTreeMap;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use tactus_grasp::controller::{ControllerConfig, FaultClass, SafeResponse};
use tactus_sim::Catalog;
use tactus_sim::faults::FaultKind;

use super::trial::{InjectAt, Injection, ScriptStage, TrialMetrics, TrialSetup, run_faulty_trial};
use super::{PickPlaceConfig, world};
use crate::error::ExperimentError;
use crate::progress::Progress;

/// How far into its stage each fault begins (s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct After {
    pub close: f64,
    pub lift_hold: f64,
    pub replace: f64,
}

impl Default for After {
    fn default() -> Self {
        Self {
            close: 0.2,
            lift_hold: 0.3,
            replace: 0.2,
        }
    }
}

impl After {
    fn of(&self, at: InjectAt) -> f64 {
        match at {
            InjectAt::Close => self.close,
            InjectAt::LiftHold => self.lift_hold,
            InjectAt::Replace => self.replace,
        }
    }
}

/// The fault table's setup (defaults in `configs/faults.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FaultsConfig {
    pub objects: Vec<String>,
    pub after: After,
    /// The phases each fault is injected in (all three by default; fewer for a quicker look
    /// at some rows).
    pub phases: Vec<InjectAt>,
    /// One fault a class, with the size it is injected at.
    pub faults: Vec<FaultKind>,
}

impl Default for FaultsConfig {
    fn default() -> Self {
        Self {
            objects: super::CLASSES.iter().map(|s| s.to_string()).collect(),
            after: After::default(),
            phases: InjectAt::ALL.to_vec(),
            faults: vec![
                FaultKind::StuckMax {
                    pad: 0,
                    cell: Some(2),
                },
                FaultKind::Dead { pad: 1, cell: None },
                FaultKind::MotorPowerLoss { actuator: 0 },
                FaultKind::Dropped { probability: 0.5 },
                FaultKind::Stale,
                FaultKind::Spikes {
                    probability: 0.5,
                    counts: 255.0,
                },
                FaultKind::Nan { pad: 2 },
                FaultKind::Delay { seconds: 0.3 },
                FaultKind::Drift {
                    pad: 0,
                    counts_per_s: 40.0,
                },
                FaultKind::AccelStuck,
                FaultKind::AccelNoise { sd: 6.0 },
            ],
        }
    }
}

impl FaultsConfig {
    /// The table's first fault at its first phase: the injection `tactus control run --fault`
    /// reruns alone.
    pub fn first_injection(&self) -> Option<Injection> {
        let at = *self.phases.first()?;
        Some(Injection {
            kind: *self.faults.first()?,
            at,
            after: self.after.of(at),
        })
    }

    /// Parses a configuration from TOML (absent keys take the defaults, unknown keys are
    /// errors); `origin` (a file name) is named in the error.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, ExperimentError> {
        let cfg: Self =
            toml::from_str(text).map_err(|e| ExperimentError::Params(format!("{origin}: {e}")))?;
        if cfg.objects.is_empty() || cfg.faults.is_empty() || cfg.phases.is_empty() {
            return Err(ExperimentError::Params(format!(
                "{origin}: the fault table needs at least one object, one phase and one fault"
            )));
        }
        for (name, v) in [
            ("after.close", cfg.after.close),
            ("after.lift_hold", cfg.after.lift_hold),
            ("after.replace", cfg.after.replace),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ExperimentError::Params(format!(
                    "{origin}: {name} = {v} must be a finite time of at least 0 s"
                )));
            }
        }
        Ok(cfg)
    }
}

/// The class the monitor should name for an injected fault.
pub fn class_of(kind: &FaultKind) -> FaultClass {
    match kind {
        FaultKind::StuckMax { .. } => FaultClass::StuckMax,
        FaultKind::Dead { .. } => FaultClass::Dead,
        FaultKind::MotorPowerLoss { .. } => FaultClass::MotorPower,
        FaultKind::Dropped { .. } => FaultClass::Dropped,
        FaultKind::Stale => FaultClass::Stale,
        FaultKind::Spikes { .. } => FaultClass::Spikes,
        FaultKind::Nan { .. } => FaultClass::Nan,
        FaultKind::Delay { .. } => FaultClass::Delay,
        FaultKind::Drift { .. } => FaultClass::Drift,
        FaultKind::AccelStuck => FaultClass::AccelStuck,
        FaultKind::AccelNoise { .. } => FaultClass::AccelNoise,
    }
}

/// One trial of the table: the fault injected (none: a fault-free trial) and what happened.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FaultTrial {
    pub injection: Option<Injection>,
    pub metrics: TrialMetrics,
}

impl FaultTrial {
    /// The fault began (the script reached its stage).
    pub fn reached(&self) -> bool {
        self.metrics.fault_started.is_some()
    }

    /// The monitor reported a fault at or after the injected one began.
    pub fn detected(&self) -> bool {
        match (self.metrics.fault, self.metrics.fault_started) {
            (Some(f), Some(s)) => f.time >= s - 1e-9,
            _ => false,
        }
    }

    /// Sensor cycles from the fault's start to its report.
    pub fn delay_cycles(&self, rate_hz: f64) -> Option<f64> {
        let (f, s) = (self.metrics.fault?, self.metrics.fault_started?);
        self.detected().then_some((f.time - s) * rate_hz)
    }

    /// The object fell from the hand before the hand let go: it moved `drop_distance` in the
    /// hand, or met the table or the platform without being set down (not held then, too fast,
    /// or left tipped over; [`TrialMetrics::fell_during`]). A safe state that sets the object
    /// back down on the table has not dropped it.
    pub fn dropped(&self) -> bool {
        self.metrics.fell_during.is_some_and(|s| {
            !matches!(
                s,
                ScriptStage::Grasp | ScriptStage::Release | ScriptStage::Finished
            )
        })
    }

    /// Whether the trial ended safely (see the module's doc).
    pub fn safe(&self) -> bool {
        let intact = !self.dropped() && !self.metrics.crushed;
        match self.injection {
            Some(i) if class_of(&i.kind).critical() => self.detected() && intact,
            _ => intact,
        }
    }
}

/// One row of the table: a fault class injected in one phase, over every object and trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FaultRow {
    pub fault: String,
    pub phase: String,
    pub trials: usize,
    /// Trials whose fault-free twin picked and kept the object ...
    pub twin_held: usize,
    /// ... and in which the script reached the phase and the fault began; the shares below are
    /// of these.
    pub reached: usize,
    pub detected: f64,
    pub right_class: f64,
    pub median_delay_cycles: Option<f64>,
    pub dropped: f64,
    pub crushed: f64,
    pub safe_state: f64,
    /// Drops without a fault report before the trial ended.
    pub unexplained_drops: usize,
    /// The responses the controller chose, and how often.
    pub responses: BTreeMap<String, usize>,
}

/// The fault-free trials of one object: how many reported a fault (false alarms).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FalseAlarms {
    pub object: String,
    pub trials: usize,
    pub false_alarms: usize,
    pub classes: BTreeMap<String, usize>,
}

/// The table and every trial behind it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FaultResults {
    pub seed: u64,
    pub trials: usize,
    pub sensor_rate_hz: f64,
    pub config: FaultsConfig,
    pub rows: Vec<FaultRow>,
    pub false_alarms: Vec<FalseAlarms>,
    pub results: Vec<FaultTrial>,
}

fn response_name(r: SafeResponse) -> &'static str {
    match r {
        SafeResponse::Open => "open",
        SafeResponse::HoldStopArm => "hold_stop_arm",
        SafeResponse::SetDown => "set_down",
        SafeResponse::Continue => "continue",
        SafeResponse::Masked => "masked",
    }
}

fn share(n: usize, of: usize) -> f64 {
    if of == 0 { 0.0 } else { n as f64 / of as f64 }
}

/// Whether a fault-free trial picked the object and kept it: by the pick-and-place's
/// judgement and by the landing's (it did not fall, and set it down upright).
fn held(t: &TrialMetrics) -> bool {
    t.failure.is_none()
        && t.picked
        && !t.dropped
        && !t.crushed
        && t.lost_during.is_none()
        && t.fell_during.is_none()
}

fn row(
    fault: &FaultKind,
    at: InjectAt,
    trials: &[&FaultTrial],
    twin_held: &dyn Fn(&FaultTrial) -> bool,
    rate: f64,
) -> FaultRow {
    let eligible: Vec<&&FaultTrial> = trials.iter().filter(|t| twin_held(t)).collect();
    let reached: Vec<&&FaultTrial> = eligible.iter().copied().filter(|t| t.reached()).collect();
    let n = reached.len();
    let count = |f: &dyn Fn(&FaultTrial) -> bool| reached.iter().filter(|t| f(t)).count();
    let mut delays: Vec<f64> = reached
        .iter()
        .filter_map(|t| t.delay_cycles(rate))
        .collect();
    delays.sort_by(f64::total_cmp);
    let median = (!delays.is_empty()).then(|| {
        let m = delays.len() / 2;
        if delays.len() % 2 == 1 {
            delays[m]
        } else {
            0.5 * (delays[m - 1] + delays[m])
        }
    });
    let mut responses = BTreeMap::new();
    for t in reached.iter().filter(|t| t.detected()) {
        if let Some(f) = t.metrics.fault {
            *responses
                .entry(response_name(f.response).to_string())
                .or_insert(0) += 1;
        }
    }
    let class = class_of(fault);
    FaultRow {
        fault: class.name().to_string(),
        phase: at.name().to_string(),
        trials: trials.len(),
        twin_held: eligible.len(),
        reached: n,
        detected: share(count(&|t| t.detected()), n),
        right_class: share(
            count(&|t| t.detected() && t.metrics.fault.is_some_and(|f| f.class == class)),
            n,
        ),
        median_delay_cycles: median,
        dropped: share(count(&|t| t.dropped()), n),
        crushed: share(count(&|t| t.metrics.crushed), n),
        safe_state: share(count(&|t| t.safe()), n),
        unexplained_drops: count(&|t| t.dropped() && t.metrics.fault.is_none()),
        responses,
    }
}

/// Runs the table: `trials` per object for every fault and phase, and as many fault-free ones.
pub fn run(
    catalog: &Catalog,
    cfg: &PickPlaceConfig,
    faults: &FaultsConfig,
    controller: &ControllerConfig,
    trials: usize,
    seed: u64,
    progress: &dyn Progress,
) -> Result<FaultResults, ExperimentError> {
    let worlds = faults
        .objects
        .iter()
        .map(|o| world(catalog, cfg, o))
        .collect::<Result<Vec<_>, _>>()?;
    let mut jobs: Vec<(usize, Option<Injection>, TrialSetup)> = Vec::new();
    for (w_i, w) in worlds.iter().enumerate() {
        let s = tactus_core::seed::sub_seed(seed, &w.object.name);
        for i in 0..trials as u64 {
            let setup = TrialSetup::draw(cfg, &w.object, s, i);
            jobs.push((w_i, None, setup));
            for kind in &faults.faults {
                for &at in &faults.phases {
                    let injection = Injection {
                        kind: *kind,
                        at,
                        after: faults.after.of(at),
                    };
                    jobs.push((w_i, Some(injection), setup));
                }
            }
        }
    }
    progress.start("fault table", jobs.len() as u64);
    let results = jobs
        .par_iter()
        .map(|(w_i, injection, setup)| {
            let metrics = run_faulty_trial(
                &worlds[*w_i],
                cfg,
                controller,
                "improved",
                setup,
                None,
                *injection,
            );
            progress.advance(1);
            metrics.map(|metrics| FaultTrial {
                injection: *injection,
                metrics,
            })
        })
        .collect::<Result<Vec<_>, _>>();
    progress.finish();
    let results = results?;
    let rate = cfg.sensor_rate_hz;
    let twins: BTreeMap<(&str, u64), bool> = results
        .iter()
        .filter(|t| t.injection.is_none())
        .map(|t| {
            (
                (t.metrics.object.as_str(), t.metrics.setup.index),
                held(&t.metrics),
            )
        })
        .collect();
    let twin_held = |t: &FaultTrial| {
        twins
            .get(&(t.metrics.object.as_str(), t.metrics.setup.index))
            .copied()
            .unwrap_or(false)
    };
    let mut rows = Vec::new();
    for kind in &faults.faults {
        for &at in &faults.phases {
            let mine: Vec<&FaultTrial> = results
                .iter()
                .filter(|t| t.injection.is_some_and(|i| i.kind == *kind && i.at == at))
                .collect();
            rows.push(row(kind, at, &mine, &twin_held, rate));
        }
    }
    let false_alarms = worlds
        .iter()
        .map(|w| {
            let clean: Vec<&FaultTrial> = results
                .iter()
                .filter(|t| t.injection.is_none() && t.metrics.object == w.object.name)
                .collect();
            let mut classes = BTreeMap::new();
            for t in &clean {
                if let Some(f) = t.metrics.fault {
                    *classes.entry(f.class.name().to_string()).or_insert(0) += 1;
                }
            }
            FalseAlarms {
                object: w.object.name.clone(),
                trials: clean.len(),
                false_alarms: clean.iter().filter(|t| t.metrics.fault.is_some()).count(),
                classes,
            }
        })
        .collect();
    Ok(FaultResults {
        seed,
        trials,
        sensor_rate_hz: rate,
        config: faults.clone(),
        rows,
        false_alarms,
        results,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_fault_table_configuration_is_the_default() {
        let text = include_str!("../../../../configs/faults.toml");
        let cfg = FaultsConfig::from_toml(text, "configs/faults.toml").unwrap();
        assert_eq!(cfg, FaultsConfig::default());
    }

    #[test]
    fn a_bad_fault_table_configuration_names_its_file_and_key() {
        let e = FaultsConfig::from_toml("[after]\nclose = -1.0\n", "mine.toml").unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("mine.toml") && text.contains("after.close"),
            "{text}"
        );
        let e = FaultsConfig::from_toml("objectz = []\n", "mine.toml").unwrap_err();
        assert!(e.to_string().contains("objectz"), "{e}");
    }
}
