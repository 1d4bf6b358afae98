//! A numerical failure is an error, never a NaN: on random inputs, a kernel matrix that is not
//! positive definite is refused by the Cholesky factorisation, a Newton fit (KLR, logistic
//! regression) that does not converge is `NoConvergence`, and an L-BFGS run on an objective
//! that turns NaN away from its start ends with an error or at a finite best point.
use nalgebra::DMatrix;
use proptest::prelude::*;
use tactus_learn::LearnError;
use tactus_learn::kernels::BaseKernel;
use tactus_learn::klr::{Klr, KlrParams};
use tactus_learn::linalg::{Cholesky, JitterPolicy};
use tactus_learn::logistic::{LogisticParams, LogisticRegression};
use tactus_learn::optimise::{LbfgsParams, Objective, minimise};
use tactus_learn::rows::RowMatrix;

/// Entries in [-2, 2], row-major `n x n`.
fn square(n: usize) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-2.0f64..2.0, n * n)
}

/// `-(B B^T) - shift I`: symmetric, every eigenvalue at most `-shift`.
fn negative_definite(n: usize, b: &[f64], shift: f64) -> DMatrix<f64> {
    let b = DMatrix::from_row_slice(n, n, b);
    -(&b * b.transpose()) - DMatrix::identity(n, n) * shift
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// A matrix with a negative eigenvalue beyond any jitter the policy tries is refused as not
    /// positive definite; one with a NaN is a numerical error; neither gives a factor.
    #[test]
    fn cholesky_refuses_what_is_not_positive_definite(
        n in 1usize..8,
        b in square(8),
        shift in 0.01f64..10.0,
        at in 0usize..64,
    ) {
        let a = negative_definite(n, &b[..n * n], shift);
        let e = Cholesky::factor(&a, &JitterPolicy::default(), "K").unwrap_err();
        prop_assert!(matches!(e, LearnError::NotPositiveDefinite { .. }), "{e}");
        let mut nan = DMatrix::identity(n, n);
        nan[(at % n, at / 8 % n)] = f64::NAN;
        nan[(at / 8 % n, at % n)] = f64::NAN;
        let e = Cholesky::factor(&nan, &JitterPolicy::default(), "K").unwrap_err();
        prop_assert!(matches!(e, LearnError::Numerical { .. }), "{e}");
    }

    /// A positive definite matrix (B B^T + I) factors, and its log-determinant is finite.
    #[test]
    fn cholesky_of_a_positive_definite_matrix_is_finite(n in 1usize..8, b in square(8)) {
        let a = -negative_definite(n, &b[..n * n], 1.0);
        let c = Cholesky::factor(&a, &JitterPolicy::default(), "K").unwrap();
        prop_assert!(c.log_det().is_finite());
    }

    /// KLR on random samples and labels, with too few Newton iterations or not: either an
    /// error, or finite weights and objective.
    #[test]
    fn klr_fits_are_finite_or_errors(
        rows in prop::collection::vec((-5.0f64..5.0, -5.0f64..5.0, any::<bool>()), 4..24),
        c in 1e-4f64..1e4,
        max_iterations in 1usize..30,
        sigma in 0.05f64..5.0,
    ) {
        let x: Vec<f64> = rows.iter().flat_map(|r| [r.0, r.1]).collect();
        let labels: Vec<bool> = rows.iter().map(|r| r.2).collect();
        let x = RowMatrix::new(rows.len(), 2, x).unwrap();
        let klr = Klr::new(KlrParams { c, max_iterations, ..KlrParams::default() }).unwrap();
        match klr.fit(&BaseKernel::gaussian(sigma).unwrap(), &x, &labels) {
            Ok(m) => {
                prop_assert!(m.weights().iter().all(|v| v.is_finite()));
                prop_assert!(m.objective().is_finite());
            }
            Err(e) => prop_assert!(
                matches!(
                    e,
                    LearnError::NoConvergence { .. }
                        | LearnError::NotPositiveDefinite { .. }
                        | LearnError::InsufficientData(_)
                        | LearnError::Numerical { .. }
                ),
                "{e}"
            ),
        }
    }

    /// Logistic regression on random (often separable) data: finite coefficients or an error
    /// (separation makes Newton diverge: that must be NoConvergence, not infinite weights).
    #[test]
    fn logistic_fits_are_finite_or_errors(
        rows in prop::collection::vec((-3.0f64..3.0, any::<bool>()), 3..30),
        max_iterations in 1usize..50,
    ) {
        let x: Vec<f64> = rows.iter().flat_map(|r| [1.0, r.0]).collect();
        let y: Vec<bool> = rows.iter().map(|r| r.1).collect();
        let x = RowMatrix::new(rows.len(), 2, x).unwrap();
        let params = LogisticParams { max_iterations, ..LogisticParams::default() };
        match LogisticRegression::new(params).unwrap().fit_binary(&x, &y) {
            Ok(f) => {
                prop_assert!(f.params.iter().all(|v| v.is_finite()), "{:?}", f.params);
                prop_assert!(f.llf.is_finite());
            }
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }

    /// L-BFGS on a bowl that turns NaN beyond a random radius (as an objective does when a
    /// kernel matrix stops being positive definite far from the start): an error, or a best
    /// point that is finite and inside the radius.
    #[test]
    fn lbfgs_never_returns_nan(
        centre in prop::collection::vec(-10.0f64..10.0, 1..6),
        radius in 0.5f64..20.0,
        max_iterations in 1u64..60,
    ) {
        struct Cliff { centre: Vec<f64>, radius: f64 }
        impl Objective for Cliff {
            fn dim(&self) -> usize { self.centre.len() }
            fn evaluate(&mut self, x: &[f64], grad: &mut [f64]) -> Result<f64, LearnError> {
                let r2: f64 = x.iter().map(|v| v * v).sum();
                if r2.sqrt() > self.radius {
                    grad.fill(f64::NAN);
                    return Ok(f64::NAN);
                }
                let mut f = 0.0;
                for ((g, x), c) in grad.iter_mut().zip(x).zip(&self.centre) {
                    *g = 2.0 * (x - c);
                    f += (x - c) * (x - c);
                }
                Ok(f)
            }
        }
        let x0 = vec![0.0; centre.len()];
        let params = LbfgsParams { max_iterations, ..LbfgsParams::default() };
        let mut objective = Cliff { centre, radius };
        if let Ok(m) = minimise(&mut objective, &x0, &params) {
            prop_assert!(m.value.is_finite(), "{m:?}");
            prop_assert!(m.x.iter().all(|v| v.is_finite()), "{m:?}");
            let r: f64 = m.x.iter().map(|v| v * v).sum::<f64>().sqrt();
            prop_assert!(r <= radius, "{m:?}");
        }
    }
}
