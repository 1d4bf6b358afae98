//! Per-class summaries of pick-and-place trials.
use serde::{Deserialize, Serialize};

use super::trial::{ScriptStage, TrialMetrics};

/// The trials of one object class with one controller, summarised.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClassSummary {
    pub object: String,
    pub controller: String,
    pub trials: usize,
    /// Trials whose physics failed (left out of every other count).
    pub failures: usize,
    pub picked: usize,
    pub dropped: usize,
    pub released_early: usize,
    pub crushed: usize,
    /// Trials whose object moved `slip_distance` in the hand during the carry and hold.
    pub slipped: usize,
    /// Trials with at least one slip event, and those of them that picked the object and did
    /// not drop it.
    pub slip_detected: usize,
    pub slip_recovered: usize,
    /// Touch-downs reported at or after the true contact, and the median and 90th percentile of
    /// their delay (s).
    pub touch_down: usize,
    pub touch_down_delay_median: Option<f64>,
    pub touch_down_delay_p90: Option<f64>,
    /// Standing upright on the platform at the end.
    pub upright: usize,
    /// Median peak impact force over trials that reached the platform (N).
    pub impact_median: Option<f64>,
    pub success: usize,
}

fn quantile(mut v: Vec<f64>, q: f64) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let k = ((v.len() - 1) as f64 * q).round() as usize;
    Some(v[k])
}

impl ClassSummary {
    /// Summarises `trials` (all of one object and one controller).
    pub fn of(trials: &[&TrialMetrics]) -> Self {
        let ok: Vec<&TrialMetrics> = trials
            .iter()
            .copied()
            .filter(|t| t.failure.is_none())
            .collect();
        let count = |f: &dyn Fn(&TrialMetrics) -> bool| ok.iter().filter(|t| f(t)).count();
        let delays: Vec<f64> = ok
            .iter()
            .filter(|t| t.touch_down_detected())
            .filter_map(|t| t.touch_down_error())
            .collect();
        let impacts: Vec<f64> = ok.iter().filter_map(|t| t.peak_impact).collect();
        Self {
            object: trials.first().map(|t| t.object.clone()).unwrap_or_default(),
            controller: trials
                .first()
                .map(|t| t.controller.clone())
                .unwrap_or_default(),
            trials: trials.len(),
            failures: trials.len() - ok.len(),
            picked: count(&|t| t.picked),
            dropped: count(&|t| t.dropped),
            released_early: count(&|t| t.released_early),
            crushed: count(&|t| t.crushed),
            slipped: count(&|t| t.picked && t.slipped),
            slip_detected: count(&|t| t.slips_detected > 0),
            slip_recovered: count(&|t| t.slips_detected > 0 && t.picked && !t.dropped),
            touch_down: delays.len(),
            touch_down_delay_median: quantile(delays.clone(), 0.5),
            touch_down_delay_p90: quantile(delays, 0.9),
            upright: count(&|t| t.on_platform && t.upright),
            impact_median: quantile(impacts, 0.5),
            success: count(&|t| t.success()),
        }
    }
}

/// `results` split by (object, controller), in order of first appearance.
pub fn groups(results: &[TrialMetrics]) -> Vec<Vec<&TrialMetrics>> {
    let mut keys: Vec<(&str, &str)> = Vec::new();
    for r in results {
        let k = (r.object.as_str(), r.controller.as_str());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    keys.iter()
        .map(|&(o, c)| {
            results
                .iter()
                .filter(|r| r.object == o && r.controller == c)
                .collect()
        })
        .collect()
}

/// Splits `results` by (object, controller), in order of first appearance, and summarises each.
pub fn summaries(results: &[TrialMetrics]) -> Vec<ClassSummary> {
    groups(results)
        .into_iter()
        .map(|g| ClassSummary::of(&g))
        .collect()
}

/// The stages in which a picked object can be lost: from the lift to the touch-down.
pub const LOSS_STAGES: [ScriptStage; 7] = [
    ScriptStage::Lift,
    ScriptStage::Carry,
    ScriptStage::Knock,
    ScriptStage::Pull,
    ScriptStage::Hold,
    ScriptStage::ToPlatform,
    ScriptStage::Lowering,
];
