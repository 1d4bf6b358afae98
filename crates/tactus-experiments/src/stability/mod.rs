//! Paper 001 in simulation: grasp stability from touch and pose by kernel logistic regression.
//!
//! - [`study`]: Table I (IV-A, detergent bottle and coffee pot) and the box edge (IV-B), the
//!   three variants and the baselines in the same folds, the nested-CV estimate beside the
//!   paper's best-grid-point figure, the objects pooled with whole objects held out, and the
//!   learning curves of Fig. 6;
//! - [`cross_object`]: beyond the paper, one model for the catalog (object identity and size
//!   as features), scored on paper 002's novel objects that it never saw;
//! - [`source`]: the data paths of `tactus stability` (a grasp dataset, or a user's CSV);
//! - [`demo`]: paper 001's part of `tactus demo`, everything on the world's datasets.
//!
//! Every experiment takes its grids and repeats from [`ExperimentParams`]:
//! [`ExperimentParams::for_budget`] gives the paper's under [`Budget::Full`] and shorter
//! learning curves under [`Budget::Reduced`] (documented there).
pub mod cross_object;
mod demo_section;
pub mod source;
pub mod study;
#[cfg(any(test, feature = "testing"))]
pub mod testdata;

use serde::{Deserialize, Serialize};
use tactus_core::GraspRecord;
use tactus_grasp::stability::{StabilityParams, Variant};
use tactus_learn::validate::LearningCurveParams;

use crate::demo::Budget;
pub use demo_section::{StabilityResults, demo};

/// Paper 001, Table I: correct classification rates of ten-fold cross-validation, in the order
/// of [`Variant::ALL`] (tactile only, pose only, both).
pub const PAPER_TABLE_I: [(&str, [f64; 3]); 2] = [
    ("detergent_bottle", [0.82, 0.90, 0.93]),
    ("coffee_pot", [0.82, 0.73, 0.82]),
];

/// Paper 001, section IV-B: the box's top edge, same order.
pub const PAPER_EDGE: [f64; 3] = [0.94, 1.0, 1.0];

/// The paper's rate for `object` and `variant`, if Table I has one.
pub fn paper_rate(object: &str, variant: Variant) -> Option<f64> {
    let k = Variant::ALL.iter().position(|v| *v == variant)?;
    PAPER_TABLE_I
        .iter()
        .find(|(o, _)| *o == object)
        .map(|(_, rates)| rates[k])
}

/// The paper's box-edge rate for `variant`.
pub fn paper_edge_rate(variant: Variant) -> Option<f64> {
    let k = Variant::ALL.iter().position(|v| *v == variant)?;
    Some(PAPER_EDGE[k])
}

/// Grids, folds and repeats of the stability experiments.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExperimentParams {
    /// The model's constants and the cross-validation grid (paper 001's by default).
    pub model: StabilityParams,
    /// Fig. 6: fractions of the data and cross-validations per fraction.
    pub curve: LearningCurveParams,
}

impl Default for ExperimentParams {
    /// The paper's protocol: `sigma_t` 0.5 to 5 in steps of 0.5, `c` from 100 to 0.001,
    /// 10 folds, learning curves at 20%, 30%, ..., 100% with 10 cross-validations each.
    fn default() -> Self {
        Self {
            model: StabilityParams::default(),
            curve: LearningCurveParams::default(),
        }
    }
}

impl ExperimentParams {
    /// The parameters for a budget, seeded with `seed`.
    ///
    /// [`Budget::Full`] is [`ExperimentParams::default`]. [`Budget::Reduced`] keeps the paper's
    /// 10 folds and the whole `sigma_t` x `c` grid, also as the inner grid of nested CV (Table I
    /// costs seconds, its nested estimate ten times that; the demo's data, not the grid, is what
    /// is reduced), and draws the learning curves at 20%, 40%, ..., 100% with
    /// 4 cross-validations each instead of 9 fractions with 10.
    pub fn for_budget(budget: Budget, seed: u64) -> Self {
        let mut p = Self::default();
        if budget == Budget::Reduced {
            p.curve.fractions = vec![0.2, 0.4, 0.6, 0.8, 1.0];
            p.curve.repeats = 4;
        }
        p.model.seed = seed;
        p.curve.seed = seed;
        p
    }
}

/// The records of one object, in dataset order.
pub fn records_of(records: &[GraspRecord], object: &str) -> Vec<GraspRecord> {
    records
        .iter()
        .filter(|r| r.object == object)
        .cloned()
        .collect()
}

/// Short names of the variants for tables and file names.
pub fn variant_key(variant: Variant) -> &'static str {
    match variant {
        Variant::Tactile => "tactile",
        Variant::Pose => "pose",
        Variant::TactilePose => "both",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_numbers_are_where_the_paper_puts_them() {
        assert_eq!(
            paper_rate("detergent_bottle", Variant::TactilePose),
            Some(0.93)
        );
        assert_eq!(paper_rate("coffee_pot", Variant::Pose), Some(0.73));
        assert_eq!(paper_rate("mug", Variant::Pose), None);
        assert_eq!(paper_edge_rate(Variant::Tactile), Some(0.94));
    }

    #[test]
    fn budgets_keep_the_papers_folds_and_c_grid() {
        let full = ExperimentParams::for_budget(Budget::Full, 7);
        let reduced = ExperimentParams::for_budget(Budget::Reduced, 7);
        assert_eq!(full.model.sigma_t.len(), 10);
        assert_eq!(reduced.model.folds, 10);
        assert_eq!(reduced.model.c, full.model.c);
        assert_eq!(reduced.model.sigma_t, full.model.sigma_t);
        assert!(reduced.curve.fractions.len() < full.curve.fractions.len());
        assert!(reduced.curve.repeats < full.curve.repeats);
        assert_eq!((full.model.seed, reduced.curve.seed), (7, 7));
        let p: ExperimentParams = serde_json::from_str(r#"{"curve": {"repeats": 3}}"#).unwrap();
        assert_eq!(p.curve.repeats, 3);
        assert!(serde_json::from_str::<ExperimentParams>(r#"{"curves": {}}"#).is_err());
    }
}
