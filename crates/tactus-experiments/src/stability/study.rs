//! Paper 001's per-object protocol: the three variants of Table I (and of the box edge, IV-B),
//! cross-validated with the baselines in the same folds, and the learning curves of Fig. 6.
use serde::Serialize;
use tactus_core::GraspRecord;
use tactus_grasp::stability::{
    BaselineReport, Dataset, GridPoint, StabilityCv, StabilityParams, Variant, baselines,
    cross_validate_observed, folds_for, learning_curve_observed,
};
use tactus_learn::validate::{CurvePoint, LearningCurveParams};

use super::records_of;
use crate::error::ExperimentError;
use crate::progress::Progress;

/// One variant of one object: KLR's grid search and the baselines, in the same folds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantStudy {
    pub variant: Variant,
    pub cv: StabilityCv,
    pub baselines: BaselineReport,
}

impl VariantStudy {
    /// KLR's best pooled accuracy.
    pub fn accuracy(&self) -> f64 {
        self.cv.best().1.pooled.accuracy
    }

    /// The best baseline's name and pooled accuracy (ties: logistic before kNN before the
    /// majority class).
    pub fn best_baseline(&self) -> (String, f64) {
        let (l, ls) = self.baselines.logistic.best();
        let (k, ks) = self.baselines.knn.best();
        let m = self.baselines.majority.pooled.accuracy;
        let mut best = (l.to_string(), ls.pooled.accuracy);
        if ks.pooled.accuracy > best.1 {
            best = (k.to_string(), ks.pooled.accuracy);
        }
        if m > best.1 {
            best = ("majority class".to_string(), m);
        }
        best
    }
}

/// Every variant of one object, in the folds of one split.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectStudy {
    pub object: String,
    pub n: usize,
    pub n_stable: usize,
    pub folds: usize,
    /// Outcomes by grasp (`true` = stable), in the order of the out-of-fold probabilities.
    pub labels: Vec<bool>,
    pub variants: Vec<VariantStudy>,
}

impl ObjectStudy {
    /// The study of `variant`, if it was run.
    pub fn variant(&self, variant: Variant) -> Option<&VariantStudy> {
        self.variants.iter().find(|v| v.variant == variant)
    }
}

/// Paper 001, section IV-A (and IV-B): for each variant of [`Variant::ALL`], KLR's
/// cross-validated grid search and the baselines on the same features, all in the same
/// stratified folds (the folds depend only on the labels and the seed, which the variants
/// share). `records` may hold other objects; only `object`'s are used.
pub fn study_object(
    records: &[GraspRecord],
    object: &str,
    params: &StabilityParams,
    progress: &dyn Progress,
) -> Result<ObjectStudy, ExperimentError> {
    let mine = records_of(records, object);
    let data: Vec<Dataset> = Variant::ALL
        .iter()
        .map(|&v| Dataset::for_variant(&mine, v, params))
        .collect::<Result<_, _>>()?;
    let folds = folds_for(&data[0], params)?;
    progress.start(
        &format!("paper 001: {object}"),
        (folds.len() * data.len()) as u64,
    );
    let tick = || progress.advance(1);
    let variants = data
        .iter()
        .zip(Variant::ALL)
        .map(|(d, variant)| {
            Ok(VariantStudy {
                variant,
                cv: cross_validate_observed(d, &folds, params, &tick)?,
                baselines: baselines(d, &folds, params)?,
            })
        })
        .collect::<Result<Vec<_>, ExperimentError>>();
    progress.finish();
    Ok(ObjectStudy {
        object: object.to_string(),
        n: data[0].y.len(),
        n_stable: data[0].n_stable(),
        folds: folds.len(),
        labels: data[0].y.clone(),
        variants: variants?,
    })
}

/// One learning curve of Fig. 6: a variant of an object at its Table I grid point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Curve {
    pub object: String,
    pub variant: Variant,
    pub point: GridPoint,
    pub points: Vec<CurvePoint>,
    /// Fractions left out because their subsets hold fewer grasps than folds.
    pub skipped_fractions: Vec<f64>,
}

/// Grasps in the stratified subset that `fraction` takes of `labels` (as
/// `tactus_learn::validate::learning_curve` draws it: `round(fraction * n_c)` of each class,
/// at least one).
fn subset_size(labels: &[bool], fraction: f64) -> usize {
    let stable = labels.iter().filter(|&&s| s).count();
    [stable, labels.len() - stable]
        .iter()
        .filter(|&&n| n > 0)
        .map(|&n| ((fraction * n as f64).round() as usize).clamp(1, n))
        .sum()
}

/// Paper 001, Fig. 6: for each variant studied, repeated 10-fold cross-validation accuracy on
/// growing stratified subsets, at the grid point Table I chose ("using fixed values for
/// sigma_t and c"). Fractions whose subset is smaller than the number of folds are skipped
/// (and listed).
pub fn learning_curves(
    records: &[GraspRecord],
    study: &ObjectStudy,
    params: &StabilityParams,
    curve: &LearningCurveParams,
    progress: &dyn Progress,
) -> Result<Vec<Curve>, ExperimentError> {
    let mine = records_of(records, &study.object);
    let labels: Vec<bool> = mine.iter().map(|r| r.outcome.is_stable()).collect();
    let (keep, skipped): (Vec<f64>, Vec<f64>) = curve
        .fractions
        .iter()
        .partition(|&&f| subset_size(&labels, f) >= curve.folds);
    if keep.is_empty() {
        return Err(ExperimentError::Params(format!(
            "{}: {} grasps are too few for a {}-fold learning curve",
            study.object,
            labels.len(),
            curve.folds
        )));
    }
    let curve = LearningCurveParams {
        fractions: keep,
        ..curve.clone()
    };
    let per_variant = (curve.fractions.len() * curve.repeats * curve.folds) as u64;
    progress.start(
        &format!("Fig. 6: {}", study.object),
        per_variant * study.variants.len() as u64,
    );
    let tick = || progress.advance(1);
    let curves = study
        .variants
        .iter()
        .map(|v| {
            let data = Dataset::for_variant(&mine, v.variant, params)?;
            let point = *v.cv.best().0;
            Ok(Curve {
                object: study.object.clone(),
                variant: v.variant,
                point,
                points: learning_curve_observed(&data, &point, &curve, params, &tick)?,
                skipped_fractions: skipped.clone(),
            })
        })
        .collect::<Result<Vec<_>, ExperimentError>>();
    progress.finish();
    curves
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::Silent;
    use crate::stability::testdata::{small_params, small_study};

    #[test]
    fn study_runs_every_variant_in_shared_folds() {
        let (_, s) = small_study();
        assert_eq!((s.n, s.folds, s.labels.len()), (60, 10, 60));
        assert_eq!(s.variants.len(), 3);
        let both = s.variant(Variant::TactilePose).unwrap();
        // The synthetic rule needs both modalities: the joint kernel beats the majority.
        assert!(both.accuracy() > both.baselines.majority.pooled.accuracy + 0.1);
        // Deterministic.
        assert_eq!(format!("{s:?}"), format!("{:?}", small_study().1));
    }

    #[test]
    fn learning_curves_skip_fractions_too_small_for_the_folds() {
        let (recs, s) = small_study();
        let curve = LearningCurveParams {
            fractions: vec![0.1, 0.5, 1.0],
            repeats: 2,
            folds: 10,
            seed: 3,
        };
        let curves = learning_curves(&recs, &s, &small_params(), &curve, &Silent).unwrap();
        assert_eq!(curves.len(), 3);
        assert_eq!(curves[0].skipped_fractions, vec![0.1]);
        assert_eq!(curves[0].points.len(), 2);
        assert_eq!(curves[0].points[1].n, 60);
        let tiny = LearningCurveParams {
            fractions: vec![0.05],
            ..curve
        };
        assert!(matches!(
            learning_curves(&recs, &s, &small_params(), &tiny, &Silent),
            Err(ExperimentError::Params(_))
        ));
    }

    #[test]
    fn subset_sizes_follow_the_stratified_draw() {
        let labels: Vec<bool> = (0..27).map(|i| i % 3 == 0).collect();
        // 9 stable, 18 unstable: 20% -> 2 + 4.
        assert_eq!(subset_size(&labels, 0.2), 6);
        assert_eq!(subset_size(&labels, 1.0), 27);
        assert_eq!(subset_size(&[true; 5], 0.01), 1);
    }
}
