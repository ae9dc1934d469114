//! The eq.-(1)-level parameters of the independent bench's plant, and those of its sweep.

/// Eq.-(1)-level parameters of the plant (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantParameters {
    /// J_M (kg·m²).
    pub motor_inertia: f64,
    /// J_L (kg·m²).
    pub load_inertia: f64,
    /// Cable stiffness k at the joint (N·m/rad).
    pub stiffness: f64,
    /// Transmission ratio R (–).
    pub reduction: f64,
    /// d_M (N·m·s/rad).
    pub motor_damping: f64,
    /// d_L (N·m·s/rad).
    pub load_damping: f64,
    /// Motor-side dry friction C_f (N·m).
    pub coulomb_friction: f64,
    /// μ·K_T (N·m/A).
    pub torque_gain: f64,
    /// |i| ≤ this (A).
    pub current_limit: f64,
}

impl PlantParameters {
    /// The plant of the sweep ([`BenchCase::truth`](super::BenchCase::truth)).
    pub fn sweep_truth() -> Self {
        Self {
            motor_inertia: 1.55e-5,
            load_inertia: 7.6e-4,
            stiffness: 640.0,
            reduction: 96.1,
            motor_damping: 2.6e-3,
            load_damping: 0.31,
            coulomb_friction: 0.09,
            torque_gain: 0.05,
            current_limit: 10.0,
        }
    }
}
