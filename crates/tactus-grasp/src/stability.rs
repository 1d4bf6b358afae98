//! Grasp stability from touch and pose (paper 001): kernel logistic regression on tactile
//! moments, object-relative pose and approach angle, with the paper's three variants, 10-fold
//! model selection, baselines in the same folds, learning curves, calibration, saved models,
//! and a generic path for a user's own table of features.
//!
//! The flow: build a [`Dataset`] (from grasp records of one object, from records of many objects
//! with object features, or from a table), then [`cross_validate`] it (grid over `sigma_t`,
//! `sigma_a` and `c`), score [`baselines`] in the same folds, and [`train`] a
//! [`StabilityModel`] at the chosen grid point. Every result type prints as a terminal table.
use std::fmt;

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use tactus_core::GraspRecord;
use tactus_learn::LearnError;
use tactus_learn::checkpoint::{CheckpointStore, Start, fingerprint_of};
use tactus_learn::kernels::{BaseKernel, Factor, PoseBandwidths, ProductKernel};
use tactus_learn::klr::{FittedKlr, Klr, KlrParams, KlrWorkspace, probabilities_from_cross_gram};
use tactus_learn::knn::{Knn, KnnParams, MajorityClass, Weighting};
use tactus_learn::logistic::{LogisticParams, LogisticRegression};
use tactus_learn::rows::RowMatrix;
use tactus_learn::svm::{PlattSvm, RbfSvmParams};
use tactus_learn::validate::{
    BinaryMetrics, CurvePoint, CvScore, Fold, FoldLedger, GridSearch, LearningCurveParams,
    ReliabilityBin, binary_classes, expected_calibration_error, grid_search, grid_search_resumable,
    group_k_fold, learning_curve as cv_learning_curve, reliability_bins, stratified_k_fold,
};

use crate::error::GraspError;
use crate::features::{
    BlockKind, CellOrigin, FeatureLayout, GraspFeatureSpec, ObjectFeatures, PoseSource,
    Standardiser,
};

/// Paper 001's three classifiers (section IV-A, Table I rows).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    /// `K = K_t(t1, t2)`.
    Tactile,
    /// `K = K_g(g1, g2) K_a(a1, a2)`.
    Pose,
    /// `K = K_t K_g K_a` (Eq. 6).
    TactilePose,
}

impl Variant {
    /// The three, in Table I's order.
    pub const ALL: [Variant; 3] = [Variant::Tactile, Variant::Pose, Variant::TactilePose];

    /// Table I's row label.
    pub fn label(self) -> &'static str {
        match self {
            Variant::Tactile => "Tactile feedback only",
            Variant::Pose => "Pose feedback only",
            Variant::TactilePose => "Pose and tactile feedback",
        }
    }

    fn uses(self) -> (bool, bool) {
        match self {
            Variant::Tactile => (true, false),
            Variant::Pose => (false, true),
            Variant::TactilePose => (true, true),
        }
    }

    /// The features this variant's kernel reads.
    pub fn feature_spec(
        self,
        params: &StabilityParams,
        objects: Option<ObjectFeatures>,
    ) -> GraspFeatureSpec {
        let (tactile, pose) = self.uses();
        GraspFeatureSpec {
            tactile,
            pose,
            origin: params.origin,
            pose_source: params.pose_source,
            objects,
        }
    }
}

impl fmt::Display for Variant {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.label())
    }
}

/// Grids of the baselines, scored in the same folds as KLR.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BaselineParams {
    /// Ridge penalties of the linear logistic regression on standardised features (a
    /// positive penalty keeps it finite when the classes separate).
    pub logistic_l2: Vec<f64>,
    /// Neighbour counts of kNN on standardised features.
    pub knn_k: Vec<usize>,
    /// Costs `C` of the RBF SVM on standardised features.
    pub svm_c: Vec<f64>,
    /// The RBF SVM's `gamma` in units of `1 / d` for `d` standardised features: 1 is
    /// scikit-learn's `gamma = "scale"` on such features, a kernel width that grows with the
    /// number of features, so one grid serves the pose (7 columns) and the tactile variants.
    pub svm_gamma_scale: Vec<f64>,
}

impl Default for BaselineParams {
    fn default() -> Self {
        Self {
            logistic_l2: vec![0.01, 0.1, 1.0, 10.0, 100.0],
            knn_k: vec![1, 3, 5, 7, 9, 15],
            // Four decades of C around LIBSVM's default 1, and gamma from a quarter to four
            // times "scale": 12 points, each fit six SVMs (one and five for Platt's sigmoid).
            svm_c: vec![0.1, 1.0, 10.0, 100.0],
            svm_gamma_scale: vec![0.25, 1.0, 4.0],
        }
    }
}

/// How model selection picks the grid point from the cross-validated scores.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Selection {
    /// Highest pooled accuracy, then lowest log loss (paper 001: "rates obtained with the best
    /// parameters").
    #[default]
    Accuracy,
    /// Lowest pooled log loss (beyond the paper): accuracy alone can pick a heavily
    /// regularised point whose probabilities all sit near 1/2 with the right sign, useless to a
    /// robot that thresholds `P(stable)`.
    LogLoss,
}

impl Selection {
    /// The index of the chosen score (ties: the first in grid order).
    pub fn pick(self, scores: &[CvScore]) -> Option<usize> {
        let better = |a: &CvScore, b: &CvScore| match self {
            Selection::Accuracy => {
                a.pooled.accuracy > b.pooled.accuracy
                    || (a.pooled.accuracy == b.pooled.accuracy
                        && a.pooled.log_loss < b.pooled.log_loss)
            }
            Selection::LogLoss => a.pooled.log_loss < b.pooled.log_loss,
        };
        (0..scores.len()).reduce(|best, i| {
            if better(&scores[i], &scores[best]) {
                i
            } else {
                best
            }
        })
    }
}

/// Everything paper 001's stability experiment fixes or searches. `Default` is the paper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StabilityParams {
    /// Where tactile cell coordinates start in Eq. 1 (see [`CellOrigin`]).
    pub origin: CellOrigin,
    /// Which pose feeds `g` (paper: the tracker's).
    pub pose_source: PoseSource,
    /// Eq. 8's fixed bandwidths: 20 mm and 20 degrees.
    pub pose: PoseBandwidths,
    /// Tactile bandwidths tried (paper: "values between 0.5 and 5"). Also the bandwidths of a
    /// user's table columns.
    pub sigma_t: Vec<f64>,
    /// Approach-angle bandwidths tried, radians (Eq. 9; the paper searches only `sigma_t` and
    /// `c` in its experiments, so one value by default: 20 degrees, as the pose kernel's).
    pub sigma_a: Vec<f64>,
    /// Regularisation constants tried (Eq. 4; the paper does not list its grid). Listed from
    /// large to small so that each fit warm-starts from the more regularised one before it.
    pub c: Vec<f64>,
    /// Bandwidth of the object block of a cross-object model (on one-hot and standardised
    /// descriptors).
    pub object_sigma: f64,
    /// Cross-validation folds (paper: 10), stratified.
    pub folds: usize,
    pub seed: u64,
    /// Fit the tactile normaliser on each training fold (true), or on all of an object's data
    /// before splitting, as the paper's text reads (false; leaks the test folds' mean and
    /// variance into training).
    pub normalise_within_folds: bool,
    /// Newton settings (its `c` is replaced by each grid value).
    pub newton: KlrParams,
    pub baselines: BaselineParams,
    /// Bins of the reliability diagram.
    pub reliability_bins: usize,
    /// Which grid point model selection keeps (paper: the most accurate).
    pub selection: Selection,
}

impl StabilityParams {
    /// Checks every value before any fit, so that a bad configuration file is refused where it
    /// is read, naming the key, instead of deep inside the grid search: grids non-empty and
    /// finite and positive (`c`, bandwidths), at least two folds and one reliability bin, the
    /// pose bandwidths, the Newton settings and the baselines' grids.
    pub fn validate(&self) -> Result<(), GraspError> {
        let bad = |name: String, value: String, reason: &str| {
            Err(GraspError::Config {
                name,
                value,
                reason: reason.into(),
            })
        };
        for (name, values) in [
            ("sigma_t", &self.sigma_t),
            ("sigma_a", &self.sigma_a),
            ("c", &self.c),
        ] {
            if values.is_empty() {
                return Err(empty_grid(name));
            }
            if let Some((i, v)) = values
                .iter()
                .enumerate()
                .find(|(_, v)| !(v.is_finite() && **v > 0.0))
            {
                return bad(
                    format!("{name}[{i}]"),
                    v.to_string(),
                    "must be finite and positive",
                );
            }
        }
        if !(self.object_sigma.is_finite() && self.object_sigma > 0.0) {
            let v = self.object_sigma.to_string();
            return bad("object_sigma".into(), v, "must be finite and positive");
        }
        if self.folds < 2 {
            let v = self.folds.to_string();
            return bad("folds".into(), v, "cross-validation needs at least 2 folds");
        }
        if self.reliability_bins == 0 {
            return bad("reliability_bins".into(), "0".into(), "must be at least 1");
        }
        for (name, v) in [
            ("pose.position_m", self.pose.position_m),
            ("pose.rotation_rad", self.pose.rotation_rad),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(name.into(), v.to_string(), "must be finite and positive");
            }
        }
        self.pose.kernels()?;
        // The grid replaces the Newton settings' own `c`: check the rest.
        Klr::new(KlrParams {
            c: 1.0,
            ..self.newton
        })?;
        if let Some((i, v)) = (self.baselines.logistic_l2.iter().enumerate())
            .find(|(_, v)| !(v.is_finite() && **v >= 0.0))
        {
            let name = format!("baselines.logistic_l2[{i}]");
            return bad(name, v.to_string(), "must be finite and at least 0");
        }
        if let Some(i) = self.baselines.knn_k.iter().position(|&k| k == 0) {
            let name = format!("baselines.knn_k[{i}]");
            return bad(name, "0".into(), "must be at least 1");
        }
        for (key, grid) in [
            ("svm_c", &self.baselines.svm_c),
            ("svm_gamma_scale", &self.baselines.svm_gamma_scale),
        ] {
            if let Some((i, v)) = grid
                .iter()
                .enumerate()
                .find(|(_, v)| !(v.is_finite() && **v > 0.0))
            {
                let name = format!("baselines.{key}[{i}]");
                return bad(name, v.to_string(), "must be finite and positive");
            }
        }
        Ok(())
    }
}

impl Default for StabilityParams {
    fn default() -> Self {
        Self {
            origin: CellOrigin::One,
            pose_source: PoseSource::Tracked,
            pose: PoseBandwidths::default(),
            sigma_t: (1..=10).map(|k| 0.5 * k as f64).collect(),
            sigma_a: vec![20f64.to_radians()],
            c: vec![100.0, 10.0, 1.0, 0.1, 0.01, 0.001],
            object_sigma: 1.0,
            folds: 10,
            seed: 1,
            normalise_within_folds: true,
            newton: KlrParams::default(),
            baselines: BaselineParams::default(),
            reliability_bins: 10,
            selection: Selection::Accuracy,
        }
    }
}

/// One point of the model-selection grid; a bandwidth is `None` when the kernel has no such
/// factor (no tactile block in the pose-only variant, no angle in the tactile-only one).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridPoint {
    pub sigma_t: Option<f64>,
    pub sigma_a: Option<f64>,
    pub c: f64,
}

impl fmt::Display for GridPoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(s) = self.sigma_t {
            write!(f, "sigma_t = {s}, ")?;
        }
        if let Some(s) = self.sigma_a {
            write!(f, "sigma_a = {:.1} deg, ", s.to_degrees())?;
        }
        write!(f, "c = {}", self.c)
    }
}

/// Labelled feature rows and how they are laid out; raw (not yet standardised).
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    pub layout: FeatureLayout,
    pub x: RowMatrix,
    /// `true` = stable.
    pub y: Vec<bool>,
    /// What the data is about, for reports (an object's name, `"all objects"`, a file).
    pub name: String,
    /// The paper variant, when the data comes from grasp records of one kind.
    pub variant: Option<Variant>,
    /// Records left out as solver spikes.
    pub spikes_left_out: usize,
    /// The group of each sample (an object), when cross-validation is to hold whole groups out
    /// ([`Dataset::with_groups`]).
    pub groups: Option<Vec<usize>>,
}

impl Dataset {
    /// Paper 001's per-object data set for `variant`: every record must be of the same object.
    pub fn for_variant(
        records: &[GraspRecord],
        variant: Variant,
        params: &StabilityParams,
    ) -> Result<Self, GraspError> {
        let first = records
            .first()
            .ok_or_else(|| GraspError::Dataset("no grasp records".into()))?;
        if let Some(other) = records.iter().find(|r| r.object != first.object) {
            return Err(GraspError::Dataset(format!(
                "records of several objects ({:?} and {:?}): paper 001's models are per object \
                 (filter by object, or use Dataset::cross_object)",
                first.object, other.object
            )));
        }
        Self::of_variant(records, variant, None, params, first.object.clone())
    }

    /// One data set over several objects, with object identity and descriptors as features
    /// (beyond the paper: one model for a catalog, and a chance on novel objects).
    pub fn cross_object(
        records: &[GraspRecord],
        variant: Variant,
        objects: ObjectFeatures,
        params: &StabilityParams,
    ) -> Result<Self, GraspError> {
        Self::of_variant(
            records,
            variant,
            Some(objects),
            params,
            "all objects".into(),
        )
    }

    /// [`Dataset::from_records`] with the features of `variant` (and `objects`' descriptors
    /// for a data set across objects), the variant kept with the data.
    fn of_variant(
        records: &[GraspRecord],
        variant: Variant,
        objects: Option<ObjectFeatures>,
        params: &StabilityParams,
        name: String,
    ) -> Result<Self, GraspError> {
        let spec = variant.feature_spec(params, objects);
        let mut d = Self::from_records(records, spec, name)?;
        d.variant = Some(variant);
        Ok(d)
    }

    /// Features of `spec` for every record but those flagged as solver spikes
    /// ([`tactus_core::Outcome::solver_spike`]): their percepts are a solver's transient, not a
    /// grasp, so they are left out and counted in [`Dataset::spikes_left_out`].
    pub fn from_records(
        records: &[GraspRecord],
        spec: GraspFeatureSpec,
        name: String,
    ) -> Result<Self, GraspError> {
        let spikes = records.iter().filter(|r| r.outcome.solver_spike).count();
        let kept: Vec<GraspRecord>;
        let records = if spikes == 0 {
            records
        } else {
            kept = records
                .iter()
                .filter(|r| !r.outcome.solver_spike)
                .cloned()
                .collect();
            &kept
        };
        if records.is_empty() {
            return Err(GraspError::Dataset(format!(
                "all {spikes} records are flagged as solver spikes"
            )));
        }
        let layout = FeatureLayout::for_records(spec, records)?;
        let x = layout.extract_all(records)?;
        let y = records.iter().map(|r| r.outcome.is_stable()).collect();
        Ok(Self {
            layout,
            x,
            y,
            name,
            variant: None,
            spikes_left_out: spikes,
            groups: None,
        })
    }

    /// A user's table: `label` names a column of 0 (unstable) and 1 (stable), `features` the
    /// columns to learn from (tactile cells or precomputed features of any sensor).
    pub fn from_table(
        name: &str,
        columns: &[String],
        rows: &[Vec<f64>],
        label: &str,
        features: &[String],
    ) -> Result<Self, GraspError> {
        let find = |c: &str| {
            columns.iter().position(|n| n == c).ok_or_else(|| {
                GraspError::Dataset(format!(
                    "{name}: no column named {c:?}; the columns are {}",
                    columns.join(", ")
                ))
            })
        };
        if features.is_empty() {
            return Err(GraspError::Dataset(format!(
                "{name}: no feature columns named"
            )));
        }
        let li = find(label)?;
        let fi = features
            .iter()
            .map(|f| find(f))
            .collect::<Result<Vec<_>, _>>()?;
        if fi.contains(&li) {
            return Err(GraspError::Dataset(format!(
                "{name}: the label column {label:?} cannot also be a feature"
            )));
        }
        let mut data = Vec::with_capacity(rows.len() * fi.len());
        let mut y = Vec::with_capacity(rows.len());
        for (r, row) in rows.iter().enumerate() {
            if row.len() != columns.len() {
                return Err(GraspError::Dataset(format!(
                    "{name}: row {} has {} values for {} columns",
                    r + 1,
                    row.len(),
                    columns.len()
                )));
            }
            y.push(match row[li] {
                1.0 => true,
                0.0 => false,
                v => {
                    return Err(GraspError::Dataset(format!(
                        "{name}: row {}: label {label:?} is {v}; it must be 0 (unstable) or 1 \
                         (stable)",
                        r + 1
                    )));
                }
            });
            data.extend(fi.iter().map(|&j| row[j]));
        }
        Ok(Self {
            layout: FeatureLayout::Columns {
                names: features.to_vec(),
            },
            x: RowMatrix::new(rows.len(), fi.len(), data)?,
            y,
            name: name.to_string(),
            variant: None,
            spikes_left_out: 0,
            groups: None,
        })
    }

    /// Cross-validation that holds whole groups out: `names[i]` is sample `i`'s group (an
    /// object's name), so each fold tests on groups its training set never saw.
    pub fn with_groups(mut self, names: &[String]) -> Result<Self, GraspError> {
        if names.len() != self.y.len() {
            return Err(GraspError::Dataset(format!(
                "{}: {} group names for {} samples",
                self.name,
                names.len(),
                self.y.len()
            )));
        }
        let mut seen: Vec<&str> = Vec::new();
        let groups = names
            .iter()
            .map(|n| {
                seen.iter().position(|s| s == n).unwrap_or_else(|| {
                    seen.push(n);
                    seen.len() - 1
                })
            })
            .collect();
        self.groups = Some(groups);
        Ok(self)
    }

    /// Number of stable samples.
    pub fn n_stable(&self) -> usize {
        self.y.iter().filter(|&&s| s).count()
    }

    /// A fingerprint of the features and labels (FNV-1a, 64 bits, hex), stored with a model
    /// so a report can say which data trained it.
    pub fn fingerprint(&self) -> String {
        let mut h = tactus_core::seed::Fnv1a::default();
        h.write(&(self.x.n_rows() as u64).to_le_bytes());
        h.write(&(self.x.n_cols() as u64).to_le_bytes());
        for v in self.x.as_slice() {
            h.write(&v.to_bits().to_le_bytes());
        }
        for &s in &self.y {
            h.write(&[u8::from(s)]);
        }
        format!("{:016x}", h.finish())
    }

    fn check_trainable(&self, folds: usize) -> Result<(), GraspError> {
        let n = self.y.len();
        let stable = self.n_stable();
        if stable == 0 || stable == n {
            return Err(GraspError::Dataset(format!(
                "{}: all {n} grasps are {}; a stability model needs both outcomes",
                self.name,
                if stable == 0 { "unstable" } else { "stable" }
            )));
        }
        if n < folds {
            return Err(GraspError::Dataset(format!(
                "{}: {n} grasps cannot make {folds} folds",
                self.name
            )));
        }
        Ok(())
    }
}

fn empty_grid(name: &str) -> GraspError {
    GraspError::Config {
        name: name.into(),
        value: "[]".into(),
        reason: "the grid needs at least one value".into(),
    }
}

/// The grid of [`StabilityParams`] for a layout: `sigma_t` only if the kernel has a tactile (or
/// table) block, `sigma_a` only if it has an angle.
pub fn grid(
    layout: &FeatureLayout,
    params: &StabilityParams,
) -> Result<Vec<GridPoint>, GraspError> {
    let blocks = layout.blocks();
    let has = |k: BlockKind| blocks.iter().any(|b| b.kind == k);
    let axis = |used: bool, values: &[f64], name: &str| {
        if !used {
            Ok(vec![None])
        } else if values.is_empty() {
            Err(empty_grid(name))
        } else {
            Ok(values.iter().map(|&v| Some(v)).collect())
        }
    };
    let st = axis(
        has(BlockKind::Tactile) || has(BlockKind::Columns),
        &params.sigma_t,
        "sigma_t",
    )?;
    let sa = axis(has(BlockKind::Angle), &params.sigma_a, "sigma_a")?;
    if params.c.is_empty() {
        return Err(empty_grid("c"));
    }
    let mut points = Vec::new();
    for &sigma_t in &st {
        for &sigma_a in &sa {
            for &c in &params.c {
                points.push(GridPoint {
                    sigma_t,
                    sigma_a,
                    c,
                });
            }
        }
    }
    Ok(points)
}

/// Paper 001, Eq. 6 and section IV-A: the product kernel over the layout's blocks at `point`.
pub fn kernel_for(
    layout: &FeatureLayout,
    point: &GridPoint,
    params: &StabilityParams,
) -> Result<ProductKernel, GraspError> {
    let (position, orientation) = params.pose.kernels()?;
    let need = |v: Option<f64>, name: &str| {
        v.ok_or_else(|| GraspError::Config {
            name: name.into(),
            value: "none".into(),
            reason: "the kernel has a block that needs this bandwidth".into(),
        })
    };
    let factors = layout
        .blocks()
        .into_iter()
        .map(|b| {
            let kernel = match b.kind {
                BlockKind::Tactile | BlockKind::Columns => {
                    BaseKernel::gaussian(need(point.sigma_t, "sigma_t")?)?
                }
                BlockKind::Position => position,
                BlockKind::Orientation => orientation,
                BlockKind::Angle => BaseKernel::gaussian(need(point.sigma_a, "sigma_a")?)?,
                BlockKind::Object => BaseKernel::gaussian(params.object_sigma)?,
            };
            Ok(Factor {
                start: b.start,
                len: b.len,
                kernel,
            })
        })
        .collect::<Result<Vec<_>, GraspError>>()?;
    Ok(ProductKernel::new(layout.n_cols(), factors)?)
}

fn labels_at(y: &[bool], idx: &[usize]) -> Vec<bool> {
    idx.iter().map(|&i| y[i]).collect()
}

/// Training and test rows of a fold, standardised by `normaliser` or by one fitted on the
/// training rows over `mask`.
fn fold_rows(
    x: &RowMatrix,
    fold: &Fold,
    mask: &[bool],
    normaliser: Option<&Standardiser>,
) -> Result<(RowMatrix, RowMatrix), GraspError> {
    let train = x.select_rows(&fold.train)?;
    let test = x.select_rows(&fold.test)?;
    let fitted;
    let norm = match normaliser {
        Some(n) => n,
        None => {
            fitted = Standardiser::fit(&train, mask)?;
            &fitted
        }
    };
    Ok((norm.transform(&train)?, norm.transform(&test)?))
}

/// KLR test probabilities for every grid point on one fold. The kernel statistics are computed
/// once per fold; consecutive points with the same bandwidths share the Gram matrix and
/// warm-start Newton.
fn klr_fold(
    data: &Dataset,
    fold: &Fold,
    points: &[GridPoint],
    params: &StabilityParams,
    normaliser: Option<&Standardiser>,
) -> Result<Vec<Vec<f64>>, GraspError> {
    let (train, test) = fold_rows(
        &data.x,
        fold,
        &data.layout.standardised_columns(),
        normaliser,
    )?;
    let y = labels_at(&data.y, &fold.train);
    let Some(first) = points.first() else {
        return Ok(Vec::new());
    };
    let base = kernel_for(&data.layout, first, params)?;
    let s_train = base.pair_stats(&train, &train)?;
    let s_test = base.pair_stats(&test, &train)?;
    let mut ws = KlrWorkspace::new(train.n_rows());
    let (mut g, mut cross) = (DMatrix::zeros(0, 0), DMatrix::zeros(0, 0));
    let mut previous: Option<&GridPoint> = None;
    points
        .iter()
        .map(|point| {
            let same_kernel =
                previous.is_some_and(|p| p.sigma_t == point.sigma_t && p.sigma_a == point.sigma_a);
            previous = Some(point);
            let klr = Klr::new(KlrParams {
                c: point.c,
                ..params.newton
            })?;
            let sol = if same_kernel {
                klr.fit_gram_warm(&g, &y, &mut ws)?
            } else {
                let k = kernel_for(&data.layout, point, params)?;
                k.gram_from_stats(&s_train, &mut g)?;
                k.gram_from_stats(&s_test, &mut cross)?;
                klr.fit_gram(&g, &y, &mut ws)?
            };
            let mut p = vec![0.0; test.n_rows()];
            probabilities_from_cross_gram(&cross, &sol.v, &mut p)?;
            Ok(p)
        })
        .collect()
}

fn whole_data_normaliser(
    data: &Dataset,
    params: &StabilityParams,
) -> Result<Option<Standardiser>, GraspError> {
    if params.normalise_within_folds {
        Ok(None)
    } else {
        Ok(Some(Standardiser::fit(
            &data.x,
            &data.layout.standardised_columns(),
        )?))
    }
}

/// Seeded folds of a data set (stream 0 of `params.seed`): stratified, or grouped when the
/// data set has groups ([`Dataset::with_groups`]).
pub fn folds_for(data: &Dataset, params: &StabilityParams) -> Result<Vec<Fold>, GraspError> {
    data.check_trainable(params.folds)?;
    Ok(match &data.groups {
        Some(groups) => group_k_fold(groups, params.folds, params.seed, 0)?,
        None => stratified_k_fold(&binary_classes(&data.y), params.folds, params.seed, 0)?,
    })
}

/// The result of KLR model selection on one data set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StabilityCv {
    pub name: String,
    pub variant: Option<Variant>,
    pub n: usize,
    pub n_stable: usize,
    pub folds: usize,
    /// Whether the folds held whole groups out ([`Dataset::with_groups`]).
    #[serde(default)]
    pub grouped: bool,
    pub seed: u64,
    pub search: GridSearch<GridPoint>,
    /// Reliability diagram of the best point's out-of-fold probabilities.
    pub reliability: Vec<ReliabilityBin>,
    pub expected_calibration_error: f64,
    /// The best point's out-of-fold probabilities, by sample.
    pub best_probabilities: Vec<f64>,
}

impl StabilityCv {
    /// The chosen grid point and its scores.
    pub fn best(&self) -> (&GridPoint, &CvScore) {
        self.search.best()
    }
}

/// Paper 001, section IV-A: 10-fold cross-validation of KLR over the grid, stratified and
/// seeded folds; the best point by pooled accuracy.
pub fn cross_validate(data: &Dataset, params: &StabilityParams) -> Result<StabilityCv, GraspError> {
    let folds = folds_for(data, params)?;
    cross_validate_in(data, &folds, params)
}

/// [`cross_validate`] in given folds (so baselines and variants share them).
pub fn cross_validate_in(
    data: &Dataset,
    folds: &[Fold],
    params: &StabilityParams,
) -> Result<StabilityCv, GraspError> {
    cross_validate_observed(data, folds, params, &|| ())
}

/// [`cross_validate_in`], calling `fold_done` (from worker threads) as each fold's whole grid
/// is done: `folds.len()` calls in all, for a progress bar.
pub fn cross_validate_observed(
    data: &Dataset,
    folds: &[Fold],
    params: &StabilityParams,
    fold_done: &(dyn Fn() + Sync),
) -> Result<StabilityCv, GraspError> {
    cross_validate_ledger(data, folds, params, fold_done, None)
}

/// The checkpoint of a cross-validation grid (JSON): each finished fold's out-of-fold
/// probabilities `[grid point][test sample]`, under the fingerprint of the data, the settings,
/// the grid and the folds.
#[derive(Debug, Serialize, Deserialize)]
struct GridCheckpoint {
    fingerprint: String,
    folds: std::collections::BTreeMap<usize, Vec<Vec<f64>>>,
}

/// [`cross_validate_observed`] that survives being killed. The unit of work is a fold (its
/// whole grid: the folds share per-fold work across grid points), and after each fold the
/// finished folds' probabilities are saved in `store`; started again with the checkpoint of the
/// same data, settings and folds, it skips the folds done and gives the result an
/// uninterrupted run gives, byte for byte (JSON keeps every f64 exactly). A checkpoint that
/// cannot be read or was made for other inputs is not used: the search starts over and says
/// why through [`CheckpointStore::started`].
pub fn cross_validate_checkpointed(
    data: &Dataset,
    folds: &[Fold],
    params: &StabilityParams,
    fold_done: &(dyn Fn() + Sync),
    store: &mut (dyn CheckpointStore + Send),
) -> Result<StabilityCv, GraspError> {
    data.check_trainable(2)?;
    let points = grid(&data.layout, params)?;
    let fingerprint = fingerprint_of(
        "the cross-validation inputs",
        &(data.fingerprint(), &data.layout, params, &points, folds),
    )?;
    let (start, done) = match store.load()? {
        None => (Start::Fresh, Default::default()),
        Some(bytes) => match serde_json::from_slice::<GridCheckpoint>(&bytes) {
            Err(e) => (
                Start::Restarted {
                    why: format!("unreadable checkpoint ({e})"),
                },
                Default::default(),
            ),
            Ok(c) if c.fingerprint != fingerprint => (
                Start::Restarted {
                    why: "the checkpoint was made for other data, settings or folds".into(),
                },
                Default::default(),
            ),
            Ok(c) => (
                Start::Resumed {
                    at: format!("{} of {} folds done", c.folds.len(), folds.len()),
                },
                c.folds,
            ),
        },
    };
    store.started(&start);
    let ledger_done = (0..folds.len()).map(|k| done.get(&k).cloned()).collect();
    let state = std::sync::Mutex::new((
        store,
        GridCheckpoint {
            fingerprint,
            folds: done,
        },
    ));
    let finished = |k: usize, preds: &[Vec<f64>]| {
        let mut guard = state.lock().map_err(|_| LearnError::Checkpoint {
            reason: "a fold panicked while saving".into(),
        })?;
        let (store, checkpoint) = &mut *guard;
        checkpoint.folds.insert(k, preds.to_vec());
        let bytes = serde_json::to_vec(&*checkpoint).map_err(|e| LearnError::Checkpoint {
            reason: format!("cannot encode the grid checkpoint: {e}"),
        })?;
        store.save(&bytes)
    };
    let ledger = FoldLedger {
        done: ledger_done,
        finished: &finished,
    };
    cross_validate_ledger(data, folds, params, fold_done, Some(&ledger))
}

fn cross_validate_ledger(
    data: &Dataset,
    folds: &[Fold],
    params: &StabilityParams,
    fold_done: &(dyn Fn() + Sync),
    ledger: Option<&FoldLedger<'_>>,
) -> Result<StabilityCv, GraspError> {
    data.check_trainable(2)?;
    let points = grid(&data.layout, params)?;
    let global = whole_data_normaliser(data, params)?;
    let (mut search, mut oof) =
        grid_search_resumable(points, &data.y, folds, ledger, |fold, pts| {
            let p = klr_fold(data, fold, pts, params, global.as_ref());
            fold_done();
            p
        })?;
    if let Some(best) = params.selection.pick(&search.scores) {
        search.best = best;
    }
    let oof = oof.swap_remove(search.best);
    let reliability = reliability_bins(&oof, &data.y, params.reliability_bins)?;
    Ok(StabilityCv {
        name: data.name.clone(),
        variant: data.variant,
        n: data.y.len(),
        n_stable: data.n_stable(),
        folds: folds.len(),
        grouped: data.groups.is_some(),
        seed: params.seed,
        expected_calibration_error: expected_calibration_error(&reliability),
        reliability,
        best_probabilities: oof,
        search,
    })
}

/// Nested cross-validation of the whole model selection: in each outer fold, the grid search
/// runs on the outer-training part alone (its own inner folds), the model is trained there at
/// the point it picks, and the outer test part is scored. The pooled outer accuracy estimates
/// what selection plus training achieves on unseen data; the best grid point's accuracy of
/// [`StabilityCv`] (paper 001's figure) is the maximum over the grid of estimates made on the
/// same folds, so it is optimistic.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NestedCv {
    /// Outer folds, and the inner folds of each outer-training part (fewer than
    /// [`StabilityParams::folds`] when grouped and the part holds fewer groups).
    pub outer_folds: usize,
    pub inner_folds: Vec<usize>,
    pub grouped: bool,
    /// The grid point each outer fold's selection picked.
    pub chosen: Vec<GridPoint>,
    /// Metrics of the pooled outer-test probabilities.
    pub pooled: BinaryMetrics,
    /// The outer-test probabilities, by sample.
    pub probabilities: Vec<f64>,
}

impl Dataset {
    /// The samples at `idx`, in that order (groups renumbered in order of appearance).
    pub fn subset(&self, idx: &[usize]) -> Result<Self, GraspError> {
        let groups = self.groups.as_ref().map(|g| {
            let mut seen: Vec<usize> = Vec::new();
            idx.iter()
                .map(|&i| {
                    seen.iter().position(|&s| s == g[i]).unwrap_or_else(|| {
                        seen.push(g[i]);
                        seen.len() - 1
                    })
                })
                .collect()
        });
        Ok(Self {
            layout: self.layout.clone(),
            x: self.x.select_rows(idx)?,
            y: labels_at(&self.y, idx),
            name: self.name.clone(),
            variant: self.variant,
            spikes_left_out: self.spikes_left_out,
            groups,
        })
    }
}

/// [`NestedCv`] in the outer `folds` (those of [`folds_for`], so the outer test sets are the
/// ones the best-grid-point figure is computed on). Inner folds use stream `1 + k` of
/// `params.seed` for outer fold `k`; grouped data get grouped inner folds, as many as
/// `params.folds` or the number of groups in the outer-training part if smaller (at least 2).
pub fn nested_cross_validate(
    data: &Dataset,
    folds: &[Fold],
    params: &StabilityParams,
) -> Result<NestedCv, GraspError> {
    nested_cross_validate_observed(data, folds, params, &|| ())
}

/// [`nested_cross_validate`], calling `outer_done` as each outer fold is scored:
/// `folds.len()` calls in all, for a progress bar.
pub fn nested_cross_validate_observed(
    data: &Dataset,
    folds: &[Fold],
    params: &StabilityParams,
    outer_done: &dyn Fn(),
) -> Result<NestedCv, GraspError> {
    data.check_trainable(2)?;
    let n = data.y.len();
    let mut probabilities = vec![f64::NAN; n];
    let mut chosen = Vec::with_capacity(folds.len());
    let mut inner_folds = Vec::with_capacity(folds.len());
    for (k, fold) in folds.iter().enumerate() {
        let train_part = data.subset(&fold.train)?;
        let test_part = data.subset(&fold.test)?;
        let stream = 1 + k as u64;
        let inner = match &train_part.groups {
            Some(groups) => {
                let n_groups = groups.iter().max().map_or(0, |m| m + 1);
                let k_inner = params.folds.min(n_groups);
                if k_inner < 2 {
                    return Err(GraspError::Dataset(format!(
                        "{}: outer fold {} leaves {n_groups} group(s) for training; nested \
                         cross-validation needs at least 2",
                        data.name,
                        k + 1
                    )));
                }
                group_k_fold(groups, k_inner, params.seed, stream)?
            }
            None => {
                train_part.check_trainable(params.folds)?;
                stratified_k_fold(
                    &binary_classes(&train_part.y),
                    params.folds,
                    params.seed,
                    stream,
                )?
            }
        };
        inner_folds.push(inner.len());
        let cv = cross_validate_in(&train_part, &inner, params)?;
        let point = *cv.best().0;
        let model = train(&train_part, &point, params)?;
        let p = model.predict_dataset(&test_part)?;
        for (&i, v) in fold.test.iter().zip(p) {
            probabilities[i] = v;
        }
        chosen.push(point);
        outer_done();
    }
    if let Some(i) = probabilities.iter().position(|p| p.is_nan()) {
        return Err(GraspError::Dataset(format!(
            "{}: sample {i} is in no outer test fold",
            data.name
        )));
    }
    Ok(NestedCv {
        outer_folds: folds.len(),
        inner_folds,
        grouped: data.groups.is_some(),
        chosen,
        pooled: BinaryMetrics::compute(&probabilities, &data.y)?,
        probabilities,
    })
}

impl fmt::Display for NestedCv {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (lo, hi) = (
            self.inner_folds.iter().min().copied().unwrap_or(0),
            self.inner_folds.iter().max().copied().unwrap_or(0),
        );
        let inner = if lo == hi {
            format!("{lo}")
        } else {
            format!("{lo}-{hi}")
        };
        writeln!(
            f,
            "  nested accuracy {:.1}% (balanced {:.1}%, log loss {:.3}): the grid search \
             repeated inside each of the {} outer{} folds on its training part ({inner} inner \
             folds), the picked point trained there and scored on the outer test part; the \
             best-grid-point accuracy above picks the point on the test folds themselves, so \
             it is the optimistic one",
            100.0 * self.pooled.accuracy,
            100.0 * self.pooled.balanced_accuracy,
            self.pooled.log_loss,
            self.outer_folds,
            if self.grouped { " grouped" } else { "" }
        )?;
        let picks: Vec<String> = self.chosen.iter().map(|p| p.to_string()).collect();
        writeln!(
            f,
            "  points picked by the outer folds: {}",
            picks.join("; ")
        )
    }
}

/// Baselines scored in the same folds as KLR (beyond paper 001).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BaselineReport {
    /// Training-fold class frequency.
    pub majority: CvScore,
    /// Linear logistic regression on standardised features, over the ridge grid.
    pub logistic: GridSearch<Baseline>,
    /// kNN on standardised features, over the k grid.
    pub knn: GridSearch<Baseline>,
    /// RBF C-SVC (LIBSVM's, through `libsvm-rs`) on standardised features, with Platt's
    /// probabilities, over the C x gamma grid.
    pub svm: GridSearch<Baseline>,
}

fn with_constant(rows: &RowMatrix) -> Result<RowMatrix, GraspError> {
    let mut d = Vec::with_capacity(rows.n_rows() * (rows.n_cols() + 1));
    for r in rows.rows() {
        d.push(1.0);
        d.extend_from_slice(r);
    }
    Ok(RowMatrix::new(rows.n_rows(), rows.n_cols() + 1, d)?)
}

/// One baseline classifier at one setting (beyond paper 001), on all of a data set's columns.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Baseline {
    /// The training rows' stable share, whatever the features.
    Majority,
    /// Linear logistic regression with an intercept and this ridge penalty, on standardised
    /// features.
    Logistic { l2_penalty: f64 },
    /// Uniformly weighted k nearest neighbours on standardised features.
    Knn { k: usize },
    /// RBF C-SVC with cost `c` and `gamma = gamma_scale / d` on `d` standardised features;
    /// `P(stable)` is Platt's sigmoid of the decision value, fitted on five seeded folds of the
    /// training rows.
    Svm { c: f64, gamma_scale: f64 },
}

impl fmt::Display for Baseline {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Baseline::Majority => f.write_str("majority class"),
            Baseline::Logistic { l2_penalty } => {
                write!(f, "logistic regression (ridge {l2_penalty})")
            }
            Baseline::Knn { k } => write!(f, "k-nearest neighbours (k = {k})"),
            Baseline::Svm { c, gamma_scale } => {
                write!(f, "RBF SVM (C = {c}, gamma = {gamma_scale}/d)")
            }
        }
    }
}

impl Baseline {
    /// Fits on rows `fold.train` of `data` (standardised on them) and returns `P(stable)` of
    /// rows `fold.test`. The rows need not partition the data: a fold can be a train/test split
    /// by object.
    pub fn fit_predict(&self, data: &Dataset, fold: &Fold) -> Result<Vec<f64>, GraspError> {
        let y = labels_at(&data.y, &fold.train);
        // An SVM needs both classes; a training part of one class gets its frequency, as the
        // other baselines' fits then predict.
        let one_class = y.iter().all(|&s| s) || y.iter().all(|&s| !s);
        if *self == Baseline::Majority || (one_class && matches!(self, Baseline::Svm { .. })) {
            let m = MajorityClass::fit_binary(&y)?;
            return Ok(vec![m.positive_probability(); fold.test.len()]);
        }
        let all = vec![true; data.x.n_cols()];
        let (train, test) = fold_rows(&data.x, fold, &all, None)?;
        match *self {
            Baseline::Majority => unreachable!("handled above"),
            Baseline::Logistic { l2_penalty } => {
                let (train, test) = (with_constant(&train)?, with_constant(&test)?);
                let fit = LogisticRegression::new(LogisticParams {
                    l2_penalty,
                    ..LogisticParams::default()
                })?
                .fit_binary(&train, &y)?;
                test.rows()
                    .map(|r| fit.predict_proba(r).map_err(GraspError::from))
                    .collect()
            }
            Baseline::Knn { k } => {
                let params = KnnParams {
                    k,
                    weighting: Weighting::Uniform,
                };
                let m = Knn::fit_binary(params, train, &y)?;
                Ok(m.predict_positive(&test)?)
            }
            Baseline::Svm { c, gamma_scale } => {
                let params = RbfSvmParams {
                    c,
                    gamma: gamma_scale / train.n_cols().max(1) as f64,
                    seed: SVM_CALIBRATION_SEED,
                    tolerance: RbfSvmParams::DEFAULT_TOLERANCE,
                };
                let m = PlattSvm::fit_binary(&params, &train, &y)?;
                Ok(m.predict_positive(&test)?)
            }
        }
    }
}

/// Seed of the RBF SVM's Platt folds: a fixed one, so that a baseline's probabilities depend
/// only on its training rows (the folds it is scored in carry the experiment's seed).
const SVM_CALIBRATION_SEED: u64 = 0x05ee_d5f3;

/// Majority class, linear logistic regression, kNN and an RBF SVM on the data set's features,
/// in `folds`.
pub fn baselines(
    data: &Dataset,
    folds: &[Fold],
    params: &StabilityParams,
) -> Result<BaselineReport, GraspError> {
    data.check_trainable(2)?;
    let search = |points: Vec<Baseline>| {
        grid_search(points, &data.y, folds, |fold, points| {
            points.iter().map(|b| b.fit_predict(data, fold)).collect()
        })
    };
    let majority = search(vec![Baseline::Majority])?.scores.remove(0);
    let logistic = search(
        params
            .baselines
            .logistic_l2
            .iter()
            .map(|&l2_penalty| Baseline::Logistic { l2_penalty })
            .collect(),
    )?;
    let knn = search(
        params
            .baselines
            .knn_k
            .iter()
            .map(|&k| Baseline::Knn { k })
            .collect(),
    )?;
    let b = &params.baselines;
    let svm = search(
        b.svm_c
            .iter()
            .flat_map(|&c| {
                b.svm_gamma_scale
                    .iter()
                    .map(move |&gamma_scale| Baseline::Svm { c, gamma_scale })
            })
            .collect(),
    )?;
    Ok(BaselineReport {
        majority,
        logistic,
        knn,
        svm,
    })
}

/// Paper 001, Fig. 6: repeated 10-fold CV accuracy of KLR at a fixed grid point on growing
/// stratified subsets of the data.
pub fn learning_curve(
    data: &Dataset,
    point: &GridPoint,
    curve: &LearningCurveParams,
    params: &StabilityParams,
) -> Result<Vec<CurvePoint>, GraspError> {
    learning_curve_observed(data, point, curve, params, &|| ())
}

/// [`learning_curve`], calling `fold_done` (from worker threads) after each fold fit:
/// `fractions x repeats x folds` calls in all, for a progress bar.
pub fn learning_curve_observed(
    data: &Dataset,
    point: &GridPoint,
    curve: &LearningCurveParams,
    params: &StabilityParams,
    fold_done: &(dyn Fn() + Sync),
) -> Result<Vec<CurvePoint>, GraspError> {
    data.check_trainable(2)?;
    let global = whole_data_normaliser(data, params)?;
    cv_learning_curve(&data.y, curve, |fold| {
        let p = klr_fold(
            data,
            fold,
            std::slice::from_ref(point),
            params,
            global.as_ref(),
        )
        .map(|mut v| v.swap_remove(0));
        fold_done();
        p
    })
}

/// Model kind for `tactus_io::model::{save_json, load_json}`.
pub const MODEL_KIND: &str = "stability";
/// Bumped whenever [`StabilityModel`]'s serialised form changes.
pub const MODEL_SCHEMA_VERSION: u32 = 1;

/// A trained stability predictor: feature layout, normaliser, kernel and bandwidths, `c`, the
/// fitted KLR (training samples and weights), and where it came from. Deserialising checks
/// that the parts fit together.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ModelRepr")]
pub struct StabilityModel {
    layout: FeatureLayout,
    variant: Option<Variant>,
    normaliser: Standardiser,
    point: GridPoint,
    klr: FittedKlr<ProductKernel>,
    training_fingerprint: String,
    trained_on: String,
    tactus_version: String,
}

#[derive(Deserialize)]
struct ModelRepr {
    layout: FeatureLayout,
    variant: Option<Variant>,
    normaliser: Standardiser,
    point: GridPoint,
    klr: FittedKlr<ProductKernel>,
    training_fingerprint: String,
    trained_on: String,
    tactus_version: String,
}

impl TryFrom<ModelRepr> for StabilityModel {
    type Error = GraspError;
    fn try_from(r: ModelRepr) -> Result<Self, GraspError> {
        let p = r.layout.n_cols();
        let bad = |what: &str, got: usize| GraspError::FeatureLayout {
            what: format!("stability model {what}"),
            expected: format!("{p} columns ({})", r.layout.summary()),
            got: format!("{got} columns"),
        };
        if r.normaliser.n_cols() != p {
            return Err(bad("normaliser", r.normaliser.n_cols()));
        }
        let klr = r.klr.validate()?;
        if klr.kernel().dim() != p {
            return Err(bad("kernel", klr.kernel().dim()));
        }
        let blocks: Vec<(usize, usize)> =
            r.layout.blocks().iter().map(|b| (b.start, b.len)).collect();
        let factors: Vec<(usize, usize)> = klr
            .kernel()
            .factors()
            .iter()
            .map(|f| (f.start, f.len))
            .collect();
        if blocks != factors {
            return Err(GraspError::FeatureLayout {
                what: "stability model kernel blocks".into(),
                expected: format!("{blocks:?}"),
                got: format!("{factors:?}"),
            });
        }
        Ok(Self {
            layout: r.layout,
            variant: r.variant,
            normaliser: r.normaliser,
            point: r.point,
            klr,
            training_fingerprint: r.training_fingerprint,
            trained_on: r.trained_on,
            tactus_version: r.tactus_version,
        })
    }
}

/// Fits the final model on all of `data` at `point`.
pub fn train(
    data: &Dataset,
    point: &GridPoint,
    params: &StabilityParams,
) -> Result<StabilityModel, GraspError> {
    data.check_trainable(1)?;
    let normaliser = Standardiser::fit(&data.x, &data.layout.standardised_columns())?;
    let x = normaliser.transform(&data.x)?;
    let kernel = kernel_for(&data.layout, point, params)?;
    let klr = Klr::new(KlrParams {
        c: point.c,
        ..params.newton
    })?
    .fit(&kernel, &x, &data.y)?;
    Ok(StabilityModel {
        layout: data.layout.clone(),
        variant: data.variant,
        normaliser,
        point: *point,
        klr,
        training_fingerprint: data.fingerprint(),
        trained_on: data.name.clone(),
        tactus_version: env!("CARGO_PKG_VERSION").to_string(),
    })
}

impl StabilityModel {
    /// The feature layout the model reads.
    pub fn layout(&self) -> &FeatureLayout {
        &self.layout
    }

    /// The grid point it was trained at.
    pub fn point(&self) -> &GridPoint {
        &self.point
    }

    /// Paper variant, if trained on grasp records.
    pub fn variant(&self) -> Option<Variant> {
        self.variant
    }

    /// Fingerprint of the training data ([`Dataset::fingerprint`]).
    pub fn training_fingerprint(&self) -> &str {
        &self.training_fingerprint
    }

    /// What it was trained on ([`Dataset::name`]: an object, `"all objects"`, a file).
    pub fn trained_on(&self) -> &str {
        &self.trained_on
    }

    /// Tactus version that trained it.
    pub fn tactus_version(&self) -> &str {
        &self.tactus_version
    }

    /// Training samples.
    pub fn n_train(&self) -> usize {
        self.klr.training_samples().n_rows()
    }

    /// Paper 001, Eq. 3: `P(stable)` from raw (unstandardised) features in the model's layout.
    pub fn predict_features(&self, raw: &[f64]) -> Result<f64, GraspError> {
        let mut x = raw.to_vec();
        self.normaliser.apply(&mut x)?;
        Ok(self.klr.predict_proba(&x)?)
    }

    /// `P(stable)` of a grasp record. A record from another hand (other pads) is an error.
    pub fn predict(&self, record: &GraspRecord) -> Result<f64, GraspError> {
        let mut x = vec![0.0; self.layout.n_cols()];
        self.layout.extract(record, &mut x)?;
        self.predict_features(&x)
    }

    /// `P(stable)` for each row of a data set laid out as the model expects.
    pub fn predict_dataset(&self, data: &Dataset) -> Result<Vec<f64>, GraspError> {
        self.layout.check_compatible(&data.layout)?;
        data.x.rows().map(|r| self.predict_features(r)).collect()
    }
}

fn pct(v: f64) -> String {
    format!("{:5.1}%", 100.0 * v)
}

impl fmt::Display for StabilityCv {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (point, score) = self.best();
        let what = self
            .variant
            .map_or("KLR".to_string(), |v| v.label().to_string());
        writeln!(
            f,
            "{} -- {}: {} grasps ({} stable), {}-fold {} CV, seed {}",
            self.name,
            what,
            self.n,
            self.n_stable,
            self.folds,
            if self.grouped {
                "grouped (whole groups held out)"
            } else {
                "stratified"
            },
            self.seed
        )?;
        writeln!(
            f,
            "  best {point}: accuracy {} (folds {} +/- {}), balanced {}, Brier {:.3}, \
             log loss {:.3}, ECE {:.3}",
            pct(score.pooled.accuracy),
            pct(score.fold_accuracy_mean),
            pct(score.fold_accuracy_std),
            pct(score.pooled.balanced_accuracy),
            score.pooled.brier,
            score.pooled.log_loss,
            self.expected_calibration_error
        )?;
        let mut order: Vec<usize> = (0..self.search.points.len()).collect();
        order.sort_by(|&a, &b| {
            self.search.scores[b]
                .pooled
                .accuracy
                .total_cmp(&self.search.scores[a].pooled.accuracy)
                .then(a.cmp(&b))
        });
        writeln!(
            f,
            "  {:>9} {:>9} {:>9} {:>9} {:>7} {:>8}",
            "sigma_t", "sigma_a", "c", "accuracy", "Brier", "log loss"
        )?;
        let show = |v: Option<f64>, deg: bool| match v {
            Some(x) if deg => format!("{:.1}deg", x.to_degrees()),
            Some(x) => format!("{x}"),
            None => "-".into(),
        };
        for &i in order.iter().take(10) {
            let (p, s) = (&self.search.points[i], &self.search.scores[i]);
            writeln!(
                f,
                "  {:>9} {:>9} {:>9} {:>9} {:>7.3} {:>8.3}",
                show(p.sigma_t, false),
                show(p.sigma_a, true),
                p.c,
                pct(s.pooled.accuracy),
                s.pooled.brier,
                s.pooled.log_loss
            )?;
        }
        if order.len() > 10 {
            writeln!(f, "  ... {} more grid points", order.len() - 10)?;
        }
        Ok(())
    }
}

impl fmt::Display for BaselineReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "  {:<34} {:>9} {:>9} {:>7}",
            "baseline", "accuracy", "balanced", "Brier"
        )?;
        let mut row = |name: String, s: &CvScore| {
            writeln!(
                f,
                "  {:<34} {:>9} {:>9} {:>7.3}",
                name,
                pct(s.pooled.accuracy),
                pct(s.pooled.balanced_accuracy),
                s.pooled.brier
            )
        };
        row(Baseline::Majority.to_string(), &self.majority)?;
        let (l, s) = self.logistic.best();
        row(l.to_string(), s)?;
        let (k, s) = self.knn.best();
        row(k.to_string(), s)?;
        let (v, s) = self.svm.best();
        row(v.to_string(), s)
    }
}

impl fmt::Display for StabilityModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "stability model ({}), trained on {} ({} grasps, data {}), Tactus {}",
            self.variant
                .map_or("table".to_string(), |v| v.label().to_string()),
            self.trained_on,
            self.n_train(),
            self.training_fingerprint,
            self.tactus_version
        )?;
        writeln!(f, "  features: {}", self.layout.summary())?;
        write!(f, "  {}", self.point)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::tests::record;

    /// Stable iff the distal pressure is high and the pose offset small: both modalities
    /// matter, like the detergent bottle.
    fn records(n: u64) -> Vec<GraspRecord> {
        (0..n)
            .map(|i| {
                let pressure = 0.5 + (i % 7) as f64 * 0.4;
                let x = ((i * 13) % 11) as f64 * 0.006 - 0.03;
                let stable = pressure > 1.4 && x.abs() < 0.02;
                record(i, pressure, x, stable)
            })
            .collect()
    }

    fn small_params() -> StabilityParams {
        StabilityParams {
            sigma_t: vec![1.0, 3.0],
            c: vec![1.0, 0.01],
            folds: 5,
            ..StabilityParams::default()
        }
    }

    /// `n` of [`records`], their tactile-and-pose data set and [`small_params`].
    fn tactile_pose(n: u64) -> (Vec<GraspRecord>, StabilityParams, Dataset) {
        let recs = records(n);
        let p = small_params();
        let d = Dataset::for_variant(&recs, Variant::TactilePose, &p).unwrap();
        (recs, p, d)
    }

    #[test]
    fn solver_spikes_are_left_out_of_learning_and_counted() {
        let mut recs = records(20);
        let all = Dataset::for_variant(&recs, Variant::TactilePose, &small_params()).unwrap();
        assert_eq!((all.x.n_rows(), all.spikes_left_out), (20, 0));
        for i in [3, 11, 12] {
            recs[i].outcome.solver_spike = true;
        }
        let d = Dataset::for_variant(&recs, Variant::TactilePose, &small_params()).unwrap();
        assert_eq!((d.x.n_rows(), d.y.len(), d.spikes_left_out), (17, 17, 3));
        // The rows left are the other records', in order.
        let kept: Vec<bool> = (0..20)
            .filter(|i| ![3, 11, 12].contains(i))
            .map(|i| recs[i].outcome.is_stable())
            .collect();
        assert_eq!(d.y, kept);
        recs.iter_mut().for_each(|r| r.outcome.solver_spike = true);
        assert!(Dataset::for_variant(&recs, Variant::TactilePose, &small_params()).is_err());
    }

    #[test]
    fn grids_follow_the_variant() {
        let recs = records(10);
        let p = StabilityParams::default();
        for (v, n) in [
            (Variant::Tactile, 60),
            (Variant::Pose, 6),
            (Variant::TactilePose, 60),
        ] {
            let d = Dataset::for_variant(&recs, v, &p).unwrap();
            let g = grid(&d.layout, &p).unwrap();
            assert_eq!(g.len(), n, "{v}");
            let k = kernel_for(&d.layout, &g[0], &p).unwrap();
            assert_eq!(k.dim(), d.x.n_cols());
        }
        let empty = StabilityParams {
            c: vec![],
            ..StabilityParams::default()
        };
        let d = Dataset::for_variant(&recs, Variant::Pose, &empty).unwrap();
        assert!(matches!(
            grid(&d.layout, &empty),
            Err(GraspError::Config { .. })
        ));
    }

    #[test]
    fn cross_validation_learns_and_is_deterministic() {
        let (_, p, d) = tactile_pose(60);
        let cv = cross_validate(&d, &p).unwrap();
        let acc = cv.best().1.pooled.accuracy;
        let base = baselines(&d, &folds_for(&d, &p).unwrap(), &p).unwrap();
        let majority = base.majority.pooled.accuracy;
        assert!(acc > majority + 0.1, "KLR {acc} vs majority {majority}");
        assert_eq!(cv, cross_validate(&d, &p).unwrap());
        let text = cv.to_string();
        assert!(
            text.contains("Pose and tactile feedback") && text.contains("sigma_t"),
            "{text}"
        );
        assert!(base.to_string().contains("majority class"));
        let binned: usize = cv.reliability.iter().map(|b| b.count).sum();
        assert_eq!(binned, 60);
        // The paper's whole-object normalisation runs too.
        let leaky = StabilityParams {
            normalise_within_folds: false,
            ..small_params()
        };
        assert!(cross_validate(&d, &leaky).is_ok());
    }

    #[test]
    fn an_interrupted_grid_resumes_with_the_folds_it_had_not_done_to_the_same_bytes() {
        use tactus_learn::checkpoint::MemoryStore;
        let (_, p, d) = tactile_pose(60);
        let folds = folds_for(&d, &p).unwrap();
        let whole = serde_json::to_vec(&cross_validate_in(&d, &folds, &p).unwrap()).unwrap();
        let fits = std::sync::atomic::AtomicUsize::new(0);
        let count = || {
            fits.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        };
        for stop_after in [1, 2, 4] {
            let mut store = MemoryStore::new(1, stop_after);
            fits.store(0, std::sync::atomic::Ordering::SeqCst);
            let cv = loop {
                match cross_validate_checkpointed(&d, &folds, &p, &count, &mut store) {
                    Ok(cv) => break cv,
                    Err(GraspError::Learn(LearnError::Interrupted { .. })) => {}
                    Err(e) => panic!("{e}"),
                }
            };
            assert_eq!(
                serde_json::to_vec(&cv).unwrap(),
                whole,
                "stop after {stop_after}"
            );
            assert!(store.resumptions() >= 1, "{:?}", store.starts);
            assert!(
                matches!(&store.starts[1], Start::Resumed { at } if at.contains("of 5 folds done")),
                "{:?}",
                store.starts
            );
            // Folds in flight when a run stops are fitted again, but finished ones never are.
            let fitted = fits.load(std::sync::atomic::Ordering::SeqCst);
            assert!(fitted >= 5 && fitted < 5 * store.starts.len(), "{fitted}");
        }
        // A checkpoint of other settings or folds, or a broken one, is not used.
        let mut store = MemoryStore::new(1, 2);
        assert!(cross_validate_checkpointed(&d, &folds, &p, &|| (), &mut store).is_err());
        let saved = store.bytes.clone();
        let other = StabilityParams {
            c: vec![1.0, 0.1],
            ..small_params()
        };
        let want_other =
            serde_json::to_vec(&cross_validate_in(&d, &folds, &other).unwrap()).unwrap();
        // Started from `bytes`, the search starts over, says why, and gives `want`.
        let restarted = |bytes, params: &StabilityParams, want: &[u8], reason: &str| {
            let mut store = MemoryStore::new(1, 0);
            store.bytes = bytes;
            let cv = cross_validate_checkpointed(&d, &folds, params, &|| (), &mut store).unwrap();
            assert_eq!(serde_json::to_vec(&cv).unwrap(), want);
            assert!(
                matches!(&store.starts[0], Start::Restarted { why } if why.contains(reason)),
                "{:?}",
                store.starts
            );
        };
        restarted(saved.clone(), &other, &want_other, "other data");
        let broken = saved.map(|b| b[..b.len() - 3].to_vec());
        restarted(broken, &p, &whole, "unreadable");
    }

    #[test]
    fn rbf_svm_baseline_searches_its_grid_in_the_same_folds() {
        let (_, p, d) = tactile_pose(60);
        let folds = folds_for(&d, &p).unwrap();
        let base = baselines(&d, &folds, &p).unwrap();
        // 4 costs x 3 widths, scored on every grasp once.
        assert_eq!(base.svm.points.len(), 12);
        let (point, score) = base.svm.best();
        assert!(matches!(point, Baseline::Svm { .. }));
        assert_eq!(score.pooled.n, 60);
        // The stable band |x| < 0.02 is not linear in x: the RBF kernel finds it.
        let majority = base.majority.pooled.accuracy;
        assert!(
            score.pooled.accuracy > majority + 0.1,
            "SVM {} vs majority {majority}",
            score.pooled.accuracy
        );
        assert_eq!(base, baselines(&d, &folds, &p).unwrap());
        assert!(base.to_string().contains("RBF SVM (C = "), "{base}");
        let bad = StabilityParams {
            baselines: BaselineParams {
                svm_gamma_scale: vec![1.0, 0.0],
                ..BaselineParams::default()
            },
            ..small_params()
        };
        let e = bad.validate().unwrap_err().to_string();
        assert!(e.contains("baselines.svm_gamma_scale[1]"), "{e}");
    }

    #[test]
    fn trained_model_round_trips_and_refuses_other_layouts() {
        let (recs, p, d) = tactile_pose(40);
        let point = GridPoint {
            sigma_t: Some(2.0),
            sigma_a: Some(0.3),
            c: 0.1,
        };
        let m = train(&d, &point, &p).unwrap();
        let probe = &recs[3];
        let prob = m.predict(probe).unwrap();
        assert!((0.0..=1.0).contains(&prob));
        let json = serde_json::to_string(&m).unwrap();
        let back: StabilityModel = serde_json::from_str(&json).unwrap();
        assert_eq!(back.predict(probe).unwrap(), prob);
        // A record from a hand with other pads.
        let mut other = probe.clone();
        other.tactile.arrays[0] = tactus_core::TactileArray::zeros(4, 4);
        assert!(matches!(
            m.predict(&other),
            Err(GraspError::FeatureLayout { .. })
        ));
        // A file whose normaliser does not fit the layout.
        let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
        v["normaliser"]["mean"].as_array_mut().unwrap().pop();
        assert!(serde_json::from_value::<StabilityModel>(v).is_err());
        // A pose-only data set cannot be scored by a tactile+pose model.
        let pose_only = Dataset::for_variant(&recs, Variant::Pose, &p).unwrap();
        assert!(m.predict_dataset(&pose_only).is_err());
        assert!(m.to_string().contains("trained on detergent"));
    }

    #[test]
    fn bad_data_sets_are_clear_errors() {
        let p = small_params();
        let mut recs = records(20);
        recs[3].object = "jug".into();
        assert!(matches!(
            Dataset::for_variant(&recs, Variant::Tactile, &p),
            Err(GraspError::Dataset(_))
        ));
        let all_stable: Vec<GraspRecord> = (0..20).map(|i| record(i, 2.0, 0.0, true)).collect();
        let d = Dataset::for_variant(&all_stable, Variant::Tactile, &p).unwrap();
        let e = cross_validate(&d, &p).unwrap_err().to_string();
        assert!(e.contains("stable"), "{e}");
    }

    #[test]
    fn generic_table_path() {
        let columns: Vec<String> = ["a", "b", "label", "noise"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let rows: Vec<Vec<f64>> = (0..50)
            .map(|i| {
                let a = (i as f64 * 0.7).sin();
                let b = (i as f64 * 1.3).cos();
                vec![a, b, f64::from(u8::from(a * b > 0.0)), (i % 3) as f64]
            })
            .collect();
        let feats = vec!["a".to_string(), "b".to_string()];
        let d = Dataset::from_table("mine.csv", &columns, &rows, "label", &feats).unwrap();
        let p = small_params();
        let cv = cross_validate(&d, &p).unwrap();
        assert!(cv.best().1.pooled.accuracy > 0.7, "{cv}");
        let m = train(&d, cv.best().0, &p).unwrap();
        assert!(m.predict_features(&[0.5, 0.5]).unwrap() > 0.5);
        assert!(m.predict(&record(0, 1.0, 0.0, true)).is_err());
        let e = Dataset::from_table("mine.csv", &columns, &rows, "nope", &feats).unwrap_err();
        assert!(e.to_string().contains("no column named \"nope\""));
        let mut bad = rows.clone();
        bad[4][2] = 0.5;
        let e = Dataset::from_table("mine.csv", &columns, &bad, "label", &feats).unwrap_err();
        assert!(e.to_string().contains("row 5"), "{e}");
    }

    fn table(n: usize) -> Dataset {
        let columns: Vec<String> = ["a", "b", "label"].iter().map(|s| s.to_string()).collect();
        let rows: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                let a = (i as f64 * 0.7).sin();
                let b = (i as f64 * 1.3).cos();
                vec![a, b, f64::from(u8::from(a * b > 0.1 * a))]
            })
            .collect();
        let feats = vec!["a".to_string(), "b".to_string()];
        Dataset::from_table("mine.csv", &columns, &rows, "label", &feats).unwrap()
    }

    #[test]
    fn nested_cv_with_one_grid_point_is_plain_cv_and_selects_inside_the_outer_training_part() {
        let d = table(60);
        // One point: nothing to select, so each outer fold trains that point on its training
        // part, exactly as plain CV does: the probabilities must agree.
        let one = StabilityParams {
            sigma_t: vec![1.5],
            c: vec![0.1],
            ..small_params()
        };
        let folds = folds_for(&d, &one).unwrap();
        let plain = cross_validate_in(&d, &folds, &one).unwrap();
        let nested = nested_cross_validate(&d, &folds, &one).unwrap();
        for (a, b) in nested.probabilities.iter().zip(&plain.best_probabilities) {
            assert!((a - b).abs() < 1e-8, "{a} vs {b}");
        }
        let plain_pooled = &plain.best().1.pooled;
        assert_eq!(nested.pooled.accuracy, plain_pooled.accuracy);
        assert!((nested.pooled.log_loss - plain_pooled.log_loss).abs() < 1e-8);
        // A real grid: every outer fold picks a point of the grid from its own inner search,
        // which is the plain search of the outer-training part.
        let p = small_params();
        let nested = nested_cross_validate(&d, &folds, &p).unwrap();
        assert_eq!((nested.outer_folds, nested.inner_folds.len()), (5, 5));
        assert!(nested.inner_folds.iter().all(|&k| k == p.folds));
        for (k, fold) in folds.iter().enumerate() {
            let part = d.subset(&fold.train).unwrap();
            let inner =
                stratified_k_fold(&binary_classes(&part.y), p.folds, p.seed, 1 + k as u64).unwrap();
            let cv = cross_validate_in(&part, &inner, &p).unwrap();
            assert_eq!(nested.chosen[k], *cv.best().0);
        }
        assert!(nested.pooled.accuracy > 0.6, "{nested}");
        assert_eq!(nested, nested_cross_validate(&d, &folds, &p).unwrap());
        let text = nested.to_string();
        assert!(
            text.contains("nested accuracy") && text.contains("optimistic"),
            "{text}"
        );
    }

    #[test]
    fn nested_selection_never_reads_the_outer_test_labels() {
        // Flipping every label of outer fold 0's test part must leave that fold's pick and its
        // test probabilities as they were: the selection and the fit saw only the training
        // part. The best-grid-point figure fails this (it picks on the test folds).
        let d = table(60);
        let p = small_params();
        let folds = folds_for(&d, &p).unwrap();
        let nested = nested_cross_validate(&d, &folds, &p).unwrap();
        let mut flipped = d.clone();
        for &i in &folds[0].test {
            flipped.y[i] = !flipped.y[i];
        }
        let again = nested_cross_validate(&flipped, &folds, &p).unwrap();
        assert_eq!(again.chosen[0], nested.chosen[0]);
        for &i in &folds[0].test {
            assert_eq!(again.probabilities[i], nested.probabilities[i]);
        }
        // The flip is seen where those grasps train: another fold's probabilities move.
        let moved = folds[1..]
            .iter()
            .flat_map(|f| &f.test)
            .any(|&i| again.probabilities[i] != nested.probabilities[i]);
        assert!(moved);
    }

    #[test]
    fn nested_cv_holds_groups_out_in_both_loops() {
        let names: Vec<String> = (0..60).map(|i| format!("object{}", i % 6)).collect();
        let d = table(60).with_groups(&names).unwrap();
        let p = small_params();
        let folds = folds_for(&d, &p).unwrap();
        let nested = nested_cross_validate(&d, &folds, &p).unwrap();
        assert!(nested.grouped);
        // Five outer folds over six groups leave four or five groups to train on: the inner
        // search has as many folds as groups there (at most `folds`).
        for (fold, &k) in folds.iter().zip(&nested.inner_folds) {
            let part = d.subset(&fold.train).unwrap();
            let groups = part.groups.as_ref().unwrap();
            let n_groups = groups.iter().max().unwrap() + 1;
            assert_eq!(k, n_groups.min(p.folds));
        }
        // Two groups cannot make an inner search once one is held out.
        let two: Vec<String> = (0..60).map(|i| format!("o{}", i % 2)).collect();
        let d2 = table(60).with_groups(&two).unwrap();
        let p2 = StabilityParams {
            folds: 2,
            ..small_params()
        };
        let f2 = folds_for(&d2, &p2).unwrap();
        let e = nested_cross_validate(&d2, &f2, &p2).unwrap_err();
        assert!(e.to_string().contains("needs at least 2"), "{e}");
    }

    #[test]
    fn learning_curve_runs_on_fractions() {
        let recs = records(60);
        let p = small_params();
        let d = Dataset::for_variant(&recs, Variant::Pose, &p).unwrap();
        let point = GridPoint {
            sigma_t: None,
            sigma_a: Some(0.35),
            c: 0.1,
        };
        let lc = LearningCurveParams {
            fractions: vec![0.5, 1.0],
            repeats: 2,
            folds: 5,
            seed: 3,
        };
        let curve = learning_curve(&d, &point, &lc, &p).unwrap();
        assert_eq!(curve.len(), 2);
        assert_eq!(curve[1].n, 60);
        assert!(curve.iter().all(|c| (0.0..=1.0).contains(&c.mean)));
    }

    #[test]
    fn selection_by_log_loss_keeps_the_sharpest_probabilities() {
        let recs = records(60);
        let by_acc = small_params();
        let by_ll = StabilityParams {
            selection: Selection::LogLoss,
            ..small_params()
        };
        let d = Dataset::for_variant(&recs, Variant::TactilePose, &by_acc).unwrap();
        let (a, l) = (
            cross_validate(&d, &by_acc).unwrap(),
            cross_validate(&d, &by_ll).unwrap(),
        );
        // Same grid, same scores; only the choice differs.
        assert_eq!(a.search.scores, l.search.scores);
        let lowest = l
            .search
            .scores
            .iter()
            .map(|s| s.pooled.log_loss)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(l.best().1.pooled.log_loss, lowest);
        assert!(a.best().1.pooled.accuracy >= l.best().1.pooled.accuracy);
        assert_eq!(Selection::Accuracy.pick(&[]), None);
        let p: StabilityParams = serde_json::from_str(r#"{"selection": "log_loss"}"#).unwrap();
        assert_eq!(p.selection, Selection::LogLoss);
    }

    #[test]
    fn params_are_serde_with_paper_defaults() {
        let p: StabilityParams = serde_json::from_str(r#"{"folds": 5}"#).unwrap();
        assert_eq!(p.folds, 5);
        assert_eq!(p.sigma_t.len(), 10);
        assert_eq!(p.pose.position_m, 0.02);
        assert!(serde_json::from_str::<StabilityParams>(r#"{"fold": 5}"#).is_err());
    }
}
