//! A stiff series-elastic actuator (docs/reference.md §2, after Paine et al. 2015, Valkyrie): a motor
//! behind a gearbox of ratio N drives the link through a stiff spring with damping, and the
//! joint torque is measured from the spring deflection.
//!
//! J_m θ̈m = K_T i − b_m θ̇m − τ_fm(θ̇m) − τ_s/N                  (motor side)
//! τ_s    = k_s(θm/N − q) + d_s(θ̇m/N − q̇)                      (spring)
//! J_L q̈  = τ_s − b_L q̇ − τ_g(q) + τ_ext,   τ_g(q) = m g l sin q (link side)
//!
//! τ_fm(v) = C_f·sgn(v) is smoothed as C_f·tanh(c·v). With the output locked, the torque
//! plant is τ_s/(N K_T i) = (d_s s + k_s)/(J_r s² + (b_r + d_s) s + k_s), J_r = N²J_m,
//! b_r = N²b_m, resonance ω_n = √(k_s/J_r) (docs/reference.md §2 writes it for d_s = 0).

use std::path::Path;

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};
use sinew_dynamics::{math::tanh, ContinuousDynamics, Linearization, Scalar};

use crate::params::{
    parameters_from_file, parameters_from_str, parameters_to_toml, Check, ParameterError,
};
use crate::smooth::smooth_sign;

/// The model name in parameter files.
const MODEL: &str = "stiff-sea";

/// The parameters of the stiff SEA (docs/reference.md §2 notation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StiffSeaParameters {
    /// Motor inertia J_m, rotor plus gearbox input referred to the motor shaft (kg·m²), > 0.
    pub motor_inertia: f64,
    /// Load (link) inertia J_L about the joint axis (kg·m²), > 0.
    pub load_inertia: f64,
    /// Spring stiffness k_s, output side (N·m/rad), > 0.
    pub stiffness: f64,
    /// Spring damping d_s, output side (N·m·s/rad), ≥ 0.
    pub spring_damping: f64,
    /// Gear ratio N (motor angle / output angle, –), ≠ 0.
    pub reduction: f64,
    /// Motor viscous friction b_m, motor side (N·m·s/rad), ≥ 0.
    pub motor_damping: f64,
    /// Load viscous friction b_L, joint side (N·m·s/rad), ≥ 0.
    pub load_damping: f64,
    /// Motor dry friction C_f, motor side (N·m), ≥ 0.
    pub coulomb_friction: f64,
    /// Sharpness c of the smooth sign sgn(v) ≈ tanh(c·v), v the motor velocity (s/rad), > 0.
    pub sign_sharpness: f64,
    /// Torque constant K_T (N·m/A), > 0.
    pub torque_constant: f64,
    /// Current limit |i| ≤ i_max (A), > 0.
    pub current_limit: f64,
    /// Link mass m in the gravity torque m·g·l·sin q (kg), ≥ 0.
    pub link_mass: f64,
    /// Distance l from the joint axis to the link's centre of mass (m), ≥ 0.
    pub link_com_distance: f64,
    /// Gravity g (m/s²), ≥ 0; q = 0 is the link hanging down.
    pub gravity: f64,
}

impl StiffSeaParameters {
    /// Range checks (positive inertias and stiffness, N ≠ 0, non-negative frictions, …).
    pub fn validate(&self) -> Result<(), ParameterError> {
        let c = Check::new("parameters");
        c.positive("motor_inertia", self.motor_inertia)?;
        c.positive("load_inertia", self.load_inertia)?;
        c.positive("stiffness", self.stiffness)?;
        c.non_negative("spring_damping", self.spring_damping)?;
        c.non_zero("reduction", self.reduction)?;
        c.non_negative("motor_damping", self.motor_damping)?;
        c.non_negative("load_damping", self.load_damping)?;
        c.non_negative("coulomb_friction", self.coulomb_friction)?;
        c.positive("sign_sharpness", self.sign_sharpness)?;
        c.positive("torque_constant", self.torque_constant)?;
        c.positive("current_limit", self.current_limit)?;
        c.non_negative("link_mass", self.link_mass)?;
        c.non_negative("link_com_distance", self.link_com_distance)?;
        c.non_negative("gravity", self.gravity)?;
        Ok(())
    }
}

/// The stiff SEA: x = [θm (rad), θ̇m (rad/s), q (rad), q̇ (rad/s)], u = [i (A)], with a known
/// external joint torque τ_ext (N·m) as a disturbance input. The command is applied directly
/// (no current-loop lag); bound it by `parameters.current_limit` in the solver.
///
/// ```
/// use sinew_actuators::StiffSea;
/// use sinew_dynamics::{ContinuousDynamics, SVector};
///
/// let sea = StiffSea::preset();
/// assert!(sea.locked_natural_frequency() / (2.0 * std::f64::consts::PI) >= 20.0); // Hz
/// // At rest, a deflection of 1 mrad pushes the load with k_s·δ = 5 N·m (no gravity at q = 0).
/// let x = SVector::from([100.0 * 1e-3, 0.0, 0.0, 0.0]);
/// let xdot: SVector<f64, 4> = sea.derivative(&x, &SVector::from([0.0]));
/// assert!((xdot[3] * sea.parameters.load_inertia - 5.0).abs() < 1e-9);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StiffSea {
    /// The model parameters.
    pub parameters: StiffSeaParameters,
    /// Known external joint torque τ_ext (N·m), e.g. a contact force times its lever arm.
    pub external_torque: f64,
}

impl StiffSea {
    /// A typical stiff SEA (`presets/stiff_sea.toml`): typical engineering values inside the
    /// ranges of docs/reference.md §2, not a measured robot. k_s = 5000 N·m/rad, N = 100,
    /// J_m = 2e-5 kg·m² (J_r = 0.2 kg·m²), ω_n = 158 rad/s = 25.2 Hz, 200 N·m peak output
    /// torque at 20 A.
    pub fn preset() -> Self {
        Self::from_toml_str(include_str!("../presets/stiff_sea.toml"))
            .expect("the shipped preset is valid")
    }

    /// A model from validated parameters, no external torque.
    pub fn new(parameters: StiffSeaParameters) -> Result<Self, ParameterError> {
        parameters.validate()?;
        Ok(Self {
            parameters,
            external_torque: 0.0,
        })
    }

    /// Loads a parameter file; errors name the file, the field and the value.
    pub fn from_toml_file(path: impl AsRef<Path>) -> Result<Self, ParameterError> {
        let path = path.as_ref();
        Self::new(parameters_from_file(path, MODEL)?).map_err(|e| e.in_file(path))
    }

    /// Parses parameter-file text (errors name `<string>` as the file).
    pub fn from_toml_str(text: &str) -> Result<Self, ParameterError> {
        Self::new(parameters_from_str(text, MODEL)?)
    }

    /// The parameter file text of this model, loadable again (τ_ext is not part of it).
    pub fn to_toml(&self) -> String {
        parameters_to_toml(MODEL, &self.parameters)
    }

    /// The measured torque as a row on the state: τ_s = k_s(θm/N − q) + d_s(θ̇m/N − q̇) = c·x
    /// with c = [k_s/N, d_s/N, −k_s, −d_s] (N·m per state unit).
    pub fn spring_torque_row(&self) -> SVector<f64, 4> {
        let p = &self.parameters;
        SVector::from([
            p.stiffness / p.reduction,
            p.spring_damping / p.reduction,
            -p.stiffness,
            -p.spring_damping,
        ])
    }

    /// Motor inertia referred to the output, J_r = N²J_m (kg·m²).
    pub fn reflected_inertia(&self) -> f64 {
        let p = &self.parameters;
        p.reduction * p.reduction * p.motor_inertia
    }

    /// Undamped resonance of the locked-output torque plant, ω_n = √(k_s/J_r) (rad/s).
    pub fn locked_natural_frequency(&self) -> f64 {
        (self.parameters.stiffness / self.reflected_inertia()).sqrt()
    }

    /// Spring deflection δ = θm/N − q (rad, output side). Being linear, the same map gives the
    /// deflection rate δ̇ (rad/s) from the velocities (θ̇m, q̇).
    #[inline]
    pub fn spring_deflection<S: Scalar>(&self, motor_angle: S, joint_angle: S) -> S {
        motor_angle * (1.0 / self.parameters.reduction) - joint_angle
    }

    /// The joint torque the actuator measures and transmits, τ_s = k_s·δ + d_s·δ̇ (N·m), from
    /// the deflection δ (rad) and its rate δ̇ (rad/s).
    #[inline]
    pub fn spring_torque<S: Scalar>(&self, deflection: S, deflection_rate: S) -> S {
        deflection * self.parameters.stiffness + deflection_rate * self.parameters.spring_damping
    }

    /// Gravity torque of the link τ_g(q) = m·g·l·sin q (N·m) at joint angle q (rad).
    #[inline]
    pub fn gravity_torque<S: Scalar>(&self, joint_angle: S) -> S {
        let p = &self.parameters;
        joint_angle.sin() * (p.link_mass * p.gravity * p.link_com_distance)
    }
}

/// The quantities the stiff-SEA equations read, in one scalar for the state and the
/// parameters alike: `f64` values for control, dual numbers for the parameter Jacobians of an
/// identification. [`StiffSea::derivative`](ContinuousDynamics::derivative) and the
/// identification's model both call [`derivative`](StiffSeaCoefficients::derivative), so the
/// equations are written once.
///
/// ```
/// use sinew_actuators::{StiffSea, StiffSeaCoefficients};
/// use sinew_dynamics::{ContinuousDynamics, SVector};
///
/// let sea = StiffSea::preset();
/// let x = SVector::from([0.1, 2.0, 0.05, -0.3]);
/// let c: StiffSeaCoefficients<f64> = StiffSeaCoefficients::of(&sea);
/// assert_eq!(c.derivative(&x, 1.5), sea.derivative(&x, &SVector::from([1.5])));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StiffSeaCoefficients<S> {
    /// J_m (kg·m²).
    pub motor_inertia: S,
    /// J_L (kg·m²).
    pub load_inertia: S,
    /// k_s (N·m/rad).
    pub stiffness: S,
    /// d_s (N·m·s/rad).
    pub spring_damping: S,
    /// N (–).
    pub reduction: S,
    /// b_m (N·m·s/rad, motor side).
    pub motor_damping: S,
    /// b_L (N·m·s/rad, joint side).
    pub load_damping: S,
    /// C_f (N·m, motor side).
    pub coulomb_friction: S,
    /// K_T (N·m/A).
    pub torque_constant: S,
    /// The gravity torque amplitude m·g·l (N·m).
    pub gravity_torque: S,
    /// τ_ext (N·m).
    pub external_torque: S,
    /// c of sgn(v) ≈ tanh(c·v) (s/rad): a smoothing choice, not a physical parameter.
    pub sign_sharpness: f64,
}

impl<S: Scalar> StiffSeaCoefficients<S> {
    /// The coefficients of a model, in scalar `S`.
    pub fn of(sea: &StiffSea) -> Self {
        let p = &sea.parameters;
        Self {
            motor_inertia: S::from(p.motor_inertia),
            load_inertia: S::from(p.load_inertia),
            stiffness: S::from(p.stiffness),
            spring_damping: S::from(p.spring_damping),
            reduction: S::from(p.reduction),
            motor_damping: S::from(p.motor_damping),
            load_damping: S::from(p.load_damping),
            coulomb_friction: S::from(p.coulomb_friction),
            torque_constant: S::from(p.torque_constant),
            gravity_torque: S::from(p.link_mass * p.gravity * p.link_com_distance),
            external_torque: S::from(sea.external_torque),
            sign_sharpness: p.sign_sharpness,
        }
    }

    /// ẋ of x = [θm (rad), θ̇m (rad/s), q (rad), q̇ (rad/s)] under the motor current
    /// `current` (A): the module's equations.
    #[inline]
    pub fn derivative(&self, x: &SVector<S, 4>, current: S) -> SVector<S, 4> {
        self.derivative_with(x, current, |_| S::zero())
    }

    /// [`derivative`](Self::derivative) with `extra(δ)` (N·m) added to the spring torque
    /// k_s·δ + d_s·δ̇ at the deflection δ = θm/N − q (rad): where a stiffness that is not
    /// linear enters (identification's spring effects).
    #[inline]
    pub fn derivative_with(
        &self,
        x: &SVector<S, 4>,
        current: S,
        extra: impl Fn(S) -> S,
    ) -> SVector<S, 4> {
        let (motor_angle, motor_velocity, joint_angle, joint_velocity) = (x[0], x[1], x[2], x[3]);
        let inverse_reduction = self.reduction.recip();
        let deflection = motor_angle * inverse_reduction - joint_angle;
        let spring = deflection * self.stiffness
            + extra(deflection)
            + (motor_velocity * inverse_reduction - joint_velocity) * self.spring_damping;
        let dry = smooth_sign(motor_velocity, self.sign_sharpness) * self.coulomb_friction;
        let motor_torque = current * self.torque_constant
            - motor_velocity * self.motor_damping
            - dry
            - spring * inverse_reduction;
        let joint_torque =
            spring - joint_velocity * self.load_damping - joint_angle.sin() * self.gravity_torque
                + self.external_torque;
        SVector::from([
            motor_velocity,
            motor_torque * self.motor_inertia.recip(),
            joint_velocity,
            joint_torque * self.load_inertia.recip(),
        ])
    }
}

impl ContinuousDynamics<4, 1> for StiffSea {
    #[inline]
    fn derivative<S: Scalar>(&self, x: &SVector<S, 4>, u: &SVector<S, 1>) -> SVector<S, 4> {
        StiffSeaCoefficients::of(self).derivative(x, u[0])
    }

    fn is_velocity(&self, index: usize) -> bool {
        index == 1 || index == 3
    }

    /// θ̇m is the rate of θm, q̇ that of q.
    #[inline]
    fn velocity_of(&self, index: usize) -> Option<usize> {
        match index {
            0 => Some(1),
            2 => Some(3),
            _ => None,
        }
    }

    /// Analytic (the MPC's model: several times cheaper than AD through an integrator).
    fn jacobian(
        &self,
        x: &SVector<f64, 4>,
        u: &SVector<f64, 1>,
        out: &mut Linearization<4, 1>,
    ) -> bool {
        let p = &self.parameters;
        let (r, k, d) = (p.reduction, p.stiffness, p.spring_damping);
        let direction = tanh(x[1] * p.sign_sharpness);
        out.f = self.derivative(x, u);
        let (jm, jl) = (p.motor_inertia, p.load_inertia);
        // d tanh(c·v)/dv = c·(1 − tanh²): the smoothed Coulomb friction's local damping.
        let friction_damping =
            p.coulomb_friction * p.sign_sharpness * (1.0 - direction * direction);
        let gravity_stiffness = p.link_mass * p.gravity * p.link_com_distance * x[2].cos();
        #[rustfmt::skip]
        let f_x = SMatrix::<f64, 4, 4>::new(
            0.0, 1.0, 0.0, 0.0,
            -k / (r * r * jm), -(p.motor_damping + friction_damping + d / (r * r)) / jm, k / (r * jm), d / (r * jm),
            0.0, 0.0, 0.0, 1.0,
            k / (r * jl), d / (r * jl), -(k + gravity_stiffness) / jl, -(d + p.load_damping) / jl,
        );
        out.f_x = f_x;
        out.f_u = SVector::from([0.0, p.torque_constant / jm, 0.0, 0.0]);
        true
    }
}
