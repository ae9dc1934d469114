//! The screw-nut-cable series-elastic actuator of the paper, eq. (1):
//!
//! J_M θ̈m = μK_T i − τ_s/R − d_M θ̇m − C_f sgn(θ̇m)       (1a)
//! J_L q̈  = τ_ext + τ_s − d_L q̇,   τ_s = k(θm/R − q)      (1b)
//!
//! with the switchable [`Effects`] of REFERENCE §4 added where their equations say.

use std::path::Path;

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};
use sinew_dynamics::{math::tanh, ContinuousDynamics, Linearization, Scalar};

use crate::effects::Effects;
use crate::params::{check_model, parse_toml, read_toml, Check, ParameterError};
use crate::smooth::{smooth_abs, smooth_dead_zone, smooth_sign};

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

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ScrewCableFile {
    model: String,
    parameters: ScrewCableParameters,
    #[serde(default)]
    effects: Effects,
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
        Self::new(file.parameters)?.with_effects(file.effects)
    }

    /// The parameter file text of this model (parameters and effects), loadable again.
    pub fn to_toml(&self) -> String {
        #[derive(Serialize)]
        struct Out<'a> {
            model: &'static str,
            parameters: &'a ScrewCableParameters,
            effects: &'a Effects,
        }
        toml::to_string(&Out {
            model: "screw-cable",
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

    /// Spring torque τ_s(δ) at the joint (N·m): k·δ, with the backlash, asymmetric-stiffness
    /// and hardening-spring effects when on.
    #[inline]
    pub fn spring_torque<S: Scalar>(&self, deflection: S) -> S {
        let p = &self.parameters;
        let e = &self.effects;
        let delta = match &e.backlash {
            Some(b) => smooth_dead_zone(deflection, b.half_width, b.smoothing),
            None => deflection,
        };
        let mut torque = delta * p.stiffness;
        if let Some(a) = &e.asymmetric_stiffness {
            // Smoothing of |δ| over 1e-5 rad: far below any deflection the encoders resolve.
            torque += smooth_abs(delta, 1e5) * (0.5 * a.stiffness_difference);
        }
        if let Some(h) = &e.hardening_spring {
            torque += delta * delta * delta * h.cubic_stiffness;
        }
        torque
    }

    /// Motor and joint accelerations (rad/s²) for a motor current `current` (A).
    #[inline]
    fn accelerations<S: Scalar>(&self, x: &[S; 4], current: S) -> (S, S) {
        let p = &self.parameters;
        let e = &self.effects;
        let [motor_angle, motor_velocity, joint_angle, joint_velocity] = *x;
        let spring = self.spring_torque(self.spring_deflection(motor_angle, joint_angle));
        let direction = smooth_sign(motor_velocity, p.sign_sharpness);

        // Dry friction level on the motor side (N·m), signed by the direction of motion.
        let mut dry = S::from(p.coulomb_friction);
        if let Some(f) = &e.position_dependent_friction {
            let screw_angle = motor_angle * (f.harmonic as f64 / f.screw_ratio);
            let (sin, cos) = screw_angle.sin_cos();
            dry += sin * f.sin_amplitude + cos * f.cos_amplitude;
        }
        if let Some(f) = &e.stribeck_friction {
            let ratio = motor_velocity * (1.0 / f.stribeck_velocity);
            dry += (-(ratio * ratio)).exp() * f.stiction_excess;
        }
        if let Some(f) = &e.load_dependent_friction {
            // |τ_s| smoothed over ~1 mN·m (sharpness 1e3 per N·m), the order of k times the
            // 1e-5 rad used for |δ| in `spring_torque`. Not the sign sharpness: that is in s/rad,
            // for velocities, and at c = 1 it made |τ_s| 24 % low at 1 N·m.
            dry += smooth_abs(spring, 1e3) * (f.coefficient / p.reduction.abs());
        }
        let mut motor_torque = current * (p.efficiency * p.torque_constant)
            - spring * (1.0 / p.reduction)
            - motor_velocity * p.motor_damping
            - dry * direction;
        if let Some(c) = &e.cogging_torque {
            motor_torque +=
                (motor_angle * c.cycles_per_revolution as f64 + c.phase).sin() * c.amplitude;
        }

        let mut joint_torque = spring - joint_velocity * p.load_damping + self.external_torque;
        if let Some(f) = &e.load_coulomb_friction {
            joint_torque -=
                smooth_sign(joint_velocity, p.sign_sharpness * p.reduction.abs()) * f.coulomb;
        }
        (
            motor_torque * (1.0 / p.motor_inertia),
            joint_torque * (1.0 / p.load_inertia),
        )
    }
}

impl ContinuousDynamics<4, 1> for ScrewCableSea {
    #[inline]
    fn derivative<S: Scalar>(&self, x: &SVector<S, 4>, u: &SVector<S, 1>) -> SVector<S, 4> {
        let (motor_acc, joint_acc) = self.accelerations(&[x[0], x[1], x[2], x[3]], u[0]);
        SVector::from([x[1], motor_acc, x[3], joint_acc])
    }

    fn is_velocity(&self, index: usize) -> bool {
        index == 1 || index == 3
    }

    /// Analytic for eq. (1) alone (the MPC's model: several times cheaper than AD through an
    /// integrator). With any effect on (other than `current_lag`, which only the 5-state form
    /// has), false: AD differentiates the effects.
    fn jacobian(
        &self,
        x: &SVector<f64, 4>,
        u: &SVector<f64, 1>,
        out: &mut Linearization<4, 1>,
    ) -> bool {
        let only_eq1 = Effects {
            current_lag: None,
            ..self.effects
        } == Effects::default();
        if !only_eq1 {
            return false;
        }
        let p = &self.parameters;
        let (r, k) = (p.reduction, p.stiffness);
        let [motor_angle, motor_velocity, joint_angle, joint_velocity] = [x[0], x[1], x[2], x[3]];
        let (inv_jm, inv_jl, inv_r) = (1.0 / p.motor_inertia, 1.0 / p.load_inertia, 1.0 / r);
        let spring = k * self.spring_deflection(motor_angle, joint_angle);
        let direction = tanh(motor_velocity * p.sign_sharpness);
        let motor_torque = u[0] * (p.efficiency * p.torque_constant)
            - spring * inv_r
            - motor_velocity * p.motor_damping
            - p.coulomb_friction * direction;
        let joint_torque = spring - joint_velocity * p.load_damping + self.external_torque;
        // d tanh(c·v)/dv = c·(1 − tanh²): the smoothed Coulomb friction's local damping.
        let friction_damping =
            p.coulomb_friction * p.sign_sharpness * (1.0 - direction * direction);
        out.f = SVector::from([
            motor_velocity,
            motor_torque * inv_jm,
            joint_velocity,
            joint_torque * inv_jl,
        ]);
        let (k_m, k_l) = (k * inv_r * inv_jm, k * inv_jl);
        #[rustfmt::skip]
        let f_x = SMatrix::<f64, 4, 4>::new(
            0.0, 1.0, 0.0, 0.0,
            -k_m * inv_r, -(p.motor_damping + friction_damping) * inv_jm, k_m, 0.0,
            0.0, 0.0, 0.0, 1.0,
            k_l * inv_r, 0.0, -k_l, -p.load_damping * inv_jl,
        );
        out.f_x = f_x;
        out.f_u = SVector::from([0.0, p.efficiency * p.torque_constant * inv_jm, 0.0, 0.0]);
        true
    }
}

impl ContinuousDynamics<5, 1> for ScrewCableSea {
    /// x = [θm, θ̇m, q, q̇, i]: the current follows the command through the `current_lag`
    /// first-order loop (with the effect off, i tracks u with a 1 µs time constant).
    #[inline]
    fn derivative<S: Scalar>(&self, x: &SVector<S, 5>, u: &SVector<S, 1>) -> SVector<S, 5> {
        let (motor_acc, joint_acc) = self.accelerations(&[x[0], x[1], x[2], x[3]], x[4]);
        let time_constant = self.effects.current_lag.map_or(1e-6, |l| l.time_constant);
        SVector::from([
            x[1],
            motor_acc,
            x[3],
            joint_acc,
            (u[0] - x[4]) * (1.0 / time_constant),
        ])
    }

    fn is_velocity(&self, index: usize) -> bool {
        index == 1 || index == 3
    }
}
