//! Output-error simulation of a [`Parametric`] model over a [`SignalLog`]: from the state at
//! the first sample, driven by the logged inputs and disturbances held over each (irregular)
//! sampling interval.

use nalgebra::SVector;
use sinew_dynamics::Scalar;

use super::error::GenericFitError;
use crate::model::{Parametric, SignalRole};
use crate::named_log::SignalLog;

/// Checks that `log` fits `model`: at least two samples, increasing finite times, at every
/// sample as many finite inputs and disturbances as the model reads and `NY` finite outputs,
/// one value per constant; and `theta` has one value per parameter.
fn check_log<M, const NX: usize, const NY: usize>(
    model: &M,
    parameters: usize,
    log: &SignalLog,
) -> Result<(), GenericFitError>
where
    M: Parametric<NX, NY>,
{
    let expected = model.parameters().len();
    if parameters != expected {
        return Err(GenericFitError::ParameterCount {
            expected,
            found: parameters,
        });
    }
    let bad = |reason: String| GenericFitError::BadLog {
        file: log.file.clone(),
        reason,
    };
    let names = |output: bool| -> Vec<&str> {
        model
            .signals()
            .iter()
            .filter(|s| (s.role == SignalRole::Output) == output)
            .map(|s| s.name)
            .collect()
    };
    let (driving, measured) = (names(false), names(true));
    let n = log.t.len();
    if n < 2 {
        return Err(bad(format!("{n} samples, at least 2 are needed")));
    }
    if log.u.len() != n || log.y.len() != n {
        return Err(bad(format!(
            "{n} times but {} input and {} output samples",
            log.u.len(),
            log.y.len()
        )));
    }
    let constants = model.constants();
    if log.constants.len() != constants.len() {
        let keys: Vec<&str> = constants.iter().map(|c| c.key).collect();
        return Err(bad(format!(
            "{} constants, the model `{}` reads {} ({})",
            log.constants.len(),
            model.name(),
            keys.len(),
            keys.join(", ")
        )));
    }
    if let Some((c, v)) = constants
        .iter()
        .zip(&log.constants)
        .find(|(_, v)| !v.is_finite())
    {
        return Err(bad(format!("constant `{}` = {v}", c.key)));
    }
    for k in 0..n {
        let t = log.t[k];
        if !t.is_finite() || (k > 0 && t <= log.t[k - 1]) {
            return Err(bad(format!(
                "sample {k}: t = {t} s does not follow {} s",
                if k > 0 { log.t[k - 1] } else { f64::NAN }
            )));
        }
        for (values, signals) in [(&log.u[k], &driving), (&log.y[k], &measured)] {
            if values.len() != signals.len() {
                return Err(bad(format!(
                    "sample {k} (t = {t} s): {} values for the signals {}",
                    values.len(),
                    signals.join(", ")
                )));
            }
            if let Some((name, v)) = signals.iter().zip(values).find(|(_, v)| !v.is_finite()) {
                return Err(bad(format!("sample {k} (t = {t} s): `{name}` = {v}")));
            }
        }
    }
    Ok(())
}

/// Simulates `log` with parameters `theta`, calling `visit(k, y_k)` for every sample k ≥ 0.
///
/// Errors: [`GenericFitError::BadLog`] when the log does not fit the model (see the
/// checks of the module), [`GenericFitError::ParameterCount`], and
/// [`GenericFitError::Diverged`] at the first non-finite state.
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
    check_log(model, theta.len(), log)?;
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
