//! Eq. (1) without dry friction is linear: its exact discretisation.

use sinew_dynamics::models::{DiscretizationError, LinearDynamics};
use sinew_dynamics::{SVector, Sampled};

use crate::ScrewCableSea;

/// Why the screw-cable SEA has no exact linear discretisation.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LinearModelError {
    /// Dry friction C_f·tanh(c·θ̇m) makes eq. (1) nonlinear.
    #[error("coulomb_friction = {value} N·m: eq. (1) is linear only without dry friction")]
    DryFriction {
        /// C_f (N·m).
        value: f64,
    },
    /// An effect other than `current_lag` is on (its terms are nonlinear).
    #[error("an effect is on: eq. (1) with effects is not linear")]
    EffectOn,
    /// The discretisation itself was refused.
    #[error(transparent)]
    Discretization(#[from] DiscretizationError),
}

impl ScrewCableSea {
    /// The exact discretisation of eq. (1) over steps of `dt` seconds with the current held
    /// over each (zero-order hold), for a model without dry friction or effects, whose
    /// equations are then linear: x⁺ = A_d x + B_d u + c_d (x = [θm, θ̇m, q, q̇], u the current
    /// in A; c_d from the external torque), the solution of the differential equation with
    /// no integrator error, as a model whose step spans `dt` (for `Mpc`). For the MPC of the `romeo_code` parameters this is the
    /// discretisation of that code's model (its e^{A·dt}).
    ///
    /// ```
    /// use sinew_actuators::ScrewCableSea;
    /// use sinew_dynamics::{Discretized, Dynamics, Rk4, SVector};
    ///
    /// let sea = ScrewCableSea::romeo_code();
    /// let exact = sea.zero_order_hold(1e-3).unwrap();
    /// let fine = Discretized::new(sea, Rk4, 1e-3).with_substeps(1000);
    /// let (x, u) = (SVector::from([5.0, 100.0, 0.05, 0.0]), SVector::from([0.5]));
    /// assert!((exact.step(&x, &u) - fine.step(&x, &u)).amax() < 1e-9);
    /// assert!(ScrewCableSea::paper().zero_order_hold(1e-3).is_err()); // C_f = 0.1 N·m
    /// ```
    pub fn zero_order_hold(
        &self,
        dt: f64,
    ) -> Result<Sampled<LinearDynamics<4, 1>>, LinearModelError> {
        let value = self.parameters.coulomb_friction;
        if value != 0.0 {
            return Err(LinearModelError::DryFriction { value });
        }
        let mut effects = self.effects;
        effects.current_lag = None;
        if effects != Default::default() {
            return Err(LinearModelError::EffectOn);
        }
        let discrete =
            LinearDynamics::zero_order_hold_of(self, &SVector::zeros(), &SVector::zeros(), dt)?;
        Ok(Sampled::new(discrete, dt))
    }
}
