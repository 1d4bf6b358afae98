//! Paper 001's per-object protocol: the three variants of Table I (and of the box edge, IV-B),
//! cross-validated with the baselines in the same folds, and the learning curves of Fig. 6.
use serde::Serialize;
use tactus_core::GraspRecord;
use tactus_grasp::stability::{
    BaselineReport, Dataset, GridPoint, NestedCv, StabilityCv, StabilityParams, Variant, baselines,
    cross_validate_observed, folds_for, learning_curve_observed, nested_cross_validate_observed,
};
use tactus_learn::validate::{CurvePoint, LearningCurveParams};

use super::records_of;
use crate::error::ExperimentError;
use crate::progress::Progress;

/// One variant of one object: KLR's grid search and the baselines, in the same folds, and
/// the nested estimate in the same outer folds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantStudy {
    pub variant: Variant,
    pub cv: StabilityCv,
    pub baselines: BaselineReport,
    /// Beyond the paper: the grid search repeated inside each outer fold, so the accuracy is
    /// that of selection and training together on grasps neither saw.
    pub nested: NestedCv,
}

impl VariantStudy {
    /// KLR's best pooled accuracy: paper 001's figure, the grid point picked on the test
    /// folds themselves (optimistic).
    pub fn accuracy(&self) -> f64 {
        self.cv.best().1.pooled.accuracy
    }

    /// KLR's nested-CV pooled accuracy.
    pub fn nested_accuracy(&self) -> f64 {
        self.nested.pooled.accuracy
    }

    /// The best baseline's name and pooled accuracy ([`best_baseline`]).
    pub fn best_baseline(&self) -> (String, f64) {
        best_baseline(&self.baselines)
    }
}

/// The best baseline of a report: its name and pooled accuracy (ties: logistic before kNN
/// before the RBF SVM before the majority class).
pub fn best_baseline(report: &BaselineReport) -> (String, f64) {
    let (l, ls) = report.logistic.best();
    let mut best = (l.to_string(), ls.pooled.accuracy);
    for search in [&report.knn, &report.svm] {
        let (b, s) = search.best();
        if s.pooled.accuracy > best.1 {
            best = (b.to_string(), s.pooled.accuracy);
        }
    }
    let m = report.majority.pooled.accuracy;
    if m > best.1 {
        best = ("majority class".to_string(), m);
    }
    best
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
/// share), and nested CV with those folds as its outer ones. `records` may hold other objects;
/// only `object`'s are used.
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
    // Each variant: its grid's folds, then the outer folds of the nested search.
    progress.start(
        &format!("paper 001: {object}"),
        (2 * folds.len() * data.len()) as u64,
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
                nested: nested_cross_validate_observed(d, &folds, params, &tick)?,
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

/// One variant on paper 001's objects pooled: the paper's protocol (stratified folds, best grid
/// point) beside folds that hold whole objects out.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PooledVariant {
    pub variant: Variant,
    /// Stratified folds ([`StabilityParams::folds`] of them), best grid point: every object is
    /// in every training set.
    pub stratified: StabilityCv,
    /// Leave-one-object-out folds, best grid point (picked on the held-out objects).
    pub grouped: StabilityCv,
    /// Leave-one-object-out outer folds with the grid search inside, itself leave-one-object-
    /// out over the objects left: the estimate for an object never seen.
    pub grouped_nested: NestedCv,
    /// The baselines in the leave-one-object-out folds.
    pub grouped_baselines: BaselineReport,
}

/// Paper 001's objects in one data set, to ask how the model does on an object it never saw.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PooledStudy {
    /// The objects, in order of first appearance (one leave-one-object-out fold each).
    pub objects: Vec<String>,
    pub n: usize,
    pub n_stable: usize,
    pub stratified_folds: usize,
    pub variants: Vec<PooledVariant>,
}

/// Every variant of [`Variant::ALL`] on all of `records` (several objects, solver spikes left
/// out): stratified CV as in [`study_object`], and leave-one-object-out CV, plain and nested
/// (needs at least three objects, so that an inner search has two to hold out in turn).
pub fn pooled_study(
    records: &[GraspRecord],
    params: &StabilityParams,
    progress: &dyn Progress,
) -> Result<PooledStudy, ExperimentError> {
    let kept: Vec<GraspRecord> = records
        .iter()
        .filter(|r| !r.outcome.solver_spike)
        .cloned()
        .collect();
    let names: Vec<String> = kept.iter().map(|r| r.object.clone()).collect();
    let mut objects: Vec<String> = Vec::new();
    for n in &names {
        if !objects.contains(n) {
            objects.push(n.clone());
        }
    }
    if objects.len() < 3 {
        return Err(ExperimentError::Params(format!(
            "pooled study: {} object(s); leave-one-object-out nested CV needs at least 3",
            objects.len()
        )));
    }
    let grouped_params = StabilityParams {
        folds: objects.len(),
        ..params.clone()
    };
    let data: Vec<Dataset> = Variant::ALL
        .iter()
        .map(|&v| {
            let spec = v.feature_spec(params, None);
            let mut d = Dataset::from_records(&kept, spec, "paper 001 objects".into())?;
            d.variant = Some(v);
            Ok(d)
        })
        .collect::<Result<_, ExperimentError>>()?;
    let folds = folds_for(&data[0], params)?;
    let per_variant = folds.len() + 2 * objects.len();
    progress.start(
        "paper 001: objects pooled",
        (per_variant * data.len()) as u64,
    );
    let tick = || progress.advance(1);
    let variants = data
        .into_iter()
        .zip(Variant::ALL)
        .map(|(d, variant)| {
            let stratified = cross_validate_observed(&d, &folds, params, &tick)?;
            let g = d.with_groups(&names)?;
            let gfolds = folds_for(&g, &grouped_params)?;
            Ok(PooledVariant {
                variant,
                stratified,
                grouped: cross_validate_observed(&g, &gfolds, &grouped_params, &tick)?,
                grouped_nested: nested_cross_validate_observed(
                    &g,
                    &gfolds,
                    &grouped_params,
                    &tick,
                )?,
                grouped_baselines: baselines(&g, &gfolds, &grouped_params)?,
            })
        })
        .collect::<Result<Vec<_>, ExperimentError>>();
    progress.finish();
    let variants = variants?;
    let n = kept.len();
    let n_stable = kept.iter().filter(|r| r.outcome.is_stable()).count();
    Ok(PooledStudy {
        objects,
        n,
        n_stable,
        stratified_folds: folds.len(),
        variants,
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
    use crate::stability::testdata::{self, small_params, small_study};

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
    fn nested_estimates_are_not_the_best_grid_point_again() {
        let (_, s) = small_study();
        let mut gaps = Vec::new();
        for v in &s.variants {
            assert_eq!(v.nested.outer_folds, s.folds);
            assert_eq!(v.nested.probabilities.len(), s.n);
            gaps.push(v.accuracy() - v.nested_accuracy());
        }
        // The best grid point is a maximum over the grid on the test folds: on average the
        // nested estimate cannot beat it.
        assert!(gaps.iter().sum::<f64>() >= 0.0, "{gaps:?}");
        // With several points to choose from, the nested search is a different model: its
        // probabilities are not the best point's out-of-fold ones.
        let differs = s.variants.iter().any(|v| {
            v.nested
                .probabilities
                .iter()
                .zip(&v.cv.best_probabilities)
                .any(|(a, b)| (a - b).abs() > 1e-9)
        });
        assert!(differs);
    }

    #[test]
    fn pooled_study_holds_each_object_out_in_turn() {
        let recs = testdata::records(&["detergent_bottle", "coffee_pot", "box"], 30);
        let p = pooled_study(&recs, &small_params(), &Silent).unwrap();
        assert_eq!(p.objects, ["detergent_bottle", "coffee_pot", "box"]);
        assert_eq!((p.n, p.stratified_folds, p.variants.len()), (90, 10, 3));
        for v in &p.variants {
            assert!(v.grouped.grouped && !v.stratified.grouped);
            assert_eq!(v.grouped.folds, 3);
            // Outer folds of one object leave two: inner leave-one-object-out has 2 folds.
            assert_eq!(v.grouped_nested.inner_folds, vec![2, 2, 2]);
            assert!(v.grouped_nested.grouped);
        }
        // The synthetic rule is the same on every object: it carries over to a held-out one.
        let both = &p.variants[2];
        assert!(both.grouped_nested.pooled.accuracy > 0.7, "{both:?}");
        // Two objects cannot make a nested leave-one-object-out search.
        let two = testdata::records(&["detergent_bottle", "coffee_pot"], 30);
        assert!(matches!(
            pooled_study(&two, &small_params(), &Silent),
            Err(ExperimentError::Params(_))
        ));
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
