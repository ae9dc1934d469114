//! The stiff series-elastic actuator ([`StiffSea`]) as a [`Parametric`] model: the same
//! equations as its dynamics ([`StiffSeaCoefficients::derivative`]), with eight physical
//! parameters free.
//!
//! Free: J_m, J_L, k_s, d_s, b_m, b_L, C_f and the gravity amplitude m·g·l (only the product
//! enters the equations). Fixed at the base model's values: the gear ratio N (a design value),
//! the torque constant K_T and the smoothing c of the dry friction. K_T must be fixed (or a
//! known torque applied through `external_torque`): with the current as the only input and
//! angles as outputs, scaling K_T and every inertia, stiffness and friction by the same factor
//! leaves the motion unchanged.

use nalgebra::SVector;
use sinew_actuators::{StiffSea, StiffSeaCoefficients};
use sinew_dynamics::Scalar;

use crate::effects::{Balance, EffectKind, EffectSet, SpringContext};
use crate::generic_diagnose::Diagnosable;

use super::parametric::{
    ConstantSpec, ParameterInfo, Parametric, Sign, SignalSpec, TWO_MASS_SIGNALS,
};
use super::runge_kutta::rk4;

/// [`StiffSea`] for identification: x = [θm (rad), θ̇m (rad/s), q (rad), q̇ (rad/s)]; log
/// signals `current` (A, input), `external_torque` (N·m, disturbance), `motor_angle` (θm/N,
/// rad, the motor encoder referred to the joint) and `joint_angle` (q, rad).
///
/// ```
/// use sinew_actuators::StiffSea;
/// use sinew_identify::model::{Parametric, StiffSeaModel};
///
/// let model = StiffSeaModel::new(StiffSea::preset());
/// let names: Vec<_> = model.parameters().iter().map(|p| p.name).collect();
/// assert_eq!(names[2], "stiffness");
/// assert_eq!(model.theta()[2], 5000.0); // N·m/rad, the preset's k_s
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct StiffSeaModel {
    /// The fixed values (N, K_T, c) and the default start of the free ones.
    pub base: StiffSea,
    /// RK4 sub-steps per sampling interval.
    pub substeps: usize,
    /// Effects on the spring, their parameters after the eight nominal ones (the generic
    /// discrepancy workflow adds them; the spring's reference deflection is
    /// [`reference_deflection`](StiffSeaModel::reference_deflection)).
    pub effects: EffectSet,
}

impl StiffSeaModel {
    /// The model around `base`, two RK4 sub-steps per sample, no effect.
    pub fn new(base: StiffSea) -> Self {
        Self {
            base,
            substeps: 2,
            effects: EffectSet::new(NOMINAL_COUNT),
        }
    }

    /// The spring's typical deflection (rad): its deflection under the base model's gravity
    /// torque m·g·l / k_s, or 1 mrad without gravity. Spring effects are sized at it.
    pub fn reference_deflection(&self) -> f64 {
        let p = &self.base.parameters;
        let gravity = p.link_mass * p.gravity * p.link_com_distance;
        if gravity > 0.0 && p.stiffness > 0.0 {
            gravity / p.stiffness
        } else {
            1e-3
        }
    }

    /// The free parameters' values in `base`, in the order of
    /// [`parameters`](Parametric::parameters).
    pub fn theta(&self) -> Vec<f64> {
        let p = &self.base.parameters;
        vec![
            p.motor_inertia,
            p.load_inertia,
            p.stiffness,
            p.spring_damping,
            p.motor_damping,
            p.load_damping,
            p.coulomb_friction,
            p.link_mass * p.gravity * p.link_com_distance,
        ]
    }

    /// The equations' coefficients at `theta`, with the external torque τ_ext (N·m).
    pub fn coefficients<S: Scalar>(
        &self,
        theta: &[S],
        external_torque: f64,
    ) -> StiffSeaCoefficients<S> {
        StiffSeaCoefficients {
            motor_inertia: theta[0],
            load_inertia: theta[1],
            stiffness: theta[2],
            spring_damping: theta[3],
            motor_damping: theta[4],
            load_damping: theta[5],
            coulomb_friction: theta[6],
            gravity_torque: theta[7],
            external_torque: S::from(external_torque),
            ..StiffSeaCoefficients::of(&self.base)
        }
    }
}

/// The free parameters of the nominal model.
const NOMINAL_COUNT: usize = 8;

fn info(name: &'static str, unit: &'static str, start: f64, sign: Sign) -> ParameterInfo {
    let lower = match sign {
        Sign::Positive => 1e-3 * start,
        _ => 0.0,
    };
    ParameterInfo {
        name,
        unit,
        lower,
        upper: 100.0 * start.abs().max(1e-9),
        start,
        sign,
        effect: "nominal",
    }
}

impl Parametric<4, 2> for StiffSeaModel {
    fn name(&self) -> &str {
        "stiff-sea"
    }

    fn parameters(&self) -> Vec<ParameterInfo> {
        let t = self.theta();
        let mut p = vec![
            info("motor_inertia", "kg·m²", t[0], Sign::Positive),
            info("load_inertia", "kg·m²", t[1], Sign::Positive),
            info("stiffness", "N·m/rad", t[2], Sign::Positive),
            info("spring_damping", "N·m·s/rad", t[3], Sign::NonNegative),
            info("motor_damping", "N·m·s/rad", t[4], Sign::NonNegative),
            info("load_damping", "N·m·s/rad", t[5], Sign::NonNegative),
            info("coulomb_friction", "N·m", t[6], Sign::NonNegative),
            info("gravity_torque", "N·m", t[7], Sign::NonNegative),
        ];
        p.extend(self.effects.parameters());
        p
    }

    fn signals(&self) -> &[SignalSpec] {
        &TWO_MASS_SIGNALS
    }

    fn constants(&self) -> &[ConstantSpec] {
        &[]
    }

    fn initial_state(&self, _constants: &[f64], y0: &[f64], _u0: &[f64]) -> SVector<f64, 4> {
        SVector::from([y0[0] * self.base.parameters.reduction, 0.0, y0[1], 0.0])
    }

    fn step<S: Scalar>(
        &self,
        theta: &[S],
        _constants: &[f64],
        x: &SVector<S, 4>,
        u: &[f64],
        dt: f64,
    ) -> SVector<S, 4> {
        let c = self.coefficients(theta, u[1]);
        let current = S::from(u[0]);
        let h = dt / self.substeps.max(1) as f64;
        let reference_deflection = self.reference_deflection();
        let extra = |deflection: S| {
            let spring = SpringContext {
                deflection,
                stiffness: theta[2],
                reference_deflection,
            };
            self.effects.spring_torque(theta, &spring)
        };
        let mut x = *x;
        for _ in 0..self.substeps.max(1) {
            x = rk4(|x| c.derivative_with(x, current, extra), &x, h);
        }
        x
    }

    fn output<S: Scalar>(&self, x: &SVector<S, 4>) -> SVector<S, 2> {
        SVector::from([x[0] * (1.0 / self.base.parameters.reduction), x[2]])
    }

    fn plausible(&self, theta: &[f64]) -> Result<(), String> {
        self.effects.plausible(theta)
    }
}

impl Diagnosable<4, 2> for StiffSeaModel {
    fn balances(&self) -> &[Balance] {
        &[Balance::Spring]
    }

    fn effect_set(&self) -> &EffectSet {
        &self.effects
    }

    fn with_effect(&self, effect: EffectKind) -> Self {
        Self {
            effects: self.effects.with(effect),
            ..self.clone()
        }
    }
}
