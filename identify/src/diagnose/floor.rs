//! The noise floor: the output error a perfect model would leave on this log with these
//! sensors. A synthetic log is simulated open-loop from the fitted model with the logged
//! current and τ_ext as inputs, measured through the log's [`SensorModel`] (encoder
//! quantisation and current noise, estimated from the log unless given); the model is then evaluated on it exactly as on the real
//! log (same windows, initial-state estimation, weights).

use nalgebra::SVector;
use sinew_actuators::ScrewCableSea;

use crate::fit::{evaluate, FitOptions, Signals};
use crate::log::BenchLog;
use crate::noise::Gaussian;
use crate::sensors::SensorModel;
use crate::stepping::{parameter_values, step};
use crate::windows::{WindowSet, Windows};

/// A log with the inputs of `log` and the angles of `model` simulated open-loop from the
/// first sample (under the model's friction law), measured through `sensors` with noise drawn
/// from `seed`.
pub(crate) fn synthetic_log(
    model: &ScrewCableSea,
    log: &BenchLog,
    substeps: usize,
    sensors: &SensorModel,
    seed: u64,
) -> Option<BenchLog> {
    if model.state_dimension() == 5 {
        synthetic::<5>(model, log, substeps, sensors, seed)
    } else {
        synthetic::<4>(model, log, substeps, sensors, seed)
    }
}

fn synthetic<const NX: usize>(
    model: &ScrewCableSea,
    log: &BenchLog,
    substeps: usize,
    sensors: &SensorModel,
    seed: u64,
) -> Option<BenchLog> {
    let h = log.sample_period() / substeps.max(1) as f64;
    let mut noise = Gaussian::new(seed);
    let mut plant = *model;
    let values = parameter_values(model);
    let mut x = SVector::<f64, NX>::zeros();
    x[0] = log.theta_m[0];
    x[2] = log.q[0];
    if NX == 5 {
        x[4] = log.current[0];
    }
    let mut out = BenchLog {
        t: log.t.clone(),
        current: Vec::with_capacity(log.len()),
        theta_m: Vec::with_capacity(log.len()),
        q: Vec::with_capacity(log.len()),
        tau_ext: log.tau_ext.clone(),
        source: log.source.clone(),
    };
    for k in 0..log.len() {
        out.theta_m.push(sensors.motor_angle(x[0]));
        out.q.push(sensors.joint_angle(x[2]));
        out.current
            .push(sensors.current(log.current[k], &mut noise));
        plant.external_torque = log.external_torque(k);
        for _ in 0..substeps.max(1) {
            x = step(&plant, &values, &x, log.current[k], h);
        }
        if !x.iter().all(|v| v.is_finite()) {
            return None;
        }
    }
    Some(out)
}

/// The RMS output error (rad) of `model` on the held-out windows of a synthetic log with the
/// inputs of `log`, at the sensor noise of `options`: what the held-out RMSE of a complete
/// model would be. The same windows as the real held-out error, not all of them: with a gap
/// (backlash) a window whose start leaves the side of the gap ambiguous costs the true model
/// ×2 on its own, and whether the held-out set has one is a property of those windows.
pub(crate) fn noise_floor(
    model: &ScrewCableSea,
    log: &BenchLog,
    substeps: usize,
    weights: Signals,
    sensors: &SensorModel,
    fit: &FitOptions,
    seed: u64,
) -> Option<Signals> {
    // The RMS over a few noise realisations: one alone moves the floor of a model with a gap
    // by ×2 (an ambiguous window or not).
    let (mut theta_m, mut q) = (0.0, 0.0);
    for realisation in 0..REALISATIONS {
        let synthetic = synthetic_log(
            model,
            log,
            substeps,
            sensors,
            seed.wrapping_add(realisation),
        )?;
        let windows = Windows::from_options(&synthetic, fit);
        let rmse = evaluate(
            model,
            &synthetic,
            &windows,
            WindowSet::Heldout,
            weights,
            substeps,
        )?
        .rmse;
        theta_m += rmse.theta_m * rmse.theta_m;
        q += rmse.q * rmse.q;
    }
    let n = REALISATIONS as f64;
    Some(Signals {
        theta_m: (theta_m / n).sqrt(),
        q: (q / n).sqrt(),
    })
}

/// Noise realisations the floor averages.
const REALISATIONS: u64 = 3;
