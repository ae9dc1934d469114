//! The first steps of the workflow: the sensors of the log and the nominal fit under the
//! friction law that explains the log best.

use std::collections::BTreeMap;

use sinew_actuators::ScrewCableSea;

use super::candidates;
use super::error::DiagnoseError;
use super::options::DiagnoseOptions;
use crate::fit::{default_free_parameters, evaluate, fit_on_windows, Fit, FitOptions};
use crate::log::BenchLog;
use crate::sensors::SensorModel;
use crate::windows::{WindowSet, Windows};

/// The sensors of the run: each one given in `options`, the others estimated from `log`;
/// with the names of the estimated ones.
pub(super) fn resolve_sensors(
    log: &BenchLog,
    options: &DiagnoseOptions,
) -> (SensorModel, Vec<&'static str>) {
    let estimate = SensorModel::estimate(log);
    let mut estimated = Vec::new();
    let mut pick = |given: Option<u32>, value: u32, name: &'static str| {
        given.unwrap_or_else(|| {
            estimated.push(name);
            value
        })
    };
    let motor_encoder_counts = pick(
        options.motor_encoder_counts,
        estimate.motor_encoder_counts,
        "motor_encoder_counts",
    );
    let joint_encoder_counts = pick(
        options.joint_encoder_counts,
        estimate.joint_encoder_counts,
        "joint_encoder_counts",
    );
    let current_noise = options.current_noise.unwrap_or_else(|| {
        estimated.push("current_noise");
        estimate.current_noise
    });
    (
        SensorModel {
            motor_encoder_counts,
            joint_encoder_counts,
            current_noise,
        },
        estimated,
    )
}

/// The nominal fit under each friction law of `options` (bounded: an unmodelled effect can
/// pull an unbounded fit into a degenerate corner — a motor-side friction ripple drove J_M up
/// ×1e5, making θm ballistic), the best kept: lowest training weighted RSS with the first
/// law's signal weights (laws within [`LAW_TIE`] of it on the short fits are compared on
/// their full fits). Returns it with each law's short-fit cost.
pub(super) fn fit_nominal(
    nominal: &ScrewCableSea,
    fit_log: &BenchLog,
    options: &DiagnoseOptions,
    progress: &dyn Fn(String),
) -> Result<(Fit, BTreeMap<String, f64>), DiagnoseError> {
    let full_log = fit_log;
    let full_windows = Windows::from_options(full_log, &options.fit);
    // With several laws, each gets a short fit on the head of the log (the wrong law does not
    // converge: it would use the whole iteration budget of both passes on all of it), and
    // only the winner is fitted to the end.
    let selecting = options.friction_laws.len() > 1;
    let selection_log = head(full_log, options.law_selection_duration);
    let selection_windows = Windows::from_options(&selection_log, &options.fit);
    let (fit_log, windows) = if selecting
        && selection_windows
            .select(WindowSet::Training)
            .next()
            .is_some()
    {
        (&selection_log, &selection_windows)
    } else {
        (full_log, &full_windows)
    };
    let selection = FitOptions {
        max_iterations: if selecting {
            options
                .law_selection_iterations
                .min(options.fit.max_iterations)
        } else {
            options.fit.max_iterations
        },
        ..options.fit
    };
    let mut costs = BTreeMap::new();
    let mut fitted_laws: Vec<(f64, Fit)> = Vec::new();
    let mut weights = None;
    let mut last_error = None;
    for &law in &options.friction_laws {
        let mut start = *nominal;
        start.friction = law;
        let fitted = match fit_on_windows(
            &start,
            fit_log,
            windows,
            &default_free_parameters(&start),
            &selection,
            Some(&candidates::bounds(&start)),
        ) {
            Ok(f) => f,
            Err(e) => {
                progress(format!("nominal fit with {} friction: {e}", law.name()));
                last_error = Some(e);
                continue;
            }
        };
        let w = *weights.get_or_insert(fitted.report.signal_weights);
        let cost = evaluate(
            &fitted.model,
            fit_log,
            windows,
            WindowSet::Training,
            w,
            fitted.report.substeps,
        )
        .map_or(f64::INFINITY, |e| e.weighted_rss);
        progress(format!(
            "nominal fit with {} friction: training weighted RSS {cost:.4e}",
            law.name()
        ));
        costs.insert(law.name().to_string(), cost);
        fitted_laws.push((cost, fitted));
    }
    fitted_laws.sort_by(|a, b| a.0.total_cmp(&b.0));
    let best_cost = fitted_laws.first().map_or(f64::INFINITY, |(c, _)| *c);
    match (fitted_laws.is_empty(), last_error) {
        (false, _) if selecting => {
            // Every law whose short fit is within LAW_TIE of the best is fitted to the end,
            // and the better full fit is kept (equal weights).
            let mut best: Option<(f64, Fit)> = None;
            let mut full_weights = None;
            for (_, fit) in fitted_laws
                .into_iter()
                .filter(|(c, _)| *c <= LAW_TIE * best_cost)
            {
                let start = ScrewCableSea {
                    friction: fit.model.friction,
                    ..*nominal
                };
                let full = fit_on_windows(
                    &fit.model,
                    full_log,
                    &full_windows,
                    &default_free_parameters(&fit.model),
                    &options.fit,
                    Some(&candidates::bounds(&start)),
                )?;
                let w = *full_weights.get_or_insert(full.report.signal_weights);
                let cost = evaluate(
                    &full.model,
                    full_log,
                    &full_windows,
                    WindowSet::Training,
                    w,
                    full.report.substeps,
                )
                .map_or(f64::INFINITY, |e| e.weighted_rss);
                if best.as_ref().is_none_or(|(c, _)| cost < *c) {
                    best = Some((cost, full));
                }
            }
            // The best short fit is always within the tie: `best` is set.
            best.map(|(_, fit)| (fit, costs))
                .ok_or(DiagnoseError::BadOption {
                    option: "friction_laws",
                    value: 0.0,
                    reason: "must name at least one friction law",
                })
        }
        (false, _) => Ok((fitted_laws.swap_remove(0).1, costs)),
        (true, Some(e)) => Err(DiagnoseError::Fit(e)),
        (true, None) => Err(DiagnoseError::BadOption {
            option: "friction_laws",
            value: 0.0,
            reason: "must name at least one friction law",
        }),
    }
}

/// Short-fit costs within this factor of the best one's do not tell the friction laws apart
/// (–): 8 iterations on 2 s leave a model that absorbs a missing effect far from converged
/// under either law (the independent position-dependent-friction log: 2752 smooth, 2856
/// stick–slip, the smooth sign kept and its model 12× its floor with the effect, the
/// stick–slip one at its floor); such laws are all fitted to the end. The other independent
/// logs separate the laws by ×1.19 or more.
const LAW_TIE: f64 = 1.1;

/// The first `duration` s of `log`.
pub(super) fn head(log: &BenchLog, duration: f64) -> BenchLog {
    let n = ((duration / log.sample_period()).round() as usize).clamp(1, log.len());
    BenchLog {
        t: log.t[..n].to_vec(),
        current: log.current[..n].to_vec(),
        theta_m: log.theta_m[..n].to_vec(),
        q: log.q[..n].to_vec(),
        tau_ext: log.tau_ext.as_ref().map(|c| c[..n].to_vec()),
        source: log.source.clone(),
    }
}
