//! The screw-nut-cable series-elastic actuator of the paper, eq. (1):
//!
//! J_M θ̈m = μK_T i − τ_s/R − d_M θ̇m − C_f sgn(θ̇m)       (1a)
//! J_L q̈  = τ_ext + τ_s − d_L q̇,   τ_s = k(θm/R − q)      (1b)
//!
//! with the switchable [`Effects`] of docs/reference.md §4 added where their equations say.

use std::ops::{Add, Div, Mul, Sub};
use std::path::Path;

use nalgebra::SVector;
use serde::{Deserialize, Serialize};
use sinew_dynamics::Scalar;

use crate::effects::Effects;
use crate::friction::FrictionLaw;
use crate::params::{check_model, parse_toml, read_toml, Check, ParameterError};

/// The parameters of eq. (1) (paper Table 1 notation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScrewCableParameters {
    /// Motor inertia J_M (kg·m²), > 0.
    pub motor_inertia: f64,
    /// Load inertia J_L (kg·m²), > 0.
    pub load_inertia: f64,
    /// Cable stiffness k, joint side (N·m/rad), > 0.
    pub stiffness: f64,
    /// Transmission ratio R (–), ≠ 0.
    pub reduction: f64,
    /// Motor viscous friction d_M (N·m·s/rad), ≥ 0.
    pub motor_damping: f64,
    /// Load viscous friction d_L (N·m·s/rad), ≥ 0.
    pub load_damping: f64,
    /// Motor dry friction C_f (N·m), ≥ 0.
    pub coulomb_friction: f64,
    /// Torque constant K_T (N·m/A), > 0. Only μ·K_T is identifiable.
    pub torque_constant: f64,
    /// Motor efficiency μ (–), in (0, 1].
    pub efficiency: f64,
    /// Sharpness c of the smooth sign sgn(v) ≈ tanh(c·v) (s/rad), > 0.
    pub sign_sharpness: f64,
    /// Current limit |i| ≤ i_max (A), > 0.
    pub current_limit: f64,
}

impl ScrewCableParameters {
    /// Range checks (positive inertias, R ≠ 0, …).
    pub fn validate(&self) -> Result<(), ParameterError> {
        let c = Check::new("parameters");
        c.positive("motor_inertia", self.motor_inertia)?;
        c.positive("load_inertia", self.load_inertia)?;
        c.positive("stiffness", self.stiffness)?;
        c.non_zero("reduction", self.reduction)?;
        c.non_negative("motor_damping", self.motor_damping)?;
        c.non_negative("load_damping", self.load_damping)?;
        c.non_negative("coulomb_friction", self.coulomb_friction)?;
        c.positive("torque_constant", self.torque_constant)?;
        c.within(
            "efficiency",
            self.efficiency,
            f64::MIN_POSITIVE,
            1.0,
            "must be in (0, 1]",
        )?;
        c.positive("sign_sharpness", self.sign_sharpness)?;
        c.positive("current_limit", self.current_limit)?;
        Ok(())
    }
}

/// A state scalar that combines with parameters of scalar type P (P = f64, or P = S itself).
pub(crate) trait WithParameters<P>:
    Scalar
    + Add<P, Output = Self>
    + Sub<P, Output = Self>
    + Mul<P, Output = Self>
    + Div<P, Output = Self>
    + From<P>
{
}

impl<S, P> WithParameters<P> for S where
    S: Scalar
        + Add<P, Output = S>
        + Sub<P, Output = S>
        + Mul<P, Output = S>
        + Div<P, Output = S>
        + From<P>
{
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ScrewCableFile {
    model: String,
    parameters: ScrewCableParameters,
    #[serde(default)]
    effects: Effects,
    #[serde(default)]
    friction: FrictionLaw,
}

/// The screw-nut-cable actuator: x = [θm (rad), θ̇m (rad/s), q (rad), q̇ (rad/s)], u = [i (A)],
/// with a known external joint torque τ_ext (N·m) as a disturbance input.
///
/// As a `ContinuousDynamics<4, 1>` it is eq. (1) with the switched-on effects; with the
/// `current_lag` effect use the 5-state form (x₅ = motor current i, A), which is also
/// implemented: `ContinuousDynamics<5, 1>`. The 4-state form has no current state and applies
/// the command directly (check with [`ScrewCableSea::state_dimension`]).
///
/// ```
/// use sinew_actuators::ScrewCableSea;
/// use sinew_dynamics::{ContinuousDynamics, SVector};
///
/// let sea = ScrewCableSea::paper();
/// // At rest with a deflected cable, the spring pulls the load towards the motor.
/// let x = SVector::from([96.1 * 0.01, 0.0, 0.0, 0.0]); // θm/R − q = 0.01 rad
/// let xdot: SVector<f64, 4> = sea.derivative(&x, &SVector::from([0.0]));
/// assert!((xdot[3] - 588.0 * 0.01 / 8.5e-4).abs() < 1e-9);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScrewCableSea {
    /// The eq. (1) parameters.
    pub parameters: ScrewCableParameters,
    /// The switched-on effects.
    pub effects: Effects,
    /// Known external joint torque τ_ext (N·m), e.g. a hanging mass.
    pub external_torque: f64,
    /// How a time-stepping simulation applies the dry friction (the equations, and so the
    /// DDP, keep the smooth sign). Parameter files: `friction = "stick_slip"` (default
    /// `smooth`).
    pub friction: FrictionLaw,
}

impl ScrewCableSea {
    /// The paper's Table 1 (`presets/screw_cable_paper.toml`).
    pub fn paper() -> Self {
        Self::from_toml_str(include_str!("../presets/screw_cable_paper.toml"))
            .expect("the shipped preset is valid")
    }

    /// The parameter set of stack-of-tasks/ddp-actuator-solver
    /// (`presets/screw_cable_romeo_code.toml`).
    pub fn romeo_code() -> Self {
        Self::from_toml_str(include_str!("../presets/screw_cable_romeo_code.toml"))
            .expect("the shipped preset is valid")
    }

    /// A model from validated parameters, no effects, no external torque.
    pub fn new(parameters: ScrewCableParameters) -> Result<Self, ParameterError> {
        parameters.validate()?;
        Ok(Self {
            parameters,
            effects: Effects::default(),
            external_torque: 0.0,
            friction: FrictionLaw::Smooth,
        })
    }

    /// Switches effects on (validated against the model).
    pub fn with_effects(mut self, effects: Effects) -> Result<Self, ParameterError> {
        effects.validate(self.parameters.stiffness)?;
        self.effects = effects;
        Ok(self)
    }

    /// Loads a parameter file; errors name the file, the field and the value.
    pub fn from_toml_file(path: impl AsRef<Path>) -> Result<Self, ParameterError> {
        let path = path.as_ref();
        let file: ScrewCableFile = read_toml(path)?;
        Self::from_file(file).map_err(|e| e.in_file(path))
    }

    /// Parses parameter-file text (errors name `<string>` as the file).
    pub fn from_toml_str(text: &str) -> Result<Self, ParameterError> {
        Self::from_file(parse_toml(text)?)
    }

    fn from_file(file: ScrewCableFile) -> Result<Self, ParameterError> {
        check_model(file.model, "screw-cable")?;
        let mut model = Self::new(file.parameters)?.with_effects(file.effects)?;
        model.friction = file.friction;
        Ok(model)
    }

    /// The parameter file text of this model (parameters and effects), loadable again.
    pub fn to_toml(&self) -> String {
        #[derive(Serialize)]
        struct Out<'a> {
            model: &'static str,
            #[serde(skip_serializing_if = "FrictionLaw::is_smooth")]
            friction: FrictionLaw,
            parameters: &'a ScrewCableParameters,
            effects: &'a Effects,
        }
        toml::to_string(&Out {
            model: "screw-cable",
            friction: self.friction,
            parameters: &self.parameters,
            effects: &self.effects,
        })
        .expect("plain numbers always serialise")
    }

    /// 5 when the `current_lag` effect is on (use `ContinuousDynamics<5, 1>`), 4 otherwise.
    pub fn state_dimension(&self) -> usize {
        if self.effects.current_lag.is_some() {
            5
        } else {
            4
        }
    }

    /// The spring torque of eq. (1) as a row on the state: τ_s = k(θm/R − q) = c·x with
    /// c = [k/R, 0, −k, 0] (N·m per state unit; the nominal, effect-free spring).
    pub fn spring_torque_row(&self) -> SVector<f64, 4> {
        let p = &self.parameters;
        SVector::from([p.stiffness / p.reduction, 0.0, -p.stiffness, 0.0])
    }

    /// Spring deflection δ = θm/R − q (rad, joint side).
    #[inline]
    pub fn spring_deflection<S: Scalar>(&self, motor_angle: S, joint_angle: S) -> S {
        motor_angle * (1.0 / self.parameters.reduction) - joint_angle
    }
}
