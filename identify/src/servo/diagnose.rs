//! The discrepancy workflow of the servo-pendulum model on real logs: the generic workflow
//! ([`diagnose_model`]) from Coulomb + viscous friction, with the servo's integration
//! sub-step and the pseudo-Huber loss of its fits.

use std::time::Duration;

use super::{ServoPendulum, NOMINAL_PARAMETERS};
use crate::effects::{Balance, EffectKind, EffectSet};
use crate::generic_diagnose::{
    diagnose_model, Diagnosable, ModelDiagnoseError, ModelDiagnoseOptions, ModelDiagnosis,
};
use crate::generic_fit::{GenericFitOptions, Loss};
use crate::model::Parametric;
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

const BALANCES: [Balance; 3] = [
    Balance::FrictionBudget,
    Balance::ActuationTorque,
    Balance::Supply,
];

impl Diagnosable<2, 1> for ServoPendulum {
    fn balances(&self) -> &[Balance] {
        &BALANCES
    }

    fn effect_set(&self) -> &EffectSet {
        self.effect_set_ref()
    }

    fn with_effect(&self, effect: EffectKind) -> Self {
        self.with(effect)
    }

    /// A few starts of the motor constants k_t and the armature (the output-error cost has
    /// local minima there).
    fn nominal_starts(&self) -> Vec<Vec<f64>> {
        let start: Vec<f64> = self.parameters().iter().map(|p| p.start).collect();
        [(0.8, 0.005), (1.6, 0.002), (0.4, 0.01)]
            .into_iter()
            .map(|(kt, armature)| {
                let mut s = start.clone();
                s[0] = kt;
                s[2] = armature;
                s
            })
            .collect()
    }
}

/// Runs the workflow on `logs` (all of them fit the final model; the selection holds logs
/// out by cross-validation).
pub fn diagnose_servo(
    logs: &[SignalLog],
    options: &ServoDiagnoseOptions,
) -> Result<ServoDiagnosis, ModelDiagnoseError> {
    debug_assert_eq!(NOMINAL_PARAMETERS[0].name, "kt");
    debug_assert_eq!(NOMINAL_PARAMETERS[2].name, "armature");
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
