//! The torque-bandwidth analysis against independent truths: the controller's gain equals the
//! discrete algebraic Riccati equation solved here by fixed-point iteration, the closed loop
//! simulated in the time domain at the reported −3 dB frequency attenuates a sinusoid by 1/√2,
//! and a constant reference is tracked exactly.

use std::f64::consts::PI;

use nalgebra::{Matrix2, RowVector2, Vector2};
use sinew::actuators::{ScrewCableSea, StiffSea};
use sinew_cli::analysis::{
    bandwidth_hz, locked_torque_plant, lqr_torque_controller, TorqueController, TorquePlant,
};

const DT: f64 = 1e-4;

fn plants() -> Vec<(&'static str, TorquePlant)> {
    let mut screw = ScrewCableSea::paper();
    screw.parameters.coulomb_friction = 0.0;
    let mut stiff = StiffSea::preset();
    stiff.parameters.coulomb_friction = 0.0;
    vec![
        (
            "screw_cable",
            locked_torque_plant(screw, screw.spring_torque_row(), DT),
        ),
        (
            "stiff_sea",
            locked_torque_plant(stiff, stiff.spring_torque_row(), DT),
        ),
    ]
}

/// Stationary LQR gain by iterating the Riccati map to its fixed point.
fn dare_gain(plant: &TorquePlant, torque_weight: f64, current_weight: f64) -> RowVector2<f64> {
    let q: Matrix2<f64> = plant.c * plant.c.transpose() * (2.0 * torque_weight);
    let r = 2.0 * current_weight;
    let (a, b) = (plant.a, plant.b);
    let mut p = q;
    for _ in 0..200_000 {
        let s = r + (b.transpose() * p * b)[0];
        let k = (b.transpose() * p * a) / s;
        let next = q + a.transpose() * p * a - (a.transpose() * p * b) * k;
        let converged = (next - p).amax() <= 1e-13 * p.amax();
        p = (next + next.transpose()) * 0.5;
        if converged {
            break;
        }
    }
    let s = r + (b.transpose() * p * b)[0];
    -(b.transpose() * p * a) / s
}

/// Amplitude of τ_s over the last two periods of a simulated sinusoidal reference.
fn simulated_gain(plant: &TorquePlant, controller: &TorqueController, f_hz: f64) -> f64 {
    let a_cl = plant.a + plant.b * controller.gain;
    let steps_per_period = (1.0 / (f_hz * DT)).round() as usize;
    let settle = (2.0 / DT) as usize; // 2 s of transient
    let total = settle + 2 * steps_per_period;
    let mut x = Vector2::zeros();
    let mut peak: f64 = 0.0;
    for k in 0..total {
        let reference = (2.0 * PI * f_hz * k as f64 * DT).sin();
        if k >= settle {
            peak = peak.max(plant.c.dot(&x).abs());
        }
        x = a_cl * x + plant.b * (controller.reference_gain * reference);
    }
    peak
}

#[test]
fn controller_gain_is_the_stationary_riccati_gain() {
    for (name, plant) in plants() {
        let (wt, wi) = (1e-3, 1e-4);
        let controller = lqr_torque_controller(&plant, wt, wi, 2.0).unwrap();
        let reference = dare_gain(&plant, wt, wi);
        let error = (controller.gain - reference).amax() / reference.amax();
        assert!(
            error < 1e-6,
            "{name}: K = {} vs DARE {}",
            controller.gain,
            reference
        );
    }
}

#[test]
fn simulated_sinusoid_at_the_bandwidth_is_attenuated_by_one_over_root_two() {
    let frequencies: Vec<f64> = (0..=400)
        .map(|i| 10f64.powf(-1.0 + 4.0 * i as f64 / 400.0))
        .collect();
    let mut bandwidths = Vec::new();
    for (name, plant) in plants() {
        let controller = lqr_torque_controller(&plant, 1e-3, 1e-4, 2.0).unwrap();
        let f_bw = bandwidth_hz(&plant, &controller, &frequencies).expect("a finite bandwidth");
        let gain = simulated_gain(&plant, &controller, f_bw);
        assert!(
            (gain - 0.5f64.sqrt()).abs() < 0.01,
            "{name}: |T({f_bw:.2} Hz)| simulated = {gain}"
        );
        // A constant reference is tracked exactly (unit DC gain).
        let a_cl = plant.a + plant.b * controller.gain;
        let mut x = Vector2::zeros();
        for _ in 0..(5.0 / DT) as usize {
            x = a_cl * x + plant.b * controller.reference_gain;
        }
        assert!(
            (plant.c.dot(&x) - 1.0).abs() < 1e-6,
            "{name}: τ_s(∞) = {}",
            plant.c.dot(&x)
        );
        bandwidths.push(f_bw);
    }
    // Same weights: the stiffer, faster-resonating SEA tracks torque over a wider band.
    assert!(bandwidths[1] > bandwidths[0], "{bandwidths:?}");
}
