//! The screw-nut-cable SEA ([`ScrewCableSea`]) as a [`Parametric`] model: eq. (1) with the
//! switched-on effects, the same equations as its dynamics
//! ([`ScrewCableSea::derivative_with_parameters`]), for the generic fit, evaluation and
//! prediction of named-column logs.
//!
//! Free by default: J_M, J_L, k, d_M, d_L, C_f and the parameters of the switched-on effects.
//! Fixed at the base model's values: the reduction R (a design value), the torque constant K_T
//! and the efficiency μ (with the current as the only input and angles as outputs, scaling
//! μK_T and every inertia, stiffness and friction by one factor leaves the motion unchanged),
//! the dry friction's smoothing c. The dry friction is the equations' smooth sign; the
//! dedicated screw-cable fit ([`fit`](crate::fit)) also fits it as stick–slip.

use nalgebra::SVector;
use sinew_actuators::{ScrewCableParameter, ScrewCableSea, PARAMETER_COUNT};
use sinew_dynamics::Scalar;

use super::parametric::{
    ConstantSpec, ParameterInfo, Parametric, Sign, SignalSpec, TWO_MASS_SIGNALS,
};
use super::runge_kutta::rk4;

/// [`ScrewCableSea`] for identification: x = [θm (rad), θ̇m (rad/s), q (rad), q̇ (rad/s)]; log
/// signals `current` (A, input), `external_torque` (N·m, disturbance), `motor_angle` (θm, rad,
/// motor side) and `joint_angle` (q, rad).
///
/// ```
/// use sinew_actuators::ScrewCableSea;
/// use sinew_identify::model::{Parametric, ScrewCableModel};
///
/// let model = ScrewCableModel::new(ScrewCableSea::paper());
/// let names: Vec<_> = model.parameters().iter().map(|p| p.name).collect();
/// assert_eq!(names, ["motor_inertia", "load_inertia", "stiffness", "motor_damping",
///                    "load_damping", "coulomb_friction"]);
/// assert_eq!(model.theta()[2], 588.0); // N·m/rad, Table 1's k
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct ScrewCableModel {
    /// The fixed values and the default start of the free ones.
    pub base: ScrewCableSea,
    /// The free parameters, in the order of `theta`.
    pub free: Vec<ScrewCableParameter>,
    /// RK4 sub-steps per sampling interval.
    pub substeps: usize,
}

impl ScrewCableModel {
    /// The model around `base`, its default free parameters, eight RK4 sub-steps per sample
    /// (at 1 kHz, 0.125 ms: Table 1's joint resonates at about 130 Hz, and with four sub-steps
    /// a fit absorbs the integrator's frequency error, J_L 2.5 % low on simulated logs).
    pub fn new(base: ScrewCableSea) -> Self {
        use ScrewCableParameter as P;
        let free = base
            .available_parameters()
            .into_iter()
            .filter(|p| !matches!(p, P::Reduction | P::TorqueConstant | P::Efficiency))
            .collect();
        Self {
            base,
            free,
            substeps: 8,
        }
    }

    /// The free parameters' values in `base`, in the order of `theta`.
    pub fn theta(&self) -> Vec<f64> {
        self.free
            .iter()
            .map(|&p| self.base.parameter(p).unwrap_or(0.0))
            .collect()
    }

    /// `base` with the free parameters set to `theta`.
    ///
    /// Errors: a value the model rejects (a non-positive inertia), naming the field.
    pub fn model_at(
        &self,
        theta: &[f64],
    ) -> Result<ScrewCableSea, sinew_actuators::ParameterError> {
        let mut sea = self.base;
        for (&p, &value) in self.free.iter().zip(theta) {
            sea.set_parameter(p, value)?;
        }
        Ok(sea)
    }
}

fn info(p: ScrewCableParameter, start: f64) -> ParameterInfo {
    use ScrewCableParameter as P;
    let scale = start.abs().max(1e-9);
    let (lower, sign) = if p.is_signed() {
        (-100.0 * scale, Sign::Any)
    } else if matches!(p, P::MotorInertia | P::LoadInertia | P::Stiffness) {
        (1e-3 * start, Sign::Positive)
    } else {
        (0.0, Sign::NonNegative)
    };
    ParameterInfo {
        name: p.name(),
        unit: p.unit(),
        lower,
        upper: 100.0 * scale,
        start,
        sign,
        effect: p.effect().unwrap_or("nominal"),
    }
}

impl Parametric<4, 2> for ScrewCableModel {
    fn name(&self) -> &str {
        "screw-cable"
    }

    fn parameters(&self) -> Vec<ParameterInfo> {
        self.free
            .iter()
            .zip(self.theta())
            .map(|(&p, start)| info(p, start))
            .collect()
    }

    fn signals(&self) -> &[SignalSpec] {
        &TWO_MASS_SIGNALS
    }

    fn constants(&self) -> &[ConstantSpec] {
        &[]
    }

    fn initial_state(&self, _constants: &[f64], y0: &[f64], _u0: &[f64]) -> SVector<f64, 4> {
        SVector::from([y0[0], 0.0, y0[1], 0.0])
    }

    fn step<S: Scalar>(
        &self,
        theta: &[S],
        _constants: &[f64],
        x: &SVector<S, 4>,
        u: &[f64],
        dt: f64,
    ) -> SVector<S, 4> {
        let mut values = [S::zero(); PARAMETER_COUNT];
        for p in ScrewCableParameter::ALL {
            values[p as usize] = S::from(self.base.parameter(p).unwrap_or(0.0));
        }
        for (&p, &value) in self.free.iter().zip(theta) {
            values[p as usize] = value;
        }
        let mut sea = self.base;
        sea.external_torque = u[1];
        let current = SVector::from([S::from(u[0])]);
        let h = dt / self.substeps.max(1) as f64;
        let mut x = *x;
        for _ in 0..self.substeps.max(1) {
            x = rk4(
                |x| sea.derivative_with_parameters(&values, x, &current),
                &x,
                h,
            );
        }
        x
    }

    fn output<S: Scalar>(&self, x: &SVector<S, 4>) -> SVector<S, 2> {
        SVector::from([x[0], x[2]])
    }
}
