//! What one evaluation of the output-error problem leaves for the next at the same point.
//! Levenberg–Marquardt evaluates the residuals at a trial point and, when it accepts the
//! step, their Jacobian at that same point; each window's initial velocities (several
//! Gauss–Newton simulations) are the same both times, and so are the residuals and the
//! Jacobian that the end of one pass, the start of the next and the fit's final uncertainty
//! ask for at the same point. Kept here, they are computed once; and the trial points near
//! the current one start their windows' Gauss–Newton iterations from its starts.

use nalgebra::{DMatrix, DVector};

use crate::evaluation::Signals;
use crate::windows::WindowSet;

/// A window's initial state re-estimated for a model: its weighted residuals, their Jacobian
/// in the free initial states, and the state (the first `NX` of five entries).
#[derive(Clone, Debug)]
pub(crate) struct WindowStart {
    pub(crate) residuals: DVector<f64>,
    pub(crate) state_jacobian: DMatrix<f64>,
    pub(crate) state: [f64; 5],
}

/// Where an evaluation was made: the point φ, the windows and the signal weights σ (rad).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct EvaluationPoint {
    pub(crate) phi: DVector<f64>,
    pub(crate) set: WindowSet,
    pub(crate) weights: Signals,
}

/// The last window starts and the last Jacobian of one problem (one model structure, log,
/// window set and integration grid: a `Reuse` must not be shared between problems).
#[derive(Debug, Default)]
pub(crate) struct Reuse {
    /// Every window's start at the last point evaluated without a stored start.
    pub(crate) starts: Option<(EvaluationPoint, Vec<WindowStart>)>,
    /// The residuals and their Jacobian at the last point a Jacobian was asked for.
    pub(crate) jacobian: Option<(EvaluationPoint, DVector<f64>, DMatrix<f64>)>,
    /// The window starts at that point: where those of nearby points start from.
    pub(crate) anchor: Option<(EvaluationPoint, Vec<WindowStart>)>,
}

/// Where a problem's window starts come from.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Starts<'a> {
    /// Estimated from the smoothed measurement.
    Estimate,
    /// Known: estimated at this very point.
    Known(&'a [WindowStart]),
    /// Estimated from these, found at a nearby point (the same windows and weights).
    Near(&'a [WindowStart]),
}

impl Reuse {
    /// The window starts stored for `at`, if any.
    pub(crate) fn starts_at(&self, at: &EvaluationPoint) -> Option<&[WindowStart]> {
        self.starts
            .as_ref()
            .filter(|(point, _)| point == at)
            .map(|(_, starts)| starts.as_slice())
    }

    /// The starts at the last Jacobian's point if it had the windows and weights of `at`.
    pub(crate) fn anchor_for(&self, at: &EvaluationPoint) -> Option<&[WindowStart]> {
        self.anchor
            .as_ref()
            .filter(|(point, _)| point.set == at.set && point.weights == at.weights)
            .map(|(_, starts)| starts.as_slice())
    }

    /// The residuals and Jacobian stored for `at`, if any.
    pub(crate) fn jacobian_at(
        &self,
        at: &EvaluationPoint,
    ) -> Option<(&DVector<f64>, &DMatrix<f64>)> {
        self.jacobian
            .as_ref()
            .filter(|(point, _, _)| point == at)
            .map(|(_, r, j)| (r, j))
    }
}
