//! The noise floor: the output error a perfect model would leave on this log with these
//! sensors. A synthetic log is simulated open-loop from the fitted model with the logged
//! current and τ_ext as inputs, the current measurement noise and the encoder quantisation of
//! the sensor specification added; the model is then evaluated on it exactly as on the real
//! log (same windows, initial-state estimation, weights).

use nalgebra::SVector;
use sinew_actuators::ScrewCableSea;
use sinew_dynamics::{ContinuousDynamics, Integrator, Rk4};

use crate::fit::{evaluate, Signals};
use crate::log::BenchLog;
use crate::noise::Gaussian;
use crate::windows::{WindowSet, Windows};

use super::DiagnoseOptions;

fn quantise(angle: f64, counts: u32) -> f64 {
    if counts == 0 {
        return angle;
    }
    let step = std::f64::consts::TAU / counts as f64;
    (angle / step).round() * step
}

/// A log with the inputs of `log` and the angles of `model` simulated open-loop from the
/// first sample, with the sensor noise of `options` drawn from `seed`.
pub(crate) fn synthetic_log(
    model: &ScrewCableSea,
    log: &BenchLog,
    substeps: usize,
    options: &DiagnoseOptions,
    seed: u64,
) -> Option<BenchLog> {
    if model.state_dimension() == 5 {
        synthetic::<5>(model, log, substeps, options, seed)
    } else {
        synthetic::<4>(model, log, substeps, options, seed)
    }
}

fn synthetic<const NX: usize>(
    model: &ScrewCableSea,
    log: &BenchLog,
    substeps: usize,
    options: &DiagnoseOptions,
    seed: u64,
) -> Option<BenchLog>
where
    ScrewCableSea: ContinuousDynamics<NX, 1>,
{
    let h = log.sample_period() / substeps.max(1) as f64;
    let mut noise = Gaussian::new(seed);
    let mut plant = *model;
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
        out.theta_m
            .push(quantise(x[0], options.motor_encoder_counts));
        out.q.push(quantise(x[2], options.joint_encoder_counts));
        out.current
            .push(log.current[k] + options.current_noise * noise.sample());
        plant.external_torque = log.external_torque(k);
        let u = SVector::from([log.current[k]]);
        for _ in 0..substeps.max(1) {
            x = Rk4.integrate(&plant, &x, &u, h);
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
    options: &DiagnoseOptions,
) -> Option<Signals> {
    // The RMS over a few noise realisations: one alone moves the floor of a model with a gap
    // by ×2 (an ambiguous window or not).
    let (mut theta_m, mut q) = (0.0, 0.0);
    for realisation in 0..REALISATIONS {
        let synthetic = synthetic_log(
            model,
            log,
            substeps,
            options,
            options.seed.wrapping_add(realisation),
        )?;
        let windows = Windows::from_options(&synthetic, &options.fit);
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
