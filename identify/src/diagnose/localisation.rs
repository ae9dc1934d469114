//! What the localisation reports: where the nominal model and the log disagree.

use serde::Serialize;

use crate::evaluation::Signals;

/// The output error of the nominal model under one operating condition.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ConditionBin {
    /// The condition: `direction`, `position`, `deflection_sign` or `speed`.
    pub condition: &'static str,
    /// The bin, in words (e.g. `θ̇m < 0`, `q in [-0.100, 0.020) rad`, `q < -0.100 rad`).
    pub bin: String,
    /// Samples in the bin.
    pub samples: usize,
    /// RMS output error in the bin (rad), nominal model.
    pub rmse_before: Signals,
    /// RMS output error in the bin (rad), final model.
    pub rmse_after: Signals,
}

/// Where the nominal model and the log disagree.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Localisation {
    /// The signal whose output error is furthest above its noise floor: `q` or `theta_m`.
    pub signal: &'static str,
    /// The equation whose torque residual the final model reduced most, relatively: `motor`
    /// (eq. 1a) or `load` (eq. 1b); `none` when neither changed by 5 %.
    pub equation: &'static str,
    /// RMS equation-error torque residual [motor (N·m at the motor), load (N·m at the joint)]
    /// of the nominal model, both sides of each equation through the same derivative filter.
    pub equation_rms_before: [f64; 2],
    /// The same for the final model (N·m).
    pub equation_rms_after: [f64; 2],
    /// Output error by operating condition.
    pub conditions: Vec<ConditionBin>,
}

/// An accepted effect's equation-error residual against the signal that reveals it.
#[derive(Clone, Debug, PartialEq)]
pub struct RevealingPlot {
    /// The effect.
    pub effect: &'static str,
    /// The revealing signal with its unit (the x axis).
    pub signal: &'static str,
    /// The residual plotted, with its unit (the y axis).
    pub residual: &'static str,
    /// (signal, residual) of the nominal model.
    pub before: Vec<(f64, f64)>,
    /// (signal, residual) of the final model.
    pub after: Vec<(f64, f64)>,
}
