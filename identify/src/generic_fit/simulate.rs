//! Output-error simulation of a [`Parametric`] model over a [`SignalLog`]: from the state at
//! the first sample, driven by the logged inputs and disturbances held over each (irregular)
//! sampling interval.

use nalgebra::SVector;
use sinew_dynamics::Scalar;

use super::error::GenericFitError;
use crate::model::Parametric;
use crate::named_log::SignalLog;

/// Simulates `log` with parameters `theta`, calling `visit(k, y_k)` for every sample k ≥ 0.
pub fn simulate_with<M, S, const NX: usize, const NY: usize>(
    model: &M,
    theta: &[S],
    log: &SignalLog,
    mut visit: impl FnMut(usize, &SVector<S, NY>),
) -> Result<(), GenericFitError>
where
    M: Parametric<NX, NY>,
    S: Scalar,
{
    let x0 = model.initial_state(&log.constants, &log.y[0], &log.u[0]);
    let mut x: SVector<S, NX> = x0.map(S::from);
    visit(0, &model.output(&x));
    for k in 1..log.t.len() {
        let dt = log.t[k] - log.t[k - 1];
        x = model.step(theta, &log.constants, &x, &log.u[k - 1], dt);
        if x.iter().any(|v| !v.re().is_finite()) {
            return Err(GenericFitError::Diverged {
                file: log.file.clone(),
                t: log.t[k],
            });
        }
        visit(k, &model.output(&x));
    }
    Ok(())
}

/// The simulated outputs of a log, one vector per sample.
pub fn simulate<M, const NX: usize, const NY: usize>(
    model: &M,
    theta: &[f64],
    log: &SignalLog,
) -> Result<Vec<SVector<f64, NY>>, GenericFitError>
where
    M: Parametric<NX, NY>,
{
    let mut out = Vec::with_capacity(log.t.len());
    simulate_with(model, theta, log, |_, y| out.push(*y))?;
    Ok(out)
}
