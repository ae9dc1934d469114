//! The antagonistic McKibben pair ([`McKibbenPair`]) as a [`Parametric`] model: the same
//! equations as its dynamics ([`McKibbenCoefficients::derivative`]), with seven physical
//! parameters free and the joint angle as the only output.
//!
//! Free: the braid angle α₀, the rest radius r₀, the end correction k, the link length l, the
//! viscous friction f_v and both pressure time constants τ₁, τ₂. Fixed at the base model's
//! values: the link mass m (weighed), the rest length l₀ and the pulley radius R (measured
//! with a ruler), g and the clamp width w. They must be. With pressures in and the angle out,
//! scaling m, πr₀² and f_v by one factor leaves the motion unchanged, so one torque scale
//! must be known (m: the gravity torque mgl/2 then anchors the muscles' torque). And the
//! torque depends on the geometry only through πr₀²R, α₀ and kR/l₀ (expand R(F₁ − F₂) in θ),
//! so of (r₀, k, R, l₀) two combinations are identifiable; with R and l₀ known they give r₀
//! and k.

use nalgebra::SVector;
use sinew_actuators::{braid_coefficients, McKibbenCoefficients, McKibbenPair};
use sinew_dynamics::Scalar;

use super::parametric::{ConstantSpec, ParameterInfo, Parametric, Sign, SignalRole, SignalSpec};
use super::runge_kutta::rk4;

/// [`McKibbenPair`] for identification: x = [θ (rad), θ̇ (rad/s), P₁ (Pa), P₂ (Pa)]; log
/// signals `agonist_reference`, `antagonist_reference` (Pa, inputs) and `joint_angle` (θ,
/// rad). Each log starts at rest with the pressures at their first references.
///
/// ```
/// use sinew_actuators::McKibbenPair;
/// use sinew_identify::model::{McKibbenModel, Parametric};
///
/// let model = McKibbenModel::new(McKibbenPair::preset());
/// assert_eq!(model.parameters()[0].name, "braid_angle");
/// assert_eq!(model.theta()[5], 0.18); // s, τ₁ of the preset
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct McKibbenModel {
    /// The fixed values (m, l₀, R, g, w) and the default start of the free ones.
    pub base: McKibbenPair,
    /// RK4 sub-steps per sampling interval.
    pub substeps: usize,
}

impl McKibbenModel {
    /// The model around `base`, two RK4 sub-steps per sample.
    pub fn new(base: McKibbenPair) -> Self {
        Self { base, substeps: 2 }
    }

    /// The free parameters' values in `base`, in the order of
    /// [`parameters`](Parametric::parameters).
    pub fn theta(&self) -> Vec<f64> {
        let p = self.base.parameters();
        vec![
            p.braid_angle,
            p.rest_radius,
            p.end_correction,
            p.link_length,
            p.viscous_friction,
            p.agonist_time_constant,
            p.antagonist_time_constant,
        ]
    }

    /// The equations' coefficients at `theta`.
    pub fn coefficients<S: Scalar>(&self, theta: &[S]) -> McKibbenCoefficients<S> {
        let p = self.base.parameters();
        let (a, b, max_contraction) = braid_coefficients(theta[0], theta[2]);
        let (mass, length) = (S::from(p.link_mass), theta[3]);
        McKibbenCoefficients {
            a,
            b,
            max_contraction,
            end_correction: theta[2],
            area: theta[1] * theta[1] * std::f64::consts::PI,
            inertia: mass * length * length * (1.0 / 3.0),
            gravity_torque: mass * length * (0.5 * p.gravity),
            viscous_friction: theta[4],
            agonist_time_constant: theta[5],
            antagonist_time_constant: theta[6],
            ..McKibbenCoefficients::of(&self.base)
        }
    }
}

const fn info(
    name: &'static str,
    unit: &'static str,
    lower: f64,
    upper: f64,
    sign: Sign,
) -> ParameterInfo {
    ParameterInfo {
        name,
        unit,
        lower,
        upper,
        start: lower,
        sign,
        effect: "nominal",
    }
}

impl Parametric<4, 1> for McKibbenModel {
    fn name(&self) -> &str {
        "mckibben-pair"
    }

    fn parameters(&self) -> Vec<ParameterInfo> {
        // a > b needs α₀ < arccos(1/√3) = 0.9553 rad.
        let mut infos = vec![
            info("braid_angle", "rad", 0.05, 0.95, Sign::Positive),
            info("rest_radius", "m", 1e-3, 0.05, Sign::Positive),
            info("end_correction", "–", 0.5, 3.0, Sign::Positive),
            info("link_length", "m", 0.02, 2.0, Sign::Positive),
            info(
                "viscous_friction",
                "N·m·s/rad",
                0.0,
                20.0,
                Sign::NonNegative,
            ),
            info("agonist_time_constant", "s", 1e-3, 5.0, Sign::Positive),
            info("antagonist_time_constant", "s", 1e-3, 5.0, Sign::Positive),
        ];
        for (info, start) in infos.iter_mut().zip(self.theta()) {
            info.start = start;
        }
        infos
    }

    fn signals(&self) -> &[SignalSpec] {
        &[
            SignalSpec {
                name: "agonist_reference",
                default_column: "agonist_reference",
                role: SignalRole::Input,
                unit: "Pa",
            },
            SignalSpec {
                name: "antagonist_reference",
                default_column: "antagonist_reference",
                role: SignalRole::Input,
                unit: "Pa",
            },
            SignalSpec {
                name: "joint_angle",
                default_column: "joint_angle",
                role: SignalRole::Output,
                unit: "rad",
            },
        ]
    }

    fn constants(&self) -> &[ConstantSpec] {
        &[]
    }

    fn initial_state(&self, _constants: &[f64], y0: &[f64], u0: &[f64]) -> SVector<f64, 4> {
        SVector::from([y0[0], 0.0, u0[0], u0[1]])
    }

    fn step<S: Scalar>(
        &self,
        theta: &[S],
        _constants: &[f64],
        x: &SVector<S, 4>,
        u: &[f64],
        dt: f64,
    ) -> SVector<S, 4> {
        let c = self.coefficients(theta);
        let u = SVector::from([S::from(u[0]), S::from(u[1])]);
        let h = dt / self.substeps.max(1) as f64;
        let mut x = *x;
        for _ in 0..self.substeps.max(1) {
            x = rk4(|x| c.derivative(x, &u), &x, h);
        }
        x
    }

    fn output<S: Scalar>(&self, x: &SVector<S, 4>) -> SVector<S, 1> {
        SVector::from([x[0]])
    }
}
