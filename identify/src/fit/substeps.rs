//! The RK4 grid of a fit: sub-steps per sample such that the model's fastest rate stays
//! inside RK4's stability region.

use sinew_actuators::ScrewCableSea;

use crate::log::BenchLog;

/// The longest integration step of a stick–slip fit (s).
pub(crate) const STICK_SLIP_MAX_STEP: f64 = 2.5e-4;

/// RK4 steps per sample period `dt` (s), at least `minimum`, such that the model's fastest
/// rate λ keeps λ·h ≤ 1.4 (RK4 is stable to 2.78 on the real axis; the margin covers the fit
/// moving the parameters). The fastest rates: the smoothed dry friction near zero speed, a
/// viscous slope c·C_f (c the sign sharpness) that with J_M ≈ 1e-5 kg·m² is ~7000 s⁻¹ for
/// the paper preset, steepened by a Stribeck bump; the load mode √(k/J_L) (with the tangent stiffness of a hardening
/// spring); the current lag 1/τ_c.
pub fn stable_substeps(model: &ScrewCableSea, dt: f64, minimum: usize) -> usize {
    let p = &model.parameters;
    // The largest deflection the current limit can hold, i_max·R·μK_T / k.
    let largest_deflection =
        p.current_limit * p.reduction.abs() * p.efficiency * p.torque_constant / p.stiffness;
    substeps_at_deflection(model, dt, minimum, largest_deflection)
}

/// [`stable_substeps`] for simulating `log`: a hardening spring's tangent stiffness is taken
/// at 3 × the largest spring deflection θm/R − q of the log (rad) instead of the one the
/// current limit could hold, which a bench log rarely comes near.
pub fn stable_substeps_for_log(model: &ScrewCableSea, log: &BenchLog, minimum: usize) -> usize {
    let p = &model.parameters;
    let measured = log
        .theta_m
        .iter()
        .zip(&log.q)
        .map(|(m, q)| (m / p.reduction - q).abs())
        .fold(0.0, f64::max);
    let held = p.current_limit * p.reduction.abs() * p.efficiency * p.torque_constant / p.stiffness;
    substeps_at_deflection(
        model,
        log.sample_period(),
        minimum,
        (3.0 * measured).min(held),
    )
}

fn substeps_at_deflection(
    model: &ScrewCableSea,
    dt: f64,
    minimum: usize,
    largest_deflection: f64,
) -> usize {
    let p = &model.parameters;
    let e = &model.effects;
    let mut dry = p.coulomb_friction;
    if let Some(f) = &e.position_dependent_friction {
        dry += f.sin_amplitude.abs() + f.cos_amplitude.abs();
    }
    if let Some(f) = &e.stribeck_friction {
        dry += f.stiction_excess;
    }
    if let Some(f) = &e.load_dependent_friction {
        // At the paper's ~10 N·m spring torques.
        dry += f.coefficient * 10.0 / p.reduction.abs();
    }
    // The Stribeck bump's steepest slope, (F_s − F_c)·√(2/e)/v_s.
    let stribeck_slope = e
        .stribeck_friction
        .map_or(0.0, |f| 0.86 * f.stiction_excess / f.stribeck_velocity);
    // Stick–slip applies dry friction as a bounded impulse after each step: no stiff term.
    let friction_slope = match model.friction {
        sinew_actuators::FrictionLaw::Smooth => p.sign_sharpness * dry + stribeck_slope,
        sinew_actuators::FrictionLaw::StickSlip => 0.0,
    };
    let motor_rate = (p.motor_damping + friction_slope) / p.motor_inertia;
    // The hardening spring's tangent stiffness at the largest deflection.
    let stiffness = p.stiffness
        + e.asymmetric_stiffness
            .map_or(0.0, |a| 0.5 * a.stiffness_difference.abs())
        + e.hardening_spring.map_or(0.0, |h| {
            3.0 * h.cubic_stiffness * largest_deflection.powi(2)
        });
    let coupled =
        stiffness * (1.0 / p.load_inertia + 1.0 / (p.reduction.powi(2) * p.motor_inertia));
    let load_rate = coupled.sqrt() + p.load_damping / p.load_inertia;
    let lag_rate = e.current_lag.map_or(0.0, |l| 1.0 / l.time_constant);
    let rate = motor_rate.max(load_rate).max(lag_rate);
    // Stick–slip decides sticking and break-away once per step: steps of STICK_SLIP_MAX_STEP or less
    // (measured on the independent bench's null log: at 0.5 ms the motor-side parameters
    // moved by up to 2 %, at 0.25 ms by under 0.8 %).
    let minimum = match model.friction {
        sinew_actuators::FrictionLaw::Smooth => minimum.max(1),
        sinew_actuators::FrictionLaw::StickSlip => {
            minimum.max((dt / STICK_SLIP_MAX_STEP).ceil() as usize)
        }
    };
    let needed = (dt * rate / 1.4).ceil();
    if needed.is_finite() {
        (needed as usize).clamp(minimum, 10_000)
    } else {
        minimum
    }
}
