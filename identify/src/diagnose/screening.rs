//! Equation-error screening of the candidate effects (docs/reference.md §5, "equation error to
//! generate hypotheses, output error to confirm"): the torque residual of each equation at the
//! measured (smoothed) states, regressed on the change an effect makes to that equation. The
//! regression picks each effect's shape parameters from a small grid (harmonic numbers,
//! cogging cycles, Stribeck velocity, backlash width, current-lag time constant) and gives the
//! output-error refit its start values.

use nalgebra::{DMatrix, DVector};
use sinew_actuators::ScrewCableSea;

use crate::log::BenchLog;

use super::effects::EffectKind;
use super::operating::Operating;
use super::options::DiagnoseOptions;
use super::trial::Trial;

/// A candidate with its shape chosen and its start values.
#[derive(Clone, Debug)]
pub(crate) struct Screened {
    /// The model plus the effect at its start values.
    pub model: ScrewCableSea,
    /// Fraction of the weighted equation-error residual the effect's shape explains (–).
    pub explained: f64,
    /// The shape chosen, in words (e.g. `harmonic 2`).
    pub shape: String,
    /// Weighted RSS of the profile fit on the profile windows (–).
    pub profile_cost: f64,
    /// 1 − profile cost / the cost of the current model with only the effect's partners
    /// refitted on the same windows (–).
    pub profile_gain: f64,
}

/// Screens effect `kind` on top of `model`: every trial with its equation-error regression,
/// best first (empty when the effect cannot be built).
pub(crate) fn screen(
    kind: EffectKind,
    model: &ScrewCableSea,
    log: &BenchLog,
    points: &Operating,
    options: &DiagnoseOptions,
) -> Vec<Trial> {
    let base = points.residuals(model, log);
    let n = base.len();
    if n == 0 {
        return Vec::new();
    }
    // Each equation weighted by its residual RMS (they differ by orders of magnitude).
    let rms = |j: usize| (base.iter().map(|r| r[j] * r[j]).sum::<f64>() / n as f64).sqrt();
    let weights = [1.0 / rms(0).max(1e-12), 1.0 / rms(1).max(1e-12)];
    let target = DVector::from_iterator(
        2 * n,
        base.iter()
            .flat_map(|r| [r[0] * weights[0], r[1] * weights[1]]),
    );
    let total = target.norm_squared();
    let (p_m, p_l) = (
        model.parameters.motor_inertia,
        model.parameters.load_inertia,
    );
    let base_acc = points.model_accelerations(model, log);
    let mut out = Vec::new();
    for mut trial in kind.trials(model, options) {
        if trial.columns.is_empty() {
            continue;
        }
        // Column j: the change in each equation's torque that the unit effect makes.
        let mut a = DMatrix::zeros(2 * n, trial.columns.len());
        for (j, with) in trial.columns.iter().enumerate() {
            for (i, (w, b)) in points
                .model_accelerations(with, log)
                .iter()
                .zip(&base_acc)
                .enumerate()
            {
                a[(2 * i, j)] = p_m * (w[0] - b[0]) * weights[0];
                a[(2 * i + 1, j)] = p_l * (w[1] - b[1]) * weights[1];
            }
        }
        let Some(cholesky) = a.tr_mul(&a).cholesky() else {
            continue;
        };
        let coefficients = cholesky.solve(&a.tr_mul(&target));
        trial.explained =
            (total - (&target - &a * &coefficients).norm_squared()) / total.max(f64::MIN_POSITIVE);
        trial.coefficients = coefficients.iter().copied().collect();
        out.push(trial);
    }
    out.sort_by(|a, b| b.explained.total_cmp(&a.explained));
    out
}
