//! Linear logistic regression, binary and multinomial, by Newton's method (IRLS), with the
//! inference statsmodels reports: standard errors, Wald z and p-values, log-likelihoods, the
//! likelihood-ratio test against the constant-only model, AIC/BIC, and forward or backward
//! column selection by AIC or LR test.
//!
//! One implementation serves both: the multinomial model with class 0 as the reference,
//! `p(k | x) = exp(x . b_k) / (1 + sum_{j >= 1} exp(x . b_j))` with `b_0 = 0`, is the binary
//! logit when there are two classes. Paper 000 uses the multinomial model over joint
//! distances; paper 001's issue uses the binary one as a baseline.
//!
//! Parameters are a `p x (K-1)` matrix (one column per non-reference class, as statsmodels'
//! MNLogit). The covariance matrix is over the parameters flattened class by class: index
//! `(k - 1) * p + j` is column `j` of class `k`.
use std::fmt;

use nalgebra::{Cholesky, DMatrix, DVector};
use serde::{Deserialize, Serialize};
use statrs::distribution::{ChiSquared, ContinuousCDF, Normal};

use crate::error::LearnError;
use crate::rows::{RowMatrix, check_finite_slice, check_labels};

/// Settings of the Newton fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LogisticParams {
    /// Newton iterations before giving up (statsmodels: 35).
    pub max_iterations: usize,
    /// Stop when the largest parameter change is below `tolerance * (1 + largest |parameter|)`.
    pub tolerance: f64,
    /// Ridge penalty `(lambda / 2) |b|^2` on every non-constant column's parameters. 0 (the
    /// default) is the unpenalised model whose Wald inference statsmodels reports; a positive
    /// value keeps the fit finite on separable data (a baseline on many features), and the
    /// reported covariance is then the inverse penalised information.
    pub l2_penalty: f64,
}

impl Default for LogisticParams {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            tolerance: 1e-12,
            l2_penalty: 0.0,
        }
    }
}

/// A validated logistic regression configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogisticRegression {
    params: LogisticParams,
}

/// The fitted multinomial model and its inference.
#[derive(Debug, Clone, PartialEq)]
pub struct MultinomialFit {
    /// Number of classes `K`.
    pub n_classes: usize,
    /// `p x (K-1)`: column `k - 1` holds class `k`'s coefficients.
    pub params: DMatrix<f64>,
    /// Standard errors, shaped as `params`.
    pub bse: DMatrix<f64>,
    /// Wald statistics `params / bse`.
    pub z: DMatrix<f64>,
    /// Two-sided Wald p-values from the standard normal.
    pub pvalues: DMatrix<f64>,
    /// Inverse information, `p(K-1)` square, class-major (see the module doc).
    pub cov_params: DMatrix<f64>,
    /// Log-likelihood at the fit.
    pub llf: f64,
    /// Log-likelihood of the constant-only model.
    pub llnull: f64,
    /// `2 (llf - llnull)`.
    pub llr: f64,
    /// Chi-squared survival function of `llr` on `df_model` degrees of freedom.
    pub llr_pvalue: f64,
    /// `(p - k_constant) (K - 1)`, as statsmodels.
    pub df_model: usize,
    /// `n - p (K - 1)`.
    pub df_resid: f64,
    /// Whether a constant column was found (all values equal and non-zero).
    pub has_constant: bool,
    /// `-2 llf + 2 p (K-1)`.
    pub aic: f64,
    /// `-2 llf + ln(n) p (K-1)`.
    pub bic: f64,
    /// Newton iterations used.
    pub iterations: usize,
    /// Number of samples.
    pub n_obs: usize,
}

/// The fitted binary model: [`MultinomialFit`] with two classes, as vectors.
#[derive(Debug, Clone, PartialEq)]
pub struct BinaryFit {
    pub params: Vec<f64>,
    pub bse: Vec<f64>,
    pub z: Vec<f64>,
    pub pvalues: Vec<f64>,
    pub cov_params: DMatrix<f64>,
    pub llf: f64,
    pub llnull: f64,
    pub llr: f64,
    pub llr_pvalue: f64,
    pub df_model: usize,
    pub df_resid: f64,
    pub has_constant: bool,
    pub aic: f64,
    pub bic: f64,
    pub iterations: usize,
    pub n_obs: usize,
}

impl LogisticRegression {
    /// Checks `params`.
    pub fn new(params: LogisticParams) -> Result<Self, LearnError> {
        let bad = |name: &str, value: String, reason: &str| {
            Err(LearnError::InvalidParameter {
                name: name.into(),
                value,
                reason: reason.into(),
            })
        };
        if params.max_iterations == 0 {
            return bad("logistic max_iterations", "0".into(), "must be at least 1");
        }
        if !(params.tolerance.is_finite() && params.tolerance > 0.0) {
            return bad(
                "logistic tolerance",
                params.tolerance.to_string(),
                "must be finite and positive",
            );
        }
        if !(params.l2_penalty.is_finite() && params.l2_penalty >= 0.0) {
            return bad(
                "logistic l2_penalty",
                params.l2_penalty.to_string(),
                "must be finite and non-negative",
            );
        }
        Ok(Self { params })
    }

    /// The checked parameters.
    pub fn params(&self) -> &LogisticParams {
        &self.params
    }

    /// Fits the binary model (`true` = class 1). `x` includes a constant column if one is
    /// wanted (as statsmodels: nothing is added).
    pub fn fit_binary(&self, x: &RowMatrix, y: &[bool]) -> Result<BinaryFit, LearnError> {
        let classes: Vec<usize> = y.iter().map(|&b| usize::from(b)).collect();
        let m = self.fit_multinomial(x, &classes, 2)?;
        let col = |a: &DMatrix<f64>| a.column(0).iter().copied().collect::<Vec<f64>>();
        Ok(BinaryFit {
            params: col(&m.params),
            bse: col(&m.bse),
            z: col(&m.z),
            pvalues: col(&m.pvalues),
            cov_params: m.cov_params,
            llf: m.llf,
            llnull: m.llnull,
            llr: m.llr,
            llr_pvalue: m.llr_pvalue,
            df_model: m.df_model,
            df_resid: m.df_resid,
            has_constant: m.has_constant,
            aic: m.aic,
            bic: m.bic,
            iterations: m.iterations,
            n_obs: m.n_obs,
        })
    }

    /// Fits the multinomial model with class 0 as the reference; `y[i] < n_classes`.
    pub fn fit_multinomial(
        &self,
        x: &RowMatrix,
        y: &[usize],
        n_classes: usize,
    ) -> Result<MultinomialFit, LearnError> {
        check_labels("logistic labels", y, x.n_rows())?;
        if n_classes < 2 {
            return Err(LearnError::InvalidParameter {
                name: "n_classes".into(),
                value: n_classes.to_string(),
                reason: "logistic regression needs at least two classes".into(),
            });
        }
        if let Some(&bad) = y.iter().find(|&&k| k >= n_classes) {
            return Err(LearnError::Dimension {
                what: "logistic label".into(),
                expected: format!("a class < {n_classes}"),
                got: bad.to_string(),
            });
        }
        let (n, p) = (x.n_rows(), x.n_cols());
        if n == 0 || p == 0 {
            return Err(LearnError::InsufficientData(format!(
                "logistic regression on {n} samples of {p} columns"
            )));
        }
        let mut counts = vec![0usize; n_classes];
        for &k in y {
            counts[k] += 1;
        }
        if let Some(k) = counts.iter().position(|&c| c == 0) {
            return Err(LearnError::InsufficientData(format!(
                "class {k} has no samples (of {n_classes} classes)"
            )));
        }
        let xm = x.to_dmatrix();
        let constant: Vec<bool> = (0..p)
            .map(|j| {
                let c = xm.column(j);
                c[0] != 0.0 && c.iter().all(|&v| v == c[0])
            })
            .collect();
        let has_constant = constant.iter().any(|&c| c);
        let m = n_classes - 1;
        let np = p * m;
        let mut nw = Newton::new(p, n_classes);
        let mut beta = DVector::zeros(np);
        let mut step = DVector::zeros(np);
        let mut trial = DVector::zeros(np);
        let mut llf = nw.loglik(&xm, y, &beta);
        let penalty = |b: &DVector<f64>| self.penalty(b, &constant, p);
        let mut iterations = 0;
        let mut converged = false;
        while iterations < self.params.max_iterations {
            iterations += 1;
            nw.gradient_and_information(&xm, y, &beta);
            self.add_penalty(&mut nw, &beta, &constant, p);
            nw.solve_step(&mut step)?;
            // Damped step: halve until the penalised log-likelihood does not decrease.
            let current = llf - penalty(&beta);
            let mut t = 1.0;
            let mut accepted = false;
            for _ in 0..40 {
                trial.copy_from(&beta);
                trial.axpy(t, &step, 1.0);
                let l = nw.loglik(&xm, y, &trial);
                if l.is_finite() && l - penalty(&trial) >= current - 1e-12 * current.abs() {
                    llf = l;
                    accepted = true;
                    break;
                }
                t *= 0.5;
            }
            if !accepted {
                break;
            }
            let change = t * step.amax();
            beta.copy_from(&trial);
            if change <= self.params.tolerance * (1.0 + beta.amax()) {
                converged = true;
                break;
            }
        }
        if !converged {
            return Err(LearnError::NoConvergence {
                method: "logistic regression Newton".into(),
                iterations,
                reason: "the parameters kept changing; perfectly separated classes drive them \
                         to infinity (use l2_penalty, or drop the separating columns)"
                    .into(),
            });
        }
        // Inference at the optimum.
        nw.gradient_and_information(&xm, y, &beta);
        self.add_penalty(&mut nw, &beta, &constant, p);
        let cov = nw.inverse_information()?;
        let params = DMatrix::from_column_slice(p, m, beta.as_slice());
        let bse = DMatrix::from_fn(p, m, |j, k| cov[(k * p + j, k * p + j)].sqrt());
        let z = params.component_div(&bse);
        let normal = Normal::standard();
        let pvalues = z.map(|v| 2.0 * normal.sf(v.abs()));
        let llnull: f64 = counts
            .iter()
            .map(|&c| c as f64 * (c as f64 / n as f64).ln())
            .sum();
        let llr = 2.0 * (llf - llnull);
        let k_const = usize::from(has_constant);
        let df_model = (p - k_const.min(p)) * m;
        let llr_pvalue = chi2_sf(llr, df_model)?;
        let k = np as f64;
        Ok(MultinomialFit {
            n_classes,
            params,
            bse,
            z,
            pvalues,
            cov_params: cov,
            llf,
            llnull,
            llr,
            llr_pvalue,
            df_model,
            df_resid: n as f64 - k,
            has_constant,
            aic: -2.0 * llf + 2.0 * k,
            bic: -2.0 * llf + (n as f64).ln() * k,
            iterations,
            n_obs: n,
        })
    }

    fn penalty(&self, beta: &DVector<f64>, constant: &[bool], p: usize) -> f64 {
        let lambda = self.params.l2_penalty;
        if lambda == 0.0 {
            return 0.0;
        }
        let ss: f64 = beta
            .iter()
            .enumerate()
            .filter(|(i, _)| !constant[i % p])
            .map(|(_, b)| b * b)
            .sum();
        0.5 * lambda * ss
    }

    fn add_penalty(&self, nw: &mut Newton, beta: &DVector<f64>, constant: &[bool], p: usize) {
        let lambda = self.params.l2_penalty;
        if lambda == 0.0 {
            return;
        }
        for i in 0..beta.len() {
            if !constant[i % p] {
                nw.grad[i] -= lambda * beta[i];
                nw.info[(i, i)] += lambda;
            }
        }
    }
}

/// `P(X > x)` for `X ~ chi^2(df)`; `df = 0` gives 1 for `x <= 0` and 0 otherwise (a point
/// mass at 0, which is what an LR test without free parameters means).
fn chi2_sf(x: f64, df: usize) -> Result<f64, LearnError> {
    if df == 0 {
        return Ok(if x > 0.0 { 0.0 } else { 1.0 });
    }
    let chi = ChiSquared::new(df as f64).map_err(|e| LearnError::Numerical {
        what: "chi-squared distribution".into(),
        reason: e.to_string(),
    })?;
    Ok(chi.sf(x.max(0.0)))
}

/// Newton buffers for one fit, allocated once.
struct Newton {
    n_classes: usize,
    p: usize,
    eta: Vec<f64>,
    prob: Vec<f64>,
    grad: DVector<f64>,
    info: DMatrix<f64>,
}

impl Newton {
    fn new(p: usize, n_classes: usize) -> Self {
        let np = p * (n_classes - 1);
        Self {
            n_classes,
            p,
            eta: vec![0.0; n_classes],
            prob: vec![0.0; n_classes],
            grad: DVector::zeros(np),
            info: DMatrix::zeros(np, np),
        }
    }

    /// Class probabilities of sample `i` into `self.prob`; returns `log p(y_i)` terms' pieces
    /// via the log-sum-exp of the linear predictors (reference class 0 has predictor 0).
    fn probabilities(&mut self, x: &DMatrix<f64>, i: usize, beta: &DVector<f64>) -> f64 {
        let p = self.p;
        self.eta[0] = 0.0;
        for k in 1..self.n_classes {
            let b = &beta.as_slice()[(k - 1) * p..k * p];
            self.eta[k] = (0..p).map(|j| x[(i, j)] * b[j]).sum();
        }
        let mx = self.eta.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut total = 0.0;
        for k in 0..self.n_classes {
            self.prob[k] = (self.eta[k] - mx).exp();
            total += self.prob[k];
        }
        for v in &mut self.prob {
            *v /= total;
        }
        mx + total.ln()
    }

    fn loglik(&mut self, x: &DMatrix<f64>, y: &[usize], beta: &DVector<f64>) -> f64 {
        let mut ll = 0.0;
        for (i, &yi) in y.iter().enumerate() {
            let lse = self.probabilities(x, i, beta);
            ll += self.eta[yi] - lse;
        }
        ll
    }

    /// Gradient of the log-likelihood and the information matrix (minus the Hessian).
    fn gradient_and_information(&mut self, x: &DMatrix<f64>, y: &[usize], beta: &DVector<f64>) {
        let (p, m) = (self.p, self.n_classes - 1);
        self.grad.fill(0.0);
        self.info.fill(0.0);
        for (i, &yi) in y.iter().enumerate() {
            self.probabilities(x, i, beta);
            for k in 1..=m {
                let r = f64::from(u8::from(yi == k)) - self.prob[k];
                for j in 0..p {
                    self.grad[(k - 1) * p + j] += r * x[(i, j)];
                }
                for l in k..=m {
                    let w = self.prob[k] * (f64::from(u8::from(k == l)) - self.prob[l]);
                    for a in 0..p {
                        let xa = w * x[(i, a)];
                        for b in 0..p {
                            self.info[((k - 1) * p + a, (l - 1) * p + b)] += xa * x[(i, b)];
                        }
                    }
                }
            }
        }
        // Blocks (k, l) with l < k by symmetry.
        let np = p * m;
        for c in 0..np {
            for r in (c + 1)..np {
                if (r / p) > (c / p) {
                    self.info[(r, c)] = self.info[(c, r)];
                }
            }
        }
    }

    fn factor(&mut self) -> Result<Cholesky<f64, nalgebra::Dyn>, LearnError> {
        let info = std::mem::replace(&mut self.info, DMatrix::zeros(0, 0));
        Cholesky::new(info).ok_or_else(|| LearnError::NotPositiveDefinite {
            what: "logistic regression information matrix (collinear columns, a column that \
                   is constant within a class, or separated classes)"
                .into(),
            max_jitter: 0.0,
        })
    }

    /// The Newton step `info^{-1} grad` into `step`. The information matrix's storage is kept
    /// (holding the factor, which the next iteration overwrites).
    fn solve_step(&mut self, step: &mut DVector<f64>) -> Result<(), LearnError> {
        let chol = self.factor()?;
        step.copy_from(&self.grad);
        chol.solve_mut(step);
        self.info = chol.unpack_dirty();
        Ok(())
    }

    fn inverse_information(&mut self) -> Result<DMatrix<f64>, LearnError> {
        let chol = self.factor()?;
        let inv = chol.inverse();
        Ok((&inv + inv.transpose()) * 0.5)
    }
}

impl MultinomialFit {
    /// Class probabilities for one sample (its `p` columns), class 0 first.
    pub fn predict_proba(&self, x: &[f64]) -> Result<Vec<f64>, LearnError> {
        check_input(x, self.params.nrows())?;
        let mut eta = Vec::with_capacity(self.n_classes);
        eta.push(0.0);
        for k in 0..self.n_classes - 1 {
            eta.push(
                x.iter()
                    .zip(self.params.column(k).iter())
                    .map(|(a, b)| a * b)
                    .sum(),
            );
        }
        Ok(softmax(&eta))
    }
}

impl BinaryFit {
    /// `p(class 1 | x)`.
    pub fn predict_proba(&self, x: &[f64]) -> Result<f64, LearnError> {
        check_input(x, self.params.len())?;
        let eta: f64 = x.iter().zip(&self.params).map(|(a, b)| a * b).sum();
        Ok(crate::klr::sigmoid(eta))
    }
}

/// A sample to predict on: one finite value for each of the model's `p` columns.
fn check_input(x: &[f64], p: usize) -> Result<(), LearnError> {
    if x.len() != p {
        return Err(LearnError::Dimension {
            what: "logistic regression input".into(),
            expected: format!("{p} columns"),
            got: format!("{} columns", x.len()),
        });
    }
    check_finite_slice("logistic regression input", x)
}

fn softmax(eta: &[f64]) -> Vec<f64> {
    let mx = eta.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let e: Vec<f64> = eta.iter().map(|v| (v - mx).exp()).collect();
    let s: f64 = e.iter().sum();
    e.into_iter().map(|v| v / s).collect()
}

/// A coefficient table in the layout of statsmodels' summary, one block per non-reference
/// class. Column names default to `x0, x1, ...`.
pub struct Summary<'a> {
    fit: &'a MultinomialFit,
    names: Vec<String>,
}

impl MultinomialFit {
    /// A printable coefficient table with the given column names (missing names are numbered).
    pub fn summary(&self, names: &[&str]) -> Summary<'_> {
        let names = (0..self.params.nrows())
            .map(|j| names.get(j).map_or(format!("x{j}"), |s| (*s).to_string()))
            .collect();
        Summary { fit: self, names }
    }
}

impl fmt::Display for Summary<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let fit = self.fit;
        writeln!(
            f,
            "logistic regression: {} samples, {} classes, log-likelihood {:.4} (null {:.4}), \
             LR {:.3} on {} df, p = {:.3e}, AIC {:.3}",
            fit.n_obs,
            fit.n_classes,
            fit.llf,
            fit.llnull,
            fit.llr,
            fit.df_model,
            fit.llr_pvalue,
            fit.aic
        )?;
        let w = self.names.iter().map(String::len).max().unwrap_or(1).max(6);
        for k in 0..fit.n_classes - 1 {
            if fit.n_classes > 2 {
                writeln!(f, "class {} vs 0:", k + 1)?;
            }
            writeln!(
                f,
                "  {:<w$} {:>12} {:>10} {:>8} {:>10}",
                "", "coef", "std err", "z", "P>|z|"
            )?;
            for (j, name) in self.names.iter().enumerate() {
                writeln!(
                    f,
                    "  {:<w$} {:>12.5} {:>10.4} {:>8.3} {:>10.3e}",
                    name,
                    fit.params[(j, k)],
                    fit.bse[(j, k)],
                    fit.z[(j, k)],
                    fit.pvalues[(j, k)]
                )?;
            }
        }
        Ok(())
    }
}

/// How [`select_columns`] decides.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum SelectionCriterion {
    /// Take the move that lowers AIC most; stop when none does.
    Aic,
    /// Likelihood-ratio test of the nested models: forward adds the column with the smallest
    /// p-value if it is below `alpha`; backward removes the one with the largest if above.
    LikelihoodRatio { alpha: f64 },
}

/// Which way [`select_columns`] walks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SelectionDirection {
    /// From the forced columns, add one at a time.
    Forward,
    /// From all columns, remove one at a time (never a forced one).
    Backward,
}

/// Settings of a stepwise selection.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SelectionParams {
    pub criterion: SelectionCriterion,
    pub direction: SelectionDirection,
    /// Columns always in the model (typically the constant).
    pub forced: Vec<usize>,
}

/// One accepted move.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SelectionStep {
    /// The column added (forward) or removed (backward).
    pub column: usize,
    /// Log-likelihood and AIC of the model after the move.
    pub llf: f64,
    pub aic: f64,
    /// LR test of the move (larger model against smaller).
    pub lr_statistic: f64,
    pub lr_pvalue: f64,
}

/// Result of a stepwise selection.
#[derive(Debug, Clone, PartialEq)]
pub struct Selection {
    /// Chosen columns, ascending.
    pub columns: Vec<usize>,
    /// Moves in the order taken.
    pub steps: Vec<SelectionStep>,
    /// Candidate models that could not be fitted (column, reason); they were never chosen.
    pub skipped: Vec<(usize, String)>,
    /// The final model, on `columns`.
    pub fit: MultinomialFit,
}

/// Stepwise column selection for the multinomial (or, with two classes, binary) model.
pub fn select_columns(
    model: &LogisticRegression,
    x: &RowMatrix,
    y: &[usize],
    n_classes: usize,
    params: &SelectionParams,
) -> Result<Selection, LearnError> {
    let p = x.n_cols();
    if let Some(&bad) = params.forced.iter().find(|&&c| c >= p) {
        return Err(LearnError::Dimension {
            what: "forced column".into(),
            expected: format!("< {p}"),
            got: bad.to_string(),
        });
    }
    if let SelectionCriterion::LikelihoodRatio { alpha } = params.criterion
        && !(alpha > 0.0 && alpha < 1.0)
    {
        return Err(LearnError::InvalidParameter {
            name: "selection alpha".into(),
            value: alpha.to_string(),
            reason: "must be in (0, 1)".into(),
        });
    }
    let fit_on = |cols: &[usize]| -> Result<MultinomialFit, LearnError> {
        model.fit_multinomial(&x.select_columns(cols)?, y, n_classes)
    };
    let mut current: Vec<usize> = match params.direction {
        SelectionDirection::Forward => params.forced.clone(),
        SelectionDirection::Backward => (0..p).collect(),
    };
    current.sort_unstable();
    current.dedup();
    if current.is_empty() {
        return Err(LearnError::InvalidParameter {
            name: "selection start".into(),
            value: "no columns".into(),
            reason: "forward selection needs at least one forced column (e.g. the constant)".into(),
        });
    }
    let mut fit = fit_on(&current)?;
    let mut steps = Vec::new();
    let mut skipped = Vec::new();
    loop {
        let candidates: Vec<usize> = match params.direction {
            SelectionDirection::Forward => (0..p).filter(|c| !current.contains(c)).collect(),
            SelectionDirection::Backward => current
                .iter()
                .copied()
                .filter(|c| !params.forced.contains(c))
                .collect(),
        };
        if candidates.is_empty()
            || (params.direction == SelectionDirection::Backward && current.len() == 1)
        {
            break;
        }
        let mut best: Option<(f64, usize, Vec<usize>, MultinomialFit, f64, f64)> = None;
        for c in candidates {
            let mut cols = current.clone();
            match params.direction {
                SelectionDirection::Forward => cols.push(c),
                SelectionDirection::Backward => cols.retain(|&k| k != c),
            }
            cols.sort_unstable();
            let cand = match fit_on(&cols) {
                Ok(f) => f,
                Err(e) => {
                    skipped.push((c, e.to_string()));
                    continue;
                }
            };
            let (big, small) = match params.direction {
                SelectionDirection::Forward => (&cand, &fit),
                SelectionDirection::Backward => (&fit, &cand),
            };
            let stat = 2.0 * (big.llf - small.llf);
            let df = big.params.len() - small.params.len();
            let pv = chi2_sf(stat, df)?;
            // Lower score is better.
            let score = match (params.criterion, params.direction) {
                (SelectionCriterion::Aic, _) => cand.aic,
                (SelectionCriterion::LikelihoodRatio { .. }, SelectionDirection::Forward) => pv,
                (SelectionCriterion::LikelihoodRatio { .. }, SelectionDirection::Backward) => -pv,
            };
            if best.as_ref().is_none_or(|b| score < b.0) {
                best = Some((score, c, cols, cand, stat, pv));
            }
        }
        let Some((_, c, cols, cand, stat, pv)) = best else {
            break;
        };
        let accept = match (params.criterion, params.direction) {
            (SelectionCriterion::Aic, _) => cand.aic < fit.aic,
            (SelectionCriterion::LikelihoodRatio { alpha }, SelectionDirection::Forward) => {
                pv < alpha
            }
            (SelectionCriterion::LikelihoodRatio { alpha }, SelectionDirection::Backward) => {
                pv > alpha
            }
        };
        if !accept {
            break;
        }
        steps.push(SelectionStep {
            column: c,
            llf: cand.llf,
            aic: cand.aic,
            lr_statistic: stat,
            lr_pvalue: pv,
        });
        current = cols;
        fit = cand;
    }
    Ok(Selection {
        columns: current,
        steps,
        skipped,
        fit,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// y depends on columns 1 and 2, not 3.
    fn data(n: usize, seed: u64) -> (RowMatrix, Vec<bool>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut rows = Vec::new();
        let mut y = Vec::new();
        for _ in 0..n {
            let a: f64 = rng.random_range(-1.0..1.0);
            let b: f64 = rng.random_range(-1.0..1.0);
            let c: f64 = rng.random_range(-1.0..1.0);
            let eta = 0.3 + 2.0 * a - 1.5 * b;
            let u: f64 = rng.random();
            y.push(u < crate::klr::sigmoid(eta));
            rows.push(vec![1.0, a, b, c]);
        }
        (RowMatrix::from_rows(&rows).unwrap(), y)
    }

    #[test]
    fn score_vanishes_and_classes_relabel_consistently() {
        let (x, y) = data(300, 1);
        let lr = LogisticRegression::new(LogisticParams::default()).unwrap();
        let fit = lr.fit_binary(&x, &y).unwrap();
        // Score equations: X^T (y - p) = 0.
        for j in 0..4 {
            let s: f64 = x
                .rows()
                .zip(&y)
                .map(|(r, &yi)| r[j] * (f64::from(u8::from(yi)) - fit.predict_proba(r).unwrap()))
                .sum();
            assert!(s.abs() < 1e-9, "score {j} = {s}");
        }
        // Swapping the classes negates the coefficients and keeps the inference.
        let flipped: Vec<bool> = y.iter().map(|b| !b).collect();
        let f2 = lr.fit_binary(&x, &flipped).unwrap();
        for j in 0..4 {
            assert!((fit.params[j] + f2.params[j]).abs() < 1e-9);
            assert!((fit.bse[j] - f2.bse[j]).abs() < 1e-9);
        }
        assert!((fit.llf - f2.llf).abs() < 1e-9);
    }

    #[test]
    fn separation_is_a_clear_error_and_ridge_fixes_it() {
        let rows: Vec<Vec<f64>> = (0..20).map(|i| vec![1.0, i as f64]).collect();
        let y: Vec<bool> = (0..20).map(|i| i >= 10).collect();
        let x = RowMatrix::from_rows(&rows).unwrap();
        let lr = LogisticRegression::new(LogisticParams::default()).unwrap();
        let err = lr.fit_binary(&x, &y).unwrap_err();
        assert!(
            matches!(
                err,
                LearnError::NoConvergence { .. } | LearnError::NotPositiveDefinite { .. }
            ),
            "{err}"
        );
        let ridge = LogisticRegression::new(LogisticParams {
            l2_penalty: 1.0,
            ..LogisticParams::default()
        })
        .unwrap();
        let fit = ridge.fit_binary(&x, &y).unwrap();
        assert!(fit.params[1] > 0.0 && fit.params[1].is_finite());
    }

    #[test]
    fn bad_inputs_are_errors() {
        let lr = LogisticRegression::new(LogisticParams::default()).unwrap();
        let x = RowMatrix::from_rows(&[[1.0, 0.0], [1.0, 1.0]]).unwrap();
        assert!(lr.fit_binary(&x, &[true]).is_err());
        assert!(lr.fit_binary(&x, &[true, true]).is_err());
        assert!(lr.fit_multinomial(&x, &[0, 3], 3).is_err());
        let collinear =
            RowMatrix::from_rows(&[[1.0, 2.0], [1.0, 2.0], [1.0, 2.0], [1.0, 2.0]]).unwrap();
        assert!(
            lr.fit_binary(&collinear, &[true, false, true, false])
                .is_err()
        );
        assert!(
            LogisticRegression::new(LogisticParams {
                l2_penalty: -1.0,
                ..LogisticParams::default()
            })
            .is_err()
        );
    }

    #[test]
    fn selection_finds_the_informative_columns() {
        let (x, y) = data(400, 7);
        let yk: Vec<usize> = y.iter().map(|&b| usize::from(b)).collect();
        let lr = LogisticRegression::new(LogisticParams::default()).unwrap();
        for direction in [SelectionDirection::Forward, SelectionDirection::Backward] {
            for criterion in [
                SelectionCriterion::Aic,
                SelectionCriterion::LikelihoodRatio { alpha: 0.01 },
            ] {
                let s = select_columns(
                    &lr,
                    &x,
                    &yk,
                    2,
                    &SelectionParams {
                        criterion,
                        direction,
                        forced: vec![0],
                    },
                )
                .unwrap();
                assert_eq!(
                    s.columns,
                    vec![0, 1, 2],
                    "{direction:?} {criterion:?}: {:?}",
                    s.steps
                );
                assert_eq!(s.fit.params.nrows(), 3);
            }
        }
    }

    #[test]
    fn summary_prints_every_column() {
        let (x, y) = data(100, 3);
        let yk: Vec<usize> = y.iter().map(|&b| usize::from(b)).collect();
        let fit = LogisticRegression::new(LogisticParams::default())
            .unwrap()
            .fit_multinomial(&x, &yk, 2)
            .unwrap();
        let s = fit.summary(&["const", "a", "b"]).to_string();
        assert!(
            s.contains("const") && s.contains(" b ") && s.contains("x3"),
            "{s}"
        );
    }
}
