//! The servo-pendulum model: its parameters, signals and constants, and its step (the
//! equations of the [module documentation](super)).

use std::time::Duration;

use nalgebra::SVector;
use sinew_dynamics::Scalar;

use crate::effects::{Balance, EffectKind, EffectSet, StepContext};
use crate::generic_diagnose::Diagnosable;
use crate::model::{ConstantSpec, ParameterInfo, Parametric, Sign, SignalRole, SignalSpec};

/// The model's name (`--model servo-pendulum`).
pub const SERVO_PENDULUM: &str = "servo-pendulum";

/// Standard gravity (m/s²).
pub const GRAVITY: f64 = 9.80665;

/// Duty per rad of position error per unit of kp: (4096/2π)/(256·885).
pub const DUTY_PER_RAD: f64 = 4096.0 / (2.0 * std::f64::consts::PI) / (256.0 * 885.0);

/// The friction law the model simulates and is identified with (written to params.toml).
pub const FRICTION_LAW: &str = "stick-slip: the torque that stops the joint within the step, clipped to the dry-friction budget; viscous friction implicit";

/// The nominal parameters, in the order of `theta`.
pub const NOMINAL_PARAMETERS: [ParameterInfo; 6] = [
    ParameterInfo {
        name: "kt",
        unit: "N·m/A",
        lower: 0.1,
        upper: 3.0,
        start: 0.8,
        sign: Sign::Positive,
        effect: "nominal",
    },
    ParameterInfo {
        name: "resistance",
        unit: "Ω",
        lower: 2.0,
        upper: 5.0,
        start: 3.5,
        sign: Sign::Positive,
        effect: "nominal",
    },
    ParameterInfo {
        name: "armature",
        unit: "kg·m²",
        lower: 1e-4,
        upper: 0.05,
        start: 0.005,
        sign: Sign::Positive,
        effect: "nominal",
    },
    ParameterInfo {
        name: "offset",
        unit: "rad",
        lower: -0.2,
        upper: 0.2,
        start: 0.0,
        sign: Sign::Any,
        effect: "nominal",
    },
    ParameterInfo {
        name: "coulomb_friction",
        unit: "N·m",
        lower: 0.0,
        upper: 1.0,
        start: 0.05,
        sign: Sign::NonNegative,
        effect: "nominal",
    },
    ParameterInfo {
        name: "viscous_friction",
        unit: "N·m·s/rad",
        lower: 0.0,
        upper: 2.0,
        start: 0.01,
        sign: Sign::NonNegative,
        effect: "nominal",
    },
];

const SIGNALS: [SignalSpec; 3] = [
    SignalSpec {
        name: "goal_position",
        default_column: "goal_position",
        role: SignalRole::Input,
        unit: "rad",
    },
    SignalSpec {
        name: "torque_enable",
        default_column: "torque_enable",
        role: SignalRole::Disturbance,
        unit: "1: driven, 0: free",
    },
    SignalSpec {
        name: "position",
        default_column: "position",
        role: SignalRole::Output,
        unit: "rad",
    },
];

const CONSTANTS: [ConstantSpec; 4] = [
    ConstantSpec {
        key: "kp",
        unit: "Dynamixel units",
        description: "the servo's position P gain",
    },
    ConstantSpec {
        key: "vin",
        unit: "V",
        description: "supply voltage",
    },
    ConstantSpec {
        key: "mass",
        unit: "kg",
        description: "pendulum mass at the end of the arm",
    },
    ConstantSpec {
        key: "length",
        unit: "m",
        description: "arm length",
    },
];

/// The servo-pendulum model with a set of effects on top of Coulomb + viscous friction.
///
/// ```
/// use sinew_identify::model::Parametric;
/// use sinew_identify::effects::EffectKind;
/// use sinew_identify::servo::ServoPendulum;
/// use nalgebra::SVector;
///
/// let model = ServoPendulum::new(vec![EffectKind::Stribeck]);
/// assert_eq!(model.parameters().len(), 9);
/// // Hanging at rest, goal 0, drive off: nothing moves.
/// let theta: Vec<f64> = model.parameters().iter().map(|p| p.start).collect();
/// let x = model.step(&theta, &[100.0, 7.4, 0.49, 0.1], &SVector::zeros(), &[0.0, 0.0], 0.005);
/// assert_eq!(x, SVector::<f64, 2>::zeros());
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ServoPendulum {
    effects: EffectSet,
    law: FrictionLaw,
    max_substep: Option<Duration>,
}

/// How the stick–slip clip is computed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FrictionLaw {
    /// The exact clip (what the model simulates and is scored with).
    #[default]
    StickSlip,
    /// A smooth surrogate of the clip for fits, F·x/(1 + x⁸)^(1/8) with x = τ_stop/F: equal
    /// to the clip to within 1 % for |x| < 0.55 and beyond 1.6, smooth between.
    SmoothStickSlip,
}

impl ServoPendulum {
    /// The model with these effects (in this order in `theta`, after the nominal six).
    pub fn new(effects: Vec<EffectKind>) -> Self {
        Self {
            effects: EffectSet::of(NOMINAL_PARAMETERS.len(), effects),
            law: FrictionLaw::StickSlip,
            max_substep: None,
        }
    }

    /// Coulomb + viscous friction only.
    pub fn nominal() -> Self {
        Self::new(Vec::new())
    }

    /// The same model with another friction law.
    pub fn with_law(&self, law: FrictionLaw) -> Self {
        Self {
            effects: self.effects.clone(),
            law,
            max_substep: self.max_substep,
        }
    }

    /// The same model integrated in equal sub-steps of at most `max` inside each sampling
    /// interval (goal and drive flag held), or over the whole interval with `None`.
    pub fn with_max_substep(&self, max: Option<Duration>) -> Self {
        Self {
            effects: self.effects.clone(),
            law: self.law,
            max_substep: max.filter(|h| !h.is_zero()),
        }
    }

    /// Its longest integration sub-step (`None`: one step per sampling interval).
    pub fn max_substep(&self) -> Option<Duration> {
        self.max_substep
    }

    /// Its friction law.
    pub fn law(&self) -> FrictionLaw {
        self.law
    }

    /// Its effects.
    pub fn effects(&self) -> &[EffectKind] {
        self.effects.kinds()
    }

    /// The model with one more effect.
    pub fn with(&self, effect: EffectKind) -> Self {
        Self {
            effects: self.effects.with(effect),
            law: self.law,
            max_substep: self.max_substep,
        }
    }
}

impl Default for ServoPendulum {
    fn default() -> Self {
        Self::nominal()
    }
}

impl Parametric<2, 1> for ServoPendulum {
    fn name(&self) -> &str {
        SERVO_PENDULUM
    }

    fn parameters(&self) -> Vec<ParameterInfo> {
        let mut out = NOMINAL_PARAMETERS.to_vec();
        out.extend(self.effects.parameters());
        out
    }

    fn signals(&self) -> &[SignalSpec] {
        &SIGNALS
    }

    fn constants(&self) -> &[ConstantSpec] {
        &CONSTANTS
    }

    fn initial_state(&self, _constants: &[f64], y0: &[f64], _u0: &[f64]) -> SVector<f64, 2> {
        SVector::from([y0[0], 0.0])
    }

    fn step<S: Scalar>(
        &self,
        theta: &[S],
        constants: &[f64],
        x: &SVector<S, 2>,
        u: &[f64],
        dt: f64,
    ) -> SVector<S, 2> {
        let substeps = match self.max_substep {
            Some(h) => (dt / h.as_secs_f64()).ceil().max(1.0) as usize,
            None => 1,
        };
        let h = dt / substeps as f64;
        let mut x = *x;
        for _ in 0..substeps {
            x = self.substep(theta, constants, &x, u, h);
        }
        x
    }

    fn output<S: Scalar>(&self, x: &SVector<S, 2>) -> SVector<S, 1> {
        SVector::from([x[0]])
    }

    fn plausible(&self, theta: &[f64]) -> Result<(), String> {
        self.effects.plausible(theta)
    }
}

const BALANCES: [Balance; 3] = [
    Balance::FrictionBudget,
    Balance::ActuationTorque,
    Balance::Supply,
];

impl Diagnosable<2, 1> for ServoPendulum {
    fn balances(&self) -> &[Balance] {
        &BALANCES
    }

    fn effect_set(&self) -> &EffectSet {
        &self.effects
    }

    fn with_effect(&self, effect: EffectKind) -> Self {
        self.with(effect)
    }

    /// A few starts of the motor constants k_t and the armature (the output-error cost has
    /// local minima there).
    fn nominal_starts(&self) -> Vec<Vec<f64>> {
        let start: Vec<f64> = self.parameters().iter().map(|p| p.start).collect();
        [(0.8, 0.005), (1.6, 0.002), (0.4, 0.01)]
            .into_iter()
            .map(|(kt, armature)| {
                // θ = [kt, resistance, armature, …] (NOMINAL_PARAMETERS).
                let mut s = start.clone();
                s[0] = kt;
                s[2] = armature;
                s
            })
            .collect()
    }
}

impl ServoPendulum {
    /// One semi-implicit step of length `dt` with the goal and the drive flag held.
    fn substep<S: Scalar>(
        &self,
        theta: &[S],
        constants: &[f64],
        x: &SVector<S, 2>,
        u: &[f64],
        dt: f64,
    ) -> SVector<S, 2> {
        let [kp, vin, mass, length] = [constants[0], constants[1], constants[2], constants[3]];
        let (kt, resistance, armature, offset) = (theta[0], theta[1], theta[2], theta[3]);
        let (coulomb, viscous) = (theta[4], theta[5]);
        let (q, dq) = (x[0], x[1]);
        let (goal, enabled) = (u[0], u[1] > 0.5);

        let mut tau_m = S::zero();
        if enabled {
            let raw = (S::from(goal) - q) * (DUTY_PER_RAD * kp);
            let duty = if raw.re() > 1.0 {
                S::one()
            } else if raw.re() < -1.0 {
                -S::one()
            } else {
                raw
            };
            let winding = resistance + self.effects.supply_resistance(theta) * duty * duty;
            tau_m = self
                .effects
                .actuation_torque(theta, kt * (duty * vin - kt * dq) / winding);
        }
        let tau_g = -(q + offset).sin() * (mass * GRAVITY * length);
        let inertia = armature + mass * length * length;
        let drive = tau_m + tau_g;
        let tau_stop = inertia * dq / dt + drive;
        let context = StepContext {
            velocity: dq,
            actuation_torque: tau_m,
            external_torque: tau_g,
            stop_torque: tau_stop,
        };
        let budget = self.effects.friction_budget(theta, coulomb, &context);
        let tau_f = if self.law == FrictionLaw::SmoothStickSlip && budget.re() > 1e-9 {
            let x = tau_stop / budget;
            -budget * x / (S::one() + x.powi(8)).powf(0.125)
        } else if tau_stop.re() > budget.re() {
            -budget
        } else if tau_stop.re() < -budget.re() {
            budget
        } else {
            -tau_stop
        };
        let dq_next = (dq + (drive + tau_f) * dt / inertia) / (S::one() + viscous * dt / inertia);
        SVector::from([q + dq_next * dt, dq_next])
    }
}
