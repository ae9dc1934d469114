//! What the two-rate set-up needs of a two-mass SEA, and its Kalman filter.

use nalgebra::SVector;
use sinew_actuators::{ScrewCableSea, StiffSea};
use sinew_dynamics::ContinuousDynamics;

use super::bias::{biased_screw_cable, biased_stiff_sea, Bias};
use crate::{sim_estimator, Estimator, EstimatorError, ExternalTorqueInput, SimConfig};

/// The two-mass SEAs (x = \[θm, ωm, q, q̇\], u = \[i\]) the examples run side by side: what a
/// two-rate run needs of each, so that its set-up is written once, generically.
pub trait TwoMassSea:
    ContinuousDynamics<4, 1> + ExternalTorqueInput + Copy + Send + 'static
{
    /// The actuator's preset (the paper's values for the screw-cable SEA).
    fn preset_model() -> Self;
    /// `self` with its identified parameters biased by the next factors of `bias`.
    fn biased(&self, bias: &mut Bias) -> Self;
    /// The estimator's linear model: Coulomb friction removed (it enters as process noise).
    fn linear(&self) -> Self;
    /// The spring torque k(θm/R − q) (N·m) as a row on the state.
    fn torque_row(&self) -> SVector<f64, 4>;
    /// The design facts controllers are sized with.
    fn design(&self) -> Design;
}

/// Design facts of a two-mass SEA the examples size their controllers with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Design {
    /// Reduction R (–).
    pub reduction: f64,
    /// Spring stiffness k (N·m/rad).
    pub stiffness: f64,
    /// Load inertia J_L (kg·m²).
    pub load_inertia: f64,
    /// Current limit (A).
    pub current_limit: f64,
    /// Torque constant K_T (N·m/A).
    pub torque_constant: f64,
}

macro_rules! two_mass_sea {
    ($model:ty, $preset:expr, $biased:path) => {
        impl TwoMassSea for $model {
            fn preset_model() -> Self {
                $preset
            }
            fn biased(&self, bias: &mut Bias) -> Self {
                $biased(self, bias)
            }
            fn linear(&self) -> Self {
                let mut linear = *self;
                linear.parameters.coulomb_friction = 0.0;
                linear
            }
            fn torque_row(&self) -> SVector<f64, 4> {
                self.spring_torque_row()
            }
            fn design(&self) -> Design {
                let p = &self.parameters;
                Design {
                    reduction: p.reduction,
                    stiffness: p.stiffness,
                    load_inertia: p.load_inertia,
                    current_limit: p.current_limit,
                    torque_constant: p.torque_constant,
                }
            }
        }
    };
}
two_mass_sea!(ScrewCableSea, ScrewCableSea::paper(), biased_screw_cable);
two_mass_sea!(StiffSea, StiffSea::preset(), biased_stiff_sea);

/// The board's Kalman filter at 5 kHz on the linearisation at rest of `linear_model` (its
/// Coulomb friction removed by the caller: it enters as process noise), encoder variances
/// from the quantisation step²/12 of `sim`, reduction R (–) and stiffness k (N·m/rad) for the
/// torque estimate.
pub fn estimator<M: ContinuousDynamics<4, 1>>(
    linear_model: M,
    reduction: f64,
    stiffness: f64,
    sim: &SimConfig,
) -> Result<Estimator, EstimatorError> {
    sim_estimator(linear_model, reduction, stiffness, sim, 5000.0)
}
