//! Where the model and the log disagree: the output error per signal and per operating
//! condition (direction of motion, position, deflection sign, speed), the equation-error
//! residual per equation, and each accepted effect's residual against the signal that
//! reveals it (docs/reference.md §4, "signal it correlates with").

use sinew_actuators::ScrewCableSea;

use crate::fit::{predict, Signals};
use crate::log::BenchLog;
use crate::smoothing::smoothed_derivative;
use crate::windows::Windows;

use super::effects::{EffectKind, Revealing, RevealingResidual, RevealingSignal};
pub use super::localisation::{ConditionBin, Localisation, RevealingPlot};
use super::operating::Operating;
use super::options::DiagnoseOptions;
use super::report::FoundEffect;

/// Per-sample output errors (θm, q) of `model` on all windows (NaN where no window).
fn output_errors(
    model: &ScrewCableSea,
    log: &BenchLog,
    windows: &Windows,
    weights: Signals,
    substeps: usize,
) -> Vec<[f64; 2]> {
    let mut errors = vec![[f64::NAN; 2]; log.len()];
    for trace in predict(model, log, windows, weights, substeps) {
        for (k, theta, q) in trace.samples {
            errors[k] = [theta - log.theta_m[k], q - log.q[k]];
        }
    }
    errors
}

/// The localisation and the revealing plots.
#[allow(clippy::too_many_arguments)]
pub(crate) fn localise(
    log: &BenchLog,
    windows: &Windows,
    nominal: &ScrewCableSea,
    final_model: &ScrewCableSea,
    effects: &[FoundEffect],
    weights: Signals,
    substeps: (usize, usize),
    floor: Signals,
    nominal_rmse: Signals,
    options: &DiagnoseOptions,
) -> (Localisation, Vec<RevealingPlot>) {
    let before = output_errors(nominal, log, windows, weights, substeps.0);
    let after = output_errors(final_model, log, windows, weights, substeps.1);
    let r = nominal.parameters.reduction;
    let positions: Vec<f64> = {
        let mut q: Vec<f64> = log.q.clone();
        q.sort_by(f64::total_cmp);
        (1..4).map(|i| q[i * (q.len() - 1) / 4]).collect()
    };
    let speeds: Vec<f64> = {
        let mut v: Vec<f64> = windows.motor_velocity.iter().map(|v| v.abs()).collect();
        v.sort_by(f64::total_cmp);
        (1..3).map(|i| v[i * (v.len() - 1) / 3]).collect()
    };
    let bin_of = |condition: &str, k: usize| -> usize {
        let v = windows.motor_velocity[k];
        match condition {
            "direction" => usize::from(v > 0.0),
            "position" => positions.iter().filter(|&&p| log.q[k] >= p).count(),
            "deflection_sign" => usize::from(log.theta_m[k] / r - log.q[k] > 0.0),
            _ => speeds.iter().filter(|&&s| v.abs() >= s).count(),
        }
    };
    let label = |condition: &str, bin: usize| -> String {
        // Open-ended outer bins read as one-sided bounds (`q < 0.015 rad`), the inner ones as
        // half-open intervals.
        let range =
            |name: &str, edges: &[f64], unit: &str| match (bin.checked_sub(1), edges.get(bin)) {
                (None, Some(hi)) => format!("{name} < {hi:.3} {unit}"),
                (Some(lo), None) => format!("{name} ≥ {:.3} {unit}", edges[lo]),
                (Some(lo), Some(hi)) => format!("{name} in [{:.3}, {hi:.3}) {unit}", edges[lo]),
                (None, None) => format!("all {name}"),
            };
        match condition {
            "direction" => ["θ̇m ≤ 0", "θ̇m > 0"][bin].to_string(),
            "position" => range("q", &positions, "rad"),
            "deflection_sign" => ["δ ≤ 0", "δ > 0"][bin].to_string(),
            _ => range("|θ̇m|", &speeds, "rad/s"),
        }
    };
    let mut conditions = Vec::new();
    for (condition, bins) in [
        ("direction", 2),
        ("position", 4),
        ("deflection_sign", 2),
        ("speed", 3),
    ] {
        for bin in 0..bins {
            let mut sums = [[0.0f64; 2]; 2];
            let mut count = 0;
            for k in (0..log.len()).filter(|&k| !before[k][0].is_nan() && !after[k][0].is_nan()) {
                if bin_of(condition, k) == bin {
                    count += 1;
                    for s in 0..2 {
                        sums[0][s] += before[k][s] * before[k][s];
                        sums[1][s] += after[k][s] * after[k][s];
                    }
                }
            }
            let rms = |s: [f64; 2]| Signals {
                theta_m: (s[0] / count.max(1) as f64).sqrt(),
                q: (s[1] / count.max(1) as f64).sqrt(),
            };
            conditions.push(ConditionBin {
                condition,
                bin: label(condition, bin),
                samples: count,
                rmse_before: rms(sums[0]),
                rmse_after: rms(sums[1]),
            });
        }
    }

    // Equation error on a decimated stretch (at most ~4000 points).
    let stride = (log.len() / 4000).max(1);
    let points = Operating::new(log, 0..log.len(), options.fit.derivative_half_width, stride);
    // Both sides of each equation through the same filter: the cheaper screening form leaves
    // ~0.65 N·m of load-mode residual on every model.
    let half_width = options.fit.derivative_half_width;
    let eq_before = points.filtered_residuals(nominal, log, half_width);
    let eq_after = points.filtered_residuals(final_model, log, half_width);
    let rms = |r: &[[f64; 2]], j: usize| {
        (r.iter().map(|v| v[j] * v[j]).sum::<f64>() / r.len().max(1) as f64).sqrt()
    };
    let equation_rms_before = [rms(&eq_before, 0), rms(&eq_before, 1)];
    let equation_rms_after = [rms(&eq_after, 0), rms(&eq_after, 1)];
    let drop = |j: usize| 1.0 - equation_rms_after[j] / equation_rms_before[j].max(1e-300);
    let equation = if drop(0).max(drop(1)) < 0.05 {
        "none"
    } else if drop(0) >= drop(1) {
        "motor"
    } else {
        "load"
    };
    let excess = |rmse: f64, floor: f64| rmse / floor.max(1e-300);
    let signal = if excess(nominal_rmse.q, floor.q) >= excess(nominal_rmse.theta_m, floor.theta_m) {
        "q"
    } else {
        "theta_m"
    };

    let current_rate = smoothed_derivative(
        &log.current,
        log.sample_period(),
        options.fit.derivative_half_width,
    );
    let current_rate = &current_rate;
    let states = &points.states;
    let samples = &points.samples;
    let revealing = effects
        .iter()
        .filter_map(|effect| {
            let tau = std::f64::consts::TAU;
            let kind = EffectKind::from_name(effect.name)?;
            let Revealing {
                signal,
                residual,
                x,
                y: shown,
            } = kind.revealing(final_model, nominal);
            let x_of = |i: usize| match x {
                RevealingSignal::MotorPhase(scale) => (states[i][0] * scale).rem_euclid(tau),
                RevealingSignal::MotorVelocity => states[i][1],
                RevealingSignal::JointVelocity => states[i][3],
                RevealingSignal::SpringTorque(k) => (k * (states[i][0] / r - states[i][2])).abs(),
                RevealingSignal::CurrentRate => current_rate[samples[i]],
                RevealingSignal::Deflection => states[i][0] / r - states[i][2],
            };
            let y = |res: &[[f64; 2]], i: usize| match shown {
                RevealingResidual::Motor => res[i][0],
                RevealingResidual::Load => res[i][1],
                RevealingResidual::MotorAgainstMotion => res[i][0] * states[i][1].signum(),
            };
            let collect = |res: &[[f64; 2]]| {
                (0..res.len())
                    .map(|i| (x_of(i), y(res, i)))
                    .collect::<Vec<_>>()
            };
            Some(RevealingPlot {
                effect: effect.name,
                signal,
                residual,
                before: collect(&eq_before),
                after: collect(&eq_after),
            })
        })
        .collect();
    (
        Localisation {
            signal,
            equation,
            equation_rms_before,
            equation_rms_after,
            conditions,
        },
        revealing,
    )
}
