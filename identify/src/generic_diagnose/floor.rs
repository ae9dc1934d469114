//! The error floors of the verdict: what the outputs' quantisation alone and the inputs'
//! noise alone give a model that is exact.

use super::diagnosable::FittedModel;
use crate::generic_fit::{simulate_with, GenericFitError};
use crate::model::Parametric;
use crate::named_log::SignalLog;
use crate::noise::Gaussian;

/// Noise draws per log of [`input_noise_floor`].
const DRAWS: u64 = 3;

/// The smallest non-zero change of each output over all logs (its encoder's step; 0 when an
/// output never changes by less than 1e-12 or never changes).
pub fn output_steps(logs: &[SignalLog]) -> Vec<f64> {
    let outputs = logs.iter().map(|l| l.y.first().map_or(0, Vec::len)).max();
    let mut steps = vec![f64::INFINITY; outputs.unwrap_or(0)];
    for log in logs {
        for k in 1..log.y.len() {
            for (j, step) in steps.iter_mut().enumerate() {
                let d = (log.y[k][j] - log.y[k - 1][j]).abs();
                if d > 1e-12 && d < *step {
                    *step = d;
                }
            }
        }
    }
    steps
        .into_iter()
        .map(|s| if s.is_finite() { s } else { 0.0 })
        .collect()
}

/// The MAE of rounding: the mean over outputs of a quarter of each one's step.
pub(super) fn quantisation_floor(logs: &[SignalLog]) -> f64 {
    let steps = output_steps(logs);
    steps.iter().map(|s| s / 4.0).sum::<f64>() / steps.len().max(1) as f64
}

/// The mean absolute difference (over logs, samples and outputs) between `fitted` simulated
/// on the logged inputs and on the same inputs with white noise of standard deviation
/// `input_noise[i]` added to input i at every sample (held over the interval, as a drive
/// applies a noisy command): the error an exact model makes when the logged inputs are not
/// those the plant received. Inputs past `input_noise`'s length are noise-free; seeded, so
/// repeatable.
pub(super) fn input_noise_floor<M, const NX: usize, const NY: usize>(
    fitted: &FittedModel<M>,
    logs: &[SignalLog],
    input_noise: &[f64],
) -> Result<f64, GenericFitError>
where
    M: Parametric<NX, NY>,
{
    if input_noise.iter().all(|&s| s <= 0.0) {
        return Ok(0.0);
    }
    let (mut sum, mut count) = (0.0, 0usize);
    for (l, log) in logs.iter().enumerate() {
        let mut clean = Vec::with_capacity(log.t.len());
        simulate_with(&fitted.model, &fitted.theta, log, |_, y| clean.push(*y))?;
        for draw in 0..DRAWS {
            let mut rng = Gaussian::new(0x5EED ^ (l as u64) << 8 ^ draw);
            let mut noisy = log.clone();
            for u in &mut noisy.u {
                for (value, &sigma) in u.iter_mut().zip(input_noise) {
                    if sigma > 0.0 {
                        *value += sigma * rng.sample();
                    }
                }
            }
            simulate_with(&fitted.model, &fitted.theta, &noisy, |k, y| {
                sum += (y - clean[k]).abs().sum();
                count += NY;
            })?;
        }
    }
    Ok(sum / count.max(1) as f64)
}
