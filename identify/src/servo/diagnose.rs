//! The discrepancy workflow of the servo-pendulum model on real logs: the generic workflow
//! ([`diagnose_model`]) from Coulomb + viscous friction, with the servo's integration
//! sub-step and the pseudo-Huber loss of its fits.

use std::time::Duration;

use super::ServoPendulum;
use crate::effects::EffectKind;
use crate::generic_diagnose::{
    diagnose_model, ModelDiagnoseError, ModelDiagnoseOptions, ModelDiagnosis,
};
use crate::generic_fit::{GenericFitOptions, Loss};
use crate::named_log::SignalLog;

/// Options of [`diagnose_servo`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServoDiagnoseOptions {
    /// The fits' options (default: the pseudo-Huber loss with δ = 10 mrad, so the fits
    /// minimise about the mean absolute error the logs are scored with).
    pub fit: GenericFitOptions,
    /// Cross-validation folds by log (log i is held out in fold i mod folds); at least 2.
    pub folds: usize,
    /// Relative decrease of the held-out mean MAE an effect must bring to be kept.
    pub min_gain: f64,
    /// Starts of each candidate's fit per parameter of the new effect (see
    /// [`ModelDiagnoseOptions::starts_per_parameter`]): the output-error cost of a stick–slip
    /// model has local minima.
    pub starts_per_parameter: usize,
    /// Longest integration sub-step inside each logged interval (`None`: one step per
    /// interval). Stick–slip resolved over the 3–6 ms of a servo's log misplaces the
    /// instants the joint sticks and slips.
    pub max_substep: Option<Duration>,
    /// The effects tried, in this order (default: the whole library; the servo takes those
    /// entering the friction budget, the motor torque and the supply).
    pub library: &'static [EffectKind],
}

impl Default for ServoDiagnoseOptions {
    fn default() -> Self {
        Self {
            fit: GenericFitOptions {
                loss: Loss::PseudoHuber { delta: 0.01 },
                ..GenericFitOptions::default()
            },
            folds: 3,
            min_gain: 0.03,
            starts_per_parameter: 1,
            max_substep: Some(Duration::from_millis(1)),
            library: &EffectKind::ALL,
        }
    }
}

/// What [`diagnose_servo`] found.
pub type ServoDiagnosis = ModelDiagnosis<ServoPendulum>;

/// Runs the workflow on `logs` (all of them fit the final model; the selection holds logs
/// out by cross-validation).
pub fn diagnose_servo(
    logs: &[SignalLog],
    options: &ServoDiagnoseOptions,
) -> Result<ServoDiagnosis, ModelDiagnoseError> {
    let nominal = ServoPendulum::nominal().with_max_substep(options.max_substep);
    diagnose_model(
        &nominal,
        logs,
        &ModelDiagnoseOptions {
            fit: options.fit,
            folds: options.folds,
            min_gain: options.min_gain,
            starts_per_parameter: options.starts_per_parameter,
            library: options.library,
            ..ModelDiagnoseOptions::default()
        },
    )
}
