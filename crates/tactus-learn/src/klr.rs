//! Kernel logistic regression (paper 001, Eqs. 3 and 4), by Newton's method.
//!
//! Paper 001 models `p(stable | x) = sigma(sum_i v_i K(x, x_i))` (Eq. 3) with `v` minimising
//! `-sum_i log p(y_i | x_i) + c v^T K v` (Eq. 4, `trace(v K v^T)` with `v` a row vector).
//!
//! # How Newton is run, and why it copes with a singular `K`
//! With `f = K v`, the objective is `L(f) + c f^T K^+ f` on the range of `K`, where
//! `L(f) = sum_i log(1 + e^{f_i}) - y_i f_i`. That is exactly the negative log posterior of a
//! Gaussian-process classifier with prior covariance `S = K / (2c)`, and we take its Newton step
//! in the well-posed form of Rasmussen and Williams (GPML, Algorithm 3.1):
//!
//! ```text
//! W = diag(p (1 - p)),  b = W f + (y - p),
//! B = I + W^{1/2} S W^{1/2}                      (SPD, eigenvalues in [1, 1 + n/(8c)])
//! a_new = b - W^{1/2} B^{-1} W^{1/2} S b,   f_new = S a_new,   v = a / (2c).
//! ```
//!
//! Solving Eq. 4's own Newton system `K (W K + 2c I) dv = -K (p - y + 2c v)` would need `K` to be
//! invertible; duplicated grasps make it singular (and a Gaussian Gram matrix is numerically
//! singular long before that). The `B` form never inverts `K`: `f` stays in the range of `K`,
//! the step is the exact Newton step of the strictly convex problem in `f`, and the `v` it
//! returns is the minimum-norm-in-`a` one of the (then non-unique) minimisers. Predictions,
//! `f` and the objective are unique; `v` is not, when `K` is singular.
//!
//! Each step is damped by a backtracking (Armijo) line search on the objective, which costs
//! `O(n)` per trial point because `f` is linear in `a`. The iteration stops when half the
//! squared Newton decrement (the predicted decrease) falls below `tolerance * (1 + |objective|)`;
//! failing that within the budget is a [`LearnError::NoConvergence`], never a NaN.
//!
//! # Cost
//! Each Newton step factorises the `n x n` matrix `B` (`n^3 / 3` multiply-adds): faer's blocked
//! Cholesky, run on the calling thread (so results do not depend on a thread pool; parallel
//! callers, such as cross-validation folds, each factorise their own matrix), into buffers kept
//! in a [`KlrWorkspace`]. Before factorising, the iteration tests a bound that costs one product
//! with `K`: in `a` the gradient is `S g` with `g = p - y + a` and the Hessian `S W S + S`, so
//! the squared Newton decrement `g^T S^{1/2} (I + S^{1/2} W S^{1/2})^{-1} S^{1/2} g` is at most
//! `g^T S g`. When half of that bound already meets the tolerance, the point is returned as it
//! is; after a full step near the minimum (quadratic convergence) this saves the last
//! factorisation, and a warm start at a minimum returns with no step at all. The stopping rule
//! is only ever stricter than the decrement test, never looser.
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt;
use faer::{Conj, MatMut, MatRef, Par};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::error::LearnError;
use crate::kernels::{Kernel, cross_gram, gram};
use crate::rows::{RowMatrix, check_labels};

/// Settings of the KLR fit. `c` is paper 001's regularisation constant (Eq. 4), chosen by
/// cross-validation in the paper; the others control Newton's method.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct KlrParams {
    /// Paper 001, Eq. 4's `c`, > 0.
    pub c: f64,
    /// Newton iterations before giving up.
    pub max_iterations: usize,
    /// Stop when the predicted decrease is below `tolerance * (1 + |objective|)`.
    pub tolerance: f64,
    /// Halvings of the step the line search may try.
    pub max_halvings: usize,
}

impl Default for KlrParams {
    fn default() -> Self {
        Self {
            c: 0.1,
            max_iterations: 100,
            tolerance: 1e-14,
            max_halvings: 40,
        }
    }
}

/// A validated KLR configuration: the only way to fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Klr {
    params: KlrParams,
}

impl Klr {
    /// Checks `params`.
    pub fn new(params: KlrParams) -> Result<Self, LearnError> {
        let bad = |name: &str, value: String, reason: &str| {
            Err(LearnError::InvalidParameter {
                name: name.into(),
                value,
                reason: reason.into(),
            })
        };
        if !(params.c.is_finite() && params.c > 0.0) {
            return bad("klr c", params.c.to_string(), "must be finite and positive");
        }
        if params.max_iterations == 0 {
            return bad("klr max_iterations", "0".into(), "must be at least 1");
        }
        if !(params.tolerance.is_finite() && params.tolerance > 0.0) {
            return bad(
                "klr tolerance",
                params.tolerance.to_string(),
                "must be finite and positive",
            );
        }
        Ok(Self { params })
    }

    /// The checked parameters.
    pub fn params(&self) -> &KlrParams {
        &self.params
    }

    /// Fits Eq. 4 for the Gram matrix `gram` of the training samples and their labels
    /// (`true` = the positive class, "stable"). `workspace` holds every buffer the iteration
    /// needs, so repeated fits (a grid search) allocate only the returned solution.
    pub fn fit_gram(
        &self,
        gram: &DMatrix<f64>,
        labels: &[bool],
        workspace: &mut KlrWorkspace,
    ) -> Result<KlrSolution, LearnError> {
        self.fit_gram_impl(gram, labels, workspace, false)
    }

    /// [`Klr::fit_gram`] starting from the workspace's previous solution (when it has one of
    /// the same size) instead of `v = 0`: from the previous decision values `f`, which move
    /// little between neighbouring values of `c` on one Gram matrix. The start changes only the
    /// path, not the minimum (Eq. 4 is strictly convex in `f`), so a stale start costs
    /// iterations, never correctness.
    pub fn fit_gram_warm(
        &self,
        gram: &DMatrix<f64>,
        labels: &[bool],
        workspace: &mut KlrWorkspace,
    ) -> Result<KlrSolution, LearnError> {
        self.fit_gram_impl(gram, labels, workspace, true)
    }

    fn fit_gram_impl(
        &self,
        gram: &DMatrix<f64>,
        labels: &[bool],
        workspace: &mut KlrWorkspace,
        warm: bool,
    ) -> Result<KlrSolution, LearnError> {
        let n = labels.len();
        if gram.shape() != (n, n) {
            return Err(LearnError::Dimension {
                what: "KLR Gram matrix".into(),
                expected: format!("{n} x {n} (one row per label)"),
                got: format!("{} x {}", gram.nrows(), gram.ncols()),
            });
        }
        if n == 0 {
            return Err(LearnError::InsufficientData(
                "KLR needs at least one sample".into(),
            ));
        }
        if let Some(k) = gram.iter().position(|v| !v.is_finite()) {
            return Err(LearnError::NonFinite {
                what: "KLR Gram matrix".into(),
                row: k % n,
                col: k / n,
                value: gram[k],
            });
        }
        workspace.ensure(n);
        let ws = workspace;
        for (t, &l) in ws.y.iter_mut().zip(labels) {
            *t = if l { 1.0 } else { 0.0 };
        }
        let c = self.params.c;
        let s = 1.0 / (2.0 * c);
        if warm && ws.has_solution {
            // Start at the previous decision values f: with f = K a / (2c), scaling a by
            // c / c_previous keeps f, and f (not a) is what changes little between grid values.
            let scale = c / ws.previous_c;
            ws.a.scale_mut(scale);
        } else {
            ws.a.fill(0.0);
            ws.f.fill(0.0);
        }
        // Cleared until this fit succeeds, so a failed fit never seeds the next one.
        ws.has_solution = false;
        let mut objective = objective_at(&ws.a, &ws.f, &ws.y);
        for iteration in 1..=self.params.max_iterations {
            // Weights and the right-hand side b = W f + (y - p).
            for i in 0..n {
                let p = sigmoid(ws.f[i]);
                let w = p * (1.0 - p);
                ws.sw[i] = w.sqrt();
                ws.grad[i] = p - ws.y[i] + ws.a[i];
                ws.b[i] = w * ws.f[i] + (ws.y[i] - p);
            }
            let threshold = self.params.tolerance * (1.0 + objective.abs());
            // In `a`, the gradient is S g (g = p - y + a) and the Hessian S W S + S, so the
            // squared Newton decrement g^T S^{1/2} (I + S^{1/2} W S^{1/2})^{-1} S^{1/2} g is at
            // most g^T S g: when that bound already meets the tolerance (the usual case after a
            // full Newton step near the minimum), stop without factorising.
            ws.tmp.gemv(s, gram, &ws.grad, 0.0);
            let bound = ws.grad.dot(&ws.tmp);
            if (0.0..=2.0 * threshold).contains(&bound) {
                return Ok(self.solution(ws, objective, iteration - 1, bound));
            }
            // tmp = W^{1/2} S b.
            ws.tmp.gemv(s, gram, &ws.b, 0.0);
            ws.tmp.component_mul_assign(&ws.sw);
            // B = I + W^{1/2} S W^{1/2}, lower triangle (all the factorisation reads).
            let (bdata, gdata, sw) = (ws.bmat.as_mut_slice(), gram.as_slice(), ws.sw.as_slice());
            for j in 0..n {
                let swj = s * sw[j];
                let (bcol, gcol) = (&mut bdata[j * n..(j + 1) * n], &gdata[j * n..(j + 1) * n]);
                for i in j..n {
                    bcol[i] = sw[i] * gcol[i] * swj;
                }
                bcol[j] += 1.0;
            }
            if !factor_lower_in_place(&mut ws.bmat, &mut ws.factor_scratch) {
                return Err(LearnError::NotPositiveDefinite {
                    what: "KLR Newton matrix I + W^1/2 K W^1/2 / (2c) (is the kernel positive semi-definite?)".into(),
                    max_jitter: 0.0,
                });
            }
            solve_lower_factored(&ws.bmat, ws.tmp.as_mut_slice(), &mut ws.factor_scratch);
            // a_new = b - W^{1/2} B^{-1} W^{1/2} S b; the step in a and in f = S a.
            for i in 0..n {
                ws.da[i] = ws.b[i] - ws.sw[i] * ws.tmp[i] - ws.a[i];
            }
            ws.df.gemv(s, gram, &ws.da, 0.0);
            let decrement2 = -ws.grad.dot(&ws.df);
            // Backtracking line search along (da, df).
            let mut t = 1.0;
            let mut accepted = None;
            for _ in 0..=self.params.max_halvings {
                for i in 0..n {
                    ws.a_trial[i] = ws.a[i] + t * ws.da[i];
                    ws.f_trial[i] = ws.f[i] + t * ws.df[i];
                }
                let trial = objective_at(&ws.a_trial, &ws.f_trial, &ws.y);
                if trial.is_finite() && trial <= objective - 1e-4 * t * decrement2.max(0.0) {
                    accepted = Some(trial);
                    break;
                }
                t *= 0.5;
            }
            match accepted {
                Some(trial) => {
                    std::mem::swap(&mut ws.a, &mut ws.a_trial);
                    std::mem::swap(&mut ws.f, &mut ws.f_trial);
                    objective = trial;
                    if 0.5 * decrement2 <= threshold {
                        return Ok(self.solution(ws, objective, iteration, decrement2));
                    }
                }
                // No decrease is possible only at the optimum, up to rounding.
                None if 0.5 * decrement2.abs()
                    <= threshold.max(1e3 * f64::EPSILON * (1.0 + objective.abs())) =>
                {
                    return Ok(self.solution(ws, objective, iteration, decrement2));
                }
                None => {
                    return Err(LearnError::NoConvergence {
                        method: "KLR Newton".into(),
                        iterations: iteration,
                        reason: format!(
                            "line search found no decrease (Newton decrement^2 = {decrement2:e}, objective {objective})"
                        ),
                    });
                }
            }
        }
        Err(LearnError::NoConvergence {
            method: "KLR Newton".into(),
            iterations: self.params.max_iterations,
            reason: format!(
                "predicted decrease still above tolerance {:e}; try a larger c",
                self.params.tolerance
            ),
        })
    }

    fn solution(
        &self,
        ws: &mut KlrWorkspace,
        objective: f64,
        iterations: usize,
        decrement2: f64,
    ) -> KlrSolution {
        let two_c = 2.0 * self.params.c;
        ws.has_solution = true;
        ws.previous_c = self.params.c;
        KlrSolution {
            v: ws.a.map(|a| a / two_c),
            f: ws.f.clone(),
            objective,
            iterations,
            newton_decrement2: decrement2,
        }
    }

    /// Fits KLR with `kernel` on `x` (one sample a row) and its labels.
    pub fn fit<K: Kernel + Clone>(
        &self,
        kernel: &K,
        x: &RowMatrix,
        labels: &[bool],
    ) -> Result<FittedKlr<K>, LearnError> {
        check_labels("KLR labels", labels, x.n_rows())?;
        let mut g = DMatrix::zeros(0, 0);
        gram(kernel, x, &mut g)?;
        let mut ws = KlrWorkspace::new(x.n_rows());
        let sol = self.fit_gram(&g, labels, &mut ws)?;
        Ok(FittedKlr {
            kernel: kernel.clone(),
            train: x.clone(),
            v: sol.v.iter().copied().collect(),
            objective: sol.objective,
            c: self.params.c,
        })
    }
}

/// Eq. 4 from `a = 2c v` and `f = K v`: `sum softplus(f) - y f + a.f / 2` (`c v^T K v = a.f/2`).
fn objective_at(a: &DVector<f64>, f: &DVector<f64>, y: &DVector<f64>) -> f64 {
    let mut total = 0.0;
    for i in 0..f.len() {
        total += softplus(f[i]) - y[i] * f[i] + 0.5 * a[i] * f[i];
    }
    total
}

/// `log(1 + e^x)` without overflow.
pub fn softplus(x: f64) -> f64 {
    if x > 0.0 {
        x + (-x).exp().ln_1p()
    } else {
        x.exp().ln_1p()
    }
}

/// The logistic function, exact in both tails.
pub fn sigmoid(x: f64) -> f64 {
    if x >= 0.0 {
        1.0 / (1.0 + (-x).exp())
    } else {
        let e = x.exp();
        e / (1.0 + e)
    }
}

/// Buffers for [`Klr::fit_gram`], reused across fits of the same size.
#[derive(Debug, Clone)]
pub struct KlrWorkspace {
    n: usize,
    has_solution: bool,
    previous_c: f64,
    y: DVector<f64>,
    a: DVector<f64>,
    f: DVector<f64>,
    sw: DVector<f64>,
    grad: DVector<f64>,
    b: DVector<f64>,
    tmp: DVector<f64>,
    da: DVector<f64>,
    df: DVector<f64>,
    a_trial: DVector<f64>,
    f_trial: DVector<f64>,
    bmat: DMatrix<f64>,
    factor_scratch: FactorScratch,
}

impl KlrWorkspace {
    /// Buffers for `n` training samples.
    pub fn new(n: usize) -> Self {
        let v = || DVector::zeros(n);
        Self {
            n,
            has_solution: false,
            previous_c: 1.0,
            y: v(),
            a: v(),
            f: v(),
            sw: v(),
            grad: v(),
            b: v(),
            tmp: v(),
            da: v(),
            df: v(),
            a_trial: v(),
            f_trial: v(),
            bmat: DMatrix::zeros(n, n),
            factor_scratch: FactorScratch::new(n),
        }
    }

    fn ensure(&mut self, n: usize) {
        if self.n != n || self.bmat.shape() != (n, n) {
            *self = Self::new(n);
        }
    }
}

/// Scratch memory of the Cholesky factorisation and solve of an `n x n` matrix, allocated once.
struct FactorScratch {
    n: usize,
    buffer: MemBuffer,
}

impl FactorScratch {
    fn new(n: usize) -> Self {
        let req = StackReq::any_of(&[
            llt::factor::cholesky_in_place_scratch::<f64>(n, Par::Seq, Default::default()),
            llt::solve::solve_in_place_scratch::<f64>(n, 1, Par::Seq),
        ]);
        Self {
            n,
            buffer: MemBuffer::new(req),
        }
    }
}

impl Clone for FactorScratch {
    fn clone(&self) -> Self {
        Self::new(self.n)
    }
}

impl std::fmt::Debug for FactorScratch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "FactorScratch({})", self.n)
    }
}

/// Overwrites the lower triangle of the symmetric `a` with its Cholesky factor `L` (faer's
/// blocked factorisation, on this thread only, so the result does not depend on the thread
/// pool); false when a pivot is not positive and finite. The strict upper triangle is left
/// untouched and never read.
fn factor_lower_in_place(a: &mut DMatrix<f64>, scratch: &mut FactorScratch) -> bool {
    let n = a.nrows();
    let m = MatMut::from_column_major_slice_mut(a.as_mut_slice(), n, n);
    let ok = llt::factor::cholesky_in_place(
        m,
        Default::default(),
        Par::Seq,
        MemStack::new(&mut scratch.buffer),
        Default::default(),
    )
    .is_ok();
    ok && (0..n).all(|i| {
        let d = a[(i, i)];
        d.is_finite() && d > 0.0
    })
}

/// Overwrites `b` with `(L L^T)^{-1} b` for the factor of [`factor_lower_in_place`].
fn solve_lower_factored(l: &DMatrix<f64>, b: &mut [f64], scratch: &mut FactorScratch) {
    let n = l.nrows();
    let lref = MatRef::from_column_major_slice(l.as_slice(), n, n);
    let rhs = MatMut::from_column_major_slice_mut(b, n, 1);
    llt::solve::solve_in_place_with_conj(
        lref,
        Conj::No,
        rhs,
        Par::Seq,
        MemStack::new(&mut scratch.buffer),
    );
}

/// The minimiser of Eq. 4 for one Gram matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct KlrSolution {
    /// Weights of Eq. 3 (one of the minimisers when `K` is singular; see the module doc).
    pub v: DVector<f64>,
    /// Decision values `f = K v` of the training samples (unique).
    pub f: DVector<f64>,
    /// Eq. 4 at the minimum.
    pub objective: f64,
    /// Newton iterations used.
    pub iterations: usize,
    /// Squared Newton decrement of the last step taken (twice its predicted decrease), or, when
    /// the iteration stopped on it, the upper bound `g^T S g` of the decrement at the returned
    /// point (see the module doc).
    pub newton_decrement2: f64,
}

impl KlrSolution {
    /// `p(positive)` of the training samples.
    pub fn probabilities(&self) -> Vec<f64> {
        self.f.iter().map(|&f| sigmoid(f)).collect()
    }
}

/// Eq. 3 for test samples: `p_i = sigma(sum_j cross[i, j] v_j)` with `cross` the test x train
/// Gram matrix, written into `out`.
pub fn probabilities_from_cross_gram(
    cross: &DMatrix<f64>,
    v: &DVector<f64>,
    out: &mut [f64],
) -> Result<(), LearnError> {
    if cross.ncols() != v.len() || cross.nrows() != out.len() {
        return Err(LearnError::Dimension {
            what: "KLR prediction".into(),
            expected: format!("a {} x {} cross Gram matrix", out.len(), v.len()),
            got: format!("{} x {}", cross.nrows(), cross.ncols()),
        });
    }
    for (i, o) in out.iter_mut().enumerate() {
        let f: f64 = cross.row(i).iter().zip(v.iter()).map(|(k, w)| k * w).sum();
        *o = sigmoid(f);
    }
    Ok(())
}

/// A fitted KLR model: its kernel, training samples and weights (Eq. 3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FittedKlr<K> {
    kernel: K,
    train: RowMatrix,
    v: Vec<f64>,
    objective: f64,
    c: f64,
}

impl<K: Kernel> FittedKlr<K> {
    /// Assembles a model from parts (e.g. a solution from [`Klr::fit_gram`]), checking that the
    /// weights match the training samples.
    pub fn from_parts(
        kernel: K,
        train: RowMatrix,
        v: Vec<f64>,
        objective: f64,
        c: f64,
    ) -> Result<Self, LearnError> {
        if v.len() != train.n_rows() {
            return Err(LearnError::Dimension {
                what: "KLR weights".into(),
                expected: format!("{} (one per training sample)", train.n_rows()),
                got: v.len().to_string(),
            });
        }
        if let Some(d) = kernel.input_dim() {
            train.check_cols("KLR training samples", d)?;
        }
        crate::rows::check_finite_slice("KLR weights", &v)?;
        Ok(Self {
            kernel,
            train,
            v,
            objective,
            c,
        })
    }

    /// Checks a model read from a file: the same invariants as [`FittedKlr::from_parts`].
    pub fn validate(self) -> Result<Self, LearnError> {
        Self::from_parts(self.kernel, self.train, self.v, self.objective, self.c)
    }

    /// Eq. 3's argument `sum_i v_i K(x, x_i)`.
    pub fn decision(&self, x: &[f64]) -> Result<f64, LearnError> {
        if x.len() != self.train.n_cols() {
            return Err(LearnError::Dimension {
                what: "KLR input".into(),
                expected: format!("{} features", self.train.n_cols()),
                got: format!("{} features", x.len()),
            });
        }
        crate::rows::check_finite_slice("KLR input", x)?;
        Ok(self
            .train
            .rows()
            .zip(&self.v)
            .map(|(xi, vi)| vi * self.kernel.eval(x, xi))
            .sum())
    }

    /// Paper 001, Eq. 3: `p(positive | x)`.
    pub fn predict_proba(&self, x: &[f64]) -> Result<f64, LearnError> {
        self.decision(x).map(sigmoid)
    }

    /// Eq. 3 for many samples.
    pub fn predict_proba_rows(&self, x: &RowMatrix) -> Result<Vec<f64>, LearnError> {
        let mut cross = DMatrix::zeros(0, 0);
        cross_gram(&self.kernel, x, &self.train, &mut cross)?;
        let mut out = vec![0.0; x.n_rows()];
        let v = DVector::from_column_slice(&self.v);
        probabilities_from_cross_gram(&cross, &v, &mut out)?;
        Ok(out)
    }

    /// The kernel.
    pub fn kernel(&self) -> &K {
        &self.kernel
    }

    /// The weights `v`.
    pub fn weights(&self) -> &[f64] {
        &self.v
    }

    /// The training samples.
    pub fn training_samples(&self) -> &RowMatrix {
        &self.train
    }

    /// Eq. 4 at the fitted weights.
    pub fn objective(&self) -> f64 {
        self.objective
    }

    /// The regularisation constant it was fitted with.
    pub fn c(&self) -> f64 {
        self.c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::ProductKernel;

    /// Eq. 4 evaluated the direct way, from `v`.
    fn direct_objective(k: &DMatrix<f64>, y: &[bool], v: &DVector<f64>, c: f64) -> f64 {
        let f = k * v;
        let mut total = c * v.dot(&f);
        for (fi, &yi) in f.iter().zip(y) {
            total += softplus(*fi) - if yi { *fi } else { 0.0 };
        }
        total
    }

    fn toy(n: usize) -> (RowMatrix, Vec<bool>) {
        let rows: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                let t = i as f64 * 0.37;
                vec![t.sin() * 2.0, (1.3 * t).cos()]
            })
            .collect();
        let y = rows
            .iter()
            .map(|r| r[0] * r[1] + 0.3 * r[0] > 0.1)
            .collect();
        (RowMatrix::from_rows(&rows).unwrap(), y)
    }

    #[test]
    fn gradient_vanishes_at_the_solution() {
        let (x, y) = toy(40);
        let k = ProductKernel::gaussian(2, 0.9).unwrap();
        let mut g = DMatrix::zeros(0, 0);
        gram(&k, &x, &mut g).unwrap();
        let klr = Klr::new(KlrParams {
            c: 0.05,
            ..KlrParams::default()
        })
        .unwrap();
        let mut ws = KlrWorkspace::new(40);
        let sol = klr.fit_gram(&g, &y, &mut ws).unwrap();
        // Gradient of Eq. 4 in v: K (p - y + 2c v).
        let r: DVector<f64> = DVector::from_iterator(
            40,
            sol.f
                .iter()
                .zip(&y)
                .zip(sol.v.iter())
                .map(|((f, &yi), v)| sigmoid(*f) - f64::from(u8::from(yi)) + 0.1 * v),
        );
        let grad = &g * r;
        assert!(grad.amax() < 1e-9, "gradient {}", grad.amax());
        assert!((&g * &sol.v - &sol.f).amax() < 1e-9);
        assert!((direct_objective(&g, &y, &sol.v, 0.05) - sol.objective).abs() < 1e-9);
        // Any perturbation of v increases the objective.
        let mut v2 = sol.v.clone();
        v2[3] += 1e-3;
        assert!(direct_objective(&g, &y, &v2, 0.05) > sol.objective);
    }

    #[test]
    fn duplicated_samples_give_the_same_predictions() {
        // A singular Gram matrix: every sample twice.
        let (x, y) = toy(20);
        let idx: Vec<usize> = (0..20).chain(0..20).collect();
        let x2 = x.select_rows(&idx).unwrap();
        let y2: Vec<bool> = idx.iter().map(|&i| y[i]).collect();
        let k = ProductKernel::gaussian(2, 0.9).unwrap();
        let klr = Klr::new(KlrParams {
            c: 0.1,
            ..KlrParams::default()
        })
        .unwrap();
        let m2 = klr.fit(&k, &x2, &y2).unwrap();
        // Duplicating every sample doubles the data term: equivalent to halving c.
        let m1 = Klr::new(KlrParams {
            c: 0.05,
            ..KlrParams::default()
        })
        .unwrap()
        .fit(&k, &x, &y)
        .unwrap();
        let probe = [0.3, -0.2];
        let p1 = m1.predict_proba(&probe).unwrap();
        let p2 = m2.predict_proba(&probe).unwrap();
        assert!((p1 - p2).abs() < 1e-9, "{p1} vs {p2}");
        assert!((m2.objective() - 2.0 * m1.objective()).abs() < 1e-8);
    }

    #[test]
    fn predictions_batch_and_single_agree() {
        let (x, y) = toy(30);
        let k = ProductKernel::gaussian(2, 1.1).unwrap();
        let m = Klr::new(KlrParams::default())
            .unwrap()
            .fit(&k, &x, &y)
            .unwrap();
        let batch = m.predict_proba_rows(&x).unwrap();
        for (i, p) in batch.iter().enumerate() {
            assert!((m.predict_proba(x.row(i)).unwrap() - p).abs() < 1e-14);
        }
        assert!(m.predict_proba(&[0.0]).is_err());
        assert!(m.predict_proba(&[f64::NAN, 0.0]).is_err());
        let json = serde_json::to_string(&m).unwrap();
        let back: FittedKlr<ProductKernel> = serde_json::from_str(&json).unwrap();
        assert_eq!(back.validate().unwrap(), m);
    }

    #[test]
    fn bad_inputs_are_errors() {
        assert!(
            Klr::new(KlrParams {
                c: 0.0,
                ..KlrParams::default()
            })
            .is_err()
        );
        assert!(
            Klr::new(KlrParams {
                c: f64::NAN,
                ..KlrParams::default()
            })
            .is_err()
        );
        let klr = Klr::new(KlrParams::default()).unwrap();
        let mut ws = KlrWorkspace::new(2);
        let g = DMatrix::identity(3, 3);
        assert!(klr.fit_gram(&g, &[true, false], &mut ws).is_err());
        let mut g = DMatrix::identity(2, 2);
        g[(0, 1)] = f64::NAN;
        assert!(matches!(
            klr.fit_gram(&g, &[true, false], &mut ws),
            Err(LearnError::NonFinite { .. })
        ));
        // An indefinite "kernel" is refused, not turned into NaNs.
        let bad = DMatrix::from_row_slice(2, 2, &[1.0, 50.0, 50.0, 1.0]);
        let err = Klr::new(KlrParams {
            c: 1e-3,
            ..KlrParams::default()
        })
        .unwrap()
        .fit_gram(&bad, &[true, false], &mut ws)
        .unwrap_err();
        assert!(
            matches!(err, LearnError::NotPositiveDefinite { .. }),
            "{err}"
        );
        // The workspace survives a failed factorisation.
        let ok = klr
            .fit_gram(&DMatrix::identity(2, 2), &[true, false], &mut ws)
            .unwrap();
        assert!(ok.f[0] > 0.0 && ok.f[1] < 0.0);
    }

    #[test]
    fn warm_starts_reach_the_same_minimum_in_fewer_steps() {
        let (x, y) = toy(40);
        let k = ProductKernel::gaussian(2, 0.9).unwrap();
        let mut g = DMatrix::zeros(0, 0);
        gram(&k, &x, &mut g).unwrap();
        let mut cold_ws = KlrWorkspace::new(40);
        let mut warm_ws = KlrWorkspace::new(40);
        let (mut cold_iters, mut warm_iters) = (0, 0);
        for c in [10.0, 1.0, 0.1, 0.01, 0.001] {
            let klr = Klr::new(KlrParams {
                c,
                ..KlrParams::default()
            })
            .unwrap();
            let cold = klr.fit_gram(&g, &y, &mut cold_ws).unwrap();
            let warm = klr.fit_gram_warm(&g, &y, &mut warm_ws).unwrap();
            assert!((cold.f - &warm.f).amax() < 1e-8 * (1.0 + warm.f.amax()));
            assert!((cold.objective - warm.objective).abs() < 1e-10 * (1.0 + cold.objective));
            cold_iters += cold.iterations;
            warm_iters += warm.iterations;
        }
        assert!(
            warm_iters < cold_iters,
            "warm {warm_iters} vs cold {cold_iters}"
        );
    }

    #[test]
    fn a_warm_start_at_the_minimum_takes_no_step() {
        let (x, y) = toy(40);
        let k = ProductKernel::gaussian(2, 0.9).unwrap();
        let mut g = DMatrix::zeros(0, 0);
        gram(&k, &x, &mut g).unwrap();
        let klr = Klr::new(KlrParams {
            c: 0.02,
            ..KlrParams::default()
        })
        .unwrap();
        let mut ws = KlrWorkspace::new(40);
        let cold = klr.fit_gram(&g, &y, &mut ws).unwrap();
        assert!(cold.iterations >= 3, "{}", cold.iterations);
        let again = klr.fit_gram_warm(&g, &y, &mut ws).unwrap();
        assert_eq!(again.iterations, 0);
        assert_eq!(again.f, cold.f);
        // The reported bound meets the tolerance and bounds the true decrement of one more step.
        assert!(0.5 * again.newton_decrement2 <= 1e-14 * (1.0 + again.objective.abs()));
    }

    #[test]
    fn the_factorisation_matches_a_plain_cholesky_and_refuses_indefinite_matrices() {
        let n = 300;
        let a = DMatrix::from_fn(n, n, |i, j| {
            let d = (i as f64 - j as f64) / 40.0;
            (-d * d).exp() + if i == j { 0.5 } else { 0.0 }
        });
        let mut l = a.clone();
        let mut scratch = FactorScratch::new(n);
        assert!(factor_lower_in_place(&mut l, &mut scratch));
        let reference = a.clone().cholesky().unwrap();
        let rl = reference.l();
        for j in 0..n {
            for i in j..n {
                assert!((l[(i, j)] - rl[(i, j)]).abs() < 1e-12, "({i}, {j})");
            }
        }
        let b = DVector::from_fn(n, |i, _| (i as f64 * 0.1).sin());
        let mut x = b.clone();
        solve_lower_factored(&l, x.as_mut_slice(), &mut scratch);
        assert!((&a * &x - &b).amax() < 1e-10);
        let mut bad = a.clone();
        bad[(7, 7)] = -1.0;
        assert!(!factor_lower_in_place(&mut bad, &mut scratch));
        let mut nan = a;
        nan[(9, 3)] = f64::NAN;
        assert!(!factor_lower_in_place(&mut nan, &mut scratch));
    }

    #[test]
    fn too_few_iterations_is_a_clear_error() {
        let (x, y) = toy(30);
        let k = ProductKernel::gaussian(2, 0.5).unwrap();
        let klr = Klr::new(KlrParams {
            c: 1e-4,
            max_iterations: 1,
            ..KlrParams::default()
        })
        .unwrap();
        let err = klr.fit(&k, &x, &y).unwrap_err();
        assert!(matches!(err, LearnError::NoConvergence { .. }), "{err}");
    }
}
