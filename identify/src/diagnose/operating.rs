//! The measured operating points of a log (states and accelerations smoothed by
//! Savitzky–Golay) and the equation error of a model at them: the torque residual of each of
//! eq. (1)'s two equations, plain (for the screening) or with both sides through the same
//! filter (for localisation and figures).

use nalgebra::SVector;
use sinew_actuators::ScrewCableSea;
use sinew_dynamics::ContinuousDynamics;

use crate::log::BenchLog;
use crate::smoothing::smoothed_derivative;

/// The measured operating points of a stretch of log, every `stride`-th sample.
pub(crate) struct Operating {
    /// [θm, θ̇m, q, q̇, i] (rad, rad/s, rad, rad/s, A).
    pub states: Vec<[f64; 5]>,
    /// Smoothed θ̈m and q̈ (rad/s²).
    pub accelerations: Vec<[f64; 2]>,
    /// τ_ext (N·m).
    pub external: Vec<f64>,
    /// Log sample index of each point.
    pub samples: Vec<usize>,
}

impl Operating {
    /// Operating points of samples `range` of `log` (velocities and accelerations by
    /// Savitzky–Golay over 2·`half_width` + 1 samples).
    pub(crate) fn new(
        log: &BenchLog,
        range: std::ops::Range<usize>,
        half_width: usize,
        stride: usize,
    ) -> Self {
        let dt = log.sample_period();
        let motor_velocity = smoothed_derivative(&log.theta_m, dt, half_width);
        let joint_velocity = smoothed_derivative(&log.q, dt, half_width);
        let motor_acceleration = smoothed_derivative(&motor_velocity, dt, half_width);
        let joint_acceleration = smoothed_derivative(&joint_velocity, dt, half_width);
        // Skip the ends, where the smoothing is one-sided.
        let margin = 2 * half_width + 1;
        let start = range.start.max(margin);
        let end = range.end.min(log.len().saturating_sub(margin));
        let mut points = Self {
            states: Vec::new(),
            accelerations: Vec::new(),
            external: Vec::new(),
            samples: Vec::new(),
        };
        for k in (start..end).step_by(stride.max(1)) {
            points.states.push([
                log.theta_m[k],
                motor_velocity[k],
                log.q[k],
                joint_velocity[k],
                log.current[k],
            ]);
            points
                .accelerations
                .push([motor_acceleration[k], joint_acceleration[k]]);
            points.external.push(log.external_torque(k));
            points.samples.push(k);
        }
        points
    }

    /// The torque residuals [J_M(θ̈m − f_m), J_L(q̈ − f_L)] (N·m) of `model` at every point;
    /// with a current lag, the current state is the logged current filtered by its τ_c.
    pub(crate) fn residuals(&self, model: &ScrewCableSea, log: &BenchLog) -> Vec<[f64; 2]> {
        let accelerations = self.model_accelerations(model, log);
        let p = &model.parameters;
        self.accelerations
            .iter()
            .zip(accelerations)
            .map(|(measured, model)| {
                [
                    p.motor_inertia * (measured[0] - model[0]),
                    p.load_inertia * (measured[1] - model[1]),
                ]
            })
            .collect()
    }

    /// The torque residuals [J_M(θ̈m − f_m), J_L(q̈ − f_L)] (N·m) of `model` at every point
    /// with both sides through the same filter: the measured angles through the
    /// Savitzky–Golay slope of the slope (as in [`Operating::new`]), the model's accelerations
    /// — at central-difference velocities — through the kernel that this filter applies to an
    /// acceleration. [`Operating::residuals`] puts smoothed velocities into the model instead,
    /// which passes the 130 Hz load mode attenuated differently on the two sides (the 9-sample
    /// slope keeps 17 % of it, the slope of the slope 3 %): ~0.65 N·m of load residual on
    /// every model, which buries every load-side effect. For localisation and figures; the
    /// screening keeps the cheaper form (its candidates' shapes only need to correlate).
    pub(crate) fn filtered_residuals(
        &self,
        model: &ScrewCableSea,
        log: &BenchLog,
        half_width: usize,
    ) -> Vec<[f64; 2]> {
        let n = log.len();
        let dt = log.sample_period();
        let m = half_width.max(1) as isize;
        // The slope kernel d_j = j/(dt·Σj²), j = −m..m, and the slope of the slope c = d ∗ d.
        let sum_squares = (m * (m + 1) * (2 * m + 1)) as f64 / 3.0;
        let slope: Vec<f64> = (-m..=m).map(|j| j as f64 / (dt * sum_squares)).collect();
        let mut curvature = vec![0.0; (4 * m + 1) as usize];
        for (a, da) in slope.iter().enumerate() {
            for (b, db) in slope.iter().enumerate() {
                curvature[a + b] += da * db;
            }
        }
        // Summation by parts: Σ c_k y_{t+k} = Σ b_j (y_{t+j+1} − 2y_{t+j} + y_{t+j−1}) with b the
        // double running sum of c; the second difference is dt² times the acceleration, so b·dt²
        // is the kernel the measured side applies to an acceleration (it sums to 1).
        let mut acceleration_kernel = vec![0.0; curvature.len()];
        let (mut running, mut double) = (0.0, 0.0);
        for (k, c) in curvature.iter().enumerate().take(curvature.len() - 1) {
            running += c;
            double += running;
            acceleration_kernel[k + 1] = double * dt * dt;
        }
        // Model accelerations at every sample, at fourth-order central-difference velocities
        // (at the 130 Hz load mode the three-point one is 11 % low, and J_L's damping is
        // large: 0.03 N·m of load residual); the bare three-point one within two samples of
        // an end.
        let central = |y: &[f64], k: usize| {
            if k >= 2 && k + 2 < n {
                (8.0 * (y[k + 1] - y[k - 1]) - (y[k + 2] - y[k - 2])) / (12.0 * dt)
            } else {
                let (lo, hi) = (k.saturating_sub(1), (k + 1).min(n - 1));
                (y[hi] - y[lo]) / (dt * (hi - lo).max(1) as f64)
            }
        };
        let lagged = model
            .effects
            .current_lag
            .map(|lag| lagged_current(log, lag.time_constant));
        let mut plant = *model;
        // A second difference is dt² times the acceleration averaged over a triangle of ±dt:
        // (a_{k−1} + 10·a_k + a_{k+1})/12 for the smooth state-driven part (Numerov; at the
        // 130 Hz load mode the bare a_k would be 5 % off), and for the inputs, held over each
        // sample period, the mean of the one of [k−1, k) and the one of [k, k+1). The inputs
        // enter eq. (1) and every effect additively, so the two parts separate.
        let held = |y: &dyn Fn(usize) -> f64, k: usize| 0.5 * (y(k.saturating_sub(1)) + y(k));
        let command = |k: usize| log.current[k];
        let external = |k: usize| log.external_torque(k);
        let split: Vec<([f64; 2], [f64; 2])> = (0..n)
            .map(|k| {
                // A lagged current is a state, continuous: its value at the sample.
                let current = lagged.as_ref().map_or(0.0, |i| i[k]);
                let x = SVector::<f64, 5>::from([
                    log.theta_m[k],
                    central(&log.theta_m, k),
                    log.q[k],
                    central(&log.q, k),
                    current,
                ]);
                let mut at = |external: f64, command: f64| {
                    plant.external_torque = external;
                    let mut x = x;
                    if lagged.is_none() {
                        x[4] = command;
                    }
                    let d: SVector<f64, 5> = plant.derivative(&x, &SVector::from([command]));
                    [d[1], d[3]]
                };
                let state_driven = at(0.0, 0.0);
                let total = at(held(&external, k), held(&command, k));
                (
                    state_driven,
                    [total[0] - state_driven[0], total[1] - state_driven[1]],
                )
            })
            .collect();
        let accelerations: Vec<[f64; 2]> = (0..n)
            .map(|k| {
                let (before, after) = (k.saturating_sub(1), (k + 1).min(n - 1));
                let mut a = [0.0; 2];
                for (j, slot) in a.iter_mut().enumerate() {
                    *slot = (split[before].0[j] + 10.0 * split[k].0[j] + split[after].0[j]) / 12.0
                        + split[k].1[j];
                }
                a
            })
            .collect();
        let p = &model.parameters;
        let reach = 2 * m;
        self.samples
            .iter()
            .map(|&t| {
                let mut measured = [0.0; 2];
                let mut filtered = [0.0; 2];
                for (i, (c, b)) in curvature.iter().zip(&acceleration_kernel).enumerate() {
                    // Operating points keep 2·half_width + 1 samples from the ends.
                    let k = (t as isize + i as isize - reach).clamp(0, n as isize - 1) as usize;
                    measured[0] += c * log.theta_m[k];
                    measured[1] += c * log.q[k];
                    filtered[0] += b * accelerations[k][0];
                    filtered[1] += b * accelerations[k][1];
                }
                [
                    p.motor_inertia * (measured[0] - filtered[0]),
                    p.load_inertia * (measured[1] - filtered[1]),
                ]
            })
            .collect()
    }

    /// The model's accelerations (rad/s²) at every point.
    pub(crate) fn model_accelerations(
        &self,
        model: &ScrewCableSea,
        log: &BenchLog,
    ) -> Vec<[f64; 2]> {
        let lagged = model
            .effects
            .current_lag
            .map(|lag| lagged_current(log, lag.time_constant));
        let mut plant = *model;
        self.states
            .iter()
            .zip(&self.external)
            .zip(&self.samples)
            .map(|((x, &tau), &k)| {
                plant.external_torque = tau;
                let mut x5 = SVector::<f64, 5>::from(*x);
                if let Some(i) = &lagged {
                    x5[4] = i[k];
                }
                let d: SVector<f64, 5> = plant.derivative(&x5, &SVector::from([x[4]]));
                [d[1], d[3]]
            })
            .collect()
    }
}

/// The logged current through a first-order lag of `time_constant` s (exact discretisation,
/// the current held over each sample).
pub(crate) fn lagged_current(log: &BenchLog, time_constant: f64) -> Vec<f64> {
    let a = (-log.sample_period() / time_constant).exp();
    let mut state = log.current.first().copied().unwrap_or(0.0);
    log.current
        .iter()
        .map(|&u| {
            let now = state;
            state = a * state + (1.0 - a) * u;
            now
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::{simulate_bench, BenchConfig};
    use sinew_actuators::effects::LoadCoulombFriction;
    use sinew_actuators::Effects;

    fn rms(residuals: &[[f64; 2]], j: usize) -> f64 {
        (residuals.iter().map(|r| r[j] * r[j]).sum::<f64>() / residuals.len() as f64).sqrt()
    }

    fn clean_log(model: &ScrewCableSea) -> BenchLog {
        simulate_bench(
            model,
            &BenchConfig {
                duration: 1.0,
                motor_encoder_counts: 0,
                joint_encoder_counts: 0,
                current_noise: 0.0,
                ..BenchConfig::default()
            },
        )
        .unwrap()
    }

    /// On a clean log of eq. (1) itself, the equations hold: the filtered residuals vanish up
    /// to the discretisation, where the smoothed velocities of the cheaper form leave the load
    /// mode's inertia and damping terms behind.
    #[test]
    fn the_true_model_satisfies_its_filtered_equations() {
        let truth = ScrewCableSea::paper();
        let log = clean_log(&truth);
        let points = Operating::new(&log, 0..log.len(), 4, 1);
        let smoothed = points.residuals(&truth, &log);
        let filtered = points.filtered_residuals(&truth, &log, 4);
        assert!(rms(&smoothed, 1) > 0.1, "{:.3e} N·m", rms(&smoothed, 1));
        assert!(
            rms(&filtered, 1) < 1e-3,
            "load {:.3e} N·m",
            rms(&filtered, 1)
        );
        assert!(
            rms(&filtered, 0) < 1e-4,
            "motor {:.3e} N·m",
            rms(&filtered, 0)
        );
    }

    /// A missing load Coulomb friction of 0.3 N·m stands out of the filtered load residual
    /// (the bench's 2–300 Hz excitation reverses q̇ quickly, and the 17-sample filter averages
    /// the reversals: about half of it remains), and the model that has it explains most of
    /// it: a fifth is left, from the friction's reversals within a sample (the load-side sign
    /// is 96 s/rad sharp), which evaluating the model at the samples cannot resolve.
    #[test]
    fn a_missing_load_friction_stands_out_and_the_model_with_it_explains_it() {
        let truth = ScrewCableSea::paper()
            .with_effects(Effects {
                load_coulomb_friction: Some(LoadCoulombFriction { coulomb: 0.3 }),
                ..Effects::default()
            })
            .unwrap();
        let log = clean_log(&truth);
        let points = Operating::new(&log, 0..log.len(), 4, 1);
        let missing = rms(
            &points.filtered_residuals(&ScrewCableSea::paper(), &log, 4),
            1,
        );
        let with = rms(&points.filtered_residuals(&truth, &log, 4), 1);
        assert!((0.1..0.3).contains(&missing), "{missing:.3e} N·m");
        assert!(with < 0.3 * missing, "{with:.3e} of {missing:.3e} N·m left");
    }
}
