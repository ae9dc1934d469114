//! The [`Parametric`] trait and the descriptions it gives of a model: its parameters, the log
//! signals it reads and its per-log constants.

use nalgebra::SVector;
use sinew_dynamics::Scalar;

/// The sign a parameter must have (checked by the bounds, stated in reports).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Sign {
    /// Strictly positive (inertias, gains, resistances).
    Positive,
    /// Zero or positive (friction levels, effect amplitudes).
    NonNegative,
    /// Either sign (offsets).
    Any,
}

/// What a free parameter is: its name, unit, bounds, sign and the effect it belongs to.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ParameterInfo {
    /// Name as written in `params.toml` (`[parameters]`) and reports.
    pub name: &'static str,
    /// SI unit, e.g. `"N·m/A"`.
    pub unit: &'static str,
    /// Lower bound of the fit.
    pub lower: f64,
    /// Upper bound of the fit.
    pub upper: f64,
    /// Start value of a fit when none is given.
    pub start: f64,
    /// The sign it must have.
    pub sign: Sign,
    /// The effect it belongs to (`"nominal"` for the base model).
    pub effect: &'static str,
}

/// The role of a log signal in a model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SignalRole {
    /// A commanded input the simulation is driven by.
    Input,
    /// A measured disturbance the simulation is driven by (e.g. a drive-enable flag, a load).
    Disturbance,
    /// A measured output the simulation is compared with.
    Output,
}

/// A signal a model reads from a log, with the CSV column it comes from by default.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SignalSpec {
    /// The model's name of the signal.
    pub name: &'static str,
    /// The CSV column it is read from unless a column map says otherwise.
    pub default_column: &'static str,
    /// Input, disturbance or output.
    pub role: SignalRole,
    /// SI unit.
    pub unit: &'static str,
}

/// The log signals of the two-mass SEAs driven by their current (the screw-cable and the stiff
/// SEA): `current` (A, input), `external_torque` (N·m, known disturbance), `motor_angle` and
/// `joint_angle` (rad, outputs; each model says on which side its motor angle is read).
pub const TWO_MASS_SIGNALS: [SignalSpec; 4] = [
    SignalSpec {
        name: "current",
        default_column: "current",
        role: SignalRole::Input,
        unit: "A",
    },
    SignalSpec {
        name: "external_torque",
        default_column: "external_torque",
        role: SignalRole::Disturbance,
        unit: "N·m",
    },
    SignalSpec {
        name: "motor_angle",
        default_column: "motor_angle",
        role: SignalRole::Output,
        unit: "rad",
    },
    SignalSpec {
        name: "joint_angle",
        default_column: "joint_angle",
        role: SignalRole::Output,
        unit: "rad",
    },
];

/// A per-log constant read from a `# key = value` header line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ConstantSpec {
    /// The header key.
    pub key: &'static str,
    /// SI unit.
    pub unit: &'static str,
    /// What it is.
    pub description: &'static str,
}

/// A model identification can fit: `NX` states, `NY` measured outputs.
///
/// The model value is the *structure* (which effects it has); the parameter values travel
/// separately as `theta`, in the order of [`parameters`](Parametric::parameters), so that the
/// same code runs with `f64` and with dual numbers.
///
/// ```
/// use nalgebra::SVector;
/// use sinew_dynamics::Scalar;
/// use sinew_identify::model::{ConstantSpec, Parametric, ParameterInfo, SignalRole, SignalSpec, Sign};
///
/// /// First-order lag y' = (u − y)/tau.
/// struct Lag;
/// impl Parametric<1, 1> for Lag {
///     fn name(&self) -> &str { "lag" }
///     fn parameters(&self) -> Vec<ParameterInfo> {
///         vec![ParameterInfo { name: "tau", unit: "s", lower: 1e-3, upper: 10.0, start: 1.0,
///                              sign: Sign::Positive, effect: "nominal" }]
///     }
///     fn signals(&self) -> &[SignalSpec] {
///         &[SignalSpec { name: "u", default_column: "u", role: SignalRole::Input, unit: "-" },
///           SignalSpec { name: "y", default_column: "y", role: SignalRole::Output, unit: "-" }]
///     }
///     fn constants(&self) -> &[ConstantSpec] { &[] }
///     fn initial_state(&self, _c: &[f64], y0: &[f64], _u0: &[f64]) -> SVector<f64, 1> {
///         SVector::from([y0[0]])
///     }
///     fn step<S: Scalar>(&self, theta: &[S], _c: &[f64], x: &SVector<S, 1>, u: &[f64], dt: f64)
///         -> SVector<S, 1> {
///         // Exact discretisation of the lag over dt.
///         let a = (-S::from(dt) / theta[0]).exp();
///         SVector::from([x[0] * a + (S::one() - a) * u[0]])
///     }
///     fn output<S: Scalar>(&self, x: &SVector<S, 1>) -> SVector<S, 1> { *x }
/// }
/// let x = Lag.step(&[2.0], &[], &SVector::from([0.0]), &[1.0], 2.0);
/// assert!((x[0] - (1.0 - (-1.0f64).exp())).abs() < 1e-12);
/// ```
pub trait Parametric<const NX: usize, const NY: usize> {
    /// The model's name (`--model NAME`, `model = "NAME"` in `params.toml`).
    fn name(&self) -> &str;
    /// The free parameters of this configuration, in the order of `theta`.
    fn parameters(&self) -> Vec<ParameterInfo>;
    /// The signals it reads: inputs and disturbances (in the order of `u` in
    /// [`step`](Parametric::step)), then outputs (in the order of
    /// [`output`](Parametric::output)).
    fn signals(&self) -> &[SignalSpec];
    /// The per-log constants, in the order of `constants` in [`step`](Parametric::step).
    fn constants(&self) -> &[ConstantSpec];
    /// The state at the first sample, from its constants, outputs and inputs.
    fn initial_state(&self, constants: &[f64], y0: &[f64], u0: &[f64]) -> SVector<f64, NX>;
    /// Advances the state over `dt` seconds with the inputs and disturbances `u` held.
    fn step<S: Scalar>(
        &self,
        theta: &[S],
        constants: &[f64],
        x: &SVector<S, NX>,
        u: &[f64],
        dt: f64,
    ) -> SVector<S, NX>;
    /// The measured outputs in the state.
    fn output<S: Scalar>(&self, x: &SVector<S, NX>) -> SVector<S, NY>;
    /// Rejects parameter values that are inside the bounds but physically implausible
    /// together; the default accepts all.
    fn plausible(&self, _theta: &[f64]) -> Result<(), String> {
        Ok(())
    }
}
