//! What every step of the effect search reads once the nominal model is fitted: the logs,
//! the fits' settings and signal weights, the user's nominal model (the reference of every
//! bound and plausibility rule), and the two measures a model is judged by — its held-out
//! error on the whole log and its own noise floor.

use sinew_actuators::ScrewCableSea;

use super::floor;
use super::options::DiagnoseOptions;
use crate::fit::{evaluate, Evaluation, FitOptions, Signals};
use crate::log::BenchLog;
use crate::sensors::SensorModel;
use crate::windows::{WindowSet, Windows};

/// The fixed inputs of the search.
pub(super) struct Search<'a> {
    /// The whole log (held-out errors and noise floors).
    pub(super) log: &'a BenchLog,
    /// The head of the log the fits use.
    pub(super) fit_log: &'a BenchLog,
    /// The windows of the whole log.
    pub(super) full_windows: &'a Windows,
    /// The settings of every candidate refit: the nominal fit's weights and integration grid,
    /// one pass on the full windows.
    pub(super) fit_options: FitOptions,
    /// The signal weights σ (rad) of every fit and evaluation.
    pub(super) weights: Signals,
    /// The user's start values under the chosen friction law.
    pub(super) nominal: &'a ScrewCableSea,
    /// The sensors of the run (for the noise floors).
    pub(super) sensors: &'a SensorModel,
    /// The workflow's settings.
    pub(super) options: &'a DiagnoseOptions,
}

impl Search<'_> {
    /// `model`'s errors on the held-out windows of the whole log with `substeps` RK4 steps
    /// per sample (`None` when it diverges).
    pub(super) fn heldout(&self, model: &ScrewCableSea, substeps: usize) -> Option<Evaluation> {
        evaluate(
            model,
            self.log,
            self.full_windows,
            WindowSet::Heldout,
            self.weights,
            substeps,
        )
    }

    /// `model`'s own noise floor (rad; zero when it cannot be estimated). The floor belongs
    /// to a model, not to the log: dry friction at the load, say, makes the output error
    /// more sensitive to each window's estimated initial velocities, so the true model of
    /// such a plant sits well above the floor of the nominal one. Each model is judged
    /// against its own.
    pub(super) fn floor(&self, model: &ScrewCableSea, substeps: usize) -> Signals {
        floor::noise_floor(
            model,
            self.log,
            substeps,
            self.weights,
            self.sensors,
            &self.options.fit,
            self.options.seed,
        )
        .unwrap_or(Signals {
            theta_m: 0.0,
            q: 0.0,
        })
    }
}
