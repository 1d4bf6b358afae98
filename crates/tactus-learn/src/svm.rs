//! RBF support vector classification (C-SVC) through `libsvm-rs`, a Rust port of LIBSVM.
//!
//! LIBSVM is the reference SVM (scikit-learn's `SVC` wraps it), so a baseline built on a faithful
//! port can be checked against scikit-learn value for value. Two things are done here rather
//! than in the port:
//!
//! - the decision value's sign is fixed to "positive means `true`" (LIBSVM orients it by the
//!   first label it meets in the training rows);
//! - Platt's probabilities are fitted on out-of-fold decision values of folds drawn from a
//!   seeded stream ([`RbfSvmParams::seed`]). The port's own probability training draws its folds
//!   from one process-wide random state, so its probabilities would depend on what else the
//!   process had trained before and on thread scheduling.
use libsvm_rs::predict::predict_values;
use libsvm_rs::probability::{sigmoid_predict, sigmoid_train};
use libsvm_rs::train::svm_train;
use libsvm_rs::{
    KernelType, SvmModel, SvmNode, SvmParameter, SvmProblem, SvmType, check_parameter,
};

use crate::error::LearnError;
use crate::rows::RowMatrix;
use crate::validate::{binary_classes, stratified_k_fold};

/// Folds of the Platt calibration, LIBSVM's number.
const CALIBRATION_FOLDS: usize = 5;

/// Constants of an RBF C-SVC, `K(x, y) = exp(-gamma |x - y|^2)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RbfSvmParams {
    /// Cost of a margin violation.
    pub c: f64,
    /// Inverse squared length scale of the kernel.
    pub gamma: f64,
    /// Seed of the calibration folds of [`PlattSvm`].
    pub seed: u64,
    /// The solver's stopping gap on the KKT conditions; LIBSVM's and scikit-learn's default is
    /// 1e-3 ([`RbfSvmParams::DEFAULT_TOLERANCE`]).
    pub tolerance: f64,
}

impl RbfSvmParams {
    /// LIBSVM's own default stopping tolerance, also scikit-learn's `SVC(tol=1e-3)`.
    pub const DEFAULT_TOLERANCE: f64 = 1e-3;

    fn check(&self) -> Result<(), LearnError> {
        for (name, v) in [
            ("c", self.c),
            ("gamma", self.gamma),
            ("tolerance", self.tolerance),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(LearnError::InvalidParameter {
                    name: format!("svm.{name}"),
                    value: v.to_string(),
                    reason: "must be finite and positive".into(),
                });
            }
        }
        Ok(())
    }

    fn libsvm(&self) -> SvmParameter {
        SvmParameter {
            svm_type: SvmType::CSvc,
            kernel_type: KernelType::Rbf,
            gamma: self.gamma,
            c: self.c,
            eps: self.tolerance,
            shrinking: true,
            probability: false,
            ..SvmParameter::default()
        }
    }
}

fn nodes(row: &[f64]) -> Vec<SvmNode> {
    row.iter()
        .enumerate()
        .filter(|(_, v)| **v != 0.0)
        .map(|(j, &value)| SvmNode {
            // Feature columns beyond i32 are far beyond any table this is used on; saturate
            // rather than wrap so two columns can never share an index silently.
            index: i32::try_from(j + 1).unwrap_or(i32::MAX),
            value,
        })
        .collect()
}

/// A trained RBF C-SVC on two classes.
#[derive(Debug, Clone)]
pub struct RbfSvm {
    model: SvmModel,
    /// `1.0` when LIBSVM's first class is `true`, `-1.0` otherwise.
    sign: f64,
    n_cols: usize,
}

impl RbfSvm {
    /// Trains on the rows of `x` with `labels` (`true` and `false` both present).
    pub fn fit_binary(
        params: &RbfSvmParams,
        x: &RowMatrix,
        labels: &[bool],
    ) -> Result<Self, LearnError> {
        params.check()?;
        if labels.len() != x.n_rows() {
            return Err(LearnError::Dimension {
                what: "svm labels".into(),
                expected: format!("{} (one per row)", x.n_rows()),
                got: labels.len().to_string(),
            });
        }
        if labels.iter().all(|&l| l) || labels.iter().all(|&l| !l) {
            return Err(LearnError::InsufficientData(format!(
                "svm: {} training rows of a single class",
                labels.len()
            )));
        }
        libsvm_rs::set_quiet(true);
        let problem = SvmProblem {
            labels: labels.iter().map(|&l| if l { 1.0 } else { -1.0 }).collect(),
            instances: x.rows().map(nodes).collect(),
        };
        let param = params.libsvm();
        check_parameter(&problem, &param).map_err(|e| LearnError::InvalidParameter {
            name: "svm".into(),
            value: format!("c = {}, gamma = {}", params.c, params.gamma),
            reason: e.to_string(),
        })?;
        let model = svm_train(&problem, &param);
        let sign = match model.labels().first() {
            Some(&1) => 1.0,
            _ => -1.0,
        };
        Ok(Self {
            model,
            sign,
            n_cols: x.n_cols(),
        })
    }

    /// The decision value of each row of `x`: positive for `true` (scikit-learn's
    /// `decision_function` with classes `[false, true]`).
    pub fn decision_values(&self, x: &RowMatrix) -> Result<Vec<f64>, LearnError> {
        if x.n_cols() != self.n_cols {
            return Err(LearnError::Dimension {
                what: "svm rows".into(),
                expected: format!("{} columns", self.n_cols),
                got: x.n_cols().to_string(),
            });
        }
        let mut dec = [0.0];
        Ok(x.rows()
            .map(|r| {
                predict_values(&self.model, &nodes(r), &mut dec);
                self.sign * dec[0]
            })
            .collect())
    }

    /// The number of support vectors.
    pub fn n_support(&self) -> usize {
        self.model.support_vector_count()
    }
}

/// An [`RbfSvm`] with Platt's sigmoid `P(true | f) = 1 / (1 + exp(a f + b))` on its decision
/// value `f`, the sigmoid fitted on out-of-fold decision values of stratified folds of the
/// training rows (as LIBSVM's `-b 1`, with seeded folds).
#[derive(Debug, Clone)]
pub struct PlattSvm {
    svm: RbfSvm,
    a: f64,
    b: f64,
}

impl PlattSvm {
    /// Trains the SVM on all rows, and the sigmoid on up to five folds of them (fewer when a
    /// class has fewer than five rows). With a single row of a class no fold can hold it out and
    /// train on it too: the sigmoid is then fitted on the training rows' own decision values,
    /// over-confident but defined, so that a small cross-validation fold still gets a score.
    pub fn fit_binary(
        params: &RbfSvmParams,
        x: &RowMatrix,
        labels: &[bool],
    ) -> Result<Self, LearnError> {
        let svm = RbfSvm::fit_binary(params, x, labels)?;
        let minority = labels
            .iter()
            .filter(|&&l| l)
            .count()
            .min(labels.iter().filter(|&&l| !l).count());
        let folds = if minority < 2 {
            Vec::new()
        } else {
            stratified_k_fold(
                &binary_classes(labels),
                CALIBRATION_FOLDS.min(minority),
                params.seed,
                0,
            )?
        };
        let mut dec = if folds.is_empty() {
            svm.decision_values(x)?
        } else {
            vec![0.0; labels.len()]
        };
        for fold in &folds {
            let train = x.select_rows(&fold.train)?;
            let test = x.select_rows(&fold.test)?;
            let y: Vec<bool> = fold.train.iter().map(|&i| labels[i]).collect();
            let f = RbfSvm::fit_binary(params, &train, &y)?.decision_values(&test)?;
            for (&i, v) in fold.test.iter().zip(f) {
                dec[i] = v;
            }
        }
        let signs: Vec<f64> = labels.iter().map(|&l| if l { 1.0 } else { -1.0 }).collect();
        let (a, b) = sigmoid_train(&dec, &signs);
        Ok(Self { svm, a, b })
    }

    /// The SVM under the sigmoid.
    pub fn svm(&self) -> &RbfSvm {
        &self.svm
    }

    /// `P(true)` of each row of `x`.
    pub fn predict_positive(&self, x: &RowMatrix) -> Result<Vec<f64>, LearnError> {
        Ok(self
            .svm
            .decision_values(x)?
            .into_iter()
            .map(|f| sigmoid_predict(f, self.a, self.b))
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two rings: inside radius 1 is `true`, a ring at radius 2 is `false`; no line separates
    /// them, an RBF kernel does.
    fn rings(n: usize) -> (RowMatrix, Vec<bool>) {
        let mut d = Vec::new();
        let mut y = Vec::new();
        for i in 0..n {
            let t = i as f64 * 2.399;
            let r = if i % 2 == 0 {
                0.3 + 0.5 * ((i * 7) % 5) as f64 / 5.0
            } else {
                2.0
            };
            d.extend_from_slice(&[r * t.cos(), r * t.sin()]);
            y.push(i % 2 == 0);
        }
        (RowMatrix::new(n, 2, d).unwrap(), y)
    }

    fn params() -> RbfSvmParams {
        RbfSvmParams {
            c: 1.0,
            gamma: 1.0,
            seed: 3,
            tolerance: RbfSvmParams::DEFAULT_TOLERANCE,
        }
    }

    #[test]
    fn rbf_separates_rings_whichever_class_comes_first() {
        let (x, y) = rings(60);
        let f = RbfSvm::fit_binary(&params(), &x, &y)
            .unwrap()
            .decision_values(&x)
            .unwrap();
        assert!(f.iter().zip(&y).all(|(f, &y)| (*f > 0.0) == y), "{f:?}");
        // The same rows with the first one left out start with a `false` row: LIBSVM's
        // orientation flips, ours does not.
        let rest: Vec<usize> = (1..60).collect();
        let x1 = x.select_rows(&rest).unwrap();
        let y1: Vec<bool> = rest.iter().map(|&i| y[i]).collect();
        let f1 = RbfSvm::fit_binary(&params(), &x1, &y1)
            .unwrap()
            .decision_values(&x1)
            .unwrap();
        assert!(f1.iter().zip(&y1).all(|(f, &y)| (*f > 0.0) == y));
    }

    #[test]
    fn platt_probabilities_are_seeded_and_follow_the_decision() {
        let (x, y) = rings(60);
        let a = PlattSvm::fit_binary(&params(), &x, &y).unwrap();
        let p = a.predict_positive(&x).unwrap();
        let again = PlattSvm::fit_binary(&params(), &x, &y).unwrap();
        assert_eq!(p, again.predict_positive(&x).unwrap());
        assert!(p.iter().all(|p| (0.0..=1.0).contains(p)));
        let acc = p.iter().zip(&y).filter(|(p, y)| (**p > 0.5) == **y).count();
        assert!(acc >= 57, "{acc}");
        // Monotone in the decision value (a < 0).
        let f = a.svm().decision_values(&x).unwrap();
        let (lo, hi) = (0..60).fold((0, 0), |(lo, hi), i| {
            (
                if f[i] < f[lo] { i } else { lo },
                if f[i] > f[hi] { i } else { hi },
            )
        });
        assert!(p[hi] > p[lo]);
        // One `true` row: no calibration fold can hold it out, the in-sample sigmoid is used.
        let mut one = vec![false; 60];
        one[0] = true;
        let p1 = PlattSvm::fit_binary(&params(), &x, &one)
            .unwrap()
            .predict_positive(&x)
            .unwrap();
        assert!(
            p1[0] > p1[1..].iter().copied().fold(0.0, f64::max),
            "{p1:?}"
        );
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let (x, y) = rings(20);
        let bad_c = RbfSvmParams { c: 0.0, ..params() };
        assert!(matches!(
            RbfSvm::fit_binary(&bad_c, &x, &y),
            Err(LearnError::InvalidParameter { .. })
        ));
        assert!(matches!(
            RbfSvm::fit_binary(&params(), &x, &[true; 20]),
            Err(LearnError::InsufficientData(_))
        ));
        assert!(matches!(
            RbfSvm::fit_binary(&params(), &x, &y[..5]),
            Err(LearnError::Dimension { .. })
        ));
        let m = RbfSvm::fit_binary(&params(), &x, &y).unwrap();
        let narrow = RowMatrix::new(1, 1, vec![0.0]).unwrap();
        assert!(matches!(
            m.decision_values(&narrow),
            Err(LearnError::Dimension { .. })
        ));
    }
}
