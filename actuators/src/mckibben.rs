//! An antagonistic pair of McKibben pneumatic muscles on a pulley (docs/reference.md §3; the setup of
//! Das et al. 2016 and the LAAS code `pneumaticarm_model.cpp`).
//!
//! Muscle force (Tondu–Lopez), contraction ε = 1 − L/l₀:
//!   F(P, ε) = πr₀²P·[a(1 − kε)² − b],  a = 3/tan²α₀,  b = 1/sin²α₀,
//!   zero at ε_max = (1 − √(b/a))/k.
//! Joint: agonist length l₀ − Rθ (ε₁ = Rθ/l₀), antagonist length l₀(1 − ε_max) + Rθ
//! (ε₂ = ε_max − Rθ/l₀), torque τ = R(F₁ − F₂), link I θ̈ = τ − f_v θ̇ − m g (l/2) sin θ with
//! I = ml²/3. Pressures follow their references through first-order lags Ṗᵢ = (uᵢ − Pᵢ)/τᵢ.
//!
//! **Beyond ε_max.** The law above turns negative for ε > ε_max, i.e. the muscle would push.
//! It cannot: the force is clamped at zero, smoothly, F = πr₀²P·relu_w(a·h₊² − b) with
//! h₊ = max(1 − kε, 0) and relu_w the [`smooth_relu`] of width w = `force_smoothing`. For
//! ε ≤ ε_max this is the Tondu–Lopez force to within πr₀²P·w·ln 2 (reached at ε_max, and
//! exponentially smaller away from it); beyond ε_max the force decays to 0 and stays there
//! (h₊ keeps it from rising again past ε = 1/k, where (1 − kε)² would grow). For ε < 0 (a
//! muscle stretched past its rest length) the law is extrapolated, as in the LAAS code.

use std::path::Path;

use nalgebra::SMatrix;
use nalgebra::SVector;
use serde::{Deserialize, Serialize};
use sinew_dynamics::{ContinuousDynamics, Linearization, Scalar};

use crate::params::{
    parameters_from_file, parameters_from_str, parameters_to_toml, Check, ParameterError,
};
use crate::smooth::smooth_relu;

/// The model name in parameter files.
const MODEL: &str = "mckibben-pair";

/// The parameters of the antagonistic McKibben pair (docs/reference.md §3 notation). Both muscles
/// share the geometry; only their pressure lags differ.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct McKibbenParameters {
    /// Rest length l₀ of each muscle (m), > 0.
    pub rest_length: f64,
    /// Initial braid angle α₀ (rad), in (0, arccos(1/√3)) = (0, 54.7°): beyond that the
    /// muscle produces no force at rest (a ≤ b).
    pub braid_angle: f64,
    /// Rest radius r₀ (m), > 0.
    pub rest_radius: f64,
    /// End-effect correction k of the contraction (–), > 0 (≈ 1.25).
    pub end_correction: f64,
    /// Pulley radius R (m), > 0.
    pub pulley_radius: f64,
    /// Link mass m (kg), > 0.
    pub link_mass: f64,
    /// Link length l (m), > 0: a uniform rod, centre of mass at l/2, inertia ml²/3.
    pub link_length: f64,
    /// Joint viscous friction f_v (N·m·s/rad), ≥ 0.
    pub viscous_friction: f64,
    /// Gravity g (m/s²), ≥ 0; θ = 0 is the link hanging down.
    pub gravity: f64,
    /// Agonist pressure time constant τ₁ (s), > 0.
    pub agonist_time_constant: f64,
    /// Antagonist pressure time constant τ₂ (s), > 0.
    pub antagonist_time_constant: f64,
    /// Maximum gauge pressure P_max (Pa), > 0: the pressure references lie in [0, P_max].
    pub pressure_limit: f64,
    /// Width w of the smooth zero clamp of the force factor a(1 − kε)² − b (–), > 0.
    pub force_smoothing: f64,
}

impl McKibbenParameters {
    /// Range checks (positive lengths and mass, braid angle in (0, 54.7°), …).
    pub fn validate(&self) -> Result<(), ParameterError> {
        let c = Check::new("parameters");
        c.positive("rest_length", self.rest_length)?;
        c.within(
            "braid_angle",
            self.braid_angle,
            f64::MIN_POSITIVE,
            // a > b ⟺ 3cos²α₀ > 1; the bound itself is excluded by a strict margin.
            (1.0 / 3.0f64.sqrt()).acos() - 1e-9,
            "must be in (0, arccos(1/√3)) rad = (0°, 54.7°)",
        )?;
        c.positive("rest_radius", self.rest_radius)?;
        c.positive("end_correction", self.end_correction)?;
        c.positive("pulley_radius", self.pulley_radius)?;
        c.positive("link_mass", self.link_mass)?;
        c.positive("link_length", self.link_length)?;
        c.non_negative("viscous_friction", self.viscous_friction)?;
        c.non_negative("gravity", self.gravity)?;
        c.positive("agonist_time_constant", self.agonist_time_constant)?;
        c.positive("antagonist_time_constant", self.antagonist_time_constant)?;
        c.positive("pressure_limit", self.pressure_limit)?;
        c.positive("force_smoothing", self.force_smoothing)?;
        Ok(())
    }
}

/// The antagonistic McKibben pair: x = [θ (rad), θ̇ (rad/s), P₁ (Pa), P₂ (Pa)],
/// u = [P₁_ref (Pa), P₂_ref (Pa)], both references bounded to [0, [`pressure_limit`]] by the
/// solver. Pressures are gauge pressures; with P(0) and the references in [0, P_max] the lags
/// keep them there.
///
/// The parameters are read-only (through [`parameters`]) because the braid coefficients and
/// ε_max are computed once in [`new`]; build a new model to change them.
///
/// ```
/// use sinew_actuators::McKibbenPair;
/// use sinew_dynamics::{ContinuousDynamics, SVector};
///
/// let pair = McKibbenPair::preset();
/// // Agonist at rest length, full pressure: 1.28 kN (docs/reference.md §3), 19 N·m on the pulley.
/// let force: f64 = pair.muscle_force(0.4e6, 0.0);
/// assert!((force - 1280.0).abs() < 5.0);
/// let x = SVector::from([0.0, 0.0, 0.4e6, 0.0]);
/// assert!((pair.joint_torque(&x) - 0.015 * force).abs() < 1e-9);
/// ```
///
/// [`pressure_limit`]: McKibbenPair::pressure_limit
/// [`parameters`]: McKibbenPair::parameters
/// [`new`]: McKibbenPair::new
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct McKibbenPair {
    parameters: McKibbenParameters,
    /// a = 3/tan²α₀ (–).
    a: f64,
    /// b = 1/sin²α₀ (–).
    b: f64,
    /// ε_max = (1 − √(b/a))/k (–).
    max_contraction: f64,
    /// Known external joint torque τ_ext (N·m), e.g. a load, or a disturbance estimate fed to
    /// the MPC's model (0 from [`new`](McKibbenPair::new)).
    pub external_torque: f64,
}

impl McKibbenPair {
    /// The pair of docs/reference.md §3, values read from its source (`presets/mckibben_pair.toml`):
    /// l₀ = 0.185 m, α₀ = 20°, r₀ = 8.5 mm, k = 1.25, R = 15 mm, m = 2.6 kg, l = 0.32 m,
    /// f_v = 0.25 N·m·s/rad, P_max = 0.4 MPa, τ₁ = 0.18 s, τ₂ = 0.13 s.
    pub fn preset() -> Self {
        Self::from_toml_str(include_str!("../presets/mckibben_pair.toml"))
            .expect("the shipped preset is valid")
    }

    /// A model from validated parameters.
    pub fn new(parameters: McKibbenParameters) -> Result<Self, ParameterError> {
        parameters.validate()?;
        let (a, b, max_contraction) =
            braid_coefficients(parameters.braid_angle, parameters.end_correction);
        Ok(Self {
            parameters,
            a,
            b,
            max_contraction,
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

    /// The parameter file text of this model, loadable again.
    pub fn to_toml(&self) -> String {
        parameters_to_toml(MODEL, &self.parameters)
    }

    /// The model parameters.
    pub fn parameters(&self) -> &McKibbenParameters {
        &self.parameters
    }

    /// The pressure bound P_max (Pa): each reference uᵢ lies in [0, P_max].
    pub fn pressure_limit(&self) -> f64 {
        self.parameters.pressure_limit
    }

    /// The braid coefficients (a, b) = (3/tan²α₀, 1/sin²α₀) (–).
    pub fn braid_coefficients(&self) -> (f64, f64) {
        (self.a, self.b)
    }

    /// The contraction ε_max = (1 − √(b/a))/k (–) at which the Tondu–Lopez force vanishes.
    pub fn max_contraction(&self) -> f64 {
        self.max_contraction
    }

    /// Link inertia about the joint, I = ml²/3 (kg·m²).
    pub fn link_inertia(&self) -> f64 {
        let p = &self.parameters;
        p.link_mass * p.link_length * p.link_length / 3.0
    }

    /// The contractions (ε₁, ε₂) (–) of agonist and antagonist at joint angle θ (rad):
    /// ε₁ = Rθ/l₀ (length l₀ − Rθ), ε₂ = ε_max − Rθ/l₀ (length l₀(1 − ε_max) + Rθ).
    #[inline]
    pub fn contractions<S: Scalar>(&self, joint_angle: S) -> (S, S) {
        McKibbenCoefficients::of(self).contractions(joint_angle)
    }

    /// The pulling force (N) of one muscle at gauge pressure `pressure` (Pa) and contraction
    /// `contraction` (–): Tondu–Lopez, clamped smoothly at zero beyond ε_max (module doc).
    #[inline]
    pub fn muscle_force<S: Scalar>(&self, pressure: S, contraction: S) -> S {
        McKibbenCoefficients::of(self).muscle_force(pressure, contraction)
    }

    /// F (N), ∂F/∂P (N/Pa) and ∂F/∂ε (N) of [`muscle_force`](McKibbenPair::muscle_force), in
    /// f64 (the analytic Jacobian's building block).
    fn muscle_force_slopes(&self, pressure: f64, contraction: f64) -> (f64, f64, f64) {
        let p = &self.parameters;
        let area = std::f64::consts::PI * p.rest_radius * p.rest_radius;
        let h = 1.0 - contraction * p.end_correction;
        let (h2, dh2_dh) = if h > 0.0 {
            (h * h, 2.0 * h)
        } else {
            (0.0, 0.0)
        };
        let z = h2 * self.a - self.b;
        let width = p.force_smoothing;
        let factor = smooth_relu(z, width);
        // d relu_w/dz = the logistic σ(z/w), evaluated without overflow.
        let scaled = z / width;
        let slope = if scaled > 0.0 {
            1.0 / (1.0 + (-scaled).exp())
        } else {
            let e = scaled.exp();
            e / (1.0 + e)
        };
        let d_factor_d_contraction = slope * self.a * dh2_dh * (-p.end_correction);
        (
            pressure * factor * area,
            factor * area,
            pressure * d_factor_d_contraction * area,
        )
    }

    /// The joint torque τ = R(F₁ − F₂) (N·m) of state x = [θ, θ̇, P₁, P₂].
    #[inline]
    pub fn joint_torque<S: Scalar>(&self, x: &SVector<S, 4>) -> S {
        McKibbenCoefficients::of(self).joint_torque(x)
    }

    /// Gravity torque of the link m·g·(l/2)·sin θ (N·m) at joint angle θ (rad).
    #[inline]
    pub fn gravity_torque<S: Scalar>(&self, joint_angle: S) -> S {
        let p = &self.parameters;
        joint_angle.sin() * (p.link_mass * p.gravity * 0.5 * p.link_length)
    }
}

/// The braid coefficients a = 3/tan²α₀, b = 1/sin²α₀ (–) and the contraction
/// ε_max = (1 − √(b/a))/k (–) of braid angle α₀ (rad) and end correction k (–), in any scalar.
pub fn braid_coefficients<S: Scalar>(braid_angle: S, end_correction: S) -> (S, S, S) {
    let a = S::from(3.0) / braid_angle.tan().powi(2);
    let b = S::from(1.0) / braid_angle.sin().powi(2);
    let max_contraction = (-(b / a).sqrt() + 1.0) / end_correction;
    (a, b, max_contraction)
}

/// The quantities the McKibben-pair equations read, in one scalar for the state and the
/// parameters alike: `f64` values for control, dual numbers for the parameter Jacobians of an
/// identification. [`McKibbenPair::derivative`](ContinuousDynamics::derivative) and the
/// identification's model both call [`derivative`](McKibbenCoefficients::derivative), so
/// the equations are written once.
///
/// ```
/// use sinew_actuators::{McKibbenCoefficients, McKibbenPair};
/// use sinew_dynamics::{ContinuousDynamics, SVector};
///
/// let pair = McKibbenPair::preset();
/// let x = SVector::from([1.2, 0.5, 2.0e5, 1.5e5]);
/// let u = SVector::from([3.0e5, 1.0e5]);
/// let c: McKibbenCoefficients<f64> = McKibbenCoefficients::of(&pair);
/// assert_eq!(c.derivative(&x, &u), pair.derivative(&x, &u));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct McKibbenCoefficients<S> {
    /// a = 3/tan²α₀ (–).
    pub a: S,
    /// b = 1/sin²α₀ (–).
    pub b: S,
    /// ε_max (–).
    pub max_contraction: S,
    /// k (–).
    pub end_correction: S,
    /// The muscle's rest cross-section πr₀² (m²).
    pub area: S,
    /// R (m).
    pub pulley_radius: S,
    /// l₀ (m).
    pub rest_length: S,
    /// I = ml²/3 (kg·m²).
    pub inertia: S,
    /// The gravity torque amplitude m·g·l/2 (N·m).
    pub gravity_torque: S,
    /// f_v (N·m·s/rad).
    pub viscous_friction: S,
    /// τ₁ (s).
    pub agonist_time_constant: S,
    /// τ₂ (s).
    pub antagonist_time_constant: S,
    /// τ_ext (N·m).
    pub external_torque: S,
    /// w of the smooth zero clamp (–): a smoothing choice, not a physical parameter.
    pub force_smoothing: f64,
}

impl<S: Scalar> McKibbenCoefficients<S> {
    /// The coefficients of a model, in scalar `S`.
    pub fn of(pair: &McKibbenPair) -> Self {
        let p = &pair.parameters;
        Self {
            a: S::from(pair.a),
            b: S::from(pair.b),
            max_contraction: S::from(pair.max_contraction),
            end_correction: S::from(p.end_correction),
            area: S::from(std::f64::consts::PI * p.rest_radius * p.rest_radius),
            pulley_radius: S::from(p.pulley_radius),
            rest_length: S::from(p.rest_length),
            inertia: S::from(pair.link_inertia()),
            gravity_torque: S::from(p.link_mass * p.gravity * 0.5 * p.link_length),
            viscous_friction: S::from(p.viscous_friction),
            agonist_time_constant: S::from(p.agonist_time_constant),
            antagonist_time_constant: S::from(p.antagonist_time_constant),
            external_torque: S::from(pair.external_torque),
            force_smoothing: p.force_smoothing,
        }
    }

    /// (ε₁, ε₂) (–) at joint angle θ (rad), as [`McKibbenPair::contractions`].
    #[inline]
    pub fn contractions(&self, joint_angle: S) -> (S, S) {
        let e1 = joint_angle * (self.pulley_radius / self.rest_length);
        (e1, -e1 + self.max_contraction)
    }

    /// One muscle's force (N), as [`McKibbenPair::muscle_force`].
    #[inline]
    pub fn muscle_force(&self, pressure: S, contraction: S) -> S {
        let h = -contraction * self.end_correction + 1.0;
        // max(h, 0)²: C¹ at h = 0, where the clamped force is already ~e^(−b/w) ≈ 0.
        let h2 = if h.re() > 0.0 { h * h } else { S::from(0.0) };
        let factor = smooth_relu(h2 * self.a - self.b, self.force_smoothing);
        pressure * factor * self.area
    }

    /// τ = R(F₁ − F₂) (N·m) of x = [θ, θ̇, P₁, P₂].
    #[inline]
    pub fn joint_torque(&self, x: &SVector<S, 4>) -> S {
        let (e1, e2) = self.contractions(x[0]);
        (self.muscle_force(x[2], e1) - self.muscle_force(x[3], e2)) * self.pulley_radius
    }

    /// ẋ of x = [θ (rad), θ̇ (rad/s), P₁ (Pa), P₂ (Pa)] under the pressure references
    /// u = [P₁_ref, P₂_ref] (Pa): the module's equations.
    #[inline]
    pub fn derivative(&self, x: &SVector<S, 4>, u: &SVector<S, 2>) -> SVector<S, 4> {
        let torque =
            self.joint_torque(x) - x[1] * self.viscous_friction - x[0].sin() * self.gravity_torque
                + self.external_torque;
        SVector::from([
            x[1],
            torque * self.inertia.recip(),
            (u[0] - x[2]) * self.agonist_time_constant.recip(),
            (u[1] - x[3]) * self.antagonist_time_constant.recip(),
        ])
    }
}

impl ContinuousDynamics<4, 2> for McKibbenPair {
    #[inline]
    fn derivative<S: Scalar>(&self, x: &SVector<S, 4>, u: &SVector<S, 2>) -> SVector<S, 4> {
        McKibbenCoefficients::of(self).derivative(x, u)
    }

    fn is_velocity(&self, index: usize) -> bool {
        index == 1
    }

    /// Analytic: the Tondu–Lopez forces' slopes in pressure and contraction, chained through
    /// the pulley (ε₁ = Rθ/l₀, ε₂ = ε_max − Rθ/l₀).
    fn jacobian(
        &self,
        x: &SVector<f64, 4>,
        u: &SVector<f64, 2>,
        out: &mut Linearization<4, 2>,
    ) -> bool {
        let p = &self.parameters;
        let r = p.pulley_radius;
        let (e1, e2) = self.contractions(x[0]);
        let (f1, f1_p, f1_e) = self.muscle_force_slopes(x[2], e1);
        let (f2, f2_p, f2_e) = self.muscle_force_slopes(x[3], e2);
        let inertia = self.link_inertia();
        let gravity = p.link_mass * p.gravity * 0.5 * p.link_length;
        let torque =
            r * (f1 - f2) - x[1] * p.viscous_friction - gravity * x[0].sin() + self.external_torque;
        // dτ/dθ = R·(∂F₁/∂ε₁·R/l₀ − ∂F₂/∂ε₂·(−R/l₀)).
        let dtau_dtheta = r * r / p.rest_length * (f1_e + f2_e);
        let (lag1, lag2) = (
            1.0 / p.agonist_time_constant,
            1.0 / p.antagonist_time_constant,
        );
        out.f = SVector::from([
            x[1],
            torque / inertia,
            (u[0] - x[2]) * lag1,
            (u[1] - x[3]) * lag2,
        ]);
        #[rustfmt::skip]
        let f_x = SMatrix::<f64, 4, 4>::new(
            0.0, 1.0, 0.0, 0.0,
            (dtau_dtheta - gravity * x[0].cos()) / inertia, -p.viscous_friction / inertia,
            r * f1_p / inertia, -r * f2_p / inertia,
            0.0, 0.0, -lag1, 0.0,
            0.0, 0.0, 0.0, -lag2,
        );
        out.f_x = f_x;
        out.f_u = SMatrix::<f64, 4, 2>::new(0.0, 0.0, 0.0, 0.0, lag1, 0.0, 0.0, lag2);
        true
    }
}
