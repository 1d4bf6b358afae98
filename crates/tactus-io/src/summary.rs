//! A quick look at a dataset: trials and stable share per object and configuration, what made
//! grasps fail, and the range of pressure on each pad.
use std::collections::BTreeMap;
use std::fmt;

use serde::Serialize;
use tactus_core::{Configuration, Verdict};

use crate::dataset::Dataset;

/// The columns of a summary's table, in order (the terminal summary and the demo's tables).
pub const COLUMNS: [&str; 9] = [
    "object",
    "config",
    "trials",
    "stable",
    "slipped",
    "rotated",
    "dropped",
    "stable %",
    "solver spikes",
];

/// Counts of one group of trials.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Counts {
    pub trials: usize,
    /// Trials per verdict, in [`Verdict::ALL`] order.
    pub verdicts: [usize; 4],
    /// Trials flagged as solver spikes (counted in their verdicts too; left out of learning).
    pub spikes: usize,
}

impl Counts {
    fn add(&mut self, v: Verdict, spike: bool) {
        self.trials += 1;
        self.spikes += usize::from(spike);
        let k = Verdict::ALL.iter().position(|x| *x == v).unwrap_or(0);
        self.verdicts[k] += 1;
    }

    /// Stable (held) trials.
    pub fn stable(&self) -> usize {
        self.verdicts[0]
    }

    /// Share of stable trials, 0 when there are none.
    pub fn stable_share(&self) -> f64 {
        if self.trials == 0 {
            0.0
        } else {
            self.stable() as f64 / self.trials as f64
        }
    }
}

/// Per-pad pressure over the dataset.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PadRange {
    pub name: String,
    /// Smallest and largest total force on the pad in a trial (N).
    pub total: [f64; 2],
    /// Largest single-cell force seen (N).
    pub max_cell: f64,
    /// Share of trials in which the pad touched the object.
    pub in_contact: f64,
}

/// The summary of a dataset.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub hand: String,
    pub total: Counts,
    /// Per object, per configuration (as JSON: a list of `{object, configuration, counts}`).
    #[serde(serialize_with = "groups_as_list")]
    pub groups: BTreeMap<(String, Configuration), Counts>,
    /// Per object.
    pub objects: BTreeMap<String, Counts>,
    pub pads: Vec<PadRange>,
}

/// JSON maps need string keys: the groups are written as a list.
fn groups_as_list<S: serde::Serializer>(
    groups: &BTreeMap<(String, Configuration), Counts>,
    s: S,
) -> Result<S::Ok, S::Error> {
    #[derive(Serialize)]
    struct Group<'a> {
        object: &'a str,
        configuration: Configuration,
        counts: &'a Counts,
    }
    s.collect_seq(
        groups
            .iter()
            .map(|((object, configuration), counts)| Group {
                object,
                configuration: *configuration,
                counts,
            }),
    )
}

/// Summarises `data`.
pub fn summarize(data: &Dataset) -> Summary {
    let mut total = Counts::default();
    let mut groups: BTreeMap<(String, Configuration), Counts> = BTreeMap::new();
    let mut objects: BTreeMap<String, Counts> = BTreeMap::new();
    for r in &data.records {
        let (v, spike) = (r.outcome.verdict, r.outcome.solver_spike);
        total.add(v, spike);
        groups
            .entry((r.object.clone(), r.configuration))
            .or_default()
            .add(v, spike);
        objects.entry(r.object.clone()).or_default().add(v, spike);
    }
    let n = data.records.len().max(1) as f64;
    let pads = data
        .meta
        .pads
        .iter()
        .enumerate()
        .map(|(k, pad)| {
            let mut range = [f64::INFINITY, f64::NEG_INFINITY];
            let (mut max_cell, mut touching) = (0.0f64, 0usize);
            for r in &data.records {
                let a = &r.tactile.arrays[k];
                let t = a.total();
                range = [range[0].min(t), range[1].max(t)];
                max_cell = max_cell.max(a.max());
                touching += usize::from(t > 0.0);
            }
            if data.records.is_empty() {
                range = [0.0, 0.0];
            }
            PadRange {
                name: pad.name.clone(),
                total: range,
                max_cell,
                in_contact: touching as f64 / n,
            }
        })
        .collect();
    Summary {
        hand: data.meta.hand.clone(),
        total,
        groups,
        objects,
        pads,
    }
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{} trials of hand {}", self.total.trials, self.hand)?;
        writeln!(
            f,
            "{:<22} {:<9} {:>6} {:>7} {:>7} {:>7} {:>7} {:>8} {:>13}",
            COLUMNS[0],
            COLUMNS[1],
            COLUMNS[2],
            COLUMNS[3],
            COLUMNS[4],
            COLUMNS[5],
            COLUMNS[6],
            COLUMNS[7],
            COLUMNS[8]
        )?;
        let row = |f: &mut fmt::Formatter<'_>, o: &str, c: &str, n: &Counts| {
            writeln!(
                f,
                "{:<22} {:<9} {:>6} {:>7} {:>7} {:>7} {:>7} {:>7.0}% {:>13}",
                o,
                c,
                n.trials,
                n.verdicts[0],
                n.verdicts[1],
                n.verdicts[2],
                n.verdicts[3],
                100.0 * n.stable_share(),
                n.spikes
            )
        };
        for (object, counts) in &self.objects {
            for ((o, c), n) in self.groups.iter().filter(|((o, _), _)| o == object) {
                row(f, o, c.as_str(), n)?;
            }
            row(f, object, "all", counts)?;
        }
        row(f, "all objects", "all", &self.total)?;
        writeln!(f)?;
        writeln!(
            f,
            "{:<18} {:>12} {:>12} {:>12} {:>10}",
            "pad", "min total N", "max total N", "max cell N", "in contact"
        )?;
        for p in &self.pads {
            writeln!(
                f,
                "{:<18} {:>12.2} {:>12.2} {:>12.3} {:>9.0}%",
                p.name,
                p.total[0],
                p.total[1],
                p.max_cell,
                100.0 * p.in_contact
            )?;
        }
        Ok(())
    }
}
