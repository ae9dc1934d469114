//! How well simulated signals match a log: per-signal values, RMSE and RSS of weighted
//! output-error residuals, and their lag-1 autocorrelation.

use nalgebra::DVector;
use serde::Serialize;

/// Per-signal values: motor angle θm and joint angle q.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Signals {
    /// θm (unit of the quantity).
    pub theta_m: f64,
    /// q (unit of the quantity).
    pub q: f64,
}

/// How well a model predicts a set of windows.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Evaluation {
    /// Root-mean-square output error (rad).
    pub rmse: Signals,
    /// Residual sum of squares (rad²).
    pub rss: Signals,
    /// Residual samples per signal.
    pub samples: usize,
    /// Σ (r/σ)² over both signals with the weights σ used by the fit (–): the RSS of the
    /// weighted least-squares problem, for AIC/BIC/F-tests with N = 2·samples.
    pub weighted_rss: f64,
}

impl Evaluation {
    /// BIC = N·ln(RSS/N) + p·ln N on the weighted residuals (N = 2·samples) for `parameters`
    /// fitted parameters (docs/reference.md §5; mind the autocorrelation caveat there).
    pub fn bic(&self, parameters: usize) -> f64 {
        let n = 2.0 * self.samples as f64;
        n * (self.weighted_rss / n).ln() + parameters as f64 * n.ln()
    }
}

/// RMSE and RSS per signal of weighted residuals r (interleaved θm, q).
pub(crate) fn evaluation(r: &DVector<f64>, weights: Signals) -> Evaluation {
    let samples = r.len() / 2;
    let (mut rss_theta, mut rss_q) = (0.0, 0.0);
    for pair in r.as_slice().chunks_exact(2) {
        rss_theta += (pair[0] * weights.theta_m).powi(2);
        rss_q += (pair[1] * weights.q).powi(2);
    }
    let per = |rss: f64| {
        if samples > 0 {
            (rss / samples as f64).sqrt()
        } else {
            0.0
        }
    };
    Evaluation {
        rmse: Signals {
            theta_m: per(rss_theta),
            q: per(rss_q),
        },
        rss: Signals {
            theta_m: rss_theta,
            q: rss_q,
        },
        samples,
        weighted_rss: r.norm_squared(),
    }
}

/// Mean lag-1 autocorrelation of the two interleaved residual signals.
pub(crate) fn lag1_autocorrelation(r: &DVector<f64>) -> f64 {
    let s = r.as_slice();
    let mut total = 0.0;
    for offset in 0..2 {
        let signal: Vec<f64> = s.iter().skip(offset).step_by(2).copied().collect();
        let energy: f64 = signal.iter().map(|v| v * v).sum();
        let lagged: f64 = signal.windows(2).map(|w| w[0] * w[1]).sum();
        total += if energy > 0.0 { lagged / energy } else { 0.0 };
    }
    total / 2.0
}
