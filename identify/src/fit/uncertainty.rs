//! The uncertainty of a fit's estimates: the cluster-robust covariance over the training
//! windows, standard errors, correlations and their condition number, and the
//! identifiability warnings they give.

use nalgebra::{DMatrix, DVector};
use sinew_actuators::ScrewCableSea;

use crate::problem::Problem;
use crate::windows::WindowSet;

/// |correlation| above which a pair of estimates is flagged (docs/reference.md §5).
const CORRELATION_LIMIT: f64 = 0.95;

/// Condition number of the correlation matrix above which the estimates are flagged as
/// not identifiable together.
const CONDITION_LIMIT: f64 = 1e8;

/// Standard errors and correlations of the free parameters of a fit.
pub(crate) struct Uncertainty {
    /// Standard error of each free parameter, in its unit (order of `problem.free`).
    pub(crate) standard_errors: Vec<f64>,
    /// Correlation matrix of the estimates (–).
    pub(crate) correlation: Vec<Vec<f64>>,
    /// Condition number of `correlation` (–).
    pub(crate) condition_number: f64,
}

impl Uncertainty {
    /// The uncertainty of `model`, the fit of `problem`, from the Jacobian and residuals of
    /// its training windows (stacked window by window).
    pub(crate) fn of(
        problem: &Problem<'_>,
        model: &ScrewCableSea,
        jacobian: &DMatrix<f64>,
        r: &DVector<f64>,
    ) -> Self {
        let free = &problem.free;
        let p = free.len();
        // Cluster-robust (sandwich) covariance over windows, A⁻¹ (Σ_w g_w g_wᵀ) A⁻¹ · W/(W − 1)
        // with g_w = J_wᵀ r_w: residuals are correlated within a window (the response to
        // current noise, the quantisation of slow signals), hardly between windows.
        let information = jacobian.tr_mul(jacobian);
        let inverse = information
            .clone()
            .pseudo_inverse(1e-14 * information.diagonal().max())
            .unwrap_or_else(|_| DMatrix::from_element(p, p, f64::NAN));
        let mut meat = DMatrix::zeros(p, p);
        let mut row = 0;
        let mut clusters = 0usize;
        for window in problem.windows.select(WindowSet::Training) {
            let rows = problem.window_rows(window);
            let g = jacobian.rows(row, rows).tr_mul(&r.rows(row, rows));
            meat += &g * g.transpose();
            row += rows;
            clusters += 1;
        }
        let correction = clusters as f64 / (clusters.max(2) - 1) as f64;
        let covariance = &inverse * meat * &inverse * correction;
        let mut standard_errors = vec![0.0; p];
        let mut correlation = vec![vec![0.0; p]; p];
        for i in 0..p {
            let value = model.parameter(free[i]).unwrap_or(0.0);
            standard_errors[i] =
                problem.transforms[i].slope(value).abs() * covariance[(i, i)].sqrt();
            for j in 0..p {
                correlation[i][j] =
                    covariance[(i, j)] / (covariance[(i, i)] * covariance[(j, j)]).sqrt();
            }
        }
        let condition_number = {
            let c = DMatrix::from_fn(p, p, |i, j| correlation[i][j]);
            let eigen = c.symmetric_eigenvalues();
            let (lo, hi) = eigen.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &e| {
                (lo.min(e), hi.max(e))
            });
            if lo > 0.0 {
                hi / lo
            } else {
                f64::INFINITY
            }
        };
        Self {
            standard_errors,
            correlation,
            condition_number,
        }
    }

    /// The identifiability warnings, in words: correlated pairs, poorly determined
    /// parameters (standard error at least half the value) and an ill-conditioned whole.
    pub(crate) fn warnings(&self, problem: &Problem<'_>, model: &ScrewCableSea) -> Vec<String> {
        let free = &problem.free;
        let (standard_errors, correlation) = (&self.standard_errors, &self.correlation);
        let mut warnings = Vec::new();
        for i in 0..free.len() {
            for j in i + 1..free.len() {
                if correlation[i][j].abs() > CORRELATION_LIMIT {
                    warnings.push(format!(
                        "`{}` and `{}` are correlated ({:.3}): the data hardly separate them; \
                         excite differently or fix one",
                        free[i], free[j], correlation[i][j]
                    ));
                }
            }
            let value = model.parameter(free[i]).unwrap_or(0.0);
            if standard_errors[i].is_nan() || standard_errors[i] >= 0.5 * value.abs() {
                warnings.push(format!(
                    "`{}` is poorly determined: standard error {:.3e} for a value of {:.3e} {}",
                    free[i],
                    standard_errors[i],
                    value,
                    free[i].unit()
                ));
            }
        }
        if self.condition_number > CONDITION_LIMIT {
            warnings.push(format!(
                "the estimates' correlation matrix is ill-conditioned (condition number {:.2e}): \
                 some combination of parameters is not identifiable from this log",
                self.condition_number
            ));
        }
        warnings
    }
}
