//! A trial of an effect for the screening: one shape of the effect, its unit-amplitude
//! columns for the equation-error regression and the map from the regression's coefficients
//! to a start model.

use sinew_actuators::{Effects, ScrewCableSea};

/// Builds the start model from a trial's coefficients.
pub(crate) type Build = Box<dyn Fn(&[f64]) -> Option<ScrewCableSea>>;

/// One trial of an effect: its shape in words and the effect set at unit amplitude(s) — one
/// model per linear coefficient — with a map from coefficients (in units of the unit
/// amplitude) to the start model.
pub(crate) struct Trial {
    /// The shape in words (e.g. `harmonic 2`).
    pub shape: String,
    /// The model with the effect at unit amplitude, one per linear coefficient.
    pub columns: Vec<ScrewCableSea>,
    /// Builds the start model from the coefficients.
    pub build: Build,
    /// The regression's coefficients (their direction is used, not their size: the smoothed
    /// accelerations are biased near the load mode).
    pub coefficients: Vec<f64>,
    /// Share of the weighted equation error explained (–).
    pub explained: f64,
}

impl Trial {
    /// A trial of shape `shape` (in words) with one model per linear coefficient (the effect
    /// at unit amplitude) and the map from coefficients to the start model.
    pub(crate) fn new(shape: String, columns: Vec<ScrewCableSea>, build: Build) -> Self {
        Self {
            shape,
            columns,
            build,
            coefficients: Vec::new(),
            explained: 0.0,
        }
    }
}

/// `model` with its effects changed by `set`, if the result is valid.
pub(crate) fn with(model: ScrewCableSea, set: &dyn Fn(&mut Effects)) -> Option<ScrewCableSea> {
    let mut effects = model.effects;
    set(&mut effects);
    model.with_effects(effects).ok()
}
