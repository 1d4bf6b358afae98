//! Beyond paper 001: one stability model for several objects, scored on objects it never saw.
//!
//! Paper 001's models are per object because "pose parameters cannot be shared across
//! objects", and its conclusion names models of object *parts* that carry over to novel objects
//! as future work. Here the kernel gains an object block (a one-hot identity of the training
//! objects and their standardised size and mass, [`ObjectFeatures`]): objects of similar size
//! share evidence, and a novel object, all zeros in the one-hot columns, is placed among the
//! training objects by its size alone.
//!
//! The split is paper 002's: its four training objects (box_002, oval_bottle,
//! cylindrical_bottle, spray_bottle) train, its four novel objects (pringles_can, milk_bottle,
//! money_box, mug) only test. Model selection uses leave-one-object-out cross-validation on the
//! training objects, so the grid point chosen is the one that generalises to an object left
//! out, which is the question asked of the novel ones. The same protocol without the object
//! block, and the baselines (selected in the same folds), are scored on the same novel grasps.
use std::collections::BTreeMap;

use serde::Serialize;

use tactus_core::GraspRecord;
use tactus_grasp::GraspError;
use tactus_grasp::features::ObjectFeatures;
use tactus_grasp::stability::{
    Baseline, Dataset, GridPoint, StabilityCv, StabilityParams, Variant, baselines,
    cross_validate_in, train,
};
use tactus_learn::validate::{BinaryMetrics, Fold};
use tactus_sim::Catalog;

use crate::error::ExperimentError;

/// Descriptor names of the object block, in column order.
pub const DESCRIPTORS: [&str; 4] = ["size_x", "size_y", "size_z", "mass"];

/// Object identity (one-hot over `training`) and catalog size and mass of every object in
/// `objects`.
pub fn object_features(
    catalog: &Catalog,
    training: &[String],
    objects: &[String],
) -> Result<ObjectFeatures, ExperimentError> {
    let mut descriptors = BTreeMap::new();
    for name in objects.iter().chain(training) {
        let o = catalog.get(name)?;
        let s = o.size();
        descriptors.insert(name.clone(), vec![s.x, s.y, s.z, o.mass]);
    }
    Ok(ObjectFeatures {
        one_hot: training.to_vec(),
        descriptor_names: DESCRIPTORS.iter().map(|d| (*d).to_string()).collect(),
        descriptors,
    })
}

/// Leave-one-object-out folds of `records` (objects in first-seen order).
pub fn object_folds(records: &[GraspRecord]) -> Vec<Fold> {
    let mut objects: Vec<&str> = Vec::new();
    for r in records {
        if !objects.contains(&r.object.as_str()) {
            objects.push(&r.object);
        }
    }
    objects
        .iter()
        .map(|o| {
            let (test, train): (Vec<usize>, Vec<usize>) =
                (0..records.len()).partition(|&i| records[i].object == *o);
            Fold { train, test }
        })
        .collect()
}

/// One model's score on the novel objects.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NovelScore {
    pub model: String,
    /// Its setting, chosen by leave-one-object-out CV on the training objects.
    pub setting: String,
    /// Leave-one-object-out accuracy on the training objects.
    pub held_out_object_accuracy: f64,
    /// On all novel grasps.
    pub novel: BinaryMetrics,
    /// Accuracy on each novel object, in the split's order.
    pub per_object: Vec<f64>,
}

/// The cross-object experiment's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CrossObjectStudy {
    pub variant: Variant,
    pub training: Vec<String>,
    pub novel: Vec<String>,
    pub n_train: usize,
    pub n_novel: usize,
    pub novel_stable: usize,
    /// KLR with the object block, KLR without it, then the baselines (with the object block).
    pub scores: Vec<NovelScore>,
}

fn per_object(novel: &[String], records: &[GraspRecord], p: &[f64]) -> Vec<f64> {
    novel
        .iter()
        .map(|o| {
            let (hit, n) = records
                .iter()
                .zip(p)
                .filter(|(r, _)| r.object == *o)
                .fold((0usize, 0usize), |(h, n), (r, &p)| {
                    (h + usize::from((p > 0.5) == r.outcome.is_stable()), n + 1)
                });
            if n == 0 {
                f64::NAN
            } else {
                hit as f64 / n as f64
            }
        })
        .collect()
}

/// Bandwidths of the object block tried by [`study`] (on one-hot columns and standardised
/// descriptors). A novel object lies several standard deviations of the training objects'
/// sizes away from all of them; at a narrow bandwidth its kernel row vanishes and every
/// prediction falls to 1/2, so the bandwidth is chosen by leave-one-object-out CV with the
/// rest of the grid.
pub const OBJECT_SIGMAS: [f64; 3] = [1.0, 3.0, 10.0];

/// KLR selected by leave-one-object-out CV on `train_d` (over the grid and, when the layout
/// has an object block, `object_sigmas`), trained on all of it, scored on `novel_d`.
fn klr_on_novel(
    name: &str,
    train_d: &Dataset,
    novel_d: &Dataset,
    folds: &[Fold],
    params: &StabilityParams,
    object_sigmas: &[f64],
) -> Result<(NovelScore, Vec<f64>), ExperimentError> {
    let mut best: Option<(StabilityParams, StabilityCv)> = None;
    for &object_sigma in object_sigmas {
        let p = StabilityParams {
            object_sigma,
            ..params.clone()
        };
        let cv = cross_validate_in(train_d, folds, &p)?;
        // Highest accuracy, then lowest log loss (as the grid search within breaks ties).
        let key = |cv: &StabilityCv| (cv.best().1.pooled.accuracy, -cv.best().1.pooled.log_loss);
        let better = best.as_ref().is_none_or(|(_, b)| key(&cv) > key(b));
        if better {
            best = Some((p, cv));
        }
    }
    let (p, cv) = best.ok_or_else(|| {
        ExperimentError::Params("cross-object study: no object bandwidth to try".into())
    })?;
    let (point, score): (&GridPoint, _) = cv.best();
    let model = train(train_d, point, &p)?;
    let probs = model.predict_dataset(novel_d)?;
    let setting = if object_sigmas.len() > 1 {
        format!("{point}, object sigma = {}", p.object_sigma)
    } else {
        point.to_string()
    };
    Ok((
        NovelScore {
            model: name.into(),
            setting,
            held_out_object_accuracy: score.pooled.accuracy,
            novel: metrics(&probs, &novel_d.y)?,
            per_object: Vec::new(),
        },
        probs,
    ))
}

fn metrics(p: &[f64], y: &[bool]) -> Result<BinaryMetrics, ExperimentError> {
    BinaryMetrics::compute(p, y).map_err(|e| GraspError::from(e).into())
}

/// The grasps of `objects` in `records`, but for solver spikes (left out of learning, as
/// [`Dataset::from_records`] leaves them out, so the object folds index the data's rows).
fn records_in<'a>(records: &'a [GraspRecord], objects: &[String]) -> Vec<GraspRecord> {
    let keep = |r: &&'a GraspRecord| objects.contains(&r.object) && !r.outcome.solver_spike;
    records.iter().filter(keep).cloned().collect()
}

/// Trains on the `training` objects' grasps of `records`, scores on the `novel` objects'.
pub fn study(
    records: &[GraspRecord],
    catalog: &Catalog,
    training: &[String],
    novel: &[String],
    variant: Variant,
    params: &StabilityParams,
) -> Result<CrossObjectStudy, ExperimentError> {
    let train_r = records_in(records, training);
    let novel_r = records_in(records, novel);
    if train_r.is_empty() || novel_r.is_empty() {
        return Err(ExperimentError::Params(format!(
            "cross-object study: {} training and {} novel grasps; both must be present",
            train_r.len(),
            novel_r.len()
        )));
    }
    let objects = object_features(catalog, training, novel)?;
    let folds = object_folds(&train_r);
    let with = |recs: &[GraspRecord]| Dataset::cross_object(recs, variant, objects.clone(), params);
    let without = |recs: &[GraspRecord], name: &str| {
        Dataset::from_records(recs, variant.feature_spec(params, None), name.into())
    };
    let (train_d, novel_d) = (with(&train_r)?, with(&novel_r)?);
    let mut scores = Vec::new();
    let (mut s, p) = klr_on_novel(
        "KLR + object identity and size",
        &train_d,
        &novel_d,
        &folds,
        params,
        &OBJECT_SIGMAS,
    )?;
    s.per_object = per_object(novel, &novel_r, &p);
    scores.push(s);
    let (mut s, p) = klr_on_novel(
        "KLR, no object features",
        &without(&train_r, "training objects")?,
        &without(&novel_r, "novel objects")?,
        &folds,
        params,
        &[params.object_sigma],
    )?;
    s.per_object = per_object(novel, &novel_r, &p);
    scores.push(s);
    // Baselines: the setting chosen in the same leave-one-object-out folds, then refitted on
    // all training grasps of a data set holding both groups.
    let both: Vec<GraspRecord> = train_r.iter().chain(&novel_r).cloned().collect();
    let both_d = with(&both)?;
    let split = Fold {
        train: (0..train_r.len()).collect(),
        test: (train_r.len()..both.len()).collect(),
    };
    let report = baselines(&train_d, &folds, params)?;
    let chosen = [
        (Baseline::Majority, &report.majority),
        {
            let (b, s) = report.logistic.best();
            (*b, s)
        },
        {
            let (b, s) = report.knn.best();
            (*b, s)
        },
        {
            let (b, s) = report.svm.best();
            (*b, s)
        },
    ];
    for (b, score) in chosen {
        let p = b.fit_predict(&both_d, &split)?;
        scores.push(NovelScore {
            model: b.to_string(),
            setting: String::new(),
            held_out_object_accuracy: score.pooled.accuracy,
            novel: metrics(&p, &novel_d.y)?,
            per_object: per_object(novel, &novel_r, &p),
        });
    }
    Ok(CrossObjectStudy {
        variant,
        training: training.to_vec(),
        novel: novel.to_vec(),
        n_train: train_r.len(),
        n_novel: novel_r.len(),
        novel_stable: novel_d.n_stable(),
        scores,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stability::testdata;

    #[test]
    fn object_folds_leave_each_object_out() {
        let recs: Vec<GraspRecord> = ["a", "b", "a", "c", "b"]
            .iter()
            .enumerate()
            .map(|(i, o)| testdata::record(o, i as u64))
            .collect();
        let f = object_folds(&recs);
        assert_eq!(f.len(), 3);
        assert_eq!(f[0].test, vec![0, 2]);
        assert_eq!(f[0].train, vec![1, 3, 4]);
        assert_eq!(f[2].test, vec![3]);
    }

    #[test]
    fn one_model_scores_objects_it_never_saw() {
        let catalog = Catalog::default_catalog().unwrap();
        let training: Vec<String> = ["box_002", "oval_bottle", "spray_bottle"]
            .map(String::from)
            .to_vec();
        let novel = vec!["mug".to_string()];
        let recs = testdata::records(&["box_002", "oval_bottle", "spray_bottle", "mug"], 30);
        let params = StabilityParams {
            sigma_t: vec![1.0, 3.0],
            c: vec![1.0, 0.01],
            ..StabilityParams::default()
        };
        let s = study(
            &recs,
            &catalog,
            &training,
            &novel,
            Variant::TactilePose,
            &params,
        )
        .unwrap();
        assert_eq!((s.n_train, s.n_novel), (90, 30));
        // KLR with and without object features, then the majority, logistic, kNN and SVM.
        assert_eq!(s.scores.len(), 6);
        assert!(
            s.scores[5].model.starts_with("RBF SVM"),
            "{:?}",
            s.scores[5]
        );
        let klr = &s.scores[0];
        assert_eq!(klr.per_object.len(), 1);
        // The rule is the same on every object: KLR must carry it over.
        assert!(klr.novel.accuracy > 0.8, "{klr:?}");
        // The novel objects need catalog descriptors.
        let e = study(
            &recs,
            &catalog,
            &training,
            &["no_such".into()],
            Variant::Pose,
            &params,
        );
        assert!(e.is_err());
        // No novel grasps at all is refused.
        let e = study(
            &recs[..10],
            &catalog,
            &training,
            &["milk_bottle".into()],
            Variant::Pose,
            &params,
        );
        assert!(matches!(e, Err(ExperimentError::Params(_))));
    }
}
