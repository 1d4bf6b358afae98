//! Per-column standardisation, fitted on training data only and stored with a model.
use serde::{Deserialize, Serialize};
use tactus_learn::rows::RowMatrix;

use crate::error::GraspError;

/// `x' = (x - mean) / std` on selected columns (paper 001: "tactile moments were normalized to
/// zero mean and unit variance", per object); other columns pass through unchanged.
///
/// The standard deviation is the population one (divisor `n`), as scikit-learn's
/// `StandardScaler`. A selected column that is constant in the training data cannot be scaled:
/// it is centred only, i.e. mapped to exactly 0 for every input (it carries no information
/// the training data could have used; exactly 0 rather than a rounding residue of the mean, so
/// no downstream model mistakes it for an intercept column), and listed in
/// [`Standardiser::constant_columns`] so a report can say so.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "StandardiserRepr")]
pub struct Standardiser {
    mean: Vec<f64>,
    scale: Vec<f64>,
    constant: Vec<usize>,
}

#[derive(Deserialize)]
struct StandardiserRepr {
    mean: Vec<f64>,
    scale: Vec<f64>,
    constant: Vec<usize>,
}

/// A normaliser read from a model file: a zero, negative or non-finite scale would turn every
/// prediction into NaN or infinity far from the file, so it is refused where it is read.
impl TryFrom<StandardiserRepr> for Standardiser {
    type Error = GraspError;
    fn try_from(r: StandardiserRepr) -> Result<Self, GraspError> {
        let p = r.mean.len();
        let bad = |what: &str, value: String, reason: &str| GraspError::Config {
            name: format!("normaliser {what}"),
            value,
            reason: reason.into(),
        };
        if r.scale.len() != p {
            return Err(bad(
                "scale",
                format!("{} values", r.scale.len()),
                "needs one value a mean",
            ));
        }
        if let Some((j, m)) = r.mean.iter().enumerate().find(|(_, m)| !m.is_finite()) {
            return Err(bad(&format!("mean[{j}]"), m.to_string(), "must be finite"));
        }
        if let Some((j, s)) = r
            .scale
            .iter()
            .enumerate()
            .find(|(_, s)| !(s.is_finite() && **s > 0.0))
        {
            return Err(bad(
                &format!("scale[{j}]"),
                s.to_string(),
                "must be finite and positive",
            ));
        }
        if let Some(j) = r.constant.iter().find(|&&j| j >= p) {
            return Err(bad(
                "constant",
                j.to_string(),
                "is not a column of the normaliser",
            ));
        }
        Ok(Self {
            mean: r.mean,
            scale: r.scale,
            constant: r.constant,
        })
    }
}

impl Standardiser {
    /// Fits on `rows`; `selected[j]` says whether column `j` is standardised.
    pub fn fit(rows: &RowMatrix, selected: &[bool]) -> Result<Self, GraspError> {
        let p = rows.n_cols();
        if selected.len() != p {
            return Err(GraspError::FeatureLayout {
                what: "standardiser column selection".into(),
                expected: format!("{p} columns"),
                got: format!("{} columns", selected.len()),
            });
        }
        let n = rows.n_rows();
        if n == 0 {
            return Err(GraspError::Dataset(
                "cannot fit a normaliser on no samples".into(),
            ));
        }
        let mut mean = vec![0.0; p];
        let mut scale = vec![1.0; p];
        let mut constant = Vec::new();
        for j in (0..p).filter(|&j| selected[j]) {
            let m = rows.rows().map(|r| r[j]).sum::<f64>() / n as f64;
            let var = rows.rows().map(|r| (r[j] - m) * (r[j] - m)).sum::<f64>() / n as f64;
            mean[j] = m;
            // Relative test: a column that varies only by rounding is constant.
            if var == 0.0 || var.sqrt() <= 1e-12 * m.abs() {
                constant.push(j);
            } else {
                scale[j] = var.sqrt();
            }
        }
        Ok(Self {
            mean,
            scale,
            constant,
        })
    }

    /// Columns it expects.
    pub fn n_cols(&self) -> usize {
        self.mean.len()
    }

    /// Selected columns that were constant in the training data (mapped to 0).
    pub fn constant_columns(&self) -> &[usize] {
        &self.constant
    }

    /// Standardises one row in place.
    pub fn apply(&self, row: &mut [f64]) -> Result<(), GraspError> {
        if row.len() != self.mean.len() {
            return Err(GraspError::FeatureLayout {
                what: "row to standardise".into(),
                expected: format!("{} columns", self.mean.len()),
                got: format!("{} columns", row.len()),
            });
        }
        for ((v, m), s) in row.iter_mut().zip(&self.mean).zip(&self.scale) {
            *v = (*v - m) / s;
        }
        for &j in &self.constant {
            row[j] = 0.0;
        }
        Ok(())
    }

    /// Standardised copy of `rows`.
    pub fn transform(&self, rows: &RowMatrix) -> Result<RowMatrix, GraspError> {
        if rows.n_cols() != self.mean.len() {
            return Err(GraspError::FeatureLayout {
                what: "rows to standardise".into(),
                expected: format!("{} columns", self.mean.len()),
                got: format!("{} columns", rows.n_cols()),
            });
        }
        let mut data = rows.as_slice().to_vec();
        for row in data.chunks_exact_mut(self.mean.len().max(1)) {
            self.apply(row)?;
        }
        Ok(RowMatrix::new(rows.n_rows(), rows.n_cols(), data)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standardises_selected_columns_and_zeroes_constant_ones() {
        let rows =
            RowMatrix::from_rows(&[[1.0, 0.1, 7.0], [3.0, 0.1, 8.0], [5.0, 0.1, 9.0]]).unwrap();
        let s = Standardiser::fit(&rows, &[true, true, false]).unwrap();
        assert_eq!(s.constant_columns(), &[1]);
        let t = s.transform(&rows).unwrap();
        let sd = (8.0f64 / 3.0).sqrt();
        assert!((t.row(0)[0] + 2.0 / sd).abs() < 1e-15);
        // Exactly 0, although 0.1 * 3 / 3 is not 0.1 in floating point.
        assert!(t.rows().all(|r| r[1] == 0.0));
        assert_eq!(t.row(1)[2], 8.0);
        let col0: f64 = t.rows().map(|r| r[0]).sum();
        assert!(col0.abs() < 1e-12);
        assert!(s.apply(&mut [0.0; 2]).is_err());
        assert!(Standardiser::fit(&rows, &[true]).is_err());
    }
}
